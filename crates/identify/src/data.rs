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
use std::io::{BufRead, Read};

/// Most data rows read from one log.
pub const MAX_ROWS: usize = 10_000_000;

/// Most poses read from one calibration file.
pub const MAX_POSES: usize = 1_000_000;

/// Largest log or pose file the readers take: 1 GiB. A 60-s excitation logged by
/// `stewart simulate` is about 83 MB and a million poses of `stewart calibration-data` at most
/// [`MAX_POSE_ROW_BYTES`] each; the file is streamed line by line, never held whole.
pub const MAX_DATA_FILE_BYTES: u64 = 1 << 30;

/// Longest line a log or pose file may have: 1 MiB (a trajectory log's row is a few KiB).
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// Longest row `stewart calibration-data` writes: 12 numbers of at most 24 characters
/// (`{:?}` of an f64), 11 commas and a newline.
pub const MAX_POSE_ROW_BYTES: u64 = 12 * 24 + 12;

const _: () = assert!(MAX_POSES as u64 * MAX_POSE_ROW_BYTES < MAX_DATA_FILE_BYTES);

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

/// The non-blank lines of a CSV stream, one at a time, each at most [`MAX_LINE_BYTES`], the
/// whole at most [`MAX_DATA_FILE_BYTES`].
struct Lines<'a, R> {
    reader: R,
    name: &'a str,
    /// What kind of file (`log`, `pose`) for the size error.
    what: &'a str,
    /// 1-based number of the last line read.
    line: usize,
    /// Bytes read so far.
    bytes: u64,
    buf: Vec<u8>,
}

impl<'a, R: BufRead> Lines<'a, R> {
    fn new(reader: R, name: &'a str, what: &'a str) -> Self {
        Self {
            reader,
            name,
            what,
            line: 0,
            bytes: 0,
            buf: Vec::new(),
        }
    }

    /// The next non-blank line and its 1-based number, without its line ending (and, on
    /// line 1, without a UTF-8 byte order mark).
    fn next_line(&mut self) -> Result<Option<(usize, &str)>, DataError> {
        let (start, end) = loop {
            self.buf.clear();
            let n = (&mut self.reader)
                .take(MAX_LINE_BYTES as u64 + 2)
                .read_until(b'\n', &mut self.buf)
                .map_err(|e| DataError::file(self.name, e.to_string()))?;
            if n == 0 {
                return Ok(None);
            }
            self.line += 1;
            self.bytes += n as u64;
            if self.bytes > MAX_DATA_FILE_BYTES {
                return Err(DataError::at(
                    self.name,
                    self.line,
                    format!(
                        "larger than the {} file limit of {} MiB",
                        self.what,
                        MAX_DATA_FILE_BYTES >> 20
                    ),
                ));
            }
            let mut end = self.buf.len();
            if self.buf[..end].ends_with(b"\n") {
                end -= 1;
            }
            if self.buf[..end].ends_with(b"\r") {
                end -= 1;
            }
            if end > MAX_LINE_BYTES {
                return Err(DataError::at(
                    self.name,
                    self.line,
                    format!("line longer than the limit of {} MiB", MAX_LINE_BYTES >> 20),
                ));
            }
            let start = if self.line == 1 && self.buf.starts_with(BOM) {
                BOM.len()
            } else {
                0
            };
            if !self.buf[start..end].iter().all(u8::is_ascii_whitespace) {
                break (start, end);
            }
        };
        let text = std::str::from_utf8(&self.buf[start..end]).map_err(|e| {
            DataError::at(
                self.name,
                self.line,
                format!(
                    "not UTF-8 text (invalid byte at column {})",
                    start + e.valid_up_to() + 1
                ),
            )
        })?;
        Ok(Some((self.line, text)))
    }
}

/// The UTF-8 byte order mark, dropped from the start of a file.
const BOM: &[u8] = "\u{feff}".as_bytes();

/// A CSV table's header: the column names, checked to be unique.
struct Table<'a> {
    name: &'a str,
    header: Vec<String>,
}

