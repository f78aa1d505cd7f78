//! Issue 25, "accepted but wrong" and "misleading", end to end on the built binary: each
//! value a run cannot honour is refused when the file is read, naming its key and the bound;
//! each message names the file or key that is at fault.

mod common;

use common::{fails, ok, run, stewart};
use std::path::{Path, PathBuf};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `configs/paper.toml` (absolute `.fis` paths) with `extra` put before `[reference]`.
fn config(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("configs/paper.toml"))
        .unwrap()
        .replace(
            "\"fis/",
            &format!("\"{}/", root().join("configs/fis").display()),
        )
        .replacen("[reference]", &format!("{extra}\n[reference]"), 1);
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The first line of a clean failure of `simulate --config cfg`.
fn simulate_error(dir: &Path, cfg: &Path) -> String {
    let err = fails(run(&[
        "simulate",
        "--config",
        s(cfg),
        "--out",
        s(&dir.join("out")),
        "--duration",
        "0.01",
    ]));
    assert_eq!(err.lines().count(), 1, "{err}");
    err
}

#[test]
fn a_velocity_filter_above_nyquist_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    for hz in ["500.0", "1e300"] {
        let cfg = config(
            tmp.path(),
            "vf.toml",
            &format!("[sensor]\ntype = \"leg_encoders\"\nvelocity_filter_hz = {hz}\n"),
        );
        let err = simulate_error(tmp.path(), &cfg);
        assert!(err.contains("sensor.velocity_filter_hz"), "{err}");
        assert!(err.contains("Nyquist") && err.contains("500 Hz"), "{err}");
    }
}

#[test]
fn time_scales_rk4_cannot_resolve_are_refused_with_the_substeps_that_serve() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        (
            "[plant.actuator]\ntype = \"first_order\"\ntime_constant = 0.0003\n",
            "plant.actuator.time_constant",
            "substeps = 2",
        ),
        (
            "[plant.friction]\nviscous = 500.0\n",
            "plant.friction.viscous",
            "substeps = 5",
        ),
    ];
    for (extra, key, serves) in cases {
        let cfg = config(tmp.path(), "stiff.toml", extra);
        let err = simulate_error(tmp.path(), &cfg);
        assert!(err.contains(key) && err.contains(serves), "{err}");
        assert!(err.contains("3.591e-4 s"), "{err}");
        // With the substeps it names, the run completes.
        let n = serves.trim_start_matches("substeps = ");
        let text = std::fs::read_to_string(&cfg).unwrap().replacen(
            "[simulation]",
            &format!("[simulation]\nsubsteps = {n}"),
            1,
        );
        std::fs::write(&cfg, text).unwrap();
        ok(run(&[
            "simulate",
            "--config",
            s(&cfg),
            "--out",
            s(&tmp.path().join("ok")),
            "--duration",
            "0.05",
        ]));
    }
    // The hardware configs' own values pass.
    let hw = root().join("configs/hardware.toml");
    ok(run(&[
        "simulate",
        "--config",
        s(&hw),
        "--out",
        s(&tmp.path().join("hw")),
        "--duration",
        "0.01",
    ]));
}

#[test]
fn a_seed_beyond_the_toml_range_is_refused_at_the_command_line_and_in_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let exp = root().join("configs/realistic-experiment.toml");
    for seed in ["9223372036854775808", "18446744073709551615"] {
        let err = fails(run(&[
            "experiment",
            "--config",
            s(&exp),
            "--out",
            s(&tmp.path().join("mc")),
            "--seed",
            seed,
        ]));
        assert!(
            err.contains("--seed") && err.contains("9223372036854775807"),
            "{err}"
        );
    }
    let cfg = config(
        tmp.path(),
        "seed.toml",
        "[sensor]\ntype = \"noisy_state\"\nseed = 9223372036854775808\n",
    );
    let err = fails(run(&[
        "simulate",
        "--config",
        s(&cfg),
        "--out",
        s(&tmp.path().join("o")),
    ]));
    assert!(err.contains("signed 64-bit"), "{err}");
}

