//! The data side of closed-loop figures: rows in a time window, min/max decimation,
//! y ranges and tick labels.

use stewart_runtime::trajectory::Row;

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

/// Tick label with as many decimals as the axis span needs.
pub(super) fn tick_label(v: f64, span: f64) -> String {
    let magnitude = span.abs().max(f64::MIN_POSITIVE);
    if !(1e-3..1e5).contains(&magnitude) {
        return format!("{v:.2e}");
    }
    let decimals = (-(magnitude / 8.0).log10().floor()).clamp(0.0, 6.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        format!("{:.decimals$}", 0.0)
    } else {
        s
    }
}

/// Padded finite (min, max) over the series and the ±limit lines when the data come
/// within half of the limit.
pub(super) fn y_range(series: &[Vec<(f64, f64)>], limit: Option<f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in series.iter().flatten() {
        lo = lo.min(p.1);
        hi = hi.max(p.1);
    }
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if let Some(l) = limit {
        if lo.abs().max(hi.abs()) > 0.5 * l {
            lo = lo.min(-l);
            hi = hi.max(l);
        }
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.05 * span
    } else {
        (0.05 * lo.abs()).max(1e-9_f64)
    };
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
    fn tick_labels_follow_span() {
        assert_eq!(tick_label(0.25, 0.05), "0.250");
        assert_eq!(tick_label(-100.0, 200.0), "-100");
        assert_eq!(tick_label(-0.0001, 0.1), "0.00");
        assert_eq!(tick_label(2e-5, 1e-4), "2.00e-5");
    }

    #[test]
    fn y_range_includes_limits_only_near_saturation() {
        let far = vec![vec![(0.0, -10.0), (1.0, 20.0)]];
        let (lo, hi) = y_range(&far, Some(100.0));
        assert!((lo - -11.5).abs() < 1e-12 && (hi - 21.5).abs() < 1e-12);
        let near = vec![vec![(0.0, -60.0), (1.0, 20.0)]];
        let (lo, hi) = y_range(&near, Some(100.0));
        assert!((lo - -110.0).abs() < 1e-12 && (hi - 110.0).abs() < 1e-12);
    }
}
