//! The scenario as an editable TOML template: every section and key preceded by a comment
//! saying what it is (unit, allowed values), and, when the scenario has no theoretical flat, a
//! commented `[[wheel_surface.flats]]` example to uncomment. The text parses back to the same
//! scenario. `railimpact scenario` prints it; the Python package's `default_scenario()` returns
//! it.

use crate::Scenario;

/// One comment per section, by its dotted name.
const SECTION_NOTES: &[(&str, &str)] = &[
    ("vehicle", "Wheel, load and speed (paper Table 1)."),
    (
        "rail",
        "Rail section and material (50.9 kg/m rail of the paper).",
    ),
    (
        "support",
        "Discrete supports at every sleeper: pad, half sleeper, ballast.",
    ),
    (
        "mesh",
        "Finite-element mesh of the rail: sleepers at x = (j + 1/2) L, x = 0 at mid-span.",
    ),
    (
        "modes",
        "Complex modal reduction of the track and its cache.",
    ),
    (
        "wheel_surface",
        "Wheel running surface r(s, y): measured map + theoretical flats + roughness.",
    ),
    (
        "wheel_surface.roughness",
        "Random Gaussian roughness, spectrum flat in 1/3-octave bands (off when rms_m = 0).",
    ),
    (
        "wheel_surface.flats",
        "A theoretical flat (one [[wheel_surface.flats]] table per flat).",
    ),
    (
        "profiles",
        "Transverse profiles of wheel and rail at the nominal contact point.",
    ),
    (
        "contact",
        "Contact models (the wheel's elastic constants are in [wheel]).",
    ),
    (
        "contact.hertz",
        "Hertz model input: running line -> curvature processing -> mattress filter.",
    ),
    (
        "contact.nonhertz",
        "Non-Hertz influence-coefficient model: grid and solver.",
    ),
    (
        "simulation",
        "Time stepping, run length, where the flat strikes, the accelerometer.",
    ),
    (
        "signal",
        "Spectral analysis over the window (one-third-octave bands).",
    ),
    (
        "noise",
        "Sound power of one rail and its half sleepers (docs/noise.md).",
    ),
    (
        "noise.receiver",
        "The pass-by microphone beside the modelled rail (docs/passby.md).",
    ),
    (
        "limits",
        "Largest work a run may ask for, checked before each heavy stage (raise to override).",
    ),
    (
        "wheel",
        "The wheel: rigid mass or flexible axisymmetric finite-element wheel (docs/wheel.md).",
    ),
];

