//! Typed errors of the dynamics crate.

use stewart_kinematics::KinematicsError;
use thiserror::Error;

/// Everything that can go wrong building or evaluating a plant, a disturbance or an integrator.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DynamicsError {
    /// A kinematic failure (zero-length leg, gimbal lock, bad geometry).
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The mass is not a finite positive number.
    #[error("mass must be finite and > 0, got {mass}")]
    InvalidMass {
        /// The value given, kg.
        mass: f64,
    },
    /// A principal moment of inertia is not finite and > 0 (the diagonal tensor is not positive definite).
    #[error(
        "inertia[{axis}] must be finite and > 0 (principal moments of a positive-definite tensor), got {value}"
    )]
    NonPositiveDefiniteInertia {
        /// Principal axis, 0-based (x, y, z of the platform frame).
        axis: usize,
        /// The value given, kg·m².
        value: f64,
    },
    /// A component of the centre-of-mass offset is not finite.
    #[error("com_offset[{axis}] must be finite, got {value}")]
    NonFiniteComOffset {
        /// Axis, 0-based (x, y, z of the platform frame).
        axis: usize,
        /// The value given, m.
        value: f64,
    },
    /// An element of a full inertia matrix is not finite.
    #[error("inertia[{row}][{col}] must be finite, got {value}")]
    NonFiniteInertia {
        /// Row, 0-based.
        row: usize,
        /// Column, 0-based.
        col: usize,
        /// The value given, kg·m².
        value: f64,
    },
    /// A full inertia matrix is not symmetric.
    #[error("inertia must be a symmetric matrix, but max |I - Iᵀ| = {asymmetry}")]
    AsymmetricInertia {
        /// The largest |Iᵢⱼ − Iⱼᵢ|, kg·m².
        asymmetry: f64,
    },
    /// A full inertia matrix is not positive definite.
    #[error(
        "inertia must be positive definite, but its smallest eigenvalue is {smallest_eigenvalue}"
    )]
    InertiaNotPositiveDefinite {
        /// The smallest eigenvalue, kg·m².
        smallest_eigenvalue: f64,
    },
    /// Gravity is not finite.
    #[error("gravity must be finite, got {gravity}")]
    InvalidGravity {
        /// The value given, m/s².
        gravity: f64,
    },
    /// The actuator limit is NaN or not positive (+∞ means no saturation).
    #[error("force_limit must be > 0 (may be infinite), got {force_limit}")]
    InvalidForceLimit {
        /// The value given, N.
        force_limit: f64,
    },
    /// A buffer has the wrong length.
    #[error("{what} has length {actual}, expected {expected}")]
    DimensionMismatch {
        /// Which buffer ("state", "input", "derivative output", ...).
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Length given.
        actual: usize,
    },
    /// A state component is NaN or infinite.
    #[error("state component {index} is not finite ({value})")]
    NonFiniteState {
        /// Index in the state vector.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A commanded input is NaN or infinite.
    #[error("input component {index} is not finite ({value})")]
    NonFiniteInput {
        /// Index in the input vector.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The time is NaN or infinite.
    #[error("time must be finite, got {t}")]
    NonFiniteTime {
        /// The value.
        t: f64,
    },
    /// The computed derivative overflowed.
    #[error("derivative component {index} is not finite ({value}) at t = {t}")]
    NonFiniteDerivative {
        /// Index in the derivative.
        index: usize,
        /// The value.
        value: f64,
        /// Time, s.
        t: f64,
    },
    /// The integration step is not finite and > 0.
    #[error("integration step dt must be finite and > 0, got {dt}")]
    InvalidStep {
        /// The value given, s.
        dt: f64,
    },
    /// Zero RK4 substeps.
    #[error("integrator substeps must be at least 1, got {substeps}")]
    InvalidSubsteps {
        /// The value given.
        substeps: usize,
    },
    /// A leg is outside its stroke window with a failing end stop (SPEC §13 `stop = "fail"`).
    #[error("end stop: leg {leg} at {} m, t = {} s", rounded(*length, 1e9), rounded(*t, 1e9))]
    EndStop {
        /// Leg number, 1-based.
        leg: usize,
        /// Its stroke length (with the leg offset), m.
        length: f64,
        /// The limit it passed (min or max), m.
        limit: f64,
        /// Time, s.
        t: f64,
    },
    /// A disturbance term has an invalid field.
    #[error("disturbance[{index}].{field} is invalid ({value}): {reason}")]
    InvalidDisturbance {
        /// Index of the term in its schedule.
        index: usize,
        /// Field name as in the config (`start`, `end`, `amplitude`, `period`, `duty`).
        field: &'static str,
        /// The value given.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
}

/// x rounded to a multiple of 1/scale, so that 2.3100000000000005 s prints as 2.31.
fn rounded(x: f64, scale: f64) -> f64 {
    let r = (x * scale).round() / scale;
    if r.is_finite() { r } else { x }
}

impl DynamicsError {
    /// The rigid-body or geometry parameter the error is about (`mass`, `inertia[1]`,
    /// `inertia`, `com_offset[2]`, `gravity`, `force_limit`, or a geometry field), if it is about one.
    pub fn field(&self) -> Option<String> {
        match self {
            Self::InvalidMass { .. } => Some("mass".into()),
            Self::NonPositiveDefiniteInertia { axis, .. } => Some(format!("inertia[{axis}]")),
            Self::InvalidGravity { .. } => Some("gravity".into()),
            Self::NonFiniteComOffset { axis, .. } => Some(format!("com_offset[{axis}]")),
            Self::NonFiniteInertia { row, col, .. } => Some(format!("inertia[{row}][{col}]")),
            Self::AsymmetricInertia { .. } | Self::InertiaNotPositiveDefinite { .. } => {
                Some("inertia".into())
            }
            Self::InvalidForceLimit { .. } => Some("force_limit".into()),
            Self::Kinematics(k) => k.field().map(String::from),
            _ => None,
        }
    }
}
