//! Constrained conjugate gradients for the discrete contact problem (Polonsky & Keer 1999,
//! Wear 231, 206–219; the same iteration as CONTACT's NormCG, Vollebregt 2014).
//!
//! The iteration minimises the complementary energy (1/2) p'Ap - p'(delta - h) over p >= 0:
//! conjugate directions restricted to the loaded set, negative pressures set to zero after
//! each step, and elements with p = 0 and a negative gap re-admitted with p = -tau g (then the
//! conjugacy is restarted). The directions are preconditioned, z = P C^-1 P g with P the
//! restriction to the loaded set and C the circulant of [`super::FftInfluence`]. For a
//! prescribed force the mean gap over the loaded set is removed from the gradient, the
//! direction and A t, and p is rescaled to the force after each step; the approach is then
//! that mean gap. For an approach in series with a compliance c ([`Load::Compliant`]:
//! delta = delta0 - c F) the energy gains (1/2) kappa (sum p)^2 with kappa = c dA: the gap is
//! taken at the current delta, and the step's curvature t'At gains kappa (sum t)^2; the
//! preconditioner stays C^-1 (a rank-one change costs CG at most one iteration).
//!
//! Convergence: the RMS gap residual over the loaded elements, relative to the largest
//! interpenetration max(delta - h), below the tolerance, and no unloaded element
//! penetrating by more than the tolerance times the same scale.
//!
//! Cost per iteration: one FFT product A t on the padded grid and one C^-1 g on the 4 times
//! smaller periodic grid, both in f32 ([`FftInfluence::apply_single`],
//! [`FftInfluence::apply_inverse`]); u = A p is updated incrementally (u -= tau A t, plus
//! exact single columns) and refreshed by an f64 FFT product every `REFRESH` iterations or
//! when more than `MAX_COLUMN_UPDATES` elements changed.
//!
//! Mixed precision: a direction's A t in f32 errs by a few 1e-7 of its largest value, so u
//! drifts from A p by about that fraction of the solve's total change of u, and the CG only
//! needs A t to a few digits (the step length and the next direction). Convergence is
//! therefore certified in f64: when the test passes on a u that holds f32 steps, u is
//! recomputed as the f64 product A p and the test repeated on it; if it fails there, the
//! iteration continues with f64 products (iterative refinement: the f32 phase has brought
//! the answer to about 1e-7 of the solve's change, which for tolerances far below the
//! default 1e-5 is not enough). The answer always meets the tolerance on the f64 gap
//! (docs/numerics.md, "Mixed precision in the CG").

use super::FftInfluence;
use super::lanes::Passes;
use crate::contact::{ContactError, Load};

