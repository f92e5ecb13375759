//! Combined wheel/rail roughness given as a one-third-octave wavelength spectrum, and its
//! realisation as a profile along the rail.
//!
//! A spectrum is a list of band levels L_b in dB re 1 um at the bands' centre wavelengths
//! lambda_b, i.e. the mean square of the roughness in band b is r_b^2 = (1 um)^2 10^(L_b/10);
//! band b holds the wavenumbers 1/lambda within 10^((m_b +- 1/2)/10) per metre around its exact
//! centre 10^(m_b/10) (one-third octaves, base 10, as the frequency bands of IEC 61260 with
//! f = V/lambda; nominal wavelengths are matched to the nearest exact centre within 3 %, a
//! file's wavelength further from every centre is refused). Built in: the ISO 3095:2013 limit
//! spectrum as tabulated from 2000 mm to 0.8 mm by CNOSSOS-EU (Commission Directive (EU)
//! 2015/996, Appendix G, Table G-1, rail roughness class "E: EN ISO 3095:2013 (well maintained
//! and very smooth)", reprinted by Delegated Directive (EU) 2021/1226, Annex point (20)(a)),
//! which is the ISO 3095 limit curve within its range and constant (17.1 dB) beyond 400 mm.
//!
//! A spectrum file is a CSV (read by [`crate::table`]: `#` comments, an optional byte-order
//! mark) with the header `wavelength_m,level_db` and one band per line, long to short
//! wavelengths, at most one line per band.
//!
//! Realisation over a length L in steps dx: every harmonic n of the length (wavenumber n/L)
//! inside band b gets the amplitude sqrt(2 r_b^2 / N_b) (N_b harmonics in the band) and a
//! random phase, summed by an inverse real FFT. The profile's band mean squares over the
//! length are then exactly r_b^2 (no leakage: every component is periodic over L). Bands
//! with no harmonic in them (wavelength beyond the length) or above the Nyquist wavenumber of
//! dx are left out and reported.

use super::roughness::seeded_rng;
use super::{GeometryError, require_positive};
use rand::RngExt;
use realfft::RealFftPlanner;
use realfft::num_complex::Complex;
use std::f64::consts::PI;

/// Centre wavelengths of the CNOSSOS-EU roughness tables, mm (Table G-1 as amended in 2021).
const CNOSSOS_WAVELENGTHS_MM: [f64; 35] = [
    2000.0, 1600.0, 1250.0, 1000.0, 800.0, 630.0, 500.0, 400.0, 315.0, 250.0, 200.0, 160.0, 125.0,
    100.0, 80.0, 63.0, 50.0, 40.0, 31.5, 25.0, 20.0, 16.0, 12.5, 10.0, 8.0, 6.3, 5.0, 4.0, 3.15,
    2.5, 2.0, 1.6, 1.25, 1.0, 0.8,
];

/// Rail roughness class E of CNOSSOS-EU Table G-1 (EN ISO 3095:2013), dB re 1 um, at
/// [`CNOSSOS_WAVELENGTHS_MM`].
const ISO3095_LIMIT_DB: [f64; 35] = [
    17.1, 17.1, 17.1, 17.1, 17.1, 17.1, 17.1, 17.1, 15.0, 13.0, 11.0, 9.0, 7.0, 4.9, 2.9, 0.9,
    -1.1, -3.2, -5.0, -5.6, -6.2, -6.8, -7.4, -8.0, -8.6, -9.2, -9.8, -10.4, -11.0, -11.6, -12.2,
    -12.8, -13.4, -14.0, -14.0,
];

/// Reference roughness of the levels, m.
pub const ROUGHNESS_REFERENCE_M: f64 = 1e-6;

/// A one-third-octave roughness spectrum: band levels in dB re 1 um at centre wavelengths.
#[derive(Debug, Clone, PartialEq)]
pub struct BandRoughness {
    /// Centre wavelengths, m, from long to short.
    pub wavelength_m: Vec<f64>,
    /// Band levels, dB re 1 um.
    pub level_db: Vec<f64>,
}

