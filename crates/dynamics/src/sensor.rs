//! Sensor models of the hardware (SPEC §9 "Sensing"): what the plant process lets the controller see.
//!
//! - [`LegEncoders`]: l̃ᵢ = res·round((lᵢ + δᵢ + nᵢ)/res), nᵢ ~ N(0, σ²), δᵢ a constant offset per
//!   leg (SPEC §11), res = 0 meaning no quantisation.
//! - [`NoisyState`]: q̃ = q + n, q̃̇ = q̇ + m with independent normal components.
//!
//! Each model owns a seeded ChaCha8 stream ([`ChaCha8Rng::seed_from_u64`]) so that the same
//! configuration gives the same readings on every machine, thread count and process layout.
//! Reading does not allocate.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use thiserror::Error;

/// The valid values of `sensor.type`.
pub const SENSOR_TYPES: [&str; 3] = ["ideal", "noisy_state", "leg_encoders"];

/// Default encoder resolution, m (1 µm).
pub const DEFAULT_RESOLUTION: f64 = 1e-6;

/// An invalid sensor parameter.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SensorError {
    /// `sensor.type` names no sensor.
    #[error("sensor.type: unknown sensor type `{name}` (valid: ideal, noisy_state, leg_encoders)")]
    UnknownType {
        /// The type given.
        name: String,
    },
    /// The encoder resolution is negative or not finite.
    #[error("sensor.resolution must be finite and >= 0 m (0 = no quantisation), got {resolution}")]
    InvalidResolution {
        /// The value given, m.
        resolution: f64,
    },
    /// The encoder noise standard deviation is negative or not finite.
    #[error("sensor.noise_std must be finite and >= 0 m, got {noise_std}")]
    InvalidNoiseStd {
        /// The value given, m.
        noise_std: f64,
    },
    /// A constant leg offset δᵢ is not finite.
    #[error("plant.leg_offsets[{index}] must be finite, got {offset} m")]
    InvalidOffset {
        /// Leg index, 0-based (as in the config array).
        index: usize,
        /// The value given, m.
        offset: f64,
    },
    /// A pose-noise standard deviation is negative or not finite.
    #[error("sensor.q_noise_std[{index}] must be finite and >= 0, got {value}")]
    InvalidQNoiseStd {
        /// Component index, 0-based.
        index: usize,
        /// The value given (m or rad).
        value: f64,
    },
    /// A velocity-noise standard deviation is negative or not finite.
    #[error("sensor.qd_noise_std[{index}] must be finite and >= 0, got {value}")]
    InvalidQdNoiseStd {
        /// Component index, 0-based.
        index: usize,
        /// The value given (m/s or rad/s).
        value: f64,
    },
}

impl SensorError {
    /// The config key path the error is about (`sensor.resolution`, `sensor.q_noise_std`, ...).
    pub fn key(&self) -> &'static str {
        match self {
            Self::UnknownType { .. } => "sensor.type",
            Self::InvalidResolution { .. } => "sensor.resolution",
            Self::InvalidNoiseStd { .. } => "sensor.noise_std",
            Self::InvalidOffset { .. } => "plant.leg_offsets",
            Self::InvalidQNoiseStd { .. } => "sensor.q_noise_std",
            Self::InvalidQdNoiseStd { .. } => "sensor.qd_noise_std",
        }
    }
}

/// Six leg-length encoders with quantisation, white noise and constant offsets.
#[derive(Debug, Clone)]
pub struct LegEncoders {
    resolution: f64,
    noise_std: f64,
    offsets: [f64; 6],
    rng: ChaCha8Rng,
}

impl LegEncoders {
    /// Encoders of resolution `resolution` ≥ 0 m (0 = none), noise σ = `noise_std` ≥ 0 m,
    /// constant offsets δ (m, finite) and the stream seeded with `seed`.
    pub fn new(
        resolution: f64,
        noise_std: f64,
        offsets: [f64; 6],
        seed: u64,
    ) -> Result<Self, SensorError> {
        if !(resolution.is_finite() && resolution >= 0.0) {
            return Err(SensorError::InvalidResolution { resolution });
        }
        if !(noise_std.is_finite() && noise_std >= 0.0) {
            return Err(SensorError::InvalidNoiseStd { noise_std });
        }
        if let Some(index) = offsets.iter().position(|d| !d.is_finite()) {
            return Err(SensorError::InvalidOffset {
                index,
                offset: offsets[index],
            });
        }
        Ok(Self {
            resolution,
            noise_std,
            offsets,
            rng: ChaCha8Rng::seed_from_u64(seed),
        })
    }

    /// Resolution res, m (0 = no quantisation).
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Noise standard deviation σ, m.
    pub fn noise_std(&self) -> f64 {
        self.noise_std
    }

    /// Constant leg offsets δ, m.
    pub fn offsets(&self) -> &[f64; 6] {
        &self.offsets
    }

    /// One reading of the six legs: out[i] = res·round((lᵢ + δᵢ + nᵢ)/res).
    ///
    /// Draws one standard normal per leg, in leg order, only when σ > 0; a noise-free
    /// encoder draws nothing. `round` rounds halves away from zero.
    #[inline]
    pub fn read(&mut self, legs: &[f64; 6], out: &mut [f64; 6]) {
        for i in 0..6 {
            let mut l = legs[i] + self.offsets[i];
            if self.noise_std > 0.0 {
                let n: f64 = StandardNormal.sample(&mut self.rng);
                l += self.noise_std * n;
            }
            out[i] = if self.resolution > 0.0 {
                self.resolution * (l / self.resolution).round()
            } else {
                l
            };
        }
    }
}

