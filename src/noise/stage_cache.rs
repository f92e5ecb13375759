//! On-disk cache of the noise stage ([`NoiseStage`]): the field track's transfer functions
//! and the moving-load forms, the largest share of a warm run's work (docs/benchmarks.md).
//!
//! Key: hex SHA-256 of a format version and the JSON of the [`NoiseSpec`] (the field track,
//! the radiation and band settings, the wheel's path, the load spacing, the solves per band),
//! with `noise.rail_radiation` left out: the stage holds both rail forms and only applies the
//! chosen one ([`NoiseStage::set_rail_radiation`]). The spec holds no speed: the wheel's path
//! over the analysis window is whole revolutions of the wheel about the impact, so a sweep
//! over speed (or wheel mass, load, flat, contact) reads one file. File
//! `noise-stage-<key>.bin` in the modal cache directory the caller chooses
//! ([`crate::track::ModalCache`]): the `crate::cache_bytes` format (little-endian, exact f64
//! bits, checksummed); the body is the stage's fields in declaration order, each vector with
//! its length and each matrix with its shape (column-major). A file that is truncated, fails
//! its checksum or belongs to another format or key is recomputed and overwritten
//! (`crate::disk_cache::load_or_compute`), never trusted. Reading back gives the computed
//! stage bit for bit.

use super::field::TrackTransfer;
use super::moving::{LoadNodes, MovingGeometry, MovingSolve, MovingTransfer, Observations, Region};
use super::{NoiseError, NoiseSpec, NoiseStage};
use crate::cache_bytes::{Reader, Writer, decode_bytes, decode_stream, f64_at};
use crate::disk_cache::{CacheKind, load_or_compute};
use crate::scenario::RailRadiation;
use crate::signal::ThirdOctaveBand;
use crate::track::RailPoint;
use faer::{Mat, c64};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// Version of the file layout and of the stage's computation, bumped on any change to either
/// in [`CacheKind::format_version`].
pub const STAGE_FORMAT_VERSION: u32 = CacheKind::NoiseStage.format_version();

