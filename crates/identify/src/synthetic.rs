//! Synthetic data: for calibration, a geometry perturbed from the nominal one, random poses in
//! the workspace and the encoder lengths it would read (seeded, portable ChaCha8 stream); for
//! identification, a smooth excitation log with the leg forces that move a known body along it.

use crate::data::{LogData, PoseMeasurement};
use nalgebra::{Vector3, Vector6};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use stewart_dynamics::Payload;
use stewart_dynamics::regressor::{InertialParameters, legs_and_rates, wrench_regressor};
use stewart_kinematics::Geometry;

/// What to generate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyntheticSpec {
    /// Number of poses.
    pub poses: usize,
    /// Standard deviation of each anchor coordinate's and offset's perturbation, m.
    pub perturbation: f64,
    /// Standard deviation of the encoder noise, m.
    pub noise_std: f64,
    /// Seed of the random stream.
    pub seed: u64,
    /// Half-range of x, y and z about the home pose, m.
    pub translation: f64,
    /// Half-range of φ, θ, ψ, rad.
    pub rotation: f64,
}

impl Default for SyntheticSpec {
    /// 200 poses, 1 mm perturbation, 1 µm noise, seed 1, ±30 mm and ±0.25 rad.
    fn default() -> Self {
        Self {
            poses: 200,
            perturbation: 1e-3,
            noise_std: 1e-6,
            seed: 1,
            translation: 0.03,
            rotation: 0.25,
        }
    }
}

/// The hidden truth behind synthetic data.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticTruth {
    /// The perturbed geometry.
    pub geometry: Geometry,
    /// The encoder offsets δᵢ, m.
    pub leg_offsets: [f64; 6],
}

