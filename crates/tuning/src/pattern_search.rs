//! Generalised pattern search (GPS) over a bounded integer box, with the semantics of
//! MATLAB's `patternsearch` (`PollMethod = GPSPositiveBasis2N`), as used by `tunefis`.
//!
//! One iteration polls the 2N points `x ± sᵢ·eᵢ` in the fixed order `+e₁ … +e_N, −e₁ … −e_N`,
//! where the step of variable i is `sᵢ = ⌊mesh·scaleᵢ⌋` (`scale` = 1 everywhere by default,
//! so `sᵢ = ⌊mesh⌋`). A poll point outside the bounds, or of a variable whose step is 0, is
//! skipped, never evaluated and never projected.
//!
//! Mixed integer/continuous problems: a continuous variable lives on a fine integer grid
//! (its value is an affine function of the grid index) and gets a scale > 1, the number of
//! grid ticks of one mesh unit. Once the mesh falls below 1 the integer variables (scale 1)
//! are no longer polled while the continuous ones keep refining, down to one tick at
//! `mesh_tolerance = 1 / max(scale)`. A poll is *successful* when a point with a strictly lower cost is
//! found: the search moves there and the mesh is multiplied by `expansion_factor`;
//! otherwise the mesh is multiplied by `contraction_factor`. The search stops when the mesh
//! falls below `mesh_tolerance` (1 by default: no integer step is left) or a budget is used up.
//!
//! Determinism: the result depends only on the options, the objective and `x0`, never on the
//! number of rayon threads. Complete polling evaluates the whole poll set (in parallel) and
//! takes the best point, ties broken by poll order. Opportunistic polling evaluates the poll
//! set in batches of `batch_size` new points, in poll order, and accepts the first improving
//! point in poll order; the batch size is an option, not the thread count. Only `max_time`
//! makes a run depend on the machine's speed.

use std::time::Duration;

use crate::bounds::{require_positive, validate_bounds};
use crate::errors::TuningError;
use crate::evaluation::EvaluationCache;
use crate::executor::{Budget, Executor, Progress, Solver};
use crate::history::{IterationRecord, SearchResult, StopReason};

/// How the poll set is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Polling {
    /// Evaluate every feasible poll point, move to the best (MATLAB `UseCompletePoll = true`).
    Complete,
    /// Stop polling at the first improving point in poll order, evaluating in batches of
    /// `batch_size` (MATLAB's default, `UseCompletePoll = false`).
    #[default]
    Opportunistic,
}

/// Options of [`PatternSearch`]; build with [`PatternSearchOptions::new`] and adjust fields.
#[derive(Debug, Clone, PartialEq)]
pub struct PatternSearchOptions {
    /// Lower bounds, inclusive.
    pub lower: Vec<i64>,
    /// Upper bounds, inclusive.
    pub upper: Vec<i64>,
    /// Grid ticks per mesh unit of each variable, ≥ 1: the step of variable i is
    /// ⌊mesh·scaleᵢ⌋. Default 1 everywhere (integer variables); a continuous variable on a
    /// grid of 1/k of its unit step has scale k.
    pub scale: Vec<i64>,
    /// Initial mesh size, ≥ 1. Default 1 (MATLAB's `InitialMeshSize`); the rule-consequent
    /// problems use 2 (see `RuleConsequentProblem::search_options`).
    pub initial_mesh_size: i64,
    /// Mesh multiplier after a successful poll, ≥ 1. Default 2.
    pub expansion_factor: f64,
    /// Mesh multiplier after a failed poll, in (0, 1). Default 0.5.
    pub contraction_factor: f64,
    /// Stop once the mesh is below this; `mesh_tolerance·max(scale)` must be ≥ 1 (no step
    /// below one tick). Default 1.
    pub mesh_tolerance: f64,
    /// Complete or opportunistic polling. Default opportunistic (MATLAB's default).
    pub polling: Polling,
    /// Opportunistic polling: new points evaluated together per batch, ≥ 1. Default 4.
    pub batch_size: usize,
    /// Budget of objective calls, ≥ 1 (the start point counts). Default 2000·N (MATLAB).
    pub max_evaluations: usize,
    /// Budget of iterations (polls). Default 100·N (MATLAB).
    pub max_iterations: usize,
    /// Wall-time budget, checked before each iteration and between opportunistic batches.
    /// Default none.
    pub max_time: Option<Duration>,
    /// Evaluate poll points on the rayon pool. Default true. Does not change the result.
    pub parallel: bool,
}

