//! `stewart simulate`, `stewart experiment` (with its Monte Carlo shards), `stewart merge`
//! and `stewart paper`.
//!
//! All of them follow the signal policy of [`stewart_sim::signals`]: on SIGINT or SIGTERM
//! the running runs stop at their next row with their logs flushed, `PARTIAL` and the metrics
//! (marked incomplete) written, no figures are drawn, and the command exits with 130.

use crate::cli::outln;
use crate::figures::closed_loop::{SCENARIO_FIGURES, plot_experiment, plot_run_named};
use anyhow::{Context, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use stewart_config::config::RunConfig;
use stewart_experiment::execute::montecarlo::MonteCarloReport;
use stewart_experiment::execute::montecarlo::shard::{Shard, merge_shards, run_shard};
use stewart_experiment::execute::{ExperimentReport, run_experiment, simulate_to_dir};
use stewart_experiment::experiment::{Experiment, write_config_table};
use stewart_sim::run_dir::{CONFIG, LOG, METRICS_CSV, METRICS_MD, PARTIAL};
use stewart_sim::signals;

/// `stewart simulate`.
#[derive(Args)]
pub struct SimulateArgs {
    /// Run config (TOML, SPEC §8).
    #[arg(long)]
    config: PathBuf,
    /// Output folder: trajectory.csv, config.toml, metrics.md/csv and figures.
    #[arg(long)]
    out: PathBuf,
    /// Override `[simulation] duration`, s.
    #[arg(long)]
    duration: Option<f64>,
    /// The run's name in the metrics table and the figures' legends.
    #[arg(long, default_value = "controller")]
    name: String,
    /// Also write the run's recording, FILE.mcap (Foxglove) or FILE.rrd (Rerun), as
    /// `stewart record` does.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
}

/// `stewart experiment`.
#[derive(Args)]
pub struct ExperimentArgs {
    /// Experiment config: shared tables, [[scenario]] and [[controllers]].
    #[arg(long)]
    config: PathBuf,
    /// Output folder: DIR/<scenario>/<controller>/trajectory.csv, figures, metrics.
    #[arg(long)]
    out: PathBuf,
    /// Resolve the config's relative paths (`*_fis`, `from`) against DIR instead of the
    /// config file's folder and its `[paths] base` (e.g. for a copied config).
    #[arg(long, value_name = "DIR")]
    base: Option<PathBuf>,
    #[command(flatten)]
    select: Selection,
    /// Monte Carlo: override `[montecarlo] runs` (draws per scenario × controller).
    #[arg(long)]
    runs: Option<u64>,
    /// Monte Carlo: override `[montecarlo] seed`.
    #[arg(long)]
    seed: Option<u64>,
    /// Monte Carlo: run only shard K of N, the draws i with i mod N = K - 1, into DIR as a
    /// shard folder for `stewart merge`.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
}

/// `stewart merge`.
#[derive(Args)]
pub struct MergeArgs {
    /// The shard folders of one Monte Carlo (`stewart experiment --shard K/N`), all N of them,
    /// in any order.
    #[arg(required = true, value_name = "SHARD_DIR")]
    shards: Vec<PathBuf>,
    /// Output folder: montecarlo.csv, montecarlo.md and the figures of the whole run.
    #[arg(long)]
    out: PathBuf,
}

/// `stewart paper`.
#[derive(Args)]
pub struct PaperArgs {
    /// Output folder: DIR/<scenario>/<controller>/trajectory.csv, figures, metrics.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    select: Selection,
}

/// Options that shrink an experiment.
#[derive(Args)]
struct Selection {
    /// Run only these scenarios (repeatable).
    #[arg(long = "scenario")]
    scenarios: Vec<String>,
    /// Run only these controllers (repeatable; the names of `[[controllers]]`).
    #[arg(long = "controller")]
    controllers: Vec<String>,
    /// Override the duration of every run, s (e.g. a quick smoke run).
    #[arg(long)]
    duration: Option<f64>,
    /// Also write each run's recording into its folder under this name: NAME.mcap
    /// (Foxglove) or NAME.rrd (Rerun), as `stewart record` does.
    #[arg(long, value_name = "NAME")]
    record: Option<PathBuf>,
}

impl Selection {
    /// Shrinks `exp` to the chosen scenarios and controllers, with the duration override.
    fn apply(&self, exp: &mut Experiment) -> anyhow::Result<()> {
        exp.retain_scenarios(&self.scenarios)?;
        exp.retain_controllers(&self.controllers)?;
        if let Some(d) = self.duration {
            exp.set_duration(d).context("--duration")?;
        }
        Ok(())
    }
}

/// The environment variable that sets the seconds between the plain progress lines written
/// when stderr is no terminal (default [`PROGRESS_SECS`]).
pub(crate) const PROGRESS_ENV: &str = "STEWART_PROGRESS_SECS";
/// Seconds between plain progress lines by default.
pub(crate) const PROGRESS_SECS: f64 = 5.0;

/// The progress of a long command. On a terminal an indicatif bar; otherwise (a script, CI,
/// a pipe) one plain line to stderr every [`PROGRESS_ENV`] seconds, e.g.
/// `experiment: 12/40 draws, ETA 3 s`.
pub(crate) struct Progress {
    bar: ProgressBar,
    plain: Option<PlainProgress>,
}

struct PlainProgress {
    label: String,
    unit: String,
    total: u64,
    done: std::sync::atomic::AtomicU64,
    start: std::time::Instant,
    last: std::sync::Mutex<std::time::Instant>,
    every: std::time::Duration,
    /// An upper bound on the time the command takes (`tune --max-time`).
    deadline: Option<std::time::Duration>,
}

impl Progress {
    /// Progress over `total` `unit`s: on a terminal the bar `template` (its `{msg}` set to
    /// `what`), else plain lines `label: done/total unit, ETA …`.
    pub(crate) fn new(
        total: u64,
        template: &str,
        what: &str,
        label: &str,
        unit: &str,
    ) -> anyhow::Result<Progress> {
        use std::io::IsTerminal as _;
        let plain = if std::io::stderr().is_terminal() {
            None
        } else {
            let now = std::time::Instant::now();
            Some(PlainProgress {
                label: label.to_string(),
                unit: unit.to_string(),
                total,
                done: std::sync::atomic::AtomicU64::new(0),
                start: now,
                last: std::sync::Mutex::new(now),
                every: progress_interval()?,
                deadline: None,
            })
        };
        let bar = if plain.is_some() {
            ProgressBar::hidden()
        } else {
            ProgressBar::new(total)
        };
        bar.set_style(
            ProgressStyle::with_template(template)
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_message(what.to_string());
        Ok(Progress { bar, plain })
    }

    /// The bar (hidden off a terminal), for its message and prefix.
    pub(crate) fn bar(&self) -> &ProgressBar {
        &self.bar
    }

    /// Bounds the plain lines' ETA by `limit` from the start (a time budget).
    pub(crate) fn with_deadline(mut self, limit: Option<std::time::Duration>) -> Self {
        if let Some(p) = self.plain.as_mut() {
            p.deadline = limit;
        }
        self
    }

    /// `n` more done.
    pub(crate) fn inc(&self, n: u64) {
        self.bar.inc(n);
        if let Some(p) = &self.plain {
            let done = p.done.fetch_add(n, std::sync::atomic::Ordering::Relaxed) + n;
            p.report(done);
        }
    }

    /// `done` of the total done.
    pub(crate) fn set_position(&self, done: u64) {
        self.bar.set_position(done);
        if let Some(p) = &self.plain {
            p.done.store(done, std::sync::atomic::Ordering::Relaxed);
            p.report(done);
        }
    }

    pub(crate) fn finish_and_clear(&self) {
        self.bar.finish_and_clear();
    }
}

impl PlainProgress {
    /// Writes a line if the interval has passed since the last one (or the start).
    fn report(&self, done: u64) {
        let Ok(mut last) = self.last.try_lock() else {
            return;
        };
        let now = std::time::Instant::now();
        if now.duration_since(*last) < self.every {
            return;
        }
        *last = now;
        eprintln!("{}", self.line(done, now.duration_since(self.start)));
    }

    /// `label: done/total unit, ETA n s` (the remaining share at the rate so far).
    fn line(&self, done: u64, elapsed: std::time::Duration) -> String {
        let done = done.min(self.total);
        let eta = if done == 0 {
            None
        } else {
            let rate = elapsed.as_secs_f64() / done as f64;
            let mut left = rate * (self.total - done) as f64;
            if let Some(limit) = self.deadline {
                left = left.min((limit.as_secs_f64() - elapsed.as_secs_f64()).max(0.0));
            }
            Some(left)
        };
        let eta = match eta {
            Some(s) => format!("ETA {} s", s.round() as u64),
            None => "ETA unknown".to_string(),
        };
        format!("{}: {done}/{} {}, {eta}", self.label, self.total, self.unit)
    }
}

/// The seconds between plain progress lines: [`PROGRESS_ENV`] if set (a number ≥ 0), else
/// [`PROGRESS_SECS`].
fn progress_interval() -> anyhow::Result<std::time::Duration> {
    let secs = match std::env::var(PROGRESS_ENV) {
        Ok(v) => match v.trim().parse::<f64>() {
            Ok(s) if (0.0..1e9).contains(&s) => s,
            _ => bail!(
                "{PROGRESS_ENV}={v:?}: must be the seconds between progress lines, a number >= 0"
            ),
        },
        Err(_) => PROGRESS_SECS,
    };
    Ok(std::time::Duration::from_secs_f64(secs))
}

/// The progress of `total` `unit`s of the command `label` (`simulate`, `experiment`).
fn progress_bar(total: u64, what: &str, label: &str, unit: &str) -> anyhow::Result<Progress> {
    Progress::new(
        total,
        "{msg} [{bar:40}] {percent:>3}% {elapsed_precise} eta {eta}",
        what,
        label,
        unit,
    )
}

/// Removes the files `names` from `dir` if they are there (a command's own earlier outputs;
/// a missing folder or file is fine).
pub(crate) fn remove_outputs<'a>(
    dir: &Path,
    names: impl IntoIterator<Item = &'a str>,
) -> anyhow::Result<()> {
    for name in names {
        let file = dir.join(name);
        match std::fs::remove_file(&file) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                return Err(e).with_context(|| format!("removing the old {}", file.display()));
            }
        }
    }
    Ok(())
}

