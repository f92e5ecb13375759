//! The pass-by files of `railimpact run` (docs/passby.md):
//!
//! - `passby.csv`: one row per reception time, `time_s` (0 when the wheel is at the
//!   microphone's foot), `wheel_position_m` (V t, relative to the microphone's foot), then
//!   per model `<model>_lpaf_db` (the track: rails and half sleepers), with the flexible
//!   wheel `<model>_wheel_lpaf_db` and `<model>_total_lpaf_db` (wheel + track), and, with the
//!   baseline, the same with `baseline_` in front: L_pAF(t) in dB re 20 uPa (A-weighted,
//!   time weighting F);
//! - `passby.png/.svg`: what the microphone hears (the total with the flexible wheel, else
//!   the track) against time over the event, models solid, baselines dashed, each L_AFmax
//!   marked by a point and given in the legend.

use super::plot::{Axis, LineChart, Mark, Series};
use super::tables::{passby_columns, passby_csv};
use crate::atomic::write_string_atomic;
use crate::passby::{PassByLevels, PassByResults};
use anyhow::{Result, bail};
use std::path::Path;

/// The file names written by [`write_passby_files`].
pub const PASSBY_FILES: [&str; 3] = ["passby.csv", "passby.png", "passby.svg"];

/// The plot shows this many dB below the highest L_AFmax.
pub const PLOT_RANGE_DB: f64 = 40.0;

/// Room above the highest L_AFmax, dB: the legend (four entries for two models and their
/// baselines) fits above the curves there.
pub const PLOT_HEADROOM_DB: f64 = 14.0;

/// The time axis spans where some curve lies within this many dB of its own L_AFmax (the
/// event; the far-to-far tails of the computed range carry little of the exposure), with
/// [`PLOT_TIME_MARGIN`] of that span added on each side.
pub const PLOT_EVENT_DB: f64 = 15.0;

/// Fraction of the event span added on each side of the time axis.
pub const PLOT_TIME_MARGIN: f64 = 0.15;

/// At most this many points per plotted series: the samples are grouped in blocks and each
/// block drawn by its largest level, so the F-weighted peaks after each impact stay visible.
pub const PLOT_POINTS: usize = 2000;

/// The time span of the event: from the first to the last sample at which some curve of
/// `cols` is within [`PLOT_EVENT_DB`] of its L_AFmax, widened by [`PLOT_TIME_MARGIN`] each
/// side and kept inside the computed range.
fn event_span_s(t: &[f64], cols: &[(String, &PassByLevels)]) -> (f64, f64) {
    let mut span = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, l) in cols {
        for (ti, v) in t.iter().zip(&l.lpaf_db) {
            if *v >= l.lafmax_db - PLOT_EVENT_DB {
                span = (span.0.min(*ti), span.1.max(*ti));
            }
        }
    }
    let (first, last) = (t[0], t[t.len() - 1]);
    if span.0 >= span.1 {
        return (first, last);
    }
    let pad = PLOT_TIME_MARGIN * (span.1 - span.0);
    ((span.0 - pad).max(first), (span.1 + pad).min(last))
}

/// L_pAF against time for every model and baseline, L_AFmax marked: models solid, baselines
/// dashed, each curve and its marker in a colour of its own (Hertz, non-Hertz, then their
/// baselines); levels below the plot's floor are left out (the curve is broken there), not
/// drawn on the axis.
pub fn passby_chart(names: &[&str], r: &PassByResults, case: &str) -> Result<LineChart> {
    // The total where there is one, else the track; not the wheel alone.
    let with_wheel = !r.total.is_empty();
    let cols: Vec<(String, &PassByLevels)> = passby_columns(names, r)?
        .into_iter()
        .filter(|(n, _)| {
            !n.ends_with("_wheel_lpaf_db") && (n.ends_with("_total_lpaf_db") == with_wheel)
        })
        .collect();
    let top = cols
        .iter()
        .map(|(_, l)| l.lafmax_db)
        .fold(f64::NEG_INFINITY, f64::max);
    if !top.is_finite() {
        bail!("passby: no sound at the microphone");
    }
    let floor = top - PLOT_RANGE_DB;
    let t = &r.passby.time_s;
    let (t0, t1) = event_span_s(t, &cols);
    let block = t.len().div_ceil(PLOT_POINTS).max(1);
    let models = cols
        .iter()
        .filter(|(n, _)| !n.starts_with("baseline_"))
        .count();
    let mut series = Vec::new();
    let (mut n_model, mut n_baseline) = (0, 0);
    for (name, l) in &cols {
        let baseline = name.starts_with("baseline_");
        let colour = if baseline {
            n_baseline += 1;
            models + n_baseline - 1
        } else {
            n_model += 1;
            n_model - 1
        };
        // Block maxima, then the runs of consecutive blocks above the floor.
        let points: Vec<(f64, f64)> = t
            .chunks(block)
            .zip(l.lpaf_db.chunks(block))
            .map(|(tc, lc)| {
                let (k, v) = lc
                    .iter()
                    .enumerate()
                    .fold(
                        (0, f64::NEG_INFINITY),
                        |b, (k, &v)| if v > b.1 { (k, v) } else { b },
                    );
                (tc[k], v)
            })
            .filter(|(ti, _)| (t0..=t1).contains(ti))
            .collect();
        let model = name
            .trim_start_matches("baseline_")
            .trim_end_matches("_lpaf_db")
            .trim_end_matches("_total");
        let label = format!(
            "{}, {}: L_AFmax {:.1} dB",
            match model {
                "hertz" => "Hertz",
                "nonhertz" => "non-Hertz",
                other => other,
            },
            match (baseline, with_wheel) {
                (true, false) => "baseline",
                (false, false) => "flat",
                (true, true) => "baseline, wheel + track",
                (false, true) => "flat, wheel + track",
            },
            l.lafmax_db
        );
        let mark = if baseline { Mark::Dashed } else { Mark::Line };
        let mut first = true;
        // A NaN level counts as below the floor.
        for run in points.split(|(_, v)| v.partial_cmp(&floor).is_none_or(|o| o.is_lt())) {
            if run.is_empty() {
                continue;
            }
            let (x, y): (Vec<f64>, Vec<f64>) = run.iter().copied().unzip();
            let text = if first { label.clone() } else { String::new() };
            first = false;
            series.push(Series::line(text, x, y).with_mark(mark).with_colour(colour));
        }
        series.push(
            Series::line(String::new(), vec![t[l.lafmax_index]], vec![l.lafmax_db])
                .with_mark(Mark::LinePoints)
                .with_colour(colour),
        );
    }
    let g = &r.params.geometry;
    Ok(LineChart {
        title: format!(
            "Pass-by, L_pAF at {:.2} m from the rail, {:.2} m above its head",
            g.distance_m, g.height_m
        ),
        subtitle: case.into(),
        x: Axis::linear("Time (s), 0 = wheel at the microphone's foot").with_range(t0, t1),
        y: Axis::linear("L_pAF (dB re 20 µPa)").with_range(floor, top + PLOT_HEADROOM_DB),
        series,
    })
}

/// Write `passby.csv` and `passby.png/.svg` in `dir`; `case` is the plot's subtitle.
pub fn write_passby_files(dir: &Path, names: &[&str], r: &PassByResults, case: &str) -> Result<()> {
    write_string_atomic(&dir.join(PASSBY_FILES[0]), &passby_csv(names, r)?)?;
    passby_chart(names, r, case)?.save_png_and_svg(dir, "passby")
}