/// A realised roughness profile and the bands it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct RoughnessProfile {
    /// Sample spacing, m (sample i at x = i dx).
    pub step_m: f64,
    /// Roughness, m (positive = material standing out).
    pub roughness_m: Vec<f64>,
    /// The centre wavelengths realised, m.
    pub realised_wavelength_m: Vec<f64>,
    /// The centre wavelengths left out (no harmonic of the length, or beyond Nyquist), m.
    pub omitted_wavelength_m: Vec<f64>,
}

/// Index m of the one-third-octave wavenumber band of nominal centre wavelength `lambda_m`:
/// exact centre 10^(m/10) per metre (base 10, as the frequency bands of IEC 61260).
fn band_index(lambda_m: f64) -> i32 {
    (10.0 * (1.0 / lambda_m).log10()).round() as i32
}

/// Largest relative distance of a file's wavelength from its band's exact centre (the
/// nominal centres of the base-10 series lie within 1 % of the exact ones, e.g. 0.8 mm for
/// 10^(-3.1) m = 0.794 mm).
const CENTRE_TOLERANCE: f64 = 0.03;

/// The exact centre wavelength 10^(-m/10) m of the band of `lambda_m` ([`band_index`]).
fn band_centre_m(lambda_m: f64) -> f64 {
    10f64.powf(-(band_index(lambda_m) as f64) / 10.0)
}

/// The wavenumber band (1/m) of nominal centre wavelength `lambda_m`: 10^((m +- 1/2)/10)
/// around the exact centre, so that adjacent bands tile the wavenumber axis.
fn band_edges_per_m(lambda_m: f64) -> (f64, f64) {
    let m = band_index(lambda_m) as f64;
    (10f64.powf((m - 0.5) / 10.0), 10f64.powf((m + 0.5) / 10.0))
}

impl BandRoughness {
    /// The ISO 3095:2013 limit spectrum (see the module documentation for the source).
    pub fn iso3095() -> Self {
        Self {
            wavelength_m: CNOSSOS_WAVELENGTHS_MM.iter().map(|mm| mm * 1e-3).collect(),
            level_db: ISO3095_LIMIT_DB.to_vec(),
        }
    }

    /// A spectrum from `wavelength_m` and `level_db` (same length, wavelengths finite, > 0
    /// and strictly decreasing, levels finite); `what` names the input in errors.
    pub fn new(
        wavelength_m: Vec<f64>,
        level_db: Vec<f64>,
        what: &str,
    ) -> Result<Self, GeometryError> {
        if wavelength_m.is_empty() || wavelength_m.len() != level_db.len() {
            return Err(GeometryError::invalid(
                what,
                format!(
                    "{} wavelengths, {} levels",
                    wavelength_m.len(),
                    level_db.len()
                ),
                "one level per wavelength, at least one band",
            ));
        }
        for (i, (&l, &d)) in wavelength_m.iter().zip(&level_db).enumerate() {
            require_positive(&format!("{what}: wavelength_m of band {}", i + 1), l)?;
            if !d.is_finite() {
                return Err(GeometryError::invalid(
                    &format!("{what}: level_db of band {}", i + 1),
                    d,
                    "a finite level in dB re 1 um",
                ));
            }
            if i > 0 && l >= wavelength_m[i - 1] {
                return Err(GeometryError::invalid(
                    &format!("{what}: wavelength_m of band {}", i + 1),
                    l,
                    format!(
                        "below the previous band's {} m (long to short)",
                        wavelength_m[i - 1]
                    ),
                ));
            }
        }
        Ok(Self {
            wavelength_m,
            level_db,
        })
    }

