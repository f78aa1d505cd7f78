//! The quadratic tracking cost minimised by the tuning (the paper's
//! Σ eᵀW_e e + ėᵀW_ė ė + uᵀW_u u), in normalised form, as an allocation-free accumulator.

use crate::errors::TuningError;

/// Weights of the three terms of the tuning cost.
///
/// Defaults: `w_e = 1` (tracking error), `w_edot = 0.1` (error rate), `w_u = 0.01`
/// (actuator effort). Every term is normalised (see [`QuadraticCost`]), so the defaults say
/// that a full-scale error costs 10 times a full-scale error rate and 100 times full force.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CostWeights {
    /// Weight of the normalised tracking error ‖e⊘e_scale‖².
    pub w_e: f64,
    /// Weight of the normalised error rate ‖ė⊘ė_scale‖².
    pub w_edot: f64,
    /// Weight of the normalised effort ‖τ/τ_max‖².
    pub w_u: f64,
}

impl Default for CostWeights {
    fn default() -> Self {
        Self {
            w_e: 1.0,
            w_edot: 0.1,
            w_u: 0.01,
        }
    }
}

impl CostWeights {
    /// Checks that every weight is finite and non-negative.
    pub fn validate(&self) -> Result<(), TuningError> {
        for (name, value) in [
            ("w_e", self.w_e),
            ("w_edot", self.w_edot),
            ("w_u", self.w_u),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(TuningError::InvalidWeight { name, value });
            }
        }
        Ok(())
    }
}

/// Running sum J = Σ_k dt·(w_e‖e_k⊘e_scale‖² + w_ė‖ė_k⊘ė_scale‖² + w_u‖τ_k⊘τ_max‖²) over
/// the control steps of one or more runs (the tuning cost, a rectangle-rule integral).
///
/// `N` is the number of error channels and `M` the number of actuators (6 and 6 for a
/// hexapod); `⊘` is element-wise division. The scales are inverted once in [`Self::new`], so
/// [`Self::accumulate`] does only multiplications and never allocates. A NaN or infinite
/// input makes the total non-finite, which the optimisers treat as +∞.
#[derive(Debug, Clone, PartialEq)]
pub struct QuadraticCost<const N: usize = 6, const M: usize = 6> {
    weights: CostWeights,
    inv_e_scale: [f64; N],
    inv_edot_scale: [f64; N],
    inv_tau_max: [f64; M],
    total: f64,
    steps: usize,
}

impl<const N: usize, const M: usize> QuadraticCost<N, M> {
    /// A zero accumulator; the scales and the per-actuator limits `tau_max` must be finite
    /// and positive.
    pub fn new(
        weights: CostWeights,
        e_scale: [f64; N],
        edot_scale: [f64; N],
        tau_max: [f64; M],
    ) -> Result<Self, TuningError> {
        weights.validate()?;
        Ok(Self {
            weights,
            inv_e_scale: invert("e_scale", e_scale)?,
            inv_edot_scale: invert("edot_scale", edot_scale)?,
            inv_tau_max: invert("tau_max", tau_max)?,
            total: 0.0,
            steps: 0,
        })
    }

    /// The integrand w_e‖e⊘e_scale‖² + w_ė‖ė⊘ė_scale‖² + w_u‖τ⊘τ_max‖² of one step.
    #[inline]
    pub fn integrand(&self, e: &[f64; N], edot: &[f64; N], tau: &[f64; M]) -> f64 {
        let mut se = 0.0;
        let mut sd = 0.0;
        for i in 0..N {
            let a = e[i] * self.inv_e_scale[i];
            let b = edot[i] * self.inv_edot_scale[i];
            se += a * a;
            sd += b * b;
        }
        let mut su = 0.0;
        for (&t, &inv) in tau.iter().zip(&self.inv_tau_max) {
            let u = t * inv;
            su += u * u;
        }
        self.weights.w_e * se + self.weights.w_edot * sd + self.weights.w_u * su
    }

    /// Adds one control step of length `dt`: J += dt·integrand(e, ė, τ).
    #[inline]
    pub fn accumulate(&mut self, dt: f64, e: &[f64; N], edot: &[f64; N], tau: &[f64; M]) {
        self.total += dt * self.integrand(e, edot, tau);
        self.steps += 1;
    }

    /// The cost accumulated so far.
    pub fn total(&self) -> f64 {
        self.total
    }

    /// Number of steps accumulated so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The weights in use.
    pub fn weights(&self) -> CostWeights {
        self.weights
    }

    /// Clears the sum (for the next candidate) while keeping weights and scales.
    pub fn reset(&mut self) {
        self.total = 0.0;
        self.steps = 0;
    }
}

/// Element-wise reciprocal of a scale vector that must be finite and positive.
fn invert<const K: usize>(name: &'static str, scale: [f64; K]) -> Result<[f64; K], TuningError> {
    let mut inv = [0.0; K];
    for (index, (&value, out)) in scale.iter().zip(inv.iter_mut()).enumerate() {
        if !(value.is_finite() && value > 0.0) {
            return Err(TuningError::InvalidScale { name, index, value });
        }
        *out = 1.0 / value;
    }
    Ok(inv)
}
