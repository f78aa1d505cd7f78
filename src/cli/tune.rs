//! `stewart tune`: rule-consequent tuning of the config's own α and/or Γ systems (any size)
//! by pattern search, optionally with their output ranges and over Monte Carlo draws.
//!
//! SIGINT or SIGTERM stops the search within an evaluation (see
//! [`stewart_sim::signals`]); the best point found so far is written as usual, marked
//! interrupted in `summary.json`, and the command exits with 130. Before writing, the
//! outputs of an earlier tuning in `--out` are removed (a later α tuning leaves no
//! `tuned_gamma.fis`): only the files that tuning wrote itself, as its manifest
//! [`MANIFEST`] in `--out` lists them, so a user's own `tuned_alpha.fis` in the folder stays.
//! A `.fis` file the config reads that tuning would write (`--out` the config's `fis/`
//! folder, say) is refused.

use crate::cli::outln;
use crate::figures::convergence::{TuningFigures, write_tuning_outputs};
use anyhow::Context;
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;
use stewart_experiment::tune::{
    DEFAULT_MAX_EVALUATIONS, Robust, ScenarioChoice, StartPoint, Statistic, TUNE_MANIFEST,
    TUNE_OUTPUTS, Template, TuneError, TuneFiles, TuneOptions, TuneOutcome, TuneSetup, fis_inputs,
    format_tables, tune,
};
use stewart_sim::signals;
use stewart_tuning::{IterationRecord, Polling, System};

/// `stewart tune`.
#[derive(Args)]
pub struct TuneArgs {
    /// Experiment or run config (TOML); default: the bundled paper experiment.
    #[arg(long)]
    config: Option<PathBuf>,
    /// The experiment's controller whose systems are tuned (default: its first controller
    /// with a fuzzy scheduler).
    #[arg(long)]
    controller: Option<String>,
    /// The systems whose rule consequents are tuned (one variable per rule): alpha, gamma or
    /// both; default: the systems the controller has.
    #[arg(long)]
    system: Option<System>,
    /// Scenario the cost J is computed on: a scenario name of the config, `first` (the
    /// config's first, `rotational` for the paper) or `all` (J summed over all of them).
    #[arg(long, default_value = "first")]
    scenario: ScenarioChoice,
    /// Start: `config` (the controller's own systems, any size; a gain without one starts
    /// all-M), or for the paper's 5×5 systems `paper` (Tables 1-2), `all-m` (every rule M =
    /// the fixed SMC) or `all-vb` (every rule VB).
    #[arg(long, default_value = "config")]
    start: StartPoint,
    /// Also tune the upper end of each tuned system's output range (α in [2, 30], Γ in
    /// [20, 300]); the output sets scale with it.
    #[arg(long)]
    ranges: bool,
    /// Robust tuning: the cost of a candidate is a statistic of J over the first N draws of
    /// the experiment's [montecarlo] (the same draws for every candidate).
    #[arg(long, value_name = "N")]
    montecarlo: Option<usize>,
    /// The statistic of J over the draws: mean, p95 or max (with --montecarlo).
    #[arg(long)]
    statistic: Option<Statistic>,
    /// J of a failed run (default: +inf, a candidate with a failed run is never accepted).
    #[arg(long)]
    failure_cost: Option<f64>,
    /// Budget of closed-loop evaluations (the start counts).
    #[arg(long, default_value_t = DEFAULT_MAX_EVALUATIONS)]
    max_evaluations: usize,
    /// Optional wall-time budget, s (makes the result depend on the machine's speed).
    #[arg(long)]
    max_time: Option<f64>,
    /// Override the duration of every run, s.
    #[arg(long)]
    duration: Option<f64>,
    /// Override `[metrics] w_du` (the chattering weight of J) of every run.
    #[arg(long)]
    w_du: Option<f64>,
    /// Poll method: opportunistic (MATLAB's default) or complete.
    #[arg(long, value_enum, default_value_t = PollArg::Opportunistic)]
    polling: PollArg,
    /// Evaluate every candidate to the end (no early abort; same result, slower).
    #[arg(long)]
    no_early_abort: bool,
    /// Output folder: tuned_*.fis, table.txt, history.csv, convergence.png, surface_*.png/csv,
    /// summary.json.
    #[arg(long)]
    out: PathBuf,
}

/// `--polling`.
#[derive(Clone, Copy, ValueEnum)]
enum PollArg {
    /// Stop polling at the first improving point.
    Opportunistic,
    /// Evaluate the whole poll set and move to its best point.
    Complete,
}

