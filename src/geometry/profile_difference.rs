//! The undeformed profile difference h(x, y) between wheel and rail: the non-Hertz contact
//! model's input (paper eq. 12; docs/physics.md, section 3.5).
//!
//! Contact-plane coordinates: x along the rail (rolling direction, same sign as travel), y
//! across (the map's transverse coordinate minus `profiles.running_line_y_m`), origin at the
//! nominal contact point below the wheel centre. h is the vertical gap with the wheel centre at
//! its nominal height R above the rail top: the smooth nominal wheel touches the smooth rail at
//! x = y = 0 with h(0, 0) = 0, a flat makes h > 0 under it, and with the wheel approach delta
//! (= u_w - u_r, towards the rail positive) the interpenetration is delta - h(x, y).
//!
//! Wheel surface, exactly in polar form: the point at polar angle theta from the downward
//! vertical (towards +x) lies at radius rho(theta, y) = R - p_wheel(y) + r(s_c + R theta, y),
//! where s_c is the arc position of the wheel point at the nominal contact point (rolling
//! without slip: s_c = s_ref + (x_w - x_ref)) and r the radial deviation of the map. Above the
//! contact-plane abscissa x the surface point satisfies rho sin(theta) = x, solved from
//! theta0 = asin(x/R) by one fixed-point step, theta1 = asin(x / rho(theta0)) (asin expanded
//! to second order about theta0), and a second step that takes rho(theta2) on the secant
//! through theta0 and theta1 (no third evaluation). One step alone leaves an error
//! ~ (R r')^2 x^2 |r| / R^4 in rho (2 nm for a 50 mm fresh flat at |x| = 15 mm); with the
//! secant step the measured error against the exact chord is 6e-13 m. The surface point's
//! height above the rail top is R - sqrt(rho^2 - x^2) (the arithmetic: `polar_angle`, with
//! the row-wise form [`ContactGeometry::sample_grid`] uses). This keeps the exact circle R - sqrt(R^2 - x^2) and measures r radially, as a map is measured;
//! it differs from the simpler s = s_c + x, r taken vertically, by O(x^3/R^2) in s and
//! O(x r'/R) in height. The rail: h gains p_rail(y) (the crown circle, exact).
//!
//! [`RotatedWheel`] presents the wheel at one rotation to the contact solver.

use super::GeometryError;
use super::flat::{Flat, FreshFlat, RoundedFlat};
use super::line::RoughnessLine;
use super::measured::{ArcWeights, LineWeights, SurfaceMap};
use super::polar_angle::{Abscissa, RowPasses};
use super::profile::TransverseProfile;
use super::surface::WheelSurface;
use crate::contact::ProfileDifference;

/// Wheel surface plus transverse profiles: the geometry the contact models sample.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactGeometry {
    surface: WheelSurface,
    wheel_profile: TransverseProfile,
    rail_profile: TransverseProfile,
    running_line_y_m: f64,
    flat_centre_arc_m: f64,
}

impl ContactGeometry {
    /// Assemble from a wheel surface, the two profiles and the running line's transverse
    /// position in map coordinates. `line_samples` is the sampling of the running line used
    /// to locate the flat centre (see [`ContactGeometry::flat_centre_arc_m`]).
    pub fn new(
        surface: WheelSurface,
        wheel_profile: TransverseProfile,
        rail_profile: TransverseProfile,
        running_line_y_m: f64,
        line_samples: usize,
    ) -> Result<Self, GeometryError> {
        if !running_line_y_m.is_finite() {
            return Err(GeometryError::invalid(
                "profiles.running_line_y_m",
                running_line_y_m,
                "a finite position",
            ));
        }
        for map in surface.maps() {
            let ys = map.ys_m();
            if ys.len() > 1 && !(ys[0] <= running_line_y_m && running_line_y_m <= ys[ys.len() - 1])
            {
                return Err(GeometryError::invalid(
                    "profiles.running_line_y_m",
                    running_line_y_m,
                    format!(
                        "a position inside the measured lines, [{}, {}] m",
                        ys[0],
                        ys[ys.len() - 1]
                    ),
                ));
            }
        }
        let running = surface.line(running_line_y_m, line_samples.max(3));
        let flat_centre_arc_m = running.argmin_m();
        Ok(Self {
            surface,
            wheel_profile,
            rail_profile,
            running_line_y_m,
            flat_centre_arc_m,
        })
    }

