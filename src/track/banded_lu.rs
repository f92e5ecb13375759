//! Banded LU factorisation with partial pivoting of a complex matrix, for the per-frequency
//! solves of the dynamic stiffness D(omega) (docs/numerics.md, "The noise stage's solver").
//!
//! The scheme is LAPACK's zgbtrf / zgbtrs (Golub & Van Loan, *Matrix Computations*, 4th ed.,
//! section 4.3.5): at step k the pivot is the largest entry of column k among the rows that
//! can hold a nonzero there, the two rows are exchanged from column k to the end of the band,
//! the multipliers are kept per column (L as the product of the steps' interchanges and
//! eliminations, not row-permuted), and the upper band grows by the lower band's width. The
//! band is taken per column rather than uniform: the track's DOFs run along the rail, and
//! only the DOFs under a pad in the fine zone couple over 22 DOFs (the half sleeper to the
//! pad's nodes), the rest over 2 to 8, so a uniform band (kl = ku = 22, 44 above the diagonal
//! after the exchanges) would cost n kl (kl + ku) = 3.7e6 complex multiply-adds per factor of
//! the default field track, most of them on zeros. With f(i) and g(i) the first and last
//! columns of row i,
//!
//! ```text
//! R(k) = max { i : f(i) <= k }        (the last row that can hold a nonzero in column k)
//! G(k) = max { g(i) : i <= R(k) }     (the last column of U's row k)
//! ```
//!
//! both non-decreasing; the exchanges at step j touch rows j..=R(j) only, so the rows in
//! positions 0..=R(k) are always the original rows 0..=R(k) and step k's update is the dense
//! block of rows k+1..=R(k) and columns k+1..=G(k). For a uniform band (kl, ku) this is
//! R(k) = k + kl and G(k) = k + kl + ku, the zgbtrf band. Cost: sum_k (R(k) - k)(G(k) - k)
//! complex multiply-adds for the factor and sum_k (R(k) - k) + (G(k) - k) per right-hand
//! side, with the storage of row p covering columns K0(p)..=G(p), K0(p) = min {k : R(k) >= p}.

use super::TrackError;
use faer::sparse::SymbolicSparseColMatRef;
use faer::{Mat, c64};

/// Largest ratio of the band's storage to the pattern's nonzeros (plus its dimension) for
/// which [`BandProfile::new`] accepts a pattern: beyond it most of the band is zeros and a
/// sparse LU with a fill-reducing ordering is the better tool (the field track's dynamic
/// stiffness is at 1.4 on the default scenario, its zone block at 1.8).
pub const MAX_BAND_FILL_RATIO: f64 = 32.0;

/// The band of a sparsity pattern and where each of its values goes in band storage: made
/// once from the pattern, then [`BandProfile::factor`] per set of values.
#[derive(Debug, Clone)]
pub struct BandProfile {
    /// R(k): the last row of column k's elimination.
    last_row: Vec<usize>,
    /// G(k): the last column of row k (of U after the exchanges).
    last_col: Vec<usize>,
    /// K0(p): the first stored column of row p.
    first_col: Vec<usize>,
    /// Offset of row p's storage (row p holds columns first_col[p]..=last_col[p]).
    offset: Vec<usize>,
    /// Offset of column k's multipliers (rows k+1..=last_row[k]) in the factor's L array.
    lower_offset: Vec<usize>,
    /// For each entry of band storage, the index of its value in the pattern's values, or
    /// [`FILL`] for an entry outside the pattern (zero before the factorisation).
    source: Vec<usize>,
    /// Number of values of the pattern.
    nnz: usize,
}

/// [`BandProfile`]'s mark of a band entry outside the pattern.
const FILL: usize = usize::MAX;

