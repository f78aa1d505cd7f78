//! The super-twisting controller on its own nominal model: σ̇ = −(k₁|σ|^½ sign σ − w) under
//! the unsaturated command, and w integrates ẇ = −k₂ sign σ once per control period.

use nalgebra::Vector6;
use proptest::prelude::*;
use stewart_dynamics::{DisturbanceSchedule, RigidBodyParams, StewartPlatform};
use stewart_kinematics::{Geometry, strategies};
use stewart_smc::{
    ControlCommand, Controller, NominalModel, PlatformState, Reference, SmcError, SuperTwisting,
};

const DT: f64 = 1e-3;

fn platform() -> StewartPlatform {
    StewartPlatform::new(
        Geometry::paper(),
        RigidBodyParams::paper(),
        100.0,
        DisturbanceSchedule::none(),
    )
    .unwrap()
}

fn controller(
    alpha: Vector6<f64>,
    k1: Vector6<f64>,
    k2: Vector6<f64>,
    limit: f64,
) -> SuperTwisting {
    SuperTwisting::new(NominalModel::new(platform()), alpha, k1, k2, limit, DT).unwrap()
}

/// sign with sign(0) = 0, written out here rather than taken from the crate.
fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The plant's own acceleration under τ: M q̈ = Jᵀτ − Cq̇ − G.
fn plant_acceleration(state: &PlatformState, tau: &Vector6<f64>) -> Vector6<f64> {
    let terms = platform().terms(&state.q, &state.qd).unwrap();
    let rhs = terms.jacobian.transpose() * tau - terms.coriolis - terms.gravity;
    terms.mass.lu().solve(&rhs).unwrap()
}

fn gains() -> impl Strategy<Value = (Vector6<f64>, Vector6<f64>, Vector6<f64>)> {
    (
        proptest::array::uniform6(1.0..=9.0f64),
        proptest::array::uniform6(0.5..=50.0f64),
        proptest::array::uniform6(1.0..=500.0f64),
    )
        .prop_map(|(a, k1, k2)| (Vector6::from(a), Vector6::from(k1), Vector6::from(k2)))
}

fn reference() -> impl Strategy<Value = Reference> {
    (
        strategies::reachable_pose(),
        strategies::velocity(),
        proptest::array::uniform6(-5.0..=5.0f64),
    )
        .prop_map(|(q, qd, qdd)| Reference {
            q,
            qd,
            qdd: Vector6::from(qdd),
        })
}

fn state() -> impl Strategy<Value = PlatformState> {
    strategies::pose_and_velocity().prop_map(|(q, qd)| PlatformState { q, qd })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// After a few warm-up steps (so that w ≠ 0), the commanded σ̇ computed from the plant's
    /// forward dynamics equals −(k₁|σ|^½ sign σ − w) to 1e-9 relative to the terms.
    #[test]
    fn sliding_variable_follows_the_super_twisting_law(
        (alpha, k1, k2) in gains(),
        warmup in proptest::collection::vec((state(), reference()), 1..4),
        state in state(),
        reference in reference(),
    ) {
        let mut sta = controller(alpha, k1, k2, 1e15);
        let mut cmd = ControlCommand::default();
        for (s, r) in &warmup {
            sta.step(0.0, s, r, &mut cmd).unwrap();
        }
        // w ≠ 0 unless every warm-up state sat exactly on its reference.
        let w = *sta.integral();
        sta.step(0.0, &state, &reference, &mut cmd).unwrap();
        prop_assert_eq!(cmd.tau, cmd.tau_cmd);

        let e = reference.q - state.q;
        let ed = reference.qd - state.qd;
        let sigma = alpha.component_mul(&e) + ed;
        let logged = cmd.group(SuperTwisting::SIGMA);
        prop_assert!((logged - sigma).amax() <= 1e-12 * (1.0 + sigma.amax()));
        prop_assert_eq!(cmd.group(SuperTwisting::W), w);

        let qdd = plant_acceleration(&state, &cmd.tau_cmd);
        let sigma_dot = alpha.component_mul(&ed) + reference.qdd - qdd;
        let r = Vector6::from_fn(|i, _| k1[i] * sigma[i].abs().sqrt() * sgn(sigma[i]) - w[i]);
        let scale = 1.0 + r.amax() + sigma_dot.amax() + qdd.amax();
        let err = (sigma_dot + r).amax();
        prop_assert!(err <= 1e-9 * scale, "|σ̇ + r| = {err:e}, scale {scale:e}");
    }

    /// w_{k+1} − w_k = −dt k₂ sign σ_k in every channel, step after step.
    #[test]
    fn integral_term_is_forward_euler_of_the_sign(
        (alpha, k1, k2) in gains(),
        steps in proptest::collection::vec((state(), reference()), 1..8),
    ) {
        let mut sta = controller(alpha, k1, k2, 100.0);
        let mut cmd = ControlCommand::default();
        let mut expected = Vector6::zeros();
        for (s, r) in &steps {
            sta.step(0.0, s, r, &mut cmd).unwrap();
            let sigma = alpha.component_mul(&(r.q - s.q)) + (r.qd - s.qd);
            for i in 0..6 {
                expected[i] -= DT * k2[i] * sgn(sigma[i]);
            }
            let w = *sta.integral();
            prop_assert!((w - expected).amax() <= 1e-12 * (1.0 + expected.amax()),
                "w = {w:?}, expected {expected:?}");
        }
    }
}

