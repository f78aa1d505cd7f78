//! The executor owns the loop: it stops on each budget, on an observer's decision and on a
//! solver's convergence, in that documented order, and a solver only writes one step.

use std::time::Duration;

use stewart_tuning::{
    Budget, Control, EvaluationCache, Executor, IterationRecord, Observe, Optimizer, PatternSearch,
    PatternSearchOptions, Progress, SearchResult, SimulatedAnnealing, SimulatedAnnealingOptions,
    Solver, StopReason,
};

/// A one-variable solver for the tests: each step evaluates the next `per_step` points to
/// the right (as many as the budget allows) and keeps the best; it converges at the bound.
struct Walk {
    per_step: i64,
    lower: Vec<i64>,
    upper: Vec<i64>,
}

struct WalkState {
    next: i64,
    best: Vec<i64>,
    f_best: f64,
}

impl Solver for Walk {
    type State = WalkState;

    fn name(&self) -> &'static str {
        "walk"
    }

    fn lower_bounds(&self) -> &[i64] {
        &self.lower
    }

    fn upper_bounds(&self) -> &[i64] {
        &self.upper
    }

    fn budget(&self) -> Budget {
        Budget::default()
    }

    fn init(&self, cache: &mut EvaluationCache<'_>, x0: &[i64]) -> WalkState {
        WalkState {
            next: x0[0] + 1,
            best: x0.to_vec(),
            f_best: cache.cost(x0),
        }
    }

    fn step(&self, cache: &mut EvaluationCache<'_>, s: &mut WalkState) {
        for _ in 0..self.per_step {
            if s.next > self.upper[0] || cache.remaining() == 0 {
                return;
            }
            let x = [s.next];
            let f = cache.cost(&x);
            if f < s.f_best {
                s.best = x.to_vec();
                s.f_best = f;
            }
            s.next += 1;
        }
    }

    fn progress<'s>(&self, s: &'s WalkState) -> Progress<'s> {
        Progress {
            best_x: &s.best,
            best_cost: s.f_best,
            measure: s.next as f64,
            converged: (s.next > self.upper[0]).then_some(StopReason::MeshBelowTolerance),
        }
    }
}

fn walk(per_step: i64) -> Walk {
    Walk {
        per_step,
        lower: vec![0],
        upper: vec![100],
    }
}

/// Downhill to the right: every step improves.
fn downhill(x: &[i64]) -> f64 {
    -(x[0] as f64)
}

fn run(budget: Budget, per_step: i64, f: fn(&[i64]) -> f64) -> SearchResult {
    Executor::new(budget)
        .run(&walk(per_step), &f, &[0])
        .unwrap()
}

#[test]
fn stops_on_each_budget() {
    let r = run(
        Budget {
            max_evaluations: 11,
            ..Budget::default()
        },
        3,
        downhill,
    );
    // 1 + 3 + 3 + 3 + 1: the last step is cut short by the budget within itself.
    assert_eq!(
        (r.stop_reason, r.evaluations, r.iterations),
        (StopReason::MaxEvaluations, 11, 4)
    );
    assert_eq!(r.best_x, vec![10]);

    let r = run(
        Budget {
            max_iterations: 5,
            ..Budget::default()
        },
        2,
        downhill,
    );
    assert_eq!(
        (r.stop_reason, r.evaluations, r.iterations, r.history.len()),
        (StopReason::MaxIterations, 11, 5, 6)
    );

    // A zero time budget is used up before the first step: only the start is evaluated.
    let r = run(
        Budget {
            max_time: Some(Duration::ZERO),
            ..Budget::default()
        },
        2,
        downhill,
    );
    assert_eq!(
        (r.stop_reason, r.evaluations, r.iterations, r.history.len()),
        (StopReason::MaxTime, 1, 0, 1)
    );

    // Flat: no step lowers the best cost, so the stall budget counts every step.
    let r = run(
        Budget {
            max_stall_iterations: 4,
            ..Budget::default()
        },
        1,
        |_| 1.0,
    );
    assert_eq!(
        (r.stop_reason, r.iterations, r.best_x.as_slice()),
        (StopReason::Stalled, 4, [0].as_slice())
    );

    // Without a budget the solver's own rule ends the search.
    let r = run(Budget::default(), 7, downhill);
    assert_eq!(
        (r.stop_reason, r.evaluations, r.iterations, r.best_x[0]),
        (StopReason::MeshBelowTolerance, 101, 15, 100)
    );
}

