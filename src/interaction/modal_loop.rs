//! The time loop in complex modal coordinates (paper eqs. 3–9).
//!
//! Each retained complex mode k obeys z_k' = lambda_k z_k + psi_k(x_w(t)) F(t), with
//! psi_k = phi_k / sqrt(a_k) the displacement part of the modal vector scaled by its modal
//! normalisation a_k = P_k^T A_T P_k, so that the rail deflection is u(x) = sum_k psi_k(x) z_k
//! (a sum over both members of each conjugate pair; only one is stored, with weight 2, and the
//! real part taken). The product g_k(t) = psi_k(x_w(t)) F(t) is taken linear over each step and
//! every mode is advanced exactly by [`StepCoefficients`]. The rail deflection under the wheel
//! adds the static flexibility of what the mode set does not hold (dropped modes and the
//! in-element "bubble" deflection) times F. A flexible wheel adds its modal states
//! ([`WheelModes`]) in series at the contact, advanced by the same integrator with their
//! participation turning with the wheel. The contact force closes each step implicitly
//! ([`ContactLaw::close`]).

use super::InteractionError;
use super::contact_law::{ContactLaw, PatchSize, approach_for_force};
use super::exponential::StepCoefficients;
use super::wheel::{Wheel, WheelState};
use super::wheel_modes::WheelModes;
use crate::kinematics::RunLayout;
use faer::c64;
use std::sync::atomic::{AtomicBool, Ordering};

/// Rail deflection at a position as a combination of nodal DOFs (element shape functions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointWeights {
    /// The DOFs of the element containing the point.
    pub dofs: [usize; 4],
    /// Shape-function values: `w(x) = sum_i weights[i] u[dofs[i]]`.
    pub weights: [f64; 4],
}

/// What the time loop needs to know about the rail along the wheel's path.
pub trait RailPath {
    /// Shape-function weights of the rail deflection at `x_m`.
    fn point(&self, x_m: f64) -> PointWeights;
    /// Static flexibility at `x_m` (m/N) not represented by the retained modes: residual
    /// flexibility of the dropped modes plus the in-element bubble deflection.
    fn local_flexibility_m_per_n(&self, x_m: f64) -> f64;
}

/// The track in complex modal form, as the loop uses it.
///
/// The mode shapes are held split into real and imaginary parts, row-major with every row
/// padded with zeros to a multiple of four modes, so that the time loop reads the rows
/// of the wheel's element contiguously, four modes to a vector.
#[derive(Debug, Clone)]
pub struct ModalTrack {
    lambda: Vec<c64>,
    weight: Vec<f64>,
    /// Re psi, row-major: shapes_re[dof * stride + k].
    shapes_re: Vec<f64>,
    /// Im psi, laid out as `shapes_re`.
    shapes_im: Vec<f64>,
    n_modes: usize,
    /// Row length: `n_modes` rounded up to a multiple of `LANES`.
    stride: usize,
}

impl ModalTrack {
    /// Build from eigenvalues, pair weights (2 for one representative of a conjugate pair, 1
    /// for a real mode) and the normalised modal displacements psi (row-major, n_dof × modes).
    pub fn new(lambda: Vec<c64>, weight: Vec<f64>, shapes: Vec<c64>) -> Self {
        let n_modes = lambda.len();
        assert_eq!(weight.len(), n_modes, "one weight per mode");
        assert_eq!(
            shapes.len() % n_modes.max(1),
            0,
            "shapes are n_dof rows of n_modes"
        );
        let stride = n_modes.next_multiple_of(LANES);
        let n_dof = shapes.len().checked_div(n_modes).unwrap_or(0);
        let mut shapes_re = vec![0.0; n_dof * stride];
        let mut shapes_im = vec![0.0; n_dof * stride];
        for (i, row) in shapes.chunks_exact(n_modes.max(1)).enumerate().take(n_dof) {
            for (k, s) in row.iter().enumerate() {
                shapes_re[i * stride + k] = s.re;
                shapes_im[i * stride + k] = s.im;
            }
        }
        Self {
            lambda,
            weight,
            shapes_re,
            shapes_im,
            n_modes,
            stride,
        }
    }

    /// Number of stored modes.
    pub fn n_modes(&self) -> usize {
        self.n_modes
    }

    /// Row `dof` of the shapes (re, im), `stride` long.
    fn row(&self, dof: usize) -> (&[f64], &[f64]) {
        let r = dof * self.stride..(dof + 1) * self.stride;
        (&self.shapes_re[r.clone()], &self.shapes_im[r])
    }

    /// psi_k at a point, for all k (summed in the order of the point's DOFs from zero).
    fn shape_at(&self, p: &PointWeights) -> Vec<c64> {
        let mut out = vec![c64::new(0.0, 0.0); self.n_modes];
        for (&dof, &w) in p.dofs.iter().zip(&p.weights) {
            if w == 0.0 {
                continue;
            }
            let (re, im) = self.row(dof);
            for ((o, r), i) in out.iter_mut().zip(re).zip(im) {
                *o += c64::new(*r, *i) * w;
            }
        }
        out
    }
}

/// Modes per vector in the track's per-step passes: each pass keeps one partial sum per lane
/// (mode k in lane k mod 4) and adds the lanes as (l0 + l1) + (l2 + l3) at the end, on
/// every CPU, so the sums do not depend on the instruction set.
const LANES: usize = 4;

