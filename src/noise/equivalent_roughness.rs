//! Roughness spectra in the noise bands: the roughness the wheel met over the analysis window,
//! and the equivalent roughness of a contact force (docs/roughness.md, section 3).
//!
//! For a linear wheel/rail contact excited by a roughness r the gap closes by
//! r = F / k_C + u_r - u_w + d_w: the contact spring's compression, the rail's displacement
//! under the wheel u_r, the wheel's rigid-body displacement u_w (both downwards) and the
//! flexible wheel's deflection at the contact d_w (upwards) (Thompson, *Railway Noise and
//! Vibration*, 2008, section 5.2; Wu & Thompson, JSV 251, 2002, for a flat's equivalent
//! roughness). Turned round, a contact force F(t) has the **equivalent roughness**
//!
//! `r_eq(t) = alpha_C F(t) + [alpha_W * F](t) + d_w[F](t) + u_r[F](t)`,
//!
//! the roughness that gives F through the model's own linear transfer for the moving wheel:
//!
//! - alpha_C = 1 / k_C, the linearised contact spring at the static load;
//! - alpha_W the rigid wheel's receptance at the contact, -1 / (M_w omega^2), applied by FFT;
//!   the flexible wheel's modes add their deflection d_w at the contact as the time loop's
//!   modal wheel evaluates it in the time domain ([`ContactReceptances::wheel_deflection_m`]:
//!   their resonances are far narrower than one revolution's frequency resolution);
//! - `u_r[F]` the rail's displacement under the **moving** load, from the noise stage's FE
//!   transfer between the load nodes x_p of the wheel's path ([`super::moving`]): with the
//!   load spread over the nodes by the cubic weights phi_p(x_w(t)),
//!
//!   `u_r(t) = sum_q phi_q(x_w(t)) IFFT[ sum_p G_qp(f) FFT(phi_p(x_w) g) ](t)`,
//!
//!   G_qp the rail displacement at x_q per unit force at x_p, linear in its real and imaginary
//!   parts between the solve frequencies (constant beyond the outermost), g = F - mean(F).
//!   This is the receptance "as the wheel sees it": the pinned–pinned resonance and the
//!   support stiffness vary along every bay, and a load held at one point (the impact
//!   position) overstates the 800 Hz band by ~11 dB on the rolling-noise baseline.
//!
//! The convolutions are linear (zero-padded to at least twice the window), so only the
//! response to the force before the window is missing (the window is one revolution, the
//! track's low-frequency response lasts tens of milliseconds; the taper below covers it). The
//! band mean squares of r_eq(t) and of the roughness the wheel met are band sums of their
//! narrowband mean squares over the window with 10 % cosine tapers at its ends
//! ([`roughness_bands`]), so that the two are comparable band by band. Cost: per run P + 2 real FFTs of the padded window and a
//! P x P product per bin up to the highest band (milliseconds).

use super::NoiseError;
use super::NoiseStage;
use super::field::force_spectrum;
use super::moving::LoadNodes;
use crate::error::InvalidValue;
use crate::geometry::rail_roughness::ROUGHNESS_REFERENCE_M;
use crate::signal::{NarrowbandSpectrum, ThirdOctaveBand};
use faer::{Mat, c64};
use std::f64::consts::PI;

/// The wheel and the contact spring of the linear transfer (plain values and a function).
pub struct ContactReceptances<'a> {
    /// alpha_W(f), m/N: the rigid wheel's receptance at the contact for a force pressing it
    /// away from the rail ([`rigid_wheel_receptance`]), at f > 0 Hz.
    pub wheel_m_per_n: &'a (dyn Fn(f64) -> c64 + Sync),
    /// The flexible wheel's deflection at the contact (away from the rail, m, one value per
    /// force sample) under the force, as its modes evaluate it in the time domain (the time
    /// loop's), or `None` for the rigid wheel. Lightly damped modes (zeta ~ 1e-4, Q ~ 5000)
    /// ring for seconds: over one revolution the force's spectrum cannot resolve their
    /// resonances, and the windowed product alpha_flex(f) F(f) overstated the baseline's
    /// 2–5 kHz bands by up to 9 dB.
    pub wheel_deflection_m: Option<&'a [f64]>,
    /// Linearised contact stiffness k_C at the static load, N/m.
    pub contact_stiffness_n_per_m: f64,
}

