//! Collocation rows of the discretised Kirchhoff–Helmholtz equation, all harmonics at once.
//!
//! For a field point x on the surface (a node, collocated) the regularised equation reads
//!
//! P(x) − ∫ [P(s) h_n(x, s) − P(x) h0(x, s)] ds = −∫ g_n(x, s) Q(s) ds,
//!
//! the free term c(x) = 1 + ∫ h0 ds being the static identity (a constant potential inside
//! the body, Laplace): it holds at corners and at the poles as well as on smooth parts.
//! With P = sum_j N_j P_j on each element the row is
//!
//! A_ij = delta_ij (1 + sum_e ∫_e h0 ds) − sum_e ∫_e N_j h_n ds,  B_i,(e,a) = ∫_e N_a g_n ds,
//!
//! so that A P = −B Q. For an interior (CHIEF) point the same integrals give the row of
//! 0 = ∫ (p dG/dn − G dp/dn) dS, without the free term.
//!
//! Element integration (meridian coordinate xi in [−1, 1], ds = J dxi):
//! - x a node of the element: the element is split at the node xi* and each side
//!   integrated by 16-point Gauss–Legendre in u after the cubic map
//!   xi = xi* ± (1 ∓ xi*) u^3. The ring kernels behave like log|xi − xi*| there; the map's
//!   Jacobian 3u^2 turns that into u^2 log u, smooth enough for Gauss–Legendre;
//! - x closer to the element than half its length, at distance d from its nearest point
//!   xi* (GL8 over the whole element would lose accuracy to the peak there):
//!   8-point Gauss on panels graded geometrically away from xi* (first width d, then
//!   doubling), which resolves the peak of width ~d of the near-singular kernel;
//! - closer than three lengths: 8-point Gauss;
//! - farther: N-point Gauss with N the smallest order whose bound for the kernel's phase
//!   change (at most k L rad over the element, |dR/ds| <= 1) is no larger than the
//!   3-point rule's at k L = 1.6 (~1e-5 relative with the quadratic shape functions; the
//!   far elements' share of a row is small): N = 3 up to k L = 1.6, 4 to 2.8, 5 to 4.1,
//!   and so on to 8; at least 4 closer than six lengths.

use super::mesh::{Element, Mesh, shape};
use super::quadrature::{gauss_legendre_cached, rules};
use super::ring::{Pair, RingAcc, ring_kernels};

/// One row for all harmonics 0..=n_max: entry (n, j) at index j * harmonics + n (the
/// harmonics of one column side by side, so that a quadrature point's update of a column is
/// one contiguous, vectorisable stretch), its real part at twice that index and its imaginary
/// part next to it.
pub(crate) struct Row {
    /// Harmonics held, n_max + 1.
    pub harmonics: usize,
    /// A_ij (one entry per mesh node j).
    pub a: Vec<f64>,
    /// B_i,(e,a) (one entry per velocity sample 3 e + a).
    pub b: Vec<f64>,
    /// s0 = ∫_S dG0/dn dS over the whole surface (the free term is 1 + s0).
    pub s0: f64,
}

/// The row of field point `x`: `own_node` is the collocated node (None for an interior
/// point); `acc` the ring-kernel workspace for harmonics 0..=n_max (its cached theta rules
/// are reused from row to row).
///
/// On an x86-64 CPU with AVX2 (detected when `acc` was made) the same code runs compiled
/// for it (the row updates four lanes wide instead of two); Rust never fuses a multiply and
/// an add, so both builds perform the same IEEE operations in the same order and give the
/// same bits (unit test).
pub(crate) fn assemble_row(
    mesh: &Mesh,
    x: [f64; 2],
    own_node: Option<usize>,
    k: f64,
    acc: &mut RingAcc,
) -> Row {
    #[cfg(target_arch = "x86_64")]
    if acc.avx2() {
        // SAFETY: the CPU supports AVX2 (detected by `RingAcc::with_store`).
        return unsafe { assemble_row_avx2(mesh, x, own_node, k, acc) };
    }
    assemble_row_with(mesh, x, own_node, k, acc)
}

/// [`assemble_row`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn assemble_row_avx2(
    mesh: &Mesh,
    x: [f64; 2],
    own_node: Option<usize>,
    k: f64,
    acc: &mut RingAcc,
) -> Row {
    assemble_row_with(mesh, x, own_node, k, acc)
}

