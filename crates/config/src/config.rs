//! The run config of SPEC §8: parsing, key-path errors, validation and the config hash.

pub use crate::ConfigError;
use crate::component::{
    BuildContext, Component, Components, ControllerConfig, PlantConfig, PlantParts,
    ReferenceConfig, from_table, marked_error, parse_toml,
};
use crate::safety::SafetyConfig;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use stewart_dynamics::DisturbanceSpec;
use stewart_kinematics::Geometry;

/// `[simulation]`: horizon, control period, integrator and initial condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationConfig {
    /// Length of the run, s.
    pub duration: f64,
    /// Control period, s; the plant integrates over each period with the force held.
    pub dt: f64,
    /// Integration method.
    #[serde(default)]
    pub integrator: Integrator,
    /// RK4 substeps per control period.
    #[serde(default = "one")]
    pub substeps: u32,
    /// Initial pose [x, y, z, φ, θ, ψ], m and rad.
    pub initial_pose: [f64; 6],
    /// Initial velocity q̇(0).
    #[serde(default)]
    pub initial_velocity: [f64; 6],
}

fn one() -> u32 {
    1
}

/// Integrators that `[simulation] integrator` accepts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Classic fourth-order Runge–Kutta.
    #[default]
    Rk4,
}

impl SimulationConfig {
    /// Number of control steps in the run: round(duration / dt) (so 0.0015 s at 1 ms is 2 steps).
    pub fn steps(&self) -> u64 {
        (self.duration / self.dt).round() as u64
    }

    fn validate(&self) -> Result<(), ConfigError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(ConfigError::new(
                "simulation.dt",
                format!("must be finite and > 0, got {}", self.dt),
            ));
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(ConfigError::new(
                "simulation.duration",
                format!("must be finite and > 0, got {}", self.duration),
            ));
        }
        // Both become a `Duration` somewhere (the realtime plant's period, deadlines).
        crate::input::seconds(self.dt, "simulation.dt")?;
        crate::input::seconds(self.duration, "simulation.duration")?;
        if self.duration / self.dt > 1e9 {
            return Err(ConfigError::new(
                "simulation.duration",
                "more than 1e9 control steps",
            ));
        }
        if self.steps() == 0 {
            return Err(ConfigError::new(
                "simulation.duration",
                format!(
                    "{} s is less than one control period (dt = {} s)",
                    self.duration, self.dt
                ),
            ));
        }
        if self.substeps == 0 || self.substeps > 10_000 {
            return Err(ConfigError::new(
                "simulation.substeps",
                format!("must be in 1..=10000, got {}", self.substeps),
            ));
        }
        for (key, v) in [
            ("initial_pose", &self.initial_pose),
            ("initial_velocity", &self.initial_velocity),
        ] {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(ConfigError::new(
                    format!("simulation.{key}[{i}]"),
                    "must be finite",
                ));
            }
        }
        Ok(())
    }
}

/// `[runtime] mode`: how plant and controller processes step together.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// The plant waits for the command of step k: deterministic, identical to `simulate`.
    #[default]
    Lockstep,
    /// The plant runs on the wall clock and applies the newest command.
    Realtime,
}

/// `[runtime] fallback`: what the plant applies once commands are missing for `command_timeout`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fallback {
    /// Keep applying the last command received.
    #[default]
    HoldLast,
    /// Apply zero leg forces.
    Zero,
}

/// `[runtime] restart`: whether `deploy` restarts a controller that died.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Restart {
    /// Never restart.
    #[default]
    #[serde(rename = "never")]
    Never,
    /// Restart the controller when it exits abnormally.
    #[serde(rename = "on-failure")]
    OnFailure,
}

/// `[runtime] wait`: how processes wait for the other side.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Wait {
    /// iceoryx2 events / WaitSet: the waiting process sleeps.
    #[default]
    Event,
    /// Busy-spin on the subscriber: lowest latency, burns a core.
    Spin,
    /// Sleep until shortly before the next message is due, then poll; falls back to
    /// blocking on the event when nothing comes (see `ipc::deadline`).
    Hybrid,
}

/// `[runtime] clock`: how the realtime plant waits for its next tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Clock {
    /// Sleep until a learned margin before the tick, then spin the rest (uses little CPU;
    /// on a VM a sleeping vCPU is sometimes given back late).
    #[default]
    Sleep,
    /// Spin between ticks, never sleeping (a core for the plant; the deadlines hold).
    Spin,
}

