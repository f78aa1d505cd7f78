//! The super-twisting controller in the closed loop: it tracks the paper's reference under
//! the rotational torque pulses, and its integral term learns the disturbance's generalised
//! acceleration M(q)⁻¹Tᵀw_d, computed here from the logged pose and wrench.

use nalgebra::{Matrix3, Vector3, Vector6};
use std::path::Path;
use stewart_config::config::RunConfig;
use stewart_dynamics::StewartPlatform;
use stewart_sim::metrics::RunMetrics;
use stewart_sim::sim::{Run, run_loop};
use stewart_sim::trajectory::{LogColumns, Row};

/// The rotational scenario (SPEC §4): 0.05 N·m about x, y and z from 2 s to 8 s.
const ROTATIONAL: &str = r#"
[[disturbance]]
component = "mx"
start = 2.0
end = 8.0
amplitude = 0.05

[[disturbance]]
component = "my"
start = 2.0
end = 8.0
amplitude = 0.05

[[disturbance]]
component = "mz"
start = 2.0
end = 8.0
amplitude = 0.05
"#;

/// The gains of configs/super-twisting.toml.
const STA: &str = r#"
[controller]
type = "super_twisting"
alpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
k1 = [4.0, 4.0, 4.0, 20.0, 20.0, 20.0]
k2 = [20.0, 20.0, 20.0, 400.0, 400.0, 400.0]
"#;

/// The paper's conventional SMC, α = 5, Γ = 50.
const SMC: &str = r#"
[controller]
type = "sliding_mode"
reaching_law = { type = "linear" }
scheduler = { type = "fixed" }
"#;

fn config_text(duration: f64, disturbance: &str, controller: &str) -> String {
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
{disturbance}
{controller}
"#
    )
}

fn config(duration: f64, disturbance: &str, controller: &str) -> RunConfig {
    RunConfig::from_toml_str(
        &config_text(duration, disturbance, controller),
        Path::new("."),
    )
    .unwrap()
}

/// The rows, the log columns and the metrics of one in-process run.
fn run(cfg: &RunConfig) -> (Vec<Row>, LogColumns, RunMetrics) {
    let Run {
        mut plant,
        mut controller,
        mut metrics,
    } = Run::build(cfg).unwrap();
    let columns = plant.columns().clone();
    let mut rows = Vec::new();
    let outcome = run_loop(&mut plant, &mut controller, |r| {
        metrics.push(r);
        rows.push(*r);
        Ok(())
    });
    assert!(outcome.complete(), "{:?}", outcome.error);
    (rows, columns, metrics.finish())
}

/// RMS of e per channel over the rows with t in [from, to).
fn rms(rows: &[Row], from: f64, to: f64) -> [f64; 6] {
    let window: Vec<&Row> = rows.iter().filter(|r| r.t >= from && r.t < to).collect();
    let mut out = [0.0; 6];
    for (c, o) in out.iter_mut().enumerate() {
        *o = (window.iter().map(|r| r.e[c] * r.e[c]).sum::<f64>() / window.len() as f64).sqrt();
    }
    out
}

/// The rotational rows of M(q)⁻¹Tᵀw_d for the logged pose and wrench, from SPEC §2 written
/// out here: R = Rz(ψ)Ry(θ)Rx(φ), E the frame-A rate map, I_A = R I_B Rᵀ. The rotational
/// block of M is EᵀI_A E and that of Tᵀw_d is Eᵀn, so the result is E⁻¹ I_A⁻¹ n.
fn disturbance_acceleration(row: &Row) -> Vector3<f64> {
    let (phi, theta, psi) = (row.q[3], row.q[4], row.q[5]);
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    let rz = Matrix3::new(cp, -sp, 0.0, sp, cp, 0.0, 0.0, 0.0, 1.0);
    let ry = Matrix3::new(ct, 0.0, st, 0.0, 1.0, 0.0, -st, 0.0, ct);
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cf, -sf, 0.0, sf, cf);
    let r = rz * ry * rx;
    let e = Matrix3::new(cp * ct, -sp, 0.0, sp * ct, cp, 0.0, -st, 0.0, 1.0);
    let inertia_b = Matrix3::from_diagonal(&Vector3::new(0.0025, 0.0025, 0.005));
    let inertia_a = r * inertia_b * r.transpose();
    let n = Vector3::new(row.disturbance[3], row.disturbance[4], row.disturbance[5]);
    let omega_dot = inertia_a.lu().solve(&n).unwrap();
    e.lu().solve(&omega_dot).unwrap()
}

/// The logged w of the rotational channels.
fn w_rot(row: &Row, w: usize) -> Vector3<f64> {
    Vector3::new(
        row.diagnostics[w + 3],
        row.diagnostics[w + 4],
        row.diagnostics[w + 5],
    )
}

