//! The data side of closed-loop figures: rows in a time window, min/max decimation,
//! y ranges, tick labels and the mesh drawn at the ticks.

use plotters::chart::ChartContext;
use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::{DrawingAreaErrorKind, DrawingBackend};
use stewart_sim::trajectory::Row;

use crate::style::{TextSizes, draw_mesh};

/// Min/max bucket decimation of `points` to at most `max_points` (≥ 2) finite points.
///
/// The index range is cut into `max_points / 2` equal buckets; each contributes its
/// minimum and maximum in time order, so every spike survives. Non-finite points are
/// dropped. Inputs already within the budget are returned unchanged (minus non-finite).
pub fn decimate_min_max(points: &[(f64, f64)], max_points: usize) -> Vec<(f64, f64)> {
    decimate_by(points.len(), |k| points[k], max_points)
}

pub(super) fn decimate_by(
    n: usize,
    get: impl Fn(usize) -> (f64, f64),
    max_points: usize,
) -> Vec<(f64, f64)> {
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let max_points = max_points.max(2);
    if n <= max_points {
        return (0..n).map(&get).filter(finite).collect();
    }
    let buckets = max_points / 2;
    let mut out = Vec::with_capacity(buckets * 2);
    for b in 0..buckets {
        let start = b * n / buckets;
        let end = (b + 1) * n / buckets;
        let mut lo: Option<(usize, (f64, f64))> = None;
        let mut hi: Option<(usize, (f64, f64))> = None;
        for k in start..end {
            let p = get(k);
            if !finite(&p) {
                continue;
            }
            if lo.is_none_or(|(_, q)| p.1 < q.1) {
                lo = Some((k, p));
            }
            if hi.is_none_or(|(_, q)| p.1 > q.1) {
                hi = Some((k, p));
            }
        }
        match (lo, hi) {
            (Some((kl, pl)), Some((kh, ph))) if kl != kh => {
                if kl < kh {
                    out.extend([pl, ph]);
                } else {
                    out.extend([ph, pl]);
                }
            }
            (Some((_, p)), _) => out.push(p),
            _ => {}
        }
    }
    out
}

/// The ticks of one axis: a round step, the axis range widened to whole steps (so both ends
/// carry a label) and the tick values, each an exact multiple of the step (so zero is 0,
/// never a rounding residue such as −1.7e−21).
#[derive(Clone, Debug, PartialEq)]
pub struct AxisTicks {
    /// Start of the axis, a multiple of `step`.
    pub start: f64,
    /// End of the axis, a multiple of `step`.
    pub end: f64,
    /// Distance between ticks: 1, 2 or 5 × 10^k.
    pub step: f64,
    /// The tick values from `start` to `end`.
    pub values: Vec<f64>,
}

impl AxisTicks {
    /// Ticks for data in [lo, hi] with at most about `max_ticks` (≥ 2) ticks. An empty or
    /// non-finite range becomes a small one around its finite end (or [0, 1]).
    pub fn new(lo: f64, hi: f64, max_ticks: usize) -> Self {
        let (lo, hi) = match (lo.is_finite(), hi.is_finite()) {
            (true, true) if hi > lo => (lo, hi),
            (true, true) => {
                let half = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
                (lo - half, lo + half)
            }
            _ => (0.0, 1.0),
        };
        let intervals = max_ticks.max(2) as f64 - 1.0;
        let raw = (hi - lo) / intervals;
        // m × 10^e, divided rather than multiplied for e < 0 so that 5e-6 is the double
        // nearest 5·10⁻⁶.
        let exponent = raw.log10().floor() as i32;
        let times_ten = |m: f64, e: i32| {
            if e >= 0 {
                m * 10f64.powi(e)
            } else {
                m / 10f64.powi(-e)
            }
        };
        let step = [1.0, 2.0, 5.0]
            .into_iter()
            .map(|m| times_ten(m, exponent))
            .find(|s| *s >= raw * (1.0 - 1e-9))
            .unwrap_or(times_ten(1.0, exponent + 1));
        // A tolerance keeps a bound that is a whole step up to rounding (9.999999999 s) on it.
        let first = (lo / step + 1e-6).floor();
        let last = (hi / step - 1e-6).ceil();
        let values: Vec<f64> = (0..=(last - first) as i64)
            .map(|k| (first + k as f64) * step)
            .collect();
        Self {
            start: first * step,
            end: last * step,
            step,
            values,
        }
    }

