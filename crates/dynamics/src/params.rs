//! Rigid-body parameters of the moving platform.

use crate::errors::DynamicsError;
use nalgebra::{Matrix3, Vector3};

/// Mass properties of the platform and gravity (SPEC §2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBodyParams {
    /// Mass m, kg.
    pub mass: f64,
    /// Principal moments of inertia about P in the platform frame, I_B = diag(inertia), kg·m².
    pub inertia: Vector3<f64>,
    /// Gravitational acceleration g along −z of frame A, m/s².
    pub gravity: f64,
}

impl RigidBodyParams {
    /// The paper's values: m = 1.1324 kg, I_B = diag(0.0025, 0.0025, 0.005) kg·m², g = 9.81 m/s².
    pub fn paper() -> Self {
        Self {
            mass: 1.1324,
            inertia: Vector3::new(0.0025, 0.0025, 0.005),
            gravity: 9.81,
        }
    }

    /// Checks m > 0, every principal moment > 0 (I_B positive definite) and finite gravity.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(DynamicsError::InvalidMass { mass: self.mass });
        }
        if let Some(axis) =
            (0..3).find(|&i| !(self.inertia[i].is_finite() && self.inertia[i] > 0.0))
        {
            return Err(DynamicsError::NonPositiveDefiniteInertia {
                axis,
                value: self.inertia[axis],
            });
        }
        if !self.gravity.is_finite() {
            return Err(DynamicsError::InvalidGravity {
                gravity: self.gravity,
            });
        }
        Ok(())
    }

    /// I_B as a matrix.
    pub fn inertia_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&self.inertia)
    }
}

impl Default for RigidBodyParams {
    /// [`RigidBodyParams::paper`].
    fn default() -> Self {
        Self::paper()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_the_bad_parameter() {
        assert!(RigidBodyParams::paper().validate().is_ok());
        let p = RigidBodyParams {
            mass: -1.0,
            ..RigidBodyParams::paper()
        };
        assert_eq!(p.validate(), Err(DynamicsError::InvalidMass { mass: -1.0 }));
        let p = RigidBodyParams {
            inertia: Vector3::new(0.0025, 0.0, 0.005),
            ..RigidBodyParams::paper()
        };
        assert_eq!(
            p.validate(),
            Err(DynamicsError::NonPositiveDefiniteInertia {
                axis: 1,
                value: 0.0
            })
        );
        let p = RigidBodyParams {
            gravity: f64::NAN,
            ..RigidBodyParams::paper()
        };
        assert!(matches!(
            p.validate(),
            Err(DynamicsError::InvalidGravity { .. })
        ));
    }
}
