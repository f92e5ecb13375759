//! The fast solver: constrained conjugate gradients (Polonsky & Keer 1999, Wear 231, 206–219;
//! the same iteration as CONTACT's NormCG, Vollebregt 2014) with the influence-matrix product
//! done by FFT.
//!
//! On a uniform grid the influence matrix is block-Toeplitz, A_ij = K(i - j), so u = A p is a
//! linear convolution. Zero-padding p to a grid of at least (2 nx - 1) × (2 ny - 1) points
//! (rounded up to an even length with prime factors 2, 3, 5) makes the circular convolution
//! of the FFT equal to the linear one on the nx × ny patch: O(N log N) per product instead of
//! O(N^2), and O(N) memory instead of a dense matrix.
//!
//! The iteration minimises the complementary energy (1/2) p'Ap - p'(delta - h) over p >= 0:
//! conjugate directions restricted to the loaded set, negative pressures set to zero after
//! each step, and elements with p = 0 and a negative gap re-admitted with p = -tau g (then the
//! conjugacy is restarted). The directions are preconditioned with the inverse of the
//! circulant approximation C of A: Strang's circulant on the unpadded nx × ny grid (periodic;
//! offsets d and n - d both take K(min(d, n - d))). Its spectrum is not positive everywhere,
//! so it is floored at 1e-3 of its maximum, which keeps C^-1 positive definite;
//! z = P C^-1 P g with P the restriction to the loaded set, in the spirit of Vollebregt's FFT
//! preconditioner (2014, without his deflation): it cuts the iterations from about 83 to 19
//! on 65k elements at tolerance 1e-9 (see the README benchmark), at the price of a second,
//! 4 times smaller FFT product per iteration (the padded grid's spectrum, used before, gives
//! the same iterations +-1 at 4 times the FFT size). For a prescribed force the mean gap over the loaded
//! set is removed from the gradient, the direction and A t, and p is rescaled to the force
//! after each step; the approach is then that mean gap. For an approach in series with a
//! compliance c ([`Load::Compliant`]: delta = delta0 - c F) the energy gains (1/2) kappa
//! (sum p)^2 with kappa = c dA: the gap is taken at the current delta, and the step's
//! curvature t'At gains kappa (sum t)^2; the preconditioner stays C^-1 (a rank-one change
//! costs CG at most one iteration).
//!
//! Convergence: the RMS gap residual over the loaded elements, relative to the largest
//! interpenetration max(delta - h), below the tolerance, and no unloaded element
//! penetrating by more than the tolerance times the same scale.

use super::influence::InfluenceTable;
use super::{ContactError, Load};
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// Smallest number >= n whose prime factors are only 2, 3 and 5.
pub fn smooth_size(n: usize) -> usize {
    let mut m = n.max(1);
    loop {
        let mut k = m;
        for f in [2, 3, 5] {
            while k.is_multiple_of(f) {
                k /= f;
            }
        }
        if k == 1 {
            return m;
        }
        m += 1;
    }
}

/// Smallest even number >= n whose prime factors are only 2, 3 and 5 (fast FFT lengths).
pub fn smooth_even_size(n: usize) -> usize {
    2 * smooth_size(n.div_ceil(2))
}

/// Rows per block of the transposes between the row and column FFTs.
const BLOCK: usize = 8;

/// The influence-matrix product u = A p on an nx × ny grid by FFT convolution.
pub struct FftInfluence {
    nx: usize,
    ny: usize,
    px: usize,
    py: usize,
    /// Number of complex coefficients of a real FFT of length px: px/2 + 1.
    kx_len: usize,
    r2c: Arc<dyn RealToComplex<f64>>,
    c2r: Arc<dyn ComplexToReal<f64>>,
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    /// Spectrum of the kernel, scaled by 1/(px py), layout kx * py + ky. The circulant kernel
    /// is even in both directions, so its spectrum is real.
    kernel_hat: Vec<f64>,
    /// The inverse of the kernel spectrum (floored), scaled likewise: the preconditioner's
    /// symbol on the periodic grid.
    inverse_hat: Vec<f64>,
    spec: Vec<Complex<f64>>,
    row_real: Vec<f64>,
    block: Vec<Complex<f64>>,
    scratch_real: Vec<Complex<f64>>,
    scratch_y: Vec<Complex<f64>>,
    /// The coefficients themselves, for sparse column updates.
    table: InfluenceTable,
    /// The preconditioner's operator on the unpadded periodic grid (Strang's circulant),
    /// when used.
    periodic: Option<Box<FftInfluence>>,
}

