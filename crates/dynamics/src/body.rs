//! Rigid bodies that can exist, their shapes, and how two of them add up (SPEC §13 `payload`).
//!
//! A [`RigidBody`] is a mass, a centre of mass c (platform frame, from P) and an inertia I_c
//! about that centre of mass (platform frame), checked to be a body's ([`check_inertia`]).
//! Two bodies fixed to each other are one body: m = m₁ + m₂, c = (m₁c₁ + m₂c₂)/m, and by the
//! parallel-axis theorem I_c = Σₖ I_k + m_k(|d_k|² 1 − d_k d_kᵀ) with d_k = c_k − c.

use crate::inertia::{InertiaError, check_inertia, check_principal_inertia};
use crate::params::{Payload, RigidBodyParams};
use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

/// A body parameter that does not describe a rigid body.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BodyError {
    /// The mass is not finite and > 0.
    #[error("mass must be finite and > 0 kg, got {mass}")]
    InvalidMass {
        /// The value given, kg.
        mass: f64,
    },
    /// A component of the centre of mass is not finite.
    #[error("com_offset[{axis}] must be finite, got {value} m")]
    NonFiniteCom {
        /// Axis, 0-based.
        axis: usize,
        /// The value given, m.
        value: f64,
    },
    /// An edge of a box is negative or not finite.
    #[error("box[{index}] must be a finite edge length >= 0 m, got {value}")]
    InvalidBoxEdge {
        /// Edge index, 0-based (along x, y, z).
        index: usize,
        /// The value given, m.
        value: f64,
    },
    /// The radius or the height of a cylinder is invalid (radius > 0, height ≥ 0, finite).
    #[error("cylinder.{field} must be finite and {}, got {value} m", if *field == "radius" { "> 0" } else { ">= 0" })]
    InvalidCylinder {
        /// `radius` or `height`.
        field: &'static str,
        /// The value given, m.
        value: f64,
    },
    /// The inertia is not a body's.
    #[error(transparent)]
    Inertia(#[from] InertiaError),
}

impl BodyError {
    /// The config key the error is about, relative to the body's table (`mass`,
    /// `com_offset[2]`, `box[0]`, `cylinder.radius`, `inertia`, ...).
    pub fn key(&self) -> String {
        match self {
            Self::InvalidMass { .. } => "mass".into(),
            Self::NonFiniteCom { axis, .. } => format!("com_offset[{axis}]"),
            Self::InvalidBoxEdge { index, .. } => format!("box[{index}]"),
            Self::InvalidCylinder { field, .. } => format!("cylinder.{field}"),
            Self::Inertia(e) => e.key(),
        }
    }
}

/// A rigid body: mass, centre of mass and the inertia about it, all in the platform frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBody {
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

fn check_mass(mass: f64) -> Result<(), BodyError> {
    if mass.is_finite() && mass > 0.0 {
        Ok(())
    } else {
        Err(BodyError::InvalidMass { mass })
    }
}

fn check_com(com: &Vector3<f64>) -> Result<(), BodyError> {
    match (0..3).find(|&i| !com[i].is_finite()) {
        Some(axis) => Err(BodyError::NonFiniteCom {
            axis,
            value: com[axis],
        }),
        None => Ok(()),
    }
}

/// m(|d|² 1 − d dᵀ): the inertia about a point of a point mass m at d from it.
fn point_inertia(mass: f64, d: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mass
}

impl RigidBody {
    /// A body of mass m (kg) with its centre of mass at c (m) and the full inertia I_c (kg·m²)
    /// about it; I_c is checked ([`check_inertia`]) and symmetrised exactly.
    pub fn new(mass: f64, com: Vector3<f64>, inertia: Matrix3<f64>) -> Result<Self, BodyError> {
        check_mass(mass)?;
        check_com(&com)?;
        let (inertia, _) = check_inertia(&inertia)?;
        Ok(Self { mass, com, inertia })
    }

