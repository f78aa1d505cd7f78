//! The SPEC §9 state estimator: FK of the measured legs, the filtered backward difference,
//! offsets, failures, and that a step does not allocate.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use stewart_kinematics::{
    DEFAULT_MAX_POSE_JUMP, EstimatorConfig, EstimatorError, FkOptions, Geometry, KinematicsError,
    Matrix3, Matrix6, StateEstimator, Vector3, Vector6, sensor_residual_bound,
    velocity_filter_gain,
};

/// Counts the allocations of the current thread only (tests run in parallel).
struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const DT: f64 = 1e-3;

fn home() -> Vector6<f64> {
    Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0)
}

/// A smooth six-axis motion around the neutral pose (m, rad).
fn wave(t: f64) -> Vector6<f64> {
    let w = 2.0 * std::f64::consts::PI;
    Vector6::new(
        0.02 * (w * 0.5 * t).sin(),
        -0.015 * (w * 0.7 * t).sin(),
        0.25 + 0.01 * (w * 0.3 * t).cos() - 0.01,
        0.1 * (w * 0.4 * t).sin(),
        -0.08 * (w * 0.6 * t).sin(),
        0.15 * (w * 0.2 * t).sin(),
    )
}

fn legs_of(g: &Geometry, q: &Vector6<f64>) -> [f64; 6] {
    g.leg_lengths(q).unwrap().into()
}

fn estimator(cutoff: f64, q0: Vector6<f64>, v0: Vector6<f64>) -> StateEstimator {
    let config = EstimatorConfig {
        velocity_filter_hz: cutoff,
        initial_velocity: v0,
        ..EstimatorConfig::new(DT, q0)
    };
    StateEstimator::new(Geometry::paper(), config).unwrap()
}

#[test]
fn exact_lengths_give_the_true_pose() {
    let g = Geometry::paper();
    let mut est = estimator(200.0, home(), Vector6::zeros());
    for k in 0..2000 {
        let q = wave(k as f64 * DT);
        let (qh, _) = est.step(&legs_of(&g, &q)).unwrap();
        assert!(
            (qh - q).amax() <= 1e-12,
            "step {k}: error {:e}",
            (qh - q).amax()
        );
        if k > 0 {
            assert!(
                est.last_iterations() <= 4,
                "warm start took {}",
                est.last_iterations()
            );
        }
    }
    assert_eq!(est.steps(), 2000);
}

/// dl/dq by central differences of the inverse kinematics (independent of the analytic J).
fn jacobian_fd(g: &Geometry, q: &Vector6<f64>) -> Matrix6<f64> {
    let h = 1e-6;
    let mut j = Matrix6::zeros();
    for c in 0..6 {
        let mut qp = *q;
        let mut qm = *q;
        qp[c] += h;
        qm[c] -= h;
        let d = (g.leg_lengths(&qp).unwrap() - g.leg_lengths(&qm).unwrap()) / (2.0 * h);
        j.set_column(c, &d);
    }
    j
}

#[test]
fn quantisation_error_is_bounded_through_the_inverse_jacobian() {
    let g = Geometry::paper();
    let res = 1e-6;
    let mut est = estimator(200.0, home(), Vector6::zeros());
    let mut worst_ratio: f64 = 0.0;
    for k in 0..1500 {
        let q = wave(k as f64 * 2.0 * DT);
        let l = legs_of(&g, &q);
        let measured = l.map(|x| res * (x / res).round());
        let (qh, _) = est.step(&measured).unwrap();
        let jinv_norm = 1.0 / jacobian_fd(&g, &q).singular_values().min();
        // ‖Δl‖₂ ≤ √6·res/2, the FK residual adds ≤ √6·tolerance; 1e-3 of slack for the
        // finite-difference J and the second-order term.
        let bound = jinv_norm * 6f64.sqrt() * (res / 2.0 + 1e-13) * (1.0 + 1e-3);
        let err = (qh - q).norm();
        assert!(err <= bound, "step {k}: |q̂ − q| = {err:e} > {bound:e}");
        worst_ratio = worst_ratio.max(err / bound);
    }
    // The quantisation does act: the error is a visible fraction of its bound.
    assert!(worst_ratio > 0.05, "worst error/bound only {worst_ratio}");
}

