//! A sweep's output directory: its manifest `sweep.json`, the file layout, and why a
//! directory cannot be used ([`SweepDirError`]).
//!
//! ```text
//! DIR/sweep.json                  the manifest (format, fingerprint, cases, axes, models, shard)
//! DIR/results/case-NNNNNN.json    one record per finished case (records)
//! DIR/sweep.csv                   the records in case order
//! DIR/cases/case-NNNNNN/          a case's run directory (`--keep-cases`)
//! ```
//!
//! The manifest's fingerprint is [`Sweep::fingerprint`]: a directory continued with
//! `--resume`, or merged with other shards, must hold the same sweep.

use super::Sweep;
use crate::atomic::write_string_atomic;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Name of the manifest in an output directory.
pub const MANIFEST: &str = "sweep.json";
/// Name of the results table.
pub const TABLE: &str = "sweep.csv";
/// The directory of the case records.
pub const RESULTS_DIR: &str = "results";
/// The manifest's and the records' format.
pub const FORMAT: &str = "railimpact-sweep-3";

/// Why a sweep output directory, its manifest, a record or a set of shards cannot be used.
/// Each message names the file, the directory, the case or the flag at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepDirError {
    /// `--shard` is not `I/N` with 0 <= I < N.
    #[error(
        "--shard {text}: expected I/N with integers 0 <= I < N (e.g. 0/4 .. 3/4, as \
         $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT of an array 0-(N-1))"
    )]
    Shard {
        /// The flag's value.
        text: String,
    },
    /// A file could not be read.
    #[error("cannot read {}", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The records' directory could not be listed.
    #[error("cannot list {}", .path.display())]
    List {
        /// The directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// `sweep.json` is not JSON of a manifest.
    #[error("{} is not a railimpact sweep manifest", .path.display())]
    NotManifest {
        /// The manifest.
        path: PathBuf,
        /// The parser's error.
        source: serde_json::Error,
    },
    /// The manifest is of another format version.
    #[error("{}: format `{found}`, expected `{}`", .path.display(), FORMAT)]
    Format {
        /// The manifest.
        path: PathBuf,
        /// Its `format`.
        found: String,
    },
    /// A record file is not JSON of a record.
    #[error("{} is not a sweep case record", .path.display())]
    NotRecord {
        /// The record.
        path: PathBuf,
        /// The parser's error.
        source: serde_json::Error,
    },
    /// A record carries another sweep's fingerprint.
    #[error(
        "{} belongs to another sweep (fingerprint {found}, expected {expected})",
        .path.display()
    )]
    ForeignRecord {
        /// The record.
        path: PathBuf,
        /// Its fingerprint.
        found: String,
        /// The directory's.
        expected: String,
    },
    /// A record's rows no longer match their checksum.
    #[error(
        "{} was edited after the sweep wrote it: its rows do not match their checksum; \
         refused rather than used or silently run again (its numbers cannot be trusted); \
         delete the file to run case {case} again with --resume",
        .path.display()
    )]
    EditedRecord {
        /// The record.
        path: PathBuf,
        /// Its case.
        case: usize,
    },
    /// A manifest or record could not be turned into JSON.
    #[error("cannot serialise {}", .path.display())]
    Serialize {
        /// The file it was meant for.
        path: PathBuf,
        /// The serialiser's error.
        source: serde_json::Error,
    },
    /// A file could not be written (atomically, [`crate::atomic`]); the message names it
    /// with its chain of causes.
    #[error("{cause:#}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The writer's error, with its context.
        cause: anyhow::Error,
    },
    /// The directory holds a sweep and `--resume` was not given.
    #[error(
        "{} already holds a sweep ({}): pass --resume to continue it, or choose another --out",
        .dir.display(),
        MANIFEST
    )]
    Occupied {
        /// The output directory.
        dir: PathBuf,
    },
    /// `--resume` into a directory of another sweep.
    #[error(
        "--resume: {} holds another sweep (from {found_file}; its cases or models differ \
         from {sweep_file})",
        .dir.display()
    )]
    ResumeOtherSweep {
        /// The output directory.
        dir: PathBuf,
        /// The sweep file its manifest names.
        found_file: String,
        /// The sweep file given.
        sweep_file: String,
    },
    /// `--resume` with another shard than the directory's.
    #[error(
        "--resume: {} holds shard {}, not {}",
        .dir.display(),
        shard_text(.found),
        shard_text(.expected)
    )]
    ResumeOtherShard {
        /// The output directory.
        dir: PathBuf,
        /// Its shard.
        found: Option<Shard>,
        /// The shard given.
        expected: Option<Shard>,
    },
    /// A case of the shard has no record after the run.
    #[error("case {case} has no record in {}", .dir.join(RESULTS_DIR).display())]
    MissingRecord {
        /// The output directory.
        dir: PathBuf,
        /// The case.
        case: usize,
    },
    /// `sweep merge` without directories.
    #[error("sweep merge: no shard directories given")]
    NoShards,
    /// A directory given to `sweep merge` has no manifest.
    #[error(
        "sweep merge: {} has no {} (not a sweep output directory)",
        .dir.display(),
        MANIFEST
    )]
    NotSweepDir {
        /// The directory.
        dir: PathBuf,
    },
    /// Shards of different sweeps.
    #[error(
        "sweep merge: {} is from another sweep than {} ({sweep_file} vs {first_file}: the \
         cases or models differ)",
        .dir.display(),
        .first.display()
    )]
    MergeOtherSweep {
        /// The directory of another sweep.
        dir: PathBuf,
        /// The first directory given.
        first: PathBuf,
        /// The sweep file `dir`'s manifest names.
        sweep_file: String,
        /// The sweep file the first directory's manifest names.
        first_file: String,
    },
    /// One case in two shards.
    #[error(
        "sweep merge: case {case} is in both {} and {}",
        .first.display(),
        .second.display()
    )]
    DuplicateCase {
        /// The case.
        case: usize,
        /// The directory where it was found first.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// Cases that no shard holds.
    #[error(
        "sweep merge: {} of {cases} cases missing (case {}): a shard is absent or unfinished",
        .missing.len(),
        first_ten(.missing)
    )]
    MissingCases {
        /// The missing cases, in order.
        missing: Vec<usize>,
        /// The sweep's case count.
        cases: usize,
    },
}

