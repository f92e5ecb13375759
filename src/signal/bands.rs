//! One-third-octave bands, base-10 system (IEC 61260-1): band `m` has the exact centre
//! `f_m = 1000 * 10^(m/10)` Hz and the edges `f_m * 10^(±1/20)`; bands tile the frequency axis
//! without gap or overlap. Its label is the nominal centre of IEC 61260-1 / ISO 266 (the R10
//! preferred numbers 1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8 times a power of ten: 25, 31.5,
//! …, 1k, 1.25k, …).
//!
//! Band levels are computed by FFT band summation: the band's mean square is the mean square
//! of the narrow-band spectrum between the exact edges, bins cut by an edge shared in
//! proportion to their overlap ([`NarrowbandSpectrum::mean_square_between`]). Adjacent bands
//! therefore add up exactly to the mean square of the range they cover.

use super::{NarrowbandSpectrum, SignalError};

/// Nominal centres of one decade, in hundredths (R10 series).
const NOMINAL_MANTISSA_PERCENT: [u32; 10] = [100, 125, 160, 200, 250, 315, 400, 500, 630, 800];

/// Relative tolerance within which a frequency is taken as a band's centre: 2 % of the exact
/// centre. Nominal centres are within 0.95 % of the exact ones; base-2 centres
/// (`1000 * 2^(k/3)`) drift from them by 0.079 % per band away from 1 kHz (1.3 % at 25 Hz,
/// 0.8 % at 10 kHz), so they match from 3.2 Hz to 300 kHz; the band edges are 12 % away.
pub const CENTRE_TOLERANCE: f64 = 0.02;

/// One one-third-octave band, identified by its index `m` (0 is the 1 kHz band).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ThirdOctaveBand {
    /// Band index `m`: exact centre `1000 * 10^(m/10)` Hz.
    pub index: i32,
}

impl ThirdOctaveBand {
    /// The band whose centre is nearest to `frequency_hz` on a logarithmic scale (the band
    /// containing it). `frequency_hz` must be finite and positive.
    pub fn nearest(frequency_hz: f64) -> Result<Self, SignalError> {
        if !(frequency_hz.is_finite() && frequency_hz > 0.0) {
            return Err(SignalError::invalid(
                "band frequency (Hz)",
                frequency_hz,
                "a finite value > 0",
            ));
        }
        Ok(Self {
            index: (10.0 * (frequency_hz / 1000.0).log10()).round() as i32,
        })
    }

    /// The band whose exact centre is within [`CENTRE_TOLERANCE`] of `frequency_hz`, if any.
    pub fn with_centre(frequency_hz: f64) -> Option<Self> {
        let band = Self::nearest(frequency_hz).ok()?;
        ((frequency_hz / band.centre_hz() - 1.0).abs() <= CENTRE_TOLERANCE).then_some(band)
    }

    /// Exact centre `1000 * 10^(m/10)` Hz.
    pub fn centre_hz(&self) -> f64 {
        1000.0 * 10f64.powf(self.index as f64 / 10.0)
    }

    /// Lower edge `f_m * 10^(-1/20)` Hz.
    pub fn lower_edge_hz(&self) -> f64 {
        1000.0 * 10f64.powf((2 * self.index - 1) as f64 / 20.0)
    }

    /// Upper edge `f_m * 10^(1/20)` Hz.
    pub fn upper_edge_hz(&self) -> f64 {
        1000.0 * 10f64.powf((2 * self.index + 1) as f64 / 20.0)
    }

    /// Bandwidth `f_m (10^(1/20) - 10^(-1/20))` = 0.2308 f_m.
    pub fn bandwidth_hz(&self) -> f64 {
        self.upper_edge_hz() - self.lower_edge_hz()
    }

    /// Nominal centre (IEC 61260-1 / ISO 266), e.g. 31.5 or 1250 Hz.
    pub fn nominal_centre_hz(&self) -> f64 {
        let decade = self.index.div_euclid(10);
        let mantissa = NOMINAL_MANTISSA_PERCENT[self.index.rem_euclid(10) as usize] as f64;
        // mantissa/100 * 1000 * 10^decade, with one correctly rounded operation.
        let exponent = decade + 1;
        if exponent >= 0 {
            mantissa * 10f64.powi(exponent)
        } else {
            mantissa / 10f64.powi(-exponent)
        }
    }

