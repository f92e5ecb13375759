//! From radiated sound power to what a trackside microphone hears as a wheel passes.
//!
//! - [`propagation`]: mean-square pressure of an omnidirectional point source with spherical
//!   spreading, in free field or over a reflecting ground (incoherent image);
//! - [`time_weighting`]: the exponential time weighting F (and S) of IEC 61672-1 on a
//!   pressure-squared history;
//! - [`track`]: a run's vibration field as moving rail and sleeper sources, the flexible
//!   wheel as a moving source at its centre (radial power omnidirectional, axial power a
//!   dipole along the axle), the far rail and wheel, the emission envelopes, and the pass-by
//!   of every model and baseline;
//! - [`synthesis`]: sources moving with the wheel, the propagation delay and the Doppler
//!   compression of the received energy, band pressure-squared in time at the receiver, its
//!   A-weighted sum, L_pAF(t), L_AFmax, SEL and L_Aeq.
//!
//! The physics and its closed forms are in `docs/passby.md`. Nothing here reads or writes
//! files.

pub mod propagation;
pub mod synthesis;
pub mod time_weighting;
pub mod track;

pub use propagation::{AcousticMedium, Ground, REFERENCE_POWER_W, REFERENCE_PRESSURE_PA};
pub use synthesis::{
    Directivity, Emission, EmissionEnvelope, PassBy, PassByGeometry, PassByLevels, TimeGrid,
    pass_by,
};
pub use time_weighting::{TIME_CONSTANT_F_S, TIME_CONSTANT_S_S, exponential_time_weighting};
pub use track::{FarSide, PassByCase, PassByParams, PassByResults, track_pass_by};

use crate::error::InvalidValue;

/// Why a pass-by could not be computed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PassByError {
    /// A parameter is outside its admissible range.
    #[error(transparent)]
    Invalid(#[from] InvalidValue),
}

impl PassByError {
    pub(crate) fn invalid(
        what: impl Into<String>,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        Self::Invalid(InvalidValue::new(what, value, expected))
    }
}

/// `value` if finite and > 0, else an error naming `what`.
pub(crate) fn positive(what: &str, value: f64) -> Result<f64, PassByError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(PassByError::invalid(what, value, "a finite value > 0"))
    }
}
