//! The pass-by of a run: the track's radiating field as sources moving with the wheel, the
//! emission envelope of the impacts, and the levels at the microphone for every contact
//! model and its rolling-noise baseline (docs/passby.md, "The pass-by of a run").
//!
//! Sources, from each model's [`NoiseResults`] (the field of a load at the impact position
//! x0, averaged over the analysis window):
//!
//! - the rail as a line of incoherent point sources at the field positions x_i, band b
//!   carrying W_rail,b <v^2>_b(x_i) dx_i / sum_j <v^2>_b(x_j) dx_j: the rail power split along
//!   the rail in proportion to its 2D-radiated power density sigma_2D rho0 c0 b <v^2>_b(x)
//!   (sigma_2D, rho0 c0 and b are the same at every x, so they cancel), scaled so that the
//!   sources sum to the model's rail power (whichever rail radiation model computed it);
//!   dx_i the trapezoidal width of the sample;
//! - each half sleeper k as a point source of rho0 c0 S_s sigma_s <v_s^2>_{b,k}, i.e. the
//!   sleeper power split in proportion to its sleepers' mean squares.
//!
//! All sit at rail-head height at the offset x - x0 from the wheel and move with it (the
//! field of the n-th impact, at x0 + n 2 pi R, stands where it struck; averaged over a
//! revolution it travels with the wheel). The flexible wheel adds a source at its centre
//! (radial power omnidirectional, axial power a dipole along the axle, its envelope from its
//! modes), and [`FarSide`] the far rail and wheel ([`track_pass_by`]; docs/passby.md, "The
//! wheel and the far side"). The rigid wheel's own radiation is not included (docs/noise.md).
//!
//! Emission envelope: the impact repeats once per revolution, and the window is whole
//! revolutions; within it the emission follows the instantaneous power of the dynamic contact
//! force, e(t) ~ (F(t) - mean F)^2, averaged over bins of the pass-by step and normalised to
//! mean 1, with t = 0 at the impact (so an impact strikes as the wheel passes the microphone's
//! foot). The rail rings for a few tens of milliseconds after the force has gone, so the true
//! emission is somewhat longer than the force pulse; the two limits bracket L_AFmax: this
//! envelope (shortest) and constant power (the time average; lower). SEL does not depend on
//! the envelope. A force that does not vary gives constant emission.
//!
//! Cost: sources x reception times square roots for the geometry (shared by all models and
//! baselines), a multiply-add per emission; the weakest sources (1e-4 of the power) are
//! dropped first ([`super::synthesis::DROPPED_POWER_FRACTION`]).

use super::synthesis::{Directivity, Emission, EmissionEnvelope, PassBy, PassByGeometry};
use super::synthesis::{PassByLevels, PassBySources, TimeGrid, a_weighted_p2};
use super::{PassByError, positive};
use crate::noise::NoiseResults;

/// Largest pass-by time step in s: the revolution is cut into bins no longer than this
/// (3.2 % of the F time constant). On the default run, halving it moves L_AFmax by at most
/// 0.04 dB and SEL by less than 0.001 dB (tests/passby_run.rs), at half the cost.
pub const MAX_STEP_S: f64 = 4e-3;

/// Settings of a run's pass-by (plain values; `crate::run::passby_params` reads them from a
/// scenario).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassByParams {
    /// Microphone, air and ground.
    pub geometry: PassByGeometry,
    /// Train length in m for T_p = L / V.
    pub train_length_m: f64,
    /// Wheel speed V in m/s.
    pub speed_m_s: f64,
    /// Position x0 of the load of the field, m (sources are at x - x0 from the wheel).
    pub force_position_m: f64,
    /// Largest pass-by time step, s ([`MAX_STEP_S`]).
    pub max_step_s: f64,
    /// The automatic time range ([`TimeGrid::automatic`]) times this factor (1; 2 doubles
    /// the distance range, for convergence checks).
    pub range_factor: f64,
    /// The sources on the far side of the track: the other rail and the other wheel of the
    /// wheelset.
    pub far_side: FarSide,
    /// Horizontal distance from the far rail (and the far wheel) to the microphone, m.
    pub far_distance_m: f64,
    /// Height of the wheel's centre above the rail head (the wheel's radius R), m.
    pub wheel_centre_height_m: f64,
}

/// What the far rail and the far wheel of the wheelset radiate in the pass-by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FarSide {
    /// Nothing: the near rail (and wheel) alone.
    None,
    /// The far wheel rolls without a flat: the far rail and wheel radiate each model's
    /// rolling-noise baseline (which must have been computed).
    Baseline,
    /// The far wheel carries the same flat: the near side's sources, at the far distance.
    Same,
}

impl PassByParams {
    /// Pass-by time T_p = L / V, s.
    pub fn pass_time_s(&self) -> f64 {
        self.train_length_m / self.speed_m_s
    }
}

