//! Modes of one harmonic below a frequency limit: shift-invert Lanczos with full
//! reorthogonalisation, made complete by a Sturm-sequence count (docs/wheel.md, section 3).
//!
//! - Sturm count. The LDL^T factor of K - lambda_max M has as many negative pivots as there
//!   are eigenvalues of K phi = lambda M phi below lambda_max (Sylvester's law of inertia;
//!   Bathe, Finite Element Procedures, 2nd ed., section 8.2.5). That number of modes is
//!   required; fewer is an error, never a silent result.
//! - Lanczos on Op = (K - sigma M)^-1 M in the M inner product, sigma = -0.05 lambda_max < 0
//!   (K - sigma M is positive definite, also with the free bore's rigid-body modes). Each
//!   Lanczos vector is reorthogonalised twice against all previous ones and against the
//!   modes already found (Ericsson & Ruhe 1980, Math. Comp. 35; Parlett, The Symmetric
//!   Eigenvalue Problem, ch. 13). A Ritz pair (theta, Q s) of the tridiagonal T_j has the
//!   residual bound beta_j |s_j|; it is accepted when beta_j |s_j| <= 1e-10 theta, and its
//!   eigenvalue is lambda = sigma + 1 / theta.
//! - A run stops when every Ritz value below lambda_max has converged and the count is
//!   reached, or when the Krylov space is exhausted (beta ~ 0); a run that ends short (a
//!   multiple eigenvalue has only one Lanczos copy per run) is followed by a new run from a
//!   fresh start vector, M-orthogonal to the modes found, up to [`MAX_RUNS`] runs.
//! - Every mode's residual ||K phi - lambda M phi|| / max(||K phi||, |sigma| ||M phi||) is
//!   checked ([`MAX_RESIDUAL`]).
//!
//! Everything runs sequentially with a fixed start vector (a hash of the harmonic and the
//! run), so the result does not depend on threads.

use super::WheelError;
use super::assembly::{HarmonicMatrices, LdltFactor};
use faer::sparse::linalg::cholesky::SymbolicCholesky;
use faer::{Mat, Par};
use std::sync::Arc;

/// Largest accepted relative residual of a mode.
pub const MAX_RESIDUAL: f64 = 1e-6;
/// Lanczos runs (restarts with deflation) before the eigen-solver gives up.
pub const MAX_RUNS: usize = 6;
/// Relative Ritz residual bound at which a Ritz pair is accepted.
const RITZ_TOL: f64 = 1e-10;
/// The shift as a fraction of lambda_max (negative: K - sigma M is positive definite).
const SHIFT_FRACTION: f64 = -0.05;