/// Why a pattern has no band profile: not square, or a band so sparse that a sparse LU is
/// the better tool.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BandError {
    /// The matrix is not square.
    #[error("not a square pattern: {0}")]
    Structure(String),
    /// The band would store more than [`MAX_BAND_FILL_RATIO`] times the nonzeros.
    #[error(
        "band storage {storage} is {ratio:.1} times the {nnz} nonzeros (limit {MAX_BAND_FILL_RATIO})"
    )]
    TooWide {
        /// Entries of band storage.
        storage: usize,
        /// Nonzeros of the pattern.
        nnz: usize,
        /// storage / (nnz + n).
        ratio: f64,
    },
}

impl BandProfile {
    /// The band of the square `pattern`: R(k), G(k) and K0(p) of the module docs (the
    /// diagonal always in the band), and where each value goes in band storage.
    pub fn new(pattern: SymbolicSparseColMatRef<'_, usize>) -> Result<Self, BandError> {
        let n = pattern.nrows();
        if pattern.ncols() != n {
            return Err(BandError::Structure(format!(
                "{n} x {} matrix",
                pattern.ncols()
            )));
        }
        let mut first = (0..n).collect::<Vec<_>>();
        let mut last = (0..n).collect::<Vec<_>>();
        // The diagonal is in the band whether or not it is in the pattern.
        for j in 0..n {
            for &i in pattern.row_idx_of_col_raw(j) {
                first[i] = first[i].min(j);
                last[i] = last[i].max(j);
            }
        }
        // R(k) = max(k, R(k - 1), max {i : f(i) = k}).
        let mut last_row = (0..n).collect::<Vec<_>>();
        for (i, &f) in first.iter().enumerate() {
            last_row[f] = last_row[f].max(i);
        }
        for k in 1..n {
            last_row[k] = last_row[k].max(last_row[k - 1]);
        }
        // G(k) = max {g(i) : i <= R(k)} from the prefix maxima of g.
        let mut prefix = last;
        for i in 1..n {
            prefix[i] = prefix[i].max(prefix[i - 1]);
        }
        let last_col: Vec<usize> = last_row.iter().map(|&r| prefix[r]).collect();
        // K0(p) = min {k : R(k) >= p}, R non-decreasing.
        let mut first_col = vec![0; n];
        let mut k = 0;
        for (p, f) in first_col.iter_mut().enumerate() {
            while last_row[k] < p {
                k += 1;
            }
            *f = k;
        }
        let mut offset = Vec::with_capacity(n + 1);
        offset.push(0);
        for p in 0..n {
            offset.push(offset[p] + last_col[p] + 1 - first_col[p]);
        }
        let storage = offset[n];
        let nnz = pattern.compute_nnz();
        let ratio = storage as f64 / (nnz + n) as f64;
        if ratio > MAX_BAND_FILL_RATIO {
            return Err(BandError::TooWide {
                storage,
                nnz,
                ratio,
            });
        }
        let mut lower_offset = Vec::with_capacity(n + 1);
        lower_offset.push(0);
        for k in 0..n {
            lower_offset.push(lower_offset[k] + last_row[k] - k);
        }
        let mut source = vec![FILL; storage];
        let mut index = 0;
        for j in 0..n {
            for &i in pattern.row_idx_of_col_raw(j) {
                source[offset[i] + j - first_col[i]] = index;
                index += 1;
            }
        }
        Ok(Self {
            last_row,
            last_col,
            first_col,
            offset,
            lower_offset,
            source,
            nnz,
        })
    }

    /// Dimension n.
    pub fn n(&self) -> usize {
        self.last_row.len()
    }

    /// Entries of band storage (the factor's size).
    pub fn storage(&self) -> usize {
        self.offset[self.n()]
    }

    /// Largest lower and upper band of the original pattern's profile, max_k R(k) - k and
    /// max_k G(k) - k (the latter includes the growth by the exchanges).
    pub fn bandwidths(&self) -> (usize, usize) {
        (0..self.n()).fold((0, 0), |(l, u), k| {
            (l.max(self.last_row[k] - k), u.max(self.last_col[k] - k))
        })
    }