/// The rigid wheel's receptance -1 / (M omega^2) at `f_hz` (zero at 0 Hz: the rigid body's
/// mean position is free).
pub fn rigid_wheel_receptance(mass_kg: f64, f_hz: f64) -> c64 {
    if f_hz == 0.0 {
        return c64::new(0.0, 0.0);
    }
    let w = 2.0 * PI * f_hz;
    c64::new(-1.0 / (mass_kg * w * w), 0.0)
}

/// A roughness spectrum in the noise bands: band mean squares of r in m^2.
#[derive(Debug, Clone, PartialEq)]
pub struct RoughnessBands {
    /// The bands (frequency f = V / lambda).
    pub bands: Vec<ThirdOctaveBand>,
    /// Mean square per band, m^2.
    pub mean_square_m2: Vec<f64>,
}

impl RoughnessBands {
    /// Band levels, dB re 1 um: 10 lg(<r^2> / (1 um)^2).
    pub fn level_db(&self) -> Vec<f64> {
        self.mean_square_m2
            .iter()
            .map(|&ms| 10.0 * (ms / (ROUGHNESS_REFERENCE_M * ROUGHNESS_REFERENCE_M)).log10())
            .collect()
    }
}

/// sum over the bins of each band of P(k), bins cut at the band edges in proportion to their
/// overlap (as [`super::field::TrackTransfer::band_weights`]).
fn band_sums(spectrum: &NarrowbandSpectrum, bands: &[ThirdOctaveBand]) -> Vec<f64> {
    let df = spectrum.bin_width_hz();
    let ms = spectrum.mean_square();
    bands
        .iter()
        .map(|band| {
            let (lo, hi) = (band.lower_edge_hz(), band.upper_edge_hz());
            let k0 = ((lo / df + 0.5).floor() as usize).min(ms.len() - 1);
            let k1 = ((hi / df + 0.5).floor() as usize).min(ms.len() - 1);
            (k0..=k1)
                .map(|k| {
                    let (a, c) = ((k as f64 - 0.5) * df, (k as f64 + 0.5) * df);
                    ms[k] * ((hi.min(c) - lo.max(a)) / df).clamp(0.0, 1.0)
                })
                .sum()
        })
        .collect()
}

/// Share of the window tapered at each end by a raised cosine for the roughness band
/// analysis (a Tukey window with alpha = 0.2).
pub const TAPER_FRACTION: f64 = 0.1;

/// `samples` with their mean removed and a raised-cosine taper over [`TAPER_FRACTION`] of the
/// window at each end, renormalised by sqrt(mean w^2) so that a stationary signal keeps its
/// mean square. The roughness spectrum falls by ~30 dB from 50 Hz to 5 kHz: with a
/// rectangular window the jump between the window's ends (a slow swing of the wheel, the
/// long wavelengths) leaks into the short-wavelength bands and would dominate them, by up to
/// 20 dB in the patch-filtered roughness the contact reads at 4 kHz. The taper leaves the
/// middle 80 % of the window (the impact, which sits at its centre) untouched.
fn tapered(samples: &[f64]) -> Vec<f64> {
    let n = samples.len();
    let mean = samples.iter().sum::<f64>() / n as f64;
    let edge = ((TAPER_FRACTION * n as f64) as usize).max(1);
    let w = |i: usize| {
        let j = i.min(n - 1 - i);
        if j >= edge {
            1.0
        } else {
            0.5 * (1.0 - (PI * j as f64 / edge as f64).cos())
        }
    };
    let norm = ((0..n).map(|i| w(i) * w(i)).sum::<f64>() / n as f64).sqrt();
    samples
        .iter()
        .enumerate()
        .map(|(i, x)| (x - mean) * w(i) / norm)
        .collect()
}

/// Band mean squares of a roughness `roughness_m` met by the wheel (or of any signal), sampled
/// at `sample_rate_hz` over the analysis window, in `bands`: narrowband mean squares of the
/// tapered window ([`TAPER_FRACTION`]), summed over each band.
pub fn roughness_bands(
    bands: &[ThirdOctaveBand],
    roughness_m: &[f64],
    sample_rate_hz: f64,
) -> Result<RoughnessBands, NoiseError> {
    if roughness_m.len() < 2 {
        return Err(NoiseError::Invalid(InvalidValue::new(
            "roughness bands: samples",
            roughness_m.len(),
            "at least 2",
        )));
    }
    let spectrum = force_spectrum(&tapered(roughness_m), sample_rate_hz, bands)?;
    Ok(RoughnessBands {
        bands: bands.to_vec(),
        mean_square_m2: band_sums(&spectrum, bands),
    })
}

