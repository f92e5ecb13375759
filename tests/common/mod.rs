//! Helpers shared by the integration tests: the modal cache of the test scratch directory,
//! scenario files pointing at it, the `railimpact run` arguments, and an A-weighting written
//! out independently of the library. (Each test binary uses a part of them.)
#![allow(dead_code)]

use railimpact::ModalCache;
use railimpact::Scenario;
use railimpact::app::run_cmd::{ContactChoice, RunCommand};
use std::path::{Path, PathBuf};

/// The `railimpact` binary built with the tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_railimpact");

/// The modal cache directory shared by the test binaries (one basis computation per track).
pub fn modes_dir() -> String {
    env!("CARGO_TARGET_TMPDIR").to_string() + "/modes"
}

/// [`modes_dir`] as the library's cache choice.
pub fn modal_cache() -> ModalCache {
    ModalCache::Dir(PathBuf::from(modes_dir()))
}

/// The default scenario (the paper's case) with `modes.cache_dir` = [`modes_dir`].
pub fn default_scenario() -> Scenario {
    let mut s = Scenario::default();
    s.modes.cache_dir = modes_dir();
    s
}

/// The default scenario with its worn-flat map replaced by one fresh flat of `length_m`
/// (centred 1 m along the wheel's circumference) and a run of `revolutions` after a 0.1 m
/// run-in: the impact of a flat whose edges are kinks.
pub fn fresh_flat_scenario(length_m: f64, revolutions: f64) -> Scenario {
    let mut s = Scenario::default();
    s.wheel_surface.measured_map.clear();
    s.wheel_surface.flats = vec![railimpact::scenario::FlatConfig {
        shape: railimpact::scenario::FlatShape::Fresh,
        length_m,
        depth_m: 0.0,
        centre_arc_m: 1.0,
    }];
    s.simulation.revolutions = revolutions;
    s.simulation.run_in_m = 0.1;
    s
}

/// Write `dir/name`: `[modes] cache_dir` = [`modes_dir`], then the TOML `extra` (which must
/// not hold a `[modes]` section).
pub fn scenario_file(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let path = dir.join(name);
    let cache = modes_dir();
    std::fs::write(&path, format!("[modes]\ncache_dir = \"{cache}\"\n{extra}")).unwrap();
    path
}

/// The arguments of `railimpact run SCENARIO --out OUT --contact CONTACT` (no other flag).
pub fn run_command(scenario: Option<PathBuf>, out: &Path, contact: ContactChoice) -> RunCommand {
    RunCommand {
        scenario,
        out_dir: out.to_path_buf(),
        contact,
        no_cache: false,
        measured: None,
        force_ref_n: None,
    }
}

/// IEC 61672-1:2013 A-weighting, Annex E (E.1, the pole frequencies of E.4 and the 1 kHz
/// normalisation), in dB: written out here independently of the library's.
pub fn a_weight_db(f: f64) -> f64 {
    let (f1, f2, f3, f4) = (20.598997f64, 107.65265f64, 737.86223f64, 12194.217f64);
    let r = |f: f64| {
        let s = f * f;
        f4 * f4 * s * s / ((s + f1 * f1) * ((s + f2 * f2) * (s + f3 * f3)).sqrt() * (s + f4 * f4))
    };
    20.0 * (r(f) / r(1000.0)).log10()
}
