//! Dynamic identification: the payload body's 10 inertial parameters (and, optionally, the
//! friction of each leg) by least squares on the Newton–Euler equations at P.
//!
//! Each control period [t_k, t_k+1) of a log gives six equations: the Newton–Euler equations
//! at P in frame A (force, then moment about P), in their momentum form (see
//! [`stewart_dynamics::regressor::momentum_regressor`]), Y_W π = d/dt(K π) + N π, averaged
//! over the period:
//!
//! [(K_k+1 − K_k)/dt + S(N)] π + S(Y_f) [b; f_c] = S(J₁ᵀ f) + w_d,k
//!
//! The acceleration enters only through the velocity differentiated over the period: the
//! momentum K(q, q̇) π is linear in the velocity, and its difference over the period divided
//! by dt is exactly the period's mean of its rate, whatever the motion inside. The other
//! terms have no acceleration and are averaged by Simpson's rule
//! S(x) = (x_k + 4 x_m + x_k+1)/6 with the midpoint state (q_m, q̇_m); the force is the command
//! `tau_k` held over the period (or, with actuator state, `force_i` at both ends and their
//! mean at the midpoint). For the true state the midpoint is the cubic Hermite interpolant of
//! (q, q̇) at both ends, q_m = (q_k + q_k+1)/2 − dt (q̇_k+1 − q̇_k)/8,
//! q̇_m = 3(q_k+1 − q_k)/(2 dt) − (q̇_k + q̇_k+1)/4. With estimates (`estimated`), the
//! controller's filtered velocity lags the pose by about a period, so the velocities are
//! taken from the estimated pose instead: q̇_k by central differences, and at the midpoint
//! q_m = (q_k + q_k+1)/2, q̇_m = (q_k+1 − q_k)/dt. Pairing the period's force with the midpoint
//! state and Δq̇/dt would be second-order accurate; this form is fourth-order in dt for the
//! terms Simpson averages and exact for the acceleration terms.
//!
//! With `average` = n > 1, n consecutive periods are averaged into one equation (a boxcar
//! filter and decimation applied to both sides alike, which keeps the equation exact and
//! averages the noise of the differentiated velocity). With `weighted`, a first ordinary fit
//! gives the residual spread σ̂_c of each of the six wrench components and the fit is repeated
//! with every equation divided by its σ̂_c.

use crate::data::LogData;
use crate::errors::IdentifyError;
use crate::lstsq::{Factor, LstsqAccumulator, LstsqSolution};
use crate::physical::{PhysicalEstimate, physical_estimate};
use nalgebra::{SMatrix, Vector6};
use rayon::prelude::*;
use stewart_dynamics::Payload;
use stewart_dynamics::regressor::{
    FRICTION_PARAMETER_NAMES, INERTIAL_PARAMETER_NAMES, INERTIAL_PARAMETERS, InertialParameters,
    MomentumTerms, momentum_terms,
};
use stewart_kinematics::Geometry;

/// Largest number of unknowns: 10 inertial + 12 friction.
pub const MAX_PARAMETERS: usize = 22;

/// Largest disagreement between a logged leg length and the config's geometry, m.
pub const GEOMETRY_TOLERANCE: f64 = 1e-6;

/// How to identify.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifyOptions {
    /// Also estimate b and f_c of every leg.
    pub friction: bool,
    /// The logged state is an estimate (noisy): velocities from differences of the pose.
    pub estimated: bool,
    /// Weighted least squares (each wrench component divided by its residual spread).
    pub weighted: bool,
    /// g, m/s² (from the config).
    pub gravity: f64,
    /// v_s of the smooth Coulomb term, m/s (from the config; 1e-3 by default).
    pub velocity_scale: f64,
    /// Periods averaged into one equation (≥ 1).
    pub average: usize,
    /// A direction of the scaled regressor (parameters at their typical magnitudes) whose
    /// singular value is below this fraction of the largest is unidentifiable.
    pub rank_tolerance: f64,
    /// The typical mass m_s that scales the parameters (the config's mass), kg.
    pub typical_mass: f64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            friction: false,
            estimated: false,
            weighted: false,
            gravity: 9.81,
            velocity_scale: stewart_dynamics::DEFAULT_VELOCITY_SCALE,
            average: 1,
            rank_tolerance: 1e-5,
            typical_mass: 1.0,
        }
    }
}

