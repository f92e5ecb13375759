//! Random wheel roughness: band-limited Gaussian, periodic over the circumference.
//!
//! Spectrum: the one-sided wavenumber spectrum is flat in one-third-octave bands between the
//! two wavelengths, i.e. the power spectral density falls as 1/k. The realisation is a sum of
//! the circumference's own harmonics k_n = 2 pi n / C with wavelengths C/n in
//! [min_wavelength, max_wavelength], each with independent Gaussian cosine and sine
//! coefficients of variance proportional to 1/n (equal mean-square per relative bandwidth),
//! summed by an inverse real FFT and scaled so that the realised rms is exactly the requested
//! one. The same seed gives the same surface (xoshiro256++ seeded through `seed_from_u64`).

use super::{GeometryError, require_positive};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use realfft::RealFftPlanner;
use realfft::num_complex::Complex;

/// A roughness spectrum: rms amplitude and wavelength band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoughnessSpectrum {
    /// Root-mean-square amplitude in m.
    pub rms_m: f64,
    /// Shortest wavelength in m.
    pub min_wavelength_m: f64,
    /// Longest wavelength in m.
    pub max_wavelength_m: f64,
}

/// A seeded random generator for roughness realisations.
pub fn seeded_rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

impl RoughnessSpectrum {
    /// One realisation on `n_samples` evenly spaced points over `circumference_m`
    /// (sample i at s = i C / n), rms exactly `rms_m`.
    pub fn realise(
        &self,
        circumference_m: f64,
        n_samples: usize,
        rng: &mut Xoshiro256PlusPlus,
    ) -> Result<Vec<f64>, GeometryError> {
        require_positive("roughness rms_m", self.rms_m)?;
        require_positive("roughness min_wavelength_m", self.min_wavelength_m)?;
        let n_lo = (circumference_m / self.max_wavelength_m).ceil().max(1.0) as usize;
        let n_hi = (circumference_m / self.min_wavelength_m).floor() as usize;
        if n_hi < n_lo {
            return Err(GeometryError::invalid(
                "roughness wavelength band",
                format!("[{}, {}] m", self.min_wavelength_m, self.max_wavelength_m),
                format!("a band containing a harmonic of the circumference {circumference_m} m"),
            ));
        }
        if 2 * n_hi >= n_samples {
            return Err(GeometryError::invalid(
                "roughness sampling",
                n_samples,
                format!("more than {} samples for the shortest wavelength", 2 * n_hi),
            ));
        }
        let mut planner = RealFftPlanner::<f64>::new();
        let inverse = planner.plan_fft_inverse(n_samples);
        let mut spectrum = inverse.make_input_vec();
        for (n, c) in spectrum.iter_mut().enumerate().take(n_hi + 1).skip(n_lo) {
            let sigma = (1.0 / n as f64).sqrt();
            let re: f64 = rng.sample(StandardNormal);
            let im: f64 = rng.sample(StandardNormal);
            *c = Complex::new(sigma * re, sigma * im);
        }
        let mut out = inverse.make_output_vec();
        inverse
            .process(&mut spectrum, &mut out)
            .map_err(|e| GeometryError::Numerical {
                procedure: "roughness inverse FFT".into(),
                cause: e.to_string(),
            })?;
        let rms = (out.iter().map(|v| v * v).sum::<f64>() / n_samples as f64).sqrt();
        if !(rms > 0.0 && rms.is_finite()) {
            return Err(GeometryError::Numerical {
                procedure: "roughness realisation".into(),
                cause: format!("realised rms {rms}"),
            });
        }
        let scale = self.rms_m / rms;
        out.iter_mut().for_each(|v| *v *= scale);
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn realisation_has_rms_band_and_mean_zero() {
        let spec = RoughnessSpectrum {
            rms_m: 3e-6,
            min_wavelength_m: 0.01,
            max_wavelength_m: 0.1,
        };
        let c = 2.89;
        let n = 4096;
        let x = spec.realise(c, n, &mut seeded_rng(7)).unwrap();
        let rms = (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        assert!((rms - 3e-6).abs() < 1e-15);
        // Mean zero (no n = 0 harmonic) to rounding.
        assert!(x.iter().sum::<f64>().abs() / (n as f64) < 1e-18);
        // All power inside the band: the forward FFT has nothing outside [C/0.1, C/0.01].
        let mut planner = RealFftPlanner::<f64>::new();
        let fwd = planner.plan_fft_forward(n);
        let mut input = x.clone();
        let mut spec_out = fwd.make_output_vec();
        fwd.process(&mut input, &mut spec_out).unwrap();
        let total: f64 = spec_out.iter().map(|c| c.norm_sqr()).sum();
        let outside: f64 = spec_out
            .iter()
            .enumerate()
            .filter(|(k, _)| *k < 29 || *k > 289)
            .map(|(_, c)| c.norm_sqr())
            .sum();
        assert!(outside < 1e-20 * total);
        // The same seed gives the same realisation.
        assert_eq!(x, spec.realise(c, n, &mut seeded_rng(7)).unwrap());
    }
}
