//! The influence-matrix product u = A p by FFT convolution, and the preconditioner C^-1.
//!
//! On a uniform grid the influence matrix is block-Toeplitz, A_ij = K(i - j), so u = A p is a
//! linear convolution. Zero-padding p to a grid of at least (2 nx - 1) × (2 ny - 1) points
//! (rounded up to an even 5-smooth length, [`crate::fft_len`]) makes the circular convolution
//! of the FFT equal to the linear one on the nx × ny patch: O(N log N) per product instead of
//! O(N^2), and O(N) memory instead of a dense matrix.
//!
//! The 2-D transform of the real field is one complex FFT along x per pair of rows, the two
//! real rows a and b packed as the real and imaginary parts of z = p_a + i p_b (their spectra
//! are P_a(k) = (Z(k) + conj Z(-k)) / 2 and P_b(k) = (Z(k) - conj Z(-k)) / 2i: Brigham, The
//! Fast Fourier Transform and its Applications, 1988, section 9.3), all pairs in one batched
//! call, then a complex FFT along y of the kx = 0..px/2 columns. The inverse packs two rows'
//! Hermitian spectra as Z = P_a + i P_b, whose inverse transform is p_a + i p_b. Only the
//! nx × ny rows of the patch are transformed along x in either direction (the padding rows are
//! zero going in and not needed coming out).
//!
//! The preconditioner is the inverse of Strang's circulant approximation C of A on the
//! unpadded nx × ny grid (periodic; offsets d and n - d both take K(min(d, n - d))). Its
//! spectrum is not positive everywhere, so it is floored at 1e-3 of its maximum, which keeps
//! C^-1 positive definite (after Vollebregt 2014's FFT preconditioner, without deflation).

use crate::contact::influence::InfluenceTable;
use crate::fft_len::smooth_even_len;
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// FFT planner shared by the operators of one solver: a plan for a length is made once and
/// reused by every operator whose padded grid has that length.
pub struct FftPlans {
    complex: FftPlanner<f64>,
}

impl FftPlans {
    /// An empty planner.
    pub fn new() -> Self {
        Self {
            complex: FftPlanner::new(),
        }
    }
}

impl Default for FftPlans {
    fn default() -> Self {
        Self::new()
    }
}

/// The influence-matrix product u = A p on an nx × ny grid by FFT convolution.
pub struct FftInfluence {
    nx: usize,
    ny: usize,
    px: usize,
    py: usize,
    /// Number of spectral columns kx = 0..px/2 kept (the others are their conjugates).
    kx_len: usize,
    /// Complex FFTs of length px (along x, on packed row pairs).
    row_fwd: Arc<dyn Fft<f64>>,
    row_inv: Arc<dyn Fft<f64>>,
    /// Complex FFTs of length py (along y).
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    /// Spectrum of the kernel, scaled by 1/(px py), layout kx * py + ky. The circulant kernel
    /// is even in both directions, so its spectrum is real.
    kernel_hat: Vec<f64>,
    /// The inverse of the kernel spectrum (floored), scaled likewise: the preconditioner's
    /// symbol on the periodic grid.
    inverse_hat: Vec<f64>,
    spec: Vec<Complex<f64>>,
    /// Packed row pairs, pair m = rows 2m and 2m + 1: ceil(ny / 2) rows of px.
    pairs: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    /// The coefficients themselves, for sparse column updates.
    table: InfluenceTable,
    /// The preconditioner's operator on the unpadded periodic grid (Strang's circulant),
    /// when used.
    periodic: Option<Box<FftInfluence>>,
}

impl FftInfluence {
    /// Plans and kernel spectrum for the grid of `table` (nx × ny).
    pub fn new(table: &InfluenceTable) -> Self {
        Self::with_plans(table, &mut FftPlans::new())
    }

    /// As [`FftInfluence::new`], planning with (and adding to) `plans`.
    pub fn with_plans(table: &InfluenceTable, plans: &mut FftPlans) -> Self {
        let (nx, ny) = table.size();
        let mut op = Self::build(
            table,
            smooth_even_len(2 * nx - 1),
            smooth_even_len(2 * ny - 1),
            false,
            plans,
        );
        op.periodic = Some(Box::new(Self::build(table, nx, ny, true, plans)));
        op
    }