/// The result of an identification.
#[derive(Debug, Clone, PartialEq)]
pub struct Identification {
    /// Parameter names, in the order of `estimate`.
    pub names: Vec<&'static str>,
    /// π (and [b; f_c] with friction).
    pub estimate: Vec<f64>,
    /// Standard error of each estimate.
    pub std_error: Vec<f64>,
    /// Condition number of the scaled regressor (parameters at their typical magnitudes).
    pub condition_number: f64,
    /// ‖Y θ − b‖ / ‖b‖ (of the weighted system with `weighted`).
    pub relative_residual: f64,
    /// RMS of the residual per equation (units of the equations; weighted with `weighted`).
    pub residual_rms: f64,
    /// Equations used.
    pub equations: usize,
    /// Control periods used.
    pub periods: usize,
    /// The weights 1/σ̂_c of the six wrench components, with `weighted`.
    pub weights: Option<[f64; 6]>,
    /// Mass and payload (c, I_c) of the estimate, or why it is not a physical body.
    pub body: Result<(f64, Payload), String>,
    /// The physically consistent estimate beside this one (SPEC §13): the body nearest it in
    /// the metric of the data, this estimate itself when it is a body.
    pub physical: Result<PhysicalEstimate, String>,
    /// Remarks a user should read (non-physical friction, ...).
    pub warnings: Vec<String>,
}

impl Identification {
    /// The estimated inertial parameters.
    pub fn inertial(&self) -> InertialParameters {
        let mut pi = [0.0; INERTIAL_PARAMETERS];
        pi.copy_from_slice(&self.estimate[..INERTIAL_PARAMETERS]);
        InertialParameters::from_vector(&pi)
    }

    /// (b, f_c) per leg, if friction was identified.
    pub fn friction(&self) -> Option<([f64; 6], [f64; 6])> {
        (self.estimate.len() == MAX_PARAMETERS).then(|| {
            let e = &self.estimate[INERTIAL_PARAMETERS..];
            (
                std::array::from_fn(|i| e[i]),
                std::array::from_fn(|i| e[6 + i]),
            )
        })
    }
}

type Equations = (SMatrix<f64, 6, MAX_PARAMETERS>, Vector6<f64>);

type Point = MomentumTerms;

fn point(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    geometry: &Geometry,
    options: &IdentifyOptions,
) -> Result<Point, String> {
    let scale = options.friction.then_some(options.velocity_scale);
    momentum_terms(geometry, q, qd, options.gravity, scale).map_err(|e| e.to_string())
}

/// The six equations of period k of a log, given the points at both ends.
fn period_equations(
    log: &LogData,
    k: usize,
    ends: (&Point, &Point),
    geometry: &Geometry,
    options: &IdentifyOptions,
) -> Result<Equations, IdentifyError> {
    let dt = log.t[k + 1] - log.t[k];
    let (q0, q1, v0, v1) = (&log.q[k], &log.q[k + 1], &log.qd[k], &log.qd[k + 1]);
    let (q, qd) = if options.estimated {
        ((q0 + q1) * 0.5, (q1 - q0) / dt)
    } else {
        (
            (q0 + q1) * 0.5 - (v1 - v0) * (dt / 8.0),
            (q1 - q0) * (1.5 / dt) - (v0 + v1) * 0.25,
        )
    };
    let mid = point(&q, &qd, geometry, options).map_err(|message| IdentifyError::Pose {
        file: log.name.clone(),
        line: log.lines[k],
        message,
    })?;
    let (p0, p1) = ends;
    let simpson = 1.0 / 6.0;
    let mut a = SMatrix::<f64, 6, MAX_PARAMETERS>::zeros();
    a.fixed_view_mut::<6, 10>(0, 0).copy_from(
        &((p1.momentum - p0.momentum) / dt + (p0.bias + mid.bias * 4.0 + p1.bias) * simpson),
    );
    if options.friction {
        a.fixed_view_mut::<6, 12>(0, 10)
            .copy_from(&((p0.friction + mid.friction * 4.0 + p1.friction) * simpson));
    }
    let b = if log.force_is_state {
        let (f0, f1) = (&log.force[k], &log.force[k + 1]);
        (p0.j1t * f0 + mid.j1t * (f0 + f1) * 2.0 + p1.j1t * f1) * simpson
    } else {
        (p0.j1t + mid.j1t * 4.0 + p1.j1t) * log.force[k] * simpson
    };
    Ok((a, b + log.wrench[k]))
}

