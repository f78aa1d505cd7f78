//! Recordings of a run for the viewers robotics people use (SPEC §16).
//!
//! [`Recording::from_run`] reads a run folder (its `trajectory.csv`, `config.toml` and
//! `PARTIAL`, and `latency.csv` / `latency_histogram.csv` of a realtime run) into one
//! format-neutral description: the platform's pose and reference per logged row, the six legs
//! with the force each carries, the signal groups with their units, the config text and the
//! stop event. Two encoders read it:
//! - [`mcap::write_mcap`] writes MCAP with Foxglove's well-known JSON schemas, so Foxglove
//!   shows the scene with no layout of ours;
//! - the Python package's `stewart.record` hands the same arrays to Rerun's SDK (`.rrd`).
//!
//! Both encoders draw the same scene: the scene's geometry ([`scene`]) is computed here once.

pub mod mcap;
pub mod scene;

use std::path::{Path, PathBuf};
use stewart_sim::log_reader::TrajectoryReader;
use stewart_sim::run_dir;
use stewart_sim::trajectory::Row;

/// Most rows a recording holds (a longer log is recorded with `every` > 1).
pub const MAX_RECORDED_ROWS: usize = 1_000_000;

/// What went wrong making a recording: the file, the line where there is one, and why.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct RecordError(pub String);

impl RecordError {
    fn at(path: &Path, message: impl std::fmt::Display) -> Self {
        Self(format!("{}: {message}", path.display()))
    }
}

/// One channel of a signal group: its name (a log column's suffix) and its unit.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Channel {
    /// `x` … `psi`, `1` … `6`, or a diagnostic's own column name.
    pub name: String,
    /// The log column it comes from, e.g. `q_x`, `tau_1`.
    pub column: String,
    /// SI unit, e.g. `m`, `rad/s`, `N`; empty for a dimensionless value.
    pub unit: String,
}

/// A group of signals on one topic (MCAP `/signals/<name>`) or entity path (Rerun
/// `signals/<name>/<channel>`).
#[derive(Clone, Debug, PartialEq)]
pub struct SignalGroup {
    /// The group's name, e.g. `pose`, `error`, `tau`, `sigma`.
    pub name: String,
    /// What the group holds, in words.
    pub description: String,
    /// Its channels, in log order.
    pub channels: Vec<Channel>,
    /// Row-major values: `values[k * channels.len() + c]` is channel `c` at row `k`.
    pub values: Vec<f64>,
}

/// How a run stopped early: the reason in its `PARTIAL` marker, at the last logged time.
#[derive(Clone, Debug, PartialEq)]
pub struct Stop {
    /// The last logged time, s.
    pub t: f64,
    /// The `PARTIAL` marker's text.
    pub reason: String,
}

/// A realtime run's latency statistics (`latency.csv`) and histogram
/// (`latency_histogram.csv`).
#[derive(Clone, Debug, PartialEq)]
pub struct Latency {
    /// `metric,value` rows of `latency.csv`.
    pub metrics: Vec<(String, f64)>,
    /// `(lo_us, hi_us, count)` rows of `latency_histogram.csv`.
    pub histogram: Vec<(f64, f64, u64)>,
}

/// A run as a viewer shows it (see the crate docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// The run's name (its folder's name).
    pub name: String,
    /// Time of each recorded row, s.
    pub t: Vec<f64>,
    /// Pose q = [x, y, z, φ, θ, ψ] of each row (m, rad).
    pub pose: Vec<[f64; 6]>,
    /// Reference pose of each row.
    pub reference: Vec<[f64; 6]>,
    /// The force each leg carries at each row, N: the actuator force `force_i` when the log
    /// has it, else the applied `tau_i`.
    pub leg_force: Vec<[f64; 6]>,
    /// The log column the leg forces come from: `force` or `tau`.
    pub leg_force_column: &'static str,
    /// The colour scale of the leg forces spans ±this, N: the 95th percentile of |force| over
    /// the legs and the recorded rows (at least 1 N), so that a short peak (a runaway's last
    /// steps) does not wash out the rest of the run; larger forces take the scale's end colour.
    pub force_range: f64,
    /// Base anchors aᵢ in frame A, m.
    pub base_anchors: [[f64; 3]; 6],
    /// Platform anchors bᵢ in the platform frame, m.
    pub platform_anchors: [[f64; 3]; 6],
    /// The time series, grouped.
    pub groups: Vec<SignalGroup>,
    /// The run's `config.toml`, as written.
    pub config: String,
    /// The stop of a partial run.
    pub stop: Option<Stop>,
    /// A realtime run's latency.
    pub latency: Option<Latency>,
    /// Every `every`-th row of the log was recorded.
    pub every: usize,
}

