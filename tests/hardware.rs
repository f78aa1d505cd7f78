//! The hardware-like plant of SPEC §9 in the closed loop: transport delay, actuator lag and
//! its start from the holding forces, sensing once per step, the law computed from the
//! controller's estimate with its own model, typed bad-input errors with their key paths,
//! FK divergence as a typed error with a PARTIAL log, and a lockstep deploy identical to
//! `simulate`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use stewart_config::config::RunConfig;
use stewart_sim::RuntimeError;
use stewart_sim::sim::{Run, run_loop};
use stewart_sim::trajectory::Row;

const BIN: &str = env!("CARGO_BIN_EXE_stewart");

/// A fixed-gain run of the paper's platform under the paper's reference, with `plant`
/// lines and extra tables (`[sensor]`, `[plant.actuator]`, ...) added.
fn config(duration: f64, plant: &str, tables: &str) -> String {
    format!(
        r#"
[simulation]
duration = {duration}
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"
{plant}

[reference]
type = "paper"

[[disturbance]]
component = "mx"
start = 0.1
end = 0.3
amplitude = 0.05

[controller]
type = "sliding_mode"

[controller.scheduler]
type = "fixed"

{tables}
"#
    )
}

fn load(text: &str) -> Result<RunConfig, stewart_config::ConfigError> {
    RunConfig::from_toml_str(text, Path::new("."))
}

/// Every row of a run, and its header.
fn run_rows(cfg: &RunConfig) -> (Vec<String>, Vec<Row>) {
    let mut run = Run::build(cfg).unwrap();
    let header = run.plant.columns().header();
    let mut out = Vec::new();
    let outcome = run_loop(&mut run.plant, &mut run.controller, |r| {
        out.push(*r);
        Ok(())
    });
    assert!(outcome.complete(), "{:?}", outcome.error);
    (header, out)
}

/// The log's CSV bytes.
fn log_bytes(cfg: &RunConfig) -> Vec<u8> {
    let mut run = Run::build(cfg).unwrap();
    let columns = run.plant.columns().clone();
    let mut out = columns.header().join(",").into_bytes();
    out.push(b'\n');
    let outcome = run_loop(&mut run.plant, &mut run.controller, |r| {
        columns.write_row(r, &mut out).unwrap();
        Ok(())
    });
    assert!(outcome.complete(), "{:?}", outcome.error);
    out
}

/// The plant's state derivative at the initial state with the row-0 input: for a plant
/// started from its holding forces, the body is at rest (q̈ = 0) and the actuators too (ḟ = 0).
fn derivative_at_start(cfg: &RunConfig, input: &[f64; 6]) -> Vec<f64> {
    let parts = cfg.components().unwrap();
    let plant = parts.plant.plant;
    let n = plant.state_dim();
    let mut x = vec![0.0; n];
    x[..6].copy_from_slice(&cfg.simulation.initial_pose);
    if n == 18 {
        x[12..].copy_from_slice(input);
    }
    let mut dx = vec![0.0; n];
    plant.derivative(0.0, &x, input, &mut dx).unwrap();
    dx
}

#[test]
fn the_delay_shifts_tau_exactly_n_rows_behind_the_clamped_command() {
    let n = 3;
    let cfg = load(&config(
        0.4,
        &format!("delay_steps = {n}\nforce_limit = 12.0"),
        "",
    ))
    .unwrap();
    let (_, rows) = run_rows(&cfg);
    let limit = 12.0;
    let clamp = |v: f64| v.clamp(-limit, limit);
    let mut clamped_somewhere = false;
    for k in n..rows.len() {
        for i in 0..6 {
            assert_eq!(
                rows[k].tau[i],
                clamp(rows[k - n].tau_cmd[i]),
                "row {k} leg {i}"
            );
            clamped_somewhere |= rows[k - n].tau_cmd[i].abs() > limit;
        }
    }
    assert!(clamped_somewhere, "the test should exercise the clamp");
    // The first N rows hold the platform: the same forces, and they keep it at rest.
    for k in 1..n {
        assert_eq!(rows[k].tau, rows[0].tau);
    }
    let dx = derivative_at_start(&cfg, &rows[0].tau);
    let qdd = dx[6..12].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(qdd < 1e-12, "holding forces leave q̈ = {qdd}");
    // Without the delay the same config applies the clamped command at once.
    let now = load(&config(0.05, "force_limit = 12.0", "")).unwrap();
    let (_, direct) = run_rows(&now);
    for r in &direct {
        for i in 0..6 {
            assert_eq!(r.tau[i], clamp(r.tau_cmd[i]));
        }
    }
}