    /// A body with principal moments diag(I_x, I_y, I_z) about its centre of mass.
    pub fn principal(
        mass: f64,
        com: Vector3<f64>,
        moments: Vector3<f64>,
    ) -> Result<Self, BodyError> {
        check_mass(mass)?;
        check_com(&com)?;
        check_principal_inertia(&moments)?;
        Ok(Self {
            mass,
            com,
            inertia: Matrix3::from_diagonal(&moments),
        })
    }

    /// A uniform box with full edge lengths [a, b, c] (m) along the platform axes, centred
    /// on P: I = m/12·(b² + c², a² + c², a² + b²). An edge of 0 is a plate (on the
    /// triangle-inequality boundary); two are a rod, which has no positive-definite inertia.
    pub fn box_body(mass: f64, edges: [f64; 3]) -> Result<Self, BodyError> {
        check_mass(mass)?;
        if let Some(index) = (0..3).find(|&i| !(edges[i].is_finite() && edges[i] >= 0.0)) {
            return Err(BodyError::InvalidBoxEdge {
                index,
                value: edges[index],
            });
        }
        let [a2, b2, c2] = edges.map(|e| e * e);
        let k = mass / 12.0;
        let moments = Vector3::new(k * (b2 + c2), k * (a2 + c2), k * (a2 + b2));
        Self::principal(mass, Vector3::zeros(), moments)
    }

    /// A uniform cylinder of radius r and height h (m) with its axis along the platform's z,
    /// centred on P: I = (m/12·(3r² + h²), m/12·(3r² + h²), m r²/2).
    pub fn cylinder(mass: f64, radius: f64, height: f64) -> Result<Self, BodyError> {
        check_mass(mass)?;
        if !(radius.is_finite() && radius > 0.0) {
            return Err(BodyError::InvalidCylinder {
                field: "radius",
                value: radius,
            });
        }
        if !(height.is_finite() && height >= 0.0) {
            return Err(BodyError::InvalidCylinder {
                field: "height",
                value: height,
            });
        }
        let r2 = radius * radius;
        let across = mass / 12.0 * (3.0 * r2 + height * height);
        let moments = Vector3::new(across, across, mass * r2 / 2.0);
        Self::principal(mass, Vector3::zeros(), moments)
    }

    /// The same body moved (not rotated) so that its centre of mass is at `com` (m).
    pub fn with_com(self, com: Vector3<f64>) -> Result<Self, BodyError> {
        check_com(&com)?;
        Ok(Self { com, ..self })
    }

    /// The platform's own body as [`crate::StewartPlatform`] models it: the parameters' mass
    /// with, if a payload is given, its centre of mass and inertia about it, else the centre
    /// of mass at P and the principal moments of the parameters. Checked to be a body.
    pub fn from_platform(
        params: &RigidBodyParams,
        payload: Option<&Payload>,
    ) -> Result<Self, BodyError> {
        match payload {
            Some(p) => Self::new(params.mass, p.com_offset, p.inertia),
            None => Self::principal(params.mass, Vector3::zeros(), params.inertia),
        }
    }

    /// Mass m, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Centre of mass c in the platform frame, from P, m.
    pub fn com(&self) -> &Vector3<f64> {
        &self.com
    }

    /// Inertia I_c about the centre of mass, platform frame, kg·m² (symmetric).
    pub fn inertia(&self) -> &Matrix3<f64> {
        &self.inertia
    }

    /// The inertia about `point` (platform frame, m) by the parallel-axis theorem,
    /// I_c + m(|d|² 1 − d dᵀ) with d = c − point.
    pub fn inertia_about(&self, point: &Vector3<f64>) -> Matrix3<f64> {
        self.inertia + point_inertia(self.mass, &(self.com - point))
    }

    /// The body of `self` and `other` fixed together, about their common centre of mass.
    ///
    /// Two bodies make a body: the result's inertia is a body's whenever both are (the
    /// triangle inequality says ½tr(I)·1 − I ⪰ 0, which sums and point masses keep).
    pub fn combine(&self, other: &RigidBody) -> RigidBody {
        let mass = self.mass + other.mass;
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let inertia = self.inertia_about(&com) + other.inertia_about(&com);
        RigidBody {
            mass,
            com,
            inertia: (inertia + inertia.transpose()) * 0.5,
        }
    }

