//! Config, closed-loop simulation, experiments, plots and iceoryx2 processes.

pub mod fis_surface;
pub mod ipc;
pub mod messages;
pub mod metrics;
pub mod plots;
pub mod trajectory;
