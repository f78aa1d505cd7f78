//! Reading the data of identification and calibration from CSV text, columns by header name.
//!
//! Logs follow the trajectory contract (SPEC §5, §9): `t`, `q_c`/`qd_c` (or `qhat_c`/`qdhat_c`
//! for the controller's estimates), `force_i` where the actuators have state, else `tau_i`,
//! `d_fx … d_mz`, and `leg_i` (used to check the geometry). Pose files for calibration have
//! `x,y,z,phi,theta,psi,l1,…,l6`. Errors name the file and line.

use crate::errors::DataError;
use nalgebra::Vector6;

/// Most data rows read from one file.
pub const MAX_ROWS: usize = 10_000_000;

/// Channel names of q, in order.
pub const CHANNELS: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];

/// The true poses and the leg lengths of a log's rows.
pub type TrueLegs = (Vec<Vector6<f64>>, Vec<Vector6<f64>>);

/// The columns of one trajectory log that identification uses.
#[derive(Debug, Clone, PartialEq)]
pub struct LogData {
    /// Where the log came from (for messages).
    pub name: String,
    /// 1-based line of each row.
    pub lines: Vec<usize>,
    /// t_k, s.
    pub t: Vec<f64>,
    /// Pose q_k (true or estimated).
    pub q: Vec<Vector6<f64>>,
    /// Velocity q̇_k (true or estimated).
    pub qd: Vec<Vector6<f64>>,
    /// Leg forces: the actuator force f at t_k (`force_i`) or the held command (`tau_i`).
    pub force: Vec<Vector6<f64>>,
    /// True if `force` is the actuator state `force_i` (continuous over a period), false if it
    /// is the command `tau_i` held over [t_k, t_k+1).
    pub force_is_state: bool,
    /// The disturbance wrench at P in frame A.
    pub wrench: Vec<Vector6<f64>>,
    /// The true pose `q_c` and leg lengths `leg_i`, to check the geometry, if logged.
    pub true_legs: Option<TrueLegs>,
}

/// A CSV table: header names and rows of fields with their line numbers.
struct Table<'a> {
    name: &'a str,
    header: Vec<&'a str>,
    /// Data lines (split one at a time, so a large file is not held as millions of fields).
    rows: Vec<(usize, &'a str)>,
}

impl<'a> Table<'a> {
    fn parse(text: &'a str, name: &'a str) -> Result<Self, DataError> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines
            .next()
            .ok_or_else(|| DataError::file(name, "empty file: no header row"))?;
        let header: Vec<&str> = header.split(',').map(str::trim).collect();
        let mut rows = Vec::new();
        for (i, line) in lines {
            if rows.len() == MAX_ROWS {
                return Err(DataError::at(
                    name,
                    i + 1,
                    format!("more than {MAX_ROWS} data rows"),
                ));
            }
            rows.push((i + 1, line));
        }
        Ok(Self { name, header, rows })
    }

    /// The fields of a data line, checked against the header's width.
    fn fields(&self, line: usize, text: &'a str) -> Result<Vec<&'a str>, DataError> {
        let fields: Vec<&str> = text.split(',').map(str::trim).collect();
        if fields.len() != self.header.len() {
            return Err(DataError::at(
                self.name,
                line,
                format!(
                    "{} fields, the header has {}",
                    fields.len(),
                    self.header.len()
                ),
            ));
        }
        Ok(fields)
    }

    fn find(&self, column: &str) -> Option<usize> {
        self.header.iter().position(|h| *h == column)
    }

    /// Indices of the named columns, or an error listing the missing ones.
    fn require(&self, columns: &[String], why: &str) -> Result<Vec<usize>, DataError> {
        let missing: Vec<&str> = columns
            .iter()
            .filter(|c| self.find(c).is_none())
            .map(String::as_str)
            .collect();
        if !missing.is_empty() {
            return Err(DataError::file(
                self.name,
                format!("missing column(s) {} ({why})", missing.join(", ")),
            ));
        }
        Ok(columns.iter().filter_map(|c| self.find(c)).collect())
    }

    /// The finite number in `field` of a row.
    fn number(&self, line: usize, fields: &[&str], index: usize) -> Result<f64, DataError> {
        let text = fields[index];
        let v: f64 = text.parse().map_err(|_| {
            DataError::at(
                self.name,
                line,
                format!("column `{}`: `{text}` is not a number", self.header[index]),
            )
        })?;
        if !v.is_finite() {
            return Err(DataError::at(
                self.name,
                line,
                format!(
                    "column `{}` is {v}, not a finite number",
                    self.header[index]
                ),
            ));
        }
        Ok(v)
    }

    fn vec6(&self, line: usize, fields: &[&str], idx: &[usize]) -> Result<Vector6<f64>, DataError> {
        let mut v = Vector6::zeros();
        for (k, &i) in idx.iter().enumerate() {
            v[k] = self.number(line, fields, i)?;
        }
        Ok(v)
    }
}

fn names(prefix: &str, suffixes: &[&str]) -> Vec<String> {
    suffixes.iter().map(|s| format!("{prefix}_{s}")).collect()
}

const LEGS: [&str; 6] = ["1", "2", "3", "4", "5", "6"];

