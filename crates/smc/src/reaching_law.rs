//! Reaching laws r(σ) of the sliding mode controller (SPEC §3).

use nalgebra::Vector6;

/// The reaching law that drives σ to zero: σ̇ = −r(σ) on the nominal model.
///
/// With the `serde` feature it is its own config table:
/// `{ type = "linear" }`, `{ type = "sign" }` or `{ type = "saturation", boundary = 0.05 }`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)
)]
pub enum ReachingLaw {
    /// r = Γ∘σ, the paper's Eqs. (19)–(21): V = ½σᵀσ, V̇ = −σᵀΓσ.
    #[default]
    Linear,
    /// r = Γ∘sign(σ), the classic discontinuous SMC.
    Sign,
    /// r = Γ∘sat(σ/φ), a boundary layer of width φ.
    Saturation {
        /// Boundary layer width φ > 0.
        boundary: f64,
    },
}

impl ReachingLaw {
    /// Evaluates r(σ) per channel.
    #[inline]
    pub fn apply(&self, gamma: &Vector6<f64>, sigma: &Vector6<f64>) -> Vector6<f64> {
        match *self {
            ReachingLaw::Linear => gamma.component_mul(sigma),
            ReachingLaw::Sign => Vector6::from_fn(|i, _| gamma[i] * sign(sigma[i])),
            ReachingLaw::Saturation { boundary } => {
                Vector6::from_fn(|i, _| gamma[i] * (sigma[i] / boundary).clamp(-1.0, 1.0))
            }
        }
    }
}

/// sign(x) with sign(0) = 0, as in the SMC literature.
#[inline]
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laws_match_their_definitions() {
        let g = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        let s = Vector6::new(0.5, -0.25, 0.0, 2.0, -0.01, 0.02);
        assert_eq!(ReachingLaw::Linear.apply(&g, &s)[1], -0.5);
        let sg = ReachingLaw::Sign.apply(&g, &s);
        assert_eq!((sg[0], sg[1], sg[2]), (1.0, -2.0, 0.0));
        let sat = ReachingLaw::Saturation { boundary: 0.05 }.apply(&g, &s);
        assert_eq!(sat[3], 4.0);
        assert!((sat[4] - 5.0 * -0.2).abs() < 1e-15);
        assert!((sat[5] - 6.0 * 0.4).abs() < 1e-15);
    }
}
