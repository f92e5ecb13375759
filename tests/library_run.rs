//! The file-free library entry point `railimpact::run`: what it returns agrees with the parts it
//! is made of and with what the command line writes, and a shared track stage gives the same
//! answers as a fresh preparation, as does a shared noise stage.

mod common;

use railimpact::noise::NoiseStage;
use railimpact::run::{noise_spec, noise_stage_key};
use railimpact::scenario::{FlatConfig, FlatShape};
use railimpact::simulation::{ContactModel, Prepared, SimulationError, TrackStage};
use railimpact::track::CacheStatus;
use railimpact::{ModalCache, RunError, RunOptions, Scenario, run};
use std::sync::Arc;

/// 0.25 revolution around the default flat's impact, bands from 200 Hz (the window is short).
fn short() -> Scenario {
    let mut s = Scenario::default();
    s.simulation.revolutions = 0.25;
    s.simulation.run_in_m = 0.05;
    s.signal.band_min_hz = 200.0;
    s
}

#[test]
fn run_returns_histories_metrics_and_spectra_of_each_model() {
    let s = short();
    let r = run(
        &s,
        &RunOptions::new().with_modal_cache(common::modal_cache()),
    )
    .unwrap();
    assert_eq!(r.models.len(), 2);
    assert_eq!(r.models[0].model, ContactModel::Hertz);
    assert_eq!(r.models[1].model, ContactModel::NonHertz);
    let f0 = s.vehicle.static_load_n;
    for m in &r.models {
        let f = &m.history.contact_force_n;
        let peak = f.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(m.metrics.peak_contact_force_n, peak);
        // The flat's impact: several times the static load, with loss of contact before it.
        assert!(peak > 2.0 * f0, "{} peak {peak}", m.model.name());
        assert!(m.metrics.contact_loss_duration_s > 1e-3);
        // Paper eq. 14 (wheel inertia) reproduces the law's force while in contact: the
        // central difference of a 20 us step is accurate to ~1e-3 of the impact force.
        assert!(
            m.eq14_max_difference_n < 1e-2 * peak,
            "{}: {}",
            m.model.name(),
            m.eq14_max_difference_n
        );
        assert_eq!(
            m.spectra.force.bands.len(),
            m.spectra.acceleration.bands.len()
        );
        assert_eq!(m.history.time_s.len(), m.eq14_force_n.len());
    }
    assert_eq!(
        r.model(ContactModel::NonHertz).unwrap().model,
        ContactModel::NonHertz
    );
    assert!(r.timings.nonhertz_s > 0.0 && r.timings.hertz_s > 0.0);
    // The window spans the run's output stretch at the vehicle speed.
    let span_m = r.layout.window_end_x_m - r.layout.window_start_x_m;
    assert!((r.window.duration_s() - span_m / s.vehicle.speed_m_s).abs() < 1e-12);
}

#[test]
fn a_shared_track_stage_gives_the_same_answer_and_refuses_another_track() {
    let s = short();
    let stage = Arc::new(TrackStage::new(&s, &common::modal_cache()).unwrap());
    let opts = RunOptions::new()
        .with_models([ContactModel::Hertz])
        .with_modal_cache(common::modal_cache());
    let fresh = run(&s, &opts).unwrap();
    // Another wheel load on the same track: the stage is reused; the same scenario through
    // the shared stage is bit-identical to a fresh preparation.
    let shared = Prepared::with_track(s.clone(), stage.clone(), &common::modal_cache())
        .unwrap()
        .run(&opts, &|_, _| {})
        .unwrap();
    assert_eq!(
        fresh.models[0].history.contact_force_n,
        shared.models[0].history.contact_force_n
    );
    let mut heavier = s.clone();
    heavier.vehicle.static_load_n *= 1.5;
    let h = Prepared::with_track(heavier, stage.clone(), &common::modal_cache())
        .unwrap()
        .run(&opts, &|_, _| {})
        .unwrap();
    assert!(h.models[0].metrics.mean_force_before_impact_n > 1.4 * 33e3);
    let mut softer = s;
    softer.support.pad_stiffness_n_per_m *= 0.5;
    assert!(matches!(
        Prepared::with_track(softer, stage, &common::modal_cache()),
        Err(SimulationError::TrackMismatch { .. })
    ));
}

