//! Physics tests of the SPEC §2 rigid-body platform.

use nalgebra::{Matrix3, Vector3, Vector6};
use proptest::prelude::*;
use stewart_dynamics::{
    DisturbanceSchedule, DisturbanceSpec, DynamicsError, Plant, RigidBodyParams, Rk4,
    StewartPlatform, WrenchComponent,
};
use stewart_kinematics::strategies::{NEUTRAL, leg_forces, pose_and_velocity, reachable_pose};
use stewart_kinematics::{Geometry, KinematicsError};

fn state(q: &Vector6<f64>, qd: &Vector6<f64>) -> [f64; 12] {
    let mut s = [0.0; 12];
    s[..6].copy_from_slice(q.as_slice());
    s[6..].copy_from_slice(qd.as_slice());
    s
}

fn unlimited(params: RigidBodyParams) -> StewartPlatform {
    StewartPlatform::new(
        Geometry::paper(),
        params,
        f64::INFINITY,
        DisturbanceSchedule::none(),
    )
    .unwrap()
}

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

/// The rigid body of SPEC §2 by Newton–Euler in frame A, independent of the crate's E, Ė, M, C:
/// m p̈ = Σ ŝᵢτᵢ + f_d − m g ẑ,  I_A ω̇ + ω × I_A ω = Σ bᵢ × ŝᵢτᵢ + n_d,
/// with ω = ψ̇ ẑ + θ̇ u + φ̇ v (u = Rz ŷ, v = Rz Ry x̂) differentiated for η̈.
fn newton_euler(
    geometry: &Geometry,
    params: &RigidBodyParams,
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    tau: &Vector6<f64>,
    wrench: &Vector6<f64>,
) -> Vector6<f64> {
    let (phi_d, theta_d, psi_d) = (qd[3], qd[4], qd[5]);
    let rz = rot_z(q[5]);
    let rzy = rz * rot_y(q[4]);
    let r = rzy * rot_x(q[3]);
    let p = Vector3::new(q[0], q[1], q[2]);
    let mut force = Vector3::new(wrench[0], wrench[1], wrench[2]);
    let mut moment = Vector3::new(wrench[3], wrench[4], wrench[5]);
    for i in 0..6 {
        let arm = r * geometry.platform_anchors()[i];
        let leg = p + arm - geometry.base_anchors()[i];
        let f = leg.normalize() * tau[i];
        force += f;
        moment += arm.cross(&f);
    }
    force.z -= params.mass * params.gravity;
    let p_dd = force / params.mass;
    let z = Vector3::z();
    let u = rz * Vector3::y();
    let v = rzy * Vector3::x();
    let omega = z * psi_d + u * theta_d + v * phi_d;
    let inertia = r * Matrix3::from_diagonal(&params.inertia) * r.transpose();
    let omega_dot = inertia
        .lu()
        .solve(&(moment - omega.cross(&(inertia * omega))))
        .unwrap();
    let u_dot = (z * psi_d).cross(&u);
    let v_dot = (z * psi_d + u * theta_d).cross(&v);
    let basis = Matrix3::from_columns(&[v, u, z]);
    let eta_dd = basis
        .lu()
        .solve(&(omega_dot - u_dot * theta_d - v_dot * phi_d))
        .unwrap();
    Vector6::new(p_dd.x, p_dd.y, p_dd.z, eta_dd.x, eta_dd.y, eta_dd.z)
}

fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let den: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt();
    num / den.max(f64::MIN_POSITIVE)
}