#[test]
fn convergence_comes_before_the_budgets_and_the_stall_after_them() {
    // The walk reaches its bound in exactly 10 steps of 10, with 101 evaluations.
    let exact = Budget {
        max_iterations: 10,
        max_evaluations: 101,
        ..Budget::default()
    };
    assert_eq!(
        run(exact, 10, downhill).stop_reason,
        StopReason::MeshBelowTolerance
    );
    let tied = Budget {
        max_iterations: 4,
        max_stall_iterations: 4,
        ..Budget::default()
    };
    assert_eq!(run(tied, 1, |_| 1.0).stop_reason, StopReason::MaxIterations);
}

/// Stops with `reason` on the record of iteration `at`, and counts the records it saw.
struct StopAt {
    at: usize,
    reason: StopReason,
    seen: usize,
}

impl Observe for StopAt {
    fn observe(&mut self, record: &IterationRecord) -> Control {
        self.seen += 1;
        if record.iteration == self.at {
            Control::Stop(self.reason)
        } else {
            Control::Continue
        }
    }
}

#[test]
fn an_observer_stop_ends_the_search_after_the_current_step_with_its_reason() {
    for at in [0, 3] {
        let mut stop = StopAt {
            at,
            reason: StopReason::Interrupted,
            seen: 0,
        };
        let mut later = StopAt {
            at,
            reason: StopReason::MaxTime,
            seen: 0,
        };
        let mut watched = Vec::new();
        let mut watch = |r: &IterationRecord| watched.push(r.iteration);
        let r = Executor::new(Budget::default())
            .observe(&mut stop)
            .observe(&mut watch)
            .observe(&mut later)
            .run(&walk(2), &downhill, &[0])
            .unwrap();
        // The first observer's reason wins; every observer saw the last record.
        assert_eq!(r.stop_reason, StopReason::Interrupted);
        assert_eq!((r.iterations, r.history.len()), (at, at + 1));
        assert_eq!(r.evaluations, 1 + 2 * at);
        assert_eq!(watched, (0..=at).collect::<Vec<_>>());
        assert_eq!((stop.seen, later.seen), (at + 1, at + 1));
        assert_eq!(StopReason::Interrupted.describe(), "interrupted");
    }
}

fn quadratic(x: &[i64]) -> f64 {
    let centre = [4, -2, 7, 0];
    x.iter()
        .zip(centre)
        .map(|(&v, c)| ((v - c) as f64).powi(2))
        .sum()
}

fn same_run(a: &SearchResult, b: &SearchResult) {
    assert_eq!(a.best_x, b.best_x);
    assert_eq!(a.best_cost.to_bits(), b.best_cost.to_bits());
    assert_eq!(
        (a.evaluations, a.iterations, a.stop_reason),
        (b.evaluations, b.iterations, b.stop_reason)
    );
    assert_eq!(a.history, b.history);
}

#[test]
fn both_optimisers_run_the_same_through_minimize_the_trait_and_the_executor() {
    let mut ps = PatternSearchOptions::new(vec![-10; 4], vec![10; 4]);
    ps.max_evaluations = 60;
    let ps = PatternSearch::new(ps).unwrap();
    let mut sa = SimulatedAnnealingOptions::new(vec![-10; 4], vec![10; 4]);
    sa.seed = 3;
    sa.max_stall_iterations = 20;
    let sa = SimulatedAnnealing::new(sa).unwrap();
    let x0 = [-10, 10, -10, 10];

    let a = ps.minimize(quadratic, &x0, &mut |_| {}).unwrap();
    let b = ps
        .optimize(&quadratic, &x0, &mut |_: &IterationRecord| {})
        .unwrap();
    let c = Executor::new(Solver::budget(&ps))
        .run(&ps, &quadratic, &x0)
        .unwrap();
    same_run(&a, &b);
    same_run(&a, &c);
    assert_eq!(a.stop_reason, StopReason::MaxEvaluations);

    let a = sa.minimize(quadratic, &x0, &mut |_| {}).unwrap();
    let b = sa
        .optimize(&quadratic, &x0, &mut |_: &IterationRecord| {})
        .unwrap();
    let c = Executor::new(Solver::budget(&sa))
        .run(&sa, &quadratic, &x0)
        .unwrap();
    same_run(&a, &b);
    same_run(&a, &c);
    assert_eq!(a.stop_reason, StopReason::Stalled);
}

