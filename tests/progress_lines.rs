//! Off a terminal, long commands write one plain progress line to stderr every
//! `STEWART_PROGRESS_SECS` seconds (issue 24), and `stewart tune` prints the config lines that
//! run its tuned systems, which a config takes as they are.

use std::path::Path;
use std::process::{Command, Output};

fn stewart() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The progress lines of `stderr` that start with `label: `, parsed as (done, total, unit,
/// ETA); panics on a line of that label in another format.
fn progress(stderr: &str, label: &str) -> Vec<(u64, u64, String, Option<u64>)> {
    stderr
        .lines()
        .filter_map(|l| l.strip_prefix(&format!("{label}: ")))
        .map(|rest| {
            let bad = format!("progress line {rest:?}");
            let (count, tail) = rest.split_once(' ').expect(&bad);
            let (done, total) = count.split_once('/').expect(&bad);
            let (unit, eta) = tail.split_once(", ETA ").expect(&bad);
            let eta = match eta {
                "unknown" => None,
                s => Some(s.strip_suffix(" s").expect(&bad).parse().unwrap()),
            };
            (
                done.parse().unwrap(),
                total.parse().unwrap(),
                unit.to_string(),
                eta,
            )
        })
        .collect()
}

/// A Monte Carlo of the paper's two scenarios and two controllers, 0.3 s runs, 4 draws.
fn montecarlo_config(dir: &Path) -> std::path::PathBuf {
    let mut text = std::fs::read_to_string(root().join("configs/paper-experiment.toml")).unwrap();
    text.push_str(
        r#"
[montecarlo]
runs = 4
seed = 1
[[montecarlo.vary]]
key = "plant.mass"
distribution = "uniform"
low = 0.9
high = 1.1
relative = true
"#,
    );
    let path = dir.join("mc.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn experiment(config: &Path, out: &Path, extra: &[&str], secs: &str) -> Output {
    stewart()
        .args(["experiment", "--config"])
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(["--duration", "0.3"])
        .args(extra)
        .env("STEWART_PROGRESS_SECS", secs)
        .output()
        .unwrap()
}

#[test]
fn experiments_write_plain_progress_lines_off_a_terminal() {
    let dir = tempfile::tempdir().unwrap();
    // Monte Carlo: draws.
    let mc = montecarlo_config(dir.path());
    let o = experiment(
        &mc,
        &dir.path().join("mc"),
        &["--controller", "SMC", "--controller", "alpha"],
        "0",
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let lines = progress(&stderr, "experiment");
    assert!(!lines.is_empty(), "{stderr}");
    let total = 2 * 2 * 4;
    for (done, t, unit, _) in &lines {
        assert_eq!((*t, unit.as_str()), (total, "draws"));
        assert!(*done >= 1 && *done <= total);
    }
    // At interval 0 an increment writes a line unless another thread is writing one; a line
    // of all done has nothing left.
    for (done, _, _, eta) in &lines {
        if *done == total {
            assert_eq!(*eta, Some(0));
        } else {
            assert!(eta.is_some(), "a draw is done, so there is a rate");
        }
    }
    assert!(
        !stderr.contains('\r') && !stderr.contains('\x1b'),
        "{stderr:?}"
    );

    // A plain experiment: the steps of its runs.
    let plain = root().join("configs/paper-experiment.toml");
    let o = experiment(
        &plain,
        &dir.path().join("plain"),
        &["--controller", "SMC"],
        "0",
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let lines = progress(&stderr, "experiment");
    assert!(!lines.is_empty(), "{stderr}");
    assert!(
        lines
            .iter()
            .all(|l| l.1 == 2 * 300 && l.2 == "steps of 2 runs"),
        "{lines:?}"
    );

    // The default interval (5 s) writes nothing in a run this short.
    let o = experiment(
        &plain,
        &dir.path().join("quiet"),
        &["--controller", "SMC"],
        "5",
    );
    assert!(o.status.success());
    assert!(progress(&String::from_utf8_lossy(&o.stderr), "experiment").is_empty());

    // A bad interval is a clear error.
    let o = experiment(&plain, &dir.path().join("bad"), &[], "soon");
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr
            .contains("STEWART_PROGRESS_SECS=\"soon\": must be the seconds between progress lines"),
        "{stderr}"
    );
}

#[test]
fn tune_writes_progress_and_prints_config_lines_that_a_config_takes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tuned");
    let paper = root().join("configs/paper.toml");
    let o = stewart()
        .args(["tune", "--config"])
        .arg(&paper)
        .args(["--system", "both", "--start", "paper", "--duration", "0.3"])
        .args(["--max-evaluations", "12", "--out"])
        .arg(&out)
        .env("STEWART_PROGRESS_SECS", "0")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let lines = progress(&stderr, "tune both");
    assert!(!lines.is_empty(), "{stderr}");
    assert!(
        lines
            .iter()
            .all(|l| l.1 == 12 && l.2 == "evaluations (at most)"),
        "{lines:?}"
    );

    // The lines after the comment are TOML: the scheduler table with the tuned files.
    let stdout = String::from_utf8_lossy(&o.stdout);
    let at = stdout
        .find("# the tuned systems, in the run config")
        .unwrap_or_else(|| panic!("{stdout}"));
    let pasted = &stdout[at..];
    assert!(
        pasted.contains("\n[controller.scheduler]\ntype = \"fuzzy\"\n"),
        "{pasted}"
    );
    let lines: toml::Table = toml::from_str(pasted).unwrap();
    let scheduler = lines["controller"]["scheduler"].as_table().unwrap();
    let alpha = std::path::absolute(out.join("tuned_alpha.fis")).unwrap();
    let gamma = std::path::absolute(out.join("tuned_gamma.fis")).unwrap();
    assert_eq!(
        scheduler["alpha_fis"].as_str(),
        Some(alpha.to_str().unwrap())
    );
    assert_eq!(
        scheduler["gamma_fis"].as_str(),
        Some(gamma.to_str().unwrap())
    );

    // Put in place of the scheduler's own systems, a copy of the config elsewhere runs the
    // tuned systems (their J is the tuned J that tune reported for this scenario).
    let mut config: toml::Table =
        toml::from_str(&std::fs::read_to_string(&paper).unwrap()).unwrap();
    let own = config["controller"]["scheduler"]
        .as_table()
        .unwrap()
        .clone();
    let mut merged = own.clone();
    for (k, v) in scheduler {
        merged.insert(k.clone(), v.clone());
    }
    config["controller"]
        .as_table_mut()
        .unwrap()
        .insert("scheduler".into(), toml::Value::Table(merged));
    let copy = dir.path().join("elsewhere/tuned.toml");
    std::fs::create_dir_all(copy.parent().unwrap()).unwrap();
    std::fs::write(&copy, toml::to_string(&config).unwrap()).unwrap();
    let run = dir.path().join("run");
    let o = stewart()
        .args(["simulate", "--config"])
        .arg(&copy)
        .args(["--duration", "0.3", "--out"])
        .arg(&run)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let written = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(written.contains(alpha.to_str().unwrap()), "{written}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let mut metrics = csv::Reader::from_path(run.join("metrics.csv")).unwrap();
    let header = metrics.headers().unwrap().clone();
    let row = metrics.records().next().unwrap().unwrap();
    let cost: f64 = row[header.iter().position(|h| h == "cost").unwrap()]
        .parse()
        .unwrap();
    let tuned = summary["final_cost"]
        .as_f64()
        .unwrap_or_else(|| panic!("{summary}"));
    assert!(
        (cost - tuned).abs() <= 1e-6 * tuned.abs(),
        "J {cost} against the tuned {tuned}"
    );
}

/// For an experiment the lines are the scheduler table of the `[[controllers]]` entry whose
/// systems were tuned, and they name that entry.
#[test]
fn tune_of_an_experiment_prints_the_scheduler_of_its_controllers_entry() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tuned");
    let o = stewart()
        .args([
            "tune",
            "--system",
            "alpha",
            "--start",
            "paper",
            "--duration",
            "0.3",
        ])
        .args(["--max-evaluations", "3", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let at = stdout
        .find("# the tuned systems, in the [[controllers]] entry name = \"alpha\" (in place of its scheduler's alpha_fis, alpha_table or alpha):\n[controllers.controller.scheduler]\n")
        .unwrap_or_else(|| panic!("{stdout}"));
    let lines: toml::Table = toml::from_str(&stdout[at..]).unwrap();
    let scheduler = &lines["controllers"]["controller"]["scheduler"];
    let alpha = std::path::absolute(out.join("tuned_alpha.fis")).unwrap();
    assert_eq!(
        scheduler["alpha_fis"].as_str(),
        Some(alpha.to_str().unwrap())
    );
    assert!(
        scheduler.get("gamma_fis").is_none(),
        "only the tuned system: {scheduler}"
    );
    assert!(alpha.is_file());
}
