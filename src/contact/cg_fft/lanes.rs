//! The constrained CG's passes over the grid ([`super::solve_cg`]) as fixed-order multi-lane
//! sums, so that they vectorise.
//!
//! A plain f64 sum `s += x_i` is one serial dependency chain: the compiler may not reorder
//! IEEE additions, so it neither vectorises nor overlaps them (one add per add latency, ~4
//! cycles). Here element i goes to lane i mod [`LANES`] (the last, partial chunk to the first
//! lanes), each lane summed in index order, and the lanes combined pairwise,
//! ((l0 + l1) + (l2 + l3)) + ((l4 + l5) + (l6 + l7)): a fixed order, so the result depends on
//! the data alone (not on the machine, the threads or the SIMD width), and it is a sum of
//! eight recursive sums whose rounding error is bounded by (n / 8 + 3) u sum |x_i| (u = 2^-53;
//! Higham, Accuracy and Stability of Numerical Algorithms, 2002, section 4.2), below the plain
//! sum's (n - 1) u sum |x_i|. The masks of the loaded set (p > 0) are branch-free selects.
//!
//! Each pass is compiled twice from the same source: portable (SSE2 on x86_64), and with AVX2
//! enabled when the CPU has it (detected once per solve, [`Passes::detect`]). Rust does not
//! contract a * b + c into a fused multiply-add, so both compute the same IEEE operations in
//! the same order and agree bit for bit (unit test).

/// Lanes of the sums: two AVX2 vectors of four f64, four SSE2 vectors of two.
pub(super) const LANES: usize = 8;

/// The passes, dispatched to the AVX2 or the portable build.
#[derive(Debug, Clone, Copy)]
pub(super) struct Passes {
    /// Whether the CPU has AVX2.
    #[cfg(target_arch = "x86_64")]
    avx2: bool,
}

/// Sums of the gap pass ([`Passes::gap`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct GapSums {
    /// Loaded elements (p > 0).
    pub loaded: usize,
    /// Sum of the squared gap over the loaded elements, m^2.
    pub squares: f64,
    /// Unloaded elements whose gap is below the limit.
    pub violations: usize,
}

/// Sums of the step-length pass ([`Passes::step_sums`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct StepSums {
    /// g't.
    pub num: f64,
    /// (A t - mean)'t.
    pub den: f64,
    /// sum t.
    pub t_sum: f64,
}

/// Sums of the starting scale ([`Passes::start_sums`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct StartSums {
    /// p'(delta0 - h).
    pub num: f64,
    /// sum p.
    pub sum: f64,
    /// p'u.
    pub pu: f64,
}

