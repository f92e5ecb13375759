//! Independent check of the modal time loop: direct Newmark integration (average acceleration,
//! beta = 1/4, gamma = 1/2) of the full FE equations M u'' + C u' + K u = N(x_w)^T F, no modes.
//!
//! The effective stiffness K^ = K + (2/h) C + (4/h^2) M is factorised once (sparse Cholesky).
//! Each step solves twice: the predictor u_pred = K^-1 r(u_n, v_n, a_n) with F_(n+1) = 0 and the
//! unit-load response g = K^-1 N(x_(n+1))^T, so that u_(n+1) = u_pred + g F_(n+1) and the rail
//! deflection under the wheel is N u_pred + (N g + bubble) F_(n+1). The wheel is integrated by
//! the same average-acceleration rule, and the step is closed by the same scalar contact
//! equation as the modal loop. Unconditionally stable, second-order accurate, with a period
//! error that shrinks as h^2: a different scheme from the modal exponential integrator, which
//! makes the agreement of the two a real check.
//!
//! A flexible wheel's modes ([`ContactMode`]) are integrated here in their second-order real
//! form, q'' + 2 zeta omega q' + omega^2 q = U g(t) F, g = cos or sin(n theta_c(t)) for the
//! two members of a mode with n >= 1 (1 for n = 0), by the same average-acceleration rule,
//! starting from their periodic steady state under the turning static load, derived here in
//! real form (independently of the complex form of [`super::wheel_modes`]).

use super::InteractionError;
use super::contact_law::{ContactLaw, approach_for_force};
use super::modal_loop::History;
use super::wheel::Wheel;
use super::wheel_modes::ContactMode;
use crate::kinematics::RunLayout;
use crate::track::TrackModel;
use crate::track::assembly::RailPoint;
use faer::linalg::solvers::Solve;
use faer::sparse::SparseColMat;
use faer::sparse::linalg::solvers::Llt;
use faer::{Mat, Side};

/// y = A x for a sparse matrix and a dense vector.
fn sparse_mul(a: &SparseColMat<usize, f64>, x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    let a = a.as_ref();
    for (j, &xj) in x.iter().enumerate() {
        if xj == 0.0 {
            continue;
        }
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            y[i] += v * xj;
        }
    }
}

fn solve(llt: &Llt<usize, f64>, rhs: &[f64]) -> Vec<f64> {
    let b = Mat::<f64>::from_fn(rhs.len(), 1, |i, _| rhs[i]);
    let x = llt.solve(&b);
    (0..rhs.len()).map(|i| x[(i, 0)]).collect()
}

/// One member of a flexible-wheel mode as a real oscillator under average acceleration.
struct Oscillator {
    /// U, 1/sqrt(kg).
    u: f64,
    /// n, and whether the member is the sin shape.
    order: f64,
    sin: bool,
    /// 2 zeta omega and omega^2.
    c: f64,
    k: f64,
    /// q, q', q''.
    q: [f64; 3],
}

impl Oscillator {
    /// The members of `modes`, each in its steady state under the static load `f0`
    /// turning at Omega = V / R: q = U F0 Re(e^(i n theta) H) (cos member; -i e^(i n theta)
    /// for sin), H = 1 / (omega^2 - (n Omega)^2 + 2 i zeta omega n Omega).
    fn members(
        modes: &[ContactMode],
        radius_m: f64,
        arc0_m: f64,
        speed_m_s: f64,
        f0: f64,
    ) -> Vec<Self> {
        let omega_spin = speed_m_s / radius_m;
        let mut out = Vec::new();
        for m in modes {
            let w = 2.0 * std::f64::consts::PI * m.frequency_hz;
            let n = m.nodal_diameters as f64;
            let sins: &[bool] = if m.nodal_diameters == 0 {
                &[false]
            } else {
                &[false, true]
            };
            for &sin in sins {
                let nw = n * omega_spin;
                let h = faer::c64::new(1.0, 0.0)
                    / faer::c64::new(w * w - nw * nw, 2.0 * m.damping_ratio * w * nw);
                let turn = faer::c64::from_polar(1.0, n * arc0_m / radius_m);
                let phase = if sin {
                    turn * faer::c64::new(0.0, -1.0)
                } else {
                    turn
                };
                let amp = m.contact_radial_per_sqrt_kg * f0;
                let q = amp * (phase * h).re;
                let qd = amp * (phase * h * faer::c64::new(0.0, nw)).re;
                let qdd = -nw * nw * q;
                out.push(Self {
                    u: m.contact_radial_per_sqrt_kg,
                    order: n,
                    sin,
                    c: 2.0 * m.damping_ratio * w,
                    k: w * w,
                    q: [q, qd, qdd],
                });
            }
        }
        out
    }

