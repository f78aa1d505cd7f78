//! The trajectory log of SPEC §5: one row per control step, written as CSV.
//!
//! The columns are SPEC §5's, with the controller's declared diagnostics between `ed_*` and
//! `tau_cmd_1` (for the sliding mode controller `sigma_*`, `alpha_*`, `gamma_*`, exactly
//! SPEC §5's order).

use std::io::Write;
use stewart_config::names::check_name;
pub use stewart_smc::{CHANNELS, MAX_DIAGNOSTICS};

/// Wrench component names of the disturbance columns, in order.
pub const WRENCH: [&str; 6] = ["fx", "fy", "fz", "mx", "my", "mz"];

/// One row of the trajectory log: everything at t_k, before row k's `tau` is applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Time t_k, s.
    pub t: f64,
    /// Generalised coordinates q = [x, y, z, φ, θ, ψ].
    pub q: [f64; 6],
    /// Generalised velocities q̇.
    pub qd: [f64; 6],
    /// Reference q_ref.
    pub reference: [f64; 6],
    /// Reference velocity q̇_ref.
    pub reference_d: [f64; 6],
    /// Reference acceleration q̈_ref.
    pub reference_dd: [f64; 6],
    /// Tracking error e = q_ref − q.
    pub e: [f64; 6],
    /// Error rate ė = q̇_ref − q̇.
    pub ed: [f64; 6],
    /// The controller's diagnostics (the first [`LogColumns::diagnostics`]`.len()` are used).
    pub diagnostics: [f64; MAX_DIAGNOSTICS],
    /// Commanded leg forces Ĵ⁻ᵀQ before clamping, N.
    pub tau_cmd: [f64; 6],
    /// Applied (saturated) leg forces, N.
    pub tau: [f64; 6],
    /// Leg lengths, m.
    pub legs: [f64; 6],
    /// Disturbance wrench at P in frame A: [fx, fy, fz, mx, my, mz].
    pub disturbance: [f64; 6],
    /// Actuator forces f at t_k, N (the log's `force_i`, with an actuator model).
    pub force: [f64; 6],
    /// The controller's pose estimate q̂ (`qhat_*`, with a non-ideal sensor).
    pub qhat: [f64; 6],
    /// The controller's velocity estimate (`qdhat_*`, with a non-ideal sensor).
    pub qdhat: [f64; 6],
    /// The encoder readings l̃, m (`lmeas_i`, with leg encoders).
    pub lmeas: [f64; 6],
    /// The end-stop forces on the legs, N, positive extending (`stop_i`, with a spring stop).
    pub stop: [f64; 6],
}

impl Default for Row {
    fn default() -> Self {
        Self {
            t: 0.0,
            q: [0.0; 6],
            qd: [0.0; 6],
            reference: [0.0; 6],
            reference_d: [0.0; 6],
            reference_dd: [0.0; 6],
            e: [0.0; 6],
            ed: [0.0; 6],
            diagnostics: [0.0; MAX_DIAGNOSTICS],
            tau_cmd: [0.0; 6],
            tau: [0.0; 6],
            legs: [0.0; 6],
            disturbance: [0.0; 6],
            force: [0.0; 6],
            qhat: [0.0; 6],
            qdhat: [0.0; 6],
            lmeas: [0.0; 6],
            stop: [0.0; 6],
        }
    }
}

/// Which SPEC §9 and §13 column groups a log has after SPEC §5's columns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HardwareColumns {
    /// `force_1..6`: an actuator model is configured.
    pub force: bool,
    /// `qhat_*`, `qdhat_*`: the sensor is not ideal.
    pub estimate: bool,
    /// `lmeas_1..6`: the sensor is leg encoders.
    pub encoders: bool,
    /// `stop_1..6`: the legs have a spring end stop (SPEC §13).
    pub stop: bool,
}

