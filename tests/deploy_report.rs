//! `deploy` reports like `simulate`: the metrics of its plant's log and the run's figures,
//! and for a realtime run a latency histogram whose bins hold every timed command.

use std::path::{Path, PathBuf};
use std::process::Command;

fn stewart() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
}

/// configs/paper.toml, shortened, with its own instance name and absolute .fis paths.
fn config(dir: &Path, instance: &str, duration: f64) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("configs/paper.toml"))
        .unwrap()
        .replace("duration = 10.0", &format!("duration = {duration}"))
        .replace(
            "\"fis/paper_",
            &format!("\"{}/configs/fis/paper_", root.display()),
        )
        .replace(
            "mode = \"lockstep\"",
            &format!("mode = \"lockstep\"\ninstance = \"{instance}\""),
        );
    let path = dir.join("run.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn run(args: &[&std::ffi::OsStr]) -> String {
    let out = stewart().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The numeric cells of the first data row of a metrics.csv (after scenario and controller).
fn metrics_row(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let row = text.lines().nth(1).unwrap();
    row.split(',').skip(2).map(str::to_string).collect()
}

#[test]
fn a_lockstep_deploy_reports_the_metrics_and_figures_of_simulate() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), "report-lockstep", 1.5);
    let (sim, dep) = (dir.path().join("sim"), dir.path().join("dep"));
    run(&[
        "simulate".as_ref(),
        "--config".as_ref(),
        cfg.as_os_str(),
        "--out".as_ref(),
        sim.as_os_str(),
    ]);
    let stdout = run(&[
        "deploy".as_ref(),
        "--config".as_ref(),
        cfg.as_os_str(),
        "--out".as_ref(),
        dep.as_os_str(),
    ]);
    assert!(stdout.contains("report:"), "{stdout}");
    // The same log gives the same metrics, to the last digit.
    assert_eq!(
        metrics_row(&sim.join("metrics.csv")),
        metrics_row(&dep.join("metrics.csv"))
    );
    assert!(
        std::fs::read_to_string(dep.join("metrics.md"))
            .unwrap()
            .contains("cost J")
    );
    for png in [
        "tracking_error.png",
        "forces.png",
        "legs.png",
        "alpha.png",
        "gamma.png",
    ] {
        assert!(dep.join(png).is_file(), "{png}");
    }
    assert!(!dep.join("latency_histogram.png").exists());
}

#[test]
fn a_realtime_deploy_adds_a_latency_histogram() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), "report-realtime", 0.5);
    let dep = dir.path().join("dep");
    run(&[
        "deploy".as_ref(),
        "--mode".as_ref(),
        "realtime".as_ref(),
        "--config".as_ref(),
        cfg.as_os_str(),
        "--out".as_ref(),
        dep.as_os_str(),
    ]);
    assert!(dep.join("latency_histogram.png").is_file());
    let hist = std::fs::read_to_string(dep.join("latency_histogram.csv")).unwrap();
    assert_eq!(hist.lines().next(), Some("lo_us,hi_us,count"));
    let total: u64 = hist
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse::<u64>().unwrap())
        .sum();
    let latency = std::fs::read_to_string(dep.join("latency.csv")).unwrap();
    let count: f64 = latency
        .lines()
        .find_map(|l| l.strip_prefix("latency_count,"))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(total as f64, count, "every timed command is in one bin");
    assert!(total > 0);
}