/// Time histories of one run (every step inside the output window).
#[derive(Debug, Clone, Default)]
pub struct History {
    /// Contact model name.
    pub model: String,
    /// Time since the start of the run in s.
    pub time_s: Vec<f64>,
    /// Wheel-centre position along the track in m.
    pub wheel_position_m: Vec<f64>,
    /// Contact force from the contact law in N.
    pub contact_force_n: Vec<f64>,
    /// Displacement of the wheel's rigid body (downwards) in m.
    pub wheel_displacement_m: Vec<f64>,
    /// Rail displacement under the wheel (downwards) in m.
    pub rail_displacement_m: Vec<f64>,
    /// Rail vertical acceleration at the accelerometer in m/s^2.
    pub rail_acceleration_m_s2: Vec<f64>,
    /// Elastic deflection of the flexible wheel at the contact, away from the rail (upwards),
    /// in m: the sum of its modal deflections there. Empty for the rigid wheel.
    pub wheel_deflection_m: Vec<f64>,
    /// Velocity q' of each flexible-wheel state's modal coordinate (in the order of
    /// [`WheelModes`], a cos and a sin member per mode with n >= 1), in sqrt(kg) m/s, one
    /// series per state over the window. Empty for the rigid wheel.
    pub wheel_modal_velocity: Vec<Vec<f64>>,
    /// Contact patch per step (non-Hertz model only).
    pub patch: Vec<PatchSize>,
    /// Contact-law evaluations over the whole run (incl. run-in).
    pub law_evaluations: usize,
    /// Contact solves repeated on a lattice refined at a kink of h (non-Hertz law), over the
    /// whole run (incl. run-in).
    pub refined_solves: usize,
    /// Steps over the whole run (incl. run-in).
    pub steps: usize,
}

/// The track modes' constant per-step factors, split into real and imaginary parts (one
/// entry per mode, zero-padded to the rows' stride): the exponential integrator's
/// [`StepCoefficients`] as the predictor and the corrector combine them, and each mode's
/// acceleration shape at the (fixed) accelerometer.
struct ModeConstants {
    /// e^(lambda h).
    decay: Split,
    /// E0 - E1: the weight of the step's starting force in the predictor.
    drive: Split,
    /// E1: the weight of the step's end force.
    e1: Split,
    /// lambda_k psi_k(x_a): the mode's part of the acceleration at the accelerometer per
    /// unit modal velocity z_k'.
    acc_shape: Split,
    /// lambda_k.
    lambda: Split,
    /// Pair weight (2 or 1; 0 in the padding).
    weight: Vec<f64>,
}

/// Complex values of the modes as two arrays (re, im).
struct Split {
    re: Vec<f64>,
    im: Vec<f64>,
}

impl Split {
    /// `values` split, zero-padded to `len`.
    fn new(values: impl Iterator<Item = c64>, len: usize) -> Self {
        let (mut re, mut im): (Vec<f64>, Vec<f64>) = values.map(|v| (v.re, v.im)).unzip();
        re.resize(len, 0.0);
        im.resize(len, 0.0);
        Self { re, im }
    }
}

/// The rows (re, im) and shape-function weights of the element under the wheel, the rows of
/// zero weight left out: psi_k(x) = sum_i `weights[i]` `rows[i][k]` over the first `active`.
struct ElementRows<'t> {
    re: [&'t [f64]; 4],
    im: [&'t [f64]; 4],
    weights: [f64; 4],
    active: usize,
}

impl<'t> ElementRows<'t> {
    fn new(track: &'t ModalTrack, p: &PointWeights) -> Self {
        let mut rows = Self {
            re: [&[]; 4],
            im: [&[]; 4],
            weights: [0.0; 4],
            active: 0,
        };
        for (&dof, &w) in p.dofs.iter().zip(&p.weights) {
            if w != 0.0 {
                let (re, im) = track.row(dof);
                rows.re[rows.active] = re;
                rows.im[rows.active] = im;
                rows.weights[rows.active] = w;
                rows.active += 1;
            }
        }
        rows
    }
}

/// The sums of one pass over the modes: sum_k weight_k Re(...) of the acceleration at the
/// accelerometer (corrector), of the rail deflection under the wheel and of the compliance
/// there (predictor).
#[derive(Debug, Clone, Copy, Default)]
struct PassSums {
    acceleration: f64,
    rail: f64,
    compliance: f64,
}

/// The track's modal states and their per-step work.
///
/// A step's corrector and the next step's predictor run in one pass over the modes
/// ([`TrackStates::correct_predict`]): z_(n+1) = z_pred + E1 psi(x_(n+1)) F_(n+1) is not
/// stored but advanced at once to the next prediction. Each mode's arithmetic is that of
/// the separate passes, operation for operation; only the sums over the modes are taken in
/// four lanes.
struct TrackStates<'a> {
    track: &'a ModalTrack,
    c: ModeConstants,
    /// z, or z_pred after a prediction.
    z: Split,
    /// psi at the wheel: at the step's start, or at its end after a prediction.
    psi: Split,
    /// Whether the CPU has AVX2 (detected once per loop).
    #[cfg(target_arch = "x86_64")]
    avx2: bool,
}

