//! Statistics of Monte Carlo draws: per scenario × controller, and paired between controllers.

/// Summary statistics of a sample (NaN-free; an empty sample gives NaNs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Statistics {
    /// Sample size.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1 in the denominator; 0 for one value).
    pub std: f64,
    /// Median (linear interpolation between order statistics).
    pub p50: f64,
    /// 95th percentile (linear interpolation, as R's type 7 and numpy's default).
    pub p95: f64,
    /// Largest value.
    pub max: f64,
}

/// The statistics of `values` (every value finite).
pub fn statistics(values: &[f64]) -> Statistics {
    let n = values.len();
    if n == 0 {
        return Statistics {
            n,
            mean: f64::NAN,
            std: f64::NAN,
            p50: f64::NAN,
            p95: f64::NAN,
            max: f64::NAN,
        };
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mean = values.iter().sum::<f64>() / n as f64;
    let std = if n > 1 {
        (values.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    Statistics {
        n,
        mean,
        std,
        p50: quantile(&sorted, 0.5),
        p95: quantile(&sorted, 0.95),
        max: sorted[n - 1],
    }
}

/// The p-quantile of sorted values by linear interpolation between order statistics.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = p * (n - 1) as f64;
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

/// The 0.975 quantile of Student's t with 1…30 degrees of freedom.
const T_975: [f64; 30] = [
    12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004, 2.262157,
    2.228139, 2.200985, 2.178813, 2.160369, 2.144787, 2.131450, 2.119905, 2.109816, 2.100922,
    2.093024, 2.085963, 2.079614, 2.073873, 2.068658, 2.063899, 2.059539, 2.055529, 2.051831,
    2.048407, 2.045230, 2.042272,
];

/// The 0.975 quantile of Student's t with `dof` degrees of freedom: tabulated up to 30, a
/// Cornish–Fisher expansion (to within 1e-5) beyond.
pub(crate) fn t_975(dof: usize) -> f64 {
    match dof {
        0 => f64::NAN,
        1..=30 => T_975[dof - 1],
        _ => {
            let z: f64 = 1.959_963_984_540_054;
            let v = dof as f64;
            let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
            z + (z3 + z) / (4.0 * v)
                + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * v * v)
                + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * v * v * v)
        }
    }
}

/// Paired comparison of two controllers over the draws both completed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Paired {
    /// Draws in which both completed.
    pub n: usize,
    /// Share of those draws in which A's J is below B's.
    pub a_better: f64,
    /// Mean of J_A − J_B.
    pub mean_diff: f64,
    /// Median of J_A − J_B (robust to the few draws in which one controller runs away).
    pub median_diff: f64,
    /// 95 % confidence interval of the mean difference (t interval), low end.
    pub ci_low: f64,
    /// High end of the interval.
    pub ci_high: f64,
}

/// Pairs `a[i]` with `b[i]` (NaN: the draw failed and is left out).
pub fn paired(a: &[f64], b: &[f64]) -> Paired {
    let d: Vec<(f64, bool)> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| (x - y, x < y))
        .collect();
    let n = d.len();
    let diffs: Vec<f64> = d.iter().map(|p| p.0).collect();
    let s = statistics(&diffs);
    let half = if n > 1 {
        t_975(n - 1) * s.std / (n as f64).sqrt()
    } else {
        f64::NAN
    };
    Paired {
        n,
        a_better: if n == 0 {
            f64::NAN
        } else {
            d.iter().filter(|p| p.1).count() as f64 / n as f64
        },
        mean_diff: s.mean,
        median_diff: s.p50,
        ci_low: s.mean - half,
        ci_high: s.mean + half,
    }
}

/// A completed draw is a *runaway* if its RMS e xyz after the settle time is above this, m
/// (docs/monte-carlo.md: "completed, but RMS e xyz after 1 s above 100 mm or J above 500").
pub const RUNAWAY_RMS_E_XYZ: f64 = 0.1;
/// … or if its cost J is above this.
pub const RUNAWAY_J: f64 = 500.0;

/// Whether a completed draw with cost `cost` and RMS e xyz (after the settle time, m)
/// `rms_e_xyz` ran away: it completed, but far from the reference. Runaways stay in the
/// statistics; they are counted beside them.
pub fn is_runaway(cost: f64, rms_e_xyz: f64) -> bool {
    cost > RUNAWAY_J || rms_e_xyz > RUNAWAY_RMS_E_XYZ
}

/// The failed draws named in a failure summary; the others are counted.
pub const FAILURES_NAMED: usize = 5;

