//! End to end: `stewart tune` on a config's own 3×3 Γ system — tuned as 3×3 from its own
//! table, the start's J is the config's own J, the cost never rises, `--ranges` moves the
//! written range within its bounds, and a paper start on it is a clear error.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use stewart_config::config::RunConfig;
use stewart_experiment::tune::run_cost;
use stewart_fuzzy::{Fis, FisDefinition, MembershipFunction, NamedMf, Rule, Variable};

/// A 3×3 Γ system (N Z P on [−1, 1], L M H on [10, 90]) with consequents `c`, row-major.
fn three_by_three(c: [i32; 9]) -> Fis {
    let tri = |lo: f64, hi: f64, names: [&str; 3]| {
        let h = (hi - lo) / 2.0;
        names
            .iter()
            .enumerate()
            .map(|(k, n)| {
                let m = lo + k as f64 * h;
                NamedMf::new(*n, MembershipFunction::Trimf([m - h, m, m + h]))
            })
            .collect::<Vec<_>>()
    };
    let input = |n: &str| Variable::new(n, (-1.0, 1.0), tri(-1.0, 1.0, ["N", "Z", "P"]));
    Fis::new(FisDefinition {
        inputs: vec![input("e"), input("e_dot")],
        outputs: vec![Variable::new(
            "gamma",
            (10.0, 90.0),
            tri(10.0, 90.0, ["L", "M", "H"]),
        )],
        rules: (0..9)
            .map(|k| Rule::and(vec![k / 3 + 1, k % 3 + 1], vec![c[k as usize]]))
            .collect(),
        ..FisDefinition::mamdani("gamma")
    })
    .unwrap()
}

/// `configs/paper.toml` with only a Γ system, read from `own_gamma.fis` (written beside it).
fn own_config(dir: &Path, consequents: [i32; 9]) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("configs/paper.toml")).unwrap();
    let text = text
        .replace("duration = 10.0", "duration = 0.5")
        .replace("alpha_fis = \"fis/paper_alpha.fis\"", "")
        .replace("fis/paper_gamma.fis", "own_gamma.fis");
    three_by_three(consequents)
        .write_file(&dir.join("own_gamma.fis"))
        .unwrap();
    let path = dir.join("own.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn tune(config: &Path, extra: &[&str], out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
        .arg("tune")
        .arg("--config")
        .arg(config)
        .args(extra)
        .arg("--out")
        .arg(out)
        .env("RAYON_NUM_THREADS", "2")
        .output()
        .unwrap()
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The best costs of `history.csv`, in order.
fn history_costs(out: &Path) -> Vec<f64> {
    std::fs::read_to_string(out.join("history.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect()
}

const OWN: [i32; 9] = [3, 3, 2, 3, 2, 1, 2, 1, 1];

#[test]
fn a_3x3_system_is_tuned_as_3x3_from_its_own_table() {
    let dir = tempfile::tempdir().unwrap();
    let config = own_config(dir.path(), OWN);
    let out = dir.path().join("out");
    let o = tune(&config, &["--max-evaluations", "20"], &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    assert_eq!(
        s["system"], "gamma",
        "no --system: the config's own systems"
    );
    assert_eq!(s["start"], "config");
    assert_eq!(s["systems"][0]["rules"], 9);
    assert_eq!(s["systems"][0]["output_sets"], 3);
    assert!(s["config"].as_str().unwrap().ends_with("own.toml"));
    // The start is the config's own system: its J is the config's J, run as a plain config.
    let cfg = RunConfig::load(&config).unwrap();
    let own_j = run_cost(&cfg, f64::INFINITY).unwrap().unwrap();
    let costs = history_costs(&out);
    assert_eq!(costs[0], own_j);
    // serde_json's default float parser may be 1 ulp off; history.csv round-trips exactly.
    assert!((s["start_cost"].as_f64().unwrap() - own_j).abs() <= 1e-15 * own_j);
    assert!(costs.windows(2).all(|w| w[1] <= w[0]), "{costs:?}");
    let final_j = *costs.last().unwrap();
    assert!(final_j <= own_j);
    // The written system keeps its own shape, sets and range; it reproduces the tuned J.
    let tuned = Fis::read_file(&out.join("tuned_gamma.fis")).unwrap();
    let d = tuned.definition();
    assert_eq!((d.rules.len(), d.outputs[0].mfs.len()), (9, 3));
    assert_eq!(
        d.outputs[0].mfs,
        three_by_three(OWN).definition().outputs[0].mfs
    );
    let written: Vec<i64> = d
        .rules
        .iter()
        .map(|r| i64::from(r.consequents[0]))
        .collect();
    let reported: Vec<i64> = s["systems"][0]["consequents"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_i64().unwrap())
        .collect();
    assert_eq!(written, reported);
    let text = std::fs::read_to_string(&config)
        .unwrap()
        .replace("own_gamma.fis", "out/tuned_gamma.fis");
    let retuned = dir.path().join("tuned.toml");
    std::fs::write(&retuned, text).unwrap();
    let j = run_cost(&RunConfig::load(&retuned).unwrap(), f64::INFINITY)
        .unwrap()
        .unwrap();
    assert_eq!(j, final_j);
    let table = std::fs::read_to_string(out.join("table.txt")).unwrap();
    assert!(table.contains("e \\ e_dot"), "{table}");
    assert_eq!(table.lines().filter(|l| l.starts_with('N')).count(), 1);
}

#[test]
fn ranges_move_the_written_range_within_its_bounds() {
    let dir = tempfile::tempdir().unwrap();
    // All rules M: at mesh 2 no consequent step is feasible, so the first polls move the top.
    let config = own_config(dir.path(), [2; 9]);
    let out = dir.path().join("out");
    let o = tune(&config, &["--ranges", "--max-evaluations", "12"], &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    let r = &s["ranges"][0];
    assert_eq!(r["system"], "gamma");
    assert_eq!(r["start"], serde_json::json!([10.0, 90.0]));
    assert_eq!(r["top_bounds"], serde_json::json!([20.0, 300.0]));
    let top = r["tuned"][1].as_f64().unwrap();
    assert!(top != 90.0 && (20.0..=300.0).contains(&top), "top {top}");
    let tuned = Fis::read_file(&out.join("tuned_gamma.fis")).unwrap();
    assert_eq!(tuned.output_range(0), (10.0, top));
    // L M H keep their places relative to the range: peaks at 10, (10 + top)/2, top.
    let peaks: Vec<f64> = tuned.definition().outputs[0]
        .mfs
        .iter()
        .map(|m| m.mf.params()[1])
        .collect();
    assert_eq!(peaks, vec![10.0, (10.0 + top) / 2.0, top]);
    let costs = history_costs(&out);
    assert!(costs.windows(2).all(|w| w[1] <= w[0]), "{costs:?}");
    assert!(costs.last() < costs.first(), "{costs:?}");
}

#[test]
fn a_paper_start_on_a_3x3_system_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let config = own_config(dir.path(), OWN);
    for start in ["paper", "all-m", "all-vb"] {
        let o = tune(&config, &["--start", start], &dir.path().join("out"));
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "--start {start} succeeded");
        assert!(
            stderr.contains("5×5")
                && stderr.contains("9 rules")
                && stderr.contains("--start config"),
            "--start {start}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}