impl FftInfluence {
    /// Plans and kernel spectrum for the grid of `table` (nx × ny).
    pub fn new(table: &InfluenceTable) -> Self {
        let (nx, ny) = table.size();
        let mut op = Self::build(
            table,
            smooth_even_size(2 * nx - 1),
            smooth_even_size(2 * ny - 1),
            false,
        );
        op.periodic = Some(Box::new(Self::build(table, nx, ny, true)));
        op
    }

    /// Plans and spectra on a px × py grid: zero-padded linear convolution, or (periodic,
    /// px = nx, py = ny) Strang's circulant, offsets d and n - d both given K(min(d, n - d)).
    fn build(table: &InfluenceTable, px: usize, py: usize, periodic: bool) -> Self {
        let (nx, ny) = table.size();
        let mut rp = RealFftPlanner::<f64>::new();
        let r2c = rp.plan_fft_forward(px);
        let c2r = rp.plan_fft_inverse(px);
        let mut cp = FftPlanner::<f64>::new();
        let fwd = cp.plan_fft_forward(py);
        let inv = cp.plan_fft_inverse(py);
        let kx_len = px / 2 + 1;
        let scratch_real =
            vec![Complex::default(); r2c.get_scratch_len().max(c2r.get_scratch_len())];
        let scratch_y = vec![
            Complex::default();
            fwd.get_inplace_scratch_len()
                .max(inv.get_inplace_scratch_len())
        ];
        let mut op = Self {
            nx,
            ny,
            px,
            py,
            kx_len,
            r2c,
            c2r,
            fwd,
            inv,
            kernel_hat: Vec::new(),
            inverse_hat: Vec::new(),
            spec: vec![Complex::default(); kx_len * py],
            row_real: vec![0.0; px],
            block: vec![Complex::default(); BLOCK * kx_len],
            scratch_real,
            scratch_y,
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
        let (py, kl) = (self.py, self.kx_len);
        // Rows are transformed in blocks of BLOCK and written to the column-major spectrum
        // BLOCK values at a time (a cache-friendly transpose).
        for iy0 in (0..src_ny).step_by(BLOCK) {
            let rows = BLOCK.min(src_ny - iy0);
            for b in 0..rows {
                let iy = iy0 + b;
                self.row_real[..src_nx].copy_from_slice(&src[iy * src_nx..(iy + 1) * src_nx]);
                self.row_real[src_nx..].fill(0.0);
                // Lengths match the plan by construction: the call cannot fail.
                let _ = self.r2c.process_with_scratch(
                    &mut self.row_real,
                    &mut self.block[b * kl..(b + 1) * kl],
                    &mut self.scratch_real,
                );
            }
            for kx in 0..kl {
                let col = &mut self.spec[kx * py + iy0..kx * py + iy0 + rows];
                for (b, c) in col.iter_mut().enumerate() {
                    *c = self.block[b * kl + kx];
                }
            }
        }
        for kx in 0..kl {
            self.spec[kx * py + src_ny..(kx + 1) * py].fill(Complex::default());
        }
        self.fwd
            .process_with_scratch(&mut self.spec, &mut self.scratch_y);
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
        let (nx, ny, py) = (self.nx, self.ny, self.py);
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
            .process_with_scratch(&mut self.spec, &mut self.scratch_y);
        let kl = self.kx_len;
        for iy0 in (0..ny).step_by(BLOCK) {
            let rows = BLOCK.min(ny - iy0);
            for kx in 0..kl {
                let col = &self.spec[kx * py + iy0..kx * py + iy0 + rows];
                for (b, c) in col.iter().enumerate() {
                    self.block[b * kl + kx] = *c;
                }
            }
            for b in 0..rows {
                let iy = iy0 + b;
                let row = &mut self.block[b * kl..(b + 1) * kl];
                // The product of two real signals' spectra: DC and Nyquist are real up to
                // rounding.
                row[0].im = 0.0;
                if self.px.is_multiple_of(2) {
                    row[kl - 1].im = 0.0;
                }
                let _ =
                    self.c2r
                        .process_with_scratch(row, &mut self.row_real, &mut self.scratch_real);
                u[iy * nx..(iy + 1) * nx].copy_from_slice(&self.row_real[..nx]);
            }
        }
    }
}

/// Settings of an iterative contact solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterativeSettings {
    /// Relative tolerance (see the module documentation).
    pub tolerance: f64,
    /// Iteration limit; reaching it is an error.
    pub max_iterations: usize,
}

