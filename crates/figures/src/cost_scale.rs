//! The scale of a cost axis: logarithmic when the costs span a wide ratio, and the labels of
//! its ticks.

/// The padded decades [log10 lo − pad, log10 hi + pad] (pad = 4 % of the span) of costs in
/// [lo, hi] when they are all positive and finite and hi/lo exceeds `ratio`; `None` otherwise
/// (a cost of 0 or below, or a narrow span, is drawn on a linear axis).
pub(crate) fn log_decades(lo: f64, hi: f64, ratio: f64) -> Option<(f64, f64)> {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi / lo > ratio) {
        return None;
    }
    let (a, b) = (lo.log10(), hi.log10());
    let pad = 0.04 * (b - a);
    Some((a - pad, b + pad))
}

/// A cost tick label: three significant digits.
pub(crate) fn format_cost(v: f64) -> String {
    if (0.01..1e4).contains(&v) {
        let decimals = (2 - v.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.2e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wide_positive_spans_are_logarithmic() {
        let (a, b) = log_decades(1.0, 1000.0, 20.0).unwrap();
        assert!((a - -0.12).abs() < 1e-12 && (b - 3.12).abs() < 1e-12);
        assert_eq!(log_decades(1.0, 10.0, 20.0), None);
        assert_eq!(log_decades(0.0, 1000.0, 20.0), None);
        assert_eq!(log_decades(-1.0, 1000.0, 20.0), None);
        assert_eq!(log_decades(1.0, f64::INFINITY, 20.0), None);
        assert_eq!(format_cost(1.234), "1.23");
        assert_eq!(format_cost(200.0), "200");
        assert_eq!(format_cost(0.005), "5.00e-3");
    }
}
