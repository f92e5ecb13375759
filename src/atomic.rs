//! Atomic output: whole files and whole output sets, or nothing.
//!
//! - A file is written to a hidden temporary sibling (`.NAME.PID-N.tmp`, N counting the
//!   process's temporaries, so that two threads writing the same file never share one) and
//!   renamed over its name when complete ([`write_atomic`], [`produce_atomic`]).
//! - A command's output set is written into a hidden staging directory inside the output
//!   directory (`DIR/.staging-PID`, [`OutputSet::begin`]) and committed at the end
//!   ([`OutputSet::commit`]): the completion mark of the previous set (e.g. `summary.json`) is
//!   removed, every staged file is renamed into place, the new mark last. A run that fails
//!   before the commit leaves the previous set untouched (and no staging directory); a
//!   directory whose mark is missing holds no complete set.
//! - [`install_interrupt_cleanup`] (called by the binary) makes SIGINT and SIGTERM remove
//!   every staging directory and temporary file and exit with 130 / 143. Creating a temporary,
//!   committing a set and the cleanup hold one lock, so an interrupt lands either before a
//!   commit (the previous set stays) or after it (the new set is complete), never inside it,
//!   and nothing is created after the cleanup ran.

use anyhow::{Context, Result, bail};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

/// Temporaries and staging directories to remove on an interrupt; `interrupted` is set by
/// the cleanup, after which nothing new may be created.
struct Pending {
    paths: Vec<PathBuf>,
    /// Output directories created by an unfinished set: removed if empty.
    empty_dirs: Vec<PathBuf>,
    interrupted: bool,
}

static PENDING: Mutex<Pending> = Mutex::new(Pending {
    paths: Vec::new(),
    empty_dirs: Vec::new(),
    interrupted: false,
});

fn pending() -> MutexGuard<'static, Pending> {
    PENDING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Lock the registry for creating `path`; refuses once an interrupt is being handled.
fn lock_for_creation(path: &Path) -> Result<MutexGuard<'static, Pending>> {
    let guard = pending();
    if guard.interrupted {
        bail!("interrupted: not creating {}", path.display());
    }
    Ok(guard)
}

fn forget(path: &Path) {
    let mut guard = pending();
    guard.paths.retain(|p| p != path);
    guard.empty_dirs.retain(|p| p != path);
}

/// Remove a temporary file or a staging directory. A directory is first renamed to a hidden
/// sibling, so that a thread still writing into it by path can neither add nor rename a file
/// there any more (its paths no longer resolve), then removed with its content.
fn remove_path(path: &Path) {
    if path.is_dir() {
        let mut trash = path.as_os_str().to_owned();
        trash.push(".removing");
        let trash = PathBuf::from(trash);
        let target = if std::fs::rename(path, &trash).is_ok() {
            trash
        } else {
            path.to_path_buf()
        };
        let _ = std::fs::remove_dir_all(target);
    } else {
        let _ = std::fs::remove_file(path);
    }
}

/// Install the SIGINT / SIGTERM handler of the binary: a thread that, on the first signal,
/// removes every registered temporary file and staging directory (waiting for a commit in
/// progress to finish) and exits with 128 + the signal number (130 for SIGINT, 143 for
/// SIGTERM). Part of the command line (feature `cli`).
#[cfg(feature = "cli")]
pub fn install_interrupt_cleanup() -> Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])
        .context("cannot install the SIGINT/SIGTERM handler")?;
    std::thread::Builder::new()
        .name("interrupt-cleanup".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let mut guard = pending();
                guard.interrupted = true;
                let n = guard.paths.len();
                for path in guard.paths.drain(..) {
                    remove_path(&path);
                }
                for dir in guard.empty_dirs.drain(..) {
                    let _ = std::fs::remove_dir(dir);
                }
                let name = if signal == SIGINT {
                    "SIGINT"
                } else {
                    "SIGTERM"
                };
                eprintln!(
                    "railimpact: interrupted by {name}; removed {n} unfinished output(s), \
                     earlier results are unchanged"
                );
                // The lock stays held: no other thread creates or commits anything before
                // the process ends.
                std::process::exit(128 + signal);
            }
        })
        .context("cannot start the interrupt-cleanup thread")?;
    Ok(())
}

/// Name of the staging directory inside an output directory.
fn staging_name() -> String {
    format!(".staging-{}", std::process::id())
}

