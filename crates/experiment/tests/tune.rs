//! Rule-consequent tuning against the closed loop: the cost never rises, a tuned
//! `.fis` file reproduces the tuned cost, the early abort and the thread count do not change
//! the search, the objective's J is the experiment's J, and bad input is rejected.

use std::path::Path;

use stewart_experiment::execute::run_to_dir;
use stewart_experiment::experiment::Experiment;
use stewart_experiment::tune::{
    ScenarioChoice, StartPoint, TuneError, TuneOptions, TuneOutcome, TuneSetup, run_cost, tune,
    write_results,
};
use stewart_fuzzy::Fis;
use stewart_fuzzy::paper::{self, GAMMA_TABLE};
use stewart_tuning::{IterationRecord, Polling, RuleTables, System};

/// The paper experiment shortened to `duration` seconds.
fn setup(duration: f64) -> TuneSetup {
    let mut s = TuneSetup::paper().unwrap();
    s.set_duration(duration).unwrap();
    s
}

fn options(system: System, start: StartPoint, budget: usize) -> TuneOptions {
    TuneOptions {
        scenario: ScenarioChoice::Named("rotational".into()),
        start,
        max_evaluations: budget,
        ..TuneOptions::new(system)
    }
}

fn run(setup: &TuneSetup, options: &TuneOptions) -> (TuneOutcome, Vec<IterationRecord>) {
    let mut seen = Vec::new();
    let outcome = tune(setup, options, &mut |r: &IterationRecord| {
        seen.push(r.clone())
    })
    .unwrap();
    (outcome, seen)
}

#[test]
fn tuned_cost_is_never_above_the_start_and_is_the_cost_of_the_tuned_tables() {
    let s = setup(2.0);
    for (system, start) in [
        (System::Gamma, StartPoint::AllMedium),
        (System::Alpha, StartPoint::Paper),
        (System::Both, StartPoint::AllMedium),
    ] {
        let (outcome, seen) = run(&s, &options(system, start, 24));
        let r = &outcome.result;
        assert!(r.best_cost.is_finite());
        assert!(
            r.best_cost <= outcome.start_cost,
            "{system:?} from {start:?}: {} > {}",
            r.best_cost,
            outcome.start_cost
        );
        assert!(r.evaluations <= 24);
        // The best cost never rises along the history, and the observer saw every record.
        assert_eq!(seen, r.history);
        for w in r.history.windows(2) {
            assert!(w[1].best_cost <= w[0].best_cost);
        }
        // Re-running the tuned tables from scratch gives the reported cost, bit for bit.
        let tuned = &outcome.per_scenario[0];
        assert_eq!(tuned.scenario, "rotational");
        assert!(tuned.tuned_on);
        assert_eq!(tuned.tuned_cost, r.best_cost);
        assert_eq!(tuned.start_cost, outcome.start_cost);
        assert!(!outcome.per_scenario[1].tuned_on);
        let problem = stewart_tuning::RuleConsequentProblem::new(system);
        assert_eq!(problem.encode(&outcome.tuned_tables).unwrap(), r.best_x);
    }
}

