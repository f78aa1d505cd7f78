//! Issue 25, end to end on the built binary: an output never replaces an input, two runs
//! never share a folder, an input that is a named pipe never hangs a command, and an outside
//! controller is told apart (its early exit, the run length, its environment).

mod common;

use common::stewart;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::process::{Child, Output, Stdio};
use std::time::{Duration, Instant};

/// Longest any one command may take here before the test calls it a hang.
const HANG: Duration = Duration::from_secs(30);

/// Runs `stewart args` (with `env` added) to completion, killing it on a hang.
fn run_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = stewart();
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let child = cmd.spawn().expect("stewart starts");
    finish(child, args)
}

fn run(args: &[&str]) -> Output {
    run_env(args, &[])
}

fn finish(child: Child, what: &[&str]) -> Output {
    let pid = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(HANG) {
        Ok(out) => out.expect("waiting for stewart"),
        Err(_) => {
            // SAFETY: kill(2) of the child this test started.
            unsafe { libc::kill(pid as libc::pid_t, libc::SIGKILL) };
            panic!("stewart {what:?} hung")
        }
    }
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The one-line error of a clean failure (exit 1, no panic).
fn error(out: &Output) -> String {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `configs/paper.toml` with absolute `.fis` paths, `duration` s long, a comment to tell it
/// from a written config, at `path`.
fn write_config(path: &Path, duration: f64) -> String {
    let text = std::fs::read_to_string(root().join("configs/paper.toml"))
        .unwrap()
        .replace("duration = 10.0", &format!("duration = {duration}"))
        .replace(
            "\"fis/",
            &format!("\"{}/", root().join("configs/fis").display()),
        );
    let text = format!("# the user's own config, with its comments\n{text}");
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, &text).unwrap();
    text
}

/// A file of `bytes` standing in for an input the command would read.
fn input(path: &Path, bytes: &str) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, bytes).unwrap();
}

/// Each command with an output equal to one of its inputs is refused, naming both, and the
/// input keeps its bytes.
#[test]
fn an_output_equal_to_an_input_is_refused_and_the_input_kept() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let config = d.join("run.toml");
    let text = write_config(&config, 0.05);
    let log = d.join("trajectory.csv");
    let data = d.join("poses.csv");
    input(&log, "t,q_x\n0,0\n");
    input(&data, "x,y,z,phi,theta,psi,l1,l2,l3,l4,l5,l6\n");
    let link = d.join("link.csv");
    std::os::unix::fs::symlink(&log, &link).unwrap();
    let cases: Vec<(Vec<&str>, &Path, &str)> = vec![
        (
            vec![
                "identify",
                "--log",
                s(&log),
                "--config",
                s(&config),
                "--out",
                s(&log),
            ],
            &log,
            "--log",
        ),
        (
            vec![
                "identify",
                "--log",
                s(&log),
                "--config",
                s(&config),
                "--out",
                s(&link),
            ],
            &log,
            "--log",
        ),
        (
            vec![
                "identify",
                "--log",
                s(&log),
                "--config",
                s(&config),
                "--out",
                s(&config),
            ],
            &config,
            "--config",
        ),
        (
            vec![
                "calibrate",
                "--data",
                s(&data),
                "--config",
                s(&config),
                "--out",
                s(&data),
            ],
            &data,
            "--data",
        ),
        (
            vec![
                "calibration-data",
                "--config",
                s(&config),
                "--out",
                s(&config),
            ],
            &config,
            "--config",
        ),
        (
            vec![
                "calibration-data",
                "--config",
                s(&config),
                "--out",
                s(&data),
                "--truth",
                s(&config),
            ],
            &config,
            "--config",
        ),
        (
            vec![
                "animate",
                "--log",
                s(&log),
                "--config",
                s(&config),
                "--out",
                s(&log),
            ],
            &log,
            "--log",
        ),
    ];
    for (args, kept, flag) in cases {
        let before = std::fs::read(kept).unwrap();
        let err = error(&run(&args));
        assert!(
            err.contains(&format!("the {flag} {}", kept.display())),
            "{args:?}: {err}"
        );
        assert!(err.contains("would replace the input"), "{args:?}: {err}");
        assert_eq!(std::fs::read(kept).unwrap(), before, "{args:?}");
    }
    assert_eq!(std::fs::read_to_string(&config).unwrap(), text);
}

