//! `stewart experiment` with a `[montecarlo]` table (SPEC §10): reproducible draws, common
//! random numbers, thread-count independence, by-hand re-runs, failing draws and bad input.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn stewart() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
}

/// Two scenarios (0.5 s), two controllers, and a `[montecarlo]` table put in as `montecarlo`.
fn experiment(montecarlo: &str) -> String {
    let fis = format!("{}/configs/fis", env!("CARGO_MANIFEST_DIR"));
    format!(
        r#"
[simulation]
duration = 0.5
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"
base_radius = 0.20
platform_radius = 0.10
base_joint_spacing_deg = 20.0
platform_joint_spacing_deg = 100.0
mass = 1.1324
inertia = [0.003, 0.003, 0.005]
com_offset = [0.0, 0.0, 0.0]
gravity = 9.81
force_limit = 100.0

[reference]
type = "paper"

[[scenario]]
name = "rotational"
disturbance = [
  {{ component = "mx", start = 0.1, end = 0.4, amplitude = 0.05 }},
  {{ component = "my", start = 0.1, end = 0.4, amplitude = 0.05 }},
]

[[scenario]]
name = "vertical"
disturbance = [{{ component = "fz", start = 0.1, end = 0.4, amplitude = 5.0 }}]

[[controllers]]
name = "SMC"
[controllers.controller]
type = "sliding_mode"
scheduler = {{ type = "fixed", alpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0], gamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0] }}

[[controllers]]
name = "alphaGamma"
[controllers.controller]
type = "sliding_mode"
scheduler = {{ type = "fuzzy", alpha_fis = "{fis}/paper_alpha.fis", gamma_fis = "{fis}/paper_gamma.fis" }}

{montecarlo}
"#
    )
}

const VARY: &str = r#"
[montecarlo]
runs = 4
seed = 11
[[montecarlo.vary]]
key = "plant.mass"
distribution = "uniform"
low = 0.85
high = 1.15
relative = true
[[montecarlo.vary]]
key = "plant.inertia[2]"
distribution = "normal"
mean = 0.005
std = 0.0002
[[montecarlo.vary]]
key = "plant.com_offset[2]"
distribution = "uniform"
low = 0.0
high = 0.01
[[montecarlo.vary]]
key = "disturbance[*].amplitude"
distribution = "choice"
values = [0.7, 1.0, 1.3]
relative = true
"#;

fn write(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("experiment.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn run(config: &Path, out: &Path, extra: &[&str], threads: Option<&str>) -> Output {
    let mut cmd = stewart();
    cmd.args(["experiment", "--config"])
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(extra);
    if let Some(n) = threads {
        cmd.env("RAYON_NUM_THREADS", n);
    }
    cmd.output().unwrap()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// montecarlo.csv as rows of column name → cell.
fn rows(out: &Path) -> Vec<BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(out.join("montecarlo.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            header
                .iter()
                .cloned()
                .zip(rec.iter().map(String::from))
                .collect()
        })
        .collect()
}

fn f(row: &BTreeMap<String, String>, key: &str) -> f64 {
    row[key]
        .parse()
        .unwrap_or_else(|_| panic!("{key} = {:?}", row[key]))
}

#[test]
fn same_seed_same_bytes_other_seed_other_draws_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), &experiment(VARY));
    let (a, b, c) = (
        dir.path().join("a"),
        dir.path().join("b"),
        dir.path().join("c"),
    );
    ok(&run(&cfg, &a, &[], Some("1")));
    ok(&run(&cfg, &b, &[], Some("2")));
    ok(&run(&cfg, &c, &["--seed", "12"], Some("2")));
    for f in ["montecarlo.csv", "montecarlo.md"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}: 1 thread vs 2"
        );
    }
    let (ra, rc) = (rows(&a), rows(&c));
    assert_eq!(ra.len(), 2 * 2 * 4);
    for (x, y) in ra.iter().zip(&rc) {
        assert_ne!(
            x["plant.mass"], y["plant.mass"],
            "seed 11 vs 12 draw the same mass"
        );
        assert_eq!(x["status"], "ok");
    }
    for fig in ["montecarlo_cost.png", "montecarlo_envelope_theta.png"] {
        assert!(a.join("rotational").join(fig).is_file(), "{fig}");
    }
}

