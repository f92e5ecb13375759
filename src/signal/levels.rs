//! Levels in decibels: `L = 10 log10(<x^2> / x_ref^2)` for a mean square `<x^2>` and a
//! reference `x_ref` (ISO 1683 defines references; this program uses 1 N for force by
//! default, ISO 1683's 1e-6 N on request, and 1e-6 m/s^2 for acceleration).

/// Level in dB of a mean square re `reference` (the reference of the amplitude, not of its
/// square). A zero mean square gives negative infinity.
pub fn level_db(mean_square: f64, reference: f64) -> f64 {
    10.0 * (mean_square / (reference * reference)).log10()
}

/// The mean square whose level re `reference` is `level_db` (inverse of [`level_db`]).
pub fn mean_square_from_level(level_db: f64, reference: f64) -> f64 {
    reference * reference * 10f64.powf(level_db / 10.0)
}

/// Overall level of a set of bands: the level of the sum of their mean squares (energetic
/// sum), `10 log10(sum_i 10^(L_i/10))` in terms of the band levels.
pub fn overall_level_db(band_mean_squares: &[f64], reference: f64) -> f64 {
    level_db(band_mean_squares.iter().sum(), reference)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_definitions() {
        // A 1 m/s^2 amplitude sine: mean square 0.5, 10 log10(0.5e12) = 116.99 dB re 1e-6.
        let l = level_db(0.5, 1e-6);
        assert!((l - (120.0 - 10.0 * 2f64.log10())).abs() < 1e-12);
        assert!((mean_square_from_level(l, 1e-6) - 0.5).abs() < 1e-15);
        // Two equal bands add 3.01 dB; changing the force reference from 1 N to 1e-6 N adds
        // exactly 120 dB.
        assert!((overall_level_db(&[1.0, 1.0], 1.0) - 10.0 * 2f64.log10()).abs() < 1e-12);
        assert!((level_db(3.0, 1e-6) - level_db(3.0, 1.0) - 120.0).abs() < 1e-9);
        assert_eq!(level_db(0.0, 1.0), f64::NEG_INFINITY);
    }
}
