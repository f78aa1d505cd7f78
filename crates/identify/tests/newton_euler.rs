//! Identification on data from an independent Newton–Euler simulation (not the regressor
//! under test): the payload body of SPEC §9 moved by held leg forces and a held disturbance
//! wrench, integrated here by RK4, and the statistics of the fit against the spread over seeds.
//!
//! The forward dynamics is the one of `crates/dynamics/tests/payload.rs` (copied: tests of two
//! crates do not share code): m(p̈ + α × r + ω × (ω × r)) = Σ ŝᵢτᵢ + f_d − m g ẑ and, about P,
//! I_A α + ω × I_A ω + r × m a_c = Σ bᵢ × ŝᵢτᵢ + n_d + r × (−m g ẑ), written from the rotation
//! matrices and leg vectors, with none of the crate's E, Ė, M, C, regressors or momentum terms.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use stewart_dynamics::Payload;
use stewart_dynamics::regressor::InertialParameters;
use stewart_identify::dynamic::validation_residual;
use stewart_identify::model_file::physical_model_toml;
use stewart_identify::{IdentifyError, IdentifyOptions, LogData, identify};
use stewart_kinematics::Geometry;

const G: f64 = 9.81;
const DT: f64 = 1e-3;

fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// ω in frame A, the Euler-rate basis (v, u, ẑ) and its rate applied to η̇.
fn angular(q: &Vector6<f64>, qd: &Vector6<f64>) -> (Vector3<f64>, Matrix3<f64>, Vector3<f64>) {
    let (phi_d, theta_d, psi_d) = (qd[3], qd[4], qd[5]);
    let rz = rot_z(q[5]);
    let z = Vector3::z();
    let u = rz * Vector3::y();
    let v = rz * rot_y(q[4]) * Vector3::x();
    let omega = z * psi_d + u * theta_d + v * phi_d;
    let u_dot = (z * psi_d).cross(&u);
    let v_dot = (z * psi_d + u * theta_d).cross(&v);
    (
        omega,
        Matrix3::from_columns(&[v, u, z]),
        u_dot * theta_d + v_dot * phi_d,
    )
}

/// Leg unit vectors ŝᵢ and arms bᵢ = R pᵢ in frame A.
fn legs(geometry: &Geometry, q: &Vector6<f64>) -> [(Vector3<f64>, Vector3<f64>); 6] {
    let r = rot_z(q[5]) * rot_y(q[4]) * rot_x(q[3]);
    let p = Vector3::new(q[0], q[1], q[2]);
    std::array::from_fn(|i| {
        let arm = r * geometry.platform_anchors()[i];
        ((p + arm - geometry.base_anchors()[i]).normalize(), arm)
    })
}

/// q̈ of the payload body under leg forces τ and a wrench w_d at P (frame A).
fn newton_euler(
    geometry: &Geometry,
    mass: f64,
    payload: &Payload,
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    tau: &Vector6<f64>,
    wrench: &Vector6<f64>,
) -> Vector6<f64> {
    let m = mass;
    let r = rot_z(q[5]) * rot_y(q[4]) * rot_x(q[3]);
    let arm_c = r * payload.com_offset;
    let weight = Vector3::new(0.0, 0.0, -m * G);
    let mut force = Vector3::new(wrench[0], wrench[1], wrench[2]) + weight;
    let mut moment = Vector3::new(wrench[3], wrench[4], wrench[5]) + arm_c.cross(&weight);
    for (i, (s, arm)) in legs(geometry, q).iter().enumerate() {
        force += s * tau[i];
        moment += arm.cross(&(s * tau[i]));
    }
    let (omega, basis, basis_dot_rate) = angular(q, qd);
    let inertia = r * payload.inertia * r.transpose();
    let centripetal = omega.cross(&omega.cross(&arm_c));
    let mut a = Matrix6::zeros();
    for j in 0..3 {
        let ej = Vector3::ith(j, 1.0);
        let lin = ej * m;
        let lin_m = arm_c.cross(&lin);
        let ang = ej.cross(&arm_c) * m;
        let ang_m = inertia * ej + arm_c.cross(&ang);
        for k in 0..3 {
            a[(k, j)] = lin[k];
            a[(k + 3, j)] = lin_m[k];
            a[(k, j + 3)] = ang[k];
            a[(k + 3, j + 3)] = ang_m[k];
        }
    }
    let bf = force - centripetal * m;
    let bn = moment - omega.cross(&(inertia * omega)) - arm_c.cross(&(centripetal * m));
    let x = a
        .lu()
        .solve(&Vector6::new(bf.x, bf.y, bf.z, bn.x, bn.y, bn.z))
        .unwrap();
    let alpha = Vector3::new(x[3], x[4], x[5]);
    let eta_dd = basis.lu().solve(&(alpha - basis_dot_rate)).unwrap();
    Vector6::new(x[0], x[1], x[2], eta_dd.x, eta_dd.y, eta_dd.z)
}

