//! `railimpact sweep` end to end: the sweep's numbers are those of `railimpact run` on each
//! case (any --jobs, sharded and merged), a killed sweep resumes without rerunning finished
//! cases, and bad sweep files or merges are refused before anything is written.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use common::BIN;

/// The figures compared between sweep.csv and summary.json.
const FIGURES: [&str; 9] = [
    "peak_contact_force_n",
    "min_contact_force_n",
    "contact_loss_duration_s",
    "peak_rail_acceleration_m_s2",
    "overall_force_db",
    "overall_acceleration_db",
    "track_lwa_db",
    "sel_db",
    "lafmax_db",
];

fn railimpact(args: &[&str], dir: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("railimpact runs")
}

fn ok(out: Output) -> Output {
    assert!(
        out.status.success(),
        "railimpact failed: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Header and rows of a CSV file.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let head = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(String::from).collect())
        .collect();
    (head, rows)
}

/// sweep.csv without its `wall_s` column (the only one that may differ between runs).
fn without_wall(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let (head, rows) = read_csv(path);
    let w = head.iter().position(|h| h == "wall_s").unwrap();
    let strip = |r: &Vec<String>| {
        r.iter()
            .enumerate()
            .filter(|(i, _)| *i != w)
            .map(|(_, v)| v.clone())
            .collect::<Vec<_>>()
    };
    (strip(&head), rows.iter().map(strip).collect())
}

/// The number `key` of `models.<model>` in summary.json, parsed from its text by Rust's
/// correctly rounded parser (serde_json's default float parsing may be off by one ulp).
fn summary_number(summary: &str, model: &str, key: &str) -> f64 {
    let models = summary.find("\"models\"").expect("summary has models");
    let start = models
        + summary[models..]
            .find(&format!("\"{model}\": {{"))
            .expect("model");
    let at = start + summary[start..].find(&format!("\"{key}\": ")).expect("key") + key.len() + 4;
    let text: String = summary[at..]
        .chars()
        .take_while(|c| !matches!(c, ',' | '\n' | '}'))
        .collect();
    text.trim().parse().expect("a number")
}

/// A base scenario with the shared modal cache, written in `dir`; without the rolling-noise
/// baseline (sweep.csv holds the flat run's figures only; the baseline would double the time
/// loops of every case).
fn base(dir: &Path) -> PathBuf {
    common::scenario_file(dir, "base.toml", "[noise]\nbaseline = false\n")
}

/// Every result of `railimpact sweep` equals that of `railimpact run` on the same scenario,
/// bit for bit (both print shortest round-trip decimals of the same f64), for two thread
/// counts and for three shards merged: the cases share no numerical work that depends on
/// scheduling.
#[test]
fn sweep_equals_separate_runs_for_any_jobs_and_shards() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    base(dir);
    let speeds = [12.0, 22.0];
    let loads = [30000.0, 36000.0];
    std::fs::write(
        dir.join("grid.toml"),
        "scenario = \"base.toml\"\ncontact = [\"hertz\", \"nonhertz\"]\n\
         [[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [12.0, 22.0]\n\
         [[axis]]\nkey = \"vehicle.static_load_n\"\nvalues = [30000.0, 36000.0]\n",
    )
    .unwrap();
    ok(railimpact(
        &["sweep", "grid.toml", "--out", "j1", "--jobs", "1"],
        dir,
    ));
    ok(railimpact(
        &["sweep", "grid.toml", "--out", "j2", "--jobs", "2"],
        dir,
    ));
    for i in 0..3 {
        let shard = format!("{i}/3");
        let out = format!("s{i}");
        ok(railimpact(
            &["sweep", "grid.toml", "--out", &out, "--shard", &shard],
            dir,
        ));
    }
    ok(railimpact(
        &["sweep", "merge", "s0", "s1", "s2", "--out", "merged"],
        dir,
    ));
    let (head, rows) = read_csv(&dir.join("j1/sweep.csv"));
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    assert_eq!(rows.len(), 8, "4 cases x 2 models");
    // Grid order: the last axis varies fastest.
    let mut case = 0;
    for &v in &speeds {
        for &f in &loads {
            let scenario = dir.join(format!("case{case}.toml"));
            std::fs::write(
                &scenario,
                format!(
                    "[vehicle]\nspeed_m_s = {v:?}\nstatic_load_n = {f:?}\n[modes]\ncache_dir = \"{}\"\n\
                     [noise]\nbaseline = false\n",
                    common::modes_dir()
                ),
            )
            .unwrap();
            let out = format!("run{case}");
            ok(railimpact(
                &["run", scenario.to_str().unwrap(), "--out", &out],
                dir,
            ));
            let summary = std::fs::read_to_string(dir.join(&out).join("summary.json")).unwrap();
            for model in ["hertz", "nonhertz"] {
                let row = rows
                    .iter()
                    .find(|r| r[col("case")] == case.to_string() && r[col("model")] == model)
                    .unwrap();
                assert_eq!(row[col("status")], "ok");
                assert_eq!(row[col("vehicle.speed_m_s")].parse::<f64>().unwrap(), v);
                assert_eq!(row[col("vehicle.static_load_n")].parse::<f64>().unwrap(), f);
                for fig in FIGURES {
                    let expected = summary_number(&summary, model, fig);
                    let got: f64 = row[col(fig)].parse().unwrap();
                    assert_eq!(got, expected, "case {case} {model} {fig}");
                }
                // The base scenario has no baseline: its columns are empty.
                for fig in ["baseline_sel_db", "baseline_lafmax_db"] {
                    assert_eq!(row[col(fig)], "", "case {case} {model} {fig}");
                }
            }
            case += 1;
        }
    }
    let reference = without_wall(&dir.join("j1/sweep.csv"));
    assert_eq!(without_wall(&dir.join("j2/sweep.csv")), reference);
    assert_eq!(without_wall(&dir.join("merged/sweep.csv")), reference);
    assert!(dir.join("merged/sweep.png").exists() && dir.join("j1/sweep.svg").exists());
}

