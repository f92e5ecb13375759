//! The measured-spectrum CSV parser (errors name line and column) and the comparison with a
//! prediction.

use railimpact::scenario::SpectralWindow;
use railimpact::signal::analysis::BandSpectrum;
use railimpact::signal::bands::bands_between;
use railimpact::signal::{MeasuredComparison, MeasuredSpectrum, ModelSpectra};

fn parse(text: &str) -> Result<MeasuredSpectrum, String> {
    MeasuredSpectrum::parse(text.as_bytes(), "meas.csv").map_err(|e| e.to_string())
}

#[test]
fn reads_nominal_exact_and_base2_centres_in_any_order() {
    let text = "# rail accelerometer, dB re 1e-6 m/s^2\n\
                band_centre_hz, level_db\n\
                1000, 120.5\n\
                31.5,90\n\
                # a comment between rows\n\
                1258.9254, 121.0\n\
                1587.4 ,119.25\n";
    let m = parse(text).unwrap();
    let centres: Vec<f64> = m.bands.iter().map(|b| b.band.nominal_centre_hz()).collect();
    assert_eq!(centres, [31.5, 1000.0, 1250.0, 1600.0]);
    let levels: Vec<f64> = m.bands.iter().map(|b| b.level_db).collect();
    assert_eq!(levels, [90.0, 120.5, 121.0, 119.25]);
    // Line numbers are those of the file (comments counted).
    assert_eq!(m.bands[0].line, 4);
    assert_eq!(m.bands[2].line, 6);
}

#[test]
fn errors_name_line_and_column() {
    let cases = [
        ("", "empty file"),
        (
            "freq,level_db\n1000,1\n",
            "line 1, column 1 (band_centre_hz)",
        ),
        (
            "band_centre_hz,level\n1000,1\n",
            "line 1, column 2 (level_db)",
        ),
        (
            "band_centre_hz,level_db\n1000,1\n1250,abc\n",
            "line 3, column 2 (level_db): `abc` is not a number",
        ),
        (
            "band_centre_hz,level_db\n1000,NaN\n",
            "line 2, column 2 (level_db): `NaN` is not a finite",
        ),
        (
            "band_centre_hz,level_db\n1100,3\n",
            "line 2, column 1 (band_centre_hz): 1100 Hz is not a one-third-octave band centre (nearest: 1k Hz",
        ),
        (
            "band_centre_hz,level_db\n-5,3\n",
            "line 2, column 1 (band_centre_hz): -5 Hz",
        ),
        (
            "band_centre_hz,level_db\n1000,3\n1000.5,4\n",
            "line 3, column 1 (band_centre_hz): band 1k Hz given twice (first on line 2)",
        ),
        (
            "band_centre_hz,level_db\n1000,3,4\n",
            "line 2: 3 fields, expected 2",
        ),
        ("band_centre_hz,level_db\n", "no data rows"),
        ("band_centre_hz,level_db,x\n1000,3\n", "header has 3 fields"),
    ];
    for (text, expected) in cases {
        let err = parse(text).unwrap_err();
        assert!(err.starts_with("meas.csv"), "{err}");
        assert!(
            err.contains(expected),
            "{text:?}: `{err}` lacks `{expected}`"
        );
    }
}

fn spectra(model: &str, levels_db: &[f64]) -> ModelSpectra {
    let bands = bands_between(800.0, 1250.0).unwrap();
    let ms: Vec<f64> = levels_db
        .iter()
        .map(|l| 1e-12 * 10f64.powf(l / 10.0))
        .collect();
    let acceleration = BandSpectrum {
        bands: bands.clone(),
        mean_square: ms,
        reference: 1e-6,
    };
    // The force is not compared; any valid spectrum will do.
    let force = BandSpectrum::compute(
        &[0.0, 1.0, 0.0, -1.0].repeat(1000),
        1e4,
        &bands,
        SpectralWindow::Rectangular,
        1.0,
    )
    .unwrap();
    ModelSpectra {
        model: model.into(),
        force,
        acceleration,
    }
}

#[test]
fn comparison_gives_per_band_mean_and_max_difference() {
    let m = parse("band_centre_hz,level_db\n800,100\n1000,110\n1250,105\n4000,90\n").unwrap();
    let predicted = [
        spectra("hertz", &[101.0, 113.0, 105.5]),
        spectra("nonhertz", &[98.0, 110.0, 104.0]),
    ];
    let c = MeasuredComparison::new(&m, &predicted).unwrap();
    let h = &c.models["hertz"];
    let diffs: Vec<f64> = h.bands.iter().map(|b| b.difference_db).collect();
    for (d, e) in diffs.iter().zip([1.0, 3.0, 0.5]) {
        assert!((d - e).abs() < 1e-9, "{diffs:?}");
    }
    assert!((h.mean_difference_db - 1.5).abs() < 1e-9);
    assert!((h.max_abs_difference_db - 3.0).abs() < 1e-9);
    assert_eq!(h.max_abs_difference_band_hz, 1000.0);
    let n = &c.models["nonhertz"];
    assert!((n.mean_difference_db - (-1.0)).abs() < 1e-9);
    assert!((n.mean_abs_difference_db - 1.0).abs() < 1e-9);
    assert!((n.max_abs_difference_db - 2.0).abs() < 1e-9);
    assert_eq!(n.max_abs_difference_band_hz, 800.0);
    assert_eq!(c.ignored_band_centres_hz, [4000.0]);
    // Serialised for summary.json under measured_comparison.models.<name>.
    let json = serde_json::to_value(&c).unwrap();
    assert_eq!(
        json["models"]["hertz"]["bands"][1]["band_centre_hz"],
        1000.0
    );

    let outside = parse("band_centre_hz,level_db\n4000,90\n").unwrap();
    assert!(MeasuredComparison::new(&outside, &predicted).is_err());
}
