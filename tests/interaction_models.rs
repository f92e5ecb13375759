//! The full simulation pipeline on the default track and flat: the two contact models, the
//! two force readings (contact law, eq. 14), time-step convergence and the independent Newmark
//! integrator.

mod common;

use railimpact::Scenario;
use railimpact::interaction::coupling::LawPoint;
use railimpact::interaction::{ContactLaw, InteractionError, eq14_force_n, newmark};
use railimpact::simulation::wheel;
use railimpact::simulation::{ContactModel, Prepared};

fn peak(f: &[f64]) -> f64 {
    f.iter().cloned().fold(0.0, f64::max)
}

#[test]
fn smooth_wheel_nonhertz_matches_hertz() {
    let mut s = Scenario::default();
    s.wheel_surface.measured_map.clear();
    // A smooth rail too: a rail roughness would be filtered by the non-Hertz patch only.
    s.noise.roughness = "none".into();
    s.noise.baseline = false;
    s.simulation.revolutions = 0.1;
    s.simulation.run_in_m = 0.2;
    let p = Prepared::new(s, &common::modal_cache()).unwrap();
    let h = p
        .simulate(&[ContactModel::Hertz, ContactModel::NonHertz], &|_, _| {})
        .unwrap()
        .0;
    let f0 = p.scenario().vehicle.static_load_n;
    let worst = h[0]
        .contact_force_n
        .iter()
        .zip(&h[1].contact_force_n)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let swing = peak(&h[0].contact_force_n)
        - h[0]
            .contact_force_n
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
    eprintln!(
        "smooth wheel: max |F_nonhertz - F_hertz| = {worst:.2} N, Hertz force swing {swing:.1} N"
    );
    // On a 0.5 mm grid the non-Hertz force at a given approach is within ~0.5 % of Hertz; in
    // the loop that changes only the contact stiffness, so the force histories (both near F0,
    // varying by ~200 N with the sleeper passing) differ by about 0.5 % of that swing
    // (measured 0.5 N): 2e-4 F0 (6.6 N) bounds it with margin.
    assert!(
        worst < 2e-4 * f0,
        "non-Hertz vs Hertz on a smooth wheel: {worst} N"
    );
}

#[test]
fn eq14_force_agrees_with_contact_law_over_the_flat() {
    let p = Prepared::new(Scenario::default(), &common::modal_cache()).unwrap();
    let h = &p.simulate(&[ContactModel::Hertz], &|_, _| {}).unwrap().0[0];
    let s = p.scenario();
    let wheel = wheel(s);
    let eq14 = eq14_force_n(&wheel, h, p.layout().time_step_s);
    let f = &h.contact_force_n;
    let fmax = peak(f);
    assert!(
        fmax > 2.0 * s.vehicle.static_load_n,
        "the default flat must cause an impact"
    );
    let mut worst: f64 = 0.0;
    for n in 1..f.len() - 1 {
        if f[n - 1] > 0.0 && f[n] > 0.0 && f[n + 1] > 0.0 {
            // The wheel is integrated exactly with the force linear over each step, so the
            // second difference of its displacement is M^-1 (F0 - (F_(n-1) + 4 F_n + F_(n+1))/6):
            // eq. 14 must return that weighted force to rounding (1e-9 of the peak: the second
            // difference of displacements ~5e-4 m loses ~1e-12 m to rounding).
            let weighted = (f[n - 1] + 4.0 * f[n] + f[n + 1]) / 6.0;
            assert!(
                (eq14[n] - weighted).abs() < 1e-6 * fmax,
                "step {n}: {} vs {weighted}",
                eq14[n]
            );
            worst = worst.max((eq14[n] - f[n]).abs());
        }
    }
    eprintln!("eq. 14 vs contact law: worst {worst:.1} N of peak {fmax:.0} N");
    // And the two readings agree to O(h^2 F''): 0.5 % of the peak.
    assert!(worst < 5e-3 * fmax);
}

