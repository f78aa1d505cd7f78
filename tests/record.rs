//! `stewart record` and `--record` (SPEC §16): the MCAP recording of a run, read back with
//! the `mcap` crate's own reader and checked against the run's `trajectory.csv`, `PARTIAL`
//! and `config.toml`; and the errors.

mod common;

use common::{fails, ok, run, stewart};
use nalgebra::{Matrix3, Vector3};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stewart-record-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `configs/hardware.toml` simulated once, with `--record`: it stops at 2.288 s (its state
/// estimator fails), so the recording has a stop event.
fn hardware_run() -> &'static (PathBuf, PathBuf) {
    static RUN: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = scratch("hardware");
        let out = dir.join("run");
        let rec = dir.join("run.mcap");
        let o = stewart()
            .args(["simulate", "--config", "configs/hardware.toml", "--out"])
            .arg(&out)
            .arg("--record")
            .arg(&rec)
            .output()
            .unwrap();
        // A partial run exits 1, and still records.
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            stdout.contains(&format!("recording: {} (", rec.display())),
            "{stdout}\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        (out, rec)
    })
}

/// The log's columns by name, every row.
fn log_columns(dir: &Path) -> BTreeMap<String, Vec<f64>> {
    let mut reader = csv::Reader::from_path(dir.join("trajectory.csv")).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let mut cols: BTreeMap<String, Vec<f64>> =
        header.iter().map(|h| (h.clone(), Vec::new())).collect();
    for record in reader.records() {
        let record = record.unwrap();
        for (h, v) in header.iter().zip(record.iter()) {
            cols.get_mut(h).unwrap().push(v.parse().unwrap());
        }
    }
    cols
}

/// Each topic's messages: (log time ns, JSON), in file order.
type Topics = BTreeMap<String, Vec<(u64, Value)>>;

/// Every message of the file, by topic, and each topic's schema name.
fn messages(file: &Path) -> (Topics, BTreeMap<String, String>) {
    let bytes = std::fs::read(file).unwrap();
    let mut topics: Topics = BTreeMap::new();
    let mut schemas = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(m.channel.message_encoding, "json");
        schemas.insert(m.channel.topic.clone(), schema.name.clone());
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        topics
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, v));
    }
    (topics, schemas)
}

fn xyz(v: &Value) -> Vector3<f64> {
    Vector3::new(
        v["x"].as_f64().unwrap(),
        v["y"].as_f64().unwrap(),
        v["z"].as_f64().unwrap(),
    )
}

/// The rotation of a unit quaternion message, from its definition.
fn rotation_of(q: &Value) -> Matrix3<f64> {
    let (x, y, z, w) = (
        q["x"].as_f64().unwrap(),
        q["y"].as_f64().unwrap(),
        q["z"].as_f64().unwrap(),
        q["w"].as_f64().unwrap(),
    );
    Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - z * w),
        2.0 * (x * z + y * w),
        2.0 * (x * y + z * w),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - x * w),
        2.0 * (x * z - y * w),
        2.0 * (y * z + x * w),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// R = Rz(ψ)·Ry(θ)·Rx(φ), written out (SPEC §2).
fn zyx(phi: f64, theta: f64, psi: f64) -> Matrix3<f64> {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    let rz = Matrix3::new(cp, -sp, 0.0, sp, cp, 0.0, 0.0, 0.0, 1.0);
    let ry = Matrix3::new(ct, 0.0, st, 0.0, 1.0, 0.0, -st, 0.0, ct);
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cf, -sf, 0.0, sf, cf);
    rz * ry * rx
}

