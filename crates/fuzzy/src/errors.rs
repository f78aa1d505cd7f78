//! Typed errors of the fuzzy crate: building/evaluating systems and reading `.fis` files.
//!
//! Offending input quoted in a message is cut to [`QUOTE_CHARS`] characters.

use std::borrow::Cow;
use std::path::PathBuf;

/// Most characters of offending input quoted in an error message.
pub const QUOTE_CHARS: usize = 200;

/// `text` cut to [`QUOTE_CHARS`] characters, with `…` marking a cut.
pub fn clip(text: &str) -> Cow<'_, str> {
    match text.char_indices().nth(QUOTE_CHARS) {
        None => Cow::Borrowed(text),
        Some((end, _)) => Cow::Owned(format!("{}…", &text[..end])),
    }
}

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
    /// The inference produced a NaN or infinite output (it overflowed).
    #[error("output {index} is not finite ({value}): the inference overflowed")]
    NonFiniteOutput {
        /// Index of the output.
        index: usize,
        /// The value computed.
        value: f64,
    },
    /// A size exceeds its limit in [`crate::limits`].
    #[error("{what} = {value} exceeds the limit of {limit}")]
    TooLarge {
        /// What was counted, e.g. `inputs`.
        what: &'static str,
        /// The size asked for.
        value: usize,
        /// The limit.
        limit: usize,
    },
    /// A system, variable or MF name that a `.fis` file cannot hold.
    #[error("name '{}' {reason}", clip(name))]
    InvalidName {
        /// The name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// A variable range is not an interval lo < hi with |lo|, |hi| ≤
    /// [`MAX_ABS_VALUE`](crate::limits::MAX_ABS_VALUE).
    #[error(
        "variable '{}': range [{lo}, {hi}] must be finite with lo < hi and |lo|, |hi| <= {:e}",
        clip(variable),
        crate::limits::MAX_ABS_VALUE
    )]
    InvalidRange {
        /// Variable name.
        variable: String,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// A membership function has parameters MATLAB would reject (or that give NaN).
    #[error("membership function '{}' ({kind}): {reason}", clip(mf))]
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
        "variable '{}': membership function '{}' of type {kind} is not allowed in a {context}",
        clip(variable),
        clip(mf)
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
    #[error("variable '{}' has no membership functions", clip(variable))]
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
    #[error("unknown {kind} '{}' (expected one of: {expected})", clip(name))]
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
///
/// Displayed as `FILE:LINE: reason`, `FILE: reason` (line 0), `line LINE: reason` or `reason`
/// (no file, line 0).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{reason}", location(path.as_deref(), *line))]
pub struct FisFileError {
    /// The file, when the text came from one.
    pub path: Option<PathBuf>,
    /// 1-based line number of the problem (0: the file as a whole, e.g. I/O or a missing section).
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

/// The `FILE:LINE: ` prefix of a [`FisFileError`].
fn location(path: Option<&std::path::Path>, line: usize) -> String {
    match (path, line) {
        (Some(p), 0) => format!("{}: ", p.display()),
        (Some(p), l) => format!("{}:{l}: ", p.display()),
        (None, 0) => String::new(),
        (None, l) => format!("line {l}: "),
    }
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
