//! Physics tests of the SPEC §9 actuator lag and leg friction around the rigid body.

use nalgebra::{Matrix3, Vector3, Vector6};
use proptest::prelude::*;
use stewart_dynamics::{
    ACTUATED_STATE_DIM, ActuatedPlatform, Actuator, ActuatorError, DisturbanceSchedule,
    DynamicsError, LegFriction, Plant, RigidBodyParams, Rk4, STATE_DIM, StewartPlatform,
    holding_forces,
};
use stewart_kinematics::strategies::{NEUTRAL, pose_and_velocity, reachable_pose};
use stewart_kinematics::{Geometry, euler_rate_map, euler_rate_map_dot, rotation};

fn body(params: RigidBodyParams, force_limit: f64) -> StewartPlatform {
    StewartPlatform::new(
        Geometry::paper(),
        params,
        force_limit,
        DisturbanceSchedule::none(),
    )
    .unwrap()
}

fn weightless() -> RigidBodyParams {
    RigidBodyParams {
        gravity: 0.0,
        ..RigidBodyParams::paper()
    }
}

fn first_order(time_constant: f64) -> Actuator {
    Actuator::FirstOrder { time_constant }
}

fn neutral() -> Vector6<f64> {
    Vector6::from(NEUTRAL)
}

/// Kinetic energy ½ m |ṗ|² + ½ ωᵀ I_A ω, with ω = E(η) η̇ and I_A = R I_B Rᵀ.
fn kinetic_energy(params: &RigidBodyParams, state: &[f64]) -> f64 {
    let eta = Vector3::new(state[3], state[4], state[5]);
    let p_d = Vector3::new(state[6], state[7], state[8]);
    let eta_d = Vector3::new(state[9], state[10], state[11]);
    let r = rotation(&eta);
    let inertia = r * Matrix3::from_diagonal(&params.inertia) * r.transpose();
    let omega = euler_rate_map(&eta) * eta_d;
    0.5 * params.mass * p_d.norm_squared() + 0.5 * omega.dot(&(inertia * omega))
}

/// The first-order actuator's step response is u(1 − e^{−t/T}) (from f(0) = 0), on a body too
/// massive to move, including a command beyond the force limit (which the actuator sees clamped).
#[test]
fn first_order_step_response_is_exponential() {
    let massive = RigidBodyParams {
        mass: 1e9,
        inertia: Vector3::new(1e9, 1e9, 1e9),
        gravity: 0.0,
    };
    let t_c = 0.005;
    let plant =
        ActuatedPlatform::new(body(massive, 100.0), first_order(t_c), LegFriction::none()).unwrap();
    let command = [10.0, -20.0, 30.0, 5.0, -150.0, 250.0];
    let target = [10.0, -20.0, 30.0, 5.0, -100.0, 100.0];
    let mut state = [0.0; ACTUATED_STATE_DIM];
    state[..6].copy_from_slice(&NEUTRAL);
    let dt = 1e-5;
    let mut rk4 = Rk4::new(plant.state_dim(), 1).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..2500 {
        rk4.step(&plant, k as f64 * dt, dt, &mut state, &command)
            .unwrap();
        let t = (k + 1) as f64 * dt;
        for i in 0..6 {
            let expected = target[i] * (1.0 - (-t / t_c).exp());
            worst = worst.max((state[STATE_DIM + i] - expected).abs());
        }
    }
    assert!(worst < 1e-9, "step response off by {worst} N");
    // After 5 T the force is within e^{-5} of the target: the lag is really there.
    for i in 0..6 {
        let gap = (target[i] - state[STATE_DIM + i]) / target[i];
        assert!((gap - (-5.0f64).exp()).abs() < 1e-9, "leg {i}: gap {gap}");
    }
    // The body did not move measurably (the test is of the actuator alone).
    for (c, n) in state[..6].iter().zip(NEUTRAL) {
        assert!((c - n).abs() < 1e-9);
    }
}