    /// A cylindrical wheel with one theoretical flat on a crowned rail (no map): the
    /// analytic test case of the contact models.
    pub fn with_flat(
        radius_m: f64,
        flat: Flat,
        rail_crown_radius_m: f64,
    ) -> Result<Self, GeometryError> {
        let surface = WheelSurface::smooth(radius_m)?.with_flat(flat);
        let n = (surface.circumference_m() / 0.25e-3).ceil() as usize;
        Self::new(
            surface,
            TransverseProfile::Flat,
            TransverseProfile::circle(rail_crown_radius_m)?,
            0.0,
            n,
        )
    }

    /// Shorthand: a fresh flat of chord `length_m` centred at `centre_arc_m`.
    pub fn with_fresh_flat(
        radius_m: f64,
        length_m: f64,
        centre_arc_m: f64,
        rail_crown_radius_m: f64,
    ) -> Result<Self, GeometryError> {
        let flat = Flat::Fresh(FreshFlat::new(length_m, radius_m, centre_arc_m)?);
        Self::with_flat(radius_m, flat, rail_crown_radius_m)
    }

    /// Shorthand: a rounded flat of arc length `length_m` and depth `depth_m`.
    pub fn with_rounded_flat(
        radius_m: f64,
        length_m: f64,
        depth_m: f64,
        centre_arc_m: f64,
        rail_crown_radius_m: f64,
    ) -> Result<Self, GeometryError> {
        let flat = Flat::Rounded(RoundedFlat::new(length_m, depth_m, radius_m, centre_arc_m)?);
        Self::with_flat(radius_m, flat, rail_crown_radius_m)
    }

    /// The wheel surface.
    pub fn surface(&self) -> &WheelSurface {
        &self.surface
    }

    /// Nominal wheel radius R in m.
    pub fn radius_m(&self) -> f64 {
        self.surface.radius_m()
    }

    /// Circumference 2 pi R in m (the period of s).
    pub fn circumference_m(&self) -> f64 {
        self.surface.circumference_m()
    }

    /// Transverse position of the running line in map coordinates, in m.
    pub fn running_line_y_m(&self) -> f64 {
        self.running_line_y_m
    }

    /// Arc length s in m of the flat's centre: the deepest point of the running line
    /// r(s, running_line_y) (its smallest sample, refined by a parabola through the three
    /// samples around it). The interaction places s_c = this value when the wheel centre is at
    /// `simulation.flat_impact_position_m`. For a smooth wheel it is the position of the
    /// smallest roughness sample (0 with no roughness at all).
    pub fn flat_centre_arc_m(&self) -> f64 {
        self.flat_centre_arc_m
    }

    /// The surface on each line of the measured map (the running line alone without a
    /// multi-line map) at `n_samples` points around the circumference, with the lines'
    /// transverse offsets from the running line in m: the input of
    /// [`super::mattress3d::AreaMattress`].
    pub fn measured_lines(&self, n_samples: usize) -> (Vec<f64>, Vec<RoughnessLine>) {
        let ys: Vec<f64> = match self.surface.maps().first() {
            Some(m) if m.ys_m().len() > 1 => m.ys_m().to_vec(),
            _ => vec![self.running_line_y_m],
        };
        let lines = ys
            .iter()
            .map(|&y| self.surface.line(y, n_samples))
            .collect();
        (
            ys.iter().map(|y| y - self.running_line_y_m).collect(),
            lines,
        )
    }

    /// Whether h(x, y) does not depend on the wheel's rotation s_c, bit for bit: a surface
    /// without maps and flats (r = 0, a smooth wheel). [`ContactGeometry::sample_grid`] then
    /// reads s_c only to place arcs that no source is evaluated at, so the same grid gives the
    /// same values at every rotation.
    pub fn is_rotation_invariant(&self) -> bool {
        self.surface.maps().is_empty() && !self.surface.has_flats()
    }

