//! Ring kernels: the free-space Green's function and its normal derivative integrated round
//! the source ring with the weight cos(n theta), for every harmonic n = 0..=n_max at once.
//!
//! Field point x = (r0, 0, z0), source y = (r cos theta, r sin theta, z) with outward normal
//! n_y = (n_r cos theta, n_r sin theta, n_z). With d^2 = (r − r0)^2 + (z − z0)^2,
//!
//! R^2 = d^2 + 4 r r0 sin^2(theta/2),
//! (y − x).n_y = n_r (r − r0) + n_z (z − z0) + 2 n_r r0 sin^2(theta/2),
//! G = e^{−ikR} / (4 pi R)  (time dependence e^{+i omega t}),
//! dG/dn_y = −(1 + ikR) e^{−ikR} (y − x).n_y / (4 pi R^3),
//!
//! and the ring kernels (the source's ring Jacobian r included; the integrands are even in
//! theta, so 2 times the half-ring [0, pi])
//!
//! g_n = r ∫_0^{2pi} G cos(n theta) dtheta,  h_n = r ∫_0^{2pi} dG/dn_y cos(n theta) dtheta,
//! h0 = r ∫_0^{2pi} dG0/dn_y dtheta  (the static, k = 0, n = 0 double layer).
//!
//! Quadrature in theta, chosen per pair from beta = d / sqrt(r r0), the angular half-width of
//! the integrand's peak at theta = 0, and the bandwidth B = n_max + k sqrt(r r0) (the largest
//! rate of phase change of e^{−ikR} cos(n theta): |dR/dtheta| <= sqrt(r r0)):
//! - the trapezoidal rule on the periodic, analytic integrand, which converges geometrically:
//!   its error is about e^{−a M} for M points on the full circle, a = 2 asinh(beta/2) the
//!   distance of the nearest complex singularity (R = 0) from the real axis, once M exceeds
//!   B (past it the coefficients fall off within ~B^{1/3}, as a Bessel function's do past
//!   its argument): M = B + 2 B^{1/3} + 6 + 18 / a;
//! - for small beta (near and singular pairs) that M grows like 1/beta, and a graded rule is
//!   cheaper: 8-point Gauss–Legendre on panels [0, t0], [t0, 2 t0], ..., [theta_s / 2,
//!   theta_s] (t0 = theta_s / 2^J <= beta, theta_s a power of 2 with theta_s / 2 <= 4 / (B + 1),
//!   the widest panel on which 8 points hold ~1e-10 over the oscillation), then one
//!   Gauss–Legendre panel on [theta_s, pi]. On each graded panel the peak
//!   ~ 1 / sqrt(beta^2 + theta^2) is smooth (the singularity lies at least a panel width
//!   away), so the accuracy holds as beta -> 0 at a cost growing like log(1/beta). The outer
//!   panel sees the singularity no nearer than theta = 0, i.e. outside the Bernstein ellipse
//!   rho = x0 + sqrt(x0^2 − 1), x0 = (pi + theta_s) / (pi − theta_s), and the oscillation of
//!   bandwidth B over its half-width h = (pi − theta_s) / 2: its N points integrate the
//!   degree D = B h + 2 (B h)^{1/3} + 6 + 23 / ln(rho) exactly (2 N − 1 >= D; the Chebyshev
//!   coefficients of the oscillation fall off past B h, those of the peak as rho^{−D},
//!   e^{−23} ~ 1e-10; Trefethen, *Approximation Theory and Approximation Practice*, 2013,
//!   ch. 8 and 19). Each pair takes the rule with fewer samples.
//!
//! Every rule (nodes, weights, sin^2(theta/2) and the table of cos(n theta)) depends only on a
//! few integers (the trapezoid's interval count; theta_s's exponent, J and N for the graded
//! rule) and is built once per [`RuleStore`] (one per solver, shared by the workspaces of
//! all its frequencies and threads) and reused for every pair that needs it; the
//! samples' kernel values are computed first and projected on the cos(n theta) table rows
//! afterwards, so the harmonic loop vectorises.
//!
//! The log singularity that remains in the meridian coordinate (g_n, h_n ~ log d as d -> 0)
//! is the element integration's business (see `assembly`).

use std::collections::HashMap;
use std::f64::consts::PI;
use std::hash::BuildHasherDefault;
use std::sync::{Arc, Mutex, PoisonError};

use super::quadrature::{gauss_legendre_cached, rules};

/// A theta rule on [0, pi]: weights, sin^2(theta/2) and cos(n theta) for n = 0..=n_max
/// (row n at n * len), all at its samples.
#[derive(Debug)]
struct ThetaRule {
    w: Vec<f64>,
    s2: Vec<f64>,
    cos_n: Vec<f64>,
}

impl ThetaRule {
    /// The rule of the (theta, weight) samples `points`, cos(n theta) by the Chebyshev
    /// recurrence cos((n+1) theta) = 2 cos(theta) cos(n theta) − cos((n−1) theta).
    fn new(points: &[(f64, f64)], n_max: usize) -> Self {
        let m = points.len();
        let w = points.iter().map(|p| p.1).collect();
        let s2 = points
            .iter()
            .map(|p| {
                let s = (0.5 * p.0).sin();
                s * s
            })
            .collect();
        let mut cos_n = vec![1.0; (n_max + 1) * m];
        if n_max >= 1 {
            for (j, p) in points.iter().enumerate() {
                cos_n[m + j] = p.0.cos();
            }
        }
        for n in 2..=n_max {
            for j in 0..m {
                cos_n[n * m + j] =
                    2.0 * cos_n[m + j] * cos_n[(n - 1) * m + j] - cos_n[(n - 2) * m + j];
            }
        }
        Self { w, s2, cos_n }
    }
}