pub fn run(args: TuneArgs) -> anyhow::Result<ExitCode> {
    signals::install();

    let template = match (&args.controller, args.system) {
        (Some(name), _) => Template::Named(name.clone()),
        (None, Some(system)) => Template::WithSystems(system),
        (None, None) => Template::Default,
    };
    let mut setup = match &args.config {
        Some(path) => TuneSetup::load_controller(path, &template)
            .with_context(|| format!("config {}", path.display()))?,
        None => TuneSetup::paper_with(&template).context("the bundled paper experiment")?,
    };
    if let Some(choice) = setup.template_choice() {
        eprintln!("{choice}");
    }
    if let Some(d) = args.duration {
        setup.set_duration(d).context("--duration")?;
    }
    if let Some(w) = args.w_du {
        setup.set_w_du(w).context("--w-du")?;
    }
    let max_time = args
        .max_time
        .map(TuneOptions::max_time_from_seconds)
        .transpose()
        .map_err(|e| match e {
            TuneError::InvalidOption { reason, .. } => anyhow::anyhow!("--max-time: {reason}"),
            e => e.into(),
        })?;
    if args.max_evaluations == 0 {
        anyhow::bail!("--max-evaluations must be at least 1");
    }
    let system = match args.system.or(setup.own_system()) {
        Some(s) => s,
        None => anyhow::bail!(
            "controller `{}` has no fuzzy systems: pass --system alpha|gamma|both",
            setup.controller_name()
        ),
    };
    let mut inputs: Vec<(&str, PathBuf)> = Vec::new();
    if let Some(config) = &args.config {
        // What this tuning writes: the files of the systems it tunes, and the rest.
        let other = match system.name() {
            "alpha" => "gamma",
            "gamma" => "alpha",
            _ => "none",
        };
        let writes: Vec<&str> = TUNE_OUTPUTS
            .into_iter()
            .filter(|n| !n.contains(other))
            .chain([TUNE_MANIFEST])
            .collect();
        inputs.push(("--config", config.clone()));
        inputs.extend(
            fis_inputs(config)
                .into_iter()
                .map(|f| ("config's system", f)),
        );
        let inputs: Vec<(&str, &std::path::Path)> =
            inputs.iter().map(|(k, p)| (*k, p.as_path())).collect();
        crate::cli::folder_holds_no_input(&args.out, &writes, &inputs)?;
    }
    let _lock = crate::cli::lock_out(&args.out)?;
    let _clean = signals::clean_stop();
    if args.statistic.is_some() && args.montecarlo.is_none() {
        anyhow::bail!("--statistic needs --montecarlo N");
    }
    let montecarlo = args.montecarlo.map(|draws| Robust {
        draws,
        statistic: args.statistic.unwrap_or_default(),
    });
    let options = TuneOptions {
        system,
        scenario: args.scenario,
        start: args.start,
        ranges: args.ranges,
        montecarlo,
        failure_cost: args.failure_cost.unwrap_or(f64::INFINITY),
        max_evaluations: args.max_evaluations,
        max_time,
        polling: match args.polling {
            PollArg::Opportunistic => Polling::Opportunistic,
            PollArg::Complete => Polling::Complete,
        },
        early_abort: !args.no_early_abort,
    };
    let progress = crate::cli::sim::Progress::new(
        options.max_evaluations as u64,
        "tune {prefix} [{bar:40}] {pos}/{len} evaluations {elapsed_precise} {msg}",
        "",
        &format!("tune {}", options.system.name()),
        "evaluations (at most)",
    )?
    .with_deadline(options.max_time);
    let bar = progress.bar();
    bar.set_prefix(options.system.name());
    let outcome = tune(&setup, &options, &mut |r: &IterationRecord| {
        progress.set_position(r.evaluations as u64);
        bar.set_message(format!(
            "iteration {}  best J {:.6}  mesh {}",
            r.iteration, r.best_cost, r.mesh_size
        ));
    })
    .context("tuning")?;
    bar.finish_and_clear();
    let inputs: Vec<PathBuf> = inputs.into_iter().map(|(_, p)| p).collect();
    let (files, figures) =
        write_tuning_outputs(&outcome, &args.out, &inputs).map_err(anyhow::Error::msg)?;

    print_report(&outcome, &files, &figures)?;
    let experiment = match &args.config {
        Some(path) => is_experiment_file(path)?,
        None => true,
    };
    let lines = config_lines(&files.fis, experiment.then(|| setup.controller_name()))?;
    outln!("{lines}")?;
    if let Some(sig) = outcome.interrupted().or(signals::received()) {
        eprintln!(
            "interrupted by {}: the best point found so far is written, marked interrupted in {}",
            signals::name(sig),
            files.summary.display()
        );
        return Ok(ExitCode::from(signals::EXIT_INTERRUPTED));
    }
    Ok(ExitCode::SUCCESS)
}

