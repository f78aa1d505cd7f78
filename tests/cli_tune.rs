//! End to end: `stewart tune` as a user types it — result files, determinism across thread
//! counts, and clear errors for bad arguments.

use std::path::Path;
use std::process::{Command, Output};

fn stewart() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
}

fn tune(args: &[&str], out: &Path, threads: &str) -> Output {
    stewart()
        .arg("tune")
        .args(args)
        .arg("--out")
        .arg(out)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap()
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 5_000,
        "{} is not a real PNG",
        path.display()
    );
}

const QUICK: [&str; 8] = [
    "--system",
    "both",
    "--scenario",
    "rotational",
    "--duration",
    "1.0",
    "--max-evaluations",
    "14",
];

#[test]
fn tune_writes_its_results_and_does_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let one = dir.path().join("one");
    let two = dir.path().join("two");
    let mut printed = Vec::new();
    for (out, threads) in [(&one, "1"), (&two, "2")] {
        let o = tune(&QUICK, out, threads);
        assert!(
            o.status.success(),
            "stewart tune failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(stdout.contains("alpha (tuned)") && stdout.contains("Gamma (tuned)"));
        assert!(stdout.contains("J on rotational"), "{stdout}");
        printed.push(stdout.into_owned());
    }
    for file in [
        "tuned_alpha.fis",
        "tuned_gamma.fis",
        "table.txt",
        "history.csv",
        "surface_alpha.csv",
        "surface_gamma.csv",
    ] {
        let a = std::fs::read(one.join(file)).unwrap();
        let b = std::fs::read(two.join(file)).unwrap();
        assert!(!a.is_empty(), "{file} is empty");
        assert_eq!(a, b, "{file} differs between 1 and 2 threads");
    }
    for png in ["convergence.png", "surface_alpha.png", "surface_gamma.png"] {
        assert_png(&one.join(png));
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(one.join("summary.json")).unwrap()).unwrap();
    let start = summary["start_cost"].as_f64().unwrap();
    let best = summary["final_cost"].as_f64().unwrap();
    assert!(best <= start, "{best} > {start}");
    assert!(summary["evaluations"].as_u64().unwrap() <= 14);
    assert_eq!(summary["system"], "both");
    assert_eq!(summary["stop_reason"], "evaluation budget reached");
    let history = std::fs::read_to_string(one.join("history.csv")).unwrap();
    assert_eq!(
        history.lines().next(),
        Some("iteration,evaluations,best_cost,mesh_size")
    );
    assert_eq!(
        history.lines().nth(1).unwrap().split(',').nth(2).unwrap(),
        format!("{start:?}")
    );
    let table = std::fs::read_to_string(one.join("table.txt")).unwrap();
    assert_eq!(table.lines().filter(|l| l.starts_with("NB")).count(), 2);
    // The table printed to stdout is the table file.
    assert!(printed[0].starts_with(&table), "{}", printed[0]);
    let fis = std::fs::read_to_string(one.join("tuned_gamma.fis")).unwrap();
    assert!(fis.contains("NumRules=25"), "{fis}");
}

#[test]
fn tune_reads_a_run_config_and_an_experiment_file() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let run = root.join("configs/paper.toml");
    let exp = root.join("configs/paper-experiment.toml");
    let args = |config: &Path| {
        vec![
            "--config".to_string(),
            config.display().to_string(),
            "--system".into(),
            "alpha".into(),
            "--start".into(),
            "paper".into(),
            "--duration".into(),
            "0.3".into(),
            "--max-evaluations".into(),
            "5".into(),
        ]
    };
    for (config, scenario) in [(&run, "run"), (&exp, "rotational")] {
        let a = args(config);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let out = dir.path().join(scenario);
        let o = tune(&a, &out, "2");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["scenarios"][0], scenario);
        assert_eq!(summary["start"], "paper");
        assert!(out.join("tuned_alpha.fis").exists());
        assert!(!out.join("tuned_gamma.fis").exists());
    }
}

#[test]
fn bad_arguments_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &str); 8] = [
        (&["--system", "beta"], "system"),
        (
            &["--system", "alpha", "--start", "middle"],
            "known: config, paper, all-m, all-vb",
        ),
        (
            &["--system", "alpha", "--scenario", "sideways"],
            "no scenario `sideways`",
        ),
        (
            &["--system", "alpha", "--max-evaluations", "0"],
            "max-evaluations",
        ),
        (&["--system", "alpha", "--duration=-1"], "duration"),
        (&["--system", "alpha", "--max-time", "0"], "max-time"),
        (
            &["--system", "alpha", "--config", "/nonexistent/file.toml"],
            "/nonexistent/file.toml",
        ),
        (&["--statistic", "p95"], "--statistic needs --montecarlo"),
    ];
    for (args, needle) in cases {
        let o = tune(args, &dir.path().join("out"), "2");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    let no_out = stewart()
        .args(["tune", "--system", "alpha"])
        .output()
        .unwrap();
    assert!(!no_out.status.success());
    assert!(String::from_utf8_lossy(&no_out.stderr).contains("--out"));
}