#[test]
fn the_velocity_follows_the_filter_recursion() {
    let g = Geometry::paper();
    let cutoff = 50.0;
    let v0 = Vector6::new(0.01, 0.0, -0.02, 0.1, 0.0, 0.05);
    let mut est = estimator(cutoff, home(), v0);
    let a = 1.0 - (-2.0 * std::f64::consts::PI * cutoff * DT).exp();
    assert_eq!(est.gain(), a);
    let (mut q_prev, mut v) = (Vector6::zeros(), v0);
    let (mut q_true_prev, mut v_true) = (Vector6::zeros(), v0);
    for k in 0..1000 {
        let q = wave(k as f64 * DT);
        let (qh, vh) = est.step(&legs_of(&g, &q)).unwrap();
        if k == 0 {
            assert_eq!(
                vh, v0,
                "the first velocity estimate is the initial velocity"
            );
        } else {
            for c in 0..6 {
                v[c] += a * ((qh[c] - q_prev[c]) / DT - v[c]);
                v_true[c] += a * ((q[c] - q_true_prev[c]) / DT - v_true[c]);
            }
            // Against the estimator's own poses: the same arithmetic, to rounding.
            let tol = 4.0 * f64::EPSILON * v.amax().max(1.0);
            assert!((vh - v).amax() <= tol, "step {k}: {:e}", (vh - v).amax());
            // Against the true poses: FK errors of 1e-12 m divided by dt.
            assert!((vh - v_true).amax() <= 5e-9, "step {k}");
        }
        q_prev = qh;
        q_true_prev = q;
    }
}

#[test]
fn zero_cutoff_is_exactly_the_backward_difference() {
    let g = Geometry::paper();
    let mut est = estimator(0.0, home(), Vector6::repeat(0.3));
    assert_eq!(est.gain(), 1.0);
    let mut q_prev = Vector6::zeros();
    for k in 0..300 {
        let (qh, vh) = est.step(&legs_of(&g, &wave(k as f64 * DT))).unwrap();
        if k == 0 {
            assert_eq!(vh, Vector6::repeat(0.3));
        } else {
            assert_eq!(vh, (qh - q_prev) / DT, "step {k}");
        }
        q_prev = qh;
    }
}

#[test]
fn the_gain_discretises_the_continuous_first_order_lag() {
    for (f, dt) in [(200.0, 1e-3), (20.0, 1e-3), (1.0, 1e-4), (1e3, 1e-3)] {
        let a = velocity_filter_gain(f, dt);
        assert_eq!(a, 1.0 - (-2.0 * std::f64::consts::PI * f * dt).exp());
        assert!(a > 0.0 && a < 1.0);
    }
    assert_eq!(velocity_filter_gain(0.0, 1e-3), 1.0);
    // A velocity step c from v₀ = 0: v_k = c(1 − (1 − a)^k) must equal the continuous
    // first-order response c(1 − exp(−2π f_c t_k)) at the samples t_k = k·dt.
    let g = Geometry::paper();
    let cutoff = 30.0;
    let c = Vector6::new(0.02, -0.01, 0.015, 0.1, -0.05, 0.08);
    let mut est = estimator(cutoff, home(), Vector6::zeros());
    for k in 0..400 {
        let t = k as f64 * DT;
        let (_, vh) = est.step(&legs_of(&g, &(home() + c * t))).unwrap();
        let expected = c * (1.0 - (-2.0 * std::f64::consts::PI * cutoff * t).exp());
        assert!(
            (vh - expected).amax() <= 2e-9,
            "step {k}: {:e}",
            (vh - expected).amax()
        );
    }
}

/// Measurements 1, 3, 2, 5, … periods apart (a realtime controller that skipped states):
/// the estimate of a constant velocity c from rest is that of the continuous filter at the
/// measurement times, c(1 − exp(−2π f_c T)), T the time since the first measurement. The
/// fixed-period step would have divided the longer differences by one period.
#[test]
fn skipped_periods_lengthen_the_difference_and_the_filter_interval() {
    let g = Geometry::paper();
    for cutoff in [0.0, 20.0, 200.0] {
        let c = Vector6::new(0.01, -0.02, 0.015, 0.1, -0.05, 0.08);
        let mut est = estimator(cutoff, home(), Vector6::zeros());
        let gaps = [1u64, 3, 2, 5, 1, 4, 7, 1, 2, 6];
        let mut k = 0u64;
        est.step(&legs_of(&g, &home())).unwrap();
        for gap in gaps.iter().cycle().take(60) {
            k += gap;
            let t = k as f64 * DT;
            let (_, vh) = est
                .step_after(&legs_of(&g, &(home() + c * t)), *gap)
                .unwrap();
            let expected = if cutoff == 0.0 {
                c
            } else {
                c * (1.0 - (-2.0 * std::f64::consts::PI * cutoff * t).exp())
            };
            assert!(
                (vh - expected).amax() <= 2e-9,
                "f_c {cutoff}, k {k}: {:e}",
                (vh - expected).amax()
            );
        }
    }
    // One period apart, step_after is step.
    let q = home() + Vector6::repeat(0.001);
    let (mut a, mut b) = (
        estimator(20.0, home(), Vector6::zeros()),
        estimator(20.0, home(), Vector6::zeros()),
    );
    for m in [home(), q] {
        let m = legs_of(&g, &m);
        assert_eq!(a.step(&m).unwrap(), b.step_after(&m, 1).unwrap());
    }
}