/// Bins above the highest band's upper edge that still take part: the load's spreading over
/// the nodes moves content by up to ~V / h (200 Hz at 60.5 km/h).
const MARGIN_HZ: f64 = 500.0;

impl NoiseStage {
    /// The equivalent roughness r_eq(t) of the contact force `force_n` acting at the moving
    /// wheel at `wheel_position_m` (sampled at `sample_rate_hz` over the analysis window),
    /// through the linear transfer of `contact` and of the rail under the moving load (module
    /// documentation), in m, one value per sample.
    pub fn equivalent_roughness_series(
        &self,
        contact: &ContactReceptances,
        force_n: &[f64],
        wheel_position_m: &[f64],
        sample_rate_hz: f64,
    ) -> Result<Vec<f64>, NoiseError> {
        let receptances: Vec<&Mat<c64>> =
            self.moving.solves.iter().map(|s| &s.receptance).collect();
        let bands = &self.transfer.bands;
        let top = bands.last().map_or(0.0, |b| b.upper_edge_hz());
        let low = bands.first().map_or(0.0, |b| 0.5 * b.lower_edge_hz());
        equivalent_roughness_series(
            &MovingReceptance {
                nodes: &self.moving.geometry.nodes,
                freqs_hz: &self.transfer.freqs_hz,
                receptance_m_per_n: &receptances,
                top_hz: top,
                low_cut_hz: low,
            },
            contact,
            force_n,
            wheel_position_m,
            sample_rate_hz,
        )
    }

    /// Band mean squares of [`NoiseStage::equivalent_roughness_series`] in the noise bands.
    pub fn equivalent_roughness(
        &self,
        contact: &ContactReceptances,
        force_n: &[f64],
        wheel_position_m: &[f64],
        sample_rate_hz: f64,
    ) -> Result<RoughnessBands, NoiseError> {
        let r =
            self.equivalent_roughness_series(contact, force_n, wheel_position_m, sample_rate_hz)?;
        roughness_bands(&self.transfer.bands, &r, sample_rate_hz)
    }
}

/// The rail under the moving load, as the equivalent roughness needs it.
pub struct MovingReceptance<'a> {
    /// The load nodes of the wheel's path.
    pub nodes: &'a LoadNodes,
    /// Solve frequencies, ascending, Hz.
    pub freqs_hz: &'a [f64],
    /// Per solve frequency the P x P receptance G_qp between the nodes, m/N.
    pub receptance_m_per_n: &'a [&'a Mat<c64>],
    /// Highest frequency of interest (the top band's upper edge), Hz.
    pub top_hz: f64,
    /// Lowest frequency kept (half the lowest band's lower edge), Hz.
    pub low_cut_hz: f64,
}

/// r_eq(t) of `force_n` (module documentation) through `rail` and `contact`.
pub fn equivalent_roughness_series(
    rail: &MovingReceptance,
    contact: &ContactReceptances,
    force_n: &[f64],
    wheel_position_m: &[f64],
    sample_rate_hz: f64,
) -> Result<Vec<f64>, NoiseError> {
    let n = force_n.len();
    if wheel_position_m.len() != n || n < 2 {
        return Err(NoiseError::Invalid(InvalidValue::new(
            "equivalent roughness: force samples and wheel positions",
            format!("{n} and {}", wheel_position_m.len()),
            "equal counts, at least 2",
        )));
    }
    if !(contact.contact_stiffness_n_per_m.is_finite() && contact.contact_stiffness_n_per_m > 0.0) {
        return Err(NoiseError::Invalid(InvalidValue::new(
            "equivalent roughness: contact stiffness, N/m",
            contact.contact_stiffness_n_per_m,
            "a finite value > 0",
        )));
    }
    let nodes = rail.nodes;
    let freqs = rail.freqs_hz;
    if freqs.is_empty() || rail.receptance_m_per_n.len() != freqs.len() {
        return Err(NoiseError::Invalid(InvalidValue::new(
            "equivalent roughness: the noise stage's moving-load receptance",
            "none",
            "one matrix per solve frequency",
        )));
    }
    let mean = force_n.iter().sum::<f64>() / n as f64;
    let m = (2 * n).next_power_of_two();
    let load = LoadPieces::new(nodes, force_n, wheel_position_m, mean, m)?;
    let mut r = wheel_and_contact(contact, force_n, mean, sample_rate_hz, rail.low_cut_hz)?;
    if let Some(d) = contact.wheel_deflection_m {
        if d.len() != n {
            return Err(NoiseError::Invalid(InvalidValue::new(
                "equivalent roughness: wheel deflections",
                d.len(),
                format!("one per force sample ({n})"),
            )));
        }
        for (ri, di) in r.iter_mut().zip(d) {
            *ri += di;
        }
    }
    let rail_series =
        rail_under_moving_load(rail, load.first_node, load.pieces, sample_rate_hz, n)?;
    for (i, (first, w)) in load.stencils.iter().enumerate() {
        for (q, wq) in w.iter().enumerate() {
            r[i] += wq * rail_series[first - load.first_node + q][i];
        }
    }
    Ok(r)
}

