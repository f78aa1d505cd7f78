//! Fuzzy operators of a system: AND, OR, implication, aggregation and defuzzification.

use crate::errors::FuzzyError;
use crate::limits::MAX_POINTS;
use std::fmt;
use std::str::FromStr;

/// The number of output samples of MATLAB's discrete defuzzification.
pub const MATLAB_POINTS: usize = 101;

/// Mamdani (fuzzy output sets) or Sugeno (constant/linear output functions).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FisKind {
    /// Mamdani: implication, aggregation and defuzzification of output sets.
    Mamdani,
    /// Sugeno (Takagi–Sugeno–Kang): weighted average or sum of rule output levels.
    Sugeno,
}

/// Fuzzy AND of a rule's antecedents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AndMethod {
    /// min(a, b).
    Min,
    /// a·b.
    Prod,
}

/// Fuzzy OR of a rule's antecedents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrMethod {
    /// max(a, b).
    Max,
    /// Probabilistic OR a + b − a·b.
    Probor,
}

/// Implication: how a rule's firing strength w shapes its consequent set μ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImpMethod {
    /// min(w, μ) (clipping).
    Min,
    /// w·μ (scaling).
    Prod,
}

/// Aggregation of the implied sets of all rules into one output set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AggMethod {
    /// max.
    Max,
    /// sum.
    Sum,
    /// probabilistic OR.
    Probor,
}

/// Defuzzification method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Defuzz {
    /// MATLAB's discrete centroid Σμx/Σμ over `points` samples of the output range (101 in MATLAB).
    Centroid {
        /// Number of samples (≥ 2).
        points: usize,
    },
    /// The exact centroid ∫xμ/∫μ of the piecewise-linear aggregated set (trimf/trapmf outputs).
    CentroidExact,
    /// MATLAB's bisector: the first sample where the cumulative sum reaches half the total.
    Bisector {
        /// Number of samples (≥ 2).
        points: usize,
    },
    /// Mean of maximum (over the samples where μ is maximal).
    Mom {
        /// Number of samples (≥ 2).
        points: usize,
    },
    /// Smallest of maximum: MATLAB takes the maximiser of smallest absolute value.
    Som {
        /// Number of samples (≥ 2).
        points: usize,
    },
    /// Largest of maximum: MATLAB takes the maximiser of largest absolute value.
    Lom {
        /// Number of samples (≥ 2).
        points: usize,
    },
    /// Sugeno weighted average Σwz/Σw.
    WtAver,
    /// Sugeno weighted sum Σwz.
    WtSum,
}

impl Default for Defuzz {
    fn default() -> Self {
        Self::Centroid {
            points: MATLAB_POINTS,
        }
    }
}

impl Defuzz {
    /// MATLAB's name of the method (`centroid_exact` for the exact centroid, not a MATLAB name).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Centroid { .. } => "centroid",
            Self::CentroidExact => "centroid_exact",
            Self::Bisector { .. } => "bisector",
            Self::Mom { .. } => "mom",
            Self::Som { .. } => "som",
            Self::Lom { .. } => "lom",
            Self::WtAver => "wtaver",
            Self::WtSum => "wtsum",
        }
    }

    /// The number of output samples of a sampled method (None for exact/Sugeno methods).
    pub fn points(&self) -> Option<usize> {
        match *self {
            Self::Centroid { points }
            | Self::Bisector { points }
            | Self::Mom { points }
            | Self::Som { points }
            | Self::Lom { points } => Some(points),
            _ => None,
        }
    }

    /// The same method with `points` samples (methods without samples are returned unchanged).
    pub fn with_points(self, points: usize) -> Self {
        match self {
            Self::Centroid { .. } => Self::Centroid { points },
            Self::Bisector { .. } => Self::Bisector { points },
            Self::Mom { .. } => Self::Mom { points },
            Self::Som { .. } => Self::Som { points },
            Self::Lom { .. } => Self::Lom { points },
            other => other,
        }
    }

    /// True for the Sugeno methods.
    pub fn is_sugeno(&self) -> bool {
        matches!(self, Self::WtAver | Self::WtSum)
    }
}

impl fmt::Display for Defuzz {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.points() {
            Some(n) if n != MATLAB_POINTS => write!(f, "{}:{n}", self.name()),
            _ => f.write_str(self.name()),
        }
    }
}

/// The accepted point counts, as [`FuzzyError::UnknownMethod`] names them.
const POINTS_EXPECTED: &str = "an integer in 2..=100000";

impl FromStr for Defuzz {
    type Err = FuzzyError;

