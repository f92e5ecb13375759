//! One stage of a run per invocation, for instruction counts (tests/stage_instructions.rs,
//! docs/benchmarks.md "Instruction counts per stage"):
//!
//! ```sh
//! cargo run --release --example stage_cost -- STAGE [SCENARIO] [CACHE_DIR]
//! ```
//!
//! STAGE is one of `prepare` (fill CACHE_DIR with the modal bases and the wheel's radiation:
//! run this first, outside the measurement), `track-basis` (assembly and cold modal basis of the track),
//! `wheel-basis` (cold modal basis of the flexible wheel), `wheel-radiation` (the BEM
//! radiation of the cached wheel basis's modes at the noise bands' solve frequencies),
//! `hertz` (one Hertz time loop on the cached bases), `nonhertz` and `nonhertz-baseline`
//! (one non-Hertz time loop of the flat, of the rolling-noise baseline), `noise-stage` (the field track's forced response) or `passby` (the
//! pass-by of a whole run's results). Only the stage itself runs inside
//! [`measured_stage`], on one rayon thread (`RAYON_NUM_THREADS=1` is set by the test), so
//! that `valgrind --tool=callgrind --collect-atstart=no --toggle-collect=*measured_stage*`
//! counts the instructions of that stage alone, the same on every run: the preparation that
//! a stage needs (scenario, cached bases, a whole run before the pass-by) is not counted.

use anyhow::{Context, Result, anyhow, bail};
use railimpact::run::{noise_params, noise_spec, passby_params};
use railimpact::simulation::{ContactModel, Prepared, TrackStage, WheelStage, baseline_scenario};
use railimpact::{ModalCache, RunOptions, Scenario};
use std::hint::black_box;
use std::path::PathBuf;

/// The stage `name` on `scenario`; the only code the instruction count sees.
#[inline(never)]
fn measured_stage(
    name: &str,
    scenario: &Scenario,
    cache: &ModalCache,
    before: Before,
) -> Result<()> {
    match (name, before) {
        ("track-basis", _) => {
            black_box(TrackStage::new(scenario, &ModalCache::Off)?);
        }
        ("wheel-basis", _) => {
            black_box(WheelStage::new(scenario, &ModalCache::Off)?);
        }
        ("wheel-radiation", Before::Wheel(w)) => {
            black_box(railimpact::noise::wheel_power::wheel_radiation(
                w.basis(),
                &noise_params(scenario),
                None,
            )?);
        }
        ("hertz", Before::Prepared(p)) => {
            black_box(p.simulate(&[ContactModel::Hertz], &|_, _| {})?);
        }
        ("nonhertz" | "nonhertz-baseline", Before::Prepared(p)) => {
            black_box(p.simulate(&[ContactModel::NonHertz], &|_, _| {})?);
        }
        ("noise-stage", _) => {
            black_box(railimpact::noise::NoiseStage::new(&noise_spec(scenario))?);
        }
        ("passby", Before::Results(r)) => {
            black_box(
                r.pass_by(&passby_params(scenario))?
                    .ok_or_else(|| anyhow!("the scenario has no pass-by (noise disabled?)"))?,
            );
        }
        ("prepare", _) => {
            hertz_run(scenario, cache)?;
        }
        _ => bail!(
            "unknown stage {name:?}: expected prepare, track-basis, wheel-basis, \
             wheel-radiation, hertz, nonhertz, nonhertz-baseline, noise-stage or passby"
        ),
    }
    Ok(())
}

/// The whole run of `scenario` with the Hertz model alone, its modal bases and the wheel's
/// radiation read from (or stored in) `cache`.
fn hertz_run(scenario: &Scenario, cache: &ModalCache) -> Result<railimpact::Results> {
    Ok(railimpact::run(
        scenario,
        &RunOptions::new()
            .with_models([ContactModel::Hertz])
            .with_modal_cache(cache.clone()),
    )?)
}

/// What a stage needs computed before it (outside the measurement).
enum Before {
    Nothing,
    Prepared(Box<Prepared>),
    Wheel(Box<WheelStage>),
    Results(Box<railimpact::Results>),
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let name = args
        .get(1)
        .context("usage: stage_cost STAGE [SCENARIO] [CACHE_DIR]")?
        .clone();
    let scenario = match args.get(2) {
        Some(p) => Scenario::load(std::path::Path::new(p))?,
        None => Scenario::default(),
    };
    let cache = match args.get(3) {
        Some(d) => ModalCache::Dir(PathBuf::from(d)),
        None => ModalCache::FromScenario,
    };
    let before = match name.as_str() {
        "hertz" | "nonhertz" => {
            Before::Prepared(Box::new(Prepared::new(scenario.clone(), &cache)?))
        }
        "nonhertz-baseline" => Before::Prepared(Box::new(Prepared::new(
            baseline_scenario(&scenario),
            &cache,
        )?)),
        "wheel-radiation" => Before::Wheel(Box::new(
            WheelStage::new(&scenario, &cache)?
                .ok_or_else(|| anyhow!("the scenario's wheel is rigid: no radiation"))?,
        )),
        "passby" => Before::Results(Box::new(hertz_run(&scenario, &cache)?)),
        _ => Before::Nothing,
    };
    // Inside the pool: with one thread every nested join runs on the thread that counts.
    rayon::ThreadPoolBuilder::new()
        .build()?
        .install(|| measured_stage(&name, &scenario, &cache, before))
}
