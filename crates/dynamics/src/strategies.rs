//! Proptest strategies for platform states, leg forces, valid disturbance terms and bodies.

use crate::body::RigidBody;
use crate::disturbance::{DisturbanceSpec, WrenchComponent};
use crate::platform::STATE_DIM;
use nalgebra::{Rotation3, Unit, Vector3};
use proptest::prelude::*;
use stewart_kinematics::strategies::pose_and_velocity;

pub use stewart_kinematics::strategies::leg_forces;

/// A platform state [q, q̇] at a reachable pose of the SPEC §2 platform.
pub fn state() -> impl Strategy<Value = [f64; STATE_DIM]> {
    pose_and_velocity().prop_map(|(q, qd)| {
        let mut s = [0.0; STATE_DIM];
        s[..6].copy_from_slice(q.as_slice());
        s[6..].copy_from_slice(qd.as_slice());
        s
    })
}

/// Any wrench component.
pub fn component() -> impl Strategy<Value = WrenchComponent> {
    prop_oneof![
        Just(WrenchComponent::Fx),
        Just(WrenchComponent::Fy),
        Just(WrenchComponent::Fz),
        Just(WrenchComponent::Mx),
        Just(WrenchComponent::My),
        Just(WrenchComponent::Mz),
    ]
}

/// A valid disturbance term on [0, 10] s: a pulse or a square wave.
pub fn disturbance_spec() -> impl Strategy<Value = DisturbanceSpec> {
    (
        component(),
        0.0..10.0f64,
        0.0..10.0f64,
        -5.0..5.0f64,
        proptest::option::of((0.01..2.0f64, proptest::option::of(0.0..=1.0f64))),
    )
        .prop_map(|(component, a, b, amplitude, wave)| DisturbanceSpec {
            component,
            start: a.min(b),
            end: a.max(b),
            amplitude,
            period: wave.map(|w| w.0),
            duty: wave.and_then(|w| w.1),
        })
}

/// A payload-sized uniform body: a box (edges 0–0.2 m, a plate when one is 0) or a cylinder
/// (radius 0.01–0.1 m, height 0–0.2 m) of 0.05–2 kg, turned by any rotation about its centre
/// of mass and placed within 0.1 m of P.
pub fn rigid_body() -> impl Strategy<Value = RigidBody> {
    let shape = prop_oneof![
        (0.05..2.0f64, proptest::array::uniform3(0.0..0.2f64))
            .prop_filter(
                "a rod or a point has no positive-definite inertia",
                |(m, e)| { RigidBody::box_body(*m, *e).is_ok() }
            )
            .prop_map(|(m, e)| RigidBody::box_body(m, e).unwrap()),
        (0.05..2.0f64, 0.01..0.1f64, 0.0..0.2f64)
            .prop_map(|(m, r, h)| RigidBody::cylinder(m, r, h).unwrap()),
    ];
    (
        shape,
        proptest::array::uniform3(-1.0..1.0f64),
        -3.2..3.2f64,
        proptest::array::uniform3(-0.1..0.1f64),
    )
        .prop_filter_map("a zero rotation axis", |(body, axis, angle, com)| {
            let axis = Unit::try_new(Vector3::from(axis), 1e-6)?;
            let r = Rotation3::from_axis_angle(&axis, angle).into_inner();
            RigidBody::new(
                body.mass(),
                Vector3::from(com),
                r * body.inertia() * r.transpose(),
            )
            .ok()
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inertia::check_inertia;

    proptest! {
        #[test]
        fn generated_bodies_combine_into_bodies(a in rigid_body(), b in rigid_body()) {
            prop_assert!(check_inertia(a.combine(&b).inertia()).is_ok());
        }
    }

    proptest! {
        #[test]
        fn generated_terms_validate(spec in disturbance_spec()) {
            prop_assert!(spec.validate(0).is_ok());
        }
    }
}
