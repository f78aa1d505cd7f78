//! Generalised pattern search over bounded integer vectors and rule-consequent tuning problems.
//!
//! The crate knows nothing of robots: it minimises a black-box cost over an integer box
//! ([`PatternSearch`], [`SimulatedAnnealing`]: each a [`Solver`] that says what one iteration
//! does, run by the one [`Executor`], which owns the loop, the [`Budget`] and the observers
//! that may stop it, and each an [`Optimizer`] behind a trait object), encodes the 25 (or 50)
//! rule consequents of 5×5 fuzzy rule tables as such a vector ([`RuleConsequentProblem`]),
//! and those of any single-output fuzzy systems, with their output-range tops as continuous
//! variables on a fine grid ([`FisProblem`]),
//! and offers the quadratic tracking cost of the paper as an allocation-free accumulator
//! ([`QuadraticCost`]). The closed-loop simulation that produces the cost lives elsewhere.
//!
//! ```
//! use stewart_tuning::{IterationRecord, PatternSearch, RuleConsequentProblem, Start, System};
//!
//! // Tune the 25 Γ consequents against a stand-in cost (the runtime uses a closed-loop run).
//! let problem = RuleConsequentProblem::new(System::Gamma);
//! let cost = |x: &[i64]| x.iter().map(|&c| ((c - 4) * (c - 4)) as f64).sum::<f64>();
//! let search = PatternSearch::new(problem.search_options())?;
//! let mut rows = Vec::new();
//! let result = search.minimize(cost, &problem.start(Start::AllMedium), &mut |r: &IterationRecord| {
//!     rows.push((r.iteration, r.best_cost));
//! })?;
//! let tables = problem.decode(&result.best_x)?;
//! assert_eq!(tables.gamma, Some([[4; 5]; 5]));
//! assert_eq!(rows.first(), Some(&(0, 25.0)));
//! assert_eq!(result.best_cost, 0.0);
//! # Ok::<(), stewart_tuning::TuningError>(())
//! ```

mod annealing;
mod bounds;
mod cost;
mod errors;
mod evaluation;
mod executor;
mod fis_consequents;
mod history;
mod optimizer;
mod output_range;
mod pattern_search;
mod random;
mod rule_consequents;

pub use annealing::{SimulatedAnnealing, SimulatedAnnealingOptions};
pub use cost::{CostWeights, QuadraticCost};
pub use errors::TuningError;
pub use evaluation::{BatchObjective, EvaluationCache, Evaluator, Objective, sanitize_cost};
pub use executor::{Budget, Control, Executor, Observe, Progress, Solver};
pub use fis_consequents::{FisProblem, RANGE_TICKS_PER_UNIT, RangeBounds};
pub use history::{IterationRecord, SearchResult, StopReason, write_history_csv};
pub use optimizer::Optimizer;
pub use output_range::with_output_top;
pub use pattern_search::{PatternSearch, PatternSearchOptions, Polling};
pub use rule_consequents::{
    FuzzySystems, RuleConsequentProblem, RuleTable, RuleTables, Start, System,
};
