//! Profile difference h(x, y) (docs/physics.md, section 3.5): the exact fresh-flat formula at
//! several rotation angles, the smooth bodies' exact circles, symmetry, and the grid sampler
//! against the point version.

use railimpact::contact::ProfileDifference;
use railimpact::geometry::{ContactGeometry, RotatedWheel};

const R: f64 = 0.46;
const RC: f64 = 0.30;

fn grid() -> (Vec<f64>, Vec<f64>) {
    let xs = (-30..=30).map(|i| i as f64 * 0.5e-3).collect();
    let ys = (-8..=8).map(|i| i as f64 * 0.5e-3).collect();
    (xs, ys)
}

#[test]
fn smooth_bodies_give_the_two_exact_circles() {
    // A flat far from the contact point leaves the smooth geometry: h(0,0) = 0 and
    // h = R - sqrt(R^2 - x^2) + Rc - sqrt(Rc^2 - y^2) to rounding.
    let g = ContactGeometry::with_fresh_flat(R, 0.05, 1.0, RC).unwrap();
    let (xs, ys) = grid();
    assert_eq!(g.h_m(0.0, 0.0, 0.0), 0.0);
    for &x in &xs {
        for &y in &ys {
            let exact = R - (R * R - x * x).sqrt() + RC - (RC * RC - y * y).sqrt();
            assert!((g.h_m(0.0, x, y) - exact).abs() < 1e-15);
        }
    }
}

#[test]
fn fresh_flat_at_rotation_phi_matches_the_chord_formula() {
    let l = 0.05;
    let centre = 1.0;
    let g = ContactGeometry::with_fresh_flat(R, l, centre, RC).unwrap();
    let theta0 = (l / (2.0 * R)).asin();
    let (xs, ys) = grid();
    let mut out = vec![0.0; xs.len() * ys.len()];
    let mut worst = 0.0f64;
    for phi in [0.0, 0.01, -0.02, 0.04, -0.05, 0.07] {
        // Flat centre at polar angle phi (towards +x) from the bottom: the wheel point at the
        // nominal contact point is at arc s_c = centre - R phi.
        let s_c = centre - R * phi;
        g.sample_grid(s_c, &xs, &ys, &mut out);
        for (iy, &y) in ys.iter().enumerate() {
            for (ix, &x) in xs.iter().enumerate() {
                let circle = R - (R * R - x * x).sqrt();
                let chord = R - R * theta0.cos() / phi.cos() + x * phi.tan();
                let rail = RC - (RC * RC - y * y).sqrt();
                let exact = circle.max(chord) + rail;
                let h = out[iy * xs.len() + ix];
                worst = worst.max((h - exact).abs());
                // Tolerance 1e-11 m: the fixed-point plus secant solution for the polar angle
                // of the surface point leaves < 1e-12 m here (one step alone: ~2e-9 m).
                assert!(
                    (h - exact).abs() < 1e-11,
                    "phi={phi} x={x} y={y}: h={h} exact={exact}"
                );
                // Grid and point versions: the same arithmetic up to rounding.
                assert!(
                    (h - g.h_m(s_c, x, y)).abs() < 1e-17,
                    "grid and point differ"
                );
            }
        }
    }
    eprintln!("rotated fresh flat vs chord formula: {worst:.1e} m");
}

#[test]
fn symmetric_inputs_give_symmetric_h() {
    // A rounded flat centred at the contact point, cylindrical wheel, crowned rail: h is even
    // in x and in y (to rounding of the arc positions, ~1e-16 m times the slope).
    let centre = 1.2;
    let g = ContactGeometry::with_rounded_flat(R, 0.08, 0.4e-3, centre, RC).unwrap();
    let (xs, ys) = grid();
    for &x in &xs {
        for &y in &ys {
            let h = g.h_m(centre, x, y);
            assert!(h >= 0.0, "h = {h} < 0 at x={x}, y={y}");
            assert!((h - g.h_m(centre, -x, y)).abs() < 1e-15);
            assert_eq!(h, g.h_m(centre, x, -y));
        }
    }
    // With the wheel centre at its nominal height the flat's bottom is its depth above the
    // rail: h(0, 0) = d exactly (the radial and vertical directions coincide at x = 0).
    assert!((g.h_m(centre, 0.0, 0.0) - 0.4e-3).abs() < 1e-15);
}

