//! Fitting the model to the machine (SPEC §11): dynamic identification of the payload body's
//! inertial parameters (and leg friction) from trajectory logs, and kinematic calibration of
//! the anchors and encoder offsets from tracker poses, both by least squares with faer.
//!
//! - [`dynamic::identify`]: the Newton–Euler equations at P, linear in
//!   π = [m, m c, I_P] (see [`stewart_dynamics::regressor`]), stacked over every control period.
//! - [`calibration::calibrate`]: Levenberg–Marquardt on ‖p + R bᵢ − aᵢ‖ + δᵢ − l_meas,i.
//! - [`data`]: the CSV inputs by header name, errors with file and line.
//! - [`physical`]: the physically consistent estimate (pseudo-inertia positive definite).
//! - [`model_file`]: the TOML files both write.
//! - [`synthetic`]: calibration data from a perturbed geometry, for tests and examples.

pub mod calibration;
pub mod data;
pub mod dynamic;
mod errors;
pub mod lstsq;
pub mod model_file;
pub mod physical;
pub mod synthetic;

pub use calibration::{Calibration, calibrate};
pub use data::{LogData, PoseMeasurement, parse_log, parse_poses};
pub use dynamic::{Identification, IdentifyOptions, identify};
pub use errors::{CalibrationError, DataError, IdentifyError};
pub use physical::{PhysicalEstimate, physical_estimate};