/// `I/N`, or `(none)`.
fn shard_text(shard: &Option<Shard>) -> String {
    shard.map_or("(none)".into(), |s| format!("{}/{}", s.index, s.count))
}

/// The first ten numbers, comma-separated, then `, ...` if there are more.
fn first_ten(cases: &[usize]) -> String {
    let shown = cases
        .iter()
        .take(10)
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    if cases.len() > 10 {
        shown + ", ..."
    } else {
        shown
    }
}

/// A shard: the cases with index mod `count` = `index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// I, 0-based (Slurm's `SLURM_ARRAY_TASK_ID` of an array `0-(N-1)`).
    pub index: usize,
    /// N.
    pub count: usize,
}

impl Shard {
    /// Parse `--shard I/N`.
    pub fn parse(text: &str) -> Result<Self, SweepDirError> {
        let err = || SweepDirError::Shard {
            text: text.to_string(),
        };
        let (i, n) = text.split_once('/').ok_or_else(err)?;
        let index: usize = i.trim().parse().map_err(|_| err())?;
        let count: usize = n.trim().parse().map_err(|_| err())?;
        if count == 0 || index >= count {
            return Err(err());
        }
        Ok(Self { index, count })
    }

    /// Whether case `case` is in this shard (index mod N = I).
    pub fn contains(&self, case: usize) -> bool {
        case % self.count == self.index
    }
}

/// `sweep.json`: what identifies the sweep of a directory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`FORMAT`].
    pub format: String,
    /// [`Sweep::fingerprint`].
    pub fingerprint: String,
    /// The sweep file, as given.
    pub sweep_file: String,
    /// Number of cases of the whole sweep.
    pub cases: usize,
    /// The axis keys, in file order (columns of sweep.csv).
    pub axes: Vec<String>,
    /// The models' names, in file order.
    pub models: Vec<String>,
    /// The shard this directory holds; `None` for a whole sweep (or a merge).
    pub shard: Option<Shard>,
}

impl Manifest {
    /// The manifest of `sweep`, or of its shard `shard`. Call before changing any case's
    /// scenario (the fingerprint covers them).
    pub fn new(sweep: &Sweep, shard: Option<Shard>) -> Self {
        Self {
            format: FORMAT.to_string(),
            fingerprint: sweep.fingerprint(),
            sweep_file: sweep.path.display().to_string(),
            cases: sweep.cases.len(),
            axes: sweep.axes.iter().map(|a| a.key.clone()).collect(),
            models: sweep.models.iter().map(|m| m.name().to_string()).collect(),
            shard,
        }
    }

    /// The cases of this directory's shard (all without one), in order.
    pub fn shard_cases(&self) -> Vec<usize> {
        (0..self.cases).filter(|&i| self.holds(i)).collect()
    }

