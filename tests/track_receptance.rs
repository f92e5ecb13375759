//! FE track vs closed-form results: static stiffness (BOEF), continuous-support receptance,
//! track-on-ballast resonance, sleeper anti-resonance, pinned–pinned resonance, and mesh and
//! track-length convergence of the direct receptance.

use faer::c64;
use railimpact::Scenario;
use railimpact::track::{TrackModel, analytic, receptance_direct_multi};

const MID: f64 = 0.0;
const OVER_SLEEPER: f64 = 0.33;

fn sweep(s: &Scenario, xs: &[f64], f: &[f64]) -> Vec<Vec<c64>> {
    let t = TrackModel::from_scenario(s).expect("track");
    receptance_direct_multi(&t, xs, f).expect("receptance")
}

fn lin(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| a + (b - a) * i as f64 / (n - 1) as f64).collect()
}

fn log(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| a * (b / a).powf(i as f64 / (n - 1) as f64)).collect()
}

fn argmax(v: &[f64]) -> usize {
    (0..v.len()).fold(0, |b, i| if v[i] > v[b] { i } else { b })
}

/// Static deflection per unit force over a sleeper and at mid-span vs the beam on elastic
/// foundation with the equivalent continuous support s = k_p k_b / (k_p + k_b) / L.
/// The discrete supports make the rail stiffer over a sleeper and softer at mid-span; with
/// beta L = 0.89 the two differ by ~3.5 % and straddle the continuous value, so each must be
/// within 6 % of the Euler–Bernoulli BOEF (shear flexibility adds ~1 %) and their mean within
/// 2 % of the continuous Timoshenko value.
#[test]
fn static_stiffness_vs_beam_on_elastic_foundation() {
    let s = Scenario::default();
    let t = TrackModel::from_scenario(&s).expect("track");
    let mid = t.static_flexibility_m_per_n(MID, MID) + t.bubble_flexibility_m_per_n(MID);
    let sl = t.static_flexibility_m_per_n(OVER_SLEEPER, OVER_SLEEPER)
        + t.bubble_flexibility_m_per_n(OVER_SLEEPER);
    let boef = analytic::boef_static_flexibility_m_per_n(&s.rail, &s.support);
    let cont = analytic::continuous_track_receptance(&s.rail, &s.support, 0.0).re;
    assert!(sl < cont && cont < mid, "sleeper {sl:e} cont {cont:e} mid {mid:e}");
    assert!((mid / boef - 1.0).abs() < 0.06, "mid {mid:e} boef {boef:e}");
    assert!((sl / boef - 1.0).abs() < 0.06, "sleeper {sl:e} boef {boef:e}");
    assert!((0.5 * (mid + sl) / cont - 1.0).abs() < 0.02, "mean vs {cont:e}");
}

/// Below the pad resonance the rail deflection spreads over 1/beta ~ 0.75 m > L, so the
/// discrete supports act like the smeared continuous two-layer support: 50–130 Hz, both
/// locations within 5 % of the closed-form Timoshenko receptance (measured <= 3.8 %), and the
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
    for (i, &fi) in f.iter().enumerate() {
        for (j, loc) in ["mid-span", "sleeper"].iter().enumerate() {
            let dev = r[i][j].norm() / cont[i] - 1.0;
            assert!(dev.abs() < 0.05, "{loc} at {fi} Hz: {dev:+.3}");
        }
    }
    let fc = f[argmax(&cont)];
    let fm = f[argmax(&r.iter().map(|v| v[0].norm()).collect::<Vec<_>>())];
    assert!((fm / fc - 1.0).abs() < 0.01 && (fc - 72.0).abs() < 3.0, "FE {fm} Hz, continuous {fc} Hz");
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
    assert!((fmin / est - 1.0).abs() < 0.02, "{fmin} vs {est}");
}

/// Pinned–pinned resonance at mid-span. With point supports (pad width 0) the peak of the
/// mid-span receptance lies at the Timoshenko pinned–pinned frequency of a 0.66 m span
/// (847.7 Hz; Euler–Bernoulli would give 1041 Hz) within 1 % (measured 846 Hz on a 1 Hz grid:
/// the pads are stiff but not rigid). Spreading the pad over 0.15 m shortens the free span and
/// raises the peak by a few per cent (measured +1.8 %, 861 Hz); asserted between +0.5 % and +5 %.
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
    assert!((fp / ft - 1.0).abs() < 0.01, "point supports {fp} Hz vs Timoshenko {ft} Hz");
    let shift = fs / fp - 1.0;
    assert!((0.005..0.05).contains(&shift), "pad spreading shift {shift:+.4}");
}

/// Mesh convergence: halving every element length changes the receptance at both locations by
/// less than 0.5 % from 50 Hz to 5 kHz (measured max 0.11 %, at 957 Hz). A rail loss factor of 0.1 is used so that waves
/// reflected at the rail ends (which accumulate the far-field phase error of the coarse
/// elements) are attenuated; the near-field discretisation is what is tested.
#[test]
fn mesh_convergence() {
    let mut s = Scenario::default();
    s.rail.loss_factor = 0.1;
    let f = log(50.0, 5000.0, 40);
    let base = sweep(&s, &[MID, OVER_SLEEPER], &f);
    s.mesh.element_length_m /= 2.0;
    s.mesh.coarse_element_length_m /= 2.0;
    let fine = sweep(&s, &[MID, OVER_SLEEPER], &f);
    for i in 0..f.len() {
        for j in 0..2 {
            let d = (fine[i][j] - base[i][j]).norm() / fine[i][j].norm();
            assert!(d < 5e-3, "{} Hz point {j}: {d:.2e}", f[i]);
        }
    }
}

/// Track-length convergence (undamped rail, the paper's case): 60 and 100 bays agree within
/// 1 % below 600 Hz, where the pads and ballast absorb the waves within a few metres
/// (measured < 1e-4). Above, the lightly damped rail carries waves to the ends and back: the
/// end-reflection ripple measured between 60 and 100 bays is 18 % at the pinned–pinned peak
/// (851 Hz), 4–15 % from 1.5 to 5 kHz; bounded here by 25 %. It decreases with length:
/// the rms difference of 40 vs 100 bays is more than twice that of 60 vs 100.
#[test]
fn track_length_convergence() {
    let mut s = Scenario::default();
    let f = log(50.0, 5000.0, 40);
    s.mesh.bays = 100;
    let long = sweep(&s, &[MID], &f);
    s.mesh.bays = 60;
    let base = sweep(&s, &[MID], &f);
    s.mesh.bays = 40;
    let short = sweep(&s, &[MID], &f);
    let (mut sum60, mut sum40) = (0.0, 0.0);
    for i in 0..f.len() {
        let d60 = (base[i][0] - long[i][0]).norm() / long[i][0].norm();
        let d40 = (short[i][0] - long[i][0]).norm() / long[i][0].norm();
        sum60 += d60 * d60;
        sum40 += d40 * d40;
        let tol = if f[i] < 600.0 { 0.01 } else { 0.25 };
        assert!(d60 < tol, "{} Hz: 60 vs 100 bays differ by {d60:.3}", f[i]);
    }
    assert!(sum60 < 0.5 * sum40, "rms difference 60 bays {sum60:.3e} vs 40 bays {sum40:.3e}");
}
