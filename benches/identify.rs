//! Criterion benchmarks of identification and calibration: `identify/100k` (a 100-s log at
//! 1 kHz, 10 inertial + 12 friction parameters, 600 000 equations) and `calibrate/1000`
//! (1000 poses, 42 parameters).

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector6;
use std::hint::black_box;
use stewart_dynamics::Payload;
use stewart_dynamics::regressor::{InertialParameters, legs_and_rates, wrench_regressor};
use stewart_identify::synthetic::{SyntheticSpec, synthetic_poses};
use stewart_identify::{IdentifyOptions, LogData, calibrate, identify};
use stewart_kinematics::Geometry;

/// A log of `n` samples along a smooth six-channel motion, with the leg forces that move a
/// payload body along it (inverse dynamics by the regressor) plus friction.
fn synthetic_log(n: usize, geometry: &Geometry) -> LogData {
    let payload = Payload {
        com_offset: nalgebra::Vector3::new(0.008, -0.005, 0.025),
        inertia: nalgebra::Matrix3::new(
            0.0062, 0.0003, -0.0002, 0.0003, 0.0071, 0.0004, -0.0002, 0.0004, 0.0093,
        ),
    };
    let pi = nalgebra::SVector::<f64, 10>::from(
        InertialParameters::from_body(1.8, &payload).to_vector(),
    );
    let dt = 1e-3;
    let amp = [0.03, 0.03, 0.02, 0.25, 0.25, 0.3];
    let freq = [0.31, 0.47, 0.53, 0.71, 0.83, 0.97];
    let mut log = LogData {
        name: "bench".into(),
        lines: Vec::with_capacity(n),
        t: Vec::with_capacity(n),
        q: Vec::with_capacity(n),
        qd: Vec::with_capacity(n),
        force: Vec::with_capacity(n),
        force_is_state: false,
        wrench: vec![Vector6::zeros(); n],
        true_legs: None,
    };
    for k in 0..n {
        let t = k as f64 * dt;
        let w = freq.map(|f| 2.0 * std::f64::consts::PI * f);
        let q =
            Vector6::from_fn(|c, _| amp[c] * (w[c] * t).sin() + if c == 2 { 0.25 } else { 0.0 });
        let qd = Vector6::from_fn(|c, _| amp[c] * w[c] * (w[c] * t).cos());
        let qdd = Vector6::from_fn(|c, _| -amp[c] * w[c] * w[c] * (w[c] * t).sin());
        let (legs, rates) = legs_and_rates(geometry, &q, &qd).unwrap();
        let wrench = wrench_regressor(&q, &qd, &qdd, 9.81) * pi;
        let mut f = legs.j1().transpose().lu().solve(&wrench).unwrap();
        f += rates.map(|r| 2.0 * r + 0.3 * (r / 1e-3).tanh());
        log.lines.push(k + 2);
        log.t.push(t);
        log.q.push(q);
        log.qd.push(qd);
        log.force.push(f);
    }
    log
}

fn benches(c: &mut Criterion) {
    let geometry = Geometry::paper();
    let logs = [synthetic_log(100_000, &geometry)];
    let options = IdentifyOptions {
        friction: true,
        typical_mass: 1.8,
        ..IdentifyOptions::default()
    };
    let mut group = c.benchmark_group("identify");
    group.sample_size(10);
    group.bench_function("100k", |b| {
        b.iter(|| identify(black_box(&logs), &geometry, &options).unwrap())
    });
    group.finish();
    let spec = SyntheticSpec {
        poses: 1000,
        ..SyntheticSpec::default()
    };
    let (poses, _) = synthetic_poses(&geometry, &spec).unwrap();
    let mut group = c.benchmark_group("calibrate");
    group.sample_size(10);
    group.bench_function("1000", |b| {
        b.iter(|| calibrate(black_box(&poses), &geometry, &[0.0; 6]).unwrap())
    });
    group.finish();
}

criterion_group!(identify_benches, benches);
criterion_main!(identify_benches);
