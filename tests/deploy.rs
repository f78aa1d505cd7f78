//! End-to-end runs of `stewart plant`, `stewart controller` and `stewart deploy` as separate
//! processes over iceoryx2 (SPEC §7), spawned from the built binary as a user would.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_stewart");

/// A scratch folder of one test under cargo's target tmp dir, emptied first.
fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("deploy-{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// An instance name no other test (or concurrent test run) uses.
fn instance(test: &str) -> String {
    format!("t{}-{test}", std::process::id())
}

/// Writes a config of the paper's platform, fixed-gain SMC, with the given run length and
/// `[runtime]` lines (gains as `gamma` so that two configs can differ).
fn write_config(dir: &Path, name: &str, duration: f64, gamma: f64, runtime: &str) -> PathBuf {
    let text = format!(
        r#"
[simulation]
duration = {duration}
dt = 0.001
integrator = "rk4"
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"
base_radius = 0.20
platform_radius = 0.10
base_joint_spacing_deg = 20.0
platform_joint_spacing_deg = 100.0
mass = 1.1324
inertia = [0.0025, 0.0025, 0.005]
gravity = 9.81
force_limit = 100.0

[reference]
type = "paper"

[[disturbance]]
component = "mx"
start = 0.5
end = 1.5
amplitude = 0.05

[controller]
type = "sliding_mode"
reaching_law = {{ type = "linear" }}

[controller.scheduler]
type = "fixed"
alpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
gamma = [{gamma}, {gamma}, {gamma}, {gamma}, {gamma}, {gamma}]

[runtime]
{runtime}
"#
    );
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// A spawned `stewart` process whose stderr lines are collected as they come.
struct Proc {
    child: Child,
    lines: Receiver<String>,
    seen: Vec<String>,
}

impl Proc {
    fn spawn(args: &[&str]) -> Proc {
        let mut child = Command::new(BIN)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn stewart");
        let (tx, rx) = channel();
        for stream in [
            Box::new(child.stderr.take().unwrap()) as Box<dyn std::io::Read + Send>,
            Box::new(child.stdout.take().unwrap()),
        ] {
            let tx = tx.clone();
            std::thread::spawn(move || {
                for line in BufReader::new(stream).lines().map_while(Result::ok) {
                    if tx.send(line).is_err() {
                        break;
                    }
                }
            });
        }
        Proc {
            child,
            lines: rx,
            seen: Vec::new(),
        }
    }

    /// Waits for an output line containing `needle`; returns it.
    fn wait_for(&mut self, needle: &str, timeout: Duration) -> String {
        if let Some(l) = self.seen.iter().find(|l| l.contains(needle)) {
            return l.clone();
        }
        let end = Instant::now() + timeout;
        while let Some(left) = end.checked_duration_since(Instant::now()) {
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    self.seen.push(line.clone());
                    if line.contains(needle) {
                        return line;
                    }
                }
                Err(_) => break,
            }
        }
        panic!(
            "no line with {needle:?} within {timeout:?}; got:\n{}",
            self.seen.join("\n")
        );
    }

    /// Waits for the process to exit; returns its status and all its output.
    fn finish(mut self, timeout: Duration) -> (ExitStatus, String) {
        let end = Instant::now() + timeout;
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s;
            }
            if Instant::now() > end {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!(
                    "still running after {timeout:?}; output:\n{}",
                    self.seen.join("\n")
                );
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        // The reader threads end with the pipes.
        while let Ok(line) = self.lines.recv_timeout(Duration::from_secs(2)) {
            self.seen.push(line);
        }
        (status, self.seen.join("\n"))
    }

    fn pid(&self) -> i32 {
        self.child.id() as i32
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

fn kill(pid: i32, sig: i32) {
    // SAFETY: sending a signal to a pid this test started.
    assert_eq!(unsafe { libc::kill(pid, sig) }, 0, "kill({pid}, {sig})");
}

fn alive(pid: i32) -> bool {
    // A zombie still answers kill(0); look at its state instead.
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !stat
            .rsplit(')')
            .next()
            .is_some_and(|rest| rest.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

/// The pid after `word` in a line like `deploy: ... plant pid 12, controller pid 13`.
fn pid_after(line: &str, word: &str) -> i32 {
    let tail = &line[line
        .find(word)
        .unwrap_or_else(|| panic!("{word} in {line}"))
        + word.len()..];
    tail.trim_start()
        .split(|c: char| !c.is_ascii_digit())
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

fn run(args: &[&str], timeout: Duration) -> (ExitStatus, String) {
    Proc::spawn(args).finish(timeout)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The trajectory log as a header and rows of numbers.
fn read_log(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

fn latency_csv(dir: &Path) -> Vec<(String, f64)> {
    let text = std::fs::read_to_string(dir.join("latency.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("metric,value"));
    lines
        .map(|l| {
            let (k, v) = l.split_once(',').unwrap();
            (k.to_string(), v.parse().unwrap())
        })
        .collect()
}

fn metric(m: &[(String, f64)], name: &str) -> f64 {
    m.iter()
        .find(|(k, _)| k == name)
        .unwrap_or_else(|| panic!("no {name}"))
        .1
}

const LONG: Duration = Duration::from_secs(60);

/// Runs `stewart simulate` of `cfg` into `out` and returns its log's bytes.
fn simulate_log(cfg: &Path, out: &Path) -> Vec<u8> {
    let (st, text) = run(&["simulate", "--config", s(cfg), "--out", s(out)], LONG);
    assert!(st.success(), "simulate failed:\n{text}");
    std::fs::read(out.join("trajectory.csv")).unwrap()
}

#[test]
fn lockstep_deploy_log_is_byte_identical_to_simulate() {
    let dir = scratch("lockstep");
    let inst = instance("lockstep");
    let cfg = write_config(
        &dir,
        "run.toml",
        2.0,
        50.0,
        &format!("instance = \"{inst}\""),
    );
    let a = simulate_log(&cfg, &dir.join("sim"));
    let (st, out) = run(
        &["deploy", "--config", s(&cfg), "--out", s(&dir.join("dep"))],
        LONG,
    );
    assert!(st.success(), "deploy failed:\n{out}");
    assert!(out.contains("deploy summary"), "{out}");
    let b = std::fs::read(dir.join("dep/trajectory.csv")).unwrap();
    assert_eq!(a.len(), b.len(), "log sizes differ");
    assert!(a == b, "the lockstep log differs from simulate's");
    assert_eq!(read_log(&dir.join("dep/trajectory.csv")).1.len(), 2000);
}

/// The report of a lockstep deploy is `simulate`'s: `metrics.csv` byte for byte, with the
/// chattering term of `[metrics] w_du` (J and `cost_du`) that the deploy's replay once left out.
#[test]
fn lockstep_deploy_metrics_equal_simulate_with_w_du() {
    let dir = scratch("lockstep-du");
    let inst = instance("lockstep-du");
    let runtime = format!("instance = \"{inst}\"\n\n[metrics]\nw_du = 1.0");
    let cfg = write_config(&dir, "run.toml", 1.0, 50.0, &runtime);
    simulate_log(&cfg, &dir.join("sim"));
    let (st, out) = run(
        &["deploy", "--config", s(&cfg), "--out", s(&dir.join("dep"))],
        LONG,
    );
    assert!(st.success(), "deploy failed:\n{out}");
    let a = std::fs::read_to_string(dir.join("sim/metrics.csv")).unwrap();
    let b = std::fs::read_to_string(dir.join("dep/metrics.csv")).unwrap();
    let header: Vec<&str> = a.lines().next().unwrap().split(',').collect();
    assert!(header.contains(&"cost_du"), "{}", a.lines().next().unwrap());
    // The chattering term is there and counts: J exceeds its part without it.
    let row: Vec<&str> = a.lines().nth(1).unwrap().split(',').collect();
    let at = |name: &str| -> f64 {
        let i = header.iter().position(|h| *h == name).unwrap();
        row[i].parse().unwrap()
    };
    assert!(at("cost_du") > 0.0 && at("cost") > at("cost_du"), "{a}");
    assert_eq!(a, b, "deploy's metrics.csv differs from simulate's");
}

#[test]
fn lockstep_with_spin_wait_is_identical_too() {
    let dir = scratch("spin");
    let inst = instance("spin");
    let cfg = write_config(
        &dir,
        "run.toml",
        0.5,
        50.0,
        &format!("instance = \"{inst}\"\nwait = \"spin\""),
    );
    let sim = simulate_log(&cfg, &dir.join("sim"));
    let (st, out) = run(
        &["deploy", "--config", s(&cfg), "--out", s(&dir.join("dep"))],
        LONG,
    );
    assert!(st.success(), "{out}");
    assert!(out.contains("spin wait"), "{out}");
    assert!(sim == std::fs::read(dir.join("dep/trajectory.csv")).unwrap());
}

#[test]
fn realtime_1khz_for_2s_completes_and_reports_statistics() {
    let dir = scratch("realtime");
    let inst = instance("realtime");
    // Mode from the command line wins over the config's lockstep.
    let cfg = write_config(
        &dir,
        "run.toml",
        2.0,
        50.0,
        &format!("mode = \"lockstep\"\ninstance = \"{inst}\""),
    );
    let out_dir = dir.join("out");
    let (st, out) = run(
        &[
            "deploy",
            "--config",
            s(&cfg),
            "--out",
            s(&out_dir),
            "--mode",
            "realtime",
        ],
        LONG,
    );
    assert!(st.success(), "{out}");
    for word in ["latency", "p50", "p99", "p99.9", "missed deadlines"] {
        assert!(out.contains(word), "summary lacks {word}:\n{out}");
    }
    let m = latency_csv(&out_dir);
    assert_eq!(metric(&m, "steps"), 2000.0);
    let counted = metric(&m, "on_time") + metric(&m, "late") + metric(&m, "missing");
    assert_eq!(counted, 2000.0, "every step is on time, late or missing");
    assert!(
        metric(&m, "latency_count") > 1000.0,
        "most commands measured"
    );
    let (p50, p99, p999, max) = (
        metric(&m, "latency_p50_us"),
        metric(&m, "latency_p99_us"),
        metric(&m, "latency_p99_9_us"),
        metric(&m, "latency_max_us"),
    );
    assert!(
        0.0 < p50 && p50 <= p99 && p99 <= p999 && p999 <= max,
        "{m:?}"
    );
    let (header, rows) = read_log(&out_dir.join("trajectory.csv"));
    assert_eq!(rows.len(), 2000);
    assert_eq!(
        &header[header.len() - 4..],
        ["cmd_seq", "cmd_age", "outage", "cmd_latency_us"]
    );
    let seq = column(&header, "cmd_seq");
    for (k, r) in rows.iter().enumerate() {
        assert!(
            r[seq] <= k as f64,
            "row {k} applied a command from the future"
        );
    }
    // Each row's cmd_latency_us is the latency of the command it applied: one of the samples
    // the statistics were drawn from, so within their range, and the same for rows that
    // applied the same command. Only the handshake's command is untimed (NaN).
    let lat = column(&header, "cmd_latency_us");
    let mut first_timed = None;
    for (k, r) in rows.iter().enumerate() {
        if r[lat].is_nan() {
            assert_eq!(
                r[seq], 0.0,
                "row {k}: only the handshake's command is untimed"
            );
            continue;
        }
        first_timed.get_or_insert(k);
        assert!(
            r[lat] > 0.0 && r[lat] <= max,
            "row {k}: {} µs, max {max}",
            r[lat]
        );
        if k > 0 && rows[k - 1][seq] == r[seq] && !rows[k - 1][lat].is_nan() {
            assert_eq!(
                rows[k - 1][lat],
                r[lat],
                "row {k}: the same command, the same latency"
            );
        }
    }
    assert!(
        first_timed.is_some_and(|k| k < 10),
        "the commands are timed from the start"
    );
    let timed = rows.iter().filter(|r| !r[lat].is_nan());
    let largest = timed.map(|r| r[lat]).fold(0.0, f64::max);
    assert!(largest <= max);
}

#[test]
fn killed_controller_is_restarted_and_the_plant_holds_the_last_command() {
    let dir = scratch("restart");
    let inst = instance("restart");
    let cfg = write_config(
        &dir,
        "run.toml",
        2.5,
        50.0,
        &format!(
            "mode = \"realtime\"\ninstance = \"{inst}\"\nrestart = \"on-failure\"\n\
             fallback = \"hold_last\"\ncommand_timeout = 0.01"
        ),
    );
    let out_dir = dir.join("out");
    let mut deploy = Proc::spawn(&["deploy", "--config", s(&cfg), "--out", s(&out_dir)]);
    let line = deploy.wait_for("controller pid", LONG);
    let controller = pid_after(&line, "controller pid");
    deploy.wait_for("connected to the plant", LONG);
    std::thread::sleep(Duration::from_millis(600));
    kill(controller, libc::SIGKILL);
    deploy.wait_for("restarted (1/", LONG);
    let (st, out) = deploy.finish(LONG);
    assert!(st.success(), "{out}");
    assert!(out.contains("applying fallback"), "{out}");
    assert!(out.contains("resuming"), "{out}");
    let (header, rows) = read_log(&out_dir.join("trajectory.csv"));
    assert_eq!(rows.len(), 2500, "one row per cycle");
    for (k, r) in rows.iter().enumerate() {
        assert!(
            (r[0] - k as f64 * 0.001).abs() < 1e-12,
            "gap in t at row {k}"
        );
    }
    let outage = column(&header, "outage");
    let seq = column(&header, "cmd_seq");
    let marked: Vec<usize> = (0..rows.len())
        .filter(|&k| rows[k][outage] == 1.0)
        .collect();
    assert!(!marked.is_empty(), "the outage is marked");
    let age = column(&header, "cmd_age");
    for &k in &marked {
        assert!(rows[k][age] > 0.01, "row {k} marked with a fresh command");
    }
    // Hold-last: every marked row applies the forces of the last command before the outage.
    let taus: Vec<usize> = (1..=6)
        .map(|i| column(&header, &format!("tau_{i}")))
        .collect();
    let first = marked[0];
    let held = rows[first][seq] as usize;
    for &k in &marked[..marked
        .iter()
        .take_while(|&&k| rows[k][seq] as usize == held)
        .count()]
    {
        for &c in &taus {
            assert_eq!(
                rows[k][c], rows[first][c],
                "row {k} did not hold the last command"
            );
        }
    }
    // Recovered: the last rows are live again and track as closely as a healthy run.
    let tail = &rows[rows.len() - 300..];
    // Live again (a loaded machine may add a stall of its own, hence not all rows).
    let live = tail.iter().filter(|r| r[outage] == 0.0).count();
    assert!(
        live * 10 >= tail.len() * 9,
        "only {live} of the last rows are live"
    );
    for c in ["x", "y", "z"] {
        let e = column(&header, &format!("e_{c}"));
        let worst = tail.iter().map(|r| r[e].abs()).fold(0.0, f64::max);
        assert!(worst < 1e-3, "e_{c} = {worst} m after recovery");
    }
    for c in ["phi", "theta", "psi"] {
        let e = column(&header, &format!("e_{c}"));
        let worst = tail.iter().map(|r| r[e].abs()).fold(0.0, f64::max);
        assert!(worst < 1e-2, "e_{c} = {worst} rad after recovery");
    }
    assert!(
        latency_csv(&out_dir)
            .iter()
            .any(|(k, v)| k == "fallback_steps" && *v > 0.0)
    );
}

#[test]
fn a_lockstep_run_survives_a_controller_kill_bit_for_bit() {
    let dir = scratch("lockrestart");
    let inst = instance("lockrestart");
    let cfg = write_config(
        &dir,
        "run.toml",
        30.0,
        50.0,
        &format!("instance = \"{inst}\"\nrestart = \"on-failure\""),
    );
    let mut deploy = Proc::spawn(&["deploy", "--config", s(&cfg), "--out", s(&dir.join("dep"))]);
    let line = deploy.wait_for("controller pid", LONG);
    let controller = pid_after(&line, "controller pid");
    deploy.wait_for("connected to the plant", LONG);
    std::thread::sleep(Duration::from_millis(100));
    kill(controller, libc::SIGKILL);
    deploy.wait_for("restarted (1/", LONG);
    let (st, out) = deploy.finish(LONG);
    assert!(st.success(), "{out}");
    // The plant waited for step k's command across the restart: nothing changed.
    assert!(
        simulate_log(&cfg, &dir.join("sim"))
            == std::fs::read(dir.join("dep/trajectory.csv")).unwrap(),
        "the restarted lockstep run differs from simulate"
    );
}

#[test]
fn without_restart_a_realtime_plant_runs_on_with_its_fallback() {
    let dir = scratch("norestart");
    let inst = instance("norestart");
    let cfg = write_config(
        &dir,
        "run.toml",
        1.5,
        50.0,
        &format!("mode = \"realtime\"\ninstance = \"{inst}\"\nrestart = \"never\""),
    );
    let out_dir = dir.join("out");
    let mut deploy = Proc::spawn(&["deploy", "--config", s(&cfg), "--out", s(&out_dir)]);
    let line = deploy.wait_for("controller pid", LONG);
    let controller = pid_after(&line, "controller pid");
    deploy.wait_for("connected to the plant", LONG);
    std::thread::sleep(Duration::from_millis(300));
    kill(controller, libc::SIGKILL);
    let (st, out) = deploy.finish(LONG);
    assert!(
        !st.success(),
        "a failed, unrestarted controller fails the deploy:\n{out}"
    );
    assert!(out.contains("not restarted, the plant runs on"), "{out}");
    assert!(out.contains("plant:      exit code 0"), "{out}");
    let (header, rows) = read_log(&out_dir.join("trajectory.csv"));
    assert_eq!(rows.len(), 1500, "the plant ran every cycle");
    let outage = column(&header, "outage");
    assert_eq!(
        rows.last().unwrap()[outage],
        1.0,
        "the end ran on the fallback"
    );
}

#[test]
fn the_zero_fallback_applies_no_force_during_the_outage() {
    let dir = scratch("zero");
    let inst = instance("zero");
    let cfg = write_config(
        &dir,
        "run.toml",
        1.5,
        50.0,
        &format!(
            "mode = \"realtime\"\ninstance = \"{inst}\"\nrestart = \"on-failure\"\n\
             fallback = \"zero\"\ncommand_timeout = 0.01"
        ),
    );
    let out_dir = dir.join("out");
    let mut deploy = Proc::spawn(&["deploy", "--config", s(&cfg), "--out", s(&out_dir)]);
    let line = deploy.wait_for("controller pid", LONG);
    let controller = pid_after(&line, "controller pid");
    deploy.wait_for("connected to the plant", LONG);
    std::thread::sleep(Duration::from_millis(300));
    kill(controller, libc::SIGKILL);
    let (st, out) = deploy.finish(LONG);
    assert!(st.success(), "{out}");
    assert!(out.contains("applying fallback zero"), "{out}");
    let (header, rows) = read_log(&out_dir.join("trajectory.csv"));
    assert_eq!(rows.len(), 1500);
    let outage = column(&header, "outage");
    let marked: Vec<&Vec<f64>> = rows.iter().filter(|r| r[outage] == 1.0).collect();
    assert!(!marked.is_empty(), "the outage is marked");
    for i in 1..=6 {
        let (tau, cmd) = (
            column(&header, &format!("tau_{i}")),
            column(&header, &format!("tau_cmd_{i}")),
        );
        assert!(
            marked.iter().all(|r| r[tau] == 0.0 && r[cmd] == 0.0),
            "leg {i} pushed in the outage"
        );
        assert!(
            rows.iter().any(|r| r[tau] != 0.0),
            "leg {i} never pushed at all"
        );
    }
    assert_eq!(
        rows.last().unwrap()[outage],
        0.0,
        "the restarted controller took over"
    );
}

#[test]
fn killing_the_plant_stops_the_controller_within_a_second() {
    let dir = scratch("plantkill");
    let inst = instance("plantkill");
    let cfg = write_config(
        &dir,
        "run.toml",
        20.0,
        50.0,
        &format!("mode = \"realtime\"\ninstance = \"{inst}\""),
    );
    let mut plant = Proc::spawn(&["plant", "--config", s(&cfg), "--out", s(&dir.join("out"))]);
    plant.wait_for("state on", LONG);
    let mut controller = Proc::spawn(&["controller", "--config", s(&cfg)]);
    controller.wait_for("connected to the plant", LONG);
    std::thread::sleep(Duration::from_millis(200));
    kill(plant.pid(), libc::SIGKILL);
    let killed = Instant::now();
    let (st, out) = controller.finish(LONG);
    let took = killed.elapsed();
    assert!(!st.success(), "{out}");
    assert!(out.contains("disappeared"), "{out}");
    assert!(
        took < Duration::from_secs(1),
        "controller took {took:?} to notice"
    );
}

#[test]
fn a_deploy_after_kill_9_of_both_starts_cleanly() {
    let dir = scratch("kill9");
    let inst = instance("kill9");
    let cfg = write_config(
        &dir,
        "run.toml",
        0.5,
        50.0,
        &format!("instance = \"{inst}\""),
    );
    let long = write_config(
        &dir,
        "long.toml",
        30.0,
        50.0,
        &format!("mode = \"realtime\"\ninstance = \"{inst}\""),
    );
    let mut plant = Proc::spawn(&["plant", "--config", s(&long), "--out", s(&dir.join("dead"))]);
    plant.wait_for("state on", LONG);
    let mut controller = Proc::spawn(&["controller", "--config", s(&long)]);
    controller.wait_for("connected to the plant", LONG);
    kill(plant.pid(), libc::SIGKILL);
    kill(controller.pid(), libc::SIGKILL);
    let _ = plant.finish(LONG);
    let _ = controller.finish(LONG);
    let (st, out) = run(
        &["deploy", "--config", s(&cfg), "--out", s(&dir.join("out"))],
        LONG,
    );
    // The stale publishers of the killed pair would make it refuse the instance as busy.
    assert!(st.success(), "{out}");
    assert_eq!(read_log(&dir.join("out/trajectory.csv")).1.len(), 500);
}

#[test]
fn two_instances_run_side_by_side() {
    let dir = scratch("two");
    let a = write_config(
        &dir,
        "a.toml",
        1.0,
        50.0,
        &format!("instance = \"{}\"", instance("two-a")),
    );
    let b = write_config(
        &dir,
        "b.toml",
        1.0,
        40.0,
        &format!("instance = \"{}\"", instance("two-b")),
    );
    let pa = Proc::spawn(&["deploy", "--config", s(&a), "--out", s(&dir.join("a"))]);
    let pb = Proc::spawn(&["deploy", "--config", s(&b), "--out", s(&dir.join("b"))]);
    let (sa, oa) = pa.finish(LONG);
    let (sb, ob) = pb.finish(LONG);
    assert!(sa.success(), "{oa}");
    assert!(sb.success(), "{ob}");
    // Each ran its own controller: the logs match their own in-process runs, not each other.
    for (cfg, name) in [(&a, "a"), (&b, "b")] {
        assert!(
            simulate_log(cfg, &dir.join(format!("sim-{name}")))
                == std::fs::read(dir.join(name).join("trajectory.csv")).unwrap(),
            "instance {name} got the other's commands"
        );
    }
}

#[test]
fn a_second_deploy_on_a_busy_instance_is_refused() {
    let dir = scratch("busy");
    let inst = instance("busy");
    let cfg = write_config(
        &dir,
        "run.toml",
        20.0,
        50.0,
        &format!("mode = \"realtime\"\ninstance = \"{inst}\""),
    );
    let mut first = Proc::spawn(&["deploy", "--config", s(&cfg), "--out", s(&dir.join("a"))]);
    first.wait_for("connected to the plant", LONG);
    let (st, out) = run(
        &["deploy", "--config", s(&cfg), "--out", s(&dir.join("b"))],
        LONG,
    );
    assert!(!st.success(), "{out}");
    assert!(
        out.contains(&format!("instance \"{inst}\" is in use")),
        "{out}"
    );
    assert!(
        !dir.join("b/trajectory.csv").exists(),
        "the refused deploy started a plant"
    );
    kill(first.pid(), libc::SIGTERM);
    let (st, out) = first.finish(LONG);
    assert_eq!(st.code(), Some(130), "{out}");
}

#[test]
fn a_config_mismatch_is_reported_not_hung() {
    let dir = scratch("mismatch");
    let inst = instance("mismatch");
    let rt = format!("instance = \"{inst}\"");
    let a = write_config(&dir, "a.toml", 1.0, 50.0, &rt);
    let b = write_config(&dir, "b.toml", 1.0, 45.0, &rt);
    let mut plant = Proc::spawn(&[
        "plant",
        "--config",
        s(&a),
        "--out",
        s(&dir.join("out")),
        "--timeout",
        "3",
    ]);
    plant.wait_for("state on", LONG);
    let (st, out) = run(&["controller", "--config", s(&b)], LONG);
    assert!(!st.success(), "{out}");
    assert!(out.contains("config mismatch"), "{out}");
    let (st, out) = plant.finish(LONG);
    assert!(!st.success(), "plant without an answer must fail:\n{out}");
    assert!(out.contains("no command for step 0"), "{out}");
}

#[test]
fn a_controller_without_plant_waits_then_times_out() {
    let dir = scratch("noplant");
    let inst = instance("noplant");
    let cfg = write_config(
        &dir,
        "run.toml",
        1.0,
        50.0,
        &format!("instance = \"{inst}\""),
    );
    let mut controller = Proc::spawn(&["controller", "--config", s(&cfg), "--timeout", "1"]);
    let line = controller.wait_for("waiting for a plant", LONG);
    assert!(line.contains(&inst), "status names the service: {line}");
    let (st, out) = controller.finish(LONG);
    assert!(!st.success(), "{out}");
    assert!(out.contains("no plant on service"), "{out}");
}

#[test]
fn ctrl_c_stops_both_and_keeps_the_log() {
    let dir = scratch("sigint");
    let inst = instance("sigint");
    let cfg = write_config(
        &dir,
        "run.toml",
        20.0,
        50.0,
        &format!("mode = \"realtime\"\ninstance = \"{inst}\""),
    );
    let out_dir = dir.join("out");
    let mut deploy = Proc::spawn(&["deploy", "--config", s(&cfg), "--out", s(&out_dir)]);
    let line = deploy.wait_for("controller pid", LONG);
    let (plant, controller) = (
        pid_after(&line, "plant pid"),
        pid_after(&line, "controller pid"),
    );
    deploy.wait_for("connected to the plant", LONG);
    std::thread::sleep(Duration::from_millis(300));
    kill(deploy.pid(), libc::SIGINT);
    let (st, out) = deploy.finish(LONG);
    assert_eq!(st.code(), Some(130), "{out}");
    assert!(out.contains("stopping plant and controller"), "{out}");
    // Both stopped on the forwarded signal (130), neither crashed nor was killed.
    assert!(out.contains("plant:      exit code 130"), "{out}");
    assert!(out.contains("controller: exit code 130"), "{out}");
    assert!(!alive(plant) && !alive(controller), "children left behind");
    let rows = read_log(&out_dir.join("trajectory.csv")).1.len();
    assert!(rows > 0 && rows < 20_000, "{rows} rows");
    assert!(out_dir.join("PARTIAL").exists());
}

/// Every line of a log after its header: the header's field count, each field a number.
fn assert_complete_rows(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'), "the log ends mid-line");
    let mut lines = text.lines();
    let width = lines.next().expect("a header").split(',').count();
    let mut rows = 0;
    for (k, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), width, "row {k} is torn: {line:?}");
        for f in &fields {
            assert!(f.parse::<f64>().is_ok(), "row {k}: {f:?} is not a number");
        }
        let t: f64 = fields[0].parse().unwrap();
        assert!((t - k as f64 * 0.001).abs() < 1e-9, "row {k} has t = {t}");
        rows += 1;
    }
    rows
}

#[test]
fn kill_9_of_the_plant_keeps_the_flushed_rows_and_deploy_marks_partial() {
    let dir = scratch("plant9");
    let inst = instance("plant9");
    // 10⁸ steps: a plant holding its log in memory could not even start.
    let cfg = write_config(
        &dir,
        "run.toml",
        1e5,
        50.0,
        &format!("instance = \"{inst}\""),
    );
    let out_dir = dir.join("out");
    let mut deploy = Proc::spawn(&[
        "deploy",
        "--config",
        s(&cfg),
        "--out",
        s(&out_dir),
        "--timeout",
        "2",
    ]);
    let line = deploy.wait_for("controller pid", LONG);
    let plant = pid_after(&line, "plant pid");
    deploy.wait_for("connected to the plant", LONG);
    std::thread::sleep(Duration::from_millis(500));
    // Rows reach the file within a second, while the plant runs.
    let log = out_dir.join("trajectory.csv");
    let end = Instant::now() + Duration::from_secs(5);
    while std::fs::read_to_string(&log).map_or(0, |t| t.lines().count()) < 2 {
        assert!(Instant::now() < end, "no row flushed within 5 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    kill(plant, libc::SIGKILL);
    let (st, out) = deploy.finish(LONG);
    assert_eq!(st.code(), Some(1), "{out}");
    assert!(out.contains("plant:      killed by signal 9"), "{out}");
    let rows = assert_complete_rows(&log);
    assert!(rows > 0, "no rows kept");
    let partial = std::fs::read_to_string(out_dir.join("PARTIAL")).unwrap();
    assert!(
        partial.contains("plant was killed by signal 9")
            && partial.contains(&format!("step {rows}")),
        "{partial}"
    );
    assert!(out.contains("(partial, see PARTIAL)"), "{out}");
    assert!(out.contains(partial.trim_end()), "{out}");
}

#[test]
fn the_partial_of_a_failed_controller_names_its_exit() {
    let dir = scratch("ctlfail");
    let inst = instance("ctlfail");
    let cfg = write_config(
        &dir,
        "run.toml",
        1.0,
        50.0,
        &format!("instance = \"{inst}\"\nrestart = \"never\""),
    );
    let out_dir = dir.join("out");
    let (st, out) = run(
        &[
            "deploy",
            "--config",
            s(&cfg),
            "--out",
            s(&out_dir),
            "--controller-command",
            "false",
        ],
        LONG,
    );
    assert_eq!(st.code(), Some(1), "{out}");
    let partial = std::fs::read_to_string(out_dir.join("PARTIAL")).unwrap();
    assert!(
        partial.contains("the controller exited with code 1; not restarted"),
        "{partial}"
    );
    assert!(!partial.contains("signal 15"), "{partial}");
    assert!(out.contains(partial.trim_end()), "{out}");
    // The plant may be stopped before it opened its log; if it did, the log has no rows.
    let log = out_dir.join("trajectory.csv");
    if log.exists() {
        assert_eq!(assert_complete_rows(&log), 0);
    }
}

#[test]
fn a_new_run_removes_the_earlier_runs_outputs_and_nothing_else() {
    let dir = scratch("stale");
    let inst = instance("stale");
    let out_dir = dir.join("out");
    let rt = write_config(
        &dir,
        "rt.toml",
        0.2,
        50.0,
        &format!("mode = \"realtime\"\ninstance = \"{inst}\""),
    );
    let (st, out) = run(&["deploy", "--config", s(&rt), "--out", s(&out_dir)], LONG);
    assert!(st.success(), "{out}");
    assert!(out_dir.join("latency.csv").exists());
    std::fs::write(out_dir.join("notes.txt"), "mine").unwrap();
    // A run whose controller model is absurd stops at its first step: PARTIAL.
    let good = write_config(&dir, "good.toml", 0.2, 50.0, "");
    let text = std::fs::read_to_string(&good).unwrap().replace(
        "type = \"sliding_mode\"\n",
        "type = \"sliding_mode\"\nnominal = { mass_scale = 1e308 }\n",
    );
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, text).unwrap();
    let (st, out) = run(
        &["simulate", "--config", s(&bad), "--out", s(&out_dir)],
        LONG,
    );
    assert!(!st.success(), "{out}");
    assert!(out_dir.join("PARTIAL").exists(), "{out}");
    assert!(
        !out_dir.join("latency.csv").exists(),
        "the realtime statistics outlived their run"
    );
    let (st, out) = run(
        &["simulate", "--config", s(&good), "--out", s(&out_dir)],
        LONG,
    );
    assert!(st.success(), "{out}");
    assert!(
        !out_dir.join("PARTIAL").exists(),
        "a complete run is marked partial"
    );
    assert_eq!(assert_complete_rows(&out_dir.join("trajectory.csv")), 200);
    assert!(out_dir.join("metrics.md").exists());
    assert_eq!(
        std::fs::read_to_string(out_dir.join("notes.txt")).unwrap(),
        "mine"
    );
}

#[test]
fn a_full_disk_stops_the_plant_at_once_naming_the_log() {
    let dir = scratch("full");
    let inst = instance("full");
    let cfg = write_config(
        &dir,
        "run.toml",
        1e5,
        50.0,
        &format!("instance = \"{inst}\""),
    );
    let out_dir = dir.join("out");
    std::fs::create_dir_all(&out_dir).unwrap();
    std::os::unix::fs::symlink("/dev/full", out_dir.join("trajectory.csv")).unwrap();
    let started = Instant::now();
    let (st, out) = run(
        &[
            "plant",
            "--config",
            s(&cfg),
            "--out",
            s(&out_dir),
            "--timeout",
            "30",
        ],
        LONG,
    );
    assert_eq!(st.code(), Some(1), "{out}");
    assert!(
        out.contains(&format!(
            "{}: No space left on device",
            out_dir.join("trajectory.csv").display()
        )),
        "{out}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(5),
        "took {:?}",
        started.elapsed()
    );
}

/// Runs `stewart ARGS` with files limited to `bytes` (RLIMIT_FSIZE, SIGXFSZ ignored): a write
/// past the limit fails with EFBIG, like a disk that fills up mid-run.
fn run_with_file_limit(args: &[&str], bytes: u64) -> (ExitStatus, String) {
    use std::os::unix::process::CommandExt;
    let mut cmd = Command::new(BIN);
    cmd.args(args).stdin(Stdio::null());
    // SAFETY: setrlimit and signal are async-signal-safe; the child has one thread here.
    unsafe {
        cmd.pre_exec(move || {
            let limit = libc::rlimit {
                rlim_cur: bytes,
                rlim_max: bytes,
            };
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            if libc::setrlimit(libc::RLIMIT_FSIZE, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let out = cmd.output().expect("spawn stewart");
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status, text)
}

#[test]
fn a_log_that_fills_up_mid_run_stops_the_run_at_once() {
    let dir = scratch("efbig");
    let inst = instance("efbig");
    let cfg = write_config(
        &dir,
        "run.toml",
        1e5,
        50.0,
        &format!("instance = \"{inst}\""),
    );
    // About 100 rows fit: the header and the first rows are written, a later flush fails.
    let limit = 200_000;
    for (name, args) in [
        ("sim", vec!["simulate", "--config", s(&cfg), "--out"]),
        (
            "dep",
            vec!["deploy", "--timeout", "2", "--config", s(&cfg), "--out"],
        ),
    ] {
        let out_dir = dir.join(name);
        let mut args = args;
        args.push(s(&out_dir));
        let started = Instant::now();
        let (st, out) = run_with_file_limit(&args, limit);
        assert_eq!(st.code(), Some(1), "{name}: {out}");
        let log = out_dir.join("trajectory.csv");
        assert!(
            out.contains(&format!("{}: File too large", log.display())),
            "{name}: {out}"
        );
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "{name} took {:?}",
            started.elapsed()
        );
        // What was flushed is whole rows, and the marker says why the run stopped.
        let rows = assert_complete_rows(&log);
        assert!(rows > 0, "{name}");
        let partial = std::fs::read_to_string(out_dir.join("PARTIAL")).unwrap();
        assert!(partial.contains("File too large"), "{name}: {partial}");
        assert!(
            partial.starts_with(&format!(
                "partial run: {rows} of 100000000 steps in the log"
            )),
            "{name}: {partial}"
        );
    }
}

/// `[controller.safety]` of a box of ±0.05 m in x and y, which the paper's reference (±0.06 m)
/// drives the platform out of.
const SAFETY: &str = "\n[controller.safety]\nworkspace_min = [-0.05, -0.05, 0.15, -0.6, -0.6, -0.6]\nworkspace_max = [0.05, 0.05, 0.35, 0.6, 0.6, 0.6]\n";

/// A lockstep deploy whose supervisor trips ends as `simulate` does: the same rows (the last
/// one holding the last safe pose), byte for byte, and a PARTIAL that names the safety stop.
#[test]
fn a_lockstep_safety_stop_ends_the_deploy_at_simulates_row() {
    let dir = scratch("safety-lockstep");
    let inst = instance("safety-lockstep");
    let cfg = write_config(
        &dir,
        "run.toml",
        2.0,
        50.0,
        &format!("instance = \"{inst}\""),
    );
    let text = std::fs::read_to_string(&cfg).unwrap() + SAFETY;
    std::fs::write(&cfg, text).unwrap();
    let (st, out) = run(
        &[
            "simulate",
            "--config",
            s(&cfg),
            "--out",
            s(&dir.join("sim")),
        ],
        LONG,
    );
    assert!(!st.success() && out.contains("safety stop: "), "{out}");
    let sim = std::fs::read(dir.join("sim/trajectory.csv")).unwrap();
    let rows = read_log(&dir.join("sim/trajectory.csv")).1.len();
    assert!(rows > 10 && rows < 2000, "{rows} rows");
    let (st, out) = run(
        &["deploy", "--config", s(&cfg), "--out", s(&dir.join("dep"))],
        LONG,
    );
    assert!(!st.success(), "{out}");
    assert!(
        std::fs::read(dir.join("dep/trajectory.csv")).unwrap() == sim,
        "the deploy's log differs from simulate's"
    );
    let partial = std::fs::read_to_string(dir.join("dep/PARTIAL")).unwrap();
    let reason = std::fs::read_to_string(dir.join("sim/PARTIAL")).unwrap();
    let stop = &reason[reason.find("safety stop: ").unwrap()..];
    assert!(partial.contains(stop.trim_end()), "{partial}\nvs\n{reason}");
}

/// In realtime the plant process enforces the workspace too: the run ends with a safety stop.
#[test]
fn a_realtime_plant_ends_the_run_at_a_safety_stop() {
    let dir = scratch("safety-realtime");
    let inst = instance("safety-realtime");
    let runtime = format!("mode = \"realtime\"\ninstance = \"{inst}\"");
    let cfg = write_config(&dir, "run.toml", 2.0, 50.0, &runtime);
    let text = std::fs::read_to_string(&cfg).unwrap() + SAFETY;
    std::fs::write(&cfg, text).unwrap();
    let (st, out) = run(
        &["deploy", "--config", s(&cfg), "--out", s(&dir.join("dep"))],
        LONG,
    );
    assert!(!st.success(), "{out}");
    let partial = std::fs::read_to_string(dir.join("dep/PARTIAL")).unwrap();
    assert!(partial.contains("safety stop: "), "{partial}");
    let (header, rows) = read_log(&dir.join("dep/trajectory.csv"));
    assert!(rows.len() < 2000, "{} rows", rows.len());
    // The last row is outside the box; every row before it inside.
    let (x, y) = (column(&header, "q_x"), column(&header, "q_y"));
    let outside = |r: &Vec<f64>| r[x].abs() > 0.05 || r[y].abs() > 0.05;
    let last = rows.len() - 1;
    assert!(rows[..last].iter().all(|r| !outside(r)));
    assert!(dir.join("dep/latency.csv").exists());
}
