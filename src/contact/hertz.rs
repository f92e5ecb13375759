//! Hertz's solution for two elastic bodies touching at a point (Johnson, Contact Mechanics,
//! section 4.2; paper eq. 10).
//!
//! The gap between the undeformed bodies near the first point of contact is
//! h = A x^2 + B y^2 with the relative curvatures A = (1/R1x + 1/R2x)/2, B = (1/R1y + 1/R2y)/2.
//! Under a load F the contact area is an ellipse whose major semi-axis lies along the
//! direction of smaller curvature; with k = b/a (minor/major) and e^2 = 1 - k^2 the
//! eccentricity follows from (Johnson eq. 4.39)
//!
//! ```text
//! B/A = [ (a/b)^2 E(e) - K(e) ] / [ K(e) - E(e) ]        (B >= A)
//! ```
//!
//! and (Johnson eqs. 3.69, 4.37–4.40, with 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2)
//!
//! ```text
//! p0 = 3F / (2 pi a b),   delta = p0 b K(e) / E*,   A = p0 b [K(e) - E(e)] / (E* e^2 a^2).
//! ```
//!
//! The complete elliptic integrals are evaluated through Carlson's symmetric forms,
//! K = R_F(0, k^2, 1) and K - E = (e^2/3) R_D(0, k^2, 1) (DLMF 19.25.1), which removes the
//! cancellation of K - E near the circular limit, so
//!
//! ```text
//! B/A = (3 R_F / R_D - 1) / k^2,   a^3 = F R_D / (2 pi E* A),   delta = 3 F R_F / (2 pi a E*).
//! ```
//!
//! Since a grows as F^(1/3) and delta as F^(2/3), F = C_H delta^(3/2).

use super::{ContactError, Material, contact_modulus_pa};
use std::f64::consts::PI;

/// Principal radii of curvature of wheel and rail at the contact point, in m. Positive for a
/// convex surface, negative for a concave one, `f64::INFINITY` for a straight generator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrincipalRadii {
    /// Wheel radius in the rolling plane (x-z): the rolling radius.
    pub wheel_rolling_m: f64,
    /// Wheel transverse profile radius (y-z); infinite for a cylindrical (conical) tread.
    pub wheel_transverse_m: f64,
    /// Rail radius along the rail (x-z); infinite for a straight rail.
    pub rail_longitudinal_m: f64,
    /// Rail crown (transverse profile) radius (y-z).
    pub rail_transverse_m: f64,
}

impl PrincipalRadii {
    /// Relative curvatures (A, B) in 1/m: A = (1/R_wheel,x + 1/R_rail,x)/2 along the rail,
    /// B = (1/R_wheel,y + 1/R_rail,y)/2 across it (Johnson eq. 4.4 for aligned axes).
    pub fn relative_curvatures_per_m(&self) -> (f64, f64) {
        (
            0.5 * (1.0 / self.wheel_rolling_m + 1.0 / self.rail_longitudinal_m),
            0.5 * (1.0 / self.wheel_transverse_m + 1.0 / self.rail_transverse_m),
        )
    }
}

/// Hertz contact of wheel and rail: the force law F = C_H delta^(3/2) and the contact ellipse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzContact {
    /// Hertz constant C_H in N/m^1.5 (paper eq. 10).
    pub c_h_n_per_m1_5: f64,
    /// Contact modulus E* in Pa.
    pub contact_modulus_pa: f64,
    /// Relative curvature A along the rail (x) in 1/m.
    pub curvature_x_per_m: f64,
    /// Relative curvature B across the rail (y) in 1/m.
    pub curvature_y_per_m: f64,
    /// Semi-axis along x per cube root of force, a_x / F^(1/3), in m/N^(1/3).
    semi_axis_x_per_cbrt_n: f64,
    /// Semi-axis along y per cube root of force, a_y / F^(1/3), in m/N^(1/3).
    semi_axis_y_per_cbrt_n: f64,
}

