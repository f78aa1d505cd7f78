//! Why a run could not go on: config problems, the failures of its components, files.

use std::path::PathBuf;

use stewart_config::{ConfigError, step_time};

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
    /// A leg left its stroke with a failing end stop (SPEC §13 `stop = "fail"`): the message
    /// is the stop's own, `end stop: leg i at l m, t = T s`.
    #[error("{source}")]
    EndStop {
        /// Time of the step whose state is outside the stroke, s.
        t: f64,
        /// The plant's [`stewart_dynamics::DynamicsError::EndStop`].
        source: stewart_dynamics::DynamicsError,
    },
    /// The safety supervisor stopped the run (SPEC §13 `[controller.safety]`): the message is
    /// `safety stop: <channel> at v, outside [min, max], t = T s`.
    #[error("{0}")]
    SafetyStop(stewart_smc::SafetyStop),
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
