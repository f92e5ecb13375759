//! sweep.png/.svg: the figures of sweep.csv against the sweep's first axis.

use crate::output::plot::{Axis, LineChart, Mark, Series};
use crate::output::run_plots::model_label;
use anyhow::{Result, anyhow};
use std::path::Path;

/// A figure plotted against the first axis: a column of sweep.csv, or minus a second one
/// (`minus`: the flat's increase over its baseline), times `factor`, with its axis label.
struct Plotted {
    column: &'static str,
    minus: Option<&'static str>,
    label: &'static str,
    factor: f64,
    /// Drawn only when some successful row has a value (the noise columns are empty without
    /// the noise stage or the baseline).
    optional: bool,
}

/// The figures plotted against the first axis, one panel each.
const PLOTTED: [Plotted; 8] = [
    Plotted {
        column: "peak_contact_force_n",
        minus: None,
        label: "Peak contact force (kN)",
        factor: 1e-3,
        optional: false,
    },
    Plotted {
        column: "contact_loss_duration_s",
        minus: None,
        label: "Time without contact (ms)",
        factor: 1e3,
        optional: false,
    },
    Plotted {
        column: "peak_rail_acceleration_m_s2",
        minus: None,
        label: "Peak rail acceleration (m/s²)",
        factor: 1.0,
        optional: false,
    },
    Plotted {
        column: "overall_acceleration_db",
        minus: None,
        label: "Overall rail acceleration level (dB)",
        factor: 1.0,
        optional: false,
    },
    Plotted {
        column: "track_lwa_db",
        minus: None,
        label: "Sound power L_WA, rail + half sleepers (dB(A) re 1e-12 W)",
        factor: 1.0,
        optional: true,
    },
    Plotted {
        column: "lafmax_db",
        minus: None,
        label: "Pass-by L_AFmax (dB re 20 µPa)",
        factor: 1.0,
        optional: true,
    },
    Plotted {
        column: "sel_db",
        minus: None,
        label: "Pass-by SEL (dB re (20 µPa)² s)",
        factor: 1.0,
        optional: true,
    },
    Plotted {
        column: "lafmax_db",
        minus: Some("baseline_lafmax_db"),
        label: "Flat minus baseline, ΔL_AFmax (dB)",
        factor: 1.0,
        optional: true,
    },
];

