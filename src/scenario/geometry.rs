//! Scenario sections for the wheel surface and the transverse profiles (docs/physics.md,
//! section 3).

use super::{ScenarioError, Validation, non_negative, positive};
use serde::{Deserialize, Serialize};

/// Shape of a theoretical wheel flat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FlatShape {
    /// A fresh flat: a straight chord of length L, depth R - sqrt(R^2 - L^2/4).
    Fresh,
    /// A rounded (worn) flat: r = -(d/2)(1 + cos(2 pi s / L_r)) over |s| <= L_r / 2.
    Rounded,
}

/// One theoretical flat on the wheel's circumference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlatConfig {
    /// Fresh or rounded.
    pub shape: FlatShape,
    /// Length in m: the chord L of a fresh flat, the arc length L_r of a rounded flat.
    pub length_m: f64,
    /// Depth d in m of a rounded flat; 0 takes the common convention d = L_r^2 / (16 R).
    /// Ignored for a fresh flat, whose depth follows from its chord.
    #[serde(default)]
    pub depth_m: f64,
    /// Arc length s in m on the wheel where the flat's centre (its deepest point) lies.
    #[serde(default)]
    pub centre_arc_m: f64,
}

/// Random roughness added to the wheel surface (off when `rms_m` = 0).
///
/// Band-limited Gaussian roughness, uncorrelated between measured lines, with a one-sided
/// wavenumber spectrum flat in one-third-octave bands between the two wavelengths.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoughnessConfig {
    /// Root-mean-square amplitude in m; 0 = no roughness.
    pub rms_m: f64,
    /// Shortest wavelength in m.
    pub min_wavelength_m: f64,
    /// Longest wavelength in m.
    pub max_wavelength_m: f64,
    /// Seed of the random generator (the same seed gives the same surface).
    pub seed: u64,
}

impl Default for RoughnessConfig {
    fn default() -> Self {
        Self {
            rms_m: 0.0,
            min_wavelength_m: 0.005,
            max_wavelength_m: 0.2,
            seed: 1,
        }
    }
}

/// The wheel's running surface r(s, y): radial deviation from the nominal circle (positive =
/// material standing out), the sum of a measured map, theoretical flats and roughness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WheelSurfaceConfig {
    /// Measured surface map (CSV, see docs/scenario.md): a path relative to the scenario file,
    /// `builtin:synthetic-worn-flat` for the shipped synthetic map, or empty for none.
    pub measured_map: String,
    /// Theoretical flats added to the surface.
    pub flats: Vec<FlatConfig>,
    /// Random roughness added to the surface.
    pub roughness: RoughnessConfig,
    /// Arc-length spacing in m at which the running line, the trajectory and the mattress
    /// filter (the Hertz model's input) are sampled around the circumference.
    pub line_spacing_m: f64,
}

/// Largest depth of the wheel surface (a flat, a map's deviation) as a fraction of the wheel
/// radius: the curvature processing, the mattress filter and the contact geometry assume
/// features shallow against R (a 50 mm fresh flat is 0.68 mm deep; R / 10 = 46 mm for the
/// default wheel).
pub const MAX_DEPTH_OF_RADIUS: f64 = 0.1;

/// Largest |`centre_arc_m`| of a flat in circumferences: the reduction modulo 2 pi R is then
/// exact to 1e-12 m (f64 spacing near 1000 x 2.9 m: 4.5e-13 m), whereas near 1e15 m the
/// spacing is 0.125 m and a 50 mm flat falls between representable positions.
pub const MAX_CENTRE_ARC_CIRCUMFERENCES: f64 = 1000.0;

/// The shipped synthetic measured-like flat (see `data/`).
pub const BUILTIN_MAP: &str = "builtin:synthetic-worn-flat";

impl Default for WheelSurfaceConfig {
    fn default() -> Self {
        Self {
            measured_map: BUILTIN_MAP.to_string(),
            flats: Vec::new(),
            roughness: RoughnessConfig::default(),
            line_spacing_m: 0.25e-3,
        }
    }
}

impl WheelSurfaceConfig {
    /// Number of samples of the running line around a circumference: the smallest count
    /// whose even spacing is at most `line_spacing_m`.
    pub fn line_samples(&self, circumference_m: f64) -> usize {
        (circumference_m / self.line_spacing_m).ceil() as usize
    }

