//! A periodic line of roughness (or of any radial/vertical deviation) around the wheel.

/// Values sampled evenly around the whole circumference: sample i at arc length
/// s_i = i * `spacing_m`, i = 0..n, with n * `spacing_m` = 2 pi R; linear interpolation
/// between samples, periodic (the last sample connects to the first one).
#[derive(Debug, Clone, PartialEq)]
pub struct RoughnessLine {
    spacing_m: f64,
    values_m: Vec<f64>,
}

impl RoughnessLine {
    /// A line of `values_m` evenly spaced over `circumference_m`. Panics on an empty vector
    /// (callers construct lines from a positive sample count).
    pub fn new(circumference_m: f64, values_m: Vec<f64>) -> Self {
        assert!(!values_m.is_empty(), "a roughness line needs samples");
        Self {
            spacing_m: circumference_m / values_m.len() as f64,
            values_m,
        }
    }

    /// The same sampling with other values (same length).
    pub fn with_values(&self, values_m: Vec<f64>) -> Self {
        assert_eq!(values_m.len(), self.values_m.len());
        Self {
            spacing_m: self.spacing_m,
            values_m,
        }
    }

    /// Sample spacing in m.
    pub fn spacing_m(&self) -> f64 {
        self.spacing_m
    }

    /// Circumference (period) in m.
    pub fn circumference_m(&self) -> f64 {
        self.spacing_m * self.values_m.len() as f64
    }

    /// The samples in m.
    pub fn values_m(&self) -> &[f64] {
        &self.values_m
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.values_m.len()
    }

    /// Always false (a line has at least one sample); for API completeness.
    pub fn is_empty(&self) -> bool {
        self.values_m.is_empty()
    }

    /// Arc length of sample `i` in m.
    pub fn position_m(&self, i: usize) -> f64 {
        i as f64 * self.spacing_m
    }

    /// Sample `i` taken periodically (any integer index).
    pub fn sample(&self, i: isize) -> f64 {
        let n = self.values_m.len() as isize;
        self.values_m[i.rem_euclid(n) as usize]
    }

    /// Value at arc length `s_m` (any real), linear between samples, periodic.
    pub fn value_at(&self, s_m: f64) -> f64 {
        let t = (s_m / self.spacing_m).rem_euclid(self.values_m.len() as f64);
        let i = t.floor();
        let w = t - i;
        let i = i as isize;
        (1.0 - w) * self.sample(i) + w * self.sample(i + 1)
    }

    /// Arc length in m of the smallest sample, refined by the parabola through it and its
    /// two neighbours (exact for a locally quadratic line).
    pub fn argmin_m(&self) -> f64 {
        let (imin, _) =
            self.values_m
                .iter()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |(bi, bv), (i, &v)| if v < bv { (i, v) } else { (bi, bv) },
                );
        let i = imin as isize;
        let (a, b, c) = (self.sample(i - 1), self.sample(i), self.sample(i + 1));
        let denom = a - 2.0 * b + c;
        let shift = if denom > 0.0 {
            0.5 * (a - c) / denom
        } else {
            0.0
        };
        (imin as f64 + shift).rem_euclid(self.values_m.len() as f64) * self.spacing_m
    }
}
