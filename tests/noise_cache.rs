//! The noise stage's on-disk cache (src/noise/stage_cache.rs, src/disk_cache.rs): a stage read
//! back is the computed one bit for bit, a damaged or foreign file is recomputed and replaced
//! with its reason, and a run's sound power and pass-by files are byte-identical whether the
//! stage was computed or read.

mod common;

use railimpact::Scenario;
use railimpact::disk_cache::{CacheKind, CacheStatus};
use railimpact::noise::stage_cache::{decode, encode, stage_cache_file, stage_cache_key};
use railimpact::noise::{NoiseResults, NoiseSpec, NoiseStage};
use railimpact::run::{noise_spec, noise_stage};
use railimpact::scenario::RailRadiation;
use railimpact::simulation::{TrackStage, track_cache_key};
use railimpact::{ModalCache, RunOptions};
use std::path::Path;
use std::time::Instant;

/// A stage of few bands (400 Hz to 1 kHz): the file checks need a stage, not the default one.
fn small_spec() -> NoiseSpec {
    let mut s = Scenario::default();
    s.noise.band_min_hz = 400.0;
    s.noise.band_max_hz = 1000.0;
    noise_spec(&s)
}

/// A force of a few impacts along the wheel's path of `stage` (100 kHz sampling, the wheel at
/// 30 m/s), to apply a stage.
fn apply(stage: &NoiseStage) -> NoiseResults {
    let p = stage.params();
    let rate_hz = 100e3;
    let n = ((p.path_end_m - p.path_start_m) / 30.0 * rate_hz) as usize;
    let x: Vec<f64> = (0..n)
        .map(|i| p.path_start_m + 30.0 * i as f64 / rate_hz)
        .collect();
    let f: Vec<f64> = (0..n)
        .map(|i| 1e5 + 5e4 * (-((i % 2000) as f64) / 50.0).exp())
        .collect();
    stage.apply(&f, &x, rate_hz).unwrap()
}

/// Every f64 of the band results, as bits.
fn result_bits(r: &NoiseResults) -> Vec<u64> {
    let mut v: Vec<f64> = Vec::new();
    v.extend(&r.rail_power_w);
    v.extend(&r.sleeper_power_w);
    v.extend(r.field.rail_mean_square_m2_s2.iter().flatten());
    v.extend(r.field.sleeper_mean_square_m2_s2.iter().flatten());
    v.push(r.field_end_drop_db);
    v.iter().map(|x| x.to_bits()).collect()
}

/// Best of 3 times, s, of the SHA-256 and the XXH3-128 of `bytes` (the checksums of the
/// cache format before and after format versions 3 / 2 / 2 / 1).
fn checksum_times(bytes: &[u8]) -> (f64, f64) {
    use sha2::Digest;
    let (mut sha, mut xxh) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..3 {
        let t = Instant::now();
        std::hint::black_box(sha2::Sha256::digest(bytes));
        sha = sha.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        std::hint::black_box(xxhash_rust::xxh3::xxh3_128(bytes));
        xxh = xxh.min(t.elapsed().as_secs_f64());
    }
    (sha, xxh)
}

/// The best of 3 of reading the file at `path` into memory and of `decode` (checksum and
/// decoding) on its bytes, in s.
fn best_read_and_decode(path: &Path, mut decode: impl FnMut(&[u8])) -> (f64, f64) {
    let (mut file_s, mut decode_s) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..3 {
        let t = Instant::now();
        let bytes = std::fs::read(path).unwrap();
        file_s = file_s.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        decode(&bytes);
        decode_s = decode_s.min(t.elapsed().as_secs_f64());
    }
    (file_s, decode_s)
}

/// The default track's basis read from the cache: file, checksums and decoding, printed
/// beside the stage's (docs/benchmarks.md, "Cache reads"); the read is a hit and equals the
/// stored basis.
#[test]
fn the_track_basis_read_costs() {
    let s = common::default_scenario();
    let stage = TrackStage::new(&s, &common::modal_cache()).unwrap();
    let key = track_cache_key(&s);
    let path = CacheKind::TrackModes.file(Path::new(&common::modes_dir()), &key);
    let (file_s, decode_s) = best_read_and_decode(&path, |bytes| {
        let basis = railimpact::track::cache::decode(bytes, &key, stage.track().n_dof()).unwrap();
        assert!(basis == *stage.basis());
    });
    let bytes = std::fs::read(&path).unwrap();
    let (sha_s, xxh_s) = checksum_times(&bytes);
    eprintln!(
        "track basis: file {:.1} MB, read {:.1} ms, checksum and decoding {:.1} ms; checksum \
         alone SHA-256 {:.1} ms, XXH3-128 {:.1} ms (best of 3)",
        bytes.len() as f64 / 1e6,
        file_s * 1e3,
        decode_s * 1e3,
        sha_s * 1e3,
        xxh_s * 1e3
    );
}

