//! The synthetic excitation log (for benchmarks and tests of the numerics) carries the friction
//! its documentation states, 2 l̇ + 0.3 tanh(l̇/10⁻³) on every leg, and the body it names:
//! identified with friction, both come back; its rows are numbered as a file's.

use stewart_dynamics::regressor::InertialParameters;
use stewart_identify::synthetic::{excitation_body, excitation_log};
use stewart_identify::{IdentifyOptions, identify};
use stewart_kinematics::Geometry;

#[test]
fn the_excitation_log_has_its_stated_friction_and_body() {
    let geometry = Geometry::paper();
    let log = excitation_log(6000, &geometry).unwrap();
    // Numbered as the rows of a file under its header: lines 2, 3, ….
    assert_eq!(log.lines, (2..6002).collect::<Vec<_>>());
    let (mass, payload) = excitation_body();
    let options = IdentifyOptions {
        friction: true,
        typical_mass: mass,
        ..IdentifyOptions::default()
    };
    let id = identify(&[log], &geometry, &options).unwrap();
    let (b, fc) = id.friction().unwrap();
    for i in 0..6 {
        assert!((b[i] - 2.0).abs() < 0.02 * 2.0, "b{}: {}", i + 1, b[i]);
        assert!((fc[i] - 0.3).abs() < 0.02 * 0.3, "fc{}: {}", i + 1, fc[i]);
    }
    let pi = InertialParameters::from_body(mass, &payload).to_vector();
    assert!(
        (id.estimate[0] - pi[0]).abs() < 0.01 * pi[0],
        "{} vs {}",
        id.estimate[0],
        pi[0]
    );
}
