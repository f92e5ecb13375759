//! The pass-by at a microphone: sources moving with the wheel, heard with their delay.
//!
//! The wheel runs along the track at constant speed V, at x_w(t) = V t (x along the modelled
//! rail, 0 at the microphone's foot, t = 0 when the wheel is there). Each source moves with it
//! at a fixed offset, x_s(t) = V t + offset, and radiates band powers W_{s,b} e(t), where e is
//! an optional periodic emission envelope of mean 1 (the flat strikes once per revolution).
//! The microphone is at horizontal distance d from the source line and height z above it, so
//! r_s(t) = sqrt(x_s^2 + d^2 + z^2). Sound emitted at t_e is received at t = t_e + r/c0; the
//! energy emitted during dt_e arrives during dt = (1 + (dr/dt_e)/c0) dt_e, so the received
//! mean-square pressure of band b is
//!
//! ```text
//! p_b^2(t) = sum_s W_{s,b} e(t_e) G(r_s(t_e)) / (1 + V x_s(t_e) / (r_s c0)),
//! G(r) = g rho0 c0 / (4 pi r^2)            (see `propagation`)
//! ```
//!
//! (sources incoherent, omnidirectional). The A-weighted sum p_A^2 = sum_b 10^{A_b/10} p_b^2
//! (A at the exact band centres) is time-weighted F ([`super::time_weighting`]), giving
//! L_pAF(t) and its maximum L_AFmax; the sound exposure level is
//! SEL = L_AE = 10 lg( integral p_A^2 dt / (p0^2 T0) ), T0 = 1 s, and over a pass-by time T_p,
//! L_Aeq,Tp = SEL - 10 lg(T_p / T0). The delay and the Doppler factor change when the energy
//! arrives, not how much: SEL is that of the undelayed field. Closed forms (reflecting
//! ground, constant power, `docs/passby.md`): a point source passing at distance
//! D = sqrt(d^2 + z^2) gives SEL = L_W - 10 lg(2 D V) (+0.16 dB for rho0 c0 = 415 Pa s/m); an
//! infinite line of power W' per metre gives L_p = L_W' - 10 lg(2 D).

use super::propagation::{
    AcousticMedium, Ground, REFERENCE_PRESSURE_PA, power_to_pressure_squared,
};
use super::time_weighting::{TIME_CONSTANT_F_S, exponential_time_weighting};
use super::{PassByError, positive};
use crate::signal::weighting::a_weighting_db;

/// Where the microphone is, and the air and ground between.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassByGeometry {
    /// Horizontal distance from the source line (the modelled rail) to the microphone, m.
    pub distance_m: f64,
    /// Height of the microphone above the source line (the rail head), m.
    pub height_m: f64,
    /// Ground under the sources.
    pub ground: Ground,
    /// The air.
    pub medium: AcousticMedium,
}

/// How a source's intensity depends on the direction of radiation, normalised so that it
/// integrates to the source's power W over the sphere (its mean over directions is 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Directivity {
    /// Omnidirectional: I = W / (4 pi r^2).
    Omni,
    /// A dipole along the horizontal axis across the track (the axle):
    /// I = 3 cos^2(theta) W / (4 pi r^2), theta from the axis, cos theta = d / r with d the
    /// horizontal distance across the track and r the distance, both at emission
    /// (integral of 3 cos^2 theta over the sphere = 4 pi).
    LateralDipole,
}

impl Directivity {
    /// The factor on the omnidirectional intensity at horizontal distance `lateral_m` across
    /// the track and distance `distance_m`: 1, or 3 (d / r)^2.
    pub fn factor(self, lateral_m: f64, distance_m: f64) -> f64 {
        match self {
            Self::Omni => 1.0,
            Self::LateralDipole => 3.0 * (lateral_m / distance_m).powi(2),
        }
    }
}

/// A periodic emission envelope e(t) of mean 1, sampled uniformly over one period from t = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct EmissionEnvelope {
    /// Period, s (one wheel revolution).
    pub period_s: f64,
    /// Samples over one period (normalised to mean 1 on construction).
    samples: Vec<f64>,
}

impl EmissionEnvelope {
    /// The envelope of the non-negative `samples` over `period_s`, scaled to mean 1.
    pub fn new(period_s: f64, samples: &[f64]) -> Result<Self, PassByError> {
        positive("envelope period (s)", period_s)?;
        let mean = samples.iter().sum::<f64>() / samples.len().max(1) as f64;
        if samples.iter().any(|v| !(v.is_finite() && *v >= 0.0)) || mean.is_nan() || mean <= 0.0 {
            return Err(PassByError::invalid(
                "emission envelope",
                format!("{} samples", samples.len()),
                "finite values >= 0 with a positive mean",
            ));
        }
        Ok(Self {
            period_s,
            samples: samples.iter().map(|v| v / mean).collect(),
        })
    }

    /// e(t), linear between samples, periodic.
    pub fn at(&self, t_s: f64) -> f64 {
        let n = self.samples.len();
        let u = (t_s / self.period_s).rem_euclid(1.0) * n as f64;
        let i = (u.floor() as usize).min(n - 1);
        let f = u - i as f64;
        self.samples[i] * (1.0 - f) + self.samples[(i + 1) % n] * f
    }

    /// The envelope laid out over the times `span` (start, end), at its own sample times:
    /// [`Unrolled::at`] equals [`EmissionEnvelope::at`] there, without the modulo.
    pub fn unrolled(&self, (start_s, end_s): (f64, f64)) -> Unrolled {
        let n = self.samples.len();
        let rate = n as f64 / self.period_s;
        let first = (start_s * rate).floor() as i64 - 1;
        let count = ((end_s * rate).ceil() as i64 + 2 - first).max(2) as usize;
        let values = (0..count)
            .map(|j| self.samples[(first + j as i64).rem_euclid(n as i64) as usize])
            .collect();
        Unrolled {
            first_index: first as f64,
            rate_hz: rate,
            values,
        }
    }
}

/// A periodic envelope laid out over a time span ([`EmissionEnvelope::unrolled`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Unrolled {
    /// Index of the first value in the periodic sequence (time `first_index / rate_hz`).
    first_index: f64,
    /// Samples per second.
    rate_hz: f64,
    values: Vec<f64>,
}

impl Unrolled {
    /// e(t), linear between samples; held at the end values outside the span.
    #[inline]
    pub fn at(&self, t_s: f64) -> f64 {
        let (i, f) = self.position(t_s);
        self.value(i, f)
    }

    /// Where `t_s` falls: the sample i before it and the fraction f of the way to the next,
    /// both clamped to the span.
    #[inline(always)]
    fn position(&self, t_s: f64) -> (usize, f64) {
        let u = (t_s * self.rate_hz - self.first_index).max(0.0);
        let i = (u as usize).min(self.values.len() - 2);
        (i, (u - i as f64).min(1.0))
    }

    /// [`Unrolled::position`] of every time of `times_s`, the sample into `index` and the
    /// fraction into `fraction`. The same numbers: u >= 0 (`max` turns a NaN into 0), so
    /// min(floor u, L) = floor(min(u, L)) for the last start L = len - 2, and the clamp before
    /// the conversion lets it run on vector registers (through i32 when L fits, else as in
    /// [`Unrolled::position`]).
    #[inline(always)]
    fn positions(&self, times_s: &[f64], index: &mut [usize], fraction: &mut [f64]) {
        let last = self.values.len() - 2;
        let out = index.iter_mut().zip(fraction.iter_mut()).zip(times_s);
        if i32::try_from(last).is_ok() {
            let last_f = last as f64;
            for ((i, f), &t) in out {
                let u = (t * self.rate_hz - self.first_index).max(0.0);
                // SAFETY: 0 <= u.min(last_f) <= last_f <= i32::MAX and it is not NaN (`max`
                // and `min` return the other operand of a NaN), so the truncation is in
                // range: the same integer as `as i32`, without its saturation branches.
                let k: i32 = unsafe { u.min(last_f).to_int_unchecked() };
                *i = k as usize;
                *f = (u - f64::from(k)).min(1.0);
            }
        } else {
            for ((i, f), &t) in out {
                (*i, *f) = self.position(t);
            }
        }
    }

