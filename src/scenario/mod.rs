//! Scenario: everything a run needs, as one TOML document.
//!
//! Defaults are the paper's Table 1 (Yang & Thompson) plus the assumptions listed in
//! docs/physics.md, section 7. Every key is in SI units, with the unit in its name (`_m`, `_kg`, `_n_per_m`, …)
//! or, for dimensionless quantities, stated in its doc comment. Unknown keys are refused, and
//! every section may be left out or given partially: missing keys take their defaults.
//!
//! Data flows one way: a [`Scenario`] is read and validated here, then handed to the track
//! model, the geometry, the contact models and the interaction; none of them reads files.

mod consistency;
mod contact;
mod geometry;
mod limits;
mod noise;
mod receiver;
mod simulation;
pub mod template;
mod track;
mod wheel;

pub use consistency::{
    GOOD_STEPS_PER_CONTACT_LENGTH, GOOD_STEPS_PER_FLAT, MAX_ELEMENT_OF_SLEEPER_SPACING,
    MIN_STEPS_PER_CONTACT_LENGTH, MIN_STEPS_PER_FLAT, MIN_STEPS_PER_WAVELENGTH, ScenarioWarning,
};
pub use geometry::{MAX_CENTRE_ARC_CIRCUMFERENCES, MAX_DEPTH_OF_RADIUS};
pub use limits::{DENSE_COPIES, HISTORY_F64_PER_STEP, LimitsConfig};

pub use contact::{ContactConfig, HertzInputConfig, NonHertzConfig, NonHertzSolverKind};
pub use geometry::BUILTIN_MAP;
pub use geometry::{FlatConfig, FlatShape, ProfilesConfig, RoughnessConfig, WheelSurfaceConfig};
pub use noise::{FarSide, ISO3095_ROUGHNESS, NO_ROUGHNESS, NoiseConfig, RailRadiation};
pub use receiver::{GroundKind, ReceiverConfig};
pub use simulation::SpectralWindow;
pub use simulation::{SignalConfig, SimulationConfig};
pub use track::{EndCondition, MeshConfig, ModesConfig, RailConfig, SupportConfig, VehicleConfig};
pub use wheel::{
    BUILTIN_WHEEL_SECTION, BoreCondition, CONTACT_RADIUS_TOLERANCE_M, MaxNodalDiameters,
    WheelConfig, WheelModelKind,
};

use crate::error::InvalidValue;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A complete railimpact scenario (the TOML file's top level).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
#[non_exhaustive]
pub struct Scenario {
    /// Wheel, load and speed.
    pub vehicle: VehicleConfig,
    /// Rail section and material.
    pub rail: RailConfig,
    /// Discrete supports: pads, sleepers, ballast.
    pub support: SupportConfig,
    /// Finite-element mesh of the track.
    pub mesh: MeshConfig,
    /// Modal reduction and its on-disk cache.
    pub modes: ModesConfig,
    /// The wheel's running surface: flats, measured maps, roughness.
    pub wheel_surface: WheelSurfaceConfig,
    /// Transverse profiles of wheel and rail.
    pub profiles: ProfilesConfig,
    /// Contact models (Hertz input processing, non-Hertz grid and solver).
    pub contact: ContactConfig,
    /// Time stepping, run length, where the flat strikes, accelerometer.
    pub simulation: SimulationConfig,
    /// Spectral analysis of the results.
    pub signal: SignalConfig,
    /// Limits of the work a run may ask for (estimated before each heavy stage).
    pub limits: LimitsConfig,
    /// Sound power of the rail and the half sleepers.
    pub noise: NoiseConfig,
    /// The wheel's model: rigid mass or flexible finite-element wheel (docs/wheel.md).
    pub wheel: WheelConfig,
    /// Directory that relative file paths in this scenario are resolved against (the
    /// scenario file's directory; the working directory for the built-in default).
    #[serde(skip)]
    pub base_dir: Option<PathBuf>,
}

/// Why a scenario could not be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The TOML did not parse or did not match the scenario's keys.
    #[error("scenario {origin}: {message}")]
    Parse {
        /// File name or "built-in default".
        origin: String,
        /// The parser's message (names the key and the line).
        message: String,
    },
    /// A value is outside its admissible range.
    /// (`what` is the dotted key, e.g. `support.pad_width_m`.)
    #[error("scenario key `{}` = {}: expected {}", .0.what, .0.value, .0.expected)]
    Invalid(InvalidValue),
    /// Keys of different sections that together make a run meaningless.
    #[error("scenario keys {}: {message}", keys.join(", "))]
    Inconsistent {
        /// The dotted keys involved, the primary cause first.
        keys: Vec<String>,
        /// What is wrong and what would be accepted.
        message: String,
    },
    /// The work the scenario asks for exceeds a limit of the `[limits]` section.
    #[error(
        "{estimate:.3e} {what} from {from}; at most {limit:.3e} (limits.{limit_key}: raise it \
         in the scenario's [limits] section for a study that needs more)"
    )]
    TooLarge {
        /// What was estimated (e.g. "time steps").
        what: String,
        /// The estimate.
        estimate: f64,
        /// The keys and values that set it.
        from: String,
        /// The limit.
        limit: f64,
        /// The `[limits]` key holding the limit.
        limit_key: String,
    },
    /// A buffer within the limits cannot be allocated on this machine now (a probe
    /// allocation of its size failed; [`Scenario::check_run_size`]).
    #[error(
        "cannot allocate {bytes:.3e} bytes for {what} from {from}: {cause} (lower the keys, or \
         the [limits] section to this machine's memory)"
    )]
    OutOfMemory {
        /// What would be allocated (e.g. "the time histories of two models").
        what: String,
        /// Its size in bytes.
        bytes: f64,
        /// The keys and values that set it, and the limits it is within.
        from: String,
        /// The allocator's message.
        cause: String,
    },
}

