//! The controller's state estimate from measured leg lengths (SPEC §9 "Sensing").
//!
//! Pose: forward kinematics of the measured lengths less the known offsets, q̂_k = FK(l̃_k − δ),
//! by Newton–Raphson warm-started from the previous estimate (the first from the initial pose).
//! Velocity: a first-order low-pass of the backward difference,
//! v_k = v_{k−1} + a((q̂_k − q̂_{k−1})/dt − v_{k−1}), a = 1 − exp(−2π f_c dt), with v₀ the
//! initial velocity; f_c = 0 means the raw difference (a = 1).
//!
//! A solution farther than a plausibility limit from the previous estimate (default
//! [`DEFAULT_MAX_POSE_JUMP`] per component) is rejected: Newton–Raphson can converge to another
//! assembly of the same leg lengths (six 10 m legs close the chain ten metres up), and a real
//! platform does not move 10 cm between two samples. So is a solution with the platform on
//! the wrong side of the base plane (the mirror assembly, which has the same leg lengths).
//!
//! Near a singular pose, measured lengths may have no exact pose and Newton–Raphson stalls
//! above its tolerance; with [`EstimatorConfig::accept_residual`] > 0 the least-squares pose
//! is taken when its residual is within that bound (see [`sensor_residual_bound`]).

use crate::errors::KinematicsError;
use crate::fmt::{num, nums};
use crate::forward::{FkOptions, FkSolution};
use crate::geometry::{BasePlane, Geometry};
use nalgebra::Vector6;
use thiserror::Error;

/// Default plausibility limit of one estimate's change, max |q̂_k − q̂_{k−1}| (m or rad).
pub const DEFAULT_MAX_POSE_JUMP: f64 = 0.1;

/// The velocity-filter gain a = 1 − exp(−2π f_c dt); f_c = 0 gives a = 1 (no filtering).
pub fn velocity_filter_gain(cutoff_hz: f64, dt: f64) -> f64 {
    if cutoff_hz == 0.0 {
        1.0
    } else {
        1.0 - (-2.0 * std::f64::consts::PI * cutoff_hz * dt).exp()
    }
}

/// A residual bound of the least squares that the encoders' errors alone explain, m:
/// √6·resolution/2 + 7.1·noise_std.
///
/// The true pose q leaves the residual e = l̃ − l(q), the rounding (|·| ≤ resolution/2 per leg)
/// plus the noise, so the least-squares residual is at most ‖e‖₂ ≤ √6·resolution/2 + ‖n‖₂,
/// and ‖n‖₂² / noise_std² is χ² with 6 degrees of freedom, above 7.1² ≈ 50 with probability
/// below 1e-8. A residual above the bound is not the sensor's.
pub fn sensor_residual_bound(resolution: f64, noise_std: f64) -> f64 {
    6f64.sqrt() * resolution / 2.0 + 7.1 * noise_std
}

