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

/// Most sine components a multisine takes.
pub const MAX_MULTISINE_FREQUENCIES: usize = 64;

/// Highest frequency of a multisine component: 10 kHz, far above any control rate this
/// runtime steps at, and low enough that the analytic acceleration (2π f)² a stays finite.
pub const MAX_MULTISINE_FREQUENCY_HZ: f64 = 1e4;

/// `type = "multisine"`: an excitation for identification (SPEC §11),
/// q_c(t) = center_c + (amplitude_c/n) Σⱼ sin(2π fⱼ t + φ_cj),
/// φ_cj = π j(j−1)/n + 2π c/6 (j = 1…n, c = 0…5 in channel order).
///
/// The Schroeder-like phases π j(j−1)/n keep the crest factor low; the channel shift 2π c/6
/// decorrelates the six channels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MultisineReference {
    /// Centre pose [x, y, z, φ, θ, ψ], m and rad (6 values).
    pub center: Vec<f64>,
    /// Peak amplitude of each channel, m and rad (6 values, ≥ 0); the sum of n unit sines is
    /// divided by n, so |q_c − center_c| ≤ amplitude_c.
    pub amplitude: Vec<f64>,
    /// Frequencies fⱼ, Hz (1 to 64 values in (0, [`MAX_MULTISINE_FREQUENCY_HZ`]]).
    pub frequencies: Vec<f64>,
}

/// A validated multisine with its angular frequencies and phases precomputed.
#[derive(Clone, Debug, PartialEq)]
pub struct Multisine {
    center: [f64; 6],
    gain: [f64; 6],
    omega: Vec<f64>,
    phases: [Vec<f64>; 6],
}

impl MultisineReference {
    /// Checks the sizes and values and precomputes ωⱼ = 2π fⱼ and φ_cj; errors name the key
    /// (`center`, `amplitude[2]`, `frequencies`, ...) relative to `[reference]`.
    pub fn validate(&self) -> Result<Multisine, ConfigError> {
        let six = |key: &str, v: &[f64], nonneg: bool| -> Result<[f64; 6], ConfigError> {
            if v.len() != 6 {
                return Err(ConfigError::new(
                    key,
                    format!("needs 6 values (x, y, z, phi, theta, psi), got {}", v.len()),
                ));
            }
            if let Some(i) = v
                .iter()
                .position(|x| !x.is_finite() || (nonneg && *x < 0.0))
            {
                let what = if nonneg { "finite and >= 0" } else { "finite" };
                return Err(ConfigError::new(
                    format!("{key}[{i}]"),
                    format!("must be {what}, got {}", v[i]),
                ));
            }
            let mut out = [0.0; 6];
            out.copy_from_slice(v);
            Ok(out)
        };
        let center = six("center", &self.center, false)?;
        let amplitude = six("amplitude", &self.amplitude, true)?;
        let n = self.frequencies.len();
        if !(1..=MAX_MULTISINE_FREQUENCIES).contains(&n) {
            return Err(ConfigError::new(
                "frequencies",
                format!("needs 1 to {MAX_MULTISINE_FREQUENCIES} frequencies (Hz), got {n}"),
            ));
        }
        if let Some(j) = self
            .frequencies
            .iter()
            .position(|f| !(*f > 0.0 && *f <= MAX_MULTISINE_FREQUENCY_HZ))
        {
            return Err(ConfigError::new(
                format!("frequencies[{j}]"),
                format!(
                    "must be a frequency in (0, {MAX_MULTISINE_FREQUENCY_HZ}] Hz, got {}",
                    self.frequencies[j]
                ),
            ));
        }
        let nf = n as f64;
        let phases = std::array::from_fn(|c| {
            (1..=n)
                .map(|j| {
                    let j = j as f64;
                    PI * j * (j - 1.0) / nf + 2.0 * PI * c as f64 / 6.0
                })
                .collect()
        });
        Ok(Multisine {
            center,
            gain: amplitude.map(|a| a / nf),
            omega: self.frequencies.iter().map(|f| 2.0 * PI * f).collect(),
            phases,
        })
    }
}

impl ReferenceTrajectory for Multisine {
    fn sample(&self, t: f64) -> Reference {
        let mut out = Reference::default();
        for c in 0..6 {
            let (mut q, mut qd, mut qdd) = (0.0, 0.0, 0.0);
            for (w, phi) in self.omega.iter().zip(&self.phases[c]) {
                let (s, co) = (w * t + phi).sin_cos();
                q += s;
                qd += w * co;
                qdd -= w * w * s;
            }
            out.q[c] = self.center[c] + self.gain[c] * q;
            out.qd[c] = self.gain[c] * qd;
            out.qdd[c] = self.gain[c] * qdd;
        }
        out
    }
}

impl MultisineReference {
    /// Checks that every frequency lies below the Nyquist frequency 1/(2 dt) of the control
    /// period `dt` (s): a component at or above it is aliased by the sampled loop.
    pub fn check_nyquist(&self, dt: f64) -> Result<(), ConfigError> {
        let nyquist = 0.5 / dt;
        match self
            .frequencies
            .iter()
            .position(|f| f.is_nan() || *f >= nyquist)
        {
            Some(j) => Err(ConfigError::new(
                format!("frequencies[{j}]"),
                format!(
                    "{} Hz is at or above the Nyquist frequency 1/(2·dt) = {nyquist} Hz of [simulation] dt = {dt} s; give frequencies below it",
                    self.frequencies[j]
                ),
            )),
            None => Ok(()),
        }
    }
}