    /// Realise the spectrum over `length_m` in steps of `step_m` with the random phases of
    /// `seed` (the same seed, the same profile).
    pub fn realise(
        &self,
        length_m: f64,
        step_m: f64,
        seed: u64,
    ) -> Result<RoughnessProfile, GeometryError> {
        require_positive("roughness profile length (m)", length_m)?;
        require_positive("roughness profile step (m)", step_m)?;
        let n = (length_m / step_m).round() as usize;
        if n < 4 {
            return Err(GeometryError::invalid(
                "roughness profile samples",
                n,
                "at least 4 (length / step)",
            ));
        }
        let length = n as f64 * step_m;
        let mut rng = seeded_rng(seed);
        let mut planner = RealFftPlanner::<f64>::new();
        let inverse = planner.plan_fft_inverse(n);
        let mut spectrum = inverse.make_input_vec();
        let (mut realised, mut omitted) = (Vec::new(), Vec::new());
        let nyquist = (n - 1) / 2;
        for (&lambda, &level) in self.wavelength_m.iter().zip(&self.level_db) {
            let (lo, hi) = band_edges_per_m(lambda);
            // Harmonics j with j/L in [lo, hi): each band owns its lower edge.
            let first = (lo * length).ceil() as usize;
            let last_excl = (hi * length).ceil() as usize;
            let harmonics: Vec<usize> = (first.max(1)..last_excl.min(nyquist + 1)).collect();
            if harmonics.is_empty() || last_excl > nyquist + 1 {
                omitted.push(lambda);
                continue;
            }
            let ms = (ROUGHNESS_REFERENCE_M * ROUGHNESS_REFERENCE_M) * 10f64.powf(level / 10.0);
            let amplitude = (2.0 * ms / harmonics.len() as f64).sqrt();
            for j in harmonics {
                let phase = 2.0 * PI * rng.random::<f64>();
                spectrum[j] = Complex::from_polar(amplitude / 2.0, phase);
            }
            realised.push(lambda);
        }
        let mut out = inverse.make_output_vec();
        inverse
            .process(&mut spectrum, &mut out)
            .map_err(|e| GeometryError::Numerical {
                procedure: "roughness profile inverse FFT".into(),
                cause: e.to_string(),
            })?;
        Ok(RoughnessProfile {
            step_m,
            roughness_m: out,
            realised_wavelength_m: realised,
            omitted_wavelength_m: omitted,
        })
    }
}

/// A realised roughness fixed on the rail: r(x) in m at positions x along the track (positive
/// = material standing out, i.e. it closes the wheel/rail gap), linear between the samples of
/// a [`RoughnessProfile`] that starts at `start_x_m` and repeats with its length (every
/// component is periodic over it, so the profile wraps smoothly).
#[derive(Debug, Clone, PartialEq)]
pub struct RailRoughness {
    /// Position in m of the profile's first sample.
    pub start_x_m: f64,
    /// The realised profile.
    pub profile: RoughnessProfile,
}

impl RailRoughness {
    /// Realise `spectrum` with `seed` on [`x_from_m`, `x_to_m`] in steps of about `step_m`
    /// ([`BandRoughness::realise`]).
    pub fn new(
        spectrum: &BandRoughness,
        x_from_m: f64,
        x_to_m: f64,
        step_m: f64,
        seed: u64,
    ) -> Result<Self, GeometryError> {
        Ok(Self {
            start_x_m: x_from_m,
            profile: spectrum.realise(x_to_m - x_from_m, step_m, seed)?,
        })
    }

    /// r(x) in m, linear between samples.
    pub fn value_at(&self, x_m: f64) -> f64 {
        let r = &self.profile.roughness_m;
        let n = r.len();
        let u = ((x_m - self.start_x_m) / self.profile.step_m).rem_euclid(n as f64);
        let i = (u.floor() as usize).min(n - 1);
        let t = u - i as f64;
        let (a, b) = (r[i], r[(i + 1) % n]);
        a + t * (b - a)
    }
}

/// Transfer function of the patch average for a roughness of wavenumber k (rad/m) uniform
/// across the contact: H(ka) = 2 J1(ka) / (ka), a the contact's semi-axis along the rail
/// (H = 1 at k = 0). The mean of r(x + xi) over an ellipse of semi-axes a (along x) and b
/// weights xi by the chord 2 b sqrt(1 - xi^2/a^2); the transform of that semicircle weight,
/// normalised, is 2 J1(ka)/(ka) (docs/roughness.md, "Contact filter of the Hertz model").
pub fn patch_average_transfer(ka: f64) -> f64 {
    if ka.abs() < 1e-8 {
        1.0
    } else {
        2.0 * libm::j1(ka) / ka
    }
}

