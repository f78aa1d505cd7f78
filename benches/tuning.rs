//! Criterion benchmark of the tuning objective: one evaluation = a 10-s closed-loop
//! run of the paper's rotational scenario with candidate rule tables, built from its config
//! table as the tuner builds every candidate. Evaluations per second = 1 / time per iteration
//! (one core); a poll evaluates candidates on all cores.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use stewart_experiment::tune::{ScenarioChoice, TuneSetup};
use stewart_fuzzy::paper::{ALPHA_TABLE, GAMMA_TABLE};
use stewart_tuning::{RuleTables, System};

fn bench(c: &mut Criterion) {
    let setup = TuneSetup::paper().unwrap();
    let rotational = ScenarioChoice::Named("rotational".into());
    let mut group = c.benchmark_group("tuning");
    group.sample_size(10);
    for (system, tables, name) in [
        (
            System::Both,
            RuleTables {
                alpha: Some(ALPHA_TABLE),
                gamma: Some(GAMMA_TABLE),
            },
            "objective_10s_alpha_gamma",
        ),
        (
            System::Gamma,
            RuleTables {
                alpha: None,
                gamma: Some(GAMMA_TABLE),
            },
            "objective_10s_gamma",
        ),
    ] {
        let objective = setup.objective(system, &rotational).unwrap();
        let x = objective.encode_tables(&tables).unwrap();
        group.bench_function(name, |b| {
            b.iter(|| {
                let cost = objective.cost(black_box(&x));
                assert!(cost.is_finite());
                cost
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
