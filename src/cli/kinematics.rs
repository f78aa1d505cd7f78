//! (being written in this session)
use std::process::ExitCode;
#[derive(clap::Args)]
pub struct IkArgs {}
#[derive(clap::Args)]
pub struct FkArgs {}
pub fn run_ik(_: IkArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
pub fn run_fk(_: FkArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
