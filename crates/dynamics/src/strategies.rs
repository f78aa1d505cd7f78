//! Proptest strategies for platform states, leg forces and valid disturbance terms.

use crate::disturbance::{DisturbanceSpec, WrenchComponent};
use crate::platform::STATE_DIM;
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

#[cfg(test)]
mod tests {
    use super::*;

    proptest! {
        #[test]
        fn generated_terms_validate(spec in disturbance_spec()) {
            prop_assert!(spec.validate(0).is_ok());
        }
    }
}
