//! Upper bounds on the sizes and magnitudes a fuzzy system may have.
//!
//! They are checked before anything is allocated: by the `.fis` reader on the line that states
//! a count (error naming the line and the limit), and again by `Fis::new`
//! and `Fis::set_defuzz` for systems built in code. Within them an
//! evaluation plan and its scratch stay in the tens of megabytes, and every intermediate value
//! of an inference stays finite.
//!
//! | limit | value | what |
//! |---|---|---|
//! | [`MAX_INPUTS`] | 64 | `NumInputs` |
//! | [`MAX_OUTPUTS`] | 64 | `NumOutputs` |
//! | [`MAX_MFS`] | 100 | `NumMFs` of one variable |
//! | [`MAX_RULES`] | 100 000 | `NumRules` |
//! | [`MAX_POINTS`] | 100 000 | `DefuzzPoints` (at least 2) |
//! | [`MAX_MF_PARAMS`] | 65 | numbers in one `MFk=` parameter list |
//! | [`MAX_OUTPUT_SAMPLES`] | 10 000 000 | Σ over outputs of points × MFs |
//! | [`MAX_ABS_VALUE`] | 1e12 | \|range bounds\| and \|MF parameters\| |
//! | [`MAX_FIS_FILE_BYTES`] | 64 MiB | size of a `.fis` file |

/// Most inputs of a system (`NumInputs`).
pub const MAX_INPUTS: usize = 64;

/// Most outputs of a system (`NumOutputs`).
pub const MAX_OUTPUTS: usize = 64;

/// Most membership functions of one variable (`NumMFs`).
pub const MAX_MFS: usize = 100;

/// Most rules of a system (`NumRules`).
pub const MAX_RULES: usize = 100_000;

/// Most samples of the output range for sampled defuzzification (`DefuzzPoints`); the
/// least is 2.
pub const MAX_POINTS: usize = 100_000;

/// Most numbers in one membership function's parameter list (a `linear` Sugeno output has one
/// coefficient per input and a constant).
pub const MAX_MF_PARAMS: usize = MAX_INPUTS + 1;

/// Most precomputed output samples of a system: the sum over the outputs of the sample count
/// times the number of membership functions (8 bytes each).
pub const MAX_OUTPUT_SAMPLES: usize = 10_000_000;

/// Largest magnitude of a range bound or membership function parameter. Within it the span of
/// a range, a centroid's moment sums and a Sugeno output stay far from overflow.
pub const MAX_ABS_VALUE: f64 = 1e12;

/// Largest `.fis` file `Fis::read_file` reads (64 MiB); larger
/// files, and endless streams such as `/dev/zero`, are refused once past it.
pub const MAX_FIS_FILE_BYTES: u64 = 64 * 1024 * 1024;

// The worst case within the limits, checked at compile time.
// Exact-centroid breakpoints per interval for max aggregation grow as s³ / 2 with s = 2 · MFs
// implied sets: at the limit about 4 million values (32 MB).
const _: () = assert!((2 * MAX_MFS + 1) * (2 * MAX_MFS) * (2 * MAX_MFS - 1) / 2 < 5_000_000);
// The precomputed output samples take at most 80 MB.
const _: () = assert!(MAX_OUTPUT_SAMPLES * 8 <= 80_000_000);
// A linear Sugeno output summed over every rule stays finite: (inputs + 1) · 1e12 · 1e12 per
// rule, times the rules, is about 6.5e29.
const _: () =
    assert!(((MAX_INPUTS + 1) * MAX_RULES) as f64 * MAX_ABS_VALUE * MAX_ABS_VALUE < 1e300);

/// Opens the input file at `path` for reading without ever blocking: the file is opened with
/// `O_NONBLOCK` (so a named pipe without a writer does not hang `open`) and then refused unless
/// it is a regular file or a character device (`/dev/zero`, `/dev/null`: read under the size
/// caps). A named pipe, a socket, a block device or a folder is an error that says what it is.
pub fn open_input(path: &std::path::Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)?;
    let kind = file.metadata()?.file_type();
    let what = if kind.is_file() || kind.is_char_device() {
        return Ok(file);
    } else if kind.is_fifo() {
        "a named pipe"
    } else if kind.is_socket() {
        "a socket"
    } else if kind.is_block_device() {
        "a block device"
    } else if kind.is_dir() {
        "a folder"
    } else {
        "not a file"
    };
    Err(std::io::Error::new(
        std::io::ErrorKind::InvalidInput,
        format!("{what}, not a regular file (an input is read from a regular file)"),
    ))
}
