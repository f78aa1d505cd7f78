//! `stewart ik` and `stewart fk`: kinematics of the SPEC §2 platform from the command line.

use crate::cli::outln;
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;
use stewart_kinematics::{FkOptions, Geometry, StrokeWindow, Vector6, condition_number};

use stewart_smc::CHANNELS;

/// Parses six comma-separated finite numbers.
fn parse_six(text: &str) -> Result<[f64; 6], String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 6 {
        return Err(format!(
            "expected 6 comma-separated numbers, got {} in `{text}`",
            parts.len()
        ));
    }
    let mut out = [0.0; 6];
    for (i, part) in parts.iter().enumerate() {
        let v: f64 = part
            .parse()
            .map_err(|_| format!("item {} (`{part}`) is not a number", i + 1))?;
        if !v.is_finite() {
            return Err(format!("item {} (`{part}`) is not finite", i + 1));
        }
        out[i] = v;
    }
    Ok(out)
}

/// Arguments of `stewart ik`.
#[derive(clap::Args)]
pub struct IkArgs {
    /// Pose x,y,z,phi,theta,psi (m, rad), e.g. 0,0,0.25,0,0,0.
    #[arg(long, value_parser = parse_six, allow_hyphen_values = true)]
    pose: [f64; 6],
    /// Print {"legs":[...],"condition":c,"stroke":{...}} as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Take the geometry from the [plant] table of this config file (default: SPEC §2 geometry).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Shortest admissible leg for the stroke check, m.
    #[arg(long, default_value_t = StrokeWindow::PAPER.min)]
    stroke_min: f64,
    /// Longest admissible leg for the stroke check, m.
    #[arg(long, default_value_t = StrokeWindow::PAPER.max)]
    stroke_max: f64,
}

/// Arguments of `stewart fk`.
#[derive(clap::Args)]
pub struct FkArgs {
    /// Leg lengths l1,...,l6 (m).
    #[arg(long, value_parser = parse_six, allow_hyphen_values = true)]
    legs: [f64; 6],
    /// Initial guess x,y,z,phi,theta,psi for Newton-Raphson (default: the neutral pose 0,0,0.25,0,0,0).
    #[arg(long, value_parser = parse_six, allow_hyphen_values = true)]
    guess: Option<[f64; 6]>,
    /// Print {"pose":[...],"iterations":n,"residual":r} as JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Take the geometry from the [plant] table of this config file (default: SPEC §2 geometry).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Convergence tolerance on the max leg-length residual, m.
    #[arg(long, default_value_t = FkOptions::default().tolerance)]
    tolerance: f64,
    /// Newton-Raphson iterations allowed.
    #[arg(long, default_value_t = FkOptions::default().max_iterations)]
    max_iterations: usize,
}

fn geometry(config: Option<&PathBuf>) -> anyhow::Result<Geometry> {
    match config {
        None => Ok(Geometry::paper()),
        Some(path) => stewart_config::config::load_geometry(path)
            .with_context(|| format!("reading the geometry from {}", path.display())),
    }
}

/// `stewart ik`: leg lengths, condition number and stroke check of a pose.
///
/// Exits 1 (after printing the legs) if a leg is outside the stroke window.
pub fn run_ik(args: IkArgs) -> anyhow::Result<ExitCode> {
    let geometry = geometry(args.config.as_ref())?;
    let stroke = StrokeWindow::new(args.stroke_min, args.stroke_max)?;
    let q = Vector6::from(args.pose);
    let (legs, jacobian) = geometry.legs_and_jacobian(&q)?;
    let condition = condition_number(&jacobian);
    let within = stroke.within(&legs.lengths);
    let checked = stroke.check(&legs.lengths);
    let code = match &checked {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: stroke check failed: {e}");
            ExitCode::FAILURE
        }
    };
    if args.json {
        // Keys in the documented order: {"legs":[...],"condition":c,"stroke":{"ok":b,
        // "min":m,"max":m,"within":[...]}}.
        outln!(
            "{{\"legs\":{},\"condition\":{},\"stroke\":{{\"ok\":{},\"min\":{},\"max\":{},\"within\":{}}}}}",
            serde_json::to_string(legs.lengths.as_slice())?,
            serde_json::to_string(&condition)?,
            checked.is_ok(),
            serde_json::to_string(&stroke.min)?,
            serde_json::to_string(&stroke.max)?,
            serde_json::to_string(&within)?
        )?;
        return Ok(code);
    }
    let pose: Vec<String> = CHANNELS
        .iter()
        .zip(args.pose)
        .map(|(name, v)| format!("{name}={v}"))
        .collect();
    outln!("pose: {}", pose.join(" "))?;
    outln!("leg  length_m          stroke")?;
    for (i, (length, inside)) in legs.lengths.iter().zip(within).enumerate() {
        let status = if inside { "ok" } else { "OUT" };
        outln!("{:<4} {length:<17.15} {status}", i + 1)?;
    }
    outln!("condition number: {condition:.6}")?;
    match checked {
        Ok(()) => outln!(
            "stroke check: ok (all legs within [{}, {}] m)",
            stroke.min,
            stroke.max
        )?,
        Err(e) => outln!("stroke check: FAILED ({e})")?,
    }
    Ok(code)
}

/// `stewart fk`: the pose with the given leg lengths, by Newton-Raphson.
pub fn run_fk(args: FkArgs) -> anyhow::Result<ExitCode> {
    let geometry = geometry(args.config.as_ref())?;
    let guess = Vector6::from(args.guess.unwrap_or([0.0, 0.0, 0.25, 0.0, 0.0, 0.0]));
    let opts = FkOptions {
        tolerance: args.tolerance,
        max_iterations: args.max_iterations,
    };
    let solution = geometry.forward(&Vector6::from(args.legs), &guess, &opts)?;
    if args.json {
        // Keys in the documented order: {"pose":[...],"iterations":n,"residual":r}.
        outln!(
            "{{\"pose\":{},\"iterations\":{},\"residual\":{}}}",
            serde_json::to_string(solution.q.as_slice())?,
            solution.iterations,
            serde_json::to_string(&solution.residual)?
        )?;
        return Ok(ExitCode::SUCCESS);
    }
    for (name, v) in CHANNELS.iter().zip(solution.q.iter()) {
        outln!("{name:<6} {v:.15}")?;
    }
    outln!(
        "converged in {} iterations, residual {:e} m",
        solution.iterations,
        solution.residual
    )?;
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_six_accepts_numbers_and_names_bad_items() {
        assert_eq!(
            parse_six("0, -0.1,0.25,1e-3,0,0").unwrap(),
            [0.0, -0.1, 0.25, 1e-3, 0.0, 0.0]
        );
        assert!(parse_six("1,2,3").unwrap_err().contains("expected 6"));
        assert!(parse_six("1,2,3,4,x,6").unwrap_err().contains("item 5"));
        assert!(
            parse_six("1,2,3,4,NaN,6")
                .unwrap_err()
                .contains("not finite")
        );
    }
}