/// The body to identify: mass, centre of mass off P, a full inertia tensor.
fn body() -> (f64, Payload) {
    (
        1.6,
        Payload {
            com_offset: Vector3::new(0.012, -0.007, 0.03),
            inertia: Matrix3::new(
                0.0071, 0.0004, -0.0003, 0.0004, 0.0064, 0.0005, -0.0003, 0.0005, 0.0102,
            ),
        },
    )
}

/// Viscous and smooth-Coulomb friction of the six legs: (b, f_c, v_s).
type Friction = ([f64; 6], [f64; 6], f64);

/// Leg rates l̇ᵢ = ŝᵢ · (ṗ + ω × bᵢ), from the leg vectors and ω built here.
fn leg_rates(geometry: &Geometry, q: &Vector6<f64>, qd: &Vector6<f64>) -> Vector6<f64> {
    let (omega, _, _) = angular(q, qd);
    let pd = Vector3::new(qd[0], qd[1], qd[2]);
    let l = legs(geometry, q);
    Vector6::from_fn(|i, _| l[i].0.dot(&(pd + omega.cross(&l[i].1))))
}

/// `n` periods of a task-space PD on a six-sine reference about the home pose: the leg forces
/// held over each period (from the wrench by Σ ŝᵢτᵢ, Σ bᵢ × ŝᵢτᵢ built here), a disturbance
/// wrench held per period, RK4 with 8 substeps of the independent Newton–Euler.
fn simulate(n: usize) -> LogData {
    simulate_with(n, None, false)
}