#[test]
fn a_velocity_ramp_is_tracked_with_the_first_order_lag() {
    let g = Geometry::paper();
    let cutoff = 20.0;
    let alpha = Vector6::new(0.1, -0.05, 0.08, 0.5, -0.3, 0.4);
    let mut est = estimator(cutoff, home(), Vector6::zeros());
    let a = velocity_filter_gain(cutoff, DT);
    // Raw differences of q = q₀ + ½αt²: r_k = α·dt·(k − ½), a ramp of slope β = α·dt per step.
    // The recursion's exact solution: v_k = r_k − s + (1 − a)^k (v₀ − r₀ + s), s = β(1 − a)/a.
    let beta = alpha * DT;
    let s = beta * ((1.0 - a) / a);
    let r = |k: f64| alpha * (DT * (k - 0.5));
    for k in 0..300 {
        let t = k as f64 * DT;
        let (_, vh) = est
            .step(&legs_of(&g, &(home() + alpha * (0.5 * t * t))))
            .unwrap();
        if k == 0 {
            continue;
        }
        let kf = k as f64;
        let exact = r(kf) - s + (-r(0.0) + s) * (1.0 - a).powi(k);
        assert!(
            (vh - exact).amax() <= 2e-9,
            "step {k}: {:e}",
            (vh - exact).amax()
        );
    }
    // After the transient the estimate lags the true velocity αt by τ = dt/2 + dt(1 − a)/a,
    // close to the continuous filter's 1/(2π f_c).
    let t = 299.0 * DT;
    let lag_time = (alpha * t - est.velocity()).component_div(&alpha);
    let tau = DT / 2.0 + DT * (1.0 - a) / a;
    assert!(
        (lag_time.add_scalar(-tau)).amax() <= 1e-6,
        "{lag_time:?} vs {tau}"
    );
    let continuous = 1.0 / (2.0 * std::f64::consts::PI * cutoff);
    assert!(
        (tau - continuous).abs() <= 0.01 * continuous,
        "{tau} vs {continuous}"
    );
}

#[test]
fn a_known_constant_offset_is_removed_exactly() {
    let g = Geometry::paper();
    let offsets = [1e-3, -2e-3, 5e-4, 0.0, 3e-3, -7.5e-4];
    let config = EstimatorConfig {
        leg_offsets: offsets,
        ..EstimatorConfig::new(DT, home())
    };
    let mut with = StateEstimator::new(g.clone(), config).unwrap();
    let mut plain = estimator(200.0, home(), Vector6::zeros());
    let mut unaware = estimator(200.0, home(), Vector6::zeros());
    for k in 0..500 {
        let q = wave(k as f64 * DT);
        let l = legs_of(&g, &q);
        let shifted: [f64; 6] = std::array::from_fn(|i| l[i] + offsets[i]);
        let (qw, vw) = with.step(&shifted).unwrap();
        let (qp, vp) = plain.step(&l).unwrap();
        let (qu, _) = unaware.step(&shifted).unwrap();
        assert!((qw - q).amax() <= 1e-12, "step {k}");
        assert!(
            (qw - qp).amax() <= 1e-12 && (vw - vp).amax() <= 2e-9,
            "step {k}"
        );
        assert!(
            (qu - q).amax() > 1e-4,
            "an ignored offset must show, step {k}"
        );
    }
}

fn fk_failure(result: Result<(Vector6<f64>, Vector6<f64>), EstimatorError>) -> (u64, [f64; 6]) {
    match result {
        Err(EstimatorError::ForwardKinematics { step, measured, .. })
        | Err(EstimatorError::PoseJump { step, measured, .. }) => (step, measured),
        other => panic!("expected an FK failure, got {other:?}"),
    }
}

