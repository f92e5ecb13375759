//! One harmonic at one frequency: the over-determined collocation + CHIEF system solved in
//! the least-squares sense (Householder QR, one factorisation for all the velocity
//! distributions), the smallest singular value of the system (the failure check), and the
//! power cross terms.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::qr::no_pivoting::{factor, solve as qr_solve};
use faer::linalg::triangular_solve;
use faer::{Conj, Mat, Par, c64};

use super::assembly::Row;
use super::mesh::{Mesh, shape};
use super::quadrature::rules;

/// The least-squares solution of one harmonic.
pub(crate) struct Solved {
    /// Surface pressure at every mesh node, one column per velocity distribution.
    pub pressure: Mat<c64>,
    /// Estimate of the smallest singular value of the system matrix (dimensionless).
    pub sigma_min: f64,
}

/// Solve harmonic `n` for the velocity samples `velocities` (one column per distribution,
/// rows the mesh's velocity samples), with `rhs_scale` = i omega rho0 (so that
/// A P = i omega rho0 B V for the e^{+i omega t} convention, dp/dn = −i omega rho0 v_n).
pub(crate) fn solve_harmonic(
    mesh: &Mesh,
    surface_rows: &[Row],
    chief_rows: &[Row],
    n: usize,
    velocities: &Mat<c64>,
    rhs_scale: c64,
) -> Solved {
    let nn = mesh.nodes.len();
    // For n >= 1 the pressure vanishes on the axis: those nodes are no unknowns.
    let active: Vec<usize> = (0..nn).filter(|&i| n == 0 || !mesh.on_axis[i]).collect();
    let na = active.len();
    let rows: Vec<&Row> = active
        .iter()
        .map(|&i| &surface_rows[i])
        .chain(chief_rows.iter())
        .collect();
    let m = rows.len();
    let nrhs = velocities.ncols();
    let h = rows.first().map_or(1, |r| r.harmonics);
    let mut a = Mat::<c64>::from_fn(m, na, |ri, cj| {
        let at = 2 * (active[cj] * h + n);
        c64::new(rows[ri].a[at], rows[ri].a[at + 1])
    });
    let mut b = velocity_product(&rows, n, velocities);
    for c in 0..nrhs {
        for s in b.col_mut(c).iter_mut() {
            *s = rhs_scale * *s;
        }
    }
    let par = Par::Seq;
    let block = factor::recommended_block_size::<c64>(m, na);
    let mut q_coeff = Mat::<c64>::zeros(block, na);
    let mut buf = MemBuffer::new(
        factor::qr_in_place_scratch::<c64>(m, na, block, par, Default::default()).or(
            qr_solve::solve_lstsq_in_place_scratch::<c64>(m, na, block, nrhs, par),
        ),
    );
    let stack = MemStack::new(&mut buf);
    factor::qr_in_place(a.as_mut(), q_coeff.as_mut(), par, stack, Default::default());
    let sigma_min = smallest_singular_value(&a, na);
    qr_solve::solve_lstsq_in_place_with_conj(
        a.as_ref(),
        q_coeff.as_ref(),
        a.as_ref(),
        Conj::No,
        b.as_mut(),
        par,
        stack,
    );
    let mut pressure = Mat::<c64>::zeros(nn, nrhs);
    for (cj, &j) in active.iter().enumerate() {
        for c in 0..nrhs {
            pressure[(j, c)] = b[(cj, c)];
        }
    }
    Solved {
        pressure,
        sigma_min,
    }
}