/// One comment per key, by its dotted name (section.key).
const KEY_NOTES: &[(&str, &str)] = &[
    (
        "vehicle.speed_m_s",
        "vehicle speed V, m/s (16.8056 = 60.5 km/h)",
    ),
    ("vehicle.wheel_mass_kg", "wheel (unsprung) mass M_w, kg"),
    ("vehicle.static_load_n", "static preload F0, N"),
    ("vehicle.wheel_radius_m", "nominal rolling radius R, m"),
    ("rail.youngs_modulus_pa", "Young's modulus E, Pa"),
    (
        "rail.poisson_ratio",
        "Poisson's ratio nu, dimensionless; G = E / (2 (1 + nu))",
    ),
    ("rail.density_kg_m3", "density rho, kg/m^3"),
    ("rail.area_m2", "cross-section area A, m^2"),
    ("rail.second_moment_m4", "second moment of area I, m^4"),
    (
        "rail.shear_coefficient",
        "Timoshenko shear coefficient kappa, dimensionless",
    ),
    (
        "rail.loss_factor",
        "rail structural loss factor, dimensionless (receptance only)",
    ),
    ("support.sleeper_spacing_m", "sleeper spacing L, m"),
    ("support.half_sleeper_mass_kg", "half-sleeper mass m_s, kg"),
    (
        "support.pad_stiffness_n_per_m",
        "pad stiffness k_p (total, spread over the pad width), N/m",
    ),
    ("support.pad_damping_n_s_per_m", "pad damping c_p, N s/m"),
    ("support.pad_width_m", "pad width L_p, m; 0 = point support"),
    (
        "support.ballast_stiffness_n_per_m",
        "ballast stiffness k_b per half sleeper, N/m",
    ),
    (
        "support.ballast_damping_n_s_per_m",
        "ballast damping c_b per half sleeper, N s/m",
    ),
    ("mesh.bays", "number of sleeper bays (even, >= 10)"),
    (
        "mesh.element_length_m",
        "largest element length in the fine zone (the wheel's path), m",
    ),
    (
        "mesh.fine_zone_half_length_m",
        "fine zone |x| <= this, m (the wheel's path must lie inside)",
    ),
    (
        "mesh.coarse_element_length_m",
        "largest element length far from the wheel, m",
    ),
    (
        "mesh.end_condition",
        "rail ends: \"free\", \"pinned\" (w = 0) or \"clamped\" (w = 0, rotation 0)",
    ),
    (
        "mesh.absorbing_length_m",
        "length of the absorbing zone at each rail end, m; 0 = plain finite rail",
    ),
    (
        "mesh.absorbing_damping_per_s",
        "peak damping rate gamma_max of the absorbing zones, 1/s",
    ),
    (
        "mesh.max_frequency_hz",
        "highest frequency the mesh must represent, Hz",
    ),
    (
        "modes.max_frequency_hz",
        "keep undamped modes up to this frequency, Hz (>= mesh.max_frequency_hz)",
    ),
    (
        "modes.cache",
        "reuse a cached modal basis with the same track (true/false)",
    ),
    (
        "modes.cache_dir",
        "cache directory; \"\" = $XDG_CACHE_HOME/railimpact or ~/.cache/railimpact",
    ),
    (
        "wheel_surface.measured_map",
        "measured map CSV (relative to this file), \"builtin:synthetic-worn-flat\", or \"\" for none",
    ),
    (
        "wheel_surface.line_spacing_m",
        "arc spacing of the Hertz input (running line, trajectory, mattress), m; <= 1 mm",
    ),
    (
        "wheel_surface.roughness.rms_m",
        "rms amplitude, m; 0 = no roughness",
    ),
    (
        "wheel_surface.roughness.min_wavelength_m",
        "shortest wavelength, m",
    ),
    (
        "wheel_surface.roughness.max_wavelength_m",
        "longest wavelength, m",
    ),
    (
        "wheel_surface.roughness.seed",
        "random seed (the same seed gives the same surface)",
    ),
    (
        "wheel_surface.flats.shape",
        "\"fresh\" (exact chord) or \"rounded\" (raised cosine, worn)",
    ),
    (
        "wheel_surface.flats.length_m",
        "chord L (fresh) or arc length L_r (rounded), m",
    ),
    (
        "wheel_surface.flats.depth_m",
        "depth of a rounded flat, m; 0 = L_r^2 / (16 R); ignored for a fresh flat",
    ),
    (
        "wheel_surface.flats.centre_arc_m",
        "arc length s of the flat's centre (deepest point) on the wheel, m",
    ),
    (
        "profiles.wheel_profile",
        "\"cylindrical\" or a CSV path (y_m,z_m: reduction of rolling radius)",
    ),
    (
        "profiles.rail_profile",
        "\"crown\" (circle of rail_crown_radius_m) or a CSV path (y_m,z_m: drop of the head)",
    ),
    ("profiles.rail_crown_radius_m", "rail crown radius, m"),
    (
        "profiles.running_line_y_m",
        "nominal contact point in the measured map's y coordinate, m",
    ),
    (
        "contact.hertz.curvature_processing",
        "use the rigid-wheel centre trajectory (true/false)",
    ),
    (
        "contact.hertz.mattress_filter",
        "apply the 2D mattress contact filter (true/false)",
    ),
    (
        "contact.nonhertz.element_length_m",
        "element size dx along the rail, m",
    ),
    (
        "contact.nonhertz.element_width_m",
        "element size dy across the rail, m",
    ),
    (
        "contact.nonhertz.solver",
        "\"cg\" (CG-FFT) or \"active-set\" (the paper's matrix inversion, small grids)",
    ),
    (
        "contact.nonhertz.tolerance",
        "relative residual of the solver, dimensionless",
    ),
    (
        "contact.nonhertz.max_iterations",
        "CG iterations / active-set passes; reaching it is an error",
    ),
    (
        "contact.nonhertz.search_half_length_m",
        "cold search window for min h: |x| <= this, m",
    ),
    (
        "contact.nonhertz.search_half_width_m",
        "cold search window for min h: |y| <= this, m",
    ),
    (
        "contact.nonhertz.kink_refinement",
        "largest refinement along x of a solve with a kink of h in contact (1: none)",
    ),
    (
        "contact.nonhertz.kink_ratio_limit",
        "largest kink ratio s dx / d left unrefined (error ~0.4 % at 0.2)",
    ),
    ("simulation.time_step_s", "time step h, s"),
    (
        "simulation.revolutions",
        "wheel revolutions in the output window (the paper: 1)",
    ),
    (
        "simulation.run_in_m",
        "distance rolled before the window (start-up from static equilibrium), m",
    ),
    (
        "simulation.flat_impact_position_m",
        "position x where the flat's centre reaches the rail, m (0 = mid-span)",
    ),
    (
        "simulation.accelerometer_position_m",
        "position x of the rail accelerometer, m",
    ),
    (
        "signal.band_min_hz",
        "lowest one-third-octave band (the band holding this), Hz",
    ),
    (
        "signal.band_max_hz",
        "highest band, Hz (its upper edge below 1 / (2 time_step_s))",
    ),
    (
        "signal.force_reference_n",
        "reference of force levels, N (ISO 1683: 1e-6)",
    ),
    (
        "signal.acceleration_reference_m_s2",
        "reference of acceleration levels, m/s^2",
    ),
    (
        "signal.window",
        "window over the analysis interval: \"rectangular\" or \"hann\"",
    ),
    (
        "noise.enabled",
        "compute the vibration field and sound power: true or false",
    ),
    (
        "noise.air_density_kg_m3",
        "air density rho0, kg/m^3 (0.5 to 2)",
    ),
    (
        "noise.sound_speed_m_s",
        "speed of sound c0, m/s (250 to 450)",
    ),
    (
        "noise.rail_radiation",
        "rail radiation: \"wavenumber\" (2.5D, supersonic components) or \"2d\"",
    ),
    (
        "noise.rail_radiating_width_m",
        "vertical radiating width b of the rail, m",
    ),
    (
        "noise.rail_equivalent_radius_m",
        "radius a of the cylinder standing for the rail in sigma_2D, m",
    ),
    (
        "noise.sleeper_radiating_area_m2",
        "exposed area of one half sleeper, m^2 (baffled piston)",
    ),
    ("noise.band_min_hz", "lowest noise band centre, Hz"),
    ("noise.band_max_hz", "highest noise band centre, Hz"),
    (
        "noise.roughness",
        "combined wheel/rail roughness in the contact gap: \"iso3095\", \"none\" or a CSV wavelength_m,level_db (dB re 1 um; relative to this file)",
    ),
    (
        "noise.roughness_seed",
        "seed of the roughness profile's random phases",
    ),
    (
        "noise.baseline",
        "also run without the measured map and flats (rolling-noise baseline, true/false)",
    ),
    (
        "noise.train_length_m",
        "train length for the pass-by time T_p = L / V of L_Aeq, m",
    ),
    (
        "noise.far_side",
        "far rail and wheel in the pass-by: \"same\" (the same flat), \"baseline\" (rolling noise) or \"none\"",
    ),
    (
        "noise.receiver.distance_m",
        "microphone distance from the track centre line, m",
    ),
    (
        "noise.receiver.rail_offset_m",
        "modelled rail's distance from the track centre line, m",
    ),
    (
        "noise.receiver.height_m",
        "microphone height above the rail head, m",
    ),
    (
        "noise.receiver.ground",
        "\"reflecting\" (rigid ground, +3 dB image) or \"free\" (free field)",
    ),
    (
        "limits.max_track_dofs",
        "largest estimated number of track DOFs",
    ),
    (
        "limits.max_time_steps",
        "largest number of time steps of a run",
    ),
    (
        "limits.max_fft_length",
        "largest FFT length of the band analysis",
    ),
    (
        "limits.max_contact_elements",
        "largest estimated number of non-Hertz potential-contact elements",
    ),
    (
        "limits.max_line_samples",
        "largest number of running-line samples around the wheel",
    ),
    (
        "limits.max_memory_gb",
        "largest estimated memory of any one stage, GB",
    ),
    (
        "wheel.model",
        "\"flexible\" (rigid mass vehicle.wheel_mass_kg plus the modes of the wheel clamped at \
         its bore, in series at the contact) or \"rigid\" (the paper's mass alone)",
    ),
    (
        "wheel.cross_section",
        "\"builtin:generic-920\" or a CSV path (r_m,z_m[,part]; relative to this file)",
    ),
    (
        "wheel.bore",
        "\"clamped\" (rigid axle: no displacement on the bore) or \"free\"",
    ),
    (
        "wheel.contact_z_m",
        "axial position of the running circle on the tread, m in the section's z; its \
         radius must equal vehicle.wheel_radius_m within 1 mm (flexible model)",
    ),
    (
        "wheel.youngs_modulus_pa",
        "wheel Young's modulus, Pa (also the contact models')",
    ),
    (
        "wheel.poisson_ratio",
        "wheel Poisson's ratio, dimensionless, 0 to 0.499 (also the contact models')",
    ),
    ("wheel.density_kg_m3", "wheel density, kg/m^3"),
    (
        "wheel.max_frequency_hz",
        "modes of the wheel up to this frequency, Hz (1 to 1e5)",
    ),
    (
        "wheel.max_nodal_diameters",
        "highest circumferential order n: \"auto\" (until no mode below the limit is \
         missed) or an integer 0 to 1000",
    ),
    (
        "wheel.element_size_m",
        "element size of the cross-section's 6-node triangles, m (1e-4 to 0.1)",
    ),
    (
        "wheel.damping_ratio_n0",
        "modal damping ratio of the n = 0 modes, dimensionless (0 to 0.5)",
    ),
    (
        "wheel.damping_ratio_n1",
        "modal damping ratio of the n = 1 modes, dimensionless (0 to 0.5)",
    ),
    (
        "wheel.damping_ratio_n_ge2",
        "modal damping ratio of the modes with n >= 2, dimensionless (0 to 0.5)",
    ),
];

