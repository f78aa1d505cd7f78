//! `stewart calibrate` end to end: data from `stewart calibration-data` (a geometry perturbed
//! by about 1 mm, 1 µm encoder noise) recovers every anchor coordinate and offset within 4
//! standard errors; too few poses, poses of one orientation and bad cells are clear errors;
//! the calibrated geometry is accepted by `[plant]`.

mod common;
use common::{array, fails, ok, run};
use std::path::{Path, PathBuf};
use std::process::Output;

fn config() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/identify/excite.toml")
}

fn generate(dir: &Path, seed: &str, poses: &str) -> (PathBuf, PathBuf) {
    let (data, truth) = (dir.join("poses.csv"), dir.join("truth.toml"));
    ok(run(&[
        "calibration-data",
        "--config",
        config().to_str().unwrap(),
        "--out",
        data.to_str().unwrap(),
        "--truth",
        truth.to_str().unwrap(),
        "--poses",
        poses,
        "--seed",
        seed,
    ]));
    (data, truth)
}

fn calibrate(data: &Path, out: &Path) -> Output {
    run(&[
        "calibrate",
        "--data",
        data.to_str().unwrap(),
        "--config",
        config().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

/// Every anchor coordinate and offset within 4 standard errors of the truth, for three seeds;
/// the residual falls from the perturbation's millimetres to the noise's micrometre.
#[test]
fn calibration_recovers_the_perturbed_geometry() {
    for seed in ["1", "2", "3"] {
        let dir = tempfile::tempdir().unwrap();
        let (data, truth) = generate(dir.path(), seed, "200");
        let out = dir.path().join("geometry.toml");
        let stdout = ok(calibrate(&data, &out));
        assert!(stdout.contains("RMS residual before"), "{stdout}");
        let (cal, truth) = (
            std::fs::read_to_string(&out).unwrap(),
            std::fs::read_to_string(&truth).unwrap(),
        );
        for (key, se_key) in [
            ("base_anchors", "base_anchors_std_error"),
            ("platform_anchors", "platform_anchors_std_error"),
            ("leg_offsets", "leg_offsets_std_error"),
        ] {
            let (est, tru, se) = (array(&cal, key), array(&truth, key), array(&cal, se_key));
            assert_eq!(est.len(), tru.len());
            for k in 0..est.len() {
                assert!(se[k] > 0.0 && se[k] < 1e-4, "{key}[{k}] se {}", se[k]);
                assert!(
                    (est[k] - tru[k]).abs() <= 4.0 * se[k],
                    "seed {seed} {key}[{k}]: {} vs {} (se {})",
                    est[k],
                    tru[k],
                    se[k]
                );
            }
        }
        let (before, after) = (array(&cal, "rms_before")[0], array(&cal, "rms_after")[0]);
        assert!(before > 3e-4 && after < 1.5e-6, "{before} → {after}");
    }
}

/// The calibrated file's `[plant]` keys are accepted by a run config's `[plant]`.
#[test]
fn calibrated_geometry_is_a_plant_table() {
    let dir = tempfile::tempdir().unwrap();
    let (data, _) = generate(dir.path(), "4", "60");
    let out = dir.path().join("geometry.toml");
    ok(calibrate(&data, &out));
    let cal = std::fs::read_to_string(&out).unwrap();
    let plant: String = cal
        .lines()
        .skip_while(|l| *l != "[plant]")
        .skip(1)
        .take_while(|l| !l.starts_with('['))
        .map(|l| format!("{l}\n"))
        .collect();
    let text = std::fs::read_to_string(config())
        .unwrap()
        .replace(
            "type = \"stewart_platform\"\n",
            &format!("type = \"stewart_platform\"\n{plant}"),
        )
        .replace("duration = 20.0", "duration = 0.05");
    let cfg = dir.path().join("calibrated.toml");
    std::fs::write(&cfg, text).unwrap();
    ok(run(&[
        "simulate",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        dir.path().join("run").to_str().unwrap(),
    ]));
    // The run used the calibrated anchors: its logged legs at the first pose are what
    // `stewart ik` gives with the calibrated config, and not what the nominal one gives.
    let log = std::fs::read_to_string(dir.path().join("run/trajectory.csv")).unwrap();
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let pose: Vec<String> = ["q_x", "q_y", "q_z", "q_phi", "q_theta", "q_psi"]
        .iter()
        .map(|c| format!("{:?}", row[col(c)]))
        .collect();
    let legs: Vec<f64> = (1..=6).map(|i| row[col(&format!("leg_{i}"))]).collect();
    let ik = |config: &Path| -> Vec<f64> {
        let out = ok(run(&[
            "ik",
            "--config",
            config.to_str().unwrap(),
            "--pose",
            &pose.join(","),
            "--json",
        ]));
        let start = out.find("\"legs\":[").unwrap() + 8;
        let end = start + out[start..].find(']').unwrap();
        out[start..end]
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect()
    };
    let calibrated = ik(&cfg);
    let nominal = ik(&config());
    for i in 0..6 {
        assert!(
            (legs[i] - calibrated[i]).abs() < 1e-12,
            "leg {i}: {legs:?} vs {calibrated:?}"
        );
    }
    let moved = (0..6)
        .map(|i| (legs[i] - nominal[i]).abs())
        .fold(0.0, f64::max);
    assert!(
        moved > 1e-5,
        "the calibrated legs are the nominal ones ({moved:e})"
    );
}

/// Too few poses, poses of a single orientation, NaN and non-numeric cells and missing columns.
#[test]
fn bad_pose_data_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("geometry.toml");
    let (data, _) = generate(dir.path(), "5", "8");
    let err = fails(calibrate(&data, &out));
    assert!(err.contains("8 poses") && err.contains("at least"), "{err}");
    // One orientation: keep the generated lengths but make every pose the same attitude by
    // regenerating lengths from the paper geometry at varied positions.
    let geometry = stewart_kinematics::Geometry::paper();
    let mut text = String::from("x,y,z,phi,theta,psi,l1,l2,l3,l4,l5,l6\n");
    for k in 0..40 {
        let t = k as f64;
        let q = nalgebra::Vector6::new(
            0.02 * (0.7 * t).sin(),
            0.02 * (1.3 * t).cos(),
            0.25 + 0.02 * (0.4 * t).sin(),
            0.1,
            -0.05,
            0.2,
        );
        let l = geometry.leg_lengths(&q).unwrap();
        let cells: Vec<String> = q.iter().chain(l.iter()).map(|v| format!("{v:?}")).collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    let fixed = dir.path().join("fixed.csv");
    std::fs::write(&fixed, &text).unwrap();
    let err = fails(calibrate(&fixed, &out));
    assert!(err.contains("do not vary the orientation"), "{err}");
    let mut lines: Vec<&str> = text.lines().collect();
    let nan_line = lines[3].replacen("0.1,", "NaN,", 1);
    lines[3] = &nan_line;
    let nan = dir.path().join("nan.csv");
    std::fs::write(&nan, lines.join("\n")).unwrap();
    let err = fails(calibrate(&nan, &out));
    assert!(err.contains("nan.csv:4: column `phi` is NaN"), "{err}");
    let missing = dir.path().join("missing.csv");
    std::fs::write(&missing, "x,y,z,phi,theta,psi,l1\n0,0,0,0,0,0,1\n").unwrap();
    let err = fails(calibrate(&missing, &out));
    assert!(
        err.contains("missing column(s) l2, l3, l4, l5, l6"),
        "{err}"
    );
    assert!(!out.exists());
}

/// A repeated column, a leg length <= 0, an angle outside ±π and a header without rows are
/// errors with the file, the line and the column; nothing is written.
#[test]
fn impossible_pose_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("geometry.toml");
    let (data, _) = generate(dir.path(), "6", "60");
    let text = std::fs::read_to_string(&data).unwrap();
    let write = |name: &str, body: String| {
        let p = dir.path().join(name);
        std::fs::write(&p, body).unwrap();
        p
    };
    let twice: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(k, l)| format!("{l},{}", if k == 0 { "l4" } else { "9.0" }))
        .collect();
    let twice = write("twice.csv", twice.join("\n"));
    let err = fails(calibrate(&twice, &out));
    assert!(
        err.contains("twice.csv:1: column `l4` appears twice"),
        "{err}"
    );
    let cell = |row: usize, col: usize, value: &str| {
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let mut cells: Vec<String> = lines[row].split(',').map(String::from).collect();
        cells[col] = value.into();
        lines[row] = cells.join(",");
        lines.join("\n")
    };
    for (name, row, col, value, needle) in [
        (
            "zero.csv",
            3,
            8,
            "0",
            "zero.csv:4: column `l3` is 0: a leg length must be > 0 m",
        ),
        (
            "negative.csv",
            7,
            11,
            "-0.3",
            "negative.csv:8: column `l6` is -0.3",
        ),
        (
            "inf.csv",
            2,
            6,
            "inf",
            "inf.csv:3: column `l1` is inf, not a finite number",
        ),
        (
            "degrees.csv",
            5,
            5,
            "30",
            "degrees.csv:6: column `psi` is 30: tracker angles in radians within ±π",
        ),
        ("roll.csv", 1, 3, "-3.2", "roll.csv:2: column `phi` is -3.2"),
    ] {
        let err = fails(calibrate(&write(name, cell(row, col, value)), &out));
        assert!(err.contains(needle), "{err}");
    }
    let empty = write("empty.csv", format!("{}\n", text.lines().next().unwrap()));
    let err = fails(calibrate(&empty, &out));
    assert!(err.contains("empty.csv: no data rows"), "{err}");
    assert!(!out.exists());
}

/// `--truth` on the `--out` file (however spelt) is refused before anything is written;
/// `--out` and `--truth` in folders that do not exist yet are created, as `simulate` does.
#[test]
fn calibration_data_paths() {
    let dir = tempfile::tempdir().unwrap();
    let poses = dir.path().join("poses.csv");
    std::fs::write(&poses, "keep me\n").unwrap();
    let spelt = dir.path().join(".").join("poses.csv");
    for truth in [&poses, &spelt] {
        let err = fails(run(&[
            "calibration-data",
            "--config",
            config().to_str().unwrap(),
            "--out",
            poses.to_str().unwrap(),
            "--truth",
            truth.to_str().unwrap(),
        ]));
        assert!(err.contains("is the --out file"), "{err}");
        assert_eq!(std::fs::read_to_string(&poses).unwrap(), "keep me\n");
    }
    let fresh = dir.path().join("fresh.csv");
    let err = fails(run(&[
        "calibration-data",
        "--config",
        config().to_str().unwrap(),
        "--out",
        fresh.to_str().unwrap(),
        "--truth",
        fresh.to_str().unwrap(),
    ]));
    assert!(err.contains("is the --out file"), "{err}");
    assert!(!fresh.exists());
    let (data, truth) = (
        dir.path().join("new/a/poses.csv"),
        dir.path().join("new/b/truth.toml"),
    );
    ok(run(&[
        "calibration-data",
        "--config",
        config().to_str().unwrap(),
        "--out",
        data.to_str().unwrap(),
        "--truth",
        truth.to_str().unwrap(),
        "--poses",
        "60",
    ]));
    assert!(truth.exists());
    let out = dir.path().join("new/c/geometry.toml");
    ok(calibrate(&data, &out));
    assert!(out.exists());
}

/// A pose file past the 64 MiB of config files is read (pose files may reach 1 GiB): poses
/// padded with blank lines to 70 MiB calibrate as the bare file does.
#[test]
fn a_pose_file_past_64_mib_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let (data, _) = generate(dir.path(), "7", "60");
    let text = std::fs::read_to_string(&data).unwrap();
    let (head, rows) = text.split_once('\n').unwrap();
    let blank = format!("{}\n", " ".repeat((1 << 20) - 1));
    let big = dir.path().join("big.csv");
    std::fs::write(&big, format!("{head}\n{}{rows}", blank.repeat(70))).unwrap();
    assert!(std::fs::metadata(&big).unwrap().len() > 64 << 20);
    let (a, b) = (dir.path().join("a.toml"), dir.path().join("b.toml"));
    ok(calibrate(&data, &a));
    ok(calibrate(&big, &b));
    let (a, b) = (
        std::fs::read_to_string(&a).unwrap(),
        std::fs::read_to_string(&b).unwrap(),
    );
    assert_eq!(array(&a, "base_anchors"), array(&b, "base_anchors"));
}
