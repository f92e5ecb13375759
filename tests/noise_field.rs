//! The noise stage on the default scenario: completeness of the field (production track vs
//! one twice as long), convergence of the frequency sampling, and the cross-check of the
//! frequency-domain field against the modal states of a time-domain integration.

mod common;

use railimpact::Scenario;
use railimpact::interaction::exponential::StepCoefficients;
use railimpact::noise::field::SOLVES_PER_BAND;
use railimpact::noise::moving::LOAD_NODES_PER_BAY;
use railimpact::noise::{
    FIELD_TRACK_LENGTH_M, MIN_FIELD_END_DROP_DB, NoiseResults, NoiseSpec, NoiseStage,
};
use railimpact::run::{noise_params, noise_spec};
use railimpact::scenario::SpectralWindow;
use railimpact::signal::NarrowbandSpectrum;
use railimpact::simulation::{ContactModel, Prepared, track_spec};
use std::sync::OnceLock;

/// The default scenario on the paper's smooth rail: these checks are about the flat's impact
/// (a rail roughness adds a force spread over the whole window, which the moving wheel
/// carries across the bay).
fn scenario() -> Scenario {
    let mut s = Scenario::default();
    s.noise.roughness = "none".into();
    s.noise.baseline = false;
    s
}

/// The default run's Hertz history (window samples), its preparation, shared by the tests.
fn default_run() -> &'static (Prepared, railimpact::interaction::History) {
    static RUN: OnceLock<(Prepared, railimpact::interaction::History)> = OnceLock::new();
    RUN.get_or_init(|| {
        let p = Prepared::new(scenario(), &common::modal_cache()).unwrap();
        let mut h = p.simulate(&[ContactModel::Hertz], &|_, _| {}).unwrap();
        (p, h.0.remove(0))
    })
}

fn noise_on(len_m: f64, per_band: usize) -> NoiseResults {
    let (p, h) = default_run();
    let spec = NoiseSpec::new(
        track_spec(p.scenario()).lengthened(len_m),
        noise_params(p.scenario()),
        per_band,
    );
    let stage = NoiseStage::new(&spec).unwrap();
    stage
        .apply(
            &h.contact_force_n,
            &h.wheel_position_m,
            1.0 / p.layout().time_step_s,
        )
        .unwrap()
}

/// The production stage (80.5 m field track) with load nodes `spacing_m` apart.
fn stage_with_spacing(spacing_m: f64) -> NoiseStage {
    let (p, _) = default_run();
    let mut spec = noise_spec(p.scenario());
    spec.params.load_spacing_m = spacing_m;
    NoiseStage::new(&spec).unwrap()
}

