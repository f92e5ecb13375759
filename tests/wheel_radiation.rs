//! The wheel's modal radiation (src/wheel/radiation.rs) and its band power from modal
//! velocities (src/noise/wheel_power.rs); docs/wheel-noise.md, "Verification".

use faer::c64;
use railimpact::Scenario;
use railimpact::bem::{Air, BemOptions, HarmonicLoad, NormalVelocity, RadiationSolver};
use railimpact::disk_cache::CacheStatus;
use railimpact::interaction::WheelModes;
use railimpact::noise::wheel_power::{WheelPowerInputs, wheel_band_power};
use railimpact::signal::bands::bands_between;
use railimpact::wheel::radiation::{WheelRadiation, wheel_generator};
use railimpact::wheel::{ModeFamily, WheelModalBasis, WheelSpec};
use std::f64::consts::PI;

mod common;

fn basis() -> WheelModalBasis {
    let s = Scenario::default();
    let spec = WheelSpec::from_scenario(&s).unwrap();
    let dir = common::modal_cache().directory(&s.modes);
    WheelModalBasis::load_or_compute(&spec, dir.as_deref())
        .unwrap()
        .0
}

fn air() -> Air {
    let s = Scenario::default();
    Air {
        density_kg_m3: s.noise.air_density_kg_m3,
        speed_of_sound_m_s: s.noise.sound_speed_m_s,
    }
}

/// The torsional n = 0 modes move tangentially to the whole surface: no normal velocity.
fn radiating(b: &WheelModalBasis, j: usize) -> bool {
    let m = &b.modes()[j];
    !(m.nodal_diameters == 0 && m.family == ModeFamily::Circumferential)
}

fn db(x: f64) -> f64 {
    10.0 * x.log10()
}

#[test]
fn modes_radiate_with_sigma_near_one_well_above_coincidence() {
    // At 5 kHz k a = 42 for the 0.46 m wheel: every mode below 2 kHz (n <= 4) is far above
    // its coincidence, where sigma -> 1 (Thompson 2008, section 5.5).
    let b = basis();
    let r = WheelRadiation::compute(&b, air(), BemOptions::default(), &[5000.0]).unwrap();
    let mut seen = 0;
    for (j, m) in b.modes().iter().enumerate() {
        if m.frequency_hz > 2000.0 || !radiating(&b, j) {
            continue;
        }
        let sigma = r.efficiency(j, 0);
        println!(
            "mode {j} n = {} {:?} {:.0} Hz: sigma(5 kHz) = {sigma:.3}",
            m.nodal_diameters, m.family, m.frequency_hz
        );
        assert!((0.8..1.25).contains(&sigma), "mode {j}: sigma = {sigma}");
        seen += 1;
    }
    assert!(seen >= 8, "{seen} modes");
}

/// Per band centre, the power of every radiating mode with a unit modal velocity (modes
/// uncorrelated): the band power under a flat modal-velocity spectrum.
fn band_trace(b: &WheelModalBasis, r: &WheelRadiation, f: usize) -> f64 {
    (0..b.modes().len())
        .filter(|&j| radiating(b, j))
        .map(|j| r.mode_power_w(j, f))
        .sum()
}

