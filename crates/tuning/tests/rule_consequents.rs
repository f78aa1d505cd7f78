//! The rule-consequent encoding: tables ↔ vectors, starts, bounds, and a synthetic tuning.

use proptest::prelude::*;
use stewart_tuning::{
    IterationRecord, PatternSearch, Polling, RuleConsequentProblem, RuleTable, RuleTables, Start,
    StopReason, System, TuningError,
};

// The paper's tables as printed in SPEC §3 (VS = 1, S = 2, M = 3, B = 4, VB = 5).
const PAPER_ALPHA: RuleTable = [
    [3, 1, 2, 1, 3], // NB: M  VS S  VS M
    [5, 3, 2, 3, 1], // NS: VB M  S  M  VS
    [1, 4, 3, 4, 1], // Z:  VS B  M  B  VS
    [5, 3, 4, 3, 3], // PS: VB M  B  M  M
    [3, 1, 1, 1, 3], // PB: M  VS VS VS M
];
const PAPER_GAMMA: RuleTable = [
    [3, 1, 2, 1, 3], // NB: M  VS S  VS M
    [5, 3, 2, 3, 5], // NS: VB M  S  M  VB
    [5, 4, 2, 4, 1], // Z:  VB B  S  B  VS
    [1, 3, 2, 3, 3], // PS: VS M  S  M  M
    [3, 3, 1, 1, 3], // PB: M  M  VS VS M
];

fn table() -> impl Strategy<Value = RuleTable> {
    proptest::array::uniform5(proptest::array::uniform5(1u8..=5))
}

#[test]
fn dimensions_and_bounds() {
    for (system, n) in [(System::Alpha, 25), (System::Gamma, 25), (System::Both, 50)] {
        let p = RuleConsequentProblem::new(system);
        assert_eq!(p.dimension(), n);
        assert_eq!(p.lower_bounds(), vec![1; n]);
        assert_eq!(p.upper_bounds(), vec![5; n]);
        let o = p.search_options();
        assert_eq!((o.lower.clone(), o.upper.clone()), (vec![1; n], vec![5; n]));
        assert_eq!(o.initial_mesh_size, 2);
        assert!(PatternSearch::new(o).is_ok());
    }
}

#[test]
fn starts_are_the_paper_tables_or_all_medium() {
    let both = RuleConsequentProblem::new(System::Both);
    let paper = both.start(Start::Paper);
    let expected: Vec<i64> = PAPER_ALPHA
        .iter()
        .chain(PAPER_GAMMA.iter())
        .flatten()
        .map(|&v| i64::from(v))
        .collect();
    assert_eq!(paper, expected);
    assert_eq!(both.start(Start::AllMedium), vec![3; 50]);
    assert_eq!(
        both.start_tables(Start::Paper),
        RuleTables {
            alpha: Some(PAPER_ALPHA),
            gamma: Some(PAPER_GAMMA)
        }
    );

    let alpha = RuleConsequentProblem::new(System::Alpha);
    assert_eq!(alpha.start(Start::Paper), expected[..25].to_vec());
    assert_eq!(
        alpha.start_tables(Start::AllMedium),
        RuleTables {
            alpha: Some([[3; 5]; 5]),
            gamma: None
        }
    );
    let gamma = RuleConsequentProblem::new(System::Gamma);
    assert_eq!(gamma.start(Start::Paper), expected[25..].to_vec());
    assert_eq!(gamma.start_tables(Start::Paper).alpha, None);
}

#[test]
fn vectors_are_row_major_alpha_first() {
    let both = RuleConsequentProblem::new(System::Both);
    // x[k] = 1 + (k mod 5), except a marker: alpha[e=Z][ė=PS] and gamma[e=NS][ė=NB].
    let mut x: Vec<i64> = (0..50).map(|k| 1 + (k % 5) as i64).collect();
    x[2 * 5 + 3] = 5;
    x[25 + 5] = 4;
    let t = both.decode(&x).unwrap();
    let (a, g) = (t.alpha.unwrap(), t.gamma.unwrap());
    assert_eq!(a[2][3], 5);
    assert_eq!(g[1][0], 4);
    for k in 0..25 {
        assert_eq!(i64::from(a[k / 5][k % 5]), x[k]);
        assert_eq!(i64::from(g[k / 5][k % 5]), x[25 + k]);
    }
}

