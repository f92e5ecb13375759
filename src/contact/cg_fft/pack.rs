//! The convolution's spectral passes: the inverse transform's pack of two rows' Hermitian
//! spectra into one complex row, its inverse (the forward transform's unpack), and the
//! product of the spectrum with the symbol.
//!
//! After the inverse FFT along y the spectrum is column-major (column kx, length py, the rows
//! y in order). Rows a = 2m and b = 2m + 1 are packed as Z(k) = P_a(k) + i P_b(k) and
//! Z(-k) = conj P_a(k) + i conj P_b(k) (Brigham 1988, section 9.3), that is
//!
//! Z(k) = (a.re - b.im, a.im + b.re),  Z(px - k) = (a.re + b.im, b.re - a.im),
//!
//! for a = P_a(k), b = P_b(k), into row m of px complex values (Z(k) for k = 0..kl, Z(px - k)
//! for k = 1..=px - kl). It is a transpose: the two values (a, b) are adjacent in the column,
//! the outputs of one column go to one row each. The AVX2 build takes a block of row pairs
//! per column (one 16-byte load of (a, b) in f32, 32 bytes in f64; both outputs by two
//! shuffles, a sign flip and one addition, x - y computed as x + (-y), which IEEE 754
//! defines to be the same number), so a column's cache line serves the whole block; the
//! portable build is the plain loop. The symbol product (re k, im k) takes four f32 or two f64
//! values per AVX2 multiply. Both builds give the same bits (no fused operation in either).

use rustfft::FftNum;
use rustfft::num_complex::Complex;

/// The row pairs the AVX2 build takes per column: four pairs are one cache line of an f32
/// column and two of an f64 one.
#[cfg(target_arch = "x86_64")]
const BLOCK: usize = 4;

/// The floating-point types with a pack (f64, f32): the AVX2 build of the full pairs.
pub(super) trait Pack: FftNum {
    /// Packs pairs 0..full (both rows present) of `spec` into `pairs` with AVX2.
    ///
    /// # Safety
    /// The CPU must have AVX2; the sizes as checked by [`pack`].
    #[cfg(target_arch = "x86_64")]
    unsafe fn pack_full_avx2(
        spec: &[Complex<Self>],
        pairs: &mut [Complex<Self>],
        sizes: Sizes,
        full: usize,
    );

    /// `spec[i] *= symbol[i]` for the whole vector lanes, with AVX2; returns how many
    /// values it did.
    ///
    /// # Safety
    /// The CPU must have AVX2; spec and symbol of one length.
    #[cfg(target_arch = "x86_64")]
    unsafe fn multiply_avx2(spec: &mut [Complex<Self>], symbol: &[Self]) -> usize;

    /// Unpacks pairs 0..full (both rows present) of `pairs` into `spec` with AVX2.
    ///
    /// # Safety
    /// The CPU must have AVX2; the sizes as checked by [`unpack`].
    #[cfg(target_arch = "x86_64")]
    unsafe fn unpack_full_avx2(
        pairs: &[Complex<Self>],
        spec: &mut [Complex<Self>],
        sizes: Sizes,
        full: usize,
    );
}

/// The forward transform's unpack, the inverse of [`pack`]: row pair m of `pairs` (the
/// transform of z = p_a + i p_b, px values) into rows a = 2m, b = 2m + 1 of the column-major
/// `spec` (kl columns of py), P_a(k) = (Z(k) + conj Z(-k)) / 2 and
/// P_b(k) = -i (Z(k) - conj Z(-k)) / 2 (Brigham 1988, section 9.3), Z(-k) = Z(px - k) and
/// Z(0) for k = 0; rows 0..ny (row b alone absent for an odd ny). `avx2`: the CPU has AVX2
/// (the same bits either way).
pub(super) fn unpack<T: Pack>(
    pairs: &[Complex<T>],
    spec: &mut [Complex<T>],
    sizes: Sizes,
    ny: usize,
    avx2: bool,
) {
    let Sizes { px, py, kl } = sizes;
    let n_pairs = checked_pairs("unpack", sizes, ny, spec.len(), pairs.len());
    let first = avx2_pairs(ny, avx2, |full| {
        // SAFETY: `avx2_pairs` calls this only when the caller detected AVX2; the sizes
        // are checked above.
        unsafe { T::unpack_full_avx2(pairs, spec, sizes, full) }
    });
    let half = T::from_f64(0.5).expect("0.5 is a float");
    for m in first..n_pairs {
        let z = &pairs[m * px..(m + 1) * px];
        let (ra, rb) = (2 * m, (2 * m + 1 < ny).then_some(2 * m + 1));
        let unpack = |col: &mut [Complex<T>], zk: Complex<T>, zn: Complex<T>| {
            let zc = zn.conj();
            col[ra] = (zk + zc) * half;
            if let Some(rb) = rb {
                let d = (zk - zc) * half;
                col[rb] = Complex::new(d.im, -d.re);
            }
        };
        // k = 0 pairs with itself; k = 1..kl with px - k (plain slice iterators: a chained
        // one costs a state test per element).
        let mut cols = spec[..kl * py].chunks_exact_mut(py);
        if let Some(col) = cols.next() {
            unpack(col, z[0], z[0]);
        }
        for (col, (&zk, &zn)) in cols.zip(z[1..kl].iter().zip(z[px + 1 - kl..].iter().rev())) {
            unpack(col, zk, zn);
        }
    }
}

