//! On-disk cache of the complex modal basis.
//!
//! Key: SHA-256 of a format version and the JSON of what defines the track and its modes
//! (the [`TrackSpec`]'s `rail`, `support`, `mesh`, and `modes.max_frequency_hz`). File `modes-<key>.bin` in the cache
//! directory: a little-endian binary with the exact f64 bits (header, undamped frequencies, one
//! member of each conjugate mode pair and the real modes), closed by the checksum of
//! `crate::cache_bytes`. A file that is truncated, fails the checksum, or belongs to another key or mesh
//! is recomputed and overwritten, never trusted.

use super::TrackError;
use super::assembly::TrackModel;
use super::modal::ModalBasis;
use super::spec::TrackSpec;
use crate::cache_bytes::{Reader, Writer, decode_bytes, decode_stream, f64_at};
pub use crate::disk_cache::CacheStatus;
use crate::disk_cache::{CacheKind, load_or_compute};
use crate::scenario::ModesConfig;
use faer::{Mat, c64};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// Version of the cache file layout and of the modal algorithm, bumped on any change in
/// [`CacheKind::format_version`] (3: the XXH3-128 checksum of `crate::cache_bytes`).
pub const FORMAT_VERSION: u32 = CacheKind::TrackModes.format_version();

/// Where the modal basis of a run may be cached: a choice of the caller (the library's
/// [`crate::RunOptions::modal_cache`]), not of the physics.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum ModalCache {
    /// Compute the modes every time; read and write no file (the library's default).
    #[default]
    Off,
    /// The scenario's `[modes]` keys, as the command line does: `modes.cache` on or off
    /// (`--no-cache` sets it off), in the directory `modes.cache_dir`, else
    /// `$XDG_CACHE_HOME/railimpact`, else `$HOME/.cache/railimpact` ([`cache_dir`]).
    FromScenario,
    /// This directory, whatever the scenario says.
    Dir(PathBuf),
}

