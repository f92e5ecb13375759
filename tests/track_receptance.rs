//! FE track vs closed-form results: static stiffness (BOEF), continuous-support receptance,
//! track-on-ballast resonance, sleeper anti-resonance, pinned–pinned resonance, and mesh and
//! track-length convergence of the direct receptance.

use faer::c64;
use railimpact::Scenario;
use railimpact::simulation::track_spec;
use railimpact::track::{TrackModel, analytic, receptance_direct_multi};

const MID: f64 = 0.0;
const OVER_SLEEPER: f64 = 0.33;

fn sweep(s: &Scenario, xs: &[f64], f: &[f64]) -> Vec<Vec<c64>> {
    let t = TrackModel::new(&track_spec(s)).expect("track");
    receptance_direct_multi(&t, xs, f).expect("receptance")
}

fn lin(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

fn log(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a * (b / a).powf(i as f64 / (n - 1) as f64))
        .collect()
}

fn argmax(v: &[f64]) -> usize {
    (0..v.len()).fold(0, |b, i| if v[i] > v[b] { i } else { b })
}

/// Static deflection per unit force over a sleeper and at mid-span vs the beam on elastic
/// foundation with the equivalent continuous support s = k_p k_b / (k_p + k_b) / L
/// (docs/physics.md, section 1.3).
/// The discrete supports make the rail stiffer over a sleeper and softer at mid-span; with
/// beta L = 0.89 the two differ by ~3.5 % and straddle the continuous value. Asserted: each
/// within 4 % of the continuous Timoshenko closed form (measured mid-span +0.3 %, sleeper
/// -3.1 %), their mean within 2 % of it (-1.4 %), and each within 8 % of the Euler–Bernoulli
/// BOEF (which ignores the shear flexibility, worth +5.4 % here; measured +5.8 %, +2.1 %).
#[test]
fn static_stiffness_vs_beam_on_elastic_foundation() {
    let s = Scenario::default();
    let t = TrackModel::new(&track_spec(&s)).expect("track");
    let mid = t.static_flexibility_m_per_n(MID, MID) + t.bubble_flexibility_m_per_n(MID);
    let sl = t.static_flexibility_m_per_n(OVER_SLEEPER, OVER_SLEEPER)
        + t.bubble_flexibility_m_per_n(OVER_SLEEPER);
    let boef = analytic::boef_static_flexibility_m_per_n(&s.rail, &s.support);
    let cont = analytic::continuous_track_receptance(&s.rail, &s.support, 0.0).re;
    eprintln!(
        "static flexibility: sleeper {sl:.4e}, mid-span {mid:.4e}, continuous {cont:.4e}, BOEF {boef:.4e} m/N"
    );
    assert!(
        sl < cont && cont < mid,
        "sleeper {sl:e} cont {cont:e} mid {mid:e}"
    );
    assert!((mid / cont - 1.0).abs() < 0.04, "mid {mid:e} cont {cont:e}");
    assert!(
        (sl / cont - 1.0).abs() < 0.04,
        "sleeper {sl:e} cont {cont:e}"
    );
    assert!((mid / boef - 1.0).abs() < 0.08, "mid {mid:e} boef {boef:e}");
    assert!(
        (sl / boef - 1.0).abs() < 0.08,
        "sleeper {sl:e} boef {boef:e}"
    );
    assert!(
        (0.5 * (mid + sl) / cont - 1.0).abs() < 0.02,
        "mean vs {cont:e}"
    );
}

/// Below the pad resonance the rail deflection spreads over 1/beta ~ 0.75 m > L, so the
/// discrete supports act like the smeared continuous two-layer support: 50–130 Hz, both
/// locations within 5 % of the closed-form Timoshenko receptance (measured <= 4.2 %), and the
/// track-on-ballast resonance (~72 Hz) at the same frequency within 1 % (0.5 Hz grid).
#[test]
fn low_frequency_receptance_vs_continuous_support() {
    let s = Scenario::default();
    let f = lin(50.0, 130.0, 161);
    let r = sweep(&s, &[MID, OVER_SLEEPER], &f);
    let cont: Vec<f64> = f
        .iter()
        .map(|&x| analytic::continuous_track_receptance(&s.rail, &s.support, x).norm())
        .collect();
    let mut worst = 0.0f64;
    for (i, &fi) in f.iter().enumerate() {
        for (j, loc) in ["mid-span", "sleeper"].iter().enumerate() {
            let dev = r[i][j].norm() / cont[i] - 1.0;
            worst = worst.max(dev.abs());
            assert!(dev.abs() < 0.05, "{loc} at {fi} Hz: {dev:+.3}");
        }
    }
    let fc = f[argmax(&cont)];
    let fm = f[argmax(&r.iter().map(|v| v[0].norm()).collect::<Vec<_>>())];
    eprintln!("50-130 Hz: worst deviation {worst:.4}; resonance FE {fm} Hz, continuous {fc} Hz");
    assert!(
        (fm / fc - 1.0).abs() < 0.01 && (fc - 72.0).abs() < 3.0,
        "FE {fm} Hz, continuous {fc} Hz"
    );
}

