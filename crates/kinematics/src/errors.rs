//! Typed errors of the kinematics crate.

use thiserror::Error;

use crate::fmt::num;

/// Everything that can go wrong building a geometry or solving its kinematics.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum KinematicsError {
    /// A geometry parameter is NaN or infinite.
    #[error("geometry field `{field}` must be finite, got {value}")]
    NonFiniteParameter {
        /// Name of the offending field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A radius is zero or negative.
    #[error("geometry field `{field}` must be positive, got {value}")]
    NonPositiveRadius {
        /// Name of the offending field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A joint spacing lies outside [0, 2π/3] rad.
    #[error("geometry field `{field}` must lie in [0, 2π/3] rad, got {value} rad")]
    SpacingOutOfRange {
        /// Name of the offending field.
        field: &'static str,
        /// The value given, rad.
        value: f64,
    },
    /// θA = θB: base and platform are similar hexagons, singular in every pose.
    #[error(
        "architecture singularity: base_joint_spacing ({base_spacing} rad) equals platform_joint_spacing ({platform_spacing} rad)"
    )]
    ArchitectureSingular {
        /// θA, rad.
        base_spacing: f64,
        /// θB, rad.
        platform_spacing: f64,
    },
    /// Explicit anchors whose Jacobian is singular (condition number above the limit) at the home pose.
    #[error("{}", singular_anchors_message(*condition, *degenerate))]
    SingularAnchors {
        /// 2-norm condition number of J at the home pose.
        condition: f64,
        /// `"base"` or `"platform"` if that set alone makes the architecture singular (its
        /// anchors lie on one line, which every leg then meets); `None` if it takes both sets.
        degenerate: Option<&'static str>,
    },
    /// An anchor coordinate is NaN or infinite.
    #[error("{which} anchor {index} has a non-finite coordinate")]
    NonFiniteAnchor {
        /// "base" or "platform".
        which: &'static str,
        /// Anchor index, 1-based.
        index: usize,
    },
    /// A pose or velocity component is NaN or infinite.
    #[error("{what} component {index} is not finite ({value})")]
    NonFinite {
        /// What held the value ("pose", "leg lengths", "guess", ...).
        what: &'static str,
        /// Component index, 0-based.
        index: usize,
        /// The value given.
        value: f64,
    },
    /// A leg has (numerically) zero length, so its direction is undefined.
    #[error("leg {leg} has zero length ({} m) at this pose", num(*length))]
    ZeroLengthLeg {
        /// Leg number, 1-based.
        leg: usize,
        /// Its length, m.
        length: f64,
    },
    /// A requested leg length is not positive.
    #[error("leg {leg} length must be positive, got {length} m")]
    NonPositiveLength {
        /// Leg number, 1-based.
        leg: usize,
        /// The length given, m.
        length: f64,
    },
    /// A leg length lies outside the stroke window.
    #[error("leg {leg} length {} m is outside the stroke window [{min}, {max}] m", num(*length))]
    LegOutOfRange {
        /// Leg number, 1-based.
        leg: usize,
        /// Its length, m.
        length: f64,
        /// Window minimum, m.
        min: f64,
        /// Window maximum, m.
        max: f64,
    },
    /// An invalid stroke window.
    #[error("stroke window must satisfy 0 < min < max (finite), got [{min}, {max}]")]
    InvalidStrokeWindow {
        /// Minimum, m.
        min: f64,
        /// Maximum, m.
        max: f64,
    },
    /// cos θ = 0: the Euler-rate map E is singular (gimbal lock).
    #[error(
        "Euler-angle singularity: cos(theta) = {} at theta = {} rad",
        num(*cos_theta),
        num(*theta)
    )]
    EulerSingular {
        /// The pitch angle θ, rad.
        theta: f64,
        /// cos θ.
        cos_theta: f64,
    },
    /// The Jacobian is singular at an iterate of forward kinematics.
    #[error("singular Jacobian during forward kinematics at iteration {iteration}")]
    SingularJacobian {
        /// Iteration at which the linear solve failed.
        iteration: usize,
    },
    /// Newton–Raphson did not reach the tolerance.
    #[error(
        "forward kinematics did not converge: residual {} m after {iterations} iterations", num(*residual)
    )]
    NotConverged {
        /// Max-norm leg-length residual at the last iterate, m.
        residual: f64,
        /// Iterations performed.
        iterations: usize,
    },
    /// Newton–Raphson did not converge and the least-squares solution leaves a residual above
    /// the one accepted.
    #[error(
        "forward kinematics stalled: least-squares residual {} m after {iterations} iterations, above the accepted {accept:e} m", num(*residual)
    )]
    Stalled {
        /// Max-norm leg-length residual of the least-squares solution, m.
        residual: f64,
        /// The residual that would have been accepted, m.
        accept: f64,
        /// Newton and least-squares iterations performed.
        iterations: usize,
    },
    /// Invalid forward-kinematics options.
    #[error("forward kinematics option `{field}` is invalid ({value})")]
    InvalidFkOption {
        /// Name of the option.
        field: &'static str,
        /// The value given.
        value: f64,
    },
}

impl KinematicsError {
    /// The geometry parameter the error is about (the name of the constructor's argument,
    /// e.g. `base_radius`, `platform_joint_spacing`), if it is about one.
    pub fn field(&self) -> Option<&'static str> {
        match self {
            Self::NonFiniteParameter { field, .. }
            | Self::NonPositiveRadius { field, .. }
            | Self::SpacingOutOfRange { field, .. } => Some(field),
            Self::ArchitectureSingular { .. } => Some("platform_joint_spacing"),
            _ => None,
        }
    }
}

/// The message of [`KinematicsError::SingularAnchors`].
fn singular_anchors_message(condition: f64, degenerate: Option<&str>) -> String {
    match degenerate {
        Some(which) => format!(
            "architecture singularity: the {which} anchors lie on one line, so every leg meets it; the Jacobian has condition number {condition:e} at the home pose"
        ),
        None => format!(
            "architecture singularity: the anchors give a Jacobian with condition number {condition:e} at the home pose"
        ),
    }
}
