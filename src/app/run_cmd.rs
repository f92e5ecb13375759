//! `railimpact run`: the paper's simulation, both contact models, with all result files.

use crate::Scenario;
use crate::interaction::{History, RunMetrics, Wheel, eq14_force_n};
use crate::output::atomic::{write_atomic, write_string_atomic};
use crate::simulation::{ContactModel, Prepared, StageTimings};
use crate::track::CacheStatus;
use anyhow::{Context, Result};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which contact models to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ContactChoice {
    /// Hertzian spring only.
    Hertz,
    /// Non-Hertzian influence-coefficient model only.
    Nonhertz,
    /// Both, side by side (the paper's comparison).
    Both,
}

impl ContactChoice {
    fn models(self) -> Vec<ContactModel> {
        match self {
            Self::Hertz => vec![ContactModel::Hertz],
            Self::Nonhertz => vec![ContactModel::NonHertz],
            Self::Both => vec![ContactModel::Hertz, ContactModel::NonHertz],
        }
    }
}

/// Options of `railimpact run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Scenario file; the built-in default when `None`.
    pub scenario: Option<PathBuf>,
    /// Output directory.
    pub out_dir: PathBuf,
    /// Models to run.
    pub contact: ContactChoice,
    /// Ignore the modal cache (compute, do not store).
    pub no_cache: bool,
}

/// One model's entry in summary.json.
#[derive(Debug, Serialize)]
struct ModelSummary {
    #[serde(flatten)]
    metrics: RunMetrics,
    /// Largest |eq. 14 force - contact-law force| while in contact, N.
    eq14_max_difference_n: f64,
    /// Contact-law evaluations per time step (incl. run-in).
    law_evaluations_per_step: f64,
}

/// summary.json.
#[derive(Debug, Serialize)]
struct Summary {
    scenario: String,
    models: BTreeMap<&'static str, ModelSummary>,
    timing: Timing,
    run: RunInfo,
}

#[derive(Debug, Serialize)]
struct Timing {
    #[serde(flatten)]
    stages: StageTimings,
    output_s: f64,
    total_s: f64,
}

#[derive(Debug, Serialize)]
struct RunInfo {
    time_step_s: f64,
    steps: usize,
    window_start_position_m: f64,
    window_end_position_m: f64,
    impact_position_m: f64,
    flat_centre_arc_m: f64,
    accelerometer_position_m: f64,
    track_dofs: usize,
    modes: usize,
    modal_cache: String,
}

fn cache_text(c: &CacheStatus) -> String {
    match c {
        CacheStatus::Disabled => "disabled".to_string(),
        CacheStatus::Hit(p) => format!("read {}", p.display()),
        CacheStatus::Stored(p) => format!("computed, stored {}", p.display()),
        CacheStatus::Replaced(p, why) => format!("computed, replaced {} ({why})", p.display()),
        CacheStatus::NotStored(p, why) => {
            format!("computed, not stored at {} ({why})", p.display())
        }
    }
}

/// Largest |eq. 14 - law| over samples where the force is positive at the sample and both
/// neighbours (the central difference is meaningful there).
fn eq14_difference(eq14: &[f64], hist: &History) -> f64 {
    let f = &hist.contact_force_n;
    (1..f.len().saturating_sub(1))
        .filter(|&n| f[n - 1] > 0.0 && f[n] > 0.0 && f[n + 1] > 0.0)
        .map(|n| (eq14[n] - f[n]).abs())
        .fold(0.0, f64::max)
}

