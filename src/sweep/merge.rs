//! `sweep merge`: shard directories (a Slurm job array, `--shard I/N`) combined into one
//! sweep.
//!
//! Every directory must hold a manifest of the same sweep (fingerprint); every case must be in
//! exactly one of them, its record checked ([`read_records`]). All of this is checked before
//! anything is written, so a refused merge writes nothing. The merged directory holds the
//! records, a manifest without a shard and (written by the caller) sweep.csv: the same files,
//! byte for byte, as the unsharded sweep's.

use super::manifest::{Manifest, SweepDirError};
use super::records::{Record, read_records};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Shards combined into one sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// The whole sweep's manifest (the shards' without the shard).
    pub manifest: Manifest,
    /// Every case's record, by case.
    pub records: BTreeMap<usize, Record>,
}

/// Read and check the shard directories `dirs`: refused (naming the directories or cases)
/// when there are none, one has no manifest, they hold different sweeps, a case is in two of
/// them or in none, or a record is unreadable, foreign or edited.
pub fn merge_shards(dirs: &[PathBuf]) -> Result<Merged, SweepDirError> {
    let Some(first_dir) = dirs.first() else {
        return Err(SweepDirError::NoShards);
    };
    let first = shard_manifest(first_dir)?;
    let mut all: BTreeMap<usize, (&PathBuf, Record)> = BTreeMap::new();
    for d in dirs {
        let m = shard_manifest(d)?;
        if m.fingerprint != first.fingerprint {
            return Err(SweepDirError::MergeOtherSweep {
                dir: d.clone(),
                first: first_dir.clone(),
                sweep_file: m.sweep_file,
                first_file: first.sweep_file,
            });
        }
        for (case, r) in read_records(d, &m.fingerprint)? {
            if let Some((other, _)) = all.get(&case) {
                return Err(SweepDirError::DuplicateCase {
                    case,
                    first: (*other).clone(),
                    second: d.clone(),
                });
            }
            all.insert(case, (d, r));
        }
    }
    let missing: Vec<usize> = (0..first.cases).filter(|i| !all.contains_key(i)).collect();
    if !missing.is_empty() {
        return Err(SweepDirError::MissingCases {
            missing,
            cases: first.cases,
        });
    }
    Ok(Merged {
        manifest: Manifest {
            shard: None,
            ..first
        },
        records: all.into_iter().map(|(i, (_, r))| (i, r)).collect(),
    })
}

/// The manifest of a directory given to `sweep merge`.
fn shard_manifest(dir: &Path) -> Result<Manifest, SweepDirError> {
    Manifest::read(dir)?.ok_or_else(|| SweepDirError::NotSweepDir {
        dir: dir.to_path_buf(),
    })
}

impl Merged {
    /// Write the records and the manifest into `out` (each file atomically); sweep.csv is
    /// [`write_table`](super::records::write_table) of the same records.
    pub fn write(&self, out: &Path) -> Result<(), SweepDirError> {
        for r in self.records.values() {
            r.write(out)?;
        }
        self.manifest.write(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::Shard;
    use crate::sweep::manifest::{MANIFEST, TABLE, record_path};
    use crate::sweep::records::fixtures::{speed_sweep, write_dir};
    use crate::sweep::records::write_table;

    const SPEEDS: [f64; 5] = [10.0, 15.0, 20.0, 25.0, 30.0];

    fn shard(index: usize) -> Option<Shard> {
        Some(Shard { index, count: 2 })
    }

    #[test]
    fn two_shards_merge_into_the_files_of_the_unsharded_sweep() {
        let sweep = speed_sweep(&SPEEDS);
        let whole = tempfile::tempdir().unwrap();
        let m = write_dir(whole.path(), &sweep, None, &[0, 1, 2, 3, 4], &[3]);
        let records = read_records(whole.path(), &m.fingerprint).unwrap();
        write_table(whole.path(), &m.axes, &records).unwrap();
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        write_dir(a.path(), &sweep, shard(0), &[0, 2, 4], &[]);
        write_dir(b.path(), &sweep, shard(1), &[1, 3], &[3]);
        // Shard order does not matter.
        let merged = merge_shards(&[b.path().into(), a.path().into()]).unwrap();
        assert_eq!(merged.manifest, m);
        assert_eq!(merged.records, records);
        let out = tempfile::tempdir().unwrap();
        merged.write(out.path()).unwrap();
        write_table(out.path(), &merged.manifest.axes, &merged.records).unwrap();
        let bytes = |d: &Path, f: PathBuf| std::fs::read(d.join(f)).unwrap();
        let mut files: Vec<PathBuf> = vec![MANIFEST.into(), TABLE.into()];
        files.extend((0..5).map(|c| record_path(Path::new(""), c)));
        for f in files {
            assert_eq!(
                bytes(out.path(), f.clone()),
                bytes(whole.path(), f.clone()),
                "{}",
                f.display()
            );
        }
    }

    #[test]
    fn shards_of_another_sweep_duplicated_or_missing_cases_are_refused() {
        let sweep = speed_sweep(&SPEEDS);
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        write_dir(a.path(), &sweep, shard(0), &[0, 2, 4], &[]);
        // The other shard of a sweep with one speed changed.
        let other = speed_sweep(&[10.0, 15.0, 20.0, 25.0, 35.0]);
        write_dir(b.path(), &other, shard(1), &[1, 3], &[]);
        let dirs: Vec<PathBuf> = vec![a.path().into(), b.path().into()];
        match merge_shards(&dirs).unwrap_err() {
            SweepDirError::MergeOtherSweep { dir, first, .. } => {
                assert_eq!((dir, first), (dirs[1].clone(), dirs[0].clone()));
            }
            e => panic!("expected MergeOtherSweep, got {e}"),
        }
        let e = merge_shards(&[a.path().into(), a.path().into()]).unwrap_err();
        assert!(
            matches!(e, SweepDirError::DuplicateCase { case: 0, .. }),
            "{e}"
        );
        let e = merge_shards(&[a.path().into()]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "sweep merge: 2 of 5 cases missing (case 1, 3): a shard is absent or unfinished"
        );
        let empty = tempfile::tempdir().unwrap();
        let e = merge_shards(&[a.path().into(), empty.path().into()]).unwrap_err();
        assert!(matches!(e, SweepDirError::NotSweepDir { .. }), "{e}");
        assert!(matches!(merge_shards(&[]), Err(SweepDirError::NoShards)));
    }
}
