//! End stops of SPEC §13 `[plant.stroke]`: a failing stop ends the run at the right step, a
//! spring stop's force is the spring law of the leg length and its rate (computed here from
//! an independent inverse kinematics and finite differences), it enters through Jᵀ like any
//! leg force, it creates no energy, and a step does not allocate.

use nalgebra::{Matrix3, Vector3, Vector6};
use proptest::prelude::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use stewart_dynamics::{
    ActuatedPlatform, Actuator, DisturbanceSchedule, DynamicsError, EndStop, LegFriction, Plant,
    RigidBodyParams, Rk4, STATE_DIM, StewartPlatform, Stroke, holding_forces,
};
use stewart_kinematics::strategies::{NEUTRAL, pose_and_velocity};
use stewart_kinematics::{Geometry, euler_rate_map};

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

fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}

/// R = Rz(ψ) Ry(θ) Rx(φ), written out here.
fn rot(phi: f64, theta: f64, psi: f64) -> Matrix3<f64> {
    let (sa, ca) = phi.sin_cos();
    let (sb, cb) = theta.sin_cos();
    let (sc, cc) = psi.sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca);
    let ry = Matrix3::new(cb, 0.0, sb, 0.0, 1.0, 0.0, -sb, 0.0, cb);
    let rz = Matrix3::new(cc, -sc, 0.0, sc, cc, 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

/// ‖p + R bᵢ − aᵢ‖ from the anchors, without the library's inverse kinematics.
fn lengths(g: &Geometry, q: &Vector6<f64>) -> [f64; 6] {
    let r = rot(q[3], q[4], q[5]);
    let p = Vector3::new(q[0], q[1], q[2]);
    std::array::from_fn(|i| (p + r * g.platform_anchors()[i] - g.base_anchors()[i]).norm())
}

/// l̇ by central differences of the lengths along q̇.
fn rates_fd(g: &Geometry, q: &Vector6<f64>, qd: &Vector6<f64>) -> [f64; 6] {
    let h = 1e-6;
    let (up, down) = (lengths(g, &(q + qd * h)), lengths(g, &(q - qd * h)));
    std::array::from_fn(|i| (up[i] - down[i]) / (2.0 * h))
}

/// The SPEC §13 spring law, written out.
fn spring_law(l: f64, rate: f64, min: f64, max: f64, k: f64, c: f64) -> f64 {
    if l > max {
        -k * (l - max) - c * rate
    } else if l < min {
        -k * (l - min) - c * rate
    } else {
        0.0
    }
}

fn body(params: RigidBodyParams) -> StewartPlatform {
    StewartPlatform::new(
        Geometry::paper(),
        params,
        f64::INFINITY,
        DisturbanceSchedule::none(),
    )
    .unwrap()
}

fn plant(params: RigidBodyParams, stroke: Option<Stroke>) -> ActuatedPlatform {
    let p = ActuatedPlatform::new(body(params), Actuator::Ideal, LegFriction::none()).unwrap();
    match stroke {
        Some(s) => p.with_stroke(s),
        None => p,
    }
}

fn spring(min: f64, max: f64, k: f64, c: f64) -> Stroke {
    Stroke::new(
        min,
        max,
        EndStop::Spring {
            stiffness: k,
            damping: c,
        },
    )
    .unwrap()
}

fn state_of(q: &Vector6<f64>, qd: &Vector6<f64>) -> [f64; STATE_DIM] {
    let mut s = [0.0; STATE_DIM];
    s[..6].copy_from_slice(q.as_slice());
    s[6..].copy_from_slice(qd.as_slice());
    s
}

/// Driven out of its window, a failing stop errors at the first step whose state has a leg
/// outside [min, max] by the independent lengths, naming that leg and its length (with its
/// offset), and not before; both ends, with and without offsets.
#[test]
fn a_failing_stop_ends_the_run_at_the_right_step() {
    let g = Geometry::paper();
    let hold = holding_forces(&StewartPlatform::paper(), &Vector6::from(NEUTRAL)).unwrap();
    let offsets = [0.0, 0.002, -0.001, 0.0, 0.003, 0.0];
    // Extend (legs 2 and 5 most) to reach max; let go to fall to min.
    let pushes = [
        [5.0, 30.0, 5.0, 5.0, 20.0, 5.0],
        [-20.0, -25.0, -18.0, -20.0, -20.0, -22.0],
    ];
    for (offsets, push) in [
        ([0.0; 6], pushes[0]),
        (offsets, pushes[0]),
        (offsets, pushes[1]),
    ] {
        let stroke = Stroke::new(0.22, 0.34, EndStop::Fail)
            .unwrap()
            .with_leg_offsets(offsets)
            .unwrap();
        let plant = plant(RigidBodyParams::paper(), Some(stroke));
        let u = Vector6::from_fn(|i, _| hold[i] + push[i]);
        let mut state = state_of(&Vector6::from(NEUTRAL), &Vector6::zeros());
        let mut rk4 = Rk4::new(STATE_DIM, 1).unwrap();
        let dt = 1e-3;
        let mut stopped = None;
        for k in 0..2000 {
            let t = k as f64 * dt;
            let q = Vector6::from_column_slice(&state[..6]);
            let l = lengths(&g, &q);
            let outside = (0..6).find(|&i| {
                let li = l[i] + offsets[i];
                !(0.22..=0.34).contains(&li)
            });
            match (plant.check_end_stops(t, &state), outside) {
                (Ok(()), None) => {}
                (
                    Err(DynamicsError::EndStop {
                        leg,
                        length,
                        limit,
                        t: te,
                    }),
                    Some(i),
                ) => {
                    assert_eq!(leg, i + 1, "step {k}");
                    assert!((length - (l[i] + offsets[i])).abs() < 1e-15);
                    assert_eq!(limit, if length > 0.34 { 0.34 } else { 0.22 });
                    assert_eq!(te, t);
                    stopped = Some((k, leg, length));
                    break;
                }
                (got, expected) => panic!("step {k}: {got:?}, expected leg {expected:?}"),
            }
            rk4.step(&plant, t, dt, &mut state, u.as_slice()).unwrap();
        }
        let (k, leg, length) = stopped.expect("the legs reach a stop");
        assert!(k > 10, "stopped at step {k}");
        let e = plant.check_end_stops(k as f64 * dt, &state).unwrap_err();
        let text = e.to_string();
        let t_shown = format!("{}", (k as f64 * dt * 1e9).round() / 1e9);
        assert!(
            text.starts_with(&format!("end stop: leg {leg} at "))
                && text.ends_with(&format!(", t = {t_shown} s")),
            "{text}"
        );
        assert!(!(0.22..=0.34).contains(&length));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The reported stop forces are the spring law of the independent lengths and of the
    /// finite-difference rates, in a window [0.25, 0.31] m that the drawn poses cross on both
    /// sides; with offsets.
    #[test]
    fn stop_forces_are_the_spring_law((q, qd) in pose_and_velocity(),
                                      k in 1e3..1e6f64, c in 0.0..200.0f64,
                                      offsets in proptest::array::uniform6(-0.005..0.005f64)) {
        let (min, max) = (0.25, 0.31);
        let g = Geometry::paper();
        let stroke = spring(min, max, k, c).with_leg_offsets(offsets).unwrap();
        let plant = plant(RigidBodyParams::paper(), Some(stroke));
        let state = state_of(&q, &qd);
        let mut f = [0.0; 6];
        plant.stop_forces(&state, &mut f).unwrap();
        let l = lengths(&g, &q);
        let rates = rates_fd(&g, &q, &qd);
        for i in 0..6 {
            let li = l[i] + offsets[i];
            // A leg within rounding of a limit may be classified either way.
            prop_assume!((li - max).abs() > 1e-12 && (li - min).abs() > 1e-12);
            let expected = spring_law(li, rates[i], min, max, k, c);
            // The spring term is exact to rounding; the rate is a finite difference (≈1e-9 m/s).
            let tol = 1e-12 * k * li + c * 1e-8;
            prop_assert!((f[i] - expected).abs() <= tol,
                "leg {}: {} vs {} (l = {}, l̇ = {})", i + 1, f[i], expected, li, rates[i]);
        }
    }

    /// The stop forces enter the dynamics as leg forces: the plant with a spring stop has the
    /// derivative of the plain body commanded u + F_stop.
    #[test]
    fn stop_forces_enter_like_actuator_forces((q, qd) in pose_and_velocity(),
                                              u in proptest::array::uniform6(-50.0..50.0f64)) {
        let stopped = plant(RigidBodyParams::paper(), Some(spring(0.25, 0.31, 1e5, 30.0)));
        let state = state_of(&q, &qd);
        let mut f = [0.0; 6];
        stopped.stop_forces(&state, &mut f).unwrap();
        let (mut d1, mut d0) = ([0.0; STATE_DIM], [0.0; STATE_DIM]);
        stopped.derivative(0.0, &state, &u, &mut d1).unwrap();
        let sum: [f64; 6] = std::array::from_fn(|i| u[i] + f[i]);
        body(RigidBodyParams::paper()).derivative(0.0, &state, &sum, &mut d0).unwrap();
        prop_assert_eq!(d1, d0);
    }
}

/// Total energy: kinetic ½m|ṗ|² + ½ωᵀ I_A ω, gravity m g z, and the stops' springs
/// ½k(l − limit)² of the legs beyond their window.
fn energy(params: &RigidBodyParams, s: &[f64], min: f64, max: f64, k: f64) -> f64 {
    let eta = Vector3::new(s[3], s[4], s[5]);
    let r = rot(s[3], s[4], s[5]);
    let inertia = r * Matrix3::from_diagonal(&params.inertia) * r.transpose();
    let omega = euler_rate_map(&eta) * Vector3::new(s[9], s[10], s[11]);
    let v = Vector3::new(s[6], s[7], s[8]);
    let kinetic = 0.5 * params.mass * v.norm_squared() + 0.5 * omega.dot(&(inertia * omega));
    let q = Vector6::from_column_slice(&s[..6]);
    let springs: f64 = lengths(&Geometry::paper(), &q)
        .iter()
        .map(|&l| {
            let pen = if l > max {
                l - max
            } else if l < min {
                l - min
            } else {
                0.0
            };
            0.5 * k * pen * pen
        })
        .sum();
    kinetic + params.mass * params.gravity * s[2] + springs
}

/// What a passive bounce did: starting energy, largest |E − E₀|, final energy, largest rise
/// of E over one step, and the steps in contact with a stop.
struct Bounce {
    e0: f64,
    drift: f64,
    end: f64,
    rise: f64,
    contact: usize,
}

/// A passive platform (no actuator force) thrown from the neutral pose at its stops
/// [0.24, 0.33] m (k = 2e4 N/m, damping c) under gravity for 1 s.
fn bounce(c: f64, dt: f64) -> Bounce {
    let params = RigidBodyParams::paper();
    let (min, max, k) = (0.24, 0.33, 2e4);
    let qd0 = Vector6::new(0.3, -0.2, -0.8, 1.0, -0.8, 1.2);
    let plant = plant(params, Some(spring(min, max, k, c)));
    let mut state = state_of(&Vector6::from(NEUTRAL), &qd0);
    let mut rk4 = Rk4::new(STATE_DIM, 1).unwrap();
    let e0 = energy(&params, &state, min, max, k);
    let (mut e_prev, mut drift, mut rise, mut contact) = (e0, 0.0f64, f64::NEG_INFINITY, 0);
    let mut f = [0.0; 6];
    for step in 0..(1.0 / dt).round() as usize {
        rk4.step(&plant, step as f64 * dt, dt, &mut state, &[0.0; 6])
            .unwrap();
        plant.stop_forces(&state, &mut f).unwrap();
        if f.iter().any(|v| *v != 0.0) {
            contact += 1;
        }
        let e = energy(&params, &state, min, max, k);
        drift = drift.max((e - e0).abs());
        rise = rise.max(e - e_prev);
        e_prev = e;
    }
    Bounce {
        e0,
        drift,
        end: e_prev,
        rise,
        contact,
    }
}

/// The kinetic energy the bounce starts with, J.
fn kinetic0(b: &Bounce) -> f64 {
    b.e0 - RigidBodyParams::paper().mass * 9.81 * NEUTRAL[2]
}

/// Without damping the stops conserve the total energy to the integrator's error, which
/// falls with the step (RK4 is second order at the stops' kinks in the force).
#[test]
fn an_undamped_stop_conserves_energy() {
    let l0 = lengths(&Geometry::paper(), &Vector6::from(NEUTRAL));
    assert!(l0.iter().all(|l| (0.24..=0.33).contains(l)), "{l0:?}");
    let coarse = bounce(0.0, 2e-5);
    let fine = bounce(0.0, 5e-6);
    assert!(
        fine.contact > 20_000,
        "the stops were hit in {} steps only",
        fine.contact
    );
    let ke = kinetic0(&fine);
    assert!(
        fine.drift < 2e-7 * ke,
        "energy drift {} J of {ke} J",
        fine.drift
    );
    assert!(
        fine.drift < coarse.drift / 4.0,
        "drift does not fall with the step: {} J at 2e-5 s, {} J at 5e-6 s",
        coarse.drift,
        fine.drift
    );
}

/// With damping the total energy never rises over a step (beyond rounding) and the bounce
/// loses a good part of its kinetic energy.
#[test]
fn a_damped_stop_only_dissipates() {
    let b = bounce(5.0, 1e-5);
    let ke = kinetic0(&b);
    assert!(
        b.contact > 10_000,
        "the stops were hit in {} steps only",
        b.contact
    );
    assert!(
        b.rise <= 1e-12 * b.e0,
        "energy rose by {} J over a step",
        b.rise
    );
    assert!(
        b.e0 - b.end > 0.3 * ke,
        "dissipated only {} J of {ke} J",
        b.e0 - b.end
    );
}

/// A spring stop never reached, and no stroke at all, give the same trajectory bit for bit.
#[test]
fn a_stop_not_reached_changes_nothing() {
    let hold = holding_forces(&StewartPlatform::paper(), &Vector6::from(NEUTRAL)).unwrap();
    let free = plant(RigidBodyParams::paper(), None);
    let stops = [
        spring(0.15, 0.45, 1e5, 10.0),
        Stroke::new(0.15, 0.45, EndStop::Fail).unwrap(),
    ];
    for stroke in stops {
        let limited = plant(RigidBodyParams::paper(), Some(stroke));
        let mut a = state_of(&Vector6::from(NEUTRAL), &Vector6::zeros());
        let mut b = a;
        let (mut ra, mut rb) = (Rk4::new(12, 1).unwrap(), Rk4::new(12, 1).unwrap());
        for k in 0..150 {
            let t = k as f64 * 1e-3;
            let u = Vector6::from_fn(|i, _| hold[i] + 2.0 * (7.0 * t + i as f64).sin());
            ra.step(&free, t, 1e-3, &mut a, u.as_slice()).unwrap();
            rb.step(&limited, t, 1e-3, &mut b, u.as_slice()).unwrap();
            assert_eq!(a, b, "step {k}");
            assert!(limited.check_end_stops(t, &b).is_ok());
        }
    }
    assert!(free.stroke().is_none());
    let mut f = [1.0; 6];
    let mut low = Vector6::from(NEUTRAL);
    low[2] = 0.05;
    free.stop_forces(&state_of(&low, &Vector6::zeros()), &mut f)
        .unwrap();
    assert_eq!(f, [0.0; 6]);
}

/// The derivative with a spring stop in contact, the stop forces and the end-stop check do
/// not allocate.
#[test]
fn stops_do_not_allocate() {
    let mut q = Vector6::from(NEUTRAL);
    q[2] = 0.18;
    let state = state_of(&q, &Vector6::new(0.1, 0.0, -0.3, 0.2, 0.1, 0.0));
    let spring_plant = plant(
        RigidBodyParams::paper(),
        Some(spring(0.24, 0.33, 1e5, 10.0)),
    );
    let fail_plant = plant(
        RigidBodyParams::paper(),
        Some(Stroke::new(0.24, 0.33, EndStop::Fail).unwrap()),
    );
    let mut d = [0.0; STATE_DIM];
    let mut f = [0.0; 6];
    let mut s = state;
    let mut rk4 = Rk4::new(STATE_DIM, 2).unwrap();
    let before = allocations();
    for k in 0..100 {
        spring_plant
            .derivative(0.0, &state, &[1.0; 6], &mut d)
            .unwrap();
        spring_plant.stop_forces(&state, &mut f).unwrap();
        rk4.step(&spring_plant, k as f64 * 1e-4, 1e-4, &mut s, &[0.0; 6])
            .unwrap();
        assert!(fail_plant.check_end_stops(0.0, &state).is_err());
    }
    assert_eq!(allocations() - before, 0);
    assert!(f.iter().any(|v| *v != 0.0), "the stop was in contact");
}
