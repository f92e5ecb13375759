//! The noise files of `railimpact run` (docs/noise.md):
//!
//! - `sound_power.csv`: one row per band, `band_centre_hz` (nominal centre) then per model
//!   `<model>_rail_db`, `<model>_sleeper_db`, `<model>_track_db`: band sound power levels
//!   averaged over the analysis window, dB re 1e-12 W, one rail and its half sleepers; then
//!   the same three columns `baseline_<model>_...` of the rolling-noise baseline;
//! - `sound_power.png/.svg`: those band levels, one panel per model: the track total, the
//!   rail, the sleepers, with the flexible wheel the wheel and the total (wheel + track), and
//!   the baseline's track (and total), the overall A-weighted levels in the legend; the title
//!   says what is counted (one rail with its half sleepers, and one wheel when it is drawn);
//! - `vibration_field.png`: the rail velocity level (dB re 1e-9 m/s) against position along
//!   the rail and band, as a colour map, one panel per model: where the track radiates.

use super::plot::{Axis, FONT, LineChart, Mark, Series, Tick, ensure_font};
use super::run_plots::model_label;
use super::tables::sound_power_csv;
use crate::atomic::{produce_atomic, write_string_atomic};
use crate::noise::{NoiseResults, VELOCITY_REFERENCE_M_S};
use crate::signal::levels::level_db;
use anyhow::{Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use std::path::Path;

/// The file names written by [`write_noise_files`].
pub const NOISE_FILES: [&str; 4] = [
    "sound_power.csv",
    "sound_power.png",
    "sound_power.svg",
    "vibration_field.png",
];

/// Dynamic range of the colour scale of `vibration_field.png`, dB below its maximum.
pub const FIELD_RANGE_DB: f64 = 60.0;

/// Band sound power levels per model, one chart (panel) each: the track total (rail + half
/// sleepers, thick), the rail, the sleepers and, with `baseline` (in the same model order),
/// the rolling-noise baseline's track total (dashed); overall A-weighted levels in the legend.
pub fn sound_power_charts(
    models: &[(&str, &NoiseResults)],
    baseline: &[(&str, &NoiseResults)],
    case: &str,
) -> Result<Vec<LineChart>> {
    let Some((_, first)) = models.first() else {
        bail!("sound_power: no noise results");
    };
    let (Some(lo), Some(hi)) = (first.bands.first(), first.bands.last()) else {
        bail!("sound_power: no bands");
    };
    let centres: Vec<f64> = first.bands.iter().map(|b| b.centre_hz()).collect();
    let mut charts = Vec::new();
    for (i, (name, r)) in models.iter().enumerate() {
        let mut series = vec![
            Series::line(
                format!("track (rail + sleepers), {:.1} dB(A)", r.track_lwa_db()),
                centres.clone(),
                r.track_db(),
            )
            .with_mark(Mark::Thick)
            .with_colour(0),
            Series::line(
                format!("rail, {:.1} dB(A)", r.rail_lwa_db()),
                centres.clone(),
                r.rail_db(),
            )
            .with_mark(Mark::LinePoints)
            .with_colour(1),
            Series::line(
                format!("sleepers, {:.1} dB(A)", r.sleeper_lwa_db()),
                centres.clone(),
                r.sleeper_db(),
            )
            .with_mark(Mark::Dashed)
            .with_colour(2),
        ];
        if let (Some(wheel), Some(total), Some(lw), Some(lt)) = (
            r.wheel_db(),
            r.total_db(),
            r.wheel_lwa_db(),
            r.total_lwa_db(),
        ) {
            series.push(
                Series::line(format!("wheel, {lw:.1} dB(A)"), centres.clone(), wheel)
                    .with_mark(Mark::LinePoints)
                    .with_colour(3),
            );
            series.push(
                Series::line(
                    format!("total (wheel + track), {lt:.1} dB(A)"),
                    centres.clone(),
                    total,
                )
                .with_mark(Mark::Thick)
                .with_colour(4),
            );
        }
        if let Some((_, b)) = baseline.get(i) {
            series.push(
                Series::line(
                    format!("baseline (no flat): track, {:.1} dB(A)", b.track_lwa_db()),
                    centres.clone(),
                    b.track_db(),
                )
                .with_mark(Mark::Dashed)
                .with_colour(5),
            );
            if let (Some(total), Some(lt)) = (b.total_db(), b.total_lwa_db()) {
                series.push(
                    Series::line(
                        format!("baseline (no flat): total, {lt:.1} dB(A)"),
                        centres.clone(),
                        total,
                    )
                    .with_mark(Mark::Dashed)
                    .with_colour(6),
                );
            }
        }
        // The track's powers are one rail's with its half sleepers; the flexible wheel's, when
        // drawn, one wheel's (docs/wheel-noise.md, section 3).
        let counted = if r.wheel_db().is_some() {
            "one wheel and one rail with its half sleepers"
        } else {
            "one rail and its half sleepers"
        };
        charts.push(LineChart {
            title: format!("Sound power, {counted}, {}", model_label(name)),
            subtitle: format!("{case}; averaged over one wheel revolution"),
            x: Axis::log("One-third-octave band centre frequency (Hz)")
                .with_range(lo.lower_edge_hz(), hi.upper_edge_hz())
                .with_ticks(Tick::octaves(&first.bands), centres.clone()),
            y: Axis::linear("Sound power level (dB re 1e-12 W)"),
            series,
        });
    }
    Ok(charts)
}

/// Draw the rail velocity level of each model against position and band as a colour map.
pub fn save_vibration_field(path: &Path, models: &[(&str, &NoiseResults)]) -> Result<()> {
    if models.is_empty() {
        bail!("vibration_field: no noise results");
    }
    ensure_font();
    let levels: Vec<Vec<Vec<f64>>> = models
        .iter()
        .map(|(_, r)| {
            r.field
                .rail_mean_square_m2_s2
                .iter()
                .map(|band| {
                    band.iter()
                        .map(|&ms| level_db(ms, VELOCITY_REFERENCE_M_S))
                        .collect()
                })
                .collect()
        })
        .collect();
    let top = levels
        .iter()
        .flatten()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    if !top.is_finite() {
        bail!("vibration_field: the field has no energy");
    }
    let bottom = top - FIELD_RANGE_DB;
    let height = 80 + 440 * models.len() as u32;
    produce_atomic(path, |tmp| {
        let root = BitMapBackend::new(tmp, (1200, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let (body, bar) = root.split_horizontally(1010);
        let panels = body.split_evenly((models.len(), 1));
        for ((panel, (name, r)), lv) in panels.iter().zip(models).zip(&levels) {
            draw_field_panel(panel, name, r, lv, bottom)?;
        }
        draw_colour_bar(&bar, bottom, top)?;
        root.present().map_err(|e| anyhow!("{e}"))
    })
}

/// One model's panel of the vibration field: the band levels `lv[band][position]` as
/// coloured cells from `bottom` to `bottom + FIELD_RANGE_DB`, octave bands labelled, the
/// inner edges of the absorbing zones as white lines.
fn draw_field_panel(
    panel: &DrawingArea<BitMapBackend<'_>, Shift>,
    name: &str,
    r: &NoiseResults,
    lv: &[Vec<f64>],
    bottom: f64,
) -> Result<()> {
    let x = &r.field.position_m;
    let (x0, x1) = (x[0], x[x.len() - 1]);
    let nb = r.bands.len();
    let mut chart = ChartBuilder::on(panel)
        .caption(
            format!(
                "Rail velocity level (dB re 1e-9 m/s), {}: end drop {:.1} dB",
                model_label(name),
                r.field_end_drop_db
            ),
            (FONT, 24),
        )
        .margin(12)
        .x_label_area_size(56)
        .y_label_area_size(86)
        .build_cartesian_2d(x0..x1, -0.5..nb as f64 - 0.5)
        .map_err(|e| anyhow!("{e}"))?;
    let bands = r.bands.clone();
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("Position along the rail (m)")
        .y_desc("Band centre (Hz)")
        .label_style((FONT, 17))
        .axis_desc_style((FONT, 20))
        .y_labels(nb + 1)
        .y_label_formatter(&|v| {
            // Band b is drawn over [b - 1/2, b + 1/2]: label the octave bands.
            let i = v.round();
            if (v - i).abs() > 1e-6 || i < 0.0 {
                return String::new();
            }
            bands.get(i as usize).map_or(String::new(), |b| {
                if b.index.rem_euclid(3) == 0 {
                    b.label()
                } else {
                    String::new()
                }
            })
        })
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    let dx = if x.len() > 1 { x[1] - x[0] } else { 1.0 };
    chart
        .draw_series(lv.iter().enumerate().flat_map(|(b, row)| {
            row.iter().enumerate().map(move |(i, &l)| {
                let t = ((l - bottom) / FIELD_RANGE_DB).clamp(0.0, 1.0);
                let c = ViridisRGB::get_color(t);
                Rectangle::new(
                    [
                        (x[i] - 0.5 * dx, b as f64 - 0.5),
                        (x[i] + 0.5 * dx, b as f64 + 0.5),
                    ],
                    c.filled(),
                )
            })
        }))
        .map_err(|e| anyhow!("{e}"))?;
    // The inner edges of the absorbing zones.
    let (a, e) = r.field.free_rail_m;
    for xe in [a, e] {
        chart
            .draw_series(LineSeries::new(
                [(xe, -0.5), (xe, nb as f64 - 0.5)],
                WHITE.stroke_width(2),
            ))
            .map_err(|e| anyhow!("{e}"))?;
    }
    Ok(())
}

/// The colour bar of the vibration field, `bottom` to `top` dB re 1e-9 m/s.
fn draw_colour_bar(
    bar: &DrawingArea<BitMapBackend<'_>, Shift>,
    bottom: f64,
    top: f64,
) -> Result<()> {
    let mut cb = ChartBuilder::on(bar)
        .margin_top(40)
        .margin_bottom(60)
        .margin_left(30)
        .margin_right(10)
        .y_label_area_size(100)
        .build_cartesian_2d(0.0..1.0, bottom..top)
        .map_err(|e| anyhow!("{e}"))?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("Rail velocity level (dB re 1e-9 m/s)")
        .y_label_style((FONT, 17))
        .axis_desc_style((FONT, 20))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    let steps = 120;
    cb.draw_series((0..steps).map(|i| {
        let l0 = bottom + FIELD_RANGE_DB * i as f64 / steps as f64;
        let l1 = bottom + FIELD_RANGE_DB * (i + 1) as f64 / steps as f64;
        let c = ViridisRGB::get_color((i as f64 + 0.5) / steps as f64);
        Rectangle::new([(0.0, l0), (1.0, l1)], c.filled())
    }))
    .map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

/// Write `sound_power.csv` (the columns of `models`, then of `baseline`, named
/// `baseline_<model>`), `sound_power.png/.svg` and `vibration_field.png` (`models` only) in
/// `dir`; `case` (speed, flat, models) is the plots' subtitle.
pub fn write_noise_files(
    dir: &Path,
    models: &[(&str, &NoiseResults)],
    baseline: &[(&str, &NoiseResults)],
    case: &str,
) -> Result<()> {
    let columns: Vec<(&str, &NoiseResults)> = models.iter().chain(baseline).copied().collect();
    // The sound-power files and the vibration field in parallel (each file as written
    // alone); the first error in file order is returned.
    let (sound_power, field) = rayon::join(
        || {
            write_string_atomic(&dir.join(NOISE_FILES[0]), &sound_power_csv(&columns)?)?;
            let charts = sound_power_charts(models, baseline, case)?;
            LineChart::save_panels_png_and_svg(&charts, 1, dir, "sound_power")
        },
        || save_vibration_field(&dir.join(NOISE_FILES[3]), models),
    );
    sound_power.and(field)
}
