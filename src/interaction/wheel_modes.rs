//! The flexible wheel's modes as the contact sees them, in the fixed frame of the time loop
//! (docs/wheel.md, "Coupling into the time loop").
//!
//! The wheel is the rigid unsprung mass ([`super::Wheel`]) with the modes of the wheel clamped
//! at its bore in series at the contact. A mode j of order n (n nodal diameters) is a pair of
//! shapes fixed in the wheel, U_j(r, z) cos(n theta) and U_j(r, z) sin(n theta) (one for n = 0),
//! mass-normalised, with radial displacement U_j at the contact circle. The contact force F
//! acts upwards on the wheel at the wheel-frame angle theta_c(t) = s_c(t) / R of the contact
//! point (s_c the wheel's arc position at the contact, `super::RunLayout::contact_arc_m`),
//! which turns at Omega = V / R. Each member's modal coordinate q obeys
//!
//! q'' + 2 zeta_j omega_j q' + omega_j^2 q = g(t) U_j F(t),  g = cos(n theta_c) or sin(n theta_c),
//!
//! and the wheel's surface at the contact moves away from the rail by d_w = sum g U_j q. So the
//! rotation is included exactly (bar the gyroscopic and centrifugal terms, of relative size
//! Omega / omega_j < 2 % for the first mode at 100 km/h): seen from the contact the pair of
//! each mode with n >= 1 responds at omega_j -+ n Omega, the splitting of Thompson, *Railway
//! Noise and Vibration* (2008), section 5.4.
//!
//! In first-order form each member is one complex mode z with eigenvalue
//! lambda = -zeta omega + i omega sqrt(1 - zeta^2) (and its conjugate, weight 2):
//! q = 2 Re(psi0 z), z' = lambda z + psi0 g F, psi0^2 = U^2 / (lambda - conj(lambda)), which is
//! the track's modal form with the time-varying participation psi(t) = psi0 g(t), so the loop
//! advances both with the same exponential integrator. No residual static flexibility is added
//! for the modes above the maximum frequency: the local deformation at the contact is the
//! contact model's (a point force's FE flexibility grows without bound as the mesh is refined).

use faer::c64;

/// One mode of the clamped wheel, reduced to what the vertical contact needs (plain values).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactMode {
    /// Natural frequency f_j in Hz.
    pub frequency_hz: f64,
    /// Modal damping ratio zeta_j (dimensionless).
    pub damping_ratio: f64,
    /// Nodal diameters n (circumferential order).
    pub nodal_diameters: u32,
    /// Radial displacement U_j of the mass-normalised shape at the contact circle, in
    /// 1/sqrt(kg): the mode's radial modal mass there is 1 / U_j^2.
    pub contact_radial_per_sqrt_kg: f64,
}

/// Which member of a mode pair a state is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Member {
    /// The single shape of an axisymmetric mode (n = 0).
    Axisymmetric,
    /// The cos(n theta) shape.
    Cos,
    /// The sin(n theta) shape.
    Sin,
}

/// Why a set of wheel modes was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("wheel mode {index} ({what}): expected {expected}")]
pub struct WheelModeError {
    /// Index of the mode in the list given.
    pub index: usize,
    /// The offending value.
    pub what: String,
    /// What would have been accepted.
    pub expected: String,
}

/// The wheel's modal states in the time loop: one complex mode per member (weight 2).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WheelModes {
    lambda: Vec<c64>,
    psi0: Vec<c64>,
    order: Vec<u32>,
    member: Vec<Member>,
    mode: Vec<usize>,
    /// Largest order n of the states (0 without states).
    max_order: u32,
    radius_m: f64,
    modes: Vec<ContactMode>,
}

impl WheelModes {
    /// No modes: the rigid wheel of the paper.
    pub fn rigid() -> Self {
        Self::default()
    }

