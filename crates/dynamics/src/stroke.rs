//! Stroke limits of the legs and what happens at their ends (SPEC §13 `[plant.stroke]`).
//!
//! A leg's stroke length is l = ‖p + R bᵢ − aᵢ‖ + δᵢ (δ the encoder offset, 0 by default).
//! Outside [min, max] the leg is at an end stop, which either ends the run
//! ([`EndStop::Fail`], checked by the caller after each step) or pushes back as a stiff
//! spring–damper along the leg ([`EndStop::Spring`]): −k(l − max) − c l̇ while l > max and
//! −k(l − min) − c l̇ while l < min, added to the leg's actuator force. The spring stores
//! ½k(l − limit)² and the damper takes c l̇² ≥ 0, so a stop creates no energy.

use crate::errors::DynamicsError;
use nalgebra::Vector6;
use stewart_kinematics::StrokeWindow;
use thiserror::Error;

/// What a leg does at the end of its stroke.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum EndStop {
    /// The run ends at the first step a leg is outside [min, max] (no force).
    #[default]
    Fail,
    /// A spring–damper stop acting along the leg beyond the window.
    Spring {
        /// k, N/m (finite, > 0).
        stiffness: f64,
        /// c, N·s/m (finite, ≥ 0).
        damping: f64,
    },
}

/// An invalid stroke parameter.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StrokeError {
    /// The window is not 0 < min < max, finite.
    #[error(
        "plant.stroke.min and plant.stroke.max must satisfy 0 < min < max (finite, m), got min = {min}, max = {max}"
    )]
    InvalidWindow {
        /// The minimum given, m.
        min: f64,
        /// The maximum given, m.
        max: f64,
    },
    /// The stop's stiffness is not finite and > 0.
    #[error("plant.stroke.stiffness must be finite and > 0 N/m, got {stiffness}")]
    InvalidStiffness {
        /// The value given, N/m.
        stiffness: f64,
    },
    /// The stop's damping is negative or not finite.
    #[error("plant.stroke.damping must be finite and >= 0 N·s/m, got {damping}")]
    InvalidDamping {
        /// The value given, N·s/m.
        damping: f64,
    },
    /// A leg offset is not finite.
    #[error("plant.leg_offsets[{index}] must be finite, got {offset} m")]
    InvalidOffset {
        /// Leg index, 0-based.
        index: usize,
        /// The value given, m.
        offset: f64,
    },
}

impl StrokeError {
    /// The config key path the error is about.
    pub fn key(&self) -> &'static str {
        match self {
            Self::InvalidWindow { min, .. } if !(min.is_finite() && *min > 0.0) => {
                "plant.stroke.min"
            }
            Self::InvalidWindow { .. } => "plant.stroke.max",
            Self::InvalidStiffness { .. } => "plant.stroke.stiffness",
            Self::InvalidDamping { .. } => "plant.stroke.damping",
            Self::InvalidOffset { .. } => "plant.leg_offsets",
        }
    }
}

/// The legs' stroke window with its end stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stroke {
    window: StrokeWindow,
    stop: EndStop,
    offsets: [f64; 6],
}

impl Stroke {
    /// Stroke lengths in [min, max] (m, 0 < min < max) with the given stop; no leg offsets.
    pub fn new(min: f64, max: f64, stop: EndStop) -> Result<Self, StrokeError> {
        let window =
            StrokeWindow::new(min, max).map_err(|_| StrokeError::InvalidWindow { min, max })?;
        if let EndStop::Spring { stiffness, damping } = stop {
            if !(stiffness.is_finite() && stiffness > 0.0) {
                return Err(StrokeError::InvalidStiffness { stiffness });
            }
            if !(damping.is_finite() && damping >= 0.0) {
                return Err(StrokeError::InvalidDamping { damping });
            }
        }
        Ok(Self {
            window,
            stop,
            offsets: [0.0; 6],
        })
    }

    /// The same stroke measured with encoder offsets δ (m): l = ‖p + R bᵢ − aᵢ‖ + δᵢ.
    pub fn with_leg_offsets(mut self, offsets: [f64; 6]) -> Result<Self, StrokeError> {
        if let Some(index) = offsets.iter().position(|d| !d.is_finite()) {
            return Err(StrokeError::InvalidOffset {
                index,
                offset: offsets[index],
            });
        }
        self.offsets = offsets;
        Ok(self)
    }

    /// The window [min, max], m.
    pub fn window(&self) -> StrokeWindow {
        self.window
    }

    /// The end stop.
    pub fn stop(&self) -> EndStop {
        self.stop
    }

    /// The leg offsets δ, m.
    pub fn leg_offsets(&self) -> [f64; 6] {
        self.offsets
    }

    /// Whether the stop is a spring (a force in the dynamics).
    pub fn is_spring(&self) -> bool {
        matches!(self.stop, EndStop::Spring { .. })
    }

