//! The stock `stewart` command line as a library: [`main`] parses the process's arguments,
//! runs the subcommand and returns its exit code.
//!
//! A binary that links crates registering their own components (typetag) and calls
//! [`main`] gets every subcommand for them, e.g. `examples/custom-controller`'s
//! `stewart-custom`:
//!
//! ```no_run
//! fn main() -> std::process::ExitCode {
//!     stewart::cli::main()
//! }
//! ```
//!
//! `deploy` starts its plant and controller children from the running executable, so they
//! know the same components.
//!
//! One module per family of subcommands. Output policy: a reader that stops early (a closed
//! pipe, e.g. `stewart fis show F | head -1`) ends the command quietly with exit 0.

pub mod animate;
pub mod fis;
pub mod identify;
pub mod kinematics;
pub mod process;
pub mod record;
pub mod sim;
pub mod tune;

use clap::{Parser, Subcommand};
use std::ffi::OsString;
use std::process::ExitCode;

/// Fuzzy-enhanced sliding mode control of a 6-DoF Stewart-Gough platform.
#[derive(Parser)]
#[command(name = "stewart", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inverse kinematics: leg lengths, Jacobian condition number and stroke check of a pose.
    Ik(kinematics::IkArgs),
    /// Forward kinematics: the pose that has the given leg lengths (Newton-Raphson).
    Fk(kinematics::FkArgs),
    /// Fuzzy inference systems: evaluate, show, plot and export MATLAB .fis files.
    #[command(subcommand)]
    Fis(fis::FisCommand),
    /// One closed-loop run of a config; writes DIR/trajectory.csv and figures.
    Simulate(sim::SimulateArgs),
    /// A matrix of scenarios x controllers from a config, run in parallel.
    Experiment(sim::ExperimentArgs),
    /// Merge the shard folders of a Monte Carlo (experiment --shard K/N) into its files.
    Merge(sim::MergeArgs),
    /// The paper's experiment: 7 controllers x 2 disturbance scenarios, figures and metrics.
    Paper(sim::PaperArgs),
    /// Tune the rule consequents of the alpha and/or Gamma systems by pattern search.
    Tune(tune::TuneArgs),
    /// An animated GIF of the platform moving through a run's trajectory log.
    Animate(animate::AnimateArgs),
    /// A run's recording for Foxglove (.mcap) or Rerun (.rrd): the platform in 3D and its signals.
    Record(record::RecordArgs),
    /// Run the plant as a process that talks to a controller over iceoryx2.
    Plant(process::PlantArgs),
    /// Run the controller as a process that talks to a plant over iceoryx2.
    Controller(process::ControllerArgs),
    /// Start plant and controller processes, supervise them and summarise the run.
    Deploy(process::DeployArgs),
    /// Identify the payload's inertial parameters (and leg friction) from trajectory logs.
    Identify(identify::IdentifyArgs),
    /// Calibrate the anchors and encoder offsets from tracker poses and leg lengths.
    Calibrate(identify::CalibrateArgs),
    /// Write synthetic calibration data measured on a perturbed geometry.
    CalibrationData(identify::CalibrationDataArgs),
}

/// Runs the command line on the process's own arguments.
pub fn main() -> ExitCode {
    main_from(std::env::args_os())
}

/// Runs the command line on `args` (the first is the program name).
pub fn main_from<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout (exit 0), usage errors to stderr (exit 2).
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    // A signal outside a clean-stop section ends the command within a second.
    stewart_sim::signals::watchdog();
    let result = match cli.command {
        Command::Ik(args) => kinematics::run_ik(args),
        Command::Fk(args) => kinematics::run_fk(args),
        Command::Fis(cmd) => fis::run(cmd),
        Command::Simulate(args) => sim::run_simulate(args),
        Command::Experiment(args) => sim::run_experiment_cmd(args),
        Command::Merge(args) => sim::run_merge(args),
        Command::Paper(args) => sim::run_paper(args),
        Command::Tune(args) => tune::run(args),
        Command::Animate(args) => animate::run(args),
        Command::Record(args) => record::run(args),
        Command::Plant(args) => process::run_plant(args),
        Command::Controller(args) => process::run_controller(args),
        Command::Deploy(args) => process::run_deploy(args),
        Command::Identify(args) => identify::run_identify(args),
        Command::Calibrate(args) => identify::run_calibrate(args),
        Command::CalibrationData(args) => identify::run_calibration_data(args),
    };
    // The command is done: what is left (its message, the exit) is not cut short.
    std::mem::forget(stewart_sim::signals::clean_stop());
    match result {
        Ok(code) => code,
        Err(err) if is_broken_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {}", error_text(&err));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes joined by `: `, each cause stated once: a cause whose text the
/// message so far already ends with (an error that prints its own source) is not repeated.
fn error_text(err: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in err.chain() {
        let part = cause.to_string();
        if text.is_empty() {
            text = part;
        } else if !text.ends_with(&part) {
            text.push_str(": ");
            text.push_str(&part);
        }
    }
    text
}

/// True if the error comes from writing to a reader that went away.
fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// `println!` that returns an error instead of panicking when stdout is closed.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}
pub(crate) use outln;

/// Refuses an output file that is one of the command's inputs (see
/// [`stewart_sim::outputs::refuse_same`]).
pub(crate) fn not_an_input(
    output: (&str, &std::path::Path),
    inputs: &[(&str, &std::path::Path)],
) -> anyhow::Result<()> {
    stewart_sim::outputs::refuse_same(output, inputs).map_err(anyhow::Error::msg)
}

/// Refuses an output folder whose files `names` (at its top) include one of the inputs.
pub(crate) fn folder_holds_no_input(
    out: &std::path::Path,
    names: &[&str],
    inputs: &[(&str, &std::path::Path)],
) -> anyhow::Result<()> {
    for name in names {
        not_an_input(("--out", &out.join(name)), inputs)?;
    }
    Ok(())
}

/// Refuses an output folder that holds an input, at any depth, under a name the command
/// writes (an experiment's run folders).
pub(crate) fn tree_holds_no_input(
    out: &std::path::Path,
    names: &[&str],
    inputs: &[(&str, &std::path::Path)],
) -> anyhow::Result<()> {
    stewart_sim::outputs::refuse_inside("--out", out, names, inputs).map_err(anyhow::Error::msg)
}

/// Takes the lock of the output folder `out` (creating it): a second run into it fails at
/// once, naming the holder.
pub(crate) fn lock_out(out: &std::path::Path) -> anyhow::Result<stewart_sim::outputs::FolderLock> {
    stewart_sim::outputs::FolderLock::acquire(out).map_err(anyhow::Error::msg)
}

/// The files a run writes at the top of its folder.
pub(crate) const RUN_FILES: [&str; 7] = [
    stewart_sim::run_dir::CONFIG,
    stewart_sim::run_dir::LOG,
    stewart_sim::run_dir::PARTIAL,
    stewart_sim::run_dir::METRICS_MD,
    stewart_sim::run_dir::METRICS_CSV,
    stewart_sim::run_dir::LATENCY_CSV,
    stewart_sim::run_dir::LATENCY_HISTOGRAM_CSV,
];