    /// Ticks for a time axis from t0 to t1 whose labels never crowd each other: the axis
    /// ends on a whole step, t1 itself when it is within 2 % of the span of one (a run that
    /// ends at 9.999 s ends at 10), else the next one up (a run stopped at 2.288 s ends at
    /// 2.5, so the stop is inside the chart and no "2.288" crowds "2.0"). The start is t0,
    /// moved onto a whole step within 2 % of the span; a start between whole steps is a tick
    /// of its own (labelled with the decimals it needs) only when it is at least
    /// [`Self::MIN_LABEL_GAP`] steps from the next one.
    pub fn spanning(t0: f64, t1: f64, max_ticks: usize) -> Self {
        let whole = Self::new(t0, t1, max_ticks);
        let step = whole.step;
        let span = (t1 - t0).max(0.0);
        let near = |t: f64| {
            let near = (t / step).round() * step;
            ((near - t).abs() <= 0.02 * span).then_some(near)
        };
        if !(t0.is_finite() && t1.is_finite() && t1 > t0) {
            return whole;
        }
        let start = near(t0).unwrap_or(t0);
        let end = near(t1).unwrap_or(whole.end);
        let mut values: Vec<f64> = whole
            .values
            .iter()
            .copied()
            .filter(|v| *v >= start - 1e-9 * step && *v <= end + 1e-9 * step)
            .collect();
        let far = values
            .iter()
            .all(|w| (w - start).abs() >= (Self::MIN_LABEL_GAP - 1e-9) * step);
        if far {
            values.insert(0, start);
        }
        Self {
            start,
            end,
            step,
            values,
        }
    }

    /// The least distance, in steps, between a time axis's start label and the next tick.
    pub const MIN_LABEL_GAP: f64 = 0.5;

    /// Light grid points: the multiples of a fifth of the step inside the axis that are not
    /// ticks.
    pub fn light_values(&self) -> Vec<f64> {
        let fifth = self.step / 5.0;
        let first = (self.start / fifth).ceil() as i64;
        let last = (self.end / fifth).floor() as i64;
        (first..=last)
            .filter(|k| k % 5 != 0)
            .map(|k| k as f64 * fifth)
            .filter(|v| self.values.iter().all(|t| (t - v).abs() > 1e-6 * self.step))
            .collect()
    }

    /// The label of tick value `v`: as many decimals as the step needs (a value within a
    /// millionth of a step of 0 is "0"); powers of ten for steps below 10⁻⁴ or values of 10⁶
    /// and more.
    pub fn label(&self, v: f64) -> String {
        let v = if v.abs() < 1e-6 * self.step { 0.0 } else { v };
        let step_exp = self.step.log10().floor();
        let biggest = self.start.abs().max(self.end.abs());
        if self.step < 1e-4 || biggest >= 1e6 {
            if v == 0.0 {
                return "0".to_string();
            }
            let digits = (v.abs().log10().floor() - step_exp).clamp(0.0, 6.0) as usize;
            return format!("{v:.digits$e}");
        }
        // An end tick between whole steps gets the decimals it needs, up to three more.
        let mut decimals = (-step_exp).max(0.0) as usize;
        let most = decimals + 3;
        while decimals < most && {
            let scaled = v * 10f64.powi(decimals as i32);
            (scaled - scaled.round()).abs() > 1e-6 * scaled.abs().max(1.0)
        } {
            decimals += 1;
        }
        format!("{v:.decimals$}")
    }
}

impl AxisTicks {
    /// A plotters coordinate over [start, end] whose grid lines and labels are these ticks.
    pub(crate) fn axis(&self) -> TickedAxis {
        TickedAxis {
            linear: (self.start..self.end).into(),
            ticks: self.values.clone(),
            light: self.light_values(),
        }
    }
}