#[test]
fn every_scenario_and_controller_meets_the_same_draws() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), &experiment(VARY));
    let out = dir.path().join("out");
    ok(&run(&cfg, &out, &["--runs", "3"], None));
    let r = rows(&out);
    assert_eq!(r.len(), 2 * 2 * 3);
    // The draws are the same: the factors of relative entries, the values of absolute ones.
    let keys = [
        "plant.mass:factor",
        "plant.inertia[2]",
        "plant.com_offset[2]",
        "disturbance[*].amplitude:factor",
    ];
    for row in &r {
        let first = r.iter().find(|x| x["draw"] == row["draw"]).unwrap();
        for k in keys {
            assert_eq!(row[k], first[k], "{k} of draw {}", row["draw"]);
        }
    }
    // Different draws differ; the factors lie in their ranges.
    let factors: Vec<f64> = r
        .iter()
        .take(3)
        .map(|x| f(x, "plant.mass:factor"))
        .collect();
    assert!(factors[0] != factors[1] && factors[1] != factors[2]);
    assert!(factors.iter().all(|m| (0.85..1.15).contains(m)));
    // The key's own column holds the value the run used: the config's times the factor.
    for row in &r {
        let factor = f(row, "plant.mass:factor");
        assert_eq!(
            f(row, "plant.mass"),
            1.1324 * factor,
            "draw {}",
            row["draw"]
        );
        let amplitude = f(row, "disturbance[*].amplitude:factor");
        let (mx, fz) = (0.05 * amplitude, 5.0 * amplitude);
        let expected = if row["scenario"] == "rotational" {
            mx.to_string()
        } else {
            fz.to_string()
        };
        assert_eq!(row["disturbance[*].amplitude"], expected);
    }
    // The controllers differ in J on the same draw.
    assert_ne!(r[0]["cost"], r[3]["cost"]);
}

#[test]
fn a_kept_draw_repeats_as_an_ordinary_config_with_the_same_j() {
    let dir = tempfile::tempdir().unwrap();
    let text = experiment(VARY).replace("runs = 4", "runs = 3\nkeep_logs = true");
    let cfg = write(dir.path(), &text);
    let out = dir.path().join("out");
    ok(&run(&cfg, &out, &[], None));
    let r = rows(&out);
    for (scenario, controller, draw) in [("rotational", "alphaGamma", 2), ("vertical", "SMC", 1)] {
        let row = r
            .iter()
            .find(|x| {
                x["scenario"] == scenario
                    && x["controller"] == controller
                    && x["draw"] == draw.to_string()
            })
            .unwrap();
        let kept = out
            .join(scenario)
            .join(controller)
            .join(format!("draw-{draw}"));
        let again = dir.path().join(format!("again-{scenario}-{controller}"));
        let o = stewart()
            .args(["simulate", "--config"])
            .arg(kept.join("config.toml"))
            .arg("--out")
            .arg(&again)
            .output()
            .unwrap();
        ok(&o);
        let mut m = csv::Reader::from_path(again.join("metrics.csv")).unwrap();
        let header = m.headers().unwrap().clone();
        let rec = m.records().next().unwrap().unwrap();
        let col = header.iter().position(|h| h == "cost").unwrap();
        let j: f64 = rec[col].parse().unwrap();
        let j_row = f(row, "cost");
        assert!(
            (j - j_row).abs() <= 1e-9 * j_row.abs(),
            "{scenario}/{controller}/{draw}: {j} vs {j_row}"
        );
        assert!(
            std::fs::read(kept.join("trajectory.csv")).unwrap()
                == std::fs::read(again.join("trajectory.csv")).unwrap(),
            "the kept log and the re-run's differ"
        );
        // Without the pinned model the controller would follow the perturbed plant: another J.
        let config = std::fs::read_to_string(kept.join("config.toml")).unwrap();
        assert!(config.contains("[controller.nominal]"), "{config}");
        let mut skipping = false;
        let text: Vec<&str> = config
            .lines()
            .filter(|l| {
                if l.starts_with('[') {
                    skipping = l.trim() == "[controller.nominal]";
                }
                !skipping
            })
            .collect();
        let unpinned = dir.path().join("unpinned.toml");
        std::fs::write(&unpinned, text.join("\n")).unwrap();
        let other = dir.path().join("unpinned");
        ok(&stewart()
            .args(["simulate", "--config"])
            .arg(&unpinned)
            .arg("--out")
            .arg(&other)
            .output()
            .unwrap());
        assert!(
            std::fs::read(kept.join("trajectory.csv")).unwrap()
                != std::fs::read(other.join("trajectory.csv")).unwrap(),
            "a controller on the perturbed model gives the same log"
        );
    }
}

