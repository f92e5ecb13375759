//! Track decay rates: EN 15461 Formula 1 on the FE model (lengthened track) and the
//! least-attenuated Floquet wave of one sleeper bay (docs/decay-rates.md).

use railimpact::Scenario;
use railimpact::signal::ThirdOctaveBand;
use railimpact::simulation::track_spec;
use railimpact::track::decay::{
    self, DECAY_POINTS_PER_BAND, DECAY_TRACK_MARGIN_BAYS, DecayRates, EN15461_POSITIONS_BAYS,
    en15461_decay_rate_db_per_m,
};
use railimpact::track::periodic::{SleeperBay, Waves};
use railimpact::track::receptance::transfer_receptance_direct;
use railimpact::track::{TrackModel, TrackSpec};
use std::sync::OnceLock;

/// One-third-octave bands 50 Hz – 5 kHz (index -13 ..= 7): (centre, lower edge, upper edge).
fn bands() -> Vec<(f64, f64, f64)> {
    (-13..=7)
        .map(|index| {
            let b = ThirdOctaveBand { index };
            (b.centre_hz(), b.lower_edge_hz(), b.upper_edge_hz())
        })
        .collect()
}

fn edges() -> Vec<(f64, f64)> {
    bands().iter().map(|b| (b.1, b.2)).collect()
}

/// The default scenario's decay rates, computed once for the tests below.
fn default_rates() -> &'static DecayRates {
    static RATES: OnceLock<DecayRates> = OnceLock::new();
    RATES.get_or_init(|| decay::decay_rates(&TrackSpec::default(), &edges()).unwrap())
}

/// On a uniform grid x_n = n h the Formula 1 sum of e^{-a x} is a geometric series:
/// h/2 + h e^{-ah}/(1 - e^{-ah}) = (h/2) coth(a h / 2), so Formula 1 returns
/// DR tanh(a h/2)/(a h/2) exactly (a = DR / 4.343 per m, the energy decay). 4000 points of
/// 1 cm leave a truncation e^{-a 40 m} < 1e-16 for DR >= 4 dB/m; the comparison is at round-off.
#[test]
fn formula1_on_a_uniform_grid_is_the_geometric_series() {
    let h = 0.01;
    let x: Vec<f64> = (0..4000).map(|n| n as f64 * h).collect();
    for dr in [4.0, 10.0, 30.0] {
        let a = dr / decay::TEN_LG_E_DB;
        let ms: Vec<f64> = x.iter().map(|&x| (-a * x).exp()).collect();
        let got = en15461_decay_rate_db_per_m(&x, &ms);
        let want = dr * (0.5 * a * h).tanh() / (0.5 * a * h);
        assert!((got / want - 1.0).abs() < 1e-12, "DR {dr}: {got} vs {want}");
    }
}

/// On the 29-position grid an exactly exponential field returns its rate within the grid's
/// quadrature error: the midpoint error (a h)^2 / 24 of the 2-, 4- and 6-bay stretches weighted
/// by the energy they hold, plus the truncation e^{-a x_max}; both stay below 1 % for
/// 0.5 <= DR <= 8 dB/m with 0.6 and 0.66 m bays (0.1–0.9 % found). Below that the grid's floor
/// takes over: a flat field returns EN 15461 Formula 2's 4.343 / (x_max + half the last
/// spacing) exactly.
#[test]
fn formula1_returns_the_rate_of_an_exponential_field() {
    for spacing in [0.6, 0.66] {
        let x: Vec<f64> = EN15461_POSITIONS_BAYS.iter().map(|b| b * spacing).collect();
        for dr in [0.5, 1.0, 2.0, 4.0, 8.0] {
            let ms: Vec<f64> = x.iter().map(|&x| 10f64.powf(-dr * x / 10.0)).collect();
            let got = en15461_decay_rate_db_per_m(&x, &ms);
            eprintln!(
                "L {spacing} m, DR {dr} dB/m: Formula 1 {:+.4} %",
                100.0 * (got / dr - 1.0)
            );
            assert!((got / dr - 1.0).abs() < 0.01, "L {spacing}, DR {dr}: {got}");
        }
        let flat = vec![1.0; x.len()];
        let floor = decay::TEN_LG_E_DB / ((66.0 + 6.0) * spacing);
        let got = en15461_decay_rate_db_per_m(&x, &flat);
        assert!((got / floor - 1.0).abs() < 1e-12, "{got} vs {floor}");
    }
}

