//! Reading a trajectory log back, the one reader of `trajectory.csv`: SPEC §5 columns by
//! header name, the controller's diagnostics between `ed_psi` and `tau_cmd_1`, SPEC §9's
//! `force_i`, `qhat_*`, `qdhat_*`, `lmeas_i` and SPEC §13's `stop_i` when present, other
//! columns ignored, streamed
//! row by row into typed [`Row`]s with the bounds of [`crate::data_file`] (errors name the
//! file and line). Replay, the figures, the animation and identification read logs through it.
//!
//! [`replay`] is how `deploy` reports on the run its plant process logged: the same metrics as
//! `simulate` computes while it runs, from every row, and every n-th row kept for figures.

use crate::RuntimeError;
use crate::data_file::{CsvFile, DataError};
use crate::metrics::MetricsAccumulator;
use crate::observer::RunObserver;
use crate::sim::RunResult;
use crate::trajectory::{
    CHANNELS, HardwareColumns, LogColumns, MAX_DIAGNOSTICS, Row, Trajectory, WRENCH,
};
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;
use stewart_config::config::RunConfig;

/// Most rows kept in memory for figures; longer logs keep every n-th row.
pub const MAX_KEPT_ROWS: usize = 200_000;

/// Most data rows read from one log (10⁷: close to three hours at 1 kHz).
pub const MAX_LOG_ROWS: usize = 10_000_000;

/// The state blocks of a row after `t`, as (column prefix, block index in [`Row`]).
const STATE_PREFIXES: [&str; 7] = ["q", "qd", "ref", "refd", "refdd", "e", "ed"];

/// The SPEC §9 and §13 column groups a log may have: force, q̂, q̂̇, l̃, end-stop force
/// (legs 1…6 or channels).
const HARDWARE_GROUPS: [&str; 5] = ["force_", "qhat_", "qdhat_", "lmeas_", "stop_"];

/// The names of the columns of one SPEC §5 group: `q_x … q_psi` or `tau_1 … tau_6`.
pub fn group(prefix: &str, legs: bool) -> Vec<String> {
    if legs {
        (1..=6).map(|i| format!("{prefix}_{i}")).collect()
    } else {
        CHANNELS.iter().map(|c| format!("{prefix}_{c}")).collect()
    }
}

/// The columns every log of a run has (SPEC §5): `t`, the state, reference and error blocks,
/// `tau_cmd_i`, `tau_i`, `leg_i` and the disturbance wrench `d_*`.
pub fn run_columns() -> Vec<String> {
    let mut out = vec!["t".to_string()];
    for p in STATE_PREFIXES {
        out.extend(group(p, false));
    }
    for p in ["tau_cmd", "tau", "leg"] {
        out.extend(group(p, true));
    }
    out.extend(WRENCH.iter().map(|w| format!("d_{w}")));
    out
}

/// Where each field of a [`Row`] sits in a log's header (`None`: not in this log).
struct Layout {
    columns: LogColumns,
    t: Option<usize>,
    state: [[Option<usize>; 6]; 7],
    diagnostics: Vec<usize>,
    tau_cmd: [Option<usize>; 6],
    tau: [Option<usize>; 6],
    legs: [Option<usize>; 6],
    wrench: [Option<usize>; 6],
    /// The SPEC §9 and §13 groups, each only when all six of its columns are there.
    hardware: [Option<[usize; 6]>; 5],
}

impl Layout {
    fn from_header<R: BufRead>(csv: &CsvFile<R>) -> Result<Self, DataError> {
        let six = |names: Vec<String>| -> [Option<usize>; 6] {
            std::array::from_fn(|i| csv.find(&names[i]))
        };
        let state = std::array::from_fn(|b| six(group(STATE_PREFIXES[b], false)));
        let diagnostics = match (csv.find("ed_psi"), csv.find("tau_cmd_1")) {
            (Some(a), Some(b)) if b > a => {
                if b - a - 1 > MAX_DIAGNOSTICS {
                    return Err(DataError::file(
                        csv.name(),
                        format!(
                            "{} columns between ed_psi and tau_cmd_1; a log has at most {MAX_DIAGNOSTICS} diagnostics there",
                            b - a - 1
                        ),
                    ));
                }
                (a + 1..b).collect()
            }
            _ => Vec::new(),
        };
        let names: Vec<String> = diagnostics
            .iter()
            .map(|&i| csv.header()[i].clone())
            .collect();
        let columns = LogColumns::new(names).map_err(|m| DataError::file(csv.name(), m))?;
        let hardware: [Option<[usize; 6]>; 5] = std::array::from_fn(|g| {
            let legs = g == 0 || g >= 3;
            let prefix = HARDWARE_GROUPS[g].trim_end_matches('_');
            let found = six(group(prefix, legs));
            found
                .iter()
                .all(Option::is_some)
                .then(|| found.map(|i| i.unwrap_or(0)))
        });
        let columns = columns.with_hardware(HardwareColumns {
            force: hardware[0].is_some(),
            estimate: hardware[1].is_some() && hardware[2].is_some(),
            encoders: hardware[3].is_some(),
            stop: hardware[4].is_some(),
        });
        Ok(Self {
            columns,
            t: csv.find("t"),
            state,
            diagnostics,
            tau_cmd: six(group("tau_cmd", true)),
            tau: six(group("tau", true)),
            legs: six(group("leg", true)),
            wrench: six(WRENCH.iter().map(|w| format!("d_{w}")).collect()),
            hardware,
        })
    }
}

