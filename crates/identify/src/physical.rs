//! The physically consistent estimate (SPEC §13): the inertial parameters nearest the
//! least-squares estimate, in the data's own metric, among bodies that can exist.
//!
//! The parameters π = [m, h, I_P] (h = m c, I_P about P) are those of a body exactly when its
//! pseudo-inertia J = [[Σ, h], [hᵀ, m]] is positive semidefinite, where Σ = ½tr(I_P)·1 − I_P =
//! ∫ρ r rᵀ is the second-moment matrix about P: J ≻ 0 is m > 0 with Σ − h hᵀ/m ≻ 0, the second
//! moments about the centre of mass, which is the strict triangle inequality of the principal
//! moments. J is linear in π, so the physical set is a convex cone.
//!
//! With the least-squares factor R₁₁ of [A | b], ‖A θ − b‖² = ‖R₁₁(θ − θ̂)‖² + ρ², so the
//! physical estimate minimises f(θ) = ‖R₁₁(θ − θ̂)‖² subject to J(π) ⪰ 0 (friction, if any,
//! stays free): a convex problem with a unique minimum, which is θ̂ itself when θ̂ is a body
//! (then θ̂ is kept as it is). Otherwise the minimum lies on the boundary (a body flat in some
//! direction), and it is found by a log-determinant barrier: Newton's method on
//! f(θ) − τ log det J(π) from θ̂ moved into the cone, for τ falling by tens, until the bound
//! 4τ on f's distance from its minimum is 1e-12 of the residual. Every iterate has J ≻ 0.
//!
//! The barrier works on θ itself, where the problem is convex. The log-Cholesky
//! parametrisation J = U Uᵀ (U upper triangular with diagonal e^{αᵢ}) also covers exactly the
//! bodies, but for a boundary solution its minimum is at α → −∞, which Gauss–Newton and damped
//! Newton approach by a few thousandths of α per iteration.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix4, Vector3};
use stewart_dynamics::Payload;
use stewart_dynamics::check_inertia;
use stewart_dynamics::regressor::{INERTIAL_PARAMETERS, InertialParameters};

/// The physically consistent estimate beside the unconstrained one.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicalEstimate {
    /// θ: π (and the friction parameters, when identified), a body's.
    pub estimate: Vec<f64>,
    /// Its mass and payload (c, I_c).
    pub body: (f64, Payload),
    /// Whether the least-squares estimate had to be moved (false: it was a body and is kept).
    pub projected: bool,
    /// ‖A θ − b‖ of this estimate (≥ that of the least-squares one).
    pub residual_norm: f64,
    /// Newton steps of the barrier method (0 when not projected).
    pub iterations: usize,
}

/// The pseudo-inertia J = [[Σ, h], [hᵀ, m]], Σ = ½tr(I_P)·1 − I_P, of inertial parameters.
pub fn pseudo_inertia(pi: &InertialParameters) -> Matrix4<f64> {
    let sigma = Matrix3::identity() * (0.5 * pi.inertia_p.trace()) - pi.inertia_p;
    let h = pi.first_moment;
    let mut j = Matrix4::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&sigma);
    for k in 0..3 {
        j[(k, 3)] = h[k];
        j[(3, k)] = h[k];
    }
    j[(3, 3)] = pi.mass;
    j
}

/// The inertial parameters of a pseudo-inertia (its symmetric part): m = J₃₃, h = J₀..₂,₃,
/// I_P = tr(Σ)·1 − Σ.
pub fn from_pseudo_inertia(j: &Matrix4<f64>) -> InertialParameters {
    let j = (j + j.transpose()) * 0.5;
    let sigma: Matrix3<f64> = j.fixed_view::<3, 3>(0, 0).into_owned();
    InertialParameters {
        mass: j[(3, 3)],
        first_moment: Vector3::new(j[(0, 3)], j[(1, 3)], j[(2, 3)]),
        inertia_p: Matrix3::identity() * sigma.trace() - sigma,
    }
}

