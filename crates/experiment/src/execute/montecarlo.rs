//! Running every scenario × controller × draw of an experiment's `[montecarlo]` (SPEC §10):
//! `montecarlo.csv`, `montecarlo.md` and the results the figures are drawn from.
//!
//! Draws run in parallel (rayon) in chunks of [`CHUNK`] in the fixed order scenario,
//! controller, draw; each chunk's results are written in that order before the next chunk
//! starts, so the files do not depend on the thread count. Memory is bounded by controllers ×
//! scenarios × steps, not by draws: the CSV is streamed, the summary keeps
//! [`SUMMARY_METRICS`] numbers per draw and the e(t) envelopes keep, per scenario ×
//! controller, e at [`ENVELOPE_POINTS`] steps of at most [`ENVELOPE_MAX_DRAWS`] draws
//! (as f32: 200 × 400 × 6 × 4 B ≈ 1.9 MB).
//!
//! A Monte Carlo is two halves: [`run_draws`] runs (run, draw) pairs into [`DrawRow`]s, and
//! [`MonteCarloWriter`] (`output`) writes the rows, in draw order, as the files. The whole run
//! ([`run_montecarlo`]) joins them; a shard (`shard`) keeps its rows in a folder and the merge
//! of all shards hands them, in draw order, to the same writer.

pub mod chunks;
mod output;
mod report;
pub mod shard;

pub use output::{MonteCarloPlan, MonteCarloWriter, PlanRun};
pub use report::{compact_table, failure_lines};

use crate::experiment::{Experiment, RunSpec, write_config_table};
use crate::montecarlo::MonteCarloSpec;
use crate::{ConfigError, RuntimeError};
use output::envelope_stride;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use stewart_config::config::RunConfig;
use stewart_sim::metrics::{MetricsTable, RunMetrics};
use stewart_sim::observer::{SignalStop, Stop};
use stewart_sim::run_dir::{CONFIG, LogWriter, PARTIAL, RunDir};
use stewart_sim::signals;
use stewart_sim::sim::{Run, run_observed};
use stewart_sim::trajectory::Row;

/// Draws run in parallel per chunk; the chunk is written in order before the next starts.
const CHUNK: usize = 32;
/// Time points of the e(t) envelopes (evenly spaced steps; at most this many).
pub const ENVELOPE_POINTS: usize = 400;
/// The envelopes are the quantiles over the completed draws among the first this many.
pub const ENVELOPE_MAX_DRAWS: u64 = 200;
/// The Monte Carlo table of an experiment, CSV: one row per scenario × controller × draw.
pub const MONTECARLO_CSV: &str = "montecarlo.csv";
/// The Monte Carlo summary of an experiment, Markdown.
pub const MONTECARLO_MD: &str = "montecarlo.md";

/// The files a Monte Carlo writes at the root of its folder, removed first.
pub const MONTECARLO_OUTPUTS: [&str; 3] = [MONTECARLO_CSV, MONTECARLO_MD, PARTIAL];
/// The metrics the summary keeps per draw: J, RMS e xyz, RMS e φθψ (after settle_time),
/// peak τ, chatter, the w_du term.
pub const SUMMARY_METRICS: usize = 6;

/// The outcome of one draw of one scenario × controller.
#[derive(Clone, Debug)]
struct DrawRecord {
    /// Index of the run (scenario × controller) in [`Experiment::runs`].
    pub run: usize,
    /// The draw.
    pub draw: u64,
    /// The drawn values, in vary order (empty if the draw could not be made).
    pub values: Vec<f64>,
    /// The cells of the vary columns of `montecarlo.csv` ([`MonteCarloSpec::cells`]: the
    /// values the run used, and the factors of relative entries); empty as `values`.
    pub cells: Vec<String>,
    /// The metrics of a completed run (None if it failed or did not run).
    pub metrics: Option<RunMetrics>,
    /// `ok`, or why the draw failed.
    pub status: String,
}