impl HertzContact {
    /// Hertz solution for the given radii and materials. Both relative curvatures must be
    /// finite and positive (the gap must grow in every direction from the contact point).
    pub fn new(
        radii: &PrincipalRadii,
        wheel: &Material,
        rail: &Material,
    ) -> Result<Self, ContactError> {
        for (name, r) in [
            ("wheel_rolling_m", radii.wheel_rolling_m),
            ("wheel_transverse_m", radii.wheel_transverse_m),
            ("rail_longitudinal_m", radii.rail_longitudinal_m),
            ("rail_transverse_m", radii.rail_transverse_m),
        ] {
            if r.is_nan() || r == 0.0 {
                return Err(ContactError::invalid(
                    name,
                    r,
                    "a non-zero radius (infinite for a straight line)",
                ));
            }
        }
        let (a_curv, b_curv) = radii.relative_curvatures_per_m();
        for (name, c) in [
            ("curvature A (along x)", a_curv),
            ("curvature B (across y)", b_curv),
        ] {
            if !(c.is_finite() && c > 0.0) {
                return Err(ContactError::invalid(
                    name,
                    c,
                    "a finite positive relative curvature (non-conforming contact)",
                ));
            }
        }
        let e_star = contact_modulus_pa(wheel, rail);
        let (small, large) = (a_curv.min(b_curv), a_curv.max(b_curv));
        let k = axis_ratio_for_curvature_ratio(large / small)?;
        let (rf, rd) = (carlson_rf(0.0, k * k, 1.0), carlson_rd(0.0, k * k, 1.0));
        // Major semi-axis (along the smaller curvature) per cube root of force.
        let major = (rd / (2.0 * PI * e_star * small)).cbrt();
        // delta = 3 F R_F / (2 pi a E*) = d F^(2/3); F = (delta/d)^(3/2).
        let d = 3.0 * rf / (2.0 * PI * major * e_star);
        let c_h = d.powf(-1.5);
        let (ax, ay) = if a_curv <= b_curv {
            (major, k * major)
        } else {
            (k * major, major)
        };
        Ok(Self {
            c_h_n_per_m1_5: c_h,
            contact_modulus_pa: e_star,
            curvature_x_per_m: a_curv,
            curvature_y_per_m: b_curv,
            semi_axis_x_per_cbrt_n: ax,
            semi_axis_y_per_cbrt_n: ay,
        })
    }

    /// Contact force F = C_H delta^(3/2) for delta > 0, else 0 (paper eq. 10), in N.
    pub fn force_n(&self, approach_m: f64) -> f64 {
        if approach_m > 0.0 {
            self.c_h_n_per_m1_5 * approach_m * approach_m.sqrt()
        } else {
            0.0
        }
    }

    /// Approach delta = (F / C_H)^(2/3) for F > 0, else 0, in m.
    pub fn approach_m(&self, force_n: f64) -> f64 {
        if force_n > 0.0 {
            (force_n / self.c_h_n_per_m1_5).powf(2.0 / 3.0)
        } else {
            0.0
        }
    }

    /// Semi-axes (a along the rolling direction x, b across y) of the contact ellipse, in m;
    /// (0, 0) for F <= 0.
    pub fn semi_axes_m(&self, force_n: f64) -> (f64, f64) {
        if force_n > 0.0 {
            let c = force_n.cbrt();
            (
                self.semi_axis_x_per_cbrt_n * c,
                self.semi_axis_y_per_cbrt_n * c,
            )
        } else {
            (0.0, 0.0)
        }
    }

    /// Peak pressure p0 = 3F / (2 pi a b) in Pa; 0 for F <= 0.
    pub fn peak_pressure_pa(&self, force_n: f64) -> f64 {
        if force_n > 0.0 {
            let (a, b) = self.semi_axes_m(force_n);
            3.0 * force_n / (2.0 * PI * a * b)
        } else {
            0.0
        }
    }

