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
//!
//! Precision: the product A p ([`FftInfluence::apply`]) is computed in f64; the
//! preconditioner C^-1 g ([`FftInfluence::apply_inverse`]) and a second product
//! ([`FftInfluence::apply_single`], for the CG's search directions) in f32, whose transforms
//! take half the memory traffic and twice the SIMD lanes. Both spectra are computed in f64
//! and rounded to f32. The f32 results err by a few 1e-7 of the largest value (the FFT's
//! rounding, about eps_f32 log2 N: Higham, Accuracy and Stability of Numerical Algorithms,
//! 2002, section 24.1): the preconditioner only needs to be a fixed positive definite
//! approximation of A^-1, and the CG certifies its answer with an f64 product
//! ([`super::solve_cg`]; docs/numerics.md, "Mixed precision in the CG").

use super::pack::{Pack, Sizes, multiply, pack, unpack};
use crate::contact::influence::InfluenceTable;
use crate::fft_len::smooth_even_len;
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// FFT planners shared by the operators of one solver: a plan for a length and precision is
/// made once and reused by every operator whose grid has that length.
pub struct FftPlans {
    double: FftPlanner<f64>,
    single: FftPlanner<f32>,
}

impl FftPlans {
    /// An empty planner.
    pub fn new() -> Self {
        Self {
            double: FftPlanner::new(),
            single: FftPlanner::new(),
        }
    }
}

impl Default for FftPlans {
    fn default() -> Self {
        Self::new()
    }
}

/// The floating-point types a [`Convolution`] computes in (f64, f32), with the conversions
/// from and to the f64 fields of the solver.
trait Real: Pack + Default {
    fn of_f64(x: f64) -> Self;
    fn to_f64(self) -> f64;
    fn planner(plans: &mut FftPlans) -> &mut FftPlanner<Self>;
}

impl Real for f64 {
    fn of_f64(x: f64) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self
    }
    fn planner(plans: &mut FftPlans) -> &mut FftPlanner<Self> {
        &mut plans.double
    }
}

impl Real for f32 {
    fn of_f64(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn planner(plans: &mut FftPlans) -> &mut FftPlanner<Self> {
        &mut plans.single
    }
}

/// The influence-matrix product u = A p on an nx × ny grid by FFT convolution, and the
/// preconditioner C^-1.
pub struct FftInfluence {
    nx: usize,
    ny: usize,
    /// A p in f64 on the zero-padded grid.
    product: Convolution<f64>,
    /// A p in f32 on the same grid.
    product_single: Convolution<f32>,
    /// C^-1 g in f32 on the unpadded periodic grid (Strang's circulant).
    preconditioner: Convolution<f32>,
    /// The coefficients themselves, for sparse column updates.
    table: InfluenceTable,
}

/// A real nx × ny field convolved with a symbol on a px × py periodic grid, in precision T
/// (the module documentation gives the packing of row pairs).
struct Convolution<T: Real> {
    nx: usize,
    ny: usize,
    px: usize,
    /// Number of spectral columns kx = 0..px/2 kept (the others are their conjugates).
    kx_len: usize,
    py: usize,
    /// Complex FFTs of length px (along x, on packed row pairs).
    row_fwd: Arc<dyn Fft<T>>,
    row_inv: Arc<dyn Fft<T>>,
    /// Complex FFTs of length py (along y).
    fwd: Arc<dyn Fft<T>>,
    inv: Arc<dyn Fft<T>>,
    /// The real symbol the spectrum is multiplied by, layout kx * py + ky, scaled by
    /// 1/(px py).
    symbol: Vec<T>,
    spec: Vec<Complex<T>>,
    /// Packed row pairs, pair m = rows 2m and 2m + 1: ceil(py / 2) rows of px.
    pairs: Vec<Complex<T>>,
    scratch: Vec<Complex<T>>,
    /// The CPU has AVX2 (the pack's build; the same bits either way).
    avx2: bool,
}

impl FftInfluence {
    /// Plans and kernel spectrum for the grid of `table` (nx × ny).
    pub fn new(table: &InfluenceTable) -> Self {
        Self::with_plans(table, &mut FftPlans::new())
    }

