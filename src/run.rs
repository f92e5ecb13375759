//! The library's file-free entry point: a [`Scenario`] in, every result of the run out.
//!
//! [`run`] prepares the track, its modes, the geometry and the Hertz input
//! ([`Prepared::new`]), runs the requested contact models ([`Prepared::simulate`]) and
//! analyses their histories: the time-domain metrics, the eq. 14 force check and the
//! one-third-octave spectra of contact force and rail acceleration over the analysis window
//! (one wheel revolution), optionally compared with a measured spectrum; with `[noise]`, the
//! sound power and the equivalent roughness of every model and of its rolling-noise baseline
//! (the same run without the flat, beside it; docs/roughness.md). [`Prepared::run`] does
//! the same on a prepared scenario, with a progress callback, for callers that reuse the
//! preparation (e.g. a sweep sharing one track stage). Nothing here writes a file, and the only
//! files read are those the scenario names (a measured map, a roughness spectrum) and, when
//! [`RunOptions::modal_cache`] allows it (not by default), the cache (the modal bases, the
//! wheel's radiation, the noise stage: `crate::disk_cache`): the command line writes every
//! output file from [`Results`].

mod specs;

pub use specs::{noise_params, noise_spec, noise_stage, noise_stage_key, passby_params};

use crate::Scenario;
use crate::interaction::{History, RunMetrics, TrackPath, Wheel, eq14_force_n};
use crate::kinematics::RunLayout;
use crate::noise::equivalent_roughness::{
    ContactReceptances, RoughnessBands, rigid_wheel_receptance, roughness_bands,
};
use crate::noise::wheel_power::{WheelPowerInputs, wheel_band_power, wheel_radiation};
use crate::noise::{MIN_FIELD_END_DROP_DB, NoiseError, NoiseParams, NoiseResults, NoiseStage};
use crate::passby::track::{EmissionWindow, PassByCase};
use crate::passby::{PassByError, PassByParams, PassByResults, track_pass_by};
use crate::scenario::{ScenarioWarning, SignalConfig};
use crate::signal::{
    AnalysisWindow, MeasuredComparison, MeasuredSpectrum, ModelHistory, ModelSpectra, SignalError,
    analyse_model,
};
use crate::simulation::{ContactModel, Prepared, SimulationError, StageTimings};
use crate::track::{CacheStatus, ModalCache};
use crate::wheel::WheelMode;
use crate::wheel::radiation::WheelRadiation;
use rayon::prelude::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// What to run and how to analyse it (everything the scenario file does not hold). Build it
/// from [`RunOptions::new`] (or `default()`, the same) and the `with_*` methods:
///
/// ```
/// use railimpact::RunOptions;
/// use railimpact::simulation::ContactModel;
/// let options = RunOptions::new()
///     .with_models([ContactModel::NonHertz])
///     .with_force_reference_n(1e-6);
/// assert_eq!(options.models, [ContactModel::NonHertz]);
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct RunOptions {
    /// Contact models to run, in this order (default: Hertz, then non-Hertz).
    pub models: Vec<ContactModel>,
    /// A measured rail-acceleration spectrum to compare the predictions with.
    pub measured: Option<MeasuredSpectrum>,
    /// Force reference in N for the force levels, overriding `signal.force_reference_n`
    /// (e.g. 1e-6 N for ISO 1683).
    pub force_reference_n: Option<f64>,
    /// Where the modal bases, the wheel's radiation and the noise stage may be cached
    /// (`crate::disk_cache`): [`ModalCache::Off`] by default (the run reads and writes no
    /// file); [`ModalCache::FromScenario`] as the command line (the scenario's
    /// `modes.cache` and `modes.cache_dir`, else the user's cache directory), or
    /// [`ModalCache::Dir`].
    pub modal_cache: ModalCache,
    /// Set this flag (from another thread, a signal handler, ...) to stop the run: every
    /// time loop stops at its next step and the run returns an error whose cause is
    /// [`crate::interaction::InteractionError::Cancelled`] ([`RunError::is_cancelled`]).
    pub cancel: Option<CancelFlag>,
}

/// A shared flag that stops a run once set ([`RunOptions::cancel`]); equal when it is the
/// same flag.
#[derive(Debug, Clone, Default)]
pub struct CancelFlag(pub Arc<AtomicBool>);

impl CancelFlag {
    /// A new, unset flag.
    pub fn new() -> Self {
        Self::default()
    }

    /// Ask the run to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether a stop was asked for.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

impl PartialEq for CancelFlag {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            models: vec![ContactModel::Hertz, ContactModel::NonHertz],
            measured: None,
            force_reference_n: None,
            modal_cache: ModalCache::Off,
            cancel: None,
        }
    }
}

/// A run option that cannot be used ([`RunOptions::signal_config`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OptionError {
    /// [`RunOptions::models`] is empty.
    #[error("no contact model to run")]
    NoModel,
    /// A model is listed twice, or more than the two models are listed.
    #[error("each contact model may be run once (hertz, nonhertz or both)")]
    RepeatedModel,
    /// [`RunOptions::force_reference_n`] is not a finite force > 0.
    #[error("force reference {0} N: expected a finite reference force > 0 in N (1 or 1e-6)")]
    ForceReference(f64),
}