/// Band mean of |H(ka)|^2 ([`patch_average_transfer`]) over the wavenumbers k in
/// [`k_low`, `k_high`] rad/m, uniformly weighted (a realised profile has equal harmonics
/// within a roughness band), in dB: how much less roughness the Hertz law reads in a band
/// than the profile holds. Midpoint rule on 2000 points (H is smooth on the scale of a band).
pub fn patch_average_band_db(k_low: f64, k_high: f64, semi_axis_m: f64) -> f64 {
    let n = 2000;
    let mean = (0..n)
        .map(|i| {
            let k = k_low + (i as f64 + 0.5) * (k_high - k_low) / n as f64;
            patch_average_transfer(k * semi_axis_m).powi(2)
        })
        .sum::<f64>()
        / n as f64;
    10.0 * mean.log10()
}

impl RailRoughness {
    /// The roughness averaged over a contact patch of semi-axis `semi_axis_m` along the rail
    /// centred at each x ([`patch_average_transfer`]): the Hertz model's point contact sees
    /// the rail through this filter, as the real patch does (geometrically; the elastic
    /// patch of the non-Hertz model filters by itself). Exact on the periodic profile: every
    /// harmonic j of the profile's length L is scaled by H(2 pi j a / L).
    pub fn patch_averaged(&self, semi_axis_m: f64) -> Result<Self, GeometryError> {
        require_positive("contact semi-axis (m)", semi_axis_m)?;
        let r = &self.profile.roughness_m;
        let n = r.len();
        let length = n as f64 * self.profile.step_m;
        let mut planner = RealFftPlanner::<f64>::new();
        let forward = planner.plan_fft_forward(n);
        let inverse = planner.plan_fft_inverse(n);
        let fft_error = |e: realfft::FftError| GeometryError::Numerical {
            procedure: "contact-patch average of the rail roughness (FFT)".into(),
            cause: e.to_string(),
        };
        let mut input = r.clone();
        let mut spectrum = forward.make_output_vec();
        forward
            .process(&mut input, &mut spectrum)
            .map_err(fft_error)?;
        for (j, c) in spectrum.iter_mut().enumerate() {
            let k = 2.0 * PI * j as f64 / length;
            *c *= patch_average_transfer(k * semi_axis_m) / n as f64;
        }
        let mut out = inverse.make_output_vec();
        inverse
            .process(&mut spectrum, &mut out)
            .map_err(fft_error)?;
        Ok(Self {
            start_x_m: self.start_x_m,
            profile: RoughnessProfile {
                roughness_m: out,
                ..self.profile.clone()
            },
        })
    }
}

