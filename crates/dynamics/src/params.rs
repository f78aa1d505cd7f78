//! Rigid-body parameters of the moving platform.

use crate::errors::DynamicsError;
use crate::inertia::SYMMETRY_TOLERANCE;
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

/// A payload body (SPEC §9): the centre of mass off P and a full inertia tensor about it.
///
/// The centre of mass is at P + R c; gravity acts there. The generalised coordinates stay the
/// pose of P, and disturbance wrenches act at P.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    /// c, m, in the platform frame.
    pub com_offset: Vector3<f64>,
    /// I_c, kg·m², about the centre of mass in the platform frame (symmetric positive definite).
    pub inertia: Matrix3<f64>,
}

impl Payload {
    /// A centre-of-mass offset with the principal moments `inertia` (a diagonal I_c).
    pub fn principal(com_offset: Vector3<f64>, inertia: Vector3<f64>) -> Self {
        Self {
            com_offset,
            inertia: Matrix3::from_diagonal(&inertia),
        }
    }

    /// Checks a finite c and a finite, symmetric (to 1e-12 relative) positive-definite I_c;
    /// returns the payload with I_c symmetrised exactly.
    pub fn validate(&self) -> Result<Self, DynamicsError> {
        if let Some(axis) = (0..3).find(|&i| !self.com_offset[i].is_finite()) {
            return Err(DynamicsError::NonFiniteComOffset {
                axis,
                value: self.com_offset[axis],
            });
        }
        if let Some(k) = (0..9).find(|&k| !self.inertia[(k / 3, k % 3)].is_finite()) {
            let (row, col) = (k / 3, k % 3);
            return Err(DynamicsError::NonFiniteInertia {
                row,
                col,
                value: self.inertia[(row, col)],
            });
        }
        let asymmetry = (self.inertia - self.inertia.transpose()).amax();
        if asymmetry > SYMMETRY_TOLERANCE * self.inertia.amax() {
            return Err(DynamicsError::AsymmetricInertia { asymmetry });
        }
        let inertia = (self.inertia + self.inertia.transpose()) * 0.5;
        let smallest = inertia.symmetric_eigenvalues().min();
        if inertia.cholesky().is_none() || smallest.is_nan() || smallest <= 0.0 {
            return Err(DynamicsError::InertiaNotPositiveDefinite {
                smallest_eigenvalue: smallest,
            });
        }
        Ok(Self {
            com_offset: self.com_offset,
            inertia,
        })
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
    fn payload_validation_names_the_bad_parameter() {
        let good = Payload::principal(Vector3::new(0.0, 0.01, -0.02), Vector3::new(1.0, 2.0, 3.0));
        assert_eq!(good.validate(), Ok(good));
        let bad = Payload {
            com_offset: Vector3::new(0.0, f64::NAN, 0.0),
            ..good
        };
        let err = bad.validate().unwrap_err();
        assert_eq!(err.field().as_deref(), Some("com_offset[1]"));
        let mut asym = good;
        asym.inertia[(0, 1)] = 0.1;
        let err = asym.validate().unwrap_err();
        assert!(
            matches!(err, DynamicsError::AsymmetricInertia { .. }),
            "{err}"
        );
        assert_eq!(err.field().as_deref(), Some("inertia"));
        // Symmetric, positive diagonal, but an eigenvalue of 1 − 2 < 0.
        let indefinite = Payload {
            com_offset: Vector3::zeros(),
            inertia: Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        };
        let err = indefinite.validate().unwrap_err();
        assert!(
            matches!(err, DynamicsError::InertiaNotPositiveDefinite { smallest_eigenvalue }
                if (smallest_eigenvalue + 1.0).abs() < 1e-12),
            "{err}"
        );
        assert_eq!(err.field().as_deref(), Some("inertia"));
        let mut inf = good;
        inf.inertia[(2, 1)] = f64::INFINITY;
        assert_eq!(
            inf.validate().unwrap_err().field().as_deref(),
            Some("inertia[2][1]")
        );
    }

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