/// The identification columns of a trajectory log's text; `estimated` reads `qhat_c` and
/// `qdhat_c` instead of `q_c` and `qd_c`.
pub fn parse_log(text: &str, name: &str, estimated: bool) -> Result<LogData, DataError> {
    let table = Table::parse(text, name)?;
    let (qp, qdp) = if estimated {
        ("qhat", "qdhat")
    } else {
        ("q", "qd")
    };
    let why = if estimated {
        "--estimated reads the controller's estimates, logged with a non-ideal [sensor]"
    } else {
        "the logged state"
    };
    let t_idx = table.require(&["t".to_string()], "time")?[0];
    let q_idx = table.require(&names(qp, &CHANNELS), why)?;
    let qd_idx = table.require(&names(qdp, &CHANNELS), why)?;
    let force_state = names("force", &LEGS);
    let force_is_state = force_state.iter().all(|c| table.find(c).is_some());
    let f_idx = if force_is_state {
        table.require(&force_state, "actuator forces")?
    } else {
        table.require(
            &names("tau", &LEGS),
            "the log has no leg forces (force_i or tau_i)",
        )?
    };
    let w_idx = table.require(
        &names("d", &["fx", "fy", "fz", "mx", "my", "mz"]),
        "the disturbance wrench",
    )?;
    let check_idx = table
        .require(&names("q", &CHANNELS), "")
        .ok()
        .zip(table.require(&names("leg", &LEGS), "").ok());
    let n = table.rows.len();
    let mut data = LogData {
        name: name.to_string(),
        lines: Vec::with_capacity(n),
        t: Vec::with_capacity(n),
        q: Vec::with_capacity(n),
        qd: Vec::with_capacity(n),
        force: Vec::with_capacity(n),
        force_is_state,
        wrench: Vec::with_capacity(n),
        true_legs: check_idx.as_ref().map(|_| (Vec::new(), Vec::new())),
    };
    for (line, text) in &table.rows {
        let fields = &table.fields(*line, text)?;
        let t = table.number(*line, fields, t_idx)?;
        if let Some(&prev) = data.t.last() {
            if t <= prev {
                return Err(DataError::at(
                    name,
                    *line,
                    format!("time {t} does not increase (previous row: {prev})"),
                ));
            }
        }
        data.lines.push(*line);
        data.t.push(t);
        data.q.push(table.vec6(*line, fields, &q_idx)?);
        data.qd.push(table.vec6(*line, fields, &qd_idx)?);
        data.force.push(table.vec6(*line, fields, &f_idx)?);
        data.wrench.push(table.vec6(*line, fields, &w_idx)?);
        if let (Some((qi, li)), Some((qs, ls))) = (&check_idx, &mut data.true_legs) {
            qs.push(table.vec6(*line, fields, qi)?);
            ls.push(table.vec6(*line, fields, li)?);
        }
    }
    Ok(data)
}

/// One calibration measurement: the tracker's pose and the six encoder lengths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseMeasurement {
    /// 1-based line in the file.
    pub line: usize,
    /// q = [x, y, z, φ, θ, ψ] from the tracker, m and rad.
    pub pose: Vector6<f64>,
    /// Encoder lengths l_meas,i, m.
    pub lengths: Vector6<f64>,
}

/// The poses of a calibration file (columns `x,y,z,phi,theta,psi,l1,…,l6`).
pub fn parse_poses(text: &str, name: &str) -> Result<Vec<PoseMeasurement>, DataError> {
    let table = Table::parse(text, name)?;
    let pose_cols: Vec<String> = CHANNELS.iter().map(|c| c.to_string()).collect();
    let leg_cols: Vec<String> = LEGS.iter().map(|i| format!("l{i}")).collect();
    let p_idx = table.require(&pose_cols, "the tracker's pose")?;
    let l_idx = table.require(&leg_cols, "the encoder lengths")?;
    table
        .rows
        .iter()
        .map(|(line, text)| {
            let fields = &table.fields(*line, text)?;
            Ok(PoseMeasurement {
                line: *line,
                pose: table.vec6(*line, fields, &p_idx)?,
                lengths: table.vec6(*line, fields, &l_idx)?,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_file_errors_name_file_and_line() {
        let head = "x,y,z,phi,theta,psi,l1,l2,l3,l4,l5,l6\n";
        let ok = format!("{head}0,0,0.25,0,0,0,1,1,1,1,1,1\n");
        assert_eq!(parse_poses(&ok, "p.csv").unwrap().len(), 1);
        let bad = format!("{head}0,0,0.25,0,0,0,1,1,1,1,1,1\n0,0,abc,0,0,0,1,1,1,1,1,1\n");
        let e = parse_poses(&bad, "p.csv").unwrap_err();
        assert_eq!(e.line, Some(3));
        assert!(e.to_string().starts_with("p.csv:3: column `z`"), "{e}");
        let nan = format!("{head}0,0,NaN,0,0,0,1,1,1,1,1,1\n");
        assert!(
            parse_poses(&nan, "p.csv")
                .unwrap_err()
                .to_string()
                .contains("NaN")
        );
        let e = parse_poses("x,y,z\n1,2,3\n", "p.csv").unwrap_err();
        assert!(
            e.to_string().contains("missing column(s) phi, theta, psi"),
            "{e}"
        );
        let short = format!("{head}0,0\n");
        assert_eq!(parse_poses(&short, "p.csv").unwrap_err().line, Some(2));
    }
}
