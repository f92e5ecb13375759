//! Reliability: bounded work, consistency between keys, messages that blame the primary cause
//! (docs/scenario.md, "Consistency rules, size limits, input files"). Each test is a member (or a neighbour) of one of the four families
//! of hostile input: partial output, unbounded work, accepted nonsense, misplaced blame.

mod common;

use railimpact::Scenario;
use railimpact::geometry::{ContactGeometry, FreshFlat, SurfaceMap, TransverseProfile};
use railimpact::kinematics::RunLayout;
use railimpact::scenario::ScenarioError;
use railimpact::signal::MeasuredSpectrum;
use railimpact::simulation::{Prepared, preflight};
use railimpact::simulation::{hertz_contact, track_spec};
use railimpact::track::TrackModel;

fn scenario(text: &str) -> Scenario {
    Scenario::from_toml_str(text, "t.toml").unwrap_or_else(|e| panic!("{text}: {e}"))
}

fn refused(text: &str) -> String {
    Scenario::from_toml_str(text, "t.toml")
        .expect_err(text)
        .to_string()
}

fn assert_names(message: &str, parts: &[&str]) {
    for p in parts {
        assert!(message.contains(p), "`{p}` missing in: {message}");
    }
}

// ---- Family 2: unbounded work is refused before it starts, naming the keys and the estimate.

#[test]
fn fine_element_or_long_track_is_refused_by_its_dofs() {
    for (text, estimate) in [
        ("[mesh]\nelement_length_m = 1e-5\n", 1.0e6),
        ("[mesh]\nbays = 100000\n", 2.4e6),
    ] {
        let s = scenario(text);
        let e = s.check_run_size().unwrap_err();
        let m = e.to_string();
        assert_names(&m, &["track DOFs", "mesh.element_length_m", "mesh.bays"]);
        assert_names(&m, &["limits.max_track_dofs"]);
        let ScenarioError::TooLarge { estimate: got, .. } = e else {
            panic!("{m}")
        };
        // The estimate is of the right size (2 DOFs per node, elements of the given length).
        assert!(
            got > estimate && got < 1.5 * estimate,
            "{got} vs {estimate}"
        );
        // The same refusal comes before any heavy stage of a run.
        assert!(Prepared::new(s, &common::modal_cache()).is_err());
    }
}

#[test]
fn slow_wheel_or_tiny_time_step_is_refused_by_its_steps() {
    // 1.7e9 steps: (2 pi 0.46 + 0.5) m / (1e-4 m/s x 2e-5 s).
    let e = scenario("[vehicle]\nspeed_m_s = 1e-4\n")
        .check_run_size()
        .unwrap_err()
        .to_string();
    assert_names(
        &e,
        &[
            "1.695e9 time steps",
            "vehicle.speed_m_s = 0.0001",
            "simulation.time_step_s = 0.00002",
        ],
    );
    assert_names(&e, &["limits.max_time_steps"]);
    let e = scenario("[simulation]\ntime_step_s = 1e-9\n")
        .check_run_size()
        .unwrap_err()
        .to_string();
    assert_names(&e, &["time steps", "simulation.time_step_s = 0.000000001"]);
}

#[test]
fn lowest_band_of_a_millihertz_is_refused_by_its_fft_length() {
    let e = scenario("[signal]\nband_min_hz = 0.001\n")
        .check_run_size()
        .unwrap_err()
        .to_string();
    assert_names(
        &e,
        &[
            "FFT length",
            "signal.band_min_hz = 0.001",
            "limits.max_fft_length",
        ],
    );
}

#[test]
fn finest_line_spacing_is_refused_by_its_samples() {
    let s = scenario("[wheel_surface]\nline_spacing_m = 1e-6\n");
    let e = s.check_geometry_size().unwrap_err().to_string();
    assert_names(
        &e,
        &[
            "2.890e6 samples",
            "wheel_surface.line_spacing_m",
            "limits.max_line_samples",
        ],
    );
    // The geometry command refuses it before any work, without creating its directory.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fine.toml");
    std::fs::write(&path, "[wheel_surface]\nline_spacing_m = 1e-6\n").unwrap();
    let out = dir.path().join("out");
    assert!(railimpact::app::geometry_cmd::run(Some(&path), &out).is_err());
    assert!(!out.exists());
}

