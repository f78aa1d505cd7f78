//! A tuning whose runs are made by a `DrawRunner` (the path the Python package's Ray tuning
//! takes, SPEC §15) is the tuning of `stewart tune`, point for point: here the runner cuts
//! every candidate's draws into chunks, as cluster tasks would, and runs each chunk with its
//! own `TuneWorker` built from the same setup and options.

mod common;

use common::robust_experiment as experiment;
use std::cell::{Cell, RefCell};

use stewart_experiment::tune::{
    DrawCost, DrawRunner, Evaluation, Halt, Robust, RunnerError, ScenarioChoice, Statistic,
    Template, TuneError, TuneOptions, TuneOutcome, TuneSetup, TuneWorker, tune, tune_with,
};
use stewart_tuning::System;

/// Runs each candidate's draws in chunks of `chunk`, each chunk by a worker of its own (built
/// once per chunk position, as a task on another machine would build its own).
struct Chunked {
    workers: Vec<TuneWorker>,
    chunk: usize,
    calls: Cell<usize>,
    aborted: Cell<usize>,
    fail_at: Option<(usize, RunnerError)>,
}

impl Chunked {
    fn new(workers: Vec<TuneWorker>, chunk: usize, fail_at: Option<(usize, RunnerError)>) -> Self {
        Chunked {
            workers,
            chunk,
            calls: Cell::new(0),
            aborted: Cell::new(0),
            fail_at,
        }
    }
}

impl DrawRunner for Chunked {
    fn run(
        &self,
        which: Evaluation,
        scenario: usize,
        jobs: &[(Vec<i64>, f64)],
    ) -> Result<Vec<Vec<DrawCost>>, RunnerError> {
        self.calls.set(self.calls.get() + 1);
        if let Some((at, e)) = &self.fail_at {
            if *at == self.calls.get() {
                return Err(e.clone());
            }
        }
        let draws = self.workers[0].draws();
        let mut out = Vec::new();
        for (x, bound) in jobs {
            let mut costs = Vec::new();
            for (k, start) in (0..draws).step_by(self.chunk).enumerate() {
                let end = (start + self.chunk).min(draws);
                let worker = &self.workers[k % self.workers.len()];
                let c = worker
                    .run(which, scenario, x, *bound, start..end)
                    .map_err(|e| RunnerError::Failed(e.to_string()))?;
                let aborted = c.iter().filter(|c| **c == DrawCost::Aborted).count();
                self.aborted.set(self.aborted.get() + aborted);
                costs.extend(c);
            }
            out.push(costs);
        }
        Ok(out)
    }
}

fn options(statistic: Statistic, scenario: ScenarioChoice, failure_cost: f64) -> TuneOptions {
    let mut o = TuneOptions::new(System::Alpha);
    o.failure_cost = failure_cost;
    o.montecarlo = Some(Robust {
        draws: 5,
        statistic,
    });
    o.scenario = scenario;
    o.max_evaluations = 14;
    o
}

fn same(a: &TuneOutcome, b: &TuneOutcome, what: &str) {
    assert_eq!(a.result.best_x, b.result.best_x, "{what}");
    assert_eq!(
        a.result.best_cost.to_bits(),
        b.result.best_cost.to_bits(),
        "{what}"
    );
    assert_eq!(a.result.evaluations, b.result.evaluations, "{what}");
    assert_eq!(a.result.iterations, b.result.iterations, "{what}");
    assert_eq!(a.result.stop_reason, b.result.stop_reason, "{what}");
    assert_eq!(a.result.history, b.result.history, "{what}");
    assert_eq!(a.start_cost.to_bits(), b.start_cost.to_bits(), "{what}");
    assert_eq!(a.per_scenario, b.per_scenario, "{what}");
    assert_eq!(a.tuned_tables, b.tuned_tables, "{what}");
}

