//! From a scenario to the time histories of the contact models.
//!
//! [`TrackStage`] is the FE track with its complex modes (from the cache or computed): the
//! expensive part, shareable between scenarios that differ only outside the track (a sweep
//! over speed or flat size builds it once). [`Prepared`] adds what depends on the wheel and
//! the run (wheel/rail geometry, the Hertz input, the run layout) and is immutable once built:
//! its scenario cannot change after the track was built from it. [`Prepared::simulate`] runs
//! the requested contact models, in parallel when there are two, sharing the modal track
//! read-only; each run builds its own contact law, so a run's answer never depends on an
//! earlier run (the non-Hertz solver's warm start lives inside one run). [`crate::run()`] is the
//! file-free entry point built on top.
//!
//! A parameter study shares more: [`GeometryStage`] (geometry, Hertz constants and input)
//! serves every scenario with the same [`geometry_key`] ([`Prepared::with_stages`]), and one
//! residual-flexibility path ([`TrackStage::path`]) every run whose wheel path lies inside it
//! ([`Prepared::simulate_on`]): the path's element blocks do not depend on its range, so the
//! numbers are those of [`Prepared::new`] + [`Prepared::simulate`], bit for bit.

mod specs;

pub use specs::{
    hertz_contact, materials, nonhertz_solver, run_layout, track_cache_key, track_spec, wheel,
};

use crate::Scenario;
use crate::contact::{ContactError, HertzContact};
use crate::error::InvalidValue;
use crate::geometry::{
    BandRoughness, ContactGeometry, GeometryError, MattressBed, RailRoughness, RoughnessLine,
    hertz_input, load,
};
use crate::interaction::ContactMode;
use crate::interaction::laws::{HertzLaw, NonHertzLaw};
use crate::interaction::{
    ContactLaw, History, InteractionError, ModalTrack, TrackPath, WheelModes, modal_loop,
    modal_track,
};
use crate::kinematics::RunLayout;
use crate::scenario::WheelModelKind;
use crate::scenario::{ScenarioError, ScenarioWarning};
use crate::track::{CacheStatus, ModalBasis, ModalCache, TrackError, TrackModel};
use crate::wheel::{WheelError, WheelModalBasis, WheelSpec};
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// The two contact models of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ContactModel {
    /// Hertzian spring on the (curvature-processed, mattress-filtered) running line.
    Hertz,
    /// Influence-coefficient half-space model on the 3D profile difference.
    NonHertz,
}

impl ContactModel {
    /// Name used in files and summaries: `hertz` or `nonhertz`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Hertz => "hertz",
            Self::NonHertz => "nonhertz",
        }
    }
}

/// Why a simulation could not be prepared or run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimulationError {
    /// Track model or modal basis.
    #[error(transparent)]
    Track(#[from] TrackError),
    /// Wheel/rail geometry.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// The flexible wheel's model or modal basis.
    #[error(transparent)]
    Wheel(#[from] WheelError),
    /// The flexible wheel's modes as the time loop takes them.
    #[error("flexible wheel: {0}")]
    WheelModes(#[from] crate::interaction::wheel_modes::WheelModeError),
    /// A shared wheel stage was built for another wheel.
    #[error(
        "the shared flexible wheel was built for another wheel (key {expected}, this \
         scenario's is {found}): the [wheel] section and vehicle.wheel_radius_m must be equal"
    )]
    WheelMismatch {
        /// Key of the shared wheel.
        expected: String,
        /// Key of the scenario ("rigid" for a rigid wheel).
        found: String,
    },
    /// Contact model set-up.
    #[error(transparent)]
    Contact(#[from] ContactError),
    /// Time stepping.
    #[error("{model} simulation failed")]
    Interaction {
        /// Which model failed.
        model: &'static str,
        /// The cause.
        source: InteractionError,
    },
    /// The scenario asks for too much work or is inconsistent with the contact length.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A shared track stage was built for another track.
    #[error(
        "the shared track was built for another track (cache key {expected}, this scenario's \
         is {found}): the rail, support, mesh and modes sections must be equal"
    )]
    TrackMismatch {
        /// Key of the shared track.
        expected: String,
        /// Key of the scenario.
        found: String,
    },
    /// A shared geometry stage was built for another geometry.
    #[error(
        "the shared geometry was built for another wheel/rail geometry (key {expected}, this scenario's is {found})"
    )]
    GeometryMismatch {
        /// Key of the shared geometry.
        expected: String,
        /// Key of the scenario.
        found: String,
    },
    /// The residual-flexibility path given does not cover the wheel's path.
    #[error(
        "the shared track path covers x = {from_m:.3} m to {to_m:.3} m, but this run needs \
         {need_from_m:.3} m to {need_to_m:.3} m"
    )]
    PathTooShort {
        /// Start of the path given.
        from_m: f64,
        /// End of the path given.
        to_m: f64,
        /// Start the run needs.
        need_from_m: f64,
        /// End the run needs.
        need_to_m: f64,
    },
    /// The wheel's path leaves the fine mesh zone.
    #[error(
        "the wheel runs from x = {from_m:.3} m to {to_m:.3} m, beyond the fine mesh zone \
         |x| <= {fine_m} m (mesh.fine_zone_half_length_m): enlarge it or shorten the run"
    )]
    PathOutsideFineZone {
        /// Start of the run.
        from_m: f64,
        /// End of the run.
        to_m: f64,
        /// Fine-zone half length.
        fine_m: f64,
    },
}

