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

use crate::app::run_cmd::SUMMARY_FILE;
use crate::app::run_cmd::write_output_set;
use crate::atomic::{OutputSet, write_string_atomic};
use crate::dir_lock::DirLock;
use crate::output::plot::{Axis, LineChart, Mark, Series};
use crate::output::run_plots::model_label;
use crate::sweep::run::{CaseError, CaseOutcome, run_cases};
use crate::sweep::{Sweep, value_text};
use crate::track::ModalCache;
use anyhow::{Context, Result, anyhow, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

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

/// Name of the manifest in an output directory.
pub const MANIFEST: &str = "sweep.json";
/// Name of the results table.
pub const TABLE: &str = "sweep.csv";
const RESULTS_DIR: &str = "results";
const FORMAT: &str = "railimpact-sweep-3";

/// The fixed result columns of sweep.csv between `model` and `status`.
pub use crate::sweep::run::FIGURE_COLUMNS;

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
    pub fn parse(text: &str) -> Result<Self> {
        let err = || {
            anyhow!(
                "--shard {text}: expected I/N with integers 0 <= I < N (e.g. 0/4 .. 3/4, as \
                 $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT of an array 0-(N-1))"
            )
        };
        let (i, n) = text.split_once('/').ok_or_else(err)?;
        let index: usize = i.trim().parse().map_err(|_| err())?;
        let count: usize = n.trim().parse().map_err(|_| err())?;
        if count == 0 || index >= count {
            return Err(err());
        }
        Ok(Self { index, count })
    }
}

/// `sweep.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Manifest {
    format: String,
    fingerprint: String,
    sweep_file: String,
    cases: usize,
    axes: Vec<String>,
    models: Vec<String>,
    shard: Option<Shard>,
}

/// `results/case-NNNNNN.json`: one case's rows of sweep.csv.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Record {
    fingerprint: String,
    case: usize,
    status: String,
    message: String,
    wall_s: f64,
    rows: Vec<Vec<String>>,
    /// SHA-256 (hex) of the fingerprint, case, status, message and rows ([`record_checksum`]).
    checksum: String,
}

/// The checksum of a record's content: SHA-256 of the JSON text of (fingerprint, case,
/// status, message, rows), all strings and integers, so it survives the JSON round trip
/// exactly (`wall_s` is left out: its number is in the rows' text).
fn record_checksum(r: &Record) -> String {
    let body = (&r.fingerprint, r.case, &r.status, &r.message, &r.rows);
    let text = serde_json::to_string(&body).unwrap_or_default();
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The header of sweep.csv.
fn header(axes: &[String]) -> Vec<String> {
    let mut h = vec!["case".to_string()];
    h.extend(axes.iter().cloned());
    h.push("model".into());
    h.extend(FIGURE_COLUMNS.iter().map(|c| c.to_string()));
    h.extend(["status", "message", "wall_s"].map(String::from));
    h
}

fn record_path(dir: &Path, case: usize) -> PathBuf {
    dir.join(RESULTS_DIR).join(format!("case-{case:06}.json"))
}

fn read_manifest(dir: &Path) -> Result<Option<Manifest>> {
    let path = dir.join(MANIFEST);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let m: Manifest = serde_json::from_str(&text)
        .with_context(|| format!("{} is not a railimpact sweep manifest", path.display()))?;
    if m.format != FORMAT {
        bail!(
            "{}: format `{}`, expected `{FORMAT}`",
            path.display(),
            m.format
        );
    }
    Ok(Some(m))
}

/// The records in `dir/results` of the sweep `fingerprint`, by case.
fn read_records(dir: &Path, fingerprint: &str) -> Result<BTreeMap<usize, Record>> {
    let results = dir.join(RESULTS_DIR);
    let mut out = BTreeMap::new();
    let entries = match std::fs::read_dir(&results) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(e).with_context(|| format!("cannot list {}", results.display())),
    };
    for entry in entries {
        let path = entry?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if !(name.starts_with("case-") && name.ends_with(".json")) {
            continue;
        }
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let r: Record = serde_json::from_str(&text)
            .with_context(|| format!("{} is not a sweep case record", path.display()))?;
        if r.fingerprint != fingerprint {
            bail!(
                "{} belongs to another sweep (fingerprint {}, expected {fingerprint})",
                path.display(),
                r.fingerprint
            );
        }
        if record_checksum(&r) != r.checksum {
            bail!(
                "{} was edited after the sweep wrote it: its rows do not match their checksum; \
                 refused rather than used or silently run again (its numbers cannot be \
                 trusted); delete the file to run case {} again with --resume",
                path.display(),
                r.case
            );
        }
        out.insert(r.case, r);
    }
    Ok(out)
}

