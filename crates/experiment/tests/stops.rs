//! Runs that meet a limit (SPEC §13): a failing end stop ends the run at the first step a leg
//! is outside its stroke, a spring stop logs its spring law and creates no energy, the
//! safety supervisor holds the last safe pose and stops the run, Monte Carlo reports both,
//! the estimator refuses the mirror assembly in a run, and a controller joining a run seeds
//! its estimate from the first state.

use nalgebra::{Matrix3, Vector3, Vector6};
use std::path::Path;
use stewart_config::config::RunConfig;
use stewart_dynamics::{DynamicsError, StewartPlatform};
use stewart_experiment::execute::montecarlo::run_montecarlo;
use stewart_experiment::execute::run_to_dir;
use stewart_experiment::experiment::Experiment;
use stewart_kinematics::{EstimatorError, EulerTrig, Geometry};
use stewart_sim::RuntimeError;
use stewart_sim::log_reader::TrajectoryReader;
use stewart_sim::messages::StateMsg;
use stewart_sim::sim::{ControllerSide, Run, run_loop};
use stewart_sim::trajectory::Row;

/// A run of the paper's platform whose actuators give (next to) nothing: it falls under
/// `gravity` (rises with a negative one). `extra` goes after `[plant]`'s keys.
fn unpowered(duration: f64, gravity: f64, plant: &str, rest: &str) -> String {
    format!(
        r#"
[simulation]
duration = {duration}
dt = 0.001
substeps = 4
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"
force_limit = 1e-9
gravity = {gravity:?}
{plant}

[reference]
type = "paper"

[controller]
type = "sliding_mode"
scheduler = {{ type = "fixed" }}
{rest}
"#
    )
}

fn config(text: &str) -> RunConfig {
    RunConfig::from_toml_str(text, Path::new(".")).unwrap()
}

/// Every row of a run and how it ended.
fn rows(cfg: &RunConfig) -> (Vec<Row>, Option<RuntimeError>) {
    let Run {
        mut plant,
        mut controller,
        ..
    } = Run::build(cfg).unwrap();
    let mut out = Vec::new();
    let outcome = run_loop(&mut plant, &mut controller, |r| {
        out.push(*r);
        Ok(())
    });
    (out, outcome.error)
}

/// The rows of a log read back through the one reader.
fn read_log(path: &Path) -> Vec<Row> {
    let mut reader = TrajectoryReader::open(path).unwrap();
    let mut out = Vec::new();
    while let Some(row) = reader.next_row().unwrap() {
        out.push(row);
    }
    out
}

/// The first row (and leg, 0-based) of `rows` with a leg outside [min, max].
fn first_outside(rows: &[Row], min: f64, max: f64) -> Option<(usize, usize)> {
    rows.iter().enumerate().find_map(|(k, r)| {
        (0..6)
            .find(|&i| !(min..=max).contains(&r.legs[i]))
            .map(|i| (k, i))
    })
}

/// A failing stop at `min`/`max` ends the run at the first step the same run without a
/// stroke has a leg outside, with that leg's length and time; the log holds the rows before,
/// identical to the free run's.
fn fails_at_the_right_step(gravity: f64, min: f64, max: f64) {
    let free = config(&unpowered(0.4, gravity, "", ""));
    let (free_rows, error) = rows(&free);
    assert!(error.is_none(), "{error:?}");
    let (k, leg) = first_outside(&free_rows, min, max).expect("the free run leaves the stroke");
    assert!(k > 10, "the stroke is left at step {k}, not at once");
    let stroke = format!("[plant.stroke]\nmin = {min:?}\nmax = {max:?}\nstop = \"fail\"\n");
    let stopped = config(&unpowered(0.4, gravity, &stroke, ""));
    let (stopped_rows, error) = rows(&stopped);
    assert_eq!(stopped_rows.len(), k);
    assert_eq!(stopped_rows[..], free_rows[..k]);
    let length = free_rows[k].legs[leg];
    let limit = if length < min { min } else { max };
    let t = k as f64 * 0.001;
    match error {
        Some(RuntimeError::EndStop {
            t: at,
            source:
                DynamicsError::EndStop {
                    leg: l,
                    length: len,
                    limit: lim,
                    t: t2,
                },
        }) => {
            assert_eq!((l, len, lim, at, t2), (leg + 1, length, limit, t, t));
        }
        other => panic!("expected an end stop, got {other:?}"),
    }
    // Through the run folder: the same rows in the log, the reason in PARTIAL.
    let dir = tempfile::tempdir().unwrap();
    let result = run_to_dir(&stopped, dir.path(), &|_| {}).unwrap();
    let reason = result.error.unwrap();
    let expected = format!(
        "end stop: leg {} at {} m, t = {} s",
        leg + 1,
        (length * 1e9).round() / 1e9,
        (t * 1e9).round() / 1e9
    );
    assert_eq!(reason, expected);
    assert_eq!(read_log(&result.log), free_rows[..k]);
    let partial = std::fs::read_to_string(dir.path().join("PARTIAL")).unwrap();
    assert!(
        partial.contains(&format!("{k} of 400 steps; stopped by: {expected}")),
        "{partial}"
    );
}