/// Wall-clock seconds of each preparation stage and each model's run.
#[derive(Debug, Clone, Default, Serialize)]
#[non_exhaustive]
pub struct StageTimings {
    /// FE assembly.
    pub track_assembly_s: f64,
    /// Modal basis (cold computation or cache read).
    pub modal_basis_s: f64,
    /// The flexible wheel's modal basis (cold computation or cache read; beside the
    /// track's, so the two overlap).
    pub wheel_modes_s: f64,
    /// Wheel/rail geometry and the Hertz input.
    pub geometry_s: f64,
    /// Residual flexibility along the wheel's path.
    pub path_s: f64,
    /// Time stepping with the Hertz model.
    pub hertz_s: f64,
    /// Time stepping with the non-Hertz model.
    pub nonhertz_s: f64,
    /// Noise stage: the field track's forced response (run beside the time stepping) and
    /// every model's sound power.
    pub noise_s: f64,
    /// The rolling-noise baseline's time stepping, all models (run beside the flat's).
    pub baseline_s: f64,
    /// Pass-by levels at the microphone of every model and baseline.
    pub passby_s: f64,
}

/// The FE track of a scenario and its complex modes: everything a run needs from the `rail`,
/// `support`, `mesh` and `modes` sections (identified by [`track_cache_key`]).
pub struct TrackStage {
    track: TrackModel,
    basis: ModalBasis,
    cache: CacheStatus,
    modal: ModalTrack,
    key: String,
    assembly_s: f64,
    basis_s: f64,
}

impl TrackStage {
    /// Assemble the track of `scenario` and compute its modal basis, or read it from the
    /// directory `cache` names ([`ModalCache::directory`]; [`ModalCache::Off`] touches no
    /// file).
    pub fn new(scenario: &Scenario, cache: &ModalCache) -> Result<Self, SimulationError> {
        let t = Instant::now();
        let track = TrackModel::new(&track_spec(scenario))?;
        let assembly_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let key = track_cache_key(scenario);
        let modes = &scenario.modes;
        let dir = cache.directory(modes);
        let (basis, cache) =
            ModalBasis::load_or_compute(&track, modes.max_frequency_hz, &key, dir.as_deref())?;
        let modal = modal_track(&basis);
        Ok(Self {
            track,
            basis,
            cache,
            modal,
            key,
            assembly_s,
            basis_s: t.elapsed().as_secs_f64(),
        })
    }

    /// The FE track.
    pub fn track(&self) -> &TrackModel {
        &self.track
    }

    /// Its complex modes.
    pub fn basis(&self) -> &ModalBasis {
        &self.basis
    }

    /// Whether the basis came from the cache.
    pub fn cache_status(&self) -> &CacheStatus {
        &self.cache
    }

    /// The complex modes as the time loop takes them ([`modal_track`]).
    pub fn modal(&self) -> &ModalTrack {
        &self.modal
    }

    /// The track's cache key (hash of the sections that define it).
    pub fn key(&self) -> &str {
        &self.key
    }

    /// The residual flexibility along [x_min_m, x_max_m] ([`TrackPath`]); one path serves
    /// every run whose [`Prepared::path_range_m`] lies inside.
    pub fn path(&self, x_min_m: f64, x_max_m: f64) -> TrackPath<'_> {
        TrackPath::new(&self.track, &self.basis, x_min_m, x_max_m)
    }
}

/// The flexible wheel of a scenario (`[wheel] model = "flexible"`): its modal basis (from the
/// cache or computed, docs/wheel.md) and its modes as the time loop takes them, shareable
/// between scenarios with the same [`wheel_key`] (the baseline, a sweep over speed or flat).
pub struct WheelStage {
    basis: WheelModalBasis,
    cache: CacheStatus,
    modes: WheelModes,
    key: String,
    seconds: f64,
}

/// Defined here rather than in `wheel`: the wheel's FE (layer 2) does not know the time
/// loop (layer 4); this layer sees both.
impl WheelModalBasis {
    /// The modes as the time loop takes them ([`WheelModes::new`]): natural frequency,
    /// damping ratio, nodal diameters and the radial displacement of the mass-normalised
    /// shape at the contact point, U_j in 1/sqrt(kg) (radial modal mass 1 / U_j^2 there).
    pub fn contact_modes(&self) -> Vec<ContactMode> {
        self.modes()
            .iter()
            .map(|m| ContactMode {
                frequency_hz: m.frequency_hz,
                damping_ratio: m.damping_ratio,
                nodal_diameters: m.nodal_diameters as u32,
                contact_radial_per_sqrt_kg: m.contact_radial,
            })
            .collect()
    }
}

