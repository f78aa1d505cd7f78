//! Hostile but fair input, end to end: endless and oversized files, huge quoted values,
//! durations a `Duration` cannot hold, `--out` naming a regular file, and mutated run
//! configs. Every case must end with a clear error (exit 1, or 2 for a bad flag), never a
//! panic, an abort or a hang.

use proptest::prelude::*;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Longest any one command may take here before the test calls it a hang.
const HANG: Duration = Duration::from_secs(30);

/// Runs `stewart args` with a deadline; panics (failing the test) on a hang.
fn stewart(args: &[&str]) -> Output {
    let child = Command::new(env!("CARGO_BIN_EXE_stewart"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the stewart binary starts");
    let started = Instant::now();
    let pid = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(HANG) {
        Ok(out) => out.expect("waiting for stewart"),
        Err(_) => {
            // SAFETY: plain kill(2) of the child this test started.
            unsafe { libc::kill(pid as libc::pid_t, libc::SIGKILL) };
            panic!(
                "stewart {args:?} still running after {:?}",
                started.elapsed()
            )
        }
    }
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The process ended by itself with `code`, printed no panic, and its error (if any) is one
/// `error:` message.
fn assert_clean_exit(out: &Output, codes: &[i32], what: &str) {
    let err = stderr(out);
    assert!(
        out.status.code().is_some_and(|c| codes.contains(&c)),
        "{what}: status {:?}, stderr {err}",
        out.status
    );
    assert!(!err.contains("panicked"), "{what}: {err}");
    assert!(!err.contains("RUST_BACKTRACE"), "{what}: {err}");
}

/// A one-line `error:` message (clap's usage hint after it aside) holding every `needles`.
fn assert_error(out: &Output, code: i32, needles: &[&str], what: &str) {
    assert_clean_exit(out, &[code], what);
    let err = stderr(out);
    let first = err.lines().next().unwrap_or_default();
    assert!(first.starts_with("error: "), "{what}: {err}");
    for n in needles {
        assert!(first.contains(n), "{what}: `{n}` missing from {err}");
    }
    if code == 1 {
        assert_eq!(err.lines().count(), 1, "{what}: {err}");
    }
}

/// A fresh temporary folder.
fn scratch() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary folder")
}

fn fis(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs/fis")
        .join(name)
        .display()
        .to_string()
}

/// A valid, fast run config (10 control steps) with the fuzzy scheduler of the paper.
fn base_config() -> String {
    format!(
        r#"[simulation]
duration = 0.01
dt = 0.001
integrator = "rk4"
substeps = 1
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]
initial_velocity = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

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
start = 0.002
end = 0.008
amplitude = 0.05

[controller]
type = "sliding_mode"
reaching_law = {{ type = "saturation", boundary = 0.05 }}

[controller.scheduler]
type = "fuzzy"
alpha_fis = "{alpha}"
gamma_fis = "{gamma}"
e_scale = [0.06, 0.06, 0.06, 0.1, 0.1, 0.1]
edot_scale = [0.1, 0.1, 0.1, 0.4, 0.4, 0.4]

[runtime]
mode = "lockstep"
command_timeout = 0.05

[metrics]
settle_time = 0.005
"#,
        alpha = fis("paper_alpha.fis"),
        gamma = fis("paper_gamma.fis"),
    )
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn the_base_config_runs() {
    let dir = scratch();
    let cfg = write(dir.path(), "run.toml", &base_config());
    let out_dir = dir.path().join("out");
    let out = stewart(&["simulate", "--config", s(&cfg), "--out", s(&out_dir)]);
    assert_clean_exit(&out, &[0], "base config");
    // 0.01 s at dt = 1 ms: a header and the rows of t = 0 … 0.009 (or 0.01), starting at the
    // configured initial pose; metrics.csv has its header and one row.
    let log = std::fs::read_to_string(out_dir.join("trajectory.csv")).unwrap();
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..4], &["t", "q_x", "q_y", "q_z"], "{header:?}");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!((10..=11).contains(&rows.len()), "{} rows", rows.len());
    assert_eq!(&rows[0][..4], &[0.0, 0.0, 0.0, 0.25]);
    for (k, r) in rows.iter().enumerate() {
        assert!(
            (r[0] - k as f64 * 0.001).abs() < 1e-12,
            "row {k}: t = {}",
            r[0]
        );
    }
    let metrics = std::fs::read_to_string(out_dir.join("metrics.csv")).unwrap();
    assert_eq!(metrics.lines().count(), 2, "{metrics}");
}