/// `[runtime]`: the process deployment settings (SPEC §7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RuntimeConfig {
    /// Lockstep or realtime.
    pub mode: Mode,
    /// Realtime: after this long without a fresh command the fallback applies, s.
    pub command_timeout: f64,
    /// What to apply after the timeout.
    pub fallback: Fallback,
    /// Controller restart policy of `deploy`.
    pub restart: Restart,
    /// Event, spin or hybrid waiting.
    pub wait: Wait,
    /// The realtime plant's clock between ticks: sleep or spin.
    pub clock: Clock,
    /// Instance name; part of every iceoryx2 service name.
    pub instance: String,
    /// Most restarts `deploy` makes before giving up.
    pub max_restarts: u32,
}

impl Default for RuntimeConfig {
    fn default() -> Self {
        Self {
            mode: Mode::Lockstep,
            command_timeout: 0.05,
            fallback: Fallback::HoldLast,
            restart: Restart::Never,
            wait: Wait::Event,
            clock: Clock::Sleep,
            instance: "default".to_string(),
            max_restarts: 5,
        }
    }
}

impl RuntimeConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        if !(self.command_timeout.is_finite() && self.command_timeout > 0.0) {
            return Err(ConfigError::new(
                "runtime.command_timeout",
                format!("must be finite and > 0, got {}", self.command_timeout),
            ));
        }
        crate::input::seconds(self.command_timeout, "runtime.command_timeout")?;
        crate::names::check_name(&self.instance)
            .map_err(|m| ConfigError::new("runtime.instance", m))?;
        Ok(())
    }
}

/// Weights of the quadratic cost J of the paper's pseudo-code: the tuning crate's, so that
/// the metrics and the tuner share one definition.
pub use stewart_tuning::CostWeights;

/// Normalisation scales of the cost and the saturation threshold (SPEC §2–§3 defaults).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricScales {
    /// Error scale per channel (m for x y z, rad for φ θ ψ).
    pub e_scale: [f64; 6],
    /// Error-rate scale per channel (m/s, rad/s).
    pub edot_scale: [f64; 6],
    /// Actuator force limit τ_max, N: saturation threshold and effort scale (in a run, the
    /// plant's `force_limit`; not part of a config's `[metrics]`).
    #[serde(skip_serializing)]
    pub force_limit: f64,
}

impl Default for MetricScales {
    fn default() -> Self {
        Self {
            e_scale: stewart_smc::E_SCALE,
            edot_scale: stewart_smc::EDOT_SCALE,
            force_limit: 100.0,
        }
    }
}

/// `[metrics]`: the cost weights ([`CostWeights`]: `w_e`, `w_edot`, `w_u`), the error scales
/// ([`MetricScales`]: `e_scale`, `edot_scale`; τ_max is the plant's `force_limit`) and the
/// settling time of the "settled" metrics, as one flat table.
///
/// J = Σ_k dt·(w_e‖e⊘e_scale‖² + w_ė‖ė⊘ė_scale‖² + w_u‖τ/τ_max‖²), the paper's tuning cost.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MetricsConfig {
    /// The weights of J.
    #[serde(flatten)]
    pub weights: CostWeights,
    /// The normalisation of e and ė.
    #[serde(flatten)]
    pub scales: MetricScales,
    /// Metrics "after settling" start at this time, s.
    pub settle_time: f64,
    /// Weight of the chattering term of J (SPEC §10), ≥ 0; left out of the canonical form at 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub w_du: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// The keys of `[metrics]`.
const METRICS_KEYS: [&str; 7] = [
    "w_e",
    "w_edot",
    "w_u",
    "w_du",
    "e_scale",
    "edot_scale",
    "settle_time",
];

impl Default for MetricsConfig {
    fn default() -> Self {
        Self {
            weights: CostWeights::default(),
            scales: MetricScales::default(),
            settle_time: 1.0,
            w_du: 0.0,
        }
    }
}

impl<'de> Deserialize<'de> for MetricsConfig {
    /// One flat table whose keys go to the type that owns them.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let table = toml::Table::deserialize(d)?;
        Self::from_toml(table).map_err(|e| D::Error::custom(marked_error(&e)))
    }
}

impl MetricsConfig {
    fn from_toml(table: toml::Table) -> Result<Self, ConfigError> {
        let (mut weights, mut scales) = (toml::Table::new(), toml::Table::new());
        let mut out = Self::default();
        for (key, value) in table {
            match key.as_str() {
                "w_e" | "w_edot" | "w_u" => {
                    weights.insert(key, value);
                }
                "e_scale" | "edot_scale" => {
                    scales.insert(key, value);
                }
                "w_du" => {
                    out.w_du = value
                        .as_float()
                        .or_else(|| value.as_integer().map(|i| i as f64))
                        .ok_or_else(|| ConfigError::new("w_du", "must be a number"))?;
                }
                "settle_time" => {
                    out.settle_time = value
                        .as_float()
                        .or_else(|| value.as_integer().map(|i| i as f64))
                        .ok_or_else(|| ConfigError::new("settle_time", "must be a number"))?;
                }
                "force_limit" => {
                    return Err(ConfigError::new(
                        "force_limit",
                        "τ_max of the cost is the plant's: set [plant] force_limit",
                    ));
                }
                _ => {
                    return Err(ConfigError::new(
                        key.as_str(),
                        format!("unknown key; known: {}", METRICS_KEYS.join(", ")),
                    ));
                }
            }
        }
        out.weights = from_table(weights)?;
        out.scales = from_table(scales)?;
        Ok(out)
    }