/// An invalid estimator parameter, or a measurement the estimator cannot invert.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EstimatorError {
    /// The control period is not finite and > 0.
    #[error("simulation.dt must be finite and > 0 s, got {dt}")]
    InvalidDt {
        /// The value given, s.
        dt: f64,
    },
    /// The velocity-filter cutoff is negative or not finite.
    #[error("sensor.velocity_filter_hz must be finite and >= 0 Hz (0 = raw difference), got {hz}")]
    InvalidCutoff {
        /// The value given, Hz.
        hz: f64,
    },
    /// A leg offset δᵢ is not finite.
    #[error("controller.nominal.leg_offsets[{index}] must be finite, got {offset} m")]
    InvalidOffset {
        /// Leg index, 0-based.
        index: usize,
        /// The value given, m.
        offset: f64,
    },
    /// The initial pose or velocity has a non-finite component.
    #[error("{key}[{index}] must be finite, got {value}")]
    NonFiniteInitial {
        /// `initial_pose` or `initial_velocity`.
        key: &'static str,
        /// Component index, 0-based.
        index: usize,
        /// The value given.
        value: f64,
    },
    /// The forward-kinematics options are invalid.
    #[error("estimator forward-kinematics options: {0}")]
    InvalidFkOptions(KinematicsError),
    /// Forward kinematics of a measurement failed (divergence, no convergence, non-finite input).
    #[error("step {step}: the measured legs {} m: {source}", nums(measured))]
    ForwardKinematics {
        /// Index of the failing step (0 = the first measurement).
        step: u64,
        /// The measured leg lengths l̃, m.
        measured: [f64; 6],
        /// Why forward kinematics failed.
        source: KinematicsError,
    },
    /// Forward kinematics converged to a pose implausibly far from the previous estimate.
    #[error(
        "step {step}: the measured legs {} m put the pose {} (m or rad) from the previous estimate, more than the limit {limit}", nums(measured), num(*jump)
    )]
    PoseJump {
        /// Index of the failing step (0 = the first measurement).
        step: u64,
        /// The measured leg lengths l̃, m.
        measured: [f64; 6],
        /// max |q̂_k − q̂_{k−1}| of the rejected solution.
        jump: f64,
        /// The plausibility limit.
        limit: f64,
    },
    /// Forward kinematics converged to the mirror assembly: the platform on the wrong side of
    /// the base plane.
    #[error(
        "step {step}: the measured legs {} m close with the platform's centre {} m from the base plane, on its far side (the mirror assembly)", nums(measured), num(*height)
    )]
    MirrorAssembly {
        /// Index of the failing step (0 = the first measurement).
        step: u64,
        /// The measured leg lengths l̃, m.
        measured: [f64; 6],
        /// Signed distance of the platform's centre from the base plane (≤ 0), m.
        height: f64,
    },
    /// The accepted least-squares residual is negative or not finite.
    #[error(
        "sensor.accept_residual must be finite and >= 0 m (0 = Newton must converge), got {value}"
    )]
    InvalidAcceptResidual {
        /// The value given, m.
        value: f64,
    },
    /// The plausibility limit is not finite and > 0.
    #[error("estimator pose-jump limit must be finite and > 0, got {limit}")]
    InvalidJumpLimit {
        /// The value given.
        limit: f64,
    },
}

impl EstimatorError {
    /// The config key path the error is about, if it is about one.
    pub fn key(&self) -> Option<&'static str> {
        match self {
            Self::InvalidDt { .. } => Some("simulation.dt"),
            Self::InvalidCutoff { .. } => Some("sensor.velocity_filter_hz"),
            Self::InvalidOffset { .. } => Some("controller.nominal.leg_offsets"),
            Self::NonFiniteInitial { key, .. } => Some(key),
            Self::InvalidAcceptResidual { .. } => Some("sensor.accept_residual"),
            Self::InvalidFkOptions(_)
            | Self::ForwardKinematics { .. }
            | Self::PoseJump { .. }
            | Self::MirrorAssembly { .. }
            | Self::InvalidJumpLimit { .. } => None,
        }
    }
}

/// The parameters of a [`StateEstimator`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorConfig {
    /// Control period dt, s (> 0).
    pub dt: f64,
    /// The encoders' constant offsets δ the controller knows, m (subtracted before FK).
    pub leg_offsets: [f64; 6],
    /// Velocity-filter cutoff f_c, Hz (≥ 0; 0 = the raw backward difference).
    pub velocity_filter_hz: f64,
    /// The pose the first FK starts from (SPEC `initial_pose`).
    pub initial_pose: Vector6<f64>,
    /// The velocity estimate before any difference exists, v₀ (SPEC `initial_velocity`).
    pub initial_velocity: Vector6<f64>,
    /// Stopping rules of the Newton–Raphson FK.
    pub fk: FkOptions,
    /// The largest max-norm leg residual of a least-squares pose accepted where Newton–Raphson
    /// stalls, m; 0 (the default) requires Newton to reach `fk.tolerance`.
    pub accept_residual: f64,
}

impl EstimatorConfig {
    /// A config with no offsets, SPEC's default 200 Hz cutoff, zero initial velocity and
    /// default FK options.
    pub fn new(dt: f64, initial_pose: Vector6<f64>) -> Self {
        Self {
            dt,
            leg_offsets: [0.0; 6],
            velocity_filter_hz: 200.0,
            initial_pose,
            initial_velocity: Vector6::zeros(),
            fk: FkOptions::default(),
            accept_residual: 0.0,
        }
    }
}

/// Pose by warm-started FK of the measured legs, velocity by the filtered backward difference.
#[derive(Debug, Clone)]
pub struct StateEstimator {
    geometry: Geometry,
    config: EstimatorConfig,
    offsets: Vector6<f64>,
    gain: f64,
    q: Vector6<f64>,
    qd: Vector6<f64>,
    max_jump: f64,
    steps: u64,
    iterations: usize,
    residual: f64,
    base_plane: BasePlane,
    /// Whether q is an estimate the next step differences against.
    has_previous: bool,
}

