//! Joint layout of the base and the platform (SPEC §2).

use crate::conditioning::condition_number;
use crate::errors::KinematicsError;
use crate::rotation::EulerTrig;
use nalgebra::{Vector3, Vector6};
use std::f64::consts::PI;

/// Above this condition number at the home pose, explicit anchors are rejected as singular.
pub const ARCHITECTURE_CONDITION_LIMIT: f64 = 1e8;

/// Two spacings closer than this (rad) are treated as equal (θA = θB singularity).
const SPACING_TOLERANCE: f64 = 1e-9;

/// Whether six points lie on one line (or coincide), to rounding: the scatter matrix of
/// the points about their mean has at most one eigenvalue above 1e-18 of the largest.
///
/// Six legs that all meet one line are linearly dependent as lines (their Plücker
/// coordinates are orthogonal to that line's under the reciprocal product), so such an
/// anchor set alone makes the architecture singular.
fn collinear(points: &[Vector3<f64>; 6]) -> bool {
    let mean = points.iter().sum::<Vector3<f64>>() / 6.0;
    let scatter = points.iter().fold(nalgebra::Matrix3::zeros(), |acc, p| {
        let d = p - mean;
        acc + d * d.transpose()
    });
    let mut eigen: Vec<f64> = scatter.symmetric_eigenvalues().iter().copied().collect();
    eigen.sort_by(|a, b| b.total_cmp(a));
    eigen[1] <= 1e-18 * eigen[0]
}

/// The four parameters of the semi-regular hexagon layout of SPEC §2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointAngles {
    /// ra, base joint radius, m.
    pub base_radius: f64,
    /// rb, platform joint radius, m.
    pub platform_radius: f64,
    /// θA, angle between the two base joints of a pair, rad.
    pub base_spacing: f64,
    /// θB, angle between the two platform joints of a pair, rad.
    pub platform_spacing: f64,
}

/// The platform architecture: six base anchors aᵢ (frame A) and six platform anchors bᵢᴮ (platform frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    base: [Vector3<f64>; 6],
    platform: [Vector3<f64>; 6],
    layout: Option<JointAngles>,
}

/// Joint angles λᵢ of SPEC §2: (2i−1)π/3 − θ/2 for odd i, λᵢ₋₁ + θ for even i (1-based).
fn joint_angles(spacing: f64) -> [f64; 6] {
    let mut lambda = [0.0; 6];
    for pair in 0..3 {
        let i = (2 * pair + 1) as f64; // odd 1-based index
        lambda[2 * pair] = (2.0 * i - 1.0) * PI / 3.0 - spacing / 2.0;
        lambda[2 * pair + 1] = lambda[2 * pair] + spacing;
    }
    lambda
}

fn ring(radius: f64, spacing: f64) -> [Vector3<f64>; 6] {
    joint_angles(spacing).map(|l| Vector3::new(radius * l.cos(), radius * l.sin(), 0.0))
}

fn check_finite(field: &'static str, value: f64) -> Result<(), KinematicsError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(KinematicsError::NonFiniteParameter { field, value })
    }
}

impl Geometry {
    /// The semi-regular hexagon layout of SPEC §2 from (ra, rb, θA, θB); angles in rad.
    pub fn from_radii(
        base_radius: f64,
        platform_radius: f64,
        base_spacing_rad: f64,
        platform_spacing_rad: f64,
    ) -> Result<Self, KinematicsError> {
        let fields = [
            ("base_radius", base_radius),
            ("platform_radius", platform_radius),
            ("base_joint_spacing", base_spacing_rad),
            ("platform_joint_spacing", platform_spacing_rad),
        ];
        for (field, value) in fields {
            check_finite(field, value)?;
        }
        for (field, value) in &fields[..2] {
            if *value <= 0.0 {
                return Err(KinematicsError::NonPositiveRadius {
                    field,
                    value: *value,
                });
            }
        }
        for (field, value) in &fields[2..] {
            if !(0.0..=2.0 * PI / 3.0).contains(value) {
                return Err(KinematicsError::SpacingOutOfRange {
                    field,
                    value: *value,
                });
            }
        }
        if (base_spacing_rad - platform_spacing_rad).abs() < SPACING_TOLERANCE {
            return Err(KinematicsError::ArchitectureSingular {
                base_spacing: base_spacing_rad,
                platform_spacing: platform_spacing_rad,
            });
        }
        let mut geometry = Self::from_anchors(
            ring(base_radius, base_spacing_rad),
            ring(platform_radius, platform_spacing_rad),
        )?;
        geometry.layout = Some(JointAngles {
            base_radius,
            platform_radius,
            base_spacing: base_spacing_rad,
            platform_spacing: platform_spacing_rad,
        });
        Ok(geometry)
    }