/// Iterations between f64 FFT refreshes of u = A p. The incremental updates (u -= tau A t,
/// plus single columns for the elements set to zero or re-admitted) are A p up to the f32
/// rounding of the steps' A t (the columns are the tabulated coefficients); convergence is
/// certified on an f64 product (see the module documentation), and the refresh bounds the
/// drift of a long solve.
const REFRESH: usize = 32;
/// More changed elements than this in one step: u is recomputed by FFT instead.
const MAX_COLUMN_UPDATES: usize = 32;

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
    /// Elements changed by the last step (see `IterationState`).
    changed: Vec<(usize, f64)>,
    /// Whether `u` holds A p of the starting pressure of the next solve.
    u_known: bool,
    /// Start displacements extrapolated from earlier ones since `u` was last an FFT product
    /// (0: an FFT product and at most `REFRESH` exact incremental updates).
    u_age: usize,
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

    /// How many linear extrapolations of earlier displacements
    /// ([`CgWorkspace::set_extrapolated_start_displacement`]) stand between
    /// [`CgWorkspace::displacement_m`] and its last FFT product (0: none).
    pub fn displacement_age(&self) -> usize {
        self.u_age
    }

    /// Declare `u_m` = A p of the starting pressure of the next [`solve_cg`] (a warm start at
    /// unchanged grid), `age` extrapolations from an FFT product
    /// ([`CgWorkspace::displacement_age`]): its first FFT product is skipped.
    pub fn set_start_displacement(&mut self, u_m: &[f64], age: usize) {
        self.u.clear();
        self.u.extend_from_slice(u_m);
        self.u_known = true;
        self.u_age = age;
    }

    /// Declare the displacement of the extrapolated start p0 = 2 p_n - p_e + sum_k c_k e_k
    /// (the last two solutions p_n, p_e on this grid, and the clipped elements k raised by
    /// c_k >= 0 to zero pressure) as A p0 = 2 u_n - u_e + sum_k c_k A e_k from their
    /// displacements `u_now_m`, `u_before_m` (A is linear; the columns are the tabulated
    /// coefficients of `op`): exact up to rounding, without an FFT product. `age` is the
    /// larger age of the two ([`CgWorkspace::displacement_age`]); the result's is one more.
    pub fn set_extrapolated_start_displacement(
        &mut self,
        op: &FftInfluence,
        u_now_m: &[f64],
        u_before_m: &[f64],
        clipped: &[(usize, f64)],
        age: usize,
    ) {
        self.u.clear();
        self.u.extend(
            u_now_m
                .iter()
                .zip(u_before_m)
                .map(|(&un, &ue)| 2.0 * un - ue),
        );
        for &(k, c) in clipped {
            op.add_column(k, c, &mut self.u);
        }
        self.u_known = true;
        self.u_age = age + 1;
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
        changed,
        u_age,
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
    let problem = Problem {
        passes: Passes::detect(),
        h,
        h_min: h.iter().copied().fold(f64::INFINITY, f64::min),
        line: load.approach_line(element_area_m2),
        target_sum: match load {
            Load::Force(f) => Some(f / element_area_m2),
            Load::Approach(_) | Load::Compliant { .. } => None,
        },
        settings,
    };
    let mut state = IterationState {
        u_valid: start(op, &problem, pressure, u, u_known, u_age),
        since_refresh: 0,
        single_updates: false,
        single: true,
        changed,
        restart: true,
        restarted: false,
        g_old: 1.0,
    };
    let mut iterations = 0;
    loop {
        if !state.u_valid {
            op.apply(pressure, u);
            *u_age = 0;
            state.u_valid = true;
            state.since_refresh = 0;
            state.single_updates = false;
        }
        let Some(gap) = gap_residual(&problem, pressure, u, g, masked, iterations)? else {
            state.refill_emptied_patch(&problem, pressure)?;
            continue;
        };
        if gap.residual <= settings.tolerance && gap.violations == 0 {
            if state.single_updates {
                // u carries f32 products: certify on the f64 product A p, and continue in
                // f64 if the answer falls short of the tolerance there.
                state.u_valid = false;
                state.single = false;
                state.restart = true;
                continue;
            }
            return Ok(GridOutcome {
                approach_m: gap.delta,
                iterations,
            });
        }
        if iterations >= settings.max_iterations {
            return Err(ContactError::NoConvergence {
                solver: "CG-FFT contact solver",
                iterations,
                residual: gap.residual,
                tolerance: settings.tolerance,
            });
        }
        iterations += 1;
        if gap.residual <= settings.tolerance {
            // The loaded set is balanced but unloaded elements penetrate.
            state.admit_penetrating(op, pressure, g, gap.limit);
            state.sync_displacement(op, u);
        } else {
            let gz = preconditioned_direction(op, &problem, pressure, masked, z, gap.loaded)?;
            let beta = if state.restart { 0.0 } else { gz / state.g_old };
            // t = P z + beta t: zero off the loaded set.
            problem.passes.direction(t, z, pressure, beta);
            state.g_old = gz;
            if state.single {
                op.apply_single(t, r);
                state.single_updates = true;
            } else {
                op.apply(t, r);
            }
            let tau = step_length(&problem, pressure, masked, t, r, gap.loaded)?;
            // p -= tau t on the loaded set, negative results set to zero; unloaded elements
            // with a negative gap admitted with p = -tau g (restarting the conjugacy); in the
            // same pass u -= tau A t, the step's part of the displacement update
            // (`sync_displacement` adds the changed elements' columns).
            state.changed.clear();
            state.restart = problem
                .passes
                .project(pressure, t, g, tau, u, r, state.changed);
            state.sync_displacement(op, u);
        }
        if let Some(s) = problem.target_sum {
            rescale_to_sum(problem.passes, pressure, u, s)?;
        }
    }
}

