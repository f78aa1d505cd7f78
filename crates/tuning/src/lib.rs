//! Generalised pattern search over bounded integer vectors and rule-consequent tuning problems.
//!
//! The crate knows nothing of robots: it minimises a black-box cost over an integer box
//! ([`PatternSearch`], [`SimulatedAnnealing`], both [`Optimizer`]s), encodes the 25 (or 50)
//! rule consequents of 5×5 fuzzy rule tables as such a vector ([`RuleConsequentProblem`]),
//! and offers the quadratic tracking cost of the paper as an allocation-free accumulator
//! ([`QuadraticCost`]). The closed-loop simulation that produces the cost lives elsewhere.

mod annealing;
mod bounds;
mod cost;
pub mod errors;
mod evaluation;
mod history;
mod optimizer;
mod pattern_search;
mod random;
mod rule_consequents;

pub use annealing::{SimulatedAnnealing, SimulatedAnnealingOptions};
pub use cost::{CostWeights, QuadraticCost};
pub use errors::TuningError;
pub use evaluation::sanitize_cost;
pub use history::{IterationRecord, SearchResult, StopReason, write_history_csv};
pub use optimizer::{Objective, Optimizer};
pub use pattern_search::{PatternSearch, PatternSearchOptions, Polling};
pub use random::SplitMix64;
pub use rule_consequents::{
    FuzzySystems, RuleConsequentProblem, RuleTable, RuleTables, Start, System,
};
