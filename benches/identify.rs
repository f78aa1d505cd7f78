//! Criterion benchmarks of identification and calibration: `identify/100k` (a 100-s log at
//! 1 kHz, 10 inertial + 12 friction parameters, 600 000 equations) and `calibrate/1000`
//! (1000 poses, 42 parameters).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use stewart_identify::synthetic::{SyntheticSpec, excitation_log, synthetic_poses};
use stewart_identify::{IdentifyOptions, calibrate, identify};
use stewart_kinematics::Geometry;

fn benches(c: &mut Criterion) {
    let geometry = Geometry::paper();
    let logs = [excitation_log(100_000, &geometry).unwrap()];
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
