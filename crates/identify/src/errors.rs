//! Errors of identification and calibration: what is wrong and where (file and line, or the
//! parameters involved).

use thiserror::Error;

/// Bad input data: a file and, where it applies, a line (the data files' reader's error).
pub use stewart_sim::data_file::DataError;

/// Why a dynamic identification failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IdentifyError {
    /// Bad data in a log.
    #[error(transparent)]
    Data(#[from] DataError),
    /// Fewer equations than unknowns.
    #[error(
        "{rows} equations for {parameters} parameters: the logs need more rows (at least {needed} samples)"
    )]
    TooFewRows {
        /// Equations available.
        rows: usize,
        /// Unknowns.
        parameters: usize,
        /// Samples needed.
        needed: usize,
    },
    /// The excitation does not separate some parameters.
    #[error("the data cannot identify {}; {}. Excite the motions these parameters act on (e.g. rotations about every axis) or fix them", names.join(", "), describe(directions))]
    Unidentifiable {
        /// The parameters involved in the unidentifiable directions.
        names: Vec<String>,
        /// Each direction: its singular-value ratio and its leading parameter weights.
        directions: Vec<(f64, Vec<(String, f64)>)>,
    },
    /// A kinematic failure at a logged pose.
    #[error("{file}:{line}: {message}")]
    Pose {
        /// The log.
        file: String,
        /// The line of the pose.
        line: usize,
        /// The failure.
        message: String,
    },
    /// The linear algebra failed (the SVD did not converge).
    #[error("the least-squares solution failed: {0}")]
    Solver(String),
}

fn describe(directions: &[(f64, Vec<(String, f64)>)]) -> String {
    directions
        .iter()
        .map(|(ratio, weights)| {
            let terms: Vec<String> = weights
                .iter()
                .map(|(n, w)| format!("{w:+.3}·{n}"))
                .collect();
            format!(
                "direction {} has singular-value ratio {ratio:.1e}",
                terms.join(" ")
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Why a kinematic calibration failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CalibrationError {
    /// Bad data in the pose file.
    #[error(transparent)]
    Data(#[from] DataError),
    /// Too few poses for the 7 parameters of each leg.
    #[error(
        "{poses} poses: calibration needs at least {needed} (7 parameters per leg, and some redundancy)"
    )]
    TooFewPoses {
        /// Poses given.
        poses: usize,
        /// Poses needed.
        needed: usize,
    },
    /// The poses do not make every parameter observable.
    #[error("leg {leg}: the poses determine only {rank} of its 7 parameters (a, b, δ){hint}")]
    Unobservable {
        /// The leg, 1-based.
        leg: usize,
        /// Numerical rank of its Jacobian.
        rank: usize,
        /// A hint about the cause.
        hint: String,
    },
    /// A leg length is zero at a pose (anchors coincide).
    #[error("leg {leg} has zero length at pose {pose}")]
    Degenerate {
        /// The leg, 1-based.
        leg: usize,
        /// The pose, 1-based.
        pose: usize,
    },
    /// The linear algebra failed.
    #[error("the least-squares step failed: {0}")]
    Solver(String),
}
