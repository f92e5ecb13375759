//! The two contact models of the paper as [`ContactLaw`]s for the time loop.
//!
//! - [`HertzLaw`] (paper eq. 10): F = C_H (delta + r_eq(s_c) + r(x_c))^1.5 for a positive
//!   argument, r_eq the Hertz input of the geometry (running line, optionally
//!   curvature-processed and mattress-filtered; negative over a flat) and r(x_c) the rail
//!   roughness at the contact point, when there is one (a point contact: no contact filter).
//! - [`NonHertzLaw`] (paper eqs. 11–13, Fig. 3): at every evaluation the influence-coefficient
//!   solver on the profile difference h(x, y) of the wheel at its current rotation. A time
//!   step is closed by one solve with the wheel/track compliance in series
//!   ([`crate::contact::Load::Compliant`]). A rail roughness enters the profile difference
//!   under every grid point, h(x, y) - r(x_c + x), so the patch filters it by itself.

use super::InteractionError;
use super::contact_law::{ContactLaw, PatchSize};
use super::coupling::{Closure, LawPoint};
use crate::contact::{
    ContactError, ContactSolution, HertzContact, NonHertzSolver, ProfileDifference,
};
use crate::geometry::{ContactGeometry, RailRoughness, RotatedWheel, RoughnessLine};
use std::cell::RefCell;

/// Hertzian spring over an equivalent-roughness line.
#[derive(Debug, Clone)]
pub struct HertzLaw<'a> {
    contact: HertzContact,
    input: &'a RoughnessLine,
    roughness_m: f64,
    rail: Option<&'a RailRoughness>,
    rail_m: f64,
}

impl<'a> HertzLaw<'a> {
    /// The law of `contact` driven by the equivalent roughness `input` (periodic in arc).
    pub fn new(contact: HertzContact, input: &'a RoughnessLine) -> Self {
        Self {
            contact,
            input,
            roughness_m: 0.0,
            rail: None,
            rail_m: 0.0,
        }
    }

    /// The same law with the roughness `rail` fixed on the rail added to the gap.
    pub fn with_rail(mut self, rail: &'a RailRoughness) -> Self {
        self.rail = Some(rail);
        self
    }
}

impl ContactLaw for HertzLaw<'_> {
    fn name(&self) -> &'static str {
        "hertz"
    }

    fn set_wheel_position(&mut self, x_m: f64) -> Result<(), InteractionError> {
        if let Some(r) = self.rail {
            self.rail_m = r.value_at(x_m);
        }
        Ok(())
    }

    fn set_wheel_arc(&mut self, s_c_m: f64) -> Result<(), InteractionError> {
        self.roughness_m = self.input.value_at(s_c_m);
        Ok(())
    }

    fn evaluate(&mut self, approach_m: f64) -> Result<LawPoint, InteractionError> {
        let d = approach_m + self.roughness_m + self.rail_m;
        Ok(LawPoint {
            force_n: self.contact.force_n(d),
            stiffness_n_per_m: self.contact.stiffness_at_approach_n_per_m(d),
        })
    }
}

/// The wheel's profile difference at one rotation ([`RotatedWheel`]), less the rail roughness
/// under the grid when there is one (the contact point at `x_c_m`), with the grids sampled
/// during one time step remembered: the scalar coupling iteration (a step closed by
/// `evaluate`) evaluates the law two or three times on the same rotation, and the solver asks
/// for the same region each time.
///
/// A wheel whose h does not turn with it ([`ContactGeometry::is_rotation_invariant`]: a
/// smooth wheel, e.g. the rolling-noise baseline's) also keeps the wheel's part of the last
/// [`WHEEL_GRIDS`] grids across steps: the solver's boxes lie on a lattice fixed to the
/// contact point, so the same box comes back step after step, and its wheel part is the same
/// arithmetic on the same coordinates, hence the same bits; only the rail roughness under it
/// moves with the wheel and is taken off again at each step.
struct Rotated<'a> {
    wheel: RotatedWheel<'a>,
    rail: Option<&'a RailRoughness>,
    x_c_m: f64,
    memo: RefCell<Vec<(GridKey, Vec<f64>)>>,
    /// The wheel's part of the last grids, most recent last, when the wheel's h does not
    /// depend on its rotation (`None` otherwise).
    wheel_grids: Option<RefCell<Vec<WheelGrid>>>,
}

