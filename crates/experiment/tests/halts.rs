//! Stops from outside the search and the loop: the time budget of `tune` inside one long
//! evaluation, and a termination signal received by the process. The signal is raised once
//! and stays received for the whole process, so both are checked in one test, in order.

use std::time::{Duration, Instant};

use stewart_experiment::execute::{run_experiment, run_to_dir};
use stewart_experiment::experiment::Experiment;
use stewart_experiment::tune::{Halt, ScenarioChoice, TuneOptions, TuneSetup, tune};
use stewart_sim::signals;
use stewart_tuning::{StopReason, System};

/// The paper's tuning setup with every run `duration` seconds long.
fn long_setup(duration: f64) -> TuneSetup {
    let mut s = TuneSetup::paper().unwrap();
    s.set_duration(duration).unwrap();
    s
}

fn options(max_time: Option<Duration>) -> TuneOptions {
    TuneOptions {
        scenario: ScenarioChoice::Named("rotational".into()),
        max_time,
        ..TuneOptions::new(System::Alpha)
    }
}

#[test]
fn the_time_budget_then_a_signal_stop_tune_runs_and_experiments() {
    a_time_budget_stops_tune_inside_a_long_evaluation();
    a_signal_stops_runs_experiments_and_tune_at_their_next_check();
}

fn a_time_budget_stops_tune_inside_a_long_evaluation() {
    // One run of 1000 s takes far longer than the budget of 0.2 s.
    let setup = long_setup(1000.0);
    let started = Instant::now();
    let mut seen = 0;
    let outcome = tune(
        &setup,
        &options(Some(Duration::from_millis(200))),
        &mut |_| seen += 1,
    )
    .unwrap();
    let took = started.elapsed();
    assert!(
        took < Duration::from_secs(1),
        "a 0.2 s budget took {took:?}"
    );
    assert_eq!(outcome.halt, Some(Halt::OutOfTime));
    assert_eq!(outcome.result.stop_reason, StopReason::MaxTime);
    assert_eq!(outcome.stop_description(), "time budget reached");
    assert_eq!(outcome.interrupted(), None);
    // Only the start point ran (cut short, so its J is unknown), and the search did not
    // move: the tuned tables are the start tables and no check runs were made.
    assert_eq!(outcome.result.evaluations, 1);
    assert_eq!(outcome.result.iterations, 0);
    assert_eq!(outcome.result.history.len(), 1);
    assert_eq!(seen, 1);
    assert!(outcome.start_cost.is_infinite());
    assert_eq!(outcome.tuned_tables, outcome.start_tables);
    assert!(outcome.per_scenario.is_empty());
}

fn a_signal_stops_runs_experiments_and_tune_at_their_next_check() {
    signals::install();
    assert_eq!(signals::received(), None);
    // SAFETY: raise(3) of a signal whose handler (installed above) only sets atomics.
    assert_eq!(unsafe { libc::raise(libc::SIGINT) }, 0);
    assert_eq!(signals::received(), Some(libc::SIGINT));

    // A single run stops before its first row: an empty log, PARTIAL with the step.
    let tmp = tempfile::tempdir().unwrap();
    let exp = Experiment::paper();
    let first = &exp.runs[0];
    let dir = tmp.path().join("one");
    let result = run_to_dir(&first.config, &dir, &|_| {}).unwrap();
    let steps = first.config.simulation.steps();
    let reason = format!("interrupted by SIGINT at step 0 of {steps}");
    assert_eq!(result.error.as_deref(), Some(reason.as_str()));
    assert_eq!(result.interrupted, Some(libc::SIGINT));
    assert!(result.started && !result.metrics.complete);
    assert!(result.trajectory.rows.is_empty());
    let partial = std::fs::read_to_string(dir.join("PARTIAL")).unwrap();
    assert!(partial.starts_with(&reason), "{partial}");
    let log = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    assert_eq!(log.lines().count(), 1, "{log}");

    // An experiment starts no run: no folders, empty tables (an old one is removed), every
    // run reported as not started.
    let out = tmp.path().join("exp");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("metrics.md"), "old").unwrap();
    let report = run_experiment(&exp, &out, &|_| {}).unwrap();
    assert_eq!(report.interrupted, Some(libc::SIGINT));
    assert_eq!(report.partial.len(), exp.runs.len());
    for (_, _, why) in &report.partial {
        assert_eq!(why, "not started: interrupted by SIGINT");
    }
    assert!(report.runs.iter().all(|r| !r.started));
    assert!(!out.join(&first.scenario).exists());
    let md = std::fs::read_to_string(out.join("metrics.md")).unwrap();
    assert!(!md.contains("old") && !md.contains("incomplete"), "{md}");

    // Tune evaluates nothing more than the start point, cut short.
    let outcome = tune(&long_setup(1.0), &options(None), &mut |_| {}).unwrap();
    assert_eq!(outcome.halt, Some(Halt::Signal(libc::SIGINT)));
    assert_eq!(outcome.interrupted(), Some(libc::SIGINT));
    assert_eq!(outcome.stop_description(), "interrupted by SIGINT");
    assert_eq!(outcome.result.stop_reason, StopReason::Interrupted);
    assert_eq!(outcome.result.evaluations, 0, "the start point was skipped");
    assert_eq!(outcome.result.history.len(), 1);
    assert_eq!(outcome.tuned_tables, outcome.start_tables);
}
