//! The `[plant]` table: components that simulate the platform (SPEC §2, §8, §9, §13).

mod geometry_file;
mod stroke;

use crate::ConfigError;
pub(crate) use crate::body::plant_key;
pub use crate::body::{BodyKeys, CylinderConfig, InertiaConfig, PAYLOAD_SHAPES, PayloadConfig};
use crate::component::Component;
pub use crate::component::{PlantConfig, PlantHardware, PlantParts};
pub use geometry_file::{GEOMETRY_FILE_KEYS, GeometryKeys, MAX_GEOMETRY_FILE_BYTES};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use stewart_dynamics::{
    ActuatedPlatform, Actuator, ActuatorError, DisturbanceSchedule, LegFriction, StewartPlatform,
};
use stewart_kinematics::{Geometry, Vector3};
pub use stroke::{StopKind, StrokeConfig};

/// Six anchor points, rows `[x, y, z]`, m.
pub type Anchors = [[f64; 3]; 6];

/// `type = "stewart_platform"`: the rigid-body platform of SPEC §2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StewartPlatformConfig {
    /// ra, m (default 0.20).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_radius: Option<f64>,
    /// rb, m (default 0.10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform_radius: Option<f64>,
    /// θA, degrees (default 20).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_joint_spacing_deg: Option<f64>,
    /// θB, degrees (default 100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform_joint_spacing_deg: Option<f64>,
    /// Base anchors aᵢ in frame A, m, instead of the radii and spacings (with `platform_anchors`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_anchors: Option<Anchors>,
    /// Platform anchors bᵢᴮ in the platform frame, m (with `base_anchors`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform_anchors: Option<Anchors>,
    /// Encoder offsets δᵢ, m: leg encoders read lᵢ + δᵢ (what kinematic calibration finds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leg_offsets: Option<[f64; 6]>,
    /// Platform mass, kg.
    #[serde(default = "defaults::mass")]
    pub mass: f64,
    /// Inertia about the centre of mass in the platform frame, kg·m²: principal moments or a
    /// full symmetric positive-definite matrix.
    #[serde(default = "defaults::inertia")]
    pub inertia: InertiaConfig,
    /// Centre-of-mass offset c in the platform frame, m (the centre of mass is at P + R c).
    /// With it or a full `inertia` matrix the plant uses the payload model of SPEC §9.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com_offset: Option<[f64; 3]>,
    /// Gravitational acceleration, m/s².
    #[serde(default = "defaults::gravity")]
    pub gravity: f64,
    /// Actuator saturation |τᵢ| ≤ force_limit, N.
    #[serde(default = "defaults::force_limit")]
    pub force_limit: f64,
    /// `[plant.actuator]`: how the leg force follows the clamped command (SPEC §9).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator: Option<ActuatorConfig>,
    /// `[plant.friction]`: viscous and smooth-Coulomb leg friction (SPEC §9).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<FrictionConfig>,
    /// Transport delay N (control periods, integer ≥ 0): the command answering step k acts
    /// over [t_{k+N}, t_{k+N+1}).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "delay_steps"
    )]
    pub delay_steps: Option<usize>,
    /// `[plant.payload]`: a body fixed to the platform, added to the platform's own body by
    /// the parallel-axis theorem (SPEC §13).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<PayloadConfig>,
    /// `[plant.stroke]`: the legs' stroke limits and end stop (SPEC §13).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stroke: Option<StrokeConfig>,
    /// A geometry file (`stewart calibrate`'s output, relative to the config file) whose
    /// `base_anchors`, `platform_anchors` and `leg_offsets` take the place of absent keys.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<PathBuf>,
}

/// Largest `delay_steps` accepted (10 s at 1 kHz).
pub const MAX_DELAY_STEPS: usize = 10_000;

/// `delay_steps`: an integer in 0..=[`MAX_DELAY_STEPS`].
fn delay_steps<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<usize>, D::Error> {
    use serde::de::Error;
    let value = toml::Value::deserialize(d)?;
    match value {
        toml::Value::Integer(n) if (0..=MAX_DELAY_STEPS as i64).contains(&n) => {
            Ok(Some(n as usize))
        }
        other => Err(D::Error::custom(format!(
            "must be an integer number of control periods in 0..={MAX_DELAY_STEPS}, got {other}"
        ))),
    }
}

