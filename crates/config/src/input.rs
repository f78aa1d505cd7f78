//! Reading input safely: text files under a size cap, and seconds turned into a
//! [`Duration`] through one checked conversion.
//!
//! | limit | value | what |
//! |---|---|---|
//! | [`MAX_INPUT_BYTES`] | 64 MiB | size of a config, experiment or tune file |
//! | [`MAX_SECONDS`] | 1e9 s | any duration read from a file or a flag |
//! | [`QUOTE_CHARS`] | 200 | characters of offending input quoted in a config error line |
//!
//! A file is read through [`read_text`] or [`read_bytes`] only: at most [`MAX_INPUT_BYTES`] are taken, so an
//! endless stream such as `/dev/zero` is refused once past the cap instead of filling memory.

use crate::ConfigError;
use std::io::Read;
use std::path::Path;
use std::time::Duration;

/// Largest input file [`read_text`] accepts: 64 MiB, the same cap the fuzzy crate puts on a
/// `.fis` file.
pub const MAX_INPUT_BYTES: u64 = stewart_fuzzy::limits::MAX_FIS_FILE_BYTES;

/// Largest number of seconds [`seconds`] converts: 1e9 s (about 31 years), far beyond any
/// run, and far inside what a [`Duration`] holds.
pub const MAX_SECONDS: f64 = 1e9;

/// The UTF-8 byte order mark, dropped from the start of a file.
const BOM: &str = "\u{feff}";

/// The bytes of the file at `path`, at most [`MAX_INPUT_BYTES`]; `what` names the kind of
/// file in errors (`config`, `experiment`, ...).
///
/// Errors (key path `file`) name the file and, for a file past the cap, the limit.
pub fn read_bytes(path: &Path, what: &str) -> Result<Vec<u8>, ConfigError> {
    let fail = |message: String| ConfigError::new("file", format!("{}: {message}", path.display()));
    let file = open_input(path).map_err(|e| fail(e.to_string()))?;
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| fail(e.to_string()))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(fail(format!(
            "larger than the {what} file limit of {} MiB",
            MAX_INPUT_BYTES / (1024 * 1024)
        )));
    }
    Ok(bytes)
}

/// The text of the file at `path`, read with [`read_bytes`] (so at most
/// [`MAX_INPUT_BYTES`]); `what` names the kind of file in errors.
///
/// A leading UTF-8 byte order mark is removed. Errors (key path `file`) name the file and,
/// for a file past the cap, the limit.
pub fn read_text(path: &Path, what: &str) -> Result<String, ConfigError> {
    let bytes = read_bytes(path, what)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        ConfigError::new(
            "file",
            format!(
                "{}: a {what} file must be UTF-8 text (invalid byte at offset {})",
                path.display(),
                e.utf8_error().valid_up_to()
            ),
        )
    })?;
    Ok(match text.strip_prefix(BOM) {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// `value` seconds as a [`Duration`], or an error at `key` if it is not a finite number in
/// `0..=`[`MAX_SECONDS`] (zero is allowed; callers that need a positive time check that).
pub fn seconds(value: f64, key: &str) -> Result<Duration, ConfigError> {
    if !(value.is_finite() && (0.0..=MAX_SECONDS).contains(&value)) {
        return Err(ConfigError::new(
            key,
            format!("must be a number of seconds in 0..={MAX_SECONDS:e}, got {value:?}"),
        ));
    }
    Duration::try_from_secs_f64(value)
        .map_err(|e| ConfigError::new(key, format!("{value:?} s as a duration: {e}")))
}

/// Opens an input file without blocking (see [`stewart_fuzzy::limits::open_input`]): a named
/// pipe, a socket or a folder is refused at once.
pub use stewart_fuzzy::limits::open_input;

pub use crate::errors::{QUOTE_CHARS, QUOTE_LINE_CHARS, QUOTE_TAIL_CHARS};