#[test]
fn fine_contact_grid_is_refused_by_its_elements() {
    let s = scenario("[contact.nonhertz]\nelement_length_m = 1e-5\nelement_width_m = 1e-5\n");
    let h = hertz_contact(&s).unwrap();
    let (a, b) = h.semi_axes_m(s.vehicle.static_load_n);
    let e = s.check_contact_size(a, b).unwrap_err().to_string();
    assert_names(
        &e,
        &[
            "contact.nonhertz.element_length_m",
            "limits.max_contact_elements",
        ],
    );
    // The default grid's estimate is the first box of the default run (777 elements,
    // docs/benchmarks.md) to within the two-element margins' rounding.
    let s = Scenario::default();
    let n = s.check_contact_size(a, b).unwrap();
    eprintln!("default contact grid estimate: {n} elements");
    assert!((700.0..=850.0).contains(&n), "{n}");
}

#[test]
fn limits_are_estimates_of_the_real_sizes_and_can_be_raised() {
    // DOFs: the estimate bounds the mesh from above by at most 10 %.
    for text in [
        "",
        "[mesh]\nelement_length_m = 0.0075\n",
        "[support]\npad_width_m = 0.0\n",
    ] {
        let s = scenario(text);
        let dofs = TrackModel::new(&track_spec(&s)).unwrap().n_dof() as f64;
        let est = s.track_dofs_estimate();
        assert!(est >= dofs && est <= 1.1 * dofs, "{text}: {est} vs {dofs}");
    }
    // Time steps: exactly the run's layout.
    let s = Scenario::default();
    assert_eq!(
        s.time_steps_estimate() as usize,
        RunLayout::new(&s.vehicle, &s.simulation, 1.0).steps
    );
    // A lower limit refuses the default, and the documented key lifts it again.
    let e = scenario("[limits]\nmax_time_steps = 1000\n")
        .check_run_size()
        .unwrap_err()
        .to_string();
    assert_names(&e, &["limits.max_time_steps"]);
    let s = scenario(
        "[limits]\nmax_time_steps = 1000\n[simulation]\ntime_step_s = 1e-3\n\
                      [signal]\nband_max_hz = 100.0\n",
    );
    let e = s.check_run_size();
    assert!(e.is_ok(), "{e:?}");
    assert!(preflight(&Scenario::default()).unwrap().is_empty());
}

// ---- Family 3: nonsense combinations are refused naming the keys, doubtful ones warned.

#[test]
fn far_flat_centre_is_refused_and_near_ones_are_reduced_exactly() {
    let e = refused(
        "[[wheel_surface.flats]]\nshape = \"fresh\"\nlength_m = 0.05\ncentre_arc_m = 1e15\n",
    );
    assert_names(
        &e,
        &["wheel_surface.flats[0].centre_arc_m", "circumferences"],
    );
    // 100 circumferences further the flat is the same flat: reduced modulo 2 pi R (exact to
    // the rounding of C), so the deviation agrees to 1e-12 m at every sample.
    let r = 0.46;
    let c = 2.0 * std::f64::consts::PI * r;
    let near = FreshFlat::new(0.05, r, 0.5).unwrap();
    let far = FreshFlat::new(0.05, r, 0.5 + 100.0 * c).unwrap();
    let neg = FreshFlat::new(0.05, r, 0.5 - 7.0 * c).unwrap();
    for i in 0..2000 {
        let s = 0.45 + i as f64 * 5e-5;
        assert!(
            (near.deviation_m(s) - far.deviation_m(s)).abs() < 1e-12,
            "{s}"
        );
        assert!(
            (near.deviation_m(s) - neg.deviation_m(s)).abs() < 1e-12,
            "{s}"
        );
    }
    assert!((near.deviation_m(0.5) + near.depth_m()).abs() < 1e-15);
}

