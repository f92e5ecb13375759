//! `run()`: the library's [`railimpact::run`] on a worker thread, its [`Results`] handed to
//! Python as plain dicts of NumPy float64 arrays (the vectors moved into the arrays, not
//! copied) that the package wraps in `Results` / `ModelResults` / `Table`.

use crate::convert::{array, serde_to_py};
use crate::errors::{chain, run_error};
use crate::scenario::{DEFAULT_ORIGIN, Scenario};
use crate::worker::run_interruptible;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use railimpact::noise::NoiseResults;
use railimpact::noise::equivalent_roughness::RoughnessBands;
use railimpact::run::{CancelFlag, ModelResults, PreparedRun};
use railimpact::signal::BandSpectrum;
use railimpact::simulation::ContactModel;
use railimpact::track::ModalCache;
use railimpact::{Results, RunOptions};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// The models of the CLI's `--contact` choice.
pub fn models_of(contact: &str) -> PyResult<Vec<ContactModel>> {
    match contact {
        "hertz" => Ok(vec![ContactModel::Hertz]),
        "nonhertz" => Ok(vec![ContactModel::NonHertz]),
        "both" => Ok(vec![ContactModel::Hertz, ContactModel::NonHertz]),
        other => Err(PyValueError::new_err(format!(
            "contact = {other:?}: expected \"hertz\", \"nonhertz\" or \"both\""
        ))),
    }
}

/// What the worker thread produces: the results and the summary's JSON text.
type Outcome = Result<(Results, String), String>;

/// Run `scenario` (the built-in default when `None`) with the models of `contact`; the GIL is
/// released during the computation, and Ctrl-C cancels it (the time loops stop at their next
/// step). `progress(model, step, steps)` is called from the calling
/// thread (every 50 ms while a model's step count moved).
#[pyfunction]
#[pyo3(signature = (scenario=None, contact="both", progress=None))]
pub fn run<'py>(
    py: Python<'py>,
    scenario: Option<Scenario>,
    contact: &str,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let models = models_of(contact)?;
    let (scenario, origin) = match scenario {
        Some(s) => (s.inner, s.origin),
        None => (railimpact::Scenario::default(), DEFAULT_ORIGIN.to_string()),
    };
    let cancel = CancelFlag::new();
    // The modal caches as the command line keeps them (the scenario's [modes] keys).
    let options = RunOptions::new()
        .with_models(models.iter().copied())
        .with_cancel(cancel.clone())
        .with_modal_cache(ModalCache::FromScenario);
    options
        .signal_config(&scenario)
        .map_err(|e| run_error(chain(&e)))?;
    let counters: Arc<Vec<AtomicUsize>> =
        Arc::new(models.iter().map(|_| AtomicUsize::new(0)).collect());
    // The number of steps, known once the run is prepared (0 until then).
    let steps = Arc::new(AtomicUsize::new(0));
    let (worker_counters, worker_steps, worker_models) =
        (Arc::clone(&counters), Arc::clone(&steps), models.clone());
    let kept_origin = origin.clone();
    let started = Instant::now();
    let work = move || -> Outcome {
        // As the command line: the noise stage and the wheel's radiation beside the modal
        // bases, then the time loops.
        let prepared = PreparedRun::new(scenario, &options).map_err(|e| chain(&e))?;
        worker_steps.store(prepared.prepared().layout().steps, Ordering::Relaxed);
        let results = prepared
            .run(&|model, n| {
                if let Some(i) = worker_models.iter().position(|m| *m == model) {
                    worker_counters[i].store(n, Ordering::Relaxed);
                }
            })
            .map_err(|e| chain(&e))?;
        let summary = crate::summary::summary_json(&results, &origin, started)?;
        Ok((results, summary))
    };
    let mut shown = vec![0usize; models.len()];
    let outcome = run_interruptible(py, work, Some(&cancel), |_py| {
        if let Some(cb) = &progress {
            for (i, m) in models.iter().enumerate() {
                let (n, total) = (
                    counters[i].load(Ordering::Relaxed),
                    steps.load(Ordering::Relaxed),
                );
                if n != shown[i] && total > 0 {
                    shown[i] = n;
                    cb.call1((m.name(), n, total))?;
                }
            }
        }
        Ok(())
    })?;
    let (results, summary) = outcome.map_err(run_error)?;
    if let Some(cb) = &progress {
        let total = steps.load(Ordering::Relaxed);
        for m in &models {
            cb.call1((m.name(), total, total))?;
        }
    }
    results_dict(py, results, summary, &kept_origin)
}