    /// A geometry from six explicit anchor pairs: aᵢ in frame A, bᵢᴮ in the platform frame.
    ///
    /// Rejects non-finite coordinates and anchors whose Jacobian is singular at the home pose.
    pub fn from_anchors(
        base: [Vector3<f64>; 6],
        platform: [Vector3<f64>; 6],
    ) -> Result<Self, KinematicsError> {
        for (which, anchors) in [("base", &base), ("platform", &platform)] {
            if let Some(index) = anchors
                .iter()
                .position(|a| !a.iter().all(|c| c.is_finite()))
            {
                return Err(KinematicsError::NonFiniteAnchor {
                    which,
                    index: index + 1,
                });
            }
        }
        let geometry = Self {
            base,
            platform,
            layout: None,
        };
        let condition = match geometry.jacobian(&geometry.home_pose()) {
            Ok(j) => condition_number(&j),
            Err(_) => f64::INFINITY,
        };
        if condition > ARCHITECTURE_CONDITION_LIMIT {
            let degenerate = [("base", &base), ("platform", &platform)]
                .into_iter()
                .find(|(_, anchors)| collinear(anchors))
                .map(|(which, _)| which);
            return Err(KinematicsError::SingularAnchors {
                condition,
                degenerate,
            });
        }
        Ok(geometry)
    }

    /// The paper's platform with this project's SPEC §2 [decision]: ra = 0.20 m, rb = 0.10 m, θA = 20°, θB = 100°.
    pub fn paper() -> Self {
        Self::from_radii(0.20, 0.10, 20f64.to_radians(), 100f64.to_radians())
            .expect("the SPEC §2 geometry is valid")
    }

    /// Base anchors aᵢ in frame A, m.
    pub fn base_anchors(&self) -> &[Vector3<f64>; 6] {
        &self.base
    }

    /// Platform anchors bᵢᴮ in the platform frame, m.
    pub fn platform_anchors(&self) -> &[Vector3<f64>; 6] {
        &self.platform
    }

    /// The (ra, rb, θA, θB) parameters, if the geometry was built from them.
    pub fn layout(&self) -> Option<&JointAngles> {
        self.layout.as_ref()
    }

    /// A reference pose used to test the architecture: level, centred, at a height equal to
    /// the largest anchor radius above the mean base-anchor plane.
    pub fn home_pose(&self) -> Vector6<f64> {
        let radius = self
            .base
            .iter()
            .chain(self.platform.iter())
            .map(|a| a.xy().norm())
            .fold(0.0, f64::max);
        let base_z = self.base.iter().map(|a| a.z).sum::<f64>() / 6.0;
        let platform_z = self.platform.iter().map(|b| b.z).sum::<f64>() / 6.0;
        Vector6::new(
            0.0,
            0.0,
            base_z - platform_z + radius.max(1e-3),
            0.0,
            0.0,
            0.0,
        )
    }
}

/// The plane of the base joints, which the platform must not cross.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BasePlane {
    /// The mean of the base anchors aᵢ, frame A, m.
    pub centre: Vector3<f64>,
    /// Unit normal of the plane, pointing to the platform's side (that of the home pose).
    pub normal: Vector3<f64>,
}

impl Geometry {
    /// The plane of the base anchors (through their mean, least squares; exactly z = const
    /// when the anchors share their z), its normal towards the platform at the home pose.
    pub fn base_plane(&self) -> BasePlane {
        let centre = self.base.iter().sum::<Vector3<f64>>() / 6.0;
        let flat = self.base.iter().all(|a| a.z == self.base[0].z);
        let mut normal = if flat {
            Vector3::z()
        } else {
            let scatter = self.base.iter().fold(nalgebra::Matrix3::zeros(), |acc, a| {
                let d = a - centre;
                acc + d * d.transpose()
            });
            let eigen = scatter.symmetric_eigen();
            eigen
                .eigenvectors
                .column(eigen.eigenvalues.imin())
                .into_owned()
        };
        let home = self.home_pose();
        let platform_mean = self.platform.iter().sum::<Vector3<f64>>() / 6.0;
        let above = Vector3::new(home[0], home[1], home[2]) + platform_mean - centre;
        if normal.dot(&above) < 0.0 {
            normal = -normal;
        }
        BasePlane { centre, normal }
    }