impl HardwareColumns {
    /// The column names, in order.
    pub fn names(&self) -> Vec<String> {
        let mut cols = Vec::new();
        if self.force {
            cols.extend((1..=6).map(|i| format!("force_{i}")));
        }
        if self.estimate {
            cols.extend(stewart_smc::channel_columns("qhat"));
            cols.extend(stewart_smc::channel_columns("qdhat"));
        }
        if self.encoders {
            cols.extend((1..=6).map(|i| format!("lmeas_{i}")));
        }
        if self.stop {
            cols.extend((1..=6).map(|i| format!("stop_{i}")));
        }
        cols
    }

    /// The blocks of a row these columns hold, in order.
    fn blocks<'a>(&self, row: &'a Row) -> impl Iterator<Item = &'a [f64; 6]> {
        let take = [
            self.force,
            self.estimate,
            self.estimate,
            self.encoders,
            self.stop,
        ];
        [&row.force, &row.qhat, &row.qdhat, &row.lmeas, &row.stop]
            .into_iter()
            .zip(take)
            .filter_map(|(b, t)| t.then_some(b))
    }

    fn len(&self) -> usize {
        6 * (usize::from(self.force)
            + 2 * usize::from(self.estimate)
            + usize::from(self.encoders)
            + usize::from(self.stop))
    }
}

/// The columns of a log: SPEC §5's with the controller's diagnostics in their place.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogColumns {
    diagnostics: Vec<String>,
    hardware: HardwareColumns,
}

impl LogColumns {
    /// Columns with the given diagnostic names: at most [`MAX_DIAGNOSTICS`], each a valid,
    /// unique name that is not one of SPEC §5's own columns.
    pub fn new(diagnostics: Vec<String>) -> Result<Self, String> {
        if diagnostics.len() > MAX_DIAGNOSTICS {
            return Err(format!(
                "the controller declares {} diagnostics; at most {MAX_DIAGNOSTICS} fit the log and the command payload",
                diagnostics.len()
            ));
        }
        let fixed = Self::default().header();
        let mut seen = std::collections::BTreeSet::new();
        for name in &diagnostics {
            check_name(name).map_err(|m| format!("diagnostic name {m}"))?;
            if fixed.contains(name) || !seen.insert(name.as_str()) {
                return Err(format!("diagnostic name `{name}` repeats a column"));
            }
        }
        Ok(Self {
            diagnostics,
            hardware: HardwareColumns::default(),
        })
    }

    /// The same columns with SPEC §9's groups after SPEC §5's columns.
    pub fn with_hardware(mut self, hardware: HardwareColumns) -> Self {
        self.hardware = hardware;
        self
    }

    /// The SPEC §9 column groups of this log.
    pub fn hardware(&self) -> HardwareColumns {
        self.hardware
    }

    /// The sliding mode controller's columns: `sigma_*`, `alpha_*`, `gamma_*` (SPEC §5).
    pub fn sliding_mode() -> Self {
        let names = ["sigma", "alpha", "gamma"]
            .iter()
            .flat_map(|p| stewart_smc::channel_columns(p))
            .collect();
        Self {
            diagnostics: names,
            hardware: HardwareColumns::default(),
        }
    }

    /// The diagnostic names, in order.
    pub fn diagnostics(&self) -> &[String] {
        &self.diagnostics
    }

    /// Index into [`Row::diagnostics`] of the six columns `prefix_x … prefix_psi`, if the
    /// controller declares them in that order.
    pub fn group(&self, prefix: &str) -> Option<usize> {
        let first = format!("{prefix}_{}", CHANNELS[0]);
        let start = self.diagnostics.iter().position(|n| *n == first)?;
        let all = stewart_smc::channel_columns(prefix)
            .enumerate()
            .all(|(i, name)| self.diagnostics.get(start + i) == Some(&name));
        all.then_some(start)
    }

