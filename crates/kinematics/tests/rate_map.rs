//! E(η) and Ė(η, η̇) against an independent construction: the columns of E are the axes of
//! the three elementary rotations, (Rz Ry x̂, Rz ŷ, ẑ), built here from rotation matrices, and
//! Ė is the central difference of that E along η̇ (h = 1e-6, error O(h²)).

use proptest::prelude::*;
use stewart_kinematics::{EulerTrig, Matrix3, Vector3};

fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// E with ω = ψ̇ ẑ + θ̇ Rz ŷ + φ̇ Rz Ry x̂ (η = [φ, θ, ψ]).
fn rate_map(eta: &Vector3<f64>) -> Matrix3<f64> {
    let rz = rot_z(eta[2]);
    Matrix3::from_columns(&[
        rz * rot_y(eta[1]) * Vector3::x(),
        rz * Vector3::y(),
        Vector3::z(),
    ])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn rate_map_and_its_rate_match_an_independent_construction(
        eta in proptest::array::uniform3(-0.5..=0.5f64),
        rate in proptest::array::uniform3(-2.0..=2.0f64),
    ) {
        let (eta, rate) = (Vector3::from(eta), Vector3::from(rate));
        let trig = EulerTrig::new(&eta);
        prop_assert!((trig.rate_map() - rate_map(&eta)).amax() <= 1e-15);
        let omega: Vector3<f64> = rate_map(&eta) * rate;
        prop_assert!((trig.omega(&rate) - omega).amax() <= 1e-14);
        let h = 1e-6;
        let fd = (rate_map(&(eta + rate * h)) - rate_map(&(eta - rate * h))) / (2.0 * h);
        let err = (trig.rate_map_dot(&rate) - fd).amax();
        prop_assert!(err <= 1e-8 * (1.0 + rate.amax().powi(3)), "Ė off by {err:e}");
    }
}
