//! Proptest strategies for reachable poses and velocities of the SPEC §2 platform.
//!
//! Downstream tests draw states from here so that every crate samples the same workspace.

use crate::conditioning::{StrokeWindow, condition_number};
use crate::geometry::Geometry;
use nalgebra::Vector6;
use proptest::prelude::*;

/// The neutral pose of SPEC §4, q = [0, 0, 0.25, 0, 0, 0].
pub const NEUTRAL: [f64; 6] = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0];

/// Largest Jacobian condition number a "reachable" pose may have.
pub const MAX_CONDITION: f64 = 1e3;

/// Poses of the paper's working envelope (|x|, |y| ≤ 0.06 m, z ∈ [0.19, 0.31] m, |angles| ≤ 0.5 rad)
/// whose legs lie in [`StrokeWindow::PAPER`] and whose Jacobian condition number is at most
/// [`MAX_CONDITION`] for [`Geometry::paper`].
pub fn reachable_pose() -> impl Strategy<Value = Vector6<f64>> {
    let geometry = Geometry::paper();
    (
        -0.06..=0.06f64,
        -0.06..=0.06f64,
        0.19..=0.31f64,
        -0.5..=0.5f64,
        -0.5..=0.5f64,
        -0.5..=0.5f64,
    )
        .prop_map(|(x, y, z, a, b, c)| Vector6::new(x, y, z, a, b, c))
        .prop_filter("pose outside stroke or ill-conditioned", move |q| {
            geometry.legs_and_jacobian(q).is_ok_and(|(legs, j)| {
                StrokeWindow::PAPER.check(&legs.lengths).is_ok()
                    && condition_number(&j) <= MAX_CONDITION
            })
        })
}

/// Generalised velocities q̇: |ṗ| components ≤ 0.5 m/s, Euler rates ≤ 2 rad/s.
pub fn velocity() -> impl Strategy<Value = Vector6<f64>> {
    (
        -0.5..=0.5f64,
        -0.5..=0.5f64,
        -0.5..=0.5f64,
        -2.0..=2.0f64,
        -2.0..=2.0f64,
        -2.0..=2.0f64,
    )
        .prop_map(|(a, b, c, d, e, f)| Vector6::new(a, b, c, d, e, f))
}

/// A reachable pose with a velocity, as one state [q, q̇].
pub fn pose_and_velocity() -> impl Strategy<Value = (Vector6<f64>, Vector6<f64>)> {
    (reachable_pose(), velocity())
}

/// Six leg forces within the SPEC §2 actuator limit, |τᵢ| ≤ 100 N.
pub fn leg_forces() -> impl Strategy<Value = Vector6<f64>> {
    proptest::array::uniform6(-100.0..=100.0f64).prop_map(Vector6::from)
}