    /// As [`FftInfluence::new`], planning with (and adding to) `plans`.
    pub fn with_plans(table: &InfluenceTable, plans: &mut FftPlans) -> Self {
        let (nx, ny) = table.size();
        let (px, py) = (smooth_even_len(2 * nx - 1), smooth_even_len(2 * ny - 1));
        // The zero-padded kernel: offset d stored at index d mod p (negative offsets wrap).
        let mut kernel = vec![0.0; px * py];
        for dj in -(ny as isize - 1)..(ny as isize) {
            let row = dj.rem_euclid(py as isize) as usize;
            for di in -(nx as isize - 1)..(nx as isize) {
                let col = di.rem_euclid(px as isize) as usize;
                kernel[row * px + col] = table.coefficient(di, dj);
            }
        }
        let mut product = Convolution::<f64>::new(nx, ny, px, py, plans);
        let kernel_hat = product.spectrum(&kernel);
        product.set_symbol(&kernel_hat);
        let mut product_single = Convolution::<f32>::new(nx, ny, px, py, plans);
        product_single.set_symbol(&kernel_hat);
        // Strang's circulant: offsets d and n - d both take K(min(d, n - d)).
        let mut periodic = vec![0.0; nx * ny];
        for row in 0..ny {
            for col in 0..nx {
                let (di, dj) = (col.min(nx - col), row.min(ny - row));
                periodic[row * nx + col] = table.coefficient(di as isize, dj as isize);
            }
        }
        let circulant_hat = Convolution::<f64>::new(nx, ny, nx, ny, plans).spectrum(&periodic);
        let kmax = circulant_hat.iter().copied().fold(0.0, f64::max);
        let inverse_hat: Vec<f64> = circulant_hat
            .iter()
            .map(|&k| 1.0 / k.max(1e-3 * kmax))
            .collect();
        let mut preconditioner = Convolution::<f32>::new(nx, ny, nx, ny, plans);
        preconditioner.set_symbol(&inverse_hat);
        Self {
            nx,
            ny,
            product,
            product_single,
            preconditioner,
            table: table.clone(),
        }
    }

    /// Grid size (nx, ny).
    pub fn size(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Padded FFT grid size (px, py).
    pub fn padded_size(&self) -> (usize, usize) {
        (self.product.px, self.product.py)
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

    /// u = A p: the combined normal displacement in m at the element centres for element
    /// pressures p in Pa (both row-major nx × ny), in f64 (rounding about 1e-15 of the
    /// largest displacement).
    pub fn apply(&mut self, p: &[f64], u: &mut [f64]) {
        self.product.convolve(p, u);
    }

    /// u = A p as [`FftInfluence::apply`], the transforms in f32: u errs by a few 1e-7 of
    /// max |A| |p| (Higham 2002, section 24.1; measured in this module's tests).
    pub fn apply_single(&mut self, p: &[f64], u: &mut [f64]) {
        self.product_single.convolve(p, u);
    }

    /// z = C^-1 g with C Strang's circulant approximation of A on the nx × ny grid: the FFT
    /// preconditioner, in f32.
    pub fn apply_inverse(&mut self, g: &[f64], z: &mut [f64]) {
        self.preconditioner.convolve(g, z);
    }
}

impl<T: Real> Convolution<T> {
    /// Plans and buffers for an nx × ny field on a px × py grid (px, py >= nx, ny); no symbol
    /// yet.
    fn new(nx: usize, ny: usize, px: usize, py: usize, plans: &mut FftPlans) -> Self {
        let planner = T::planner(plans);
        let row_fwd = planner.plan_fft_forward(px);
        let row_inv = planner.plan_fft_inverse(px);
        let fwd = planner.plan_fft_forward(py);
        let inv = planner.plan_fft_inverse(py);
        let kx_len = px / 2 + 1;
        let scratch_len = [&row_fwd, &row_inv, &fwd, &inv]
            .iter()
            .map(|f| f.get_inplace_scratch_len())
            .max()
            .unwrap_or(0);
        Self {
            nx,
            ny,
            px,
            kx_len,
            py,
            row_fwd,
            row_inv,
            fwd,
            inv,
            symbol: Vec::new(),
            spec: vec![Complex::default(); kx_len * py],
            pairs: vec![Complex::default(); py.div_ceil(2) * px],
            scratch: vec![Complex::default(); scratch_len],
            #[cfg(target_arch = "x86_64")]
            avx2: std::is_x86_feature_detected!("avx2"),
            #[cfg(not(target_arch = "x86_64"))]
            avx2: false,
        }
    }

    /// The real part of the 2-D spectrum of a row-major px × py field (a kernel even in both
    /// directions, whose spectrum is real), layout kx * py + ky.
    fn spectrum(&mut self, field: &[f64]) -> Vec<f64> {
        self.forward(field, self.px, self.py);
        self.spec.iter().map(|c| c.re.to_f64()).collect()
    }

    /// The symbol: `spectrum` (layout kx * py + ky) scaled by 1/(px py), in precision T.
    fn set_symbol(&mut self, spectrum: &[f64]) {
        let norm = 1.0 / (self.px * self.py) as f64;
        self.symbol = spectrum.iter().map(|&k| T::of_f64(k * norm)).collect();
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
                    *zi = Complex::new(T::of_f64(ai), T::of_f64(bi));
                }
            } else {
                for (zi, &ai) in z.iter_mut().zip(a) {
                    *zi = Complex::new(T::of_f64(ai), T::zero());
                }
            }
            z[src_nx..].fill(Complex::default());
        }
        self.row_fwd.process_with_scratch(pairs, &mut self.scratch);
        // Unpack P_a(k) = (Z(k) + conj Z(-k)) / 2, P_b(k) = -i (Z(k) - conj Z(-k)) / 2 into
        // the column-major spectrum (k = 0..kl: Z(-k) = Z(px - k), Z(0) for k = 0).
        unpack(
            pairs,
            &mut self.spec,
            Sizes { px, py, kl },
            src_ny,
            self.avx2,
        );
        for k in 0..kl {
            self.spec[k * py + src_ny..(k + 1) * py].fill(Complex::default());
        }
        self.fwd
            .process_with_scratch(&mut self.spec, &mut self.scratch);
    }

