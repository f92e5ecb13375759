//! The polar-angle solution of the profile difference (module [`super::profile_difference`]):
//! the wheel surface point above a contact-plane abscissa x and its height, for one point
//! ([`Abscissa`]) and over a row of grid points ([`RowPasses`]).
//!
//! On the nominal circle the point lies at theta0 = asin(x/R); with the surface radius
//! rho(theta) the fixed-point step theta1 = asin(x / rho(theta0)) (asin expanded to second
//! order about theta0), a second step takes rho(theta2) on the secant through theta0 and
//! theta1, and the height is R - sqrt(rho^2 - x^2), written without cancellation as
//! (R^2 - rho^2 + x^2) / (R + sqrt(rho^2 - x^2)) (docs/physics.md, section 3.5).
//!
//! The row passes do the arithmetic of one row of a grid (everything but the map lookups,
//! which the caller does between the two passes) in separate loops over the row, four points
//! at a time with AVX where the CPU has it. Every lane performs the same IEEE-754 operations
//! in the same order as [`Abscissa`] (division and square root are correctly rounded in SIMD
//! as in scalar code, and no operation is fused), so the vector and scalar paths give the same
//! bits; the points after the last full group of four take the scalar path.

/// A contact-plane abscissa x with the y-independent parts of the polar-angle solution.
#[derive(Debug, Clone, Copy)]
pub(super) struct Abscissa {
    pub(super) x: f64,
    /// x / R.
    pub(super) a: f64,
    /// asin(x / R): the polar angle on the nominal circle.
    pub(super) theta0: f64,
    /// 1 / sqrt(1 - a^2).
    pub(super) inv_cos: f64,
}

impl Abscissa {
    pub(super) fn new(x: f64, radius: f64) -> Self {
        let a = x / radius;
        Self {
            x,
            a,
            theta0: a.asin(),
            inv_cos: 1.0 / (1.0 - a * a).sqrt(),
        }
    }

    /// asin(x / rho) = asin(a + e) with a = x/R, e = x/rho - x/R (|e| ~ x |r| / R^2), to
    /// second order in e (the third-order term is ~1e-15 rad).
    #[inline]
    pub(super) fn next_angle(&self, rho: f64) -> f64 {
        let e = self.x / rho - self.a;
        self.theta0 + e * self.inv_cos * (1.0 + 0.5 * self.a * e * self.inv_cos * self.inv_cos)
    }

    /// Height R - sqrt(rho^2 - x^2) of the surface point, from rho0 = rho(theta0) and
    /// rho1 = rho(theta1): a second step takes rho(theta2) on the secant through theta0 and
    /// theta1 (exact where the surface is linear in s there, as a map is between samples).
    #[inline]
    pub(super) fn height(&self, radius: f64, rho0: f64, theta1: f64, rho1: f64) -> f64 {
        let theta2 = self.next_angle(rho1);
        let rho = if theta1 != self.theta0 {
            rho1 + (rho1 - rho0) * (theta2 - theta1) / (theta1 - self.theta0)
        } else {
            rho1
        };
        // R - sqrt(rho^2 - x^2) = (R^2 - rho^2 + x^2) / (R + sqrt(rho^2 - x^2)), no cancellation.
        let root = (rho * rho - self.x * self.x).sqrt();
        ((radius - rho) * (radius + rho) + self.x * self.x) / (radius + root)
    }
}

/// Linear interpolation (1 - w) va + w vb, exactly va at w = 0 (the map's interpolation
/// along the arc, [`super::measured::SurfaceMap::value_at`]).
#[inline]
pub(super) fn lerp(va: f64, vb: f64, w: f64) -> f64 {
    if w == 0.0 {
        va
    } else {
        (1.0 - w) * va + w * vb
    }
}

