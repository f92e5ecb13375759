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
use crate::wheel::radiation::{OrderRadiation, WheelRadiation};
use crate::wheel::{ModeFamily, WheelModalBasis};
use faer::c64;
use realfft::{RealFftPlanner, RealToComplex};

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

/// What the wheel's band powers are computed from: the modal velocities of one run and the
/// wheel's modal basis and radiation ([`wheel_band_power`]).
#[derive(Debug, Clone, Copy)]
pub struct WheelPowerInputs<'a> {
    /// The wheel's modal basis.
    pub basis: &'a WheelModalBasis,
    /// The radiation of `basis`'s modes.
    pub radiation: &'a WheelRadiation,
    /// The time loop's wheel states, built from `basis.modes()` in order.
    pub modes: &'a WheelModes,
    /// One velocity series per state of `modes`, sqrt(kg) m/s.
    pub velocity: &'a [Vec<f64>],
    /// The wheel centre per sample, m.
    pub wheel_position_m: &'a [f64],
    /// Running radius, m.
    pub radius_m: f64,
    /// Sample rate of the series, Hz.
    pub sample_rate_hz: f64,
    /// The bands of the result.
    pub bands: &'a [ThirdOctaveBand],
}

/// The band powers of the wheel (module documentation) from `inputs`.
///
/// In steps: the inputs checked and the FFT length chosen ([`WheelPowerInputs::check`]), the
/// fixed-frame coordinates (`fixed_frame_coordinates`), the emission in time
/// (`emission_a_weighted_w`), the spectra of the coordinates up to the highest band
/// (`OrderSpectra::new`), then per band and radiation interval the bins' weighted outer
/// products summed (`IntervalSums::add`) and contracted with the interval's two power
/// matrices (`IntervalSums::contract`).
pub fn wheel_band_power(inputs: &WheelPowerInputs<'_>) -> Result<WheelPower, NoiseError> {
    let m = inputs.check()?;
    let WheelPowerInputs {
        basis,
        radiation,
        wheel_position_m,
        sample_rate_hz,
        bands,
        ..
    } = *inputs;
    let fixed = fixed_frame_coordinates(inputs)?;
    let emission = emission_a_weighted_w(basis, radiation, &fixed, wheel_position_m.len());
    let grid = BinGrid {
        df_hz: sample_rate_hz / m as f64,
        n_bins: m / 2 + 1,
    };
    let last_bin = bands.iter().map(|b| grid.range(b).1).max().unwrap_or(0);
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(m);
    let spectra = radiation
        .orders
        .iter()
        .map(|o| OrderSpectra::new(o, &fixed, fft.as_ref(), last_bin))
        .collect::<Result<Vec<_>, _>>()?;
    let mut powers = BandPowers::new(bands.len());
    let families: Vec<Vec<bool>> = radiation
        .orders
        .iter()
        .map(|o| {
            o.modes
                .iter()
                .map(|&j| basis.modes()[j].family == ModeFamily::Axial)
                .collect()
        })
        .collect();
    let scale = 2.0 / (wheel_position_m.len() as f64 * m as f64);
    let mut sums: Vec<IntervalSums> = spectra.iter().map(|s| IntervalSums::new(s.modes)).collect();
    let (mut ca, mut cb) = (Vec::new(), Vec::new());
    for (b, band) in bands.iter().enumerate() {
        let (k0, k1) = grid.range(band);
        let mut kb = k0;
        // Runs of bins that share a radiation interval (two power matrices).
        while kb <= k1 {
            let (start, mut interval) = (kb, None);
            ca.clear();
            cb.clear();
            while kb <= k1 {
                let [(fa, ta), (fb, tb)] =
                    interpolation(&radiation.frequencies_hz, kb as f64 * grid.df_hz);
                if interval.is_some_and(|i| i != [fa, fb]) {
                    break;
                }
                interval = Some([fa, fb]);
                let ck = if kb == 0 || kb == grid.n_bins - 1 {
                    1.0
                } else {
                    2.0
                };
                let weight = grid.overlap(band, kb) * ck * scale;
                ca.push(weight * ta);
                cb.push(weight * tb);
                kb += 1;
            }
            let Some([fa, fb]) = interval else { break };
            for (((sum, s), o), axial) in sums
                .iter_mut()
                .zip(&spectra)
                .zip(&radiation.orders)
                .zip(&families)
            {
                for member in s.members.iter().flatten() {
                    sum.add(member, s.bins, start, &ca, &cb);
                }
                sum.contract([&o.power_w[fa], &o.power_w[fb]], axial, &mut powers, b);
            }
        }
    }
    Ok(WheelPower {
        bands: bands.to_vec(),
        axial_power_w: powers.axial,
        radial_power_w: powers.radial,
        cross_mode_power_w: powers.cross,
        emission_a_weighted_w: emission,
    })
}

