//! One-third-octave band levels by FFT band summation, against analytic values: a tone's mean
//! square, white noise's bandwidth law, Parseval, convergence in the zero padding.

use railimpact::scenario::SpectralWindow;
use railimpact::signal::NarrowbandSpectrum;
use railimpact::signal::ThirdOctaveBand;
use railimpact::signal::analysis::{BandSpectrum, MIN_BINS_PER_BAND};
use railimpact::signal::bands::{band_mean_squares, bands_between};
use railimpact::signal::levels::level_db;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::PI;

fn tone(amplitude: f64, f_hz: f64, fs: f64, duration_s: f64, phase: f64) -> Vec<f64> {
    let n = (duration_s * fs).round() as usize;
    (0..n)
        .map(|i| amplitude * (2.0 * PI * f_hz * i as f64 / fs + phase).sin())
        .collect()
}

/// Level in dB re 1 of each band of `bands` for `x`.
fn levels(x: &[f64], fs: f64, bands: &[ThirdOctaveBand], window: SpectralWindow) -> Vec<f64> {
    BandSpectrum::compute(x, fs, bands, window, 1.0)
        .unwrap()
        .levels_db()
}

#[test]
fn tone_at_band_centre_lands_in_its_band() {
    // A stationary tone of amplitude A has the mean square A^2/2. With a rectangular window
    // of T seconds a fraction ~ 2/(pi^2 D) of its energy leaks further than D bins (sinc^2
    // tails); T = 10 s puts >= 36 bins between the centre and the edges of every band from
    // 31.5 Hz up, so the leakage stays below 0.6 % (0.03 dB): 0.1 dB is the requirement.
    let fs = 20_000.0;
    let bands = bands_between(25.0, 5000.0).unwrap();
    let amplitude = 3.0;
    let expected = level_db(amplitude * amplitude / 2.0, 1.0);
    let mut worst_error: f64 = 0.0;
    let mut worst_rejection_rect = f64::INFINITY;
    let mut worst_rejection_hann = f64::INFINITY;
    for (i, band) in bands.iter().enumerate().skip(1).step_by(2) {
        let x = tone(amplitude, band.centre_hz(), fs, 10.0, 0.3);
        for window in [SpectralWindow::Rectangular, SpectralWindow::Hann] {
            let l = levels(&x, fs, &bands, window);
            let error = (l[i] - expected).abs();
            assert!(
                error < 0.1,
                "{} Hz {window:?}: {} dB vs {expected}",
                band.label(),
                l[i]
            );
            worst_error = worst_error.max(error);
            for j in [i - 1, i + 1].into_iter().filter(|&j| j < bands.len()) {
                let rejection = l[i] - l[j];
                match window {
                    SpectralWindow::Rectangular => {
                        worst_rejection_rect = worst_rejection_rect.min(rejection)
                    }
                    SpectralWindow::Hann => {
                        worst_rejection_hann = worst_rejection_hann.min(rejection)
                    }
                }
            }
        }
    }
    println!(
        "tone level error <= {worst_error:.4} dB; neighbours >= {worst_rejection_rect:.1} dB \
         (rectangular), >= {worst_rejection_hann:.1} dB (Hann) below"
    );
    // Leakage into the next band (from D1 to D2 bins away, D1 >= 36): (1/pi^2)(1/D1 - 1/D2)
    // < 0.3 % -> more than 25 dB down; the Hann window's sidelobes fall by 18 dB/octave.
    assert!(worst_rejection_rect > 25.0);
    assert!(worst_rejection_hann > 60.0);
}

#[test]
fn tone_over_one_wheel_revolution() {
    // The run's own resolution: one revolution at 60.5 km/h (2 pi 0.46 / 16.806 = 0.172 s)
    // sampled at 1e5 Hz. From 1 kHz up the band spans >= 19 bins on each side of the centre,
    // leakage ~ 2/(pi^2 19) = 1 % (0.05 dB).
    let fs = 1e5;
    let duration = 2.0 * PI * 0.46 / (60.5 / 3.6);
    let bands = bands_between(25.0, 5000.0).unwrap();
    for (i, band) in bands.iter().enumerate().filter(|(_, b)| b.index >= 0) {
        let x = tone(1.0, band.centre_hz(), fs, duration, 1.1);
        let l = levels(&x, fs, &bands, SpectralWindow::Rectangular);
        assert!(
            (l[i] - level_db(0.5, 1.0)).abs() < 0.1,
            "{} Hz: {} dB",
            band.label(),
            l[i]
        );
    }
}