    /// Whether case `case` belongs to this directory's shard.
    pub fn holds(&self, case: usize) -> bool {
        self.shard.is_none_or(|s| s.contains(case))
    }

    /// Read `dir/sweep.json`: `None` when there is none.
    pub fn read(dir: &Path) -> Result<Option<Self>, SweepDirError> {
        let path = dir.join(MANIFEST);
        let Some(m) = read_json::<Self>(&path, |path, source| SweepDirError::NotManifest {
            path,
            source,
        })?
        else {
            return Ok(None);
        };
        if m.format != FORMAT {
            return Err(SweepDirError::Format {
                path,
                found: m.format,
            });
        }
        Ok(Some(m))
    }

    /// Write `dir/sweep.json` atomically.
    pub fn write(&self, dir: &Path) -> Result<(), SweepDirError> {
        write_json(&dir.join(MANIFEST), self)
    }
}

/// The JSON file `path` as a `T`, `None` when it does not exist; `not_t` is the error of a
/// file that is not JSON of a `T`.
pub(crate) fn read_json<T: DeserializeOwned>(
    path: &Path,
    not_t: fn(PathBuf, serde_json::Error) -> SweepDirError,
) -> Result<Option<T>, SweepDirError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => {
            return Err(SweepDirError::Read {
                path: path.to_path_buf(),
                source,
            });
        }
    };
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|source| not_t(path.to_path_buf(), source))
}

/// Write `value` as pretty JSON to `path`, atomically.
pub(crate) fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), SweepDirError> {
    let text = serde_json::to_string_pretty(value).map_err(|source| SweepDirError::Serialize {
        path: path.to_path_buf(),
        source,
    })?;
    write_string_atomic(path, &text).map_err(|cause| SweepDirError::Write {
        path: path.to_path_buf(),
        cause,
    })
}

/// `dir/results/case-NNNNNN.json`: the record of case `case`.
pub fn record_path(dir: &Path, case: usize) -> PathBuf {
    dir.join(RESULTS_DIR).join(format!("case-{case:06}.json"))
}

/// `dir/cases/case-NNNNNN`: the directory `--keep-cases` writes case `case`'s run to.
pub fn case_dir(dir: &Path, case: usize) -> PathBuf {
    dir.join("cases").join(format!("case-{case:06}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_parse_accepts_i_of_n_and_refuses_the_rest_naming_the_flag() {
        assert_eq!(Shard::parse("2/4").unwrap(), Shard { index: 2, count: 4 });
        assert_eq!(
            Shard::parse(" 0 / 1 ").unwrap(),
            Shard { index: 0, count: 1 }
        );
        for bad in ["4/4", "1/0", "a/2", "3", "-1/2", ""] {
            let e = Shard::parse(bad).unwrap_err().to_string();
            assert!(e.starts_with(&format!("--shard {bad}: ")), "{e}");
            assert!(e.contains("0 <= I < N"), "{e}");
        }
        let s = Shard { index: 1, count: 3 };
        let held: Vec<usize> = (0..8).filter(|&i| s.contains(i)).collect();
        assert_eq!(held, [1, 4, 7]);
    }

    #[test]
    fn manifest_round_trips_and_another_format_is_refused_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        assert!(Manifest::read(dir.path()).unwrap().is_none());
        let m = Manifest {
            format: FORMAT.into(),
            fingerprint: "ab".into(),
            sweep_file: "s.toml".into(),
            cases: 5,
            axes: vec!["vehicle.speed_m_s".into()],
            models: vec!["hertz".into()],
            shard: Some(Shard { index: 1, count: 2 }),
        };
        m.write(dir.path()).unwrap();
        assert_eq!(Manifest::read(dir.path()).unwrap(), Some(m.clone()));
        assert_eq!(m.shard_cases(), [1, 3]);
        let old = Manifest {
            format: "railimpact-sweep-2".into(),
            ..m
        };
        old.write(dir.path()).unwrap();
        let e = Manifest::read(dir.path()).unwrap_err();
        assert!(matches!(e, SweepDirError::Format { .. }), "{e}");
        let text = e.to_string();
        assert!(
            text.contains("sweep.json: format `railimpact-sweep-2`"),
            "{text}"
        );
        std::fs::write(dir.path().join(MANIFEST), "{").unwrap();
        let e = Manifest::read(dir.path()).unwrap_err();
        assert!(matches!(e, SweepDirError::NotManifest { .. }), "{e}");
    }
}
