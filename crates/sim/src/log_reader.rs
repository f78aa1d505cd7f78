//! Reading a trajectory log back: the rows of a `trajectory.csv` (SPEC §5 columns by header
//! name, the controller's diagnostics between `ed_psi` and `tau_cmd_1`, SPEC §9's `force_i`,
//! `qhat_*`, `qdhat_*`, `lmeas_i` when present, other extra columns after `d_mz` ignored), replayed into the metrics of its config and a bounded copy for figures.
//!
//! This is how `deploy` reports on the run its plant process logged: the same metrics as
//! `simulate` computes while it runs, from every row, and every n-th row kept for figures.

use crate::RuntimeError;
use crate::metrics::MetricsAccumulator;
use crate::sim::RunResult;
use crate::trajectory::{
    CHANNELS, HardwareColumns, LogColumns, MAX_DIAGNOSTICS, Row, Trajectory, WRENCH,
};
use std::io::BufRead;
use std::path::Path;
use stewart_config::config::RunConfig;

/// Most rows kept in memory for figures; longer logs keep every n-th row.
pub const MAX_KEPT_ROWS: usize = 200_000;

/// Where each field of a [`Row`] sits in a log's header.
struct Layout {
    columns: LogColumns,
    /// Index of each of the 1 + 7·6 leading state columns.
    head: Vec<usize>,
    diagnostics: Vec<usize>,
    /// tau_cmd_i, tau_i, leg_i for i = 1…6.
    legs: Vec<usize>,
    wrench: Vec<usize>,
    /// The SPEC §9 groups (force, q̂, q̂̇, l̃) found in the header, six columns each.
    hardware: Vec<(usize, Vec<usize>)>,
}

/// The SPEC §9 column groups a log may have, as (block index, first column name, prefix).
const HARDWARE_GROUPS: [(usize, &str); 4] =
    [(0, "force_"), (1, "qhat_"), (2, "qdhat_"), (3, "lmeas_")];

impl Layout {
    fn from_header(header: &str, path: &Path) -> Result<Self, RuntimeError> {
        let names: Vec<&str> = header.trim_end().split(',').collect();
        let find = |name: &str| {
            names.iter().position(|n| *n == name).ok_or_else(|| {
                RuntimeError::Other(format!(
                    "{}: the log has no column `{name}`",
                    path.display()
                ))
            })
        };
        let mut head = vec![find("t")?];
        for prefix in ["q", "qd", "ref", "refd", "refdd", "e", "ed"] {
            for c in CHANNELS {
                head.push(find(&format!("{prefix}_{c}"))?);
            }
        }
        let (first, last) = (find("ed_psi")? + 1, find("tau_cmd_1")?);
        if last < first || last - first > MAX_DIAGNOSTICS {
            return Err(RuntimeError::Other(format!(
                "{}: {} columns between ed_psi and tau_cmd_1; a log has at most {MAX_DIAGNOSTICS} diagnostics there",
                path.display(),
                last.saturating_sub(first)
            )));
        }
        let columns = LogColumns::new(names[first..last].iter().map(|s| s.to_string()).collect())
            .map_err(|m| RuntimeError::Other(format!("{}: {m}", path.display())))?;
        let mut legs = Vec::new();
        for i in 1..=6 {
            for prefix in ["tau_cmd", "tau", "leg"] {
                legs.push(find(&format!("{prefix}_{i}"))?);
            }
        }
        let wrench = WRENCH
            .iter()
            .map(|w| find(&format!("d_{w}")))
            .collect::<Result<_, _>>()?;
        let mut hardware = Vec::new();
        for (block, prefix) in HARDWARE_GROUPS {
            let names6: Vec<String> = if block == 0 || block == 3 {
                (1..=6).map(|i| format!("{prefix}{i}")).collect()
            } else {
                CHANNELS.iter().map(|c| format!("{prefix}{c}")).collect()
            };
            let found: Vec<Option<usize>> = names6
                .iter()
                .map(|n| names.iter().position(|h| h == n))
                .collect();
            if found.iter().all(Option::is_some) {
                hardware.push((block, found.into_iter().flatten().collect()));
            }
        }
        let has = |b: usize| hardware.iter().any(|(k, _)| *k == b);
        let columns = columns.with_hardware(HardwareColumns {
            force: has(0),
            estimate: has(1) && has(2),
            encoders: has(3),
        });
        Ok(Self {
            hardware,
            columns,
            head,
            diagnostics: (first..last).collect(),
            legs,
            wrench,
        })
    }

