//! Typed errors of the fuzzy crate: building/evaluating systems and reading `.fis` files.

use std::path::PathBuf;

/// An error while building or evaluating a fuzzy inference system.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FuzzyError {
    /// The input slice does not have one value per system input.
    #[error("expected {expected} inputs, got {got}")]
    InputCount {
        /// Inputs of the system.
        expected: usize,
        /// Length of the given slice.
        got: usize,
    },
    /// The output slice does not have one slot per system output.
    #[error("expected room for {expected} outputs, got {got}")]
    OutputCount {
        /// Outputs of the system.
        expected: usize,
        /// Length of the given slice.
        got: usize,
    },
    /// An input value is NaN or infinite.
    #[error("input {index} is not finite ({value})")]
    NonFiniteInput {
        /// Index of the input.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A system, variable or MF name that a `.fis` file cannot hold.
    #[error("name '{name}' {reason}")]
    InvalidName {
        /// The name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// A variable range is not a finite interval with lo < hi.
    #[error("variable '{variable}': range [{lo}, {hi}] must be finite with lo < hi")]
    InvalidRange {
        /// Variable name.
        variable: String,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// A membership function has parameters MATLAB would reject (or that give NaN).
    #[error("membership function '{mf}' ({kind}): {reason}")]
    InvalidMembership {
        /// MF name.
        mf: String,
        /// MF type, e.g. `trimf`.
        kind: &'static str,
        /// Why the parameters are invalid.
        reason: String,
    },
    /// A membership function type is not allowed where it is used.
    #[error(
        "variable '{variable}': membership function '{mf}' of type {kind} is not allowed in a {context}"
    )]
    MembershipNotAllowed {
        /// Variable name.
        variable: String,
        /// MF name.
        mf: String,
        /// MF type.
        kind: &'static str,
        /// Where it was used, e.g. "mamdani output".
        context: &'static str,
    },
    /// A variable has no membership functions.
    #[error("variable '{variable}' has no membership functions")]
    NoMembershipFunctions {
        /// Variable name.
        variable: String,
    },
    /// The system has no inputs or no outputs.
    #[error("a fuzzy system needs at least one input and one output (has {inputs} and {outputs})")]
    EmptySystem {
        /// Number of inputs.
        inputs: usize,
        /// Number of outputs.
        outputs: usize,
    },
    /// A rule is malformed (wrong lengths, index out of range, bad weight).
    #[error("rule {rule}: {reason}")]
    InvalidRule {
        /// 1-based rule number.
        rule: usize,
        /// What is wrong.
        reason: String,
    },
    /// The defuzzification method does not fit the system type or its output sets.
    #[error("defuzzification '{method}' cannot be used here: {reason}")]
    IncompatibleDefuzz {
        /// Method name.
        method: String,
        /// Why not.
        reason: String,
    },
    /// A method name (AND, OR, implication, aggregation, defuzzification, type) is unknown.
    #[error("unknown {kind} '{name}' (expected one of: {expected})")]
    UnknownMethod {
        /// Which kind of method.
        kind: &'static str,
        /// The given name.
        name: String,
        /// Accepted names.
        expected: &'static str,
    },
    /// An output index is out of range.
    #[error("output {index} does not exist (the system has {count})")]
    NoSuchOutput {
        /// Requested index.
        index: usize,
        /// Number of outputs.
        count: usize,
    },
    /// A 5×5 rule table holds an index outside 1..=5.
    #[error("rule table entry [{row}][{col}] = {value} is outside 1..=5")]
    InvalidTableEntry {
        /// Row (e index, 0-based).
        row: usize,
        /// Column (ė index, 0-based).
        col: usize,
        /// The entry.
        value: u8,
    },
}

/// An error while reading or parsing a MATLAB `.fis` file: where (`line`, 1-based, 0 when
/// the whole file or I/O is concerned) and why (`reason`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{line}: {reason}", path.as_ref().map(|p| format!("{}:", p.display())).unwrap_or_else(|| "line ".to_string()))]
pub struct FisFileError {
    /// The file, when the text came from one.
    pub path: Option<PathBuf>,
    /// 1-based line number of the problem (0: the file as a whole, e.g. I/O or a missing section).
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

impl FisFileError {
    /// A parse error at `line`.
    pub fn at(line: usize, reason: impl Into<String>) -> Self {
        Self {
            path: None,
            line,
            reason: reason.into(),
        }
    }

    /// The same error, attributed to `path`.
    pub fn in_file(mut self, path: impl Into<PathBuf>) -> Self {
        self.path = Some(path.into());
        self
    }
}
