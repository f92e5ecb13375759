//! What every on-disk cache shares: the kinds of file in the cache directory
//! ([`CacheKind`]: the track's and the wheel's modal bases, the wheel's radiation, the noise
//! stage), what happened with one request ([`CacheStatus`]), and the one read-or-compute step
//! (`load_or_compute`): a valid file is read, anything else (missing, truncated, failing
//! its checksum, another format version or key: `crate::cache_bytes`) is recomputed and
//! replaced atomically (`crate::atomic`), the reason kept in the status; a file that cannot be
//! written leaves the computed result valid. The caller chooses the directory
//! ([`crate::track::ModalCache::directory`]); without one no file is read or written.

use crate::cache_bytes::Header;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// The kinds of cache file, each named `<prefix><key>.bin` in the cache directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum CacheKind {
    /// The track's complex modal basis (`crate::track::cache`).
    TrackModes,
    /// The wheel's modal basis (`crate::wheel::cache`).
    WheelModes,
    /// The wheel's modal radiation (`crate::wheel::radiation`).
    WheelRadiation,
    /// The noise stage's field-track transfer (`crate::noise::stage_cache`).
    NoiseStage,
}

impl CacheKind {
    /// Every kind.
    pub const ALL: [CacheKind; 4] = [
        Self::TrackModes,
        Self::WheelModes,
        Self::WheelRadiation,
        Self::NoiseStage,
    ];

    /// The start of the kind's file names.
    pub fn prefix(self) -> &'static str {
        match self {
            Self::TrackModes => "modes-",
            Self::WheelModes => "wheel-modes-",
            Self::WheelRadiation => "wheel-radiation-",
            Self::NoiseStage => "noise-stage-",
        }
    }

    /// The kind's format version: in every file's header and in the kind's cache keys;
    /// bumped on any change of the file layout or of the computation the file stores.
    pub const fn format_version(self) -> u32 {
        match self {
            Self::TrackModes => 3,
            Self::WheelModes => 2,
            Self::WheelRadiation => 3,
            Self::NoiseStage => 2,
        }
    }

    /// The magic bytes that open the kind's files.
    const fn magic(self) -> &'static [u8; 8] {
        match self {
            Self::TrackModes => b"RIMODES\0",
            Self::WheelModes => b"RIWHEEL\0",
            Self::WheelRadiation => b"RIWHRAD\0",
            Self::NoiseStage => b"RINOISE\0",
        }
    }

    /// The kind in words, for the reasons a file is not trusted.
    const fn description(self) -> &'static str {
        match self {
            Self::TrackModes => "modal cache",
            Self::WheelModes => "wheel modal cache",
            Self::WheelRadiation => "wheel radiation cache",
            Self::NoiseStage => "noise stage cache",
        }
    }

    /// The header of the kind's file of `key` (`crate::cache_bytes`): magic, format version,
    /// key.
    pub(crate) fn header(self, key: &str) -> Header<'_> {
        Header {
            magic: self.magic(),
            version: self.format_version(),
            key,
            what: self.description(),
        }
    }

    /// The file of `key` in `dir`: `dir/<prefix><key>.bin`.
    pub fn file(self, dir: &Path, key: &str) -> PathBuf {
        dir.join(format!("{}{key}.bin", self.prefix()))
    }

    /// Whether `name` is a file name of this kind.
    fn matches(self, name: &str) -> bool {
        name.starts_with(self.prefix()) && name.ends_with(".bin")
    }
}

/// What happened with a cache for one request.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum CacheStatus {
    /// No cache directory (`crate::track::ModalCache::Off`, `modes.cache = false`,
    /// `--no-cache`, or no home directory): computed, and no file touched.
    Disabled,
    /// Loaded from this file.
    Hit(PathBuf),
    /// Not in the cache: computed and stored in this file.
    Stored(PathBuf),
    /// The file existed but was unusable (reason); recomputed and overwritten.
    Replaced(PathBuf, String),
    /// Computed, but the file could not be written (reason); the result is still valid.
    NotStored(PathBuf, String),
}

impl std::fmt::Display for CacheStatus {
    /// For users: "disabled", "read PATH", "computed, stored PATH", ...
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Disabled => write!(f, "disabled"),
            Self::Hit(p) => write!(f, "read {}", p.display()),
            Self::Stored(p) => write!(f, "computed, stored {}", p.display()),
            Self::Replaced(p, why) => write!(f, "computed, replaced {} ({why})", p.display()),
            Self::NotStored(p, why) => {
                write!(f, "computed, not stored at {} ({why})", p.display())
            }
        }
    }
}