#[test]
fn white_noise_rises_one_db_per_band() {
    // Unit-variance white noise spreads its mean square uniformly over [0, fs/2]: a band of
    // width B holds B/(fs/2), so levels rise by 10 log10(10^(1/10)) = 1 dB per band. A band
    // estimate sums ~K = B T independent periodogram values (chi^2 with 2 degrees of freedom
    // each), relative standard deviation 1/sqrt(K), i.e. 4.34/sqrt(K) dB. Tolerances are
    // 4.5 standard deviations (21 bands: false alarm ~1e-4; the seed is fixed anyway).
    let fs = 20_000.0;
    let duration = 20.0;
    let n = (fs * duration) as usize;
    let mut rng = StdRng::seed_from_u64(61260);
    let x: Vec<f64> = (0..n).map(|_| StandardNormal.sample(&mut rng)).collect();
    let bands = bands_between(50.0, 5000.0).unwrap();
    let l = levels(&x, fs, &bands, SpectralWindow::Rectangular);
    let sigma: Vec<f64> = bands
        .iter()
        .map(|b| 10.0 / 10f64.ln() / (b.bandwidth_hz() * duration).sqrt())
        .collect();
    let mut worst = 0.0f64;
    for ((band, level), s) in bands.iter().zip(&l).zip(&sigma) {
        let expected = level_db(band.bandwidth_hz() / (fs / 2.0), 1.0);
        let z = (level - expected) / s;
        assert!(
            z.abs() < 4.5,
            "{} Hz: {level} dB vs {expected} dB ({z:.1} sigma)",
            band.label()
        );
        worst = worst.max(z.abs());
    }
    // Least-squares slope over the band index and its standard deviation.
    let k = bands.len() as f64;
    let idx: Vec<f64> = (0..bands.len()).map(|i| i as f64).collect();
    let mean_i = idx.iter().sum::<f64>() / k;
    let mean_l = l.iter().sum::<f64>() / k;
    let sxx: f64 = idx.iter().map(|i| (i - mean_i).powi(2)).sum();
    let slope: f64 = idx
        .iter()
        .zip(&l)
        .map(|(i, li)| (i - mean_i) * (li - mean_l))
        .sum::<f64>()
        / sxx;
    let slope_sigma = idx
        .iter()
        .zip(&sigma)
        .map(|(i, s)| ((i - mean_i) * s).powi(2))
        .sum::<f64>()
        .sqrt()
        / sxx;
    println!(
        "white noise: slope {slope:.4} dB/band (expected 1, sigma {slope_sigma:.4}); worst band {worst:.2} sigma"
    );
    assert!((slope - 1.0).abs() < 4.5 * slope_sigma);
}

/// A transient like an impact response: decaying tones that start at rest within the window.
fn transient(fs: f64, duration_s: f64) -> Vec<f64> {
    let n = (duration_s * fs).round() as usize;
    (0..n)
        .map(|i| {
            let t = i as f64 / fs - 0.03;
            if t < 0.0 {
                return 0.0;
            }
            [(90.0, 0.02, 1.0), (620.0, 0.01, 0.5), (1900.0, 0.004, 0.8)]
                .iter()
                .map(|(f, tau, a)| a * (-t / tau).exp() * (2.0 * PI * f * t).sin())
                .sum()
        })
        .collect()
}

/// Gaussian tone bursts: all their energy lies between 60 Hz and 4 kHz.
fn bursts(fs: f64, duration_s: f64) -> Vec<f64> {
    let n = (duration_s * fs).round() as usize;
    (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            [
                (100.0, 0.02, 0.25, 1.0),
                (800.0, 0.005, 0.1, 2.0),
                (3000.0, 0.002, 0.4, 0.7),
            ]
            .iter()
            .map(|(f, s, t0, a)| {
                a * (-((t - t0) / s).powi(2) / 2.0).exp() * (2.0 * PI * f * t).sin()
            })
            .sum()
        })
        .collect()
}

#[test]
fn band_energies_sum_to_total_energy() {
    // Parseval: the band mean squares over 25 Hz..5 kHz add up to the time-domain mean square
    // of a signal whose content lies inside that range (Gaussian bursts: spectral width
    // 1/(2 pi s) = 8 Hz at 100 Hz ... 80 Hz at 3 kHz, so < 1e-12 of the energy is outside).
    let fs = 1e5;
    let x = bursts(fs, 0.5);
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let bands = bands_between(25.0, 5000.0).unwrap();
    for window in [SpectralWindow::Rectangular, SpectralWindow::Hann] {
        // Time-domain mean square of what is transformed: (x - mean) w, renormalised by
        // mean(w^2) (w = 1 for the rectangular window).
        let w = |i: usize| match window {
            SpectralWindow::Rectangular => 1.0,
            SpectralWindow::Hann => (PI * i as f64 / n as f64).sin().powi(2),
        };
        let mean_w2 = (0..n).map(|i| w(i) * w(i)).sum::<f64>() / n as f64;
        let time_ms = x
            .iter()
            .enumerate()
            .map(|(i, v)| ((v - mean) * w(i)).powi(2))
            .sum::<f64>()
            / (n as f64 * mean_w2);
        let s = BandSpectrum::compute(&x, fs, &bands, window, 1.0).unwrap();
        let sum: f64 = s.mean_square.iter().sum();
        let error_db = (level_db(sum, 1.0) - level_db(time_ms, 1.0)).abs();
        println!("Parseval ({window:?}): band sum vs time domain {error_db:.2e} dB");
        // Exact up to rounding and the < 1e-12 of the energy outside the band range.
        assert!(error_db < 1e-6);
    }
}

#[test]
fn band_levels_converge_with_zero_padding() {
    // The band integral of the window's spectrum must not depend on how finely the padded
    // FFT samples it: with MIN_BINS_PER_BAND bins in the lowest band vs 32 times more, every
    // band of an impact-like transient agrees within 0.01 dB.
    let fs = 1e5;
    let x = transient(fs, 0.172);
    let bands = bands_between(25.0, 5000.0).unwrap();
    let b0 = bands[0].bandwidth_hz();
    let at = |bins: f64| {
        let s =
            NarrowbandSpectrum::compute(&x, fs, SpectralWindow::Rectangular, b0 / bins).unwrap();
        band_mean_squares(&s, &bands).unwrap()
    };
    let reference = at(32.0 * MIN_BINS_PER_BAND);
    let default = at(MIN_BINS_PER_BAND);
    let unpadded = at(1e-9); // no padding beyond the next power of two
    let diff = |a: &[f64]| {
        a.iter()
            .zip(&reference)
            .map(|(x, r)| (level_db(*x, 1.0) - level_db(*r, 1.0)).abs())
            .fold(0.0f64, f64::max)
    };
    println!(
        "padding: default vs 32x finer {:.2e} dB, unpadded vs 32x finer {:.3} dB",
        diff(&default),
        diff(&unpadded)
    );
    assert!(diff(&default) < 0.01);
}