impl RunOptions {
    /// The default options: both contact models (Hertz first), no measured spectrum, the
    /// scenario's force reference, no modal cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// Run these contact models, in this order.
    pub fn with_models(mut self, models: impl IntoIterator<Item = ContactModel>) -> Self {
        self.models = models.into_iter().collect();
        self
    }

    /// Compare the predicted rail acceleration with this measured spectrum.
    pub fn with_measured(mut self, measured: MeasuredSpectrum) -> Self {
        self.measured = Some(measured);
        self
    }

    /// Force reference in N of the force levels, instead of `signal.force_reference_n`.
    pub fn with_force_reference_n(mut self, reference_n: f64) -> Self {
        self.force_reference_n = Some(reference_n);
        self
    }

    /// Cache the modal basis as `cache` says.
    pub fn with_modal_cache(mut self, cache: ModalCache) -> Self {
        self.modal_cache = cache;
        self
    }

    /// Stop the run when `flag` is set ([`RunOptions::cancel`]).
    pub fn with_cancel(mut self, flag: CancelFlag) -> Self {
        self.cancel = Some(flag);
        self
    }

    /// The scenario's signal settings with the options applied; refuses options that make no
    /// sense (no model, a model twice, a force reference that is not finite and positive).
    pub fn signal_config(&self, scenario: &Scenario) -> Result<SignalConfig, OptionError> {
        if self.models.is_empty() {
            return Err(OptionError::NoModel);
        }
        if self.models.len() == 2 && self.models[0] == self.models[1] || self.models.len() > 2 {
            return Err(OptionError::RepeatedModel);
        }
        let mut c = scenario.signal.clone();
        if let Some(r) = self.force_reference_n {
            if !(r.is_finite() && r > 0.0) {
                return Err(OptionError::ForceReference(r));
            }
            c.force_reference_n = r;
        }
        Ok(c)
    }
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// Preparing or running the simulation.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// The spectral analysis of one model's histories.
    #[error("spectra of the {model} model")]
    Spectra {
        /// Which model.
        model: &'static str,
        /// The cause.
        source: SignalError,
    },
    /// The analysis window of the layout.
    #[error("analysis window")]
    Window(#[source] SignalError),
    /// The comparison with the measured spectrum.
    #[error("comparison with the measured spectrum")]
    Measured(#[source] SignalError),
    /// A run option is not admissible.
    #[error(transparent)]
    Option(#[from] OptionError),
    /// A shared noise stage ([`Prepared::run_on_sharing_noise`]) was built for another
    /// scenario.
    #[error("the shared noise stage was built for other noise parameters")]
    NoiseStageMismatch,
    /// The vibration field or the sound power.
    #[error(transparent)]
    Noise(#[from] NoiseError),
    /// Preparing or running the rolling-noise baseline (`noise.baseline`).
    #[error("rolling-noise baseline (noise.baseline: the run without the flat)")]
    Baseline(#[source] SimulationError),
    /// The pass-by levels at the microphone.
    #[error("pass-by: {0}")]
    PassBy(#[from] PassByError),
}

impl RunError {
    /// Whether the run stopped because its [`RunOptions::cancel`] flag was set.
    pub fn is_cancelled(&self) -> bool {
        use crate::interaction::InteractionError::Cancelled;
        matches!(
            self,
            Self::Simulation(SimulationError::Interaction {
                source: Cancelled { .. },
                ..
            }) | Self::Baseline(SimulationError::Interaction {
                source: Cancelled { .. },
                ..
            })
        )
    }
}

/// Everything one contact model's run produced.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct ModelResults {
    /// The contact model.
    pub model: ContactModel,
    /// Time histories over the output window.
    pub history: History,
    /// The contact force recovered from the wheel's motion, paper eq. 14:
    /// F = F0 - M_w d²z_w/dt² (central difference), in N, one value per sample.
    pub eq14_force_n: Vec<f64>,
    /// Largest |eq. 14 force - contact-law force| where the wheel is in contact at a sample
    /// and both its neighbours, in N: a check of the time integration.
    pub eq14_max_difference_n: f64,
    /// Contact-law evaluations per time step (incl. run-in).
    pub law_evaluations_per_step: f64,
    /// Non-Hertz contact solves repeated on the lattice refined at a kink of h (a fresh
    /// flat's edge), incl. run-in; 0 for Hertz.
    pub kink_refined_solves: usize,
    /// Headline figures (peak force, loss of contact, peak acceleration, ...).
    pub metrics: RunMetrics,
    /// One-third-octave spectra of contact force and rail acceleration over the window.
    pub spectra: ModelSpectra,
    /// Vibration field and sound power of the rail and half sleepers (`noise.enabled`).
    pub noise: Option<NoiseResults>,
    /// Equivalent roughness F (alpha_R + alpha_W + alpha_C) of the contact force over the
    /// analysis window, in the noise bands (`noise.enabled`;
    /// [`crate::noise::equivalent_roughness`]).
    pub equivalent_roughness: Option<RoughnessBands>,
}

/// The rail roughness of a run (`noise.roughness`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct RoughnessRunInfo {
    /// `noise.roughness` as given: `iso3095` or the spectrum file.
    pub source: String,
    /// `noise.roughness_seed`.
    pub seed: u64,
    /// Length of the realised profile, m.
    pub profile_length_m: f64,
    /// Sample spacing of the profile, m (the wheel's travel per time step).
    pub profile_step_m: f64,
    /// Centre wavelengths of the spectrum left out of the profile (longer than it, or above
    /// the highest analysed band at the speed), m.
    pub omitted_wavelength_m: Vec<f64>,
    /// The roughness the wheel met over the analysis window, in the noise bands (with
    /// `noise.enabled`): the same for every model and for the baseline.
    pub realised: Option<RoughnessBands>,
}

/// How the noise stage was computed (the same for every model).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct NoiseRunInfo {
    /// The parameters used.
    pub params: NoiseParams,
    /// Length in m of the track the field was computed on.
    pub field_track_length_m: f64,
    /// Its DOFs.
    pub field_track_dofs: usize,
    /// Number of FE solves (frequencies).
    pub solve_frequencies: usize,
}

/// The flexible wheel of a run ([`Results::wheel`]): its modes in the time loop and where its
/// modal basis came from.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct WheelRunInfo {
    /// Mass of the FE wheel (its cross-section revolved), kg; the rigid-body mass of the loop
    /// is `vehicle.wheel_mass_kg`.
    pub mass_kg: f64,
    /// The modes of the wheel's basis ([`crate::wheel::WheelModalBasis::modes`]).
    pub modes: Vec<WheelMode>,
    /// For each state of the time loop ([`crate::interaction::History::wheel_modal_velocity`]),
    /// the index in [`WheelRunInfo::modes`] of its mode (a cos and a sin state per mode with
    /// n >= 1; modes without participation at the contact have none).
    pub state_mode: Vec<usize>,
    /// Where the modal basis came from.
    pub cache: CacheStatus,
}

impl WheelRunInfo {
    /// The rms modal velocity of each mode of [`WheelRunInfo::modes`] in `history` (the root
    /// of the summed mean squares of its states' q' over the window), sqrt(kg) m/s; zero for
    /// modes without states.
    pub fn modal_velocity_rms(&self, history: &History) -> Vec<f64> {
        let mut ms = vec![0.0; self.modes.len()];
        for (&mode, series) in self.state_mode.iter().zip(&history.wheel_modal_velocity) {
            if !series.is_empty() {
                ms[mode] += series.iter().map(|v| v * v).sum::<f64>() / series.len() as f64;
            }
        }
        ms.iter().map(|m| m.sqrt()).collect()
    }
}

/// Everything a run produced, file-free.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Results {
    /// The scenario that was run (defaults filled in).
    pub scenario: Scenario,
    /// Where and when the run happened.
    pub layout: RunLayout,
    /// The analysis window (whole wheel revolutions).
    pub window: AnalysisWindow,
    /// The signal settings used (the scenario's, with the options applied).
    pub signal: SignalConfig,
    /// One entry per model, in the order of [`RunOptions::models`].
    pub models: Vec<ModelResults>,
    /// The rolling-noise baseline of each model, in the same order (`noise.baseline`): the
    /// same track and roughness without the measured map and the theoretical flats. Empty
    /// when the baseline is off.
    pub baseline: Vec<ModelResults>,
    /// The comparison with a measured spectrum, when one was given.
    pub comparison: Option<MeasuredComparison>,
    /// Wall-clock seconds per stage.
    pub timings: StageTimings,
    /// Degrees of freedom of the FE track.
    pub track_dofs: usize,
    /// Complex modes of the modal basis.
    pub modes: usize,
    /// Where the modal basis came from.
    pub cache: CacheStatus,
    /// Where the flexible wheel's radiation (docs/wheel-noise.md) came from; `None` for the
    /// rigid wheel or without the noise stage. Its time is part of the noise stage's.
    pub wheel_radiation_cache: Option<CacheStatus>,
    /// Where the noise stage (the field track's transfer, [`NoiseStage`]) came from; `None`
    /// without the noise stage. A stage shared by several runs
    /// ([`Prepared::run_on_sharing_noise`]) reports how it was obtained.
    pub noise_stage_cache: Option<CacheStatus>,
    /// Valid but doubtful combinations of keys (docs/scenario.md, "Consistency rules").
    pub warnings: Vec<ScenarioWarning>,
    /// The noise stage's settings, when it ran.
    pub noise: Option<NoiseRunInfo>,
    /// The pass-by at the microphone of every model and baseline (with the noise stage).
    pub passby: Option<PassByResults>,
    /// The rail roughness, when there is one.
    pub roughness: Option<RoughnessRunInfo>,
    /// The flexible wheel (`[wheel] model = "flexible"`), `None` for the rigid wheel.
    pub wheel: Option<WheelRunInfo>,
}

impl Results {
    /// What the run itself found doubtful: an incomplete vibration field (the rail velocity
    /// level falls less than [`MIN_FIELD_END_DROP_DB`] before the field track's absorbing
    /// zones; the field track's length follows from the track keys and the 80 m minimum of
    /// the noise stage). The scenario's own warnings are [`Results::warnings`].
    pub fn field_warnings(&self) -> Vec<ScenarioWarning> {
        self.models
            .iter()
            .filter_map(|m| {
                let r = m.noise.as_ref()?;
                (!r.field_complete()).then(|| ScenarioWarning {
                    keys: vec![
                        "mesh.bays".into(),
                        "mesh.absorbing_length_m".into(),
                        "noise.band_min_hz".into(),
                    ],
                    message: format!(
                        "{}: the rail velocity level falls only {:.1} dB (band {} Hz) before \
                         the field track's absorbing zones, less than {MIN_FIELD_END_DROP_DB} \
                         dB: the sound power misses what a longer track would radiate",
                        m.model.name(),
                        r.field_end_drop_db,
                        r.field_end_drop_band_hz
                    ),
                })
            })
            .collect()
    }