#[test]
fn a_failing_stop_ends_the_run_at_the_first_step_a_leg_is_outside() {
    // Falling: the legs shorten to min.
    fails_at_the_right_step(9.81, 0.2, 0.45);
    // Rising (gravity upwards): the legs lengthen to max.
    fails_at_the_right_step(-9.81, 0.15, 0.31);
}

/// l̇ = J(q) q̇, the legs' rates, from the kinematics' Jacobian.
fn leg_rates(g: &Geometry, row: &Row) -> Vector6<f64> {
    g.jacobian(&Vector6::from(row.q)).unwrap() * Vector6::from(row.qd)
}

/// The total energy of the falling plate: ½m|ṗ|² + ½ω_Bᵀ I_B ω_B + m g z + the stops' springs
/// ½k(l − min)² below min.
fn energy(row: &Row, k: f64, min: f64) -> f64 {
    let (m, inertia, g) = (1.1324, Vector3::new(0.0025, 0.0025, 0.005), 9.81);
    let trig = EulerTrig::new(&Vector3::new(row.q[3], row.q[4], row.q[5]));
    let omega = trig.omega(&Vector3::new(row.qd[3], row.qd[4], row.qd[5]));
    let omega_b: Vector3<f64> = trig.rotation().transpose() * omega;
    let v = Vector3::new(row.qd[0], row.qd[1], row.qd[2]);
    let springs: f64 = row
        .legs
        .iter()
        .map(|&l| {
            if l < min {
                0.5 * k * (l - min).powi(2)
            } else {
                0.0
            }
        })
        .sum();
    0.5 * m * v.norm_squared()
        + 0.5 * omega_b.dot(&(Matrix3::from_diagonal(&inertia) * omega_b))
        + m * g * row.q[2]
        + springs
}

/// The rows of the falling plate landing on spring stops at 0.2 m, read back from its log.
fn landing(k: f64, c: f64) -> Vec<Row> {
    let stroke = format!(
        "[plant.stroke]\nmin = 0.2\nmax = 0.45\nstop = \"spring\"\nstiffness = {k:?}\ndamping = {c:?}\n"
    );
    // 16 RK4 substeps: the stop's force has a kink at the limit, where RK4 is only second
    // order; the energy error falls from 4e-4 J (4 substeps) below 3e-5 J here.
    let text = unpowered(0.5, 9.81, &stroke, "").replace("substeps = 4", "substeps = 16");
    let cfg = config(&text);
    let dir = tempfile::tempdir().unwrap();
    let result = run_to_dir(&cfg, dir.path(), &|_| {}).unwrap();
    assert_eq!(result.error, None);
    let header = std::fs::read_to_string(&result.log).unwrap();
    let header = header.lines().next().unwrap();
    assert!(
        header.ends_with(",stop_1,stop_2,stop_3,stop_4,stop_5,stop_6"),
        "{header}"
    );
    let rows = read_log(&result.log);
    assert_eq!(
        rows, result.trajectory.rows,
        "the log reads back as it was run"
    );
    rows
}

