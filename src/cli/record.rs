//! `stewart record`, and the `--record` of `simulate`, `experiment` and `deploy`: a run's
//! recording for Foxglove (`.mcap`) or Rerun (`.rrd`), SPEC §16.
//!
//! MCAP is written here ([`stewart_record::mcap`]). A `.rrd` is written by the Python
//! package's `stewart.record` with Rerun's own SDK: this command runs
//! `python3 -m stewart.record` (`STEWART_PYTHON` names another interpreter) on the same
//! run folder, which reads the same [`stewart_record::Recording`] through the package.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};

use anyhow::{Context, bail};
use clap::Args;
use stewart_record::{Format, Recording};

use super::outln;

/// Arguments of `stewart record`.
#[derive(Args)]
#[command(
    after_help = "An .mcap opens in Foxglove (File > Open local file); an .rrd opens \
     in the Rerun viewer (`rerun FILE.rrd`). Writing .rrd needs the Python package with \
     Rerun: pip install './crates/python[rerun]'."
)]
pub struct RecordArgs {
    /// The run folder (a run's trajectory.csv and config.toml, as simulate, experiment and
    /// deploy write them).
    #[arg(long)]
    run: PathBuf,
    /// The recording to write: FILE.mcap (MCAP with Foxglove schemas) or FILE.rrd (Rerun).
    #[arg(long)]
    out: PathBuf,
    /// Record every N-th row of the log (and its last row).
    #[arg(long, default_value_t = 1)]
    every: usize,
}

/// Runs `stewart record`.
pub fn run(args: RecordArgs) -> anyhow::Result<ExitCode> {
    let rows = record_run(&args.run, &args.out, args.every, "--out")?;
    outln!("recording: {} ({rows} rows)", args.out.display())?;
    Ok(ExitCode::SUCCESS)
}

/// The interpreter that writes `.rrd` files.
fn python() -> String {
    std::env::var("STEWART_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// Records the run folder `run` into `out` (its format by its extension); returns the
/// number of rows recorded.
/// `flag` names `out` in messages.
pub(crate) fn record_run(
    run: &Path,
    out: &Path,
    every: usize,
    flag: &str,
) -> anyhow::Result<usize> {
    let format = stewart_record::check_output(run, out, flag)?;
    match format {
        Format::Mcap => {
            let rec = Recording::from_run(run, every)?;
            stewart_record::mcap::write_mcap(&rec, out)?;
            Ok(rec.len())
        }
        Format::Rerun => record_rerun(run, out, every),
    }
}

/// Writes a `.rrd` through the Python package (see the module docs).
fn record_rerun(run: &Path, out: &Path, every: usize) -> anyhow::Result<usize> {
    let python = python();
    let output = Command::new(&python)
        .args(["-m", "stewart.record", "--run"])
        .arg(run)
        .arg("--out")
        .arg(out)
        .arg("--every")
        .arg(every.to_string())
        .stdin(Stdio::null())
        .output()
        .with_context(|| {
            format!(
                "writing {} needs Python with the stewart package and Rerun; starting {python} failed \
                 (STEWART_PYTHON names another interpreter)",
                out.display()
            )
        })?;
    let stderr = String::from_utf8_lossy(&output.stderr);
    if !output.status.success() {
        if stderr.contains("No module named 'stewart'")
            || stderr.contains("No module named 'rerun'")
            || stderr.contains("No module named stewart")
        {
            bail!(
                "writing {} (.rrd) uses Rerun's Python SDK through the stewart package, which {python} lacks: \
                 pip install './crates/python[rerun]' (rerun-sdk {}), or write .mcap instead",
                out.display(),
                RERUN_VERSION
            );
        }
        bail!(
            "{python} -m stewart.record failed ({}): {}",
            output.status,
            stderr.trim()
        );
    }
    let stdout = String::from_utf8_lossy(&output.stdout);
    // The module prints `rows N` on its last line.
    stdout
        .lines()
        .rev()
        .find_map(|l| l.strip_prefix("rows ")?.trim().parse().ok())
        .with_context(|| format!("{python} -m stewart.record printed no row count: {stdout}"))
}

/// The Rerun SDK version the package pins.
pub(crate) const RERUN_VERSION: &str = "0.46.1";

/// Records each of `runs` (run folders) into `NAME` inside it: an experiment's `--record`.
pub(crate) fn record_each(runs: &[PathBuf], name: &Path) -> anyhow::Result<usize> {
    check_name(name)?;
    for dir in runs {
        record_run(dir, &dir.join(name), 1, "--record")
            .with_context(|| format!("recording {}", dir.display()))?;
    }
    Ok(runs.len())
}

/// An experiment's `--record` is a file name written in each run's folder.
pub(crate) fn check_name(name: &Path) -> anyhow::Result<()> {
    if name.components().count() != 1 || name.file_name().is_none() {
        bail!(
            "--record {}: an experiment records each run into its own folder, so --record is a \
             file name (e.g. run.mcap), not a path",
            name.display()
        );
    }
    Format::of(name).map_err(|e| anyhow::anyhow!("--record {e}"))?;
    Ok(())
}