    /// (1 - f) e_i + f e_{i+1}.
    #[inline(always)]
    fn value(&self, i: usize, f: f64) -> f64 {
        self.values[i] * (1.0 - f) + self.values[i + 1] * f
    }

    /// `acc[j] += p e(t_j) g_j` for the positions (`index`, `fraction`) of
    /// [`Unrolled::positions`]: the term p [(1 - f) e_i + f e_{i+1}] g in that order.
    #[inline(always)]
    fn accumulate(&self, p: f64, gain: &[f64], index: &[usize], fraction: &[f64], acc: &mut [f64]) {
        acc.iter_mut()
            .zip(gain)
            .zip(index.iter().zip(fraction))
            .for_each(|((a, g), (&i, &f))| *a += p * self.value(i, f) * g);
    }

    /// [`Unrolled::accumulate`] four times at once on AVX2 registers: each term's two
    /// samples e_i, e_{i+1} are adjacent, so one 16-byte load per term and two interleaves
    /// give the four e_i and the four e_{i+1} (cheaper than two gathers). Every lane does the
    /// same IEEE operations in the same order as the scalar form (no fused multiply-add), so
    /// the sums are the same bits.
    ///
    /// # Safety
    /// The CPU must support AVX2, and every `index` must come from [`Unrolled::positions`]
    /// of this envelope (then `index + 1 < values.len()`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn accumulate_avx2(
        &self,
        p: f64,
        gain: &[f64],
        index: &[usize],
        fraction: &[f64],
        acc: &mut [f64],
    ) {
        use std::arch::x86_64::{
            _mm256_add_pd, _mm256_loadu_pd, _mm256_loadu2_m128d, _mm256_mul_pd, _mm256_set1_pd,
            _mm256_storeu_pd, _mm256_sub_pd, _mm256_unpackhi_pd, _mm256_unpacklo_pd,
        };
        const LANES: usize = 4;
        let n = acc.len();
        let (gain, index, fraction) = (&gain[..n], &index[..n], &fraction[..n]);
        debug_assert!(index.iter().all(|&i| i + 1 < self.values.len()));
        let (pv, one) = (_mm256_set1_pd(p), _mm256_set1_pd(1.0));
        let e = self.values.as_ptr();
        let blocks = n / LANES;
        for b in 0..blocks {
            let j = b * LANES;
            let i = &index[j..j + LANES];
            // SAFETY: j + LANES <= n, the length of the four slices; e_i and e_{i+1} lie in
            // `values` (the caller's contract).
            unsafe {
                // [e_i0, e_i0+1, e_i2, e_i2+1] and [e_i1, e_i1+1, e_i3, e_i3+1].
                let ac = _mm256_loadu2_m128d(e.add(i[2]), e.add(i[0]));
                let bd = _mm256_loadu2_m128d(e.add(i[3]), e.add(i[1]));
                let (lo, hi) = (_mm256_unpacklo_pd(ac, bd), _mm256_unpackhi_pd(ac, bd));
                let f = _mm256_loadu_pd(fraction.as_ptr().add(j));
                let value = _mm256_add_pd(
                    _mm256_mul_pd(lo, _mm256_sub_pd(one, f)),
                    _mm256_mul_pd(hi, f),
                );
                let term = _mm256_mul_pd(
                    _mm256_mul_pd(pv, value),
                    _mm256_loadu_pd(gain.as_ptr().add(j)),
                );
                let a = acc.as_mut_ptr().add(j);
                _mm256_storeu_pd(a, _mm256_add_pd(_mm256_loadu_pd(a), term));
            }
        }
        let j = blocks * LANES;
        self.accumulate(p, &gain[j..], &index[j..], &fraction[j..], &mut acc[j..]);
    }

    /// Whether `other` has the same sample times (then [`Unrolled::position`] is the same).
    fn same_layout(&self, other: &Unrolled) -> bool {
        self.first_index == other.first_index
            && self.rate_hz == other.rate_hz
            && self.values.len() == other.values.len()
    }
}

/// Sources moving with the wheel under one emission case (e.g. one contact model): their
/// band powers and how the emission varies in time.
#[derive(Debug, Clone, PartialEq)]
pub struct Emission {
    /// Sound power per source and band, W: `band_power_w[source][band]` (the sources of
    /// [`pass_by`]'s `offsets_m`, the bands of its `band_centres_hz`).
    pub band_power_w: Vec<Vec<f64>>,
    /// Periodic emission envelope of mean 1; `None` = constant power.
    pub envelope: Option<EmissionEnvelope>,
}

impl Emission {
    /// A-weighted power of each source, W: sum_b 10^{A(f_b)/10} W_{s,b}.
    pub fn a_weighted_power_w(&self, band_centres_hz: &[f64]) -> Vec<f64> {
        let weights: Vec<f64> = band_centres_hz
            .iter()
            .map(|&f| 10f64.powf(a_weighting_db(f) / 10.0))
            .collect();
        self.band_power_w
            .iter()
            .map(|w| w.iter().zip(&weights).map(|(w, a)| w * a).sum())
            .collect()
    }
}

/// Reception times of a pass-by: `start_s + n step_s` for n = 0 .. `samples` - 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeGrid {
    /// First reception time, s (0 = the wheel at the microphone's foot).
    pub start_s: f64,
    /// Time step, s.
    pub step_s: f64,
    /// Number of samples.
    pub samples: usize,
}

/// The static A-weighted level of a pass-by falls this far, in dB, at the ends of the range
/// chosen by [`TimeGrid::automatic`]. 30 dB keeps the exposure of a point source within
/// 10 lg((2/pi) atan(sqrt(10^3 - 1))) = -0.09 dB of the infinite pass-by and puts L_pAF at the
/// ends well below L_AFmax - 20 dB.
pub const RANGE_DROP_DB: f64 = 30.0;

/// At most this many reception times in a pass-by (about 5 s of work per 1000 sources).
pub const MAX_PASSBY_SAMPLES: usize = 5_000_000;

impl TimeGrid {
    /// The reception times from `start_s` to at least `end_s` in steps of `step_s`, aligned
    /// so that t = 0 is a sample (grids of the same step are commensurate).
    pub fn between(start_s: f64, end_s: f64, step_s: f64) -> Result<Self, PassByError> {
        positive("pass-by time step (s)", step_s)?;
        if !(start_s.is_finite() && end_s.is_finite() && end_s > start_s) {
            return Err(PassByError::invalid(
                "pass-by time range (s)",
                format!("[{start_s}, {end_s}]"),
                "finite, end after start",
            ));
        }
        let first = (start_s / step_s).floor();
        let last = (end_s / step_s).ceil();
        let samples = (last - first) as usize + 1;
        if samples > MAX_PASSBY_SAMPLES {
            return Err(PassByError::invalid(
                "pass-by samples",
                samples,
                format!(
                    "at most {MAX_PASSBY_SAMPLES} (range [{start_s:.3}, {end_s:.3}] s in steps of \
                     {step_s} s: a slower wheel passes for longer)"
                ),
            ));
        }
        Ok(Self {
            start_s: first * step_s,
            step_s,
            samples,
        })
    }