/// Periods per chunk built in parallel (rounded up to a multiple of the averaging).
const CHUNK_PERIODS: usize = 2048;

/// Chunks built at once by [`for_each_equation`] (bounds the memory of the equations waiting
/// for its sequential sink).
const WAVE_CHUNKS: usize = 16;

/// Hands `sink` the averaged equation blocks of the periods in `range` of a log, in order
/// (`range.start` is a multiple of `n`; a partial block at the end is dropped).
fn chunk_equations(
    log: &LogData,
    range: std::ops::Range<usize>,
    n: usize,
    geometry: &Geometry,
    options: &IdentifyOptions,
    mut sink: impl FnMut(&Equations),
) -> Result<(), IdentifyError> {
    let at = |k: usize| {
        point(&log.q[k], &log.qd[k], geometry, options).map_err(|message| IdentifyError::Pose {
            file: log.name.clone(),
            line: log.lines[k],
            message,
        })
    };
    let mut sum: Equations = (SMatrix::zeros(), Vector6::zeros());
    let mut in_sum = 0;
    let mut start = at(range.start)?;
    for k in range {
        let end = at(k + 1)?;
        let (a, b) = period_equations(log, k, (&start, &end), geometry, options)?;
        start = end;
        if n == 1 {
            sink(&(a, b));
            continue;
        }
        sum.0 += a;
        sum.1 += b;
        in_sum += 1;
        if in_sum == n {
            let scale = 1.0 / n as f64;
            sink(&(sum.0 * scale, sum.1 * scale));
            sum = (SMatrix::zeros(), Vector6::zeros());
            in_sum = 0;
        }
    }
    Ok(())
}

/// The chunks of periods of every log, (log index, periods), in log and time order; the
/// chunks are fixed by the data and the averaging, not by the threads.
fn chunks(logs: &[LogData], options: &IdentifyOptions) -> Vec<(usize, std::ops::Range<usize>)> {
    let n = options.average.max(1);
    let chunk = CHUNK_PERIODS.div_ceil(n) * n;
    let mut out = Vec::new();
    for (i, log) in logs.iter().enumerate() {
        let count = log.t.len().saturating_sub(1);
        out.extend(
            (0..count)
                .step_by(chunk)
                .map(|s| (i, s..(s + chunk).min(count))),
        );
    }
    out
}

/// Control periods in the logs.
fn periods(logs: &[LogData]) -> usize {
    logs.iter().map(|l| l.t.len().saturating_sub(1)).sum()
}

/// Calls `sink` with every (averaged) equation block of the logs, in log and time order.
///
/// The blocks are built in parallel chunks and handed to `sink` in order, so the result does
/// not depend on the number of threads.
fn for_each_equation(
    logs: &[LogData],
    geometry: &Geometry,
    options: &IdentifyOptions,
    mut sink: impl FnMut(&Equations),
) -> Result<usize, IdentifyError> {
    let n = options.average.max(1);
    for wave in chunks(logs, options).chunks(WAVE_CHUNKS) {
        let built: Vec<Result<Vec<Equations>, IdentifyError>> = wave
            .par_iter()
            .map(|(i, range)| {
                let mut out = Vec::with_capacity(range.len() / n + 1);
                chunk_equations(&logs[*i], range.clone(), n, geometry, options, |e| {
                    out.push(*e)
                })?;
                Ok(out)
            })
            .collect();
        for equations in built {
            equations?.iter().for_each(&mut sink);
        }
    }
    Ok(periods(logs))
}

/// Checks the logged leg lengths against the geometry at the logged true poses.
fn check_geometry(log: &LogData, geometry: &Geometry) -> Result<(), IdentifyError> {
    let Some((qs, ls)) = &log.true_legs else {
        return Ok(());
    };
    let n = qs.len();
    let step = (n / 50).max(1);
    for k in (0..n).step_by(step).chain(n.checked_sub(1)) {
        let pose_error = |message: String| IdentifyError::Pose {
            file: log.name.clone(),
            line: log.lines[k],
            message,
        };
        let lengths = geometry
            .leg_lengths(&qs[k])
            .map_err(|e| pose_error(e.to_string()))?;
        if let Some(i) = (0..6).find(|&i| (lengths[i] - ls[k][i]).abs() > GEOMETRY_TOLERANCE) {
            return Err(pose_error(format!(
                "leg {} is {} m in the log but {} m by the config's geometry: the config does \
                 not describe the platform that wrote this log",
                i + 1,
                ls[k][i],
                lengths[i]
            )));
        }
    }
    Ok(())
}

