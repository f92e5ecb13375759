//! `summary.json`: the headline figures of a run and how they were computed, as one
//! serde-serialisable value ([`Summary`]) built from the library's [`Results`] plus what the
//! caller adds (where the scenario came from, how long writing the outputs took).
//!
//! Layout: `scenario` (its origin), `warnings` (the scenario's and the run's own,
//! [`Results::field_warnings`]), `models.<model>` (the time-domain figures of
//! [`RunMetrics`], the spectral summary of [`ModelSpectralSummary`], the eq. 14 check, the
//! solver counts and, with `[noise]`, `noise`: sound power levels in dB(A) re 1e-12 W, the
//! radiation settings and `noise.passby`, levels at the microphone in dB re 20 uPa), `signal`
//! ([`SpectralAnalysisSummary`]), `measured_comparison`, `roughness`, `wheel` (the wheel model
//! and the flexible wheel's modes, whose rms modal velocities each model lists in
//! `models.<model>.wheel_modal_velocity_rms`), `timing` (seconds per
//! stage) and `run` (time step, window, track size, modal cache). Levels without energy are
//! written as JSON `null`. The command line writes it with [`Summary::to_json`]; the same call
//! on the same results gives the same text, byte for byte, timings aside.

use crate::Scenario;
use crate::interaction::RunMetrics;
use crate::noise::NoiseResults;
use crate::output::report::{ModelSpectralSummary, SpectralAnalysisSummary};
use crate::passby::{PassByLevels, PassByResults};
use crate::run::{ModelResults, NoiseRunInfo, Results, RoughnessRunInfo};
use crate::scenario::ScenarioWarning;
use crate::signal::MeasuredComparison;
use crate::simulation::StageTimings;
use serde::Serialize;
use std::collections::BTreeMap;

/// The file name of the summary in an output directory; written last, its presence marks a
/// complete output set.
pub const SUMMARY_FILE: &str = "summary.json";

/// One model's entry in summary.json.
#[derive(Debug, Serialize)]
struct ModelSummary {
    #[serde(flatten)]
    metrics: RunMetrics,
    #[serde(flatten)]
    spectra: ModelSpectralSummary,
    /// Largest |eq. 14 force - contact-law force| while in contact, N.
    eq14_max_difference_n: f64,
    /// Contact-law evaluations per time step (incl. run-in).
    law_evaluations_per_step: f64,
    /// Non-Hertz solves repeated on the lattice refined at a kink of h (incl. run-in).
    kink_refined_solves: usize,
    /// Sound power of one rail and its half sleepers (with `noise.enabled`).
    #[serde(skip_serializing_if = "Option::is_none")]
    noise: Option<NoiseSummary>,
    /// The flexible wheel's rms modal velocity over the window per mode of `wheel.modes`, in
    /// sqrt(kg) m/s (mass-normalised modes: the mode's kinetic energy is half its square).
    #[serde(skip_serializing_if = "Option::is_none")]
    wheel_modal_velocity_rms: Option<Vec<f64>>,
}

/// The rigid-wheel statement of the summary and the README.
pub const WHEEL_RADIATION_NOTE: &str = "not included: the rigid wheel's radiation is negligible \
     below ~2 kHz and its flexible modes, which dominate above, are not modelled";

/// The flexible wheel's statement of the summary.
pub const FLEXIBLE_WHEEL_RADIATION_NOTE: &str = "included: the flexible wheel's modes, \
     radiation by the axisymmetric BEM (axle left out), one wheel (docs/wheel-noise.md)";