/// Shortest round-trip text of a number (what summary.json holds, too).
fn num(x: f64) -> String {
    format!("{x}")
}

/// The record of a finished case.
fn record_of(sweep: &Sweep, fingerprint: &str, outcome: &CaseOutcome) -> Record {
    let case = &sweep.cases[outcome.index];
    let prefix: Vec<String> = std::iter::once(case.index.to_string())
        .chain(case.values.iter().map(value_text))
        .collect();
    let wall = num(outcome.wall_s);
    let (status, message, rows) = match &outcome.result {
        Ok(figures) => {
            let rows = figures
                .iter()
                .map(|f| {
                    let m = &f.metrics;
                    let mut row = prefix.clone();
                    row.push(f.model.name().to_string());
                    row.extend(
                        [
                            m.peak_contact_force_n,
                            m.min_contact_force_n,
                            m.contact_loss_duration_s,
                            m.peak_rail_acceleration_m_s2,
                            f.overall_force_db,
                            f.overall_acceleration_db,
                        ]
                        .map(num),
                    );
                    row.extend(
                        [
                            f.track_lwa_db,
                            f.sel_db,
                            f.lafmax_db,
                            f.baseline_sel_db,
                            f.baseline_lafmax_db,
                        ]
                        .map(|v| v.map_or(String::new(), num)),
                    );
                    row.extend(["ok".to_string(), String::new(), wall.clone()]);
                    row
                })
                .collect();
            ("ok", String::new(), rows)
        }
        Err(error) => {
            let message = error.to_string();
            let rows = sweep
                .models
                .iter()
                .map(|m| {
                    let mut row = prefix.clone();
                    row.push(m.name().to_string());
                    row.extend(FIGURE_COLUMNS.iter().map(|_| String::new()));
                    row.extend(["error".to_string(), message.clone(), wall.clone()]);
                    row
                })
                .collect();
            ("error", message, rows)
        }
    };
    let mut record = Record {
        fingerprint: fingerprint.to_string(),
        case: outcome.index,
        status: status.to_string(),
        message,
        wall_s: outcome.wall_s,
        rows,
        checksum: String::new(),
    };
    record.checksum = record_checksum(&record);
    record
}

/// The directory `--keep-cases` writes case `case` to.
fn case_dir(dir: &Path, case: usize) -> PathBuf {
    dir.join("cases").join(format!("case-{case:06}"))
}

/// Write sweep.csv from the records (case order) and the plots; returns the files written.
fn write_outputs(
    dir: &Path,
    axes: &[String],
    records: &BTreeMap<usize, Record>,
) -> Result<Vec<PathBuf>> {
    let head = header(axes);
    let csv_path = dir.join(TABLE);
    crate::atomic::write_atomic(&csv_path, |out| {
        let mut w = csv::Writer::from_writer(out);
        w.write_record(&head)?;
        for r in records.values() {
            for row in &r.rows {
                w.write_record(row)?;
            }
        }
        w.flush()?;
        Ok(())
    })?;
    let mut files = vec![csv_path];
    let rows: Vec<&Vec<String>> = records.values().flat_map(|r| &r.rows).collect();
    match plot_sweep(dir, axes, &head, &rows) {
        Ok(true) => files.extend(["sweep.png", "sweep.svg"].map(|f| dir.join(f))),
        Ok(false) => {}
        Err(e) => eprintln!("warning: no sweep plot: {e:#}"),
    }
    Ok(files)
}