#[test]
fn grid_sampler_equals_point_version_on_the_measured_map() {
    // The default scenario (synthetic measured map): the grid shares arc intervals across
    // rows and reuses them for the second evaluation; it must equal the point version up to
    // rounding and the snap to a sample within 1e-9 of a step that makes the map exact at
    // its samples: 1e-9 x the change over one 1 mm step (< 1e-4 m) = 1e-13 m.
    let g = ContactGeometry::from_scenario(&railimpact::Scenario::default()).unwrap();
    let (xs, ys) = grid();
    let mut out = vec![0.0; xs.len() * ys.len()];
    for offset in [-0.03, -0.011, 0.0, 0.0004, 0.02, 1.0] {
        let s_c = g.flat_centre_arc_m() + offset;
        g.sample_grid(s_c, &xs, &ys, &mut out);
        for (iy, &y) in ys.iter().enumerate() {
            for (ix, &x) in xs.iter().enumerate() {
                let d = out[iy * xs.len() + ix] - g.h_m(s_c, x, y);
                assert!(d.abs() < 1e-13, "offset {offset}, x={x}, y={y}: {d}");
            }
        }
    }
}

#[test]
fn flat_centre_is_the_deepest_point_of_the_running_line() {
    // Smooth bottoms (curvature ~1/R) refined by a parabola through three samples: exact for
    // a quadratic bottom, here to ~ds^2 r'''/r'' ~ 1e-9 m, off the 0.25 mm sampling grid.
    for centre in [0.5, 1.23456, 2.8] {
        let g = ContactGeometry::with_fresh_flat(R, 0.05, centre, RC).unwrap();
        assert!(
            (g.flat_centre_arc_m() - centre).abs() < 1e-7,
            "{}",
            g.flat_centre_arc_m()
        );
        let g = ContactGeometry::with_rounded_flat(R, 0.08, 0.3e-3, centre, RC).unwrap();
        assert!(
            (g.flat_centre_arc_m() - centre).abs() < 1e-7,
            "{}",
            g.flat_centre_arc_m()
        );
    }
}

#[test]
fn rotated_wheel_turns_in_the_rolling_sense() {
    // `RotatedWheel::from_flat_angle(phi)`: s_c = flat centre + R phi, the flat carried
    // towards -x. Its h is the rotated fresh flat's formula (docs/physics.md, section 3.5) with the formula's angle = -phi (1e-11 m,
    // as above; the located flat centre is within 6e-12 m of the true one), and the adapter's
    // grid equals the geometry's own sampler.
    let l = 0.05;
    let g = ContactGeometry::with_fresh_flat(R, l, 1.0, RC).unwrap();
    let theta0 = (l / (2.0 * R)).asin();
    let (xs, ys) = grid();
    let mut out = vec![0.0; xs.len() * ys.len()];
    let mut direct = vec![0.0; xs.len() * ys.len()];
    for phi in [0.0, 0.02, -0.03, theta0, -theta0, 0.07] {
        let wheel = RotatedWheel::from_flat_angle(&g, phi);
        assert!((wheel.s_c_m - (1.0 + R * phi)).abs() < 1e-11);
        wheel.sample_grid(&xs, &ys, &mut out);
        g.sample_grid(wheel.s_c_m, &xs, &ys, &mut direct);
        assert_eq!(out, direct);
        for (iy, &y) in ys.iter().enumerate() {
            for (ix, &x) in xs.iter().enumerate() {
                let circle = R - (R * R - x * x).sqrt();
                let chord = R - R * theta0.cos() / phi.cos() - x * phi.tan();
                let exact = circle.max(chord) + RC - (RC * RC - y * y).sqrt();
                let h = out[iy * xs.len() + ix];
                assert!((h - exact).abs() < 1e-11, "phi={phi} x={x} y={y}");
                assert!((h - wheel.h_m(x, y)).abs() < 1e-17, "grid and point differ");
            }
        }
    }
    // At phi = theta0 the flat spans x in [-L cos(theta0), 0]: it has left the circle behind
    // the contact point (h above the circle at x = -L/2) and not ahead (the circle at +L/2),
    // and its leading edge touches at x = 0.
    let wheel = RotatedWheel::from_flat_angle(&g, theta0);
    let circle = |x: f64| R - (R * R - x * x).sqrt();
    assert!(wheel.h_m(-0.5 * l, 0.0) - circle(0.5 * l) > 0.3e-3);
    assert!((wheel.h_m(0.5 * l, 0.0) - circle(0.5 * l)).abs() < 1e-11);
    assert!(wheel.h_m(0.0, 0.0).abs() < 1e-11);
}
