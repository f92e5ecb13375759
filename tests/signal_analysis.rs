//! From model time histories to band spectra: window selection, static load, errors.

use railimpact::scenario::SignalConfig;
use railimpact::signal::{AnalysisWindow, ModelHistory, SignalError, analyse_model};
use std::f64::consts::PI;

struct Run {
    t: Vec<f64>,
    x: Vec<f64>,
    f: Vec<f64>,
    a: Vec<f64>,
}

/// 0.4 s at dt = 1e-5 s; an impact-like transient at t = 0.15 s on a static load.
fn run(static_load_n: f64) -> Run {
    let dt = 1e-5;
    let t: Vec<f64> = (0..40_000).map(|i| i as f64 * dt).collect();
    let pulse = |t: f64| {
        let s = t - 0.15;
        if s < 0.0 {
            0.0
        } else {
            (-s / 0.005).exp() * (2.0 * PI * 1000.0 * s).sin()
        }
    };
    Run {
        x: t.iter().map(|t| 16.8 * t).collect(),
        f: t.iter().map(|&t| static_load_n + 2e4 * pulse(t)).collect(),
        a: t.iter().map(|&t| 300.0 * pulse(t)).collect(),
        t,
    }
}

impl Run {
    fn history(&self) -> ModelHistory<'_> {
        ModelHistory {
            model: "hertz",
            time_s: &self.t,
            wheel_position_m: &self.x,
            contact_force_n: &self.f,
            rail_acceleration_m_s2: &self.a,
        }
    }
}

#[test]
fn spectra_over_the_window_ignore_the_static_load_and_the_outside() {
    let config = SignalConfig::default();
    let window = AnalysisWindow::new(0.1, 0.172).unwrap();
    let plain = analyse_model(&run(0.0).history(), &window, &config).unwrap();
    // 25 Hz .. 5 kHz: 24 bands.
    assert_eq!(plain.force.bands.len(), 24);
    assert_eq!(plain.force.bands[0].label(), "25");
    assert_eq!(plain.force.bands[23].label(), "5k");
    // A static load only changes FFT bin 0, which lies below every band: identical levels.
    let loaded = analyse_model(&run(33_000.0).history(), &window, &config).unwrap();
    for (a, b) in plain.force.levels_db().iter().zip(loaded.force.levels_db()) {
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }
    // Samples outside the window do not matter.
    let mut noisy = run(0.0);
    for i in (0..10_000).chain(27_200..40_000) {
        noisy.f[i] += 1e4 * ((i * 7919) % 13) as f64;
    }
    let outside = analyse_model(&noisy.history(), &window, &config).unwrap();
    assert_eq!(outside.force.mean_square, plain.force.mean_square);
    // The transient peaks in the 1 kHz band; the force reference shifts levels by 120 dB.
    let levels = plain.acceleration.levels_db();
    let peak = (0..levels.len())
        .max_by(|&i, &j| levels[i].total_cmp(&levels[j]))
        .unwrap();
    assert_eq!(plain.acceleration.bands[peak].label(), "1k");
    let micro = SignalConfig {
        force_reference_n: 1e-6,
        ..SignalConfig::default()
    };
    let shifted = analyse_model(&run(0.0).history(), &window, &micro).unwrap();
    assert!((shifted.force.overall_db() - plain.force.overall_db() - 120.0).abs() < 1e-9);
}

#[test]
fn bad_input_is_refused_with_its_cause() {
    let config = SignalConfig::default();
    let window = AnalysisWindow::new(0.1, 0.172).unwrap();
    let r = run(0.0);

    let mut h = r.history();
    h.contact_force_n = &r.f[..100];
    assert!(matches!(
        analyse_model(&h, &window, &config),
        Err(SignalError::LengthMismatch { .. })
    ));

    let mut t = r.t.clone();
    t[20_000] += 3e-6;
    let mut h = r.history();
    h.time_s = &t;
    let err = analyse_model(&h, &window, &config).unwrap_err();
    assert!(
        matches!(err, SignalError::NotUniform { index: 19_999, .. }),
        "{err}"
    );

    let late = AnalysisWindow::new(0.3, 0.172).unwrap();
    let err = analyse_model(&r.history(), &late, &config).unwrap_err();
    assert!(err.to_string().contains("the data end earlier"), "{err}");

    let mut f = r.f.clone();
    f[15_000] = f64::NAN;
    let mut h = r.history();
    h.contact_force_n = &f;
    let err = analyse_model(&h, &window, &config).unwrap_err();
    assert!(
        err.to_string()
            .contains("hertz contact_force_n: sample 15000"),
        "{err}"
    );

    // A time step of 1e-4 s has its Nyquist frequency at 5 kHz, below the 5 kHz band's top.
    let coarse: Vec<f64> = r.t.iter().step_by(10).copied().collect();
    let (x, f, a): (Vec<f64>, Vec<f64>, Vec<f64>) = (
        r.x.iter().step_by(10).copied().collect(),
        r.f.iter().step_by(10).copied().collect(),
        r.a.iter().step_by(10).copied().collect(),
    );
    let h = ModelHistory {
        model: "hertz",
        time_s: &coarse,
        wheel_position_m: &x,
        contact_force_n: &f,
        rail_acceleration_m_s2: &a,
    };
    assert!(matches!(
        analyse_model(&h, &window, &config),
        Err(SignalError::AboveNyquist { .. })
    ));
    assert!(AnalysisWindow::new(0.0, -1.0).is_err());
}
