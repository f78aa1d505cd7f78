//! The `Plant` trait, the rigid-body Stewart platform model, disturbances and integrators.
//!
//! State layout of the platform: [q(6), q̇(6)] with q = [x, y, z, φ, θ, ψ] (SPEC §2);
//! input: the six commanded leg forces, saturated inside the plant.

mod disturbance;
mod errors;
mod integrator;
mod params;
mod plant;
mod platform;

pub use disturbance::{DisturbanceSchedule, DisturbanceSpec, WrenchComponent};
pub use errors::DynamicsError;
pub use integrator::Rk4;
pub use params::RigidBodyParams;
pub use plant::Plant;
pub use platform::{DynamicsTerms, STATE_DIM, StewartPlatform};
