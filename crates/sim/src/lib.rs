//! The closed loop of stewart: the plant and controller sides of a run, the messages between
//! them, the trajectory log and its one reader, run folders, metrics and signal handling.
//!
//! A run is built from a [`stewart_config::config::RunConfig`]; [`sim::run_loop`] steps it
//! and hands every row to an [`observer::RunObserver`], which may end it with a typed
//! [`observer::Stop`]. Experiments and processes are
//! the crates above (`stewart-experiment`, `stewart-ipc`).

pub mod data_file;
mod errors;
pub mod log_reader;
pub mod messages;
pub mod metrics;
pub mod observer;
pub mod outputs;
pub mod run_dir;
pub mod signals;
pub mod sim;
pub mod trajectory;

pub use errors::RuntimeError;
pub use stewart_config::{ConfigError, step_time};