proptest! {
    #[test]
    fn table_round_trip(a in table(), g in table()) {
        for system in [System::Alpha, System::Gamma, System::Both] {
            let p = RuleConsequentProblem::new(system);
            let tables = RuleTables { alpha: Some(a), gamma: Some(g) };
            let x = p.encode(&tables).unwrap();
            prop_assert_eq!(x.len(), p.dimension());
            let back = p.decode(&x).unwrap();
            prop_assert_eq!(back.alpha, system.has_alpha().then_some(a));
            prop_assert_eq!(back.gamma, system.has_gamma().then_some(g));
            prop_assert_eq!(p.encode(&back).unwrap(), x);
        }
    }

    #[test]
    fn vector_round_trip(x in proptest::collection::vec(1i64..=5, 50)) {
        let p = RuleConsequentProblem::new(System::Both);
        prop_assert_eq!(p.encode(&p.decode(&x).unwrap()).unwrap(), x.clone());
        let p = RuleConsequentProblem::new(System::Gamma);
        prop_assert_eq!(p.encode(&p.decode(&x[..25]).unwrap()).unwrap(), x[..25].to_vec());
    }
}

#[test]
fn bad_vectors_and_tables_give_typed_errors() {
    let both = RuleConsequentProblem::new(System::Both);
    assert_eq!(
        both.decode(&[3; 25]).unwrap_err(),
        TuningError::ConsequentLengthMismatch {
            system: "both",
            expected: 50,
            got: 25
        }
    );
    let mut x = vec![3; 50];
    x[31] = 6;
    assert_eq!(
        both.decode(&x).unwrap_err(),
        TuningError::ConsequentOutOfRange {
            index: 31,
            value: 6
        }
    );
    x[31] = 3;
    x[4] = 0;
    assert_eq!(
        both.decode(&x).unwrap_err(),
        TuningError::ConsequentOutOfRange { index: 4, value: 0 }
    );

    let mut bad = PAPER_GAMMA;
    bad[4][1] = 9;
    assert_eq!(
        both.encode(&RuleTables {
            alpha: Some(PAPER_ALPHA),
            gamma: Some(bad)
        })
        .unwrap_err(),
        TuningError::ConsequentOutOfRange {
            index: 25 + 21,
            value: 9
        }
    );
    assert_eq!(
        both.encode(&RuleTables {
            alpha: Some(PAPER_ALPHA),
            gamma: None
        })
        .unwrap_err(),
        TuningError::MissingTable {
            system: "both",
            table: "gamma"
        }
    );
    // A table the system does not tune is ignored, even if invalid.
    let alpha = RuleConsequentProblem::new(System::Alpha);
    assert!(
        alpha
            .encode(&RuleTables {
                alpha: Some(PAPER_ALPHA),
                gamma: Some(bad)
            })
            .is_ok()
    );
}

#[test]
fn names_parse() {
    assert_eq!("alpha".parse::<System>().unwrap(), System::Alpha);
    assert_eq!("Gamma".parse::<System>().unwrap(), System::Gamma);
    assert_eq!("both".parse::<System>().unwrap(), System::Both);
    assert_eq!("alphaGamma".parse::<System>().unwrap(), System::Both);
    assert!(matches!(
        "beta".parse::<System>(),
        Err(TuningError::UnknownName { kind: "system", .. })
    ));
    assert_eq!("paper".parse::<Start>().unwrap(), Start::Paper);
    assert_eq!("all-m".parse::<Start>().unwrap(), Start::AllMedium);
    assert!(matches!(
        "best".parse::<Start>(),
        Err(TuningError::UnknownName { kind: "start", .. })
    ));
    for s in [System::Alpha, System::Gamma, System::Both] {
        assert_eq!(s.name().parse::<System>().unwrap(), s);
    }
    for s in [Start::Paper, Start::AllMedium] {
        assert_eq!(s.name().parse::<Start>().unwrap(), s);
    }
}