#[test]
fn an_endless_config_fails_quickly_naming_the_limit() {
    let dir = scratch();
    let out_dir = dir.path().join("out");
    let runs: [&[&str]; 4] = [
        &["simulate", "--config", "/dev/zero", "--out", s(&out_dir)],
        &["experiment", "--config", "/dev/zero", "--out", s(&out_dir)],
        &[
            "tune",
            "--system",
            "alpha",
            "--config",
            "/dev/zero",
            "--out",
            s(&out_dir),
        ],
        &["ik", "--pose", "0,0,0.25,0,0,0", "--config", "/dev/zero"],
    ];
    for args in runs {
        let started = Instant::now();
        let out = stewart(args);
        assert_error(&out, 1, &["/dev/zero", "64 MiB"], args[0]);
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "{}: {:?}",
            args[0],
            started.elapsed()
        );
    }
}

#[test]
fn an_endless_fis_named_by_a_config_fails_quickly() {
    let dir = scratch();
    let text = base_config().replace(&fis("paper_alpha.fis"), "/dev/zero");
    let cfg = write(dir.path(), "run.toml", &text);
    let out_dir = dir.path().join("out");
    let started = Instant::now();
    let out = stewart(&["simulate", "--config", s(&cfg), "--out", s(&out_dir)]);
    assert_error(
        &out,
        1,
        &["alpha_fis", "/dev/zero"],
        "alpha_fis = /dev/zero",
    );
    assert!(
        started.elapsed() < Duration::from_secs(10),
        "{:?}",
        started.elapsed()
    );
}

#[test]
fn a_huge_value_is_refused_or_cut_in_the_message() {
    let dir = scratch();
    let base = base_config();
    // 100 MB: past the size cap, refused before it is parsed.
    let path = dir.path().join("huge.toml");
    {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        f.write_all(b"[simulation]\nduration = \"").unwrap();
        let chunk = vec![b'x'; 1 << 20];
        for _ in 0..100 {
            f.write_all(&chunk).unwrap();
        }
        f.write_all(b"\"\n").unwrap();
    }
    let out_dir = dir.path().join("out");
    let out = stewart(&["simulate", "--config", s(&path), "--out", s(&out_dir)]);
    assert_error(&out, 1, &["huge.toml", "64 MiB"], "100 MB value");
    assert!(out.stderr.len() < 1000, "{} bytes", out.stderr.len());
    std::fs::remove_file(&path).unwrap();
    // 8 MB inside the cap: the quoted value is cut, the key and the expectation stay.
    let long = "x".repeat(8 << 20);
    let cases = [
        (
            base.replace("duration = 0.01", &format!("duration = \"{long}\"")),
            "simulation.duration",
        ),
        (
            base.replace("type = \"paper\"", &format!("type = \"{long}\"")),
            "reference",
        ),
        (
            base.replace("duration = 0.01", &format!("duration = 0.01 {long}")),
            "line 2",
        ),
        (
            base.replace("gravity = 9.81", &format!("gravity = 9.81\n{long} = 1")),
            "plant",
        ),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let cfg = write(dir.path(), "long.toml", text);
        let out = stewart(&["simulate", "--config", s(&cfg), "--out", s(&out_dir)]);
        assert_clean_exit(&out, &[1], needle);
        let err = stderr(&out);
        assert!(err.len() < 2000, "case {i}: {} bytes", err.len());
        assert!(err.contains(needle) && err.contains('…'), "case {i}: {err}");
    }
}

#[test]
fn durations_a_duration_cannot_hold_give_clear_errors() {
    let dir = scratch();
    let cfg = write(dir.path(), "run.toml", &base_config());
    let out_dir = dir.path().join("out");
    for bad in ["1e300", "inf", "NaN", "-1", "0"] {
        for cmd in ["plant", "controller", "deploy"] {
            let timeout = format!("--timeout={bad}");
            let mut args = vec![cmd, "--config", s(&cfg), &timeout];
            if cmd != "controller" {
                args.extend(["--out", s(&out_dir)]);
            }
            let out = stewart(&args);
            assert_error(&out, 2, &["--timeout"], &format!("{cmd} --timeout {bad}"));
        }
    }
    let out = stewart(&["plant", "--config", s(&cfg), "--timeout", "1e300"]);
    assert!(stderr(&out).contains("1e9"), "{}", stderr(&out));

    let text = base_config().replace("command_timeout = 0.05", "command_timeout = 1e300");
    let cfg = write(dir.path(), "timeout.toml", &text);
    for cmd in ["simulate", "plant", "deploy"] {
        let out = stewart(&[cmd, "--config", s(&cfg), "--out", s(&out_dir)]);
        assert_error(
            &out,
            1,
            &["runtime.command_timeout", "1e300", "1e9"],
            &format!("{cmd} with command_timeout = 1e300"),
        );
    }
    let out = stewart(&["controller", "--config", s(&cfg)]);
    assert_error(&out, 1, &["runtime.command_timeout"], "controller");

    let text = base_config()
        .replace("duration = 0.01", "duration = 1e300")
        .replace("dt = 0.001", "dt = 1e300");
    let cfg = write(dir.path(), "period.toml", &text);
    let out = stewart(&["simulate", "--config", s(&cfg), "--out", s(&out_dir)]);
    assert_error(&out, 1, &["simulation.dt"], "dt = 1e300");

    let cfg = write(dir.path(), "run.toml", &base_config());
    for bad in ["1e300", "1e10"] {
        let out = stewart(&[
            "tune",
            "--system",
            "alpha",
            "--config",
            s(&cfg),
            "--out",
            s(&out_dir),
            "--max-evaluations",
            "1",
            "--max-time",
            bad,
        ]);
        assert_error(
            &out,
            1,
            &["--max-time", "1e9"],
            &format!("tune --max-time {bad}"),
        );
    }
}

