//! `stewart animate`: an animated GIF of the platform from a run's trajectory log.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use super::outln;
use crate::figures::animation::{AnimationOptions, MAX_FRAMES, default_config, write_animation};

/// Arguments of `stewart animate`.
#[derive(Args)]
#[command(after_help = format!(
    "The geometry comes from the run's config (default: config.toml beside the log). \
     An animation has at most {MAX_FRAMES} frames."
))]
pub struct AnimateArgs {
    /// Trajectory log of a run (its trajectory.csv).
    #[arg(long)]
    log: PathBuf,
    /// The GIF to write.
    #[arg(long)]
    out: PathBuf,
    /// Playback rate, frames per second (1 to 50).
    #[arg(long, default_value_t = 25.0)]
    fps: f64,
    /// Draw every N-th row of the log [default: the step that plays in real time at --fps].
    #[arg(long)]
    every: Option<usize>,
    /// The run's config, for the platform geometry [default: config.toml beside the log].
    #[arg(long)]
    config: Option<PathBuf>,
    /// Draw the reference pose as a dashed ghost.
    #[arg(long)]
    reference: bool,
    /// Colour scale of the leg forces spans ±this, N [default: max |tau_i| of the log].
    #[arg(long)]
    force_range: Option<f64>,
    /// A title in the top-left corner, e.g. the run's name.
    #[arg(long)]
    title: Option<String>,
}

/// Runs `stewart animate`.
pub fn run(args: AnimateArgs) -> anyhow::Result<ExitCode> {
    // The log first: a missing log is named as such, not as a missing config beside it.
    let log = stewart_config::input::open_input(&args.log)
        .with_context(|| format!("--log {}", args.log.display()))?;
    if !log.metadata().is_ok_and(|m| m.is_file()) {
        anyhow::bail!(
            "--log {}: not a regular file (a trajectory log is a file a run wrote)",
            args.log.display()
        );
    }
    drop(log);
    let mut inputs: Vec<(&str, &std::path::Path)> = vec![("--log", &args.log)];
    if let Some(c) = &args.config {
        inputs.push(("--config", c));
    }
    super::not_an_input(("--out", &args.out), &inputs)?;
    let config = args.config.unwrap_or_else(|| default_config(&args.log));
    let geometry = stewart_config::config::load_geometry(&config)
        .with_context(|| format!("reading the geometry from {}", config.display()))?;
    let options = AnimationOptions {
        fps: args.fps,
        every: args.every,
        reference: args.reference,
        force_range: args.force_range,
        title: args.title,
        ..AnimationOptions::default()
    };
    let info = write_animation(&args.log, &geometry, &options, &args.out)?;
    outln!(
        "animation: {} ({} frames of {}x{} px, every {} rows, {} ms per frame, forces ±{} N)",
        args.out.display(),
        info.frames,
        info.size.0,
        info.size.1,
        info.every,
        10 * info.delay as u32,
        info.force_range
    )?;
    if let Some(label) = &info.stopped {
        outln!("the run stopped early: its last frame is held and marked \"{label}\"")?;
    }
    Ok(ExitCode::SUCCESS)
}
