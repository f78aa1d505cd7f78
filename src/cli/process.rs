//! `stewart plant`, `stewart controller` and `stewart deploy`: the processes of SPEC §7.

use crate::cli::outln;
use anyhow::Context;
use clap::{Args, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;
use stewart_config::config::{Clock, Mode, RunConfig, Wait};
use stewart_experiment::execute::write_tables;
use stewart_ipc::stats::{Histogram, LATENCY_CSV, RealtimeStats};
use stewart_ipc::supervisor::{ControllerProgram, describe};
use stewart_ipc::{DeployPlan, Overrides, Settings};
use stewart_sim::metrics::MetricsTable;
use stewart_sim::run_dir::{LOG, METRICS_CSV, METRICS_MD};

/// Exit code of a process stopped by Ctrl-C or SIGTERM (128 + SIGINT, the shell convention).
const INTERRUPTED: u8 = 130;

/// `--mode`.
#[derive(Clone, Copy, ValueEnum)]
enum ModeArg {
    /// The plant waits for the command of each step (identical to `simulate`).
    Lockstep,
    /// The plant runs on the wall clock and applies the newest command.
    Realtime,
}

/// `--wait`.
#[derive(Clone, Copy, ValueEnum)]
enum WaitArg {
    /// Sleep on iceoryx2 events.
    Event,
    /// Busy-spin (lowest latency, burns a core).
    Spin,
    /// Sleep on events until shortly before the next message is due, then poll.
    Hybrid,
}

/// `--clock`.
#[derive(Clone, Copy, ValueEnum)]
enum ClockArg {
    /// Sleep until shortly before each tick, then spin.
    Sleep,
    /// Spin between ticks (a core for the plant).
    Spin,
}

impl From<ClockArg> for Clock {
    fn from(c: ClockArg) -> Self {
        match c {
            ClockArg::Sleep => Clock::Sleep,
            ClockArg::Spin => Clock::Spin,
        }
    }
}

/// Flags shared by the three commands; each overrides the config's `[runtime]` table.
#[derive(Args)]
struct Common {
    /// Run config (TOML, SPEC §8); plant and controller must use the same one (required;
    /// `stewart controller` falls back on STEWART_CONFIG).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Lockstep or realtime (default: `[runtime] mode`).
    #[arg(long, value_enum)]
    mode: Option<ModeArg>,
    /// Event, spin or hybrid wake-ups (default: `[runtime] wait`).
    #[arg(long, value_enum)]
    wait: Option<WaitArg>,
    /// Instance name in the iceoryx2 service names (default: `[runtime] instance`;
    /// `stewart controller` falls back on STEWART_INSTANCE first).
    #[arg(long)]
    instance: Option<String>,
    /// Run plant and controller under SCHED_FIFO at this priority (1-99; needs root).
    #[arg(long, value_parser = clap::value_parser!(i32).range(1..=99))]
    priority: Option<i32>,
    /// Pin to a CPU: `N` for `plant` or `controller`; for `deploy` `P,C` puts the plant on
    /// CPU P and the controller on CPU C (one value pins both to it).
    #[arg(long, value_name = "N|P,C", value_delimiter = ',')]
    cpu: Vec<usize>,
    /// Seconds to wait for the other side before giving up.
    #[arg(long, default_value = "10", value_parser = parse_seconds)]
    timeout: Duration,
    /// Override `[simulation] duration`, s (deploy hands its `--soak` to both sides with it).
    #[arg(long, hide = true, value_parser = parse_duration)]
    duration: Option<f64>,
}

/// A positive, finite number of seconds for `--duration` and `--soak`.
fn parse_duration(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => stewart_config::input::seconds(v, "duration")
            .map(|_| v)
            .map_err(|e| e.message),
        _ => Err(format!("`{s}` is not a positive number of seconds")),
    }
}

/// A positive number of seconds, at most [`stewart_config::input::MAX_SECONDS`].
fn parse_seconds(s: &str) -> Result<Duration, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 => stewart_config::input::seconds(v, "--timeout").map_err(|e| e.message),
        _ => Err(format!("`{s}` is not a positive number of seconds")),
    }
}

