//! (being written in this session)
use std::process::ExitCode;
#[derive(clap::Args)]
pub struct TuneArgs {}
pub fn run(_: TuneArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
