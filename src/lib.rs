//! stewart: fuzzy-enhanced sliding mode control of a Stewart-Gough platform.
//!
//! This facade re-exports the workspace crates and holds the application: the command line
//! as a library ([`cli`], so user binaries get every subcommand for their own components)
//! and the figures it draws ([`figures`]).

pub use stewart_config as config;
pub use stewart_dynamics as dynamics;
pub use stewart_experiment as experiment;
pub use stewart_fuzzy as fuzzy;
pub use stewart_identify as identify;
pub use stewart_ipc as ipc;
pub use stewart_kinematics as kinematics;
pub use stewart_sim as sim;
pub use stewart_smc as smc;
pub use stewart_tuning as tuning;

pub mod cli;
pub use stewart_figures as figures;
