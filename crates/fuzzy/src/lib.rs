//! Mamdani and Sugeno fuzzy inference with MATLAB semantics and `.fis` file I/O.
//!
//! The crate knows nothing of robots. A system is described by a plain [`FisDefinition`]
//! (or read from a MATLAB `.fis` file) and validated into a [`Fis`], which precomputes an
//! evaluation plan: output MFs sampled at the defuzzification points, and — when the inputs
//! are triangle partitions and the rules plain AND rules — a grid of rule cells so that only
//! the ≤ 2ⁿ cells of active input sets are visited. Results equal MATLAB's `evalfis` (101-point
//! discrete centroid by default) to rounding.
//!
//! # Semantics (MATLAB `evalfis`; choices where MATLAB is silent are marked *decision*)
//!
//! - Inputs are clamped to their ranges; a NaN or infinite input is an error, never a NaN out.
//! - Rules: antecedent index 0 = don't care (the identity of the connective: 1 under AND,
//!   0 under OR), negative = NOT (1 − μ); negative consequents use 1 − μ (Mamdani only);
//!   the weight multiplies the firing strength.
//! - Mamdani: implication min/prod, aggregation max/sum/probor over `points` samples of the
//!   output range (MATLAB's 101 by default), then `centroid` Σμx/Σμ, `bisector`, `mom`, and
//!   MATLAB's `som`/`lom` (the maximiser of smallest/largest *absolute* value).
//! - Sugeno: `constant`/`linear` outputs (linear uses the clamped inputs), `wtaver`, `wtsum`.
//! - Nothing fires (Σμ = 0, or Σw = 0 for Sugeno): the output is the midpoint of its range,
//!   for every defuzzification method (*decision* for the non-centroid methods).
//! - `centroid_exact` ([`Defuzz::CentroidExact`]) integrates ∫xμ/∫μ over the output range for
//!   trimf/trapmf outputs with max or sum aggregation; it differs from the 101-point value by
//!   the sampling error bounded in `tests/properties.rs`.
//! - Sizes and magnitudes are bounded by [`limits`] (counts, sample points, |values| ≤ 1e12,
//!   a 64 MiB `.fis` file), checked before anything is allocated; an inference that still
//!   yields a NaN or infinite output is an error ([`FuzzyError::NonFiniteOutput`]).
//! - `.fis` files: a point count other than 101 is written as `DefuzzPoints=N` and the exact
//!   centroid as `DefuzzMethod='centroid_exact'` (*decision*: extensions MATLAB does not read);
//!   unknown keys and sections are errors that name the line.
//!
//! ```
//! use stewart_fuzzy::{paper, Defuzz, FuzzyInferenceSystem};
//! let gamma = paper::gamma_system(paper::GAMMA_RANGE, &paper::GAMMA_TABLE).unwrap();
//! let mut scratch = gamma.new_scratch();
//! let mut out = [0.0];
//! gamma.evaluate_into(&[0.2, -0.4], &mut out, &mut scratch).unwrap();
//! assert!(out[0] > 10.0 && out[0] < 90.0);
//! let exact = gamma.clone().with_defuzz(Defuzz::CentroidExact).unwrap();
//! assert!((exact.evaluate(&[0.2, -0.4]).unwrap()[0] - out[0]).abs() < 1.0);
//! ```

pub mod coverage;
pub mod errors;
mod exact_centroid;
mod fis_file;
mod inference;
pub mod limits;
pub mod membership;
pub mod operators;
pub mod paper;
mod scratch;
#[cfg(feature = "proptest-support")]
pub mod strategies;
mod system;

pub use errors::{FisFileError, FuzzyError};
pub use inference::FuzzyInferenceSystem;
pub use membership::MembershipFunction;
pub use operators::{AggMethod, AndMethod, Defuzz, FisKind, ImpMethod, MATLAB_POINTS, OrMethod};
pub use scratch::FisScratch;
pub use system::{Connection, Fis, FisDefinition, NamedMf, Rule, Variable};
