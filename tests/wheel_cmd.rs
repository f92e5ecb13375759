//! `[wheel]` keys, cross-section files, the `railimpact wheel` command and the wheel's modal
//! cache: every bad input refused with its key or file, line and column, nothing written.

use railimpact::Scenario;
use railimpact::wheel::{WheelError, WheelModalBasis, WheelSection, WheelSpec};
use std::path::Path;

fn section_err(text: &str) -> String {
    match WheelSection::from_csv_str(text, "sec.csv") {
        Err(WheelError::Section(m)) => m,
        other => panic!("expected a section error, got {other:?}"),
    }
}

#[test]
fn cross_section_errors_name_file_line_and_column() {
    let cases = [
        ("r,z\n0.1,0\n", "line 1, column 1"),
        ("r_m,z_m\n0.1,0\n0.2,0\n0.2,x\n", "line 4, column 2"),
        ("# c\nr_m,z_m\n0.1,0\n0.2\n", "line 4"),
        ("r_m,z_m\n-0.1,0\n0.2,0\n0.2,1\n", "line 2, column 1"),
        (
            "r_m,z_m,part\n0.1,0,bore\n0.2,0,wheel\n0.2,1,hub\n",
            "line 3, column 3",
        ),
        ("r_m,z_m\n0.1,0\n0.2,0\n", "at least 3"),
        ("r_m,z_m\n0.1,0\n0.2,0.1\n0.2,0\n0.1,0.1\n", "intersect"),
        ("r_m,z_m\n0.1,0\n0.1,0\n0.2,0\n0.2,1\n", "coincide"),
        ("r_m,z_m\nnan,0\n0.2,0\n0.2,1\n", "line 2, column 1"),
        ("", "empty file"),
    ];
    for (text, want) in cases {
        let m = section_err(text);
        assert!(
            m.contains("sec.csv")
                || want == "at least 3"
                || want == "intersect"
                || want == "coincide",
            "{m}"
        );
        assert!(m.contains(want), "{text:?}: {m}");
    }
    // Both orientations and a repeated first vertex are accepted, with the same area.
    let ccw = WheelSection::from_csv_str("r_m,z_m\n0.1,0\n0.2,0\n0.2,0.1\n0.1,0.1\n", "a").unwrap();
    let cw = WheelSection::from_csv_str("r_m,z_m\n0.1,0\n0.1,0.1\n0.2,0.1\n0.2,0\n0.1,0\n", "b")
        .unwrap();
    assert_eq!(ccw.area_and_volume(), cw.area_and_volume());
    assert!((ccw.area_and_volume().0 - 0.01).abs() < 1e-15);
}

fn scenario_err(toml: &str) -> String {
    match Scenario::from_toml_str(toml, "test.toml") {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted: {toml}"),
    }
}

#[test]
fn wheel_keys_are_validated() {
    for (toml, key) in [
        ("[wheel]\nmodel = \"elastic\"", "model"),
        ("[wheel]\nbore = \"glued\"", "bore"),
        (
            "[wheel]\ncross_section = \"builtin:other\"",
            "wheel.cross_section",
        ),
        ("[wheel]\ncross_section = \"\"", "wheel.cross_section"),
        (
            "[wheel]\nyoungs_modulus_pa = -1.0",
            "wheel.youngs_modulus_pa",
        ),
        ("[wheel]\npoisson_ratio = 0.6", "wheel.poisson_ratio"),
        ("[wheel]\ndensity_kg_m3 = 0.0", "wheel.density_kg_m3"),
        ("[wheel]\nmax_frequency_hz = 0.0", "wheel.max_frequency_hz"),
        (
            "[wheel]\nmax_nodal_diameters = \"many\"",
            "max_nodal_diameters",
        ),
        ("[wheel]\nmax_nodal_diameters = -2", "max_nodal_diameters"),
        ("[wheel]\nelement_size_m = 1.0", "wheel.element_size_m"),
        ("[wheel]\ndamping_ratio_n0 = -0.1", "wheel.damping_ratio_n0"),
        ("[wheel]\ndamping_ratio_n1 = 0.9", "wheel.damping_ratio_n1"),
        (
            "[wheel]\ndamping_ratio_n_ge2 = nan",
            "wheel.damping_ratio_n_ge2",
        ),
        ("[wheel]\ncontact_z_m = inf", "wheel.contact_z_m"),
        ("[wheel]\ncolour = 1", "colour"),
        (
            "[contact]\nwheel_youngs_modulus_pa = 2.1e11",
            "wheel.youngs_modulus_pa",
        ),
        (
            "[contact]\nwheel_poisson_ratio = 0.3",
            "wheel.poisson_ratio",
        ),
    ] {
        let m = scenario_err(toml);
        assert!(m.contains(key), "{toml}: {m}");
    }
    let s = Scenario::from_toml_str("[wheel]\nmax_nodal_diameters = 7\nmodel = \"rigid\"", "t")
        .unwrap();
    assert_eq!(
        s.wheel.max_nodal_diameters,
        railimpact::scenario::MaxNodalDiameters::Order(7)
    );
    // The template parses back to the same scenario, [wheel] included.
    let back = Scenario::from_toml_str(&s.to_toml_string(), "back").unwrap();
    assert_eq!(back, s);
}