/// The fixed data of one solve.
struct Problem<'a> {
    /// The vector passes (fixed-order lane sums) for this CPU.
    passes: Passes,
    /// Profile difference on the grid in m.
    h: &'a [f64],
    /// Its minimum in m.
    h_min: f64,
    /// Prescribed or compliant approach: delta = delta0 - kappa sum p, as (delta0, kappa).
    line: Option<(f64, f64)>,
    /// Prescribed force: the pressure sum F / dA in Pa.
    target_sum: Option<f64>,
    settings: IterativeSettings,
}

/// What changes from one iteration to the next besides the vectors.
struct IterationState<'w> {
    /// Whether u holds A p (by FFT, or by exact incremental updates since the last FFT).
    u_valid: bool,
    /// Incremental updates of u since its last FFT product.
    since_refresh: usize,
    /// Whether u holds steps -tau A t with A t in f32 since its last f64 product.
    single_updates: bool,
    /// Whether the steps' A t are f32 products (until the first certification).
    single: bool,
    /// Elements whose pressure was set to zero or admitted in the last step, with the change.
    changed: &'w mut Vec<(usize, f64)>,
    /// Whether the next direction restarts the conjugacy (beta = 0).
    restart: bool,
    /// Whether the emptied-patch restart was used.
    restarted: bool,
    /// g'z of the previous direction.
    g_old: f64,
}

/// The gap on the grid at the current pressure.
struct Gap {
    /// Number of loaded elements (> 0).
    loaded: usize,
    /// The approach in m: prescribed, compliant, or the mean gap for a force.
    delta: f64,
    /// Gap below which an unloaded element counts as penetrating, m (negative).
    limit: f64,
    /// RMS gap over the loaded elements relative to delta - min h.
    residual: f64,
    /// Unloaded elements penetrating beyond `limit`.
    violations: usize,
}

/// The starting pressure: for an approach, the interpenetration shape when cold (else the
/// given pressure), scaled to minimise the energy along it (s = p'(delta0 - h) /
/// (p'Ap + kappa (sum p)^2)); for a force, uniform when cold, else the given shape, scaled to
/// the force. Returns whether u = A p is valid afterwards.
fn start(
    op: &mut FftInfluence,
    problem: &Problem,
    pressure: &mut [f64],
    u: &mut [f64],
    u_known: bool,
    u_age: &mut usize,
) -> bool {
    let (h, passes) = (problem.h, problem.passes);
    let cold = pressure.iter().all(|&p| p <= 0.0);
    let Some((delta0, kappa)) = problem.line else {
        let s = problem.target_sum.unwrap_or(0.0);
        if cold {
            pressure.fill(s / h.len() as f64);
        } else {
            let sum = passes.sum(pressure);
            passes.scale(pressure, s / sum);
        }
        return false;
    };
    if cold {
        for (p, &hi) in pressure.iter_mut().zip(h) {
            *p = (delta0 - hi).max(0.0);
        }
    }
    if cold || !u_known {
        op.apply(pressure, u);
        *u_age = 0;
    }
    let sums = passes.start_sums(pressure, h, u, delta0);
    let (num, den) = (sums.num, sums.pu + kappa * sums.sum * sums.sum);
    if den > 0.0 && num > 0.0 {
        let s = num / den;
        passes.scale(pressure, s);
        passes.scale(u, s);
    }
    true
}

/// The gap g = u + h - delta into `g`, its loaded part (the CG residual) into `masked`, and
/// the convergence measures; `None` when no element is loaded. The sums are the fixed-order
/// lane sums of [`Passes`].
fn gap_residual(
    problem: &Problem,
    pressure: &[f64],
    u: &[f64],
    g: &mut [f64],
    masked: &mut [f64],
    iterations: usize,
) -> Result<Option<Gap>, ContactError> {
    let passes = problem.passes;
    let delta = match problem.line {
        // The approach does not depend on the gap: one pass after the pressure sum.
        Some((delta0, kappa)) => delta0 - kappa * passes.sum(pressure),
        // A prescribed force: the approach is the mean gap over the loaded set.
        None => {
            let (n_c, sum) = passes.loaded_gap_sum(u, problem.h, pressure);
            if n_c == 0 {
                return Ok(None);
            }
            sum / n_c as f64
        }
    };
    let scale = (delta - problem.h_min).max(f64::MIN_POSITIVE);
    let limit = -problem.settings.tolerance * scale;
    let sums = passes.gap(u, problem.h, pressure, delta, limit, g, masked);
    if sums.loaded == 0 {
        return Ok(None);
    }
    if !sums.squares.is_finite() {
        return Err(ContactError::Numerical(format!(
            "non-finite gap residual after {iterations} CG iterations"
        )));
    }
    Ok(Some(Gap {
        loaded: sums.loaded,
        delta,
        limit,
        residual: (sums.squares / sums.loaded as f64).sqrt() / scale,
        violations: sums.violations,
    }))
}

