//! Running a sweep's cases: what they share is built once, the cases run in parallel.
//!
//! Cases are grouped by their track's `cache_key`: each group builds one [`TrackStage`]
//! (FE assembly, the complex modes, from the modal cache when allowed) and one residual-
//! flexibility path over the union of its cases' wheel paths (the element blocks do not depend
//! on the range, so every case sees the numbers it would see alone). Geometries are built once
//! per [`geometry_key`], and the noise stage (the long field track's forced response, the
//! force-independent part of the noise) once per [`noise_stage_key`], which does not contain the
//! speed: a speed sweep solves the field track once. Groups and their cases run as rayon tasks in the caller's pool, a
//! group's cases from one queue, longest first (by [`Scenario::time_steps_estimate`]), each
//! case's two models in parallel as in a single run. Every case's numbers are those of
//! [`Prepared::new`] + [`Prepared::run`], bit for bit, whatever the pool size or the
//! subset of cases run, because no reduction crosses cases.
//!
//! The figures of a model are those of `railimpact run`'s summary.json (from the same
//! [`Results`]): [`RunMetrics`] and the overall one-third-octave levels of force and rail
//! acceleration over the analysis window.

use super::{Case, Sweep};
use crate::Scenario;
use crate::interaction::{RunMetrics, TrackPath};
use crate::noise::{NoiseError, NoiseStage};
use crate::run::{Results, RunError, RunOptions, noise_stage, noise_stage_key};
use crate::simulation::{
    ContactModel, GeometryStage, Prepared, SimulationError, TrackStage, WheelStage,
    baseline_scenario, geometry_key, path_range_m, run_layout, track_cache_key, wheel_key,
};
use crate::track::ModalCache;
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// The scalar results of one model in one case (one row of sweep.csv).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelFigures {
    /// The model.
    pub model: ContactModel,
    /// Peak and minimum force, loss of contact, peak rail acceleration (as summary.json).
    pub metrics: RunMetrics,
    /// Overall contact-force level over the analysis window, dB re `signal.force_reference_n`.
    pub overall_force_db: f64,
    /// Overall rail-acceleration level, dB re `signal.acceleration_reference_m_s2`.
    pub overall_acceleration_db: f64,
    /// A-weighted track sound power level, dB(A) re 1e-12 W (with the noise stage).
    pub track_lwa_db: Option<f64>,
    /// Pass-by sound exposure level L_AE at the microphone, dB re (20 uPa)^2 s.
    pub sel_db: Option<f64>,
    /// Pass-by L_AFmax, dB re 20 uPa.
    pub lafmax_db: Option<f64>,
    /// The rolling-noise baseline's L_AE, dB re (20 uPa)^2 s (with the baseline).
    pub baseline_sel_db: Option<f64>,
    /// The baseline's L_AFmax, dB re 20 uPa.
    pub baseline_lafmax_db: Option<f64>,
}

impl ModelFigures {
    /// The figures in the order of [`FIGURE_COLUMNS`]; `None` where the stage that gives one
    /// did not run (the noise stage, the baseline).
    pub fn column_values(&self) -> [Option<f64>; FIGURE_COLUMNS.len()] {
        let m = &self.metrics;
        [
            Some(m.peak_contact_force_n),
            Some(m.min_contact_force_n),
            Some(m.contact_loss_duration_s),
            Some(m.peak_rail_acceleration_m_s2),
            Some(self.overall_force_db),
            Some(self.overall_acceleration_db),
            self.track_lwa_db,
            self.sel_db,
            self.lafmax_db,
            self.baseline_sel_db,
            self.baseline_lafmax_db,
        ]
    }
}

/// The figure columns of `sweep.csv` between `model` and `status`, in order: the fields of
/// [`ModelFigures`] (the noise columns are empty when the noise stage is off, the baseline's
/// without the baseline).
pub const FIGURE_COLUMNS: [&str; 11] = [
    "peak_contact_force_n",
    "min_contact_force_n",
    "contact_loss_duration_s",
    "peak_rail_acceleration_m_s2",
    "overall_force_db",
    "overall_acceleration_db",
    "track_lwa_db",
    "sel_db",
    "lafmax_db",
    "baseline_sel_db",
    "baseline_lafmax_db",
];

