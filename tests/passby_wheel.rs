//! The wheel and the far side in the pass-by of `railimpact run` (docs/passby.md, "The wheel
//! and the far side"): passby.csv columns and summary.json keys with the flexible and the
//! rigid wheel, the energy balance of wheel + track in the written figures, and the
//! `noise.far_side` key.

mod common;

use railimpact::Scenario;
use railimpact::app::run_cmd::{ContactChoice, run};
use std::path::{Path, PathBuf};

fn run_hertz(dir: &Path, extra: &str) -> PathBuf {
    let out = dir.join("out");
    let scenario = Some(common::scenario_file(dir, "s.toml", extra));
    run(&common::run_command(scenario, &out, ContactChoice::Hertz)).unwrap();
    out
}

fn summary_passby(out: &Path) -> serde_json::Value {
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    summary["models"]["hertz"]["noise"]["passby"].clone()
}

fn header(out: &Path) -> String {
    let csv = std::fs::read_to_string(out.join("passby.csv")).unwrap();
    csv.lines().next().unwrap().to_string()
}

fn keys(v: &serde_json::Value) -> Vec<String> {
    let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
    k.sort_unstable();
    k
}

/// The track's keys, as before the wheel source existed.
const TRACK_KEYS: [&str; 8] = [
    "baseline_lafmax_db",
    "baseline_sel_db",
    "delta_lafmax_db",
    "delta_sel_db",
    "laeq_db",
    "lafmax_db",
    "sel_db",
    "settings",
];

#[test]
fn the_rigid_wheel_keeps_the_track_columns_and_keys() {
    // No wheel source: passby.csv and summary.json `passby` hold what they held before.
    let dir = tempfile::tempdir().unwrap();
    let out = run_hertz(
        dir.path(),
        "[noise]\nfar_side = \"none\"\n[wheel]\nmodel = \"rigid\"\n",
    );
    assert_eq!(
        header(&out),
        "time_s,wheel_position_m,hertz_lpaf_db,baseline_hertz_lpaf_db"
    );
    let p = summary_passby(&out);
    assert_eq!(keys(&p), TRACK_KEYS);
    assert_eq!(p["settings"]["far_side"], "none");
    assert!(
        p["settings"]["wheel_emission"]
            .as_str()
            .unwrap()
            .contains("not included")
    );
}

#[test]
fn the_flexible_wheel_adds_wheel_and_total_whose_exposures_add_up() {
    // The default scenario (flexible wheel, far side "same"): the columns and keys of the
    // wheel and the total; the written exposures add: 10^(SEL_total/10) = 10^(SEL_track/10)
    // + 10^(SEL_wheel/10) (to the 1e-9 of the JSON's shortest round-trip floats), the
    // increases are the differences, and the total's L_AFmax lies between the larger part's
    // and the sum of both maxima.
    let dir = tempfile::tempdir().unwrap();
    let out = run_hertz(dir.path(), "");
    assert_eq!(
        header(&out),
        "time_s,wheel_position_m,hertz_lpaf_db,hertz_wheel_lpaf_db,hertz_total_lpaf_db,\
         baseline_hertz_lpaf_db,baseline_hertz_wheel_lpaf_db,baseline_hertz_total_lpaf_db"
    );
    let p = summary_passby(&out);
    let mut expected: Vec<String> = TRACK_KEYS.iter().map(|k| k.to_string()).collect();
    for source in ["wheel", "total"] {
        for k in ["lafmax_db", "sel_db", "laeq_db"] {
            expected.push(format!("{source}_{k}"));
        }
        for k in ["lafmax_db", "sel_db"] {
            expected.push(format!("baseline_{source}_{k}"));
            expected.push(format!("delta_{source}_{k}"));
        }
    }
    expected.sort_unstable();
    assert_eq!(keys(&p), expected);
    assert_eq!(p["settings"]["far_side"], "same");
    assert_eq!(p["settings"]["far_rail_distance_m"], 8.25);
    let f = |k: &str| p[k].as_f64().unwrap();
    let e = |db: f64| 10f64.powf(db / 10.0);
    for prefix in ["", "baseline_"] {
        let (track, wheel, total) = (
            f(&format!("{prefix}sel_db")),
            f(&format!("{prefix}wheel_sel_db")),
            f(&format!("{prefix}total_sel_db")),
        );
        assert!(((e(track) + e(wheel)) / e(total) - 1.0).abs() < 1e-9);
        let (tm, wm, sm) = (
            f(&format!("{prefix}lafmax_db")),
            f(&format!("{prefix}wheel_lafmax_db")),
            f(&format!("{prefix}total_lafmax_db")),
        );
        assert!(sm >= tm.max(wm) - 1e-9 && e(sm) <= e(tm) + e(wm) + 1e-9);
    }
    assert!(
        (f("delta_total_sel_db") - (f("total_sel_db") - f("baseline_total_sel_db"))).abs() < 1e-9
    );
    assert!(
        (f("delta_wheel_lafmax_db") - (f("wheel_lafmax_db") - f("baseline_wheel_lafmax_db"))).abs()
            < 1e-9
    );
}

#[test]
fn far_side_values_are_parsed_and_checked() {
    let parse = |text: &str| Scenario::from_toml_str(text, "s.toml");
    assert_eq!(
        Scenario::default().noise.far_side,
        railimpact::scenario::FarSide::Same
    );
    for (v, expected) in [
        ("none", railimpact::scenario::FarSide::None),
        ("baseline", railimpact::scenario::FarSide::Baseline),
        ("same", railimpact::scenario::FarSide::Same),
    ] {
        let s = parse(&format!("[noise]\nfar_side = \"{v}\"\n")).unwrap();
        assert_eq!(s.noise.far_side, expected);
    }
    // An unknown value names the file, the key and the allowed values.
    let e = parse("[noise]\nfar_side = \"both\"\n")
        .unwrap_err()
        .to_string();
    for part in ["s.toml", "far_side", "both", "none", "baseline", "same"] {
        assert!(e.contains(part), "{part} missing in: {e}");
    }
    // "baseline" without the baseline run is refused, naming both keys.
    let e = parse("[noise]\nfar_side = \"baseline\"\nbaseline = false\n")
        .unwrap_err()
        .to_string();
    for part in ["noise.far_side", "noise.baseline"] {
        assert!(e.contains(part), "{part} missing in: {e}");
    }
}
