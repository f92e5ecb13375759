//! What the noise and pass-by stages of a run read from a scenario: the plain values the
//! `noise` and `passby` modules take, built here so that those modules know nothing of a
//! scenario as a whole.

use crate::Scenario;
use crate::noise::field::SOLVES_PER_BAND;
use crate::noise::moving::LOAD_NODES_PER_BAY;
use crate::noise::{FIELD_TRACK_LENGTH_M, NoiseError, NoiseParams, NoiseSpec, NoiseStage};
use crate::passby::synthesis::PassByGeometry;
use crate::passby::track::MAX_STEP_S;
use crate::passby::{AcousticMedium, FarSide, Ground, PassByParams};
use crate::scenario::{self, GroundKind};
use crate::simulation::{run_layout, track_spec};
use crate::track::ModalCache;

/// The noise parameters of `s`: the `[noise]` section, the impact position
/// `simulation.flat_impact_position_m` (the anchor of the load nodes), the wheel's path over
/// the analysis window and load nodes a sleeper bay / [`LOAD_NODES_PER_BAY`] apart.
pub fn noise_params(s: &Scenario) -> NoiseParams {
    let n = &s.noise;
    // The window does not depend on where the flat sits on the wheel.
    let layout = run_layout(s, 0.0);
    NoiseParams {
        air_density_kg_m3: n.air_density_kg_m3,
        sound_speed_m_s: n.sound_speed_m_s,
        rail_radiation: n.rail_radiation,
        rail_radiating_width_m: n.rail_radiating_width_m,
        rail_equivalent_radius_m: n.rail_equivalent_radius_m,
        sleeper_radiating_area_m2: n.sleeper_radiating_area_m2,
        band_min_hz: n.band_min_hz,
        band_max_hz: n.band_max_hz,
        force_position_m: s.simulation.flat_impact_position_m,
        path_start_m: layout.window_start_x_m,
        path_end_m: layout.window_end_x_m,
        load_spacing_m: s.support.sleeper_spacing_m / LOAD_NODES_PER_BAY as f64,
    }
}

/// The noise stage a run of `s` needs: its track lengthened to [`FIELD_TRACK_LENGTH_M`],
/// [`noise_params`] and [`SOLVES_PER_BAND`] solves per band. It does not depend on the speed,
/// the wheel's mass or load, its surface, the contact or the modes.
pub fn noise_spec(s: &Scenario) -> NoiseSpec {
    NoiseSpec::new(
        track_spec(s).lengthened(FIELD_TRACK_LENGTH_M),
        noise_params(s),
        SOLVES_PER_BAND,
    )
}

/// The noise stage of [`noise_spec`] of `s`, read from or stored in the directory `cache`
/// names ([`ModalCache::directory`], as the modal bases; [`ModalCache::Off`] touches no file),
/// else built ([`NoiseStage::load_or_compute`]).
pub fn noise_stage(s: &Scenario, cache: &ModalCache) -> Result<NoiseStage, NoiseError> {
    NoiseStage::load_or_compute(&noise_spec(s), cache.directory(&s.modes).as_deref())
}

/// [`noise_spec`] of `s` as a key (its JSON): runs whose scenarios have the same key can share
/// one [`crate::noise::NoiseStage`] ([`crate::simulation::Prepared::run_on_sharing_noise`]).
pub fn noise_stage_key(s: &Scenario) -> String {
    // Plain data with finite floats always serialises; an error would only shorten the key.
    serde_json::to_string(&noise_spec(s)).unwrap_or_default()
}

/// The pass-by settings of `s`: the `[noise]` and `[noise.receiver]` sections, the speed and
/// the impact position; the microphone is `distance_m - rail_offset_m` from the modelled rail
/// and `distance_m + rail_offset_m` from the far rail; the wheel's centre is its radius above
/// the rail head.
pub fn passby_params(s: &Scenario) -> PassByParams {
    let n = &s.noise;
    let r = &n.receiver;
    PassByParams {
        geometry: PassByGeometry {
            distance_m: r.rail_distance_m(),
            height_m: r.height_m,
            ground: match r.ground {
                GroundKind::Reflecting => Ground::Reflecting,
                GroundKind::Free => Ground::FreeField,
            },
            medium: AcousticMedium {
                density_kg_m3: n.air_density_kg_m3,
                sound_speed_m_s: n.sound_speed_m_s,
            },
        },
        train_length_m: n.train_length_m,
        speed_m_s: s.vehicle.speed_m_s,
        force_position_m: s.simulation.flat_impact_position_m,
        max_step_s: MAX_STEP_S,
        range_factor: 1.0,
        far_side: match n.far_side {
            scenario::FarSide::None => FarSide::None,
            scenario::FarSide::Baseline => FarSide::Baseline,
            scenario::FarSide::Same => FarSide::Same,
        },
        far_distance_m: r.far_rail_distance_m(),
        wheel_centre_height_m: s.vehicle.wheel_radius_m,
    }
}