    /// The states of `modes` for a wheel of running radius `radius_m`. Modes without radial
    /// participation at the contact (U_j = 0, e.g. the torsional n = 0 modes) are left out:
    /// the vertical force neither excites nor feels them.
    pub fn new(modes: &[ContactMode], radius_m: f64) -> Result<Self, WheelModeError> {
        let bad = |index: usize, what: String, expected: &str| WheelModeError {
            index,
            what,
            expected: expected.to_string(),
        };
        if !(radius_m.is_finite() && radius_m > 0.0) {
            return Err(bad(0, format!("wheel radius {radius_m} m"), "a radius > 0"));
        }
        let mut s = Self {
            radius_m,
            modes: modes.to_vec(),
            ..Self::default()
        };
        for (index, m) in modes.iter().enumerate() {
            if !(m.frequency_hz.is_finite() && m.frequency_hz > 0.0) {
                return Err(bad(
                    index,
                    format!("frequency {} Hz", m.frequency_hz),
                    "a finite frequency > 0 Hz",
                ));
            }
            if !(m.damping_ratio.is_finite() && (0.0..1.0).contains(&m.damping_ratio)) {
                return Err(bad(
                    index,
                    format!("damping ratio {}", m.damping_ratio),
                    "a ratio in [0, 1)",
                ));
            }
            let u = m.contact_radial_per_sqrt_kg;
            if !u.is_finite() {
                return Err(bad(
                    index,
                    format!("contact participation {u} 1/sqrt(kg)"),
                    "a finite value",
                ));
            }
            if u == 0.0 {
                continue;
            }
            let w = 2.0 * std::f64::consts::PI * m.frequency_hz;
            let lambda = c64::new(
                -m.damping_ratio * w,
                w * (1.0 - m.damping_ratio * m.damping_ratio).sqrt(),
            );
            // psi0^2 = U^2 / (lambda - conj lambda) = U^2 / (2 i omega_d).
            let psi0 = (c64::new(u * u, 0.0) / c64::new(0.0, 2.0 * lambda.im)).sqrt();
            let members: &[Member] = if m.nodal_diameters == 0 {
                &[Member::Axisymmetric]
            } else {
                &[Member::Cos, Member::Sin]
            };
            for &member in members {
                s.lambda.push(lambda);
                s.psi0.push(psi0);
                s.order.push(m.nodal_diameters);
                s.member.push(member);
                s.mode.push(index);
            }
            s.max_order = s.max_order.max(m.nodal_diameters);
        }
        Ok(s)
    }

    /// Number of states (members) in the loop.
    pub fn n_states(&self) -> usize {
        self.lambda.len()
    }

    /// True for the rigid wheel (no states).
    pub fn is_empty(&self) -> bool {
        self.lambda.is_empty()
    }

    /// Eigenvalue of each state, rad/s.
    pub fn eigenvalues(&self) -> &[c64] {
        &self.lambda
    }

    /// The index (in the list given to [`WheelModes::new`]) of the mode of each state.
    pub fn mode_of_state(&self) -> &[usize] {
        &self.mode
    }

    /// The member (cos, sin or axisymmetric shape) of each state.
    pub fn members(&self) -> &[Member] {
        &self.member
    }

    /// The modes given to [`WheelModes::new`].
    pub fn modes(&self) -> &[ContactMode] {
        &self.modes
    }

