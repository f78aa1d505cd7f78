//! `configs/chatter-tradeoff.toml` is the realistic study's platform with the fixed-gain family
//! added: its draws, scenarios and shared controllers are those of
//! `configs/realistic-experiment.toml`, and its family is α = 3 … 30 with Γ = 10 α.

use std::path::PathBuf;

use stewart_experiment::experiment::Experiment;

fn load(name: &str) -> Experiment {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("configs")
        .join(name);
    Experiment::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn the_tradeoff_file_draws_the_realistic_study_and_a_fixed_gain_family() {
    let (tradeoff, realistic) = (
        load("chatter-tradeoff.toml"),
        load("realistic-experiment.toml"),
    );
    let (mt, mr) = (
        tradeoff.montecarlo().unwrap(),
        realistic.montecarlo().unwrap(),
    );
    assert_eq!((mt.seed, &mt.vary), (mr.seed, &mr.vary));
    assert!(mt.runs <= mr.runs);
    assert_eq!(tradeoff.scenarios, realistic.scenarios);
    // Every run the two files share (same scenario and controller) is the same run config.
    let mut shared = 0;
    for run in &tradeoff.runs {
        if let Some(other) = realistic
            .runs
            .iter()
            .find(|r| r.scenario == run.scenario && r.controller == run.controller)
        {
            assert_eq!(
                run.table(),
                other.table(),
                "{}/{}",
                run.scenario,
                run.controller
            );
            shared += 1;
        }
    }
    assert!(shared >= 2 * 7, "{shared} shared runs");
    // The family: SMC-α-Γ with Γ = 10 α in every channel, α from 3 to 30, about 10 points; the
    // rest of each run config is SMC-9-90's of the realistic study.
    let reference = realistic
        .runs
        .iter()
        .find(|r| r.controller == "SMC-9-90")
        .unwrap()
        .table();
    let mut alphas = Vec::new();
    for run in tradeoff.runs.iter().filter(|r| r.scenario == "rotational") {
        let Some(gains) = run.controller.strip_prefix("SMC-") else {
            continue;
        };
        let (a, g): (f64, f64) = {
            let (a, g) = gains.split_once('-').unwrap();
            (a.parse().unwrap(), g.parse().unwrap())
        };
        assert_eq!(g, 10.0 * a, "{}", run.controller);
        let scheduler = &run.table()["controller"]["scheduler"];
        assert_eq!(scheduler["type"].as_str(), Some("fixed"));
        for (key, v) in [("alpha", a), ("gamma", g)] {
            let values: Vec<f64> = scheduler[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_float().unwrap())
                .collect();
            assert_eq!(values, vec![v; 6], "{} {key}", run.controller);
        }
        let mut mine = run.table().clone();
        let mut theirs = reference.clone();
        for t in [&mut mine, &mut theirs] {
            t["controller"].as_table_mut().unwrap().remove("scheduler");
        }
        assert_eq!(mine, theirs, "{}", run.controller);
        alphas.push(a);
    }
    assert!(alphas.windows(2).all(|w| w[0] < w[1]), "{alphas:?}");
    assert_eq!((alphas[0], *alphas.last().unwrap()), (3.0, 30.0));
    assert!((9..=12).contains(&alphas.len()), "{alphas:?}");
}
