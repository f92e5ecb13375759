//! The warm start: the previous solve's boxes, pressure and displacement, and the box a warm
//! solve works on (the previous loaded set plus a margin, inside the region).

use super::MARGIN;
use super::lattice::{
    LatticeBox, contains, fit_inside, loaded_box, map_pressure, round_box, widened,
};
use crate::contact::cg_fft::{CgWorkspace, FftInfluence};

/// Time steps in a row whose start displacement may be extrapolated from the last two
/// ([`WarmState::start_pressure`]) before one is an FFT product again: each extrapolation
/// u0 = 2 u_n - u_(n-1) carries the rounding of both, which grows at most like k^1.5 over k
/// steps (a double root of the recursion), so 8 keep u within ~30 roundings of A p, far below
/// the 1e-12 the solver's tests ask of it.
const MAX_DISPLACEMENT_AGE: usize = 8;
/// More clipped elements (2 p_n - p_(n-1) < 0) than this: the start displacement is an FFT
/// product instead of column updates.
const MAX_CLIPPED_COLUMNS: usize = 32;

/// The previous solve's PCA and pressure (the warm start).
#[derive(Debug, Clone)]
pub(super) struct WarmState {
    /// The box solved on (inside the region).
    pub(super) pca: LatticeBox,
    /// The interpenetration region (the box of step 2 in the module documentation).
    pub(super) region: LatticeBox,
    /// Pressure on the PCA in Pa.
    pub(super) pressure: Vec<f64>,
    /// The solved approach in m.
    pub(super) approach_m: f64,
    /// h on the PCA.
    pub(super) h: Vec<f64>,
    /// u = A p on the PCA (CG solver only).
    pub(super) displacement: Option<Vec<f64>>,
    /// Extrapolations between `displacement` and its last FFT product
    /// ([`CgWorkspace::displacement_age`]).
    pub(super) displacement_age: usize,
    /// The final solution for the previous h (the previous time step), for extrapolation.
    pub(super) earlier: Option<EarlierSolution>,
}

/// A solution for an earlier profile difference h.
#[derive(Debug, Clone)]
pub(super) struct EarlierSolution {
    /// The box it was solved on.
    pub(super) pca: LatticeBox,
    /// Its pressure in Pa.
    pub(super) pressure: Vec<f64>,
    /// Its displacement u = A p on the box (CG solver only), and that one's age
    /// ([`CgWorkspace::displacement_age`]).
    pub(super) displacement: Option<(Vec<f64>, usize)>,
}

/// Vectors of discarded warm states and the extrapolation's work lists, reused so that a
/// time step's solves allocate nothing once the sizes have been seen.
#[derive(Debug, Default)]
pub(super) struct Buffers {
    /// Spare f64 vectors (any length).
    spare: Vec<Vec<f64>>,
    /// Clipped elements of an extrapolated start (index, raise in Pa).
    clipped: Vec<(usize, f64)>,
    /// The earlier pressure mapped onto a new box.
    mapped: Vec<f64>,
}

/// Spare vectors kept at most: a warm state holds three, its earlier solution two.
const MAX_SPARE: usize = 8;

impl Buffers {
    /// A vector of `n` zeros.
    pub(super) fn zeros(&mut self, n: usize) -> Vec<f64> {
        let mut v = self.spare.pop().unwrap_or_default();
        v.clear();
        v.resize(n, 0.0);
        v
    }

    /// A copy of `src`.
    pub(super) fn copy_of(&mut self, src: &[f64]) -> Vec<f64> {
        let mut v = self.spare.pop().unwrap_or_default();
        v.clear();
        v.extend_from_slice(src);
        v
    }

    /// Keep the vectors of a discarded warm state.
    pub(super) fn recycle(&mut self, w: WarmState) {
        self.keep(w.pressure);
        self.keep(w.h);
        if let Some(u) = w.displacement {
            self.keep(u);
        }
        if let Some(e) = w.earlier {
            self.keep_earlier(e);
        }
    }

    fn keep_earlier(&mut self, e: EarlierSolution) {
        self.keep(e.pressure);
        if let Some((u, _)) = e.displacement {
            self.keep(u);
        }
    }

    fn keep(&mut self, v: Vec<f64>) {
        if self.spare.len() < MAX_SPARE {
            self.spare.push(v);
        }
    }
}

