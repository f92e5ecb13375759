//! `railimpact run` end to end on a short stretch: the files, their headers and the summary
//! keys other tools read, and refusal of bad options without partial output.

mod common;

use railimpact::app::run_cmd::{ContactChoice, RunCommand, run};
use std::path::Path;

/// A short run: 0.72 m around the default flat's impact (the window starts 0.36 m before it,
/// so the pre-impact mean exists), modal cache in the test scratch dir.
fn scenario_file(dir: &Path) -> std::path::PathBuf {
    common::scenario_file(
        dir,
        "short.toml",
        "[simulation]\nrevolutions = 0.25\nrun_in_m = 0.05\n[signal]\nband_min_hz = 200.0\n",
    )
}

fn header(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string()
}

/// The column `name` of a CSV file written by the run.
fn column(path: &Path, name: &str) -> Vec<f64> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let i = r.headers().unwrap().iter().position(|h| h == name).unwrap();
    r.records()
        .map(|rec| rec.unwrap()[i].parse().unwrap())
        .collect()
}

#[test]
fn run_writes_the_documented_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let opts = RunCommand {
        scenario: Some(scenario_file(dir.path())),
        out_dir: out.clone(),
        contact: ContactChoice::Both,
        no_cache: false,
        measured: None,
        force_ref_n: None,
    };
    let report = run(&opts).unwrap();
    assert!(report.contains("peak contact force"), "{report}");
    let force = header(&out.join("contact_force.csv"));
    assert!(
        force.starts_with("time_s,wheel_position_m,hertz_force_n,nonhertz_force_n,"),
        "{force}"
    );
    assert_eq!(
        header(&out.join("rail_acceleration.csv")),
        "time_s,hertz_m_s2,nonhertz_m_s2"
    );
    assert_eq!(
        header(&out.join("spectra.csv")),
        "band_centre_hz,force_hertz_db,force_nonhertz_db,accel_hertz_db,accel_nonhertz_db"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for model in ["hertz", "nonhertz"] {
        let m = &summary["models"][model];
        for key in [
            "peak_contact_force_n",
            "min_contact_force_n",
            "contact_loss_duration_s",
            "peak_rail_acceleration_m_s2",
            "mean_force_before_impact_n",
        ] {
            assert!(m[key].is_number(), "models.{model}.{key} missing: {m}");
        }
        // The flat's impact is in the window: the peak is well above the static load.
        assert!(m["peak_contact_force_n"].as_f64().unwrap() > 66e3);
        // The summary's figures are those of the histories written next to it: force to the
        // CSV's 1 mN, acceleration to its 7 significant digits, the loss of contact as the
        // rows at zero force times the time step.
        let force = column(&out.join("contact_force.csv"), &format!("{model}_force_n"));
        let accel = column(&out.join("rail_acceleration.csv"), &format!("{model}_m_s2"));
        let time = column(&out.join("contact_force.csv"), "time_s");
        let num = |key: &str| m[key].as_f64().unwrap();
        let max = force.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = force.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            (num("peak_contact_force_n") - max).abs() <= 5e-4 + 1e-9,
            "{model}"
        );
        assert!(
            (num("min_contact_force_n") - min).abs() <= 5e-4 + 1e-9,
            "{model}"
        );
        let a_max = accel.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let a_peak = num("peak_rail_acceleration_m_s2");
        assert!(
            (a_peak - a_max).abs() <= 5e-7 * a_max,
            "{model}: {a_peak} vs {a_max}"
        );
        let lost = force.iter().filter(|&&f| f <= 0.0).count() as f64;
        let h = (time[time.len() - 1] - time[0]) / (time.len() - 1) as f64;
        assert!(
            lost > 0.0,
            "{model}: the flat's impact has a loss of contact"
        );
        let loss = num("contact_loss_duration_s");
        assert!(
            (loss - lost * h).abs() < 1e-9,
            "{model}: {loss} vs {lost} x {h}"
        );
    }
    for key in ["modal_basis_s", "hertz_s", "nonhertz_s", "total_s"] {
        assert!(summary["timing"][key].is_number(), "timing.{key} missing");
    }
    // The resolved scenario parses back.
    let text = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    railimpact::Scenario::from_toml_str(&text, "scenario.toml").unwrap();
    for plot in [
        "force_time",
        "force_spectrum",
        "acceleration_spectrum",
        "acceleration_time",
    ] {
        assert!(out.join(format!("{plot}.png")).exists(), "{plot}.png");
    }
    // No temporary files left behind.
    let stray: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
}

#[test]
fn bad_options_fail_before_any_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let bad_measured = dir.path().join("measured.csv");
    std::fs::write(&bad_measured, "band_centre_hz,level_db\n1000,abc\n").unwrap();
    let opts = RunCommand {
        scenario: Some(scenario_file(dir.path())),
        out_dir: out.clone(),
        contact: ContactChoice::Hertz,
        no_cache: false,
        measured: Some(bad_measured),
        force_ref_n: None,
    };
    let err = format!("{:#}", run(&opts).unwrap_err());
    assert!(
        err.contains("measured.csv") && err.contains("line 2"),
        "{err}"
    );
    let opts = RunCommand {
        measured: None,
        force_ref_n: Some(-1.0),
        ..opts
    };
    let err = format!("{:#}", run(&opts).unwrap_err());
    assert!(err.contains("--force-ref"), "{err}");
    assert!(!out.exists() || std::fs::read_dir(&out).unwrap().next().is_none());
}
