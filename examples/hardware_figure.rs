//! The figures of docs/hardware.md: θ tracking and actuator forces of the paper's
//! SMC and αΓ controllers, on the ideal plant and on the hardware-like plant of
//! `configs/hardware.toml`.
//!
//!     cargo run --release --example hardware_figure -- [OUT_DIR]   (default results/hardware-figure)
//!
//! The figures in docs/figures were drawn with `-- docs/figures`.
//!
//! The hardware-like runs are `configs/hardware.toml` itself (αΓ), the same file with the
//! fixed scheduler (SMC) and `configs/hardware-tuned.toml` (the tuned αΓ); the ideal runs are
//! the same files without any SPEC §9 key (the paper's runs). A run that stops early (e.g. an FK divergence of the estimator) is drawn
//! up to where it stopped. In the force figure the hardware-like curves are the actuator
//! forces f (the `force_i` columns), the ideal ones the applied command τ, which is f there;
//! the legend names which.

use std::path::{Path, PathBuf};
use stewart::config::config::RunConfig;
use stewart::figures::closed_loop::{PlotOptions, Quantity, plot_channel};
use stewart::sim::sim::{Run, run_loop};
use stewart::sim::trajectory::Trajectory;

/// `text` without the tables named in `tables` and without the lines starting with a key
/// of `keys`.
fn strip(text: &str, tables: &[&str], keys: &[&str]) -> String {
    let mut out = String::new();
    let mut skip = false;
    for line in text.lines() {
        if line.starts_with('[') {
            skip = tables.contains(&line.trim());
        }
        if skip || keys.iter().any(|k| line.starts_with(k)) {
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// The same config with the fixed scheduler of the paper's SMC in place of the fuzzy one.
fn fixed(text: &str) -> String {
    let mut out = strip(text, &["[controller.scheduler]"], &[]);
    out.push_str("\n[controller.scheduler]\ntype = \"fixed\"\n");
    out
}

/// Runs `text` in process; the rows up to the end or to the step that failed.
fn run(name: &str, text: &str, dir: &Path) -> Trajectory {
    let cfg = RunConfig::from_toml_str(text, dir).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut run = Run::build(&cfg).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut trajectory = Trajectory {
        columns: run.plant.columns().clone(),
        rows: Vec::new(),
    };
    let outcome = run_loop(&mut run.plant, &mut run.controller, |row| {
        trajectory.rows.push(*row);
        Ok(())
    });
    match outcome.error {
        Some(e) => eprintln!("{name}: stopped after {} rows: {e}", outcome.rows),
        None => eprintln!("{name}: {} rows", outcome.rows),
    }
    trajectory
}

fn main() {
    let out = std::env::args()
        .nth(1)
        .map_or_else(|| PathBuf::from("results/hardware-figure"), PathBuf::from);
    std::fs::create_dir_all(&out).unwrap();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let hardware = std::fs::read_to_string(dir.join("hardware.toml")).unwrap();
    let ideal = strip(
        &hardware,
        &[
            "[plant.actuator]",
            "[plant.friction]",
            "[sensor]",
            "[controller.nominal]",
        ],
        &["delay_steps", "com_offset"],
    )
    // The platform without the payload.
    .replace("mass = 1.24564", "mass = 1.1324");
    let tuned = std::fs::read_to_string(dir.join("hardware-tuned.toml")).unwrap();
    let specs = [
        ("SMC, ideal", fixed(&ideal)),
        ("SMC, hardware-like", fixed(&hardware)),
        ("αΓ, ideal", ideal.clone()),
        ("αΓ, hardware-like", hardware.clone()),
        ("tuned αΓ, hardware-like", tuned),
    ];
    let runs: Vec<(&str, Trajectory)> = specs
        .iter()
        .map(|(name, text)| (*name, run(name, text, &dir)))
        .collect();
    let options = PlotOptions::default();
    let theta = out.join("hardware-theta.png");
    let views: Vec<(&str, &Trajectory)> = runs.iter().map(|(n, t)| (*n, t)).collect();
    plot_channel(&theta, "θ tracking,", &views, Quantity::Pose, 4, &options).unwrap();
    let force = out.join("hardware-force.png");
    let title = "ideal against hardware-like";
    plot_channel(&force, title, &views, Quantity::ActuatorForce, 0, &options).unwrap();
    println!("{}\n{}", theta.display(), force.display());
}
