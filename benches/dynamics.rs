//! Criterion benchmarks of the SPEC §2 rigid-body plant and its RK4 integrator.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use stewart_dynamics::{
    DisturbanceSchedule, DisturbanceSpec, Plant, RigidBodyParams, Rk4, StewartPlatform,
    WrenchComponent,
};
use stewart_kinematics::Geometry;

fn dynamics(c: &mut Criterion) {
    // The paper's `rotational` scenario: three torque pulses.
    let disturbance = DisturbanceSchedule::new(
        [
            WrenchComponent::Mx,
            WrenchComponent::My,
            WrenchComponent::Mz,
        ]
        .map(|c| DisturbanceSpec::pulse(c, 2.0, 8.0, 0.05))
        .to_vec(),
    )
    .unwrap();
    let plant = StewartPlatform::new(
        Geometry::paper(),
        RigidBodyParams::paper(),
        100.0,
        disturbance,
    )
    .unwrap();
    let state = [
        0.03, -0.02, 0.28, 0.3, -0.2, 0.4, 0.1, -0.05, 0.02, 0.5, -0.3, 0.2,
    ];
    let tau = [3.0, 4.0, 2.0, 5.0, 1.0, 3.0];
    let mut group = c.benchmark_group("dynamics");
    let mut out = [0.0; 12];
    group.bench_function("derivative", |b| {
        b.iter(|| {
            plant
                .derivative(black_box(3.0), black_box(&state), black_box(&tau), &mut out)
                .unwrap();
            out
        })
    });
    let mut rk4 = Rk4::new(12, 1).unwrap();
    group.bench_function("rk4_step", |b| {
        b.iter(|| {
            let mut s = state;
            rk4.step(&plant, black_box(3.0), 1e-3, &mut s, black_box(&tau))
                .unwrap();
            s
        })
    });
    group.finish();
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
