//! The mass properties a config gives a body (SPEC §9, §13): the platform's own `mass`,
//! `inertia` and `com_offset`, a `payload` fixed to it, and the rigid-body model they make.
//!
//! Every inertia is checked to be one a body can have ([`stewart_dynamics::check_inertia`]):
//! the platform's own, the payload's and, through the same keys, the controller's nominal one.

use crate::ConfigError;
use serde::{Deserialize, Serialize};
use stewart_dynamics::{
    BodyError, DisturbanceSchedule, DynamicsError, Payload, RigidBody, RigidBodyParams,
    StewartPlatform,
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

/// `cylinder = { radius, height }`: a uniform cylinder with its axis along the platform's z.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderConfig {
    /// r, m (> 0).
    pub radius: f64,
    /// h, m (≥ 0; 0 is a disc).
    pub height: f64,
}

/// `[plant.payload]` (and `[controller.nominal.payload]`): a body fixed to the platform, with
/// its inertia given about its own centre of mass or by a shape of uniform density (SPEC §13).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadConfig {
    /// m, kg (> 0).
    pub mass: f64,
    /// Its centre of mass in the platform frame, from P, m (default [0, 0, 0]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com_offset: Option<[f64; 3]>,
    /// Principal moments or a full matrix about its own centre of mass, platform frame, kg·m².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<InertiaConfig>,
    /// A uniform box of full edge lengths [a, b, c] along the platform axes, m:
    /// I = m/12·(b² + c², a² + c², a² + b²).
    #[serde(default, rename = "box", skip_serializing_if = "Option::is_none")]
    pub box_edges: Option<[f64; 3]>,
    /// A uniform cylinder with its axis along the platform's z:
    /// I = (m/12·(3r² + h²), m/12·(3r² + h²), m r²/2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cylinder: Option<CylinderConfig>,
}

/// The keys that give a payload its inertia, one of which must be there.
pub const PAYLOAD_SHAPES: [&str; 3] = ["inertia", "box", "cylinder"];

/// A body error as a config error at its key (relative to the body's table).
fn body_error(e: BodyError) -> ConfigError {
    ConfigError::new(e.key(), e.to_string())
}

fn matrix(rows: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| rows[r][c])
}

impl PayloadConfig {
    /// The payload as a rigid body; errors name the key below the payload's table.
    pub fn body(&self) -> Result<RigidBody, ConfigError> {
        let com = Vector3::from(self.com_offset.unwrap_or([0.0; 3]));
        let body = match (&self.inertia, self.box_edges, self.cylinder) {
            (Some(InertiaConfig::Principal(m)), None, None) => {
                RigidBody::principal(self.mass, com, Vector3::from(*m))
            }
            (Some(InertiaConfig::Matrix(rows)), None, None) => {
                RigidBody::new(self.mass, com, matrix(rows))
            }
            (None, Some(edges), None) => {
                RigidBody::box_body(self.mass, edges).and_then(|b| b.with_com(com))
            }
            (None, None, Some(c)) => {
                RigidBody::cylinder(self.mass, c.radius, c.height).and_then(|b| b.with_com(com))
            }
            _ => return Err(self.shape_error()),
        };
        body.map_err(body_error)
    }

    /// The error of a payload with no shape key, or more than one.
    fn shape_error(&self) -> ConfigError {
        let given: Vec<&str> = [
            self.inertia.is_some(),
            self.box_edges.is_some(),
            self.cylinder.is_some(),
        ]
        .iter()
        .zip(PAYLOAD_SHAPES)
        .filter_map(|(g, k)| g.then_some(k))
        .collect();
        let choices = "`inertia` (about its centre of mass), `box = [a, b, c]` or `cylinder = { radius, height }`";
        match given.as_slice() {
            [first, second, ..] => ConfigError::new(
                *second,
                format!("give one of {choices}, not both `{first}` and `{second}`"),
            ),
            _ => ConfigError::new(
                "",
                format!("missing: give the payload's inertia as one of {choices}"),
            ),
        }
    }
}

