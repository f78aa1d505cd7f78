//! Closed-loop runs from configs: convergence, all-M = fixed, determinism.

use std::path::Path;
use stewart_config::config::RunConfig;
use stewart_experiment::experiment::Experiment;
use stewart_sim::sim::{ControllerSide, PlantSide, run_loop};
use stewart_sim::trajectory::Row;

fn config(duration: f64, disturbance: &str, scheduler: &str) -> RunConfig {
    let text = format!(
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

[controller]
type = "sliding_mode"
reaching_law = {{ type = "linear" }}
scheduler = {scheduler}
"#
    );
    RunConfig::from_toml_str(&text, Path::new(".")).unwrap()
}

fn rows(cfg: &RunConfig) -> Vec<Row> {
    let mut plant = PlantSide::new(cfg).unwrap();
    let mut ctrl = ControllerSide::new(cfg).unwrap();
    let mut out = Vec::new();
    let outcome = run_loop(&mut plant, &mut ctrl, |r| {
        out.push(*r);
        Ok(())
    });
    assert!(outcome.complete(), "{:?}", outcome.error);
    out
}

const FIXED: &str = r#"{ type = "fixed" }"#;

const PAPER_SCHEDULERS: [&str; 4] = [
    FIXED,
    r#"{ type = "fuzzy", gamma_table = "paper" }"#,
    r#"{ type = "fuzzy", alpha_table = "paper" }"#,
    r#"{ type = "fuzzy", alpha_table = "paper", gamma_table = "paper" }"#,
];

/// Largest |e| over all channels for t ≥ 3 s of a 4-s run without disturbance.
fn worst_error_after_3s(scheduler: &str, extra: &str) -> f64 {
    let rows = rows(&config(4.0, "", &format!("{scheduler}\n{extra}")));
    // No applied force exceeds the actuator limit.
    assert!(rows.iter().flat_map(|r| r.tau).all(|f| f.abs() <= 100.0));
    rows.iter()
        .filter(|r| r.t >= 3.0)
        .flat_map(|r| r.e)
        .fold(0.0f64, |m, v| m.max(v.abs()))
}

/// With the zero-order hold compensated, every paper controller is below 1e-4 after 3 s.
#[test]
fn every_paper_controller_converges_without_disturbance() {
    for scheduler in PAPER_SCHEDULERS {
        let worst = worst_error_after_3s(scheduler, "hold_compensation = true");
        assert!(worst < 1e-4, "{scheduler}: |e| = {worst} after 3 s");
    }
}

/// The plain SPEC §3 law (model at the sampled state) converges to a residual set by the
/// 1-ms hold, not to zero: below 1e-3 after 3 s, and ten times smaller at a 0.1-ms period.
#[test]
fn plain_law_residual_is_set_by_the_hold_period() {
    for scheduler in PAPER_SCHEDULERS {
        let worst = worst_error_after_3s(scheduler, "");
        assert!(worst < 1e-3, "{scheduler}: |e| = {worst} after 3 s");
    }
    let coarse = worst_error_after_3s(FIXED, "");
    let text = format!(
        r#"
[simulation]
duration = 4.0
dt = 0.0001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]
[plant]
type = "stewart_platform"
[reference]
type = "paper"
[controller]
type = "sliding_mode"
scheduler = {FIXED}
"#
    );
    let fine = rows(&RunConfig::from_toml_str(&text, Path::new(".")).unwrap())
        .iter()
        .filter(|r| r.t >= 3.0)
        .flat_map(|r| r.e)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let ratio = coarse / fine;
    assert!(
        (7.0..14.0).contains(&ratio),
        "residual ratio 1 ms / 0.1 ms = {ratio}"
    );
}

