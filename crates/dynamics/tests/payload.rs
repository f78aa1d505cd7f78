//! The payload body of SPEC §9 (centre of mass off P, full inertia) against an independent
//! Newton–Euler computation, its q-space terms, the c = 0 reduction and energy conservation.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use proptest::prelude::*;
use stewart_dynamics::{
    DisturbanceSchedule, DynamicsError, Payload, Plant, RigidBodyParams, Rk4, StewartPlatform,
};
use stewart_kinematics::Geometry;
use stewart_kinematics::strategies::{leg_forces, pose_and_velocity};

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

fn state(q: &Vector6<f64>, qd: &Vector6<f64>) -> [f64; 12] {
    let mut s = [0.0; 12];
    s[..6].copy_from_slice(q.as_slice());
    s[6..].copy_from_slice(qd.as_slice());
    s
}

fn platform(params: RigidBodyParams, payload: Payload) -> StewartPlatform {
    StewartPlatform::new(
        Geometry::paper(),
        params,
        f64::INFINITY,
        DisturbanceSchedule::none(),
    )
    .unwrap()
    .with_payload(payload)
    .unwrap()
}

/// ω in frame A and the Euler-rate basis (v, u, ẑ) with its time derivative applied to η̇:
/// ω = ψ̇ ẑ + θ̇ u + φ̇ v, u = Rz ŷ, v = Rz Ry x̂.
fn angular(q: &Vector6<f64>, qd: &Vector6<f64>) -> (Vector3<f64>, Matrix3<f64>, Vector3<f64>) {
    let (phi_d, theta_d, psi_d) = (qd[3], qd[4], qd[5]);
    let rz = rot_z(q[5]);
    let z = Vector3::z();
    let u = rz * Vector3::y();
    let v = rz * rot_y(q[4]) * Vector3::x();
    let omega = z * psi_d + u * theta_d + v * phi_d;
    let u_dot = (z * psi_d).cross(&u);
    let v_dot = (z * psi_d + u * theta_d).cross(&v);
    let basis = Matrix3::from_columns(&[v, u, z]);
    (omega, basis, u_dot * theta_d + v_dot * phi_d)
}

