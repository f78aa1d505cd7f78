//! The identification regressor against the plant's own q-space terms (independent code), its
//! friction columns against the actuated plant, and the map π ↔ (m, c, I_c) as a round trip.

use nalgebra::{Matrix3, Vector3, Vector6};
use proptest::prelude::*;
use stewart_dynamics::regressor::{
    InertialParameters, friction_regressor, legs_and_rates, regressor, wrench_regressor,
};
use stewart_dynamics::{
    ActuatedPlatform, Actuator, DisturbanceSchedule, LegFriction, Payload, Plant, RigidBodyParams,
    StewartPlatform,
};
use stewart_kinematics::strategies::pose_and_velocity;
use stewart_kinematics::{EulerTrig, Geometry};

/// A random symmetric positive-definite inertia about the centre of mass: A Aᵀ + εI.
fn spd(entries: [f64; 9]) -> Matrix3<f64> {
    let a = Matrix3::from_row_slice(&entries);
    a * a.transpose() * 0.01 + Matrix3::identity() * 1e-3
}

fn payload_strategy() -> impl Strategy<Value = (f64, Payload)> {
    (
        0.3..5.0f64,
        prop::array::uniform3(-0.05..0.05f64),
        prop::array::uniform9(-1.0..1.0f64),
    )
        .prop_map(|(m, c, a)| {
            (
                m,
                Payload {
                    com_offset: Vector3::from(c),
                    inertia: spd(a),
                },
            )
        })
}

