//! `[controller.safety]`: the workspace supervisor beside any controller (SPEC §13).
//!
//! The table sits in `[controller]` but belongs to no controller type: the run config takes
//! it out before the controller's own table is read, and the supervisor checks the state
//! the controller acts on (its estimate, or the true state).

use crate::ConfigError;
use crate::component::from_table;
use serde::{Deserialize, Serialize};
use stewart_dynamics::StewartPlatform;
use stewart_kinematics::Vector6;
use stewart_smc::{SafetySupervisor, Workspace};

/// The key of the table inside `[controller]`.
pub const SAFETY_KEY: &str = "safety";

/// `[controller.safety]`: `workspace_min`, `workspace_max` (x, y, z in m; φ, θ, ψ in rad).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyConfig {
    /// Lower bounds of the pose, per channel.
    pub workspace_min: [f64; 6],
    /// Upper bounds of the pose, per channel.
    pub workspace_max: [f64; 6],
}

impl SafetyConfig {
    /// Takes `[controller.safety]` out of a run table, parsed (errors at
    /// `controller.safety.…`); `None` without one.
    pub fn take(table: &mut toml::Table) -> Result<Option<SafetyConfig>, ConfigError> {
        let Some(toml::Value::Table(controller)) = table.get_mut("controller") else {
            return Ok(None);
        };
        match controller.remove(SAFETY_KEY) {
            None => Ok(None),
            Some(toml::Value::Table(t)) => from_table(t).map(Some).map_err(|e| {
                // An error of the table as a whole (a missing key) is at the table.
                let inner = if e.path == "config" { "" } else { &e.path };
                ConfigError::new(inner, e.message).within("controller.safety")
            }),
            Some(_) => Err(ConfigError::new(
                "controller.safety",
                "must be a table: [controller.safety] with workspace_min and workspace_max (6 each)",
            )),
        }
    }

    /// The workspace box; errors name the key below `controller.safety`.
    pub fn workspace(&self) -> Result<Workspace, ConfigError> {
        Workspace::new(self.workspace_min, self.workspace_max)
            .map_err(|e| ConfigError::new(e.key(), e.to_string()).within("controller.safety"))
    }

    /// The supervisor of a run from `initial_pose`, holding with `model` (the controller's).
    pub fn supervisor(
        &self,
        model: StewartPlatform,
        initial_pose: [f64; 6],
    ) -> Result<SafetySupervisor, ConfigError> {
        SafetySupervisor::new(self.workspace()?, model, Vector6::from(initial_pose))
            .map_err(|e| ConfigError::new(e.key(), e.to_string()).within("controller.safety"))
    }
}
