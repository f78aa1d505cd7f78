//! The `[plant]` table: components that simulate the platform (SPEC §2, §8).

use crate::ConfigError;
use crate::component::Component;
pub use crate::component::{PlantConfig, PlantParts};
use serde::{Deserialize, Serialize};
use stewart_dynamics::{DisturbanceSchedule, Payload, RigidBodyParams, StewartPlatform};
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

/// `type = "stewart_platform"`: the rigid-body platform of SPEC §2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StewartPlatformConfig {
    /// ra, m.
    #[serde(default = "defaults::base_radius")]
    pub base_radius: f64,
    /// rb, m.
    #[serde(default = "defaults::platform_radius")]
    pub platform_radius: f64,
    /// θA, degrees.
    #[serde(default = "defaults::base_spacing")]
    pub base_joint_spacing_deg: f64,
    /// θB, degrees.
    #[serde(default = "defaults::platform_spacing")]
    pub platform_joint_spacing_deg: f64,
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
}

mod defaults {
    pub fn base_radius() -> f64 {
        0.20
    }
    pub fn platform_radius() -> f64 {
        0.10
    }
    pub fn base_spacing() -> f64 {
        20.0
    }
    pub fn platform_spacing() -> f64 {
        100.0
    }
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
            base_radius: defaults::base_radius(),
            platform_radius: defaults::platform_radius(),
            base_joint_spacing_deg: defaults::base_spacing(),
            platform_joint_spacing_deg: defaults::platform_spacing(),
            mass: defaults::mass(),
            inertia: defaults::inertia(),
            com_offset: None,
            gravity: defaults::gravity(),
            force_limit: defaults::force_limit(),
        }
    }
}

impl StewartPlatformConfig {
    /// The rigid-body model this table describes.
    pub fn model(&self, disturbance: DisturbanceSchedule) -> Result<StewartPlatform, ConfigError> {
        if !(self.force_limit.is_finite() && self.force_limit > 0.0) {
            return Err(ConfigError::new(
                "force_limit",
                format!("must be finite and > 0, got {}", self.force_limit),
            ));
        }
        let geometry = Geometry::from_radii(
            self.base_radius,
            self.platform_radius,
            self.base_joint_spacing_deg.to_radians(),
            self.platform_joint_spacing_deg.to_radians(),
        )
        .map_err(|e| ConfigError::new(plant_key(e.field().map(String::from)), e.to_string()))?;
        let payload = self.payload();
        let key = |e: stewart_dynamics::DynamicsError| {
            ConfigError::new(plant_key(e.field()), e.to_string())
        };
        let principal = match &self.inertia {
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
            mass: self.mass,
            inertia: principal,
            gravity: self.gravity,
        };
        let model =
            StewartPlatform::new(geometry, params, self.force_limit, disturbance).map_err(key)?;
        match payload {
            Some(p) => model.with_payload(p).map_err(key),
            None => Ok(model),
        }
    }

    /// The payload of SPEC §9 if `com_offset` or a full `inertia` matrix is given; `None`
    /// keeps the SPEC §2 rigid body (centre of mass at P, principal moments).
    fn payload(&self) -> Option<Payload> {
        let com = self.com_offset.map(Vector3::from);
        match (&self.inertia, com) {
            (InertiaConfig::Principal(_), None) => None,
            (InertiaConfig::Principal(i), Some(c)) => {
                Some(Payload::principal(c, Vector3::from(*i)))
            }
            (InertiaConfig::Matrix(rows), c) => Some(Payload {
                com_offset: c.unwrap_or_else(Vector3::zeros),
                inertia: Matrix3::from_fn(|r, k| rows[r][k]),
            }),
        }
    }
}

/// The `[plant]` key of a domain field: the field itself, with `_deg` for the joint
/// spacings, which the config gives in degrees.
fn plant_key(field: Option<String>) -> String {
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
        Ok(PlantParts {
            plant: Box::new(model.clone()),
            model,
        })
    }
}
