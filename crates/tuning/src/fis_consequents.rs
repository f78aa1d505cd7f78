//! The rule consequents of any fuzzy systems, of any size, as one bounded integer vector:
//! one variable per rule (its consequent's index into the output's membership functions),
//! and optionally, per system, the upper end of the output range as a continuous variable.
//!
//! Layout: the rules of system 0 in the system's rule order, then those of system 1, …, then
//! one range variable per system whose range is tuned, in system order. A range variable is
//! an integer j on a grid of [`RANGE_TICKS_PER_UNIT`] ticks per unit step: the range top is
//! `top₀ + j·unit/RANGE_TICKS_PER_UNIT`, so j = 0 is the system's own top, exactly. The
//! pattern search gives it the scale [`RANGE_TICKS_PER_UNIT`] (one mesh unit = one unit
//! step) and refines it down to one tick (see [`crate::PatternSearchOptions::scale`]).

use stewart_fuzzy::{Fis, FisDefinition};

use crate::errors::TuningError;
use crate::output_range::with_output_top;
use crate::pattern_search::PatternSearchOptions;

/// Grid ticks of a range variable per unit step: the range top is refined down to
/// `unit / RANGE_TICKS_PER_UNIT`.
pub const RANGE_TICKS_PER_UNIT: i64 = 8;

/// Where the upper end of a system's output range may go, and the step of one mesh unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeBounds {
    /// Smallest admissible top (it must also stay above the range's lower end).
    pub lower: f64,
    /// Largest admissible top.
    pub upper: f64,
    /// The step of the top at mesh size 1 (e.g. 1 for α, 10 for Γ).
    pub unit: f64,
}

/// One system of a [`FisProblem`]: the start system and its range variable, if tuned.
#[derive(Debug, Clone)]
struct TunedSystem {
    base: FisDefinition,
    /// Number of output membership functions (the consequent's upper bound).
    sets: i64,
    range: Option<RangeVariable>,
}

/// A tuned range top: `top = start + j·resolution`, `j ∈ [min, max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RangeVariable {
    start: f64,
    resolution: f64,
    min: i64,
    max: i64,
}

/// The tuning problem of the rule consequents (and optionally the output-range tops) of
/// several single-output fuzzy systems; the start point is the systems as given.
#[derive(Debug, Clone)]
pub struct FisProblem {
    systems: Vec<TunedSystem>,
}

