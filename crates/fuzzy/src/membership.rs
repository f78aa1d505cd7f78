//! Membership functions with MATLAB's definitions (Fuzzy Logic Toolbox `trimf`, `trapmf`, …),
//! and the Sugeno output functions `constant` and `linear`.

use crate::errors::FuzzyError;
use crate::limits::MAX_ABS_VALUE;

/// A membership function (or, for Sugeno outputs, an output function), parameters in MATLAB order.
#[derive(Debug, Clone, PartialEq)]
pub enum MembershipFunction {
    /// `trimf [a b c]`: triangle with feet a, c and peak b.
    Trimf([f64; 3]),
    /// `trapmf [a b c d]`: trapezoid with feet a, d and shoulders b, c.
    Trapmf([f64; 4]),
    /// `gaussmf [sigma c]`: exp(−(x−c)²/(2σ²)).
    Gaussmf([f64; 2]),
    /// `gauss2mf [s1 c1 s2 c2]`: left Gaussian below c1, right Gaussian above c2, 1 between.
    Gauss2mf([f64; 4]),
    /// `gbellmf [a b c]`: 1/(1 + ((x−c)/a)^(2b)).
    Gbellmf([f64; 3]),
    /// `sigmf [a c]`: 1/(1 + exp(−a(x−c))).
    Sigmf([f64; 2]),
    /// `dsigmf [a1 c1 a2 c2]`: |sigmf(a1,c1) − sigmf(a2,c2)|.
    Dsigmf([f64; 4]),
    /// `psigmf [a1 c1 a2 c2]`: sigmf(a1,c1)·sigmf(a2,c2).
    Psigmf([f64; 4]),
    /// `smf [a b]`: spline-based S curve from 0 at a to 1 at b.
    Smf([f64; 2]),
    /// `zmf [a b]`: spline-based Z curve from 1 at a to 0 at b.
    Zmf([f64; 2]),
    /// `pimf [a b c d]`: smf(a,b)·zmf(c,d).
    Pimf([f64; 4]),
    /// Sugeno `constant [z]`.
    Constant(f64),
    /// Sugeno `linear [p1 … pn r]`: z = Σ pᵢ xᵢ + r.
    Linear(Vec<f64>),
}

/// MATLAB `trimf`: 0 outside (a, c), linear slopes inside, exactly 1 at b.
#[inline(always)]
pub(crate) fn trimf(x: f64, a: f64, b: f64, c: f64) -> f64 {
    if x == b {
        1.0
    } else if x <= a || x >= c {
        0.0
    } else if x < b {
        (x - a) / (b - a)
    } else {
        (c - x) / (c - b)
    }
}

/// MATLAB `sigmf`.
#[inline]
fn sigmoid(x: f64, a: f64, c: f64) -> f64 {
    1.0 / (1.0 + (-a * (x - c)).exp())
}

/// MATLAB `smf` (a < b is the spline case, otherwise a step at (a+b)/2).
#[inline]
fn s_curve(x: f64, a: f64, b: f64) -> f64 {
    if a >= b {
        return if x >= (a + b) / 2.0 { 1.0 } else { 0.0 };
    }
    if x <= a {
        0.0
    } else if x <= (a + b) / 2.0 {
        let t = (x - a) / (b - a);
        2.0 * t * t
    } else if x < b {
        let t = (x - b) / (b - a);
        1.0 - 2.0 * t * t
    } else {
        1.0
    }
}

/// MATLAB `zmf` (a < b is the spline case, otherwise a step at (a+b)/2).
#[inline]
fn z_curve(x: f64, a: f64, b: f64) -> f64 {
    if a >= b {
        return if x <= (a + b) / 2.0 { 1.0 } else { 0.0 };
    }
    if x <= a {
        1.0
    } else if x <= (a + b) / 2.0 {
        let t = (x - a) / (b - a);
        1.0 - 2.0 * t * t
    } else if x < b {
        let t = (x - b) / (b - a);
        2.0 * t * t
    } else {
        0.0
    }
}

