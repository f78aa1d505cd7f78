//! The values a controller reads and writes each control period.

use nalgebra::Vector6;

/// Measured state of the platform: q = [x, y, z, φ, θ, ψ] and q̇.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlatformState {
    /// Generalised coordinates.
    pub q: Vector6<f64>,
    /// Generalised velocities.
    pub qd: Vector6<f64>,
}

/// Desired trajectory at one instant: q_ref, q̇_ref and q̈_ref.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference {
    /// Desired generalised coordinates.
    pub q: Vector6<f64>,
    /// Desired velocities.
    pub qd: Vector6<f64>,
    /// Desired accelerations.
    pub qdd: Vector6<f64>,
}

/// A controller's output with its diagnostics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlCommand {
    /// Leg forces before clamping, N (Ĵ⁻ᵀQ for the sliding mode controller).
    pub tau_cmd: Vector6<f64>,
    /// Leg forces clamped to ±force_limit, N.
    pub tau: Vector6<f64>,
    /// Sliding variable σ = α∘e + ė (zero for controllers without one).
    pub sigma: Vector6<f64>,
    /// Surface slopes α in use.
    pub alpha: Vector6<f64>,
    /// Reaching gains Γ in use.
    pub gamma: Vector6<f64>,
}