/// Poses and lengths measured on `nominal` perturbed by `spec`, and the truth.
pub fn synthetic_poses(
    nominal: &Geometry,
    spec: &SyntheticSpec,
) -> Result<(Vec<PoseMeasurement>, SyntheticTruth), String> {
    let bad = |what: &str, v: f64| format!("{what} must be finite and >= 0, got {v}");
    for (what, v) in [
        ("perturbation", spec.perturbation),
        ("noise", spec.noise_std),
        ("translation", spec.translation),
        ("rotation", spec.rotation),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(bad(what, v));
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let perturb = Normal::new(0.0, spec.perturbation).map_err(|e| e.to_string())?;
    let noise = Normal::new(0.0, spec.noise_std).map_err(|e| e.to_string())?;
    let mut shift = |v: &Vector3<f64>| {
        v + Vector3::new(
            perturb.sample(&mut rng),
            perturb.sample(&mut rng),
            perturb.sample(&mut rng),
        )
    };
    let base = nominal.base_anchors().map(|a| shift(&a));
    let platform = nominal.platform_anchors().map(|b| shift(&b));
    let geometry = Geometry::from_anchors(base, platform).map_err(|e| e.to_string())?;
    let leg_offsets: [f64; 6] = std::array::from_fn(|_| perturb.sample(&mut rng));
    let home = nominal.home_pose();
    let mut poses = Vec::with_capacity(spec.poses);
    while poses.len() < spec.poses {
        let mut q = home;
        for c in 0..6 {
            let half = if c < 3 {
                spec.translation
            } else {
                spec.rotation
            };
            if half > 0.0 {
                q[c] += rng.random_range(-half..=half);
            }
        }
        let Ok(lengths) = geometry.leg_lengths(&q) else {
            continue;
        };
        let measured =
            Vector6::from_fn(|i, _| lengths[i] + leg_offsets[i] + noise.sample(&mut rng));
        poses.push(PoseMeasurement {
            line: poses.len() + 2,
            pose: q,
            lengths: measured,
        });
    }
    Ok((
        poses,
        SyntheticTruth {
            geometry,
            leg_offsets,
        },
    ))
}

/// The poses as a CSV table `x,y,z,phi,theta,psi,l1,…,l6` (full precision).
pub fn poses_csv(poses: &[PoseMeasurement]) -> String {
    let mut out = String::from("x,y,z,phi,theta,psi,l1,l2,l3,l4,l5,l6\n");
    for m in poses {
        let fields: Vec<String> = m
            .pose
            .iter()
            .chain(m.lengths.iter())
            .map(|v| format!("{v:?}"))
            .collect();
        out.push_str(&fields.join(","));
        out.push('\n');
    }
    out
}

/// The body [`excitation_log`] moves: 1.8 kg, centre of mass off P, a full inertia tensor.
pub fn excitation_body() -> (f64, Payload) {
    let payload = Payload {
        com_offset: Vector3::new(0.008, -0.005, 0.025),
        inertia: nalgebra::Matrix3::new(
            0.0062, 0.0003, -0.0002, 0.0003, 0.0071, 0.0004, -0.0002, 0.0004, 0.0093,
        ),
    };
    (1.8, payload)
}

/// A log of `n` samples at 1 kHz along a smooth six-channel motion (sines of 0.31…0.97 Hz about
/// the home pose), with the leg forces that move [`excitation_body`] along it (inverse
/// dynamics by the regressor, g = 9.81) plus the friction 2 l̇ + 0.3 tanh(l̇/10⁻³) of every leg,
/// no disturbance; the true state, `tau_i` held over each period. For benchmarks and tests of
/// the identification's numerics (the equations are exact only as dt → 0).
pub fn excitation_log(n: usize, geometry: &Geometry) -> Result<LogData, String> {
    let (mass, payload) = excitation_body();
    excitation_log_of(n, geometry, mass, &payload)
}

/// [`excitation_log`] of another body (mass m, kg, and payload c, I_c), with the same motion
/// and leg friction.
pub fn excitation_log_of(
    n: usize,
    geometry: &Geometry,
    mass: f64,
    payload: &Payload,
) -> Result<LogData, String> {
    let pi = nalgebra::SVector::<f64, 10>::from(
        InertialParameters::from_body(mass, payload).to_vector(),
    );
    let dt = 1e-3;
    let amp = [0.03, 0.03, 0.02, 0.25, 0.25, 0.3];
    let freq = [0.31, 0.47, 0.53, 0.71, 0.83, 0.97];
    let w = freq.map(|f| 2.0 * std::f64::consts::PI * f);
    let mut log = LogData {
        name: "excitation".into(),
        lines: Vec::with_capacity(n),
        t: Vec::with_capacity(n),
        q: Vec::with_capacity(n),
        qd: Vec::with_capacity(n),
        force: Vec::with_capacity(n),
        force_is_state: false,
        wrench: vec![Vector6::zeros(); n],
        true_legs: None,
    };
    for k in 0..n {
        let t = k as f64 * dt;
        let q =
            Vector6::from_fn(|c, _| amp[c] * (w[c] * t).sin() + if c == 2 { 0.25 } else { 0.0 });
        let qd = Vector6::from_fn(|c, _| amp[c] * w[c] * (w[c] * t).cos());
        let qdd = Vector6::from_fn(|c, _| -amp[c] * w[c] * w[c] * (w[c] * t).sin());
        let (legs, rates) = legs_and_rates(geometry, &q, &qd).map_err(|e| e.to_string())?;
        let wrench = wrench_regressor(&q, &qd, &qdd, 9.81) * pi;
        let mut f = legs
            .j1()
            .transpose()
            .lu()
            .solve(&wrench)
            .ok_or_else(|| format!("singular pose at t = {t} s"))?;
        f += rates.map(|r| 2.0 * r + 0.3 * (r / 1e-3).tanh());
        log.lines.push(k + 2);
        log.t.push(t);
        log.q.push(q);
        log.qd.push(qd);
        log.force.push(f);
    }
    Ok(log)
}