#[test]
fn a_spring_stop_logs_its_spring_law() {
    let (k, c) = (2e4, 40.0);
    let rows = landing(k, c);
    let g = Geometry::paper();
    let mut touching = 0;
    for row in &rows {
        let rates = leg_rates(&g, row);
        for i in 0..6 {
            let l = row.legs[i];
            let expected = if l < 0.2 {
                -k * (l - 0.2) - c * rates[i]
            } else {
                0.0
            };
            assert!(
                (row.stop[i] - expected).abs() <= 1e-9 * expected.abs().max(1.0),
                "t = {}: stop_{} = {} vs {expected}",
                row.t,
                i + 1,
                row.stop[i]
            );
            touching += usize::from(l < 0.2);
        }
    }
    assert!(
        touching > 100,
        "the plate lands on its stops ({touching} leg-steps)"
    );
    // The stops carry it: it does not fall through.
    let lowest = rows.iter().map(|r| r.q[2]).fold(f64::INFINITY, f64::min);
    let free_fall_z = 0.25 - 0.5 * 9.81 * 0.5f64.powi(2);
    assert!(lowest > free_fall_z + 0.5, "lowest z {lowest}");
}

#[test]
fn a_stop_creates_no_energy() {
    let k = 2e4;
    // Undamped: the energy stays what it was, to the integrator's error.
    let rows = landing(k, 0.0);
    let e0 = energy(&rows[0], k, 0.2);
    let drift = rows
        .iter()
        .map(|r| (energy(r, k, 0.2) - e0).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-5 * e0.abs(), "drift {drift} J of {e0} J");
    // Damped: it never rises (beyond that error) and the landing dissipates.
    let rows = landing(k, 40.0);
    let energies: Vec<f64> = rows.iter().map(|r| energy(r, k, 0.2)).collect();
    for w in energies.windows(2) {
        assert!(
            w[1] <= w[0] + 1e-6 * e0.abs(),
            "{} J after {} J",
            w[1],
            w[0]
        );
    }
    let fall = 1.1324 * 9.81 * 0.05;
    assert!(
        energies[energies.len() - 1] < e0 - 0.2 * fall,
        "{energies:?}"
    );
}

const BOX_MIN: [f64; 6] = [-0.05, -0.05, 0.15, -0.6, -0.6, -0.6];
const BOX_MAX: [f64; 6] = [0.05, 0.05, 0.35, 0.6, 0.6, 0.6];

/// The paper's run of `duration` s with `extra` after `[controller]`.
fn paper_text(duration: f64, extra: &str) -> String {
    format!(
        r#"
[simulation]
duration = {duration}
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"

[reference]
type = "paper"

[controller]
type = "sliding_mode"
scheduler = {{ type = "fixed" }}
{extra}
"#
    )
}

/// The paper's run of `duration` s, with `[controller.safety]` of [`BOX_MIN`], [`BOX_MAX`]
/// if `safety`.
fn paper(duration: f64, safety: bool) -> RunConfig {
    let list = |v: [f64; 6]| {
        let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
        format!("[{}]", items.join(", "))
    };
    let table = if safety {
        format!(
            "[controller.safety]\nworkspace_min = {}\nworkspace_max = {}\n",
            list(BOX_MIN),
            list(BOX_MAX)
        )
    } else {
        String::new()
    };
    config(&paper_text(duration, &table))
}

/// The paper's reference moves x and y by ±0.06 m: the controller drives the platform out of
/// a box of ±0.05 m. At the first step outside, the command is the holding forces of the last
/// safe pose, and the run ends after that step with its reason.
#[test]
fn the_supervisor_holds_the_last_safe_pose_and_stops_the_run() {
    let (free_rows, error) = rows(&paper(1.0, false));
    assert!(error.is_none());
    let k = free_rows
        .iter()
        .position(|r| (0..6).any(|c| !(BOX_MIN[c] <= r.q[c] && r.q[c] <= BOX_MAX[c])))
        .expect("the free run leaves the box");
    let channel = (0..6)
        .find(|&c| !(BOX_MIN[c] <= free_rows[k].q[c] && free_rows[k].q[c] <= BOX_MAX[c]))
        .unwrap();

    let safe = paper(1.0, true);
    let dir = tempfile::tempdir().unwrap();
    let result = run_to_dir(&safe, dir.path(), &|_| {}).unwrap();
    let logged = read_log(&result.log);
    assert_eq!(logged.len(), k + 1);
    assert_eq!(logged[..k], free_rows[..k]);
    let held = &logged[k];
    assert_eq!(held.q, free_rows[k].q);
    // Jᵀτ = G at the last safe pose, solved here from the model's terms.
    let last = Vector6::from(free_rows[k - 1].q);
    let terms = StewartPlatform::paper()
        .terms(&last, &Vector6::zeros())
        .unwrap();
    let hold = terms
        .jacobian
        .transpose()
        .lu()
        .solve(&terms.gravity)
        .unwrap();
    for i in 0..6 {
        assert!(
            (held.tau_cmd[i] - hold[i]).abs() < 1e-12,
            "{:?} vs {hold}",
            held.tau_cmd
        );
        assert_eq!(held.tau[i], held.tau_cmd[i], "within the force limit");
    }
    let value = free_rows[k].q[channel];
    let t = (k as f64 * 0.001 * 1e9).round() / 1e9;
    // The value at six significant digits, trailing zeros dropped, where those still show it
    // outside the box (else in full).
    let decimals = (5 - value.abs().log10().floor() as i32).max(0) as usize;
    let six = format!("{value:.decimals$}");
    let six = six.trim_end_matches('0').trim_end_matches('.').to_string();
    let short: f64 = six.parse().unwrap();
    let shown = if short > BOX_MAX[channel] || short < BOX_MIN[channel] {
        six
    } else {
        value.to_string()
    };
    let expected = format!(
        "safety stop: {} at {shown} m, outside [{:?}, {:?}] m, t = {t} s",
        ["x", "y", "z"][channel],
        BOX_MIN[channel],
        BOX_MAX[channel]
    );
    assert_eq!(result.error.as_deref(), Some(expected.as_str()));
    let partial = std::fs::read_to_string(dir.path().join("PARTIAL")).unwrap();
    assert!(
        partial.ends_with(&format!("stopped by: {expected}\n")) || partial.contains(&expected),
        "{partial}"
    );
}