/// Outcome of a grid solve: the pressure is left in the caller's slice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridOutcome {
    /// Approach delta in m (given, or the computed one for a prescribed force).
    pub approach_m: f64,
    /// Iterations done.
    pub iterations: usize,
}

/// Work vectors of [`solve_cg`], kept between solves (no allocation per solve), and the
/// displacement u = A p of the last solution.
#[derive(Debug, Clone, Default)]
pub struct CgWorkspace {
    u: Vec<f64>,
    g: Vec<f64>,
    t: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    masked: Vec<f64>,
    /// Whether `u` holds A p of the starting pressure of the next solve.
    u_known: bool,
}

impl CgWorkspace {
    /// Empty workspace.
    pub fn new() -> Self {
        Self::default()
    }

    /// The displacement u = A p in m of the pressure left by the last [`solve_cg`]
    /// (fresh FFT product or at most 32 exact incremental updates of one: rounding only).
    pub fn displacement_m(&self) -> &[f64] {
        &self.u
    }

    /// Declare `u_m` = A p of the starting pressure of the next [`solve_cg`] (a warm start at
    /// unchanged grid): its first FFT product is skipped.
    pub fn set_start_displacement(&mut self, u_m: &[f64]) {
        self.u.clear();
        self.u.extend_from_slice(u_m);
        self.u_known = true;
    }
}

