//! Gain schedulers: where the surface slopes α and reaching gains Γ come from (SPEC §3).

use crate::SmcError;
use nalgebra::Vector6;
use stewart_fuzzy::{Fis, FisScratch, FuzzyInferenceSystem};

/// Computes α, Γ ∈ ℝ⁶ from the tracking error e and its rate ė.
pub trait GainScheduler: Send {
    /// Writes the gains for this (e, ė) into `alpha` and `gamma`; does not allocate.
    fn gains(
        &mut self,
        e: &Vector6<f64>,
        ed: &Vector6<f64>,
        alpha: &mut Vector6<f64>,
        gamma: &mut Vector6<f64>,
    ) -> Result<(), SmcError>;
}

/// Constant gains: the paper's conventional SMC with α = 5, Γ = 50 in every channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedGains {
    alpha: Vector6<f64>,
    gamma: Vector6<f64>,
}

impl FixedGains {
    /// The paper's conventional SMC gains, α = 5 and Γ = 50 per channel.
    pub fn paper() -> Self {
        Self {
            alpha: Vector6::repeat(5.0),
            gamma: Vector6::repeat(50.0),
        }
    }

    /// Fixed gains; every entry must be finite and strictly positive.
    pub fn new(alpha: Vector6<f64>, gamma: Vector6<f64>) -> Result<Self, SmcError> {
        check_positive("alpha", &alpha)?;
        check_positive("gamma", &gamma)?;
        Ok(Self { alpha, gamma })
    }

    /// The slopes α.
    pub fn alpha(&self) -> &Vector6<f64> {
        &self.alpha
    }

    /// The reaching gains Γ.
    pub fn gamma(&self) -> &Vector6<f64> {
        &self.gamma
    }
}

fn check_positive(name: &'static str, v: &Vector6<f64>) -> Result<(), SmcError> {
    match v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
        None => Ok(()),
        Some(i) => Err(SmcError::InvalidParameter {
            name,
            reason: format!("entry {i} is {}; gains must be finite and > 0", v[i]),
        }),
    }
}

impl GainScheduler for FixedGains {
    #[inline]
    fn gains(
        &mut self,
        _e: &Vector6<f64>,
        _ed: &Vector6<f64>,
        alpha: &mut Vector6<f64>,
        gamma: &mut Vector6<f64>,
    ) -> Result<(), SmcError> {
        *alpha = self.alpha;
        *gamma = self.gamma;
        Ok(())
    }
}

/// Per-channel normalisation of the fuzzy inputs: e/e_scale and ė/ė_scale, clamped to [−1, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FuzzyScaling {
    /// Error scale per channel (m for x y z, rad for φ θ ψ).
    pub e_scale: Vector6<f64>,
    /// Error-rate scale per channel (m/s, rad/s).
    pub edot_scale: Vector6<f64>,
}

/// SPEC §3's error scale per channel: 0.06 m for x y z, 0.1 rad for φ θ ψ (the one default
/// of the fuzzy inputs and of the cost J).
pub const E_SCALE: [f64; 6] = [0.06, 0.06, 0.06, 0.1, 0.1, 0.1];

/// SPEC §3's error-rate scale per channel: 0.1 m/s for x y z, 0.4 rad/s for φ θ ψ.
pub const EDOT_SCALE: [f64; 6] = [0.1, 0.1, 0.1, 0.4, 0.4, 0.4];

impl Default for FuzzyScaling {
    /// SPEC §3: [`E_SCALE`] and [`EDOT_SCALE`].
    fn default() -> Self {
        Self {
            e_scale: Vector6::from(E_SCALE),
            edot_scale: Vector6::from(EDOT_SCALE),
        }
    }
}

/// The input names a gain system's inputs must have: the normalised error and its rate.
pub const GAIN_INPUTS: [&str; 2] = ["e", "e_dot"];