#[test]
fn impossible_legs_are_typed_errors_not_nan() {
    let g = Geometry::paper();
    // |lᵢ − lⱼ| ≤ |aᵢ − aⱼ| + |bᵢ − bⱼ| ≤ 0.4 + 0.2 m for this geometry, so these cannot close.
    let beyond = [0.3, 0.3, 0.3, 0.3, 0.3, 1.5];
    let cases: [[f64; 6]; 4] = [
        beyond,
        [0.3, 10.0, 0.3, 10.0, 0.3, 10.0],
        [0.3, 0.3, f64::NAN, 0.3, 0.3, 0.3],
        [0.3, 0.3, 0.3, -0.1, 0.3, 0.3],
    ];
    for legs in cases {
        let mut est = estimator(200.0, home(), Vector6::zeros());
        let (step, measured) = fk_failure(est.step(&legs));
        assert_eq!(step, 0);
        assert_eq!(measured.map(f64::to_bits), legs.map(f64::to_bits));
        assert_eq!(
            est.pose(),
            &home(),
            "a failure leaves the estimate as it was"
        );
        assert_eq!(est.steps(), 0);
    }
    // Mid-run: the error names the step and the lengths, and the run can go on.
    let mut est = estimator(200.0, home(), Vector6::zeros());
    for k in 0..5 {
        est.step(&legs_of(&g, &wave(k as f64 * DT))).unwrap();
    }
    let before = (*est.pose(), *est.velocity());
    let err = est.step(&beyond).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("step 5") && msg.contains("1.5"), "{msg}");
    assert_eq!((*est.pose(), *est.velocity()), before);
    let (qh, vh) = est.step(&legs_of(&g, &wave(5.0 * DT))).unwrap();
    assert!((qh - wave(5.0 * DT)).amax() <= 1e-12);
    assert!(vh.iter().all(|v| v.is_finite()));
}

#[test]
fn all_legs_ten_metres_is_rejected_as_an_implausible_jump() {
    // Six equal 10 m legs do close the chain, with the platform ten metres up: Newton from the
    // neutral pose finds that assembly, and the plausibility limit rejects it.
    let g = Geometry::paper();
    let mut est = estimator(200.0, home(), Vector6::zeros());
    assert_eq!(est.max_jump(), DEFAULT_MAX_POSE_JUMP);
    match est.step(&[10.0; 6]) {
        Err(EstimatorError::PoseJump {
            step: 0,
            measured,
            jump,
            limit,
        }) => {
            assert_eq!(measured, [10.0; 6]);
            assert!(jump > 9.0 && jump.is_finite(), "{jump}");
            assert_eq!(limit, DEFAULT_MAX_POSE_JUMP);
        }
        other => panic!("expected a pose jump, got {other:?}"),
    }
    assert_eq!(est.pose(), &home());
    // Without the limit the solution is a genuine one: its legs are 10 m.
    let mut lax = estimator(200.0, home(), Vector6::zeros())
        .with_max_jump(100.0)
        .unwrap();
    let (q, v) = lax.step(&[10.0; 6]).unwrap();
    let l = g.leg_lengths(&q).unwrap();
    assert!((l - Vector6::repeat(10.0)).amax() <= 1e-12, "{q:?}");
    assert!(q[2] > 9.0 && v == Vector6::zeros());
    // A real motion step passes the default limit untouched.
    let q1 = home() + Vector6::new(5e-3, -5e-3, 5e-3, 0.05, -0.05, 0.05);
    let (q1h, _) = est.step(&legs_of(&g, &q1)).unwrap();
    assert!((q1h - q1).amax() <= 1e-12);
    for limit in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = estimator(200.0, home(), Vector6::zeros())
            .with_max_jump(limit)
            .unwrap_err();
        assert!(
            matches!(e, EstimatorError::InvalidJumpLimit { .. }),
            "{e:?}"
        );
    }
}