/// The modes of one harmonic below the limit.
#[derive(Debug, Clone, PartialEq)]
pub struct HarmonicModes {
    /// Eigenvalues omega^2 in (rad/s)^2, ascending.
    pub eigenvalues: Vec<f64>,
    /// Mass-normalised vectors on the free DOFs (phi^T M phi = 1), one per eigenvalue.
    pub vectors: Vec<Vec<f64>>,
    /// The Sturm count below lambda_max (equals the number of modes).
    pub sturm_count: usize,
    /// The lowest eigenvalue of the harmonic (also when it lies above the limit), or
    /// `None` for a harmonic without DOFs.
    pub lowest_eigenvalue: Option<f64>,
    /// Lanczos steps taken (all runs).
    pub lanczos_steps: usize,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Deterministic pseudo-random start vector (SplitMix64 of the seed and the index).
fn start_vector(n: usize, seed: u64) -> Vec<f64> {
    (0..n as u64)
        .map(|i| {
            let mut z = seed
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add(i.wrapping_mul(0xBF58_476D_1CE4_E5B9));
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect()
}

/// Eigen-decomposition of the symmetric tridiagonal matrix (diag, sub): ascending values
/// and the eigenvector matrix (column k for value k), sequential.
fn tridiagonal_eigen(diag: &[f64], sub: &[f64]) -> Result<(Vec<f64>, Mat<f64>), WheelError> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{self, ComputeEigenvectors, tridiagonal_self_adjoint_evd};
    let n = diag.len();
    let mut buf = MemBuffer::try_new(evd::self_adjoint_evd_scratch::<f64>(
        n,
        ComputeEigenvectors::Yes,
        Par::Seq,
        Default::default(),
    ))
    .map_err(|e| WheelError::Eigen(format!("tridiagonal eigenproblem: out of memory: {e:?}")))?;
    let stack = MemStack::new(&mut buf);
    let d = faer::Col::<f64>::from_fn(n, |i| diag[i]);
    let s = faer::Col::<f64>::from_fn(n, |i| if i + 1 < n { sub[i] } else { 0.0 });
    let mut w = faer::Col::<f64>::zeros(n);
    let mut u = Mat::<f64>::zeros(n, n);
    tridiagonal_self_adjoint_evd(
        d.as_diagonal(),
        s.as_diagonal(),
        w.as_mut().as_diagonal_mut(),
        Some(u.as_mut()),
        Par::Seq,
        stack,
        Default::default(),
    )
    .map_err(|e| WheelError::Eigen(format!("tridiagonal eigenproblem: {e:?}")))?;
    Ok(((0..n).map(|i| w[i]).collect(), u))
}

/// What a Lanczos run is after.
#[derive(Clone, Copy)]
enum Want {
    /// Every eigenvalue below lambda_max; `count` of them exist (Sturm).
    Below { lambda_max: f64, count: usize },
    /// Only the lowest eigenvalue.
    Lowest,
}

struct Found {
    lambda: Vec<f64>,
    x: Vec<Vec<f64>>,
    mx: Vec<Vec<f64>>,
}

/// The converged Ritz pairs of one Lanczos check, ascending in lambda = sigma + 1/theta: the
/// residual bound of pair k is `residual` |s_(m-1, k)| (0, `None`, once the Krylov space is
/// exhausted),
/// converged when at most [`RITZ_TOL`] theta. `done` when every wanted pair has converged
/// and, for [`Want::Below`], the count below lambda_max is reached with those already found.
fn converged_ritz(
    theta: &[f64],
    s: &Mat<f64>,
    residual: Option<f64>,
    sigma: f64,
    want: Want,
    found: &Found,
) -> (bool, Vec<usize>) {
    let m = theta.len();
    // Ritz values in descending theta = ascending lambda.
    let mut done = true;
    let mut converged = Vec::new();
    let mut n_below = 0;
    for k in (0..m).rev() {
        let th = theta[k];
        if th <= 0.0 {
            continue;
        }
        let lam = sigma + 1.0 / th;
        let bound = residual.map_or(0.0, |b| b * s[(m - 1, k)].abs());
        let ok = bound <= RITZ_TOL * th;
        match want {
            Want::Below { lambda_max, .. } => {
                if lam < lambda_max {
                    n_below += 1;
                    if ok {
                        converged.push(k);
                    } else {
                        done = false;
                    }
                }
            }
            Want::Lowest => {
                if ok {
                    converged.push(k);
                } else {
                    done = false;
                }
                break;
            }
        }
    }
    if let Want::Below { count, .. } = want
        && found.lambda.len() + n_below < count
    {
        done = false;
    }
    (done, converged)
}

/// Add the Ritz vector x = Q s_k of eigenvalue `lambda`, mass-normalised, to `found`.
fn accept_ritz_vector(
    h: &HarmonicMatrices,
    q: &[Vec<f64>],
    s: &Mat<f64>,
    k: usize,
    lambda: f64,
    found: &mut Found,
) {
    let n = h.n_dof();
    let mut x = vec![0.0; n];
    for (j, qj) in q.iter().enumerate() {
        let c = s[(j, k)];
        x.iter_mut().zip(qj).for_each(|(a, b)| *a += c * b);
    }
    let mut mx = vec![0.0; n];
    h.mass_times(&x, &mut mx);
    let nm = dot(&x, &mx).sqrt();
    x.iter_mut().for_each(|a| *a /= nm);
    mx.iter_mut().for_each(|a| *a /= nm);
    found.lambda.push(lambda);
    found.x.push(x);
    found.mx.push(mx);
}

/// One Lanczos run deflated against `found`; appends its converged wanted pairs.
fn lanczos_run(
    h: &HarmonicMatrices,
    op: &LdltFactor,
    sigma: f64,
    want: Want,
    found: &mut Found,
    seed: u64,
) -> Result<usize, WheelError> {
    let n = h.n_dof();
    let max_steps = n.min(match want {
        Want::Below { count, .. } => 2 * count + 40,
        Want::Lowest => 60,
    });
    let mut q: Vec<Vec<f64>> = Vec::new();
    let mut mq: Vec<Vec<f64>> = Vec::new();
    let mut alpha: Vec<f64> = Vec::new();
    let mut beta: Vec<f64> = Vec::new();
    let mut tmp = vec![0.0; n];
    let orthogonalise = |w: &mut Vec<f64>, q: &[Vec<f64>], mq: &[Vec<f64>], found: &Found| {
        for _ in 0..2 {
            for (x, mx) in found.x.iter().zip(&found.mx) {
                let c = dot(mx, w);
                w.iter_mut().zip(x).for_each(|(a, b)| *a -= c * b);
            }
            for (qi, mqi) in q.iter().zip(mq) {
                let c = dot(mqi, w);
                w.iter_mut().zip(qi).for_each(|(a, b)| *a -= c * b);
            }
        }
    };
    let mut v = start_vector(n, seed);
    orthogonalise(&mut v, &q, &mq, found);
    h.mass_times(&v, &mut tmp);
    let nrm = dot(&v, &tmp).sqrt();
    if nrm.is_nan() || nrm <= 0.0 {
        return Ok(0);
    }
    v.iter_mut().for_each(|a| *a /= nrm);
    let mut mv: Vec<f64> = tmp.iter().map(|a| a / nrm).collect();
    let mut steps = 0;
    loop {
        // w = Op v = (K - sigma M)^-1 M v
        let mut w = mv.clone();
        op.solve_in_place(&mut w);
        let a = dot(&mv, &w);
        q.push(v);
        mq.push(mv);
        alpha.push(a);
        steps += 1;
        orthogonalise(&mut w, &q, &mq, found);
        h.mass_times(&w, &mut tmp);
        let b = dot(&w, &tmp).max(0.0).sqrt();
        let exhausted = b.is_nan() || b <= 1e-14 * a.abs().max(1e-300);
        let check = exhausted || steps >= max_steps || steps % 5 == 0;
        if check {
            let (theta, s) = tridiagonal_eigen(&alpha, &beta)?;
            let residual = (!exhausted).then_some(b);
            let (done, converged) = converged_ritz(&theta, &s, residual, sigma, want, found);
            if done || exhausted || steps >= max_steps {
                for &k in &converged {
                    accept_ritz_vector(h, &q, &s, k, sigma + 1.0 / theta[k], found);
                }
                return Ok(steps);
            }
        }
        if exhausted {
            return Ok(steps);
        }
        beta.push(b);
        v = w.iter().map(|a| a / b).collect();
        mv = tmp.iter().map(|a| a / b).collect();
    }
}

/// The modes of harmonic `h` with eigenvalue below `lambda_max` = omega_max^2, complete
/// (see the module documentation), and its lowest eigenvalue. `symbolic` is the LDL^T
/// analysis of the harmonic's pattern ([`super::assembly::ldlt_symbolic`]).
pub fn harmonic_modes(
    h: &HarmonicMatrices,
    symbolic: &Arc<SymbolicCholesky<usize>>,
    lambda_max: f64,
) -> Result<HarmonicModes, WheelError> {
    let n = h.n_dof();
    if n == 0 {
        return Ok(HarmonicModes {
            eigenvalues: vec![],
            vectors: vec![],
            sturm_count: 0,
            lowest_eigenvalue: None,
            lanczos_steps: 0,
        });
    }
    let sturm = LdltFactor::with_symbolic(symbolic.clone(), &h.shifted(lambda_max))
        .map_err(|e| WheelError::Eigen(format!("harmonic {}: Sturm count: {e}", h.n)))?
        .negative_pivots();
    let sigma = SHIFT_FRACTION * lambda_max;
    let op = LdltFactor::with_symbolic(symbolic.clone(), &h.shifted(sigma))?;
    if op.negative_pivots() != 0 {
        return Err(WheelError::Eigen(format!(
            "harmonic {}: K - sigma M is not positive definite for sigma = {sigma:.3e} < 0 \
             (a negative mass or stiffness)",
            h.n
        )));
    }
    let mut found = Found {
        lambda: vec![],
        x: vec![],
        mx: vec![],
    };
    let mut steps = 0;
    let want = if sturm > 0 {
        Want::Below {
            lambda_max,
            count: sturm,
        }
    } else {
        Want::Lowest
    };
    for run in 0..MAX_RUNS {
        let seed = (h.n as u64) << 32 | run as u64;
        steps += lanczos_run(h, &op, sigma, want, &mut found, seed)?;
        let enough = match want {
            Want::Below { count, .. } => {
                found.lambda.iter().filter(|&&l| l < lambda_max).count() >= count
            }
            Want::Lowest => !found.lambda.is_empty(),
        };
        if enough {
            break;
        }
    }
    // Ascending order.
    let mut order: Vec<usize> = (0..found.lambda.len()).collect();
    order.sort_by(|&a, &b| found.lambda[a].total_cmp(&found.lambda[b]));
    let lowest = order.first().map(|&k| found.lambda[k]);
    let mut eigenvalues = Vec::new();
    let mut vectors = Vec::new();
    let mut kx = vec![0.0; n];
    for &k in &order {
        let lam = found.lambda[k];
        if lam >= lambda_max {
            continue;
        }
        let x = &found.x[k];
        h.stiffness_times(x, &mut kx);
        let knorm = dot(&kx, &kx).sqrt();
        let res: f64 = kx
            .iter()
            .zip(&found.mx[k])
            .map(|(a, b)| (a - lam * b).powi(2))
            .sum::<f64>()
            .sqrt();
        // Measured against ||K phi||, or against |sigma| ||M phi|| (the shift's scale) where
        // that is larger: modes far below the shift and the free bore's rigid-body modes
        // (K phi = 0 up to round-off) are resolved to the operator's accuracy.
        let scale = knorm.max(sigma.abs() * dot(&found.mx[k], &found.mx[k]).sqrt());
        if res.is_nan() || res > MAX_RESIDUAL * scale {
            return Err(WheelError::Eigen(format!(
                "harmonic {}: mode at {:.3} Hz has relative residual {:.2e} > {MAX_RESIDUAL:e}",
                h.n,
                lam.max(0.0).sqrt() / (2.0 * std::f64::consts::PI),
                res / scale
            )));
        }
        // Sign: the largest component positive (first on ties).
        let mut imax = 0;
        for (i, v) in x.iter().enumerate() {
            if v.abs() > x[imax].abs() {
                imax = i;
            }
        }
        let sgn = if x[imax] < 0.0 { -1.0 } else { 1.0 };
        eigenvalues.push(lam);
        vectors.push(x.iter().map(|v| sgn * v).collect());
    }
    if eigenvalues.len() != sturm {
        return Err(WheelError::Eigen(format!(
            "harmonic {}: found {} modes below the limit, the Sturm count is {sturm} (after \
             {MAX_RUNS} Lanczos runs, {steps} steps)",
            h.n,
            eigenvalues.len()
        )));
    }
    Ok(HarmonicModes {
        eigenvalues,
        vectors,
        sturm_count: sturm,
        lowest_eigenvalue: lowest,
        lanczos_steps: steps,
    })
}