impl<'a> TrackStates<'a> {
    /// The static equilibrium under `f0` at `x0_m` (z_k = -psi_k F0 / lambda_k), and the rail
    /// deflection there with the local flexibility.
    fn at_rest(
        track: &'a ModalTrack,
        path: &dyn RailPath,
        h_s: f64,
        x0_m: f64,
        accelerometer_x_m: f64,
        f0: f64,
    ) -> (Self, f64) {
        let len = track.stride;
        let psi_acc = track.shape_at(&path.point(accelerometer_x_m));
        let coeffs: Vec<StepCoefficients> = track
            .lambda
            .iter()
            .map(|&l| StepCoefficients::new(l, h_s))
            .collect();
        let c = ModeConstants {
            decay: Split::new(coeffs.iter().map(|c| c.decay), len),
            drive: Split::new(coeffs.iter().map(|c| c.e0 - c.e1), len),
            e1: Split::new(coeffs.iter().map(|c| c.e1), len),
            acc_shape: Split::new(
                track.lambda.iter().zip(&psi_acc).map(|(&l, &pa)| l * pa),
                len,
            ),
            lambda: Split::new(track.lambda.iter().copied(), len),
            weight: {
                let mut w = track.weight.clone();
                w.resize(len, 0.0);
                w
            },
        };
        let psi0 = track.shape_at(&path.point(x0_m));
        let z0: Vec<c64> = psi0
            .iter()
            .zip(&track.lambda)
            .map(|(p, l)| -(p * f0) / l)
            .collect();
        let rail0 = psi0
            .iter()
            .zip(&z0)
            .zip(&track.weight)
            .map(|((x, y), w)| w * (x * y).re)
            .sum::<f64>()
            + path.local_flexibility_m_per_n(x0_m) * f0;
        let s = Self {
            track,
            c,
            z: Split::new(z0.into_iter(), len),
            psi: Split::new(psi0.into_iter(), len),
            #[cfg(target_arch = "x86_64")]
            avx2: std::is_x86_feature_detected!("avx2"),
        };
        (s, rail0)
    }

    /// Predictor of the first step: the modal state at the end of the step with
    /// F_(n+1) = 0, and the rail deflection it gives under the wheel at `x1_m`, with the
    /// instantaneous compliance G = local flexibility + sum_k Re(psi_k^2 E1_k).
    fn predict(&mut self, path: &dyn RailPath, x1_m: f64, force_n: f64) -> (f64, f64) {
        let p = path.point(x1_m);
        let sums = self.pass::<false, true>(&p, force_n);
        (
            sums.rail,
            path.local_flexibility_m_per_n(x1_m) + sums.compliance,
        )
    }

    /// Corrector with the step's force `f1` and the predictor of the next step, the wheel
    /// at `x2_m` at its end: the rail acceleration at the accelerometer,
    /// u'' = sum_k lambda_k psi_k(x_a) z_k' with z_k' = lambda_k z_k + psi_k F, and the next
    /// step's predicted rail deflection and compliance as [`TrackStates::predict`] gives them.
    fn correct_predict(&mut self, path: &dyn RailPath, f1: f64, x2_m: f64) -> (f64, f64, f64) {
        let p = path.point(x2_m);
        let sums = self.pass::<true, true>(&p, f1);
        (
            sums.acceleration,
            sums.rail,
            path.local_flexibility_m_per_n(x2_m) + sums.compliance,
        )
    }

    /// Corrector alone (the last step): the rail acceleration at the accelerometer.
    fn correct(&mut self, f1: f64) -> f64 {
        let none = PointWeights {
            dofs: [0; 4],
            weights: [0.0; 4],
        };
        self.pass::<true, false>(&none, f1).acceleration
    }

    /// One pass over the modes with force `f_n` (the corrector's step-end force and the
    /// predictor's step-start force), the predictor's shapes at the point `p`.
    fn pass<const CORRECT: bool, const PREDICT: bool>(
        &mut self,
        p: &PointWeights,
        f_n: f64,
    ) -> PassSums {
        let rows = ElementRows::new(self.track, p);
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: the CPU supports AVX2 (detected by `TrackStates::at_rest`).
            return unsafe {
                pass_avx2::<CORRECT, PREDICT>(&self.c, &mut self.z, &mut self.psi, &rows, f_n)
            };
        }
        pass_portable::<CORRECT, PREDICT>(&self.c, &mut self.z, &mut self.psi, &rows, f_n)
    }
}

/// `kernel::<ROWS, CORRECT, PREDICT>` for the element's number of active rows (0 when the
/// pass does not predict): the const-generic dispatch of [`pass_avx2`] and [`pass_portable`].
macro_rules! by_active_rows {
    ($kernel:ident, $c:expr, $z:expr, $psi:expr, $rows:expr, $f:expr) => {
        match (PREDICT, $rows.active) {
            (true, 4) => $kernel::<4, CORRECT, PREDICT>($c, $z, $psi, $rows, $f),
            (true, 3) => $kernel::<3, CORRECT, PREDICT>($c, $z, $psi, $rows, $f),
            (true, 2) => $kernel::<2, CORRECT, PREDICT>($c, $z, $psi, $rows, $f),
            (true, 1) => $kernel::<1, CORRECT, PREDICT>($c, $z, $psi, $rows, $f),
            _ => $kernel::<0, CORRECT, PREDICT>($c, $z, $psi, $rows, $f),
        }
    };
}

/// [`pass_on`] with AVX2 vectors, one chunk of [`LANES`] modes to a vector
/// ([`pass_on_avx2`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn pass_avx2<const CORRECT: bool, const PREDICT: bool>(
    c: &ModeConstants,
    z: &mut Split,
    psi: &mut Split,
    rows: &ElementRows,
    f_n: f64,
) -> PassSums {
    by_active_rows!(pass_on_avx2, c, z, psi, rows, f_n)
}

