//! Kinematic calibration: the anchors aᵢ (frame A), bᵢᴮ (platform frame) and encoder offsets
//! δᵢ of the six legs (42 parameters) from tracker poses and encoder lengths, by
//! Levenberg–Marquardt.
//!
//! Residual of leg i at pose k: r_ik = ‖p_k + R_k bᵢ − aᵢ‖ + δᵢ − l_meas,ik, with the analytic
//! Jacobian ∂r/∂aᵢ = −ŝᵀ, ∂r/∂bᵢ = ŝᵀ R_k, ∂r/∂δᵢ = 1 (ŝ the unit leg vector). A leg's
//! residuals depend on its own 7 parameters only, so the 42-parameter problem is six
//! independent 7-parameter ones, each solved by Levenberg–Marquardt with the damped step
//! computed by QR (faer) of [J; √λ D].
//!
//! Observability: the poses come from an external tracker in frame A, so frame A is fixed by
//! the data and no rigid motion of the base is left free. Each leg's 7 parameters are
//! observable once the poses vary both position and orientation: with a constant R the
//! residual depends on aᵢ − R bᵢ only (rank 4 of 7). The numerical rank of each leg's Jacobian
//! is checked and reported.

use crate::data::PoseMeasurement;
use crate::errors::CalibrationError;
use crate::lstsq::LstsqAccumulator;
use nalgebra::{Matrix3, Vector3};
use stewart_kinematics::{EulerTrig, Geometry};

/// Fewest poses accepted (7 parameters per leg and some redundancy).
pub const MIN_POSES: usize = 10;

/// Parameters per leg: aᵢ (3), bᵢᴮ (3), δᵢ.
pub const LEG_PARAMETERS: usize = 7;

/// A singular value of a leg's column-scaled Jacobian below this fraction of the largest
/// counts as a lost rank.
pub const RANK_TOLERANCE: f64 = 1e-7;

/// Most Levenberg–Marquardt iterations per leg.
pub const MAX_ITERATIONS: usize = 200;

/// The result of a calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// aᵢ in frame A, m.
    pub base_anchors: [Vector3<f64>; 6],
    /// bᵢᴮ in the platform frame, m.
    pub platform_anchors: [Vector3<f64>; 6],
    /// δᵢ, m (l_meas = l + δ).
    pub leg_offsets: [f64; 6],
    /// Standard errors per leg: aᵢ (3), bᵢᴮ (3), δᵢ, m.
    pub std_error: [[f64; LEG_PARAMETERS]; 6],
    /// RMS residual at the start (the config's geometry and offsets), m.
    pub rms_before: f64,
    /// RMS residual of the calibrated geometry, m.
    pub rms_after: f64,
    /// Iterations taken per leg.
    pub iterations: [usize; 6],
    /// Numerical rank of each leg's Jacobian (7 when every parameter is observable).
    pub rank: [usize; 6],
    /// Condition number of each leg's column-scaled Jacobian at the solution.
    pub condition_number: [f64; 6],
    /// Poses used.
    pub poses: usize,
    /// Residuals beyond [`OUTLIER_SIGMAS`] standard deviations of their leg's residuals:
    /// (1-based line of the pose in its file, leg 1–6, residual in m, the leg's σ in m).
    pub outliers: Vec<(usize, usize, f64, f64)>,
}

/// A residual beyond this many of its leg's residual standard deviations is an outlier.
pub const OUTLIER_SIGMAS: f64 = 5.0;

/// One leg's parameters θ = [a, b, δ].
type LegParams = [f64; LEG_PARAMETERS];

struct PoseFrame {
    p: Vector3<f64>,
    r: Matrix3<f64>,
}

fn frames(poses: &[PoseMeasurement]) -> Vec<PoseFrame> {
    poses
        .iter()
        .map(|m| PoseFrame {
            p: Vector3::new(m.pose[0], m.pose[1], m.pose[2]),
            r: EulerTrig::new(&Vector3::new(m.pose[3], m.pose[4], m.pose[5])).rotation(),
        })
        .collect()
}

/// Residual r and Jacobian row ∂r/∂θ of one leg at one pose, or `None` at zero length.
pub fn leg_residual(
    theta: &LegParams,
    p: &Vector3<f64>,
    r: &Matrix3<f64>,
    measured: f64,
) -> Option<(f64, LegParams)> {
    let a = Vector3::new(theta[0], theta[1], theta[2]);
    let b = Vector3::new(theta[3], theta[4], theta[5]);
    let leg = p + r * b - a;
    let length = leg.norm();
    if length.is_nan() || length <= 0.0 {
        return None;
    }
    let s = leg / length;
    let sb = r.transpose() * s;
    Some((
        length + theta[6] - measured,
        [-s.x, -s.y, -s.z, sb.x, sb.y, sb.z, 1.0],
    ))
}

