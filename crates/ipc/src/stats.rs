//! Latency and jitter statistics of a realtime run (SPEC §7): percentiles and counts,
//! written to `latency.csv` and printed.

use std::io::Write;

/// Percentiles of a sample of durations, in microseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Percentiles {
    /// Number of samples.
    pub count: usize,
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// 99.9th percentile.
    pub p999: f64,
    /// Largest sample.
    pub max: f64,
}

impl Percentiles {
    /// Nearest-rank percentiles of `samples` (sorted in place); all zero for no samples.
    pub fn of(samples: &mut [f64]) -> Self {
        if samples.is_empty() {
            return Self::default();
        }
        samples.sort_by(f64::total_cmp);
        let n = samples.len();
        // Nearest rank: the smallest value with at least p·n samples at or below it.
        let rank = |p: f64| samples[((p * n as f64).ceil() as usize).clamp(1, n) - 1];
        Self {
            count: n,
            p50: rank(0.50),
            p99: rank(0.99),
            p999: rank(0.999),
            max: samples[n - 1],
        }
    }
}

/// Bins of the latency histogram per decade.
pub const HISTOGRAM_BINS_PER_DECADE: usize = 10;

/// Decades of the latency histogram: 1 µs to 1 s (values outside go to the end bins).
pub const HISTOGRAM_DECADES: usize = 6;

/// A histogram of durations over log-spaced bins from 1 µs to 1 s, 10 per decade; the first
/// bin also counts shorter values, the last longer ones.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Histogram {
    /// Samples per bin.
    pub counts: Vec<u64>,
}

impl Histogram {
    /// Number of bins.
    pub const BINS: usize = HISTOGRAM_BINS_PER_DECADE * HISTOGRAM_DECADES;

    /// The histogram of `samples_us` (µs; non-finite values are left out).
    pub fn of(samples_us: &[f64]) -> Self {
        let mut counts = vec![0; Self::BINS];
        for &v in samples_us.iter().filter(|v| v.is_finite()) {
            let bin = (v.max(1.0).log10() * HISTOGRAM_BINS_PER_DECADE as f64).floor();
            counts[(bin as usize).min(Self::BINS - 1)] += 1;
        }
        Self { counts }
    }

    /// Lower and upper edge of bin `i`, µs.
    pub fn edges(i: usize) -> (f64, f64) {
        let d = HISTOGRAM_BINS_PER_DECADE as f64;
        (10f64.powf(i as f64 / d), 10f64.powf((i + 1) as f64 / d))
    }

    /// Writes `latency_histogram.csv`: `lo_us,hi_us,count`, one row per bin.
    pub fn write_csv<W: Write>(&self, out: &mut W) -> std::io::Result<()> {
        writeln!(out, "lo_us,hi_us,count")?;
        for (i, c) in self.counts.iter().enumerate() {
            let (lo, hi) = Self::edges(i);
            writeln!(out, "{lo:.3},{hi:.3},{c}")?;
        }
        Ok(())
    }
}

/// Everything the realtime plant reports about a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RealtimeStats {
    /// Control steps run.
    pub steps: u64,
    /// Steps whose own command arrived before it was applied.
    pub on_time: u64,
    /// Commands that arrived after their step had been applied with an older one.
    pub late: u64,
    /// Steps for which no command ever arrived.
    pub missing: u64,
    /// Steps that ran the fallback because the newest command was older than `command_timeout`.
    pub fallback_steps: u64,
    /// Ticks whose work ended after the next tick's deadline.
    pub missed_deadlines: u64,
    /// The longest run of consecutive ticks that missed their deadline.
    pub longest_missed_run: u64,
    /// State published → command received, µs.
    pub latency: Percentiles,
    /// Tick wake-up minus its deadline, µs.
    pub jitter: Percentiles,
    /// Histogram of the latencies kept (all of them up to 2¹⁸, then a uniform subset).
    pub latency_histogram: Histogram,
}

impl RealtimeStats {
    /// The rows of `latency.csv`: `metric,value`.
    pub fn rows(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("steps", self.steps as f64),
            ("on_time", self.on_time as f64),
            ("late", self.late as f64),
            ("missing", self.missing as f64),
            ("fallback_steps", self.fallback_steps as f64),
            ("missed_deadlines", self.missed_deadlines as f64),
            ("longest_missed_run", self.longest_missed_run as f64),
            ("latency_count", self.latency.count as f64),
            ("latency_p50_us", self.latency.p50),
            ("latency_p99_us", self.latency.p99),
            ("latency_p99_9_us", self.latency.p999),
            ("latency_max_us", self.latency.max),
            ("jitter_p50_us", self.jitter.p50),
            ("jitter_p99_us", self.jitter.p99),
            ("jitter_p99_9_us", self.jitter.p999),
            ("jitter_max_us", self.jitter.max),
        ]
    }

    /// Writes `latency.csv`.
    pub fn write_csv<W: Write>(&self, out: &mut W) -> std::io::Result<()> {
        writeln!(out, "metric,value")?;
        for (name, value) in self.rows() {
            // Nanosecond resolution is all the clock gives.
            writeln!(out, "{name},{}", (value * 1e3).round() / 1e3)?;
        }
        Ok(())
    }

    /// A human summary of the run, a few lines.
    pub fn summary(&self) -> String {
        format!(
            "realtime: {} steps, {} on time, {} late, {} missing, {} fallback steps, {} missed deadlines \
             (longest run {})\n\
             latency (state -> command) us: p50 {:.1}  p99 {:.1}  p99.9 {:.1}  max {:.1}  (n = {})\n\
             jitter (wake-up - deadline) us: p50 {:.1}  p99 {:.1}  p99.9 {:.1}  max {:.1}",
            self.steps,
            self.on_time,
            self.late,
            self.missing,
            self.fallback_steps,
            self.missed_deadlines,
            self.longest_missed_run,
            self.latency.p50,
            self.latency.p99,
            self.latency.p999,
            self.latency.max,
            self.latency.count,
            self.jitter.p50,
            self.jitter.p99,
            self.jitter.p999,
            self.jitter.max,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles_of_1_to_1000() {
        let mut v: Vec<f64> = (1..=1000).rev().map(f64::from).collect();
        let p = Percentiles::of(&mut v);
        assert_eq!(p.count, 1000);
        assert_eq!(p.p50, 500.0);
        assert_eq!(p.p99, 990.0);
        assert_eq!(p.p999, 999.0);
        assert_eq!(p.max, 1000.0);
    }

    #[test]
    fn percentiles_of_small_and_empty_samples() {
        assert_eq!(Percentiles::of(&mut []), Percentiles::default());
        let p = Percentiles::of(&mut [3.0, 1.0]);
        assert_eq!((p.p50, p.p99, p.max), (1.0, 3.0, 3.0));
    }

    #[test]
    fn latency_csv_has_every_metric_once() {
        let stats = RealtimeStats {
            steps: 10,
            late: 2,
            latency: Percentiles::of(&mut [5.0, 7.0]),
            ..Default::default()
        };
        let mut out = Vec::new();
        stats.write_csv(&mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "metric,value");
        assert_eq!(lines.len(), 1 + stats.rows().len());
        assert!(lines.contains(&"steps,10"));
        assert!(lines.contains(&"late,2"));
        assert!(lines.contains(&"latency_p99_us,7"));
    }
}