/// Whether the parameters are a body's by SPEC §13: m > 0, I_c = I_P + m[c]ₓ² symmetric
/// positive definite with principal moments that satisfy the triangle inequality (to 1e-9).
pub fn is_physical(pi: &InertialParameters) -> bool {
    body_of(pi).is_ok()
}

/// Mass and payload of parameters checked by SPEC §13.
fn body_of(pi: &InertialParameters) -> Result<(f64, Payload), String> {
    let (m, payload) = pi.to_body().map_err(|e| e.to_string())?;
    check_inertia(&payload.inertia).map_err(|e| e.to_string())?;
    Ok((m, payload))
}

/// A pseudo-inertia moved into the positive-definite cone: with the length ℓ = √(|tr Σ|/|m|)
/// that makes its blocks comparable, the eigenvalues of S J S (S = diag(1/ℓ, 1/ℓ, 1/ℓ, 1))
/// are raised to at least 1e-6 of the largest.
fn into_cone(j: &Matrix4<f64>) -> Matrix4<f64> {
    let sigma_trace = (j[(0, 0)] + j[(1, 1)] + j[(2, 2)]).abs();
    let mass = j[(3, 3)].abs();
    let length = if sigma_trace > 0.0 && mass > 0.0 {
        (sigma_trace / mass).sqrt()
    } else {
        1.0
    };
    let s = Matrix4::from_diagonal(&nalgebra::Vector4::new(
        1.0 / length,
        1.0 / length,
        1.0 / length,
        1.0,
    ));
    let eigen = (s * j * s).symmetric_eigen();
    let largest = eigen.eigenvalues.amax().max(f64::MIN_POSITIVE);
    let raised = eigen.eigenvalues.map(|l| l.max(1e-6 * largest));
    let scaled =
        eigen.eigenvectors * Matrix4::from_diagonal(&raised) * eigen.eigenvectors.transpose();
    let s_inv = Matrix4::from_diagonal(&nalgebra::Vector4::new(length, length, length, 1.0));
    s_inv * scaled * s_inv
}

/// The physically consistent estimate of a least-squares solution `x` (π first, then any
/// friction parameters) with factor R₁₁ (`factor`, p×p column-major, from
/// [`crate::lstsq::LstsqSolution::factor`]) and residual norm ρ.
pub fn physical_estimate(
    x: &[f64],
    factor: &[f64],
    residual_norm: f64,
) -> Result<PhysicalEstimate, String> {
    let p = x.len();
    if p < INERTIAL_PARAMETERS || factor.len() != p * p {
        return Err(format!(
            "{p} parameters and a factor of {} entries: not an inertial estimate",
            factor.len()
        ));
    }
    let pi = InertialParameters::from_vector(&std::array::from_fn(|k| x[k]));
    if let Ok(body) = body_of(&pi) {
        return Ok(PhysicalEstimate {
            estimate: x.to_vec(),
            body,
            projected: false,
            residual_norm,
            iterations: 0,
        });
    }
    let r = DMatrix::from_column_slice(p, p, factor);
    let fit = barrier_fit(x, &r, residual_norm * residual_norm)?;
    let pi = InertialParameters::from_vector(&std::array::from_fn(|k| fit.theta[k]));
    let body = body_of(&pi).map_err(|e| format!("the constrained fit is not a body: {e}"))?;
    let rise =
        (&r * (DVector::from_column_slice(&fit.theta) - DVector::from_column_slice(x))).norm();
    Ok(PhysicalEstimate {
        estimate: fit.theta,
        body,
        projected: true,
        residual_norm: residual_norm.hypot(rise),
        iterations: fit.iterations,
    })
}

/// The result of [`barrier_fit`].
pub(crate) struct BarrierFit {
    /// The minimiser (J(π) ≻ 0).
    pub theta: Vec<f64>,
    /// Newton steps, over all τ.
    pub iterations: usize,
}