/// What became of one case.
#[derive(Debug, Clone)]
pub struct CaseOutcome {
    /// Case index.
    pub index: usize,
    /// The figures of every model, in the sweep's model order, or why the case failed.
    pub result: Result<Vec<ModelFigures>, CaseError>,
    /// Wall time of the case in s (its own preparation and models; shared work excluded).
    pub wall_s: f64,
}

/// Why a case failed: the stage that failed and its error. Displays as the error with its
/// chain of causes on one line (the `message` column of sweep.csv); a shared stage's error is
/// shared by every case that needs the stage.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum CaseError {
    /// The track stage (FE track, modes) of the case's group.
    #[error("track: {}", chain(.0.as_ref()))]
    Track(Arc<SimulationError>),
    /// The geometry stage of the case's geometry key.
    #[error("geometry: {}", chain(.0.as_ref()))]
    Geometry(Arc<SimulationError>),
    /// The noise stage of the case's noise key.
    #[error("{}", chain(.0.as_ref()))]
    Noise(Arc<NoiseError>),
    /// Preparing the case on the shared stages.
    #[error("{}", chain(.0.as_ref()))]
    Prepare(Arc<SimulationError>),
    /// Running and analysing the case.
    #[error("{}", chain(.0.as_ref()))]
    Run(Arc<RunError>),
    /// Writing the case's output set (`railimpact sweep --keep-cases`).
    #[error("writing {}: {message}", .path.display())]
    Write {
        /// The case's output directory.
        path: PathBuf,
        /// What went wrong, with its causes.
        message: String,
    },
}

/// The figures of each model of a run's results.
pub fn model_figures(results: &Results) -> Vec<ModelFigures> {
    results
        .models
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let passby = results.passby.as_ref();
            let model = passby.and_then(|p| p.model_levels().get(i));
            let baseline = passby.and_then(|p| p.baseline_levels().get(i));
            ModelFigures {
                model: m.model,
                metrics: m.metrics.clone(),
                overall_force_db: m.spectra.force.overall_db(),
                overall_acceleration_db: m.spectra.acceleration.overall_db(),
                track_lwa_db: m.noise.as_ref().map(|n| n.track_lwa_db()),
                sel_db: model.map(|l| l.sel_db),
                lafmax_db: model.map(|l| l.lafmax_db),
                baseline_sel_db: baseline.map(|l| l.sel_db),
                baseline_lafmax_db: baseline.map(|l| l.lafmax_db),
            }
        })
        .collect()
}

/// An error with its chain of causes on one line.
pub(crate) fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

/// The cases of one track key.
struct Group<'a> {
    cases: Vec<(&'a Case, Scenario)>,
    range_m: (f64, f64),
}

/// The cases to run, grouped by their track's key, with one scenario per geometry key and per
/// noise key (the stages they share).
struct Plan<'a> {
    groups: Vec<(String, Group<'a>)>,
    geometries: Vec<(String, Scenario)>,
    wheels: Vec<(String, Scenario)>,
    noise: Vec<(String, Scenario)>,
}