#[test]
fn travel_per_step_against_the_flat_and_the_contact() {
    let flat = "[[wheel_surface.flats]]\nshape = \"fresh\"\nlength_m = 0.05\n";
    // 700 m/s x 20 us = 14 mm per step: 3.6 steps over the 50 mm flat.
    let e = refused(&format!("[vehicle]\nspeed_m_s = 700.0\n{flat}"));
    assert_names(
        &e,
        &[
            "wheel_surface.flats[0].length_m",
            "vehicle.speed_m_s",
            "simulation.time_step_s",
        ],
    );
    // 150 m/s: 3 mm per step, 16.7 steps over the flat, 3.3 over the 9.9 mm contact: valid
    // but doubtful, two warnings naming the keys.
    let s = scenario(&format!("[vehicle]\nspeed_m_s = 150.0\n{flat}"));
    let w = preflight(&s).unwrap();
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(
        w[0].keys
            .contains(&"wheel_surface.flats[0].length_m".to_string())
    );
    assert!(w[1].message.contains("contact length"), "{}", w[1]);
    // 600 m/s without a theoretical flat: 12 mm per step jumps over the contact patch.
    let e = preflight(&scenario("[vehicle]\nspeed_m_s = 600.0\n"))
        .unwrap_err()
        .to_string();
    assert_names(
        &e,
        &[
            "vehicle.speed_m_s",
            "simulation.time_step_s",
            "contact length",
        ],
    );
    // Roughness with wavelengths shorter than 4 steps: warned.
    let s = scenario(
        "[vehicle]\nspeed_m_s = 60.0\n[wheel_surface.roughness]\nrms_m = 1e-6\nmin_wavelength_m = 0.004\n",
    );
    assert!(s.warnings().iter().any(|w| w.message.contains("roughness")));
}

#[test]
fn mesh_must_represent_the_bands_and_the_bays() {
    // Lowering mesh.max_frequency_hz below the analysed bands is refused...
    let e = refused("[mesh]\nmax_frequency_hz = 100.0\ncoarse_element_length_m = 0.1\n");
    assert_names(&e, &["mesh.max_frequency_hz", "signal.band_max_hz"]);
    // ...and with the bands lowered too, elements longer than a quarter bay still are.
    let e = refused(
        "[mesh]\nmax_frequency_hz = 100.0\ncoarse_element_length_m = 0.4\n\
         [signal]\nband_max_hz = 100.0\n",
    );
    assert_names(
        &e,
        &["mesh.coarse_element_length_m", "support.sleeper_spacing_m"],
    );
}

#[test]
fn band_above_nyquist_and_path_outside_the_fine_zone_are_refused_at_load() {
    let e = refused("[simulation]\ntime_step_s = 1e-4\n");
    assert_names(
        &e,
        &["signal.band_max_hz", "simulation.time_step_s", "Nyquist"],
    );
    let e = refused("[simulation]\nrevolutions = 3.0\n");
    assert_names(
        &e,
        &["simulation.revolutions", "mesh.fine_zone_half_length_m"],
    );
}

// ---- Family 4: the message blames the primary cause, with file, line and column.

#[test]
fn small_wheel_blames_the_radius_and_the_map_not_the_roughness() {
    let s = scenario("[vehicle]\nwheel_radius_m = 0.01\n");
    let e = ContactGeometry::from_scenario(&s).unwrap_err().to_string();
    assert_names(
        &e,
        &[
            "builtin:synthetic-worn-flat",
            "line ",
            "vehicle.wheel_radius_m = 0.01",
            "circumference",
        ],
    );
    assert!(!e.contains("wavelength"), "{e}");
    // A run finds it before the modal basis (geometry is prepared first): the basis that a
    // run would store in an empty cache directory is never computed.
    let cache = tempfile::tempdir().unwrap();
    let e = Prepared::new(s, &railimpact::ModalCache::Dir(cache.path().to_path_buf()))
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("vehicle.wheel_radius_m"), "{e}");
    assert_eq!(entries(cache.path()), Vec::<String>::new());
    // With roughness on, the band is checked against the wheel and says why.
    let e = refused("[vehicle]\nwheel_radius_m = 0.01\n[wheel_surface.roughness]\nrms_m = 1e-6\n");
    assert_names(&e, &["max_wavelength_m", "vehicle.wheel_radius_m"]);
}