impl BandRoughness {
    /// Parse a spectrum file (format in the module documentation); `origin` names it in
    /// errors, which give the line and column.
    pub fn parse_csv(text: impl AsRef<[u8]>, origin: &str) -> Result<Self, GeometryError> {
        let mut header = false;
        let (mut wavelength_m, mut level_db) = (Vec::<f64>::new(), Vec::<f64>::new());
        let mut lines = Vec::<u64>::new();
        crate::table::for_each_row(text.as_ref(), |line, cells| {
            let at = |column: usize, message: String| crate::table::TableError {
                line,
                column,
                message,
            };
            if !header {
                header = true;
                if cells != ["wavelength_m", "level_db"] {
                    return Err(at(
                        0,
                        format!(
                            "header `{}`: expected `wavelength_m,level_db`",
                            cells.join(",")
                        ),
                    ));
                }
                return Ok(());
            }
            if cells.len() != 2 {
                return Err(at(
                    0,
                    format!("{} fields, expected 2 (wavelength_m,level_db)", cells.len()),
                ));
            }
            let lambda = crate::table::finite_number(cells[0]).map_err(|m| at(1, m))?;
            let level = crate::table::finite_number(cells[1]).map_err(|m| at(2, m))?;
            if !(lambda > 0.0 && lambda <= 100.0) {
                return Err(at(
                    1,
                    format!("wavelength {lambda} m: expected a value in (0, 100] m"),
                ));
            }
            if !(-100.0..=100.0).contains(&level) {
                return Err(at(
                    2,
                    format!("level {level} dB re 1 um: expected a value in [-100, 100]"),
                ));
            }
            let centre_m = band_centre_m(lambda);
            if (lambda / centre_m - 1.0).abs() > CENTRE_TOLERANCE {
                return Err(at(
                    1,
                    format!(
                        "wavelength {lambda} m is {:.1} % from the nearest one-third-octave band \
                         centre {centre_m:.4e} m: expected a band centre within {} %",
                        100.0 * (lambda / centre_m - 1.0).abs(),
                        100.0 * CENTRE_TOLERANCE
                    ),
                ));
            }
            if let Some(&prev) = wavelength_m.last() {
                if band_index(lambda) == band_index(prev) {
                    return Err(at(
                        1,
                        format!(
                            "wavelength {lambda} m is in the one-third-octave band of {prev} m \
                             (line {}): one line per band",
                            lines.last().copied().unwrap_or(0)
                        ),
                    ));
                }
                if lambda > prev {
                    return Err(at(
                        1,
                        format!(
                            "wavelength {lambda} m after {prev} m: expected long to short \
                             wavelengths"
                        ),
                    ));
                }
            }
            wavelength_m.push(lambda);
            level_db.push(level);
            lines.push(line);
            Ok(())
        })
        .map_err(|e| GeometryError::format(origin, e.line as usize, e.column, e.message))?;
        if wavelength_m.is_empty() {
            return Err(GeometryError::format(
                origin,
                0,
                0,
                "no band: expected the header `wavelength_m,level_db` and at least one line"
                    .to_string(),
            ));
        }
        Self::new(wavelength_m, level_db, origin)
    }
}

