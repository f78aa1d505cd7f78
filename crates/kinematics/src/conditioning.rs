//! Jacobian conditioning and the leg-stroke window.

use crate::errors::KinematicsError;
use nalgebra::{Matrix6, Vector6};

/// The 2-norm condition number σ_max/σ_min of a Jacobian; ∞ if singular or not finite.
pub fn condition_number(j: &Matrix6<f64>) -> f64 {
    if !j.iter().all(|c| c.is_finite()) {
        return f64::INFINITY;
    }
    let sv = j.singular_values();
    let (max, min) = (sv.max(), sv.min());
    if min > 0.0 && max.is_finite() {
        max / min
    } else {
        f64::INFINITY
    }
}

/// The admissible range of leg lengths [min, max], m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrokeWindow {
    /// Shortest admissible leg, m.
    pub min: f64,
    /// Longest admissible leg, m.
    pub max: f64,
}

impl StrokeWindow {
    /// This project's default stroke for the SPEC §2 platform: [0.15, 0.45] m [decision]
    /// (the paper's reference trajectory needs 0.188–0.404 m).
    pub const PAPER: StrokeWindow = StrokeWindow {
        min: 0.15,
        max: 0.45,
    };

    /// A validated window with 0 < min < max.
    pub fn new(min: f64, max: f64) -> Result<Self, KinematicsError> {
        if min.is_finite() && max.is_finite() && 0.0 < min && min < max {
            Ok(Self { min, max })
        } else {
            Err(KinematicsError::InvalidStrokeWindow { min, max })
        }
    }

    /// Whether one length lies inside the window (bounds included).
    pub fn contains(&self, length: f64) -> bool {
        self.min <= length && length <= self.max
    }

    /// Per-leg flags: true where the leg is inside the window.
    pub fn within(&self, lengths: &Vector6<f64>) -> [bool; 6] {
        std::array::from_fn(|i| self.contains(lengths[i]))
    }

    /// Ok if all six legs are inside the window, else the first leg outside it.
    pub fn check(&self, lengths: &Vector6<f64>) -> Result<(), KinematicsError> {
        match (0..6).find(|&i| !self.contains(lengths[i])) {
            Some(i) => Err(KinematicsError::LegOutOfRange {
                leg: i + 1,
                length: lengths[i],
                min: self.min,
                max: self.max,
            }),
            None => Ok(()),
        }
    }
}

impl Default for StrokeWindow {
    /// [`StrokeWindow::PAPER`].
    fn default() -> Self {
        Self::PAPER
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn condition_number_of_a_diagonal_matrix() {
        let j = Matrix6::from_diagonal(&Vector6::new(1.0, -2.0, 3.0, 4.0, 0.5, 8.0));
        assert!((condition_number(&j) - 16.0).abs() < 1e-12);
        assert_eq!(condition_number(&Matrix6::zeros()), f64::INFINITY);
        let mut nan = Matrix6::identity();
        nan[(1, 2)] = f64::NAN;
        assert_eq!(condition_number(&nan), f64::INFINITY);
    }

    #[test]
    fn stroke_check_reports_the_first_leg_outside() {
        let w = StrokeWindow::new(0.2, 0.4).unwrap();
        let l = Vector6::new(0.3, 0.3, 0.41, 0.1, 0.3, 0.3);
        assert_eq!(w.within(&l), [true, true, false, false, true, true]);
        assert_eq!(
            w.check(&l).unwrap_err(),
            KinematicsError::LegOutOfRange {
                leg: 3,
                length: 0.41,
                min: 0.2,
                max: 0.4
            }
        );
        assert!(w.check(&Vector6::repeat(0.3)).is_ok());
        assert!(StrokeWindow::new(0.4, 0.2).is_err());
        assert!(StrokeWindow::new(f64::NAN, 0.2).is_err());
    }
}
