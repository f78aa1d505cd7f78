//! Output paths that never replace an input, and output folders held by one run at a time.
//!
//! - [`refuse_same`]: an output file that is one of the command's inputs (the same file after
//!   resolving links: same device and inode) is refused, naming both.
//! - [`refuse_inside`]: an output folder that holds an input under a name the command writes
//!   (at any depth: an experiment writes `DIR/<scenario>/<controller>/config.toml`) is refused.
//! - [`FolderLock`]: an advisory lock (`flock`) on `DIR/.stewart.lock`, which holds the
//!   holder's PID and command line. The kernel releases it when the holder exits or crashes;
//!   a second run into a held folder fails at once, naming the holder.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom, Write};
use std::os::unix::fs::MetadataExt;
use std::os::unix::io::AsRawFd;
use std::path::{Path, PathBuf};

/// The lock file of an output folder.
pub const LOCK_FILE: &str = ".stewart.lock";

/// True if `a` and `b` both exist and are the same file once links are resolved.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Refuses an output file that is one of `inputs` (`(flag, path)` pairs such as
/// `("--log", …)`); `output` is `(flag, path)` too. The message names both paths.
pub fn refuse_same(output: (&str, &Path), inputs: &[(&str, &Path)]) -> Result<(), String> {
    let (out_flag, out) = output;
    for &(flag, input) in inputs {
        if same_file(out, input) {
            return Err(format!(
                "{out_flag} {} is the {flag} {} (the same file): writing it would replace the input; give another {out_flag}",
                out.display(),
                input.display()
            ));
        }
    }
    Ok(())
}

/// Refuses an output folder `dir` that holds one of `inputs` (at any depth) under one of
/// the file `names` the command writes there, which the run would replace.
pub fn refuse_inside(
    out_flag: &str,
    dir: &Path,
    names: &[&str],
    inputs: &[(&str, &Path)],
) -> Result<(), String> {
    let Ok(root) = dir.canonicalize() else {
        return Ok(()); // A folder that does not exist yet holds nothing.
    };
    for &(flag, input) in inputs {
        let Ok(file) = input.canonicalize() else {
            continue;
        };
        let named = file
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| names.contains(&n));
        if named && file.starts_with(&root) {
            return Err(format!(
                "{out_flag} {} holds the {flag} {} ({}), which the run writes: it would replace the input; give another {out_flag} or move the input out of it",
                dir.display(),
                input.display(),
                file.display()
            ));
        }
    }
    Ok(())
}

/// The holder of an output folder's lock, for as long as the value lives (or the process).
#[derive(Debug)]
pub struct FolderLock {
    file: File,
    path: PathBuf,
    /// The folder did not exist before: a run that wrote nothing leaves none behind.
    created: bool,
}

/// What a lock file says of its holder: its PID and command line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Holder {
    /// The holder's process id (0 if the file did not say).
    pub pid: u32,
    /// The holder's command line.
    pub command: String,
}

impl FolderLock {
    /// Creates `dir` (and its parents) and takes its lock, recording this process's PID and
    /// command line; fails at once if another process holds it, naming that process.
    pub fn acquire(dir: &Path) -> Result<Self, String> {
        Self::acquire_unless(dir, |_| false).map(|lock| lock.expect("never shared"))
    }

    /// [`acquire`](Self::acquire), except that a folder held by a process for which
    /// `shared(holder)` is true is used without the lock (`Ok(None)`): the plant process
    /// writes the folder its `deploy` holds.
    pub fn acquire_unless(
        dir: &Path,
        shared: impl Fn(&Holder) -> bool,
    ) -> Result<Option<Self>, String> {
        match Self::try_acquire(dir)? {
            Ok(lock) => Ok(Some(lock)),
            Err(holder) if shared(&holder) => Ok(None),
            Err(holder) => Err(format!(
                "{} is in use by another run: PID {}, `{}` (lock {}); wait for it to end or give another output folder",
                dir.display(),
                holder.pid,
                holder.command,
                dir.join(LOCK_FILE).display()
            )),
        }
    }

