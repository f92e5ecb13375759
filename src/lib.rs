//! railimpact: wheel-flat impact forces, rail vibration and noise.
//!
//! Follows J. Yang & D.J. Thompson, "Wheelflat impact noise prediction using detailed contact
//! model". Data flows one way:
//!
//! ```text
//! scenario ──► track (FE model, complex modes, receptance)
//!          └─► geometry (wheel surface, profiles, trajectory, mattress filter)
//!                  └─► contact (Hertz, non-Hertz influence-coefficient solvers)
//!                          └─► interaction (time stepping) ─┬─► signal (spectra) ──────┬─► output
//!                                                           └─► noise (field, power) ──┘
//! ```
//!
//! [`scenario`] holds the configuration; the physics modules take plain values and know
//! nothing about files or the command line. [`run()`] is the library's entry point: a
//! [`Scenario`] and [`RunOptions`] in, [`Results`] out (histories, metrics, spectra, sound
//! power of the track, docs/noise.md), no file touched unless [`RunOptions::modal_cache`] asks
//! for the modal caches. [`simulation::Prepared`] is the step below it, for callers that reuse
//! a prepared track ([`simulation::TrackStage`]) across scenarios or drive the time loop with
//! their own contact law. [`app`] runs the commands of the binary and [`output`] formats their results;
//! every file is written through [`atomic`].
//!
//! ```no_run
//! let scenario = railimpact::Scenario::default(); // the paper's case
//! let results = railimpact::run(&scenario, &railimpact::RunOptions::default())?;
//! for m in &results.models {
//!     println!("{}: peak {:.1} kN", m.model.name(), m.metrics.peak_contact_force_n / 1e3);
//! }
//! # Ok::<(), railimpact::RunError>(())
//! ```

/// The README's Rust snippet, compiled as a doc test so that it cannot rot.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeSnippet;

#[cfg(feature = "cli")]
pub mod app;
pub mod atomic;
pub mod bem;
mod cache_bytes;
pub mod contact;
pub mod dir_lock;
pub mod disk_cache;
pub mod error;
pub mod fft_len;
pub mod geometry;
pub mod interaction;
pub mod kinematics;
pub mod noise;
pub mod output;
pub mod passby;
pub mod run;
pub mod scenario;
pub mod signal;
pub mod simulation;
pub mod static_contact;
pub mod sweep;
pub mod table;
pub mod track;
pub mod track_response;
pub mod wheel;

pub use run::{CancelFlag, ModelResults, Results, RunError, RunOptions, run};
pub use scenario::Scenario;
pub use track::ModalCache;
