//! Simulated annealing over a bounded integer box: `tunefis`'s other local-global option,
//! made deterministic by a seeded [`SplitMix64`].
//!
//! One iteration is a *sweep* of N candidate moves (N = number of variables) at a fixed
//! temperature T_k = T₀·c^k (MATLAB's `temperatureexp`, k = sweep index from 0). A move picks
//! a variable uniformly, a step length uniformly in 1..=s_max with
//! s_max = max(1, ⌈range·√(T_k/T₀)⌉) (an integer analogue of MATLAB's `annealingfast`, whose
//! step scales with √T) and a random sign, and clamps the result into the bounds (reflecting
//! the sign if the clamp would leave the point unchanged). A worse candidate is accepted with
//! MATLAB's `acceptancesa` probability 1/(1 + exp(Δ/T_k)). The evaluation cache of the pattern
//! search is shared, so revisits are free. The run is sequential and bit-reproducible for a
//! given seed, whatever the thread count.

use std::time::{Duration, Instant};

use crate::bounds::{require_positive, validate_bounds, validate_start};
use crate::errors::TuningError;
use crate::evaluation::EvaluationCache;
use crate::history::{IterationRecord, SearchResult, StopReason};
use crate::optimizer::{Objective, Optimizer};
use crate::random::SplitMix64;

/// Options of [`SimulatedAnnealing`]; build with [`SimulatedAnnealingOptions::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedAnnealingOptions {
    /// Lower bounds, inclusive.
    pub lower: Vec<i64>,
    /// Upper bounds, inclusive.
    pub upper: Vec<i64>,
    /// T₀, finite and positive. Default 100 (MATLAB's `InitialTemperature`).
    pub initial_temperature: f64,
    /// Cooling factor c per sweep, in (0, 1]. Default 0.95 (MATLAB's `temperatureexp`).
    pub cooling_factor: f64,
    /// Budget of objective calls, ≥ 1 (the start point counts). Default 3000·N (MATLAB).
    pub max_evaluations: usize,
    /// Budget of sweeps. Default unlimited.
    pub max_iterations: usize,
    /// Stop after this many sweeps without a new best, ≥ 1. Default 500 (MATLAB's
    /// `MaxStallIterations` = 500·N moves).
    pub max_stall_iterations: usize,
    /// Wall-time budget, checked before each sweep. Default none.
    pub max_time: Option<Duration>,
    /// Seed of the random number generator. Default 0.
    pub seed: u64,
}

impl SimulatedAnnealingOptions {
    /// Default options for the box `lower ≤ x ≤ upper` (validated by [`SimulatedAnnealing::new`]).
    pub fn new(lower: Vec<i64>, upper: Vec<i64>) -> Self {
        let n = lower.len().max(1);
        Self {
            lower,
            upper,
            initial_temperature: 100.0,
            cooling_factor: 0.95,
            max_evaluations: 3000 * n,
            max_iterations: usize::MAX,
            max_stall_iterations: 500,
            max_time: None,
            seed: 0,
        }
    }

    /// Checks every option; the error names the offending one.
    pub fn validate(&self) -> Result<(), TuningError> {
        validate_bounds(&self.lower, &self.upper)?;
        if !(self.initial_temperature.is_finite() && self.initial_temperature > 0.0) {
            return Err(TuningError::InvalidOption {
                option: "initial_temperature",
                value: self.initial_temperature,
                requirement: "must be finite and positive",
            });
        }
        if !(self.cooling_factor > 0.0 && self.cooling_factor <= 1.0) {
            return Err(TuningError::InvalidOption {
                option: "cooling_factor",
                value: self.cooling_factor,
                requirement: "must lie in (0, 1]",
            });
        }
        require_positive("max_evaluations", self.max_evaluations)?;
        require_positive("max_stall_iterations", self.max_stall_iterations)?;
        Ok(())
    }
}

/// A validated, seeded simulated annealing.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedAnnealing {
    options: SimulatedAnnealingOptions,
}

impl SimulatedAnnealing {
    /// Validates `options` and builds the optimiser.
    pub fn new(options: SimulatedAnnealingOptions) -> Result<Self, TuningError> {
        options.validate()?;
        Ok(Self { options })
    }

    /// The options the optimiser was built with.
    pub fn options(&self) -> &SimulatedAnnealingOptions {
        &self.options
    }

    /// Minimises `objective` from `x0`; `observer` sees iteration 0 and every sweep.
    pub fn minimize<F>(
        &self,
        objective: F,
        x0: &[i64],
        observer: &mut dyn FnMut(&IterationRecord),
    ) -> Result<SearchResult, TuningError>
    where
        F: Fn(&[i64]) -> f64 + Sync,
    {
        self.run(&objective, x0, observer)
    }

