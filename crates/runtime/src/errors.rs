//! Errors of the runtime: config problems (with the key path) and run-time failures.

use std::path::PathBuf;

/// A problem with a config: where (the key path, e.g. `controller.scheduler.gamma_fis`) and what.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct ConfigError {
    /// Dotted key path into the config (`file` for problems with the file as a whole).
    pub path: String,
    /// What is wrong.
    pub message: String,
}

impl ConfigError {
    /// An error at `path`.
    ///
    /// Offending input quoted in the path or the message is cut to about 200 characters
    /// (see [`crate::input::QUOTE_LINE_CHARS`]).
    pub fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            path: crate::input::clip_lines(path.into()),
            message: crate::input::clip_lines(message.into()),
        }
    }

    /// The same error with `prefix.` put in front of its path.
    pub fn within(mut self, prefix: &str) -> Self {
        self.path = if self.path.is_empty() {
            prefix.to_string()
        } else {
            format!("{prefix}.{}", self.path)
        };
        self
    }
}

/// A step time k·dt for messages: rounded to 1 ns, so 2.046 prints as `2.046`, not
/// `2.0460000000000003`.
pub fn step_time(t: f64) -> f64 {
    (t * 1e9).round() / 1e9
}

/// Why a run could not go on.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    /// The config is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The controller failed (singular Jacobian, non-finite values, ...).
    #[error("controller failed at t = {} s: {source}", step_time(*t))]
    Controller {
        /// Time of the failing step, s.
        t: f64,
        /// The controller's error.
        source: stewart_smc::SmcError,
    },
    /// The controller's state estimator failed (forward kinematics of the measured legs did
    /// not converge, or jumped implausibly far).
    #[error("state estimator failed at t = {} s: {source}", step_time(*t))]
    Estimator {
        /// Time of the failing step, s.
        t: f64,
        /// The estimator's error.
        source: stewart_kinematics::EstimatorError,
    },
    /// The plant model failed (non-finite state, unreachable pose, ...).
    #[error("plant failed at t = {} s: {source}", step_time(*t))]
    Plant {
        /// Time of the failing step, s.
        t: f64,
        /// The plant's error.
        source: stewart_dynamics::DynamicsError,
    },
    /// Plant and controller were started from different configs.
    #[error(
        "config mismatch: the plant runs config {plant:016x} but the controller {controller:016x}; start both from the same file"
    )]
    ConfigMismatch {
        /// Hash of the plant's config.
        plant: u64,
        /// Hash of the controller's config.
        controller: u64,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Anything else, with a message.
    #[error("{0}")]
    Other(String),
}

impl RuntimeError {
    /// Wraps an I/O error with the file it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_times_print_without_float_noise() {
        let t = 2046.0 * 0.001;
        assert_eq!(format!("{t}"), "2.0460000000000003");
        assert_eq!(format!("{}", step_time(t)), "2.046");
        assert_eq!(step_time(0.0), 0.0);
        assert_eq!(step_time(1e-3), 1e-3);
    }
}