/// The abscissae of a grid's columns as arrays (one entry per column) with what the two
/// evaluations of the surface need per column, and the buffers of one row.
///
/// Per column: f0, the flats' deviation at the first evaluation; with a map, w0 and w, the
/// first evaluation's weights in its arc interval (w0 = 0 where it has no interval: on a
/// sample or outside a short map, then va holds its value) and len, the interval's length.
/// Per point of a row (with a map): va, vb, the map at the interval's two sample rows, set by
/// the caller; the first step gives rho0, theta1, s1 and, with a map, w1 = w + ds / len and
/// v1 = lerp(va, vb, w1) (the second evaluation when it stays in the interval); the caller
/// then sets r1, the second evaluation's deviation, for the heights.
pub(super) struct RowPasses {
    x: Vec<f64>,
    a: Vec<f64>,
    theta0: Vec<f64>,
    inv_cos: Vec<f64>,
    f0: Vec<f64>,
    w0: Vec<f64>,
    w: Vec<f64>,
    len: Vec<f64>,
    /// The map at the first sample row of the interval (the value where there is none).
    pub(super) va: Vec<f64>,
    /// The map at the second sample row of the interval.
    pub(super) vb: Vec<f64>,
    /// rho0 = base + r0, r0 = f0 + lerp(va, vb, w0) with a map, f0 without.
    rho0: Vec<f64>,
    /// The first step's angle theta1.
    theta1: Vec<f64>,
    /// Arc s_c + R theta1 of the second evaluation.
    pub(super) s1: Vec<f64>,
    /// Weight w + R (theta1 - theta0) / len of the second evaluation in the first one's interval.
    pub(super) w1: Vec<f64>,
    /// lerp(va, vb, w1): the map at the second evaluation where w1 lies in [0, 1].
    pub(super) v1: Vec<f64>,
    /// Radial deviation r(theta1) of the second evaluation, set by the caller.
    pub(super) r1: Vec<f64>,
    /// Whether the AVX path is taken.
    avx: bool,
}

impl RowPasses {
    /// The columns `abscissae` with the flats' deviation `f0` at the first evaluation and,
    /// for a map, `weights` (w0, w, len) per column as in the type's documentation (any
    /// values without a map).
    pub(super) fn new(
        abscissae: &[Abscissa],
        f0: &[f64],
        weights: impl Iterator<Item = (f64, f64, f64)>,
    ) -> Self {
        let n = abscissae.len();
        assert_eq!(f0.len(), n, "one flats' deviation per column");
        let (mut w0, mut w, mut len) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for (a, b, c) in weights.take(n) {
            w0.push(a);
            w.push(b);
            len.push(c);
        }
        assert_eq!(len.len(), n, "one weight triple per column");
        Self {
            x: abscissae.iter().map(|a| a.x).collect(),
            a: abscissae.iter().map(|a| a.a).collect(),
            theta0: abscissae.iter().map(|a| a.theta0).collect(),
            inv_cos: abscissae.iter().map(|a| a.inv_cos).collect(),
            f0: f0.to_vec(),
            w0,
            w,
            len,
            va: vec![0.0; n],
            vb: vec![0.0; n],
            rho0: vec![0.0; n],
            theta1: vec![0.0; n],
            s1: vec![0.0; n],
            w1: vec![0.0; n],
            v1: vec![0.0; n],
            r1: vec![0.0; n],
            avx: avx_available(),
        }
    }

    /// Force the scalar path (tests).
    #[cfg(test)]
    pub(super) fn scalar_only(mut self) -> Self {
        self.avx = false;
        self
    }

    fn abscissa(&self, i: usize) -> Abscissa {
        Abscissa {
            x: self.x[i],
            a: self.a[i],
            theta0: self.theta0[i],
            inv_cos: self.inv_cos[i],
        }
    }