#[test]
fn default_flat_impact_converges_in_time_step() {
    let run = |h_s: f64| {
        let mut s = Scenario::default();
        s.simulation.time_step_s = h_s;
        let p = Prepared::new(s, &common::modal_cache()).unwrap();
        peak(&p.simulate(&[ContactModel::Hertz], &|_, _| {}).unwrap().0[0].contact_force_n)
    };
    let h = Scenario::default().simulation.time_step_s;
    let (default, half) = (run(h), run(0.5 * h));
    eprintln!("Hertz peak force: default h = {h} s: {default:.1} N, h/2: {half:.1} N");
    assert!(
        (default - half).abs() < 5e-3 * half,
        "{default} N vs {half} N"
    );
}

#[test]
fn newmark_reproduces_modal_run_over_the_flat() {
    // The rigid wheel of the paper (the flexible wheel's check is below).
    let mut s = Scenario::default();
    s.wheel.model = railimpact::scenario::WheelModelKind::Rigid;
    let p = Prepared::new(s, &common::modal_cache()).unwrap();
    let modal = p
        .simulate(&[ContactModel::Hertz], &|_, _| {})
        .unwrap()
        .0
        .remove(0);
    let s = p.scenario();
    let wheel = wheel(s);
    // The same law as the modal run's (the scenario's rail roughness included).
    let mut law = p.law(ContactModel::Hertz).unwrap();
    let direct = newmark::simulate(
        p.track(),
        wheel,
        &[],
        s.vehicle.wheel_radius_m,
        p.layout(),
        0.0,
        law.as_mut(),
    )
    .unwrap();
    let fmax = peak(&direct.contact_force_n);
    let worst = modal
        .contact_force_n
        .iter()
        .zip(&direct.contact_force_n)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!("modal vs Newmark: worst {worst:.1} N of peak {fmax:.0} N");
    // Modal truncation (static residual for the dropped modes) and Newmark's period error
    // (~(omega h)^2/12, 0.3 % at 5 kHz) both stay well inside 1 % of the peak.
    assert!(
        worst < 0.01 * fmax,
        "modal vs Newmark: {worst} N of {fmax} N"
    );
}

#[test]
fn nonhertz_runs_over_a_fresh_flat() {
    // A fresh flat's edges are kinks: at entry and landing the contact shrinks to a few
    // elements, which must not stop the solver (a regression test). At 60.5 km/h, far above the
    // rigid-track loss-of-contact speed (~18 km/h for a 50 mm flat), both models lose contact
    // and land with an impact.
    let s = common::fresh_flat_scenario(0.05, 0.1);
    let p = Prepared::new(s, &common::modal_cache()).unwrap();
    let h = p
        .simulate(&[ContactModel::Hertz, ContactModel::NonHertz], &|_, _| {})
        .unwrap()
        .0;
    let f0 = p.scenario().vehicle.static_load_n;
    for hist in &h {
        let f = &hist.contact_force_n;
        let min = f.iter().cloned().fold(f64::INFINITY, f64::min);
        assert_eq!(min, 0.0, "{}: no loss of contact", hist.model);
        assert!(peak(f) > 2.0 * f0, "{}: peak {} N", hist.model, peak(f));
    }
    // The edges are kinks of h: the non-Hertz solves repeat on a refined lattice while an
    // edge is in contact with a kink ratio r = s dx / d above 0.2, from the wheel pivoting
    // onto the leading edge to the patch leaving the trailing one after landing (measured
    // 120 steps of 1158; 135 with every edge contact refined), and nowhere else; the Hertz
    // law has no lattice.
    assert_eq!(h[0].refined_solves, 0);
    let refined = h[1].refined_solves;
    eprintln!("refined solves {refined} of {} steps", h[1].steps);
    assert!(
        refined > 0 && 5 * refined < h[1].steps,
        "{refined} of {}",
        h[1].steps
    );
}

/// A law's evaluations only: its steps are closed by the default scalar iteration on
/// `evaluate` instead of the law's own `close`.
struct ScalarIteration<'a>(Box<dyn ContactLaw + 'a>);

