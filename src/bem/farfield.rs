//! Radiated power from the far field: positive semi-definite by construction.
//!
//! The Kirchhoff–Helmholtz representation with the far-field Green's function
//! G ~ e^{−ikR} e^{ik x̂.y} / (4 pi R) (x̂ = (sin phi, 0, cos phi), R -> infinity) and the
//! ring integrals of Jacobi–Anger, ∫ cos(n theta) e^{i a cos theta} dtheta = 2 pi i^n J_n(a)
//! and ∫ cos(n theta) cos(theta) e^{i a cos theta} dtheta = −2 pi i^{n+1} J_n'(a), give
//! p = F(phi) cos(n theta) e^{−ikR} / R with
//!
//! F(phi) = (i^n / 2) ∫ r e^{ik (z − z_c) cos phi}
//!          [P (k n_r sin phi J_n'(a) + i k n_z cos phi J_n(a)) − Q J_n(a)] ds,
//!
//! a = k r sin phi, Q = dp/dn = −i omega rho0 V, z_c the centre of the body's z range (a
//! phase only). The power is W = c_n / (2 rho0 c0) ∫_{−1}^{1} |F|^2 d(cos phi), and the
//! cross terms W_ij = c_n / (2 rho0 c0) ∫ conj(F_i) F_j d(cos phi), Hermitian and positive
//! semi-definite whatever the discretisation error.
//!
//! Why not only (1/2) Re ∫ p conj(v) dS: for a strongly evanescent harmonic (high n at low
//! ka) the surface pressure is nearly in quadrature with the velocity, the radiated part is
//! a tiny difference, and the surface product's relative error (~1e-4 of the reactive part)
//! swamps it, even to a negative power. In the far-field integral the error of P is
//! weighted by J_n(k r sin phi), as small as the radiation itself. Both are reported; they
//! agree where the radiation is not evanescent (tests).
//!
//! Quadrature in mu = cos phi: the far field of a source inside a sphere of radius R_enc is a
//! sum of spherical harmonics of degree l <~ k R_enc (the coefficients fall
//! super-exponentially beyond), so |F|^2 is a polynomial of degree ~2L in mu (P_l^n P_l'^n
//! is one, (1 − mu^2)^n included) and Gauss–Legendre with L + 1 points, L = k R_enc + n + 16,
//! is exact to that accuracy.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par, c64};
use rayon::prelude::*;

use super::mesh::{Mesh, shape};
use super::quadrature::{gauss_legendre, rules};

/// Far-field sampling of one mesh at one wavenumber: directions, source points and the
/// Bessel functions J_0..J_{n_max+1}(k r sin phi) of every pair.
pub(crate) struct FarField {
    /// (mu, weight) of the Gauss rule in mu = cos phi.
    mu: Vec<(f64, f64)>,
    /// Source points: element, xi weight x Jacobian x r, position, normal, shape values.
    points: Vec<SourcePoint>,
    /// J_m(k r sin phi) for the distinct values of sin phi (directions) and of r (source
    /// points), at index (sine * radii + radius) * (n_max + 2) + m.
    bessel: Vec<f64>,
    /// Per direction, its index among the distinct sin phi.
    sine_of: Vec<usize>,
    /// Per source point, its index among the distinct r.
    radius_of: Vec<usize>,
    /// Number of distinct r.
    radii: usize,
    /// e^{ik (z − z_c) mu} of every pair, index direction * points + point.
    phase: Vec<c64>,
    n_max: usize,
    k: f64,
}

struct SourcePoint {
    element: usize,
    weight: f64,
    position: [f64; 2],
    normal: [f64; 2],
    shape: [f64; 3],
}