impl Common {
    /// The `--config` path; `env` (for `stewart controller`: STEWART_CONFIG) stands in for
    /// a missing flag.
    fn config_path(&self) -> anyhow::Result<&Path> {
        match &self.config {
            Some(p) => Ok(p),
            None => anyhow::bail!("--config FILE is required"),
        }
    }

    /// Fills absent `--config` and `--instance` from STEWART_CONFIG and STEWART_INSTANCE
    /// (what `deploy --controller-command` hands its program), for `stewart controller`.
    fn fill_from_env(&mut self) -> anyhow::Result<()> {
        if self.config.is_none() {
            match std::env::var_os(stewart_ipc::supervisor::ENV_CONFIG) {
                Some(p) if !p.is_empty() => self.config = Some(PathBuf::from(p)),
                _ => anyhow::bail!(
                    "--config FILE is required (or STEWART_CONFIG naming the run config)"
                ),
            }
        }
        if self.instance.is_none() {
            if let Some(i) = std::env::var_os(stewart_ipc::supervisor::ENV_INSTANCE) {
                let i = i
                    .into_string()
                    .map_err(|i| anyhow::anyhow!("STEWART_INSTANCE {i:?} is not UTF-8 text"))?;
                if !i.is_empty() {
                    self.instance = Some(i);
                }
            }
        }
        Ok(())
    }

    fn load(&self) -> anyhow::Result<(RunConfig, Settings)> {
        self.load_with(None, None)
    }

    /// Checks that `--cpu` names at most `most` CPUs (`role` for the message).
    fn check_cpus(&self, role: &str, most: usize) -> anyhow::Result<()> {
        if self.cpu.len() > most {
            let form = if most == 1 { "N" } else { "N or P,C" };
            anyhow::bail!(
                "{role} --cpu takes {form}, got {} CPUs ({:?})",
                self.cpu.len(),
                self.cpu
            );
        }
        Ok(())
    }

    /// Loads the config and settings; a `soak` of S seconds runs realtime for S seconds.
    fn load_with(
        &self,
        soak: Option<f64>,
        clock: Option<ClockArg>,
    ) -> anyhow::Result<(RunConfig, Settings)> {
        let duration = soak.or(self.duration);
        let config = self.config_path()?;
        let context = || format!("loading {}", config.display());
        let cfg = RunConfig::load_with_duration(config, duration).with_context(context)?;
        let mode = match (soak, self.mode) {
            (Some(_), Some(ModeArg::Lockstep)) => {
                anyhow::bail!("--soak runs in realtime mode; it does not go with --mode lockstep")
            }
            (Some(_), _) => Some(Mode::Realtime),
            (None, m) => m.map(|m| match m {
                ModeArg::Lockstep => Mode::Lockstep,
                ModeArg::Realtime => Mode::Realtime,
            }),
        };
        let overrides = Overrides {
            mode,
            wait: self.wait.map(|w| match w {
                WaitArg::Event => Wait::Event,
                WaitArg::Spin => Wait::Spin,
                WaitArg::Hybrid => Wait::Hybrid,
            }),
            clock: clock.map(Clock::from),
            instance: self.instance.clone(),
            priority: self.priority,
            cpu: self.cpu.first().copied(),
            controller_cpu: self.cpu.last().copied(),
            duration,
        };
        let settings = Settings::resolve(&cfg, &overrides)?;
        Ok((cfg, settings))
    }

    fn timeout(&self) -> Duration {
        self.timeout
    }
}

/// `stewart plant`.
#[derive(Args)]
pub struct PlantArgs {
    #[command(flatten)]
    common: Common,
    /// The realtime clock between ticks: sleep then spin, or spin throughout (default:
    /// `[runtime] clock`).
    #[arg(long, value_enum)]
    clock: Option<ClockArg>,
    /// Output folder: trajectory.csv (and latency.csv in realtime).
    #[arg(long)]
    out: PathBuf,
}

/// `stewart controller`.
#[derive(Args)]
pub struct ControllerArgs {
    #[command(flatten)]
    common: Common,
}