impl ContactLaw for ScalarIteration<'_> {
    fn name(&self) -> &'static str {
        self.0.name()
    }
    fn set_wheel_position(&mut self, x_m: f64) -> Result<(), InteractionError> {
        self.0.set_wheel_position(x_m)
    }
    fn set_wheel_arc(&mut self, s_c_m: f64) -> Result<(), InteractionError> {
        self.0.set_wheel_arc(s_c_m)
    }
    fn evaluate(&mut self, approach_m: f64) -> Result<LawPoint, InteractionError> {
        self.0.evaluate(approach_m)
    }
}

#[test]
fn series_coupled_nonhertz_step_matches_scalar_iteration() {
    // The non-Hertz law closes each step with one contact solve in series with the
    // wheel/track compliance; the scalar iteration solves the same equation F = f(delta_pred -
    // c F) by Newton on approach-prescribed solves. Over the default flat's impact (loss of
    // contact and landing included) the two force histories must agree.
    let mut s = Scenario::default();
    s.simulation.revolutions = 0.1;
    s.simulation.run_in_m = 0.1;
    let p = Prepared::new(s, &common::modal_cache()).unwrap();
    let path = p.track_path();
    let mut series = p.law(ContactModel::NonHertz).unwrap();
    let a = p
        .run_law(&path, series.as_mut(), &mut |_| {}, None)
        .unwrap();
    let mut scalar = ScalarIteration(p.law(ContactModel::NonHertz).unwrap());
    let b = p.run_law(&path, &mut scalar, &mut |_| {}, None).unwrap();
    let f0 = p.scenario().vehicle.static_load_n;
    let fmax = peak(&a.contact_force_n);
    assert!(fmax > 2.0 * f0, "the window must hold the impact: {fmax} N");
    assert_eq!(a.law_evaluations, a.steps, "one solve per step");
    // The default worn flat is curvature-processed: no kink for the refinement at 0.5 mm.
    assert_eq!(a.refined_solves, 0, "refined solves on the default map");
    let worst = a
        .contact_force_n
        .iter()
        .zip(&b.contact_force_n)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "series vs scalar coupling: worst {worst:.3} N of peak {fmax:.0} N; evaluations per step {:.2} vs {:.2}",
        a.law_evaluations as f64 / a.steps as f64,
        b.law_evaluations as f64 / b.steps as f64
    );
    // Both solve the same equation: each to the CG tolerance (1e-5: moves the force by up to
    // ~1e-5 of the peak, measured 1.9 N against 1e-6) and the scalar iteration also to
    // 1e-5 F0 (0.33 N); 3e-5 of the peak (4.3 N) bounds the sum, 5 times below the time-step
    // error (halving the step: 1.5e-4 of the peak). Measured 1.6 N.
    assert!(worst < 3e-5 * fmax, "{worst} N");
}

/// The default scenario (flexible wheel) with a fresh 50 mm flat, a short window and a
/// quarter of the default time step ([`STEP_FRACTION`]).
fn fresh_flat_flexible() -> Prepared {
    let mut s = common::fresh_flat_scenario(0.05, 0.15);
    s.simulation.time_step_s *= STEP_FRACTION;
    Prepared::new(s, &common::modal_cache()).unwrap()
}

/// Time step of the flexible-wheel check as a fraction of the default 20 us: Newmark's period
/// error (omega h)^2 / 12 reaches 13 % at the wheel's 10 kHz modes at the default step (the
/// modal loop's exponential integrator has none), and the worst force difference, measured,
/// falls from 1.2 % of the peak at h to 0.63 % at h/2 and 0.22 % at h/4, towards the modal
/// loop's answer.
const STEP_FRACTION: f64 = 0.25;