/// The SPEC §5 state groups: (group name, column prefix, description, units of the
/// translational and rotational channels).
const STATE_GROUPS: [(&str, &str, &str, [&str; 2]); 5] = [
    ("pose", "q", "pose q", ["m", "rad"]),
    ("velocity", "qd", "velocity q̇", ["m/s", "rad/s"]),
    ("reference", "ref", "reference q_ref", ["m", "rad"]),
    ("error", "e", "tracking error e = q_ref − q", ["m", "rad"]),
    ("error_rate", "ed", "error rate ė", ["m/s", "rad/s"]),
];

/// Units of the six pose channels from the translational and rotational unit.
fn channel_units(prefix: &str, [lin, rot]: [&str; 2]) -> Vec<Channel> {
    stewart_sim::trajectory::CHANNELS
        .iter()
        .enumerate()
        .map(|(i, c)| Channel {
            name: c.to_string(),
            column: format!("{prefix}_{c}"),
            unit: if i < 3 { lin } else { rot }.to_string(),
        })
        .collect()
}

/// Six leg channels `1` … `6` in `unit`.
fn leg_units(prefix: &str, unit: &str) -> Vec<Channel> {
    (1..=6)
        .map(|i| Channel {
            name: i.to_string(),
            column: format!("{prefix}_{i}"),
            unit: unit.to_string(),
        })
        .collect()
}

/// Appends a row's values of one group to its values.
type Take = Box<dyn Fn(&Row, &mut Vec<f64>)>;

/// A group being filled row by row: its header and a function taking a row's values.
struct GroupFill {
    group: SignalGroup,
    take: Take,
}

impl GroupFill {
    fn new(
        name: &str,
        description: &str,
        channels: Vec<Channel>,
        take: impl Fn(&Row, &mut Vec<f64>) + 'static,
    ) -> Self {
        Self {
            group: SignalGroup {
                name: name.to_string(),
                description: description.to_string(),
                channels,
                values: Vec::new(),
            },
            take: Box::new(take),
        }
    }
}

/// The units of Γ under the config's reaching law: r = Γ∘σ makes Γ a rate (1/s); under
/// `sign` and `saturation`, Γ is the reaching acceleration itself.
fn gamma_units(config: &str) -> [&'static str; 2] {
    let law = toml::from_str::<toml::Table>(config).ok().and_then(|t| {
        let law = t.get("controller")?.get("reaching_law")?;
        Some(law.get("type")?.as_str()?.to_string())
    });
    match law.as_deref() {
        Some("sign") | Some("saturation") => ["m/s²", "rad/s²"],
        _ => ["1/s", "1/s"],
    }
}