impl StateEstimator {
    /// An estimator of the platform `geometry` with the given parameters (validated here).
    pub fn new(geometry: Geometry, config: EstimatorConfig) -> Result<Self, EstimatorError> {
        let EstimatorConfig { dt, .. } = config;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(EstimatorError::InvalidDt { dt });
        }
        let hz = config.velocity_filter_hz;
        if !(hz.is_finite() && hz >= 0.0) {
            return Err(EstimatorError::InvalidCutoff { hz });
        }
        if let Some(index) = config.leg_offsets.iter().position(|d| !d.is_finite()) {
            return Err(EstimatorError::InvalidOffset {
                index,
                offset: config.leg_offsets[index],
            });
        }
        for (key, v) in [
            ("initial_pose", &config.initial_pose),
            ("initial_velocity", &config.initial_velocity),
        ] {
            if let Some(index) = v.iter().position(|c| !c.is_finite()) {
                return Err(EstimatorError::NonFiniteInitial {
                    key,
                    index,
                    value: v[index],
                });
            }
        }
        let accept = config.accept_residual;
        if !(accept.is_finite() && accept >= 0.0) {
            return Err(EstimatorError::InvalidAcceptResidual { value: accept });
        }
        let tol = config.fk.tolerance;
        if !(tol.is_finite() && tol > 0.0) {
            return Err(EstimatorError::InvalidFkOptions(
                KinematicsError::InvalidFkOption {
                    field: "tolerance",
                    value: tol,
                },
            ));
        }
        Ok(Self {
            base_plane: geometry.base_plane(),
            geometry,
            offsets: Vector6::from(config.leg_offsets),
            gain: velocity_filter_gain(hz, dt),
            q: config.initial_pose,
            qd: config.initial_velocity,
            max_jump: DEFAULT_MAX_POSE_JUMP,
            steps: 0,
            iterations: 0,
            residual: 0.0,
            has_previous: false,
            config,
        })
    }

    /// The same estimator with another plausibility limit on max |q̂_k − q̂_{k−1}| (m or rad).
    pub fn with_max_jump(mut self, limit: f64) -> Result<Self, EstimatorError> {
        if !(limit.is_finite() && limit > 0.0) {
            return Err(EstimatorError::InvalidJumpLimit { limit });
        }
        self.max_jump = limit;
        Ok(self)
    }

    /// The plausibility limit on max |q̂_k − q̂_{k−1}| (m or rad).
    pub fn max_jump(&self) -> f64 {
        self.max_jump
    }

    /// One measurement l̃_k in, the estimate (q̂_k, q̂̇_k) out.
    ///
    /// q̂_k = FK(l̃_k − δ) warm-started from q̂_{k−1} (from the initial pose at k = 0). At k = 0
    /// the velocity estimate is v₀, the initial velocity (there is no difference yet); after,
    /// v_k = v_{k−1} + a((q̂_k − q̂_{k−1})/dt − v_{k−1}). A failed FK, or a solution more than
    /// [`Self::max_jump`] from q̂_{k−1}, is a typed error that leaves the estimator's state as it
    /// was. Does not allocate.
    pub fn step(
        &mut self,
        measured: &[f64; 6],
    ) -> Result<(Vector6<f64>, Vector6<f64>), EstimatorError> {
        self.step_after(measured, 1)
    }

    /// [`Self::step`] for a measurement `periods` control periods after the previous one (a
    /// realtime controller that skipped states): the difference is divided by `periods`·dt
    /// and the filter gain is that of the longer interval, 1 − exp(−2π f_c · periods · dt) =
    /// 1 − (1 − a)^periods, so the estimate is the one the continuous-time filter would give
    /// at the measurement times. `periods` = 1 is [`Self::step`] exactly (0 is taken as 1).
    pub fn step_after(
        &mut self,
        measured: &[f64; 6],
        periods: u64,
    ) -> Result<(Vector6<f64>, Vector6<f64>), EstimatorError> {
        let sol = self.solve(measured, &self.q, Some(self.max_jump))?;
        if self.has_previous {
            let (interval, gain) = if periods <= 1 {
                (self.config.dt, self.gain)
            } else {
                let interval = self.config.dt * periods as f64;
                let gain = velocity_filter_gain(self.config.velocity_filter_hz, interval);
                (interval, gain)
            };
            let raw = (sol.q - self.q) / interval;
            if gain == 1.0 {
                self.qd = raw;
            } else {
                self.qd += (raw - self.qd) * gain;
            }
        }
        self.accept(&sol);
        Ok((self.q, self.qd))
    }

    /// FK of `measured` less the offsets from `guess`: Newton (or the accepted least squares),
    /// then the mirror-assembly check and, with a limit, the plausibility check against q̂.
    fn solve(
        &self,
        measured: &[f64; 6],
        guess: &Vector6<f64>,
        max_jump: Option<f64>,
    ) -> Result<FkSolution, EstimatorError> {
        let lengths = Vector6::from(*measured) - self.offsets;
        let fail = |source| EstimatorError::ForwardKinematics {
            step: self.steps,
            measured: *measured,
            source,
        };
        let sol = self
            .geometry
            .forward_least_squares(
                &lengths,
                guess,
                &self.config.fk,
                self.config.accept_residual,
            )
            .map_err(fail)?;
        let height = self.geometry.platform_height(&self.base_plane, &sol.q);
        if height.is_nan() || height <= 0.0 {
            return Err(EstimatorError::MirrorAssembly {
                step: self.steps,
                measured: *measured,
                height,
            });
        }
        if let Some(limit) = max_jump {
            let jump = (sol.q - self.q).amax();
            if jump > limit {
                return Err(EstimatorError::PoseJump {
                    step: self.steps,
                    measured: *measured,
                    jump,
                    limit,
                });
            }
        }
        Ok(sol)
    }

    /// Takes a solution as the latest estimate.
    fn accept(&mut self, sol: &FkSolution) {
        self.q = sol.q;
        self.iterations = sol.iterations;
        self.residual = sol.residual;
        self.steps += 1;
        self.has_previous = true;
    }

    /// Seeds the estimate with a known state (a restarted controller's first true state):
    /// the next measurement warm-starts from `pose` and its difference is taken against it.
    /// The step count is kept.
    pub fn seed(
        &mut self,
        pose: &Vector6<f64>,
        velocity: &Vector6<f64>,
    ) -> Result<(), EstimatorError> {
        for (key, v) in [("pose", pose), ("velocity", velocity)] {
            if let Some(index) = v.iter().position(|c| !c.is_finite()) {
                return Err(EstimatorError::NonFiniteInitial {
                    key,
                    index,
                    value: v[index],
                });
            }
        }
        self.q = *pose;
        self.qd = *velocity;
        self.has_previous = true;
        Ok(())
    }

    /// Takes `measured` as the first measurement of a restarted estimator: FK warm-started
    /// from `guess` with no plausibility limit (there is no previous estimate to jump from;
    /// the mirror assembly is still refused), the velocity estimate set to `velocity`, and
    /// the next step differenced against this pose. On error the state is left as it was.
    pub fn restart(
        &mut self,
        measured: &[f64; 6],
        guess: &Vector6<f64>,
        velocity: &Vector6<f64>,
    ) -> Result<(Vector6<f64>, Vector6<f64>), EstimatorError> {
        for (key, v) in [("guess", guess), ("velocity", velocity)] {
            if let Some(index) = v.iter().position(|c| !c.is_finite()) {
                return Err(EstimatorError::NonFiniteInitial {
                    key,
                    index,
                    value: v[index],
                });
            }
        }
        let sol = self.solve(measured, guess, None)?;
        self.qd = *velocity;
        self.accept(&sol);
        Ok((self.q, self.qd))
    }

    /// The latest pose estimate q̂ (the initial pose before the first step).
    pub fn pose(&self) -> &Vector6<f64> {
        &self.q
    }

    /// The latest velocity estimate q̂̇ (the initial velocity before the second step).
    pub fn velocity(&self) -> &Vector6<f64> {
        &self.qd
    }

    /// The velocity-filter gain a.
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// Measurements taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Newton steps of the latest successful FK.
    pub fn last_iterations(&self) -> usize {
        self.iterations
    }

    /// Max-norm leg residual of the latest estimate, m (above `fk.tolerance` only for an
    /// accepted least-squares pose).
    pub fn last_residual(&self) -> f64 {
        self.residual
    }

    /// The base plane the estimate must stay above.
    pub fn base_plane(&self) -> &BasePlane {
        &self.base_plane
    }

    /// The parameters the estimator was built with.
    pub fn config(&self) -> &EstimatorConfig {
        &self.config
    }

    /// Back to the state before the first measurement.
    pub fn reset(&mut self) {
        self.q = self.config.initial_pose;
        self.qd = self.config.initial_velocity;
        self.steps = 0;
        self.iterations = 0;
        self.residual = 0.0;
        self.has_previous = false;
    }
}
