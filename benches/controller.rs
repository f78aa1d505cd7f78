//! Criterion benchmarks of one sliding mode controller step (SPEC §3).

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector6;
use std::hint::black_box;
use stewart_dynamics::StewartPlatform;
use stewart_fuzzy::paper;
use stewart_smc::{
    ControlCommand, Controller, FixedGains, FuzzyGains, FuzzyScaling, GainScheduler, NominalModel,
    PlatformState, ReachingLaw, Reference, SlidingMode,
};

fn controller(scheduler: Box<dyn GainScheduler>) -> SlidingMode {
    SlidingMode::new(
        NominalModel::new(StewartPlatform::paper()),
        ReachingLaw::Linear,
        scheduler,
        100.0,
    )
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let state = PlatformState {
        q: Vector6::new(0.01, 0.05, 0.26, 0.1, -0.05, 0.2),
        qd: Vector6::new(0.05, -0.02, 0.03, 0.2, 0.1, -0.1),
    };
    // Errors inside the fuzzy ranges, so 2×2 rules fire in every channel.
    let reference = Reference {
        q: state.q + Vector6::new(0.01, -0.02, 0.015, 0.03, -0.04, 0.05),
        qd: state.qd + Vector6::new(0.03, 0.02, -0.04, 0.1, 0.2, -0.15),
        qdd: Vector6::new(0.1, -0.1, 0.1, 0.2, 0.2, 0.2),
    };
    let mut out = ControlCommand::default();
    let mut fixed = controller(Box::new(FixedGains::paper()));
    c.bench_function("controller/fixed_step", |b| {
        b.iter(|| {
            fixed
                .step(0.0, black_box(&state), black_box(&reference), &mut out)
                .unwrap();
            black_box(&out);
        })
    });
    let alpha = paper::alpha_system(paper::ALPHA_RANGE, &paper::ALPHA_TABLE).unwrap();
    let gamma = paper::gamma_system(paper::GAMMA_RANGE, &paper::GAMMA_TABLE).unwrap();
    let fuzzy = FuzzyGains::new(
        FixedGains::paper(),
        Some(alpha),
        Some(gamma),
        FuzzyScaling::default(),
    )
    .unwrap();
    let mut alpha_gamma = controller(Box::new(fuzzy));
    c.bench_function("controller/alpha_gamma_step", |b| {
        b.iter(|| {
            alpha_gamma
                .step(0.0, black_box(&state), black_box(&reference), &mut out)
                .unwrap();
            black_box(&out);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
