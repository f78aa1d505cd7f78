//! Pinned runs of both optimisers: for a set of problems, options and seeds, every field of
//! the result but the wall time, and the sequence of objective calls. The expected lines were
//! recorded from the optimisers' own loops before the loop moved into the executor, so any
//! change of random draws, evaluation order, batching, budgets or stop reasons shows here.

use std::sync::Mutex;

use stewart_tuning::{
    IterationRecord, PatternSearch, PatternSearchOptions, Polling, SearchResult,
    SimulatedAnnealing, SimulatedAnnealingOptions,
};

/// FNV-1a over 64-bit words.
struct Digest(u64);

impl Digest {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }

    fn point(&mut self, x: &[i64]) {
        self.word(x.len() as u64);
        for &v in x {
            self.word(v as u64);
        }
    }
}

fn history_digest(history: &[IterationRecord]) -> u64 {
    let mut d = Digest::new();
    for r in history {
        d.word(r.iteration as u64);
        d.word(r.evaluations as u64);
        d.word(r.best_cost.to_bits());
        d.word(r.mesh_size.to_bits());
        d.point(&r.best_x);
    }
    d.0
}

/// One line per run: the result (without `elapsed`), the history and the objective calls.
fn line(name: &str, r: &SearchResult, calls: &[Vec<i64>], observed: &[IterationRecord]) -> String {
    assert_eq!(
        observed,
        r.history.as_slice(),
        "{name}: observer saw the history"
    );
    let mut d = Digest::new();
    for c in calls {
        d.point(c);
    }
    format!(
        "{name}: x={:?} f={:#018x} evals={} iters={} stop={:?} rows={} hist={:016x} calls={:016x}",
        r.best_x,
        r.best_cost.to_bits(),
        r.evaluations,
        r.iterations,
        r.stop_reason,
        r.history.len(),
        history_digest(&r.history),
        d.0,
    )
}

fn quadratic(x: &[i64]) -> f64 {
    let centre = [4, -2, 7, 0, -9, 3];
    x.iter()
        .zip(centre)
        .map(|(&v, c)| ((v - c) as f64).powi(2))
        .sum()
}

/// A chained curved valley, minimum 0 at (3, …, 3).
fn valley(x: &[i64]) -> f64 {
    x.windows(2)
        .map(|w| {
            let (a, b) = (w[0] as f64, w[1] as f64);
            (3.0 - a).powi(2) + 0.25 * (b - a * a / 3.0).powi(2)
        })
        .sum()
}

/// A quadratic with deterministic bumps of up to 40 at every point: many local minima.
fn rugged(x: &[i64]) -> f64 {
    let mut d = Digest::new();
    d.point(x);
    quadratic(x) + (d.0 % 41) as f64
}

/// The quadratic where Σx > 6, +∞ where Σx < −30 and NaN on the plane x₀ = x₁ + 5.
fn holes(x: &[i64]) -> f64 {
    let s: i64 = x.iter().sum();
    if x[0] == x[1] + 5 {
        f64::NAN
    } else if s < -30 {
        f64::INFINITY
    } else if s > 6 {
        quadratic(x)
    } else {
        quadratic(x) + 50.0
    }
}

type Problem = (
    &'static str,
    fn(&[i64]) -> f64,
    Vec<i64>,
    Vec<i64>,
    Vec<i64>,
);

fn problems() -> Vec<Problem> {
    vec![
        (
            "quadratic",
            quadratic,
            vec![-10; 4],
            vec![10; 4],
            vec![-10, 10, -10, 10],
        ),
        (
            "valley",
            valley,
            vec![-8; 5],
            vec![8; 5],
            vec![-8, 8, -8, 8, -8],
        ),
        ("rugged", rugged, vec![-20; 6], vec![20; 6], vec![0; 6]),
        (
            "holes",
            holes,
            vec![-12, -12, 0, -12, -12, -12],
            vec![12, 12, 0, 12, 12, 12],
            vec![-12, -12, 0, 0, 0, 12],
        ),
    ]
}

/// Runs `f` counting its calls (sequentially: the search runs without the pool).
fn run(
    f: fn(&[i64]) -> f64,
    go: impl FnOnce(&(dyn Fn(&[i64]) -> f64 + Sync), &mut dyn FnMut(&IterationRecord)) -> SearchResult,
) -> (SearchResult, Vec<Vec<i64>>, Vec<IterationRecord>) {
    let calls = Mutex::new(Vec::new());
    let counted = |x: &[i64]| {
        calls.lock().unwrap().push(x.to_vec());
        f(x)
    };
    let mut observed = Vec::new();
    let r = go(&counted, &mut |rec: &IterationRecord| {
        observed.push(rec.clone())
    });
    (r, calls.into_inner().unwrap(), observed)
}

/// Copies of `options` whose iteration or evaluation budget is exactly what the run `r` used.
fn ties<O: Clone>(
    r: &SearchResult,
    options: O,
    iterations: impl Fn(&mut O, usize),
    evaluations: impl Fn(&mut O, usize),
) -> Vec<(&'static str, O)> {
    let mut by_iterations = options.clone();
    iterations(&mut by_iterations, r.iterations);
    let mut by_evaluations = options;
    evaluations(&mut by_evaluations, r.evaluations);
    vec![("tie-i", by_iterations), ("tie-e", by_evaluations)]
}