#[test]
fn the_mcap_has_one_pose_per_logged_row_equal_to_the_log() {
    let (dir, rec) = hardware_run();
    let log = log_columns(dir);
    let t = &log["t"];
    let (topics, schemas) = messages(rec);
    assert_eq!(schemas["/platform/pose"], "foxglove.FrameTransform");
    assert_eq!(schemas["/platform/legs"], "foxglove.SceneUpdate");
    assert_eq!(schemas["/events"], "foxglove.Log");
    let poses = &topics["/platform/pose"];
    assert_eq!(poses.len(), t.len(), "one pose per logged row");
    for (k, (time, m)) in poses.iter().enumerate() {
        assert_eq!(*time, (t[k] * 1e9).round() as u64, "row {k}: log time is t");
        let stamp = m["timestamp"]["sec"].as_u64().unwrap() * 1_000_000_000
            + m["timestamp"]["nsec"].as_u64().unwrap();
        assert_eq!(stamp, *time);
        assert_eq!(m["parent_frame_id"], "base");
        assert_eq!(m["child_frame_id"], "platform");
        // The translation is the log's to the last bit (JSON numbers round-trip).
        let p = xyz(&m["translation"]);
        assert_eq!(
            [p.x, p.y, p.z],
            [log["q_x"][k], log["q_y"][k], log["q_z"][k]]
        );
        let r = rotation_of(&m["rotation"]);
        let want = zyx(log["q_phi"][k], log["q_theta"][k], log["q_psi"][k]);
        assert!((r - want).abs().max() < 1e-14, "row {k}: rotation");
    }
    // The reference ghost follows the reference columns.
    let refs = &topics["/reference/pose"];
    assert_eq!(refs.len(), t.len());
    let k = t.len() / 2;
    assert_eq!(
        refs[k].1["translation"]["z"].as_f64().unwrap(),
        log["ref_z"][k]
    );
}

#[test]
fn the_mcap_legs_join_the_anchors_and_are_coloured_by_force() {
    let (dir, rec) = hardware_run();
    let log = log_columns(dir);
    let (topics, _) = messages(rec);
    let legs = &topics["/platform/legs"];
    assert_eq!(legs.len(), log["t"].len());
    let geometry = stewart_config::config::load_geometry(&dir.join("config.toml")).unwrap();
    // The colour scale: the 95th percentile (nearest rank) of |force_i| over legs and rows.
    let mut all: Vec<f64> = (1..=6)
        .flat_map(|i| log[&format!("force_{i}")].iter().map(|f| f.abs()))
        .collect();
    all.sort_by(f64::total_cmp);
    let scale = all[(0.95 * all.len() as f64).ceil() as usize - 1].max(1.0);
    let (summary_bytes, _) = (std::fs::read(rec).unwrap(), ());
    let summary = mcap::Summary::read(&summary_bytes).unwrap().unwrap();
    let run = mcap::read::metadata(&summary_bytes, &summary.metadata_indexes[0]).unwrap();
    assert_eq!(run.name, "stewart.run");
    assert_eq!(run.metadata["force_range_n"].parse::<f64>().unwrap(), scale);
    for k in [0, legs.len() / 3, legs.len() - 1] {
        let entity = &legs[k].1["entities"][0];
        assert_eq!(entity["frame_id"], "base");
        let lines = entity["lines"].as_array().unwrap();
        assert_eq!(lines.len(), 6);
        let p = Vector3::new(log["q_x"][k], log["q_y"][k], log["q_z"][k]);
        let r = zyx(log["q_phi"][k], log["q_theta"][k], log["q_psi"][k]);
        for (i, line) in lines.iter().enumerate() {
            let pts = line["points"].as_array().unwrap();
            let (a, tip) = (xyz(&pts[0]), xyz(&pts[1]));
            assert!((a - geometry.base_anchors()[i]).norm() < 1e-15);
            let want = p + r * geometry.platform_anchors()[i];
            assert!((tip - want).norm() < 1e-12, "row {k} leg {i}");
            // Its length is the logged leg length (a kinematic check of the scene).
            let len = (tip - a).norm();
            assert!((len - log[&format!("leg_{}", i + 1)][k]).abs() < 1e-9);
            // Grey at 0, blending to red (178, 24, 43) in tension and blue (33, 102, 172) in
            // compression at ±scale, clamped beyond.
            let u = (log[&format!("force_{}", i + 1)][k] / scale).clamp(-1.0, 1.0);
            let end = if u < 0.0 {
                [33.0, 102.0, 172.0]
            } else {
                [178.0, 24.0, 43.0]
            };
            let c = &line["color"];
            for (ch, e) in ["r", "g", "b"].iter().zip(end) {
                let want = (190.0 + u.abs() * (e - 190.0)).round() / 255.0;
                assert_eq!(c[*ch].as_f64().unwrap(), want, "row {k} leg {i} {ch}");
            }
        }
    }
    let bodies = &topics["/platform/bodies"];
    assert_eq!(bodies.len(), 1);
    let ids: Vec<&str> = bodies[0].1["entities"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["base", "platform", "reference"]);
}