fn solve_pass(
    logs: &[LogData],
    geometry: &Geometry,
    options: &IdentifyOptions,
    p: usize,
    weights: &[f64; 6],
) -> Result<(LstsqSolution, usize), IdentifyError> {
    // Each chunk is reduced to its own triangular factor in parallel and the factors are
    // merged in order (a tall-skinny QR). An accumulator (its buffers) serves many chunks.
    let n = options.average.max(1);
    let factors: Vec<Result<Factor, IdentifyError>> = chunks(logs, options)
        .par_iter()
        .with_min_len(4)
        .map_init(
            || LstsqAccumulator::new(p),
            |chunk, (i, range)| {
                chunk.clear();
                let mut block = [0.0; 6 * MAX_PARAMETERS];
                chunk_equations(&logs[*i], range.clone(), n, geometry, options, |(a, b)| {
                    for j in 0..p {
                        for r in 0..6 {
                            block[6 * j + r] = a[(r, j)] * weights[r];
                        }
                    }
                    let rhs: [f64; 6] = std::array::from_fn(|r| b[r] * weights[r]);
                    chunk.push_rows(&block[..6 * p], 6, &rhs);
                })?;
                Ok(chunk.take_factor())
            },
        )
        .collect();
    let mut acc = LstsqAccumulator::new(p);
    for factor in factors {
        acc.merge_factor(&factor?);
    }
    let periods = periods(logs);
    let rows = acc.rows();
    if rows <= p {
        return Err(IdentifyError::TooFewRows {
            rows,
            parameters: p,
            needed: p.div_ceil(6) * options.average.max(1) + 1,
        });
    }
    let scale = parameter_scale(geometry, options, p);
    let solution = acc
        .solve(options.rank_tolerance, Some(&scale))
        .ok_or_else(|| IdentifyError::Solver("the SVD did not converge".into()))?;
    Ok((solution, periods))
}

/// Typical magnitudes of the parameters: m_s, m_s r_s (first moments), m_s r_s² (inertia),
/// and friction comparable to the weight, m_s g at 1 m/s (b) and m_s g (f_c); r_s is the
/// platform radius (the largest platform anchor distance from P).
fn parameter_scale(geometry: &Geometry, options: &IdentifyOptions, p: usize) -> Vec<f64> {
    let m = options.typical_mass;
    let r = geometry
        .platform_anchors()
        .iter()
        .map(|b| b.norm())
        .fold(0.0, f64::max)
        .max(1e-3);
    let weight = m * options.gravity.abs().max(1.0);
    let mut d = vec![m, m * r, m * r, m * r];
    d.extend([m * r * r; 6]);
    d.extend([weight; 12]);
    d.truncate(p);
    d
}