/// The pseudo-inertias A_k = J(e_k) of the unit parameter vectors (J(π) = Σ π_k A_k).
fn basis() -> [Matrix4<f64>; INERTIAL_PARAMETERS] {
    std::array::from_fn(|k| {
        let mut e = [0.0; INERTIAL_PARAMETERS];
        e[k] = 1.0;
        pseudo_inertia(&InertialParameters::from_vector(&e))
    })
}

/// J(π) of the first ten entries of θ.
fn pseudo_inertia_of(theta: &DVector<f64>) -> Matrix4<f64> {
    pseudo_inertia(&InertialParameters::from_vector(&std::array::from_fn(
        |k| theta[k],
    )))
}

/// Most Newton steps for one value of τ.
const NEWTON_STEPS: usize = 100;

/// Minimises f(θ) = ‖R (θ − x)‖² subject to J(π) ⪰ 0 by the log-determinant barrier method
/// (see the module documentation); `floor` is the part of the squared residual no θ removes
/// (ρ²), which sets the accuracy. Starts from x with π moved into the cone.
pub(crate) fn barrier_fit(x: &[f64], r: &DMatrix<f64>, floor: f64) -> Result<BarrierFit, String> {
    let p = x.len();
    let h = r.tr_mul(r);
    let target = DVector::from_column_slice(x);
    let a = basis();
    let mut theta = target.clone();
    let start = into_cone(&pseudo_inertia_of(&theta));
    let pi0 = from_pseudo_inertia(&start).to_vector();
    theta.rows_mut(0, INERTIAL_PARAMETERS).copy_from_slice(&pi0);
    let f = |t: &DVector<f64>| {
        let d = t - &target;
        d.dot(&(&h * &d))
    };
    // The barrier's weight: the distance from the minimum is at most 4τ.
    let mut tau = f(&theta).max(floor).max(f64::MIN_POSITIVE) / 4.0;
    let goal = 1e-12 * (floor + f(&theta)).max(f64::MIN_POSITIVE);
    let mut iterations = 0;
    loop {
        let objective = |t: &DVector<f64>| -> Option<f64> {
            let chol = pseudo_inertia_of(t).cholesky()?;
            let log_det = 2.0 * chol.l().diagonal().map(f64::ln).sum();
            Some(f(t) - tau * log_det)
        };
        for _ in 0..NEWTON_STEPS {
            let Some(chol) = pseudo_inertia_of(&theta).cholesky() else {
                return Err("the barrier left the physical set".into());
            };
            let j_inv = chol.inverse();
            let w: Vec<Matrix4<f64>> = a.iter().map(|ak| j_inv * ak).collect();
            let mut gradient = &h * (&theta - &target) * 2.0;
            let mut hessian = &h * 2.0;
            for k in 0..INERTIAL_PARAMETERS {
                gradient[k] -= tau * w[k].trace();
                for l in k..INERTIAL_PARAMETERS {
                    let v = tau * (w[k] * w[l]).trace();
                    hessian[(k, l)] += v;
                    if l != k {
                        hessian[(l, k)] += v;
                    }
                }
            }
            let Some(step) = hessian.clone().cholesky().map(|c| c.solve(&gradient)) else {
                return Err("the barrier's Newton system is singular".into());
            };
            let decrement = gradient.dot(&step);
            iterations += 1;
            if decrement <= 1e-3 * tau {
                break;
            }
            let current = objective(&theta).ok_or("the barrier left the physical set")?;
            let mut length = 1.0;
            loop {
                let trial = &theta - &step * length;
                match objective(&trial) {
                    Some(v) if v <= current - 0.25 * length * decrement => {
                        theta = trial;
                        break;
                    }
                    _ if length < 1e-12 => break,
                    _ => length *= 0.5,
                }
            }
            if length < 1e-12 {
                break;
            }
        }
        if 4.0 * tau <= goal {
            break;
        }
        tau /= 10.0;
    }
    debug_assert_eq!(theta.len(), p);
    Ok(BarrierFit {
        theta: theta.as_slice().to_vec(),
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plate() -> InertialParameters {
        let payload = Payload {
            com_offset: Vector3::new(0.01, -0.02, 0.03),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.0025, 0.0025, 0.005)),
        };
        InertialParameters::from_body(1.1324, &payload)
    }

    #[test]
    fn the_pseudo_inertia_round_trips_and_is_singular_for_a_plate() {
        let pi = plate();
        let back = from_pseudo_inertia(&pseudo_inertia(&pi));
        for (a, b) in back.to_vector().iter().zip(pi.to_vector()) {
            assert!((a - b).abs() < 1e-16, "{a} vs {b}");
        }
        // A plate has no thickness: its pseudo-inertia has a zero eigenvalue.
        let eig = pseudo_inertia(&pi).symmetric_eigenvalues();
        assert!(eig.min().abs() < 1e-15 * eig.max(), "{eig:?}");
        assert!(is_physical(&pi));
    }

    /// A change of units J → k_m·U J U (U = diag(k_l, k_l, k_l, 1): lengths ×k_l, masses
    /// ×k_m) commutes with moving into the cone: the start of the barrier does not depend on
    /// the units the data are in. The result is positive definite, and a pseudo-inertia well
    /// inside the cone is left as it is.
    #[test]
    fn moving_into_the_cone_does_not_depend_on_the_units() {
        // Not a body: I_z beyond I_x + I_y, off-centre.
        let bad = pseudo_inertia(&InertialParameters::from_body(
            1.2,
            &Payload {
                com_offset: Vector3::new(0.01, 0.0, -0.02),
                inertia: Matrix3::from_diagonal(&Vector3::new(0.002, 0.003, 0.006)),
            },
        ));
        assert!(bad.symmetric_eigenvalues().min() < 0.0);
        let inside = into_cone(&bad);
        let eig = inside.symmetric_eigenvalues();
        assert!(eig.min() > 0.0, "{eig:?}");
        for (length, mass) in [(1e3, 1.0), (1e-2, 1.0), (1.0, 1e3), (1e3, 1e-3), (0.3, 7.0)] {
            let u = Matrix4::from_diagonal(&nalgebra::Vector4::new(length, length, length, 1.0));
            let u_inv = u.try_inverse().unwrap();
            let got = u_inv * into_cone(&(u * bad * u * mass)) * u_inv / mass;
            assert!(
                (got - inside).amax() < 1e-12 * inside.amax(),
                "lengths ×{length}, masses ×{mass}: {got} vs {inside}"
            );
        }
        let body = pseudo_inertia(&plate_with_thickness());
        assert!((into_cone(&body) - body).amax() < 1e-12 * body.amax());
    }

    fn plate_with_thickness() -> InertialParameters {
        InertialParameters::from_body(
            1.1324,
            &Payload {
                com_offset: Vector3::new(0.01, -0.02, 0.03),
                inertia: Matrix3::from_diagonal(&Vector3::new(0.0026, 0.0025, 0.0049)),
            },
        )
    }

    /// With its minimum inside the cone, the barrier converges to x itself.
    #[test]
    fn an_interior_minimum_is_found_to_1e_9() {
        let pi = InertialParameters::from_body(
            1.8,
            &Payload {
                com_offset: Vector3::new(0.008, -0.005, 0.025),
                inertia: Matrix3::new(
                    0.0062, 0.0003, -0.0002, 0.0003, 0.0071, 0.0004, -0.0002, 0.0004, 0.0093,
                ),
            },
        );
        let x = pi.to_vector();
        // A metric like the data's: rows weighted unevenly, coupled.
        let r = DMatrix::from_fn(10, 10, |i, j| {
            if i <= j {
                (1.0 + i as f64)
                    * if i == j {
                        10.0
                    } else {
                        0.3 * ((i + 2 * j) as f64).sin()
                    }
            } else {
                0.0
            }
        });
        let fit = barrier_fit(&x, &r, 1e-6).unwrap();
        for (a, b) in fit.theta.iter().zip(x) {
            assert!(
                (a - b).abs() < 1e-9 * 1.8,
                "{a} vs {b} after {}",
                fit.iterations
            );
        }
    }
}