/// One draw of one scenario × controller as the outputs take it: its row of
/// `montecarlo.csv`, its summary values and its e(t) samples.
#[derive(Clone, Debug, PartialEq)]
pub struct DrawRow {
    /// Index of the run (scenario × controller) in [`Experiment::runs`].
    pub run: usize,
    /// The draw.
    pub draw: u64,
    /// The cells of its row of `montecarlo.csv`.
    pub cells: Vec<String>,
    /// `ok`, or why the draw failed (`not started: …` if a signal kept it from starting).
    pub status: String,
    /// The [`SUMMARY_METRICS`] values of a completed draw (None if it failed or did not start).
    pub summary: Option<[f64; SUMMARY_METRICS]>,
    /// e at the envelopes' time points, of a completed draw among the first
    /// [`ENVELOPE_MAX_DRAWS`] (else empty).
    pub e: Vec<[f32; 6]>,
}

/// Median and p5–p95 of e(t) of one controller in one scenario.
#[derive(Clone, Debug)]
pub struct ControllerEnvelope {
    /// Controller name.
    pub controller: String,
    /// Draws the quantiles are over.
    pub draws: usize,
    /// Per channel (x y z φ θ ψ), the 5th percentile at each time point (m, rad).
    pub p5: [Vec<f64>; 6],
    /// Per channel, the median.
    pub p50: [Vec<f64>; 6],
    /// Per channel, the 95th percentile.
    pub p95: [Vec<f64>; 6],
}

/// The envelopes of one scenario.
#[derive(Clone, Debug)]
pub struct ScenarioEnvelopes {
    /// Scenario name.
    pub scenario: String,
    /// The time points, s.
    pub t: Vec<f64>,
    /// One per controller, in experiment order.
    pub controllers: Vec<ControllerEnvelope>,
}

/// What a Monte Carlo produced (besides its files).
#[derive(Clone, Debug)]
pub struct MonteCarloReport {
    /// Scenario names.
    pub scenarios: Vec<String>,
    /// Controller names.
    pub controllers: Vec<String>,
    /// (scenario, controller) of every run, in experiment order.
    pub run_names: Vec<(String, String)>,
    /// Draws per scenario × controller asked for.
    pub runs: u64,
    /// The seed.
    pub seed: u64,
    /// Per run (experiment order), per draw: [`SUMMARY_METRICS`] values (NaN: failed or not run).
    pub values: Vec<Vec<[f64; SUMMARY_METRICS]>>,
    /// Per run, how many draws failed.
    pub failures: Vec<u64>,
    /// Per run, how many draws ran (failed or not).
    pub done: Vec<u64>,
    /// The failed draws counted by kind of reason, the first few named.
    pub failed: crate::montecarlo::Failures,
    /// Per run, how many completed draws ran away ([`crate::montecarlo::is_runaway`]; they
    /// are in the statistics).
    pub runaways: Vec<u64>,
    /// Per scenario, the e(t) envelopes.
    pub envelopes: Vec<ScenarioEnvelopes>,
    /// The weight w_du of the runs' cost (of the first run).
    pub w_du: f64,
    /// The signal that interrupted the Monte Carlo, if one did.
    pub interrupted: Option<i32>,
    /// `montecarlo.csv`.
    pub csv: PathBuf,
    /// `montecarlo.md`.
    pub markdown: PathBuf,
}

impl MonteCarloReport {
    /// J of every completed draw of run `run` (scenario × controller), in draw order.
    pub fn costs(&self, run: usize) -> Vec<f64> {
        self.values[run]
            .iter()
            .map(|v| v[0])
            .filter(|x| x.is_finite())
            .collect()
    }
}

/// One draw's result with its sampled errors (for the envelope).
struct DrawOutcome {
    record: DrawRecord,
    e: Vec<[f32; 6]>,
}

/// The summary values of a run's metrics (RMS e after settle_time if there are settled rows).
fn summary_values(m: &RunMetrics) -> [f64; SUMMARY_METRICS] {
    let (t, r) = if m.has_settled() {
        (m.rms_e_translation_settled, m.rms_e_rotation_settled)
    } else {
        (m.rms_e_translation, m.rms_e_rotation)
    };
    [m.cost, t, r, m.peak_tau_max, m.chattering_total, m.cost_du]
}

