//! The modal time loop against an independent reference: a one-degree-of-freedom "track"
//! (mass–spring–damper under the contact point) whose complex modes are known in closed form,
//! integrated together with the wheel and a Hertz spring by a fine classical Runge–Kutta
//! scheme in physical coordinates.

use super::contact_law::ContactLaw;
use super::coupling::LawPoint;
use super::modal_loop::{ModalTrack, PointWeights, RailPath, simulate, simulate_rigid_wheel};
use super::wheel::Wheel;
use super::wheel_modes::WheelModes;
use super::{InteractionError, eq14_force_n};
use crate::Scenario;
use crate::kinematics::RunLayout;
use faer::c64;

const C_H: f64 = 9.41e10;
const M_R: f64 = 120.0;
const K_R: f64 = 1.5e8;
const C_R: f64 = 3.0e4;
const DEPTH: f64 = 0.25e-3;
const LENGTH: f64 = 0.04;

/// Gap of a rounded dip of DEPTH over LENGTH centred on arc 1.0 m.
fn gap(s: f64) -> f64 {
    let u = s - 1.0;
    if u.abs() < 0.5 * LENGTH {
        0.5 * DEPTH * (1.0 + (2.0 * std::f64::consts::PI * u / LENGTH).cos())
    } else {
        0.0
    }
}

/// A Hertz spring F = c_h max(0, delta - gap(s))^1.5 over a gap function of the wheel arc.
struct GapLaw {
    c_h: f64,
    gap: Box<dyn Fn(f64) -> f64>,
    gap_m: f64,
}

impl GapLaw {
    fn new(c_h: f64, gap: impl Fn(f64) -> f64 + 'static) -> Self {
        Self {
            c_h,
            gap: Box::new(gap),
            gap_m: 0.0,
        }
    }
}

impl ContactLaw for GapLaw {
    fn name(&self) -> &'static str {
        "hertz"
    }
    fn set_wheel_arc(&mut self, s_c_m: f64) -> Result<(), InteractionError> {
        self.gap_m = (self.gap)(s_c_m);
        Ok(())
    }
    fn evaluate(&mut self, approach_m: f64) -> Result<LawPoint, InteractionError> {
        let d = approach_m - self.gap_m;
        Ok(if d > 0.0 {
            LawPoint {
                force_n: self.c_h * d.powf(1.5),
                stiffness_n_per_m: 1.5 * self.c_h * d.sqrt(),
            }
        } else {
            LawPoint {
                force_n: 0.0,
                stiffness_n_per_m: 0.0,
            }
        })
    }
}

struct OnePoint;

impl RailPath for OnePoint {
    fn point(&self, _x_m: f64) -> PointWeights {
        PointWeights {
            dofs: [0; 4],
            weights: [1.0, 0.0, 0.0, 0.0],
        }
    }
    fn local_flexibility_m_per_n(&self, _x_m: f64) -> f64 {
        0.0
    }
}

/// Complex modes of m u'' + c u' + k u = F in the first-order form of paper eq. 2:
/// P = [1; lambda], a = P^T A_T P = c + 2 m lambda, psi = 1/sqrt(a).
fn sdof_modes() -> ModalTrack {
    let disc = c64::new(C_R * C_R - 4.0 * M_R * K_R, 0.0).sqrt();
    let lambda = (c64::new(-C_R, 0.0) + disc) / (2.0 * M_R);
    let a = c64::new(C_R, 0.0) + lambda * (2.0 * M_R);
    let psi = c64::new(1.0, 0.0) / a.sqrt();
    ModalTrack::new(vec![lambda], vec![2.0], vec![psi])
}

fn scenario() -> Scenario {
    let mut s = Scenario::default();
    s.simulation.time_step_s = 1e-5;
    s.simulation.run_in_m = 0.3;
    s.simulation.revolutions = 0.05;
    s
}