    /// The results of `model`, if it was run.
    pub fn model(&self, model: ContactModel) -> Option<&ModelResults> {
        self.models.iter().find(|m| m.model == model)
    }

    /// The pass-by of the models and their baseline at the microphone of `params`
    /// (docs/passby.md); `None` when the noise stage did not run. [`run`] calls it with
    /// [`passby_params`]; other settings (time step, range) serve studies and
    /// convergence checks.
    pub fn pass_by(&self, params: &PassByParams) -> Result<Option<PassByResults>, RunError> {
        let cases = |list| passby_cases(list, &self.window);
        let (Some(model_cases), Some(baseline_cases)) =
            (cases(&self.models)?, cases(&self.baseline)?)
        else {
            return Ok(None);
        };
        if model_cases.is_empty() {
            return Ok(None);
        }
        let layout = &self.layout;
        let emission = EmissionWindow {
            period_s: self.window.end_s - self.window.start_s,
            impact_time_s: (layout.impact_x_m - layout.window_start_x_m) / layout.speed_m_s,
        };
        Ok(Some(track_pass_by(
            params,
            &model_cases,
            &baseline_cases,
            emission,
        )?))
    }
}

/// The signals of a time-loop history, for the spectral analysis (which knows nothing of the
/// time loop).
impl<'a> From<&'a History> for ModelHistory<'a> {
    fn from(h: &'a History) -> Self {
        Self {
            model: &h.model,
            time_s: &h.time_s,
            wheel_position_m: &h.wheel_position_m,
            contact_force_n: &h.contact_force_n,
            rail_acceleration_m_s2: &h.rail_acceleration_m_s2,
        }
    }
}