impl WheelPowerInputs<'_> {
    /// The checks of [`wheel_band_power`]'s inputs; returns the FFT length M (at least
    /// [`MIN_BINS_PER_BAND`] bins in the lowest band, at least the window).
    pub fn check(&self) -> Result<usize, NoiseError> {
        let WheelPowerInputs {
            basis,
            radiation,
            modes,
            velocity,
            wheel_position_m,
            radius_m,
            sample_rate_hz,
            bands,
        } = *self;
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
        if let Some(top) = bands.last()
            && top.upper_edge_hz() > sample_rate_hz / 2.0
        {
            return invalid(
                "highest band, Hz",
                top.nominal_centre_hz().to_string(),
                "below the Nyquist frequency of the time step",
            );
        }
        Ok(smooth_even_len(n.max(wanted)))
    }
}

/// The fixed-frame coordinates per basis mode, [cos, sin] series (sin `None` for n = 0):
/// p_c = q'_c cos n alpha - q'_s sin n alpha, p_s = q'_c sin n alpha + q'_s cos n alpha with
/// alpha = (x - x(0)) / R (module documentation). cos and sin of n alpha are computed once
/// per order present.
fn fixed_frame_coordinates(
    inputs: &WheelPowerInputs<'_>,
) -> Result<Vec<[Option<Vec<f64>>; 2]>, NoiseError> {
    let WheelPowerInputs {
        basis,
        modes,
        velocity,
        wheel_position_m,
        radius_m,
        ..
    } = *inputs;
    let invalid = |k: usize, value: &str| {
        Err(NoiseError::Invalid(InvalidValue::new(
            format!("wheel sound power: wheel state {k}"),
            value,
            "cos and sin members in pairs",
        )))
    };
    let bm = basis.modes();
    let x0 = wheel_position_m[0];
    let mut fixed: Vec<[Option<Vec<f64>>; 2]> = vec![[None, None]; bm.len()];
    let mut rotations: Vec<(usize, Vec<(f64, f64)>)> = Vec::new();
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
                    return invalid(k, "a cos member without its sin twin");
                }
                let order = bm[j].nodal_diameters;
                let at = match rotations.iter().position(|(n, _)| *n == order) {
                    Some(i) => i,
                    None => {
                        let n = order as f64;
                        let sc = wheel_position_m
                            .iter()
                            .map(|x| (n * (x - x0) / radius_m).sin_cos())
                            .collect();
                        rotations.push((order, sc));
                        rotations.len() - 1
                    }
                };
                let (qc, qs) = (&velocity[k], &velocity[k + 1]);
                let (pc, ps) = rotations[at]
                    .1
                    .iter()
                    .zip(qc.iter().zip(qs))
                    .map(|(&(s, c), (&qc, &qs))| (qc * c - qs * s, qc * s + qs * c))
                    .unzip();
                fixed[j] = [Some(pc), Some(ps)];
                k += 2;
            }
            Member::Sin => return invalid(k, "a sin member without its cos"),
        }
    }
    Ok(fixed)
}