/// [`pass_on`] for the element's number of active rows, in scalar arithmetic.
fn pass_portable<const CORRECT: bool, const PREDICT: bool>(
    c: &ModeConstants,
    z: &mut Split,
    psi: &mut Split,
    rows: &ElementRows,
    f_n: f64,
) -> PassSums {
    by_active_rows!(pass_on, c, z, psi, rows, f_n)
}

/// [`pass_on`] written with AVX2 vectors of [`LANES`] modes: the same IEEE operations in
/// the same order on every lane (no fused multiply-add), so the states and the sums are
/// those of the scalar pass bit for bit (unit test).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn pass_on_avx2<const N: usize, const CORRECT: bool, const PREDICT: bool>(
    c: &ModeConstants,
    z: &mut Split,
    psi: &mut Split,
    rows: &ElementRows,
    f: f64,
) -> PassSums {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_setzero_pd,
        _mm256_storeu_pd, _mm256_sub_pd,
    };
    let n = z.re.len() / LANES;
    let len = n * LANES;
    // Every array as a pointer to its first `len` values (the slicing checks the lengths once).
    let (z_re, z_im) = (z.re[..len].as_mut_ptr(), z.im[..len].as_mut_ptr());
    let (p_re, p_im) = (psi.re[..len].as_mut_ptr(), psi.im[..len].as_mut_ptr());
    let (dc_re, dc_im) = (c.decay.re[..len].as_ptr(), c.decay.im[..len].as_ptr());
    let (dr_re, dr_im) = (c.drive.re[..len].as_ptr(), c.drive.im[..len].as_ptr());
    let (e1_re, e1_im) = (c.e1.re[..len].as_ptr(), c.e1.im[..len].as_ptr());
    let (ac_re, ac_im) = (
        c.acc_shape.re[..len].as_ptr(),
        c.acc_shape.im[..len].as_ptr(),
    );
    let (l_re, l_im) = (c.lambda.re[..len].as_ptr(), c.lambda.im[..len].as_ptr());
    let weight = c.weight[..len].as_ptr();
    let r_re: [*const f64; N] = std::array::from_fn(|i| rows.re[i][..len].as_ptr());
    let r_im: [*const f64; N] = std::array::from_fn(|i| rows.im[i][..len].as_ptr());
    // SAFETY (every load and store): `q < n`, so the LANES values from `q * LANES` are
    // inside each array's first `len`.
    macro_rules! ld {
        ($v:expr, $q:ident) => {
            unsafe { _mm256_loadu_pd($v.add($q * LANES)) }
        };
    }
    macro_rules! st {
        ($v:expr, $q:ident, $x:expr) => {
            unsafe { _mm256_storeu_pd($v.add($q * LANES), $x) }
        };
    }
    let rw: [__m256d; N] = std::array::from_fn(|i| _mm256_set1_pd(rows.weights[i]));
    let fv = _mm256_set1_pd(f);
    let (add, sub, mul) = (_mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd);
    let mut acc = _mm256_setzero_pd();
    let mut rail = _mm256_setzero_pd();
    let mut comp = _mm256_setzero_pd();
    for q in 0..n {
        let (pr, pi) = (ld!(p_re, q), ld!(p_im, q));
        let (mut zr, mut zi) = (ld!(z_re, q), ld!(z_im, q));
        let w = ld!(weight, q);
        let (e1r, e1i) = (ld!(e1_re, q), ld!(e1_im, q));
        if CORRECT {
            let ep_r = sub(mul(e1r, pr), mul(e1i, pi));
            let ep_i = add(mul(e1r, pi), mul(e1i, pr));
            zr = add(zr, mul(ep_r, fv));
            zi = add(zi, mul(ep_i, fv));
            let (lr, li) = (ld!(l_re, q), ld!(l_im, q));
            let vr = add(sub(mul(lr, zr), mul(li, zi)), mul(pr, fv));
            let vi = add(add(mul(lr, zi), mul(li, zr)), mul(pi, fv));
            let (acr, aci) = (ld!(ac_re, q), ld!(ac_im, q));
            acc = add(acc, mul(w, sub(mul(acr, vr), mul(aci, vi))));
        }
        if PREDICT {
            let (mut nr, mut ni) = (_mm256_setzero_pd(), _mm256_setzero_pd());
            for i in 0..N {
                nr = add(nr, mul(ld!(r_re[i], q), rw[i]));
                ni = add(ni, mul(ld!(r_im[i], q), rw[i]));
            }
            let (dcr, dci) = (ld!(dc_re, q), ld!(dc_im, q));
            let (drr, dri) = (ld!(dr_re, q), ld!(dr_im, q));
            let dp_r = sub(mul(drr, pr), mul(dri, pi));
            let dp_i = add(mul(drr, pi), mul(dri, pr));
            let zpr = add(sub(mul(dcr, zr), mul(dci, zi)), mul(dp_r, fv));
            let zpi = add(add(mul(dcr, zi), mul(dci, zr)), mul(dp_i, fv));
            rail = add(rail, mul(w, sub(mul(nr, zpr), mul(ni, zpi))));
            let qr = sub(mul(nr, nr), mul(ni, ni));
            let qi = add(mul(nr, ni), mul(ni, nr));
            comp = add(comp, mul(w, sub(mul(qr, e1r), mul(qi, e1i))));
            zr = zpr;
            zi = zpi;
            st!(p_re, q, nr);
            st!(p_im, q, ni);
        }
        st!(z_re, q, zr);
        st!(z_im, q, zi);
    }
    let lanes = |v: __m256d| {
        let mut l = [0.0; LANES];
        // SAFETY: `l` holds LANES values.
        unsafe { _mm256_storeu_pd(l.as_mut_ptr(), v) };
        l
    };
    PassSums {
        acceleration: lane_total(lanes(acc)),
        rail: lane_total(lanes(rail)),
        compliance: lane_total(lanes(comp)),
    }
}

