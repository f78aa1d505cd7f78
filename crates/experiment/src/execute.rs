//! Running configs: one run to a folder, or a whole experiment in parallel, with logs and
//! metrics. The results keep the rows for figures, which the application draws.
//!
//! Both stop cleanly on SIGINT or SIGTERM once [`stewart_sim::signals::install`] is called: a
//! running run stops before its next row, flushes its log, writes `PARTIAL` with the signal
//! and the step, and its metrics are marked incomplete; an experiment starts no further runs
//! (they are reported as not started) and writes the metrics tables of what ran.

pub mod montecarlo;

use crate::RuntimeError;
use crate::experiment::{Experiment, RunSpec, write_run_config};
use rayon::prelude::*;
use std::io::BufWriter;
use std::path::Path;
use stewart_config::config::RunConfig;
use stewart_sim::metrics::MetricsTable;
use stewart_sim::observer::{SignalStop, Stop};
use stewart_sim::run_dir::{LOG, METRICS_CSV, METRICS_MD, RunDir};
use stewart_sim::signals;
use stewart_sim::sim::{Run, RunOutcome, run_observed};
use stewart_sim::trajectory::Row;
use stewart_sim::trajectory::Trajectory;

/// Called with the number of control steps just completed (for a progress bar).
pub type Progress<'a> = &'a (dyn Fn(u64) + Sync);

/// Steps between progress reports.
const PROGRESS_EVERY: u64 = 250;

/// Most rows kept in memory (for figures); longer runs keep every n-th row (the log and
/// the metrics still see every row).
const MAX_KEPT_ROWS: u64 = 200_000;

pub use stewart_sim::sim::RunResult;

/// Runs one config in process and writes `dir/trajectory.csv`; keeps the rows in memory.
///
/// The folder is a [`RunDir`]: an earlier run's outputs there are removed first (a config
/// that fails to build touches nothing). The log is streamed and flushed at least every
/// [`stewart_sim::run_dir::FLUSH_EVERY`]. A run that fails mid-way keeps its log (flushed) and writes
/// `dir/PARTIAL` with the reason; a log that cannot be written stops the run with an error
/// naming the file. A termination signal (see [`stewart_sim::signals`]) stops the run before its
/// next row, as a partial run whose reason names the signal and the step.
pub fn run_to_dir(
    cfg: &RunConfig,
    dir: &Path,
    progress: Progress<'_>,
) -> Result<RunResult, RuntimeError> {
    let Run {
        mut plant,
        mut controller,
        metrics: mut acc,
    } = Run::build(cfg)?;
    let run_dir = RunDir::create(dir)?;
    let columns = plant.columns().clone();
    let mut out = run_dir.open_log(&columns, &[])?.keep_every(cfg.log.every);
    let stride = plant.steps().div_ceil(MAX_KEPT_ROWS).max(1);
    let mut trajectory = Trajectory {
        columns,
        rows: Vec::with_capacity(plant.steps().min(MAX_KEPT_ROWS) as usize),
    };
    let mut k = 0u64;
    let mut since_report = 0;
    let mut log_failed = false;
    // A signal is seen before the row is written: the log holds exactly the steps taken.
    let keep = |row: &Row| -> Result<(), RuntimeError> {
        out.write_row(row).inspect_err(|_| log_failed = true)?;
        acc.push(row);
        if k % stride == 0 {
            trajectory.rows.push(*row);
        }
        k += 1;
        since_report += 1;
        if since_report == PROGRESS_EVERY {
            progress(since_report);
            since_report = 0;
        }
        Ok(())
    };
    let outcome: RunOutcome = run_observed(&mut plant, &mut controller, (SignalStop, keep));
    let stopped_by = match outcome.stopped {
        Some(Stop::Signal(sig)) => Some(sig),
        _ => None,
    };
    progress(since_report + (outcome.steps - outcome.rows));
    let log = out.path().to_path_buf();
    let closed = out.finish();
    // The rows the log holds: every step's, or with `[log] every = n` every n-th.
    let log_rows = closed.as_ref().ok().copied().unwrap_or(outcome.rows);
    let (error, log_error) = match (log_failed, outcome.error) {
        (true, e) => (None, e),
        (false, e) => (e, None),
    };
    if let Some(e) = log_error.or(closed.err()) {
        // The log itself failed (a full disk): the run stops with that error, not as a
        // partial run; the marker is written if it still can be.
        let kept = run_dir.repair_log().ok().flatten().unwrap_or(0);
        let _ = run_dir.mark_partial(&format!(
            "partial run: {kept} of {} steps in the log; stopped by: {e}",
            outcome.steps
        ));
        return Err(e);
    }
    let error = match stopped_by {
        Some(sig) => Some(signals::interrupted_at(sig, outcome.rows, outcome.steps)),
        None => error.map(|e| e.to_string()),
    };
    if let Some(reason) = &error {
        acc.mark_incomplete();
        run_dir.mark_partial(&match stopped_by {
            Some(_) => format!(
                "{reason}; the log holds the {log_rows} rows before it"
            ),
            None if log_rows != outcome.rows => format!(
                "partial run: {} of {} steps (the log holds {log_rows} rows of them); stopped by: {reason}",
                outcome.rows, outcome.steps
            ),
            None => format!(
                "partial run: {} of {} steps; stopped by: {reason}",
                outcome.rows, outcome.steps
            ),
        })?;
    }
    Ok(RunResult {
        trajectory,
        metrics: acc.finish(),
        error,
        log,
        interrupted: stopped_by,
        started: true,
    })
}