/// The output set of one command in one directory (module documentation): write every file
/// into [`OutputSet::dir`], then [`OutputSet::commit`]. Dropped without a commit (an error),
/// it removes what it staged, and the output directory itself if it created it and it is
/// empty.
#[derive(Debug)]
pub struct OutputSet {
    target: PathBuf,
    staging: PathBuf,
    created_dir: bool,
    done: bool,
}

impl OutputSet {
    /// Begin the output set of `dir` (created if missing): makes the staging directory,
    /// which also proves that `dir` is writable, before any work is done.
    pub fn begin(dir: &Path) -> Result<Self> {
        let staging = dir.join(staging_name());
        let mut guard = lock_for_creation(&staging)?;
        let created_dir = !dir.exists();
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create output directory {}", dir.display()))?;
        if let Err(e) = std::fs::create_dir(&staging) {
            if created_dir {
                let _ = std::fs::remove_dir(dir);
            }
            return Err(e)
                .with_context(|| format!("output directory {} is not writable", dir.display()));
        }
        guard.paths.push(staging.clone());
        if created_dir {
            guard.empty_dirs.push(dir.to_path_buf());
        }
        Ok(Self {
            target: dir.to_path_buf(),
            staging,
            created_dir,
            done: false,
        })
    }

    /// The directory to write the set's files into (the staging directory).
    pub fn dir(&self) -> &Path {
        &self.staging
    }

    /// The output directory the set is committed to.
    pub fn final_dir(&self) -> &Path {
        &self.target
    }

    /// Move every staged file into the output directory, `mark` (the completion mark, one of
    /// the staged files) last, after removing the previous set's mark. Returns the final
    /// paths, in the order moved.
    pub fn commit(mut self, mark: &str) -> Result<Vec<PathBuf>> {
        let guard = lock_for_creation(&self.target)?;
        let mut names: Vec<std::ffi::OsString> = std::fs::read_dir(&self.staging)
            .with_context(|| format!("cannot list {}", self.staging.display()))?
            .map(|e| e.map(|e| e.file_name()))
            .collect::<std::io::Result<_>>()
            .with_context(|| format!("cannot list {}", self.staging.display()))?;
        if !names.iter().any(|n| n == mark) {
            bail!(
                "the output set in {} has no completion mark {mark}",
                self.target.display()
            );
        }
        names.sort();
        names.retain(|n| n != mark);
        names.push(mark.into());
        let old_mark = self.target.join(mark);
        if old_mark.exists() {
            std::fs::remove_file(&old_mark)
                .with_context(|| format!("cannot replace {}", old_mark.display()))?;
        }
        let mut moved = Vec::with_capacity(names.len());
        for name in &names {
            let to = self.target.join(name);
            std::fs::rename(self.staging.join(name), &to)
                .with_context(|| format!("cannot move the new {} into place", to.display()))?;
            moved.push(to);
        }
        std::fs::remove_dir(&self.staging)
            .with_context(|| format!("cannot remove {}", self.staging.display()))?;
        drop(guard);
        forget(&self.staging);
        forget(&self.target);
        self.done = true;
        Ok(moved)
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if self.done {
            return;
        }
        remove_path(&self.staging);
        if self.created_dir {
            let _ = std::fs::remove_dir(&self.target);
        }
        forget(&self.staging);
        forget(&self.target);
    }
}

/// Temporaries created by this process so far (their names' N).
static TEMPORARIES: AtomicU64 = AtomicU64::new(0);

/// The temporary sibling of `path` used while it is being written: unique per process and
/// call, so that concurrent writers of one file (two threads storing the same cache entry)
/// each rename a complete file of their own.
fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let n = TEMPORARIES.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{name}.{}-{n}.tmp", std::process::id()))
}

