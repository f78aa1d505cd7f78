//! The seeded simulated annealing and the common `Optimizer` trait.

use std::sync::Mutex;
use std::time::Duration;

use stewart_tuning::{
    IterationRecord, Optimizer, PatternSearch, PatternSearchOptions, SimulatedAnnealing,
    SimulatedAnnealingOptions, StopReason, TuningError,
};

fn quadratic(x: &[i64]) -> f64 {
    let centre = [4, -2, 7, 0];
    x.iter()
        .zip(centre)
        .map(|(&v, c)| ((v - c) as f64).powi(2))
        .sum()
}

fn sa(options: SimulatedAnnealingOptions) -> SimulatedAnnealing {
    SimulatedAnnealing::new(options).expect("valid options")
}

#[test]
fn finds_the_optimum_of_a_small_quadratic() {
    for seed in [0, 1, 42] {
        let mut o = SimulatedAnnealingOptions::new(vec![-10; 4], vec![10; 4]);
        o.seed = seed;
        let r = sa(o)
            .minimize(
                quadratic,
                &[-10, 10, -10, 10],
                &mut |_: &IterationRecord| {},
            )
            .unwrap();
        assert_eq!(r.best_x, vec![4, -2, 7, 0], "seed {seed}");
        assert_eq!(r.best_cost, 0.0);
    }
}

#[test]
fn the_same_seed_gives_the_same_run_on_any_pool() {
    let run = |seed, threads| {
        let mut o = SimulatedAnnealingOptions::new(vec![-10; 4], vec![10; 4]);
        o.seed = seed;
        o.max_evaluations = 300;
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                sa(o)
                    .minimize(quadratic, &[0; 4], &mut |_: &IterationRecord| {})
                    .unwrap()
            })
    };
    let (a, b, c) = (run(9, 1), run(9, 2), run(10, 1));
    assert_eq!(a.history, b.history);
    assert_eq!(a.best_x, b.best_x);
    assert_eq!(a.evaluations, b.evaluations);
    assert_ne!(
        a.history, c.history,
        "a different seed should give a different walk"
    );
}

#[test]
fn stays_inside_the_bounds_and_evaluates_each_point_once() {
    let points = Mutex::new(Vec::new());
    let f = |x: &[i64]| {
        points.lock().unwrap().push(x.to_vec());
        quadratic(x)
    };
    let lower = vec![-3, 0, 5, -1];
    let upper = vec![1, 0, 9, 6];
    let mut o = SimulatedAnnealingOptions::new(lower.clone(), upper.clone());
    o.seed = 5;
    let r = sa(o)
        .minimize(f, &[1, 0, 5, 6], &mut |_: &IterationRecord| {})
        .unwrap();
    assert_eq!(r.best_x, vec![1, 0, 7, 0]);
    let points = points.into_inner().unwrap();
    let distinct: std::collections::HashSet<_> = points.iter().cloned().collect();
    assert_eq!(distinct.len(), points.len());
    assert_eq!(r.evaluations, points.len());
    for p in points {
        for i in 0..4 {
            assert!(lower[i] <= p[i] && p[i] <= upper[i], "{p:?}");
        }
    }
}

#[test]
fn stops_on_each_budget() {
    let base = || SimulatedAnnealingOptions::new(vec![-1000; 4], vec![1000; 4]);
    let mut o = base();
    o.max_evaluations = 17;
    let r = sa(o)
        .minimize(quadratic, &[0; 4], &mut |_: &IterationRecord| {})
        .unwrap();
    assert_eq!(
        (r.stop_reason, r.evaluations),
        (StopReason::MaxEvaluations, 17)
    );

    let mut o = base();
    o.max_iterations = 3;
    let r = sa(o)
        .minimize(quadratic, &[0; 4], &mut |_: &IterationRecord| {})
        .unwrap();
    assert_eq!(
        (r.stop_reason, r.iterations, r.history.len()),
        (StopReason::MaxIterations, 3, 4)
    );

    let mut o = base();
    o.max_stall_iterations = 5;
    let r = sa(o)
        .minimize(|_: &[i64]| 1.0, &[0; 4], &mut |_: &IterationRecord| {})
        .unwrap();
    assert_eq!((r.stop_reason, r.iterations), (StopReason::Stalled, 5));

    let mut o = base();
    let limit = Duration::from_millis(30);
    o.max_time = Some(limit);
    let slow = |x: &[i64]| {
        std::thread::sleep(Duration::from_millis(1));
        quadratic(x)
    };
    let r = sa(o)
        .minimize(slow, &[0; 4], &mut |_: &IterationRecord| {})
        .unwrap();
    assert_eq!(r.stop_reason, StopReason::MaxTime);
    assert!(r.elapsed >= limit && r.elapsed < limit + Duration::from_millis(500));
}

#[test]
fn bad_options_give_typed_errors() {
    let mut o = SimulatedAnnealingOptions::new(vec![0], vec![1]);
    o.cooling_factor = 1.5;
    assert!(matches!(
        SimulatedAnnealing::new(o).unwrap_err(),
        TuningError::InvalidOption {
            option: "cooling_factor",
            ..
        }
    ));
    let mut o = SimulatedAnnealingOptions::new(vec![0], vec![1]);
    o.initial_temperature = 0.0;
    assert!(matches!(
        SimulatedAnnealing::new(o).unwrap_err(),
        TuningError::InvalidOption {
            option: "initial_temperature",
            ..
        }
    ));
    assert_eq!(
        SimulatedAnnealing::new(SimulatedAnnealingOptions::new(vec![2], vec![1])).unwrap_err(),
        TuningError::LowerAboveUpper {
            index: 0,
            lower: 2,
            upper: 1
        }
    );
}

#[test]
fn both_optimisers_run_through_the_trait() {
    let optimisers: Vec<Box<dyn Optimizer>> = vec![
        Box::new(PatternSearch::new(PatternSearchOptions::new(vec![-10; 4], vec![10; 4])).unwrap()),
        Box::new(sa(SimulatedAnnealingOptions::new(
            vec![-10; 4],
            vec![10; 4],
        ))),
    ];
    let names: Vec<&str> = optimisers.iter().map(|o| o.name()).collect();
    assert_eq!(names, ["pattern-search", "simulated-annealing"]);
    for o in &optimisers {
        assert_eq!(o.lower_bounds(), [-10; 4]);
        assert_eq!(o.upper_bounds(), [10; 4]);
        let mut rows = Vec::new();
        let r = o
            .optimize(&quadratic, &[0; 4], &mut |rec: &IterationRecord| {
                rows.push(rec.iteration)
            })
            .unwrap();
        assert_eq!(r.best_x, vec![4, -2, 7, 0], "{}", o.name());
        assert_eq!(rows, (0..=r.iterations).collect::<Vec<_>>());
        assert!(
            o.optimize(&quadratic, &[11, 0, 0, 0], &mut |_: &IterationRecord| {})
                .is_err()
        );
    }
}
