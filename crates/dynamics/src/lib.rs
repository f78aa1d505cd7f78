//! The `Plant` trait, the rigid-body Stewart platform model, disturbances and integrators.
//!
//! State layout of the platform: [q(6), q̇(6)] with q = [x, y, z, φ, θ, ψ] (SPEC §2);
//! input: the six commanded leg forces, saturated inside the plant.
//!
//! ```
//! use stewart_dynamics::{Plant, Rk4, StewartPlatform};
//! use stewart_kinematics::Vector6;
//!
//! let plant = StewartPlatform::paper();
//! let q = Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0);
//! // Leg forces that hold the neutral pose against gravity: Jᵀτ = G.
//! let terms = plant.terms(&q, &Vector6::zeros())?;
//! let tau = terms.jacobian.transpose().lu().solve(&terms.gravity).unwrap();
//! let mut state = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
//! let mut rk4 = Rk4::new(plant.state_dim(), 1)?;
//! for k in 0..100 {
//!     rk4.step(&plant, k as f64 * 1e-3, 1e-3, &mut state, tau.as_slice())?;
//! }
//! assert!((state[2] - 0.25).abs() < 1e-12);
//! # Ok::<(), stewart_dynamics::DynamicsError>(())
//! ```

mod actuator;
mod body;
mod disturbance;
mod errors;
mod inertia;
mod integrator;
mod params;
mod plant;
mod platform;
pub mod regressor;
mod sensor;
#[cfg(feature = "proptest-support")]
pub mod strategies;
mod stroke;

pub use actuator::{
    ACTUATED_STATE_DIM, ActuatedPlatform, Actuator, ActuatorError, DEFAULT_VELOCITY_SCALE,
    LegFriction, holding_forces,
};
pub use body::{BodyError, RigidBody};
pub use disturbance::{DisturbanceSchedule, DisturbanceSpec, WrenchComponent};
pub use errors::DynamicsError;
pub use inertia::{
    InertiaError, InertiaInput, SYMMETRY_TOLERANCE, TRIANGLE_TOLERANCE, check_inertia,
    check_principal_inertia,
};
pub use integrator::Rk4;
pub use params::{Payload, RigidBodyParams};
pub use plant::Plant;
pub use platform::{DynamicsTerms, STATE_DIM, StewartPlatform};
pub use sensor::{
    DEFAULT_RESOLUTION, LegEncoders, NoisyState, SENSOR_TYPES, Sensor, SensorError, SensorParams,
};
pub use stroke::{EndStop, Stroke, StrokeError};