/// [`simulate`], with leg friction opposing each leg's rate (net leg force
/// τᵢ − bᵢ l̇ᵢ − f_cᵢ tanh(l̇ᵢ/v_s)), and with `ramped` the logged forces a state: the force
/// goes linearly from the logged τ_k to τ_k+1 over period k (τ_k+1 decided at t_k, from the
/// state at t_k and the reference at t_k+1).
fn simulate_with(n: usize, friction: Option<Friction>, ramped: bool) -> LogData {
    let geometry = Geometry::paper();
    let (mass, payload) = body();
    let home = Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0);
    let amp = [0.02, 0.02, 0.015, 0.2, 0.2, 0.25];
    let w = [2.1, 2.9, 3.7, 4.3, 5.3, 6.1];
    let kp = Vector6::new(300.0, 300.0, 300.0, 4.0, 4.0, 4.0);
    let kd = Vector6::new(40.0, 40.0, 40.0, 0.3, 0.3, 0.3);
    let (mut q, mut qd) = (home, Vector6::zeros());
    let mut log = LogData {
        name: "newton-euler".into(),
        lines: Vec::with_capacity(n),
        t: Vec::with_capacity(n),
        q: Vec::with_capacity(n),
        qd: Vec::with_capacity(n),
        force: Vec::with_capacity(n),
        force_is_state: ramped,
        wrench: Vec::with_capacity(n),
        true_legs: None,
    };
    let control = |q: &Vector6<f64>, qd: &Vector6<f64>, t: f64| {
        let qr = home + Vector6::from_fn(|c, _| amp[c] * (w[c] * t).sin());
        let qdr = Vector6::from_fn(|c, _| amp[c] * w[c] * (w[c] * t).cos());
        let mut want = kp.component_mul(&(qr - q)) + kd.component_mul(&(qdr - qd));
        want[2] += mass * G;
        let mut map = Matrix6::zeros();
        for (i, (s, arm)) in legs(&geometry, q).iter().enumerate() {
            let m = arm.cross(s);
            map.set_column(i, &Vector6::new(s.x, s.y, s.z, m.x, m.y, m.z));
        }
        map.lu().solve(&want).unwrap()
    };
    let mut next = control(&q, &qd, 0.0);
    for k in 0..n {
        let t = k as f64 * DT;
        let tau = if ramped { next } else { control(&q, &qd, t) };
        if ramped {
            next = control(&q, &qd, t + DT);
        }
        let wrench = Vector6::new(
            1.5 * (1.3 * t).sin(),
            -0.8,
            2.0 * (0.7 * t).cos(),
            0.05 * (1.1 * t).sin(),
            0.02,
            -0.03 * (0.9 * t).cos(),
        );
        log.lines.push(k + 2);
        log.t.push(t);
        log.q.push(q);
        log.qd.push(qd);
        log.force.push(tau);
        log.wrench.push(wrench);
        let end = if ramped { next } else { tau };
        let f = |q: &Vector6<f64>, qd: &Vector6<f64>, s: f64| {
            let mut net = tau + (end - tau) * s;
            if let Some((b, fc, vs)) = &friction {
                let rates = leg_rates(&geometry, q, qd);
                for i in 0..6 {
                    net[i] -= b[i] * rates[i] + fc[i] * (rates[i] / vs).tanh();
                }
            }
            (
                *qd,
                newton_euler(&geometry, mass, &payload, q, qd, &net, &wrench),
            )
        };
        let h = DT / 8.0;
        for j in 0..8 {
            let s0 = j as f64 / 8.0;
            let (a1, b1) = f(&q, &qd, s0);
            let (a2, b2) = f(
                &(q + a1 * (h / 2.0)),
                &(qd + b1 * (h / 2.0)),
                s0 + 1.0 / 16.0,
            );
            let (a3, b3) = f(
                &(q + a2 * (h / 2.0)),
                &(qd + b2 * (h / 2.0)),
                s0 + 1.0 / 16.0,
            );
            let (a4, b4) = f(&(q + a3 * h), &(qd + b3 * h), s0 + 1.0 / 8.0);
            q += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
            qd += (b1 + b2 * 2.0 + b3 * 2.0 + b4) * (h / 6.0);
        }
    }
    log
}

fn truth() -> [f64; 10] {
    let (m, p) = body();
    InertialParameters::from_body(m, &p).to_vector()
}

/// Per-parameter scale for relative errors: m, m·|c|, the largest inertia entry.
fn scales(pi: &[f64; 10]) -> [f64; 10] {
    let h = pi[1..4].iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let i = pi[4..].iter().fold(0.0f64, |a, x| a.max(x.abs()));
    std::array::from_fn(|k| match k {
        0 => pi[0],
        1..=3 => h,
        _ => i,
    })
}

/// Noise-free held-force data: the momentum form is exact for the acceleration terms and
/// fourth order for the rest, so π is recovered to 1e-9 of each parameter's scale (the RK4
/// and Simpson errors at dt = 1 ms; a wrong sign anywhere in the equations is off by O(1)).
#[test]
fn identification_recovers_a_body_simulated_by_newton_euler() {
    let log = simulate(3000);
    let options = IdentifyOptions {
        typical_mass: 1.6,
        ..IdentifyOptions::default()
    };
    let id = identify(&[log], &Geometry::paper(), &options).unwrap();
    // 3000 samples are 2999 periods, six equations each.
    assert_eq!((id.periods, id.equations), (2999, 6 * 2999));
    let pi = truth();
    let scale = scales(&pi);
    for k in 0..10 {
        let err = (id.estimate[k] - pi[k]).abs() / scale[k];
        assert!(
            err < 1e-9,
            "{}: {} vs true {} (relative {err:e})",
            id.names[k],
            id.estimate[k],
            pi[k]
        );
    }
    let (m, body) = id.body.unwrap();
    assert!((m - 1.6).abs() < 1e-9 * 1.6);
    assert!((body.com_offset - self::body().1.com_offset).amax() < 1e-9);
    assert!(id.relative_residual < 1e-8, "{}", id.relative_residual);
}

