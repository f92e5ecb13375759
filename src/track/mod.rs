//! The track: Timoshenko finite-element rail on discrete pad–sleeper–ballast supports
//! (paper section 2; docs/physics.md, section 1; docs/numerics.md, section 1), its direct frequency-domain receptance, its
//! complex modes and their on-disk cache.

pub mod analytic;
pub mod assembly;
pub mod banded;
pub mod banded_lu;
pub mod cache;
pub mod decay;
pub mod element;
pub mod mesh;
pub mod modal;
pub mod periodic;
pub mod receptance;
pub mod spec;

pub use assembly::{RailPoint, TrackModel};
pub use cache::{CacheStatus, ModalCache, cache_key};
pub use modal::ModalBasis;
pub use receptance::{receptance_direct, receptance_direct_multi};
pub use spec::TrackSpec;

use crate::scenario::ScenarioError;

/// Why a track computation failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrackError {
    /// The track's sections are invalid (the scenario key is named).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The sparse matrices could not be built.
    #[error("track assembly failed: {0}")]
    Assembly(String),
    /// A matrix that must be invertible is not.
    #[error("singular track matrix: {0}")]
    Singular(String),
    /// An eigen-decomposition failed or its residual check did not pass.
    #[error("track modal decomposition failed: {0}")]
    Eigen(String),
    /// The modal cache could not be written or read (a corrupt file is recomputed instead).
    #[error("modal cache: {0}")]
    Cache(String),
}