    fn row(&self, fields: &[&str]) -> Option<Row> {
        let v = |i: usize| fields.get(i)?.parse::<f64>().ok();
        let mut row = Row {
            t: v(self.head[0])?,
            ..Row::default()
        };
        let blocks = [
            &mut row.q,
            &mut row.qd,
            &mut row.reference,
            &mut row.reference_d,
            &mut row.reference_dd,
            &mut row.e,
            &mut row.ed,
        ];
        for (b, block) in blocks.into_iter().enumerate() {
            for (c, x) in block.iter_mut().enumerate() {
                *x = v(self.head[1 + 6 * b + c])?;
            }
        }
        for (k, &i) in self.diagnostics.iter().enumerate() {
            row.diagnostics[k] = v(i)?;
        }
        for i in 0..6 {
            row.tau_cmd[i] = v(self.legs[3 * i])?;
            row.tau[i] = v(self.legs[3 * i + 1])?;
            row.legs[i] = v(self.legs[3 * i + 2])?;
        }
        for (k, &i) in self.wrench.iter().enumerate() {
            row.disturbance[k] = v(i)?;
        }
        for (block, idx) in &self.hardware {
            let target = match block {
                0 => &mut row.force,
                1 => &mut row.qhat,
                2 => &mut row.qdhat,
                _ => &mut row.lmeas,
            };
            for (k, &i) in idx.iter().enumerate() {
                target[k] = v(i)?;
            }
        }
        Some(row)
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
    let io = |e| RuntimeError::io(path, e);
    let file = std::fs::File::open(path).map_err(io)?;
    let mut lines = std::io::BufReader::new(file).lines();
    let header = lines
        .next()
        .ok_or_else(|| RuntimeError::Other(format!("{}: the log is empty", path.display())))?
        .map_err(io)?;
    let layout = Layout::from_header(&header, path)?;
    // The components that loading `cfg` built (none are built again for a loaded config).
    let force_limit = cfg.components()?.plant.model.force_limit();
    // With `[log] every = n` the log holds every n-th step: its rows stand for n steps each.
    let every = cfg.log.every;
    let mut acc = MetricsAccumulator::for_rows(cfg, force_limit, every)?;
    let steps = cfg.simulation.steps().div_ceil(every);
    let stride = (steps as usize).div_ceil(MAX_KEPT_ROWS).max(1);
    let mut trajectory = Trajectory {
        columns: layout.columns.clone(),
        rows: Vec::new(),
    };
    let mut n = 0u64;
    for (k, line) in lines.enumerate() {
        let line = line.map_err(io)?;
        let fields: Vec<&str> = line.split(',').collect();
        let row = layout.row(&fields).ok_or_else(|| {
            RuntimeError::Other(format!(
                "{}:{}: a row that is not {} numbers",
                path.display(),
                k + 2,
                layout.columns.len()
            ))
        })?;
        acc.push(&row);
        if k % stride == 0 && trajectory.rows.len() < MAX_KEPT_ROWS {
            trajectory.rows.push(row);
        }
        n += 1;
    }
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

    #[test]
    fn a_written_row_reads_back_exactly() {
        let columns = LogColumns::sliding_mode();
        let mut row = Row {
            t: 0.125,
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
        let mut text = Vec::new();
        columns.write_row(&row, &mut text).unwrap();
        let header = columns.header().join(",") + ",cmd_seq";
        let layout = Layout::from_header(&header, Path::new("log.csv")).unwrap();
        let line = String::from_utf8(text).unwrap();
        let fields: Vec<&str> = line.trim_end().split(',').collect();
        assert_eq!(layout.row(&fields), Some(row));
        assert_eq!(layout.columns, columns);
    }

    #[test]
    fn the_hardware_columns_read_back_exactly() {
        let groups = [
            (true, false, false),
            (true, true, true),
            (false, true, false),
        ];
        for (force, estimate, encoders) in groups {
            let hw = HardwareColumns {
                force,
                estimate,
                encoders,
            };
            let columns = LogColumns::sliding_mode().with_hardware(hw);
            let mut row = Row {
                t: 0.5,
                ..Row::default()
            };
            for i in 0..6 {
                row.force[i] = if force { 3.0 + i as f64 } else { 0.0 };
                row.qhat[i] = if estimate {
                    0.25 / (i as f64 + 1.0)
                } else {
                    0.0
                };
                row.qdhat[i] = if estimate { -0.5 * i as f64 } else { 0.0 };
                row.lmeas[i] = if encoders { 0.3 + 1e-6 * i as f64 } else { 0.0 };
            }
            let mut text = Vec::new();
            columns.write_row(&row, &mut text).unwrap();
            let header = columns.header().join(",");
            let layout = Layout::from_header(&header, Path::new("log.csv")).unwrap();
            let line = String::from_utf8(text).unwrap();
            let fields: Vec<&str> = line.trim_end().split(',').collect();
            assert_eq!(fields.len(), columns.len());
            assert_eq!(layout.row(&fields), Some(row));
            assert_eq!(layout.columns, columns);
        }
    }

    #[test]
    fn a_missing_column_is_named() {
        let header = LogColumns::sliding_mode()
            .header()
            .join(",")
            .replace("tau_3,", "");
        let Err(err) = Layout::from_header(&header, Path::new("log.csv")) else {
            panic!("a log without tau_3 was read");
        };
        assert!(err.to_string().contains("`tau_3`"), "{err}");
    }
}
