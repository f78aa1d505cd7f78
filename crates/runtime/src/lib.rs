//! Config, closed-loop simulation, experiments, metrics and iceoryx2 processes.
//!
//! Figures of runs are drawn by the application (the `stewart` package), not here.
//!
//! Components are composed from a TOML config (SPEC §8) whose `type` keys select
//! implementations registered with typetag: [`plant::PlantConfig`],
//! [`reference::ReferenceConfig`], [`controller::ControllerConfig`] and
//! [`controller::SchedulerConfig`].

pub mod component;
pub mod config;
pub mod controller;
mod errors;
pub mod execute;
pub mod experiment;
pub mod input;
#[cfg(feature = "ipc")]
pub mod ipc;
pub mod log_reader;
pub mod messages;
pub mod metrics;
pub mod montecarlo;
pub mod names;
pub mod plant;
pub mod reference;
pub mod run_dir;
pub mod signals;
pub mod sim;
pub mod trajectory;
pub mod tune;

pub use errors::{ConfigError, RuntimeError};
pub use typetag;
