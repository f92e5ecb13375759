//! Analytic profile differences of a cylindrical wheel (optionally with one theoretical flat)
//! on a straight rail with a circular crown: the command's geometry until the geometry module
//! provides measured surfaces, and the test shapes of the solvers.
//!
//! Smooth wheel (exact circles): h = R - sqrt(R^2 - x^2) + Rc - sqrt(Rc^2 - y^2).
//! Fresh flat of chord L (half angle theta0 = asin(L / 2R)) rotated by phi from "flat centre
//! at the bottom" (issue 3): the wheel's lower surface is the higher of the circle and the
//! chord, h_x = max(R - sqrt(R^2 - x^2), R - R cos(theta0)/cos(phi) + x tan(phi)); phi > 0
//! moves the flat towards negative x (phi = theta0 puts its edge at the bottom).
//! Rounded flat r(s) = -(d/2)(1 + cos(2 pi s / L_r)), |s| <= L_r/2: to first order in r/R,
//! h_x = R - sqrt(R^2 - x^2) - r(R asin(x/R) + R phi) (the radial deviation taken vertical).

use super::{ContactError, ProfileDifference};
use crate::scenario::{FlatConfig, FlatShape};

/// A theoretical flat on the wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AnalyticFlat {
    /// A fresh flat: chord length in m.
    Fresh {
        /// Chord length L in m.
        length_m: f64,
    },
    /// A rounded flat: arc length and depth in m.
    Rounded {
        /// Arc length L_r in m.
        length_m: f64,
        /// Depth d in m.
        depth_m: f64,
    },
}

impl AnalyticFlat {
    /// The flat of a scenario entry (a rounded flat's depth 0 takes d = L_r^2 / (16 R)).
    pub fn from_config(flat: &FlatConfig, wheel_radius_m: f64) -> Self {
        match flat.shape {
            FlatShape::Fresh => Self::Fresh {
                length_m: flat.length_m,
            },
            FlatShape::Rounded => Self::Rounded {
                length_m: flat.length_m,
                depth_m: if flat.depth_m > 0.0 {
                    flat.depth_m
                } else {
                    flat.length_m.powi(2) / (16.0 * wheel_radius_m)
                },
            },
        }
    }
}

/// Profile difference of a cylindrical wheel of radius R (with an optional flat rotated by
/// `angle_rad`) on a rail with crown radius Rc (module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalyticProfile {
    wheel_radius_m: f64,
    crown_radius_m: f64,
    flat: Option<AnalyticFlat>,
    angle_rad: f64,
}

impl AnalyticProfile {
    /// The profile; the radii must be positive, the flat shorter than the wheel radius, and
    /// |angle| below pi/4.
    pub fn new(
        wheel_radius_m: f64,
        crown_radius_m: f64,
        flat: Option<AnalyticFlat>,
        angle_rad: f64,
    ) -> Result<Self, ContactError> {
        if !(wheel_radius_m.is_finite() && wheel_radius_m > 0.0) {
            return Err(ContactError::invalid(
                "wheel_radius_m",
                wheel_radius_m,
                "> 0",
            ));
        }
        if !(crown_radius_m.is_finite() && crown_radius_m > 0.0) {
            return Err(ContactError::invalid(
                "rail_crown_radius_m",
                crown_radius_m,
                "> 0",
            ));
        }
        if !(angle_rad.is_finite() && angle_rad.abs() < std::f64::consts::FRAC_PI_4) {
            return Err(ContactError::invalid(
                "wheel angle (rad)",
                angle_rad,
                "|angle| < pi/4",
            ));
        }
        if let Some(AnalyticFlat::Fresh { length_m } | AnalyticFlat::Rounded { length_m, .. }) =
            flat
            && !(length_m > 0.0 && length_m < wheel_radius_m)
        {
            return Err(ContactError::invalid(
                "flat length_m",
                length_m,
                "0 < length < wheel radius",
            ));
        }
        Ok(Self {
            wheel_radius_m,
            crown_radius_m,
            flat,
            angle_rad,
        })
    }