/// Solve the discrete contact problem on the grid of `op` for the profile difference `h`
/// (m, row-major) and the load, by constrained CG. `pressure` (Pa) holds the starting guess
/// (all zero: a cold start) and receives the solution; `ws` holds the work vectors and
/// receives u = A p ([`CgWorkspace::displacement_m`]). For `Load::Force` the force is
/// F = sum p * element_area_m2.
pub fn solve_cg(
    op: &mut FftInfluence,
    h: &[f64],
    load: Load,
    element_area_m2: f64,
    settings: IterativeSettings,
    pressure: &mut [f64],
    ws: &mut CgWorkspace,
) -> Result<GridOutcome, ContactError> {
    let n = h.len();
    let u_known = std::mem::take(&mut ws.u_known) && ws.u.len() == n;
    for v in [
        &mut ws.u,
        &mut ws.g,
        &mut ws.t,
        &mut ws.r,
        &mut ws.z,
        &mut ws.masked,
    ] {
        v.resize(n, 0.0);
    }
    let CgWorkspace {
        u,
        g,
        t,
        r,
        z,
        masked,
        ..
    } = ws;
    // Plain slices: the loops below then keep their base pointers in registers.
    let (u, g, t, r, z, masked) = (
        &mut u[..],
        &mut g[..],
        &mut t[..],
        &mut r[..],
        &mut z[..],
        &mut masked[..],
    );
    t.fill(0.0);
    let h_min = h.iter().copied().fold(f64::INFINITY, f64::min);
    let target_sum = match load {
        Load::Force(f) => Some(f / element_area_m2),
        Load::Approach(_) | Load::Compliant { .. } => None,
    };
    // Prescribed or compliant approach: delta = delta0 - kappa sum p.
    let line = load.approach_line(element_area_m2);
    let cold = pressure.iter().all(|&p| p <= 0.0);
    // u holds A p (by FFT, or by exact incremental updates since the last FFT).
    let mut u_valid = false;
    match (line, target_sum) {
        (Some((delta0, kappa)), _) => {
            if cold {
                // Start from the interpenetration shape at the largest possible approach.
                for (p, &hi) in pressure.iter_mut().zip(h) {
                    *p = (delta0 - hi).max(0.0);
                }
            }
            // Scale the starting shape (interpenetration, or the previous solution) to
            // minimise the energy along it: s = p'(delta0 - h) / (p'Ap + kappa (sum p)^2).
            if cold || !u_known {
                op.apply(pressure, u);
            }
            u_valid = true;
            let num: f64 = pressure
                .iter()
                .zip(h)
                .map(|(p, hi)| p * (delta0 - hi))
                .sum();
            let sum: f64 = pressure.iter().sum();
            let den: f64 = pressure
                .iter()
                .zip(u.iter())
                .map(|(p, ui)| p * ui)
                .sum::<f64>()
                + kappa * sum * sum;
            if den > 0.0 && num > 0.0 {
                let s = num / den;
                pressure.iter_mut().for_each(|p| *p *= s);
                u.iter_mut().for_each(|ui| *ui *= s);
            }
        }
        (None, target) => {
            let s = target.unwrap_or(0.0);
            if cold {
                pressure.fill(s / n as f64);
            } else {
                let sum: f64 = pressure.iter().sum();
                pressure.iter_mut().for_each(|p| *p *= s / sum);
            }
        }
    }
    let mut g_old = 1.0;
    let mut restart = true;
    let mut iterations = 0;
    // u = A p is updated incrementally (u -= tau A t, plus single columns for the elements
    // set to zero or re-admitted) so that each iteration needs only the FFT products A t and
    // C^-1 g; it is recomputed by FFT when many elements changed and every REFRESH
    // iterations. The updates are exact up to rounding (A t is the same FFT product, the
    // columns are the tabulated coefficients), so after at most REFRESH of them u is A p to
    // about 1e-14 relative, far below any tolerance the solver accepts (>= 1e-12 in the
    // tests): convergence is judged on it without a confirming FFT product.
    const REFRESH: usize = 32;
    const MAX_COLUMN_UPDATES: usize = 32;
    let mut since_refresh = 0;
    let mut changed: Vec<(usize, f64)> = Vec::new();
    let mut restarted = false;
    loop {
        if !u_valid {
            op.apply(pressure, u);
            u_valid = true;
            since_refresh = 0;
        }
        // Gap before the approach, loaded count, their gap sum and the pressure sum (the
        // loops are written branch-free over zipped slices so that they vectorise).
        let (mut n_c, mut mean, mut p_sum) = (0usize, 0.0, 0.0);
        for ((gi, (&ui, &hi)), &pi) in g.iter_mut().zip(u.iter().zip(h)).zip(pressure.iter()) {
            let v = ui + hi;
            *gi = v;
            let on = pi > 0.0;
            n_c += usize::from(on);
            mean += if on { v } else { 0.0 };
            p_sum += pi;
        }
        if n_c == 0 {
            // A projected step can empty a patch of a few elements (a wheel barely touching,
            // as at a flat's edge). For a prescribed approach the interpenetration shape is a
            // valid start with a non-empty contact (delta > min h here): restart from it once.
            match line {
                Some((delta0, _)) if !restarted => {
                    restarted = true;
                    for (p, &hi) in pressure.iter_mut().zip(h) {
                        *p = (delta0 - hi).max(0.0);
                    }
                    u_valid = false;
                    restart = true;
                    continue;
                }
                _ => {
                    return Err(ContactError::Numerical(
                        "CG lost every loaded element (no contact left)".to_string(),
                    ));
                }
            }
        }
        mean /= n_c as f64;
        let delta = match line {
            Some((delta0, kappa)) => delta0 - kappa * p_sum,
            None => mean,
        };
        let scale = (delta - h_min).max(f64::MIN_POSITIVE);
        let limit = -settings.tolerance * scale;
        // Gap g = u + h - delta; its loaded part (the CG residual) and whether an unloaded
        // element penetrates beyond the tolerance.
        let mut big_g = 0.0;
        let mut violations = 0usize;
        for ((gi, mi), &pi) in g.iter_mut().zip(masked.iter_mut()).zip(pressure.iter()) {
            let v = *gi - delta;
            *gi = v;
            let on = pi > 0.0;
            let m = if on { v } else { 0.0 };
            *mi = m;
            big_g += m * m;
            violations += usize::from(!on && v < limit);
        }
        if !big_g.is_finite() {
            return Err(ContactError::Numerical(format!(
                "non-finite gap residual after {iterations} CG iterations"
            )));
        }
        let residual = (big_g / n_c as f64).sqrt() / scale;
        if residual <= settings.tolerance && violations == 0 {
            return Ok(GridOutcome {
                approach_m: delta,
                iterations,
            });
        }
        if iterations >= settings.max_iterations {
            return Err(ContactError::NoConvergence {
                solver: "CG-FFT contact solver",
                iterations,
                residual,
                tolerance: settings.tolerance,
            });
        }
        iterations += 1;
        if residual <= settings.tolerance && violations > 0 {
            // The loaded set is balanced but unloaded elements penetrate (as when a patch of
            // one element has closed its own gap exactly while its neighbours still
            // interpenetrate, and the CG direction vanishes): admit each with the pressure
            // that would close its gap alone, -g / A_kk, and restart the conjugacy.
            let diagonal = op.diagonal_m_per_pa();
            changed.clear();
            for (i, (pi, &gi)) in pressure.iter_mut().zip(g.iter()).enumerate() {
                if *pi <= 0.0 && gi < limit {
                    *pi = -gi / diagonal;
                    changed.push((i, *pi));
                }
            }
            since_refresh += 1;
            if changed.len() > MAX_COLUMN_UPDATES || since_refresh >= REFRESH {
                u_valid = false;
            } else {
                for &(k, dp) in &changed {
                    op.add_column(k, dp, u);
                }
            }
            if let Some(s) = target_sum {
                rescale_to_sum(pressure, u, s)?;
            }
            restart = true;
            continue;
        }
        // Preconditioned direction z = P_C C^-1 P_C g (C: circulant approximation of A).
        op.apply_inverse(masked, z);
        if target_sum.is_some() {
            // Keep the total force: the direction sums to zero over the loaded set (as g).
            let z_mean = z
                .iter()
                .zip(pressure.iter())
                .map(|(&zi, &pi)| if pi > 0.0 { zi } else { 0.0 })
                .sum::<f64>()
                / n_c as f64;
            z.iter_mut().for_each(|zi| *zi -= z_mean);
        }
        let mut gz = 0.0;
        for ((zi, &mi), &pi) in z.iter_mut().zip(masked.iter()).zip(pressure.iter()) {
            let v = if pi > 0.0 { *zi } else { 0.0 };
            *zi = v;
            gz += mi * v;
        }
        if !(gz > 0.0 && gz.is_finite()) {
            return Err(ContactError::Numerical(format!(
                "preconditioned residual g'z = {gz:e} is not positive"
            )));
        }
        let beta = if restart { 0.0 } else { gz / g_old };
        // z is zero off the loaded set, and so is t after this update.
        for (ti, (&zi, &pi)) in t.iter_mut().zip(z.iter().zip(pressure.iter())) {
            *ti = if pi > 0.0 { zi + beta * *ti } else { 0.0 };
        }
        g_old = gz;
        op.apply(t, r);
        let r_mean = if target_sum.is_some() {
            r.iter()
                .zip(pressure.iter())
                .map(|(&ri, &pi)| if pi > 0.0 { ri } else { 0.0 })
                .sum::<f64>()
                / n_c as f64
        } else {
            0.0
        };
        // t vanishes off the loaded set: these sums run over it.
        let (mut num, mut den, mut t_sum) = (0.0, 0.0, 0.0);
        for ((&mi, &ti), &ri) in masked.iter().zip(t.iter()).zip(r.iter()) {
            num += mi * ti;
            den += (ri - r_mean) * ti;
            t_sum += ti;
        }
        // The series spring's part of t'(A + kappa 1 1')t.
        if let Some((_, kappa)) = line {
            den += kappa * t_sum * t_sum;
        }
        if !(den > 0.0 && den.is_finite()) {
            return Err(ContactError::Numerical(format!(
                "CG step has non-positive curvature t'At = {den:e} (influence matrix not positive definite?)"
            )));
        }
        let tau = num / den;
        restart = false;
        changed.clear();
        for i in 0..n {
            let pi = pressure[i];
            if pi > 0.0 {
                let stepped = pi - tau * t[i];
                if stepped < 0.0 {
                    changed.push((i, -stepped));
                    pressure[i] = 0.0;
                } else {
                    pressure[i] = stepped;
                }
            } else if g[i] < 0.0 {
                pressure[i] = -tau * g[i];
                changed.push((i, pressure[i]));
                restart = true;
            }
        }
        since_refresh += 1;
        if changed.len() > MAX_COLUMN_UPDATES || since_refresh >= REFRESH {
            u_valid = false;
        } else {
            for (ui, &ri) in u.iter_mut().zip(r.iter()) {
                *ui -= tau * ri;
            }
            for &(k, dp) in &changed {
                op.add_column(k, dp, u);
            }
        }
        if let Some(s) = target_sum {
            rescale_to_sum(pressure, u, s)?;
        }
    }
}

