//! The SPEC §9 sensor models: quantisation, offsets, noise statistics, seeding, bad parameters,
//! and that reading does not allocate.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use stewart_dynamics::{LegEncoders, NoisyState, SENSOR_TYPES, Sensor, SensorError, SensorParams};

/// Counts the allocations of the current thread only, so tests running in parallel do not
/// disturb each other's counts.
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

/// Leg lengths spread irregularly over a platform's stroke (no two on the same grid offset).
fn legs_sample(k: usize) -> [f64; 6] {
    std::array::from_fn(|i| 0.2 + 0.3 * (((k * 6 + i) as f64) * 0.618_033_988_749_894_9).fract())
}

/// Sample mean and unbiased variance.
fn mean_var(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var)
}

/// Asserts that `xs` looks like N(mean, std²): the sample mean within 4σ/√n, and
/// (n−1)s²/σ² within 5 standard deviations of its χ²(n−1) mean (normal approximation).
fn assert_normal(xs: &[f64], mean: f64, std: f64, what: &str) {
    let n = xs.len() as f64;
    let (m, v) = mean_var(xs);
    assert!(
        (m - mean).abs() <= 4.0 * std / n.sqrt(),
        "{what}: mean {m:e}, expected {mean:e} ± {:e}",
        4.0 * std / n.sqrt()
    );
    let chi2 = (n - 1.0) * v / (std * std);
    let dof = n - 1.0;
    assert!(
        (chi2 - dof).abs() <= 5.0 * (2.0 * dof).sqrt(),
        "{what}: std {:e}, expected {std:e} (chi-square {chi2} for {dof} dof)",
        v.sqrt()
    );
}

#[test]
fn noise_free_encoders_quantise_to_the_nearest_grid_point() {
    for res in [1e-6, 2.5e-5, 1e-3] {
        let mut enc = LegEncoders::new(res, 0.0, [0.0; 6], 7).unwrap();
        let mut out = [0.0; 6];
        for k in 0..2000 {
            let l = legs_sample(k);
            enc.read(&l, &mut out);
            for i in 0..6 {
                assert_eq!(out[i], res * (l[i] / res).round(), "res {res}, leg {i}");
                // Independently: a multiple of res, no farther than res/2 from l, and no
                // farther than either neighbouring grid point.
                let n = (out[i] / res).round();
                assert_eq!(n * res, out[i]);
                let d = (out[i] - l[i]).abs();
                assert!(d <= 0.5 * res * (1.0 + 1e-9), "{d} > res/2 = {}", res / 2.0);
                assert!(d <= ((n + 1.0) * res - l[i]).abs());
                assert!(d <= ((n - 1.0) * res - l[i]).abs());
            }
        }
    }
}

#[test]
fn encoders_without_resolution_or_noise_read_exact_lengths_plus_offsets() {
    let mut exact = LegEncoders::new(0.0, 0.0, [0.0; 6], 1).unwrap();
    let offsets = [1e-3, -2e-3, 0.0, 5e-4, -7.5e-4, 3e-3];
    let mut shifted = LegEncoders::new(0.0, 0.0, offsets, 1).unwrap();
    let mut quantised = LegEncoders::new(1e-6, 0.0, offsets, 1).unwrap();
    let (mut a, mut b, mut c) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    for k in 0..500 {
        let l = legs_sample(k);
        exact.read(&l, &mut a);
        shifted.read(&l, &mut b);
        quantised.read(&l, &mut c);
        assert_eq!(a, l);
        for i in 0..6 {
            assert_eq!(b[i], l[i] + offsets[i]);
            assert_eq!(c[i], 1e-6 * ((l[i] + offsets[i]) / 1e-6).round());
        }
    }
}

#[test]
fn noisy_encoders_have_the_configured_mean_and_standard_deviation() {
    let sigma = 0.5e-6;
    let offsets = [0.0, 2e-6, -1e-6, 0.0, 3e-5, -4e-6];
    let mut enc = LegEncoders::new(0.0, sigma, offsets, 20_251_215).unwrap();
    let n = 20_000;
    let mut err: [Vec<f64>; 6] = std::array::from_fn(|_| Vec::with_capacity(n));
    let mut out = [0.0; 6];
    for k in 0..n {
        let l = legs_sample(k);
        enc.read(&l, &mut out);
        for i in 0..6 {
            err[i].push(out[i] - l[i]);
        }
    }
    for i in 0..6 {
        assert_normal(&err[i], offsets[i], sigma, &format!("leg {i}"));
    }
    // The legs' noises are independent: sample correlations within 4/√n of zero.
    for i in 0..5 {
        let (mi, vi) = mean_var(&err[i]);
        let (mj, vj) = mean_var(&err[i + 1]);
        let cov = err[i]
            .iter()
            .zip(&err[i + 1])
            .map(|(a, b)| (a - mi) * (b - mj))
            .sum::<f64>()
            / (n as f64 - 1.0);
        let rho = cov / (vi * vj).sqrt();
        assert!(
            rho.abs() <= 4.0 / (n as f64).sqrt(),
            "legs {i}, {}: ρ = {rho}",
            i + 1
        );
    }
}