#[test]
fn band_powers_converge_on_halving_the_bem_elements() {
    let b = basis();
    let centres: Vec<f64> = bands_between(100.0, 5000.0)
        .unwrap()
        .iter()
        .map(|x| x.centre_hz())
        .collect();
    let coarse = WheelRadiation::compute(&b, air(), BemOptions::default(), &centres).unwrap();
    let length = wheel_generator(&b).unwrap().length_m();
    let fine_opts = BemOptions {
        elements_per_wavelength: 6.0,
        max_element_length_m: Some(length / 80.0),
        ..BemOptions::default()
    };
    let fine = WheelRadiation::compute(&b, air(), fine_opts, &centres).unwrap();
    let mut worst: f64 = 0.0;
    let mut worst_mode = (0.0f64, 0usize, 0.0f64);
    for (f, fc) in centres.iter().enumerate() {
        let d = db(band_trace(&b, &fine, f) / band_trace(&b, &coarse, f));
        println!("{fc:.0} Hz: {d:+.3} dB");
        worst = worst.max(d.abs());
        for j in (0..b.modes().len()).filter(|&j| radiating(&b, j)) {
            let s = coarse.efficiency(j, f);
            let dj = db(fine.mode_power_w(j, f) / coarse.mode_power_w(j, f));
            if s > 1e-3 && dj.abs() > worst_mode.0.abs() {
                worst_mode = (dj, j, *fc);
            }
        }
    }
    println!("worst band {worst:.3} dB; worst single mode with sigma > 1e-3: {worst_mode:?}");
    assert!(worst < 0.3, "{worst} dB");
}

fn loop_modes(b: &WheelModalBasis) -> WheelModes {
    WheelModes::new(&b.contact_modes(), b.contact_point()[0]).unwrap()
}

/// Power of the combination sum_j a_j phi_j of modes of one order at f, by a BEM solve of
/// that one velocity distribution.
fn direct_power(b: &WheelModalBasis, order: usize, a: &[(usize, c64)], f: f64) -> f64 {
    let solver =
        RadiationSolver::new(wheel_generator(b).unwrap(), air(), BemOptions::default()).unwrap();
    let nb = b.boundary().nodes.len();
    let (mut radial, mut axial) = (vec![c64::new(0.0, 0.0); nb], vec![c64::new(0.0, 0.0); nb]);
    for &(j, aj) in a {
        for (i, u) in b.boundary_shape(j).iter().enumerate() {
            radial[i] += aj * u[0];
            axial[i] += aj * u[2];
        }
    }
    let load = HarmonicLoad {
        order,
        velocities: vec![NormalVelocity::Vector { radial, axial }],
    };
    solver.solve(f, &[load]).unwrap().harmonics[0].power_w[(0, 0)].re
}

