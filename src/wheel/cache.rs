//! On-disk cache of the wheel's modal basis.
//!
//! Key: SHA-256 of a format version and the exact f64 bits of everything the eigen-solution
//! depends on: the section's vertices and parts, the material, the bore condition,
//! `contact_z_m`, `max_frequency_hz`, `max_nodal_diameters` and `element_size_m` (the damping
//! ratios are applied when the basis is read, so changing them needs no recomputation).
//! File `wheel-modes-<key>.bin` in the modal cache directory the caller chooses (the
//! track's: [`crate::track::ModalCache`]): little-endian, exact f64
//! bits (header, per-harmonic statistics, per mode its order, eigenvalue and nodal shape),
//! closed by the checksum of `crate::cache_bytes`. A file that is truncated, fails the
//! checksum, or belongs to another key or mesh is recomputed and overwritten, never trusted.

use super::WheelError;
use super::modal::{HarmonicSummary, WheelModalBasis, WheelSpec};
use crate::cache_bytes::{Reader, Writer, decode_bytes, decode_stream, f64_at};
use crate::disk_cache::{CacheKind, CacheStatus, load_or_compute};
use sha2::{Digest, Sha256};
use std::path::Path;

/// Version of the file layout and of the algorithm, bumped on any change in
/// [`CacheKind::format_version`] (2: the XXH3-128 checksum of `crate::cache_bytes`).
pub const FORMAT_VERSION: u32 = CacheKind::WheelModes.format_version();

/// The cache key of a spec (hex SHA-256).
pub fn cache_key(spec: &WheelSpec) -> String {
    let mut h = Sha256::new();
    h.update(format!("railimpact-wheel-modes-v{FORMAT_VERSION}\n").as_bytes());
    for (v, p) in spec.section.vertices().iter().zip(spec.section.parts()) {
        h.update(v[0].to_bits().to_le_bytes());
        h.update(v[1].to_bits().to_le_bytes());
        h.update(p.name().as_bytes());
    }
    h.update(b"|");
    let m = &spec.material;
    for x in [
        m.youngs_modulus_pa,
        m.poisson_ratio,
        m.density_kg_m3,
        spec.contact_z_m,
        spec.max_frequency_hz,
        spec.element_size_m,
    ] {
        h.update(x.to_bits().to_le_bytes());
    }
    h.update(format!("{:?}|{:?}", spec.bore, spec.max_nodal_diameters).as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Serialise a basis.
pub fn encode(basis: &WheelModalBasis, key: &str) -> Vec<u8> {
    let nn = basis.mesh.nodes.len();
    let mut b = Writer::new(&CacheKind::WheelModes.header(key), 0);
    b.usize(nn);
    b.usize(basis.harmonics.len());
    b.usize(basis.modes.len());
    for h in &basis.harmonics {
        b.usize(h.n);
        b.usize(h.modes);
        b.f64(h.lowest_hz);
        b.usize(h.lanczos_steps);
    }
    for ((m, s), lam) in basis
        .modes
        .iter()
        .zip(&basis.shapes)
        .zip(&basis.eigenvalues)
    {
        b.usize(m.nodal_diameters);
        b.f64(*lam);
        for u in s {
            for c in u {
                b.f64(*c);
            }
        }
    }
    b.finish()
}

/// Deserialise and check a basis for `key` and `spec`.
pub fn decode(bytes: &[u8], key: &str, spec: &WheelSpec) -> Result<WheelModalBasis, String> {
    decode_bytes(bytes, &CacheKind::WheelModes.header(key), |r| {
        decode_body(r, spec)
    })
}

/// The body of a basis file (after its key) for `spec`.
fn decode_body(r: &mut Reader, spec: &WheelSpec) -> Result<WheelModalBasis, String> {
    let nn = r.u64()? as usize;
    let nh = r.u64()? as usize;
    let nm = r.u64()? as usize;
    let expected = nh
        .checked_mul(32)
        .and_then(|a| nm.checked_mul(16 + 24 * nn).and_then(|b| a.checked_add(b)))
        .and_then(|x| x.checked_add(r.position()));
    if expected != Some(r.len()) {
        return Err("inconsistent size".into());
    }
    let mut harmonics = Vec::with_capacity(nh);
    for _ in 0..nh {
        harmonics.push(HarmonicSummary {
            n: r.u64()? as usize,
            modes: r.u64()? as usize,
            lowest_hz: r.f64()?,
            lanczos_steps: r.u64()? as usize,
        });
    }
    let mut raw = Vec::with_capacity(nm);
    for _ in 0..nm {
        let n = r.u64()? as usize;
        let lam = r.f64()?;
        let bytes = r.take(nn.checked_mul(24).ok_or("inconsistent size")?)?;
        let s: Vec<[f64; 3]> = (0..nn)
            .map(|i| std::array::from_fn(|c| f64_at(bytes, 3 * i + c)))
            .collect();
        if !lam.is_finite() || s.iter().flatten().any(|x| !x.is_finite()) {
            return Err("non-finite value".into());
        }
        raw.push((n, lam, s));
    }
    WheelModalBasis::from_parts(spec, harmonics, raw).map_err(|e| format!("{e}"))
}

impl WheelModalBasis {
    /// The basis from the cache directory `dir` when one is given and holds a valid file;
    /// otherwise computed with [`WheelModalBasis::compute`] (and stored there when given).
    /// The directory is the caller's choice, as for the track's modes
    /// ([`crate::track::ModalCache::directory`]).
    pub fn load_or_compute(
        spec: &WheelSpec,
        dir: Option<&Path>,
    ) -> Result<(WheelModalBasis, CacheStatus), WheelError> {
        let key = cache_key(spec);
        load_or_compute(
            dir.map(|d| CacheKind::WheelModes.file(d, &key)),
            |src, len| {
                let header = CacheKind::WheelModes.header(&key);
                decode_stream(src, len, &header, |r| decode_body(r, spec))
            },
            || Self::compute(spec),
            |basis| encode(basis, &key),
        )
    }
}