fn wrench_strategy() -> impl Strategy<Value = Vector6<f64>> {
    (
        proptest::array::uniform3(-10.0..10.0f64),
        proptest::array::uniform3(-0.5..0.5f64),
    )
        .prop_map(|(f, n)| Vector6::new(f[0], f[1], f[2], n[0], n[1], n[2]))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// The plant's q̈ agrees with the independent Newton–Euler computation to 1e-12 relative,
    /// per block (translation, rotation).
    #[test]
    fn derivative_matches_newton_euler((q, qd) in pose_and_velocity(), tau in leg_forces(),
                                       w in wrench_strategy()) {
        let params = RigidBodyParams::paper();
        let plant = unlimited(params);
        let qdd = plant.acceleration(&q, &qd, &tau, &w).unwrap();
        let ne = newton_euler(plant.geometry(), &params, &q, &qd, &tau, &w);
        let et = rel_err(&qdd.as_slice()[..3], &ne.as_slice()[..3]);
        let er = rel_err(&qdd.as_slice()[3..], &ne.as_slice()[3..]);
        prop_assert!(et < 1e-12 && er < 1e-12, "translation {et:e} rotation {er:e}");
        // The plant's own derivative (forces within the limit) gives the same q̈.
        let s = state(&q, &qd);
        let mut out = [0.0; 12];
        StewartPlatform::paper().derivative(0.0, &s, tau.as_slice(), &mut out).unwrap();
        let ne0 = newton_euler(plant.geometry(), &params, &q, &qd, &tau, &Vector6::zeros());
        prop_assert_eq!(&out[..6], qd.as_slice());
        prop_assert!(rel_err(&out[6..9], &ne0.as_slice()[..3]) < 1e-12);
        prop_assert!(rel_err(&out[9..], &ne0.as_slice()[3..]) < 1e-12);
    }

    /// The q-space terms solve to the same q̈: M q̈ = Jᵀτ + Tᵀw − Cq̇ − G.
    #[test]
    fn q_space_terms_match_the_acceleration((q, qd) in pose_and_velocity(), tau in leg_forces(),
                                            w in wrench_strategy()) {
        let plant = unlimited(RigidBodyParams::paper());
        let terms = plant.terms(&q, &qd).unwrap();
        let e = stewart_kinematics::euler_rate_map(&Vector3::new(q[3], q[4], q[5]));
        let mut tw = w;
        let n = e.transpose() * Vector3::new(w[3], w[4], w[5]);
        tw.fixed_rows_mut::<3>(3).copy_from(&n);
        let rhs = terms.jacobian.transpose() * tau + tw - terms.coriolis - terms.gravity;
        let qdd_terms = terms.mass.lu().solve(&rhs).unwrap();
        let qdd = plant.acceleration(&q, &qd, &tau, &w).unwrap();
        prop_assert!(rel_err(&qdd_terms.as_slice()[..3], &qdd.as_slice()[..3]) < 1e-12);
        prop_assert!(rel_err(&qdd_terms.as_slice()[3..], &qdd.as_slice()[3..]) < 1e-11);
        prop_assert_eq!(terms.jacobian, plant.geometry().jacobian(&q).unwrap());
        prop_assert!((terms.mass - terms.mass.transpose()).amax() < 1e-18);
    }

    /// Leg forces solving Jᵀτ = G hold any reachable pose at rest.
    #[test]
    fn gravity_compensation_holds_reachable_poses(q in reachable_pose()) {
        let plant = StewartPlatform::paper();
        let terms = plant.terms(&q, &Vector6::zeros()).unwrap();
        let tau = terms.jacobian.transpose().lu().solve(&terms.gravity).unwrap();
        prop_assume!(tau.amax() < plant.force_limit());
        let mut out = [0.0; 12];
        plant.derivative(0.0, &state(&q, &Vector6::zeros()), tau.as_slice(), &mut out).unwrap();
        let qdd = Vector6::from_column_slice(&out[6..]);
        prop_assert!(qdd.norm() < 1e-11, "|q̈| = {:e}", qdd.norm());
    }
}