    /// Index of entry (row p, column j) in band storage.
    fn at(&self, p: usize, j: usize) -> usize {
        self.offset[p] + j - self.first_col[p]
    }

    /// Factor the matrix with this pattern and `values` (in the pattern's order, no
    /// duplicate entries) by Gaussian elimination with partial pivoting within the band
    /// (largest |re| + |im| in the column, the first on ties, like izamax). A zero or
    /// non-finite pivot is [`TrackError::Singular`].
    pub fn factor(&self, values: &[c64]) -> Result<BandedLu<'_>, TrackError> {
        if values.len() != self.nnz {
            return Err(TrackError::Singular(format!(
                "{} values for a pattern of {}",
                values.len(),
                self.nnz
            )));
        }
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx") {
                // SAFETY: the CPU has AVX.
                unsafe { self.factor_avx(values) }
            } else {
                self.factor_with::<Sse2>(values, false)
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.factor_with::<Portable>(values, false)
    }

    /// [`BandProfile::factor`] compiled for AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn factor_avx(&self, values: &[c64]) -> Result<BandedLu<'_>, TrackError> {
        self.factor_with::<Avx>(values, true)
    }

    /// The elimination of [`BandProfile::factor`] with the row update of `L`.
    #[inline(always)]
    fn factor_with<L: Lanes>(&self, values: &[c64], avx: bool) -> Result<BandedLu<'_>, TrackError> {
        let n = self.n();
        let zero = c64::new(0.0, 0.0);
        let mut a: Vec<c64> = self
            .source
            .iter()
            .map(|&s| if s == FILL { zero } else { values[s] })
            .collect();
        let mut lower = Vec::with_capacity(self.lower_offset[n]);
        let mut pivots = Vec::with_capacity(n);
        let cabs1 = |z: c64| z.re.abs() + z.im.abs();
        for k in 0..n {
            let (r, g) = (self.last_row[k], self.last_col[k]);
            let mut p = k;
            let mut best = cabs1(a[self.at(k, k)]);
            for i in k + 1..=r {
                let v = cabs1(a[self.at(i, k)]);
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if !(best > 0.0 && best.is_finite()) {
                return Err(TrackError::Singular(format!(
                    "band LU: pivot {best:e} in column {k}"
                )));
            }
            pivots.push(p);
            let row_k = self.at(k, k)..self.at(k, g) + 1;
            if p != k {
                let (head, tail) = a.split_at_mut(self.at(p, k));
                head[row_k.clone()].swap_with_slice(&mut tail[..row_k.len()]);
            }
            let inv = c64::new(1.0, 0.0) / a[row_k.start];
            let (head, tail) = a.split_at_mut(row_k.end);
            let pivot_row = &head[row_k.start + 1..];
            for i in k + 1..=r {
                let start = self.at(i, k) - row_k.end;
                let row = &mut tail[start..start + row_k.len()];
                if row[0] == zero {
                    lower.push(zero);
                    continue;
                }
                let l = row[0] * inv;
                lower.push(l);
                L::sub_scaled(&mut row[1..], l, pivot_row);
            }
        }
        Ok(BandedLu {
            profile: self,
            a,
            lower,
            pivots,
            avx,
        })
    }
}

/// The row update x_j -= a y_j (j < min(len x, len y)) on the registers of one instruction
/// set. Every form does in every lane the operations of num-complex's product,
/// (a_re y_re - a_im y_im, a_re y_im + a_im y_re), then the subtraction, without fused
/// multiply-add, so all give the same bits.
trait Lanes {
    fn sub_scaled(x: &mut [c64], a: c64, y: &[c64]);
}

/// One complex number per SSE2 register (SSE2 is part of x86-64).
#[cfg(target_arch = "x86_64")]
struct Sse2;