#[test]
fn a_tuned_fis_file_reads_back_and_gives_the_same_closed_loop_cost() {
    let s = setup(2.0);
    let (outcome, _) = run(&s, &options(System::Both, StartPoint::Paper, 16));
    let dir = tempfile::tempdir().unwrap();
    let files = write_results(&outcome, dir.path()).unwrap();
    assert_eq!(files.fis.len(), 2);
    let alpha_path = dir.path().join("tuned_alpha.fis");
    let gamma_path = dir.path().join("tuned_gamma.fis");
    let alpha = Fis::read_file(&alpha_path).unwrap();
    let gamma = Fis::read_file(&gamma_path).unwrap();
    assert_eq!(paper::rule_table(&alpha), outcome.tuned_tables.alpha);
    assert_eq!(paper::rule_table(&gamma), outcome.tuned_tables.gamma);
    assert_eq!(alpha.output_range(0), paper::ALPHA_RANGE);
    assert_eq!(gamma.output_range(0), paper::GAMMA_RANGE);

    // The same controller with both systems read from the files.
    let objective = s
        .objective(System::Both, &ScenarioChoice::Named("rotational".into()))
        .unwrap();
    let mut controller = objective.controller_table();
    let scheduler = controller
        .get_mut("scheduler")
        .and_then(toml::Value::as_table_mut)
        .unwrap();
    for (key, path) in [("alpha_fis", &alpha_path), ("gamma_fis", &gamma_path)] {
        scheduler.insert(key.into(), toml::Value::String(path.display().to_string()));
    }
    let table = objective.run_table(0, controller);
    let cfg = stewart_config::config::RunConfig::from_table(table, Path::new(".")).unwrap();
    let cost = run_cost(&cfg, f64::INFINITY).unwrap().unwrap();
    assert_eq!(cost, outcome.result.best_cost);

    for f in files.fis.iter().chain([&files.table, &files.summary]) {
        assert!(f.exists(), "{}", f.display());
    }
    // Figures are the application's: the runtime writes none.
    assert!(!dir.path().join("convergence.png").exists());
    assert!(!dir.path().join("surface_alpha.png").exists());
    let history = std::fs::read_to_string(&files.history).unwrap();
    assert_eq!(history.lines().count(), 1 + outcome.result.history.len());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&files.summary).unwrap()).unwrap();
    assert_eq!(summary["final_cost"], outcome.result.best_cost);
    assert_eq!(summary["evaluations"], outcome.result.evaluations);
    let table = std::fs::read_to_string(&files.table).unwrap();
    assert!(table.contains("alpha (tuned)") && table.contains("Gamma (tuned)"));
}

#[test]
fn early_abort_and_the_thread_count_do_not_change_the_search() {
    let s = setup(1.0);
    let in_pool = |threads: usize, opts: &TuneOptions| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run(&s, opts).0)
    };
    for polling in [Polling::Complete, Polling::Opportunistic] {
        let base = TuneOptions {
            polling,
            ..options(System::Gamma, StartPoint::Paper, 30)
        };
        let want = in_pool(2, &base);
        assert!(
            want.result.best_cost < want.start_cost,
            "{polling:?} made progress"
        );
        for threads in [1, 2] {
            for early_abort in [true, false] {
                let o = TuneOptions {
                    early_abort,
                    ..base.clone()
                };
                let got = in_pool(threads, &o);
                let what = format!("{polling:?}, {threads} threads, abort {early_abort}");
                assert_eq!(got.result.best_x, want.result.best_x, "{what}");
                assert_eq!(got.result.history, want.result.history, "{what}");
                assert_eq!(got.result.stop_reason, want.result.stop_reason, "{what}");
                assert_eq!(got.per_scenario, want.per_scenario, "{what}");
            }
        }
    }
}

/// A short tuning per polling, pinned as recorded before the optimiser loop moved into the
/// executor: best point, cost bits, evaluations, iterations, stop reason and every record.
#[test]
fn short_tunings_are_as_recorded() {
    let s = setup(1.0);
    let mut lines = Vec::new();
    for polling in [Polling::Complete, Polling::Opportunistic] {
        let o = TuneOptions {
            polling,
            ..options(System::Gamma, StartPoint::Paper, 30)
        };
        let (outcome, seen) = run(&s, &o);
        let r = &outcome.result;
        assert_eq!(seen, r.history);
        let rows: Vec<String> = r
            .history
            .iter()
            .map(|h| {
                format!(
                    "{} {} {:#x} {:#x} {:?}",
                    h.iteration,
                    h.evaluations,
                    h.best_cost.to_bits(),
                    h.mesh_size.to_bits(),
                    h.best_x
                )
            })
            .collect();
        lines.push(format!(
            "{polling:?}: x={:?} f={:#x} evals={} iters={} stop={:?}\n{}",
            r.best_x,
            r.best_cost.to_bits(),
            r.evaluations,
            r.iterations,
            r.stop_reason,
            rows.join("\n")
        ));
    }
    let got = lines.join("\n");
    if std::env::var_os("PRINT_REFERENCE_RUNS").is_some() {
        println!("{got}");
    }
    assert_eq!(got, include_str!("data/short_tunings.txt").trim_end());
}