/// The kind of a failure's reason, what failures are counted by: the text before its first
/// `:` (`safety stop`, `end stop`, …) without a trailing ` at t = … s`, or the whole reason if
/// it has no `:`; a part that only says what failed (`controller failed at t = 0.1 s: …`)
/// keeps the next part, the cause (`controller failed: non-finite command given to the
/// controller`). Numbers in it become `…`.
pub fn failure_kind(reason: &str) -> String {
    let (head, rest) = match reason.split_once(':') {
        Some((h, r)) => (h, Some(r)),
        None => (reason, None),
    };
    let head = kind_part(head);
    match rest {
        Some(rest) if head.ends_with("failed") && !rest.trim().is_empty() => {
            let cause = rest.split_once(':').map_or(rest, |(c, _)| c);
            format!("{head}: {}", kind_part(cause))
        }
        _ => head,
    }
}

/// One part of a reason as [`failure_kind`] keeps it: without ` at t = …`, numbers as `…`.
fn kind_part(part: &str) -> String {
    let head = part.split(" at t = ").next().unwrap_or(part).trim();
    let chars: Vec<char> = head.chars().collect();
    let starts_number = |i: usize| {
        let c = chars[i];
        let next_digit = chars.get(i + 1).is_some_and(char::is_ascii_digit);
        // Digits inside a word (`alpha-2`, `x2`) are part of its name.
        let word_before = i > 0
            && (chars[i - 1].is_alphanumeric()
                || chars[i - 1] == '_'
                || chars[i - 1] == '-' && i > 1 && chars[i - 2].is_alphanumeric());
        c.is_ascii_digit() && !word_before || (c == '-' || c == '.') && next_digit && !word_before
    };
    let mut out = String::new();
    let mut i = 0;
    while i < chars.len() {
        if starts_number(i) {
            i += 1;
            while i < chars.len() {
                let c = chars[i];
                let exponent = (c == 'e' || c == 'E')
                    && chars
                        .get(i + 1)
                        .is_some_and(|n| n.is_ascii_digit() || *n == '-' || *n == '+');
                let sign_of_exponent = (c == '-' || c == '+') && matches!(chars[i - 1], 'e' | 'E');
                if c.is_ascii_digit() || c == '.' || exponent || sign_of_exponent {
                    i += 1;
                } else {
                    break;
                }
            }
            out.push('…');
        } else {
            out.push(chars[i]);
            i += 1;
        }
    }
    out
}

/// The failed draws of a Monte Carlo: how many, how many of each [`failure_kind`] (in the
/// order the kinds first occur) and the first [`FAILURES_NAMED`] of them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Failures {
    /// Failed draws.
    pub total: u64,
    /// (kind, draws) in the order the kinds first occur.
    pub by_kind: Vec<(String, u64)>,
    /// (scenario, controller, draw, reason) of the first failed draws, at most
    /// [`FAILURES_NAMED`].
    pub first: Vec<(String, String, u64, String)>,
}