/// Defines a pass: the dispatching method `$name`, its AVX2 build `$avx2` and its portable
/// build `$lanes` (an `#[inline(always)]` function written once, which `$avx2` compiles with
/// AVX2 enabled); or, after `explicit`, the dispatch to an AVX2 kernel written with
/// intrinsics (module `avx2`).
macro_rules! pass {
    ($(#[$doc:meta])* explicit $name:ident, $avx2:path, $lanes:ident ($($arg:ident : $ty:ty),*) -> $ret:ty) => {
        impl Passes {
            $(#[$doc])*
            #[allow(clippy::too_many_arguments)]
            pub(super) fn $name(self, $($arg: $ty),*) -> $ret {
                #[cfg(target_arch = "x86_64")]
                if self.avx2 {
                    // SAFETY: the CPU has AVX2 (`Passes::detect`).
                    return unsafe { $avx2($($arg),*) };
                }
                $lanes($($arg),*)
            }
        }
    };
    ($(#[$doc:meta])* $name:ident, $avx2:ident, $lanes:ident ($($arg:ident : $ty:ty),*) $(-> $ret:ty)?) => {
        impl Passes {
            $(#[$doc])*
            #[allow(clippy::too_many_arguments)]
            pub(super) fn $name(self, $($arg: $ty),*) $(-> $ret)? {
                #[cfg(target_arch = "x86_64")]
                if self.avx2 {
                    // SAFETY: the CPU has AVX2 (`Passes::detect`).
                    return unsafe { $avx2($($arg),*) };
                }
                $lanes($($arg),*)
            }
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        fn $avx2($($arg: $ty),*) $(-> $ret)? {
            $lanes($($arg),*)
        }
    };
}

impl Passes {
    /// The passes for this CPU.
    pub(super) fn detect() -> Self {
        Self {
            #[cfg(target_arch = "x86_64")]
            avx2: std::is_x86_feature_detected!("avx2"),
        }
    }

    /// The portable build, whatever the CPU.
    #[cfg(test)]
    fn portable() -> Self {
        Self {
            #[cfg(target_arch = "x86_64")]
            avx2: false,
        }
    }
}

/// The lanes combined in the fixed pairwise order of the module documentation.
#[inline(always)]
fn combine(l: [f64; LANES]) -> f64 {
    ((l[0] + l[1]) + (l[2] + l[3])) + ((l[4] + l[5]) + (l[6] + l[7]))
}

/// 1 where p > 0 (the loaded set), else 0, as f64 (the counts are lane sums of these: exact
/// below 2^53): a select, not a branch.
#[inline(always)]
fn on(p: f64) -> f64 {
    if p > 0.0 { 1.0 } else { 0.0 }
}

/// v where p > 0, else 0.
#[inline(always)]
fn masked(v: f64, p: f64) -> f64 {
    if p > 0.0 { v } else { 0.0 }
}

/// A lane count as an integer (an exact sum of ones and zeros).
#[inline(always)]
fn count(c: [f64; LANES]) -> usize {
    combine(c) as usize
}

pass!(
    /// sum v_i.
    sum, sum_avx2, sum_lanes(v: &[f64]) -> f64
);

#[inline(always)]
fn sum_lanes(v: &[f64]) -> f64 {
    let mut l = [0.0; LANES];
    let (chunks, rest) = v.as_chunks::<LANES>();
    for c in chunks {
        for j in 0..LANES {
            l[j] += c[j];
        }
    }
    for (lj, &x) in l.iter_mut().zip(rest) {
        *lj += x;
    }
    combine(l)
}

pass!(
    /// sum a_i b_i over the common length.
    dot, dot_avx2, dot_lanes(a: &[f64], b: &[f64]) -> f64
);

#[inline(always)]
fn dot_lanes(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (ca, ra) = a[..n].as_chunks::<LANES>();
    let (cb, rb) = b[..n].as_chunks::<LANES>();
    let mut l = [0.0; LANES];
    for (x, y) in ca.iter().zip(cb) {
        for j in 0..LANES {
            l[j] += x[j] * y[j];
        }
    }
    for ((lj, &x), &y) in l.iter_mut().zip(ra).zip(rb) {
        *lj += x * y;
    }
    combine(l)
}

pass!(
    /// sum of v_i over the loaded set (p_i > 0), over the common length.
    masked_sum, masked_sum_avx2, masked_sum_lanes(v: &[f64], p: &[f64]) -> f64
);

#[inline(always)]
fn masked_sum_lanes(v: &[f64], p: &[f64]) -> f64 {
    let n = v.len().min(p.len());
    let (cv, rv) = v[..n].as_chunks::<LANES>();
    let (cp, rp) = p[..n].as_chunks::<LANES>();
    let mut l = [0.0; LANES];
    for (x, q) in cv.iter().zip(cp) {
        for j in 0..LANES {
            l[j] += masked(x[j], q[j]);
        }
    }
    for ((lj, &x), &q) in l.iter_mut().zip(rv).zip(rp) {
        *lj += masked(x, q);
    }
    combine(l)
}

pass!(
    /// The number of loaded elements (p_i > 0) and the sum of u_i + h_i over them (the
    /// gap before the approach is subtracted), over the common length.
    explicit loaded_gap_sum, avx2::loaded_gap_sum, loaded_gap_sum_lanes(u: &[f64], h: &[f64], p: &[f64]) -> (usize, f64)
);

fn loaded_gap_sum_lanes(u: &[f64], h: &[f64], p: &[f64]) -> (usize, f64) {
    let (mut c, mut l) = ([0.0; LANES], [0.0; LANES]);
    loaded_gap_sum_into(&mut c, &mut l, u, h, p);
    (count(c), combine(l))
}

/// The lanes of [`loaded_gap_sum_lanes`] continued over `u`, `h`, `p` (element i to lane
/// i mod 8).
#[inline(always)]
fn loaded_gap_sum_into(
    c: &mut [f64; LANES],
    l: &mut [f64; LANES],
    u: &[f64],
    h: &[f64],
    p: &[f64],
) {
    let n = u.len().min(h.len()).min(p.len());
    let (cu, ru) = u[..n].as_chunks::<LANES>();
    let (ch, rh) = h[..n].as_chunks::<LANES>();
    let (cp, rp) = p[..n].as_chunks::<LANES>();
    for ((x, y), q) in cu.iter().zip(ch).zip(cp) {
        for j in 0..LANES {
            c[j] += on(q[j]);
            l[j] += masked(x[j] + y[j], q[j]);
        }
    }
    for (j, ((&x, &y), &q)) in ru.iter().zip(rh).zip(rp).enumerate() {
        c[j] += on(q);
        l[j] += masked(x + y, q);
    }
}

pass!(
    /// The gap g_i = (u_i + h_i) - delta into `g`, its loaded part (g_i where p_i > 0, else
    /// 0: the CG residual) into `m`, the loaded count, the sum of the squared loaded gaps,
    /// and the unloaded elements with g_i < limit; over the common length.
    explicit gap, avx2::gap, gap_lanes(
        u: &[f64],
        h: &[f64],
        p: &[f64],
        delta: f64,
        limit: f64,
        g: &mut [f64],
        m: &mut [f64]
    ) -> GapSums
);

/// The lanes of the gap pass: squares, loaded count, violations.
#[derive(Default)]
struct GapLanes {
    squares: [f64; LANES],
    loaded: [f64; LANES],
    violations: [f64; LANES],
}

impl GapLanes {
    fn finish(&self) -> GapSums {
        GapSums {
            loaded: count(self.loaded),
            squares: combine(self.squares),
            violations: count(self.violations),
        }
    }
}

fn gap_lanes(
    u: &[f64],
    h: &[f64],
    p: &[f64],
    delta: f64,
    limit: f64,
    g: &mut [f64],
    m: &mut [f64],
) -> GapSums {
    let mut l = GapLanes::default();
    gap_into(&mut l, u, h, p, delta, limit, g, m);
    l.finish()
}

/// One element of the gap pass into lane j: stores the gap (u + h) - delta and its loaded
/// part, adds the square, 1 if loaded, 1 if unloaded and below the limit.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn gap_element(
    l: &mut GapLanes,
    j: usize,
    (u, h, p): (f64, f64, f64),
    delta: f64,
    limit: f64,
    g: &mut f64,
    m: &mut f64,
) {
    let v = (u + h) - delta;
    let mv = masked(v, p);
    *g = v;
    *m = mv;
    l.squares[j] += mv * mv;
    l.loaded[j] += on(p);
    l.violations[j] += if on(p) == 0.0 && v < limit { 1.0 } else { 0.0 };
}

/// The lanes of [`gap_lanes`] continued over the slices (element i to lane i mod 8).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn gap_into(
    l: &mut GapLanes,
    u: &[f64],
    h: &[f64],
    p: &[f64],
    delta: f64,
    limit: f64,
    g: &mut [f64],
    m: &mut [f64],
) {
    let n = u.len().min(h.len()).min(p.len()).min(g.len()).min(m.len());
    let (cu, ru) = u[..n].as_chunks::<LANES>();
    let (ch, rh) = h[..n].as_chunks::<LANES>();
    let (cp, rp) = p[..n].as_chunks::<LANES>();
    let (cg, rg) = g[..n].as_chunks_mut::<LANES>();
    let (cm, rm) = m[..n].as_chunks_mut::<LANES>();
    for ((((x, y), q), gc), mc) in cu.iter().zip(ch).zip(cp).zip(cg).zip(cm) {
        for j in 0..LANES {
            gap_element(
                l,
                j,
                (x[j], y[j], q[j]),
                delta,
                limit,
                &mut gc[j],
                &mut mc[j],
            );
        }
    }
    for (j, ((((&x, &y), &q), gi), mi)) in ru
        .iter()
        .zip(rh)
        .zip(rp)
        .zip(rg.iter_mut())
        .zip(rm.iter_mut())
        .enumerate()
    {
        gap_element(l, j, (x, y, q), delta, limit, gi, mi);
    }
}

pass!(
    /// The step length's sums over the common length: g't (g's loaded part `m`),
    /// (r - r_mean)'t and sum t (t vanishes off the loaded set).
    explicit step_sums, avx2::step_sums, step_sums_lanes(m: &[f64], t: &[f64], r: &[f64], r_mean: f64) -> StepSums
);

fn step_sums_lanes(m: &[f64], t: &[f64], r: &[f64], r_mean: f64) -> StepSums {
    let mut l = [[0.0; LANES]; 3];
    step_sums_into(&mut l, m, t, r, r_mean);
    StepSums {
        num: combine(l[0]),
        den: combine(l[1]),
        t_sum: combine(l[2]),
    }
}

/// The lanes [num, den, t_sum] of [`step_sums_lanes`] continued over the slices (element i to
/// lane i mod 8).
#[inline(always)]
fn step_sums_into(l: &mut [[f64; LANES]; 3], m: &[f64], t: &[f64], r: &[f64], r_mean: f64) {
    three_sums_into(l, m, t, r, |a, b, c| [a * b, (c - r_mean) * b, b]);
}

/// Three lane sums continued over three slices (their common length): element i adds the
/// three terms `term(a_i, b_i, c_i)` to lane i mod 8 of each.
#[inline(always)]
fn three_sums_into(
    l: &mut [[f64; LANES]; 3],
    a: &[f64],
    b: &[f64],
    c: &[f64],
    term: impl Fn(f64, f64, f64) -> [f64; 3],
) {
    let n = a.len().min(b.len()).min(c.len());
    let (ca, ra) = a[..n].as_chunks::<LANES>();
    let (cb, rb) = b[..n].as_chunks::<LANES>();
    let (cc, rc) = c[..n].as_chunks::<LANES>();
    let mut add = |j: usize, x: f64, y: f64, z: f64| {
        let [t0, t1, t2] = term(x, y, z);
        l[0][j] += t0;
        l[1][j] += t1;
        l[2][j] += t2;
    };
    for ((x, y), z) in ca.iter().zip(cb).zip(cc) {
        for j in 0..LANES {
            add(j, x[j], y[j], z[j]);
        }
    }
    for (j, ((&x, &y), &z)) in ra.iter().zip(rb).zip(rc).enumerate() {
        add(j, x, y, z);
    }
}

pass!(
    /// The starting scale's sums over the common length: p'(delta0 - h), sum p and p'u.
    explicit start_sums, avx2::start_sums, start_sums_lanes(p: &[f64], h: &[f64], u: &[f64], delta0: f64) -> StartSums
);

fn start_sums_lanes(p: &[f64], h: &[f64], u: &[f64], delta0: f64) -> StartSums {
    let mut l = [[0.0; LANES]; 3];
    start_sums_into(&mut l, p, h, u, delta0);
    StartSums {
        num: combine(l[0]),
        sum: combine(l[1]),
        pu: combine(l[2]),
    }
}

/// The lanes [num, sum, pu] of [`start_sums_lanes`] continued over the slices (element i to
/// lane i mod 8).
#[inline(always)]
fn start_sums_into(l: &mut [[f64; LANES]; 3], p: &[f64], h: &[f64], u: &[f64], delta0: f64) {
    three_sums_into(l, p, h, u, |a, b, c| [a * (delta0 - b), a, a * c]);
}

pass!(
    /// The projected step of the CG ([`super::solve_cg`]): u_i -= tau r_i
    /// everywhere; on the loaded set p_i -= tau t_i, a negative result set to zero (element
    /// and the pressure removed pushed to `changed`); an unloaded element with g_i < 0
    /// admitted with p_i = -tau g_i (element and pressure pushed). Returns whether an element
    /// was admitted. `changed` receives the elements in index order.
    explicit project, avx2::project, project_lanes(
        p: &mut [f64],
        t: &[f64],
        g: &[f64],
        tau: f64,
        u: &mut [f64],
        r: &[f64],
        changed: &mut Vec<(usize, f64)>
    ) -> bool
);

fn project_lanes(
    p: &mut [f64],
    t: &[f64],
    g: &[f64],
    tau: f64,
    u: &mut [f64],
    r: &[f64],
    changed: &mut Vec<(usize, f64)>,
) -> bool {
    let n = p.len().min(t.len()).min(g.len()).min(u.len()).min(r.len());
    for (ui, &ri) in u[..n].iter_mut().zip(&r[..n]) {
        *ui -= tau * ri;
    }
    project_pressure(0, &mut p[..n], &t[..n], &g[..n], tau, changed)
}

/// The pressure part of [`project_lanes`] on the elements from `first` (p, t, g start
/// there).
#[inline(always)]
fn project_pressure(
    first: usize,
    p: &mut [f64],
    t: &[f64],
    g: &[f64],
    tau: f64,
    changed: &mut Vec<(usize, f64)>,
) -> bool {
    let mut admitted = false;
    for (i, ((pi, &ti), &gi)) in p.iter_mut().zip(t).zip(g).enumerate() {
        if *pi > 0.0 {
            let stepped = *pi - tau * ti;
            if stepped < 0.0 {
                changed.push((first + i, -stepped));
                *pi = 0.0;
            } else {
                *pi = stepped;
            }
        } else if gi < 0.0 {
            *pi = -tau * gi;
            changed.push((first + i, *pi));
            admitted = true;
        }
    }
    admitted
}

pass!(
    /// The direction update t_i = z_i + beta t_i on the loaded set (p_i > 0), 0 elsewhere,
    /// over the common length.
    direction, direction_avx2, direction_lanes(t: &mut [f64], z: &[f64], p: &[f64], beta: f64)
);

#[inline(always)]
fn direction_lanes(t: &mut [f64], z: &[f64], p: &[f64], beta: f64) {
    for (ti, (&zi, &pi)) in t.iter_mut().zip(z.iter().zip(p)) {
        *ti = masked(zi + beta * *ti, pi);
    }
}

pass!(
    /// v_i *= s.
    scale, scale_avx2, scale_lanes(v: &mut [f64], s: f64)
);

#[inline(always)]
fn scale_lanes(v: &mut [f64], s: f64) {
    v.iter_mut().for_each(|x| *x *= s);
}

/// The multi-output passes with AVX2 intrinsics: lanes 0-3 and 4-7 of the portable build in
/// two vectors, the same IEEE operations in the same order (no fused multiply-add; the masks
/// are ordered compares, false for NaN as `p > 0.0` is), then the last partial chunk by the
/// portable code on the same lanes: the portable results bit for bit.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{
        GapLanes, GapSums, LANES, StartSums, StepSums, combine, count, gap_into,
        loaded_gap_sum_into, project_pressure, start_sums_into, step_sums_into,
    };
    use std::arch::x86_64::{
        __m256d, _CMP_GT_OQ, _CMP_LT_OQ, _mm256_add_pd, _mm256_and_pd, _mm256_andnot_pd,
        _mm256_blendv_pd, _mm256_cmp_pd, _mm256_loadu_pd, _mm256_movemask_pd, _mm256_mul_pd,
        _mm256_or_pd, _mm256_set1_pd, _mm256_setzero_pd, _mm256_storeu_pd, _mm256_sub_pd,
    };

    /// Eight lanes as two vectors.
    #[derive(Clone, Copy)]
    struct Lanes([__m256d; 2]);

    impl Lanes {
        #[target_feature(enable = "avx2")]
        fn zero() -> Self {
            Self([_mm256_setzero_pd(); 2])
        }

        #[target_feature(enable = "avx2")]
        fn to_array(self) -> [f64; LANES] {
            let mut a = [0.0; LANES];
            let (lo, hi) = a.split_at_mut(4);
            // SAFETY: `lo` and `hi` hold four f64 each.
            unsafe {
                _mm256_storeu_pd(lo.as_mut_ptr(), self.0[0]);
                _mm256_storeu_pd(hi.as_mut_ptr(), self.0[1]);
            }
            a
        }
    }

    /// The chunks of eight of a slice whose length is a multiple of eight.
    #[inline(always)]
    fn chunks(v: &[f64]) -> &[[f64; LANES]] {
        v.as_chunks().0
    }

    /// [`chunks`] of a mutable slice.
    #[inline(always)]
    fn chunks_mut(v: &mut [f64]) -> &mut [[f64; LANES]] {
        v.as_chunks_mut().0
    }

    /// Lanes 4 k to 4 k + 3 of a chunk (k = 0, 1).
    #[inline(always)]
    fn load(c: &[f64; LANES], k: usize) -> __m256d {
        let q: &[f64; 4] = if k == 0 {
            c.first_chunk().expect("eight lanes")
        } else {
            c.last_chunk().expect("eight lanes")
        };
        // SAFETY: `q` holds four f64.
        unsafe { _mm256_loadu_pd(q.as_ptr()) }
    }

    /// Four values into lanes 4 k to 4 k + 3 of a chunk (k = 0, 1).
    #[inline(always)]
    fn store(c: &mut [f64; LANES], k: usize, x: __m256d) {
        let q: &mut [f64; 4] = if k == 0 {
            c.first_chunk_mut().expect("eight lanes")
        } else {
            c.last_chunk_mut().expect("eight lanes")
        };
        // SAFETY: `q` holds four f64.
        unsafe { _mm256_storeu_pd(q.as_mut_ptr(), x) }
    }

    /// [`super::gap_lanes`].
    #[target_feature(enable = "avx2")]
    pub(super) fn gap(
        u: &[f64],
        h: &[f64],
        p: &[f64],
        delta: f64,
        limit: f64,
        g: &mut [f64],
        m: &mut [f64],
    ) -> GapSums {
        let n = u.len().min(h.len()).min(p.len()).min(g.len()).min(m.len());
        let full = n - n % LANES;
        let (cu, ch, cp) = (chunks(&u[..full]), chunks(&h[..full]), chunks(&p[..full]));
        let (cg, cm) = (chunks_mut(&mut g[..full]), chunks_mut(&mut m[..full]));
        let (zero, one) = (_mm256_setzero_pd(), _mm256_set1_pd(1.0));
        let (dv, lv) = (_mm256_set1_pd(delta), _mm256_set1_pd(limit));
        let (mut sq, mut ld, mut vi) = (Lanes::zero(), Lanes::zero(), Lanes::zero());
        for ((((x, y), q), gc), mc) in cu.iter().zip(ch).zip(cp).zip(cg).zip(cm) {
            for k in 0..2 {
                let v = _mm256_sub_pd(_mm256_add_pd(load(x, k), load(y, k)), dv);
                let on = _mm256_cmp_pd::<_CMP_GT_OQ>(load(q, k), zero);
                let mv = _mm256_and_pd(on, v);
                store(gc, k, v);
                store(mc, k, mv);
                sq.0[k] = _mm256_add_pd(sq.0[k], _mm256_mul_pd(mv, mv));
                ld.0[k] = _mm256_add_pd(ld.0[k], _mm256_and_pd(on, one));
                let below = _mm256_and_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(v, lv), one);
                vi.0[k] = _mm256_add_pd(vi.0[k], _mm256_andnot_pd(on, below));
            }
        }
        let mut l = GapLanes {
            squares: sq.to_array(),
            loaded: ld.to_array(),
            violations: vi.to_array(),
        };
        let (g, m) = (&mut g[full..n], &mut m[full..n]);
        gap_into(
            &mut l,
            &u[full..n],
            &h[full..n],
            &p[full..n],
            delta,
            limit,
            g,
            m,
        );
        l.finish()
    }

    /// [`super::project_lanes`]: u and the stepped pressure by vectors; a chunk of eight in
    /// which an element is set to zero or admitted (rare: the loaded set's edge moving) by
    /// the portable code, which pushes the changes in index order.
    #[target_feature(enable = "avx2")]
    pub(super) fn project(
        p: &mut [f64],
        t: &[f64],
        g: &[f64],
        tau: f64,
        u: &mut [f64],
        r: &[f64],
        changed: &mut Vec<(usize, f64)>,
    ) -> bool {
        let n = p.len().min(t.len()).min(g.len()).min(u.len()).min(r.len());
        let full = n - n % LANES;
        let (cp, cu) = (chunks_mut(&mut p[..full]), chunks_mut(&mut u[..full]));
        let (ct, cg, cr) = (chunks(&t[..full]), chunks(&g[..full]), chunks(&r[..full]));
        let (zero, tv) = (_mm256_setzero_pd(), _mm256_set1_pd(tau));
        let mut admitted = false;
        for (c, ((((pc, uc), tc), gc), rc)) in
            cp.iter_mut().zip(cu).zip(ct).zip(cg).zip(cr).enumerate()
        {
            let mut stepped = [zero; 2];
            let mut events = 0;
            for (k, st) in stepped.iter_mut().enumerate() {
                store(
                    uc,
                    k,
                    _mm256_sub_pd(load(uc, k), _mm256_mul_pd(tv, load(rc, k))),
                );
                let pv = load(pc, k);
                let on = _mm256_cmp_pd::<_CMP_GT_OQ>(pv, zero);
                let s = _mm256_sub_pd(pv, _mm256_mul_pd(tv, load(tc, k)));
                let emptied = _mm256_and_pd(on, _mm256_cmp_pd::<_CMP_LT_OQ>(s, zero));
                let admit = _mm256_andnot_pd(on, _mm256_cmp_pd::<_CMP_LT_OQ>(load(gc, k), zero));
                events |= _mm256_movemask_pd(_mm256_or_pd(emptied, admit));
                *st = _mm256_blendv_pd(pv, s, on);
            }
            if events == 0 {
                store(pc, 0, stepped[0]);
                store(pc, 1, stepped[1]);
            } else {
                admitted |= project_pressure(c * LANES, pc, tc, gc, tau, changed);
            }
        }
        let (pr, ur) = (&mut p[full..n], &mut u[full..n]);
        for (ui, &ri) in ur.iter_mut().zip(&r[full..n]) {
            *ui -= tau * ri;
        }
        admitted | project_pressure(full, pr, &t[full..n], &g[full..n], tau, changed)
    }

    /// [`super::step_sums_lanes`].
    #[target_feature(enable = "avx2")]
    pub(super) fn step_sums(m: &[f64], t: &[f64], r: &[f64], r_mean: f64) -> StepSums {
        let n = m.len().min(t.len()).min(r.len());
        let full = n - n % LANES;
        let (cm, ct, cr) = (chunks(&m[..full]), chunks(&t[..full]), chunks(&r[..full]));
        let rm = _mm256_set1_pd(r_mean);
        let (mut num, mut den, mut ts) = (Lanes::zero(), Lanes::zero(), Lanes::zero());
        for ((a, b), c) in cm.iter().zip(ct).zip(cr) {
            for k in 0..2 {
                let tv = load(b, k);
                num.0[k] = _mm256_add_pd(num.0[k], _mm256_mul_pd(load(a, k), tv));
                let d = _mm256_mul_pd(_mm256_sub_pd(load(c, k), rm), tv);
                den.0[k] = _mm256_add_pd(den.0[k], d);
                ts.0[k] = _mm256_add_pd(ts.0[k], tv);
            }
        }
        let mut l = [num.to_array(), den.to_array(), ts.to_array()];
        step_sums_into(&mut l, &m[full..n], &t[full..n], &r[full..n], r_mean);
        StepSums {
            num: combine(l[0]),
            den: combine(l[1]),
            t_sum: combine(l[2]),
        }
    }

    /// [`super::start_sums_lanes`].
    #[target_feature(enable = "avx2")]
    pub(super) fn start_sums(p: &[f64], h: &[f64], u: &[f64], delta0: f64) -> StartSums {
        let n = p.len().min(h.len()).min(u.len());
        let full = n - n % LANES;
        let (cp, ch, cu) = (chunks(&p[..full]), chunks(&h[..full]), chunks(&u[..full]));
        let dv = _mm256_set1_pd(delta0);
        let (mut num, mut sum, mut pu) = (Lanes::zero(), Lanes::zero(), Lanes::zero());
        for ((a, b), c) in cp.iter().zip(ch).zip(cu) {
            for k in 0..2 {
                let pv = load(a, k);
                let e = _mm256_mul_pd(pv, _mm256_sub_pd(dv, load(b, k)));
                num.0[k] = _mm256_add_pd(num.0[k], e);
                sum.0[k] = _mm256_add_pd(sum.0[k], pv);
                pu.0[k] = _mm256_add_pd(pu.0[k], _mm256_mul_pd(pv, load(c, k)));
            }
        }
        let mut l = [num.to_array(), sum.to_array(), pu.to_array()];
        start_sums_into(&mut l, &p[full..n], &h[full..n], &u[full..n], delta0);
        StartSums {
            num: combine(l[0]),
            sum: combine(l[1]),
            pu: combine(l[2]),
        }
    }

    /// [`super::loaded_gap_sum_lanes`].
    #[target_feature(enable = "avx2")]
    pub(super) fn loaded_gap_sum(u: &[f64], h: &[f64], p: &[f64]) -> (usize, f64) {
        let n = u.len().min(h.len()).min(p.len());
        let full = n - n % LANES;
        let (cu, ch, cp) = (chunks(&u[..full]), chunks(&h[..full]), chunks(&p[..full]));
        let (zero, one) = (_mm256_setzero_pd(), _mm256_set1_pd(1.0));
        let (mut c, mut l) = (Lanes::zero(), Lanes::zero());
        for ((x, y), q) in cu.iter().zip(ch).zip(cp) {
            for k in 0..2 {
                let on = _mm256_cmp_pd::<_CMP_GT_OQ>(load(q, k), zero);
                c.0[k] = _mm256_add_pd(c.0[k], _mm256_and_pd(on, one));
                let v = _mm256_add_pd(load(x, k), load(y, k));
                l.0[k] = _mm256_add_pd(l.0[k], _mm256_and_pd(on, v));
            }
        }
        let (mut c, mut l) = (c.to_array(), l.to_array());
        loaded_gap_sum_into(&mut c, &mut l, &u[full..n], &h[full..n], &p[full..n]);
        (count(c), combine(l))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Irregular data: lengths that are and are not multiples of the lanes, values of mixed
    /// sign over 12 decades, about a third of them unloaded (p <= 0).
    fn data(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let a = (s >> 11) as f64 / (1u64 << 53) as f64;
                let e = ((s >> 3) % 12) as i32 - 6;
                (a - 0.35) * 10f64.powi(e)
            })
            .collect()
    }

    const LENGTHS: [usize; 9] = [0, 1, 7, 8, 9, 15, 17, 1000, 4099];

    /// The sum of `terms` accurate to about one rounding (Neumaier's compensated sum,
    /// Higham 2002, section 4.3), and sum |terms|.
    fn accurate(terms: impl Iterator<Item = f64>) -> (f64, f64) {
        let (mut s, mut c, mut abs) = (0.0f64, 0.0f64, 0.0f64);
        for x in terms {
            let t = s + x;
            c += if s.abs() >= x.abs() {
                (s - t) + x
            } else {
                (x - t) + s
            };
            s = t;
            abs += x.abs();
        }
        (s + c, abs)
    }

    /// |lane - exact| within n u sum |terms| (the recursive-sum bound, which the lane sums'
    /// (n / 8 + 3) u sum |terms| is below; u = 2^-53), with one more term's worth for the
    /// products' own rounding.
    fn assert_close(what: &str, n: usize, lane: f64, (exact, abs): (f64, f64)) {
        let bound = (n as f64 + 2.0) * f64::EPSILON / 2.0 * abs;
        assert!(
            (lane - exact).abs() <= bound,
            "{what}, n = {n}: {lane:e} vs {exact:e} (bound {bound:e})"
        );
    }

    /// Every pass's sums agree with an accurate sum of the same terms within the
    /// recursive-summation bound, and its counts and stored vectors are exact.
    #[test]
    fn lane_sums_agree_with_an_accurate_sum() {
        let k = Passes::detect();
        for n in LENGTHS {
            let (a, b, p) = (data(n, 1), data(n, 2), data(n, 3));
            let on = |q: f64| q > 0.0;
            assert_close("sum", n, k.sum(&a), accurate(a.iter().copied()));
            assert_close(
                "dot",
                n,
                k.dot(&a, &b),
                accurate(a.iter().zip(&b).map(|(x, y)| x * y)),
            );
            assert_close(
                "masked_sum",
                n,
                k.masked_sum(&a, &p),
                accurate(a.iter().zip(&p).map(|(&x, &q)| if on(q) { x } else { 0.0 })),
            );
            let (count, s) = k.loaded_gap_sum(&a, &b, &p);
            assert_eq!(count, p.iter().filter(|&&q| on(q)).count());
            assert_close(
                "loaded_gap_sum",
                n,
                s,
                accurate(
                    a.iter()
                        .zip(&b)
                        .zip(&p)
                        .map(|((&x, &y), &q)| if on(q) { x + y } else { 0.0 }),
                ),
            );
            let (delta, limit) = (0.3, -0.01);
            let (mut g, mut m) = (vec![f64::NAN; n], vec![f64::NAN; n]);
            let sums = k.gap(&a, &b, &p, delta, limit, &mut g, &mut m);
            for i in 0..n {
                let v = (a[i] + b[i]) - delta;
                assert_eq!(g[i].to_bits(), v.to_bits());
                assert_eq!(m[i].to_bits(), if on(p[i]) { v } else { 0.0 }.to_bits());
            }
            assert_eq!(sums.loaded, count);
            assert_eq!(
                sums.violations,
                (0..n).filter(|&i| !on(p[i]) && g[i] < limit).count()
            );
            assert_close("gap", n, sums.squares, accurate(m.iter().map(|x| x * x)));
            let r_mean = 0.02;
            let st = k.step_sums(&a, &b, &p, r_mean);
            assert_close(
                "step num",
                n,
                st.num,
                accurate(a.iter().zip(&b).map(|(x, y)| x * y)),
            );
            assert_close(
                "step den",
                n,
                st.den,
                accurate(p.iter().zip(&b).map(|(r, t)| (r - r_mean) * t)),
            );
            assert_close("step t_sum", n, st.t_sum, accurate(b.iter().copied()));
            let delta0 = 0.5;
            let ss = k.start_sums(&a, &b, &p, delta0);
            assert_close(
                "start num",
                n,
                ss.num,
                accurate(a.iter().zip(&b).map(|(p, h)| p * (delta0 - h))),
            );
            assert_close("start sum", n, ss.sum, accurate(a.iter().copied()));
            assert_close(
                "start pu",
                n,
                ss.pu,
                accurate(a.iter().zip(&p).map(|(x, y)| x * y)),
            );
        }
    }

    /// The sums follow the documented order: lane j sums the elements i = j mod 8 in index
    /// order, and the lanes are combined pairwise; bit for bit.
    #[test]
    fn lane_sums_follow_the_documented_order() {
        for n in LENGTHS {
            let (a, b) = (data(n, 7), data(n, 8));
            let reference = |terms: &[f64]| {
                let mut l = [0.0; LANES];
                for (i, &x) in terms.iter().enumerate() {
                    l[i % LANES] += x;
                }
                ((l[0] + l[1]) + (l[2] + l[3])) + ((l[4] + l[5]) + (l[6] + l[7]))
            };
            let products: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x * y).collect();
            for k in [Passes::detect(), Passes::portable()] {
                assert_eq!(k.sum(&a).to_bits(), reference(&a).to_bits(), "n = {n}");
                assert_eq!(
                    k.dot(&a, &b).to_bits(),
                    reference(&products).to_bits(),
                    "n = {n}"
                );
            }
        }
    }

    /// The projected step: u -= tau r everywhere; a loaded element stepped to p - tau t, or
    /// to zero (and listed with the removed pressure) when that is negative; an unloaded one
    /// with g < 0 admitted with -tau g (listed); the others unchanged.
    #[test]
    fn projected_step_clips_and_admits() {
        let n = 37;
        let (p0, t, g, r) = (data(n, 11), data(n, 12), data(n, 13), data(n, 14));
        let tau = 3.0;
        let (mut p, mut u, mut changed) = (p0.clone(), vec![1.0; n], Vec::new());
        let admitted = Passes::detect().project(&mut p, &t, &g, tau, &mut u, &r, &mut changed);
        let mut listed = changed.iter();
        let mut any_admitted = false;
        for i in 0..n {
            assert_eq!(u[i], 1.0 - tau * r[i]);
            let stepped = p0[i] - tau * t[i];
            let expected = if p0[i] > 0.0 && stepped < 0.0 {
                assert_eq!(listed.next(), Some(&(i, -stepped)));
                0.0
            } else if p0[i] > 0.0 {
                stepped
            } else if g[i] < 0.0 {
                any_admitted = true;
                assert_eq!(listed.next(), Some(&(i, -tau * g[i])));
                -tau * g[i]
            } else {
                p0[i]
            };
            assert_eq!(p[i], expected, "element {i}");
        }
        assert_eq!(listed.next(), None);
        assert_eq!(admitted, any_admitted);
    }

    /// The dispatching passes (AVX2 on a CPU that has it) equal the portable build bit for
    /// bit, sums, counts and stored vectors.
    #[test]
    fn avx2_passes_equal_the_portable_build_bit_for_bit() {
        let (k, s) = (Passes::detect(), Passes::portable());
        for n in LENGTHS {
            let (a, b, p) = (data(n, 4), data(n, 5), data(n, 6));
            let bits = |x: f64| x.to_bits();
            assert_eq!(bits(k.sum(&a)), bits(s.sum(&a)));
            assert_eq!(bits(k.dot(&a, &b)), bits(s.dot(&a, &b)));
            assert_eq!(bits(k.masked_sum(&a, &p)), bits(s.masked_sum(&a, &p)));
            let (c1, s1) = k.loaded_gap_sum(&a, &b, &p);
            let (c2, s2) = s.loaded_gap_sum(&a, &b, &p);
            assert_eq!((c1, bits(s1)), (c2, bits(s2)));
            let (mut g1, mut m1, mut g2, mut m2) =
                (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let r1 = k.gap(&a, &b, &p, 0.1, -0.02, &mut g1, &mut m1);
            let r2 = s.gap(&a, &b, &p, 0.1, -0.02, &mut g2, &mut m2);
            assert_eq!(
                (r1.loaded, bits(r1.squares), r1.violations),
                (r2.loaded, bits(r2.squares), r2.violations)
            );
            assert!(g1.iter().zip(&g2).all(|(x, y)| bits(*x) == bits(*y)));
            assert!(m1.iter().zip(&m2).all(|(x, y)| bits(*x) == bits(*y)));
            let (t1, t2) = (k.step_sums(&a, &b, &p, 0.3), s.step_sums(&a, &b, &p, 0.3));
            assert_eq!(
                (bits(t1.num), bits(t1.den), bits(t1.t_sum)),
                (bits(t2.num), bits(t2.den), bits(t2.t_sum))
            );
            let (q1, q2) = (k.start_sums(&a, &b, &p, 0.7), s.start_sums(&a, &b, &p, 0.7));
            assert_eq!(
                (bits(q1.num), bits(q1.sum), bits(q1.pu)),
                (bits(q2.num), bits(q2.sum), bits(q2.pu))
            );
            // The projected step, with elements emptied and admitted in some chunks.
            let (t, g) = (data(n, 9), data(n, 10));
            let (mut p1, mut u1, mut c1) = (p.clone(), a.clone(), Vec::new());
            let (mut p2, mut u2, mut c2) = (p.clone(), a.clone(), Vec::new());
            let tau = 2.5;
            let w1 = k.project(&mut p1, &t, &g, tau, &mut u1, &b, &mut c1);
            let w2 = s.project(&mut p2, &t, &g, tau, &mut u2, &b, &mut c2);
            assert_eq!(w1, w2);
            assert!(p1.iter().zip(&p2).all(|(x, y)| bits(*x) == bits(*y)));
            assert!(u1.iter().zip(&u2).all(|(x, y)| bits(*x) == bits(*y)));
            let pairs =
                |c: &[(usize, f64)]| c.iter().map(|&(i, v)| (i, bits(v))).collect::<Vec<_>>();
            assert_eq!(pairs(&c1), pairs(&c2));
            if n >= 1000 {
                assert!(
                    w1 && c1.iter().any(|&(i, _)| p[i] > 0.0),
                    "n = {n}: no events"
                );
                assert!(
                    c1.len() < n / 2,
                    "n = {n}: the test should leave chunks without events"
                );
            }
            let (mut d1, mut d2) = (a.clone(), a.clone());
            k.direction(&mut d1, &b, &p, 0.37);
            s.direction(&mut d2, &b, &p, 0.37);
            assert!(d1.iter().zip(&d2).all(|(x, y)| bits(*x) == bits(*y)));
            k.scale(&mut d1, 1.7);
            s.scale(&mut d2, 1.7);
            assert!(d1.iter().zip(&d2).all(|(x, y)| bits(*x) == bits(*y)));
        }
    }
}