/// Run `scenario` with `options`: prepare, simulate every requested model (in parallel when
/// two), analyse. The options and the scenario ([`Scenario::validate`]) are checked before any
/// work; the modal bases and the noise stage are cached as [`RunOptions::modal_cache`] says
/// (by default they are computed and no file is touched).
pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<Results, RunError> {
    options.signal_config(scenario)?;
    PreparedRun::new(scenario.clone(), options)?.run(&|_, _| {})
}

/// A scenario prepared for one run with `options` ([`Prepared::new`]) whose noise-side stages
/// were computed during the preparation, beside the modal bases: with `[noise]` enabled the
/// noise stage (it needs neither basis: from the start) and the flexible wheel's radiation
/// (as soon as the wheel's basis exists). The time loops then have the pool to themselves.
/// [`PreparedRun::run`] gives the results of [`Prepared::run`] bit for bit (the same
/// computations, only scheduled earlier): [`run`] and the command line's cold run use it.
pub struct PreparedRun {
    prepared: Prepared,
    options: RunOptions,
    noise: EarlyNoise,
}

/// The noise stage and the wheel's radiation computed with the preparation, and their times
/// in s.
struct EarlyNoise {
    stage: Option<NoiseStage>,
    stage_s: f64,
    radiation: Option<(WheelRadiation, CacheStatus)>,
    radiation_s: f64,
}

impl EarlyNoise {
    /// Both stages, as computed before the run.
    fn precomputed(&self) -> Precomputed<'_> {
        Precomputed {
            stage: Some(Ready {
                value: self.stage.as_ref(),
                seconds: self.stage_s,
            }),
            radiation: Some(Ready {
                value: self.radiation.as_ref(),
                seconds: self.radiation_s,
            }),
        }
    }
}

/// A noise-side stage computed before a run's time loops: its value (`None` where the run
/// has none: noise off, a rigid wheel) and the seconds it took (0 when shared).
struct Ready<'a, T> {
    value: Option<&'a T>,
    seconds: f64,
}

/// What a run is handed instead of computing it beside its time loops: the noise stage (a
/// sweep's shared one, or [`PreparedRun`]'s) and the wheel's radiation ([`PreparedRun`]'s).
/// A stage that is `None` here is computed by the run itself.
#[derive(Default)]
struct Precomputed<'a> {
    stage: Option<Ready<'a, NoiseStage>>,
    radiation: Option<Ready<'a, (WheelRadiation, CacheStatus)>>,
}

impl PreparedRun {
    /// Prepare `scenario` for a run with `options` (the modal cache, the models) and compute
    /// its noise stage and the wheel's radiation beside the bases
    /// ([`Prepared::new_beside`]). The errors are those of [`Prepared::new`] first, then
    /// those of the noise stage and of the radiation (each naming its stage), before any
    /// time loop.
    pub fn new(scenario: Scenario, options: &RunOptions) -> Result<Self, RunError> {
        // The jobs read the scenario only after the preparation's checks passed.
        let s = scenario.clone();
        let cache = &options.modal_cache;
        let (prepared, (radiation, radiation_s), (stage, stage_s)) = Prepared::new_beside(
            scenario,
            cache,
            |wheel| {
                let t = Instant::now();
                let dir = cache.directory(&s.modes);
                let radiation = wheel
                    .filter(|_| s.noise.enabled)
                    .map(|w| wheel_radiation(w.basis(), &noise_params(&s), dir.as_deref()))
                    .transpose();
                (radiation, t.elapsed().as_secs_f64())
            },
            || {
                let t = Instant::now();
                let stage = s.noise.enabled.then(|| noise_stage(&s, cache)).transpose();
                (stage, t.elapsed().as_secs_f64())
            },
        )?;
        Ok(Self {
            prepared,
            options: options.clone(),
            noise: EarlyNoise {
                stage: stage?,
                stage_s,
                radiation: radiation?,
                radiation_s,
            },
        })
    }