/// The groups a log's columns give (see [`Recording::groups`]).
fn group_fills(reader: &TrajectoryReader<impl std::io::BufRead>, config: &str) -> Vec<GroupFill> {
    let cols = reader.columns().clone();
    let hw = cols.hardware();
    let mut out: Vec<GroupFill> = Vec::new();
    for (g, (name, prefix, description, units)) in STATE_GROUPS.iter().enumerate() {
        out.push(GroupFill::new(
            name,
            description,
            channel_units(prefix, *units),
            move |r, v| {
                let block = [&r.q, &r.qd, &r.reference, &r.e, &r.ed][g];
                v.extend_from_slice(block);
            },
        ));
    }
    // The sliding mode diagnostics as groups; any other diagnostic on its own.
    let gamma = gamma_units(config);
    let known: [(&str, &str, [&str; 2]); 3] = [
        ("sigma", "sliding variable σ = α∘e + ė", ["m/s", "rad/s"]),
        ("alpha", "surface slope α", ["1/s", "1/s"]),
        ("gamma", "reaching gain Γ", gamma),
    ];
    let mut grouped = vec![false; cols.diagnostics().len()];
    for (prefix, description, units) in known {
        if let Some(start) = cols.group(prefix) {
            grouped[start..start + 6].iter_mut().for_each(|g| *g = true);
            out.push(GroupFill::new(
                prefix,
                description,
                channel_units(prefix, units),
                move |r, v| v.extend_from_slice(&r.diagnostics[start..start + 6]),
            ));
        }
    }
    let others: Vec<(usize, String)> = cols
        .diagnostics()
        .iter()
        .enumerate()
        .filter(|(i, _)| !grouped[*i])
        .map(|(i, n)| (i, n.clone()))
        .collect();
    if !others.is_empty() {
        let channels = others
            .iter()
            .map(|(_, n)| Channel {
                name: n.clone(),
                column: n.clone(),
                unit: String::new(),
            })
            .collect();
        let idx: Vec<usize> = others.iter().map(|(i, _)| *i).collect();
        out.push(GroupFill::new(
            "diagnostics",
            "the controller's other diagnostics",
            channels,
            move |r, v| v.extend(idx.iter().map(|&i| r.diagnostics[i])),
        ));
    }
    out.push(GroupFill::new(
        "tau_cmd",
        "commanded leg forces before clamping",
        leg_units("tau_cmd", "N"),
        |r, v| v.extend_from_slice(&r.tau_cmd),
    ));
    out.push(GroupFill::new(
        "tau",
        "applied leg forces τ",
        leg_units("tau", "N"),
        |r, v| v.extend_from_slice(&r.tau),
    ));
    out.push(GroupFill::new(
        "legs",
        "leg lengths",
        leg_units("leg", "m"),
        |r, v| v.extend_from_slice(&r.legs),
    ));
    let wrench = stewart_sim::trajectory::WRENCH
        .iter()
        .enumerate()
        .map(|(i, w)| Channel {
            name: w.to_string(),
            column: format!("d_{w}"),
            unit: if i < 3 { "N" } else { "N·m" }.to_string(),
        })
        .collect();
    out.push(GroupFill::new(
        "disturbance",
        "disturbance wrench at P in frame A",
        wrench,
        |r, v| v.extend_from_slice(&r.disturbance),
    ));
    if hw.force {
        out.push(GroupFill::new(
            "force",
            "actuator forces f",
            leg_units("force", "N"),
            |r, v| v.extend_from_slice(&r.force),
        ));
    }
    if hw.estimate {
        out.push(GroupFill::new(
            "estimate",
            "the controller's pose estimate q̂",
            channel_units("qhat", ["m", "rad"]),
            |r, v| v.extend_from_slice(&r.qhat),
        ));
        out.push(GroupFill::new(
            "estimate_rate",
            "the controller's velocity estimate",
            channel_units("qdhat", ["m/s", "rad/s"]),
            |r, v| v.extend_from_slice(&r.qdhat),
        ));
    }
    if hw.encoders {
        out.push(GroupFill::new(
            "encoders",
            "the encoders' leg length readings l̃",
            leg_units("lmeas", "m"),
            |r, v| v.extend_from_slice(&r.lmeas),
        ));
    }
    if hw.stop {
        out.push(GroupFill::new(
            "end_stops",
            "end-stop forces on the legs, positive extending",
            leg_units("stop", "N"),
            |r, v| v.extend_from_slice(&r.stop),
        ));
    }
    out
}

/// The data lines of a small CSV of a realtime run, split at commas, each with its line
/// number; `None` when the file is not there.
/// A data line of a small CSV: its 1-based line number and its fields.
type CsvLine = (usize, Vec<String>);

fn csv_lines(path: &Path, what: &str) -> Result<Option<Vec<CsvLine>>, RecordError> {
    if !path.exists() {
        return Ok(None);
    }
    let text =
        stewart_config::input::read_text(path, what).map_err(|e| RecordError(e.to_string()))?;
    Ok(Some(
        text.lines()
            .enumerate()
            .skip(1)
            .filter(|(_, l)| !l.trim().is_empty())
            .map(|(i, l)| (i + 1, l.split(',').map(|f| f.trim().to_string()).collect()))
            .collect(),
    ))
}