/// [`leg_residual`] of one leg at pose k (0-based), refused as [`CalibrationError::Degenerate`]
/// with the leg's and the pose's 1-based numbers.
fn residual_at(
    theta: &LegParams,
    frame: &PoseFrame,
    measured: &PoseMeasurement,
    leg: usize,
    k: usize,
) -> Result<(f64, LegParams), CalibrationError> {
    leg_residual(theta, &frame.p, &frame.r, measured.lengths[leg]).ok_or(
        CalibrationError::Degenerate {
            leg: leg + 1,
            pose: k + 1,
        },
    )
}

/// The sum of squared residuals of one leg.
fn leg_cost(
    theta: &LegParams,
    frames: &[PoseFrame],
    poses: &[PoseMeasurement],
    leg: usize,
) -> Result<f64, CalibrationError> {
    let mut cost = 0.0;
    for (k, (f, m)) in frames.iter().zip(poses).enumerate() {
        let (res, _) = residual_at(theta, f, m, leg, k)?;
        cost += res * res;
    }
    Ok(cost)
}

/// The Gauss–Newton system of one leg with damping rows √λ·D (D² = diag JᵀJ), solved by QR.
fn damped_step(
    theta: &LegParams,
    frames: &[PoseFrame],
    poses: &[PoseMeasurement],
    leg: usize,
    lambda: f64,
) -> Result<crate::lstsq::LstsqSolution, CalibrationError> {
    let mut acc = LstsqAccumulator::new(LEG_PARAMETERS);
    let mut diag = [0.0; LEG_PARAMETERS];
    for (k, (f, m)) in frames.iter().zip(poses).enumerate() {
        let (res, row) = residual_at(theta, f, m, leg, k)?;
        for (d, j) in diag.iter_mut().zip(&row) {
            *d += j * j;
        }
        acc.push(&row, -res);
    }
    if lambda > 0.0 {
        for (j, d) in diag.iter().enumerate() {
            let mut row = [0.0; LEG_PARAMETERS];
            row[j] = (lambda * d).sqrt();
            acc.push(&row, 0.0);
        }
    }
    acc.solve(0.0, None)
        .ok_or_else(|| CalibrationError::Solver("the SVD did not converge".into()))
}

/// Levenberg–Marquardt on one leg from `theta`; returns θ, iterations, and the undamped
/// solution at the optimum (for rank and standard errors).
fn calibrate_leg(
    mut theta: LegParams,
    frames: &[PoseFrame],
    poses: &[PoseMeasurement],
    leg: usize,
) -> Result<(LegParams, usize, crate::lstsq::LstsqSolution), CalibrationError> {
    let mut lambda = 1e-3;
    let mut cost = leg_cost(&theta, frames, poses, leg)?;
    let mut iterations = 0;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        let step = damped_step(&theta, frames, poses, leg, lambda)?;
        let mut trial = theta;
        for (t, d) in trial.iter_mut().zip(&step.x) {
            *t += d;
        }
        let trial_cost = leg_cost(&trial, frames, poses, leg)?;
        let step_norm = step.x.iter().map(|v| v * v).sum::<f64>().sqrt();
        if trial_cost <= cost {
            let gain = cost - trial_cost;
            theta = trial;
            cost = trial_cost;
            lambda = (lambda * 0.3).max(1e-12);
            if step_norm < 1e-13 || gain <= 1e-15 * cost.max(f64::MIN_POSITIVE) {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e12 || step_norm < 1e-13 {
                break;
            }
        }
    }
    let at_optimum = damped_step(&theta, frames, poses, leg, 0.0)?;
    Ok((theta, iterations, at_optimum))
}