/// One emission case of a run: a model's (or its baseline's) field and sound power, and its
/// contact force over the analysis window.
#[derive(Debug, Clone, Copy)]
pub struct PassByCase<'a> {
    /// The field and sound power.
    pub noise: &'a NoiseResults,
    /// Contact force over the analysis window, N.
    pub force_n: &'a [f64],
    /// Its sample rate, Hz.
    pub sample_rate_hz: f64,
}

/// The window of the force histories: whole revolutions, with the impact inside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmissionWindow {
    /// Duration of the window, s (the envelope's period).
    pub period_s: f64,
    /// Time of the impact after the window's start, s.
    pub impact_time_s: f64,
}

/// The pass-by of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct PassByResults {
    /// The settings.
    pub params: PassByParams,
    /// Reception times, wheel positions, and the levels of the track (rails and half
    /// sleepers, near and, per [`PassByParams::far_side`], far) of the models then the
    /// baselines.
    pub passby: PassBy,
    /// The wheel's levels (near and far wheel), in the order of `passby.levels`; empty for
    /// the rigid wheel (no wheel source).
    pub wheel: Vec<PassByLevels>,
    /// Track plus wheel, sample by sample, in the same order; empty for the rigid wheel.
    pub total: Vec<PassByLevels>,
    /// Number of models (the first entries of `passby.levels`).
    pub models: usize,
    /// Sources of each emission before the weakest were dropped (rail samples + sleepers).
    pub sources: usize,
}

impl PassByResults {
    /// The track's levels of the models, in the run's order.
    pub fn model_levels(&self) -> &[PassByLevels] {
        &self.passby.levels[..self.models]
    }

    /// The track's levels of the baselines (empty without a baseline), in the same order.
    pub fn baseline_levels(&self) -> &[PassByLevels] {
        &self.passby.levels[self.models..]
    }

    /// The wheel's levels of the models (empty for the rigid wheel).
    pub fn model_wheel_levels(&self) -> &[PassByLevels] {
        &self.wheel[..self.models.min(self.wheel.len())]
    }

    /// The wheel's levels of the baselines (empty for the rigid wheel or without a baseline).
    pub fn baseline_wheel_levels(&self) -> &[PassByLevels] {
        &self.wheel[self.models.min(self.wheel.len())..]
    }

    /// Track plus wheel of the models (empty for the rigid wheel).
    pub fn model_total_levels(&self) -> &[PassByLevels] {
        &self.total[..self.models.min(self.total.len())]
    }

    /// Track plus wheel of the baselines (empty for the rigid wheel or without a baseline).
    pub fn baseline_total_levels(&self) -> &[PassByLevels] {
        &self.total[self.models.min(self.total.len())..]
    }
}

/// The source offsets (rail samples, then sleepers) and their band powers
/// `[source][band]` for one field.
pub fn track_sources(
    noise: &NoiseResults,
    force_position_m: f64,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), PassByError> {
    let f = &noise.field;
    let nb = noise.bands.len();
    let x = &f.position_m;
    if f.rail_mean_square_m2_s2.len() != nb
        || f.sleeper_mean_square_m2_s2.len() != nb
        || f.rail_mean_square_m2_s2.iter().any(|r| r.len() != x.len())
        || f.sleeper_mean_square_m2_s2
            .iter()
            .any(|r| r.len() != f.sleeper_position_m.len())
        || noise.rail_power_w.len() != nb
        || noise.sleeper_power_w.len() != nb
        || x.len() < 2
    {
        return Err(PassByError::invalid(
            "vibration field",
            format!("{} positions, {} bands", x.len(), nb),
            "at least 2 rail positions and one mean square per band, position and sleeper",
        ));
    }
    let width: Vec<f64> = (0..x.len())
        .map(|i| 0.5 * (x[(i + 1).min(x.len() - 1)] - x[i.saturating_sub(1)]))
        .collect();
    let share = |ms: &[f64], w: Option<&[f64]>| -> Vec<f64> {
        let weighted: Vec<f64> = match w {
            Some(w) => ms.iter().zip(w).map(|(m, w)| m * w).collect(),
            None => ms.to_vec(),
        };
        let total: f64 = weighted.iter().sum();
        weighted
            .iter()
            .map(|v| if total > 0.0 { v / total } else { 0.0 })
            .collect()
    };
    let ns = f.sleeper_position_m.len();
    let mut power = vec![vec![0.0; nb]; x.len() + ns];
    let bands = f
        .rail_mean_square_m2_s2
        .iter()
        .zip(&f.sleeper_mean_square_m2_s2)
        .zip(noise.rail_power_w.iter().zip(&noise.sleeper_power_w));
    for (b, ((rail_ms, sleeper_ms), (rail_w, sleeper_w))) in bands.enumerate() {
        for (p, s) in power.iter_mut().zip(share(rail_ms, Some(&width))) {
            p[b] = rail_w * s;
        }
        for (p, s) in power[x.len()..].iter_mut().zip(share(sleeper_ms, None)) {
            p[b] = sleeper_w * s;
        }
    }
    let offsets = x
        .iter()
        .chain(&f.sleeper_position_m)
        .map(|p| p - force_position_m)
        .collect();
    Ok((offsets, power))
}