/// Scale the pressure (and its displacement u = A p) to the element sum `target` (a
/// prescribed force over the element area).
fn rescale_to_sum(pressure: &mut [f64], u: &mut [f64], target: f64) -> Result<(), ContactError> {
    let sum: f64 = pressure.iter().sum();
    if sum.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return Err(ContactError::Numerical(
            "CG pressure vanished under a prescribed force".to_string(),
        ));
    }
    let factor = target / sum;
    pressure.iter_mut().for_each(|p| *p *= factor);
    u.iter_mut().for_each(|ui| *ui *= factor);
    Ok(())
}

/// Solve A_CC x = b on the elements where `mask` is true (x = 0 elsewhere) by plain
/// conjugate gradients with FFT products; the relative residual |r| / |b| must fall below
/// the tolerance. Returns the iterations.
pub fn solve_masked(
    op: &mut FftInfluence,
    mask: &[bool],
    b: &[f64],
    x: &mut [f64],
    settings: IterativeSettings,
) -> Result<usize, ContactError> {
    let n = b.len();
    let mut r: Vec<f64> = (0..n).map(|i| if mask[i] { b[i] } else { 0.0 }).collect();
    x.fill(0.0);
    let b_norm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
    if b_norm == 0.0 {
        return Ok(0);
    }
    let mut d = r.clone();
    let mut ad = vec![0.0; n];
    let mut rr: f64 = r.iter().map(|v| v * v).sum();
    for it in 0..settings.max_iterations {
        if rr.sqrt() <= settings.tolerance * b_norm {
            return Ok(it);
        }
        op.apply(&d, &mut ad);
        let dad: f64 = (0..n).filter(|&i| mask[i]).map(|i| d[i] * ad[i]).sum();
        if !(dad > 0.0 && dad.is_finite()) {
            return Err(ContactError::Numerical(format!(
                "CG on the contact set: non-positive curvature {dad:e}"
            )));
        }
        let alpha = rr / dad;
        for i in 0..n {
            if mask[i] {
                x[i] += alpha * d[i];
                r[i] -= alpha * ad[i];
            }
        }
        let rr_new: f64 = r.iter().map(|v| v * v).sum();
        let beta = rr_new / rr;
        rr = rr_new;
        for i in 0..n {
            d[i] = if mask[i] { r[i] + beta * d[i] } else { 0.0 };
        }
    }
    Err(ContactError::NoConvergence {
        solver: "CG on the contact set",
        iterations: settings.max_iterations,
        residual: rr.sqrt() / b_norm,
        tolerance: settings.tolerance,
    })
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

    #[test]
    fn smooth_sizes() {
        assert_eq!(smooth_even_size(1), 2);
        assert_eq!(smooth_even_size(13), 16);
        assert_eq!(smooth_even_size(31), 32);
        assert_eq!(smooth_even_size(33), 36);
        assert_eq!(smooth_even_size(99), 100);
    }
}
