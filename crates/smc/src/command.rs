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

/// Most diagnostic values a controller reports per step: three groups of six channels (the
/// width of the diagnostics block of the command payload).
pub const MAX_DIAGNOSTICS: usize = 18;

/// Channel names of the generalised coordinates, in order.
pub const CHANNELS: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];

/// The six column names `prefix_x … prefix_psi` of one per-channel diagnostic.
pub fn channel_columns(prefix: &str) -> impl Iterator<Item = String> + '_ {
    CHANNELS.iter().map(move |c| format!("{prefix}_{c}"))
}

/// A controller's output with its diagnostics.
///
/// `diagnostics[..n]` are the values whose n names the controller declares with
/// [`crate::Controller::diagnostics`], in that order; the rest stay zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlCommand {
    /// Leg forces before clamping, N (Ĵ⁻ᵀQ for the model-based controllers).
    pub tau_cmd: Vector6<f64>,
    /// Leg forces clamped to ±force_limit, N.
    pub tau: Vector6<f64>,
    /// The declared diagnostic values (e.g. σ, α, Γ of the sliding mode controller).
    pub diagnostics: [f64; MAX_DIAGNOSTICS],
}

impl Default for ControlCommand {
    fn default() -> Self {
        Self {
            tau_cmd: Vector6::zeros(),
            tau: Vector6::zeros(),
            diagnostics: [0.0; MAX_DIAGNOSTICS],
        }
    }
}

impl ControlCommand {
    /// Writes the six channel values of diagnostic group `group` (values 6·group … 6·group + 5).
    #[inline]
    pub fn set_group(&mut self, group: usize, values: &Vector6<f64>) {
        self.diagnostics[6 * group..6 * group + 6].copy_from_slice(values.as_slice());
    }

    /// The six channel values of diagnostic group `group`.
    #[inline]
    pub fn group(&self, group: usize) -> Vector6<f64> {
        Vector6::from_column_slice(&self.diagnostics[6 * group..6 * group + 6])
    }
}
