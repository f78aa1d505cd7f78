//! Tuning any fuzzy system: the consequent/range encoding of [`FisProblem`], the output-range
//! map against an independent computation, and a mixed integer/continuous pattern search.

use proptest::prelude::*;
use stewart_fuzzy::paper::{self, ALPHA_TABLE, GAMMA_TABLE};
use stewart_fuzzy::{Fis, FisDefinition, MembershipFunction, NamedMf, Rule, Variable};
use stewart_tuning::{
    FisProblem, PatternSearch, RANGE_TICKS_PER_UNIT, RangeBounds, TuningError, with_output_top,
};

/// A 3×3 Mamdani system (N Z P inputs on [−1, 1], L M H output on `range`).
fn three_by_three(range: (f64, f64), consequents: [i32; 9]) -> Fis {
    let tri = |lo: f64, hi: f64, names: [&str; 3]| {
        let h = (hi - lo) / 2.0;
        names
            .iter()
            .enumerate()
            .map(|(k, n)| {
                let c = lo + k as f64 * h;
                NamedMf::new(*n, MembershipFunction::Trimf([c - h, c, c + h]))
            })
            .collect::<Vec<_>>()
    };
    let input = |n: &str| Variable::new(n, (-1.0, 1.0), tri(-1.0, 1.0, ["N", "Z", "P"]));
    let rules = (0..9)
        .map(|k| Rule::and(vec![k / 3 + 1, k % 3 + 1], vec![consequents[k as usize]]))
        .collect();
    Fis::new(FisDefinition {
        inputs: vec![input("e"), input("e_dot")],
        outputs: vec![Variable::new(
            "gamma",
            range,
            tri(range.0, range.1, ["L", "M", "H"]),
        )],
        rules,
        ..FisDefinition::mamdani("gamma")
    })
    .unwrap()
}

const OWN: [i32; 9] = [3, 2, 3, 2, 1, 2, 3, 2, 3];
const GAMMA_BOUNDS: RangeBounds = RangeBounds {
    lower: 20.0,
    upper: 300.0,
    unit: 10.0,
};

#[test]
fn a_3x3_system_is_nine_variables_starting_from_its_own_consequents() {
    let fis = three_by_three((10.0, 90.0), OWN);
    let p = FisProblem::new(vec![("gamma".into(), fis.clone(), None)]).unwrap();
    assert_eq!(p.dimension(), 9);
    assert_eq!(p.shapes(), vec![(9, 3)]);
    assert_eq!(p.lower_bounds(), vec![1; 9]);
    assert_eq!(p.upper_bounds(), vec![3; 9]);
    let start = p.start();
    assert_eq!(start, OWN.map(i64::from).to_vec());
    assert_eq!(p.decode(&start).unwrap(), vec![fis]);
    let o = p.search_options();
    assert_eq!(o.scale, vec![1; 9]);
    assert_eq!(o.mesh_tolerance, 1.0);
    let other = [1, 1, 1, 2, 2, 2, 3, 3, 3];
    let decoded = p.decode(&other.map(i64::from)).unwrap();
    assert_eq!(decoded, vec![three_by_three((10.0, 90.0), other)]);
    assert!(matches!(
        p.decode(&[4; 9]),
        Err(TuningError::StartOutsideBounds { value: 4, .. })
    ));
    assert!(matches!(
        p.decode(&[2; 8]),
        Err(TuningError::StartLengthMismatch { expected: 9, .. })
    ));
}

#[test]
fn a_tuned_range_is_one_more_variable_on_a_grid_through_the_own_top() {
    let fis = three_by_three((10.0, 90.0), OWN);
    let p = FisProblem::new(vec![("gamma".into(), fis, Some(GAMMA_BOUNDS))]).unwrap();
    assert_eq!(p.dimension(), 10);
    let tick = 10.0 / RANGE_TICKS_PER_UNIT as f64;
    // 90 − 20 = 56 ticks of 1.25 down, 300 − 90 = 168 up.
    assert_eq!(p.lower_bounds()[9], -56);
    assert_eq!(p.upper_bounds()[9], 168);
    let o = p.search_options();
    assert_eq!(o.scale[9], RANGE_TICKS_PER_UNIT);
    assert_eq!(o.mesh_tolerance * RANGE_TICKS_PER_UNIT as f64, 1.0);
    assert!(PatternSearch::new(o).is_ok());
    let mut x = p.start();
    assert_eq!(x[9], 0);
    assert_eq!(p.ranges(&x).unwrap(), vec![(10.0, 90.0)]);
    x[9] = 8;
    assert_eq!(p.ranges(&x).unwrap(), vec![(10.0, 90.0 + 8.0 * tick)]);
    let tuned = &p.decode(&x).unwrap()[0];
    assert_eq!(tuned.output_range(0), (10.0, 100.0));
    // The peaks follow the top: L M H at 10, 55, 100.
    let peaks: Vec<f64> = tuned.definition().outputs[0]
        .mfs
        .iter()
        .map(|m| m.mf.params()[1])
        .collect();
    assert_eq!(peaks, vec![10.0, 55.0, 100.0]);
    x[9] = 169;
    assert!(p.decode(&x).is_err());
}

