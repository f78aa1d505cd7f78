//! Output to a reader that stops early ends a command quietly (exit 0, no panic, no
//! message), and `fis eval` on endless input stops at a signal with the rows done written.

use std::io::{Read, Write};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn stewart() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
}

/// Runs `args` with stdout a pipe whose read end is closed at once (`| head -0`).
fn with_closed_stdout(args: &[&str]) -> (Option<i32>, String) {
    let mut child = stewart()
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_closed_stdout_ends_every_printing_command_quietly() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let fis = root.join("configs/fis/paper_gamma.fis");
    let config = root.join("configs/paper.toml");
    let out = dir.path().join("sim");
    let cases: Vec<Vec<&str>> = vec![
        vec!["ik", "--pose", "0,0,0.25,0,0,0"],
        vec!["ik", "--pose", "0,0,0.25,0,0,0", "--json"],
        vec!["fk", "--legs", "0.25,0.25,0.25,0.25,0.25,0.25"],
        vec!["fis", "show", fis.to_str().unwrap()],
        vec![
            "simulate",
            "--config",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--duration",
            "0.2",
        ],
    ];
    for args in cases {
        let (code, stderr) = with_closed_stdout(&args);
        assert_eq!(code, Some(0), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(!stderr.contains("Broken pipe"), "{args:?}: {stderr}");
    }
}

#[test]
fn fis_eval_stops_at_a_signal_with_the_rows_done_written() {
    let fis = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/fis/paper_gamma.fis");
    let mut child = stewart()
        .args(["fis", "eval"])
        .arg(&fis)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    writeln!(stdin, "e,e_dot").unwrap();
    for k in 0..100 {
        writeln!(stdin, "{},{}", k as f64 / 100.0, -0.5).unwrap();
    }
    stdin.flush().unwrap();
    // The input stays open (an endless producer); give the rows time to be read, then stop it.
    std::thread::sleep(Duration::from_millis(300));
    // SAFETY: kill(2) on the pid of a child not yet reaped.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let started = Instant::now();
    let mut stdout = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut stdout)
        .unwrap();
    let status = child.wait().unwrap();
    drop(stdin);
    assert!(started.elapsed() < Duration::from_secs(5));
    assert_eq!(status.code(), Some(130));
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines[0], "e,e_dot,gamma");
    assert_eq!(
        lines.len(),
        101,
        "every row read before the signal is written"
    );
}