impl MembershipFunction {
    /// The MATLAB type name (`trimf`, …, `constant`, `linear`).
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Trimf(_) => "trimf",
            Self::Trapmf(_) => "trapmf",
            Self::Gaussmf(_) => "gaussmf",
            Self::Gauss2mf(_) => "gauss2mf",
            Self::Gbellmf(_) => "gbellmf",
            Self::Sigmf(_) => "sigmf",
            Self::Dsigmf(_) => "dsigmf",
            Self::Psigmf(_) => "psigmf",
            Self::Smf(_) => "smf",
            Self::Zmf(_) => "zmf",
            Self::Pimf(_) => "pimf",
            Self::Constant(_) => "constant",
            Self::Linear(_) => "linear",
        }
    }

    /// The parameters in MATLAB order.
    pub fn params(&self) -> Vec<f64> {
        match self {
            Self::Trimf(p) | Self::Gbellmf(p) => p.to_vec(),
            Self::Trapmf(p)
            | Self::Gauss2mf(p)
            | Self::Dsigmf(p)
            | Self::Psigmf(p)
            | Self::Pimf(p) => p.to_vec(),
            Self::Gaussmf(p) | Self::Sigmf(p) | Self::Smf(p) | Self::Zmf(p) => p.to_vec(),
            Self::Constant(z) => vec![*z],
            Self::Linear(c) => c.clone(),
        }
    }

    /// Builds a function from its MATLAB type name and parameters, checking the parameter count
    /// and values (finite; orderings MATLAB requires; no zero widths that would divide by zero).
    pub fn from_parts(name: &str, kind: &str, params: &[f64]) -> Result<Self, FuzzyError> {
        let bad = |kind: &'static str, reason: String| FuzzyError::InvalidMembership {
            mf: name.to_string(),
            kind,
            reason,
        };
        let arity = |k: &'static str, n: usize| -> Result<(), FuzzyError> {
            if params.len() == n {
                Ok(())
            } else {
                Err(bad(
                    k,
                    format!("needs {n} parameters, got {}", params.len()),
                ))
            }
        };
        let mf = match kind {
            "trimf" => {
                arity("trimf", 3)?;
                Self::Trimf([params[0], params[1], params[2]])
            }
            "trapmf" => {
                arity("trapmf", 4)?;
                Self::Trapmf([params[0], params[1], params[2], params[3]])
            }
            "gaussmf" => {
                arity("gaussmf", 2)?;
                Self::Gaussmf([params[0], params[1]])
            }
            "gauss2mf" => {
                arity("gauss2mf", 4)?;
                Self::Gauss2mf([params[0], params[1], params[2], params[3]])
            }
            "gbellmf" => {
                arity("gbellmf", 3)?;
                Self::Gbellmf([params[0], params[1], params[2]])
            }
            "sigmf" => {
                arity("sigmf", 2)?;
                Self::Sigmf([params[0], params[1]])
            }
            "dsigmf" => {
                arity("dsigmf", 4)?;
                Self::Dsigmf([params[0], params[1], params[2], params[3]])
            }
            "psigmf" => {
                arity("psigmf", 4)?;
                Self::Psigmf([params[0], params[1], params[2], params[3]])
            }
            "smf" => {
                arity("smf", 2)?;
                Self::Smf([params[0], params[1]])
            }
            "zmf" => {
                arity("zmf", 2)?;
                Self::Zmf([params[0], params[1]])
            }
            "pimf" => {
                arity("pimf", 4)?;
                Self::Pimf([params[0], params[1], params[2], params[3]])
            }
            "constant" => {
                arity("constant", 1)?;
                Self::Constant(params[0])
            }
            "linear" => {
                if params.is_empty() {
                    return Err(bad("linear", "needs at least the constant term".into()));
                }
                Self::Linear(params.to_vec())
            }
            other => {
                return Err(FuzzyError::InvalidMembership {
                    mf: name.to_string(),
                    kind: "unknown",
                    reason: format!(
                        "unknown membership function type '{other}' (expected trimf, trapmf, gaussmf, gauss2mf, gbellmf, sigmf, dsigmf, psigmf, smf, zmf, pimf, constant, linear)"
                    ),
                });
            }
        };
        mf.validate(name)?;
        Ok(mf)
    }

    /// Checks the parameters: finite and at most
    /// [`MAX_ABS_VALUE`] in magnitude, ordered as MATLAB
    /// requires, no zero widths.
    pub fn validate(&self, name: &str) -> Result<(), FuzzyError> {
        let kind = self.kind();
        let bad = |reason: &str| {
            Err(FuzzyError::InvalidMembership {
                mf: name.to_string(),
                kind,
                reason: reason.to_string(),
            })
        };
        let p = self.params();
        if p.iter().any(|v| !v.is_finite()) {
            return bad("parameters must be finite");
        }
        if let Some(v) = p.iter().find(|v| v.abs() > MAX_ABS_VALUE) {
            return Err(FuzzyError::InvalidMembership {
                mf: name.to_string(),
                kind,
                reason: format!(
                    "parameter {v:e} exceeds the limit of {MAX_ABS_VALUE:e} in magnitude"
                ),
            });
        }
        match self {
            Self::Trimf([a, b, c]) if !(a <= b && b <= c) => bad("needs a <= b <= c"),
            Self::Trapmf([a, b, c, d]) if !(a <= b && c <= d) => bad("needs a <= b and c <= d"),
            // 2σ² must not underflow to 0 (that would give 0/0 at the centre).
            Self::Gaussmf([s, _]) if 2.0 * s * s == 0.0 => bad("sigma must be non-zero"),
            Self::Gauss2mf([s1, _, s2, _]) if 2.0 * s1 * s1 == 0.0 || 2.0 * s2 * s2 == 0.0 => {
                bad("sigmas must be non-zero")
            }
            Self::Gbellmf([a, _, _]) if *a == 0.0 => bad("width a must be non-zero"),
            _ => Ok(()),
        }
    }

    /// True for the Sugeno output functions `constant` and `linear`.
    pub fn is_sugeno_output(&self) -> bool {
        matches!(self, Self::Constant(_) | Self::Linear(_))
    }

    /// True when the function is continuous and piecewise linear (`trimf`, `trapmf`), so that the
    /// exact centroid applies.
    pub fn is_piecewise_linear(&self) -> bool {
        matches!(self, Self::Trimf(_) | Self::Trapmf(_))
    }

    /// The breakpoints of a piecewise-linear function (empty for the others).
    pub fn vertices(&self) -> Vec<f64> {
        match self {
            Self::Trimf(p) => p.to_vec(),
            Self::Trapmf(p) => p.to_vec(),
            _ => Vec::new(),
        }
    }

    /// The membership degree μ(x) ∈ [0, 1] with MATLAB's definition.
    /// For the Sugeno output functions this is 0 (they are not fuzzy sets; see [`Self::sugeno_value`]).
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        match *self {
            Self::Trimf([a, b, c]) => trimf(x, a, b, c),
            Self::Trapmf([a, b, c, d]) => {
                let y1 = if x >= b {
                    1.0
                } else if x < a {
                    0.0
                } else {
                    (x - a) / (b - a)
                };
                let y2 = if x <= c {
                    1.0
                } else if x > d {
                    0.0
                } else {
                    (d - x) / (d - c)
                };
                y1.min(y2)
            }
            Self::Gaussmf([s, c]) => (-(x - c) * (x - c) / (2.0 * s * s)).exp(),
            Self::Gauss2mf([s1, c1, s2, c2]) => {
                let y1 = if x <= c1 {
                    (-(x - c1) * (x - c1) / (2.0 * s1 * s1)).exp()
                } else {
                    1.0
                };
                let y2 = if x >= c2 {
                    (-(x - c2) * (x - c2) / (2.0 * s2 * s2)).exp()
                } else {
                    1.0
                };
                y1 * y2
            }
            Self::Gbellmf([a, b, c]) => {
                let t = ((x - c) / a) * ((x - c) / a);
                1.0 / (1.0 + t.powf(b))
            }
            Self::Sigmf([a, c]) => sigmoid(x, a, c),
            Self::Dsigmf([a1, c1, a2, c2]) => (sigmoid(x, a1, c1) - sigmoid(x, a2, c2)).abs(),
            Self::Psigmf([a1, c1, a2, c2]) => sigmoid(x, a1, c1) * sigmoid(x, a2, c2),
            Self::Smf([a, b]) => s_curve(x, a, b),
            Self::Zmf([a, b]) => z_curve(x, a, b),
            Self::Pimf([a, b, c, d]) => s_curve(x, a, b) * z_curve(x, c, d),
            Self::Constant(_) | Self::Linear(_) => 0.0,
        }
    }

    /// The Sugeno output level z(x) of `constant` / `linear` (None for fuzzy sets).
    /// `linear [p1 … pn r]` with fewer than n+1 coefficients uses the leading inputs.
    #[inline]
    pub fn sugeno_value(&self, inputs: &[f64]) -> Option<f64> {
        match self {
            Self::Constant(z) => Some(*z),
            Self::Linear(c) => {
                let (r, p) = c.split_last()?;
                let mut z = 0.0;
                for (pi, xi) in p.iter().zip(inputs) {
                    z += pi * xi;
                }
                Some(z + r)
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trimf_matches_matlab_definition() {
        let mf = MembershipFunction::Trimf([0.0, 1.0, 3.0]);
        assert_eq!(mf.eval(-1.0), 0.0);
        assert_eq!(mf.eval(0.0), 0.0);
        assert_eq!(mf.eval(0.25), 0.25);
        assert_eq!(mf.eval(1.0), 1.0);
        assert_eq!(mf.eval(2.0), 0.5);
        assert_eq!(mf.eval(3.0), 0.0);
        // Degenerate shoulder a == b: 1 at the peak, MATLAB's `x == b` case.
        let sh = MembershipFunction::Trimf([1.0, 1.0, 2.0]);
        assert_eq!(sh.eval(1.0), 1.0);
        assert_eq!(sh.eval(0.999), 0.0);
        assert_eq!(sh.eval(1.5), 0.5);
    }

    #[test]
    fn smooth_functions_match_their_formulas() {
        let x = 0.7_f64;
        let g = MembershipFunction::Gaussmf([0.5, 0.2]).eval(x);
        assert!((g - (-(0.5f64 * 0.5) / (2.0 * 0.25)).exp()).abs() < 1e-15);
        let b = MembershipFunction::Gbellmf([2.0, 3.0, 5.0]).eval(4.0);
        assert!((b - 1.0 / (1.0 + 0.5f64.powi(6))).abs() < 1e-15);
        let s = MembershipFunction::Sigmf([2.0, 7.0]).eval(7.0);
        assert_eq!(s, 0.5);
        let d = MembershipFunction::Dsigmf([5.0, 2.0, 5.0, 7.0]).eval(4.5);
        let expect = 1.0 / (1.0 + (-12.5f64).exp()) - 1.0 / (1.0 + 12.5f64.exp());
        assert!((d - expect).abs() < 1e-15);
        let p = MembershipFunction::Psigmf([2.0, 3.0, -5.0, 8.0]).eval(5.0);
        let expect = 1.0 / (1.0 + (-4.0f64).exp()) / (1.0 + (-15.0f64).exp());
        assert!((p - expect).abs() < 1e-15);
    }

    #[test]
    fn spline_curves_are_continuous_and_monotone() {
        let s = MembershipFunction::Smf([1.0, 3.0]);
        let z = MembershipFunction::Zmf([1.0, 3.0]);
        assert_eq!(s.eval(1.0), 0.0);
        assert_eq!(s.eval(2.0), 0.5);
        assert_eq!(s.eval(3.0), 1.0);
        assert_eq!(s.eval(1.5), 0.125);
        assert_eq!(z.eval(2.5), 0.125);
        for i in 0..400 {
            let x = i as f64 * 0.01;
            assert!((s.eval(x) + z.eval(x) - 1.0).abs() < 1e-15);
        }
        let pi = MembershipFunction::Pimf([0.0, 1.0, 2.0, 3.0]);
        assert_eq!(pi.eval(1.5), 1.0);
        assert_eq!(pi.eval(0.5), 0.5);
        assert_eq!(pi.eval(2.5), 0.5);
    }

    #[test]
    fn bad_parameters_are_rejected() {
        assert!(MembershipFunction::from_parts("a", "trimf", &[2.0, 1.0, 3.0]).is_err());
        assert!(MembershipFunction::from_parts("a", "trimf", &[1.0, 2.0]).is_err());
        assert!(MembershipFunction::from_parts("a", "gaussmf", &[0.0, 1.0]).is_err());
        assert!(MembershipFunction::from_parts("a", "gaussmf", &[1e-200, 1.0]).is_err());
        assert!(MembershipFunction::from_parts("a", "nosuchmf", &[0.0]).is_err());
        assert!(MembershipFunction::from_parts("a", "trimf", &[0.0, f64::NAN, 1.0]).is_err());
        let lin = MembershipFunction::from_parts("l", "linear", &[1.5, -2.0, 4.0]).unwrap();
        assert_eq!(lin.sugeno_value(&[2.0, 1.0]), Some(1.5 * 2.0 - 2.0 + 4.0));
    }
}
