//! Properties of the generalised pattern search.

use std::collections::HashSet;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use proptest::prelude::*;
use stewart_tuning::{
    IterationRecord, PatternSearch, PatternSearchOptions, Polling, SearchResult, StopReason,
    TuningError, write_history_csv,
};

fn no_observer() -> impl FnMut(&IterationRecord) {
    |_: &IterationRecord| {}
}

fn search(options: PatternSearchOptions) -> PatternSearch {
    PatternSearch::new(options).expect("valid options")
}

/// Σ wᵢ (xᵢ − cᵢ)², minimised over the box by clamp(c).
fn separable(weights: &[f64], centre: &[i64]) -> impl Fn(&[i64]) -> f64 + Sync {
    let weights = weights.to_vec();
    let centre = centre.to_vec();
    move |x: &[i64]| {
        x.iter()
            .zip(&centre)
            .zip(&weights)
            .map(|((&xi, &ci), &w)| w * ((xi - ci) as f64).powi(2))
            .sum()
    }
}

/// A chained Rosenbrock-like curved valley Σ (3 − xᵢ)² + ¼(xᵢ₊₁ − xᵢ²/3)², minimum 0 at (3, …, 3).
fn valley(x: &[i64]) -> f64 {
    x.windows(2)
        .map(|w| {
            let (a, b) = (w[0] as f64, w[1] as f64);
            (3.0 - a).powi(2) + 0.25 * (b - a * a / 3.0).powi(2)
        })
        .sum()
}

/// Every lattice point of the box `[lo, up]^n`, in lexicographic order.
fn lattice(n: usize, lo: i64, up: i64) -> Vec<Vec<i64>> {
    let mut points = vec![vec![]];
    for _ in 0..n {
        points = points
            .into_iter()
            .flat_map(|p| {
                (lo..=up).map(move |v| {
                    let mut q = p.clone();
                    q.push(v);
                    q
                })
            })
            .collect();
    }
    points
}

/// Whether no ±1 coordinate neighbour inside `[lo, up]` has a strictly lower cost.
fn is_unit_local_minimum(
    f: &dyn Fn(&[i64]) -> f64,
    x: &[i64],
    lower: &[i64],
    upper: &[i64],
) -> bool {
    let fx = f(x);
    (0..x.len()).all(|i| {
        [-1i64, 1].iter().all(|&s| {
            let mut y = x.to_vec();
            y[i] += s;
            y[i] < lower[i] || y[i] > upper[i] || f(&y) >= fx
        })
    })
}

fn assert_same_run(a: &SearchResult, b: &SearchResult) {
    assert_eq!(a.best_x, b.best_x);
    assert_eq!(a.best_cost.to_bits(), b.best_cost.to_bits());
    assert_eq!(a.evaluations, b.evaluations);
    assert_eq!(a.iterations, b.iterations);
    assert_eq!(a.stop_reason, b.stop_reason);
    assert_eq!(a.history, b.history);
}

#[test]
fn finds_the_optimum_of_separable_quadratics_from_several_starts() {
    let lower = vec![-20, -20, -20, 0, -5];
    let upper = vec![20, 20, 20, 30, 5];
    let weights = [1.0, 2.5, 0.3, 1.0, 7.0];
    let centre = [7, -13, 0, 19, -4];
    let f = separable(&weights, &centre);
    let starts = [
        vec![0, 0, 0, 0, 0],
        vec![-20, 20, -20, 30, 5],
        vec![20, -20, 20, 0, -5],
        vec![3, 3, -7, 11, 1],
    ];
    for polling in [Polling::Complete, Polling::Opportunistic] {
        for mesh in [1, 2, 5] {
            for x0 in &starts {
                let mut options = PatternSearchOptions::new(lower.clone(), upper.clone());
                options.polling = polling;
                options.initial_mesh_size = mesh;
                let r = search(options)
                    .minimize(&f, x0, &mut no_observer())
                    .unwrap();
                assert_eq!(r.best_x, centre, "{polling:?} mesh {mesh} from {x0:?}");
                assert_eq!(r.best_cost, 0.0);
                assert_eq!(r.stop_reason, StopReason::MeshBelowTolerance);
            }
        }
    }
}