    /// The column names, in order.
    pub fn header(&self) -> Vec<String> {
        let mut cols = vec!["t".to_string()];
        for prefix in ["q", "qd", "ref", "refd", "refdd", "e", "ed"] {
            cols.extend(stewart_smc::channel_columns(prefix));
        }
        cols.extend(self.diagnostics.iter().cloned());
        for i in 1..=6 {
            cols.push(format!("tau_cmd_{i}"));
            cols.push(format!("tau_{i}"));
            cols.push(format!("leg_{i}"));
        }
        cols.extend(WRENCH.iter().map(|w| format!("d_{w}")));
        cols.extend(self.hardware.names());
        cols
    }

    /// Number of columns.
    pub fn len(&self) -> usize {
        1 + 7 * 6 + self.diagnostics.len() + 18 + 6 + self.hardware.len()
    }

    /// Never true: a log always has its time and state columns.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Writes the row as one CSV line with round-trip f64 formatting.
    pub fn write_row<W: Write>(&self, row: &Row, out: &mut W) -> std::io::Result<()> {
        self.write_fields(row, out)?;
        writeln!(out)
    }

    /// Writes the row's fields, comma-separated, without the line end (for logs with extra columns).
    pub fn write_fields<W: Write>(&self, row: &Row, out: &mut W) -> std::io::Result<()> {
        write!(out, "{}", row.t)?;
        for block in [
            &row.q,
            &row.qd,
            &row.reference,
            &row.reference_d,
            &row.reference_dd,
            &row.e,
            &row.ed,
        ] {
            for v in block {
                write!(out, ",{v}")?;
            }
        }
        for v in &row.diagnostics[..self.diagnostics.len()] {
            write!(out, ",{v}")?;
        }
        for i in 0..6 {
            write!(out, ",{},{},{}", row.tau_cmd[i], row.tau[i], row.legs[i])?;
        }
        for v in &row.disturbance {
            write!(out, ",{v}")?;
        }
        for block in self.hardware.blocks(row) {
            for v in block {
                write!(out, ",{v}")?;
            }
        }
        Ok(())
    }
}

impl Default for LogColumns {
    /// No diagnostics.
    fn default() -> Self {
        Self {
            diagnostics: Vec::new(),
            hardware: HardwareColumns::default(),
        }
    }
}

/// A whole run in memory: the rows of the log, in time order, and their columns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// The log's columns (which diagnostics the rows carry).
    pub columns: LogColumns,
    /// Rows, one per control step (or every n-th of a long run).
    pub rows: Vec<Row>,
}