impl PatternSearchOptions {
    /// Default options for the box `lower ≤ x ≤ upper` (validated by [`PatternSearch::new`]).
    pub fn new(lower: Vec<i64>, upper: Vec<i64>) -> Self {
        let n = lower.len().max(1);
        Self {
            scale: vec![1; lower.len()],
            lower,
            upper,
            initial_mesh_size: 1,
            expansion_factor: 2.0,
            contraction_factor: 0.5,
            mesh_tolerance: 1.0,
            polling: Polling::Opportunistic,
            batch_size: 4,
            max_evaluations: 2000 * n,
            max_iterations: 100 * n,
            max_time: None,
            parallel: true,
        }
    }

    /// Checks every option; the error names the offending one.
    fn validate(&self) -> Result<(), TuningError> {
        validate_bounds(&self.lower, &self.upper)?;
        if self.initial_mesh_size < 1 {
            return Err(TuningError::InvalidInitialMesh {
                value: self.initial_mesh_size,
            });
        }
        if !(self.expansion_factor.is_finite() && self.expansion_factor >= 1.0) {
            return Err(TuningError::InvalidExpansionFactor {
                value: self.expansion_factor,
            });
        }
        if !(self.contraction_factor > 0.0 && self.contraction_factor < 1.0) {
            return Err(TuningError::InvalidContractionFactor {
                value: self.contraction_factor,
            });
        }
        if self.scale.len() != self.lower.len() {
            return Err(TuningError::InvalidOption {
                option: "scale",
                value: self.scale.len() as f64,
                requirement: "needs one entry per variable",
            });
        }
        if let Some(&bad) = self.scale.iter().find(|&&k| k < 1) {
            return Err(TuningError::InvalidOption {
                option: "scale",
                value: bad as f64,
                requirement: "every entry must be at least 1",
            });
        }
        let finest = self.scale.iter().copied().max().unwrap_or(1) as f64;
        if !(self.mesh_tolerance.is_finite() && self.mesh_tolerance * finest >= 1.0) {
            return Err(TuningError::InvalidMeshTolerance {
                value: self.mesh_tolerance,
            });
        }
        require_positive("batch_size", self.batch_size)?;
        require_positive("max_evaluations", self.max_evaluations)?;
        Ok(())
    }
}

/// A validated generalised pattern search.
#[derive(Debug, Clone, PartialEq)]
pub struct PatternSearch {
    options: PatternSearchOptions,
}

/// The result of one poll.
struct PollOutcome {
    /// The accepted point and its cost, if the poll succeeded.
    improvement: Option<(Vec<i64>, f64)>,
    /// Whether a budget cut the poll short (then a failure does not contract the mesh).
    truncated: bool,
}

impl PatternSearch {
    /// Validates `options` and builds the search.
    pub fn new(options: PatternSearchOptions) -> Result<Self, TuningError> {
        options.validate()?;
        Ok(Self { options })
    }

    /// Minimises `objective` from `x0`; `observer` sees iteration 0 (the start) and then every
    /// iteration. A non-finite cost counts as +∞. Points outside the bounds are never evaluated.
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

    /// The feasible points of the positive basis 2N scaled by the steps ⌊mesh·scaleᵢ⌋, in
    /// poll order `+e₁ … +e_N, −e₁ … −e_N`; infeasible points (and overflowing ones) and
    /// variables of step 0 are left out.
    fn poll_set(&self, x: &[i64], mesh: f64) -> Vec<Vec<i64>> {
        let n = x.len();
        let mut points = Vec::with_capacity(2 * n);
        for direction in 0..2 * n {
            let i = direction % n;
            // `as` saturates, so a huge mesh gives a huge step whose points are all infeasible.
            let step = (mesh * self.options.scale[i] as f64).floor() as i64;
            if step < 1 {
                continue;
            }
            let moved = if direction < n {
                x[i].checked_add(step)
            } else {
                x[i].checked_sub(step)
            };
            if let Some(v) =
                moved.filter(|v| (self.options.lower[i]..=self.options.upper[i]).contains(v))
            {
                let mut p = x.to_vec();
                p[i] = v;
                points.push(p);
            }
        }
        points
    }