    /// The preparation (layout, warnings, stages).
    pub fn prepared(&self) -> &Prepared {
        &self.prepared
    }

    /// Run and analyse the models of the options given to [`PreparedRun::new`];
    /// `progress(model, step)` is called as the time loops advance. The results are those of
    /// [`Prepared::run`] with the same options, bit for bit.
    pub fn run(
        &self,
        progress: &(dyn Fn(ContactModel, usize) + Sync),
    ) -> Result<Results, RunError> {
        self.prepared
            .run_with(&self.options, None, self.noise.precomputed(), progress)
    }
}

/// The pass-by cases of `list` (force over `window`), or `None` when a model has no noise
/// results.
fn passby_cases<'a>(
    list: &'a [ModelResults],
    window: &AnalysisWindow,
) -> Result<Option<Vec<PassByCase<'a>>>, RunError> {
    list.iter()
        .map(|m| {
            let Some(noise) = m.noise.as_ref() else {
                return Ok(None);
            };
            let (range, rate) = window.select(&m.history.time_s).map_err(RunError::Window)?;
            Ok(Some(PassByCase {
                noise,
                force_n: &m.history.contact_force_n[range],
                sample_rate_hz: rate,
            }))
        })
        .collect()
}

/// Largest |eq. 14 - law| over samples where the force is positive at the sample and both
/// neighbours (the central difference is meaningful there).
fn eq14_difference(eq14: &[f64], hist: &History) -> f64 {
    let f = &hist.contact_force_n;
    (1..f.len().saturating_sub(1))
        .filter(|&n| f[n - 1] > 0.0 && f[n] > 0.0 && f[n + 1] > 0.0)
        .map(|n| (eq14[n] - f[n]).abs())
        .fold(0.0, f64::max)
}

impl Prepared {
    /// Run and analyse the models of `options` on this preparation; `progress(model, step)` is
    /// called as the time loops advance. Each run builds fresh contact laws, so the answer
    /// does not depend on earlier runs.
    pub fn run(
        &self,
        options: &RunOptions,
        progress: &(dyn Fn(ContactModel, usize) + Sync),
    ) -> Result<Results, RunError> {
        self.run_with(options, None, Precomputed::default(), progress)
    }

    /// [`Prepared::run`] on a residual-flexibility path built before over a range
    /// ([`Prepared::simulate_on`]): the same results, bit for bit.
    pub fn run_on(
        &self,
        path: &TrackPath,
        path_range_m: (f64, f64),
        options: &RunOptions,
        progress: &(dyn Fn(ContactModel, usize) + Sync),
    ) -> Result<Results, RunError> {
        self.run_with(
            options,
            Some((path, path_range_m)),
            Precomputed::default(),
            progress,
        )
    }

    /// [`Prepared::run_on`] with a noise stage built before and shared by several runs:
    /// `noise` must be built from this run's [`noise_spec`] (the spec is checked: a stage of
    /// another track, other noise parameters or another wheel path is refused,
    /// [`RunError::NoiseStageMismatch`]). The results are those of
    /// [`Prepared::run_on`], bit for bit: the stage is a function of the keyed sections only
    /// (not of the speed, the wheel, the flat or the contact force). Without `[noise]
    /// enabled` the stage is not used.
    pub fn run_on_sharing_noise(
        &self,
        path: &TrackPath,
        path_range_m: (f64, f64),
        noise: &NoiseStage,
        options: &RunOptions,
        progress: &(dyn Fn(ContactModel, usize) + Sync),
    ) -> Result<Results, RunError> {
        if self.scenario().noise.enabled && *noise.spec() != noise_spec(self.scenario()) {
            return Err(RunError::NoiseStageMismatch);
        }
        let stage = Ready {
            value: self.scenario().noise.enabled.then_some(noise),
            seconds: 0.0,
        };
        let precomputed = Precomputed {
            stage: Some(stage),
            radiation: None,
        };
        self.run_with(options, Some((path, path_range_m)), precomputed, progress)
    }