/// `models.<model>.noise` in summary.json.
#[derive(Debug, Serialize)]
struct NoiseSummary {
    /// A-weighted rail sound power level over the noise bands, dB(A) re 1e-12 W.
    rail_lwa_db: f64,
    /// A-weighted sleeper sound power level, dB(A) re 1e-12 W.
    sleeper_lwa_db: f64,
    /// A-weighted track (rail + sleepers) sound power level, dB(A) re 1e-12 W.
    track_lwa_db: f64,
    /// Unweighted track sound power level over the noise bands, dB re 1e-12 W.
    track_lw_db: f64,
    /// Smallest fall of the rail velocity level before the absorbing zones, dB.
    field_end_drop_db: f64,
    /// The band of that smallest fall (nominal centre, Hz).
    field_end_drop_band_hz: f64,
    /// The rolling-noise baseline's A-weighted rail, sleeper and track sound power levels,
    /// dB(A) re 1e-12 W (with `noise.baseline`).
    #[serde(skip_serializing_if = "Option::is_none")]
    baseline_rail_lwa_db: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    baseline_sleeper_lwa_db: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    baseline_track_lwa_db: Option<f64>,
    /// track_lwa_db - baseline_track_lwa_db, dB.
    #[serde(skip_serializing_if = "Option::is_none")]
    delta_track_lwa_db: Option<f64>,
    /// The flexible wheel's A-weighted sound power level, dB(A) re 1e-12 W (absent for the
    /// rigid wheel), and its axial and radial parts (docs/wheel-noise.md).
    #[serde(skip_serializing_if = "Option::is_none")]
    wheel_lwa_db: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    wheel_axial_lwa_db: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    wheel_radial_lwa_db: Option<f64>,
    /// Wheel, rail and sleepers, dB(A) re 1e-12 W (flexible wheel only).
    #[serde(skip_serializing_if = "Option::is_none")]
    total_lwa_db: Option<f64>,
    /// The baseline's wheel and total, dB(A) re 1e-12 W, and total_lwa_db minus the
    /// baseline's, dB.
    #[serde(skip_serializing_if = "Option::is_none")]
    baseline_wheel_lwa_db: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    baseline_total_lwa_db: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    delta_total_lwa_db: Option<f64>,
    /// The radiation settings used.
    radiation: RadiationSummary,
    /// The pass-by at the microphone.
    #[serde(skip_serializing_if = "Option::is_none")]
    passby: Option<PassBySummary>,
}

/// `models.<model>.noise.passby` in summary.json: levels at the microphone, dB re 20 uPa
/// (A-weighted); the baseline's and the increases are null without a baseline. The keys
/// without a source prefix are the track's (rails and half sleepers); `wheel_*` and `total_*`
/// (wheel + track) are present with the flexible wheel only.
#[derive(Debug, Serialize)]
struct PassBySummary {
    /// Maximum of L_pAF(t), dB re 20 uPa.
    lafmax_db: f64,
    /// Sound exposure level L_AE, dB re (20 uPa)^2 s.
    sel_db: f64,
    /// L_Aeq over the pass-by time T_p = train_length_m / V, dB re 20 uPa.
    laeq_db: f64,
    baseline_lafmax_db: Option<f64>,
    baseline_sel_db: Option<f64>,
    /// L_AFmax - baseline L_AFmax, dB.
    delta_lafmax_db: Option<f64>,
    /// SEL - baseline SEL, dB.
    delta_sel_db: Option<f64>,
    /// The wheel's figures (near and far wheel), as the track's.
    #[serde(flatten)]
    wheel: Option<SourceFigures<WheelKeys>>,
    /// Wheel + track, as the track's.
    #[serde(flatten)]
    total: Option<SourceFigures<TotalKeys>>,
    /// How the pass-by was computed.
    settings: PassBySettings,
}

/// The prefix of one source's keys in [`PassBySummary`].
trait SourcePrefix {
    /// `wheel` or `total`.
    const NAME: &'static str;
}

/// `wheel_*` keys.
#[derive(Debug)]
struct WheelKeys;
impl SourcePrefix for WheelKeys {
    const NAME: &'static str = "wheel";
}

/// `total_*` keys.
#[derive(Debug)]
struct TotalKeys;
impl SourcePrefix for TotalKeys {
    const NAME: &'static str = "total";
}

/// One source's pass-by figures, serialised as `<source>_lafmax_db`, `<source>_sel_db`,
/// `<source>_laeq_db`, `baseline_<source>_lafmax_db`, `baseline_<source>_sel_db`,
/// `delta_<source>_lafmax_db`, `delta_<source>_sel_db` (dB; null without a baseline).
#[derive(Debug)]
struct SourceFigures<P> {
    lafmax_db: f64,
    sel_db: f64,
    laeq_db: f64,
    baseline: Option<(f64, f64)>,
    prefix: std::marker::PhantomData<P>,
}

impl<P> SourceFigures<P> {
    /// The figures of case `i` of `model` (and `baseline`), if there is one.
    fn of(
        model: &[PassByLevels],
        baseline: &[PassByLevels],
        i: usize,
        pass_time_s: f64,
    ) -> Option<Self> {
        let m = model.get(i)?;
        Some(Self {
            lafmax_db: m.lafmax_db,
            sel_db: m.sel_db,
            laeq_db: m.laeq_db(pass_time_s),
            baseline: baseline.get(i).map(|b| (b.lafmax_db, b.sel_db)),
            prefix: std::marker::PhantomData,
        })
    }
}

