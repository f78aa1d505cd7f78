//! Metrics and figure benchmarks: the online metrics accumulator over a 10-s run and the
//! figure families of one scenario with four 10-s runs (10 000 rows each), as `stewart
//! paper` draws them.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use stewart::figures::closed_loop::plot_scenario;
use stewart::sim::metrics::{CostWeights, MetricScales, MetricsAccumulator};
use stewart::sim::trajectory::{Row, Trajectory};

/// A paper-like 10-s run at 1 ms: decaying transient, ripple, saturated start; α and Γ
/// vary only when `fuzzy`.
fn run(seed: f64, fuzzy: bool) -> Trajectory {
    let rows = (0..10_000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let mut r = Row {
                t,
                ..Row::default()
            };
            for i in 0..6 {
                let ph = seed + i as f64;
                r.e[i] = 0.05 * (-3.0 * t).exp() * (8.0 * t + ph).cos() + 1e-4 * (40.0 * t).sin();
                r.ed[i] = -0.4 * (-3.0 * t).exp() * (8.0 * t + ph).sin();
                r.diagnostics[6 + i] = if fuzzy {
                    5.0 + 3.0 * (t + ph).sin()
                } else {
                    5.0
                };
                r.diagnostics[12 + i] = if fuzzy {
                    50.0 + 30.0 * (t + ph).cos()
                } else {
                    50.0
                };
                r.tau_cmd[i] = 160.0 * (-4.0 * t).exp() * (12.0 * t + ph).sin();
                r.tau[i] = r.tau_cmd[i].clamp(-100.0, 100.0);
                r.legs[i] = 0.3 + 0.02 * (0.5 * std::f64::consts::PI * t + ph).sin();
            }
            r
        })
        .collect();
    Trajectory {
        columns: stewart_sim::trajectory::LogColumns::sliding_mode(),
        rows,
    }
}

fn metrics(c: &mut Criterion) {
    let traj = run(0.0, true);
    c.bench_function("metrics/accumulate_10s_run", |b| {
        b.iter(|| {
            let mut acc =
                MetricsAccumulator::new(1e-3, 1.0, MetricScales::default(), CostWeights::default())
                    .expect("valid parameters");
            for row in &traj.rows {
                acc.push(black_box(row));
            }
            black_box(acc.finish())
        })
    });
}

fn figures(c: &mut Criterion) {
    let runs: Vec<Trajectory> = (0..4).map(|k| run(0.3 * k as f64, k > 0)).collect();
    let named: Vec<(&str, &Trajectory)> = ["SMC", "Gamma", "alpha", "alphaGamma"]
        .into_iter()
        .zip(runs.iter())
        .collect();
    let dir = std::env::temp_dir().join("stewart-bench-plots");
    let mut group = c.benchmark_group("plots");
    group.sample_size(10);
    group.bench_function("scenario_4_runs_10s", |b| {
        b.iter(|| plot_scenario(&dir, "rotational", black_box(&named)).expect("figures"))
    });
    group.finish();
}

criterion_group!(benches, metrics, figures);
criterion_main!(benches);
