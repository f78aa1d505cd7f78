//! Properties: fast path = general path, write → read round trips, outputs in range,
//! positivity of the paper's gains, MATLAB edge cases, and the sampled-vs-exact centroid bound.

use proptest::prelude::*;
use stewart_fuzzy::strategies::{
    inputs_in_range, mamdani_system, paper_inputs, partition_mamdani_system,
    piecewise_linear_mamdani_system, sugeno_system,
};
use stewart_fuzzy::{Defuzz, Fis, FisKind, FuzzyError, FuzzyInferenceSystem, paper};

fn gamma() -> Fis {
    paper::gamma_system(paper::GAMMA_RANGE, &paper::GAMMA_TABLE).unwrap()
}

fn alpha() -> Fis {
    paper::alpha_system(paper::ALPHA_RANGE, &paper::ALPHA_TABLE).unwrap()
}

fn both(fis: &Fis, x: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut s = fis.new_scratch();
    let mut fast = vec![0.0; fis.num_outputs()];
    let mut general = vec![0.0; fis.num_outputs()];
    fis.evaluate_into(x, &mut fast, &mut s).unwrap();
    fis.evaluate_general_into(x, &mut general, &mut s).unwrap();
    (fast, general)
}

/// A system and a point inside its input ranges.
fn with_point(sys: impl Strategy<Value = Fis>) -> impl Strategy<Value = (Fis, Vec<f64>)> {
    sys.prop_flat_map(|f| {
        let x = inputs_in_range(&f);
        (Just(f), x)
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn grid_fast_path_equals_general_path((fis, x) in with_point(partition_mamdani_system())) {
        prop_assert!(fis.uses_grid_fast_path());
        let (fast, general) = both(&fis, &x);
        for (a, b) in fast.iter().zip(&general) {
            prop_assert!((a - b).abs() <= 1e-9, "fast {a} general {b}");
        }
    }

    #[test]
    fn fast_path_equals_general_path_on_any_system((fis, x) in with_point(prop_oneof![mamdani_system(), sugeno_system()])) {
        let (fast, general) = both(&fis, &x);
        for (a, b) in fast.iter().zip(&general) {
            prop_assert!((a - b).abs() <= 1e-9, "fast {a} general {b}");
        }
    }

    #[test]
    fn write_read_round_trips((fis, x) in with_point(prop_oneof![
        mamdani_system(), sugeno_system(), partition_mamdani_system(), piecewise_linear_mamdani_system()
    ])) {
        let text = fis.to_fis_string();
        let again = Fis::from_fis_str(&text).unwrap();
        prop_assert_eq!(again.definition(), fis.definition());
        prop_assert_eq!(again.to_fis_string(), text);
        let (a, b) = (fis.evaluate(&x).unwrap(), again.evaluate(&x).unwrap());
        prop_assert_eq!(a, b);
    }

    #[test]
    fn mamdani_outputs_lie_in_their_ranges(
        (fis, x) in with_point(prop_oneof![mamdani_system(), partition_mamdani_system(), piecewise_linear_mamdani_system()]),
        far in prop::collection::vec(-1e9..1e9f64, 3),
    ) {
        for point in [x.clone(), far[..x.len()].to_vec()] {
            let out = fis.evaluate(&point).unwrap();
            for (v, var) in out.iter().zip(fis.outputs()) {
                prop_assert!(v.is_finite());
                prop_assert!(*v >= var.range.0 - 1e-9 && *v <= var.range.1 + 1e-9, "{v} outside {:?}", var.range);
            }
        }
    }

    #[test]
    fn sugeno_wtaver_of_constants_lies_between_them((fis, x) in with_point(sugeno_system())) {
        let consts: Option<Vec<f64>> = fis.outputs()[0].mfs.iter().map(|m| match m.mf {
            stewart_fuzzy::MembershipFunction::Constant(c) => Some(c),
            _ => None,
        }).collect();
        if let (Some(c), Defuzz::WtAver) = (consts, fis.defuzz()) {
            let y = fis.evaluate(&x).unwrap()[0];
            let (lo, hi) = fis.output_range(0);
            let mid = 0.5 * (lo + hi);
            let min = c.iter().copied().fold(mid, f64::min);
            let max = c.iter().copied().fold(mid, f64::max);
            prop_assert!(y >= min - 1e-9 && y <= max + 1e-9);
        }
    }

    #[test]
    fn paper_gains_are_strictly_positive(x in paper_inputs()) {
        for fis in [gamma(), alpha()] {
            let (lo, hi) = fis.output_range(0);
            for d in [Defuzz::default(), Defuzz::CentroidExact, Defuzz::Centroid { points: 11 }] {
                let f = fis.clone().with_defuzz(d).unwrap();
                let y = f.evaluate(&x).unwrap()[0];
                prop_assert!(y > 0.0 && y >= lo && y <= hi, "{} {d}: {y} at {x:?}", f.name());
            }
        }
    }

    #[test]
    fn inputs_are_clamped_to_their_ranges(x in paper_inputs()) {
        let g = gamma();
        let clamped = [x[0].clamp(-1.0, 1.0), x[1].clamp(-1.0, 1.0)];
        prop_assert_eq!(g.evaluate(&x).unwrap(), g.evaluate(&clamped).unwrap());
    }

    /// Sampled (N points) vs exact centroid, with the bound derived in `sampling_bound`.
    #[test]
    fn exact_and_sampled_centroids_agree_within_the_sampling_bound(x in paper_inputs()) {
        for fis in [gamma(), alpha()] {
            let sampled = fis.evaluate(&x).unwrap()[0];
            let exact = fis.clone().with_defuzz(Defuzz::CentroidExact).unwrap().evaluate(&x).unwrap()[0];
            let bound = paper_bound(&fis, &x, exact);
            prop_assert!((sampled - exact).abs() <= bound, "sampled {sampled} exact {exact} bound {bound}");
            // Refining the grid converges to the exact value at the rate of the bound.
            let fine = fis.clone().with_defuzz(Defuzz::Centroid { points: 20001 }).unwrap();
            let fine_v = fine.evaluate(&x).unwrap()[0];
            let fine_bound = paper_bound(&fine, &x, exact);
            prop_assert!(fine_bound < bound / 50.0);
            prop_assert!((fine_v - exact).abs() <= fine_bound, "N=20001: {fine_v} exact {exact} bound {fine_bound}");
        }
    }

    #[test]
    fn exact_centroid_is_the_limit_of_sampled_ones((fis, x) in with_point(piecewise_linear_mamdani_system())) {
        let exact = fis.evaluate(&x).unwrap();
        let fine = fis.clone().with_defuzz(Defuzz::Centroid { points: stewart_fuzzy::limits::MAX_POINTS }).unwrap();
        let sampled = fine.evaluate(&x).unwrap();
        for j in 0..fis.num_outputs() {
            let bound = generic_bound(&fine, &x, j, exact[j]);
            prop_assert!((sampled[j] - exact[j]).abs() <= bound, "output {j}: sampled {} exact {} bound {bound}", sampled[j], exact[j]);
        }
    }
}

/// Sampling error of MATLAB's discrete centroid c_N = Σμₖxₖ/Σμₖ against c = ∫xμ/∫μ.
///
/// With h the sample spacing and f(x) = (x − c)μ(x) (so ∫f = 0):
///   c_N − c = h Σ f(xₖ) / S₀,  S₀ = h Σ μₖ,
///   h Σ f(xₖ) = T_h[f] + (h/2)(f(lo) + f(hi))   (T_h = composite trapezoid rule),
///   |T_h[f] − ∫f| ≤ (h²/8)·TV(f′)              (Peano kernel of the trapezoid, |K| ≤ h²/8),
///   TV(f′) ≤ 2·TV(μ) + R·TV(μ′)                 (f′ = μ + (x − c)μ′, R = hi − lo).
/// Hence |c_N − c| ≤ [(h²/8)(2 TV(μ) + R TV(μ′)) + (h/2)(|lo − c|μ(lo) + |hi − c|μ(hi))] / S₀.
fn sampling_bound(fis: &Fis, x: &[f64], j: usize, c: f64, tv_mu: f64, tv_dmu: f64) -> f64 {
    let (xs, mu) = fis.aggregated_set(x, j).unwrap();
    let (lo, hi) = fis.output_range(j);
    let h = (hi - lo) / (xs.len() - 1) as f64;
    let s0 = h * mu.iter().sum::<f64>();
    if s0 == 0.0 {
        // Nothing fired on the samples: both give the midpoint, or the exact set is a sliver
        // between samples (then no sampling bound holds; report it so the caller sees it).
        return if (c - 0.5 * (lo + hi)).abs() < 1e-12 {
            1e-12
        } else {
            f64::NAN
        };
    }
    let n = mu.len() - 1;
    let num = h * h / 8.0 * (2.0 * tv_mu + (hi - lo) * tv_dmu)
        + h / 2.0 * ((lo - c).abs() * mu[0] + (hi - c).abs() * mu[n]);
    num / s0 + 1e-9
}

/// The bound for the paper's systems: μ is the max of ≤ 5 clipped triangles of half-width
/// w = R/4, so TV(μ) ≤ 5·2, and μ′ ∈ {0, ±1/w} jumps by ≤ 2/w at ≤ 17 kinks inside the range
/// (3 interior vertices, ≤ 2 clip points per set, ≤ 1 crossing per interval of 4): TV(μ′) ≤ 34/w.
fn paper_bound(fis: &Fis, x: &[f64], c: f64) -> f64 {
    let (lo, hi) = fis.output_range(0);
    let w = (hi - lo) / 4.0;
    sampling_bound(fis, x, 0, c, 10.0, 34.0 / w)
}

/// A cruder a-priori version for any piecewise-linear system: every rule's implied set is a
/// clipped/scaled trapezoid or triangle (or its complement), TV ≤ 2 each; slopes add up to at
/// most L = Σ max slopes; kinks: ≤ 6 per set plus ≤ S² crossings per base interval.
fn generic_bound(fis: &Fis, x: &[f64], j: usize, c: f64) -> f64 {
    let out = &fis.outputs()[j];
    let slope = |m: &stewart_fuzzy::MembershipFunction| {
        let v = m.vertices();
        v.windows(2)
            .filter(|w| w[1] > w[0])
            .map(|w| 1.0 / (w[1] - w[0]))
            .fold(0.0, f64::max)
    };
    let mut l = 0.0;
    let mut s = 0.0;
    for r in fis.rules() {
        let k = r.consequents[j];
        if k != 0 {
            l += slope(&out.mfs[k.unsigned_abs() as usize - 1].mf);
            s += 1.0;
        }
    }
    let intervals = 1.0 + 4.0 * out.mfs.len() as f64;
    let kinks = 6.0 * s + intervals * s * s;
    sampling_bound(fis, x, j, c, 2.0 * s, 2.0 * l * kinks)
}

#[test]
fn nothing_firing_gives_the_midpoint() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/paper_gamma.fis"
    ))
    .unwrap();
    // Keep only the rules of the NB row: nothing fires for e >= -0.5.
    let mut lines: Vec<&str> = text.lines().collect();
    let start = lines.iter().position(|l| l.starts_with("[Rules]")).unwrap();
    lines.truncate(start + 6);
    let text = lines.join("\n").replace("NumRules=25", "NumRules=5");
    for d in [
        Defuzz::default(),
        Defuzz::CentroidExact,
        Defuzz::Mom { points: 101 },
        Defuzz::Bisector { points: 101 },
    ] {
        let fis = Fis::from_fis_str(&text).unwrap().with_defuzz(d).unwrap();
        assert_eq!(fis.evaluate(&[0.0, 0.3]).unwrap(), vec![50.0], "{d}");
        assert!(fis.evaluate(&[-0.9, 0.3]).unwrap()[0] != 50.0);
    }
}