/// The lanes' partial sums added in the fixed order (l0 + l1) + (l2 + l3).
#[inline(always)]
fn lane_total(l: [f64; LANES]) -> f64 {
    (l[0] + l[1]) + (l[2] + l[3])
}

/// `v` as chunks of [`LANES`] (its length is a multiple of it).
#[inline(always)]
fn chunks(v: &[f64]) -> &[[f64; LANES]] {
    v.as_chunks::<LANES>().0
}

/// One pass over the modes, in chunks of [`LANES`] with a partial sum per lane. Per mode k,
/// with psi and z as stored on entry:
///
/// - `CORRECT`: z_k = z_pred_k + E1_k psi_k F_n (the corrector of the step ending with
///   force F_n) and the acceleration's term weight_k Re(acc_shape_k (lambda_k z_k + psi_k F_n));
/// - `PREDICT`: psi_k' = sum_i w_i rows_i,k (the shape at the next step's end, summed in row
///   order from zero), z_pred_k = e^(lambda h) z_k + (E0 - E1)_k psi_k F_n (the force F_n at
///   the step's start), and the terms weight_k Re(psi_k' z_pred_k) of the rail deflection and
///   weight_k Re(psi_k'^2 E1_k) of the compliance; psi' and z_pred replace psi and z.
///
/// The complex products are written out as num-complex forms them
/// ((a + ib)(c + id) = (ac - bd) + i(ad + bc)), so each mode's values are those of the
/// complex arithmetic, bit for bit.
#[inline(always)]
fn pass_on<const N: usize, const CORRECT: bool, const PREDICT: bool>(
    c: &ModeConstants,
    z: &mut Split,
    psi: &mut Split,
    rows: &ElementRows,
    f: f64,
) -> PassSums {
    let n = z.re.len() / LANES;
    let (z_re, z_im) = (
        &mut z.re.as_chunks_mut::<LANES>().0[..n],
        &mut z.im.as_chunks_mut::<LANES>().0[..n],
    );
    let (p_re, p_im) = (
        &mut psi.re.as_chunks_mut::<LANES>().0[..n],
        &mut psi.im.as_chunks_mut::<LANES>().0[..n],
    );
    let (dc_re, dc_im) = (&chunks(&c.decay.re)[..n], &chunks(&c.decay.im)[..n]);
    let (dr_re, dr_im) = (&chunks(&c.drive.re)[..n], &chunks(&c.drive.im)[..n]);
    let (e1_re, e1_im) = (&chunks(&c.e1.re)[..n], &chunks(&c.e1.im)[..n]);
    let (ac_re, ac_im) = (&chunks(&c.acc_shape.re)[..n], &chunks(&c.acc_shape.im)[..n]);
    let (l_re, l_im) = (&chunks(&c.lambda.re)[..n], &chunks(&c.lambda.im)[..n]);
    let weight = &chunks(&c.weight)[..n];
    let r_re: [&[[f64; LANES]]; N] = std::array::from_fn(|i| &chunks(rows.re[i])[..n]);
    let r_im: [&[[f64; LANES]]; N] = std::array::from_fn(|i| &chunks(rows.im[i])[..n]);
    let rw: [f64; N] = std::array::from_fn(|i| rows.weights[i]);
    let mut acc = [0.0; LANES];
    let mut rail = [0.0; LANES];
    let mut comp = [0.0; LANES];
    for q in 0..n {
        for j in 0..LANES {
            let (pr, pi) = (p_re[q][j], p_im[q][j]);
            let (mut zr, mut zi) = (z_re[q][j], z_im[q][j]);
            let w = weight[q][j];
            let (e1r, e1i) = (e1_re[q][j], e1_im[q][j]);
            if CORRECT {
                // z = z_pred + (E1 psi) F.
                let (ep_r, ep_i) = (e1r * pr - e1i * pi, e1r * pi + e1i * pr);
                zr += ep_r * f;
                zi += ep_i * f;
                // Re(acc_shape (lambda z + psi F)).
                let (lr, li) = (l_re[q][j], l_im[q][j]);
                let vr = (lr * zr - li * zi) + pr * f;
                let vi = (lr * zi + li * zr) + pi * f;
                acc[j] += w * (ac_re[q][j] * vr - ac_im[q][j] * vi);
            }
            if PREDICT {
                let (mut nr, mut ni) = (0.0, 0.0);
                for i in 0..N {
                    nr += r_re[i][q][j] * rw[i];
                    ni += r_im[i][q][j] * rw[i];
                }
                // z_pred = decay z + (drive psi) F.
                let (dcr, dci) = (dc_re[q][j], dc_im[q][j]);
                let (drr, dri) = (dr_re[q][j], dr_im[q][j]);
                let (dp_r, dp_i) = (drr * pr - dri * pi, drr * pi + dri * pr);
                let zpr = (dcr * zr - dci * zi) + dp_r * f;
                let zpi = (dcr * zi + dci * zr) + dp_i * f;
                rail[j] += w * (nr * zpr - ni * zpi);
                // Re((psi' psi') E1).
                let (qr, qi) = (nr * nr - ni * ni, nr * ni + ni * nr);
                comp[j] += w * (qr * e1r - qi * e1i);
                zr = zpr;
                zi = zpi;
                p_re[q][j] = nr;
                p_im[q][j] = ni;
            }
            z_re[q][j] = zr;
            z_im[q][j] = zi;
        }
    }
    PassSums {
        acceleration: lane_total(acc),
        rail: lane_total(rail),
        compliance: lane_total(comp),
    }
}

