//! The rail roughness in the contact gap, the rolling-noise baseline and the equivalent
//! roughness (docs/noise.md, section "Roughness").

mod common;

use railimpact::geometry::RailRoughness;
use railimpact::geometry::rail_roughness::RoughnessProfile;
use railimpact::interaction::ContactLaw;
use railimpact::interaction::laws::{HertzLaw, NonHertzLaw};
use railimpact::noise::equivalent_roughness::roughness_bands;
use railimpact::simulation::{ContactModel, Prepared, path_range_m};
use railimpact::simulation::{hertz_contact, nonhertz_solver};
use railimpact::track::receptance::receptance_direct;
use railimpact::{RunOptions, Scenario};
use std::f64::consts::PI;

/// A smooth wheel without rail roughness (the laws get theirs by hand).
fn smooth() -> Scenario {
    let mut s = Scenario::default();
    s.wheel_surface.measured_map = String::new();
    s.noise.roughness = "none".into();
    s.noise.baseline = false;
    s
}

fn constant(start_x_m: f64, r_m: f64) -> RailRoughness {
    RailRoughness {
        start_x_m,
        profile: RoughnessProfile {
            step_m: 1e-3,
            roughness_m: vec![r_m; 64],
            realised_wavelength_m: vec![],
            omitted_wavelength_m: vec![],
        },
    }
}

#[test]
fn a_rail_roughness_closes_the_gap_of_both_laws() {
    // Material r0 standing out of the rail under the whole patch acts as r0 more approach:
    // F(delta) with the roughness = F(delta + r0) without, for both laws.
    let p = Prepared::new(smooth(), &common::modal_cache()).unwrap();
    let s = p.scenario();
    let r0 = 7e-6;
    let rail = constant(-0.01, r0);
    let mut plain = HertzLaw::new(*p.hertz(), p.hertz_input());
    let mut rough = HertzLaw::new(*p.hertz(), p.hertz_input()).with_rail(&rail);
    let solver = || nonhertz_solver(s).unwrap();
    let mut nh_plain = NonHertzLaw::new(solver(), p.geometry(), *p.hertz());
    let mut nh_rough = NonHertzLaw::new(solver(), p.geometry(), *p.hertz()).with_rail(&rail);
    let laws: [(&mut dyn ContactLaw, &mut dyn ContactLaw); 2] =
        [(&mut plain, &mut rough), (&mut nh_plain, &mut nh_rough)];
    for (a, b) in laws {
        for law in [&mut *a, &mut *b] {
            law.set_wheel_position(0.02).unwrap();
            law.set_wheel_arc(0.5).unwrap();
        }
        for d in [40e-6, 80e-6] {
            let with = b.evaluate(d).unwrap().force_n;
            let shifted = a.evaluate(d + r0).unwrap().force_n;
            let without = a.evaluate(d).unwrap().force_n;
            assert!(
                (with / shifted - 1.0).abs() < 1e-3 && with > 1.1 * without,
                "{}: {with} N with the roughness, {shifted} N shifted, {without} N without",
                a.name()
            );
        }
    }
    // Hertz: exactly the constants' law.
    let h = hertz_contact(s).unwrap();
    rough.set_wheel_position(0.0).unwrap();
    assert_eq!(
        rough.evaluate(50e-6).unwrap().force_n,
        h.force_n(50e-6 + r0)
    );
}