#[test]
fn non_finite_inputs_are_errors() {
    let g = gamma();
    let mut s = g.new_scratch();
    let mut out = [0.0];
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(
            g.evaluate_into(&[0.0, bad], &mut out, &mut s),
            Err(FuzzyError::NonFiniteInput { index: 1, .. })
        ));
        assert!(matches!(
            g.evaluate_into(&[bad, 0.0], &mut out, &mut s),
            Err(FuzzyError::NonFiniteInput { index: 0, .. })
        ));
    }
    assert!(matches!(
        g.evaluate_into(&[0.0], &mut out, &mut s),
        Err(FuzzyError::InputCount {
            expected: 2,
            got: 1
        })
    ));
    assert!(matches!(
        g.evaluate_into(&[0.0, 0.0], &mut [0.0; 2], &mut s),
        Err(FuzzyError::OutputCount {
            expected: 1,
            got: 2
        })
    ));
}

#[test]
fn exact_centroid_of_one_full_triangle_is_its_centre_of_mass() {
    // At (e, ė) = (Z, Z) only rule (3,3) fires at strength 1: Γ's consequent S = trimf [10 30 50]
    // unclipped, whose centroid is exactly 30; α's M = [3 5 7] gives 5.
    let g = gamma().with_defuzz(Defuzz::CentroidExact).unwrap();
    assert!((g.evaluate(&[0.0, 0.0]).unwrap()[0] - 30.0).abs() < 1e-12);
    // At (NB, NS) Γ fires VS = [-10 10 30] at 1 on [10, 90]: the right half-triangle on [10, 30],
    // centroid 10 + 20/3.
    assert!((g.evaluate(&[-1.0, -0.5]).unwrap()[0] - (10.0 + 20.0 / 3.0)).abs() < 1e-12);
    // Sampled MATLAB value of the same: Σμx/Σμ over 101 points of spacing 0.8.
    let s = gamma();
    let (num, den) = (0..=25).fold((0.0, 0.0), |(n, d), k| {
        let x = 10.0 + 0.8 * k as f64;
        let mu = (30.0 - x) / 20.0;
        (n + mu * x, d + mu)
    });
    assert!((s.evaluate(&[-1.0, -0.5]).unwrap()[0] - num / den).abs() < 1e-12);
}

