//! A PD controller with gravity compensation, defined outside the workspace crates.
//!
//! It implements [`stewart_smc::Controller`] and registers its config type with typetag as
//! `type = "pd_gravity"`, so a run config selects it like any built-in controller:
//!
//! ```toml
//! [controller]
//! type = "pd_gravity"
//! kp = [400.0, 400.0, 400.0, 100.0, 100.0, 100.0]
//! kd = [40.0, 40.0, 40.0, 10.0, 10.0, 10.0]
//! ```
//!
//! Linking this crate is all it takes: typetag collects the registration at start-up.

use nalgebra::Vector6;
use serde::{Deserialize, Serialize};
use stewart_dynamics::StewartPlatform;
use stewart_runtime::ConfigError;
use stewart_runtime::controller::{BuildContext, ControllerConfig};
use stewart_smc::{ControlCommand, Controller, PlatformState, Reference, SlidingMode, SmcError};

/// PD control in q-space plus the model's gravity term: Q = M̂(q̈_ref + Kp∘e + Kd∘ė) + Ĉq̇ + Ĝ,
/// τ = clamp(Ĵ⁻ᵀQ), i.e. computed-torque control with PD error dynamics ë + Kd∘ė + Kp∘e = 0.
pub struct PdGravity {
    model: StewartPlatform,
    kp: Vector6<f64>,
    kd: Vector6<f64>,
    force_limit: f64,
}

impl Controller for PdGravity {
    fn step(
        &mut self,
        _t: f64,
        state: &PlatformState,
        reference: &Reference,
        out: &mut ControlCommand,
    ) -> Result<(), SmcError> {
        let (e, ed) = stewart_smc::tracking_error(state, reference);
        if !(e.iter().chain(ed.iter()).all(|v| v.is_finite())) {
            return Err(SmcError::NonFinite { what: "state" });
        }
        let terms = self.model.terms(&state.q, &state.qd)?;
        let qdd = reference.qdd + self.kp.component_mul(&e) + self.kd.component_mul(&ed);
        let q_force = terms.mass * qdd + terms.coriolis + terms.gravity;
        out.tau_cmd = stewart_smc::solve_leg_forces(
            &terms.jacobian,
            &q_force,
            SlidingMode::DEFAULT_PIVOT_THRESHOLD,
        )?;
        if !out.tau_cmd.iter().all(|f| f.is_finite()) {
            return Err(SmcError::NonFinite { what: "command" });
        }
        let lim = self.force_limit;
        out.tau = out.tau_cmd.map(|f| f.clamp(-lim, lim));
        out.sigma = Vector6::zeros();
        out.alpha = self.kp;
        out.gamma = self.kd;
        Ok(())
    }
}

/// `type = "pd_gravity"`: gains per channel (x y z φ θ ψ).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdGravityConfig {
    /// Proportional gains, 1/s².
    pub kp: [f64; 6],
    /// Derivative gains, 1/s.
    pub kd: [f64; 6],
}

#[typetag::serde(name = "pd_gravity")]
impl ControllerConfig for PdGravityConfig {
    fn build(&self, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, ConfigError> {
        for (key, v) in [("kp", &self.kp), ("kd", &self.kd)] {
            if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(ConfigError::new(
                    format!("{key}[{i}]"),
                    format!("must be finite and > 0, got {}", v[i]),
                ));
            }
        }
        Ok(Box::new(PdGravity {
            model: ctx.plant.clone(),
            kp: Vector6::from(self.kp),
            kd: Vector6::from(self.kd),
            force_limit: ctx.plant.force_limit(),
        }))
    }
}
