//! Errors of the controllers and schedulers.

use stewart_dynamics::DynamicsError;
use stewart_fuzzy::FuzzyError;
use stewart_kinematics::KinematicsError;

/// Why a controller could not produce a command, or could not be built.
#[derive(Debug, thiserror::Error)]
pub enum SmcError {
    /// Ĵᵀ is singular or too ill-conditioned to invert at this pose.
    #[error("the Jacobian is singular at this pose (pivot ratio {pivot_ratio:e} < {threshold:e})")]
    SingularJacobian {
        /// Smallest over largest |pivot| of the LU factorisation.
        pivot_ratio: f64,
        /// The configured threshold.
        threshold: f64,
    },
    /// A state, reference or gain is NaN or infinite.
    #[error("non-finite {what} given to the controller")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
    },
    /// A parameter is outside its valid range.
    #[error("{name}: {reason}")]
    InvalidParameter {
        /// Parameter name as in the config.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A fuzzy system does not have the shape the scheduler needs.
    #[error(
        "{name}: the fuzzy system has {inputs} inputs and {outputs} outputs; a gain system needs 2 inputs (e, e_dot) and 1 output"
    )]
    FisShape {
        /// Which system (`alpha_fis` or `gamma_fis`).
        name: &'static str,
        /// Inputs it has.
        inputs: usize,
        /// Outputs it has.
        outputs: usize,
    },
    /// A scheduled gain came out non-positive, which would break the stability argument.
    #[error("scheduled {which} in channel {channel} is {value}, not strictly positive")]
    NonPositiveGain {
        /// `alpha` or `gamma`.
        which: &'static str,
        /// Channel index 0..6.
        channel: usize,
        /// The value.
        value: f64,
    },
    /// Kinematics failed (e.g. a leg of zero length).
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The nominal model could not be evaluated.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// A fuzzy system could not be evaluated.
    #[error(transparent)]
    Fuzzy(#[from] FuzzyError),
}