/// Calibrates the 42 parameters from `poses`, starting from `start` and `start_offsets`.
pub fn calibrate(
    poses: &[PoseMeasurement],
    start: &Geometry,
    start_offsets: &[f64; 6],
) -> Result<Calibration, CalibrationError> {
    if poses.len() < MIN_POSES {
        return Err(CalibrationError::TooFewPoses {
            poses: poses.len(),
            needed: MIN_POSES,
        });
    }
    let frames = frames(poses);
    let mut out = Calibration {
        base_anchors: *start.base_anchors(),
        platform_anchors: *start.platform_anchors(),
        leg_offsets: *start_offsets,
        std_error: [[0.0; LEG_PARAMETERS]; 6],
        rms_before: 0.0,
        rms_after: 0.0,
        iterations: [0; 6],
        rank: [0; 6],
        condition_number: [0.0; 6],
        poses: poses.len(),
        outliers: Vec::new(),
    };
    let (mut before, mut after) = (0.0, 0.0);
    #[allow(clippy::needless_range_loop)]
    for leg in 0..6 {
        let a = start.base_anchors()[leg];
        let b = start.platform_anchors()[leg];
        let theta0 = [a.x, a.y, a.z, b.x, b.y, b.z, start_offsets[leg]];
        before += leg_cost(&theta0, &frames, poses, leg)?;
        let (theta, iterations, solution) = calibrate_leg(theta0, &frames, poses, leg)?;
        let smax = solution.singular_values[0];
        let rank = solution
            .singular_values
            .iter()
            .filter(|s| **s > RANK_TOLERANCE * smax)
            .count();
        if rank < LEG_PARAMETERS {
            let hint = if rank == 4 {
                ": the poses do not vary the orientation, so a and b cannot be told apart"
            } else {
                ": vary the poses in position and orientation"
            };
            return Err(CalibrationError::Unobservable {
                leg: leg + 1,
                rank,
                hint: hint.to_string(),
            });
        }
        after += solution.residual_norm.powi(2);
        let dof = poses.len().saturating_sub(LEG_PARAMETERS).max(1) as f64;
        let sigma = solution.residual_norm / dof.sqrt();
        if sigma > 0.0 {
            for (f, m) in frames.iter().zip(poses) {
                if let Some((res, _)) = leg_residual(&theta, &f.p, &f.r, m.lengths[leg]) {
                    if res.abs() > OUTLIER_SIGMAS * sigma {
                        out.outliers.push((m.line, leg + 1, res, sigma));
                    }
                }
            }
        }
        out.base_anchors[leg] = Vector3::new(theta[0], theta[1], theta[2]);
        out.platform_anchors[leg] = Vector3::new(theta[3], theta[4], theta[5]);
        out.leg_offsets[leg] = theta[6];
        out.std_error[leg] = std::array::from_fn(|j| solution.std_error[j]);
        out.iterations[leg] = iterations;
        out.rank[leg] = rank;
        out.condition_number[leg] = solution.condition_number();
    }
    let n = (6 * poses.len()) as f64;
    out.rms_before = (before / n).sqrt();
    out.rms_after = (after / n).sqrt();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SMatrix, SVector};

    /// Poses varying position and orientation, with lengths 1–3 mm off those of `theta`.
    fn measurements(theta: &LegParams) -> Vec<PoseMeasurement> {
        (0..20)
            .map(|k| {
                let t = k as f64;
                let pose = nalgebra::Vector6::new(
                    0.03 * (1.3 * t).sin(),
                    0.03 * (0.7 * t).cos(),
                    0.25 + 0.03 * (0.9 * t + 1.0).sin(),
                    0.2 * (1.1 * t).sin(),
                    0.2 * (1.7 * t).cos(),
                    0.2 * (0.5 * t + 2.0).sin(),
                );
                let r = EulerTrig::new(&Vector3::new(pose[3], pose[4], pose[5])).rotation();
                let p = Vector3::new(pose[0], pose[1], pose[2]);
                let a = Vector3::new(theta[0], theta[1], theta[2]);
                let b = Vector3::new(theta[3], theta[4], theta[5]);
                let l = (p + r * b - a).norm() + 2e-3 + 1e-3 * (2.3 * t).sin();
                PoseMeasurement {
                    line: k + 2,
                    pose,
                    lengths: nalgebra::Vector6::from_element(l),
                }
            })
            .collect()
    }

    /// The damped step by QR of [J; √λ D] is the solution of Marquardt's normal equations
    /// (JᵀJ + λ diag JᵀJ) δ = −Jᵀr, formed and solved here by Cholesky (to 1e-9 of |δ|).
    #[test]
    fn the_damped_step_solves_marquardt_s_normal_equations() {
        let theta = [0.18, 0.07, 0.01, 0.05, -0.08, 0.002, 0.0013];
        let poses = measurements(&theta);
        let frames = frames(&poses);
        let mut jtj = SMatrix::<f64, 7, 7>::zeros();
        let mut jtr = SVector::<f64, 7>::zeros();
        for (f, m) in frames.iter().zip(&poses) {
            let (res, row) = leg_residual(&theta, &f.p, &f.r, m.lengths[0]).unwrap();
            let j = SVector::<f64, 7>::from_column_slice(&row);
            jtj += j * j.transpose();
            jtr += j * res;
        }
        for lambda in [0.0, 1e-3, 0.5, 30.0] {
            let mut n = jtj;
            for k in 0..7 {
                n[(k, k)] += lambda * jtj[(k, k)];
            }
            let want = n.cholesky().unwrap().solve(&(-jtr));
            let got = damped_step(&theta, &frames, &poses, 0, lambda).unwrap();
            let got = SVector::<f64, 7>::from_column_slice(&got.x);
            assert!(
                (got - want).norm() < 1e-9 * want.norm(),
                "λ = {lambda}: {got:?} vs {want:?}"
            );
        }
    }

    /// The analytic Jacobian row matches central finite differences.
    #[test]
    fn jacobian_matches_finite_differences() {
        let theta = [0.18, 0.07, 0.01, 0.05, -0.08, 0.002, 0.0013];
        let p = Vector3::new(0.01, -0.02, 0.26);
        let r = EulerTrig::new(&Vector3::new(0.1, -0.2, 0.3)).rotation();
        let (_, row) = leg_residual(&theta, &p, &r, 0.3).unwrap();
        let h = 1e-6;
        for j in 0..LEG_PARAMETERS {
            let (mut up, mut down) = (theta, theta);
            up[j] += h;
            down[j] -= h;
            let fd = (leg_residual(&up, &p, &r, 0.3).unwrap().0
                - leg_residual(&down, &p, &r, 0.3).unwrap().0)
                / (2.0 * h);
            assert!(
                (fd - row[j]).abs() < 1e-8,
                "parameter {j}: {fd} vs {}",
                row[j]
            );
        }
    }
}