/// The hasher of the rule cache: its keys are a few small integers, for which a
/// multiply–rotate mix (FxHash's) is enough and much cheaper than the default SipHash.
#[derive(Default)]
struct RuleHasher(u64);

impl std::hash::Hasher for RuleHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    fn write_u32(&mut self, x: u32) {
        self.write_u64(u64::from(x));
    }
    fn write_usize(&mut self, x: usize) {
        self.write_u64(x as u64);
    }
    fn write_isize(&mut self, x: isize) {
        self.write_u64(x as u64);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

/// Which rule a pair takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum RuleKey {
    /// Trapezoidal rule with this many intervals on [0, pi].
    Trapezoid(usize),
    /// Graded rule: theta_s = 2^{−level}, J graded panels halving from theta_s, N outer
    /// Gauss points.
    Graded {
        level: u32,
        panels: u32,
        outer: usize,
    },
}

/// The theta rules of one harmonic range 0..=n_max built so far, shared by every
/// [`RingAcc`] made from it (the workers of all the frequencies of one solver). A rule
/// depends on its key and n_max alone, so the values are the same whichever worker built
/// it: sharing changes no result, only how often a rule is built.
#[derive(Debug, Default)]
pub(crate) struct RuleStore {
    rules: Mutex<RuleMap<(RuleKey, usize)>>,
}

/// Built rules by key, hashed by [`RuleHasher`].
type RuleMap<K> = HashMap<K, Arc<ThetaRule>, BuildHasherDefault<RuleHasher>>;

impl RuleStore {
    /// The rule `key` for harmonics 0..=`n_max`, built if no worker has built it yet.
    fn get(&self, key: RuleKey, n_max: usize) -> Arc<ThetaRule> {
        let mut rules = self.rules.lock().unwrap_or_else(PoisonError::into_inner);
        rules
            .entry((key, n_max))
            .or_insert_with(|| Arc::new(ThetaRule::new(&rule_points(key), n_max)))
            .clone()
    }
}

/// Accumulators for one (field point, source point) pair, harmonics 0..=n_max (real and
/// imaginary parts apart), the sample buffers, and the theta rules built so far.
pub(crate) struct RingAcc {
    pub g_re: Vec<f64>,
    pub g_im: Vec<f64>,
    pub h_re: Vec<f64>,
    pub h_im: Vec<f64>,
    pub h0: f64,
    /// Kernel values at the samples (weights included).
    fg_re: Vec<f64>,
    fg_im: Vec<f64>,
    fh_re: Vec<f64>,
    fh_im: Vec<f64>,
    /// The static double layer's values at the samples (weights included).
    fh0: Vec<f64>,
    /// The rules used so far (lookup only: the order of insertion does not matter), taken
    /// from `store` on first use.
    rules: RuleMap<RuleKey>,
    store: Arc<RuleStore>,
    /// Whether the CPU has AVX2 (detected once, here, not at every pair).
    #[cfg(target_arch = "x86_64")]
    avx2: bool,
}

impl RingAcc {
    /// A workspace for harmonics 0..=`n_max` with a rule store of its own.
    #[cfg(test)]
    pub fn new(n_max: usize) -> Self {
        Self::with_store(n_max, Arc::default())
    }

    /// Whether the CPU has AVX2 (as detected when the workspace was made).
    #[cfg(target_arch = "x86_64")]
    pub fn avx2(&self) -> bool {
        self.avx2
    }

    /// A workspace for harmonics 0..=`n_max` taking its theta rules from `store`.
    pub fn with_store(n_max: usize, store: Arc<RuleStore>) -> Self {
        let z = vec![0.0; n_max + 1];
        Self {
            g_re: z.clone(),
            g_im: z.clone(),
            h_re: z.clone(),
            h_im: z,
            h0: 0.0,
            fg_re: Vec::new(),
            fg_im: Vec::new(),
            fh_re: Vec::new(),
            fh_im: Vec::new(),
            fh0: Vec::new(),
            rules: HashMap::default(),
            store,
            #[cfg(target_arch = "x86_64")]
            avx2: std::is_x86_feature_detected!("avx2"),
        }
    }
}

/// The samples (theta, weight) on [0, pi] of the rule `key`.
fn rule_points(key: RuleKey) -> Vec<(f64, f64)> {
    match key {
        RuleKey::Trapezoid(half) => {
            let h = PI / half as f64;
            (0..=half)
                .map(|j| (j as f64 * h, if j == 0 || j == half { 0.5 * h } else { h }))
                .collect()
        }
        RuleKey::Graded {
            level,
            panels,
            outer,
        } => {
            let theta_s = 0.5f64.powi(level as i32);
            let g8 = &rules().g8;
            let mut out = Vec::with_capacity(8 * (panels as usize + 1) + outer);
            let mut push = |a: f64, b: f64, rule: &[(f64, f64)]| {
                let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
                out.extend(rule.iter().map(|&(t, w)| (mid + half * t, w * half)));
            };
            let t0 = theta_s * 0.5f64.powi(panels as i32);
            push(0.0, t0, g8);
            for j in (0..panels).rev() {
                let hi = theta_s * 0.5f64.powi(j as i32);
                push(0.5 * hi, hi, g8);
            }
            push(theta_s, PI, gauss_legendre_cached(outer));
            out
        }
    }
}

/// Largest outer Gauss rule the graded rule may use (beyond it the trapezoid is taken).
const MAX_OUTER_POINTS: usize = super::quadrature::MAX_CACHED_ORDER;

