//! Impact noise, part 1: the vibration field of the track under each contact model's force
//! and the sound power radiated by one rail and its half sleepers (docs/noise.md;
//! D.J. Thompson, *Railway Noise and Vibration*, Elsevier 2008, chapters 5–6).
//!
//! - [`moving`]: rail and sleeper velocities in one-third-octave bands, in the frequency
//!   domain, under the load moving with the wheel: the force over the analysis window split
//!   into pieces by wheel position (cubic interpolation between load nodes a bay / 8 apart),
//!   each piece's FFT times the direct FE forced response of a long track to a load at its
//!   node, summed coherently;
//! - [`field`]: the solve frequencies, the FE solves and the field of a load held at the
//!   impact position (for comparison);
//! - [`radiation`]: sigma_2D of a cylinder (Hankel function) and the baffled piston;
//! - [`wavenumber`]: rail power from its field, 2.5D wavenumber form or "2d" form;
//! - [`equivalent_roughness`]: the roughness met by the wheel and the equivalent roughness
//!   F (alpha_R + alpha_W + alpha_C) of a contact force, in the noise bands;
//! - [`wheel_power`]: the flexible wheel's band power from its modal velocities;
//! - [`stage_cache`]: the force-independent [`NoiseStage`] on disk, beside the modal bases.
//!
//! The field is computed on a track of at least [`FIELD_TRACK_LENGTH_M`] (the scenario's
//! track lengthened, same rail, supports, mesh and absorbing zones): on the 39.6 m default the
//! rail velocity reaches the absorbing zones at 5 kHz only 9 dB down, and that energy would be
//! lost to the noise. [`NoiseResults::field_end_drop_db`] reports how far the
//! level has fallen there.
//!
//! The wheel's own radiation: with the flexible wheel, [`wheel_power`] adds it
//! (docs/wheel-noise.md); the rigid wheel's is not included (negligible below ~2 kHz,
//! Thompson 2008, section 5.5).
//!
//! Cost: per solve frequency one sparse LU of the long track and one of the condensed
//! region of the wheel's path (shared by the contact models, computed beside the time
//! stepping), then per model one FFT per load node and quadratic forms.

pub mod equivalent_roughness;
pub mod field;
pub mod moving;
pub mod radiation;
pub mod radiators;
pub mod stage_cache;
pub mod wavenumber;
pub mod wheel_power;

use crate::disk_cache::CacheStatus;
use crate::error::InvalidValue;
use crate::scenario::RailRadiation;
use crate::signal::bands::bands_between;
use crate::signal::levels::level_db;
use crate::signal::weighting::a_weighting_db;
use crate::signal::{SignalError, ThirdOctaveBand};
use crate::track::{TrackError, TrackModel, TrackSpec};
use field::{TrackTransfer, force_spectrum, weighted};
use moving::{LoadNodes, MovingTransfer, cross_weights, load_spectra};
use radiators::Radiators;
use serde::Serialize;
use wavenumber::RailRadiator;

/// The track the field is computed on is lengthened to at least this length in m (whole,
/// even number of bays; 122 bays of 0.66 m = 80.5 m for the default). On the default scenario
/// the rail velocity then falls by 22.6 dB before the absorbing zones in the worst band
/// (5 kHz; 9 dB on the 39.6 m production track), and the band powers change by less than
/// 0.05 dB when the track is doubled (tests/noise_field.rs).
pub const FIELD_TRACK_LENGTH_M: f64 = 80.0;

/// Reference of sound power levels, W (ISO 80000-8 / ISO 3740): L_W = 10 log10(W / 1e-12 W).
pub const POWER_REFERENCE_W: f64 = 1e-12;

/// Reference of velocity levels, m/s (ISO 1683): L_v = 10 log10(<v^2> / (1e-9 m/s)^2).
pub const VELOCITY_REFERENCE_M_S: f64 = 1e-9;

/// Smallest acceptable fall of the rail velocity level between the impact and the absorbing
/// zones (or rail ends) in every band, dB.
pub const MIN_FIELD_END_DROP_DB: f64 = 20.0;

