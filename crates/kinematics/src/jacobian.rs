//! The q-space Jacobian J(q) = J₁·blockdiag(I₃, E), l̇ = J·q̇ (SPEC §2).

use crate::errors::KinematicsError;
use crate::geometry::Geometry;
use crate::legs::{Legs, check_finite6};
use crate::rotation::EulerTrig;
use nalgebra::{Matrix6, Vector3, Vector6};

/// J = J₁·blockdiag(I₃, E) from legs already computed at Euler angles η.
fn assemble(legs: &Legs, trig: &EulerTrig) -> Matrix6<f64> {
    let e = trig.rate_map();
    let mut j = Matrix6::zeros();
    for i in 0..6 {
        let s = &legs.units[i];
        let m = e.tr_mul(&legs.arms[i].cross(s));
        for c in 0..3 {
            j[(i, c)] = s[c];
            j[(i, c + 3)] = m[c];
        }
    }
    j
}

impl Geometry {
    /// J(q) = J₁·blockdiag(I₃, E), SPEC §2 Jacobian.
    pub fn jacobian(&self, q: &Vector6<f64>) -> Result<Matrix6<f64>, KinematicsError> {
        Ok(self.legs_and_jacobian(q)?.1)
    }

    /// Inverse kinematics and J(q) in one pass (one set of sines and cosines).
    pub fn legs_and_jacobian(
        &self,
        q: &Vector6<f64>,
    ) -> Result<(Legs, Matrix6<f64>), KinematicsError> {
        check_finite6("pose", q)?;
        let trig = EulerTrig::new(&Vector3::new(q[3], q[4], q[5]));
        let legs = self.legs_with_trig(q, &trig)?;
        let j = assemble(&legs, &trig);
        Ok((legs, j))
    }

    /// J(q) from legs already computed at the Euler angles `euler` (no IK recomputation).
    pub fn jacobian_from_legs(&self, legs: &Legs, euler: &Vector3<f64>) -> Matrix6<f64> {
        assemble(legs, &EulerTrig::new(euler))
    }

    /// Leg-length rates l̇ = J(q)·q̇.
    pub fn leg_rates(
        &self,
        q: &Vector6<f64>,
        qd: &Vector6<f64>,
    ) -> Result<Vector6<f64>, KinematicsError> {
        check_finite6("velocity", qd)?;
        Ok(self.jacobian(q)? * qd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::euler_rate_map;

    #[test]
    fn jacobian_is_j1_times_blockdiag_e() {
        let g = Geometry::paper();
        let q = Vector6::new(0.02, -0.03, 0.27, 0.2, -0.3, 0.4);
        let legs = g.legs(&q).unwrap();
        let mut t = Matrix6::identity();
        t.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&euler_rate_map(&Vector3::new(q[3], q[4], q[5])));
        let expected = legs.j1() * t;
        let j = g.jacobian(&q).unwrap();
        assert!((j - expected).abs().max() < 1e-15);
        let euler = Vector3::new(q[3], q[4], q[5]);
        assert_eq!(g.jacobian_from_legs(&legs, &euler), j);
    }
}