#[test]
fn a_runner_in_chunks_makes_the_tuning_of_stewart_tune() {
    let dir = tempfile::tempdir().unwrap();
    let config = experiment(dir.path());
    let setup = TuneSetup::load_controller(&config, &Template::Named("alphaGamma".into())).unwrap();
    let mut aborted = 0;
    for (statistic, scenario, chunk, failure_cost) in [
        (Statistic::Mean, ScenarioChoice::First, 2, f64::INFINITY),
        (Statistic::Max, ScenarioChoice::All, 3, 40.0),
        (Statistic::P95, ScenarioChoice::All, 5, f64::INFINITY),
        (Statistic::Mean, ScenarioChoice::All, 4, 25.0),
    ] {
        let options = options(statistic, scenario.clone(), failure_cost);
        let what = format!(
            "{statistic:?} over {scenario:?}, chunks of {chunk}, failure cost {failure_cost}"
        );
        let local = tune(&setup, &options, &mut |_| {}).unwrap();
        let workers = (0..2)
            .map(|_| TuneWorker::new(&setup, &options).unwrap())
            .collect();
        let runner = Chunked::new(workers, chunk, None);
        let records = RefCell::new(Vec::new());
        let remote = tune_with(
            &setup,
            &options,
            &mut |r| records.borrow_mut().push(r.clone()),
            Some(&runner),
        )
        .unwrap();
        same(&local, &remote, &what);
        assert_eq!(records.into_inner(), remote.result.history, "{what}");
        assert!(local.result.evaluations > 1, "{what}: the search moved");
        assert!(runner.calls.get() > 1, "{what}");
        aborted += runner.aborted.get();
    }
    assert!(
        aborted > 0,
        "the early abort stopped some runs, with the bounds of the CLI"
    );
}

#[test]
fn a_runners_error_ends_the_tuning_with_it() {
    let dir = tempfile::tempdir().unwrap();
    let config = experiment(dir.path());
    let setup = TuneSetup::load_controller(&config, &Template::Named("alphaGamma".into())).unwrap();
    let options = options(Statistic::Mean, ScenarioChoice::First, f64::INFINITY);
    let worker = || vec![TuneWorker::new(&setup, &options).unwrap()];
    let lost = Chunked::new(
        worker(),
        2,
        Some((3, RunnerError::Failed("worker lost".into()))),
    );
    match tune_with(&setup, &options, &mut |_| {}, Some(&lost)) {
        Err(TuneError::Runner(e)) => assert_eq!(e, "worker lost"),
        other => panic!("{:?}", other.map(|o| o.result.best_cost)),
    }
    assert_eq!(lost.calls.get(), 3, "no batch after the failed one");
}

/// Ctrl-C in the runner stops the tuning as SIGINT stops `stewart tune`: the best point so
/// far, the history up to the iteration under way, the halt set, no check runs.
#[test]
fn an_interrupted_runner_stops_the_tuning_with_the_best_point_so_far() {
    let dir = tempfile::tempdir().unwrap();
    let config = experiment(dir.path());
    let setup = TuneSetup::load_controller(&config, &Template::Named("alphaGamma".into())).unwrap();
    let options = options(Statistic::Mean, ScenarioChoice::First, f64::INFINITY);
    let worker = vec![TuneWorker::new(&setup, &options).unwrap()];
    let runner = Chunked::new(worker, 2, Some((3, RunnerError::Interrupted(2))));
    let outcome = tune_with(&setup, &options, &mut |_| {}, Some(&runner)).unwrap();
    assert_eq!(outcome.halt, Some(Halt::Signal(2)));
    assert_eq!(outcome.stop_description(), "interrupted by SIGINT");
    assert!(outcome.start_cost.is_finite());
    assert!(outcome.result.best_cost <= outcome.start_cost);
    assert!(outcome.per_scenario.is_empty());
    assert_eq!(runner.calls.get(), 3, "no batch after the interrupted one");
}

#[test]
fn a_worker_refuses_draws_and_scenarios_it_does_not_have() {
    let dir = tempfile::tempdir().unwrap();
    let config = experiment(dir.path());
    let setup = TuneSetup::load_controller(&config, &Template::Named("alphaGamma".into())).unwrap();
    let options = options(Statistic::Mean, ScenarioChoice::First, f64::INFINITY);
    let worker = TuneWorker::new(&setup, &options).unwrap();
    assert_eq!(worker.draws(), 5);
    assert_eq!(worker.scenarios(Evaluation::Search), 1);
    assert_eq!(worker.scenarios(Evaluation::Check), 2);
    let x = vec![2; 25];
    let e = worker
        .run(Evaluation::Search, 0, &x, f64::INFINITY, 3..9)
        .unwrap_err()
        .to_string();
    assert!(e.contains("draws 3..9: the tuning has draws 0..5"), "{e}");
    let e = worker
        .run(Evaluation::Search, 1, &x, f64::INFINITY, 0..1)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("scenario 1: the search objective has scenarios 0..1"),
        "{e}"
    );
    assert!(
        worker
            .run(Evaluation::Search, 0, &[99; 25], f64::INFINITY, 0..1)
            .is_err()
    );
    // A bound of 0 stops every run at its first check.
    let aborted = worker.run(Evaluation::Search, 0, &x, 0.0, 0..2).unwrap();
    assert_eq!(aborted, vec![DrawCost::Aborted, DrawCost::Aborted]);
}