fn neutral_state() -> PlatformState {
    PlatformState {
        q: Vector6::from(strategies::NEUTRAL),
        qd: Vector6::zeros(),
    }
}

/// A reference away from the neutral pose, with velocity, so that σ ≠ 0 in every channel.
fn offset_reference() -> Reference {
    Reference {
        q: Vector6::new(0.01, -0.02, 0.26, 0.05, -0.04, 0.03),
        qd: Vector6::new(0.1, 0.05, -0.02, 0.2, 0.1, -0.3),
        qdd: Vector6::new(1.0, 0.0, -1.0, 2.0, 0.5, 0.0),
    }
}

/// One step from a known σ: the increment is exactly −dt k₂ sign σ (w₀ = 0), with the
/// signs of σ chosen per channel.
#[test]
fn one_step_increment_is_exact() {
    let k2 = Vector6::new(10.0, 20.0, 30.0, 40.0, 50.0, 60.0);
    let mut sta = controller(Vector6::repeat(5.0), Vector6::repeat(3.0), k2, 100.0);
    let state = neutral_state();
    let reference = offset_reference();
    let mut cmd = ControlCommand::default();
    sta.step(0.0, &state, &reference, &mut cmd).unwrap();
    // σ = 5 e + ė with the values above: signs + − + + − −.
    let signs = [1.0, -1.0, 1.0, 1.0, -1.0, -1.0];
    for i in 0..6 {
        assert_eq!(sta.integral()[i], -DT * k2[i] * signs[i], "channel {i}");
    }
    // A second step from the same σ doubles it.
    sta.step(0.0, &state, &reference, &mut cmd).unwrap();
    for i in 0..6 {
        let w = sta.integral()[i];
        assert!(
            (w + 2.0 * DT * k2[i] * signs[i]).abs() <= 1e-15,
            "channel {i}: {w}"
        );
    }
}

/// σ = 0 (state on the reference) leaves w unchanged and the reaching term is −w.
#[test]
fn zero_sigma_keeps_the_integral() {
    let mut sta = controller(
        Vector6::repeat(5.0),
        Vector6::repeat(3.0),
        Vector6::repeat(50.0),
        1e15,
    );
    let mut cmd = ControlCommand::default();
    sta.step(0.0, &neutral_state(), &offset_reference(), &mut cmd)
        .unwrap();
    let w = *sta.integral();
    let on_reference = Reference {
        q: Vector6::from(strategies::NEUTRAL),
        qd: Vector6::zeros(),
        qdd: Vector6::new(0.5, -0.5, 0.2, 1.0, -1.0, 0.3),
    };
    sta.step(0.0, &neutral_state(), &on_reference, &mut cmd)
        .unwrap();
    assert_eq!(cmd.group(SuperTwisting::SIGMA), Vector6::zeros());
    assert_eq!(*sta.integral(), w);
    assert_eq!(sta.reaching_term(&Vector6::zeros()), -w);
    // The plant then accelerates at q̈_ref − w (σ̇ = w).
    let qdd = plant_acceleration(&neutral_state(), &cmd.tau_cmd);
    let expected = on_reference.qdd - w;
    assert!((qdd - expected).amax() <= 1e-9, "{qdd:?} vs {expected:?}");
}