/// Prints the tables, the costs and the files written.
fn print_report(
    outcome: &TuneOutcome,
    files: &TuneFiles,
    figures: &TuningFigures,
) -> std::io::Result<()> {
    {
        use std::io::Write as _;
        write!(std::io::stdout().lock(), "{}", format_tables(outcome))?;
    }
    let r = &outcome.result;
    let over = match outcome.options.montecarlo {
        Some(m) => format!(" ({} of J over {} draws)", m.statistic.name(), m.draws),
        None => String::new(),
    };
    if outcome.start_cost.is_finite() {
        outln!(
            "J{over} on {}: start {:.6} -> tuned {:.6} ({:+.2} %)",
            outcome.scenarios.join(" + "),
            outcome.start_cost,
            r.best_cost,
            100.0 * (r.best_cost / outcome.start_cost - 1.0)
        )?;
    } else {
        outln!(
            "J on {}: unknown, the start point's evaluation was cut short ({})",
            outcome.scenarios.join(" + "),
            outcome.stop_description()
        )?;
    }
    outln!(
        "{} evaluations, {} iterations in {:.2} s ({:.1} evaluations/s); stopped: {}",
        r.evaluations,
        r.iterations,
        r.elapsed.as_secs_f64(),
        outcome.evaluations_per_second(),
        outcome.stop_description()
    )?;
    for s in &outcome.per_scenario {
        outln!(
            "  {:<12} {:<10} J start {:.6}  tuned {:.6}",
            s.scenario,
            if s.tuned_on { "(tuned)" } else { "(check)" },
            s.start_cost,
            s.tuned_cost
        )?;
    }
    for f in &files.fis {
        outln!("wrote {}", f.display())?;
    }
    outln!(
        "wrote {}, {}, {}, {} and {} surface files",
        files.table.display(),
        files.history.display(),
        figures.convergence.display(),
        files.summary.display(),
        figures.surfaces.len()
    )?;
    Ok(())
}

/// Whether the config file `path` is an experiment (it has `[[scenario]]` or
/// `[[controllers]]`), as [`TuneSetup::load`] tells them apart.
fn is_experiment_file(path: &std::path::Path) -> anyhow::Result<bool> {
    let text = stewart_config::input::read_text(path, "config")?;
    let table = stewart_config::component::parse_toml(&text)?;
    Ok(table.contains_key("scenario") || table.contains_key("controllers"))
}

/// The config lines that run the tuned systems `fis` (`tuned_alpha.fis`, `tuned_gamma.fis`,
/// absolute paths): the scheduler table of a run config's `[controller]`, or with
/// `controller` the one of that `[[controllers]]` entry of an experiment, with a comment
/// line that says where they go.
pub(crate) fn config_lines(fis: &[PathBuf], controller: Option<&str>) -> anyhow::Result<String> {
    let mut keys = Vec::new();
    for f in fis {
        let name = f.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        let key = match name {
            "tuned_alpha.fis" => "alpha_fis",
            "tuned_gamma.fis" => "gamma_fis",
            _ => continue,
        };
        let path = std::path::absolute(f)
            .with_context(|| format!("the absolute path of {}", f.display()))?;
        let value = toml::Value::String(path.display().to_string());
        keys.push(format!("{key} = {value}"));
    }
    let replaced: Vec<&str> = keys
        .iter()
        .map(|k| k.split('_').next().unwrap_or_default())
        .collect();
    let instead = replaced
        .iter()
        .map(|g| format!("{g}_fis, {g}_table or {g}"))
        .collect::<Vec<_>>()
        .join("; ");
    let (place, header) = match controller {
        Some(name) => (
            format!(
                "in the [[controllers]] entry name = {}",
                toml::Value::String(name.into())
            ),
            "[controllers.controller.scheduler]",
        ),
        None => ("in the run config".to_string(), "[controller.scheduler]"),
    };
    Ok(format!(
        "# the tuned systems, {place} (in place of its scheduler's {instead}):\n{header}\ntype = \"fuzzy\"\n{}",
        keys.join("\n")
    ))
}
