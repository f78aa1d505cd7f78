//! CSV data files with a header row, read line by line with bounds: the lines of a file, its
//! header (column names, each once) and its records, columns by name. Errors name the file
//! and line. The trajectory log's reader (`log_reader`) and identification's pose
//! files are read through it.
//!
//! | limit | value | what |
//! |---|---|---|
//! | [`MAX_DATA_FILE_BYTES`] | 1 GiB | size of a file |
//! | [`MAX_LINE_BYTES`] | 1 MiB | length of one line |

use nalgebra::Vector6;
use std::io::{BufRead, Read};

/// Largest log or pose file the readers take: 1 GiB. A 60-s excitation logged by
/// `stewart simulate` is about 83 MB and a million poses of `stewart calibration-data` at most
/// a few hundred bytes each; the file is streamed line by line, never held whole.
pub const MAX_DATA_FILE_BYTES: u64 = 1 << 30;

/// Longest line a log or pose file may have: 1 MiB (a trajectory log's row is a few KiB).
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// Bad input data: a file and, where it applies, a line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct DataError {
    /// The file (or source name) the data came from.
    pub file: String,
    /// The 1-based line, if the problem is on one line.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl DataError {
    /// The message with its line (`line 5: …`), for a caller that names the file itself.
    pub fn message_at(&self) -> String {
        match self.line {
            Some(l) => format!("line {l}: {}", self.message),
            None => self.message.clone(),
        }
    }

    /// An error at a line of a file.
    pub fn at(file: &str, line: usize, message: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            line: Some(line),
            message: message.into(),
        }
    }

    /// An error about a file as a whole.
    pub fn file(file: &str, message: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            line: None,
            message: message.into(),
        }
    }
}

/// The non-blank lines of a CSV stream, one at a time, each at most [`MAX_LINE_BYTES`], the
/// whole at most [`MAX_DATA_FILE_BYTES`].
struct Lines<R> {
    reader: R,
    name: String,
    /// What kind of file (`log`, `pose`) for the size error.
    what: &'static str,
    /// 1-based number of the last line read.
    line: usize,
    /// Bytes read so far.
    bytes: u64,
    buf: Vec<u8>,
}

impl<R: BufRead> Lines<R> {
    fn new(reader: R, name: String, what: &'static str) -> Self {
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
                .map_err(|e| DataError::file(&self.name, e.to_string()))?;
            if n == 0 {
                return Ok(None);
            }
            self.line += 1;
            self.bytes += n as u64;
            if self.bytes > MAX_DATA_FILE_BYTES {
                return Err(DataError::at(
                    &self.name,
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
                    &self.name,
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
                &self.name,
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

/// A CSV file with a header row: its lines, streamed, and its column names, each once.
pub struct CsvFile<R> {
    lines: Lines<R>,
    header: Vec<String>,
    name: String,
}

/// One data row of a [`CsvFile`]: its line and its fields, as many as the header has.
pub struct Record<'a> {
    /// 1-based line in the file.
    pub line: usize,
    fields: Vec<&'a str>,
    header: &'a [String],
    name: &'a str,
}

impl<R: BufRead> CsvFile<R> {
    /// Reads the header (the first non-blank line) of `reader`; `name` is the file in
    /// messages and `what` the kind of file (`log`, `pose`) for the size limit.
    pub fn new(reader: R, name: &str, what: &'static str) -> Result<Self, DataError> {
        let mut lines = Lines::new(reader, name.to_string(), what);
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
        Ok(Self {
            lines,
            header,
            name: name.to_string(),
        })
    }

    /// The file's name in messages.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The column names.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// The index of a column.
    pub fn find(&self, column: &str) -> Option<usize> {
        self.header.iter().position(|h| h == column)
    }

    /// Indices of the named columns, or an error listing the missing ones and `why` they
    /// are needed.
    pub fn require(&self, columns: &[String], why: &str) -> Result<Vec<usize>, DataError> {
        let missing: Vec<&str> = columns
            .iter()
            .filter(|c| self.find(c).is_none())
            .map(String::as_str)
            .collect();
        if !missing.is_empty() {
            return Err(DataError::file(
                self.name(),
                format!("missing column(s) {} ({why})", missing.join(", ")),
            ));
        }
        Ok(columns.iter().filter_map(|c| self.find(c)).collect())
    }

    /// The next data row (blank lines skipped), its field count checked against the header.
    pub fn next_record(&mut self) -> Result<Option<Record<'_>>, DataError> {
        let CsvFile {
            lines,
            header,
            name,
        } = self;
        let Some((line, text)) = lines.next_line()? else {
            return Ok(None);
        };
        let fields: Vec<&str> = text.split(',').map(str::trim).collect();
        if fields.len() != header.len() {
            return Err(DataError::at(
                name,
                line,
                format!("{} fields, the header has {}", fields.len(), header.len()),
            ));
        }
        Ok(Some(Record {
            line,
            fields,
            header,
            name,
        }))
    }

    /// The error of a file whose header is its only line.
    pub fn no_rows(&self, what: &str) -> DataError {
        DataError::file(
            self.name(),
            format!("no data rows: the file has a header and no {what}"),
        )
    }
}

impl Record<'_> {
    /// An error at this row's line.
    pub fn error(&self, message: impl Into<String>) -> DataError {
        DataError::at(self.name, self.line, message)
    }

    /// The number in column `index` (any f64, NaN and ±∞ included).
    pub fn value(&self, index: usize) -> Result<f64, DataError> {
        let text = self.fields[index];
        text.parse().map_err(|_| {
            DataError::at(
                self.name,
                self.line,
                format!("column `{}`: `{text}` is not a number", self.header[index]),
            )
        })
    }

    /// The finite number in column `index`.
    pub fn number(&self, index: usize) -> Result<f64, DataError> {
        let v = self.value(index)?;
        if !v.is_finite() {
            return Err(self.not_finite(index, v));
        }
        Ok(v)
    }

    /// The error of a value `v` of column `index` that must be finite.
    pub fn not_finite(&self, index: usize, v: f64) -> DataError {
        DataError::at(
            self.name,
            self.line,
            format!(
                "column `{}` is {v}, not a finite number",
                self.header[index]
            ),
        )
    }

    /// The finite numbers of six columns.
    pub fn vec6(&self, idx: &[usize]) -> Result<Vector6<f64>, DataError> {
        let mut v = Vector6::zeros();
        for (k, &i) in idx.iter().enumerate() {
            v[k] = self.number(i)?;
        }
        Ok(v)
    }
}
