//! Inertia tensors a body can have (SPEC §13): symmetric, positive definite, and with
//! principal moments that satisfy the triangle inequality I₁ ≤ I₂ + I₃ for each permutation.
//!
//! The triangle inequality holds because I₁ + I₂ − I₃ = 2∫ρ z'² dV ≥ 0 along the principal
//! axes; a flat plate sits on its boundary (I_z = I_x + I_y), so the check allows a relative
//! 1e-9 beyond it ([`TRIANGLE_TOLERANCE`]).

use nalgebra::{Matrix3, Vector3};
use std::fmt;
use thiserror::Error;

/// Relative tolerance of the triangle inequality: I₁ ≤ (I₂ + I₃)(1 + 1e-9).
pub const TRIANGLE_TOLERANCE: f64 = 1e-9;

/// Largest |I − Iᵀ| accepted as symmetric, relative to the largest |Iᵢⱼ|.
pub const SYMMETRY_TOLERANCE: f64 = 1e-12;

/// Axis names of principal moments given along the platform axes.
const AXES: [&str; 3] = ["x", "y", "z"];

/// An inertia as it was given: principal moments along the platform axes, or a full matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InertiaInput {
    /// diag(I_x, I_y, I_z), kg·m².
    Principal([f64; 3]),
    /// A 3×3 matrix, rows, kg·m².
    Matrix([[f64; 3]; 3]),
}

impl fmt::Display for InertiaInput {
    /// `[a, b, c]` or `[[a, b, c], [d, e, f], [g, h, i]]`, each value as given.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Principal(m) => write!(f, "{}", list(m)),
            Self::Matrix(rows) => {
                let rows: Vec<String> = rows.iter().map(list).collect();
                write!(f, "[{}]", rows.join(", "))
            }
        }
    }
}

/// `[a, b, c]` with each value as given (shortest round-trip).
fn list(values: &[f64; 3]) -> String {
    format!("[{}, {}, {}]", values[0], values[1], values[2])
}

/// A computed value rounded to 12 significant digits, so that a sum or an eigenvalue prints
/// without float noise (0.0054, not 0.005399999999999999) while a violation of the relative
/// 1e-9 tolerance still shows.
pub(crate) fn tidy(x: f64) -> f64 {
    if x.is_finite() {
        format!("{x:.11e}").parse().unwrap_or(x)
    } else {
        x
    }
}

/// An inertia that is not one of a rigid body.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum InertiaError {
    /// An element is NaN or infinite.
    #[error("inertia {input} must be finite, but element {} is {value}", element(*input, *row, *col))]
    NonFinite {
        /// The inertia given.
        input: InertiaInput,
        /// Row, 0-based.
        row: usize,
        /// Column, 0-based.
        col: usize,
        /// The value.
        value: f64,
    },
    /// The matrix is not symmetric.
    #[error("inertia {input} is not symmetric: max |I - Iᵀ| = {}", tidy(*asymmetry))]
    Asymmetric {
        /// The inertia given.
        input: InertiaInput,
        /// The largest |Iᵢⱼ − Iⱼᵢ|, kg·m².
        asymmetry: f64,
    },
    /// A principal moment is not > 0.
    #[error("inertia {input} is not positive definite: {}", smallest(*input, moments))]
    NotPositiveDefinite {
        /// The inertia given.
        input: InertiaInput,
        /// The principal moments (along x, y, z for principal input, else ascending eigenvalues), kg·m².
        moments: [f64; 3],
    },
    /// The principal moments violate the triangle inequality.
    #[error("inertia {input} is not a body: {}", triangle(*input, moments, *axis))]
    NotABody {
        /// The inertia given.
        input: InertiaInput,
        /// The principal moments (along x, y, z for principal input, else ascending eigenvalues), kg·m².
        moments: [f64; 3],
        /// Index into `moments` of the moment larger than the sum of the other two.
        axis: usize,
    },
}

impl InertiaError {
    /// The config key the error is about, relative to its table: `inertia`, or
    /// `inertia[i]` / `inertia[r][c]` for a non-finite element.
    pub fn key(&self) -> String {
        match self {
            Self::NonFinite {
                input: InertiaInput::Principal(_),
                row,
                ..
            } => format!("inertia[{row}]"),
            Self::NonFinite { row, col, .. } => format!("inertia[{row}][{col}]"),
            _ => "inertia".into(),
        }
    }

    /// The inertia as it was given.
    pub fn input(&self) -> InertiaInput {
        match self {
            Self::NonFinite { input, .. }
            | Self::Asymmetric { input, .. }
            | Self::NotPositiveDefinite { input, .. }
            | Self::NotABody { input, .. } => *input,
        }
    }
}

