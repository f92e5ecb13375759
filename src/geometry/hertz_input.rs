//! The Hertz model's input: running line -> (curvature processing) -> (mattress filter).
//!
//! Convention for the interaction: the result r_eq(s) has the sign of the wheel's radial
//! deviation (negative over a flat) and enters the Hertz law as
//!
//!   F = C_H max(0, delta + r_eq(s_c))^1.5,   delta = u_w - u_r (approach, towards the rail > 0),
//!
//! i.e. h = -r_eq in the notation of the profile difference (the paper's eq. 10 writes
//! u_w - u_r - r with r = -r_eq). The line is periodic over 2 pi R and sampled evenly at the
//! scenario's `wheel_surface.line_spacing_m` (0.25 mm by default, at most 1 mm); between
//! samples it is linear ([`RoughnessLine::value_at`]).
//!
//! With both switches on (the paper's chain) the mattress filters the trajectory. Over a
//! deep flat the bed of reduced radius R' cannot follow the trajectory's V-shaped bottom
//! (slopes +-L/2R) and lifts it by several static approaches (default map: 0.723 -> 0.507 mm;
//! 50 mm fresh flat: 0.676 -> 0.431 mm), more than the elastic correction of a rigid-wheel
//! trajectory should be (~delta0 = 50 um). Filtering the running line instead
//! (`curvature_processing = false`) gives 0.716 mm and 0.669 mm.

use super::GeometryError;
use super::line::RoughnessLine;
use super::mattress::MattressBed;
use super::profile_difference::ContactGeometry;
use super::trajectory::trajectory;
use crate::scenario::HertzInputConfig;

/// The three stages along the running line, on the same sampling.
#[derive(Debug, Clone, PartialEq)]
pub struct HertzInputs {
    /// The wheel surface on the running line, r(s, running_line_y), m.
    pub running_line: RoughnessLine,
    /// The rigid-wheel centre trajectory over the running line (curvature processing), m.
    pub trajectory: RoughnessLine,
    /// The mattress-filtered equivalent roughness, of the trajectory when
    /// `curvature_processing` is on, of the running line otherwise, m.
    pub mattress: RoughnessLine,
}

impl HertzInputs {
    /// All three stages for `geometry` on `n_samples` points around the circumference.
    pub fn compute(
        geometry: &ContactGeometry,
        bed: &MattressBed,
        config: &HertzInputConfig,
        n_samples: usize,
    ) -> Result<Self, GeometryError> {
        let running_line = geometry.running_line(n_samples);
        let trajectory = trajectory(&running_line, geometry.radius_m())?;
        let mattress = bed.filter(if config.curvature_processing {
            &trajectory
        } else {
            &running_line
        })?;
        Ok(Self {
            running_line,
            trajectory,
            mattress,
        })
    }
}

/// The equivalent roughness the Hertz model uses, with the two switches of
/// `contact.hertz`: the running line, optionally curvature-processed, optionally
/// mattress-filtered (in that order), on `n_samples` points around the circumference.
pub fn hertz_input(
    geometry: &ContactGeometry,
    bed: &MattressBed,
    config: &HertzInputConfig,
    n_samples: usize,
) -> Result<RoughnessLine, GeometryError> {
    let mut line = geometry.running_line(n_samples);
    if config.curvature_processing {
        line = trajectory(&line, geometry.radius_m())?;
    }
    if config.mattress_filter {
        line = bed.filter(&line)?;
    }
    Ok(line)
}