#[test]
fn the_executor_budget_binds_the_solvers_within_their_steps() {
    // The options allow thousands of evaluations; the executor's budget of 7 is what counts,
    // inside a poll or a sweep too.
    let ps = PatternSearch::new(PatternSearchOptions::new(vec![-10; 4], vec![10; 4])).unwrap();
    let sa =
        SimulatedAnnealing::new(SimulatedAnnealingOptions::new(vec![-10; 4], vec![10; 4])).unwrap();
    let budget = Budget {
        max_evaluations: 7,
        ..Budget::default()
    };
    let solvers: [&dyn Fn() -> SearchResult; 2] = [
        &|| Executor::new(budget).run(&ps, &quadratic, &[0; 4]).unwrap(),
        &|| Executor::new(budget).run(&sa, &quadratic, &[0; 4]).unwrap(),
    ];
    for r in solvers.map(|run| run()) {
        assert_eq!(
            (r.stop_reason, r.evaluations),
            (StopReason::MaxEvaluations, 7)
        );
    }
    // A zero time budget: only the start point.
    let budget = Budget {
        max_time: Some(Duration::ZERO),
        ..Budget::default()
    };
    let r = Executor::new(budget).run(&sa, &quadratic, &[0; 4]).unwrap();
    assert_eq!(
        (r.stop_reason, r.evaluations, r.iterations),
        (StopReason::MaxTime, 1, 0)
    );
    let r = Executor::new(budget).run(&ps, &quadratic, &[0; 4]).unwrap();
    assert_eq!(
        (r.stop_reason, r.evaluations, r.iterations),
        (StopReason::MaxTime, 1, 0)
    );
}

#[test]
fn a_start_outside_the_box_is_an_error_before_any_evaluation() {
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let f = |x: &[i64]| {
        calls.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        downhill(x)
    };
    assert!(
        Executor::new(Budget::default())
            .run(&walk(1), &f, &[101])
            .is_err()
    );
    assert_eq!(calls.into_inner(), 0);
}

/// A batch evaluator sees each of the pattern search's parallel evaluations as one call, and
/// the search it makes is the search of the point-by-point objective, for both pollings.
#[test]
fn a_batch_evaluator_makes_the_same_search_with_the_solvers_batches() {
    use std::cell::RefCell;
    use stewart_tuning::{Evaluator, Polling};
    // A bowl with a ridge, so polls fail and the mesh contracts; one point is non-finite.
    let f = |x: &[i64]| -> f64 {
        if x == [3, -2, 1] {
            return f64::NAN;
        }
        let (a, b, c) = (x[0] as f64 - 4.0, x[1] as f64 + 3.0, x[2] as f64);
        a * a + 2.0 * b * b + 0.5 * c * c + 3.0 * (a * b).abs().sqrt()
    };
    for polling in [Polling::Opportunistic, Polling::Complete] {
        let mut options = PatternSearchOptions::new(vec![-10; 3], vec![10; 3]);
        options.polling = polling;
        options.batch_size = 3;
        options.max_evaluations = 200;
        let search = PatternSearch::new(options).unwrap();
        let each = Executor::new(search.budget())
            .run(&search, &f, &[-7, 6, 9])
            .unwrap();
        let batches: RefCell<Vec<usize>> = RefCell::new(Vec::new());
        let batch = |points: &[Vec<i64>]| -> Vec<f64> {
            batches.borrow_mut().push(points.len());
            points.iter().map(|p| f(p)).collect()
        };
        let batched = Executor::new(search.budget())
            .run_with(&search, Evaluator::Batch(&batch), &[-7, 6, 9])
            .unwrap();
        assert_eq!(batched.best_x, each.best_x, "{polling:?}");
        assert_eq!(batched.best_cost.to_bits(), each.best_cost.to_bits());
        assert_eq!(batched.evaluations, each.evaluations);
        assert_eq!(batched.iterations, each.iterations);
        assert_eq!(batched.stop_reason, each.stop_reason);
        assert_eq!(batched.history, each.history);
        let sizes = batches.into_inner();
        assert_eq!(sizes.iter().sum::<usize>(), each.evaluations, "{polling:?}");
        assert_eq!(sizes[0], 1, "the start alone");
        match polling {
            Polling::Opportunistic => assert!(sizes.iter().all(|&n| n <= 3), "{sizes:?}"),
            Polling::Complete => assert!(sizes.iter().any(|&n| n > 3), "{sizes:?}"),
        }
    }
}

/// A batch result of the wrong length costs +∞ for the points it lacks; it never panics.
#[test]
fn a_short_batch_result_costs_infinity_for_the_missing_points() {
    use stewart_tuning::Evaluator;
    let mut options = PatternSearchOptions::new(vec![-5], vec![5]);
    options.max_evaluations = 20;
    let search = PatternSearch::new(options).unwrap();
    // Only the first point of each batch gets a cost.
    let batch = |points: &[Vec<i64>]| -> Vec<f64> { vec![(points[0][0] - 2).pow(2) as f64] };
    let r = Executor::new(search.budget())
        .run_with(&search, Evaluator::Batch(&batch), &[0])
        .unwrap();
    assert!(r.best_cost.is_finite());
    assert!(r.best_cost <= 4.0);
}
