//! The physically consistent identification (SPEC §13): it keeps a least-squares estimate that
//! is a body, and on a flat payload seen through noisy encoders, where the least squares often
//! gives no body, it gives a body that is closer to the truth in the metric of the data.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use stewart_dynamics::regressor::InertialParameters;
use stewart_dynamics::{Payload, check_inertia};
use stewart_identify::data::LogData;
use stewart_identify::physical::{is_physical, pseudo_inertia};
use stewart_identify::synthetic::excitation_log_of;
use stewart_identify::{IdentifyOptions, identify};
use stewart_kinematics::{EstimatorConfig, Geometry, StateEstimator};

fn options(typical_mass: f64, estimated: bool) -> IdentifyOptions {
    IdentifyOptions {
        friction: true,
        estimated,
        average: 10,
        typical_mass,
        ..IdentifyOptions::default()
    }
}

// That a physical least-squares estimate is kept as it is is tested on a real log of the
// repository's configs/identify/excite.toml (tests/identify.rs,
// on_excite_toml_the_constrained_and_unconstrained_estimates_agree).

/// The log of `body` with the pose replaced by the estimate from 1 µm encoders with 0.5 µm
/// noise (seeded), as `stewart identify --estimated` would read it.
fn through_encoders(log: &LogData, geometry: &Geometry, seed: u64) -> LogData {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, 0.5e-6).unwrap();
    let res = 1e-6;
    let mut est =
        StateEstimator::new(geometry.clone(), EstimatorConfig::new(1e-3, log.q[0])).unwrap();
    let mut out = log.clone();
    for (k, q) in log.q.iter().enumerate() {
        let l = geometry.leg_lengths(q).unwrap();
        let measured: [f64; 6] =
            std::array::from_fn(|i| res * ((l[i] + noise.sample(&mut rng)) / res).round());
        out.q[k] = est.step(&measured).unwrap().0;
        out.qd[k] = Vector6::zeros();
    }
    out
}

/// The distance of inertial parameters from the truth, each in units of its typical
/// magnitude (m_s, m_s r_s, m_s r_s² with r_s = 0.1 m, the platform radius), as
/// `identify` scales them.
fn scaled_distance(theta: &[f64], truth: &[f64; 10], mass: f64) -> f64 {
    let scale = |k: usize| match k {
        0 => mass,
        1..=3 => mass * 0.1,
        _ => mass * 0.01,
    };
    (0..10)
        .map(|k| ((theta[k] - truth[k]) / scale(k)).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// A flat payload (the paper's plate: zero thickness, on the boundary of the physical set)
/// through noisy encoders, over 4 seeds (periods averaged by 10): the least squares' inertia
/// breaks the triangle inequality; the physical estimate is a body, closer to the truth.
#[test]
fn on_a_flat_payload_the_physical_estimate_is_a_body_and_closer() {
    let geometry = Geometry::paper();
    let plate = Payload {
        com_offset: Vector3::zeros(),
        inertia: Matrix3::from_diagonal(&Vector3::new(0.0025, 0.0025, 0.005)),
    };
    let mass = 1.1324;
    let truth = InertialParameters::from_body(mass, &plate).to_vector();
    let clean = excitation_log_of(20_000, &geometry, mass, &plate).unwrap();
    for seed in 1..=4u64 {
        let log = through_encoders(&clean, &geometry, seed);
        let id = identify(&[log], &geometry, &options(mass, true)).unwrap();
        let physical = id.physical.clone().unwrap();
        assert!(
            !is_physical(&id.inertial()),
            "seed {seed}: the least squares is a body"
        );
        assert!(physical.projected);
        let pi = InertialParameters::from_vector(&std::array::from_fn(|k| physical.estimate[k]));
        assert!(is_physical(&pi), "seed {seed}");
        assert!(check_inertia(&physical.body.1.inertia).is_ok());
        // Strictly inside the cone, and near its boundary (the truth is on it).
        let eig = pseudo_inertia(&pi).symmetric_eigenvalues();
        assert!(
            eig.min() > 0.0 && eig.min() < 1e-6 * eig.max(),
            "seed {seed}: {eig:?}"
        );
        let (ls, ph) = (
            scaled_distance(&id.estimate, &truth, mass),
            scaled_distance(&physical.estimate, &truth, mass),
        );
        assert!(
            ph < ls,
            "seed {seed}: physical {ph:e} vs least squares {ls:e} from the truth"
        );
        // The data hardly mind: the residual rises by less than 1e-3 of itself.
        let rho = id.residual_rms * (id.equations as f64).sqrt();
        assert!(physical.residual_norm >= rho);
        assert!(physical.residual_norm < rho * (1.0 + 1e-3), "seed {seed}");
    }
}

/// The constrained minimum is the projection onto the (convex) physical set in the metric
/// RᵀR: for every body θ', the gradient g = RᵀR(θ_c − x) satisfies gᵀ(θ' − θ_c) ≥ 0 (up to
/// the barrier's accuracy), checked against random bodies that have nothing to do with the fit.
#[test]
fn the_physical_estimate_is_the_projection_onto_the_bodies() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let uniform = rand_distr::Uniform::new(-1.0f64, 1.0).unwrap();
    let mut u = || uniform.sample(&mut rng);
    // Not a body: I_z beyond I_x + I_y by 20 %, off-centre.
    let bad = InertialParameters::from_body(
        1.2,
        &Payload {
            com_offset: Vector3::new(0.01, 0.0, -0.02),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.002, 0.003, 0.006)),
        },
    );
    let x = bad.to_vector();
    assert!(!is_physical(&bad));
    for trial in 0..4 {
        let r = DMatrix::from_fn(10, 10, |i, j| {
            if i < j {
                0.2 * u()
            } else if i == j {
                (1.0 + u().abs())
                    * [
                        1.0, 10.0, 10.0, 10.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0,
                    ][i]
            } else {
                0.0
            }
        });
        let physical = stewart_identify::physical_estimate(&x, r.as_slice(), 1e-3).unwrap();
        let theta = DVector::from_column_slice(&physical.estimate);
        let g = r.tr_mul(&r) * (&theta - DVector::from_column_slice(&x));
        let f = (&r * (&theta - DVector::from_column_slice(&x))).norm_squared();
        let mut worst: f64 = 0.0;
        let mut tightest = f64::INFINITY;
        for _ in 0..2000 {
            let edges = [0.3 * u().abs(), 0.3 * u().abs(), 0.3 * u().abs()];
            let Ok(shape) = stewart_dynamics::RigidBody::box_body(0.5 + u().abs(), edges) else {
                continue;
            };
            let axis = nalgebra::Unit::new_normalize(Vector3::new(u(), u(), u()));
            let rot = nalgebra::Rotation3::from_axis_angle(&axis, 3.0 * u()).into_inner();
            let com = Vector3::new(0.05 * u(), 0.05 * u(), 0.05 * u());
            let payload = Payload {
                com_offset: com,
                inertia: rot * shape.inertia() * rot.transpose(),
            };
            let other = DVector::from_row_slice(
                &InertialParameters::from_body(shape.mass(), &payload).to_vector(),
            );
            let d = other - &theta;
            worst = worst.min(g.dot(&d));
            tightest = tightest.min(g.dot(&d) / (g.norm() * d.norm()));
        }
        assert!(
            worst >= -1e-9 * f,
            "trial {trial}: gᵀ(θ' − θ_c) = {worst:e}, f = {f:e}"
        );
        // Some bodies come close to the supporting plane, so the check has teeth.
        assert!(
            tightest < 1e-3,
            "trial {trial}: closest cosine {tightest:e}"
        );
    }
}

