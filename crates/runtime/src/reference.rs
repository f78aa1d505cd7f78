//! Reference trajectories q_ref(t) with analytic velocity and acceleration (SPEC §4).

use crate::ConfigError;
use crate::component::Component;
pub use crate::component::{ReferenceConfig, ReferenceTrajectory};
use nalgebra::Vector6;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use stewart_smc::Reference;

/// The paper's Section 5 trajectory: circles in x–y, a sine in z, sines in φ θ ψ.
///
/// x = a sin(ωt), y = a cos(ωt), z = z0 + a sin(ωt), φ = θ = ψ = b sin(ωt/2), ω = π/2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperReference {
    /// Translation amplitude a, m.
    #[serde(default = "PaperReference::default_translation")]
    pub translation_amplitude: f64,
    /// Rotation amplitude b, rad.
    #[serde(default = "PaperReference::default_rotation")]
    pub rotation_amplitude: f64,
    /// Centre height z0, m.
    #[serde(default = "PaperReference::default_z0")]
    pub center_z: f64,
}

impl PaperReference {
    fn default_translation() -> f64 {
        0.06
    }
    fn default_rotation() -> f64 {
        0.5
    }
    fn default_z0() -> f64 {
        0.25
    }
}

impl Default for PaperReference {
    fn default() -> Self {
        Self {
            translation_amplitude: 0.06,
            rotation_amplitude: 0.5,
            center_z: 0.25,
        }
    }
}

impl ReferenceTrajectory for PaperReference {
    fn sample(&self, t: f64) -> Reference {
        let a = self.translation_amplitude;
        let b = self.rotation_amplitude;
        let w = 0.5 * PI;
        let wr = 0.25 * PI;
        let (s, c) = (w * t).sin_cos();
        let (sr, cr) = (wr * t).sin_cos();
        Reference {
            q: Vector6::new(a * s, a * c, self.center_z + a * s, b * sr, b * sr, b * sr),
            qd: Vector6::new(
                a * w * c,
                -a * w * s,
                a * w * c,
                b * wr * cr,
                b * wr * cr,
                b * wr * cr,
            ),
            qdd: Vector6::new(
                -a * w * w * s,
                -a * w * w * c,
                -a * w * w * s,
                -b * wr * wr * sr,
                -b * wr * wr * sr,
                -b * wr * wr * sr,
            ),
        }
    }
}

#[typetag::serde(name = "paper")]
impl ReferenceConfig for Component<PaperReference> {
    fn build(&self) -> Result<Box<dyn ReferenceTrajectory>, ConfigError> {
        for (key, v) in [
            ("translation_amplitude", self.translation_amplitude),
            ("rotation_amplitude", self.rotation_amplitude),
            ("center_z", self.center_z),
        ] {
            if !v.is_finite() {
                return Err(ConfigError::new(key, format!("must be finite, got {v}")));
            }
        }
        Ok(Box::new(self.0))
    }
}

/// A constant pose (regulation), with zero velocity and acceleration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoldReference {
    /// The pose [x, y, z, φ, θ, ψ] to hold, m and rad.
    pub pose: [f64; 6],
}

impl ReferenceTrajectory for HoldReference {
    fn sample(&self, _t: f64) -> Reference {
        Reference {
            q: Vector6::from_column_slice(&self.pose),
            ..Reference::default()
        }
    }
}

#[typetag::serde(name = "hold")]
impl ReferenceConfig for Component<HoldReference> {
    fn build(&self) -> Result<Box<dyn ReferenceTrajectory>, ConfigError> {
        if self.pose.iter().any(|v| !v.is_finite()) {
            return Err(ConfigError::new("pose", "must be finite"));
        }
        Ok(Box::new(self.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The analytic derivatives match central finite differences.
    #[test]
    fn paper_reference_derivatives_match_finite_differences() {
        let r = PaperReference::default();
        let h = 1e-5;
        for &t in &[0.0, 0.3, 1.7, 4.2, 9.9] {
            let (m, p, c) = (r.sample(t - h), r.sample(t + h), r.sample(t));
            let vd = (p.q - m.q) / (2.0 * h);
            let ad = (p.qd - m.qd) / (2.0 * h);
            assert!((vd - c.qd).amax() < 1e-8, "velocity at t={t}");
            assert!((ad - c.qdd).amax() < 1e-8, "acceleration at t={t}");
        }
        let s0 = r.sample(0.0);
        assert_eq!(s0.q[1], 0.06);
        assert_eq!(s0.q[2], 0.25);
    }
}