/// Without the disturbance in the log the same data do not fit: the wrench term is used with
/// its sign (its omission leaves a residual and biases π).
#[test]
fn the_logged_disturbance_enters_the_equations() {
    let mut log = simulate(3000);
    log.wrench.iter_mut().for_each(|w| *w = Vector6::zeros());
    let id = identify(&[log], &Geometry::paper(), &IdentifyOptions::default()).unwrap();
    assert!(id.relative_residual > 1e-3, "{}", id.relative_residual);
}

/// The reported standard errors against the empirical spread over 40 seeds of equation noise
/// (i.i.d. N(0, 0.02²) on each logged wrench component, the model's assumption): for every
/// parameter the ratio mean(reported SE) / std(estimates) lies in [0.6, 1.6]. The sampling
/// spread of a standard deviation over 40 seeds is ≈ 11 %, so this holds with margin, and
/// standard errors inflated or deflated by 2 or more fail it.
#[test]
fn standard_errors_match_the_spread_over_seeds() {
    let clean = simulate(1500);
    let seeds = 40;
    let noise = Normal::new(0.0, 0.02).unwrap();
    let mut estimates = vec![[0.0; 10]; seeds];
    let mut reported = [0.0; 10];
    for (s, est) in estimates.iter_mut().enumerate() {
        let mut rng = ChaCha8Rng::seed_from_u64(100 + s as u64);
        let mut log = clean.clone();
        for w in log.wrench.iter_mut() {
            *w += Vector6::from_fn(|_, _| noise.sample(&mut rng));
        }
        let id = identify(&[log], &Geometry::paper(), &IdentifyOptions::default()).unwrap();
        est.copy_from_slice(&id.estimate[..10]);
        for (r, se) in reported.iter_mut().zip(&id.std_error) {
            *r += se / seeds as f64;
        }
    }
    for k in 0..10 {
        let mean = estimates.iter().map(|e| e[k]).sum::<f64>() / seeds as f64;
        let var = estimates.iter().map(|e| (e[k] - mean).powi(2)).sum::<f64>() / (seeds - 1) as f64;
        let ratio = reported[k] / var.sqrt();
        assert!(
            (0.6..=1.6).contains(&ratio),
            "parameter {k}: reported SE {:e}, empirical spread {:e}, ratio {ratio}",
            reported[k],
            var.sqrt()
        );
        // The estimates are unbiased: the mean lies within 4 empirical standard errors of
        // the mean of the truth.
        let pi = truth();
        assert!(
            (mean - pi[k]).abs() < 4.0 * var.sqrt() / (seeds as f64).sqrt() + 1e-6 * scales(&pi)[k],
            "parameter {k}: mean {mean} vs true {}",
            pi[k]
        );
    }
}

