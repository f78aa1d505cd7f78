//! `stewart identify`, `stewart calibrate` and `stewart calibration-data`: fitting the model to
//! the machine (SPEC §11).

use crate::cli::outln;
use anyhow::{Context, bail};
use clap::Args;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use stewart_config::config::RunConfig;
use stewart_identify::data::{MAX_POSES, read_log, read_poses};
use stewart_identify::model_file::{geometry_toml, physical_model_toml, truth_toml};
use stewart_identify::synthetic::{SyntheticSpec, poses_csv, synthetic_poses};
use stewart_identify::{IdentifyOptions, calibrate, identify};
use stewart_kinematics::Geometry;

/// `stewart identify`.
#[derive(Args)]
pub struct IdentifyArgs {
    /// Trajectory log(s) of an exciting run (repeatable).
    #[arg(long = "log", required = true)]
    logs: Vec<PathBuf>,
    /// The run config whose geometry, gravity and friction velocity scale the logs used.
    #[arg(long)]
    config: PathBuf,
    /// Where to write the identified model: `[nominal]` the physically consistent body,
    /// `[report]` and `[report.unconstrained]` the least-squares estimate.
    #[arg(long)]
    out: PathBuf,
    /// Also identify the viscous and Coulomb friction of every leg.
    #[arg(long)]
    friction: bool,
    /// Use the controller's estimates (`qhat_`, `qdhat_`) instead of the true state.
    #[arg(long)]
    estimated: bool,
    /// Weighted least squares: each wrench component divided by its residual spread.
    #[arg(long)]
    weighted: bool,
    /// Control periods averaged into one equation (default 1; 100 with --estimated).
    #[arg(long)]
    average: Option<usize>,
    /// Log(s) held out of the fit: their relative residual is printed (repeatable).
    #[arg(long = "validate")]
    validate: Vec<PathBuf>,
    /// Singular-value ratio below which a direction counts as unidentifiable.
    #[arg(long, default_value_t = 1e-5)]
    rank_tolerance: f64,
}

/// `stewart calibrate`.
#[derive(Args)]
pub struct CalibrateArgs {
    /// Poses and encoder lengths: columns x,y,z,phi,theta,psi,l1..l6.
    #[arg(long)]
    data: PathBuf,
    /// The run config whose geometry is the starting point.
    #[arg(long)]
    config: PathBuf,
    /// Where to write the calibrated `[plant]` geometry.
    #[arg(long)]
    out: PathBuf,
}