    /// The range from far to far: the wheel positions x_w where the static, undelayed,
    /// constant-power A-weighted mean square sum_s W_{A,s} / ((x_w + o_s)^2 + D^2) of any
    /// emission is within [`RANGE_DROP_DB`] of its maximum, turned into reception times
    /// x_w / V + r/c0 (r from the wheel to the microphone). Beyond the sources' span every term
    /// falls monotonically outward, so the walk outward stops at the last such position
    /// (to within D/4).
    pub fn automatic(
        offsets_m: &[f64],
        emissions: &[Emission],
        band_centres_hz: &[f64],
        speed_m_s: f64,
        geometry: &PassByGeometry,
        step_s: f64,
    ) -> Result<Self, PassByError> {
        positive("speed (m/s)", speed_m_s)?;
        let d2 = geometry.distance_m.powi(2) + geometry.height_m.powi(2);
        let big_d = positive("receiver distance (m)", d2.sqrt())?;
        geometry.medium.impedance_pa_s_m()?;
        let c0 = geometry.medium.sound_speed_m_s;
        let (lo, hi) = offsets_m
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &o| {
                (a.min(o), b.max(o))
            });
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(PassByError::invalid(
                "source offsets (m)",
                format!("{} sources", offsets_m.len()),
                "at least one finite offset",
            ));
        }
        let powers: Vec<Vec<f64>> = emissions
            .iter()
            .map(|e| e.a_weighted_power_w(band_centres_hz))
            .collect();
        let level = |p: &[f64], xw: f64| -> f64 {
            offsets_m
                .iter()
                .zip(p)
                .map(|(o, w)| w / ((xw + o).powi(2) + d2))
                .sum()
        };
        // Maximum over wheel positions that bring some source within 3 D of the microphone,
        // sampled every D/10 (the sum is smooth on the scale D).
        let dx = big_d / 10.0;
        let n_scan = ((hi - lo + 6.0 * big_d) / dx).ceil() as usize + 1;
        let thresholds: Vec<f64> = powers
            .iter()
            .map(|p| {
                let max = (0..n_scan)
                    .map(|i| level(p, -hi - 3.0 * big_d + i as f64 * dx))
                    .fold(0.0, f64::max);
                max * 10f64.powf(-RANGE_DROP_DB / 10.0)
            })
            .collect();
        if thresholds.iter().any(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(PassByError::invalid(
                "source powers (W)",
                "no positive A-weighted power",
                "finite, non-negative powers with a positive sum in every emission",
            ));
        }
        let above = |xw: f64| {
            powers
                .iter()
                .zip(&thresholds)
                .any(|(p, &t)| level(p, xw) >= t)
        };
        let walk = |from: f64, dir: f64| {
            let mut x = from;
            while above(x) {
                x += dir * big_d / 4.0;
            }
            x
        };
        let (x_start, x_end) = (walk(-hi, -1.0), walk(-lo, 1.0));
        let reception = |xw: f64| xw / speed_m_s + (xw * xw + d2).sqrt() / c0;
        Self::between(reception(x_start), reception(x_end), step_s)
    }

    /// Reception times, s.
    pub fn times_s(&self) -> Vec<f64> {
        (0..self.samples)
            .map(|i| self.start_s + i as f64 * self.step_s)
            .collect()
    }
}

/// The levels of one emission case at the microphone during a pass-by.
#[derive(Debug, Clone, PartialEq)]
pub struct PassByLevels {
    /// A-weighted mean-square pressure p_A^2(t), Pa^2.
    pub a_weighted_p2_pa2: Vec<f64>,
    /// L_pAF(t), dB re 20 uPa (time weighting F).
    pub lpaf_db: Vec<f64>,
    /// Maximum of L_pAF, dB re 20 uPa.
    pub lafmax_db: f64,
    /// Index of the maximum of L_pAF.
    pub lafmax_index: usize,
    /// Sound exposure level L_AE, dB re (20 uPa)^2 s.
    pub sel_db: f64,
}

impl PassByLevels {
    /// The levels of the A-weighted mean square `p2` sampled every `step_s`: L_pAF(t) (time
    /// weighting F from silence before the first sample), its maximum and the exposure
    /// SEL = 10 lg(sum p2 step / (p0^2 1 s)).
    pub fn from_a_weighted_p2(p2: Vec<f64>, step_s: f64) -> Self {
        let p0 = REFERENCE_PRESSURE_PA * REFERENCE_PRESSURE_PA;
        let lpaf_db: Vec<f64> = exponential_time_weighting(&p2, step_s, TIME_CONSTANT_F_S)
            .iter()
            .map(|y| 10.0 * (y / p0).log10())
            .collect();
        let (lafmax_index, lafmax_db) =
            lpaf_db
                .iter()
                .copied()
                .enumerate()
                .fold((0, f64::NEG_INFINITY), |best, (i, l)| {
                    if l > best.1 { (i, l) } else { best }
                });
        let exposure: f64 = p2.iter().sum::<f64>() * step_s;
        Self {
            a_weighted_p2_pa2: p2,
            lpaf_db,
            lafmax_db,
            lafmax_index,
            sel_db: 10.0 * (exposure / p0).log10(),
        }
    }

    /// The levels of the energetic sum of `parts` (same grid), sample by sample.
    pub fn energetic_sum(parts: &[&PassByLevels], step_s: f64) -> Self {
        let n = parts.first().map_or(0, |p| p.a_weighted_p2_pa2.len());
        let p2 = (0..n)
            .map(|i| parts.iter().map(|p| p.a_weighted_p2_pa2[i]).sum())
            .collect();
        Self::from_a_weighted_p2(p2, step_s)
    }

    /// L_Aeq over a pass-by time `duration_s`: SEL - 10 lg(T_p / 1 s), dB re 20 uPa.
    pub fn laeq_db(&self, duration_s: f64) -> f64 {
        self.sel_db - 10.0 * duration_s.log10()
    }
}

/// A pass-by at the microphone, on a uniform grid of reception times.
#[derive(Debug, Clone, PartialEq)]
pub struct PassBy {
    /// The reception times.
    pub grid: TimeGrid,
    /// Reception time, s (0 when the wheel is at the microphone's foot).
    pub time_s: Vec<f64>,
    /// Wheel position at that time relative to the microphone's foot, m: V t.
    pub wheel_position_m: Vec<f64>,
    /// Sources kept (see [`pass_by`]).
    pub sources_used: usize,
    /// The levels of each emission, in the order given.
    pub levels: Vec<PassByLevels>,
}

/// Sources are dropped, the weakest first, while their summed A-weighted power stays below
/// this fraction of every emission's total: each source contributes to the exposure in
/// proportion to its power (all pass the microphone), so SEL changes by less than
/// 10 lg(1 - 1e-4) = -0.0004 dB.
pub const DROPPED_POWER_FRACTION: f64 = 1e-4;