    /// The plant parameters of this body under gravity g: [`RigidBodyParams`] with its mass
    /// and the diagonal of I_c, and the [`Payload`] (c, I_c) that
    /// [`crate::StewartPlatform::with_payload`] takes, or `None` when the centre of mass is
    /// at P and I_c is diagonal (the SPEC §2 body, which needs no payload).
    pub fn platform_parts(&self, gravity: f64) -> (RigidBodyParams, Option<Payload>) {
        let i = &self.inertia;
        let params = RigidBodyParams {
            mass: self.mass,
            inertia: Vector3::new(i[(0, 0)], i[(1, 1)], i[(2, 2)]),
            gravity,
        };
        let diagonal = (0..3).all(|r| (0..3).all(|c| r == c || i[(r, c)] == 0.0));
        let payload = (self.com != Vector3::zeros() || !diagonal).then_some(Payload {
            com_offset: self.com,
            inertia: self.inertia,
        });
        (params, payload)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_follow_their_formulas() {
        let b = RigidBody::box_body(12.0, [1.0, 2.0, 3.0]).unwrap();
        assert_eq!(
            *b.inertia(),
            Matrix3::from_diagonal(&Vector3::new(13.0, 10.0, 5.0))
        );
        let c = RigidBody::cylinder(12.0, 1.0, 3.0).unwrap();
        assert_eq!(
            *c.inertia(),
            Matrix3::from_diagonal(&Vector3::new(12.0, 12.0, 6.0))
        );
        // The paper's plate is a thin disc: m r²/4 twice and m r²/2, exactly on the boundary.
        let disc = RigidBody::cylinder(2.0, 0.1, 0.0).unwrap();
        assert!((disc.inertia()[(2, 2)] - 0.01).abs() < 1e-17);
        assert_eq!(disc.inertia()[(2, 2)], 2.0 * disc.inertia()[(0, 0)]);
    }

    #[test]
    fn bad_shapes_name_their_key() {
        let cases: [(Result<RigidBody, BodyError>, &str); 7] = [
            (RigidBody::box_body(0.0, [1.0; 3]), "mass"),
            (RigidBody::box_body(1.0, [1.0, -1.0, 1.0]), "box[1]"),
            (RigidBody::box_body(1.0, [1.0, 0.0, 0.0]), "inertia"),
            (RigidBody::cylinder(1.0, 0.0, 1.0), "cylinder.radius"),
            (RigidBody::cylinder(1.0, 0.1, f64::NAN), "cylinder.height"),
            (
                RigidBody::principal(1.0, Vector3::new(0.0, 0.0, f64::NAN), Vector3::repeat(1.0)),
                "com_offset[2]",
            ),
            (
                RigidBody::principal(1.0, Vector3::zeros(), Vector3::new(1.0, 1.0, 3.0)),
                "inertia",
            ),
        ];
        for (result, key) in cases {
            let e = result.unwrap_err();
            assert_eq!(e.key(), key, "{e}");
        }
        let e = RigidBody::cylinder(1.0, -0.1, 1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "cylinder.radius must be finite and > 0, got -0.1 m"
        );
    }

    #[test]
    fn a_centred_diagonal_body_needs_no_payload() {
        let plate = RigidBody::from_platform(&RigidBodyParams::paper(), None).unwrap();
        let (params, payload) = plate.platform_parts(9.81);
        assert_eq!(params, RigidBodyParams::paper());
        assert_eq!(payload, None);
        let moved = plate.with_com(Vector3::new(0.0, 0.0, 0.01)).unwrap();
        let (_, payload) = moved.platform_parts(9.81);
        assert_eq!(payload.unwrap().com_offset, Vector3::new(0.0, 0.0, 0.01));
    }
}
