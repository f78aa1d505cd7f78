//! Reading the data of identification and calibration from CSV text, columns by header name.
//!
//! Logs follow the trajectory contract (SPEC §5, §9): `t`, `q_c`/`qd_c` (or `qhat_c`/`qdhat_c`
//! for the controller's estimates), `force_i` where the actuators have state, else `tau_i`,
//! `d_fx … d_mz`, and `leg_i` (used to check the geometry). Pose files for calibration have
//! `x,y,z,phi,theta,psi,l1,…,l6`. Errors name the file and line.
//!
//! Files are streamed line by line ([`read_log`], [`read_poses`]), never held whole:
//!
//! | limit | value | what |
//! |---|---|---|
//! | [`MAX_DATA_FILE_BYTES`] | 1 GiB | size of a log or pose file |
//! | [`MAX_LINE_BYTES`] | 1 MiB | length of one line |
//! | [`MAX_ROWS`] | 10⁷ | data rows of a log |
//! | [`MAX_POSES`] | 10⁶ | poses of a pose file |
//!
//! Every column name of a header is unique, and a file has at least one data row.

use crate::errors::DataError;
use nalgebra::Vector6;
use std::f64::consts::PI;
use std::io::BufRead;
use stewart_sim::data_file::CsvFile;
use stewart_sim::log_reader::{TrajectoryReader, group};

/// Most data rows read from one log.
pub use stewart_sim::log_reader::MAX_LOG_ROWS as MAX_ROWS;

/// Most poses read from one calibration file.
pub const MAX_POSES: usize = 1_000_000;

pub use stewart_sim::data_file::{MAX_DATA_FILE_BYTES, MAX_LINE_BYTES};

/// Longest row `stewart calibration-data` writes: 12 numbers of at most 24 characters
/// (`{:?}` of an f64), 11 commas and a newline.
pub const MAX_POSE_ROW_BYTES: u64 = 12 * 24 + 12;

const _: () = assert!(MAX_POSES as u64 * MAX_POSE_ROW_BYTES < MAX_DATA_FILE_BYTES);

/// Channel names of q, in order (the log's).
pub use stewart_sim::trajectory::CHANNELS;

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

const LEGS: [&str; 6] = ["1", "2", "3", "4", "5", "6"];

/// The identification columns of a trajectory log's text; `estimated` reads `qhat_c` and
/// `qdhat_c` instead of `q_c` and `qd_c`.
pub fn parse_log(text: &str, name: &str, estimated: bool) -> Result<LogData, DataError> {
    read_log(text.as_bytes(), name, estimated)
}