/// The case records of a sweep directory, by file name: their full text.
fn records(dir: &Path) -> BTreeMap<String, String> {
    match std::fs::read_dir(dir.join("results")) {
        Err(_) => BTreeMap::new(),
        Ok(entries) => entries
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .map(|p| {
                (
                    p.file_name().unwrap().to_string_lossy().into_owned(),
                    std::fs::read_to_string(&p).unwrap(),
                )
            })
            .collect(),
    }
}

/// A sweep killed (SIGKILL) after some cases and resumed gives the uninterrupted sweep.csv;
/// the finished cases are not rerun: their records, which hold each case's measured wall
/// time, are unchanged byte for byte, and the resume reports them as finished before.
#[test]
fn killed_sweep_resumes_without_rerunning_finished_cases() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    base(dir);
    std::fs::write(
        dir.join("speeds.toml"),
        "scenario = \"base.toml\"\ncontact = [\"hertz\"]\n\
         [[axis]]\nkey = \"vehicle.speed_km_h\"\nrange = { start = 20, stop = 140, count = 12 }\n",
    )
    .unwrap();
    ok(railimpact(
        &["sweep", "speeds.toml", "--out", "whole", "--jobs", "1"],
        dir,
    ));
    let mut child = Command::new(BIN)
        .args(["sweep", "speeds.toml", "--out", "killed", "--jobs", "1"])
        .current_dir(dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while records(&dir.join("killed")).len() < 2 && t.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = records(&dir.join("killed"));
    assert!(
        (2..12).contains(&before.len()),
        "the kill should land mid-sweep: {} of 12 cases were stored",
        before.len()
    );
    assert!(!dir.join("killed/sweep.csv").exists());
    // Without --resume an existing sweep directory is refused.
    let refused = railimpact(&["sweep", "speeds.toml", "--out", "killed"], dir);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--resume"));
    let out = ok(railimpact(
        &["sweep", "speeds.toml", "--out", "killed", "--resume"],
        dir,
    ));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(&format!(
            "{} run, {} finished before",
            12 - before.len(),
            before.len()
        )),
        "{text}"
    );
    let after = records(&dir.join("killed"));
    assert_eq!(after.len(), 12);
    for (name, text) in &before {
        assert_eq!(&after[name], text, "{name} was rewritten");
    }
    assert_eq!(
        without_wall(&dir.join("killed/sweep.csv")),
        without_wall(&dir.join("whole/sweep.csv"))
    );
}