/// `simulate`, `experiment` and `deploy` into the folder that holds the config being run
/// refuse; the user's `config.toml`, comments and all, stays.
#[test]
fn a_run_folder_holding_the_config_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let config = d.join("config.toml");
    let text = write_config(&config, 0.05);
    for cmd in ["simulate", "deploy"] {
        let err = error(&run(&[cmd, "--config", s(&config), "--out", s(d)]));
        assert!(err.contains("is the --config"), "{cmd}: {err}");
        assert_eq!(std::fs::read_to_string(&config).unwrap(), text, "{cmd}");
        assert!(!d.join("trajectory.csv").exists(), "{cmd}");
    }
    // An experiment writes DIR/<scenario>/<controller>/config.toml.
    let nested = d.join("exp/nominal/fuzzy/config.toml");
    std::fs::create_dir_all(nested.parent().unwrap()).unwrap();
    std::fs::copy(root().join("configs/paper-experiment.toml"), &nested).unwrap();
    let before = std::fs::read(&nested).unwrap();
    let out = d.join("exp");
    let err = error(&run(&[
        "experiment",
        "--config",
        s(&nested),
        "--out",
        s(&out),
    ]));
    assert!(err.contains("holds the --config"), "{err}");
    assert_eq!(std::fs::read(&nested).unwrap(), before);
    // Another folder runs.
    let ok = run(&[
        "simulate",
        "--config",
        s(&config),
        "--out",
        s(&d.join("run")),
    ]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    assert_eq!(std::fs::read_to_string(&config).unwrap(), text);
}

/// A gamma-only tuning into the config's `fis/` folder leaves the user's own
/// `tuned_alpha.fis` (which the config reads) alone; an alpha tuning there is refused.
#[test]
fn tune_removes_only_its_own_files() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let fis = d.join("fis");
    std::fs::create_dir_all(&fis).unwrap();
    let own = fis.join("tuned_alpha.fis");
    std::fs::copy(root().join("configs/fis/paper_alpha.fis"), &own).unwrap();
    let mine = std::fs::read(&own).unwrap();
    let config = d.join("run.toml");
    let text = write_config(&config, 0.05).replace(
        &format!("{}/paper_alpha.fis", root().join("configs/fis").display()),
        "fis/tuned_alpha.fis",
    );
    std::fs::write(&config, text).unwrap();
    let tune = |system: &str| {
        run_env(
            &[
                "tune",
                "--config",
                s(&config),
                "--system",
                system,
                "--max-evaluations",
                "1",
                "--out",
                s(&fis),
            ],
            &[("RAYON_NUM_THREADS", "2")],
        )
    };
    let o = tune("gamma");
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&own).unwrap(),
        mine,
        "the user's tuned_alpha.fis"
    );
    assert!(fis.join("tuned_gamma.fis").is_file());
    let manifest = std::fs::read_to_string(fis.join(".stewart-tune-files")).unwrap();
    assert!(
        manifest.lines().any(|l| l == "tuned_gamma.fis"),
        "{manifest}"
    );
    assert!(
        !manifest.lines().any(|l| l == "tuned_alpha.fis"),
        "{manifest}"
    );
    // A second gamma tuning removes the first one's files, and still not the user's.
    let o = tune("gamma");
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read(&own).unwrap(), mine);
    let err = error(&tune("alpha"));
    assert!(err.contains("tuned_alpha.fis"), "{err}");
    assert_eq!(std::fs::read(&own).unwrap(), mine);
}

