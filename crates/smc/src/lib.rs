//! Sliding mode control with fixed and fuzzy gain schedulers (SPEC §3, paper Eqs. 19–21).
//!
//! A [`Controller`] turns the measured state and a [`Reference`] into leg forces; the
//! [`SlidingMode`] controller gets its surface slopes α and reaching gains Γ from a
//! [`GainScheduler`]: [`FixedGains`] (the conventional SMC) or [`FuzzyGains`].

mod command;
mod errors;
mod reaching_law;
mod safety;
mod scheduler;
mod sliding_mode;
mod super_twisting;

pub use command::{
    CHANNELS, ControlCommand, MAX_DIAGNOSTICS, PlatformState, Reference, channel_columns,
};
pub use errors::SmcError;
pub use reaching_law::ReachingLaw;
pub use safety::{Check, SafetyError, SafetyStop, SafetySupervisor, Workspace};
pub use scheduler::{
    E_SCALE, EDOT_SCALE, FixedGains, FuzzyGains, FuzzyScaling, GAIN_INPUTS, GainScheduler,
    gain_input_order, gain_input_warnings,
};
pub use sliding_mode::{NominalModel, SlidingMode, clamp_command, solve_leg_forces};
pub use super_twisting::SuperTwisting;

use nalgebra::Vector6;

/// A feedback controller: state and reference in, leg forces with diagnostics out.
pub trait Controller: Send {
    /// Computes the command for time `t` into `out`; does not allocate.
    fn step(
        &mut self,
        t: f64,
        state: &PlatformState,
        reference: &Reference,
        out: &mut ControlCommand,
    ) -> Result<(), SmcError>;

    /// Clears any internal state (integrators, filters) before a new run.
    fn reset(&mut self) {}

    /// The names of the diagnostic values this controller writes into
    /// [`ControlCommand::diagnostics`], in order (at most [`MAX_DIAGNOSTICS`]); they become
    /// the log's columns between `ed_*` and `tau_cmd_1`. Called once, when a run is set up.
    fn diagnostics(&self) -> Vec<String> {
        Vec::new()
    }
}

/// Tracking error e = q_ref − q and its rate ė = q̇_ref − q̇ (SPEC §3).
#[inline]
pub fn tracking_error(
    state: &PlatformState,
    reference: &Reference,
) -> (Vector6<f64>, Vector6<f64>) {
    (reference.q - state.q, reference.qd - state.qd)
}