/// A trajectory log read row by row (see the module docs): what a user of the log needs is
/// named with [`TrajectoryReader::require`] (an error lists every missing column), and each
/// [`TrajectoryReader::next_row`] is a typed [`Row`] (columns the log lacks stay 0).
pub struct TrajectoryReader<R> {
    csv: CsvFile<R>,
    layout: Layout,
    /// Columns whose every value must be finite.
    finite: Vec<usize>,
    previous_t: Option<f64>,
    rows: usize,
    line: usize,
}

impl TrajectoryReader<BufReader<File>> {
    /// Opens the log at `path` (named in messages as the path).
    pub fn open(path: &Path) -> Result<Self, DataError> {
        let name = path.display().to_string();
        let file = stewart_config::input::open_input(path)
            .map_err(|e| DataError::file(&name, e.to_string()))?;
        Self::new(BufReader::new(file), &name)
    }
}

impl<R: BufRead> TrajectoryReader<R> {
    /// Reads the header of the log streamed from `reader`; `name` names it in messages.
    pub fn new(reader: R, name: &str) -> Result<Self, DataError> {
        let csv = CsvFile::new(reader, name, "log")?;
        let layout = Layout::from_header(&csv)?;
        Ok(Self {
            csv,
            layout,
            finite: Vec::new(),
            previous_t: None,
            rows: 0,
            line: 1,
        })
    }

    /// The log's columns: its diagnostics and the SPEC §9 groups it has.
    pub fn columns(&self) -> &LogColumns {
        &self.layout.columns
    }

    /// Whether the log has the column `name`.
    pub fn has(&self, name: &str) -> bool {
        self.csv.find(name).is_some()
    }

    /// The columns `names` must be there (else an error lists the missing ones and `why`).
    pub fn require(&self, names: &[String], why: &str) -> Result<(), DataError> {
        self.csv.require(names, why).map(|_| ())
    }

    /// As [`Self::require`], and every value of these columns must be finite.
    pub fn require_finite(&mut self, names: &[String], why: &str) -> Result<(), DataError> {
        let idx = self.csv.require(names, why)?;
        self.finite.extend(idx);
        Ok(())
    }

    /// The 1-based line of the last row read.
    pub fn line(&self) -> usize {
        self.line
    }

    /// The number of rows read so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The error of a log that has a header and no rows (after the last [`Self::next_row`]).
    pub fn no_rows(&self, what: &str) -> DataError {
        self.csv.no_rows(what)
    }