/// Reference: RK4 in physical coordinates with a 100 times smaller step.
fn reference(layout: &RunLayout, wheel: &Wheel) -> Vec<(f64, f64)> {
    let f0 = wheel.static_load_n;
    let u_r0 = f0 / K_R;
    let mut y = [u_r0 + (f0 / C_H).powf(2.0 / 3.0), 0.0, u_r0, 0.0];
    let sub = 100;
    let h = layout.time_step_s / sub as f64;
    let force = |t: f64, y: &[f64; 4]| {
        let s = layout.contact_arc_m(layout.start_x_m + layout.speed_m_s * t);
        let d = y[0] - y[2] - gap(s);
        if d > 0.0 { C_H * d.powf(1.5) } else { 0.0 }
    };
    let rhs = |t: f64, y: &[f64; 4]| {
        let f = force(t, y);
        [
            y[1],
            (f0 - f) / wheel.mass_kg,
            y[3],
            (f - C_R * y[3] - K_R * y[2]) / M_R,
        ]
    };
    let mut out = Vec::new();
    for n in 0..layout.steps {
        for j in 0..sub {
            let t = (n * sub + j) as f64 * h;
            let k1 = rhs(t, &y);
            let add = |a: &[f64; 4], k: &[f64; 4], s: f64| std::array::from_fn(|i| a[i] + s * k[i]);
            let k2 = rhs(t + 0.5 * h, &add(&y, &k1, 0.5 * h));
            let k3 = rhs(t + 0.5 * h, &add(&y, &k2, 0.5 * h));
            let k4 = rhs(t + h, &add(&y, &k3, h));
            y = std::array::from_fn(|i| {
                y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        if n + 1 >= layout.window_first_step {
            out.push((layout.time_s(n + 1), force(layout.time_s(n + 1), &y)));
        }
    }
    out
}

const WHEEL: Wheel = Wheel {
    mass_kg: 600.0,
    static_load_n: 33e3,
};

/// The modal loop with the point-track path, the accelerometer at 0, no progress output.
fn run_on(track: &ModalTrack, layout: &RunLayout, law: &mut GapLaw) -> super::History {
    simulate_rigid_wheel(track, &OnePoint, WHEEL, layout, law).unwrap()
}

/// The coupled run on the one-degree-of-freedom track over the dip.
fn sdof_run() -> (super::History, RunLayout) {
    let s = scenario();
    let layout = RunLayout::new(&s.vehicle, &s.simulation, 1.0);
    let hist = run_on(&sdof_modes(), &layout, &mut GapLaw::new(C_H, gap));
    (hist, layout)
}

#[test]
fn modal_loop_matches_runge_kutta_reference() {
    let (hist, layout) = sdof_run();
    let wheel = WHEEL;
    let reference = reference(&layout, &wheel);
    assert_eq!(reference.len(), hist.contact_force_n.len());
    let peak = reference.iter().map(|r| r.1).fold(0.0, f64::max);
    let min = reference.iter().map(|r| r.1).fold(f64::INFINITY, f64::min);
    // The dip must produce a real impact (and a loss of contact) for the test to mean much.
    assert!(
        peak > 1.5 * 33e3 && min == 0.0,
        "peak {peak} N, min {min} N"
    );
    let worst = reference
        .iter()
        .zip(&hist.contact_force_n)
        .map(|(r, f)| (r.1 - f).abs())
        .fold(0.0, f64::max);
    eprintln!("modal loop vs RK4: worst {worst:.1} N of peak {peak:.0} N");
    // Force linear over a 10 us step: the error is O(h^2 F''), measured 2e-4 of the peak;
    // 1e-3 of the peak is a safe bound that a wrong coefficient would exceed many times.
    assert!(
        worst < 1e-3 * peak,
        "worst difference {worst} N of peak {peak} N"
    );
    // Away from the dip the force is the static load (static equilibrium start, no transient).
    assert!((hist.contact_force_n[0] - 33e3).abs() < 1e-6 * 33e3);
}

#[test]
fn eq14_force_agrees_with_contact_law() {
    let (hist, layout) = sdof_run();
    let wheel = WHEEL;
    let eq14 = eq14_force_n(&wheel, &hist, layout.time_step_s);
    let peak = hist.contact_force_n.iter().cloned().fold(0.0, f64::max);
    for (n, f) in hist
        .contact_force_n
        .windows(3)
        .enumerate()
        .map(|(i, w)| (i + 1, w))
    {
        // Away from the contact-loss instants (where F is not smooth) the two readings agree
        // to O(h^2 F''): 0.2 % of the peak.
        if f.iter().all(|v| *v > 0.0) {
            assert!(
                (eq14[n] - f[1]).abs() < 2e-3 * peak,
                "step {n}: eq. 14 {} N vs law {} N",
                eq14[n],
                f[1]
            );
        }
    }
}

const RADIUS: f64 = 0.46;
const FLAT: f64 = 0.05;
const SMOOTHING: f64 = 0.004;

/// Rigid-wheel centre trajectory over a fresh flat of chord FLAT centred on arc 1.0 m
/// (-(L/2 - |x|)^2 / 2R over the flat), as a gap (positive = wheel lower), smoothed by a
/// running mean over SMOOTHING (a contact filter's effect: a finite contact patch makes the
/// entry into the flat gradual).
fn fresh_flat_gap() -> impl Fn(f64) -> f64 + 'static {
    let ds = 1e-4;
    let n = (2.0 / ds) as usize;
    let raw: Vec<f64> = (0..n)
        .map(|i| {
            let x = i as f64 * ds - 1.0;
            if x.abs() < 0.5 * FLAT {
                (0.5 * FLAT - x.abs()).powi(2) / (2.0 * RADIUS)
            } else {
                0.0
            }
        })
        .collect();
    let half = (0.5 * SMOOTHING / ds) as usize;
    let gap: Vec<f64> = (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half).min(n - 1));
            raw[a..=b].iter().sum::<f64>() / (b - a + 1) as f64
        })
        .collect();
    let gap = std::rc::Rc::new(gap);
    move |s: f64| {
        let u = s / ds;
        let i = (u.floor() as usize).min(gap.len() - 2);
        let t = u - i as f64;
        gap[i] * (1.0 - t) + gap[i + 1] * t
    }
}