/// The trapezoid's interval count on [0, pi] for peak width `beta` and bandwidth `bandwidth`
/// (see the module docs): ceil((B + 2 B^{1/3} + 6 + 18 / min(a, 18)) / 2), a = 2 asinh(beta/2),
/// at least 4.
///
/// Evaluated cheaply first ([`cbrt_fast`]; asinh t = ln(t + sqrt(t^2 + 1)) for t > 1/2,
/// log1p(t + t^2 / (1 + sqrt(1 + t^2))) below, without the library asinh's hypot; within a
/// few ulps for B >= 1 and beta >= 1e-4, so the argument of the ceiling within ~1e-10):
/// that count is the library expression's unless an integer lies within [`CEIL_MARGIN`] of
/// the argument, where the library expression decides.
fn trapezoid_intervals(beta: f64, bandwidth: f64) -> usize {
    if bandwidth >= 1.0 && bandwidth.is_finite() && beta >= 1e-4 {
        let t = 0.5 * beta;
        let asinh = if t > 0.5 {
            (t + (t * t + 1.0).sqrt()).ln()
        } else {
            (t + t * t / (1.0 + (1.0 + t * t).sqrt())).ln_1p()
        };
        let a = 2.0 * asinh;
        let x = 0.5 * (bandwidth + 2.0 * cbrt_fast(bandwidth) + 6.0 + 18.0 / a.min(18.0));
        if let Some(c) = certain_ceil(x) {
            return (c as usize).max(4);
        }
    }
    trapezoid_intervals_exact(beta, bandwidth)
}

/// [`trapezoid_intervals`] with the library's asinh and cbrt.
fn trapezoid_intervals_exact(beta: f64, bandwidth: f64) -> usize {
    let a = 2.0 * (0.5 * beta).asinh();
    ((0.5 * (bandwidth + 2.0 * bandwidth.cbrt() + 6.0 + 18.0 / a.min(18.0))).ceil() as usize).max(4)
}

/// How near an integer the cheap evaluation of a rule's count may come before the library
/// expression is evaluated instead: far above the cheap evaluation's error (~1e-10).
const CEIL_MARGIN: f64 = 1e-7;

/// ceil(x) when no integer lies within [`CEIL_MARGIN`] of x (so that an error below the
/// margin cannot change it), else None.
#[inline]
fn certain_ceil(x: f64) -> Option<f64> {
    let (lo, hi) = ((x - CEIL_MARGIN).ceil(), (x + CEIL_MARGIN).ceil());
    (lo == hi).then_some(lo)
}

/// x^{1/3} for finite x >= 1 within a few ulps: a first guess from the exponent divided by
/// three (the bits of x / 3 plus the bits of 1's cube root guess, ~3 % off), then three
/// Halley steps y <- y (y^3 + 2x) / (2 y^3 + x), each cubing the relative error. Compared
/// with the library's cbrt to 1e-15 in a unit test.
#[inline]
fn cbrt_fast(x: f64) -> f64 {
    let mut y = f64::from_bits(x.to_bits() / 3 + 0x2a9f_7893_782d_a1ce);
    for _ in 0..3 {
        let y3 = y * y * y;
        y *= (y3 + 2.0 * x) / (2.0 * y3 + x);
    }
    y
}

/// The graded rule for peak width `beta` < 1 and bandwidth `bandwidth`, and its sample
/// count (see the module docs). The integers are those of [`graded_rule_exact`]: the panel
/// count from the exponent of v = theta_s / beta (1 for v < 2, ceil(log2 v) = E + 1 for
/// v = m 2^E with m > 1 + 1e-9) and the outer order with [`cbrt_fast`] when no integer lies within
/// [`CEIL_MARGIN`]; otherwise the library expressions.
fn graded_rule(beta: f64, bandwidth: f64) -> Option<(RuleKey, usize)> {
    let cap = 4.0 / (bandwidth + 1.0);
    let mut level = 0u32;
    while 0.5f64.powi(level as i32) > 2.0 * cap {
        level += 1;
    }
    let theta_s = 0.5f64.powi(level as i32);
    let v = theta_s / beta.max(1e-300);
    let bits = v.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let mantissa = bits & ((1u64 << 52) - 1);
    // v < 2: log2 v < 1, so the count is 1 (ceil <= 1, at least 1); v = m 2^E, E >= 1,
    // m − 1 = mantissa / 2^52 > 1e-9: E < log2 v < E + 1, so E + 1.
    let panels = if exponent <= 0 {
        1
    } else if mantissa > 4_503_600 && exponent < 1000 {
        (exponent + 1) as u32
    } else {
        return graded_rule_exact(beta, bandwidth);
    };
    let x0 = (PI + theta_s) / (PI - theta_s);
    let rho = x0 + (x0 * x0 - 1.0).sqrt();
    let bh = bandwidth * 0.5 * (PI - theta_s);
    if !(bh >= 1.0 && bh.is_finite()) {
        return graded_rule_exact(beta, bandwidth);
    }
    let degree = bh + 2.0 * cbrt_fast(bh) + 6.0 + 23.0 / rho.ln();
    let Some(half) = certain_ceil(0.5 * (degree + 1.0)) else {
        return graded_rule_exact(beta, bandwidth);
    };
    graded_key(level, panels, half as usize)
}

/// [`graded_rule`] with the library's log2 and cbrt.
fn graded_rule_exact(beta: f64, bandwidth: f64) -> Option<(RuleKey, usize)> {
    let cap = 4.0 / (bandwidth + 1.0);
    let mut level = 0u32;
    while 0.5f64.powi(level as i32) > 2.0 * cap {
        level += 1;
    }
    let theta_s = 0.5f64.powi(level as i32);
    let panels = ((theta_s / beta.max(1e-300)).log2().ceil().max(1.0)) as u32;
    let x0 = (PI + theta_s) / (PI - theta_s);
    let rho = x0 + (x0 * x0 - 1.0).sqrt();
    let bh = bandwidth * 0.5 * (PI - theta_s);
    let degree = bh + 2.0 * bh.cbrt() + 6.0 + 23.0 / rho.ln();
    graded_key(level, panels, (0.5 * (degree + 1.0)).ceil() as usize)
}