    /// The lock, or the holder that has it.
    pub fn try_acquire(dir: &Path) -> Result<Result<Self, Holder>, String> {
        if let Ok(m) = std::fs::metadata(dir) {
            if !m.is_dir() {
                return Err(format!(
                    "{}: not a folder (an output folder holds a run's files; give a folder's path)",
                    dir.display()
                ));
            }
        }
        let created = !dir.exists();
        std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
        let path = dir.join(LOCK_FILE);
        let io = |e: std::io::Error| format!("{}: {e}", path.display());
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io)?;
        // SAFETY: flock(2) on a file descriptor this function owns.
        let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
        if rc != 0 {
            let e = std::io::Error::last_os_error();
            if e.raw_os_error() != Some(libc::EWOULDBLOCK) {
                return Err(io(e));
            }
            let mut text = String::new();
            let _ = (&file).take(64 * 1024).read_to_string(&mut text);
            let mut lines = text.lines();
            let pid = lines
                .next()
                .and_then(|l| l.trim().parse().ok())
                .unwrap_or(0);
            let command = lines.next().unwrap_or("unknown").to_string();
            return Ok(Err(Holder { pid, command }));
        }
        let command: Vec<String> = std::env::args().collect();
        file.set_len(0).map_err(io)?;
        file.seek(SeekFrom::Start(0)).map_err(io)?;
        writeln!(file, "{}\n{}", std::process::id(), command.join(" ")).map_err(io)?;
        file.flush().map_err(io)?;
        Ok(Ok(Self {
            file,
            path,
            created,
        }))
    }

    /// The lock file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Emptied while still held, then released when the file closes. A folder this lock
        // created and nothing else wrote into goes again.
        let _ = self.file.set_len(0);
        if self.created {
            if let Some(dir) = self.path.parent() {
                let only_lock = std::fs::read_dir(dir)
                    .map(|mut entries| entries.all(|e| e.is_ok_and(|e| e.file_name() == LOCK_FILE)))
                    .unwrap_or(false);
                if only_lock {
                    let _ = std::fs::remove_file(&self.path);
                    let _ = std::fs::remove_dir(dir);
                }
            }
        }
    }
}

/// The PID a folder's lock file names as its holder, if it is held now.
pub fn holder(dir: &Path) -> Option<Holder> {
    match FolderLock::try_acquire(dir) {
        Ok(Err(holder)) => Some(holder),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_file_sees_through_links_and_refusals_name_both_paths() {
        let tmp = tempfile::tempdir().unwrap();
        let a = tmp.path().join("a.csv");
        std::fs::write(&a, "x").unwrap();
        let link = tmp.path().join("link.csv");
        std::os::unix::fs::symlink(&a, &link).unwrap();
        assert!(same_file(&a, &link));
        assert!(!same_file(&a, &tmp.path().join("missing")));
        let e = refuse_same(("--out", &link), &[("--log", &a)]).unwrap_err();
        assert!(e.contains("link.csv") && e.contains("a.csv"), "{e}");
        let sub = tmp.path().join("x/y");
        std::fs::create_dir_all(&sub).unwrap();
        std::fs::write(sub.join("config.toml"), "").unwrap();
        let cfg = sub.join("config.toml");
        let e = refuse_inside("--out", tmp.path(), &["config.toml"], &[("--config", &cfg)])
            .unwrap_err();
        assert!(e.contains("config.toml"), "{e}");
        assert!(
            refuse_inside(
                "--out",
                tmp.path(),
                &["trajectory.csv"],
                &[("--config", &cfg)]
            )
            .is_ok()
        );
    }

    #[test]
    fn a_held_folder_names_its_holder_and_is_free_once_dropped() {
        let tmp = tempfile::tempdir().unwrap();
        let lock = FolderLock::acquire(tmp.path()).unwrap();
        // flock locks belong to the open file: a second open in this process conflicts too.
        let e = FolderLock::acquire(tmp.path()).unwrap_err();
        assert!(e.contains(&format!("PID {}", std::process::id())), "{e}");
        assert_eq!(holder(tmp.path()).unwrap().pid, std::process::id());
        drop(lock);
        assert!(holder(tmp.path()).is_none());
        FolderLock::acquire(tmp.path()).unwrap();
    }
}
