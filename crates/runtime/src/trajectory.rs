//! The trajectory log of SPEC §5: one row per control step, written as CSV.

use std::io::Write;

/// Channel names of the generalised coordinates, in order.
pub const CHANNELS: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];

/// Wrench component names of the disturbance columns, in order.
pub const WRENCH: [&str; 6] = ["fx", "fy", "fz", "mx", "my", "mz"];

/// One row of the trajectory log: everything at t_k, before row k's `tau` is applied.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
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
    /// Sliding variable σ = α∘e + ė.
    pub sigma: [f64; 6],
    /// Surface slopes α.
    pub alpha: [f64; 6],
    /// Reaching gains Γ.
    pub gamma: [f64; 6],
    /// Commanded leg forces Ĵ⁻ᵀQ before clamping, N.
    pub tau_cmd: [f64; 6],
    /// Applied (saturated) leg forces, N.
    pub tau: [f64; 6],
    /// Leg lengths, m.
    pub legs: [f64; 6],
    /// Disturbance wrench at P in frame A: [fx, fy, fz, mx, my, mz].
    pub disturbance: [f64; 6],
}

/// The column names of the trajectory CSV, in SPEC §5 order.
pub fn csv_header() -> Vec<String> {
    let mut cols = vec!["t".to_string()];
    for prefix in [
        "q", "qd", "ref", "refd", "refdd", "e", "ed", "sigma", "alpha", "gamma",
    ] {
        cols.extend(CHANNELS.iter().map(|c| format!("{prefix}_{c}")));
    }
    for i in 1..=6 {
        cols.push(format!("tau_cmd_{i}"));
        cols.push(format!("tau_{i}"));
        cols.push(format!("leg_{i}"));
    }
    cols.extend(WRENCH.iter().map(|w| format!("d_{w}")));
    cols
}

impl Row {
    /// Number of CSV columns of a row.
    pub const COLUMNS: usize = 1 + 10 * 6 + 18 + 6;

    /// Writes the row as one CSV line with round-trip f64 formatting.
    pub fn write_csv<W: Write>(&self, out: &mut W) -> std::io::Result<()> {
        self.write_csv_fields(out)?;
        writeln!(out)
    }

    /// Writes the row's fields, comma-separated, without the line end (for logs with extra columns).
    pub fn write_csv_fields<W: Write>(&self, out: &mut W) -> std::io::Result<()> {
        write!(out, "{}", self.t)?;
        for block in [
            &self.q,
            &self.qd,
            &self.reference,
            &self.reference_d,
            &self.reference_dd,
            &self.e,
            &self.ed,
            &self.sigma,
            &self.alpha,
            &self.gamma,
        ] {
            for v in block {
                write!(out, ",{v}")?;
            }
        }
        for i in 0..6 {
            write!(out, ",{},{},{}", self.tau_cmd[i], self.tau[i], self.legs[i])?;
        }
        for v in &self.disturbance {
            write!(out, ",{v}")?;
        }
        Ok(())
    }
}

/// A whole run in memory: the rows of the log, in time order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// Rows, one per control step.
    pub rows: Vec<Row>,
}

impl Trajectory {
    /// Writes the header and all rows as CSV.
    pub fn write_csv<W: Write>(&self, out: &mut W) -> std::io::Result<()> {
        writeln!(out, "{}", csv_header().join(","))?;
        for row in &self.rows {
            row.write_csv(out)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_matches_row_width() {
        assert_eq!(csv_header().len(), Row::COLUMNS);
        let mut buf = Vec::new();
        Row::default().write_csv(&mut buf).unwrap();
        let line = String::from_utf8(buf).unwrap();
        assert_eq!(line.trim_end().split(',').count(), Row::COLUMNS);
    }

    #[test]
    fn floats_round_trip() {
        let row = Row {
            t: 0.1 + 0.2,
            ..Row::default()
        };
        let mut buf = Vec::new();
        row.write_csv(&mut buf).unwrap();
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