#[test]
fn all_m_start_costs_what_the_fixed_smc_costs_and_the_objective_is_the_experiment_cost() {
    let s = setup(2.0);
    let objective = s.objective(System::Gamma, &ScenarioChoice::All).unwrap();
    let all_m = objective
        .encode_tables(&StartPoint::AllMedium.tables(System::Gamma))
        .unwrap();
    let paper_gamma = objective
        .encode_tables(&RuleTables {
            alpha: None,
            gamma: Some(GAMMA_TABLE),
        })
        .unwrap();
    // The paper experiment's first fuzzy controller (Gamma) starts from its own table.
    assert_eq!(objective.problem().start(), paper_gamma);
    let fuzzy_all_m = objective.scenario_costs(&all_m).unwrap();
    let fuzzy_paper = objective.scenario_costs(&paper_gamma).unwrap();
    // The same runs through the experiment path (`stewart paper`), logs written.
    let mut exp = Experiment::paper();
    exp.set_duration(2.0).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for (k, scenario) in ["rotational", "vertical"].iter().enumerate() {
        let cost_of = |controller: &str| {
            let run = exp
                .runs
                .iter()
                .find(|r| r.scenario == *scenario && r.controller == controller)
                .unwrap();
            let out = dir.path().join(scenario).join(controller);
            run_to_dir(&run.config, &out, &|_| {}).unwrap().metrics.cost
        };
        let smc = cost_of("SMC");
        assert!(
            (fuzzy_all_m[k] - smc).abs() <= 1e-9 * smc,
            "{scenario}: all-M {} vs SMC {smc}",
            fuzzy_all_m[k]
        );
        // One cost definition: the tuning objective gives the experiment's J bit for bit.
        assert_eq!(fuzzy_paper[k], cost_of("Gamma"), "{scenario}");
    }
    assert_eq!(
        objective.cost(&paper_gamma),
        fuzzy_paper[0] + fuzzy_paper[1]
    );
    // Vectors that encode no valid table cost +∞ instead of failing.
    assert_eq!(objective.cost(&[3; 24]), f64::INFINITY);
    assert_eq!(objective.cost(&[0; 25]), f64::INFINITY);
}

#[test]
fn early_abort_stops_a_run_once_its_partial_cost_exceeds_the_threshold() {
    let s = setup(2.0);
    let objective = s
        .objective(System::Gamma, &ScenarioChoice::Named("rotational".into()))
        .unwrap();
    let x = objective
        .encode_tables(&StartPoint::Paper.tables(System::Gamma))
        .unwrap();
    let full = objective.cost(&x);
    objective.set_abort_threshold(0.5 * full);
    assert_eq!(objective.cost(&x), f64::INFINITY);
    objective.set_abort_threshold(full);
    assert_eq!(objective.cost(&x), full);
    objective.set_abort_threshold(f64::INFINITY);
    assert_eq!(objective.cost(&x), full);
}

#[test]
fn a_run_config_file_is_one_scenario_named_run() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/paper.toml");
    let mut s = TuneSetup::load(&path).unwrap();
    assert_eq!(s.scenario_names(), ["run"]);
    s.set_duration(0.5).unwrap();
    // The template's own systems are its .fis files; the candidate's systems replace them.
    assert_eq!(s.own_system(), Some(System::Both));
    let objective = s.objective(System::Gamma, &ScenarioChoice::All).unwrap();
    let own = s.own_systems().1.unwrap();
    assert_eq!(
        objective
            .problem()
            .decode(&objective.problem().start())
            .unwrap()[0],
        *own
    );
    let t = objective.controller_table();
    let scheduler = t["scheduler"].as_table().unwrap();
    for key in ["alpha_fis", "gamma_fis", "alpha_table", "gamma_table"] {
        assert!(!scheduler.contains_key(key), "{key}");
    }
    assert_eq!(scheduler["type"].as_str(), Some("fuzzy"));
    assert!(objective.cost(&objective.problem().start()).is_finite());
}