/// The emission envelope of a contact force over the window: (F - mean F)^2 averaged over
/// `bins` equal bins of the period, bin k centred on `impact_time_s + k period / bins`;
/// `None` when the force does not vary.
pub fn force_envelope(
    force_n: &[f64],
    sample_rate_hz: f64,
    window: EmissionWindow,
    bins: usize,
) -> Result<Option<EmissionEnvelope>, PassByError> {
    if force_n.iter().any(|f| !f.is_finite()) {
        return Err(PassByError::invalid(
            "contact force over the window",
            format!("{} samples", force_n.len()),
            "finite values",
        ));
    }
    let mean = force_n.iter().sum::<f64>() / force_n.len().max(1) as f64;
    let power: Vec<f64> = force_n.iter().map(|f| (f - mean).powi(2)).collect();
    power_envelope("contact force", &power, sample_rate_hz, window, bins)
}

/// The emission envelope of an instantaneous power (any non-negative series proportional to
/// it, `what` naming it in errors) over the window, binned as [`force_envelope`]; `None`
/// when it is zero throughout.
pub fn power_envelope(
    what: &str,
    power: &[f64],
    sample_rate_hz: f64,
    window: EmissionWindow,
    bins: usize,
) -> Result<Option<EmissionEnvelope>, PassByError> {
    positive(&format!("{what} sample rate (Hz)"), sample_rate_hz)?;
    positive("window period (s)", window.period_s)?;
    let n = power.len();
    if n < bins || bins == 0 || power.iter().any(|p| !(p.is_finite() && *p >= 0.0)) {
        return Err(PassByError::invalid(
            format!("{what} over the window"),
            format!("{n} samples"),
            format!("finite values >= 0, at least one per envelope bin ({bins})"),
        ));
    }
    let h = window.period_s / bins as f64;
    let mut sum = vec![0.0; bins];
    let mut count = vec![0usize; bins];
    for (i, p) in power.iter().enumerate() {
        let t = i as f64 / sample_rate_hz - window.impact_time_s;
        let k = ((t / h).round() as i64).rem_euclid(bins as i64) as usize;
        sum[k] += p;
        count[k] += 1;
    }
    if count.contains(&0) {
        return Err(PassByError::invalid(
            format!("{what} sample rate (Hz)"),
            sample_rate_hz,
            format!("at least one sample per envelope bin of {h} s"),
        ));
    }
    let samples: Vec<f64> = sum.iter().zip(&count).map(|(s, &c)| s / c as f64).collect();
    if samples.iter().all(|&v| v == 0.0) {
        return Ok(None);
    }
    EmissionEnvelope::new(window.period_s, &samples).map(Some)
}