/// Additive white noise on the true pose and velocity.
#[derive(Debug, Clone)]
pub struct NoisyState {
    q_noise_std: [f64; 6],
    qd_noise_std: [f64; 6],
    silent: bool,
    rng: ChaCha8Rng,
}

impl NoisyState {
    /// Noise of standard deviations `q_noise_std` (m, rad) on q and `qd_noise_std`
    /// (m/s, rad/s) on q̇, all finite and ≥ 0, with the stream seeded with `seed`.
    pub fn new(
        q_noise_std: [f64; 6],
        qd_noise_std: [f64; 6],
        seed: u64,
    ) -> Result<Self, SensorError> {
        let bad = |v: &f64| !(v.is_finite() && *v >= 0.0);
        if let Some(index) = q_noise_std.iter().position(bad) {
            return Err(SensorError::InvalidQNoiseStd {
                index,
                value: q_noise_std[index],
            });
        }
        if let Some(index) = qd_noise_std.iter().position(bad) {
            return Err(SensorError::InvalidQdNoiseStd {
                index,
                value: qd_noise_std[index],
            });
        }
        let silent = q_noise_std.iter().chain(&qd_noise_std).all(|&s| s == 0.0);
        Ok(Self {
            q_noise_std,
            qd_noise_std,
            silent,
            rng: ChaCha8Rng::seed_from_u64(seed),
        })
    }

    /// Standard deviations of the pose noise, m and rad.
    pub fn q_noise_std(&self) -> &[f64; 6] {
        &self.q_noise_std
    }

    /// Standard deviations of the velocity noise, m/s and rad/s.
    pub fn qd_noise_std(&self) -> &[f64; 6] {
        &self.qd_noise_std
    }

    /// One reading: q_out = q + n, qd_out = q̇ + m.
    ///
    /// Draws twelve standard normals per reading, the six of q then the six of q̇ (a
    /// component with σ = 0 still draws, so the streams of the others do not shift); when
    /// every σ is zero it draws nothing and returns the true state.
    #[inline]
    pub fn read(
        &mut self,
        q: &[f64; 6],
        qd: &[f64; 6],
        q_out: &mut [f64; 6],
        qd_out: &mut [f64; 6],
    ) {
        *q_out = *q;
        *qd_out = *qd;
        if self.silent {
            return;
        }
        for (v, s) in q_out.iter_mut().zip(&self.q_noise_std) {
            let n: f64 = StandardNormal.sample(&mut self.rng);
            if *s > 0.0 {
                *v += s * n;
            }
        }
        for (v, s) in qd_out.iter_mut().zip(&self.qd_noise_std) {
            let n: f64 = StandardNormal.sample(&mut self.rng);
            if *s > 0.0 {
                *v += s * n;
            }
        }
    }
}

/// The parameters of every sensor type, with SPEC §9's defaults; a type reads only its own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorParams {
    /// Encoder resolution, m (default 1e-6; 0 = none).
    pub resolution: f64,
    /// Encoder noise standard deviation, m (default 0).
    pub noise_std: f64,
    /// Constant encoder offsets δ, m (default 0).
    pub offsets: [f64; 6],
    /// Pose-noise standard deviations of `noisy_state`, m and rad (default 0).
    pub q_noise_std: [f64; 6],
    /// Velocity-noise standard deviations of `noisy_state`, m/s and rad/s (default 0).
    pub qd_noise_std: [f64; 6],
}

impl Default for SensorParams {
    /// Resolution 1 µm, everything else zero.
    fn default() -> Self {
        Self {
            resolution: DEFAULT_RESOLUTION,
            noise_std: 0.0,
            offsets: [0.0; 6],
            q_noise_std: [0.0; 6],
            qd_noise_std: [0.0; 6],
        }
    }
}

/// The sensor of a run: what the controller receives each period.
#[derive(Debug, Clone, Default)]
pub enum Sensor {
    /// The true q and q̇.
    #[default]
    Ideal,
    /// q and q̇ with additive noise.
    NoisyState(NoisyState),
    /// Six measured leg lengths (the controller estimates q and q̇).
    LegEncoders(LegEncoders),
}

impl Sensor {
    /// Builds the sensor named `kind` (one of [`SENSOR_TYPES`]) from its parameters and seed.
    pub fn new(kind: &str, params: &SensorParams, seed: u64) -> Result<Self, SensorError> {
        match kind {
            "ideal" => Ok(Self::Ideal),
            "noisy_state" => Ok(Self::NoisyState(NoisyState::new(
                params.q_noise_std,
                params.qd_noise_std,
                seed,
            )?)),
            "leg_encoders" => Ok(Self::LegEncoders(LegEncoders::new(
                params.resolution,
                params.noise_std,
                params.offsets,
                seed,
            )?)),
            other => Err(SensorError::UnknownType {
                name: other.to_string(),
            }),
        }
    }

    /// The config name of the sensor type (`ideal`, `noisy_state`, `leg_encoders`).
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Ideal => SENSOR_TYPES[0],
            Self::NoisyState(_) => SENSOR_TYPES[1],
            Self::LegEncoders(_) => SENSOR_TYPES[2],
        }
    }

    /// Whether the controller receives the true state.
    pub fn is_ideal(&self) -> bool {
        matches!(self, Self::Ideal)
    }

    /// Whether the controller receives leg lengths (and must estimate the state).
    pub fn measures_legs(&self) -> bool {
        matches!(self, Self::LegEncoders(_))
    }
}