/// A coordinate over [lo, hi] in decades (log10 of the data): ticks at 1, 2 and 5 × 10^k
/// within it (at the powers of ten alone when it spans more than three decades, at every
/// whole multiple of 10^k when it spans less than one), light points at the other whole
/// multiples of 10^k. Returns the ticks and the coordinate.
pub(crate) fn log_axis(lo: f64, hi: f64) -> (Vec<f64>, TickedAxis) {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() && hi > lo {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    let marks: &[f64] = if hi - lo > 3.0 {
        &[1.0]
    } else if hi - lo >= 1.0 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
    };
    let (mut ticks, mut light) = (Vec::new(), Vec::new());
    for k in (lo.floor() as i32)..=(hi.ceil() as i32) {
        for m in 1..10 {
            let v = (f64::from(m)).log10() + f64::from(k);
            if v < lo || v > hi {
                continue;
            }
            if marks.contains(&f64::from(m)) {
                ticks.push(v);
            } else {
                light.push(v);
            }
        }
    }
    let axis = TickedAxis {
        linear: (lo..hi).into(),
        ticks: ticks.clone(),
        light,
    };
    (ticks, axis)
}

/// A linear coordinate whose key points are exactly given ticks (bold grid lines and
/// labels) and the light points between them.
pub(crate) struct TickedAxis {
    linear: RangedCoordf64,
    ticks: Vec<f64>,
    light: Vec<f64>,
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.linear.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.linear.range()
    }
}

/// Draws the mesh of a chart over the axes of `x` and `y`: grid lines and labels at their
/// ticks, the axes described `x_desc` and `y_desc`, in the figures' style ([`draw_mesh`]).
pub(crate) fn draw_ticked_mesh<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<TickedAxis, TickedAxis>>,
    (x, y): (&AxisTicks, &AxisTicks),
    (x_desc, y_desc): (&str, &str),
    text: TextSizes,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let x_fmt = |v: &f64| x.label(*v);
    let y_fmt = |v: &f64| y.label(*v);
    draw_mesh(
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .x_labels(x.values.len())
            .x_label_formatter(&x_fmt)
            .y_desc(y_desc)
            .y_labels(y.values.len())
            .y_label_formatter(&y_fmt),
        text,
    )
}

