//! End to end: the signal policy of the long-running commands (`simulate`, `experiment`,
//! `paper`, `tune`), the time budget of `tune`, and the removal of a command's own stale
//! outputs. Each test spawns the built binary and signals it as a user's Ctrl-C or a
//! service manager's SIGTERM would.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};
use stewart::figures::closed_loop::SCENARIO_FIGURES;

/// Exit status of an interrupted command.
const INTERRUPTED: i32 = 130;

fn stewart() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_stewart"));
    c.stdout(Stdio::null()).stderr(Stdio::piped());
    c
}

/// The bundled single-run config, with its `.fis` paths made absolute and `duration` set.
fn paper_config(duration: f64) -> String {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(Path::new(root).join("configs/paper.toml")).unwrap();
    let text = text.replace("\"fis/", &format!("\"{root}/configs/fis/"));
    let (head, tail) = text
        .split_once("duration = 10.0")
        .expect("paper.toml has duration");
    format!("{head}duration = {duration:?}{tail}")
}

/// The bundled config with a fixed scheduler (α = 5, Γ = 50) in place of the fuzzy one.
fn fixed_config(duration: f64) -> String {
    let text = paper_config(duration);
    let (head, rest) = text.split_once("[controller.scheduler]").unwrap();
    let (_, runtime) = rest.split_once("[runtime]").unwrap();
    format!(
        "{head}[controller.scheduler]\ntype = \"fixed\"\nalpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]\n\
         gamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0]\n\n[runtime]{runtime}"
    )
}

/// An experiment of one scenario and two fixed-SMC controllers `a` and `b`.
fn experiment_config(duration: f64) -> String {
    let text = paper_config(duration);
    let (shared, _) = text.split_once("[[disturbance]]").unwrap();
    let controller = |name: &str, gain: f64| {
        format!(
            "[[controllers]]\nname = \"{name}\"\n[controllers.controller]\ntype = \"sliding_mode\"\n\
             reaching_law = {{ type = \"linear\" }}\nscheduler = {{ type = \"fixed\", \
             alpha = [{gain:?}, {gain:?}, {gain:?}, {gain:?}, {gain:?}, {gain:?}], \
             gamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0] }}\n\n"
        )
    };
    format!(
        "{shared}[[scenario]]\nname = \"rot\"\ndisturbance = [{{ component = \"mx\", start = 2.0, \
         end = 8.0, amplitude = 0.05 }}]\n\n{}{}",
        controller("a", 5.0),
        controller("b", 6.0)
    )
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: kill(2) with the pid of our own, not yet reaped, child.
    assert_eq!(
        unsafe { libc::kill(child.id() as i32, sig) },
        0,
        "kill failed"
    );
}