/// The moving load spread over the load nodes: the pieces phi_p(x_w(t)) g(t) of the nodes
/// the wheel's stencils touch.
struct LoadPieces {
    /// Each sample's stencil: its first node and the four weights ([`LoadNodes::weights`]).
    stencils: Vec<(usize, [f64; 4])>,
    /// The first node touched; `pieces[p]` is node `first_node + p`.
    first_node: usize,
    /// Per touched node, phi_p(x_w) (F - mean), zero-padded to the FFT length.
    pieces: Vec<Vec<f64>>,
}

impl LoadPieces {
    /// The pieces of `force_n` less `mean` at `wheel_position_m` on `nodes`, length `m`
    /// (the nodes no stencil touches carry nothing and are left out).
    fn new(
        nodes: &LoadNodes,
        force_n: &[f64],
        wheel_position_m: &[f64],
        mean: f64,
        m: usize,
    ) -> Result<Self, NoiseError> {
        let np = nodes.x_m.len();
        let stencils = wheel_position_m
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                nodes.weights(x).ok_or_else(|| {
                    NoiseError::Invalid(InvalidValue::new(
                        format!("equivalent roughness: wheel position at sample {i}, m"),
                        x,
                        format!(
                            "within the noise stage's load nodes [{:.4}, {:.4}] m",
                            nodes.x_m[1],
                            nodes.x_m[np - 2]
                        ),
                    ))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let first_node = stencils.iter().map(|s| s.0).min().unwrap_or(0);
        let touched = stencils.iter().map(|s| s.0 + 4).max().unwrap_or(0) - first_node;
        let mut pieces = vec![vec![0.0; m]; touched];
        for (i, (&f, (first, w))) in force_n.iter().zip(&stencils).enumerate() {
            for (q, wq) in w.iter().enumerate() {
                pieces[first - first_node + q][i] += wq * (f - mean);
            }
        }
        Ok(Self {
            stencils,
            first_node,
            pieces,
        })
    }
}

/// The rail's displacement series at each touched node (from `first_node`) under the load
/// `pieces` (zero-padded to M): Y_q(k) = sum_p G_qp(f_k) X_p(k) up to [`MARGIN_HZ`] above the top band, G linear in
/// f between the solve frequencies, then the first `n` samples of the inverse FFT. `pieces`
/// is used as the FFT's work space.
fn rail_under_moving_load(
    rail: &MovingReceptance,
    first_node: usize,
    mut pieces: Vec<Vec<f64>>,
    sample_rate_hz: f64,
    n: usize,
) -> Result<Vec<Vec<f64>>, NoiseError> {
    let np = pieces.len();
    let m = pieces.first().map_or(2, |p| p.len());
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let forward = planner.plan_fft_forward(m);
    let inverse = planner.plan_fft_inverse(m);
    let n_bins = m / 2 + 1;
    let df = sample_rate_hz / m as f64;
    let last_bin = (((rail.top_hz + MARGIN_HZ) / df).ceil() as usize).min(n_bins - 1);
    // X_p(k), bin by bin: `spectra[k * np + p]` for k <= last_bin.
    let mut spectra = vec![c64::new(0.0, 0.0); (last_bin + 1) * np];
    let mut out = forward.make_output_vec();
    let mut scratch = forward.make_scratch_vec();
    for (p, piece) in pieces.iter_mut().enumerate() {
        forward
            .process_with_scratch(piece, &mut out, &mut scratch)
            .map_err(NoiseError::Fft)?;
        for (k, z) in out[..=last_bin].iter().enumerate() {
            spectra[k * np + p] = *z;
        }
    }
    let mut rail_spectra = vec![vec![c64::new(0.0, 0.0); n_bins]; np];
    let mut interval = ReceptanceInterval::default();
    let (mut y_re, mut y_im) = (vec![0.0; np], vec![0.0; np]);
    for k in 1..=last_bin {
        let t = interval.locate(rail, k as f64 * df, first_node, np);
        let x = &spectra[k * np..(k + 1) * np];
        // Y_q = sum_p ((1 - t) Ga_qp + t Gb_qp) X_p, the terms of each Y_q added in the order
        // of p as one complex sum per q would, the P sums side by side (independent, so that
        // they fill the vector registers instead of waiting on one another).
        y_re.fill(0.0);
        y_im.fill(0.0);
        let g = &interval;
        for (p, s) in x.iter().enumerate() {
            let col = p * np..(p + 1) * np;
            let columns = g.ga_re[col.clone()]
                .iter()
                .zip(&g.ga_im[col.clone()])
                .zip(g.gb_re[col.clone()].iter().zip(&g.gb_im[col]));
            for ((yr, yi), ((ar, ai), (br, bi))) in
                y_re.iter_mut().zip(y_im.iter_mut()).zip(columns)
            {
                let (lr, li) = (ar * (1.0 - t) + br * t, ai * (1.0 - t) + bi * t);
                *yr += lr * s.re - li * s.im;
                *yi += lr * s.im + li * s.re;
            }
        }
        for ((row, &yr), &yi) in rail_spectra.iter_mut().zip(&y_re).zip(&y_im) {
            row[k] = c64::new(yr, yi);
        }
    }
    let mut scratch = inverse.make_scratch_vec();
    rail_spectra
        .iter_mut()
        .zip(pieces.iter_mut())
        .map(|(spec, series)| {
            // The DC and Nyquist bins must be real for the inverse real FFT.
            spec[0] = c64::new(0.0, 0.0);
            spec[n_bins - 1] = c64::new(spec[n_bins - 1].re, 0.0);
            inverse
                .process_with_scratch(spec, series, &mut scratch)
                .map_err(NoiseError::Fft)?;
            Ok(series.iter().take(n).map(|v| v / m as f64).collect())
        })
        .collect()
}

/// The two solve frequencies around a bin's frequency and their receptances among the
/// touched nodes, copied column by column into real and imaginary parts (G_qp at `[p * P + q]`)
/// when a bin enters a new interval.
#[derive(Default)]
struct ReceptanceInterval {
    /// Indices of the lower and upper solve frequencies (`None` before the first bin).
    at: Option<(usize, usize)>,
    ga_re: Vec<f64>,
    ga_im: Vec<f64>,
    gb_re: Vec<f64>,
    gb_im: Vec<f64>,
}

impl ReceptanceInterval {
    /// Moves to the interval of `f_hz` among `rail`'s solve frequencies (constant beyond the
    /// outermost), for the `np` nodes from `first_node`; returns the weight t of the upper
    /// frequency (G = (1 - t) G_a + t G_b).
    fn locate(&mut self, rail: &MovingReceptance, f_hz: f64, first_node: usize, np: usize) -> f64 {
        let freqs = rail.freqs_hz;
        let j = freqs.partition_point(|&x| x <= f_hz);
        let (a, b, t) = if j == 0 {
            (0, 0, 0.0)
        } else if j == freqs.len() {
            (j - 1, j - 1, 0.0)
        } else {
            (j - 1, j, (f_hz - freqs[j - 1]) / (freqs[j] - freqs[j - 1]))
        };
        if self.at != Some((a, b)) {
            let columns = |g: &Mat<c64>, re: &mut Vec<f64>, im: &mut Vec<f64>| {
                re.clear();
                im.clear();
                for p in first_node..first_node + np {
                    for q in first_node..first_node + np {
                        re.push(g[(q, p)].re);
                        im.push(g[(q, p)].im);
                    }
                }
            };
            columns(rail.receptance_m_per_n[a], &mut self.ga_re, &mut self.ga_im);
            columns(rail.receptance_m_per_n[b], &mut self.gb_re, &mut self.gb_im);
            self.at = Some((a, b));
        }
        t
    }
}

/// The wheel's and the contact's share [(alpha_W + alpha_C) * g](t), g = F - `mean`, with the
/// window taken as one period (circular convolution over its N samples): the rigid wheel
/// integrates the force twice and the wheel's modes ring for seconds (zeta ~ 1e-4), so a
/// response started from rest inside the window would drift by millimetres; the periodic
/// response is the steady one, as the time loop's wheel (at rest in its steady state long
/// before the window). Bins below `low_cut_hz` are left out: there the window holds few
/// periods, its edges dominate the force's spectrum, and the mass's 1 / omega^2 would turn
/// them into a slow swing of the wheel whose jump at the window's ends leaks into every band.
fn wheel_and_contact(
    contact: &ContactReceptances,
    force_n: &[f64],
    mean: f64,
    sample_rate_hz: f64,
    low_cut_hz: f64,
) -> Result<Vec<f64>, NoiseError> {
    let n = force_n.len();
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let forward = planner.plan_fft_forward(n);
    let inverse = planner.plan_fft_inverse(n);
    let fft_err = NoiseError::Fft;
    let mut g: Vec<f64> = force_n.iter().map(|f| f - mean).collect();
    let mut spec = forward.make_output_vec();
    forward.process(&mut g, &mut spec).map_err(fft_err)?;
    let alpha_c = c64::new(1.0 / contact.contact_stiffness_n_per_m, 0.0);
    let df = sample_rate_hz / n as f64;
    for (k, x) in spec.iter_mut().enumerate() {
        let f = k as f64 * df;
        *x = if f < low_cut_hz {
            c64::new(0.0, 0.0)
        } else {
            *x * ((contact.wheel_m_per_n)(f) + alpha_c)
        };
    }
    // The last bin of an even length is the Nyquist bin: real for the inverse.
    if n.is_multiple_of(2) {
        let last = spec.len() - 1;
        spec[last] = c64::new(spec[last].re, 0.0);
    }
    let mut out = inverse.make_output_vec();
    inverse.process(&mut spec, &mut out).map_err(fft_err)?;
    Ok(out.into_iter().map(|v| v / n as f64).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::bands::bands_between;

    #[test]
    fn a_tone_through_a_uniform_rail_gives_amplitude_times_the_receptance_sum() {
        // F = 33 kN + 100 N cos(2 pi 800 t) over 0.2 s (160 periods), a rail that moves as one
        // body whatever the load node (G_qp = alpha_R for all q, p: the moving load's
        // spreading sums back to the force), a rigid 600 kg wheel and a 1.5e9 N/m contact:
        // r_eq = 100 N |alpha_R + alpha_W + alpha_C| cos(..), mean square (100^2 / 2) |alpha|^2.
        let rate = 50_000.0;
        let n = 10_000;
        let v = 20.0;
        let nodes = LoadNodes::new(0.0, 0.0825, 0.0, v * n as f64 / rate).unwrap();
        let rail = c64::new(1e-9, -2e-9);
        let g = Mat::from_fn(nodes.x_m.len(), nodes.x_m.len(), |_, _| rail);
        let freqs = [10.0, 10_000.0];
        let receptances = [&g, &g];
        let bands = bands_between(500.0, 1250.0).unwrap();
        let moving = MovingReceptance {
            nodes: &nodes,
            freqs_hz: &freqs,
            receptance_m_per_n: &receptances,
            top_hz: bands.last().unwrap().upper_edge_hz(),
            low_cut_hz: 0.5 * bands[0].lower_edge_hz(),
        };
        let wheel = |f: f64| rigid_wheel_receptance(600.0, f);
        let contact = ContactReceptances {
            wheel_m_per_n: &wheel,
            wheel_deflection_m: None,
            contact_stiffness_n_per_m: 1.5e9,
        };
        let t: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
        let force: Vec<f64> = t
            .iter()
            .map(|t| 33e3 + 100.0 * (2.0 * PI * 800.0 * t).cos())
            .collect();
        let x: Vec<f64> = t.iter().map(|t| v * t).collect();
        let r = equivalent_roughness_series(&moving, &contact, &force, &x, rate).unwrap();
        let alpha = rail + rigid_wheel_receptance(600.0, 800.0) + c64::new(1.0 / 1.5e9, 0.0);
        // Away from the window's ends (the linear convolution starts from rest, and the
        // spectrum cut above the highest band rings at the edges of the force's window) the
        // series is the steady tone: compare sample by sample over the middle half.
        for (i, &ri) in r.iter().enumerate().skip(n / 4).take(n / 2) {
            let expected = 100.0 * (alpha * c64::from_polar(1.0, 2.0 * PI * 800.0 * t[i])).re;
            assert!(
                (ri - expected).abs() < 1e-3 * 100.0 * alpha.norm(),
                "sample {i}: {ri} vs {expected}"
            );
        }
    }
}