impl<'a> Table<'a> {
    /// The header (the first non-blank line) of `lines`.
    fn parse<R: BufRead>(lines: &mut Lines<'a, R>) -> Result<Self, DataError> {
        let name = lines.name;
        let (line, text) = lines
            .next_line()?
            .ok_or_else(|| DataError::file(name, "empty file: no header row"))?;
        let header: Vec<String> = text.split(',').map(|h| h.trim().to_string()).collect();
        for (j, h) in header.iter().enumerate() {
            if let Some(i) = header[..j].iter().position(|g| g == h) {
                return Err(DataError::at(
                    name,
                    line,
                    format!(
                        "column `{h}` appears twice (fields {} and {}); every column name must be unique",
                        i + 1,
                        j + 1
                    ),
                ));
            }
        }
        Ok(Self { name, header })
    }

    /// The fields of a data line, checked against the header's width.
    fn fields<'t>(&self, line: usize, text: &'t str) -> Result<Vec<&'t str>, DataError> {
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
        self.header.iter().position(|h| h == column)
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

    /// The error of a file whose header is its only line.
    fn no_rows(&self, what: &str) -> DataError {
        DataError::file(
            self.name,
            format!("no data rows: the file has a header and no {what}"),
        )
    }
}

fn names(prefix: &str, suffixes: &[&str]) -> Vec<String> {
    suffixes.iter().map(|s| format!("{prefix}_{s}")).collect()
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
    let mut lines = Lines::new(reader, name, "log");
    let table = Table::parse(&mut lines)?;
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
    let mut data = LogData {
        name: name.to_string(),
        lines: Vec::new(),
        t: Vec::new(),
        q: Vec::new(),
        qd: Vec::new(),
        force: Vec::new(),
        force_is_state,
        wrench: Vec::new(),
        true_legs: check_idx.as_ref().map(|_| (Vec::new(), Vec::new())),
    };
    while let Some((line, text)) = lines.next_line()? {
        if data.t.len() == MAX_ROWS {
            return Err(DataError::at(
                name,
                line,
                format!("more than {MAX_ROWS} data rows"),
            ));
        }
        let fields = &table.fields(line, text)?;
        let t = table.number(line, fields, t_idx)?;
        if let Some(&prev) = data.t.last() {
            if t <= prev {
                return Err(DataError::at(
                    name,
                    line,
                    format!("time {t} does not increase (previous row: {prev})"),
                ));
            }
        }
        data.lines.push(line);
        data.t.push(t);
        data.q.push(table.vec6(line, fields, &q_idx)?);
        data.qd.push(table.vec6(line, fields, &qd_idx)?);
        data.force.push(table.vec6(line, fields, &f_idx)?);
        data.wrench.push(table.vec6(line, fields, &w_idx)?);
        if let (Some((qi, li)), Some((qs, ls))) = (&check_idx, &mut data.true_legs) {
            qs.push(table.vec6(line, fields, qi)?);
            ls.push(table.vec6(line, fields, li)?);
        }
    }
    if data.t.is_empty() {
        return Err(table.no_rows("samples"));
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
    let mut lines = Lines::new(reader, name, "pose");
    let table = Table::parse(&mut lines)?;
    let pose_cols: Vec<String> = CHANNELS.iter().map(|c| c.to_string()).collect();
    let leg_cols: Vec<String> = LEGS.iter().map(|i| format!("l{i}")).collect();
    let p_idx = table.require(&pose_cols, "the tracker's pose")?;
    let l_idx = table.require(&leg_cols, "the encoder lengths")?;
    let mut poses = Vec::new();
    while let Some((line, text)) = lines.next_line()? {
        if poses.len() == MAX_POSES {
            return Err(DataError::at(
                name,
                line,
                format!("more than {MAX_POSES} poses"),
            ));
        }
        let fields = &table.fields(line, text)?;
        let pose = table.vec6(line, fields, &p_idx)?;
        let lengths = table.vec6(line, fields, &l_idx)?;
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

    impl Read for Padding {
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