/// `[plant.actuator]`: `type = "ideal"` (the applied force is the clamped command) or
/// `type = "first_order"` with `time_constant` T > 0 s: ḟ = (u − f)/T.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorConfig {
    /// The actuator model.
    #[serde(rename = "type")]
    pub kind: ActuatorKind,
    /// T, s (`first_order` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_constant: Option<f64>,
}

/// `[plant.actuator] type`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActuatorKind {
    /// f = u.
    Ideal,
    /// ḟ = (u − f)/T.
    FirstOrder,
}

impl ActuatorConfig {
    /// The actuator model; errors name the key below `plant`.
    pub fn actuator(&self) -> Result<Actuator, ConfigError> {
        match (self.kind, self.time_constant) {
            (ActuatorKind::Ideal, None) => Ok(Actuator::Ideal),
            (ActuatorKind::Ideal, Some(_)) => Err(ConfigError::new(
                "actuator.time_constant",
                "applies only to type = \"first_order\"",
            )),
            (ActuatorKind::FirstOrder, Some(time_constant)) => {
                Ok(Actuator::FirstOrder { time_constant })
            }
            (ActuatorKind::FirstOrder, None) => Err(ConfigError::new(
                "actuator.time_constant",
                "missing: type = \"first_order\" needs time_constant (s, > 0)",
            )),
        }
    }
}

/// `[plant.friction]`: leg friction b l̇ + f_c tanh(l̇/v_s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionConfig {
    /// b, N·s/m (default 0).
    #[serde(default)]
    pub viscous: f64,
    /// f_c, N (default 0).
    #[serde(default)]
    pub coulomb: f64,
    /// v_s, m/s (default 1e-3).
    #[serde(default = "velocity_scale")]
    pub velocity_scale: f64,
}

fn velocity_scale() -> f64 {
    stewart_dynamics::DEFAULT_VELOCITY_SCALE
}

mod defaults {
    pub const BASE_RADIUS: f64 = 0.20;
    pub const PLATFORM_RADIUS: f64 = 0.10;
    pub const BASE_SPACING: f64 = 20.0;
    pub const PLATFORM_SPACING: f64 = 100.0;
    pub fn mass() -> f64 {
        1.1324
    }
    pub fn inertia() -> super::InertiaConfig {
        super::InertiaConfig::Principal([0.0025, 0.0025, 0.005])
    }
    pub fn gravity() -> f64 {
        9.81
    }
    pub fn force_limit() -> f64 {
        100.0
    }
}

impl Default for StewartPlatformConfig {
    fn default() -> Self {
        Self {
            base_radius: None,
            platform_radius: None,
            base_joint_spacing_deg: None,
            platform_joint_spacing_deg: None,
            base_anchors: None,
            platform_anchors: None,
            leg_offsets: None,
            mass: defaults::mass(),
            inertia: defaults::inertia(),
            com_offset: None,
            gravity: defaults::gravity(),
            force_limit: defaults::force_limit(),
            actuator: None,
            friction: None,
            delay_steps: None,
            payload: None,
            stroke: None,
            from: None,
        }
    }
}

/// Anchor rows as vectors.
pub(crate) fn anchor_vectors(rows: &Anchors) -> [Vector3<f64>; 6] {
    rows.map(Vector3::from)
}

/// A geometry from anchor rows; errors name `base_anchors` or `platform_anchors`, or, for
/// a singularity neither set causes alone, no key below the table and both in the message.
pub(crate) fn geometry_from_anchors(
    base: &Anchors,
    platform: &Anchors,
) -> Result<Geometry, ConfigError> {
    use stewart_kinematics::KinematicsError as K;
    Geometry::from_anchors(anchor_vectors(base), anchor_vectors(platform)).map_err(|e| match &e {
        K::NonFiniteAnchor { which, index } => {
            ConfigError::new(format!("{which}_anchors[{}]", index - 1), e.to_string())
        }
        K::SingularAnchors {
            degenerate: Some(which),
            ..
        } => ConfigError::new(format!("{which}_anchors"), e.to_string()),
        _ => ConfigError::new(
            "",
            format!("base_anchors and platform_anchors together: {e}"),
        ),
    })
}

