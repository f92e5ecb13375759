//! Exact integration of one first-order modal equation over a time step.
//!
//! Each complex mode of the track obeys z' = lambda z + g(t) (paper eq. 3 with the modal
//! normalisation folded into g). With the load g linear over the step [0, h],
//!
//! z(h) = e^(lambda h) z(0) + E0 g(0) + E1 (g(h) - g(0)),
//! E0 = (e^(lambda h) - 1) / lambda,
//! E1 = (e^(lambda h) - 1 - lambda h) / (lambda^2 h),
//!
//! which is exact for any lambda (stiff or not): the step size is limited by how well the force
//! is resolved, never by stability.

use faer::c64;

/// Exponential-integrator coefficients of one mode for a fixed step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCoefficients {
    /// e^(lambda h).
    pub decay: c64,
    /// E0 = integral_0^h e^(lambda (h - t)) dt.
    pub e0: c64,
    /// E1 = integral_0^h e^(lambda (h - t)) t / h dt.
    pub e1: c64,
}

impl StepCoefficients {
    /// Coefficients for eigenvalue `lambda` and step `h_s`. Small |lambda h| uses the Taylor
    /// series, avoiding the cancellation in the closed forms.
    pub fn new(lambda: c64, h_s: f64) -> Self {
        let x = lambda * h_s;
        let decay = x.exp();
        let (e0, e1) = if x.norm() < SERIES_LIMIT {
            series(x)
        } else {
            closed_form(x, decay)
        };
        Self {
            decay,
            e0: e0 * h_s,
            e1: e1 * h_s,
        }
    }
}

/// Below this |lambda h| the series replaces the closed forms.
const SERIES_LIMIT: f64 = 1e-3;

/// E0/h = 1 + x/2 + x^2/6 + x^3/24, E1/h = 1/2 + x/6 + x^2/24 + x^3/120 (x = lambda h); the
/// first omitted terms are below 1e-14 relative for |x| < 1e-3.
fn series(x: c64) -> (c64, c64) {
    let e0 = c64::new(1.0, 0.0) + x * (0.5 + x * (1.0 / 6.0 + x / 24.0));
    let e1 = c64::new(0.5, 0.0) + x * (1.0 / 6.0 + x * (1.0 / 24.0 + x / 120.0));
    (e0, e1)
}

/// E0/h = (e^x - 1)/x, E1/h = (e^x - 1 - x)/x^2.
fn closed_form(x: c64, decay: c64) -> (c64, c64) {
    let em1 = decay - 1.0;
    (em1 / x, (em1 - x) / (x * x))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// z' = lambda z + g0 + g1 t/h from z(0) = z0, closed form at t = h.
    fn exact(lambda: c64, h: f64, z0: c64, g0: f64, g1: f64) -> c64 {
        // Particular solution for g = g0 + s t (s = (g1 - g0)/h): z_p = -(g0/lambda) - s/lambda
        // - s t / lambda; z = (z0 - z_p(0)) e^(lambda t) + z_p(t).
        let s = (g1 - g0) / h;
        let zp = |t: f64| -(c64::new(g0, 0.0) + s * t) / lambda - s / (lambda * lambda);
        (z0 - zp(0.0)) * (lambda * h).exp() + zp(h)
    }

    #[test]
    fn exact_for_linear_load_across_stiffness_range() {
        let z0 = c64::new(0.3, -0.2);
        for &(re, im) in &[
            (-1.0, 2.0 * std::f64::consts::PI * 72.0),
            (-50.0, 2.0 * std::f64::consts::PI * 900.0),
            (-3.0e3, 2.0 * std::f64::consts::PI * 2.0e4),
            (-1.0e6, 0.0),
            (-1e-2, 1.0),
        ] {
            let lambda = c64::new(re, im);
            let h = 1e-5;
            let c = StepCoefficients::new(lambda, h);
            let z = c.decay * z0 + c.e0 * 2.0 + c.e1 * (5.0 - 2.0);
            let reference = exact(lambda, h, z0, 2.0, 5.0);
            // Both are evaluated in double precision; 1e-9 relative leaves room for the
            // cancellation in the closed-form reference near the series switch.
            assert!(
                (z - reference).norm() <= 1e-9 * reference.norm().max(1e-12),
                "lambda = {lambda}: {z} vs {reference}"
            );
        }
    }

    #[test]
    fn series_and_closed_form_agree_at_switch() {
        // At |x| = 1e-3 the closed form of E1 loses about eps/|x|^2 ~ 2e-10 to cancellation and
        // the series is accurate to 1e-14: they must agree to that cancellation level.
        for phase in [0.0, 1.0, 2.0, 3.0] {
            let x = c64::from_polar(SERIES_LIMIT, phase);
            let (s0, s1) = series(x);
            let (c0, c1) = closed_form(x, x.exp());
            assert!((s0 - c0).norm() < 1e-12, "E0 at phase {phase}");
            assert!((s1 - c1).norm() < 1e-9, "E1 at phase {phase}");
        }
    }
}
