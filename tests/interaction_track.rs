//! The modal time loop on the FE track against direct Newmark integration of the same FE
//! equations (no modes), with a Hertz spring over a rounded dip.

use railimpact::Scenario;
use railimpact::geometry::RoughnessLine;
use railimpact::interaction::laws::HertzLaw;
use railimpact::interaction::{TrackPath, modal_loop, modal_track, newmark};
use railimpact::kinematics::RunLayout;
use railimpact::simulation::{hertz_contact, track_spec, wheel};
use railimpact::track::{ModalBasis, TrackModel};
use std::sync::OnceLock;
use std::time::Instant;

/// The default track and its modal basis, computed once for all tests of this file.
fn default_track() -> &'static (TrackModel, ModalBasis) {
    static TRACK: OnceLock<(TrackModel, ModalBasis)> = OnceLock::new();
    TRACK.get_or_init(|| {
        let s = Scenario::default();
        let track = TrackModel::new(&track_spec(&s)).unwrap();
        let basis = ModalBasis::compute(&track, s.modes.max_frequency_hz).unwrap();
        (track, basis)
    })
}

/// A rounded dip `depth_m` deep and 40 mm long at arc 1.0 m, as the Hertz model's
/// equivalent-roughness line (r = -gap, sampled every 0.25 mm round the wheel).
fn dip(s: &Scenario, depth_m: f64) -> RoughnessLine {
    let circumference = 2.0 * std::f64::consts::PI * s.vehicle.wheel_radius_m;
    let n = (circumference / 0.25e-3).ceil() as usize;
    let r = (0..n)
        .map(|i| {
            let u = i as f64 * circumference / n as f64 - 1.0;
            if u.abs() < 0.02 {
                -0.5 * depth_m * (1.0 + (2.0 * std::f64::consts::PI * u / 0.04).cos())
            } else {
                0.0
            }
        })
        .collect();
    RoughnessLine::new(circumference, r)
}

/// The residual flexibility of the default track along the wheel's path of `layout`, with
/// 0.1 m to spare either side.
fn path_along(layout: &RunLayout) -> TrackPath<'static> {
    let (track, basis) = default_track();
    TrackPath::new(
        track,
        basis,
        layout.start_x_m - 0.1,
        layout.window_end_x_m + 0.1,
    )
}

/// The Hertz law of the default scenario over `line`.
fn hertz<'a>(s: &Scenario, line: &'a RoughnessLine) -> HertzLaw<'a> {
    HertzLaw::new(hertz_contact(s).unwrap(), line)
}

/// The modal loop with the paper's rigid wheel, the accelerometer at x = 0, no progress
/// report and no cancellation.
fn rigid_wheel_run(
    modal: &railimpact::interaction::ModalTrack,
    path: &TrackPath,
    wheel: railimpact::interaction::Wheel,
    layout: &RunLayout,
    law: &mut HertzLaw,
) -> railimpact::interaction::History {
    modal_loop::simulate_rigid_wheel(modal, path, wheel, layout, law).unwrap()
}

#[test]
fn modal_and_newmark_agree_on_fe_track() {
    let mut s = Scenario::default();
    s.simulation.revolutions = 0.4;
    s.simulation.run_in_m = 0.3;
    let t = Instant::now();
    let (track, basis) = default_track();
    let t_modes = t.elapsed();
    let layout = RunLayout::new(&s.vehicle, &s.simulation, 1.0);
    let wheel = wheel(&s);
    let t = Instant::now();
    let modal = modal_track(basis);
    let path = path_along(&layout);
    let t_path = t.elapsed();
    let t = Instant::now();
    let hm = rigid_wheel_run(
        &modal,
        &path,
        wheel,
        &layout,
        &mut hertz(&s, &dip(&s, 0.3e-3)),
    );
    let t_modal = t.elapsed();
    let t = Instant::now();
    let hn = newmark::simulate(
        track,
        wheel,
        &[],
        s.vehicle.wheel_radius_m,
        &layout,
        0.0,
        &mut hertz(&s, &dip(&s, 0.3e-3)),
    )
    .unwrap();
    let t_newmark = t.elapsed();
    eprintln!(
        "dofs {} modes {} (stored {}), track + modes {t_modes:?}, path {t_path:?}, modal {t_modal:?} ({} steps), newmark {t_newmark:?}",
        track.n_dof(),
        basis.n_modes(),
        modal.n_modes(),
        layout.steps
    );
    let peak = hn.contact_force_n.iter().cloned().fold(0.0, f64::max);
    let worst = hm
        .contact_force_n
        .iter()
        .zip(&hn.contact_force_n)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let peak_m = hm.contact_force_n.iter().cloned().fold(0.0, f64::max);
    eprintln!("peak newmark {peak} modal {peak_m} worst diff {worst}");
    assert!(
        peak > 1.3 * s.vehicle.static_load_n,
        "the dip must cause an impact"
    );
    assert!(
        worst < 0.01 * peak,
        "modal vs Newmark: worst difference {worst} N, peak {peak} N"
    );
}