    /// The running line r(s, running_line_y) at `n_samples` points around the circumference.
    pub fn running_line(&self, n_samples: usize) -> RoughnessLine {
        self.surface.line(self.running_line_y_m, n_samples)
    }

    /// Height of the wheel surface above the rail-top plane over contact-plane abscissa x,
    /// with the weights of the map lines and the wheel profile at this y already evaluated.
    #[inline]
    fn wheel_height(&self, s_c: f64, x: &Abscissa, base_radius: f64, w: &[LineWeights]) -> f64 {
        let r = self.surface.radius_m();
        let rho0 = base_radius + self.surface.deviation_with(s_c + r * x.theta0, w);
        let theta1 = x.next_angle(rho0);
        let rho1 = base_radius + self.surface.deviation_with(s_c + r * theta1, w);
        x.height(r, rho0, theta1, rho1)
    }

    /// h(x, y) in m with the wheel point at arc `s_c_m` at the nominal contact point.
    pub fn h_m(&self, s_c_m: f64, x_m: f64, y_m: f64) -> f64 {
        let y_map = self.running_line_y_m + y_m;
        let w = self.surface.line_weights(y_map);
        let base = self.radius_m() - self.wheel_profile.height_m(y_m);
        let x = Abscissa::new(x_m, self.radius_m());
        self.wheel_height(s_c_m, &x, base, &w) + self.rail_profile.height_m(y_m)
    }

    /// h on the grid `xs` x `ys` (contact-plane coordinates, m) into `out`, row-major:
    /// `out[iy * xs.len() + ix] = h(xs[ix], ys[iy])`, equal to [`ContactGeometry::h_m`] to
    /// rounding. The arc intervals of the first evaluation are shared by all rows, and the
    /// second evaluation reuses them when it stays in the same interval; with at most one map
    /// the polar-angle arithmetic runs over whole rows (four points at a time where the CPU
    /// has AVX, the same bits as point by point). Panics if `out` has the wrong length.
    pub fn sample_grid(&self, s_c_m: f64, xs: &[f64], ys: &[f64], out: &mut [f64]) {
        assert_eq!(out.len(), xs.len() * ys.len(), "grid output length");
        let r = self.radius_m();
        let maps = self.surface.maps();
        let nm = maps.len();
        let has_flats = self.surface.has_flats();
        let abscissae: Vec<Abscissa> = xs.iter().map(|&x| Abscissa::new(x, r)).collect();
        let mut arcs = Vec::with_capacity(xs.len() * nm);
        let mut flats0 = Vec::with_capacity(xs.len());
        for x in &abscissae {
            let s0 = s_c_m + r * x.theta0;
            arcs.extend(maps.iter().map(|m| m.arc_weights(s0)));
            flats0.push(if has_flats {
                self.surface.flats_deviation_m(s0)
            } else {
                0.0
            });
        }
        match maps {
            [] => self.sample_without_maps(s_c_m, &abscissae, &flats0, ys, out),
            [map] => self.sample_one_map(s_c_m, map, &abscissae, &arcs, &flats0, ys, out),
            _ => self.sample_maps(s_c_m, &abscissae, &arcs, &flats0, ys, out),
        }
    }

    /// [`ContactGeometry::sample_grid`] without maps: the wheel's height depends on y only
    /// through the base radius R - p_wheel(y) (the flats are uniform across the width), so one
    /// row of heights serves every following row of the same base (all rows of a cylindrical
    /// wheel), plus each row's rail height.
    fn sample_without_maps(
        &self,
        s_c_m: f64,
        abscissae: &[Abscissa],
        flats0: &[f64],
        ys: &[f64],
        out: &mut [f64],
    ) {
        let r = self.radius_m();
        let n = abscissae.len();
        let has_flats = self.surface.has_flats();
        let mut rows = RowPasses::new(abscissae, flats0, std::iter::repeat_n((0.0, 0.0, 1.0), n));
        let mut wheel = vec![0.0; n];
        let mut wheel_base: Option<u64> = None;
        for (row, &y) in out.chunks_exact_mut(n.max(1)).zip(ys) {
            let base = r - self.wheel_profile.height_m(y);
            let rail = self.rail_profile.height_m(y);
            if wheel_base != Some(base.to_bits()) {
                rows.first_step::<false>(r, s_c_m, base);
                for (r1, &s1) in rows.r1.iter_mut().zip(&rows.s1) {
                    *r1 = if has_flats {
                        self.surface.flats_deviation_m(s1)
                    } else {
                        0.0
                    };
                }
                rows.heights(r, base, &mut wheel);
                wheel_base = Some(base.to_bits());
            }
            for (o, &h) in row.iter_mut().zip(&wheel) {
                *o = h + rail;
            }
        }
    }

