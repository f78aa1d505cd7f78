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

/// The membership-function strategies place every point parameter of a trimf, trapmf or pimf
/// within a quarter of the range beyond either end, and reach past the range on both sides
/// (2000 draws on [0, 2]: points in [−0.5, 2.5]).
#[test]
fn membership_functions_stay_near_their_range() {
    use stewart_fuzzy::MembershipFunction as M;
    use stewart_fuzzy::strategies::{membership_function, piecewise_linear_mf};
    let mut runner = TestRunner::deterministic();
    for strategy in [
        membership_function((0.0, 2.0)).boxed(),
        piecewise_linear_mf((0.0, 2.0)).boxed(),
    ] {
        let (mut least, mut most) = (f64::INFINITY, f64::NEG_INFINITY);
        for _ in 0..2000 {
            let points: Vec<f64> = match strategy.new_tree(&mut runner).unwrap().current() {
                M::Trimf(p) => p.to_vec(),
                M::Trapmf(p) | M::Pimf(p) => p.to_vec(),
                _ => continue,
            };
            for p in points {
                assert!((-0.5..=2.5).contains(&p), "{p}");
                least = least.min(p);
                most = most.max(p);
            }
        }
        assert!(least < -0.4 && most > 2.4, "[{least}, {most}]");
    }
}
