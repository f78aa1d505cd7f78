//! `[plant.stroke]`: the legs' stroke limits and their end stop (SPEC §13).

use crate::ConfigError;
use serde::{Deserialize, Serialize};
use stewart_dynamics::{EndStop, Stroke, StrokeError};

/// `[plant.stroke] stop`: what a leg does beyond [min, max].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopKind {
    /// The run ends at the first step a leg is outside [min, max].
    #[default]
    Fail,
    /// A spring–damper pushes the leg back: −k(l − max) − c l̇ beyond max (and the mirror at min).
    Spring,
}

/// `[plant.stroke]`: `min`, `max` (leg lengths l = ‖p + R b − a‖ + offset, m), `stop`
/// (`"fail"`, the default, or `"spring"` with `stiffness` and `damping`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrokeConfig {
    /// Shortest leg length, m.
    pub min: f64,
    /// Longest leg length, m.
    pub max: f64,
    /// The end stop.
    #[serde(default)]
    pub stop: StopKind,
    /// k, N/m (`spring` only, > 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// c, N·s/m (`spring` only, ≥ 0, default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
}

impl StrokeConfig {
    /// The stroke with the plant's encoder offsets; errors name the key below `plant`.
    pub fn stroke(&self, leg_offsets: [f64; 6]) -> Result<Stroke, ConfigError> {
        let stop = match (self.stop, self.stiffness, self.damping) {
            (StopKind::Fail, None, None) => EndStop::Fail,
            (StopKind::Fail, Some(_), _) | (StopKind::Fail, _, Some(_)) => {
                let key = if self.stiffness.is_some() {
                    "stiffness"
                } else {
                    "damping"
                };
                return Err(ConfigError::new(
                    format!("stroke.{key}"),
                    "applies only to stop = \"spring\" (stop is \"fail\", the default)",
                ));
            }
            (StopKind::Spring, Some(stiffness), damping) => EndStop::Spring {
                stiffness,
                damping: damping.unwrap_or(0.0),
            },
            (StopKind::Spring, None, _) => {
                return Err(ConfigError::new(
                    "stroke.stiffness",
                    "missing: stop = \"spring\" needs stiffness (N/m, > 0) and takes damping (N·s/m, default 0)",
                ));
            }
        };
        let key =
            |e: StrokeError| ConfigError::new(e.key().trim_start_matches("plant."), e.to_string());
        Stroke::new(self.min, self.max, stop)
            .and_then(|s| s.with_leg_offsets(leg_offsets))
            .map_err(key)
    }
}
