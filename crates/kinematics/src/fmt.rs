//! Numbers in messages: values a run computed (a leg length from a sensor's quantisation, a
//! residual) printed at their meaningful precision, six significant digits, not as the
//! shortest round trip of their binary noise (`0.37562199999999996` is `0.375622`).

/// `x` to six significant digits without trailing zeros: `0.375622`, `2.60295e-7`, `1250`;
/// plain decimals for 10⁻⁴ ≤ |x| < 10⁶, else `m.mmmmme±k`. Zero is `0`; non-finite values
/// print as Rust prints them (`inf`, `NaN`).
pub fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    // The exponent of x once rounded to six digits (999999.7 rounds to 1e6).
    let rounded: f64 = format!("{x:.5e}").parse().unwrap_or(x);
    let exponent = rounded.abs().log10().floor() as i32;
    if (-4..6).contains(&exponent) {
        let decimals = (5 - exponent).max(0) as usize;
        trim_zeros(format!("{rounded:.decimals$}"))
    } else {
        let text = format!("{rounded:.5e}");
        let (mantissa, power) = text.split_once('e').unwrap_or((&text, "0"));
        format!("{}e{power}", trim_zeros(mantissa.to_string()))
    }
}

/// `[a, b, …]` of [`num`] of each value.
pub fn nums(xs: &[f64]) -> String {
    let items: Vec<String> = xs.iter().map(|&x| num(x)).collect();
    format!("[{}]", items.join(", "))
}

/// Drops trailing zeros after a decimal point, and the point if nothing follows it.
fn trim_zeros(text: String) -> String {
    if !text.contains('.') {
        return text;
    }
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_significant_digits_without_noise_or_trailing_zeros() {
        assert_eq!(format!("{}", 0.37562199999999996), "0.37562199999999996");
        assert_eq!(num(0.37562199999999996), "0.375622");
        assert_eq!(num(2.6029511238090386e-7), "2.60295e-7");
        assert_eq!(num(0.246965), "0.246965");
        assert_eq!(num(0.25), "0.25");
        assert_eq!(num(-1250.0), "-1250");
        assert_eq!(num(123456789.0), "1.23457e8");
        assert_eq!(num(999999.7), "1e6");
        assert_eq!(num(0.00012345678), "0.000123457");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(f64::INFINITY), "inf");
        assert_eq!(num(f64::NAN), "NaN");
        assert_eq!(nums(&[0.1 + 0.2, 2.0]), "[0.3, 2]");
    }
}