/// The pass-by of a run's `models` and their `baseline` (empty or one per model): the
/// sources of each field, the force envelopes, one automatic time grid for all
/// ([`TimeGrid::automatic`] on the near track's sources, scaled by `range_factor`) with a step
/// of the window period over a whole number of bins of at most `max_step_s`, and the levels.
///
/// Sources (docs/passby.md, "The wheel and the far side"): the near rail and half sleepers at
/// rail-head height, `geometry.distance_m` from the microphone; with [`FarSide::Same`] or
/// [`FarSide::Baseline`] the same sources at `far_distance_m` carrying the case's own or its
/// baseline's powers and envelope; with the flexible wheel (every case's
/// [`NoiseResults::wheel`]) the wheel at its centre, offset 0, `wheel_centre_height_m` above
/// the rail head, its radial power omnidirectional and its axial power a dipole along the
/// axle ([`Directivity::LateralDipole`]), its envelope that of its modes' A-weighted
/// instantaneous power ([`crate::noise::wheel_power::WheelPower::emission_a_weighted_w`]);
/// and the far wheel likewise. All incoherent, each with the image of a reflecting ground at
/// its own distance.
pub fn track_pass_by(
    params: &PassByParams,
    models: &[PassByCase],
    baseline: &[PassByCase],
    window: EmissionWindow,
) -> Result<PassByResults, PassByError> {
    positive("pass-by time step (s)", params.max_step_s)?;
    positive("pass-by range factor", params.range_factor)?;
    let bins = (window.period_s / params.max_step_s).ceil().max(1.0) as usize;
    let step_s = window.period_s / bins as f64;
    let cases: Vec<&PassByCase> = models.iter().chain(baseline).collect();
    let sources = TrackSources::of_cases(&cases, models, params.force_position_m, window, bins)?;
    if params.far_side == FarSide::Baseline && baseline.len() != models.len() {
        return Err(PassByError::invalid(
            "far side",
            "\"baseline\"",
            "a rolling-noise baseline for every model (noise.baseline = true)",
        ));
    }
    let grid = reception_grid(params, &sources, step_s)?;
    let near = params.geometry;
    let far = PassByGeometry {
        distance_m: positive("far rail distance (m)", params.far_distance_m)?,
        ..near
    };
    let synth = Synthesis {
        centres_hz: &sources.centres_hz,
        speed_m_s: params.speed_m_s,
        grid,
        // The far side's case for each case: its own, or its model's baseline.
        far_cases: (0..cases.len())
            .map(|c| match params.far_side {
                FarSide::Baseline if c < models.len() => models.len() + c,
                _ => c,
            })
            .collect(),
        with_far_side: params.far_side != FarSide::None,
    };
    let (mut track, sources_used) = synth.side(
        &sources.offsets_m,
        &sources.emissions,
        &near,
        Directivity::Omni,
        false,
    )?;
    if synth.with_far_side {
        let far_track = synth.side(
            &sources.offsets_m,
            &sources.emissions,
            &far,
            Directivity::Omni,
            true,
        )?;
        add_into(&mut track, &far_track.0);
    }
    let wheel_p2 = match wheel_emissions(&cases, window, bins)? {
        None => None,
        Some((radial, axial)) => {
            let centre = PassByGeometry {
                height_m: near.height_m - params.wheel_centre_height_m,
                ..near
            };
            let far_centre = PassByGeometry {
                distance_m: far.distance_m,
                ..centre
            };
            // Near radial, near axial, then the far side's: the order of the sums.
            let mut sides = vec![(&centre, false)];
            if synth.with_far_side {
                sides.push((&far_centre, true));
            }
            let mut sum: Option<Vec<Vec<f64>>> = None;
            for (geometry, far) in sides {
                for (emissions, directivity) in [
                    (&radial, Directivity::Omni),
                    (&axial, Directivity::LateralDipole),
                ] {
                    let p2 = synth.side(&[0.0], emissions, geometry, directivity, far)?.0;
                    match &mut sum {
                        None => sum = Some(p2),
                        Some(s) => add_into(s, &p2),
                    }
                }
            }
            sum
        }
    };
    let level = |p: Vec<f64>| PassByLevels::from_a_weighted_p2(p, grid.step_s);
    let (wheel, total) = match wheel_p2 {
        None => (Vec::new(), Vec::new()),
        Some(w) => {
            let total = track
                .iter()
                .zip(&w)
                .map(|(t, w)| level(t.iter().zip(w).map(|(a, b)| a + b).collect()))
                .collect();
            (w.into_iter().map(level).collect(), total)
        }
    };
    let time_s = grid.times_s();
    let passby = PassBy {
        grid,
        wheel_position_m: time_s.iter().map(|t| params.speed_m_s * t).collect(),
        time_s,
        sources_used,
        levels: track.into_iter().map(level).collect(),
    };
    Ok(PassByResults {
        params: *params,
        passby,
        wheel,
        total,
        models: models.len(),
        sources: sources.offsets_m.len(),
    })
}

/// The track's sources of every case: their field positions (the same for every case), each
/// case's band powers and force envelope, and the band centres (the same bands for every
/// case).
struct TrackSources {
    /// Source positions along the track relative to the impact, m.
    offsets_m: Vec<f64>,
    /// Per case (models, then baselines), band powers and emission envelope.
    emissions: Vec<Emission>,
    /// The noise bands' centre frequencies, Hz.
    centres_hz: Vec<f64>,
}

impl TrackSources {
    /// The sources of `cases` (the `models` first), checked to share the positions and bands.
    fn of_cases(
        cases: &[&PassByCase],
        models: &[PassByCase],
        force_position_m: f64,
        window: EmissionWindow,
        bins: usize,
    ) -> Result<Self, PassByError> {
        let mut offsets: Option<Vec<f64>> = None;
        let mut emissions = Vec::with_capacity(cases.len());
        for case in cases {
            let (o, band_power_w) = track_sources(case.noise, force_position_m)?;
            match &offsets {
                None => offsets = Some(o),
                Some(first) if *first != o => {
                    return Err(PassByError::invalid(
                        "source positions",
                        format!("{} sources", o.len()),
                        "the same field positions for every model and baseline",
                    ));
                }
                Some(_) => {}
            }
            emissions.push(Emission {
                band_power_w,
                envelope: force_envelope(case.force_n, case.sample_rate_hz, window, bins)?,
            });
        }
        let offsets_m = offsets.ok_or_else(|| {
            PassByError::invalid("pass-by cases", 0, "at least one model with a noise field")
        })?;
        let centres_hz: Vec<f64> = models[0]
            .noise
            .bands
            .iter()
            .map(|b| b.centre_hz())
            .collect();
        if cases.iter().any(|c| c.noise.bands != models[0].noise.bands) {
            return Err(PassByError::invalid(
                "noise bands",
                format!("{} bands", centres_hz.len()),
                "the same bands for every model and baseline",
            ));
        }
        Ok(Self {
            offsets_m,
            emissions,
            centres_hz,
        })
    }
}

