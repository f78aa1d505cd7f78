//! `stewart plant`, `stewart controller` and `stewart deploy`: the processes of SPEC §7.

use anyhow::Context;
use clap::{Args, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;
use stewart_runtime::config::{Mode, RunConfig, Wait};
use stewart_runtime::ipc::supervisor::{describe, read_latency_csv};
use stewart_runtime::ipc::{DeployPlan, Overrides, Settings};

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
}

/// Flags shared by the three commands; each overrides the config's `[runtime]` table.
#[derive(Args)]
struct Common {
    /// Run config (TOML, SPEC §8); plant and controller must use the same one.
    #[arg(long)]
    config: PathBuf,
    /// Lockstep or realtime (default: `[runtime] mode`).
    #[arg(long, value_enum)]
    mode: Option<ModeArg>,
    /// Event or spin wake-ups (default: `[runtime] wait`).
    #[arg(long, value_enum)]
    wait: Option<WaitArg>,
    /// Instance name in the iceoryx2 service names (default: `[runtime] instance`).
    #[arg(long)]
    instance: Option<String>,
    /// Run plant and controller under SCHED_FIFO at this priority (1-99; needs root).
    #[arg(long, value_parser = clap::value_parser!(i32).range(1..=99))]
    priority: Option<i32>,
    /// Seconds to wait for the other side before giving up.
    #[arg(long, default_value_t = 10.0, value_parser = parse_seconds)]
    timeout: f64,
}

fn parse_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number of seconds")),
    }
}

impl Common {
    fn load(&self) -> anyhow::Result<(RunConfig, Settings)> {
        let cfg = RunConfig::load(&self.config)
            .with_context(|| format!("loading {}", self.config.display()))?;
        let overrides = Overrides {
            mode: self.mode.map(|m| match m {
                ModeArg::Lockstep => Mode::Lockstep,
                ModeArg::Realtime => Mode::Realtime,
            }),
            wait: self.wait.map(|w| match w {
                WaitArg::Event => Wait::Event,
                WaitArg::Spin => Wait::Spin,
            }),
            instance: self.instance.clone(),
            priority: self.priority,
        };
        let settings = Settings::resolve(&cfg, &overrides)?;
        Ok((cfg, settings))
    }

    fn timeout(&self) -> Duration {
        Duration::from_secs_f64(self.timeout)
    }
}

/// `stewart plant`.
#[derive(Args)]
pub struct PlantArgs {
    #[command(flatten)]
    common: Common,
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
    /// Output folder of the plant: trajectory.csv (and latency.csv in realtime).
    #[arg(long)]
    out: PathBuf,
}

/// Runs the plant process.
pub fn run_plant(args: PlantArgs) -> anyhow::Result<ExitCode> {
    let (cfg, settings) = args.common.load()?;
    let report =
        stewart_runtime::ipc::run_plant(&cfg, &settings, &args.out, args.common.timeout())?;
    if report.cleaned > 0 {
        eprintln!(
            "plant: removed the stale resources of {} dead node(s)",
            report.cleaned
        );
    }
    println!(
        "plant: {} of {} steps -> {}",
        report.rows,
        report.steps,
        report.log.display()
    );
    if let Some(stats) = &report.realtime {
        println!("{}", stats.summary());
        println!(
            "plant: statistics -> {}",
            args.out.join("latency.csv").display()
        );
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
pub fn run_controller(args: ControllerArgs) -> anyhow::Result<ExitCode> {
    let (cfg, settings) = args.common.load()?;
    let report = stewart_runtime::ipc::run_controller(&cfg, &settings, args.common.timeout())?;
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

fn print_summary(out: &Path, report: &stewart_runtime::ipc::DeployReport) {
    println!("deploy summary:");
    println!("  plant:      {}", describe(&report.plant));
    println!("  controller: {}", describe(&report.controller));
    println!("  restarts:   {}", report.restarts);
    if report.controller_failed {
        println!("  the controller failed and was not restarted");
    }
    if let Some(sig) = report.interrupted {
        println!("  stopped by signal {sig}");
    }
    println!("  log:        {}", out.join("trajectory.csv").display());
    if let Some(rows) = read_latency_csv(out) {
        println!(
            "  realtime statistics ({}):",
            out.join("latency.csv").display()
        );
        for (metric, value) in rows {
            println!("    {metric:<18} {value}");
        }
    }
}

/// Runs plant and controller under supervision.
pub fn run_deploy(args: DeployArgs) -> anyhow::Result<ExitCode> {
    let (_cfg, settings) = args.common.load()?;
    let plan = DeployPlan {
        exe: std::env::current_exe().context("locating the stewart executable")?,
        config: args.common.config.clone(),
        out: args.out.clone(),
        timeout: args.common.timeout(),
    };
    let report = stewart_runtime::ipc::deploy(&plan, &settings)?;
    print_summary(&args.out, &report);
    Ok(if report.success() {
        ExitCode::SUCCESS
    } else if report.interrupted.is_some() {
        ExitCode::from(INTERRUPTED)
    } else {
        ExitCode::FAILURE
    })
}