#[test]
fn exact_centroid_handles_clipping_and_crossings() {
    // e = 0.25 is halfway between Z and PS, ė = 0 at Z: rules (Z,Z) → S at 0.5 and (PS,Z) → S at 0.5
    // for Γ, so one S set clipped at 0.5: a symmetric trapezoid around 30 → centroid 30.
    let g = gamma().with_defuzz(Defuzz::CentroidExact).unwrap();
    assert!((g.evaluate(&[0.25, 0.0]).unwrap()[0] - 30.0).abs() < 1e-12);
    // e = -0.25, ė = 0: (NS,Z) → S and (Z,Z) → S, both 0.5 → 30 again; (e, ė) = (0, 0.25):
    // (Z,Z) → S at 0.5 and (Z,PS) → B at 0.5: two trapezoids of equal area centred at 30 and 70.
    assert!((g.evaluate(&[0.0, 0.25]).unwrap()[0] - 50.0).abs() < 1e-12);
    // Unequal clip levels of S (at 0.75) and B (at 0.25); the sets don't overlap above 0.25 between
    // 30 and 70 except where the S-fall and B-rise cross at x = 50, μ = 0: integrate by hand.
    let area = |l: f64| 40.0 * l - 20.0 * l * l; // trapezoid of a base-40 height-1 triangle clipped at l
    let expect = (30.0 * area(0.75) + 70.0 * area(0.25)) / (area(0.75) + area(0.25));
    assert!((g.evaluate(&[0.0, 0.125]).unwrap()[0] - expect).abs() < 1e-12);
}

#[test]
fn kinds_and_defuzz_are_checked() {
    let g = gamma();
    assert!(g.clone().with_defuzz(Defuzz::WtAver).is_err());
    assert!(
        g.clone()
            .with_defuzz(Defuzz::Centroid { points: 1 })
            .is_err()
    );
    let s = Fis::read_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/general_sugeno.fis"
    )))
    .unwrap();
    assert_eq!(s.kind(), FisKind::Sugeno);
    assert!(s.clone().with_defuzz(Defuzz::default()).is_err());
    let m = Fis::read_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/general_mamdani.fis"
    )))
    .unwrap();
    assert!(matches!(
        m.clone().with_defuzz(Defuzz::CentroidExact),
        Err(FuzzyError::IncompatibleDefuzz { .. })
    ));
}