/// The reception times: the automatic span of [`TimeGrid::automatic`] for `sources`, scaled
/// by `params.range_factor` about t = 0 when it is not 1.
fn reception_grid(
    params: &PassByParams,
    sources: &TrackSources,
    step_s: f64,
) -> Result<TimeGrid, PassByError> {
    let grid = TimeGrid::automatic(
        &sources.offsets_m,
        &sources.emissions,
        &sources.centres_hz,
        params.speed_m_s,
        &params.geometry,
        step_s,
    )?;
    if params.range_factor == 1.0 {
        return Ok(grid);
    }
    let end_s = grid.start_s + (grid.samples - 1) as f64 * grid.step_s;
    TimeGrid::between(
        params.range_factor * grid.start_s,
        params.range_factor * end_s,
        step_s,
    )
}

/// What every source group's synthesis shares: the bands, the speed, the reception times and
/// which case stands for each case on the far side.
struct Synthesis<'a> {
    centres_hz: &'a [f64],
    speed_m_s: f64,
    grid: TimeGrid,
    /// Per case, the case whose emission the far side radiates.
    far_cases: Vec<usize>,
    /// Whether the far rail and wheel radiate at all.
    with_far_side: bool,
}

impl Synthesis<'_> {
    /// The A-weighted p^2(t) per case of the sources at `offsets` with `emissions` seen from
    /// `geometry` ([`a_weighted_p2`]), and the number of sources used; on the far side
    /// (`far`) each case radiates its far case's emission.
    fn side(
        &self,
        offsets: &[f64],
        emissions: &[Emission],
        geometry: &PassByGeometry,
        directivity: Directivity,
        far: bool,
    ) -> Result<(Vec<Vec<f64>>, usize), PassByError> {
        let far_emissions: Vec<Emission>;
        let emissions = if far {
            far_emissions = self
                .far_cases
                .iter()
                .map(|&c| emissions[c].clone())
                .collect();
            &far_emissions
        } else {
            emissions
        };
        let sources = PassBySources {
            offsets_m: offsets,
            emissions,
            band_centres_hz: self.centres_hz,
            speed_m_s: self.speed_m_s,
        };
        a_weighted_p2(&sources, geometry, directivity, self.grid)
    }
}

/// The radial and axial band powers with a negative share moved to the other family: the
/// axial/in-plane cross terms are split half to each ([`crate::noise::wheel_power`]), so a
/// family whose own power is small can come out below zero in a band while the sum, a
/// positive form, is not; the band's total is kept (a negative sum, round-off, becomes 0).
fn split_families(radial_w: &[f64], axial_w: &[f64]) -> (Vec<f64>, Vec<f64>) {
    radial_w
        .iter()
        .zip(axial_w)
        .map(|(&r, &a)| {
            if r + a <= 0.0 {
                (0.0, 0.0)
            } else if a < 0.0 {
                (r + a, 0.0)
            } else if r < 0.0 {
                (0.0, r + a)
            } else {
                (r, a)
            }
        })
        .unzip()
}

/// `acc[e][i] += add[e][i]`.
fn add_into(acc: &mut [Vec<f64>], add: &[Vec<f64>]) {
    for (a, b) in acc.iter_mut().zip(add) {
        for (x, y) in a.iter_mut().zip(b) {
            *x += y;
        }
    }
}

/// The wheel's radial and axial emissions, one per case.
type WheelEmissions = (Vec<Emission>, Vec<Emission>);