/// `stewart calibration-data`: synthetic calibration data from a perturbed geometry.
#[derive(Args)]
pub struct CalibrationDataArgs {
    /// The run config whose geometry is perturbed.
    #[arg(long)]
    config: PathBuf,
    /// Where to write the poses (CSV: x,y,z,phi,theta,psi,l1..l6).
    #[arg(long)]
    out: PathBuf,
    /// Where to write the hidden truth (`[plant]` anchors and offsets), for comparison.
    #[arg(long)]
    truth: Option<PathBuf>,
    /// Number of poses.
    #[arg(long, default_value_t = 200)]
    poses: usize,
    /// Standard deviation of every anchor coordinate's and offset's perturbation, m.
    #[arg(long, default_value_t = 1e-3)]
    perturbation: f64,
    /// Standard deviation of the encoder noise, m.
    #[arg(long, default_value_t = 1e-6)]
    noise: f64,
    /// Seed of the random stream.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// A data file (log or poses) opened for streaming; errors name the file.
fn open_data(path: &Path) -> anyhow::Result<std::io::BufReader<std::fs::File>> {
    let file =
        stewart_config::input::open_input(path).with_context(|| format!("{}", path.display()))?;
    Ok(std::io::BufReader::new(file))
}

/// Writes `text` to `path`, creating its parent folder first (as `simulate --out` does).
fn write_output(path: &Path, text: &str) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// `path` made absolute, its folder resolved through links where it exists, so that two
/// spellings of one file compare equal.
fn resolved(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    match (absolute.parent(), absolute.file_name()) {
        (Some(dir), Some(name)) => dir
            .canonicalize()
            .map(|d| d.join(name))
            .unwrap_or(absolute.clone()),
        _ => absolute,
    }
}

/// What identification and calibration take from a run config's plant.
struct PlantFacts {
    geometry: Geometry,
    dt: f64,
    gravity: f64,
    mass: f64,
    velocity_scale: f64,
    leg_offsets: [f64; 6],
}

/// The plant's geometry, gravity, mass, friction velocity scale and encoder offsets.
fn plant_of(config: &Path) -> anyhow::Result<PlantFacts> {
    let run = RunConfig::load(config).with_context(|| format!("{}", config.display()))?;
    let parts = run
        .components()
        .with_context(|| format!("{}", config.display()))?;
    let model = parts.plant.model;
    let hardware = parts.plant.hardware;
    let velocity_scale = hardware
        .actuated
        .map(|a| a.friction().velocity_scale())
        .unwrap_or(stewart_dynamics::DEFAULT_VELOCITY_SCALE);
    Ok(PlantFacts {
        geometry: model.geometry().clone(),
        dt: run.simulation.dt,
        gravity: model.params().gravity,
        mass: model.params().mass,
        velocity_scale,
        leg_offsets: hardware.leg_offsets,
    })
}

/// Largest difference between a log's time step and the config's dt, s.
const DT_TOLERANCE: f64 = 1e-9;

/// Refuses a log whose `t` is not evenly spaced at `dt` (rows missing, or `[log] every > 1`):
/// the equations of consecutive periods would span the gap. Names the first gap.
fn evenly_spaced(log: &stewart_identify::data::LogData, dt: f64) -> anyhow::Result<()> {
    for k in 1..log.t.len() {
        let step = log.t[k] - log.t[k - 1];
        if (step - dt).abs() > DT_TOLERANCE {
            let missing = step / dt - 1.0;
            bail!(
                "{}:{}: t = {} follows t = {} (line {}), a step of {step:e} s, not the config's dt = {dt} s{}; identification needs every control period in order: give a log written with [log] every = 1 and no rows missing",
                log.name,
                log.lines[k],
                log.t[k],
                log.t[k - 1],
                log.lines[k - 1],
                if missing > 0.5 {
                    format!(" (about {:.0} rows missing)", missing)
                } else {
                    String::new()
                }
            );
        }
    }
    Ok(())
}

/// True unless the file at `path` is a regular file with bytes whose last is not a line end.
fn ends_with_newline(path: &Path) -> bool {
    use std::io::{Read, Seek, SeekFrom};
    let Ok(mut file) = stewart_config::input::open_input(path) else {
        return true;
    };
    match file.metadata() {
        Ok(m) if m.is_file() && m.len() > 0 => {}
        _ => return true,
    }
    let mut last = [0u8; 1];
    file.seek(SeekFrom::End(-1)).is_err() || file.read_exact(&mut last).is_err() || last[0] == b'\n'
}

/// Runs `stewart identify`.
pub fn run_identify(args: IdentifyArgs) -> anyhow::Result<ExitCode> {
    if !(args.rank_tolerance.is_finite() && args.rank_tolerance > 0.0 && args.rank_tolerance < 1.0)
    {
        bail!(
            "--rank-tolerance must be in (0, 1), got {}",
            args.rank_tolerance
        );
    }
    let mut inputs: Vec<(&str, &Path)> = vec![("--config", &args.config)];
    inputs.extend(args.logs.iter().map(|p| ("--log", p.as_path())));
    inputs.extend(args.validate.iter().map(|p| ("--validate", p.as_path())));
    crate::cli::not_an_input(("--out", &args.out), &inputs)?;
    for (i, a) in args.logs.iter().enumerate() {
        for b in &args.logs[..i] {
            if stewart_sim::outputs::same_file(a, b) {
                bail!(
                    "--log {} and --log {} are the same file: a log given twice would count its equations twice and understate the standard errors",
                    b.display(),
                    a.display()
                );
            }
        }
    }
    let plant = plant_of(&args.config)?;
    let geometry = plant.geometry;
    let average = args.average.unwrap_or(if args.estimated { 100 } else { 1 });
    if average == 0 || average > 10_000 {
        bail!("--average must be in 1..=10000, got {average}");
    }
    let options = IdentifyOptions {
        friction: args.friction,
        estimated: args.estimated,
        weighted: args.weighted,
        gravity: plant.gravity,
        velocity_scale: plant.velocity_scale,
        average,
        rank_tolerance: args.rank_tolerance,
        typical_mass: plant.mass,
    };
    let read = |paths: &[PathBuf]| -> anyhow::Result<Vec<_>> {
        paths
            .iter()
            .map(|p| {
                Ok(read_log(
                    open_data(p)?,
                    &p.display().to_string(),
                    args.estimated,
                )?)
            })
            .collect()
    };
    let logs = read(&args.logs)?;
    for log in &logs {
        evenly_spaced(log, plant.dt)?;
    }
    let id = identify(&logs, &geometry, &options)?;
    outln!(
        "{} equations from {} control periods of {} log(s){}",
        id.equations,
        id.periods,
        logs.len(),
        if args.weighted { ", weighted" } else { "" }
    )?;
    outln!("{:<8} {:>14} {:>12}", "param", "estimate", "std error")?;
    for ((n, v), se) in id.names.iter().zip(&id.estimate).zip(&id.std_error) {
        outln!("{n:<8} {v:>14.6e} {se:>12.2e}")?;
    }
    outln!(
        "condition number (regressor scaled by typical parameter magnitudes): {:.3e}",
        id.condition_number
    )?;
    outln!(
        "relative residual: {:.3e}, residual RMS: {:.3e}",
        id.relative_residual,
        id.residual_rms
    )?;
    match (&id.body, &id.physical) {
        (_, Ok(p)) if p.projected => {
            let (m, body) = &p.body;
            let c = body.com_offset;
            outln!(
                "the least-squares estimate is not a body ({}); the nearest body: mass {m:.6} kg, com_offset [{:.6e}, {:.6e}, {:.6e}] m (residual norm {:.3e})",
                id.body.as_ref().err().map_or("", String::as_str),
                c.x,
                c.y,
                c.z,
                p.residual_norm
            )?;
            if !args.friction {
                eprintln!(
                    "warning: the body was moved to the nearest physical one; if the legs have friction, identify it too (--friction)"
                );
            }
        }
        (Ok((m, body)), _) => {
            let c = body.com_offset;
            outln!(
                "mass {m:.6} kg, com_offset [{:.6e}, {:.6e}, {:.6e}] m",
                c.x,
                c.y,
                c.z
            )?;
        }
        _ => {}
    }
    for w in &id.warnings {
        eprintln!("warning: {w}");
    }
    if !args.validate.is_empty() {
        let held_out = read(&args.validate)?;
        for log in &held_out {
            evenly_spaced(log, plant.dt)?;
        }
        let r = stewart_identify::dynamic::validation_residual(
            &held_out,
            &geometry,
            &options,
            &id.estimate,
        )?;
        outln!(
            "validation relative residual ({} log(s) not fitted): {r:.3e}",
            held_out.len()
        )?;
    }
    let sources: Vec<String> = args.logs.iter().map(|p| p.display().to_string()).collect();
    let text = physical_model_toml(&id, &sources).map_err(|e| {
        let hint = if args.friction {
            ""
        } else {
            "; if the legs have friction, identify it too (--friction)"
        };
        anyhow::anyhow!(
            "{e}; no model written (relative residual {:.2e}{hint})",
            id.relative_residual
        )
    })?;
    write_output(&args.out, &text)?;
    outln!("wrote {}", args.out.display())?;
    Ok(ExitCode::SUCCESS)
}

/// Runs `stewart calibrate`.
pub fn run_calibrate(args: CalibrateArgs) -> anyhow::Result<ExitCode> {
    crate::cli::not_an_input(
        ("--out", &args.out),
        &[("--data", &args.data), ("--config", &args.config)],
    )?;
    let plant = plant_of(&args.config)?;
    let poses = read_poses(open_data(&args.data)?, &args.data.display().to_string())?;
    if !ends_with_newline(&args.data) {
        let line = poses.last().map_or(0, |p| p.line);
        eprintln!(
            "warning: {}:{line}: the last line has no line end; it may have been cut short by a torn write (check its values)",
            args.data.display()
        );
    }
    let cal = calibrate(&poses, &plant.geometry, &plant.leg_offsets)?;
    for &(line, leg, res, sigma) in cal.outliers.iter().take(20) {
        eprintln!(
            "warning: {}:{line}: leg {leg}'s residual {:.3} µm is {:.1} σ of its leg's residuals (σ = {:.3} µm): an outlier",
            args.data.display(),
            res * 1e6,
            res.abs() / sigma,
            sigma * 1e6
        );
    }
    if cal.outliers.len() > 20 {
        eprintln!("warning: {} more outliers", cal.outliers.len() - 20);
    }
    outln!(
        "{} poses, 42 parameters (a_i, b_i, delta_i per leg)",
        cal.poses
    )?;
    outln!(
        "RMS residual before: {:.3e} m, after: {:.3e} m",
        cal.rms_before,
        cal.rms_after
    )?;
    outln!(
        "{:<4} {:>28} {:>28} {:>22}",
        "leg",
        "a_i (frame A) ± se, mm",
        "b_i (platform) ± se, mm",
        "delta_i ± se, µm"
    )?;
    for i in 0..6 {
        let (a, b, se) = (
            cal.base_anchors[i],
            cal.platform_anchors[i],
            cal.std_error[i],
        );
        let fmt = |v: f64, s: f64| format!("{:.4}±{:.4}", v * 1e3, s * 1e3);
        outln!(
            "{:<4} {} {} {} | {} {} {} | {:.2}±{:.2}",
            i + 1,
            fmt(a.x, se[0]),
            fmt(a.y, se[1]),
            fmt(a.z, se[2]),
            fmt(b.x, se[3]),
            fmt(b.y, se[4]),
            fmt(b.z, se[5]),
            cal.leg_offsets[i] * 1e6,
            se[6] * 1e6
        )?;
    }
    let text = geometry_toml(&cal, &args.data.display().to_string());
    write_output(&args.out, &text)?;
    outln!("wrote {}", args.out.display())?;
    Ok(ExitCode::SUCCESS)
}

/// Runs `stewart calibration-data`.
pub fn run_calibration_data(args: CalibrationDataArgs) -> anyhow::Result<ExitCode> {
    if args.poses == 0 || args.poses > MAX_POSES {
        bail!("--poses must be in 1..={MAX_POSES}, got {}", args.poses);
    }
    if let Some(truth) = &args.truth {
        if resolved(truth) == resolved(&args.out) {
            bail!(
                "--truth {} is the --out file: the truth would overwrite the poses; give two different paths",
                truth.display()
            );
        }
    }
    crate::cli::not_an_input(("--out", &args.out), &[("--config", &args.config)])?;
    if let Some(truth) = &args.truth {
        crate::cli::not_an_input(("--truth", truth), &[("--config", &args.config)])?;
    }
    let geometry = plant_of(&args.config)?.geometry;
    let spec = SyntheticSpec {
        poses: args.poses,
        perturbation: args.perturbation,
        noise_std: args.noise,
        seed: args.seed,
        ..SyntheticSpec::default()
    };
    let (poses, truth) = synthetic_poses(&geometry, &spec).map_err(anyhow::Error::msg)?;
    write_output(&args.out, &poses_csv(&poses))?;
    outln!("wrote {} poses to {}", poses.len(), args.out.display())?;
    if let Some(path) = &args.truth {
        write_output(path, &truth_toml(&truth))?;
        outln!("wrote the truth to {}", path.display())?;
    }
    Ok(ExitCode::SUCCESS)
}