    /// The first step: rho0 = base + r0 (r0 = f0 + lerp(va, vb, w0) with `MAP`, else f0),
    /// theta1 = [`Abscissa::next_angle`] (rho0), s1 = s_c + R theta1 and, with `MAP`,
    /// w1 = w + R (theta1 - theta0) / len and v1 = lerp(va, vb, w1).
    pub(super) fn first_step<const MAP: bool>(&mut self, radius: f64, s_c_m: f64, base: f64) {
        let n = self.x.len();
        let mut done = 0;
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: the CPU has AVX (`avx_available`).
            done = unsafe { self.first_step_avx::<MAP>(radius, s_c_m, base) };
        }
        for i in done..n {
            let x = self.abscissa(i);
            let r0 = if MAP {
                self.f0[i] + lerp(self.va[i], self.vb[i], self.w0[i])
            } else {
                self.f0[i]
            };
            let rho0 = base + r0;
            let theta1 = x.next_angle(rho0);
            self.rho0[i] = rho0;
            self.theta1[i] = theta1;
            self.s1[i] = s_c_m + radius * theta1;
            if MAP {
                let ds = radius * (theta1 - x.theta0);
                let w1 = self.w[i] + ds / self.len[i];
                self.w1[i] = w1;
                self.v1[i] = lerp(self.va[i], self.vb[i], w1);
            }
        }
    }

    /// Heights [`Abscissa::height`] (R, rho0, theta1, base + r1) into `out` (one per column).
    pub(super) fn heights(&self, radius: f64, base: f64, out: &mut [f64]) {
        let n = self.x.len();
        assert_eq!(out.len(), n, "row length");
        let mut done = 0;
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: the CPU has AVX (`avx_available`).
            done = unsafe { self.heights_avx(radius, base, out) };
        }
        for (i, o) in out.iter_mut().enumerate().skip(done) {
            let rho1 = base + self.r1[i];
            *o = self
                .abscissa(i)
                .height(radius, self.rho0[i], self.theta1[i], rho1);
        }
    }

    /// [`RowPasses::first_step`] on the full groups of four; returns how many points it did.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn first_step_avx<const MAP: bool>(&mut self, radius: f64, s_c_m: f64, base: f64) -> usize {
        use std::arch::x86_64::*;
        let n4 = self.x.len() / 4 * 4;
        let (vr, vs, vbase) = (
            _mm256_set1_pd(radius),
            _mm256_set1_pd(s_c_m),
            _mm256_set1_pd(base),
        );
        let (half, one) = (_mm256_set1_pd(0.5), _mm256_set1_pd(1.0));
        for i in (0..n4).step_by(4) {
            // SAFETY: i + 4 <= n4 <= the length of every array (all have the row's length).
            unsafe {
                let ld = |v: &[f64]| _mm256_loadu_pd(v.as_ptr().add(i));
                let (x, a, theta0, inv_cos) = (
                    ld(&self.x),
                    ld(&self.a),
                    ld(&self.theta0),
                    ld(&self.inv_cos),
                );
                let (va, vb) = if MAP {
                    (ld(&self.va), ld(&self.vb))
                } else {
                    (_mm256_setzero_pd(), _mm256_setzero_pd())
                };
                let r0 = if MAP {
                    _mm256_add_pd(ld(&self.f0), lerp_avx(va, vb, ld(&self.w0), one))
                } else {
                    ld(&self.f0)
                };
                let rho0 = _mm256_add_pd(vbase, r0);
                let theta1 = next_angle_avx(x, a, theta0, inv_cos, rho0, half, one);
                _mm256_storeu_pd(self.rho0.as_mut_ptr().add(i), rho0);
                _mm256_storeu_pd(self.theta1.as_mut_ptr().add(i), theta1);
                let s1 = _mm256_add_pd(vs, _mm256_mul_pd(vr, theta1));
                _mm256_storeu_pd(self.s1.as_mut_ptr().add(i), s1);
                if MAP {
                    let ds = _mm256_mul_pd(vr, _mm256_sub_pd(theta1, theta0));
                    let w1 = _mm256_add_pd(ld(&self.w), _mm256_div_pd(ds, ld(&self.len)));
                    _mm256_storeu_pd(self.w1.as_mut_ptr().add(i), w1);
                    _mm256_storeu_pd(self.v1.as_mut_ptr().add(i), lerp_avx(va, vb, w1, one));
                }
            }
        }
        n4
    }

    /// [`RowPasses::heights`] on the full groups of four; returns how many points it did.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn heights_avx(&self, radius: f64, base: f64, out: &mut [f64]) -> usize {
        use std::arch::x86_64::*;
        let n4 = self.x.len() / 4 * 4;
        let (vr, vb) = (_mm256_set1_pd(radius), _mm256_set1_pd(base));
        let (half, one) = (_mm256_set1_pd(0.5), _mm256_set1_pd(1.0));
        for i in (0..n4).step_by(4) {
            // SAFETY: i + 4 <= n4 <= the length of every array and of `out` (checked by
            // `heights`).
            unsafe {
                let ld = |v: &[f64]| _mm256_loadu_pd(v.as_ptr().add(i));
                let (x, a, theta0, inv_cos) = (
                    ld(&self.x),
                    ld(&self.a),
                    ld(&self.theta0),
                    ld(&self.inv_cos),
                );
                let (rho0, theta1) = (ld(&self.rho0), ld(&self.theta1));
                let rho1 = _mm256_add_pd(vb, ld(&self.r1));
                let theta2 = next_angle_avx(x, a, theta0, inv_cos, rho1, half, one);
                // rho1 + (rho1 - rho0) * (theta2 - theta1) / (theta1 - theta0) where
                // theta1 != theta0 (unordered counts as different, as `!=` does), else rho1.
                let secant = _mm256_add_pd(
                    rho1,
                    _mm256_div_pd(
                        _mm256_mul_pd(_mm256_sub_pd(rho1, rho0), _mm256_sub_pd(theta2, theta1)),
                        _mm256_sub_pd(theta1, theta0),
                    ),
                );
                let moved = _mm256_cmp_pd::<_CMP_NEQ_UQ>(theta1, theta0);
                let rho = _mm256_blendv_pd(rho1, secant, moved);
                let xx = _mm256_mul_pd(x, x);
                let root = _mm256_sqrt_pd(_mm256_sub_pd(_mm256_mul_pd(rho, rho), xx));
                let h = _mm256_div_pd(
                    _mm256_add_pd(
                        _mm256_mul_pd(_mm256_sub_pd(vr, rho), _mm256_add_pd(vr, rho)),
                        xx,
                    ),
                    _mm256_add_pd(vr, root),
                );
                _mm256_storeu_pd(out.as_mut_ptr().add(i), h);
            }
        }
        n4
    }
}