    /// The signed distance of the platform's centre (the mean of its anchors, p + R b̄ᴮ)
    /// from `plane` at pose q, m: positive on the platform's side, ≤ 0 for the mirror
    /// assembly (the same leg lengths with the platform reflected through the base plane).
    #[inline]
    pub fn platform_height(&self, plane: &BasePlane, q: &Vector6<f64>) -> f64 {
        let r = EulerTrig::new(&Vector3::new(q[3], q[4], q[5])).rotation();
        let mean = self.platform.iter().sum::<Vector3<f64>>() / 6.0;
        let centre = Vector3::new(q[0], q[1], q[2]) + r * mean;
        plane.normal.dot(&(centre - plane.centre))
    }
}

impl Default for Geometry {
    /// The SPEC §2 geometry, [`Geometry::paper`].
    fn default() -> Self {
        Self::paper()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_angles_follow_spec_formula() {
        let theta = 20f64.to_radians();
        let l = joint_angles(theta);
        assert!((l[0] - (PI / 3.0 - theta / 2.0)).abs() < 1e-15);
        assert!((l[1] - (PI / 3.0 + theta / 2.0)).abs() < 1e-15);
        assert!((l[2] - (5.0 * PI / 3.0 - theta / 2.0)).abs() < 1e-15);
        assert!((l[4] - (3.0 * PI - theta / 2.0)).abs() < 1e-15);
        assert!((l[5] - l[4] - theta).abs() < 1e-15);
    }

    #[test]
    fn paper_anchors_lie_on_their_circles() {
        let g = Geometry::paper();
        for a in g.base_anchors() {
            assert!((a.norm() - 0.20).abs() < 1e-15 && a.z == 0.0);
        }
        for b in g.platform_anchors() {
            assert!((b.norm() - 0.10).abs() < 1e-15 && b.z == 0.0);
        }
        assert_eq!(Geometry::default(), g);
    }

    #[test]
    fn invalid_parameters_name_the_field() {
        let e = Geometry::from_radii(-0.2, 0.1, 0.3, 1.0).unwrap_err();
        assert_eq!(
            e,
            KinematicsError::NonPositiveRadius {
                field: "base_radius",
                value: -0.2
            }
        );
        let e = Geometry::from_radii(0.2, f64::NAN, 0.3, 1.0).unwrap_err();
        assert!(matches!(
            e,
            KinematicsError::NonFiniteParameter {
                field: "platform_radius",
                ..
            }
        ));
        let e = Geometry::from_radii(0.2, 0.1, 0.3, 3.0).unwrap_err();
        assert!(matches!(
            e,
            KinematicsError::SpacingOutOfRange {
                field: "platform_joint_spacing",
                ..
            }
        ));
    }

    #[test]
    fn equal_spacings_are_an_architecture_singularity() {
        let t = 20f64.to_radians();
        assert!(matches!(
            Geometry::from_radii(0.2, 0.1, t, t),
            Err(KinematicsError::ArchitectureSingular { .. })
        ));
    }

    #[test]
    fn similar_hexagon_anchors_are_rejected_numerically() {
        // The same similar-hexagon layout given as explicit anchors: caught by the home-pose check.
        let t = 40f64.to_radians();
        let e = Geometry::from_anchors(ring(0.2, t), ring(0.1, t)).unwrap_err();
        assert!(
            matches!(e, KinematicsError::SingularAnchors { .. }),
            "{e:?}"
        );
        assert!(
            matches!(
                e,
                KinematicsError::SingularAnchors {
                    degenerate: None,
                    ..
                }
            ),
            "{e:?}"
        );
        let mut bad = ring(0.2, t);
        bad[3].y = f64::INFINITY;
        assert_eq!(
            Geometry::from_anchors(bad, ring(0.1, 1.0)).unwrap_err(),
            KinematicsError::NonFiniteAnchor {
                which: "base",
                index: 4
            }
        );
    }

    #[test]
    fn anchors_on_one_line_are_blamed_on_their_set() {
        let good = ring(0.1, 100f64.to_radians());
        // Coincident and collinear (not through the origin) base anchors.
        let point = [Vector3::new(0.01, -0.02, 0.0); 6];
        let line: [Vector3<f64>; 6] =
            std::array::from_fn(|i| Vector3::new(0.2 - 0.08 * i as f64, 0.05, 0.01 * i as f64));
        for base in [point, line] {
            let e = Geometry::from_anchors(base, good).unwrap_err();
            assert!(
                matches!(
                    e,
                    KinematicsError::SingularAnchors {
                        degenerate: Some("base"),
                        ..
                    }
                ),
                "{e:?}"
            );
        }
        let e = Geometry::from_anchors(ring(0.2, 20f64.to_radians()), line).unwrap_err();
        assert!(
            matches!(
                e,
                KinematicsError::SingularAnchors {
                    degenerate: Some("platform"),
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(
            e.to_string().contains("platform anchors lie on one line"),
            "{e}"
        );
        // A planar hexagon is not a line.
        assert!(!collinear(&good));
    }
}