    /// The cost weights.
    pub fn weights(&self) -> CostWeights {
        self.weights
    }

    /// The cost scales, with the plant's force limit as τ_max.
    pub fn scales(&self, force_limit: f64) -> MetricScales {
        MetricScales {
            force_limit,
            ..self.scales
        }
    }

    fn validate(&self) -> Result<(), ConfigError> {
        let w = &self.weights;
        for (key, v) in [
            ("w_e", w.w_e),
            ("w_edot", w.w_edot),
            ("w_u", w.w_u),
            ("w_du", self.w_du),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::new(
                    format!("metrics.{key}"),
                    format!("must be finite and >= 0, got {v}"),
                ));
            }
        }
        let s = &self.scales;
        for (key, v) in [("e_scale", &s.e_scale), ("edot_scale", &s.edot_scale)] {
            if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(ConfigError::new(
                    format!("metrics.{key}[{i}]"),
                    format!("must be finite and > 0, got {}", v[i]),
                ));
            }
        }
        if !(self.settle_time.is_finite() && self.settle_time >= 0.0) {
            return Err(ConfigError::new(
                "metrics.settle_time",
                format!("must be finite and >= 0, got {}", self.settle_time),
            ));
        }
        Ok(())
    }
}

/// `[log]`: how much of the run `trajectory.csv` keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LogConfig {
    /// Keep every n-th control step (rows 0, n, 2n, …); the metrics still see every step.
    pub every: u64,
}

impl Default for LogConfig {
    fn default() -> Self {
        Self { every: 1 }
    }
}

impl LogConfig {
    /// Most steps between two kept rows.
    pub const MAX_EVERY: u64 = 1_000_000_000;

    fn validate(&self) -> Result<(), ConfigError> {
        if !(1..=Self::MAX_EVERY).contains(&self.every) {
            return Err(ConfigError::new(
                "log.every",
                format!("must be in 1..={}, got {}", Self::MAX_EVERY, self.every),
            ));
        }
        Ok(())
    }
}

/// `[sensor]`: what the controller measures (SPEC §9). The keys of another type than the
/// one chosen are refused.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// `"ideal"` (default), `"noisy_state"` or `"leg_encoders"`.
    #[serde(rename = "type", default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// Encoder resolution, m (0 = none, default 1e-6); `leg_encoders`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolution: Option<f64>,
    /// Encoder noise standard deviation, m (default 0); `leg_encoders`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_std: Option<f64>,
    /// Cutoff of the controller's velocity filter, Hz (default 200; 0 = raw difference); `leg_encoders`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_filter_hz: Option<f64>,
    /// Pose-noise standard deviations, m and rad; `noisy_state`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_noise_std: Option<[f64; 6]>,
    /// Velocity-noise standard deviations, m/s and rad/s; `noisy_state`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qd_noise_std: Option<[f64; 6]>,
    /// Seed of the sensor's random stream (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The largest leg residual of a least-squares pose the estimator accepts where Newton
    /// stalls near a singular pose; `leg_encoders`. See [`AcceptResidual`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accept_residual: Option<AcceptResidual>,
}

/// `[sensor] accept_residual`: a number of metres (≥ 0; 0, the default, requires Newton to
/// converge to its tolerance), or `"sensor"`: the bound the encoders' resolution and noise
/// explain, √6·resolution/2 + 7.1·noise_std (`stewart_kinematics::sensor_residual_bound`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged, expecting = "a residual in m (>= 0) or \"sensor\"")]
pub enum AcceptResidual {
    /// A bound, m.
    Meters(f64),
    /// `"sensor"`: the bound of the sensor's resolution and noise.
    Named(String),
}

/// The sensor types `[sensor] type` accepts.
pub const SENSOR_TYPES: [&str; 3] = stewart_dynamics::SENSOR_TYPES;

/// The keys of `[sensor]` besides `type` that a sensor type takes.
fn sensor_keys(kind: &str) -> &'static [&'static str] {
    match kind {
        "noisy_state" => &["q_noise_std", "qd_noise_std", "seed"],
        "leg_encoders" => &[
            "resolution",
            "noise_std",
            "velocity_filter_hz",
            "seed",
            "accept_residual",
        ],
        _ => &[],
    }
}

/// Default cutoff of the controller's velocity filter, Hz.
pub const DEFAULT_VELOCITY_FILTER_HZ: f64 = 200.0;