/// `stewart deploy`.
#[derive(Args)]
pub struct DeployArgs {
    #[command(flatten)]
    common: Common,
    /// The plant's realtime clock between ticks: sleep then spin, or spin throughout
    /// (default: `[runtime] clock`).
    #[arg(long, value_enum)]
    clock: Option<ClockArg>,
    /// Output folder of the plant: trajectory.csv (and latency.csv in realtime).
    #[arg(long)]
    out: PathBuf,
    /// Start this program as the controller instead of `stewart controller`, e.g.
    /// "python3 examples/python-controller/controller.py". Run without a shell: the line is
    /// split at whitespace; '…' quotes literally, "…" quotes with \" and \\ escapes, and \
    /// escapes the next character outside quotes. The program finds the deployment in
    /// STEWART_INSTANCE, STEWART_CONFIG (absolute path), STEWART_MODE, STEWART_WAIT and
    /// STEWART_TIMEOUT, and is supervised (and restarted) like the built-in controller.
    #[arg(long, value_name = "CMD ARGS…", value_parser = parse_command_line)]
    controller_command: Option<CommandLine>,
    /// Soak test: run realtime for this many seconds (replaces `[simulation] duration`) and
    /// write the usual report: latency and jitter percentiles, late, missing and missed
    /// counts, the longest run of missed deadlines, and the latency histogram.
    #[arg(long, value_name = "SECONDS", value_parser = parse_duration)]
    soak: Option<f64>,
    /// Also write the run's recording, FILE.mcap (Foxglove) or FILE.rrd (Rerun), as
    /// `stewart record` does.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
}

/// A `--controller-command` split into the program and its arguments.
#[derive(Clone, Debug, PartialEq, Eq)]
struct CommandLine(Vec<String>);

/// Splits a command line into words the way a shell would for plain words and quotes
/// (no variables, globs or operators): see `--controller-command`.
fn parse_command_line(line: &str) -> Result<CommandLine, String> {
    let mut words = Vec::new();
    let mut word: Option<String> = None;
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        match c {
            c if c.is_whitespace() => words.extend(word.take()),
            '\'' => {
                let w = word.get_or_insert_with(String::new);
                loop {
                    match chars.next() {
                        Some('\'') => break,
                        Some(c) => w.push(c),
                        None => return Err("unterminated ' quote".to_string()),
                    }
                }
            }
            '"' => {
                let w = word.get_or_insert_with(String::new);
                loop {
                    match chars.next() {
                        Some('"') => break,
                        Some('\\') => match chars.next() {
                            Some(c @ ('"' | '\\')) => w.push(c),
                            Some(c) => {
                                w.push('\\');
                                w.push(c);
                            }
                            None => return Err("unterminated \" quote".to_string()),
                        },
                        Some(c) => w.push(c),
                        None => return Err("unterminated \" quote".to_string()),
                    }
                }
            }
            '\\' => match chars.next() {
                Some(c) => word.get_or_insert_with(String::new).push(c),
                None => return Err("a \\ at the end escapes nothing".to_string()),
            },
            c => word.get_or_insert_with(String::new).push(c),
        }
    }
    words.extend(word);
    if words.is_empty() {
        return Err("the command is empty".to_string());
    }
    Ok(CommandLine(words))
}

/// Runs the plant process.
pub fn run_plant(args: PlantArgs) -> anyhow::Result<ExitCode> {
    args.common.check_cpus("plant", 1)?;
    let (cfg, settings) = args.common.load_with(None, args.clock)?;
    crate::cli::folder_holds_no_input(
        &args.out,
        &crate::cli::RUN_FILES,
        &[("--config", args.common.config_path()?)],
    )?;
    // The folder of a deploy is held by the deploy, the plant's parent.
    // SAFETY: getppid(2) has no preconditions.
    let parent = unsafe { libc::getppid() } as u32;
    let _lock = stewart_sim::outputs::FolderLock::acquire_unless(&args.out, |h| h.pid == parent)
        .map_err(anyhow::Error::msg)?;
    let _clean = stewart_sim::signals::clean_stop();
    let report = stewart_ipc::run_plant(&cfg, &settings, &args.out, args.common.timeout())?;
    if report.cleaned > 0 {
        eprintln!(
            "plant: removed the stale resources of {} dead node(s)",
            report.cleaned
        );
    }
    outln!(
        "plant: {} of {} steps -> {}",
        report.rows,
        report.steps,
        report.log.display()
    )?;
    if let Some(stats) = &report.realtime {
        outln!("{}", stats.summary())?;
        outln!(
            "plant: statistics -> {}",
            args.out.join(LATENCY_CSV).display()
        )?;
    }
    Ok(match report.interrupted {
        Some(sig) => {
            eprintln!("plant: stopped by signal {sig}; the log holds the steps run");
            ExitCode::from(INTERRUPTED)
        }
        None => ExitCode::SUCCESS,
    })
}

