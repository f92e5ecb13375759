//! Consistency between keys of different sections: combinations that make a run meaningless
//! are errors naming the keys; combinations under which a run is valid but doubtful are
//! warnings ([`ScenarioWarning`], written to stderr and to `summary.json`). The rules are
//! listed in docs/scenario.md ("Consistency rules"), next to the keys.
//!
//! Rules checked here, from the keys alone (the contact layer adds those that need the
//! Hertz contact length, [`super::Scenario::contact_length_findings`]):
//! - the highest band's upper edge f_m 10^(1/20) (IEC 61260-1) lies below the Nyquist
//!   frequency 1 / (2 h) of the time step;
//! - the mesh represents the analysed bands: `mesh.max_frequency_hz` >= `signal.band_max_hz`
//!   (the element-length rule of `[mesh]` then holds up to the highest band; `[mesh]` also
//!   keeps every element within [`MAX_ELEMENT_OF_SLEEPER_SPACING`] of the sleeper spacing);
//! - the wheel's whole path (run-in and window) lies in the fine mesh zone;
//! - the travel per time step V h against the smallest feature of the wheel surface: fewer
//!   than [`MIN_STEPS_PER_FLAT`] steps over the shortest theoretical flat is an error (the
//!   impact is not resolved: forces many times too large), fewer than
//!   [`GOOD_STEPS_PER_FLAT`] a warning; fewer than [`MIN_STEPS_PER_WAVELENGTH`] steps per
//!   shortest roughness wavelength (with roughness on) a warning;
//! - noise bands above the mesh's frequency (`noise.band_max_hz` > `mesh.max_frequency_hz`,
//!   with the noise on) are a warning: the signal bands are held to the mesh (an error), the
//!   noise bands may reach above it for a study of the trend, flagged.

use super::{Scenario, ScenarioError, Validation};
use serde::Serialize;

/// Fewer time steps than this over the shortest theoretical flat is refused.
pub const MIN_STEPS_PER_FLAT: f64 = 4.0;
/// Fewer time steps than this over the shortest theoretical flat gives a warning (the
/// default 50 mm flat at 60.5 km/h and 20 us has 149; a time step twice the default moves the
/// band levels by up to 0.6 dB, docs/benchmarks.md).
pub const GOOD_STEPS_PER_FLAT: f64 = 20.0;
/// Fewer time steps than this per shortest roughness wavelength gives a warning.
pub const MIN_STEPS_PER_WAVELENGTH: f64 = 4.0;
/// Fewer time steps than this over the Hertz contact length 2a is refused (the wheel jumps
/// over the contact patch).
pub const MIN_STEPS_PER_CONTACT_LENGTH: f64 = 1.0;
/// Fewer time steps than this over the Hertz contact length 2a gives a warning (the default
/// has 29).
pub const GOOD_STEPS_PER_CONTACT_LENGTH: f64 = 10.0;
/// Largest element length as a fraction of the sleeper spacing.
pub const MAX_ELEMENT_OF_SLEEPER_SPACING: f64 = 0.25;

/// A run that is valid but doubtful: the keys involved and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScenarioWarning {
    /// The dotted keys whose combination is doubtful.
    pub keys: Vec<String>,
    /// What is doubtful and what would be better.
    pub message: String,
}

impl std::fmt::Display for ScenarioWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({})", self.message, self.keys.join(", "))
    }
}

/// Upper edge in Hz of the one-third-octave band containing `f_hz` (base-10 bands of
/// IEC 61260-1: exact centre 1000 10^(m/10), edges 10^(+-1/20) of it).
fn band_upper_edge_hz(f_hz: f64) -> f64 {
    let m = (10.0 * (f_hz / 1000.0).log10()).round();
    1000.0 * 10f64.powf((2.0 * m + 1.0) / 20.0)
}

impl Scenario {
    /// The travel per time step V h in m.
    pub fn travel_per_step_m(&self) -> f64 {
        self.vehicle.speed_m_s * self.simulation.time_step_s
    }