/// The wheel's part of h on the grid `xs` x `ys`.
struct WheelGrid {
    xs: Vec<f64>,
    ys: Vec<f64>,
    h: Vec<f64>,
}

impl WheelGrid {
    /// Whether this is the grid `xs` x `ys`, coordinate for coordinate, bit for bit.
    fn is(&self, xs: &[f64], ys: &[f64]) -> bool {
        let same = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
        };
        same(&self.xs, xs) && same(&self.ys, ys)
    }
}

/// Grids whose wheel part a rotation-invariant wheel keeps across steps (the boxes of one
/// step and of the next few: a box, its grown and shrunk neighbours, the refined lattice's).
const WHEEL_GRIDS: usize = 8;

/// Identity of a sampled grid: first coordinates, spacings' bit patterns and sizes.
type GridKey = [u64; 6];

fn grid_key(xs: &[f64], ys: &[f64]) -> GridKey {
    let first = |v: &[f64]| v.first().map_or(0, |x| x.to_bits());
    let step = |v: &[f64]| {
        if v.len() > 1 {
            (v[1] - v[0]).to_bits()
        } else {
            0
        }
    };
    [
        first(xs),
        step(xs),
        xs.len() as u64,
        first(ys),
        step(ys),
        ys.len() as u64,
    ]
}

impl ProfileDifference for Rotated<'_> {
    fn h_m(&self, x_m: f64, y_m: f64) -> f64 {
        match self.rail {
            None => self.wheel.h_m(x_m, y_m),
            Some(r) => self.wheel.h_m(x_m, y_m) - r.value_at(self.x_c_m + x_m),
        }
    }

    fn sample_grid(&self, xs: &[f64], ys: &[f64], out: &mut [f64]) {
        let key = grid_key(xs, ys);
        let mut memo = self.memo.borrow_mut();
        if let Some((_, h)) = memo.iter().find(|(k, _)| *k == key) {
            out.copy_from_slice(h);
            return;
        }
        match &self.wheel_grids {
            None => self.wheel.sample_grid(xs, ys, out),
            Some(kept) => {
                let mut kept = kept.borrow_mut();
                match kept.iter().position(|g| g.is(xs, ys)) {
                    Some(i) => {
                        let grid = kept.remove(i);
                        out.copy_from_slice(&grid.h);
                        kept.push(grid);
                    }
                    None => {
                        self.wheel.sample_grid(xs, ys, out);
                        if kept.len() == WHEEL_GRIDS {
                            kept.remove(0);
                        }
                        kept.push(WheelGrid {
                            xs: xs.to_vec(),
                            ys: ys.to_vec(),
                            h: out.to_vec(),
                        });
                    }
                }
            }
        }
        if let Some(r) = self.rail {
            let rail: Vec<f64> = xs.iter().map(|&x| r.value_at(self.x_c_m + x)).collect();
            for row in out.chunks_exact_mut(xs.len().max(1)) {
                for (h, r) in row.iter_mut().zip(&rail) {
                    *h -= r;
                }
            }
        }
        memo.push((key, out.to_vec()));
    }
}

/// The non-Hertzian influence-coefficient model on the wheel's 3D geometry.
pub struct NonHertzLaw<'a> {
    solver: NonHertzSolver,
    rotated: Rotated<'a>,
    /// Linearised Hertz stiffness 1.5 C_H^(2/3) F^(1/3): the slope `evaluate` reports, which
    /// steers a scalar coupling iteration (any positive slope converges; a close one in two or
    /// three solves).
    hertz: HertzContact,
    patch: PatchSize,
}

