//! Criterion benchmark of a whole 10-s closed-loop run of the paper (SPEC §4), in process,
//! without writing the log: plant, reference, αΓ controller and metrics; and of a
//! hardware-like run (SPEC §9): leg encoders with the controller's FK estimator, first-order
//! actuators, leg friction and a one-step delay under the fixed SMC.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use stewart_config::config::RunConfig;
use stewart_experiment::experiment::Experiment;
use stewart_sim::metrics::MetricsAccumulator;
use stewart_sim::sim::{ControllerSide, PlantSide, run_loop};

/// One whole run of `cfg` into the metrics accumulator; returns its cost.
fn whole_run(cfg: &RunConfig) -> f64 {
    let mut plant = PlantSide::new(cfg).unwrap();
    let mut ctrl = ControllerSide::new(cfg).unwrap();
    let mut acc = MetricsAccumulator::for_run(cfg, plant.force_limit()).unwrap();
    let outcome = run_loop(&mut plant, &mut ctrl, |row| {
        acc.push(row);
        Ok(())
    });
    assert!(outcome.complete(), "{:?}", outcome.error);
    acc.cost()
}

/// configs/hardware.toml with the fixed SMC and without the payload and its model error:
/// encoders + estimator, 5 ms actuators, friction, delay 1.
fn realistic_config() -> RunConfig {
    let text = include_str!("../configs/hardware.toml");
    let mut out = String::new();
    let mut skip = false;
    for line in text.lines() {
        if line.starts_with('[') {
            skip = line == "[controller.nominal]" || line == "[controller.scheduler]";
            if line == "[controller.scheduler]" {
                out.push_str("[controller.scheduler]\ntype = \"fixed\"\n");
            }
        }
        if skip || line.starts_with("com_offset") {
            continue;
        }
        let line = if line.starts_with("mass = ") {
            "mass = 1.1324"
        } else {
            line
        };
        out.push_str(line);
        out.push('\n');
    }
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/configs");
    RunConfig::from_toml_str(&out, std::path::Path::new(dir)).unwrap()
}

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
        group.bench_function(name, |b| b.iter(|| black_box(whole_run(cfg))));
    }
    let realistic = realistic_config();
    assert_eq!(realistic.sensor.kind(), "leg_encoders");
    group.bench_function("realistic_10s", |b| {
        b.iter(|| black_box(whole_run(&realistic)))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
