//! Whole output sets or nothing (docs/outputs.md, "Whole output sets or nothing"): the `railimpact` binary interrupted
//! by SIGINT at many points, or failing late, leaves the previous complete set or nothing,
//! never a mixture, a temporary or a staging directory.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::BIN;

/// The files of a Hertz-only run (names as in docs/outputs.md, "railimpact run").
const RUN_FILES: [&str; 24] = [
    "acceleration_spectrum.png",
    "acceleration_spectrum.svg",
    "acceleration_time.png",
    "acceleration_time.svg",
    "contact_force.csv",
    "equivalent_roughness.csv",
    "equivalent_roughness.png",
    "equivalent_roughness.svg",
    "force_spectrum.png",
    "force_spectrum.svg",
    "force_time.png",
    "force_time.svg",
    "passby.csv",
    "passby.png",
    "passby.svg",
    "rail_acceleration.csv",
    "roughness.csv",
    "scenario.toml",
    "sound_power.csv",
    "sound_power.png",
    "sound_power.svg",
    "spectra.csv",
    "summary.json",
    "vibration_field.png",
];

/// A short Hertz run (0.1 revolution) with the modal cache in the test scratch directory.
fn scenario_file(dir: &Path) -> PathBuf {
    common::scenario_file(
        dir,
        "short.toml",
        "[simulation]\nrevolutions = 0.1\nrun_in_m = 0.05\n[signal]\nband_min_hz = 500.0\n",
    )
}

