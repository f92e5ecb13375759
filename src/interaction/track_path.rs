//! The FE track and its complex modes as the time loop sees them.
//!
//! [`modal_track`] keeps one member of each conjugate pair of the track's complex modes (with
//! weight 2; real modes with weight 1), halving the work per step. [`TrackPath`] precomputes,
//! for every element the wheel crosses, the 4 × 4 residual static flexibility of the dropped
//! modes on the element's DOFs,
//!
//! R_e = [K^-1 - sum_k p_k p_k^T / (-lambda_k)]_(e, e),
//!
//! (the mode sum is the static flexibility of the retained modes, which for the real-mode
//! reduction equals Phi Omega^-2 Phi^T), so that the flexibility at the wheel,
//! N(x)^T R_e N(x) + bubble(x), costs a few flops per step instead of a sparse solve.

use super::modal_loop::{ModalTrack, PointWeights, RailPath};
use crate::track::{ModalBasis, TrackModel};
use faer::c64;
use faer::linalg::solvers::Solve;
use std::collections::BTreeMap;

/// The modal track for the time loop: one mode per conjugate pair (Im lambda > 0, weight 2)
/// plus the real modes (weight 1), with psi_k = p_k (the basis is normalised to a_k = 1).
pub fn modal_track(basis: &ModalBasis) -> ModalTrack {
    let lambda_all = basis.eigenvalues();
    let p = basis.modes();
    let keep: Vec<usize> = (0..lambda_all.len())
        .filter(|&k| lambda_all[k].im >= 0.0)
        .collect();
    let lambda: Vec<c64> = keep.iter().map(|&k| lambda_all[k]).collect();
    let weight: Vec<f64> = keep
        .iter()
        .map(|&k| if lambda_all[k].im > 0.0 { 2.0 } else { 1.0 })
        .collect();
    let n_dof = p.nrows();
    let mut shapes = Vec::with_capacity(n_dof * keep.len());
    for i in 0..n_dof {
        shapes.extend(keep.iter().map(|&k| p[(i, k)]));
    }
    ModalTrack::new(lambda, weight, shapes)
}

/// The rail along the wheel's path: shape functions and precomputed local flexibility.
#[derive(Debug, Clone)]
pub struct TrackPath<'a> {
    track: &'a TrackModel,
    /// Residual flexibility block of each element on the path, by element index.
    residual: BTreeMap<usize, [[f64; 4]; 4]>,
}

impl<'a> TrackPath<'a> {
    /// Precompute the residual flexibility of every element overlapping [x_min, x_max].
    pub fn new(track: &'a TrackModel, basis: &ModalBasis, x_min_m: f64, x_max_m: f64) -> Self {
        let mesh = track.mesh();
        let (e_lo, _) = mesh.locate(x_min_m);
        let (e_hi, _) = mesh.locate(x_max_m);
        let lambda = basis.eigenvalues();
        let p = basis.modes();
        let n = track.n_dof();
        let points: Vec<_> = (e_lo..=e_hi)
            .map(|e| {
                let mid = 0.5 * (mesh.node_x_m[e] + mesh.node_x_m[e + 1]);
                (e, track.rail_point(mid))
            })
            .collect();
        // The DOFs on the path (those with a non-zero weight), each with its column below.
        let mut column_of: BTreeMap<usize, usize> = BTreeMap::new();
        for (_, pt) in &points {
            for (&d, &w) in pt.dofs.iter().zip(&pt.weights) {
                if w != 0.0 && !column_of.contains_key(&d) {
                    column_of.insert(d, column_of.len());
                }
            }
        }
        // K^-1 e_d for every path DOF d, by one multi-column solve (the simplicial factor's
        // substitutions treat each column alone, in the same order as a one-column solve).
        let mut inverse_columns = faer::Mat::<f64>::zeros(n, column_of.len());
        for (&d, &c) in &column_of {
            inverse_columns[(d, c)] = 1.0;
        }
        track.static_factor().solve_in_place(&mut inverse_columns);
        // Each path DOF's row of the mode shapes, contiguous, and -lambda_k once.
        let rows: BTreeMap<usize, Vec<c64>> = column_of
            .keys()
            .map(|&d| (d, (0..lambda.len()).map(|k| p[(d, k)]).collect()))
            .collect();
        let neg_lambda: Vec<c64> = lambda.iter().map(|&l| -l).collect();
        let mut residual = BTreeMap::new();
        // The retained modes' flexibility sum_k Re(p_k[di] p_k[dj] / -lambda_k) of each DOF
        // pair, formed once: adjacent elements share a node's DOFs, and the sum is the same
        // for (di, dj) and (dj, di) bit for bit (each product commutes in IEEE arithmetic).
        let mut retained: BTreeMap<(usize, usize), f64> = BTreeMap::new();
        for (e, pt) in points {
            let block: [[f64; 4]; 4] = std::array::from_fn(|i| {
                std::array::from_fn(|j| {
                    if pt.weights[i] == 0.0 || pt.weights[j] == 0.0 {
                        return 0.0;
                    }
                    let (di, dj) = (pt.dofs[i], pt.dofs[j]);
                    let sum = *retained.entry((di.min(dj), di.max(dj))).or_insert_with(|| {
                        let (ri, rj) = (&rows[&di], &rows[&dj]);
                        ri.iter()
                            .zip(rj)
                            .zip(&neg_lambda)
                            .map(|((&a, &b), &l)| (a * b / l).re)
                            .sum::<f64>()
                    });
                    inverse_columns[(dj, column_of[&di])] - sum
                })
            });
            residual.insert(e, block);
        }
        Self { track, residual }
    }
}

impl RailPath for TrackPath<'_> {
    fn point(&self, x_m: f64) -> PointWeights {
        let p = self.track.rail_point(x_m);
        PointWeights {
            dofs: p.dofs,
            weights: p.weights,
        }
    }

    fn local_flexibility_m_per_n(&self, x_m: f64) -> f64 {
        let (e, _) = self.track.mesh().locate(x_m);
        let w = self.track.rail_point(x_m).weights;
        let residual = self.residual.get(&e).map_or(0.0, |r| {
            (0..4)
                .map(|i| (0..4).map(|j| w[i] * r[i][j] * w[j]).sum::<f64>())
                .sum()
        });
        residual + self.track.bubble_flexibility_m_per_n(x_m)
    }
}