/// The reason of a failure on one CSV line.
fn one_line(s: &str) -> String {
    s.lines().map(str::trim).collect::<Vec<_>>().join("; ")
}

/// Runs draw `draw` of `run`: the perturbed config against the controller of the unperturbed
/// one ([`Run::with_nominal`]); with `keep` the draw's log goes to `keep`.
fn run_draw(
    spec: &MonteCarloSpec,
    index: usize,
    run: &RunSpec,
    draw: u64,
    keep: Option<PathBuf>,
) -> DrawOutcome {
    let mut record = DrawRecord {
        run: index,
        draw,
        values: Vec::new(),
        cells: Vec::new(),
        metrics: None,
        status: String::new(),
    };
    let mut e = Vec::new();
    if let Some(sig) = signals::received() {
        record.status = format!("not started: interrupted by {}", signals::name(sig));
        return DrawOutcome { record, e };
    }
    match simulate_draw(spec, run, draw, keep, &mut record, &mut e) {
        Ok(()) => {}
        Err(err) => record.status = one_line(&err.to_string()),
    }
    if record.status.is_empty() {
        record.status = "ok".into();
    }
    DrawOutcome { record, e }
}

fn simulate_draw(
    spec: &MonteCarloSpec,
    run: &RunSpec,
    draw: u64,
    keep: Option<PathBuf>,
    record: &mut DrawRecord,
    e: &mut Vec<[f32; 6]>,
) -> Result<(), RuntimeError> {
    let (table, values) = spec.perturb(run.table(), draw)?;
    record.cells = spec.cells(&table, &values);
    record.values = values;
    // What `config.toml` beside a kept log holds: the draw as an ordinary run config.
    let rerun = |spec: &MonteCarloSpec| spec.rerun_table(run.table(), draw);
    let cfg = RunConfig::from_table(table.clone(), &run.config.base_dir)
        .map_err(|err| ConfigError::new(err.path, format!("draw {draw}: {}", err.message)))?;
    let Run {
        mut plant,
        mut controller,
        metrics: mut acc,
    } = Run::with_nominal(&cfg, &run.config, None)?;
    let mut log: Option<(RunDir, LogWriter)> = match keep {
        Some(dir) => {
            let run_dir = RunDir::create(&dir)?;
            write_config_table(&dir, &rerun(spec)?, &run.config.base_dir)?;
            let writer = run_dir
                .open_log(plant.columns(), &[])?
                .keep_every(cfg.log.every);
            Some((run_dir, writer))
        }
        None => None,
    };
    let stride = envelope_stride(plant.steps());
    let sample = draw < ENVELOPE_MAX_DRAWS;
    let mut k = 0u64;
    let keep = |row: &Row| -> Result<(), RuntimeError> {
        if let Some((_, w)) = log.as_mut() {
            w.write_row(row)?;
        }
        acc.push(row);
        if sample && k % stride == 0 {
            e.push(row.e.map(|x| x as f32));
        }
        k += 1;
        Ok(())
    };
    let outcome = run_observed(&mut plant, &mut controller, (SignalStop, keep));
    let stopped_by = match outcome.stopped {
        Some(Stop::Signal(sig)) => Some(sig),
        _ => None,
    };
    let reason = match (stopped_by, &outcome.error) {
        (Some(sig), _) => Some(signals::interrupted_at(sig, outcome.rows, outcome.steps)),
        (None, Some(err)) => Some(one_line(&err.to_string())),
        (None, None) => None,
    };
    if let Some((run_dir, w)) = log {
        w.finish()?;
        if let Some(r) = &reason {
            run_dir.mark_partial(&format!(
                "partial run: {} of {} steps; stopped by: {r}",
                outcome.rows, outcome.steps
            ))?;
        }
    }
    let metrics = acc.finish();
    match reason {
        Some(r) => record.status = r,
        None if !metrics.complete => {
            record.status = format!(
                "non-finite values in {} of {} rows",
                metrics.non_finite_rows, outcome.rows
            )
        }
        None => record.metrics = Some(metrics),
    }
    Ok(())
}

