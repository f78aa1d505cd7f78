//! The platform pose: position of P in frame A and ZYX Euler angles.

use crate::rotation::rotation;
use nalgebra::{Matrix3, Vector3, Vector6};

/// A platform pose, q = [x, y, z, φ, θ, ψ] split into its two halves (SPEC §2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// Position p of the platform centre P in frame A, m.
    pub position: Vector3<f64>,
    /// Euler angles η = [φ, θ, ψ], rad.
    pub euler: Vector3<f64>,
}

impl Pose {
    /// A pose from its position and Euler angles.
    pub fn new(position: Vector3<f64>, euler: Vector3<f64>) -> Self {
        Self { position, euler }
    }

    /// Splits the generalised coordinates q = [x, y, z, φ, θ, ψ].
    pub fn from_q(q: &Vector6<f64>) -> Self {
        Self {
            position: q.fixed_rows::<3>(0).into_owned(),
            euler: q.fixed_rows::<3>(3).into_owned(),
        }
    }

    /// The generalised coordinates q = [x, y, z, φ, θ, ψ].
    pub fn to_q(&self) -> Vector6<f64> {
        let mut q = Vector6::zeros();
        q.fixed_rows_mut::<3>(0).copy_from(&self.position);
        q.fixed_rows_mut::<3>(3).copy_from(&self.euler);
        q
    }

    /// The platform orientation R = Rz(ψ)·Ry(θ)·Rx(φ).
    pub fn rotation(&self) -> Matrix3<f64> {
        rotation(&self.euler)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn q_round_trip_keeps_the_order() {
        let q = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        let pose = Pose::from_q(&q);
        assert_eq!(pose.position, Vector3::new(1.0, 2.0, 3.0));
        assert_eq!(pose.euler, Vector3::new(4.0, 5.0, 6.0));
        assert_eq!(pose.to_q(), q);
    }
}
