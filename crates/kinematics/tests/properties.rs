//! Property tests of the SPEC §2 kinematics over the exported strategies.

use proptest::prelude::*;
use stewart_kinematics::strategies::{NEUTRAL, pose_and_velocity, reachable_pose};
use stewart_kinematics::{
    FkOptions, Geometry, KinematicsError, Vector3, Vector6, euler_rate_map, euler_rate_map_dot,
};

fn neutral() -> Vector6<f64> {
    Vector6::from(NEUTRAL)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// l̇ = J(q)·q̇ equals the central-difference rate of the IK leg lengths.
    #[test]
    fn jacobian_matches_finite_difference_leg_rates((q, qd) in pose_and_velocity()) {
        let g = Geometry::paper();
        let h = 1e-6;
        let fd = (g.leg_lengths(&(q + qd * h)).unwrap() - g.leg_lengths(&(q - qd * h)).unwrap())
            / (2.0 * h);
        let analytic = g.jacobian(&q).unwrap() * qd;
        let err = (analytic - fd).norm();
        prop_assert!(err <= 1e-7 * analytic.norm().max(1e-6), "err {err:e} |l̇| {}", analytic.norm());
    }

    /// Ė(η, η̇) equals the central difference of E along η̇.
    #[test]
    fn e_dot_matches_finite_difference((q, qd) in pose_and_velocity()) {
        let eta = Vector3::new(q[3], q[4], q[5]);
        let rate = Vector3::new(qd[3], qd[4], qd[5]);
        let h = 1e-6;
        let fd = (euler_rate_map(&(eta + rate * h)) - euler_rate_map(&(eta - rate * h))) / (2.0 * h);
        let analytic = euler_rate_map_dot(&eta, &rate);
        let err = (analytic - fd).norm();
        prop_assert!(err <= 1e-7 * analytic.norm().max(1e-6), "err {err:e}");
    }

    /// FK(IK(q)) = q to 1e-10 from the neutral guess.
    #[test]
    fn forward_inverts_inverse(q in reachable_pose()) {
        let g = Geometry::paper();
        let l = g.leg_lengths(&q).unwrap();
        let sol = g.forward(&l, &neutral(), &FkOptions::default()).unwrap();
        prop_assert!((sol.q - q).amax() < 1e-10, "q {q:?} fk {:?}", sol.q);
        prop_assert!(sol.residual <= FkOptions::default().tolerance);
    }

    /// Legs 1 and 2 shorter than (|b₁−b₂| − |a₁−a₂|)/2 cannot be assembled: a typed failure, never Ok.
    #[test]
    fn unreachable_lengths_fail(l1 in 0.001..0.04f64, l2 in 0.001..0.04f64,
                                rest in proptest::array::uniform4(0.1..0.5f64)) {
        let g = Geometry::paper();
        let a = g.base_anchors();
        let b = g.platform_anchors();
        prop_assume!(l1 + l2 + (a[0] - a[1]).norm() < (b[0] - b[1]).norm());
        let l = Vector6::new(l1, l2, rest[0], rest[1], rest[2], rest[3]);
        let result = g.forward(&l, &neutral(), &FkOptions::default());
        prop_assert!(matches!(
            result,
            Err(KinematicsError::NotConverged { .. } | KinematicsError::SingularJacobian { .. })
        ), "{result:?}");
        if let Err(KinematicsError::NotConverged { residual, iterations }) = result {
            prop_assert!(residual > FkOptions::default().tolerance);
            prop_assert!(iterations <= FkOptions::default().max_iterations);
        }
    }

    /// From any guess, success means the returned pose really has the requested legs.
    #[test]
    fn success_is_never_a_wrong_pose(q in reachable_pose(),
                                     guess in proptest::array::uniform6(-3.0..3.0f64)) {
        let g = Geometry::paper();
        let l = g.leg_lengths(&q).unwrap();
        if let Ok(sol) = g.forward(&l, &Vector6::from(guess), &FkOptions::default()) {
            let back = g.leg_lengths(&sol.q).unwrap();
            prop_assert!((back - l).amax() <= FkOptions::default().tolerance);
        }
    }
}

#[test]
fn far_guess_gives_typed_failures() {
    let g = Geometry::paper();
    let q = Vector6::new(0.03, -0.02, 0.28, 0.3, -0.2, 0.4);
    let l = g.leg_lengths(&q).unwrap();
    // Gimbal lock at the guess: J is singular at the first step.
    let lock = Vector6::new(0.0, 0.0, 0.25, 0.0, std::f64::consts::FRAC_PI_2, 0.0);
    assert_eq!(
        g.forward(&l, &lock, &FkOptions::default()),
        Err(KinematicsError::SingularJacobian { iteration: 0 })
    );
    // Too few iterations from far away: failure carries the residual and the count.
    let far = Vector6::new(2.0, -2.0, -1.0, 1.0, 0.5, -2.0);
    let opts = FkOptions {
        max_iterations: 2,
        ..FkOptions::default()
    };
    match g.forward(&l, &far, &opts) {
        Err(KinematicsError::NotConverged {
            residual,
            iterations,
        }) => {
            assert_eq!(iterations, 2);
            assert!(residual > opts.tolerance && residual.is_finite());
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
    // A wildly far, non-finite guess is rejected up front.
    let nan = Vector6::new(0.0, f64::NAN, 0.25, 0.0, 0.0, 0.0);
    assert!(matches!(
        g.forward(&l, &nan, &FkOptions::default()),
        Err(KinematicsError::NonFinite { what: "guess", .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Where Newton converges, the least-squares variant returns its solution bit for bit,
    /// whatever residual it would accept.
    #[test]
    fn least_squares_fk_is_newton_where_newton_converges(q in reachable_pose(),
                                                          accept in 0.0..1e-3f64) {
        let g = Geometry::paper();
        let l = g.leg_lengths(&q).unwrap();
        let opts = FkOptions::default();
        prop_assert_eq!(
            g.forward_least_squares(&l, &neutral(), &opts, accept),
            g.forward(&l, &neutral(), &opts)
        );
    }

    /// Reflected through the base plane z = 0, a pose keeps its leg lengths and the sign of
    /// its height flips: (x, y, z, φ, θ, ψ) → (x, y, −z, −φ, −θ, ψ).
    #[test]
    fn the_mirror_has_the_same_legs_below_the_base(q in reachable_pose()) {
        let g = Geometry::paper();
        let m = Vector6::new(q[0], q[1], -q[2], -q[3], -q[4], q[5]);
        let (l, lm) = (g.leg_lengths(&q).unwrap(), g.leg_lengths(&m).unwrap());
        prop_assert!((l - lm).amax() < 1e-15);
        let plane = g.base_plane();
        prop_assert!((g.platform_height(&plane, &q) - q[2]).abs() < 1e-15);
        prop_assert!((g.platform_height(&plane, &m) + q[2]).abs() < 1e-15);
    }
}