impl<P: SourcePrefix> Serialize for SourceFigures<P> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let n = P::NAME;
        let b = self.baseline;
        let mut map = serializer.serialize_map(Some(7))?;
        map.serialize_entry(&format!("{n}_lafmax_db"), &self.lafmax_db)?;
        map.serialize_entry(&format!("{n}_sel_db"), &self.sel_db)?;
        map.serialize_entry(&format!("{n}_laeq_db"), &self.laeq_db)?;
        map.serialize_entry(&format!("baseline_{n}_lafmax_db"), &b.map(|b| b.0))?;
        map.serialize_entry(&format!("baseline_{n}_sel_db"), &b.map(|b| b.1))?;
        map.serialize_entry(
            &format!("delta_{n}_lafmax_db"),
            &b.map(|b| self.lafmax_db - b.0),
        )?;
        map.serialize_entry(&format!("delta_{n}_sel_db"), &b.map(|b| self.sel_db - b.1))?;
        map.end()
    }
}

/// The settings behind `models.<model>.noise.passby`.
#[derive(Debug, Serialize)]
struct PassBySettings {
    receiver_distance_m: f64,
    rail_offset_m: f64,
    rail_distance_m: f64,
    height_m: f64,
    ground: &'static str,
    train_length_m: f64,
    pass_time_s: f64,
    start_time_s: f64,
    end_time_s: f64,
    time_step_s: f64,
    sources: usize,
    sources_used: usize,
    time_weighting: &'static str,
    /// `noise.far_side`: "none", "baseline" or "same".
    far_side: &'static str,
    /// Horizontal distance from the far rail and wheel to the microphone, m.
    far_rail_distance_m: f64,
    emission: &'static str,
    wheel_emission: &'static str,
}

impl PassBySummary {
    fn new(r: &PassByResults, i: usize, s: &Scenario) -> Option<Self> {
        let model = r.model_levels().get(i)?;
        let baseline = r.baseline_levels().get(i);
        let rec = &s.noise.receiver;
        let g = &r.passby.grid;
        let tp = r.params.pass_time_s();
        let wheel = SourceFigures::of(r.model_wheel_levels(), r.baseline_wheel_levels(), i, tp);
        Some(Self {
            lafmax_db: model.lafmax_db,
            sel_db: model.sel_db,
            laeq_db: model.laeq_db(tp),
            baseline_lafmax_db: baseline.map(|b| b.lafmax_db),
            baseline_sel_db: baseline.map(|b| b.sel_db),
            delta_lafmax_db: baseline.map(|b| model.lafmax_db - b.lafmax_db),
            delta_sel_db: baseline.map(|b| model.sel_db - b.sel_db),
            total: SourceFigures::of(r.model_total_levels(), r.baseline_total_levels(), i, tp),
            settings: PassBySettings {
                receiver_distance_m: rec.distance_m,
                rail_offset_m: rec.rail_offset_m,
                rail_distance_m: r.params.geometry.distance_m,
                height_m: rec.height_m,
                ground: rec.ground.name(),
                train_length_m: r.params.train_length_m,
                pass_time_s: tp,
                start_time_s: g.start_s,
                end_time_s: g.start_s + (g.samples.max(1) - 1) as f64 * g.step_s,
                time_step_s: g.step_s,
                sources: r.sources,
                sources_used: r.passby.sources_used,
                time_weighting: "F (0.125 s), IEC 61672-1",
                far_side: s.noise.far_side.name(),
                far_rail_distance_m: r.params.far_distance_m,
                emission: "rail samples and half sleepers moving with the wheel at rail-head \
                           height, omnidirectional, incoherent; emission envelope (F - mean F)^2 \
                           of the contact force, periodic over the analysis window",
                wheel_emission: if wheel.is_some() {
                    WHEEL_PASSBY_NOTE
                } else {
                    "not included (rigid wheel)"
                },
            },
            wheel,
        })
    }
}

/// `settings.wheel_emission` of the pass-by with the flexible wheel.
const WHEEL_PASSBY_NOTE: &str = "the wheel at its centre (its radius above the rail head), \
    moving with it: radial power omnidirectional, axial power a dipole 3 cos^2(theta) along the \
    axle, incoherent, image of the ground as the rail's; emission envelope the A-weighted \
    instantaneous power of its modes, periodic over the analysis window";