fn element(input: InertiaInput, row: usize, col: usize) -> String {
    match input {
        InertiaInput::Principal(_) => format!("I_{}", AXES[row]),
        InertiaInput::Matrix(_) => format!("[{row}][{col}]"),
    }
}

fn moment_name(input: InertiaInput, axis: usize) -> String {
    match input {
        InertiaInput::Principal(_) => format!("I_{}", AXES[axis]),
        InertiaInput::Matrix(_) => format!("I_{}", axis + 1),
    }
}

/// A principal moment as shown: as given for principal input, tidied for an eigenvalue.
fn shown(input: InertiaInput, moment: f64) -> f64 {
    match input {
        InertiaInput::Principal(_) => moment,
        InertiaInput::Matrix(_) => tidy(moment),
    }
}

fn smallest(input: InertiaInput, moments: &[f64; 3]) -> String {
    let axis = (0..3)
        .min_by(|&a, &b| moments[a].total_cmp(&moments[b]))
        .unwrap_or(0);
    let name = moment_name(input, axis);
    let value = shown(input, moments[axis]);
    match input {
        InertiaInput::Principal(_) => format!("{name} = {value} <= 0"),
        InertiaInput::Matrix(_) => format!(
            "its principal moments [{}, {}, {}] have {name} = {value} <= 0",
            tidy(moments[0]),
            tidy(moments[1]),
            tidy(moments[2])
        ),
    }
}

fn triangle(input: InertiaInput, moments: &[f64; 3], axis: usize) -> String {
    let (i, j) = others(axis);
    let claim = format!(
        "{} = {} > {} + {} = {}",
        moment_name(input, axis),
        shown(input, moments[axis]),
        moment_name(input, i),
        moment_name(input, j),
        tidy(moments[i] + moments[j])
    );
    match input {
        InertiaInput::Principal(_) => claim,
        InertiaInput::Matrix(_) => format!(
            "its principal moments [{}, {}, {}] have {claim}",
            tidy(moments[0]),
            tidy(moments[1]),
            tidy(moments[2])
        ),
    }
}

/// The two axes other than `axis`, in order.
fn others(axis: usize) -> (usize, usize) {
    match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    }
}

/// The axis whose moment exceeds the sum of the other two by more than the tolerance, if any
/// (the most violating one).
fn triangle_violation(moments: &[f64; 3]) -> Option<usize> {
    (0..3)
        .filter(|&k| {
            let (i, j) = others(k);
            let sum = moments[i] + moments[j];
            moments[k] - sum > TRIANGLE_TOLERANCE * sum
        })
        .max_by(|&a, &b| moments[a].total_cmp(&moments[b]))
}

/// Checks principal moments diag(I_x, I_y, I_z): finite, > 0, and each at most the sum of the
/// other two within [`TRIANGLE_TOLERANCE`].
pub fn check_principal_inertia(moments: &Vector3<f64>) -> Result<(), InertiaError> {
    let m = [moments.x, moments.y, moments.z];
    let input = InertiaInput::Principal(m);
    if let Some(row) = (0..3).find(|&k| !m[k].is_finite()) {
        return Err(InertiaError::NonFinite {
            input,
            row,
            col: row,
            value: m[row],
        });
    }
    if m.iter().any(|&v| v <= 0.0) {
        return Err(InertiaError::NotPositiveDefinite { input, moments: m });
    }
    match triangle_violation(&m) {
        Some(axis) => Err(InertiaError::NotABody {
            input,
            moments: m,
            axis,
        }),
        None => Ok(()),
    }
}