/// The pass-by of sources at `offsets_m` from the wheel moving at `speed_m_s`, under each of
/// the `emissions`, received at `geometry` at the times of `grid`; band powers refer to
/// `band_centres_hz` (exact centres, for the A-weighting).
///
/// Sources whose A-weighted power is negligible in every emission are dropped
/// ([`DROPPED_POWER_FRACTION`]). For each reception time t and source at X = V t + o (where
/// it would be without the delay), the delay u = t - t_e solves (c0 u)^2 = (X - V u)^2 + D^2:
/// u = (X^2 + D^2) / (sqrt(c0^2 X^2 + (c0^2 - V^2) D^2) + V X); the source was then at
/// x = X - V u, r = c0 u, and contributes W_A e(t - u) g rho0 c0 / (4 pi r^2) / (1 + V x/(r c0)).
/// The geometry is computed once for all emissions; reception times run in parallel, and each
/// sum runs over the sources in their given order, so the result does not depend on the number
/// of threads.
pub fn pass_by(
    offsets_m: &[f64],
    emissions: &[Emission],
    band_centres_hz: &[f64],
    speed_m_s: f64,
    geometry: &PassByGeometry,
    grid: TimeGrid,
) -> Result<PassBy, PassByError> {
    let sources = PassBySources {
        offsets_m,
        emissions,
        band_centres_hz,
        speed_m_s,
    };
    let (p2, sources_used) = a_weighted_p2(&sources, geometry, Directivity::Omni, grid)?;
    let time_s = grid.times_s();
    Ok(PassBy {
        grid,
        wheel_position_m: time_s.iter().map(|t| speed_m_s * t).collect(),
        time_s,
        sources_used,
        levels: p2
            .into_iter()
            .map(|p| PassByLevels::from_a_weighted_p2(p, grid.step_s))
            .collect(),
    })
}

/// The sources of a pass-by: where they sit relative to the wheel, what each emission gives
/// them per band, and the speed they pass at ([`a_weighted_p2`]).
#[derive(Debug, Clone, Copy)]
pub struct PassBySources<'a> {
    /// Offsets from the wheel along the track, m (one per source).
    pub offsets_m: &'a [f64],
    /// The emissions: band powers per source ([`Emission::band_power_w`]) and envelopes.
    pub emissions: &'a [Emission],
    /// Exact band centres of the band powers, Hz (for the A-weighting).
    pub band_centres_hz: &'a [f64],
    /// V, m/s.
    pub speed_m_s: f64,
}

/// The A-weighted mean-square pressure p_A^2(t) in Pa^2 of each emission of `sources` at the
/// times of `grid` ([`pass_by`], which this computes, with every source of the given
/// `directivity` evaluated at the emission geometry: d = `geometry.distance_m` across the
/// track, r = c0 u), and the number of sources kept.
///
/// In steps: the inputs checked ([`PassBySources::check`]), the sources that matter kept
/// with their A-weighted powers (`KeptSources::select`), each envelope laid out over the
/// emission times (`envelopes_over_emission`), then the sum over sources of each reception
/// time (`sum_over_sources`).
pub fn a_weighted_p2(
    sources: &PassBySources<'_>,
    geometry: &PassByGeometry,
    directivity: Directivity,
    grid: TimeGrid,
) -> Result<(Vec<Vec<f64>>, usize), PassByError> {
    let rho_c = sources.check(geometry, grid)?;
    let PassBySources {
        offsets_m,
        emissions,
        band_centres_hz,
        speed_m_s,
    } = *sources;
    let sources = KeptSources::select(offsets_m, emissions, band_centres_hz);
    let path = SourcePath {
        speed_m_s,
        sound_speed_m_s: geometry.medium.sound_speed_m_s,
        distance2_m2: geometry.distance_m.powi(2) + geometry.height_m.powi(2),
        lateral_m: geometry.distance_m,
        ground_factor: power_to_pressure_squared(rho_c, 1.0, geometry.ground),
        directivity,
    };
    let unrolled = envelopes_over_emission(emissions, &sources.offsets_m, &path, grid);
    let p2 = sum_over_sources(&sources, &unrolled, &path, grid);
    Ok((p2, sources.offsets_m.len()))
}

impl PassBySources<'_> {
    /// The checks of [`a_weighted_p2`]'s inputs (with the receiver `geometry` and `grid`);
    /// returns rho0 c0 of the air, Pa s/m.
    pub fn check(&self, geometry: &PassByGeometry, grid: TimeGrid) -> Result<f64, PassByError> {
        let PassBySources {
            offsets_m,
            emissions,
            band_centres_hz,
            speed_m_s,
        } = *self;
        positive("speed (m/s)", speed_m_s)?;
        positive("receiver distance (m)", geometry.distance_m)?;
        positive("time step (s)", grid.step_s)?;
        if !(geometry.height_m.is_finite() && grid.start_s.is_finite() && grid.samples > 0) {
            return Err(PassByError::invalid(
                "pass-by grid",
                format!("start {} s, {} samples", grid.start_s, grid.samples),
                "a finite start, at least one sample and a finite receiver height",
            ));
        }
        let rho_c = geometry.medium.impedance_pa_s_m()?;
        let c0 = geometry.medium.sound_speed_m_s;
        if speed_m_s >= c0 {
            return Err(PassByError::invalid(
                "speed (m/s)",
                speed_m_s,
                format!("below the speed of sound {c0} m/s"),
            ));
        }
        for e in emissions {
            if e.band_power_w.len() != offsets_m.len()
                || e.band_power_w
                    .iter()
                    .any(|w| w.len() != band_centres_hz.len())
                || e.band_power_w
                    .iter()
                    .flatten()
                    .any(|w| !(w.is_finite() && *w >= 0.0))
            {
                return Err(PassByError::invalid(
                    "band powers of an emission",
                    format!("{} sources", e.band_power_w.len()),
                    format!(
                        "finite powers >= 0 for each of the {} sources and {} bands",
                        offsets_m.len(),
                        band_centres_hz.len()
                    ),
                ));
            }
        }
        Ok(rho_c)
    }
}

/// The sources that matter in some emission ([`DROPPED_POWER_FRACTION`]), in their given
/// order, with their A-weighted powers.
struct KeptSources {
    /// Offsets from the wheel, m.
    offsets_m: Vec<f64>,
    /// A-weighted power W_A per emission and kept source, W: `power_w[emission][source]`.
    power_w: Vec<Vec<f64>>,
}

impl KeptSources {
    /// Per emission the sources sorted by A-weighted power, dropped from the weakest while
    /// their sum stays within [`DROPPED_POWER_FRACTION`] of the total; a source is kept if
    /// some emission keeps it.
    fn select(offsets_m: &[f64], emissions: &[Emission], band_centres_hz: &[f64]) -> Self {
        let powers: Vec<Vec<f64>> = emissions
            .iter()
            .map(|e| e.a_weighted_power_w(band_centres_hz))
            .collect();
        let mut keep = vec![false; offsets_m.len()];
        for p in &powers {
            let total: f64 = p.iter().sum();
            let mut order: Vec<usize> = (0..p.len()).collect();
            order.sort_by(|&a, &b| p[a].total_cmp(&p[b]).then(a.cmp(&b)));
            let mut dropped = 0.0;
            for &i in &order {
                dropped += p[i];
                if dropped > DROPPED_POWER_FRACTION * total {
                    keep[i] = true;
                }
            }
        }
        let kept: Vec<usize> = (0..offsets_m.len()).filter(|&i| keep[i]).collect();
        Self {
            offsets_m: kept.iter().map(|&i| offsets_m[i]).collect(),
            power_w: powers
                .iter()
                .map(|p| kept.iter().map(|&i| p[i]).collect())
                .collect(),
        }
    }
}

/// A source's path past the microphone and what its sound meets on the way: the
/// source-independent constants of the sum over sources.
struct SourcePath {
    /// V, m/s.
    speed_m_s: f64,
    /// c0, m/s.
    sound_speed_m_s: f64,
    /// D^2 = d^2 + z^2, m^2.
    distance2_m2: f64,
    /// d, the horizontal distance across the track, m (for the directivity).
    lateral_m: f64,
    /// g rho0 c0 / (4 pi), Pa^2 m^2 / W ([`power_to_pressure_squared`] at 1 m).
    ground_factor: f64,
    directivity: Directivity,
}