#[test]
fn the_analyses_beside_the_loops_give_the_analyses_after_them() {
    // `run` has the noise stage and the wheel's radiation before the time loops and analyses
    // each history as soon as its loop ends, beside the loops still running; `Prepared::run`
    // builds them beside the loops and analyses the histories after all loops. The same
    // results, bit for bit (Debug prints every f64 exactly), models and baselines alike.
    let s = short();
    assert!(s.noise.enabled && s.noise.baseline);
    let opts = RunOptions::new().with_modal_cache(common::modal_cache());
    let early = run(&s, &opts).unwrap();
    let late = Prepared::new(s, &common::modal_cache())
        .unwrap()
        .run(&opts, &|_, _| {})
        .unwrap();
    assert_eq!(early.models.len(), 2);
    assert_eq!(early.baseline.len(), 2);
    for (a, b) in early
        .models
        .iter()
        .chain(&early.baseline)
        .zip(late.models.iter().chain(&late.baseline))
    {
        assert!(a.noise.is_some() && a.equivalent_roughness.is_some());
        assert_eq!(format!("{a:?}"), format!("{b:?}"), "{}", a.model.name());
    }
}

#[test]
fn repeated_runs_are_bit_identical() {
    // Each run builds fresh contact laws: no hidden warm start carries over.
    let s = short();
    let p = Prepared::new(s, &common::modal_cache()).unwrap();
    let opts = RunOptions::new()
        .with_models([ContactModel::NonHertz])
        .with_modal_cache(common::modal_cache());
    let a = p.run(&opts, &|_, _| {}).unwrap();
    let b = p.run(&opts, &|_, _| {}).unwrap();
    assert_eq!(
        a.models[0].history.contact_force_n,
        b.models[0].history.contact_force_n
    );
    assert_eq!(
        a.models[0].spectra.force.levels_db(),
        b.models[0].spectra.force.levels_db()
    );
}

/// The noise stage (the field track's forced response) reads the track sections, `[noise]` and
/// the wheel's path only: built for one speed and shared with a run at another speed, the
/// vibration field and sound powers are those of the run that builds its own stage, bit for
/// bit; a stage built for another wheel path or another track (pads 4 times, ballast 3 times
/// stiffer: the rail band levels would move by -15 to +16 dB) is refused.
#[test]
fn a_shared_noise_stage_gives_the_same_noise_and_refuses_other_parameters() {
    let s = short();
    assert!(s.noise.enabled);
    let stage = NoiseStage::new(&noise_spec(&s)).unwrap();
    let mut faster = s.clone();
    faster.vehicle.speed_m_s *= 1.3;
    assert_eq!(noise_stage_key(&s), noise_stage_key(&faster));
    let opts = RunOptions::new()
        .with_models([ContactModel::Hertz])
        .with_modal_cache(common::modal_cache());
    let p = Prepared::new(faster, &common::modal_cache()).unwrap();
    let own = p.run(&opts, &|_, _| {}).unwrap();
    let (from, to) = p.path_range_m();
    let shared = p
        .run_on_sharing_noise(&p.track_path(), (from, to), &stage, &opts, &|_, _| {})
        .unwrap();
    let (a, b) = (
        own.models[0].noise.as_ref().unwrap(),
        shared.models[0].noise.as_ref().unwrap(),
    );
    assert_eq!(a, b);
    assert!(a.rail_power_w.iter().all(|&w| w > 0.0));
    assert_eq!(own.noise, shared.noise);
    assert_eq!(
        own.models[0].history.contact_force_n,
        shared.models[0].history.contact_force_n
    );
    let mut moved = s;
    moved.simulation.flat_impact_position_m += 0.1;
    assert_ne!(noise_stage_key(&moved), noise_stage_key(p.scenario()));
    let q = Prepared::new(moved, &common::modal_cache()).unwrap();
    let (from, to) = q.path_range_m();
    assert!(matches!(
        q.run_on_sharing_noise(&q.track_path(), (from, to), &stage, &opts, &|_, _| {}),
        Err(RunError::NoiseStageMismatch)
    ));
    let mut stiffer = short();
    stiffer.support.pad_stiffness_n_per_m *= 4.0;
    stiffer.support.ballast_stiffness_n_per_m *= 3.0;
    assert_ne!(noise_stage_key(&stiffer), noise_stage_key(&short()));
    let q = Prepared::new(stiffer, &common::modal_cache()).unwrap();
    let (from, to) = q.path_range_m();
    assert!(matches!(
        q.run_on_sharing_noise(&q.track_path(), (from, to), &stage, &opts, &|_, _| {}),
        Err(RunError::NoiseStageMismatch)
    ));
}