#[test]
fn gravity_compensation_holds_the_neutral_pose() {
    let plant = StewartPlatform::paper();
    let q = Vector6::from(NEUTRAL);
    let terms = plant.terms(&q, &Vector6::zeros()).unwrap();
    let tau = terms
        .jacobian
        .transpose()
        .lu()
        .solve(&terms.gravity)
        .unwrap();
    // By symmetry every leg carries the same force.
    for i in 1..6 {
        assert!((tau[i] - tau[0]).abs() < 1e-12 * tau[0].abs());
    }
    let mut out = [0.0; 12];
    plant
        .derivative(0.0, &state(&q, &Vector6::zeros()), tau.as_slice(), &mut out)
        .unwrap();
    let qdd = Vector6::from_column_slice(&out[6..]);
    assert!(qdd.norm() < 1e-12, "|q̈| = {:e}", qdd.norm());
    assert!(tau.sum() > 0.0, "legs push up against gravity");
}

fn kinetic_energy_and_momentum(params: &RigidBodyParams, s: &[f64]) -> (f64, Vector3<f64>) {
    let r = rot_z(s[5]) * rot_y(s[4]) * rot_x(s[3]);
    let omega = Vector3::z() * s[11]
        + rot_z(s[5]) * Vector3::y() * s[10]
        + rot_z(s[5]) * rot_y(s[4]) * Vector3::x() * s[9];
    let inertia = r * Matrix3::from_diagonal(&params.inertia) * r.transpose();
    let v = Vector3::new(s[6], s[7], s[8]);
    let h = inertia * omega;
    (
        0.5 * params.mass * v.norm_squared() + 0.5 * omega.dot(&h),
        h,
    )
}

#[test]
fn free_body_conserves_energy_and_angular_momentum() {
    let params = RigidBodyParams {
        gravity: 0.0,
        ..RigidBodyParams::paper()
    };
    let plant = unlimited(params);
    let cases = [
        (
            Vector6::new(0.0, 0.0, 0.25, 0.1, -0.05, 0.2),
            Vector6::new(0.02, -0.01, 0.03, 0.3, -0.2, 2.0),
        ),
        (
            Vector6::new(0.01, 0.02, 0.3, -0.2, 0.15, -1.0),
            Vector6::new(-0.01, 0.0, 0.02, -0.4, 0.3, -1.5),
        ),
    ];
    for (q, qd) in cases {
        let mut s = state(&q, &qd);
        let (e0, h0) = kinetic_energy_and_momentum(&params, &s);
        let mut rk4 = Rk4::new(12, 1).unwrap();
        let zero = [0.0; 6];
        let (mut max_de, mut max_dh) = (0.0f64, 0.0f64);
        for k in 0..10_000 {
            rk4.step(&plant, k as f64 * 1e-3, 1e-3, &mut s, &zero)
                .unwrap();
            let (e, h) = kinetic_energy_and_momentum(&params, &s);
            max_de = max_de.max((e - e0).abs() / e0);
            max_dh = max_dh.max((h - h0).norm() / h0.norm());
        }
        assert!(max_de < 1e-6, "energy drift {max_de:e}");
        assert!(max_dh < 1e-6, "angular momentum drift {max_dh:e}");
        // The body really tumbled (ψ turned by more than a radian).
        assert!((s[5] - q[5]).abs() > 1.0);
    }
}

#[test]
fn free_fall_follows_the_parabola() {
    let plant = StewartPlatform::paper();
    let z0 = 0.25;
    let vz0 = 0.4;
    let mut s = state(
        &Vector6::new(0.0, 0.0, z0, 0.0, 0.0, 0.0),
        &Vector6::new(0.0, 0.0, vz0, 0.0, 0.0, 0.0),
    );
    let mut rk4 = Rk4::new(12, 1).unwrap();
    let dt = 1e-3;
    for k in 0..100 {
        rk4.step(&plant, k as f64 * dt, dt, &mut s, &[0.0; 6])
            .unwrap();
        let t = (k + 1) as f64 * dt;
        let z = z0 + vz0 * t - 0.5 * 9.81 * t * t;
        assert!((s[2] - z).abs() < 1e-14, "t {t}: {} vs {z}", s[2]);
        assert!((s[8] - (vz0 - 9.81 * t)).abs() < 1e-13);
        for i in [0, 1, 3, 4, 5, 6, 7, 9, 10, 11] {
            assert_eq!(s[i], 0.0);
        }
    }
}