impl WheelStage {
    /// The flexible wheel of `scenario`, `None` for the rigid wheel; its modal basis read from
    /// or stored in the directory `cache` names ([`ModalCache::directory`]), else computed.
    pub fn new(scenario: &Scenario, cache: &ModalCache) -> Result<Option<Self>, SimulationError> {
        if scenario.wheel.model == WheelModelKind::Rigid {
            return Ok(None);
        }
        let t = Instant::now();
        let spec = WheelSpec::from_scenario(scenario)?;
        let dir = cache.directory(&scenario.modes);
        let (basis, cache) = WheelModalBasis::load_or_compute(&spec, dir.as_deref())?;
        let modes = WheelModes::new(&basis.contact_modes(), scenario.vehicle.wheel_radius_m)?;
        Ok(Some(Self {
            basis,
            cache,
            modes,
            key: wheel_key(scenario),
            seconds: t.elapsed().as_secs_f64(),
        }))
    }

    /// The wheel's modal basis.
    pub fn basis(&self) -> &WheelModalBasis {
        &self.basis
    }

    /// Whether the basis came from the cache.
    pub fn cache_status(&self) -> &CacheStatus {
        &self.cache
    }

    /// The modes as the time loop takes them.
    pub fn modes(&self) -> &WheelModes {
        &self.modes
    }

    /// The stage's [`wheel_key`].
    pub fn key(&self) -> &str {
        &self.key
    }
}

/// Refuse a wheel stage (`None`: the rigid wheel) that is not `scenario`'s (its key differs).
fn check_wheel(scenario: &Scenario, wheel: Option<&WheelStage>) -> Result<(), SimulationError> {
    let found = wheel_key(scenario);
    let expected = wheel.map_or("rigid", |w| w.key.as_str());
    if found != expected {
        return Err(SimulationError::WheelMismatch {
            expected: expected.to_string(),
            found,
        });
    }
    Ok(())
}

