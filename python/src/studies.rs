//! `receptance()`, `contact()` and `sweep()`: the library's track response, static contact and
//! sweep runner, results as dicts of NumPy arrays (the package wraps them in tables).

use crate::convert::{array, py_to_toml};
use crate::errors::{chain, run_error, sweep_error};
use crate::scenario::Scenario;
use crate::worker::run_interruptible;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use railimpact::static_contact::{StaticContactError, StaticContactRequest, static_contact};
use railimpact::sweep::Sweep;
use railimpact::sweep::run::{CaseOutcome, FIGURE_COLUMNS, run_cases};
use railimpact::track::ModalCache;
use railimpact::track_response::{FrequencyGrid, TrackResponseError, track_response};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The driving-point receptance at mid-span and over a sleeper on `points` log-spaced
/// frequencies from `fmin_hz` to `fmax_hz`, and the track decay rates per band.
#[pyfunction]
#[pyo3(signature = (scenario=None, fmin_hz=50.0, fmax_hz=5000.0, points=400))]
pub fn receptance<'py>(
    py: Python<'py>,
    scenario: Option<Scenario>,
    fmin_hz: f64,
    fmax_hz: f64,
    points: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let scenario = scenario.map(|s| s.inner).unwrap_or_default();
    let grid = FrequencyGrid {
        fmin_hz,
        fmax_hz,
        points,
    };
    let r = run_interruptible(
        py,
        move || track_response(&scenario, &grid),
        None,
        |_| Ok(()),
    )?
    .map_err(|e| match e {
        TrackResponseError::Grid(m) => PyValueError::new_err(m),
        other => run_error(chain(&other)),
    })?;
    let d = PyDict::new(py);
    d.set_item("frequency_hz", array(py, r.frequencies_hz.clone()))?;
    for (j, (name, x)) in r.locations.iter().enumerate() {
        let z: Vec<numpy::Complex64> = r
            .receptance_m_per_n
            .iter()
            .map(|row| numpy::Complex64::new(row[j].re, row[j].im))
            .collect();
        d.set_item(format!("{name}_m_per_n"), PyArray1::from_vec(py, z))?;
        d.set_item(format!("{name}_x_m"), *x)?;
    }
    let decay = PyDict::new(py);
    decay.set_item(
        "band_centre_hz",
        array(py, r.bands.iter().map(|b| b.nominal_centre_hz()).collect()),
    )?;
    decay.set_item(
        "decay_db_per_m",
        array(py, r.decay.fe.decay_db_per_m.clone()),
    )?;
    decay.set_item(
        "floquet_db_per_m",
        array(py, r.decay.floquet_db_per_m.clone()),
    )?;
    d.set_item("decay", decay)?;
    d.set_item("decay_track_length_m", r.decay.track_length_m)?;
    d.set_item("n_dof", r.n_dof)?;
    Ok(d)
}

/// The static contact of the wheel on the rail for `approaches_m` from first touch.
#[pyfunction]
#[pyo3(signature = (scenario, approaches_m, contact="both", wheel_angle_rad=0.0))]
pub fn contact<'py>(
    py: Python<'py>,
    scenario: Option<Scenario>,
    approaches_m: Vec<f64>,
    contact: &str,
    wheel_angle_rad: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let scenario = scenario.map(|s| s.inner).unwrap_or_default();
    let (hertz, nonhertz) = match contact {
        "hertz" => (true, false),
        "nonhertz" => (false, true),
        "both" => (true, true),
        other => {
            return Err(PyValueError::new_err(format!(
                "contact = {other:?}: expected \"hertz\", \"nonhertz\" or \"both\""
            )));
        }
    };
    let request = StaticContactRequest {
        hertz,
        nonhertz,
        approaches_m,
        wheel_angle_rad,
    };
    let r = run_interruptible(
        py,
        move || static_contact(&scenario, &request),
        None,
        |_| Ok(()),
    )?
    .map_err(|e| match e {
        StaticContactError::Request(m) => PyValueError::new_err(m),
        other => run_error(chain(&other)),
    })?;
    let c = &r.curve;
    let col = |f: &dyn Fn(&railimpact::static_contact::CurvePoint) -> f64| {
        array(py, c.iter().map(f).collect())
    };
    let curve = PyDict::new(py);
    curve.set_item("model", PyList::new(py, c.iter().map(|p| p.model))?)?;
    curve.set_item("approach_m", col(&|p| p.approach_m))?;
    curve.set_item("force_n", col(&|p| p.force_n))?;
    curve.set_item("contact_area_m2", col(&|p| p.area_m2))?;
    curve.set_item("max_pressure_pa", col(&|p| p.max_pressure_pa))?;
    curve.set_item("x_min_m", col(&|p| p.x_min_m))?;
    curve.set_item("x_max_m", col(&|p| p.x_max_m))?;
    curve.set_item("y_min_m", col(&|p| p.y_min_m))?;
    curve.set_item("y_max_m", col(&|p| p.y_max_m))?;
    curve.set_item("elements", col(&|p| p.elements as f64))?;
    curve.set_item("iterations", col(&|p| p.iterations as f64))?;
    curve.set_item("solve_ms", col(&|p| p.solve_ms))?;
    let d = PyDict::new(py);
    d.set_item("curve", curve)?;
    d.set_item("first_touch_h_m", r.first_touch_h_m)?;
    match r.pressure {
        Some(p) => {
            let field = PyDict::new(py);
            field.set_item(
                "x_m",
                array(py, (0..p.nx).map(|i| p.x0_m + i as f64 * p.dx_m).collect()),
            )?;
            field.set_item(
                "y_m",
                array(py, (0..p.ny).map(|j| p.y0_m + j as f64 * p.dy_m).collect()),
            )?;
            let (nx, ny) = (p.nx, p.ny);
            field.set_item("pressure_pa", array(py, p.pressure_pa).reshape([ny, nx])?)?;
            field.set_item("model", r.pressure_model)?;
            field.set_item("approach_m", r.pressure_approach_m)?;
            d.set_item("pressure", field)?;
        }
        None => d.set_item("pressure", py.None())?,
    }
    Ok(d)
}

