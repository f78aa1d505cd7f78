//! Criterion benchmarks of the SPEC §9 sensing: the leg encoders and the controller's state estimator.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use stewart_dynamics::LegEncoders;
use stewart_kinematics::{EstimatorConfig, Geometry, StateEstimator, Vector6};

const DT: f64 = 1e-3;
const SAMPLES: usize = 1000;

/// One period (1 s at 1 kHz) of a slow six-axis motion, so the sequence wraps around smoothly.
fn slow_motion() -> Vec<Vector6<f64>> {
    (0..SAMPLES)
        .map(|k| {
            let w = 2.0 * std::f64::consts::PI * k as f64 / SAMPLES as f64;
            Vector6::new(
                0.01 * w.sin(),
                -0.01 * w.cos(),
                0.25 + 0.005 * (2.0 * w).sin(),
                0.05 * w.sin(),
                -0.04 * (2.0 * w).cos(),
                0.06 * w.cos(),
            )
        })
        .collect()
}

fn estimator(c: &mut Criterion) {
    let geometry = Geometry::paper();
    let poses = slow_motion();
    let legs: Vec<[f64; 6]> = poses
        .iter()
        .map(|q| geometry.leg_lengths(q).unwrap().into())
        .collect();
    let mut encoders = LegEncoders::new(1e-6, 0.5e-6, [0.0; 6], 1).unwrap();
    let measured: Vec<[f64; 6]> = legs
        .iter()
        .map(|l| {
            let mut out = [0.0; 6];
            encoders.read(l, &mut out);
            out
        })
        .collect();
    let mut group = c.benchmark_group("estimator");
    let config = EstimatorConfig::new(DT, poses[0]);
    let mut est = StateEstimator::new(geometry, config).unwrap();
    let mut k = 0;
    group.bench_function("step", |b| {
        b.iter(|| {
            let r = est.step(black_box(&measured[k])).unwrap();
            k = (k + 1) % SAMPLES;
            r
        })
    });
    let mut out = [0.0; 6];
    let mut k = 0;
    group.bench_function("encoders_read", |b| {
        b.iter(|| {
            encoders.read(black_box(&legs[k]), &mut out);
            k = (k + 1) % SAMPLES;
            black_box(out[0])
        })
    });
    group.finish();
}

criterion_group!(benches, estimator);
criterion_main!(benches);
