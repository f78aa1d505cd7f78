//! The output folder of one run: its trajectory log, streamed, and the `PARTIAL` marker.
//!
//! A run owns the files listed in [`RunDir::OUTPUTS`]. Creating a [`RunDir`] removes the ones
//! an earlier run left there (a new run may not write all of them, and a stale `PARTIAL` or
//! `metrics.md` beside a new log would misreport it); every other file in the folder is left
//! alone. `trajectory.csv` is not removed but truncated when the new log is opened, so that a
//! symbolic link or a named pipe the user put there is written through.
//!
//! The log is written through a buffer that is flushed at least every [`FLUSH_EVERY`] of wall
//! time (at the next row, or at [`LogWriter::flush_if_due`] of a writer waiting between rows),
//! when it fills, and when the writer is finished or dropped. Rows reach the buffer as
//! whole lines, so a process killed at any moment leaves a file of complete rows up to the
//! last flush (a write(2) of a regular file is not torn by a signal).

use crate::RuntimeError;
use crate::trajectory::{LogColumns, Row};
use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The trajectory log's file name.
pub const LOG: &str = "trajectory.csv";
/// The marker of a run that stopped early; it holds the reason.
pub const PARTIAL: &str = "PARTIAL";
/// The run's config beside its log (relative `.fis` paths made absolute).
pub const CONFIG: &str = "config.toml";
/// The metrics table of a run or an experiment, Markdown.
pub const METRICS_MD: &str = "metrics.md";
/// The metrics table of a run or an experiment, CSV.
pub const METRICS_CSV: &str = "metrics.csv";
/// The realtime plant's statistics (`metric,value`).
pub const LATENCY_CSV: &str = "latency.csv";
/// The realtime plant's latency histogram (`lo_us,hi_us,count`).
pub const LATENCY_HISTOGRAM_CSV: &str = "latency_histogram.csv";

/// Longest wall time between two flushes of the log.
pub const FLUSH_EVERY: Duration = Duration::from_millis(500);

/// Size of the log's write buffer, bytes.
const BUFFER: usize = 1 << 20;

/// The output folder of a single run (`simulate`, one run of an experiment, the plant process).
#[derive(Clone, Debug)]
pub struct RunDir {
    path: PathBuf,
}

impl RunDir {
    /// The files a run writes into its folder, which a new run removes first (except the log,
    /// which is truncated when opened): the log, the marker, the realtime statistics and the
    /// metrics tables.
    pub const OUTPUTS: [&'static str; 6] = [
        LOG,
        PARTIAL,
        LATENCY_CSV,
        LATENCY_HISTOGRAM_CSV,
        METRICS_MD,
        METRICS_CSV,
    ];