/// Run a sweep file that must be refused: its error names `expected`, the exit status is 1
/// and the output directory is not created.
fn refused(dir: &Path, name: &str, text: &str, expected: &[&str]) {
    std::fs::write(dir.join(name), text).unwrap();
    let out_dir = format!("out-{name}");
    let out = railimpact(&["sweep", name, "--out", &out_dir], dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{name}: {err}");
    for e in expected {
        assert!(err.contains(e), "{name}: expected `{e}` in: {err}");
    }
    assert!(!dir.join(&out_dir).exists(), "{name}: output was written");
}

#[test]
fn bad_sweep_files_and_incomplete_merges_are_refused_before_writing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    base(dir);
    refused(
        dir,
        "unknown.toml",
        "contacts = [\"hertz\"]\n[[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [10.0]\n",
        &["unknown.toml", "unknown field `contacts`"],
    );
    refused(
        dir,
        "empty.toml",
        "[[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = []\n",
        &["axis 1 (`vehicle.speed_m_s`)", "at least one value"],
    );
    refused(
        dir,
        "zip.toml",
        "mode = \"zip\"\n[[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [10.0, 20.0]\n\
         [[axis]]\nkey = \"support.pad_stiffness_n_per_m\"\nvalues = [1e8, 2e8, 4e8]\n",
        &[
            "equal length",
            "`vehicle.speed_m_s` has 2",
            "`support.pad_stiffness_n_per_m` has 3",
        ],
    );
    refused(
        dir,
        "range.toml",
        "[[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [10.0, 20.0]\n\
         [[axis]]\nkey = \"support.pad_width_m\"\nvalues = [0.15, -0.1]\n",
        &[
            "axis 2 (`support.pad_width_m`), case 1 (vehicle.speed_m_s = 10, support.pad_width_m = -0.1)",
            "support.pad_width_m",
        ],
    );
    refused(
        dir,
        "nokey.toml",
        "[[axis]]\nkey = \"support.pad_stifness_n_per_m\"\nvalues = [1e8]\n",
        &["`support` has no key `pad_stifness_n_per_m`"],
    );
    // Merge of incomplete shards: two of three shards of a three-case Hertz sweep.
    std::fs::write(
        dir.join("three.toml"),
        "scenario = \"base.toml\"\ncontact = [\"hertz\"]\n\
         [[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [10.0, 15.0, 20.0]\n",
    )
    .unwrap();
    ok(railimpact(
        &["sweep", "three.toml", "--out", "a", "--shard", "0/3"],
        dir,
    ));
    ok(railimpact(
        &["sweep", "three.toml", "--out", "c", "--shard", "2/3"],
        dir,
    ));
    let out = railimpact(&["sweep", "merge", "a", "c", "--out", "m"], dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("1 of 3 cases missing (case 1)"), "{err}");
    assert!(!dir.join("m").exists());
    // The same shard twice: case 0 duplicated.
    let out = railimpact(&["sweep", "merge", "a", "a", "c", "--out", "m"], dir);
    assert!(String::from_utf8_lossy(&out.stderr).contains("case 0 is in both"));
    // Shards of another sweep.
    std::fs::write(
        dir.join("other.toml"),
        "scenario = \"base.toml\"\ncontact = [\"hertz\"]\n\
         [[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [10.0, 15.0, 21.0]\n",
    )
    .unwrap();
    ok(railimpact(
        &["sweep", "other.toml", "--out", "b", "--shard", "1/3"],
        dir,
    ));
    let out = railimpact(&["sweep", "merge", "a", "b", "c", "--out", "m"], dir);
    assert!(String::from_utf8_lossy(&out.stderr).contains("is from another sweep"));
    assert!(!dir.join("m").exists());
    // Bad options.
    let out = railimpact(
        &["sweep", "three.toml", "--out", "x", "--shard", "3/3"],
        dir,
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("0 <= I < N"));
    assert!(!dir.join("x").exists());
    // --jobs beyond 4 threads per core, and a negative count, name --jobs.
    let out = railimpact(
        &["sweep", "three.toml", "--out", "x", "--jobs", "100000"],
        dir,
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--jobs 100000") && err.contains("per core"),
        "{err}"
    );
    let out = railimpact(&["sweep", "three.toml", "--out", "x", "--jobs", "-1"], dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--jobs") && err.contains("-1"), "{err}");
    assert!(!dir.join("x").exists());
}

/// A case that fails at run time (more time steps than its `limits.max_time_steps`: a valid
/// scenario, refused only when the run is prepared) is recorded with its error, the others
/// run, and the exit status is the number of failed cases; `--keep-cases` keeps the run
/// directory of the finished case.
#[test]
fn failed_case_is_recorded_and_counted_in_the_exit_status() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    base(dir);
    std::fs::write(
        dir.join("fail.toml"),
        "scenario = \"base.toml\"\ncontact = [\"hertz\"]\n\
         [[axis]]\nkey = \"limits.max_time_steps\"\nvalues = [10000000, 100]\n",
    )
    .unwrap();
    let out = railimpact(&["sweep", "fail.toml", "--out", "o", "--keep-cases"], dir);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (head, rows) = read_csv(&dir.join("o/sweep.csv"));
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    assert_eq!(rows[0][col("status")], "ok");
    assert_eq!(rows[1][col("status")], "error");
    assert!(
        rows[1][col("message")].contains("time steps"),
        "{:?}",
        rows[1]
    );
    assert_eq!(rows[1][col("peak_contact_force_n")], "");
    // --keep-cases: the finished case's run directory, none for the failed one.
    for f in [
        "contact_force.csv",
        "scenario.toml",
        "spectra.csv",
        "force_time.png",
        "sound_power.csv",
        "summary.json",
    ] {
        assert!(dir.join("o/cases/case-000000").join(f).exists(), "{f}");
    }
    assert!(!dir.join("o/cases/case-000001").exists());
}

