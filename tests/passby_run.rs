//! The pass-by of a run (`railimpact::run` -> `Results::passby`, `railimpact run`'s
//! passby.csv, plots and summary keys): against the closed form of a passing point source, and
//! its convergence in the pass-by step, the distance range and the simulation time step.

mod common;

use railimpact::app::run_cmd::{ContactChoice, run as run_cmd};
use railimpact::passby::{FarSide, PassByParams, PassByResults};
use railimpact::run::{Results, passby_params};
use railimpact::simulation::ContactModel;
use railimpact::{RunOptions, Scenario, run};
use std::f64::consts::PI;

fn hertz() -> RunOptions {
    RunOptions::new()
        .with_models([ContactModel::Hertz])
        .with_modal_cache(common::modal_cache())
}

fn passby(r: &Results, params: &PassByParams) -> PassByResults {
    r.pass_by(params).unwrap().unwrap()
}

#[test]
fn one_point_source_in_place_of_the_field_gives_the_closed_form() {
    // The default Hertz run with its field replaced by one point source at the impact
    // position carrying the rail's band powers (no sleeper power): over a reflecting ground,
    // SEL = L_WA - 10 lg(2 D V) + 10 lg(rho0 c0 W0 / p0^2), D = sqrt(6.75^2 + 1.2^2) m
    // (Thompson 2008, ch. 1; docs/passby.md). The automatic range ends where the level is
    // 30 dB down, missing 10 lg((2/pi) atan(31.6)) = -0.087 dB of a point source's exposure:
    // the result must lie within [-0.1, +0.01] dB of the closed form. With a constant force
    // (no envelope) L_AFmax lies at most 0.5 dB below the steady level at distance D,
    // L_WA - 10 lg(2 pi D^2) + air term (the F lag on a 0.4 s wide peak), and not above it
    // by more than the Doppler gain 10 lg(1/(1 - M)) (0.2 dB at M = 0.049).
    let s = common::default_scenario();
    let mut r = run(&s, &hertz()).unwrap();
    let noise = r.models[0].noise.as_mut().unwrap();
    let f = &mut noise.field;
    let i0 = f
        .position_m
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .unwrap()
        .0;
    for band in f.rail_mean_square_m2_s2.iter_mut() {
        band.iter_mut().enumerate().for_each(|(i, v)| {
            *v = if i == i0 { 1.0 } else { 0.0 };
        });
    }
    noise.sleeper_power_w.iter_mut().for_each(|w| *w = 0.0);
    let lwa = 10.0
        * (noise
            .bands
            .iter()
            .zip(&noise.rail_power_w)
            .map(|(b, w)| w * 10f64.powf(common::a_weight_db(b.centre_hz()) / 10.0))
            .sum::<f64>()
            / 1e-12)
            .log10();
    // The near rail alone: the closed form is of one source.
    let params = PassByParams {
        far_side: FarSide::None,
        ..passby_params(&s)
    };
    let d = (6.75f64 * 6.75 + 1.2 * 1.2).sqrt();
    let v = s.vehicle.speed_m_s;
    let air = 10.0 * (1.21 * 343.0 * 1e-12 / 4e-10f64).log10();
    let p = passby(&r, &params);
    let sel = p.model_levels()[0].sel_db;
    let expected = lwa - 10.0 * (2.0 * d * v).log10() + air;
    println!("point source: SEL {sel:.4} dB, closed form {expected:.4} dB");
    assert!(
        sel - expected < 0.01 && sel - expected > -0.1,
        "SEL {sel} vs closed form {expected}"
    );
    // Constant force: constant emission.
    let force = &r.models[0].history.contact_force_n;
    let mean = force.iter().sum::<f64>() / force.len() as f64;
    r.models[0]
        .history
        .contact_force_n
        .iter_mut()
        .for_each(|f| *f = mean);
    let steady = passby(&r, &params);
    let l = &steady.model_levels()[0];
    let lp_max = lwa - 10.0 * (2.0 * PI * d * d).log10() + air;
    let doppler = -10.0 * (1.0 - v / 343.0).log10();
    println!(
        "constant force: L_AFmax {:.4} dB, steady L_p(D) {lp_max:.4} dB",
        l.lafmax_db
    );
    assert!(
        l.lafmax_db < lp_max + doppler && l.lafmax_db > lp_max - 0.5,
        "L_AFmax {} vs steady level {lp_max}",
        l.lafmax_db
    );
    assert!((l.sel_db - sel).abs() < 0.01, "envelope changed SEL");
}

