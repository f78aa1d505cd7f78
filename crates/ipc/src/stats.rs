//! Latency and jitter statistics of a realtime run (SPEC §7): percentiles and counts,
//! written to `latency.csv` and printed.

use std::io::Write;
use std::path::{Path, PathBuf};

pub use stewart_sim::run_dir::{LATENCY_CSV, LATENCY_HISTOGRAM_CSV as HISTOGRAM_CSV};

/// Largest statistics file [`RealtimeStats::read_dir`] reads (a few hundred bytes are written).
const MAX_STATS_BYTES: u64 = 64 * 1024;

/// A statistics file that does not read back as the plant writes it.
#[derive(Debug, thiserror::Error)]
#[error("{}{}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct StatsFileError {
    /// The file.
    pub path: PathBuf,
    /// Its line, 1-based, if one is to blame.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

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

    /// Reads `latency_histogram.csv` as [`Self::write_csv`] writes it: [`Self::BINS`] rows
    /// whose edges are those of [`Self::edges`]. An absent file is an empty histogram.
    pub fn read_csv(path: &Path) -> Result<Histogram, StatsFileError> {
        let Some(text) = read_small(path)? else {
            return Ok(Histogram::default());
        };
        let err = |line: usize, message: String| StatsFileError {
            path: path.to_path_buf(),
            line: Some(line),
            message,
        };
        let mut counts = Vec::with_capacity(Self::BINS);
        for (i, line) in text.lines().enumerate().skip(1) {
            let fields: Vec<&str> = line.split(',').collect();
            let bin = counts.len();
            let (lo, hi) = Self::edges(bin.min(Self::BINS - 1));
            let edges = [format!("{lo:.3}"), format!("{hi:.3}")];
            let count = match fields.as_slice() {
                [l, h, c] if bin < Self::BINS && *l == edges[0] && *h == edges[1] => {
                    c.parse::<u64>().ok()
                }
                _ => None,
            };
            let Some(count) = count else {
                return Err(err(
                    i + 1,
                    format!("not bin {bin} `{},{},count`: {line:?}", edges[0], edges[1]),
                ));
            };
            counts.push(count);
        }
        if counts.len() != Self::BINS {
            return Err(err(
                counts.len() + 2,
                format!(
                    "{} bins where the plant writes {}",
                    counts.len(),
                    Self::BINS
                ),
            ));
        }
        Ok(Histogram { counts })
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

    /// Sets the statistic `name` of [`Self::rows`] to `value`; false for an unknown name or a
    /// count that is not a whole number ≥ 0.
    fn set(&mut self, name: &str, value: f64) -> bool {
        let count =
            (value >= 0.0 && value.fract() == 0.0 && value < 2f64.powi(63)).then_some(value as u64);
        let us = value.is_finite().then_some(value);
        let slot = match name {
            "steps" => &mut self.steps,
            "on_time" => &mut self.on_time,
            "late" => &mut self.late,
            "missing" => &mut self.missing,
            "fallback_steps" => &mut self.fallback_steps,
            "missed_deadlines" => &mut self.missed_deadlines,
            "longest_missed_run" => &mut self.longest_missed_run,
            "latency_count" => {
                return count
                    .and_then(|c| usize::try_from(c).ok())
                    .map(|c| self.latency.count = c)
                    .is_some();
            }
            _ => {
                let field = match name {
                    "latency_p50_us" => &mut self.latency.p50,
                    "latency_p99_us" => &mut self.latency.p99,
                    "latency_p99_9_us" => &mut self.latency.p999,
                    "latency_max_us" => &mut self.latency.max,
                    "jitter_p50_us" => &mut self.jitter.p50,
                    "jitter_p99_us" => &mut self.jitter.p99,
                    "jitter_p99_9_us" => &mut self.jitter.p999,
                    "jitter_max_us" => &mut self.jitter.max,
                    _ => return false,
                };
                return us.map(|v| *field = v).is_some();
            }
        };
        count.map(|c| *slot = c).is_some()
    }

    /// Reads back the statistics a realtime plant wrote into `dir` ([`LATENCY_CSV`] and
    /// [`HISTOGRAM_CSV`]), as written: durations to the nanosecond. `None` when the plant
    /// wrote none (a lockstep run). The file holds no jitter count: `jitter.count` is 0.
    pub fn read_dir(dir: &Path) -> Result<Option<RealtimeStats>, StatsFileError> {
        let path = dir.join(LATENCY_CSV);
        let Some(text) = read_small(&path)? else {
            return Ok(None);
        };
        let err = |line: Option<usize>, message: String| StatsFileError {
            path: path.clone(),
            line,
            message,
        };
        let mut lines = text.lines().enumerate();
        match lines.next() {
            Some((_, "metric,value")) => {}
            _ => return Err(err(Some(1), "the header is not `metric,value`".into())),
        }
        let mut stats = RealtimeStats::default();
        let mut seen = Vec::new();
        for (i, line) in lines {
            let parsed = line
                .split_once(',')
                .and_then(|(k, v)| Some((k, v.parse::<f64>().ok()?)));
            let Some((name, value)) = parsed else {
                return Err(err(Some(i + 1), format!("not `metric,value`: {line:?}")));
            };
            if seen.contains(&name) || !stats.set(name, value) {
                return Err(err(
                    Some(i + 1),
                    format!("`{name}` = {value} is not a statistic the plant writes once"),
                ));
            }
            seen.push(name);
        }
        let missing: Vec<&str> = stats
            .rows()
            .iter()
            .map(|(name, _)| *name)
            .filter(|name| !seen.contains(name))
            .collect();
        if !missing.is_empty() {
            return Err(err(None, format!("missing: {}", missing.join(", "))));
        }
        stats.latency_histogram = Histogram::read_csv(&dir.join(HISTOGRAM_CSV))?;
        Ok(Some(stats))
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

/// The text of a statistics file, `None` if there is none; larger than a plant writes, or
/// unreadable, is an error.
fn read_small(path: &Path) -> Result<Option<String>, StatsFileError> {
    let err = |message: String| StatsFileError {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(err(e.to_string())),
        Ok(m) if !m.is_file() => return Err(err("not a regular file".into())),
        Ok(m) if m.len() > MAX_STATS_BYTES => {
            return Err(err(format!("{} bytes, over {MAX_STATS_BYTES}", m.len())));
        }
        Ok(_) => {}
    }
    std::fs::read_to_string(path)
        .map(Some)
        .map_err(|e| err(e.to_string()))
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
    fn the_statistics_read_back_as_written() {
        let dir = tempfile::tempdir().unwrap();
        let mut latencies: Vec<f64> = (1..=2000).map(|i| 3.0 + f64::from(i) * 0.125).collect();
        let stats = RealtimeStats {
            steps: 2000,
            on_time: 1990,
            late: 7,
            missing: 3,
            fallback_steps: 2,
            missed_deadlines: 5,
            longest_missed_run: 2,
            latency_histogram: Histogram::of(&latencies),
            latency: Percentiles::of(&mut latencies),
            jitter: Percentiles::of(&mut [1.5, 2.25, 40.0]),
        };
        let mut f = std::fs::File::create(dir.path().join(LATENCY_CSV)).unwrap();
        stats.write_csv(&mut f).unwrap();
        let mut f = std::fs::File::create(dir.path().join(HISTOGRAM_CSV)).unwrap();
        stats.latency_histogram.write_csv(&mut f).unwrap();
        // latency.csv holds no jitter count: it reads back as 0.
        let mut expected = stats.clone();
        expected.jitter.count = 0;
        assert_eq!(RealtimeStats::read_dir(dir.path()).unwrap(), Some(expected));
        let empty = tempfile::tempdir().unwrap();
        assert_eq!(RealtimeStats::read_dir(empty.path()).unwrap(), None);
    }

    #[test]
    fn a_damaged_statistics_file_is_named_with_its_line() {
        let dir = tempfile::tempdir().unwrap();
        let stats = RealtimeStats::default();
        let mut text = Vec::new();
        stats.write_csv(&mut text).unwrap();
        let text = String::from_utf8(text).unwrap();
        let cases = [
            (text.replace("late,0", "late,x"), ":4: not `metric,value`"),
            (text.replace("late,0", "late,-1"), ":4: `late` = -1"),
            (text.replace("late,0", "steps,0"), ":4: `steps` = 0"),
            (text.replace("late,0\n", ""), ": missing: late"),
            (text.replace("metric,value", "a,b"), ":1: the header"),
        ];
        for (bad, expect) in cases {
            std::fs::write(dir.path().join(LATENCY_CSV), &bad).unwrap();
            let e = RealtimeStats::read_dir(dir.path()).unwrap_err().to_string();
            assert!(e.contains(&format!("{LATENCY_CSV}{expect}")), "{e}");
        }
        std::fs::write(dir.path().join(LATENCY_CSV), &text).unwrap();
        std::fs::write(
            dir.path().join(HISTOGRAM_CSV),
            "lo_us,hi_us,count\n1.000,1.259,3\n",
        )
        .unwrap();
        let e = RealtimeStats::read_dir(dir.path()).unwrap_err().to_string();
        assert!(e.contains("1 bins where the plant writes 60"), "{e}");
        std::fs::write(
            dir.path().join(HISTOGRAM_CSV),
            "lo_us,hi_us,count\n1.000,2.000,3\n",
        )
        .unwrap();
        let e = RealtimeStats::read_dir(dir.path()).unwrap_err().to_string();
        assert!(e.contains(":2: not bin 0 `1.000,1.259,count`"), "{e}");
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