/// The preconditioned direction z = C^-1 P g (P z, zero off the loaded set, is the direction;
/// for a force, with zero sum over the loaded set, as g), and g'z = g'P z (> 0).
fn preconditioned_direction(
    op: &mut FftInfluence,
    problem: &Problem,
    pressure: &[f64],
    masked: &[f64],
    z: &mut [f64],
    loaded: usize,
) -> Result<f64, ContactError> {
    op.apply_inverse(masked, z);
    if problem.target_sum.is_some() {
        let z_mean = problem.passes.masked_sum(z, pressure) / loaded as f64;
        z.iter_mut().for_each(|zi| *zi -= z_mean);
    }
    // g is zero off the loaded set, so g'z needs no mask; z is masked where it is used (the
    // direction update).
    let gz = problem.passes.dot(masked, z);
    if !(gz > 0.0 && gz.is_finite()) {
        return Err(ContactError::Numerical(format!(
            "preconditioned residual g'z = {gz:e} is not positive"
        )));
    }
    Ok(gz)
}

/// The step tau = g't / t'(A + kappa 1 1')t along t (A t in `r`; for a force, A t less its
/// mean over the loaded set). t vanishes off the loaded set: the sums run over it.
fn step_length(
    problem: &Problem,
    pressure: &[f64],
    masked: &[f64],
    t: &[f64],
    r: &[f64],
    loaded: usize,
) -> Result<f64, ContactError> {
    let r_mean = if problem.target_sum.is_some() {
        problem.passes.masked_sum(r, pressure) / loaded as f64
    } else {
        0.0
    };
    let sums = problem.passes.step_sums(masked, t, r, r_mean);
    let (num, mut den) = (sums.num, sums.den);
    // The series spring's part of t'(A + kappa 1 1')t.
    if let Some((_, kappa)) = problem.line {
        den += kappa * sums.t_sum * sums.t_sum;
    }
    if !(den > 0.0 && den.is_finite()) {
        return Err(ContactError::Numerical(format!(
            "CG step has non-positive curvature t'At = {den:e} (influence matrix not positive definite?)"
        )));
    }
    Ok(num / den)
}

impl IterationState<'_> {
    /// A projected step emptied the patch (possible for a patch of a few elements, a wheel
    /// barely touching at a flat's edge): for a prescribed approach the interpenetration
    /// shape is a valid start with a non-empty contact (delta > min h here), used once; else
    /// an error.
    fn refill_emptied_patch(
        &mut self,
        problem: &Problem,
        pressure: &mut [f64],
    ) -> Result<(), ContactError> {
        match problem.line {
            Some((delta0, _)) if !self.restarted => {
                self.restarted = true;
                for (p, &hi) in pressure.iter_mut().zip(problem.h) {
                    *p = (delta0 - hi).max(0.0);
                }
                self.u_valid = false;
                self.restart = true;
                Ok(())
            }
            _ => Err(ContactError::Numerical(
                "CG lost every loaded element (no contact left)".to_string(),
            )),
        }
    }

    /// Admit every unloaded element whose gap is below `limit` with the pressure -g / A_kk
    /// that would close its gap alone, and restart the conjugacy: the loaded set is balanced
    /// while they penetrate (a patch of one element that closed its own gap exactly, so the
    /// CG direction vanishes).
    fn admit_penetrating(
        &mut self,
        op: &FftInfluence,
        pressure: &mut [f64],
        g: &[f64],
        limit: f64,
    ) {
        let diagonal = op.diagonal_m_per_pa();
        self.changed.clear();
        for (i, (pi, &gi)) in pressure.iter_mut().zip(g).enumerate() {
            if *pi <= 0.0 && gi < limit {
                *pi = -gi / diagonal;
                self.changed.push((i, *pi));
            }
        }
        self.restart = true;
    }

    /// Bring u = A p up to date after a pressure change (the step's u -= tau A t already
    /// done): one column per changed element; or mark it for an FFT refresh.
    fn sync_displacement(&mut self, op: &FftInfluence, u: &mut [f64]) {
        self.since_refresh += 1;
        if self.changed.len() > MAX_COLUMN_UPDATES || self.since_refresh >= REFRESH {
            self.u_valid = false;
            return;
        }
        for &(k, dp) in self.changed.iter() {
            op.add_column(k, dp, u);
        }
    }
}