    fn run_with(
        &self,
        options: &RunOptions,
        path: Option<(&TrackPath, (f64, f64))>,
        precomputed: Precomputed<'_>,
        progress: &(dyn Fn(ContactModel, usize) + Sync),
    ) -> Result<Results, RunError> {
        let signal = options.signal_config(self.scenario())?;
        let window = self.analysis_window()?;
        // A measured spectrum must overlap the analysed bands: known before the simulation.
        if let Some(m) = &options.measured {
            m.check_overlap(signal.band_min_hz, signal.band_max_hz)
                .map_err(RunError::Measured)?;
        }
        let s = self.scenario();
        // The rolling-noise baseline's preparation (its own geometry on the shared track and
        // wheel stages) does not need the path: built beside it.
        let prepare_baseline = || {
            (s.noise.enabled && s.noise.baseline)
                .then(|| self.baseline())
                .transpose()
                .map_err(RunError::Baseline)
        };
        let own_path;
        let (path, range, path_s, baseline) = match path {
            Some((p, range)) => (p, range, 0.0, prepare_baseline()?),
            None => {
                let ((p, path_s), baseline) = rayon::join(
                    || {
                        let t = Instant::now();
                        let p = self.track_path();
                        (p, t.elapsed().as_secs_f64())
                    },
                    prepare_baseline,
                );
                own_path = p;
                (&own_path, self.path_range_m(), path_s, baseline?)
            }
        };
        let build_stage = s.noise.enabled && precomputed.stage.is_none();
        // With the noise stage and the radiation known before the loops, each history is
        // analysed as soon as its loop ends, beside the loops still running (the same
        // arithmetic: each analysis is serial and depends only on its history).
        let early = match (&precomputed.stage, &precomputed.radiation) {
            (Some(stage), Some(radiation)) => Some(Analysis::new(
                self,
                &window,
                &signal,
                stage.value,
                radiation.value.map(|(r, _)| r),
            )),
            _ => None,
        };
        let finish = |model: ContactModel, history: History| match &early {
            Some(analysis) => Finished::Analysed(Box::new(analysis.model(model, history))),
            None => Finished::History(Box::new(history)),
        };
        let sim = self.simulate_with_stages(
            path,
            range,
            &options.models,
            (build_stage, precomputed.radiation.is_none()),
            baseline.as_ref(),
            (progress, &finish),
            options,
        )?;
        let mut timings = sim.timings;
        timings.path_s = path_s;
        let (stage, stage_s) = match precomputed.stage {
            Some(r) => (r.value, r.seconds),
            None => (sim.noise_stage.as_ref(), sim.noise_stage_s),
        };
        let (radiation_entry, radiation_s) = match precomputed.radiation {
            Some(r) => (r.value, r.seconds),
            None => (sim.radiation.as_ref(), sim.radiation_s),
        };
        let t_noise = Instant::now();
        let radiation = radiation_entry.map(|(r, _)| r);
        let analysis = Analysis::new(self, &window, &signal, stage, radiation);
        // The analyses of the models and of their baselines are independent: all of them in
        // parallel (each one's arithmetic is serial, so the results do not depend on the
        // thread count), the first error in model order reported.
        let n_models = sim.histories.len();
        let mut analysed: Vec<Result<ModelResults, RunError>> = options
            .models
            .iter()
            .zip(sim.histories)
            .chain(options.models.iter().zip(sim.baseline_histories))
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|(&model, finished)| match finished {
                Finished::Analysed(result) => *result,
                Finished::History(history) => analysis.model(model, *history),
            })
            .collect();
        let baseline = analysed
            .split_off(n_models)
            .into_iter()
            .collect::<Result<Vec<_>, RunError>>();
        let models = analysed.into_iter().collect::<Result<Vec<_>, RunError>>()?;
        let baseline = baseline?;
        let roughness = self.roughness_info(stage, models.first(), &window)?;
        if stage.is_some() {
            timings.noise_s = stage_s + radiation_s + t_noise.elapsed().as_secs_f64();
        }
        let comparison = options
            .measured
            .as_ref()
            .map(|m| {
                let spectra: Vec<ModelSpectra> = models.iter().map(|r| r.spectra.clone()).collect();
                MeasuredComparison::new(m, &spectra)
            })
            .transpose()
            .map_err(RunError::Measured)?;
        let mut results = Results {
            scenario: s.clone(),
            layout: self.layout().clone(),
            window,
            signal,
            models,
            baseline,
            comparison,
            timings,
            track_dofs: self.track().n_dof(),
            modes: self.basis().n_modes(),
            cache: self.cache_status().clone(),
            warnings: self.warnings().to_vec(),
            noise: stage.map(|st| NoiseRunInfo {
                solve_frequencies: st.transfer.freqs_hz.len(),
                params: st.params().clone(),
                field_track_length_m: st.track_length_m,
                field_track_dofs: st.track_dofs,
            }),
            wheel_radiation_cache: radiation_entry.map(|(_, c)| c.clone()),
            noise_stage_cache: stage.map(|st| st.cache_status().clone()),
            roughness,
            passby: None,
            wheel: self.wheel_stage().map(|w| WheelRunInfo {
                mass_kg: w.basis().mass_kg(),
                modes: w.basis().modes().to_vec(),
                state_mode: self.wheel_modes().mode_of_state().to_vec(),
                cache: w.cache_status().clone(),
            }),
        };
        let t_passby = Instant::now();
        results.passby = results.pass_by(&passby_params(s))?;
        if results.passby.is_some() {
            results.timings.passby_s = t_passby.elapsed().as_secs_f64();
        }
        Ok(results)
    }

    /// The analysis window of the layout: whole wheel revolutions from the first step inside
    /// the output window.
    fn analysis_window(&self) -> Result<AnalysisWindow, RunError> {
        let layout = self.layout();
        AnalysisWindow::new(
            layout.time_s(layout.window_first_step),
            (layout.window_end_x_m - layout.window_start_x_m) / layout.speed_m_s,
        )
        .map_err(RunError::Window)
    }

    /// The time loops of `models` on `path`, and beside them (on the core the shorter model
    /// leaves free) the noise stage when `build_stage` (the field track's forced response does
    /// not depend on the contact force), the flexible wheel's radiation when `build_radiation` and
    /// `[noise]` is enabled, and the rolling-noise `baseline`'s loops when given
    /// (the same track stage, a smooth wheel, the same rail roughness: the same layout,
    /// spectrum and seed realise the same profile). Each loop's history goes to `finish` as
    /// soon as that loop ends, on its thread.
    #[allow(clippy::too_many_arguments)]
    fn simulate_with_stages(
        &self,
        path: &TrackPath,
        range: (f64, f64),
        models: &[ContactModel],
        (build_stage, build_radiation): (bool, bool),
        baseline: Option<&Prepared>,
        (progress, finish): (&(dyn Fn(ContactModel, usize) + Sync), &FinishLoop<'_>),
        options: &RunOptions,
    ) -> Result<Simulated, RunError> {
        let s = self.scenario();
        let cancel = options.cancel.as_ref().map(|c| c.0.as_ref());
        let (simulated, (stage, baseline_run)) = rayon::join(
            || self.simulate_then(path, range, models, progress, cancel, finish),
            || {
                rayon::join(
                    || {
                        let t = Instant::now();
                        let stage = build_stage
                            .then(|| noise_stage(s, &options.modal_cache))
                            .transpose();
                        let stage_s = t.elapsed().as_secs_f64();
                        // The flexible wheel's radiation (cached with its modal basis).
                        let t = Instant::now();
                        let dir = options.modal_cache.directory(&s.modes);
                        let radiation = self
                            .wheel_stage()
                            .filter(|_| s.noise.enabled && build_radiation)
                            .map(|w| wheel_radiation(w.basis(), &noise_params(s), dir.as_deref()))
                            .transpose();
                        ((stage, stage_s), (radiation, t.elapsed().as_secs_f64()))
                    },
                    || {
                        let t = Instant::now();
                        let out = baseline
                            .map(|b| {
                                b.simulate_then(path, range, models, &|_, _| {}, cancel, finish)
                            })
                            .transpose();
                        (out, t.elapsed().as_secs_f64())
                    },
                )
            },
        );
        let (histories, mut timings) = simulated?;
        let ((noise_stage, noise_stage_s), (radiation, radiation_s)) = stage;
        let noise_stage = noise_stage?;
        let radiation = radiation?;
        let (baseline_histories, baseline_s) = baseline_run;
        let baseline_histories = baseline_histories
            .map_err(RunError::Baseline)?
            .map(|(h, _)| h)
            .unwrap_or_default();
        if baseline.is_some() {
            timings.baseline_s = baseline_s;
        }
        Ok(Simulated {
            histories,
            timings,
            noise_stage,
            noise_stage_s,
            radiation,
            radiation_s,
            baseline_histories,
        })
    }

    /// The rail roughness of the run and the roughness the wheel met over the analysis window
    /// in the noise bands (with a noise stage; the same for every model, read along `model`'s
    /// path).
    fn roughness_info(
        &self,
        stage: Option<&NoiseStage>,
        model: Option<&ModelResults>,
        window: &AnalysisWindow,
    ) -> Result<Option<RoughnessRunInfo>, RunError> {
        let s = self.scenario();
        let Some(rail) = self.rail_roughness() else {
            return Ok(None);
        };
        let realised = match (stage, model) {
            (Some(st), Some(m)) => {
                let (range, rate) = window.select(&m.history.time_s).map_err(RunError::Window)?;
                let r: Vec<f64> = m.history.wheel_position_m[range]
                    .iter()
                    .map(|&x| rail.value_at(x))
                    .collect();
                Some(roughness_bands(&st.transfer.bands, &r, rate)?)
            }
            _ => None,
        };
        Ok(Some(RoughnessRunInfo {
            source: s.noise.roughness.trim().to_string(),
            seed: s.noise.roughness_seed,
            profile_length_m: rail.profile.roughness_m.len() as f64 * rail.profile.step_m,
            profile_step_m: rail.profile.step_m,
            omitted_wavelength_m: rail.profile.omitted_wavelength_m.clone(),
            realised,
        }))
    }
}