/// Why the noise could not be computed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NoiseError {
    /// The long track or its forced response.
    #[error("noise field track: {0}")]
    Track(#[from] TrackError),
    /// The force spectrum.
    #[error("noise: contact-force spectrum: {0}")]
    Signal(#[from] SignalError),
    /// An input outside its range.
    #[error("noise: {0}")]
    Invalid(#[from] InvalidValue),
    /// The wheel's path leaves no rail node without a pad outside it on the field track, so
    /// the field beside the path cannot be condensed onto boundary nodes.
    #[error(
        "noise: the wheel's path [{from_m:.3}, {to_m:.3}] m leaves no free rail node outside it \
         on the field track"
    )]
    NoFreeRail {
        /// First load node, m.
        from_m: f64,
        /// Last load node, m.
        to_m: f64,
    },
    /// The boundary nodes of the condensed field track carry no coupling to their side.
    #[error("noise: moving load: boundary node DOFs are not coupled")]
    UncoupledBoundary,
    /// The condensed boundary states of the field track are singular at a solve frequency.
    #[error("noise: moving load at {frequency_hz} Hz: singular boundary states of the field track")]
    SingularBoundary {
        /// The solve frequency, Hz.
        frequency_hz: f64,
    },
    /// The FFT of a load node's force failed.
    #[error("noise: FFT: {0}")]
    Fft(#[from] realfft::FftError),
    /// The flexible wheel's radiation.
    #[error("noise: {0}")]
    Wheel(#[from] crate::wheel::WheelError),
}

/// Parameters of the noise calculation (plain values; `crate::run::noise_params` reads them
/// from a scenario).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct NoiseParams {
    /// Air density rho0 in kg/m^3.
    pub air_density_kg_m3: f64,
    /// Speed of sound c0 in m/s.
    pub sound_speed_m_s: f64,
    /// Rail radiation model.
    pub rail_radiation: RailRadiation,
    /// Rail radiating width b in m.
    pub rail_radiating_width_m: f64,
    /// Rail equivalent cylinder radius a in m.
    pub rail_equivalent_radius_m: f64,
    /// Exposed area of one half sleeper in m^2.
    pub sleeper_radiating_area_m2: f64,
    /// Lowest band centre in Hz.
    pub band_min_hz: f64,
    /// Highest band centre in Hz.
    pub band_max_hz: f64,
    /// Load position x0 in m (the flat's impact position); the load nodes are x0 + p h.
    pub force_position_m: f64,
    /// Wheel position at the start of the analysis window, m.
    pub path_start_m: f64,
    /// Wheel position at its end, m.
    pub path_end_m: f64,
    /// Spacing h of the load nodes of the moving load, m (default: a sleeper bay /
    /// [`moving::LOAD_NODES_PER_BAY`]).
    pub load_spacing_m: f64,
}

impl NoiseParams {
    fn radiators(&self) -> Radiators {
        Radiators {
            rail: RailRadiator {
                air_density_kg_m3: self.air_density_kg_m3,
                sound_speed_m_s: self.sound_speed_m_s,
                radiating_width_m: self.rail_radiating_width_m,
                equivalent_radius_m: self.rail_equivalent_radius_m,
            },
            sleeper_area_m2: self.sleeper_radiating_area_m2,
        }
    }
}

/// Everything a noise stage is built from, as plain values: the field track, the noise
/// parameters and the FE solves per band before refinement. Two stages built from equal
/// specs are equal, bit for bit; a stage is shared between runs only when the spec each run
/// needs equals the stage's (`crate::run::noise_spec` is a run's).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct NoiseSpec {
    /// The field track: a run's rail, supports and mesh, lengthened to at least
    /// [`FIELD_TRACK_LENGTH_M`] ([`TrackSpec::lengthened`]).
    pub track: TrackSpec,
    /// Radiation, bands and the wheel's path.
    pub params: NoiseParams,
    /// FE solves per band before the adaptive refinement ([`field::SOLVES_PER_BAND`]).
    pub solves_per_band: usize,
}

impl NoiseSpec {
    /// The spec of a stage on `track` with `params` and `solves_per_band`.
    pub fn new(track: TrackSpec, params: NoiseParams, solves_per_band: usize) -> Self {
        Self {
            track,
            params,
            solves_per_band,
        }
    }
}

/// The force-independent part of the noise stage: the long track's response at the solve
/// frequencies to unit forces at the load nodes of the wheel's path, and the radiated powers
/// per unit force. Build once, apply to every model.
#[derive(Debug, Clone)]
pub struct NoiseStage {
    spec: NoiseSpec,
    /// Length of the field track in m.
    pub track_length_m: f64,
    /// Its number of DOFs.
    pub track_dofs: usize,
    /// The transfer functions of a load fixed at the impact position.
    pub transfer: TrackTransfer,
    /// The transfer of the moving load (quadratic forms over the load nodes).
    pub moving: MovingTransfer,
    /// Where the stage came from ([`NoiseStage::load_or_compute`]).
    cache: CacheStatus,
}

