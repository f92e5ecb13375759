//! The paper's solver (Fig. 3): active set by matrix inversion with tension removal.
//!
//! Starting from the interpenetration set {h_i < delta} (all elements for a prescribed
//! force), each pass solves A_CC p_C = delta - h_C on the current set C by a dense Cholesky
//! factorisation (A is symmetric positive definite), removes every element in tension
//! (p < 0), and once no tension is left re-admits every element outside C whose deformed gap
//! is negative (it penetrates). It stops when a pass neither removes nor adds an element.
//! For a prescribed force F the bordered system [A_CC, -1; 1', 0] [p; delta] = [-h_C; F/dA]
//! is solved through the Schur complement: with x1 = A^-1 1, x2 = A^-1 h_C,
//! delta = (F/dA + 1'x2) / (1'x1) and p = delta x1 - x2. For an approach in series with a
//! compliance c ([`Load::Compliant`]) the matrix is A_CC + c dA 1 1' with right-hand side
//! delta0 - h_C, and delta = delta0 - c dA 1'p.
//!
//! Cost O(N_C^3) per pass: kept as the reference for small grids.

use super::cg_fft::GridOutcome;
use super::influence::InfluenceTable;
use super::{ContactError, Load};
use faer::prelude::Solve;
use faer::{Mat, Side};

/// Solve the discrete contact problem on the grid of `table` for the profile difference
/// `h` (m, row-major nx × ny) and the load, by active-set matrix inversion; at most
/// `max_passes` factorisations. The solution is written to `pressure` (Pa).
pub fn solve_active_set(
    table: &InfluenceTable,
    h: &[f64],
    load: Load,
    element_area_m2: f64,
    max_passes: usize,
    pressure: &mut [f64],
) -> Result<GridOutcome, ContactError> {
    let (nx, ny) = table.size();
    let n = nx * ny;
    let coef = |i: usize, j: usize| {
        table.coefficient(
            (i % nx) as isize - (j % nx) as isize,
            (i / nx) as isize - (j / nx) as isize,
        )
    };
    let h_min = h.iter().copied().fold(f64::INFINITY, f64::min);
    // Prescribed or compliant approach: delta = delta0 - kappa sum p.
    let line = load.approach_line(element_area_m2);
    let (delta0, kappa) = line.unwrap_or((h_min, 0.0));
    let mut in_set: Vec<bool> = match line {
        Some(_) => h.iter().map(|&hi| hi < delta0).collect(),
        None => vec![true; n],
    };
    for pass in 1..=max_passes {
        let delta;
        let set: Vec<usize> = (0..n).filter(|&i| in_set[i]).collect();
        if set.is_empty() {
            return Err(ContactError::Numerical(
                "active set became empty: no element in contact".to_string(),
            ));
        }
        let m = set.len();
        // A_CC (+ kappa 1 1' for a compliant approach: sum_C A p + kappa sum p = delta0 - h).
        let a = Mat::<f64>::from_fn(m, m, |r, c| coef(set[r], set[c]) + kappa);
        let llt = a.llt(Side::Lower).map_err(|e| {
            ContactError::Numerical(format!(
                "Cholesky factorisation of the {m}×{m} influence matrix failed: {e:?}"
            ))
        })?;
        let p_set: Vec<f64> = match load {
            Load::Approach(_) | Load::Compliant { .. } => {
                let rhs = Mat::<f64>::from_fn(m, 1, |r, _| delta0 - h[set[r]]);
                let x = llt.solve(&rhs);
                let p: Vec<f64> = (0..m).map(|r| x[(r, 0)]).collect();
                delta = delta0 - kappa * p.iter().sum::<f64>();
                p
            }
            Load::Force(f) => {
                let rhs = Mat::<f64>::from_fn(m, 2, |r, c| if c == 0 { 1.0 } else { h[set[r]] });
                let x = llt.solve(&rhs);
                let s1: f64 = (0..m).map(|r| x[(r, 0)]).sum();
                let s2: f64 = (0..m).map(|r| x[(r, 1)]).sum();
                delta = (f / element_area_m2 + s2) / s1;
                (0..m).map(|r| delta * x[(r, 0)] - x[(r, 1)]).collect()
            }
        };
        if p_set.iter().any(|p| !p.is_finite()) {
            return Err(ContactError::Numerical(
                "non-finite pressure from the active-set solve".to_string(),
            ));
        }
        pressure.fill(0.0);
        let mut tension = false;
        for (&i, &p) in set.iter().zip(&p_set) {
            if p < 0.0 {
                in_set[i] = false;
                tension = true;
            } else {
                pressure[i] = p;
            }
        }
        if tension {
            continue;
        }
        // Re-admission: unloaded elements whose deformed gap is negative beyond rounding.
        let eps = 1e-12 * (delta - h_min).abs().max(f64::MIN_POSITIVE);
        let mut added = false;
        for i in 0..n {
            if in_set[i] {
                continue;
            }
            let u: f64 = set.iter().zip(&p_set).map(|(&j, &p)| coef(i, j) * p).sum();
            if u + h[i] - delta < -eps {
                in_set[i] = true;
                added = true;
            }
        }
        if !added {
            return Ok(GridOutcome {
                approach_m: delta,
                iterations: pass,
            });
        }
    }
    Err(ContactError::ActiveSetNotSettled { passes: max_passes })
}