/// Estimates that are no body in every way the data can make one (a negative mass, a moment
/// beyond the sum of the other two, a negative moment, a centre of mass far outside the
/// body's size) are projected to a body that the data's metric puts nearest: the result is a
/// body, the residual does not fall, and the barrier stays within its budget. It stops once
/// 4τ ≤ 1e-12 (ρ² + f₀): about 13 decades of τ at a few Newton steps each, ≤ 250 steps in all
/// (seen on 2026-12-18: 80–175). Driving τ to the smallest positive number instead takes
/// thousands of steps, or fails, as the Newton systems become singular.
#[test]
fn estimates_far_from_any_body_are_projected_within_the_barrier_s_budget() {
    let cases = [
        (
            "I_z beyond I_x + I_y",
            1.2,
            [0.01, 0.0, -0.02],
            [0.002, 0.003, 0.006],
        ),
        (
            "I_z far beyond",
            1.2,
            [0.01, 0.0, -0.02],
            [0.002, 0.003, 0.05],
        ),
        (
            "negative mass",
            -0.5,
            [0.01, 0.0, -0.02],
            [0.002, 0.003, 0.004],
        ),
        (
            "negative moment",
            1.2,
            [0.3, 0.0, -0.02],
            [-0.002, 0.003, 0.004],
        ),
    ];
    let r = DMatrix::from_fn(10, 10, |i, j| {
        if i == j {
            [
                1.0, 10.0, 10.0, 10.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0,
            ][i]
        } else if i < j {
            0.1 * ((i + 3 * j) as f64).sin()
        } else {
            0.0
        }
    });
    for (what, mass, c, d) in cases {
        let pi = InertialParameters::from_body(
            mass,
            &Payload {
                com_offset: Vector3::from(c),
                inertia: Matrix3::from_diagonal(&Vector3::from(d)),
            },
        );
        assert!(!is_physical(&pi), "{what}");
        let x = pi.to_vector();
        let rho = 1e-3;
        let physical = stewart_identify::physical_estimate(&x, r.as_slice(), rho)
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        let got = InertialParameters::from_vector(&std::array::from_fn(|k| physical.estimate[k]));
        assert!(physical.projected && is_physical(&got), "{what}");
        assert!(physical.residual_norm > rho, "{what}");
        assert!(
            (1..=250).contains(&physical.iterations),
            "{what}: {} Newton steps",
            physical.iterations
        );
    }
}
