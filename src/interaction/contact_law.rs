//! The contact law seen by the time loop: force and slope as functions of the approach, for
//! the wheel's current rotation.

use super::InteractionError;
use super::coupling::{Closure, LawPoint, close_step};

/// Size of the contact patch of the last evaluation (non-Hertz model).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PatchSize {
    /// Contact area in m^2.
    pub area_m2: f64,
    /// Extent along the rail (x_max - x_min) in m.
    pub length_m: f64,
    /// Extent across the rail in m.
    pub width_m: f64,
}

/// A wheel/rail contact law F(delta) that may depend on the wheel's rotation.
///
/// The approach delta = u_w - u_r is measured in the frame of the profile difference h: the
/// smooth nominal wheel touches the rail at delta = 0, a flat recedes the wheel surface (h > 0).
pub trait ContactLaw {
    /// Short name used in outputs: `hertz` or `nonhertz`.
    fn name(&self) -> &'static str;
    /// Rotate the wheel so that arc position `s_c_m` is at the nominal contact point.
    fn set_wheel_arc(&mut self, s_c_m: f64) -> Result<(), InteractionError>;
    /// Move the nominal contact point (below the wheel centre) to `x_m` along the rail: a law
    /// that carries a roughness fixed on the rail reads it there. Called before
    /// [`ContactLaw::set_wheel_arc`] at every step. Default: nothing (no rail roughness).
    fn set_wheel_position(&mut self, _x_m: f64) -> Result<(), InteractionError> {
        Ok(())
    }
    /// Force and slope dF/d delta at `approach_m` for the current rotation.
    fn evaluate(&mut self, approach_m: f64) -> Result<LawPoint, InteractionError>;
    /// Patch of the last evaluation, when the law resolves one.
    fn patch(&self) -> Option<PatchSize> {
        None
    }
    /// Contact solves so far that were repeated on a lattice refined at a kink of h (the
    /// non-Hertz law, [`crate::contact::NonHertzSolver::refined_solves`]). Default: 0.
    fn refined_solves(&self) -> usize {
        0
    }
    /// Close a time step: the force F >= 0 with F = f(delta_pred - c F), delta_pred the
    /// approach without a new force and c the wheel/track compliance over the step
    /// ([`super::coupling`]). `guess_n` starts the iteration and `tolerance_n` is the accepted
    /// change in force. By default the scalar iteration [`close_step`] on
    /// [`ContactLaw::evaluate`]; a law that can solve the coupled problem directly overrides
    /// it.
    fn close(
        &mut self,
        delta_pred_m: f64,
        compliance_m_per_n: f64,
        guess_n: f64,
        tolerance_n: f64,
    ) -> Result<Closure, InteractionError> {
        close_step(
            delta_pred_m,
            compliance_m_per_n,
            guess_n,
            tolerance_n,
            |d| self.evaluate(d),
        )
    }
}

/// Approach at which the law carries `force_n` (for the initial static equilibrium), by a
/// safeguarded Newton iteration on f(delta) - F = 0 over a bracket grown from zero.
pub fn approach_for_force(law: &mut dyn ContactLaw, force_n: f64) -> Result<f64, InteractionError> {
    let mut lo = -1e-3_f64;
    let mut hi = 1e-5_f64;
    while law.evaluate(hi)?.force_n < force_n {
        lo = hi;
        hi *= 2.0;
        if hi > 0.1 {
            return Err(InteractionError::Static(format!(
                "the contact law carries less than {force_n} N at an approach of 0.1 m"
            )));
        }
    }
    let mut d = hi;
    for _ in 0..200 {
        let p = law.evaluate(d)?;
        let r = p.force_n - force_n;
        if r > 0.0 {
            hi = d;
        } else {
            lo = d;
        }
        if r.abs() <= 1e-10 * force_n || hi - lo < 1e-16 {
            return Ok(d);
        }
        let newton = d - r / p.stiffness_n_per_m.max(1e-300);
        d = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    Err(InteractionError::Static(format!(
        "no approach found that carries the static load {force_n} N"
    )))
}