#[test]
fn bad_parameters_are_typed_errors_with_their_keys() {
    let g = Geometry::paper();
    let build = |f: &dyn Fn(&mut EstimatorConfig)| {
        let mut c = EstimatorConfig::new(DT, home());
        f(&mut c);
        StateEstimator::new(g.clone(), c).unwrap_err()
    };
    assert_eq!(build(&|c| c.dt = 0.0).key(), Some("simulation.dt"));
    assert_eq!(build(&|c| c.dt = f64::NAN).key(), Some("simulation.dt"));
    let e = build(&|c| c.velocity_filter_hz = -1.0);
    assert_eq!(e.key(), Some("sensor.velocity_filter_hz"));
    assert!(e.to_string().starts_with("sensor.velocity_filter_hz"));
    assert_eq!(
        build(&|c| c.velocity_filter_hz = f64::INFINITY).key(),
        Some("sensor.velocity_filter_hz")
    );
    let e = build(&|c| c.leg_offsets[2] = f64::NAN);
    assert!(matches!(e, EstimatorError::InvalidOffset { index: 2, .. }));
    assert_eq!(e.key(), Some("controller.nominal.leg_offsets"));
    let e = build(&|c| c.initial_pose[4] = f64::INFINITY);
    assert_eq!(e.key(), Some("initial_pose"));
    assert_eq!(
        build(&|c| c.initial_velocity[0] = f64::NAN).key(),
        Some("initial_velocity")
    );
    let e = build(&|c| c.fk.tolerance = 0.0);
    assert!(matches!(
        e,
        EstimatorError::InvalidFkOptions(KinematicsError::InvalidFkOption {
            field: "tolerance",
            ..
        })
    ));
}

#[test]
fn reset_returns_to_the_initial_state() {
    let g = Geometry::paper();
    let mut est = estimator(100.0, home(), Vector6::repeat(0.01));
    let run = |est: &mut StateEstimator| {
        (0..50)
            .map(|k| est.step(&legs_of(&g, &wave(k as f64 * DT))).unwrap())
            .collect::<Vec<_>>()
    };
    let first = run(&mut est);
    est.reset();
    assert_eq!(
        (est.pose(), est.velocity(), est.steps()),
        (&home(), &Vector6::repeat(0.01), 0)
    );
    assert_eq!(run(&mut est), first);
}

#[test]
fn a_step_does_not_allocate() {
    let g = Geometry::paper();
    let measured: Vec<[f64; 6]> = (0..1000)
        .map(|k| legs_of(&g, &wave(k as f64 * DT)).map(|x| 1e-6 * (x / 1e-6).round()))
        .collect();
    let mut est = estimator(200.0, home(), Vector6::zeros());
    let before = ALLOCS.with(|c| c.get());
    let mut last = Vector6::zeros();
    for l in &measured {
        last = est.step(l).unwrap().0;
    }
    assert_eq!(ALLOCS.with(|c| c.get()) - before, 0);
    assert!((last - wave(999.0 * DT)).amax() < 1e-4);
}

/// A small seeded normal generator for the tests (xorshift64* and Box–Muller), so this crate
/// needs no random-number dependency.
struct Gauss(u64);

