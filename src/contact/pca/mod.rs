//! The adaptive potential contact area (PCA) and the non-Hertz solver driver (paper Fig. 3).
//!
//! Elements lie on a fixed lattice of the contact plane, centres at (i dx, j dy) for integer
//! i, j, so that a PCA is a rectangle of lattice indices and the pressure of one solve can
//! warm-start the next even when the patch moves (the rotating flat).
//!
//! Finding the PCA for an approach delta (for a prescribed force, for the current estimate
//! of delta; for a compliant approach, the caller's estimate):
//! 1. Start box: the previous solve's region (warm), or a cold scan of h on a coarse lattice
//!    (stride about 1 mm) over the search window (default |x| <= 40 mm, |y| <= 15 mm): the
//!    box of all coarse points with h < delta, widened by one stride, or, when none, the fine
//!    lattice minimum of h around the coarse minimum. If even that minimum has h >= delta
//!    the force is zero. A warm box with no interpenetration also triggers the cold scan.
//! 2. The region: grow each side on which a boundary element still interpenetrates
//!    (h < delta), by max(2, extent/4) elements, until none does; then shrink to the bounding
//!    box of the interpenetration region plus a margin of 2 elements. Sizes are rounded up to
//!    numbers with prime factors 2, 3, 5 (so the doubled FFT grid is exact and few distinct
//!    FFT plans are cached). The contact area lies inside the interpenetration region
//!    (positive pressure makes u > 0, so p > 0 needs h = delta - u < delta).
//! 3. The solve box: cold, the region; warm (CG solver), the bounding box of the previous
//!    solution's loaded elements plus the margin, rounded and kept inside the region (the
//!    region itself if that is >= 0.8 of it). On the default run it holds 0.68 of the
//!    region's elements: the region is about 3.3 times the contact area (the
//!    interpenetration ellipse has twice the contact's area, and its bounding box 4/pi of
//!    that), the loaded box plus margin about 2.2 times.
//! 4. Solve on the box. The solution is that of the region when the pressure vanishes on the
//!    box's boundary (paper Fig. 3) and no element of the region outside the box has a gap
//!    h + A p - delta below -tolerance x (delta - min h) (A p summed directly at the elements
//!    of the region outside the box with h - delta below that limit, the only ones that can
//!    qualify since A p > 0); otherwise the box grows (by max(2, extent/4) on every side, or to hold the
//!    offending elements plus the margin) and the solve is repeated, warm. The same holds for
//!    the region itself: if the pressure is nonzero on its boundary, or a boundary element
//!    interpenetrates at the solved approach, the region is enlarged and the solve repeated.
//!    For a prescribed force the solved approach is compared with the estimate the region was
//!    built for; if larger, it is rebuilt for it.
//!
//! 5. Kink refinement (`kink`): when the solution's interpenetration region holds a kink of
//!    h across x (a flat's edge), the solve is repeated on a second solver whose lattice is
//!    refined m times along x, and its solution returned; uniform elements err by O(dx) at a
//!    kink, by an amount set by the kink ratio r = s dx / d alone (slope jump s,
//!    interpenetration d at the kink), so m = ceil(r / 0.2), at most the set factor
//!    (docs/numerics.md, section 5.3). While the factor stays the same, the next steps are
//!    solved on the refined lattice directly.
//!
//! Limitation: islands of interpenetration outside the search window, or (on a warm step)
//! separated from the previous box by a region with h >= delta in every direction, are not
//! seen. For the convex profile differences of smooth wheels and fresh flats (the maximum of
//! convex functions) the interpenetration region is convex and this cannot happen.

mod kink;
mod lattice;
mod operators;
mod scan;
mod warm;

use super::active_set::solve_active_set;
use super::cg_fft::{CgWorkspace, GridOutcome, IterativeSettings, solve_cg, solve_masked};
use super::influence::NonNegativePatch;
use super::{
    ContactError, ContactSolution, Load, Material, PressureField, ProfileDifference,
    contact_modulus_pa,
};
pub use kink::DEFAULT_KINK_RATIO_LIMIT;
use lattice::{
    LatticeBox, boundary_any, contains, contains_point, fit_inside, grow_all, loaded_box,
    map_pressure, reaches_boundary, round_box,
};
use operators::OperatorCache;
use warm::{Buffers, WarmState, solve_box};

/// Where the cold scan looks for the minimum of h: |x| <= half_length, |y| <= half_width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchWindow {
    /// Half length along x in m.
    pub half_length_m: f64,
    /// Half width along y in m.
    pub half_width_m: f64,
}

