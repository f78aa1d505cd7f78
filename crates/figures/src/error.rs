//! The one error type of figure code.

use std::fmt::Display;
use std::path::{Path, PathBuf};

/// Why a figure (or the data file written beside it) could not be produced.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// A folder or file could not be created or written.
    #[error("{}: {error}", path.display())]
    Io {
        /// The folder or file.
        path: PathBuf,
        /// The underlying I/O error.
        error: std::io::Error,
    },
    /// Drawing or encoding a figure failed.
    #[error("drawing {}: {message}", path.display())]
    Drawing {
        /// The figure file.
        path: PathBuf,
        /// The backend's error message.
        message: String,
    },
    /// No runs were given.
    #[error("no runs to plot")]
    NoRuns,
    /// A run has no rows.
    #[error("run `{run}` has no rows to plot")]
    EmptyRun {
        /// Name of the run.
        run: String,
    },
    /// A channel or actuator index is not in 0..6.
    #[error("channel or actuator index {index} is out of range 0..6")]
    IndexOutOfRange {
        /// The rejected index.
        index: usize,
    },
    /// A figure option is out of its valid range.
    #[error("invalid figure option `{option}`: {reason}")]
    InvalidOption {
        /// Name of the option.
        option: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A data file read by a figure (e.g. a trajectory log) is missing columns or has a
    /// malformed value.
    #[error("{}: {reason}", path.display())]
    BadInput {
        /// The file, with the line in `reason` where it applies.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A control surface cannot be sampled from this fuzzy system.
    #[error("control surface of '{fis}': {reason}")]
    Surface {
        /// Name of the fuzzy system.
        fis: String,
        /// What is wrong.
        reason: String,
    },
}

impl FigureError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, error: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            error,
        }
    }

    /// A drawing error of the figure `path`.
    pub fn drawing(path: &Path, error: impl Display) -> Self {
        Self::Drawing {
            path: path.to_path_buf(),
            message: error.to_string(),
        }
    }
}