/// A number of a realtime run's CSV, or an error naming the file and line.
fn number(path: &Path, line: usize, field: Option<&String>) -> Result<f64, RecordError> {
    field
        .and_then(|f| f.parse::<f64>().ok())
        .filter(|x| x.is_finite())
        .ok_or_else(|| {
            RecordError(format!(
                "{}:{line}: expected a finite number",
                path.display()
            ))
        })
}

/// The realtime latency files of a run folder, if it has them.
fn read_latency(dir: &Path) -> Result<Option<Latency>, RecordError> {
    let stats = dir.join(run_dir::LATENCY_CSV);
    let Some(lines) = csv_lines(&stats, "latency statistics")? else {
        return Ok(None);
    };
    let mut metrics = Vec::new();
    for (line, fields) in &lines {
        metrics.push((fields[0].clone(), number(&stats, *line, fields.get(1))?));
    }
    let hist = dir.join(run_dir::LATENCY_HISTOGRAM_CSV);
    let mut histogram = Vec::new();
    for (line, fields) in csv_lines(&hist, "latency histogram")?.unwrap_or_default() {
        let lo = number(&hist, line, fields.first())?;
        let hi = number(&hist, line, fields.get(1))?;
        let count = number(&hist, line, fields.get(2))?;
        if count < 0.0 || count.fract() != 0.0 {
            return Err(RecordError(format!(
                "{}:{line}: a bin's count is a whole number ≥ 0",
                hist.display()
            )));
        }
        histogram.push((lo, hi, count as u64));
    }
    Ok(Some(Latency { metrics, histogram }))
}

/// The columns a realtime plant adds to its log (`stewart-ipc`'s `REALTIME_COLUMNS`) and
/// their units.
const REALTIME: [(&str, &str); 4] = [
    ("cmd_seq", ""),
    ("cmd_age", "s"),
    ("outage", ""),
    ("cmd_latency_us", "µs"),
];

/// The realtime columns of the log's rows `kept` (in order), read in a second pass.
fn realtime_group(log: &Path, kept: &[usize]) -> Result<SignalGroup, RecordError> {
    let file = stewart_config::input::open_input(log).map_err(|e| RecordError::at(log, e))?;
    let name = log.display().to_string();
    let mut csv = stewart_sim::data_file::CsvFile::new(std::io::BufReader::new(file), &name, "log")
        .map_err(|e| RecordError(e.to_string()))?;
    let idx: Vec<usize> = REALTIME
        .iter()
        .map(|(c, _)| csv.find(c).expect("the first pass found the column"))
        .collect();
    let mut values = Vec::with_capacity(kept.len() * REALTIME.len());
    let (mut k, mut next) = (0usize, kept.iter().peekable());
    while let Some(record) = csv.next_record().map_err(|e| RecordError(e.to_string()))? {
        if next.peek() == Some(&&k) {
            next.next();
            for &i in &idx {
                values.push(record.value(i).map_err(|e| RecordError(e.to_string()))?);
            }
        }
        k += 1;
    }
    if next.peek().is_some() {
        return Err(RecordError::at(
            log,
            "the log changed while it was being recorded",
        ));
    }
    Ok(SignalGroup {
        name: "realtime".into(),
        description: "the realtime plant's command: its seq, age, outage flag and latency".into(),
        channels: REALTIME
            .iter()
            .map(|(c, u)| Channel {
                name: c.to_string(),
                column: c.to_string(),
                unit: u.to_string(),
            })
            .collect(),
        values,
    })
}

/// The 95th percentile of |f| over every leg and row (nearest rank), at least 1 N.
fn force_scale(forces: &[[f64; 6]]) -> f64 {
    let mut all: Vec<f64> = forces.iter().flatten().map(|f| f.abs()).collect();
    if all.is_empty() {
        return 1.0;
    }
    all.sort_by(f64::total_cmp);
    let rank = ((0.95 * all.len() as f64).ceil() as usize).clamp(1, all.len());
    all[rank - 1].max(1.0)
}

