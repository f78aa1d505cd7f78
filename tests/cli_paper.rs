//! End to end: the built binary runs the paper experiment and `simulate` as a user types them.

use std::path::Path;
use std::process::Command;

fn stewart() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
}

fn spec_header() -> String {
    let ch = ["x", "y", "z", "phi", "theta", "psi"];
    let mut cols = vec!["t".to_string()];
    for p in [
        "q", "qd", "ref", "refd", "refdd", "e", "ed", "sigma", "alpha", "gamma",
    ] {
        cols.extend(ch.iter().map(|c| format!("{p}_{c}")));
    }
    for i in 1..=6 {
        cols.extend([
            format!("tau_cmd_{i}"),
            format!("tau_{i}"),
            format!("leg_{i}"),
        ]);
    }
    cols.extend(["d_fx", "d_fy", "d_fz", "d_mx", "d_my", "d_mz"].map(String::from));
    cols.join(",")
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{} is not a PNG",
        path.display()
    );
    assert!(
        bytes.len() > 10_000,
        "{} is suspiciously small",
        path.display()
    );
}

fn run_paper(out: &Path, threads: &str) {
    let status = stewart()
        .args(["paper", "--duration", "0.5", "--out"])
        .arg(out)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "stewart paper failed: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    let stdout = String::from_utf8_lossy(&status.stdout);
    assert!(
        stdout.contains("alphaGamma"),
        "metrics table printed: {stdout}"
    );
}

#[test]
fn paper_writes_logs_figures_and_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("paper");
    run_paper(&out, "2");
    for scenario in ["rotational", "vertical"] {
        for controller in [
            "SMC",
            "Gamma",
            "alpha",
            "alphaGamma",
            "Gamma-tuned",
            "alpha-tuned",
            "alphaGamma-tuned",
        ] {
            let log = out.join(scenario).join(controller).join("trajectory.csv");
            let text = std::fs::read_to_string(&log).unwrap();
            let mut lines = text.lines();
            assert_eq!(lines.next().unwrap(), spec_header());
            assert_eq!(lines.count(), 500, "{}", log.display());
            assert!(
                out.join(scenario)
                    .join(controller)
                    .join("config.toml")
                    .exists()
            );
        }
        for fig in [
            "tracking_error.png",
            "forces.png",
            "legs.png",
            "gamma.png",
            "alpha.png",
        ] {
            assert_png(&out.join(scenario).join(fig));
        }
        // One short animation per scenario for each αΓ controller, and none for the rest.
        for (controller, animated) in [
            ("alphaGamma", true),
            ("alphaGamma-tuned", true),
            ("SMC", false),
        ] {
            let gif = out.join(scenario).join(controller).join("animation.gif");
            assert_eq!(gif.exists(), animated, "{}", gif.display());
            if animated {
                assert!(std::fs::read(&gif).unwrap().starts_with(b"GIF89a"));
            }
        }
    }
    let md = std::fs::read_to_string(out.join("metrics.md")).unwrap();
    assert!(md.contains("rotational") && md.contains("vertical"));
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 7);
}

#[test]
fn paper_logs_do_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    run_paper(&dir.path().join("one"), "1");
    run_paper(&dir.path().join("two"), "2");
    for scenario in ["rotational", "vertical"] {
        for controller in ["SMC", "alphaGamma"] {
            let a = std::fs::read(
                dir.path()
                    .join("one")
                    .join(scenario)
                    .join(controller)
                    .join("trajectory.csv"),
            )
            .unwrap();
            let b = std::fs::read(
                dir.path()
                    .join("two")
                    .join(scenario)
                    .join(controller)
                    .join("trajectory.csv"),
            )
            .unwrap();
            assert!(
                a == b,
                "{scenario}/{controller} differs between 1 and 2 threads"
            );
        }
    }
}

#[test]
fn simulate_runs_the_bundled_config_with_fis_files() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("short.toml");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("configs/paper.toml"))
        .unwrap()
        .replace("duration = 10.0", "duration = 0.2")
        .replace(
            "\"fis/paper_",
            &format!("\"{}/configs/fis/paper_", root.display()),
        );
    std::fs::write(&cfg, text).unwrap();
    let out = dir.path().join("run");
    let o = stewart()
        .args(["simulate", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert_eq!(text.lines().count(), 201);
    // Twice gives the same bytes.
    let out2 = dir.path().join("run2");
    let o = stewart()
        .args(["simulate", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out2)
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(
        std::fs::read(out.join("trajectory.csv")).unwrap()
            == std::fs::read(out2.join("trajectory.csv")).unwrap()
    );
}

#[test]
fn a_bad_config_gives_the_key_path_and_a_failure_exit() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("configs/paper.toml")).unwrap();
    let text = text
        .replace("\"fis/paper_gamma.fis\"", "\"fis/missing.fis\"")
        .replace(
            "\"fis/paper_",
            &format!("\"{}/configs/fis/paper_", root.display()),
        );
    std::fs::write(&cfg, text).unwrap();
    let o = stewart()
        .args(["simulate", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir.path().join("o"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("controller.scheduler.gamma_fis") && err.contains("missing.fis"),
        "{err}"
    );
}

#[test]
fn a_run_folder_config_repeats_the_run_from_anywhere() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::create_dir_all(dir.path().join("fis")).unwrap();
    std::fs::copy(
        root.join("configs/fis/paper_gamma.fis"),
        dir.path().join("fis/paper_gamma.fis"),
    )
    .unwrap();
    let exp = r#"
[simulation]
duration = 0.3
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]
[plant]
type = "stewart_platform"
[reference]
type = "paper"
[[scenario]]
name = "calm"
[[controllers]]
name = "G"
[controllers.controller]
type = "sliding_mode"
scheduler = { type = "fuzzy", gamma_fis = "fis/paper_gamma.fis" }
"#;
    std::fs::write(dir.path().join("exp.toml"), exp).unwrap();
    let out = dir.path().join("out");
    let o = stewart()
        .args(["experiment", "--config"])
        .arg(dir.path().join("exp.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let again = dir.path().join("again");
    let o = stewart()
        .current_dir(root)
        .args(["simulate", "--config"])
        .arg(out.join("calm/G/config.toml"))
        .arg("--out")
        .arg(&again)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        std::fs::read(out.join("calm/G/trajectory.csv")).unwrap()
            == std::fs::read(again.join("trajectory.csv")).unwrap()
    );
}
