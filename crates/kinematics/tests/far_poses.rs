//! Inverse kinematics far out: a pose whose leg length overflows is a non-finite length, not
//! a zero-length leg; one just inside the floating-point range has the length computed here.

use stewart_kinematics::{Geometry, KinematicsError, MIN_LEG_LENGTH, Vector6};

#[test]
fn an_overflowing_leg_is_non_finite_not_zero_length() {
    let g = Geometry::paper();
    for x in [1e300, -1e300, f64::MAX] {
        let q = Vector6::new(x, x, 0.25, 0.0, 0.0, 0.0);
        match g.leg_lengths(&q) {
            Err(KinematicsError::NonFinite { what, index, value }) => {
                assert!(what.contains("too far out"), "{what}");
                assert_eq!(index, 0);
                assert!(value.is_infinite());
            }
            other => panic!("x = {x}: {other:?}"),
        }
    }
    // |p| = √2·1e150 does not overflow: every leg is that long to 1e-15 relative.
    let q = Vector6::new(1e150, 1e150, 0.25, 0.0, 0.0, 0.0);
    let l = g.leg_lengths(&q).unwrap();
    for i in 0..6 {
        assert!((l[i] / (2f64.sqrt() * 1e150) - 1.0).abs() < 1e-15, "{l:?}");
    }
}

#[test]
fn a_leg_shorter_than_the_floor_is_zero_length() {
    let g = Geometry::paper();
    // The platform's anchor 1 placed on the base's anchor 1: p = a₁ − b₁ (level platform).
    let (a, b) = (g.base_anchors()[0], g.platform_anchors()[0]);
    let p = a - b;
    let q = Vector6::new(p.x, p.y, p.z, 0.0, 0.0, 0.0);
    match g.leg_lengths(&q) {
        Err(KinematicsError::ZeroLengthLeg { leg, length }) => {
            assert_eq!(leg, 1);
            assert!(length < MIN_LEG_LENGTH);
        }
        other => panic!("{other:?}"),
    }
}