#[test]
fn the_mcap_signals_are_the_log_columns_with_their_units() {
    let (dir, rec) = hardware_run();
    let log = log_columns(dir);
    let (topics, _) = messages(rec);
    let bytes = std::fs::read(rec).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let schema_of = |topic: &str| -> Value {
        let ch = summary
            .channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap();
        serde_json::from_slice(&ch.schema.as_ref().unwrap().data).unwrap()
    };
    for (topic, column, unit) in [
        ("/signals/pose", "q_x", "m"),
        ("/signals/pose", "q_psi", "rad"),
        ("/signals/error", "e_theta", "rad"),
        ("/signals/sigma", "sigma_z", "m/s"),
        ("/signals/alpha", "alpha_x", "1/s"),
        ("/signals/gamma", "gamma_phi", "1/s"),
        ("/signals/tau", "tau_3", "N"),
        ("/signals/force", "force_6", "N"),
        ("/signals/estimate", "qhat_y", "m"),
        ("/signals/encoders", "lmeas_2", "m"),
        ("/signals/disturbance", "d_mz", "N·m"),
    ] {
        let msgs = &topics[topic];
        assert_eq!(msgs.len(), log["t"].len(), "{topic}");
        for (k, (_, m)) in msgs.iter().enumerate() {
            assert_eq!(
                m[column].as_f64().unwrap(),
                log[column][k],
                "{topic} {column} row {k}"
            );
            assert_eq!(m["t"].as_f64().unwrap(), log["t"][k]);
        }
        let description = schema_of(topic)["properties"][column]["description"]
            .as_str()
            .unwrap()
            .to_string();
        assert!(
            description.ends_with(&format!(", {unit}")),
            "{topic} {column}: {description}"
        );
    }
}

#[test]
fn the_stop_is_an_event_at_its_time_and_the_config_is_attached() {
    let (dir, rec) = hardware_run();
    let log = log_columns(dir);
    let (topics, _) = messages(rec);
    let events = &topics["/events"];
    assert_eq!(events.len(), 1);
    let reason = std::fs::read_to_string(dir.join("PARTIAL")).unwrap();
    let (time, m) = &events[0];
    let last = *log["t"].last().unwrap();
    assert_eq!(*time, (last * 1e9).round() as u64);
    assert_eq!(m["level"], 4, "ERROR");
    assert_eq!(
        m["message"].as_str().unwrap(),
        format!("run stopped: {}", reason.trim_end())
    );
    assert!(
        m["message"]
            .as_str()
            .unwrap()
            .contains("state estimator failed")
    );
    let config = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert_eq!(topics["/config"][0].1["text"].as_str().unwrap(), config);
    let bytes = std::fs::read(rec).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(summary.attachment_indexes.len(), 1);
    let attached = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap();
    assert_eq!(attached.name, "config.toml");
    assert_eq!(attached.data.as_ref(), config.as_bytes());
}

#[test]
fn recording_the_same_run_twice_gives_the_same_bytes() {
    let (dir, rec) = hardware_run();
    let again = scratch("again").join("again.mcap");
    let out = ok(run(&[
        "record",
        "--run",
        dir.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]));
    assert!(out.contains("rows)"), "{out}");
    assert_eq!(std::fs::read(rec).unwrap(), std::fs::read(&again).unwrap());
    // Every n-th row, and the last one.
    let sparse = again.with_file_name("sparse.mcap");
    ok(run(&[
        "record",
        "--run",
        dir.to_str().unwrap(),
        "--out",
        sparse.to_str().unwrap(),
        "--every",
        "100",
    ]));
    let rows = log_columns(dir)["t"].len();
    let (topics, _) = messages(&sparse);
    let poses = &topics["/platform/pose"];
    let want = rows.div_ceil(100) + usize::from((rows - 1) % 100 != 0);
    assert_eq!(poses.len(), want);
    let last_t = *log_columns(dir)["t"].last().unwrap();
    assert_eq!(poses.last().unwrap().0, (last_t * 1e9).round() as u64);
}