/// The graded rule's key and sample count from theta_s's exponent, the panel count and the
/// outer rule's minimal order `half` (rounded up to a multiple of 4: fewer distinct rules);
/// None past the largest outer rule or 200 panels.
fn graded_key(level: u32, panels: u32, half: usize) -> Option<(RuleKey, usize)> {
    let outer = half.div_ceil(4) * 4;
    (outer <= MAX_OUTER_POINTS && panels < 200).then(|| {
        (
            RuleKey::Graded {
                level,
                panels,
                outer,
            },
            8 * (panels as usize + 1) + outer,
        )
    })
}

/// Field point, source point and source normal of one pair.
#[derive(Clone, Copy)]
pub(crate) struct Pair {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub ny: [f64; 2],
}

/// Compute the ring kernels of `pair` at wavenumber `k` into `acc` (overwritten).
///
/// On an x86-64 CPU with AVX2 (detected when `acc` was made) the same code runs compiled
/// for it (four lanes instead of SSE2's two in the sampling and projection loops). Rust
/// never fuses a multiply and an add,
/// so every lane performs the same IEEE operations in the same order as the SSE2 build: the
/// kernels are bit-identical either way (unit test).
pub(crate) fn ring_kernels(pair: Pair, k: f64, acc: &mut RingAcc) {
    #[cfg(target_arch = "x86_64")]
    if acc.avx2 {
        // SAFETY: the CPU supports AVX2 (detected by `RingAcc::with_store`).
        unsafe { ring_kernels_avx2(pair, k, acc) };
        return;
    }
    ring_kernels_portable(pair, k, acc);
}

/// [`ring_kernels`] compiled for AVX2, its two-row projections written with AVX2 vectors.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn ring_kernels_avx2(pair: Pair, k: f64, acc: &mut RingAcc) {
    ring_kernels_with::<true>(pair, k, acc);
}

/// [`ring_kernels`] for the build's baseline instruction set.
fn ring_kernels_portable(pair: Pair, k: f64, acc: &mut RingAcc) {
    ring_kernels_with::<false>(pair, k, acc);
}

/// [`ring_kernels`]; `AVX2` only from [`ring_kernels_avx2`] (the CPU has it).
#[inline(always)]
fn ring_kernels_with<const AVX2: bool>(pair: Pair, k: f64, acc: &mut RingAcc) {
    let [r0, z0] = pair.x;
    let [r, z] = pair.y;
    let n_max = acc.g_re.len() - 1;
    let d2 = (r - r0) * (r - r0) + (z - z0) * (z - z0);
    let rr0 = r * r0;
    let bandwidth = n_max as f64 + k * rr0.sqrt();
    let beta = if rr0 > 0.0 {
        d2.sqrt() / rr0.sqrt()
    } else {
        f64::INFINITY
    };
    // Cost of the trapezoidal rule (samples on [0, pi]) and of the graded rule; the cheaper
    // is used.
    let key = match (beta < 1.0).then(|| graded_rule(beta, bandwidth)).flatten() {
        // Below beta = 1e-4 the trapezoid needs over 9e4 intervals (18 / a >= 18 / beta, as
        // asinh t <= t), more than any graded rule's samples (at most 8 * 201 + 1024).
        Some((key, _)) if beta < 1e-4 => key,
        graded => {
            let trapezoid_half = trapezoid_intervals(beta, bandwidth);
            match graded {
                Some((key, cost)) if cost < trapezoid_half + 1 => key,
                _ => RuleKey::Trapezoid(trapezoid_half),
            }
        }
    };
    let store = &acc.store;
    let rule = acc
        .rules
        .entry(key)
        .or_insert_with(|| store.get(key, n_max));
    let c = Ctx {
        d2,
        four_rr0: 4.0 * rr0,
        dot_m: pair.ny[0] * (r - r0) + pair.ny[1] * (z - z0),
        two_nr_r0: 2.0 * pair.ny[0] * r0,
        k,
        // Ring Jacobian r, times 2 for the half-ring, over 4 pi.
        scale: 2.0 * r / (4.0 * PI),
    };
    let m = rule.w.len();
    for v in [
        &mut acc.fg_re,
        &mut acc.fg_im,
        &mut acc.fh_re,
        &mut acc.fh_im,
        &mut acc.fh0,
    ] {
        // Only grown: the first m values are all written below before they are read.
        if v.len() < m {
            v.resize(m, 0.0);
        }
    }
    let (fgr, fgi) = (&mut acc.fg_re[..m], &mut acc.fg_im[..m]);
    let (fhr, fhi) = (&mut acc.fh_re[..m], &mut acc.fh_im[..m]);
    let fh0 = &mut acc.fh0[..m];
    let (w, s2) = (&rule.w[..m], &rule.s2[..m]);
    // No reduction in this loop (h0 is summed below), so it vectorises.
    for j in 0..m {
        let s2 = s2[j];
        let r2 = c.d2 + c.four_rr0 * s2;
        let rr = r2.sqrt();
        let inv_r = 1.0 / rr;
        let dot = c.dot_m + c.two_nr_r0 * s2;
        let kr = c.k * rr;
        let (sin_kr, cos_kr) = sin_cos(kr);
        let ww = w[j] * c.scale;
        // G = e^{-ikR}/R.
        fgr[j] = ww * cos_kr * inv_r;
        fgi[j] = -ww * sin_kr * inv_r;
        // dG/dn = -(1 + ikR) e^{-ikR} dot / R^3; (1 + ikR)(cos - i sin) = (cos + kR sin)
        // + i (kR cos - sin).
        let f = -ww * dot * inv_r * inv_r * inv_r;
        fh0[j] = f;
        fhr[j] = f * (cos_kr + kr * sin_kr);
        fhi[j] = f * (kr * cos_kr - sin_kr);
    }
    acc.h0 = fh0.iter().fold(0.0, |sum, &f| sum + f);
    // cos(n theta) projections: one pass over the samples per two harmonics.
    let mut store = |n: usize, sums: [f64; 4]| {
        acc.g_re[n] = sums[0];
        acc.g_im[n] = sums[1];
        acc.h_re[n] = sums[2];
        acc.h_im[n] = sums[3];
    };
    let row = |n: usize| &rule.cos_n[n * m..(n + 1) * m];
    for n in (0..=n_max).step_by(2) {
        if n < n_max {
            #[cfg(target_arch = "x86_64")]
            let [a, b] = if AVX2 {
                // SAFETY: AVX2 is set only by `ring_kernels_avx2`, run on a CPU with AVX2.
                unsafe { project_two_avx2([fgr, fgi, fhr, fhi], row(n), row(n + 1)) }
            } else {
                project_two(fgr, fgi, fhr, fhi, row(n), row(n + 1))
            };
            #[cfg(not(target_arch = "x86_64"))]
            let [a, b] = project_two(fgr, fgi, fhr, fhi, row(n), row(n + 1));
            store(n, a);
            store(n + 1, b);
        } else {
            store(n, project(fgr, fgi, fhr, fhi, row(n)));
        }
    }
}

