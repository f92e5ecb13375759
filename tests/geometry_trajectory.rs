//! Curvature processing (docs/physics.md, section 3.6): fresh and rounded flats against their
//! analytic trajectories, a brute-force envelope, the second-order shallow-flat result and
//! the bridging threshold.

use railimpact::geometry::flat::{FreshFlat, RoundedFlat};
use railimpact::geometry::trajectory::{trajectory, trajectory_with_contact};
use railimpact::geometry::{Flat, RoughnessLine, WheelSurface};
use std::f64::consts::PI;

const R: f64 = 0.46;
const DS: f64 = 0.25e-3;

/// Number of samples with spacing DS around the wheel (the spacing is then C/n <= DS).
fn samples() -> usize {
    (2.0 * PI * R / DS).ceil() as usize
}

fn line_of(flat: Flat) -> RoughnessLine {
    WheelSurface::smooth(R)
        .unwrap()
        .with_flat(flat)
        .line(0.0, samples())
}

#[test]
fn fresh_flat_trajectory_is_the_rocking_parabola() {
    let n = samples();
    let ds = 2.0 * PI * R / n as f64;
    let l = 0.05;
    // Flat centre on a sample (index 4000) so the kink test below uses exact sample offsets.
    let centre = 4000.0 * ds;
    let line = line_of(Flat::Fresh(FreshFlat::new(l, R, centre).unwrap()));
    let z = trajectory(&line, R).unwrap();
    // Tolerance: the linear interpolant cuts the chord's end kinks (slope jump L/2R) by at
    // most (L/2R) ds / 4 = 3.4 um for ds = 0.25 mm, plus the parabolic approximation of the
    // exact chord, O(L^4 / R^3) = 0.5 um.
    let tol = l / (2.0 * R) * ds / 4.0 + l.powi(4) / (128.0 * R.powi(3));
    let mut worst: f64 = 0.0;
    for i in 3000..5000 {
        let x = i as f64 * ds - centre;
        let exact = if x.abs() < l / 2.0 {
            -(l / 2.0 - x.abs()).powi(2) / (2.0 * R)
        } else {
            0.0
        };
        worst = worst.max((z.values_m()[i] - exact).abs());
    }
    eprintln!("fresh flat trajectory: max error {worst:.3e} m (bound {tol:.3e} m)");
    assert!(worst < tol, "max error {worst} m > {tol} m");
    // Depth at the middle: the whole depth R - sqrt(R^2 - L^2/4) (the chord lies on the rail).
    let depth = R - (R * R - l * l / 4.0).sqrt();
    assert!((z.values_m()[4000] + depth).abs() < tol);
    // Slope jump at the middle: each branch extrapolated to x = 0 from samples at h, 2h, 3h
    // (exact for the quadratic branches; the middle sample itself is not used because the
    // exact chord's curvature cos(theta_0)/R < 1/R rounds the kink over a few um). The jump
    // is 2 asin(L/2R) = L/R (1 + O((L/R)^2)) = L/R + 0.05 %.
    let h = 8;
    let zs = |k: i64| z.values_m()[(4000 + k) as usize];
    let hh = 2.0 * h as f64 * ds;
    let right = (-5.0 * zs(h) + 8.0 * zs(2 * h) - 3.0 * zs(3 * h)) / hh;
    let left = -(-5.0 * zs(-h) + 8.0 * zs(-2 * h) - 3.0 * zs(-3 * h)) / hh;
    let jump = right - left;
    eprintln!(
        "slope jump vs L/R: {:+.3} %",
        100.0 * (jump / (l / R) - 1.0)
    );
    assert!(
        (jump - l / R).abs() < 2e-3 * l / R,
        "slope jump {jump} vs L/R = {}",
        l / R
    );
}