/// The cache key of the stage of `spec` (hex SHA-256; see the module documentation).
pub fn stage_cache_key(spec: &NoiseSpec) -> String {
    let mut keyed = spec.clone();
    keyed.params.rail_radiation = RailRadiation::Wavenumber;
    let mut h = Sha256::new();
    h.update(format!("railimpact-noise-stage-v{STAGE_FORMAT_VERSION}\n").as_bytes());
    // Plain data with finite floats always serialises; an error would only shorten the key.
    h.update(serde_json::to_string(&keyed).unwrap_or_default().as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The cache file of the stage of `spec` in `dir`: `noise-stage-<key>.bin`.
pub fn stage_cache_file(dir: &Path, spec: &NoiseSpec) -> PathBuf {
    CacheKind::NoiseStage.file(dir, &stage_cache_key(spec))
}

impl NoiseStage {
    /// The stage of `spec`: read from the cache directory `dir` when it holds a valid file
    /// for it, otherwise built with [`NoiseStage::new`] and stored there; without a directory
    /// built, and no file is touched. [`NoiseStage::cache_status`] says which.
    pub fn load_or_compute(spec: &NoiseSpec, dir: Option<&Path>) -> Result<Self, NoiseError> {
        let key = stage_cache_key(spec);
        let (mut stage, status) = load_or_compute(
            dir.map(|d| CacheKind::NoiseStage.file(d, &key)),
            |src, len| {
                let header = CacheKind::NoiseStage.header(&key);
                decode_stream(src, len, &header, |r| decode_body(r, spec))
            },
            || Self::new(spec),
            |stage| encode(stage, &key),
        )?;
        stage.cache = status;
        Ok(stage)
    }
}

/// Serialise a stage (see the module documentation for the layout).
pub fn encode(stage: &NoiseStage, key: &str) -> Vec<u8> {
    let mut w = Writer::new(&CacheKind::NoiseStage.header(key), 0);
    w.f64(stage.track_length_m);
    w.usize(stage.track_dofs);
    put_transfer(&mut w, &stage.transfer);
    put_geometry(&mut w, &stage.moving.geometry);
    w.usize(stage.moving.solves.len());
    for s in &stage.moving.solves {
        for m in [
            &s.rail_wavenumber,
            &s.rail_2d,
            &s.sleeper,
            &s.c_left,
            &s.c_right,
        ] {
            put_mat(&mut w, m);
        }
        put_observations(&mut w, &s.rail);
        put_observations(&mut w, &s.sleepers);
        put_mat(&mut w, &s.receptance);
    }
    w.finish()
}

/// Deserialise and check the stage of `spec` stored under `key`.
pub fn decode(bytes: &[u8], key: &str, spec: &NoiseSpec) -> Result<NoiseStage, String> {
    decode_bytes(bytes, &CacheKind::NoiseStage.header(key), |r| {
        decode_body(r, spec)
    })
}

/// The body of a stage file (after its key) for `spec`.
fn decode_body(r: &mut Reader, spec: &NoiseSpec) -> Result<NoiseStage, String> {
    let track_length_m = r.f64()?;
    let track_dofs = r.usize()?;
    let transfer = get_transfer(r)?;
    let geometry = get_geometry(r)?;
    let n_solves = count(r, 8)?;
    if n_solves != transfer.freqs_hz.len() {
        return Err("inconsistent size".into());
    }
    let mut solves = Vec::with_capacity(n_solves);
    for _ in 0..n_solves {
        solves.push(MovingSolve {
            rail_wavenumber: get_mat(r)?,
            rail_2d: get_mat(r)?,
            sleeper: get_mat(r)?,
            c_left: get_mat(r)?,
            c_right: get_mat(r)?,
            rail: get_observations(r)?,
            sleepers: get_observations(r)?,
            receptance: get_mat(r)?,
        });
    }
    if r.position() != r.len() {
        return Err("inconsistent size".into());
    }
    Ok(NoiseStage {
        spec: spec.clone(),
        track_length_m,
        track_dofs,
        transfer,
        moving: MovingTransfer { geometry, solves },
        cache: crate::disk_cache::CacheStatus::Disabled,
    })
}

/// A count of items of at least `item_bytes` each, refused when the rest of the file cannot
/// hold them.
fn count(r: &mut Reader, item_bytes: usize) -> Result<usize, String> {
    let n = r.usize()?;
    match n.checked_mul(item_bytes) {
        Some(b) if b <= r.len() - r.position() => Ok(n),
        _ => Err("inconsistent size".into()),
    }
}

fn put_f64s(w: &mut Writer, v: &[f64]) {
    w.usize(v.len());
    w.f64s(v);
}

fn get_f64s(r: &mut Reader) -> Result<Vec<f64>, String> {
    let n = count(r, 8)?;
    r.f64s(n)
}

fn put_usizes(w: &mut Writer, v: &[usize]) {
    w.usize(v.len());
    for &x in v {
        w.usize(x);
    }
}

fn get_usizes(r: &mut Reader) -> Result<Vec<usize>, String> {
    let n = count(r, 8)?;
    (0..n).map(|_| r.usize()).collect()
}

fn put_c64s(w: &mut Writer, v: &[c64]) {
    w.usize(v.len());
    for z in v {
        w.f64(z.re);
        w.f64(z.im);
    }
}

fn get_c64s(r: &mut Reader) -> Result<Vec<c64>, String> {
    let n = count(r, 16)?;
    let raw = r.take(16 * n)?;
    Ok((0..n)
        .map(|k| c64::new(f64_at(raw, 2 * k), f64_at(raw, 2 * k + 1)))
        .collect())
}

fn put_rows(w: &mut Writer, rows: &[Vec<f64>]) {
    w.usize(rows.len());
    for row in rows {
        put_f64s(w, row);
    }
}

fn get_rows(r: &mut Reader) -> Result<Vec<Vec<f64>>, String> {
    let n = count(r, 8)?;
    (0..n).map(|_| get_f64s(r)).collect()
}

/// A complex matrix: rows, columns, then the entries column by column.
fn put_mat(w: &mut Writer, m: &Mat<c64>) {
    w.usize(m.nrows());
    w.usize(m.ncols());
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let z = m[(i, j)];
            w.f64(z.re);
            w.f64(z.im);
        }
    }
}

fn get_mat(r: &mut Reader) -> Result<Mat<c64>, String> {
    let nrows = r.usize()?;
    let ncols = r.usize()?;
    let n = nrows
        .checked_mul(ncols)
        .filter(|n| {
            n.checked_mul(16)
                .is_some_and(|b| b <= r.len() - r.position())
        })
        .ok_or("inconsistent size")?;
    let raw = r.take(16 * n)?;
    Ok(Mat::from_fn(nrows, ncols, |i, j| {
        let k = 2 * (j * nrows + i);
        c64::new(f64_at(raw, k), f64_at(raw, k + 1))
    }))
}

fn put_pairs(w: &mut Writer, v: &[[c64; 2]]) {
    w.usize(v.len());
    for z in v.iter().flatten() {
        w.f64(z.re);
        w.f64(z.im);
    }
}

fn get_pairs(r: &mut Reader) -> Result<Vec<[c64; 2]>, String> {
    let n = count(r, 32)?;
    let raw = r.take(32 * n)?;
    let z = |k: usize| c64::new(f64_at(raw, 2 * k), f64_at(raw, 2 * k + 1));
    Ok((0..n).map(|k| [z(2 * k), z(2 * k + 1)]).collect())
}

fn put_observations(w: &mut Writer, o: &Observations) {
    put_pairs(w, &o.left);
    put_mat(w, &o.zone);
    put_pairs(w, &o.right);
}

fn get_observations(r: &mut Reader) -> Result<Observations, String> {
    Ok(Observations {
        left: get_pairs(r)?,
        zone: get_mat(r)?,
        right: get_pairs(r)?,
    })
}