#[test]
fn an_experiment_records_each_run_in_its_folder() {
    let dir = scratch("experiment");
    let out = dir.join("out");
    let text = ok(stewart()
        .args([
            "experiment",
            "--config",
            "configs/paper-experiment.toml",
            "--out",
        ])
        .arg(&out)
        .args([
            "--scenario",
            "vertical",
            "--duration",
            "0.2",
            "--record",
            "run.mcap",
        ])
        .output()
        .unwrap());
    assert!(
        text.contains("recordings: 7 (run.mcap in each run's folder)"),
        "{text}"
    );
    for run in std::fs::read_dir(out.join("vertical")).unwrap() {
        let run = run.unwrap().path();
        if !run.is_dir() {
            continue;
        }
        let (topics, _) = messages(&run.join("run.mcap"));
        assert_eq!(
            topics["/platform/pose"].len(),
            log_columns(&run)["t"].len(),
            "{}",
            run.display()
        );
        assert!(
            !topics.contains_key("/events"),
            "a complete run has no stop event"
        );
    }
    // A path is not a name.
    let err = fails(
        stewart()
            .args([
                "experiment",
                "--config",
                "configs/paper-experiment.toml",
                "--out",
            ])
            .arg(dir.join("out2"))
            .args(["--duration", "0.1", "--record", "sub/run.mcap"])
            .output()
            .unwrap(),
    );
    assert!(
        err.contains("--record sub/run.mcap: an experiment records each run into its own folder"),
        "{err}"
    );
}

#[test]
fn bad_recordings_are_clear_errors() {
    let (dir, _) = hardware_run();
    let d = dir.to_str().unwrap();
    let tmp = scratch("errors");
    let err = fails(run(&[
        "record",
        "--run",
        d,
        "--out",
        tmp.join("x.json").to_str().unwrap(),
    ]));
    assert!(
        err.contains("ends in .mcap (MCAP, for Foxglove) or .rrd (Rerun)"),
        "{err}"
    );
    let err = fails(run(&[
        "record",
        "--run",
        tmp.join("none").to_str().unwrap(),
        "--out",
        tmp.join("x.mcap").to_str().unwrap(),
    ]));
    assert!(err.contains("not a run folder"), "{err}");
    let err = fails(run(&[
        "record",
        "--run",
        d,
        "--out",
        tmp.join("no/such/x.mcap").to_str().unwrap(),
    ]));
    assert!(err.contains("does not exist"), "{err}");
    let err = fails(run(&[
        "record",
        "--run",
        d,
        "--out",
        tmp.join("x.mcap").to_str().unwrap(),
        "--every",
        "0",
    ]));
    assert!(err.contains("--every must be at least 1"), "{err}");
    // An output that is an input (through a link) is refused, and the input is intact.
    let link = tmp.join("log.mcap");
    std::os::unix::fs::symlink(dir.join("trajectory.csv"), &link).unwrap();
    let before = std::fs::read(dir.join("trajectory.csv")).unwrap();
    let err = fails(run(&[
        "record",
        "--run",
        d,
        "--out",
        link.to_str().unwrap(),
    ]));
    assert!(err.contains("writing it would replace the input"), "{err}");
    assert_eq!(std::fs::read(dir.join("trajectory.csv")).unwrap(), before);
    // A folder without a log names the log.
    let empty = tmp.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    std::fs::copy(dir.join("config.toml"), empty.join("config.toml")).unwrap();
    let err = fails(run(&[
        "record",
        "--run",
        empty.to_str().unwrap(),
        "--out",
        tmp.join("x.mcap").to_str().unwrap(),
    ]));
    assert!(err.contains("trajectory.csv"), "{err}");
    assert!(!tmp.join("x.mcap").exists() && !tmp.join(".x.mcap.partial").exists());
    // .rrd without a Python that has the package says how to get it.
    let err = fails(
        stewart()
            .args(["record", "--run", d, "--out"])
            .arg(tmp.join("x.rrd"))
            .env("STEWART_PYTHON", "/nonexistent/python3")
            .output()
            .unwrap(),
    );
    assert!(
        err.contains("needs Python with the stewart package and Rerun"),
        "{err}"
    );
    // A Monte Carlo has no run folders to record.
    let err = fails(
        stewart()
            .args([
                "experiment",
                "--config",
                "configs/realistic-experiment.toml",
                "--out",
            ])
            .arg(tmp.join("mc"))
            .args(["--runs", "1", "--record", "run.mcap"])
            .output()
            .unwrap(),
    );
    assert!(
        err.contains("a Monte Carlo's draws keep no run folders"),
        "{err}"
    );
}

