//! Planning a sweep into an output directory: which of the shard's cases run, which finished
//! before (`--resume`), and which kept run directories must be restored (`--keep-cases`).
//!
//! A directory that already holds a sweep is continued only with `--resume`, and only when it
//! holds the same sweep ([`Sweep::fingerprint`](super::Sweep::fingerprint)) and the same shard;
//! its records are read and checked ([`read_records`]) before anything runs, so an edited
//! record stops the sweep naming its file. A case runs again when it has no record, when its
//! record is an error (the cause may have been fixed, e.g. a full disk), or, with
//! `--keep-cases`, when its run directory lacks its completion mark (`summary.json`).

use super::manifest::{Manifest, SweepDirError, case_dir};
use super::records::{Record, read_records};
use std::collections::BTreeMap;
use std::path::Path;

/// What a sweep into a directory has to do.
#[derive(Debug, Clone, PartialEq)]
pub struct ResumePlan {
    /// The cases of the manifest's shard (all without one), in order.
    pub shard_cases: Vec<usize>,
    /// The records found in the directory (empty without `--resume`).
    pub done: BTreeMap<usize, Record>,
    /// Finished cases whose kept run directory is incomplete (run again to restore it).
    pub lost: Vec<usize>,
    /// The cases to run, in order: those without a successful record, and `lost`.
    pub todo: Vec<usize>,
}

impl ResumePlan {
    /// Cases of the shard that finished before and are not run again.
    pub fn resumed(&self) -> usize {
        self.shard_cases.len() - self.todo.len()
    }
}

/// Plan the sweep `manifest` into `dir`. `resume`: `--resume` was given; `kept_mark`: with
/// `--keep-cases`, the file whose presence marks a complete case run directory
/// (`summary.json`). Reads only; `Err` when the directory holds another sweep or shard, holds
/// a sweep and `resume` is false, or a record is unreadable, foreign or edited.
pub fn plan_resume(
    dir: &Path,
    manifest: &Manifest,
    resume: bool,
    kept_mark: Option<&str>,
) -> Result<ResumePlan, SweepDirError> {
    let done = match Manifest::read(dir)? {
        None => BTreeMap::new(),
        Some(_) if !resume => {
            return Err(SweepDirError::Occupied {
                dir: dir.to_path_buf(),
            });
        }
        Some(old) => {
            check_same_sweep(dir, &old, manifest)?;
            read_records(dir, &manifest.fingerprint)?
        }
    };
    let shard_cases = manifest.shard_cases();
    let finished = |i: &usize| done.get(i).is_some_and(Record::is_ok);
    let lost: Vec<usize> = match kept_mark {
        None => Vec::new(),
        Some(mark) => shard_cases
            .iter()
            .copied()
            .filter(|i| finished(i) && !case_dir(dir, *i).join(mark).is_file())
            .collect(),
    };
    let todo: Vec<usize> = shard_cases
        .iter()
        .copied()
        .filter(|i| !finished(i) || lost.contains(i))
        .collect();
    Ok(ResumePlan {
        shard_cases,
        done,
        lost,
        todo,
    })
}