#[test]
fn quantised_noisy_encoders_stay_on_the_grid() {
    let res = 1e-6;
    let mut enc = LegEncoders::new(res, 0.5e-6, [0.0; 6], 3).unwrap();
    let mut out = [0.0; 6];
    let mut moved = 0;
    for k in 0..2000 {
        let l = legs_sample(k);
        enc.read(&l, &mut out);
        for i in 0..6 {
            assert_eq!(out[i], res * (out[i] / res).round());
            // 0.5 µm noise plus half a step of rounding: 8σ + res/2 is never exceeded.
            assert!((out[i] - l[i]).abs() <= 8.0 * 0.5e-6 + 0.5 * res);
            if out[i] != res * (l[i] / res).round() {
                moved += 1;
            }
        }
    }
    assert!(moved > 1000, "noise changed only {moved} of 12000 readings");
}

#[test]
fn same_seed_same_stream_other_seed_other_stream() {
    let read_all = |seed: u64| {
        let mut enc = LegEncoders::new(0.0, 1e-6, [0.0; 6], seed).unwrap();
        let mut noisy = NoisyState::new([1e-5; 6], [1e-3; 6], seed).unwrap();
        let mut rows = Vec::new();
        let (mut l, mut q, mut qd) = ([0.0; 6], [0.0; 6], [0.0; 6]);
        for k in 0..200 {
            enc.read(&legs_sample(k), &mut l);
            noisy.read(&legs_sample(k), &legs_sample(k + 1), &mut q, &mut qd);
            rows.push((l, q, qd));
        }
        rows
    };
    let a = read_all(42);
    assert_eq!(a, read_all(42));
    let b = read_all(43);
    for (ra, rb) in a.iter().zip(&b) {
        for i in 0..6 {
            assert_ne!(ra.0[i], rb.0[i]);
            assert_ne!(ra.1[i], rb.1[i]);
            assert_ne!(ra.2[i], rb.2[i]);
        }
    }
    // A clone continues the same stream.
    let mut enc = LegEncoders::new(0.0, 1e-6, [0.0; 6], 9).unwrap();
    let (mut x, mut y) = ([0.0; 6], [0.0; 6]);
    enc.read(&legs_sample(0), &mut x);
    let mut twin = enc.clone();
    enc.read(&legs_sample(1), &mut x);
    twin.read(&legs_sample(1), &mut y);
    assert_eq!(x, y);
}

#[test]
fn noisy_state_has_the_configured_statistics() {
    let q_std = [1e-5, 2e-5, 0.0, 1e-4, 5e-5, 2e-4];
    let qd_std = [1e-3, 0.0, 3e-3, 1e-2, 2e-2, 5e-3];
    let mut sensor = NoisyState::new(q_std, qd_std, 11).unwrap();
    let n = 20_000;
    let mut eq: [Vec<f64>; 6] = std::array::from_fn(|_| Vec::with_capacity(n));
    let mut eqd: [Vec<f64>; 6] = std::array::from_fn(|_| Vec::with_capacity(n));
    let (mut q_out, mut qd_out) = ([0.0; 6], [0.0; 6]);
    for k in 0..n {
        let q = legs_sample(k);
        let qd = legs_sample(k + 7);
        sensor.read(&q, &qd, &mut q_out, &mut qd_out);
        for i in 0..6 {
            eq[i].push(q_out[i] - q[i]);
            eqd[i].push(qd_out[i] - qd[i]);
        }
        assert_eq!(q_out[2], q[2], "a zero std leaves its component exact");
        assert_eq!(qd_out[1], qd[1]);
    }
    for i in 0..6 {
        if q_std[i] > 0.0 {
            assert_normal(&eq[i], 0.0, q_std[i], &format!("q[{i}]"));
        }
        if qd_std[i] > 0.0 {
            assert_normal(&eqd[i], 0.0, qd_std[i], &format!("qd[{i}]"));
        }
    }
}