fn run_command(scenario: &Path, out: &Path) -> Command {
    let mut c = Command::new(BIN);
    c.arg("run")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .args(["--contact", "hertz"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

/// Every entry of `dir` (hidden ones included) with its bytes.
fn listing(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    match std::fs::read_dir(dir) {
        Err(_) => BTreeMap::new(),
        Ok(entries) => entries
            .map(|e| {
                let e = e.unwrap();
                let name = e.file_name().to_string_lossy().into_owned();
                let bytes = std::fs::read(e.path()).unwrap_or_default();
                (name, bytes)
            })
            .collect(),
    }
}

/// The deterministic part of a set: everything but summary.json (which holds timings).
fn deterministic(set: &BTreeMap<String, Vec<u8>>) -> BTreeMap<String, Vec<u8>> {
    set.iter()
        .filter(|(k, _)| k.as_str() != "summary.json")
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect()
}

/// `found` is nothing, or a complete set equal to `reference` (summary.json: valid JSON
/// with the run's keys).
fn assert_whole_or_nothing(
    found: &BTreeMap<String, Vec<u8>>,
    reference: &BTreeMap<String, Vec<u8>>,
    what: &str,
) {
    if found.is_empty() {
        return;
    }
    let names: Vec<&str> = found.keys().map(String::as_str).collect();
    assert_eq!(names, RUN_FILES, "{what}: not a complete set");
    assert_eq!(
        deterministic(found),
        deterministic(reference),
        "{what}: mixed set"
    );
    let summary: serde_json::Value = serde_json::from_slice(&found["summary.json"])
        .unwrap_or_else(|e| panic!("{what}: summary.json: {e}"));
    assert!(
        summary["models"]["hertz"]["peak_contact_force_n"].is_number(),
        "{what}"
    );
}

#[test]
fn interrupted_runs_leave_a_complete_earlier_set_or_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_file(dir.path());
    // The reference set (this also fills the modal cache).
    let reference_dir = dir.path().join("reference");
    let t = Instant::now();
    let status = run_command(&scenario, &reference_dir).status().unwrap();
    assert!(status.success());
    let reference = listing(&reference_dir);
    assert_eq!(
        reference.keys().map(String::as_str).collect::<Vec<_>>(),
        RUN_FILES
    );
    // A warm run takes a few tenths of a second; interrupt at 40 points across it (and a
    // little beyond), half of them over an earlier complete set, half into a fresh directory.
    let t_run = Instant::now();
    assert!(
        run_command(&scenario, &reference_dir)
            .status()
            .unwrap()
            .success()
    );
    let warm = t_run.elapsed().max(Duration::from_millis(50));
    eprintln!("cold {:?}, warm {warm:?}", t.elapsed());
    let out = dir.path().join("out");
    let (mut interrupted, mut completed) = (0, 0);
    for i in 0..40u32 {
        if i % 2 == 0 {
            let _ = std::fs::remove_dir_all(&out);
        }
        let before = listing(&out);
        let mut child = run_command(&scenario, &out).spawn().unwrap();
        std::thread::sleep(warm.mul_f64(1.2 * f64::from(i) / 40.0));
        // SIGINT as a terminal's Ctrl-C sends it.
        let _ = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status();
        let status = child.wait().unwrap();
        // Killed by the signal itself only before main() installed the handler, when
        // nothing had been created yet; otherwise 0 (finished first) or 130.
        let code = status.code().or_else(|| {
            use std::os::unix::process::ExitStatusExt;
            (status.signal() == Some(2)).then_some(130)
        });
        assert!(
            code == Some(0) || code == Some(130),
            "point {i}: exit {status:?}"
        );
        if code == Some(130) {
            interrupted += 1;
        } else {
            completed += 1;
        }
        let after = listing(&out);
        let what = format!("point {i} (exit {code:?})");
        assert_whole_or_nothing(&after, &reference, &what);
        if code == Some(130) && !before.is_empty() {
            // Interrupted over an earlier set: that set is still whole (possibly replaced by
            // the new one if the signal came during the commit, which waits for it).
            assert!(!after.is_empty(), "{what}: the earlier set was lost");
        }
        // Nothing next to the output directory either.
        let siblings: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| !["reference", "out", "short.toml"].contains(&n.as_str()))
            .collect();
        assert!(siblings.is_empty(), "{what}: left {siblings:?}");
    }
    eprintln!("{interrupted} interrupted, {completed} completed");
    assert!(
        interrupted >= 10,
        "the signal mostly came too late: {interrupted}"
    );
}

#[test]
fn sigterm_exits_143_and_cleans_up() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_file(dir.path());
    let out = dir.path().join("out");
    // A cold modal basis (no cache) keeps the run busy long enough to be terminated.
    let child = run_command(&scenario, &out)
        .arg("--no-cache")
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    let output = child.wait_with_output().unwrap();
    assert_eq!(output.status.code(), Some(143));
    // Not even the output directory it created remains.
    assert!(!out.exists(), "{:?}", listing(&out).keys());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("SIGTERM"), "{stderr}");
}

#[test]
fn a_late_failure_leaves_the_earlier_set() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_file(dir.path());
    let out = dir.path().join("out");
    assert!(run_command(&scenario, &out).status().unwrap().success());
    let before = listing(&out);
    // A measured spectrum whose only band lies outside the analysed range: refused (before
    // the simulation), and the earlier set stays as it was.
    let measured = dir.path().join("meas.csv");
    std::fs::write(&measured, "band_centre_hz,level_db\n10000,120\n").unwrap();
    let output = run_command(&scenario, &out)
        .arg("--measured")
        .arg(&measured)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("meas.csv") && stderr.contains("signal.band_max_hz"),
        "{stderr}"
    );
    assert_eq!(listing(&out), before);
    // A band above the Nyquist frequency of the time step: refused at load, nothing written.
    let nyquist = dir.path().join("nyquist.toml");
    std::fs::write(&nyquist, "[simulation]\ntime_step_s = 1e-4\n").unwrap();
    let fresh = dir.path().join("fresh");
    let output = run_command(&nyquist, &fresh).output().unwrap();
    assert_eq!(output.status.code(), Some(1));
    assert!(!fresh.exists());
    // An output directory that cannot be written is refused before the simulation.
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, "not a directory").unwrap();
    let t = Instant::now();
    let output = run_command(&scenario, &blocker.join("out"))
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(1));
    assert!(t.elapsed() < Duration::from_secs(5));
}
