//! Exclusive lock of an output directory shared by several commands (a sweep's `--out`), so
//! that two processes started at the same instant cannot both pass the "nothing here yet"
//! check and write one directory.
//!
//! The lock is an advisory `flock` (std's [`File::try_lock`]) on `DIR/.railimpact.lock`, a
//! file holding the holder's process id. The kernel releases the lock when its process ends
//! however it ends, so a lock file left by a killed process is stale, not held: the next
//! command takes it over and says so ([`DirLock::stale_pid`]). A held lock refuses the second
//! command naming the file and the holder's process id. The file is removed when the lock is
//! dropped; a command that locked a file which was removed meanwhile (another holder just
//! ended) sees that the path no longer names its file and locks the new one.

use anyhow::{Context, Result, bail};
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// Name of the lock file inside the locked directory.
pub const LOCK_FILE: &str = ".railimpact.lock";

/// Attempts to lock a lock file that other holders keep replacing.
const ATTEMPTS: usize = 16;

/// A held lock on a directory (module documentation); released when dropped.
#[derive(Debug)]
pub struct DirLock {
    file: File,
    path: PathBuf,
    created_dir: bool,
    stale_pid: Option<String>,
}

impl DirLock {
    /// Lock `dir` (created if missing) for this process; `command` names the holder in the
    /// refusal another process gets (e.g. "railimpact sweep").
    pub fn acquire(dir: &Path, command: &str) -> Result<Self> {
        let created_dir = !dir.exists();
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create output directory {}", dir.display()))?;
        let path = dir.join(LOCK_FILE);
        for _ in 0..ATTEMPTS {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .with_context(|| format!("cannot open the lock file {}", path.display()))?;
            let mut holder = String::new();
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let _ = file.read_to_string(&mut holder);
                    bail!(
                        "{} is in use: another {command} (process {}) holds its lock {}; wait \
                         for it to end, or choose another --out",
                        dir.display(),
                        holder_text(&holder),
                        path.display()
                    );
                }
                Err(TryLockError::Error(e)) => {
                    return Err(e).with_context(|| format!("cannot lock {}", path.display()));
                }
            }
            if !names_file(&path, &file) {
                continue;
            }
            file.read_to_string(&mut holder)
                .with_context(|| format!("cannot read the lock file {}", path.display()))?;
            let stale_pid = (!holder.trim().is_empty()).then(|| holder.trim().to_string());
            file.set_len(0)
                .and_then(|()| file.rewind())
                .and_then(|()| writeln!(file, "{}", std::process::id()))
                .with_context(|| format!("cannot write the lock file {}", path.display()))?;
            return Ok(Self {
                file,
                path,
                created_dir,
                stale_pid,
            });
        }
        bail!(
            "cannot lock {}: it was replaced {ATTEMPTS} times while locking",
            path.display()
        )
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The process id a lock file left behind held (its process ended without releasing
    /// it, e.g. killed), if the lock was taken over from such a file.
    pub fn stale_pid(&self) -> Option<&str> {
        self.stale_pid.as_deref()
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // Removed while still locked: a process waiting on this file finds it unlinked.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
        if self.created_dir
            && let Some(dir) = self.path.parent()
        {
            // Only if the command left it empty (an error before any output).
            let _ = std::fs::remove_dir(dir);
        }
    }
}

fn holder_text(holder: &str) -> &str {
    match holder.trim() {
        "" => "unknown: the lock was just being taken",
        pid => pid,
    }
}

/// Whether `path` still names the open `file` (same device and inode).
#[cfg(unix)]
fn names_file(path: &Path, file: &File) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(path), file.metadata()) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Whether `path` still names the open `file` (without inodes: whether it exists).
#[cfg(not(unix))]
fn names_file(path: &Path, _file: &File) -> bool {
    path.exists()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_lock_is_refused_naming_the_file_and_a_released_one_is_taken_over() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("out");
        let first = DirLock::acquire(&dir, "test").unwrap();
        assert_eq!(first.stale_pid(), None);
        let e = DirLock::acquire(&dir, "test").unwrap_err().to_string();
        let pid = std::process::id().to_string();
        assert!(e.contains(LOCK_FILE) && e.contains(&pid), "{e}");
        drop(first);
        assert!(!dir.exists(), "the created, empty directory is removed");
        // A lock file whose process ended (not locked, holding a process id): taken over.
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join(LOCK_FILE), "4000000\n").unwrap();
        let again = DirLock::acquire(&dir, "test").unwrap();
        assert_eq!(again.stale_pid(), Some("4000000"));
        assert_eq!(
            std::fs::read_to_string(again.path()).unwrap().trim(),
            pid.as_str()
        );
    }
}