/// A one-case Hertz sweep file `one.toml` in `dir` (with `base.toml`).
fn one_case(dir: &Path) {
    base(dir);
    std::fs::write(
        dir.join("one.toml"),
        "scenario = \"base.toml\"\ncontact = [\"hertz\"]\n\
         [[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [20.0]\n",
    )
    .unwrap();
}

/// Two sweeps into one directory: the second is refused naming the lock file and the
/// holder's process id, whether the first holds it (here, deterministically) or was started
/// at the same instant; a lock file left by a process that ended is taken over, with a note.
#[test]
fn a_sweep_directory_is_locked_against_a_second_sweep() {
    use std::io::Write;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    one_case(dir);
    let held = dir.join("held");
    std::fs::create_dir(&held).unwrap();
    let lock_path = held.join(".railimpact.lock");
    let mut lock = std::fs::File::create(&lock_path).unwrap();
    lock.try_lock().unwrap();
    writeln!(lock, "{}", std::process::id()).unwrap();
    let out = railimpact(&["sweep", "one.toml", "--out", "held"], dir);
    assert_eq!(out.status.code(), Some(1));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("lock held/.railimpact.lock"), "{e}");
    assert!(
        e.contains(&format!("process {}", std::process::id())),
        "{e}"
    );
    assert!(!held.join("sweep.json").exists());
    // Released, the file holding the id of a process that has ended: taken over.
    let mut gone = Command::new("true").spawn().unwrap();
    gone.wait().unwrap();
    drop(lock);
    std::fs::write(&lock_path, format!("{}\n", gone.id())).unwrap();
    let out = ok(railimpact(&["sweep", "one.toml", "--out", "held"], dir));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(&format!(
            "took over the lock held/.railimpact.lock left by process {}",
            gone.id()
        )),
        "{text}"
    );
    assert!(held.join("sweep.csv").exists() && !lock_path.exists());
    // Started together into a new directory: exactly one runs (without the lock both
    // passed the empty-directory check and wrote it together).
    for round in 0..3 {
        let out = format!("race{round}");
        let spawn = || {
            Command::new(BIN)
                .args(["sweep", "one.toml", "--out", &out])
                .current_dir(dir)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (a, b) = (spawn(), spawn());
        let results = [a.wait_with_output().unwrap(), b.wait_with_output().unwrap()];
        let winners = results.iter().filter(|r| r.status.success()).count();
        assert_eq!(winners, 1, "round {round}");
        let loser = results.iter().find(|r| !r.status.success()).unwrap();
        let e = String::from_utf8_lossy(&loser.stderr);
        assert!(
            e.contains(".railimpact.lock") || e.contains("already holds a sweep"),
            "{e}"
        );
    }
}