impl Trajectory {
    /// Writes the header and all rows as CSV.
    pub fn write_csv<W: Write>(&self, out: &mut W) -> std::io::Result<()> {
        writeln!(out, "{}", self.columns.header().join(","))?;
        for row in &self.rows {
            self.columns.write_row(row, out)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_matches_row_width() {
        for columns in [LogColumns::default(), LogColumns::sliding_mode()] {
            assert_eq!(columns.header().len(), columns.len());
            let mut buf = Vec::new();
            columns.write_row(&Row::default(), &mut buf).unwrap();
            let line = String::from_utf8(buf).unwrap();
            assert_eq!(line.trim_end().split(',').count(), columns.len());
        }
    }

    #[test]
    fn sliding_mode_columns_are_spec_order() {
        let header = LogColumns::sliding_mode().header();
        let at = |n: &str| header.iter().position(|h| h == n).unwrap();
        assert_eq!(at("sigma_x"), at("ed_psi") + 1);
        assert_eq!(at("alpha_x"), at("sigma_psi") + 1);
        assert_eq!(at("gamma_x"), at("alpha_psi") + 1);
        assert_eq!(at("tau_cmd_1"), at("gamma_psi") + 1);
        assert_eq!(LogColumns::sliding_mode().group("alpha"), Some(6));
        assert_eq!(LogColumns::sliding_mode().group("kp"), None);
    }

    #[test]
    fn bad_diagnostic_names_are_refused() {
        assert!(LogColumns::new(vec!["q_x".into()]).is_err());
        assert!(LogColumns::new(vec!["a".into(), "a".into()]).is_err());
        assert!(LogColumns::new(vec!["a b".into()]).is_err());
        assert!(LogColumns::new((0..19).map(|i| format!("d{i}")).collect()).is_err());
        assert!(LogColumns::new(vec!["kp_x".into()]).is_ok());
    }

    #[test]
    fn floats_round_trip() {
        let row = Row {
            t: 0.1 + 0.2,
            ..Row::default()
        };
        let mut buf = Vec::new();
        LogColumns::default().write_row(&row, &mut buf).unwrap();
        let first: f64 = String::from_utf8(buf)
            .unwrap()
            .split(',')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(first, 0.1 + 0.2);
    }
}

impl LogColumns {
    /// The row's values in the order of [`LogColumns::header`] (the numbers
    /// [`LogColumns::write_fields`] writes), appended to `out`.
    pub fn values_into(&self, row: &Row, out: &mut Vec<f64>) {
        out.push(row.t);
        for block in [
            &row.q,
            &row.qd,
            &row.reference,
            &row.reference_d,
            &row.reference_dd,
            &row.e,
            &row.ed,
        ] {
            out.extend_from_slice(block);
        }
        out.extend_from_slice(&row.diagnostics[..self.diagnostics.len()]);
        for i in 0..6 {
            out.extend_from_slice(&[row.tau_cmd[i], row.tau[i], row.legs[i]]);
        }
        out.extend_from_slice(&row.disturbance);
        for block in self.hardware.blocks(row) {
            out.extend_from_slice(block);
        }
    }

    /// The row whose [`LogColumns::values_into`] are `values` (groups the log does not have
    /// stay zero); `None` unless there are exactly [`LogColumns::len`] values.
    pub fn row_from_values(&self, values: &[f64]) -> Option<Row> {
        if values.len() != self.len() {
            return None;
        }
        let mut row = Row {
            t: values[0],
            ..Row::default()
        };
        let mut at = 1;
        let six = |at: &mut usize| {
            let mut b = [0.0; 6];
            b.copy_from_slice(&values[*at..*at + 6]);
            *at += 6;
            b
        };
        row.q = six(&mut at);
        row.qd = six(&mut at);
        row.reference = six(&mut at);
        row.reference_d = six(&mut at);
        row.reference_dd = six(&mut at);
        row.e = six(&mut at);
        row.ed = six(&mut at);
        let n = self.diagnostics.len();
        row.diagnostics[..n].copy_from_slice(&values[at..at + n]);
        at += n;
        for i in 0..6 {
            row.tau_cmd[i] = values[at];
            row.tau[i] = values[at + 1];
            row.legs[i] = values[at + 2];
            at += 3;
        }
        row.disturbance = six(&mut at);
        let hw = self.hardware;
        if hw.force {
            row.force = six(&mut at);
        }
        if hw.estimate {
            row.qhat = six(&mut at);
            row.qdhat = six(&mut at);
        }
        if hw.encoders {
            row.lmeas = six(&mut at);
        }
        if hw.stop {
            row.stop = six(&mut at);
        }
        Some(row)
    }
}

#[cfg(test)]
mod value_tests {
    use super::*;

    #[test]
    fn values_follow_the_header_and_round_trip_to_the_same_line() {
        let hw = HardwareColumns {
            force: true,
            estimate: true,
            encoders: true,
            stop: true,
        };
        let columns = LogColumns::new(vec!["kp_x".into(), "kd_x".into()])
            .unwrap()
            .with_hardware(hw);
        let mut values: Vec<f64> = (0..columns.len()).map(|i| i as f64 + 0.5).collect();
        values[0] = 0.1 + 0.2;
        let row = columns.row_from_values(&values).unwrap();
        let mut again = Vec::new();
        columns.values_into(&row, &mut again);
        assert_eq!(again, values);
        let mut line = Vec::new();
        columns.write_fields(&row, &mut line).unwrap();
        let parsed: Vec<f64> = String::from_utf8(line)
            .unwrap()
            .split(',')
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(parsed, values);
        assert!(columns.row_from_values(&values[1..]).is_none());
    }
}
