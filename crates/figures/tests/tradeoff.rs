//! `montecarlo_tradeoff.png` (SPEC §10 figures): it is written for every scenario, the same
//! bytes for the same report, and the medians and p5/p95 it plots are those of the J and
//! chatter columns of `montecarlo.csv`, computed here independently.

use std::collections::BTreeMap;
use std::path::Path;

use stewart_experiment::execute::montecarlo::run_montecarlo;
use stewart_experiment::experiment::Experiment;
use stewart_figures::montecarlo::{plot_montecarlo, tradeoff_families, tradeoff_points};

/// Two scenarios of 0.4 s, a fixed-gain SMC family of three, one fuzzy controller, 7 draws.
const EXPERIMENT: &str = r#"
[simulation]
duration = 0.4
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"
base_radius = 0.20
platform_radius = 0.10
base_joint_spacing_deg = 20.0
platform_joint_spacing_deg = 100.0
mass = 1.1324
inertia = [0.003, 0.003, 0.005]
gravity = 9.81
force_limit = 100.0

[reference]
type = "paper"

[montecarlo]
runs = 7
seed = 3
[[montecarlo.vary]]
key = "plant.mass"
distribution = "uniform"
low = 0.8
high = 1.2
relative = true
[[montecarlo.vary]]
key = "disturbance[*].amplitude"
distribution = "uniform"
low = 0.5
high = 1.5
relative = true

[[scenario]]
name = "rotational"
disturbance = [{ component = "mx", start = 0.1, end = 0.3, amplitude = 0.05 }]

[[scenario]]
name = "vertical"
disturbance = [{ component = "fz", start = 0.1, end = 0.3, amplitude = 5.0 }]

[[controllers]]
name = "SMC-9-90"
[controllers.controller]
type = "sliding_mode"
scheduler = { type = "fixed", alpha = [9.0, 9.0, 9.0, 9.0, 9.0, 9.0], gamma = [90.0, 90.0, 90.0, 90.0, 90.0, 90.0] }

[[controllers]]
name = "alphaGamma"
[controllers.controller]
type = "sliding_mode"
scheduler = { type = "fuzzy", alpha_table = "paper", gamma_table = "paper" }

[[controllers]]
name = "SMC-3-30"
[controllers.controller]
type = "sliding_mode"
scheduler = { type = "fixed", alpha = [3.0, 3.0, 3.0, 3.0, 3.0, 3.0], gamma = [30.0, 30.0, 30.0, 30.0, 30.0, 30.0] }

[[controllers]]
name = "SMC-5-50"
[controllers.controller]
type = "sliding_mode"
scheduler = { type = "fixed", alpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0], gamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0] }
"#;

/// The p-quantile of `v` by linear interpolation between order statistics, written out.
fn interpolated(v: &[f64], p: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let h = p * (s.len() as f64 - 1.0);
    let below = h.floor() as usize;
    if below + 1 >= s.len() {
        return s[s.len() - 1];
    }
    let frac = h - below as f64;
    (1.0 - frac) * s[below] + frac * s[below + 1]
}

/// (scenario, controller) → (J, chatter) of every `ok` row of montecarlo.csv.
fn csv_columns(path: &Path) -> BTreeMap<(String, String), (Vec<f64>, Vec<f64>)> {
    let mut reader = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (scenario, controller, j, chatter, status) = (
        col("scenario"),
        col("controller"),
        col("cost"),
        col("chattering_total"),
        col("status"),
    );
    let mut out: BTreeMap<(String, String), (Vec<f64>, Vec<f64>)> = BTreeMap::new();
    for record in reader.records() {
        let r = record.unwrap();
        if &r[status] != "ok" {
            continue;
        }
        let e = out
            .entry((r[scenario].to_string(), r[controller].to_string()))
            .or_default();
        e.0.push(r[j].parse().unwrap());
        e.1.push(r[chatter].parse().unwrap());
    }
    out
}

#[test]
fn the_tradeoff_figure_plots_the_quantiles_of_montecarlo_csv() {
    let dir = tempfile::tempdir().unwrap();
    let exp = Experiment::from_toml_str(EXPERIMENT, dir.path()).unwrap();
    let out = dir.path().join("mc");
    let report = run_montecarlo(&exp, &out, &|_| {}).unwrap();
    let written = plot_montecarlo(&out, &report).unwrap();
    let columns = csv_columns(&report.csv);
    for scenario in ["rotational", "vertical"] {
        let path = out.join(scenario).join("montecarlo_tradeoff.png");
        assert!(written.contains(&path), "{} not written", path.display());
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let points = tradeoff_points(&report, scenario);
        let names: Vec<&str> = points.iter().map(|p| p.controller.as_str()).collect();
        assert_eq!(names, ["SMC-9-90", "alphaGamma", "SMC-3-30", "SMC-5-50"]);
        for p in &points {
            let (j, chatter) = &columns[&(scenario.to_string(), p.controller.clone())];
            assert_eq!(p.draws, j.len());
            assert_eq!(
                p.draws, 7,
                "{scenario}/{}: every draw completes",
                p.controller
            );
            for (k, q) in [0.05, 0.5, 0.95].into_iter().enumerate() {
                let (ej, ec) = (interpolated(j, q), interpolated(chatter, q));
                assert!(
                    (p.j[k] - ej).abs() <= 1e-12 * ej.abs(),
                    "J p{q}: {} vs {ej}",
                    p.j[k]
                );
                assert!(
                    (p.chatter[k] - ec).abs() <= 1e-12 * ec.abs(),
                    "chatter p{q}: {} vs {ec}",
                    p.chatter[k]
                );
            }
            assert!(p.j[0] < p.j[1] && p.j[1] < p.j[2], "{:?}", p.j);
        }
        // The fixed-gain family is joined in the order of α, not of the experiment.
        let owned: Vec<String> = names.iter().map(|n| n.to_string()).collect();
        assert_eq!(
            tradeoff_families(&owned),
            [("SMC".to_string(), vec![2, 3, 0])]
        );
    }
    // The same report draws the same bytes.
    let first = std::fs::read(out.join("vertical/montecarlo_tradeoff.png")).unwrap();
    plot_montecarlo(&out, &report).unwrap();
    assert_eq!(
        first,
        std::fs::read(out.join("vertical/montecarlo_tradeoff.png")).unwrap()
    );
}