/// The lengthened track is long enough: making it 1.5 times longer changes no band's
/// Formula 1 value by 2e-4 (measured 4.3e-5, in the worst band).
#[test]
fn fe_decay_rate_does_not_depend_on_the_track_length() {
    let s = Scenario::default();
    let base = default_rates();
    let mut longer = decay::decay_track(&track_spec(&s), DECAY_TRACK_MARGIN_BAYS);
    assert_eq!(longer.mesh.bays, base.track_bays);
    longer.mesh.bays = (3 * base.track_bays).div_ceil(4) * 2;
    let track = TrackModel::new(&longer).unwrap();
    let fe = decay::fe_decay_rates(&track, 0.66, &edges(), DECAY_POINTS_PER_BAND).unwrap();
    let worst = base
        .fe
        .decay_db_per_m
        .iter()
        .zip(&fe.decay_db_per_m)
        .map(|(a, c)| (c / a - 1.0).abs())
        .fold(0.0, f64::max);
    eprintln!("track 1.5 times longer: largest band change {worst:.3e}");
    for (b, (a, c)) in base
        .fe
        .decay_db_per_m
        .iter()
        .zip(&fe.decay_db_per_m)
        .enumerate()
    {
        assert!(
            (c / a - 1.0).abs() < 2e-4,
            "band {}: {a} vs {c}",
            bands()[b].0
        );
    }
}

/// Every band's value is converged in the number of frequencies per band: doubling them moves
/// no band by more than 2 % (the pinned-pinned band at 800 Hz is the slowest: 1.0 % at 32).
#[test]
fn band_values_are_converged_in_frequency_resolution() {
    let s = Scenario::default();
    let base = default_rates();
    let track = TrackModel::new(&decay::decay_track(
        &track_spec(&s),
        DECAY_TRACK_MARGIN_BAYS,
    ))
    .unwrap();
    let fine = decay::fe_decay_rates(&track, 0.66, &edges(), 2 * DECAY_POINTS_PER_BAND).unwrap();
    let bay = SleeperBay::new(&track_spec(&s)).unwrap();
    let fine_floquet =
        decay::floquet_decay_rates(&bay, &edges(), 2 * DECAY_POINTS_PER_BAND).unwrap();
    for (b, band) in bands().iter().enumerate() {
        let (a, c) = (base.fe.decay_db_per_m[b], fine.decay_db_per_m[b]);
        eprintln!(
            "{:.0} Hz: 64 vs 32 per band: FE {:+.3} %, Floquet {:+.3} %",
            band.0,
            100.0 * (c / a - 1.0),
            100.0 * (fine_floquet[b] / base.floquet_db_per_m[b] - 1.0)
        );
        assert!((c / a - 1.0).abs() < 0.02, "FE band {}: {a} vs {c}", band.0);
        let (a, c) = (base.floquet_db_per_m[b], fine_floquet[b]);
        assert!(
            (c / a - 1.0).abs() < 0.02,
            "Floquet band {}: {a} vs {c}",
            band.0
        );
    }
}

/// Formula 1 on a band of single exponential waves, A_i(x) = a_i e^{-beta_i x}, returns the
/// energy-weighted harmonic mean sum |a_i|^2 / sum (|a_i|^2 / DR_i) (docs/decay-rates.md),
/// which `floquet_decay_rates` reports. Field: the least-attenuated wave's accelerance a_i at
/// the force and its rate DR_i from the infinite periodic track at the 32 frequencies of each
/// band 1.6–5 kHz, sampled at the 29 positions; tolerance: the grid's quadrature error for
/// 0.5–8 dB/m (< 1 %, test above; measured 0.6–0.7 %). In the 2.5 kHz band, where |a_i|^2
/// varies by a factor 25 around the stop band's lower edge at 2.47 kHz, the unweighted harmonic
/// mean is 11 % lower (checked > 5 %): the weighting is the matching average.
#[test]
fn formula1_of_a_band_of_waves_is_the_energy_weighted_harmonic_mean() {
    let s = Scenario::default();
    let bay = SleeperBay::new(&track_spec(&s)).unwrap();
    let x: Vec<f64> = EN15461_POSITIONS_BAYS.iter().map(|b| b * 0.66).collect();
    for (b, band) in bands().iter().enumerate().filter(|(_, b)| b.0 > 1500.0) {
        let mut ms = vec![0.0; x.len()];
        let mut inverse_sum = 0.0;
        for f in decay::band_frequencies_hz(band.1, band.2, DECAY_POINTS_PER_BAND) {
            let r = bay.forced_response(f).unwrap();
            let w = 2.0 * std::f64::consts::PI * f;
            let a2 = w.powi(4) * r.least_attenuated_deflection_m_per_n().norm_sqr();
            let dr = r.least_attenuated_decay_db_per_m();
            inverse_sum += 1.0 / dr;
            for (m, &x) in ms.iter_mut().zip(&x) {
                *m += a2 * 10f64.powf(-dr * x / 10.0);
            }
        }
        let got = en15461_decay_rate_db_per_m(&x, &ms);
        let weighted = decay::floquet_decay_rates(&bay, &[(band.1, band.2)], DECAY_POINTS_PER_BAND)
            .unwrap()[0];
        assert!(
            (got / weighted - 1.0).abs() < 0.01,
            "{} Hz: Formula 1 {got} vs weighted mean {weighted}",
            band.0
        );
        let unweighted = DECAY_POINTS_PER_BAND as f64 / inverse_sum;
        eprintln!(
            "{:.0} Hz: Formula 1 vs weighted mean {:+.3} %, unweighted vs weighted {:+.2} %",
            band.0,
            100.0 * (got / weighted - 1.0),
            100.0 * (unweighted / weighted - 1.0)
        );
        if (band.0 - 2512.0).abs() < 5.0 {
            assert!(
                (unweighted / weighted - 1.0).abs() > 0.05,
                "band {b}: {unweighted} vs {weighted}"
            );
        }
    }
}

