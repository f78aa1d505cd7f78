//! How much of an output's `Range` its membership functions cover, to warn about a `.fis`
//! whose output range was widened without moving its sets (the defuzzified output then never
//! reaches the new part of the range).
//!
//! A point y of the range is *covered* when some membership function of the output is at
//! least [`COVERAGE_LEVEL`] there (more true than not). The covered part of a range is the
//! span from its first covered point to its last, found on [`COVERAGE_SAMPLES`] evenly spaced
//! points; an output is short of its range when that span misses more than
//! [`COVERAGE_TOLERANCE`] of the range's width at either end (gaps between the sets do not
//! count). Sugeno outputs are levels, not sets over the range, and have no coverage.

use crate::operators::FisKind;
use crate::system::{Fis, Variable};

/// A point is covered when some output membership function is at least this there.
pub const COVERAGE_LEVEL: f64 = 0.5;

/// Points of the range the coverage is found on.
pub const COVERAGE_SAMPLES: usize = 2001;

/// The share of the range's width that may stay uncovered at each end.
pub const COVERAGE_TOLERANCE: f64 = 0.01;

/// An output whose membership functions cover less than its range.
#[derive(Clone, Debug, PartialEq)]
pub struct ShortOutput {
    /// Index of the output (0-based).
    pub output: usize,
    /// Its name.
    pub name: String,
    /// Its `Range`.
    pub range: (f64, f64),
    /// The covered span (to the sampling's resolution), `None` if no point is covered.
    pub covered: Option<(f64, f64)>,
}

impl std::fmt::Display for ShortOutput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (lo, hi) = self.range;
        let decimals = decimals(hi - lo);
        write!(f, "output `{}` has Range [{lo}, {hi}], but ", self.name)?;
        match self.covered {
            Some((a, b)) => write!(
                f,
                "its membership functions cover only [{a:.decimals$}, {b:.decimals$}] of it \
                 (where one is ≥ {COVERAGE_LEVEL}): its defuzzified value stays there; move the \
                 sets or narrow the range"
            ),
            None => write!(
                f,
                "none of its membership functions reaches {COVERAGE_LEVEL} inside it: move the \
                 sets into the range"
            ),
        }
    }
}

/// Decimals that show a 1/1000 of `width`.
fn decimals(width: f64) -> usize {
    if width.is_finite() && width > 0.0 {
        (3 - width.log10().floor() as i32).clamp(0, 12) as usize
    } else {
        3
    }
}

/// The covered span of `output` (see the module docs), `None` if no sampled point is covered.
pub fn covered_span(output: &Variable) -> Option<(f64, f64)> {
    let (lo, hi) = output.range;
    let n = COVERAGE_SAMPLES;
    let at = |k: usize| lo + (hi - lo) * k as f64 / (n - 1) as f64;
    let covered = |k: usize| {
        let y = at(k);
        output
            .mfs
            .iter()
            .any(|m| m.mf.eval(y) >= COVERAGE_LEVEL - 1e-12)
    };
    let first = (0..n).find(|&k| covered(k))?;
    let last = (0..n).rev().find(|&k| covered(k))?;
    Some((at(first), at(last)))
}

/// The outputs of a Mamdani `fis` whose membership functions cover less than their range.
pub fn short_outputs(fis: &Fis) -> Vec<ShortOutput> {
    if fis.kind() == FisKind::Sugeno {
        return Vec::new();
    }
    fis.outputs()
        .iter()
        .enumerate()
        .filter_map(|(output, v)| {
            let (lo, hi) = v.range;
            let slack = COVERAGE_TOLERANCE * (hi - lo);
            let covered = covered_span(v);
            let short = match covered {
                Some((a, b)) => a - lo > slack || hi - b > slack,
                None => true,
            };
            short.then(|| ShortOutput {
                output,
                name: v.name.clone(),
                range: v.range,
                covered,
            })
        })
        .collect()
}