    fn run(
        &self,
        objective: Objective<'_>,
        x0: &[i64],
        observer: &mut dyn FnMut(&IterationRecord),
    ) -> Result<SearchResult, TuningError> {
        let o = &self.options;
        validate_start(&o.lower, &o.upper, x0)?;
        let started = Instant::now();
        let n = x0.len();
        let mut rng = SplitMix64::new(o.seed);
        let mut cache = EvaluationCache::new(objective, false);

        let mut current = x0.to_vec();
        let mut f_current = cache.cost(&current);
        let mut best = current.clone();
        let mut f_best = f_current;
        let mut temperature = o.initial_temperature;
        let mut iteration = 0;
        let mut stall = 0;
        let mut history = Vec::new();
        let mut record = |iteration, evaluations, f_best, temperature, best: &[i64]| {
            let r = IterationRecord {
                iteration,
                evaluations,
                best_cost: f_best,
                mesh_size: temperature,
                best_x: best.to_vec(),
            };
            observer(&r);
            history.push(r);
        };
        record(0, cache.evaluations(), f_best, temperature, &best);

        let stop_reason = loop {
            if iteration >= o.max_iterations {
                break StopReason::MaxIterations;
            }
            if cache.evaluations() >= o.max_evaluations {
                break StopReason::MaxEvaluations;
            }
            if o.max_time.is_some_and(|limit| started.elapsed() >= limit) {
                break StopReason::MaxTime;
            }
            if stall >= o.max_stall_iterations {
                break StopReason::Stalled;
            }
            iteration += 1;
            let improved_before = f_best;
            let reach = (temperature / o.initial_temperature).sqrt();
            for _ in 0..n {
                let (candidate, u) = neighbour(o, &mut rng, &current, reach);
                let Some(candidate) = candidate else { continue };
                if !cache.contains(&candidate) && cache.evaluations() >= o.max_evaluations {
                    break;
                }
                let f = cache.cost(&candidate);
                if accepts(f, f_current, temperature, u) {
                    current = candidate;
                    f_current = f;
                    if f_current < f_best {
                        best.clone_from(&current);
                        f_best = f_current;
                    }
                }
            }
            if f_best < improved_before {
                stall = 0;
            } else {
                stall += 1;
            }
            temperature *= o.cooling_factor;
            record(iteration, cache.evaluations(), f_best, temperature, &best);
        };

        Ok(SearchResult {
            best_x: best,
            best_cost: f_best,
            evaluations: cache.evaluations(),
            iterations: iteration,
            stop_reason,
            history,
            elapsed: started.elapsed(),
        })
    }
}

/// A random neighbour of `current` and the acceptance draw u: one variable moved up or down
/// by a step of at most `reach` of its range (clamped to the bounds; the other direction if
/// the first one does not move it). None for a fixed variable. The draws are the same in
/// number and order whatever the variable, so the random stream does not depend on it.
fn neighbour(
    o: &SimulatedAnnealingOptions,
    rng: &mut SplitMix64,
    current: &[i64],
    reach: f64,
) -> (Option<Vec<i64>>, f64) {
    let i = rng.below(current.len() as u64) as usize;
    let (lo, up) = (o.lower[i], o.upper[i]);
    let range = up.abs_diff(lo);
    let s_max = ((range as f64 * reach).ceil() as u64).clamp(1, range.clamp(1, i64::MAX as u64));
    let step = 1 + rng.below(s_max) as i64;
    let up_first = rng.next_u64() & 1 == 0;
    let u = rng.next_f64();
    if range == 0 {
        return (None, u);
    }
    let moved = |up_dir: bool| {
        let v = if up_dir {
            current[i].saturating_add(step)
        } else {
            current[i].saturating_sub(step)
        };
        v.clamp(lo, up)
    };
    let mut candidate = current.to_vec();
    candidate[i] = moved(up_first);
    if candidate[i] == current[i] {
        candidate[i] = moved(!up_first);
    }
    (Some(candidate), u)
}

/// Metropolis acceptance with the logistic rule: always for a lower cost, else with
/// probability 1/(1 + exp(Δ/T)) against the uniform draw `u`.
fn accepts(f: f64, f_current: f64, temperature: f64, u: f64) -> bool {
    if f < f_current {
        return true;
    }
    let delta = f - f_current;
    // Δ is NaN only when both costs are +∞: then neither point is better.
    let delta = if delta.is_nan() { 0.0 } else { delta };
    u < 1.0 / (1.0 + (delta / temperature).exp())
}

impl Optimizer for SimulatedAnnealing {
    fn name(&self) -> &'static str {
        "simulated-annealing"
    }

    fn lower_bounds(&self) -> &[i64] {
        &self.options.lower
    }

    fn upper_bounds(&self) -> &[i64] {
        &self.options.upper
    }

    fn optimize(
        &self,
        objective: Objective<'_>,
        x0: &[i64],
        observer: &mut dyn FnMut(&IterationRecord),
    ) -> Result<SearchResult, TuningError> {
        self.run(objective, x0, observer)
    }
}