/// The algorithm that solves the discrete problem on a box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverKind {
    /// Constrained conjugate gradients with FFT products ([`super::cg_fft`]): the production
    /// solver, O(N log N) per iteration.
    Cg,
    /// The paper's active-set matrix inversion ([`super::active_set`]): O(N^3), a reference
    /// for small grids.
    ActiveSet,
}

/// Elements (the sum of nx ny over the cached PCA sizes) the FFT operator cache may hold. An
/// operator keeps about 100 bytes per element (padded and periodic spectra, coefficients), so
/// the cache stays below ~200 MB; a time loop visits a few hundred sizes of a few thousand
/// elements, which fit (a limit on the number of sizes instead, 48, made the 0.25 mm default
/// run rebuild operators at nearly every step).
const OPERATOR_CACHE_ELEMENTS: usize = 1 << 21;
/// Margin of elements kept around the interpenetration region.
const MARGIN: i64 = 2;
/// Enlargement rounds before giving up.
const MAX_ROUNDS: usize = 60;
/// Default largest refinement along x of a solve whose interpenetration region holds a kink
/// of h ([`NonHertzSolver::set_kink_refinement`]): 4 brings the fresh flat's edge within
/// 0.8 % on 0.5 mm elements and 0.25 % on 0.25 mm from 20 um of approach (docs/numerics.md,
/// section 5.3).
pub const DEFAULT_KINK_REFINEMENT: usize = 4;

/// Non-Hertzian contact solver (paper section 4): influence coefficients on an adaptive PCA,
/// active-set or CG-FFT solver, warm-started from its previous solution.
pub struct NonHertzSolver {
    dx_m: f64,
    dy_m: f64,
    contact_modulus_pa: f64,
    kind: SolverKind,
    settings: IterativeSettings,
    window: SearchWindow,
    max_elements: usize,
    keep_pressure: bool,
    warm: Option<WarmState>,
    operators: OperatorCache,
    /// h on the box solved on.
    h: Vec<f64>,
    /// h on the interpenetration region.
    h_region: Vec<f64>,
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// The pressure on its loaded box, for the gap check's direct sums.
    loaded_block: Vec<f64>,
    workspace: CgWorkspace,
    /// Vectors of discarded warm states, reused.
    buffers: Buffers,
    /// Largest refinement factor along x at a kink (1: none).
    kink_refinement: usize,
    /// Largest kink ratio r = s dx / d left unrefined ([`kink::DEFAULT_KINK_RATIO_LIMIT`]).
    kink_ratio_limit: f64,
    /// The solvers on the dx / m × dy lattices (m, solver), each built at its first kink.
    refined: Vec<(usize, Box<NonHertzSolver>)>,
    /// The factor m of the refined solver the last solution came from, if any.
    last_refined: Option<usize>,
    /// Solves repeated on the refined lattice since construction.
    refined_solves: usize,
}