fn rigid_track_run(speed_m_s: f64) -> (super::History, RunLayout) {
    let mut s = Scenario::default();
    s.vehicle.speed_m_s = speed_m_s;
    s.simulation.time_step_s = 5e-6;
    s.simulation.run_in_m = 0.05;
    s.simulation.revolutions = 0.1 / (2.0 * std::f64::consts::PI * RADIUS);
    let layout = RunLayout::new(&s.vehicle, &s.simulation, 1.0);
    let rigid = ModalTrack::new(vec![], vec![], vec![]);
    // 1e4 times the Hertz constant: the contact resonance (~4 kHz) is then fast compared with
    // the flat's entry, so the wheel follows the trajectory quasi-statically while in contact.
    let hist = run_on(
        &rigid,
        &layout,
        &mut GapLaw::new(1e4 * C_H, fresh_flat_gap()),
    );
    (hist, layout)
}

#[test]
fn rigid_track_loss_of_contact_speed() {
    // Kinematics: over the flat the trajectory curves down at 1/R, so the wheel must accelerate
    // downwards at V^2/R; the preload gives at most F0/M: contact is lost iff V > sqrt(R F0/M).
    let v_c = (RADIUS * 33e3 / 600.0_f64).sqrt();
    assert!((v_c * 3.6 - 18.0).abs() < 0.5, "V_c = {} km/h", v_c * 3.6);
    // Only the entry half of the flat is judged: past the centre the trajectory's kink is an
    // impact, after which a stiff contact may rebound at any speed. Returns (min, mean).
    let entry = |speed: f64| {
        let (hist, layout) = rigid_track_run(speed);
        let lo = layout.impact_x_m - 0.5 * FLAT + SMOOTHING;
        let hi = layout.impact_x_m - SMOOTHING;
        let f: Vec<f64> = hist
            .wheel_position_m
            .iter()
            .zip(&hist.contact_force_n)
            .filter(|(x, _)| **x > lo && **x < hi)
            .map(|(_, f)| *f)
            .collect();
        let min = f.iter().cloned().fold(f64::INFINITY, f64::min);
        (min, f.iter().sum::<f64>() / f.len() as f64)
    };
    // At 0.9 V_c the quasi-static force over the flat's entry is F0 - M V^2/R = 0.19 F0. The
    // undamped contact rings about it (a few kN after the smoothed onset), so the mean is
    // compared (1 % of F0; measured 0.15 %) and the minimum must stay positive.
    let (min, mean) = entry(0.9 * v_c);
    let quasi_static = 33e3 * (1.0 - 0.81);
    eprintln!(
        "0.9 V_c: mean force over the entry {mean:.1} N, quasi-static {quasi_static:.1} N ({:.3} % of F0)",
        100.0 * (mean - quasi_static) / 33e3
    );
    assert!(min > 0.0, "contact lost over the entry at 0.9 V_c");
    assert!(
        (mean - quasi_static).abs() < 0.01 * 33e3,
        "mean force over the entry at 0.9 V_c: {mean} N, quasi-static {quasi_static} N"
    );
    let entry_min = |speed: f64| entry(speed).0;
    assert_eq!(entry_min(1.1 * v_c), 0.0, "no loss of contact at 1.1 V_c");
}