impl ScenarioError {
    /// An [`ScenarioError::Inconsistent`] for `keys`.
    pub fn inconsistent(keys: &[&str], message: impl Into<String>) -> Self {
        Self::Inconsistent {
            keys: keys.iter().map(|k| k.to_string()).collect(),
            message: message.into(),
        }
    }

    /// An [`ScenarioError::Invalid`] for `key`.
    pub fn invalid(key: &str, value: impl std::fmt::Display, expected: impl Into<String>) -> Self {
        Self::Invalid(InvalidValue::new(key, value, expected))
    }
}

/// Result of scenario validation.
pub type Validation = Result<(), ScenarioError>;

/// Refuse a value that is not finite and strictly positive.
pub(crate) fn positive(key: &str, value: f64) -> Validation {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::invalid(key, value, "a finite value > 0"))
    }
}

/// Refuse a value that is not finite and non-negative.
pub(crate) fn non_negative(key: &str, value: f64) -> Validation {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::invalid(key, value, "a finite value >= 0"))
    }
}

/// Refuse a value outside the closed interval `[lo, hi]`.
pub(crate) fn within(key: &str, value: f64, lo: f64, hi: f64) -> Validation {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ScenarioError::invalid(
            key,
            value,
            format!("a value in [{lo}, {hi}]"),
        ))
    }
}

impl Scenario {
    /// Parse a scenario from TOML text; `origin` names the source in error messages.
    /// The result is validated.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Read and validate a scenario file. Relative paths inside it are resolved against the
    /// file's directory.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut scenario = Self::from_toml_str(&text, &path.display().to_string())?;
        scenario.base_dir = path.parent().map(Path::to_path_buf);
        Ok(scenario)
    }

    /// The scenario at `path`, or the built-in default (the paper's case) when `None`.
    pub fn load_or_default(path: Option<&Path>) -> Result<Self, ScenarioError> {
        match path {
            Some(p) => Self::load(p),
            None => Ok(Self::default()),
        }
    }

    /// The complete scenario as TOML, every key written out.
    pub fn to_toml_string(&self) -> String {
        // Serialising plain data with finite floats cannot fail.
        toml::to_string_pretty(self).expect("scenario serialises to TOML")
    }

    /// Resolve a path given in the scenario against [`Scenario::base_dir`].
    pub fn resolve_path(&self, path: &str) -> PathBuf {
        let p = Path::new(path);
        match (&self.base_dir, p.is_relative()) {
            (Some(base), true) => base.join(p),
            _ => p.to_path_buf(),
        }
    }

    /// Check every value, then the relations between sections (docs/scenario.md, "Consistency rules"); the
    /// sizes of the work are checked separately, before each heavy stage
    /// ([`Scenario::check_run_size`] and its parts).
    pub fn validate(&self) -> Validation {
        self.validate_sections()?;
        self.validate_consistency()
    }

    /// Check every value and the relations within the physical model (a mesh against its
    /// rail and supports, modes against the mesh, flats against the wheel), without the
    /// consistency of the run ([`Scenario::validate`] adds it): what a track or a geometry
    /// built from this scenario needs.
    pub fn validate_sections(&self) -> Validation {
        self.vehicle.validate()?;
        self.rail.validate()?;
        self.support.validate()?;
        self.mesh.validate(&self.rail, &self.support)?;
        self.modes.validate()?;
        self.modes.validate_against(&self.mesh)?;
        self.wheel_surface.validate(&self.vehicle)?;
        self.profiles.validate()?;
        self.contact.validate()?;
        self.simulation.validate(&self.mesh, &self.support)?;
        self.signal.validate()?;
        self.limits.validate()?;
        self.noise.validate()?;
        self.wheel.validate()?;
        Ok(())
    }
}