impl NonHertzSolver {
    /// A solver with elements dx × dy (m) for a wheel and a rail material.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        dx_m: f64,
        dy_m: f64,
        wheel: &Material,
        rail: &Material,
        kind: SolverKind,
        settings: IterativeSettings,
        window: SearchWindow,
    ) -> Result<Self, ContactError> {
        for (name, v) in [
            ("element_length_m", dx_m),
            ("element_width_m", dy_m),
            ("search half_length_m", window.half_length_m),
            ("search half_width_m", window.half_width_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ContactError::invalid(name, v, "a finite value > 0"));
            }
        }
        if !(settings.tolerance > 0.0 && settings.max_iterations > 0) {
            return Err(ContactError::invalid(
                "tolerance / max_iterations",
                format!("{} / {}", settings.tolerance, settings.max_iterations),
                "a positive tolerance and at least one iteration",
            ));
        }
        Ok(Self::on_lattice(
            dx_m,
            dy_m,
            contact_modulus_pa(wheel, rail),
            kind,
            settings,
            window,
            DEFAULT_KINK_REFINEMENT,
        ))
    }

    /// A solver with elements dx × dy of contact modulus E* (Pa), checked by the caller.
    fn on_lattice(
        dx_m: f64,
        dy_m: f64,
        contact_modulus_pa: f64,
        kind: SolverKind,
        settings: IterativeSettings,
        window: SearchWindow,
        kink_refinement: usize,
    ) -> Self {
        Self {
            dx_m,
            dy_m,
            contact_modulus_pa,
            kind,
            settings,
            window,
            max_elements: 1 << 20,
            keep_pressure: false,
            warm: None,
            operators: OperatorCache::new(dx_m, dy_m, contact_modulus_pa),
            h: Vec::new(),
            h_region: Vec::new(),
            xs: Vec::new(),
            ys: Vec::new(),
            loaded_block: Vec::new(),
            workspace: CgWorkspace::new(),
            buffers: Buffers::default(),
            kink_refinement,
            kink_ratio_limit: kink::DEFAULT_KINK_RATIO_LIMIT,
            refined: Vec::new(),
            last_refined: None,
            refined_solves: 0,
        }
    }

    /// Largest refinement factor (>= 1; 1 switches it off) along x for a solve whose
    /// interpenetration region holds a kink of h across x (a slope jump above 0.01 per
    /// element standing out from the curvature around it, such as a fresh flat's edge): the
    /// solve is repeated on a lattice of dx / m × dy elements and its solution returned, with
    /// m = ceil(r / 0.2) for the kink ratio r = s dx / d (slope jump s, interpenetration d at
    /// the kink), at most `factor`. Uniform-pressure elements err by O(dx) at a kink and by
    /// O(dx^2) elsewhere, and the kink's error is a function of r alone, about 0.4 % at most
    /// for r <= 0.2 ([`NonHertzSolver::set_kink_ratio_limit`]; docs/numerics.md, section
    /// 5.3). Default [`DEFAULT_KINK_REFINEMENT`].
    pub fn set_kink_refinement(&mut self, factor: usize) -> Result<(), ContactError> {
        if factor == 0 {
            return Err(ContactError::invalid(
                "kink_refinement",
                factor,
                "an integer >= 1 (1: no refinement)",
            ));
        }
        self.kink_refinement = factor;
        self.refined.clear();
        self.last_refined = None;
        Ok(())
    }

    /// Largest kink ratio r = s dx / d (slope jump s, interpenetration d at the kink) left
    /// unrefined (finite, > 0): a kink of ratio r is refined m = ceil(r / limit) times, at most
    /// the factor of [`NonHertzSolver::set_kink_refinement`]. The force error at a kink is a
    /// function of r alone, over the kink's positions in its element at most 0.20 % at
    /// r = 0.135, about 0.4 % at 0.2 (the default [`DEFAULT_KINK_RATIO_LIMIT`]), 0.69 % at 0.27
    /// (docs/numerics.md, section 5.3); a smaller limit refines more kinks, further.
    pub fn set_kink_ratio_limit(&mut self, limit: f64) -> Result<(), ContactError> {
        if !(limit.is_finite() && limit > 0.0) {
            return Err(ContactError::invalid(
                "kink_ratio_limit",
                limit,
                "a finite ratio > 0",
            ));
        }
        self.kink_ratio_limit = limit;
        self.last_refined = None;
        Ok(())
    }

    /// Return the pressure field with each solution (off by default).
    pub fn set_keep_pressure(&mut self, keep: bool) {
        self.keep_pressure = keep;
        for (_, r) in &mut self.refined {
            r.keep_pressure = keep;
        }
    }

    /// Limit on the number of PCA elements (default 2^20); a larger PCA is an error.
    /// A lattice refined m times at a kink may hold up to m times as many.
    pub fn set_max_elements(&mut self, max_elements: usize) {
        self.max_elements = max_elements;
        for (m, r) in &mut self.refined {
            r.max_elements = max_elements.saturating_mul(*m);
        }
    }

    /// Forget the previous solution: the next solve starts cold.
    pub fn reset_warm_start(&mut self) {
        self.warm = None;
        for (_, r) in &mut self.refined {
            r.warm = None;
        }
        self.last_refined = None;
    }

    /// Solves repeated on the refined lattice of a kink
    /// ([`NonHertzSolver::set_kink_refinement`]) since the solver was made.
    pub fn refined_solves(&self) -> usize {
        self.refined_solves
    }

    /// Element size (dx, dy) in m.
    pub fn element_size_m(&self) -> (f64, f64) {
        (self.dx_m, self.dy_m)
    }

    /// Approach-prescribed solve: delta is the absolute approach (u_w - u_r) in the same frame
    /// as h (not relative to min h). delta <= min h gives a zero force without error.
    pub fn solve_approach(
        &mut self,
        h: &dyn ProfileDifference,
        approach_m: f64,
    ) -> Result<ContactSolution, ContactError> {
        if !approach_m.is_finite() {
            return Err(ContactError::invalid(
                "approach_m",
                approach_m,
                "a finite value",
            ));
        }
        self.solve(h, Load::Approach(approach_m), approach_m)
    }

    /// Compliant-approach solve ([`Load::Compliant`]): the contact in series with a spring of
    /// compliance `compliance_m_per_n` (>= 0), the approach free_approach - c F. The expected
    /// approach `estimate_m` only sizes the first PCA (it is clamped to the free approach;
    /// the PCA is enlarged if the solved approach needs it). Returns zero force when the free
    /// approach does not reach the rail.
    pub fn solve_compliant(
        &mut self,
        h: &dyn ProfileDifference,
        free_approach_m: f64,
        compliance_m_per_n: f64,
        estimate_m: f64,
    ) -> Result<ContactSolution, ContactError> {
        if !free_approach_m.is_finite() {
            return Err(ContactError::invalid(
                "free_approach_m",
                free_approach_m,
                "a finite value",
            ));
        }
        if !(compliance_m_per_n.is_finite() && compliance_m_per_n >= 0.0) {
            return Err(ContactError::invalid(
                "compliance_m_per_n",
                compliance_m_per_n,
                "a finite compliance >= 0",
            ));
        }
        let estimate = if estimate_m.is_finite() {
            estimate_m.min(free_approach_m)
        } else {
            free_approach_m
        };
        self.solve(
            h,
            Load::Compliant {
                free_approach_m,
                compliance_m_per_n,
            },
            estimate,
        )
    }

    /// Force-prescribed solve: the approach in the frame of h that carries `force_n` (> 0).
    pub fn solve_force(
        &mut self,
        h: &dyn ProfileDifference,
        force_n: f64,
    ) -> Result<ContactSolution, ContactError> {
        if !(force_n.is_finite() && force_n > 0.0) {
            return Err(ContactError::invalid(
                "force_n",
                force_n,
                "a finite force > 0",
            ));
        }
        // Cold: start just above the minimum; the box grows with the solved approach.
        let estimate = self
            .warm
            .as_ref()
            .map_or(f64::NEG_INFINITY, |w| w.approach_m);
        self.solve(h, Load::Force(force_n), estimate)
    }

    /// Tangent contact stiffness dF/d delta in N/m of the last solution, with its loaded
    /// elements held: dF/d delta = dx dy 1' A_CC^-1 1 (differentiating sum_C A p = delta - h
    /// and F = dx dy sum p), by CG on the loaded set. This is the exact derivative of the
    /// discrete force while no element enters or leaves contact. 0 without a previous
    /// contact solution.
    pub fn stiffness_n_per_m(&mut self) -> Result<f64, ContactError> {
        if let Some(m) = self.last_refined
            && let Some((_, r)) = self.refined.iter_mut().find(|(f, _)| *f == m)
        {
            return r.stiffness_n_per_m();
        }
        let Some(w) = &self.warm else {
            return Ok(0.0);
        };
        let (nx, ny) = (w.pca.nx, w.pca.ny);
        let mask: Vec<bool> = w.pressure.iter().map(|&p| p > 0.0).collect();
        if !mask.iter().any(|&m| m) {
            return Ok(0.0);
        }
        let op = self.operators.get((nx, ny));
        let ones = vec![1.0; nx * ny];
        let mut x = vec![0.0; nx * ny];
        solve_masked(op, &mask, &ones, &mut x, self.settings)?;
        Ok(self.dx_m * self.dy_m * x.iter().sum::<f64>())
    }

    /// Solve for `load` on this lattice and, when the solution's interpenetration region
    /// holds a kink of h across x with a ratio r above the limit
    /// ([`NonHertzSolver::set_kink_ratio_limit`]), again on the lattice refined
    /// m = ceil(r / limit) times (at most the set factor), whose solution is returned with the
    /// iterations of both.
    fn solve(
        &mut self,
        h: &dyn ProfileDifference,
        load: Load,
        estimate_m: f64,
    ) -> Result<ContactSolution, ContactError> {
        if let Some(sol) = self.solve_refined_streak(h, load, estimate_m)? {
            return Ok(sol);
        }
        let coarse = self.solve_lattice(h, load, estimate_m)?;
        let m = match &self.warm {
            Some(w) => self.kink_factor(&w.region, &self.h_region, w.approach_m),
            None => 1,
        };
        if m <= 1 {
            self.last_refined = None;
            return Ok(coarse);
        }
        let index = match self.refined.iter().position(|(f, _)| *f == m) {
            Some(k) => k,
            None => {
                let mut fine = Self::on_lattice(
                    self.dx_m / m as f64,
                    self.dy_m,
                    self.contact_modulus_pa,
                    self.kind,
                    self.settings,
                    self.window,
                    1,
                );
                fine.max_elements = self.max_elements.saturating_mul(m);
                fine.keep_pressure = self.keep_pressure;
                self.refined.push((m, Box::new(fine)));
                self.refined.len() - 1
            }
        };
        let fine = &mut self.refined[index].1;
        // A state of this lattice from an earlier step that was not refined m times is stale:
        // start from the coarse solution's approach instead.
        if self.last_refined != Some(m) {
            fine.warm = None;
        }
        self.last_refined = Some(m);
        self.refined_solves += 1;
        let mut sol = fine.solve_lattice(h, load, coarse.approach_m)?;
        sol.iterations += coarse.iterations;
        Ok(sol)
    }

    /// The refinement factor for h sampled on box `b` of this lattice at `approach_m`:
    /// m = ceil(r / limit) for the kink ratio r of [`kink::kink_ratio`], at most the set
    /// factor; 1 without a kink in the interpenetration, or with refinement off.
    fn kink_factor(&self, b: &LatticeBox, h: &[f64], approach_m: f64) -> usize {
        if self.kink_refinement <= 1 {
            return 1;
        }
        kink::kink_ratio(b, h, self.dx_m, approach_m).map_or(1, |r| {
            kink::refinement_factor(r, self.kink_ratio_limit, self.kink_refinement)
        })
    }

    /// A step after one refined m times: solved on the m-times lattice directly (warm), and
    /// its factor checked on this lattice, with h sampled over the refined region and the
    /// refined approach (the kink ratio does not depend on the lattice it is sampled on).
    /// The solution when the factor is still m; `None` (and this lattice starts cold) when it
    /// changed, for the caller to solve the step afresh. Saves the unrefined solve of every
    /// refined step but the first of a passage.
    fn solve_refined_streak(
        &mut self,
        h: &dyn ProfileDifference,
        load: Load,
        estimate_m: f64,
    ) -> Result<Option<ContactSolution>, ContactError> {
        let Some(m) = self.last_refined else {
            return Ok(None);
        };
        let Some(index) = self.refined.iter().position(|(f, _)| *f == m) else {
            return Ok(None);
        };
        // This lattice's state is from before the passage: the next solve on it starts cold.
        self.warm = None;
        self.last_refined = None;
        let fine = &mut self.refined[index].1;
        let estimate = match (load, &fine.warm) {
            (Load::Force(_), Some(w)) => w.approach_m,
            _ => estimate_m,
        };
        let sol = fine.solve_lattice(h, load, estimate)?;
        let Some(w) = &fine.warm else {
            // No contact: nothing to refine.
            return Ok(Some(sol));
        };
        let m_i = m as i64;
        let i0 = w.region.i0.div_euclid(m_i) - MARGIN;
        let i1 = (w.region.i0 + w.region.nx as i64).div_euclid(m_i) + 1 + MARGIN;
        let coarse_box = LatticeBox {
            i0,
            j0: w.region.j0,
            nx: (i1 - i0) as usize,
            ny: w.region.ny,
        };
        self.sample(h, &coarse_box)?;
        if self.kink_factor(&coarse_box, &self.h, sol.approach_m) != m {
            return Ok(None);
        }
        self.last_refined = Some(m);
        self.refined_solves += 1;
        Ok(Some(sol))
    }

    /// Solve for `load` on this lattice, the first region fitted to the approach `estimate_m`.
    /// Each round fits the interpenetration region ([`Self::round_region`]), solves on it
    /// ([`Self::solve_on_region`]) and, while the loaded set reaches the region's boundary or
    /// the boundary interpenetrates at the solved approach, enlarges it and solves again.
    fn solve_lattice(
        &mut self,
        h: &dyn ProfileDifference,
        load: Load,
        estimate_m: f64,
    ) -> Result<ContactSolution, ContactError> {
        let warm = self.warm.take();
        let mut estimate = estimate_m;
        let mut start = warm.as_ref().map(|w| w.region);
        let mut attempt = Attempt {
            pressure_prev: warm,
            first_solve: true,
            earlier: None,
            iterations: 0,
        };
        for _ in 0..MAX_ROUNDS {
            let region = match self.round_region(h, load, start, estimate)? {
                RoundRegion::Box(b) => b,
                RoundRegion::NoContact(solution) => return Ok(solution),
            };
            // fit_box leaves h sampled on the region.
            std::mem::swap(&mut self.h, &mut self.h_region);
            let mut state = self.solve_on_region(region, load, &mut attempt)?;
            let approach_m = state.approach_m;
            // The solve box lies in the region: the region's boundary is loaded where the
            // loaded elements' bounding box reaches it.
            let boundary_loaded = loaded_box(&state.pca, &state.pressure)
                .is_some_and(|l| reaches_boundary(&l, &region));
            let boundary_penetrates = boundary_any(&region, |k| self.h_region[k] < approach_m);
            if boundary_loaded || boundary_penetrates {
                // Enlarge for the solved approach (a little beyond it for a force).
                estimate = match load {
                    Load::Approach(_) | Load::Compliant { .. } => approach_m,
                    Load::Force(_) => {
                        let h_min = self.h_region.iter().copied().fold(f64::INFINITY, f64::min);
                        approach_m + 0.1 * (approach_m - h_min).max(0.0)
                    }
                };
                start = Some(grow_all(&region));
                self.replace_previous(&mut attempt, state);
                continue;
            }
            state.earlier = attempt.earlier.take();
            let solution = self.summarise(&state, attempt.iterations);
            self.warm = Some(state);
            if let Some(w) = attempt.pressure_prev.take() {
                self.buffers.recycle(w);
            }
            return Ok(solution);
        }
        Err(ContactError::Numerical(format!(
            "potential contact area still growing after {MAX_ROUNDS} enlargements"
        )))
    }

    /// The interpenetration region of one round: fitted to `estimate` from `start` (the warm
    /// region or its enlargement). When nothing interpenetrates there: for an approach, a
    /// fresh scan at the largest possible approach, else no contact; for a force (the
    /// estimate below min h), a box at the minimum of h.
    fn round_region(
        &mut self,
        h: &dyn ProfileDifference,
        load: Load,
        start: Option<LatticeBox>,
        estimate: f64,
    ) -> Result<RoundRegion, ContactError> {
        if let Some(b) = self.fit_box(h, start, estimate)? {
            return Ok(RoundRegion::Box(b));
        }
        match load {
            Load::Approach(d)
            | Load::Compliant {
                free_approach_m: d, ..
            } => {
                // Nothing in the warm box, or at an estimate below the free approach:
                // look again from scratch at the largest possible approach.
                if start.is_none() && estimate >= d {
                    return Ok(RoundRegion::NoContact(self.no_contact(load, d)));
                }
                Ok(match self.fit_box(h, None, d)? {
                    Some(b) => RoundRegion::Box(b),
                    None => RoundRegion::NoContact(self.no_contact(load, d)),
                })
            }
            Load::Force(_) => {
                // Force: the estimate is below min h; take a box at the minimum.
                let (bx, h_min) = self.minimum_box(h)?;
                Ok(RoundRegion::Box(
                    match self.fit_box(h, Some(bx), h_min + 1e-15)? {
                        Some(b) => b,
                        None => {
                            self.sample(h, &bx)?;
                            bx
                        }
                    },
                ))
            }
        }
    }

    /// Solve on `region` (h sampled on it in `self.h_region`): on the warm box inside it
    /// first (CG), accepted only if its pressure vanishes on the box's boundary and no
    /// element of the region outside it interpenetrates; otherwise on a larger box, up to
    /// the region itself.
    fn solve_on_region(
        &mut self,
        region: LatticeBox,
        load: Load,
        attempt: &mut Attempt,
    ) -> Result<WarmState, ContactError> {
        let mut pca = match (&attempt.pressure_prev, self.kind) {
            (Some(w), SolverKind::Cg) => solve_box(&region, w),
            _ => region,
        };
        loop {
            self.h.resize(pca.elements(), 0.0);
            map_pressure(&region, &self.h_region, &pca, &mut self.h);
            let mut pressure = self.buffers.zeros(pca.elements());
            if let Some(w) = &mut attempt.pressure_prev {
                let op = match self.kind {
                    SolverKind::Cg => Some(&*self.operators.get((pca.nx, pca.ny))),
                    SolverKind::ActiveSet => None,
                };
                w.start_pressure(
                    &pca,
                    &self.h,
                    attempt.first_solve,
                    &mut pressure,
                    &mut attempt.earlier,
                    &mut self.workspace,
                    op,
                    &mut self.buffers,
                );
            }
            attempt.first_solve = false;
            let outcome = match self.solve_grid(&pca, load, &mut pressure) {
                Ok(outcome) => outcome,
                // The loaded box of the previous solve may hold no contact at all (the
                // load jumped to another part of the region): solve on the region.
                Err(_) if pca != region => {
                    pca = region;
                    continue;
                }
                Err(e) => return Err(e),
            };
            attempt.iterations += outcome.iterations;
            let displacement = match self.kind {
                SolverKind::Cg => Some(self.buffers.copy_of(self.workspace.displacement_m())),
                SolverKind::ActiveSet => None,
            };
            let state = WarmState {
                pca,
                region,
                pressure,
                approach_m: outcome.approach_m,
                h: self.buffers.copy_of(&self.h),
                displacement,
                displacement_age: self.workspace.displacement_age(),
                // Set once the step's final state is known (solve_lattice).
                earlier: None,
            };
            if pca != region {
                // A solve on a box smaller than the region is exact only if its pressure
                // vanishes on the box's boundary and no element of the region outside it
                // has a negative gap (A p summed directly where h alone allows one).
                let wanted = if boundary_any(&pca, |k| state.pressure[k] > 0.0) {
                    Some(grow_all(&pca))
                } else {
                    self.outside_violations(&region, &state)?
                };
                if let Some(b) = wanted {
                    let next = fit_inside(round_box(b), &region);
                    pca = if contains(&next, &pca) && next != pca {
                        next
                    } else {
                        region
                    };
                    self.replace_previous(attempt, state);
                    continue;
                }
            }
            return Ok(state);
        }
    }

    /// Make `state` the warm start of the attempt's next solve, keeping the vectors of the
    /// one it replaces.
    fn replace_previous(&mut self, attempt: &mut Attempt, state: WarmState) {
        if let Some(old) = attempt.pressure_prev.replace(state) {
            self.buffers.recycle(old);
        }
    }

    /// The bounding box (plus the margin) of the elements of the region outside the solved
    /// box whose gap h + A p - delta is below -tolerance x (delta - min h), with the box
    /// itself; `None` when there are none. Love's coefficients are positive, so A p > 0 and
    /// only elements with h - delta below that limit can qualify: A p is summed directly at
    /// those (a few dozen on the default run, against one FFT product on the whole region),
    /// the rows nearest the element first, stopping once the partial sum (a proven lower
    /// bound of the full one) closes the gap; only an element at or near a violation needs
    /// the full sum, whose result decides as before.
    fn outside_violations(
        &mut self,
        region: &LatticeBox,
        state: &WarmState,
    ) -> Result<Option<LatticeBox>, ContactError> {
        let delta = state.approach_m;
        let h_min = self.h_region.iter().copied().fold(f64::INFINITY, f64::min);
        let limit = -self.settings.tolerance * (delta - h_min).max(f64::MIN_POSITIVE);
        // The pressure vanishes outside its loaded box: the sums run over that block alone.
        // (None: no pressure, u = 0.)
        let loaded = loaded_box(&state.pca, &state.pressure);
        self.loaded_block.clear();
        if let Some(l) = &loaded {
            let (di, dj) = (
                (l.i0 - state.pca.i0) as usize,
                (l.j0 - state.pca.j0) as usize,
            );
            for row in state
                .pressure
                .chunks_exact(state.pca.nx)
                .skip(dj)
                .take(l.ny)
            {
                self.loaded_block.extend_from_slice(&row[di..di + l.nx]);
            }
        }
        let block = &self.loaded_block;
        let patch = loaded.and_then(|l| NonNegativePatch::new(l.nx, block));
        let table = self.operators.full_table(region.nx, region.ny);
        let (mut lo, mut hi) = ((state.pca.i0, state.pca.j0), (state.pca.i0, state.pca.j0));
        hi.0 += state.pca.nx as i64 - 1;
        hi.1 += state.pca.ny as i64 - 1;
        let mut found = false;
        for (j, h_row) in self.h_region.chunks_exact(region.nx).enumerate() {
            for (i, &h) in h_row.iter().enumerate() {
                let (li, lj) = (region.i0 + i as i64, region.j0 + j as i64);
                if h - delta >= limit || contains_point(&state.pca, li, lj) {
                    continue;
                }
                // A partial sum of A p's nonnegative terms that already closes the gap
                // proves the full sum does (InfluenceTable::partial_displacement_satisfies):
                // the far rows are summed only for an element near a violation.
                let closed = |u: f64| h + u - delta >= limit;
                let u = match &loaded {
                    Some(l) => {
                        let (di, dj) = (li - l.i0, lj - l.j0);
                        if patch.is_some_and(|patch| {
                            table.partial_displacement_satisfies(di, dj, &patch, closed)
                        }) {
                            continue;
                        }
                        table.displacement_at_m(di, dj, l.nx, block)
                    }
                    None => 0.0,
                };
                if h + u - delta < limit {
                    found = true;
                    lo = (lo.0.min(li - MARGIN), lo.1.min(lj - MARGIN));
                    hi = (hi.0.max(li + MARGIN), hi.1.max(lj + MARGIN));
                }
            }
        }
        Ok(found.then_some(LatticeBox {
            i0: lo.0,
            j0: lo.1,
            nx: (hi.0 - lo.0 + 1) as usize,
            ny: (hi.1 - lo.1 + 1) as usize,
        }))
    }

    /// Solve on the box whose h is in `self.h`.
    fn solve_grid(
        &mut self,
        pca: &LatticeBox,
        load: Load,
        pressure: &mut [f64],
    ) -> Result<GridOutcome, ContactError> {
        let area = self.dx_m * self.dy_m;
        match self.kind {
            SolverKind::ActiveSet => {
                let table = self.operators.table(pca.nx, pca.ny);
                solve_active_set(
                    &table,
                    &self.h,
                    load,
                    area,
                    self.settings.max_iterations,
                    pressure,
                )
            }
            SolverKind::Cg => {
                let op = self.operators.get((pca.nx, pca.ny));
                solve_cg(
                    op,
                    &self.h,
                    load,
                    area,
                    self.settings,
                    pressure,
                    &mut self.workspace,
                )
            }
        }
    }

    fn no_contact(&mut self, load: Load, approach_m: f64) -> ContactSolution {
        self.warm = None;
        let approach_m = match load {
            Load::Approach(d) => d,
            Load::Compliant {
                free_approach_m, ..
            } => free_approach_m,
            Load::Force(_) => approach_m,
        };
        ContactSolution {
            force_n: 0.0,
            approach_m,
            area_m2: 0.0,
            max_pressure_pa: 0.0,
            x_min_m: 0.0,
            x_max_m: 0.0,
            y_min_m: 0.0,
            y_max_m: 0.0,
            elements: 0,
            iterations: 0,
            pressure: None,
        }
    }

    fn summarise(&self, state: &WarmState, iterations: usize) -> ContactSolution {
        let b = &state.pca;
        let area = self.dx_m * self.dy_m;
        let loaded = state.pressure.iter().filter(|&&p| p > 0.0);
        let count = loaded.clone().count();
        let sum: f64 = loaded.clone().sum();
        let pmax = loaded.fold(0.0f64, |m, &p| m.max(p));
        let (x_min_m, x_max_m, y_min_m, y_max_m) = match loaded_box(b, &state.pressure) {
            Some(l) => (
                (l.i0 as f64 - 0.5) * self.dx_m,
                ((l.i0 + l.nx as i64) as f64 - 0.5) * self.dx_m,
                (l.j0 as f64 - 0.5) * self.dy_m,
                ((l.j0 + l.ny as i64) as f64 - 0.5) * self.dy_m,
            ),
            None => (0.0, 0.0, 0.0, 0.0),
        };
        ContactSolution {
            force_n: sum * area,
            approach_m: state.approach_m,
            area_m2: count as f64 * area,
            max_pressure_pa: pmax,
            x_min_m,
            x_max_m,
            y_min_m,
            y_max_m,
            elements: b.elements(),
            iterations,
            pressure: self.keep_pressure.then(|| PressureField {
                x0_m: b.i0 as f64 * self.dx_m,
                y0_m: b.j0 as f64 * self.dy_m,
                dx_m: self.dx_m,
                dy_m: self.dy_m,
                nx: b.nx,
                ny: b.ny,
                pressure_pa: state.pressure.clone(),
            }),
        }
    }
}

/// The state one solve of [`NonHertzSolver::solve_lattice`] carries across its rounds: the
/// latest pressure (the warm start of the next solve), whether the first solve is still to
/// come, the previous time step's solution for extrapolation, and the iteration count.
struct Attempt {
    pressure_prev: Option<WarmState>,
    first_solve: bool,
    earlier: Option<warm::EarlierSolution>,
    iterations: usize,
}

/// The region of one round of [`NonHertzSolver::solve_lattice`], or the solution when there
/// is no contact.
enum RoundRegion {
    Box(LatticeBox),
    NoContact(ContactSolution),
}