impl NoiseStage {
    /// Build the field track of `spec` and solve it: the load nodes of the wheel's path, the
    /// solve frequencies (refined adaptively) and, per frequency, the track's response to a
    /// unit force at each node ([`TrackTransfer::compute_with_moving`]). No file is read or
    /// written; [`NoiseStage::load_or_compute`] uses the on-disk cache.
    pub fn new(spec: &NoiseSpec) -> Result<Self, NoiseError> {
        let track = TrackModel::new(&spec.track)?;
        let params = &spec.params;
        let bands = bands_between(params.band_min_hz, params.band_max_hz)?;
        let loads = LoadNodes::new(
            params.force_position_m,
            params.load_spacing_m,
            params.path_start_m,
            params.path_end_m,
        )?;
        let (transfer, moving) = TrackTransfer::compute_with_moving(
            &track,
            params.force_position_m,
            &bands,
            spec.solves_per_band,
            &params.radiators(),
            spec.track.mesh.absorbing_length_m,
            &loads,
        )?;
        let nodes = track.node_x_m();
        Ok(Self {
            spec: spec.clone(),
            track_length_m: nodes[nodes.len() - 1] - nodes[0],
            track_dofs: track.n_dof(),
            transfer,
            moving,
            cache: CacheStatus::Disabled,
        })
    }

    /// Where the stage came from: [`CacheStatus::Disabled`] when built by [`NoiseStage::new`],
    /// else what [`NoiseStage::load_or_compute`] did with the cache file.
    pub fn cache_status(&self) -> &CacheStatus {
        &self.cache
    }

    /// What the stage was built from.
    pub fn spec(&self) -> &NoiseSpec {
        &self.spec
    }

    /// The noise parameters used.
    pub fn params(&self) -> &NoiseParams {
        &self.spec.params
    }

    /// Radiate the rail by `radiation` from now on (the stage's solves hold both forms; the
    /// spec records the choice).
    pub fn set_rail_radiation(&mut self, radiation: RailRadiation) {
        self.spec.params.rail_radiation = radiation;
    }

    /// Field and sound power for a contact force `force_n` sampled at `sample_rate_hz` over
    /// the analysis window (mean removed inside), acting at the moving wheel, at
    /// `wheel_position_m` for each sample (docs/noise.md, section 1; [`moving`]).
    pub fn apply(
        &self,
        force_n: &[f64],
        wheel_position_m: &[f64],
        sample_rate_hz: f64,
    ) -> Result<NoiseResults, NoiseError> {
        let t = &self.transfer;
        let spectrum = force_spectrum(force_n, sample_rate_hz, &t.bands)?;
        let n_bins = spectrum.mean_square().len();
        let m = 2 * (n_bins - 1);
        let spectra = load_spectra(&self.moving.geometry.nodes, force_n, wheel_position_m, m)?;
        let w = cross_weights(t.bands.len(), &spectra, |visit| {
            t.band_bins(spectrum.bin_width_hz(), n_bins, visit)
        });
        let bands = self.moving.bands(&w);
        let rail_power_w = match self.spec.params.rail_radiation {
            RailRadiation::Wavenumber => bands.rail_wavenumber_w,
            RailRadiation::TwoD => bands.rail_2d_w,
        };
        let field = VibrationField {
            position_m: t.field_x_m.clone(),
            rail_mean_square_m2_s2: bands.rail_mean_square_m2_s2,
            sleeper_position_m: t.sleeper_x_m.clone(),
            sleeper_mean_square_m2_s2: bands.sleeper_mean_square_m2_s2,
            free_rail_m: t.free_rail_m,
        };
        Self::results(t, rail_power_w, bands.sleeper_w, field)
    }

