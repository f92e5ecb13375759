//! Frequency weighting A of IEC 61672-1:2013 (Annex E, analytic form):
//!
//! ```text
//! A(f) = 20 log10[ f4^2 f^4 / ((f^2 + f1^2) sqrt(f^2 + f2^2) sqrt(f^2 + f3^2) (f^2 + f4^2)) ] - A1000
//! ```
//!
//! with the pole frequencies f1 = 20.598997 Hz, f2 = 107.65265 Hz, f3 = 737.86223 Hz,
//! f4 = 12194.217 Hz, and A1000 the value of the bracket at 1 kHz (the standard rounds it to
//! -2.000 dB), so that A(1 kHz) = 0 dB.

const F1_HZ: f64 = 20.598997;
const F2_HZ: f64 = 107.65265;
const F3_HZ: f64 = 737.86223;
const F4_HZ: f64 = 12194.217;

/// The un-normalised weighting in dB.
fn a_unnormalised_db(frequency_hz: f64) -> f64 {
    let f2 = frequency_hz * frequency_hz;
    let num = F4_HZ * F4_HZ * f2 * f2;
    let den = (f2 + F1_HZ * F1_HZ)
        * (f2 + F2_HZ * F2_HZ).sqrt()
        * (f2 + F3_HZ * F3_HZ).sqrt()
        * (f2 + F4_HZ * F4_HZ);
    20.0 * (num / den).log10()
}

/// A-weighting in dB at `frequency_hz` (IEC 61672-1), 0 dB at 1 kHz. Add it to a band level
/// at the band's exact centre to get the A-weighted band level.
pub fn a_weighting_db(frequency_hz: f64) -> f64 {
    a_unnormalised_db(frequency_hz) - a_unnormalised_db(1000.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalisation_constant_matches_the_standard() {
        // IEC 61672-1 quotes A1000 = -2.000 dB (rounded to 1e-3 dB).
        assert!((a_unnormalised_db(1000.0) + 2.0).abs() < 5e-4);
        assert!(a_weighting_db(1000.0).abs() < 1e-12);
    }
}
