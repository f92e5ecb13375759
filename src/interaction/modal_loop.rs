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
#[derive(Debug, Clone)]
pub struct ModalTrack {
    lambda: Vec<c64>,
    weight: Vec<f64>,
    /// psi, row-major: shapes[dof * n_modes + k].
    shapes: Vec<c64>,
    n_modes: usize,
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
        Self {
            lambda,
            weight,
            shapes,
            n_modes,
        }
    }

    /// Number of stored modes.
    pub fn n_modes(&self) -> usize {
        self.n_modes
    }

    /// psi_k at a point, for all k, written to `out`.
    fn shape_at(&self, p: &PointWeights, out: &mut [c64]) {
        out.iter_mut().for_each(|v| *v = c64::new(0.0, 0.0));
        for (dof, w) in p.dofs.iter().zip(p.weights) {
            if w == 0.0 {
                continue;
            }
            let row = &self.shapes[dof * self.n_modes..(dof + 1) * self.n_modes];
            for (o, s) in out.iter_mut().zip(row) {
                *o += s * w;
            }
        }
    }

    /// Real deflection sum_k weight_k Re(a_k b_k).
    fn real_sum(&self, a: &[c64], b: &[c64]) -> f64 {
        a.iter()
            .zip(b)
            .zip(&self.weight)
            .map(|((x, y), w)| w * (x * y).re)
            .sum()
    }
}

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

/// One track mode's constant per-step factors: the exponential integrator's
/// [`StepCoefficients`] as the predictor and the corrector combine them, and the mode's
/// acceleration shape at the (fixed) accelerometer.
#[derive(Debug, Clone, Copy)]
struct ModeStep {
    /// e^(lambda h).
    decay: c64,
    /// E0 - E1: the weight of the step's starting force in the predictor.
    drive: c64,
    /// E1: the weight of the step's end force.
    e1: c64,
    /// lambda_k psi_k(x_a): the mode's part of the acceleration at the accelerometer per
    /// unit modal velocity z_k'.
    acc_shape: c64,
}

