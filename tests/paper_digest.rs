//! The 14 logs of `stewart paper` are pinned byte for byte: their SHA-256 digests are
//! committed in `tests/data/paper-logs.sha256`. A change of model, controller, log format or
//! number formatting that alters any byte of any log fails here.
//!
//! The digests were taken from the full 10-s experiment; regenerate them only for a change
//! that is meant to alter the paper's results, and say so in the commit.

use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// `<hex digest>  <scenario>/<controller>/trajectory.csv` per line, as `sha256sum` prints.
fn pinned() -> BTreeMap<String, String> {
    let text = include_str!("data/paper-logs.sha256");
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let (digest, path) = l.split_once("  ").expect("`digest  path` lines");
            (path.to_string(), digest.to_string())
        })
        .collect()
}

fn digest(path: &Path) -> String {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[test]
fn the_paper_logs_are_byte_identical_to_the_pinned_digests() {
    let out = tempfile::tempdir().unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_stewart"))
        .args(["paper", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "stewart paper failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let pinned = pinned();
    assert_eq!(pinned.len(), 14, "14 runs are pinned");
    for (log, expected) in &pinned {
        let got = digest(&out.path().join(log));
        assert_eq!(&got, expected, "{log} differs from its pinned digest");
    }
}