/// The flexible wheel's modal states ([`WheelModes`]) and their per-step work: the same
/// exponential integrator as the track's, with the participation psi(t) = psi0 g(theta_c(t)).
struct WheelStates<'a> {
    modes: &'a WheelModes,
    coeffs: Vec<StepCoefficients>,
    z: Vec<c64>,
    z_pred: Vec<c64>,
    psi_now: Vec<c64>,
    psi_next: Vec<c64>,
    /// Scratch of [`WheelModes::participation`].
    turns: Vec<c64>,
}

impl<'a> WheelStates<'a> {
    /// The periodic steady state under `f0` with the wheel's arc `arc0_m` at the contact, and
    /// the deflection it gives there.
    fn at_rest(
        modes: &'a WheelModes,
        h_s: f64,
        arc0_m: f64,
        speed_m_s: f64,
        f0: f64,
    ) -> (Self, f64) {
        let m = modes.n_states();
        let zero = vec![c64::new(0.0, 0.0); m];
        let mut s = Self {
            modes,
            coeffs: modes
                .eigenvalues()
                .iter()
                .map(|&l| StepCoefficients::new(l, h_s))
                .collect(),
            z: zero.clone(),
            z_pred: zero.clone(),
            psi_now: zero.clone(),
            psi_next: zero,
            turns: Vec::new(),
        };
        modes.participation(arc0_m, &mut s.turns, &mut s.psi_now);
        modes.steady_state(arc0_m, speed_m_s, f0, &mut s.z);
        let d0 = s
            .psi_now
            .iter()
            .zip(&s.z)
            .map(|(p, z)| 2.0 * (p * z).re)
            .sum();
        (s, d0)
    }

    /// Predictor with F_(n+1) = 0 at the end of the step, the wheel's arc `arc1_m` at the
    /// contact: the deflection at the contact and its compliance sum_k 2 Re(psi_k^2 E1_k).
    fn predict(&mut self, arc1_m: f64, force_n: f64) -> (f64, f64) {
        self.modes
            .participation(arc1_m, &mut self.turns, &mut self.psi_next);
        let mut deflection = 0.0;
        let mut compliance = 0.0;
        for k in 0..self.z.len() {
            let c = &self.coeffs[k];
            let zp = c.decay * self.z[k] + (c.e0 - c.e1) * self.psi_now[k] * force_n;
            self.z_pred[k] = zp;
            deflection += 2.0 * (self.psi_next[k] * zp).re;
            compliance += 2.0 * (self.psi_next[k] * self.psi_next[k] * c.e1).re;
        }
        (deflection, compliance)
    }

    /// Corrector with the step's force `f1`.
    fn correct(&mut self, f1: f64) {
        for k in 0..self.z.len() {
            self.z[k] = self.z_pred[k] + self.coeffs[k].e1 * self.psi_next[k] * f1;
        }
        std::mem::swap(&mut self.psi_now, &mut self.psi_next);
    }
}

/// Reserve the window's samples of every history (the size was checked against the limits
/// beforehand; an allocation that still fails is an error, not an abort).
fn reserve_history(
    hist: &mut History,
    window: usize,
    wheel_states: usize,
) -> Result<(), InteractionError> {
    let oom = |what: String, e: std::collections::TryReserveError| InteractionError::OutOfMemory {
        what,
        cause: e.to_string(),
    };
    for v in [
        &mut hist.time_s,
        &mut hist.wheel_position_m,
        &mut hist.contact_force_n,
        &mut hist.wheel_displacement_m,
        &mut hist.rail_displacement_m,
        &mut hist.rail_acceleration_m_s2,
    ] {
        v.try_reserve_exact(window)
            .map_err(|e| oom(format!("time histories of {window} steps"), e))?;
    }
    if wheel_states > 0 {
        hist.wheel_deflection_m
            .try_reserve_exact(window)
            .map_err(|e| oom(format!("time histories of {window} steps"), e))?;
        hist.wheel_modal_velocity
            .try_reserve_exact(wheel_states)
            .map_err(|e| oom(format!("{wheel_states} wheel modal velocities"), e))?;
        for _ in 0..wheel_states {
            let mut v = Vec::new();
            v.try_reserve_exact(window).map_err(|e| {
                oom(
                    format!("{wheel_states} wheel modal velocities of {window} steps"),
                    e,
                )
            })?;
            hist.wheel_modal_velocity.push(v);
        }
    }
    Ok(())
}