#[test]
fn contact_point_and_radius_are_checked() {
    let mut s = Scenario::default();
    s.wheel.contact_z_m = 0.5;
    let e = WheelSpec::from_scenario(&s).unwrap_err().to_string();
    assert!(e.contains("wheel.contact_z_m"), "{e}");
    s.wheel.contact_z_m = 0.01; // on the flange
    let e = WheelSpec::from_scenario(&s).unwrap_err().to_string();
    assert!(
        e.contains("flange") && e.contains("wheel.contact_z_m"),
        "{e}"
    );
    let mut s = Scenario::default();
    s.vehicle.wheel_radius_m = 0.45;
    let e = WheelSpec::from_scenario(&s).unwrap_err().to_string();
    assert!(
        e.contains("vehicle.wheel_radius_m") && e.contains("wheel.contact_z_m"),
        "{e}"
    );
    s.wheel.model = railimpact::scenario::WheelModelKind::Rigid;
    assert!(WheelSpec::from_scenario(&s).is_ok());
    assert!(WheelSpec::from_scenario(&Scenario::default()).is_ok());
}

fn run_cmd(
    dir: &Path,
    scenario: Option<&Path>,
) -> anyhow::Result<railimpact::app::wheel_cmd::WheelReport> {
    railimpact::app::wheel_cmd::run(scenario, &dir.join("out"), true)
}

#[test]
fn wheel_command_writes_its_files_or_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    // A bad cross-section file: error names the file and the line; no output directory.
    let csv = tmp.path().join("bad.csv");
    std::fs::write(&csv, "r_m,z_m\n0.1,0\n0.2,zero\n0.2,0.1\n").unwrap();
    let sc = tmp.path().join("s.toml");
    std::fs::write(&sc, "[wheel]\ncross_section = \"bad.csv\"\n").unwrap();
    let e = format!("{:#}", run_cmd(tmp.path(), Some(&sc)).unwrap_err());
    assert!(
        e.contains("bad.csv") && e.contains("line 3, column 2"),
        "{e}"
    );
    assert!(!tmp.path().join("out").join("wheel_modes.csv").exists());
    // A coarse valid run writes the whole set with the fixed column names.
    std::fs::write(
        &sc,
        "[wheel]\nelement_size_m = 0.02\nmax_frequency_hz = 3000.0\n",
    )
    .unwrap();
    let rep = run_cmd(tmp.path(), Some(&sc)).unwrap();
    for f in &rep.files {
        assert!(f.exists(), "{} missing", f.display());
    }
    let modes = std::fs::read_to_string(tmp.path().join("out/wheel_modes.csv")).unwrap();
    assert!(modes.starts_with(
        "frequency_hz,nodal_diameters,nodal_circles,family,modal_mass_radial_kg,modal_mass_axial_kg,damping_ratio"
    ));
    assert_eq!(modes.lines().count(), rep.basis.modes().len() + 1);
    let rec = std::fs::read_to_string(tmp.path().join("out/wheel_receptance.csv")).unwrap();
    assert_eq!(
        rec.lines().count(),
        railimpact::app::wheel_cmd::RECEPTANCE_POINTS + 1
    );
    // A later failing run leaves the previous set in place.
    std::fs::write(&sc, "[wheel]\ncontact_z_m = 0.01\n").unwrap();
    assert!(run_cmd(tmp.path(), Some(&sc)).is_err());
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("out/wheel_modes.csv")).unwrap(),
        modes
    );
}

#[test]
fn cache_round_trips_bit_for_bit_and_rejects_corrupt_files() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = Scenario::default();
    s.wheel.element_size_m = 0.02;
    s.wheel.max_frequency_hz = 3000.0;
    s.modes.cache_dir = tmp.path().display().to_string();
    let spec = WheelSpec::from_scenario(&s).unwrap();
    let (a, st) = WheelModalBasis::load_or_compute(&spec, Some(tmp.path())).unwrap();
    assert!(
        matches!(st, railimpact::disk_cache::CacheStatus::Stored(_)),
        "{st}"
    );
    let (b, st) = WheelModalBasis::load_or_compute(&spec, Some(tmp.path())).unwrap();
    let railimpact::disk_cache::CacheStatus::Hit(path) = st else {
        panic!("{st}")
    };
    assert_eq!(a, b);
    let mut bytes = std::fs::read(&path).unwrap();
    let k = bytes.len() / 2;
    bytes[k] ^= 1;
    std::fs::write(&path, &bytes).unwrap();
    let (c, st) = WheelModalBasis::load_or_compute(&spec, Some(tmp.path())).unwrap();
    assert!(
        matches!(st, railimpact::disk_cache::CacheStatus::Replaced(_, ref why) if why.contains("checksum")),
        "{st}"
    );
    assert_eq!(a, c);
    // Damping is applied on reading: no recomputation, new ratios.
    s.wheel.damping_ratio_n_ge2 = 2e-4;
    let spec2 = WheelSpec::from_scenario(&s).unwrap();
    let (d, st) = WheelModalBasis::load_or_compute(&spec2, Some(tmp.path())).unwrap();
    assert!(
        matches!(st, railimpact::disk_cache::CacheStatus::Hit(_)),
        "{st}"
    );
    assert!(
        d.modes()
            .iter()
            .filter(|m| m.nodal_diameters >= 2)
            .all(|m| m.damping_ratio == 2e-4)
    );
    // `railimpact cache clear` removes the wheel's file with the track's.
    assert_eq!(railimpact::disk_cache::clear(tmp.path()).unwrap(), 1);
    assert!(!path.exists());
}

#[test]
fn builtin_section_file_is_valid_and_plausible() {
    let s = WheelSection::generic_920();
    let (area, vol) = s.area_and_volume();
    assert!(area > 0.0);
    let mass = 7850.0 * vol;
    assert!((300.0..400.0).contains(&mass), "mass {mass}");
    assert_eq!(s.bore_radius_m(), 0.1);
    let (p, _) = s.outer_point_at(0.070).unwrap();
    assert!((p[0] - 0.46).abs() < 1e-12);
}
