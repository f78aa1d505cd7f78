//! Forward kinematics counts the Newton steps it took into its failure, whichever way the
//! iterations end: at the cap, when an iterate leaves the box of sensible poses (1e3 rad,
//! 1e6 m), or when an iterate has no legs.

use stewart_kinematics::{FkOptions, Geometry, KinematicsError, Vector6};

/// Lengths no pose has, from which Newton–Raphson leaves the sensible poses after a few steps.
const DIVERGING: [[f64; 6]; 5] = [
    [0.25, 0.9, 0.25, 0.25, 0.25, 0.25],
    [0.2, 0.2, 0.6, 0.6, 0.2, 0.2],
    [0.3, 0.3, 0.3, 0.3, 0.3, 1.5],
    [0.5, 0.5, 0.5, 0.5, 0.5, 0.1],
    [100.0, 0.3, 0.3, 0.3, 0.3, 0.3],
];

fn steps(g: &Geometry, lengths: &Vector6<f64>, max_iterations: usize) -> usize {
    let guess = Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0);
    let opts = FkOptions {
        max_iterations,
        ..FkOptions::default()
    };
    match g.forward(lengths, &guess, &opts) {
        Err(KinematicsError::NotConverged {
            iterations,
            residual,
        }) => {
            assert!(
                residual.is_finite() && residual > opts.tolerance,
                "{residual}"
            );
            iterations
        }
        other => panic!("{lengths:?}, at most {max_iterations}: {other:?}"),
    }
}

/// With a cap of m steps the failure reports min(m, n), n the steps before Newton gave up by
/// itself (n < 40 here): a cap below n stops it after m steps, and one above n lets it take
/// its n.
#[test]
fn a_failed_solve_reports_the_steps_it_took() {
    let g = Geometry::paper();
    for l in DIVERGING {
        let lengths = Vector6::from(l);
        let n = steps(&g, &lengths, 40);
        assert!((1..40).contains(&n), "{l:?}: {n}");
        for m in 0..40 {
            assert_eq!(steps(&g, &lengths, m), m.min(n), "{l:?}, at most {m}");
        }
    }
}