/// B_n V: sum_q B_i,q V_q,c for every row i of `rows` (harmonic `n`) and distribution c,
/// each sum over the velocity samples q in ascending order (the complex products and sums
/// as c64's). The rows side by side (lanes over i), so the loop over the rows vectorises.
fn velocity_product(rows: &[&Row], n: usize, velocities: &Mat<c64>) -> Mat<c64> {
    let m = rows.len();
    let nv = velocities.nrows();
    let h = rows.first().map_or(1, |r| r.harmonics);
    // B_n's columns (one per velocity sample), rows side by side.
    let mut bt_re = vec![0.0; nv * m];
    let mut bt_im = vec![0.0; nv * m];
    for (ri, row) in rows.iter().enumerate() {
        for q in 0..nv {
            bt_re[q * m + ri] = row.b[2 * (q * h + n)];
            bt_im[q * m + ri] = row.b[2 * (q * h + n) + 1];
        }
    }
    let mut out = Mat::<c64>::zeros(m, velocities.ncols());
    let (mut s_re, mut s_im) = (vec![0.0; m], vec![0.0; m]);
    for c in 0..velocities.ncols() {
        s_re.fill(0.0);
        s_im.fill(0.0);
        for q in 0..nv {
            let v = velocities[(q, c)];
            let (gr, gi) = (&bt_re[q * m..(q + 1) * m], &bt_im[q * m..(q + 1) * m]);
            // (g v).re = g.re v.re − g.im v.im, (g v).im = g.re v.im + g.im v.re.
            for ((sr, si), (&g_re, &g_im)) in s_re
                .iter_mut()
                .zip(s_im.iter_mut())
                .zip(gr.iter().zip(gi.iter()))
            {
                *sr += g_re * v.re - g_im * v.im;
                *si += g_re * v.im + g_im * v.re;
            }
        }
        for (i, o) in out.col_mut(c).iter_mut().enumerate() {
            *o = c64::new(s_re[i], s_im[i]);
        }
    }
    out
}

/// sigma_min of the factored system from its R factor (upper triangle of `qr`, n x n): a few
/// steps of inverse iteration on R^H R from a fixed start vector, sigma_min^2 ~ |x| / |y|
/// with y = (R^H R)^{-1} x.
fn smallest_singular_value(qr: &Mat<c64>, n: usize) -> f64 {
    if n == 0 {
        return f64::INFINITY;
    }
    let r = qr.as_ref().get(..n, ..n);
    let mut x = Mat::<c64>::from_fn(n, 1, |i, _| c64::new(1.0 + (i % 7) as f64 * 0.1, 0.0));
    let norm = |v: &Mat<c64>| v.norm_l2();
    let mut estimate = f64::INFINITY;
    for _ in 0..6 {
        let nx = norm(&x);
        // y = R^{-H} x, then z = R^{-1} y.
        triangular_solve::solve_lower_triangular_in_place_with_conj(
            r.transpose(),
            Conj::Yes,
            x.as_mut(),
            Par::Seq,
        );
        triangular_solve::solve_upper_triangular_in_place_with_conj(
            r,
            Conj::No,
            x.as_mut(),
            Par::Seq,
        );
        let nz = norm(&x);
        if !(nz.is_finite() && nz > 0.0) {
            return 0.0;
        }
        estimate = (nx / nz).sqrt();
        let s = 1.0 / nz;
        for i in 0..n {
            x[(i, 0)] *= s;
        }
    }
    estimate
}

/// M_ij = ∫ P_j conj(V_i) r ds over the generator (element-wise 8-point Gauss with the
/// quadratic interpolation of both), the raw cross-impedance integrals.
pub(crate) fn pressure_velocity_products(
    mesh: &Mesh,
    pressure: &Mat<c64>,
    velocities: &Mat<c64>,
) -> Mat<c64> {
    let m = velocities.ncols();
    // M_ij at index i m + j.
    let mut out = vec![c64::new(0.0, 0.0); m * m];
    let g8 = &rules().g8;
    let mut p = vec![c64::new(0.0, 0.0); m];
    let mut v = vec![c64::new(0.0, 0.0); m];
    for (e, el) in mesh.elements.iter().enumerate() {
        for &(xi, w) in g8 {
            let pt = el.point(xi, mesh.orientation);
            let wr = w * pt.jacobian * pt.position[0];
            let nsh = shape(xi);
            for c in 0..m {
                p[c] = (0..3).map(|a| pressure[(el.nodes[a], c)] * nsh[a]).sum();
                v[c] = (0..3).map(|a| velocities[(3 * e + a, c)] * nsh[a]).sum();
            }
            for (out_i, vi) in out.chunks_exact_mut(m.max(1)).zip(&v) {
                let vc = vi.conj();
                for (o, pj) in out_i.iter_mut().zip(&p) {
                    *o += *pj * vc * wr;
                }
            }
        }
    }
    Mat::<c64>::from_fn(m, m, |i, j| out[i * m + j])
}