/// Write a file atomically: `write` fills a buffered writer on a temporary path, which is
/// renamed over `path` only when everything succeeded. On error the temporary file is removed.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> Result<()>,
{
    let tmp = temporary_path(path);
    let file = {
        let mut guard = lock_for_creation(path)?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create output directory {}", dir.display()))?;
        }
        let file = std::fs::File::create(&tmp)
            .with_context(|| format!("cannot create {}", tmp.display()))?;
        guard.paths.push(tmp.clone());
        file
    };
    let result = (|| -> Result<()> {
        let mut out = std::io::BufWriter::new(file);
        write(&mut out)?;
        out.flush()?;
        out.into_inner()
            .map_err(|e| e.into_error())?
            .sync_all()
            .with_context(|| format!("cannot flush {}", tmp.display()))?;
        std::fs::rename(&tmp, path)
            .with_context(|| format!("cannot move {} to {}", tmp.display(), path.display()))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    forget(&tmp);
    result.with_context(|| format!("writing {}", path.display()))
}

/// Write a whole string atomically.
pub fn write_string_atomic(path: &Path, text: &str) -> Result<()> {
    write_atomic(path, |out| Ok(out.write_all(text.as_bytes())?))
}

/// Produce a file through a function that writes it to a given path itself (as a plotting
/// backend does), atomically: `make` writes the temporary path, which is then renamed.
pub fn produce_atomic<F>(path: &Path, make: F) -> Result<()>
where
    F: FnOnce(&Path) -> Result<()>,
{
    // Keep the extension: plotting backends pick the format from it.
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned());
    let mut tmp = temporary_path(path);
    if let Some(ext) = ext {
        tmp.set_extension(format!("tmp.{ext}"));
    }
    {
        let mut guard = lock_for_creation(path)?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create output directory {}", dir.display()))?;
        }
        guard.paths.push(tmp.clone());
    }
    let result = make(&tmp).and_then(|()| {
        std::fs::rename(&tmp, path)
            .with_context(|| format!("cannot move {} to {}", tmp.display(), path.display()))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    forget(&tmp);
    result.with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        let err = write_atomic(&path, |out| {
            out.write_all(b"partial")?;
            anyhow::bail!("simulated failure")
        });
        assert!(err.is_err());
        assert!(!path.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn concurrent_writers_of_one_file_each_rename_a_whole_file() {
        // Two threads store the same file 200 times each, with different contents of 256 kB
        // (several write calls): every call must succeed (a shared temporary name lets one
        // thread rename the other's half-written file, or find its own gone), the file must
        // always be one writer's complete content, and no temporary may be left.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cache.bin");
        let contents = [vec![b'a'; 1 << 18], vec![b'b'; 1 << 18]];
        std::thread::scope(|scope| {
            for c in &contents {
                let (path, contents) = (&path, &contents);
                scope.spawn(move || {
                    for _ in 0..200 {
                        write_atomic(path, |out| {
                            for chunk in c.chunks(1 << 12) {
                                out.write_all(chunk)?;
                            }
                            Ok(())
                        })
                        .unwrap();
                        let now = std::fs::read(path).unwrap();
                        assert!(contents.contains(&now), "a mixed or partial file");
                    }
                });
            }
        });
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn output_set_appears_at_commit_mark_last() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("out");
        // A previous complete set.
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("a.csv"), "old").unwrap();
        std::fs::write(dir.join("summary.json"), "old").unwrap();
        let set = OutputSet::begin(&dir).unwrap();
        write_string_atomic(&set.dir().join("a.csv"), "new").unwrap();
        write_string_atomic(&set.dir().join("summary.json"), "new").unwrap();
        // Nothing visible before the commit.
        assert_eq!(std::fs::read_to_string(dir.join("a.csv")).unwrap(), "old");
        let moved = set.commit("summary.json").unwrap();
        assert_eq!(moved.last().unwrap(), &dir.join("summary.json"));
        assert_eq!(std::fs::read_to_string(dir.join("a.csv")).unwrap(), "new");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
    }

    #[test]
    fn failed_output_set_leaves_the_previous_one() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("out");
        {
            let set = OutputSet::begin(&dir).unwrap();
            write_string_atomic(&set.dir().join("a.csv"), "new").unwrap();
            // Dropped without a commit (an error): nothing remains, not even the directory
            // it created.
        }
        assert!(!dir.exists());
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("a.csv"), "old").unwrap();
        {
            let set = OutputSet::begin(&dir).unwrap();
            write_string_atomic(&set.dir().join("a.csv"), "new").unwrap();
            // A set without its mark is refused.
            assert!(set.commit("summary.json").is_err());
        }
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.csv")]);
        assert_eq!(std::fs::read_to_string(dir.join("a.csv")).unwrap(), "old");
    }

    #[test]
    fn successful_write_replaces_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub").join("out.txt");
        write_string_atomic(&path, "one").unwrap();
        write_string_atomic(&path, "two").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "two");
        assert_eq!(
            std::fs::read_dir(path.parent().unwrap()).unwrap().count(),
            1
        );
    }
}