    /// The flexible part of the wheel's radial point receptance at the contact, seen from the
    /// contact while the wheel turns at Omega = `speed_m_s` / R, m/N, at `f_hz`:
    ///
    /// alpha(omega) = sum_j U_j^2 / 2 [H_j(omega - n Omega) + H_j(omega + n Omega)],
    /// H_j(omega) = 1 / (omega_j^2 - omega^2 + 2 i zeta_j omega_j omega)
    ///
    /// (one term U_j^2 H_j(omega) for n = 0). The cos and sin members of a mode excited at the
    /// turning contact angle sum to a time-invariant response with the kernel
    /// h_j(s) cos(n Omega s): each mode with n >= 1 splits into two peaks, n Omega apart from
    /// omega_j (Thompson, *Railway Noise and Vibration*, 2008, section 5.4). It is the
    /// receptance the time loop's states realise, in closed form.
    pub fn receptance_m_per_n(&self, f_hz: f64, speed_m_s: f64) -> c64 {
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let spin = speed_m_s / self.radius_m;
        let h = |m: &ContactMode, nu: f64| {
            let wj = 2.0 * std::f64::consts::PI * m.frequency_hz;
            c64::new(1.0, 0.0) / c64::new(wj * wj - nu * nu, 2.0 * m.damping_ratio * wj * nu)
        };
        self.modes
            .iter()
            .map(|m| {
                let u2 = m.contact_radial_per_sqrt_kg * m.contact_radial_per_sqrt_kg;
                if m.nodal_diameters == 0 {
                    h(m, w) * u2
                } else {
                    let d = m.nodal_diameters as f64 * spin;
                    (h(m, w - d) + h(m, w + d)) * (0.5 * u2)
                }
            })
            .sum()
    }

    /// psi_k = psi0_k g_k with the wheel's arc `arc_m` at the contact, written to `out`:
    /// g_k = cos(n_k theta) or sin(n_k theta) (1 for n = 0), theta = `arc_m` / R, taken from
    /// the powers e^(i n theta) = (e^(i theta))^n formed by repeated complex multiplication
    /// into `turns` (scratch), one sin/cos per call instead of one per state. Each product
    /// adds about one rounding of the unit value, so g is within n eps of cos(n theta) or
    /// sin(n theta), as close as cos(n * theta) itself, whose rounded argument n theta is off
    /// by up to n theta eps (unit test: within 1e-13 of it up to n = 40).
    pub(crate) fn participation(&self, arc_m: f64, turns: &mut Vec<c64>, out: &mut [c64]) {
        let (sin, cos) = (arc_m / self.radius_m).sin_cos();
        let step = c64::new(cos, sin);
        turns.clear();
        let mut t = c64::new(1.0, 0.0);
        for _ in 0..=self.max_order {
            turns.push(t);
            t *= step;
        }
        for (k, o) in out.iter_mut().enumerate() {
            let e = turns[self.order[k] as usize];
            let g = match self.member[k] {
                Member::Axisymmetric => 1.0,
                Member::Cos => e.re,
                Member::Sin => e.im,
            };
            *o = self.psi0[k] * g;
        }
    }

    /// The periodic steady state of every state under a constant force `force_n`, the wheel
    /// turning at `speed_m_s / R` with its arc `arc_m` at the contact: with
    /// g = (e^(i n theta) + e^(-i n theta)) / 2 (cos) or the sin analogue,
    /// z = psi0 F sum_(+-) c_(+-) e^(+-i n theta) / (+-i n Omega - lambda).
    pub(crate) fn steady_state(&self, arc_m: f64, speed_m_s: f64, force_n: f64, out: &mut [c64]) {
        let omega = speed_m_s / self.radius_m;
        for (k, z) in out.iter_mut().enumerate() {
            let n = self.order[k] as f64;
            let theta = n * arc_m / self.radius_m;
            let (l, p) = (self.lambda[k], self.psi0[k] * force_n);
            let up = c64::from_polar(1.0, theta) / (c64::new(0.0, n * omega) - l);
            let down = c64::from_polar(1.0, -theta) / (c64::new(0.0, -n * omega) - l);
            *z = match self.member[k] {
                Member::Axisymmetric => -p / l,
                Member::Cos => p * (up + down) * 0.5,
                Member::Sin => p * (up - down) / c64::new(0.0, 2.0),
            };
        }
    }