/// The constants of one pair's theta integrand.
struct Ctx {
    d2: f64,
    four_rr0: f64,
    dot_m: f64,
    two_nr_r0: f64,
    k: f64,
    scale: f64,
}

/// sin and cos of x >= 0 (x up to ~1e5): reduction by the nearest multiple of pi/2 in two
/// parts (Cody & Waite), then the Taylor series of sin and cos to degree 15 and 16 on
/// [−pi/4, pi/4] (truncation < 1e-17) and the quadrant's swap and signs, as selections and
/// multiplications by ±1 (exact), without branches, so that a loop calling it vectorises.
/// About three times faster than the C library's and within a few 1e-16 x of it (unit
/// test), which the kernels need no better.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    // pi/2 = PIO2_HI + PIO2_LO, PIO2_HI the double nearest to it.
    const PIO2_HI: f64 = std::f64::consts::FRAC_PI_2;
    const PIO2_LO: f64 = 6.123_233_995_736_766e-17;
    // Nearest integer by truncation of x 2/pi + 1/2 (x >= 0; a cast, not a library call;
    // i32 holds it for x < 3e9).
    let qi = (x * std::f64::consts::FRAC_2_PI + 0.5) as i32;
    let q = f64::from(qi);
    let r = (x - q * PIO2_HI) - q * PIO2_LO;
    let r2 = r * r;
    // sin r = r (1 - r^2/3! + r^4/5! - ...), cos r = 1 - r^2/2! + ...
    let s = r
        * (1.0
            + r2 * (-1.0 / 6.0
                + r2 * (1.0 / 120.0
                    + r2 * (-1.0 / 5040.0
                        + r2 * (1.0 / 362_880.0
                            + r2 * (-1.0 / 39_916_800.0
                                + r2 * (1.0 / 6_227_020_800.0
                                    + r2 * (-1.0 / 1_307_674_368_000.0))))))));
    let c = 1.0
        + r2 * (-0.5
            + r2 * (1.0 / 24.0
                + r2 * (-1.0 / 720.0
                    + r2 * (1.0 / 40_320.0
                        + r2 * (-1.0 / 3_628_800.0
                            + r2 * (1.0 / 479_001_600.0
                                + r2 * (-1.0 / 87_178_291_200.0
                                    + r2 * (1.0 / 20_922_789_888_000.0))))))));
    // Quadrant q mod 4: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s).
    let odd = qi & 1 != 0;
    let (a, b) = if odd { (c, s) } else { (s, c) };
    let sign_sin = if qi & 2 != 0 { -1.0 } else { 1.0 };
    let sign_cos = if (qi + 1) & 2 != 0 { -1.0 } else { 1.0 };
    (sign_sin * a, sign_cos * b)
}

/// Interleaved partial sums per projection: four, one AVX2 register per sum (two SSE2
/// registers in the baseline build, the same operations in the same order).
const LANES: usize = 4;

/// The four sums sum_j f_j c_j, each as [`LANES`] interleaved partial sums over the samples
/// (j = LANES i + l into lane l), added in lane order and then the remainder: a fixed
/// order, so the result depends neither on the thread count nor on the instruction set.
#[inline(always)]
// Indexed on purpose: interleaved lanes the compiler turns into vector operations.
#[allow(clippy::needless_range_loop)]
fn project(fgr: &[f64], fgi: &[f64], fhr: &[f64], fhi: &[f64], c: &[f64]) -> [f64; 4] {
    let mut s = [[0.0f64; LANES]; 4];
    let m = c.len();
    let f = [&fgr[..m], &fgi[..m], &fhr[..m], &fhi[..m]];
    let blocks = m / LANES;
    for j in 0..blocks {
        let i0 = LANES * j;
        let cj = &c[i0..i0 + LANES];
        // One kernel at a time over the lanes: each sum is one vertical vector operation.
        for q in 0..4 {
            let fq = &f[q][i0..i0 + LANES];
            for l in 0..LANES {
                s[q][l] += fq[l] * cj[l];
            }
        }
    }
    let (fgr, fgi, fhr, fhi) = (f[0], f[1], f[2], f[3]);
    let mut out = s.map(lane_sum);
    for i in blocks * LANES..m {
        out[0] += fgr[i] * c[i];
        out[1] += fgi[i] * c[i];
        out[2] += fhr[i] * c[i];
        out[3] += fhi[i] * c[i];
    }
    out
}

/// The partial sums of one projection added in lane order.
#[inline(always)]
fn lane_sum(lanes: [f64; LANES]) -> f64 {
    lanes.iter().fold(0.0, |sum, &x| sum + x)
}

