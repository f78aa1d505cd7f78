//! `stewart-custom`, the stock command line with `pd_gravity` registered, runs every
//! subcommand that takes a config as a user types them.

use std::path::{Path, PathBuf};
use std::process::Command;

fn stewart_custom() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart-custom"))
}

fn example(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(file)
}

/// A copy of a bundled config with a shorter duration and its own instance name.
fn short_config(dir: &Path, file: &str, duration: f64, instance: &str) -> PathBuf {
    let text = std::fs::read_to_string(example(file)).unwrap();
    assert!(text.contains("duration = 10.0"));
    let mut text = text.replace("duration = 10.0", &format!("duration = {duration}"));
    if text.contains("instance = ") {
        text = text.replace(
            "instance = \"pd-gravity\"",
            &format!("instance = \"{instance}\""),
        );
    }
    let path = dir.join(file);
    std::fs::write(&path, text).unwrap();
    path
}

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn simulate_and_lockstep_deploy_write_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let config = short_config(dir.path(), "pd_gravity.toml", 1.0, "pd-custom-test");
    let sim = dir.path().join("sim");
    let dep = dir.path().join("dep");
    run(stewart_custom()
        .args(["simulate", "--config"])
        .arg(&config)
        .arg("--out")
        .arg(&sim));
    run(stewart_custom()
        .args(["deploy", "--mode", "lockstep", "--config"])
        .arg(&config)
        .arg("--out")
        .arg(&dep));
    let a = std::fs::read(sim.join("trajectory.csv")).unwrap();
    let b = std::fs::read(dep.join("trajectory.csv")).unwrap();
    assert_eq!(a.iter().filter(|&&c| c == b'\n').count(), 1001);
    assert!(a == b, "the deploy log differs from the simulate log");
    let header =
        String::from_utf8_lossy(&a[..a.iter().position(|&c| c == b'\n').unwrap()]).into_owned();
    assert!(header.contains(",ed_psi,qdd_cmd_x,"), "{header}");
    assert!(!header.contains("alpha_x"), "{header}");
}

#[test]
fn experiment_and_tune_accept_pd_gravity() {
    let dir = tempfile::tempdir().unwrap();
    let config = short_config(dir.path(), "pd_gravity_experiment.toml", 0.5, "");
    let stdout = run(stewart_custom()
        .args(["experiment", "--config"])
        .arg(&config)
        .arg("--out")
        .arg(dir.path().join("exp")));
    assert!(stdout.contains("PD"), "{stdout}");
    for s in ["rotational", "vertical"] {
        assert!(
            dir.path()
                .join(format!("exp/{s}/PD/trajectory.csv"))
                .exists()
        );
    }
    let out = stewart_custom()
        .args([
            "tune",
            "--system",
            "gamma",
            "--max-evaluations",
            "5",
            "--config",
        ])
        .arg(&config)
        .arg("--out")
        .arg(dir.path().join("tune"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(dir.path().join("tune/tuned_gamma.fis").exists());
    // The tuned systems are alphaGamma's, and tune says so (PD has none).
    assert!(
        stderr.contains(
            "tuning the systems of `alphaGamma`, the first controller with fuzzy systems of PD, \
             SMC, alphaGamma (--controller NAME picks another)"
        ),
        "{stderr}"
    );
}

/// Runs `stewart-custom tune` on `config` and returns its stderr, which must report failure.
fn tune_refused(config: &Path, extra: &[&str], out: &Path) -> String {
    let result = stewart_custom()
        .args(["tune", "--max-evaluations", "2", "--config"])
        .arg(config)
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr).into_owned();
    assert!(!result.status.success(), "{stderr}");
    assert!(!out.join("summary.json").exists(), "{stderr}");
    stderr
}

#[test]
fn tune_refuses_a_controller_without_fuzzy_systems() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tune");
    let because = "tuning tunes the α and Γ systems of a `sliding_mode` controller's scheduler";
    // The run config of pd_gravity: its one controller has nothing to tune, with or without
    // --system.
    for extra in [&[][..], &["--system", "gamma"][..]] {
        let stderr = tune_refused(&example("pd_gravity.toml"), extra, &out);
        assert!(
            stderr.contains(&format!(
                "nothing to tune: the config's controller is a `pd_gravity` controller, which \
                 has no fuzzy systems; {because}"
            )),
            "{stderr}"
        );
    }
    // PD chosen by name in the experiment.
    let stderr = tune_refused(
        &example("pd_gravity_experiment.toml"),
        &["--controller", "PD"],
        &out,
    );
    assert!(
        stderr.contains("controller `PD` is a `pd_gravity` controller"),
        "{stderr}"
    );
    // An experiment of PD controllers only.
    let text = std::fs::read_to_string(example("pd_gravity_experiment.toml")).unwrap();
    let cut = text.find("[[controllers]]\nname = \"SMC\"").unwrap();
    let pd_only = dir.path().join("pd_only.toml");
    std::fs::write(&pd_only, &text[..cut]).unwrap();
    let stderr = tune_refused(&pd_only, &["--system", "gamma"], &out);
    assert!(
        stderr.contains(&format!(
            "nothing to tune: no controller of the config has fuzzy systems or a `sliding_mode` \
             law: PD (`pd_gravity`); {because}"
        )),
        "{stderr}"
    );
}

#[test]
fn the_stock_binary_does_not_know_pd_gravity() {
    let stock = PathBuf::from(env!("CARGO_BIN_EXE_stewart-custom")).with_file_name("stewart");
    if !stock.exists() {
        return; // only built when the whole workspace is
    }
    let out = Command::new(stock)
        .args(["simulate", "--config"])
        .arg(example("pd_gravity.toml"))
        .args(["--out", "/nonexistent/never"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("pd_gravity") && err.contains("sliding_mode"),
        "{err}"
    );
}
