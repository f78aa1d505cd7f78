//! What every configurable component shares: the traits that config tables implement, the
//! context they are built in, and the key-path bookkeeping of their errors.
//!
//! A component is a TOML table with a `type` key (typetag) whose implementation builds the
//! domain object: [`PlantConfig`] → a plant, [`ReferenceConfig`] → a reference trajectory,
//! [`ControllerConfig`] → a controller, [`SchedulerConfig`] → a gain scheduler. Register a new
//! implementation with `#[typetag::serde(name = "...")]` on `impl XConfig for Component<YourConfig>`;
//! the [`Component`] wrapper makes errors inside your table name their full key path.
//!
//! This module imports nothing of what it configures except the domain traits, so `config`
//! (the run file) and the component modules (`plant`, `reference`, `controller`) can all depend
//! on it without depending on each other.

use crate::ConfigError;
use crate::body::BodyKeys;
use serde::{Deserialize, Serialize};
use std::path::Path;
use stewart_dynamics::{ActuatedPlatform, DisturbanceSchedule, Plant, StewartPlatform};
use stewart_kinematics::Geometry;
use stewart_smc::{Controller, GainScheduler, Reference};

/// What a plant config builds: the model to integrate and its rigid-body description.
pub struct PlantParts {
    /// The plant the simulator integrates (state [q, q̇], input: six leg forces).
    pub plant: Box<dyn Plant>,
    /// The rigid-body model: geometry, parameters, force limit; the controllers' default nominal model.
    pub model: StewartPlatform,
    /// What makes the plant behave like hardware (SPEC §9); the default is the ideal plant.
    pub hardware: PlantHardware,
    /// The mass properties as the config gives them (the platform's own body and the
    /// payload), which absent `[controller.nominal]` keys take.
    pub body: BodyKeys,
}

/// The hardware effects of a plant beyond its rigid body (SPEC §9).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlantHardware {
    /// Encoder offsets δᵢ, m: leg encoders read lᵢ + δᵢ.
    pub leg_offsets: [f64; 6],
    /// The body driven through actuators and friction, when `[plant.actuator]` or
    /// `[plant.friction]` is given (then it is also [`PlantParts::plant`]).
    pub actuated: Option<ActuatedPlatform>,
    /// Whether an actuator model is configured (the log gets `force_i` columns).
    pub actuator_model: bool,
    /// Transport delay N, control periods.
    pub delay_steps: usize,
}

/// The geometry and encoder offsets a controller's state estimator assumes: its own
/// model's; `None` takes the plant's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SensingModel {
    /// The joint geometry the controller believes in.
    pub geometry: Option<Geometry>,
    /// The encoder offsets δ the controller believes in, m.
    pub leg_offsets: Option<[f64; 6]>,
}

/// A `[plant]` table; `type` selects the implementation.
#[typetag::serde(tag = "type")]
pub trait PlantConfig: std::fmt::Debug + Send + Sync {
    /// Builds the plant with the run's disturbance schedule; files it names resolve against
    /// `base_dir` (the config file's folder); errors name keys below `plant`.
    fn build(
        &self,
        disturbance: DisturbanceSchedule,
        base_dir: &Path,
    ) -> Result<PlantParts, ConfigError>;
}

/// Everything a run is built of (what `RunConfig::components` returns).
pub struct Components {
    /// The plant and its rigid-body model.
    pub plant: PlantParts,
    /// The reference trajectory of the plant side (for the log's `ref_*` and `e_*` columns).
    pub reference: Box<dyn ReferenceTrajectory>,
    /// The reference trajectory of the controller side (the same trajectory, its own instance).
    pub controller_reference: Box<dyn ReferenceTrajectory>,
    /// The sensor of `[sensor]` (what the plant side measures).
    pub sensor: stewart_dynamics::Sensor,
    /// The controller.
    pub controller: Box<dyn Controller>,
    /// The geometry the controller-side estimator uses (the controller's model's).
    pub estimator_geometry: Geometry,
    /// The encoder offsets the controller-side estimator subtracts, m.
    pub estimator_offsets: [f64; 6],
    /// The workspace supervisor of `[controller.safety]`, holding with the controller's model.
    pub safety: Option<stewart_smc::SafetySupervisor>,
}

/// A desired trajectory, sampled at any time.
pub trait ReferenceTrajectory: Send + Sync {
    /// q_ref, q̇_ref and q̈_ref at time t.
    fn sample(&self, t: f64) -> Reference;
}

/// The `[reference]` table: which trajectory to follow.
#[typetag::serde(tag = "type")]
pub trait ReferenceConfig: std::fmt::Debug + Send + Sync {
    /// Builds the trajectory; errors name the key below `reference`.
    fn build(&self) -> Result<Box<dyn ReferenceTrajectory>, ConfigError>;

    /// Checks the trajectory against the control period `dt` (s), e.g. that no frequency it
    /// holds reaches the Nyquist frequency 1/(2 dt); errors name the key below `reference`.
    fn check_sampling(&self, dt: f64) -> Result<(), ConfigError> {
        let _ = dt;
        Ok(())
    }
}