/// The mass properties of a body as config gives them: the plant's, or the controller's
/// nominal ones (each absent nominal key taking the plant's).
#[derive(Clone, Debug, PartialEq)]
pub struct BodyKeys {
    /// The platform's own mass m, kg.
    pub mass: f64,
    /// Its principal moments or full matrix about its own centre of mass.
    pub inertia: InertiaConfig,
    /// Its centre of mass c, m, if off P.
    pub com_offset: Option<[f64; 3]>,
    /// g, m/s².
    pub gravity: f64,
    /// The payload fixed to it, if any.
    pub payload: Option<PayloadConfig>,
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

impl BodyKeys {
    /// The SPEC §9 payload of the platform's own body if `com_offset` or a full `inertia`
    /// matrix is given; `None` keeps the SPEC §2 rigid body (centre of mass at P, principal
    /// moments).
    fn own_payload(&self) -> Option<Payload> {
        let com = self.com_offset.map(Vector3::from);
        match (&self.inertia, com) {
            (InertiaConfig::Principal(_), None) => None,
            (InertiaConfig::Principal(i), Some(c)) => {
                Some(Payload::principal(c, Vector3::from(*i)))
            }
            (InertiaConfig::Matrix(rows), c) => Some(Payload {
                com_offset: c.unwrap_or_else(Vector3::zeros),
                inertia: matrix(rows),
            }),
        }
    }

    /// The rigid-body model of a geometry and these mass properties: the platform's own
    /// body, checked to be a body, plus the payload by the parallel-axis theorem; errors
    /// name the key relative to the body's table (`inertia`, `payload.box[1]`, ...).
    pub fn model(
        &self,
        geometry: Geometry,
        force_limit: f64,
        disturbance: DisturbanceSchedule,
    ) -> Result<StewartPlatform, ConfigError> {
        let payload = self.own_payload();
        let key = |e: DynamicsError| ConfigError::new(plant_key(e.field()), e.to_string());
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
            StewartPlatform::new(geometry, params, force_limit, disturbance).map_err(key)?;
        let model = match payload {
            Some(p) => model.with_payload(p).map_err(key)?,
            None => model,
        };
        // Positive definite is not enough: the principal moments must make a body (checked
        // in the form given, so that the message shows the values as written).
        let com = Vector3::from(self.com_offset.unwrap_or([0.0; 3]));
        let own = match &self.inertia {
            InertiaConfig::Principal(m) => RigidBody::principal(self.mass, com, Vector3::from(*m)),
            InertiaConfig::Matrix(rows) => RigidBody::new(self.mass, com, matrix(rows)),
        }
        .map_err(body_error)?;
        let Some(load) = &self.payload else {
            return Ok(model);
        };
        let load = load.body().map_err(|e| e.within("payload"))?;
        let (params, payload) = own.combine(&load).platform_parts(self.gravity);
        let combined = StewartPlatform::new(
            model.geometry().clone(),
            params,
            force_limit,
            model.disturbance().clone(),
        )
        .map_err(key)?;
        match payload {
            Some(p) => combined.with_payload(p).map_err(key),
            None => Ok(combined),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn payload(text: &str) -> Result<RigidBody, ConfigError> {
        let table: toml::Table = text.parse().unwrap();
        crate::component::from_table::<PayloadConfig>(table)?.body()
    }

    #[test]
    fn a_payload_takes_exactly_one_shape() {
        let e = payload("mass = 1.0").unwrap_err();
        assert_eq!(e.path, "");
        assert!(
            e.message.contains("inertia") && e.message.contains("cylinder"),
            "{e}"
        );
        let e =
            payload("mass = 1.0\nbox = [0.1, 0.1, 0.1]\ncylinder = { radius = 0.1, height = 0.1 }")
                .unwrap_err();
        assert_eq!(e.path, "cylinder");
        assert!(e.message.contains("not both `box` and `cylinder`"), "{e}");
        let e = payload("mass = 1.0\nbox = [0.1, -0.1, 0.1]").unwrap_err();
        assert_eq!(e.path, "box[1]");
        let e = payload("mass = 1.0\ninertia = [1.0, 1.0, 3.0]").unwrap_err();
        assert_eq!(e.path, "inertia");
        assert!(
            e.message.contains("is not a body: I_z = 3 > I_x + I_y = 2"),
            "{e}"
        );
        let b =
            payload("mass = 12.0\nbox = [1.0, 2.0, 3.0]\ncom_offset = [0.0, 0.0, 0.5]").unwrap();
        assert_eq!(*b.com(), Vector3::new(0.0, 0.0, 0.5));
        assert_eq!(b.inertia().diagonal(), Vector3::new(13.0, 10.0, 5.0));
    }
}