impl Failures {
    /// Counts one failed draw.
    pub fn push(&mut self, scenario: &str, controller: &str, draw: u64, reason: &str) {
        self.total += 1;
        let kind = failure_kind(reason);
        match self.by_kind.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, n)) => *n += 1,
            None => self.by_kind.push((kind, 1)),
        }
        if self.first.len() < FAILURES_NAMED {
            self.first.push((
                scenario.to_string(),
                controller.to_string(),
                draw,
                reason.to_string(),
            ));
        }
    }

    /// The kinds, most draws first (ties in the order they first occur).
    pub fn ranked(&self) -> Vec<(String, u64)> {
        let mut kinds = self.by_kind.clone();
        kinds.sort_by_key(|k| std::cmp::Reverse(k.1));
        kinds
    }

    /// The failed draws not named in [`Failures::first`].
    pub fn unnamed(&self) -> u64 {
        self.total - self.first.len() as u64
    }

    /// The summary as plain lines for the terminal: the count by kind, the first draws by
    /// name and how many more `csv` holds. No lines without failures.
    pub fn lines(&self, ran: u64, csv: &str) -> Vec<String> {
        if self.total == 0 {
            return Vec::new();
        }
        let width = self.total.to_string().len();
        let mut lines = vec![format!("{} of {ran} draws failed, by reason:", self.total)];
        for (kind, n) in self.ranked() {
            lines.push(format!("  {n:>width$}  {kind}"));
        }
        lines.push("first failed draws:".to_string());
        for (s, c, d, reason) in &self.first {
            lines.push(format!("  {s}/{c}/draw {d}: {reason}"));
        }
        if self.unnamed() > 0 {
            lines.push(format!("  {} more in {csv}", self.unnamed()));
        }
        lines
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failure_kinds_drop_the_numbers_and_the_detail() {
        let cases = [
            (
                "safety stop: z at 0.3500012 m, outside [0.15, 0.35] m, t = 2.31 s",
                "safety stop",
            ),
            ("end stop: leg 3 at 0.4500123 m, t = 2.31 s", "end stop"),
            (
                "state estimator failed at t = 1.234 s: forward kinematics did not converge",
                "state estimator failed: forward kinematics did not converge",
            ),
            (
                "plant failed at t = 0.107 s: derivative component 6 is not finite (NaN) at t = 0.1075",
                "plant failed: derivative component … is not finite (NaN)",
            ),
            (
                "controller failed at t = 0.106 s: pd: gain 3 is 1e-3",
                "controller failed: pd",
            ),
            (
                "non-finite values in 12 of 500 rows",
                "non-finite values in … of … rows",
            ),
            (
                "the partial cost J = 1.5e3 exceeded its bound 500",
                "the partial cost J = … exceeded its bound …",
            ),
            ("interrupted by SIGINT", "interrupted by SIGINT"),
            ("draw 3: plant.mass must be positive", "draw …"),
            ("non-finite alpha-2 value", "non-finite alpha-2 value"),
        ];
        for (reason, kind) in cases {
            assert_eq!(failure_kind(reason), kind, "{reason}");
        }
    }

    #[test]
    fn failures_are_counted_by_kind_and_the_first_named() {
        let mut f = Failures::default();
        for d in 0..7 {
            let reason = if d % 3 == 0 {
                format!("end stop: leg {d} at 0.45 m, t = {d}.5 s")
            } else {
                format!("safety stop: x at 0.{d} m, outside [-0.1, 0.1] m, t = 1 s")
            };
            f.push("rot", "SMC", d, &reason);
        }
        assert_eq!(f.total, 7);
        assert_eq!(
            f.by_kind,
            vec![("end stop".to_string(), 3), ("safety stop".to_string(), 4)]
        );
        assert_eq!(f.ranked()[0], ("safety stop".to_string(), 4));
        assert_eq!(f.first.len(), FAILURES_NAMED);
        assert_eq!(f.unnamed(), 2);
        let lines = f.lines(20, "out/montecarlo.csv");
        assert_eq!(lines[0], "7 of 20 draws failed, by reason:");
        assert_eq!(lines[1], "  4  safety stop");
        assert_eq!(lines[2], "  3  end stop");
        assert_eq!(lines.last().unwrap(), "  2 more in out/montecarlo.csv");
    }

    #[test]
    fn a_runaway_is_far_from_the_reference_or_costly() {
        assert!(!is_runaway(499.0, 0.099));
        assert!(is_runaway(501.0, 0.0));
        assert!(is_runaway(1.0, 0.101));
    }

    #[test]
    fn statistics_of_a_known_sample() {
        let s = statistics(&[4.0, 1.0, 3.0, 2.0, 5.0]);
        assert_eq!(s.mean, 3.0);
        assert!((s.std - 2.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(s.p50, 3.0);
        assert!((s.p95 - 4.8).abs() < 1e-12);
        assert_eq!(s.max, 5.0);
    }

    /// P(0 ≤ T ≤ t) / P(T ≥ 0) for Student's t by Simpson's rule over u = atan(t), where the
    /// unnormalised density (1 + t²/ν)^(−(ν+1)/2) dt becomes bounded.
    fn t_central_share(dof: usize, t: f64) -> f64 {
        let v = dof as f64;
        let g = |u: f64| {
            let c = u.cos();
            if c <= 0.0 {
                return if dof == 1 { 1.0 } else { 0.0 };
            }
            (1.0 + u.tan().powi(2) / v).powf(-(v + 1.0) / 2.0) / (c * c)
        };
        let simpson = |a: f64, b: f64| {
            let n = 20_000;
            let h = (b - a) / n as f64;
            let mut s = g(a) + g(b);
            for k in 1..n {
                s += g(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
            }
            s * h / 3.0
        };
        simpson(0.0, t.atan()) / simpson(0.0, std::f64::consts::FRAC_PI_2)
    }

    #[test]
    fn the_t_quantile_leaves_two_and_a_half_percent_in_each_tail() {
        for dof in [1, 2, 3, 5, 10, 29, 30, 31, 45, 99, 500] {
            let share = t_central_share(dof, t_975(dof));
            assert!((share - 0.95).abs() < 2e-6, "dof {dof}: {share}");
        }
    }

    #[test]
    fn pairs_skip_failed_draws() {
        let p = paired(&[1.0, 2.0, f64::NAN, 4.0], &[2.0, 1.0, 0.0, 5.0]);
        assert_eq!(p.n, 3);
        assert!((p.a_better - 2.0 / 3.0).abs() < 1e-15);
        assert!((p.mean_diff - (-1.0 / 3.0)).abs() < 1e-15);
        assert_eq!(p.median_diff, -1.0);
        assert!(p.ci_low < p.mean_diff && p.mean_diff < p.ci_high);
    }
}