/// Scale the pressure (and its displacement u = A p) to the element sum `target` (a
/// prescribed force over the element area).
fn rescale_to_sum(
    passes: Passes,
    pressure: &mut [f64],
    u: &mut [f64],
    target: f64,
) -> Result<(), ContactError> {
    let sum = passes.sum(pressure);
    if sum.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return Err(ContactError::Numerical(
            "CG pressure vanished under a prescribed force".to_string(),
        ));
    }
    let factor = target / sum;
    passes.scale(pressure, factor);
    passes.scale(u, factor);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::influence::InfluenceTable;

    /// A pressure field of contact-like shape (an ellipse of positive values, zero outside)
    /// whose centre and size move with `phase`, in Pa.
    fn patch(nx: usize, ny: usize, phase: f64) -> Vec<f64> {
        let (cx, cy) = (0.5 * nx as f64 + 2.0 * phase.sin(), 0.5 * ny as f64);
        let (ax, ay) = (
            0.3 * nx as f64 * (1.0 + 0.2 * phase.cos()),
            0.35 * ny as f64,
        );
        (0..nx * ny)
            .map(|k| {
                let (x, y) = ((k % nx) as f64 - cx, (k / nx) as f64 - cy);
                let q = 1.0 - (x / ax).powi(2) - (y / ay).powi(2);
                1e9 * q.max(0.0).sqrt()
            })
            .collect()
    }

    /// The extrapolated start displacement 2 u_n - u_e + sum_k c_k A e_k equals the FFT
    /// product A max(0, 2 p_n - p_e) (linearity of A; the clipped elements' columns are the
    /// tabulated coefficients), and stays within 1e-13 of the largest displacement over
    /// `MAX_DISPLACEMENT_AGE`-like chains of 8 extrapolations of extrapolations (the rounding
    /// of the recursion grows at most like k^1.5).
    #[test]
    fn extrapolated_start_displacement_is_the_product() {
        let (nx, ny) = (24, 20);
        let table = InfluenceTable::new(nx, ny, 0.5e-3, 0.4e-3, 1.15e11);
        let mut op = FftInfluence::new(&table);
        let mut ws = CgWorkspace::new();
        let product = |op: &mut FftInfluence, p: &[f64]| {
            let mut u = vec![0.0; p.len()];
            op.apply(p, &mut u);
            u
        };
        let mut p_before = patch(nx, ny, 0.0);
        let mut p_now = patch(nx, ny, 0.3);
        let mut u_before = product(&mut op, &p_before);
        let mut u_now = product(&mut op, &p_now);
        let mut age = 0;
        let mut clipped_any = false;
        for step in 1..=8 {
            let mut clipped = Vec::new();
            let p0: Vec<f64> = p_now
                .iter()
                .zip(&p_before)
                .enumerate()
                .map(|(k, (&pn, &pe))| {
                    let d = 2.0 * pn - pe;
                    if d < 0.0 {
                        clipped.push((k, -d));
                    }
                    d.max(0.0)
                })
                .collect();
            clipped_any |= !clipped.is_empty();
            ws.set_extrapolated_start_displacement(&op, &u_now, &u_before, &clipped, age);
            assert_eq!(ws.u_age, step);
            let exact = product(&mut op, &p0);
            let umax = exact.iter().copied().fold(0.0, f64::max);
            let err =
                ws.u.iter()
                    .zip(&exact)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
            assert!(err < 1e-13 * umax, "step {step}: error {err:e} of {umax:e}");
            // The next step extrapolates from this start (as a converged solve that moved
            // no element would leave it).
            (p_before, p_now) = (p_now, p0);
            (u_before, u_now) = (u_now, ws.u.clone());
            age = ws.u_age;
        }
        assert!(clipped_any, "the test should exercise clipped columns");
    }

    /// h of a wheel on a rail (curvature radii 0.46 m along x, 0.3 m across) on an nx × ny
    /// grid of 0.5 × 0.4 mm elements centred on the origin, plus, when `kink` is given as
    /// (x0 in m, slope), a slope jump s max(0, x0 - x): a flat's edge across the patch.
    fn wheel_h(nx: usize, ny: usize, kink: Option<(f64, f64)>) -> Vec<f64> {
        (0..nx * ny)
            .map(|k| {
                let x = ((k % nx) as f64 - 0.5 * (nx - 1) as f64) * 0.5e-3;
                let y = ((k / nx) as f64 - 0.5 * (ny - 1) as f64) * 0.4e-3;
                let edge = kink.map_or(0.0, |(x0, s)| s * (x0 - x).max(0.0));
                x * x / (2.0 * 0.46) + y * y / (2.0 * 0.3) + edge
            })
            .collect()
    }

    /// The RMS gap over the loaded elements and the worst penetration of an unloaded one,
    /// both relative to delta - min h, with the gap u + h - delta from the f64 product.
    fn true_residual(op: &mut FftInfluence, h: &[f64], p: &[f64], delta: f64) -> (f64, f64) {
        let mut u = vec![0.0; p.len()];
        op.apply(p, &mut u);
        let scale = delta - h.iter().copied().fold(f64::INFINITY, f64::min);
        let (mut sum, mut n, mut worst) = (0.0, 0usize, 0.0f64);
        for ((&ui, &hi), &pi) in u.iter().zip(h).zip(p) {
            let g = ui + hi - delta;
            if pi > 0.0 {
                sum += g * g;
                n += 1;
            } else {
                worst = worst.max(-g);
            }
        }
        ((sum / n as f64).sqrt() / scale, worst / scale)
    }

    /// The mixed-precision solve (f32 directions, f64 certification) meets the tolerance on
    /// the gap of the f64 product, for a Hertz-like patch and one with a flat's edge (a slope
    /// jump of 3 mrad inside it), from a cold start and warm from the solution of a smaller
    /// approach, for a prescribed approach and a prescribed force, at tolerances 1e-5 (the
    /// scenario's default) and 1e-10.
    #[test]
    fn mixed_precision_solve_meets_the_tolerance_on_the_f64_gap() {
        let (nx, ny) = (40, 36);
        let table = InfluenceTable::new(nx, ny, 0.5e-3, 0.4e-3, 1.15e11);
        let mut op = FftInfluence::new(&table);
        let area = 0.5e-3 * 0.4e-3;
        for kink in [None, Some((-1.0e-3, 3e-3))] {
            let h = wheel_h(nx, ny, kink);
            for tolerance in [1e-5, 1e-10] {
                let settings = IterativeSettings {
                    tolerance,
                    max_iterations: 500,
                };
                let mut ws = CgWorkspace::new();
                let mut p = vec![0.0; nx * ny];
                for (delta, load) in [
                    (30e-6, Load::Approach(30e-6)),
                    (40e-6, Load::Approach(40e-6)),
                    (0.0, Load::Force(60e3)),
                ] {
                    let out = solve_cg(&mut op, &h, load, area, settings, &mut p, &mut ws)
                        .unwrap_or_else(|e| panic!("{kink:?} {load:?} tol {tolerance:e}: {e}"));
                    let delta = if delta > 0.0 { delta } else { out.approach_m };
                    let (rms, worst) = true_residual(&mut op, &h, &p, delta);
                    assert!(
                        rms <= tolerance && worst <= tolerance,
                        "{kink:?} {load:?} tol {tolerance:e}: f64 residual {rms:e}, \
                         penetration {worst:e} after {} iterations",
                        out.iterations
                    );
                    assert!(p.iter().all(|&v| v >= 0.0) && p.iter().any(|&v| v > 0.0));
                }
            }
        }
    }
}