/// A geometry from (ra, rb, θA°, θB°); errors name the key.
pub(crate) fn geometry_from_radii(radii: [f64; 4]) -> Result<Geometry, ConfigError> {
    Geometry::from_radii(
        radii[0],
        radii[1],
        radii[2].to_radians(),
        radii[3].to_radians(),
    )
    .map_err(|e| ConfigError::new(plant_key(e.field().map(String::from)), e.to_string()))
}

/// The names of the four layout keys, in the order of [`geometry_from_radii`].
pub(crate) const LAYOUT_KEYS: [&str; 4] = [
    "base_radius",
    "platform_radius",
    "base_joint_spacing_deg",
    "platform_joint_spacing_deg",
];

/// Checks six finite leg offsets (`leg_offsets[i]`).
pub(crate) fn check_leg_offsets(offsets: &[f64; 6]) -> Result<(), ConfigError> {
    match offsets.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(ConfigError::new(
            format!("leg_offsets[{i}]"),
            format!("must be finite, got {}", offsets[i]),
        )),
        None => Ok(()),
    }
}

impl StewartPlatformConfig {
    /// The four layout keys (ra, rb, θA°, θB°) as given.
    fn layout_keys(&self) -> [Option<f64>; 4] {
        [
            self.base_radius,
            self.platform_radius,
            self.base_joint_spacing_deg,
            self.platform_joint_spacing_deg,
        ]
    }

    /// The joint geometry: explicit anchors, or the semi-regular layout of the radii and spacings.
    pub fn geometry(&self) -> Result<Geometry, ConfigError> {
        let layout = self.layout_keys();
        match (&self.base_anchors, &self.platform_anchors) {
            (None, None) => {
                let d = [
                    defaults::BASE_RADIUS,
                    defaults::PLATFORM_RADIUS,
                    defaults::BASE_SPACING,
                    defaults::PLATFORM_SPACING,
                ];
                geometry_from_radii([0, 1, 2, 3].map(|i| layout[i].unwrap_or(d[i])))
            }
            (Some(base), Some(platform)) => {
                if let Some(i) = layout.iter().position(Option::is_some) {
                    return Err(ConfigError::new(
                        LAYOUT_KEYS[i],
                        "give either base_anchors/platform_anchors or the radii and joint spacings, not both",
                    ));
                }
                geometry_from_anchors(base, platform)
            }
            (Some(_), None) => Err(ConfigError::new(
                "platform_anchors",
                "missing: base_anchors needs platform_anchors (6 rows [x, y, z], m)",
            )),
            (None, Some(_)) => Err(ConfigError::new(
                "base_anchors",
                "missing: platform_anchors needs base_anchors (6 rows [x, y, z], m)",
            )),
        }
    }

    /// The encoder offsets δ (zero when absent).
    pub fn leg_offsets(&self) -> Result<[f64; 6], ConfigError> {
        let offsets = self.leg_offsets.unwrap_or([0.0; 6]);
        check_leg_offsets(&offsets)?;
        Ok(offsets)
    }

    /// The body with actuator lag, leg friction and stroke limits, if `[plant.actuator]`,
    /// `[plant.friction]` or `[plant.stroke]` is given; errors name the key below `plant`.
    pub fn actuated(
        &self,
        model: &StewartPlatform,
    ) -> Result<Option<ActuatedPlatform>, ConfigError> {
        if self.actuator.is_none() && self.friction.is_none() && self.stroke.is_none() {
            return Ok(None);
        }
        let key = |e: ActuatorError| {
            let path = e
                .key()
                .map_or("actuator", |k| k.trim_start_matches("plant."));
            ConfigError::new(path, e.to_string())
        };
        let actuator = match &self.actuator {
            None => Actuator::Ideal,
            Some(a) => a.actuator()?,
        };
        let friction = match self.friction {
            None => LegFriction::none(),
            Some(f) => LegFriction::new(f.viscous, f.coulomb, f.velocity_scale).map_err(key)?,
        };
        let actuated = ActuatedPlatform::new(model.clone(), actuator, friction).map_err(key)?;
        Ok(Some(match &self.stroke {
            Some(stroke) => actuated.with_stroke(stroke.stroke(self.leg_offsets()?)?),
            None => actuated,
        }))
    }