    pub(crate) fn validate(&self, vehicle: &super::VehicleConfig) -> Validation {
        let radius = vehicle.wheel_radius_m;
        let circumference = 2.0 * std::f64::consts::PI * radius;
        let max_depth = MAX_DEPTH_OF_RADIUS * radius;
        for (i, flat) in self.flats.iter().enumerate() {
            let key = |k: &str| format!("wheel_surface.flats[{i}].{k}");
            positive(&key("length_m"), flat.length_m)?;
            if flat.length_m >= circumference / 4.0 {
                return Err(ScenarioError::invalid(
                    &key("length_m"),
                    flat.length_m,
                    format!(
                        "less than a quarter of the circumference, {circumference:.4} m \
                         (2 pi vehicle.wheel_radius_m, {radius} m)"
                    ),
                ));
            }
            non_negative(&key("depth_m"), flat.depth_m)?;
            // The depth the flat will have: a fresh flat's follows from its chord, a rounded
            // flat's is given or the convention L^2 / (16 R).
            let (depth, depth_key) = match flat.shape {
                FlatShape::Fresh => {
                    let half = 0.5 * flat.length_m;
                    (radius - (radius * radius - half * half).sqrt(), "length_m")
                }
                FlatShape::Rounded if flat.depth_m > 0.0 => (flat.depth_m, "depth_m"),
                FlatShape::Rounded => (flat.length_m * flat.length_m / (16.0 * radius), "length_m"),
            };
            if depth >= max_depth {
                return Err(ScenarioError::invalid(
                    &key(depth_key),
                    if depth_key == "depth_m" {
                        flat.depth_m
                    } else {
                        flat.length_m
                    },
                    format!(
                        "a flat much shallower than the wheel radius: this one is {depth:.4} m \
                         deep, at most {MAX_DEPTH_OF_RADIUS} of vehicle.wheel_radius_m = \
                         {radius} m ({max_depth:.4} m) is accepted"
                    ),
                ));
            }
            let max_arc = MAX_CENTRE_ARC_CIRCUMFERENCES * circumference;
            if !(flat.centre_arc_m.is_finite() && flat.centre_arc_m.abs() <= max_arc) {
                return Err(ScenarioError::invalid(
                    &key("centre_arc_m"),
                    flat.centre_arc_m,
                    format!(
                        "a finite arc length within +-{MAX_CENTRE_ARC_CIRCUMFERENCES} \
                         circumferences ({max_arc:.1} m), where its reduction modulo the \
                         circumference is exact"
                    ),
                ));
            }
        }
        super::within(
            "wheel_surface.line_spacing_m",
            self.line_spacing_m,
            1e-6,
            1e-3,
        )?;
        let r = &self.roughness;
        non_negative("wheel_surface.roughness.rms_m", r.rms_m)?;
        positive(
            "wheel_surface.roughness.min_wavelength_m",
            r.min_wavelength_m,
        )?;
        positive(
            "wheel_surface.roughness.max_wavelength_m",
            r.max_wavelength_m,
        )?;
        // An inverted band is nonsense whatever the rms; the band must fit the wheel only
        // when roughness is on: a switched-off roughness must not be blamed for a small wheel.
        if r.max_wavelength_m <= r.min_wavelength_m {
            return Err(ScenarioError::invalid(
                "wheel_surface.roughness.max_wavelength_m",
                r.max_wavelength_m,
                format!(
                    "more than wheel_surface.roughness.min_wavelength_m = {} (the band runs \
                     from min to max, also when rms_m = 0)",
                    r.min_wavelength_m
                ),
            ));
        }
        if r.rms_m > 0.0 && r.max_wavelength_m > circumference {
            return Err(ScenarioError::invalid(
                "wheel_surface.roughness.max_wavelength_m",
                r.max_wavelength_m,
                format!(
                    "more than min_wavelength_m = {} and at most the circumference \
                     {circumference:.4} m (2 pi vehicle.wheel_radius_m)",
                    r.min_wavelength_m
                ),
            ));
        }
        Ok(())
    }
}

/// Smooth transverse profiles of wheel and rail, normalised to the nominal contact point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProfilesConfig {
    /// Wheel transverse profile: `cylindrical` or a CSV path (y_m, z_m).
    pub wheel_profile: String,
    /// Rail transverse profile: `crown` (a circle of `rail_crown_radius_m`) or a CSV path.
    pub rail_profile: String,
    /// Rail crown radius in m, used by the `crown` profile and by the Hertz radii.
    pub rail_crown_radius_m: f64,
    /// Transverse position y in m of the nominal contact point (the running line) in the
    /// coordinates of the wheel surface map.
    pub running_line_y_m: f64,
}

impl Default for ProfilesConfig {
    fn default() -> Self {
        Self {
            wheel_profile: "cylindrical".to_string(),
            rail_profile: "crown".to_string(),
            rail_crown_radius_m: 0.30,
            running_line_y_m: 0.0,
        }
    }
}

impl ProfilesConfig {
    pub(crate) fn validate(&self) -> Validation {
        positive("profiles.rail_crown_radius_m", self.rail_crown_radius_m)?;
        if !self.running_line_y_m.is_finite() {
            return Err(ScenarioError::invalid(
                "profiles.running_line_y_m",
                self.running_line_y_m,
                "a finite transverse position",
            ));
        }
        Ok(())
    }
}
