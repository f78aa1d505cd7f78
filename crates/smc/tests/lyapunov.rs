//! The sliding mode law on its own nominal model at one instant: σ̇ = −r(σ), hence V = ½σᵀσ
//! decreases (SPEC §3, paper Eqs. 19–21). σ here is the controller's diagnostic; the
//! trajectories of the plant, with σ recomputed from the logged state, fuzzy gains and model
//! mismatch, are in `plant_lyapunov.rs`.

use nalgebra::Vector6;
use proptest::prelude::*;
use stewart_dynamics::{DisturbanceSchedule, RigidBodyParams, StewartPlatform};
use stewart_kinematics::{Geometry, strategies};
use stewart_smc::{
    ControlCommand, Controller, FixedGains, NominalModel, PlatformState, ReachingLaw, Reference,
    SlidingMode,
};

fn platform() -> StewartPlatform {
    StewartPlatform::new(
        Geometry::paper(),
        RigidBodyParams::paper(),
        100.0,
        DisturbanceSchedule::none(),
    )
    .unwrap()
}

/// σ̇ of the nominal plant under the unsaturated command, and σ, Γ.
fn sigma_rate(
    law: ReachingLaw,
    alpha: Vector6<f64>,
    gamma: Vector6<f64>,
    state: PlatformState,
    reference: Reference,
) -> (Vector6<f64>, Vector6<f64>, ControlCommand) {
    let plant = platform();
    let mut smc = SlidingMode::new(
        NominalModel::new(plant.clone()),
        law,
        Box::new(FixedGains::new(alpha, gamma).unwrap()),
        1e15,
    )
    .unwrap();
    let mut cmd = ControlCommand::default();
    smc.step(0.0, &state, &reference, &mut cmd).unwrap();
    // The nominal plant's acceleration under τ_cmd: M q̈ = Jᵀτ − Cq̇ − G.
    let terms = plant.terms(&state.q, &state.qd).unwrap();
    let rhs = terms.jacobian.transpose() * cmd.tau_cmd - terms.coriolis - terms.gravity;
    let qdd = terms.mass.lu().solve(&rhs).unwrap();
    let ed = reference.qd - state.qd;
    let sigma_dot = alpha.component_mul(&ed) + reference.qdd - qdd;
    (
        sigma_dot,
        law.apply(&gamma, &cmd.group(SlidingMode::SIGMA)),
        cmd,
    )
}