#[test]
fn bad_input_gives_typed_errors() {
    let mut s = setup(0.5);
    let err = s
        .objective(System::Alpha, &ScenarioChoice::Named("sideways".into()))
        .unwrap_err();
    match &err {
        TuneError::UnknownScenario { name, known } => {
            assert_eq!(name, "sideways");
            assert_eq!(known, "rotational, vertical");
        }
        other => panic!("unexpected {other:?}"),
    }
    for d in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            s.set_duration(d),
            Err(TuneError::InvalidOption {
                option: "duration",
                ..
            })
        ));
    }
    let zero = TuneOptions {
        max_evaluations: 0,
        ..TuneOptions::new(System::Gamma)
    };
    assert!(matches!(
        tune(&s, &zero, &mut |_| {}),
        Err(TuneError::InvalidOption {
            option: "max_evaluations",
            ..
        })
    ));
    assert_eq!(
        "all-VB".parse::<StartPoint>().unwrap(),
        StartPoint::AllVeryBig
    );
    assert!(matches!(
        "middle".parse::<StartPoint>(),
        Err(TuneError::InvalidOption {
            option: "start",
            ..
        })
    ));
    let vb = StartPoint::AllVeryBig.tables(System::Both);
    assert_eq!(vb.alpha, Some([[5; 5]; 5]));
    assert_eq!(vb.gamma, Some([[5; 5]; 5]));
    let missing = TuneSetup::load(Path::new("/nonexistent/experiment.toml")).unwrap_err();
    assert!(matches!(missing, TuneError::Config(_)), "{missing}");
    let broken = TuneSetup::from_toml_str("[simulation]\nduration = 'long'\n", Path::new("."));
    assert!(matches!(broken, Err(TuneError::Config(_))));
    // A start point that cannot run (an unreachable initial pose) is an error, not a result.
    let text = stewart_experiment::experiment::PAPER_EXPERIMENT.replace(
        "initial_pose = [0.0, 0.0, 0.25",
        "initial_pose = [0.0, 0.0, 5.0",
    );
    let mut bad = TuneSetup::from_toml_str(&text, Path::new("configs")).unwrap();
    bad.set_duration(0.2).unwrap();
    let all = TuneOptions {
        scenario: ScenarioChoice::All,
        ..TuneOptions::new(System::Gamma)
    };
    match tune(&bad, &TuneOptions::new(System::Gamma), &mut |_| {}) {
        Err(TuneError::Run { scenario, reason }) => {
            assert_eq!(scenario, "rotational");
            assert!(reason.contains("no finite cost"), "{reason}");
        }
        other => panic!("unexpected {other:?}"),
    }
    match tune(&bad, &all, &mut |_| {}) {
        Err(TuneError::Run { scenario, .. }) => assert_eq!(scenario, "rotational+vertical"),
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn the_bundled_tuned_fis_files_hold_the_tables_of_the_tuned_controllers() {
    let exp = Experiment::paper();
    let fis_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/fis");
    let table_of = |controller: &str, key: &str| -> stewart_fuzzy::paper::RuleTable {
        let run = exp
            .runs
            .iter()
            .find(|r| r.controller == controller)
            .unwrap();
        let rows = run.table()["controller"]["scheduler"][key]
            .as_array()
            .unwrap();
        let mut t = [[0u8; 5]; 5];
        for (i, row) in rows.iter().enumerate() {
            for (j, v) in row.as_array().unwrap().iter().enumerate() {
                t[i][j] = v.as_integer().unwrap() as u8;
            }
        }
        t
    };
    for (file, controller, key) in [
        ("tuned_gamma.fis", "Gamma-tuned", "gamma_table"),
        ("tuned_alpha.fis", "alpha-tuned", "alpha_table"),
        (
            "tuned_alphaGamma_alpha.fis",
            "alphaGamma-tuned",
            "alpha_table",
        ),
        (
            "tuned_alphaGamma_gamma.fis",
            "alphaGamma-tuned",
            "gamma_table",
        ),
    ] {
        let fis = Fis::read_file(&fis_dir.join(file)).unwrap();
        assert_eq!(
            paper::rule_table(&fis),
            Some(table_of(controller, key)),
            "{file}"
        );
    }
}
