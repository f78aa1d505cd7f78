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

use std::time::Duration;

use crate::bounds::{require_positive, validate_bounds};
use crate::errors::TuningError;
use crate::evaluation::EvaluationCache;
use crate::executor::{Budget, Executor, Progress, Solver};
use crate::history::{IterationRecord, SearchResult};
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
    fn validate(&self) -> Result<(), TuningError> {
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

    /// Minimises `objective` from `x0`; `observer` sees iteration 0 and every sweep.
    pub fn minimize<F>(
        &self,
        objective: F,
        x0: &[i64],
        mut observer: &mut dyn FnMut(&IterationRecord),
    ) -> Result<SearchResult, TuningError>
    where
        F: Fn(&[i64]) -> f64 + Sync,
    {
        Executor::new(self.budget())
            .observe(&mut observer)
            .run(self, &objective, x0)
    }
}

/// The state of an annealing: the walk's current point, the best point, the temperature of
/// the next sweep and the random stream.
#[derive(Debug, Clone, PartialEq)]
pub struct AnnealingState {
    current: Vec<i64>,
    f_current: f64,
    best: Vec<i64>,
    f_best: f64,
    temperature: f64,
    rng: SplitMix64,
}

impl Solver for SimulatedAnnealing {
    type State = AnnealingState;

    fn name(&self) -> &'static str {
        "simulated-annealing"
    }

    fn lower_bounds(&self) -> &[i64] {
        &self.options.lower
    }

    fn upper_bounds(&self) -> &[i64] {
        &self.options.upper
    }

    fn budget(&self) -> Budget {
        let o = &self.options;
        Budget {
            max_iterations: o.max_iterations,
            max_evaluations: o.max_evaluations,
            max_time: o.max_time,
            max_stall_iterations: o.max_stall_iterations,
        }
    }

    fn init(&self, cache: &mut EvaluationCache<'_>, x0: &[i64]) -> AnnealingState {
        let f0 = cache.cost(x0);
        AnnealingState {
            current: x0.to_vec(),
            f_current: f0,
            best: x0.to_vec(),
            f_best: f0,
            temperature: self.options.initial_temperature,
            rng: SplitMix64::new(self.options.seed),
        }
    }

    /// One sweep of N moves at the current temperature, then cooling. A move to a point not
    /// yet evaluated ends the sweep once the evaluation budget is used up.
    fn step(&self, cache: &mut EvaluationCache<'_>, s: &mut AnnealingState) {
        let o = &self.options;
        let reach = (s.temperature / o.initial_temperature).sqrt();
        for _ in 0..s.current.len() {
            let (candidate, u) = neighbour(o, &mut s.rng, &s.current, reach);
            let Some(candidate) = candidate else { continue };
            if !cache.contains(&candidate) && cache.remaining() == 0 {
                break;
            }
            let f = cache.cost(&candidate);
            if accepts(f, s.f_current, s.temperature, u) {
                s.current = candidate;
                s.f_current = f;
                if s.f_current < s.f_best {
                    s.best.clone_from(&s.current);
                    s.f_best = s.f_current;
                }
            }
        }
        s.temperature *= o.cooling_factor;
    }

    fn progress<'s>(&self, s: &'s AnnealingState) -> Progress<'s> {
        Progress {
            best_x: &s.best,
            best_cost: s.f_best,
            measure: s.temperature,
            converged: None,
        }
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