/// An experiment of `configs/realistic-experiment.toml`'s tables with one `[[montecarlo.vary]]`.
fn montecarlo(dir: &Path, vary: &str, scenario_disturbance: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("configs/realistic-experiment.toml")).unwrap();
    let start = text.find("[[montecarlo.vary]]").unwrap();
    let scenarios =
        format!("[[scenario]]\nname = \"still\"\ndisturbance = {scenario_disturbance}\n\n");
    let controllers = &text[text.find("[[controllers]]").unwrap()..];
    let text = format!(
        "{}[[montecarlo.vary]]\n{vary}\n\n{scenarios}{controllers}",
        &text[..start]
    )
    .replace(
        "\"fis/",
        &format!("\"{}/", root().join("configs/fis").display()),
    );
    let path = dir.join("mc.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_star_key_that_matches_nothing_and_a_bad_choice_are_refused_when_read() {
    let tmp = tempfile::tempdir().unwrap();
    let exp = montecarlo(
        tmp.path(),
        "key = \"disturbance[*].amplitude\"\ndistribution = \"uniform\"\nlow = 0.5\nhigh = 1.5\nrelative = true",
        "[]",
    );
    let err = fails(run(&[
        "experiment",
        "--config",
        s(&exp),
        "--out",
        s(&tmp.path().join("a")),
    ]));
    assert!(
        err.contains("disturbance") && err.contains("matches no element"),
        "{err}"
    );
    let exp = montecarlo(
        tmp.path(),
        "key = \"plant.delay_steps\"\ndistribution = \"choice\"\nvalues = [0, -1]\nrelative = false",
        "[{ component = \"fz\", start = 0.01, end = 0.02, amplitude = 1.0 }]",
    );
    let err = fails(run(&[
        "experiment",
        "--config",
        s(&exp),
        "--out",
        s(&tmp.path().join("b")),
    ]));
    assert!(err.contains("montecarlo.vary[0].values[1]"), "{err}");
    assert!(err.contains("delay_steps"), "{err}");
    assert!(!tmp.path().join("b/montecarlo.csv").exists());
}

/// A log of the identification config's exciting run, `seconds` long, and its config.
fn excite_log(dir: &Path, seconds: &str) -> (PathBuf, PathBuf) {
    let cfg = root().join("configs/identify/excite.toml");
    let out = dir.join("run");
    ok(run(&[
        "simulate",
        "--config",
        s(&cfg),
        "--out",
        s(&out),
        "--duration",
        seconds,
    ]));
    (out.join("trajectory.csv"), out.join("config.toml"))
}

#[test]
fn identify_refuses_a_log_with_a_gap_a_thinned_log_and_a_log_given_twice() {
    let tmp = tempfile::tempdir().unwrap();
    let (log, cfg) = excite_log(tmp.path(), "0.6");
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let gap: String = lines[..201]
        .iter()
        .chain(&lines[401..])
        .map(|l| format!("{l}\n"))
        .collect();
    let gapped = tmp.path().join("gap.csv");
    std::fs::write(&gapped, gap).unwrap();
    let model = tmp.path().join("model.toml");
    let identify = |logs: &[&Path]| {
        let mut args = vec!["identify".to_string()];
        for l in logs {
            args.extend(["--log".to_string(), s(l).to_string()]);
        }
        args.extend(["--config", s(&cfg), "--out", s(&model)].map(String::from));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        run(&args)
    };
    let err = fails(identify(&[&gapped]));
    assert!(err.contains("gap.csv:202"), "{err}");
    assert!(err.contains("about 200 rows missing"), "{err}");
    let thinned = tmp.path().join("thin.csv");
    let thin: String = std::iter::once(lines[0])
        .chain(lines[1..].iter().step_by(10).copied())
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&thinned, thin).unwrap();
    let err = fails(identify(&[&thinned]));
    assert!(err.contains("every = 1"), "{err}");
    let link = tmp.path().join("again.csv");
    std::os::unix::fs::symlink(&log, &link).unwrap();
    let err = fails(identify(&[&log, &link]));
    assert!(err.contains("the same file"), "{err}");
    assert!(!model.exists());
    // The whole log is fine.
    ok(identify(&[&log]));
}