#[test]
fn newmark_with_the_wheels_modes_reproduces_the_coupled_loop_on_a_fresh_flat() {
    // The coupled loop (exponential integrator, complex modes of track and wheel, the wheel's
    // participation turning with it) against the independent Newmark integration of the FE
    // track with the wheel's modes as real oscillators, on a fresh flat: within 1 % of the
    // peak force, as the rigid wheel's check.
    let p = fresh_flat_flexible();
    let modes = p.wheel_modes().modes().to_vec();
    assert!(modes.len() > 30, "{} wheel modes", modes.len());
    let modal = p
        .simulate(&[ContactModel::Hertz], &|_, _| {})
        .unwrap()
        .0
        .remove(0);
    let s = p.scenario();
    let mut law = p.law(ContactModel::Hertz).unwrap();
    let direct = newmark::simulate(
        p.track(),
        wheel(s),
        &modes,
        s.vehicle.wheel_radius_m,
        p.layout(),
        s.simulation.accelerometer_position_m,
        law.as_mut(),
    )
    .unwrap();
    let fmax = peak(&direct.contact_force_n);
    let worst = modal
        .contact_force_n
        .iter()
        .zip(&direct.contact_force_n)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let peak_difference = (peak(&modal.contact_force_n) - fmax).abs();
    eprintln!(
        "flexible wheel, modal vs Newmark: worst {worst:.1} N, peak {:.0} vs {fmax:.0} N",
        peak(&modal.contact_force_n)
    );
    assert!(fmax > 2.0 * s.vehicle.static_load_n, "no impact: {fmax} N");
    assert!(
        peak_difference < 0.01 * fmax,
        "peaks differ by {peak_difference} N"
    );
    assert!(
        worst < 0.01 * fmax,
        "modal vs Newmark: {worst} N of {fmax} N"
    );
    // The wheel's deflection at the contact, read by both.
    let dmax = direct
        .wheel_deflection_m
        .iter()
        .fold(0.0f64, |a, b| a.max(b.abs()));
    let dworst = modal
        .wheel_deflection_m
        .iter()
        .zip(&direct.wheel_deflection_m)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        dworst < 0.02 * dmax,
        "wheel deflection: {dworst} m of {dmax} m"
    );
}