#[cfg(target_arch = "x86_64")]
impl Lanes for Sse2 {
    #[inline(always)]
    fn sub_scaled(x: &mut [c64], a: c64, y: &[c64]) {
        use std::arch::x86_64::{
            _mm_add_pd, _mm_loadu_pd, _mm_mul_pd, _mm_set_pd, _mm_set1_pd, _mm_shuffle_pd,
            _mm_storeu_pd, _mm_sub_pd,
        };
        // SAFETY: SSE2 is part of the x86-64 baseline; c64 is `repr(C)` (re, im), two
        // adjacent f64 within the slices.
        unsafe {
            let re = _mm_set1_pd(a.re);
            // Lanes (low, high) = (-a_im, a_im): (-a_im) y_im = -(a_im y_im) exactly.
            let im = _mm_set_pd(a.im, -a.im);
            for (x, y) in x.iter_mut().zip(y) {
                let yv = _mm_loadu_pd(std::ptr::from_ref(y).cast::<f64>());
                let ys = _mm_shuffle_pd::<0b01>(yv, yv);
                let prod = _mm_add_pd(_mm_mul_pd(re, yv), _mm_mul_pd(im, ys));
                let xp = std::ptr::from_mut(x).cast::<f64>();
                _mm_storeu_pd(xp, _mm_sub_pd(_mm_loadu_pd(xp), prod));
            }
        }
    }
}

/// Two complex numbers per AVX register, the odd one left on SSE2; only inside the
/// `#[target_feature(enable = "avx")]` functions.
#[cfg(target_arch = "x86_64")]
struct Avx;

#[cfg(target_arch = "x86_64")]
impl Lanes for Avx {
    #[inline(always)]
    fn sub_scaled(x: &mut [c64], a: c64, y: &[c64]) {
        use std::arch::x86_64::{
            _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_permute_pd, _mm256_set_pd,
            _mm256_set1_pd, _mm256_storeu_pd, _mm256_sub_pd,
        };
        let len = x.len().min(y.len());
        let pairs = len / 2;
        // SAFETY: called only from functions compiled for AVX, on a CPU that has it
        // ([`BandProfile::factor`]); each chunk is two c64, four adjacent f64.
        unsafe {
            let re = _mm256_set1_pd(a.re);
            let im = _mm256_set_pd(a.im, -a.im, a.im, -a.im);
            for (x, y) in x[..2 * pairs]
                .chunks_exact_mut(2)
                .zip(y[..2 * pairs].chunks_exact(2))
            {
                let yv = _mm256_loadu_pd(y.as_ptr().cast::<f64>());
                let ys = _mm256_permute_pd::<0b0101>(yv);
                let prod = _mm256_add_pd(_mm256_mul_pd(re, yv), _mm256_mul_pd(im, ys));
                let xp = x.as_mut_ptr().cast::<f64>();
                _mm256_storeu_pd(xp, _mm256_sub_pd(_mm256_loadu_pd(xp), prod));
            }
        }
        Sse2::sub_scaled(&mut x[2 * pairs..len], a, &y[2 * pairs..len]);
    }
}

/// The portable form, off x86-64.
#[cfg(not(target_arch = "x86_64"))]
struct Portable;

#[cfg(not(target_arch = "x86_64"))]
impl Lanes for Portable {
    #[inline(always)]
    fn sub_scaled(x: &mut [c64], a: c64, y: &[c64]) {
        for (x, &y) in x.iter_mut().zip(y) {
            *x -= a * y;
        }
    }
}

/// The banded factors of [`BandProfile::factor`]: U's rows in band storage, the multipliers
/// of each column, the row exchanged with row k at each step k, and whether the solves may
/// use AVX (the CPU has it).
#[derive(Debug, Clone)]
pub struct BandedLu<'a> {
    profile: &'a BandProfile,
    a: Vec<c64>,
    lower: Vec<c64>,
    pivots: Vec<usize>,
    avx: bool,
}