/// `spec[i] = spec[i] * symbol[i]` (a complex value times a real one: (re k, im k)), the
/// spectrum times the convolution's symbol. `avx2`: the CPU has AVX2 (the same products,
/// the same bits).
pub(super) fn multiply<T: Pack>(spec: &mut [Complex<T>], symbol: &[T], avx2: bool) {
    assert_eq!(
        spec.len(),
        symbol.len(),
        "multiply: spectrum and symbol lengths"
    );
    let mut first = 0;
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: the caller detected AVX2; the lengths are checked above.
        first = unsafe { T::multiply_avx2(spec, symbol) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = avx2;
    for (s, &k) in spec[first..].iter_mut().zip(&symbol[first..]) {
        *s = *s * k;
    }
}

/// The number of row pairs of a pack or unpack of rows 0..ny, after checking the sizes
/// (kl columns of py in `spec`, px values per pair in `pairs`); `what` names the pass.
fn checked_pairs(what: &str, sizes: Sizes, ny: usize, spec_len: usize, pairs_len: usize) -> usize {
    let Sizes { px, py, kl } = sizes;
    let n_pairs = ny.div_ceil(2);
    assert!(
        kl <= px && px < 2 * kl && ny <= py && spec_len >= kl * py && pairs_len >= n_pairs * px,
        "{what}: sizes {sizes:?}, ny {ny}, spec {spec_len}, pairs {pairs_len}"
    );
    n_pairs
}

/// Runs `full(ny / 2)` (the AVX2 build on the full row pairs) when `avx2`, and returns the
/// first pair left to the portable loop (ny / 2, or 0 without AVX2).
fn avx2_pairs(ny: usize, avx2: bool, full: impl FnOnce(usize)) -> usize {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        full(ny / 2);
        return ny / 2;
    }
    let _ = (avx2, full);
    0
}

/// The grid sizes of a pack: px (row length), py (column length), kl (columns kept).
#[derive(Clone, Copy, Debug)]
pub(super) struct Sizes {
    pub px: usize,
    pub py: usize,
    pub kl: usize,
}

/// Packs rows 0..ny of the column-major `spec` (kl columns of py) pairwise into `pairs`
/// (ceil(ny / 2) rows of px); the last pair of an odd ny has row a alone (b = 0). `avx2`:
/// the CPU has AVX2 (the same bits either way).
pub(super) fn pack<T: Pack>(
    spec: &[Complex<T>],
    pairs: &mut [Complex<T>],
    sizes: Sizes,
    ny: usize,
    avx2: bool,
) {
    let px = sizes.px;
    let n_pairs = checked_pairs("pack", sizes, ny, spec.len(), pairs.len());
    let first = avx2_pairs(ny, avx2, |full| {
        // SAFETY: `avx2_pairs` calls this only when the caller detected AVX2; the sizes
        // are checked above.
        unsafe { T::pack_full_avx2(spec, pairs, sizes, full) }
    });
    for m in first..n_pairs {
        pack_pair(spec, &mut pairs[m * px..(m + 1) * px], sizes, m, ny);
    }
}