#[test]
fn the_default_pass_by_runs_far_to_far_and_converges_in_step_and_range() {
    // Both models of the default run: L_pAF at both ends of the automatic range at least
    // 20 dB below L_AFmax; doubling the distance range moves SEL by < 0.1 dB (measured
    // +0.040 dB in all four cases: the 30 dB range leaves < 0.1 dB for a point source) and
    // L_AFmax by < 0.01 dB (measured < 0.0001 dB); halving the pass-by step (4 ms -> 2 ms)
    // moves SEL by < 0.002 dB (measured 0.0002 dB) and L_AFmax by < 0.1 dB (measured
    // 0.035 dB: the step smears each impact's rise of the F reading over one step).
    let s = common::default_scenario();
    let r = run(
        &s,
        &RunOptions::new().with_modal_cache(common::modal_cache()),
    )
    .unwrap();
    let params = passby_params(&s);
    let p = r.passby.as_ref().unwrap();
    // Two models and their two baselines.
    assert_eq!(p.passby.levels.len(), 4);
    let doubled = passby(
        &r,
        &PassByParams {
            range_factor: 2.0,
            ..params
        },
    );
    let fine = passby(
        &r,
        &PassByParams {
            max_step_s: params.max_step_s / 2.0,
            ..params
        },
    );
    for (i, l) in p.passby.levels.iter().enumerate() {
        let n = l.lpaf_db.len();
        assert!(l.lpaf_db[0] < l.lafmax_db - 20.0 && l.lpaf_db[n - 1] < l.lafmax_db - 20.0);
        let (d, f) = (&doubled.passby.levels[i], &fine.passby.levels[i]);
        println!(
            "case {i}: L_AFmax {:.3} SEL {:.3}; range x2: {:+.4} / {:+.4}; step / 2: {:+.4} / {:+.4} dB",
            l.lafmax_db,
            l.sel_db,
            d.lafmax_db - l.lafmax_db,
            d.sel_db - l.sel_db,
            f.lafmax_db - l.lafmax_db,
            f.sel_db - l.sel_db
        );
        assert!((d.sel_db - l.sel_db).abs() < 0.1);
        assert!((d.lafmax_db - l.lafmax_db).abs() < 0.01);
        assert!((f.sel_db - l.sel_db).abs() < 0.002);
        assert!((f.lafmax_db - l.lafmax_db).abs() < 0.1);
    }
}

/// The flat's L_AE of the default scenario with `models` at `time_step_s`.
fn sel_at_step(models: Vec<ContactModel>, time_step_s: f64) -> Vec<f64> {
    let mut s = common::default_scenario();
    s.simulation.time_step_s = time_step_s;
    let options = RunOptions::new()
        .with_models(models)
        .with_modal_cache(common::modal_cache());
    let r = run(&s, &options).unwrap();
    r.passby
        .unwrap()
        .model_levels()
        .iter()
        .map(|l| l.sel_db)
        .collect()
}

#[test]
fn the_hertz_pass_by_converges_in_the_time_step() {
    // Default scenario, Hertz model, dt = 20 us and 10 us: L_AE within 0.02 dB (measured
    // 90.918 vs 90.914 dB, 0.0036 dB).
    let a = sel_at_step(vec![ContactModel::Hertz], 2e-5);
    let b = sel_at_step(vec![ContactModel::Hertz], 1e-5);
    println!("Hertz L_AE: dt 20 us {:.3} dB, 10 us {:.3} dB", a[0], b[0]);
    assert!((a[0] - b[0]).abs() < 0.02);
}