/// The actuator forces are the force states with lag and the clamped command without.
#[test]
fn actuator_forces_report_state_or_clamped_command() {
    let lagged = ActuatedPlatform::new(
        StewartPlatform::paper(),
        first_order(0.01),
        LegFriction::none(),
    )
    .unwrap();
    let mut state = [0.0; ACTUATED_STATE_DIM];
    state[STATE_DIM..].copy_from_slice(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let mut f = [0.0; 6];
    let command = [500.0, -500.0, 0.0, 1.0, 2.0, 3.0];
    lagged.actuator_forces(&state, &command, &mut f).unwrap();
    assert_eq!(f, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let ideal = ActuatedPlatform::new(
        StewartPlatform::paper(),
        Actuator::Ideal,
        LegFriction::none(),
    )
    .unwrap();
    ideal
        .actuator_forces(&state[..STATE_DIM], &command, &mut f)
        .unwrap();
    assert_eq!(f, [100.0, -100.0, 0.0, 1.0, 2.0, 3.0]);
}

/// With zero actuator forces and no gravity, friction makes the kinetic energy fall at every
/// step of a free run; without friction the same run conserves it (so the fall is friction's).
#[test]
fn friction_dissipates_energy_monotonically() {
    let params = weightless();
    let qd0 = Vector6::new(0.1, -0.05, 0.08, 0.5, -0.3, 0.4);
    let cases = [
        (LegFriction::new(2.0, 0.3, 1e-3).unwrap(), true),
        (LegFriction::new(0.0, 0.3, 1e-3).unwrap(), true),
        (LegFriction::new(2.0, 0.0, 1e-3).unwrap(), true),
        (LegFriction::none(), false),
    ];
    for (friction, dissipative) in cases {
        for actuator in [Actuator::Ideal, first_order(0.005)] {
            let plant = ActuatedPlatform::new(body(params, 100.0), actuator, friction).unwrap();
            let n = plant.state_dim();
            let mut state = vec![0.0; n];
            state[..6].copy_from_slice(&NEUTRAL);
            state[6..12].copy_from_slice(qd0.as_slice());
            // f(0) = 0 and u = 0: the actuators push nothing.
            let mut rk4 = Rk4::new(n, 1).unwrap();
            let dt = 1e-4;
            let e0 = kinetic_energy(&params, &state);
            let mut e_prev = e0;
            for k in 0..5000 {
                rk4.step(&plant, k as f64 * dt, dt, &mut state, &[0.0; 6])
                    .unwrap();
                let e = kinetic_energy(&params, &state);
                if dissipative {
                    assert!(
                        e < e_prev || e < 1e-14 * e0,
                        "{friction:?} {actuator:?}: energy rose at step {k}: {e_prev} -> {e}"
                    );
                }
                e_prev = e;
            }
            if dissipative {
                assert!(e_prev < 0.5 * e0, "{friction:?}: too little dissipation");
            } else {
                assert!(
                    ((e_prev - e0) / e0).abs() < 1e-9,
                    "frictionless run changed the energy {e0} -> {e_prev}"
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Power balance: d/dt(kinetic energy) from the plant's q̈ equals the power of the net leg
    /// forces, Σ l̇ᵢ (fᵢ − b l̇ᵢ − f_c tanh(l̇ᵢ/v_s)), with l̇ = J q̇ (gravity off).
    #[test]
    fn friction_power_matches_leg_forces((q, qd) in pose_and_velocity(),
                                         f in proptest::array::uniform6(-50.0..=50.0f64),
                                         b in 0.0..=5.0f64, fc in 0.0..=2.0f64,
                                         vs in 1e-4..=1e-1f64) {
        let params = weightless();
        let friction = LegFriction::new(b, fc, vs).unwrap();
        let plant = ActuatedPlatform::new(body(params, 100.0), first_order(0.005), friction).unwrap();
        let mut state = [0.0; ACTUATED_STATE_DIM];
        state[..6].copy_from_slice(q.as_slice());
        state[6..12].copy_from_slice(qd.as_slice());
        state[12..].copy_from_slice(&f);
        let mut d = [0.0; ACTUATED_STATE_DIM];
        plant.derivative(0.0, &state, &[0.0; 6], &mut d).unwrap();
        let eta = Vector3::new(q[3], q[4], q[5]);
        let eta_d = Vector3::new(qd[3], qd[4], qd[5]);
        let eta_dd = Vector3::new(d[9], d[10], d[11]);
        let r = rotation(&eta);
        let inertia = r * Matrix3::from_diagonal(&params.inertia) * r.transpose();
        let omega = euler_rate_map(&eta) * eta_d;
        let omega_dot = euler_rate_map(&eta) * eta_dd + euler_rate_map_dot(&eta, &eta_d) * eta_d;
        let p_d = Vector3::new(qd[0], qd[1], qd[2]);
        let p_dd = Vector3::new(d[6], d[7], d[8]);
        let power = params.mass * p_d.dot(&p_dd) + omega.dot(&(inertia * omega_dot));
        let rates = Geometry::paper().jacobian(&q).unwrap() * qd;
        let mut expected = 0.0;
        let mut scale = 0.0;
        for i in 0..6 {
            let l = rates[i];
            let net = f[i] - b * l - fc * (l / vs).tanh();
            expected += l * net;
            scale += (l * f[i]).abs() + b * l * l + fc * l.abs();
        }
        prop_assert!((power - expected).abs() <= 1e-11 * scale.max(1e-12),
            "power {power} vs leg power {expected} (scale {scale})");
        // The force states follow ḟ = (u − f)/T with u = 0.
        for i in 0..6 {
            prop_assert_eq!(d[12 + i], -f[i] / 0.005);
        }
    }

    /// The friction forces enter as leg forces: M (q̈_friction − q̈_none) = −Jᵀ F(l̇), with M and
    /// J from the q-space model terms (an independent path from the Newton–Euler q̈).
    #[test]
    fn friction_enters_through_the_jacobian((q, qd) in pose_and_velocity(),
                                            b in 0.0..=5.0f64, fc in 0.0..=2.0f64) {
        let base = body(RigidBodyParams::paper(), 100.0);
        let rough = ActuatedPlatform::new(base.clone(), Actuator::Ideal,
                                          LegFriction::new(b, fc, 1e-3).unwrap()).unwrap();
        let smooth = ActuatedPlatform::new(base.clone(), Actuator::Ideal, LegFriction::none()).unwrap();
        let mut state = [0.0; STATE_DIM];
        state[..6].copy_from_slice(q.as_slice());
        state[6..].copy_from_slice(qd.as_slice());
        let u = [10.0, 20.0, 5.0, -3.0, 8.0, 12.0];
        let (mut d1, mut d0) = ([0.0; STATE_DIM], [0.0; STATE_DIM]);
        rough.derivative(0.0, &state, &u, &mut d1).unwrap();
        smooth.derivative(0.0, &state, &u, &mut d0).unwrap();
        let terms = base.terms(&q, &qd).unwrap();
        let dqdd = Vector6::from_fn(|i, _| d1[6 + i] - d0[6 + i]);
        let rates = terms.jacobian * qd;
        let friction = rates.map(|l| b * l + fc * (l / 1e-3).tanh());
        let lhs = terms.mass * dqdd;
        let rhs = -(terms.jacobian.transpose() * friction);
        let scale = terms.jacobian.transpose().abs().max() * friction.abs().max();
        prop_assert!((lhs - rhs).abs().max() <= 1e-11 * scale.max(1e-12),
            "M Δq̈ = {lhs:?}, −Jᵀ F = {rhs:?}");
    }

    /// The holding forces keep the body at rest: q̈ = 0 to rounding and ḟ = 0 at
    /// [q₀, 0, f_hold], with friction (at rest it exerts nothing) and with either actuator.
    /// Rounding: Jᵀf = G is solved to about ε·κ(J)·|G|, so |q̈| ≲ ε·κ(J)·g, and κ(J) of the
    /// reachable poses is below 10³: 1e-10 m/s² (1e-12 was met by all but about one pose in
    /// a few hundred, at 1.006e-12).
    #[test]
    fn holding_forces_keep_the_platform_at_rest(q0 in reachable_pose()) {
        let friction = LegFriction::new(2.0, 0.3, 1e-3).unwrap();
        for actuator in [Actuator::Ideal, first_order(0.005)] {
            let plant = ActuatedPlatform::new(body(RigidBodyParams::paper(), f64::INFINITY),
                                              actuator, friction).unwrap();
            let hold = plant.holding_forces(&q0).unwrap();
            prop_assert_eq!(hold, holding_forces(plant.body(), &q0).unwrap());
            let n = plant.state_dim();
            let mut state = vec![0.0; n];
            plant.initial_state(&q0, &Vector6::zeros(), &mut state).unwrap();
            prop_assert_eq!(&state[..6], q0.as_slice());
            if actuator.has_state() {
                prop_assert_eq!(&state[12..], hold.as_slice());
            }
            let mut d = vec![0.0; n];
            plant.derivative(0.0, &state, hold.as_slice(), &mut d).unwrap();
            prop_assert!(d[..6].iter().all(|v| *v == 0.0));
            for (i, a) in d[6..12].iter().enumerate() {
                prop_assert!(a.abs() < 1e-10, "q̈[{}] = {} at {:?}", i, a, q0);
            }
            prop_assert!(d[12..].iter().all(|v| *v == 0.0));
        }
    }
}

/// Held by its static forces, the platform stays at the neutral pose over a 1 s run (to 1e-9:
/// constant leg forces make an unstable equilibrium that amplifies rounding of order 1e-16).
#[test]
fn holding_forces_hold_over_a_run() {
    let plant = ActuatedPlatform::new(
        StewartPlatform::paper(),
        first_order(0.005),
        LegFriction::new(2.0, 0.3, 1e-3).unwrap(),
    )
    .unwrap();
    let mut state = [0.0; ACTUATED_STATE_DIM];
    plant
        .initial_state(&neutral(), &Vector6::zeros(), &mut state)
        .unwrap();
    let hold = plant.holding_forces(&neutral()).unwrap();
    // At the symmetric neutral pose each leg carries a sixth of the weight along its axis.
    let legs = Geometry::paper().legs(&neutral()).unwrap();
    let weight = 1.1324 * 9.81;
    for i in 0..6 {
        assert!((hold[i] * legs.units[i].z * 6.0 - weight).abs() < 1e-12);
    }
    let mut rk4 = Rk4::new(ACTUATED_STATE_DIM, 1).unwrap();
    for k in 0..1000 {
        rk4.step(&plant, k as f64 * 1e-3, 1e-3, &mut state, hold.as_slice())
            .unwrap();
    }
    for i in 0..12 {
        let expected = if i < 6 { NEUTRAL[i] } else { 0.0 };
        assert!(
            (state[i] - expected).abs() < 1e-9,
            "state[{i}] = {}",
            state[i]
        );
    }
}

/// An ideal actuator without friction is the rigid-body plant, bit for bit (saturation included).
#[test]
fn ideal_frictionless_is_the_rigid_body() {
    let rigid = StewartPlatform::paper();
    let plant = ActuatedPlatform::new(rigid.clone(), Actuator::Ideal, LegFriction::none()).unwrap();
    assert_eq!(plant.state_dim(), STATE_DIM);
    let mut a = [0.0; STATE_DIM];
    a[..6].copy_from_slice(&NEUTRAL);
    let mut b = a;
    let (mut ra, mut rb) = (Rk4::new(12, 1).unwrap(), Rk4::new(12, 1).unwrap());
    let hold = holding_forces(&rigid, &neutral()).unwrap();
    for k in 0..500 {
        let t = k as f64 * 1e-3;
        let u = Vector6::from_fn(|i, _| hold[i] + 150.0 * (7.0 * t + i as f64).sin());
        ra.step(&rigid, t, 1e-3, &mut a, u.as_slice()).unwrap();
        rb.step(&plant, t, 1e-3, &mut b, u.as_slice()).unwrap();
        assert_eq!(a, b, "step {k}");
    }
    let (mut la, mut lb) = ([0.0; 6], [0.0; 6]);
    rigid.measure(0.5, &a, &mut la).unwrap();
    plant.measure(0.5, &b, &mut lb).unwrap();
    assert_eq!(la, lb);
}

/// Runs 0.2 s of a piecewise-constant open-loop command around the holding forces and returns
/// the pose trajectory sampled at each period.
fn open_loop<P: Plant>(plant: &P, state: &mut [f64], substeps: usize) -> Vec<[f64; 6]> {
    let hold = holding_forces(&StewartPlatform::paper(), &neutral()).unwrap();
    let mut rk4 = Rk4::new(plant.state_dim(), substeps).unwrap();
    let dt = 1e-3;
    let mut out = Vec::new();
    for k in 0..200 {
        let t = k as f64 * dt;
        let u = Vector6::from_fn(|i, _| {
            hold[i] + 2.0 * (2.0 * std::f64::consts::PI * 5.0 * t + i as f64).sin()
        });
        rk4.step(plant, t, dt, state, u.as_slice()).unwrap();
        let mut q = [0.0; 6];
        q.copy_from_slice(&state[..6]);
        out.push(q);
    }
    out
}

/// As T → 0 (no friction) the lagged plant's trajectory approaches the ideal plant's, with an
/// error that shrinks in proportion to T.
#[test]
fn tiny_time_constant_approaches_the_ideal_plant() {
    let substeps = 200;
    let mut ideal_state = [0.0; STATE_DIM];
    ideal_state[..6].copy_from_slice(&NEUTRAL);
    let ideal = open_loop(&StewartPlatform::paper(), &mut ideal_state, substeps);
    let mut errors = Vec::new();
    for t_c in [1e-4, 1e-5] {
        let plant = ActuatedPlatform::new(
            StewartPlatform::paper(),
            first_order(t_c),
            LegFriction::none(),
        )
        .unwrap();
        let mut state = [0.0; ACTUATED_STATE_DIM];
        plant
            .initial_state(&neutral(), &Vector6::zeros(), &mut state)
            .unwrap();
        let lagged = open_loop(&plant, &mut state, substeps);
        let err = ideal
            .iter()
            .zip(&lagged)
            .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
            .fold(0.0, f64::max);
        errors.push(err);
    }
    let motion = ideal
        .iter()
        .flat_map(|q| q.iter().zip(NEUTRAL).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f64::max);
    assert!(
        motion > 1e-4,
        "the command barely moved the platform ({motion})"
    );
    assert!(errors[1] < 1e-3 * motion, "T = 1e-5: error {}", errors[1]);
    let ratio = errors[0] / errors[1];
    assert!(
        (8.0..12.0).contains(&ratio),
        "error should scale with T: {errors:?} (ratio {ratio})"
    );
}

/// Bad parameters are typed errors that name their config key.
#[test]
fn bad_parameters_are_typed_errors() {
    for t_c in [0.0, -0.005, f64::NAN, f64::INFINITY] {
        let err = ActuatedPlatform::new(
            StewartPlatform::paper(),
            first_order(t_c),
            LegFriction::none(),
        )
        .unwrap_err();
        match err {
            ActuatorError::InvalidTimeConstant { time_constant } => {
                assert!(time_constant.to_bits() == t_c.to_bits());
            }
            other => panic!("T = {t_c}: {other:?}"),
        }
        assert_eq!(err.key(), Some("plant.actuator.time_constant"));
        assert!(err.to_string().contains("plant.actuator.time_constant"));
    }
    let cases = [
        ((-1.0, 0.0, 1e-3), "plant.friction.viscous"),
        ((f64::NAN, 0.0, 1e-3), "plant.friction.viscous"),
        ((0.0, -0.1, 1e-3), "plant.friction.coulomb"),
        ((0.0, f64::INFINITY, 1e-3), "plant.friction.coulomb"),
        ((0.0, 0.3, 0.0), "plant.friction.velocity_scale"),
        ((0.0, 0.3, -1e-3), "plant.friction.velocity_scale"),
        ((0.0, 0.3, f64::NAN), "plant.friction.velocity_scale"),
    ];
    for ((b, fc, vs), key) in cases {
        let err = LegFriction::new(b, fc, vs).unwrap_err();
        assert_eq!(err.key(), Some(key), "{b} {fc} {vs}: {err}");
        assert!(err.to_string().contains(key));
    }
    assert_eq!(
        LegFriction::new(2.0, 0.0, 1e-3).unwrap().coulomb(),
        0.0,
        "zero friction terms are valid"
    );
    // A non-finite pose for the holding forces is the body's typed error, not a panic.
    let mut q = neutral();
    q[4] = f64::NAN;
    assert!(matches!(
        holding_forces(&StewartPlatform::paper(), &q),
        Err(ActuatorError::Dynamics(DynamicsError::NonFiniteState {
            index: 4,
            ..
        }))
    ));
    // Buffers of the wrong length are dimension errors.
    let plant = ActuatedPlatform::new(
        StewartPlatform::paper(),
        first_order(0.005),
        LegFriction::none(),
    )
    .unwrap();
    let mut d = [0.0; 12];
    assert!(matches!(
        plant.derivative(0.0, &[0.0; 12], &[0.0; 6], &mut d),
        Err(DynamicsError::DimensionMismatch {
            what: "state",
            expected: 18,
            actual: 12
        })
    ));
    let mut short = [0.0; 12];
    assert!(matches!(
        plant.initial_state(&neutral(), &Vector6::zeros(), &mut short),
        Err(ActuatorError::Dynamics(
            DynamicsError::DimensionMismatch { .. }
        ))
    ));
    let mut state = [0.0; ACTUATED_STATE_DIM];
    state[..6].copy_from_slice(&NEUTRAL);
    state[14] = f64::NAN;
    let mut d = [0.0; ACTUATED_STATE_DIM];
    assert!(matches!(
        plant.derivative(0.0, &state, &[0.0; 6], &mut d),
        Err(DynamicsError::NonFiniteState { index: 14, .. })
    ));
}
