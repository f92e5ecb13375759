//! A-weighting against IEC 61672-1:2013 Table 3.

use railimpact::signal::ThirdOctaveBand;
use railimpact::signal::weighting::a_weighting_db;

#[test]
fn a_weighting_matches_iec_61672_table() {
    // IEC 61672-1 Table 3: A-weighting at the nominal frequencies, computed at the exact
    // base-10 frequencies and rounded to 0.1 dB, so the formula must be within 0.05 dB
    // (plus 1e-3 dB for the rounded normalisation constant).
    let table: [(f64, f64); 34] = [
        (10.0, -70.4),
        (12.5, -63.4),
        (16.0, -56.7),
        (20.0, -50.5),
        (25.0, -44.7),
        (31.5, -39.4),
        (40.0, -34.6),
        (50.0, -30.2),
        (63.0, -26.2),
        (80.0, -22.5),
        (100.0, -19.1),
        (125.0, -16.1),
        (160.0, -13.4),
        (200.0, -10.9),
        (250.0, -8.6),
        (315.0, -6.6),
        (400.0, -4.8),
        (500.0, -3.2),
        (630.0, -1.9),
        (800.0, -0.8),
        (1000.0, 0.0),
        (1250.0, 0.6),
        (1600.0, 1.0),
        (2000.0, 1.2),
        (2500.0, 1.3),
        (3150.0, 1.2),
        (4000.0, 1.0),
        (5000.0, 0.5),
        (6300.0, -0.1),
        (8000.0, -1.1),
        (10000.0, -2.5),
        (12500.0, -4.3),
        (16000.0, -6.6),
        (20000.0, -9.3),
    ];
    let mut worst: f64 = 0.0;
    for (nominal, tabulated) in table {
        let band = ThirdOctaveBand::with_centre(nominal).unwrap();
        let a = a_weighting_db(band.centre_hz());
        assert!(
            (a - tabulated).abs() <= 0.051,
            "{nominal} Hz: {a:.3} dB, table {tabulated} dB"
        );
        worst = worst.max((a - tabulated).abs());
    }
    println!("A-weighting: worst deviation from IEC 61672-1 Table 3: {worst:.3} dB");
    assert!(a_weighting_db(1000.0).abs() < 0.01);
}