#[test]
fn calibrate_warns_of_a_torn_last_line_and_names_outliers() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = root().join("configs/hardware.toml");
    let data = tmp.path().join("poses.csv");
    ok(run(&[
        "calibration-data",
        "--config",
        s(&cfg),
        "--out",
        s(&data),
        "--noise",
        "1e-6",
    ]));
    let text = std::fs::read_to_string(&data).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    // Line 11 (pose 10): leg 6 off by 1 mm.
    let mut fields: Vec<String> = lines[10].split(',').map(String::from).collect();
    let l6: f64 = fields[11].parse().unwrap();
    fields[11] = format!("{}", l6 + 1e-3);
    lines[10] = fields.join(",");
    let n = lines.len();
    // The last line cut short, with no line end.
    let last = lines[n - 1].clone();
    lines[n - 1] = last[..last.len() - 6].to_string();
    std::fs::write(&data, lines.join("\n")).unwrap();
    let out = stewart()
        .args(["calibrate", "--data", s(&data), "--config", s(&cfg)])
        .args(["--out", s(&tmp.path().join("geometry.toml"))])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains(&format!("poses.csv:{n}: the last line has no line end")),
        "{err}"
    );
    assert!(err.contains("poses.csv:11: leg 6"), "{err}");
    assert!(err.contains("outlier"), "{err}");
}

#[test]
fn messages_name_the_file_and_key_at_fault() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // animate: the missing log, not the config beside it.
    let missing = d.join("nowhere/trajectory.csv");
    let err = fails(run(&[
        "animate",
        "--log",
        s(&missing),
        "--out",
        s(&d.join("a.gif")),
    ]));
    assert!(err.contains("--log") && err.contains(s(&missing)), "{err}");
    assert!(!err.contains("config.toml"), "{err}");
    let err = fails(run(&[
        "animate",
        "--log",
        "/dev/zero",
        "--out",
        s(&d.join("a.gif")),
    ]));
    assert!(
        err.contains("/dev/zero") && err.contains("not a regular file"),
        "{err}"
    );
    assert!(!err.contains("/dev/config.toml"), "{err}");
    // deploy --out a device: not a folder (no "File exists").
    let cfg = config(d, "run.toml", "");
    let err = fails(run(&["deploy", "--config", s(&cfg), "--out", "/dev/full"]));
    assert!(err.contains("/dev/full: not a folder"), "{err}");
    // A key stated once.
    let cfg = config(d, "neg.toml", "[plant.friction]\nviscous = -1.0\n");
    let err = simulate_error(d, &cfg);
    assert_eq!(err.matches("plant.friction.viscous").count(), 1, "{err}");
    // A pose out of range is not a zero-length leg.
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("viscous = -1.0", "viscous = 1.0")
        .replace("initial_pose = [0.0", "initial_pose = [1e300");
    assert!(text.contains("1e300"));
    std::fs::write(&cfg, text).unwrap();
    let o = run(&["simulate", "--config", s(&cfg), "--out", s(&d.join("far"))]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(!err.contains("zero length"), "{err}");
    assert!(err.contains("too far out"), "{err}");
}

#[test]
fn partial_counts_the_rows_the_log_holds() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(tmp.path(), "every.toml", "[log]\nevery = 10\n");
    let out = tmp.path().join("out");
    let mut child = stewart()
        .args([
            "simulate",
            "--config",
            s(&cfg),
            "--out",
            s(&out),
            "--duration",
            "500",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until rows have been flushed, then interrupt.
    let log = out.join("trajectory.csv");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&log).map_or(0, |t| t.lines().count()) < 3 {
        assert!(
            started.elapsed().as_secs() < 30,
            "no rows in {}",
            log.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // SAFETY: kill(2) of the child this test started.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    assert_eq!(child.wait().unwrap().code(), Some(130));
    let rows = std::fs::read_to_string(&log).unwrap().lines().count() - 1;
    let partial = std::fs::read_to_string(out.join("PARTIAL")).unwrap();
    assert!(
        partial.contains(&format!("the log holds the {rows} rows")),
        "{rows} rows: {partial}"
    );
}
