//! `stewart identify` end to end: simulate an excitation, identify the payload body from the
//! log, and check the estimates against the config's true body (computed independently here
//! through the parallel-axis theorem); unidentifiable excitations and bad input.

mod common;
use common::{array, excite_parameters, fails, ok, run, stewart};
use std::path::{Path, PathBuf};
use std::process::Output;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn excite() -> PathBuf {
    root().join("configs/identify/excite.toml")
}

fn simulate(config: &Path, out: &Path, duration: &str) -> PathBuf {
    ok(run(&[
        "simulate",
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--duration",
        duration,
    ]));
    out.join("trajectory.csv")
}

fn identify(log: &Path, config: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "identify",
        "--log",
        log.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

/// Noise-free data recovers all 10 parameters to 1e-6 relative, the `[nominal]` body to the
/// config's, and the run is deterministic (same log, same model bytes).
#[test]
fn noise_free_excitation_recovers_the_body() {
    let dir = tempfile::tempdir().unwrap();
    let log = simulate(&excite(), &dir.path().join("excite"), "8");
    let model = dir.path().join("model.toml");
    let stdout = ok(identify(&log, &excite(), &model, &[]));
    assert!(stdout.contains("condition number"), "{stdout}");
    let text = std::fs::read_to_string(&model).unwrap();
    let estimate = array(&text, "estimate");
    let se = array(&text, "std_error");
    for (k, (e, t)) in estimate.iter().zip(excite_parameters()).enumerate() {
        assert!((e - t).abs() <= 1e-6 * t.abs(), "parameter {k}: {e} vs {t}");
        assert!(
            se[k] > 0.0 && se[k] < 1e-6 * t.abs().max(1e-3),
            "se {k}: {}",
            se[k]
        );
    }
    assert!((array(&text, "mass")[0] - 1.8).abs() < 1e-9);
    let com = array(&text, "com_offset");
    for (a, b) in com.iter().zip([0.008, -0.005, 0.025]) {
        assert!((a - b).abs() < 1e-9, "{com:?}");
    }
    let inertia = array(&text, "inertia");
    let expected = [
        0.0062, 0.0003, -0.0002, 0.0003, 0.0071, 0.0004, -0.0002, 0.0004, 0.0093,
    ];
    for (a, b) in inertia.iter().zip(expected) {
        assert!((a - b).abs() < 1e-9, "{inertia:?}");
    }
    assert!(array(&text, "relative_residual")[0] < 1e-9);
    // Weighted least squares agrees on exact data; a second run writes the same bytes.
    let weighted = dir.path().join("weighted.toml");
    ok(identify(&log, &excite(), &weighted, &["--weighted"]));
    let w = array(&std::fs::read_to_string(&weighted).unwrap(), "estimate");
    for (a, b) in w.iter().zip(&estimate) {
        assert!((a - b).abs() <= 1e-7 * b.abs(), "{a} vs {b}");
    }
    // A validation run not used for fitting (the paper's reference on the same platform).
    let other = simulate(
        &root().join("configs/identify/loop-true.toml"),
        &dir.path().join("validation"),
        "2",
    );
    let checked = dir.path().join("checked.toml");
    let stdout = ok(identify(
        &log,
        &excite(),
        &checked,
        &["--validate", other.to_str().unwrap()],
    ));
    let line = stdout
        .lines()
        .find(|l| l.starts_with("validation relative residual"))
        .unwrap_or_else(|| panic!("{stdout}"));
    let residual: f64 = line.rsplit(' ').next().unwrap().parse().unwrap();
    assert!(residual < 1e-9, "{line}");
    let again = dir.path().join("again.toml");
    ok(identify(&log, &excite(), &again, &[]));
    assert_eq!(
        std::fs::read(&again).unwrap(),
        std::fs::read(&model).unwrap()
    );
    // One thread builds the same equations in the same order: the same bytes.
    let single = dir.path().join("single.toml");
    ok(stewart()
        .env("RAYON_NUM_THREADS", "1")
        .args(["identify", "--log", log.to_str().unwrap(), "--config"])
        .arg(excite())
        .arg("--out")
        .arg(&single)
        .output()
        .unwrap());
    assert_eq!(
        std::fs::read(&single).unwrap(),
        std::fs::read(&model).unwrap()
    );
}

/// The body of inertial parameters π = [m, h = m c, I_P (xx, xy, xz, yy, yz, zz)], computed
/// here: m, c = h / m and I_c = I_P − m(|c|² 1 − c cᵀ) (the parallel-axis theorem).
fn body_of(pi: &[f64]) -> (f64, [f64; 3], nalgebra::Matrix3<f64>) {
    let m = pi[0];
    let c = nalgebra::Vector3::new(pi[1] / m, pi[2] / m, pi[3] / m);
    let ip = nalgebra::Matrix3::new(
        pi[4], pi[5], pi[6], pi[5], pi[7], pi[8], pi[6], pi[8], pi[9],
    );
    let ic = ip - m * (c.norm_squared() * nalgebra::Matrix3::identity() - c * c.transpose());
    (m, [c.x, c.y, c.z], ic)
}

/// On a log simulated from the repository's `configs/identify/excite.toml` (20 s, the true
/// state) the least-squares estimate is a body (checked here: m > 0, I_c positive definite,
/// its principal moments within the triangle inequality), so the physically constrained
/// estimate is it: the two agree to 1e-9, `projected = false`, and `[nominal]` is the body of
/// the unconstrained estimate. The committed `configs/identify/model.toml` is this log's.
#[test]
fn on_excite_toml_the_constrained_and_unconstrained_estimates_agree() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("excite");
    ok(run(&[
        "simulate",
        "--config",
        excite().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    let model = dir.path().join("model.toml");
    ok(identify(
        &out.join("trajectory.csv"),
        &excite(),
        &model,
        &[],
    ));
    let text = std::fs::read_to_string(&model).unwrap();
    let (head, unconstrained) = text.split_once("[report.unconstrained]").unwrap();
    assert!(head.contains("\nprojected = false\n"), "{text}");
    let (physical, least_squares) = (array(head, "estimate"), array(unconstrained, "estimate"));
    assert_eq!(physical.len(), 10);
    let (m, c, ic) = body_of(&least_squares);
    let moments = ic.symmetric_eigen().eigenvalues;
    assert!(m > 0.0 && moments.min() > 0.0, "{m} {moments}");
    for k in 0..3 {
        let others = moments.sum() - moments[k];
        assert!(moments[k] < others, "{moments}: no body");
    }
    for (k, (a, b)) in physical.iter().zip(&least_squares).enumerate() {
        assert!((a - b).abs() <= 1e-9 * b.abs(), "parameter {k}: {a} vs {b}");
    }
    let committed = std::fs::read_to_string(root().join("configs/identify/model.toml")).unwrap();
    for nominal in [&text, &committed] {
        assert!((array(nominal, "mass")[0] - m).abs() <= 1e-9 * m);
        for (a, b) in array(nominal, "com_offset").iter().zip(c) {
            assert!((a - b).abs() <= 1e-9 * b.abs(), "com {a} vs {b}");
        }
        let inertia = array(nominal, "inertia");
        assert_eq!(inertia.len(), 9);
        for (k, a) in inertia.iter().enumerate() {
            let b = ic[(k / 3, k % 3)];
            assert!((a - b).abs() <= 1e-9 * ic.norm(), "I_c[{k}] {a} vs {b}");
        }
    }
}

/// An excitation that only turns about z cannot separate the roll/pitch inertia entries: the
/// command fails, names them, and writes no model. (The controller keeps the plant's own model
/// here, so roll and pitch stay within about 4e-5 rad of zero.)
#[test]
fn an_excitation_without_roll_and_pitch_names_the_unidentifiable_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let full = std::fs::read_to_string(excite()).unwrap();
    let text = full[..full.find("[controller.nominal]").unwrap()].replace(
        "amplitude = [0.03, 0.03, 0.02, 0.25, 0.25, 0.3]",
        "amplitude = [0.03, 0.03, 0.02, 0.0, 0.0, 0.3]",
    );
    assert!(text.contains("0.0, 0.0, 0.3]"));
    let config = dir.path().join("yaw-only.toml");
    std::fs::write(&config, text).unwrap();
    let log = simulate(&config, &dir.path().join("run"), "4");
    let model = dir.path().join("model.toml");
    let err = fails(identify(&log, &config, &model, &[]));
    assert!(err.contains("cannot identify"), "{err}");
    for name in ["Ixx_P", "Ixy_P", "Iyy_P"] {
        assert!(err.contains(name), "{name} missing from: {err}");
    }
    assert!(!err.contains("Izz_P,") && !err.contains("m*cz,"), "{err}");
    assert!(!model.exists());
}

/// A log written by another geometry, a log without forces, NaN cells, missing columns and
/// too short a log are errors that name the file (and line), never a panic.
#[test]
fn bad_logs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let log = simulate(&excite(), &dir.path().join("run"), "0.2");
    let model = dir.path().join("model.toml");
    let text = std::fs::read_to_string(&log).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let write = |name: &str, body: String| {
        let p = dir.path().join(name);
        std::fs::write(&p, body).unwrap();
        p
    };
    // Another geometry: the logged legs disagree with the config's.
    let other = dir.path().join("other.toml");
    std::fs::write(
        &other,
        std::fs::read_to_string(excite()).unwrap().replace(
            "type = \"stewart_platform\"",
            "type = \"stewart_platform\"\nbase_radius = 0.21",
        ),
    )
    .unwrap();
    let err = fails(identify(&log, &other, &model, &[]));
    assert!(err.contains("does not describe the platform"), "{err}");
    assert!(err.contains(":2:"), "{err}");
    // NaN in a row: file and line.
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[5].split(',').map(String::from).collect();
    cells[col("tau_3")] = "NaN".into();
    lines[5] = cells.join(",");
    let nan = write("nan.csv", lines.join("\n"));
    let err = fails(identify(&nan, &excite(), &model, &[]));
    assert!(err.contains("nan.csv:6: column `tau_3` is NaN"), "{err}");
    // Non-numeric cell.
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[3].split(',').map(String::from).collect();
    cells[col("qd_z")] = "fast".into();
    lines[3] = cells.join(",");
    let word = write("word.csv", lines.join("\n"));
    let err = fails(identify(&word, &excite(), &model, &[]));
    assert!(
        err.contains("word.csv:4: column `qd_z`: `fast` is not a number"),
        "{err}"
    );
    // No forces: drop tau_i.
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !header[i].starts_with("tau_") || header[i].starts_with("tau_cmd"))
        .collect();
    let project = |line: &str| {
        let cells: Vec<&str> = line.split(',').collect();
        keep.iter().map(|&i| cells[i]).collect::<Vec<_>>().join(",")
    };
    let no_forces = write(
        "no-forces.csv",
        text.lines().map(project).collect::<Vec<_>>().join("\n"),
    );
    let err = fails(identify(&no_forces, &excite(), &model, &[]));
    assert!(
        err.contains("no-forces.csv") && err.contains("tau_1"),
        "{err}"
    );
    assert!(err.contains("no leg forces"), "{err}");
    // --estimated on a log without estimates names the columns.
    let err = fails(identify(&log, &excite(), &model, &["--estimated"]));
    assert!(
        err.contains("qhat_x") && err.contains("--estimated"),
        "{err}"
    );
    // Fewer rows than parameters.
    let short = write(
        "short.csv",
        text.lines().take(2).collect::<Vec<_>>().join("\n"),
    );
    let err = fails(identify(&short, &excite(), &model, &[]));
    assert!(
        err.contains("parameters") && err.contains("more rows"),
        "{err}"
    );
    assert!(!model.exists());
}