/// [`project`] for two cos rows `c` and `e` in one pass over the samples (the kernel
/// values loaded once for both); each row's sums are formed in the same order as by
/// [`project`], so the results are identical.
#[inline(always)]
// Indexed on purpose: interleaved lanes the compiler turns into vector operations.
#[allow(clippy::needless_range_loop)]
fn project_two(
    fgr: &[f64],
    fgi: &[f64],
    fhr: &[f64],
    fhi: &[f64],
    c: &[f64],
    e: &[f64],
) -> [[f64; 4]; 2] {
    let mut s = [[0.0f64; LANES]; 4];
    let mut t = [[0.0f64; LANES]; 4];
    let m = c.len();
    let fs = [&fgr[..m], &fgi[..m], &fhr[..m], &fhi[..m]];
    let e = &e[..m];
    let blocks = m / LANES;
    for j in 0..blocks {
        let i0 = LANES * j;
        let (cj, ej) = (&c[i0..i0 + LANES], &e[i0..i0 + LANES]);
        // One kernel at a time over the lanes: each sum is one vertical vector operation
        // (eight accumulators, the kernel's samples loaded once for both rows).
        for q in 0..4 {
            let fq = &fs[q][i0..i0 + LANES];
            for l in 0..LANES {
                s[q][l] += fq[l] * cj[l];
                t[q][l] += fq[l] * ej[l];
            }
        }
    }
    let (fgr, fgi, fhr, fhi) = (fs[0], fs[1], fs[2], fs[3]);
    let mut out = [s.map(lane_sum), t.map(lane_sum)];
    for i in blocks * LANES..m {
        let f = [fgr[i], fgi[i], fhr[i], fhi[i]];
        for q in 0..4 {
            out[0][q] += f[q] * c[i];
            out[1][q] += f[q] * e[i];
        }
    }
    out
}