#[test]
fn deep_map_row_non_utf8_byte_and_bom_name_the_place() {
    let c = 2.0 * std::f64::consts::PI * 0.46;
    let deep = "s_m,0,0.001\n0,0,0\n0.001,-0.5,0\n0.002,0,0\n";
    let e = SurfaceMap::parse_csv(deep, "deep.csv", c)
        .unwrap_err()
        .to_string();
    assert_names(&e, &["deep.csv", "line 3, column 2", "-0.5 m"]);
    let bad = b"s_m,0,0.001\n0,0,0\n0.001,0,\xff0\n";
    let e = SurfaceMap::parse_csv(bad, "bad.csv", c)
        .unwrap_err()
        .to_string();
    assert_names(&e, &["bad.csv", "line 3, column 3", "UTF-8"]);
    // A byte-order mark before a leading comment: the comment stays a comment.
    let plain = "# measured\ns_m,0,0.001\n0,0,0\n0.001,1e-6,0\n";
    let bom = format!("\u{feff}{plain}");
    assert_eq!(
        SurfaceMap::parse_csv(&bom, "b.csv", c).unwrap(),
        SurfaceMap::parse_csv(plain, "b.csv", c).unwrap()
    );
    let profile = "# crown\ny_m,z_m\n-0.01,1e-4\n0,0\n0.01,1e-4\n";
    assert_eq!(
        TransverseProfile::parse_csv(format!("\u{feff}{profile}"), "p.csv").unwrap(),
        TransverseProfile::parse_csv(profile, "p.csv").unwrap()
    );
    let e = TransverseProfile::parse_csv(b"y_m,z_m\n-0.01,\xfe\n0.01,0\n", "p.csv")
        .unwrap_err()
        .to_string();
    assert_names(&e, &["p.csv", "line 2, column 2", "UTF-8"]);
    let spectrum = "# accelerometer\nband_centre_hz,level_db\n1000,130\n";
    let with_bom = format!("\u{feff}{spectrum}");
    assert_eq!(
        MeasuredSpectrum::parse(with_bom.as_bytes(), "s.csv")
            .unwrap()
            .bands,
        MeasuredSpectrum::parse(spectrum.as_bytes(), "s.csv")
            .unwrap()
            .bands
    );
    let e = MeasuredSpectrum::parse(&b"band_centre_hz,level_db\n1000,\xff\n"[..], "s.csv")
        .unwrap_err()
        .to_string();
    assert_names(&e, &["s.csv", "line 2, column 2", "UTF-8"]);
}

#[test]
fn deep_flats_are_refused_naming_the_flat() {
    // A 0.7 m fresh flat is 0.16 m deep on a 0.46 m wheel.
    let e = refused("[[wheel_surface.flats]]\nshape = \"fresh\"\nlength_m = 0.7\n");
    assert_names(
        &e,
        &[
            "wheel_surface.flats[0].length_m",
            "deep",
            "vehicle.wheel_radius_m",
        ],
    );
    // A rounded one with the conventional depth L^2/(16 R) = 0.067 m too.
    let e = refused("[[wheel_surface.flats]]\nshape = \"rounded\"\nlength_m = 0.7\n");
    assert_names(&e, &["wheel_surface.flats[0].length_m", "deep"]);
    // The paper's flats pass.
    scenario("[[wheel_surface.flats]]\nshape = \"fresh\"\nlength_m = 0.1\n");
}

/// The consistency checks' band edge is the signal module's (IEC 61260-1).
#[test]
fn nyquist_rule_uses_the_analysed_band_edges() {
    use railimpact::signal::bands::bands_between;
    let top = *bands_between(25.0, 5000.0).unwrap().last().unwrap();
    // Just above the edge's Nyquist limit: refused; just below: accepted.
    let h = 0.5 / top.upper_edge_hz();
    refused(&format!("[simulation]\ntime_step_s = {}\n", h * 1.0001));
    scenario(&format!("[simulation]\ntime_step_s = {}\n", h * 0.9999));
}

// ---- Family 1: no partial output when the machine cannot hold what the limits allow.