const STOPPING_EXPERIMENT: &str = r#"
[simulation]
duration = 0.4
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"
mass = 1.1324
force_limit = 1e-9

[plant.stroke]
min = 0.2
max = 0.45

[reference]
type = "paper"

[montecarlo]
runs = 3
seed = 5

[[montecarlo.vary]]
key = "plant.mass"
distribution = "uniform"
low = 0.9
high = 1.1
relative = true

[[scenario]]
name = "falling"

[[controllers]]
name = "free"
[controllers.controller]
type = "sliding_mode"
scheduler = { type = "fixed" }

[[controllers]]
name = "supervised"
[controllers.controller]
type = "sliding_mode"
scheduler = { type = "fixed" }
[controllers.controller.safety]
workspace_min = [-0.1, -0.1, 0.23, -0.5, -0.5, -0.5]
workspace_max = [0.1, 0.1, 0.35, 0.5, 0.5, 0.5]
"#;

/// Monte Carlo counts a draw that hits its end stop or its supervisor under its own status.
#[test]
fn monte_carlo_reports_end_stops_and_safety_stops() {
    let exp = Experiment::from_toml_str(STOPPING_EXPERIMENT, Path::new(".")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let report = run_montecarlo(&exp, dir.path(), &|_| {}).unwrap();
    assert_eq!(report.failures, vec![3, 3]);
    let csv = std::fs::read_to_string(dir.path().join("montecarlo.csv")).unwrap();
    let mut statuses: Vec<(String, String)> = Vec::new();
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let header = reader.headers().unwrap().clone();
    let at = |name: &str| header.iter().position(|h| h == name).unwrap();
    for record in reader.records() {
        let r = record.unwrap();
        statuses.push((r[at("controller")].to_string(), r[at("status")].to_string()));
    }
    assert_eq!(statuses.len(), 6);
    for (controller, status) in statuses {
        let prefix = if controller == "free" {
            "end stop: leg "
        } else {
            "safety stop: z at "
        };
        assert!(status.starts_with(prefix), "{controller}: {status}");
    }
}

/// A controller whose geometry puts the base plane above the platform (base anchors 0.5 m
/// too high, a calibration in another frame): the measured legs close only on the far side
/// of its base plane, and the estimator refuses that mirror assembly at the first step.
#[test]
fn the_estimator_refuses_the_mirror_assembly_in_a_run() {
    let g = Geometry::paper();
    let rows = |a: &[Vector3<f64>; 6], dz: f64| {
        let r: Vec<String> = a
            .iter()
            .map(|v| format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z + dz))
            .collect();
        format!("[{}]", r.join(", "))
    };
    let nominal = format!(
        "[controller.nominal]\nbase_anchors = {}\nplatform_anchors = {}\n[sensor]\ntype = \"leg_encoders\"\nresolution = 0.0\n",
        rows(g.base_anchors(), 0.5),
        rows(g.platform_anchors(), 0.0)
    );
    let cfg = config(&paper_text(0.1, &nominal));
    let (logged, error) = self::rows(&cfg);
    assert!(logged.is_empty());
    match error {
        Some(RuntimeError::Estimator {
            t,
            source: EstimatorError::MirrorAssembly { step, height, .. },
        }) => {
            assert_eq!((t, step), (0.0, 0));
            // The platform is 0.25 m below the wrong base plane.
            assert!((height + 0.25).abs() < 1e-9, "{height}");
        }
        other => panic!("expected the mirror assembly to be refused, got {other:?}"),
    }
}

