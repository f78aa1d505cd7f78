//! The common interface of the integer-box optimisers, as trait objects: every [`Solver`]
//! run by the [`Executor`] within its own budget.

use crate::errors::TuningError;
use crate::evaluation::Objective;
use crate::executor::{Executor, Observe, Solver};
use crate::history::SearchResult;

/// A minimiser over a bounded integer box.
pub trait Optimizer {
    /// A short name for reports (`pattern-search`, `simulated-annealing`).
    fn name(&self) -> &'static str;

    /// The lower bounds of the box.
    fn lower_bounds(&self) -> &[i64];

    /// The upper bounds of the box.
    fn upper_bounds(&self) -> &[i64];

    /// Minimises `objective` from `x0` within the optimiser's budget, showing `observer`
    /// every iteration (and iteration 0, the start); the observer's `Stop` ends the search
    /// with its reason. Never evaluates outside the bounds.
    fn optimize(
        &self,
        objective: Objective<'_>,
        x0: &[i64],
        observer: &mut dyn Observe,
    ) -> Result<SearchResult, TuningError>;
}

impl<S: Solver> Optimizer for S {
    fn name(&self) -> &'static str {
        Solver::name(self)
    }

    fn lower_bounds(&self) -> &[i64] {
        Solver::lower_bounds(self)
    }

    fn upper_bounds(&self) -> &[i64] {
        Solver::upper_bounds(self)
    }

    fn optimize(
        &self,
        objective: Objective<'_>,
        x0: &[i64],
        observer: &mut dyn Observe,
    ) -> Result<SearchResult, TuningError> {
        Executor::new(self.budget())
            .observe(observer)
            .run(self, objective, x0)
    }
}
