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
//! The binary `stewart-custom` of this package (`src/main.rs`) is the stock `stewart` command
//! line with this controller linked in, so `simulate`, `experiment`, `tune` and `deploy` all
//! accept `type = "pd_gravity"`.

use nalgebra::Vector6;
use serde::{Deserialize, Serialize};
use stewart_config::ConfigError;
use stewart_config::controller::{BuildContext, ControllerConfig, NominalConfig};
use stewart_smc::{
    ControlCommand, Controller, NominalModel, PlatformState, Reference, SmcError, channel_columns,
    clamp_command,
};

/// PD control in q-space on the nominal model: Q = M̂(q̈_ref + Kp∘e + Kd∘ė) + Ĉq̇ + Ĝ,
/// τ = clamp(Ĵ⁻ᵀQ), i.e. computed-torque control with PD error dynamics ë + Kd∘ė + Kp∘e = 0.
pub struct PdGravity {
    model: NominalModel,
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
        let qdd = reference.qdd + self.kp.component_mul(&e) + self.kd.component_mul(&ed);
        let tau_cmd = self.model.leg_forces(state, &qdd)?;
        out.set_group(0, &qdd);
        clamp_command(tau_cmd, self.force_limit, out)
    }

    /// One diagnostic per channel: the commanded acceleration q̈_cmd.
    fn diagnostics(&self) -> Vec<String> {
        channel_columns("qdd_cmd").collect()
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
    /// Model error of the nominal model.
    #[serde(default)]
    pub nominal: NominalConfig,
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
            model: self.nominal.model(ctx)?,
            kp: Vector6::from(self.kp),
            kd: Vector6::from(self.kd),
            force_limit: ctx.plant.force_limit(),
        }))
    }
}

/// Call once from a binary's `main` so the linker keeps this crate, and with it the
/// `pd_gravity` registration (typetag collects registrations of linked crates only).
pub fn link() {}
