//! The generated-system strategies (the "any valid fuzzy system" of the property tests) draw
//! every part they are built from: operators, aggregations, defuzzifications, rules. A
//! strategy that dropped one (and fell back to the default) would still give valid systems,
//! and the properties over it would pass while testing fewer systems (survivors of `cargo
//! mutants`, see MUTANTS.md).

use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::TestRunner;
use std::collections::BTreeSet;
use stewart_fuzzy::strategies::{mamdani_system, piecewise_linear_mamdani_system, sugeno_system};
use stewart_fuzzy::{Fis, FisKind};

/// The distinct values (by their Debug form) of each part over `n` draws.
fn census(strategy: impl Strategy<Value = Fis>, n: usize) -> [BTreeSet<String>; 6] {
    let mut runner = TestRunner::deterministic();
    let mut seen: [BTreeSet<String>; 6] = Default::default();
    for _ in 0..n {
        let fis = strategy.new_tree(&mut runner).unwrap().current();
        let d = fis.definition();
        assert!(!d.rules.is_empty() && !d.inputs.is_empty() && !d.outputs.is_empty());
        for (k, v) in [
            format!("{:?}", d.kind),
            format!("{:?}", d.and_method),
            format!("{:?}", d.or_method),
            format!("{:?}", d.implication),
            format!("{:?}", d.aggregation),
            format!("{:?}", d.defuzz),
        ]
        .into_iter()
        .enumerate()
        {
            seen[k].insert(v);
        }
    }
    seen
}

#[test]
fn generated_systems_vary_every_method() {
    let n = 300;
    for (name, seen, kind) in [
        (
            "mamdani_system",
            census(mamdani_system(), n),
            FisKind::Mamdani,
        ),
        (
            "piecewise_linear_mamdani_system",
            census(piecewise_linear_mamdani_system(), n),
            FisKind::Mamdani,
        ),
        ("sugeno_system", census(sugeno_system(), n), FisKind::Sugeno),
    ] {
        assert_eq!(seen[0], BTreeSet::from([format!("{kind:?}")]), "{name}");
        for (k, part) in ["AND", "OR", "implication"].iter().enumerate() {
            assert!(
                seen[k + 1].len() >= 2,
                "{name}: {part} always {:?}",
                seen[k + 1]
            );
        }
        if name == "piecewise_linear_mamdani_system" {
            // Documented: the exact centroid only.
            assert_eq!(
                seen[5],
                BTreeSet::from(["CentroidExact".to_string()]),
                "{name}"
            );
        } else {
            assert!(
                seen[5].len() >= 2,
                "{name}: defuzzification always {:?}",
                seen[5]
            );
        }
        if kind == FisKind::Mamdani {
            assert!(
                seen[4].len() >= 2,
                "{name}: aggregation always {:?}",
                seen[4]
            );
        }
    }
}