    /// Evaluates all feasible poll points (as many new ones as the budget allows, in poll
    /// order) and returns the best strictly improving one, the first in poll order on ties.
    fn poll_complete(
        &self,
        cache: &mut EvaluationCache,
        poll: &[Vec<i64>],
        fx: f64,
    ) -> PollOutcome {
        let remaining = cache.remaining();
        let new: Vec<Vec<i64>> = poll
            .iter()
            .filter(|p| !cache.contains(p))
            .cloned()
            .collect();
        let truncated = new.len() > remaining;
        cache.evaluate_new(
            new.into_iter().take(remaining).collect(),
            self.options.parallel,
        );
        let mut best: Option<(usize, f64)> = None;
        for (k, p) in poll.iter().enumerate() {
            if let Some(c) = cache.get(p) {
                if c < best.map_or(fx, |(_, b)| b) {
                    best = Some((k, c));
                }
            }
        }
        PollOutcome {
            improvement: best.map(|(k, c)| (poll[k].clone(), c)),
            truncated,
        }
    }

    /// Walks the poll set in order, evaluating batches of up to `batch_size` new points, and
    /// returns the first strictly improving point in poll order.
    fn poll_opportunistic(
        &self,
        cache: &mut EvaluationCache,
        poll: &[Vec<i64>],
        fx: f64,
    ) -> PollOutcome {
        let mut next = 0;
        while next < poll.len() {
            if next > 0 && cache.out_of_time() {
                return PollOutcome {
                    improvement: None,
                    truncated: true,
                };
            }
            let capacity = self.options.batch_size.min(cache.remaining());
            let first = next;
            let mut new = Vec::with_capacity(capacity);
            while next < poll.len() {
                if !cache.contains(&poll[next]) {
                    if new.len() == capacity {
                        break;
                    }
                    new.push(poll[next].clone());
                }
                next += 1;
            }
            cache.evaluate_new(new, self.options.parallel);
            for p in &poll[first..next] {
                if let Some(c) = cache.get(p).filter(|&c| c < fx) {
                    return PollOutcome {
                        improvement: Some((p.clone(), c)),
                        truncated: false,
                    };
                }
            }
            if next < poll.len() && capacity < self.options.batch_size {
                // The evaluation budget stopped the batch before the poll set was exhausted.
                return PollOutcome {
                    improvement: None,
                    truncated: true,
                };
            }
        }
        PollOutcome {
            improvement: None,
            truncated: false,
        }
    }
}

/// The state of a pattern search: the current (best) point, its cost and the mesh size.
#[derive(Debug, Clone, PartialEq)]
pub struct PollState {
    x: Vec<i64>,
    fx: f64,
    mesh: f64,
}

impl Solver for PatternSearch {
    type State = PollState;

    fn name(&self) -> &'static str {
        "pattern-search"
    }

    fn lower_bounds(&self) -> &[i64] {
        &self.options.lower
    }

    fn upper_bounds(&self) -> &[i64] {
        &self.options.upper
    }

    fn budget(&self) -> Budget {
        Budget {
            max_iterations: self.options.max_iterations,
            max_evaluations: self.options.max_evaluations,
            max_time: self.options.max_time,
            ..Budget::default()
        }
    }

    fn init(&self, cache: &mut EvaluationCache<'_>, x0: &[i64]) -> PollState {
        PollState {
            x: x0.to_vec(),
            fx: cache.cost(x0),
            mesh: self.options.initial_mesh_size as f64,
        }
    }

    /// One poll around the current point: move to an improving point and expand the mesh,
    /// or contract it after a failed poll (not after one that the budget cut short).
    fn step(&self, cache: &mut EvaluationCache<'_>, state: &mut PollState) {
        let o = &self.options;
        let poll = self.poll_set(&state.x, state.mesh);
        let outcome = match o.polling {
            Polling::Complete => self.poll_complete(cache, &poll, state.fx),
            Polling::Opportunistic => self.poll_opportunistic(cache, &poll, state.fx),
        };
        match outcome.improvement {
            Some((x, fx)) => {
                state.x = x;
                state.fx = fx;
                state.mesh *= o.expansion_factor;
            }
            None if !outcome.truncated => state.mesh *= o.contraction_factor,
            None => {}
        }
    }

    fn progress<'s>(&self, state: &'s PollState) -> Progress<'s> {
        Progress {
            best_x: &state.x,
            best_cost: state.fx,
            measure: state.mesh,
            converged: (state.mesh < self.options.mesh_tolerance)
                .then_some(StopReason::MeshBelowTolerance),
        }
    }
}