/// A sweep from a file path or from a dict (the sweep file's content; a relative `scenario`
/// path in it is resolved against the working directory).
fn load_sweep(sweep: &Bound<'_, PyAny>) -> PyResult<Sweep> {
    if let Ok(d) = sweep.cast::<PyDict>() {
        let value = py_to_toml(d.as_any(), "sweep dict")?;
        let text =
            toml::to_string(&value).map_err(|e| sweep_error(format!("sweep dict as TOML: {e}")))?;
        return Sweep::from_toml_str(&text, Path::new("sweep dict"))
            .map_err(|e| sweep_error(chain(&e)));
    }
    let path: PathBuf = sweep.extract()?;
    Sweep::load(&path).map_err(|e| sweep_error(chain(&e)))
}

/// Run every case of a sweep on `jobs` worker threads (default: all cores); the columns of
/// `railimpact sweep`'s sweep.csv, one row per case and model, in case order.
#[pyfunction]
#[pyo3(signature = (sweep, jobs=None, no_cache=false))]
pub fn sweep<'py>(
    py: Python<'py>,
    sweep: &Bound<'py, PyAny>,
    jobs: Option<usize>,
    no_cache: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let sweep = load_sweep(sweep)?;
    let jobs = match jobs {
        Some(0) => {
            return Err(PyValueError::new_err(
                "jobs = 0: expected at least one worker thread",
            ));
        }
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| run_error(format!("cannot start the worker threads: {e}")))?;
    let cache = if no_cache {
        ModalCache::Off
    } else {
        ModalCache::FromScenario
    };
    let shared = std::sync::Arc::new(sweep);
    let worker_sweep = std::sync::Arc::clone(&shared);
    let mut outcomes = run_interruptible(
        py,
        move || {
            let done: Mutex<Vec<CaseOutcome>> = Mutex::new(Vec::new());
            let all: Vec<usize> = (0..worker_sweep.cases.len()).collect();
            pool.install(|| {
                run_cases(&worker_sweep, &all, &cache, &|outcome, _| {
                    if let Ok(mut d) = done.lock() {
                        d.push(outcome.clone());
                    }
                })
            });
            done.into_inner().unwrap_or_default()
        },
        None,
        |_| Ok(()),
    )?;
    outcomes.sort_by_key(|o| o.index);
    columns(py, &shared, &outcomes)
}

/// The columns of sweep.csv: case, the axes, model, the figures, status, message, wall_s.
fn columns<'py>(
    py: Python<'py>,
    sweep: &Sweep,
    outcomes: &[CaseOutcome],
) -> PyResult<Bound<'py, PyDict>> {
    let mut case = Vec::new();
    let mut axis: Vec<Vec<&toml::Value>> = vec![Vec::new(); sweep.axes.len()];
    let mut model = Vec::new();
    let mut figures: Vec<Vec<f64>> = vec![Vec::new(); FIGURE_COLUMNS.len()];
    let (mut status, mut message, mut wall) = (Vec::new(), Vec::new(), Vec::new());
    for o in outcomes {
        let c = &sweep.cases[o.index];
        let mut row = |name: &str, values: [f64; 11], ok: bool, msg: &str| {
            case.push(o.index);
            for (a, v) in axis.iter_mut().zip(&c.values) {
                a.push(v);
            }
            model.push(name.to_string());
            for (col, v) in figures.iter_mut().zip(values) {
                col.push(v);
            }
            status.push(if ok { "ok" } else { "error" });
            message.push(msg.to_string());
            wall.push(o.wall_s);
        };
        match &o.result {
            Ok(fs) => {
                for f in fs {
                    let values = f.column_values().map(|v| v.unwrap_or(f64::NAN));
                    row(f.model.name(), values, true, "");
                }
            }
            Err(error) => {
                // The message sweep.csv's error column holds.
                let msg = error.to_string();
                for m in &sweep.models {
                    row(m.name(), [f64::NAN; 11], false, &msg);
                }
            }
        }
    }
    let d = PyDict::new(py);
    d.set_item(
        "case",
        PyArray1::from_vec(py, case.iter().map(|&i| i as i64).collect()),
    )?;
    for (a, values) in sweep.axes.iter().zip(&axis) {
        let numbers: Option<Vec<f64>> = values
            .iter()
            .map(|v| match v {
                toml::Value::Float(x) => Some(*x),
                toml::Value::Integer(i) => Some(*i as f64),
                _ => None,
            })
            .collect();
        match numbers {
            Some(x) => d.set_item(&a.key, array(py, x))?,
            None => d.set_item(
                &a.key,
                PyList::new(py, values.iter().map(|v| railimpact::sweep::value_text(v)))?,
            )?,
        }
    }
    d.set_item("model", PyList::new(py, model)?)?;
    for (name, col) in FIGURE_COLUMNS.iter().zip(figures) {
        d.set_item(*name, array(py, col))?;
    }
    d.set_item("status", PyList::new(py, status)?)?;
    d.set_item("message", PyList::new(py, message)?)?;
    d.set_item("wall_s", array(py, wall))?;
    Ok(d)
}