    /// As [`NoiseStage::apply`] with the load held at the impact position x0 for the whole
    /// window: V(x, f) = H(x, x0, f) F(f) (the wheel moves only a few centimetres during the
    /// impact itself, but the force's long-lasting parts act while it rolls on).
    pub fn apply_fixed(
        &self,
        force_n: &[f64],
        sample_rate_hz: f64,
    ) -> Result<NoiseResults, NoiseError> {
        let t = &self.transfer;
        let spectrum = force_spectrum(force_n, sample_rate_hz, &t.bands)?;
        let w = t.band_weights(&spectrum);
        let rail_q = match self.spec.params.rail_radiation {
            RailRadiation::Wavenumber => &t.rail_wavenumber_w_per_n2,
            RailRadiation::TwoD => &t.rail_2d_w_per_n2,
        };
        let rail_power_w: Vec<f64> = w.iter().map(|wb| weighted(wb, rail_q)).collect();
        let sleeper_power_w: Vec<f64> = w
            .iter()
            .map(|wb| weighted(wb, &t.sleeper_w_per_n2))
            .collect();
        let band_field = |table: &[Vec<f64>], wb: &[f64]| -> Vec<f64> {
            let n = table.first().map_or(0, Vec::len);
            let mut out = vec![0.0; n];
            for (row, &wj) in table.iter().zip(wb) {
                for (o, &r) in out.iter_mut().zip(row) {
                    *o += wj * r;
                }
            }
            out
        };
        let rail_ms: Vec<Vec<f64>> = w
            .iter()
            .map(|wb| band_field(&t.rail_mobility_sqr, wb))
            .collect();
        let sleeper_ms: Vec<Vec<f64>> = w
            .iter()
            .map(|wb| band_field(&t.sleeper_mobility_sqr, wb))
            .collect();
        let field = VibrationField {
            position_m: t.field_x_m.clone(),
            rail_mean_square_m2_s2: rail_ms,
            sleeper_position_m: t.sleeper_x_m.clone(),
            sleeper_mean_square_m2_s2: sleeper_ms,
            free_rail_m: t.free_rail_m,
        };
        Self::results(t, rail_power_w, sleeper_power_w, field)
    }

    fn results(
        t: &TrackTransfer,
        rail_power_w: Vec<f64>,
        sleeper_power_w: Vec<f64>,
        field: VibrationField,
    ) -> Result<NoiseResults, NoiseError> {
        let (drop, drop_band) = field.end_drop_db(&t.bands);
        Ok(NoiseResults {
            bands: t.bands.clone(),
            rail_power_w,
            sleeper_power_w,
            field_end_drop_db: drop,
            field_end_drop_band_hz: drop_band,
            field,
            wheel: None,
        })
    }
}

/// Band mean squares of the rail and sleeper velocities over the analysis window.
#[derive(Debug, Clone, PartialEq)]
pub struct VibrationField {
    /// Rail positions in m (0.1 m apart over the whole field track).
    pub position_m: Vec<f64>,
    /// Rail velocity mean square in (m/s)^2, `[band][position]`.
    pub rail_mean_square_m2_s2: Vec<Vec<f64>>,
    /// Sleeper centres in m.
    pub sleeper_position_m: Vec<f64>,
    /// Sleeper velocity mean square in (m/s)^2, `[band][sleeper]`.
    pub sleeper_mean_square_m2_s2: Vec<Vec<f64>>,
    /// Inner edges of the absorbing zones (the rail ends without them), m.
    pub free_rail_m: (f64, f64),
}

impl VibrationField {
    /// Smallest fall in dB over the bands of the rail velocity level from its largest value
    /// on the free rail to the larger of the two values at the absorbing zones' inner edges,
    /// and the nominal centre of that band.
    pub fn end_drop_db(&self, bands: &[ThirdOctaveBand]) -> (f64, f64) {
        let (a, b) = self.free_rail_m;
        let nearest = |x: f64| {
            self.position_m
                .iter()
                .enumerate()
                .min_by(|p, q| (p.1 - x).abs().total_cmp(&(q.1 - x).abs()))
                .map_or(0, |(i, _)| i)
        };
        let (ia, ib) = (nearest(a), nearest(b));
        let mut worst = (f64::INFINITY, f64::NAN);
        for (band, ms) in bands.iter().zip(&self.rail_mean_square_m2_s2) {
            let peak = ms[ia..=ib].iter().copied().fold(0.0, f64::max);
            let edge = ms[ia].max(ms[ib]);
            let drop = 10.0 * (peak / edge).log10();
            if drop < worst.0 || worst.1.is_nan() {
                worst = (drop, band.nominal_centre_hz());
            }
        }
        worst
    }
}

/// Sound power of one rail and its half sleepers under one contact model's force.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseResults {
    /// The bands.
    pub bands: Vec<ThirdOctaveBand>,
    /// Rail sound power per band, averaged over the analysis window, W.
    pub rail_power_w: Vec<f64>,
    /// Sound power of all half sleepers per band, W.
    pub sleeper_power_w: Vec<f64>,
    /// Smallest fall of the rail velocity level before the absorbing zones, dB
    /// ([`VibrationField::end_drop_db`]).
    pub field_end_drop_db: f64,
    /// The band where that fall is smallest (nominal centre, Hz).
    pub field_end_drop_band_hz: f64,
    /// The vibration field.
    pub field: VibrationField,
    /// The flexible wheel's band power ([`wheel_power`]); `None` for the rigid wheel, whose
    /// radiation is not modelled.
    pub wheel: Option<wheel_power::WheelPower>,
}