#[test]
fn all_medium_rules_reproduce_the_fixed_smc_log() {
    let dist = r#"[[disturbance]]
component = "mx"
start = 0.5
end = 1.5
amplitude = 0.05"#;
    let fixed = rows(&config(2.0, dist, FIXED));
    let all_m = rows(&config(
        2.0,
        dist,
        r#"{ type = "fuzzy", alpha_table = "all-m", gamma_table = "all-m" }"#,
    ));
    assert_eq!(fixed.len(), all_m.len());
    for (a, b) in fixed.iter().zip(&all_m) {
        for (x, y) in a.q.iter().zip(&b.q).chain(a.tau_cmd.iter().zip(&b.tau_cmd)) {
            assert!(
                (x - y).abs() <= 1e-12 * (1.0 + x.abs()),
                "t = {}: {x} vs {y}",
                a.t
            );
        }
        // Diagnostics 6..18 are α and Γ of the sliding mode controller.
        for (x, y) in a.diagnostics[6..].iter().zip(&b.diagnostics[6..]) {
            assert!(
                (x - y).abs() <= 1e-12 * x.abs(),
                "gains at t = {}: {x} vs {y}",
                a.t
            );
        }
    }
}

#[test]
fn same_config_gives_the_same_rows_bit_for_bit() {
    let cfg = config(
        1.0,
        "",
        r#"{ type = "fuzzy", alpha_table = "paper", gamma_table = "paper" }"#,
    );
    let a = rows(&cfg);
    let b = rows(&cfg);
    assert!(a == b);
}

#[test]
fn the_disturbance_is_logged_at_the_step_times() {
    let dist = r#"[[disturbance]]
component = "fz"
start = 0.2
end = 0.4
amplitude = 5.0"#;
    let rows = rows(&config(0.6, dist, FIXED));
    for r in &rows {
        let expected = if (0.2..0.4).contains(&r.t) { 5.0 } else { 0.0 };
        assert_eq!(r.disturbance[2], expected, "t = {}", r.t);
        assert_eq!(r.disturbance[0], 0.0);
    }
}

#[test]
fn the_bundled_paper_experiment_has_seven_controllers_and_two_scenarios() {
    let exp = Experiment::paper();
    assert_eq!(exp.scenarios, ["rotational", "vertical"]);
    assert_eq!(
        exp.controllers,
        [
            "SMC",
            "Gamma",
            "alpha",
            "alphaGamma",
            "Gamma-tuned",
            "alpha-tuned",
            "alphaGamma-tuned"
        ]
    );
    assert_eq!(exp.runs.len(), 2 * 7);
    let on_disk = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/paper-experiment.toml"),
    )
    .unwrap();
    assert_eq!(on_disk, stewart_experiment::experiment::PAPER_EXPERIMENT);
}

#[test]
fn the_comparison_experiment_parses() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/comparison.toml");
    let exp = Experiment::load(&path).unwrap();
    assert_eq!(exp.scenarios, ["rotational", "vertical"]);
    assert_eq!(exp.controllers.len(), 5);
}

/// A run that fails at its first step does not take the experiment's tables and the other
/// runs' rows with it.
#[test]
fn a_failing_run_keeps_the_rest_of_the_experiment() {
    let text = r#"
[simulation]
duration = 0.2
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]
[plant]
type = "stewart_platform"
[reference]
type = "paper"
[[scenario]]
name = "calm"
[[controllers]]
name = "good"
[controllers.controller]
type = "sliding_mode"
scheduler = { type = "fixed" }
[[controllers]]
name = "bad"
[controllers.controller]
type = "sliding_mode"
nominal = { mass_scale = 1e308 }
scheduler = { type = "fixed" }
"#;
    let exp = Experiment::from_toml_str(text, Path::new(".")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let report = stewart_experiment::execute::run_experiment(&exp, dir.path(), &|_| {}).unwrap();
    assert_eq!(report.partial.len(), 1, "{:?}", report.partial);
    assert_eq!(report.partial[0].1, "bad");
    assert!(dir.path().join("metrics.md").exists());
    // Both runs keep their rows for figures: the good one all of them, the bad one none.
    assert_eq!(report.runs.len(), 2);
    assert_eq!(report.runs[0].trajectory.rows.len(), 200);
    assert!(report.runs[0].error.is_none());
    assert!(report.runs[1].error.is_some());
    assert!(dir.path().join("calm/bad/PARTIAL").exists());
    let md = std::fs::read_to_string(dir.path().join("metrics.md")).unwrap();
    assert!(md.contains("incomplete"), "{md}");
}
