//! `--cpu`: plant and controller pinned to cores; a bad CPU is a clear error.

use std::path::Path;
use std::process::Command;

fn stewart() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
}

fn config() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs/paper.toml")
        .display()
        .to_string()
}

#[test]
fn a_pinned_lockstep_deploy_writes_the_bytes_of_simulate() {
    let dir = tempfile::tempdir().unwrap();
    let sim = dir.path().join("sim");
    let dep = dir.path().join("dep");
    let ok = stewart()
        .args([
            "simulate",
            "--config",
            &config(),
            "--duration",
            "0.3",
            "--out",
        ])
        .arg(&sim)
        .status()
        .unwrap();
    assert!(ok.success());
    let instance = format!("cpu-pin-{}", std::process::id());
    let out = stewart()
        .args(["deploy", "--config", &config(), "--duration", "0.3"])
        .args([
            "--mode",
            "lockstep",
            "--cpu",
            "0,0",
            "--instance",
            &instance,
            "--out",
        ])
        .arg(&dep)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let a = std::fs::read(sim.join("trajectory.csv")).unwrap();
    let b = std::fs::read(dep.join("trajectory.csv")).unwrap();
    assert!(a == b, "pinned deploy log differs from simulate's");
}

#[test]
fn a_cpu_the_process_may_not_use_is_refused_with_the_allowed_ones() {
    let dir = tempfile::tempdir().unwrap();
    let out = stewart()
        .args(["plant", "--config", &config(), "--cpu", "100000", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot pin to CPU 100000"), "{err}");
    assert!(err.contains("allowed: 0"), "{err}");
}

#[test]
fn too_many_cpus_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = stewart()
        .args(["plant", "--config", &config(), "--cpu", "0,1", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("plant --cpu takes N"), "{err}");
    let out = stewart()
        .args(["deploy", "--config", &config(), "--cpu", "0,0,0", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("deploy --cpu takes N or P,C"), "{err}");
}