/// `--resume` continues only the same sweep and shard.
fn check_same_sweep(dir: &Path, old: &Manifest, new: &Manifest) -> Result<(), SweepDirError> {
    if old.fingerprint != new.fingerprint {
        return Err(SweepDirError::ResumeOtherSweep {
            dir: dir.to_path_buf(),
            found_file: old.sweep_file.clone(),
            sweep_file: new.sweep_file.clone(),
        });
    }
    if old.shard != new.shard {
        return Err(SweepDirError::ResumeOtherShard {
            dir: dir.to_path_buf(),
            found: old.shard,
            expected: new.shard,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::Shard;
    use crate::sweep::records::fixtures::{speed_sweep, write_dir};

    const SPEEDS: [f64; 5] = [10.0, 15.0, 20.0, 25.0, 30.0];

    #[test]
    fn an_empty_directory_runs_every_case_of_the_shard() {
        let sweep = speed_sweep(&SPEEDS);
        let dir = tempfile::tempdir().unwrap();
        let whole = Manifest::new(&sweep, None);
        let plan = plan_resume(dir.path(), &whole, false, None).unwrap();
        assert_eq!(plan.todo, [0, 1, 2, 3, 4]);
        assert_eq!(plan.resumed(), 0);
        let shard = Manifest::new(&sweep, Some(Shard { index: 2, count: 3 }));
        let plan = plan_resume(dir.path(), &shard, true, None).unwrap();
        assert_eq!((plan.shard_cases, plan.todo), (vec![2], vec![2]));
    }

    #[test]
    fn resume_plans_exactly_the_cases_without_a_successful_record() {
        let sweep = speed_sweep(&SPEEDS);
        let dir = tempfile::tempdir().unwrap();
        // Cases 0 and 2 finished, 3 failed, 1 and 4 never finished.
        let m = write_dir(dir.path(), &sweep, None, &[0, 2, 3], &[3]);
        let plan = plan_resume(dir.path(), &Manifest::new(&sweep, None), true, None).unwrap();
        assert_eq!(plan.todo, [1, 3, 4]);
        assert_eq!(plan.resumed(), 2);
        assert_eq!(plan.done.keys().copied().collect::<Vec<_>>(), [0, 2, 3]);
        assert!(plan.lost.is_empty());
        // A shard: its own cases only (1, 3 of 0..5 for 1/2).
        let sdir = tempfile::tempdir().unwrap();
        let shard = Some(Shard { index: 1, count: 2 });
        write_dir(sdir.path(), &sweep, shard, &[1], &[]);
        let plan = plan_resume(sdir.path(), &Manifest::new(&sweep, shard), true, None).unwrap();
        assert_eq!((plan.shard_cases, plan.todo), (vec![1, 3], vec![3]));
        assert_eq!(m.fingerprint, Manifest::new(&sweep, shard).fingerprint);
    }

    #[test]
    fn keep_cases_runs_again_the_finished_cases_whose_run_directory_is_incomplete() {
        let sweep = speed_sweep(&SPEEDS[..3]);
        let dir = tempfile::tempdir().unwrap();
        let m = write_dir(dir.path(), &sweep, None, &[0, 1, 2], &[2]);
        let complete = case_dir(dir.path(), 0);
        std::fs::create_dir_all(&complete).unwrap();
        std::fs::write(complete.join("summary.json"), "{}").unwrap();
        std::fs::create_dir_all(case_dir(dir.path(), 1)).unwrap();
        let plan = plan_resume(dir.path(), &m, true, Some("summary.json")).unwrap();
        // 1 lost its mark; 2 failed (run again, not "lost"); 0 is complete.
        assert_eq!(plan.lost, [1]);
        assert_eq!(plan.todo, [1, 2]);
        assert_eq!(plan.resumed(), 1);
        let plan = plan_resume(dir.path(), &m, true, None).unwrap();
        assert_eq!((plan.lost, plan.todo), (vec![], vec![2]));
    }

    #[test]
    fn resume_refuses_an_occupied_directory_another_sweep_or_another_shard() {
        let sweep = speed_sweep(&SPEEDS);
        let dir = tempfile::tempdir().unwrap();
        let m = write_dir(
            dir.path(),
            &sweep,
            Some(Shard { index: 0, count: 2 }),
            &[0],
            &[],
        );
        let e = plan_resume(dir.path(), &m, false, None).unwrap_err();
        assert!(matches!(e, SweepDirError::Occupied { .. }), "{e}");
        assert!(e.to_string().contains("pass --resume"), "{e}");
        let other = speed_sweep(&SPEEDS[..4]);
        let e = plan_resume(dir.path(), &Manifest::new(&other, m.shard), true, None).unwrap_err();
        assert!(matches!(e, SweepDirError::ResumeOtherSweep { .. }), "{e}");
        let e = plan_resume(
            dir.path(),
            &Manifest::new(&sweep, Some(Shard { index: 1, count: 2 })),
            true,
            None,
        )
        .unwrap_err();
        assert!(e.to_string().ends_with("holds shard 0/2, not 1/2"), "{e}");
        let e = plan_resume(dir.path(), &Manifest::new(&sweep, None), true, None).unwrap_err();
        assert!(
            e.to_string().ends_with("holds shard 0/2, not (none)"),
            "{e}"
        );
    }
}
