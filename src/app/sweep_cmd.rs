//! `railimpact sweep`: parameter studies in one process, or sharded (Slurm job arrays) and
//! merged.
//!
//! Output directory:
//! - `sweep.json`: the manifest (sweep fingerprint, case count, axes, models, shard);
//! - `results/case-NNNNNN.json`: one record per finished case (its sweep.csv rows and their
//!   SHA-256 checksum), written atomically as the case completes, so a killed sweep loses at
//!   most the running cases and `--resume` recomputes no case that finished without error; a
//!   record whose rows no longer match their checksum (edited by hand) is refused by name,
//!   by `--resume` and by `merge`: its numbers can neither be trusted nor silently replaced
//!   (deleting it makes `--resume` run the case again);
//! - `sweep.csv`: the records of this directory in case order; `sweep.png/.svg`: its plots;
//! - `cases/case-NNNNNN/` with `--keep-cases`: each case's run directory (as `railimpact run`
//!   writes it); `--resume --keep-cases` runs again, and names, every finished case whose
//!   directory or `summary.json` is missing;
//! - `.railimpact.lock` while the sweep runs ([`crate::dir_lock`]): a second sweep into the
//!   same directory is refused naming it.
//!
//! Nothing but the directory and its lock is written before the sweep file, every case, the
//! options and the directory's state have been checked.

use crate::app::run_cmd::{SUMMARY_FILE, write_output_set};
use crate::atomic::OutputSet;
use crate::dir_lock::DirLock;
use crate::run::Results;
use crate::sweep::manifest::{Manifest, Shard, case_dir};
use crate::sweep::records::{Record, header, shard_records, write_table};
use crate::sweep::resume::{ResumePlan, plan_resume};
use crate::sweep::run::{CaseError, CaseOutcome, run_cases};
use crate::sweep::{Sweep, merge_shards};
use crate::track::ModalCache;
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

mod plot;

/// Most worker threads per core `--jobs` may ask for: more only adds memory and contention
/// (each case holds its own time loops).
const MAX_JOBS_PER_CORE: usize = 4;

/// Options of `railimpact sweep SWEEP`.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The sweep file.
    pub sweep: PathBuf,
    /// Output directory.
    pub out_dir: PathBuf,
    /// Worker threads (`--jobs`); all cores when `None`.
    pub jobs: Option<usize>,
    /// `--shard I/N`: run the cases with index mod N = I.
    pub shard: Option<String>,
    /// Continue a sweep in `out_dir`, skipping its finished cases.
    pub resume: bool,
    /// Keep each case's full run directory under `out_dir/cases/`.
    pub keep_cases: bool,
    /// Never read or write the modal cache.
    pub no_cache: bool,
}

/// What a sweep or a merge did.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// Cases that ended in an error (the exit status, capped).
    pub failed: usize,
    /// Text printed at the end.
    pub text: String,
}

/// `--jobs`: 1 to [`MAX_JOBS_PER_CORE`] per core; all cores when not given.
fn worker_threads(jobs: Option<usize>) -> Result<usize> {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    match jobs {
        Some(0) => bail!("--jobs 0: expected at least one worker thread"),
        Some(n) if n > MAX_JOBS_PER_CORE * cores => bail!(
            "--jobs {n}: expected 1 to {} worker threads ({MAX_JOBS_PER_CORE} per core; this \
             machine has {cores} core(s))",
            MAX_JOBS_PER_CORE * cores
        ),
        Some(n) => Ok(n),
        None => Ok(cores),
    }
}

/// Run (or resume) a sweep; see the module documentation.
pub fn run(opts: &SweepOptions) -> Result<SweepReport> {
    let start = Instant::now();
    let jobs = worker_threads(opts.jobs)?;
    let mut sweep = Sweep::load(&opts.sweep)?;
    let shard = opts.shard.as_deref().map(Shard::parse).transpose()?;
    let manifest = Manifest::new(&sweep, shard);
    if opts.no_cache {
        // After the fingerprint: the modal cache does not change a case's results.
        for case in &mut sweep.cases {
            case.scenario.modes.cache = false;
        }
    }
    let dir = &opts.out_dir;
    // Before the directory's state is read: a second sweep started at the same instant is
    // refused here, not after both found the directory empty.
    let lock = DirLock::acquire(dir, "railimpact sweep")?;
    let kept_mark = opts.keep_cases.then_some(SUMMARY_FILE);
    let plan = plan_resume(dir, &manifest, opts.resume, kept_mark)?;
    manifest.write(dir)?;
    run_planned(opts, &sweep, &manifest, &plan, jobs)?;
    let records = shard_records(dir, &manifest)?;
    let files = write_outputs(dir, &manifest.axes, &records)?;
    let failed = records.values().filter(|r| !r.is_ok()).count();
    let shard_text = shard.map_or(String::new(), |s| {
        format!(" (shard {}/{} of {})", s.index, s.count, sweep.cases.len())
    });
    let mut notes = String::new();
    if let Some(pid) = lock.stale_pid() {
        notes += &format!(
            "note: took over the lock {} left by process {pid}, which ended without releasing \
             it (killed?)\n",
            lock.path().display()
        );
    }
    notes += &restored_note(dir, &plan.lost);
    drop(lock);
    let text = format!(
        "{notes}railimpact sweep: {} cases{shard_text}: {} run, {} finished before, \
         {failed} failed; {:.1} s on {jobs} thread(s)\nwrote {}\n",
        plan.shard_cases.len(),
        plan.todo.len(),
        plan.resumed(),
        start.elapsed().as_secs_f64(),
        file_list(&files)
    );
    Ok(SweepReport { failed, text })
}