impl BandedLu<'_> {
    /// Overwrite each column b of `rhs` with A^{-1} b: per step k the exchange of b_k with
    /// b_pivot(k) and b_i -= l_ik b_k for the rows of column k, then back substitution with
    /// U, b_k = (b_k - sum_{j>k} u_kj b_j) (1 / u_kk) (the sum in increasing j). The
    /// right-hand sides are processed together, row by row (a row-major copy), so that each
    /// update runs across them; each column's arithmetic is that of a solve on its own.
    pub fn solve_in_place(&self, rhs: &mut Mat<c64>) {
        let n = self.profile.n();
        let m = rhs.ncols();
        assert_eq!(rhs.nrows(), n, "right-hand sides of the wrong length");
        if m == 0 {
            return;
        }
        let mut x = Vec::with_capacity(n * m);
        for i in 0..n {
            x.extend((0..m).map(|c| rhs[(i, c)]));
        }
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: `avx` is set only when the CPU has AVX (`BandProfile::factor`).
            unsafe { self.substitute_avx(&mut x, m) }
        } else {
            self.substitute::<Sse2>(&mut x, m);
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            // One form off x86-64: `avx` is always false there.
            debug_assert!(!self.avx);
            self.substitute::<Portable>(&mut x, m);
        }
        for c in 0..m {
            let col = rhs.col_as_slice_mut(c);
            for (z, row) in col.iter_mut().zip(x.chunks_exact(m)) {
                *z = row[c];
            }
        }
    }

    /// [`BandedLu::substitute`] compiled for AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn substitute_avx(&self, x: &mut [c64], m: usize) {
        self.substitute::<Avx>(x, m);
    }

    /// The forward and back substitutions of [`BandedLu::solve_in_place`] on the row-major
    /// right-hand sides `x` (m per row).
    #[inline(always)]
    fn substitute<L: Lanes>(&self, x: &mut [c64], m: usize) {
        let pr = self.profile;
        let n = pr.n();
        let zero = c64::new(0.0, 0.0);
        for k in 0..n {
            let p = self.pivots[k];
            if p != k {
                let (head, tail) = x.split_at_mut(p * m);
                head[k * m..(k + 1) * m].swap_with_slice(&mut tail[..m]);
            }
            let (head, tail) = x.split_at_mut((k + 1) * m);
            let bk = &head[k * m..];
            // Leading zeros of the load vectors stay zero: skip their columns.
            if bk.iter().all(|&v| v == zero) {
                continue;
            }
            let lk = &self.lower[pr.lower_offset[k]..pr.lower_offset[k + 1]];
            for (row, &l) in tail.chunks_exact_mut(m).zip(lk) {
                L::sub_scaled(row, l, bk);
            }
        }
        for k in (0..n).rev() {
            let u = &self.a[pr.at(k, k)..=pr.at(k, pr.last_col[k])];
            let (head, tail) = x.split_at_mut((k + 1) * m);
            let xk = &mut head[k * m..];
            for (row, &ukj) in tail.chunks_exact(m).zip(&u[1..]) {
                L::sub_scaled(xk, ukj, row);
            }
            let inv = c64::new(1.0, 0.0) / u[0];
            for z in xk.iter_mut() {
                *z = inv * *z;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::{DenseSolveCore, Solve};
    use faer::sparse::{SparseColMat, Triplet};

    /// A deterministic pseudo-random sequence in [-1, 1) (64-bit LCG, Knuth's MMIX constants).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// A random complex n x n matrix with a variable band: row i spans columns
    /// i - lower(i) ..= i + upper(i) (lower random in 1..=5, upper in 0..=5, 12 both in a
    /// few rows), every entry of the span present with a random value (zeros where `zero`
    /// says).
    fn random_banded(
        n: usize,
        seed: u64,
        zero: impl Fn(usize, usize) -> bool,
    ) -> SparseColMat<usize, c64> {
        let mut rng = Lcg(seed);
        let mut t = Vec::new();
        for i in 0..n {
            let wide = i % 17 == 5;
            let lo = if wide {
                12
            } else {
                1 + ((rng.next() + 1.0) * 2.5) as usize
            };
            let up = if wide {
                12
            } else {
                ((rng.next() + 1.0) * 3.0) as usize
            };
            for j in i.saturating_sub(lo)..=(i + up).min(n - 1) {
                let v = if zero(i, j) {
                    c64::new(0.0, 0.0)
                } else {
                    c64::new(rng.next(), rng.next())
                };
                t.push(Triplet::new(i, j, v));
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    fn dense(a: &SparseColMat<usize, c64>) -> Mat<c64> {
        a.as_ref().to_dense()
    }

    fn norm(m: &Mat<c64>) -> f64 {
        m.norm_l2()
    }

    /// Solve a x = b by the band LU and check the backward error and the agreement with
    /// faer's dense partial-pivoting LU.
    fn check_against_dense(a: &SparseColMat<usize, c64>, n_rhs: usize) {
        let n = a.nrows();
        let profile = BandProfile::new(a.symbolic()).unwrap();
        let lu = profile.factor(a.val()).unwrap();
        let mut rng = Lcg(99);
        let b = Mat::from_fn(n, n_rhs, |_, _| c64::new(rng.next(), rng.next()));
        let mut x = b.clone();
        lu.solve_in_place(&mut x);
        let ad = dense(a);
        // Backward error: ||A x - b|| / (||A|| ||x||) is of the order of the unit round-off
        // times a modest multiple of the band (the growth of partial pivoting within a band
        // is bounded by 2^(2 kl - 1) in theory, O(1) in practice); n * 1e-15 is generous.
        let residual = norm(&(&ad * &x - &b)) / (norm(&ad) * norm(&x));
        assert!(residual < n as f64 * 1e-15, "residual {residual:e}");
        // Forward error against the dense LU: both are backward stable, so they agree to
        // about cond(A) times the round-off.
        let dense_lu = ad.partial_piv_lu();
        let xd = dense_lu.solve(&b);
        let inv = dense_lu.inverse();
        let cond = norm(&ad) * norm(&inv);
        let forward = norm(&(&x - &xd)) / norm(&xd);
        assert!(
            forward < cond * n as f64 * 1e-15,
            "forward {forward:e}, cond {cond:e}"
        );
    }

    #[test]
    fn band_lu_matches_a_dense_lu_on_random_banded_matrices() {
        for (n, seed) in [(1, 1), (7, 2), (60, 3), (200, 4)] {
            check_against_dense(&random_banded(n, seed, |_, _| false), 5);
        }
    }

    #[test]
    fn band_lu_pivots_past_zero_diagonal_entries() {
        // A = P B with B banded and diagonally dominant (nonsingular), B(3q + 1, 3q) = 0 and
        // P exchanging rows 3q and 3q + 1: A(3q, 3q) = 0, so elimination without exchanges
        // fails in the first column.
        let n = 80;
        let b = random_banded(n, 5, |i, j| i % 3 == 1 && j + 1 == i);
        let swap = |i: usize| match i % 3 {
            0 if i + 1 < n => i + 1,
            1 => i - 1,
            _ => i,
        };
        let mut t = Vec::new();
        for j in 0..n {
            let col = b
                .as_ref()
                .row_idx_of_col_raw(j)
                .iter()
                .zip(b.as_ref().val_of_col(j));
            for (&i, &v) in col {
                let dominant = if i == j {
                    c64::new(50.0, 0.0)
                } else {
                    c64::new(0.0, 0.0)
                };
                t.push(Triplet::new(swap(i), j, v + dominant));
            }
        }
        let a = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
        assert_eq!(a.as_ref().to_dense()[(0, 0)], c64::new(0.0, 0.0));
        let profile = BandProfile::new(a.symbolic()).unwrap();
        let lu = profile.factor(a.val()).unwrap();
        assert_eq!(lu.pivots[0], 1);
        check_against_dense(&a, 3);
    }

    #[test]
    fn singular_matrices_are_errors() {
        // A zero column, and two equal rows (the second pivot is exactly zero).
        let zero_col = random_banded(30, 6, |_, j| j == 11);
        let profile = BandProfile::new(zero_col.symbolic()).unwrap();
        assert!(matches!(
            profile.factor(zero_col.val()),
            Err(TrackError::Singular(_))
        ));
        let one = c64::new(1.0, 0.5);
        let two = c64::new(2.0, -1.0);
        let t = [
            Triplet::new(0, 0, one),
            Triplet::new(0, 1, two),
            Triplet::new(1, 0, one),
            Triplet::new(1, 1, two),
        ];
        let a = SparseColMat::try_new_from_triplets(2, 2, &t).unwrap();
        let profile = BandProfile::new(a.symbolic()).unwrap();
        assert!(matches!(
            profile.factor(a.val()),
            Err(TrackError::Singular(_))
        ));
        let nan = [Triplet::new(0, 0, c64::new(f64::NAN, 0.0))];
        let a = SparseColMat::try_new_from_triplets(1, 1, &nan).unwrap();
        let profile = BandProfile::new(a.symbolic()).unwrap();
        assert!(profile.factor(a.val()).is_err());
    }

    #[test]
    fn wide_or_rectangular_patterns_have_no_band() {
        // An arrow matrix (first row and column full): the band is the whole matrix, n^2
        // entries for 3n nonzeros.
        let n = 200;
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, c64::new(4.0, 0.0)));
            if i > 0 {
                t.push(Triplet::new(0, i, c64::new(1.0, 0.0)));
                t.push(Triplet::new(i, 0, c64::new(1.0, 0.0)));
            }
        }
        let a = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
        assert!(matches!(
            BandProfile::new(a.symbolic()),
            Err(BandError::TooWide { .. })
        ));
        let t = [Triplet::new(0, 1, c64::new(1.0, 0.0))];
        let a = SparseColMat::try_new_from_triplets(2, 3, &t).unwrap();
        assert!(matches!(
            BandProfile::new(a.symbolic()),
            Err(BandError::Structure(_))
        ));
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_row_updates_give_the_same_bits_on_every_instruction_set() {
        let mut rng = Lcg(7);
        let y: Vec<c64> = (0..9)
            .map(|_| c64::new(rng.next(), rng.next() * 1e3))
            .collect();
        let x0: Vec<c64> = (0..9)
            .map(|_| c64::new(rng.next() * 1e-3, rng.next()))
            .collect();
        let a = c64::new(rng.next(), rng.next());
        let portable: Vec<c64> = x0.iter().zip(&y).map(|(&x, &y)| x - a * y).collect();
        let mut sse2 = x0.clone();
        Sse2::sub_scaled(&mut sse2, a, &y);
        assert_eq!(sse2, portable);
        if std::is_x86_feature_detected!("avx") {
            let mut avx = x0.clone();
            Avx::sub_scaled(&mut avx, a, &y);
            assert_eq!(avx, portable);
        }
    }

    #[test]
    fn a_uniform_band_has_the_zgbtrf_profile() {
        // For a uniform band (kl, ku) the profile is R(k) = k + kl and G(k) = k + kl + ku.
        let (n, kl, ku): (usize, usize, usize) = (40, 3, 2);
        let mut t = Vec::new();
        for i in 0..n {
            for j in i.saturating_sub(kl)..=(i + ku).min(n - 1) {
                t.push(Triplet::new(i, j, c64::new(1.0 + (i * j) as f64, 0.0)));
            }
        }
        let a = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
        let profile = BandProfile::new(a.symbolic()).unwrap();
        for k in 0..n {
            assert_eq!(profile.last_row[k], (k + kl).min(n - 1));
            assert_eq!(profile.last_col[k], (k + kl + ku).min(n - 1));
        }
        assert_eq!(profile.bandwidths(), (kl, kl + ku));
    }
}
