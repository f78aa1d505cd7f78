//! The `[plant]` table: components that simulate the platform (SPEC §2, §8).

use crate::ConfigError;
use crate::component::Component;
pub use crate::component::{PlantConfig, PlantHardware, PlantParts};
use serde::{Deserialize, Serialize};
use stewart_dynamics::{
    ActuatedPlatform, Actuator, ActuatorError, DisturbanceSchedule, LegFriction, Payload,
    RigidBodyParams, StewartPlatform,
};
use stewart_kinematics::{Geometry, Matrix3, Vector3};

/// `inertia`: principal moments `[Ixx, Iyy, Izz]` or a full symmetric positive-definite 3×3
/// matrix `[[..], [..], [..]]` about the centre of mass, platform frame, kg·m² (SPEC §9).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "three principal moments [Ixx, Iyy, Izz] or a 3×3 matrix [[..], [..], [..]], kg·m²"
)]
pub enum InertiaConfig {
    /// Principal moments along the platform axes.
    Principal([f64; 3]),
    /// A full tensor, rows of the matrix.
    Matrix([[f64; 3]; 3]),
}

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
        }
    }
}

/// The mass properties of a body as config gives them (the plant's or the controller's).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct MassKeys {
    /// m, kg.
    pub mass: f64,
    /// Principal moments or a full matrix about the centre of mass.
    pub inertia: InertiaConfig,
    /// c, m, if the centre of mass is off P.
    pub com_offset: Option<[f64; 3]>,
    /// g, m/s².
    pub gravity: f64,
}

/// The rigid-body model of a geometry and mass properties; errors name the config key.
pub(crate) fn body_model(
    geometry: Geometry,
    keys: &MassKeys,
    force_limit: f64,
    disturbance: DisturbanceSchedule,
) -> Result<StewartPlatform, ConfigError> {
    let payload = payload_of(&keys.inertia, keys.com_offset);
    let key =
        |e: stewart_dynamics::DynamicsError| ConfigError::new(plant_key(e.field()), e.to_string());
    let principal = match &keys.inertia {
        InertiaConfig::Principal(i) => Vector3::from(*i),
        InertiaConfig::Matrix(rows) => {
            // A full matrix is checked as a whole first (symmetric, positive definite).
            if let Some(payload) = &payload {
                payload.validate().map_err(key)?;
            }
            Vector3::new(rows[0][0], rows[1][1], rows[2][2])
        }
    };
    let params = RigidBodyParams {
        mass: keys.mass,
        inertia: principal,
        gravity: keys.gravity,
    };
    let model = StewartPlatform::new(geometry, params, force_limit, disturbance).map_err(key)?;
    match payload {
        Some(p) => model.with_payload(p).map_err(key),
        None => Ok(model),
    }
}

/// The payload of SPEC §9 if `com_offset` or a full `inertia` matrix is given; `None`
/// keeps the SPEC §2 rigid body (centre of mass at P, principal moments).
fn payload_of(inertia: &InertiaConfig, com_offset: Option<[f64; 3]>) -> Option<Payload> {
    let com = com_offset.map(Vector3::from);
    match (inertia, com) {
        (InertiaConfig::Principal(_), None) => None,
        (InertiaConfig::Principal(i), Some(c)) => Some(Payload::principal(c, Vector3::from(*i))),
        (InertiaConfig::Matrix(rows), c) => Some(Payload {
            com_offset: c.unwrap_or_else(Vector3::zeros),
            inertia: Matrix3::from_fn(|r, k| rows[r][k]),
        }),
    }
}

/// The mass keys of a built model (its payload's, or its principal moments).
pub(crate) fn mass_keys_of(model: &StewartPlatform) -> MassKeys {
    let p = model.params();
    let (inertia, com_offset) = match model.payload() {
        Some(pl) => {
            let i = pl.inertia;
            let rows = [0, 1, 2].map(|r| [i[(r, 0)], i[(r, 1)], i[(r, 2)]]);
            (InertiaConfig::Matrix(rows), Some(pl.com_offset.into()))
        }
        None => (InertiaConfig::Principal(p.inertia.into()), None),
    };
    MassKeys {
        mass: p.mass,
        inertia,
        com_offset,
        gravity: p.gravity,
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

    /// The body with actuator lag and leg friction, if `[plant.actuator]` or
    /// `[plant.friction]` is given; errors name the key below `plant`.
    pub fn actuated(
        &self,
        model: &StewartPlatform,
    ) -> Result<Option<ActuatedPlatform>, ConfigError> {
        if self.actuator.is_none() && self.friction.is_none() {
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
        ActuatedPlatform::new(model.clone(), actuator, friction)
            .map(Some)
            .map_err(key)
    }

    /// The rigid-body model this table describes.
    pub fn model(&self, disturbance: DisturbanceSchedule) -> Result<StewartPlatform, ConfigError> {
        if !(self.force_limit.is_finite() && self.force_limit > 0.0) {
            return Err(ConfigError::new(
                "force_limit",
                format!("must be finite and > 0, got {}", self.force_limit),
            ));
        }
        let keys = MassKeys {
            mass: self.mass,
            inertia: self.inertia.clone(),
            com_offset: self.com_offset,
            gravity: self.gravity,
        };
        body_model(self.geometry()?, &keys, self.force_limit, disturbance)
    }
}

/// The `[plant]` key of a domain field: the field itself, with `_deg` for the joint
/// spacings, which the config gives in degrees.
pub(crate) fn plant_key(field: Option<String>) -> String {
    match field {
        Some(f) if f.ends_with("_joint_spacing") => format!("{f}_deg"),
        Some(f) => f,
        None => "parameters".to_string(),
    }
}

#[typetag::serde(name = "stewart_platform")]
impl PlantConfig for Component<StewartPlatformConfig> {
    fn build(&self, disturbance: DisturbanceSchedule) -> Result<PlantParts, ConfigError> {
        let model = self.model(disturbance)?;
        let actuated = self.actuated(&model)?;
        let plant: Box<dyn stewart_dynamics::Plant> = match &actuated {
            Some(a) => Box::new(a.clone()),
            None => Box::new(model.clone()),
        };
        let hardware = PlantHardware {
            leg_offsets: self.leg_offsets()?,
            actuated,
            actuator_model: self.actuator.is_some(),
            delay_steps: self.delay_steps.unwrap_or(0),
        };
        Ok(PlantParts {
            plant,
            model,
            hardware,
        })
    }
}
