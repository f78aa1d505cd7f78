//! The one optimiser loop: an [`Executor`] runs any [`Solver`] step by step, in the manner of
//! argmin's executor.
//!
//! The executor owns what every search shares: the start point's check and evaluation, the
//! iteration count, the budget ([`Budget`]: iterations, objective calls, wall time and stall
//! iterations), the evaluation cache, one record per iteration (iteration 0 is the start),
//! the observers and the [`StopReason`]. A solver only says what one iteration does.
//!
//! After the start and after every step the executor makes the iteration's record, shows it
//! to every observer, and then stops on the first of: an observer's [`Control::Stop`], the
//! solver's own convergence, the iteration budget, the evaluation budget, the time budget,
//! the stall budget. Budgets are checked between steps; a step that needs them within
//! itself (a poll cut short by the budget) reads them from the [`EvaluationCache`].

use std::time::{Duration, Instant};

use crate::bounds::validate_start;
use crate::errors::TuningError;
use crate::evaluation::{EvaluationCache, Evaluator, Objective};
use crate::history::{IterationRecord, SearchResult, StopReason};

/// What an observer decides after seeing a record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Control {
    /// Go on with the next step.
    Continue,
    /// End the search now, with this reason.
    Stop(StopReason),
}

/// Sees every record of a search (iteration 0 first) and decides whether it goes on.
///
/// Every closure `FnMut(&IterationRecord)` is an observer that only watches.
pub trait Observe {
    /// Called once per record, after the iteration it describes.
    fn observe(&mut self, record: &IterationRecord) -> Control;
}

impl<F: FnMut(&IterationRecord)> Observe for F {
    fn observe(&mut self, record: &IterationRecord) -> Control {
        self(record);
        Control::Continue
    }
}

/// The limits of a search. [`Budget::default`] has none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Budget {
    /// Steps after the start.
    pub max_iterations: usize,
    /// Objective calls; the start point is always evaluated and counts.
    pub max_evaluations: usize,
    /// Wall time from the start of the search, checked before each step.
    pub max_time: Option<Duration>,
    /// Steps in a row that do not lower the best cost.
    pub max_stall_iterations: usize,
}

impl Default for Budget {
    fn default() -> Self {
        Self {
            max_iterations: usize::MAX,
            max_evaluations: usize::MAX,
            max_time: None,
            max_stall_iterations: usize::MAX,
        }
    }
}

/// Where a solver's state stands: what the executor records after the start and each step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress<'s> {
    /// The best point found so far.
    pub best_x: &'s [i64],
    /// Its sanitised cost.
    pub best_cost: f64,
    /// The solver's own measure, recorded as [`IterationRecord::mesh_size`]: pattern
    /// search's mesh size, annealing's temperature, each for the next step.
    pub measure: f64,
    /// The solver's own reason to stop before another step (pattern search: the mesh is
    /// below its tolerance); it comes before every budget.
    pub converged: Option<StopReason>,
}

/// A minimiser over a bounded integer box that says what one iteration does; the
/// [`Executor`] runs the loop.
pub trait Solver {
    /// Everything a run changes (current point, mesh, temperature, random state).
    type State;

    /// A short name for reports (`pattern-search`, `simulated-annealing`).
    fn name(&self) -> &'static str;

    /// The lower bounds of the box.
    fn lower_bounds(&self) -> &[i64];

    /// The upper bounds of the box.
    fn upper_bounds(&self) -> &[i64];

    /// The budget the solver's options ask for, which `minimize` and `Optimizer::optimize`
    /// run with.
    fn budget(&self) -> Budget;

    /// The state at the start `x0` (inside the bounds), evaluated through `cache`.
    fn init(&self, cache: &mut EvaluationCache<'_>, x0: &[i64]) -> Self::State;

    /// One iteration: evaluates candidates through `cache` (never outside the bounds, and
    /// no new point once `cache.remaining()` is 0) and updates `state`.
    fn step(&self, cache: &mut EvaluationCache<'_>, state: &mut Self::State);

    /// Where `state` stands.
    fn progress<'s>(&self, state: &'s Self::State) -> Progress<'s>;
}

/// Runs a [`Solver`] within a [`Budget`], showing every record to its observers.
pub struct Executor<'o> {
    budget: Budget,
    observers: Vec<&'o mut dyn Observe>,
}

impl<'o> Executor<'o> {
    /// An executor of `budget`, without observers.
    pub fn new(budget: Budget) -> Self {
        Self {
            budget,
            observers: Vec::new(),
        }
    }

    /// Adds an observer; observers see each record in the order they were added, all of
    /// them, and the first `Stop` gives the reason.
    pub fn observe(mut self, observer: &'o mut dyn Observe) -> Self {
        self.observers.push(observer);
        self
    }

    /// Minimises `objective` with `solver` from `x0`. Fails only if `x0` is not a point of
    /// the solver's box. Never evaluates outside the bounds.
    pub fn run<S: Solver + ?Sized>(
        self,
        solver: &S,
        objective: Objective<'_>,
        x0: &[i64],
    ) -> Result<SearchResult, TuningError> {
        self.run_with(solver, Evaluator::Each(objective), x0)
    }

    /// [`Self::run`] with the points evaluated by `evaluator`: a [`Evaluator::Batch`] gets
    /// each of the solver's parallel evaluations as one call, and the search is the same.
    pub fn run_with<S: Solver + ?Sized>(
        mut self,
        solver: &S,
        objective: Evaluator<'_>,
        x0: &[i64],
    ) -> Result<SearchResult, TuningError> {
        validate_start(solver.lower_bounds(), solver.upper_bounds(), x0)?;
        let b = self.budget;
        let started = Instant::now();
        let mut cache = EvaluationCache::new(objective, b.max_evaluations, b.max_time, started);
        let mut state = solver.init(&mut cache, x0);
        let mut history = Vec::new();
        let mut iteration = 0;
        let mut stall = 0;
        let stop_reason = loop {
            let p = solver.progress(&state);
            let record = IterationRecord {
                iteration,
                evaluations: cache.evaluations(),
                best_cost: p.best_cost,
                mesh_size: p.measure,
                best_x: p.best_x.to_vec(),
            };
            let decision = self.show(&record);
            history.push(record);
            if let Some(reason) = decision.or(p.converged) {
                break reason;
            }
            if iteration >= b.max_iterations {
                break StopReason::MaxIterations;
            }
            if cache.evaluations() >= b.max_evaluations {
                break StopReason::MaxEvaluations;
            }
            if cache.out_of_time() {
                break StopReason::MaxTime;
            }
            if stall >= b.max_stall_iterations {
                break StopReason::Stalled;
            }
            let before = p.best_cost;
            iteration += 1;
            solver.step(&mut cache, &mut state);
            if solver.progress(&state).best_cost < before {
                stall = 0;
            } else {
                stall += 1;
            }
        };
        let p = solver.progress(&state);
        Ok(SearchResult {
            best_x: p.best_x.to_vec(),
            best_cost: p.best_cost,
            evaluations: cache.evaluations(),
            iterations: iteration,
            stop_reason,
            history,
            elapsed: started.elapsed(),
        })
    }

    /// Shows `record` to every observer; the first stop's reason, if one says stop.
    fn show(&mut self, record: &IterationRecord) -> Option<StopReason> {
        let mut stop = None;
        for o in &mut self.observers {
            if let Control::Stop(reason) = o.observe(record) {
                stop = stop.or(Some(reason));
            }
        }
        stop
    }
}