    /// Creates the folder (and its parents) and removes an earlier run's outputs from it.
    pub fn create(path: impl Into<PathBuf>) -> Result<Self, RuntimeError> {
        let path = path.into();
        std::fs::create_dir_all(&path).map_err(|e| RuntimeError::io(&path, e))?;
        for name in Self::OUTPUTS.iter().filter(|&&n| n != LOG) {
            let file = path.join(name);
            match std::fs::remove_file(&file) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(RuntimeError::io(&file, e)),
            }
        }
        Ok(Self { path })
    }

    /// A folder an earlier run wrote, as it is (nothing removed): for reading its outcome or
    /// marking it partial afterwards.
    pub fn existing(path: impl Into<PathBuf>) -> Self {
        Self { path: path.into() }
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The path of `name` in the folder.
    pub fn file(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    /// The trajectory log's path.
    pub fn log_path(&self) -> PathBuf {
        self.file(LOG)
    }

    /// Opens the trajectory log: truncates it and writes (and flushes) the header of
    /// `columns`, followed by `extra` column names (the realtime plant's).
    pub fn open_log(
        &self,
        columns: &LogColumns,
        extra: &[&str],
    ) -> Result<LogWriter, RuntimeError> {
        let path = self.log_path();
        let file = File::create(&path).map_err(|e| RuntimeError::io(&path, e))?;
        let mut header = columns.header();
        header.extend(extra.iter().map(|c| c.to_string()));
        let mut writer = LogWriter {
            out: Some(BufWriter::with_capacity(BUFFER, file)),
            columns: columns.clone(),
            line: Vec::with_capacity(4096),
            path,
            rows: 0,
            offered: 0,
            every: 1,
            next_flush: Instant::now() + FLUSH_EVERY,
        };
        writer.line.extend_from_slice(header.join(",").as_bytes());
        writer.line.push(b'\n');
        writer.put_line()?;
        // A log that cannot be written (a full disk) fails here, before the run starts.
        writer.flush()?;
        Ok(writer)
    }

    /// Writes the `PARTIAL` marker with the reason the run stopped early.
    pub fn mark_partial(&self, reason: &str) -> Result<(), RuntimeError> {
        // A process killed before it made its folder still gets its marker.
        std::fs::create_dir_all(&self.path).map_err(|e| RuntimeError::io(&self.path, e))?;
        let path = self.file(PARTIAL);
        std::fs::write(&path, format!("{}\n", reason.trim_end()))
            .map_err(|e| RuntimeError::io(&path, e))
    }

    /// The reason in the `PARTIAL` marker, if the folder has one.
    pub fn partial_reason(&self) -> Option<String> {
        std::fs::read_to_string(self.file(PARTIAL))
            .ok()
            .map(|s| s.trim_end().to_string())
    }

    /// Cuts a torn last line off the log, if any, and returns the number of complete rows
    /// (lines after the header); `None` when there is no log (or it is not a regular file).
    /// For a log whose writer was killed.
    pub fn repair_log(&self) -> Result<Option<u64>, RuntimeError> {
        let path = self.log_path();
        let io = |e| RuntimeError::io(&path, e);
        match std::fs::metadata(&path) {
            Ok(m) if m.is_file() => {}
            Ok(_) => return Ok(None),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(io(e)),
        }
        cut_torn_line(&path).map_err(io)?;
        let mut file = File::open(&path).map_err(io)?;
        let mut lines = 0u64;
        let mut buf = vec![0u8; 1 << 16];
        loop {
            let n = file.read(&mut buf).map_err(io)?;
            if n == 0 {
                break;
            }
            lines += buf[..n].iter().filter(|&&b| b == b'\n').count() as u64;
        }
        Ok(Some(lines.saturating_sub(1)))
    }
}

/// Truncates a regular file after its last line end (to nothing if it has none); leaves
/// other files (a device, a pipe) alone.
fn cut_torn_line(path: &Path) -> std::io::Result<()> {
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Ok(());
    }
    let len = meta.len();
    let mut end = len;
    let mut buf = vec![0u8; 1 << 16];
    while end > 0 {
        let start = end.saturating_sub(buf.len() as u64);
        let chunk = &mut buf[..(end - start) as usize];
        file.seek(SeekFrom::Start(start))?;
        file.read_exact(chunk)?;
        if let Some(i) = chunk.iter().rposition(|&b| b == b'\n') {
            let keep = start + i as u64 + 1;
            if keep < len {
                file.set_len(keep)?;
            }
            return Ok(());
        }
        end = start;
    }
    file.set_len(0)
}

/// The streamed trajectory log of a run (see the [module docs](self) for when it is flushed).
#[derive(Debug)]
pub struct LogWriter {
    /// `None` once a write failed: nothing more reaches the file.
    out: Option<BufWriter<File>>,
    columns: LogColumns,
    line: Vec<u8>,
    path: PathBuf,
    rows: u64,
    /// Rows handed to the writer (kept or not).
    offered: u64,
    /// Keep every n-th row offered (`[log] every`).
    every: u64,
    next_flush: Instant,
}