/// Group the cases `indices` of `sweep` by the stages they share.
fn plan<'a>(sweep: &'a Sweep, indices: &[usize]) -> Plan<'a> {
    let mut plan = Plan {
        groups: Vec::new(),
        geometries: Vec::new(),
        wheels: Vec::new(),
        noise: Vec::new(),
    };
    for &i in indices {
        let case = &sweep.cases[i];
        let scenario = case.scenario.clone();
        let g = geometry_key(&scenario);
        if !plan.geometries.iter().any(|(k, _)| *k == g) {
            plan.geometries.push((g, scenario.clone()));
        }
        // The rolling-noise baseline's geometry (the smooth wheel) is shared as well.
        if scenario.noise.enabled && scenario.noise.baseline {
            let b = baseline_scenario(&scenario);
            let g = geometry_key(&b);
            if !plan.geometries.iter().any(|(k, _)| *k == g) {
                plan.geometries.push((g, b));
            }
        }
        let w = wheel_key(&scenario);
        if !plan.wheels.iter().any(|(k, _)| *k == w) {
            plan.wheels.push((w, scenario.clone()));
        }
        if scenario.noise.enabled {
            let k = noise_stage_key(&scenario);
            if !plan.noise.iter().any(|(n, _)| *n == k) {
                plan.noise.push((k, scenario.clone()));
            }
        }
        // The wheel's path does not depend on where the flat sits on the wheel.
        let range = path_range_m(&run_layout(&scenario, 0.0));
        let key = track_cache_key(&scenario);
        match plan.groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, group)) => {
                group.range_m = (group.range_m.0.min(range.0), group.range_m.1.max(range.1));
                group.cases.push((case, scenario));
            }
            None => plan.groups.push((
                key,
                Group {
                    cases: vec![(case, scenario)],
                    range_m: range,
                },
            )),
        }
    }
    plan
}

/// A wheel stage shared by the cases of one wheel key (`None`: the rigid wheel).
type SharedWheel = Result<Option<Arc<WheelStage>>, CaseError>;

/// The geometry, wheel and noise stages every case shares, by key, built in parallel.
struct SharedStages {
    geometries: HashMap<String, Result<Arc<GeometryStage>, CaseError>>,
    wheels: HashMap<String, SharedWheel>,
    noise: HashMap<String, Result<NoiseStage, CaseError>>,
}

impl SharedStages {
    fn build(plan_stages: PlanStages, cache: &ModalCache) -> Self {
        let PlanStages {
            geometries,
            wheels,
            noise,
        } = plan_stages;
        let wheels = wheels
            .into_par_iter()
            .map(|(key, s)| {
                let w = WheelStage::new(&s, cache)
                    .map(|w| w.map(Arc::new))
                    .map_err(|e| CaseError::Prepare(Arc::new(e)));
                (key, w)
            })
            .collect();
        let (geometries, noise) = rayon::join(
            || {
                geometries
                    .into_par_iter()
                    .map(|(key, s)| {
                        let g = GeometryStage::new(&s)
                            .map(Arc::new)
                            .map_err(|e| CaseError::Geometry(Arc::new(e)));
                        (key, g)
                    })
                    .collect()
            },
            || {
                noise
                    .into_par_iter()
                    .map(|(key, s)| {
                        let n = noise_stage(&s, cache).map_err(|e| CaseError::Noise(Arc::new(e)));
                        (key, n)
                    })
                    .collect()
            },
        );
        Self {
            geometries,
            wheels,
            noise,
        }
    }
}

/// The shared stages' scenarios of a [`Plan`], by key.
struct PlanStages {
    geometries: Vec<(String, Scenario)>,
    wheels: Vec<(String, Scenario)>,
    noise: Vec<(String, Scenario)>,
}

/// Run the cases `indices` of `sweep` in the current rayon pool, the modal bases cached as
/// `cache` says (once per track). `on_done` is called once per case as it finishes (from any
/// thread), with the full results when it succeeded.
pub fn run_cases(
    sweep: &Sweep,
    indices: &[usize],
    cache: &ModalCache,
    on_done: &(dyn Fn(&CaseOutcome, Option<&Results>) + Sync),
) {
    let options = RunOptions::new()
        .with_models(sweep.models.iter().copied())
        .with_modal_cache(cache.clone());
    let plan = plan(sweep, indices);
    let stages = PlanStages {
        geometries: plan.geometries,
        wheels: plan.wheels,
        noise: plan.noise,
    };
    let shared = SharedStages::build(stages, cache);
    plan.groups.into_par_iter().for_each(|(_, group)| {
        run_group(group, &shared, &options, on_done);
    });
}

