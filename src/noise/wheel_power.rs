//! Sound power of the flexible wheel per one-third-octave band from the modal velocities of a
//! run (docs/wheel-noise.md, section 2).
//!
//! The time loop gives the velocity q'_k(t) of each mode member in the wheel's frame (a cos and
//! a sin member per mode of order n >= 1). Seen from the air (fixed frame, wheel turned by
//! alpha(t) = (x(t) − x(0)) / R) the surface velocity of a mode pair is
//! U (p_c cos n phi + p_s sin n phi) with
//!
//! ```text
//! p_c = q'_c cos n alpha − q'_s sin n alpha,   p_s = q'_c sin n alpha + q'_s cos n alpha
//! ```
//!
//! (the rotation terms n Omega q of relative size n Omega / omega_j, < 3 % for the modes below
//! 5 kHz at 120 km/h, are left out): each mode pair radiates in the fixed frame at
//! omega_j ± n Omega (Thompson, *Railway Noise and Vibration*, 2008, section 5.4). With P_k the
//! FFT of each fixed-frame coordinate over the analysis window (mean removed, rectangular,
//! zero-padded to M points exactly as [`crate::signal::NarrowbandSpectrum`]), the band power
//! is the sum over the band's bins (each with the fraction of its interval inside the band) of
//!
//! ```text
//! W_k = 2 c_k / (N M) sum over orders n, members (cos, sin) of P_k^H W_n(f_k) P_k,
//! ```
//!
//! c_k = 2 (1 at 0 Hz and Nyquist), W_n(f) the power matrix among the modes of order n
//! ([`crate::wheel::radiation`]) interpolated linearly in f between its frequencies (constant
//! beyond the outermost): for a harmonic q' = Re(a e^{i omega t}) this is a^H W a. Cross terms
//! between modes of one order are included; cos and sin members, and modes of different
//! orders, do not interfere.
//!
//! Axial and radial: each mode's power goes to its family (axial modes to axial; radial and
//! circumferential, the in-plane modes, to radial), the cross terms between an axial and an
//! in-plane mode of the same order half to each; Thompson & Jones (JSV 253, 2002) give the
//! wheel's radiation efficiency by the same split into axial and radial modes.

use super::field::solve_frequencies_hz;
use super::{NoiseError, NoiseParams};
use crate::bem::{Air, BemOptions};
use crate::disk_cache::CacheStatus;
use crate::error::InvalidValue;
use crate::fft_len::smooth_even_len;
use crate::interaction::wheel_modes::{Member, WheelModes};
use crate::signal::ThirdOctaveBand;
use crate::signal::analysis::MIN_BINS_PER_BAND;
use crate::signal::bands::bands_between;
use crate::signal::weighting::a_weighting_db;
use crate::wheel::radiation::WheelRadiation;
use crate::wheel::{ModeFamily, WheelModalBasis};
use faer::c64;
use realfft::RealFftPlanner;

/// BEM frequencies per one-third-octave band: the centres of two equal logarithmic halves
/// (12 % apart). The wheel's power matrices are interpolated linearly between them; at the
/// midpoint of a 10 % gap that misses a direct solve by 0.10 dB at 1 kHz (two order-2 modes,
/// tests/wheel_radiation.rs), and one point per band (26 % apart) would miss by ~0.6 dB.
pub const RADIATION_SOLVES_PER_BAND: usize = 2;

/// The frequencies at which the wheel's radiation is solved for the noise bands of `params`.
pub fn radiation_frequencies_hz(params: &NoiseParams) -> Result<Vec<f64>, NoiseError> {
    let bands = bands_between(params.band_min_hz, params.band_max_hz)?;
    Ok(solve_frequencies_hz(&bands, RADIATION_SOLVES_PER_BAND))
}