fn status(dir: &Path, spec: &NoiseSpec) -> (NoiseStage, CacheStatus) {
    let st = NoiseStage::load_or_compute(spec, Some(dir)).unwrap();
    let c = st.cache_status().clone();
    (st, c)
}

/// The default stage: stored, then read in a few tens of milliseconds, equal to the computed
/// one in every stored bit (its re-encoding is byte-identical, its Debug text, which prints
/// every f64 in its shortest round-trip form, is identical) and applied alike.
#[test]
fn the_default_stage_reads_back_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let spec = noise_spec(&Scenario::default());
    let t = Instant::now();
    let (computed, s1) = status(dir.path(), &spec);
    let compute_s = t.elapsed().as_secs_f64();
    let path = stage_cache_file(dir.path(), &spec);
    assert_eq!(s1, CacheStatus::Stored(path.clone()));
    let mut read_s = f64::INFINITY;
    let mut read = None;
    for _ in 0..3 {
        let t = Instant::now();
        let (st, s2) = status(dir.path(), &spec);
        read_s = read_s.min(t.elapsed().as_secs_f64());
        assert_eq!(s2, CacheStatus::Hit(path.clone()));
        read = Some(st);
    }
    let read = read.unwrap();
    let key = stage_cache_key(&spec);
    // The read's parts: the file into memory, then the checksum and the decoding.
    let (file_s, decode_s) = best_read_and_decode(&path, |bytes| {
        drop(decode(bytes, &key, &spec).unwrap());
    });
    let size = std::fs::metadata(&path).unwrap().len();
    let bytes = std::fs::read(&path).unwrap();
    let (sha_s, xxh_s) = checksum_times(&bytes);
    eprintln!(
        "checksum of the {:.1} MB stage file: SHA-256 {:.1} ms, XXH3-128 {:.1} ms (best of 3)",
        size as f64 / 1e6,
        sha_s * 1e3,
        xxh_s * 1e3
    );
    eprintln!(
        "default noise stage: {} solves, file {:.1} MB, computed in {compute_s:.2} s, read in \
         {:.1} ms (best of 3: file {:.1} ms, checksum and decoding {:.1} ms)",
        computed.transfer.freqs_hz.len(),
        size as f64 / 1e6,
        read_s * 1e3,
        file_s * 1e3,
        decode_s * 1e3
    );
    assert!(encode(&computed, &key) == encode(&read, &key));
    assert_eq!(
        format!("{:?}", computed.transfer),
        format!("{:?}", read.transfer)
    );
    assert_eq!(
        format!("{:?}", computed.moving),
        format!("{:?}", read.moving)
    );
    assert_eq!(computed.spec(), read.spec());
    assert_eq!(computed.track_dofs, read.track_dofs);
    assert_eq!(
        computed.track_length_m.to_bits(),
        read.track_length_m.to_bits()
    );
    assert_eq!(result_bits(&apply(&computed)), result_bits(&apply(&read)));
    // Without a directory the stage is computed and no file touched.
    let other = tempfile::tempdir().unwrap();
    let st = NoiseStage::load_or_compute(&small_spec(), None).unwrap();
    assert_eq!(*st.cache_status(), CacheStatus::Disabled);
    assert_eq!(std::fs::read_dir(other.path()).unwrap().count(), 0);
}

/// A flipped byte, a truncation, another format version or another key: recomputed and
/// replaced (with the reason), the replacement reads back; another spec is another file; the
/// rail radiation choice is not part of the key (the stage holds both forms).
#[test]
fn a_damaged_or_foreign_file_is_recomputed_and_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let spec = small_spec();
    let path = stage_cache_file(dir.path(), &spec);
    let (first, s) = status(dir.path(), &spec);
    assert_eq!(s, CacheStatus::Stored(path.clone()));
    let key = stage_cache_key(&spec);
    let good = std::fs::read(&path).unwrap();
    assert_eq!(good, encode(&first, &key));
    let replaced_because = |bytes: &[u8], why: &str| {
        std::fs::write(&path, bytes).unwrap();
        let (st, s) = status(dir.path(), &spec);
        assert_eq!(s, CacheStatus::Replaced(path.clone(), why.into()));
        assert_eq!(
            std::fs::read(&path).unwrap(),
            good,
            "{why}: file not rewritten"
        );
        assert_eq!(result_bits(&apply(&st)), result_bits(&apply(&first)));
        let (_, s) = status(dir.path(), &spec);
        assert_eq!(s, CacheStatus::Hit(path.clone()));
    };
    let mut flipped = good.clone();
    flipped[good.len() / 3] ^= 0x10;
    replaced_because(&flipped, "checksum mismatch");
    replaced_because(&good[..good.len() - 1000], "checksum mismatch");
    replaced_because(&good[..20], "truncated file");
    let mut old = good.clone();
    old[8..12].copy_from_slice(&0u32.to_le_bytes());
    replaced_because(
        &old,
        &format!(
            "format version 0, expected {}",
            CacheKind::NoiseStage.format_version()
        ),
    );
    // The file of another spec under this spec's name.
    let mut wider = spec.clone();
    wider.params.band_max_hz = 1250.0;
    let (other, s) = status(dir.path(), &wider);
    let other_path = stage_cache_file(dir.path(), &wider);
    assert_ne!(other_path, path);
    assert_eq!(s, CacheStatus::Stored(other_path.clone()));
    assert_eq!(other.transfer.bands.len(), first.transfer.bands.len() + 1);
    replaced_because(&std::fs::read(&other_path).unwrap(), "key mismatch");
    // Another path of the wheel (a flat elsewhere) is another key.
    let mut moved = spec.clone();
    moved.params.force_position_m += 0.1;
    assert_ne!(stage_cache_key(&moved), key);
    // The "2d" rail radiation reads the same file and radiates by its own form.
    let mut two_d = spec.clone();
    two_d.params.rail_radiation = RailRadiation::TwoD;
    let (st, s) = status(dir.path(), &two_d);
    assert_eq!(s, CacheStatus::Hit(path.clone()));
    assert_eq!(st.params().rail_radiation, RailRadiation::TwoD);
    let mut computed = NoiseStage::new(&spec).unwrap();
    computed.set_rail_radiation(RailRadiation::TwoD);
    assert_eq!(result_bits(&apply(&st)), result_bits(&apply(&computed)));
    assert_ne!(result_bits(&apply(&st)), result_bits(&apply(&first)));
    // `railimpact cache clear` removes the stages with the bases.
    assert_eq!(railimpact::disk_cache::clear(dir.path()).unwrap(), 2);
    assert!(!path.exists() && !other_path.exists());
}