    /// [`ContactGeometry::sample_grid`] with one map (the usual case): per row, the map at the
    /// two sample rows of each first evaluation's arc interval, the first step over the row
    /// (with both interpolations in the interval), the second evaluation where it leaves the
    /// interval, and the heights over the row.
    #[allow(clippy::too_many_arguments)]
    fn sample_one_map(
        &self,
        s_c_m: f64,
        map: &SurfaceMap,
        abscissae: &[Abscissa],
        arcs: &[ArcWeights],
        flats0: &[f64],
        ys: &[f64],
        out: &mut [f64],
    ) {
        let r = self.radius_m();
        let n = abscissae.len();
        let has_flats = self.surface.has_flats();
        let intervals: Vec<Option<(usize, usize, f64)>> =
            arcs.iter().map(|a| a.interval()).collect();
        let weights = arcs.iter().zip(&intervals).map(|(a, iv)| {
            let (w, len) = a.weight_and_length_m();
            (iv.map_or(0.0, |(_, _, w0)| w0), w, len)
        });
        let mut rows = RowPasses::new(abscissae, flats0, weights);
        for (row, &y) in out.chunks_exact_mut(n.max(1)).zip(ys) {
            let lw = map.line_weights(self.running_line_y_m + y);
            let base = r - self.wheel_profile.height_m(y);
            let rail = self.rail_profile.height_m(y);
            let gather = rows.va.iter_mut().zip(rows.vb.iter_mut());
            for (((va, vb), iv), a) in gather.zip(&intervals).zip(arcs) {
                (*va, *vb) = match *iv {
                    Some((i0, i1, _)) => map.row_pair(i0, i1, lw),
                    None => {
                        let v = map.value_at(*a, lw);
                        (v, v)
                    }
                };
            }
            rows.first_step::<true>(r, s_c_m, base);
            let second = rows.s1.iter().zip(&rows.w1).zip(&rows.v1).zip(&intervals);
            for (r1, (((&s1, &w1), &v1), iv)) in rows.r1.iter_mut().zip(second) {
                let f1 = if has_flats {
                    self.surface.flats_deviation_m(s1)
                } else {
                    0.0
                };
                let v = if iv.is_some() && (0.0..=1.0).contains(&w1) {
                    v1
                } else {
                    map.value_with(s1, lw)
                };
                *r1 = f1 + v;
            }
            rows.heights(r, base, row);
            for o in row.iter_mut() {
                *o += rail;
            }
        }
    }

    /// [`ContactGeometry::sample_grid`] with several maps, point by point.
    fn sample_maps(
        &self,
        s_c_m: f64,
        abscissae: &[Abscissa],
        arcs: &[ArcWeights],
        flats0: &[f64],
        ys: &[f64],
        out: &mut [f64],
    ) {
        let r = self.radius_m();
        let xs_len = abscissae.len();
        let maps = self.surface.maps();
        let nm = maps.len();
        let has_flats = self.surface.has_flats();
        for (iy, &y) in ys.iter().enumerate() {
            let lws = self.surface.line_weights(self.running_line_y_m + y);
            let base = r - self.wheel_profile.height_m(y);
            let rail = self.rail_profile.height_m(y);
            let row = &mut out[iy * xs_len..(iy + 1) * xs_len];
            for (ix, (o, x)) in row.iter_mut().zip(abscissae).enumerate() {
                let aw = &arcs[ix * nm..(ix + 1) * nm];
                let mut r0 = flats0[ix];
                for ((m, a), lw) in maps.iter().zip(aw).zip(&lws) {
                    r0 += m.value_at(*a, *lw);
                }
                let rho0 = base + r0;
                let theta1 = x.next_angle(rho0);
                let ds = r * (theta1 - x.theta0);
                let s1 = s_c_m + r * theta1;
                let mut r1 = if has_flats {
                    self.surface.flats_deviation_m(s1)
                } else {
                    0.0
                };
                for ((m, a), lw) in maps.iter().zip(aw).zip(&lws) {
                    r1 += match a.shifted(ds) {
                        Some(a1) => m.value_at(a1, *lw),
                        None => m.value_with(s1, *lw),
                    };
                }
                *o = x.height(r, rho0, theta1, base + r1) + rail;
            }
        }
    }
}