/// Level in dB re 1e-12 W.
pub fn power_level_db(w: f64) -> f64 {
    level_db(w, POWER_REFERENCE_W.sqrt())
}

/// A-weighted energy sum over bands (A-weighting at the exact band centres), dB re 1e-12 W.
pub fn a_weighted_level_db(bands: &[ThirdOctaveBand], power_w: &[f64]) -> f64 {
    let sum: f64 = bands
        .iter()
        .zip(power_w)
        .map(|(b, w)| w * 10f64.powf(a_weighting_db(b.centre_hz()) / 10.0))
        .sum();
    power_level_db(sum)
}

impl NoiseResults {
    /// Rail plus sleepers per band, W.
    pub fn track_power_w(&self) -> Vec<f64> {
        self.rail_power_w
            .iter()
            .zip(&self.sleeper_power_w)
            .map(|(a, b)| a + b)
            .collect()
    }

    /// Rail band levels, dB re 1e-12 W.
    pub fn rail_db(&self) -> Vec<f64> {
        self.rail_power_w
            .iter()
            .map(|&w| power_level_db(w))
            .collect()
    }

    /// Sleeper band levels, dB re 1e-12 W.
    pub fn sleeper_db(&self) -> Vec<f64> {
        self.sleeper_power_w
            .iter()
            .map(|&w| power_level_db(w))
            .collect()
    }

    /// Track (rail + sleepers) band levels, dB re 1e-12 W.
    pub fn track_db(&self) -> Vec<f64> {
        self.track_power_w()
            .iter()
            .map(|&w| power_level_db(w))
            .collect()
    }

    /// A-weighted rail sound power level, dB(A) re 1e-12 W.
    pub fn rail_lwa_db(&self) -> f64 {
        a_weighted_level_db(&self.bands, &self.rail_power_w)
    }

    /// A-weighted sleeper sound power level, dB(A) re 1e-12 W.
    pub fn sleeper_lwa_db(&self) -> f64 {
        a_weighted_level_db(&self.bands, &self.sleeper_power_w)
    }

    /// A-weighted track sound power level, dB(A) re 1e-12 W.
    pub fn track_lwa_db(&self) -> f64 {
        a_weighted_level_db(&self.bands, &self.track_power_w())
    }

    /// Unweighted track sound power level over the bands, dB re 1e-12 W.
    pub fn track_lw_db(&self) -> f64 {
        power_level_db(self.track_power_w().iter().sum())
    }

    /// The wheel's band levels, dB re 1e-12 W (flexible wheel only).
    pub fn wheel_db(&self) -> Option<Vec<f64>> {
        let w = self.wheel.as_ref()?;
        Some(
            w.total_power_w()
                .iter()
                .map(|&x| power_level_db(x))
                .collect(),
        )
    }

    /// Wheel plus rail plus sleepers per band, W (flexible wheel only).
    pub fn total_power_w(&self) -> Option<Vec<f64>> {
        let w = self.wheel.as_ref()?;
        Some(
            self.track_power_w()
                .iter()
                .zip(w.total_power_w())
                .map(|(t, w)| t + w)
                .collect(),
        )
    }

    /// Total band levels, dB re 1e-12 W (flexible wheel only).
    pub fn total_db(&self) -> Option<Vec<f64>> {
        Some(
            self.total_power_w()?
                .iter()
                .map(|&x| power_level_db(x))
                .collect(),
        )
    }

    /// A-weighted wheel sound power level, dB(A) re 1e-12 W (flexible wheel only).
    pub fn wheel_lwa_db(&self) -> Option<f64> {
        Some(self.wheel.as_ref()?.lwa_db())
    }

    /// A-weighted sound power level of wheel, rail and sleepers, dB(A) re 1e-12 W (flexible
    /// wheel only).
    pub fn total_lwa_db(&self) -> Option<f64> {
        Some(a_weighted_level_db(&self.bands, &self.total_power_w()?))
    }

    /// Whether the field is complete (drop of at least [`MIN_FIELD_END_DROP_DB`]).
    pub fn field_complete(&self) -> bool {
        self.field_end_drop_db >= MIN_FIELD_END_DROP_DB
    }
}