    /// The stop force on a leg of stroke length l (m) extending at l̇ (m/s), N (positive
    /// extends): −k(l − max) − c l̇ beyond max, −k(l − min) − c l̇ below min, else 0 (and
    /// always 0 with [`EndStop::Fail`]).
    #[inline]
    pub fn force_at(&self, length: f64, rate: f64) -> f64 {
        match self.stop {
            EndStop::Fail => 0.0,
            EndStop::Spring { stiffness, damping } => {
                let limit = if length > self.window.max {
                    self.window.max
                } else if length < self.window.min {
                    self.window.min
                } else {
                    return 0.0;
                };
                -stiffness * (length - limit) - damping * rate
            }
        }
    }

    /// The stop force on leg `index` (0-based) of geometric length ‖p + R bᵢ − aᵢ‖ (m)
    /// extending at l̇ (m/s), N.
    #[inline]
    pub fn leg_force(&self, index: usize, geometric_length: f64, rate: f64) -> f64 {
        self.force_at(geometric_length + self.offsets[index], rate)
    }

    /// The six stop forces for geometric leg lengths and leg rates, N.
    pub fn forces(&self, lengths: &Vector6<f64>, rates: &Vector6<f64>) -> Vector6<f64> {
        Vector6::from_fn(|i, _| self.leg_force(i, lengths[i], rates[i]))
    }

    /// With [`EndStop::Fail`], the first leg (1-based) whose stroke length is outside
    /// [min, max] at time t, as [`DynamicsError::EndStop`]; always Ok with a spring.
    pub fn check(&self, t: f64, lengths: &Vector6<f64>) -> Result<(), DynamicsError> {
        if self.is_spring() {
            return Ok(());
        }
        match (0..6).find(|&i| !self.window.contains(lengths[i] + self.offsets[i])) {
            Some(i) => {
                let length = lengths[i] + self.offsets[i];
                let limit = if length > self.window.max {
                    self.window.max
                } else {
                    self.window.min
                };
                Err(DynamicsError::EndStop {
                    leg: i + 1,
                    length,
                    limit,
                    t,
                })
            }
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spring_law_and_its_mirror() {
        let s = Stroke::new(
            0.15,
            0.45,
            EndStop::Spring {
                stiffness: 1e5,
                damping: 50.0,
            },
        )
        .unwrap();
        assert_eq!(s.force_at(0.3, 1.0), 0.0);
        assert_eq!(s.force_at(0.45, 1.0), 0.0);
        assert_eq!(s.force_at(0.46, 0.2), -1e5 * (0.46 - 0.45) - 50.0 * 0.2);
        assert_eq!(s.force_at(0.14, -0.2), -1e5 * (0.14 - 0.15) + 50.0 * 0.2);
        let fail = Stroke::new(0.15, 0.45, EndStop::Fail).unwrap();
        assert_eq!(fail.force_at(0.5, 1.0), 0.0);
        let offset = s.with_leg_offsets([0.0, 0.0, 0.01, 0.0, 0.0, 0.0]).unwrap();
        assert_eq!(
            offset.leg_force(2, 0.445, 0.0),
            -1e5 * (0.445 + 0.01 - 0.45)
        );
        assert_eq!(offset.leg_force(1, 0.445, 0.0), 0.0);
    }

    #[test]
    fn fail_names_the_first_leg_outside_with_its_length_and_time() {
        let s = Stroke::new(0.15, 0.45, EndStop::Fail).unwrap();
        let l = Vector6::new(0.3, 0.3, 0.4500123, 0.1, 0.3, 0.3);
        let e = s.check(2.3100000000000005, &l).unwrap_err();
        assert_eq!(
            e,
            DynamicsError::EndStop {
                leg: 3,
                length: 0.4500123,
                limit: 0.45,
                t: 2.3100000000000005
            }
        );
        assert_eq!(e.to_string(), "end stop: leg 3 at 0.4500123 m, t = 2.31 s");
        assert!(s.check(0.0, &Vector6::repeat(0.45)).is_ok());
        let spring = Stroke::new(
            0.15,
            0.45,
            EndStop::Spring {
                stiffness: 1.0,
                damping: 0.0,
            },
        )
        .unwrap();
        assert!(spring.check(0.0, &l).is_ok());
    }

    #[test]
    fn bad_parameters_name_their_key() {
        let spring = |k, c| EndStop::Spring {
            stiffness: k,
            damping: c,
        };
        let cases = [
            (Stroke::new(0.0, 0.45, EndStop::Fail), "plant.stroke.min"),
            (Stroke::new(0.5, 0.45, EndStop::Fail), "plant.stroke.max"),
            (
                Stroke::new(0.1, f64::NAN, EndStop::Fail),
                "plant.stroke.max",
            ),
            (
                Stroke::new(0.1, 0.4, spring(0.0, 0.0)),
                "plant.stroke.stiffness",
            ),
            (
                Stroke::new(0.1, 0.4, spring(1.0, -1.0)),
                "plant.stroke.damping",
            ),
            (
                Stroke::new(0.1, 0.4, EndStop::Fail)
                    .and_then(|s| s.with_leg_offsets([0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0])),
                "plant.leg_offsets",
            ),
        ];
        for (result, key) in cases {
            let e = result.unwrap_err();
            assert_eq!(e.key(), key, "{e}");
            assert!(
                e.to_string().contains(key.trim_start_matches("plant.")),
                "{e}"
            );
        }
    }
}