/// The CSV header of `montecarlo.csv`.
fn csv_header(spec: &MonteCarloSpec) -> Vec<String> {
    let mut h: Vec<String> = ["scenario", "controller", "draw"].map(String::from).into();
    h.extend(spec.columns());
    h.extend(MetricsTable::csv_header().into_iter().skip(2));
    // `runaway` before `status`, which stays the last column.
    h.extend(["du_squared", "cost_du", "runaway", "status"].map(String::from));
    h
}

fn csv_record(exp: &Experiment, spec: &MonteCarloSpec, r: &DrawRecord) -> Vec<String> {
    let run = &exp.runs[r.run];
    let mut rec = vec![
        run.scenario.clone(),
        run.controller.clone(),
        r.draw.to_string(),
    ];
    let columns = spec.columns().len();
    if r.cells.len() == columns {
        rec.extend(r.cells.iter().cloned());
    } else {
        rec.extend(std::iter::repeat_n(String::new(), columns));
    }
    match &r.metrics {
        Some(m) => {
            rec.extend(m.csv_cells());
            rec.extend([m.du_squared, m.cost_du].map(|v| v.to_string()));
        }
        None => rec.extend(std::iter::repeat_n(
            String::new(),
            MetricsTable::csv_header().len() - 2 + 2,
        )),
    }
    rec.push(runaway_cell(r.metrics.as_ref()).to_string());
    rec.push(r.status.clone());
    rec
}

/// The `runaway` cell of a draw: `true` or `false` for a completed draw
/// ([`crate::montecarlo::is_runaway`] of its J and its RMS e xyz after the settle time),
/// empty for one that failed.
fn runaway_cell(metrics: Option<&RunMetrics>) -> &'static str {
    match metrics.map(summary_values) {
        Some(v) if crate::montecarlo::is_runaway(v[0], v[1]) => "true",
        Some(_) => "false",
        None => "",
    }
}

/// The name of draw `draw`'s folder of kept logs: `draw-<i>`.
fn draw_folder(draw: u64) -> String {
    format!("draw-{draw}")
}

/// Whether `name` is a name [`draw_folder`] makes: `draw-` and a draw number as it writes one.
fn is_draw_folder(name: &str) -> bool {
    name.strip_prefix("draw-")
        .and_then(|d| d.parse::<u64>().ok())
        .is_some_and(|d| draw_folder(d) == name)
}

/// The subfolders of `dir` (not links to folders); none if `dir` is missing.
fn subfolders(dir: &Path) -> Result<Vec<(String, PathBuf)>, RuntimeError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(RuntimeError::io(dir, e)),
    };
    let mut found = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| RuntimeError::io(dir, e))?;
        let is_dir = entry
            .file_type()
            .map_err(|e| RuntimeError::io(entry.path(), e))?;
        if let (true, Some(name)) = (is_dir.is_dir(), entry.file_name().to_str()) {
            found.push((name.to_string(), entry.path()));
        }
    }
    found.sort();
    Ok(found)
}

/// Removes the kept logs of an earlier Monte Carlo: in every `out/<scenario>/<controller>/`,
/// the files a draw writes (its config and [`RunDir::OUTPUTS`]) from each `draw-<i>` folder,
/// and the folder once it is empty. A file of the user's keeps its folder (and itself).
fn remove_kept_logs(out: &Path) -> Result<(), RuntimeError> {
    let owned = RunDir::OUTPUTS.iter().copied().chain([CONFIG]);
    for (_, scenario) in subfolders(out)? {
        for (_, controller) in subfolders(&scenario)? {
            for (name, draw) in subfolders(&controller)? {
                if !is_draw_folder(&name) {
                    continue;
                }
                for file in owned.clone().map(|f| draw.join(f)) {
                    match std::fs::remove_file(&file) {
                        Ok(()) => {}
                        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                        Err(e) => return Err(RuntimeError::io(&file, e)),
                    }
                }
                match std::fs::remove_dir(&draw) {
                    Ok(()) => {}
                    // The user's files stay where they were, and so does their folder.
                    Err(e) if e.kind() == std::io::ErrorKind::DirectoryNotEmpty => {}
                    Err(e) => return Err(RuntimeError::io(&draw, e)),
                }
            }
        }
    }
    Ok(())
}