impl Gauss {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// Per-component variances of the estimate when the legs of a resting platform carry white
/// noise of variance `leg_var`, against the linearised prediction: pose Σ_q = leg_var·J⁻¹J⁻ᵀ,
/// velocity Σ_q·2a²/((2 − a)dt²) (the filtered difference's noise gain Σ g_k², g the impulse
/// response a, −a²(1 − a)^(k−1)). Returns the velocity standard deviations.
fn check_noise_gain(res: f64, noise_std: f64, cutoff: f64, tolerance: f64) -> Vector6<f64> {
    let g = Geometry::paper();
    let q = Vector6::new(0.01, -0.02, 0.27, 0.1, -0.05, 0.2);
    let l = legs_of(&g, &q);
    let mut est = estimator(cutoff, q, Vector6::zeros());
    let a = est.gain();
    let mut gauss = Gauss(0x9e37_79b9_7f4a_7c15);
    let (skip, n) = (100, 40_000);
    let (mut sq, mut sv) = (Vector6::<f64>::zeros(), Vector6::<f64>::zeros());
    for k in 0..skip + n {
        let measured = l.map(|x| {
            let y = x + noise_std * gauss.normal();
            if res > 0.0 {
                res * (y / res).round()
            } else {
                y
            }
        });
        let (qh, vh) = est.step(&measured).unwrap();
        if k >= skip {
            sq += (qh - q).map(|e| e * e);
            sv += vh.map(|e| e * e);
        }
    }
    let (sq, sv) = (sq / n as f64, sv / n as f64);
    let jinv = jacobian_fd(&g, &q).try_inverse().unwrap();
    let leg_var = noise_std * noise_std + res * res / 12.0;
    let cov = jinv * jinv.transpose() * leg_var;
    let gain = 2.0 * a * a / ((2.0 - a) * DT * DT);
    for c in 0..6 {
        let (pq, pv) = (cov[(c, c)], cov[(c, c)] * gain);
        assert!(
            (sq[c] / pq - 1.0).abs() <= tolerance,
            "q[{c}]: {} vs {pq}",
            sq[c]
        );
        assert!(
            (sv[c] / pv - 1.0).abs() <= tolerance,
            "qd[{c}]: {} vs {pv}",
            sv[c]
        );
    }
    sv.map(f64::sqrt)
}

#[test]
fn leg_noise_reaches_the_estimate_through_the_inverse_jacobian_and_the_filter() {
    check_noise_gain(0.0, 0.5e-6, 200.0, 0.05);
    check_noise_gain(0.0, 0.5e-6, 20.0, 0.08);
    check_noise_gain(0.0, 0.5e-6, 0.0, 0.05);
    // The bundled hardware-like sensor: 1 µm steps dithered by 0.5 µm noise act as white leg
    // noise of variance σ² + res²/12.
    let sd = check_noise_gain(1e-6, 0.5e-6, 200.0, 0.08);
    println!("velocity noise std, 1 µm encoders with 0.5 µm noise, 200 Hz filter: {sd:?}");
}

/// The mirror of q through the base plane z = 0 of the paper's platform (both anchor sets
/// planar): p → (x, y, −z) and R → S R S with S = diag(1, 1, −1), which for
/// R = Rz(ψ) Ry(θ) Rx(φ) is Rz(ψ) Ry(−θ) Rx(−φ).
fn mirror(q: &Vector6<f64>) -> Vector6<f64> {
    Vector6::new(q[0], q[1], -q[2], -q[3], -q[4], q[5])
}

#[test]
fn the_mirror_assembly_is_refused() {
    let g = Geometry::paper();
    let q = wave(0.7);
    let m = mirror(&q);
    // The mirror is a genuine assembly of the same legs.
    let (l, lm) = (legs_of(&g, &q), legs_of(&g, &m));
    for i in 0..6 {
        assert!(
            (l[i] - lm[i]).abs() < 1e-15,
            "leg {i}: {} vs {}",
            l[i],
            lm[i]
        );
    }
    // Warm-started on the far side, Newton finds the mirror; the estimator refuses it.
    let mut est = estimator(200.0, mirror(&home()), Vector6::zeros());
    match est.step(&l) {
        Err(EstimatorError::MirrorAssembly {
            step: 0,
            measured,
            height,
        }) => {
            assert_eq!(measured, l);
            assert!((height - m[2]).abs() < 1e-12, "height {height}, z {}", m[2]);
        }
        other => panic!("expected the mirror assembly, got {other:?}"),
    }
    assert_eq!(est.pose(), &mirror(&home()), "the state is left as it was");
    assert_eq!(est.steps(), 0);
    let text = est.step(&l).unwrap_err().to_string();
    assert!(
        text.contains("mirror assembly") && text.contains("step 0"),
        "{text}"
    );
    // A restart from a guess on the far side is refused too; from this side it is the pose.
    let mut est = estimator(200.0, home(), Vector6::zeros());
    assert!(matches!(
        est.restart(&l, &mirror(&home()), &Vector6::zeros()),
        Err(EstimatorError::MirrorAssembly { .. })
    ));
    let (qh, _) = est.restart(&l, &home(), &Vector6::zeros()).unwrap();
    assert!((qh - q).amax() < 1e-12);
}

#[test]
fn the_base_plane_follows_the_base_anchors() {
    let g = Geometry::paper();
    let plane = g.base_plane();
    assert_eq!(plane.normal, Vector3::z());
    assert!(plane.centre.norm() < 1e-16);
    assert!((g.platform_height(&plane, &wave(0.2)) - wave(0.2)[2]).abs() < 1e-15);
    // The same architecture turned by 0.3 rad about x and lifted: the plane turns with it.
    let (s, c) = 0.3f64.sin_cos();
    let turn = Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c);
    let lift = Vector3::new(0.0, 0.0, 0.05);
    let base = g.base_anchors().map(|a| turn * a + lift);
    let tilted = Geometry::from_anchors(base, *g.platform_anchors()).unwrap();
    let plane = tilted.base_plane();
    assert!(
        (plane.normal - turn * Vector3::z()).norm() < 1e-12,
        "{:?}",
        plane.normal
    );
    assert!((plane.centre - lift).norm() < 1e-15);
    // A pose 0.1 m along the normal from the centre is 0.1 m high.
    let p = plane.centre + plane.normal * 0.1;
    let q = Vector6::new(p.x, p.y, p.z, 0.0, 0.0, 0.0);
    assert!((tilted.platform_height(&plane, &q) - 0.1).abs() < 1e-12);
}