/// The payload body by Newton–Euler in frame A, solved as one 6×6 system for (p̈, α):
/// m(p̈ + α × r + ω × (ω × r)) = Σ ŝᵢτᵢ + f_d − m g ẑ (at the centre of mass) and, about P,
/// I_A α + ω × I_A ω + r × m a_c = Σ bᵢ × ŝᵢτᵢ + n_d + r × (−m g ẑ).
fn newton_euler(
    geometry: &Geometry,
    params: &RigidBodyParams,
    payload: &Payload,
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    tau: &Vector6<f64>,
    wrench: &Vector6<f64>,
) -> Vector6<f64> {
    let m = params.mass;
    let r = rot_z(q[5]) * rot_y(q[4]) * rot_x(q[3]);
    let p = Vector3::new(q[0], q[1], q[2]);
    let arm_c = r * payload.com_offset;
    let weight = Vector3::new(0.0, 0.0, -m * params.gravity);
    let mut force = Vector3::new(wrench[0], wrench[1], wrench[2]) + weight;
    let mut moment = Vector3::new(wrench[3], wrench[4], wrench[5]) + arm_c.cross(&weight);
    for i in 0..6 {
        let arm = r * geometry.platform_anchors()[i];
        let leg = p + arm - geometry.base_anchors()[i];
        let f = leg.normalize() * tau[i];
        force += f;
        moment += arm.cross(&f);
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

/// A payload: |cᵢ| ≤ 5 cm and I_c = Q diag(λ) Qᵀ with λ ∈ [1e-3, 1e-2] kg·m² and Q any rotation.
fn payload_strategy() -> impl Strategy<Value = Payload> {
    (
        proptest::array::uniform3(-0.05..0.05f64),
        proptest::array::uniform3(1e-3..1e-2f64),
        proptest::array::uniform3(-3.2..3.2f64),
    )
        .prop_map(|(c, lambda, a)| {
            let q = rot_z(a[0]) * rot_y(a[1]) * rot_x(a[2]);
            let i = q * Matrix3::from_diagonal(&Vector3::from(lambda)) * q.transpose();
            Payload {
                com_offset: Vector3::from(c),
                inertia: (i + i.transpose()) * 0.5,
            }
        })
}

fn mass_strategy() -> impl Strategy<Value = RigidBodyParams> {
    (0.5..3.0f64).prop_map(|mass| RigidBodyParams {
        mass,
        ..RigidBodyParams::paper()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// q̈ of the payload body agrees with the independent Newton–Euler solve to 1e-12 relative,
    /// per block, and the plant's derivative gives the same q̈.
    #[test]
    fn acceleration_matches_newton_euler((q, qd) in pose_and_velocity(), tau in leg_forces(),
                                         w in wrench_strategy(), payload in payload_strategy(),
                                         params in mass_strategy()) {
        let plant = platform(params, payload);
        let qdd = plant.acceleration(&q, &qd, &tau, &w).unwrap();
        let ne = newton_euler(plant.geometry(), &params, &payload, &q, &qd, &tau, &w);
        let et = rel_err(&qdd.as_slice()[..3], &ne.as_slice()[..3]);
        let er = rel_err(&qdd.as_slice()[3..], &ne.as_slice()[3..]);
        prop_assert!(et < 1e-12 && er < 1e-12, "translation {et:e} rotation {er:e}");
        let mut out = [0.0; 12];
        plant.derivative(0.0, &state(&q, &qd), tau.as_slice(), &mut out).unwrap();
        let ne0 = newton_euler(plant.geometry(), &params, &payload, &q, &qd, &tau, &Vector6::zeros());
        prop_assert_eq!(&out[..6], qd.as_slice());
        prop_assert!(rel_err(&out[6..9], &ne0.as_slice()[..3]) < 1e-12);
        prop_assert!(rel_err(&out[9..], &ne0.as_slice()[3..]) < 1e-12);
    }

    /// The q-space terms satisfy M q̈ + C q̇ + G = Jᵀτ + Tᵀw at the plant's q̈ to 1e-12
    /// (relative to the largest term), and M is symmetric positive definite.
    #[test]
    fn q_space_terms_balance((q, qd) in pose_and_velocity(), tau in leg_forces(),
                             w in wrench_strategy(), payload in payload_strategy(),
                             params in mass_strategy()) {
        let plant = platform(params, payload);
        let terms = plant.terms(&q, &qd).unwrap();
        let qdd = plant.acceleration(&q, &qd, &tau, &w).unwrap();
        let (_, basis, _) = angular(&q, &qd);
        let mut tw = w;
        let n = basis.transpose() * Vector3::new(w[3], w[4], w[5]);
        tw.fixed_rows_mut::<3>(3).copy_from(&n);
        let jt = terms.jacobian.transpose() * tau;
        let mq = terms.mass * qdd;
        let residual = mq + terms.coriolis + terms.gravity - jt - tw;
        let scale = [mq.amax(), terms.coriolis.amax(), terms.gravity.amax(), jt.amax(), tw.amax()]
            .into_iter()
            .fold(0.0f64, f64::max);
        prop_assert!(residual.amax() < 1e-12 * scale, "residual {:e} scale {scale:e}", residual.amax());
        prop_assert!((terms.mass - terms.mass.transpose()).amax() < 1e-15 * terms.mass.amax());
        prop_assert!(terms.mass.cholesky().is_some());
        // The kinetic energy ½ q̇ᵀ M q̇ is the body's, ½ m |v_c|² + ½ ωᵀ I_A ω.
        let (omega, _, _) = angular(&q, &qd);
        let r = rot_z(q[5]) * rot_y(q[4]) * rot_x(q[3]);
        let v_c = Vector3::new(qd[0], qd[1], qd[2]) + omega.cross(&(r * payload.com_offset));
        let ke = 0.5 * params.mass * v_c.norm_squared()
            + 0.5 * omega.dot(&(r * payload.inertia * r.transpose() * omega));
        let ke_q = 0.5 * qd.dot(&(terms.mass * qd));
        prop_assert!((ke - ke_q).abs() <= 1e-12 * ke, "{ke} vs {ke_q}");
    }

    /// With c = 0 and a diagonal I_c, the general terms equal the SPEC §2 ones to 1e-12.
    #[test]
    fn zero_offset_reduces_to_the_rigid_body((q, qd) in pose_and_velocity(), tau in leg_forces(),
                                            w in wrench_strategy(),
                                            moments in proptest::array::uniform3(1e-3..1e-2f64)) {
        let params = RigidBodyParams {
            inertia: Vector3::from(moments),
            ..RigidBodyParams::paper()
        };
        let old = StewartPlatform::new(Geometry::paper(), params, f64::INFINITY,
                                       DisturbanceSchedule::none()).unwrap();
        let new = platform(params, Payload::principal(Vector3::zeros(), params.inertia));
        let (a, b) = (old.terms(&q, &qd).unwrap(), new.terms(&q, &qd).unwrap());
        prop_assert!((a.mass - b.mass).amax() <= 1e-12 * a.mass.amax());
        prop_assert!((a.coriolis - b.coriolis).amax() <= 1e-12 * a.coriolis.amax().max(1e-300));
        prop_assert_eq!(a.gravity, b.gravity);
        prop_assert_eq!(a.jacobian, b.jacobian);
        let qa = old.acceleration(&q, &qd, &tau, &w).unwrap();
        let qb = new.acceleration(&q, &qd, &tau, &w).unwrap();
        prop_assert!(rel_err(&qb.as_slice()[..3], &qa.as_slice()[..3]) < 1e-12);
        prop_assert!(rel_err(&qb.as_slice()[3..], &qa.as_slice()[3..]) < 1e-12);
    }
}

/// Kinetic energy, linear momentum and angular momentum about the centre of mass.
fn invariants(params: &RigidBodyParams, payload: &Payload, s: &[f64]) -> (f64, Vector3<f64>, f64) {
    let q = Vector6::from_column_slice(&s[..6]);
    let qd = Vector6::from_column_slice(&s[6..]);
    let (omega, _, _) = angular(&q, &qd);
    let r = rot_z(q[5]) * rot_y(q[4]) * rot_x(q[3]);
    let arm = r * payload.com_offset;
    let v_c = Vector3::new(qd[0], qd[1], qd[2]) + omega.cross(&arm);
    let inertia = r * payload.inertia * r.transpose();
    let ke = 0.5 * params.mass * v_c.norm_squared() + 0.5 * omega.dot(&(inertia * omega));
    let potential = params.mass * params.gravity * (q[2] + arm.z);
    (ke, v_c * params.mass, potential)
}

#[test]
fn free_body_with_an_offset_conserves_energy_and_momentum() {
    let payload = Payload {
        com_offset: Vector3::new(0.01, -0.02, 0.03),
        inertia: Matrix3::new(
            0.004, 0.0005, -0.0003, 0.0005, 0.003, 0.0002, -0.0003, 0.0002, 0.006,
        ),
    };
    let q = Vector6::new(0.0, 0.0, 0.25, 0.1, -0.05, 0.2);
    let qd = Vector6::new(0.02, -0.01, 0.03, 0.3, -0.2, 2.0);
    for gravity in [0.0, 9.81] {
        let params = RigidBodyParams {
            gravity,
            ..RigidBodyParams::paper()
        };
        let plant = platform(params, payload);
        let mut s = state(&q, &qd);
        let (e0, p0, v0) = invariants(&params, &payload, &s);
        let mut rk4 = Rk4::new(12, 1).unwrap();
        let (mut max_de, mut max_dp) = (0.0f64, 0.0f64);
        for k in 0..2000 {
            rk4.step(&plant, k as f64 * 1e-3, 1e-3, &mut s, &[0.0; 6])
                .unwrap();
            let (e, p, v) = invariants(&params, &payload, &s);
            max_de = max_de.max(((e + v) - (e0 + v0)).abs() / e0);
            let t = (k + 1) as f64 * 1e-3;
            let p_expected = p0 - Vector3::z() * params.mass * gravity * t;
            max_dp = max_dp.max((p - p_expected).norm() / p0.norm());
        }
        assert!(max_de < 1e-8, "g {gravity}: energy drift {max_de:e}");
        assert!(max_dp < 1e-8, "g {gravity}: momentum drift {max_dp:e}");
        // The body turned and P moved off the centre of mass's straight line.
        assert!((s[5] - q[5]).abs() > 1.0);
    }
}

#[test]
fn holding_forces_hold_an_offset_payload() {
    let payload = Payload::principal(
        Vector3::new(0.02, 0.0, 0.01),
        Vector3::new(0.003, 0.003, 0.005),
    );
    let plant = platform(RigidBodyParams::paper(), payload);
    let q = Vector6::new(0.01, -0.01, 0.26, 0.05, -0.1, 0.2);
    let terms = plant.terms(&q, &Vector6::zeros()).unwrap();
    let tau = terms
        .jacobian
        .transpose()
        .lu()
        .solve(&terms.gravity)
        .unwrap();
    let mut out = [0.0; 12];
    plant
        .derivative(0.0, &state(&q, &Vector6::zeros()), tau.as_slice(), &mut out)
        .unwrap();
    assert!(Vector6::from_column_slice(&out[6..]).norm() < 1e-12);
    // The offset makes gravity a moment about P: G's rotational rows are not zero.
    assert!(terms.gravity.fixed_rows::<3>(3).norm() > 1e-3);
}

#[test]
fn bad_payloads_give_typed_errors() {
    let base = || StewartPlatform::paper();
    let good = Payload::principal(Vector3::zeros(), Vector3::new(0.0025, 0.0025, 0.005));
    let com = Payload {
        com_offset: Vector3::new(0.0, f64::INFINITY, 0.0),
        ..good
    };
    let err = base().with_payload(com).unwrap_err();
    assert!(
        matches!(err, DynamicsError::NonFiniteComOffset { axis: 1, .. }),
        "{err}"
    );
    assert_eq!(err.field().as_deref(), Some("com_offset[1]"));
    let mut asym = good;
    asym.inertia[(1, 2)] = 1e-4;
    let err = base().with_payload(asym).unwrap_err();
    assert!(
        matches!(err, DynamicsError::AsymmetricInertia { .. }),
        "{err}"
    );
    assert_eq!(err.field().as_deref(), Some("inertia"));
    let mut indefinite = good;
    indefinite.inertia[(0, 1)] = 0.003;
    indefinite.inertia[(1, 0)] = 0.003;
    let err = base().with_payload(indefinite).unwrap_err();
    assert!(
        matches!(err, DynamicsError::InertiaNotPositiveDefinite { .. }),
        "{err}"
    );
    assert_eq!(err.field().as_deref(), Some("inertia"));
    assert_eq!(base().with_payload(good).unwrap().payload(), Some(&good));
}