    /// The longitudinal part h_x(x) in m.
    fn h_x(&self, x: f64) -> f64 {
        let r = self.wheel_radius_m;
        let x = x.clamp(-r, r);
        let circle = r - (r * r - x * x).sqrt();
        match self.flat {
            None => circle,
            Some(AnalyticFlat::Fresh { length_m }) => {
                let theta0 = (0.5 * length_m / r).asin();
                let chord = r - r * theta0.cos() / self.angle_rad.cos() + x * self.angle_rad.tan();
                circle.max(chord)
            }
            Some(AnalyticFlat::Rounded { length_m, depth_m }) => {
                let s = r * (x / r).asin() + r * self.angle_rad;
                let dev = if s.abs() <= 0.5 * length_m {
                    -0.5 * depth_m * (1.0 + (2.0 * std::f64::consts::PI * s / length_m).cos())
                } else {
                    0.0
                };
                circle - dev
            }
        }
    }

    /// The transverse part h_y(y) in m (the crown circle).
    fn h_y(&self, y: f64) -> f64 {
        let rc = self.crown_radius_m;
        let y = y.clamp(-rc, rc);
        rc - (rc * rc - y * y).sqrt()
    }
}

impl ProfileDifference for AnalyticProfile {
    fn h_m(&self, x_m: f64, y_m: f64) -> f64 {
        self.h_x(x_m) + self.h_y(y_m)
    }

    fn sample_grid(&self, xs: &[f64], ys: &[f64], out: &mut [f64]) {
        let hx: Vec<f64> = xs.iter().map(|&x| self.h_x(x)).collect();
        for (iy, &y) in ys.iter().enumerate() {
            let hy = self.h_y(y);
            for (o, h) in out[iy * xs.len()..(iy + 1) * xs.len()].iter_mut().zip(&hx) {
                *o = h + hy;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fresh flat's depth at phi = 0 is R - sqrt(R^2 - L^2/4) (0.68 mm for 50 mm on
    /// 0.46 m, DESIGN.md section 6), flat over |x| < L/2; at phi = theta0 its edge touches at
    /// x = 0 (h = 0); rounded flat with d = 0 takes L^2/(16 R).
    #[test]
    fn flat_geometry() {
        let r = 0.46;
        let fresh = Some(AnalyticFlat::Fresh { length_m: 0.05 });
        let p = AnalyticProfile::new(r, 0.3, fresh, 0.0).unwrap();
        let d = r - (r * r - 0.025f64.powi(2)).sqrt();
        assert!((p.h_m(0.0, 0.0) - d).abs() < 1e-15);
        assert!((p.h_m(0.02, 0.0) - d).abs() < 1e-15);
        assert!((d - 0.68e-3).abs() < 0.005e-3);
        let theta0 = (0.025f64 / r).asin();
        let edge = AnalyticProfile::new(r, 0.3, fresh, theta0).unwrap();
        assert!(edge.h_m(0.0, 0.0).abs() < 1e-15);
        assert!(edge.h_m(-1e-3, 0.0) > 0.0 && edge.h_m(1e-3, 0.0) > 0.0);
        let cfg = FlatConfig {
            shape: FlatShape::Rounded,
            length_m: 0.08,
            depth_m: 0.0,
            centre_arc_m: 0.0,
        };
        let rounded = AnalyticFlat::from_config(&cfg, r);
        assert_eq!(
            rounded,
            AnalyticFlat::Rounded {
                length_m: 0.08,
                depth_m: 0.08 * 0.08 / (16.0 * r)
            }
        );
        let pr = AnalyticProfile::new(r, 0.3, Some(rounded), 0.0).unwrap();
        assert!((pr.h_m(0.0, 0.0) - 0.08 * 0.08 / (16.0 * r)).abs() < 1e-15);
    }
}