/// The track's modal states and their per-step work.
struct TrackStates<'a> {
    track: &'a ModalTrack,
    steps: Vec<ModeStep>,
    z: Vec<c64>,
    z_pred: Vec<c64>,
    psi_now: Vec<c64>,
    psi_next: Vec<c64>,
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
        let m = track.n_modes;
        let zero = vec![c64::new(0.0, 0.0); m];
        let mut psi_acc = zero.clone();
        track.shape_at(&path.point(accelerometer_x_m), &mut psi_acc);
        let steps = track
            .lambda
            .iter()
            .zip(&psi_acc)
            .map(|(&l, &pa)| {
                let c = StepCoefficients::new(l, h_s);
                ModeStep {
                    decay: c.decay,
                    drive: c.e0 - c.e1,
                    e1: c.e1,
                    acc_shape: l * pa,
                }
            })
            .collect();
        let mut s = Self {
            track,
            steps,
            z: zero.clone(),
            z_pred: zero.clone(),
            psi_now: zero.clone(),
            psi_next: zero,
        };
        track.shape_at(&path.point(x0_m), &mut s.psi_now);
        s.z = s
            .psi_now
            .iter()
            .zip(&track.lambda)
            .map(|(p, l)| -(p * f0) / l)
            .collect();
        let rail0 = track.real_sum(&s.psi_now, &s.z) + path.local_flexibility_m_per_n(x0_m) * f0;
        (s, rail0)
    }

    /// Predictor: the modal state at the end of the step with F_(n+1) = 0, and the rail
    /// deflection it gives under the wheel at `x1_m`, with the instantaneous compliance
    /// G = local flexibility + sum_k Re(psi_k^2 E1_k). The mode shapes at `x1_m` are formed
    /// in the same pass (from the rows of the element's nonzero shape-function weights).
    fn predict(&mut self, path: &dyn RailPath, x1_m: f64, force_n: f64) -> (f64, f64) {
        let p = path.point(x1_m);
        let compliance = path.local_flexibility_m_per_n(x1_m);
        let m = self.track.n_modes;
        let mut rows: [&[c64]; 4] = [&[]; 4];
        let mut weights = [0.0; 4];
        let mut active = 0;
        for (&dof, &w) in p.dofs.iter().zip(&p.weights) {
            if w != 0.0 {
                rows[active] = &self.track.shapes[dof * m..(dof + 1) * m];
                weights[active] = w;
                active += 1;
            }
        }
        match active {
            4 => self.predict_on::<4>(&rows, &weights, force_n, compliance),
            3 => self.predict_on::<3>(&rows, &weights, force_n, compliance),
            2 => self.predict_on::<2>(&rows, &weights, force_n, compliance),
            1 => self.predict_on::<1>(&rows, &weights, force_n, compliance),
            _ => self.predict_on::<0>(&rows, &weights, force_n, compliance),
        }
    }

    /// [`TrackStates::predict`] with psi_k(x1) = sum_i `weights[i]` `rows[i][k]` over the
    /// first `N` rows (summed in row order from zero, as [`ModalTrack::shape_at`] does).
    #[inline(always)]
    fn predict_on<const N: usize>(
        &mut self,
        rows: &[&[c64]; 4],
        weights: &[f64; 4],
        force_n: f64,
        mut compliance: f64,
    ) -> (f64, f64) {
        let t = self.track;
        let m = t.n_modes;
        let rows: [&[c64]; N] = std::array::from_fn(|i| &rows[i][..m]);
        let (steps, z, psi_now) = (&self.steps[..m], &self.z[..m], &self.psi_now[..m]);
        let (z_pred, psi_next, weight) = (
            &mut self.z_pred[..m],
            &mut self.psi_next[..m],
            &t.weight[..m],
        );
        let mut rail_pred = 0.0;
        for k in 0..m {
            let mut psi = c64::new(0.0, 0.0);
            for i in 0..N {
                psi += rows[i][k] * weights[i];
            }
            psi_next[k] = psi;
            let c = &steps[k];
            let zp = c.decay * z[k] + c.drive * psi_now[k] * force_n;
            z_pred[k] = zp;
            let w = weight[k];
            rail_pred += w * (psi * zp).re;
            compliance += w * (psi * psi * c.e1).re;
        }
        (rail_pred, compliance)
    }

    /// Corrector with the step's force `f1`; returns the rail acceleration at the
    /// accelerometer, u'' = sum_k lambda_k psi_k(x_a) z_k' with z_k' = lambda_k z_k + psi_k F.
    fn correct(&mut self, f1: f64) -> f64 {
        let t = self.track;
        let m = t.n_modes;
        let (steps, z_pred, psi_next) = (&self.steps[..m], &self.z_pred[..m], &self.psi_next[..m]);
        let (z, lambda, weight) = (&mut self.z[..m], &t.lambda[..m], &t.weight[..m]);
        let mut acc = 0.0;
        for k in 0..m {
            let c = &steps[k];
            let zk = z_pred[k] + c.e1 * psi_next[k] * f1;
            z[k] = zk;
            acc += weight[k] * (c.acc_shape * (lambda[k] * zk + psi_next[k] * f1)).re;
        }
        std::mem::swap(&mut self.psi_now, &mut self.psi_next);
        acc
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
        };
        modes.participation(arc0_m, &mut s.psi_now);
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
        self.modes.participation(arc1_m, &mut self.psi_next);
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

    for n in 0..layout.steps {
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Err(InteractionError::Cancelled { step: n });
        }
        let x1 = layout.wheel_x_m(n + 1);
        let arc1 = layout.contact_arc_m(x1);
        let (rail_pred, compliance) = rail.predict(path, x1, force);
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
        let acc = rail.correct(f1);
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