/// Runs the controller process.
pub fn run_controller(mut args: ControllerArgs) -> anyhow::Result<ExitCode> {
    args.common.check_cpus("controller", 1)?;
    args.common.fill_from_env()?;
    let (cfg, settings) = args.common.load()?;
    let _clean = stewart_sim::signals::clean_stop();
    let report = stewart_ipc::run_controller(&cfg, &settings, args.common.timeout())?;
    Ok(match report.interrupted {
        Some(sig) => {
            eprintln!(
                "controller: stopped by signal {sig} after {} commands",
                report.commands
            );
            ExitCode::from(INTERRUPTED)
        }
        None => ExitCode::SUCCESS,
    })
}

fn print_summary(out: &Path, report: &stewart_ipc::DeployReport) -> std::io::Result<()> {
    outln!("deploy summary:")?;
    outln!("  plant:      {}", describe(&report.plant))?;
    outln!("  controller: {}", describe(&report.controller))?;
    outln!("  restarts:   {}", report.restarts)?;
    if report.controller_failed {
        outln!("  the controller failed and was not restarted")?;
    }
    if let Some(sig) = report.interrupted {
        outln!("  stopped by signal {sig}")?;
    }
    let log = out.join(LOG);
    match (&report.partial, log.is_file()) {
        (None, true) => outln!("  log:        {}", log.display())?,
        (Some(reason), true) => {
            outln!("  log:        {} (partial, see PARTIAL)", log.display())?;
            outln!("  partial:    {reason}")?;
        }
        (Some(reason), false) => {
            outln!("  log:        none written")?;
            outln!("  partial:    {reason}")?;
        }
        (None, false) => outln!("  log:        none written")?,
    }
    if let Some(stats) = &report.realtime {
        outln!(
            "  realtime statistics ({}):",
            out.join(LATENCY_CSV).display()
        )?;
        for (metric, value) in stats.rows() {
            // As latency.csv holds it: to the nanosecond.
            outln!("    {metric:<18} {}", (value * 1e3).round() / 1e3)?;
        }
    }
    Ok(())
}

/// The report of a deploy, like `simulate`'s: the metrics of the plant's log (every row, by
/// the run's own accumulator, marked incomplete for a partial log) in `metrics.md` and
/// `metrics.csv` with `simulate`'s labels (a lockstep deploy's `metrics.csv` is `simulate`'s),
/// the run's figures, and for a realtime run the latency histogram (`latency_histogram.png`)
/// from the statistics the supervisor handed over.
fn write_report(
    cfg: &RunConfig,
    out: &Path,
    realtime: Option<&RealtimeStats>,
) -> anyhow::Result<()> {
    let log = out.join(LOG);
    if !log.is_file() {
        return Ok(());
    }
    let result = stewart_sim::log_reader::replay(cfg, &log)
        .with_context(|| format!("reading back {}", log.display()))?;
    let mut table = MetricsTable::default();
    table.push("run", "controller", result.metrics);
    write_tables(&table, out)?;
    outln!("{}", table.to_terminal())?;
    let mut figures = crate::figures::closed_loop::plot_run(out, &result)?;
    if let Some(stats) = realtime {
        let us = |v: f64| {
            if v < 100.0 {
                format!("{v:.1}")
            } else {
                format!("{v:.0}")
            }
        };
        let l = &stats.latency;
        let note = format!(
            "p50 {}, p99 {}, p99.9 {}, max {} µs",
            us(l.p50),
            us(l.p99),
            us(l.p999),
            us(l.max)
        );
        let bins: Vec<(f64, f64, u64)> = stats
            .latency_histogram
            .counts
            .iter()
            .enumerate()
            .map(|(i, &n)| {
                let (lo, hi) = Histogram::edges(i);
                (lo, hi, n)
            })
            .collect();
        let png = out.join("latency_histogram.png");
        let budget_us = 0.5 * cfg.simulation.dt * 1e6;
        crate::figures::latency::plot_latency_histogram(&bins, budget_us, &note, &png)?;
        figures.push(png);
    }
    outln!(
        "report: {}, {} and {} figures",
        out.join(METRICS_MD).display(),
        out.join(METRICS_CSV).display(),
        figures.len()
    )?;
    Ok(())
}