/// Identifies the parameters from the logs with the config's geometry.
pub fn identify(
    logs: &[LogData],
    geometry: &Geometry,
    options: &IdentifyOptions,
) -> Result<Identification, IdentifyError> {
    for log in logs {
        check_geometry(log, geometry)?;
    }
    let p = if options.friction {
        MAX_PARAMETERS
    } else {
        INERTIAL_PARAMETERS
    };
    let names: Vec<&'static str> = INERTIAL_PARAMETER_NAMES
        .iter()
        .chain(FRICTION_PARAMETER_NAMES.iter())
        .take(p)
        .copied()
        .collect();
    let differentiated: Vec<LogData>;
    let logs = if options.estimated {
        differentiated = logs.iter().map(central_velocities).collect();
        &differentiated[..]
    } else {
        logs
    };
    let (mut solution, mut periods) = solve_pass(logs, geometry, options, p, &[1.0; 6])?;
    unidentifiable(&solution, &names, options.rank_tolerance)?;
    let mut weights = None;
    if options.weighted {
        let w = component_weights(logs, geometry, options, &solution.x)?;
        (solution, periods) = solve_pass(logs, geometry, options, p, &w)?;
        weights = Some(w);
    }
    let mut estimate = solution.x.clone();
    estimate.truncate(p);
    let mut pi = [0.0; INERTIAL_PARAMETERS];
    pi.copy_from_slice(&estimate[..INERTIAL_PARAMETERS]);
    let body = InertialParameters::from_vector(&pi)
        .to_body()
        .map_err(|e| format!("the estimate is not a physical body: {e}"));
    let physical = physical_estimate(&estimate, &solution.factor, solution.residual_norm);
    let mut warnings = Vec::new();
    if options.friction {
        for (j, v) in estimate[INERTIAL_PARAMETERS..].iter().enumerate() {
            let se = solution.std_error[INERTIAL_PARAMETERS + j];
            if *v < -3.0 * se {
                warnings.push(format!(
                    "{} = {v:.4e} is negative beyond 3 standard errors ({se:.1e}): friction cannot push",
                    names[INERTIAL_PARAMETERS + j]
                ));
            }
        }
    }
    Ok(Identification {
        names,
        std_error: solution.std_error.clone(),
        condition_number: solution.condition_number(),
        relative_residual: solution.residual_norm / solution.rhs_norm.max(f64::MIN_POSITIVE),
        residual_rms: solution.residual_norm / (solution.rows as f64).sqrt(),
        equations: solution.rows,
        periods,
        weights,
        body,
        physical,
        warnings,
        estimate,
    })
}

/// The log with q̇_k replaced by central differences of the pose, (q_k+1 − q_k−1)/(t_k+1 − t_k−1)
/// (one-sided at the ends): estimated velocities are filtered and lag the pose by about a
/// period, which would bias the fit; the difference of the estimated pose does not lag.
fn central_velocities(log: &LogData) -> LogData {
    let n = log.t.len();
    let mut out = log.clone();
    for k in 0..n {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        if b > a {
            out.qd[k] = (log.q[b] - log.q[a]) / (log.t[b] - log.t[a]);
        }
    }
    out
}