/// Largest |mean(w) − mean(M⁻¹Tᵀw_d)| over the rotational channels, rows with t in [from, to).
fn mean_gap(rows: &[Row], w: usize, from: f64, to: f64) -> (Vector3<f64>, Vector3<f64>) {
    let (mut sum_w, mut sum_d, mut n) = (Vector3::zeros(), Vector3::zeros(), 0.0);
    for r in rows.iter().filter(|r| r.t >= from && r.t < to) {
        sum_w += w_rot(r, w);
        sum_d += disturbance_acceleration(r);
        n += 1.0;
    }
    (sum_w / n, sum_d / n)
}

/// After the reaching phase the rotational errors are small, and much smaller than the
/// fixed SMC's on the same scenario; no force reaches the actuator limit.
#[test]
fn tracks_the_rotational_scenario_better_than_the_fixed_smc() {
    let (sta, _, sta_m) = run(&config(10.0, ROTATIONAL, STA));
    let (smc, _, smc_m) = run(&config(10.0, ROTATIONAL, SMC));
    assert!(sta.iter().flat_map(|r| r.tau).all(|f| f.abs() < 100.0));
    // Measured: 2.1e-5, 8.7e-6, 1.5e-5 rad over [3, 8) s (the SMC: 7.3e-2, 8.2e-2, 4.1e-2).
    let sta_pulse = rms(&sta, 3.0, 8.0);
    let smc_pulse = rms(&smc, 3.0, 8.0);
    for c in 3..6 {
        assert!(
            sta_pulse[c] < 1e-4,
            "channel {c}: RMS e = {:e}",
            sta_pulse[c]
        );
        assert!(smc_pulse[c] > 100.0 * sta_pulse[c], "channel {c}");
    }
    // Translation after the start transient (measured ≤ 6.6e-7 m over [2, 10) s).
    let sta_late = rms(&sta, 2.0, 10.0);
    for (c, v) in sta_late.iter().take(3).enumerate() {
        assert!(*v < 5e-6, "channel {c}: RMS e = {v:e}");
    }
    // Whole settled run (t ≥ 1 s), pulse edges included: measured rotational RMS 2.7e-3
    // vs 9.8e-2 and J 0.256 vs 8.83.
    assert!(sta_m.complete && smc_m.complete);
    assert!(
        sta_m.rms_e_rotation_settled < smc_m.rms_e_rotation_settled / 10.0,
        "{} vs {}",
        sta_m.rms_e_rotation_settled,
        smc_m.rms_e_rotation_settled
    );
    assert!(
        sta_m.cost < smc_m.cost / 10.0,
        "J {} vs {}",
        sta_m.cost,
        smc_m.cost
    );
}

/// During the pulse the integral term converges to the disturbance's generalised
/// acceleration M(q)⁻¹Tᵀw_d (here 15–22 rad/s² about x, y and 3–9 rad/s² about z), and
/// stays at zero without a disturbance.
#[test]
fn integral_term_learns_the_disturbance_acceleration() {
    let (rows, columns, _) = run(&config(10.0, ROTATIONAL, STA));
    let w = columns.group("w").unwrap();
    // Over 4–7 s (measured gap ≤ 0.028 rad/s²).
    let (mean_w, mean_d) = mean_gap(&rows, w, 4.0, 7.0);
    assert!(mean_d.min() > 3.0, "{mean_d:?}");
    assert!(
        (mean_w - mean_d).amax() < 0.1,
        "mean w {mean_w:?} vs M⁻¹Tᵀw_d {mean_d:?}"
    );
    // It follows the pose-dependent value: 0.25-s windows (measured gap ≤ 0.12 rad/s²,
    // while the value itself moves by 6 rad/s² over these windows).
    for k in 0..12 {
        let from = 4.0 + 0.25 * k as f64;
        let (mean_w, mean_d) = mean_gap(&rows, w, from, from + 0.25);
        assert!(
            (mean_w - mean_d).amax() < 0.25,
            "t = {from}: w {mean_w:?} vs {mean_d:?}"
        );
    }
    // Before and after the pulse w only chatters around zero.
    for (from, to) in [(1.0, 2.0), (9.0, 10.0)] {
        let (mean_w, mean_d) = mean_gap(&rows, w, from, to);
        assert_eq!(mean_d, Vector3::zeros());
        assert!(mean_w.amax() < 0.05, "[{from}, {to}): {mean_w:?}");
    }
}

/// The independent M⁻¹Tᵀw_d above agrees with the one from the platform's own M(q).
#[test]
fn independent_disturbance_acceleration_matches_the_platform_terms() {
    let platform = StewartPlatform::paper();
    let (rows, _, _) = run(&config(3.0, ROTATIONAL, STA));
    for r in rows.iter().filter(|r| r.t >= 2.0).step_by(97) {
        let q = Vector6::from(r.q);
        let terms = platform.terms(&q, &Vector6::from(r.qd)).unwrap();
        let e = stewart_kinematics::euler_rate_map(&Vector3::new(q[3], q[4], q[5]));
        let n = Vector3::new(r.disturbance[3], r.disturbance[4], r.disturbance[5]);
        let torque = e.transpose() * n;
        let generalised = Vector6::new(0.0, 0.0, 0.0, torque[0], torque[1], torque[2]);
        let qdd = terms.mass.lu().solve(&generalised).unwrap();
        let mine = disturbance_acceleration(r);
        assert!(qdd.fixed_rows::<3>(0).amax() <= 1e-12);
        assert!(
            (qdd.fixed_rows::<3>(3) - mine).amax() <= 1e-9 * mine.amax(),
            "t = {}: {qdd:?} vs {mine:?}",
            r.t
        );
    }
}