/// A header that repeats a column name, a log with a header and no rows (alone, beside a good
/// log, or held out for validation) are errors naming the file; no model is written.
#[test]
fn duplicate_columns_and_empty_logs_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let log = simulate(&excite(), &dir.path().join("run"), "0.2");
    let model = dir.path().join("model.toml");
    let text = std::fs::read_to_string(&log).unwrap();
    let write = |name: &str, body: String| {
        let p = dir.path().join(name);
        std::fs::write(&p, body).unwrap();
        p
    };
    let twice: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(k, l)| format!("{l},{}", if k == 0 { "tau_2" } else { "123.0" }))
        .collect();
    let twice = write("twice.csv", twice.join("\n"));
    let err = fails(identify(&twice, &excite(), &model, &[]));
    assert!(
        err.contains("twice.csv:1: column `tau_2` appears twice"),
        "{err}"
    );
    let empty = write("empty.csv", format!("{}\n", text.lines().next().unwrap()));
    let err = fails(identify(&empty, &excite(), &model, &[]));
    assert!(err.contains("empty.csv: no data rows"), "{err}");
    let err = fails(identify(
        &log,
        &excite(),
        &model,
        &["--log", empty.to_str().unwrap()],
    ));
    assert!(err.contains("empty.csv: no data rows"), "{err}");
    let err = fails(identify(
        &log,
        &excite(),
        &model,
        &["--validate", empty.to_str().unwrap()],
    ));
    assert!(err.contains("empty.csv: no data rows"), "{err}");
    assert!(!model.exists());
}