    /// The mass properties this table gives: the platform's own body and the payload.
    pub fn body_keys(&self) -> BodyKeys {
        BodyKeys {
            mass: self.mass,
            inertia: self.inertia.clone(),
            com_offset: self.com_offset,
            gravity: self.gravity,
            payload: self.payload.clone(),
        }
    }

    /// The rigid-body model this table describes (the `from` file already resolved, see
    /// [`Self::resolved`]).
    pub fn model(&self, disturbance: DisturbanceSchedule) -> Result<StewartPlatform, ConfigError> {
        if !(self.force_limit.is_finite() && self.force_limit > 0.0) {
            return Err(ConfigError::new(
                "force_limit",
                format!("must be finite and > 0, got {}", self.force_limit),
            ));
        }
        self.body_keys()
            .model(self.geometry()?, self.force_limit, disturbance)
    }

    /// Whether any geometry key (the layout or the anchors) is given.
    fn has_geometry(&self) -> bool {
        self.layout_keys().iter().any(Option::is_some)
            || self.base_anchors.is_some()
            || self.platform_anchors.is_some()
    }

    /// This table with the `from` file's keys in place of absent ones (relative to
    /// `base_dir`), and the file's keys, if there is a file. The geometry keys go as a group:
    /// any layout key or anchor given here hides the file's anchors.
    pub fn resolved(
        &self,
        base_dir: &Path,
    ) -> Result<(StewartPlatformConfig, Option<GeometryKeys>), ConfigError> {
        let Some(path) = &self.from else {
            return Ok((self.clone(), None));
        };
        let file = GeometryKeys::read(&base_dir.join(path))
            .map_err(|e| ConfigError::new("from", e.message))?;
        let mut out = self.clone();
        if !self.has_geometry() {
            out.base_anchors = file.base_anchors;
            out.platform_anchors = file.platform_anchors;
        }
        out.leg_offsets = self.leg_offsets.or(file.leg_offsets);
        Ok((out, Some(file)))
    }

    /// An error of the resolved table at `from`, naming the key in the file, if the value it
    /// is about came from the file.
    fn locate(&self, file: Option<&GeometryKeys>, e: ConfigError) -> ConfigError {
        let (Some(path), Some(file)) = (&self.from, file) else {
            return e;
        };
        let top = e.path.split(['[', '.']).next().unwrap_or_default();
        let from_file = match top {
            "" | "base_anchors" | "platform_anchors" => !self.has_geometry() && file.has_anchors(),
            "leg_offsets" => self.leg_offsets.is_none() && file.leg_offsets.is_some(),
            _ => false,
        };
        if !from_file {
            return e;
        }
        let key = if e.path.is_empty() {
            "plant".to_string()
        } else {
            format!("plant.{}", e.path)
        };
        ConfigError::new(
            "from",
            format!("{key} in {}: {}", path.display(), e.message),
        )
    }

    /// The plant of this table: the rigid body, its hardware and what the controllers'
    /// models fall back to; errors name the key below `plant`.
    fn parts(
        &self,
        disturbance: DisturbanceSchedule,
        base_dir: &Path,
    ) -> Result<PlantParts, ConfigError> {
        let (cfg, file) = self.resolved(base_dir)?;
        let locate = |e| self.locate(file.as_ref(), e);
        let model = cfg.model(disturbance).map_err(locate)?;
        let actuated = cfg.actuated(&model).map_err(locate)?;
        let plant: Box<dyn stewart_dynamics::Plant> = match &actuated {
            Some(a) => Box::new(a.clone()),
            None => Box::new(model.clone()),
        };
        let hardware = PlantHardware {
            leg_offsets: cfg.leg_offsets().map_err(locate)?,
            actuated,
            actuator_model: cfg.actuator.is_some(),
            delay_steps: cfg.delay_steps.unwrap_or(0),
        };
        Ok(PlantParts {
            plant,
            model,
            hardware,
            body: cfg.body_keys(),
        })
    }
}

#[typetag::serde(name = "stewart_platform")]
impl PlantConfig for Component<StewartPlatformConfig> {
    fn build(
        &self,
        disturbance: DisturbanceSchedule,
        base_dir: &Path,
    ) -> Result<PlantParts, ConfigError> {
        self.parts(disturbance, base_dir)
    }
}