#[test]
fn band_power_of_harmonic_modal_velocities_matches_a_direct_solve() {
    // Two modes of order 2 (an axial and a radial one) driven at one frequency with a phase
    // between them: the band-power path (FFT, quadratic form with the cached matrices) against
    // one BEM solve of the combined surface velocity.
    let b = basis();
    let j_ax = (0..b.modes().len())
        .find(|&j| b.modes()[j].nodal_diameters == 2 && b.modes()[j].family == ModeFamily::Axial)
        .unwrap();
    let j_rad = (0..b.modes().len())
        .find(|&j| b.modes()[j].nodal_diameters == 2 && b.modes()[j].family == ModeFamily::Radial)
        .unwrap();
    let modes = loop_modes(&b);
    let radius = b.contact_point()[0];
    let r = WheelRadiation::compute(&b, air(), BemOptions::default(), &[900.0, 1000.0, 1100.0])
        .unwrap();
    let bands = bands_between(1000.0, 1000.0).unwrap();
    let rate = 25_600.0;
    let n = 25_600; // 1 s: 1 Hz bins, every tone below on a bin
    let (amp_ax, amp_rad, phase) = (2e-3, 1.5e-3, 0.7);
    let fill = |v: &mut Vec<Vec<f64>>, f0: f64| {
        for (k, (&j, m)) in modes
            .mode_of_state()
            .iter()
            .zip(modes.members())
            .enumerate()
        {
            if *m != railimpact::interaction::wheel_modes::Member::Cos {
                continue;
            }
            for (i, x) in v[k].iter_mut().enumerate() {
                let t = i as f64 / rate;
                if j == j_ax {
                    *x = amp_ax * (2.0 * PI * f0 * t).cos();
                } else if j == j_rad {
                    *x = amp_rad * (2.0 * PI * f0 * t + phase).cos();
                }
            }
        }
    };
    let run = |r: &WheelRadiation, f0: f64, speed_m_s: f64| {
        let mut v = vec![vec![0.0; n]; modes.n_states()];
        fill(&mut v, f0);
        let x: Vec<f64> = (0..n).map(|i| speed_m_s * i as f64 / rate).collect();
        wheel_band_power(&WheelPowerInputs {
            basis: &b,
            radiation: r,
            modes: &modes,
            velocity: &v,
            wheel_position_m: &x,
            radius_m: radius,
            sample_rate_hz: rate,
            bands: &bands,
        })
        .unwrap()
    };
    let a = [
        (j_ax, c64::new(amp_ax, 0.0)),
        (j_rad, c64::from_polar(amp_rad, phase)),
    ];
    // At a radiation frequency, not turning: exact up to rounding.
    let p = run(&r, 1000.0, 0.0);
    let direct = direct_power(&b, 2, &a, 1000.0);
    let total: f64 = p.total_power_w()[0];
    println!(
        "1000 Hz: path {total:.6e} W, direct {direct:.6e} W, {:+.5} dB; cross-mode share {:.3e}",
        db(total / direct),
        p.cross_mode_power_w[0] / total
    );
    assert!(db(total / direct).abs() < 0.01);
    // Turning so that n Omega = 2 pi 10 Hz: in the fixed frame the pair radiates at 990 and
    // 1010 Hz, half the power at each (Thompson 2008, section 5.4); with radiation
    // frequencies there, exact up to rounding.
    let speed = 10.0 * 2.0 * PI * radius / 2.0;
    let r_turn =
        WheelRadiation::compute(&b, air(), BemOptions::default(), &[990.0, 1010.0]).unwrap();
    let p = run(&r_turn, 1000.0, speed);
    let direct = 0.5 * (direct_power(&b, 2, &a, 990.0) + direct_power(&b, 2, &a, 1010.0));
    let e_turn = db(p.total_power_w()[0] / direct);
    println!("turning: {e_turn:+.5} dB");
    assert!(e_turn.abs() < 0.01, "{e_turn}");
    // Between radiation frequencies 100 Hz apart (10 %, the spacing of two per
    // one-third-octave band is 12 %): the error of interpolating W linearly, at the midpoint.
    let p = run(&r, 1050.0, 0.0);
    let direct = direct_power(&b, 2, &a, 1050.0);
    let e_interp = db(p.total_power_w()[0] / direct);
    println!("1050 Hz, interpolated: {e_interp:+.4} dB");
    assert!(e_interp.abs() < 0.2, "{e_interp}");
}

#[test]
fn radiation_cache_round_trip_and_corruption() {
    let b = basis();
    let dir = tempfile::tempdir().unwrap();
    let cfg = Some(dir.path());
    let f = [400.0, 2000.0];
    let (a, s1) =
        WheelRadiation::load_or_compute(&b, air(), BemOptions::default(), &f, cfg).unwrap();
    let CacheStatus::Stored(path) = s1 else {
        panic!("{s1}")
    };
    let (c, s2) =
        WheelRadiation::load_or_compute(&b, air(), BemOptions::default(), &f, cfg).unwrap();
    assert!(matches!(s2, CacheStatus::Hit(_)), "{s2}");
    assert_eq!(a, c);
    let mut bytes = std::fs::read(&path).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 1;
    std::fs::write(&path, &bytes).unwrap();
    let (d, s3) =
        WheelRadiation::load_or_compute(&b, air(), BemOptions::default(), &f, cfg).unwrap();
    assert!(
        matches!(s3, CacheStatus::Replaced(_, ref why) if why.contains("checksum")),
        "{s3}"
    );
    assert_eq!(a, d);
    // Another frequency list is another key.
    let (_, s4) =
        WheelRadiation::load_or_compute(&b, air(), BemOptions::default(), &[400.0], cfg).unwrap();
    assert!(matches!(s4, CacheStatus::Stored(_)), "{s4}");
}