/// Runs every scenario × controller × draw of the experiment's `[montecarlo]` into `out`:
/// `montecarlo.csv`, `montecarlo.md` and, with `keep_logs`,
/// `out/<scenario>/<controller>/draw-<i>/trajectory.csv` (+ its `config.toml`). The kept logs
/// of an earlier Monte Carlo in `out` are removed first, so the draw folders there are those
/// of this one's `montecarlo.csv`.
///
/// `progress` is called with 1 after each draw. A failing draw is recorded with its reason
/// and the others go on. After SIGINT or SIGTERM running draws stop at their next row, no
/// further chunk starts, the files hold what ran and `out/PARTIAL` says so.
pub fn run_montecarlo(
    exp: &Experiment,
    out: &Path,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<MonteCarloReport, RuntimeError> {
    let spec = montecarlo_spec(exp)?;
    std::fs::create_dir_all(out).map_err(|e| RuntimeError::io(out, e))?;
    remove_kept_logs(out)?;
    let plan = MonteCarloPlan::new(exp, spec);
    let mut writer = MonteCarloWriter::create(&plan, out)?;
    let interrupted = run_draws(exp, out, &plan.items(), progress, |rows| {
        for row in rows {
            writer.push(row)?;
        }
        writer.flush()
    })?;
    writer.finish(interrupted)
}

/// The `[montecarlo]` table of `exp`, or an error saying it has none.
fn montecarlo_spec(exp: &Experiment) -> Result<&MonteCarloSpec, ConfigError> {
    exp.montecarlo()
        .ok_or_else(|| ConfigError::new("montecarlo", "the experiment has no [montecarlo] table"))
}

/// Runs the draws `items`, (index into [`Experiment::runs`], draw) pairs, in parallel (rayon)
/// in chunks of [`CHUNK`], and hands each chunk's rows, in the order of `items`, to `sink`
/// before the next chunk starts; with `keep_logs` each draw's log goes to
/// `out/<scenario>/<controller>/draw-<i>/`. A draw's row depends only on its run and draw,
/// not on the other items nor on the thread count.
///
/// `progress` is called with 1 after each draw. After SIGINT or SIGTERM running draws stop
/// at their next row and no further chunk starts; the signal is returned.
pub fn run_draws(
    exp: &Experiment,
    out: &Path,
    items: &[(usize, u64)],
    progress: &(dyn Fn(u64) + Sync),
    mut sink: impl FnMut(Vec<DrawRow>) -> Result<(), RuntimeError>,
) -> Result<Option<i32>, RuntimeError> {
    let spec = montecarlo_spec(exp)?;
    for chunk in items.chunks(CHUNK) {
        if let Some(sig) = signals::received() {
            return Ok(Some(sig));
        }
        let rows: Vec<DrawRow> = chunk
            .par_iter()
            .map(|&(r, d)| {
                let run = &exp.runs[r];
                let keep = spec
                    .keep_logs
                    .then(|| Experiment::run_dir(out, run).join(draw_folder(d)));
                let o = run_draw(spec, r, run, d, keep);
                progress(1);
                draw_row(exp, spec, o)
            })
            .collect();
        sink(rows)?;
    }
    Ok(signals::received())
}

/// The row of a draw's outcome.
fn draw_row(exp: &Experiment, spec: &MonteCarloSpec, o: DrawOutcome) -> DrawRow {
    let summary = o.record.metrics.as_ref().map(summary_values);
    DrawRow {
        run: o.record.run,
        draw: o.record.draw,
        cells: csv_record(exp, spec, &o.record),
        status: o.record.status,
        e: if summary.is_some() { o.e } else { Vec::new() },
        summary,
    }
}