/// One band table: nominal and exact centres plus named columns.
fn band_table<'py>(
    py: Python<'py>,
    bands: &[railimpact::signal::bands::ThirdOctaveBand],
    columns: Vec<(&str, Vec<f64>)>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(
        "band_centre_hz",
        array(py, bands.iter().map(|b| b.nominal_centre_hz()).collect()),
    )?;
    d.set_item(
        "exact_centre_hz",
        array(py, bands.iter().map(|b| b.centre_hz()).collect()),
    )?;
    for (name, v) in columns {
        d.set_item(name, array(py, v))?;
    }
    Ok(d)
}

fn spectra_table<'py>(
    py: Python<'py>,
    force: &BandSpectrum,
    acceleration: &BandSpectrum,
) -> PyResult<Bound<'py, PyDict>> {
    band_table(
        py,
        &force.bands,
        vec![
            ("force_db", force.levels_db()),
            ("acceleration_db", acceleration.levels_db()),
            ("force_mean_square_n2", force.mean_square.clone()),
            (
                "acceleration_mean_square_m2_s4",
                acceleration.mean_square.clone(),
            ),
        ],
    )
}

fn sound_power_table<'py>(py: Python<'py>, n: &NoiseResults) -> PyResult<Bound<'py, PyDict>> {
    band_table(
        py,
        &n.bands,
        vec![
            ("rail_db", n.rail_db()),
            ("sleeper_db", n.sleeper_db()),
            ("track_db", n.track_db()),
            ("rail_w", n.rail_power_w.clone()),
            ("sleeper_w", n.sleeper_power_w.clone()),
        ],
    )
}

fn roughness_table<'py>(py: Python<'py>, r: &RoughnessBands) -> PyResult<Bound<'py, PyDict>> {
    band_table(
        py,
        &r.bands,
        vec![
            ("level_db", r.level_db()),
            ("mean_square_m2", r.mean_square_m2.clone()),
        ],
    )
}

/// One model's histories, figures and band tables.
fn model_dict<'py>(py: Python<'py>, m: ModelResults) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("model", m.model.name())?;
    d.set_item("metrics", serde_to_py(py, &m.metrics)?)?;
    d.set_item("eq14_max_difference_n", m.eq14_max_difference_n)?;
    d.set_item("law_evaluations_per_step", m.law_evaluations_per_step)?;
    d.set_item("kink_refined_solves", m.kink_refined_solves)?;
    d.set_item(
        "spectra",
        spectra_table(py, &m.spectra.force, &m.spectra.acceleration)?,
    )?;
    d.set_item("overall_force_db", m.spectra.force.overall_db())?;
    d.set_item(
        "overall_acceleration_db",
        m.spectra.acceleration.overall_db(),
    )?;
    match &m.noise {
        Some(n) => {
            d.set_item("sound_power", sound_power_table(py, n)?)?;
            let lw = PyDict::new(py);
            lw.set_item("rail_lwa_db", n.rail_lwa_db())?;
            lw.set_item("sleeper_lwa_db", n.sleeper_lwa_db())?;
            lw.set_item("track_lwa_db", n.track_lwa_db())?;
            lw.set_item("track_lw_db", n.track_lw_db())?;
            d.set_item("sound_power_levels", lw)?;
        }
        None => {
            d.set_item("sound_power", py.None())?;
            d.set_item("sound_power_levels", py.None())?;
        }
    }
    match &m.equivalent_roughness {
        Some(r) => d.set_item("equivalent_roughness", roughness_table(py, r)?)?,
        None => d.set_item("equivalent_roughness", py.None())?,
    }
    let h = m.history;
    let history = PyDict::new(py);
    history.set_item("time_s", array(py, h.time_s))?;
    history.set_item("wheel_position_m", array(py, h.wheel_position_m))?;
    history.set_item("force_n", array(py, h.contact_force_n))?;
    history.set_item("eq14_force_n", array(py, m.eq14_force_n))?;
    history.set_item("wheel_displacement_m", array(py, h.wheel_displacement_m))?;
    history.set_item("rail_displacement_m", array(py, h.rail_displacement_m))?;
    if !h.wheel_deflection_m.is_empty() {
        history.set_item("wheel_deflection_m", array(py, h.wheel_deflection_m))?;
    }
    history.set_item(
        "rail_acceleration_m_s2",
        array(py, h.rail_acceleration_m_s2),
    )?;
    if !h.patch.is_empty() {
        history.set_item(
            "contact_area_m2",
            array(py, h.patch.iter().map(|p| p.area_m2).collect()),
        )?;
        history.set_item(
            "patch_length_m",
            array(py, h.patch.iter().map(|p| p.length_m).collect()),
        )?;
        history.set_item(
            "patch_width_m",
            array(py, h.patch.iter().map(|p| p.width_m).collect()),
        )?;
    }
    d.set_item("history", history)?;
    Ok(d)
}