fn put_transfer(w: &mut Writer, t: &TrackTransfer) {
    w.usize(t.bands.len());
    for b in &t.bands {
        w.u64(i64::from(b.index) as u64);
    }
    w.f64(t.force_position_m);
    put_f64s(w, &t.freqs_hz);
    put_f64s(w, &t.rail_wavenumber_w_per_n2);
    put_f64s(w, &t.rail_2d_w_per_n2);
    put_f64s(w, &t.sleeper_w_per_n2);
    put_f64s(w, &t.field_x_m);
    put_rows(w, &t.rail_mobility_sqr);
    put_f64s(w, &t.sleeper_x_m);
    put_rows(w, &t.sleeper_mobility_sqr);
    w.f64(t.free_rail_m.0);
    w.f64(t.free_rail_m.1);
    put_c64s(w, &t.driving_point_receptance_m_per_n);
}

fn get_transfer(r: &mut Reader) -> Result<TrackTransfer, String> {
    let n_bands = count(r, 8)?;
    let bands = (0..n_bands)
        .map(|_| {
            let index = i32::try_from(r.u64()? as i64).map_err(|_| "band index out of range")?;
            Ok(ThirdOctaveBand { index })
        })
        .collect::<Result<Vec<_>, String>>()?;
    Ok(TrackTransfer {
        bands,
        force_position_m: r.f64()?,
        freqs_hz: get_f64s(r)?,
        rail_wavenumber_w_per_n2: get_f64s(r)?,
        rail_2d_w_per_n2: get_f64s(r)?,
        sleeper_w_per_n2: get_f64s(r)?,
        field_x_m: get_f64s(r)?,
        rail_mobility_sqr: get_rows(r)?,
        sleeper_x_m: get_f64s(r)?,
        sleeper_mobility_sqr: get_rows(r)?,
        free_rail_m: (r.f64()?, r.f64()?),
        driving_point_receptance_m_per_n: get_c64s(r)?,
    })
}

fn region_code(region: Region) -> u64 {
    match region {
        Region::Left => 0,
        Region::Zone => 1,
        Region::Right => 2,
    }
}

fn put_regions(w: &mut Writer, v: &[Region]) {
    w.usize(v.len());
    for &x in v {
        w.u64(region_code(x));
    }
}

fn get_regions(r: &mut Reader) -> Result<Vec<Region>, String> {
    let n = count(r, 8)?;
    (0..n)
        .map(|_| match r.u64()? {
            0 => Ok(Region::Left),
            1 => Ok(Region::Zone),
            2 => Ok(Region::Right),
            c => Err(format!("unknown region code {c}")),
        })
        .collect()
}

fn put_geometry(w: &mut Writer, g: &MovingGeometry) {
    put_f64s(w, &g.nodes.x_m);
    w.f64(g.nodes.spacing_m);
    w.usize(g.nodes.anchor_index);
    w.usize(g.points.len());
    for p in &g.points {
        for &d in &p.dofs {
            w.usize(d);
        }
        w.f64s(&p.weights);
    }
    w.usize(g.zone.0);
    w.usize(g.zone.1);
    w.usize(g.i0);
    w.usize(g.i1);
    put_regions(w, &g.rail_region);
    put_regions(w, &g.sleeper_region);
    put_usizes(w, &g.sleeper_dofs);
    w.usize(g.zone_forces.len());
    for forces in &g.zone_forces {
        w.usize(forces.len());
        for &(i, f) in forces {
            w.usize(i);
            w.f64(f);
        }
    }
}

fn get_geometry(r: &mut Reader) -> Result<MovingGeometry, String> {
    let nodes = LoadNodes {
        x_m: get_f64s(r)?,
        spacing_m: r.f64()?,
        anchor_index: r.usize()?,
    };
    let n_points = count(r, 64)?;
    let mut points = Vec::with_capacity(n_points);
    for _ in 0..n_points {
        let dofs = [r.usize()?, r.usize()?, r.usize()?, r.usize()?];
        let weights = [r.f64()?, r.f64()?, r.f64()?, r.f64()?];
        points.push(RailPoint { dofs, weights });
    }
    let zone = (r.usize()?, r.usize()?);
    let (i0, i1) = (r.usize()?, r.usize()?);
    let rail_region = get_regions(r)?;
    let sleeper_region = get_regions(r)?;
    let sleeper_dofs = get_usizes(r)?;
    let n_forces = count(r, 8)?;
    let mut zone_forces = Vec::with_capacity(n_forces);
    for _ in 0..n_forces {
        let n = count(r, 16)?;
        zone_forces.push(
            (0..n)
                .map(|_| Ok((r.usize()?, r.f64()?)))
                .collect::<Result<Vec<_>, String>>()?,
        );
    }
    Ok(MovingGeometry {
        nodes,
        points,
        zone,
        i0,
        i1,
        rail_region,
        sleeper_region,
        sleeper_dofs,
        zone_forces,
    })
}