#[test]
fn bad_systems_and_bounds_are_errors_naming_the_system() {
    let mut with_none = three_by_three((10.0, 90.0), OWN).into_definition();
    with_none.rules[4].consequents[0] = 0;
    let fis = Fis::new(with_none).unwrap();
    let e = FisProblem::new(vec![("gamma".into(), fis, None)]).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("gamma") && text.contains("rule 5"), "{text}");
    let fis = three_by_three((10.0, 400.0), OWN);
    let e = FisProblem::new(vec![("gamma".into(), fis, Some(GAMMA_BOUNDS))]).unwrap_err();
    assert!(
        e.to_string().contains("outside the bounds [20, 300]"),
        "{e}"
    );
    assert!(matches!(
        FisProblem::new(vec![]),
        Err(TuningError::EmptyBounds)
    ));
}

#[test]
fn moving_the_top_of_the_paper_systems_gives_the_paper_systems_on_the_new_range() {
    for (name, range, table, top) in [
        ("alpha", paper::ALPHA_RANGE, ALPHA_TABLE, 17.5),
        ("gamma", paper::GAMMA_RANGE, GAMMA_TABLE, 212.5),
    ] {
        let old = paper::gain_system(name, range, &table).unwrap();
        let moved = with_output_top(old.definition(), 0, top).unwrap();
        let want = paper::gain_system(name, (range.0, top), &table).unwrap();
        assert_eq!(moved.outputs[0].range, (range.0, top));
        for (a, b) in moved.outputs[0]
            .mfs
            .iter()
            .zip(&want.definition().outputs[0].mfs)
        {
            for (p, q) in a.mf.params().iter().zip(b.mf.params()) {
                assert!(
                    (p - q).abs() <= 1e-12 * q.abs().max(1.0),
                    "{name}: {p} vs {q}"
                );
            }
        }
    }
}

proptest! {
    /// The moved system's output is the affine image lo + f·(y − lo) of the old output.
    #[test]
    fn the_moved_output_is_the_affine_image_of_the_old(
        e in -1.0f64..1.0, edot in -1.0f64..1.0, top in 12.0f64..250.0
    ) {
        let (lo, old_top) = paper::GAMMA_RANGE;
        let old = paper::gain_system("gamma", (lo, old_top), &GAMMA_TABLE).unwrap();
        let old = old.with_defuzz(stewart_fuzzy::Defuzz::CentroidExact).unwrap();
        let moved = Fis::new(with_output_top(old.definition(), 0, top).unwrap()).unwrap();
        let y = old.evaluate(&[e, edot]).unwrap()[0];
        let z = moved.evaluate(&[e, edot]).unwrap()[0];
        let want = lo + (top - lo) / (old_top - lo) * (y - lo);
        prop_assert!((z - want).abs() <= 1e-9 * want.abs(), "{z} vs {want}");
    }

    /// Every kind of membership function keeps μ′(lo + f·(y − lo)) = μ(y).
    #[test]
    fn every_membership_kind_follows_the_map(y in 0.0f64..20.0, top in 3.0f64..40.0) {
        let lo = 1.0;
        let kinds = [
            MembershipFunction::Trimf([0.0, 4.0, 8.0]),
            MembershipFunction::Trapmf([0.0, 2.0, 5.0, 9.0]),
            MembershipFunction::Gaussmf([1.5, 4.0]),
            MembershipFunction::Gauss2mf([1.0, 3.0, 2.0, 6.0]),
            MembershipFunction::Gbellmf([2.0, 3.0, 5.0]),
            MembershipFunction::Sigmf([1.5, 4.0]),
            MembershipFunction::Dsigmf([2.0, 3.0, 1.0, 7.0]),
            MembershipFunction::Psigmf([2.0, 3.0, -1.0, 7.0]),
            MembershipFunction::Smf([2.0, 6.0]),
            MembershipFunction::Zmf([2.0, 6.0]),
            MembershipFunction::Pimf([1.0, 3.0, 5.0, 8.0]),
        ];
        let f = (top - lo) / (9.0 - lo);
        for mf in kinds {
            let def = FisDefinition {
                outputs: vec![Variable::new("g", (lo, 9.0), vec![NamedMf::new("A", mf.clone())])],
                ..FisDefinition::mamdani("g")
            };
            let moved = with_output_top(&def, 0, top).unwrap();
            let m = &moved.outputs[0].mfs[0].mf;
            let (a, b) = (mf.eval(y), m.eval(lo + f * (y - lo)));
            prop_assert!((a - b).abs() <= 1e-9, "{}: {a} vs {b}", mf.kind());
        }
    }
}

#[test]
fn a_mixed_search_finds_integer_consequents_and_a_top_within_one_tick() {
    let fis = three_by_three((10.0, 90.0), OWN);
    let p = FisProblem::new(vec![("gamma".into(), fis, Some(GAMMA_BOUNDS))]).unwrap();
    let tick = 10.0 / RANGE_TICKS_PER_UNIT as f64;
    // A stand-in cost: consequents want 2, the top wants 137.3 (not on the grid).
    let cost = |x: &[i64]| {
        let top = 90.0 + x[9] as f64 * tick;
        x[..9]
            .iter()
            .map(|&c| ((c - 2) * (c - 2)) as f64)
            .sum::<f64>()
            + ((top - 137.3) / 10.0).powi(2)
    };
    let search = PatternSearch::new(p.search_options()).unwrap();
    let r = search.minimize(cost, &p.start(), &mut |_| {}).unwrap();
    assert_eq!(&r.best_x[..9], &[2; 9]);
    let top = p.ranges(&r.best_x).unwrap()[0].1;
    assert!((top - 137.3).abs() <= tick / 2.0, "top {top}");
    assert!(
        r.history
            .windows(2)
            .all(|w| w[1].best_cost <= w[0].best_cost)
    );
}