/// The whole run as nested dicts (see the package's `Results`).
fn results_dict<'py>(
    py: Python<'py>,
    r: Results,
    summary: String,
    origin: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let origin = origin.to_string();
    let d = PyDict::new(py);
    // json.loads of summary.json's text: the same dict as loading the file.
    d.set_item(
        "summary",
        py.import("json")?.call_method1("loads", (summary,))?,
    )?;
    d.set_item(
        "scenario",
        Scenario {
            inner: r.scenario.clone(),
            origin: origin.clone(),
        },
    )?;
    d.set_item(
        "warnings",
        PyList::new(py, r.warnings.iter().map(|w| w.to_string()))?,
    )?;
    d.set_item("window_s", (r.window.start_s, r.window.end_s))?;
    d.set_item("time_step_s", r.layout.time_step_s)?;
    d.set_item("impact_position_m", r.layout.impact_x_m)?;
    d.set_item("timings_s", serde_to_py(py, &r.timings)?)?;
    let passby = r.passby.map(|p| {
        let t = PyDict::new(py);
        t.set_item("time_s", array(py, p.passby.time_s.clone()))?;
        t.set_item(
            "wheel_position_m",
            array(py, p.passby.wheel_position_m.clone()),
        )?;
        let names = r.models.iter().map(|m| m.model.name().to_string());
        let baseline = r
            .baseline
            .iter()
            .map(|m| format!("baseline_{}", m.model.name()));
        let levels = PyDict::new(py);
        let tp = p.params.pass_time_s();
        for (i, (name, l)) in names.chain(baseline).zip(&p.passby.levels).enumerate() {
            t.set_item(format!("{name}_lpaf_db"), array(py, l.lpaf_db.clone()))?;
            let figures = PyDict::new(py);
            figures.set_item("lafmax_db", l.lafmax_db)?;
            figures.set_item("sel_db", l.sel_db)?;
            figures.set_item("laeq_db", l.laeq_db(tp))?;
            // The flexible wheel's and wheel + track, as summary.json's wheel_* and total_*.
            for (source, list) in [("wheel", &p.wheel), ("total", &p.total)] {
                if let Some(w) = list.get(i) {
                    t.set_item(
                        format!("{name}_{source}_lpaf_db"),
                        array(py, w.lpaf_db.clone()),
                    )?;
                    figures.set_item(format!("{source}_lafmax_db"), w.lafmax_db)?;
                    figures.set_item(format!("{source}_sel_db"), w.sel_db)?;
                    figures.set_item(format!("{source}_laeq_db"), w.laeq_db(tp))?;
                }
            }
            levels.set_item(name, figures)?;
        }
        let out = PyDict::new(py);
        out.set_item("history", t)?;
        out.set_item("levels", levels)?;
        out.set_item("pass_time_s", p.params.pass_time_s())?;
        Ok::<_, PyErr>(out)
    });
    d.set_item("passby", passby.transpose()?)?;
    let roughness = r
        .roughness
        .as_ref()
        .and_then(|x| x.realised.as_ref())
        .map(|b| roughness_table(py, b))
        .transpose()?;
    d.set_item("rail_roughness", roughness)?;
    let models = PyDict::new(py);
    for m in r.models {
        models.set_item(m.model.name(), model_dict(py, m)?)?;
    }
    d.set_item("models", models)?;
    let baseline = PyDict::new(py);
    for m in r.baseline {
        baseline.set_item(m.model.name(), model_dict(py, m)?)?;
    }
    d.set_item("baseline", baseline)?;
    Ok(d)
}