/// The data range (min, max) over the series, widened to ±limit when one is given, then
/// padded by 3 % on each side; [0, 1] when no point is finite and there is no limit.
pub(super) fn data_range(series: &[Vec<(f64, f64)>], limit: Option<f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in series.iter().flatten() {
        lo = lo.min(p.1);
        hi = hi.max(p.1);
    }
    if let Some(l) = limit {
        lo = lo.min(-l);
        hi = hi.max(l);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = 0.03 * (hi - lo);
    (lo - pad, hi + pad)
}

/// The rows with t in `window` (rows are in time order), or all rows.
pub(super) fn windowed(rows: &[Row], window: Option<(f64, f64)>) -> &[Row] {
    match window {
        Some((a, b)) => {
            let start = rows.partition_point(|r| r.t < a);
            let end = rows.partition_point(|r| r.t <= b).max(start);
            &rows[start..end]
        }
        None => rows,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_spikes_order_and_budget() {
        let n = 10_000;
        let mut pts: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                let t = k as f64 * 1e-3;
                (t, (2.0 * t).sin())
            })
            .collect();
        pts[4321].1 = 50.0;
        pts[7777].1 = -30.0;
        pts[100].1 = f64::NAN;
        let d = decimate_min_max(&pts, 2000);
        assert!(d.len() <= 2000 && d.len() >= 1900, "len {}", d.len());
        assert!(d.contains(&pts[4321]) && d.contains(&pts[7777]));
        assert!(d.iter().all(|p| p.1.is_finite()));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "time order");
        // Every bucket keeps its extremes, so global extremes of the input survive.
        let (lo, hi) = d
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        assert_eq!((lo, hi), (-30.0, 50.0));
    }

    #[test]
    fn decimation_within_budget_is_identity_minus_non_finite() {
        let pts = vec![(0.0, 1.0), (1.0, f64::INFINITY), (2.0, 3.0)];
        assert_eq!(decimate_min_max(&pts, 10), vec![(0.0, 1.0), (2.0, 3.0)]);
    }

    #[test]
    fn ticks_are_whole_steps_and_reach_both_ends() {
        let t = AxisTicks::new(0.0, 9.999, 12);
        assert_eq!(t.step, 1.0);
        assert_eq!((t.start, t.end), (0.0, 10.0));
        assert_eq!(t.values.len(), 11);
        assert_eq!(t.label(*t.values.last().unwrap()), "10");
        // A near-zero lower bound: the zero tick is exactly 0 and prints as 0.
        let t = AxisTicks::new(-1.69e-21 - 0.0043, 0.0121, 7);
        assert_eq!(t.step, 0.005);
        assert!(t.values.contains(&0.0));
        assert_eq!(t.label(-1.69e-21), "0.000");
        assert_eq!(t.label(t.start), "-0.005");
        assert_eq!(t.label(t.end), "0.015");
        assert_eq!(AxisTicks::new(-100.0, 100.0, 7).label(-100.0), "-100");
        let tiny = AxisTicks::new(0.0, 3e-5, 7);
        assert_eq!(tiny.step, 5e-6);
        assert_eq!(tiny.label(2e-5), "2.0e-5");
        assert_eq!(AxisTicks::new(f64::NAN, 1.0, 5).values, [0.0, 0.5, 1.0]);
        assert_eq!(
            AxisTicks::new(0.0, 0.0, 5).values,
            [-1.0, -0.5, 0.0, 0.5, 1.0]
        );
        // A time axis keeps the span of the data and labels both of its ends.
        let t = AxisTicks::spanning(1.0, 9.999, 7);
        assert_eq!((t.start, t.end, t.step), (1.0, 10.0, 2.0));
        assert_eq!(t.values, [1.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        // An end between whole steps: the axis goes on to the next one.
        let t = AxisTicks::spanning(0.0, 9.5, 7);
        assert_eq!((t.end, t.step), (10.0, 2.0));
        assert_eq!(t.values, [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(t.label(10.0), "10");
        assert_eq!(t.label(8.0), "8");
        let light = t.light_values();
        assert_eq!(
            light.len(),
            26 - 6,
            "fifths of 2 s from 0 to 10 s, ticks left out"
        );
        for (got, want) in light.iter().zip([0.4, 0.8, 1.2, 1.6, 2.4]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        // The run of configs/hardware.toml stops at 2.288 s: its axis ends at 2.5, with no
        // "2.288" beside "2.0".
        let t = AxisTicks::spanning(0.0, 2.288, 7);
        assert_eq!(t.step, 0.5);
        assert_eq!((t.start, t.end), (0.0, 2.5));
        let labels: Vec<String> = t.values.iter().map(|v| t.label(*v)).collect();
        assert_eq!(labels, ["0.0", "0.5", "1.0", "1.5", "2.0", "2.5"]);
        // A start between whole steps is labelled only half a step or more from the next.
        let t = AxisTicks::spanning(1.0, 9.999, 7);
        assert_eq!(t.values, [1.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let t = AxisTicks::spanning(1.3, 9.999, 7);
        assert_eq!(t.start, 1.3);
        assert_eq!(
            t.values,
            [2.0, 4.0, 6.0, 8.0, 10.0],
            "1.3 is too close to 2"
        );
    }

    /// Over many spans: the axis holds the data, ends on a labelled whole step, and no two
    /// labels are closer than [`AxisTicks::MIN_LABEL_GAP`] steps.
    #[test]
    fn time_axis_labels_never_crowd() {
        for max_ticks in [7, 11, 12] {
            for i in 0..400 {
                let t0 = [0.0, 0.25, 1.0, 1.3][i % 4];
                let t1 = t0 + 0.05 + 0.0317 * i as f64;
                let t = AxisTicks::spanning(t0, t1, max_ticks);
                let span = t1 - t0;
                assert!(t.start <= t0 + 0.02 * span && t.end >= t1 - 0.02 * span);
                assert!(t.end < t1 + t.step, "{t0}..{t1}: {t:?}");
                assert_eq!(t.values.last(), Some(&t.end), "{t0}..{t1}: {t:?}");
                let k = t.end / t.step;
                assert!((k - k.round()).abs() < 1e-9, "{t0}..{t1}: {t:?}");
                for w in t.values.windows(2) {
                    assert!(
                        w[1] - w[0] >= (AxisTicks::MIN_LABEL_GAP - 1e-9) * t.step,
                        "{t0}..{t1}: {:?}",
                        t.values
                    );
                }
            }
        }
    }

    #[test]
    fn data_range_always_holds_the_limit() {
        let far = vec![vec![(0.0, -10.0), (1.0, 20.0)]];
        let (lo, hi) = data_range(&far, Some(100.0));
        assert!((lo - -106.0).abs() < 1e-12 && (hi - 106.0).abs() < 1e-12);
        let (lo, hi) = data_range(&far, None);
        assert!((lo - -10.9).abs() < 1e-12 && (hi - 20.9).abs() < 1e-12);
        assert_eq!(data_range(&[], None), (0.0, 1.0));
    }
}