/// [`lerp`] on four lanes: (1 - w) va + w vb, va where w = 0 (ordered equality, as `==`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
fn lerp_avx(
    va: std::arch::x86_64::__m256d,
    vb: std::arch::x86_64::__m256d,
    w: std::arch::x86_64::__m256d,
    one: std::arch::x86_64::__m256d,
) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    let mixed = _mm256_add_pd(
        _mm256_mul_pd(_mm256_sub_pd(one, w), va),
        _mm256_mul_pd(w, vb),
    );
    let at_first = _mm256_cmp_pd::<_CMP_EQ_OQ>(w, _mm256_setzero_pd());
    _mm256_blendv_pd(mixed, va, at_first)
}

/// [`Abscissa::next_angle`] on four lanes, the same operations in the same order:
/// theta0 + (e inv_cos) (1 + (((0.5 a) e) inv_cos) inv_cos), e = x / rho - a.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
fn next_angle_avx(
    x: std::arch::x86_64::__m256d,
    a: std::arch::x86_64::__m256d,
    theta0: std::arch::x86_64::__m256d,
    inv_cos: std::arch::x86_64::__m256d,
    rho: std::arch::x86_64::__m256d,
    half: std::arch::x86_64::__m256d,
    one: std::arch::x86_64::__m256d,
) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    let e = _mm256_sub_pd(_mm256_div_pd(x, rho), a);
    let second = _mm256_mul_pd(
        _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(half, a), e), inv_cos),
        inv_cos,
    );
    _mm256_add_pd(
        theta0,
        _mm256_mul_pd(_mm256_mul_pd(e, inv_cos), _mm256_add_pd(one, second)),
    )
}

