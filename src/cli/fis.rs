//! (being written in this session)
use std::process::ExitCode;
#[derive(clap::Subcommand)]
pub enum FisCommand {
    Show,
}
pub fn run(_: FisCommand) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
