//! Forward kinematics: the pose with given leg lengths, by Newton–Raphson on the IK residual (SPEC §2).

use crate::errors::KinematicsError;
use crate::geometry::Geometry;
use crate::legs::check_finite6;
use crate::rotation::GIMBAL_TOLERANCE;
use nalgebra::{Matrix6, Vector3, Vector6};

/// Largest number of Levenberg–Marquardt iterations of the least-squares fallback.
pub const LEAST_SQUARES_MAX_ITERATIONS: usize = 200;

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

/// The least-squares pose of a Levenberg–Marquardt run.
struct LeastSquares {
    q: Vector6<f64>,
    residual: f64,
    iterations: usize,
}

impl Geometry {
    /// [`Self::forward`]; where Newton–Raphson does not reach the tolerance (near a singular
    /// pose, or for measured lengths that no pose has exactly), the least-squares pose
    /// argmin ‖l(q) − lengths‖₂ by Levenberg–Marquardt from `guess`, accepted if its max-norm
    /// residual is at most `accept` (m), else [`KinematicsError::Stalled`].
    ///
    /// `accept` = 0 is [`Self::forward`] exactly. Does not allocate.
    pub fn forward_least_squares(
        &self,
        lengths: &Vector6<f64>,
        guess: &Vector6<f64>,
        opts: &FkOptions,
        accept: f64,
    ) -> Result<FkSolution, KinematicsError> {
        if !(accept.is_finite() && accept >= 0.0) {
            return Err(KinematicsError::InvalidFkOption {
                field: "accept_residual",
                value: accept,
            });
        }
        let newton = self.forward(lengths, guess, opts);
        let newton_iterations = match newton {
            Err(KinematicsError::NotConverged { iterations, .. }) => iterations,
            Err(KinematicsError::SingularJacobian { iteration }) => iteration,
            _ => return newton,
        };
        if accept == 0.0 {
            return newton;
        }
        let ls = self.levenberg_marquardt(lengths, guess);
        let iterations = newton_iterations + ls.iterations;
        if ls.residual <= accept {
            Ok(FkSolution {
                q: ls.q,
                iterations,
                residual: ls.residual,
            })
        } else {
            Err(KinematicsError::Stalled {
                residual: ls.residual,
                accept,
                iterations,
            })
        }
    }

    /// The residual r = l(q) − lengths and J(q), if q is a regular, finite pose.
    fn residual_and_jacobian(
        &self,
        q: &Vector6<f64>,
        lengths: &Vector6<f64>,
    ) -> Option<(Vector6<f64>, Matrix6<f64>)> {
        if q[4].cos().abs() < GIMBAL_TOLERANCE {
            return None;
        }
        let (legs, j) = self.legs_and_jacobian(q).ok()?;
        let r = legs.lengths - lengths;
        r.iter().all(|c| c.is_finite()).then_some((r, j))
    }

    /// Minimises ‖l(q) − lengths‖₂² from `guess` by Levenberg–Marquardt with Marquardt's
    /// diagonal scaling; stops when no step lowers the cost any more.
    fn levenberg_marquardt(&self, lengths: &Vector6<f64>, guess: &Vector6<f64>) -> LeastSquares {
        let Some((mut r, mut j)) = self.residual_and_jacobian(guess, lengths) else {
            return LeastSquares {
                q: *guess,
                residual: f64::INFINITY,
                iterations: 0,
            };
        };
        let mut q = *guess;
        let mut cost = r.norm_squared();
        let mut mu = 1e-3;
        let mut iterations = 0;
        let mut stalls = 0;
        while iterations < LEAST_SQUARES_MAX_ITERATIONS && mu < 1e16 && cost > 0.0 {
            iterations += 1;
            let jtj = j.tr_mul(&j);
            let gradient = j.tr_mul(&r);
            let scale = jtj.diagonal().max().max(f64::MIN_POSITIVE);
            let mut a = jtj;
            for k in 0..6 {
                a[(k, k)] += mu * jtj[(k, k)].max(1e-12 * scale);
            }
            let Some(step) = a.cholesky().map(|c| c.solve(&gradient)) else {
                mu *= 4.0;
                continue;
            };
            let trial = q - step;
            match self.residual_and_jacobian(&trial, lengths) {
                Some((rt, jt)) if rt.norm_squared() < cost => {
                    let trial_cost = rt.norm_squared();
                    stalls = if cost - trial_cost <= 1e-12 * cost {
                        stalls + 1
                    } else {
                        0
                    };
                    (q, r, j, cost) = (trial, rt, jt, trial_cost);
                    mu = (mu / 3.0).max(1e-12);
                    if stalls >= 3 {
                        break;
                    }
                }
                _ => mu *= 4.0,
            }
        }
        LeastSquares {
            q,
            residual: r.amax(),
            iterations,
        }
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

    #[test]
    fn least_squares_options_are_checked_and_zero_is_newton() {
        let g = Geometry::paper();
        let guess = Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0);
        let opts = FkOptions::default();
        let impossible = Vector6::new(0.3, 0.3, 0.3, 0.3, 0.3, 1.5);
        assert_eq!(
            g.forward_least_squares(&impossible, &guess, &opts, 0.0),
            g.forward(&impossible, &guess, &opts)
        );
        // Far from any pose, the least squares leaves a large residual: refused.
        assert!(matches!(
            g.forward_least_squares(&impossible, &guess, &opts, 1e-6),
            Err(KinematicsError::Stalled { accept, .. }) if accept == 1e-6
        ));
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                g.forward_least_squares(&impossible, &guess, &opts, bad),
                Err(KinematicsError::InvalidFkOption {
                    field: "accept_residual",
                    ..
                })
            ));
        }
    }
}