/// sweep.png/.svg: each figure of [`PLOTTED`] against the first axis, one line per model
/// and per combination of the other axes' values. Returns false when no case succeeded.
pub(super) fn plot_sweep(
    dir: &Path,
    axes: &[String],
    head: &[String],
    rows: &[&Vec<String>],
) -> Result<bool> {
    let col = |name: &str| {
        head.iter()
            .position(|h| h == name)
            .ok_or_else(|| anyhow!("sweep.csv has no column {name}"))
    };
    let (status, model) = (col("status")?, col("model")?);
    let ok: Vec<&Vec<String>> = rows.iter().copied().filter(|r| r[status] == "ok").collect();
    if ok.is_empty() {
        return Ok(false);
    }
    let x_col = 1;
    let numeric = ok.iter().all(|r| r[x_col].parse::<f64>().is_ok());
    let mut categories: Vec<String> = Vec::new();
    for r in &ok {
        if !categories.contains(&r[x_col]) {
            categories.push(r[x_col].clone());
        }
    }
    let x_of = |r: &Vec<String>| -> f64 {
        if numeric {
            r[x_col].parse().unwrap_or(f64::NAN)
        } else {
            categories.iter().position(|c| *c == r[x_col]).unwrap_or(0) as f64
        }
    };
    let x_label = if numeric {
        axes[0].clone()
    } else {
        format!("{} (values in order: {})", axes[0], categories.join(" | "))
    };
    // Series: model + the other axes' values, in order of first appearance.
    let mut keys: Vec<(String, String)> = Vec::new();
    let series_key = |r: &Vec<String>| -> (String, String) {
        let others: Vec<String> = axes
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, a)| format!("{a} = {}", r[1 + i]))
            .collect();
        (r[model].clone(), others.join(", "))
    };
    for r in &ok {
        let k = series_key(r);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut charts = Vec::new();
    for p in &PLOTTED {
        let c = col(p.column)?;
        let minus = p.minus.map(col).transpose()?;
        let value = |r: &Vec<String>| -> f64 {
            let v = r[c].parse::<f64>().unwrap_or(f64::NAN);
            let m = minus.map_or(Ok(0.0), |m| r[m].parse::<f64>());
            m.map_or(f64::NAN, |m| (v - m) * p.factor)
        };
        if p.optional && !ok.iter().any(|r| value(r).is_finite()) {
            continue;
        }
        let series = keys
            .iter()
            .map(|k| {
                let mut pts: Vec<(f64, f64)> = ok
                    .iter()
                    .filter(|r| series_key(r) == *k)
                    .map(|r| (x_of(r), value(r)))
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let name = if k.1.is_empty() {
                    model_label(&k.0)
                } else {
                    format!("{}, {}", model_label(&k.0), k.1)
                };
                Series::line(
                    name,
                    pts.iter().map(|p| p.0).collect(),
                    pts.iter().map(|p| p.1).collect(),
                )
                .with_mark(Mark::LinePoints)
            })
            .collect();
        charts.push(LineChart {
            title: p.label.to_string(),
            subtitle: format!(
                "{} successful case rows, one line per model and series",
                ok.len()
            ),
            x: Axis::linear(x_label.clone()),
            y: Axis::linear(p.label),
            series,
        });
    }
    LineChart::save_panels_png_and_svg(&charts, 2, dir, "sweep")?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::run::FIGURE_COLUMNS;

    /// sweep.csv rows of a speed sweep, two models; the noise columns filled or empty.
    fn table(noise: bool) -> (Vec<String>, Vec<Vec<String>>) {
        let mut head: Vec<String> = ["case", "vehicle.speed_m_s", "model"]
            .map(String::from)
            .to_vec();
        head.extend(FIGURE_COLUMNS.iter().map(|c| c.to_string()));
        head.extend(["status", "message", "wall_s"].map(String::from));
        let mut rows = Vec::new();
        for (i, v) in [10.0, 20.0, 30.0].iter().enumerate() {
            for (m, model) in ["hertz", "nonhertz"].iter().enumerate() {
                let mut r = vec![i.to_string(), v.to_string(), model.to_string()];
                for (k, c) in FIGURE_COLUMNS.iter().enumerate() {
                    let is_noise = FIGURE_COLUMNS[6..].contains(c);
                    let x = 100.0 + 10.0 * k as f64 + v + m as f64;
                    r.push(if is_noise && !noise {
                        String::new()
                    } else {
                        x.to_string()
                    });
                }
                r.extend(["ok".into(), String::new(), "1.0".into()]);
                rows.push(r);
            }
        }
        (head, rows)
    }

    #[test]
    fn sweep_plot_gains_the_noise_panels_when_the_columns_hold_values() {
        for noise in [true, false] {
            let (head, rows) = table(noise);
            let refs: Vec<&Vec<String>> = rows.iter().collect();
            let dir = tempfile::tempdir().unwrap();
            let axes = vec!["vehicle.speed_m_s".to_string()];
            assert!(plot_sweep(dir.path(), &axes, &head, &refs).unwrap());
            let svg = std::fs::read_to_string(dir.path().join("sweep.svg")).unwrap();
            assert!(svg.contains("Peak contact force (kN)"));
            for label in [
                "Pass-by L_AFmax (dB re 20 µPa)",
                "Pass-by SEL (dB re (20 µPa)² s)",
                "Flat minus baseline, ΔL_AFmax (dB)",
                "Sound power L_WA",
            ] {
                assert_eq!(svg.contains(label), noise, "{label}, noise columns {noise}");
            }
            // The ΔL panel plots lafmax - baseline_lafmax: here 10 x (8 - 10) = -20 dB for
            // every row, the value the axis must span.
            if noise {
                assert!(svg.contains("-20"), "ΔL_AFmax axis without -20");
            }
        }
    }
}