fn gains() -> impl Strategy<Value = (Vector6<f64>, Vector6<f64>)> {
    (
        proptest::array::uniform6(1.0..=9.0f64),
        proptest::array::uniform6(10.0..=90.0f64),
    )
        .prop_map(|(a, g)| (Vector6::from(a), Vector6::from(g)))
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

fn law() -> impl Strategy<Value = ReachingLaw> {
    prop_oneof![
        Just(ReachingLaw::Linear),
        Just(ReachingLaw::Sign),
        (0.01..=0.2f64).prop_map(|boundary| ReachingLaw::Saturation { boundary }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// σ̇ = −r(σ) to 1e-9 (relative to the size of the terms) on the nominal model.
    #[test]
    fn sliding_variable_obeys_the_reaching_law(
        law in law(), (alpha, gamma) in gains(), state in state(), reference in reference(),
    ) {
        let (sigma_dot, r, _) = sigma_rate(law, alpha, gamma, state, reference);
        let scale = 1.0 + r.amax() + sigma_dot.amax();
        let err = (sigma_dot + r).amax();
        prop_assert!(err <= 1e-9 * scale, "|σ̇ + r(σ)| = {err:e}, scale {scale:e}");
    }

    /// Linear law: V̇ = σᵀσ̇ = −σᵀΓσ < 0 for σ ≠ 0.
    #[test]
    fn lyapunov_decreases_under_linear_law(
        (alpha, gamma) in gains(), state in state(), reference in reference(),
    ) {
        let (sigma_dot, _, cmd) = sigma_rate(ReachingLaw::Linear, alpha, gamma, state, reference);
        let s = cmd.group(SlidingMode::SIGMA);
        let vdot = s.dot(&sigma_dot);
        let expected = -s.component_mul(&gamma).dot(&s);
        prop_assert!((vdot - expected).abs() <= 1e-9 * (1.0 + expected.abs()) * (1.0 + s.amax()));
        if s.amax() > 1e-6 {
            prop_assert!(vdot < 0.0, "V̇ = {vdot} for σ = {s:?}");
        }
    }

    /// Sign law: V̇ = −Σ Γᵢ|σᵢ|.
    #[test]
    fn lyapunov_decreases_under_sign_law(
        (alpha, gamma) in gains(), state in state(), reference in reference(),
    ) {
        let (sigma_dot, _, cmd) = sigma_rate(ReachingLaw::Sign, alpha, gamma, state, reference);
        let s = cmd.group(SlidingMode::SIGMA);
        let vdot = s.dot(&sigma_dot);
        let expected = -gamma.dot(&s.abs());
        prop_assert!((vdot - expected).abs() <= 1e-9 * (1.0 + expected.abs()) * (1.0 + s.amax()));
        if s.amax() > 1e-9 {
            prop_assert!(vdot < 0.0);
        }
    }
}

/// The command is clamped to ±force_limit and τ_cmd keeps the unclamped value.
#[test]
fn command_is_clamped_to_the_force_limit() {
    let plant = platform();
    let mut smc = SlidingMode::new(
        NominalModel::new(plant),
        ReachingLaw::Linear,
        Box::new(FixedGains::paper()),
        5.0,
    )
    .unwrap();
    let state = PlatformState {
        q: Vector6::from(strategies::NEUTRAL),
        qd: Vector6::zeros(),
    };
    let reference = Reference {
        q: Vector6::new(0.05, 0.0, 0.3, 0.3, 0.0, 0.0),
        ..Reference::default()
    };
    let mut cmd = ControlCommand::default();
    smc.step(0.0, &state, &reference, &mut cmd).unwrap();
    assert!(cmd.tau_cmd.amax() > 5.0);
    assert!(cmd.tau.amax() <= 5.0);
    for i in 0..6 {
        assert_eq!(cmd.tau[i], cmd.tau_cmd[i].clamp(-5.0, 5.0));
    }
}

/// With the legs in the base plane (z = 0) Ĵᵀ is singular: a typed error, not a NaN.
#[test]
fn singular_jacobian_is_a_typed_error() {
    let mut smc = SlidingMode::new(
        NominalModel::new(platform()),
        ReachingLaw::Linear,
        Box::new(FixedGains::paper()),
        100.0,
    )
    .unwrap();
    let state = PlatformState::default();
    let mut cmd = ControlCommand::default();
    let err = smc
        .step(0.0, &state, &Reference::default(), &mut cmd)
        .unwrap_err();
    assert!(
        matches!(err, stewart_smc::SmcError::SingularJacobian { .. }),
        "{err}"
    );
}

/// NaN in the state gives a typed error.
#[test]
fn non_finite_state_is_rejected() {
    let mut smc = SlidingMode::new(
        NominalModel::new(platform()),
        ReachingLaw::Linear,
        Box::new(FixedGains::paper()),
        100.0,
    )
    .unwrap();
    let mut state = PlatformState {
        q: Vector6::from(strategies::NEUTRAL),
        qd: Vector6::zeros(),
    };
    state.qd[2] = f64::NAN;
    let mut cmd = ControlCommand::default();
    let err = smc
        .step(0.0, &state, &Reference::default(), &mut cmd)
        .unwrap_err();
    assert!(matches!(err, stewart_smc::SmcError::NonFinite { .. }));
}

/// Bad parameters are refused when the controller is built.
#[test]
fn bad_parameters_are_refused() {
    assert!(FixedGains::new(Vector6::repeat(5.0), Vector6::repeat(-1.0)).is_err());
    assert!(FixedGains::new(Vector6::repeat(f64::NAN), Vector6::repeat(50.0)).is_err());
    let make = |law, limit| {
        SlidingMode::new(
            NominalModel::new(platform()),
            law,
            Box::new(FixedGains::paper()),
            limit,
        )
    };
    assert!(make(ReachingLaw::Linear, 0.0).is_err());
    assert!(make(ReachingLaw::Saturation { boundary: 0.0 }, 100.0).is_err());
    assert!(NominalModel::perturbed(&platform(), -1.0, 1.0).is_err());
}
