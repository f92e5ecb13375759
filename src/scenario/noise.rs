//! Scenario section `[noise]`: sound power radiated by the rail and the half sleepers
//! (docs/noise.md).

use super::receiver::ReceiverConfig;
use super::{ScenarioError, Validation, within};
use serde::{Deserialize, Serialize};

/// How the rail's sound power is obtained from its vibration field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RailRadiation {
    /// 2.5D form: each supersonic wavenumber component of the field radiates as a cylinder
    /// at its reduced transverse wavenumber; subsonic components radiate nothing.
    #[serde(rename = "wavenumber")]
    Wavenumber,
    /// sigma_2D(f) times the spatial integral of the mean-square velocity.
    #[serde(rename = "2d")]
    TwoD,
}

impl RailRadiation {
    /// The key's value: `wavenumber` or `2d`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Wavenumber => "wavenumber",
            Self::TwoD => "2d",
        }
    }
}

/// What the far side of the track (the other rail, the other wheel of the wheelset) adds to
/// the pass-by (docs/passby.md, "The wheel and the far side").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FarSide {
    /// Only the near rail and wheel.
    #[serde(rename = "none")]
    None,
    /// The far wheel rolls without a flat: the far rail and wheel radiate the rolling-noise
    /// baseline (needs `noise.baseline = true`).
    #[serde(rename = "baseline")]
    Baseline,
    /// The far wheel carries the same flat (a locked, sliding wheelset flats both wheels).
    #[serde(rename = "same")]
    Same,
}

impl FarSide {
    /// The key's value: `none`, `baseline` or `same`.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Baseline => "baseline",
            Self::Same => "same",
        }
    }
}

/// Sound power of one rail and its half sleepers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseConfig {
    /// Compute the vibration field and the sound power (`railimpact run`).
    pub enabled: bool,
    /// Air density rho0 in kg/m^3 (1.21: air at 20 degC, 101.3 kPa).
    pub air_density_kg_m3: f64,
    /// Speed of sound c0 in m/s (343: air at 20 degC).
    pub sound_speed_m_s: f64,
    /// Rail radiation model: `"wavenumber"` (2.5D, default) or `"2d"`.
    pub rail_radiation: RailRadiation,
    /// Vertical radiating width b of the rail in m (0.40 for a 50–60 kg/m rail).
    pub rail_radiating_width_m: f64,
    /// Radius a in m of the circular cylinder whose sigma_2D stands for the rail's.
    pub rail_equivalent_radius_m: f64,
    /// Exposed (radiating) area S_s of one half sleeper in m^2.
    pub sleeper_radiating_area_m2: f64,
    /// Lowest one-third-octave band centre of the noise bands in Hz.
    pub band_min_hz: f64,
    /// Highest one-third-octave band centre of the noise bands in Hz.
    pub band_max_hz: f64,
    /// Combined wheel/rail roughness added to the wheel/rail gap of both contact models:
    /// [`ISO3095_ROUGHNESS`] (the ISO 3095:2013 limit spectrum), [`NO_ROUGHNESS`], or a CSV
    /// path (relative to the scenario file) of one-third-octave levels
    /// `wavelength_m,level_db` (dB re 1 um).
    pub roughness: String,
    /// Seed of the random phases of the roughness profile (the same seed, the same profile).
    pub roughness_seed: u64,
    /// Repeat each model's run without the measured map and the theoretical flats but with
    /// the roughness: the rolling-noise baseline.
    pub baseline: bool,
    /// Length of the train in m for the pass-by time T_p = L / V of L_Aeq (26: one
    /// vehicle, one flatted wheel).
    pub train_length_m: f64,
    /// The far rail and wheel in the pass-by: `"same"` (default), `"baseline"` or `"none"`;
    /// sound power stays per wheel and per rail.
    pub far_side: FarSide,
    /// The pass-by microphone (`[noise.receiver]`).
    pub receiver: ReceiverConfig,
}

/// `noise.roughness` value of the built-in ISO 3095:2013 limit spectrum.
pub const ISO3095_ROUGHNESS: &str = "iso3095";

/// `noise.roughness` value for no roughness (a smooth rail, the paper's case).
pub const NO_ROUGHNESS: &str = "none";

impl Default for NoiseConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            air_density_kg_m3: 1.21,
            sound_speed_m_s: 343.0,
            rail_radiation: RailRadiation::Wavenumber,
            rail_radiating_width_m: 0.40,
            rail_equivalent_radius_m: 0.050,
            sleeper_radiating_area_m2: 0.33,
            band_min_hz: 50.0,
            band_max_hz: 5000.0,
            roughness: ISO3095_ROUGHNESS.to_string(),
            roughness_seed: 1,
            baseline: true,
            train_length_m: 26.0,
            far_side: FarSide::Same,
            receiver: ReceiverConfig::default(),
        }
    }
}

impl NoiseConfig {
    /// Ranges of every key. Whether the highest band lies below the Nyquist frequency of
    /// `simulation.time_step_s` is checked when the noise is computed (a scenario used only
    /// for its track must not be refused for it).
    pub(crate) fn validate(&self) -> Validation {
        within("noise.air_density_kg_m3", self.air_density_kg_m3, 0.5, 2.0)?;
        within("noise.sound_speed_m_s", self.sound_speed_m_s, 250.0, 450.0)?;
        within(
            "noise.rail_radiating_width_m",
            self.rail_radiating_width_m,
            0.01,
            1.0,
        )?;
        within(
            "noise.rail_equivalent_radius_m",
            self.rail_equivalent_radius_m,
            0.005,
            0.5,
        )?;
        within(
            "noise.sleeper_radiating_area_m2",
            self.sleeper_radiating_area_m2,
            0.01,
            2.0,
        )?;
        within("noise.band_min_hz", self.band_min_hz, 10.0, 20_000.0)?;
        if !(self.band_max_hz.is_finite()
            && self.band_max_hz >= self.band_min_hz
            && self.band_max_hz <= 20_000.0)
        {
            return Err(ScenarioError::invalid(
                "noise.band_max_hz",
                self.band_max_hz,
                format!(
                    "a value in [noise.band_min_hz = {}, 20000]",
                    self.band_min_hz
                ),
            ));
        }
        if self.roughness.trim().is_empty() {
            return Err(ScenarioError::invalid(
                "noise.roughness",
                "\"\"",
                format!(
                    "\"{ISO3095_ROUGHNESS}\", \"{NO_ROUGHNESS}\" or the path of a CSV file \
                     `wavelength_m,level_db`"
                ),
            ));
        }
        if self.enabled && self.baseline && self.roughness.trim() == NO_ROUGHNESS {
            return Err(ScenarioError::inconsistent(
                &["noise.baseline", "noise.roughness"],
                format!(
                    "a rolling-noise baseline needs a roughness: set noise.roughness (e.g. \
                     \"{ISO3095_ROUGHNESS}\") or noise.baseline = false"
                ),
            ));
        }
        within("noise.train_length_m", self.train_length_m, 1.0, 5000.0)?;
        if self.enabled && self.far_side == FarSide::Baseline && !self.baseline {
            return Err(ScenarioError::inconsistent(
                &["noise.far_side", "noise.baseline"],
                "noise.far_side = \"baseline\" makes the far rail and wheel radiate the \
                 rolling-noise baseline: set noise.baseline = true, or noise.far_side = \
                 \"same\" or \"none\""
                    .to_string(),
            ));
        }
        self.receiver.validate()
    }
}