/// Without stroke limits a platform that falls through its base is estimated as its mirror
/// image above it (the same leg lengths): the failure of the old realistic study. With the
/// kinematics' stroke window the run ends at an end stop well above the base plane.
#[test]
fn the_stroke_window_stops_a_fall_before_the_mirror_image() {
    let encoders = "[sensor]\ntype = \"leg_encoders\"\nresolution = 0.0\n";
    let (free, error) = rows(&config(&unpowered(0.5, 9.81, "", encoders)));
    assert!(error.is_none(), "{error:?}");
    let below = free
        .iter()
        .find(|r| r.q[2] < -0.05)
        .expect("it falls through");
    assert!(
        (below.qhat[2] + below.q[2]).abs() < 1e-8,
        "the mirror image: {} vs {}",
        below.qhat[2],
        below.q[2]
    );
    let window = stewart_kinematics::StrokeWindow::default();
    let stroke = format!(
        "[plant.stroke]\nmin = {:?}\nmax = {:?}\n",
        window.min, window.max
    );
    let (stopped, error) = rows(&config(&unpowered(0.5, 9.81, &stroke, encoders)));
    assert!(
        matches!(error, Some(RuntimeError::EndStop { .. })),
        "{error:?}"
    );
    let last = stopped.last().unwrap();
    assert!(last.q[2] > 0.03, "stopped at z = {}", last.q[2]);
    assert!(stopped.iter().all(|r| (r.qhat[2] - r.q[2]).abs() < 1e-8));
}

/// A controller that joins a run under way (a restarted controller process) seeds its
/// estimate from the first state it receives, farther from the initial pose than the
/// estimator's plausibility limit allows between two samples.
#[test]
fn a_restarted_controller_seeds_its_estimate_from_the_first_state() {
    let text = paper(1.0, false);
    let mut table = text.table().clone();
    table.insert(
        "sensor".into(),
        toml::Value::Table("type = \"leg_encoders\"\nresolution = 0.0".parse().unwrap()),
    );
    let cfg = RunConfig::from_table(table, Path::new(".")).unwrap();
    let g = Geometry::paper();
    let q = Vector6::new(0.12, -0.03, 0.3, 0.2, -0.1, 0.15);
    let state = |seq: u64, q: &Vector6<f64>| StateMsg {
        seq,
        config_hash: cfg.handshake_hash(),
        t: seq as f64 * 0.001,
        q: [f64::NAN; 6],
        qd: [f64::NAN; 6],
        legs: g.leg_lengths(q).unwrap().into(),
    };
    // From the start of the run, the same legs are an implausible jump.
    let mut fresh = ControllerSide::new(&cfg).unwrap();
    let e = fresh.compute(&state(0, &q)).unwrap_err();
    assert!(
        matches!(
            e,
            RuntimeError::Estimator {
                source: EstimatorError::PoseJump { .. },
                ..
            }
        ),
        "{e}"
    );
    // Joining at step 700: the estimate is the state's pose, at rest.
    let mut joined = ControllerSide::new(&cfg).unwrap();
    let cmd = joined.compute(&state(700, &q)).unwrap();
    for c in 0..6 {
        assert!((cmd.qhat[c] - q[c]).abs() < 1e-9, "{:?} vs {q}", cmd.qhat);
        assert_eq!(cmd.qdhat[c], 0.0);
    }
    // The next state is differenced against it.
    let step = Vector6::new(1e-5, 0.0, -2e-5, 0.0, 1e-5, 0.0);
    let cmd = joined.compute(&state(701, &(q + step))).unwrap();
    let a = 1.0 - (-2.0 * std::f64::consts::PI * 200.0 * 0.001f64).exp();
    for c in 0..6 {
        let expected = a * step[c] / 0.001;
        assert!((cmd.qdhat[c] - expected).abs() < 1e-5, "{:?}", cmd.qdhat);
    }
}