impl SensorConfig {
    /// The sensor type (`ideal` when absent).
    pub fn kind(&self) -> &str {
        self.kind.as_deref().unwrap_or("ideal")
    }

    /// The velocity-filter cutoff, Hz.
    pub fn velocity_filter_hz(&self) -> f64 {
        self.velocity_filter_hz
            .unwrap_or(DEFAULT_VELOCITY_FILTER_HZ)
    }

    /// The accepted least-squares residual of the estimator, m (0 when absent: Newton must
    /// converge); errors at `sensor.accept_residual`.
    pub fn accept_residual(&self) -> Result<f64, ConfigError> {
        let defaults = stewart_dynamics::SensorParams::default();
        let value = match &self.accept_residual {
            None => 0.0,
            Some(AcceptResidual::Meters(v)) => *v,
            Some(AcceptResidual::Named(name)) if name == "sensor" => {
                stewart_kinematics::sensor_residual_bound(
                    self.resolution.unwrap_or(defaults.resolution),
                    self.noise_std.unwrap_or(defaults.noise_std),
                )
            }
            Some(AcceptResidual::Named(other)) => {
                return Err(ConfigError::new(
                    "sensor.accept_residual",
                    format!(
                        "unknown value \"{other}\"; give a residual in m (>= 0; 0 = Newton must converge) or \"sensor\" (the bound of the resolution and noise)"
                    ),
                ));
            }
        };
        if !(value.is_finite() && value >= 0.0) {
            return Err(ConfigError::new(
                "sensor.accept_residual",
                format!("must be finite and >= 0 m (0 = Newton must converge), got {value}"),
            ));
        }
        Ok(value)
    }

    /// The error for `key`, given but not one of the chosen type's keys: with no `type`, that
    /// `sensor.type` is missing and which types take `key`.
    fn misplaced_key(&self, key: &str) -> ConfigError {
        let takes: Vec<&str> = SENSOR_TYPES
            .into_iter()
            .filter(|t| sensor_keys(t).contains(&key))
            .collect();
        let choices = SENSOR_TYPES.join(" | ");
        match &self.kind {
            None => ConfigError::new(
                "sensor.type",
                format!(
                    "missing: [sensor] gives `{key}`, which only type = {} takes; choose type = {choices}",
                    takes.join(" | ")
                ),
            ),
            Some(kind) => {
                let own = sensor_keys(kind);
                let own = if own.is_empty() {
                    "none besides type".to_string()
                } else {
                    own.join(", ")
                };
                ConfigError::new(
                    format!("sensor.{key}"),
                    format!(
                        "does not apply to type = \"{kind}\" (its keys: {own}); `{key}` is a key of type = {}",
                        takes.join(" | ")
                    ),
                )
            }
        }
    }

    /// The plant's sensor with the plant's true encoder offsets; errors name the key.
    pub fn build(&self, offsets: [f64; 6]) -> Result<stewart_dynamics::Sensor, ConfigError> {
        let kind = self.kind();
        let own = match kind {
            "ideal" | "noisy_state" | "leg_encoders" => sensor_keys(kind),
            other => {
                return Err(ConfigError::new(
                    "sensor.type",
                    format!(
                        "unknown sensor type `{other}`; valid: {}",
                        SENSOR_TYPES.map(|t| format!("\"{t}\"")).join(", ")
                    ),
                ));
            }
        };
        let given = [
            ("resolution", self.resolution.is_some()),
            ("noise_std", self.noise_std.is_some()),
            ("velocity_filter_hz", self.velocity_filter_hz.is_some()),
            ("q_noise_std", self.q_noise_std.is_some()),
            ("qd_noise_std", self.qd_noise_std.is_some()),
            ("seed", self.seed.is_some()),
            ("accept_residual", self.accept_residual.is_some()),
        ];
        if let Some((key, _)) = given.iter().find(|(k, g)| *g && !own.contains(k)) {
            return Err(self.misplaced_key(key));
        }
        let hz = self.velocity_filter_hz();
        if !(hz.is_finite() && hz >= 0.0) {
            return Err(ConfigError::new(
                "sensor.velocity_filter_hz",
                format!("must be finite and >= 0 Hz (0 = raw difference), got {hz}"),
            ));
        }
        self.accept_residual()?;
        let defaults = stewart_dynamics::SensorParams::default();
        let params = stewart_dynamics::SensorParams {
            resolution: self.resolution.unwrap_or(defaults.resolution),
            noise_std: self.noise_std.unwrap_or(defaults.noise_std),
            offsets,
            q_noise_std: self.q_noise_std.unwrap_or(defaults.q_noise_std),
            qd_noise_std: self.qd_noise_std.unwrap_or(defaults.qd_noise_std),
        };
        stewart_dynamics::Sensor::new(kind, &params, self.seed.unwrap_or(0)).map_err(|e| {
            let path = match &e {
                stewart_dynamics::SensorError::InvalidQNoiseStd { index, .. } => {
                    format!("sensor.q_noise_std[{index}]")
                }
                stewart_dynamics::SensorError::InvalidQdNoiseStd { index, .. } => {
                    format!("sensor.qd_noise_std[{index}]")
                }
                stewart_dynamics::SensorError::InvalidOffset { index, .. } => {
                    format!("plant.leg_offsets[{index}]")
                }
                other => other.key().to_string(),
            };
            ConfigError::new(path, e.to_string())
        })
    }
}