#[test]
fn a_lockstep_deploy_records_the_bytes_of_simulate() {
    let dir = scratch("deploy");
    let (sim, dep) = (dir.join("sim/run"), dir.join("dep/run"));
    std::fs::create_dir_all(&sim).unwrap();
    std::fs::create_dir_all(&dep).unwrap();
    let instance = format!("rec{}", std::process::id());
    let cfg = "configs/paper.toml";
    let (a, b) = (dir.join("sim.mcap"), dir.join("dep.mcap"));
    ok(stewart()
        .args(["simulate", "--config", cfg, "--out"])
        .arg(&sim)
        .arg("--record")
        .arg(&a)
        .output()
        .unwrap());
    ok(stewart()
        .args(["deploy", "--config", cfg, "--instance", &instance, "--out"])
        .arg(&dep)
        .arg("--record")
        .arg(&b)
        .output()
        .unwrap());
    assert_eq!(
        std::fs::read(sim.join("trajectory.csv")).unwrap(),
        std::fs::read(dep.join("trajectory.csv")).unwrap()
    );
    // Both folders are named `run`: the same run is the same recording.
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let (topics, _) = messages(&b);
    assert_eq!(topics["/platform/pose"].len(), 10_000, "t = 0 … 9.999 s");
}

#[test]
fn a_realtime_deploy_records_each_commands_latency_and_the_statistics() {
    let dir = scratch("realtime");
    let out = dir.join("run");
    let rec = dir.join("rt.mcap");
    let cfg = dir.join("rt.toml");
    let paper = std::fs::read_to_string("configs/paper.toml").unwrap();
    // The paper's run, made absolute-path and realtime, 0.5 s long.
    let fis = std::fs::canonicalize("configs/fis").unwrap();
    let text = paper
        .replace("duration = 10.0", "duration = 0.5")
        .replace("\"fis/", &format!("\"{}/", fis.display()))
        .replace(
            "mode = \"lockstep\"",
            &format!(
                "mode = \"realtime\"\ninstance = \"rt{}\"",
                std::process::id()
            ),
        );
    assert!(text.contains("mode = \"realtime\""));
    std::fs::write(&cfg, text).unwrap();
    ok(stewart()
        .args(["deploy", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .arg("--record")
        .arg(&rec)
        .output()
        .unwrap());
    let log = log_columns(&out);
    let (topics, _) = messages(&rec);
    let rt = &topics["/signals/realtime"];
    assert_eq!(rt.len(), log["t"].len());
    for (k, (_, m)) in rt.iter().enumerate() {
        for c in ["cmd_seq", "cmd_age", "outage"] {
            assert_eq!(m[c].as_f64().unwrap(), log[c][k], "{c} row {k}");
        }
        let l = log["cmd_latency_us"][k];
        if l.is_nan() {
            assert!(m["cmd_latency_us"].is_null(), "NaN is JSON null");
        } else {
            assert_eq!(m["cmd_latency_us"].as_f64().unwrap(), l);
        }
    }
    let bytes = std::fs::read(&rec).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let latency = summary
        .metadata_indexes
        .iter()
        .map(|i| mcap::read::metadata(&bytes, i).unwrap())
        .find(|m| m.name == "stewart.latency")
        .expect("a realtime run records its latency statistics");
    let stats = std::fs::read_to_string(out.join("latency.csv")).unwrap();
    let max: f64 = stats
        .lines()
        .find_map(|l| l.strip_prefix("latency_max_us,"))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(
        latency.metadata["latency_max_us"].parse::<f64>().unwrap(),
        max
    );
}
