//! Inverse kinematics: leg vectors, lengths and unit vectors (SPEC §2).

use crate::errors::KinematicsError;
use crate::geometry::Geometry;
use crate::rotation::EulerTrig;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Below this length (m) a leg has no defined direction.
pub const MIN_LEG_LENGTH: f64 = 1e-12;

/// The six legs at one pose: Lᵢ = p + R bᵢᴮ − aᵢ, lᵢ = |Lᵢ|, ŝᵢ = Lᵢ/lᵢ, bᵢ = R bᵢᴮ.
#[derive(Debug, Clone, PartialEq)]
pub struct Legs {
    /// Leg lengths lᵢ, m.
    pub lengths: Vector6<f64>,
    /// Unit vectors ŝᵢ along the legs (base to platform), frame A.
    pub units: [Vector3<f64>; 6],
    /// Platform anchors rotated into frame A, bᵢ = R bᵢᴮ (lever arms about P), m.
    pub arms: [Vector3<f64>; 6],
}

impl Legs {
    /// J₁ with rows [ŝᵢᵀ, (bᵢ × ŝᵢ)ᵀ]: l̇ = J₁·[ṗ; ω], SPEC §2.
    pub fn j1(&self) -> Matrix6<f64> {
        let mut j = Matrix6::zeros();
        for i in 0..6 {
            let s = &self.units[i];
            let m = self.arms[i].cross(s);
            for c in 0..3 {
                j[(i, c)] = s[c];
                j[(i, c + 3)] = m[c];
            }
        }
        j
    }
}

/// Checks that every component of `v` is finite.
pub(crate) fn check_finite6(what: &'static str, v: &Vector6<f64>) -> Result<(), KinematicsError> {
    match v.iter().position(|c| !c.is_finite()) {
        Some(index) => Err(KinematicsError::NonFinite {
            what,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

impl Geometry {
    /// Inverse kinematics at q = [x, y, z, φ, θ, ψ], SPEC §2.
    pub fn legs(&self, q: &Vector6<f64>) -> Result<Legs, KinematicsError> {
        check_finite6("pose", q)?;
        let trig = EulerTrig::new(&q.fixed_rows::<3>(3).into_owned());
        self.legs_with_trig(q, &trig)
    }

    /// Inverse kinematics with the Euler trigonometry of q[3..6] already evaluated (q assumed finite).
    #[inline]
    pub fn legs_with_trig(
        &self,
        q: &Vector6<f64>,
        trig: &EulerTrig,
    ) -> Result<Legs, KinematicsError> {
        self.legs_at(&Vector3::new(q[0], q[1], q[2]), &trig.rotation())
    }

    /// Inverse kinematics from the position p and the rotation matrix R (both assumed finite).
    #[inline]
    pub fn legs_at(&self, p: &Vector3<f64>, r: &Matrix3<f64>) -> Result<Legs, KinematicsError> {
        let mut lengths = Vector6::zeros();
        let mut units = [Vector3::zeros(); 6];
        let mut arms = [Vector3::zeros(); 6];
        for i in 0..6 {
            let b = r * self.platform_anchors()[i];
            let leg = p + b - self.base_anchors()[i];
            let l = leg.norm();
            if !l.is_finite() {
                // A pose too far out (x = 1e300) overflows the length: not a zero-length leg.
                return Err(KinematicsError::NonFinite {
                    what: "leg length (the pose is too far out to compute it)",
                    index: i,
                    value: l,
                });
            }
            if l < MIN_LEG_LENGTH {
                return Err(KinematicsError::ZeroLengthLeg {
                    leg: i + 1,
                    length: l,
                });
            }
            lengths[i] = l;
            units[i] = leg / l;
            arms[i] = b;
        }
        Ok(Legs {
            lengths,
            units,
            arms,
        })
    }

    /// The leg lengths alone at q.
    pub fn leg_lengths(&self, q: &Vector6<f64>) -> Result<Vector6<f64>, KinematicsError> {
        Ok(self.legs(q)?.lengths)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neutral_pose_has_six_equal_legs() {
        let g = Geometry::paper();
        let legs = g
            .legs(&Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0))
            .unwrap();
        for i in 0..6 {
            assert!((legs.lengths[i] - legs.lengths[0]).abs() < 1e-15);
            assert!((legs.units[i].norm() - 1.0).abs() < 1e-15);
            let rebuilt = legs.arms[i] - g.base_anchors()[i] + Vector3::new(0.0, 0.0, 0.25);
            assert!((rebuilt - legs.units[i] * legs.lengths[i]).norm() < 1e-15);
        }
    }

    #[test]
    fn zero_length_leg_and_nan_pose_are_errors() {
        let g = Geometry::paper();
        // Put platform anchor 1 exactly on base anchor 1 with a level pose.
        let d = g.base_anchors()[0] - g.platform_anchors()[0];
        let q = Vector6::new(d.x, d.y, d.z, 0.0, 0.0, 0.0);
        assert!(matches!(
            g.legs(&q),
            Err(KinematicsError::ZeroLengthLeg { leg: 1, .. })
        ));
        let q = Vector6::new(0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0);
        assert!(matches!(
            g.legs(&q),
            Err(KinematicsError::NonFinite {
                what: "pose",
                index: 2,
                ..
            })
        ));
    }
}