/// Where a gain system's inputs `e` and `e_dot` are, by name (case-insensitive, in any
/// order): `[index of e, index of e_dot]`. Refuses a system with other or repeated names.
pub fn gain_input_order(fis: &Fis) -> Result<[usize; 2], String> {
    let names: Vec<String> = fis
        .input_names()
        .iter()
        .map(|n| n.to_ascii_lowercase())
        .collect();
    let listed = || {
        fis.input_names()
            .iter()
            .map(|n| format!("`{}`", stewart_fuzzy::errors::clip(n)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if names.len() == 2 && names[0] == names[1] {
        return Err(format!("its inputs are both named {}", listed()));
    }
    let find = |want: &str| names.iter().position(|n| n == want);
    match (find(GAIN_INPUTS[0]), find(GAIN_INPUTS[1])) {
        (Some(e), Some(ed)) if names.len() == 2 => Ok([e, ed]),
        _ => Err(format!(
            "its inputs are named {}; a gain system needs two inputs named `e` and `e_dot` (in any order)",
            listed()
        )),
    }
}

/// Warnings about a gain system that is usable but probably not what its author meant: an
/// input range other than [−1, 1], while the scheduler feeds normalised inputs clamped to it.
pub fn gain_input_warnings(fis: &Fis) -> Vec<String> {
    (0..fis.num_inputs())
        .filter(|&i| fis.input_range(i) != (-1.0, 1.0))
        .map(|i| {
            let (lo, hi) = fis.input_range(i);
            format!(
                "input `{}` has range [{lo}, {hi}], but the scheduler feeds e/e_scale and ė/ė_scale clamped to [-1, 1]",
                stewart_fuzzy::errors::clip(fis.input_names()[i])
            )
        })
        .collect()
}

/// One fuzzy gain system with its evaluation scratch.
#[derive(Debug)]
struct GainSystem {
    fis: Fis,
    scratch: FisScratch,
    /// True when the system lists `e_dot` before `e`.
    swapped: bool,
}

impl GainSystem {
    fn new(name: &'static str, fis: Fis) -> Result<Self, SmcError> {
        if fis.num_inputs() != 2 || fis.num_outputs() != 1 {
            return Err(SmcError::FisShape {
                name,
                inputs: fis.num_inputs(),
                outputs: fis.num_outputs(),
            });
        }
        let (lo, hi) = fis.output_range(0);
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0) {
            return Err(SmcError::InvalidParameter {
                name,
                reason: format!(
                    "output range [{lo}, {hi}] must lie above zero so that the gain stays positive"
                ),
            });
        }
        let order = gain_input_order(&fis).map_err(|reason| SmcError::InvalidParameter {
            name,
            reason: format!("the fuzzy system `{}`: {reason}", fis.name()),
        })?;
        let scratch = fis.new_scratch();
        Ok(Self {
            fis,
            scratch,
            swapped: order == [1, 0],
        })
    }

    /// The gain for normalised inputs; a non-positive or non-finite result is an error (a
    /// Sugeno system, say, may return values outside its declared range).
    #[inline]
    fn eval(
        &mut self,
        which: &'static str,
        channel: usize,
        e: f64,
        ed: f64,
    ) -> Result<f64, SmcError> {
        let mut out = [0.0];
        let inputs = if self.swapped { [ed, e] } else { [e, ed] };
        self.fis
            .evaluate_into(&inputs, &mut out, &mut self.scratch)?;
        let value = out[0];
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(SmcError::NonPositiveGain {
                which,
                channel,
                value,
            })
        }
    }
}

/// Fuzzy-scheduled gains: per channel, an α system and/or a Γ system of (e/e_scale, ė/ė_scale).
///
/// A gain without a system (or a channel switched off) keeps its fixed value; this gives the
/// paper's "Γ", "α" and "αΓ" controllers.
#[derive(Debug)]
pub struct FuzzyGains {
    fixed: FixedGains,
    alpha: Option<GainSystem>,
    gamma: Option<GainSystem>,
    scaling: FuzzyScaling,
    channels: [bool; 6],
}

impl FuzzyGains {
    /// Builds the scheduler; each system must have 2 inputs, 1 output and a positive output range.
    pub fn new(
        fixed: FixedGains,
        alpha: Option<Fis>,
        gamma: Option<Fis>,
        scaling: FuzzyScaling,
    ) -> Result<Self, SmcError> {
        check_positive("e_scale", &scaling.e_scale)?;
        check_positive("edot_scale", &scaling.edot_scale)?;
        Ok(Self {
            fixed,
            alpha: alpha.map(|f| GainSystem::new("alpha_fis", f)).transpose()?,
            gamma: gamma.map(|f| GainSystem::new("gamma_fis", f)).transpose()?,
            scaling,
            channels: [true; 6],
        })
    }

    /// Restricts fuzzy scheduling to the channels marked `true`; the others keep fixed gains.
    pub fn with_channels(mut self, channels: [bool; 6]) -> Self {
        self.channels = channels;
        self
    }

    /// The fuzzy inputs (e/e_scale, ė/ė_scale) of channel `i`, clamped to [−1, 1].
    #[inline]
    pub fn normalised_inputs(&self, i: usize, e: f64, ed: f64) -> (f64, f64) {
        (
            (e / self.scaling.e_scale[i]).clamp(-1.0, 1.0),
            (ed / self.scaling.edot_scale[i]).clamp(-1.0, 1.0),
        )
    }
}

impl GainScheduler for FuzzyGains {
    fn gains(
        &mut self,
        e: &Vector6<f64>,
        ed: &Vector6<f64>,
        alpha: &mut Vector6<f64>,
        gamma: &mut Vector6<f64>,
    ) -> Result<(), SmcError> {
        if !(e.iter().all(|v| v.is_finite()) && ed.iter().all(|v| v.is_finite())) {
            return Err(SmcError::NonFinite {
                what: "tracking error",
            });
        }
        *alpha = self.fixed.alpha;
        *gamma = self.fixed.gamma;
        for i in 0..6 {
            if !self.channels[i] {
                continue;
            }
            let (en, edn) = self.normalised_inputs(i, e[i], ed[i]);
            if let Some(sys) = self.alpha.as_mut() {
                alpha[i] = sys.eval("alpha", i, en, edn)?;
            }
            if let Some(sys) = self.gamma.as_mut() {
                gamma[i] = sys.eval("gamma", i, en, edn)?;
            }
        }
        Ok(())
    }
}
