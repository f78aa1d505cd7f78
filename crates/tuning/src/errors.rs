//! Typed errors of the tuning crate.

use thiserror::Error;

/// Everything that can go wrong when building an optimiser, running it, or encoding a problem.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TuningError {
    /// The lower and upper bound vectors have different lengths.
    #[error("bounds have different lengths: lower has {lower}, upper has {upper}")]
    BoundsLengthMismatch {
        /// Length of the lower-bound vector.
        lower: usize,
        /// Length of the upper-bound vector.
        upper: usize,
    },
    /// The bounds describe a zero-dimensional problem.
    #[error("bounds are empty: a search needs at least one variable")]
    EmptyBounds,
    /// A lower bound lies above its upper bound.
    #[error("lower bound {lower} is above upper bound {upper} for variable {index}")]
    LowerAboveUpper {
        /// Variable index.
        index: usize,
        /// Its lower bound.
        lower: i64,
        /// Its upper bound.
        upper: i64,
    },
    /// The start point has the wrong number of variables.
    #[error("start point has {got} variables, the bounds have {expected}")]
    StartLengthMismatch {
        /// Number of variables of the bounds.
        expected: usize,
        /// Number of variables of the start point.
        got: usize,
    },
    /// A start coordinate lies outside its bounds.
    #[error("start point x0[{index}] = {value} is outside its bounds [{lower}, {upper}]")]
    StartOutsideBounds {
        /// Variable index.
        index: usize,
        /// The offending start value.
        value: i64,
        /// Its lower bound.
        lower: i64,
        /// Its upper bound.
        upper: i64,
    },
    /// The initial mesh size is below one (integer steps need a mesh of at least 1).
    #[error("initial_mesh_size must be at least 1, got {value}")]
    InvalidInitialMesh {
        /// The rejected value.
        value: i64,
    },
    /// The mesh tolerance is not a finite number of at least 1.
    #[error(
        "mesh_tolerance must be finite and at least 1 / max(scale) (1 for integer variables), got {value}"
    )]
    InvalidMeshTolerance {
        /// The rejected value.
        value: f64,
    },
    /// The expansion factor is not a finite number of at least 1.
    #[error("expansion_factor must be finite and at least 1, got {value}")]
    InvalidExpansionFactor {
        /// The rejected value.
        value: f64,
    },
    /// The contraction factor is not in the open interval (0, 1).
    #[error("contraction_factor must lie in (0, 1), got {value}")]
    InvalidContractionFactor {
        /// The rejected value.
        value: f64,
    },
    /// A count option (batch size, evaluation budget, ...) is zero where it must be positive.
    #[error("option `{option}` must be at least 1, got 0")]
    ZeroCount {
        /// Name of the option.
        option: &'static str,
    },
    /// A real-valued option is outside its admissible range.
    #[error("option `{option}` = {value} is invalid: {requirement}")]
    InvalidOption {
        /// Name of the option.
        option: &'static str,
        /// The rejected value.
        value: f64,
        /// What the option must satisfy.
        requirement: &'static str,
    },
    /// A rule-consequent vector has the wrong length for its system.
    #[error("a consequent vector for system {system} needs {expected} entries, got {got}")]
    ConsequentLengthMismatch {
        /// Name of the system (`alpha`, `gamma`, `both`).
        system: &'static str,
        /// Required length (25 or 50).
        expected: usize,
        /// Supplied length.
        got: usize,
    },
    /// A rule-consequent index is outside 1..=5.
    #[error("consequent {index} = {value} is outside 1..=5")]
    ConsequentOutOfRange {
        /// Position in the consequent vector (or row-major table index).
        index: usize,
        /// The offending value.
        value: i64,
    },
    /// A table needed by the chosen system is missing.
    #[error("system {system} needs the {table} table, which is missing")]
    MissingTable {
        /// Name of the system (`alpha`, `gamma`, `both`).
        system: &'static str,
        /// Name of the missing table (`alpha` or `gamma`).
        table: &'static str,
    },
    /// A cost weight is negative or not finite.
    #[error("cost weight `{name}` must be finite and non-negative, got {value}")]
    InvalidWeight {
        /// Name of the weight (`w_e`, `w_edot`, `w_u`).
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A normalisation scale of the cost is not finite and positive.
    #[error("cost scale `{name}[{index}]` must be finite and positive, got {value}")]
    InvalidScale {
        /// Name of the scale (`e_scale`, `edot_scale`, `tau_max`).
        name: &'static str,
        /// Channel index (0 for the scalar `tau_max`).
        index: usize,
        /// The rejected value.
        value: f64,
    },
    /// A name (of a system, a start, ...) is not one of the accepted spellings.
    #[error("unknown {kind} `{name}`; expected one of: {expected}")]
    UnknownName {
        /// What was being named (`system`, `start`).
        kind: &'static str,
        /// The rejected spelling.
        name: String,
        /// The accepted spellings.
        expected: &'static str,
    },
    /// A fuzzy system is not of the paper's 5×5 shape, so it has no rule table.
    #[error("the {table} system is not a 5×5 rule table of the paper's shape")]
    NotARuleTable {
        /// Which system (`alpha` or `gamma`).
        table: &'static str,
    },
    /// A fuzzy system cannot be tuned as it is (outputs, rules or consequents).
    #[error("the {system} system {reason}")]
    SystemShape {
        /// Which system.
        system: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The bounds of a tuned output range do not fit the system.
    #[error("output range of the {system} system: {reason}")]
    RangeBounds {
        /// Which system.
        system: String,
        /// What is wrong.
        reason: String,
    },
    /// Building a fuzzy system from a table failed.
    #[error(transparent)]
    Fuzzy(#[from] stewart_fuzzy::FuzzyError),
}
