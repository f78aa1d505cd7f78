//! The Rust side of BENCHMARKS.md's `stewart.simulate` row: the paper's 10-s run in process,
//! built and run as `stewart.simulate` runs it (rows kept in memory), and with metrics only.
//!
//! `cargo run --release -p stewart-python --example inprocess_run [CONFIG]`

use std::path::PathBuf;
use std::time::Instant;
use stewart_config::config::RunConfig;
use stewart_sim::sim::{Run, run_in_memory, run_loop};

fn best_of(n: usize, mut f: impl FnMut()) -> f64 {
    (0..n)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("configs/paper.toml"));
    let cfg = RunConfig::load(&path).expect("a valid config");
    let kept = best_of(20, || {
        let run = Run::build(&cfg).expect("builds");
        let out = run_in_memory(
            run,
            Some(cfg.log.every),
            |_: &stewart_sim::trajectory::Row| Ok(()),
        );
        assert!(out.error.is_none());
    });
    let metrics_only = best_of(20, || {
        let Run {
            mut plant,
            mut controller,
            metrics: mut acc,
        } = Run::build(&cfg).expect("builds");
        let outcome = run_loop(&mut plant, &mut controller, |row| {
            acc.push(row);
            Ok(())
        });
        assert!(outcome.error.is_none());
        std::hint::black_box(acc.finish());
    });
    println!(
        "{}: rows kept {:.2} ms, metrics only {:.2} ms (best of 20)",
        path.display(),
        kept * 1e3,
        metrics_only * 1e3
    );
}