/// Row pair m into z (px values): the portable build.
fn pack_pair<T: FftNum>(
    spec: &[Complex<T>],
    z: &mut [Complex<T>],
    sizes: Sizes,
    m: usize,
    ny: usize,
) {
    let Sizes { py, kl, .. } = sizes;
    let (ra, rb) = (2 * m, (2 * m + 1 < ny).then_some(2 * m + 1));
    let (low, high) = z.split_at_mut(kl);
    // k = 0..kl, then the mirrored k = 1..=px-kl into px - k.
    let cols = spec[..kl * py].chunks_exact(py);
    // The columns from k = 1 (not `cols.skip(1)`: a skipping iterator zips slower).
    let cols1 = spec[py.min(spec.len())..].chunks_exact(py);
    match rb {
        Some(rb) => {
            for (zk, col) in low.iter_mut().zip(cols) {
                let (a, b) = (col[ra], col[rb]);
                *zk = Complex::new(a.re - b.im, a.im + b.re);
            }
            for (zn, col) in high.iter_mut().rev().zip(cols1) {
                let (a, b) = (col[ra], col[rb]);
                *zn = Complex::new(a.re + b.im, b.re - a.im);
            }
        }
        None => {
            for (zk, col) in low.iter_mut().zip(cols) {
                *zk = col[ra];
            }
            for (zn, col) in high.iter_mut().rev().zip(cols1) {
                *zn = col[ra].conj();
            }
        }
    }
}

/// `Pack` for a float type: each method forwards to its AVX2 kernel in [`avx2`].
#[cfg(target_arch = "x86_64")]
macro_rules! pack_by_avx2 {
    ($t:ty, $pack:ident, $multiply:ident, $unpack:ident) => {
        impl Pack for $t {
            unsafe fn pack_full_avx2(
                spec: &[Complex<$t>],
                pairs: &mut [Complex<$t>],
                sizes: Sizes,
                full: usize,
            ) {
                // SAFETY: forwarded from the caller.
                unsafe { avx2::$pack(spec, pairs, sizes, full) }
            }

            unsafe fn multiply_avx2(spec: &mut [Complex<$t>], symbol: &[$t]) -> usize {
                // SAFETY: forwarded from the caller.
                unsafe { avx2::$multiply(spec, symbol) }
            }

            unsafe fn unpack_full_avx2(
                pairs: &[Complex<$t>],
                spec: &mut [Complex<$t>],
                sizes: Sizes,
                full: usize,
            ) {
                // SAFETY: forwarded from the caller.
                unsafe { avx2::$unpack(pairs, spec, sizes, full) }
            }
        }
    };
}

#[cfg(target_arch = "x86_64")]
pack_by_avx2!(f32, pack_f32, multiply_f32, unpack_f32);
#[cfg(target_arch = "x86_64")]
pack_by_avx2!(f64, pack_f64, multiply_f64, unpack_f64);

#[cfg(not(target_arch = "x86_64"))]
impl Pack for f32 {}