/// The sleeper anti-resonance: the receptance over the sleeper has its minimum in 200–500 Hz
/// at sqrt((k_p + k_b)/m_s)/(2 pi) = 299 Hz within 2 % (1 Hz grid; the rail is not quite held
/// still there).
#[test]
fn sleeper_antiresonance() {
    let s = Scenario::default();
    let f = lin(200.0, 500.0, 301);
    let r = sweep(&s, &[OVER_SLEEPER], &f);
    let neg: Vec<f64> = r.iter().map(|v| -v[0].norm()).collect();
    let fmin = f[argmax(&neg)];
    let est = analytic::sleeper_antiresonance_hz(&s.support);
    eprintln!("sleeper anti-resonance {fmin} Hz vs {est:.1} Hz");
    assert!((fmin / est - 1.0).abs() < 0.02, "{fmin} vs {est}");
}

/// Pinned–pinned resonance at mid-span. With point supports (pad width 0) the peak of the
/// mid-span receptance lies at the Timoshenko pinned–pinned frequency of a 0.66 m span
/// (847.7 Hz; Euler–Bernoulli would give 1041 Hz) within 1 % (measured 844 Hz on a 1 Hz grid:
/// the pads are stiff but not rigid). Spreading the pad over 0.15 m shortens the free span and
/// raises the peak by a few per cent (measured +1.8 %, 859 Hz); asserted between +0.5 % and +5 %.
#[test]
fn pinned_pinned_resonance() {
    let mut s = Scenario::default();
    s.mesh.bays = 40;
    let f = lin(700.0, 1000.0, 301);
    let spread = sweep(&s, &[MID], &f);
    s.support.pad_width_m = 0.0;
    let point = sweep(&s, &[MID], &f);
    let peak = |r: &Vec<Vec<c64>>| f[argmax(&r.iter().map(|v| v[0].norm()).collect::<Vec<_>>())];
    let (fp, fs) = (peak(&point), peak(&spread));
    let ft = analytic::pinned_pinned_frequency_timoshenko_hz(&s.rail, 0.66);
    eprintln!("pinned-pinned: point supports {fp} Hz, spread pad {fs} Hz, Timoshenko {ft:.1} Hz");
    assert!(
        (fp / ft - 1.0).abs() < 0.01,
        "point supports {fp} Hz vs Timoshenko {ft} Hz"
    );
    let shift = fs / fp - 1.0;
    assert!(
        (0.005..0.05).contains(&shift),
        "pad spreading shift {shift:+.4}"
    );
}

/// The pinned–pinned peak of the mid-span receptance on a 0.2 Hz grid, 840–890 Hz:
/// (frequency in Hz, magnitude in m/N).
fn pinned_pinned_peak(s: &Scenario) -> (f64, f64) {
    let f = lin(840.0, 890.0, 251);
    let r = sweep(s, &[MID], &f);
    let mag: Vec<f64> = r.iter().map(|v| v[0].norm()).collect();
    let i = argmax(&mag);
    (f[i], mag[i])
}

/// One-third-octave band levels of |receptance|^2 (dB re 1 m/N, energy average of 16
/// log-spaced points per band) for bands 63 Hz – 4 kHz at mid-span and over the sleeper.
fn band_levels(s: &Scenario) -> Vec<[f64; 2]> {
    let centres: Vec<f64> = (-12..=6)
        .map(|m| 1000.0 * 10f64.powf(m as f64 / 10.0))
        .collect();
    let mut f = Vec::new();
    for &c in &centres {
        f.extend(log(c * 10f64.powf(-0.05), c * 10f64.powf(0.05), 16));
    }
    let r = sweep(s, &[MID, OVER_SLEEPER], &f);
    (0..centres.len())
        .map(|b| {
            let mut out = [0.0; 2];
            for (j, o) in out.iter_mut().enumerate() {
                let e: f64 = (0..16).map(|i| r[16 * b + i][j].norm_sqr()).sum::<f64>() / 16.0;
                *o = 10.0 * e.log10();
            }
            out
        })
        .collect()
}