#[test]
fn a_first_order_actuator_starts_at_the_holding_forces_and_tends_to_the_ideal_one() {
    let lag = |t: f64| {
        config(
            0.5,
            "",
            &format!(
                "[plant.actuator]\ntype = \"first_order\"\ntime_constant = {t}\n\n\
                 [simulation.x]\n"
            )
            .replace("[simulation.x]\n", ""),
        )
        .replace("dt = 0.001", "dt = 0.001\nsubsteps = 10")
    };
    let ideal_text = config(0.5, "", "[plant.actuator]\ntype = \"ideal\"\n")
        .replace("dt = 0.001", "dt = 0.001\nsubsteps = 10");
    let (header, ideal) = run_rows(&load(&ideal_text).unwrap());
    assert!(header.contains(&"force_1".to_string()), "force columns");
    // An ideal actuator's force is the clamped command.
    for r in &ideal {
        assert_eq!(r.force, r.tau);
    }
    let mut errors = Vec::new();
    for t in [4e-3, 1e-3, 2.5e-4] {
        let cfg = load(&lag(t)).unwrap();
        let (_, lagged) = run_rows(&cfg);
        // f(0) are the holding forces: the body and the actuators start at rest.
        let dx = derivative_at_start(&cfg, &lagged[0].force);
        let rest = dx[6..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(rest < 1e-9, "T = {t}: the start is not at rest ({rest})");
        let err = ideal
            .iter()
            .zip(&lagged)
            .flat_map(|(a, b)| (0..6).map(move |i| (a.q[i] - b.q[i]).abs()))
            .fold(0.0f64, f64::max);
        errors.push(err);
    }
    assert!(
        errors[0] > 1e-5,
        "a 4 ms lag must change the run: {errors:?}"
    );
    // First order in T: each quartering of T shrinks the difference by about four.
    for w in errors.windows(2) {
        assert!(
            w[1] < w[0] / 2.5,
            "not converging to the ideal actuator: {errors:?}"
        );
    }
}

#[test]
fn the_sensor_reads_once_per_step_and_the_message_carries_only_its_output() {
    let text = config(
        0.01,
        "",
        "[sensor]\ntype = \"noisy_state\"\nq_noise_std = [1e-4, 1e-4, 1e-4, 1e-3, 1e-3, 1e-3]\n\
         qd_noise_std = [1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2]\nseed = 7\n",
    );
    let cfg = load(&text).unwrap();
    let mut run = Run::build(&cfg).unwrap();
    let a = run.plant.observe().unwrap();
    let b = run.plant.observe().unwrap();
    let bits =
        |m: &stewart_sim::messages::StateMsg| [m.q, m.qd, m.legs].map(|b| b.map(f64::to_bits));
    assert_eq!(
        bits(&a),
        bits(&b),
        "two observations of one step are one reading"
    );
    assert!(
        a.legs.iter().all(|l| l.is_nan()),
        "noisy_state gives no legs"
    );
    let cmd = run.controller.compute(&a).unwrap();
    let row = run.plant.row(&cmd).unwrap();
    assert_eq!(
        row.q, cfg.simulation.initial_pose,
        "the log keeps the truth"
    );
    assert_ne!(a.q, row.q, "the controller sees the noisy pose");
    assert_eq!(row.qhat, a.q, "qhat is what the controller used");
    assert_eq!(row.qdhat, a.qd);
    // Encoders: legs only, q and q̇ NaN.
    let enc = load(&config(0.01, "", "[sensor]\ntype = \"leg_encoders\"\n")).unwrap();
    let mut run = Run::build(&enc).unwrap();
    let s = run.plant.observe().unwrap();
    assert!(s.q.iter().chain(&s.qd).all(|v| v.is_nan()));
    assert!(s.legs.iter().all(|v| v.is_finite()));
}

#[test]
fn the_law_uses_the_estimate_and_the_nominal_model_while_the_errors_are_true() {
    let sensor =
        "[sensor]\ntype = \"leg_encoders\"\nresolution = 1e-6\nnoise_std = 0.5e-6\nseed = 3\n";
    let offsets = "leg_offsets = [1e-3, -2e-3, 0.5e-3, 0.0, 3e-3, -1e-3]";
    let text = config(0.3, offsets, sensor);
    let cfg = load(&text).unwrap();
    let (header, rows) = run_rows(&cfg);
    for name in ["qhat_x", "qdhat_psi", "lmeas_1", "lmeas_6"] {
        assert!(header.contains(&name.to_string()), "{name}");
    }
    let alpha = 5.0; // the fixed scheduler's default
    let mut max_est = 0.0f64;
    for r in &rows {
        for i in 0..6 {
            // e, ė are the true errors.
            assert_eq!(r.e[i], r.reference[i] - r.q[i]);
            assert_eq!(r.ed[i], r.reference_d[i] - r.qd[i]);
            // σ is the controller's own, from its estimate.
            let sigma = alpha * (r.reference[i] - r.qhat[i]) + (r.reference_d[i] - r.qdhat[i]);
            let tol = 1e-12 * (1.0 + sigma.abs());
            assert!(
                (r.diagnostics[i] - sigma).abs() <= tol,
                "σ_{i} at t = {}",
                r.t
            );
            // The encoders read the true legs plus the offsets, quantised and noisy.
            let d = [1e-3, -2e-3, 0.5e-3, 0.0, 3e-3, -1e-3][i];
            assert!((r.lmeas[i] - r.legs[i] - d).abs() < 0.5e-6 + 5.0 * 0.5e-6);
            max_est = max_est.max((r.qhat[i] - r.q[i]).abs());
        }
    }
    // The controller's model knows the offsets (they default to the plant's): the estimate
    // is at the quantisation level, far from the offsets' millimetres.
    assert!(max_est > 0.0 && max_est < 1e-4, "estimate error {max_est}");
    // A controller model that believes in no offsets estimates a biased pose.
    let unaware =
        format!("{text}\n[controller.nominal]\nleg_offsets = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n");
    let (_, biased) = run_rows(&load(&unaware).unwrap());
    let bias = (0..3)
        .map(|i| (biased[0].qhat[i] - biased[0].q[i]).abs())
        .fold(0.0f64, f64::max);
    assert!(
        bias > 1e-4,
        "the unknown offsets must bias the estimate ({bias})"
    );
    // The estimator uses the controller's geometry: a base 1 mm larger than the plant's
    // gives another pose for the same readings.
    let wider = format!("{text}\n[controller.nominal]\nbase_radius = 0.201\n");
    let (_, skewed) = run_rows(&load(&wider).unwrap());
    assert_eq!(skewed[0].lmeas, rows[0].lmeas, "the same readings");
    let shift = (0..6)
        .map(|i| (skewed[0].qhat[i] - rows[0].qhat[i]).abs())
        .fold(0.0f64, f64::max);
    assert!(
        shift > 1e-4,
        "the nominal geometry must move the estimate ({shift})"
    );
    // The law uses the nominal model: a different nominal mass changes the command.
    let heavier = format!("{text}\n[controller.nominal]\nmass = 1.5\n");
    let (_, other) = run_rows(&load(&heavier).unwrap());
    assert_ne!(other[0].tau_cmd, rows[0].tau_cmd);
    assert_eq!(
        other[0].qhat, rows[0].qhat,
        "the same readings give the same estimate"
    );
}

#[test]
fn hardware_runs_are_deterministic() {
    let text = config(
        0.2,
        "delay_steps = 1",
        "[sensor]\ntype = \"leg_encoders\"\nnoise_std = 1e-6\nseed = 11\n\n\
         [plant.actuator]\ntype = \"first_order\"\ntime_constant = 0.005\n\n\
         [plant.friction]\nviscous = 2.0\ncoulomb = 0.3\n",
    );
    let cfg = load(&text).unwrap();
    let a = log_bytes(&cfg);
    assert_eq!(a, log_bytes(&load(&text).unwrap()));
    let other_seed = load(&text.replace("seed = 11", "seed = 12")).unwrap();
    assert_ne!(a, log_bytes(&other_seed), "the seed drives the noise");
    // Columns after SPEC §5's: force, then the estimate, then the readings.
    let header = String::from_utf8(a).unwrap();
    let header = header.lines().next().unwrap();
    let tail = header.split_once("d_mz,").unwrap().1;
    assert!(
        tail.starts_with("force_1,") && tail.ends_with(",lmeas_6"),
        "{tail}"
    );
}

#[test]
fn bad_hardware_keys_are_typed_errors_with_their_key_path() {
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "",
            "[plant.actuator]\ntype = \"first_order\"\ntime_constant = 0.0\n",
            "plant.actuator.time_constant",
            "> 0",
        ),
        (
            "",
            "[plant.actuator]\ntype = \"first_order\"\ntime_constant = -1.0\n",
            "plant.actuator.time_constant",
            "> 0",
        ),
        (
            "",
            "[plant.actuator]\ntype = \"second_order\"\n",
            "plant.actuator.type",
            "first_order",
        ),
        (
            "",
            "[plant.actuator]\ntype = \"ideal\"\ntime_constant = 0.005\n",
            "plant.actuator.time_constant",
            "first_order",
        ),
        (
            "",
            "[plant.actuator]\ntype = \"first_order\"\n",
            "plant.actuator.time_constant",
            "missing",
        ),
        (
            "",
            "[plant.actuator]\ntype = \"ideal\"\ntau = 1.0\n",
            "plant.actuator.tau",
            "unknown field",
        ),
        (
            "",
            "[plant.friction]\nviscous = -1.0\n",
            "plant.friction.viscous",
            ">= 0",
        ),
        (
            "",
            "[plant.friction]\ncoulomb = -0.1\n",
            "plant.friction.coulomb",
            ">= 0",
        ),
        (
            "",
            "[plant.friction]\nvelocity_scale = 0.0\n",
            "plant.friction.velocity_scale",
            "> 0",
        ),
        ("delay_steps = -1", "", "plant.delay_steps", "integer"),
        ("delay_steps = 1.5", "", "plant.delay_steps", "integer"),
        (
            "inertia = [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
            "",
            "plant.inertia",
            "positive",
        ),
        (
            "inertia = [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
            "",
            "plant.inertia",
            "symmetric",
        ),
        (
            "com_offset = [0.0, nan, 0.0]",
            "",
            "plant.com_offset[1]",
            "finite",
        ),
        (
            "",
            "[sensor]\ntype = \"leg_encoders\"\nresolution = -1e-6\n",
            "sensor.resolution",
            ">= 0",
        ),
        (
            "",
            "[sensor]\ntype = \"leg_encoders\"\nnoise_std = -1.0\n",
            "sensor.noise_std",
            ">= 0",
        ),
        (
            "",
            "[sensor]\ntype = \"leg_encoders\"\nvelocity_filter_hz = -5.0\n",
            "sensor.velocity_filter_hz",
            ">= 0",
        ),
        (
            "",
            "[sensor]\ntype = \"camera\"\n",
            "sensor.type",
            "\"ideal\", \"noisy_state\", \"leg_encoders\"",
        ),
        (
            "",
            "[sensor]\ntype = \"noisy_state\"\nresolution = 1e-6\n",
            "sensor.resolution",
            "noisy_state",
        ),
        (
            "",
            "[sensor]\ntype = \"noisy_state\"\nq_noise_std = [0.0, 0.0, -1.0, 0.0, 0.0, 0.0]\n",
            "sensor.q_noise_std[2]",
            ">= 0",
        ),
        (
            "",
            "[sensor]\nkind = \"ideal\"\n",
            "sensor.kind",
            "unknown field",
        ),
    ];
    for (plant, tables, path, needle) in cases {
        let e = load(&config(0.1, plant, tables)).expect_err("must be refused");
        assert_eq!(&e.path, path, "{plant} {tables}: {e}");
        assert!(
            e.message.contains(needle),
            "{path}: `{}` lacks `{needle}`",
            e.message
        );
    }
}