#[test]
fn a_centre_outside_the_box_gives_its_projection() {
    let lower = vec![0, 0, -3];
    let upper = vec![10, 4, 3];
    let f = separable(&[1.0, 1.0, 1.0], &[25, -9, 2]);
    let mut options = PatternSearchOptions::new(lower, upper);
    options.initial_mesh_size = 4;
    let r = search(options)
        .minimize(&f, &[5, 2, 0], &mut no_observer())
        .unwrap();
    assert_eq!(r.best_x, vec![10, 0, 2]);
    assert_eq!(r.best_cost, 225.0 + 81.0);
}

#[test]
fn the_valley_has_a_single_unit_local_minimum_so_the_search_must_reach_it() {
    // Check the premise by brute force: on this lattice, (3,3,3) is the only point without a
    // strictly better ±1 neighbour, so any correct GPS run ends there.
    let (lo, up) = (-8, 8);
    let lower = vec![lo; 3];
    let upper = vec![up; 3];
    let minima: Vec<Vec<i64>> = lattice(3, lo, up)
        .into_iter()
        .filter(|x| is_unit_local_minimum(&valley, x, &lower, &upper))
        .collect();
    assert_eq!(minima, vec![vec![3, 3, 3]]);
}

#[test]
fn finds_the_optimum_of_a_rosenbrock_like_valley_from_several_starts() {
    for n in [2, 3, 4] {
        let lower = vec![-8; n];
        let upper = vec![8; n];
        let starts = [
            vec![-8; n],
            vec![8; n],
            vec![0; n],
            (0..n as i64).map(|i| 5 - 3 * i).collect(),
        ];
        for polling in [Polling::Complete, Polling::Opportunistic] {
            for x0 in &starts {
                let mut options = PatternSearchOptions::new(lower.clone(), upper.clone());
                options.polling = polling;
                options.initial_mesh_size = 2;
                let r = search(options)
                    .minimize(valley, x0, &mut no_observer())
                    .unwrap();
                assert_eq!(r.best_x, vec![3; n], "n {n}, {polling:?}, from {x0:?}");
                assert!(r.best_cost.abs() < 1e-12);
            }
        }
    }
}

#[test]
fn the_trace_of_a_one_dimensional_search_is_the_gps_one() {
    // f = (x − 1)², x0 = 0, mesh 1, complete polling, poll order +e, −e:
    // it 1: polls 1, −1 → moves to 1, mesh 2; it 2: polls 3, −1 (cached) → fails, mesh 1;
    // it 3: polls 2, 0 (cached) → fails, mesh 0.5 → stop. Distinct points 0, 1, −1, 3, 2.
    let calls = AtomicUsize::new(0);
    let f = |x: &[i64]| {
        calls.fetch_add(1, Ordering::SeqCst);
        ((x[0] - 1) as f64).powi(2)
    };
    let mut options = PatternSearchOptions::new(vec![-10], vec![10]);
    options.polling = Polling::Complete;
    let mut seen = Vec::new();
    let r = search(options)
        .minimize(f, &[0], &mut |rec: &IterationRecord| seen.push(rec.clone()))
        .unwrap();
    assert_eq!(r.best_x, vec![1]);
    assert_eq!(r.evaluations, 5);
    assert_eq!(calls.load(Ordering::SeqCst), 5);
    assert_eq!(r.iterations, 3);
    let evals: Vec<usize> = r.history.iter().map(|h| h.evaluations).collect();
    let meshes: Vec<f64> = r.history.iter().map(|h| h.mesh_size).collect();
    let costs: Vec<f64> = r.history.iter().map(|h| h.best_cost).collect();
    assert_eq!(evals, vec![1, 3, 4, 5]);
    assert_eq!(meshes, vec![1.0, 2.0, 1.0, 0.5]);
    assert_eq!(costs, vec![1.0, 0.0, 0.0, 0.0]);
    assert_eq!(
        seen, r.history,
        "the observer sees every history row, iteration 0 first"
    );
    assert_eq!(
        seen.iter().map(|h| h.iteration).collect::<Vec<_>>(),
        vec![0, 1, 2, 3]
    );
}

