//! The super-twisting sliding mode controller: a second-order sliding mode on the same
//! surface σ = α∘e + ė, with a continuous command.
//!
//! With the equivalent control of the nominal model, τ = Ĵ⁻ᵀ(M̂(q̈_ref + α∘ė + r) + Ĉq̇ + Ĝ),
//! the plant gives σ̇ = −r + δ, where δ = −M⁻¹D (plus model error) is the matched
//! perturbation. The super-twisting reaching term is
//!
//!   r = k₁∘|σ|^½∘sign(σ) − w,   ẇ = −k₂∘sign(σ),
//!
//! so that σ̇ = −k₁|σ|^½ sign σ + w + δ, ẇ = −k₂ sign σ: for a perturbation with bounded rate
//! (|δ̇| ≤ L, k₂ > L and k₁ large enough) σ and σ̇ reach zero in finite time, and w converges
//! to −δ, i.e. the integral term learns the perturbation. w is integrated with the control
//! period (forward Euler, w_{k+1} = w_k − dt k₂ sign σ_k).

use crate::sliding_mode::{check_inputs, clamp_command};
use crate::{ControlCommand, Controller, NominalModel, PlatformState, Reference, SmcError};
use nalgebra::Vector6;

/// The super-twisting controller on σ = α∘e + ė.
#[derive(Clone, Debug)]
pub struct SuperTwisting {
    model: NominalModel,
    alpha: Vector6<f64>,
    k1: Vector6<f64>,
    k2: Vector6<f64>,
    force_limit: f64,
    dt: f64,
    w: Vector6<f64>,
}

impl SuperTwisting {
    /// Diagnostic group of σ.
    pub const SIGMA: usize = 0;
    /// Diagnostic group of the integral term w.
    pub const W: usize = 1;

    /// Builds the controller: surface slopes α, gains k₁ and k₂ (all per channel, finite and
    /// > 0), the clamp on each leg force (N) and the control period dt (s).
    pub fn new(
        model: NominalModel,
        alpha: Vector6<f64>,
        k1: Vector6<f64>,
        k2: Vector6<f64>,
        force_limit: f64,
        dt: f64,
    ) -> Result<Self, SmcError> {
        for (keys, v) in [(&ALPHA_KEYS, &alpha), (&K1_KEYS, &k1), (&K2_KEYS, &k2)] {
            if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(SmcError::InvalidParameter {
                    name: keys[i],
                    reason: format!("must be finite and > 0, got {}", v[i]),
                });
            }
        }
        for (name, x) in [("force_limit", force_limit), ("dt", dt)] {
            if !(x.is_finite() && x > 0.0) {
                return Err(SmcError::InvalidParameter {
                    name,
                    reason: format!("{x} must be finite and > 0"),
                });
            }
        }
        Ok(Self {
            model,
            alpha,
            k1,
            k2,
            force_limit,
            dt,
            w: Vector6::zeros(),
        })
    }

    /// The integral term w (the learned perturbation −δ).
    pub fn integral(&self) -> &Vector6<f64> {
        &self.w
    }

    /// The reaching term r = k₁∘|σ|^½∘sign(σ) − w.
    #[inline]
    pub fn reaching_term(&self, sigma: &Vector6<f64>) -> Vector6<f64> {
        Vector6::from_fn(|i, _| self.k1[i] * sigma[i].abs().sqrt() * sign(sigma[i]) - self.w[i])
    }
}

/// The config keys of the gain entries, so that an error names the element (`k1[2]`).
const ALPHA_KEYS: [&str; 6] = [
    "alpha[0]", "alpha[1]", "alpha[2]", "alpha[3]", "alpha[4]", "alpha[5]",
];
const K1_KEYS: [&str; 6] = ["k1[0]", "k1[1]", "k1[2]", "k1[3]", "k1[4]", "k1[5]"];
const K2_KEYS: [&str; 6] = ["k2[0]", "k2[1]", "k2[2]", "k2[3]", "k2[4]", "k2[5]"];

/// sign(x) with sign(0) = 0.
#[inline]
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl Controller for SuperTwisting {
    fn step(
        &mut self,
        _t: f64,
        state: &PlatformState,
        reference: &Reference,
        out: &mut ControlCommand,
    ) -> Result<(), SmcError> {
        check_inputs(state, reference)?;
        let (e, ed) = crate::tracking_error(state, reference);
        let sigma = self.alpha.component_mul(&e) + ed;
        let r = self.reaching_term(&sigma);
        let qdd = reference.qdd + self.alpha.component_mul(&ed) + r;
        let tau_cmd = self.model.leg_forces(state, &qdd)?;
        out.set_group(Self::SIGMA, &sigma);
        out.set_group(Self::W, &self.w);
        clamp_command(tau_cmd, self.force_limit, out)?;
        for i in 0..6 {
            self.w[i] -= self.dt * self.k2[i] * sign(sigma[i]);
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.w = Vector6::zeros();
    }

    fn diagnostics(&self) -> Vec<String> {
        ["sigma", "w"]
            .iter()
            .flat_map(|p| crate::channel_columns(p))
            .collect()
    }
}
