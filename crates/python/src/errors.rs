//! The exception classes of `stewart` and the mapping of the crates' errors onto them.

use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use stewart_sim::RuntimeError;

create_exception!(
    stewart,
    ConfigError,
    PyValueError,
    "A config is invalid; the message is the command line's: `key.path: what is wrong`."
);
create_exception!(
    stewart,
    FisError,
    PyValueError,
    "A fuzzy system (.fis text) is invalid or cannot be evaluated."
);
create_exception!(
    stewart,
    SimulationError,
    PyRuntimeError,
    "A run could not be set up or written (not a failure inside a run: see `Run.reason`)."
);

/// A config error as `stewart.ConfigError` with the command line's message.
pub fn config_error(e: stewart_config::ConfigError) -> PyErr {
    ConfigError::new_err(e.to_string())
}

/// A run-level error as the matching exception class.
pub fn runtime_error(e: RuntimeError) -> PyErr {
    match e {
        RuntimeError::Config(c) => config_error(c),
        RuntimeError::Io { .. } => PyOSError::new_err(e.to_string()),
        other => SimulationError::new_err(other.to_string()),
    }
}

/// A fuzzy-system error as `stewart.FisError`.
pub fn fis_error(e: impl std::fmt::Display) -> PyErr {
    FisError::new_err(e.to_string())
}