/// The value cached in `path` (`None`: no cache, [`CacheStatus::Disabled`]): `decode` of the
/// open file and its length in bytes when the file exists and decodes (its error is the
/// reason it is not trusted; `crate::cache_bytes::decode_stream` reads it through a small
/// buffer), otherwise `compute()`, whose result is written through `encode` (atomically: a
/// reader never sees a partial file). Only `compute`'s error is an error: a cache that cannot
/// be read or written costs time, never the result.
pub(crate) fn load_or_compute<T, E>(
    path: Option<PathBuf>,
    decode: impl FnOnce(&mut dyn Read, u64) -> Result<T, String>,
    compute: impl FnOnce() -> Result<T, E>,
    encode: impl FnOnce(&T) -> Vec<u8>,
) -> Result<(T, CacheStatus), E> {
    let Some(path) = path else {
        return Ok((compute()?, CacheStatus::Disabled));
    };
    let opened = std::fs::File::open(&path).and_then(|f| Ok((f.metadata()?.len(), f)));
    let previous = match opened {
        Ok((len, mut file)) => match decode(&mut file, len) {
            Ok(value) => return Ok((value, CacheStatus::Hit(path))),
            Err(reason) => Some(reason),
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => Some(format!("unreadable: {e}")),
    };
    let value = compute()?;
    let bytes = encode(&value);
    let written =
        crate::atomic::write_atomic(&path, |out: &mut dyn Write| Ok(out.write_all(&bytes)?));
    let status = match (written, previous) {
        (Err(e), _) => CacheStatus::NotStored(path, format!("{e:#}")),
        (Ok(()), Some(reason)) => CacheStatus::Replaced(path, reason),
        (Ok(()), None) => CacheStatus::Stored(path),
    };
    Ok((value, status))
}

/// Remove every cache file ([`CacheKind::ALL`]) from `dir`; returns how many were removed (0
/// when the directory does not exist). Other files are left alone.
pub fn clear(dir: &Path) -> Result<usize, std::io::Error> {
    let with_path = |what: &str, p: &Path, e: std::io::Error| {
        std::io::Error::new(e.kind(), format!("cannot {what} {}: {e}", p.display()))
    };
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(with_path("list", dir, e)),
    };
    let mut n = 0;
    for entry in entries {
        let entry = entry.map_err(|e| with_path("list", dir, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if CacheKind::ALL.iter().any(|k| k.matches(&name)) {
            std::fs::remove_file(entry.path())
                .map_err(|e| with_path("remove", &entry.path(), e))?;
            n += 1;
        }
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode(src: &mut dyn Read, len: u64) -> Result<u32, String> {
        let mut bytes = Vec::new();
        src.read_to_end(&mut bytes).map_err(|e| e.to_string())?;
        assert_eq!(bytes.len() as u64, len);
        let b: [u8; 4] = bytes.try_into().map_err(|_| "truncated file".to_string())?;
        Ok(u32::from_le_bytes(b))
    }

    #[test]
    fn a_request_computes_stores_reads_and_replaces() {
        let dir = tempfile::tempdir().unwrap();
        let path = CacheKind::NoiseStage.file(dir.path(), "k");
        let calls = std::cell::Cell::new(0);
        let compute = || -> Result<u32, String> {
            calls.set(calls.get() + 1);
            Ok(7)
        };
        let run = || {
            load_or_compute(Some(path.clone()), decode, compute, |v| {
                v.to_le_bytes().to_vec()
            })
        };
        assert_eq!(run().unwrap(), (7, CacheStatus::Stored(path.clone())));
        assert_eq!(run().unwrap(), (7, CacheStatus::Hit(path.clone())));
        assert_eq!(calls.get(), 1);
        std::fs::write(&path, [1u8, 2]).unwrap();
        let replaced = CacheStatus::Replaced(path.clone(), "truncated file".into());
        assert_eq!(run().unwrap(), (7, replaced));
        assert_eq!(calls.get(), 2);
        let (v, s) = load_or_compute(None, decode, compute, |_| unreachable!()).unwrap();
        assert_eq!((v, s), (7, CacheStatus::Disabled));
        assert_eq!(
            CacheStatus::Replaced(PathBuf::from("/c/x.bin"), "key mismatch".into()).to_string(),
            "computed, replaced /c/x.bin (key mismatch)"
        );
    }

    #[test]
    fn clear_removes_the_cache_files_only() {
        let dir = tempfile::tempdir().unwrap();
        for k in CacheKind::ALL {
            std::fs::write(k.file(dir.path(), "abc"), b"x").unwrap();
        }
        std::fs::write(dir.path().join("notes.txt"), b"keep").unwrap();
        std::fs::write(dir.path().join("modes-abc.txt"), b"keep").unwrap();
        assert_eq!(clear(dir.path()).unwrap(), 4);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
        assert_eq!(clear(&dir.path().join("missing")).unwrap(), 0);
    }
}
