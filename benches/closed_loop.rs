//! Criterion benchmark of a whole 10-s closed-loop run of the paper (SPEC §4), in process,
//! without writing the log: plant, reference, αΓ controller and metrics.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use stewart_runtime::experiment::Experiment;
use stewart_runtime::sim::{ControllerSide, PlantSide, run_loop};

fn bench(c: &mut Criterion) {
    let exp = Experiment::paper();
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(20);
    for (scenario, controller, name) in [
        ("rotational", "alphaGamma", "paper_10s_alpha_gamma"),
        ("rotational", "SMC", "paper_10s_fixed"),
    ] {
        let run = exp
            .runs
            .iter()
            .find(|r| r.scenario == scenario && r.controller == controller)
            .unwrap();
        let cfg = &run.config;
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut plant = PlantSide::new(cfg).unwrap();
                let mut ctrl = ControllerSide::new(cfg).unwrap();
                let mut acc = cfg.metrics_accumulator(plant.force_limit()).unwrap();
                let outcome = run_loop(&mut plant, &mut ctrl, |row| {
                    acc.push(row);
                    Ok(())
                });
                assert!(outcome.complete());
                black_box(acc.cost())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
