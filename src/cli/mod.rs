//! One module per family of subcommands.

pub mod fis;
pub mod kinematics;
pub mod process;
pub mod sim;
pub mod tune;