    /// The next row; `None` at the end. A time that does not increase, a field that is not a
    /// number or a non-finite value of a [`Self::require_finite`] column is an error naming
    /// the line and the column.
    pub fn next_row(&mut self) -> Result<Option<Row>, DataError> {
        let Some(record) = self.csv.next_record()? else {
            return Ok(None);
        };
        if self.rows == MAX_LOG_ROWS {
            return Err(record.error(format!("more than {MAX_LOG_ROWS} data rows")));
        }
        let l = &self.layout;
        let mut row = Row::default();
        let get = |i: Option<usize>, out: &mut f64| -> Result<(), DataError> {
            if let Some(i) = i {
                *out = record.value(i)?;
            }
            Ok(())
        };
        get(l.t, &mut row.t)?;
        let blocks = [
            &mut row.q,
            &mut row.qd,
            &mut row.reference,
            &mut row.reference_d,
            &mut row.reference_dd,
            &mut row.e,
            &mut row.ed,
        ];
        for (block, idx) in blocks.into_iter().zip(&l.state) {
            for (x, &i) in block.iter_mut().zip(idx) {
                get(i, x)?;
            }
        }
        for (k, &i) in l.diagnostics.iter().enumerate() {
            row.diagnostics[k] = record.value(i)?;
        }
        for i in 0..6 {
            get(l.tau_cmd[i], &mut row.tau_cmd[i])?;
            get(l.tau[i], &mut row.tau[i])?;
            get(l.legs[i], &mut row.legs[i])?;
            get(l.wrench[i], &mut row.disturbance[i])?;
        }
        let targets = [
            &mut row.force,
            &mut row.qhat,
            &mut row.qdhat,
            &mut row.lmeas,
            &mut row.stop,
        ];
        for (target, idx) in targets.into_iter().zip(&l.hardware) {
            if let Some(idx) = idx {
                for (x, &i) in target.iter_mut().zip(idx) {
                    *x = record.value(i)?;
                }
            }
        }
        for &i in &self.finite {
            let v = record.value(i)?;
            if !v.is_finite() {
                return Err(record.not_finite(i, v));
            }
        }
        if l.t.is_some() {
            if let Some(prev) = self.previous_t {
                // NaN is no increase either.
                if row.t.partial_cmp(&prev) != Some(std::cmp::Ordering::Greater) {
                    return Err(record.error(format!(
                        "time {} does not increase (previous row: {prev})",
                        row.t
                    )));
                }
            }
            self.previous_t = Some(row.t);
        }
        self.line = record.line;
        self.rows += 1;
        Ok(Some(row))
    }
}

