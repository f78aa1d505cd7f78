//! The least-squares fallback of forward kinematics and the base plane, checked against
//! independent computations (survivors of `cargo mutants`, see MUTANTS.md):
//!
//! - the pose the Levenberg–Marquardt fallback returns for lengths that no pose has is a
//!   local minimum of ‖l(q) − lengths‖₂², checked by central differences of that cost (its
//!   gradient vanishes) and by probing the cost around it; its iterations stay within the
//!   documented bound;
//! - the base plane of anchors off the origin contains every base anchor, has the normal the
//!   anchors were built with, and points to the platform.

use stewart_kinematics::{
    FkOptions, Geometry, KinematicsError, LEAST_SQUARES_MAX_ITERATIONS, Matrix3, Vector3, Vector6,
};

/// ½‖l(q) − lengths‖₂², computed from the leg lengths alone (no Jacobian).
fn cost(g: &Geometry, q: &Vector6<f64>, lengths: &Vector6<f64>) -> f64 {
    0.5 * (g.leg_lengths(q).unwrap() - lengths).norm_squared()
}

/// Lengths that no pose has, whose least-squares pose the fallback reaches from the neutral
/// guess: legs too short for the platform to leave the base plane, and legs out of
/// proportion.
fn unreachable_lengths() -> [Vector6<f64>; 4] {
    [
        Vector6::repeat(0.05),
        Vector6::repeat(0.12),
        Vector6::new(0.25, 0.9, 0.25, 0.25, 0.25, 0.25),
        Vector6::new(0.2, 0.2, 0.6, 0.6, 0.2, 0.2),
    ]
}

/// Lengths far from any pose, on which the fallback runs out of iterations.
fn hopeless_lengths() -> [Vector6<f64>; 2] {
    [
        Vector6::new(0.3, 0.3, 0.3, 0.3, 0.3, 1.5),
        Vector6::new(0.5, 0.5, 0.5, 0.5, 0.5, 0.1),
    ]
}

fn neutral() -> Vector6<f64> {
    Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0)
}

/// Where no pose has the lengths, the fallback returns a stationary point of the cost: its
/// central-difference gradient is zero to the differencing error, and no probe around it is
/// lower.
#[test]
fn the_fallback_returns_a_local_minimum_of_the_squared_residual() {
    let g = Geometry::paper();
    let opts = FkOptions::default();
    for lengths in unreachable_lengths() {
        // Newton cannot meet these lengths.
        assert!(g.forward(&lengths, &neutral(), &opts).is_err());
        let sol = g
            .forward_least_squares(&lengths, &neutral(), &opts, 10.0)
            .unwrap();
        let q = sol.q;
        let c0 = cost(&g, &q, &lengths);
        assert!(c0 > 1e-4, "{lengths:?} is reachable after all: {c0}");
        assert!((sol.residual - (g.leg_lengths(&q).unwrap() - lengths).amax()).abs() < 1e-15);
        let h = 1e-6;
        let mut gradient = Vector6::zeros();
        for k in 0..6 {
            let mut e = Vector6::zeros();
            e[k] = h;
            gradient[k] = (cost(&g, &(q + e), &lengths) - cost(&g, &(q - e), &lengths)) / (2.0 * h);
        }
        // O(h²) differencing error and rounding of a cost of order 0.1: ~1e-10.
        assert!(
            gradient.amax() < 1e-6,
            "{lengths:?}: gradient {gradient:?} at {q:?}"
        );
        for k in 0..6 {
            for s in [-1.0, 1.0] {
                let mut e = Vector6::zeros();
                e[k] = s * 1e-4;
                assert!(
                    cost(&g, &(q + e), &lengths) >= c0,
                    "{lengths:?}: lower cost along ±e{k}"
                );
            }
        }
    }
}

/// Six equal legs shorter than any the platform can have off the base plane: by the mirror
/// symmetry through the base plane and the layout's symmetry about its axis, the least-squares
/// pose is centred, level and in the plane z = 0, and its cost is ½ Σ (|aᵢ − bᵢ| − L)² with
/// the anchors' in-plane distances computed here.
#[test]
fn equal_short_legs_pull_the_platform_into_the_base_plane() {
    let g = Geometry::paper();
    for length in [0.05, 0.12] {
        let lengths = Vector6::repeat(length);
        let sol = g
            .forward_least_squares(&lengths, &neutral(), &FkOptions::default(), 10.0)
            .unwrap();
        assert!(sol.q.amax() < 1e-7, "{length}: {:?}", sol.q);
        let expected: f64 = g
            .base_anchors()
            .iter()
            .zip(g.platform_anchors())
            .map(|(a, b)| 0.5 * ((a - b).norm() - length).powi(2))
            .sum();
        let c = cost(&g, &sol.q, &lengths);
        assert!((c - expected).abs() < 1e-12 * expected, "{c} vs {expected}");
        let worst = g
            .base_anchors()
            .iter()
            .zip(g.platform_anchors())
            .map(|(a, b)| ((a - b).norm() - length).abs())
            .fold(0.0, f64::max);
        assert!((sol.residual - worst).abs() < 1e-9);
    }
}