    /// Parses `centroid`, `centroid_exact`, `bisector`, `mom`, `som`, `lom`, `wtaver`, `wtsum`,
    /// optionally `NAME:N` for a sampled method with N points (case-insensitive).
    fn from_str(s: &str) -> Result<Self, FuzzyError> {
        let lower = s.trim().to_ascii_lowercase();
        let (name, points) = match lower.split_once(':') {
            Some((n, p)) => {
                let points = p
                    .trim()
                    .parse::<usize>()
                    .ok()
                    .filter(|p| (2..=MAX_POINTS).contains(p))
                    .ok_or_else(|| FuzzyError::UnknownMethod {
                        kind: "defuzzification point count",
                        name: p.trim().to_string(),
                        expected: POINTS_EXPECTED,
                    })?;
                (n.trim().to_string(), Some(points))
            }
            None => (lower, None),
        };
        let n = points.unwrap_or(MATLAB_POINTS);
        let d = match name.as_str() {
            "centroid" => Self::Centroid { points: n },
            "centroid_exact" | "centroid-exact" | "exact" => Self::CentroidExact,
            "bisector" => Self::Bisector { points: n },
            "mom" => Self::Mom { points: n },
            "som" => Self::Som { points: n },
            "lom" => Self::Lom { points: n },
            "wtaver" => Self::WtAver,
            "wtsum" => Self::WtSum,
            _ => {
                return Err(FuzzyError::UnknownMethod {
                    kind: "defuzzification",
                    name: s.to_string(),
                    expected: "centroid, centroid_exact, bisector, mom, som, lom, wtaver, wtsum",
                });
            }
        };
        if points.is_some() && d.points().is_none() {
            return Err(FuzzyError::UnknownMethod {
                kind: "defuzzification",
                name: s.to_string(),
                expected: "a point count only for centroid, bisector, mom, som, lom",
            });
        }
        Ok(d)
    }
}

macro_rules! named_enum {
    ($ty:ident, $kind:literal, $expected:literal, $($variant:ident => $name:literal),+) => {
        impl $ty {
            /// MATLAB's name of the method.
            pub fn name(&self) -> &'static str {
                match self { $(Self::$variant => $name),+ }
            }
        }
        impl fmt::Display for $ty {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }
        impl FromStr for $ty {
            type Err = FuzzyError;
            fn from_str(s: &str) -> Result<Self, FuzzyError> {
                match s.trim().to_ascii_lowercase().as_str() {
                    $($name => Ok(Self::$variant),)+
                    _ => Err(FuzzyError::UnknownMethod { kind: $kind, name: s.to_string(), expected: $expected }),
                }
            }
        }
    };
}

named_enum!(FisKind, "system type", "mamdani, sugeno", Mamdani => "mamdani", Sugeno => "sugeno");
named_enum!(AndMethod, "AND method", "min, prod", Min => "min", Prod => "prod");
named_enum!(OrMethod, "OR method", "max, probor", Max => "max", Probor => "probor");
named_enum!(ImpMethod, "implication method", "min, prod", Min => "min", Prod => "prod");
named_enum!(AggMethod, "aggregation method", "max, sum, probor", Max => "max", Sum => "sum", Probor => "probor");

impl AndMethod {
    /// Applies the operator.
    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Self::Min => a.min(b),
            Self::Prod => a * b,
        }
    }
}

impl OrMethod {
    /// Applies the operator.
    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Self::Max => a.max(b),
            Self::Probor => a + b - a * b,
        }
    }
}

impl ImpMethod {
    /// Applies the implication to firing strength `w` and membership `mu`.
    #[inline]
    pub fn apply(self, w: f64, mu: f64) -> f64 {
        match self {
            Self::Min => w.min(mu),
            Self::Prod => w * mu,
        }
    }
}

impl AggMethod {
    /// Aggregates `acc` with one implied value.
    #[inline]
    pub fn apply(self, acc: f64, v: f64) -> f64 {
        match self {
            Self::Max => acc.max(v),
            Self::Sum => acc + v,
            Self::Probor => acc + v - acc * v,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defuzz_names_parse() {
        assert_eq!(
            "centroid".parse::<Defuzz>().unwrap(),
            Defuzz::Centroid { points: 101 }
        );
        assert_eq!(
            "Centroid_Exact".parse::<Defuzz>().unwrap(),
            Defuzz::CentroidExact
        );
        assert_eq!(
            "centroid:501".parse::<Defuzz>().unwrap(),
            Defuzz::Centroid { points: 501 }
        );
        assert_eq!("wtaver".parse::<Defuzz>().unwrap(), Defuzz::WtAver);
        assert!("centroid:1".parse::<Defuzz>().is_err());
        assert_eq!(
            "centroid:100000".parse::<Defuzz>().unwrap(),
            Defuzz::Centroid { points: MAX_POINTS }
        );
        let e = "centroid:100001".parse::<Defuzz>().unwrap_err();
        assert!(e.to_string().contains("2..=100000"), "{e}");
        assert_eq!(POINTS_EXPECTED, format!("an integer in 2..={MAX_POINTS}"));
        assert!("wtaver:5".parse::<Defuzz>().is_err());
        assert!("middle".parse::<Defuzz>().is_err());
        for d in [
            Defuzz::Centroid { points: 11 },
            Defuzz::Som { points: 101 },
            Defuzz::CentroidExact,
        ] {
            assert_eq!(d.to_string().parse::<Defuzz>().unwrap(), d);
        }
    }

    #[test]
    fn operators_follow_matlab() {
        assert_eq!(OrMethod::Probor.apply(0.5, 0.5), 0.75);
        assert_eq!(AggMethod::Probor.apply(0.2, 0.0), 0.2);
        assert_eq!(AndMethod::Prod.apply(0.5, 0.4), 0.2);
        assert_eq!(ImpMethod::Min.apply(0.3, 0.9), 0.3);
        assert_eq!("PROBOR".parse::<AggMethod>().unwrap(), AggMethod::Probor);
    }
}