impl Recording {
    /// Reads the run folder `dir` (see the crate docs), recording every `every`-th row of its
    /// log and always its last row.
    pub fn from_run(dir: &Path, every: usize) -> Result<Self, RecordError> {
        if every == 0 {
            return Err(RecordError("--every must be at least 1".into()));
        }
        if !dir.is_dir() {
            return Err(RecordError::at(
                dir,
                "not a run folder (--run names the folder a run wrote: its trajectory.csv and config.toml)",
            ));
        }
        let config_path = dir.join(run_dir::CONFIG);
        let config = stewart_config::input::read_text(&config_path, "config")
            .map_err(|e| RecordError(format!("the run's config: {e}")))?;
        let geometry = stewart_config::config::load_geometry(&config_path)
            .map_err(|e| RecordError::at(&config_path, e))?;
        let log = dir.join(run_dir::LOG);
        let mut reader = TrajectoryReader::open(&log).map_err(|e| RecordError(e.to_string()))?;
        let required: Vec<String> = stewart_sim::log_reader::run_columns();
        reader
            .require_finite(
                &required,
                "a recording shows the pose, the reference and the legs",
            )
            .map_err(|e| RecordError(e.to_string()))?;
        let mut fills = group_fills(&reader, &config);
        let force_column = if reader.columns().hardware().force {
            "force"
        } else {
            "tau"
        };
        let mut rec = Recording {
            name: dir
                .canonicalize()
                .ok()
                .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                .unwrap_or_else(|| "run".into()),
            t: Vec::new(),
            pose: Vec::new(),
            reference: Vec::new(),
            leg_force: Vec::new(),
            leg_force_column: force_column,
            force_range: 1.0,
            base_anchors: geometry.base_anchors().map(|a| [a.x, a.y, a.z]),
            platform_anchors: geometry.platform_anchors().map(|b| [b.x, b.y, b.z]),
            groups: Vec::new(),
            config,
            stop: None,
            latency: read_latency(dir)?,
            every,
        };
        let take = |row: &Row, rec: &mut Recording, fills: &mut [GroupFill]| {
            rec.t.push(row.t);
            rec.pose.push(row.q);
            rec.reference.push(row.reference);
            let f = if force_column == "force" {
                row.force
            } else {
                row.tau
            };
            rec.leg_force.push(f);
            for fill in fills.iter_mut() {
                (fill.take)(row, &mut fill.group.values);
            }
        };
        let mut last: Option<(usize, Row)> = None;
        let mut kept: Vec<usize> = Vec::new();
        while let Some(row) = reader.next_row().map_err(|e| RecordError(e.to_string()))? {
            let k = reader.rows() - 1;
            if row.t < 0.0 {
                return Err(RecordError(format!(
                    "{}:{}: time {} is negative; a recording's timeline starts at 0",
                    log.display(),
                    reader.line(),
                    row.t
                )));
            }
            if k % every == 0 {
                if rec.t.len() == MAX_RECORDED_ROWS {
                    return Err(RecordError(format!(
                        "{}: more than {MAX_RECORDED_ROWS} rows to record; record every n-th row (--every {})",
                        log.display(),
                        reader.rows().div_ceil(MAX_RECORDED_ROWS).max(2)
                    )));
                }
                take(&row, &mut rec, &mut fills);
                kept.push(k);
                last = None;
            } else {
                last = Some((k, row));
            }
        }
        if let Some((k, row)) = last {
            take(&row, &mut rec, &mut fills);
            kept.push(k);
        }
        if rec.t.is_empty() {
            return Err(RecordError(reader.no_rows("record").to_string()));
        }
        rec.groups = fills.into_iter().map(|f| f.group).collect();
        if REALTIME.iter().all(|(c, _)| reader.has(c)) {
            rec.groups.push(realtime_group(&log, &kept)?);
        }
        rec.force_range = force_scale(&rec.leg_force);
        if let Some(reason) = run_dir::RunDir::existing(dir).partial_reason() {
            rec.stop = Some(Stop {
                t: *rec.t.last().expect("rows were read"),
                reason,
            });
        }
        Ok(rec)
    }