/// A pose of the paper's platform where J is singular: level at z = 0.25 m, turned about z
/// (the torsional singularity), ψ* by bisection on det J in (−90°, −89°).
fn singular_pose(g: &Geometry) -> Vector6<f64> {
    let at = |psi: f64| Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, psi);
    let det = |psi: f64| g.jacobian(&at(psi)).unwrap().determinant();
    let (mut a, mut b) = ((-90f64).to_radians(), (-89f64).to_radians());
    assert!(det(a) * det(b) < 0.0);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if det(a) * det(m) <= 0.0 {
            b = m;
        } else {
            a = m;
        }
    }
    at(0.5 * (a + b))
}

/// Leg lengths that no pose has: l(q*) moved by `offset` along the left null vector w of
/// J(q*), to the side away from the image of l (the fold's curvature wᵀ l''(v, v) picks it).
/// Returns the lengths and max |wᵢ|, so that the least-squares residual is ≈ offset·max|wᵢ|.
fn beyond_the_fold(g: &Geometry, q: &Vector6<f64>, offset: f64) -> ([f64; 6], f64) {
    let svd = g.jacobian(q).unwrap().svd(true, true);
    let k = svd.singular_values.imin();
    assert!(svd.singular_values[k] < 1e-12 * svd.singular_values.max());
    let w = svd.u.unwrap().column(k).into_owned();
    let v = svd.v_t.unwrap().row(k).transpose();
    let h = 1e-4;
    let l0 = g.leg_lengths(q).unwrap();
    let second =
        g.leg_lengths(&(q + v * h)).unwrap() + g.leg_lengths(&(q - v * h)).unwrap() - l0 * 2.0;
    let curvature = w.dot(&second) / (h * h);
    assert!(curvature.abs() > 1e-3, "a fold: {curvature}");
    let l = l0 - w * (offset * curvature.signum());
    (l.into(), w.amax())
}

#[test]
fn a_stall_at_the_sensors_level_is_accepted_and_one_above_it_refused() {
    let g = Geometry::paper();
    let q_star = singular_pose(&g);
    let guess = q_star + Vector6::new(1e-3, -1e-3, 1e-3, 0.01, -0.01, 0.01);
    let resolution = 1e-6;
    let accept = sensor_residual_bound(resolution, 0.0);
    let build = |accept_residual: f64| {
        let config = EstimatorConfig {
            accept_residual,
            ..EstimatorConfig::new(DT, guess)
        };
        StateEstimator::new(g.clone(), config).unwrap()
    };
    // Lengths one resolution step beyond the fold: Newton stalls, as it does by default.
    let (l, w_max) = beyond_the_fold(&g, &q_star, resolution);
    match build(0.0).step(&l) {
        Err(EstimatorError::ForwardKinematics {
            source: KinematicsError::NotConverged { residual, .. },
            ..
        }) => assert!(residual > FkOptions::default().tolerance, "{residual}"),
        other => panic!("Newton should stall by default, got {other:?}"),
    }
    // At the sensor's level the least-squares pose is accepted: its residual is the
    // distance to the fold, along w, and it is a stationary point of the squared residual.
    let mut est = build(accept);
    let (qh, _) = est.step(&l).unwrap();
    let r = g.leg_lengths(&qh).unwrap() - Vector6::from(l);
    let expected = resolution * w_max;
    assert!(
        (est.last_residual() - expected).abs() < 1e-4 * expected,
        "residual {} vs {expected}",
        est.last_residual()
    );
    assert_eq!(est.last_residual(), r.amax());
    let j = g.jacobian(&qh).unwrap();
    let gradient = j.transpose() * r;
    assert!(
        gradient.norm() < 1e-6 * j.norm() * r.norm(),
        "Jᵀr = {gradient:?}"
    );
    assert!((qh - q_star).amax() < 1e-2, "{qh:?}");
    // Ten steps beyond the fold is not the sensor's error: refused, with the residual.
    let (far, _) = beyond_the_fold(&g, &q_star, 10.0 * resolution);
    let mut est = build(accept);
    match est.step(&far) {
        Err(EstimatorError::ForwardKinematics {
            step: 0,
            source:
                KinematicsError::Stalled {
                    residual,
                    accept: a,
                    ..
                },
            ..
        }) => {
            assert_eq!(a, accept);
            assert!(
                (residual - 10.0 * expected).abs() < 1e-3 * expected,
                "{residual}"
            );
        }
        other => panic!("expected a refused stall, got {other:?}"),
    }
    assert_eq!(est.pose(), &guess);
    // A bad bound is a typed error with its key.
    for bad in [-1e-6, f64::NAN, f64::INFINITY] {
        let config = EstimatorConfig {
            accept_residual: bad,
            ..EstimatorConfig::new(DT, home())
        };
        let e = StateEstimator::new(g.clone(), config).unwrap_err();
        assert_eq!(e.key(), Some("sensor.accept_residual"), "{e}");
    }
}