#[test]
fn the_cache_evaluates_every_point_once() {
    for polling in [Polling::Complete, Polling::Opportunistic] {
        let points = Mutex::new(Vec::new());
        let f = |x: &[i64]| {
            points.lock().unwrap().push(x.to_vec());
            valley(x)
        };
        let mut options = PatternSearchOptions::new(vec![-8; 3], vec![8; 3]);
        options.polling = polling;
        options.initial_mesh_size = 4;
        let r = search(options)
            .minimize(f, &[-8, 8, -8], &mut no_observer())
            .unwrap();
        let points = points.into_inner().unwrap();
        let distinct: HashSet<Vec<i64>> = points.iter().cloned().collect();
        assert_eq!(
            points.len(),
            distinct.len(),
            "{polling:?}: a point was evaluated twice"
        );
        assert_eq!(r.evaluations, points.len());
    }
}

#[test]
fn ties_are_broken_by_poll_order() {
    // Start (0,0) cost 1. Neighbours in poll order: +e1 (1,0) 0.5, +e2 (0,1) −1,
    // −e1 (−1,0) −1, −e2 (0,−1) −1. Complete polling takes the best, the first of the tied
    // (0,1); opportunistic takes the first improvement, (1,0), whatever the batch size.
    let f = |x: &[i64]| match (x[0], x[1]) {
        (0, 0) => 1.0,
        (1, 0) => 0.5,
        (0, 1) | (-1, 0) | (0, -1) => -1.0,
        _ => 10.0,
    };
    let run = |polling, batch_size, parallel| {
        let mut options = PatternSearchOptions::new(vec![-5, -5], vec![5, 5]);
        options.polling = polling;
        options.batch_size = batch_size;
        options.parallel = parallel;
        options.max_iterations = 1;
        search(options)
            .minimize(f, &[0, 0], &mut no_observer())
            .unwrap()
    };
    for parallel in [false, true] {
        let r = run(Polling::Complete, 1, parallel);
        assert_eq!(r.best_x, vec![0, 1]);
        assert_eq!(r.best_cost, -1.0);
        assert_eq!(r.evaluations, 5);
        for batch in [1, 2, 3, 4, 8] {
            let r = run(Polling::Opportunistic, batch, parallel);
            assert_eq!(r.best_x, vec![1, 0], "batch {batch}");
            assert_eq!(r.best_cost, 0.5);
            // The whole first batch is evaluated even though its first point already improves.
            assert_eq!(r.evaluations, 1 + batch.min(4));
        }
    }
    // With all four neighbours tied, complete polling takes +e1, the first in poll order.
    let flat = |x: &[i64]| if x == [0, 0] { 1.0 } else { 0.0 };
    let mut options = PatternSearchOptions::new(vec![-5, -5], vec![5, 5]);
    options.polling = Polling::Complete;
    options.max_iterations = 1;
    let r = search(options)
        .minimize(flat, &[0, 0], &mut no_observer())
        .unwrap();
    assert_eq!(r.best_x, vec![1, 0]);
}

#[test]
fn results_are_identical_with_one_and_two_threads() {
    // A cost with many exact ties (integer valued) and a valley, in 6 dimensions.
    let f = |x: &[i64]| {
        let ties: i64 = x.iter().map(|v| (v - 2).abs() / 2).sum();
        ties as f64 + valley(x)
    };
    for polling in [Polling::Complete, Polling::Opportunistic] {
        for batch_size in [1, 3, 4] {
            let run = |threads: usize, parallel: bool| {
                let mut options = PatternSearchOptions::new(vec![-8; 6], vec![8; 6]);
                options.polling = polling;
                options.batch_size = batch_size;
                options.initial_mesh_size = 4;
                options.parallel = parallel;
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap()
                    .install(|| {
                        search(options)
                            .minimize(f, &[-8, 7, 0, 5, -3, 8], &mut no_observer())
                            .unwrap()
                    })
            };
            let one = run(1, true);
            let two = run(2, true);
            let sequential = run(2, false);
            assert!(one.iterations > 3);
            assert_same_run(&one, &two);
            assert_same_run(&one, &sequential);
        }
    }
}