    /// Number of recorded rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Never true: a recording holds at least one row.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The files the recording reads from its run folder (for refusing an output that is
    /// one of them).
    pub fn inputs(dir: &Path) -> Vec<PathBuf> {
        [
            run_dir::LOG,
            run_dir::CONFIG,
            run_dir::PARTIAL,
            run_dir::LATENCY_CSV,
            run_dir::LATENCY_HISTOGRAM_CSV,
        ]
        .iter()
        .map(|n| dir.join(n))
        .collect()
    }
}

/// The recording formats, by the output file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// `.mcap`: MCAP with Foxglove's JSON schemas.
    Mcap,
    /// `.rrd`: Rerun, written by the Python package's `stewart.record`.
    Rerun,
}

impl Format {
    /// The format of an output path (`--out`), or an error listing the extensions.
    pub fn of(path: &Path) -> Result<Self, RecordError> {
        match path.extension().and_then(|e| e.to_str()) {
            Some("mcap") => Ok(Self::Mcap),
            Some("rrd") => Ok(Self::Rerun),
            _ => Err(RecordError(format!(
                "{}: a recording ends in .mcap (MCAP, for Foxglove) or .rrd (Rerun)",
                path.display()
            ))),
        }
    }
}

/// Checks that `out` can take the recording of the run folder `run`: its extension names a
/// format, it is none of the files the recording reads, and its folder exists. `flag` names
/// `out` in messages (`--out`, `--record`).
pub fn check_output(run: &Path, out: &Path, flag: &str) -> Result<Format, RecordError> {
    let format = Format::of(out).map_err(|e| RecordError(format!("{flag} {e}")))?;
    let inputs = Recording::inputs(run);
    let named: Vec<(&str, &Path)> = inputs.iter().map(|p| ("--run", p.as_path())).collect();
    stewart_sim::outputs::refuse_same((flag, out), &named).map_err(RecordError)?;
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        if !parent.is_dir() {
            return Err(RecordError(format!(
                "{flag} {}: its folder {} does not exist",
                out.display(),
                parent.display()
            )));
        }
    }
    Ok(format)
}

/// The temporary name a recording is written under before it is renamed to `out`: a hidden
/// sibling, `.NAME.partial`.
pub fn partial_path(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "recording".into());
    out.with_file_name(format!(".{name}.partial"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_units_follow_the_reaching_law() {
        let with = |law: &str| {
            format!(
                "[controller]\ntype = \"sliding_mode\"\nreaching_law = {{ type = \"{law}\" }}\n"
            )
        };
        assert_eq!(gamma_units(&with("linear")), ["1/s", "1/s"]);
        assert_eq!(gamma_units(&with("sign")), ["m/s²", "rad/s²"]);
        assert_eq!(gamma_units(&with("saturation")), ["m/s²", "rad/s²"]);
        assert_eq!(
            gamma_units("[controller]\ntype = \"sliding_mode\"\n"),
            ["1/s", "1/s"]
        );
    }

    #[test]
    fn the_force_scale_is_the_95th_percentile_of_the_magnitudes() {
        // 20 rows of legs at 1…120 N: |f| takes the values 1…120, each once.
        let rows: Vec<[f64; 6]> = (0..20)
            .map(|k| {
                std::array::from_fn(|i| {
                    (1 + 6 * k + i) as f64 * if i % 2 == 0 { 1.0 } else { -1.0 }
                })
            })
            .collect();
        // Nearest rank: the 114th of 120 sorted values.
        assert_eq!(force_scale(&rows), 114.0);
        assert_eq!(force_scale(&[[0.1; 6]]), 1.0);
        assert_eq!(force_scale(&[]), 1.0);
    }

    #[test]
    fn formats_by_extension() {
        assert_eq!(Format::of(Path::new("a/run.mcap")).unwrap(), Format::Mcap);
        assert_eq!(Format::of(Path::new("run.rrd")).unwrap(), Format::Rerun);
        assert!(Format::of(Path::new("run.csv")).is_err());
        assert!(Format::of(Path::new("run")).is_err());
        assert_eq!(
            partial_path(Path::new("a/run.mcap")),
            Path::new("a/.run.mcap.partial")
        );
    }
}
