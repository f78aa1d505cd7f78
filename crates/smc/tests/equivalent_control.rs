//! The equivalent control's two details that the Lyapunov tests do not reach: the zero-order
//! hold compensation (the model evaluated at the middle of the hold interval) and the refusal
//! of a Jacobian too close to singular.

use nalgebra::{Matrix6, Vector6};
use stewart_dynamics::{DisturbanceSchedule, RigidBodyParams, StewartPlatform};
use stewart_kinematics::Geometry;
use stewart_smc::{
    ControlCommand, Controller, FixedGains, NominalModel, PlatformState, ReachingLaw, Reference,
    SlidingMode, SmcError, solve_leg_forces,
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

const ALPHA: [f64; 6] = [3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
const GAMMA: [f64; 6] = [20.0, 30.0, 40.0, 50.0, 60.0, 70.0];

/// A moving state away from the reference, and a reference with an acceleration.
fn state_and_reference() -> (PlatformState, Reference) {
    let state = PlatformState {
        q: Vector6::new(0.01, -0.008, 0.25, 0.05, -0.04, 0.06),
        qd: Vector6::new(0.2, -0.15, 0.1, 1.5, -1.2, 2.0),
    };
    let reference = Reference {
        q: Vector6::new(0.012, -0.005, 0.252, 0.04, -0.03, 0.05),
        qd: Vector6::new(0.18, -0.1, 0.12, 1.4, -1.0, 1.8),
        qdd: Vector6::new(1.0, -2.0, 0.5, 8.0, -6.0, 4.0),
    };
    (state, reference)
}

fn controller(hold: Option<f64>) -> SlidingMode {
    let smc = SlidingMode::new(
        NominalModel::new(platform()),
        ReachingLaw::Linear,
        Box::new(FixedGains::new(Vector6::from(ALPHA), Vector6::from(GAMMA)).unwrap()),
        1e15,
    )
    .unwrap();
    match hold {
        Some(h) => smc.with_hold_compensation(h).unwrap(),
        None => smc,
    }
}

/// The commanded acceleration a = q̈_ref + α∘ė + Γ∘σ, σ = α∘e + ė, e = q_ref − q, from the
/// state and the reference (not from the controller's diagnostics).
fn commanded_acceleration(state: &PlatformState, reference: &Reference) -> Vector6<f64> {
    let (alpha, gamma) = (Vector6::from(ALPHA), Vector6::from(GAMMA));
    let (e, ed) = (reference.q - state.q, reference.qd - state.qd);
    let sigma = alpha.component_mul(&e) + ed;
    reference.qdd + alpha.component_mul(&ed) + gamma.component_mul(&sigma)
}

/// The leg forces that give acceleration `a` at (q, q̇) on the plant: Jᵀτ = M a + C q̇ + G.
fn forces_at(q: &Vector6<f64>, qd: &Vector6<f64>, a: &Vector6<f64>) -> Vector6<f64> {
    let t = platform().terms(q, qd).unwrap();
    t.jacobian
        .transpose()
        .lu()
        .solve(&(t.mass * a + t.coriolis + t.gravity))
        .unwrap()
}

fn command(smc: &mut SlidingMode, state: &PlatformState, reference: &Reference) -> Vector6<f64> {
    let mut cmd = ControlCommand::default();
    smc.step(0.0, state, reference, &mut cmd).unwrap();
    cmd.tau_cmd
}

/// Without compensation the model is evaluated at the sampled state; with a hold period h, at
/// the state the commanded acceleration a reaches at h/2: q + q̇h/2 + a h²/8 and q̇ + a h/2.
/// Both to 1e-9 of the forces, against forces solved here from the plant's terms.
#[test]
fn the_hold_compensation_evaluates_the_model_at_the_middle_of_the_hold() {
    let (state, reference) = state_and_reference();
    let a = commanded_acceleration(&state, &reference);
    let plain = command(&mut controller(None), &state, &reference);
    let want = forces_at(&state.q, &state.qd, &a);
    assert!(
        (plain - want).amax() < 1e-9 * want.amax(),
        "{plain} vs {want}"
    );
    for h in [1e-3, 4e-3] {
        let held = command(&mut controller(Some(h)), &state, &reference);
        let q_mid = state.q + state.qd * (0.5 * h) + a * (0.125 * h * h);
        let qd_mid = state.qd + a * (0.5 * h);
        let want = forces_at(&q_mid, &qd_mid, &a);
        assert!(
            (held - want).amax() < 1e-9 * want.amax(),
            "h = {h}: {held} vs {want}"
        );
        assert!((held - plain).amax() > 1e-6 * want.amax(), "h = {h}");
    }
}

/// What the compensation is for: over a hold interval of the nominal plant under the held
/// command (integrated here by RK4), the mean acceleration (q̇(h) − q̇(0))/h misses the
/// commanded one by O(h) without it and by O(h²) with it: halving h halves the plain error
/// and quarters the compensated one, which is the smaller.
#[test]
fn the_compensated_hold_delivers_the_commanded_mean_acceleration_to_second_order() {
    let (state, reference) = state_and_reference();
    let a = commanded_acceleration(&state, &reference);
    let plant = platform();
    let accel = |q: &Vector6<f64>, qd: &Vector6<f64>, tau: &Vector6<f64>| {
        let t = plant.terms(q, qd).unwrap();
        t.mass
            .lu()
            .solve(&(t.jacobian.transpose() * tau - t.coriolis - t.gravity))
            .unwrap()
    };
    let mean_error = |tau: Vector6<f64>, h: f64| {
        let (mut q, mut qd) = (state.q, state.qd);
        let n = 200;
        let dt = h / n as f64;
        for _ in 0..n {
            let k1 = (qd, accel(&q, &qd, &tau));
            let k2 = (
                qd + k1.1 * (dt / 2.0),
                accel(&(q + k1.0 * (dt / 2.0)), &(qd + k1.1 * (dt / 2.0)), &tau),
            );
            let k3 = (
                qd + k2.1 * (dt / 2.0),
                accel(&(q + k2.0 * (dt / 2.0)), &(qd + k2.1 * (dt / 2.0)), &tau),
            );
            let k4 = (
                qd + k3.1 * dt,
                accel(&(q + k3.0 * dt), &(qd + k3.1 * dt), &tau),
            );
            q += (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * (dt / 6.0);
            qd += (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) * (dt / 6.0);
        }
        ((qd - state.qd) / h - a).norm()
    };
    let errors = |h: f64| {
        (
            mean_error(command(&mut controller(None), &state, &reference), h),
            mean_error(command(&mut controller(Some(h)), &state, &reference), h),
        )
    };
    let (plain, held) = errors(4e-3);
    let (plain_half, held_half) = errors(2e-3);
    assert!(held < 0.1 * plain, "4 ms: {held:e} vs plain {plain:e}");
    let (plain_order, held_order) = (plain / plain_half, held / held_half);
    assert!(
        (1.7..2.3).contains(&plain_order),
        "plain: {plain:e} at 4 ms, {plain_half:e} at 2 ms"
    );
    assert!(
        (3.4..4.6).contains(&held_order),
        "compensated: {held:e} at 4 ms, {held_half:e} at 2 ms"
    );
}

/// A Jacobian whose smallest/largest LU pivot ratio is below the threshold is refused with
/// that ratio, even where the LU could still solve it; one just above it is solved; an
/// all-zero one (ratio 0/0) is refused.
#[test]
fn a_nearly_singular_jacobian_is_refused_with_its_pivot_ratio() {
    let q = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
    let near = Matrix6::from_diagonal(&Vector6::new(2.0, 2.0, 2.0, 2.0, 2.0, 2e-12));
    match solve_leg_forces(&near, &q, 1e-9) {
        Err(SmcError::SingularJacobian {
            pivot_ratio,
            threshold,
        }) => {
            assert_eq!(pivot_ratio, 1e-12);
            assert_eq!(threshold, 1e-9);
        }
        other => panic!("{other:?}"),
    }
    let fine = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, 1.0, 1.0, 1e-8));
    let tau = solve_leg_forces(&fine, &q, 1e-9).unwrap();
    assert!(
        (tau[5] - 6e8).abs() < 1e-6 && (tau[0] - 1.0).abs() < 1e-15,
        "{tau}"
    );
    // "Below" the threshold: a ratio equal to it is accepted.
    let at = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, 1.0, 1.0, 1e-9));
    assert!(solve_leg_forces(&at, &q, 1e-9).is_ok());
    match solve_leg_forces(&Matrix6::zeros(), &q, 1e-9) {
        Err(SmcError::SingularJacobian { pivot_ratio, .. }) => assert_eq!(pivot_ratio, 0.0),
        other => panic!("{other:?}"),
    }
}