#[test]
fn never_evaluates_outside_the_bounds() {
    // The unconstrained optimum is far outside, the mesh large: most poll points are infeasible.
    let lower = vec![-2, 0, 5];
    let upper = vec![3, 0, 9];
    for polling in [Polling::Complete, Polling::Opportunistic] {
        let points = Mutex::new(Vec::new());
        let g = separable(&[1.0, 1.0, 1.0], &[-100, 50, 100]);
        let f = |x: &[i64]| {
            points.lock().unwrap().push(x.to_vec());
            g(x)
        };
        let mut options = PatternSearchOptions::new(lower.clone(), upper.clone());
        options.polling = polling;
        options.initial_mesh_size = 16;
        let r = search(options)
            .minimize(f, &[0, 0, 7], &mut no_observer())
            .unwrap();
        assert_eq!(r.best_x, vec![-2, 0, 9]);
        for p in points.into_inner().unwrap() {
            for i in 0..3 {
                assert!(lower[i] <= p[i] && p[i] <= upper[i], "evaluated {p:?}");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// On random boxes, starts and quadratics: every evaluated point is inside the box, the
    /// result is a ±1 local minimum (the GPS stopping guarantee), and the cost never rises.
    #[test]
    fn random_boxes_stay_inside_and_end_at_a_unit_local_minimum(
        spec in proptest::collection::vec((-50i64..50, 0i64..40, 0.0f64..1.0, -80i64..80, 0.1f64..5.0), 1..6),
        mesh in 1i64..9,
        complete in any::<bool>(),
        batch_size in 1usize..6,
    ) {
        let lower: Vec<i64> = spec.iter().map(|s| s.0).collect();
        let upper: Vec<i64> = spec.iter().map(|s| s.0 + s.1).collect();
        let x0: Vec<i64> = spec.iter().map(|s| s.0 + (s.1 as f64 * s.2).floor() as i64).collect();
        let centre: Vec<i64> = spec.iter().map(|s| s.3).collect();
        let weights: Vec<f64> = spec.iter().map(|s| s.4).collect();
        let g = separable(&weights, &centre);
        let points = Mutex::new(Vec::new());
        let f = |x: &[i64]| {
            points.lock().unwrap().push(x.to_vec());
            g(x)
        };
        let mut options = PatternSearchOptions::new(lower.clone(), upper.clone());
        options.initial_mesh_size = mesh;
        options.batch_size = batch_size;
        options.polling = if complete { Polling::Complete } else { Polling::Opportunistic };
        let r = search(options).minimize(f, &x0, &mut no_observer()).unwrap();
        for p in points.into_inner().unwrap() {
            for i in 0..p.len() {
                prop_assert!(lower[i] <= p[i] && p[i] <= upper[i]);
            }
        }
        prop_assert_eq!(r.stop_reason, StopReason::MeshBelowTolerance);
        prop_assert!(is_unit_local_minimum(&g, &r.best_x, &lower, &upper));
        // Separable convex: the unit local minimum is the projection of the centre.
        let projected: Vec<i64> = centre.iter().zip(&lower).zip(&upper).map(|((&c, &l), &u)| c.clamp(l, u)).collect();
        prop_assert_eq!(&r.best_x, &projected);
        for w in r.history.windows(2) {
            prop_assert!(w[1].best_cost <= w[0].best_cost);
            prop_assert!(w[1].evaluations >= w[0].evaluations);
        }
    }
}

#[test]
fn stops_on_the_evaluation_budget() {
    for polling in [Polling::Complete, Polling::Opportunistic] {
        for budget in [1, 2, 7, 30] {
            let calls = AtomicUsize::new(0);
            let f = |x: &[i64]| {
                calls.fetch_add(1, Ordering::SeqCst);
                valley(x)
            };
            let mut options = PatternSearchOptions::new(vec![-8; 4], vec![8; 4]);
            options.polling = polling;
            options.max_evaluations = budget;
            let r = search(options)
                .minimize(f, &[-8, 8, -8, 8], &mut no_observer())
                .unwrap();
            assert_eq!(
                r.stop_reason,
                StopReason::MaxEvaluations,
                "{polling:?} {budget}"
            );
            assert_eq!(r.evaluations, budget);
            assert_eq!(calls.load(Ordering::SeqCst), budget);
        }
    }
}

#[test]
fn a_poll_cut_short_by_the_budget_does_not_count_as_a_failure() {
    // f = (x + 1)², x0 = 0: the poll evaluates +1 (worse), then the budget of 2 is used up
    // before −1 (the improvement). The mesh must stay 1 (an unfinished poll proves nothing),
    // so the stop reason is the budget, not the mesh.
    let f = |x: &[i64]| ((x[0] + 1) as f64).powi(2);
    for polling in [Polling::Complete, Polling::Opportunistic] {
        let mut options = PatternSearchOptions::new(vec![-10], vec![10]);
        options.polling = polling;
        options.batch_size = 1;
        options.max_evaluations = 2;
        let r = search(options)
            .minimize(f, &[0], &mut no_observer())
            .unwrap();
        assert_eq!(r.stop_reason, StopReason::MaxEvaluations, "{polling:?}");
        assert_eq!(r.best_x, vec![0]);
        assert_eq!(r.history.last().unwrap().mesh_size, 1.0);
        assert_eq!(r.iterations, 1);
    }
}

#[test]
fn stops_on_the_iteration_budget() {
    for polling in [Polling::Complete, Polling::Opportunistic] {
        for budget in [0, 1, 4] {
            let mut options = PatternSearchOptions::new(vec![-8; 4], vec![8; 4]);
            options.polling = polling;
            options.max_iterations = budget;
            let r = search(options)
                .minimize(valley, &[-8, 8, -8, 8], &mut no_observer())
                .unwrap();
            assert_eq!(r.stop_reason, StopReason::MaxIterations);
            assert_eq!(r.iterations, budget);
            assert_eq!(r.history.len(), budget + 1);
        }
    }
}

#[test]
fn stops_on_the_time_budget() {
    // Each evaluation sleeps 1 ms; converging would take hundreds of iterations.
    let target = 1_000_000;
    let f = |x: &[i64]| {
        std::thread::sleep(Duration::from_millis(1));
        x.iter().map(|&v| ((v - target) as f64).powi(2)).sum()
    };
    let limit = Duration::from_millis(40);
    for polling in [Polling::Complete, Polling::Opportunistic] {
        let mut options = PatternSearchOptions::new(vec![-2 * target; 8], vec![2 * target; 8]);
        options.polling = polling;
        options.max_time = Some(limit);
        options.max_iterations = usize::MAX;
        options.max_evaluations = usize::MAX;
        let r = search(options)
            .minimize(f, &[0; 8], &mut no_observer())
            .unwrap();
        assert_eq!(r.stop_reason, StopReason::MaxTime);
        assert!(r.elapsed >= limit);
        assert!(
            r.elapsed < limit + Duration::from_millis(500),
            "{:?}",
            r.elapsed
        );
        assert!(r.best_cost > 0.0);
    }
}

#[test]
fn non_finite_costs_count_as_infinity() {
    // NaN at the start and on the +e1 side, −∞ at (−1,0): none of them may be chosen.
    let f = |x: &[i64]| {
        if x == [0, 0] || x[0] > 0 {
            f64::NAN
        } else if x == [-1, 0] {
            f64::NEG_INFINITY
        } else {
            ((x[0] + 3) as f64).powi(2) + ((x[1] - 2) as f64).powi(2)
        }
    };
    let mut options = PatternSearchOptions::new(vec![-5, -5], vec![5, 5]);
    options.polling = Polling::Complete;
    let r = search(options)
        .minimize(f, &[0, 0], &mut no_observer())
        .unwrap();
    assert_eq!(r.history[0].best_cost, f64::INFINITY);
    assert_eq!(r.best_x, vec![-3, 2]);
    assert_eq!(r.best_cost, 0.0);
    assert!(r.history.iter().all(|h| !h.best_cost.is_nan()));
}

#[test]
fn bad_options_and_starts_give_typed_errors() {
    let ok = || PatternSearchOptions::new(vec![0, 0], vec![3, 3]);
    let err = |o: PatternSearchOptions| PatternSearch::new(o).unwrap_err();
    assert_eq!(
        err(PatternSearchOptions::new(vec![0, 0], vec![3])),
        TuningError::BoundsLengthMismatch { lower: 2, upper: 1 }
    );
    assert_eq!(
        err(PatternSearchOptions::new(vec![], vec![])),
        TuningError::EmptyBounds
    );
    assert_eq!(
        err(PatternSearchOptions::new(vec![0, 4], vec![3, 3])),
        TuningError::LowerAboveUpper {
            index: 1,
            lower: 4,
            upper: 3
        }
    );
    let mut o = ok();
    o.initial_mesh_size = 0;
    assert_eq!(err(o), TuningError::InvalidInitialMesh { value: 0 });
    let mut o = ok();
    o.expansion_factor = 0.5;
    assert!(matches!(err(o), TuningError::InvalidExpansionFactor { .. }));
    let mut o = ok();
    o.contraction_factor = 1.0;
    assert!(matches!(
        err(o),
        TuningError::InvalidContractionFactor { .. }
    ));
    let mut o = ok();
    o.contraction_factor = f64::NAN;
    assert!(matches!(
        err(o),
        TuningError::InvalidContractionFactor { .. }
    ));
    let mut o = ok();
    o.mesh_tolerance = 0.5;
    assert!(matches!(err(o), TuningError::InvalidMeshTolerance { .. }));
    let mut o = ok();
    o.batch_size = 0;
    assert_eq!(
        err(o),
        TuningError::ZeroCount {
            option: "batch_size"
        }
    );
    let mut o = ok();
    o.max_evaluations = 0;
    assert_eq!(
        err(o),
        TuningError::ZeroCount {
            option: "max_evaluations"
        }
    );

    let s = search(ok());
    let f = |_: &[i64]| 0.0;
    assert_eq!(
        s.minimize(f, &[1], &mut no_observer()).unwrap_err(),
        TuningError::StartLengthMismatch {
            expected: 2,
            got: 1
        }
    );
    assert_eq!(
        s.minimize(f, &[1, 4], &mut no_observer()).unwrap_err(),
        TuningError::StartOutsideBounds {
            index: 1,
            value: 4,
            lower: 0,
            upper: 3
        }
    );
}

#[test]
fn history_csv_has_the_documented_columns() {
    let records = vec![
        IterationRecord {
            iteration: 0,
            evaluations: 1,
            best_cost: f64::INFINITY,
            mesh_size: 2.0,
            best_x: vec![3],
        },
        IterationRecord {
            iteration: 1,
            evaluations: 3,
            best_cost: 0.125,
            mesh_size: 4.0,
            best_x: vec![5],
        },
        IterationRecord {
            iteration: 2,
            evaluations: 5,
            best_cost: 1e-20,
            mesh_size: 0.5,
            best_x: vec![5],
        },
    ];
    let mut out = Vec::new();
    write_history_csv(&records, &mut out).unwrap();
    assert_eq!(
        String::from_utf8(out).unwrap(),
        "iteration,evaluations,best_cost,mesh_size\n0,1,inf,2.0\n1,3,0.125,4.0\n2,5,1e-20,0.5\n"
    );
}
