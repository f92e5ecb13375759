//! Two-dimensional "mattress" contact filter: the distributed point reacting spring (DPRS)
//! model of Ford & Thompson (2006), their simplification of Remington & Webb's (1996) 3D
//! model for a single line of roughness data.
//!
//! Independent springs of bedding modulus k (N/m per m of length, N/m^2) along the rolling
//! direction under a wheel of reduced radius R'. With approach delta of the wheel centre at
//! position x0 the spring at u = x - x0 is compressed by
//!
//!   c(u) = delta - u^2 / (2 R') + r(x0 + u)   where positive, else 0,
//!
//! (r < 0 recesses the wheel surface) and the force is F = k * integral c(u) du. A smooth
//! wheel gives F = (4/3) k sqrt(2 R') delta^1.5 over the length 2 sqrt(2 R' delta). The bed
//! is calibrated on the Hertz solution at the nominal load F0: with the Hertz approach
//! delta0 = (F0/C_H)^(2/3) and semi-axis a in the rolling direction, R' = a^2 / (2 delta0)
//! reproduces the contact length and k = 3 C_H / (4 sqrt(2 R')) the whole law F = C_H delta^1.5.
//!
//! Equivalent roughness: at every x0 the approach delta(x0) carrying F0 is found, and
//! r_eq(x0) = delta0 - delta(x0): zero for a smooth wheel, negative where the wheel must come
//! closer to the rail (a flat), the same sign as r. The Hertz model then uses
//! F = C_H max(0, delta + r_eq)^1.5 with delta = u_w - u_r.
//!
//! The integral is exact for the piecewise-linear interpolant of the samples (on each
//! segment c is a concave quadratic, integrated between its roots), and the approach is found
//! by Newton's method on the convex, increasing F(delta) (derivative k times the compressed
//! length), which converges monotonically once above the root. For small roughness the filter
//! is linear: r_eq = the mean of r over the contact length 2a, i.e. sin(k a)/(k a) for a
//! sinusoid of wavenumber k.

use super::line::RoughnessLine;
use super::{GeometryError, require_positive};

/// A calibrated spring bed (module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MattressBed {
    /// Reduced radius R' in m.
    pub reduced_radius_m: f64,
    /// Bedding modulus k in N/m^2.
    pub bedding_n_per_m2: f64,
    /// Nominal load F0 in N pressing the wheel.
    pub load_n: f64,
    /// Approach delta0 in m of the smooth wheel at F0.
    pub static_approach_m: f64,
}

/// Largest Newton iteration count per position before giving up (with an error).
pub(crate) const MAX_NEWTON: usize = 100;

/// The approach in m at which a spring bed carries `load_n`: Newton's method on
/// `force(delta) -> (F, dF/d delta)` from `start_m`, to 1e-11 of the load. Where no spring is
/// compressed (dF/d delta = 0) the approach jumps to `reach_m()` (the surface closest to the
/// rail) plus `static_approach_m`. `None` when Newton does not converge in MAX_NEWTON steps.
pub(crate) fn approach_carrying(
    load_n: f64,
    static_approach_m: f64,
    start_m: f64,
    mut force: impl FnMut(f64) -> (f64, f64),
    reach_m: impl Fn() -> f64,
) -> Option<f64> {
    let tol = 1e-11 * load_n;
    let mut delta = start_m;
    for _ in 0..MAX_NEWTON {
        let (f, df) = force(delta);
        if (f - load_n).abs() <= tol {
            return delta.is_finite().then_some(delta);
        }
        if df <= 0.0 {
            delta = delta.max(reach_m()) + static_approach_m;
            continue;
        }
        let step = (f - load_n) / df;
        delta -= step;
        if step.abs() <= 1e-15 * static_approach_m {
            return delta.is_finite().then_some(delta);
        }
    }
    None
}