/// A model's history after its time loop: analysed there already, or still to analyse.
enum Finished {
    History(Box<History>),
    Analysed(Box<Result<ModelResults, RunError>>),
}

/// What a run does with a history when its time loop ends ([`Finished`]).
type FinishLoop<'a> = dyn Fn(ContactModel, History) -> Finished + Sync + 'a;

/// What the time loops of a run and the stages beside them produced.
struct Simulated {
    histories: Vec<Finished>,
    timings: StageTimings,
    noise_stage: Option<NoiseStage>,
    noise_stage_s: f64,
    /// The flexible wheel's radiation and where it came from (with the noise stage).
    radiation: Option<(WheelRadiation, CacheStatus)>,
    radiation_s: f64,
    baseline_histories: Vec<Finished>,
}

/// The analysis of one model's history: eq. 14, metrics, spectra and, with a noise stage, the
/// sound power and the equivalent roughness.
struct Analysis<'a> {
    prepared: &'a Prepared,
    wheel: Wheel,
    contact_stiffness_n_per_m: f64,
    window: &'a AnalysisWindow,
    signal: &'a SignalConfig,
    stage: Option<&'a NoiseStage>,
    radiation: Option<&'a WheelRadiation>,
}

impl<'a> Analysis<'a> {
    fn new(
        prepared: &'a Prepared,
        window: &'a AnalysisWindow,
        signal: &'a SignalConfig,
        stage: Option<&'a NoiseStage>,
        radiation: Option<&'a WheelRadiation>,
    ) -> Self {
        let wheel = crate::simulation::wheel(prepared.scenario());
        Self {
            prepared,
            contact_stiffness_n_per_m: prepared.hertz().stiffness_n_per_m(wheel.static_load_n),
            wheel,
            window,
            signal,
            stage,
            radiation,
        }
    }