#[test]
fn rigid_track_landing_velocity() {
    // Free flight from the flat's entry: the relative approach velocity at landing is
    // L sqrt(F0 / (M R)) whatever the speed (rigid-wheel kinematics). At 3 V_c the landing is a
    // quarter of the flat length past its centre, clear of the smoothed kink.
    let v_c = (RADIUS * 33e3 / 600.0_f64).sqrt();
    let (hist, layout) = rigid_track_run(3.0 * v_c);
    let flat = fresh_flat_gap();
    let f = &hist.contact_force_n;
    let first_loss = f.iter().position(|v| *v == 0.0).expect("contact is lost");
    let landing = first_loss
        + f[first_loss..]
            .iter()
            .position(|v| *v > 0.0)
            .expect("lands");
    let gap = |n: usize| flat(layout.contact_arc_m(hist.wheel_position_m[n]));
    // delta_eff = u_w - u_r - gap, u_r = 0 on the rigid track; its rate just before landing.
    let d = |n: usize| hist.wheel_displacement_m[n] - gap(n);
    let h = layout.time_step_s;
    let velocity = (d(landing - 1) - d(landing - 3)) / (2.0 * h);
    let expected = FLAT * (33e3 / (600.0 * RADIUS)).sqrt();
    // 3 %: the smoothing delays the lift-off by about SMOOTHING / (2 V) and the rate is a
    // finite difference over two steps before landing.
    assert!(
        (velocity - expected).abs() < 0.03 * expected,
        "landing velocity {velocity} m/s, kinematics {expected} m/s"
    );
}

/// Wheel modes for the flexible-wheel reference: an axisymmetric mode and two modes with
/// nodal diameters, lightly damped, with modal masses of 100–160 kg at the contact.
fn test_wheel_modes() -> Vec<super::ContactMode> {
    [(0, 1200.0, 0.08), (2, 400.0, 0.1), (3, 1000.0, 0.06)]
        .into_iter()
        .map(|(n, f, u)| super::ContactMode {
            frequency_hz: f,
            damping_ratio: 1e-3,
            nodal_diameters: n,
            contact_radial_per_sqrt_kg: u,
        })
        .collect()
}