/// [`project_two`] with AVX2 vectors: one register per sum (lane l of sum q holds the
/// partial sum of the samples j = LANES i + l), each lane the same multiplications and
/// additions in the same order as [`project_two`], so the results are identical.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn project_two_avx2(f: [&[f64]; 4], c: &[f64], e: &[f64]) -> [[f64; 4]; 2] {
    use std::arch::x86_64::{__m256d, _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd};
    use std::arch::x86_64::{_mm256_setzero_pd, _mm256_storeu_pd};
    let m = c.len();
    let f = [&f[0][..m], &f[1][..m], &f[2][..m], &f[3][..m]];
    let e = &e[..m];
    let blocks = m / LANES;
    // The values i0..i0 + LANES of `x` (at least m long), i0 + LANES <= blocks LANES <= m.
    let load = |x: &[f64], i0: usize| {
        debug_assert!(i0 + LANES <= x.len());
        // SAFETY: i0 + LANES <= m <= x.len() for every block i0 = LANES j, j < blocks.
        unsafe { _mm256_loadu_pd(x.as_ptr().add(i0)) }
    };
    let mut s = [_mm256_setzero_pd(); 4];
    let mut t = [_mm256_setzero_pd(); 4];
    for j in 0..blocks {
        let i0 = LANES * j;
        let (cj, ej) = (load(c, i0), load(e, i0));
        for q in 0..4 {
            let fq = load(f[q], i0);
            s[q] = _mm256_add_pd(s[q], _mm256_mul_pd(fq, cj));
            t[q] = _mm256_add_pd(t[q], _mm256_mul_pd(fq, ej));
        }
    }
    let lanes = |v: __m256d| {
        let mut a = [0.0f64; LANES];
        // SAFETY: `a` holds LANES values.
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) };
        lane_sum(a)
    };
    let mut out = [
        [lanes(s[0]), lanes(s[1]), lanes(s[2]), lanes(s[3])],
        [lanes(t[0]), lanes(t[1]), lanes(t[2]), lanes(t[3])],
    ];
    for i in blocks * LANES..m {
        for q in 0..4 {
            out[0][q] += f[q][i] * c[i];
            out[1][q] += f[q][i] * e[i];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed pseudo-random sequence in [0, 1) (xorshift64, the top 53 bits).
    fn unit_sequence(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Reference by brute force: composite Gauss with many panels, graded near theta = 0.
    fn reference(pair: Pair, k: f64, n: usize) -> (f64, f64, f64, f64) {
        let [r0, z0] = pair.x;
        let [r, z] = pair.y;
        let mut acc = (0.0, 0.0, 0.0, 0.0);
        let g16 = &rules().g16;
        let mut edges = vec![0.0];
        let mut t = 1e-9;
        while t < 0.01 {
            edges.push(t);
            t *= 1.5;
        }
        for i in 0..=20000 {
            edges.push(0.01 + (PI - 0.01) * i as f64 / 20000.0);
        }
        for w2 in edges.windows(2) {
            let (a, b) = (w2[0], w2[1]);
            for &(x, w) in g16 {
                let th = 0.5 * (a + b) + 0.5 * (b - a) * x;
                let ww = w * 0.5 * (b - a);
                let y3 = [r * th.cos(), r * th.sin(), z];
                let x3 = [r0, 0.0, z0];
                let n3 = [pair.ny[0] * th.cos(), pair.ny[0] * th.sin(), pair.ny[1]];
                let dv = [y3[0] - x3[0], y3[1] - x3[1], y3[2] - x3[2]];
                let rr = (dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2]).sqrt();
                let dot = dv[0] * n3[0] + dv[1] * n3[1] + dv[2] * n3[2];
                let c = (n as f64 * th).cos() * ww * 2.0 * r / (4.0 * PI);
                let e = (-(k * rr)).sin_cos();
                acc.0 += c * e.1 / rr;
                acc.1 += c * e.0 / rr;
                // -(1 + ikR)(cos + i sin(-kR)) dot / R^3
                let (ere, eim) = (e.1, e.0);
                let hre = ere - k * rr * eim;
                let him = eim + k * rr * ere;
                acc.2 += -c * dot * hre / rr.powi(3);
                acc.3 += -c * dot * him / rr.powi(3);
            }
        }
        acc
    }

    /// One sum of [`project`]'s order, written out: lane l sums the samples j = LANES i + l
    /// in order, the lanes are added in order, then the remainder in order.
    fn lane_order_sum(f: &[f64], c: &[f64]) -> f64 {
        let blocks = c.len() / LANES;
        let mut total = 0.0;
        for l in 0..LANES {
            let mut lane = 0.0;
            for i in 0..blocks {
                lane += f[LANES * i + l] * c[LANES * i + l];
            }
            total += lane;
        }
        for i in blocks * LANES..c.len() {
            total += f[i] * c[i];
        }
        total
    }

    #[test]
    fn projections_sum_in_the_documented_order_bit_for_bit() {
        // Sample counts with every remainder modulo LANES, values of mixed signs and
        // magnitudes (a fixed pseudo-random sequence), in the build the kernels use.
        let mut uniform = unit_sequence(0x2545_f491_4f6c_dd1d);
        let mut next = || uniform() * 2.0 - 1.0;
        for m in [1, 3, 4, 5, 8, 13, 64, 131] {
            let mut v = || {
                (0..m)
                    .map(|j| next() * 10f64.powi(j % 7 - 3))
                    .collect::<Vec<_>>()
            };
            let f = [v(), v(), v(), v()];
            let (c, e) = (v(), v());
            let one = project(&f[0], &f[1], &f[2], &f[3], &c);
            let [pc, pe] = project_two(&f[0], &f[1], &f[2], &f[3], &c, &e);
            #[cfg(target_arch = "x86_64")]
            let vector = std::is_x86_feature_detected!("avx2").then(|| {
                // SAFETY: the CPU has AVX2 (checked).
                unsafe { project_two_avx2([&f[0], &f[1], &f[2], &f[3]], &c, &e) }
            });
            #[cfg(not(target_arch = "x86_64"))]
            let vector: Option<[[f64; 4]; 2]> = None;
            for q in 0..4 {
                let (rc, re) = (lane_order_sum(&f[q], &c), lane_order_sum(&f[q], &e));
                assert_eq!(one[q].to_bits(), rc.to_bits(), "m={m} q={q}");
                assert_eq!(pc[q].to_bits(), rc.to_bits(), "m={m} q={q}");
                assert_eq!(pe[q].to_bits(), re.to_bits(), "m={m} q={q}");
                if let Some([vc, ve]) = vector {
                    assert_eq!(vc[q].to_bits(), rc.to_bits(), "AVX2 m={m} q={q}");
                    assert_eq!(ve[q].to_bits(), re.to_bits(), "AVX2 m={m} q={q}");
                }
            }
        }
    }

    #[test]
    fn cheap_rule_counts_are_the_library_expressions() {
        // The cheap evaluation of the rule choice gives the same integers as the library
        // functions for peak widths from 1e-7 to 1e4 (and the on-axis infinity) and
        // bandwidths from 0 to 2000, a fixed pseudo-random sequence plus every power of two
        // of theta_s / beta (the panel count's boundaries).
        let mut next = unit_sequence(0x9e37_79b9_7f4a_7c15);
        let mut cases = Vec::new();
        for _ in 0..200_000 {
            let beta = 10f64.powf(-7.0 + 11.0 * next());
            let bandwidth = if next() < 0.1 { 15.0 } else { 2000.0 * next() };
            cases.push((beta, bandwidth));
        }
        for level in 0..12 {
            for p in 0..40 {
                let beta = 0.5f64.powi(level + p);
                for bandwidth in [0.0, 3.0, 15.0, 15.0 + 60.0 * 0.3, 400.0] {
                    cases.push((beta, bandwidth));
                    cases.push((beta * (1.0 + 1e-12), bandwidth));
                    cases.push((beta * (1.0 - 1e-12), bandwidth));
                }
            }
        }
        cases.push((f64::INFINITY, 15.0));
        cases.push((0.0, 15.0));
        for (beta, bandwidth) in cases {
            assert_eq!(
                trapezoid_intervals(beta, bandwidth),
                trapezoid_intervals_exact(beta, bandwidth),
                "trapezoid beta={beta:e} B={bandwidth}"
            );
            if beta < 1.0 {
                let graded = graded_rule(beta, bandwidth);
                assert!(
                    graded == graded_rule_exact(beta, bandwidth),
                    "graded beta={beta:e} B={bandwidth}"
                );
                // Below 1e-4 the graded rule is taken without the trapezoid's count: it is
                // the cheaper.
                if let (Some((_, cost)), true) = (graded, beta < 1e-4) {
                    assert!(cost < trapezoid_intervals_exact(beta, bandwidth) + 1);
                }
            }
        }
        let mut worst: f64 = 0.0;
        for i in 0..100_000 {
            let x = 1.0 + i as f64 * 0.037 + (i as f64).powi(2) * 1e-3;
            worst = worst.max((cbrt_fast(x) / x.cbrt() - 1.0).abs());
        }
        assert!(worst < 1e-15, "cbrt {worst:e}");
    }

    #[test]
    fn fast_sin_cos_matches_the_library() {
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = i as f64 * 0.0013;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs().max((c - c0).abs()) / x.max(1.0));
        }
        assert!(worst < 1e-15, "{worst:e}");
    }

    /// Workspaces made from one store take the rules another has built (the same rule
    /// objects, none built twice) and give the bits of a workspace with a store of its own.
    #[test]
    fn shared_rule_store_builds_each_rule_once_and_changes_no_bit() {
        let n_max = 9;
        let store = Arc::new(RuleStore::default());
        let mut first = RingAcc::with_store(n_max, store.clone());
        let mut second = RingAcc::with_store(n_max, store.clone());
        let mut alone = RingAcc::new(n_max);
        let pairs = [
            ([0.3, 0.0], [0.45, 0.2], [0.6, 0.8]),
            ([0.3, 0.0], [0.3001, 0.0002], [0.6, 0.8]),
            ([0.3, 0.0125], [0.32, -0.0125], [0.0, -1.0]),
            ([0.44, 0.06], [0.46, 0.0], [1.0, 0.0]),
        ];
        let built = |store: &RuleStore| store.rules.lock().unwrap().len();
        let bits = |acc: &RingAcc| {
            [&acc.g_re, &acc.g_im, &acc.h_re, &acc.h_im]
                .iter()
                .flat_map(|v| v.iter().map(|x| x.to_bits()))
                .chain([acc.h0.to_bits()])
                .collect::<Vec<_>>()
        };
        for k in [5.0, 60.0] {
            for (x, y, ny) in pairs {
                ring_kernels(Pair { x, y, ny }, k, &mut first);
            }
        }
        let count = built(&store);
        assert!(count >= 4, "{count} rules");
        for k in [5.0, 60.0] {
            for (x, y, ny) in pairs {
                let pair = Pair { x, y, ny };
                ring_kernels(pair, k, &mut second);
                ring_kernels(pair, k, &mut alone);
                assert_eq!(bits(&second), bits(&alone), "k={k} {x:?} {y:?}");
            }
        }
        assert_eq!(built(&store), count, "a rule was built twice");
        for (key, rule) in &second.rules {
            assert!(Arc::ptr_eq(rule, &first.rules[key]), "{key:?} not shared");
        }
    }

    #[test]
    fn dispatched_kernels_are_bit_identical_to_the_portable_build() {
        // On a CPU with AVX2 `ring_kernels` runs the AVX2 build; it must give the same bits
        // as the baseline build for far, near, singular and on-axis pairs, both rules and
        // low to high wavenumbers (without AVX2 both calls run the same code).
        let n_max = 15;
        let (mut a, mut b) = (RingAcc::new(n_max), RingAcc::new(n_max));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for k in [0.5, 18.0, 60.0, 183.0] {
            for (x, y, ny) in [
                ([0.3, 0.0], [0.45, 0.2], [0.6, 0.8]),
                ([0.3, 0.0], [0.3001, 0.0002], [0.6, 0.8]),
                ([0.0, 0.0], [0.2, 0.1], [0.6, 0.8]),
                ([0.3, 0.0125], [0.32, -0.0125], [0.0, -1.0]),
                ([0.44, 0.06], [0.46, 0.0], [1.0, 0.0]),
            ] {
                let pair = Pair { x, y, ny };
                ring_kernels(pair, k, &mut a);
                ring_kernels_portable(pair, k, &mut b);
                for (u, v) in [
                    (&a.g_re, &b.g_re),
                    (&a.g_im, &b.g_im),
                    (&a.h_re, &b.h_re),
                    (&a.h_im, &b.h_im),
                ] {
                    assert_eq!(bits(u), bits(v), "k={k} {x:?} {y:?}");
                }
                assert_eq!(a.h0.to_bits(), b.h0.to_bits(), "k={k} {x:?} {y:?}");
            }
        }
    }

    #[test]
    fn ring_kernels_match_brute_force_far_near_and_nearly_singular() {
        // k = 60 /m and 183 /m (10 kHz in air), harmonics up to 15; pairs from far to
        // d = 1e-6 m, including a thin web's opposite faces (beta ~ 0.1) and a hub bore.
        let n_max = 15;
        for k in [60.0, 183.0] {
            let mut acc = RingAcc::new(n_max);
            for (x, y, ny) in [
                ([0.3, 0.0], [0.45, 0.2], [0.6, 0.8]),
                ([0.3, 0.0], [0.31, 0.01], [0.6, 0.8]),
                ([0.3, 0.0], [0.3001, 0.0002], [0.6, 0.8]),
                ([0.3, 0.0], [0.3, 1e-6], [0.6, 0.8]),
                ([0.0, 0.0], [0.2, 0.1], [0.6, 0.8]),
                ([0.3, 0.0125], [0.32, -0.0125], [0.0, -1.0]),
                ([0.25, 0.0125], [0.26, 0.0125], [0.0, 1.0]),
                ([0.12, 0.0], [0.1, 0.03], [-1.0, 0.0]),
                ([0.44, 0.06], [0.46, 0.0], [1.0, 0.0]),
            ] {
                let pair = Pair { x, y, ny };
                ring_kernels(pair, k, &mut acc);
                for n in [0, 1, 5, 12, 15] {
                    let r = reference(pair, k, n);
                    let scale_g = r.0.hypot(r.1).max(1e-3);
                    let scale_h = r.2.hypot(r.3).max(1e-3);
                    let eg = (acc.g_re[n] - r.0).hypot(acc.g_im[n] - r.1) / scale_g;
                    let eh = (acc.h_re[n] - r.2).hypot(acc.h_im[n] - r.3) / scale_h;
                    assert!(eg < 1e-8, "k={k} g n={n} {x:?} {y:?}: {eg:e}");
                    assert!(eh < 1e-7, "k={k} h n={n} {x:?} {y:?}: {eh:e}");
                }
            }
            // Both kinds of rule were exercised.
            let graded = acc
                .rules
                .keys()
                .filter(|key| matches!(key, RuleKey::Graded { .. }))
                .count();
            assert!(
                graded >= 2 && acc.rules.len() > graded,
                "k={k}: {graded} graded"
            );
        }
    }
}