    /// g at the wheel's arc `arc_m` at the contact.
    fn angular(&self, arc_m: f64, radius_m: f64) -> f64 {
        let a = self.order * arc_m / radius_m;
        if self.order == 0.0 {
            1.0
        } else if self.sin {
            a.sin()
        } else {
            a.cos()
        }
    }

    /// q at the end of the step without a new force, and dq/dp (average acceleration).
    fn predict(&self, h: f64) -> (f64, f64) {
        let [q, qd, qdd] = self.q;
        let k_eff = self.k + 2.0 * self.c / h + 4.0 / (h * h);
        let r = 4.0 / (h * h) * q + 4.0 / h * qd + qdd + self.c * (2.0 / h * q + qd);
        (r / k_eff, 1.0 / k_eff)
    }

    /// Advance to q_(n+1) = `q1`.
    fn advance(&mut self, q1: f64, h: f64) {
        let [q, qd, qdd] = self.q;
        let a1 = 4.0 / (h * h) * (q1 - q) - 4.0 / h * qd - qdd;
        self.q = [q1, qd + 0.5 * h * (qdd + a1), a1];
    }
}

/// The FE track under average-acceleration Newmark: K^ factorised once, the state (u, v, a)
/// and the work vectors of a step.
struct TrackNewmark<'a> {
    track: &'a TrackModel,
    llt: Llt<usize, f64>,
    h: f64,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    mv: Vec<f64>,
    cv: Vec<f64>,
    tmp: Vec<f64>,
}

impl<'a> TrackNewmark<'a> {
    /// Factorise K^ = K + (2/h) C + (4/h^2) M on the union pattern (all three are symmetric)
    /// and start from static equilibrium under `f0` at `x0_m`, K u0 = N(x0)^T F0, at rest.
    fn new(track: &'a TrackModel, h: f64, f0: f64, x0_m: f64) -> Result<Self, InteractionError> {
        let n = track.n_dof();
        let (m, c, k) = (track.mass(), track.damping(), track.stiffness());
        let mut triplets = Vec::new();
        for (mat, s) in [(k, 1.0), (c, 2.0 / h), (m, 4.0 / (h * h))] {
            let a = mat.as_ref();
            for j in 0..a.ncols() {
                for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                    triplets.push(faer::sparse::Triplet::new(i, j, s * v));
                }
            }
        }
        let k_eff =
            SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets).map_err(|e| {
                InteractionError::Static(format!("effective stiffness assembly: {e:?}"))
            })?;
        let llt = k_eff.sp_cholesky(Side::Lower).map_err(|e| {
            InteractionError::Static(format!("effective stiffness factorisation: {e:?}"))
        })?;
        let p0 = track.rail_point(x0_m);
        let mut f = vec![0.0; n];
        for (&d, &w) in p0.dofs.iter().zip(&p0.weights) {
            f[d] += w * f0;
        }
        let b = Mat::<f64>::from_fn(n, 1, |i, _| f[i]);
        let u0 = track.static_factor().solve(&b);
        Ok(Self {
            track,
            llt,
            h,
            u: (0..n).map(|i| u0[(i, 0)]).collect(),
            v: vec![0.0; n],
            a: vec![0.0; n],
            mv: vec![0.0; n],
            cv: vec![0.0; n],
            tmp: vec![0.0; n],
        })
    }

    /// The predictor u_pred = K^-1 r with r = M (4/h^2 u + 4/h v + a) + C (2/h u + v): the
    /// end-of-step displacement without a new contact force.
    fn predict(&mut self) -> Vec<f64> {
        let h = self.h;
        for i in 0..self.u.len() {
            self.tmp[i] = 4.0 / (h * h) * self.u[i] + 4.0 / h * self.v[i] + self.a[i];
        }
        sparse_mul(self.track.mass(), &self.tmp, &mut self.mv);
        for i in 0..self.u.len() {
            self.tmp[i] = 2.0 / h * self.u[i] + self.v[i];
        }
        sparse_mul(self.track.damping(), &self.tmp, &mut self.cv);
        let r: Vec<f64> = self.mv.iter().zip(&self.cv).map(|(x, y)| x + y).collect();
        solve(&self.llt, &r)
    }

    /// g = K^-1 N(x)^T: the end-of-step displacement per unit contact force at `p`.
    fn unit_response(&self, p: &RailPoint) -> Vec<f64> {
        let mut unit = vec![0.0; self.u.len()];
        for (&d, &w) in p.dofs.iter().zip(&p.weights) {
            unit[d] += w;
        }
        solve(&self.llt, &unit)
    }

    /// Close the step with contact force `f1`: u = u_pred + g F1, and the average-
    /// acceleration update of v and a.
    fn advance(&mut self, u_pred: &[f64], g: &[f64], f1: f64) {
        let h = self.h;
        for i in 0..self.u.len() {
            let un = u_pred[i] + g[i] * f1;
            let an = 4.0 / (h * h) * (un - self.u[i]) - 4.0 / h * self.v[i] - self.a[i];
            self.v[i] += 0.5 * h * (self.a[i] + an);
            self.a[i] = an;
            self.u[i] = un;
        }
    }
}