/// Amplitude of the component of `f` at frequency `freq_hz` (single-bin DFT over the samples).
fn amplitude_at(time_s: &[f64], f: &[f64], freq_hz: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * freq_hz;
    let (mut re, mut im) = (0.0, 0.0);
    for (t, v) in time_s.iter().zip(f) {
        re += v * (w * t).cos();
        im -= v * (w * t).sin();
    }
    2.0 * (re * re + im * im).sqrt() / f.len() as f64
}

/// A smooth wheel on the FE track: the mean force over whole sleeper bays is F0 (0.1 %,
/// measured -0.003 %), and the force has no ripple at V / element length (1120 Hz).
///
/// Bound: 50 N (0.15 % of F0), measured 15 N. Without the bubble deflection of the loaded
/// element (docs/physics.md, section 1.1; docs/numerics.md, section 2) the static deflection
/// under the wheel varies by F0 b(1/2) ~ 0.6 um within each 15 mm element, which the contact
/// spring (~1e9 N/m) turns into a ripple of a few hundred newtons (Euler–Bernoulli cubics on
/// these elements leave about 1 % of F0); 50 N catches that and any error in the shape
/// functions while leaving three times the measured value for the small irregularity of the
/// element lengths near the pad edges.
#[test]
fn smooth_wheel_has_no_element_ripple() {
    let s = Scenario::default();
    let (_, basis) = default_track();
    let layout = RunLayout::new(&s.vehicle, &s.simulation, 1.0);
    let wheel = wheel(&s);
    let modal = modal_track(basis);
    let path = path_along(&layout);
    let smooth_line = dip(&s, 0.0);
    let mut smooth = hertz(&s, &smooth_line);
    let h = rigid_wheel_run(&modal, &path, wheel, &layout, &mut smooth);
    let f0 = s.vehicle.static_load_n;
    // Mean over a whole number of sleeper bays.
    let bay_samples =
        (s.support.sleeper_spacing_m / (layout.speed_m_s * layout.time_step_s)).round() as usize;
    let n = (h.contact_force_n.len() / bay_samples) * bay_samples;
    let f = &h.contact_force_n[..n];
    let t = &h.time_s[..n];
    let mean = f.iter().sum::<f64>() / n as f64;
    let sleeper_hz = layout.speed_m_s / s.support.sleeper_spacing_m;
    let element_hz = layout.speed_m_s / s.mesh.element_length_m;
    let sleeper = amplitude_at(t, f, sleeper_hz);
    let element = amplitude_at(t, f, element_hz);
    eprintln!(
        "mean {mean} N ({:+.4} %), sleeper-passing {sleeper_hz:.1} Hz amplitude {sleeper:.1} N, element-passing {element_hz:.0} Hz amplitude {element:.3} N",
        100.0 * (mean / f0 - 1.0)
    );
    assert!(
        (mean - f0).abs() < 1e-3 * f0,
        "mean force {mean} N vs static load {f0} N"
    );
    assert!(element < 50.0, "ripple at V/element length {element} N");
}

#[test]
fn halving_the_time_step_changes_the_peak_force_little() {
    let (_, basis) = default_track();
    let modal = modal_track(basis);
    let peak = |h_s: f64| {
        let mut s = Scenario::default();
        s.simulation.time_step_s = h_s;
        s.simulation.revolutions = 0.2;
        s.simulation.run_in_m = 0.2;
        let layout = RunLayout::new(&s.vehicle, &s.simulation, 1.0);
        let wheel = wheel(&s);
        let path = path_along(&layout);
        let line = dip(&s, 0.3e-3);
        let mut law = hertz(&s, &line);
        let h = rigid_wheel_run(&modal, &path, wheel, &layout, &mut law);
        h.contact_force_n.iter().cloned().fold(0.0, f64::max)
    };
    let h = Scenario::default().simulation.time_step_s;
    let (default, half) = (peak(h), peak(0.5 * h));
    eprintln!("peak force: default h = {h} s: {default} N, h/2: {half} N");
    // The default step must be converged: halving it moves the peak by < 0.5 %.
    assert!(
        (default - half).abs() < 5e-3 * half,
        "h -> h/2: {default} N -> {half} N"
    );
}