#[test]
fn saturation_is_applied_inside_the_plant() {
    let plant = StewartPlatform::paper();
    let s = state(&Vector6::from(NEUTRAL), &Vector6::zeros());
    let commanded = [500.0, -500.0, 20.0, 100.0, -1e9, 0.0];
    let mut applied = [0.0; 6];
    plant.saturate(&commanded, &mut applied);
    assert_eq!(applied, [100.0, -100.0, 20.0, 100.0, -100.0, 0.0]);
    let (mut a, mut b) = ([0.0; 12], [0.0; 12]);
    plant.derivative(0.0, &s, &commanded, &mut a).unwrap();
    plant.derivative(0.0, &s, &applied, &mut b).unwrap();
    assert_eq!(a, b);
}

#[test]
fn disturbance_is_a_physical_wrench() {
    let params = RigidBodyParams {
        gravity: 0.0,
        ..RigidBodyParams::paper()
    };
    let schedule = DisturbanceSchedule::new(vec![
        DisturbanceSpec::pulse(WrenchComponent::Fz, 0.0, 1.0, 5.0),
        DisturbanceSpec::pulse(WrenchComponent::Mx, 0.0, 1.0, 0.05),
    ])
    .unwrap();
    let plant = StewartPlatform::new(Geometry::paper(), params, 100.0, schedule).unwrap();
    let mut out = [0.0; 12];
    let s = state(&Vector6::from(NEUTRAL), &Vector6::zeros());
    plant.derivative(0.5, &s, &[0.0; 6], &mut out).unwrap();
    assert!((out[8] - 5.0 / params.mass).abs() < 1e-15);
    assert!((out[9] - 0.05 / params.inertia.x).abs() < 1e-12);
    plant.derivative(1.0, &s, &[0.0; 6], &mut out).unwrap();
    assert_eq!(&out[6..], &[0.0; 6]);
}

#[test]
fn disturbance_is_evaluated_at_stage_times() {
    // A force pulse switching on at t = dt/2: RK4 sees it at stages 2, 3 and 4 only,
    // so Δż = dt/6·(0 + 2a + 2a + a) = 5/6·a·dt.
    let params = RigidBodyParams {
        gravity: 0.0,
        ..RigidBodyParams::paper()
    };
    let dt = 1e-3;
    let schedule = DisturbanceSchedule::new(vec![DisturbanceSpec::pulse(
        WrenchComponent::Fz,
        dt / 2.0,
        1.0,
        5.0,
    )])
    .unwrap();
    let plant = StewartPlatform::new(Geometry::paper(), params, 100.0, schedule).unwrap();
    let mut s = state(&Vector6::from(NEUTRAL), &Vector6::zeros());
    Rk4::new(12, 1)
        .unwrap()
        .step(&plant, 0.0, dt, &mut s, &[0.0; 6])
        .unwrap();
    let a = 5.0 / params.mass;
    assert!((s[8] - 5.0 / 6.0 * a * dt).abs() < 1e-16);
}

#[test]
fn rk4_substeps_equal_smaller_steps_and_converge_at_fourth_order() {
    let plant = StewartPlatform::paper();
    let q = Vector6::new(0.01, -0.02, 0.27, 0.2, -0.1, 0.3);
    let qd = Vector6::new(0.1, 0.05, -0.1, 1.0, -0.5, 0.8);
    let tau = [3.0, 4.0, 2.0, 5.0, 1.0, 3.0];
    let s0 = state(&q, &qd);
    let mut a = s0;
    Rk4::new(12, 2)
        .unwrap()
        .step(&plant, 0.0, 0.01, &mut a, &tau)
        .unwrap();
    let mut b = s0;
    let mut one = Rk4::new(12, 1).unwrap();
    one.step(&plant, 0.0, 0.005, &mut b, &tau).unwrap();
    one.step(&plant, 0.005, 0.005, &mut b, &tau).unwrap();
    assert_eq!(a, b);
    // Error against a fine reference scales as dt⁴.
    let run = |n: usize| {
        let mut s = s0;
        let mut rk = Rk4::new(12, n).unwrap();
        rk.step(&plant, 0.0, 0.1, &mut s, &tau).unwrap();
        s
    };
    let reference = run(4096);
    let err = |s: [f64; 12]| rel_err(&s, &reference);
    let ratio = err(run(32)) / err(run(64));
    assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
}