/// The wheel of a [`ContactGeometry`] at one rotation, as the contact solver's input
/// ([`ProfileDifference`]): h(x, y) = `geometry.h_m(s_c_m, x, y)`, s_c_m the arc of the wheel
/// point at the nominal contact point.
#[derive(Debug, Clone, Copy)]
pub struct RotatedWheel<'a> {
    /// The wheel and rail geometry.
    pub geometry: &'a ContactGeometry,
    /// Arc length s_c in m of the wheel point at the nominal contact point.
    pub s_c_m: f64,
}

impl<'a> RotatedWheel<'a> {
    /// The wheel rotated by `angle_rad` from "flat centre at the bottom", in its rolling
    /// sense: s_c = `flat_centre_arc_m` + R phi, so phi > 0 carries the flat towards -x
    /// (behind the contact point of a wheel travelling towards +x) and the flat centre lies
    /// at polar angle -phi. For a fresh flat this is the rotated fresh flat of docs/physics.md,
    /// section 3.5, with its angle = -phi; phi = asin(L / 2R) puts the flat's leading edge at x = 0.
    pub fn from_flat_angle(geometry: &'a ContactGeometry, angle_rad: f64) -> Self {
        Self {
            geometry,
            s_c_m: geometry.flat_centre_arc_m() + geometry.radius_m() * angle_rad,
        }
    }
}