impl ModalCache {
    /// The directory to read and write, if any, for a scenario whose `[modes]` section is
    /// `modes`.
    pub fn directory(&self, modes: &ModesConfig) -> Option<PathBuf> {
        match self {
            Self::Off => None,
            Self::FromScenario => modes.cache.then(|| cache_dir(modes)).flatten(),
            Self::Dir(d) => Some(d.clone()),
        }
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The cache key of the modes of `track` up to `max_frequency_hz` (`modes.max_frequency_hz`):
/// hex SHA-256 of the format version and the sections that define the track and its modes.
pub fn cache_key(track: &TrackSpec, max_frequency_hz: f64) -> String {
    let mut h = Sha256::new();
    h.update(format!("railimpact-modes-v{FORMAT_VERSION}\n").as_bytes());
    for part in [
        serde_json::to_string(&track.rail),
        serde_json::to_string(&track.support),
        serde_json::to_string(&track.mesh),
        serde_json::to_string(&max_frequency_hz),
    ] {
        // Plain data with finite floats always serialises; an error would only shorten the key.
        h.update(part.unwrap_or_default().as_bytes());
        h.update(b"\n");
    }
    hex(&h.finalize())
}

/// The cache directory: `modes.cache_dir`, else `$XDG_CACHE_HOME/railimpact`, else
/// `$HOME/.cache/railimpact`; `None` when none of them is set.
pub fn cache_dir(cfg: &ModesConfig) -> Option<PathBuf> {
    if !cfg.cache_dir.is_empty() {
        return Some(PathBuf::from(&cfg.cache_dir));
    }
    if let Some(x) = std::env::var_os("XDG_CACHE_HOME").filter(|v| !v.is_empty()) {
        return Some(PathBuf::from(x).join("railimpact"));
    }
    std::env::var_os("HOME")
        .filter(|v| !v.is_empty())
        .map(|h| PathBuf::from(h).join(".cache").join("railimpact"))
}

/// Serialise a basis (see the module documentation for the layout).
pub fn encode(basis: &ModalBasis, key: &str) -> Vec<u8> {
    let n = basis.modes.nrows();
    let lam = &basis.eigenvalues;
    // Stored columns: the first member of each pair, and the real modes.
    let mut stored = Vec::new();
    let mut k = 0;
    while k < lam.len() {
        stored.push(k);
        k += if lam[k].im > 0.0 { 2 } else { 1 };
    }
    let mut b = Writer::new(
        &CacheKind::TrackModes.header(key),
        32 + stored.len() * (n + 1) * 16,
    );
    b.usize(n);
    b.usize(basis.undamped_hz.len());
    b.usize(stored.len());
    b.f64(basis.max_frequency_hz);
    for &f in &basis.undamped_hz {
        b.f64(f);
    }
    for &k in &stored {
        b.f64(lam[k].re);
        b.f64(lam[k].im);
        for i in 0..n {
            b.f64(basis.modes[(i, k)].re);
            b.f64(basis.modes[(i, k)].im);
        }
    }
    b.finish()
}

/// Deserialise and check a basis for `key` and a track of `n_dof` DOFs.
pub fn decode(bytes: &[u8], key: &str, n_dof: usize) -> Result<ModalBasis, String> {
    decode_bytes(bytes, &CacheKind::TrackModes.header(key), |r| {
        decode_body(r, n_dof)
    })
}

/// The body of a basis file (after its key) for a track of `n_dof` DOFs, read in one pass:
/// each stored mode's eigenvalue, then its shape written straight into its column (and the
/// conjugate column of a pair's second member) of a matrix with room for every column.
fn decode_body(r: &mut Reader, n_dof: usize) -> Result<ModalBasis, String> {
    let n = r.u64()? as usize;
    if n != n_dof {
        return Err(format!("{n} DOFs, the track has {n_dof}"));
    }
    let n_real = r.u64()? as usize;
    let n_stored = r.u64()? as usize;
    let expected = n_stored
        .checked_mul(n + 1)
        .and_then(|x| x.checked_mul(16))
        .and_then(|x| x.checked_add(8 * n_real))
        .and_then(|x| x.checked_add(r.position() + 8));
    if expected != Some(r.len()) {
        return Err("inconsistent size".into());
    }
    let max_frequency_hz = r.f64()?;
    let undamped_hz = r.f64s(n_real)?;
    let mut eigenvalues = Vec::with_capacity(2 * n_stored);
    let mut modes = Mat::<c64>::with_capacity(n, 2 * n_stored);
    for _ in 0..n_stored {
        let lam = c64::new(r.f64()?, r.f64()?);
        if !lam.re.is_finite() || !lam.im.is_finite() {
            return Err("non-finite eigenvalue".into());
        }
        let raw = r.take(16 * n)?;
        let shape = |i: usize| c64::new(f64_at(raw, 2 * i), f64_at(raw, 2 * i + 1));
        let j = eigenvalues.len();
        modes.resize_with(n, j + 1, |i, _| shape(i));
        eigenvalues.push(lam);
        if lam.im > 0.0 {
            modes.resize_with(n, j + 2, |i, _| shape(i).conj());
            eigenvalues.push(lam.conj());
        }
    }
    Ok(ModalBasis {
        max_frequency_hz,
        undamped_hz,
        eigenvalues,
        modes,
    })
}

impl ModalBasis {
    /// The modes of `track` up to `max_frequency_hz`: read from the cache directory `dir`
    /// when it holds a valid file for `key`, otherwise computed with [`ModalBasis::compute`]
    /// and stored there; without a directory computed, and no file is touched. `key` is
    /// [`cache_key`] of the track and `max_frequency_hz`.
    pub fn load_or_compute(
        track: &TrackModel,
        max_frequency_hz: f64,
        key: &str,
        dir: Option<&Path>,
    ) -> Result<(ModalBasis, CacheStatus), TrackError> {
        load_or_compute(
            dir.map(|d| CacheKind::TrackModes.file(d, key)),
            |src, len| {
                let header = CacheKind::TrackModes.header(key);
                decode_stream(src, len, &header, |r| decode_body(r, track.n_dof()))
            },
            || ModalBasis::compute(track, max_frequency_hz),
            |basis| encode(basis, key),
        )
    }
}