    /// u = the nx × ny patch of the circular convolution of p (nx × ny, zero-padded) with
    /// the symbol's kernel.
    fn convolve(&mut self, p: &[f64], u: &mut [f64]) {
        let (nx, ny, px, py, kl) = (self.nx, self.ny, self.px, self.py, self.kx_len);
        self.forward(p, nx, ny);
        multiply(&mut self.spec, &self.symbol, self.avx2);
        self.inv
            .process_with_scratch(&mut self.spec, &mut self.scratch);
        // Pack the rows' spectra pairwise, Z(k) = P_a(k) + i P_b(k) and
        // Z(-k) = conj P_a(k) + i conj P_b(k): Hermitian by construction. The DC and, for an
        // even px, Nyquist coefficients of the product of two real signals' spectra are real
        // up to rounding, and are taken real.
        for k in std::iter::once(0).chain(px.is_multiple_of(2).then_some(px / 2)) {
            for c in &mut self.spec[k * py..k * py + ny] {
                c.im = T::zero();
            }
        }
        let n_pairs = ny.div_ceil(2);
        let sizes = Sizes { px, py, kl };
        pack(&self.spec, &mut self.pairs, sizes, ny, self.avx2);
        let pairs = &mut self.pairs[..n_pairs * px];
        self.row_inv.process_with_scratch(pairs, &mut self.scratch);
        for (m, z) in pairs.chunks_exact(px).enumerate() {
            let a = &mut u[2 * m * nx..(2 * m + 1) * nx];
            for (ai, zi) in a.iter_mut().zip(z) {
                *ai = zi.re.to_f64();
            }
            if 2 * m + 1 < ny {
                let b = &mut u[(2 * m + 1) * nx..(2 * m + 2) * nx];
                for (bi, zi) in b.iter_mut().zip(z) {
                    *bi = zi.im.to_f64();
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

    /// The three convolutions give the same bits with the pack's AVX2 and portable builds
    /// (on grids with even and odd nx and ny, padded and periodic).
    #[test]
    fn pack_builds_give_the_same_products() {
        for (nx, ny) in [(7, 5), (16, 9), (40, 36), (33, 17), (1, 4)] {
            let table = InfluenceTable::new(nx, ny, 0.25e-3, 0.4e-3, 1.15e11);
            let p: Vec<f64> = (0..nx * ny)
                .map(|k| 1e8 * (((k * 7919) % 13) as f64 - 6.0) + 3e8 * (k as f64 * 0.01).sin())
                .collect();
            let run = |avx2: bool| {
                let mut op = FftInfluence::new(&table);
                op.product.avx2 = avx2;
                op.product_single.avx2 = avx2;
                op.preconditioner.avx2 = avx2;
                let mut u = vec![vec![0.0; nx * ny]; 3];
                op.apply(&p, &mut u[0]);
                op.apply_single(&p, &mut u[1]);
                op.apply_inverse(&p, &mut u[2]);
                u.concat().iter().map(|v| v.to_bits()).collect::<Vec<u64>>()
            };
            assert_eq!(
                run(false),
                run(std::is_x86_feature_detected!("avx2")),
                "{nx}x{ny}"
            );
        }
    }

    /// The f32 product errs by at most 2e-6 of the largest displacement (the FFT's
    /// rounding, about eps_f32 log2 N = 6e-8 x 13 for these grids, with a margin), on grids up
    /// to the default run's PCA sizes.
    #[test]
    fn single_precision_product_is_within_its_rounding() {
        for (nx, ny) in [(7, 5), (40, 36), (96, 64)] {
            let table = InfluenceTable::new(nx, ny, 0.25e-3, 0.4e-3, 1.15e11);
            let mut op = FftInfluence::new(&table);
            // A CG direction: mixed signs, smooth with a sharp part.
            let p: Vec<f64> = (0..nx * ny)
                .map(|k| 1e8 * (((k * 7919) % 13) as f64 - 6.0) + 3e8 * (k as f64 * 0.01).sin())
                .collect();
            let (mut u, mut u1) = (vec![0.0; nx * ny], vec![0.0; nx * ny]);
            op.apply(&p, &mut u);
            op.apply_single(&p, &mut u1);
            let umax = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let err = u
                .iter()
                .zip(&u1)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(
                err < 2e-6 * umax,
                "{nx}x{ny}: error {:e} of the largest",
                err / umax
            );
        }
    }
}