impl<'a> NonHertzLaw<'a> {
    /// The law of `solver` on `geometry`; `hertz` only provides the iteration's slope estimate.
    pub fn new(solver: NonHertzSolver, geometry: &'a ContactGeometry, hertz: HertzContact) -> Self {
        Self {
            solver,
            rotated: Rotated {
                wheel: RotatedWheel {
                    geometry,
                    s_c_m: 0.0,
                },
                rail: None,
                x_c_m: 0.0,
                memo: RefCell::new(Vec::new()),
                wheel_grids: geometry
                    .is_rotation_invariant()
                    .then(|| RefCell::new(Vec::new())),
            },
            hertz,
            patch: PatchSize::default(),
        }
    }

    /// The same law with the roughness `rail` fixed on the rail taken off the profile
    /// difference under every grid point.
    pub fn with_rail(mut self, rail: &'a RailRoughness) -> Self {
        self.rotated.rail = Some(rail);
        self
    }

    fn error(&self, e: ContactError) -> InteractionError {
        InteractionError::Contact {
            arc_m: self.rotated.wheel.s_c_m,
            source: e,
        }
    }
}

impl ContactLaw for NonHertzLaw<'_> {
    fn name(&self) -> &'static str {
        "nonhertz"
    }

    fn set_wheel_position(&mut self, x_m: f64) -> Result<(), InteractionError> {
        if self.rotated.rail.is_some() {
            self.rotated.x_c_m = x_m;
            self.rotated.memo.borrow_mut().clear();
        }
        Ok(())
    }

    fn set_wheel_arc(&mut self, s_c_m: f64) -> Result<(), InteractionError> {
        self.rotated.wheel.s_c_m = s_c_m;
        self.rotated.memo.borrow_mut().clear();
        Ok(())
    }

    fn evaluate(&mut self, approach_m: f64) -> Result<LawPoint, InteractionError> {
        let sol = match self.solver.solve_approach(&self.rotated, approach_m) {
            Ok(sol) => sol,
            Err(e) => return Err(self.error(e)),
        };
        self.record_patch(&sol);
        Ok(LawPoint {
            force_n: sol.force_n,
            stiffness_n_per_m: self.hertz.stiffness_n_per_m(sol.force_n),
        })
    }

    /// One contact solve with the wheel/track compliance in series ([`crate::contact::Load::Compliant`]):
    /// the coupled step F = f(delta_pred - c F) exactly, to the solver's tolerance, instead
    /// of two or three solves of the scalar iteration. The guess only sizes the first PCA.
    fn close(
        &mut self,
        delta_pred_m: f64,
        compliance_m_per_n: f64,
        guess_n: f64,
        _tolerance_n: f64,
    ) -> Result<Closure, InteractionError> {
        let sol = match self.solver.solve_compliant(
            &self.rotated,
            delta_pred_m,
            compliance_m_per_n,
            delta_pred_m - compliance_m_per_n * guess_n,
        ) {
            Ok(sol) => sol,
            Err(e) => return Err(self.error(e)),
        };
        self.record_patch(&sol);
        Ok(Closure {
            force_n: sol.force_n,
            approach_m: sol.approach_m,
            evaluations: 1,
        })
    }

    fn patch(&self) -> Option<PatchSize> {
        Some(self.patch)
    }

    fn refined_solves(&self) -> usize {
        self.solver.refined_solves()
    }
}