/// The fallback counts its iterations into the result and never takes more than
/// [`LEAST_SQUARES_MAX_ITERATIONS`] after Newton's; where it converges (a minimum it reaches)
/// it stops by itself, when steps no longer lower the cost, before that cap.
#[test]
fn the_fallback_keeps_within_its_iteration_bound() {
    let g = Geometry::paper();
    let opts = FkOptions::default();
    for lengths in unreachable_lengths().into_iter().chain(hopeless_lengths()) {
        let newton = match g.forward(&lengths, &neutral(), &opts) {
            Err(KinematicsError::NotConverged { iterations, .. }) => iterations,
            Err(KinematicsError::SingularJacobian { iteration }) => iteration,
            other => panic!("{other:?}"),
        };
        let sol = g
            .forward_least_squares(&lengths, &neutral(), &opts, 10.0)
            .unwrap();
        assert!(sol.iterations > newton, "{sol:?}");
        if unreachable_lengths().contains(&lengths) {
            assert!(
                sol.iterations < newton + LEAST_SQUARES_MAX_ITERATIONS,
                "{lengths:?}: stopped by the cap, {sol:?}"
            );
        }
        assert!(
            sol.iterations <= newton + LEAST_SQUARES_MAX_ITERATIONS,
            "{sol:?} after {newton} Newton steps"
        );
    }
}

fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// The paper's anchors with the base tilted by `tilt` about x and moved to `offset`.
fn moved_base(tilt: f64, offset: Vector3<f64>) -> Geometry {
    let paper = Geometry::paper();
    let base = paper.base_anchors().map(|a| rot_x(tilt) * a + offset);
    Geometry::from_anchors(base, *paper.platform_anchors()).unwrap()
}

/// The paper's anchors with the platform's anchors `dz` above the origin of its frame: the
/// home pose puts the anchors' plane at the same height whatever dz, so the platform's centre
/// (the anchors' mean) is the largest anchor radius, 0.20 m, above the base plane.
#[test]
fn the_plane_faces_the_platform_whatever_its_frame_origin() {
    let paper = Geometry::paper();
    for dz in [-0.3, -0.1, 0.1, 0.3, 1.0] {
        let platform = paper
            .platform_anchors()
            .map(|b| b + Vector3::new(0.0, 0.0, dz));
        let g = Geometry::from_anchors(*paper.base_anchors(), platform).unwrap();
        let plane = g.base_plane();
        assert_eq!(plane.normal, Vector3::z(), "dz {dz}");
        let height = g.platform_height(&plane, &g.home_pose());
        assert!((height - 0.20).abs() < 1e-15, "dz {dz}: {height}");
    }
}

/// A base below the origin, level or tilted: the plane goes through the anchors' mean, holds
/// every anchor, its normal is the tilted ẑ, and the platform at the home pose is on its
/// positive side.
#[test]
fn a_base_away_from_the_origin_has_its_own_plane() {
    for (tilt, offset) in [
        (0.0, Vector3::new(0.0, 0.0, -2.0)),
        (0.0, Vector3::new(0.7, -0.4, 3.0)),
        (0.3, Vector3::new(0.5, -0.3, -2.0)),
        (-0.2, Vector3::new(-1.0, 2.0, 1.5)),
    ] {
        let g = moved_base(tilt, offset);
        let plane = g.base_plane();
        // The paper's anchors are symmetric about the origin: their mean moves to the offset.
        assert!((plane.centre - offset).amax() < 1e-14, "{plane:?}");
        let expected = rot_x(tilt) * Vector3::z();
        assert!(
            (plane.normal - expected).amax() < 1e-12,
            "tilt {tilt}, offset {offset:?}: normal {:?}, expected {expected:?}",
            plane.normal
        );
        for a in g.base_anchors() {
            assert!(plane.normal.dot(&(a - plane.centre)).abs() < 1e-14);
        }
        // At the home pose the platform is level, its anchors' mean (the origin of its frame,
        // by symmetry) at the home position.
        let home = g.home_pose();
        let centre = Vector3::new(home[0], home[1], home[2]);
        let height = expected.dot(&(centre - offset));
        assert!(height > 0.0, "tilt {tilt}, offset {offset:?}: {height}");
        assert!((g.platform_height(&plane, &home) - height).abs() < 1e-13);
    }
}