#[test]
fn measure_gives_the_leg_lengths() {
    let plant = StewartPlatform::paper();
    let q = Vector6::new(0.01, -0.02, 0.27, 0.2, -0.1, 0.3);
    let mut y = [0.0; 6];
    plant
        .measure(0.0, &state(&q, &Vector6::zeros()), &mut y)
        .unwrap();
    assert_eq!(
        y.as_slice(),
        plant.geometry().leg_lengths(&q).unwrap().as_slice()
    );
    assert_eq!(
        (plant.state_dim(), plant.input_dim(), plant.output_dim()),
        (12, 6, 6)
    );
}

#[test]
fn bad_inputs_give_typed_errors() {
    let geometry = Geometry::paper();
    let none = DisturbanceSchedule::none;
    let t20 = 20f64.to_radians();
    assert!(matches!(
        Geometry::from_radii(0.2, 0.1, t20, t20),
        Err(KinematicsError::ArchitectureSingular { .. })
    ));
    let negative_mass = RigidBodyParams {
        mass: -1.1324,
        ..RigidBodyParams::paper()
    };
    assert_eq!(
        StewartPlatform::new(geometry.clone(), negative_mass, 100.0, none()),
        Err(DynamicsError::InvalidMass { mass: -1.1324 })
    );
    let not_pd = RigidBodyParams {
        inertia: Vector3::new(0.0025, 0.0025, -0.005),
        ..RigidBodyParams::paper()
    };
    assert_eq!(
        StewartPlatform::new(geometry.clone(), not_pd, 100.0, none()),
        Err(DynamicsError::NonPositiveDefiniteInertia {
            axis: 2,
            value: -0.005
        })
    );
    for limit in [0.0, -5.0, f64::NAN] {
        assert!(matches!(
            StewartPlatform::new(geometry.clone(), RigidBodyParams::paper(), limit, none()),
            Err(DynamicsError::InvalidForceLimit { .. })
        ));
    }
    let plant = StewartPlatform::paper();
    let mut out = [0.0; 12];
    let mut s = state(&Vector6::from(NEUTRAL), &Vector6::zeros());
    s[7] = f64::NAN;
    assert!(matches!(
        plant.derivative(0.0, &s, &[0.0; 6], &mut out),
        Err(DynamicsError::NonFiniteState { index: 7, .. })
    ));
    let good = state(&Vector6::from(NEUTRAL), &Vector6::zeros());
    assert!(matches!(
        plant.derivative(
            0.0,
            &good,
            &[0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0],
            &mut out
        ),
        Err(DynamicsError::NonFiniteInput { index: 2, .. })
    ));
    assert!(matches!(
        plant.derivative(f64::NAN, &good, &[0.0; 6], &mut out),
        Err(DynamicsError::NonFiniteTime { .. })
    ));
    assert!(matches!(
        plant.derivative(0.0, &good[..11], &[0.0; 6], &mut out),
        Err(DynamicsError::DimensionMismatch {
            what: "state",
            expected: 12,
            actual: 11
        })
    ));
    // A pose where leg 1 has zero length.
    let d = geometry.base_anchors()[0] - geometry.platform_anchors()[0];
    let degenerate = state(
        &Vector6::new(d.x, d.y, d.z, 0.0, 0.0, 0.0),
        &Vector6::zeros(),
    );
    assert!(matches!(
        plant.derivative(0.0, &degenerate, &[0.0; 6], &mut out),
        Err(DynamicsError::Kinematics(KinematicsError::ZeroLengthLeg {
            leg: 1,
            ..
        }))
    ));
    assert!(matches!(
        plant.terms(
            &Vector6::new(d.x, d.y, d.z, 0.0, 0.0, 0.0),
            &Vector6::zeros()
        ),
        Err(DynamicsError::Kinematics(KinematicsError::ZeroLengthLeg {
            leg: 1,
            ..
        }))
    ));
    // Gimbal lock: E is singular, q̈ undefined.
    let lock = state(
        &Vector6::new(0.0, 0.0, 0.25, 0.0, std::f64::consts::FRAC_PI_2, 0.0),
        &Vector6::zeros(),
    );
    assert!(matches!(
        plant.derivative(0.0, &lock, &[0.0; 6], &mut out),
        Err(DynamicsError::Kinematics(
            KinematicsError::EulerSingular { .. }
        ))
    ));
    // The integrator rejects bad steps and leaves the state untouched on error.
    let mut rk4 = Rk4::new(12, 1).unwrap();
    let mut bad = s;
    assert!(rk4.step(&plant, 0.0, 1e-3, &mut bad, &[0.0; 6]).is_err());
    assert_eq!(bad[..7], s[..7]);
    assert!(bad[7].is_nan());
    let mut fine = good;
    assert_eq!(
        rk4.step(&plant, 0.0, 0.0, &mut fine, &[0.0; 6]),
        Err(DynamicsError::InvalidStep { dt: 0.0 })
    );
    assert!(matches!(
        rk4.step(
            &plant,
            0.0,
            1e-3,
            &mut fine,
            &[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]
        ),
        Err(DynamicsError::NonFiniteInput { index: 1, .. })
    ));
    assert_eq!(fine, good);
    assert!(matches!(
        Rk4::new(12, 0),
        Err(DynamicsError::InvalidSubsteps { substeps: 0 })
    ));
}