impl LogWriter {
    /// Keeps only every `every`-th row offered (rows 0, every, 2·every, …); 1 keeps all.
    pub fn keep_every(mut self, every: u64) -> Self {
        self.every = every.max(1);
        self
    }

    /// Appends one row.
    #[inline]
    pub fn write_row(&mut self, row: &Row) -> Result<(), RuntimeError> {
        self.write_row_with(row, |_| Ok(()))
    }

    /// Appends one row with extra fields: `extra` writes them (each with its leading comma)
    /// after the row's own fields.
    pub fn write_row_with(
        &mut self,
        row: &Row,
        extra: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>,
    ) -> Result<(), RuntimeError> {
        let keep = self.offered % self.every == 0;
        self.offered += 1;
        if !keep {
            return self.flush_if_due();
        }
        self.line.clear();
        self.columns
            .write_fields(row, &mut self.line)
            .and_then(|()| extra(&mut self.line))
            .map_err(|e| RuntimeError::io(&self.path, e))?;
        self.line.push(b'\n');
        self.put_line()?;
        self.rows += 1;
        self.flush_if_due()
    }

    /// Hands the line to the buffer whole: the buffer only reaches the file in whole lines.
    fn put_line(&mut self) -> Result<(), RuntimeError> {
        let Some(out) = self.out.as_mut() else {
            return Err(self.closed());
        };
        out.write_all(&self.line).map_err(|e| self.failed(e))
    }

    /// Writes everything buffered to the file.
    pub fn flush(&mut self) -> Result<(), RuntimeError> {
        self.next_flush = Instant::now() + FLUSH_EVERY;
        let Some(out) = self.out.as_mut() else {
            return Err(self.closed());
        };
        out.flush().map_err(|e| self.failed(e))
    }

    /// After a failed write (a full disk may take part of a buffer): drops what is still
    /// buffered, unwritten, and cuts the file back to its last complete line.
    #[cold]
    fn failed(&mut self, e: std::io::Error) -> RuntimeError {
        if let Some(out) = self.out.take() {
            drop(out.into_parts());
        }
        let _ = cut_torn_line(&self.path);
        RuntimeError::io(&self.path, e)
    }

    fn closed(&self) -> RuntimeError {
        RuntimeError::Other(format!(
            "{}: not written after an earlier write error",
            self.path.display()
        ))
    }

    /// Flushes if the last flush is [`FLUSH_EVERY`] ago: for a writer that waits between rows.
    #[inline]
    pub fn flush_if_due(&mut self) -> Result<(), RuntimeError> {
        if Instant::now() >= self.next_flush {
            self.flush()?;
        }
        Ok(())
    }

    /// Rows written so far (the header not counted).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Rows handed to the writer: the steps run, whether the log kept them or not.
    pub fn steps(&self) -> u64 {
        self.offered
    }

    /// The log's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes and closes the log; returns the number of rows.
    pub fn finish(mut self) -> Result<u64, RuntimeError> {
        self.flush()?;
        Ok(self.rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64) -> Row {
        Row {
            t,
            ..Row::default()
        }
    }

    #[test]
    fn create_removes_only_the_runs_own_outputs() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("a/b");
        std::fs::create_dir_all(&dir).unwrap();
        for name in RunDir::OUTPUTS.iter().chain(&["notes.txt", "alpha.png"]) {
            std::fs::write(dir.join(name), "old").unwrap();
        }
        let run = RunDir::create(&dir).unwrap();
        for name in ["PARTIAL", "latency.csv", "metrics.md", "metrics.csv"] {
            assert!(!dir.join(name).exists(), "{name} left behind");
        }
        for name in ["notes.txt", "alpha.png", LOG] {
            assert_eq!(std::fs::read_to_string(dir.join(name)).unwrap(), "old");
        }
        // The log is truncated when opened.
        run.open_log(&LogColumns::default(), &[])
            .unwrap()
            .finish()
            .unwrap();
        let text = std::fs::read_to_string(run.log_path()).unwrap();
        assert_eq!(text.lines().count(), 1);
        assert!(text.starts_with("t,q_x,"));
        // A new folder is created with its parents.
        assert!(
            RunDir::create(tmp.path().join("x/y/z"))
                .unwrap()
                .path()
                .is_dir()
        );
    }