/// RK4 reference with the wheel's modes in the wheel frame: for each member
/// q'' + 2 zeta w q' + w^2 q = U g(t) F, g = cos / sin(n s_c(t) / R) (1 for n = 0), the
/// wheel's surface at the contact displaced by sum U g q away from the rail; the members start
/// from their steady state under the turning static load (real form).
fn reference_with_modes(
    layout: &RunLayout,
    wheel: &Wheel,
    modes: &[super::ContactMode],
    radius_m: f64,
) -> Vec<(f64, f64)> {
    let f0 = wheel.static_load_n;
    // Members: (U, n, sin?, 2 zeta w, w^2).
    let members: Vec<(f64, f64, bool, f64, f64)> = modes
        .iter()
        .flat_map(|m| {
            let w = 2.0 * std::f64::consts::PI * m.frequency_hz;
            let sins: Vec<bool> = if m.nodal_diameters == 0 {
                vec![false]
            } else {
                vec![false, true]
            };
            sins.into_iter().map(move |sin| {
                (
                    m.contact_radial_per_sqrt_kg,
                    m.nodal_diameters as f64,
                    sin,
                    2.0 * m.damping_ratio * w,
                    w * w,
                )
            })
        })
        .collect();
    let g = |t: f64, n: f64, sin: bool| {
        let a = n * layout.contact_arc_m(layout.start_x_m + layout.speed_m_s * t) / radius_m;
        if n == 0.0 {
            1.0
        } else if sin {
            a.sin()
        } else {
            a.cos()
        }
    };
    let spin = layout.speed_m_s / radius_m;
    let u_r0 = f0 / K_R;
    // y = [u_w, v_w, u_r, v_r, q_1, q_1', ...].
    let mut y = vec![0.0; 4 + 2 * members.len()];
    let mut flex0 = 0.0;
    for (j, &(u, n, sin, c, k)) in members.iter().enumerate() {
        // q = U F0 Re(a e^(i n Omega t) / (k - (n Omega)^2 + i c n Omega)), a = e^(i n theta0)
        // (cos) or -i e^(i n theta0) (sin), at t = 0.
        let theta0 = n * layout.contact_arc_m(layout.start_x_m) / radius_m;
        let a = if sin {
            c64::from_polar(1.0, theta0) * c64::new(0.0, -1.0)
        } else {
            c64::from_polar(1.0, theta0)
        };
        let h = a / c64::new(k - (n * spin).powi(2), c * n * spin);
        y[4 + 2 * j] = u * f0 * h.re;
        y[5 + 2 * j] = u * f0 * (h * c64::new(0.0, n * spin)).re;
        flex0 += u * g(0.0, n, sin) * y[4 + 2 * j];
    }
    y[0] = u_r0 + flex0 + (f0 / C_H).powf(2.0 / 3.0);
    y[2] = u_r0;
    let force = |t: f64, y: &[f64]| {
        let s = layout.contact_arc_m(layout.start_x_m + layout.speed_m_s * t);
        let flex: f64 = members
            .iter()
            .enumerate()
            .map(|(j, &(u, n, sin, _, _))| u * g(t, n, sin) * y[4 + 2 * j])
            .sum();
        let d = y[0] - y[2] - flex - gap(s);
        if d > 0.0 { C_H * d.powf(1.5) } else { 0.0 }
    };
    let rhs = |t: f64, y: &[f64]| -> Vec<f64> {
        let f = force(t, y);
        let mut d = vec![
            y[1],
            (f0 - f) / wheel.mass_kg,
            y[3],
            (f - C_R * y[3] - K_R * y[2]) / M_R,
        ];
        for (j, &(u, n, sin, c, k)) in members.iter().enumerate() {
            let (q, qd) = (y[4 + 2 * j], y[5 + 2 * j]);
            d.push(qd);
            d.push(u * g(t, n, sin) * f - c * qd - k * q);
        }
        d
    };
    let sub = 100;
    let h = layout.time_step_s / sub as f64;
    let add = |a: &[f64], k: &[f64], s: f64| -> Vec<f64> {
        a.iter().zip(k).map(|(x, d)| x + s * d).collect()
    };
    let mut out = Vec::new();
    for n in 0..layout.steps {
        for j in 0..sub {
            let t = (n * sub + j) as f64 * h;
            let k1 = rhs(t, &y);
            let k2 = rhs(t + 0.5 * h, &add(&y, &k1, 0.5 * h));
            let k3 = rhs(t + 0.5 * h, &add(&y, &k2, 0.5 * h));
            let k4 = rhs(t + h, &add(&y, &k3, h));
            for i in 0..y.len() {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        if n + 1 >= layout.window_first_step {
            out.push((layout.time_s(n + 1), force(layout.time_s(n + 1), &y)));
        }
    }
    out
}

#[test]
fn flexible_wheel_loop_matches_runge_kutta_reference() {
    let s = scenario();
    let layout = RunLayout::new(&s.vehicle, &s.simulation, 1.0);
    let modes = test_wheel_modes();
    let states = WheelModes::new(&modes, RADIUS).unwrap();
    assert_eq!(states.n_states(), 5);
    let hist = simulate(
        &sdof_modes(),
        &OnePoint,
        WHEEL,
        &states,
        &layout,
        0.0,
        &mut GapLaw::new(C_H, gap),
        &mut |_| {},
        None,
    )
    .unwrap();
    let reference = reference_with_modes(&layout, &WHEEL, &modes, RADIUS);
    let rigid = sdof_run().0;
    let peak = reference.iter().map(|r| r.1).fold(0.0, f64::max);
    let worst = reference
        .iter()
        .zip(&hist.contact_force_n)
        .map(|(r, f)| (r.1 - f).abs())
        .fold(0.0, f64::max);
    // The wheel's modes must change the force for the comparison to mean much.
    let change = rigid
        .contact_force_n
        .iter()
        .zip(&hist.contact_force_n)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "flexible wheel vs RK4: worst {worst:.1} N of peak {peak:.0} N; the modes change the \
         force by up to {change:.0} N"
    );
    assert!(
        change > 0.02 * peak,
        "modes change the force by {change} N only"
    );
    // As for the rigid wheel: O(h^2 F'') error, 1e-3 of the peak.
    assert!(worst < 1e-3 * peak, "worst {worst} N of peak {peak} N");
    // Steady-state start: the force before the dip is the static load.
    assert!((hist.contact_force_n[0] - 33e3).abs() < 1e-6 * 33e3);
    assert_eq!(hist.wheel_modal_velocity.len(), 5);
    assert_eq!(hist.wheel_deflection_m.len(), hist.time_s.len());
}

#[test]
fn stiff_wheel_modes_give_the_rigid_wheel() {
    // Modes pushed to 100 kHz and above: the force is the rigid wheel's within 0.05 %.
    let s = scenario();
    let layout = RunLayout::new(&s.vehicle, &s.simulation, 1.0);
    let modes: Vec<_> = test_wheel_modes()
        .into_iter()
        .map(|m| super::ContactMode {
            frequency_hz: m.frequency_hz * 250.0,
            ..m
        })
        .collect();
    let states = WheelModes::new(&modes, RADIUS).unwrap();
    let hist = simulate(
        &sdof_modes(),
        &OnePoint,
        WHEEL,
        &states,
        &layout,
        0.0,
        &mut GapLaw::new(C_H, gap),
        &mut |_| {},
        None,
    )
    .unwrap();
    let rigid = sdof_run().0;
    let peak = rigid.contact_force_n.iter().cloned().fold(0.0, f64::max);
    let worst = rigid
        .contact_force_n
        .iter()
        .zip(&hist.contact_force_n)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 5e-4 * peak, "worst {worst} N of peak {peak} N");
}

#[test]
fn a_set_cancel_flag_stops_the_loop() {
    let s = scenario();
    let layout = RunLayout::new(&s.vehicle, &s.simulation, 1.0);
    let flag = std::sync::atomic::AtomicBool::new(false);
    let mut calls = 0;
    let r = simulate(
        &sdof_modes(),
        &OnePoint,
        WHEEL,
        &WheelModes::rigid(),
        &layout,
        0.0,
        &mut GapLaw::new(C_H, gap),
        &mut |n| {
            calls += 1;
            if n == 10 {
                flag.store(true, std::sync::atomic::Ordering::Relaxed);
            }
        },
        Some(&flag),
    );
    assert!(matches!(r, Err(InteractionError::Cancelled { step: 10 })));
    assert_eq!(calls, 10);
}