/// The band levels (dB re 1 um) of `profile` (spacing `step_m`, analysed over its whole
/// length as one period) in the bands of centre wavelengths `wavelength_m`: the mean square of
/// the harmonics j/L in each band's wavenumber range [lo, hi), 2 |X_j|^2 / N^2 each.
pub fn band_levels_db(profile: &[f64], step_m: f64, wavelength_m: &[f64]) -> Vec<f64> {
    let n = profile.len();
    let length = n as f64 * step_m;
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(n);
    let mut input = profile.to_vec();
    let mut spec = fwd.make_output_vec();
    if fwd.process(&mut input, &mut spec).is_err() {
        return vec![f64::NAN; wavelength_m.len()];
    }
    let nyquist = (n - 1) / 2;
    wavelength_m
        .iter()
        .map(|&lambda| {
            let (lo, hi) = band_edges_per_m(lambda);
            let first = ((lo * length).ceil() as usize).max(1);
            let last_excl = ((hi * length).ceil() as usize).min(nyquist + 1);
            let ms: f64 = (first..last_excl)
                .map(|j| 2.0 * spec[j].norm_sqr() / (n as f64 * n as f64))
                .sum();
            10.0 * (ms / (ROUGHNESS_REFERENCE_M * ROUGHNESS_REFERENCE_M)).log10()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mean of f over the patch [-a, a] with the semicircle (chord) weight, by quadrature in
    /// u = sin(theta), which removes the square-root end points: independent of the FFT.
    fn chord_weighted_mean(a: f64, f: impl Fn(f64) -> f64) -> f64 {
        let n = 4000;
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..n {
            let th = -PI / 2.0 + (i as f64 + 0.5) * PI / n as f64;
            let w = th.cos().powi(2);
            num += w * f(a * th.sin());
            den += w;
        }
        num / den
    }

    #[test]
    fn the_patch_average_transfer_is_the_chord_weighted_mean_of_a_cosine() {
        for ka in [1e-3, 0.5, 2.0, 3.8317, 6.0, 12.0] {
            let q = chord_weighted_mean(1.0, |u| (ka * u).cos());
            assert!(
                (patch_average_transfer(ka) - q).abs() < 1e-6,
                "ka = {ka}: {} vs {q}",
                patch_average_transfer(ka)
            );
        }
        assert_eq!(patch_average_transfer(0.0), 1.0);
        // First zero of J1: a wavelength 1.64 a passes nothing.
        assert!(patch_average_transfer(3.831_705_97).abs() < 1e-8);
    }

    #[test]
    fn the_patch_averaged_profile_is_the_mean_over_the_patch() {
        // ISO 3095 down to 5 mm on 0.1 mm samples, a = 5 mm: the filtered profile at a point
        // equals the chord-weighted mean of the (linearly interpolated) profile around it
        // within 1 % of the rms (the interpolation error of the shortest, 5 mm, waves).
        let iso = BandRoughness::iso3095();
        let keep = iso.wavelength_m.iter().take_while(|&&l| l >= 5e-3).count();
        let s = BandRoughness::new(
            iso.wavelength_m[..keep].to_vec(),
            iso.level_db[..keep].to_vec(),
            "test",
        )
        .unwrap();
        let rail = RailRoughness::new(&s, -1.0, 1.0, 1e-4, 7).unwrap();
        let a = 5e-3;
        let filtered = rail.patch_averaged(a).unwrap();
        let r = &rail.profile.roughness_m;
        let rms = (r.iter().map(|v| v * v).sum::<f64>() / r.len() as f64).sqrt();
        for x in [-0.7, -0.2, 0.0, 0.33, 0.9] {
            let direct = chord_weighted_mean(a, |u| rail.value_at(x + u));
            let got = filtered.value_at(x);
            assert!(
                (got - direct).abs() < 0.01 * rms,
                "x = {x}: {got} vs {direct} (rms {rms})"
            );
        }
        assert!(rail.patch_averaged(0.0).is_err());
    }

    #[test]
    fn the_iso3095_table_is_one_third_octaves_falling_to_short_wavelengths() {
        let s = BandRoughness::iso3095();
        assert_eq!(s.wavelength_m.len(), 35);
        // Centre wavelengths step by 10^(-1/10) within the 2 % of the nominal series.
        for w in s.wavelength_m.windows(2) {
            assert!(
                (w[1] / w[0] / 10f64.powf(-0.1) - 1.0).abs() < 0.025,
                "{w:?}"
            );
        }
        // The limit at 10 mm and 100 mm (CNOSSOS-EU Table G-1, class E).
        let at = |mm: f64| {
            s.wavelength_m
                .iter()
                .position(|l| (l * 1e3 - mm).abs() < 1e-9)
        };
        assert_eq!(s.level_db[at(10.0).unwrap()], -8.0);
        assert_eq!(s.level_db[at(100.0).unwrap()], 4.9);
        assert!(BandRoughness::new(s.wavelength_m.clone(), s.level_db.clone(), "x").is_ok());
    }

    #[test]
    fn a_sine_reads_its_mean_square_in_its_band() {
        // A 3 um amplitude sine at 50 mm: 20 lg(3/sqrt 2) = 6.53 dB re 1 um in the 50 mm band,
        // nothing in its neighbours.
        let (dx, n) = (1e-3, 4000);
        let x: Vec<f64> = (0..n)
            .map(|i| 3e-6 * (2.0 * PI * i as f64 * dx / 0.05).sin())
            .collect();
        let l = band_levels_db(&x, dx, &[0.063, 0.05, 0.04]);
        assert!(
            (l[1] - 20.0 * (3.0 / 2f64.sqrt()).log10()).abs() < 1e-9,
            "{l:?}"
        );
        assert!(l[0] < -200.0 && l[2] < -200.0, "{l:?}");
    }

    #[test]
    fn the_realised_profile_holds_the_spectrum_and_its_total_mean_square() {
        let s = BandRoughness::iso3095();
        let p = s.realise(20.0, 2e-4, 3).unwrap();
        // Bands beyond the 20 m length's harmonics (none) or the 0.4 mm Nyquist wavelength.
        assert!(
            p.omitted_wavelength_m.iter().all(|&l| l < 0.5e-3),
            "{:?}",
            p.omitted_wavelength_m
        );
        let levels = band_levels_db(&p.roughness_m, p.step_m, &p.realised_wavelength_m);
        for (l, lambda) in levels.iter().zip(&p.realised_wavelength_m) {
            let i = s.wavelength_m.iter().position(|w| w == lambda).unwrap();
            assert!(
                (l - s.level_db[i]).abs() < 1e-9,
                "{lambda} m: {l} vs {}",
                s.level_db[i]
            );
        }
        // Parseval over the samples: the total mean square is the sum of the band mean squares.
        let ms = p.roughness_m.iter().map(|v| v * v).sum::<f64>() / p.roughness_m.len() as f64;
        let bands: f64 = p
            .realised_wavelength_m
            .iter()
            .map(|l| {
                let i = s.wavelength_m.iter().position(|w| w == l).unwrap();
                1e-12 * 10f64.powf(s.level_db[i] / 10.0)
            })
            .sum();
        assert!((ms / bands - 1.0).abs() < 1e-9, "{ms} vs {bands}");
        assert_eq!(p, s.realise(20.0, 2e-4, 3).unwrap());
        assert_ne!(p.roughness_m, s.realise(20.0, 2e-4, 4).unwrap().roughness_m);
    }

    #[test]
    fn the_rail_profile_interpolates_and_wraps() {
        let p = RailRoughness {
            start_x_m: -1.0,
            profile: RoughnessProfile {
                step_m: 0.5,
                roughness_m: vec![0.0, 2.0, 4.0, 2.0],
                realised_wavelength_m: vec![],
                omitted_wavelength_m: vec![],
            },
        };
        assert_eq!(p.value_at(-1.0), 0.0);
        assert_eq!(p.value_at(-0.75), 1.0);
        assert_eq!(p.value_at(0.25), 3.0);
        // Past the last sample the profile closes onto the first, and repeats with 2 m.
        assert_eq!(p.value_at(0.75), 1.0);
        assert_eq!(p.value_at(1.25), 1.0);
        assert_eq!(p.value_at(-2.75), 1.0);
    }

    #[test]
    fn a_spectrum_file_is_read_and_its_defects_located() {
        let ok = "# combined roughness\nwavelength_m,level_db\n0.1,5\n0.08, 3.5\n0.063,2\n";
        let s = BandRoughness::parse_csv(ok, "r.csv").unwrap();
        assert_eq!(s.wavelength_m, vec![0.1, 0.08, 0.063]);
        assert_eq!(s.level_db, vec![5.0, 3.5, 2.0]);
        let cases = [
            (
                "lambda,level\n0.1,5\n",
                "r.csv: line 1",
                "wavelength_m,level_db",
            ),
            (
                "wavelength_m,level_db\n0.1,x\n",
                "line 2, column 2",
                "not a number",
            ),
            (
                "wavelength_m,level_db\n0.1,5\n0.2,4\n",
                "line 3, column 1",
                "long to short",
            ),
            (
                "wavelength_m,level_db\n0.1,5\n0.099,4\n",
                "line 3, column 1",
                "one line per band",
            ),
            (
                "wavelength_m,level_db\n-0.1,5\n",
                "line 2, column 1",
                "(0, 100]",
            ),
            ("wavelength_m,level_db\n0.1,5,6\n", "line 2", "expected 2"),
            // 0.09 m: 10 % below the nearest centre 0.1 m (13 % above 10^(-1.1) = 0.0794 m).
            (
                "wavelength_m,level_db\n0.1,5\n0.09,4\n",
                "line 3, column 1",
                "10.0 % from the nearest one-third-octave band centre 1.0000e-1 m",
            ),
            ("wavelength_m,level_db\n", "r.csv", "no band"),
        ];
        for (text, place, what) in cases {
            let e = BandRoughness::parse_csv(text, "r.csv")
                .unwrap_err()
                .to_string();
            assert!(e.contains(place) && e.contains(what), "{text:?}: {e}");
        }
    }

    #[test]
    fn bad_spectra_name_the_band() {
        let e = BandRoughness::new(vec![0.1, 0.2], vec![0.0, 0.0], "roughness.csv").unwrap_err();
        assert!(e.to_string().contains("band 2"), "{e}");
        let e = BandRoughness::new(vec![0.1], vec![f64::NAN], "r").unwrap_err();
        assert!(e.to_string().contains("level_db"), "{e}");
    }
}