/// The wheel's radial and axial emissions of each case (one source each), or `None` for the
/// rigid wheel (no case has a wheel power); every case or none must have one.
fn wheel_emissions(
    cases: &[&PassByCase],
    window: EmissionWindow,
    bins: usize,
) -> Result<Option<WheelEmissions>, PassByError> {
    let with = cases.iter().filter(|c| c.noise.wheel.is_some()).count();
    if with == 0 {
        return Ok(None);
    }
    if with != cases.len() {
        return Err(PassByError::invalid(
            "wheel sound power",
            format!("{with} of {} cases", cases.len()),
            "a wheel power for every model and baseline, or for none",
        ));
    }
    let (mut radial, mut axial) = (Vec::new(), Vec::new());
    for case in cases {
        let Some(w) = case.noise.wheel.as_ref() else {
            continue;
        };
        if w.bands != case.noise.bands {
            return Err(PassByError::invalid(
                "wheel sound power bands",
                format!("{} bands", w.bands.len()),
                "the bands of the track's sound power",
            ));
        }
        let envelope = power_envelope(
            "wheel emission",
            &w.emission_a_weighted_w,
            case.sample_rate_hz,
            window,
            bins,
        )?;
        let (r, a) = split_families(&w.radial_power_w, &w.axial_power_w);
        radial.push(Emission {
            band_power_w: vec![r],
            envelope: envelope.clone(),
        });
        axial.push(Emission {
            band_power_w: vec![a],
            envelope,
        });
    }
    Ok(Some((radial, axial)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::VibrationField;
    use crate::signal::ThirdOctaveBand;

    fn field() -> NoiseResults {
        // Two bands, rail samples 0.1 m apart with a decaying field, three sleepers.
        let x: Vec<f64> = (0..11).map(|i| 1.0 + 0.1 * i as f64).collect();
        let ms = |a: f64| x.iter().map(|p| (-a * (p - 1.5f64).abs()).exp()).collect();
        NoiseResults {
            bands: vec![ThirdOctaveBand { index: 0 }, ThirdOctaveBand { index: 10 }],
            rail_power_w: vec![2e-3, 5e-3],
            sleeper_power_w: vec![1e-3, 1e-4],
            field_end_drop_db: 30.0,
            field_end_drop_band_hz: 1.0,
            field: VibrationField {
                rail_mean_square_m2_s2: vec![ms(1.0), ms(3.0)],
                sleeper_position_m: vec![1.2, 1.5, 1.8],
                sleeper_mean_square_m2_s2: vec![vec![1.0, 2.0, 1.0], vec![0.0, 1.0, 0.0]],
                free_rail_m: (1.0, 2.0),
                position_m: x,
            },
            wheel: None,
        }
    }

    #[test]
    fn the_sources_carry_the_model_powers_where_the_field_is() {
        let n = field();
        let (offsets, power) = track_sources(&n, 1.5).unwrap();
        assert_eq!(offsets.len(), 11 + 3);
        assert!((offsets[5]).abs() < 1e-12 && (offsets[11] + 0.3).abs() < 1e-12);
        for b in 0..2 {
            let rail: f64 = power[..11].iter().map(|p| p[b]).sum();
            let sleepers: f64 = power[11..].iter().map(|p| p[b]).sum();
            assert!((rail / n.rail_power_w[b] - 1.0).abs() < 1e-12);
            assert!((sleepers / n.sleeper_power_w[b] - 1.0).abs() < 1e-12);
        }
        // In proportion to <v^2> dx: the end samples have half the width.
        let f = &n.field.rail_mean_square_m2_s2[0];
        assert!((power[4][0] / power[6][0] - f[4] / f[6]).abs() < 1e-12);
        assert!((power[0][0] / power[1][0] - 0.5 * f[0] / f[1]).abs() < 1e-12);
        assert!((power[12][0] / power[11][0] - 2.0).abs() < 1e-12);
        assert_eq!(power[11][1], 0.0);
    }

    #[test]
    fn the_envelope_puts_the_impact_at_zero_with_mean_one() {
        // 1 s window at 10 kHz, a 2 ms force pulse at 0.3 s; 100 bins: the envelope peaks
        // at t = 0 (the impact), is 0 half a period away, and the pulse's energy is in it.
        let rate = 10_000.0;
        let f: Vec<f64> = (0..10_000)
            .map(|i| {
                if (2999..3020).contains(&i) {
                    5e4
                } else {
                    3.3e4
                }
            })
            .collect();
        let w = EmissionWindow {
            period_s: 1.0,
            impact_time_s: 0.3,
        };
        let e = force_envelope(&f, rate, w, 100).unwrap().unwrap();
        assert!(e.at(0.0) > 40.0, "{}", e.at(0.0));
        assert!(e.at(0.5) < 0.01);
        let mean: f64 = (0..100).map(|k| e.at(k as f64 / 100.0)).sum::<f64>() / 100.0;
        assert!((mean - 1.0).abs() < 1e-12);
        assert!(
            force_envelope(&vec![3.3e4; 1000], 1000.0, w, 100)
                .unwrap()
                .is_none()
        );
        assert!(force_envelope(&vec![3.3e4; 50], 50.0, w, 100).is_err());
    }

    /// A case of `noise` with a 1 s window of a force pulse at 0.3 s (10 kHz).
    fn pulse_force() -> Vec<f64> {
        (0..10_000)
            .map(|i| {
                if (2999..3020).contains(&i) {
                    5e4
                } else {
                    3.3e4
                }
            })
            .collect()
    }
    const WINDOW: EmissionWindow = EmissionWindow {
        period_s: 1.0,
        impact_time_s: 0.3,
    };
    fn params(distance_m: f64, far_side: FarSide) -> PassByParams {
        PassByParams {
            geometry: PassByGeometry {
                distance_m,
                height_m: 1.2,
                ground: crate::passby::Ground::Reflecting,
                medium: crate::passby::AcousticMedium {
                    density_kg_m3: 1.21,
                    sound_speed_m_s: 343.0,
                },
            },
            train_length_m: 26.0,
            speed_m_s: 25.0,
            force_position_m: 1.5,
            max_step_s: 4e-3,
            range_factor: 1.0,
            far_side,
            far_distance_m: distance_m + 1.5,
            wheel_centre_height_m: 0.46,
        }
    }
    /// `noise` with a wheel radiating `radial` and `axial` (W per band) and an emission that
    /// rings: exp(-t / 0.2 s) after the impact, periodic over the window.
    fn with_wheel(noise: NoiseResults, radial: [f64; 2], axial: [f64; 2]) -> NoiseResults {
        with_wheel_emission(noise, radial, axial, true)
    }
    /// As [`with_wheel`], the emission constant unless `ringing`.
    fn with_wheel_emission(
        mut noise: NoiseResults,
        radial: [f64; 2],
        axial: [f64; 2],
        ringing: bool,
    ) -> NoiseResults {
        noise.wheel = Some(crate::noise::wheel_power::WheelPower {
            bands: noise.bands.clone(),
            axial_power_w: axial.to_vec(),
            radial_power_w: radial.to_vec(),
            cross_mode_power_w: vec![0.0; 2],
            emission_a_weighted_w: (0..10_000)
                .map(|i| {
                    if ringing {
                        (-((i as f64 * 1e-4 - 0.3).rem_euclid(1.0)) / 0.2).exp()
                    } else {
                        1.0
                    }
                })
                .collect(),
        });
        noise
    }
    fn scaled(mut noise: NoiseResults, factor: f64) -> NoiseResults {
        noise.rail_power_w.iter_mut().for_each(|w| *w *= factor);
        noise.sleeper_power_w.iter_mut().for_each(|w| *w *= factor);
        noise
    }
    fn run(
        p: &PassByParams,
        flat: &NoiseResults,
        base: &NoiseResults,
        force: &[f64],
    ) -> PassByResults {
        let case = |noise| PassByCase {
            noise,
            force_n: force,
            sample_rate_hz: 10_000.0,
        };
        track_pass_by(p, &[case(flat)], &[case(base)], WINDOW).unwrap()
    }

    #[test]
    fn the_far_side_far_away_doubles_the_energy_and_the_baseline_lies_between() {
        // Microphone 500 m from the near rail: the far rail at 501.5 m adds
        // 10 lg(1 + D^2/D'^2) = 3.010 - 0.013 dB (equal incoherent sources); with the
        // baseline (10 dB weaker) on the far side the flat's level lies between.
        // A constant force: the far rail's sound arrives 1.5 m / c0 = 4.4 ms later, which
        // lowers the F-weighted maximum of a pulsed emission's sum (by up to
        // 10 lg(2 / (1 + exp(-4.4 ms / tau_F))) = 0.08 dB) but not its exposure.
        let flat = field();
        let base = scaled(field(), 0.1);
        let force = vec![3.3e4; 10_000];
        let none = run(&params(500.0, FarSide::None), &flat, &base, &force);
        let same = run(&params(500.0, FarSide::Same), &flat, &base, &force);
        let baseline = run(&params(500.0, FarSide::Baseline), &flat, &base, &force);
        let (n, s, b) = (
            &none.model_levels()[0],
            &same.model_levels()[0],
            &baseline.model_levels()[0],
        );
        for (what, gain) in [
            ("SEL", s.sel_db - n.sel_db),
            ("L_AFmax", s.lafmax_db - n.lafmax_db),
        ] {
            assert!((gain - 3.0103).abs() < 0.05, "{what}: +{gain} dB");
        }
        assert!(n.sel_db < b.sel_db && b.sel_db < s.sel_db);
        assert!(n.lafmax_db < b.lafmax_db && b.lafmax_db < s.lafmax_db);
        // Flat + baseline (0.1 the power): 10 lg(1 + 0.1) = 0.41 dB over the near side alone.
        assert!((b.sel_db - n.sel_db - 10.0 * 1.1f64.log10()).abs() < 0.05);
        // The baselines' far side is their own.
        let (bn, bs) = (&none.baseline_levels()[0], &baseline.baseline_levels()[0]);
        assert!((bs.sel_db - bn.sel_db - 3.0103).abs() < 0.05);
        // The pulsed force: the exposure still doubles.
        let pulse = pulse_force();
        let none = run(&params(500.0, FarSide::None), &flat, &base, &pulse);
        let same = run(&params(500.0, FarSide::Same), &flat, &base, &pulse);
        let gain = same.model_levels()[0].sel_db - none.model_levels()[0].sel_db;
        assert!((gain - 3.0103).abs() < 0.05, "pulsed SEL: +{gain} dB");
        let force = pulse;
        // Without a baseline "baseline" is refused.
        let case = PassByCase {
            noise: &flat,
            force_n: &force,
            sample_rate_hz: 10_000.0,
        };
        assert!(track_pass_by(&params(500.0, FarSide::Baseline), &[case], &[], WINDOW).is_err());
    }

    #[test]
    fn the_total_is_the_energetic_sum_of_wheel_and_track_per_sample() {
        let flat = with_wheel(field(), [1e-4, 3e-3], [1e-5, 2e-4]);
        let base = with_wheel(scaled(field(), 0.1), [1e-5, 3e-4], [0.0, 2e-5]);
        let force = pulse_force();
        for far in [FarSide::None, FarSide::Same, FarSide::Baseline] {
            let r = run(&params(6.75, far), &flat, &base, &force);
            assert_eq!((r.wheel.len(), r.total.len()), (2, 2));
            for c in 0..2 {
                let (t, w, sum) = (&r.passby.levels[c], &r.wheel[c], &r.total[c]);
                for i in 0..t.lpaf_db.len() {
                    let e = 10.0
                        * (10f64.powf(t.lpaf_db[i] / 10.0) + 10f64.powf(w.lpaf_db[i] / 10.0))
                            .log10();
                    assert!((sum.lpaf_db[i] - e).abs() < 1e-9, "{far:?} {c} {i}");
                }
                let e = 10.0 * (10f64.powf(t.sel_db / 10.0) + 10f64.powf(w.sel_db / 10.0)).log10();
                assert!((sum.sel_db - e).abs() < 1e-9);
            }
        }
        // The wheel's SEL against its closed form at constant power: radial omni
        // W_A rho0 c0 / (2 D V) + axial dipole W_A rho0 c0 3 d^2 / (4 D^3 V), D to the wheel
        // centre (height 1.2 - 0.46 m); the automatic range (from the track) ends 30 dB
        // down: within 0.1 dB below. (The 1 s envelope period here is longer than the
        // 0.27 s the wheel takes to pass D: a ringing emission would weigh the pass unevenly;
        // a run's period, one revolution, is well below D / V.)
        let flat = with_wheel_emission(field(), [1e-4, 3e-3], [1e-5, 2e-4], false);
        let r = run(&params(6.75, FarSide::None), &flat, &base, &force);
        let a = |f: f64| 10f64.powf(crate::signal::weighting::a_weighting_db(f) / 10.0);
        let (fa, fb) = (flat.bands[0].centre_hz(), flat.bands[1].centre_hz());
        let radial = 1e-4 * a(fa) + 3e-3 * a(fb);
        let axial = 1e-5 * a(fa) + 2e-4 * a(fb);
        let (d, z) = (6.75f64, 0.74f64);
        let big_d = (d * d + z * z).sqrt();
        let rho_c = 1.21 * 343.0;
        let exposure = rho_c * radial / (2.0 * big_d * 25.0)
            + rho_c * axial * 3.0 * d * d / (4.0 * big_d.powi(3) * 25.0);
        let expected = 10.0 * (exposure / 4e-10).log10();
        let got = r.wheel[0].sel_db;
        assert!(
            got - expected < 0.001 && got - expected > -0.1,
            "{got} vs {expected}"
        );
    }

    #[test]
    fn without_a_wheel_power_the_track_alone_is_the_old_pass_by() {
        // The rigid wheel: no wheel source, no total, and with far_side "none" exactly the
        // pass-by of the track's sources alone (synthesis::pass_by on the same grid).
        let (flat, base) = (field(), scaled(field(), 0.1));
        let force = pulse_force();
        let p = params(6.75, FarSide::None);
        let r = run(&p, &flat, &base, &force);
        assert!(r.wheel.is_empty() && r.total.is_empty());
        assert!(r.model_total_levels().is_empty() && r.baseline_wheel_levels().is_empty());
        let bins = 250;
        let emissions: Vec<Emission> = [&flat, &base]
            .iter()
            .map(|n| Emission {
                band_power_w: track_sources(n, 1.5).unwrap().1,
                envelope: force_envelope(&force, 10_000.0, WINDOW, bins).unwrap(),
            })
            .collect();
        let (offsets, _) = track_sources(&flat, 1.5).unwrap();
        let centres: Vec<f64> = flat.bands.iter().map(|b| b.centre_hz()).collect();
        let old = super::super::synthesis::pass_by(
            &offsets,
            &emissions,
            &centres,
            25.0,
            &p.geometry,
            r.passby.grid,
        )
        .unwrap();
        assert_eq!(old, r.passby);
        // A wheel power in one case only is refused.
        let wheel = with_wheel(field(), [1e-4, 1e-4], [1e-5, 1e-5]);
        let case = |noise| PassByCase {
            noise,
            force_n: &force,
            sample_rate_hz: 10_000.0,
        };
        assert!(track_pass_by(&p, &[case(&wheel)], &[case(&base)], WINDOW).is_err());
    }

    #[test]
    fn a_negative_family_share_goes_to_the_other_family() {
        let (r, a) = split_families(&[1.0, -0.1, 2.0, -1.0], &[-0.2, 0.5, 1.0, 0.5]);
        assert_eq!(r, vec![0.8, 0.0, 2.0, 0.0]);
        assert_eq!(a, vec![0.0, 0.4, 1.0, 0.0]);
    }
}