/// With friction in the legs of the simulation, identification with `friction` recovers π and
/// every leg's b and f_c (v_s = 0.05 m/s, smooth enough for the period's Simpson rule).
#[test]
fn identification_recovers_leg_friction() {
    let b = [3.0, 4.0, 5.0, 3.5, 4.5, 2.5];
    let fc = [1.0, 0.8, 1.2, 0.9, 1.1, 0.7];
    let vs = 0.05;
    let log = simulate_with(4000, Some((b, fc, vs)), false);
    let options = IdentifyOptions {
        friction: true,
        velocity_scale: vs,
        typical_mass: 1.6,
        ..IdentifyOptions::default()
    };
    let id = identify(std::slice::from_ref(&log), &Geometry::paper(), &options).unwrap();
    let pi = truth();
    let scale = scales(&pi);
    for k in 0..10 {
        let err = (id.estimate[k] - pi[k]).abs() / scale[k];
        assert!(
            err < 1e-6,
            "{}: {} vs {} ({err:e})",
            id.names[k],
            id.estimate[k],
            pi[k]
        );
    }
    let (eb, efc) = id.friction().unwrap();
    for i in 0..6 {
        assert!(
            (eb[i] - b[i]).abs() < 1e-5 * b[i],
            "b{}: {} vs {}",
            i + 1,
            eb[i],
            b[i]
        );
        assert!(
            (efc[i] - fc[i]).abs() < 1e-5 * fc[i],
            "fc{}: {} vs {}",
            i + 1,
            efc[i],
            fc[i]
        );
    }
    assert_eq!(id.names[10], "b1");
    assert_eq!(id.names[21], "fc6");
    assert!(id.relative_residual < 1e-7, "{}", id.relative_residual);
    assert!(id.warnings.is_empty(), "{:?}", id.warnings);
    // The physical model file carries the physical estimate's friction, leg by leg.
    let physical = id.physical.as_ref().unwrap();
    let text = physical_model_toml(&id, &["log.csv".into()]).unwrap();
    let line = text.lines().find(|l| l.starts_with("friction = ")).unwrap();
    let (viscous, coulomb) = line.split_once("coulomb").unwrap();
    let parse = |part: &str| -> Vec<f64> {
        let inner = &part[part.find('[').unwrap() + 1..part.find(']').unwrap()];
        inner
            .split(',')
            .map(|t| t.trim().parse().unwrap())
            .collect()
    };
    assert_eq!(parse(viscous), physical.estimate[10..16].to_vec());
    assert_eq!(parse(coulomb), physical.estimate[16..22].to_vec());
    for (i, want) in fc.iter().enumerate() {
        assert!(
            (physical.estimate[16 + i] - want).abs() < 1e-4,
            "{:?}",
            physical.estimate
        );
    }
    // Without the friction columns the same data leave a residual and no friction estimate.
    let plain = identify(
        &[log],
        &Geometry::paper(),
        &IdentifyOptions {
            friction: false,
            ..options
        },
    )
    .unwrap();
    assert!(plain.friction().is_none());
    assert!(
        plain.relative_residual > 1e-3,
        "{}",
        plain.relative_residual
    );
}

/// Logged forces that are a state (linear over each period from τ_k to τ_k+1): the
/// equations integrate the ramp, π is recovered; read as held forces the same log does not fit.
#[test]
fn forces_logged_as_a_state_are_integrated_as_a_ramp() {
    let log = simulate_with(3000, None, true);
    let options = IdentifyOptions {
        typical_mass: 1.6,
        ..IdentifyOptions::default()
    };
    let id = identify(std::slice::from_ref(&log), &Geometry::paper(), &options).unwrap();
    let pi = truth();
    let scale = scales(&pi);
    for k in 0..10 {
        let err = (id.estimate[k] - pi[k]).abs() / scale[k];
        assert!(
            err < 1e-8,
            "{}: {} vs {} ({err:e})",
            id.names[k],
            id.estimate[k],
            pi[k]
        );
    }
    assert!(id.relative_residual < 1e-7, "{}", id.relative_residual);
    let held = LogData {
        force_is_state: false,
        ..log
    };
    let id = identify(&[held], &Geometry::paper(), &options).unwrap();
    assert!(id.relative_residual > 1e-4, "{}", id.relative_residual);
}