/// Replays the log of a run of `cfg` into its metrics, keeping every n-th row (at most
/// [`MAX_KEPT_ROWS`]) for figures. With `[log] every = n > 1` the metrics are those of the
/// kept rows, each standing for n control periods (the in-process run's use every step).
/// The accumulator is the run's own ([`MetricsAccumulator::for_rows`]: `[metrics]` with
/// `w_du`), so the replay of a whole lockstep log gives `simulate`'s metrics. A log that stops
/// early (fewer rows than the config's steps) gives metrics marked incomplete; a row that
/// cannot be read is an error with its line.
pub fn replay(cfg: &RunConfig, path: &Path) -> Result<RunResult, RuntimeError> {
    let data = |e: DataError| RuntimeError::Other(e.to_string());
    let mut reader = TrajectoryReader::open(path).map_err(data)?;
    reader
        .require(&run_columns(), "a trajectory log, SPEC §5")
        .map_err(data)?;
    // The components that loading `cfg` built (none are built again for a loaded config).
    let force_limit = cfg.components()?.plant.model.force_limit();
    // With `[log] every = n` the log holds every n-th step: its rows stand for n steps each.
    let every = cfg.log.every;
    let acc = MetricsAccumulator::for_rows(cfg, force_limit, every)?;
    let steps = cfg.simulation.steps().div_ceil(every);
    let stride = (steps as usize).div_ceil(MAX_KEPT_ROWS).max(1);
    let mut trajectory = Trajectory {
        columns: reader.columns().clone(),
        rows: Vec::new(),
    };
    let mut n = 0u64;
    // The rows go to the observers of a live run: the run's metrics, and the kept rows.
    let keep = |row: &Row| -> Result<(), RuntimeError> {
        if (n as usize) % stride == 0 && trajectory.rows.len() < MAX_KEPT_ROWS {
            trajectory.rows.push(*row);
        }
        n += 1;
        Ok(())
    };
    let mut observers = (acc, keep);
    while let Some(row) = reader.next_row().map_err(data)? {
        observers.observe(&row)?;
    }
    let (mut acc, _) = observers;
    let error = (n < steps).then(|| format!("the log holds {n} of its {steps} rows"));
    if error.is_some() {
        acc.mark_incomplete();
    }
    Ok(RunResult {
        trajectory,
        metrics: acc.finish(),
        error,
        log: path.to_path_buf(),
        interrupted: None,
        started: true,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The log text of `rows` under `columns`, as the run's writer writes it.
    fn log(columns: &LogColumns, rows: &[Row]) -> String {
        let mut text = columns.header().join(",").into_bytes();
        text.push(b'\n');
        for row in rows {
            columns.write_row(row, &mut text).unwrap();
        }
        String::from_utf8(text).unwrap()
    }

    fn read_all(text: &str) -> Result<(LogColumns, Vec<Row>), DataError> {
        let mut reader = TrajectoryReader::new(text.as_bytes(), "log.csv")?;
        reader.require(&run_columns(), "a run's log")?;
        let mut rows = Vec::new();
        while let Some(row) = reader.next_row()? {
            rows.push(row);
        }
        Ok((reader.columns().clone(), rows))
    }

    fn sample_row(t: f64) -> Row {
        let mut row = Row {
            t,
            ..Row::default()
        };
        for i in 0..6 {
            row.q[i] = 0.1 + i as f64 / 3.0;
            row.e[i] = -1e-7 * i as f64;
            row.tau[i] = 17.0 / (i as f64 + 1.0);
            row.disturbance[i] = i as f64 * 0.05;
        }
        for (k, d) in row.diagnostics.iter_mut().enumerate() {
            *d = k as f64 * 1.5 - 3.0;
        }
        row
    }

    #[test]
    fn a_written_row_reads_back_exactly() {
        let columns = LogColumns::sliding_mode();
        let rows = [sample_row(0.125), sample_row(0.25)];
        let text = log(&columns, &rows);
        let (read_columns, read) = read_all(&text).unwrap();
        assert_eq!(read, rows);
        assert_eq!(read_columns, columns);
        // An extra column at the end (a deploy's `cmd_seq`) is ignored.
        let mut extra = String::new();
        for (k, line) in text.lines().enumerate() {
            extra += line;
            extra += if k == 0 { ",cmd_seq\n" } else { ",7\n" };
        }
        assert_eq!(read_all(&extra).unwrap().1, rows);
    }

    #[test]
    fn the_hardware_columns_read_back_exactly() {
        let groups = [
            (true, false, false, false),
            (true, true, true, true),
            (false, true, false, false),
            (false, false, false, true),
        ];
        for (force, estimate, encoders, stop) in groups {
            let hw = HardwareColumns {
                force,
                estimate,
                encoders,
                stop,
            };
            let columns = LogColumns::sliding_mode().with_hardware(hw);
            let mut row = sample_row(0.5);
            for i in 0..6 {
                row.force[i] = if force { 3.0 + i as f64 } else { 0.0 };
                row.qhat[i] = if estimate {
                    0.25 / (i as f64 + 1.0)
                } else {
                    0.0
                };
                row.qdhat[i] = if estimate { -0.5 * i as f64 } else { 0.0 };
                row.lmeas[i] = if encoders { 0.3 + 1e-6 * i as f64 } else { 0.0 };
                row.stop[i] = if stop { -1e3 * (i as f64 + 0.5) } else { 0.0 };
            }
            let (read_columns, read) = read_all(&log(&columns, &[row])).unwrap();
            assert_eq!(read, [row]);
            assert_eq!(read_columns, columns);
        }
    }

    #[test]
    fn a_missing_column_is_named() {
        let text = log(&LogColumns::sliding_mode(), &[sample_row(0.0)])
            .replace("tau_3,", "")
            .replace("q_psi,", "");
        let err = read_all(&text).unwrap_err().to_string();
        assert!(
            err.contains("missing column(s) q_psi, tau_3 (a run's log)"),
            "{err}"
        );
    }

    #[test]
    fn damaged_rows_are_named_by_line_and_column() {
        let columns = LogColumns::sliding_mode();
        let text = log(
            &columns,
            &[sample_row(0.0), sample_row(0.001), sample_row(0.002)],
        );
        let lines: Vec<&str> = text.lines().collect();
        let tau2 = columns.header().iter().position(|h| h == "tau_2").unwrap();
        let with = |line: usize, field: usize, value: &str| {
            let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            let mut f: Vec<&str> = lines[line].split(',').collect();
            f[field] = value;
            out[line] = f.join(",");
            out.join("\n")
        };
        let err = read_all(&with(2, tau2, "fast")).unwrap_err().to_string();
        assert_eq!(err, "log.csv:3: column `tau_2`: `fast` is not a number");
        let err = read_all(&with(3, 0, "0.0005")).unwrap_err().to_string();
        assert_eq!(
            err,
            "log.csv:4: time 0.0005 does not increase (previous row: 0.001)"
        );
        let short = text.lines().take(2).collect::<Vec<_>>().join("\n") + "\n1,2\n";
        let err = read_all(&short).unwrap_err().to_string();
        assert!(
            err.starts_with("log.csv:3: 2 fields, the header has"),
            "{err}"
        );
        // NaN is a value a diverging run logs; a column required finite refuses it.
        let nan = with(2, tau2, "NaN");
        assert!(read_all(&nan).unwrap().1[1].tau[1].is_nan());
        let mut reader = TrajectoryReader::new(nan.as_bytes(), "log.csv").unwrap();
        reader
            .require_finite(&group("tau", true), "leg forces")
            .unwrap();
        reader.next_row().unwrap();
        let err = reader.next_row().unwrap_err().to_string();
        assert_eq!(err, "log.csv:3: column `tau_2` is NaN, not a finite number");
    }
}
