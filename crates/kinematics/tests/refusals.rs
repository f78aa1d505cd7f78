//! Refusals that name what is wrong (survivors of `cargo mutants`, see MUTANTS.md).

use stewart_kinematics::{FkOptions, Geometry, KinematicsError, Vector6};

/// A geometry parameter error names its constructor argument.
#[test]
fn geometry_errors_name_their_field() {
    let cases = [
        (Geometry::from_radii(-0.2, 0.1, 0.3, 1.7), "base_radius"),
        (
            Geometry::from_radii(0.2, f64::NAN, 0.3, 1.7),
            "platform_radius",
        ),
        (
            Geometry::from_radii(0.2, 0.1, 3.0, 1.7),
            "base_joint_spacing",
        ),
        (
            Geometry::from_radii(0.2, 0.1, 0.3, 0.3),
            "platform_joint_spacing",
        ),
    ];
    for (result, field) in cases {
        let err = result.unwrap_err();
        assert_eq!(err.field(), Some(field), "{err}");
    }
}

/// Forward kinematics refuses a tolerance of zero (it could never be met) and a negative one.
#[test]
fn forward_kinematics_refuses_a_zero_tolerance() {
    let g = Geometry::paper();
    let q = Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0);
    let lengths = g.leg_lengths(&q).unwrap();
    for tolerance in [0.0, -1e-9, f64::NAN] {
        let opts = FkOptions {
            tolerance,
            ..FkOptions::default()
        };
        let err = g.forward(&lengths, &q, &opts).unwrap_err();
        assert!(
            matches!(
                err,
                KinematicsError::InvalidFkOption {
                    field: "tolerance",
                    ..
                }
            ),
            "{err}"
        );
    }
    assert!(g.forward(&lengths, &q, &FkOptions::default()).is_ok());
}