    #[test]
    fn the_log_is_the_header_and_the_rows_of_write_row() {
        let tmp = tempfile::tempdir().unwrap();
        let run = RunDir::create(tmp.path()).unwrap();
        let columns = LogColumns::sliding_mode();
        let mut log = run.open_log(&columns, &["extra"]).unwrap();
        log.write_row_with(&row(0.5), |l| write!(l, ",{}", 7))
            .unwrap();
        log.write_row_with(&row(0.1 + 0.2), |l| write!(l, ",{}", 8))
            .unwrap();
        assert_eq!(log.rows(), 2);
        assert_eq!(log.finish().unwrap(), 2);
        let mut expected = columns.header().join(",") + ",extra\n";
        for (t, x) in [(0.5, 7), (0.1 + 0.2, 8)] {
            let mut buf = Vec::new();
            columns.write_fields(&row(t), &mut buf).unwrap();
            expected += &format!("{},{x}\n", String::from_utf8(buf).unwrap());
        }
        assert_eq!(std::fs::read_to_string(run.log_path()).unwrap(), expected);
    }

    #[test]
    fn rows_reach_the_file_within_the_flush_interval() {
        let tmp = tempfile::tempdir().unwrap();
        let run = RunDir::create(tmp.path()).unwrap();
        let mut log = run.open_log(&LogColumns::default(), &[]).unwrap();
        log.write_row(&row(0.0)).unwrap();
        let lines = || {
            std::fs::read_to_string(run.log_path())
                .unwrap()
                .lines()
                .count()
        };
        assert_eq!(lines(), 1, "the first row is still buffered");
        std::thread::sleep(FLUSH_EVERY + Duration::from_millis(20));
        log.write_row(&row(0.001)).unwrap();
        assert_eq!(lines(), 3, "a row after the interval flushes");
        drop(log);
    }

    #[test]
    fn partial_marker_round_trips_and_a_torn_line_is_cut() {
        let tmp = tempfile::tempdir().unwrap();
        let run = RunDir::create(tmp.path()).unwrap();
        assert_eq!(run.partial_reason(), None);
        assert_eq!(run.repair_log().unwrap(), None);
        run.mark_partial("plant killed by signal 9\n").unwrap();
        assert_eq!(
            std::fs::read_to_string(run.file(PARTIAL)).unwrap(),
            "plant killed by signal 9\n"
        );
        assert_eq!(
            RunDir::existing(tmp.path()).partial_reason().as_deref(),
            Some("plant killed by signal 9")
        );
        std::fs::write(run.log_path(), "t,a\n1,2\n3,4\n5,").unwrap();
        assert_eq!(run.repair_log().unwrap(), Some(2));
        assert_eq!(
            std::fs::read_to_string(run.log_path()).unwrap(),
            "t,a\n1,2\n3,4\n"
        );
        assert_eq!(run.repair_log().unwrap(), Some(2), "a whole log is kept");
        // A new run removes the marker.
        RunDir::create(tmp.path()).unwrap();
        assert_eq!(run.partial_reason(), None);
    }

    #[test]
    fn a_full_disk_fails_at_open_naming_the_log() {
        let tmp = tempfile::tempdir().unwrap();
        std::os::unix::fs::symlink("/dev/full", tmp.path().join(LOG)).unwrap();
        let run = RunDir::create(tmp.path()).unwrap();
        let err = run.open_log(&LogColumns::default(), &[]).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("trajectory.csv"), "{msg}");
        assert!(msg.contains("No space left"), "{msg}");
    }
}