#[test]
fn a_failing_draw_is_recorded_and_the_others_complete() {
    let dir = tempfile::tempdir().unwrap();
    let mc = r#"
[montecarlo]
runs = 8
seed = 3
[[montecarlo.vary]]
key = "disturbance[*].amplitude"
distribution = "choice"
values = [1.0, 100000.0]
relative = true
"#;
    let cfg = write(dir.path(), &experiment(mc));
    let out = dir.path().join("out");
    let o = run(&cfg, &out, &["--scenario", "rotational"], None);
    ok(&o);
    let r = rows(&out);
    assert_eq!(r.len(), 2 * 8);
    let (bad, good): (Vec<_>, Vec<_>) = r
        .iter()
        .partition(|x| f(x, "disturbance[*].amplitude") > 2.0);
    assert!(!bad.is_empty() && !good.is_empty(), "both values drawn");
    for x in &bad {
        assert_ne!(x["status"], "ok", "draw {}", x["draw"]);
        assert!(
            x["status"].contains("failed") || x["status"].contains("non-finite"),
            "{}",
            x["status"]
        );
        assert_eq!(x["cost"], "");
    }
    for x in &good {
        assert_eq!(x["status"], "ok");
        assert!(f(x, "cost").is_finite());
    }
    let md = std::fs::read_to_string(out.join("montecarlo.md")).unwrap();
    assert!(
        md.contains(&format!("| SMC | J | 8 | {} |", bad.len() / 2)),
        "{md}"
    );
}

/// When no draw completes the files are still written, but the command fails with the
/// first reason.
#[test]
fn every_draw_failing_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let mc = r#"
[montecarlo]
runs = 2
seed = 3
[[montecarlo.vary]]
key = "disturbance[*].amplitude"
distribution = "choice"
values = [100000.0]
relative = true
"#;
    let cfg = write(dir.path(), &experiment(mc));
    let out = dir.path().join("out");
    let o = run(&cfg, &out, &["--scenario", "rotational"], None);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("every draw failed (first reason: "), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let r = rows(&out);
    assert_eq!(r.len(), 2 * 2);
    assert!(r.iter().all(|x| x["status"] != "ok"));
    assert!(out.join("montecarlo.md").exists());
}

fn error_of(montecarlo: &str, extra: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), &experiment(montecarlo));
    let o = run(&cfg, &dir.path().join("out"), extra, None);
    assert!(!o.status.success(), "accepted: {montecarlo}");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn vary(body: &str) -> String {
    format!("[montecarlo]\nruns = 2\n[[montecarlo.vary]]\n{body}\n")
}

