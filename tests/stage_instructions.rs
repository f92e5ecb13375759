//! Instruction-count regression test: each stage of a run (track basis, wheel basis, one
//! Hertz time loop, the non-Hertz time loops of the flat and of the rolling-noise baseline,
//! noise stage, pass-by) on a reduced default scenario
//! (tests/stage_instructions/small.toml) runs under `valgrind --tool=callgrind`, which counts
//! the instructions executed (Ir) inside `measured_stage` of examples/stage_cost.rs, on one
//! rayon thread: a deterministic measure of the work, unlike a wall time on a shared machine.
//! The test fails when a stage executes more than 20 % more instructions than its reference in
//! tests/stage_instructions/reference.txt, and says so when one needs 20 % fewer (a speed-up
//! to record). Refresh the references after an intended change (docs/benchmarks.md):
//!
//! ```sh
//! RAILIMPACT_REFRESH_INSTRUCTIONS=1 cargo test --release --test stage_instructions
//! ```
//!
//! Skipped, with a message, without valgrind or in a debug build (its counts mean nothing for
//! the release binary). The counts depend on the compiler and on the SIMD paths the CPU
//! offers (faer and rustfft choose at run time), so the references are those of the CI
//! machine (x86_64 with AVX2 and FMA, rustc of `rust-toolchain` or the one named in the file).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The stages in the order of a run.
const STAGES: [&str; 7] = [
    "track-basis",
    "wheel-basis",
    "hertz",
    "nonhertz",
    "nonhertz-baseline",
    "noise-stage",
    "passby",
];

/// Largest allowed growth of a stage's count over its reference.
const MAX_GROWTH: f64 = 1.20;

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/stage_instructions")
}

/// examples/stage_cost of this build (cargo test builds the examples next to the tests:
/// target/PROFILE/deps/this-test -> target/PROFILE/examples/stage_cost).
fn example_binary() -> PathBuf {
    let exe = std::env::current_exe().expect("path of the test binary");
    exe.parent()
        .and_then(Path::parent)
        .expect("target/PROFILE")
        .join("examples/stage_cost")
}

fn valgrind_available() -> bool {
    Command::new("valgrind")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// References: "stage instructions" per line, '#' comments.
fn read_references(path: &Path) -> BTreeMap<String, u64> {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e} (refresh it, see the module docs)", path.display()));
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(i, l)| {
            let mut f = l.split_whitespace();
            match (f.next(), f.next().and_then(|n| n.parse().ok()), f.next()) {
                (Some(stage), Some(n), None) => (stage.to_string(), n),
                _ => panic!(
                    "{} line {}: expected 'STAGE INSTRUCTIONS', found {l:?}",
                    path.display(),
                    i + 1
                ),
            }
        })
        .collect()
}

/// Instructions callgrind counted for `stage` (its "totals:" line).
fn count(stage: &str, example: &Path, scenario: &Path, cache: &Path, work: &Path) -> u64 {
    let out = work.join(format!("callgrind.{stage}.out"));
    let status = Command::new("valgrind")
        .args([
            "--tool=callgrind",
            "--collect-atstart=no",
            "--toggle-collect=*measured_stage*",
        ])
        .arg(format!("--callgrind-out-file={}", out.display()))
        .arg(example)
        .arg(stage)
        .arg(scenario)
        .arg(cache)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .expect("valgrind runs");
    assert!(
        status.status.success(),
        "stage {stage} under callgrind failed: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    let text = std::fs::read_to_string(&out).expect("callgrind output");
    text.lines()
        .find_map(|l| l.strip_prefix("totals:"))
        .and_then(|t| t.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no totals line in {}", out.display()))
}

#[test]
fn no_stage_executes_more_than_a_fifth_more_instructions_than_its_reference() {
    if cfg!(debug_assertions) {
        eprintln!(
            "SKIPPED: instruction counts are those of the release build (cargo test --release)"
        );
        return;
    }
    if !valgrind_available() {
        eprintln!("SKIPPED: valgrind is not installed (apt-get install -y valgrind)");
        return;
    }
    let example = example_binary();
    assert!(
        example.exists(),
        "{} missing: cargo test builds the examples (cargo test --release --test stage_instructions)",
        example.display()
    );
    let work = tempfile::tempdir().expect("temporary directory");
    let cache = work.path().join("cache");
    let scenario = data_dir().join("small.toml");
    // The bases the hertz and passby stages load, computed natively (not counted).
    let prepared = Command::new(&example)
        .arg("prepare")
        .arg(&scenario)
        .arg(&cache)
        .output()
        .expect("stage_cost prepare runs");
    assert!(
        prepared.status.success(),
        "stage_cost prepare failed: {}",
        String::from_utf8_lossy(&prepared.stderr)
    );
    let counts: BTreeMap<&str, u64> = STAGES
        .iter()
        .map(|&s| (s, count(s, &example, &scenario, &cache, work.path())))
        .collect();
    let reference_path = data_dir().join("reference.txt");
    if std::env::var_os("RAILIMPACT_REFRESH_INSTRUCTIONS").is_some() {
        let mut text = String::from(
            "# Instructions (callgrind Ir, one rayon thread) of each stage of examples/stage_cost.rs\n\
             # on tests/stage_instructions/small.toml, release build; refresh with\n\
             # RAILIMPACT_REFRESH_INSTRUCTIONS=1 cargo test --release --test stage_instructions\n",
        );
        for s in STAGES {
            text.push_str(&format!("{s} {}\n", counts[s]));
        }
        std::fs::write(&reference_path, text).expect("write the references");
        eprintln!("references written to {}", reference_path.display());
        return;
    }
    let reference = read_references(&reference_path);
    let mut grown = Vec::new();
    for s in STAGES {
        let r = *reference
            .get(s)
            .unwrap_or_else(|| panic!("{}: no reference for {s}", reference_path.display()));
        let ratio = counts[s] as f64 / r as f64;
        eprintln!(
            "{s}: {} instructions, {ratio:.3} of the reference {r}",
            counts[s]
        );
        if ratio > MAX_GROWTH {
            grown.push(format!("{s} {ratio:.3}x"));
        } else if ratio < 1.0 / MAX_GROWTH {
            eprintln!("  {s} is more than 20 % cheaper: refresh the references to keep the gain");
        }
    }
    assert!(
        grown.is_empty(),
        "instruction counts grew by more than 20 %: {grown:?} (an intended change? refresh \
         the references, see the module docs)"
    );
}