/// Whether the AVX row passes can run (checked once per grid).
fn avx_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// The wheel radius of the sampling tests, m.
    pub(in crate::geometry) const RADIUS_M: f64 = 0.46;

    /// A deterministic pseudo-random sequence in [0, 1) (xorshift64*).
    pub(in crate::geometry) fn sequence(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        move || {
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// `n` unevenly spaced abscissae over [lo, hi].
    fn abscissae(n: usize, lo: f64, hi: f64, seed: u64) -> Vec<f64> {
        let mut rnd = sequence(seed);
        (0..n).map(|_| lo + (hi - lo) * rnd()).collect()
    }

    #[test]
    fn vector_and_scalar_row_passes_give_the_same_bits() {
        let r = RADIUS_M;
        let mut rnd = sequence(42);
        for n in 0..=11 {
            let xs = abscissae(n, -r / 3.0, r / 3.0, n as u64);
            let columns: Vec<Abscissa> = xs.iter().map(|&x| Abscissa::new(x, r)).collect();
            // Every third column on a sample (w0 = 0), the others inside an interval.
            let weights: Vec<(f64, f64, f64)> = (0..n)
                .map(|i| {
                    let w = rnd();
                    (if i % 3 == 1 { 0.0 } else { w }, w, 0.25e-3)
                })
                .collect();
            // Every third point on the nominal circle (theta1 = theta0: no secant step).
            let f0: Vec<f64> = (0..n)
                .map(|i| if i % 3 == 0 { 0.0 } else { -1e-5 * rnd() })
                .collect();
            let mut vector = RowPasses::new(&columns, &f0, weights.iter().copied());
            let mut scalar = RowPasses::new(&columns, &f0, weights.iter().copied()).scalar_only();
            for i in 0..n {
                let (va, vb) = if i % 3 == 0 {
                    (0.0, 0.0)
                } else {
                    (-0.3e-3 * rnd(), -0.3e-3 * rnd())
                };
                vector.va[i] = va;
                vector.vb[i] = vb;
            }
            scalar.va.clone_from(&vector.va);
            scalar.vb.clone_from(&vector.vb);
            vector.first_step::<true>(r, 1.3, r);
            scalar.first_step::<true>(r, 1.3, r);
            for (name, a, b) in [
                ("rho0", &vector.rho0, &scalar.rho0),
                ("theta1", &vector.theta1, &scalar.theta1),
                ("s1", &vector.s1, &scalar.s1),
                ("w1", &vector.w1, &scalar.w1),
                ("v1", &vector.v1, &scalar.v1),
            ] {
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(a), bits(b), "{name}, row of {n}");
            }
            for (i, v) in vector.r1.iter_mut().enumerate() {
                *v = if i % 3 == 0 { 0.0 } else { -0.3e-3 * rnd() };
            }
            scalar.r1.clone_from(&vector.r1);
            let (mut hv, mut hs) = (vec![0.0; n], vec![0.0; n]);
            // Without a map: rho0 from f0 alone.
            vector.first_step::<false>(r, 1.3, r);
            scalar.first_step::<false>(r, 1.3, r);
            assert_eq!(
                vector
                    .theta1
                    .iter()
                    .map(|x| x.to_bits())
                    .collect::<Vec<_>>(),
                scalar
                    .theta1
                    .iter()
                    .map(|x| x.to_bits())
                    .collect::<Vec<_>>(),
                "theta1 without a map, row of {n}"
            );
            vector.heights(r, r, &mut hv);
            scalar.heights(r, r, &mut hs);
            for (i, (a, b)) in hv.iter().zip(&hs).enumerate() {
                assert_eq!(a.to_bits(), b.to_bits(), "height {i} of a row of {n}");
            }
        }
    }
}