/// `--resume` refuses a record edited by hand, naming it (and so does `merge`), and with
/// `--keep-cases` runs again every finished case whose run directory lost its summary.json
/// or was deleted, naming them; the other records stay byte for byte.
#[test]
fn resume_refuses_edited_records_and_restores_lost_case_directories() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    base(dir);
    std::fs::write(
        dir.join("three.toml"),
        "scenario = \"base.toml\"\ncontact = [\"hertz\"]\n\
         [[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [14.0, 17.0, 20.0]\n",
    )
    .unwrap();
    let sweep = |extra: &[&str]| {
        let mut args = vec![
            "sweep",
            "three.toml",
            "--out",
            "o",
            "--keep-cases",
            "--jobs",
            "1",
        ];
        args.extend_from_slice(extra);
        railimpact(&args, dir)
    };
    ok(sweep(&[]));
    let before = records(&dir.join("o"));
    let cases = dir.join("o/cases");
    std::fs::remove_file(cases.join("case-000001/summary.json")).unwrap();
    std::fs::remove_dir_all(cases.join("case-000002")).unwrap();
    let out = ok(sweep(&["--resume"]));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("restored 2 kept case(s)"), "{text}");
    for c in ["case-000001", "case-000002"] {
        assert!(
            text.contains(&format!("o/cases/{c}/summary.json")),
            "{text}"
        );
        assert!(cases.join(c).join("summary.json").is_file(), "{c}");
    }
    assert!(text.contains("2 run, 1 finished before"), "{text}");
    assert_eq!(
        records(&dir.join("o"))["case-000000.json"],
        before["case-000000.json"]
    );
    // An edited figure of case 0: refused by --resume and by merge, naming the record.
    let record = dir.join("o/results/case-000000.json");
    let text = std::fs::read_to_string(&record).unwrap();
    let (head, rows) = read_csv(&dir.join("o/sweep.csv"));
    let peak = &rows[0][head
        .iter()
        .position(|h| h == "peak_contact_force_n")
        .unwrap()];
    assert!(text.contains(&format!("\"{peak}\"")), "{text}");
    std::fs::write(&record, text.replace(&format!("\"{peak}\""), "\"99999.0\"")).unwrap();
    for out in [
        sweep(&["--resume"]),
        railimpact(&["sweep", "merge", "o", "--out", "m"], dir),
    ] {
        assert!(!out.status.success());
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(
            e.contains("o/results/case-000000.json was edited")
                && e.contains("delete the file to run case 0 again"),
            "{e}"
        );
    }
    // Deleted, the record's case runs again and gives the original rows.
    std::fs::remove_file(&record).unwrap();
    let out = ok(sweep(&["--resume"]));
    assert!(String::from_utf8_lossy(&out.stdout).contains("1 run, 2 finished before"));
    let (_, again) = read_csv(&dir.join("o/sweep.csv"));
    assert_eq!(&again[0][..5], &rows[0][..5]);
}

#[test]
fn a_shared_baseline_geometry_gives_the_baseline_a_single_run_prepares() {
    // The sweep builds the rolling-noise baseline's geometry (the smooth wheel) once and hands
    // it to every case (Prepared::with_baseline_geometry): the baseline prepared on it must
    // be the one a single run prepares (Prepared::baseline on its own geometry), input for
    // input, and another geometry (the flat's own) must be refused.
    use railimpact::simulation::{GeometryStage, Prepared, SimulationError, baseline_scenario};
    use std::sync::Arc;
    let s = common::default_scenario();
    assert!(s.noise.enabled && s.noise.baseline);
    let cache = common::modal_cache();
    let run = Prepared::new(s.clone(), &cache).unwrap();
    let alone = run.baseline().unwrap();
    let smooth = Arc::new(GeometryStage::new(&baseline_scenario(&s)).unwrap());
    let shared = Prepared::new(s.clone(), &cache)
        .unwrap()
        .with_baseline_geometry(smooth)
        .unwrap()
        .baseline()
        .unwrap();
    // Prepared::baseline reuses the run's realised rail roughness on the same layout: the
    // baseline's own preparation (its geometry built again, its rail roughness realised
    // again from the spectrum and seed) gives the same inputs.
    let own = run.sharing_stages(baseline_scenario(&s)).unwrap();
    assert!(alone.rail_roughness().is_some());
    for b in [&shared, &alone] {
        assert_eq!(b.hertz_input(), own.hertz_input());
        assert_eq!(b.layout(), own.layout());
        assert_eq!(b.rail_roughness(), own.rail_roughness());
        assert_eq!(b.hertz_rail_roughness(), own.hertz_rail_roughness());
        assert_eq!(b.geometry(), own.geometry());
    }
    // The baseline's input is the smooth wheel's, not the flat's.
    assert_ne!(shared.hertz_input(), run.hertz_input());
    let flat = Arc::new(GeometryStage::new(&s).unwrap());
    let refused = Prepared::new(s, &cache)
        .unwrap()
        .with_baseline_geometry(flat)
        .err()
        .unwrap();
    assert!(
        matches!(refused, SimulationError::GeometryMismatch { .. }),
        "{refused}"
    );
}