/// [`assemble_row`] for the instruction set of its caller.
#[inline(always)]
fn assemble_row_with(
    mesh: &Mesh,
    x: [f64; 2],
    own_node: Option<usize>,
    k: f64,
    acc: &mut RingAcc,
) -> Row {
    let n_max = acc.g_re.len() - 1;
    let nn = mesh.nodes.len();
    let nv = mesh.velocity_count();
    let harmonics = n_max + 1;
    let mut row = Row {
        harmonics,
        a: vec![0.0; 2 * harmonics * nn],
        b: vec![0.0; 2 * harmonics * nv],
        s0: 0.0,
    };
    let mut s0 = 0.0;
    let mut points: Vec<(f64, f64)> = Vec::with_capacity(32);
    // The kernels of one quadrature point times its weight, per harmonic, real and
    // imaginary parts side by side as in the row.
    let mut h = vec![0.0; 2 * harmonics];
    let mut g = vec![0.0; 2 * harmonics];
    for (e, el) in mesh.elements.iter().enumerate() {
        element_rule(el, x, own_node, k, &mut points);
        for &(xi, w) in &points {
            let p = el.point(xi, mesh.orientation);
            let wq = w * p.jacobian;
            ring_kernels(
                Pair {
                    x,
                    y: p.position,
                    ny: p.normal,
                },
                k,
                acc,
            );
            s0 += wq * acc.h0;
            let nsh = shape(xi);
            for (out, re, im) in [
                (&mut h, &acc.h_re, &acc.h_im),
                (&mut g, &acc.g_re, &acc.g_im),
            ] {
                for (o, (&x_re, &x_im)) in out.chunks_exact_mut(2).zip(re.iter().zip(im)) {
                    o[0] = x_re * wq;
                    o[1] = x_im * wq;
                }
            }
            // Each entry (n, j) or (n, 3 e + a) gets one update per quadrature point (an
            // element never holds a node twice), in the order of the points.
            for (a, &na) in nsh.iter().enumerate() {
                let j = 2 * harmonics * el.nodes[a];
                let q = 2 * harmonics * (3 * e + a);
                for (o, &v) in row.a[j..j + 2 * harmonics].iter_mut().zip(&h) {
                    *o -= na * v;
                }
                for (o, &v) in row.b[q..q + 2 * harmonics].iter_mut().zip(&g) {
                    *o += na * v;
                }
            }
        }
    }
    row.s0 = s0;
    if let Some(i) = own_node {
        for v in row.a[2 * harmonics * i..2 * harmonics * (i + 1)]
            .iter_mut()
            .step_by(2)
        {
            *v += 1.0 + s0;
        }
    }
    row
}

/// Quadrature points (xi, weight in xi) of element `el` for field point `x`.
fn element_rule(
    el: &Element,
    x: [f64; 2],
    own_node: Option<usize>,
    k: f64,
    out: &mut Vec<(f64, f64)>,
) {
    out.clear();
    let r = rules();
    let length = el.length();
    let own = own_node.and_then(|i| el.nodes.iter().position(|&n| n == i));
    // Cheap bound first: every point of the element lies within its chord length of the
    // middle node, so only nearby elements need the nearest point.
    let mid = el.points[1];
    let bound = ((mid[0] - x[0]).powi(2) + (mid[1] - x[1]).powi(2)).sqrt() - length;
    let (xi_star, d) = match own {
        Some(a) => (a as f64 - 1.0, 0.0),
        None if bound > 3.0 * length => (0.0, bound),
        None => nearest(el, x),
    };
    if own.is_some() {
        for (lo, hi) in [(-1.0, xi_star), (xi_star, 1.0)] {
            let span = hi - lo;
            if span <= 1e-12 {
                continue;
            }
            for &(t, w) in &r.g16 {
                let u = 0.5 * (t + 1.0);
                let wu = 0.5 * w;
                // xi measured from xi* towards the far end of the side.
                let (xi, jac) = if lo == xi_star {
                    (xi_star + span * u * u * u, 3.0 * span * u * u)
                } else {
                    (xi_star - span * u * u * u, 3.0 * span * u * u)
                };
                out.push((xi, wu * jac));
            }
        }
    } else if d < 0.5 * length {
        // Near: 8-point panels graded geometrically away from xi* from a first width of
        // the distance (in xi units, ds = (L/2) dxi).
        let delta = (2.0 * d / length).max(1e-12);
        for (sign, span) in [(-1.0, xi_star + 1.0), (1.0, 1.0 - xi_star)] {
            let mut a = 0.0;
            let mut b = delta.min(span);
            while a < span {
                let half = 0.5 * (b - a);
                let mid = 0.5 * (a + b);
                for &(t, w) in &r.g8 {
                    out.push((xi_star + sign * (mid + half * t), w * half));
                }
                a = b;
                b = (2.0 * b).min(span);
            }
        }
    } else {
        let far = far_order(k * length);
        let order = if d < 3.0 * length {
            8
        } else if d < 6.0 * length {
            far.max(4)
        } else {
            far
        };
        out.extend(gauss_legendre_cached(order).iter().copied());
    }
}