impl ProfileDifference for RotatedWheel<'_> {
    fn h_m(&self, x_m: f64, y_m: f64) -> f64 {
        self.geometry.h_m(self.s_c_m, x_m, y_m)
    }

    fn sample_grid(&self, xs: &[f64], ys: &[f64], out: &mut [f64]) {
        self.geometry.sample_grid(self.s_c_m, xs, ys, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::flat::FreshFlat;
    use crate::geometry::polar_angle::tests::{RADIUS_M, sequence};

    /// The grid point by point, as [`ContactGeometry::sample_grid`] computed it before the
    /// row passes (one-map fast path and the general loop over maps): the reference the row
    /// passes must reproduce bit for bit.
    fn reference_grid(g: &ContactGeometry, s_c_m: f64, xs: &[f64], ys: &[f64]) -> Vec<f64> {
        let r = g.radius_m();
        let maps = g.surface.maps();
        let has_flats = g.surface.has_flats();
        let flats = |s: f64| {
            if has_flats {
                g.surface.flats_deviation_m(s)
            } else {
                0.0
            }
        };
        let lerp = |va: f64, vb: f64, w: f64| {
            if w == 0.0 {
                va
            } else {
                (1.0 - w) * va + w * vb
            }
        };
        let mut out = Vec::with_capacity(xs.len() * ys.len());
        for &y in ys {
            let base = r - g.wheel_profile.height_m(y);
            let rail = g.rail_profile.height_m(y);
            for &xv in xs {
                let x = Abscissa::new(xv, r);
                let s0 = s_c_m + r * x.theta0;
                let (rho0, theta1, rho1);
                if let [map] = maps {
                    let lw = map.line_weights(g.running_line_y_m + y);
                    let a = map.arc_weights(s0);
                    let interval = a.interval().map(|(i0, i1, w)| {
                        let (va, vb) = map.row_pair(i0, i1, lw);
                        (va, vb, w)
                    });
                    let v0 = match interval {
                        Some((va, vb, w)) => lerp(va, vb, w),
                        None => map.value_at(a, lw),
                    };
                    rho0 = base + (flats(s0) + v0);
                    theta1 = x.next_angle(rho0);
                    let ds = r * (theta1 - x.theta0);
                    let s1 = s_c_m + r * theta1;
                    let v1 = match (interval, a.shifted_weight(ds)) {
                        (Some((va, vb, _)), Some(w1)) => lerp(va, vb, w1),
                        _ => map.value_with(s1, lw),
                    };
                    rho1 = base + (flats(s1) + v1);
                } else {
                    let lws = g.surface.line_weights(g.running_line_y_m + y);
                    let aw: Vec<ArcWeights> = maps.iter().map(|m| m.arc_weights(s0)).collect();
                    let mut r0 = flats(s0);
                    for ((m, a), lw) in maps.iter().zip(&aw).zip(&lws) {
                        r0 += m.value_at(*a, *lw);
                    }
                    rho0 = base + r0;
                    theta1 = x.next_angle(rho0);
                    let ds = r * (theta1 - x.theta0);
                    let s1 = s_c_m + r * theta1;
                    let mut r1 = flats(s1);
                    for ((m, a), lw) in maps.iter().zip(&aw).zip(&lws) {
                        r1 += match a.shifted(ds) {
                            Some(a1) => m.value_at(a1, *lw),
                            None => m.value_with(s1, *lw),
                        };
                    }
                    rho1 = base + r1;
                }
                out.push(x.height(r, rho0, theta1, rho1) + rail);
            }
        }
        out
    }

    /// A map of `lines` lines across [-6, 6] mm with a 0.3 mm deep dip and 20 um noise,
    /// sampled every `step_m` from `start_m` over `span_m` of arc (periodic when that covers
    /// the circumference), the arc positions jittered by `jitter` of a step (0 = uniform).
    fn map(lines: usize, step_m: f64, start_m: f64, span_m: f64, jitter: f64) -> SurfaceMap {
        let c = 2.0 * std::f64::consts::PI * RADIUS_M;
        let n = (span_m / step_m).round() as usize;
        let mut rnd = sequence(n as u64 + lines as u64);
        let arcs: Vec<f64> = (0..n)
            .map(|i| start_m + (i as f64 + jitter * (rnd() - 0.5)) * step_m)
            .collect();
        let ys: Vec<f64> = (0..lines)
            .map(|j| -6e-3 + 12e-3 * j as f64 / (lines - 1).max(1) as f64)
            .collect();
        let mut values = Vec::with_capacity(n * lines);
        for &s in &arcs {
            for _ in &ys {
                let dip = -0.3e-3 * (-((s - start_m - 0.5 * span_m) / 0.02).powi(2)).exp();
                values.push(dip + 20e-6 * (rnd() - 0.5));
            }
        }
        SurfaceMap::new(arcs, ys, values, c).expect("test map")
    }

    fn geometry(surface: WheelSurface, wheel_profile: TransverseProfile) -> ContactGeometry {
        let rail = TransverseProfile::circle(0.3).expect("rail crown");
        ContactGeometry::new(surface, wheel_profile, rail, 0.5e-3, 4096).expect("geometry")
    }

    fn smooth() -> WheelSurface {
        WheelSurface::smooth(RADIUS_M).expect("smooth wheel")
    }

    fn fresh_flat(length_m: f64, centre_arc_m: f64) -> Flat {
        Flat::Fresh(FreshFlat::new(length_m, RADIUS_M, centre_arc_m).expect("flat"))
    }

    /// Irregular abscissae: `n` points over [lo, hi], unevenly spaced, with the two ends.
    fn abscissae(n: usize, lo: f64, hi: f64, seed: u64) -> Vec<f64> {
        let mut rnd = sequence(seed);
        let mut xs: Vec<f64> = (0..n).map(|_| lo + (hi - lo) * rnd()).collect();
        if n >= 2 {
            xs[0] = lo;
            xs[n - 1] = hi;
        }
        xs
    }

    #[test]
    fn row_passes_equal_the_point_by_point_formula_bit_for_bit() {
        let c = 2.0 * std::f64::consts::PI * RADIUS_M;
        let cases: Vec<(&str, ContactGeometry)> = vec![
            (
                "one map",
                geometry(
                    smooth().with_map(map(49, 0.25e-3, 0.0, c, 0.0)),
                    TransverseProfile::Flat,
                ),
            ),
            (
                "one map, crowned wheel",
                geometry(
                    smooth().with_map(map(7, 0.5e-3, 0.0, c, 0.0)),
                    TransverseProfile::circle(0.5).expect("wheel crown"),
                ),
            ),
            (
                "one map, uneven arcs",
                geometry(
                    smooth().with_map(map(5, 0.4e-3, 0.0, c, 0.008)),
                    TransverseProfile::Flat,
                ),
            ),
            (
                "one short map (zero outside) and a flat",
                geometry(
                    smooth()
                        .with_map(map(3, 0.3e-3, 1.0, 0.05, 0.0))
                        .with_flat(fresh_flat(0.05, 1.02)),
                    TransverseProfile::Flat,
                ),
            ),
            (
                "one single-line map",
                geometry(
                    smooth().with_map(map(1, 0.25e-3, 0.0, c, 0.0)),
                    TransverseProfile::Flat,
                ),
            ),
            (
                "two maps and a flat",
                geometry(
                    smooth()
                        .with_map(map(9, 0.25e-3, 0.0, c, 0.0))
                        .with_map(map(4, 1e-3, 0.5, 0.2, 0.0))
                        .with_flat(fresh_flat(0.03, 1.0)),
                    TransverseProfile::Flat,
                ),
            ),
            (
                "flats, no map",
                geometry(
                    smooth()
                        .with_flat(fresh_flat(0.05, 1.0))
                        .with_flat(fresh_flat(0.02, 1.03)),
                    TransverseProfile::Flat,
                ),
            ),
            (
                "a flat, no map, crowned wheel",
                geometry(
                    smooth().with_flat(fresh_flat(0.05, 1.0)),
                    TransverseProfile::circle(0.5).expect("wheel crown"),
                ),
            ),
            ("smooth wheel", geometry(smooth(), TransverseProfile::Flat)),
        ];
        let third = RADIUS_M / 3.0;
        let grids: Vec<(Vec<f64>, Vec<f64>)> = vec![
            (abscissae(23, -0.04, 0.04, 1), abscissae(7, -5e-3, 5e-3, 2)),
            (abscissae(9, -third, third, 3), abscissae(3, -8e-3, 8e-3, 4)),
            (
                abscissae(6, third - 1e-3, third, 5),
                abscissae(5, -1e-3, 1e-3, 6),
            ),
            (abscissae(1, 0.0, 0.0, 7), abscissae(2, 0.0, 1e-3, 8)),
            (abscissae(0, 0.0, 0.0, 9), abscissae(4, 0.0, 1e-3, 10)),
            (abscissae(13, -0.01, 0.01, 11), Vec::new()),
            // On the map's samples (the first evaluation on a sample row) and between them.
            (
                (0..17).map(|i| i as f64 * 0.125e-3).collect(),
                vec![0.0, 0.25e-3, -3e-3],
            ),
        ];
        let mut checked = 0;
        for (name, g) in &cases {
            for s_c_m in [0.0, 1.0, 1.01, 1.04, c - 0.01, -0.3] {
                for (xs, ys) in &grids {
                    let mut out = vec![f64::NAN; xs.len() * ys.len()];
                    g.sample_grid(s_c_m, xs, ys, &mut out);
                    let reference = reference_grid(g, s_c_m, xs, ys);
                    for (k, (got, want)) in out.iter().zip(&reference).enumerate() {
                        assert_eq!(
                            got.to_bits(),
                            want.to_bits(),
                            "{name}, s_c = {s_c_m} m, point {k} of {}x{}: {got} != {want}",
                            xs.len(),
                            ys.len()
                        );
                        checked += 1;
                    }
                }
            }
        }
        // Every case and grid took part.
        let per_case: usize = grids.iter().map(|(xs, ys)| xs.len() * ys.len()).sum();
        assert_eq!(checked, cases.len() * 6 * per_case);
    }
}