/// The settings behind `models.<model>.noise` (the `[noise]` section and the field track).
#[derive(Debug, Serialize)]
struct RadiationSummary {
    rail_radiation: &'static str,
    air_density_kg_m3: f64,
    sound_speed_m_s: f64,
    rail_radiating_width_m: f64,
    rail_equivalent_radius_m: f64,
    sleeper_radiating_area_m2: f64,
    band_min_hz: f64,
    band_max_hz: f64,
    load_position_m: f64,
    load_path_m: [f64; 2],
    load_node_spacing_m: f64,
    field_track_length_m: f64,
    field_track_dofs: usize,
    solve_frequencies: usize,
    power_reference_w: f64,
    levels: &'static str,
    wheel: &'static str,
}

impl NoiseSummary {
    fn new(
        r: &NoiseResults,
        baseline: Option<&NoiseResults>,
        info: &NoiseRunInfo,
        passby: Option<PassBySummary>,
    ) -> Self {
        let p = &info.params;
        Self {
            baseline_rail_lwa_db: baseline.map(NoiseResults::rail_lwa_db),
            baseline_sleeper_lwa_db: baseline.map(NoiseResults::sleeper_lwa_db),
            baseline_track_lwa_db: baseline.map(NoiseResults::track_lwa_db),
            delta_track_lwa_db: baseline.map(|b| r.track_lwa_db() - b.track_lwa_db()),
            wheel_lwa_db: r.wheel_lwa_db(),
            wheel_axial_lwa_db: r
                .wheel
                .as_ref()
                .map(|w| crate::noise::a_weighted_level_db(&w.bands, &w.axial_power_w)),
            wheel_radial_lwa_db: r
                .wheel
                .as_ref()
                .map(|w| crate::noise::a_weighted_level_db(&w.bands, &w.radial_power_w)),
            total_lwa_db: r.total_lwa_db(),
            baseline_wheel_lwa_db: baseline.and_then(NoiseResults::wheel_lwa_db),
            baseline_total_lwa_db: baseline.and_then(NoiseResults::total_lwa_db),
            delta_total_lwa_db: r
                .total_lwa_db()
                .zip(baseline.and_then(NoiseResults::total_lwa_db))
                .map(|(a, b)| a - b),
            rail_lwa_db: r.rail_lwa_db(),
            sleeper_lwa_db: r.sleeper_lwa_db(),
            track_lwa_db: r.track_lwa_db(),
            track_lw_db: r.track_lw_db(),
            field_end_drop_db: r.field_end_drop_db,
            field_end_drop_band_hz: r.field_end_drop_band_hz,
            radiation: RadiationSummary {
                rail_radiation: p.rail_radiation.name(),
                air_density_kg_m3: p.air_density_kg_m3,
                sound_speed_m_s: p.sound_speed_m_s,
                rail_radiating_width_m: p.rail_radiating_width_m,
                rail_equivalent_radius_m: p.rail_equivalent_radius_m,
                sleeper_radiating_area_m2: p.sleeper_radiating_area_m2,
                band_min_hz: p.band_min_hz,
                band_max_hz: p.band_max_hz,
                load_position_m: p.force_position_m,
                load_path_m: [p.path_start_m, p.path_end_m],
                load_node_spacing_m: p.load_spacing_m,
                field_track_length_m: info.field_track_length_m,
                field_track_dofs: info.field_track_dofs,
                solve_frequencies: info.solve_frequencies,
                power_reference_w: crate::noise::POWER_REFERENCE_W,
                levels: "band sound power averaged over the analysis window (a flat striking \
                         once per revolution), one rail and its half sleepers",
                wheel: if r.wheel.is_some() {
                    FLEXIBLE_WHEEL_RADIATION_NOTE
                } else {
                    WHEEL_RADIATION_NOTE
                },
            },
            passby,
        }
    }
}

impl ModelSummary {
    fn new(
        m: &ModelResults,
        baseline: Option<&ModelResults>,
        noise: Option<&NoiseRunInfo>,
        passby: Option<PassBySummary>,
        wheel_modal_velocity_rms: Option<Vec<f64>>,
    ) -> Self {
        Self {
            metrics: m.metrics.clone(),
            spectra: ModelSpectralSummary::from(&m.spectra),
            eq14_max_difference_n: m.eq14_max_difference_n,
            law_evaluations_per_step: m.law_evaluations_per_step,
            kink_refined_solves: m.kink_refined_solves,
            noise: m.noise.as_ref().zip(noise).map(|(r, info)| {
                NoiseSummary::new(r, baseline.and_then(|b| b.noise.as_ref()), info, passby)
            }),
            wheel_modal_velocity_rms,
        }
    }
}