impl FarField {
    pub fn new(mesh: &Mesh, k: f64, n_max: usize) -> Self {
        let (mut zlo, mut zhi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &mesh.nodes {
            zlo = zlo.min(p[1]);
            zhi = zhi.max(p[1]);
        }
        let z_c = 0.5 * (zlo + zhi);
        let r_enc = mesh
            .nodes
            .iter()
            .map(|p| p[0].hypot(p[1] - z_c))
            .fold(0.0, f64::max);
        let degree = (k * r_enc).ceil() as usize + n_max + 16;
        let mu = gauss_legendre(degree + 1);
        let g8 = &rules().g8;
        let mut points = Vec::with_capacity(mesh.elements.len() * g8.len());
        for (e, el) in mesh.elements.iter().enumerate() {
            for &(xi, w) in g8 {
                let p = el.point(xi, mesh.orientation);
                points.push(SourcePoint {
                    element: e,
                    weight: w * p.jacobian * p.position[0],
                    position: p.position,
                    normal: p.normal,
                    shape: shape(xi),
                });
            }
        }
        let width = n_max + 2;
        // J_m depends on k r sin phi alone: one table per distinct (sin phi, r), exact bits
        // (mirrored directions and points at the same radius share theirs).
        let (sines, sine_of) = distinct(mu.iter().map(|&(m, _)| (1.0 - m * m).max(0.0).sqrt()));
        let (radii, radius_of) = distinct(points.iter().map(|sp| sp.position[0]));
        let mut bessel = vec![0.0; sines.len() * radii.len() * width];
        let mut phase = vec![c64::new(0.0, 0.0); mu.len() * points.len()];
        // Directions in parallel, each independent: bit-identical for any thread count.
        bessel
            .par_chunks_mut(radii.len() * width)
            .zip(sines.par_iter())
            .for_each(|(bessel, &sin_phi)| {
                for (r, out) in radii.iter().zip(bessel.chunks_exact_mut(width)) {
                    bessel_j(k * r * sin_phi, out);
                }
            });
        phase
            .par_chunks_mut(points.len())
            .zip(mu.par_iter())
            .for_each(|(phase, &(m, _))| {
                for (q, sp) in points.iter().enumerate() {
                    let (s, c) = (k * (sp.position[1] - z_c) * m).sin_cos();
                    phase[q] = c64::new(c, s);
                }
            });
        Self {
            mu,
            points,
            bessel,
            sine_of,
            radius_of,
            radii: radii.len(),
            phase,
            n_max,
            k,
        }
    }

    /// Far-field amplitudes F (directions x distributions) of harmonic `n` for nodal
    /// pressures `pressure` (nodes x m) and velocity samples `velocities` (samples x m),
    /// with `q_scale` = −i omega rho0 (Q = q_scale V).
    pub fn amplitudes(
        &self,
        mesh: &Mesh,
        n: usize,
        pressure: &Mat<c64>,
        velocities: &Mat<c64>,
        q_scale: c64,
    ) -> Mat<c64> {
        debug_assert!(n <= self.n_max);
        let m = pressure.ncols();
        let width = self.n_max + 2;
        let nd = self.mu.len();
        let np = self.points.len();
        // Sources: rows 0..np the weighted pressure, np..2 np the weighted Q at the source
        // points.
        let mut sources = Mat::<c64>::zeros(2 * np, m);
        for (q, sp) in self.points.iter().enumerate() {
            let el = &mesh.elements[sp.element];
            for c in 0..m {
                let mut pv = c64::new(0.0, 0.0);
                let mut vv = c64::new(0.0, 0.0);
                for a in 0..3 {
                    pv += pressure[(el.nodes[a], c)] * sp.shape[a];
                    vv += velocities[(3 * sp.element + a, c)] * sp.shape[a];
                }
                sources[(q, c)] = pv * sp.weight;
                sources[(np + q, c)] = q_scale * vv * sp.weight;
            }
        }
        // i^n / 2.
        let i_n = match n % 4 {
            0 => c64::new(0.5, 0.0),
            1 => c64::new(0.0, 0.5),
            2 => c64::new(-0.5, 0.0),
            _ => c64::new(0.0, -0.5),
        };
        let k = self.k;
        // Kernel: direction d, column q the pressure's factor, np + q the Q's.
        let mut kernel = Mat::<c64>::zeros(nd, 2 * np);
        for (d, &(mu, _)) in self.mu.iter().enumerate() {
            let sin_phi = (1.0 - mu * mu).max(0.0).sqrt();
            for (q, sp) in self.points.iter().enumerate() {
                let at = (self.sine_of[d] * self.radii + self.radius_of[q]) * width;
                let j = &self.bessel[at..at + width];
                let jn = j[n];
                let jd = if n == 0 {
                    -j[1]
                } else {
                    0.5 * (j[n - 1] - j[n + 1])
                };
                let phase = self.phase[d * np + q];
                kernel[(d, q)] =
                    phase * c64::new(k * sp.normal[0] * sin_phi * jd, k * sp.normal[1] * mu * jn);
                kernel[(d, np + q)] = phase * (-jn);
            }
        }
        let mut out = Mat::<c64>::zeros(nd, m);
        matmul(
            out.as_mut(),
            Accum::Replace,
            kernel.as_ref(),
            sources.as_ref(),
            i_n,
            Par::Seq,
        );
        out
    }

    /// W_ij = c_n / (2 rho0 c0) sum_d w_d conj(F_i) F_j.
    pub fn power(&self, amplitudes: &Mat<c64>, cn: f64, rho_c: f64) -> Mat<c64> {
        let m = amplitudes.ncols();
        Mat::<c64>::from_fn(m, m, |i, j| {
            let mut s = c64::new(0.0, 0.0);
            for (d, &(_, w)) in self.mu.iter().enumerate() {
                s += amplitudes[(d, i)].conj() * amplitudes[(d, j)] * w;
            }
            s * (cn / (2.0 * rho_c))
        })
    }
}

/// The distinct values of `values` (equal bits, in order of first appearance) and each
/// value's index among them.
fn distinct(values: impl Iterator<Item = f64>) -> (Vec<f64>, Vec<usize>) {
    let mut seen = std::collections::HashMap::new();
    let mut unique = Vec::new();
    let index = values
        .map(|x| {
            *seen.entry(x.to_bits()).or_insert_with(|| {
                unique.push(x);
                unique.len() - 1
            })
        })
        .collect();
    (unique, index)
}

/// J_0(x)..J_{len−1}(x) for x >= 0 by Miller's backward recurrence
/// J_{m−1} = (2m / x) J_m − J_{m+1}, normalised by J_0 + 2 sum J_{2m} = 1 (Abramowitz &
/// Stegun 9.1.46 and 9.12), started well above max(len, x); the power series for tiny x.
pub(crate) fn bessel_j(x: f64, out: &mut [f64]) {
    let len = out.len();
    if x < 1e-8 {
        out.fill(0.0);
        let mut term = 1.0;
        for (m, o) in out.iter_mut().enumerate() {
            if m > 0 {
                term *= 0.5 * x / m as f64;
            }
            *o = term;
        }
        return;
    }
    let top = len.max(x as usize + 1);
    let mut start = top + 20 + (40.0 * top as f64).sqrt() as usize;
    start += start % 2;
    let (mut jp1, mut j) = (0.0f64, 1e-30f64);
    let mut norm = 0.0;
    out.fill(0.0);
    for m in (1..=start).rev() {
        // j = J_m, jp1 = J_{m+1}; compute J_{m-1}.
        let jm1 = 2.0 * m as f64 / x * j - jp1;
        jp1 = j;
        j = jm1;
        let order = m - 1;
        if order < len {
            out[order] = j;
        }
        if order % 2 == 0 && order > 0 {
            norm += 2.0 * j;
        }
        if j.abs() > 1e250 {
            let s = 1e-250;
            j *= s;
            jp1 *= s;
            norm *= s;
            for o in out.iter_mut() {
                *o *= s;
            }
        }
    }
    norm += j;
    for o in out.iter_mut() {
        *o /= norm;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bem::generator::Generator;

    /// The Bessel table kept per distinct (sin phi, r) holds, for every direction and source
    /// point, the bits of J_m(k r sin phi) evaluated for that pair; on a section with faces
    /// of constant radius (a rectangle) the points share far fewer radii than they number.
    #[test]
    fn bessel_table_per_distinct_argument_gives_every_pair_its_own_bits() {
        let g =
            Generator::closed(vec![[0.2, -0.1], [0.45, -0.1], [0.45, 0.1], [0.2, 0.1]]).unwrap();
        let mesh = Mesh::new(&g, 0.02, 10f64.to_radians());
        let (k, n_max) = (40.0, 6);
        let far = FarField::new(&mesh, k, n_max);
        let width = n_max + 2;
        assert!(far.radii < far.points.len() / 2, "{} radii", far.radii);
        let mut direct = vec![0.0; width];
        for (d, &(mu, _)) in far.mu.iter().enumerate() {
            let sin_phi = (1.0 - mu * mu).max(0.0).sqrt();
            for (q, sp) in far.points.iter().enumerate() {
                bessel_j(k * sp.position[0] * sin_phi, &mut direct);
                let at = (far.sine_of[d] * far.radii + far.radius_of[q]) * width;
                for (m, (a, b)) in far.bessel[at..at + width].iter().zip(&direct).enumerate() {
                    assert_eq!(a.to_bits(), b.to_bits(), "d={d} q={q} m={m}");
                }
            }
        }
    }

    #[test]
    fn bessel_matches_libm() {
        let mut out = vec![0.0; 24];
        for x in [1e-9, 0.01, 0.5, 3.0, 17.3, 60.0, 95.5] {
            bessel_j(x, &mut out);
            for (n, &v) in out.iter().enumerate() {
                let reference = libm::jn(n as i32, x);
                assert!(
                    (v - reference).abs() < 1e-12 * (1.0 + reference.abs()).max(1e-300),
                    "J_{n}({x}): {v} vs {reference}"
                );
            }
        }
    }
}