/// The hold period must be a positive, finite time; the refusal names the key.
#[test]
fn a_hold_period_that_is_no_time_is_refused() {
    for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        match controller(None).with_hold_compensation(h) {
            Err(SmcError::InvalidParameter { name, reason }) => {
                assert_eq!(name, "hold_compensation");
                assert!(reason.contains("must be finite and > 0"), "{reason}");
            }
            other => panic!("{h}: {other:?}"),
        }
    }
}

/// The sliding mode declares its diagnostics σ, α and Γ per channel, in the log's names, and
/// a nominal model reports the pivot threshold it refuses below.
#[test]
fn the_sliding_mode_names_its_diagnostics_and_its_model_its_threshold() {
    let names: Vec<String> = ["sigma", "alpha", "gamma"]
        .iter()
        .flat_map(|p| ["x", "y", "z", "phi", "theta", "psi"].map(|c| format!("{p}_{c}")))
        .collect();
    assert_eq!(controller(None).diagnostics(), names);
    assert_eq!(NominalModel::new(platform()).pivot_threshold(), 1e-9);
    assert_eq!(SlidingMode::DEFAULT_PIVOT_THRESHOLD, 1e-9);
}

/// A perturbed model scales the platform's mass and inertia and the payload's inertia, and
/// keeps the payload's centre of mass.
#[test]
fn a_perturbed_model_scales_the_payload_s_inertia_too() {
    let payload = stewart_dynamics::Payload {
        com_offset: nalgebra::Vector3::new(0.01, -0.02, 0.03),
        inertia: nalgebra::Matrix3::new(
            0.004, 0.0002, 0.0, 0.0002, 0.005, 0.0001, 0.0, 0.0001, 0.007,
        ),
    };
    let plant = platform().with_payload(payload).unwrap();
    let model = NominalModel::perturbed(&plant, 1.2, 0.8).unwrap();
    let p = model.platform();
    assert!((p.params().mass - 1.2 * plant.params().mass).abs() < 1e-15);
    assert!((p.params().inertia - plant.params().inertia * 0.8).amax() < 1e-18);
    let got = p.payload().unwrap();
    assert_eq!(got.com_offset, payload.com_offset);
    assert!(
        (got.inertia - payload.inertia * 0.8).amax() < 1e-18,
        "{}",
        got.inertia
    );
}