/// reset() clears w: the next step equals that of a fresh controller, bit for bit.
#[test]
fn reset_clears_the_integral() {
    let make = || {
        controller(
            Vector6::repeat(5.0),
            Vector6::repeat(3.0),
            Vector6::repeat(50.0),
            100.0,
        )
    };
    let mut used = make();
    let mut cmd = ControlCommand::default();
    for _ in 0..5 {
        used.step(0.0, &neutral_state(), &offset_reference(), &mut cmd)
            .unwrap();
    }
    assert!(used.integral().amax() > 0.0);
    used.reset();
    assert_eq!(*used.integral(), Vector6::zeros());
    let mut fresh = make();
    let mut a = ControlCommand::default();
    let mut b = ControlCommand::default();
    used.step(0.0, &neutral_state(), &offset_reference(), &mut a)
        .unwrap();
    fresh
        .step(0.0, &neutral_state(), &offset_reference(), &mut b)
        .unwrap();
    assert_eq!(a, b);
    assert_eq!(used.integral(), fresh.integral());
}

/// The command is clamped to ±force_limit, τ_cmd keeps the unclamped value.
#[test]
fn command_is_clamped_to_the_force_limit() {
    let mut sta = controller(
        Vector6::repeat(5.0),
        Vector6::repeat(30.0),
        Vector6::repeat(50.0),
        5.0,
    );
    let mut cmd = ControlCommand::default();
    let reference = Reference {
        q: Vector6::new(0.05, 0.0, 0.3, 0.3, 0.0, 0.0),
        ..Reference::default()
    };
    sta.step(0.0, &neutral_state(), &reference, &mut cmd)
        .unwrap();
    assert!(cmd.tau_cmd.amax() > 5.0);
    for i in 0..6 {
        assert_eq!(cmd.tau[i], cmd.tau_cmd[i].clamp(-5.0, 5.0));
    }
}

/// Each bad entry of α, k₁ or k₂, and a bad force limit or period, is an InvalidParameter
/// error naming that parameter and the entry (`k1[2]`) and quoting the value.
#[test]
fn invalid_gains_name_the_parameter() {
    let good = Vector6::repeat(5.0);
    let build = |alpha, k1, k2, limit, dt| {
        SuperTwisting::new(NominalModel::new(platform()), alpha, k1, k2, limit, dt)
    };
    assert!(build(good, good, good, 100.0, DT).is_ok());
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for entry in [0, 3, 5] {
            let mut v = good;
            v[entry] = bad;
            for (name, result) in [
                ("alpha", build(v, good, good, 100.0, DT)),
                ("k1", build(good, v, good, 100.0, DT)),
                ("k2", build(good, good, v, 100.0, DT)),
            ] {
                match result {
                    Err(SmcError::InvalidParameter { name: n, reason }) => {
                        assert_eq!(n, format!("{name}[{entry}]"), "{bad}");
                        assert!(reason.contains(&format!("got {bad}")), "{reason}");
                    }
                    other => panic!("{name}[{entry}] = {bad}: {other:?}"),
                }
            }
        }
        for (name, result) in [
            ("force_limit", build(good, good, good, bad, DT)),
            ("dt", build(good, good, good, 100.0, bad)),
        ] {
            match result {
                Err(SmcError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
                other => panic!("{name} = {bad}: {other:?}"),
            }
        }
    }
}

/// NaN in the state is a typed error and leaves w untouched.
#[test]
fn non_finite_state_is_rejected() {
    let mut sta = controller(
        Vector6::repeat(5.0),
        Vector6::repeat(3.0),
        Vector6::repeat(50.0),
        100.0,
    );
    let mut state = neutral_state();
    state.q[4] = f64::NAN;
    let mut cmd = ControlCommand::default();
    let err = sta
        .step(0.0, &state, &offset_reference(), &mut cmd)
        .unwrap_err();
    assert!(matches!(err, SmcError::NonFinite { .. }), "{err}");
    assert_eq!(*sta.integral(), Vector6::zeros());
}

/// The twelve diagnostic names, in order: σ then w per channel.
#[test]
fn diagnostics_are_sigma_then_w() {
    let sta = controller(
        Vector6::repeat(5.0),
        Vector6::repeat(3.0),
        Vector6::repeat(50.0),
        100.0,
    );
    let expected: Vec<String> = [
        "sigma_x",
        "sigma_y",
        "sigma_z",
        "sigma_phi",
        "sigma_theta",
        "sigma_psi",
        "w_x",
        "w_y",
        "w_z",
        "w_phi",
        "w_theta",
        "w_psi",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    assert_eq!(sta.diagnostics(), expected);
    assert_eq!(SuperTwisting::SIGMA, 0);
    assert_eq!(SuperTwisting::W, 1);
}