    /// The nominal centre as a short label: "31.5", "500", "1k", "1.25k", "12.5k".
    pub fn label(&self) -> String {
        let f = self.nominal_centre_hz();
        if f >= 1000.0 {
            format!("{}k", f / 1000.0)
        } else {
            format!("{f}")
        }
    }
}

/// The bands from the one containing `min_hz` to the one containing `max_hz`, inclusive.
pub fn bands_between(min_hz: f64, max_hz: f64) -> Result<Vec<ThirdOctaveBand>, SignalError> {
    let lo = ThirdOctaveBand::nearest(min_hz)?;
    let hi = ThirdOctaveBand::nearest(max_hz)?;
    if hi.index < lo.index {
        return Err(SignalError::invalid(
            "highest band (Hz)",
            max_hz,
            format!("not below the lowest band {min_hz} Hz"),
        ));
    }
    Ok((lo.index..=hi.index)
        .map(|index| ThirdOctaveBand { index })
        .collect())
}

/// Mean square in each band: the spectrum between the band's exact edges, partial bins pro
/// rata. Refuses a band whose upper edge lies above the spectrum's Nyquist frequency.
pub fn band_mean_squares(
    spectrum: &NarrowbandSpectrum,
    bands: &[ThirdOctaveBand],
) -> Result<Vec<f64>, SignalError> {
    bands
        .iter()
        .map(|b| {
            if b.upper_edge_hz() > spectrum.nyquist_hz() {
                return Err(SignalError::AboveNyquist {
                    band_hz: b.nominal_centre_hz(),
                    upper_edge_hz: b.upper_edge_hz(),
                    nyquist_hz: spectrum.nyquist_hz(),
                });
            }
            Ok(spectrum.mean_square_between(b.lower_edge_hz(), b.upper_edge_hz()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nominal_labels_follow_iec_61260() {
        let labels: Vec<String> = bands_between(25.0, 20_000.0)
            .unwrap()
            .iter()
            .map(ThirdOctaveBand::label)
            .collect();
        let expected = [
            "25", "31.5", "40", "50", "63", "80", "100", "125", "160", "200", "250", "315", "400",
            "500", "630", "800", "1k", "1.25k", "1.6k", "2k", "2.5k", "3.15k", "4k", "5k", "6.3k",
            "8k", "10k", "12.5k", "16k", "20k",
        ];
        assert_eq!(labels, expected);
        assert_eq!(ThirdOctaveBand { index: -26 }.nominal_centre_hz(), 2.5);
        assert_eq!(ThirdOctaveBand { index: -15 }.nominal_centre_hz(), 31.5);
    }

    #[test]
    fn exact_centres_and_edges() {
        let b = ThirdOctaveBand::nearest(1000.0).unwrap();
        assert_eq!(b.index, 0);
        assert!((b.centre_hz() - 1000.0).abs() < 1e-9);
        // Edges of band m are the shared boundaries of its neighbours.
        for m in -20..15 {
            let (lo, hi) = (
                ThirdOctaveBand { index: m },
                ThirdOctaveBand { index: m + 1 },
            );
            assert!((lo.upper_edge_hz() / hi.lower_edge_hz() - 1.0).abs() < 1e-14);
            // Geometric centre, ratio of edges 10^(1/10).
            let c = (lo.lower_edge_hz() * lo.upper_edge_hz()).sqrt();
            assert!((c / lo.centre_hz() - 1.0).abs() < 1e-14);
            assert!((lo.upper_edge_hz() / lo.lower_edge_hz() - 10f64.powf(0.1)).abs() < 1e-13);
            // Nominal centres stay within the matching tolerance of the exact ones.
            assert_eq!(
                ThirdOctaveBand::with_centre(lo.nominal_centre_hz()),
                Some(lo)
            );
        }
        // Base-2 centres match over 25 Hz .. 5 kHz; a frequency half-way to the edge does not.
        for k in -16..=7 {
            let base2 = 1000.0 * 2f64.powf(k as f64 / 3.0);
            assert_eq!(
                ThirdOctaveBand::with_centre(base2).map(|b| b.index),
                Some(k)
            );
        }
        assert_eq!(ThirdOctaveBand::with_centre(1060.0), None);
    }
}