/// Run the coupled wheel/track simulation in modal coordinates.
///
/// Starts from the static equilibrium of the wheel on the track at the start of the run-in
/// (the modal steady state under F0, plus the static local flexibility; the flexible wheel's
/// modes in their steady state under the turning load), steps to the end of the output
/// window, and records the window. `progress` is called with the step index; a set `cancel`
/// flag stops the run with [`InteractionError::Cancelled`] at the next step.
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    track: &ModalTrack,
    path: &dyn RailPath,
    wheel: Wheel,
    modes: &WheelModes,
    layout: &RunLayout,
    accelerometer_x_m: f64,
    law: &mut dyn ContactLaw,
    progress: &mut dyn FnMut(usize),
    cancel: Option<&AtomicBool>,
) -> Result<History, InteractionError> {
    let h = layout.time_step_s;
    let f0 = wheel.static_load_n;
    let x0 = layout.wheel_x_m(0);
    let (mut rail, rail0) = TrackStates::at_rest(track, path, h, x0, accelerometer_x_m, f0);
    let (mut flex, flex0) =
        WheelStates::at_rest(modes, h, layout.contact_arc_m(x0), layout.speed_m_s, f0);
    law.set_wheel_position(x0)?;
    law.set_wheel_arc(layout.contact_arc_m(x0))?;
    let delta0 = approach_for_force(law, f0)?;
    let mut ws = WheelState {
        displacement_m: rail0 + flex0 + delta0,
        velocity_m_s: 0.0,
    };
    let mut force = f0;
    let mut previous_force = f0;

    let refined_before = law.refined_solves();
    let mut hist = History {
        model: law.name().to_string(),
        steps: layout.steps,
        ..History::default()
    };
    reserve_history(
        &mut hist,
        layout.steps - layout.window_first_step + 1,
        modes.n_states(),
    )?;
    let mut velocity = vec![0.0; modes.n_states()];
    let tolerance_n = super::coupling::TOLERANCE_PER_STATIC_LOAD * f0;

    let (mut rail_pred, mut compliance) = rail.predict(path, layout.wheel_x_m(1), force);
    for n in 0..layout.steps {
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Err(InteractionError::Cancelled { step: n });
        }
        let x1 = layout.wheel_x_m(n + 1);
        let arc1 = layout.contact_arc_m(x1);
        let (flex_pred, flex_compliance) = flex.predict(arc1, force);
        let (wheel_pred, wheel_compliance) = wheel.predict(&ws, force, h);
        law.set_wheel_position(x1)?;
        law.set_wheel_arc(arc1)?;
        let closure = law.close(
            wheel_pred - rail_pred - flex_pred,
            compliance + wheel_compliance + flex_compliance,
            super::coupling::extrapolated_guess(previous_force, force),
            tolerance_n,
        )?;
        hist.law_evaluations += closure.evaluations;
        let f1 = closure.force_n;
        // This step's corrector and the next step's predictor in one pass.
        let (acc, next_pred, next_compliance) = if n + 1 < layout.steps {
            rail.correct_predict(path, f1, layout.wheel_x_m(n + 2))
        } else {
            (rail.correct(f1), 0.0, 0.0)
        };
        flex.correct(f1);
        ws = wheel.advance(&ws, force, f1, h);
        previous_force = force;
        force = f1;
        if !(ws.displacement_m.is_finite() && acc.is_finite()) {
            return Err(InteractionError::Unstable {
                step: n + 1,
                time_s: layout.time_s(n + 1),
            });
        }
        if n + 1 >= layout.window_first_step {
            hist.time_s.push(layout.time_s(n + 1));
            hist.wheel_position_m.push(x1);
            hist.contact_force_n.push(f1);
            hist.wheel_displacement_m.push(ws.displacement_m);
            hist.rail_displacement_m.push(rail_pred + compliance * f1);
            hist.rail_acceleration_m_s2.push(acc);
            if let Some(p) = law.patch() {
                hist.patch.push(p);
            }
            if !modes.is_empty() {
                hist.wheel_deflection_m
                    .push(flex_pred + flex_compliance * f1);
                modes.modal_velocity(&flex.z, &mut velocity);
                for (series, v) in hist.wheel_modal_velocity.iter_mut().zip(&velocity) {
                    series.push(*v);
                }
            }
        }
        rail_pred = next_pred;
        compliance = next_compliance;
        progress(n + 1);
    }
    hist.refined_solves = law.refined_solves() - refined_before;
    Ok(hist)
}

