//! `railimpact run`: the paper's simulation through the library's [`crate::run()`] entry, then
//! every result file written from its [`Results`].

use crate::Scenario;
use crate::app::run_signal::{PlotCase, load_measured, write_signal_files};
use crate::atomic::{OutputSet, write_string_atomic};
use crate::interaction::RunMetrics;
use crate::noise::NoiseResults;
use crate::output::noise_plots::{NOISE_FILES, write_noise_files};
use crate::output::passby_plots::{PASSBY_FILES, write_passby_files};
use crate::output::report::{ModelRow, RunReport, render_run_report};
use crate::output::roughness_plots::write_roughness_files;
pub use crate::output::summary::SUMMARY_FILE;
use crate::output::summary::{OutputTimes, Summary};
use crate::output::tables::{write_acceleration, write_contact_force};
use crate::run::{PreparedRun, Results, RunOptions};
use crate::signal::{MeasuredSpectrum, ModelHistory, ModelSpectra};
use crate::simulation::ContactModel;
use crate::track::ModalCache;
use anyhow::{Context, Result};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which contact models to run (the CLI's one model choice).
pub use crate::app::ModelChoice as ContactChoice;

/// Arguments of `railimpact run`.
#[derive(Debug, Clone)]
pub struct RunCommand {
    /// Scenario file; the built-in default when `None`.
    pub scenario: Option<PathBuf>,
    /// Output directory.
    pub out_dir: PathBuf,
    /// Models to run.
    pub contact: ContactChoice,
    /// Ignore the modal cache (compute, do not store).
    pub no_cache: bool,
    /// Measured rail-acceleration spectrum to compare with (`--measured FILE`).
    pub measured: Option<PathBuf>,
    /// Force reference in N for levels (`--force-ref`), overriding `signal.force_reference_n`.
    pub force_ref_n: Option<f64>,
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
pub fn run(cmd: &RunCommand) -> Result<String> {
    let start = Instant::now();
    let mut scenario = Scenario::load_or_default(cmd.scenario.as_deref())?;
    if cmd.no_cache {
        scenario.modes.cache = false;
    }
    let origin = cmd
        .scenario
        .as_ref()
        .map_or("built-in default".to_string(), |p| p.display().to_string());
    // Options that can be refused are checked before any work or output.
    let mut options = RunOptions::new()
        .with_models(cmd.contact.models())
        .with_modal_cache(ModalCache::FromScenario);
    options.measured = cmd.measured.as_deref().map(load_measured).transpose()?;
    options.force_reference_n = cmd.force_ref_n;
    options
        .signal_config(&scenario)
        .map_err(|e| anyhow::anyhow!("--force-ref: {e}"))?;
    // The output directory is checked, and the set staged, before any work: the files appear
    // together at the end, summary.json last (crate::atomic).
    let set = OutputSet::begin(&cmd.out_dir)?;
    for note in scenario.slow_stage_notes() {
        eprintln!("note: {note}");
    }
    // The noise stage and the wheel's radiation are computed with the modal bases.
    let prepared = PreparedRun::new(scenario, &options).context("preparing the simulation")?;
    for w in prepared.prepared().warnings() {
        eprintln!("warning: {w}");
    }
    let steps = prepared.prepared().layout().steps;
    let (_multi, bars) = progress_bars(&options.models, steps);
    let results = prepared.run(&|model, n| {
        // Every 256 steps, and the last one, so that a finished model's bar shows 100 %
        // while the other model still runs.
        if (n % 256 == 0 || n >= steps)
            && let Some(i) = options.models.iter().position(|m| *m == model)
        {
            bars[i].set_position(n as u64);
            if n >= steps {
                bars[i].finish();
            }
        }
    })?;
    bars.iter().for_each(ProgressBar::finish_and_clear);

    let (files, summary) =
        write_output_set(set, &results, options.measured.as_ref(), origin, start)?;
    Ok(report(&results, &summary, &cmd.out_dir, files))
}

/// Write the whole output set of `results` into `set` and commit it, `summary.json` last
/// (`origin` names the scenario's source, `start` is when the run began); returns the file
/// names and the summary. Used by `run` and by the sweep's `--keep-cases`.
pub fn write_output_set(
    set: OutputSet,
    results: &Results,
    measured: Option<&MeasuredSpectrum>,
    origin: String,
    start: Instant,
) -> Result<(Vec<String>, Summary)> {
    let t_out = Instant::now();
    let files = write_run_files(set.dir(), results, measured)?;
    let times = OutputTimes {
        output_s: t_out.elapsed().as_secs_f64(),
        total_s: start.elapsed().as_secs_f64(),
    };
    let summary = Summary::new(results, &origin, times);
    for w in results.field_warnings() {
        eprintln!("warning: {w}");
    }
    write_string_atomic(&set.dir().join(SUMMARY_FILE), &summary.to_json()?)?;
    set.commit(SUMMARY_FILE)?;
    Ok((files, summary))
}

/// Every file of the run but `summary.json`: the histories, the scenario, the signal files.
/// Returns their names. The groups of files (histories, signal files, noise, roughness,
/// pass-by) are written in parallel; each file is the same as written alone, and the names
/// come in the same order.
fn write_run_files(
    dir: &Path,
    results: &Results,
    measured: Option<&MeasuredSpectrum>,
) -> Result<Vec<String>> {
    let case = crate::output::run_plots::case_label(&results.scenario);
    let ((histories, signal), ((noise, roughness), passby)) = rayon::join(
        || {
            rayon::join(
                || write_history_files(dir, results),
                || write_signal_group(dir, results, measured, &case),
            )
        },
        || {
            rayon::join(
                || {
                    rayon::join(
                        || write_noise_group(dir, results, &case),
                        || write_roughness_group(dir, results, &case),
                    )
                },
                || write_passby_group(dir, results, &case),
            )
        },
    );
    let mut files = histories?;
    for group in [signal, noise, roughness, passby] {
        files.extend(group?);
    }
    Ok(files)
}

/// The histories and the scenario; their names, with `summary.json` (written last).
fn write_history_files(dir: &Path, results: &Results) -> Result<Vec<String>> {
    write_contact_force(&dir.join("contact_force.csv"), &results.models)?;
    write_acceleration(&dir.join("rail_acceleration.csv"), &results.models)?;
    write_string_atomic(
        &dir.join("scenario.toml"),
        &results.scenario.to_toml_string(),
    )?;
    Ok([
        "contact_force.csv",
        "rail_acceleration.csv",
        "scenario.toml",
        "summary.json",
    ]
    .iter()
    .map(|f| f.to_string())
    .collect())
}

/// spectra.csv and the plots of the histories and spectra.
fn write_signal_group(
    dir: &Path,
    results: &Results,
    measured: Option<&MeasuredSpectrum>,
    case: &str,
) -> Result<Vec<String>> {
    let model_histories: Vec<ModelHistory> = results
        .models
        .iter()
        .map(|m| ModelHistory::from(&m.history))
        .collect();
    let spectra: Vec<ModelSpectra> = results.models.iter().map(|m| m.spectra.clone()).collect();
    Ok(write_signal_files(
        dir,
        &model_histories,
        &spectra,
        results.window,
        measured,
        PlotCase {
            static_load_n: results.scenario.vehicle.static_load_n,
            impact_position_m: results.layout.impact_x_m,
            case,
        },
    )?
    .iter()
    .filter_map(|p| p.file_name())
    .map(|n| n.to_string_lossy().into_owned())
    .collect())
}

/// The names of the baselines' cases: `baseline_MODEL`.
fn baseline_names(results: &Results) -> Vec<String> {
    results
        .baseline
        .iter()
        .map(|m| format!("baseline_{}", m.model.name()))
        .collect()
}

/// The noise files (sound power, vibration field), when a model has a noise field.
fn write_noise_group(dir: &Path, results: &Results, case: &str) -> Result<Vec<String>> {
    let noise: Vec<(&str, &NoiseResults)> = results
        .models
        .iter()
        .filter_map(|m| m.noise.as_ref().map(|r| (m.model.name(), r)))
        .collect();
    if noise.is_empty() {
        return Ok(Vec::new());
    }
    let names = baseline_names(results);
    let baseline_noise: Vec<(&str, &NoiseResults)> = results
        .baseline
        .iter()
        .zip(&names)
        .filter_map(|(m, name)| m.noise.as_ref().map(|r| (name.as_str(), r)))
        .collect();
    write_noise_files(dir, &noise, &baseline_noise, case)?;
    Ok(NOISE_FILES.iter().map(|f| f.to_string()).collect())
}

/// The roughness files, when a model has an equivalent roughness.
fn write_roughness_group(dir: &Path, results: &Results, case: &str) -> Result<Vec<String>> {
    let equivalent: Vec<(String, &crate::noise::equivalent_roughness::RoughnessBands)> = results
        .models
        .iter()
        .map(|m| (m.model.name().to_string(), m))
        .chain(baseline_names(results).into_iter().zip(&results.baseline))
        .filter_map(|(name, m)| m.equivalent_roughness.as_ref().map(|r| (name, r)))
        .collect();
    if equivalent.is_empty() {
        return Ok(Vec::new());
    }
    write_roughness_files(
        dir,
        &equivalent,
        results.roughness.as_ref().and_then(|r| r.realised.as_ref()),
        results.layout.speed_m_s,
        case,
    )
}

/// The pass-by files, when the run has a pass-by.
fn write_passby_group(dir: &Path, results: &Results, case: &str) -> Result<Vec<String>> {
    let Some(p) = &results.passby else {
        return Ok(Vec::new());
    };
    let names: Vec<&str> = results.models.iter().map(|m| m.model.name()).collect();
    write_passby_files(dir, &names, p, case)?;
    Ok(PASSBY_FILES.iter().map(|f| f.to_string()).collect())
}

/// The end-of-run table.
fn report(results: &Results, summary: &Summary, dir: &Path, files: Vec<String>) -> String {
    let t = &summary.timing.stages;
    let mut timings = vec![
        ("track", t.track_assembly_s),
        ("modes", t.modal_basis_s),
        ("geometry", t.geometry_s),
    ];
    for m in &results.models {
        timings.push(match m.model {
            ContactModel::Hertz => ("hertz", t.hertz_s),
            ContactModel::NonHertz => ("nonhertz", t.nonhertz_s),
        });
    }
    if !results.baseline.is_empty() {
        timings.push(("baseline", t.baseline_s));
    }
    if results.noise.is_some() {
        timings.push(("noise", t.noise_s));
    }
    if results.passby.is_some() {
        timings.push(("passby", t.passby_s));
    }
    timings.push(("output", summary.timing.output_s));
    let metrics: Vec<RunMetrics> = results.models.iter().map(|m| m.metrics.clone()).collect();
    let spectra: Vec<ModelSpectra> = results.models.iter().map(|m| m.spectra.clone()).collect();
    let table = render_run_report(&RunReport {
        figures: &metrics,
        spectra: &spectra,
        comparison: results.comparison.as_ref(),
        model_rows: &[noise_rows(results), passby_rows(results)].concat(),
        timings_s: &timings,
        wall_s: Some(summary.timing.total_s),
        output_dir: dir,
        files: &files,
    });
    let noise_stage = match &summary.run.noise_stage_cache {
        Some(c) => format!("; noise stage: {c}"),
        None => String::new(),
    };
    format!(
        "railimpact run: {} ({} modes: {}{noise_stage})\n{table}",
        summary.scenario, summary.run.modes, summary.run.modal_cache
    )
}

/// The sound-power rows of the end-of-run table: A-weighted sound power of one rail and its
/// half sleepers (dB(A) re 1e-12 W), the baseline's and the flat's increase over it.
fn noise_rows(results: &Results) -> Vec<ModelRow> {
    let row = |label: &str, cell: &dyn Fn(usize) -> Option<String>| -> ModelRow {
        let cells = results
            .models
            .iter()
            .enumerate()
            .filter_map(|(i, m)| Some((m.model.name().to_string(), cell(i)?)))
            .collect();
        (label.to_string(), cells)
    };
    let flat = |i: usize| results.models.get(i)?.noise.as_ref();
    let base = |i: usize| results.baseline.get(i)?.noise.as_ref();
    if !(0..results.models.len()).any(|i| flat(i).is_some()) {
        return Vec::new();
    }
    let mut rows = vec![
        row("sound power L_WA, track (dB(A) re 1e-12 W)", &|i| {
            flat(i).map(|n| format!("{:.1}", n.track_lwa_db()))
        }),
        row("  rail / sleepers L_WA (dB(A))", &|i| {
            flat(i).map(|n| format!("{:.1} / {:.1}", n.rail_lwa_db(), n.sleeper_lwa_db()))
        }),
    ];
    if !results.baseline.is_empty() {
        rows.extend([
            row("baseline L_WA, track (dB(A) re 1e-12 W)", &|i| {
                base(i).map(|n| format!("{:.1}", n.track_lwa_db()))
            }),
            row("flat: delta L_WA (dB)", &|i| {
                Some(format!(
                    "{:+.1}",
                    flat(i)?.track_lwa_db() - base(i)?.track_lwa_db()
                ))
            }),
        ]);
    }
    rows
}

/// The pass-by rows of the end-of-run table (dB re 20 uPa, A-weighted; SEL dB re
/// (20 uPa)^2 s).
fn passby_rows(results: &Results) -> Vec<ModelRow> {
    let Some(p) = &results.passby else {
        return Vec::new();
    };
    let tp = p.params.pass_time_s();
    let names: Vec<String> = results
        .models
        .iter()
        .map(|m| m.model.name().to_string())
        .collect();
    let row = |label: String, cell: &dyn Fn(usize) -> Option<f64>, sign: bool| -> ModelRow {
        let cells = names
            .iter()
            .enumerate()
            .filter_map(|(i, n)| {
                let v = cell(i)?;
                Some((
                    n.clone(),
                    if sign {
                        format!("{v:+.1}")
                    } else {
                        format!("{v:.1}")
                    },
                ))
            })
            .collect();
        (label, cells)
    };
    let (m, b) = (p.model_levels(), p.baseline_levels());
    let mut rows = vec![
        row(
            "pass-by L_AFmax (dB re 20 uPa)".into(),
            &|i| m.get(i).map(|l| l.lafmax_db),
            false,
        ),
        row(
            "pass-by SEL (dB re (20 uPa)^2 s)".into(),
            &|i| m.get(i).map(|l| l.sel_db),
            false,
        ),
        row(
            format!("pass-by L_Aeq,{tp:.2}s (dB re 20 uPa)"),
            &|i| m.get(i).map(|l| l.laeq_db(tp)),
            false,
        ),
    ];
    if !b.is_empty() {
        rows.extend([
            row(
                "baseline L_AFmax (dB re 20 uPa)".into(),
                &|i| b.get(i).map(|l| l.lafmax_db),
                false,
            ),
            row(
                "baseline SEL (dB re (20 uPa)^2 s)".into(),
                &|i| b.get(i).map(|l| l.sel_db),
                false,
            ),
            row(
                "flat: delta L_AFmax (dB)".into(),
                &|i| Some(m.get(i)?.lafmax_db - b.get(i)?.lafmax_db),
                true,
            ),
            row(
                "flat: delta SEL (dB)".into(),
                &|i| Some(m.get(i)?.sel_db - b.get(i)?.sel_db),
                true,
            ),
        ]);
    }
    // The flexible wheel: the wheel alone and wheel + track (the sound power rows above are
    // per wheel and per rail; the pass-by counts the far side as noise.far_side says).
    let (mw, mt, bt) = (
        p.model_wheel_levels(),
        p.model_total_levels(),
        p.baseline_total_levels(),
    );
    if !mt.is_empty() {
        let far = results.scenario.noise.far_side.name();
        rows.extend([
            row(
                "pass-by L_AFmax, wheel (dB re 20 uPa)".into(),
                &|i| mw.get(i).map(|l| l.lafmax_db),
                false,
            ),
            row(
                format!("pass-by L_AFmax, wheel + track, far side {far} (dB re 20 uPa)"),
                &|i| mt.get(i).map(|l| l.lafmax_db),
                false,
            ),
            row(
                "pass-by SEL, wheel + track (dB re (20 uPa)^2 s)".into(),
                &|i| mt.get(i).map(|l| l.sel_db),
                false,
            ),
        ]);
        if !bt.is_empty() {
            rows.push(row(
                "flat: delta L_AFmax, wheel + track (dB)".into(),
                &|i| Some(mt.get(i)?.lafmax_db - bt.get(i)?.lafmax_db),
                true,
            ));
        }
    }
    rows
}
