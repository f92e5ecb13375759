//! `railimpact cache` (where the cache is, clear it: the modal bases, the wheel's radiation and
//! the noise stages, `crate::disk_cache`) and `railimpact modes` (compute or load the complex
//! modal basis of the track and write its eigenvalues).

use crate::Scenario;
use crate::atomic::{OutputSet, write_atomic};
use crate::disk_cache::CacheKind;
use crate::disk_cache::clear;
use crate::noise::stage_cache::stage_cache_file;
use crate::run::noise_spec;
use crate::simulation::{track_cache_key, track_spec};
use crate::track::cache::cache_dir;
use crate::track::{CacheStatus, ModalBasis, ModalCache, TrackModel};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The scenario with `modes.cache_dir` resolved against the scenario file's directory and
/// caching switched off when `no_cache` is set (the global `--no-cache` flag).
pub fn scenario_for_modes(path: Option<&Path>, no_cache: bool) -> Result<Scenario> {
    let mut s = Scenario::load_or_default(path)?;
    if !s.modes.cache_dir.is_empty() {
        s.modes.cache_dir = s.resolve_path(&s.modes.cache_dir).display().to_string();
    }
    if no_cache {
        s.modes.cache = false;
    }
    Ok(s)
}

/// The cache directory and this scenario's cache files (the track's modal basis and, with
/// `[noise] enabled`, the noise stage), as text for `railimpact cache path`.
pub fn path(scenario: Option<&Path>) -> Result<String> {
    let s = scenario_for_modes(scenario, false)?;
    let dir = cache_dir(&s.modes).context("no cache directory: set modes.cache_dir or HOME")?;
    let mut text = format!(
        "cache directory: {}\nthis scenario's modal basis: {}\n",
        dir.display(),
        CacheKind::TrackModes
            .file(&dir, &track_cache_key(&s))
            .display()
    );
    if s.noise.enabled {
        let stage = stage_cache_file(&dir, &noise_spec(&s));
        text.push_str(&format!(
            "this scenario's noise stage: {}\n",
            stage.display()
        ));
    }
    Ok(text)
}

/// Remove every cache file (modal bases, wheel radiation, noise stages) from the cache
/// directory of the scenario; returns a message.
pub fn clear_cache(scenario: Option<&Path>) -> Result<String> {
    let s = scenario_for_modes(scenario, false)?;
    let dir = cache_dir(&s.modes).context("no cache directory: set modes.cache_dir or HOME")?;
    let n = clear(&dir)?;
    Ok(format!(
        "removed {n} cache file(s) (modal bases, wheel radiation, noise stages) from {}\n",
        dir.display()
    ))
}

/// What `railimpact modes` did.
#[derive(Debug, Clone)]
pub struct ModesReport {
    /// The CSV written.
    pub file: PathBuf,
    /// Number of complex modes.
    pub n_modes: usize,
    /// Number of FE DOFs.
    pub n_dof: usize,
    /// Cache outcome.
    pub cache: CacheStatus,
    /// Time to obtain the basis (decomposition or cache load).
    pub elapsed: Duration,
}

/// Compute (or load from the cache) the modal basis and write `DIR/modes.csv` with columns
/// `mode,frequency_hz,damping_ratio,real_per_s,imag_per_s`, sorted by frequency: one row per
/// conjugate pair (the member with positive imaginary part) or real eigenvalue, where
/// frequency_hz = |lambda| / (2 pi) and damping_ratio = -Re(lambda) / |lambda|.
pub fn modes(scenario: Option<&Path>, out_dir: &Path, no_cache: bool) -> Result<ModesReport> {
    let s = scenario_for_modes(scenario, no_cache)?;
    s.check_track_size()?;
    for note in s.slow_stage_notes() {
        eprintln!("note: {note}");
    }
    let set = OutputSet::begin(out_dir)?;
    let track = TrackModel::new(&track_spec(&s))?;
    let t = Instant::now();
    let dir = ModalCache::FromScenario.directory(&s.modes);
    let (basis, cache) = ModalBasis::load_or_compute(
        &track,
        s.modes.max_frequency_hz,
        &track_cache_key(&s),
        dir.as_deref(),
    )?;
    let elapsed = t.elapsed();
    let file = out_dir.join("modes.csv");
    write_atomic(&set.dir().join("modes.csv"), |out| {
        let mut w = csv::Writer::from_writer(out);
        w.write_record([
            "mode",
            "frequency_hz",
            "damping_ratio",
            "real_per_s",
            "imag_per_s",
        ])?;
        let mut lam: Vec<_> = basis.eigenvalues().iter().filter(|l| l.im >= 0.0).collect();
        lam.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
        for (row, l) in lam.iter().enumerate() {
            w.write_record([
                row.to_string(),
                format!("{}", l.norm() / (2.0 * std::f64::consts::PI)),
                format!("{}", -l.re / l.norm()),
                format!("{}", l.re),
                format!("{}", l.im),
            ])?;
        }
        w.flush()?;
        Ok(())
    })?;
    set.commit("modes.csv")?;
    Ok(ModesReport {
        file,
        n_modes: basis.n_modes(),
        n_dof: track.n_dof(),
        cache,
        elapsed,
    })
}