/// Fails with the parameters of every direction the data leave undetermined.
fn unidentifiable(
    solution: &LstsqSolution,
    names: &[&'static str],
    tolerance: f64,
) -> Result<(), IdentifyError> {
    let smax = solution.singular_values.first().copied().unwrap_or(0.0);
    let mut directions = Vec::new();
    let mut involved: Vec<String> = Vec::new();
    for (k, s) in solution.singular_values.iter().enumerate() {
        let ratio = if smax > 0.0 { s / smax } else { 0.0 };
        if ratio > tolerance {
            continue;
        }
        let v = &solution.directions[k];
        let mut weights: Vec<(String, f64)> = v
            .iter()
            .enumerate()
            .filter(|(_, w)| w.abs() >= 0.1)
            .map(|(j, w)| (names[j].to_string(), *w))
            .collect();
        weights.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        for (n, _) in &weights {
            if !involved.contains(n) {
                involved.push(n.clone());
            }
        }
        directions.push((ratio, weights));
    }
    if directions.is_empty() {
        return Ok(());
    }
    involved.sort_by_key(|n| names.iter().position(|m| m == n));
    Err(IdentifyError::Unidentifiable {
        names: involved,
        directions,
    })
}

/// 1/σ̂_c for each wrench component c from the residuals of the estimate x.
fn component_weights(
    logs: &[LogData],
    geometry: &Geometry,
    options: &IdentifyOptions,
    x: &[f64],
) -> Result<[f64; 6], IdentifyError> {
    let mut sum = [0.0; 6];
    let mut count = 0usize;
    for_each_equation(logs, geometry, options, |(a, b)| {
        for (r, s) in sum.iter_mut().enumerate() {
            let pred: f64 = x.iter().enumerate().map(|(j, v)| a[(r, j)] * v).sum();
            *s += (pred - b[r]).powi(2);
        }
        count += 1;
    })?;
    let rms: Vec<f64> = sum.iter().map(|s| (s / count as f64).sqrt()).collect();
    let floor = rms.iter().cloned().fold(0.0, f64::max) * 1e-12;
    Ok(std::array::from_fn(|c| {
        1.0 / rms[c].max(floor).max(f64::MIN_POSITIVE)
    }))
}

/// The relative residual ‖Y θ − b‖/‖b‖ of an estimate on other logs (a validation set).
pub fn validation_residual(
    logs: &[LogData],
    geometry: &Geometry,
    options: &IdentifyOptions,
    estimate: &[f64],
) -> Result<f64, IdentifyError> {
    let (mut rss, mut norm) = (0.0, 0.0);
    for_each_equation(logs, geometry, options, |(a, b)| {
        for r in 0..6 {
            let pred: f64 = estimate
                .iter()
                .enumerate()
                .map(|(j, v)| a[(r, j)] * v)
                .sum();
            rss += (pred - b[r]).powi(2);
            norm += b[r] * b[r];
        }
    })?;
    Ok((rss / norm.max(f64::MIN_POSITIVE)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log_of(samples: usize) -> LogData {
        LogData {
            name: format!("{samples} samples"),
            lines: (2..samples + 2).collect(),
            t: (0..samples).map(|k| k as f64 * 1e-3).collect(),
            q: vec![Vector6::zeros(); samples],
            qd: vec![Vector6::zeros(); samples],
            force: vec![Vector6::zeros(); samples],
            force_is_state: false,
            wrench: vec![Vector6::zeros(); samples],
            true_legs: None,
        }
    }

    /// Directions below the tolerance are reported with the parameters they involve (weight
    /// ≥ 0.1), each name once, in the parameters' order whatever the order of the directions;
    /// the directions in the order of their singular values, with their ratios to the largest.
    #[test]
    fn unidentifiable_directions_name_their_parameters_in_order() {
        let names = ["a", "b", "c", "d"];
        let unit = |k: usize| (0..4).map(|j| if j == k { 1.0 } else { 0.0 }).collect();
        let solution = LstsqSolution {
            x: vec![0.0; 4],
            std_error: vec![0.0; 4],
            singular_values: vec![2.0, 1.0, 2e-7, 1e-8],
            directions: vec![unit(1), unit(0), vec![0.0, 0.05, 0.6, -0.8], unit(3)],
            residual_norm: 0.0,
            rhs_norm: 1.0,
            rows: 10,
            factor: vec![0.0; 16],
        };
        assert!(unidentifiable(&solution, &names, 1e-9).is_ok());
        match unidentifiable(&solution, &names, 1e-6) {
            Err(IdentifyError::Unidentifiable { names, directions }) => {
                assert_eq!(names, ["c", "d"]);
                assert_eq!(directions.len(), 2);
                assert_eq!(directions[0].0, 1e-7);
                assert_eq!(
                    directions[0].1,
                    [("d".to_string(), -0.8), ("c".to_string(), 0.6)]
                );
                assert_eq!(directions[1], (5e-9, vec![("d".to_string(), 1.0)]));
            }
            other => panic!("{other:?}"),
        }
    }

    /// The chunks split each log's periods 0..samples − 1 into consecutive ranges, in log and
    /// time order, that start at multiples of the averaging and hold at most
    /// ⌈2048/n⌉·n periods each: every period is in exactly one chunk, and an averaged
    /// equation never straddles two.
    #[test]
    fn chunks_partition_every_log_s_periods_in_order() {
        let logs = [
            log_of(1),
            log_of(2),
            log_of(5000),
            log_of(2049),
            log_of(4097),
        ];
        for average in [1, 3, 10, 2048, 5000] {
            let options = IdentifyOptions {
                average,
                ..IdentifyOptions::default()
            };
            let most = CHUNK_PERIODS.div_ceil(average) * average;
            let chunks = chunks(&logs, &options);
            // Log and time order: (log, start) increases strictly.
            assert!(
                chunks
                    .windows(2)
                    .all(|w| (w[0].0, w[0].1.start) < (w[1].0, w[1].1.start))
            );
            for (i, log) in logs.iter().enumerate() {
                let mut end = 0;
                for (_, range) in chunks.iter().filter(|(l, _)| *l == i) {
                    assert_eq!(range.start, end, "log {i}, average {average}: {chunks:?}");
                    assert!(range.start % average == 0 && !range.is_empty());
                    assert!(range.len() <= most, "average {average}: {range:?}");
                    end = range.end;
                }
                assert_eq!(end, log.t.len() - 1, "log {i}, average {average}");
            }
            let covered: usize = chunks.iter().map(|(_, r)| r.len()).sum();
            assert_eq!(covered, 1 + 4999 + 2048 + 4096);
        }
    }
}
