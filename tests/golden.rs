//! Golden figures: the headline numbers users quote from the default run (the paper's case)
//! and from `examples/smooth-rail.toml` are those of the committed
//! `docs/default-run/summary.json` and `docs/smooth-rail-run/summary.json`, so a change that
//! moves a published figure fails here, naming the figure.
//!
//! The README's table of both runs is generated from the same two files
//! (`examples/readme_table`) and `tests/docs.rs` checks the table against them; this test
//! checks the files against the code. A change that is meant to move the figures regenerates
//! all of them with `docs/default-run/generate.sh`.
//!
//! Tolerance: a run is bit-reproducible (same input, same output, whatever the thread count:
//! no scheduling-dependent summation), so the figures agree exactly; [`RELATIVE_TOLERANCE`]
//! = 1e-9 only absorbs the last-ulp rounding of a decimal read back from JSON (serde_json's
//! default float parser may be one ulp off the correctly rounded value, 2.2e-16 relative).
//! The non-Hertz model's figures get [`NONHERTZ_RELATIVE_TOLERANCE`] instead: its CG takes
//! its directions' products in f32 (docs/numerics.md, "Mixed precision in the CG"), so where
//! it stops within the solver's tolerance is a step function of round-off in its input (a
//! time loop summing in another order, another CPU's FFT kernels). Measured: reordering the
//! modal loop's sums moved these figures by at most 2.6e-9 relative (the peak rail
//! acceleration); 1e-7 leaves a margin of ~40 and stays 100 times below the solver's
//! tolerance (1e-5), so a real change of the model still fails here.

mod common;

use railimpact::output::summary::{OutputTimes, Summary};
use railimpact::{RunOptions, Scenario, run};
use serde_json::Value;
use std::path::Path;

/// Largest relative difference |new - committed| / max(|new|, |committed|) accepted.
const RELATIVE_TOLERANCE: f64 = 1e-9;
/// The same for the figures of the non-Hertz model (see the module documentation).
const NONHERTZ_RELATIVE_TOLERANCE: f64 = 1e-7;

/// The compared figures of each model: paths below `models.<model>` in summary.json (`/`
/// separated). A path missing from the committed file and from the run is skipped (e.g. the
/// baseline of the smooth-rail run, which has none); missing from one only, it fails. Extend
/// the list as summary.json gains headline keys.
const MODEL_FIGURES: &[&str] = &[
    // Interaction: peak forces, flight (contact loss) time, overall levels.
    "peak_contact_force_n",
    "min_contact_force_n",
    "contact_loss_duration_s",
    "peak_rail_acceleration_m_s2",
    "mean_force_before_impact_n",
    "overall_force_db",
    "overall_acceleration_db",
    // Sound power L_WA, dB re 1e-12 W: rail, sleepers, track, wheel, total, and the
    // rolling-noise baseline and impact excess Delta L.
    "noise/rail_lwa_db",
    "noise/sleeper_lwa_db",
    "noise/track_lwa_db",
    "noise/wheel_lwa_db",
    "noise/total_lwa_db",
    "noise/baseline_track_lwa_db",
    "noise/baseline_total_lwa_db",
    "noise/delta_track_lwa_db",
    "noise/delta_total_lwa_db",
    // Pass-by at the receiver, dB re 20 uPa: the track's L_AFmax, SEL, their baseline and
    // Delta L.
    "noise/passby/lafmax_db",
    "noise/passby/sel_db",
    "noise/passby/baseline_lafmax_db",
    "noise/passby/baseline_sel_db",
    "noise/passby/delta_lafmax_db",
    "noise/passby/delta_sel_db",
    // The same for the wheel and for wheel + track (both rails and wheels, far_side).
    "noise/passby/wheel_lafmax_db",
    "noise/passby/wheel_sel_db",
    "noise/passby/total_lafmax_db",
    "noise/passby/total_sel_db",
    "noise/passby/baseline_total_lafmax_db",
    "noise/passby/baseline_total_sel_db",
    "noise/passby/delta_total_lafmax_db",
    "noise/passby/delta_total_sel_db",
];

/// The summary.json of a run of `scenario` through the library.
fn summary_of(mut scenario: Scenario, origin: &str) -> Value {
    scenario.modes.cache_dir = common::modes_dir();
    let results = run(
        &scenario,
        &RunOptions::new().with_modal_cache(common::modal_cache()),
    )
    .unwrap_or_else(|e| panic!("{origin}: {e}"));
    let times = OutputTimes {
        output_s: 0.0,
        total_s: 0.0,
    };
    let text = Summary::new(&results, origin, times).to_json().unwrap();
    serde_json::from_str(&text).unwrap()
}

fn committed(path: &str) -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

/// Every [`MODEL_FIGURES`] entry of every model of `committed` against `new`; returns the
/// differences found and the number of figures compared.
fn compare(new: &Value, committed: &Value) -> (Vec<String>, usize) {
    let (mut bad, mut compared) = (Vec::new(), 0);
    let models = committed["models"].as_object().expect("models");
    assert!(!models.is_empty());
    for (model, figures) in models {
        let tolerance = if model == "nonhertz" {
            NONHERTZ_RELATIVE_TOLERANCE
        } else {
            RELATIVE_TOLERANCE
        };
        for key in MODEL_FIGURES {
            let pointer = format!("/{key}");
            let old = figures.pointer(&pointer).and_then(Value::as_f64);
            let now = new["models"][model]
                .pointer(&pointer)
                .and_then(Value::as_f64);
            match (old, now) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    compared += 1;
                    let scale = a.abs().max(b.abs());
                    if (a - b).abs() > tolerance * scale {
                        bad.push(format!(
                            "{model} {key}: committed {a}, now {b} ({:+.3e} relative)",
                            (b - a) / scale
                        ));
                    }
                }
                (a, b) => bad.push(format!("{model} {key}: committed {a:?}, now {b:?}")),
            }
        }
    }
    (bad, compared)
}

fn check(new: &Value, path: &str, at_least: usize) {
    let (bad, compared) = compare(new, &committed(path));
    assert!(
        bad.is_empty(),
        "the run's figures differ from {path}:\n  {}\nIf the change is intended, run \
         docs/default-run/generate.sh to regenerate the committed runs and the README table.",
        bad.join("\n  ")
    );
    assert!(
        compared >= at_least,
        "{path}: only {compared} figures compared"
    );
}

#[test]
fn default_run_reproduces_the_committed_figures() {
    let new = summary_of(Scenario::default(), "built-in default");
    // Two models, every figure present (the default run has the baseline).
    check(
        &new,
        "docs/default-run/summary.json",
        2 * MODEL_FIGURES.len(),
    );
}

#[test]
fn smooth_rail_run_reproduces_the_committed_figures() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/smooth-rail.toml");
    let new = summary_of(Scenario::load(&path).unwrap(), "examples/smooth-rail.toml");
    // Two models; no rail roughness, hence no baseline nor Delta L, and a rigid wheel, hence
    // no wheel or total power: the 7 interaction figures, the rail, sleeper and track L_WA,
    // L_AFmax and SEL.
    check(&new, "docs/smooth-rail-run/summary.json", 2 * 12);
}