/// Waits for the child at most `limit`; kills it (and fails) after that.
fn wait_within(mut child: Child, limit: Duration) -> (ExitStatus, Duration, String) {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read as _;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (status, start.elapsed(), err);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the command did not exit within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Waits until `path` exists with at least `bytes` bytes (the command is under way).
fn wait_for_file(path: &Path, bytes: u64) {
    let start = Instant::now();
    while std::fs::metadata(path).map_or(true, |m| m.len() < bytes) {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Checks a log of a stopped run: whole lines, each with the header's field count, and a
/// `PARTIAL` that names the signal and the step, which is the number of rows in the log.
fn check_interrupted_run(dir: &Path, sig_name: &str, steps: u64) {
    let log = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    assert!(log.ends_with('\n'), "the log ends mid-line");
    let mut lines = log.lines();
    let fields = lines.next().unwrap().split(',').count();
    let mut rows = 0u64;
    for (i, line) in lines.enumerate() {
        assert_eq!(line.split(',').count(), fields, "row {i}: {line}");
        rows += 1;
    }
    assert!(rows > 0, "no rows in {}", dir.display());
    let partial = std::fs::read_to_string(dir.join("PARTIAL")).unwrap();
    let want = format!("interrupted by {sig_name} at step {rows} of {steps}");
    assert!(
        partial.starts_with(&want),
        "{partial:?} should start with {want:?}"
    );
}

fn simulate_is_stopped_cleanly_by(sig: i32, sig_name: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write(tmp.path(), "long.toml", &paper_config(1000.0));
    let out = tmp.path().join("out");
    let child = stewart()
        .args(["simulate", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .spawn()
        .unwrap();
    wait_for_file(&out.join("trajectory.csv"), 1);
    std::thread::sleep(Duration::from_millis(500));
    signal(&child, sig);
    let (status, took, err) = wait_within(child, Duration::from_secs(10));
    assert_eq!(status.code(), Some(INTERRUPTED), "{err}");
    assert!(took < Duration::from_secs(2), "stopping took {took:?}");
    assert!(
        err.contains(&format!("interrupted by {sig_name} at step")),
        "{err}"
    );
    check_interrupted_run(&out, sig_name, 1_000_000);
    let md = std::fs::read_to_string(out.join("metrics.md")).unwrap();
    assert!(md.contains("controller (incomplete)"), "{md}");
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "{csv}");
    assert!(
        !out.join("tracking_error.png").exists(),
        "an interrupted run draws no figures"
    );
}

#[test]
fn sigint_stops_simulate_at_a_row_with_partial_and_incomplete_metrics() {
    simulate_is_stopped_cleanly_by(libc::SIGINT, "SIGINT");
}

#[test]
fn sigterm_stops_simulate_at_a_row_with_partial_and_incomplete_metrics() {
    simulate_is_stopped_cleanly_by(libc::SIGTERM, "SIGTERM");
}

#[test]
fn a_second_sigint_right_after_the_first_exits_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write(tmp.path(), "long.toml", &paper_config(1000.0));
    let out = tmp.path().join("out");
    let child = stewart()
        .args(["simulate", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .spawn()
        .unwrap();
    wait_for_file(&out.join("trajectory.csv"), 1);
    signal(&child, libc::SIGINT);
    signal(&child, libc::SIGINT);
    let (status, took, err) = wait_within(child, Duration::from_secs(10));
    assert_eq!(status.code(), Some(INTERRUPTED), "{err}");
    assert!(took < Duration::from_secs(1), "exiting took {took:?}");
}

#[test]
fn a_second_signal_skips_the_clean_stop() {
    // A clean stop of tune writes its results and then draws its figures, which takes a
    // while; a second signal at once ends the process before the figures.
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write(tmp.path(), "long.toml", &paper_config(1000.0));
    let out = tmp.path().join("tune");
    let child = tune(&cfg, &out, &["--system", "both"]).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    signal(&child, libc::SIGINT);
    signal(&child, libc::SIGTERM);
    let (status, _, err) = wait_within(child, Duration::from_secs(10));
    assert_eq!(status.code(), Some(INTERRUPTED), "{err}");
    assert!(
        !out.join("convergence.png").exists(),
        "the clean stop ran to the end"
    );
}

#[test]
fn sigterm_stops_an_experiment_skips_runs_not_started_and_replaces_old_tables() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write(tmp.path(), "exp.toml", &experiment_config(1000.0));
    let out = tmp.path().join("out");
    // An earlier complete experiment in the same folder: its tables and a run's log.
    std::fs::create_dir_all(out.join("rot/b")).unwrap();
    write(&out, "metrics.md", "old table\n");
    write(&out, "metrics.csv", "old table\n");
    write(&out.join("rot/b"), "trajectory.csv", "old,log\n1,2\n");
    write(&out.join("rot"), "alpha.png", "old figure");
    write(&out, "notes.txt", "the user's own file");
    let child = stewart()
        .args(["experiment", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        // One thread: one run under way, the other not started when the signal comes.
        .env("RAYON_NUM_THREADS", "1")
        .spawn()
        .unwrap();
    wait_for_file(&out.join("rot/a/trajectory.csv"), 1);
    std::thread::sleep(Duration::from_millis(500));
    signal(&child, libc::SIGTERM);
    let (status, _, err) = wait_within(child, Duration::from_secs(10));
    assert_eq!(status.code(), Some(INTERRUPTED), "{err}");
    check_interrupted_run(&out.join("rot/a"), "SIGTERM", 1_000_000);
    // The run not started: its old log is gone, the folder says why.
    let partial = std::fs::read_to_string(out.join("rot/b/PARTIAL")).unwrap();
    assert_eq!(partial, "not started: interrupted by SIGTERM\n");
    let log = std::fs::read_to_string(out.join("rot/b/trajectory.csv")).unwrap();
    assert_eq!(log.lines().count(), 1, "only the header: {log}");
    assert!(log.starts_with("t,"), "{log}");
    // The tables are the new ones, with the run that ran, marked incomplete.
    let md = std::fs::read_to_string(out.join("metrics.md")).unwrap();
    assert!(md.contains("| rot | a (incomplete) |"), "{md}");
    assert!(!md.contains("old table") && !md.contains("| b"), "{md}");
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "{csv}");
    assert!(!out.join("rot/alpha.png").exists(), "stale figure kept");
    assert!(
        out.join("notes.txt").exists(),
        "a file of the user's was removed"
    );
    assert!(err.contains("1 of 2 runs started"), "{err}");
}

#[test]
fn sigint_stops_paper_with_every_log_whole_and_incomplete_metrics() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("paper");
    std::fs::create_dir_all(&out).unwrap();
    write(&out, "metrics.md", "old table\n");
    let child = stewart()
        .args(["paper", "--duration", "1000", "--out"])
        .arg(&out)
        .spawn()
        .unwrap();
    wait_for_file(&out.join("rotational/SMC/trajectory.csv"), 1);
    std::thread::sleep(Duration::from_millis(500));
    signal(&child, libc::SIGINT);
    let (status, _, err) = wait_within(child, Duration::from_secs(15));
    assert_eq!(status.code(), Some(INTERRUPTED), "{err}");
    let md = std::fs::read_to_string(out.join("metrics.md")).unwrap();
    assert!(!md.contains("old table"), "{md}");
    assert!(md.contains("(incomplete)"), "{md}");
    let mut started = 0;
    for scenario in std::fs::read_dir(&out).unwrap() {
        let scenario = scenario.unwrap().path();
        if !scenario.is_dir() {
            continue;
        }
        for run in std::fs::read_dir(&scenario).unwrap() {
            let run = run.unwrap().path();
            let partial = std::fs::read_to_string(run.join("PARTIAL")).unwrap();
            if partial.starts_with("not started") {
                continue;
            }
            check_interrupted_run(&run, "SIGINT", 1_000_000);
            started += 1;
        }
    }
    assert!(started >= 1, "no run was under way");
    // The table holds the runs that ran, each marked incomplete, and no other.
    let rows = md.lines().filter(|l| l.starts_with("| ")).count();
    assert_eq!(rows, 1 + started, "{md}");
    assert_eq!(md.matches("(incomplete)").count(), started, "{md}");
}

/// `tune` of a single-run config with `args` into `out`.
fn tune(cfg: &Path, out: &Path, args: &[&str]) -> Command {
    let mut c = stewart();
    c.arg("tune")
        .arg("--config")
        .arg(cfg)
        .arg("--out")
        .arg(out)
        .args(args);
    c
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn tune_max_time_holds_within_one_long_evaluation() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write(tmp.path(), "long.toml", &paper_config(1000.0));
    let out = tmp.path().join("tune");
    let child = tune(&cfg, &out, &["--system", "alpha", "--max-time", "1"])
        .spawn()
        .unwrap();
    let (status, took, err) = wait_within(child, Duration::from_secs(30));
    assert!(status.success(), "{err}");
    assert!(took < Duration::from_secs(3), "a 1 s budget took {took:?}");
    let s = summary(&out);
    assert_eq!(s["stop_reason"], "time budget reached", "{s}");
    assert_eq!(s["interrupted"], false, "{s}");
    // The start point's run was cut short: its J is not known.
    assert!(s["start_cost"].is_null(), "{s}");
    assert!(out.join("tuned_alpha.fis").exists());
}

#[test]
fn sigint_stops_tune_with_the_best_point_so_far_marked_interrupted() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write(tmp.path(), "run.toml", &paper_config(3.0));
    let out = tmp.path().join("tune");
    let child = tune(&cfg, &out, &["--system", "both"]).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    signal(&child, libc::SIGINT);
    let (status, took, err) = wait_within(child, Duration::from_secs(20));
    assert_eq!(status.code(), Some(INTERRUPTED), "{err}");
    assert!(took < Duration::from_secs(3), "stopping took {took:?}");
    let s = summary(&out);
    assert_eq!(s["interrupted"], true, "{s}");
    assert_eq!(s["stop_reason"], "interrupted by SIGINT", "{s}");
    // The best point found so far: never worse than the start, and it is what was written.
    let start = s["start_cost"].as_f64().expect("the start point finished");
    let best = s["final_cost"].as_f64().unwrap();
    assert!(best <= start, "{s}");
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let last = history.lines().last().unwrap();
    let fields: Vec<&str> = last.split(',').collect();
    assert_eq!(
        fields[1].parse::<u64>().unwrap(),
        s["evaluations"].as_u64().unwrap(),
        "{history}\n{s}"
    );
    // serde_json's default float parser may be one ulp off.
    let logged = fields[2].parse::<f64>().unwrap();
    assert!(
        (logged - best).abs() <= 4.0 * f64::EPSILON * best,
        "{logged} {best}"
    );
    for f in [
        "tuned_alpha.fis",
        "tuned_gamma.fis",
        "table.txt",
        "convergence.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
}

#[test]
fn a_later_alpha_tuning_leaves_no_tuned_gamma_fis() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write(tmp.path(), "run.toml", &paper_config(0.2));
    let out = tmp.path().join("tune");
    write(tmp.path(), "keep.txt", "");
    for system in ["gamma", "alpha"] {
        let o = tune(&cfg, &out, &["--system", system, "--max-evaluations", "3"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert!(out.join("tuned_alpha.fis").exists());
    assert!(out.join("surface_alpha.png").exists());
    for stale in ["tuned_gamma.fis", "surface_gamma.png", "surface_gamma.csv"] {
        assert!(
            !out.join(stale).exists(),
            "{stale} of the gamma tuning kept"
        );
    }
    assert_eq!(summary(&out)["system"], "alpha");
}

#[test]
fn a_fixed_simulate_after_a_fuzzy_one_leaves_no_alpha_png() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    for (name, text) in [
        ("fuzzy.toml", paper_config(0.3)),
        ("fixed.toml", fixed_config(0.3)),
    ] {
        let cfg = write(tmp.path(), name, &text);
        let o = stewart()
            .args(["simulate", "--config"])
            .arg(&cfg)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        if name == "fuzzy.toml" {
            assert!(out.join("alpha.png").exists() && out.join("gamma.png").exists());
            write(&out, "notes.txt", "the user's own file");
        }
        // Every figure drawn is one the command knows to remove.
        for entry in std::fs::read_dir(&out).unwrap() {
            let file = entry.unwrap().file_name().into_string().unwrap();
            if file.ends_with(".png") {
                assert!(SCENARIO_FIGURES.contains(&file.as_str()), "{file}");
            }
        }
    }
    assert!(out.join("tracking_error.png").exists());
    assert!(
        !out.join("alpha.png").exists(),
        "alpha.png of the fuzzy run kept"
    );
    assert!(
        !out.join("gamma.png").exists(),
        "gamma.png of the fuzzy run kept"
    );
    assert!(
        out.join("notes.txt").exists(),
        "a file of the user's was removed"
    );
}
