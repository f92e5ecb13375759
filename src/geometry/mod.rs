//! Wheel and rail geometry (docs/physics.md, section 3; paper section 5): everything between a
//! description or a file of a wheel surface and the inputs of the two contact models.
//!
//! - [`surface`]: the wheel surface map r(s, y), radial deviation from the nominal circle
//!   (positive = material standing out, a flat is negative), a sum of [`flat`]s, [`measured`]
//!   maps and random [`roughness`];
//! - [`profile`] and [`profile_difference`]: smooth transverse profiles and the undeformed gap
//!   h(x, y) between wheel and rail in the contact plane (the non-Hertz model's input);
//! - [`trajectory`] (curvature processing) and [`mattress`] (2D DPRS contact filter), chained by
//!   [`mod@hertz_input`] into the equivalent roughness the Hertz model needs;
//! - [`synthetic`]: the measured-like worn flat shipped as the default wheel surface;
//! - [`load`]: builds all of it from a [`crate::Scenario`] (the one place that reads the files a
//!   scenario names).
//!
//! Coordinates: arc length s in m around the wheel, periodic over 2 pi R; transverse y in m,
//! the map's own coordinate (the contact plane uses y - `profiles.running_line_y_m`).

pub mod flat;
pub mod hertz_input;
pub mod line;
pub mod load;
pub mod mattress;
pub mod mattress3d;
pub mod measured;
mod polar_angle;
pub mod profile;
pub mod profile_difference;
pub mod rail_roughness;
pub mod roughness;
pub mod surface;
pub mod synthetic;
pub mod trajectory;

pub use flat::{Flat, FreshFlat, RoundedFlat};
pub use hertz_input::{HertzInputs, hertz_input};
pub use line::RoughnessLine;
pub use mattress::MattressBed;
pub use measured::SurfaceMap;
pub use profile::TransverseProfile;
pub use profile_difference::{ContactGeometry, RotatedWheel};
pub use rail_roughness::{BandRoughness, RailRoughness};
pub use surface::WheelSurface;

use crate::error::InvalidValue;
use std::path::PathBuf;

/// Why a geometry could not be built or processed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GeometryError {
    /// A data file (surface map, profile table) is malformed at a given place.
    #[error("{origin}: {}{message}", location(*line, *column))]
    Format {
        /// File name (or `builtin:...`).
        origin: String,
        /// 1-based line number in the file (0 = the file as a whole).
        line: usize,
        /// 1-based column number (0 = the whole line).
        column: usize,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A file named in the scenario could not be read.
    #[error("cannot read {key} file {path}")]
    Io {
        /// Scenario key that named the file.
        key: String,
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A parameter is outside its admissible range.
    #[error(transparent)]
    Invalid(#[from] InvalidValue),
    /// A numerical procedure failed (no convergence, non-finite result).
    #[error("{procedure} failed: {cause}")]
    Numerical {
        /// Which computation.
        procedure: String,
        /// Why.
        cause: String,
    },
}

impl GeometryError {
    /// A [`GeometryError::Invalid`].
    pub fn invalid(what: &str, value: impl std::fmt::Display, expected: impl Into<String>) -> Self {
        Self::Invalid(InvalidValue::new(what, value, expected))
    }

    /// A [`GeometryError::Format`].
    pub fn format(origin: &str, line: usize, column: usize, message: impl Into<String>) -> Self {
        Self::Format {
            origin: origin.to_string(),
            line,
            column,
            message: message.into(),
        }
    }
}

/// "line L, column C: " with the parts that are known (0 = not applicable).
fn location(line: usize, column: usize) -> String {
    match (line, column) {
        (0, _) => String::new(),
        (l, 0) => format!("line {l}: "),
        (l, c) => format!("line {l}, column {c}: "),
    }
}

/// Refuse a parameter that is not finite and strictly positive.
pub(crate) fn require_positive(what: &str, value: f64) -> Result<(), GeometryError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(GeometryError::invalid(what, value, "a finite value > 0"))
    }
}