    fn model(&self, model: ContactModel, history: History) -> Result<ModelResults, RunError> {
        let layout = self.prepared.layout();
        let eq14 = eq14_force_n(&self.wheel, &history, layout.time_step_s);
        let spectra = analyse_model(&ModelHistory::from(&history), self.window, self.signal)
            .map_err(|source| RunError::Spectra {
                model: model.name(),
                source,
            })?;
        let (noise, equivalent) = match self.stage {
            None => (None, None),
            Some(st) => {
                let (range, rate) = self
                    .window
                    .select(&history.time_s)
                    .map_err(RunError::Window)?;
                let force = &history.contact_force_n[range.clone()];
                let x = &history.wheel_position_m[range.clone()];
                let mass_kg = self.wheel.mass_kg;
                let wheel_receptance = move |f: f64| rigid_wheel_receptance(mass_kg, f);
                let contact = ContactReceptances {
                    wheel_m_per_n: &wheel_receptance,
                    wheel_deflection_m: (!history.wheel_deflection_m.is_empty())
                        .then(|| &history.wheel_deflection_m[range.clone()]),
                    contact_stiffness_n_per_m: self.contact_stiffness_n_per_m,
                };
                let mut noise = st.apply(force, x, rate)?;
                if let (Some(w), Some(rad)) = (self.prepared.wheel_stage(), self.radiation) {
                    let velocity: Vec<Vec<f64>> = history
                        .wheel_modal_velocity
                        .iter()
                        .map(|q| q[range.clone()].to_vec())
                        .collect();
                    noise.wheel = Some(wheel_band_power(&WheelPowerInputs {
                        basis: w.basis(),
                        radiation: rad,
                        modes: w.modes(),
                        velocity: &velocity,
                        wheel_position_m: x,
                        radius_m: self.prepared.scenario().vehicle.wheel_radius_m,
                        sample_rate_hz: rate,
                        bands: &noise.bands,
                    })?);
                }
                (
                    Some(noise),
                    Some(st.equivalent_roughness(&contact, force, x, rate)?),
                )
            }
        };
        let sleeper_spacing_m = self.prepared.scenario().support.sleeper_spacing_m;
        Ok(ModelResults {
            model,
            eq14_max_difference_n: eq14_difference(&eq14, &history),
            law_evaluations_per_step: history.law_evaluations as f64 / history.steps.max(1) as f64,
            kink_refined_solves: history.refined_solves,
            metrics: RunMetrics::new(&history, layout, sleeper_spacing_m),
            eq14_force_n: eq14,
            history,
            spectra,
            noise,
            equivalent_roughness: equivalent,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wheel::ModeFamily;

    fn mode(frequency_hz: f64, nodal_diameters: usize) -> WheelMode {
        WheelMode {
            frequency_hz,
            nodal_diameters,
            nodal_circles: 0,
            family: ModeFamily::Axial,
            energy_share: [0.0, 0.0, 1.0],
            contact_radial: 0.1,
            contact_axial: 0.1,
            modal_mass_radial_kg: 100.0,
            modal_mass_axial_kg: 100.0,
            damping_ratio: 1e-4,
        }
    }

    #[test]
    fn modal_velocity_rms_sums_the_members_of_each_mode() {
        // Mode 0 (n = 2): cos and sin members in quadrature at amplitude A, A cos and A sin:
        // mean squares A^2/2 each, rms A. Mode 1 (n = 0): one member, constant B: rms B.
        // Mode 2: no states (no participation at the contact): 0.
        let info = WheelRunInfo {
            mass_kg: 300.0,
            modes: vec![mode(400.0, 2), mode(900.0, 0), mode(1500.0, 3)],
            state_mode: vec![0, 0, 1],
            cache: CacheStatus::Disabled,
        };
        let (a, b) = (0.3, -0.02);
        let n = 64;
        let phase = |i: usize| 2.0 * std::f64::consts::PI * i as f64 / n as f64;
        let history = History {
            wheel_modal_velocity: vec![
                (0..n).map(|i| a * phase(i).cos()).collect(),
                (0..n).map(|i| a * phase(i).sin()).collect(),
                vec![b; n],
            ],
            ..History::default()
        };
        let rms = info.modal_velocity_rms(&history);
        assert!((rms[0] - a).abs() < 1e-15, "{}", rms[0]);
        assert!((rms[1] - b.abs()).abs() < 1e-15, "{}", rms[1]);
        assert_eq!(rms[2], 0.0);
    }
}
