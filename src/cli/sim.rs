//! (being written in this session)
use std::process::ExitCode;
#[derive(clap::Args)]
pub struct SimulateArgs {}
#[derive(clap::Args)]
pub struct ExperimentArgs {}
#[derive(clap::Args)]
pub struct PaperArgs {}
pub fn run_simulate(_: SimulateArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
pub fn run_experiment(_: ExperimentArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
pub fn run_paper(_: PaperArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