/// The commented example flat printed when the scenario has none: uncommenting the table
/// (every line below its first comment) adds a fresh 50 mm flat.
const FLAT_EXAMPLE: &str = "\
# Theoretical flats: none. To add one, uncomment the table below (one table per flat).
# [[wheel_surface.flats]]
# # \"fresh\" (exact chord) or \"rounded\" (raised cosine, worn)
# shape = \"fresh\"
# # chord L (fresh) or arc length L_r (rounded), m
# length_m = 0.05
# # depth of a rounded flat, m; 0 = L_r^2 / (16 R); ignored for a fresh flat
# depth_m = 0.0
# # arc length s of the flat's centre (deepest point) on the wheel, m
# centre_arc_m = 1.0
";

fn note<'a>(table: &'a [(&str, &str)], name: &str) -> Option<&'a str> {
    table.iter().find(|(k, _)| *k == name).map(|(_, v)| *v)
}

/// [`template`] under a header naming where the scenario came from (`origin`: a file name, or
/// the built-in default's description [`DEFAULT_ORIGIN`]).
pub fn commented(scenario: &Scenario, origin: &str) -> String {
    format!(
        "# railimpact scenario: {origin}\n\
         # Edit any value; keys or sections left out take their defaults, unknown keys are\n\
         # refused. SI units, the unit in each key's name (docs/scenario.md).\n\n{}",
        template(scenario)
    )
}