/// The file layout of a run config, as serde sees it.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RunFile {
    simulation: SimulationConfig,
    plant: Component<Box<dyn PlantConfig>>,
    reference: Component<Box<dyn ReferenceConfig>>,
    #[serde(default)]
    disturbance: Vec<DisturbanceSpec>,
    controller: Component<Box<dyn ControllerConfig>>,
    #[serde(default)]
    runtime: RuntimeConfig,
    #[serde(default)]
    metrics: MetricsConfig,
    #[serde(default, skip_serializing_if = "is_default_log")]
    log: LogConfig,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sensor: Option<SensorConfig>,
}

/// True for `[log]` as it is when absent (left out of the canonical form, so the hash of a
/// config without `[log]` does not change).
fn is_default_log(log: &LogConfig) -> bool {
    *log == LogConfig::default()
}

/// A parsed, validated run config (SPEC §8).
#[derive(Debug)]
pub struct RunConfig {
    /// `[simulation]`.
    pub simulation: SimulationConfig,
    /// `[plant]`.
    pub plant: Box<dyn PlantConfig>,
    /// `[reference]`.
    pub reference: Box<dyn ReferenceConfig>,
    /// `[[disturbance]]`, summed.
    pub disturbance: Vec<DisturbanceSpec>,
    /// `[controller]`.
    pub controller: Box<dyn ControllerConfig>,
    /// `[runtime]`.
    pub runtime: RuntimeConfig,
    /// `[metrics]`.
    pub metrics: MetricsConfig,
    /// `[log]`.
    pub log: LogConfig,
    /// `[sensor]` (the ideal sensor when absent).
    pub sensor: SensorConfig,
    /// `[controller.safety]`, the workspace supervisor, if given.
    pub safety: Option<SafetyConfig>,
    /// Folder that relative paths (e.g. `.fis` files) are resolved against.
    pub base_dir: PathBuf,
    hash: u64,
    /// [`RunConfig::handshake_hash`].
    handshake: u64,
    /// The TOML table the config was read from.
    table: toml::Table,
    /// The components that validating the config built, until a run takes them.
    built: BuiltOnce,
}

/// The components a config's validation built, kept for the first run of it.
#[derive(Default)]
struct BuiltOnce(std::sync::Mutex<Option<Components>>);

impl BuiltOnce {
    fn keep(&self, parts: Components) {
        *self.0.lock().unwrap_or_else(|e| e.into_inner()) = Some(parts);
    }

    fn take(&self) -> Option<Components> {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).take()
    }
}

impl std::fmt::Debug for BuiltOnce {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("BuiltOnce")
    }
}

/// The string values of keys ending in `_fis` and of `from` keys (nominal-model files),
/// anywhere in a TOML value, in document order.
fn collect_fis_paths(table: &toml::Table, out: &mut Vec<String>) {
    fn walk(value: &toml::Value, out: &mut Vec<String>) {
        match value {
            toml::Value::Table(t) => collect_fis_paths(t, out),
            toml::Value::Array(items) => items.iter().for_each(|v| walk(v, out)),
            _ => {}
        }
    }
    for (k, v) in table {
        match v {
            toml::Value::String(s) if k.ends_with("_fis") || k == "from" => out.push(s.clone()),
            _ => walk(v, out),
        }
    }
}