impl FisProblem {
    /// The problem for `systems`, each named (for errors) and with the bounds
    /// of its range top if that is tuned. Every system needs one output, at least one rule,
    /// and a consequent 1..=n (n output sets) in every rule.
    pub fn new(systems: Vec<(String, Fis, Option<RangeBounds>)>) -> Result<Self, TuningError> {
        if systems.is_empty() {
            return Err(TuningError::EmptyBounds);
        }
        let systems = systems
            .into_iter()
            .map(|(name, fis, bounds)| tuned_system(name, fis.into_definition(), bounds))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { systems })
    }

    /// Number of variables: all rules, plus one per tuned range.
    pub fn dimension(&self) -> usize {
        self.rule_variables() + self.systems.iter().filter(|s| s.range.is_some()).count()
    }

    /// Number of rule variables (the first entries of the vector).
    pub fn rule_variables(&self) -> usize {
        self.systems.iter().map(|s| s.base.rules.len()).sum()
    }

    /// Number of rules and output sets of each system: its shape.
    pub fn shapes(&self) -> Vec<(usize, usize)> {
        self.systems
            .iter()
            .map(|s| (s.base.rules.len(), s.sets as usize))
            .collect()
    }

    /// Lower bounds: consequent 1, range ticks down to the lowest admissible top.
    pub fn lower_bounds(&self) -> Vec<i64> {
        let rules = self
            .systems
            .iter()
            .flat_map(|s| vec![1; s.base.rules.len()]);
        rules
            .chain(self.systems.iter().filter_map(|s| s.range.map(|r| r.min)))
            .collect()
    }

    /// Upper bounds: the number of output sets, range ticks up to the highest admissible top.
    pub fn upper_bounds(&self) -> Vec<i64> {
        let rules = self
            .systems
            .iter()
            .flat_map(|s| vec![s.sets; s.base.rules.len()]);
        rules
            .chain(self.systems.iter().filter_map(|s| s.range.map(|r| r.max)))
            .collect()
    }

    /// Pattern-search options: these bounds, an initial mesh of 2 (as the paper-shaped
    /// problems), scale 1 on the consequents and [`RANGE_TICKS_PER_UNIT`] on the ranges, and
    /// a mesh tolerance of one tick when ranges are tuned.
    pub fn search_options(&self) -> PatternSearchOptions {
        let mut options = PatternSearchOptions::new(self.lower_bounds(), self.upper_bounds());
        options.initial_mesh_size = 2;
        let rules = self.rule_variables();
        options.scale = (0..self.dimension())
            .map(|i| if i < rules { 1 } else { RANGE_TICKS_PER_UNIT })
            .collect();
        if self.dimension() > rules {
            options.mesh_tolerance = 1.0 / RANGE_TICKS_PER_UNIT as f64;
        }
        options
    }

    /// The start vector: the systems' own consequents and range ticks 0 (their own tops).
    pub fn start(&self) -> Vec<i64> {
        let rules = self
            .systems
            .iter()
            .flat_map(|s| s.base.rules.iter().map(|r| i64::from(r.consequents[0])));
        rules
            .chain(self.systems.iter().filter_map(|s| s.range.map(|_| 0)))
            .collect()
    }

    /// The output range `(lo, top)` of each system at `x` (its own range where not tuned).
    pub fn ranges(&self, x: &[i64]) -> Result<Vec<(f64, f64)>, TuningError> {
        self.check(x)?;
        let mut next = self.rule_variables();
        Ok(self
            .systems
            .iter()
            .map(|s| {
                let (lo, top) = s.base.outputs[0].range;
                match s.range {
                    Some(r) => {
                        next += 1;
                        (lo, r.start + x[next - 1] as f64 * r.resolution)
                    }
                    None => (lo, top),
                }
            })
            .collect())
    }

    /// The systems that `x` stands for: each start system with the consequents and range
    /// top of `x`. Rejects a wrong length or a value outside the bounds.
    pub fn decode(&self, x: &[i64]) -> Result<Vec<Fis>, TuningError> {
        let ranges = self.ranges(x)?;
        let mut offset = 0;
        let mut out = Vec::with_capacity(self.systems.len());
        for (s, &(_, top)) in self.systems.iter().zip(&ranges) {
            let mut def = s.base.clone();
            for (rule, &c) in def.rules.iter_mut().zip(&x[offset..]) {
                // Checked against 1..=sets, which came from a usize: the narrowing is exact.
                rule.consequents[0] = c as i32;
            }
            offset += s.base.rules.len();
            if s.range.is_some() {
                def = with_output_top(&def, 0, top)?;
            }
            out.push(Fis::new(def)?);
        }
        Ok(out)
    }

    /// Checks the length of `x` and that every entry is inside its bounds.
    fn check(&self, x: &[i64]) -> Result<(), TuningError> {
        let (lower, upper) = (self.lower_bounds(), self.upper_bounds());
        if x.len() != lower.len() {
            return Err(TuningError::StartLengthMismatch {
                expected: lower.len(),
                got: x.len(),
            });
        }
        for (index, ((&value, &lo), &up)) in x.iter().zip(&lower).zip(&upper).enumerate() {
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
}

/// Validates one system and makes its variables.
fn tuned_system(
    name: String,
    base: FisDefinition,
    bounds: Option<RangeBounds>,
) -> Result<TunedSystem, TuningError> {
    let shape = |reason: String| TuningError::SystemShape {
        system: name.clone(),
        reason,
    };
    if base.outputs.len() != 1 {
        return Err(shape(format!(
            "has {} outputs; a tuned system needs exactly one",
            base.outputs.len()
        )));
    }
    let sets = base.outputs[0].mfs.len();
    if base.rules.is_empty() || sets == 0 {
        return Err(shape("needs at least one rule and one output set".into()));
    }
    for (k, rule) in base.rules.iter().enumerate() {
        let c = rule.consequents.first().copied().unwrap_or(0);
        if !(1..=sets as i32).contains(&c) {
            return Err(shape(format!(
                "rule {} has consequent {c}; every rule needs one of the {sets} output sets \
                 (1..={sets}), not 0 (none) or a NOT",
                k + 1
            )));
        }
    }
    let range = bounds
        .map(|b| range_variable(&name, base.outputs[0].range, b))
        .transpose()?;
    Ok(TunedSystem {
        sets: sets as i64,
        base,
        range,
    })
}

/// The grid of a tuned range top: from the system's own top, in ticks of `unit / 8`,
/// within the bounds and above the range's lower end.
fn range_variable(
    name: &str,
    (lo, top): (f64, f64),
    b: RangeBounds,
) -> Result<RangeVariable, TuningError> {
    let bad = |reason: String| TuningError::RangeBounds {
        system: name.to_string(),
        reason,
    };
    if !(b.lower.is_finite() && b.upper.is_finite() && b.lower <= b.upper) {
        return Err(bad(format!(
            "bounds [{}, {}] must be finite with lower ≤ upper",
            b.lower, b.upper
        )));
    }
    if !(b.unit.is_finite() && b.unit > 0.0) {
        return Err(bad(format!("unit step {} must be finite and > 0", b.unit)));
    }
    // A tolerance of a millionth of a tick keeps grid points that rounding puts a hair off.
    let slack = 1e-6;
    if top < b.lower * (1.0 - 1e-12) || top > b.upper * (1.0 + 1e-12) {
        return Err(bad(format!(
            "the system's own range top {top} is outside the bounds [{}, {}]",
            b.lower, b.upper
        )));
    }
    let resolution = b.unit / RANGE_TICKS_PER_UNIT as f64;
    let floor = b.lower.max(lo + resolution);
    let min = ((floor - top) / resolution - slack).ceil() as i64;
    let max = ((b.upper - top) / resolution + slack).floor() as i64;
    Ok(RangeVariable {
        start: top,
        resolution,
        min: min.min(0),
        max: max.max(0),
    })
}