impl SourcePath {
    /// For the reception times `times_s` and a source at `offset_m` from the wheel: the
    /// propagation factor g rho0 c0 D(theta) / (4 pi r^2) / (1 + V x / (r c0)) into `gain`
    /// and the emission time t - u into `emitted_s` (the delay u as in [`pass_by`]).
    ///
    /// With X = V t + o, a = X^2 + D^2 and b = sqrt(c0^2 X^2 + (c0^2 - V^2) D^2) + V X the
    /// delay is u = a / b, and with r = c0 u, x = X - V u:
    /// r^2 + V x r / c0 = u ((c0^2 - V^2) u + V X) = a q / b^2, q = (c0^2 - V^2) a + V X b.
    /// One division w = 1 / (a b q) gives u = a^2 q w, the factor g rho0 c0 / (4 pi) b^3 w
    /// and, for the dipole, 3 (d / r)^2 = 3 d^2 / c0^2 (b^2 q w)^2. One loop without branches
    /// per directivity, so that the square roots and the division run on vector registers.
    #[inline(always)]
    fn geometry(&self, offset_m: f64, times_s: &[f64], gain: &mut [f64], emitted_s: &mut [f64]) {
        let (v, c0, d2) = (self.speed_m_s, self.sound_speed_m_s, self.distance2_m2);
        let (c2v, k_g) = (c0 * c0 - v * v, self.ground_factor);
        let dipole = 3.0 * (self.lateral_m / c0).powi(2);
        // (a, b, q, w) of the reception time t.
        let terms = |t: f64| {
            let big_x = v * t + offset_m;
            let a = big_x * big_x + d2;
            let b = (c0 * c0 * big_x * big_x + c2v * d2).sqrt() + v * big_x;
            let q = c2v * a + v * big_x * b;
            (a, b, q, 1.0 / (a * b * q))
        };
        let out = gain.iter_mut().zip(emitted_s.iter_mut()).zip(times_s);
        match self.directivity {
            Directivity::Omni => {
                for ((g, te), &t) in out {
                    let (a, b, q, w) = terms(t);
                    *g = k_g * (b * b * b * w);
                    *te = t - a * a * q * w;
                }
            }
            Directivity::LateralDipole => {
                for ((g, te), &t) in out {
                    let (a, b, q, w) = terms(t);
                    // 1 / u = b / a = b^2 q w.
                    let inverse_u = b * b * q * w;
                    *g = k_g * (b * b * b * w) * (dipole * inverse_u * inverse_u);
                    *te = t - a * a * q * w;
                }
            }
        }
    }
}

/// Each emission's envelope laid out over the emission times of `grid`: from the first
/// reception time less the longest delay (the farthest source at the ends of the range,
/// approaching at c0 - V) to the last reception time.
fn envelopes_over_emission(
    emissions: &[Emission],
    offsets_m: &[f64],
    path: &SourcePath,
    grid: TimeGrid,
) -> Vec<Option<Unrolled>> {
    let (v, c0) = (path.speed_m_s, path.sound_speed_m_s);
    let last_s = grid.start_s + (grid.samples - 1) as f64 * grid.step_s;
    let far = (v * grid.start_s).abs().max((v * last_s).abs())
        + offsets_m.iter().fold(0.0, |m: f64, o| m.max(o.abs()))
        + path.distance2_m2.sqrt();
    let te_span = (
        grid.start_s - far / (c0 - v) - grid.step_s,
        grid.start_s + grid.samples as f64 * grid.step_s,
    );
    emissions
        .iter()
        .map(|e| e.envelope.as_ref().map(|env| env.unrolled(te_span)))
        .collect()
}

/// Reception times per block of the sum over sources: 512 times make 4 kB per geometry
/// array (in the first-level cache) and enough blocks to share among threads.
const TIMES_PER_BLOCK: usize = 512;

/// p_A^2(t) of each emission, Pa^2: sum over the kept sources of W_A e(t - u) times the
/// propagation factor ([`SourcePath::geometry`]). Blocks of reception times run in parallel
/// ([`SumOverSources::block`]); every sample's sum runs over the sources in the same order
/// whatever the threads.
fn sum_over_sources(
    sources: &KeptSources,
    unrolled: &[Option<Unrolled>],
    path: &SourcePath,
    grid: TimeGrid,
) -> Vec<Vec<f64>> {
    use rayon::prelude::*;
    let sum = SumOverSources::new(sources, unrolled, path);
    let time_s = grid.times_s();
    let ne = unrolled.len();
    let blocks: Vec<Vec<f64>> = time_s
        .par_chunks(TIMES_PER_BLOCK)
        .map(|times| sum.block(times))
        .collect();
    (0..ne)
        .map(|e| {
            blocks
                .iter()
                .flat_map(|b| {
                    let len = b.len() / ne;
                    &b[e * len..(e + 1) * len]
                })
                .copied()
                .collect()
        })
        .collect()
}

/// The inputs of the sum over sources, with the envelopes grouped by their sample times
/// (the envelopes of one run share them, so where an emission time falls is found once per
/// layout, not once per emission).
struct SumOverSources<'a> {
    sources: &'a KeptSources,
    unrolled: &'a [Option<Unrolled>],
    path: &'a SourcePath,
    /// The distinct layouts of the envelopes.
    layouts: Vec<&'a Unrolled>,
    /// The layout of each emission's envelope (`None`: constant power).
    layout_of: Vec<Option<usize>>,
    /// Whether the CPU has AVX2 (then [`SumOverSources::block`] runs compiled for it).
    avx2: bool,
}

impl<'a> SumOverSources<'a> {
    fn new(
        sources: &'a KeptSources,
        unrolled: &'a [Option<Unrolled>],
        path: &'a SourcePath,
    ) -> Self {
        let mut layouts: Vec<&Unrolled> = Vec::new();
        let layout_of = unrolled
            .iter()
            .map(|env| {
                let env = env.as_ref()?;
                Some(match layouts.iter().position(|l| l.same_layout(env)) {
                    Some(l) => l,
                    None => {
                        layouts.push(env);
                        layouts.len() - 1
                    }
                })
            })
            .collect();
        #[cfg(target_arch = "x86_64")]
        let avx2 = std::is_x86_feature_detected!("avx2");
        #[cfg(not(target_arch = "x86_64"))]
        let avx2 = false;
        Self {
            sources,
            unrolled,
            path,
            layouts,
            layout_of,
            avx2,
        }
    }