/// What a controller or scheduler config may use while it is built.
#[derive(Clone, Copy, Debug)]
pub struct BuildContext<'a> {
    /// Folder that relative paths resolve against (the config file's folder).
    pub base_dir: &'a Path,
    /// The plant's rigid-body model (the default nominal model).
    pub plant: &'a StewartPlatform,
    /// The plant's mass properties as its config gives them (the platform's own body and
    /// the payload), the default of the controller's.
    pub body: &'a BodyKeys,
    /// The plant's encoder offsets δ (the default of the controller's), m.
    pub leg_offsets: [f64; 6],
    /// Control period, s.
    pub dt: f64,
}

/// A `[controller]` table; `type` selects the implementation.
#[typetag::serde(tag = "type")]
pub trait ControllerConfig: std::fmt::Debug + Send + Sync {
    /// Builds the controller; errors name keys below `controller`.
    fn build(&self, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, ConfigError>;

    /// The geometry and encoder offsets of the controller's own model, which its state
    /// estimator uses with leg encoders; the default (`None`s) takes the plant's.
    fn sensing(&self, ctx: &BuildContext<'_>) -> Result<SensingModel, ConfigError> {
        let _ = ctx;
        Ok(SensingModel::default())
    }

    /// The controller's own rigid-body model, with which the safety supervisor holds the
    /// platform (SPEC §13 `[controller.safety]`); the default (`None`) takes the plant's.
    fn model(&self, ctx: &BuildContext<'_>) -> Result<Option<StewartPlatform>, ConfigError> {
        let _ = ctx;
        Ok(None)
    }
}

/// A `[controller.scheduler]` table; `type` selects the implementation.
#[typetag::serde(tag = "type")]
pub trait SchedulerConfig: std::fmt::Debug + Send + Sync {
    /// Builds the scheduler; errors name keys below `scheduler`.
    fn build(&self, ctx: &BuildContext<'_>) -> Result<Box<dyn GainScheduler>, ConfigError>;
}

/// Parses TOML text into a table, reporting syntax errors with their line.
pub fn parse_toml(text: &str) -> Result<toml::Table, ConfigError> {
    text.parse::<toml::Table>().map_err(|e| {
        let mut message = e.to_string().trim_end().to_string();
        if message.ends_with("value was too large") {
            // TOML integers are 64-bit signed: say so instead of naming a Rust type.
            message.push_str(&format!(
                " (a TOML integer is a signed 64-bit number, at most {}; seeds are in 0..={})",
                i64::MAX,
                i64::MAX
            ));
        }
        ConfigError::new("file", message)
    })
}

/// Marks a key path carried inside an error message across a typetag boundary.
const PATH_MARK: char = '\u{1}';

/// A config error as a serde error message that carries its key path out of a nested
/// deserializer (see [`nested_component`]).
pub fn marked_error(e: &ConfigError) -> String {
    format!("{PATH_MARK}{}{PATH_MARK}{}", e.path, e.message)
}

/// Joins two dotted key paths; `.` or empty parts are dropped.
fn join_path(outer: &str, inner: &str) -> String {
    let parts: Vec<&str> = [outer, inner]
        .into_iter()
        .filter(|p| !p.is_empty() && *p != ".")
        .collect();
    parts.join(".")
}

/// Splits a message into (inner key path, message) if it carries a marked path.
///
/// The "in `key`" lines that typetag appends are dropped: the path already says it.
fn split_marked(message: &str) -> (String, String) {
    let (path, msg) = match message
        .strip_prefix(PATH_MARK)
        .and_then(|rest| rest.split_once(PATH_MARK))
    {
        Some((path, msg)) => (path.to_string(), msg),
        None => (String::new(), message),
    };
    let msg = msg
        .lines()
        .filter(|l| !(l.starts_with("in `") && l.ends_with('`')))
        .collect::<Vec<_>>()
        .join("\n");
    (path, msg)
}

/// A component table (`type = ...`) deserialized with its own key-path tracking.
///
/// typetag buffers a trait object's table before deserializing it, which hides the key path
/// of errors inside it; this wrapper tracks the path inside and carries it out in the error.
#[derive(Debug)]
pub struct Component<T>(pub T);

impl<T> std::ops::Deref for Component<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

impl<T: Serialize> Serialize for Component<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de, T: serde::de::DeserializeOwned> Deserialize<'de> for Component<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        nested_component(d, "").map(Component)
    }
}

/// Deserializes a component stored under `key` inside a typetag-built table, carrying the
/// key path of an error out (use with `#[serde(deserialize_with = ...)]`).
pub fn nested_component<'de, D, T>(d: D, key: &str) -> Result<T, D::Error>
where
    D: serde::Deserializer<'de>,
    T: serde::de::DeserializeOwned,
{
    let value = toml::Value::deserialize(d)?;
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let (inner, msg) = split_marked(&e.into_inner().to_string());
        <D::Error as serde::de::Error>::custom(format!(
            "{PATH_MARK}{}{PATH_MARK}{msg}",
            join_path(key, &join_path(&path, &inner))
        ))
    })
}

/// Deserializes `T` from a TOML table, naming the key path of the first error.
pub fn from_table<T: serde::de::DeserializeOwned>(table: toml::Table) -> Result<T, ConfigError> {
    serde_path_to_error::deserialize(table).map_err(|e| {
        let outer = e.path().to_string();
        let (inner, message) = split_marked(&e.into_inner().to_string());
        let path = join_path(&outer, &inner);
        let path = if path.is_empty() {
            "config".to_string()
        } else {
            path
        };
        ConfigError::new(path, message)
    })
}