#[test]
fn bad_input_names_its_key_path() {
    let cases: Vec<(String, &[&str], &[&str])> = vec![
        (
            vary("key = \"plant.mas\"\ndistribution = \"uniform\"\nlow = 1.0\nhigh = 2.0"),
            &[],
            &["montecarlo.vary[0].key", "plant.mass", "plant.inertia[2]"],
        ),
        (
            vary("key = \"plant.type\"\ndistribution = \"uniform\"\nlow = 1.0\nhigh = 2.0"),
            &[],
            &["montecarlo.vary[0].key", "not a number"],
        ),
        (
            vary("key = \"plant.inertia[7]\"\ndistribution = \"uniform\"\nlow = 1.0\nhigh = 2.0"),
            &[],
            &["montecarlo.vary[0].key", "3 elements"],
        ),
        (
            vary("key = \"plant.mass\"\ndistribution = \"uniform\"\nlow = 2.0\nhigh = 1.0"),
            &[],
            &["montecarlo.vary[0].low", "above high"],
        ),
        (
            vary("key = \"plant.mass\"\ndistribution = \"uniform\"\nlow = -1e308\nhigh = 1e308"),
            &[],
            &["montecarlo.vary[0].high", "too wide"],
        ),
        (
            vary("key = \"plant.mass\"\ndistribution = \"normal\"\nmean = 1.0\nstd = -0.1"),
            &[],
            &["montecarlo.vary[0].std", ">= 0"],
        ),
        (
            vary("key = \"plant.mass\"\ndistribution = \"choice\"\nvalues = []"),
            &[],
            &["montecarlo.vary[0].values", "empty"],
        ),
        (
            vary("key = \"plant.mass\"\ndistribution = \"gauss\"\nmean = 1.0\nstd = 0.1"),
            &[],
            &[
                "montecarlo.vary[0].distribution",
                "uniform",
                "normal",
                "choice",
            ],
        ),
        (
            vary(
                "key = \"plant.com_offset[2]\"\ndistribution = \"uniform\"\nlow = 0.9\nhigh = 1.1\nrelative = true",
            ),
            &[],
            &["montecarlo.vary[0].key", "is 0", "relative = false"],
        ),
        (
            vary(
                "key = \"controller.scheduler.gamma[0]\"\ndistribution = \"uniform\"\nlow = 40.0\nhigh = 60.0",
            ),
            &[],
            &["montecarlo.vary[0].key", "deliberate = true"],
        ),
        (
            "[montecarlo]\nruns = 0\n".to_string(),
            &[],
            &["montecarlo.runs", "1..=100000"],
        ),
        (
            "[montecarlo]\nruns = -1\n".to_string(),
            &[],
            &["montecarlo.runs", "1..=100000", "got -1"],
        ),
        (
            "[montecarlo]\nruns = 100001\n".to_string(),
            &[],
            &["montecarlo.runs", "1..=100000"],
        ),
        (
            "[montecarlo]\nruns = 2\n".to_string(),
            &["--runs", "0"],
            &["--runs", "1..=100000"],
        ),
        (
            "[montecarlo]\nruns = 2\nsamples = 3\n".to_string(),
            &[],
            &["montecarlo.samples", "runs, seed"],
        ),
        (
            String::new(),
            &["--runs", "3"],
            &["--runs", "no [montecarlo]"],
        ),
    ];
    for (mc, extra, needles) in cases {
        let e = error_of(&mc, extra);
        for n in needles {
            assert!(e.contains(n), "`{n}` missing in the error of\n{mc}\n{e}");
        }
        assert!(!e.contains("panicked"), "{e}");
    }
}

#[test]
fn a_deliberate_controller_vary_runs() {
    let dir = tempfile::tempdir().unwrap();
    let mc = vary(
        "key = \"controller.scheduler.gamma[0]\"\ndistribution = \"uniform\"\nlow = 40.0\nhigh = 60.0\ndeliberate = true",
    );
    // The alphaGamma controller has no such key: vary only the SMC.
    let text = experiment(&mc).replace(
        "[[controllers]]\nname = \"alphaGamma\"\n[controllers.controller]\ntype = \"sliding_mode\"\n",
        "",
    );
    let text = text.replace(
        &text[text.find("scheduler = { type = \"fuzzy\"").unwrap()
            ..text.find("[montecarlo]").unwrap()],
        "",
    );
    let cfg = write(dir.path(), &text);
    let out = dir.path().join("out");
    ok(&run(&cfg, &out, &[], None));
    let r = rows(&out);
    assert!(
        r.iter().all(|x| x["status"] == "ok"
            && (40.0..60.0).contains(&f(x, "controller.scheduler.gamma[0]")))
    );
}