fn progress_bars(models: &[ContactModel], steps: usize) -> (MultiProgress, Vec<ProgressBar>) {
    let multi = MultiProgress::new();
    let style =
        ProgressStyle::with_template("{prefix:>9} [{bar:40}] {percent:>3}% {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
    let bars = models
        .iter()
        .map(|m| {
            let b = multi.add(ProgressBar::new(steps as u64));
            b.set_style(style.clone());
            b.set_prefix(m.name());
            b
        })
        .collect();
    (multi, bars)
}

/// Run the simulation and write every output file; returns the text printed at the end.
pub fn run(opts: &RunOptions) -> Result<String> {
    let start = Instant::now();
    let mut scenario = Scenario::load_or_default(opts.scenario.as_deref())?;
    if opts.no_cache {
        scenario.modes.cache = false;
    }
    let origin = opts
        .scenario
        .as_ref()
        .map_or("built-in default".to_string(), |p| p.display().to_string());
    let models = opts.contact.models();
    let mut prepared = Prepared::new(scenario).context("preparing the simulation")?;
    let (_multi, bars) = progress_bars(&models, prepared.layout.steps);
    let histories = prepared.simulate(&models, &|model, n| {
        if n % 256 == 0
            && let Some(i) = models.iter().position(|m| *m == model)
        {
            bars[i].set_position(n as u64);
        }
    })?;
    bars.iter().for_each(ProgressBar::finish_and_clear);

    let t_out = Instant::now();
    let dir = &opts.out_dir;
    let s = &prepared.scenario;
    let wheel = Wheel {
        mass_kg: s.vehicle.wheel_mass_kg,
        static_load_n: s.vehicle.static_load_n,
    };
    let h = prepared.layout.time_step_s;
    let eq14: Vec<Vec<f64>> = histories
        .iter()
        .map(|hist| eq14_force_n(&wheel, hist, h))
        .collect();
    write_contact_force(&dir.join("contact_force.csv"), &histories, &eq14)?;
    write_acceleration(&dir.join("rail_acceleration.csv"), &histories)?;
    write_string_atomic(&dir.join("scenario.toml"), &s.to_toml_string())?;

    let mut summaries = BTreeMap::new();
    for (hist, e) in histories.iter().zip(&eq14) {
        let model = if hist.model == "hertz" {
            "hertz"
        } else {
            "nonhertz"
        };
        summaries.insert(
            model,
            ModelSummary {
                metrics: RunMetrics::new(hist, &prepared.layout, s.support.sleeper_spacing_m),
                eq14_max_difference_n: eq14_difference(e, hist),
                law_evaluations_per_step: hist.law_evaluations as f64 / hist.steps.max(1) as f64,
            },
        );
    }
    let layout = &prepared.layout;
    let summary = Summary {
        scenario: origin,
        models: summaries,
        timing: Timing {
            stages: prepared.timings.clone(),
            output_s: t_out.elapsed().as_secs_f64(),
            total_s: start.elapsed().as_secs_f64(),
        },
        run: RunInfo {
            time_step_s: h,
            steps: layout.steps,
            window_start_position_m: layout.window_start_x_m,
            window_end_position_m: layout.window_end_x_m,
            impact_position_m: layout.impact_x_m,
            flat_centre_arc_m: layout.flat_centre_arc_m,
            accelerometer_position_m: s.simulation.accelerometer_position_m,
            track_dofs: prepared.track.n_dof(),
            modes: prepared.basis.n_modes(),
            modal_cache: cache_text(&prepared.cache),
        },
    };
    write_string_atomic(
        &dir.join("summary.json"),
        &serde_json::to_string_pretty(&summary)?,
    )?;
    Ok(report(&summary, dir))
}

fn report(summary: &Summary, dir: &Path) -> String {
    let mut out = String::new();
    out.push_str(&format!("railimpact run: {}\n", summary.scenario));
    out.push_str(&format!(
        "{:<10} {:>12} {:>12} {:>14} {:>16}\n",
        "model", "peak F (kN)", "min F (kN)", "no contact (ms)", "peak accel (m/s2)"
    ));
    for (name, m) in &summary.models {
        let m = &m.metrics;
        out.push_str(&format!(
            "{:<10} {:>12.1} {:>12.1} {:>14.2} {:>16.0}\n",
            name,
            m.peak_contact_force_n / 1e3,
            m.min_contact_force_n / 1e3,
            m.contact_loss_duration_s * 1e3,
            m.peak_rail_acceleration_m_s2
        ));
    }
    let t = &summary.timing;
    out.push_str(&format!(
        "time: total {:.2} s (modes {:.2} s, {}; hertz {:.2} s, nonhertz {:.2} s)\n",
        t.total_s,
        t.stages.modal_basis_s,
        summary.run.modal_cache,
        t.stages.hertz_s,
        t.stages.nonhertz_s
    ));
    out.push_str(&format!("results in {}\n", dir.display()));
    out
}

fn write_contact_force(path: &Path, hs: &[History], eq14: &[Vec<f64>]) -> Result<()> {
    write_atomic(path, |out: &mut dyn Write| {
        let mut w = csv::Writer::from_writer(out);
        let mut header = vec!["time_s".to_string(), "wheel_position_m".to_string()];
        header.extend(hs.iter().map(|h| format!("{}_force_n", h.model)));
        for h in hs {
            header.push(format!("{}_eq14_force_n", h.model));
            header.push(format!("{}_wheel_displacement_m", h.model));
            header.push(format!("{}_rail_displacement_m", h.model));
            if !h.patch.is_empty() {
                header.push(format!("{}_contact_area_m2", h.model));
                header.push(format!("{}_patch_length_m", h.model));
                header.push(format!("{}_patch_width_m", h.model));
            }
        }
        w.write_record(&header)?;
        let n = hs.first().map_or(0, |h| h.time_s.len());
        let mut row: Vec<String> = Vec::with_capacity(header.len());
        for i in 0..n {
            row.clear();
            row.push(format!("{:.7}", hs[0].time_s[i]));
            row.push(format!("{:.6}", hs[0].wheel_position_m[i]));
            row.extend(hs.iter().map(|h| format!("{:.3}", h.contact_force_n[i])));
            for (h, e) in hs.iter().zip(eq14) {
                row.push(format!("{:.3}", e[i]));
                row.push(format!("{:.6e}", h.wheel_displacement_m[i]));
                row.push(format!("{:.6e}", h.rail_displacement_m[i]));
                if let Some(p) = h.patch.get(i) {
                    row.push(format!("{:.6e}", p.area_m2));
                    row.push(format!("{:.6e}", p.length_m));
                    row.push(format!("{:.6e}", p.width_m));
                }
            }
            w.write_record(&row)?;
        }
        w.flush()?;
        Ok(())
    })
}

fn write_acceleration(path: &Path, hs: &[History]) -> Result<()> {
    write_atomic(path, |out: &mut dyn Write| {
        let mut w = csv::Writer::from_writer(out);
        let mut header = vec!["time_s".to_string()];
        header.extend(hs.iter().map(|h| format!("{}_m_s2", h.model)));
        w.write_record(&header)?;
        let n = hs.first().map_or(0, |h| h.time_s.len());
        for i in 0..n {
            let mut row = vec![format!("{:.7}", hs[0].time_s[i])];
            row.extend(
                hs.iter()
                    .map(|h| format!("{:.6e}", h.rail_acceleration_m_s2[i])),
            );
            w.write_record(&row)?;
        }
        w.flush()?;
        Ok(())
    })
}