/// Gauss order for an element of electrical length `kl` = k L away from the field point: the
/// smallest N in 3..=8 whose error bound for the phase e^{i omega xi}, omega = k L / 2 on
/// xi in [−1, 1], omega^{2N} / (2N)!, is no larger than the 3-point rule's at k L = 1.6
/// (3.6e-4; Davis & Rabinowitz, *Methods of Numerical Integration*, 1984, §2.7); 8 beyond.
fn far_order(kl: f64) -> usize {
    let omega = 0.5 * kl;
    let bound = 0.8f64.powi(6) / 720.0;
    let mut factorial = 720.0;
    for n in 3..8 {
        if omega.powi(2 * n as i32) / factorial <= bound {
            return n;
        }
        factorial *= ((2 * n + 1) * (2 * n + 2)) as f64;
    }
    8
}

/// Nearest point of the element to x: (xi, distance), by sampling and a golden-section
/// refinement.
fn nearest(el: &Element, x: [f64; 2]) -> (f64, f64) {
    // Squared distance to the element's point at xi (the comparisons need no root).
    let dist2 = |xi: f64| {
        let n = shape(xi);
        let (mut dr, mut dz) = (-x[0], -x[1]);
        for (na, p) in n.iter().zip(&el.points) {
            dr += na * p[0];
            dz += na * p[1];
        }
        dr * dr + dz * dz
    };
    let mut best = (-1.0, dist2(-1.0));
    for i in 1..=20 {
        let xi = -1.0 + 0.1 * i as f64;
        let d = dist2(xi);
        if d < best.1 {
            best = (xi, d);
        }
    }
    let (mut a, mut b) = ((best.0 - 0.1f64).max(-1.0), (best.0 + 0.1f64).min(1.0));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..40 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if dist2(c) < dist2(d) {
            b = d;
        } else {
            a = c;
        }
    }
    let xi = 0.5 * (a + b);
    let d = dist2(xi);
    let (xi, d) = if d < best.1 { (xi, d) } else { best };
    (xi, d.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bem::generator::Generator;

    /// The static identity computed by the quadrature: s0 = ∫_S dG0/dn dS is −1 inside
    /// the body, −1/2 on a smooth part of the surface and −1/4 on a right-angled convex edge
    /// (the solid-angle fraction of the body seen from the point; Laplace).
    #[test]
    fn static_double_layer_gives_the_solid_angle() {
        let g = Generator::closed(vec![[1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0]]).unwrap();
        let mesh = Mesh::new(&g, 0.1, 10f64.to_radians());
        let node = |r: f64, z: f64| {
            mesh.nodes
                .iter()
                .position(|p| (p[0] - r).abs() < 1e-12 && (p[1] - z).abs() < 1e-12)
                .unwrap()
        };
        let mut acc = RingAcc::new(0);
        let inside = assemble_row(&mesh, [1.5, 0.5], None, 0.0, &mut acc).s0;
        assert!((inside + 1.0).abs() < 1e-7, "interior: {inside}");
        let near = assemble_row(&mesh, [1.5, 0.001], None, 0.0, &mut acc).s0;
        assert!(
            (near + 1.0).abs() < 1e-6,
            "interior near the surface: {near}"
        );
        let outside = assemble_row(&mesh, [2.5, 0.5], None, 0.0, &mut acc).s0;
        assert!(outside.abs() < 1e-7, "exterior: {outside}");
        for (r, z, expect) in [
            (1.5, 0.0, -0.5),
            (2.0, 0.35, -0.5),
            (2.0, 1.0, -0.25),
            (1.0, 0.0, -0.25),
        ] {
            let i = node(r, z);
            let s0 = assemble_row(&mesh, mesh.nodes[i], Some(i), 0.0, &mut acc).s0;
            assert!((s0 - expect).abs() < 1e-6, "({r}, {z}): {s0}");
        }
    }

    /// The AVX2 build of the row assembly gives the bits of the baseline build, for
    /// collocated nodes (corners and smooth parts) and interior points, at low and high k.
    #[test]
    fn dispatched_rows_are_bit_identical_to_the_portable_build() {
        let g =
            Generator::closed(vec![[0.2, -0.1], [0.45, -0.1], [0.45, 0.1], [0.2, 0.1]]).unwrap();
        let mesh = Mesh::new(&g, 0.03, 10f64.to_radians());
        let (mut a, mut b) = (RingAcc::new(7), RingAcc::new(7));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for k in [2.0, 60.0] {
            let fields = (0..mesh.nodes.len())
                .step_by(5)
                .map(|i| (mesh.nodes[i], Some(i)))
                .chain([([0.3, 0.0], None), ([0.44, 0.09], None)]);
            for (x, own) in fields {
                let one = assemble_row(&mesh, x, own, k, &mut a);
                let two = assemble_row_with(&mesh, x, own, k, &mut b);
                assert_eq!(bits(&one.a), bits(&two.a), "k={k} {x:?}");
                assert_eq!(bits(&one.b), bits(&two.b), "k={k} {x:?}");
                assert_eq!(one.s0.to_bits(), two.s0.to_bits(), "k={k} {x:?}");
            }
        }
    }

    /// The element rules at k L > 1.6 (4 and 5 Gauss points for the far elements): a
    /// sphere of radius 1 m (360-segment meridian) at ka = 25, 32, 40 with 3 and 2.2
    /// elements per wavelength (k L = 2.09 and 2.86) against the exact radiation efficiency
    /// of the pulsating (sigma = (ka)^2 / (1 + (ka)^2)) and oscillating
    /// ((ka)^4 / (4 + (ka)^4)) sphere (Morse & Ingard, *Theoretical Acoustics*, 1968, §7.2).
    #[test]
    fn sphere_radiates_exactly_with_electrically_long_elements() {
        use crate::bem::{Air, BemOptions, HarmonicLoad, NormalVelocity, RadiationSolver};
        use faer::c64;
        let air = Air {
            density_kg_m3: 1.21,
            speed_of_sound_m_s: 343.0,
        };
        let phi: Vec<f64> = (0..=360)
            .map(|i| std::f64::consts::PI * i as f64 / 360.0)
            .collect();
        let g = Generator::open(phi.iter().map(|&p| [p.sin(), p.cos()]).collect()).unwrap();
        let load = HarmonicLoad {
            order: 0,
            velocities: vec![
                NormalVelocity::Normal(vec![c64::new(1.0, 0.0); phi.len()]),
                NormalVelocity::Normal(phi.iter().map(|&p| c64::new(p.cos(), 0.0)).collect()),
            ],
        };
        for per_wavelength in [3.0, 2.2] {
            let options = BemOptions {
                elements_per_wavelength: per_wavelength,
                ..BemOptions::default()
            };
            let solver = RadiationSolver::new(g.clone(), air, options).unwrap();
            for ka in [25.0, 32.0, 40.0] {
                let f = ka * air.speed_of_sound_m_s / (2.0 * std::f64::consts::PI);
                let res = solver.solve(f, std::slice::from_ref(&load)).unwrap();
                let h = &res.harmonics[0];
                let ka2 = ka * ka;
                for (i, exact) in [ka2 / (1.0 + ka2), ka2 * ka2 / (4.0 + ka2 * ka2)]
                    .into_iter()
                    .enumerate()
                {
                    let error_db = 10.0 * (h.radiation_efficiency(i) / exact).log10();
                    assert!(
                        error_db.abs() < 0.01,
                        "{per_wavelength} el./wavelength, ka = {ka}, l = {i}: {error_db} dB"
                    );
                }
            }
        }
    }

    /// Same input, same output bit for bit with 1 and 2 worker threads (rows, harmonics and
    /// far-field directions run in parallel; every sum has a fixed order).
    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        use crate::bem::{Air, BemOptions, HarmonicLoad, NormalVelocity, RadiationSolver};
        use faer::c64;
        let points = vec![[0.2, -0.1], [0.45, -0.1], [0.45, 0.1], [0.2, 0.1]];
        let g = Generator::closed(points.clone()).unwrap();
        let air = Air {
            density_kg_m3: 1.21,
            speed_of_sound_m_s: 343.0,
        };
        let solver = RadiationSolver::new(g, air, BemOptions::default()).unwrap();
        let loads: Vec<HarmonicLoad> = (0..4)
            .map(|n| HarmonicLoad {
                order: n,
                velocities: vec![NormalVelocity::Vector {
                    radial: points.iter().map(|p| c64::new(p[1], 0.1)).collect(),
                    axial: points.iter().map(|p| c64::new(p[0], 0.0)).collect(),
                }],
            })
            .collect();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| solver.solve(2500.0, &loads).unwrap())
        };
        let (one, two) = (run(1), run(2));
        for (a, b) in one.harmonics.iter().zip(&two.harmonics) {
            for (x, y) in [(&a.power_w, &b.power_w), (&a.pressure_pa, &b.pressure_pa)] {
                assert_eq!((x.nrows(), x.ncols()), (y.nrows(), y.ncols()));
                for j in 0..x.ncols() {
                    for i in 0..x.nrows() {
                        let (u, v) = (x[(i, j)], y[(i, j)]);
                        assert!(
                            u.re.to_bits() == v.re.to_bits() && u.im.to_bits() == v.im.to_bits(),
                            "n = {}: {u} vs {v}",
                            a.order
                        );
                    }
                }
            }
        }
    }
}
