//! `stewart deploy --controller-command`: an outside program as the controller process, and
//! the Python controller of `examples/python-controller` run against the Rust plant.
//!
//! The Python tests need `python3` with the `iceoryx2` and `numpy` modules
//! (`python3 -m pip install -r examples/python-controller/requirements.txt`); without them
//! they fail, unless `STEWART_SKIP_PYTHON=1` is set.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_stewart");
const CONTROLLER_PY: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/python-controller/controller.py"
);
const LONG: Duration = Duration::from_secs(120);

/// A scratch folder of one test under cargo's target tmp dir, emptied first.
fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("deploy-python-{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// An instance name no other test (or concurrent test run) uses.
fn instance(test: &str) -> String {
    format!("py{}-{test}", std::process::id())
}

/// Whether the Python tests can run: true with python3 + iceoryx2 + numpy; false only when
/// `STEWART_SKIP_PYTHON=1`; otherwise the test fails with what to install.
fn python_ready() -> bool {
    let probe = Command::new("python3")
        .args(["-c", "import iceoryx2, numpy"])
        .stdin(Stdio::null())
        .output();
    let problem = match probe {
        Ok(o) if o.status.success() => return true,
        Ok(o) => String::from_utf8_lossy(&o.stderr).trim().to_string(),
        Err(e) => format!("python3 could not be started: {e}"),
    };
    if std::env::var("STEWART_SKIP_PYTHON").as_deref() == Ok("1") {
        eprintln!("skipped (STEWART_SKIP_PYTHON=1): {problem}");
        return false;
    }
    panic!(
        "this test needs python3 with the iceoryx2 and numpy modules ({problem}); install them \
         with `python3 -m pip install -r examples/python-controller/requirements.txt`, or set \
         STEWART_SKIP_PYTHON=1 to skip the Python tests"
    );
}

/// The `--controller-command` that runs the Python controller.
fn python_command() -> String {
    format!("python3 '{CONTROLLER_PY}'")
}

/// configs/paper.toml with the fixed-gain scheduler (SMC, alpha = 5, Gamma = 50), the run
/// shortened to `duration`, and `runtime` as the `[runtime]` table.
fn fixed_smc_config(dir: &Path, duration: f64, controller_extra: &str, runtime: &str) -> PathBuf {
    let paper = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/configs/paper.toml"))
        .unwrap();
    let head = &paper[..paper
        .find("[controller.scheduler]")
        .expect("configs/paper.toml has a [controller.scheduler] table")];
    assert!(
        head.contains("duration = 10.0"),
        "configs/paper.toml changed"
    );
    let head = head.replacen("duration = 10.0", &format!("duration = {duration}"), 1);
    let text = format!(
        "{head}{controller_extra}\n[controller.scheduler]\ntype = \"fixed\"\n\
         alpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]\n\
         gamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0]\n\n[runtime]\n{runtime}\n"
    );
    let path = dir.join("run.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// A spawned `stewart` process whose combined output is collected by a thread.
struct Proc {
    child: Child,
    output: std::sync::mpsc::Receiver<String>,
}

impl Proc {
    fn spawn(args: &[&str], cwd: &Path) -> Proc {
        let mut child = Command::new(BIN)
            .args(args)
            .current_dir(cwd)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn stewart");
        let (tx, rx) = std::sync::mpsc::channel();
        for mut stream in [
            Box::new(child.stderr.take().unwrap()) as Box<dyn Read + Send>,
            Box::new(child.stdout.take().unwrap()),
        ] {
            let tx = tx.clone();
            std::thread::spawn(move || {
                let mut buf = [0u8; 4096];
                while let Ok(n @ 1..) = stream.read(&mut buf) {
                    if tx
                        .send(String::from_utf8_lossy(&buf[..n]).into_owned())
                        .is_err()
                    {
                        break;
                    }
                }
            });
        }
        Proc { child, output: rx }
    }

    /// Collects output until it contains `needle` (panics after `timeout`); returns it so far.
    fn wait_for(&mut self, seen: &mut String, needle: &str, timeout: Duration) {
        let end = Instant::now() + timeout;
        while !seen.contains(needle) {
            let left = end
                .checked_duration_since(Instant::now())
                .unwrap_or_else(|| panic!("no {needle:?} within {timeout:?}; got:\n{seen}"));
            if let Ok(chunk) = self.output.recv_timeout(left) {
                seen.push_str(&chunk);
            }
        }
    }

    /// Waits for the exit (kills after `timeout`); returns the status and all output.
    fn finish(mut self, mut seen: String, timeout: Duration) -> (ExitStatus, String) {
        let end = Instant::now() + timeout;
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s;
            }
            if Instant::now() > end {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!("still running after {timeout:?}; output:\n{seen}");
            }
            while let Ok(chunk) = self.output.try_recv() {
                seen.push_str(&chunk);
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        while let Ok(chunk) = self.output.recv_timeout(Duration::from_secs(2)) {
            seen.push_str(&chunk);
        }
        (status, seen)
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

fn run(args: &[&str], cwd: &Path) -> (ExitStatus, String) {
    Proc::spawn(args, cwd).finish(String::new(), LONG)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The trajectory log as a header and rows of numbers.
fn read_log(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Asserts that two logs have the same columns and rows and agree to 1e-9 (absolute plus
/// relative) in every number; returns the largest difference seen.
fn assert_logs_agree(sim: &Path, dep: &Path, rows: usize) -> f64 {
    let (ha, a) = read_log(sim);
    let (hb, b) = read_log(dep);
    assert_eq!(ha, hb, "the two logs have different columns");
    assert_eq!((a.len(), b.len()), (rows, rows), "row counts");
    let mut worst = 0.0_f64;
    for (k, (ra, rb)) in a.iter().zip(&b).enumerate() {
        assert_eq!(ra.len(), ha.len(), "row {k} of {}", sim.display());
        assert_eq!(rb.len(), ha.len(), "row {k} of {}", dep.display());
        for (c, (x, y)) in ra.iter().zip(rb).enumerate() {
            let d = (x - y).abs();
            assert!(
                d <= 1e-9 + 1e-9 * x.abs(),
                "row {k} (t = {}), column {}: simulate {x} vs python {y}",
                ra[0],
                ha[c]
            );
            worst = worst.max(d);
        }
    }
    worst
}

#[test]
fn the_python_controller_in_lockstep_gives_simulates_log_to_1e_9() {
    if !python_ready() {
        return;
    }
    let dir = scratch("lockstep");
    let inst = instance("lockstep");
    let cfg = fixed_smc_config(&dir, 1.5, "", &format!("instance = \"{inst}\""));
    let (st, out) = run(
        &[
            "simulate",
            "--config",
            s(&cfg),
            "--out",
            s(&dir.join("sim")),
        ],
        &dir,
    );
    assert!(st.success(), "simulate failed:\n{out}");
    let (st, out) = run(
        &[
            "deploy",
            "--config",
            s(&cfg),
            "--out",
            s(&dir.join("dep")),
            "--mode",
            "lockstep",
            "--controller-command",
            &python_command(),
        ],
        &dir,
    );
    assert!(st.success(), "deploy failed:\n{out}");
    assert!(
        out.contains("python controller: the plant finished; 1500 commands sent"),
        "{out}"
    );
    assert!(!dir.join("dep/PARTIAL").exists());
    let worst = assert_logs_agree(
        &dir.join("sim/trajectory.csv"),
        &dir.join("dep/trajectory.csv"),
        1500,
    );
    // Not the Rust controller by accident: numpy and nalgebra round differently.
    assert!(worst > 0.0, "the logs are identical: was Python running?");
}

#[test]
fn spin_wait_and_a_perturbed_nominal_model_agree_too() {
    if !python_ready() {
        return;
    }
    let dir = scratch("spin");
    let inst = instance("spin");
    let cfg = fixed_smc_config(
        &dir,
        0.4,
        "force_limit = 12.0\n\n[controller.nominal]\nmass_scale = 1.3\ninertia_scale = 0.7\n",
        &format!("instance = \"{inst}\"\nwait = \"spin\""),
    );
    let (st, out) = run(
        &[
            "simulate",
            "--config",
            s(&cfg),
            "--out",
            s(&dir.join("sim")),
        ],
        &dir,
    );
    assert!(st.success(), "simulate failed:\n{out}");
    let (st, out) = run(
        &[
            "deploy",
            "--config",
            s(&cfg),
            "--out",
            s(&dir.join("dep")),
            "--controller-command",
            &python_command(),
        ],
        &dir,
    );
    assert!(st.success(), "deploy failed:\n{out}");
    assert!(out.contains("python controller: instance"), "{out}");
    assert!(out.contains("spin wait"), "{out}");
    assert_logs_agree(
        &dir.join("sim/trajectory.csv"),
        &dir.join("dep/trajectory.csv"),
        400,
    );
    // The controller's own clamp of 12 N was active at the start.
    let (h, rows) = read_log(&dir.join("dep/trajectory.csv"));
    let col = |name: String| h.iter().position(|c| *c == name).unwrap();
    let clamped = (1..=6).any(|i| {
        let (cmd, tau) = (col(format!("tau_cmd_{i}")), col(format!("tau_{i}")));
        rows.iter()
            .any(|r| r[cmd].abs() > 12.0 && r[tau].abs() == 12.0)
    });
    assert!(clamped, "no leg force was clamped at 12 N");
}

#[test]
fn the_controller_command_gets_the_deployment_in_its_environment_and_is_restarted() {
    let dir = scratch("env");
    let inst = instance("env");
    fixed_smc_config(
        &dir,
        0.2,
        "",
        &format!("instance = \"{inst}\"\nrestart = \"on-failure\"\nmax_restarts = 2"),
    );
    // Relative paths: the config must arrive absolute.
    let (st, out) = run(
        &[
            "deploy",
            "--config",
            "run.toml",
            "--out",
            "dep",
            "--timeout",
            "3.5",
            "--controller-command",
            "sh -c 'env | grep ^STEWART_ | sort >> env.txt; echo run >> env.txt; exit 3'",
        ],
        &dir,
    );
    assert_eq!(st.code(), Some(1), "deploy must fail:\n{out}");
    assert!(out.contains("controller: exit code 3"), "{out}");
    assert!(out.contains("restarts:   2"), "{out}");
    assert!(
        out.contains("the controller failed and was not restarted"),
        "{out}"
    );
    let env = std::fs::read_to_string(dir.join("env.txt")).unwrap();
    let one_run = format!(
        "STEWART_CONFIG={}\nSTEWART_INSTANCE={inst}\nSTEWART_MODE=lockstep\n\
         STEWART_TIMEOUT=3.5\nSTEWART_WAIT=event\nrun\n",
        dir.join("run.toml").display()
    );
    assert_eq!(env, one_run.repeat(3), "one start and two restarts");
    let partial = std::fs::read_to_string(dir.join("dep/PARTIAL")).unwrap();
    assert!(!partial.is_empty());
}

#[test]
fn a_controller_command_that_cannot_start_is_a_clear_error() {
    let dir = scratch("missing");
    let inst = instance("missing");
    let cfg = fixed_smc_config(&dir, 0.2, "", &format!("instance = \"{inst}\""));
    let (st, out) = run(
        &[
            "deploy",
            "--config",
            s(&cfg),
            "--out",
            s(&dir.join("dep")),
            "--controller-command",
            "/nonexistent/ctl --flag",
        ],
        &dir,
    );
    assert_eq!(st.code(), Some(1), "{out}");
    assert!(
        out.contains("starting the controller `/nonexistent/ctl --flag`"),
        "{out}"
    );
    assert!(out.contains("No such file or directory"), "{out}");
    let (st, out) = run(
        &[
            "deploy",
            "--config",
            s(&cfg),
            "--out",
            s(&dir.join("dep")),
            "--controller-command",
            "python3 'unterminated",
        ],
        &dir,
    );
    assert_eq!(st.code(), Some(2), "{out}");
    assert!(out.contains("unterminated ' quote"), "{out}");
}

#[test]
fn sigterm_to_deploy_stops_the_python_controller_and_keeps_the_log() {
    if !python_ready() {
        return;
    }
    let dir = scratch("sigterm");
    let inst = instance("sigterm");
    let cfg = fixed_smc_config(&dir, 60.0, "", &format!("instance = \"{inst}\""));
    let mut deploy = Proc::spawn(
        &[
            "deploy",
            "--config",
            s(&cfg),
            "--out",
            s(&dir.join("dep")),
            "--controller-command",
            &python_command(),
        ],
        &dir,
    );
    let mut seen = String::new();
    deploy.wait_for(&mut seen, "python controller: connected", LONG);
    std::thread::sleep(Duration::from_millis(300));
    // SAFETY: a signal to the deploy process this test started.
    assert_eq!(
        unsafe { libc::kill(deploy.child.id() as i32, libc::SIGTERM) },
        0
    );
    let (st, out) = deploy.finish(seen, Duration::from_secs(30));
    assert_eq!(st.code(), Some(130), "{out}");
    // Deploy forwards the signal to both children: the controller either gets it first
    // (exit 130) or sees the plant, stopped first, finish (exit 0). Either is a clean stop.
    let signalled = out.contains("python controller: stopped by signal 15")
        && out.contains("controller: exit code 130");
    let plant_first = out.contains("python controller: the plant finished")
        && out.contains("controller: exit code 0");
    assert!(signalled || plant_first, "{out}");
    let (_, rows) = read_log(&dir.join("dep/trajectory.csv"));
    assert!(
        !rows.is_empty() && rows.len() < 60_000,
        "{} rows",
        rows.len()
    );
    assert!(dir.join("dep/PARTIAL").exists());
}

#[test]
fn the_python_controller_refuses_a_config_it_does_not_implement() {
    if !python_ready() {
        return;
    }
    let dir = scratch("fuzzy");
    let inst = instance("fuzzy");
    // configs/paper.toml selects the fuzzy scheduler; the Python controller is the fixed SMC.
    let (st, out) = run(
        &[
            "deploy",
            "--config",
            concat!(env!("CARGO_MANIFEST_DIR"), "/configs/paper.toml"),
            "--out",
            s(&dir.join("dep")),
            "--instance",
            &inst,
            "--controller-command",
            &python_command(),
        ],
        &dir,
    );
    assert_eq!(st.code(), Some(1), "{out}");
    assert!(
        out.contains(
            "controller.scheduler.type: 'fuzzy' is not supported by the Python controller"
        ),
        "{out}"
    );
    assert!(
        out.contains("paper.toml"),
        "the message names the file:\n{out}"
    );
    assert!(
        out.contains("the controller failed and was not restarted"),
        "{out}"
    );
}

#[test]
fn an_outside_controller_dies_with_a_killed_deploy() {
    let dir = scratch("orphan");
    let inst = instance("orphan");
    let cfg = fixed_smc_config(&dir, 5.0, "", &format!("instance = \"{inst}\""));
    let mut deploy = Proc::spawn(
        &[
            "deploy",
            "--config",
            s(&cfg),
            "--out",
            s(&dir.join("dep")),
            "--timeout",
            "30",
            "--controller-command",
            "sh -c 'echo $$ > controller.pid; exec sleep 60'",
        ],
        &dir,
    );
    let mut seen = String::new();
    deploy.wait_for(&mut seen, "controller pid", LONG);
    let pid_file = dir.join("controller.pid");
    let end = Instant::now() + Duration::from_secs(10);
    let pid: i32 = loop {
        match std::fs::read_to_string(&pid_file).map(|t| t.trim().parse()) {
            Ok(Ok(pid)) => break pid,
            _ if Instant::now() < end => std::thread::sleep(Duration::from_millis(10)),
            _ => panic!("the controller wrote no pid:\n{seen}"),
        }
    };
    let alive = |pid: i32| {
        // A zombie still answers kill(0); look at its state instead.
        std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|stat| {
            !stat
                .rsplit(')')
                .next()
                .is_some_and(|rest| rest.trim_start().starts_with('Z'))
        })
    };
    assert!(alive(pid));
    deploy.child.kill().unwrap(); // SIGKILL: deploy cannot forward anything
    let _ = deploy.child.wait();
    let end = Instant::now() + Duration::from_secs(5);
    while alive(pid) && Instant::now() < end {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(!alive(pid), "the outside controller outlived its deploy");
}