/// In the closed loop too, each logged w is the previous one minus dt k₂ sign σ.
#[test]
fn logged_integral_is_the_euler_sum_of_the_logged_sign() {
    let (rows, columns, _) = run(&config(3.0, ROTATIONAL, STA));
    let (s, w) = (columns.group("sigma").unwrap(), columns.group("w").unwrap());
    let k2 = [20.0, 20.0, 20.0, 400.0, 400.0, 400.0];
    assert_eq!(&rows[0].diagnostics[w..w + 6], &[0.0; 6]);
    for pair in rows.windows(2) {
        for (c, k2) in k2.iter().enumerate() {
            let sigma = pair[0].diagnostics[s + c];
            let step = if sigma > 0.0 {
                -0.001 * k2
            } else if sigma < 0.0 {
                0.001 * k2
            } else {
                0.0
            };
            let expected = pair[0].diagnostics[w + c] + step;
            let got = pair[1].diagnostics[w + c];
            assert!(
                (got - expected).abs() <= 1e-12 * (1.0 + expected.abs()),
                "t = {}, channel {c}: {got} vs {expected}",
                pair[1].t
            );
        }
    }
}

/// The log has σ and w between ed_* and tau_cmd_1, and none of the SMC's α and Γ.
#[test]
fn log_header_has_sigma_and_w() {
    let (_, columns, _) = run(&config(0.01, "", STA));
    let header = columns.header();
    let start = header.iter().position(|c| c == "ed_psi").unwrap() + 1;
    let end = header.iter().position(|c| c == "tau_cmd_1").unwrap();
    let expected: Vec<String> = ["sigma", "w"]
        .iter()
        .flat_map(|p| ["x", "y", "z", "phi", "theta", "psi"].map(|c| format!("{p}_{c}")))
        .collect();
    assert_eq!(header[start..end], expected[..]);
    assert!(
        !header
            .iter()
            .any(|c| c.starts_with("alpha_") || c.starts_with("gamma_")),
        "{header:?}"
    );
    assert_eq!(header.len(), columns.len());
}

fn error_of(controller: &str) -> stewart_config::ConfigError {
    RunConfig::from_toml_str(&config_text(1.0, "", controller), Path::new("."))
        .expect_err("config should be refused")
}

/// Bad gains, unknown keys and a missing k2 are refused with the key path.
#[test]
fn bad_keys_are_named() {
    let err = error_of(&STA.replace("k1 = [4.0, 4.0, 4.0,", "k1 = [4.0, 4.0, -1.0,"));
    assert_eq!(err.path, "controller.k1[2]", "{err}");
    assert!(err.message.contains("-1"), "{err}");
    let err = error_of(&STA.replace("400.0, 400.0, 400.0]", "nan, 400.0, 400.0]"));
    assert_eq!(err.path, "controller.k2[3]", "{err}");
    assert!(err.message.contains("NaN"), "{err}");
    let err = error_of(&STA.replace(
        "alpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]",
        "alpha = [5.0, 5.0, 5.0, 5.0, 0.0, 5.0]",
    ));
    assert_eq!(err.path, "controller.alpha[4]", "{err}");
    let err = error_of(&format!(
        "{STA}gamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0]\n"
    ));
    assert_eq!(err.path, "controller.gamma", "{err}");
    assert!(
        err.message.contains("k1") && err.message.contains("k2"),
        "{err}"
    );
    let err = error_of(&STA.replace("k2 = [20.0, 20.0, 20.0, 400.0, 400.0, 400.0]", ""));
    assert_eq!(err.path, "controller", "{err}");
    assert!(err.message.contains("missing field `k2`"), "{err}");
    let err = error_of(&STA.replace("k1 = [4.0, 4.0, 4.0,", "k1 = [4.0, 4.0,"));
    assert_eq!(err.path, "controller.k1", "{err}");
    let err = error_of(&format!("{STA}force_limit = 0.0\n"));
    assert_eq!(err.path, "controller.force_limit", "{err}");
}

/// configs/super-twisting.toml is the run these tests measure: the same rows.
#[test]
fn bundled_config_has_the_tested_gains() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/super-twisting.toml");
    let bundled = RunConfig::load(&path).unwrap();
    let (a, _, _) = run(&bundled);
    let (b, _, _) = run(&config(10.0, ROTATIONAL, STA));
    assert!(a == b);
}