#[typetag::serde(name = "multisine")]
impl ReferenceConfig for Component<MultisineReference> {
    fn build(&self) -> Result<Box<dyn ReferenceTrajectory>, ConfigError> {
        Ok(Box::new(self.validate()?))
    }

    fn check_sampling(&self, dt: f64) -> Result<(), ConfigError> {
        self.check_nyquist(dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn multisine() -> MultisineReference {
        MultisineReference {
            center: vec![0.0, 0.0, 0.25, 0.0, 0.0, 0.0],
            amplitude: vec![0.03, 0.03, 0.02, 0.2, 0.2, 0.3],
            frequencies: vec![0.2, 0.45, 0.7, 1.1, 1.6],
        }
    }

    /// The multisine's analytic derivatives match central finite differences.
    #[test]
    fn multisine_derivatives_match_finite_differences() {
        let r = multisine().validate().unwrap();
        let h = 1e-5;
        for &t in &[0.0, 0.3, 1.7, 4.2, 9.9] {
            let (m, p, c) = (r.sample(t - h), r.sample(t + h), r.sample(t));
            let vd = (p.q - m.q) / (2.0 * h);
            let ad = (p.qd - m.qd) / (2.0 * h);
            assert!((vd - c.qd).amax() < 1e-8, "velocity at t={t}");
            assert!((ad - c.qdd).amax() < 1e-7, "acceleration at t={t}");
        }
    }

    /// The sample equals SPEC §11's formula evaluated term by term.
    #[test]
    fn multisine_follows_the_formula() {
        let cfg = multisine();
        let r = cfg.validate().unwrap();
        let n = cfg.frequencies.len() as f64;
        for &t in &[0.0, 0.77, 3.1] {
            let s = r.sample(t);
            for c in 0..6 {
                let mut sum = 0.0;
                for (idx, f) in cfg.frequencies.iter().enumerate() {
                    let j = (idx + 1) as f64;
                    let phase = std::f64::consts::PI * j * (j - 1.0) / n
                        + 2.0 * std::f64::consts::PI * (c as f64) / 6.0;
                    sum += (2.0 * std::f64::consts::PI * f * t + phase).sin();
                }
                let expected = cfg.center[c] + cfg.amplitude[c] / n * sum;
                assert!((s.q[c] - expected).abs() < 1e-15, "t={t} c={c}");
                assert!((s.q[c] - cfg.center[c]).abs() <= cfg.amplitude[c] + 1e-15);
            }
        }
    }

    /// A frequency at or above 1/(2 dt) is refused with its index, value and the limit.
    #[test]
    fn multisine_frequencies_stay_below_nyquist() {
        let dt = 0.001;
        let below = MultisineReference {
            frequencies: vec![0.2, 499.0],
            ..multisine()
        };
        assert_eq!(below.check_nyquist(dt), Ok(()));
        for (f, j) in [(500.0, 1), (750.0, 1)] {
            let cfg = MultisineReference {
                frequencies: vec![0.2, f, 0.7],
                ..multisine()
            };
            let err = cfg.check_nyquist(dt).unwrap_err();
            assert_eq!(err.path, format!("frequencies[{j}]"), "{err:?}");
            assert!(err.message.contains(&format!("{f} Hz")), "{err:?}");
            assert!(err.message.contains("500 Hz"), "{err:?}");
        }
        // The limit follows dt: 250 Hz is fine at 0.5 ms and refused at 2 ms.
        let cfg = MultisineReference {
            frequencies: vec![250.0],
            ..multisine()
        };
        assert_eq!(cfg.check_nyquist(0.0005), Ok(()));
        assert!(cfg.check_nyquist(0.002).is_err());
    }

    /// Bad sizes and values name their key.
    #[test]
    fn multisine_validation_names_the_key() {
        let check = |cfg: MultisineReference, key: &str| {
            let err = cfg.validate().unwrap_err();
            assert_eq!(err.path, key, "{err:?}");
        };
        check(
            MultisineReference {
                center: vec![0.0; 5],
                ..multisine()
            },
            "center",
        );
        let mut a = multisine();
        a.amplitude[3] = -0.1;
        check(a, "amplitude[3]");
        check(
            MultisineReference {
                frequencies: vec![],
                ..multisine()
            },
            "frequencies",
        );
        check(
            MultisineReference {
                frequencies: vec![1.0; 65],
                ..multisine()
            },
            "frequencies",
        );
        check(
            MultisineReference {
                frequencies: vec![1.0, f64::NAN],
                ..multisine()
            },
            "frequencies[1]",
        );
        check(
            MultisineReference {
                frequencies: vec![0.0],
                ..multisine()
            },
            "frequencies[0]",
        );
        check(
            MultisineReference {
                frequencies: vec![1.0, 1e300],
                ..multisine()
            },
            "frequencies[1]",
        );
        check(
            MultisineReference {
                frequencies: vec![MAX_MULTISINE_FREQUENCY_HZ * 1.001],
                ..multisine()
            },
            "frequencies[0]",
        );
        let top = MultisineReference {
            frequencies: vec![MAX_MULTISINE_FREQUENCY_HZ],
            ..multisine()
        };
        assert!(top.validate().is_ok());
        let mut c = multisine();
        c.center[2] = f64::INFINITY;
        check(c, "center[2]");
    }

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