/// The radiation of `basis` for the noise bands and air of `params` (default BEM options),
/// from the cache directory `dir` (the caller's choice, as for the modal bases) or computed.
pub fn wheel_radiation(
    basis: &WheelModalBasis,
    params: &NoiseParams,
    dir: Option<&std::path::Path>,
) -> Result<(WheelRadiation, CacheStatus), NoiseError> {
    let air = Air {
        density_kg_m3: params.air_density_kg_m3,
        speed_of_sound_m_s: params.sound_speed_m_s,
    };
    let freqs = radiation_frequencies_hz(params)?;
    Ok(WheelRadiation::load_or_compute(
        basis,
        air,
        BemOptions::default(),
        &freqs,
        dir,
    )?)
}

/// The wheel's sound power per band, averaged over the analysis window.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelPower {
    /// The bands.
    pub bands: Vec<ThirdOctaveBand>,
    /// Power of the axial modes (and half the axial/in-plane cross terms) per band, W.
    pub axial_power_w: Vec<f64>,
    /// Power of the in-plane (radial and circumferential) modes (and the other half), W.
    pub radial_power_w: Vec<f64>,
    /// The part of the total from cross terms between different modes of one order, W (may
    /// be negative): the error of leaving them out.
    pub cross_mode_power_w: Vec<f64>,
    /// The wheel's emission in time, one value per sample of the window, W: the A-weighted
    /// power its modes would radiate with their instantaneous velocities,
    /// sum_j 10^{A(f_j)/10} 2 W_jj(f_j) sum_members (p_j(t) - mean)^2 (f_j the natural
    /// frequency, W_jj the mode's power per unit velocity amplitude, p_j its fixed-frame
    /// coordinates; cross terms left out). Its shape is the wheel's emission envelope in the
    /// pass-by (docs/passby.md): the lightly damped modes ring on between impacts.
    pub emission_a_weighted_w: Vec<f64>,
}

impl WheelPower {
    /// Axial plus radial per band, W.
    pub fn total_power_w(&self) -> Vec<f64> {
        self.axial_power_w
            .iter()
            .zip(&self.radial_power_w)
            .map(|(a, r)| a + r)
            .collect()
    }

    /// A-weighted total, dB(A) re 1e-12 W.
    pub fn lwa_db(&self) -> f64 {
        super::a_weighted_level_db(&self.bands, &self.total_power_w())
    }
}

/// Linear interpolation weights of `f` among ascending `fs`: (index, weight) pairs, constant
/// beyond the outermost.
fn interpolation(fs: &[f64], f: f64) -> [(usize, f64); 2] {
    let j = fs.partition_point(|&x| x <= f);
    if j == 0 {
        [(0, 1.0), (0, 0.0)]
    } else if j == fs.len() {
        [(fs.len() - 1, 1.0), (0, 0.0)]
    } else {
        let t = (f - fs[j - 1]) / (fs[j] - fs[j - 1]);
        [(j - 1, 1.0 - t), (j, t)]
    }
}