/// The result of a run of an experiment that a signal kept from starting: no rows, metrics
/// marked incomplete. Its folder is not created; if an earlier run left one, it is made this
/// run's (config, a log of the header only and `PARTIAL` saying it did not start), so that no
/// older log stays there beside the new experiment.
fn not_started(run: &RunSpec, dir: &Path, sig: i32) -> Result<RunResult, RuntimeError> {
    let Run {
        plant,
        metrics: mut acc,
        ..
    } = Run::build(&run.config)?;
    acc.mark_incomplete();
    let reason = format!("not started: interrupted by {}", signals::name(sig));
    if dir.exists() {
        let run_dir = RunDir::create(dir)?;
        run_dir.open_log(plant.columns(), &[])?.finish()?;
        write_run_config(dir, run)?;
        run_dir.mark_partial(&reason)?;
    }
    Ok(RunResult {
        trajectory: Trajectory {
            columns: plant.columns().clone(),
            rows: Vec::new(),
        },
        metrics: acc.finish(),
        error: Some(reason),
        log: dir.join(LOG),
        interrupted: Some(sig),
        started: false,
    })
}

/// What an experiment produced.
#[derive(Debug)]
pub struct ExperimentReport {
    /// The metrics of every run, in experiment order.
    pub table: MetricsTable,
    /// The result of every run, in experiment order (with its kept rows).
    pub runs: Vec<RunResult>,
    /// Runs that stopped early or never started: (scenario, controller, reason).
    pub partial: Vec<(String, String, String)>,
    /// The signal that interrupted the experiment, if one did.
    pub interrupted: Option<i32>,
}

/// The files an experiment writes at the root of its output folder, which it removes first
/// (so an interrupted experiment never leaves an older one's tables beside its new logs).
pub const EXPERIMENT_OUTPUTS: [&str; 2] = [METRICS_MD, METRICS_CSV];

/// Runs every run of an experiment in parallel (rayon), then writes the metrics tables.
///
/// Results do not depend on the number of threads: each run is independent and results
/// are collected in experiment order. The tables of an earlier experiment in `out` are
/// removed first. After a termination signal, running runs stop at their next row, runs not
/// yet started are skipped (reported in `partial` as not started, left out of the tables)
/// and the tables hold what ran.
pub fn run_experiment(
    exp: &Experiment,
    out: &Path,
    progress: Progress<'_>,
) -> Result<ExperimentReport, RuntimeError> {
    std::fs::create_dir_all(out).map_err(|e| RuntimeError::io(out, e))?;
    for name in EXPERIMENT_OUTPUTS {
        let file = out.join(name);
        match std::fs::remove_file(&file) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(RuntimeError::io(&file, e)),
        }
    }
    let results: Vec<Result<RunResult, RuntimeError>> = exp
        .runs
        .par_iter()
        .map(|run: &RunSpec| {
            let dir = Experiment::run_dir(out, run);
            if let Some(sig) = signals::received() {
                return not_started(run, &dir, sig);
            }
            let result = run_to_dir(&run.config, &dir, progress)?;
            write_run_config(&dir, run)?;
            Ok(result)
        })
        .collect();
    let mut done = Vec::with_capacity(results.len());
    for r in results {
        done.push(r?);
    }
    let mut table = MetricsTable::default();
    let mut partial = Vec::new();
    for (run, res) in exp.runs.iter().zip(&done) {
        if res.started {
            table.push(run.scenario.clone(), run.controller.clone(), res.metrics);
        }
        if let Some(e) = &res.error {
            partial.push((run.scenario.clone(), run.controller.clone(), e.clone()));
        }
    }
    write_tables(&table, out)?;
    let interrupted = done.iter().find_map(|r| r.interrupted);
    Ok(ExperimentReport {
        table,
        runs: done,
        partial,
        interrupted,
    })
}

/// Writes `metrics.md` and `metrics.csv` into `out`.
pub fn write_tables(table: &MetricsTable, out: &Path) -> Result<(), RuntimeError> {
    let md = out.join(METRICS_MD);
    std::fs::write(&md, table.to_markdown()).map_err(|e| RuntimeError::io(&md, e))?;
    let csv = out.join(METRICS_CSV);
    let file = std::fs::File::create(&csv).map_err(|e| RuntimeError::io(&csv, e))?;
    table
        .write_csv(BufWriter::new(file))
        .map_err(|e| RuntimeError::Other(format!("{}: {e}", csv.display())))
}

/// Runs one config into `dir`: the log and the metrics tables.
pub fn simulate_to_dir(
    cfg: &RunConfig,
    dir: &Path,
    name: &str,
    progress: Progress<'_>,
) -> Result<(RunResult, MetricsTable), RuntimeError> {
    let result = run_to_dir(cfg, dir, progress)?;
    let mut table = MetricsTable::default();
    table.push("run", name, result.metrics);
    write_tables(&table, dir)?;
    Ok((result, table))
}