/// [`simulate`] with the rigid wheel ([`WheelModes::rigid`]), the accelerometer at x = 0, no
/// progress report and no cancellation: the loop as the verification tests drive it (unit
/// tests on hand-made tracks, integration tests on the FE track).
pub fn simulate_rigid_wheel(
    track: &ModalTrack,
    path: &dyn RailPath,
    wheel: Wheel,
    layout: &RunLayout,
    law: &mut dyn ContactLaw,
) -> Result<History, InteractionError> {
    simulate(
        track,
        path,
        wheel,
        &WheelModes::rigid(),
        layout,
        0.0,
        law,
        &mut |_| {},
        None,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A track of 13 modes (not a multiple of the lanes) on 6 DOFs with irregular values.
    fn track() -> ModalTrack {
        let n = 13;
        let lambda: Vec<c64> = (0..n)
            .map(|k| c64::new(-3.0 - 7.1 * k as f64, 400.0 + 913.7 * k as f64))
            .collect();
        let weight = (0..n).map(|k| if k == 4 { 1.0 } else { 2.0 }).collect();
        let shapes = (0..6 * n)
            .map(|i| {
                let t = i as f64;
                c64::new((0.37 * t).sin() * 1e-3, (0.91 * t + 0.2).cos() * 1e-3)
            })
            .collect();
        ModalTrack::new(lambda, weight, shapes)
    }

    struct Path;

    impl RailPath for Path {
        fn point(&self, x_m: f64) -> PointWeights {
            let a = x_m.fract().abs();
            PointWeights {
                dofs: [1, 2, 4, 5],
                weights: [1.0 - a, 0.3 * a, if a > 0.5 { 0.0 } else { a }, -0.2 * a],
            }
        }
        fn local_flexibility_m_per_n(&self, x_m: f64) -> f64 {
            1e-10 * (1.0 + x_m.fract().abs())
        }
    }

    /// The corrector and predictor as separate passes in complex arithmetic, sums in mode
    /// order: z after the step, psi at x2, and (sum, sum of the terms' magnitudes) of the
    /// acceleration, the rail deflection and the compliance.
    #[allow(clippy::type_complexity)]
    fn reference(
        t: &ModalTrack,
        s: &TrackStates,
        f1: f64,
        x2: f64,
    ) -> (Vec<c64>, Vec<c64>, [(f64, f64); 3]) {
        let get = |v: &Split, k: usize| c64::new(v.re[k], v.im[k]);
        let psi2 = t.shape_at(&Path.point(x2));
        let flex = Path.local_flexibility_m_per_n(x2);
        let mut sums = [(0.0, 0.0), (0.0, 0.0), (flex, flex)];
        let mut add = |i: usize, term: f64| {
            sums[i].0 += term;
            sums[i].1 += term.abs();
        };
        let mut z_next = Vec::new();
        for (k, &p2) in psi2.iter().enumerate() {
            let (psi, e1) = (get(&s.psi, k), get(&s.c.e1, k));
            let z = get(&s.z, k) + e1 * psi * f1;
            let w = t.weight[k];
            add(
                0,
                w * (get(&s.c.acc_shape, k) * (t.lambda[k] * z + psi * f1)).re,
            );
            let zp = get(&s.c.decay, k) * z + get(&s.c.drive, k) * psi * f1;
            add(1, w * (p2 * zp).re);
            add(2, w * (p2 * p2 * e1).re);
            z_next.push(zp);
        }
        (z_next, psi2, sums)
    }

    #[test]
    fn fused_pass_is_the_complex_corrector_and_predictor() {
        let t = track();
        let (mut s, _) = TrackStates::at_rest(&t, &Path, 2e-5, 0.25, 0.6, 3.3e4);
        s.predict(&Path, 0.4, 3.3e4);
        for (i, x2) in [0.55, 0.7, 1.9].into_iter().enumerate() {
            let f1 = 3.1e4 + 1e3 * i as f64;
            let (z, psi, sums) = reference(&t, &s, f1, x2);
            let (a, r, c) = s.correct_predict(&Path, f1, x2);
            // Each mode's state: the same operations, so the same bits.
            for k in 0..t.n_modes {
                assert_eq!(s.z.re[k].to_bits(), z[k].re.to_bits(), "z_{k}");
                assert_eq!(s.z.im[k].to_bits(), z[k].im.to_bits(), "z_{k}");
                assert_eq!(s.psi.re[k].to_bits(), psi[k].re.to_bits(), "psi_{k}");
                assert_eq!(s.psi.im[k].to_bits(), psi[k].im.to_bits(), "psi_{k}");
            }
            // The padding stays zero.
            assert!(s.z.re[t.n_modes..].iter().all(|&v| v == 0.0));
            // The sums only in another order: each order's round-off of n = 14 terms is at
            // most n eps times the sum of their magnitudes, so the two differ by 2 n eps of it.
            for (what, got, (sum, magnitude)) in [
                ("acceleration", a, sums[0]),
                ("rail deflection", r, sums[1]),
                ("compliance", c, sums[2]),
            ] {
                assert!(
                    (got - sum).abs() <= 28.0 * f64::EPSILON * magnitude,
                    "{what}: {got} vs {sum}"
                );
                assert!(magnitude > 0.0, "{what}: a sum of nonzero terms");
            }
        }
    }

    #[test]
    fn vector_and_portable_passes_agree_bit_for_bit() {
        let t = track();
        let (mut s, _) = TrackStates::at_rest(&t, &Path, 2e-5, 0.25, 0.6, 3.3e4);
        s.predict(&Path, 0.4, 3.3e4);
        let copy = |v: &Split| Split {
            re: v.re.clone(),
            im: v.im.clone(),
        };
        let (mut z, mut psi) = (copy(&s.z), copy(&s.psi));
        for (i, x2) in [0.55, 0.7, 0.9].into_iter().enumerate() {
            let f1 = 3.1e4 + 1e3 * i as f64;
            let p = Path.point(x2);
            let rows = ElementRows::new(&t, &p);
            let a = pass_portable::<true, true>(&s.c, &mut z, &mut psi, &rows, f1);
            let b = s.pass::<true, true>(&p, f1);
            for (x, y) in [
                (a.acceleration, b.acceleration),
                (a.rail, b.rail),
                (a.compliance, b.compliance),
            ] {
                assert_eq!(x.to_bits(), y.to_bits());
            }
            assert!(
                z.re.iter()
                    .zip(&s.z.re)
                    .all(|(x, y)| x.to_bits() == y.to_bits())
            );
            assert!(
                psi.im
                    .iter()
                    .zip(&s.psi.im)
                    .all(|(x, y)| x.to_bits() == y.to_bits())
            );
        }
        #[cfg(target_arch = "x86_64")]
        assert_eq!(s.avx2, std::is_x86_feature_detected!("avx2"));
    }
}