#[test]
fn a_flexible_wheel_with_stiff_modes_is_the_rigid_wheel() {
    // Every mode pushed above 100 kHz: the force is the rigid wheel's within 0.05 % of the
    // peak (their static compliance U^2 / omega^2 falls by the square of the factor).
    let p = fresh_flat_flexible();
    let modes = p.wheel_modes().modes();
    let lowest = modes
        .iter()
        .map(|m| m.frequency_hz)
        .fold(f64::INFINITY, f64::min);
    let factor = 1e5 / lowest;
    let stiff: Vec<_> = modes
        .iter()
        .map(|m| railimpact::interaction::ContactMode {
            frequency_hz: m.frequency_hz * factor,
            ..*m
        })
        .collect();
    let s = p.scenario();
    let run = |wm: &railimpact::interaction::WheelModes| {
        let mut law = p.law(ContactModel::Hertz).unwrap();
        railimpact::interaction::modal_loop::simulate(
            p.track_stage().modal(),
            &p.track_path(),
            wheel(s),
            wm,
            p.layout(),
            s.simulation.accelerometer_position_m,
            law.as_mut(),
            &mut |_| {},
            None,
        )
        .unwrap()
    };
    let rigid = run(&railimpact::interaction::WheelModes::rigid());
    let flexible =
        run(&railimpact::interaction::WheelModes::new(&stiff, s.vehicle.wheel_radius_m).unwrap());
    let soft = run(p.wheel_modes());
    let fmax = peak(&rigid.contact_force_n);
    let worst = |h: &railimpact::interaction::History| {
        rigid
            .contact_force_n
            .iter()
            .zip(&h.contact_force_n)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    eprintln!(
        "stiff modes: {:.2} N, the generic wheel's: {:.0} N of a rigid peak {fmax:.0} N",
        worst(&flexible),
        worst(&soft)
    );
    assert!(worst(&flexible) < 5e-4 * fmax, "{} N", worst(&flexible));
    // The real wheel's modes do change the force (the check could not pass by accident).
    assert!(worst(&soft) > 0.01 * fmax);
}

/// The Hertz model over a fresh 50 mm flat at 60.5 km/h against closed-form bounds for a rigid
/// wheel of mass M under the preload F0 (free fall a = F0 / M once the contact is lost):
/// - on a rigid rail the wheel leaves at the leading edge and lands when
///   a t^2 / 2 = d(x(t)), the chord's depth d(x) = (L^2/4 - x^2) / (2 R) at x = -L/2 + V t:
///   t_flight = L V / (R a + V^2), the relative landing velocity v = V L / (2 R);
/// - a mass M landing at v on the Hertz spring F = C_H delta^(3/2) under F0 stops at
///   M v^2 / 2 + F0 delta = (2/5) C_H delta^(5/2), F_max = C_H delta^(3/2) (Johnson, Contact
///   Mechanics, 1985, sec. 11.4, with the preload's work added).
#[test]
fn fresh_flat_flight_and_impact_against_the_rigid_rail_closed_forms() {
    let mut s = common::fresh_flat_scenario(0.05, 0.1);
    s.wheel.model = railimpact::scenario::WheelModelKind::Rigid;
    s.noise.roughness = "none".into();
    s.noise.baseline = false;
    let p = Prepared::new(s, &common::modal_cache()).unwrap();
    let h = p.simulate(&[ContactModel::Hertz], &|_, _| {}).unwrap().0;
    let hist = &h[0];
    let s = p.scenario();
    let (v, r, m, f0) = (
        s.vehicle.speed_m_s,
        s.vehicle.wheel_radius_m,
        s.vehicle.wheel_mass_kg,
        s.vehicle.static_load_n,
    );
    let l = 0.05;
    let a = f0 / m;
    let t_rigid = l * v / (r * a + v * v);
    let v_rigid = v * l / (2.0 * r);
    let dt = p.layout().time_step_s;
    let f = &hist.contact_force_n;
    let off = f.iter().position(|&x| x <= 0.0).expect("loss of contact");
    let on = off + f[off..].iter().position(|&x| x > 0.0).expect("landing");
    let flight = (on - off) as f64 * dt;
    let gap_rate = |n: usize| {
        ((hist.wheel_displacement_m[n] - hist.rail_displacement_m[n])
            - (hist.wheel_displacement_m[n - 1] - hist.rail_displacement_m[n - 1]))
            / dt
    };
    let v_land = gap_rate(on);
    let c_h = railimpact::simulation::hertz_contact(s)
        .unwrap()
        .c_h_n_per_m1_5;
    let hertz_peak = |v: f64| {
        // Bisection on (2/5) C delta^(5/2) - F0 delta - M v^2 / 2 = 0 (increasing past its
        // minimum, which lies below the static approach).
        let g = |d: f64| 0.4 * c_h * d.powf(2.5) - f0 * d - 0.5 * m * v * v;
        let (mut lo, mut hi) = ((f0 / c_h).powf(2.0 / 3.0), 1e-2);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if g(mid) > 0.0 { hi = mid } else { lo = mid }
        }
        c_h * lo.powf(1.5)
    };
    let peak_after = f[on..].iter().copied().fold(0.0, f64::max);
    eprintln!(
        "fresh flat: flight {flight:.6} s (rigid rail {t_rigid:.6} s), landing velocity \
         {v_land:.4} m/s (rigid rail {v_rigid:.4}), peak {peak_after:.0} N; Hertz mass-spring \
         peak at the rigid-rail velocity {:.0} N, at the measured one {:.0} N",
        hertz_peak(v_rigid),
        hertz_peak(v_land)
    );
    // The rail rises as it is unloaded and meets the falling wheel early: the flight and the
    // landing velocity are below the rigid rail's (measured 0.98 ms vs 2.73 ms, 0.15 m/s vs
    // 0.91 m/s), and both are real (a flight of several steps, a closing gap at landing).
    assert!(flight > 10.0 * dt && flight < t_rigid, "flight {flight} s");
    assert!(v_land > 0.0 && v_land < v_rigid, "landing at {v_land} m/s");
    // A rail that yields under the landing wheel takes less force than a rigid foundation
    // under the same mass and velocity (measured 117.8 kN vs 191.0 kN), and the landing
    // is an impact (measured 3.6 F0).
    assert!(peak_after < hertz_peak(v_land), "peak {peak_after} N");
    assert!(peak_after > 2.0 * f0, "peak {peak_after} N");
}
