//! The run config of stewart (SPEC §8): TOML parsing with key-path errors, validation, the
//! config hash, and the composition of the components a run is made of.
//!
//! Components are composed from a TOML config whose `type` keys select implementations
//! registered with typetag: [`plant::PlantConfig`], [`reference::ReferenceConfig`],
//! [`controller::ControllerConfig`] and [`controller::SchedulerConfig`]. Building them is
//! the validation: [`config::RunConfig::components`] is the one construction path of a run.
//!
//! This crate knows no closed loop, file layout of a run, process or figure: those are the
//! crates above it (`stewart-sim`, `stewart-experiment`, `stewart-ipc`, the application).

pub mod body;
pub mod component;
pub mod config;
pub mod controller;
/// Numbers in messages at six significant digits ([`fmt::num`]).
pub use stewart_kinematics::fmt;
mod errors;
pub mod input;
pub mod key_path;
pub mod names;
pub mod plant;
pub mod reference;
pub mod safety;

pub use errors::{ConfigError, step_time};
pub use typetag;
