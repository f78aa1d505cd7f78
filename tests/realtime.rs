//! The hybrid wait, the soak report and a late controller, run as a user would: the built
//! `stewart` binary with plant and controller as separate processes over iceoryx2.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_stewart");

/// A scratch folder of one test under cargo's target tmp dir, emptied first.
fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("realtime-{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// An instance name no other test (or concurrent test run) uses.
fn instance(test: &str) -> String {
    format!("r{}-{test}", std::process::id())
}

/// A config of the paper's platform with the fixed-gain SMC, `duration` s at 1 kHz, and the
/// given `[runtime]` lines.
fn write_config(dir: &Path, duration: f64, runtime: &str) -> PathBuf {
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
start = 0.2
end = 0.8
amplitude = 0.05

[controller]
type = "sliding_mode"
reaching_law = {{ type = "linear" }}

[controller.scheduler]
type = "fixed"
alpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
gamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0]

[runtime]
{runtime}
"#
    );
    let path = dir.join("run.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs `stewart args…` to the end (with `env` set), killing it after a minute.
fn run(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(BIN);
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let child = cmd.spawn().expect("spawn stewart");
    let pid = child.id() as i32;
    let watchdog = std::thread::spawn(move || {
        let end = Instant::now() + Duration::from_secs(60);
        while Instant::now() < end {
            std::thread::sleep(Duration::from_millis(100));
            // SAFETY: kill(pid, 0) only probes for the process.
            if unsafe { libc::kill(pid, 0) } != 0 {
                return false;
            }
        }
        // SAFETY: our own child.
        unsafe { libc::kill(pid, libc::SIGKILL) };
        true
    });
    let out = child.wait_with_output().unwrap();
    assert!(!watchdog.join().unwrap(), "stewart {args:?} hung");
    out
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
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
        .unwrap_or_else(|| panic!("no {name} in {m:?}"))
        .1
}

/// User + system CPU time of process `pid` so far, from /proc/<pid>/stat.
fn cpu_time(pid: u32) -> Duration {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    let rest = &stat[stat.rfind(')').unwrap() + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = f[11].parse::<u64>().unwrap() + f[12].parse::<u64>().unwrap();
    // SAFETY: sysconf has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as u64;
    Duration::from_nanos(ticks * 1_000_000_000 / hz)
}

/// Voluntary context switches of the main thread of `pid` so far (each time it blocked).
fn voluntary_switches(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    status
        .lines()
        .find_map(|l| l.strip_prefix("voluntary_ctxt_switches:"))
        .unwrap()
        .trim()
        .parse()
        .unwrap()
}

/// Spawns `stewart args…` with its output discarded.
fn spawn(args: &[&str]) -> Child {
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn stewart")
}

/// Stops a child we started, by its pid.
fn stop(child: &mut Child) {
    let _ = child.kill();
    let _ = child.wait();
}

#[test]
fn hybrid_lockstep_delivers_every_state_byte_for_byte_like_event_and_spin() {
    let dir = scratch("lockstep");
    let cfg = write_config(&dir, 0.5, "");
    let sim = run(
        &[
            "simulate",
            "--config",
            s(&cfg),
            "--out",
            s(&dir.join("sim")),
        ],
        &[],
    );
    assert!(sim.status.success(), "{}", text(&sim));
    let expected = std::fs::read(dir.join("sim/trajectory.csv")).unwrap();
    for wait in ["hybrid", "event", "spin"] {
        let out_dir = dir.join(wait);
        let inst = instance(&format!("lockstep-{wait}"));
        let dep = run(
            &[
                "deploy",
                "--config",
                s(&cfg),
                "--out",
                s(&out_dir),
                "--mode",
                "lockstep",
                "--wait",
                wait,
                "--instance",
                &inst,
            ],
            &[],
        );
        let t = text(&dep);
        assert!(dep.status.success(), "{wait}: {t}");
        assert!(t.contains(&format!("{wait} wait")), "{wait}: {t}");
        let got = std::fs::read(out_dir.join("trajectory.csv")).unwrap();
        assert_eq!(got.len(), expected.len(), "{wait}: log sizes differ");
        assert!(
            got == expected,
            "{wait}: the lockstep log differs from simulate's"
        );
    }
}

#[test]
fn an_idle_hybrid_controller_without_a_plant_blocks_instead_of_spinning() {
    let dir = scratch("idle");
    let inst = instance("idle");
    let cfg = write_config(&dir, 1.0, "");
    let mut ctrl = spawn(&[
        "controller",
        "--config",
        s(&cfg),
        "--mode",
        "realtime",
        "--wait",
        "hybrid",
        "--instance",
        &inst,
        "--timeout",
        "30",
    ]);
    std::thread::sleep(Duration::from_millis(500));
    let before = cpu_time(ctrl.id());
    std::thread::sleep(Duration::from_secs(2));
    let used = cpu_time(ctrl.id()) - before;
    assert!(
        ctrl.try_wait().unwrap().is_none(),
        "the controller left early"
    );
    stop(&mut ctrl);
    assert!(
        used < Duration::from_millis(200),
        "an idle controller burned {used:?} of CPU in 2 s"
    );
}

#[test]
fn a_hybrid_controller_falls_back_to_blocking_when_its_plant_pauses() {
    let dir = scratch("paused");
    let inst = instance("paused");
    let cfg = write_config(&dir, 30.0, "mode = \"realtime\"\nwait = \"hybrid\"");
    let common = ["--config", s(&cfg), "--instance", &inst, "--timeout", "30"];
    let mut plant = spawn(
        &["plant"]
            .iter()
            .chain(&common)
            .chain(&["--out", s(&dir.join("out"))])
            .copied()
            .collect::<Vec<_>>(),
    );
    let mut ctrl = spawn(
        &["controller"]
            .iter()
            .chain(&common)
            .copied()
            .collect::<Vec<_>>(),
    );
    // Running at 1 kHz the hybrid controller polls shortly before each state.
    std::thread::sleep(Duration::from_millis(1500));
    let running = {
        let before = cpu_time(ctrl.id());
        std::thread::sleep(Duration::from_secs(1));
        cpu_time(ctrl.id()) - before
    };
    // SAFETY: our own child.
    unsafe { libc::kill(plant.id() as i32, libc::SIGSTOP) };
    std::thread::sleep(Duration::from_millis(300));
    let before = cpu_time(ctrl.id());
    std::thread::sleep(Duration::from_secs(2));
    let paused = cpu_time(ctrl.id()) - before;
    let alive = ctrl.try_wait().unwrap().is_none();
    // SAFETY: our own child.
    unsafe { libc::kill(plant.id() as i32, libc::SIGCONT) };
    stop(&mut plant);
    stop(&mut ctrl);
    assert!(alive, "the controller left while its plant was paused");
    assert!(
        running < Duration::from_millis(700),
        "a hybrid controller at 1 kHz burned {running:?} of CPU in 1 s"
    );
    assert!(
        paused < Duration::from_millis(200),
        "with its plant paused the controller burned {paused:?} of CPU in 2 s"
    );
}

#[test]
fn a_short_soak_writes_the_full_report() {
    let dir = scratch("soak");
    let inst = instance("soak");
    // The config says lockstep and 10 s: --soak 2 runs realtime for 2 s.
    let cfg = write_config(&dir, 10.0, "mode = \"lockstep\"");
    let out_dir = dir.join("out");
    let dep = run(
        &[
            "deploy",
            "--config",
            s(&cfg),
            "--out",
            s(&out_dir),
            "--soak",
            "2",
            "--wait",
            "hybrid",
            "--instance",
            &inst,
        ],
        &[],
    );
    let t = text(&dep);
    assert!(dep.status.success(), "{t}");
    assert!(t.contains("realtime mode"), "{t}");
    let m = latency_csv(&out_dir);
    for key in [
        "steps",
        "on_time",
        "late",
        "missing",
        "fallback_steps",
        "missed_deadlines",
        "longest_missed_run",
        "latency_count",
        "latency_p50_us",
        "latency_p99_us",
        "latency_p99_9_us",
        "latency_max_us",
        "jitter_p50_us",
        "jitter_p99_us",
        "jitter_p99_9_us",
        "jitter_max_us",
    ] {
        metric(&m, key);
        assert!(t.contains(key), "the summary lacks {key}:\n{t}");
    }
    assert_eq!(metric(&m, "steps"), 2000.0);
    let counted = metric(&m, "on_time") + metric(&m, "late") + metric(&m, "missing");
    assert_eq!(counted, 2000.0, "every step is on time, late or missing");
    let (missed, run) = (
        metric(&m, "missed_deadlines"),
        metric(&m, "longest_missed_run"),
    );
    assert!(run <= missed && (missed == 0.0) == (run == 0.0), "{m:?}");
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
    assert!(t.contains("longest run"), "{t}");
    let hist = std::fs::read_to_string(out_dir.join("latency_histogram.csv")).unwrap();
    let binned: f64 = hist
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap())
        .sum();
    assert_eq!(
        binned,
        metric(&m, "latency_count"),
        "the histogram holds every latency"
    );
    assert!(out_dir.join("latency_histogram.png").is_file());
    let rows = std::fs::read_to_string(out_dir.join("trajectory.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 2001, "header and 2000 rows");
}

#[test]
fn a_soak_refuses_lockstep_and_a_bad_duration() {
    let dir = scratch("soak-bad");
    let cfg = write_config(&dir, 1.0, "");
    for (args, want) in [
        (
            vec!["--soak", "2", "--mode", "lockstep"],
            "--soak runs in realtime",
        ),
        (vec!["--soak=-1"], "positive number of seconds"),
        (vec!["--soak", "0"], "positive number of seconds"),
        (vec!["--soak", "nan"], "positive number of seconds"),
    ] {
        let mut all = vec!["deploy", "--config", s(&cfg), "--out", s(&dir)];
        all.extend(args);
        let out = run(&all, &[]);
        assert!(!out.status.success());
        let t = text(&out);
        assert!(t.contains(want), "{all:?}: {t}");
    }
}

#[test]
fn a_late_controller_is_counted_late_and_the_fallback_applies_after_the_timeout() {
    // The spinning clock polls for the command instead of blocking; the budget is the same.
    for (wait, clock) in [("hybrid", "sleep"), ("event", "sleep"), ("event", "spin")] {
        let dir = scratch(&format!("late-{wait}-{clock}"));
        let inst = instance(&format!("late-{wait}-{clock}"));
        // Every command is sent 3 ms after its state came: 3 steps late at 1 kHz, older
        // than the 2 ms command timeout.
        let cfg = write_config(
            &dir,
            0.5,
            &format!(
                "mode = \"realtime\"\nwait = \"{wait}\"\nclock = \"{clock}\"\ncommand_timeout = 0.002\nfallback = \"zero\""
            ),
        );
        let out_dir = dir.join("out");
        let dep = run(
            &[
                "deploy",
                "--config",
                s(&cfg),
                "--out",
                s(&out_dir),
                "--instance",
                &inst,
            ],
            &[("STEWART_TEST_CONTROLLER_DELAY_US", "3000")],
        );
        let t = text(&dep);
        assert!(dep.status.success(), "{wait}: {t}");
        let m = latency_csv(&out_dir);
        let steps = metric(&m, "steps");
        assert_eq!(steps, 500.0);
        assert!(metric(&m, "late") > 50.0, "{wait}: {m:?}");
        // Almost none on time (a loaded machine may let a few through when the plant itself
        // runs late).
        assert!(metric(&m, "on_time") < 0.1 * steps, "{wait}: {m:?}");
        assert!(metric(&m, "latency_p50_us") > 3000.0, "{wait}: {m:?}");
        assert!(metric(&m, "fallback_steps") > 0.5 * steps, "{wait}: {m:?}");
        assert!(t.contains("applying fallback zero"), "{wait}: {t}");
        // In the log: a step whose newest command is older than 2 ms is an outage step.
        let log = std::fs::read_to_string(out_dir.join("trajectory.csv")).unwrap();
        let mut lines = log.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let age = header.iter().position(|h| *h == "cmd_age").unwrap();
        let outage = header.iter().position(|h| *h == "outage").unwrap();
        for l in lines {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            assert_eq!(v[outage] == 1.0, v[age] > 0.002 + 1e-9, "{wait}: {l}");
        }
    }
}

/// A spinning clock never sleeps: over a second of its run the plant's loop blocks almost
/// never (voluntary context switches, which a sleeping clock makes at least once a tick and a
/// yield or a preemption does not), and the run is whole.
#[test]
fn a_spinning_clock_never_sleeps_and_the_run_is_whole() {
    let dir = scratch("spin-clock");
    let inst = instance("spin-clock");
    let cfg = write_config(&dir, 3.0, "mode = \"realtime\"\nclock = \"spin\"");
    let out_dir = dir.join("out");
    let mut plant = spawn(&[
        "plant",
        "--config",
        s(&cfg),
        "--out",
        s(&out_dir),
        "--instance",
        &inst,
    ]);
    let mut ctrl = spawn(&["controller", "--config", s(&cfg), "--instance", &inst]);
    std::thread::sleep(Duration::from_millis(1000));
    let v0 = voluntary_switches(plant.id());
    std::thread::sleep(Duration::from_millis(1000));
    let blocked = voluntary_switches(plant.id()) - v0;
    let deadline = Instant::now() + Duration::from_secs(30);
    let status = loop {
        if let Some(st) = plant.try_wait().unwrap() {
            break Some(st);
        }
        if Instant::now() > deadline {
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    stop(&mut ctrl);
    stop(&mut plant);
    let status = status.expect("the plant did not finish in 30 s");
    assert!(status.success(), "plant: {status:?}");
    assert!(
        blocked < 100,
        "a spinning clock blocked {blocked} times in a second of 1000 ticks"
    );
    let m = latency_csv(&out_dir);
    assert_eq!(metric(&m, "steps"), 3000.0);
    assert!(metric(&m, "on_time") > 0.0, "{m:?}");
    // deploy hands `--clock` to the plant.
    let cfg = write_config(&dir, 0.3, "mode = \"realtime\"");
    let dep = run(
        &[
            "deploy",
            "--config",
            s(&cfg),
            "--out",
            s(&dir.join("dep")),
            "--clock",
            "spin",
            "--instance",
            &instance("spin-clock-deploy"),
        ],
        &[],
    );
    let t = text(&dep);
    assert!(dep.status.success(), "{t}");
    assert!(
        t.contains("plant: instance") && t.contains("spin clock"),
        "{t}"
    );
}

#[test]
fn a_bad_clock_is_refused_by_name() {
    let dir = scratch("bad-clock");
    let cfg = write_config(&dir, 0.2, "clock = \"nap\"");
    let out = run(&["plant", "--config", s(&cfg), "--out", s(&dir)], &[]);
    assert!(!out.status.success());
    let t = text(&out);
    for want in ["clock", "nap", "sleep", "spin"] {
        assert!(t.contains(want), "{want}: {t}");
    }
    // The controller has no clock.
    let good = write_config(&dir, 0.2, "");
    let out = run(
        &["controller", "--config", s(&good), "--clock", "spin"],
        &[],
    );
    assert!(!out.status.success());
    assert!(text(&out).contains("--clock"), "{}", text(&out));
    let out = run(
        &[
            "deploy",
            "--config",
            s(&good),
            "--out",
            s(&dir),
            "--clock",
            "fast",
        ],
        &[],
    );
    assert!(!out.status.success());
    let t = text(&out);
    assert!(t.contains("sleep") && t.contains("spin"), "{t}");
}

#[test]
fn a_bad_test_delay_is_refused_by_name() {
    let dir = scratch("bad-delay");
    let inst = instance("bad-delay");
    let cfg = write_config(&dir, 0.2, "");
    let out = run(
        &[
            "controller",
            "--config",
            s(&cfg),
            "--instance",
            &inst,
            "--timeout",
            "1",
        ],
        &[("STEWART_TEST_CONTROLLER_DELAY_US", "soon")],
    );
    assert!(!out.status.success());
    let t = text(&out);
    assert!(t.contains("STEWART_TEST_CONTROLLER_DELAY_US"), "{t}");
}