/// The contents of summary.json (see the module documentation); serialise it with
/// [`Summary::to_json`] or any serde serialiser. Its fields are the file's schema; read the
/// values themselves from [`Results`].
#[derive(Debug, Serialize)]
pub struct Summary {
    /// Where the scenario came from (a file name, "built-in default", ...).
    pub(crate) scenario: String,
    /// Valid but doubtful combinations of keys, and what the run found doubtful (an
    /// incomplete vibration field); also printed on stderr.
    warnings: Vec<ScenarioWarning>,
    models: BTreeMap<String, ModelSummary>,
    signal: SpectralAnalysisSummary,
    #[serde(skip_serializing_if = "Option::is_none")]
    measured_comparison: Option<MeasuredComparison>,
    /// The rail roughness (`noise.roughness`), when there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    roughness: Option<RoughnessSummary>,
    /// The wheel: rigid, or the flexible wheel's modes.
    wheel: WheelSummary,
    pub(crate) timing: Timing,
    pub(crate) run: RunInfo,
}

/// What the caller of a run adds to its summary: wall-clock seconds spent writing the output
/// files and in the whole command (`timing.output_s`, `timing.total_s`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct OutputTimes {
    /// Seconds spent writing the output files.
    pub output_s: f64,
    /// Seconds since the command began.
    pub total_s: f64,
}

/// `roughness` in summary.json.
#[derive(Debug, Serialize)]
struct RoughnessSummary {
    /// `noise.roughness`: `iso3095` or the spectrum file.
    source: String,
    /// `noise.roughness_seed`.
    seed: u64,
    /// Whether the rolling-noise baseline ran (`noise.baseline`).
    baseline: bool,
    /// Length and sample spacing of the realised profile, m.
    profile_length_m: f64,
    profile_step_m: f64,
    /// Centre wavelengths of the spectrum left out (longer than the profile, or above the
    /// highest analysed band at the speed), m.
    omitted_wavelength_m: Vec<f64>,
    /// Overall level of the roughness met over the analysis window in the noise bands, dB re
    /// 1 um.
    #[serde(skip_serializing_if = "Option::is_none")]
    noise_band_level_db: Option<f64>,
    levels: &'static str,
}

impl RoughnessSummary {
    fn new(r: &RoughnessRunInfo, baseline: bool) -> Self {
        Self {
            source: r.source.clone(),
            seed: r.seed,
            baseline,
            profile_length_m: r.profile_length_m,
            profile_step_m: r.profile_step_m,
            omitted_wavelength_m: r.omitted_wavelength_m.clone(),
            noise_band_level_db: r
                .realised
                .as_ref()
                .map(|b| 10.0 * (b.mean_square_m2.iter().sum::<f64>() / 1e-12).log10()),
            levels: "dB re 1 um; band centre f = V / wavelength",
        }
    }
}

/// `wheel` in summary.json: the wheel model and, for the flexible wheel, its modes in the
/// time loop (those with a participation at the contact), in the order of
/// `models.<model>.wheel_modal_velocity_rms`.
#[derive(Debug, Serialize)]
struct WheelSummary {
    /// `rigid` or `flexible` (`[wheel] model`).
    model: &'static str,
    /// The rigid-body (unsprung) mass of the loop, `vehicle.wheel_mass_kg`, kg.
    unsprung_mass_kg: f64,
    /// Mass of the FE wheel, kg (flexible wheel).
    #[serde(skip_serializing_if = "Option::is_none")]
    fe_mass_kg: Option<f64>,
    /// Where the modal basis came from (flexible wheel).
    #[serde(skip_serializing_if = "Option::is_none")]
    modal_cache: Option<String>,
    /// The modes (flexible wheel; empty for the rigid one).
    modes: Vec<WheelModeSummary>,
}

/// One entry of `wheel.modes`.
#[derive(Debug, Serialize)]
struct WheelModeSummary {
    frequency_hz: f64,
    nodal_diameters: usize,
    nodal_circles: usize,
    /// `axial`, `radial` or `circumferential` (largest kinetic-energy share).
    family: &'static str,
    damping_ratio: f64,
    /// The mode's mass seen by a radial force at the contact, kg.
    modal_mass_radial_kg: f64,
}

