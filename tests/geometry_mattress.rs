//! 2D mattress (DPRS) contact filter (docs/physics.md, section 3.7): Hertz law reproduced, zero
//! output for a smooth wheel, long waves unchanged, short waves attenuated as the linearised
//! filter sin(ka)/(ka) predicts.

use railimpact::geometry::{MattressBed, RoughnessLine};
use std::f64::consts::PI;

/// docs/physics.md, section 4.1: the default geometry's Hertz constant and rolling semi-axis at 33 kN.
const C_H: f64 = 9.41e10;
const A: f64 = 4.95e-3;
const F0: f64 = 33e3;
const C: f64 = 2.0 * PI * 0.46;

fn bed() -> MattressBed {
    MattressBed::from_hertz(A, C_H, F0).unwrap()
}

fn line(values: impl Fn(f64) -> f64, spacing: f64) -> RoughnessLine {
    let n = (C / spacing).ceil() as usize;
    RoughnessLine::new(C, (0..n).map(|i| values(i as f64 * C / n as f64)).collect())
}

#[test]
fn smooth_wheel_reproduces_hertz_law_and_contact_length() {
    let bed = bed();
    let smooth = line(|_| 0.0, 0.25e-3);
    let delta0 = (F0 / C_H).powf(2.0 / 3.0);
    // The integral is exact for the piecewise-linear line, so on a smooth line the force is
    // C_H delta^1.5 to rounding at any approach, and the compressed length (dF/d delta / k)
    // is the Hertz contact length 2a at F0.
    for factor in [0.1, 0.5, 1.0, 2.0, 4.0] {
        let delta = factor * delta0;
        let (f, df) = bed.force_n(&smooth, 100, delta, 0.0);
        let hertz = C_H * delta.powf(1.5);
        assert!(
            (f - hertz).abs() < 1e-9 * hertz,
            "F({delta}) = {f} vs {hertz}"
        );
        let length = df / bed.bedding_n_per_m2;
        let expected = 2.0 * (2.0 * bed.reduced_radius_m * delta).sqrt();
        assert!((length - expected).abs() < 1e-12);
    }
    let (_, df) = bed.force_n(&smooth, 7, delta0, 0.0);
    assert!((df / bed.bedding_n_per_m2 - 2.0 * A).abs() < 1e-12);
    // Zero equivalent roughness everywhere (Newton tolerance 1e-11 F0 -> < 1e-15 m).
    let eq = bed.filter(&smooth).unwrap();
    assert!(eq.values_m().iter().all(|v| v.abs() < 1e-14));
}

/// Amplitude ratio of the filtered line to the input cosine of harmonic n (projection on
/// the cosine over the whole circumference).
fn transfer(amplitude: f64, n: usize) -> f64 {
    let k = 2.0 * PI * n as f64 / C;
    let input = line(|s| amplitude * (k * s).cos(), 0.25e-3);
    let out = bed().filter(&input).unwrap();
    let proj = |l: &RoughnessLine| {
        l.values_m()
            .iter()
            .enumerate()
            .map(|(i, v)| v * (k * l.position_m(i)).cos())
            .sum::<f64>()
    };
    proj(&out) / proj(&input)
}

#[test]
fn long_wavelengths_pass_unchanged() {
    // Harmonic 10: wavelength 0.289 m, k a = 0.108: sin(ka)/(ka) = 0.998; 10 um amplitude.
    // Tolerance 0.5 %: (ka)^2/6 = 0.19 % attenuation plus non-linear terms O(A/delta0)^2.
    let ratio = transfer(10e-6, 10);
    eprintln!("long wave: ratio {ratio:.5}");
    assert!((ratio - 1.0).abs() < 5e-3, "ratio {ratio}");
}

#[test]
fn short_wavelengths_follow_the_linearised_filter() {
    // Small amplitude (delta0/1000 = 0.05 um): the filter is linear, r_eq = mean of r over
    // the contact length 2a, i.e. sin(ka)/(ka). Tolerance 0.01 (absolute, in the ratio):
    // non-linear terms O(A/delta0) = 1e-3 and the linear interpolation of the cosine between
    // samples, (k ds)^2 / 12 < 0.2 % up to ka = 4.5.
    let delta0 = (F0 / C_H).powf(2.0 / 3.0);
    let mut attenuated = 0;
    for n in [30, 60, 100, 150, 200, 250, 300, 400] {
        let ka = 2.0 * PI * n as f64 / C * A;
        let expected = ka.sin() / ka;
        let ratio = transfer(delta0 / 1000.0, n);
        eprintln!(
            "ka = {ka:.3}: ratio - sin(ka)/ka = {:+.2e}",
            ratio - expected
        );
        assert!(
            (ratio - expected).abs() < 0.01,
            "n = {n}, ka = {ka:.3}: ratio {ratio:.4} vs sin(ka)/ka = {expected:.4}"
        );
        if ratio.abs() < 0.5 {
            attenuated += 1;
        }
    }
    // Wavelengths comparable to the contact length (ka > 1.9) are attenuated below 1/2.
    assert!(attenuated >= 4);
}
