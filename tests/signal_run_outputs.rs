//! The signal stage of `railimpact run` as the run calls it: files, summary parts, options.

use railimpact::app::run_signal::{analyse_and_write, load_measured, with_force_reference};
use railimpact::scenario::SignalConfig;
use railimpact::signal::{AnalysisWindow, ModelHistory};
use std::f64::consts::PI;

#[test]
fn one_call_writes_spectra_plots_and_returns_the_summary_parts() {
    let dt = 1e-5;
    let t: Vec<f64> = (0..25_000).map(|i| i as f64 * dt).collect();
    let x: Vec<f64> = t.iter().map(|t| 16.8 * t).collect();
    let pulse = |t: f64, f: f64| {
        let s = t - 0.12;
        if s < 0.0 {
            0.0
        } else {
            (-s / 0.005).exp() * (2.0 * PI * f * s).sin()
        }
    };
    let fh: Vec<f64> = t.iter().map(|&t| 33e3 + 5e4 * pulse(t, 950.0)).collect();
    let fn_: Vec<f64> = t.iter().map(|&t| 33e3 + 4e4 * pulse(t, 1050.0)).collect();
    let ah: Vec<f64> = t.iter().map(|&t| 500.0 * pulse(t, 950.0)).collect();
    let an: Vec<f64> = t.iter().map(|&t| 400.0 * pulse(t, 1050.0)).collect();
    let histories = [
        ModelHistory {
            model: "hertz",
            time_s: &t,
            wheel_position_m: &x,
            contact_force_n: &fh,
            rail_acceleration_m_s2: &ah,
        },
        ModelHistory {
            model: "nonhertz",
            time_s: &t,
            wheel_position_m: &x,
            contact_force_n: &fn_,
            rail_acceleration_m_s2: &an,
        },
    ];
    // One revolution of a 0.46 m wheel at 60.5 km/h: 0.172 s.
    let window = AnalysisWindow::wheel_revolutions(0.05, 1.0, 0.46, 60.5 / 3.6).unwrap();
    assert!((window.duration_s() - 0.17197).abs() < 1e-4);

    let dir = tempfile::tempdir().unwrap();
    let measured_path = dir.path().join("measured.csv");
    std::fs::write(
        &measured_path,
        "band_centre_hz,level_db\n500,130\n1000,150\n2000,135\n",
    )
    .unwrap();
    let measured = load_measured(&measured_path).unwrap();
    let out = dir.path().join("run");
    let config = with_force_reference(&SignalConfig::default(), Some(1e-6)).unwrap();
    let res = analyse_and_write(&out, &histories, window, &config, Some(&measured), 33e3).unwrap();

    assert_eq!(res.files.len(), 9);
    for f in &res.files {
        assert!(std::fs::metadata(f).unwrap().len() > 0, "{}", f.display());
    }
    let csv = std::fs::read_to_string(out.join("spectra.csv")).unwrap();
    assert_eq!(csv.lines().count(), 25);
    assert!(csv.starts_with(
        "band_centre_hz,force_hertz_db,force_nonhertz_db,accel_hertz_db,accel_nonhertz_db,accel_measured_db,accel_difference_hertz_db,accel_difference_nonhertz_db\n"
    ));
    // Force levels re 1e-6 N are 120 dB above those re 1 N.
    let re_1n = analyse_and_write(
        &dir.path().join("run1"),
        &histories,
        window,
        &SignalConfig::default(),
        None,
        33e3,
    )
    .unwrap();
    let d = res.models["hertz"].overall_force_db - re_1n.models["hertz"].overall_force_db;
    assert!((d - 120.0).abs() < 1e-9, "{d}");
    assert!(re_1n.comparison.is_none());

    // The summary parts serialise where the run puts them.
    let c = res.comparison.as_ref().unwrap();
    assert_eq!(c.models["nonhertz"].bands.len(), 3);
    let summary = serde_json::json!({
        "signal": res.analysis,
        "models": res.models,
        "measured_comparison": c,
    });
    assert_eq!(summary["signal"]["force_reference_n"], 1e-6);
    assert!(
        summary["models"]["hertz"]["overall_acceleration_db"]
            .as_f64()
            .unwrap()
            > 100.0
    );
    assert!(summary["measured_comparison"]["models"]["hertz"]["max_abs_difference_db"].is_f64());
}

#[test]
fn options_and_files_are_checked() {
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = with_force_reference(&SignalConfig::default(), Some(bad)).unwrap_err();
        assert!(err.to_string().contains("--force-ref"));
    }
    assert_eq!(
        with_force_reference(&SignalConfig::default(), None).unwrap(),
        SignalConfig::default()
    );
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.csv");
    assert!(format!("{:#}", load_measured(&missing).unwrap_err()).contains("nope.csv"));
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "band_centre_hz,level_db\n1000,x\n").unwrap();
    let err = load_measured(&bad).unwrap_err().to_string();
    assert!(
        err.contains("bad.csv: line 2, column 2 (level_db)"),
        "{err}"
    );
}