/// `railimpact run --contact hertz` cold (the noise stage computed and stored) and warm (read):
/// sound_power.csv and passby.csv byte-identical; summary.json and the report line say where the stage
/// came from, beside the track basis's `modal_cache`.
#[test]
fn a_run_with_the_stage_read_writes_the_same_files() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    std::fs::create_dir_all(&cache).unwrap();
    // The bases from the shared test cache when they are there (the noise stage is never).
    if let Ok(entries) = std::fs::read_dir(common::modes_dir()) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if !name.starts_with(CacheKind::NoiseStage.prefix()) && name.ends_with(".bin") {
                std::fs::copy(e.path(), cache.join(&name)).unwrap();
            }
        }
    }
    let scenario = tmp.path().join("s.toml");
    std::fs::write(&scenario, format!("[modes]\ncache_dir = {:?}\n", cache)).unwrap();
    let run = |out: &str| {
        let dir = tmp.path().join(out);
        let o = std::process::Command::new(common::BIN)
            .arg("run")
            .arg(&scenario)
            .args(["--contact", "hertz", "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        let stage = summary["run"]["noise_stage_cache"]
            .as_str()
            .unwrap()
            .to_string();
        let report = String::from_utf8_lossy(&o.stdout).into_owned();
        (dir, stage, report + &String::from_utf8_lossy(&o.stderr))
    };
    let (cold, cold_status, _) = run("cold");
    let (warm, warm_status, warm_report) = run("warm");
    let file = stage_cache_file(&cache, &noise_spec(&Scenario::default()));
    assert_eq!(cold_status, format!("computed, stored {}", file.display()));
    assert_eq!(warm_status, format!("read {}", file.display()));
    assert!(
        warm_report.contains(&format!("; noise stage: read {})", file.display())),
        "{warm_report}"
    );
    for name in ["sound_power.csv", "passby.csv", "equivalent_roughness.csv"] {
        let a = std::fs::read(cold.join(name)).unwrap();
        let b = std::fs::read(warm.join(name)).unwrap();
        assert!(a == b, "{name} differs warm vs cold");
    }
}

/// The library's default (`ModalCache::Off`) and `modes.cache = false` (`--no-cache`) read and
/// write no stage file; `ModalCache::FromScenario` stores it in `modes.cache_dir`.
#[test]
fn the_cache_is_the_callers_choice() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = Scenario::default();
    s.noise.band_min_hz = 400.0;
    s.noise.band_max_hz = 1000.0;
    s.modes.cache_dir = dir.path().display().to_string();
    let files = || std::fs::read_dir(dir.path()).unwrap().count();
    assert_eq!(RunOptions::default().modal_cache, ModalCache::Off);
    let off = noise_stage(&s, &ModalCache::Off).unwrap();
    assert_eq!(*off.cache_status(), CacheStatus::Disabled);
    let mut no_cache = s.clone();
    no_cache.modes.cache = false;
    let st = noise_stage(&no_cache, &ModalCache::FromScenario).unwrap();
    assert_eq!(*st.cache_status(), CacheStatus::Disabled);
    assert_eq!(files(), 0);
    let st = noise_stage(&s, &ModalCache::FromScenario).unwrap();
    let file = stage_cache_file(dir.path(), &noise_spec(&s));
    assert_eq!(*st.cache_status(), CacheStatus::Stored(file));
    assert_eq!(files(), 1);
    assert_eq!(result_bits(&apply(&st)), result_bits(&apply(&off)));
}
