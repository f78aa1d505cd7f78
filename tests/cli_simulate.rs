//! `stewart simulate` options: `--duration`, `--name`, `[log] every`, and the run's
//! `config.toml` written beside its log.

use std::path::{Path, PathBuf};
use std::process::Command;

fn stewart() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
}

fn paper_config() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper.toml")
}

fn simulate(config: &Path, out: &Path, extra: &[&str]) -> String {
    let run = stewart()
        .args(["simulate", "--config"])
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    String::from_utf8_lossy(&run.stdout).into_owned()
}

fn rows(log: &Path) -> usize {
    std::fs::read_to_string(log).unwrap().lines().count() - 1
}

/// The metrics cells of a metrics.csv's first run (after scenario and controller).
fn metrics(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    text.lines()
        .nth(1)
        .unwrap()
        .split(',')
        .skip(2)
        .map(String::from)
        .collect()
}

#[test]
fn duration_sets_the_number_of_rows() {
    let dir = tempfile::tempdir().unwrap();
    simulate(&paper_config(), dir.path(), &["--duration", "0.75"]);
    assert_eq!(rows(&dir.path().join("trajectory.csv")), 750);
}

#[test]
fn log_every_thins_the_log_but_not_the_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(paper_config()).unwrap().replace(
        "\"fis/",
        &format!("\"{}/configs/fis/", env!("CARGO_MANIFEST_DIR")),
    ) + "\n[log]\nevery = 7\n";
    let thin = dir.path().join("thin.toml");
    std::fs::write(&thin, text).unwrap();
    let (full_out, thin_out) = (dir.path().join("full"), dir.path().join("thin"));
    simulate(&paper_config(), &full_out, &["--duration", "1.0"]);
    simulate(&thin, &thin_out, &["--duration", "1.0"]);
    // Rows 0, 7, …, 994: ceil(1000 / 7).
    assert_eq!(rows(&thin_out.join("trajectory.csv")), 143);
    let full = std::fs::read_to_string(full_out.join("trajectory.csv")).unwrap();
    let thinned = std::fs::read_to_string(thin_out.join("trajectory.csv")).unwrap();
    let kept: Vec<&str> = full.lines().skip(1).step_by(7).collect();
    assert_eq!(thinned.lines().skip(1).collect::<Vec<_>>(), kept);
    assert_eq!(metrics(&full_out), metrics(&thin_out));
}

#[test]
fn name_labels_the_run_and_the_config_is_written_beside_the_log() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let stdout = simulate(
        &paper_config(),
        &out,
        &["--duration", "0.5", "--name", "aG-paper"],
    );
    assert!(stdout.contains("aG-paper"), "{stdout}");
    let table = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert!(
        table.lines().nth(1).unwrap().starts_with("run,aG-paper,"),
        "{table}"
    );
    // The folder's config repeats the run from anywhere, byte for byte.
    let again = dir.path().join("again");
    simulate(&out.join("config.toml"), &again, &[]);
    assert_eq!(
        std::fs::read(out.join("trajectory.csv")).unwrap(),
        std::fs::read(again.join("trajectory.csv")).unwrap()
    );
    let bad = stewart()
        .args(["simulate", "--name", "a/b", "--config"])
        .arg(paper_config())
        .arg("--out")
        .arg(dir.path().join("bad"))
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
}

#[test]
fn a_bad_log_every_names_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(paper_config()).unwrap() + "\n[log]\nevery = 0\n";
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, text).unwrap();
    let run = stewart()
        .args(["simulate", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir.path().join("out"))
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&run.stderr).contains("log.every"));
}