/// The PID a held folder's lock file names, once the holder has written it.
fn wait_for_lock(dir: &Path, child: &mut Child) -> u32 {
    let lock = dir.join(".stewart.lock");
    let started = Instant::now();
    loop {
        if let Some(pid) = std::fs::read_to_string(&lock)
            .ok()
            .and_then(|t| t.lines().next().and_then(|l| l.parse().ok()))
        {
            return pid;
        }
        assert!(child.try_wait().unwrap().is_none(), "the first run ended");
        assert!(started.elapsed() < HANG, "no lock in {}", lock.display());
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A long `simulate` into `out` of `config`, holding the folder.
fn holder(config: &Path, out: &Path) -> Child {
    stewart()
        .args(["simulate", "--config", s(config), "--out", s(out)])
        .args(["--duration", "500"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Every line of a log has the header's width.
fn assert_whole_rows(log: &Path) -> usize {
    let text = std::fs::read_to_string(log).unwrap();
    let mut lines = text.lines();
    let width = lines.next().unwrap().split(',').count();
    let mut rows = 0;
    for (i, l) in lines.enumerate() {
        assert_eq!(l.split(',').count(), width, "row {i} of {}", log.display());
        rows += 1;
    }
    rows
}

/// A second run into a held folder fails at once naming the holder's PID and command, for
/// every command that writes a folder; the holder's log stays whole.
#[test]
fn a_held_folder_refuses_a_second_run_naming_the_holder() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let config = d.join("run.toml");
    write_config(&config, 0.05);
    let out = d.join("out");
    let mut first = holder(&config, &out);
    let pid = wait_for_lock(&out, &mut first);
    assert_eq!(pid, first.id());
    let experiment = root().join("configs/paper-experiment.toml");
    let seconds = [
        vec!["simulate", "--config", s(&config), "--out", s(&out)],
        vec!["deploy", "--config", s(&config), "--out", s(&out)],
        vec!["experiment", "--config", s(&experiment), "--out", s(&out)],
        vec![
            "tune",
            "--config",
            s(&config),
            "--max-evaluations",
            "1",
            "--out",
            s(&out),
        ],
        vec!["paper", "--out", s(&out), "--duration", "0.01"],
    ];
    for args in &seconds {
        let err = error(&run(args));
        assert!(err.contains(&format!("PID {pid}")), "{args:?}: {err}");
        assert!(err.contains("simulate --config"), "{args:?}: {err}");
        assert!(err.contains("in use by another run"), "{args:?}: {err}");
    }
    // SAFETY: kill(2) of the child this test started.
    unsafe { libc::kill(first.id() as libc::pid_t, libc::SIGTERM) };
    let out1 = first.wait_with_output().unwrap();
    assert_eq!(out1.status.code(), Some(130), "{}", stderr(&out1));
    assert!(assert_whole_rows(&out.join("trajectory.csv")) > 0);
    // Released on exit (here after a signal), and on a crash: after kill -9 too.
    let mut second = holder(&config, &out);
    wait_for_lock(&out, &mut second);
    second.kill().unwrap();
    second.wait().unwrap();
    let o = run(&["simulate", "--config", s(&config), "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_whole_rows(&out.join("trajectory.csv"));
}

/// Two Monte Carlo experiments into one folder at once: one runs, the other is refused.
#[test]
fn two_monte_carlos_into_one_folder_do_not_mix() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let exp = root().join("configs/realistic-experiment.toml");
    let out = d.join("mc");
    let spawn = || {
        stewart()
            .args(["experiment", "--config", s(&exp), "--out", s(&out)])
            .args([
                "--runs",
                "2",
                "--duration",
                "0.05",
                "--scenario",
                "rotational",
            ])
            .env("RAYON_NUM_THREADS", "1")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(), spawn());
    let (a, b) = (finish(a, &["experiment a"]), finish(b, &["experiment b"]));
    let refused = [&a, &b]
        .iter()
        .filter(|o| stderr(o).contains("in use by another run"))
        .count();
    let ran = [&a, &b].iter().filter(|o| o.status.success()).count();
    assert!(ran >= 1, "{}\n{}", stderr(&a), stderr(&b));
    assert_eq!(ran + refused, 2, "{}\n{}", stderr(&a), stderr(&b));
    let csv = std::fs::read_to_string(out.join("montecarlo.csv")).unwrap();
    let mut lines = csv.lines();
    let width = lines.next().unwrap().split(',').count();
    assert!(lines.all(|l| l.split(',').count() == width), "{csv}");
}

/// `--config`, an experiment, a `.fis` file and a nominal `from =` naming a named pipe
/// without a writer are refused at once, naming the pipe.
#[test]
fn a_named_pipe_input_is_refused_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let fifo = d.join("pipe");
    let c = std::ffi::CString::new(s(&fifo)).unwrap();
    // SAFETY: mkfifo(3) with a valid C string.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let config = d.join("run.toml");
    let text = write_config(&config, 0.05);
    let with_pipe = d.join("pipe-fis.toml");
    std::fs::write(
        &with_pipe,
        text.replace(
            &format!("{}/paper_alpha.fis", root().join("configs/fis").display()),
            s(&fifo),
        ),
    )
    .unwrap();
    let out = d.join("out");
    for args in [
        vec!["simulate", "--config", s(&fifo), "--out", s(&out)],
        vec!["experiment", "--config", s(&fifo), "--out", s(&out)],
        vec!["deploy", "--config", s(&fifo), "--out", s(&out)],
        vec!["fis", "show", s(&fifo)],
        vec!["ik", "--pose", "0,0,0.25,0,0,0", "--config", s(&fifo)],
        vec!["simulate", "--config", s(&with_pipe), "--out", s(&out)],
        vec!["animate", "--log", s(&fifo), "--out", s(&d.join("a.gif"))],
        vec![
            "identify",
            "--log",
            s(&fifo),
            "--config",
            s(&config),
            "--out",
            s(&d.join("m.toml")),
        ],
    ] {
        let err = error(&run(&args));
        assert!(err.contains(s(&fifo)), "{args:?}: {err}");
        assert!(err.contains("named pipe"), "{args:?}: {err}");
    }
}

/// SIGTERM ends a command within a second wherever it is, here an outside `stewart
/// controller` waiting for a plant that never comes.
#[test]
fn sigterm_ends_a_waiting_controller() {
    let tmp = tempfile::tempdir().unwrap();
    let config = tmp.path().join("run.toml");
    write_config(&config, 0.05);
    let mut child = stewart()
        .args(["controller", "--config", s(&config), "--timeout", "60"])
        .args(["--instance", &format!("t{}-sigterm", std::process::id())])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    // SAFETY: kill(2) of the child this test started.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        assert!(
            started.elapsed() < HANG,
            "SIGTERM did not end the controller"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(child.wait().unwrap().code(), Some(130));
}

/// A deploy config of the paper's platform with fixed gains on its own instance.
fn deploy_config(dir: &Path, test: &str, duration: f64) -> PathBuf {
    let path = dir.join("deploy.toml");
    let text = write_config(&path, duration);
    assert!(
        text.contains("[runtime]\n"),
        "paper.toml has a [runtime] table"
    );
    let text = text.replace(
        "[runtime]\n",
        &format!(
            "[runtime]\ninstance = \"t{}-{test}\"\nrestart = \"never\"\n",
            std::process::id()
        ),
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// A controller that exits before it answered step 0 ends the deploy (well before the
/// 60 s timeout), with its exit status and its last stderr lines in the message and PARTIAL.
#[test]
fn a_controller_that_exits_at_once_is_named_in_partial() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let config = deploy_config(d, "early", 0.2);
    for (command, status, said) in [
        ("true", "exited with code 0", "nothing on its stderr"),
        (
            "sh -c 'echo no model here >&2; exit 0'",
            "exited with code 0",
            "no model here",
        ),
    ] {
        let out = d.join("out");
        let o = run(&[
            "deploy",
            "--config",
            s(&config),
            "--out",
            s(&out),
            "--timeout",
            "60",
            "--controller-command",
            command,
        ]);
        let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
        assert_eq!(o.status.code(), Some(1), "{text}");
        let partial = std::fs::read_to_string(out.join("PARTIAL")).unwrap();
        for needle in [status, said, "before it answered step 0"] {
            assert!(partial.contains(needle), "{command}: {partial}");
            assert!(text.contains(needle), "{command}: {text}");
        }
        assert!(!text.contains("same instance"), "{text}");
    }
}

/// An outside `stewart controller` without flags takes STEWART_CONFIG and STEWART_INSTANCE
/// (as `deploy` hands them to it), and works with `deploy --duration` started from the
/// original file: the handshake hash leaves out the run's length.
#[test]
fn an_outside_stewart_controller_works_with_a_shorter_deploy() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let config = deploy_config(d, "outside", 5.0);
    let out = d.join("out");
    let exe = env!("CARGO_BIN_EXE_stewart");
    let o = run(&[
        "deploy",
        "--config",
        s(&config),
        "--out",
        s(&out),
        "--duration",
        "0.05",
        "--controller-command",
        &format!("'{exe}' controller"),
    ]);
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        stderr(&o)
    );
    assert_eq!(assert_whole_rows(&out.join("trajectory.csv")), 50);
    assert!(!out.join("PARTIAL").exists());
    // Without STEWART_CONFIG, the flag is asked for.
    let err = error(&run(&["controller"]));
    assert!(
        err.contains("--config") && err.contains("STEWART_CONFIG"),
        "{err}"
    );
}

/// How an output is placed relative to an input in the hostile property below.
#[derive(Clone, Copy, Debug)]
enum Relation {
    /// The same path.
    Same,
    /// A symbolic link to the input.
    Link,
    /// The same file through `dir/../dir` spelling.
    Dotted,
    /// The output folder holds the input under a name the run writes.
    Inside,
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Any command, any way of spelling an output that is its input: refused, naming both,
    /// the input unchanged.
    #[test]
    fn hostile_output_over_input_pairs(command in 0usize..6, relation in prop_oneof![
        Just(Relation::Same), Just(Relation::Link), Just(Relation::Dotted), Just(Relation::Inside)
    ]) {
        let tmp = tempfile::tempdir().unwrap();
        let d = tmp.path().join("w");
        std::fs::create_dir_all(&d).unwrap();
        // (command, input flag, input file name); a folder-writing run reads config.toml.
        let (cmd, flag, name) = [
            ("identify", "--log", "trajectory.csv"),
            ("identify", "--config", "config.toml"),
            ("calibrate", "--data", "trajectory.csv"),
            ("animate", "--log", "trajectory.csv"),
            ("simulate", "--config", "config.toml"),
            ("deploy", "--config", "config.toml"),
        ][command];
        let file = d.join(name);
        if name == "config.toml" {
            write_config(&file, 0.05);
        } else {
            input(&file, "t,q_x\n0,0\n");
        }
        let before = std::fs::read(&file).unwrap();
        let folder_run = matches!(cmd, "simulate" | "deploy");
        let out: PathBuf = match (relation, folder_run) {
            (Relation::Same | Relation::Inside, true) => d.clone(),
            (Relation::Same | Relation::Inside, false) => file.clone(),
            (Relation::Link, _) => {
                let link = tmp.path().join("link");
                let target = if folder_run { d.clone() } else { file.clone() };
                std::os::unix::fs::symlink(&target, &link).unwrap();
                link
            }
            (Relation::Dotted, true) => d.join("..").join("w"),
            (Relation::Dotted, false) => d.join("..").join("w").join(name),
        };
        let config = if name == "config.toml" { file.clone() } else {
            let c = tmp.path().join("other.toml");
            write_config(&c, 0.05);
            c
        };
        let mut args: Vec<String> = vec![cmd.into()];
        match cmd {
            "identify" => args.extend(["--log".into(), s(&if flag == "--log" { file.clone() } else {
                let l = tmp.path().join("l.csv"); input(&l, "t\n"); l
            }).into(), "--config".into(), s(&config).into()]),
            "calibrate" => args.extend(["--data".into(), s(&file).into(), "--config".into(), s(&config).into()]),
            "animate" => args.extend(["--log".into(), s(&file).into(), "--config".into(), s(&config).into()]),
            _ => args.extend(["--config".into(), s(&config).into()]),
        }
        args.extend(["--out".into(), s(&out).into()]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run(&args);
        let err = error(&o);
        prop_assert!(err.contains("would replace the input"), "{:?}: {}", args, err);
        prop_assert!(err.contains(flag), "{:?}: {}", args, err);
        prop_assert_eq!(std::fs::read(&file).unwrap(), before);
    }
}