#[test]
fn a_silent_component_does_not_shift_the_others_streams() {
    let mut with = NoisyState::new([1e-5; 6], [1e-3; 6], 5).unwrap();
    let mut q_std = [1e-5; 6];
    q_std[0] = 0.0;
    let mut without = NoisyState::new(q_std, [1e-3; 6], 5).unwrap();
    let (q, qd) = (legs_sample(0), legs_sample(1));
    let (mut a, mut ad, mut b, mut bd) = ([0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6]);
    for _ in 0..50 {
        with.read(&q, &qd, &mut a, &mut ad);
        without.read(&q, &qd, &mut b, &mut bd);
        assert_eq!(b[0], q[0]);
        assert_ne!(a[0], q[0]);
        assert_eq!(a[1..], b[1..]);
        assert_eq!(ad, bd);
    }
    let mut silent = NoisyState::new([0.0; 6], [0.0; 6], 5).unwrap();
    silent.read(&q, &qd, &mut a, &mut ad);
    assert_eq!((a, ad), (q, qd));
}

#[test]
fn bad_parameters_are_typed_errors_with_their_keys() {
    for res in [-1e-6, f64::NAN, f64::INFINITY] {
        let e = LegEncoders::new(res, 0.0, [0.0; 6], 0).unwrap_err();
        assert!(matches!(e, SensorError::InvalidResolution { .. }), "{e:?}");
        assert_eq!(e.key(), "sensor.resolution");
        assert!(e.to_string().starts_with("sensor.resolution"));
    }
    for std in [-1.0, f64::NAN, f64::NEG_INFINITY] {
        let e = LegEncoders::new(1e-6, std, [0.0; 6], 0).unwrap_err();
        assert_eq!(e.key(), "sensor.noise_std");
    }
    let mut offsets = [0.0; 6];
    offsets[4] = f64::NAN;
    let e = LegEncoders::new(1e-6, 0.0, offsets, 0).unwrap_err();
    assert!(matches!(e, SensorError::InvalidOffset { index: 4, .. }));
    assert_eq!(e.key(), "plant.leg_offsets");

    let mut bad = [0.0; 6];
    bad[3] = -1e-3;
    let e = NoisyState::new(bad, [0.0; 6], 0).unwrap_err();
    assert_eq!(
        e,
        SensorError::InvalidQNoiseStd {
            index: 3,
            value: -1e-3
        }
    );
    assert_eq!(e.key(), "sensor.q_noise_std");
    assert!(e.to_string().contains("sensor.q_noise_std[3]"));
    bad[3] = f64::INFINITY;
    let e = NoisyState::new([0.0; 6], bad, 0).unwrap_err();
    assert_eq!(e.key(), "sensor.qd_noise_std");

    let e = Sensor::new("kalman", &SensorParams::default(), 0).unwrap_err();
    assert_eq!(e.key(), "sensor.type");
    let msg = e.to_string();
    for kind in SENSOR_TYPES {
        assert!(msg.contains(kind), "{msg} does not list {kind}");
    }
    let params = SensorParams {
        resolution: -1.0,
        ..SensorParams::default()
    };
    assert_eq!(
        Sensor::new("leg_encoders", &params, 0).unwrap_err().key(),
        "sensor.resolution"
    );
    // The ideal sensor reads no parameter, so bad encoder values do not concern it.
    assert!(Sensor::new("ideal", &params, 0).unwrap().is_ideal());
}

#[test]
fn the_sensor_enum_builds_every_type_with_spec_defaults() {
    let params = SensorParams::default();
    assert_eq!(params.resolution, 1e-6);
    assert_eq!(params.noise_std, 0.0);
    for kind in SENSOR_TYPES {
        let sensor = Sensor::new(kind, &params, 1).unwrap();
        assert_eq!(sensor.kind(), kind);
        assert_eq!(sensor.measures_legs(), kind == "leg_encoders");
        assert_eq!(sensor.is_ideal(), kind == "ideal");
    }
    match Sensor::new("leg_encoders", &params, 1).unwrap() {
        Sensor::LegEncoders(enc) => {
            assert_eq!(enc.resolution(), 1e-6);
            assert_eq!(enc.noise_std(), 0.0);
            assert_eq!(enc.offsets(), &[0.0; 6]);
        }
        other => panic!("expected encoders, got {other:?}"),
    }
}

#[test]
fn reading_does_not_allocate() {
    let mut enc = LegEncoders::new(1e-6, 0.5e-6, [1e-6; 6], 1).unwrap();
    let mut noisy = NoisyState::new([1e-5; 6], [1e-3; 6], 1).unwrap();
    let (mut l, mut q, mut qd) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    let inputs: Vec<[f64; 6]> = (0..1000).map(legs_sample).collect();
    let before = allocations();
    for x in &inputs {
        enc.read(x, &mut l);
        noisy.read(x, x, &mut q, &mut qd);
    }
    assert_eq!(allocations() - before, 0);
    assert!(l.iter().chain(&q).chain(&qd).all(|v| v.is_finite()));
}