    /// The cross-section errors of the module documentation, in the order that blames the
    /// primary cause (the analysis range, the mesh, the path, the surface).
    pub(crate) fn validate_consistency(&self) -> Validation {
        let h = self.simulation.time_step_s;
        let nyquist = 0.5 / h;
        let top = band_upper_edge_hz(self.signal.band_max_hz);
        if top >= nyquist {
            return Err(ScenarioError::inconsistent(
                &["signal.band_max_hz", "simulation.time_step_s"],
                format!(
                    "the band of signal.band_max_hz = {} Hz reaches {top:.1} Hz, above the \
                     Nyquist frequency {nyquist:.1} Hz of simulation.time_step_s = {h} s: lower \
                     the band or the time step (at most {:.3e} s)",
                    self.signal.band_max_hz,
                    0.5 / top
                ),
            ));
        }
        if self.mesh.max_frequency_hz < self.signal.band_max_hz {
            return Err(ScenarioError::inconsistent(
                &["mesh.max_frequency_hz", "signal.band_max_hz"],
                format!(
                    "mesh.max_frequency_hz = {} Hz is below the highest analysed band \
                     signal.band_max_hz = {} Hz: the mesh must represent every analysed band",
                    self.mesh.max_frequency_hz, self.signal.band_max_hz
                ),
            ));
        }
        let c = 2.0 * std::f64::consts::PI * self.vehicle.wheel_radius_m;
        let sim = &self.simulation;
        let half_window = 0.5 * sim.revolutions * c;
        let from = sim.flat_impact_position_m - half_window - sim.run_in_m;
        let to = sim.flat_impact_position_m + half_window;
        let fine = self.mesh.fine_zone_half_length_m;
        if from < -fine || to > fine {
            return Err(ScenarioError::inconsistent(
                &[
                    "simulation.revolutions",
                    "simulation.run_in_m",
                    "simulation.flat_impact_position_m",
                    "mesh.fine_zone_half_length_m",
                ],
                format!(
                    "the wheel runs from x = {from:.3} m to {to:.3} m ({} revolutions of \
                     {c:.4} m around the impact at {} m, after a run-in of {} m), beyond the \
                     fine mesh zone |x| <= {fine} m: enlarge the zone or shorten the run",
                    sim.revolutions, sim.flat_impact_position_m, sim.run_in_m
                ),
            ));
        }
        let travel = self.travel_per_step_m();
        if let Some((i, flat)) = self.shortest_flat() {
            let steps = flat.length_m / travel;
            if steps < MIN_STEPS_PER_FLAT {
                return Err(ScenarioError::inconsistent(
                    &[
                        &format!("wheel_surface.flats[{i}].length_m"),
                        "vehicle.speed_m_s",
                        "simulation.time_step_s",
                    ],
                    format!(
                        "the wheel travels {:.3} mm per time step ({} m/s x {h} s), {steps:.2} \
                         steps over the {} mm flat: at least {MIN_STEPS_PER_FLAT} are needed \
                         to resolve the impact (time step at most {:.3e} s)",
                        travel * 1e3,
                        self.vehicle.speed_m_s,
                        flat.length_m * 1e3,
                        flat.length_m / (GOOD_STEPS_PER_FLAT * self.vehicle.speed_m_s)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The shortest theoretical flat, with its index.
    fn shortest_flat(&self) -> Option<(usize, &super::FlatConfig)> {
        self.wheel_surface
            .flats
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.length_m.total_cmp(&b.1.length_m))
    }

    /// The doubtful combinations of keys alone (module documentation).
    pub fn warnings(&self) -> Vec<ScenarioWarning> {
        let mut out = Vec::new();
        let travel = self.travel_per_step_m();
        let h = self.simulation.time_step_s;
        if let Some((i, flat)) = self.shortest_flat() {
            let steps = flat.length_m / travel;
            if steps < GOOD_STEPS_PER_FLAT {
                out.push(ScenarioWarning {
                    keys: vec![
                        format!("wheel_surface.flats[{i}].length_m"),
                        "vehicle.speed_m_s".into(),
                        "simulation.time_step_s".into(),
                    ],
                    message: format!(
                        "only {steps:.1} time steps over the {} mm flat ({:.3} mm travel per \
                         step): the impact force is coarsely resolved; a time step of at most \
                         {:.3e} s gives {GOOD_STEPS_PER_FLAT}",
                        flat.length_m * 1e3,
                        travel * 1e3,
                        flat.length_m / (GOOD_STEPS_PER_FLAT * self.vehicle.speed_m_s)
                    ),
                });
            }
        }
        let r = &self.wheel_surface.roughness;
        if r.rms_m > 0.0 && r.min_wavelength_m / travel < MIN_STEPS_PER_WAVELENGTH {
            out.push(ScenarioWarning {
                keys: vec![
                    "wheel_surface.roughness.min_wavelength_m".into(),
                    "vehicle.speed_m_s".into(),
                    "simulation.time_step_s".into(),
                ],
                message: format!(
                    "{:.1} time steps per shortest roughness wavelength {} m ({:.3} mm travel \
                     per step, {h} s): the shortest wavelengths are not resolved",
                    r.min_wavelength_m / travel,
                    r.min_wavelength_m,
                    travel * 1e3
                ),
            });
        }
        if self.noise.enabled && self.noise.band_max_hz > self.mesh.max_frequency_hz {
            out.push(ScenarioWarning {
                keys: vec!["noise.band_max_hz".into(), "mesh.max_frequency_hz".into()],
                message: format!(
                    "the noise bands reach {} Hz, above the {} Hz the track mesh is built for: \
                     the rail's response and sound power in the bands above are not resolved \
                     by the mesh (raise mesh.max_frequency_hz, or lower noise.band_max_hz)",
                    self.noise.band_max_hz, self.mesh.max_frequency_hz
                ),
            });
        }
        out
    }

    /// The rules on the travel per time step against the Hertz contact length `2 a`
    /// (`contact_length_m`, from the contact layer at the static load): an error when the
    /// wheel jumps over the patch in one step, else the warnings.
    pub fn contact_length_findings(
        &self,
        contact_length_m: f64,
    ) -> Result<Vec<ScenarioWarning>, ScenarioError> {
        let travel = self.travel_per_step_m();
        let steps = contact_length_m / travel;
        let keys = ["vehicle.speed_m_s", "simulation.time_step_s"];
        if steps < MIN_STEPS_PER_CONTACT_LENGTH {
            return Err(ScenarioError::inconsistent(
                &keys,
                format!(
                    "the wheel travels {:.3} mm per time step, more than the {:.3} mm contact \
                     length at the static load: the contact is skipped between steps (time \
                     step at most {:.3e} s)",
                    travel * 1e3,
                    contact_length_m * 1e3,
                    contact_length_m / (GOOD_STEPS_PER_CONTACT_LENGTH * self.vehicle.speed_m_s)
                ),
            ));
        }
        if steps < GOOD_STEPS_PER_CONTACT_LENGTH {
            return Ok(vec![ScenarioWarning {
                keys: keys.iter().map(|k| k.to_string()).collect(),
                message: format!(
                    "only {steps:.1} time steps over the {:.3} mm contact length ({:.3} mm \
                     travel per step): the contact filtering of short wavelengths is coarsely \
                     resolved; a time step of at most {:.3e} s gives {GOOD_STEPS_PER_CONTACT_LENGTH}",
                    contact_length_m * 1e3,
                    travel * 1e3,
                    contact_length_m / (GOOD_STEPS_PER_CONTACT_LENGTH * self.vehicle.speed_m_s)
                ),
            }]);
        }
        Ok(Vec::new())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_edges_follow_iec_61260() {
        // 5 kHz band: exact centre 1000 10^0.7 = 5011.9 Hz, upper edge 5623.4 Hz.
        assert!((band_upper_edge_hz(5000.0) - 5623.413).abs() < 1e-3);
        assert!((band_upper_edge_hz(1000.0) - 1122.018).abs() < 1e-3);
    }
}
