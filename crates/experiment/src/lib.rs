//! Experiments of stewart: scenario × controller grids run in parallel, Monte Carlo studies
//! over seeded draws (SPEC §10), and the tuning driver of the fuzzy systems.
//!
//! Every run goes through `stewart-sim`'s closed loop; this crate only decides which runs,
//! in what order, and what is written of them.

pub mod execute;
pub mod experiment;
pub mod montecarlo;
pub mod tune;

pub use stewart_sim::{ConfigError, RuntimeError};