    /// Plans and spectra on a px × py grid: zero-padded linear convolution, or (periodic,
    /// px = nx, py = ny) Strang's circulant, offsets d and n - d both given K(min(d, n - d)).
    fn build(
        table: &InfluenceTable,
        px: usize,
        py: usize,
        periodic: bool,
        plans: &mut FftPlans,
    ) -> Self {
        let (nx, ny) = table.size();
        let row_fwd = plans.complex.plan_fft_forward(px);
        let row_inv = plans.complex.plan_fft_inverse(px);
        let fwd = plans.complex.plan_fft_forward(py);
        let inv = plans.complex.plan_fft_inverse(py);
        let kx_len = px / 2 + 1;
        let scratch_len = [&row_fwd, &row_inv, &fwd, &inv]
            .iter()
            .map(|f| f.get_inplace_scratch_len())
            .max()
            .unwrap_or(0);
        let mut op = Self {
            nx,
            ny,
            px,
            py,
            kx_len,
            row_fwd,
            row_inv,
            fwd,
            inv,
            kernel_hat: Vec::new(),
            inverse_hat: Vec::new(),
            spec: vec![Complex::default(); kx_len * py],
            pairs: vec![Complex::default(); py.div_ceil(2) * px],
            scratch: vec![Complex::default(); scratch_len],
            table: table.clone(),
            periodic: None,
        };
        // Circulant kernel: offset d stored at index d mod p (negative offsets wrap).
        let mut kernel = vec![0.0; px * py];
        if periodic {
            for row in 0..py {
                for col in 0..px {
                    let (di, dj) = (col.min(px - col), row.min(py - row));
                    kernel[row * px + col] = table.coefficient(di as isize, dj as isize);
                }
            }
        }
        for dj in -(ny as isize - 1)..(ny as isize) {
            if periodic {
                break;
            }
            let row = dj.rem_euclid(py as isize) as usize;
            for di in -(nx as isize - 1)..(nx as isize) {
                let col = di.rem_euclid(px as isize) as usize;
                kernel[row * px + col] = table.coefficient(di, dj);
            }
        }
        op.forward(&kernel, px, py);
        let norm = 1.0 / (px * py) as f64;
        op.kernel_hat = op.spec.iter().map(|c| c.re * norm).collect();
        let kmax = op.spec.iter().map(|c| c.re).fold(0.0, f64::max);
        op.inverse_hat = op
            .spec
            .iter()
            .map(|c| norm / c.re.max(1e-3 * kmax))
            .collect();
        op
    }