/// Runs plant and controller under supervision.
pub fn run_deploy(args: DeployArgs) -> anyhow::Result<ExitCode> {
    args.common.check_cpus("deploy", 2)?;
    let (cfg, settings) = args.common.load_with(args.soak, args.clock)?;
    if let Some(rec) = &args.record {
        stewart_record::Format::of(rec).map_err(|e| anyhow::anyhow!("--record {e}"))?;
        crate::cli::not_an_input(
            ("--record", rec),
            &[("--config", args.common.config_path()?)],
        )?;
    }
    crate::cli::folder_holds_no_input(
        &args.out,
        &crate::cli::RUN_FILES,
        &[("--config", args.common.config_path()?)],
    )?;
    let _lock = crate::cli::lock_out(&args.out)?;
    let _clean = stewart_sim::signals::clean_stop();
    let plan = DeployPlan {
        exe: std::env::current_exe().context("locating the stewart executable")?,
        config: args.common.config_path()?.to_path_buf(),
        out: args.out.clone(),
        timeout: args.common.timeout(),
        controller: match args.controller_command {
            Some(CommandLine(argv)) => ControllerProgram::Command(argv),
            None => ControllerProgram::Builtin,
        },
    };
    let report = stewart_ipc::deploy(&plan, &settings)?;
    // The run's config beside its log, as `simulate` writes it (`animate` and `record` read
    // the geometry from it).
    stewart_experiment::experiment::write_config_table(&args.out, cfg.table(), &cfg.base_dir)?;
    print_summary(&args.out, &report)?;
    write_report(&cfg, &args.out, report.realtime.as_ref())?;
    if let (Some(rec), None) = (&args.record, report.interrupted) {
        let rows = crate::cli::record::record_run(&args.out, rec, 1, "--record")?;
        outln!("recording: {} ({rows} rows)", rec.display())?;
    }
    Ok(if report.success() {
        ExitCode::SUCCESS
    } else if report.interrupted.is_some() {
        ExitCode::from(INTERRUPTED)
    } else {
        ExitCode::FAILURE
    })
}

#[cfg(test)]
mod tests {
    use super::parse_command_line;

    fn words(line: &str) -> Vec<String> {
        parse_command_line(line).unwrap().0
    }

    #[test]
    fn a_command_line_splits_like_a_shell_for_words_and_quotes() {
        assert_eq!(
            words("  python3   ctl.py\t-v "),
            ["python3", "ctl.py", "-v"]
        );
        assert_eq!(
            words(r#"sh -c 'echo "$X" > f; exit 3'"#),
            ["sh", "-c", r#"echo "$X" > f; exit 3"#]
        );
        assert_eq!(
            words(r#"a "b c" "q\"x\\y\z" d\ e '' x''y"#),
            ["a", "b c", r#"q"x\y\z"#, "d e", "", "xy"]
        );
    }

    #[test]
    fn a_bad_command_line_is_refused_with_the_reason() {
        for (line, reason) in [
            ("", "empty"),
            ("   ", "empty"),
            ("sh -c 'echo", "unterminated '"),
            ("say \"hi", "unterminated \""),
            ("x \\", "escapes nothing"),
        ] {
            let err = parse_command_line(line).unwrap_err();
            assert!(err.contains(reason), "{line:?}: {err}");
        }
    }
}