/// The identification columns of a trajectory log streamed from `reader` line by line (see
/// [`parse_log`]); at most [`MAX_DATA_FILE_BYTES`] and [`MAX_ROWS`] rows.
pub fn read_log<R: BufRead>(reader: R, name: &str, estimated: bool) -> Result<LogData, DataError> {
    let mut log = TrajectoryReader::new(reader, name)?;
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
    log.require_finite(&["t".to_string()], "time")?;
    log.require_finite(&group(qp, false), why)?;
    log.require_finite(&group(qdp, false), why)?;
    let force_is_state = group("force", true).iter().all(|c| log.has(c));
    if force_is_state {
        log.require_finite(&group("force", true), "actuator forces")?;
    } else {
        log.require_finite(
            &group("tau", true),
            "the log has no leg forces (force_i or tau_i)",
        )?;
    }
    let wrench: Vec<String> = ["fx", "fy", "fz", "mx", "my", "mz"]
        .iter()
        .map(|w| format!("d_{w}"))
        .collect();
    log.require_finite(&wrench, "the disturbance wrench")?;
    let (true_q, true_legs) = (group("q", false), group("leg", true));
    let check = log.require(&true_q, "").is_ok() && log.require(&true_legs, "").is_ok();
    if check {
        log.require_finite(&true_q, "")?;
        log.require_finite(&true_legs, "")?;
    }
    let mut data = LogData {
        name: name.to_string(),
        lines: Vec::new(),
        t: Vec::new(),
        q: Vec::new(),
        qd: Vec::new(),
        force: Vec::new(),
        force_is_state,
        wrench: Vec::new(),
        true_legs: check.then(|| (Vec::new(), Vec::new())),
    };
    let v6 = |a: &[f64; 6]| Vector6::from_row_slice(a);
    while let Some(row) = log.next_row()? {
        data.lines.push(log.line());
        data.t.push(row.t);
        let (q, qd) = if estimated {
            (&row.qhat, &row.qdhat)
        } else {
            (&row.q, &row.qd)
        };
        data.q.push(v6(q));
        data.qd.push(v6(qd));
        data.force
            .push(v6(if force_is_state { &row.force } else { &row.tau }));
        data.wrench.push(v6(&row.disturbance));
        if let Some((qs, ls)) = &mut data.true_legs {
            qs.push(v6(&row.q));
            ls.push(v6(&row.legs));
        }
    }
    if data.t.is_empty() {
        return Err(log.no_rows("samples"));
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
    read_poses(text.as_bytes(), name)
}

/// The poses of a calibration file streamed from `reader` line by line (see
/// [`parse_poses`]); at most [`MAX_DATA_FILE_BYTES`] and [`MAX_POSES`] rows. Every leg
/// length must be > 0 m and every angle within ±π rad.
pub fn read_poses<R: BufRead>(reader: R, name: &str) -> Result<Vec<PoseMeasurement>, DataError> {
    let mut table = CsvFile::new(reader, name, "pose")?;
    let pose_cols: Vec<String> = CHANNELS.iter().map(|c| c.to_string()).collect();
    let leg_cols: Vec<String> = LEGS.iter().map(|i| format!("l{i}")).collect();
    let p_idx = table.require(&pose_cols, "the tracker's pose")?;
    let l_idx = table.require(&leg_cols, "the encoder lengths")?;
    let mut poses = Vec::new();
    while let Some(record) = table.next_record()? {
        let line = record.line;
        if poses.len() == MAX_POSES {
            return Err(DataError::at(
                name,
                line,
                format!("more than {MAX_POSES} poses"),
            ));
        }
        let pose = record.vec6(&p_idx)?;
        let lengths = record.vec6(&l_idx)?;
        for k in 3..6 {
            if pose[k].abs() > PI {
                return Err(DataError::at(
                    name,
                    line,
                    format!(
                        "column `{}` is {}: tracker angles in radians within ±π",
                        CHANNELS[k], pose[k]
                    ),
                ));
            }
        }
        if let Some(k) = (0..6).find(|&k| lengths[k] <= 0.0) {
            return Err(DataError::at(
                name,
                line,
                format!(
                    "column `l{}` is {}: a leg length must be > 0 m",
                    k + 1,
                    lengths[k]
                ),
            ));
        }
        poses.push(PoseMeasurement {
            line,
            pose,
            lengths,
        });
    }
    if poses.is_empty() {
        return Err(table.no_rows("poses"));
    }
    Ok(poses)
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

    /// A repeated column name, impossible lengths and angles, and a header without rows are
    /// errors with the file, the line and the column.
    #[test]
    fn pose_files_with_impossible_content_are_refused() {
        let head = "x,y,z,phi,theta,psi,l1,l2,l3,l4,l5,l6";
        let e = parse_poses(
            &format!("{head},l3\n0,0,0.25,0,0,0,1,1,1,1,1,1,2\n"),
            "p.csv",
        )
        .unwrap_err();
        assert_eq!(e.line, Some(1));
        assert!(
            e.to_string()
                .starts_with("p.csv:1: column `l3` appears twice"),
            "{e}"
        );
        let e = parse_poses(&format!("\n{head}\n"), "p.csv").unwrap_err();
        assert!(e.to_string().starts_with("p.csv: no data rows"), "{e}");
        for (row, needle) in [
            (
                "0,0,0.25,0,0,0,1,1,0,1,1,1",
                "p.csv:2: column `l3` is 0: a leg length must be > 0 m",
            ),
            (
                "0,0,0.25,0,0,0,1,1,1,1,1,-0.5",
                "p.csv:2: column `l6` is -0.5",
            ),
            (
                "0,0,0.25,0,3.2,0,1,1,1,1,1,1",
                "p.csv:2: column `theta` is 3.2: tracker angles in radians within ±π",
            ),
            ("0,0,0.25,-4,0,0,1,1,1,1,1,1", "p.csv:2: column `phi` is -4"),
            (
                "0,0,0.25,0,0,inf,1,1,1,1,1,1",
                "p.csv:2: column `psi` is inf, not a finite",
            ),
        ] {
            let e = parse_poses(&format!("{head}\n{row}\n"), "p.csv").unwrap_err();
            assert!(e.to_string().starts_with(needle), "{e}");
        }
        let pi = std::f64::consts::PI;
        let edge = format!("{head}\r\n0,0,0.25,{pi:?},{:?},0,1,1,1,1,1,1\r\n", -pi);
        assert_eq!(parse_poses(&edge, "p.csv").unwrap().len(), 1);
    }

    /// A reader of `lines` lines of `width` spaces each, then `tail`: blank lines the parser
    /// skips, produced without holding the file.
    struct Padding {
        line: Vec<u8>,
        lines: usize,
        at: usize,
        tail: std::io::Cursor<Vec<u8>>,
    }

    impl std::io::Read for Padding {
        fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
            let width = self.line.len();
            let total = width * self.lines;
            if self.at == total {
                return self.tail.read(out);
            }
            let off = self.at % width;
            let n = out.len().min(width - off);
            out[..n].copy_from_slice(&self.line[off..off + n]);
            self.at += n;
            Ok(n)
        }
    }

    fn padded(width: usize, lines: usize, tail: &str) -> std::io::BufReader<Padding> {
        let mut line = vec![b' '; width - 1];
        line.push(b'\n');
        std::io::BufReader::new(Padding {
            line,
            lines,
            at: 0,
            tail: std::io::Cursor::new(tail.as_bytes().to_vec()),
        })
    }

    /// Files are streamed: up to 1 GiB is read (past the 64 MiB of config files), one byte
    /// more is refused at its line, as is a line past 1 MiB or an endless stream of zeros.
    #[test]
    fn data_files_are_streamed_up_to_the_size_cap() {
        let head = "x,y,z,phi,theta,psi,l1,l2,l3,l4,l5,l6\n";
        let row = "0,0,0.25,0,0,0,1,1,1,1,1,1\n";
        let tail = format!("{head}{row}");
        let width = 1 << 20;
        let fill = (MAX_DATA_FILE_BYTES as usize - tail.len()) / width;
        let fits = read_poses(padded(width, fill, &tail), "big.csv").unwrap();
        assert_eq!(fits.len(), 1);
        assert_eq!(fits[0].line, fill + 2);
        let pad = MAX_DATA_FILE_BYTES as usize - fill * width - tail.len();
        let exact = format!("{}\n{tail}", " ".repeat(pad - 1));
        assert_eq!(
            read_poses(padded(width, fill, &exact), "big.csv")
                .unwrap()
                .len(),
            1
        );
        let over = format!("{} \n{tail}", " ".repeat(pad - 1));
        let e = read_poses(padded(width, fill, &over), "big.csv").unwrap_err();
        assert!(
            e.to_string()
                .contains("larger than the pose file limit of 1024 MiB"),
            "{e}"
        );
        let long = format!("{}\n", "x".repeat(MAX_LINE_BYTES + 1));
        let e = parse_poses(&long, "long.csv").unwrap_err();
        assert_eq!(e.line, Some(1));
        assert!(
            e.to_string()
                .contains("line longer than the limit of 1 MiB"),
            "{e}"
        );
        let zeros = std::io::BufReader::new(std::io::repeat(0));
        let e = read_log(zeros, "/dev/zero", false).unwrap_err();
        assert!(e.to_string().starts_with("/dev/zero:1: line longer"), "{e}");
        let e = read_poses(&[0xff, b'\n'][..], "bin.csv").unwrap_err();
        assert!(e.to_string().starts_with("bin.csv:1: not UTF-8"), "{e}");
        let bom = format!("\u{feff}{head}{row}");
        assert_eq!(parse_poses(&bom, "bom.csv").unwrap().len(), 1);
    }
}
