//! The evaluation cache: every distinct point is evaluated once, optionally in parallel.

use std::collections::HashMap;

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

/// Cache of evaluated points plus the count of real objective calls.
///
/// `evaluations` counts calls of the objective, which equals the number of distinct points
/// evaluated: a cache hit costs nothing and is not counted.
pub(crate) struct EvaluationCache<'a> {
    objective: &'a (dyn Fn(&[i64]) -> f64 + Sync),
    costs: HashMap<Vec<i64>, f64>,
    evaluations: usize,
    parallel: bool,
}

impl<'a> EvaluationCache<'a> {
    /// An empty cache around `objective`; `parallel` evaluates batches on the rayon pool.
    pub(crate) fn new(objective: &'a (dyn Fn(&[i64]) -> f64 + Sync), parallel: bool) -> Self {
        Self {
            objective,
            costs: HashMap::new(),
            evaluations: 0,
            parallel,
        }
    }

    /// Number of objective calls so far.
    pub(crate) fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// The cached (sanitised) cost of `x`, if it was evaluated.
    pub(crate) fn get(&self, x: &[i64]) -> Option<f64> {
        self.costs.get(x).copied()
    }

    /// Whether `x` has been evaluated.
    pub(crate) fn contains(&self, x: &[i64]) -> bool {
        self.costs.contains_key(x)
    }

    /// The cost of `x`, evaluating it (and counting one evaluation) only on a cache miss.
    pub(crate) fn cost(&mut self, x: &[i64]) -> f64 {
        if let Some(c) = self.get(x) {
            return c;
        }
        let c = sanitize_cost((self.objective)(x));
        self.costs.insert(x.to_vec(), c);
        self.evaluations += 1;
        c
    }

    /// Evaluates `points`, which the caller guarantees are distinct and not yet cached, and
    /// stores their costs. In parallel mode the points are spread over the rayon pool; the
    /// results are stored by position, so the outcome does not depend on the thread count.
    pub(crate) fn evaluate_new(&mut self, points: Vec<Vec<i64>>) {
        let objective = self.objective;
        let costs: Vec<f64> = if self.parallel && points.len() > 1 {
            points
                .par_iter()
                .map(|p| sanitize_cost(objective(p)))
                .collect()
        } else {
            points.iter().map(|p| sanitize_cost(objective(p))).collect()
        };
        self.evaluations += points.len();
        for (p, c) in points.into_iter().zip(costs) {
            self.costs.insert(p, c);
        }
    }
}
