//! Criterion benchmarks of the SPEC §2 kinematics.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use stewart_kinematics::{FkOptions, Geometry, Vector6};

fn kinematics(c: &mut Criterion) {
    let geometry = Geometry::paper();
    let q = Vector6::new(0.03, -0.02, 0.28, 0.3, -0.2, 0.4);
    let mut group = c.benchmark_group("kinematics");
    group.bench_function("ik_jacobian", |b| {
        b.iter(|| geometry.legs_and_jacobian(black_box(&q)).unwrap())
    });
    let lengths = geometry.leg_lengths(&q).unwrap();
    let guess = Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0);
    let opts = FkOptions::default();
    group.bench_function("fk", |b| {
        b.iter(|| {
            geometry
                .forward(black_box(&lengths), black_box(&guess), &opts)
                .unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
