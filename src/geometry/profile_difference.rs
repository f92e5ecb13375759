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
//! height above the rail top is R - sqrt(rho^2 - x^2). This keeps the exact circle R - sqrt(R^2 - x^2) and measures r radially, as a map is measured;
//! it differs from the simpler s = s_c + x, r taken vertically, by O(x^3/R^2) in s and
//! O(x r'/R) in height. The rail: h gains p_rail(y) (the crown circle, exact).
//!
//! [`RotatedWheel`] presents the wheel at one rotation to the contact solver.

use super::GeometryError;
use super::flat::{Flat, FreshFlat, RoundedFlat};
use super::line::RoughnessLine;
use super::measured::LineWeights;
use super::profile::TransverseProfile;
use super::surface::WheelSurface;
use crate::contact::ProfileDifference;

/// A contact-plane abscissa x with the y-independent parts of the polar-angle solution.
struct Abscissa {
    x: f64,
    /// x / R.
    a: f64,
    /// asin(x / R): the polar angle on the nominal circle.
    theta0: f64,
    /// 1 / sqrt(1 - a^2).
    inv_cos: f64,
}

impl Abscissa {
    /// asin(x / rho) = asin(a + e) with a = x/R, e = x/rho - x/R (|e| ~ x |r| / R^2), to
    /// second order in e (the third-order term is ~1e-15 rad).
    #[inline]
    fn next_angle(&self, rho: f64) -> f64 {
        let e = self.x / rho - self.a;
        self.theta0 + e * self.inv_cos * (1.0 + 0.5 * self.a * e * self.inv_cos * self.inv_cos)
    }

    /// Height R - sqrt(rho^2 - x^2) of the surface point, from rho0 = rho(theta0) and
    /// rho1 = rho(theta1): a second step takes rho(theta2) on the secant through theta0 and
    /// theta1 (exact where the surface is linear in s there, as a map is between samples).
    #[inline]
    fn height(&self, radius: f64, rho0: f64, theta1: f64, rho1: f64) -> f64 {
        let theta2 = self.next_angle(rho1);
        let rho = if theta1 != self.theta0 {
            rho1 + (rho1 - rho0) * (theta2 - theta1) / (theta1 - self.theta0)
        } else {
            rho1
        };
        // R - sqrt(rho^2 - x^2) = (R^2 - rho^2 + x^2) / (R + sqrt(rho^2 - x^2)), no cancellation.
        let root = (rho * rho - self.x * self.x).sqrt();
        ((radius - rho) * (radius + rho) + self.x * self.x) / (radius + root)
    }

    fn new(x: f64, radius: f64) -> Self {
        let a = x / radius;
        Self {
            x,
            a,
            theta0: a.asin(),
            inv_cos: 1.0 / (1.0 - a * a).sqrt(),
        }
    }
}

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
    /// second evaluation reuses them when it stays in the same interval. Panics if `out` has
    /// the wrong length.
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
        if let [map] = maps {
            // One map (the usual case): the same arithmetic without the loops over maps, and
            // the two rows of the first evaluation's arc interval reused by the second.
            for (iy, &y) in ys.iter().enumerate() {
                let lw = map.line_weights(self.running_line_y_m + y);
                let base = r - self.wheel_profile.height_m(y);
                let rail = self.rail_profile.height_m(y);
                let row = &mut out[iy * xs.len()..(iy + 1) * xs.len()];
                for (((o, x), a), &f0) in row.iter_mut().zip(&abscissae).zip(&arcs).zip(&flats0) {
                    let interval = a.interval().map(|(i0, i1, w)| {
                        let (va, vb) = map.row_pair(i0, i1, lw);
                        (va, vb, w)
                    });
                    let lerp = |va: f64, vb: f64, w: f64| {
                        if w == 0.0 {
                            va
                        } else {
                            (1.0 - w) * va + w * vb
                        }
                    };
                    let v0 = match interval {
                        Some((va, vb, w)) => lerp(va, vb, w),
                        None => map.value_at(*a, lw),
                    };
                    let rho0 = base + (f0 + v0);
                    let theta1 = x.next_angle(rho0);
                    let ds = r * (theta1 - x.theta0);
                    let s1 = s_c_m + r * theta1;
                    let f1 = if has_flats {
                        self.surface.flats_deviation_m(s1)
                    } else {
                        0.0
                    };
                    let v1 = match (interval, a.shifted_weight(ds)) {
                        (Some((va, vb, _)), Some(w1)) => lerp(va, vb, w1),
                        _ => map.value_with(s1, lw),
                    };
                    *o = x.height(r, rho0, theta1, base + (f1 + v1)) + rail;
                }
            }
            return;
        }
        for (iy, &y) in ys.iter().enumerate() {
            let lws = self.surface.line_weights(self.running_line_y_m + y);
            let base = r - self.wheel_profile.height_m(y);
            let rail = self.rail_profile.height_m(y);
            let row = &mut out[iy * xs.len()..(iy + 1) * xs.len()];
            for (ix, (o, x)) in row.iter_mut().zip(&abscissae).enumerate() {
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