/// Brute-force envelope: the exact flat shape on a grid 10x finer than the line, searched
/// over +-0.3 m (the whole region where the circle can matter).
fn brute_force(flat: &RoundedFlat, x0: f64) -> f64 {
    let step = DS / 10.0;
    let k = (0.3 / step) as i64;
    (-k..=k)
        .map(|j| {
            let u = j as f64 * step;
            flat.deviation_m(x0 + u) + (R * R - u * u).sqrt() - R
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn rounded_flat_trajectory_matches_brute_force_and_stays_above_the_profile() {
    let n = samples();
    let ds = 2.0 * PI * R / n as f64;
    for (l, d) in [
        (0.1, RoundedFlat::conventional_depth_m(0.1, R)),
        (0.06, 1.5e-3),
        (0.08, 0.2e-3),
    ] {
        let centre = 1.0;
        let flat = RoundedFlat::new(l, d, R, centre).unwrap();
        let line = line_of(Flat::Rounded(flat.clone()));
        let z = trajectory(&line, R).unwrap();
        // Never below the profile (x = x0 is a candidate of the maximum).
        for (zi, ri) in z.values_m().iter().zip(line.values_m()) {
            assert!(zi >= ri, "trajectory {zi} below profile {ri}");
        }
        // Against the brute force on every 7th sample across the flat. Tolerance: the line's
        // linear interpolation error ds^2/8 max|r''| = ds^2 pi^2 d / (4 L^2) (< 5 nm here)
        // plus the brute grid's own error, (step/2)^2 / (2R) per unit curvature (< 1e-10 m).
        let tol = ds * ds * PI * PI * d / (4.0 * l * l) + 1e-10;
        let i0 = ((centre - l) / ds) as usize;
        let i1 = ((centre + l) / ds) as usize;
        for i in (i0..i1).step_by(7) {
            let b = brute_force(&flat, i as f64 * ds);
            let e = (z.values_m()[i] - b).abs();
            assert!(
                e <= tol,
                "L={l} d={d} at {i}: {} vs {b} ({e} > {tol})",
                z.values_m()[i]
            );
        }
    }
}

#[test]
fn shallow_rounded_flat_follows_the_profile_to_second_order() {
    // d = 2 % of the bridging depth: R r'' <= 0.02, so z_c = r + R r'^2/2 and the contact
    // point leads/lags by R r' with relative errors O(R r'') ~ 2-4 %.
    let l = 0.1;
    let d = 0.02 * RoundedFlat::bridging_depth_m(l, R);
    let centre = 1.0;
    let flat = RoundedFlat::new(l, d, R, centre).unwrap();
    let line = line_of(Flat::Rounded(flat));
    let (z, contact) = trajectory_with_contact(&line, R).unwrap();
    let ds = line.spacing_m();
    let mut checked = 0;
    for (i, &offset) in contact.iter().enumerate() {
        let u = i as f64 * ds - centre;
        if u.abs() > 0.4 * l || u.abs() < 0.1 * l {
            continue;
        }
        let slope = -0.5 * d * (2.0 * PI / l) * (-(2.0 * PI * u / l).sin());
        let lift = z.values_m()[i] - line.values_m()[i];
        let predicted = R * slope * slope / 2.0;
        assert!(
            (lift - predicted).abs() < 0.06 * predicted,
            "at u={u}: lift {lift} vs R r'^2/2 = {predicted}"
        );
        // Contact point offset R r' (ahead where the surface rises ahead).
        assert!(
            (offset - R * slope).abs() < 0.06 * (R * slope).abs() + ds,
            "at u={u}: contact offset {} vs R r' = {}",
            offset,
            R * slope
        );
        checked += 1;
    }
    assert!(checked > 100);
}

#[test]
fn rounded_flat_deeper_than_the_bridging_depth_is_bridged_at_its_bottom() {
    let l = 0.1;
    let d_bridge = RoundedFlat::bridging_depth_m(l, R);
    // Centre on a sample: off it, the sample sees the slope r' and lifts by R r'^2/2 amplified
    // by 1/(1 - R r'') near the threshold.
    let centre = 4000.0 * 2.0 * PI * R / samples() as f64;
    let at_centre = |d: f64| {
        let line = line_of(Flat::Rounded(RoundedFlat::new(l, d, R, centre).unwrap()));
        let z = trajectory(&line, R).unwrap();
        let i = (centre / line.spacing_m()).round() as usize;
        (z.values_m()[i], line.values_m()[i])
    };
    // Below the threshold the wheel reaches the bottom (its curvature 1/R exceeds the
    // flat's 2 pi^2 d / L^2 everywhere): z_c = r there, up to the bridging of the linear
    // interpolant's own corner at the bottom sample, R (r'' ds / 2)^2 / 2 = 11 nm here.
    let d = 0.8 * d_bridge;
    let corner = {
        let curvature = 2.0 * PI * PI * d / (l * l);
        let m = curvature * DS / 2.0;
        R * m * m / 2.0
    };
    let (z, r) = at_centre(d);
    eprintln!(
        "0.8 x bridging depth: {:.2e} m above the bottom (corner {corner:.2e} m)",
        z - r
    );
    assert!(
        (z - r).abs() < 1.5 * corner,
        "not reaching the bottom: {z} vs {r}"
    );
    // Above it the wheel rests on two points beside the bottom: for d = 1.2 d_bridge the
    // quartic expansion of the cosine predicts a lift of ~27 um; require > 10 um.
    let (z, r) = at_centre(1.2 * d_bridge);
    eprintln!("1.2 x bridging depth: lift {:.2e} m", z - r);
    assert!(z - r > 10e-6, "bottom not bridged: lift {}", z - r);
}