#[test]
fn out_naming_a_regular_file_gives_one_clear_error() {
    let dir = scratch();
    let cfg = write(dir.path(), "run.toml", &base_config());
    let file = write(dir.path(), "taken", "a file, not a folder\n");
    let experiment = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper-experiment.toml");
    let runs: [&[&str]; 4] = [
        &["simulate", "--config", s(&cfg), "--out", s(&file)],
        &[
            "experiment",
            "--config",
            s(&experiment),
            "--duration",
            "0.01",
            "--out",
            s(&file),
        ],
        &[
            "tune",
            "--system",
            "alpha",
            "--config",
            s(&cfg),
            "--max-evaluations",
            "1",
            "--out",
            s(&file),
        ],
        &["plant", "--config", s(&cfg), "--out", s(&file)],
    ];
    for args in runs {
        let out = stewart(args);
        assert_error(&out, 1, &["taken"], args[0]);
        let err = stderr(&out);
        // Said once, as what it is (not "File exists (os error 17)").
        assert_eq!(err.matches("not a folder").count(), 1, "{}: {err}", args[0]);
        assert!(!err.contains("os error"), "{}: {err}", args[0]);
    }
    assert_eq!(
        std::fs::read_to_string(&file).unwrap(),
        "a file, not a folder\n"
    );
}