#[test]
fn pattern_search_recovers_a_hidden_rule_base() {
    // A synthetic cost: weighted squared distance of the decoded tables to a hidden target.
    // Separable and convex per consequent, so GPS must recover the target exactly.
    let target_alpha: RuleTable = [
        [5, 5, 4, 1, 2],
        [1, 2, 3, 4, 5],
        [3, 3, 3, 3, 1],
        [2, 4, 1, 5, 3],
        [4, 1, 5, 2, 4],
    ];
    let target_gamma = PAPER_ALPHA;
    let problem = RuleConsequentProblem::new(System::Both);
    let cost = |x: &[i64]| {
        let t = problem.decode(x).expect("the search stays in 1..=5");
        let (a, g) = (t.alpha.unwrap(), t.gamma.unwrap());
        let mut j = 0.0;
        for k in 0..25 {
            let w = 1.0 + k as f64 / 10.0;
            j += w * (f64::from(a[k / 5][k % 5]) - f64::from(target_alpha[k / 5][k % 5])).powi(2);
            j += w * (f64::from(g[k / 5][k % 5]) - f64::from(target_gamma[k / 5][k % 5])).powi(2);
        }
        j
    };
    for start in [Start::Paper, Start::AllMedium] {
        for polling in [Polling::Complete, Polling::Opportunistic] {
            let mut options = problem.search_options();
            options.polling = polling;
            let x0 = problem.start(start);
            let j0 = cost(&x0);
            let mut rows = 0;
            let r = PatternSearch::new(options)
                .unwrap()
                .minimize(cost, &x0, &mut |_: &IterationRecord| rows += 1)
                .unwrap();
            assert_eq!(r.stop_reason, StopReason::MeshBelowTolerance);
            assert_eq!(rows, r.history.len());
            assert!(r.best_cost <= j0);
            let t = problem.decode(&r.best_x).unwrap();
            assert_eq!(t.alpha, Some(target_alpha), "{start:?} {polling:?}");
            assert_eq!(t.gamma, Some(target_gamma));
            assert_eq!(r.best_cost, 0.0);
        }
    }
}

#[test]
fn tables_agree_with_the_fuzzy_crate_and_build_its_systems() {
    use stewart_fuzzy::paper::{ALPHA_RANGE, ALPHA_TABLE, GAMMA_RANGE, GAMMA_TABLE, rule_table};
    use stewart_tuning::FuzzySystems;
    assert_eq!(ALPHA_TABLE, PAPER_ALPHA);
    assert_eq!(GAMMA_TABLE, PAPER_GAMMA);
    let both = RuleConsequentProblem::new(System::Both);
    let mut x = both.start(Start::Paper);
    x[7] = 5;
    x[40] = 1;
    let tables = both.decode(&x).unwrap();
    let FuzzySystems { alpha, gamma } = tables.to_systems(ALPHA_RANGE, GAMMA_RANGE).unwrap();
    let (alpha, gamma) = (alpha.unwrap(), gamma.unwrap());
    assert_eq!(rule_table(&alpha), tables.alpha);
    assert_eq!(rule_table(&gamma), tables.gamma);
    let back = RuleTables::from_systems(Some(&alpha), Some(&gamma)).unwrap();
    assert_eq!(both.encode(&back).unwrap(), x);
    let only_gamma = RuleTables::from_systems(None, Some(&gamma)).unwrap();
    assert_eq!(only_gamma.alpha, None);
    assert!(
        RuleConsequentProblem::new(System::Gamma)
            .encode(&only_gamma)
            .is_ok()
    );

    let mut def = alpha.definition().clone();
    def.rules.pop();
    let broken = stewart_fuzzy::Fis::new(def).expect("24 rules are still a valid system");
    assert_eq!(
        RuleTables::from_systems(Some(&broken), None).unwrap_err(),
        TuningError::NotARuleTable { table: "alpha" }
    );
    let mut bad = ALPHA_TABLE;
    bad[0][0] = 0;
    let bad = RuleTables {
        alpha: Some(bad),
        gamma: None,
    };
    assert!(matches!(
        bad.to_systems(ALPHA_RANGE, GAMMA_RANGE).unwrap_err(),
        TuningError::Fuzzy(_)
    ));
}