/// Checks a full inertia matrix: finite, symmetric within [`SYMMETRY_TOLERANCE`], positive
/// definite, and with principal moments (its eigenvalues) that satisfy the triangle
/// inequality within [`TRIANGLE_TOLERANCE`]. Returns the matrix symmetrised exactly,
/// (I + Iᵀ)/2, and its principal moments in ascending order (the diagonal, sorted, when the
/// matrix is diagonal).
pub fn check_inertia(inertia: &Matrix3<f64>) -> Result<(Matrix3<f64>, [f64; 3]), InertiaError> {
    let rows: [[f64; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|c| inertia[(r, c)]));
    let input = InertiaInput::Matrix(rows);
    if let Some(k) = (0..9).find(|&k| !rows[k / 3][k % 3].is_finite()) {
        let (row, col) = (k / 3, k % 3);
        return Err(InertiaError::NonFinite {
            input,
            row,
            col,
            value: rows[row][col],
        });
    }
    let asymmetry = (inertia - inertia.transpose()).amax();
    if asymmetry > SYMMETRY_TOLERANCE * inertia.amax() {
        return Err(InertiaError::Asymmetric { input, asymmetry });
    }
    let sym = (inertia + inertia.transpose()) * 0.5;
    let diagonal = (0..3).all(|r| (0..3).all(|c| r == c || sym[(r, c)] == 0.0));
    let mut moments = if diagonal {
        [sym[(0, 0)], sym[(1, 1)], sym[(2, 2)]]
    } else {
        let e = sym.symmetric_eigenvalues();
        [e[0], e[1], e[2]]
    };
    moments.sort_by(f64::total_cmp);
    if moments[0].is_nan() || moments[0] <= 0.0 || sym.cholesky().is_none() {
        return Err(InertiaError::NotPositiveDefinite { input, moments });
    }
    match triangle_violation(&moments) {
        Some(axis) => Err(InertiaError::NotABody {
            input,
            moments,
            axis,
        }),
        None => Ok((sym, moments)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_plate_is_on_the_boundary_and_passes() {
        assert!(check_principal_inertia(&Vector3::new(0.0025, 0.0025, 0.005)).is_ok());
        let (_, m) = check_inertia(&Matrix3::from_diagonal(&Vector3::new(
            0.0025, 0.0025, 0.005,
        )))
        .unwrap();
        assert_eq!(m, [0.0025, 0.0025, 0.005]);
    }

    #[test]
    fn a_moment_beyond_the_sum_is_named_with_its_values() {
        let e = check_principal_inertia(&Vector3::new(0.0025, 0.0025, 0.0058)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "inertia [0.0025, 0.0025, 0.0058] is not a body: I_z = 0.0058 > I_x + I_y = 0.005"
        );
        assert_eq!(e.key(), "inertia");
        let e = check_principal_inertia(&Vector3::new(0.0029, 0.0025, 0.0061)).unwrap_err();
        // 0.0029 + 0.0025 is 0.0054000000000000003 in binary; the message shows 0.0054.
        assert_eq!(
            e.to_string(),
            "inertia [0.0029, 0.0025, 0.0061] is not a body: I_z = 0.0061 > I_x + I_y = 0.0054"
        );
        let e = check_principal_inertia(&Vector3::new(0.01, 0.003, 0.004)).unwrap_err();
        assert!(matches!(e, InertiaError::NotABody { axis: 0, .. }), "{e:?}");
        assert!(
            e.to_string().ends_with("I_x = 0.01 > I_y + I_z = 0.007"),
            "{e}"
        );
    }

    #[test]
    fn the_tolerance_is_relative_1e_9() {
        let inside = Vector3::new(1.0, 1.0, 2.0 * (1.0 + 0.9e-9));
        assert!(check_principal_inertia(&inside).is_ok());
        let outside = Vector3::new(1.0, 1.0, 2.0 * (1.0 + 1.1e-9));
        let e = check_principal_inertia(&outside).unwrap_err();
        // Twelve significant digits show the violation.
        assert!(
            e.to_string().contains("I_z = 2.0000000022 > I_x + I_y = 2"),
            "{e}"
        );
    }

    #[test]
    fn full_matrices_report_their_principal_moments() {
        let e =
            check_inertia(&Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "inertia [[1, 2, 0], [2, 1, 0], [0, 0, 1]] is not positive definite: its principal moments [-1, 1, 3] have I_1 = -1 <= 0"
        );
        // Eigenvalues 1, 1, 3: positive definite but not a body.
        let e =
            check_inertia(&Matrix3::new(2.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 1.0)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "inertia [[2, 1, 0], [1, 2, 0], [0, 0, 1]] is not a body: its principal moments [1, 1, 3] have I_3 = 3 > I_1 + I_2 = 2"
        );
        let e =
            check_inertia(&Matrix3::new(1.0, 0.1, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "inertia [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]] is not symmetric: max |I - Iᵀ| = 0.1"
        );
        let mut m = Matrix3::identity();
        m[(2, 1)] = f64::NAN;
        let e = check_inertia(&m).unwrap_err();
        assert_eq!(e.key(), "inertia[2][1]");
        let e = check_principal_inertia(&Vector3::new(1.0, f64::INFINITY, 1.0)).unwrap_err();
        assert_eq!(e.key(), "inertia[1]");
        assert_eq!(
            e.to_string(),
            "inertia [1, inf, 1] must be finite, but element I_y is inf"
        );
        let e = check_principal_inertia(&Vector3::new(0.0025, 0.0, 0.005)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "inertia [0.0025, 0, 0.005] is not positive definite: I_y = 0 <= 0"
        );
    }
}