/// How [`commented`] names the built-in default.
pub const DEFAULT_ORIGIN: &str = "the built-in default (Yang & Thompson, Table 1)";

/// example in `[wheel_surface]` when it has no flat.
pub fn template(scenario: &Scenario) -> String {
    let toml = scenario.to_toml_string();
    let mut out = String::with_capacity(2 * toml.len());
    let mut section = String::new();
    let mut flat_example_due = false;
    for line in toml.lines() {
        let trimmed = line.trim();
        if trimmed.starts_with('[') {
            if flat_example_due {
                out.push_str(FLAT_EXAMPLE);
                out.push('\n');
                flat_example_due = false;
            }
            section = trimmed.trim_matches(['[', ']']).to_string();
            if let Some(n) = note(SECTION_NOTES, &section) {
                out.push_str(&format!("# {n}\n"));
            }
        } else if let Some((key, _)) = trimmed.split_once(" = ") {
            if section == "wheel_surface" && key == "flats" && trimmed.ends_with("[]") {
                // An empty inline array would make a [[wheel_surface.flats]] table added by
                // the user a duplicate key: leave it out (empty is the default) and show
                // the example instead.
                flat_example_due = true;
                continue;
            }
            if let Some(n) = note(KEY_NOTES, &format!("{section}.{key}")) {
                out.push_str(&format!("# {n}\n"));
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    if flat_example_due {
        out.push('\n');
        out.push_str(FLAT_EXAMPLE);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{FlatConfig, FlatShape};

    #[test]
    fn default_template_parses_back_to_the_default() {
        let text = commented(&Scenario::default(), DEFAULT_ORIGIN);
        let parsed = Scenario::from_toml_str(&text, "template").unwrap();
        assert_eq!(parsed, Scenario::default());
        assert!(!text.contains("flats = []"));
    }

    /// Every section header and key line of the default template carries a comment, so a
    /// key added to the scenario without a note here is caught.
    #[test]
    fn every_section_and_key_is_commented() {
        let text = template(&Scenario::default());
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let is_item = line.starts_with('[') || line.contains(" = ");
            if is_item && !line.starts_with('#') {
                assert!(
                    i > 0 && lines[i - 1].starts_with("# "),
                    "no comment above `{line}`"
                );
            }
        }
    }

    /// Uncommenting the example table yields exactly one fresh 50 mm flat.
    #[test]
    fn uncommented_flat_example_adds_one_flat() {
        let text = template(&Scenario::default());
        assert!(text.contains(FLAT_EXAMPLE));
        // What a user does: remove the leading "# " of every line of the table (the first
        // line is the instruction; the inner "# # ..." lines become comments).
        let uncommented: String = FLAT_EXAMPLE
            .lines()
            .skip(1)
            .map(|l| format!("{}\n", l.strip_prefix("# ").unwrap_or(l)))
            .collect();
        let edited = text.replace(FLAT_EXAMPLE, &uncommented);
        let parsed = Scenario::from_toml_str(&edited, "edited template").unwrap();
        assert_eq!(
            parsed.wheel_surface.flats,
            vec![FlatConfig {
                shape: FlatShape::Fresh,
                length_m: 0.05,
                depth_m: 0.0,
                centre_arc_m: 1.0,
            }]
        );
        let mut expected = Scenario::default();
        expected.wheel_surface.flats = parsed.wheel_surface.flats.clone();
        assert_eq!(parsed, expected);
    }

    /// A scenario with flats prints them as tables (with their comments) and parses back.
    #[test]
    fn scenario_with_flats_round_trips() {
        let mut s = Scenario::default();
        s.wheel_surface.flats.push(FlatConfig {
            shape: FlatShape::Rounded,
            length_m: 0.08,
            depth_m: 0.0,
            centre_arc_m: 0.5,
        });
        let text = template(&s);
        assert!(text.contains("[[wheel_surface.flats]]") && !text.contains("uncomment"));
        assert_eq!(Scenario::from_toml_str(&text, "template").unwrap(), s);
    }
}