/// Removes a `[paths]` table from `table` and returns the folder that the config's relative
/// paths (`*_fis`, `from`) resolve against: `base_dir` (the config file's folder) without
/// one, else its `base` resolved against `base_dir` (an absolute `base` stays as it is). A
/// copied config keeps finding its files through it. Errors name `paths.base`, and a `base`
/// that is no folder says what it was resolved against.
pub fn take_paths_base(table: &mut toml::Table, base_dir: &Path) -> Result<PathBuf, ConfigError> {
    let Some(paths) = table.remove("paths") else {
        return Ok(base_dir.to_path_buf());
    };
    let toml::Value::Table(mut paths) = paths else {
        return Err(ConfigError::new(
            "paths",
            "must be a table: [paths] base = \"FOLDER\"",
        ));
    };
    let base = match paths.remove("base") {
        Some(toml::Value::String(b)) if !b.trim().is_empty() => b,
        Some(_) => {
            return Err(ConfigError::new(
                "paths.base",
                "must be a non-empty string: the folder relative paths resolve against",
            ));
        }
        None => {
            return Err(ConfigError::new(
                "paths.base",
                "missing: [paths] holds `base`, the folder relative paths resolve against",
            ));
        }
    };
    if let Some(key) = paths.keys().next() {
        return Err(ConfigError::new(
            format!("paths.{key}"),
            "unknown key; [paths] holds `base`",
        ));
    }
    let resolved = base_dir.join(&base);
    if !resolved.is_dir() {
        let against = if Path::new(&base).is_absolute() {
            String::new()
        } else {
            format!(
                " (`{base}` resolved against the config file's folder {})",
                folder_text(base_dir)
            )
        };
        return Err(ConfigError::new(
            "paths.base",
            format!("folder not found: {}{against}", resolved.display()),
        ));
    }
    Ok(resolved)
}

/// A folder as an error names it (`.` for the empty path of a bare file name).
pub fn folder_text(dir: &Path) -> String {
    if dir.as_os_str().is_empty() {
        ".".to_string()
    } else {
        dir.display().to_string()
    }
}

/// RK4's stability bound on the negative real axis: h·λ ≤ 2.785.
pub const RK4_STABILITY: f64 = 2.785;