/// Build the track stage of `group` and its residual-flexibility path, then run its cases in
/// parallel; a failed track stage fails every case of the group.
fn run_group(
    group: Group,
    shared: &SharedStages,
    options: &RunOptions,
    on_done: &(dyn Fn(&CaseOutcome, Option<&Results>) + Sync),
) {
    let t = Instant::now();
    let track = TrackStage::new(&group.cases[0].1, &options.modal_cache).map(Arc::new);
    let track_s = t.elapsed().as_secs_f64();
    let track = match track {
        Ok(t) => t,
        Err(e) => {
            let error = CaseError::Track(Arc::new(e));
            for (case, _) in &group.cases {
                let outcome = CaseOutcome {
                    index: case.index,
                    result: Err(error.clone()),
                    wall_s: track_s,
                };
                on_done(&outcome, None);
            }
            return;
        }
    };
    let path = track.path(group.range_m.0, group.range_m.1);
    // Longest first, handed out one at a time as workers become free (a shared queue, not
    // rayon's halving split): the cases still running at the end are the shortest, so both
    // cores stay busy to the end. Which worker runs a case does not change its numbers.
    let mut cases = group.cases;
    cases.sort_by(|a, b| case_cost(&b.1).total_cmp(&case_cost(&a.1)));
    cases.into_iter().par_bridge().for_each(|(case, scenario)| {
        let t = Instant::now();
        let run = run_case(scenario, &track, (&path, group.range_m), shared, options);
        let wall_s = t.elapsed().as_secs_f64();
        let (result, full) = match run {
            Ok(results) => (Ok(model_figures(&results)), Some(results)),
            Err(e) => (Err(e), None),
        };
        let outcome = CaseOutcome {
            index: case.index,
            result,
            wall_s,
        };
        on_done(&outcome, full.as_ref());
    });
}

/// The relative cost of a case for the order of the queue: its time steps, twice with the
/// rolling-noise baseline (one more time loop per model).
fn case_cost(scenario: &Scenario) -> f64 {
    let loops = if scenario.noise.enabled && scenario.noise.baseline {
        2.0
    } else {
        1.0
    };
    loops * scenario.time_steps_estimate()
}

/// One case on its shared stages: the track stage and path of its group, its geometry and
/// (with `[noise]`) noise stage.
fn run_case(
    scenario: Scenario,
    track: &Arc<TrackStage>,
    (path, range_m): (&TrackPath, (f64, f64)),
    shared: &SharedStages,
    options: &RunOptions,
) -> Result<Results, CaseError> {
    let geometry = match &shared.geometries[&geometry_key(&scenario)] {
        Ok(g) => Arc::clone(g),
        Err(e) => return Err(e.clone()),
    };
    let wheel = match &shared.wheels[&wheel_key(&scenario)] {
        Ok(w) => w.clone(),
        Err(e) => return Err(e.clone()),
    };
    let noise = scenario
        .noise
        .enabled
        .then(|| &shared.noise[&noise_stage_key(&scenario)]);
    let baseline_geometry = (scenario.noise.enabled && scenario.noise.baseline)
        .then(|| {
            shared
                .geometries
                .get(&geometry_key(&baseline_scenario(&scenario)))
        })
        .flatten();
    let mut p = Prepared::with_stages(scenario, Arc::clone(track), geometry, wheel)
        .map_err(|e| CaseError::Prepare(Arc::new(e)))?;
    // A baseline geometry that failed is left to the run, which reports it as the baseline's.
    if let Some(Ok(g)) = baseline_geometry {
        p = p
            .with_baseline_geometry(Arc::clone(g))
            .map_err(|e| CaseError::Prepare(Arc::new(e)))?;
    }
    let noise = noise
        .map(|n| n.as_ref().map_err(Clone::clone))
        .transpose()?;
    match noise {
        None => p.run_on(path, range_m, options, &|_, _| {}),
        Some(stage) => p.run_on_sharing_noise(path, range_m, stage, options, &|_, _| {}),
    }
    .map_err(|e| CaseError::Run(Arc::new(e)))
}
