//! The `stewart` command line: parses, calls the library crates, prints.

mod cli;

use clap::{Parser, Subcommand};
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
    Ik(cli::kinematics::IkArgs),
    /// Forward kinematics: the pose that has the given leg lengths (Newton-Raphson).
    Fk(cli::kinematics::FkArgs),
    /// Fuzzy inference systems: evaluate, show, plot and export MATLAB .fis files.
    #[command(subcommand)]
    Fis(cli::fis::FisCommand),
    /// One closed-loop run of a config; writes DIR/trajectory.csv and figures.
    Simulate(cli::sim::SimulateArgs),
    /// A matrix of scenarios x controllers from a config, run in parallel.
    Experiment(cli::sim::ExperimentArgs),
    /// The paper's experiment: 4 controllers x 2 disturbance scenarios, figures and metrics.
    Paper(cli::sim::PaperArgs),
    /// Tune the rule consequents of the alpha and/or Gamma systems by pattern search.
    Tune(cli::tune::TuneArgs),
    /// Run the plant as a process that talks to a controller over iceoryx2.
    Plant(cli::process::PlantArgs),
    /// Run the controller as a process that talks to a plant over iceoryx2.
    Controller(cli::process::ControllerArgs),
    /// Start plant and controller processes, supervise them and summarise the run.
    Deploy(cli::process::DeployArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Ik(args) => cli::kinematics::run_ik(args),
        Command::Fk(args) => cli::kinematics::run_fk(args),
        Command::Fis(cmd) => cli::fis::run(cmd),
        Command::Simulate(args) => cli::sim::run_simulate(args),
        Command::Experiment(args) => cli::sim::run_experiment_cmd(args),
        Command::Paper(args) => cli::sim::run_paper(args),
        Command::Tune(args) => cli::tune::run(args),
        Command::Plant(args) => cli::process::run_plant(args),
        Command::Controller(args) => cli::process::run_controller(args),
        Command::Deploy(args) => cli::process::run_deploy(args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}