#[test]
fn disturbance_tables_deserialize_from_the_config() {
    #[derive(Debug, serde::Deserialize)]
    struct Config {
        disturbance: DisturbanceSchedule,
    }
    let text = r#"
        [[disturbance]]
        component = "mx"
        start = 2.0
        end = 8.0
        amplitude = 0.05

        [[disturbance]]
        component = "fz"
        start = 3.0
        end = 7.0
        amplitude = 5.0
        period = 1.0
        duty = 0.25
    "#;
    let config: Config = toml::from_str(text).unwrap();
    let terms = config.disturbance.terms();
    assert_eq!(
        terms[0],
        DisturbanceSpec::pulse(WrenchComponent::Mx, 2.0, 8.0, 0.05)
    );
    assert_eq!(terms[1].period, Some(1.0));
    assert_eq!(terms[1].duty, Some(0.25));
    assert_eq!(
        config.disturbance.wrench(3.1),
        Vector6::new(0.0, 0.0, 5.0, 0.05, 0.0, 0.0)
    );
    assert_eq!(
        config.disturbance.wrench(3.5),
        Vector6::new(0.0, 0.0, -5.0, 0.05, 0.0, 0.0)
    );
    let unknown = "[[disturbance]]\ncomponent = \"mx\"\nstart = 0.0\nend = 1.0\namplitude = 1.0\nphase = 2.0\n";
    assert!(toml::from_str::<Config>(unknown).is_err());
    let bad_component =
        "[[disturbance]]\ncomponent = \"Mx\"\nstart = 0.0\nend = 1.0\namplitude = 1.0\n";
    assert!(toml::from_str::<Config>(bad_component).is_err());
    let backwards =
        "[[disturbance]]\ncomponent = \"mx\"\nstart = 2.0\nend = 1.0\namplitude = 1.0\n";
    let err = toml::from_str::<Config>(backwards).unwrap_err().to_string();
    assert!(err.contains("disturbance[0].end"), "{err}");
    // Round trip through serde.
    let json = serde_json::to_string(&config.disturbance).unwrap();
    let back: DisturbanceSchedule = serde_json::from_str(&json).unwrap();
    assert_eq!(back, config.disturbance);
}