/// A scratch folder under cargo's target tmp dir, emptied first.
fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("hardware-{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the binary with `args`, killing it after `limit`; returns (success, stdout + stderr).
fn stewart(args: &[&str], limit: Duration) -> (bool, String) {
    let mut child = Command::new(BIN)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            child.kill().unwrap();
            panic!(
                "`stewart {}` did not finish within {limit:?}",
                args.join(" ")
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

#[test]
fn fk_divergence_is_a_typed_error_that_leaves_a_partial_log() {
    // The encoders read legs 5 cm longer than the controller's model believes: no pose near
    // the start fits them within the estimator's plausibility limit.
    let text = config(
        0.2,
        "leg_offsets = [0.05, 0.05, 0.05, -0.05, -0.05, 0.05]",
        "[sensor]\ntype = \"leg_encoders\"\n\n[controller.nominal]\nleg_offsets = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n",
    );
    let cfg = load(&text).unwrap();
    let mut run = Run::build(&cfg).unwrap();
    let outcome = run_loop(&mut run.plant, &mut run.controller, |_| Ok(()));
    assert!(
        matches!(outcome.error, Some(RuntimeError::Estimator { .. })),
        "{:?}",
        outcome.error
    );
    let dir = scratch("fk");
    let path = dir.join("run.toml");
    std::fs::write(&path, &text).unwrap();
    let out = dir.join("out");
    let (ok, msg) = stewart(
        &[
            "simulate",
            "--config",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        Duration::from_secs(60),
    );
    assert!(!ok, "{msg}");
    assert!(msg.contains("state estimator failed"), "{msg}");
    assert!(out.join("PARTIAL").exists(), "no PARTIAL marker: {msg}");
    let log = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(log.lines().next().unwrap().ends_with("lmeas_6"));
}

#[test]
fn a_lockstep_deploy_of_a_hardware_like_config_writes_the_bytes_of_simulate() {
    let dir = scratch("deploy");
    let instance = format!("t{}-hw", std::process::id());
    let text = config(
        0.5,
        "delay_steps = 2\nmass = 1.25\ncom_offset = [0.0, 0.0, 0.01]",
        &format!(
            "[sensor]\ntype = \"leg_encoders\"\nnoise_std = 0.5e-6\nseed = 5\n\n\
             [plant.actuator]\ntype = \"first_order\"\ntime_constant = 0.005\n\n\
             [plant.friction]\nviscous = 2.0\ncoulomb = 0.3\n\n\
             [controller.nominal]\nmass = 1.1324\ncom_offset = [0.0, 0.0, 0.0]\n\n\
             [runtime]\ninstance = \"{instance}\"\n"
        ),
    );
    let path = dir.join("run.toml");
    std::fs::write(&path, &text).unwrap();
    let p = path.to_str().unwrap();
    let sim = dir.join("sim");
    let dep = dir.join("dep");
    let limit = Duration::from_secs(120);
    let (ok, msg) = stewart(
        &["simulate", "--config", p, "--out", sim.to_str().unwrap()],
        limit,
    );
    assert!(ok, "{msg}");
    let (ok, msg) = stewart(
        &["deploy", "--config", p, "--out", dep.to_str().unwrap()],
        limit,
    );
    assert!(ok, "{msg}");
    let a = std::fs::read(sim.join("trajectory.csv")).unwrap();
    let b = std::fs::read(dep.join("trajectory.csv")).unwrap();
    assert_eq!(a.len(), b.len(), "log sizes differ");
    assert!(a == b, "the lockstep log differs from simulate's");
    assert_eq!(a.iter().filter(|&&c| c == b'\n').count(), 501);
}

#[test]
fn the_bundled_hardware_configs_run() {
    let dir = scratch("bundled");
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let limit = Duration::from_secs(120);
    // The tuned αΓ keeps the platform through the whole run.
    let tuned = configs.join("hardware-tuned.toml");
    let out = dir.join("tuned");
    let (ok, msg) = stewart(
        &[
            "simulate",
            "--config",
            tuned.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        limit,
    );
    assert!(ok, "{msg}");
    let log = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let header = log.lines().next().unwrap();
    for group in ["force_1", "qhat_x", "qdhat_psi", "lmeas_6"] {
        assert!(header.split(',').any(|c| c == group), "{group}");
    }
    assert_eq!(log.lines().count(), 10_001);
    // The paper's αΓ runs until the disturbance drives the platform off (see the README).
    let paper = configs.join("hardware.toml");
    let out = dir.join("paper");
    let (ok, msg) = stewart(
        &[
            "simulate",
            "--config",
            paper.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--duration",
            "2.0",
        ],
        limit,
    );
    assert!(ok, "{msg}");
}

/// `configs/hardware.toml` stops when its estimator fails: the reason states each cause once
/// (the estimator, the legs it was given, why forward kinematics failed) and prints the
/// quantised leg readings and the residual at six significant digits, without float noise.
#[test]
fn the_estimator_failure_states_its_cause_once_with_short_numbers() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = scratch("estimator-message").join("out");
    let (ok, msg) = stewart(
        &[
            "simulate",
            "--config",
            root.join("configs/hardware.toml").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        Duration::from_secs(60),
    );
    assert!(!ok, "{msg}");
    let partial = std::fs::read_to_string(out.join("PARTIAL")).unwrap();
    let expected = "stopped by: state estimator failed at t = 2.289 s: step 2289: the measured \
                    legs [0.246965, 0.375622, 0.225357, 0.228065, 0.341456, 0.298656] m: forward \
                    kinematics did not converge: residual 2.60295e-7 m after 50 iterations";
    assert!(partial.contains(expected), "{partial}");
    for once in ["failed", "forward kinematics", "estimat"] {
        assert_eq!(partial.matches(once).count(), 1, "`{once}` in {partial}");
    }
    // No number of the message has more than six significant digits.
    let longest = partial
        .split(|c: char| !c.is_ascii_digit() && c != '.')
        .map(|n| n.trim_start_matches(['0', '.']).replace('.', "").len())
        .max()
        .unwrap();
    assert!(longest <= 6, "{partial}");
    let reason = expected.trim_start_matches("stopped by: ");
    assert!(msg.contains(reason), "{msg}");
}