#[test]
fn a_sinusoidal_rail_roughness_gives_the_linear_force() {
    // r(x) = A sin(2 pi f0 t(x)) on a smooth wheel, f0 = 16 / T (T the window): the force at
    // f0 is F = A / |alpha_R + alpha_W + alpha_C| (linear theory), alpha_R the direct FE
    // point receptance (mean over the positions of one bay the wheel crosses: the load moves),
    // alpha_W = -1/(M_w omega^2), alpha_C = 1/k_H at the static load. A = 10 um makes a
    // force of ~650 N on the 33 kN preload (2 %), so the Hertz spring's curvature changes the
    // force at f0 by well under 0.1 %; the tolerance, 1 %, covers that, the receptance's
    // variation over the bay (the point value at 1/16 bay gives 0.6 % more) and the run-in
    // transient. Wavelength 0.18 m, 16 times the patch: no contact filter for the non-Hertz
    // model either. Measured: Hertz +0.35 %, non-Hertz -0.14 %.
    let p = Prepared::new(smooth(), &common::modal_cache()).unwrap();
    let s = p.scenario();
    let layout = p.layout();
    let (v, h) = (layout.speed_m_s, layout.time_step_s);
    let n_window = layout.steps - layout.window_first_step + 1;
    let t_window = n_window as f64 * h;
    let f0 = 16.0 / t_window;
    let amplitude = 10e-6;
    let (from, to) = path_range_m(layout);
    let step = v * h;
    let x0 = layout.wheel_x_m(layout.window_first_step);
    let samples = ((to - from) / step).ceil() as usize + 1;
    let rail = RailRoughness {
        start_x_m: from,
        profile: RoughnessProfile {
            step_m: step,
            roughness_m: (0..samples)
                .map(|i| {
                    let x = from + i as f64 * step;
                    amplitude * (2.0 * PI * f0 * (x - x0) / v).sin()
                })
                .collect(),
            realised_wavelength_m: vec![],
            omitted_wavelength_m: vec![],
        },
    };
    let spacing = s.support.sleeper_spacing_m;
    let xs: Vec<f64> = (0..8).map(|i| (i as f64 + 0.5) * spacing / 8.0).collect();
    let alpha_r = receptance_direct(p.track(), xs[0], &[f0]).unwrap()[0];
    let mean_r = xs
        .iter()
        .map(|&x| receptance_direct(p.track(), x, &[f0]).unwrap()[0])
        .fold(faer::c64::new(0.0, 0.0), |a, b| a + b)
        / xs.len() as f64;
    let w = 2.0 * PI * f0;
    let k_h = p.hertz().stiffness_n_per_m(s.vehicle.static_load_n);
    let alpha = mean_r + faer::c64::new(-1.0 / (s.vehicle.wheel_mass_kg * w * w) + 1.0 / k_h, 0.0);
    let expected = amplitude / alpha.norm();
    let path = p.track_path();
    let amplitude_at_f0 = |f: &[f64]| {
        let (mut c, mut q) = (0.0, 0.0);
        for (i, v) in f.iter().enumerate() {
            let ph = 2.0 * PI * f0 * i as f64 * h;
            c += v * ph.cos();
            q += v * ph.sin();
        }
        2.0 * (c * c + q * q).sqrt() / f.len() as f64
    };
    for (law, tolerance) in [
        (
            Box::new(HertzLaw::new(*p.hertz(), p.hertz_input()).with_rail(&rail))
                as Box<dyn ContactLaw>,
            0.01,
        ),
        (
            Box::new(
                NonHertzLaw::new(nonhertz_solver(s).unwrap(), p.geometry(), *p.hertz())
                    .with_rail(&rail),
            ),
            0.01,
        ),
    ] {
        let mut law = law;
        let hist = p.run_law(&path, law.as_mut(), &mut |_| {}, None).unwrap();
        let got = amplitude_at_f0(&hist.contact_force_n);
        eprintln!(
            "{}: f0 = {f0:.1} Hz, force {got:.1} N, linear theory {expected:.1} N \
             (bay-mean receptance; {:.1} N with the point at {:.3} m)",
            law.name(),
            amplitude
                / (alpha_r
                    + faer::c64::new(-1.0 / (s.vehicle.wheel_mass_kg * w * w) + 1.0 / k_h, 0.0))
                .norm(),
            xs[0]
        );
        assert!(
            (got / expected - 1.0).abs() < tolerance,
            "{}: {got} N vs {expected} N",
            law.name()
        );
    }
}

