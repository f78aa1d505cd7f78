//! The evaluation cache of a search: every distinct point is evaluated once, optionally in
//! parallel, against the search's budget of evaluations and time.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use rayon::prelude::*;

/// Maps a raw objective value to the cost the optimisers compare: any non-finite value
/// (NaN, +∞ or −∞) becomes +∞, so a failed evaluation can never be chosen as an improvement.
#[inline]
pub fn sanitize_cost(cost: f64) -> f64 {
    if cost.is_finite() {
        cost
    } else {
        f64::INFINITY
    }
}

/// An objective as the optimisers take it: the cost of an integer point, callable from
/// several threads at once. Non-finite values are treated as +∞.
pub type Objective<'a> = &'a (dyn Fn(&[i64]) -> f64 + Sync);

/// An objective that evaluates several points at once: the costs of `points`, in their order
/// (for a scheduler that spreads one batch of a search over processes or machines). A result
/// of the wrong length counts as +∞ for the points it lacks. Non-finite values are +∞.
pub type BatchObjective<'a> = &'a dyn Fn(&[Vec<i64>]) -> Vec<f64>;

/// How a search evaluates its points: one at a time (in parallel on the rayon pool where the
/// solver asks for it), or a batch at a time through a [`BatchObjective`]. A solver's points
/// and batches are the same either way, so both give the same search.
#[derive(Clone, Copy)]
pub enum Evaluator<'a> {
    /// Point by point.
    Each(Objective<'a>),
    /// A batch (a solver's parallel evaluation) at a time.
    Batch(BatchObjective<'a>),
}

impl Evaluator<'_> {
    /// The sanitised costs of `points` (in parallel with `parallel` for [`Evaluator::Each`]).
    fn costs(&self, points: &[Vec<i64>], parallel: bool) -> Vec<f64> {
        match *self {
            Evaluator::Each(objective) if parallel && points.len() > 1 => points
                .par_iter()
                .map(|p| sanitize_cost(objective(p)))
                .collect(),
            Evaluator::Each(objective) => {
                points.iter().map(|p| sanitize_cost(objective(p))).collect()
            }
            Evaluator::Batch(batch) => {
                let mut costs: Vec<f64> = batch(points).into_iter().map(sanitize_cost).collect();
                costs.resize(points.len(), f64::INFINITY);
                costs
            }
        }
    }
}

/// The evaluations of one search: a cache of evaluated points, the count of real objective
/// calls and the budget they draw on (evaluations and wall time).
///
/// `evaluations` counts calls of the objective, which equals the number of distinct points
/// evaluated: a cache hit costs nothing and is not counted. The cache never refuses an
/// evaluation; a solver asks [`Self::remaining`] and [`Self::out_of_time`] before it spends.
pub struct EvaluationCache<'a> {
    objective: Evaluator<'a>,
    costs: HashMap<Vec<i64>, f64>,
    evaluations: usize,
    max_evaluations: usize,
    started: Instant,
    max_time: Option<Duration>,
}

impl<'a> EvaluationCache<'a> {
    /// An empty cache around `objective` with a budget of `max_evaluations` calls and
    /// `max_time` of wall time from `started`.
    pub(crate) fn new(
        objective: Evaluator<'a>,
        max_evaluations: usize,
        max_time: Option<Duration>,
        started: Instant,
    ) -> Self {
        Self {
            objective,
            costs: HashMap::new(),
            evaluations: 0,
            max_evaluations,
            started,
            max_time,
        }
    }

    /// Number of objective calls so far.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// Objective calls left in the budget (0 once it is used up).
    pub fn remaining(&self) -> usize {
        self.max_evaluations.saturating_sub(self.evaluations)
    }

    /// Whether the wall-time budget is used up.
    pub fn out_of_time(&self) -> bool {
        self.max_time
            .is_some_and(|limit| self.started.elapsed() >= limit)
    }

    /// The cached (sanitised) cost of `x`, if it was evaluated.
    pub fn get(&self, x: &[i64]) -> Option<f64> {
        self.costs.get(x).copied()
    }

    /// Whether `x` has been evaluated.
    pub fn contains(&self, x: &[i64]) -> bool {
        self.costs.contains_key(x)
    }

    /// The cost of `x`, evaluating it (and counting one evaluation) only on a cache miss.
    pub fn cost(&mut self, x: &[i64]) -> f64 {
        if let Some(c) = self.get(x) {
            return c;
        }
        let c = self.objective.costs(&[x.to_vec()], false)[0];
        self.costs.insert(x.to_vec(), c);
        self.evaluations += 1;
        c
    }

    /// Evaluates `points`, which the caller guarantees are distinct and not yet cached, and
    /// stores their costs. With `parallel` the points are spread over the rayon pool; the
    /// results are stored by position, so the outcome does not depend on the thread count.
    pub fn evaluate_new(&mut self, points: Vec<Vec<i64>>, parallel: bool) {
        if points.is_empty() {
            return;
        }
        let costs = self.objective.costs(&points, parallel);
        self.evaluations += points.len();
        for (p, c) in points.into_iter().zip(costs) {
            self.costs.insert(p, c);
        }
    }
}