/// The box a warm solve works on inside `region` (see the module documentation): the
/// previous solve's loaded set's bounding box plus [`MARGIN`], rounded to smooth sizes inside
/// the region; the region itself when that is nearly as large (or nothing was loaded).
pub(super) fn solve_box(region: &LatticeBox, w: &WarmState) -> LatticeBox {
    let Some(loaded) = loaded_box(&w.pca, &w.pressure) else {
        return *region;
    };
    let b = fit_inside(round_box(widened(&loaded, MARGIN)), region);
    if !contains(&b, &loaded) || b.elements() as f64 >= 0.8 * region.elements() as f64 {
        *region
    } else {
        b
    }
}

impl WarmState {
    /// The starting pressure on box `pca` (whose h is `h`) from this earlier state, mapped
    /// onto the box. Same box and same h (a second solve within a time step): the stored
    /// A p is handed to the CG workspace. A new h (the next time step, `first_solve`): the
    /// linear extrapolation max(0, 2 p_n - p_(n-1)) of the last two steps' solutions (second
    /// order in the time step instead of first), and this state becomes the step's
    /// `earlier` solution; on the same h the earlier one is kept. When both were solved on
    /// this box (the CG solver, `op` its operator), the start's displacement is extrapolated
    /// likewise, exactly ([`CgWorkspace::set_extrapolated_start_displacement`]), unless it is
    /// due for an FFT product ([`MAX_DISPLACEMENT_AGE`]) or too many elements were clipped.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn start_pressure(
        &mut self,
        pca: &LatticeBox,
        h: &[f64],
        first_solve: bool,
        pressure: &mut [f64],
        earlier: &mut Option<EarlierSolution>,
        workspace: &mut CgWorkspace,
        op: Option<&FftInfluence>,
        buffers: &mut Buffers,
    ) {
        map_pressure(&self.pca, &self.pressure, pca, pressure);
        let same_grid = self.pca == *pca && self.h == h;
        if let Some(u) = &self.displacement
            && same_grid
        {
            workspace.set_start_displacement(u, self.displacement_age);
        }
        if !first_solve {
            return;
        }
        // This state's earlier solution is not needed after the step's first solve (later
        // solves of the step pass `first_solve = false`): it is handed on or reused.
        if same_grid {
            if let Some(e) = earlier.take() {
                buffers.keep_earlier(e);
            }
            *earlier = self.earlier.take();
            return;
        }
        if let Some(e) = &self.earlier {
            if e.pca == *pca && self.pca == *pca {
                let clipped = &mut buffers.clipped;
                clipped.clear();
                for (k, (p, &pe)) in pressure.iter_mut().zip(&e.pressure).enumerate() {
                    let d = 2.0 * *p - pe;
                    if d < 0.0 {
                        clipped.push((k, -d));
                    }
                    *p = d.max(0.0);
                }
                if let (Some(op), Some(u_now), Some((u_before, age_before))) =
                    (op, &self.displacement, &e.displacement)
                {
                    let age = self.displacement_age.max(*age_before);
                    if age < MAX_DISPLACEMENT_AGE && clipped.len() <= MAX_CLIPPED_COLUMNS {
                        workspace
                            .set_extrapolated_start_displacement(op, u_now, u_before, clipped, age);
                    }
                }
            } else {
                let pe = &mut buffers.mapped;
                pe.clear();
                pe.resize(pca.elements(), 0.0);
                map_pressure(&e.pca, &e.pressure, pca, pe);
                for (p, &pe) in pressure.iter_mut().zip(pe.iter()) {
                    *p = (2.0 * *p - pe).max(0.0);
                }
            }
        }
        // The new earlier solution (this state) in the vectors of the one it replaces.
        let mut e = match (earlier.take(), self.earlier.take()) {
            (Some(a), Some(b)) => {
                buffers.keep_earlier(b);
                a
            }
            (Some(e), None) | (None, Some(e)) => e,
            (None, None) => EarlierSolution {
                pca: self.pca,
                pressure: Vec::new(),
                displacement: None,
            },
        };
        e.pca = self.pca;
        e.pressure.clone_from(&self.pressure);
        e.displacement = match (self.displacement.as_ref(), e.displacement.take()) {
            (Some(u), Some((mut v, _))) => {
                v.clone_from(u);
                Some((v, self.displacement_age))
            }
            (Some(u), None) => Some((buffers.copy_of(u), self.displacement_age)),
            (None, Some((v, _))) => {
                buffers.keep(v);
                None
            }
            (None, None) => None,
        };
        *earlier = Some(e);
    }
}