/// A figure plotted against the first axis: a column of sweep.csv, or minus a second one
/// (`minus`: the flat's increase over its baseline), times `factor`, with its axis label.
struct Plotted {
    column: &'static str,
    minus: Option<&'static str>,
    label: &'static str,
    factor: f64,
    /// Drawn only when some successful row has a value (the noise columns are empty without
    /// the noise stage or the baseline).
    optional: bool,
}

/// The figures plotted against the first axis, one panel each.
const PLOTTED: [Plotted; 8] = [
    Plotted {
        column: "peak_contact_force_n",
        minus: None,
        label: "Peak contact force (kN)",
        factor: 1e-3,
        optional: false,
    },
    Plotted {
        column: "contact_loss_duration_s",
        minus: None,
        label: "Time without contact (ms)",
        factor: 1e3,
        optional: false,
    },
    Plotted {
        column: "peak_rail_acceleration_m_s2",
        minus: None,
        label: "Peak rail acceleration (m/s²)",
        factor: 1.0,
        optional: false,
    },
    Plotted {
        column: "overall_acceleration_db",
        minus: None,
        label: "Overall rail acceleration level (dB)",
        factor: 1.0,
        optional: false,
    },
    Plotted {
        column: "track_lwa_db",
        minus: None,
        label: "Sound power L_WA, rail + half sleepers (dB(A) re 1e-12 W)",
        factor: 1.0,
        optional: true,
    },
    Plotted {
        column: "lafmax_db",
        minus: None,
        label: "Pass-by L_AFmax (dB re 20 µPa)",
        factor: 1.0,
        optional: true,
    },
    Plotted {
        column: "sel_db",
        minus: None,
        label: "Pass-by SEL (dB re (20 µPa)² s)",
        factor: 1.0,
        optional: true,
    },
    Plotted {
        column: "lafmax_db",
        minus: Some("baseline_lafmax_db"),
        label: "Flat minus baseline, ΔL_AFmax (dB)",
        factor: 1.0,
        optional: true,
    },
];

/// sweep.png/.svg: each figure of [`PLOTTED`] against the first axis, one line per model
/// and per combination of the other axes' values. Returns false when no case succeeded.
fn plot_sweep(dir: &Path, axes: &[String], head: &[String], rows: &[&Vec<String>]) -> Result<bool> {
    let col = |name: &str| {
        head.iter()
            .position(|h| h == name)
            .ok_or_else(|| anyhow!("sweep.csv has no column {name}"))
    };
    let (status, model) = (col("status")?, col("model")?);
    let ok: Vec<&Vec<String>> = rows.iter().copied().filter(|r| r[status] == "ok").collect();
    if ok.is_empty() {
        return Ok(false);
    }
    let x_col = 1;
    let numeric = ok.iter().all(|r| r[x_col].parse::<f64>().is_ok());
    let mut categories: Vec<String> = Vec::new();
    for r in &ok {
        if !categories.contains(&r[x_col]) {
            categories.push(r[x_col].clone());
        }
    }
    let x_of = |r: &Vec<String>| -> f64 {
        if numeric {
            r[x_col].parse().unwrap_or(f64::NAN)
        } else {
            categories.iter().position(|c| *c == r[x_col]).unwrap_or(0) as f64
        }
    };
    let x_label = if numeric {
        axes[0].clone()
    } else {
        format!("{} (values in order: {})", axes[0], categories.join(" | "))
    };
    // Series: model + the other axes' values, in order of first appearance.
    let mut keys: Vec<(String, String)> = Vec::new();
    let series_key = |r: &Vec<String>| -> (String, String) {
        let others: Vec<String> = axes
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, a)| format!("{a} = {}", r[1 + i]))
            .collect();
        (r[model].clone(), others.join(", "))
    };
    for r in &ok {
        let k = series_key(r);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut charts = Vec::new();
    for p in &PLOTTED {
        let c = col(p.column)?;
        let minus = p.minus.map(col).transpose()?;
        let value = |r: &Vec<String>| -> f64 {
            let v = r[c].parse::<f64>().unwrap_or(f64::NAN);
            let m = minus.map_or(Ok(0.0), |m| r[m].parse::<f64>());
            m.map_or(f64::NAN, |m| (v - m) * p.factor)
        };
        if p.optional && !ok.iter().any(|r| value(r).is_finite()) {
            continue;
        }
        let series = keys
            .iter()
            .map(|k| {
                let mut pts: Vec<(f64, f64)> = ok
                    .iter()
                    .filter(|r| series_key(r) == *k)
                    .map(|r| (x_of(r), value(r)))
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let name = if k.1.is_empty() {
                    model_label(&k.0)
                } else {
                    format!("{}, {}", model_label(&k.0), k.1)
                };
                Series::line(
                    name,
                    pts.iter().map(|p| p.0).collect(),
                    pts.iter().map(|p| p.1).collect(),
                )
                .with_mark(Mark::LinePoints)
            })
            .collect();
        charts.push(LineChart {
            title: p.label.to_string(),
            subtitle: format!(
                "{} successful case rows, one line per model and series",
                ok.len()
            ),
            x: Axis::linear(x_label.clone()),
            y: Axis::linear(p.label),
            series,
        });
    }
    LineChart::save_panels_png_and_svg(&charts, 2, dir, "sweep")?;
    Ok(true)
}

