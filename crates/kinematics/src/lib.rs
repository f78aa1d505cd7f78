//! Stewart-Gough platform geometry, pose, inverse and forward kinematics, Jacobians.
//!
//! Everything follows SPEC §2: q = [x, y, z, φ, θ, ψ] with the platform centre P in the
//! fixed frame A and ZYX Euler angles, R = Rz(ψ)·Ry(θ)·Rx(φ), and the frame-A angular
//! velocity map ω = E(η)·η̇.
//!
//! ```
//! use stewart_kinematics::{FkOptions, Geometry, Vector6, condition_number};
//!
//! let geometry = Geometry::paper();
//! let q = Vector6::new(0.01, 0.0, 0.27, 0.1, 0.0, -0.2);
//! let (legs, jacobian) = geometry.legs_and_jacobian(&q)?;
//! assert!(condition_number(&jacobian) < 1e3);
//! let neutral = Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0);
//! let fk = geometry.forward(&legs.lengths, &neutral, &FkOptions::default())?;
//! assert!((fk.q - q).amax() < 1e-10);
//! # Ok::<(), stewart_kinematics::KinematicsError>(())
//! ```

mod conditioning;
mod errors;
mod estimator;
pub mod fmt;
mod forward;
mod geometry;
mod jacobian;
mod legs;
mod pose;
mod rotation;
#[cfg(feature = "proptest-support")]
pub mod strategies;

pub use conditioning::{StrokeWindow, condition_number};
pub use errors::KinematicsError;
pub use estimator::{
    DEFAULT_MAX_POSE_JUMP, EstimatorConfig, EstimatorError, StateEstimator, sensor_residual_bound,
    velocity_filter_gain,
};
pub use forward::{FkOptions, FkSolution, LEAST_SQUARES_MAX_ITERATIONS};
pub use geometry::{ARCHITECTURE_CONDITION_LIMIT, BasePlane, Geometry, JointAngles};
pub use legs::{Legs, MIN_LEG_LENGTH};
pub use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
pub use pose::Pose;
pub use rotation::{
    EulerTrig, GIMBAL_TOLERANCE, euler_rate_map, euler_rate_map_dot, euler_rate_map_solve, rotation,
};
