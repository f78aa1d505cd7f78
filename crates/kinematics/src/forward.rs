//! Forward kinematics: the pose with given leg lengths, by Newton–Raphson on the IK residual (SPEC §2).

use crate::errors::KinematicsError;
use crate::geometry::Geometry;
use crate::legs::check_finite6;
use crate::rotation::GIMBAL_TOLERANCE;
use nalgebra::{Vector3, Vector6};

/// Stopping rules of the Newton–Raphson forward kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkOptions {
    /// Converged when max |lᵢ(q) − lᵢ| ≤ tolerance, m.
    pub tolerance: f64,
    /// Newton steps allowed before giving up.
    pub max_iterations: usize,
}

impl Default for FkOptions {
    /// tolerance 1e-13 m, 50 iterations.
    fn default() -> Self {
        Self {
            tolerance: 1e-13,
            max_iterations: 50,
        }
    }
}

/// A converged forward-kinematics result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkSolution {
    /// The pose q = [x, y, z, φ, θ, ψ].
    pub q: Vector6<f64>,
    /// Newton steps taken.
    pub iterations: usize,
    /// Max-norm leg-length residual at q, m.
    pub residual: f64,
}

impl Geometry {
    /// Solves l(q) = `lengths` for q by Newton–Raphson from `guess` (l(q) the IK of SPEC §2).
    ///
    /// Either converges to the tolerance or fails with a typed error; a non-finite or
    /// degenerate iterate counts as a failure, never as a solution.
    pub fn forward(
        &self,
        lengths: &Vector6<f64>,
        guess: &Vector6<f64>,
        opts: &FkOptions,
    ) -> Result<FkSolution, KinematicsError> {
        if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) {
            return Err(KinematicsError::InvalidFkOption {
                field: "tolerance",
                value: opts.tolerance,
            });
        }
        check_finite6("leg lengths", lengths)?;
        if let Some(i) = (0..6).find(|&i| lengths[i] <= 0.0) {
            return Err(KinematicsError::NonPositiveLength {
                leg: i + 1,
                length: lengths[i],
            });
        }
        check_finite6("guess", guess)?;
        let mut q = *guess;
        let mut residual = f64::INFINITY;
        for iteration in 0..=opts.max_iterations {
            let (legs, j) = match self.legs_and_jacobian(&q) {
                Ok(v) => v,
                Err(_) => {
                    return Err(KinematicsError::NotConverged {
                        residual,
                        iterations: iteration,
                    });
                }
            };
            if q[4].cos().abs() < GIMBAL_TOLERANCE {
                return Err(KinematicsError::SingularJacobian { iteration });
            }
            let r = legs.lengths - lengths;
            residual = r.amax();
            if residual <= opts.tolerance {
                return Ok(FkSolution {
                    q,
                    iterations: iteration,
                    residual,
                });
            }
            if iteration == opts.max_iterations {
                break;
            }
            let step = j
                .lu()
                .solve(&r)
                .filter(|s| s.iter().all(|c| c.is_finite()))
                .ok_or(KinematicsError::SingularJacobian { iteration })?;
            q -= step;
            if Vector3::new(q[3], q[4], q[5]).amax() > 1e3 || q.amax() > 1e6 {
                return Err(KinematicsError::NotConverged {
                    residual,
                    iterations: iteration + 1,
                });
            }
        }
        Err(KinematicsError::NotConverged {
            residual,
            iterations: opts.max_iterations,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_pose_from_its_legs() {
        let g = Geometry::paper();
        let q = Vector6::new(0.03, -0.02, 0.28, 0.3, -0.2, 0.4);
        let l = g.leg_lengths(&q).unwrap();
        let guess = Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0);
        let sol = g.forward(&l, &guess, &FkOptions::default()).unwrap();
        assert!((sol.q - q).amax() < 1e-10, "{:?}", sol);
        assert!(sol.residual <= 1e-13 && sol.iterations > 0);
    }

    #[test]
    fn bad_options_and_lengths_are_typed_errors() {
        let g = Geometry::paper();
        let guess = Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0);
        let l = Vector6::repeat(0.3);
        let opts = FkOptions {
            tolerance: -1.0,
            ..FkOptions::default()
        };
        assert!(matches!(
            g.forward(&l, &guess, &opts),
            Err(KinematicsError::InvalidFkOption {
                field: "tolerance",
                ..
            })
        ));
        let mut bad = l;
        bad[4] = -0.1;
        assert_eq!(
            g.forward(&bad, &guess, &FkOptions::default()),
            Err(KinematicsError::NonPositiveLength {
                leg: 5,
                length: -0.1
            })
        );
    }
}