/// The FE value is Formula 1 on the infinite periodic track: the same positions and band
/// averaging applied to the exact two-wave response of the infinite track to a force at
/// mid-span (`periodic_track_decay_rates`, no finite length, no absorbing zone) agree within
/// 2.5 % in every band 50 Hz – 5 kHz (measured: <= 0.9 % up to 4 kHz, 1.9 % at 5 kHz, where the
/// FE's 15 mm elements near the force meet the cell's 51 mm; the coarse mesh's decay error is
/// 1.1 % at 2 kHz and grows as f^2).
#[test]
fn fe_formula1_is_formula1_on_the_infinite_periodic_track() {
    let r = default_rates();
    let bay = SleeperBay::new(&track_spec(&Scenario::default())).unwrap();
    let exact =
        decay::periodic_track_decay_rates(&bay, Waves::Both, &edges(), DECAY_POINTS_PER_BAND)
            .unwrap();
    for (b, band) in bands().iter().enumerate() {
        let (fe, inf) = (r.fe.decay_db_per_m[b], exact[b]);
        eprintln!(
            "{:.0} Hz: FE vs infinite track {:+.3} %",
            band.0,
            100.0 * (fe / inf - 1.0)
        );
        assert!(
            (fe / inf - 1.0).abs() < 0.025,
            "{} Hz: FE {fe} vs infinite track {inf}",
            band.0
        );
    }
}

/// Where a single wave dominates the two columns agree: within 5 % from 3.15 kHz up. In the
/// 2 and 2.5 kHz bands Formula 1 differs from the least-attenuated wave by physics that the
/// infinite periodic track predicts without the FE model: its Formula 1 is +9.0 % and -5.9 %
/// off the wave's rate (the near-field wave raises |A(0)|^2 by 21 % at 2 kHz, the wave's shape
/// within the bay seen by the quarter-bay positions lowers the value by 8.5 %; at 2.5 kHz the
/// near-field wave interferes destructively at the force from the stop band's lower edge,
/// 2.46 kHz, to 2.85 kHz). Checked: that predicted difference exceeds 5 %, and the FE
/// difference equals it within 2.5 points (the previous test's bound; measured +8.0 % and
/// -5.5 %). Below, the two differ by design: checked large at 630 Hz and 1 kHz (the issue's
/// 30–80 %).
#[test]
fn columns_agree_where_one_wave_dominates() {
    let r = default_rates();
    let bay = SleeperBay::new(&track_spec(&Scenario::default())).unwrap();
    let exact =
        decay::periodic_track_decay_rates(&bay, Waves::Both, &edges(), DECAY_POINTS_PER_BAND)
            .unwrap();
    for (b, band) in bands().iter().enumerate() {
        let (fe, fl) = (r.fe.decay_db_per_m[b], r.floquet_db_per_m[b]);
        let rel = fe / fl - 1.0;
        eprintln!(
            "{:.0} Hz: FE vs Floquet {:+.2} %, infinite track vs Floquet {:+.2} %",
            band.0,
            100.0 * rel,
            100.0 * (exact[b] / fl - 1.0)
        );
        if band.0 > 3000.0 {
            assert!(rel.abs() < 0.05, "{} Hz: FE {fe} vs Floquet {fl}", band.0);
        } else if band.0 > 1900.0 {
            let predicted = exact[b] / fl - 1.0;
            assert!(predicted.abs() > 0.05, "{} Hz: {predicted}", band.0);
            assert!(
                (rel - predicted).abs() < 0.025,
                "{} Hz: FE {fe} vs Floquet {fl}, predicted {predicted}",
                band.0
            );
        }
        if (band.0 - 631.0).abs() < 5.0 || (band.0 - 1000.0).abs() < 5.0 {
            assert!(rel.abs() > 0.3, "{} Hz: FE {fe} vs Floquet {fl}", band.0);
        }
    }
}

