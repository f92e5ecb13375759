//! Three-dimensional mattress (DPRS) contact filter after Remington & Webb (1996): independent
//! springs over the contact area, here one row of springs per measured line, so all lines
//! enter the equivalent roughness.
//!
//! Line j at transverse offset v_j from the running line, with roughness r_j(x), carries
//! springs of bedding modulus k_A (N/m^3) times the line's width share dv_j, compressed by
//!
//!   c_j(u) = delta - u^2 / (2 R'_x) - v_j^2 / (2 R'_y) + r_j(x0 + u)   where positive.
//!
//! Calibration at the nominal load F0: the radii make the smooth bed's contact ellipse the
//! Hertz ellipse at delta0 = (F0/C_H)^(2/3), a^2 = 2 R'_x delta0, b^2 = 2 R'_y delta0, and
//! k_A is set so that the discrete smooth bed carries exactly F0 at delta0 (a continuous bed
//! would need k_A = 2 F0 / (pi a b delta0); the area bed's law is F ~ delta^2, so it matches
//! Hertz at F0 only, as the model intends). The equivalent roughness is
//! r_eq(x0) = delta0 - delta(x0), the approach carrying F0 found by Newton's method, with the
//! same sign convention as the 2D filter. For small roughness uniform across the width the
//! filter is the average weighted by the contact width 2b sqrt(1 - u^2/a^2): 2 J1(ka)/(ka).

use super::line::RoughnessLine;
use super::mattress::{MAX_NEWTON, MattressBed, approach_carrying};
use super::{GeometryError, require_positive};

/// A calibrated area spring bed over a set of lines (module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct AreaMattress {
    /// One line bed per line: radius R'_x and bedding k_A dv_j (N/m^2).
    beds: Vec<MattressBed>,
    /// v_j^2 / (2 R'_y) per line, m.
    offsets_m: Vec<f64>,
    load_n: f64,
    static_approach_m: f64,
}

impl AreaMattress {
    /// Calibrate on the Hertz ellipse (`semi_axes_m` = (a along x, b across)) at `load_n`
    /// with Hertz constant `hertz_constant` (N/m^1.5), for lines at transverse offsets
    /// `offsets_m` from the running line (strictly increasing, at least one).
    pub fn from_hertz(
        semi_axes_m: (f64, f64),
        hertz_constant: f64,
        load_n: f64,
        offsets_m: &[f64],
    ) -> Result<Self, GeometryError> {
        let (a, b) = semi_axes_m;
        require_positive("Hertz semi-axis a (m)", a)?;
        require_positive("Hertz semi-axis b (m)", b)?;
        require_positive("Hertz constant C_H (N/m^1.5)", hertz_constant)?;
        require_positive("static load (N)", load_n)?;
        if offsets_m.is_empty() || offsets_m.windows(2).any(|w| w[1] <= w[0]) {
            return Err(GeometryError::invalid(
                "3D mattress line offsets",
                format!("{offsets_m:?}"),
                "at least one offset, strictly increasing",
            ));
        }
        let delta0 = (load_n / hertz_constant).powf(2.0 / 3.0);
        let rx = a * a / (2.0 * delta0);
        let ry = b * b / (2.0 * delta0);
        // Width share of each line: half the distance to each neighbour (the end lines take
        // the same share inwards and outwards).
        let n = offsets_m.len();
        let width = |j: usize| {
            let lo = if j > 0 {
                offsets_m[j] - offsets_m[j - 1]
            } else {
                f64::NAN
            };
            let hi = if j + 1 < n {
                offsets_m[j + 1] - offsets_m[j]
            } else {
                f64::NAN
            };
            match (lo.is_nan(), hi.is_nan()) {
                (false, false) => 0.5 * (lo + hi),
                (true, false) => hi,
                (false, true) => lo,
                (true, true) => 2.0 * b,
            }
        };
        let dy: Vec<f64> = (0..n).map(width).collect();
        let offsets: Vec<f64> = offsets_m.iter().map(|v| v * v / (2.0 * ry)).collect();
        // Smooth-bed force per unit k_A at delta0: each line is a 2D bed, (4/3) sqrt(2 R'_x)
        // c^1.5 with c = delta0 - offset.
        let unit: f64 = offsets
            .iter()
            .zip(&dy)
            .map(|(o, w)| {
                let c = (delta0 - o).max(0.0);
                w * 4.0 / 3.0 * (2.0 * rx).sqrt() * c * c.sqrt()
            })
            .sum();
        if unit <= 0.0 {
            return Err(GeometryError::invalid(
                "3D mattress line offsets",
                format!("{offsets_m:?}"),
                format!("at least one line inside the Hertz ellipse (|y| < b = {b} m)"),
            ));
        }
        let k_area = load_n / unit;
        let beds = dy
            .iter()
            .map(|w| MattressBed {
                reduced_radius_m: rx,
                bedding_n_per_m2: k_area * w,
                load_n,
                static_approach_m: delta0,
            })
            .collect();
        Ok(Self {
            beds,
            offsets_m: offsets,
            load_n,
            static_approach_m: delta0,
        })
    }

    /// Equivalent roughness from one line of roughness per bed line (same order and
    /// sampling as the offsets given at calibration).
    pub fn filter(&self, lines: &[RoughnessLine]) -> Result<RoughnessLine, GeometryError> {
        if lines.len() != self.beds.len() || lines.windows(2).any(|w| w[0].len() != w[1].len()) {
            return Err(GeometryError::invalid(
                "3D mattress lines",
                lines.len(),
                format!("{} lines of equal sampling", self.beds.len()),
            ));
        }
        let r_max: Vec<f64> = lines
            .iter()
            .map(|l| {
                l.values_m()
                    .iter()
                    .copied()
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        if r_max.iter().any(|v| !v.is_finite()) {
            return Err(GeometryError::Numerical {
                procedure: "3D mattress filter".into(),
                cause: "a roughness line has non-finite values".into(),
            });
        }
        let force = |i: usize, delta: f64| {
            let mut f = (0.0, 0.0);
            for (((bed, line), o), rm) in
                self.beds.iter().zip(lines).zip(&self.offsets_m).zip(&r_max)
            {
                let (fj, dj) = bed.force_n(line, i, delta - o, *rm);
                f.0 += fj;
                f.1 += dj;
            }
            f
        };
        let n = lines[0].len();
        let mut out = Vec::with_capacity(n);
        let mut delta = self.static_approach_m;
        for i in 0..n {
            delta = approach_carrying(
                self.load_n,
                self.static_approach_m,
                delta,
                |d| force(i, d),
                // Out of contact: reach the line that is closest to the rail.
                || {
                    lines
                        .iter()
                        .zip(&self.offsets_m)
                        .map(|(l, o)| o - l.values_m()[i])
                        .fold(f64::INFINITY, f64::min)
                },
            )
            .ok_or_else(|| GeometryError::Numerical {
                procedure: "3D mattress filter".into(),
                cause: format!(
                    "no convergence of the approach at arc {} m after {MAX_NEWTON} Newton steps",
                    lines[0].position_m(i)
                ),
            })?;
            out.push(self.static_approach_m - delta);
        }
        Ok(lines[0].with_values(out))
    }
}
