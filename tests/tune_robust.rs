//! End to end: robust tuning (`stewart tune --montecarlo N`) — its start cost is the
//! statistic of J over the draws computed by hand, its cost never rises, its results do not
//! depend on the thread count, and bad input is a clear error.

mod common;

use common::robust_experiment as experiment;
use std::path::Path;
use std::process::{Command, Output};

use stewart_config::config::RunConfig;
use stewart_experiment::experiment::Experiment;
use stewart_sim::sim::{Run, run_loop};

fn tune(config: &Path, extra: &[&str], out: &Path, threads: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
        .arg("tune")
        .arg("--config")
        .arg(config)
        .args(extra)
        .arg("--out")
        .arg(out)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap()
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// J of one draw of one experiment run, by hand: perturb its table, build the plant from it
/// and the controller's model from the unperturbed config, run to the end.
fn draw_cost(exp: &Experiment, scenario: &str, controller: &str, draw: u64) -> f64 {
    let run = exp
        .runs
        .iter()
        .find(|r| r.scenario == scenario && r.controller == controller)
        .unwrap();
    let (table, _) = exp
        .montecarlo()
        .unwrap()
        .perturb(run.table(), draw)
        .unwrap();
    let cfg = RunConfig::from_table(table, Path::new(".")).unwrap();
    let Run {
        mut plant,
        mut controller,
        metrics: mut acc,
    } = Run::with_nominal(&cfg, &run.config, None).unwrap();
    let outcome = run_loop(&mut plant, &mut controller, |row| {
        acc.push(row);
        Ok(())
    });
    assert!(outcome.complete());
    acc.finish().cost
}

const ROBUST: [&str; 12] = [
    "--controller",
    "alphaGamma",
    "--scenario",
    "all",
    "--montecarlo",
    "4",
    "--statistic",
    "mean",
    "--max-evaluations",
    "10",
    "--w-du",
    "0.002",
];

#[test]
fn robust_tuning_is_the_mean_over_the_draws_never_rises_and_ignores_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let config = experiment(dir.path());
    let (one, two) = (dir.path().join("one"), dir.path().join("two"));
    for (out, threads) in [(&one, "1"), (&two, "2")] {
        let o = tune(&config, &ROBUST, out, threads);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(stdout.contains("(mean of J over 4 draws)"), "{stdout}");
    }
    for file in [
        "tuned_alpha.fis",
        "tuned_gamma.fis",
        "table.txt",
        "history.csv",
    ] {
        let a = std::fs::read(one.join(file)).unwrap();
        assert_eq!(a, std::fs::read(two.join(file)).unwrap(), "{file}");
    }
    let (mut a, mut b) = (summary(&one), summary(&two));
    for s in [&mut a, &mut b] {
        let m = s.as_object_mut().unwrap();
        m.remove("elapsed_s");
        m.remove("evaluations_per_second");
    }
    assert_eq!(a, b, "summary.json differs between 1 and 2 threads");

    // What the summary records.
    assert_eq!(a["controller"], "alphaGamma");
    assert_eq!(a["start"], "config");
    assert_eq!(a["system"], "both");
    assert_eq!(
        a["scenarios"],
        serde_json::json!(["rotational", "vertical"])
    );
    assert_eq!(a["draws"]["n"], 4);
    assert_eq!(a["draws"]["seed"], 11);
    assert_eq!(a["draws"]["statistic"], "mean");
    assert_eq!(a["statistic"], "mean");
    assert_eq!(a["duration_s"], 0.5);
    assert_eq!(a["max_evaluations"], 10);
    assert_eq!(a["metrics"]["w_e"], 1.0);
    // --w-du overrides the file's 0.001.
    assert_eq!(a["metrics"]["w_du"], 0.002);
    assert!(a["config"].as_str().unwrap().ends_with("robust.toml"));

    // The start cost, by hand: Σ over scenarios of the mean of J over draws 0..4, with the
    // chattering weight of --w-du.
    let text = std::fs::read_to_string(&config)
        .unwrap()
        .replace("w_du = 0.001", "w_du = 0.002");
    let exp = Experiment::from_toml_str(&text, dir.path()).unwrap();
    let mut by_hand = 0.0;
    for scenario in ["rotational", "vertical"] {
        let js: Vec<f64> = (0..4)
            .map(|d| draw_cost(&exp, scenario, "alphaGamma", d))
            .collect();
        by_hand += js.iter().sum::<f64>() / 4.0;
    }
    let start = a["start_cost"].as_f64().unwrap();
    assert!(
        (start - by_hand).abs() <= 1e-12 * by_hand,
        "{start} vs {by_hand}"
    );
    // The draws differ (the cost is not one run repeated).
    let d0 = draw_cost(&exp, "rotational", "alphaGamma", 0);
    assert_ne!(d0, draw_cost(&exp, "rotational", "alphaGamma", 1));

    let history = std::fs::read_to_string(one.join("history.csv")).unwrap();
    let costs: Vec<f64> = history
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    // history.csv round-trips exactly; serde_json's default float parser may be 1 ulp off.
    assert!((costs[0] - by_hand).abs() <= 1e-12 * by_hand);
    assert!((costs[0] - start).abs() <= 1e-15 * start);
    assert!(costs.windows(2).all(|w| w[1] <= w[0]), "{costs:?}");
    assert!(costs.last().unwrap() <= &costs[0]);
}

#[test]
fn p95_and_max_robust_costs_run_and_report_their_statistic() {
    let dir = tempfile::tempdir().unwrap();
    let config = experiment(dir.path());
    for statistic in ["p95", "max"] {
        let out = dir.path().join(statistic);
        let args = [
            "--controller",
            "alphaGamma",
            "--montecarlo",
            "6",
            "--statistic",
            statistic,
            "--max-evaluations",
            "6",
        ];
        let o = tune(&config, &args, &out, "2");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s = summary(&out);
        assert_eq!(s["draws"]["statistic"], statistic);
        // With 6 draws the p95 by nearest rank is the 6th smallest: the max.
        let exp = Experiment::load(&config).unwrap();
        let max = (0..6)
            .map(|d| draw_cost(&exp, "rotational", "alphaGamma", d))
            .fold(f64::NEG_INFINITY, f64::max);
        let start = s["start_cost"].as_f64().unwrap();
        assert!(
            (start - max).abs() <= 1e-12 * max,
            "{statistic}: {start} vs {max}"
        );
    }
}

#[test]
fn bad_robust_input_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let config = experiment(dir.path());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let paper = root.join("configs/paper-experiment.toml");
    let cases: [(&Path, &[&str], &str); 7] = [
        (&config, &["--montecarlo", "0"], "must be in 1..=6"),
        (
            &config,
            &["--montecarlo", "7"],
            "must be in 1..=6 (the [montecarlo] runs), got 7",
        ),
        (
            &config,
            &["--montecarlo", "2", "--statistic", "bogus"],
            "known: mean, p95, max",
        ),
        (&paper, &["--montecarlo", "2"], "has no [montecarlo] table"),
        (
            &config,
            &["--controller", "nobody"],
            "known: SMC, alphaGamma",
        ),
        (&config, &["--failure-cost=-1"], "failure_cost"),
        (&config, &["--w-du=-1"], "w_du"),
    ];
    for (file, args, needle) in cases {
        let o = tune(file, args, &dir.path().join("out"), "2");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}