/// Run (or resume) a sweep; see the module documentation.
pub fn run(opts: &SweepOptions) -> Result<SweepReport> {
    let start = Instant::now();
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let jobs = match opts.jobs {
        Some(0) => bail!("--jobs 0: expected at least one worker thread"),
        Some(n) if n > MAX_JOBS_PER_CORE * cores => bail!(
            "--jobs {n}: expected 1 to {} worker threads ({MAX_JOBS_PER_CORE} per core; this \
             machine has {cores} core(s))",
            MAX_JOBS_PER_CORE * cores
        ),
        Some(n) => n,
        None => cores,
    };
    let mut sweep = Sweep::load(&opts.sweep)?;
    let shard = opts.shard.as_deref().map(Shard::parse).transpose()?;
    let fingerprint = sweep.fingerprint();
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
    let manifest = Manifest {
        format: FORMAT.to_string(),
        fingerprint: fingerprint.clone(),
        sweep_file: opts.sweep.display().to_string(),
        cases: sweep.cases.len(),
        axes: sweep.axes.iter().map(|a| a.key.clone()).collect(),
        models: sweep.models.iter().map(|m| m.name().to_string()).collect(),
        shard,
    };
    let done = match read_manifest(dir)? {
        None => BTreeMap::new(),
        Some(_) if !opts.resume => bail!(
            "{} already holds a sweep ({MANIFEST}): pass --resume to continue it, or choose \
             another --out",
            dir.display()
        ),
        Some(old) => {
            if old.fingerprint != fingerprint {
                bail!(
                    "--resume: {} holds another sweep (from {}; its cases or models differ \
                     from {})",
                    dir.display(),
                    old.sweep_file,
                    opts.sweep.display()
                );
            }
            if old.shard != shard {
                bail!(
                    "--resume: {} holds shard {}, not {}",
                    dir.display(),
                    old.shard
                        .map_or("(none)".into(), |s| format!("{}/{}", s.index, s.count)),
                    shard.map_or("(none)".into(), |s| format!("{}/{}", s.index, s.count)),
                );
            }
            read_records(dir, &fingerprint)?
        }
    };
    let mine: Vec<usize> = (0..sweep.cases.len())
        .filter(|i| shard.is_none_or(|s| i % s.count == s.index))
        .collect();
    // With --keep-cases a finished case whose run directory is incomplete is run again.
    let lost: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|i| {
            opts.keep_cases
                && done.get(i).is_some_and(|r| r.status == "ok")
                && !case_dir(dir, *i).join(SUMMARY_FILE).is_file()
        })
        .collect();
    let todo: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|i| done.get(i).is_none_or(|r| r.status != "ok") || lost.contains(i))
        .collect();
    let resumed = mine.len() - todo.len();
    write_string_atomic(
        &dir.join(MANIFEST),
        &serde_json::to_string_pretty(&manifest)?,
    )?;

    let bar = ProgressBar::new(mine.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} cases {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_position(resumed as u64);
    let write_errors: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("cannot start the worker threads")?;
    pool.install(|| {
        run_cases(
            &sweep,
            &todo,
            &ModalCache::FromScenario,
            &|outcome, full| {
                let mut record = record_of(&sweep, &fingerprint, outcome);
                if opts.keep_cases
                    && let Some(full) = full
                {
                    let case_dir = case_dir(dir, outcome.index);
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
                    if let Err(e) = written {
                        record = record_of(
                            &sweep,
                            &fingerprint,
                            &CaseOutcome {
                                result: Err(CaseError::Write {
                                    path: case_dir.clone(),
                                    message: format!("{e:#}"),
                                }),
                                ..outcome.clone()
                            },
                        );
                    }
                }
                if let Err(message) = &outcome.result {
                    bar.println(format!("case {} failed: {message}", outcome.index));
                }
                let path = record_path(dir, outcome.index);
                let text = serde_json::to_string_pretty(&record).map_err(anyhow::Error::from);
                if let Err(e) = text.and_then(|t| write_string_atomic(&path, &t))
                    && let Ok(mut w) = write_errors.lock()
                {
                    w.push(format!("{e:#}"));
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
    let mut records = read_records(dir, &fingerprint)?;
    records.retain(|i, _| i % shard.map_or(1, |s| s.count) == shard.map_or(0, |s| s.index));
    if let Some(missing) = mine.iter().find(|i| !records.contains_key(i)) {
        bail!(
            "case {missing} has no record in {}",
            dir.join(RESULTS_DIR).display()
        );
    }
    let files = write_outputs(dir, &manifest.axes, &records)?;
    let failed = records.values().filter(|r| r.status != "ok").count();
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
    if !lost.is_empty() {
        let names: Vec<String> = lost
            .iter()
            .map(|&i| case_dir(dir, i).join(SUMMARY_FILE).display().to_string())
            .collect();
        notes += &format!(
            "restored {} kept case(s) whose run directory was incomplete (missing {})\n",
            lost.len(),
            names.join(", ")
        );
    }
    drop(lock);
    let text = format!(
        "{notes}railimpact sweep: {} cases{shard_text}: {} run, {resumed} finished before, \
         {failed} failed; {:.1} s on {jobs} thread(s)\nwrote {}\n",
        mine.len(),
        todo.len(),
        start.elapsed().as_secs_f64(),
        files
            .iter()
            .map(|f| f.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(SweepReport { failed, text })
}

/// `railimpact sweep merge DIR... --out OUT`: combine shard directories into one sweep.csv
/// (and a complete sweep directory), refusing shards of different sweeps and missing or
/// duplicated cases before writing anything.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<SweepReport> {
    if dirs.is_empty() {
        bail!("sweep merge: no shard directories given");
    }
    let mut first: Option<(PathBuf, Manifest)> = None;
    let mut all: BTreeMap<usize, (PathBuf, Record)> = BTreeMap::new();
    for d in dirs {
        let m = read_manifest(d)?.ok_or_else(|| {
            anyhow!(
                "sweep merge: {} has no {MANIFEST} (not a sweep output directory)",
                d.display()
            )
        })?;
        if let Some((fd, fm)) = &first {
            if fm.fingerprint != m.fingerprint {
                bail!(
                    "sweep merge: {} is from another sweep than {} ({} vs {}: the cases or \
                     models differ)",
                    d.display(),
                    fd.display(),
                    m.sweep_file,
                    fm.sweep_file
                );
            }
        } else {
            first = Some((d.clone(), m.clone()));
        }
        for (case, r) in read_records(d, &m.fingerprint)? {
            if let Some((other, _)) = all.get(&case) {
                bail!(
                    "sweep merge: case {case} is in both {} and {}",
                    other.display(),
                    d.display()
                );
            }
            all.insert(case, (d.clone(), r));
        }
    }
    let (_, manifest) = first.ok_or_else(|| anyhow!("sweep merge: no shard directories"))?;
    let missing: Vec<String> = (0..manifest.cases)
        .filter(|i| !all.contains_key(i))
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        let shown = missing
            .iter()
            .take(10)
            .cloned()
            .collect::<Vec<_>>()
            .join(", ");
        bail!(
            "sweep merge: {} of {} cases missing (case {shown}{}): a shard is absent or \
             unfinished",
            missing.len(),
            manifest.cases,
            if missing.len() > 10 { ", ..." } else { "" }
        );
    }
    let records: BTreeMap<usize, Record> = all.into_iter().map(|(i, (_, r))| (i, r)).collect();
    for r in records.values() {
        write_string_atomic(&record_path(out, r.case), &serde_json::to_string_pretty(r)?)?;
    }
    let merged = Manifest {
        shard: None,
        ..manifest.clone()
    };
    write_string_atomic(&out.join(MANIFEST), &serde_json::to_string_pretty(&merged)?)?;
    let files = write_outputs(out, &manifest.axes, &records)?;
    let failed = records.values().filter(|r| r.status != "ok").count();
    Ok(SweepReport {
        failed,
        text: format!(
            "railimpact sweep merge: {} cases from {} director{}, {failed} failed\nwrote {}\n",
            manifest.cases,
            dirs.len(),
            if dirs.len() == 1 { "y" } else { "ies" },
            files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::run::FIGURE_COLUMNS;

    /// sweep.csv rows of a speed sweep, two models; the noise columns filled or empty.
    fn table(noise: bool) -> (Vec<String>, Vec<Vec<String>>) {
        let mut head: Vec<String> = ["case", "vehicle.speed_m_s", "model"]
            .map(String::from)
            .to_vec();
        head.extend(FIGURE_COLUMNS.iter().map(|c| c.to_string()));
        head.extend(["status", "message", "wall_s"].map(String::from));
        let mut rows = Vec::new();
        for (i, v) in [10.0, 20.0, 30.0].iter().enumerate() {
            for (m, model) in ["hertz", "nonhertz"].iter().enumerate() {
                let mut r = vec![i.to_string(), v.to_string(), model.to_string()];
                for (k, c) in FIGURE_COLUMNS.iter().enumerate() {
                    let is_noise = FIGURE_COLUMNS[6..].contains(c);
                    let x = 100.0 + 10.0 * k as f64 + v + m as f64;
                    r.push(if is_noise && !noise {
                        String::new()
                    } else {
                        x.to_string()
                    });
                }
                r.extend(["ok".into(), String::new(), "1.0".into()]);
                rows.push(r);
            }
        }
        (head, rows)
    }

    #[test]
    fn sweep_plot_gains_the_noise_panels_when_the_columns_hold_values() {
        for noise in [true, false] {
            let (head, rows) = table(noise);
            let refs: Vec<&Vec<String>> = rows.iter().collect();
            let dir = tempfile::tempdir().unwrap();
            let axes = vec!["vehicle.speed_m_s".to_string()];
            assert!(plot_sweep(dir.path(), &axes, &head, &refs).unwrap());
            let svg = std::fs::read_to_string(dir.path().join("sweep.svg")).unwrap();
            assert!(svg.contains("Peak contact force (kN)"));
            for label in [
                "Pass-by L_AFmax (dB re 20 µPa)",
                "Pass-by SEL (dB re (20 µPa)² s)",
                "Flat minus baseline, ΔL_AFmax (dB)",
                "Sound power L_WA",
            ] {
                assert_eq!(svg.contains(label), noise, "{label}, noise columns {noise}");
            }
            // The ΔL panel plots lafmax - baseline_lafmax: here 10 x (8 - 10) = -20 dB for
            // every row, the value the axis must span.
            if noise {
                assert!(svg.contains("-20"), "ΔL_AFmax axis without -20");
            }
        }
    }
}