impl NonHertzLaw<'_> {
    fn record_patch(&mut self, sol: &ContactSolution) {
        self.patch = if sol.force_n > 0.0 {
            PatchSize {
                area_m2: sol.area_m2,
                length_m: sol.x_max_m - sol.x_min_m,
                width_m: sol.y_max_m - sol.y_min_m,
            }
        } else {
            PatchSize::default()
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{BandRoughness, TransverseProfile, WheelSurface};

    /// A smooth wheel with a crowned tread on a crowned rail: h depends on y through both
    /// profiles (so the angle iteration moves, theta1 != theta0) but not on the rotation.
    fn smooth_geometry() -> ContactGeometry {
        ContactGeometry::new(
            WheelSurface::smooth(0.46).unwrap(),
            TransverseProfile::circle(0.5).unwrap(),
            TransverseProfile::circle(0.3).unwrap(),
            0.0,
            1000,
        )
        .unwrap()
    }

    /// Lattice boxes of element centres (i0, j0, nx, ny) on dx = dy = 0.5 mm, as the
    /// solver's `sample` forms their coordinates.
    fn grid(i0: i64, j0: i64, nx: usize, ny: usize) -> (Vec<f64>, Vec<f64>) {
        let d = 0.5e-3;
        (
            (0..nx).map(|i| (i0 + i as i64) as f64 * d).collect(),
            (0..ny).map(|j| (j0 + j as i64) as f64 * d).collect(),
        )
    }

    #[test]
    fn only_a_smooth_wheel_is_rotation_invariant() {
        assert!(smooth_geometry().is_rotation_invariant());
        let flat = ContactGeometry::with_fresh_flat(0.46, 0.05, 1.0, 0.3).unwrap();
        assert!(!flat.is_rotation_invariant());
        // The claim itself: the smooth wheel's grid at two rotations, bit for bit.
        let g = smooth_geometry();
        let (xs, ys) = grid(-13, -7, 27, 15);
        let mut a = vec![0.0; xs.len() * ys.len()];
        let mut b = a.clone();
        g.sample_grid(0.3, &xs, &ys, &mut a);
        g.sample_grid(2.1, &xs, &ys, &mut b);
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
        assert!(a.iter().any(|&v| v > 0.0), "h varies over the grid");
    }

    #[test]
    fn kept_wheel_grids_give_the_bits_of_a_fresh_sample() {
        let g = smooth_geometry();
        let spectrum = BandRoughness::new(
            vec![0.1, 0.04, 0.016, 0.0063],
            vec![5.0, 0.0, -4.0, -9.0],
            "test",
        )
        .unwrap();
        let rail = RailRoughness::new(&spectrum, -1.0, 1.0, 1e-4, 7).unwrap();
        let mut rotated = Rotated {
            wheel: RotatedWheel {
                geometry: &g,
                s_c_m: 0.0,
            },
            rail: Some(&rail),
            x_c_m: 0.0,
            memo: RefCell::new(Vec::new()),
            wheel_grids: Some(RefCell::new(Vec::new())),
        };
        // More boxes than are kept, revisited in an order that evicts and brings back.
        let boxes: Vec<(Vec<f64>, Vec<f64>)> = (0..WHEEL_GRIDS as i64 + 3)
            .map(|k| grid(-20 + k, -8 - k % 3, 41 - k as usize, 17 + (k % 2) as usize))
            .collect();
        for step in 0..40usize {
            // What the law does at each step: move and turn the wheel, forget the step's grids.
            rotated.x_c_m = -0.5 + 3.36e-4 * step as f64;
            rotated.wheel.s_c_m = 1.2 + 3.36e-4 * step as f64;
            rotated.memo.borrow_mut().clear();
            for &b in &[step % boxes.len(), (step * 7) % boxes.len(), step % 3] {
                let (xs, ys) = &boxes[b];
                let mut got = vec![0.0; xs.len() * ys.len()];
                rotated.sample_grid(xs, ys, &mut got);
                let mut want = got.clone();
                g.sample_grid(rotated.wheel.s_c_m, xs, ys, &mut want);
                for (iy, row) in want.chunks_exact_mut(xs.len()).enumerate() {
                    for (h, &x) in row.iter_mut().zip(xs) {
                        *h -= rail.value_at(rotated.x_c_m + x);
                    }
                    let got_row = &got[iy * xs.len()..(iy + 1) * xs.len()];
                    assert!(
                        got_row
                            .iter()
                            .zip(&*row)
                            .all(|(a, b)| a.to_bits() == b.to_bits()),
                        "step {step}, box {b}, row {iy}"
                    );
                }
            }
            let kept = rotated.wheel_grids.as_ref().unwrap().borrow().len();
            assert!(kept <= WHEEL_GRIDS);
        }
        assert_eq!(
            rotated.wheel_grids.as_ref().unwrap().borrow().len(),
            WHEEL_GRIDS
        );
    }
}