fn platform(mass: f64, payload: Payload, gravity: f64) -> StewartPlatform {
    let params = RigidBodyParams {
        mass,
        inertia: Vector3::new(1.0, 1.0, 1.0),
        gravity,
    };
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

fn vec6(v: &[f64]) -> Vector6<f64> {
    Vector6::from_column_slice(v)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Y(q, q̇, q̈) π = M q̈ + C q̇ + G of the plant, to 1e-10 relative.
    #[test]
    fn regressor_reproduces_the_plant_terms(
        (q, qd) in pose_and_velocity(),
        qdd in prop::array::uniform6(-20.0..20.0f64),
        (mass, payload) in payload_strategy(),
        gravity in 0.0..12.0f64,
    ) {
        let plant = platform(mass, payload, gravity);
        let qdd = vec6(&qdd);
        let terms = plant.terms(&q, &qd).unwrap();
        let expected = terms.mass * qdd + terms.coriolis + terms.gravity;
        let params = InertialParameters::from_body(mass, &payload).to_vector();
        let y = regressor(&q, &qd, &qdd, gravity);
        let got = y * nalgebra::SVector::<f64, 10>::from(params);
        let scale = expected.amax().max(1e-3);
        prop_assert!((got - expected).amax() <= 1e-10 * scale,
            "got {got:?}, expected {expected:?}");
    }

    /// The wrench form is Tᵀ⁻¹ of the generalised one: Tᵀ Y_W = Y.
    #[test]
    fn wrench_form_maps_to_generalised_coordinates(
        (q, qd) in pose_and_velocity(),
        qdd in prop::array::uniform6(-20.0..20.0f64),
    ) {
        let qdd = vec6(&qdd);
        let yw = wrench_regressor(&q, &qd, &qdd, 9.81);
        let e = EulerTrig::new(&Vector3::new(q[3], q[4], q[5])).rate_map();
        let y = regressor(&q, &qd, &qdd, 9.81);
        let rot = e.transpose() * yw.fixed_view::<3, 10>(3, 0);
        prop_assert!((y.fixed_view::<3, 10>(0, 0) - yw.fixed_view::<3, 10>(0, 0)).amax() == 0.0);
        prop_assert!((y.fixed_view::<3, 10>(3, 0) - rot).amax() <= 1e-12 * yw.amax().max(1.0));
    }

    /// π → (m, c, I_c) → π is the identity, and so is (m, c, I_c) → π → (m, c, I_c).
    #[test]
    fn parameter_map_round_trips((mass, payload) in payload_strategy()) {
        let pi = InertialParameters::from_body(mass, &payload);
        let v = pi.to_vector();
        let back = InertialParameters::from_vector(&v);
        prop_assert_eq!(back.to_vector(), v);
        let (m, body) = back.to_body().unwrap();
        prop_assert!((m - mass).abs() <= 1e-15 * mass);
        prop_assert!((body.com_offset - payload.com_offset).amax() <= 1e-14);
        prop_assert!((body.inertia - payload.inertia).amax() <= 1e-14 * payload.inertia.amax());
        let again = InertialParameters::from_body(m, &body).to_vector();
        for (a, b) in again.iter().zip(v.iter()) {
            prop_assert!((a - b).abs() <= 1e-13 * v.iter().fold(0.0f64, |s, x| s.max(x.abs())));
        }
    }
}

/// With friction, the actuated plant's acceleration satisfies Y_W π + Y_f [b; f_c] = J₁ᵀ f:
/// the friction columns carry the plant's own friction law (independent code).
#[test]
fn friction_columns_reproduce_the_actuated_plant() {
    let mass = 1.3;
    let payload = Payload {
        com_offset: Vector3::new(0.01, -0.004, 0.02),
        inertia: spd([0.2, 0.1, 0.0, -0.3, 0.5, 0.1, 0.0, 0.2, 0.4]),
    };
    let rigid = platform(mass, payload, 9.81);
    let friction = LegFriction::new(2.0, 0.3, 2e-3).unwrap();
    let plant = ActuatedPlatform::new(rigid.clone(), Actuator::Ideal, friction).unwrap();
    let pi = nalgebra::SVector::<f64, 10>::from(
        InertialParameters::from_body(mass, &payload).to_vector(),
    );
    let mut fr = nalgebra::SVector::<f64, 12>::zeros();
    for i in 0..6 {
        fr[i] = 2.0;
        fr[6 + i] = 0.3;
    }
    for (k, (q, qd)) in [
        (
            [0.01, -0.02, 0.26, 0.1, -0.05, 0.2],
            [0.05, 0.02, -0.03, 0.3, -0.2, 0.4],
        ),
        (
            [0.0, 0.0, 0.25, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.001, 0.0, 0.0, 0.0],
        ),
        (
            [-0.03, 0.01, 0.23, -0.2, 0.1, -0.3],
            [-0.1, 0.0, 0.02, -0.5, 0.1, 0.0],
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let tau = [10.0, -3.0, 5.0, 8.0, 1.0, -2.0];
        let mut s = [0.0; 12];
        s[..6].copy_from_slice(&q);
        s[6..].copy_from_slice(&qd);
        let mut out = [0.0; 12];
        plant.derivative(0.0, &s, &tau, &mut out).unwrap();
        let (q, qd, qdd) = (vec6(&q), vec6(&qd), vec6(&out[6..]));
        let (legs, rates) = legs_and_rates(rigid.geometry(), &q, &qd).unwrap();
        let lhs = wrench_regressor(&q, &qd, &qdd, 9.81) * pi
            + friction_regressor(&legs, &rates, 2e-3) * fr;
        let rhs = legs.j1().transpose() * vec6(&tau);
        assert!(
            (lhs - rhs).amax() <= 1e-10 * rhs.amax(),
            "sample {k}: {lhs:?} vs {rhs:?}"
        );
    }
}

/// A non-physical π (m ≤ 0, or I_c not positive definite) is an error, not a body.
#[test]
fn non_physical_parameters_are_rejected() {
    let mut v = InertialParameters::from_body(
        1.0,
        &Payload::principal(Vector3::zeros(), Vector3::new(0.01, 0.01, 0.02)),
    )
    .to_vector();
    v[0] = -1.0;
    assert!(InertialParameters::from_vector(&v).to_body().is_err());
    v[0] = 1.0;
    v[4] = -0.01;
    assert!(InertialParameters::from_vector(&v).to_body().is_err());
}

/// The momentum form: d/dt(K π) along a motion (central differences) plus N π equals Y_W π.
#[test]
fn momentum_form_matches_the_wrench_regressor() {
    use stewart_dynamics::regressor::{momentum_bias_regressor, momentum_regressor};
    let payload = Payload {
        com_offset: Vector3::new(0.01, -0.02, 0.03),
        inertia: spd([0.3, 0.1, -0.2, 0.0, 0.4, 0.1, 0.2, -0.1, 0.5]),
    };
    let pi = nalgebra::SVector::<f64, 10>::from(
        InertialParameters::from_body(1.7, &payload).to_vector(),
    );
    let q0 = vec6(&[0.01, -0.02, 0.26, 0.2, -0.15, 0.3]);
    let v0 = vec6(&[0.05, -0.03, 0.02, 0.4, 0.3, -0.5]);
    let a0 = vec6(&[0.5, 1.0, -0.7, 3.0, -2.0, 1.5]);
    let state = |t: f64| (q0 + v0 * t + a0 * (t * t / 2.0), v0 + a0 * t);
    let h = 1e-5;
    let (qp, vp) = state(h);
    let (qm, vm) = state(-h);
    let dk = (momentum_regressor(&qp, &vp) - momentum_regressor(&qm, &vm)) / (2.0 * h);
    let lhs = dk * pi + momentum_bias_regressor(&q0, &v0, 9.81) * pi;
    let rhs = wrench_regressor(&q0, &v0, &a0, 9.81) * pi;
    assert!((lhs - rhs).amax() < 1e-7 * rhs.amax(), "{lhs:?} vs {rhs:?}");
}

/// The one-pass terms equal the separate regressors (independent evaluations).
#[test]
fn momentum_terms_equal_the_separate_regressors() {
    use stewart_dynamics::regressor::{
        momentum_bias_regressor, momentum_regressor, momentum_terms,
    };
    let geometry = Geometry::paper();
    let q = vec6(&[0.01, -0.02, 0.26, 0.2, -0.15, 0.3]);
    let qd = vec6(&[0.05, -0.03, 0.02, 0.4, 0.3, -0.5]);
    let t = momentum_terms(&geometry, &q, &qd, 9.81, Some(2e-3)).unwrap();
    assert!((t.momentum - momentum_regressor(&q, &qd)).amax() < 1e-15);
    assert!((t.bias - momentum_bias_regressor(&q, &qd, 9.81)).amax() < 1e-14);
    let (legs, rates) = legs_and_rates(&geometry, &q, &qd).unwrap();
    assert!((t.j1t - legs.j1().transpose()).amax() < 1e-15);
    assert!((t.friction - friction_regressor(&legs, &rates, 2e-3)).amax() < 1e-12);
}