/// A leg whose friction pushes (b₃ < 0 in the simulation) is identified as such and warned of,
/// naming the parameter; the physical legs are not.
#[test]
fn a_pushing_friction_is_warned_of() {
    let b = [3.0, 4.0, -2.0, 3.5, 4.5, 2.5];
    let fc = [1.0, 0.8, 1.2, 0.9, 1.1, 0.7];
    let log = simulate_with(3000, Some((b, fc, 0.05)), false);
    let options = IdentifyOptions {
        friction: true,
        velocity_scale: 0.05,
        typical_mass: 1.6,
        ..IdentifyOptions::default()
    };
    let id = identify(&[log], &Geometry::paper(), &options).unwrap();
    assert!((id.friction().unwrap().0[2] + 2.0).abs() < 1e-4);
    assert_eq!(id.warnings.len(), 1, "{:?}", id.warnings);
    assert!(id.warnings[0].starts_with("b3 = "), "{:?}", id.warnings);
}

/// Legs without friction, identified with friction, on noisy data: every b and f_c is zero
/// within its noise (|estimate| < 4 standard errors), and none is warned of, as friction
/// that does not push is no remark to make.
#[test]
fn friction_that_is_absent_is_found_absent_and_not_warned_of() {
    let mut log = simulate_with(3000, None, false);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let noise = Normal::new(0.0, 0.02).unwrap();
    for w in log.wrench.iter_mut() {
        *w += Vector6::from_fn(|_, _| noise.sample(&mut rng));
    }
    let options = IdentifyOptions {
        friction: true,
        velocity_scale: 0.05,
        typical_mass: 1.6,
        ..IdentifyOptions::default()
    };
    let id = identify(&[log], &Geometry::paper(), &options).unwrap();
    for k in 10..22 {
        let (v, se) = (id.estimate[k], id.std_error[k]);
        assert!(
            se > 0.0 && v.abs() < 4.0 * se,
            "{}: {v:e} ± {se:e}",
            id.names[k]
        );
    }
    assert!(id.warnings.is_empty(), "{:?}", id.warnings);
}

/// Weighted least squares: with noise of a different standard deviation σ_c on each logged
/// wrench component, the weights are 1/σ_c (within 10 %: 1500 periods, 10 unknowns).
#[test]
fn weights_are_the_inverse_noise_of_each_component() {
    let sigma = [0.01, 0.02, 0.04, 0.001, 0.002, 0.004];
    let mut log = simulate(1500);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let unit = Normal::new(0.0, 1.0).unwrap();
    for w in log.wrench.iter_mut() {
        *w += Vector6::from_fn(|c, _| sigma[c] * unit.sample(&mut rng));
    }
    let options = IdentifyOptions {
        weighted: true,
        typical_mass: 1.6,
        ..IdentifyOptions::default()
    };
    let id = identify(&[log], &Geometry::paper(), &options).unwrap();
    let weights = id.weights.unwrap();
    for c in 0..6 {
        let ratio = weights[c] * sigma[c];
        assert!(
            (ratio - 1.0).abs() < 0.1,
            "component {c}: weight {} for σ {}",
            weights[c],
            sigma[c]
        );
    }
    // The weighted fit is unbiased: each parameter within 4 of its standard errors of the
    // truth (the weights scale the regressor's rows and the right-hand side alike).
    for (k, truth) in truth().iter().enumerate() {
        let (v, se) = (id.estimate[k], id.std_error[k]);
        assert!(
            (v - truth).abs() < 4.0 * se,
            "{}: {v} ± {se:e} vs true {truth}",
            id.names[k]
        );
    }
    let plain = identify(
        &[simulate(50)],
        &Geometry::paper(),
        &IdentifyOptions::default(),
    )
    .unwrap();
    assert!(plain.weights.is_none());
}

/// The relative residual of an estimate on a log, ‖Y θ − b‖/‖b‖ summed equation by equation,
/// is the one the fit reports from its QR for its own estimate, and is zero to the model's
/// accuracy for the true parameters on clean data.
#[test]
fn the_validation_residual_is_the_fit_s_relative_residual() {
    let mut log = simulate(1500);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let noise = Normal::new(0.0, 0.05).unwrap();
    let clean = log.clone();
    for w in log.wrench.iter_mut() {
        *w += Vector6::from_fn(|_, _| noise.sample(&mut rng));
    }
    let options = IdentifyOptions::default();
    let geometry = Geometry::paper();
    let id = identify(std::slice::from_ref(&log), &geometry, &options).unwrap();
    assert!(id.relative_residual > 1e-3);
    let v = validation_residual(&[log], &geometry, &options, &id.estimate).unwrap();
    assert!(
        (v / id.relative_residual - 1.0).abs() < 1e-9,
        "{v} vs {}",
        id.relative_residual
    );
    let exact = validation_residual(&[clean], &geometry, &options, &truth()).unwrap();
    assert!(exact < 1e-9, "{exact}");
}

