//! Scenario file format: the printed default parses back identically; bad values are refused
//! with their key named; unknown keys are refused.

use railimpact::Scenario;

#[test]
fn printed_default_parses_back_identically() {
    let default = Scenario::default();
    let text = default.to_toml_string();
    let parsed = Scenario::from_toml_str(&text, "printed default").unwrap();
    assert_eq!(parsed, default);
    default.validate().unwrap();
}

#[test]
fn partial_file_takes_defaults() {
    let s = Scenario::from_toml_str("[vehicle]\nspeed_m_s = 20.0\n", "partial").unwrap();
    assert_eq!(s.vehicle.speed_m_s, 20.0);
    assert_eq!(s.support, Scenario::default().support);
}

fn refused(toml: &str) -> String {
    match Scenario::from_toml_str(toml, "test.toml") {
        Ok(_) => panic!("accepted bad scenario:\n{toml}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_values_name_their_key() {
    let cases = [
        ("[vehicle]\nwheel_mass_kg = -600.0", "vehicle.wheel_mass_kg"),
        ("[vehicle]\nspeed_m_s = 0.0", "vehicle.speed_m_s"),
        ("[rail]\nsecond_moment_m4 = 0.0", "rail.second_moment_m4"),
        ("[rail]\npoisson_ratio = 0.7", "rail.poisson_ratio"),
        (
            "[support]\npad_stiffness_n_per_m = -1.0",
            "support.pad_stiffness_n_per_m",
        ),
        ("[support]\npad_width_m = 0.7", "support.pad_width_m"),
        (
            "[support]\nhalf_sleeper_mass_kg = nan",
            "support.half_sleeper_mass_kg",
        ),
        ("[mesh]\nbays = 3", "mesh.bays"),
        (
            "[mesh]\ncoarse_element_length_m = 0.3",
            "mesh.coarse_element_length_m",
        ),
        ("[simulation]\ntime_step_s = 0.01", "simulation.time_step_s"),
        (
            "[simulation]\naccelerometer_position_m = 100.0",
            "simulation.accelerometer_position_m",
        ),
        (
            "[[wheel_surface.flats]]\nshape = \"fresh\"\nlength_m = -0.05",
            "wheel_surface.flats[0].length_m",
        ),
        (
            "[contact.nonhertz]\nmax_iterations = 0",
            "contact.nonhertz.max_iterations",
        ),
        (
            "[contact.nonhertz]\nkink_refinement = 0",
            "contact.nonhertz.kink_refinement",
        ),
        (
            "[contact.nonhertz]\nkink_ratio_limit = 0.0",
            "contact.nonhertz.kink_ratio_limit",
        ),
        ("[signal]\nband_max_hz = 10.0", "signal.band_max_hz"),
    ];
    for (toml, key) in cases {
        let msg = refused(toml);
        assert!(msg.contains(key), "error for {key} does not name it: {msg}");
    }
}

#[test]
fn unknown_keys_and_wrong_types_are_refused_with_location() {
    let msg = refused("[vehicle]\nsped_m_s = 10.0\n");
    assert!(
        msg.contains("sped_m_s") && msg.contains("test.toml"),
        "{msg}"
    );
    let msg = refused("[support]\npad_width_m = \"wide\"\n");
    assert!(msg.contains("pad_width_m"), "{msg}");
    let msg = refused("[mesh]\nend_condition = \"glued\"\n");
    assert!(
        msg.contains("glued") || msg.contains("end_condition"),
        "{msg}"
    );
}

#[test]
fn point_support_is_accepted() {
    let s = Scenario::from_toml_str("[support]\npad_width_m = 0.0\n", "point").unwrap();
    assert_eq!(s.support.pad_width_m, 0.0);
}

#[test]
fn missing_file_names_the_path() {
    let err = Scenario::load(std::path::Path::new("/nonexistent/track.toml")).unwrap_err();
    assert!(err.to_string().contains("/nonexistent/track.toml"));
}

/// Track-section checks added with the track model: odd bay counts, slivers of pad and a
/// modal basis that does not cover the mesh's frequency range are refused with their key.
#[test]
fn track_sections_refuse_inconsistent_values() {
    for (text, key) in [
        ("[mesh]\nbays = 61", "mesh.bays"),
        ("[support]\npad_width_m = 0.0004", "support.pad_width_m"),
        (
            "[modes]\nmax_frequency_hz = 3000.0",
            "modes.max_frequency_hz",
        ),
    ] {
        let err = Scenario::from_toml_str(text, "test")
            .expect_err(text)
            .to_string();
        assert!(err.contains(key), "{text}: {err}");
    }
}