/// Largest |difference| in dB between two band-level lists over bands 100 Hz - 5 kHz.
fn worst_db(r: &NoiseResults, a: &[f64], b: &[f64]) -> f64 {
    r.bands
        .iter()
        .zip(a.iter().zip(b))
        .filter(|(band, _)| band.nominal_centre_hz() >= 100.0)
        .map(|(_, (x, y))| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn field_is_complete_on_the_production_track() {
    let prod = noise_on(FIELD_TRACK_LENGTH_M, SOLVES_PER_BAND);
    let long = noise_on(2.0 * FIELD_TRACK_LENGTH_M, SOLVES_PER_BAND);
    assert!(
        prod.field_end_drop_db >= MIN_FIELD_END_DROP_DB,
        "drop {} dB",
        prod.field_end_drop_db
    );
    // The doubled track's field falls much further (its free rail is 2.5 times longer).
    assert!(long.field_end_drop_db > prod.field_end_drop_db + 10.0);
    for (what, a, b) in [
        ("rail", prod.rail_db(), long.rail_db()),
        ("sleeper", prod.sleeper_db(), long.sleeper_db()),
    ] {
        let worst = worst_db(&prod, &a, &b);
        eprintln!(
            "{what}: production vs doubled track {worst:.4} dB; drops {:.1} / {:.1} dB",
            prod.field_end_drop_db, long.field_end_drop_db
        );
        // Measured 0.0157 dB (rail) and 0.0136 dB (sleepers): 0.05 dB is three times that.
        assert!(
            worst < 0.05,
            "{what}: production vs doubled track differ by {worst} dB"
        );
    }
}

#[test]
fn frequency_sampling_is_converged() {
    let base = noise_on(FIELD_TRACK_LENGTH_M, SOLVES_PER_BAND);
    let fine = noise_on(FIELD_TRACK_LENGTH_M, 32);
    let worst = worst_db(&base, &base.track_db(), &fine.track_db());
    assert!(
        worst < 0.1,
        "{SOLVES_PER_BAND} vs {} solves per band: {worst} dB",
        4 * SOLVES_PER_BAND
    );
    let rail = worst_db(&base, &base.rail_db(), &fine.rail_db());
    eprintln!("sampling: track {worst:.4} dB, rail {rail:.4} dB");
    assert!(rail < 0.1, "rail: {rail} dB");
}

/// Rail velocity band energies at `xs` from a time-domain integration of the complex modal
/// equations q_k' = lambda_k q_k + p_k(x_w(t)) g(t) of the production track, g = F - mean(F)
/// at the wheel over the window (moving with it, or held at the impact position), then free
/// decay for `tail_s`; v = sum_k lambda_k p_k q_k.
fn modal_time_domain_energies(
    xs: &[f64],
    tail_s: f64,
    bands: &[railimpact::signal::ThirdOctaveBand],
    moving: bool,
) -> Vec<Vec<f64>> {
    let (p, h) = default_run();
    let basis = p.basis();
    let track = p.track();
    let lambda = basis.eigenvalues();
    let nm = lambda.len();
    let dt = p.layout().time_step_s;
    let mean = h.contact_force_n.iter().sum::<f64>() / h.contact_force_n.len() as f64;
    let g: Vec<f64> = h.contact_force_n.iter().map(|f| f - mean).collect();
    let n_tail = (tail_s / dt).round() as usize;
    let n_total = g.len() + n_tail;
    let coeffs: Vec<StepCoefficients> = lambda
        .iter()
        .map(|&l| StepCoefficients::new(l, dt))
        .collect();
    let shape = |x: f64| basis.shape_at(&track.rail_point(x));
    // Response coefficients lambda_k p_k(x) at the output points.
    let out: Vec<Vec<faer::c64>> = xs
        .iter()
        .map(|&x| shape(x).iter().zip(lambda).map(|(a, l)| a * l).collect())
        .collect();
    let mut q = vec![faer::c64::new(0.0, 0.0); nm];
    let mut v = vec![vec![0.0; n_total]; xs.len()];
    let load = |n: usize| -> Vec<faer::c64> {
        if n < g.len() {
            let x = if moving {
                h.wheel_position_m[n]
            } else {
                p.layout().impact_x_m
            };
            shape(x).iter().map(|s| s * g[n]).collect()
        } else {
            vec![faer::c64::new(0.0, 0.0); nm]
        }
    };
    let mut g_now = load(0);
    for n in 0..n_total {
        for (vi, o) in v.iter_mut().zip(&out) {
            vi[n] = o.iter().zip(&q).map(|(a, b)| (a * b).re).sum();
        }
        if n + 1 == n_total {
            break;
        }
        // The window's force ends at its last sample: the step after it ramps to zero.
        let g_next = load(n + 1);
        for (((qk, c), g0), g1) in q.iter_mut().zip(&coeffs).zip(&g_now).zip(&g_next) {
            *qk = c.decay * *qk + c.e0 * g0 + c.e1 * (g1 - g0);
        }
        g_now = g_next;
    }
    let duration = n_total as f64 * dt;
    v.iter()
        .map(|vi| {
            let s = NarrowbandSpectrum::compute(vi, 1.0 / dt, SpectralWindow::Rectangular, 0.5)
                .unwrap();
            bands
                .iter()
                .map(|b| s.mean_square_between(b.lower_edge_hz(), b.upper_edge_hz()) * duration)
                .collect()
        })
        .collect()
}

#[test]
fn frequency_domain_field_agrees_with_the_modal_time_domain_route() {
    let (p, h) = default_run();
    // Frequency-domain route on the same (production, 39.6 m) track as the modal basis.
    let spec = NoiseSpec::new(
        track_spec(p.scenario()),
        noise_params(p.scenario()),
        SOLVES_PER_BAND,
    );
    let stage = NoiseStage::new(&spec).unwrap();
    let rate = 1.0 / p.layout().time_step_s;
    let fd = stage
        .apply(&h.contact_force_n, &h.wheel_position_m, rate)
        .unwrap();
    let fd_fixed = stage.apply_fixed(&h.contact_force_n, rate).unwrap();
    let window_s = h.contact_force_n.len() as f64 * p.layout().time_step_s;
    // Points 0.5 m to 8 m either side of the impact (the residual flexibility of the dropped
    // modes is negligible away from the load).
    let xs: Vec<f64> = (1..=16)
        .flat_map(|i| [0.5 * i as f64, -0.5 * i as f64])
        .collect();
    let idx: Vec<usize> = xs
        .iter()
        .map(|&x| {
            fd.field
                .position_m
                .iter()
                .enumerate()
                .min_by(|a, b| (a.1 - x).abs().total_cmp(&(b.1 - x).abs()))
                .unwrap()
                .0
        })
        .collect();
    let xs_grid: Vec<f64> = idx.iter().map(|&i| fd.field.position_m[i]).collect();
    // 0.3 s of free decay after the window (a 1 s tail gives the same values to 0.001 dB).
    let fixed = modal_time_domain_energies(&xs_grid, 0.3, &fd.bands, false);
    let moving = modal_time_domain_energies(&xs_grid, 0.3, &fd.bands, true);
    for (b, band) in fd.bands.iter().enumerate() {
        let f = band.nominal_centre_hz();
        if f < 100.0 {
            continue;
        }
        let energy = |r: &NoiseResults| -> f64 {
            idx.iter()
                .map(|&i| r.field.rail_mean_square_m2_s2[b][i] * window_s)
                .sum()
        };
        let db = |e_fd: f64, td: &[Vec<f64>]| {
            10.0 * (e_fd / td.iter().map(|e| e[b]).sum::<f64>()).log10()
        };
        let (d_fixed, d_moving) = (db(energy(&fd_fixed), &fixed), db(energy(&fd), &moving));
        let d_route = db(energy(&fd_fixed), &moving);
        eprintln!(
            "{f} Hz: fixed load {d_fixed:.3} dB, moving load {d_moving:.3} dB \
             (fixed-load field vs moving modal: {d_route:.3} dB)"
        );
        // Same load model, two solution methods: they agree in every band.
        assert!(
            d_fixed.abs() < 0.5,
            "{f} Hz: fixed-load routes differ by {d_fixed} dB"
        );
        assert!(
            d_moving.abs() < 0.5,
            "{f} Hz: moving-load routes differ by {d_moving} dB"
        );
    }
}

#[test]
fn moving_route_with_the_wheel_held_reproduces_the_fixed_load_route() {
    // All wheel positions at the impact position: only the anchor load node carries force,
    // and the condensation, the two-DOF sides and the quadratic forms must give back the
    // directly solved fixed-load field to rounding.
    let (p, h) = default_run();
    let stage = NoiseStage::new(&noise_spec(p.scenario())).unwrap();
    let rate = 1.0 / p.layout().time_step_s;
    let x0 = vec![p.layout().impact_x_m; h.contact_force_n.len()];
    let held = stage.apply(&h.contact_force_n, &x0, rate).unwrap();
    let fixed = stage.apply_fixed(&h.contact_force_n, rate).unwrap();
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    let mut worst: f64 = 0.0;
    for b in 0..held.bands.len() {
        worst = worst
            .max(rel(held.rail_power_w[b], fixed.rail_power_w[b]))
            .max(rel(held.sleeper_power_w[b], fixed.sleeper_power_w[b]));
        let rail = &fixed.field.rail_mean_square_m2_s2[b];
        let peak = rail.iter().copied().fold(0.0, f64::max);
        for (x, y) in held.field.rail_mean_square_m2_s2[b].iter().zip(rail) {
            // Relative to the band's peak: far down the absorbing zones the values are tiny.
            worst = worst.max((x - y).abs() / peak);
        }
        let sl = &fixed.field.sleeper_mean_square_m2_s2[b];
        let peak = sl.iter().copied().fold(0.0, f64::max);
        for (x, y) in held.field.sleeper_mean_square_m2_s2[b].iter().zip(sl) {
            worst = worst.max((x - y).abs() / peak);
        }
    }
    eprintln!("wheel held vs fixed load: {worst:e}");
    assert!(worst < 1e-8, "wheel held vs fixed load: {worst:e}");
}

#[test]
fn load_node_spacing_is_converged() {
    // Halving the spacing h of the load nodes (a bay / 8 -> a bay / 16): the error of the
    // cubic interpolation in the source position goes as (k_b h)^4, k_b the rail's bending
    // wavenumber, so the change is largest at 5 kHz (measured 0.20 dB with the default
    // flexible wheel, 0.13 dB with the rigid one) and below 0.06 dB up to 3.15 kHz; at h the
    // 5 kHz band is also where the modal cross-check is weakest (modes stop at 10 kHz).
    let (p, h) = default_run();
    let spacing = p.scenario().support.sleeper_spacing_m / LOAD_NODES_PER_BAY as f64;
    let rate = 1.0 / p.layout().time_step_s;
    let run = |st: &NoiseStage| {
        st.apply(&h.contact_force_n, &h.wheel_position_m, rate)
            .unwrap()
    };
    let base = run(&stage_with_spacing(spacing));
    let fine = run(&stage_with_spacing(0.5 * spacing));
    for (b, band) in base.bands.iter().enumerate() {
        eprintln!(
            "{} Hz: h vs h/2 rail {:.4} dB, sleeper {:.4} dB",
            band.nominal_centre_hz(),
            base.rail_db()[b] - fine.rail_db()[b],
            base.sleeper_db()[b] - fine.sleeper_db()[b]
        );
    }
    let track = worst_db(&base, &base.track_db(), &fine.track_db());
    let rail = worst_db(&base, &base.rail_db(), &fine.rail_db());
    let sleeper = worst_db(&base, &base.sleeper_db(), &fine.sleeper_db());
    eprintln!("spacing h vs h/2: track {track:.4} dB, rail {rail:.4} dB, sleeper {sleeper:.4} dB");
    assert!(
        track < 0.25 && rail < 0.25 && sleeper < 0.25,
        "h vs h/2: {track} / {rail} / {sleeper} dB"
    );
    for (b, band) in base.bands.iter().enumerate() {
        let f = band.nominal_centre_hz();
        let d = (base.track_db()[b] - fine.track_db()[b]).abs();
        if (100.0..=3150.0).contains(&f) {
            assert!(d < 0.08, "{f} Hz: h vs h/2 {d} dB");
        }
    }
}

#[test]
fn wavenumber_and_2d_forms_converge_at_high_frequency_on_the_track() {
    // The rail's bending wavenumber at 4-5 kHz (~10-15 rad/m) is far below that of air
    // (73-103 rad/m): (k/kappa) -> 1 and sigma_2D ~ 1, so the two forms agree; at 100 Hz the
    // rail's near field and decaying waves hold wavenumbers near k and the 2.5D power is lower.
    let (p, h) = default_run();
    let mut stage = NoiseStage::new(&noise_spec(p.scenario())).unwrap();
    let rate = 1.0 / p.layout().time_step_s;
    let wn = stage
        .apply(&h.contact_force_n, &h.wheel_position_m, rate)
        .unwrap();
    stage.set_rail_radiation(railimpact::scenario::RailRadiation::TwoD);
    let two = stage
        .apply(&h.contact_force_n, &h.wheel_position_m, rate)
        .unwrap();
    for (b, band) in wn.bands.iter().enumerate() {
        let d = wn.rail_db()[b] - two.rail_db()[b];
        eprintln!(
            "{} Hz: wavenumber - 2d = {d:.3} dB",
            band.nominal_centre_hz()
        );
        if band.nominal_centre_hz() >= 4000.0 {
            assert!(
                d.abs() < 0.3,
                "{} Hz: wavenumber - 2d = {d} dB",
                band.nominal_centre_hz()
            );
        }
        if band.nominal_centre_hz() == 100.0 {
            assert!(d < 0.0, "100 Hz: wavenumber - 2d = {d} dB");
        }
    }
}
