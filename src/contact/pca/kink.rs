//! Detection of a kink of h (a slope discontinuity across x, such as a fresh flat's edge)
//! inside the interpenetration region, which decides when a solve is repeated on the lattice
//! refined along x (docs/numerics.md, section 5.3).
//!
//! Uniform-pressure elements with centre collocation resolve a smooth h to O(dx^2), but at a
//! kink the force error is O(dx) and periodic in the kink's position in its element (up to
//! 4.2 % at 20 um on 0.5 mm elements for the 50 mm fresh flat): the contact on the steep side
//! is narrower than an element. The error depends on the element length across the kink
//! line only, not on the width along it, so refining x alone by a factor m brings the
//! error to that of the dx / m lattice.

use super::lattice::LatticeBox;

/// Slope jump (dimensionless, rad) per element that counts as a kink: the centred second
/// difference h(i+1) - 2 h(i) + h(i-1) along x above `KINK_SLOPE_JUMP` dx. A kink of slope
/// jump s gives a second difference of at least s dx / 2 wherever it falls in its element;
/// a smooth h of curvature kappa gives kappa dx^2, so with the wheel's 1/R = 2.2 1/m a
/// 0.5 mm element sees 0.001 dx. The force error of an unrefined kink scales with s (up to
/// 4.2 % at s = 0.054 and 20 um on 0.5 mm elements, 1.6 % on 0.25 mm), so a slope jump
/// below the limit errs by less than about 0.7 % and 0.3 %. The default run's worn flat
/// stays below it (its largest, 0.007, at the patch's edge, moves the force by 0.04 %).
pub(super) const KINK_SLOPE_JUMP: f64 = 0.01;

/// A kink stands out from the curvature around it: its second difference exceeds
/// `KINK_CONTRAST` times those two elements to either side (a smooth h of any curvature gives
/// a ratio near 1; the fresh flat's edge about 25 on 0.5 mm elements). A curvature resolved by
/// a few elements (a worn flat's rounded edge) is resolved to O(dx^2) and not refined.
pub(super) const KINK_CONTRAST: f64 = 4.0;

/// Whether h, sampled on box `b` with element length `dx_m`, has a kink across x at an
/// element that interpenetrates at `approach_m` (h < delta at it or at a neighbour along x).
/// Only such an element can carry contact (the contact area lies inside the interpenetration
/// region).
pub(super) fn kink_in_contact(b: &LatticeBox, h: &[f64], dx_m: f64, approach_m: f64) -> bool {
    let limit = KINK_SLOPE_JUMP * dx_m;
    if b.nx < 3 {
        return false;
    }
    (0..b.ny).any(|j| {
        let row = &h[j * b.nx..(j + 1) * b.nx];
        let jump = |i: usize| (row[i + 1] - 2.0 * row[i] + row[i - 1]).abs();
        (1..b.nx - 1).any(|i| {
            let d2 = jump(i);
            if d2 <= limit || row[i - 1].min(row[i]).min(row[i + 1]) >= approach_m {
                return false;
            }
            let around = [i.checked_sub(2), Some(i + 2)]
                .into_iter()
                .flatten()
                .filter(|&k| k >= 1 && k + 1 < b.nx)
                .map(jump)
                .fold(0.0f64, f64::max);
            d2 > KINK_CONTRAST * around
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row_box(nx: usize) -> LatticeBox {
        LatticeBox {
            i0: 0,
            j0: 0,
            nx,
            ny: 1,
        }
    }

    /// A wheel circle (R = 0.46 m) on 0.5 mm elements is smooth, and so is a curvature of
    /// 1/(5 mm) spread over many elements; the circle cut by a chord of slope 0.054 (the
    /// 50 mm fresh flat's edge) has a kink wherever the edge falls in its element, and only
    /// where it interpenetrates.
    #[test]
    fn flat_edge_is_a_kink_and_a_round_wheel_is_not() {
        let dx = 0.5e-3;
        let r = 0.46;
        let circle = |x: f64| r - (r * r - x * x).sqrt();
        let xs: Vec<f64> = (-20..=20).map(|i| i as f64 * dx).collect();
        let round: Vec<f64> = xs.iter().map(|&x| circle(x)).collect();
        assert!(!kink_in_contact(&row_box(xs.len()), &round, dx, 1.0));
        let tight: Vec<f64> = xs.iter().map(|&x| x * x / (2.0 * 5e-3)).collect();
        assert!(!kink_in_contact(&row_box(xs.len()), &tight, dx, 1.0));
        for k in 0..10 {
            let shift = 0.1 * k as f64 * dx;
            let flat: Vec<f64> = xs
                .iter()
                .map(|&x| circle(x).max(0.054 * (x - shift)))
                .collect();
            assert!(
                kink_in_contact(&row_box(xs.len()), &flat, dx, 1.0),
                "shift {k}"
            );
            // The kink at x ~ 0 lies above an approach of -1 um only if h is shifted up.
            let lifted: Vec<f64> = flat.iter().map(|&v| v + 1e-3).collect();
            assert!(!kink_in_contact(&row_box(xs.len()), &lifted, dx, 0.5e-3));
        }
    }
}