/// The emission in time: each mode's A-weighted power at its natural frequency with its
/// instantaneous squared velocity (mean removed, as for the spectra), W per sample
/// ([`WheelPower::emission_a_weighted_w`]), `n` samples.
fn emission_a_weighted_w(
    basis: &WheelModalBasis,
    radiation: &WheelRadiation,
    fixed: &[[Option<Vec<f64>>; 2]],
    n: usize,
) -> Vec<f64> {
    let fs = &radiation.frequencies_hz;
    let mut emission = vec![0.0; n];
    for (j, pair) in fixed.iter().enumerate() {
        let f_j = basis.modes()[j].frequency_hz;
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
    emission
}

/// The FFT bins of length M at `df_hz` spacing, as the bands cut them.
struct BinGrid {
    /// Bin width, Hz.
    df_hz: f64,
    /// M / 2 + 1.
    n_bins: usize,
}

impl BinGrid {
    /// First and last bin touching `band` (the bins centred nearest its edges).
    fn range(&self, band: &ThirdOctaveBand) -> (usize, usize) {
        let (lo, hi) = (band.lower_edge_hz(), band.upper_edge_hz());
        let k0 = ((lo / self.df_hz + 0.5).floor() as usize).min(self.n_bins - 1);
        let k1 = ((hi / self.df_hz + 0.5).floor() as usize).min(self.n_bins - 1);
        (k0, k1)
    }

    /// The fraction of bin `kb`'s interval [(k - 1/2) df, (k + 1/2) df] inside `band`.
    fn overlap(&self, band: &ThirdOctaveBand, kb: usize) -> f64 {
        let (lo, hi) = (band.lower_edge_hz(), band.upper_edge_hz());
        let df = self.df_hz;
        let (a, c) = ((kb as f64 - 0.5) * df, (kb as f64 + 0.5) * df);
        ((hi.min(c) - lo.max(a)) / df).clamp(0.0, 1.0)
    }
}

/// The spectra P_k of the fixed-frame coordinates of one order's modes (mean removed,
/// zero-padded to M), mode by mode as real and imaginary parts (for the sums over bins).
struct OrderSpectra {
    /// Modes of the order.
    modes: usize,
    /// Bins kept per mode: 0 ..= the last needed.
    bins: usize,
    /// Per member (cos, sin), [Re, Im] each `[mode][bin]`; `None` when no mode of the
    /// order has that member (the sin of n = 0); a mode without it reads 0.
    members: [Option<[Vec<f64>; 2]>; 2],
}

impl OrderSpectra {
    /// The spectra of `order`'s modes from their coordinates `fixed` by `fft` (of length M),
    /// bins 0 ..= `last_bin`.
    fn new(
        order: &OrderRadiation,
        fixed: &[[Option<Vec<f64>>; 2]],
        fft: &dyn RealToComplex<f64>,
        last_bin: usize,
    ) -> Result<Self, NoiseError> {
        let mut input = fft.make_input_vec();
        let mut output = fft.make_output_vec();
        let mut scratch = fft.make_scratch_vec();
        let mo = order.modes.len();
        let bins = last_bin + 1;
        let mut members = [None, None];
        for (c, slot) in members.iter_mut().enumerate() {
            if order.modes.iter().all(|&j| fixed[j][c].is_none()) {
                continue;
            }
            let mut layout = [vec![0.0; bins * mo], vec![0.0; bins * mo]];
            for (p, &j) in order.modes.iter().enumerate() {
                let Some(x) = &fixed[j][c] else { continue };
                let mean = x.iter().sum::<f64>() / x.len() as f64;
                for (slot, v) in input.iter_mut().zip(x) {
                    *slot = v - mean;
                }
                input[x.len()..].fill(0.0);
                fft.process_with_scratch(&mut input, &mut output, &mut scratch)
                    .map_err(NoiseError::Fft)?;
                let [re, im] = &mut layout;
                let (re, im) = (&mut re[p * bins..][..bins], &mut im[p * bins..][..bins]);
                for ((r, i), z) in re.iter_mut().zip(im.iter_mut()).zip(&output[..bins]) {
                    (*r, *i) = (z.re, z.im);
                }
            }
            *slot = Some(layout);
        }
        Ok(Self {
            modes: mo,
            bins,
            members,
        })
    }
}

/// The bins' weighted outer products of one order over the bins of one band that share a
/// radiation interval [f_a, f_b]: with W(f_k) = (1 - t_k) W_a + t_k W_b and the bin weights
/// w_k (band overlap, one- or two-sided factor and FFT scale),
///
/// ```text
/// sum_k w_k x_k^H W(f_k) x_k = sum_pq [ (W_a)_pq (S_a)_pq + (W_b)_pq (S_b)_pq ],
/// (S_a)_pq = sum_k w_k (1 - t_k) conj(x_kp) x_kq,   (S_b)_pq = sum_k w_k t_k conj(x_kp) x_kq
/// ```
///
/// (the sum over k moved inside, exact algebra; the round-off differs from the per-bin form).
/// S is Hermitian, (S)_qp = conj((S)_pq) exactly in floating point, so only p <= q is summed.
struct IntervalSums {
    /// Modes of the order.
    modes: usize,
    /// S_a and S_b, row-major `modes` x `modes`, entries p <= q used.
    s: [Vec<c64>; 2],
}

impl IntervalSums {
    fn new(modes: usize) -> Self {
        let zero = vec![c64::new(0.0, 0.0); modes * modes];
        Self {
            modes,
            s: [zero.clone(), zero],
        }
    }

    /// Adds the bins `start .. start + ca.len()` of one member's spectra `x` (real and
    /// imaginary parts, `[mode][bin]`, `bins` per mode) with the weights `ca[k]` =
    /// w_k (1 - t_k) to S_a and `cb[k]` = w_k t_k to S_b ([`bin_sums`]).
    fn add(&mut self, x: &[Vec<f64>; 2], bins: usize, start: usize, ca: &[f64], cb: &[f64]) {
        let (mo, n) = (self.modes, ca.len());
        let part = |p: usize| {
            let at = p * bins + start..p * bins + start + n;
            [&x[0][at.clone()], &x[1][at]]
        };
        let [sa, sb] = &mut self.s;
        for p in 0..mo {
            let xp = part(p);
            for q in p..mo {
                let [ar, ai, br, bi] = bin_sums(xp, part(q), ca, cb);
                sa[p * mo + q] += c64::new(ar, ai);
                sb[p * mo + q] += c64::new(br, bi);
            }
        }
    }

    /// Adds Re sum_pq (W_a)_pq (S_a)_pq + (W_b)_pq (S_b)_pq (`w` = [W_a, W_b], row-major) to
    /// band `b` of `powers`, each pair's term to the axial or radial family (`axial[p]`), half
    /// to each between families, and the terms p != q also to the cross-mode power; then
    /// sets S_a and S_b to zero. A pair p < q takes its two entries at once: with
    /// (S)_qp = conj((S)_pq), Re(W_pq S_pq + W_qp S_qp) = Re S_pq Re(W_pq + W_qp)
    /// - Im S_pq Im(W_pq - W_qp).
    fn contract(&mut self, w: [&[c64]; 2], axial: &[bool], powers: &mut BandPowers, b: usize) {
        let mo = self.modes;
        let (mut ax, mut ra, mut cr) = (powers.axial[b], powers.radial[b], powers.cross[b]);
        for p in 0..mo {
            for q in p..mo {
                let mut term = 0.0;
                for (s, w) in self.s.iter_mut().zip(w) {
                    let (spq, wpq, wqp) = (s[p * mo + q], w[p * mo + q], w[q * mo + p]);
                    term += if p == q {
                        (wpq * spq).re
                    } else {
                        spq.re * (wpq.re + wqp.re) - spq.im * (wpq.im - wqp.im)
                    };
                    s[p * mo + q] = c64::new(0.0, 0.0);
                }
                match (axial[p], axial[q]) {
                    (true, true) => ax += term,
                    (false, false) => ra += term,
                    _ => {
                        ax += 0.5 * term;
                        ra += 0.5 * term;
                    }
                }
                if p != q {
                    cr += term;
                }
            }
        }
        (powers.axial[b], powers.radial[b], powers.cross[b]) = (ax, ra, cr);
    }
}

/// Lanes of the sums over bins: four independent partial sums, added in a fixed order at the
/// end (the same bits on every machine and thread count).
const LANES: usize = 4;

/// sum_k ca_k conj(x_p,k) x_q,k and sum_k cb_k conj(x_p,k) x_q,k over the bins of `ca`, as
/// [Re, Im, Re, Im], from the real and imaginary parts of x_p and x_q: bin k goes to lane
/// k mod [`LANES`], the lanes summed as (l0 + l1) + (l2 + l3). conj(x_p) x_q =
/// (Re p Re q + Im p Im q) + i (Re p Im q - Im p Re q); for p = q the imaginary part is
/// exactly 0.
#[inline]
fn bin_sums(p: [&[f64]; 2], q: [&[f64]; 2], ca: &[f64], cb: &[f64]) -> [f64; 4] {
    let n = ca.len();
    let ([pr, pi], [qr, qi], cb) = ([&p[0][..n], &p[1][..n]], [&q[0][..n], &q[1][..n]], &cb[..n]);
    let mut acc = [[0.0f64; LANES]; 4];
    let mut lane = |l: usize, k: usize| {
        let zr = pr[k] * qr[k] + pi[k] * qi[k];
        let zi = pr[k] * qi[k] - pi[k] * qr[k];
        acc[0][l] += ca[k] * zr;
        acc[1][l] += ca[k] * zi;
        acc[2][l] += cb[k] * zr;
        acc[3][l] += cb[k] * zi;
    };
    let full = n / LANES * LANES;
    for k0 in (0..full).step_by(LANES) {
        for l in 0..LANES {
            lane(l, k0 + l);
        }
    }
    for k in full..n {
        lane(k - full, k);
    }
    acc.map(|a| (a[0] + a[1]) + (a[2] + a[3]))
}

/// The band powers being summed, W.
struct BandPowers {
    axial: Vec<f64>,
    radial: Vec<f64>,
    cross: Vec<f64>,
}

impl BandPowers {
    fn new(bands: usize) -> Self {
        Self {
            axial: vec![0.0; bands],
            radial: vec![0.0; bands],
            cross: vec![0.0; bands],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random sequence in [-1, 1) (xorshift64*).
    fn sequence(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            let r = state.wrapping_mul(0x2545_f491_4f6c_dd1d);
            (r >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    #[test]
    fn the_interval_sums_give_the_per_bin_quadratic_forms() {
        // The direct per-bin form, weight_k Re(x^H ((1 - t_k) W_a + t_k W_b) x) term by term
        // into the families, against the sums over the bins contracted once. Both are sums
        // of the same real terms in different orders; each term carries a few roundings (the
        // products, the interpolation) and a sum of n terms in any order is within
        // gamma_n = n eps / (1 - n eps) of the sum of the magnitudes, so the two differ by at
        // most 2 gamma_n times the sum of |w_k| |x_p| |x_q| (|W_a| (1 - t) + |W_b| t), with
        // n = bins + 2 modes^2 + 16 (the longest chain of roundings of one term and sum).
        // W is not Hermitian here: the identity does not need it.
        let mut r = sequence(0x9e37_79b9_7f4a_7c15);
        let (mo, bins) = (5, 300);
        let axial = [true, false, false, true, false];
        let matrix = |r: &mut dyn FnMut() -> f64| -> Vec<c64> {
            (0..mo * mo).map(|_| c64::new(r(), r())).collect()
        };
        let (wa, wb) = (matrix(&mut r), matrix(&mut r));
        let mut sums = IntervalSums::new(mo);
        let mut powers = BandPowers::new(2);
        let (mut direct, mut magnitude) = ([0.0; 3], 0.0);
        // One member's spectra, [Re, Im] laid out [mode][bin], and the bins' weights.
        let mut x = [vec![0.0; mo * bins], vec![0.0; mo * bins]];
        let (mut ca, mut cb) = (vec![0.0; bins], vec![0.0; bins]);
        for k in 0..bins {
            let t = 0.5 * (r() + 1.0);
            let weight = 1e-3 * (1.5 + r());
            (ca[k], cb[k]) = (weight * (1.0 - t), weight * t);
            let xk: Vec<c64> = (0..mo).map(|_| c64::new(r(), r())).collect();
            for (p, z) in xk.iter().enumerate() {
                (x[0][p * bins + k], x[1][p * bins + k]) = (z.re, z.im);
            }
            for p in 0..mo {
                for q in 0..mo {
                    let w = wa[p * mo + q] * (1.0 - t) + wb[p * mo + q] * t;
                    let term = (xk[p].conj() * w * xk[q]).re * weight;
                    match (axial[p], axial[q]) {
                        (true, true) => direct[0] += term,
                        (false, false) => direct[1] += term,
                        _ => {
                            direct[0] += 0.5 * term;
                            direct[1] += 0.5 * term;
                        }
                    }
                    if p != q {
                        direct[2] += term;
                    }
                    magnitude += weight
                        * xk[p].norm()
                        * xk[q].norm()
                        * (wa[p * mo + q].norm() * (1.0 - t) + wb[p * mo + q].norm() * t);
                }
            }
        }
        // In two runs of bins (the second's length not a multiple of the lanes).
        let split = 137;
        sums.add(&x, bins, 0, &ca[..split], &cb[..split]);
        sums.add(&x, bins, split, &ca[split..], &cb[split..]);
        sums.contract([&wa, &wb], &axial, &mut powers, 1);
        let n = (bins + 2 * mo * mo + 16) as f64;
        let bound = 2.0 * n * f64::EPSILON / (1.0 - n * f64::EPSILON) * magnitude;
        let got = [powers.axial[1], powers.radial[1], powers.cross[1]];
        for (g, d) in got.iter().zip(direct) {
            assert!((g - d).abs() <= bound, "{g} against {d}, bound {bound:e}");
            // The forms are of order the magnitude, far above the bound: a wrong term shows.
            assert!(d.abs() > 1e3 * bound, "{d} against the bound {bound:e}");
        }
        assert_eq!(powers.axial[0], 0.0);
        // The sums are zero after the contraction: a second contraction adds nothing.
        sums.contract([&wa, &wb], &axial, &mut powers, 1);
        assert_eq!([powers.axial[1], powers.radial[1], powers.cross[1]], got);
    }
}