    /// Contact area pi a b in m^2; 0 for F <= 0.
    pub fn area_m2(&self, force_n: f64) -> f64 {
        let (a, b) = self.semi_axes_m(force_n);
        PI * a * b
    }

    /// Linearised stiffness dF/d delta = (3/2) C_H^(2/3) F^(1/3) = 3F / (2 delta) at a load,
    /// in N/m; 0 for F <= 0.
    pub fn stiffness_n_per_m(&self, force_n: f64) -> f64 {
        if force_n > 0.0 {
            1.5 * self.c_h_n_per_m1_5.powf(2.0 / 3.0) * force_n.cbrt()
        } else {
            0.0
        }
    }

    /// Linearised stiffness dF/d delta = (3/2) C_H delta^(1/2) at an approach, in N/m;
    /// 0 for delta <= 0.
    pub fn stiffness_at_approach_n_per_m(&self, approach_m: f64) -> f64 {
        if approach_m > 0.0 {
            1.5 * self.c_h_n_per_m1_5 * approach_m.sqrt()
        } else {
            0.0
        }
    }
}

/// Axis ratio k = b/a in (0, 1] of the contact ellipse for the curvature ratio
/// B/A >= 1: the root of (3 R_F(0,k^2,1) / R_D(0,k^2,1) - 1) / k^2 = B/A, which decreases
/// monotonically from infinity at k = 0 to 1 at k = 1. Bisection on ln k to machine precision.
fn axis_ratio_for_curvature_ratio(ratio: f64) -> Result<f64, ContactError> {
    const MAX_RATIO: f64 = 1e12;
    if !(ratio.is_finite() && (1.0..=MAX_RATIO).contains(&ratio)) {
        return Err(ContactError::invalid(
            "curvature ratio B/A",
            ratio,
            format!("a value in [1, {MAX_RATIO:e}] (ellipse not too elongated)"),
        ));
    }
    let g = |k: f64| {
        let m = k * k;
        (3.0 * carlson_rf(0.0, m, 1.0) / carlson_rd(0.0, m, 1.0) - 1.0) / m
    };
    if ratio == 1.0 {
        return Ok(1.0);
    }
    // g(1e-9) is about 1e17, above MAX_RATIO.
    let (mut lo, mut hi) = (1e-9f64.ln(), 0.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if g(mid.exp()) > ratio {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((0.5 * (lo + hi)).exp())
}

/// Carlson's symmetric elliptic integral R_F(x, y, z) (DLMF 19.16.1), by the duplication
/// theorem with the fifth-order series (Carlson 1995; relative error below 1e-16 with the
/// tolerance used here). At most one argument may be zero.
pub fn carlson_rf(x: f64, y: f64, z: f64) -> f64 {
    const TOL: f64 = 1e-3;
    let (mut x, mut y, mut z) = (x, y, z);
    loop {
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let lambda = sx * (sy + sz) + sy * sz;
        x = 0.25 * (x + lambda);
        y = 0.25 * (y + lambda);
        z = 0.25 * (z + lambda);
        let ave = (x + y + z) / 3.0;
        let (dx, dy, dz) = ((ave - x) / ave, (ave - y) / ave, (ave - z) / ave);
        if dx.abs().max(dy.abs()).max(dz.abs()) <= TOL {
            let e2 = dx * dy - dz * dz;
            let e3 = dx * dy * dz;
            return (1.0 + (e2 / 24.0 - 0.1 - 3.0 / 44.0 * e3) * e2 + e3 / 14.0) / ave.sqrt();
        }
    }
}

/// Carlson's symmetric elliptic integral of the second kind R_D(x, y, z) (DLMF 19.16.5), by
/// the duplication theorem with the fifth-order series (Carlson 1995). x, y >= 0, not both
/// zero; z > 0.
pub fn carlson_rd(x: f64, y: f64, z: f64) -> f64 {
    const TOL: f64 = 1e-3;
    const C1: f64 = 3.0 / 14.0;
    const C2: f64 = 1.0 / 6.0;
    const C3: f64 = 9.0 / 22.0;
    const C4: f64 = 3.0 / 26.0;
    const C5: f64 = 0.25 * C3;
    const C6: f64 = 1.5 * C4;
    let (mut x, mut y, mut z) = (x, y, z);
    let (mut sum, mut fac) = (0.0, 1.0);
    loop {
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let lambda = sx * (sy + sz) + sy * sz;
        sum += fac / (sz * (z + lambda));
        fac *= 0.25;
        x = 0.25 * (x + lambda);
        y = 0.25 * (y + lambda);
        z = 0.25 * (z + lambda);
        let ave = 0.2 * (x + y + 3.0 * z);
        let (dx, dy, dz) = ((ave - x) / ave, (ave - y) / ave, (ave - z) / ave);
        if dx.abs().max(dy.abs()).max(dz.abs()) <= TOL {
            let ea = dx * dy;
            let eb = dz * dz;
            let ec = ea - eb;
            let ed = ea - 6.0 * eb;
            let ee = ed + ec + ec;
            let series = 1.0
                + ed * (-C1 + C5 * ed - C6 * dz * ee)
                + dz * (C2 * ee + dz * (-C3 * ec + dz * C4 * ea));
            return 3.0 * sum + fac * series / (ave * ave.sqrt());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steel() -> Material {
        Material::new(210.0e9, 0.3).unwrap()
    }

    fn paper_case() -> HertzContact {
        let radii = PrincipalRadii {
            wheel_rolling_m: 0.46,
            wheel_transverse_m: f64::INFINITY,
            rail_longitudinal_m: f64::INFINITY,
            rail_transverse_m: 0.30,
        };
        HertzContact::new(&radii, &steel(), &steel()).unwrap()
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// Complete elliptic integrals K(m), E(m) (parameter m = e^2) against tabulated values
    /// (Abramowitz & Stegun table 17.1, 15+ digits): K = R_F(0, 1-m, 1),
    /// E = R_F - (m/3) R_D(0, 1-m, 1). Tolerance 1e-14: the duplication series is accurate to
    /// about 1e-16, leaving room for rounding.
    #[test]
    fn carlson_forms_give_tabulated_elliptic_integrals() {
        let cases = [
            (0.5, 1.854_074_677_301_372, 1.350_643_881_047_675),
            (0.9, 2.578_092_113_348_173, 1.104_774_732_704_073),
            (0.1, 1.612_441_348_720_219, 1.530_757_636_897_763),
        ];
        for (m, k_ref, e_ref) in cases {
            let kp2 = 1.0 - m;
            let k = carlson_rf(0.0, kp2, 1.0);
            let e = k - m / 3.0 * carlson_rd(0.0, kp2, 1.0);
            assert!(rel(k, k_ref) < 1e-14, "K({m}) = {k}");
            assert!(rel(e, e_ref) < 1e-14, "E({m}) = {e}");
        }
        // R_F(0,1,1) = pi/2 and R_D(0,1,1) = 3 pi / 4 (the circle).
        assert!(rel(carlson_rf(0.0, 1.0, 1.0), PI / 2.0) < 1e-15);
        assert!(rel(carlson_rd(0.0, 1.0, 1.0), 0.75 * PI) < 1e-15);
    }

    /// Reference values of the elliptic Hertz solution (Johnson, Contact Mechanics, section
    /// 4.2; docs/physics.md, section 4.1) for R_wheel 0.46 m, crown 0.30 m, steel, 33 kN,
    /// given to 3 significant figures: each within 0.1 %, which covers that rounding.
    #[test]
    fn paper_case_matches_reference_values() {
        let h = paper_case();
        let f = 33.0e3;
        let (a, b) = h.semi_axes_m(f);
        eprintln!(
            "C_H {:.5e} N/m^1.5, delta {:.2} um, a x b {:.3} x {:.3} mm, p0 {:.1} MPa, k {:.4e} N/m",
            h.c_h_n_per_m1_5,
            1e6 * h.approach_m(f),
            1e3 * a,
            1e3 * b,
            1e-6 * h.peak_pressure_pa(f),
            h.stiffness_n_per_m(f)
        );
        assert!(
            rel(h.c_h_n_per_m1_5, 9.41e10) < 1e-3,
            "C_H {}",
            h.c_h_n_per_m1_5
        );
        assert!(
            rel(h.approach_m(f), 49.7e-6) < 1e-3,
            "delta {}",
            h.approach_m(f)
        );
        assert!(rel(a, 4.95e-3) < 1e-3, "a {a}");
        assert!(rel(b, 3.72e-3) < 1e-3, "b {b}");
        assert!(
            rel(h.peak_pressure_pa(f), 855e6) < 1e-3,
            "p0 {}",
            h.peak_pressure_pa(f)
        );
        assert!(
            rel(h.stiffness_n_per_m(f), 9.96e8) < 1e-3,
            "k {}",
            h.stiffness_n_per_m(f)
        );
    }

    /// Circular limit against the closed-form sphere-on-plane formulas (Johnson eq. 4.22–4.23)
    /// a = (3 F R / (4 E*))^(1/3), delta = a^2 / R, p0 = 3 F / (2 pi a^2): equal curvatures
    /// give them to rounding (1e-12); a curvature ratio 1 + 1e-8 stays within 1e-7 of them
    /// (the solution depends smoothly on the ratio, no cancellation near the limit).
    #[test]
    fn circular_limit_matches_sphere_formulas() {
        let r = 0.46;
        let e_star = contact_modulus_pa(&steel(), &steel());
        let f = 33.0e3;
        let a_ref = (3.0 * f * r / (4.0 * e_star)).cbrt();
        let delta_ref = a_ref * a_ref / r;
        let p0_ref = 3.0 * f / (2.0 * PI * a_ref * a_ref);
        for (transverse, tol) in [(r, 1e-12), (r * (1.0 + 1e-8), 1e-7)] {
            let radii = PrincipalRadii {
                wheel_rolling_m: r,
                wheel_transverse_m: transverse,
                rail_longitudinal_m: f64::INFINITY,
                rail_transverse_m: f64::INFINITY,
            };
            let h = HertzContact::new(&radii, &steel(), &steel()).unwrap();
            let (a, b) = h.semi_axes_m(f);
            assert!(
                rel(a, a_ref) < tol && rel(b, a_ref) < tol,
                "{a} {b} vs {a_ref}"
            );
            assert!(rel(h.approach_m(f), delta_ref) < tol);
            assert!(rel(h.force_n(delta_ref), f) < 1.5 * tol);
            assert!(rel(h.peak_pressure_pa(f), p0_ref) < tol);
        }
    }

    /// The ellipse satisfies Johnson's eq. 4.39 written with K and E directly (not the Carlson
    /// ratio used by the solver), and the major axis follows the smaller curvature: swapping
    /// the wheel's rolling radius and the rail crown radius swaps the semi-axes exactly.
    #[test]
    fn ellipse_satisfies_curvature_ratio_and_orientation() {
        let h = paper_case();
        let (a, b) = h.semi_axes_m(1.0e4);
        assert!(a > b);
        let m = 1.0 - (b / a).powi(2);
        let k = carlson_rf(0.0, 1.0 - m, 1.0);
        let e = k - m / 3.0 * carlson_rd(0.0, 1.0 - m, 1.0);
        let ratio = ((a / b).powi(2) * e - k) / (k - e);
        assert!(rel(ratio, h.curvature_y_per_m / h.curvature_x_per_m) < 1e-9);
        let swapped = PrincipalRadii {
            wheel_rolling_m: 0.30,
            wheel_transverse_m: f64::INFINITY,
            rail_longitudinal_m: f64::INFINITY,
            rail_transverse_m: 0.46,
        };
        let hs = HertzContact::new(&swapped, &steel(), &steel()).unwrap();
        let (as_, bs) = hs.semi_axes_m(1.0e4);
        assert!(rel(as_, b) < 1e-12 && rel(bs, a) < 1e-12);
        assert!(rel(hs.c_h_n_per_m1_5, h.c_h_n_per_m1_5) < 1e-12);
    }

    /// Force law and its inverse, and the stiffness equals the central-difference derivative
    /// of the force law (step 1e-4 delta: truncation error ~ (1e-4)^2 / 8, so 1e-7).
    #[test]
    fn force_law_inverse_and_stiffness() {
        let h = paper_case();
        for f in [1.0e2, 1.0e4, 33.0e3, 2.0e5] {
            let d = h.approach_m(f);
            assert!(rel(h.force_n(d), f) < 1e-13);
            let step = 1e-4 * d;
            let numeric = (h.force_n(d + step) - h.force_n(d - step)) / (2.0 * step);
            assert!(rel(h.stiffness_n_per_m(f), numeric) < 1e-7);
            assert!(rel(h.stiffness_at_approach_n_per_m(d), numeric) < 1e-7);
            assert!(rel(h.area_m2(f), PI * h.semi_axes_m(f).0 * h.semi_axes_m(f).1) < 1e-15);
        }
        assert_eq!(h.force_n(-1e-6), 0.0);
        assert_eq!(h.force_n(0.0), 0.0);
        assert_eq!(h.approach_m(-5.0), 0.0);
        assert_eq!(h.semi_axes_m(0.0), (0.0, 0.0));
        assert_eq!(h.peak_pressure_pa(-1.0), 0.0);
    }

    /// Two different materials: only E* enters, so a wheel of E1, nu1 on a rail of E2, nu2
    /// gives the same C_H as two equal bodies with E = 2 E* (1 - nu^2) (any nu).
    #[test]
    fn different_materials_enter_through_contact_modulus() {
        let radii = PrincipalRadii {
            wheel_rolling_m: 0.46,
            wheel_transverse_m: f64::INFINITY,
            rail_longitudinal_m: f64::INFINITY,
            rail_transverse_m: 0.30,
        };
        let w = Material::new(200.0e9, 0.28).unwrap();
        let r = Material::new(70.0e9, 0.33).unwrap();
        let e_star = contact_modulus_pa(&w, &r);
        let eq = Material::new(2.0 * e_star * (1.0 - 0.09), 0.3).unwrap();
        let h1 = HertzContact::new(&radii, &w, &r).unwrap();
        let h2 = HertzContact::new(&radii, &eq, &eq).unwrap();
        assert!(rel(h1.c_h_n_per_m1_5, h2.c_h_n_per_m1_5) < 1e-14);
    }

    #[test]
    fn conforming_or_bad_radii_are_refused() {
        let mut radii = PrincipalRadii {
            wheel_rolling_m: 0.46,
            wheel_transverse_m: -0.29,
            rail_longitudinal_m: f64::INFINITY,
            rail_transverse_m: 0.30,
        };
        let err = HertzContact::new(&radii, &steel(), &steel()).unwrap_err();
        assert!(err.to_string().contains("curvature B"), "{err}");
        radii.wheel_transverse_m = 0.0;
        let err = HertzContact::new(&radii, &steel(), &steel()).unwrap_err();
        assert!(err.to_string().contains("wheel_transverse_m"), "{err}");
        assert!(Material::new(210e9, 0.5).is_err());
        assert!(Material::new(-1.0, 0.3).is_err());
    }
}