    /// Grid size (nx, ny).
    pub fn size(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Padded FFT grid size (px, py).
    pub fn padded_size(&self) -> (usize, usize) {
        (self.px, self.py)
    }

    /// The self-influence A_kk in m/Pa: the displacement at an element per unit pressure on
    /// itself.
    pub fn diagonal_m_per_pa(&self) -> f64 {
        self.table.coefficient(0, 0)
    }

    /// u += A e_k * dp: the displacement of a pressure change dp (Pa) on element k alone.
    pub fn add_column(&self, k: usize, dp: f64, u: &mut [f64]) {
        let (kx, ky) = (k % self.nx, k / self.nx);
        for (iy, row) in u.chunks_exact_mut(self.nx).enumerate() {
            let coeffs = self.table.row(iy.abs_diff(ky));
            // Columns ix >= kx take K(ix - kx), columns ix < kx take K(kx - ix).
            let (left, right) = row.split_at_mut(kx);
            for (ui, &c) in right.iter_mut().zip(coeffs) {
                *ui += c * dp;
            }
            for (ui, &c) in left.iter_mut().zip(coeffs[1..=kx].iter().rev()) {
                *ui += c * dp;
            }
        }
    }

    /// 2-D forward FFT of a row-major src_nx × src_ny array, zero-padded to px × py, into
    /// `spec` (layout kx * py + ky).
    fn forward(&mut self, src: &[f64], src_nx: usize, src_ny: usize) {
        let (px, py, kl) = (self.px, self.py, self.kx_len);
        let n_pairs = src_ny.div_ceil(2);
        let pairs = &mut self.pairs[..n_pairs * px];
        for (m, z) in pairs.chunks_exact_mut(px).enumerate() {
            let a = &src[2 * m * src_nx..(2 * m + 1) * src_nx];
            if 2 * m + 1 < src_ny {
                let b = &src[(2 * m + 1) * src_nx..(2 * m + 2) * src_nx];
                for ((zi, &ai), &bi) in z.iter_mut().zip(a).zip(b) {
                    *zi = Complex::new(ai, bi);
                }
            } else {
                for (zi, &ai) in z.iter_mut().zip(a) {
                    *zi = Complex::new(ai, 0.0);
                }
            }
            z[src_nx..].fill(Complex::default());
        }
        self.row_fwd.process_with_scratch(pairs, &mut self.scratch);
        // Unpack P_a(k) = (Z(k) + conj Z(-k)) / 2, P_b(k) = -i (Z(k) - conj Z(-k)) / 2 into
        // the column-major spectrum (k = 0..kl: Z(-k) = Z(px - k), Z(0) for k = 0).
        for (m, z) in pairs.chunks_exact(px).enumerate() {
            let (ra, rb) = (2 * m, (2 * m + 1 < src_ny).then_some(2 * m + 1));
            let mirrored = std::iter::once(&z[0]).chain(z[px + 1 - kl..].iter().rev());
            for (col, (&zk, &zn)) in self
                .spec
                .chunks_exact_mut(py)
                .zip(z[..kl].iter().zip(mirrored))
            {
                let zc = zn.conj();
                col[ra] = (zk + zc) * 0.5;
                if let Some(rb) = rb {
                    let d = (zk - zc) * 0.5;
                    col[rb] = Complex::new(d.im, -d.re);
                }
            }
        }
        for k in 0..kl {
            self.spec[k * py + src_ny..(k + 1) * py].fill(Complex::default());
        }
        self.fwd
            .process_with_scratch(&mut self.spec, &mut self.scratch);
    }

    /// u = A p: the combined normal displacement in m at the element centres for element
    /// pressures p in Pa (both row-major nx × ny).
    pub fn apply(&mut self, p: &[f64], u: &mut [f64]) {
        self.convolve(p, u, false);
    }

    /// z = C^-1 g with C Strang's circulant approximation of A on the nx × ny grid: the FFT
    /// preconditioner.
    pub fn apply_inverse(&mut self, g: &[f64], z: &mut [f64]) {
        if let Some(periodic) = &mut self.periodic {
            periodic.convolve(g, z, true);
            return;
        }
        self.convolve(g, z, true);
    }

    fn convolve(&mut self, p: &[f64], u: &mut [f64], inverse: bool) {
        let (nx, ny, px, py, kl) = (self.nx, self.ny, self.px, self.py, self.kx_len);
        self.forward(p, nx, ny);
        let symbol = if inverse {
            &self.inverse_hat
        } else {
            &self.kernel_hat
        };
        for (s, &k) in self.spec.iter_mut().zip(symbol) {
            *s *= k;
        }
        self.inv
            .process_with_scratch(&mut self.spec, &mut self.scratch);
        // Pack the rows' spectra pairwise, Z(k) = P_a(k) + i P_b(k) and
        // Z(-k) = conj P_a(k) + i conj P_b(k): Hermitian by construction. The DC and, for an
        // even px, Nyquist coefficients of the product of two real signals' spectra are real
        // up to rounding, and are taken real.
        for k in std::iter::once(0).chain(px.is_multiple_of(2).then_some(px / 2)) {
            for c in &mut self.spec[k * py..k * py + ny] {
                c.im = 0.0;
            }
        }
        let n_pairs = ny.div_ceil(2);
        let pairs = &mut self.pairs[..n_pairs * px];
        for (m, z) in pairs.chunks_exact_mut(px).enumerate() {
            let (ra, rb) = (2 * m, (2 * m + 1 < ny).then_some(2 * m + 1));
            let (low, high) = z.split_at_mut(kl);
            // k = 0..kl, then the mirrored k = 1..=px-kl into px - k.
            let cols = self.spec.chunks_exact(py);
            match rb {
                Some(rb) => {
                    for (zk, col) in low.iter_mut().zip(cols.clone()) {
                        let (a, b) = (col[ra], col[rb]);
                        *zk = Complex::new(a.re - b.im, a.im + b.re);
                    }
                    for (zn, col) in high.iter_mut().rev().zip(cols.skip(1)) {
                        let (a, b) = (col[ra], col[rb]);
                        *zn = Complex::new(a.re + b.im, b.re - a.im);
                    }
                }
                None => {
                    for (zk, col) in low.iter_mut().zip(cols.clone()) {
                        *zk = col[ra];
                    }
                    for (zn, col) in high.iter_mut().rev().zip(cols.skip(1)) {
                        *zn = col[ra].conj();
                    }
                }
            }
        }
        self.row_inv.process_with_scratch(pairs, &mut self.scratch);
        for (m, z) in pairs.chunks_exact(px).enumerate() {
            let a = &mut u[2 * m * nx..(2 * m + 1) * nx];
            for (ai, zi) in a.iter_mut().zip(z) {
                *ai = zi.re;
            }
            if 2 * m + 1 < ny {
                let b = &mut u[(2 * m + 1) * nx..(2 * m + 2) * nx];
                for (bi, zi) in b.iter_mut().zip(z) {
                    *bi = zi.im;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The FFT product equals the direct sum sum_j K(i - j) p_j (1e-12 relative to the
    /// largest displacement: FFT rounding), on grids whose padded sizes are and are not
    /// powers of two.
    #[test]
    fn fft_product_equals_direct_sum() {
        for (nx, ny) in [(7, 5), (16, 9), (1, 4)] {
            let table = InfluenceTable::new(nx, ny, 0.5e-3, 0.4e-3, 1.15e11);
            let mut op = FftInfluence::new(&table);
            let p: Vec<f64> = (0..nx * ny)
                .map(|k| 1e8 * (1.0 + ((k * 7919) % 13) as f64))
                .collect();
            let mut u = vec![0.0; nx * ny];
            op.apply(&p, &mut u);
            let mut direct = vec![0.0; nx * ny];
            for iy in 0..ny {
                for ix in 0..nx {
                    for jy in 0..ny {
                        for jx in 0..nx {
                            direct[iy * nx + ix] += table
                                .coefficient(ix as isize - jx as isize, iy as isize - jy as isize)
                                * p[jy * nx + jx];
                        }
                    }
                }
            }
            let umax = direct.iter().copied().fold(0.0, f64::max);
            for (a, b) in u.iter().zip(&direct) {
                assert!((a - b).abs() < 1e-12 * umax, "{nx}x{ny}: {a} vs {b}");
            }
        }
    }
}