/// Hex SHA-256 of what [`WheelStage::new`] reads: the `[wheel]` section, the running radius
/// `vehicle.wheel_radius_m` (the turning contact's angle) and the directory a cross-section
/// path resolves against; "rigid" for the rigid wheel.
pub fn wheel_key(s: &Scenario) -> String {
    if s.wheel.model == WheelModelKind::Rigid {
        return "rigid".to_string();
    }
    let mut h = Sha256::new();
    h.update(b"railimpact-wheel-v1\n");
    for part in [
        serde_json::to_string(&s.wheel),
        serde_json::to_string(&s.vehicle.wheel_radius_m),
        serde_json::to_string(&s.base_dir),
    ] {
        // Plain data with finite floats always serialises; an error would only shorten the key.
        h.update(part.unwrap_or_default().as_bytes());
        h.update(b"\n");
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The wheel/rail geometry of a scenario, the Hertz constants and the Hertz model's input:
/// everything [`geometry_key`] identifies, shareable between scenarios.
pub struct GeometryStage {
    geometry: ContactGeometry,
    hertz_input: RoughnessLine,
    hertz: HertzContact,
    key: String,
    seconds: f64,
}

impl GeometryStage {
    /// Build the geometry, the Hertz constants and the Hertz input of `scenario`.
    pub fn new(scenario: &Scenario) -> Result<Self, SimulationError> {
        GeometryChecked::new(scenario)?.finish()
    }

    /// The geometry's [`geometry_key`].
    pub fn key(&self) -> &str {
        &self.key
    }
}

/// A [`GeometryStage`] up to its Hertz input: the surface read and checked against the
/// wheel, the Hertz constants and the mattress bed (milliseconds), so that a run can report
/// a surface that does not fit before it computes the modal bases, and curve-process and
/// filter the running line (tens of milliseconds) beside them.
struct GeometryChecked<'a> {
    scenario: &'a Scenario,
    geometry: ContactGeometry,
    hertz: HertzContact,
    bed: MattressBed,
    seconds: f64,
}

impl<'a> GeometryChecked<'a> {
    fn new(scenario: &'a Scenario) -> Result<Self, SimulationError> {
        let t = Instant::now();
        let geometry = ContactGeometry::from_scenario(scenario)?;
        let hertz = hertz_contact(scenario)?;
        let load = scenario.vehicle.static_load_n;
        let bed = MattressBed::from_hertz(hertz.semi_axes_m(load).0, hertz.c_h_n_per_m1_5, load)?;
        Ok(Self {
            scenario,
            geometry,
            hertz,
            bed,
            seconds: t.elapsed().as_secs_f64(),
        })
    }

    /// The stage with the Hertz model's input r_eq ([`hertz_input`]).
    fn finish(self) -> Result<GeometryStage, SimulationError> {
        let t = Instant::now();
        let s = self.scenario;
        let samples = s
            .wheel_surface
            .line_samples(self.geometry.circumference_m());
        let hertz_input = hertz_input(&self.geometry, &self.bed, &s.contact.hertz, samples)?;
        Ok(GeometryStage {
            geometry: self.geometry,
            hertz_input,
            hertz: self.hertz,
            key: geometry_key(s),
            seconds: self.seconds + t.elapsed().as_secs_f64(),
        })
    }
}

/// Hex SHA-256 of everything [`GeometryStage::new`] reads: the wheel radius and static load,
/// the rail's and wheel's elastic constants, the wheel surface, the profiles, the Hertz input
/// switches and the directory that relative paths resolve against.
pub fn geometry_key(s: &Scenario) -> String {
    let mut h = Sha256::new();
    h.update(b"railimpact-geometry-v1\n");
    for part in [
        serde_json::to_string(&(s.vehicle.wheel_radius_m, s.vehicle.static_load_n)),
        serde_json::to_string(&(s.rail.youngs_modulus_pa, s.rail.poisson_ratio)),
        serde_json::to_string(&(
            s.wheel.youngs_modulus_pa,
            s.wheel.poisson_ratio,
            &s.contact.hertz,
        )),
        serde_json::to_string(&s.wheel_surface),
        serde_json::to_string(&s.profiles),
        serde_json::to_string(&s.base_dir),
    ] {
        // Plain data with finite floats always serialises; an error would only shorten the key.
        h.update(part.unwrap_or_default().as_bytes());
        h.update(b"\n");
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The stretch of rail [x_min, x_max] in m whose residual flexibility a run of `layout`
/// needs: the wheel's path plus a margin (independent of where the flat sits on the wheel).
pub fn path_range_m(layout: &RunLayout) -> (f64, f64) {
    (
        layout.start_x_m - PATH_MARGIN_M,
        layout.window_end_x_m + PATH_MARGIN_M,
    )
}

/// Everything about a time-domain run that can be checked before any heavy stage: every key
/// and the relations between sections ([`Scenario::validate`], as for a scenario read from
/// TOML: a scenario built in code is held to the same rules), the size of the work against
/// the scenario's `[limits]` ([`Scenario::check_run_size`]), and the travel per time step
/// against the Hertz contact length at the static load (an error when the wheel jumps over
/// the patch, a warning when the patch gets few steps). Returns the warnings, those of the
/// keys alone ([`Scenario::warnings`]) first. Cheap (microseconds).
pub fn preflight(scenario: &Scenario) -> Result<Vec<ScenarioWarning>, SimulationError> {
    scenario.validate()?;
    scenario.check_run_size()?;
    let hertz = hertz_contact(scenario)?;
    let (a_m, _) = hertz.semi_axes_m(scenario.vehicle.static_load_n);
    let mut warnings = scenario.warnings();
    warnings.extend(scenario.contact_length_findings(2.0 * a_m)?);
    Ok(warnings)
}

/// The rail roughness of `spectrum` realised with `seed` along the wheel's path of `layout`
/// (plus `PATH_MARGIN_M` each side, for the non-Hertz grid around the contact point) in
/// steps of the wheel's travel per time step V h (the Hertz law reads it at its samples).
/// Only the bands whose centre frequency V / lambda is at most `max_frequency_hz` are
/// realised: shorter wavelengths reach no analysed band (and the patch, 9.9 mm long for the
/// default, filters them out in reality, in the non-Hertz model and in the patch average the
/// Hertz law reads, [`Prepared::hertz_rail_roughness`]); they are listed as omitted, with
/// those longer than the profile. The phases are drawn band by band from the longest
/// wavelength, so the profile does not depend on which short bands are left out.
pub fn rail_roughness_profile(
    spectrum: &BandRoughness,
    layout: &RunLayout,
    max_frequency_hz: f64,
    seed: u64,
) -> Result<RailRoughness, GeometryError> {
    let (from, to) = path_range_m(layout);
    let v = layout.speed_m_s;
    let keep = spectrum
        .wavelength_m
        .iter()
        .take_while(|&&l| v / l <= max_frequency_hz)
        .count();
    let kept = BandRoughness::new(
        spectrum.wavelength_m[..keep].to_vec(),
        spectrum.level_db[..keep].to_vec(),
        "noise.roughness",
    )
    .map_err(|_| {
        GeometryError::Invalid(InvalidValue {
            what: "noise.roughness".into(),
            value: format!(
                "a spectrum from {} m to {} m",
                spectrum.wavelength_m[0],
                spectrum.wavelength_m[spectrum.wavelength_m.len() - 1]
            ),
            expected: format!(
                "at least one band at or below {max_frequency_hz:.0} Hz at the speed {v} m/s, \
             i.e. a wavelength of at least {:.4} m",
                v / max_frequency_hz
            ),
        })
    })?;
    let mut rail = RailRoughness::new(&kept, from, to, v * layout.time_step_s, seed)?;
    rail.profile
        .omitted_wavelength_m
        .extend_from_slice(&spectrum.wavelength_m[keep..]);
    Ok(rail)
}

/// Highest frequency in Hz the rail roughness is realised up to: the upper edge of the highest
/// band analysed (`signal.band_max_hz`, and `noise.band_max_hz` when the noise is computed).
pub fn roughness_max_frequency_hz(s: &Scenario) -> f64 {
    let top = if s.noise.enabled {
        s.signal.band_max_hz.max(s.noise.band_max_hz)
    } else {
        s.signal.band_max_hz
    };
    top * 10f64.powf(0.05)
}

/// The rolling-noise baseline of `s`: the same scenario without the measured map and the
/// theoretical flats (the wheel's random roughness and the rail roughness stay), same track.
pub fn baseline_scenario(s: &Scenario) -> Scenario {
    let mut b = s.clone();
    b.wheel_surface.measured_map = String::new();
    b.wheel_surface.flats.clear();
    b
}

/// Everything a run needs that does not depend on the contact model.
pub struct Prepared {
    scenario: Scenario,
    stage: Arc<TrackStage>,
    geometry: Arc<GeometryStage>,
    layout: RunLayout,
    rail: Option<RailRoughness>,
    hertz_rail: Option<RailRoughness>,
    timings: StageTimings,
    warnings: Vec<ScenarioWarning>,
    wheel: Option<Arc<WheelStage>>,
    wheel_modes: WheelModes,
    /// The rolling-noise baseline's geometry when built before ([`Prepared::with_baseline_geometry`]).
    baseline_geometry: Option<Arc<GeometryStage>>,
}

/// Margin in m added around the wheel's path when precomputing the residual flexibility.
const PATH_MARGIN_M: f64 = 0.05;

impl Prepared {
    /// Build the track (modal basis from the directory `cache` names, or computed), the
    /// geometry, the Hertz input and the layout.
    ///
    /// The checks come first ([`preflight`]), then the geometry (milliseconds: a surface that
    /// does not fit the wheel is found before the modal basis is computed), then the track,
    /// beside it the Hertz input (its errors reported before the bases').
    pub fn new(scenario: Scenario, cache: &ModalCache) -> Result<Self, SimulationError> {
        Self::new_beside(scenario, cache, |_| (), || ()).map(|(p, (), ())| p)
    }

    /// [`Prepared::new`] with two more jobs on the same pool: `after_wheel` as soon as the
    /// flexible wheel's stage exists (its argument; `None` for the rigid wheel) and `beside`
    /// from the start, both beside the track's modal basis (a caller's stages that need the
    /// wheel's basis or nothing of the preparation, e.g. the wheel's radiation and the noise
    /// stage). Returns the preparation and the two jobs' results; on an error of the
    /// preparation (the checks, the geometry, a basis) that error, whatever the jobs
    /// returned, and `after_wheel` does not run when the wheel's stage fails.
    pub fn new_beside<A: Send, B: Send>(
        scenario: Scenario,
        cache: &ModalCache,
        after_wheel: impl FnOnce(Option<&WheelStage>) -> A + Send,
        beside: impl FnOnce() -> B + Send,
    ) -> Result<(Self, A, B), SimulationError> {
        let warnings = preflight(&scenario)?;
        let checked = GeometryChecked::new(&scenario)?;
        let roughness = load::rail_roughness(&scenario)?;
        // The track's and the wheel's modal bases are independent: computed side by side,
        // `beside` with them. The track's (one long serial job) is queued first, so that an
        // idle thread takes it at once; this thread runs the wheel's and `after_wheel`, then
        // `beside` unless an idle thread took it.
        // After the track's basis, for whichever thread is free: the Hertz input of the run's
        // geometry (its error before the bases') and the rolling-noise baseline's geometry,
        // ready when the run prepares the baseline (its error is left to that preparation,
        // which then builds it again and reports it).
        let ((wheel, beside), (stage, (geometry, baseline_geometry))) = rayon::join(
            || {
                rayon::join(
                    || {
                        WheelStage::new(&scenario, cache).map(|w| {
                            let after = after_wheel(w.as_ref());
                            (w, after)
                        })
                    },
                    beside,
                )
            },
            || {
                rayon::join(
                    || TrackStage::new(&scenario, cache),
                    || {
                        rayon::join(
                            || checked.finish(),
                            || {
                                (scenario.noise.enabled && scenario.noise.baseline)
                                    .then(|| GeometryStage::new(&baseline_scenario(&scenario)).ok())
                                    .flatten()
                            },
                        )
                    },
                )
            },
        );
        let geometry = Arc::new(geometry?);
        let (stage, (wheel, after)) = (stage?, wheel?);
        let (stage, wheel) = (Arc::new(stage), wheel.map(Arc::new));
        let mut p = Self::assemble(scenario, stage, geometry, wheel, roughness, warnings)?;
        p.baseline_geometry = baseline_geometry.map(Arc::new);
        p.timings.geometry_s = p.geometry.seconds;
        p.timings.track_assembly_s = p.stage.assembly_s;
        p.timings.modal_basis_s = p.stage.basis_s;
        p.timings.wheel_modes_s = p.wheel.as_ref().map_or(0.0, |w| w.seconds);
        Ok((p, after, beside))
    }

    /// Like [`Prepared::new`] on a track stage built before (shared, e.g. by the cases of a
    /// sweep that vary no track key); refuses a stage of another track. The wheel's stage is
    /// built with the modal cache `cache`. The timings of the track stages are zero: the work
    /// was done once, elsewhere.
    pub fn with_track(
        scenario: Scenario,
        stage: Arc<TrackStage>,
        cache: &ModalCache,
    ) -> Result<Self, SimulationError> {
        let geometry = Arc::new(GeometryStage::new(&scenario)?);
        let t = Instant::now();
        let wheel = WheelStage::new(&scenario, cache)?.map(Arc::new);
        let wheel_s = t.elapsed().as_secs_f64();
        let mut p = Self::with_stages(scenario, stage, geometry, wheel)?;
        p.timings.geometry_s = p.geometry.seconds;
        p.timings.wheel_modes_s = wheel_s;
        Ok(p)
    }

    /// Like [`Prepared::with_track`] on geometry and wheel stages built before as well (the
    /// wheel's `None` for the rigid wheel); refuses a stage of another track, geometry or
    /// wheel. The timings of the shared stages are zero.
    pub fn with_stages(
        scenario: Scenario,
        stage: Arc<TrackStage>,
        geometry: Arc<GeometryStage>,
        wheel: Option<Arc<WheelStage>>,
    ) -> Result<Self, SimulationError> {
        let found = track_cache_key(&scenario);
        if found != stage.key {
            return Err(SimulationError::TrackMismatch {
                expected: stage.key.clone(),
                found,
            });
        }
        let found = geometry_key(&scenario);
        if found != geometry.key {
            return Err(SimulationError::GeometryMismatch {
                expected: geometry.key.clone(),
                found,
            });
        }
        check_wheel(&scenario, wheel.as_deref())?;
        let warnings = preflight(&scenario)?;
        let roughness = load::rail_roughness(&scenario)?;
        Self::assemble(scenario, stage, geometry, wheel, roughness, warnings)
    }

    /// A preparation of `scenario` sharing this one's track and wheel stages (checked: the
    /// same track and wheel keys), with its own geometry: the rolling-noise baseline of a run,
    /// or another speed. The timings of the shared stages are zero.
    pub fn sharing_stages(&self, scenario: Scenario) -> Result<Self, SimulationError> {
        check_wheel(&scenario, self.wheel.as_deref())?;
        let found = track_cache_key(&scenario);
        if found != self.stage.key {
            return Err(SimulationError::TrackMismatch {
                expected: self.stage.key.clone(),
                found,
            });
        }
        let geometry = Arc::new(GeometryStage::new(&scenario)?);
        let warnings = preflight(&scenario)?;
        let roughness = load::rail_roughness(&scenario)?;
        let mut p = Self::assemble(
            scenario,
            Arc::clone(&self.stage),
            geometry,
            self.wheel.clone(),
            roughness,
            warnings,
        )?;
        p.timings.geometry_s = p.geometry.seconds;
        Ok(p)
    }

    /// The layout of `scenario` on stages known to be its own, and the rail roughness realised
    /// along the wheel's path ([`rail_roughness_profile`]).
    fn assemble(
        scenario: Scenario,
        stage: Arc<TrackStage>,
        geometry: Arc<GeometryStage>,
        wheel: Option<Arc<WheelStage>>,
        roughness: Option<BandRoughness>,
        warnings: Vec<ScenarioWarning>,
    ) -> Result<Self, SimulationError> {
        let layout = run_layout(&scenario, geometry.geometry.flat_centre_arc_m());
        let rail = roughness
            .map(|r| {
                rail_roughness_profile(
                    &r,
                    &layout,
                    roughness_max_frequency_hz(&scenario),
                    scenario.noise.roughness_seed,
                )
            })
            .transpose()?;
        // The Hertz model's point contact reads the rail through the static patch's average.
        let (a_m, _) = geometry.hertz.semi_axes_m(scenario.vehicle.static_load_n);
        let hertz_rail = rail.as_ref().map(|r| r.patch_averaged(a_m)).transpose()?;
        let fine = scenario.mesh.fine_zone_half_length_m;
        if layout.start_x_m < -fine || layout.window_end_x_m > fine {
            return Err(SimulationError::PathOutsideFineZone {
                from_m: layout.start_x_m,
                to_m: layout.window_end_x_m,
                fine_m: fine,
            });
        }
        Ok(Self {
            scenario,
            stage,
            geometry,
            layout,
            rail,
            hertz_rail,
            timings: StageTimings::default(),
            warnings,
            wheel_modes: wheel
                .as_ref()
                .map_or_else(WheelModes::rigid, |w| w.modes.clone()),
            wheel,
            baseline_geometry: None,
        })
    }

    /// This preparation with the geometry stage of its rolling-noise baseline
    /// ([`baseline_scenario`]) built before, e.g. shared by the cases of a sweep: refuses a
    /// stage of another geometry ([`geometry_key`] of the baseline scenario).
    pub fn with_baseline_geometry(
        mut self,
        geometry: Arc<GeometryStage>,
    ) -> Result<Self, SimulationError> {
        let found = geometry_key(&baseline_scenario(&self.scenario));
        if found != geometry.key {
            return Err(SimulationError::GeometryMismatch {
                expected: geometry.key.clone(),
                found,
            });
        }
        self.baseline_geometry = Some(geometry);
        Ok(self)
    }

    /// The preparation of the rolling-noise baseline ([`baseline_scenario`]) on this one's
    /// track and wheel stages, with its own geometry or the baseline geometry given to
    /// [`Prepared::with_baseline_geometry`] (the same numbers, bit for bit), and, on the same
    /// layout, this one's realised rail roughness (the same spectrum, seed and stretch of
    /// rail realise the same profile): the numbers of [`Prepared::sharing_stages`].
    pub fn baseline(&self) -> Result<Self, SimulationError> {
        let scenario = baseline_scenario(&self.scenario);
        let geometry = match &self.baseline_geometry {
            None => Arc::new(GeometryStage::new(&scenario)?),
            Some(g) => {
                let found = geometry_key(&scenario);
                if found != g.key {
                    return Err(SimulationError::GeometryMismatch {
                        expected: g.key.clone(),
                        found,
                    });
                }
                Arc::clone(g)
            }
        };
        let warnings = preflight(&scenario)?;
        let layout = run_layout(&scenario, geometry.geometry.flat_centre_arc_m());
        if layout != self.layout {
            // Another layout realises another stretch of the rail roughness.
            let roughness = load::rail_roughness(&scenario)?;
            return Self::assemble(
                scenario,
                Arc::clone(&self.stage),
                geometry,
                self.wheel.clone(),
                roughness,
                warnings,
            );
        }
        // The same layout, roughness spectrum, seed and frequency range (the baseline
        // scenario differs only in the wheel's surface): the same realised rail roughness.
        Ok(Self {
            scenario,
            stage: Arc::clone(&self.stage),
            geometry,
            layout,
            rail: self.rail.clone(),
            hertz_rail: self.hertz_rail.clone(),
            timings: StageTimings::default(),
            warnings,
            wheel_modes: self.wheel_modes.clone(),
            wheel: self.wheel.clone(),
            baseline_geometry: None,
        })
    }

    /// The flexible wheel's modal states in the time loop (empty for the rigid wheel).
    pub fn wheel_modes(&self) -> &WheelModes {
        &self.wheel_modes
    }

    /// The flexible wheel's stage (modal basis, cache status), `None` for the rigid wheel.
    pub fn wheel_stage(&self) -> Option<&Arc<WheelStage>> {
        self.wheel.as_ref()
    }

    /// The doubtful but valid combinations of keys found by [`preflight`] (for stderr and
    /// `summary.json`).
    pub fn warnings(&self) -> &[ScenarioWarning] {
        &self.warnings
    }

    /// The scenario being run.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The shared track stage (FE track and modes).
    pub fn track_stage(&self) -> &Arc<TrackStage> {
        &self.stage
    }

    /// The FE track.
    pub fn track(&self) -> &TrackModel {
        &self.stage.track
    }

    /// Its complex modes.
    pub fn basis(&self) -> &ModalBasis {
        &self.stage.basis
    }

    /// Whether the basis came from the cache.
    pub fn cache_status(&self) -> &CacheStatus {
        &self.stage.cache
    }

    /// Wheel/rail geometry (profile difference for the non-Hertz model).
    pub fn geometry(&self) -> &ContactGeometry {
        &self.geometry.geometry
    }

    /// The Hertz model's equivalent roughness r_eq(s).
    pub fn hertz_input(&self) -> &RoughnessLine {
        &self.geometry.hertz_input
    }

    /// Hertz contact constants.
    pub fn hertz(&self) -> &HertzContact {
        &self.geometry.hertz
    }

    /// The rail roughness along the wheel's path (`noise.roughness`), if any.
    pub fn rail_roughness(&self) -> Option<&RailRoughness> {
        self.rail.as_ref()
    }

    /// The rail roughness the Hertz law reads: [`Prepared::rail_roughness`] averaged over the
    /// contact patch at the static load ([`RailRoughness::patch_averaged`]).
    pub fn hertz_rail_roughness(&self) -> Option<&RailRoughness> {
        self.hertz_rail.as_ref()
    }

    /// Where and when the run happens.
    pub fn layout(&self) -> &RunLayout {
        &self.layout
    }

    /// Wall-clock seconds of the preparation stages (track, modes, geometry).
    pub fn timings(&self) -> &StageTimings {
        &self.timings
    }

    /// The stretch of rail whose residual flexibility this run needs ([`path_range_m`]).
    pub fn path_range_m(&self) -> (f64, f64) {
        path_range_m(&self.layout)
    }

    /// The residual flexibility along the wheel's path of this run ([`TrackPath`]).
    pub fn track_path(&self) -> TrackPath<'_> {
        let (from, to) = self.path_range_m();
        self.stage.path(from, to)
    }

    /// A fresh contact law of `model` for this scenario (the non-Hertz solver starts cold).
    pub fn law(&self, model: ContactModel) -> Result<Box<dyn ContactLaw + '_>, SimulationError> {
        Ok(match model {
            ContactModel::Hertz => {
                let law = HertzLaw::new(self.geometry.hertz, &self.geometry.hertz_input);
                match &self.hertz_rail {
                    Some(r) => Box::new(law.with_rail(r)),
                    None => Box::new(law),
                }
            }
            ContactModel::NonHertz => {
                let law = NonHertzLaw::new(
                    {
                        let (a_m, b_m) = self
                            .geometry
                            .hertz
                            .semi_axes_m(self.scenario.vehicle.static_load_n);
                        self.scenario.check_contact_size(a_m, b_m)?;
                        nonhertz_solver(&self.scenario)?
                    },
                    &self.geometry.geometry,
                    self.geometry.hertz,
                );
                match &self.rail {
                    Some(r) => Box::new(law.with_rail(r)),
                    None => Box::new(law),
                }
            }
        })
    }

    /// One run of the modal time loop with any contact law (`path` from
    /// [`Prepared::track_path`]); `progress(step)` is called as it advances, and a set
    /// `cancel` flag stops it at the next step ([`InteractionError::Cancelled`]). The law's
    /// state (the non-Hertz warm start) carries over if the same law is used again.
    pub fn run_law(
        &self,
        path: &TrackPath,
        law: &mut dyn ContactLaw,
        progress: &mut dyn FnMut(usize),
        cancel: Option<&AtomicBool>,
    ) -> Result<History, InteractionError> {
        let s = &self.scenario;
        let wheel = wheel(s);
        modal_loop::simulate(
            &self.stage.modal,
            path,
            wheel,
            &self.wheel_modes,
            &self.layout,
            s.simulation.accelerometer_position_m,
            law,
            progress,
            cancel,
        )
    }

    /// Run `models` (in parallel when two), each with a fresh contact law; `progress(model,
    /// step)` is called as they advance. Returns one history per model, in the order given,
    /// and the timings: the preparation stages plus the path and each model's run.
    pub fn simulate(
        &self,
        models: &[ContactModel],
        progress: &(dyn Fn(ContactModel, usize) + Sync),
    ) -> Result<(Vec<History>, StageTimings), SimulationError> {
        let t = Instant::now();
        let path = self.track_path();
        let path_s = t.elapsed().as_secs_f64();
        let range = self.path_range_m();
        let (out, mut timings) = self.simulate_on(&path, range, models, progress)?;
        timings.path_s = path_s;
        Ok((out, timings))
    }

    /// [`Prepared::simulate`] on a residual-flexibility path built before over `path_range_m`
    /// ([`TrackStage::path`] of this run's track), which must contain this run's
    /// [`Prepared::path_range_m`]; the same numbers, bit for bit. `path_s` is zero.
    pub fn simulate_on(
        &self,
        path: &TrackPath,
        path_range_m: (f64, f64),
        models: &[ContactModel],
        progress: &(dyn Fn(ContactModel, usize) + Sync),
    ) -> Result<(Vec<History>, StageTimings), SimulationError> {
        self.simulate_cancellable(path, path_range_m, models, progress, None)
    }

    /// [`Prepared::simulate_on`] that stops with [`InteractionError::Cancelled`] once
    /// `cancel` is set.
    pub fn simulate_cancellable(
        &self,
        path: &TrackPath,
        path_range_m: (f64, f64),
        models: &[ContactModel],
        progress: &(dyn Fn(ContactModel, usize) + Sync),
        cancel: Option<&AtomicBool>,
    ) -> Result<(Vec<History>, StageTimings), SimulationError> {
        self.simulate_then(path, path_range_m, models, progress, cancel, &|_, h| h)
    }

    /// [`Prepared::simulate_cancellable`] with `then(model, history)` applied to each model's
    /// history as soon as its loop ends, on the thread that ran it (e.g. a caller's analysis
    /// of the first model to finish beside the other's loop); its results in model order.
    /// The loops' time does not include `then`'s.
    pub fn simulate_then<T: Send>(
        &self,
        path: &TrackPath,
        path_range_m: (f64, f64),
        models: &[ContactModel],
        progress: &(dyn Fn(ContactModel, usize) + Sync),
        cancel: Option<&AtomicBool>,
        then: &(dyn Fn(ContactModel, History) -> T + Sync),
    ) -> Result<(Vec<T>, StageTimings), SimulationError> {
        let (from, to) = self.path_range_m();
        if path_range_m.0 > from || path_range_m.1 < to {
            return Err(SimulationError::PathTooShort {
                from_m: path_range_m.0,
                to_m: path_range_m.1,
                need_from_m: from,
                need_to_m: to,
            });
        }
        let mut timings = self.timings.clone();
        let run_one = |model: ContactModel| -> Result<(T, f64), SimulationError> {
            let t = Instant::now();
            let mut law = self.law(model)?;
            let hist = self
                .run_law(path, law.as_mut(), &mut |n| progress(model, n), cancel)
                .map_err(|source| SimulationError::Interaction {
                    model: model.name(),
                    source,
                })?;
            let seconds = t.elapsed().as_secs_f64();
            Ok((then(model, hist), seconds))
        };
        let results: Vec<Result<(T, f64), SimulationError>> = match models {
            [a, b] => {
                let (ra, rb) = rayon::join(|| run_one(*a), || run_one(*b));
                vec![ra, rb]
            }
            _ => models.iter().map(|&m| run_one(m)).collect(),
        };
        let mut out = Vec::with_capacity(models.len());
        for (model, r) in models.iter().zip(results) {
            let (hist, seconds) = r?;
            match model {
                ContactModel::Hertz => timings.hertz_s = seconds,
                ContactModel::NonHertz => timings.nonhertz_s = seconds,
            }
            out.push(hist);
        }
        Ok((out, timings))
    }
}