    /// Velocity of each member's modal coordinate, q' = 2 Re(lambda psi0 z) (the force term
    /// 2 Re(psi0^2) g F vanishes: psi0^2 is imaginary), in sqrt(kg) m/s, written to `out`.
    pub(crate) fn modal_velocity(&self, z: &[c64], out: &mut [f64]) {
        for (k, o) in out.iter_mut().enumerate() {
            *o = 2.0 * (self.lambda[k] * self.psi0[k] * z[k]).re;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interaction::exponential::StepCoefficients;

    fn one(n: u32, f: f64, zeta: f64, u: f64) -> WheelModes {
        WheelModes::new(
            &[ContactMode {
                frequency_hz: f,
                damping_ratio: zeta,
                nodal_diameters: n,
                contact_radial_per_sqrt_kg: u,
            }],
            0.46,
        )
        .unwrap()
    }

    #[test]
    fn complex_form_is_the_oscillator_receptance() {
        // 2 Re-sum of psi0^2 / (i w - lambda) over the pair = U^2 / (w_j^2 - w^2 + 2 i zeta w_j w).
        let m = one(0, 500.0, 0.01, 0.2);
        let (l, p) = (m.lambda[0], m.psi0[0]);
        let wj = 2.0 * std::f64::consts::PI * 500.0;
        for f in [10.0, 300.0, 499.0, 700.0, 5000.0] {
            let w = 2.0 * std::f64::consts::PI * f;
            let iw = c64::new(0.0, w);
            let pair = p * p / (iw - l) + (p * p).conj() / (iw - l.conj());
            let exact = c64::new(0.04, 0.0) / c64::new(wj * wj - w * w, 2.0 * 0.01 * wj * w);
            assert!((pair - exact).norm() < 1e-12 * exact.norm(), "{f} Hz");
        }
    }

    #[test]
    fn steady_state_is_periodic_under_the_exponential_integrator() {
        // Advance the steady state of a cos member with the force held constant: after one
        // step it must equal the steady state at the new angle (to the integrator's O(h^2)
        // error in the slowly turning participation).
        let m = one(3, 800.0, 1e-4, 0.05);
        let (v, h, f0) = (20.0, 2e-5, 33e3);
        let c = StepCoefficients::new(m.lambda[0], h);
        let (mut z0, mut z1) = ([c64::new(0.0, 0.0)], [c64::new(0.0, 0.0)]);
        let (mut p0, mut p1) = ([c64::new(0.0, 0.0)], [c64::new(0.0, 0.0)]);
        let arc0 = 0.3;
        let arc1 = arc0 + v * h;
        m.steady_state(arc0, v, f0, &mut z0);
        m.steady_state(arc1, v, f0, &mut z1);
        m.participation(arc0, &mut Vec::new(), &mut p0);
        m.participation(arc1, &mut Vec::new(), &mut p1);
        let stepped = c.decay * z0[0] + (c.e0 - c.e1) * p0[0] * f0 + c.e1 * p1[0] * f0;
        let q = |z: c64| 2.0 * (m.psi0[0] * z).re;
        let scale = 0.05 * 0.05 * f0 / (2.0 * std::f64::consts::PI * 800.0f64).powi(2);
        assert!((q(stepped) - q(z1[0])).abs() < 1e-6 * scale);
        // Omega = 0 reduces to the static deflection U^2 g F / omega^2.
        m.steady_state(arc0, 0.0, f0, &mut z0);
        let g = (3.0 * arc0 / 0.46).cos();
        assert!((q(z0[0]) * g - scale * g * g).abs() < 1e-9 * scale);
    }

    #[test]
    fn the_turning_wheel_splits_each_peak_by_n_omega() {
        // n = 2 at 400 Hz, zeta 1e-4, at 20 m/s on R = 0.46 m: Omega = 43.5 rad/s, the peaks at
        // 400 Hz -+ 2 Omega / 2 pi = 400 -+ 13.8 Hz, each half the standing mode's height.
        let m = one(2, 400.0, 1e-4, 0.1);
        let split = 2.0 * 20.0 / 0.46 / (2.0 * std::f64::consts::PI);
        let still = m.receptance_m_per_n(400.0, 0.0).norm();
        for f in [400.0 - split, 400.0 + split] {
            let a = m.receptance_m_per_n(f, 20.0).norm();
            assert!(
                (a / (0.5 * still) - 1.0).abs() < 0.01,
                "{f} Hz: {a} vs {still}"
            );
        }
        assert!(m.receptance_m_per_n(400.0, 20.0).norm() < 0.01 * still);
        // Far below resonance the receptance is the undamped mean of the two shifted static
        // compliances, U^2/2 [1/(w_j^2 - (w - n Omega)^2) + 1/(w_j^2 - (w + n Omega)^2)]; the
        // damping changes its real part only at order zeta^2 (1e-8).
        let wj = 2.0 * std::f64::consts::PI * 400.0;
        let w = 2.0 * std::f64::consts::PI;
        let n_omega = 2.0 * 20.0 / 0.46;
        let expected = 0.5
            * 0.01
            * (1.0 / (wj * wj - (w - n_omega).powi(2)) + 1.0 / (wj * wj - (w + n_omega).powi(2)));
        let stat = m.receptance_m_per_n(1.0, 20.0).re;
        assert!((stat / expected - 1.0).abs() < 1e-6, "{stat} vs {expected}");
        // ... which differs from the standing wheel's U^2 / w_j^2 by (n Omega / w_j)^2 ~ 1.2e-3.
        assert!((stat / (0.01 / (wj * wj)) - 1.0).abs() > 1e-3);
    }

    #[test]
    fn participation_from_powers_is_the_cos_and_sin_of_the_angle() {
        // Orders 0..=40, each with both members; arcs over the whole circumference.
        let modes: Vec<ContactMode> = (0..=40)
            .map(|n| ContactMode {
                frequency_hz: 300.0 + 50.0 * n as f64,
                damping_ratio: 1e-3,
                nodal_diameters: n,
                contact_radial_per_sqrt_kg: 0.1,
            })
            .collect();
        let m = WheelModes::new(&modes, 0.46).unwrap();
        let mut out = vec![c64::new(0.0, 0.0); m.n_states()];
        let mut turns = Vec::new();
        let mut worst: f64 = 0.0;
        for i in 0..997 {
            let arc = 2.0 * std::f64::consts::PI * 0.46 * i as f64 / 997.0;
            m.participation(arc, &mut turns, &mut out);
            for (k, o) in out.iter().enumerate() {
                let angle = m.order[k] as f64 * arc / 0.46;
                let g = match m.member[k] {
                    Member::Axisymmetric => 1.0,
                    Member::Cos => angle.cos(),
                    Member::Sin => angle.sin(),
                };
                worst = worst.max((o - m.psi0[k] * g).norm() / m.psi0[k].norm());
            }
        }
        // About n eps from the powers and n theta eps from the direct angle's rounding: at
        // most (40 + 40 * 2 pi) eps = 6.4e-14 at n = 40 (measured: 4.4e-14).
        assert!(
            worst < 1e-13,
            "largest difference {worst:e} of the unit amplitude"
        );
        assert_eq!(turns.len(), 41);
    }

    #[test]
    fn torsional_modes_are_left_out_and_bad_values_refused() {
        let m = one(0, 900.0, 1e-3, 0.0);
        assert!(m.is_empty());
        assert_eq!(one(2, 400.0, 1e-4, 0.1).n_states(), 2);
        let bad = WheelModes::new(
            &[ContactMode {
                frequency_hz: -1.0,
                damping_ratio: 0.0,
                nodal_diameters: 2,
                contact_radial_per_sqrt_kg: 0.1,
            }],
            0.46,
        );
        assert!(bad.unwrap_err().to_string().contains("frequency -1 Hz"));
    }
}
