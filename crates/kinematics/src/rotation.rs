//! ZYX rotation and the frame-A Euler-rate map E of SPEC §2.

use crate::errors::KinematicsError;
use nalgebra::{Matrix3, Vector3};

/// Below this |cos θ| the Euler-rate map is treated as singular.
pub const GIMBAL_TOLERANCE: f64 = 1e-9;

/// Sines and cosines of the Euler angles η = [φ, θ, ψ], evaluated once to build R, E, Ė and E⁻¹.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EulerTrig {
    theta: f64,
    sphi: f64,
    cphi: f64,
    stheta: f64,
    ctheta: f64,
    spsi: f64,
    cpsi: f64,
}

impl EulerTrig {
    /// Trigonometric values of η = [φ, θ, ψ].
    #[inline]
    pub fn new(euler: &Vector3<f64>) -> Self {
        let (sphi, cphi) = euler[0].sin_cos();
        let (stheta, ctheta) = euler[1].sin_cos();
        let (spsi, cpsi) = euler[2].sin_cos();
        Self {
            theta: euler[1],
            sphi,
            cphi,
            stheta,
            ctheta,
            spsi,
            cpsi,
        }
    }

    /// R = Rz(ψ)·Ry(θ)·Rx(φ), SPEC §2 (r31 = −sin θ).
    #[inline]
    pub fn rotation(&self) -> Matrix3<f64> {
        let Self {
            theta: _,
            sphi,
            cphi,
            stheta,
            ctheta,
            spsi,
            cpsi,
        } = *self;
        Matrix3::new(
            cpsi * ctheta,
            cpsi * stheta * sphi - spsi * cphi,
            cpsi * stheta * cphi + spsi * sphi,
            spsi * ctheta,
            spsi * stheta * sphi + cpsi * cphi,
            spsi * stheta * cphi - cpsi * sphi,
            -stheta,
            ctheta * sphi,
            ctheta * cphi,
        )
    }

    /// E(η) with ω = E·η̇ in frame A, SPEC §2.
    #[inline]
    pub fn rate_map(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.cpsi * self.ctheta,
            -self.spsi,
            0.0,
            self.spsi * self.ctheta,
            self.cpsi,
            0.0,
            -self.stheta,
            0.0,
            1.0,
        )
    }

    /// ω = E·η̇ without forming E.
    #[inline]
    pub fn omega(&self, rate: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            self.cpsi * self.ctheta * rate[0] - self.spsi * rate[1],
            self.spsi * self.ctheta * rate[0] + self.cpsi * rate[1],
            -self.stheta * rate[0] + rate[2],
        )
    }

    /// Ė(η, η̇), the time derivative of E along η̇.
    #[inline]
    pub fn rate_map_dot(&self, rate: &Vector3<f64>) -> Matrix3<f64> {
        let (td, pd) = (rate[1], rate[2]);
        Matrix3::new(
            -self.spsi * pd * self.ctheta - self.cpsi * self.stheta * td,
            -self.cpsi * pd,
            0.0,
            self.cpsi * pd * self.ctheta - self.spsi * self.stheta * td,
            -self.spsi * pd,
            0.0,
            -self.ctheta * td,
            0.0,
            0.0,
        )
    }

    /// Solves E·x = v in closed form (det E = cos θ).
    #[inline]
    pub fn rate_map_solve(&self, v: &Vector3<f64>) -> Result<Vector3<f64>, KinematicsError> {
        if self.ctheta.is_nan() || self.ctheta.abs() < GIMBAL_TOLERANCE {
            return Err(KinematicsError::EulerSingular {
                theta: self.theta,
                cos_theta: self.ctheta,
            });
        }
        let x0 = (self.cpsi * v[0] + self.spsi * v[1]) / self.ctheta;
        let x1 = -self.spsi * v[0] + self.cpsi * v[1];
        let x2 = v[2] + self.stheta * x0;
        Ok(Vector3::new(x0, x1, x2))
    }
}

/// Rotation matrix R = Rz(ψ)·Ry(θ)·Rx(φ) of the Euler angles η = [φ, θ, ψ], SPEC §2.
pub fn rotation(euler: &Vector3<f64>) -> Matrix3<f64> {
    EulerTrig::new(euler).rotation()
}

/// Frame-A Euler-rate map E(η), ω = E·η̇, SPEC §2 [decision].
pub fn euler_rate_map(euler: &Vector3<f64>) -> Matrix3<f64> {
    EulerTrig::new(euler).rate_map()
}

/// Time derivative Ė of the Euler-rate map along the Euler rates η̇.
pub fn euler_rate_map_dot(euler: &Vector3<f64>, euler_rate: &Vector3<f64>) -> Matrix3<f64> {
    EulerTrig::new(euler).rate_map_dot(euler_rate)
}

/// Solves E(η)·x = v (e.g. η̇ from ω); fails at cos θ = 0 (gimbal lock).
pub fn euler_rate_map_solve(
    euler: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Result<Vector3<f64>, KinematicsError> {
    EulerTrig::new(euler).rate_map_solve(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rx(a: f64) -> Matrix3<f64> {
        let (s, c) = a.sin_cos();
        Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
    }
    fn ry(a: f64) -> Matrix3<f64> {
        let (s, c) = a.sin_cos();
        Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
    }
    fn rz(a: f64) -> Matrix3<f64> {
        let (s, c) = a.sin_cos();
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    }

    #[test]
    fn rotation_is_the_zyx_product() {
        let eta = Vector3::new(0.3, -0.7, 1.9);
        let expected = rz(eta[2]) * ry(eta[1]) * rx(eta[0]);
        assert!((rotation(&eta) - expected).abs().max() < 1e-15);
        assert!((rotation(&eta)[(2, 0)] + eta[1].sin()).abs() < 1e-15);
    }

    #[test]
    fn rate_map_gives_the_frame_a_angular_velocity() {
        // ω̂ = Ṙ Rᵀ by central differences along η(t) = η0 + t·η̇.
        let eta = Vector3::new(0.4, 0.2, -0.8);
        let rate = Vector3::new(0.7, -1.3, 0.5);
        let h = 1e-6;
        let rdot = (rotation(&(eta + rate * h)) - rotation(&(eta - rate * h))) / (2.0 * h);
        let w = rdot * rotation(&eta).transpose();
        let omega_fd = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        let omega = euler_rate_map(&eta) * rate;
        assert!((omega - omega_fd).norm() < 1e-9 * omega.norm());
        assert!((EulerTrig::new(&eta).omega(&rate) - omega).norm() < 1e-15);
    }

    #[test]
    fn closed_form_solve_inverts_e() {
        let eta = Vector3::new(-0.2, 1.1, 2.5);
        let v = Vector3::new(0.3, -0.4, 0.9);
        let x = euler_rate_map_solve(&eta, &v).unwrap();
        assert!((euler_rate_map(&eta) * x - v).norm() < 1e-14);
        let lock = Vector3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0);
        assert!(matches!(
            euler_rate_map_solve(&lock, &v),
            Err(KinematicsError::EulerSingular { .. })
        ));
    }
}