/// A log past the 64 MiB of config files is read (logs may reach 1 GiB): a 0.5-s log padded
/// with blank lines to 70 MiB identifies as the bare log does.
#[test]
fn a_log_past_64_mib_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let log = simulate(&excite(), &dir.path().join("run"), "0.5");
    let text = std::fs::read_to_string(&log).unwrap();
    let (head, rows) = text.split_once('\n').unwrap();
    let blank = format!("{}\n", " ".repeat((1 << 20) - 1));
    let big = dir.path().join("big.csv");
    std::fs::write(&big, format!("{head}\n{}{rows}", blank.repeat(70))).unwrap();
    assert!(std::fs::metadata(&big).unwrap().len() > 64 << 20);
    let (a, b) = (dir.path().join("a.toml"), dir.path().join("b.toml"));
    ok(identify(&log, &excite(), &a, &[]));
    ok(identify(&big, &excite(), &b, &[]));
    assert_eq!(
        array(&std::fs::read_to_string(&a).unwrap(), "estimate"),
        array(&std::fs::read_to_string(&b).unwrap(), "estimate")
    );
}

/// A multisine with bad keys names the key path.
#[test]
fn multisine_errors_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    for (from, to, key) in [
        (
            "frequencies = [0.1, 0.23, 0.37, 0.53, 0.71, 0.97, 1.3, 1.7]",
            "frequencies = []",
            "reference.frequencies",
        ),
        (
            "frequencies = [0.1, 0.23, 0.37, 0.53, 0.71, 0.97, 1.3, 1.7]",
            "frequencies = [0.1, 1e300]",
            "reference.frequencies[1]: must be a frequency in (0, 10000] Hz",
        ),
        (
            "center = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]",
            "center = [0.0, 0.25]",
            "reference.center",
        ),
        (
            "amplitude = [0.03, 0.03, 0.02, 0.25, 0.25, 0.3]",
            "amplitude = [0.03, 0.03, 0.02, -0.25, 0.25, 0.3]",
            "reference.amplitude[3]",
        ),
    ] {
        let text = std::fs::read_to_string(excite()).unwrap().replace(from, to);
        let config = dir.path().join("bad.toml");
        std::fs::write(&config, text).unwrap();
        let err = fails(run(&[
            "simulate",
            "--config",
            config.to_str().unwrap(),
            "--out",
            dir.path().join("o").to_str().unwrap(),
        ]));
        assert!(err.contains(key), "{key}: {err}");
    }
}