/// Names in `dir` (none when it does not exist).
fn entries(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|r| {
            r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn buffers_beyond_the_memory_are_refused_with_their_sizes_and_no_staging_is_left() {
    // Every limit lifted and a creeping wheel: 1.695e9 steps (as above), whose histories
    // alone are 2 x 12 x 8 x 1.695e9 = 3.255e11 bytes. The address space is capped at 4 GB
    // (`ulimit -v`) so that the probe fails on any machine, overcommitting or not.
    let dir = tempfile::tempdir().unwrap();
    let path = common::scenario_file(
        dir.path(),
        "creep.toml",
        "[limits]\nmax_time_steps = 1000000000000\nmax_fft_length = 1000000000000\n\
         max_memory_gb = 1e9\n[vehicle]\nspeed_m_s = 1e-4\n",
    );
    let existing = dir.path().join("previous");
    std::fs::create_dir(&existing).unwrap();
    std::fs::write(existing.join("summary.json"), "{}").unwrap();
    for out in [dir.path().join("new"), existing.clone()] {
        let script = "ulimit -v 4000000 && exec \"$0\" run \"$1\" --out \"$2\" --contact hertz";
        let run = std::process::Command::new("sh")
            .args(["-c", script, common::BIN])
            .arg(&path)
            .arg(&out)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{e}");
        assert_names(
            &e,
            &[
                "cannot allocate",
                "3.255e11 for the time histories",
                "1.695e9 steps",
                "rail roughness profile",
                "FFT of length",
                "vehicle.speed_m_s = 0.0001",
                "simulation.time_step_s = 0.00002",
                "simulation.revolutions",
                "limits.max_time_steps",
                "limits.max_memory_gb",
            ],
        );
        assert!(
            !e.contains("panicked") && !e.contains("memory allocation of"),
            "{e}"
        );
    }
    // No staging directory and no new directory; the previous set is untouched.
    assert!(!dir.path().join("new").exists());
    assert_eq!(entries(&existing), ["summary.json"]);
    assert_eq!(
        std::fs::read_to_string(existing.join("summary.json")).unwrap(),
        "{}"
    );
}

// ---- Family 3, continued: keys that contradict each other or the documented rules.

#[test]
fn inverted_wheel_roughness_band_is_refused_even_when_switched_off() {
    for rms in ["0.0", "1e-6"] {
        let e = refused(&format!(
            "[wheel_surface.roughness]\nrms_m = {rms}\nmin_wavelength_m = 0.1\n\
             max_wavelength_m = 0.05\n"
        ));
        assert_names(
            &e,
            &[
                "wheel_surface.roughness.max_wavelength_m",
                "= 0.05",
                "min_wavelength_m = 0.1",
            ],
        );
    }
    // Switched off, a band longer than a small wheel is not blamed (the wheel is).
    scenario("[vehicle]\nwheel_radius_m = 0.01\n[wheel_surface.roughness]\nrms_m = 0.0\n");
}

#[test]
fn noise_bands_above_the_mesh_frequency_are_warned_naming_both_keys() {
    let above = "[noise]\nband_max_hz = 8000.0\n";
    let w = preflight(&scenario(above)).unwrap();
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0].keys, ["noise.band_max_hz", "mesh.max_frequency_hz"]);
    assert_names(&w[0].message, &["8000 Hz", "5000 Hz"]);
    // At the mesh's frequency, or with the noise off: no warning.
    for text in [
        "[noise]\nband_max_hz = 5000.0\n",
        "[noise]\nenabled = false\nband_max_hz = 8000.0\n",
        "[noise]\nband_max_hz = 8000.0\n[mesh]\nmax_frequency_hz = 8000.0\n\
         element_length_m = 0.01\ncoarse_element_length_m = 0.04\n",
    ] {
        assert!(preflight(&scenario(text)).unwrap().is_empty(), "{text}");
    }
}

#[test]
fn roughness_wavelength_off_every_band_centre_is_refused_naming_file_line_and_band() {
    use railimpact::geometry::rail_roughness::BandRoughness;
    // 0.0315 m is 0.4 % below the exact centre 10^(-1.5) m; 0.035 m is 10.7 % above it
    // (and 12 % below 10^(-1.4) = 0.0398 m).
    let e = BandRoughness::parse_csv(
        "# measured\nwavelength_m,level_db\n0.04,3\n0.0315,2\n0.035,1\n",
        "measured.csv",
    )
    .unwrap_err()
    .to_string();
    assert_names(
        &e,
        &[
            "measured.csv",
            "line 5, column 1",
            "10.7 %",
            "band centre 3.1623e-2 m",
            "within 3 %",
        ],
    );
}