/// A non-finite entry anywhere in the state or the reference is refused, naming which.
#[test]
fn a_non_finite_state_or_reference_is_refused_by_name() {
    let (state, reference) = state_and_reference();
    let mut smc = controller(None);
    let mut cmd = ControlCommand::default();
    for k in 0..2 {
        let mut bad = state;
        if k == 0 {
            bad.q[3] = f64::NAN
        } else {
            bad.qd[1] = f64::INFINITY
        }
        let e = smc.step(0.0, &bad, &reference, &mut cmd).unwrap_err();
        assert!(matches!(e, SmcError::NonFinite { what: "state" }), "{e:?}");
    }
    for k in 0..3 {
        let mut bad = reference;
        match k {
            0 => bad.q[0] = f64::NAN,
            1 => bad.qd[5] = f64::NEG_INFINITY,
            _ => bad.qdd[2] = f64::NAN,
        }
        let e = smc.step(0.0, &state, &bad, &mut cmd).unwrap_err();
        assert!(
            matches!(e, SmcError::NonFinite { what: "reference" }),
            "{e:?}"
        );
    }
}

/// A perturbed model's scales must be finite and > 0, each refused by its name.
#[test]
fn a_perturbation_scale_that_is_no_scale_is_refused() {
    let plant = platform();
    for bad in [0.0, -0.5, f64::NAN, f64::INFINITY] {
        for (mass, inertia, name) in [(bad, 1.0, "mass_scale"), (1.0, bad, "inertia_scale")] {
            match NominalModel::perturbed(&plant, mass, inertia) {
                Err(SmcError::InvalidParameter { name: got, .. }) => assert_eq!(got, name),
                other => panic!("{bad}: {other:?}"),
            }
        }
    }
}

/// The controller reports the reaching law it was built with, and shows it when debugged.
#[test]
fn the_sliding_mode_reports_its_law() {
    let law = ReachingLaw::Saturation { boundary: 0.05 };
    let smc = SlidingMode::new(
        NominalModel::new(platform()),
        law,
        Box::new(FixedGains::paper()),
        55.0,
    )
    .unwrap();
    assert_eq!(smc.reaching_law(), law);
    assert_eq!(
        format!("{smc:?}"),
        "SlidingMode { law: Saturation { boundary: 0.05 }, force_limit: 55.0, .. }"
    );
}