/// The exit status of an interrupted command.
fn interrupted_exit() -> ExitCode {
    ExitCode::from(signals::EXIT_INTERRUPTED)
}

pub fn run_simulate(args: SimulateArgs) -> anyhow::Result<ExitCode> {
    signals::install();
    if let Err(m) = stewart_config::names::check_name(&args.name) {
        anyhow::bail!("--name: {m}");
    }
    let context = || format!("config {}", args.config.display());
    let cfg = RunConfig::load_with_duration(&args.config, args.duration).with_context(context)?;
    if let Some(rec) = &args.record {
        stewart_record::Format::of(rec).map_err(|e| anyhow::anyhow!("--record {e}"))?;
        crate::cli::not_an_input(("--record", rec), &[("--config", &args.config)])?;
    }
    crate::cli::folder_holds_no_input(
        &args.out,
        &crate::cli::RUN_FILES,
        &[("--config", &args.config)],
    )?;
    let _lock = crate::cli::lock_out(&args.out)?;
    let _clean = signals::clean_stop();
    // The figures of an earlier run go first: a new run may not draw all of them (no
    // alpha.png for a fixed SMC), and an interrupted one draws none.
    remove_outputs(&args.out, SCENARIO_FIGURES)?;
    let bar = progress_bar(cfg.simulation.steps(), "simulate", "simulate", "steps")?;
    let (result, table) =
        simulate_to_dir(&cfg, &args.out, &args.name, &|n| bar.inc(n)).context("simulation")?;
    // The run's config beside its log (as an experiment's runs have), so `simulate --config
    // DIR/config.toml` repeats it and `animate` finds its geometry.
    write_config_table(&args.out, cfg.table(), &cfg.base_dir)?;
    bar.finish_and_clear();
    if let Some(sig) = result.interrupted.or(signals::received()) {
        outln!("{}", table.to_terminal())?;
        let what = result
            .error
            .unwrap_or_else(|| format!("interrupted by {} after the run", signals::name(sig)));
        eprintln!(
            "{what}; log {} kept, metrics marked incomplete, no figures (see {})",
            result.log.display(),
            args.out.join(PARTIAL).display()
        );
        return Ok(interrupted_exit());
    }
    let figures = plot_run_named(&args.out, &args.name, &result).context("figures")?;
    outln!("{}", table.to_terminal())?;
    outln!("log: {}", result.log.display())?;
    outln!("figures: {}", figures.len())?;
    if let Some(rec) = &args.record {
        let rows = crate::cli::record::record_run(&args.out, rec, 1, "--record")?;
        outln!("recording: {} ({rows} rows)", rec.display())?;
    }
    if let Some(e) = result.error {
        eprintln!(
            "partial run (log kept, marked in {}): {e}",
            args.out.join(PARTIAL).display()
        );
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}

/// The files an experiment writes in its folder tree: a run's, the Monte Carlo's and a
/// shard's (an input under one of these names inside `--out` is refused).
const EXPERIMENT_FILES: [&str; 11] = [
    CONFIG,
    LOG,
    PARTIAL,
    METRICS_MD,
    METRICS_CSV,
    stewart_sim::run_dir::LATENCY_CSV,
    stewart_sim::run_dir::LATENCY_HISTOGRAM_CSV,
    stewart_experiment::execute::montecarlo::MONTECARLO_CSV,
    stewart_experiment::execute::montecarlo::MONTECARLO_MD,
    stewart_experiment::execute::montecarlo::shard::SHARD_MANIFEST,
    stewart_experiment::execute::montecarlo::shard::SHARD_DRAWS,
];

/// The controllers whose runs `stewart paper` animates, one GIF per scenario each.
pub const PAPER_ANIMATED: [&str; 2] = ["alphaGamma", "alphaGamma-tuned"];

/// Writes `DIR/<scenario>/<controller>/animation.gif` for the runs of `controllers`: a short
/// GIF (10 frames/s of simulated time, 480×360, with the reference ghost), in parallel.
fn write_animations(exp: &Experiment, out: &Path, controllers: &[&str]) -> anyhow::Result<usize> {
    use crate::figures::animation::{AnimationOptions, write_animation};
    use rayon::prelude::*;
    let runs: Vec<_> = exp
        .runs
        .iter()
        .filter(|r| controllers.contains(&r.controller.as_str()))
        .collect();
    runs.par_iter()
        .map(|run| {
            let dir = Experiment::run_dir(out, run);
            let geometry = stewart_config::config::load_geometry(&dir.join(CONFIG))?;
            let options = AnimationOptions {
                fps: 10.0,
                reference: true,
                size: (480, 360),
                title: Some(format!("{} — {}", run.scenario, run.controller)),
                ..AnimationOptions::default()
            };
            let gif = dir.join("animation.gif");
            write_animation(&dir.join(LOG), &geometry, &options, &gif)
                .with_context(|| format!("animating {}", gif.display()))?;
            Ok(())
        })
        .collect::<anyhow::Result<Vec<()>>>()
        .map(|v| v.len())
}

fn run_and_report(
    mut exp: Experiment,
    select: &Selection,
    out: &Path,
    animate: &[&str],
) -> anyhow::Result<ExitCode> {
    select.apply(&mut exp)?;
    if let Some(name) = &select.record {
        crate::cli::record::check_name(name)?;
    }
    for scenario in &exp.scenarios {
        remove_outputs(&out.join(scenario), SCENARIO_FIGURES)?;
    }
    let total: u64 = exp.runs.iter().map(|r| r.config.simulation.steps()).sum();
    let bar = progress_bar(
        total,
        &format!("{} runs", exp.runs.len()),
        "experiment",
        &format!("steps of {} runs", exp.runs.len()),
    )?;
    let report: ExperimentReport = run_experiment(&exp, out, &|n| bar.inc(n))?;
    bar.finish_and_clear();
    if let Some(sig) = report.interrupted.or(signals::received()) {
        outln!("{}", report.table.to_terminal())?;
        for (s, c, e) in &report.partial {
            eprintln!("{s}/{c}: {e}");
        }
        let started = report.runs.iter().filter(|r| r.started).count();
        eprintln!(
            "interrupted by {}: {started} of {} runs started, their logs kept and marked PARTIAL; \
             metrics of what ran (incomplete) in {}; no figures",
            signals::name(sig),
            exp.runs.len(),
            out.join(METRICS_MD).display()
        );
        return Ok(interrupted_exit());
    }
    let figures = plot_experiment(out, &exp, &report.runs).context("figures")?;
    let animations = if report.partial.is_empty() {
        write_animations(&exp, out, animate)?
    } else {
        0
    };
    if let Some(name) = &select.record {
        let dirs: Vec<PathBuf> = exp
            .runs
            .iter()
            .map(|r| Experiment::run_dir(out, r))
            .collect();
        let n = crate::cli::record::record_each(&dirs, name)?;
        outln!("recordings: {n} ({} in each run's folder)", name.display())?;
    }
    outln!("{}", report.table.to_terminal())?;
    outln!(
        "wrote {} runs, {} figures, {animations} animations, {} and {}",
        exp.runs.len(),
        figures.len(),
        out.join(METRICS_MD).display(),
        out.join(METRICS_CSV).display()
    )?;
    if report.partial.is_empty() {
        return Ok(ExitCode::SUCCESS);
    }
    for (s, c, e) in &report.partial {
        eprintln!("partial run {s}/{c} (log kept, marked PARTIAL): {e}");
    }
    Ok(ExitCode::FAILURE)
}

pub fn run_experiment_cmd(args: ExperimentArgs) -> anyhow::Result<ExitCode> {
    signals::install();
    let context = || format!("experiment {}", args.config.display());
    let mut exp =
        Experiment::load_with_base(&args.config, args.base.as_deref()).with_context(context)?;
    crate::cli::tree_holds_no_input(&args.out, &EXPERIMENT_FILES, &[("--config", &args.config)])?;
    let _lock = crate::cli::lock_out(&args.out)?;
    let _clean = signals::clean_stop();
    if let Some(n) = args.runs {
        exp.set_montecarlo_runs(n).with_context(context)?;
    }
    if let Some(s) = args.seed {
        exp.set_montecarlo_seed(s).with_context(context)?;
    }
    if exp.montecarlo().is_some() {
        return run_montecarlo_cmd(exp, &args.select, &args.out, args.shard);
    }
    if let Some(shard) = args.shard {
        bail!(
            "--shard {shard}: experiment {} has no [montecarlo] table; shards split the draws of a Monte Carlo",
            args.config.display()
        );
    }
    run_and_report(exp, &args.select, &args.out, &[])
}

/// `stewart experiment` with a `[montecarlo]` table: every scenario × controller × draw, or
/// with `--shard K/N` the draws of shard K.
fn run_montecarlo_cmd(
    mut exp: Experiment,
    select: &Selection,
    out: &Path,
    shard: Option<Shard>,
) -> anyhow::Result<ExitCode> {
    use stewart_experiment::execute::montecarlo::run_montecarlo;
    select.apply(&mut exp)?;
    if select.record.is_some() {
        bail!(
            "--record records the runs of a plain experiment; a Monte Carlo's draws keep no run \
             folders (record a draw that keep_logs kept with `stewart record --run DIR`)"
        );
    }
    remove_montecarlo_figures(out, &exp.scenarios)?;
    let draws = exp.montecarlo().map_or(0, |m| m.runs);
    if let Some(shard) = shard {
        return run_shard_cmd(&exp, out, shard, draws);
    }
    let total = exp.runs.len() as u64 * draws;
    let bar = progress_bar(total, &format!("{total} draws"), "experiment", "draws")?;
    let report = run_montecarlo(&exp, out, &|n| bar.inc(n))?;
    bar.finish_and_clear();
    let ran: u64 = report.done.iter().sum();
    if let Some(sig) = report.interrupted {
        eprintln!(
            "interrupted by {}: {ran} of {total} draws ran; {} and {} hold them (see {}); no figures",
            signals::name(sig),
            report.csv.display(),
            report.markdown.display(),
            out.join(PARTIAL).display()
        );
        return Ok(interrupted_exit());
    }
    finish_montecarlo(out, &report)
}

/// Removes the Monte Carlo figures of `scenarios` from `out` (an earlier run's).
fn remove_montecarlo_figures(out: &Path, scenarios: &[String]) -> anyhow::Result<()> {
    crate::figures::montecarlo::remove_figures(out, scenarios).context("removing old figures")
}

/// The end of a whole Monte Carlo, run or merged: its figures, the failed draws counted by
/// reason (stderr), what was written, and the summary table last; an error if every draw
/// failed.
fn finish_montecarlo(out: &Path, report: &MonteCarloReport) -> anyhow::Result<ExitCode> {
    use stewart_experiment::execute::montecarlo::{compact_table, failure_lines};
    let failed = report.failed.total;
    let ran: u64 = report.done.iter().sum();
    let runaways: u64 = report.runaways.iter().sum();
    let written = crate::figures::montecarlo::plot_montecarlo(out, report).context("figures")?;
    for line in failure_lines(report) {
        eprintln!("{line}");
    }
    outln!(
        "wrote {ran} draws ({failed} failed, {runaways} runaway), {} figures, {} and {}",
        written.len(),
        report.csv.display(),
        report.markdown.display()
    )?;
    outln!("{}", compact_table(report).trim_end())?;
    if ran > 0 && failed == ran {
        let first = report
            .failed
            .first
            .first()
            .map_or("unknown", |f| f.3.as_str());
        bail!("every draw failed (first reason: {first})");
    }
    Ok(ExitCode::SUCCESS)
}

/// `stewart experiment --shard K/N`: the shard's draws into the shard folder `out`.
fn run_shard_cmd(
    exp: &Experiment,
    out: &Path,
    shard: Shard,
    draws: u64,
) -> anyhow::Result<ExitCode> {
    let total = exp.runs.len() as u64 * shard.draws(draws).count() as u64;
    let bar = progress_bar(
        total,
        &format!("shard {shard}: {total} draws"),
        &format!("experiment --shard {shard}"),
        "draws",
    )?;
    let report = run_shard(exp, out, shard, &|n| bar.inc(n))?;
    bar.finish_and_clear();
    if let Some(sig) = report.interrupted {
        eprintln!(
            "interrupted by {}: shard {shard} is incomplete ({} of {total} draws ran; see {}); `stewart merge` refuses it",
            signals::name(sig),
            report.rows,
            out.join(PARTIAL).display()
        );
        return Ok(interrupted_exit());
    }
    let csv = out.join(stewart_experiment::execute::montecarlo::MONTECARLO_CSV);
    for line in report.failed.lines(report.rows, &csv.display().to_string()) {
        eprintln!("{line}");
    }
    outln!(
        "shard {shard}: {} of the {} draws ({} failed): draws i with i mod {} = {} of each of the {} runs; config hash {:016x}",
        report.rows,
        exp.runs.len() as u64 * draws,
        report.failed.total,
        shard.count(),
        shard.index() - 1,
        exp.runs.len(),
        report.config_hash,
    )?;
    outln!(
        "wrote {}, {} and {}; merge all {} shards with `stewart merge SHARD_DIR... --out DIR`",
        report.manifest.display(),
        report.data.display(),
        out.join(stewart_experiment::execute::montecarlo::MONTECARLO_CSV)
            .display(),
        shard.count()
    )?;
    Ok(ExitCode::SUCCESS)
}

/// `stewart merge`: the files of the whole Monte Carlo from its shards.
pub fn run_merge(args: MergeArgs) -> anyhow::Result<ExitCode> {
    let _lock = crate::cli::lock_out(&args.out)?;
    let report = merge_shards(&args.shards, &args.out)?;
    remove_montecarlo_figures(&args.out, &report.scenarios)?;
    finish_montecarlo(&args.out, &report)
}

pub fn run_paper(args: PaperArgs) -> anyhow::Result<ExitCode> {
    signals::install();
    let _lock = crate::cli::lock_out(&args.out)?;
    let _clean = signals::clean_stop();
    run_and_report(
        Experiment::paper(),
        &args.select,
        &args.out,
        &PAPER_ANIMATED,
    )
}