#[test]
fn a_set_cancel_flag_stops_the_run_with_a_cancelled_error() {
    // The flag set before the run: every time loop stops at its first step.
    let mut s = railimpact::Scenario::default();
    s.modes.cache_dir = env!("CARGO_TARGET_TMPDIR").to_string() + "/modes";
    let cancel = railimpact::CancelFlag::new();
    cancel.cancel();
    let options = railimpact::RunOptions::new()
        .with_cancel(cancel)
        .with_modal_cache(common::modal_cache());
    let t = std::time::Instant::now();
    let err = railimpact::run(&s, &options).unwrap_err();
    assert!(err.is_cancelled(), "{err}");
    assert!(format!("{:?}", err).contains("Cancelled"));
    eprintln!("cancelled run returned after {:?}", t.elapsed());
}

/// A scenario built in code is held to the rules of one read from TOML: `run` refuses it
/// before any work with the loader's message, naming the key (a mesh below the analysed
/// bands, a flat the time step does not resolve, a speed that is not a positive number).
#[test]
fn run_refuses_what_the_toml_loader_refuses() {
    let refused = |s: &Scenario| match run(s, &RunOptions::default()) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("the run was not refused"),
    };
    let loader = |toml: &str| {
        Scenario::from_toml_str(toml, "test")
            .unwrap_err()
            .to_string()
    };

    let mut coarse = Scenario::default();
    coarse.mesh.max_frequency_hz = 1000.0;
    let e = refused(&coarse);
    assert_eq!(e, loader("[mesh]\nmax_frequency_hz = 1000.0\n"));
    assert!(e.contains("mesh.max_frequency_hz"), "{e}");

    // 0.34 mm per step over a 1 mm flat: 3 steps, fewer than MIN_STEPS_PER_FLAT.
    let mut short_flat = Scenario::default();
    short_flat.wheel_surface.flats = vec![FlatConfig {
        shape: FlatShape::Fresh,
        length_m: 1e-3,
        depth_m: 0.0,
        centre_arc_m: 0.0,
    }];
    let e = refused(&short_flat);
    assert_eq!(
        e,
        loader("[[wheel_surface.flats]]\nshape = \"fresh\"\nlength_m = 0.001\n")
    );
    assert!(e.contains("wheel_surface.flats[0].length_m"), "{e}");

    for speed in [0.0, -10.0, f64::NAN] {
        let mut s = Scenario::default();
        s.vehicle.speed_m_s = speed;
        let e = refused(&s);
        assert!(
            e.starts_with("scenario key `vehicle.speed_m_s`"),
            "{speed}: {e}"
        );
    }
}

/// The modal cache is the caller's choice, not the scenario's: by default nothing is read or
/// written (even with `modes.cache` on and `modes.cache_dir` set), `ModalCache::Dir` stores
/// the basis in that directory and reads it back bit for bit, `ModalCache::FromScenario`
/// follows `modes.cache_dir` as the command line does.
#[test]
fn the_modal_cache_is_the_callers_choice() {
    let (scenario_dir, chosen_dir) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let mut s = short();
    s.modes.cache = true;
    s.modes.cache_dir = scenario_dir.path().display().to_string();
    let files = |d: &tempfile::TempDir| std::fs::read_dir(d.path()).unwrap().count();
    assert_eq!(RunOptions::default().modal_cache, ModalCache::Off);

    let off = TrackStage::new(&s, &ModalCache::Off).unwrap();
    assert_eq!(off.cache_status(), &CacheStatus::Disabled);
    assert_eq!((files(&scenario_dir), files(&chosen_dir)), (0, 0));

    let dir = ModalCache::Dir(chosen_dir.path().to_path_buf());
    let stored = TrackStage::new(&s, &dir).unwrap();
    let path = match stored.cache_status() {
        CacheStatus::Stored(p) => p.clone(),
        other => panic!("expected a stored basis, got {other:?}"),
    };
    assert!(path.starts_with(chosen_dir.path()));
    let hit = TrackStage::new(&s, &dir).unwrap();
    assert_eq!(hit.cache_status(), &CacheStatus::Hit(path));
    assert_eq!(hit.basis(), off.basis());
    assert_eq!(files(&scenario_dir), 0);

    let from_scenario = TrackStage::new(&s, &ModalCache::FromScenario).unwrap();
    assert!(
        matches!(from_scenario.cache_status(), CacheStatus::Stored(p) if p.starts_with(scenario_dir.path()))
    );
    assert_eq!(files(&scenario_dir), 1);
}