/// The reported condition number is that of the regressor with the parameters at their
/// typical magnitudes D = diag(m_s, m_s r_s ×3, m_s r_s² ×6), r_s the largest platform anchor
/// distance (0.1 m here): computed here from the normal matrix G = AᵀA/‖b‖², read off the
/// validation residual Q(θ) = ‖Aθ − b‖²/‖b‖² by polarisation (G_jk = (Q(u_j + u_k) − Q(u_j) −
/// Q(u_k) + 1)/2 for u_j = s d_j e_j, s = 10³), as √κ(D G D) by a symmetric eigensolver;
/// nothing of the fit's QR or SVD. The same to 1e-9 relative, for two typical masses.
#[test]
fn the_condition_number_is_that_of_the_regressor_at_typical_magnitudes() {
    let log = simulate(1500);
    let geometry = Geometry::paper();
    let radius = geometry
        .platform_anchors()
        .iter()
        .map(|b| b.norm())
        .fold(0.0, f64::max);
    assert!((radius - 0.1).abs() < 1e-12, "{radius}");
    for mass in [1.6, 40.0] {
        let options = IdentifyOptions {
            typical_mass: mass,
            ..IdentifyOptions::default()
        };
        let id = identify(std::slice::from_ref(&log), &geometry, &options).unwrap();
        let d: [f64; 10] = std::array::from_fn(|k| match k {
            0 => mass,
            1..=3 => mass * radius,
            _ => mass * radius * radius,
        });
        let s = 1e3;
        let q = |u: &[(usize, f64)]| {
            let mut theta = [0.0; 10];
            for (k, v) in u {
                theta[*k] += v;
            }
            validation_residual(std::slice::from_ref(&log), &geometry, &options, &theta)
                .unwrap()
                .powi(2)
        };
        let single: Vec<f64> = (0..10).map(|j| q(&[(j, s * d[j])])).collect();
        let g = nalgebra::DMatrix::from_fn(10, 10, |j, k| {
            (q(&[(j, s * d[j]), (k, s * d[k])]) - single[j] - single[k] + 1.0) / (2.0 * s * s)
        });
        let eig = nalgebra::SymmetricEigen::new(g).eigenvalues;
        let want = (eig.max() / eig.min()).sqrt();
        assert!(
            (id.condition_number / want - 1.0).abs() < 1e-9,
            "typical mass {mass}: reported {} vs {want}",
            id.condition_number
        );
    }
}

/// One period is six equations for ten unknowns: refused, asking for 3 samples (two periods'
/// twelve equations, and one more sample); with averaging, for enough averaged blocks.
#[test]
fn too_short_a_log_is_refused_with_the_samples_it_needs() {
    let log = simulate(2);
    match identify(&[log], &Geometry::paper(), &IdentifyOptions::default()) {
        Err(IdentifyError::TooFewRows {
            rows,
            parameters,
            needed,
        }) => assert_eq!((rows, parameters, needed), (6, 10, 3)),
        other => panic!("{other:?}"),
    }
    // Averaging 10 periods into an equation, 11 samples give one block of six equations: two
    // blocks need 20 periods, 21 samples; with friction's 22 unknowns, four blocks, 41.
    for (friction, samples, rows, parameters, needed) in
        [(false, 11, 6, 10, 21), (true, 31, 18, 22, 41)]
    {
        let options = IdentifyOptions {
            average: 10,
            friction,
            ..IdentifyOptions::default()
        };
        match identify(&[simulate(samples)], &Geometry::paper(), &options) {
            Err(IdentifyError::TooFewRows {
                rows: r,
                parameters: p,
                needed: n,
            }) => assert_eq!((r, p, n), (rows, parameters, needed)),
            other => panic!("{other:?}"),
        }
    }
}