/// Mesh convergence: halving every element length (default track, undamped rail) changes the
/// receptance pointwise by less than 0.5 % below 700 Hz (measured 0.1 %), the
/// pinned–pinned peak frequency by less than 0.2 % and its height by less than 3 % (measured
/// 862.0 -> 861.6 Hz, +1.8 %), and the one-third-octave band levels 63 Hz – 4 kHz by less than
/// 0.3 dB (measured max 0.08 dB). Pointwise above 1 kHz the undamped rail is sensitive near the stop-band edges of the
/// periodic track (around 2.5 kHz a mesh change moves a deep mid-span dip by ~6 Hz and the
/// pointwise change reaches 14 %); the band levels are the precision claimed there.
#[test]
fn mesh_convergence() {
    let mut s = Scenario::default();
    let f = log(50.0, 700.0, 30);
    let base = sweep(&s, &[MID, OVER_SLEEPER], &f);
    let (fp0, h0) = pinned_pinned_peak(&s);
    let b0 = band_levels(&s);
    s.mesh.element_length_m /= 2.0;
    s.mesh.coarse_element_length_m /= 2.0;
    let fine = sweep(&s, &[MID, OVER_SLEEPER], &f);
    let (fp1, h1) = pinned_pinned_peak(&s);
    let b1 = band_levels(&s);
    let mut worst = 0.0f64;
    for i in 0..f.len() {
        for j in 0..2 {
            let d = (fine[i][j] - base[i][j]).norm() / fine[i][j].norm();
            worst = worst.max(d);
            assert!(d < 5e-3, "{} Hz point {j}: {d:.2e}", f[i]);
        }
    }
    eprintln!("mesh halved: pointwise below 700 Hz {worst:.2e}");
    eprintln!(
        "mesh halved: p-p peak {fp0:.1} vs {fp1:.1} Hz, height ratio {:.4}",
        h0 / h1
    );
    assert!((fp0 / fp1 - 1.0).abs() < 2e-3, "peak {fp0} vs {fp1} Hz");
    assert!((h0 / h1 - 1.0).abs() < 0.03, "peak height {h0:e} vs {h1:e}");
    let worst_band = b0
        .iter()
        .zip(&b1)
        .map(|(x, y)| (x[0] - y[0]).abs().max((x[1] - y[1]).abs()))
        .fold(0.0, f64::max);
    eprintln!("mesh halved: band levels {worst_band:.3} dB");
    for (b, (x, y)) in b0.iter().zip(&b1).enumerate() {
        for j in 0..2 {
            assert!(
                (x[j] - y[j]).abs() < 0.3,
                "band {b} point {j}: {:.2} dB",
                x[j] - y[j]
            );
        }
    }
}

/// Track-length convergence of the default track (undamped rail, the paper's case, with the
/// absorbing end zones): 60 and 100 bays agree pointwise within 1 % below 600 Hz, where pads
/// and ballast absorb the waves within a few metres (measured < 1e-4); the pinned–pinned peak
/// frequency is converged (within 0.3 %, measured 862 vs 863 Hz) but its height, set by waves
/// that travel slowly and far, is +8.1 % for 60 bays vs 100 (100 bays is within 0.9 % of 140),
/// asserted within 10 %; the band levels 63 Hz – 4 kHz agree within 0.3 dB (measured max
/// 0.09 dB). Without the absorbing zones (plain finite rail) the largest band-level difference
/// is more than twice as large (measured 0.27 dB; end-reflection ripple of 6–10 % pointwise
/// from 1.5 to 5 kHz).
#[test]
fn track_length_convergence() {
    let f = log(50.0, 600.0, 30);
    let scenario = |bays: usize, absorbing: bool| {
        let mut s = Scenario::default();
        s.mesh.bays = bays;
        if !absorbing {
            s.mesh.absorbing_length_m = 0.0;
        }
        s
    };
    let long = sweep(&scenario(100, true), &[MID], &f);
    let base = sweep(&scenario(60, true), &[MID], &f);
    let mut worst = 0.0f64;
    for i in 0..f.len() {
        let d = (base[i][0] - long[i][0]).norm() / long[i][0].norm();
        worst = worst.max(d);
        assert!(d < 0.01, "{:.0} Hz: 60 vs 100 bays differ by {d:.4}", f[i]);
    }
    eprintln!("60 vs 100 bays: pointwise below 600 Hz {worst:.2e}");
    let (fp60, h60) = pinned_pinned_peak(&scenario(60, true));
    let (fp100, h100) = pinned_pinned_peak(&scenario(100, true));
    eprintln!(
        "60 vs 100 bays: p-p peak {fp60:.1} vs {fp100:.1} Hz, height ratio {:.4}",
        h60 / h100
    );
    assert!(
        (fp60 / fp100 - 1.0).abs() < 3e-3,
        "peak {fp60} vs {fp100} Hz"
    );
    assert!(
        (h60 / h100 - 1.0).abs() < 0.10,
        "peak height {h60:e} vs {h100:e}"
    );
    let max_diff = |a: &[[f64; 2]], b: &[[f64; 2]]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x[0] - y[0]).abs().max((x[1] - y[1]).abs()))
            .fold(0.0, f64::max)
    };
    let absorbed = max_diff(
        &band_levels(&scenario(60, true)),
        &band_levels(&scenario(100, true)),
    );
    let plain = max_diff(
        &band_levels(&scenario(60, false)),
        &band_levels(&scenario(100, false)),
    );
    eprintln!("band levels 60 vs 100 bays: absorbing {absorbed:.3} dB, plain {plain:.3} dB");
    assert!(
        absorbed < 0.3,
        "band levels 60 vs 100 bays: {absorbed:.2} dB"
    );
    assert!(
        plain > 2.0 * absorbed,
        "band levels: plain {plain:.2} dB, absorbing {absorbed:.2} dB"
    );
}