#[test]
fn the_equivalent_roughness_of_the_baseline_returns_the_roughness_read() {
    // Round trip over the whole chain (roughness realised on the rail, contact, time loop,
    // force, the linear transfer of the moving wheel): on the baseline (no flat) each model's
    // equivalent roughness, computed from its contact force alone through the noise stage's
    // FE receptances of the moving load, the wheel's receptance and the linearised contact,
    // must return the roughness its contact read in the time domain, per band, from 100 Hz to
    // 4 kHz within 1 dB (measured 0.35 dB: the linear interpolation of the FE receptances
    // between the solve frequencies and the force before the window, which the taper hides). Read by the Hertz model: the rail roughness averaged over the
    // static patch at the wheel's position. Read by either model: F / k_H - delta(t), with
    // delta = u_w - d_w - u_r the approach of the time loop's histories (the same linearised
    // contact spring as the equivalent roughness, so this checks the wheel and rail transfer).
    let s = Scenario::default();
    let r = railimpact::run(
        &s,
        &RunOptions::new().with_modal_cache(common::modal_cache()),
    )
    .unwrap();
    let p = Prepared::new(
        railimpact::simulation::baseline_scenario(&s),
        &common::modal_cache(),
    )
    .unwrap();
    let k_h = p.hertz().stiffness_n_per_m(s.vehicle.static_load_n);
    let bands = r.baseline[0]
        .equivalent_roughness
        .as_ref()
        .unwrap()
        .bands
        .clone();
    let patch = p.hertz_rail_roughness().unwrap();
    let mut worst: f64 = 0.0;
    for base in &r.baseline {
        let (range, rate) = r.window.select(&base.history.time_s).unwrap();
        let h = &base.history;
        let read_linear: Vec<f64> = range
            .clone()
            .map(|i| {
                let d_w = h.wheel_deflection_m.get(i).copied().unwrap_or(0.0);
                let delta = h.wheel_displacement_m[i] - d_w - h.rail_displacement_m[i];
                h.contact_force_n[i] / k_h - delta
            })
            .collect();
        let mut reads = vec![("F/k - delta", read_linear)];
        if base.model == ContactModel::Hertz {
            let read: Vec<f64> = h.wheel_position_m[range.clone()]
                .iter()
                .map(|&x| patch.value_at(x))
                .collect();
            reads.push(("patch roughness", read));
        }
        let eq = base.equivalent_roughness.as_ref().unwrap().level_db();
        for (what, read) in reads {
            let read = roughness_bands(&bands, &read, rate).unwrap().level_db();
            for ((band, a), b) in bands.iter().zip(&read).zip(&eq) {
                let f = band.nominal_centre_hz();
                eprintln!(
                    "{} {what:>16} {f:>6} Hz: read {a:7.2}, equivalent {b:7.2} dB re 1 um",
                    base.model.name()
                );
                if (100.0..=4000.0).contains(&f) {
                    worst = worst.max((a - b).abs());
                }
            }
        }
    }
    eprintln!("worst difference 100 Hz - 4 kHz: {worst:.2} dB");
    assert!(worst < 1.0, "worst difference {worst} dB");
    // The flat adds to the baseline's equivalent roughness in every band up to 1.25 kHz.
    let flat = r.models[0]
        .equivalent_roughness
        .as_ref()
        .unwrap()
        .level_db();
    let base = r.baseline[0]
        .equivalent_roughness
        .as_ref()
        .unwrap()
        .level_db();
    for ((band, f), b) in bands.iter().zip(&flat).zip(&base) {
        if band.nominal_centre_hz() <= 1250.0 {
            assert!(
                f > b,
                "{} Hz: flat {f} vs baseline {b} dB",
                band.nominal_centre_hz()
            );
        }
    }
}

#[test]
fn the_roughness_profile_follows_its_seed() {
    let p1 = Prepared::new(Scenario::default(), &common::modal_cache()).unwrap();
    let again = Prepared::new(Scenario::default(), &common::modal_cache()).unwrap();
    let mut s2 = Scenario::default();
    s2.noise.roughness_seed = 2;
    let p2 = Prepared::new(s2, &common::modal_cache()).unwrap();
    let (a, b, c) = (
        p1.rail_roughness().unwrap(),
        again.rail_roughness().unwrap(),
        p2.rail_roughness().unwrap(),
    );
    assert_eq!(a, b);
    assert_ne!(a.profile.roughness_m, c.profile.roughness_m);
    // Same band content (the same harmonics, other phases): the same mean square.
    let ms = |r: &RailRoughness| {
        r.profile.roughness_m.iter().map(|v| v * v).sum::<f64>()
            / r.profile.roughness_m.len() as f64
    };
    assert!((ms(a) / ms(c) - 1.0).abs() < 1e-9);
    // The baseline wheel is smooth but the rail roughness is the flat run's, sample for sample.
    let base = Prepared::new(
        railimpact::simulation::baseline_scenario(p1.scenario()),
        &common::modal_cache(),
    )
    .unwrap();
    assert_eq!(base.rail_roughness(), p1.rail_roughness());
}

#[test]
fn bad_roughness_keys_are_named() {
    let mut s = Scenario::default();
    s.noise.roughness = "no-such-roughness.csv".into();
    let e = format!(
        "{:#}",
        anyhow::Error::from(Prepared::new(s, &common::modal_cache()).err().unwrap())
    );
    assert!(
        e.contains("noise.roughness") && e.contains("no-such-roughness.csv"),
        "{e}"
    );
    let mut s = Scenario::default();
    s.noise.roughness = "none".into();
    let e = s.validate().unwrap_err().to_string();
    assert!(
        e.contains("noise.baseline") && e.contains("noise.roughness"),
        "{e}"
    );
    s.noise.baseline = false;
    assert!(s.validate().is_ok());
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bad-roughness");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("r.csv"), "wavelength_m,level_db\n0.1,5\n0.2,3\n").unwrap();
    let mut s = Scenario::default();
    s.base_dir = Some(dir.clone());
    s.noise.roughness = "r.csv".into();
    let e = format!(
        "{:#}",
        anyhow::Error::from(Prepared::new(s, &common::modal_cache()).err().unwrap())
    );
    assert!(
        e.contains("r.csv: line 3, column 1") && e.contains("long to short"),
        "{e}"
    );
}