impl MattressBed {
    /// Calibrate on the Hertz solution: `semi_axis_m` = a in the rolling direction at
    /// `load_n` = F0, `hertz_constant` = C_H in N/m^1.5.
    pub fn from_hertz(
        semi_axis_m: f64,
        hertz_constant: f64,
        load_n: f64,
    ) -> Result<Self, GeometryError> {
        require_positive("Hertz semi-axis a (m)", semi_axis_m)?;
        require_positive("Hertz constant C_H (N/m^1.5)", hertz_constant)?;
        require_positive("static load (N)", load_n)?;
        let static_approach_m = (load_n / hertz_constant).powf(2.0 / 3.0);
        let reduced_radius_m = semi_axis_m * semi_axis_m / (2.0 * static_approach_m);
        Ok(Self {
            reduced_radius_m,
            bedding_n_per_m2: 3.0 * hertz_constant / (4.0 * (2.0 * reduced_radius_m).sqrt()),
            load_n,
            static_approach_m,
        })
    }

    /// Contact semi-length sqrt(2 R' delta) in m of the smooth wheel at approach delta.
    pub fn semi_length_m(&self, approach_m: f64) -> f64 {
        (2.0 * self.reduced_radius_m * approach_m.max(0.0)).sqrt()
    }

    /// Force F in N and its derivative dF/d delta in N/m at approach `delta` with the wheel
    /// centre over sample `i` of `line` (exact for the piecewise-linear line). `r_max` is an
    /// upper bound of the line's values; it bounds the springs that can be compressed,
    /// |u| <= sqrt(2 R' (delta + r_max)).
    pub fn force_n(&self, line: &RoughnessLine, i: usize, delta: f64, r_max: f64) -> (f64, f64) {
        let ds = line.spacing_m();
        let alpha = 0.5 / self.reduced_radius_m;
        let reach = self.semi_length_m(delta + r_max);
        let n = line.len() as isize;
        let k = ((reach / ds).ceil() as isize + 1).min(n / 2 - 1).max(1);
        let (mut force, mut length) = (0.0, 0.0);
        let i = i as isize;
        let mut r0 = line.sample(i - k);
        for j in -k..k {
            let u0 = j as f64 * ds;
            let r1 = line.sample(i + j + 1);
            let m = (r1 - r0) / ds;
            // c(u) = -alpha u^2 + m u + c0 on [u0, u0 + ds].
            let c0 = delta + r0 - m * u0;
            let disc = m * m + 4.0 * alpha * c0;
            if disc > 0.0 {
                let root = disc.sqrt();
                let lo = ((m - root) / (2.0 * alpha)).max(u0);
                let hi = ((m + root) / (2.0 * alpha)).min(u0 + ds);
                if hi > lo {
                    let prim = |u: f64| u * (c0 + u * (0.5 * m - alpha * u / 3.0));
                    force += prim(hi) - prim(lo);
                    length += hi - lo;
                }
            }
            r0 = r1;
        }
        (
            self.bedding_n_per_m2 * force,
            self.bedding_n_per_m2 * length,
        )
    }

    /// The approach delta(x_i) in m carrying the load at each sample of `line`.
    pub fn approach_m(&self, line: &RoughnessLine) -> Result<Vec<f64>, GeometryError> {
        let values = line.values_m();
        if values.iter().any(|v| !v.is_finite()) {
            return Err(GeometryError::Numerical {
                procedure: "mattress filter".into(),
                cause: "the roughness line has non-finite values".into(),
            });
        }
        let r_max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut out = Vec::with_capacity(values.len());
        let mut delta = self.static_approach_m - values[0];
        for (i, &r_i) in values.iter().enumerate() {
            delta = approach_carrying(
                self.load_n,
                self.static_approach_m,
                delta,
                |d| self.force_n(line, i, d, r_max),
                // Out of contact: the approach must at least reach the local surface.
                || -r_i,
            )
            .ok_or_else(|| GeometryError::Numerical {
                procedure: "mattress filter".into(),
                cause: format!(
                    "no convergence of the approach at arc {} m after {MAX_NEWTON} Newton steps",
                    line.position_m(i)
                ),
            })?;
            out.push(delta);
        }
        Ok(out)
    }

    /// Equivalent roughness r_eq = delta0 - delta(x0) along `line` (module documentation).
    pub fn filter(&self, line: &RoughnessLine) -> Result<RoughnessLine, GeometryError> {
        let d = self.approach_m(line)?;
        Ok(line.with_values(d.into_iter().map(|d| self.static_approach_m - d).collect()))
    }
}
