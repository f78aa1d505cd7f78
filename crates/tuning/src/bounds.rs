//! Validation of integer box bounds and start points, shared by every optimiser.

use crate::errors::TuningError;

/// Checks that `lower` and `upper` describe a non-empty box `lower ≤ x ≤ upper`.
pub(crate) fn validate_bounds(lower: &[i64], upper: &[i64]) -> Result<(), TuningError> {
    if lower.len() != upper.len() {
        return Err(TuningError::BoundsLengthMismatch {
            lower: lower.len(),
            upper: upper.len(),
        });
    }
    if lower.is_empty() {
        return Err(TuningError::EmptyBounds);
    }
    for (index, (&lo, &up)) in lower.iter().zip(upper).enumerate() {
        if lo > up {
            return Err(TuningError::LowerAboveUpper {
                index,
                lower: lo,
                upper: up,
            });
        }
    }
    Ok(())
}

/// Checks that `x0` has the bounds' dimension and lies inside the box.
pub(crate) fn validate_start(lower: &[i64], upper: &[i64], x0: &[i64]) -> Result<(), TuningError> {
    if x0.len() != lower.len() {
        return Err(TuningError::StartLengthMismatch {
            expected: lower.len(),
            got: x0.len(),
        });
    }
    for (index, ((&value, &lo), &up)) in x0.iter().zip(lower).zip(upper).enumerate() {
        if value < lo || value > up {
            return Err(TuningError::StartOutsideBounds {
                index,
                value,
                lower: lo,
                upper: up,
            });
        }
    }
    Ok(())
}

/// Rejects a zero count option.
pub(crate) fn require_positive(option: &'static str, value: usize) -> Result<(), TuningError> {
    if value == 0 {
        Err(TuningError::ZeroCount { option })
    } else {
        Ok(())
    }
}