impl WheelSummary {
    /// The summary of `results`' wheel and the modes' indices in
    /// [`crate::run::WheelRunInfo::modes`].
    fn new(results: &Results) -> (Self, Vec<usize>) {
        let unsprung_mass_kg = results.scenario.vehicle.wheel_mass_kg;
        let Some(w) = &results.wheel else {
            let rigid = Self {
                model: "rigid",
                unsprung_mass_kg,
                fe_mass_kg: None,
                modal_cache: None,
                modes: Vec::new(),
            };
            return (rigid, Vec::new());
        };
        let mut used: Vec<usize> = w.state_mode.clone();
        used.dedup();
        let modes = used
            .iter()
            .map(|&j| {
                let m = &w.modes[j];
                WheelModeSummary {
                    frequency_hz: m.frequency_hz,
                    nodal_diameters: m.nodal_diameters,
                    nodal_circles: m.nodal_circles,
                    family: m.family.name(),
                    damping_ratio: m.damping_ratio,
                    modal_mass_radial_kg: m.modal_mass_radial_kg,
                }
            })
            .collect();
        let summary = Self {
            model: "flexible",
            unsprung_mass_kg,
            fe_mass_kg: Some(w.mass_kg),
            modal_cache: Some(w.cache.to_string()),
            modes,
        };
        (summary, used)
    }
}

/// `timing` in summary.json: seconds per stage.
#[derive(Debug, Serialize)]
pub(crate) struct Timing {
    #[serde(flatten)]
    pub(crate) stages: StageTimings,
    pub(crate) output_s: f64,
    pub(crate) total_s: f64,
}

/// `run` in summary.json: the time grid, the window and the track of the run.
#[derive(Debug, Serialize)]
pub(crate) struct RunInfo {
    time_step_s: f64,
    steps: usize,
    window_start_position_m: f64,
    window_end_position_m: f64,
    impact_position_m: f64,
    flat_centre_arc_m: f64,
    accelerometer_position_m: f64,
    track_dofs: usize,
    pub(crate) modes: usize,
    pub(crate) modal_cache: String,
    /// Where the noise stage came from (with `[noise] enabled`), as `modal_cache`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) noise_stage_cache: Option<String>,
}

impl Summary {
    /// The summary of `results`; `origin` names where the scenario came from, `times` what
    /// writing the outputs took.
    pub fn new(results: &Results, origin: &str, times: OutputTimes) -> Self {
        let layout = &results.layout;
        let (wheel, wheel_modes) = WheelSummary::new(results);
        let wheel_velocity = |m: &ModelResults| {
            results.wheel.as_ref().map(|w| {
                let rms = w.modal_velocity_rms(&m.history);
                wheel_modes.iter().map(|&j| rms[j]).collect()
            })
        };
        Summary {
            scenario: origin.to_string(),
            warnings: results
                .warnings
                .iter()
                .cloned()
                .chain(results.field_warnings())
                .collect(),
            models: results
                .models
                .iter()
                .enumerate()
                .map(|(i, m)| {
                    let passby = results
                        .passby
                        .as_ref()
                        .and_then(|p| PassBySummary::new(p, i, &results.scenario));
                    (
                        m.model.name().to_string(),
                        ModelSummary::new(
                            m,
                            results.baseline.iter().find(|b| b.model == m.model),
                            results.noise.as_ref(),
                            passby,
                            wheel_velocity(m),
                        ),
                    )
                })
                .collect(),
            signal: SpectralAnalysisSummary::new(&results.window, &results.signal),
            measured_comparison: results.comparison.clone(),
            roughness: results
                .roughness
                .as_ref()
                .map(|r| RoughnessSummary::new(r, !results.baseline.is_empty())),
            wheel,
            timing: Timing {
                stages: results.timings.clone(),
                output_s: times.output_s,
                total_s: times.total_s,
            },
            run: RunInfo {
                time_step_s: layout.time_step_s,
                steps: layout.steps,
                window_start_position_m: layout.window_start_x_m,
                window_end_position_m: layout.window_end_x_m,
                impact_position_m: layout.impact_x_m,
                flat_centre_arc_m: layout.flat_centre_arc_m,
                accelerometer_position_m: results.scenario.simulation.accelerometer_position_m,
                track_dofs: results.track_dofs,
                modes: results.modes,
                modal_cache: results.cache.to_string(),
                noise_stage_cache: results.noise_stage_cache.as_ref().map(|c| c.to_string()),
            },
        }
    }

    /// The text of summary.json: the summary as pretty-printed JSON (two-space indent).
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(self)
    }
}