fn pattern_search_lines() -> Vec<String> {
    let mut lines = Vec::new();
    for (name, f, lower, upper, x0) in problems() {
        let n = lower.len();
        let variants: Vec<(String, PatternSearchOptions)> = {
            let base = || {
                let mut o = PatternSearchOptions::new(lower.clone(), upper.clone());
                o.parallel = false;
                o
            };
            let mut v = Vec::new();
            for batch in [1, 3, 4] {
                let mut o = base();
                o.batch_size = batch;
                v.push((format!("opp-b{batch}"), o));
            }
            let mut o = base();
            o.polling = Polling::Complete;
            v.push(("complete".into(), o));
            for polling in [Polling::Opportunistic, Polling::Complete] {
                let mut o = base();
                o.polling = polling;
                o.initial_mesh_size = 4;
                o.expansion_factor = 1.5;
                o.contraction_factor = 0.25;
                v.push((format!("{polling:?}-m4"), o));
                let mut o = base();
                o.polling = polling;
                o.max_evaluations = 37;
                v.push((format!("{polling:?}-e37"), o));
                let mut o = base();
                o.polling = polling;
                o.max_iterations = 5;
                v.push((format!("{polling:?}-i5"), o));
                let mut o = base();
                o.polling = polling;
                o.scale = (0..n).map(|i| if i == n - 1 { 8 } else { 1 }).collect();
                o.mesh_tolerance = 0.125;
                o.initial_mesh_size = 2;
                v.push((format!("{polling:?}-scaled"), o));
            }
            v
        };
        for (variant, options) in variants {
            let search = PatternSearch::new(options.clone()).unwrap();
            let (r, calls, observed) = run(f, |obj, obs| search.minimize(obj, &x0, obs).unwrap());
            lines.push(line(&format!("ps {name} {variant}"), &r, &calls, &observed));
            // Budgets that run out exactly when the search stops on its own: which wins.
            for (tie, o) in ties(
                &r,
                options,
                |o, k| o.max_iterations = k,
                |o, e| o.max_evaluations = e,
            ) {
                let search = PatternSearch::new(o).unwrap();
                let (r, calls, observed) =
                    run(f, |obj, obs| search.minimize(obj, &x0, obs).unwrap());
                lines.push(line(
                    &format!("ps {name} {variant} {tie}"),
                    &r,
                    &calls,
                    &observed,
                ));
            }
        }
    }
    lines
}

fn annealing_lines() -> Vec<String> {
    let mut lines = Vec::new();
    for (name, f, lower, upper, x0) in problems() {
        for seed in [0, 1, 7, 42] {
            let base = || {
                let mut o = SimulatedAnnealingOptions::new(lower.clone(), upper.clone());
                o.seed = seed;
                o
            };
            let mut variants = vec![("default".to_string(), base())];
            let mut o = base();
            o.initial_temperature = 5.0;
            o.cooling_factor = 0.8;
            o.max_evaluations = 400;
            variants.push(("t5-c08-e400".into(), o));
            let mut o = base();
            o.max_iterations = 20;
            variants.push(("i20".into(), o));
            let mut o = base();
            o.max_stall_iterations = 3;
            o.cooling_factor = 1.0;
            variants.push(("stall3".into(), o));
            let mut o = base();
            o.max_evaluations = 57;
            variants.push(("e57".into(), o));
            for (variant, options) in variants {
                let sa = SimulatedAnnealing::new(options.clone()).unwrap();
                let (r, calls, observed) = run(f, |obj, obs| sa.minimize(obj, &x0, obs).unwrap());
                lines.push(line(
                    &format!("sa {name} s{seed} {variant}"),
                    &r,
                    &calls,
                    &observed,
                ));
                if variant != "stall3" {
                    continue;
                }
                for (tie, o) in ties(
                    &r,
                    options,
                    |o, k| o.max_iterations = k,
                    |o, e| o.max_evaluations = e,
                ) {
                    let sa = SimulatedAnnealing::new(o).unwrap();
                    let (r, calls, observed) =
                        run(f, |obj, obs| sa.minimize(obj, &x0, obs).unwrap());
                    lines.push(line(
                        &format!("sa {name} s{seed} {variant} {tie}"),
                        &r,
                        &calls,
                        &observed,
                    ));
                }
            }
        }
    }
    lines
}

fn check(actual: Vec<String>, expected: &str) {
    let expected: Vec<&str> = expected.lines().filter(|l| !l.is_empty()).collect();
    if std::env::var_os("PRINT_REFERENCE_RUNS").is_some() {
        println!("{}", actual.join("\n"));
    }
    let mut bad = Vec::new();
    for (i, a) in actual.iter().enumerate() {
        if expected.get(i) != Some(&a.as_str()) {
            bad.push(format!("expected {:?}\n     got {a}", expected.get(i)));
        }
    }
    assert_eq!(actual.len(), expected.len(), "number of runs");
    assert!(
        bad.is_empty(),
        "{} runs differ:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

#[test]
fn pattern_search_runs_are_as_recorded() {
    check(pattern_search_lines(), PATTERN_SEARCH);
}

#[test]
fn annealing_runs_are_as_recorded() {
    check(annealing_lines(), ANNEALING);
}

/// Recorded with `PRINT_REFERENCE_RUNS=1 cargo test -p stewart-tuning --test reference_runs -- --nocapture`.
const PATTERN_SEARCH: &str = include_str!("data/reference_pattern_search.txt");

/// Recorded as [`PATTERN_SEARCH`].
const ANNEALING: &str = include_str!("data/reference_annealing.txt");