/// Spans of the numbers in `text` (a digit, optionally after a sign, then number characters).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let starts = bytes[i].is_ascii_digit()
            || (bytes[i] == b'-' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit));
        let after_word = i > 0 && (bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        if starts && !after_word {
            let mut j = i + 1;
            while j < bytes.len() && (bytes[j].is_ascii_digit() || b".eE+-".contains(&bytes[j])) {
                j += 1;
            }
            spans.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    spans
}

/// One edit of a config text.
#[derive(Clone, Debug)]
enum Mutation {
    /// Replace the k-th number (modulo the count) by a hostile value.
    Number(usize, &'static str),
    /// Delete the k-th line.
    DeleteLine(usize),
    /// Write the k-th line twice (a duplicate key or table).
    DuplicateLine(usize),
    /// Cut the text at this fraction of its length.
    Truncate(f64),
}

const HOSTILE_NUMBERS: [&str; 14] = [
    "0",
    "-1",
    "1e300",
    "-1e300",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "\"NaN\"",
    "18446744073709551616",
    "9223372036854775807",
    "4294967296",
    "1e9",
    "[]",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), proptest::sample::select(&HOSTILE_NUMBERS[..]))
            .prop_map(|(k, v)| Mutation::Number(k, v)),
        2 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        1 => (0.0..1.0f64).prop_map(Mutation::Truncate),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    match *m {
        Mutation::Number(k, v) => {
            let spans = number_spans(text);
            // An earlier cut may have left no number (or no line) to edit.
            if spans.is_empty() {
                return text.to_string();
            }
            let (a, b) = spans[k % spans.len()];
            format!("{}{v}{}", &text[..a], &text[b..])
        }
        Mutation::DeleteLine(k) | Mutation::DuplicateLine(k) => {
            let lines: Vec<&str> = text.lines().collect();
            if lines.is_empty() {
                return text.to_string();
            }
            let k = k % lines.len();
            let mut out: Vec<&str> = Vec::with_capacity(lines.len() + 1);
            for (i, line) in lines.iter().enumerate() {
                if i != k || matches!(m, Mutation::DuplicateLine(_)) {
                    out.push(line);
                }
                if i == k && matches!(m, Mutation::DuplicateLine(_)) {
                    out.push(line);
                }
            }
            out.join("\n") + "\n"
        }
        Mutation::Truncate(f) => {
            let mut end = (text.len() as f64 * f) as usize;
            while !text.is_char_boundary(end) {
                end -= 1;
            }
            text[..end].to_string()
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 64,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// `stewart simulate` on a mutated config succeeds or fails with a message: exit 0, 1
    /// or 2, never a panic (101) or an abort (134).
    #[test]
    fn mutated_configs_never_panic(mutations in proptest::collection::vec(mutation(), 1..4)) {
        let text = mutations.iter().fold(base_config(), |t, m| apply(&t, m));
        let dir = scratch();
        let cfg = write(dir.path(), "run.toml", &text);
        let out_dir = dir.path().join("out");
        let out = stewart(&["simulate", "--config", s(&cfg), "--out", s(&out_dir)]);
        let err = stderr(&out);
        prop_assert!(
            out.status.code().is_some_and(|c| [0, 1, 2].contains(&c)),
            "status {:?} for {mutations:?}: {err}",
            out.status
        );
        prop_assert!(!err.contains("panicked"), "{mutations:?}: {err}");
        if out.status.code() != Some(0) {
            prop_assert!(!err.trim().is_empty(), "{mutations:?}: no message");
            prop_assert!(err.len() < 4000, "{mutations:?}: {} bytes", err.len());
        }
    }
}

#[test]
fn mutations_of_a_text_without_numbers_or_lines_leave_it() {
    assert_eq!(apply("[a]\n", &Mutation::Number(3, "nan")), "[a]\n");
    assert_eq!(apply("", &Mutation::DeleteLine(2)), "");
    assert_eq!(apply("", &Mutation::DuplicateLine(0)), "");
}

#[test]
fn number_spans_find_every_number() {
    let spans = number_spans("a = 1\nb_2 = [-0.5, 3e-4]\nc = \"x9\"\n");
    let text = "a = 1\nb_2 = [-0.5, 3e-4]\nc = \"x9\"\n";
    let found: Vec<&str> = spans.iter().map(|&(a, b)| &text[a..b]).collect();
    assert_eq!(found, ["1", "-0.5", "3e-4"]);
}

/// The probe of issue 25: a named pipe without a writer as `--config`, as a `.fis` file and as
/// a nominal model's `from =` fails at once naming the pipe (it used to block in open(2)
/// for ever); `--out` a device is "not a folder"; a seed of 2⁶⁴ − 1 is refused.
#[test]
fn named_pipes_devices_and_huge_seeds_fail_at_once() {
    let dir = scratch();
    let fifo = dir.path().join("pipe");
    let c = std::ffi::CString::new(s(&fifo)).unwrap();
    // SAFETY: mkfifo(3) with a valid C string.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let out_dir = dir.path().join("out");
    let fis_pipe = write(
        dir.path(),
        "fis.toml",
        &base_config().replace(&fis("paper_alpha.fis"), s(&fifo)),
    );
    let loop_cfg =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/identify/loop-identified.toml");
    let nominal_pipe = write(
        dir.path(),
        "nominal.toml",
        &std::fs::read_to_string(&loop_cfg)
            .unwrap()
            .replace("from = \"model.toml\"", &format!("from = \"{}\"", s(&fifo))),
    );
    let runs: [&[&str]; 7] = [
        &["simulate", "--config", s(&fifo), "--out", s(&out_dir)],
        &["experiment", "--config", s(&fifo), "--out", s(&out_dir)],
        &[
            "tune",
            "--system",
            "alpha",
            "--config",
            s(&fifo),
            "--out",
            s(&out_dir),
        ],
        &["controller", "--config", s(&fifo)],
        &["ik", "--pose", "0,0,0.25,0,0,0", "--config", s(&fifo)],
        &["simulate", "--config", s(&fis_pipe), "--out", s(&out_dir)],
        &[
            "simulate",
            "--config",
            s(&nominal_pipe),
            "--out",
            s(&out_dir),
        ],
    ];
    for args in runs {
        let out = stewart(args);
        assert_error(&out, 1, &[s(&fifo), "named pipe"], args[0]);
    }
    let cfg = write(dir.path(), "run.toml", &base_config());
    let out = stewart(&["deploy", "--config", s(&cfg), "--out", "/dev/full"]);
    assert_error(
        &out,
        1,
        &["/dev/full: not a folder"],
        "deploy --out /dev/full",
    );
    let exp = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/realistic-experiment.toml");
    let out = stewart(&[
        "experiment",
        "--config",
        s(&exp),
        "--out",
        s(&out_dir),
        "--seed",
        "18446744073709551615",
    ]);
    assert_error(&out, 1, &["--seed", "9223372036854775807"], "--seed 2^64-1");
}