/// Run the coupled simulation by direct Newmark integration of the FE track, with the
/// flexible wheel's `modes` (empty: the rigid wheel) of running radius `wheel_radius_m`.
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    track: &TrackModel,
    wheel: Wheel,
    modes: &[ContactMode],
    wheel_radius_m: f64,
    layout: &RunLayout,
    accelerometer_x_m: f64,
    law: &mut dyn ContactLaw,
) -> Result<History, InteractionError> {
    let h = layout.time_step_s;
    let f0 = wheel.static_load_n;
    let x0 = layout.wheel_x_m(0);
    let mut rail = TrackNewmark::new(track, h, f0, x0)?;
    let acc_pt = track.rail_point(accelerometer_x_m);
    let rail0 =
        track.rail_point(x0).interpolate(&rail.u) + track.bubble_flexibility_m_per_n(x0) * f0;
    law.set_wheel_position(x0)?;
    law.set_wheel_arc(layout.contact_arc_m(x0))?;
    let delta0 = approach_for_force(law, f0)?;
    let arc0 = layout.contact_arc_m(x0);
    let mut members = Oscillator::members(modes, wheel_radius_m, arc0, layout.speed_m_s, f0);
    let flex0: f64 = members
        .iter()
        .map(|o| o.u * o.angular(arc0, wheel_radius_m) * o.q[0])
        .sum();
    let (mut uw, mut vw, mut aw) = (rail0 + flex0 + delta0, 0.0, 0.0);
    let mut force = f0;
    let mut previous_force = f0;

    let refined_before = law.refined_solves();
    let mut hist = History {
        model: law.name().to_string(),
        steps: layout.steps,
        ..History::default()
    };
    for step in 0..layout.steps {
        let x1 = layout.wheel_x_m(step + 1);
        let p1 = track.rail_point(x1);
        let u_pred = rail.predict();
        let g = rail.unit_response(&p1);
        let rail_pred = p1.interpolate(&u_pred);
        let compliance = p1.interpolate(&g) + track.bubble_flexibility_m_per_n(x1);
        // Wheel, average acceleration: u_w(n+1) = u_w + h v_w + h^2/4 (a_w + (F0 - F1)/M).
        let wheel_pred = uw + h * vw + 0.25 * h * h * (aw + f0 / wheel.mass_kg);
        let wheel_compliance = 0.25 * h * h / wheel.mass_kg;
        // The wheel's modes: d = sum U g q, q = q_pred + s U g F.
        let arc1 = layout.contact_arc_m(x1);
        let (mut flex_pred, mut flex_compliance) = (0.0, 0.0);
        let flex: Vec<(f64, f64, f64)> = members
            .iter()
            .map(|o| {
                let (q_pred, s) = o.predict(h);
                let ug = o.u * o.angular(arc1, wheel_radius_m);
                flex_pred += ug * q_pred;
                flex_compliance += ug * ug * s;
                (q_pred, s, ug)
            })
            .collect();
        law.set_wheel_position(x1)?;
        law.set_wheel_arc(arc1)?;
        let closure = law.close(
            wheel_pred - rail_pred - flex_pred,
            compliance + wheel_compliance + flex_compliance,
            super::coupling::extrapolated_guess(previous_force, force),
            super::coupling::TOLERANCE_PER_STATIC_LOAD * f0,
        )?;
        hist.law_evaluations += closure.evaluations;
        let f1 = closure.force_n;
        rail.advance(&u_pred, &g, f1);
        for (o, (q_pred, s, ug)) in members.iter_mut().zip(&flex) {
            o.advance(q_pred + s * ug * f1, h);
        }
        let aw1 = wheel.acceleration_m_s2(f1);
        uw = wheel_pred - wheel_compliance * f1;
        vw += 0.5 * h * (aw + aw1);
        aw = aw1;
        previous_force = force;
        force = f1;
        if !uw.is_finite() {
            return Err(InteractionError::Unstable {
                step: step + 1,
                time_s: layout.time_s(step + 1),
            });
        }
        if step + 1 >= layout.window_first_step {
            hist.time_s.push(layout.time_s(step + 1));
            hist.wheel_position_m.push(x1);
            hist.contact_force_n.push(f1);
            hist.wheel_displacement_m.push(uw);
            hist.rail_displacement_m.push(rail_pred + compliance * f1);
            hist.rail_acceleration_m_s2
                .push(acc_pt.interpolate(&rail.a));
            if !members.is_empty() {
                hist.wheel_deflection_m
                    .push(flex_pred + flex_compliance * f1);
            }
        }
    }
    hist.refined_solves = law.refined_solves() - refined_before;
    Ok(hist)
}