#[test]
fn accepting_a_residual_changes_nothing_where_newton_converges() {
    let g = Geometry::paper();
    let strict = estimator(200.0, home(), Vector6::zeros());
    let config = EstimatorConfig {
        accept_residual: 1e-5,
        ..*strict.config()
    };
    let mut lax = StateEstimator::new(g.clone(), config).unwrap();
    let mut strict = strict;
    for k in 0..500 {
        let l = legs_of(&g, &wave(k as f64 * DT)).map(|x| 1e-6 * (x / 1e-6).round());
        assert_eq!(strict.step(&l).unwrap(), lax.step(&l).unwrap(), "step {k}");
    }
}

#[test]
fn a_restart_seeds_from_the_state_it_receives() {
    let g = Geometry::paper();
    let t = 1.2;
    let (q, q_next) = (wave(t), wave(t + DT));
    assert!(
        (q - home()).amax() > DEFAULT_MAX_POSE_JUMP,
        "far from the initial pose"
    );
    let v = (wave(t + 1e-6) - wave(t - 1e-6)) / 2e-6;
    // A fresh estimator taking this state as a next step refuses it as a jump.
    let mut fresh = estimator(200.0, home(), Vector6::zeros());
    assert!(matches!(
        fresh.step(&legs_of(&g, &q)),
        Err(EstimatorError::PoseJump { .. })
    ));
    // Restarted from the state it receives: the pose is the measured one, the velocity the
    // one given, and the next step differences against this pose.
    let (qh, vh) = fresh.restart(&legs_of(&g, &q), &home(), &v).unwrap();
    assert!((qh - q).amax() < 1e-12);
    assert_eq!(vh, v);
    assert_eq!(fresh.steps(), 1);
    let a = fresh.gain();
    let expected = v + ((q_next - qh) / DT - v) * a;
    let (qn, vn) = fresh.step(&legs_of(&g, &q_next)).unwrap();
    assert!((qn - q_next).amax() < 1e-12);
    assert!((vn - expected).amax() < 1e-9, "{vn:?} vs {expected:?}");
    // Seeded with a known state instead, the same.
    let mut seeded = estimator(200.0, home(), Vector6::zeros());
    seeded.seed(&q, &v).unwrap();
    let (qs, vs) = seeded.step(&legs_of(&g, &q_next)).unwrap();
    assert!((qs - q_next).amax() < 1e-12);
    let expected = v + ((qs - q) / DT - v) * a;
    assert!((vs - expected).amax() < 1e-9);
    assert_eq!(seeded.steps(), 1);
    let mut nan = q;
    nan[2] = f64::NAN;
    assert!(matches!(
        seeded.seed(&nan, &v),
        Err(EstimatorError::NonFiniteInitial {
            key: "pose",
            index: 2,
            ..
        })
    ));
    // reset() forgets the seed: the first step after it has no difference.
    seeded.reset();
    let (_, v0) = seeded.step(&legs_of(&g, &home())).unwrap();
    assert_eq!(v0, Vector6::zeros());
}

#[test]
fn least_squares_steps_and_restarts_do_not_allocate() {
    let g = Geometry::paper();
    let q_star = singular_pose(&g);
    let guess = q_star + Vector6::new(1e-3, -1e-3, 1e-3, 0.01, -0.01, 0.01);
    let (l, _) = beyond_the_fold(&g, &q_star, 1e-6);
    let config = EstimatorConfig {
        accept_residual: 1e-5,
        ..EstimatorConfig::new(DT, guess)
    };
    let mut est = StateEstimator::new(g.clone(), config).unwrap();
    let good = legs_of(&g, &wave(0.3));
    let before = ALLOCS.with(|c| c.get());
    for _ in 0..20 {
        est.step(&l).unwrap();
        est.restart(&good, &home(), &Vector6::zeros()).unwrap();
        est.restart(&l, &guess, &Vector6::zeros()).unwrap();
        est.seed(&guess, &Vector6::zeros()).unwrap();
    }
    assert_eq!(ALLOCS.with(|c| c.get()) - before, 0);
}
