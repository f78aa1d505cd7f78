//! The exported proptest strategies draw over the whole of the ranges their documentation
//! states (survivors of `cargo mutants`: a strategy narrowed to one side still draws valid
//! states, so the property tests over it keep passing while testing half the workspace).
#![cfg(feature = "proptest-support")]

use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::TestRunner;
use stewart_kinematics::strategies::{
    MAX_CONDITION, leg_forces, pose_and_velocity, reachable_pose, velocity,
};
use stewart_kinematics::{Geometry, StrokeWindow, Vector6, condition_number};

/// The component-wise minimum and maximum over `n` draws of `strategy`.
fn extremes(
    strategy: impl Strategy<Value = Vector6<f64>>,
    n: usize,
) -> (Vector6<f64>, Vector6<f64>) {
    let mut runner = TestRunner::deterministic();
    let mut lo = Vector6::repeat(f64::INFINITY);
    let mut hi = Vector6::repeat(f64::NEG_INFINITY);
    for _ in 0..n {
        let v = strategy.new_tree(&mut runner).unwrap().current();
        lo = lo.inf(&v);
        hi = hi.sup(&v);
    }
    (lo, hi)
}

/// Every coordinate reaches past 60 % of its bound on both sides, and no draw leaves the
/// bounds: poses |x|, |y| ≤ 0.06 m, z ∈ [0.19, 0.31] m, |angles| ≤ 0.5 rad; velocities
/// ≤ 0.5 m/s and ≤ 2 rad/s; forces ≤ 100 N.
#[test]
fn strategies_span_their_stated_ranges() {
    let n = 2000;
    let pose_lo = Vector6::new(-0.06, -0.06, 0.19, -0.5, -0.5, -0.5);
    let pose_hi = Vector6::new(0.06, 0.06, 0.31, 0.5, 0.5, 0.5);
    let velocity_hi = Vector6::new(0.5, 0.5, 0.5, 2.0, 2.0, 2.0);
    let force_hi = Vector6::repeat(100.0);
    let mid = (pose_lo + pose_hi) / 2.0;
    let half = (pose_hi - pose_lo) / 2.0;
    let cases = [
        ("reachable_pose", extremes(reachable_pose(), n), mid, half),
        (
            "pose_and_velocity (pose)",
            extremes(pose_and_velocity().prop_map(|(q, _)| q), n),
            mid,
            half,
        ),
        (
            "velocity",
            extremes(velocity(), n),
            Vector6::zeros(),
            velocity_hi,
        ),
        (
            "pose_and_velocity (velocity)",
            extremes(pose_and_velocity().prop_map(|(_, v)| v), n),
            Vector6::zeros(),
            velocity_hi,
        ),
        (
            "leg_forces",
            extremes(leg_forces(), n),
            Vector6::zeros(),
            force_hi,
        ),
    ];
    for (name, (lo, hi), mid, half) in cases {
        for k in 0..6 {
            assert!(
                lo[k] >= mid[k] - half[k] && hi[k] <= mid[k] + half[k],
                "{name}[{k}] left [{}, {}]: [{}, {}]",
                mid[k] - half[k],
                mid[k] + half[k],
                lo[k],
                hi[k]
            );
            assert!(
                lo[k] < mid[k] - 0.6 * half[k] && hi[k] > mid[k] + 0.6 * half[k],
                "{name}[{k}] spans only [{}, {}]",
                lo[k],
                hi[k]
            );
        }
    }
}

/// Draws of the stroke-filter tests.
const DRAWS: usize = 100_000;

/// Every reachable pose has its legs in the paper's stroke and a condition number of at most
/// [`MAX_CONDITION`], computed here from the IK and the Jacobian.
#[test]
fn reachable_poses_are_in_stroke_and_well_conditioned() {
    let g = Geometry::paper();
    let mut runner = TestRunner::deterministic();
    let strategy = reachable_pose();
    for _ in 0..DRAWS {
        let q = strategy.new_tree(&mut runner).unwrap().current();
        let lengths = g.leg_lengths(&q).unwrap();
        assert!(
            StrokeWindow::PAPER.check(&lengths).is_ok(),
            "{q:?}: {lengths:?}"
        );
        let j = g.jacobian(&q).unwrap();
        assert!(condition_number(&j) <= MAX_CONDITION, "{q:?}");
    }
}

/// The envelope [`reachable_pose`] draws from (its box, drawn uniformly here) does hold poses
/// whose legs leave the paper's stroke (few: its corners), so the stroke filter has work to do
/// and the test above, over as many draws, meets them.
#[test]
fn the_envelope_holds_poses_out_of_stroke() {
    use proptest::prelude::*;
    let g = Geometry::paper();
    let mut runner = TestRunner::deterministic();
    let envelope = (
        -0.06..=0.06f64,
        -0.06..=0.06f64,
        0.19..=0.31f64,
        -0.5..=0.5f64,
        -0.5..=0.5f64,
        -0.5..=0.5f64,
    )
        .prop_map(|(x, y, z, a, b, c)| Vector6::new(x, y, z, a, b, c));
    let out = (0..DRAWS)
        .filter(|_| {
            let q = envelope.new_tree(&mut runner).unwrap().current();
            StrokeWindow::PAPER
                .check(&g.leg_lengths(&q).unwrap())
                .is_err()
        })
        .count();
    assert!(out >= 3, "{out} of {DRAWS} poses out of stroke");
}
