//! (being written in this session)
use std::process::ExitCode;
#[derive(clap::Args)]
pub struct PlantArgs {}
#[derive(clap::Args)]
pub struct ControllerArgs {}
#[derive(clap::Args)]
pub struct DeployArgs {}
pub fn run_plant(_: PlantArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
pub fn run_controller(_: ControllerArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
pub fn run_deploy(_: DeployArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