/// Run the plan's cases on `jobs` worker threads under a progress bar; each case's record
/// (and with `--keep-cases` its run directory) is written as the case finishes. `Err` when a
/// record could not be written.
fn run_planned(
    opts: &SweepOptions,
    sweep: &Sweep,
    manifest: &Manifest,
    plan: &ResumePlan,
    jobs: usize,
) -> Result<()> {
    let bar = ProgressBar::new(plan.shard_cases.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} cases {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_position(plan.resumed() as u64);
    let write_errors: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("cannot start the worker threads")?;
    pool.install(|| {
        run_cases(
            sweep,
            &plan.todo,
            &ModalCache::FromScenario,
            &|outcome, full| {
                let record = finished_case(opts, sweep, &manifest.fingerprint, outcome, full);
                if let Err(message) = &outcome.result {
                    bar.println(format!("case {} failed: {message}", outcome.index));
                }
                if let Err(e) = record.write(&opts.out_dir)
                    && let Ok(mut w) = write_errors.lock()
                {
                    w.push(format!("{:#}", anyhow::Error::from(e)));
                }
                bar.inc(1);
            },
        );
    });
    bar.finish_and_clear();
    let write_errors = write_errors.into_inner().unwrap_or_default();
    if let Some(first) = write_errors.first() {
        bail!(
            "{} case record(s) could not be stored (the first: {first})",
            write_errors.len()
        );
    }
    Ok(())
}

/// The record of a finished case. With `--keep-cases` its run directory is written first
/// (as `railimpact run` writes it); if that fails the record is the case's error, naming the
/// directory.
fn finished_case(
    opts: &SweepOptions,
    sweep: &Sweep,
    fingerprint: &str,
    outcome: &CaseOutcome,
    full: Option<&Results>,
) -> Record {
    let record = Record::of(sweep, fingerprint, outcome);
    let Some(full) = full.filter(|_| opts.keep_cases) else {
        return record;
    };
    let case_dir = case_dir(&opts.out_dir, outcome.index);
    let written = OutputSet::begin(&case_dir).and_then(|set| {
        let began = Instant::now()
            .checked_sub(std::time::Duration::from_secs_f64(outcome.wall_s))
            .unwrap_or_else(Instant::now);
        write_output_set(
            set,
            full,
            None,
            format!("sweep case {}", outcome.index),
            began,
        )
    });
    match written {
        Ok(_) => record,
        Err(e) => Record::of(
            sweep,
            fingerprint,
            &CaseOutcome {
                result: Err(CaseError::Write {
                    path: case_dir.clone(),
                    message: format!("{e:#}"),
                }),
                ..outcome.clone()
            },
        ),
    }
}

/// The note on kept case directories that were incomplete and written again.
fn restored_note(dir: &Path, lost: &[usize]) -> String {
    if lost.is_empty() {
        return String::new();
    }
    let names: Vec<String> = lost
        .iter()
        .map(|&i| case_dir(dir, i).join(SUMMARY_FILE).display().to_string())
        .collect();
    format!(
        "restored {} kept case(s) whose run directory was incomplete (missing {})\n",
        lost.len(),
        names.join(", ")
    )
}

/// Write sweep.csv from the records (case order) and the plots; returns the files written.
/// A plot that cannot be drawn is a warning, the table stays.
fn write_outputs(
    dir: &Path,
    axes: &[String],
    records: &BTreeMap<usize, Record>,
) -> Result<Vec<PathBuf>> {
    let mut files = vec![write_table(dir, axes, records)?];
    let rows: Vec<&Vec<String>> = records.values().flat_map(|r| &r.rows).collect();
    match plot::plot_sweep(dir, axes, &header(axes), &rows) {
        Ok(true) => files.extend(["sweep.png", "sweep.svg"].map(|f| dir.join(f))),
        Ok(false) => {}
        Err(e) => eprintln!("warning: no sweep plot: {e:#}"),
    }
    Ok(files)
}

/// The files written, comma-separated.
fn file_list(files: &[PathBuf]) -> String {
    files
        .iter()
        .map(|f| f.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// `railimpact sweep merge DIR... --out OUT`: combine shard directories into one sweep.csv
/// (and a complete sweep directory), refusing shards of different sweeps and missing or
/// duplicated cases before writing anything.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<SweepReport> {
    let merged = merge_shards(dirs)?;
    merged.write(out)?;
    let files = write_outputs(out, &merged.manifest.axes, &merged.records)?;
    let failed = merged.records.values().filter(|r| !r.is_ok()).count();
    Ok(SweepReport {
        failed,
        text: format!(
            "railimpact sweep merge: {} cases from {} director{}, {failed} failed\nwrote {}\n",
            merged.manifest.cases,
            dirs.len(),
            if dirs.len() == 1 { "y" } else { "ies" },
            file_list(&files)
        ),
    })
}