/// The band powers of the wheel (module documentation) from the modal velocities `velocity`
/// (one series per state of `modes`, sqrt(kg) m/s) sampled at `sample_rate_hz`, the wheel
/// centre at `wheel_position_m` per sample and running radius `radius_m`. `modes` must have
/// been built from `basis.modes()` in order, and `radiation` from `basis`.
#[allow(clippy::too_many_arguments)]
pub fn wheel_band_power(
    basis: &WheelModalBasis,
    radiation: &WheelRadiation,
    modes: &WheelModes,
    velocity: &[Vec<f64>],
    wheel_position_m: &[f64],
    radius_m: f64,
    sample_rate_hz: f64,
    bands: &[ThirdOctaveBand],
) -> Result<WheelPower, NoiseError> {
    let invalid = |what: &str, value: String, expected: &str| {
        Err(NoiseError::Invalid(InvalidValue::new(
            format!("wheel sound power: {what}"),
            value,
            expected,
        )))
    };
    let bm = basis.modes();
    if modes.modes().len() != bm.len()
        || radiation.mode_count() != bm.len()
        || modes
            .modes()
            .iter()
            .zip(bm)
            .any(|(a, b)| a.nodal_diameters as usize != b.nodal_diameters)
    {
        return invalid(
            "mode counts of the loop, the radiation and the modal basis",
            format!(
                "{}, {}, {}",
                modes.modes().len(),
                radiation.mode_count(),
                bm.len()
            ),
            "the same modes in all three",
        );
    }
    let n = wheel_position_m.len();
    if velocity.len() != modes.n_states() || velocity.iter().any(|v| v.len() != n) {
        return invalid(
            "modal velocity series",
            format!("{} for {} states", velocity.len(), modes.n_states()),
            &format!("one per state of {n} samples each"),
        );
    }
    if n < 2 || !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return invalid(
            "samples and sample rate",
            format!("{n} at {sample_rate_hz} Hz"),
            "at least 2 samples at a finite rate > 0",
        );
    }
    if !(radius_m.is_finite() && radius_m > 0.0) {
        return invalid(
            "wheel radius, m",
            radius_m.to_string(),
            "a finite radius > 0",
        );
    }
    if let Some(k) = velocity.iter().flatten().position(|v| !v.is_finite()) {
        return invalid(
            &format!("modal velocity sample {k}"),
            "non-finite".into(),
            "finite values",
        );
    }
    let lowest = bands.first().ok_or_else(|| {
        NoiseError::Invalid(InvalidValue::new(
            "wheel sound power: bands",
            "none",
            "at least one",
        ))
    })?;
    let wanted = (sample_rate_hz / (lowest.bandwidth_hz() / MIN_BINS_PER_BAND)).ceil() as usize;
    let m = smooth_even_len(n.max(wanted));
    let df = sample_rate_hz / m as f64;
    let n_bins = m / 2 + 1;
    if let Some(top) = bands.last()
        && top.upper_edge_hz() > sample_rate_hz / 2.0
    {
        return invalid(
            "highest band, Hz",
            top.nominal_centre_hz().to_string(),
            "below the Nyquist frequency of the time step",
        );
    }

    // Fixed-frame coordinates: per basis mode, [cos, sin] series (sin empty for n = 0).
    let x0 = wheel_position_m[0];
    let mut fixed: Vec<[Option<Vec<f64>>; 2]> = vec![[None, None]; bm.len()];
    let states = modes.mode_of_state();
    let members = modes.members();
    let mut k = 0;
    while k < states.len() {
        let j = states[k];
        match members[k] {
            Member::Axisymmetric => {
                fixed[j][0] = Some(velocity[k].clone());
                k += 1;
            }
            Member::Cos => {
                if members.get(k + 1) != Some(&Member::Sin) || states[k + 1] != j {
                    return invalid(
                        &format!("wheel state {k}"),
                        "a cos member without its sin twin".into(),
                        "cos and sin members in pairs",
                    );
                }
                let order = bm[j].nodal_diameters as f64;
                let (qc, qs) = (&velocity[k], &velocity[k + 1]);
                let (mut pc, mut ps) = (Vec::with_capacity(n), Vec::with_capacity(n));
                for i in 0..n {
                    let (s, c) = (order * (wheel_position_m[i] - x0) / radius_m).sin_cos();
                    pc.push(qc[i] * c - qs[i] * s);
                    ps.push(qc[i] * s + qs[i] * c);
                }
                fixed[j] = [Some(pc), Some(ps)];
                k += 2;
            }
            Member::Sin => {
                return invalid(
                    &format!("wheel state {k}"),
                    "a sin member without its cos".into(),
                    "cos and sin members in pairs",
                );
            }
        }
    }

    // The emission in time: each mode's A-weighted power at its natural frequency with its
    // instantaneous squared velocity (mean removed, as for the spectra).
    let fs = &radiation.frequencies_hz;
    let mut emission = vec![0.0; n];
    for (j, pair) in fixed.iter().enumerate() {
        let f_j = bm[j].frequency_hz;
        let w_j: f64 = interpolation(fs, f_j)
            .iter()
            .map(|&(f, t)| t * radiation.mode_power_w(j, f))
            .sum::<f64>()
            * 2.0
            * 10f64.powf(a_weighting_db(f_j) / 10.0);
        for x in pair.iter().flatten() {
            let mean = x.iter().sum::<f64>() / n as f64;
            for (e, v) in emission.iter_mut().zip(x) {
                *e += w_j * (v - mean).powi(2);
            }
        }
    }

    // FFTs (mean removed, zero-padded to m).
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(m);
    let mut spectra: Vec<[Option<Vec<c64>>; 2]> = vec![[None, None]; bm.len()];
    for (j, pair) in fixed.iter().enumerate() {
        for (c, series) in pair.iter().enumerate() {
            if let Some(x) = series {
                let mean = x.iter().sum::<f64>() / n as f64;
                let mut input = fft.make_input_vec();
                for (slot, v) in input.iter_mut().zip(x) {
                    *slot = v - mean;
                }
                let mut out = fft.make_output_vec();
                fft.process(&mut input, &mut out).map_err(NoiseError::Fft)?;
                spectra[j][c] = Some(out.into_iter().map(|z| c64::new(z.re, z.im)).collect());
            }
        }
    }

    let scale = 2.0 / (n as f64 * m as f64);
    let mut axial = vec![0.0; bands.len()];
    let mut radial = vec![0.0; bands.len()];
    let mut cross = vec![0.0; bands.len()];
    for (b, band) in bands.iter().enumerate() {
        let (lo, hi) = (band.lower_edge_hz(), band.upper_edge_hz());
        let k0 = ((lo / df + 0.5).floor() as usize).min(n_bins - 1);
        let k1 = ((hi / df + 0.5).floor() as usize).min(n_bins - 1);
        for kb in k0..=k1 {
            let (a, c) = ((kb as f64 - 0.5) * df, (kb as f64 + 0.5) * df);
            let frac = ((hi.min(c) - lo.max(a)) / df).clamp(0.0, 1.0);
            if frac == 0.0 {
                continue;
            }
            let ck = if kb == 0 || kb == n_bins - 1 {
                1.0
            } else {
                2.0
            };
            let weight = frac * ck * scale;
            let interp = interpolation(fs, kb as f64 * df);
            for o in &radiation.orders {
                let mo = o.modes.len();
                for member in [0usize, 1] {
                    let x: Vec<c64> = o
                        .modes
                        .iter()
                        .map(|&j| {
                            spectra[j][member]
                                .as_ref()
                                .map_or(c64::new(0.0, 0.0), |s| s[kb])
                        })
                        .collect();
                    if x.iter().all(|z| z.re == 0.0 && z.im == 0.0) {
                        continue;
                    }
                    for p in 0..mo {
                        for q in 0..mo {
                            let w: c64 = interp.iter().map(|&(f, t)| o.power(f, p, q) * t).sum();
                            let term = (x[p].conj() * w * x[q]).re * weight;
                            let fa = bm[o.modes[p]].family == ModeFamily::Axial;
                            let fb = bm[o.modes[q]].family == ModeFamily::Axial;
                            match (fa, fb) {
                                (true, true) => axial[b] += term,
                                (false, false) => radial[b] += term,
                                _ => {
                                    axial[b] += 0.5 * term;
                                    radial[b] += 0.5 * term;
                                }
                            }
                            if p != q {
                                cross[b] += term;
                            }
                        }
                    }
                }
            }
        }
    }
    Ok(WheelPower {
        bands: bands.to_vec(),
        axial_power_w: axial,
        radial_power_w: radial,
        cross_mode_power_w: cross,
        emission_a_weighted_w: emission,
    })
}