#[test]
fn the_default_pass_by_converges_in_the_time_step() {
    // Measured: 90.9186 / 90.9150 dB (Hertz), 92.7835 / 92.7779 dB (non-Hertz, 0.0056 dB).
    let a = sel_at_step(vec![ContactModel::Hertz, ContactModel::NonHertz], 2e-5);
    let b = sel_at_step(vec![ContactModel::Hertz, ContactModel::NonHertz], 1e-5);
    println!("L_AE (Hertz, non-Hertz): dt 20 us {a:?}, 10 us {b:?}");
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 0.02);
    }
}

#[test]
fn run_writes_passby_csv_plots_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let path = common::scenario_file(
        dir.path(),
        "s.toml",
        "[noise]\ntrain_length_m = 52.0\n[noise.receiver]\ndistance_m = 10.0\nground = \"free\"\n",
    );
    let out = dir.path().join("out");
    let text = run_cmd(&common::run_command(Some(path), &out, ContactChoice::Hertz)).unwrap();
    assert!(text.contains("pass-by L_AFmax (dB re 20 uPa)"), "{text}");
    let csv = std::fs::read_to_string(out.join("passby.csv")).unwrap();
    let mut lines = csv.lines();
    // The track, then the flexible wheel's and wheel + track (tests/passby_wheel.rs).
    assert_eq!(
        lines.next().unwrap(),
        "time_s,wheel_position_m,hertz_lpaf_db,hertz_wheel_lpaf_db,hertz_total_lpaf_db,\
         baseline_hertz_lpaf_db,baseline_hertz_wheel_lpaf_db,baseline_hertz_total_lpaf_db"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let pb = &summary["models"]["hertz"]["noise"]["passby"];
    let lafmax = pb["lafmax_db"].as_f64().unwrap();
    let csv_max = rows.iter().map(|r| r[2]).fold(f64::NEG_INFINITY, f64::max);
    assert!((csv_max - lafmax).abs() <= 0.005 + 1e-9);
    // wheel_position_m = V t; the keys reach the settings.
    let v = Scenario::default().vehicle.speed_m_s;
    assert!(rows.iter().all(|r| (r[1] - v * r[0]).abs() < 1e-3));
    assert_eq!(pb["settings"]["rail_distance_m"].as_f64(), Some(9.25));
    assert_eq!(pb["settings"]["ground"].as_str(), Some("free"));
    let sel = pb["sel_db"].as_f64().unwrap();
    let base_sel = pb["baseline_sel_db"].as_f64().unwrap();
    let base_max = pb["baseline_lafmax_db"].as_f64().unwrap();
    assert!((pb["delta_sel_db"].as_f64().unwrap() - (sel - base_sel)).abs() < 1e-9);
    assert!((pb["delta_lafmax_db"].as_f64().unwrap() - (lafmax - base_max)).abs() < 1e-9);
    let csv_base = rows.iter().map(|r| r[5]).fold(f64::NEG_INFINITY, f64::max);
    assert!((csv_base - base_max).abs() <= 0.005 + 1e-9);
    // The flat is louder than rolling noise on the ISO 3095 limit roughness.
    assert!(lafmax > base_max && sel > base_sel);
    for f in ["passby.png", "passby.svg"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
}

#[test]
fn receiver_keys_are_range_checked_with_their_names() {
    for (text, key) in [
        (
            "[noise.receiver]\ndistance_m = 0.0\n",
            "noise.receiver.distance_m",
        ),
        (
            "[noise.receiver]\nheight_m = -1.0\n",
            "noise.receiver.height_m",
        ),
        (
            "[noise.receiver]\nrail_offset_m = 9.0\n",
            "noise.receiver.rail_offset_m",
        ),
        (
            "[noise.receiver]\ndistance_m = 0.8\n",
            "noise.receiver.distance_m",
        ),
        ("[noise]\ntrain_length_m = 0.0\n", "noise.train_length_m"),
    ] {
        let e = Scenario::from_toml_str(text, "t").unwrap_err().to_string();
        assert!(e.contains(key), "{text}: {e}");
    }
    let e = Scenario::from_toml_str("[noise.receiver]\nground = \"grass\"\n", "t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("grass") || e.contains("ground"), "{e}");
    let s = Scenario::from_toml_str("[noise.receiver]\nground = \"free\"\n", "t").unwrap();
    assert_eq!(
        Scenario::from_toml_str(&s.to_toml_string(), "t").unwrap(),
        s
    );
}