/// A platform held still (no rotation, no acceleration) shows its weight only: the inertia
/// tensor cannot be identified, and the error names its six entries.
#[test]
fn a_still_platform_cannot_give_its_inertia() {
    let log = simulate(200);
    let still = LogData {
        q: vec![log.q[0]; 200],
        qd: vec![Vector6::zeros(); 200],
        force: vec![log.force[0]; 200],
        wrench: vec![Vector6::zeros(); 200],
        ..log
    };
    match identify(&[still], &Geometry::paper(), &IdentifyOptions::default()) {
        Err(IdentifyError::Unidentifiable { names, directions }) => {
            // In the parameters' order; with the platform level, the weight's moment
            // m g (c_y, −c_x, 0) does not show c_z either.
            assert_eq!(
                names,
                ["m*cz", "Ixx_P", "Ixy_P", "Ixz_P", "Iyy_P", "Iyz_P", "Izz_P"],
                "{directions:?}"
            );
            assert!(!directions.is_empty());
            assert!(
                directions.iter().all(|(ratio, _)| *ratio <= 1e-5),
                "{directions:?}"
            );
        }
        other => panic!("{other:?}"),
    }
}

/// Logged true leg lengths are checked against the geometry: those of the paper's geometry
/// pass, those of another one are refused at the first row's line.
#[test]
fn logged_leg_lengths_must_fit_the_geometry() {
    let mut log = simulate(300);
    let paper = Geometry::paper();
    let other = Geometry::from_radii(0.21, 0.10, 20f64.to_radians(), 100f64.to_radians()).unwrap();
    let lengths = |g: &Geometry| {
        log.q
            .iter()
            .map(|q| g.leg_lengths(q).unwrap())
            .collect::<Vec<_>>()
    };
    let (good, bad) = (lengths(&paper), lengths(&other));
    log.true_legs = Some((log.q.clone(), good));
    assert!(
        identify(
            std::slice::from_ref(&log),
            &paper,
            &IdentifyOptions::default()
        )
        .is_ok()
    );
    log.true_legs = Some((log.q.clone(), bad));
    match identify(&[log], &paper, &IdentifyOptions::default()) {
        Err(IdentifyError::Pose { line, .. }) => assert_eq!(line, 2),
        other => panic!("{other:?}"),
    }
}

/// Averaging n periods into one equation averages their noise: with i.i.d. N(0, σ²) on each
/// logged wrench component, the residual RMS per equation is σ·√((rows − p)/rows) for n = 1
/// and σ/√n times that for n = 4 (within 10 %), and π is the same to its standard errors.
#[test]
fn averaged_equations_carry_the_averaged_noise() {
    let sigma = 0.02;
    let mut log = simulate(2400);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let noise = Normal::new(0.0, sigma).unwrap();
    for w in log.wrench.iter_mut() {
        *w += Vector6::from_fn(|_, _| noise.sample(&mut rng));
    }
    for n in [1usize, 4] {
        let options = IdentifyOptions {
            average: n,
            typical_mass: 1.6,
            ..IdentifyOptions::default()
        };
        let id = identify(std::slice::from_ref(&log), &Geometry::paper(), &options).unwrap();
        let rows = id.equations as f64;
        let expected = sigma / (n as f64).sqrt() * ((rows - 10.0) / rows).sqrt();
        assert!(
            (id.residual_rms / expected - 1.0).abs() < 0.1,
            "average {n}: residual RMS {} vs {expected} ({} equations)",
            id.residual_rms,
            id.equations
        );
        let pi = truth();
        for (k, want) in pi.iter().enumerate() {
            assert!(
                (id.estimate[k] - want).abs() < 5.0 * id.std_error[k],
                "average {n}, {}: {} vs {want} (se {})",
                id.names[k],
                id.estimate[k],
                id.std_error[k]
            );
        }
    }
}