#[test]
fn sigint_keeps_the_draws_that_ran_and_marks_the_folder_partial() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let text = experiment(VARY).replace("runs = 4", "runs = 5000");
    let cfg = write(dir.path(), &text);
    let out = dir.path().join("out");
    let mut child = stewart()
        .args(["experiment", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the first chunk is in the CSV, then interrupt.
    let csv = out.join("montecarlo.csv");
    let start = Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 3 {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no draws written"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // SAFETY: kill(2) with the pid of our own, not yet reaped, child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("did not stop after SIGINT");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    assert_eq!(status.code(), Some(130));
    let partial = std::fs::read_to_string(out.join("PARTIAL")).unwrap();
    assert!(partial.contains("interrupted by SIGINT"), "{partial}");
    let r = rows(&out);
    assert!(!r.is_empty() && r.len() < 2 * 2 * 5000, "{} rows", r.len());
    // Every row is whole: ok with a cost, or stopped by the signal.
    for x in &r {
        assert!(
            x["status"] == "ok" || x["status"].contains("SIGINT"),
            "{}",
            x["status"]
        );
    }
    let md = std::fs::read_to_string(out.join("montecarlo.md")).unwrap();
    assert!(md.contains("Incomplete"), "{md}");
    assert!(!out.join("rotational/montecarlo_cost.png").exists());
}

#[test]
fn a_draw_of_the_realistic_config_repeats_with_its_encoder_noise() {
    let dir = tempfile::tempdir().unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/realistic-experiment.toml");
    let fis = format!("\"{}/configs/fis/", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("keep_logs = false", "keep_logs = true")
        .replace("\"fis/", &fis);
    let cfg = write(dir.path(), &text);
    let out = dir.path().join("out");
    let args = ["--runs", "2", "--duration", "0.5", "--scenario", "vertical"];
    ok(&run(&cfg, &out, &args, None));
    let r = rows(&out);
    assert_eq!(r.len(), 2 * 8);
    assert!(r.iter().all(|x| x["status"] == "ok"), "{r:?}");
    for controller in ["SMC", "alphaGamma-tuned"] {
        let kept = out.join("vertical").join(controller);
        let (a, b) = (kept.join("draw-0"), kept.join("draw-1"));
        let seed = |d: &Path| {
            let c = std::fs::read_to_string(d.join("config.toml")).unwrap();
            let start = c.find("[sensor]").unwrap();
            c[start..]
                .lines()
                .find(|l| l.starts_with("seed"))
                .unwrap()
                .to_string()
        };
        assert_ne!(seed(&a), seed(&b), "the encoder noise is drawn anew");
        let again = dir.path().join(format!("again-{controller}"));
        ok(&stewart()
            .args(["simulate", "--config"])
            .arg(b.join("config.toml"))
            .arg("--out")
            .arg(&again)
            .output()
            .unwrap());
        let (kept, rerun) = (
            std::fs::read_to_string(b.join("trajectory.csv")).unwrap(),
            std::fs::read_to_string(again.join("trajectory.csv")).unwrap(),
        );
        let first_diff = kept.lines().zip(rerun.lines()).position(|(x, y)| x != y);
        assert!(
            first_diff.is_none() && kept.len() == rerun.len(),
            "{controller}: the kept log and the re-run's differ at line {first_diff:?}"
        );
    }
}

#[test]
fn w_du_adds_its_term_to_j_and_reports_it() {
    let dir = tempfile::tempdir().unwrap();
    let plain = write(dir.path(), &experiment(VARY));
    let weighted_text =
        experiment(VARY).replace("[reference]", "[metrics]\nw_du = 0.5\n\n[reference]");
    let weighted = dir.path().join("weighted.toml");
    std::fs::write(&weighted, weighted_text).unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    ok(&run(&plain, &a, &["--runs", "2"], None));
    ok(&run(&weighted, &b, &["--runs", "2"], None));
    for (x, y) in rows(&a).iter().zip(&rows(&b)) {
        assert_eq!(f(x, "cost_du"), 0.0);
        assert_eq!(x["du_squared"], y["du_squared"], "the same runs");
        let du = f(y, "du_squared");
        assert!(du > 0.0);
        assert!((f(y, "cost_du") - 0.5 * du).abs() <= 1e-12 * du);
        let j = f(x, "cost") + 0.5 * du;
        assert!(
            (f(y, "cost") - j).abs() <= 1e-12 * j,
            "{} vs {j}",
            f(y, "cost")
        );
    }
    let md = std::fs::read_to_string(b.join("montecarlo.md")).unwrap();
    assert!(md.contains("J_du (w_du term)"), "{md}");
    // `simulate` reports the term as columns of metrics.csv too.
    let run_cfg =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper.toml"))
            .unwrap()
            .replace(
                "\"fis/",
                &format!("\"{}/configs/fis/", env!("CARGO_MANIFEST_DIR")),
            )
            .replace("[reference]", "[metrics]\nw_du = 0.5\n\n[reference]");
    let path = dir.path().join("run.toml");
    std::fs::write(&path, run_cfg).unwrap();
    let out = dir.path().join("sim");
    ok(&stewart()
        .args(["simulate", "--duration", "0.3", "--config"])
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap());
    let header = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert!(
        header
            .lines()
            .next()
            .unwrap()
            .ends_with("cost,du_squared,cost_du"),
        "{header}"
    );
}

/// The `draw-<i>` folders below `out`, as `<scenario>/<controller>/<draw folder>`, sorted.
fn draw_folders(out: &Path) -> Vec<String> {
    let mut found = Vec::new();
    for s in ["rotational", "vertical"] {
        for c in ["SMC", "alphaGamma"] {
            let Ok(entries) = std::fs::read_dir(out.join(s).join(c)) else {
                continue;
            };
            for e in entries {
                let e = e.unwrap();
                let name = e.file_name().into_string().unwrap();
                if e.file_type().unwrap().is_dir() && name.starts_with("draw") {
                    found.push(format!("{s}/{c}/{name}"));
                }
            }
        }
    }
    found.sort();
    found
}

#[test]
fn a_smaller_run_into_the_same_folder_leaves_no_stale_draw_logs() {
    let dir = tempfile::tempdir().unwrap();
    let text = experiment(VARY).replace("runs = 4", "runs = 3\nkeep_logs = true");
    let cfg = write(dir.path(), &text);
    let out = dir.path().join("out");
    ok(&run(&cfg, &out, &[], None));
    let all = |draws: &[u64]| -> Vec<String> {
        let mut v: Vec<String> = ["rotational", "vertical"]
            .iter()
            .flat_map(|s| {
                ["SMC", "alphaGamma"]
                    .iter()
                    .flat_map(move |c| draws.iter().map(move |d| format!("{s}/{c}/draw-{d}")))
            })
            .collect();
        v.sort();
        v
    };
    assert_eq!(draw_folders(&out), all(&[0, 1, 2]));
    // What the user put there: a note, a folder the draw pattern does not name exactly, and a
    // file of theirs in a draw folder that is about to go stale.
    let smc = out.join("rotational").join("SMC");
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::create_dir(smc.join("draw-01")).unwrap();
    std::fs::write(smc.join("draw-01").join("trajectory.csv"), "mine").unwrap();
    std::fs::write(smc.join("draw-2").join("remark.txt"), "mine").unwrap();

    ok(&run(&cfg, &out, &["--runs", "1"], None));
    assert_eq!(
        rows(&out).len(),
        4,
        "one draw of each scenario × controller"
    );
    let mut expected = all(&[0]);
    expected.extend(["rotational/SMC/draw-01", "rotational/SMC/draw-2"].map(String::from));
    expected.sort();
    assert_eq!(draw_folders(&out), expected);
    let names = |d: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        v.sort();
        v
    };
    assert_eq!(
        names(&smc.join("draw-2")),
        ["remark.txt"],
        "only the user's file"
    );
    assert_eq!(
        names(&smc.join("draw-0")),
        ["config.toml", "trajectory.csv"]
    );
    for (file, text) in [
        (out.join("notes.txt"), "mine"),
        (smc.join("draw-01").join("trajectory.csv"), "mine"),
        (smc.join("draw-2").join("remark.txt"), "mine"),
    ] {
        assert_eq!(std::fs::read_to_string(&file).unwrap(), text, "{file:?}");
    }

    // Without keep_logs no draw's log is left at all.
    let plain = dir.path().join("plain.toml");
    std::fs::write(
        &plain,
        text.replace("keep_logs = true", "keep_logs = false"),
    )
    .unwrap();
    ok(&run(&plain, &out, &["--runs", "1"], None));
    assert_eq!(
        draw_folders(&out),
        ["rotational/SMC/draw-01", "rotational/SMC/draw-2"]
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
}