/// The Floquet wave is the decay of the FE field far from the force: per frequency, the
/// least-squares slope of the FE mid-span levels 20 lg|w(nL)| over bays n = 20..=60 matches
/// the least-attenuated wave within 1 % (the issue asks 5 %). The track is the 1.5 times longer
/// one: on the production decay track the slow wave at the stop-band edge near 2.46 kHz is
/// reflected enough by the absorbing zones to tilt the fit by 2.7 % at 2456 Hz (Formula 1,
/// dominated by the first 10 dB of decay, moves < 0.01 %); with 1.5 times the bays the worst
/// difference is 0.07 %. Frequencies: 4 per band of 1.25–5 kHz and 125–160 Hz, where the field
/// 60 bays out stays far above round-off (Floquet rate < 5 dB/m, < 200 dB down).
#[test]
fn floquet_matches_the_far_field_of_the_fe_track() {
    let s = Scenario::default();
    let mut longer = decay::decay_track(&track_spec(&s), DECAY_TRACK_MARGIN_BAYS);
    longer.mesh.bays = (3 * longer.mesh.bays).div_ceil(4) * 2;
    let track = TrackModel::new(&longer).unwrap();
    let bay = SleeperBay::new(&track_spec(&s)).unwrap();
    let spacing = s.support.sleeper_spacing_m;
    let freqs: Vec<f64> = bands()
        .iter()
        .filter(|b| (b.0 > 1200.0 && b.0 < 5500.0) || (b.0 > 120.0 && b.0 < 170.0))
        .flat_map(|b| decay::band_frequencies_hz(b.1, b.2, 4))
        .collect();
    let xs: Vec<f64> = (20..=60).map(|n| n as f64 * spacing).collect();
    let pairs: Vec<(f64, f64)> = xs.iter().map(|&x| (x, 0.0)).collect();
    let h = transfer_receptance_direct(&track, &pairs, &freqs).unwrap();
    let mx = xs.iter().sum::<f64>() / xs.len() as f64;
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let mut worst: f64 = 0.0;
    for (i, &f) in freqs.iter().enumerate() {
        let ys: Vec<f64> = h[i].iter().map(|z| 20.0 * z.norm().log10()).collect();
        let my = ys.iter().sum::<f64>() / ys.len() as f64;
        let slope = xs
            .iter()
            .zip(&ys)
            .map(|(x, y)| (x - mx) * (y - my))
            .sum::<f64>()
            / sxx;
        let floquet = bay.least_attenuated_decay_db_per_m(f).unwrap();
        assert!(floquet < 5.0, "{f} Hz: {floquet} dB/m");
        let rel = (floquet / -slope - 1.0).abs();
        worst = worst.max(rel);
        assert!(rel < 0.01, "{f} Hz: fit {} vs Floquet {floquet}", -slope);
    }
    eprintln!(
        "worst relative difference {worst:.2e} over {} frequencies",
        freqs.len()
    );
}

/// `railimpact receptance` writes `decay_rate.csv` with the exact header, one row per band
/// containing --fmin .. --fmax (nominal centres), the same values as the library call, and the
/// plots.
#[test]
fn receptance_command_writes_the_decay_rates() {
    use railimpact::app::receptance_cmd::{DECAY_CSV_HEADER, ReceptanceOptions, run};
    let dir = tempfile::tempdir().unwrap();
    let opts = ReceptanceOptions {
        out_dir: dir.path().to_path_buf(),
        fmin_hz: 1000.0,
        fmax_hz: 5000.0,
        points: 4,
    };
    let rep = run(None, &opts).unwrap();
    let text = std::fs::read_to_string(dir.path().join("decay_rate.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(DECAY_CSV_HEADER));
    assert_eq!(
        DECAY_CSV_HEADER,
        "band_centre_hz,decay_db_per_m,floquet_db_per_m"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let centres: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(
        centres,
        [
            1000.0, 1250.0, 1600.0, 2000.0, 2500.0, 3150.0, 4000.0, 5000.0
        ]
    );
    let all = default_rates();
    for (i, r) in rows.iter().enumerate() {
        // Bands 1 kHz.. are indices 13.. of the 50 Hz – 5 kHz set.
        assert_eq!(r[1], all.fe.decay_db_per_m[13 + i]);
        assert_eq!(r[2], all.floquet_db_per_m[13 + i]);
    }
    assert_eq!(rep.decay.track_bays, 182);
    for f in ["decay_rate.png", "decay_rate.svg", "receptance.csv"] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
}