/// FNV-1a, 64 bit: a stable hash that does not change across Rust versions.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl RunConfig {
    /// Reads and validates a config file; relative paths resolve against its folder.
    pub fn load(path: &Path) -> Result<RunConfig, ConfigError> {
        Self::load_with_duration(path, None)
    }

    /// Reads and validates a config file with `[simulation] duration` replaced by `duration`
    /// if one is given (`simulate --duration`); relative paths resolve against its folder.
    pub fn load_with_duration(
        path: &Path,
        duration: Option<f64>,
    ) -> Result<RunConfig, ConfigError> {
        let text = crate::input::read_text(path, "config")?;
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let mut table = parse_toml(&text)?;
        if let Some(d) = duration {
            match table.get_mut("simulation") {
                Some(toml::Value::Table(sim)) => {
                    sim.insert("duration".into(), toml::Value::Float(d));
                }
                _ => return Err(ConfigError::new("simulation", "missing table [simulation]")),
            }
        }
        Self::from_table(table, &base)
    }

    /// Parses and validates config text.
    pub fn from_toml_str(text: &str, base_dir: &Path) -> Result<RunConfig, ConfigError> {
        Self::from_table(parse_toml(text)?, base_dir)
    }

    /// Builds from an already parsed TOML table (used by experiments to derive runs).
    /// A `[paths] base` in it moves the folder relative paths resolve against
    /// ([`take_paths_base`]); the config's [`RunConfig::table`] no longer holds `[paths]`.
    pub fn from_table(table: toml::Table, base_dir: &Path) -> Result<RunConfig, ConfigError> {
        let mut table = table;
        let base = take_paths_base(&mut table, base_dir)?;
        let base_dir = base.as_path();
        let table_copy = table.clone();
        // The supervisor belongs to no controller type: its table is read on its own.
        let safety = SafetyConfig::take(&mut table)?;
        let mut file: RunFile = from_table(table)?;
        let serialise = |file: &RunFile| {
            toml::to_string(file)
                .map_err(|e| ConfigError::new("file", format!("cannot re-serialise: {e}")))
        };
        let mut canonical = serialise(&file)?.into_bytes();
        // The handshake's canonical form leaves out the run's length: plant and controller
        // must agree on everything else, but `deploy --duration`/`--soak` shorten only the
        // plant's run (the controller runs until the plant finishes).
        let duration = file.simulation.duration;
        file.simulation.duration = 0.0;
        let mut shared = serialise(&file)?.into_bytes();
        file.simulation.duration = duration;
        let common_start = canonical.len();
        if let Some(safety) = &safety {
            let text = toml::to_string(safety)
                .map_err(|e| ConfigError::new("file", format!("cannot re-serialise: {e}")))?;
            canonical.extend_from_slice(b"[controller.safety]\n");
            canonical.extend_from_slice(text.as_bytes());
        }
        // Files the config points at (`*_fis` keys) are part of what the run is.
        let mut referenced = Vec::new();
        collect_fis_paths(&table_copy, &mut referenced);
        for path in referenced {
            // Capped: an endless or oversized file is left to its loader to refuse.
            if let Ok(bytes) = crate::input::read_bytes(&base_dir.join(&path), "fis") {
                canonical.extend_from_slice(path.as_bytes());
                canonical.extend_from_slice(&bytes);
            }
        }
        shared.extend_from_slice(&canonical[common_start..]);
        let cfg = RunConfig {
            simulation: file.simulation,
            plant: file.plant.0,
            reference: file.reference.0,
            disturbance: file.disturbance,
            controller: file.controller.0,
            runtime: file.runtime,
            metrics: file.metrics,
            log: file.log,
            sensor: file.sensor.unwrap_or_default(),
            safety,
            base_dir: base_dir.to_path_buf(),
            hash: fnv1a(&canonical),
            handshake: fnv1a(&shared),
            table: table_copy,
            built: BuiltOnce::default(),
        };
        cfg.validate()?;
        Ok(cfg)
    }

    /// The TOML table the config was read from (relative paths as written).
    pub fn table(&self) -> &toml::Table {
        &self.table
    }

    /// A stable hash of the canonicalised config (for the plant–controller handshake).
    ///
    /// `runtime.mode` and the deployment keys are part of it, so both processes must agree.
    pub fn hash(&self) -> u64 {
        self.hash
    }

    /// The hash plant and controller compare at their handshake: [`hash`](Self::hash)
    /// without `[simulation] duration`, so a `deploy --duration` or `--soak` plant works
    /// with an outside `stewart controller` started from the original file.
    pub fn handshake_hash(&self) -> u64 {
        self.handshake
    }

    /// Builds every component of the run: plant, reference (one per side), sensor and
    /// controller.
    ///
    /// This is the one construction path of a run; errors name the key path. The first call
    /// takes the components that loading the config built to validate it, so a run builds
    /// each of them once; later calls build afresh.
    pub fn components(&self) -> Result<Components, ConfigError> {
        if let Some(parts) = self.built.take() {
            return Ok(parts);
        }
        self.build_with(self.controller.as_ref(), None)
    }

    /// The components with another controller table in place of `[controller]` (e.g. a
    /// tuning candidate); its errors are reported below `controller`.
    pub fn components_with(
        &self,
        controller: &dyn ControllerConfig,
    ) -> Result<Components, ConfigError> {
        self.build_with(controller, None)
    }

    /// The components of this (perturbed) config with the controller and its state estimator
    /// built on the model of `nominal`'s `[plant]` (rigid body, geometry, encoder offsets),
    /// so that perturbing the plant never changes the controller's model (SPEC §10).
    pub fn components_with_nominal(
        &self,
        nominal: &RunConfig,
        controller: &dyn ControllerConfig,
    ) -> Result<Components, ConfigError> {
        self.build_with(controller, Some(nominal))
    }

    /// Builds each component once: the plant, the references and the sensor of this config,
    /// and `controller` on the model of `nominal`'s plant (this config's without one).
    fn build_with(
        &self,
        controller: &dyn ControllerConfig,
        nominal: Option<&RunConfig>,
    ) -> Result<Components, ConfigError> {
        let plant = self.build_plant()?;
        let reference = self.reference.build().map_err(|e| e.within("reference"))?;
        let controller_reference = self.reference.build().map_err(|e| e.within("reference"))?;
        let sensor = self.sensor.build(plant.hardware.leg_offsets)?;
        let nominal_plant = nominal.map(RunConfig::build_plant).transpose()?;
        let model = nominal_plant.as_ref().unwrap_or(&plant);
        let ctx = BuildContext {
            base_dir: &self.base_dir,
            plant: &model.model,
            body: &model.body,
            leg_offsets: model.hardware.leg_offsets,
            dt: self.simulation.dt,
        };
        let built = controller.build(&ctx).map_err(|e| e.within("controller"))?;
        // The estimator is the controller's too: its model's geometry and encoder offsets.
        let sensing = controller
            .sensing(&ctx)
            .map_err(|e| e.within("controller"))?;
        let estimator_geometry = sensing
            .geometry
            .unwrap_or_else(|| ctx.plant.geometry().clone());
        let estimator_offsets = sensing.leg_offsets.unwrap_or(ctx.leg_offsets);
        let safety = match &self.safety {
            None => None,
            Some(safety) => {
                let own = controller.model(&ctx).map_err(|e| e.within("controller"))?;
                let model = own.unwrap_or_else(|| ctx.plant.clone());
                Some(safety.supervisor(model, self.simulation.initial_pose)?)
            }
        };
        Ok(Components {
            plant,
            reference,
            controller_reference,
            sensor,
            controller: built,
            estimator_geometry,
            estimator_offsets,
            safety,
        })
    }

    /// The plant of `[plant]` with the run's disturbance schedule.
    fn build_plant(&self) -> Result<PlantParts, ConfigError> {
        for (i, d) in self.disturbance.iter().enumerate() {
            d.validate(i)
                .map_err(|e| ConfigError::new("disturbance", e.to_string()))?;
        }
        let schedule = stewart_dynamics::DisturbanceSchedule::new(self.disturbance.clone())
            .map_err(|e| ConfigError::new("disturbance", e.to_string()))?;
        self.plant
            .build(schedule, &self.base_dir)
            .map_err(|e| e.within("plant"))
    }

    /// Refuses a plant time scale the integrator cannot resolve: RK4 is stable for a decay
    /// rate λ only while h·λ ≤ [`RK4_STABILITY`] (h = dt/substeps), so the actuator's time
    /// constant T must exceed h/2.785, and so must the viscous friction's fastest time scale,
    /// bounded by 1/(6 b·max(1/m, r²/I_min)) (six legs, r the largest platform anchor
    /// radius, I_min the smallest principal moment). The error names the key, the bound and
    /// the `substeps` that would serve.
    fn check_resolvable(
        &self,
        actuated: &stewart_dynamics::ActuatedPlatform,
    ) -> Result<(), ConfigError> {
        let dt = self.simulation.dt;
        let substeps = f64::from(self.simulation.substeps);
        let h = dt / substeps;
        let refuse = |key: &str, what: String, tau: f64| {
            let needed = (dt / (tau * RK4_STABILITY)).ceil();
            ConfigError::new(
                key,
                format!(
                    "{what} is faster than RK4 resolves at dt = {dt} s with substeps = {substeps}: \
                     a time scale must exceed (dt/substeps)/{RK4_STABILITY} = {:.3e} s; \
                     substeps = {needed} (or more) would serve",
                    h / RK4_STABILITY
                ),
            )
        };
        if let stewart_dynamics::Actuator::FirstOrder { time_constant } = actuated.actuator() {
            if time_constant * RK4_STABILITY < h {
                return Err(refuse(
                    "plant.actuator.time_constant",
                    format!("time_constant = {time_constant} s"),
                    time_constant,
                ));
            }
        }
        let b = actuated.friction().viscous();
        if b > 0.0 {
            let body = actuated.body();
            let p = body.params();
            let r2 = body
                .geometry()
                .platform_anchors()
                .iter()
                .map(|a| a.norm_squared())
                .fold(0.0, f64::max);
            let i_min = p.inertia.min();
            let rate = 6.0 * b * (1.0 / p.mass).max(if i_min > 0.0 { r2 / i_min } else { 0.0 });
            let tau = 1.0 / rate;
            if rate * h > RK4_STABILITY {
                return Err(refuse(
                    "plant.friction.viscous",
                    format!(
                        "the time scale of viscous = {b} N·s/m, about 1/(6 b·max(1/m, r²/I_min)) = {tau:.3e} s,"
                    ),
                    tau,
                ));
            }
        }
        Ok(())
    }

    /// Checks everything that can be checked without running: builds each component once.
    fn validate(&self) -> Result<(), ConfigError> {
        self.simulation.validate()?;
        self.runtime.validate()?;
        self.metrics.validate()?;
        self.log.validate()?;
        let parts = self.build_with(self.controller.as_ref(), None)?;
        if let Some(actuated) = &parts.plant.hardware.actuated {
            self.check_resolvable(actuated)?;
        }
        if let Some(hz) = self.sensor.velocity_filter_hz {
            let nyquist = 0.5 / self.simulation.dt;
            if hz >= nyquist {
                return Err(ConfigError::new(
                    "sensor.velocity_filter_hz",
                    format!(
                        "must be below the Nyquist frequency 1/(2·dt) = {nyquist} Hz at simulation.dt = {} s, got {hz:e}",
                        self.simulation.dt
                    ),
                ));
            }
        }
        self.reference
            .check_sampling(self.simulation.dt)
            .map_err(|e| e.within("reference"))?;
        self.built.keep(parts);
        Ok(())
    }
}

/// The platform geometry of a config file's `[plant]` table (for `stewart ik`/`fk --config`).
///
/// Only `[plant]` is read, so a file holding nothing else is fine.
pub fn load_geometry(path: &Path) -> Result<Geometry, ConfigError> {
    let text = crate::input::read_text(path, "config")?;
    let mut table = parse_toml(&text)?;
    let plant = table
        .remove("plant")
        .ok_or_else(|| ConfigError::new("plant", "missing table [plant]"))?;
    let plant = match plant {
        toml::Value::Table(t) => t,
        _ => return Err(ConfigError::new("plant", "must be a table")),
    };
    let plant: Box<dyn PlantConfig> = from_table::<Component<Box<dyn PlantConfig>>>(plant)
        .map_err(|e| e.within("plant"))?
        .0;
    let base = path.parent().unwrap_or(Path::new("."));
    let parts = plant
        .build(stewart_dynamics::DisturbanceSchedule::default(), base)
        .map_err(|e| e.within("plant"))?;
    Ok(parts.model.geometry().clone())
}