    /// p_A^2 of each emission at the reception times `times` (at most [`TIMES_PER_BLOCK`]),
    /// emission after emission. On an x86-64 CPU with AVX2 the same code runs compiled for it
    /// (four lanes instead of SSE2's two in the geometry and position loops); Rust never
    /// fuses a multiply and an add, so each lane performs the same IEEE operations in the
    /// same order and the sums are bit-identical either way (unit test).
    fn block(&self, times: &[f64]) -> Vec<f64> {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: the CPU supports AVX2 (detected by `SumOverSources::new`).
            return unsafe { self.block_avx2(times) };
        }
        self.block_portable(times)
    }

    /// [`SumOverSources::block`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn block_avx2(&self, times: &[f64]) -> Vec<f64> {
        self.block_with::<true>(times)
    }

    /// [`SumOverSources::block`] for the build's baseline instruction set.
    fn block_portable(&self, times: &[f64]) -> Vec<f64> {
        self.block_with::<false>(times)
    }

    /// The block's sum: per source (in their order) the geometry once for all emissions,
    /// where its emission times fall once per envelope layout, then each emission's terms
    /// (with `AVX2`, only when compiled for it, the enveloped terms four at a time,
    /// [`Unrolled::accumulate_avx2`]).
    #[inline(always)]
    fn block_with<const AVX2: bool>(&self, times: &[f64]) -> Vec<f64> {
        let len = times.len();
        let ne = self.unrolled.len();
        let mut out = vec![0.0; len * ne];
        let mut gain = [0.0; TIMES_PER_BLOCK];
        let mut emitted = [0.0; TIMES_PER_BLOCK];
        let (gain, emitted) = (&mut gain[..len], &mut emitted[..len]);
        let mut index = vec![vec![0usize; len]; self.layouts.len()];
        let mut fraction = vec![vec![0.0; len]; self.layouts.len()];
        for (k, &o) in self.sources.offsets_m.iter().enumerate() {
            self.path.geometry(o, times, gain, emitted);
            for ((layout, i), f) in self.layouts.iter().zip(&mut index).zip(&mut fraction) {
                layout.positions(emitted, i, f);
            }
            let cases = self
                .unrolled
                .iter()
                .zip(&self.layout_of)
                .zip(&self.sources.power_w);
            for (acc, ((env, layout), p)) in out.chunks_exact_mut(len).zip(cases) {
                let p = p[k];
                match (env, layout) {
                    (Some(env), Some(l)) => {
                        #[cfg(target_arch = "x86_64")]
                        if AVX2 {
                            // SAFETY: `block_with::<true>` runs only in `block_avx2` (the
                            // CPU has AVX2), and `index[l]` holds the positions in the
                            // layout of `env` (`same_layout`: the same length).
                            unsafe { env.accumulate_avx2(p, gain, &index[*l], &fraction[*l], acc) };
                            continue;
                        }
                        env.accumulate(p, gain, &index[*l], &fraction[*l], acc);
                    }
                    _ => acc.iter_mut().zip(&*gain).for_each(|(a, g)| *a += p * g),
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const AIR: AcousticMedium = AcousticMedium {
        density_kg_m3: 1.21,
        sound_speed_m_s: 343.0,
    };
    /// 10 lg(rho0 c0 W_ref / p_ref^2): the offset of the closed forms for real air.
    fn air_term_db() -> f64 {
        10.0 * (1.21 * 343.0 * 1e-12 / (REFERENCE_PRESSURE_PA * REFERENCE_PRESSURE_PA)).log10()
    }
    fn geometry(ground: Ground) -> PassByGeometry {
        PassByGeometry {
            distance_m: 6.75,
            height_m: 1.2,
            ground,
            medium: AIR,
        }
    }
    fn level_w(w: f64) -> f64 {
        10.0 * (w / 1e-12).log10()
    }
    /// One source per offset, each with the band powers `w`, constant emission.
    fn steady(n: usize, w: &[f64]) -> Emission {
        Emission {
            band_power_w: vec![w.to_vec(); n],
            envelope: None,
        }
    }
    fn grid(start_s: f64, end_s: f64, step_s: f64) -> TimeGrid {
        TimeGrid::between(start_s, end_s, step_s).unwrap()
    }

    #[test]
    fn a_moving_point_source_has_the_closed_form_exposure() {
        // SEL = L_W - 10 lg(2 D V) over a reflecting ground (1 kHz: A = 0 dB), for a pass
        // from -T to T with T = 1000 D / V: the truncation costs 10 lg((2/pi) atan(1000))
        // = -0.003 dB, allowed in the tolerance. Free field: 3 dB less.
        let v = 30.0;
        let g = geometry(Ground::Reflecting);
        let big_d = (g.distance_m.powi(2) + g.height_m.powi(2)).sqrt();
        let t = 1000.0 * big_d / v;
        let e = [steady(1, &[1e-3])];
        let p = pass_by(&[0.0], &e, &[1000.0], v, &g, grid(-t, t, 2e-3)).unwrap();
        let l = &p.levels[0];
        let expected = level_w(1e-3) - 10.0 * (2.0 * big_d * v).log10() + air_term_db();
        assert!(
            (l.sel_db - expected).abs() < 0.01,
            "{} vs {expected}",
            l.sel_db
        );
        let g_free = geometry(Ground::FreeField);
        let free = pass_by(&[0.0], &e, &[1000.0], v, &g_free, grid(-t, t, 2e-3)).unwrap();
        assert!((l.sel_db - free.levels[0].sel_db - 10.0 * 2f64.log10()).abs() < 1e-9);
        // The delay D/c0 and the Doppler factor 1/(1 + M x/r) (M = V/c0, the approaching
        // source louder) put the received peak where r^2 + M x r is least, x = -M D/2, i.e.
        // at t = D/c0 - M D/(2V) = D/(2 c0) to first order in M.
        let imax = argmax(&l.a_weighted_p2_pa2);
        assert!(
            (p.time_s[imax] - big_d / (2.0 * 343.0)).abs() < 2e-3,
            "{}",
            p.time_s[imax]
        );
    }

    /// Index of the largest value (the first, on ties).
    fn argmax(v: &[f64]) -> usize {
        v.iter()
            .enumerate()
            .fold(0, |b, (i, &x)| if x > v[b] { i } else { b })
    }

    #[test]
    fn the_closed_form_delay_solves_the_emission_equation() {
        // For a source ahead of the wheel by 5 m passing at 40 m/s, the emission time of
        // each received sample must satisfy t - t_e = r(t_e)/c0; checked through the
        // envelope: a narrow pulse emitted at t_e = 0 (x = 5 m, r = sqrt(25 + D^2)) is
        // received at r/c0.
        let g = geometry(Ground::Reflecting);
        let d2 = g.distance_m.powi(2) + g.height_m.powi(2);
        let pulse: Vec<f64> = (0..10_000)
            .map(|i| if i == 0 { 1.0 } else { 0.0 })
            .collect();
        let e = [Emission {
            band_power_w: vec![vec![1e-3]],
            envelope: Some(EmissionEnvelope::new(10.0, &pulse).unwrap()),
        }];
        let p = pass_by(&[5.0], &e, &[1000.0], 40.0, &g, grid(-0.5, 0.5, 1e-4)).unwrap();
        let l = &p.levels[0];
        let imax = argmax(&l.a_weighted_p2_pa2);
        let expected = (25.0 + d2).sqrt() / 343.0;
        assert!(
            (p.time_s[imax] - expected).abs() < 1.5e-4,
            "{}",
            p.time_s[imax]
        );
    }

    #[test]
    fn a_long_incoherent_line_gives_the_line_source_level() {
        // W' = 1e-4 W/m as point sources every 0.1 m over +-2 km: L_p = L_W' - 10 lg(2 D)
        // at the middle of the pass (the ends beyond 2 km add < 10 lg(1 + D/(pi 1000)) = 0.01 dB;
        // dropping the weakest 1e-4 of the power, 0.0004 dB).
        let g = geometry(Ground::Reflecting);
        let big_d = (g.distance_m.powi(2) + g.height_m.powi(2)).sqrt();
        let spacing = 0.1;
        let offsets: Vec<f64> = (-20_000..=20_000).map(|i| i as f64 * spacing).collect();
        let e = [steady(offsets.len(), &[1e-4 * spacing])];
        let p = pass_by(&offsets, &e, &[1000.0], 10.0, &g, grid(-0.01, 0.01, 0.01)).unwrap();
        let lp = 10.0 * (p.levels[0].a_weighted_p2_pa2[1] / 4e-10).log10();
        let expected = level_w(1e-4) - 10.0 * (2.0 * big_d).log10() + air_term_db();
        assert!((lp - expected).abs() < 0.02, "{lp} vs {expected}");
    }

    #[test]
    fn a_fixed_point_source_and_the_a_weighting_of_bands() {
        // A source barely moving during the window: L_p = L_W - 10 lg(2 pi r^2) + air term;
        // A-weighting per IEC 61672-1 at 100 Hz: -19.1 dB (the 100 Hz source against the
        // same power at 1 kHz, A = 0).
        let g = geometry(Ground::Reflecting);
        let e = [steady(1, &[0.0, 1e-3]), steady(1, &[1e-3, 0.0])];
        let p = pass_by(
            &[0.0],
            &e,
            &[100.0, 1000.0],
            1e-6,
            &g,
            grid(0.0, 0.02, 0.01),
        )
        .unwrap();
        let r2 = g.distance_m.powi(2) + g.height_m.powi(2);
        let lp1k = 10.0 * (p.levels[0].a_weighted_p2_pa2[0] / 4e-10).log10();
        let expected = level_w(1e-3) - 10.0 * (2.0 * PI * r2).log10() + air_term_db();
        assert!((lp1k - expected).abs() < 1e-6);
        let ratio = p.levels[1].a_weighted_p2_pa2[0] / p.levels[0].a_weighted_p2_pa2[0];
        assert!((10.0 * ratio.log10() + 19.1).abs() < 0.05);
    }

    #[test]
    fn an_envelope_moves_energy_in_time_but_not_the_exposure() {
        // Impacts once per 0.1 s (a 1 ms pulse): same SEL as steady emission of the same
        // mean power; the F-weighted maximum is higher than steady.
        let g = geometry(Ground::Reflecting);
        let pulse: Vec<f64> = (0..100).map(|i| if i == 0 { 1.0 } else { 0.0 }).collect();
        let e = [
            steady(1, &[1e-3]),
            Emission {
                band_power_w: vec![vec![1e-3]],
                envelope: Some(EmissionEnvelope::new(0.1, &pulse).unwrap()),
            },
        ];
        let p = pass_by(&[0.0], &e, &[1000.0], 20.0, &g, grid(-20.0, 20.0, 2e-4)).unwrap();
        let (steady, pulsed) = (&p.levels[0], &p.levels[1]);
        assert!((steady.sel_db - pulsed.sel_db).abs() < 0.05);
        assert!(pulsed.lafmax_db > steady.lafmax_db + 1.0);
        assert!(EmissionEnvelope::new(0.1, &[0.0, 0.0]).is_err());
        // The laid-out envelope is the periodic one, without the modulo.
        let env = EmissionEnvelope::new(0.1, &[1.0, 3.0, 0.0, 2.0, 5.0]).unwrap();
        let u = env.unrolled((-0.73, 0.41));
        for i in 0..=1140 {
            let t = -0.73 + i as f64 * 1e-3;
            assert!(
                (u.at(t) - env.at(t)).abs() < 1e-9,
                "{t}: {} {}",
                u.at(t),
                env.at(t)
            );
        }
    }

    #[test]
    fn the_vector_paths_give_the_scalar_numbers_bit_for_bit() {
        // Where emission times fall: the batch form against the one-time form, inside the
        // span, before it, beyond it and at infinity.
        let env = EmissionEnvelope::new(0.1, &[1.0, 3.0, 0.0, 2.0, 5.0]).unwrap();
        let u = env.unrolled((-0.73, 0.41));
        let times: Vec<f64> = (0..1500)
            .map(|i| -1.0 + i as f64 * 1.1e-3)
            .chain([f64::INFINITY, f64::NEG_INFINITY, -0.73, 0.41])
            .collect();
        let (mut index, mut fraction) = (vec![0; times.len()], vec![0.0; times.len()]);
        u.positions(&times, &mut index, &mut fraction);
        for ((&t, &i), &f) in times.iter().zip(&index).zip(&fraction) {
            let (i0, f0) = u.position(t);
            assert_eq!((i, f.to_bits()), (i0, f0.to_bits()), "t = {t}");
        }
        // The sum over sources: the build for the CPU (AVX2 where it has it) against the
        // baseline instruction set, two envelopes of one layout and a constant emission.
        let pulse: Vec<f64> = (0..50).map(|i| 1.0 + (i % 7) as f64).collect();
        let ramp: Vec<f64> = (0..50).map(|i| i as f64).collect();
        let offsets: Vec<f64> = (0..9).map(|k| -2.0 + 0.45 * k as f64).collect();
        let band = |k: usize| vec![1e-4 * (1 + k) as f64, 2e-5];
        let emission = |envelope| Emission {
            band_power_w: (0..offsets.len()).map(band).collect(),
            envelope,
        };
        let e = [
            emission(Some(EmissionEnvelope::new(0.07, &pulse).unwrap())),
            emission(None),
            emission(Some(EmissionEnvelope::new(0.07, &ramp).unwrap())),
        ];
        let g = geometry(Ground::Reflecting);
        let grid = grid(-3.0, 3.0, 1e-3);
        for directivity in [Directivity::Omni, Directivity::LateralDipole] {
            let kept = KeptSources::select(&offsets, &e, &[500.0, 2000.0]);
            let path = SourcePath {
                speed_m_s: 30.0,
                sound_speed_m_s: 343.0,
                distance2_m2: 6.75f64.powi(2) + 1.2f64.powi(2),
                lateral_m: 6.75,
                ground_factor: power_to_pressure_squared(415.0, 1.0, g.ground),
                directivity,
            };
            let unrolled = envelopes_over_emission(&e, &kept.offsets_m, &path, grid);
            let sum = SumOverSources::new(&kept, &unrolled, &path);
            assert_eq!(sum.layouts.len(), 1);
            for times in grid.times_s().chunks(TIMES_PER_BLOCK) {
                let fast: Vec<u64> = sum.block(times).iter().map(|v| v.to_bits()).collect();
                let base: Vec<u64> = sum
                    .block_portable(times)
                    .iter()
                    .map(|v| v.to_bits())
                    .collect();
                assert_eq!(fast, base);
                assert!(sum.block(times).iter().all(|v| v.is_finite() && *v >= 0.0));
            }
        }
    }

    #[test]
    fn the_automatic_range_runs_from_far_to_far() {
        // A point source and a 40 m line: at both ends L_pAF is at least 20 dB below
        // L_AFmax, and the exposure is within 0.1 dB of the closed form (the 30 dB range
        // misses 0.09 dB of a point source); doubling the range changes SEL by < 0.1 dB.
        let v = 25.0;
        let g = geometry(Ground::Reflecting);
        let big_d = (g.distance_m.powi(2) + g.height_m.powi(2)).sqrt();
        let line: Vec<f64> = (-200..=200).map(|i| i as f64 * 0.1).collect();
        for offsets in [vec![3.0], line] {
            let w = 1e-3 / offsets.len() as f64;
            let e = [steady(offsets.len(), &[w])];
            let auto = TimeGrid::automatic(&offsets, &e, &[1000.0], v, &g, 2e-3).unwrap();
            let p = pass_by(&offsets, &e, &[1000.0], v, &g, auto).unwrap();
            let l = &p.levels[0];
            assert!(l.lpaf_db[0] < l.lafmax_db - 20.0);
            assert!(l.lpaf_db[auto.samples - 1] < l.lafmax_db - 20.0);
            let expected = level_w(1e-3) - 10.0 * (2.0 * big_d * v).log10() + air_term_db();
            assert!(
                (l.sel_db - expected).abs() < 0.1,
                "{} vs {expected}",
                l.sel_db
            );
            let end = auto.start_s + (auto.samples - 1) as f64 * auto.step_s;
            let doubled = grid(2.0 * auto.start_s, 2.0 * end, 2e-3);
            let p2 = pass_by(&offsets, &e, &[1000.0], v, &g, doubled).unwrap();
            assert!((p2.levels[0].sel_db - l.sel_db).abs() < 0.1);
        }
    }

    /// The p^2 of one source of power `w` (1 kHz) moving along x at `v`, at the microphone of
    /// `g`, from the textbook retarded time: c0 (t - t_e) = sqrt((V t_e)^2 + D^2) gives
    /// t_e = (c0^2 t - sqrt(V^2 c0^2 t^2 + (c0^2 - V^2) D^2)) / (c0^2 - V^2); then
    /// p^2 = g rho0 c0 W D(theta) / (4 pi r^2) / (1 + V x / (r c0)) at the emission point
    /// x = V t_e, r = c0 (t - t_e), D(theta) = 3 (d/r)^2 for the dipole along the axle.
    fn retarded_p2(w: f64, v: f64, g: &PassByGeometry, dipole: bool, t: f64) -> f64 {
        let c0 = g.medium.sound_speed_m_s;
        let d2 = g.distance_m.powi(2) + g.height_m.powi(2);
        let (c2, v2) = (c0 * c0, v * v);
        let te = (c2 * t - (v2 * c2 * t * t + (c2 - v2) * d2).sqrt()) / (c2 - v2);
        let (x, r) = (v * te, c0 * (t - te));
        let directivity = if dipole {
            3.0 * (g.distance_m / r).powi(2)
        } else {
            1.0
        };
        let rho_c = g.medium.density_kg_m3 * c0;
        2.0 * rho_c * w * directivity / (4.0 * PI * r * r) / (1.0 + v * x / (r * c0))
    }

    #[test]
    fn a_moving_wheel_dipole_and_omni_follow_the_retarded_closed_form() {
        // The wheel's centre 0.46 m above the rail head: the microphone 0.74 m above it,
        // 6.75 m across. Each sample against the retarded-time closed form (the pass-by
        // computes the delay by another, rationalised root); SEL against
        // integral p^2 dt = integral over emission time (the Doppler factor is dt_e/dt):
        // omni g rho0 c0 W / (4 D V) (the existing closed form), dipole
        // g rho0 c0 W 3 d^2 / (4 pi) integral dt / (V^2 t^2 + D^2)^2
        // = g rho0 c0 W 3 d^2 / (8 D^3 V); the pass from -T to T, T = 400 D / V, misses
        // 2/(pi 400) of the omni's exposure (-0.007 dB) and less of the dipole's.
        let g = PassByGeometry {
            height_m: 1.2 - 0.46,
            ..geometry(Ground::Reflecting)
        };
        let big_d = (g.distance_m.powi(2) + g.height_m.powi(2)).sqrt();
        let w = 1e-3;
        let rho_c = 1.21 * 343.0;
        for v in [40.0 / 3.6, 120.0 / 3.6] {
            let t_end = 400.0 * big_d / v;
            let e = [steady(1, &[w])];
            for (dipole, dir) in [
                (false, Directivity::Omni),
                (true, Directivity::LateralDipole),
            ] {
                let grid = grid(-t_end, t_end, 1e-3);
                let src = PassBySources {
                    offsets_m: &[0.0],
                    emissions: &e,
                    band_centres_hz: &[1000.0],
                    speed_m_s: v,
                };
                let (p2, _) = a_weighted_p2(&src, &g, dir, grid).unwrap();
                let mut worst: f64 = 0.0;
                for (t, p) in grid.times_s().iter().zip(&p2[0]) {
                    let exact = retarded_p2(w, v, &g, dipole, *t);
                    worst = worst.max((10.0 * (p / exact).log10()).abs());
                }
                assert!(worst < 1e-6, "v {v}, dipole {dipole}: {worst} dB");
                let l = PassByLevels::from_a_weighted_p2(p2[0].clone(), grid.step_s);
                let exposure = if dipole {
                    2.0 * rho_c * w * 3.0 * g.distance_m.powi(2) / (8.0 * big_d.powi(3) * v)
                } else {
                    2.0 * rho_c * w / (4.0 * big_d * v)
                };
                let expected = 10.0 * (exposure / 4e-10).log10();
                assert!(
                    (l.sel_db - expected).abs() < 0.01,
                    "v {v}, dipole {dipole}: SEL {} vs {expected}",
                    l.sel_db
                );
            }
        }
    }

    #[test]
    fn the_delay_and_doppler_terms_vanish_as_the_mach_number() {
        // Against the quasi-static dipole p^2 = g rho0 c0 W 3 d^2 / (4 pi (V^2 t^2 + D^2)^2)
        // (no delay, no Doppler factor) the largest difference over the event |t| < 2 D / V
        // is of first order in M = V / c0: ten times the speed, ten times the difference
        // (within 15 %), and at 120 km/h (M = 0.097) below 10 lg e (4 M) / (1 - M) dB.
        let g = PassByGeometry {
            height_m: 0.74,
            ..geometry(Ground::Reflecting)
        };
        let d2 = g.distance_m.powi(2) + g.height_m.powi(2);
        let big_d = d2.sqrt();
        let e = [steady(1, &[1e-3])];
        let worst_db = |v: f64| -> f64 {
            let t_end = 2.0 * big_d / v;
            let grid = grid(-t_end, t_end, t_end / 2000.0);
            let src = PassBySources {
                offsets_m: &[0.0],
                emissions: &e,
                band_centres_hz: &[1000.0],
                speed_m_s: v,
            };
            let (p2, _) = a_weighted_p2(&src, &g, Directivity::LateralDipole, grid).unwrap();
            grid.times_s()
                .iter()
                .zip(&p2[0])
                .map(|(t, p)| {
                    let qs = 2.0 * 1.21 * 343.0 * 1e-3 * 3.0 * g.distance_m.powi(2)
                        / (4.0 * PI * (v * v * t * t + d2).powi(2));
                    (10.0 * (p / qs).log10()).abs()
                })
                .fold(0.0, f64::max)
        };
        let (slow, fast) = (worst_db(1.0), worst_db(10.0));
        println!("quasi-static dipole: largest difference {slow:.5} dB at 1 m/s, {fast:.5} at 10");
        assert!((fast / slow / 10.0 - 1.0).abs() < 0.15, "{slow} {fast}");
        let m = 120.0 / 3.6 / 343.0;
        let at_120 = worst_db(120.0 / 3.6);
        println!("at 120 km/h: {at_120:.3} dB");
        assert!(at_120 < 10.0 * std::f64::consts::LOG10_E * 4.0 * m / (1.0 - m));
    }

    #[test]
    fn the_dipole_directivity_integrates_to_the_power() {
        // Mean of 3 cos^2(theta) over the sphere (d(cos theta) uniform): 1, by the midpoint
        // rule on 10^4 bands (error ~1e-8); on the axis 3 (4.8 dB), across it 0.
        let n = 10_000;
        let mean: f64 = (0..n)
            .map(|i| {
                let c = -1.0 + (i as f64 + 0.5) * 2.0 / n as f64;
                Directivity::LateralDipole.factor(c, 1.0)
            })
            .sum::<f64>()
            / n as f64;
        assert!((mean - 1.0).abs() < 1e-7, "{mean}");
        assert_eq!(Directivity::LateralDipole.factor(2.0, 2.0), 3.0);
        assert_eq!(Directivity::LateralDipole.factor(0.0, 2.0), 0.0);
        assert_eq!(Directivity::Omni.factor(0.3, 2.0), 1.0);
    }
}