#[cfg(not(target_arch = "x86_64"))]
impl Pack for f64 {}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{BLOCK, Sizes};
    use rustfft::num_complex::Complex;
    use std::arch::x86_64::*;

    /// Lanes (a.re, a.im, b.re, b.im) -> (a.re, a.im, a.re, b.re) and (b.im, b.re, b.im,
    /// a.im): the operands of Z(k) and Z(px - k), the second with lanes 0 and 3 negated.
    const FIRST: i32 = 0b10_00_01_00;
    const SECOND: i32 = 0b01_11_10_11;
    /// 64-bit lanes (0, 1, 2, 3) -> (0, 2, 3, 1).
    const ORDER: i32 = 0b01_11_10_00;

    /// The f32 pack of pairs 0..full (`Pack::pack_full_avx2`): the mirrored columns
    /// k = 1..=px - kl two at a time (Z(k), Z(k + 1) and Z(px - k - 1), Z(px - k) are
    /// adjacent: one 16-byte store each), the others one at a time.
    ///
    /// # Safety
    /// AVX2; spec holds kl columns of py >= 2 full values, pairs full rows of px, kl <= px.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn pack_f32(
        spec: &[Complex<f32>],
        pairs: &mut [Complex<f32>],
        sizes: Sizes,
        full: usize,
    ) {
        let Sizes { px, py, kl } = sizes;
        let hi_last = px - kl;
        let s = spec.as_ptr() as *const f32;
        let z = pairs.as_mut_ptr() as *mut f32;
        let sign = _mm_set_ps(-0.0, 0.0, 0.0, -0.0);
        let sign2 = _mm256_set_m128(sign, sign);
        let mut m0 = 0;
        while m0 < full {
            let m1 = (m0 + BLOCK).min(full);
            // SAFETY (every block below): columns k < kl, rows 2m + 1 < 2 full <= py; rows
            // m < full, positions k, k + 1 < kl and px - k - 1, px - k < px.
            // Z(k) alone: k = 0 and k = px - kl + 1..kl.
            for k in std::iter::once(0).chain(hi_last + 1..kl) {
                unsafe {
                    let col = s.add(2 * k * py);
                    for m in m0..m1 {
                        let v = _mm_loadu_ps(col.add(4 * m));
                        let x = _mm_shuffle_ps::<FIRST>(v, v);
                        let y = _mm_xor_ps(_mm_shuffle_ps::<SECOND>(v, v), sign);
                        let r = _mm_castps_si128(_mm_add_ps(x, y));
                        (z.add(2 * (m * px + k)) as *mut i64).write_unaligned(_mm_cvtsi128_si64(r));
                    }
                }
            }
            // Z(k) and Z(px - k), two columns at a time.
            let mut k = 1;
            while k < hi_last {
                unsafe {
                    let (col, col1) = (s.add(2 * k * py), s.add(2 * (k + 1) * py));
                    for m in m0..m1 {
                        let v = _mm256_set_m128(
                            _mm_loadu_ps(col1.add(4 * m)),
                            _mm_loadu_ps(col.add(4 * m)),
                        );
                        let x = _mm256_shuffle_ps::<FIRST>(v, v);
                        let y = _mm256_xor_ps(_mm256_shuffle_ps::<SECOND>(v, v), sign2);
                        // (Z(k), Z(px - k), Z(k + 1), Z(px - k - 1)) -> (Z(k), Z(k + 1),
                        // Z(px - k - 1), Z(px - k)).
                        let r =
                            _mm256_permute4x64_pd::<ORDER>(_mm256_castps_pd(_mm256_add_ps(x, y)));
                        let row = z.add(2 * m * px) as *mut f64;
                        _mm_storeu_pd(row.add(k), _mm256_castpd256_pd128(r));
                        _mm_storeu_pd(row.add(px - k - 1), _mm256_extractf128_pd::<1>(r));
                    }
                }
                k += 2;
            }
            if k == hi_last {
                unsafe {
                    let col = s.add(2 * k * py);
                    for m in m0..m1 {
                        let v = _mm_loadu_ps(col.add(4 * m));
                        let x = _mm_shuffle_ps::<FIRST>(v, v);
                        let y = _mm_xor_ps(_mm_shuffle_ps::<SECOND>(v, v), sign);
                        let r = _mm_castps_si128(_mm_add_ps(x, y));
                        let row = z.add(2 * m * px);
                        (row.add(2 * k) as *mut i64).write_unaligned(_mm_cvtsi128_si64(r));
                        (row.add(2 * (px - k)) as *mut i64)
                            .write_unaligned(_mm_extract_epi64::<1>(r));
                    }
                }
            }
            m0 = m1;
        }
    }

    /// (zk.re, zk.im) -> (zk.re, zk.im, zk.im, zk.re): the unpack's operands, the second
    /// (Z(-k)) with lanes 1 and 3 negated, the result with lane 3 negated.
    const UNPACK: i32 = 0b00_01_01_00;

    /// The f32 unpack of pairs 0..full (`Pack::unpack_full_avx2`): (a, b) =
    /// ((zk.re + zn.re) / 2, (zk.im + (-zn.im)) / 2, (zk.im + zn.im) / 2, -((zk.re + (-zn.re)) / 2))
    /// for zk = Z(k), zn = Z(-k), the portable build's operations (x - y as x + (-y)).
    ///
    /// # Safety
    /// AVX2; pairs holds full rows of px, spec kl columns of py >= 2 full values, kl <= px.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn unpack_f32(
        pairs: &[Complex<f32>],
        spec: &mut [Complex<f32>],
        sizes: Sizes,
        full: usize,
    ) {
        let Sizes { px, py, kl } = sizes;
        let z = pairs.as_ptr() as *const f32;
        let s = spec.as_mut_ptr() as *mut f32;
        let (sign_n, sign_out) = (
            _mm_set_ps(-0.0, 0.0, -0.0, 0.0),
            _mm_set_ps(-0.0, 0.0, 0.0, 0.0),
        );
        let half = _mm_set1_ps(0.5);
        let mut m0 = 0;
        while m0 < full {
            let m1 = (m0 + BLOCK).min(full);
            for k in 0..kl {
                let kn = if k == 0 { 0 } else { px - k };
                // SAFETY: k, kn < px in rows m < full; column k < kl, rows 2m + 1 < py.
                unsafe {
                    let col = s.add(2 * k * py);
                    for m in m0..m1 {
                        let row = z.add(2 * m * px);
                        let zk =
                            _mm_castsi128_ps(_mm_loadl_epi64(row.add(2 * k) as *const __m128i));
                        let zn =
                            _mm_castsi128_ps(_mm_loadl_epi64(row.add(2 * kn) as *const __m128i));
                        let a = _mm_shuffle_ps::<UNPACK>(zk, zk);
                        let b = _mm_xor_ps(_mm_shuffle_ps::<UNPACK>(zn, zn), sign_n);
                        let r = _mm_xor_ps(_mm_mul_ps(_mm_add_ps(a, b), half), sign_out);
                        _mm_storeu_ps(col.add(4 * m), r);
                    }
                }
            }
            m0 = m1;
        }
    }

    /// The f64 unpack of pairs 0..full (`Pack::unpack_full_avx2`), as [`unpack_f32`].
    ///
    /// # Safety
    /// As [`unpack_f32`].
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn unpack_f64(
        pairs: &[Complex<f64>],
        spec: &mut [Complex<f64>],
        sizes: Sizes,
        full: usize,
    ) {
        let Sizes { px, py, kl } = sizes;
        let z = pairs.as_ptr() as *const f64;
        let s = spec.as_mut_ptr() as *mut f64;
        let (sign_n, sign_out) = (
            _mm256_set_pd(-0.0, 0.0, -0.0, 0.0),
            _mm256_set_pd(-0.0, 0.0, 0.0, 0.0),
        );
        let half = _mm256_set1_pd(0.5);
        let mut m0 = 0;
        while m0 < full {
            let m1 = (m0 + BLOCK).min(full);
            for k in 0..kl {
                let kn = if k == 0 { 0 } else { px - k };
                // SAFETY: as in `unpack_f32`.
                unsafe {
                    let col = s.add(2 * k * py);
                    for m in m0..m1 {
                        let row = z.add(2 * m * px);
                        let zk = _mm256_castpd128_pd256(_mm_loadu_pd(row.add(2 * k)));
                        let zn = _mm256_castpd128_pd256(_mm_loadu_pd(row.add(2 * kn)));
                        let a = _mm256_permute4x64_pd::<UNPACK>(zk);
                        let b = _mm256_xor_pd(_mm256_permute4x64_pd::<UNPACK>(zn), sign_n);
                        let r = _mm256_xor_pd(_mm256_mul_pd(_mm256_add_pd(a, b), half), sign_out);
                        _mm256_storeu_pd(col.add(4 * m), r);
                    }
                }
            }
            m0 = m1;
        }
    }

    /// The f32 symbol product (`Pack::multiply_avx2`), four values per step.
    ///
    /// # Safety
    /// AVX2; spec and symbol of one length.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn multiply_f32(spec: &mut [Complex<f32>], symbol: &[f32]) -> usize {
        let n = spec.len().min(symbol.len()) / 4 * 4;
        let s = spec.as_mut_ptr() as *mut f32;
        for i in (0..n).step_by(4) {
            // SAFETY: values i..i + 4 <= n of both.
            unsafe {
                let k = _mm_loadu_ps(symbol.as_ptr().add(i));
                let k2 = _mm256_set_m128(_mm_unpackhi_ps(k, k), _mm_unpacklo_ps(k, k));
                let v = _mm256_loadu_ps(s.add(2 * i));
                _mm256_storeu_ps(s.add(2 * i), _mm256_mul_ps(v, k2));
            }
        }
        n
    }

    /// The f64 symbol product (`Pack::multiply_avx2`), two values per step.
    ///
    /// # Safety
    /// AVX2; spec and symbol of one length.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn multiply_f64(spec: &mut [Complex<f64>], symbol: &[f64]) -> usize {
        let n = spec.len().min(symbol.len()) / 2 * 2;
        let s = spec.as_mut_ptr() as *mut f64;
        for i in (0..n).step_by(2) {
            // SAFETY: values i..i + 2 <= n of both.
            unsafe {
                let k = _mm_loadu_pd(symbol.as_ptr().add(i));
                let k2 = _mm256_permute4x64_pd::<0b01_01_00_00>(_mm256_castpd128_pd256(k));
                let v = _mm256_loadu_pd(s.add(2 * i));
                _mm256_storeu_pd(s.add(2 * i), _mm256_mul_pd(v, k2));
            }
        }
        n
    }

    /// The f64 pack of pairs 0..full (`Pack::pack_full_avx2`).
    ///
    /// # Safety
    /// As [`pack_f32`].
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn pack_f64(
        spec: &[Complex<f64>],
        pairs: &mut [Complex<f64>],
        sizes: Sizes,
        full: usize,
    ) {
        let Sizes { px, py, kl } = sizes;
        let hi_last = px - kl;
        let s = spec.as_ptr() as *const f64;
        let z = pairs.as_mut_ptr() as *mut f64;
        let sign = _mm256_set_pd(-0.0, 0.0, 0.0, -0.0);
        let mut m0 = 0;
        while m0 < full {
            let m1 = (m0 + BLOCK).min(full);
            for k in 0..kl {
                // SAFETY: as in `pack_f32`.
                unsafe {
                    let col = s.add(2 * k * py);
                    for m in m0..m1 {
                        let v = _mm256_loadu_pd(col.add(4 * m));
                        let x = _mm256_permute4x64_pd::<FIRST>(v);
                        let y = _mm256_xor_pd(_mm256_permute4x64_pd::<SECOND>(v), sign);
                        let r = _mm256_add_pd(x, y);
                        let row = z.add(2 * m * px);
                        _mm_storeu_pd(row.add(2 * k), _mm256_castpd256_pd128(r));
                        if k >= 1 && k <= hi_last {
                            _mm_storeu_pd(row.add(2 * (px - k)), _mm256_extractf128_pd::<1>(r));
                        }
                    }
                }
            }
            m0 = m1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A column-major spectrum of kl columns of py with every value distinct, both signs,
    /// and some exact zeros and ties (a.re = b.im) so that the sign of a zero difference is
    /// tested too.
    fn spectrum<T: FftNum + From<f32>>(kl: usize, py: usize) -> Vec<Complex<T>> {
        (0..kl * py)
            .map(|i| {
                let re = ((i * 7919) % 23) as f32 - 11.0 + 0.37 * (i as f32).sin();
                let im = if i % 5 == 0 {
                    0.0
                } else if i % 7 == 0 {
                    re
                } else {
                    ((i * 104_729) % 19) as f32 * 0.61 - 5.0
                };
                Complex::new(T::from(re), T::from(im))
            })
            .collect()
    }

    /// The pack of the explicit formulas, row by row (the definition the builds follow).
    fn reference<T: FftNum>(spec: &[Complex<T>], s: Sizes, ny: usize) -> Vec<Complex<T>> {
        let mut z = vec![Complex::new(T::zero(), T::zero()); ny.div_ceil(2) * s.px];
        for m in 0..ny.div_ceil(2) {
            for k in 0..s.kl {
                let a = spec[k * s.py + 2 * m];
                let b = if 2 * m + 1 < ny {
                    spec[k * s.py + 2 * m + 1]
                } else {
                    Complex::new(T::zero(), T::zero())
                };
                if 2 * m + 1 < ny {
                    z[m * s.px + k] = Complex::new(a.re - b.im, a.im + b.re);
                    if k >= 1 && k <= s.px - s.kl {
                        z[m * s.px + s.px - k] = Complex::new(a.re + b.im, b.re - a.im);
                    }
                } else {
                    z[m * s.px + k] = a;
                    if k >= 1 && k <= s.px - s.kl {
                        z[m * s.px + s.px - k] = a.conj();
                    }
                }
            }
        }
        z
    }

    fn bits<T: FftNum>(z: &[Complex<T>]) -> Vec<String> {
        z.iter().map(|c| format!("{:?}", (c.re, c.im))).collect()
    }

    /// Both builds equal the formulas bit for bit (signed zeros included, `{:?}` prints
    /// -0.0), in f32 and f64, on even and odd px, even and odd ny, and ny < py, and with
    /// fewer and more pairs than one AVX2 block.
    #[test]
    fn builds_equal_the_formulas_bit_for_bit() {
        fn check<T: Pack + From<f32>>() {
            for (px, py, ny) in [
                (192, 128, 64),
                (192, 128, 63),
                (14, 10, 5),
                (7, 5, 5),
                (9, 6, 6),
                (16, 18, 9),
                (2, 2, 1),
                (1, 4, 4),
            ] {
                let s = Sizes {
                    px,
                    py,
                    kl: px / 2 + 1,
                };
                let spec = spectrum::<T>(s.kl, py);
                let want = bits(&reference(&spec, s, ny));
                for avx2 in [false, std::is_x86_feature_detected!("avx2")] {
                    let mut z = vec![Complex::new(T::zero(), T::zero()); ny.div_ceil(2) * px];
                    pack(&spec, &mut z, s, ny, avx2);
                    assert_eq!(bits(&z), want, "px {px} py {py} ny {ny} avx2 {avx2}");
                }
            }
        }
        check::<f32>();
        check::<f64>();
    }

    /// The unpack's builds equal the plain formulas bit for bit, on the pack test's grids.
    #[test]
    fn unpack_builds_equal_the_formulas_bit_for_bit() {
        fn check<T: Pack + From<f32>>() {
            for (px, py, ny) in [
                (192usize, 128usize, 64usize),
                (192, 128, 63),
                (14, 10, 5),
                (7, 5, 5),
                (9, 6, 6),
                (2, 2, 1),
                (1, 4, 4),
            ] {
                let s = Sizes {
                    px,
                    py,
                    kl: px / 2 + 1,
                };
                let pairs = spectrum::<T>(ny.div_ceil(2), px);
                let half = T::from(0.5);
                let mut want = vec![Complex::new(T::zero(), T::zero()); s.kl * py];
                for m in 0..ny.div_ceil(2) {
                    for k in 0..s.kl {
                        let zk = pairs[m * px + k];
                        let zn = pairs[m * px + if k == 0 { 0 } else { px - k }];
                        want[k * py + 2 * m] =
                            Complex::new((zk.re + zn.re) * half, (zk.im - zn.im) * half);
                        if 2 * m + 1 < ny {
                            want[k * py + 2 * m + 1] =
                                Complex::new((zk.im + zn.im) * half, -((zk.re - zn.re) * half));
                        }
                    }
                }
                for avx2 in [false, std::is_x86_feature_detected!("avx2")] {
                    let mut got = vec![Complex::new(T::zero(), T::zero()); s.kl * py];
                    unpack(&pairs, &mut got, s, ny, avx2);
                    assert_eq!(
                        bits(&got),
                        bits(&want),
                        "px {px} py {py} ny {ny} avx2 {avx2}"
                    );
                }
            }
        }
        check::<f32>();
        check::<f64>();
    }

    /// The symbol product's builds equal (re k, im k) bit for bit, on lengths with and
    /// without a remainder after the vector lanes.
    #[test]
    fn symbol_products_equal_bit_for_bit() {
        fn check<T: Pack + From<f32>>() {
            for n in [0, 1, 3, 4, 5, 8, 13, 97 * 128] {
                let spec = spectrum::<T>(n, 1);
                let symbol: Vec<T> = (0..n)
                    .map(|i| T::from(((i * 31) % 17) as f32 * 0.13 - 1.0))
                    .collect();
                let want: Vec<Complex<T>> = spec
                    .iter()
                    .zip(&symbol)
                    .map(|(c, &k)| Complex::new(c.re * k, c.im * k))
                    .collect();
                for avx2 in [false, std::is_x86_feature_detected!("avx2")] {
                    let mut got = spec.clone();
                    multiply(&mut got, &symbol, avx2);
                    assert_eq!(bits(&got), bits(&want), "n {n} avx2 {avx2}");
                }
            }
        }
        check::<f32>();
        check::<f64>();
    }
}
