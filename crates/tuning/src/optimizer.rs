//! The common interface of the integer-box optimisers.

use crate::errors::TuningError;
use crate::history::{IterationRecord, SearchResult};

/// An objective as the optimisers take it: the cost of an integer point, callable from
/// several threads at once. Non-finite values are treated as +∞.
pub type Objective<'a> = &'a (dyn Fn(&[i64]) -> f64 + Sync);

/// A minimiser over a bounded integer box.
pub trait Optimizer {
    /// A short name for reports (`pattern-search`, `simulated-annealing`).
    fn name(&self) -> &'static str;

    /// The lower bounds of the box.
    fn lower_bounds(&self) -> &[i64];

    /// The upper bounds of the box.
    fn upper_bounds(&self) -> &[i64];

    /// Minimises `objective` from `x0`, calling `observer` after every iteration
    /// (and once for iteration 0, the start). Never evaluates outside the bounds.
    fn optimize(
        &self,
        objective: Objective<'_>,
        x0: &[i64],
        observer: &mut dyn FnMut(&IterationRecord),
    ) -> Result<SearchResult, TuningError>;
}
