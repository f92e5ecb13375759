//! Command-line interface of railimpact. Parsing only: the work is done in `railimpact::app`.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Wheel-flat impact forces, rail vibration and noise (Yang & Thompson's model).
#[derive(Parser)]
#[command(
    version,
    about,
    long_about = None,
    after_help = "Examples:\n  railimpact run                      the paper's case, both contact models\n  railimpact scenario > my.toml       an editable scenario to start from\n  railimpact run my.toml --out results"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the complete scenario (the built-in default, or SCENARIO resolved) as an
    /// editable TOML template with a comment per section and key.
    #[command(
        after_help = "Writes no file (prints to standard output).\n\nExample:\n  railimpact scenario > my.toml"
    )]
    Scenario {
        /// Scenario file; the built-in default (the paper's case) when omitted.
        scenario: Option<PathBuf>,
    },
    /// Direct FE driving-point receptance at mid-span and over a sleeper, and the vertical
    /// track decay rates (EN 15461 on the FE model, Floquet wave of one bay): CSV + plots.
    #[command(
        after_help = "Writes: DIR/receptance.csv, DIR/receptance.png, DIR/receptance.svg, DIR/decay_rate.csv, DIR/decay_rate.png, DIR/decay_rate.svg.\n\nExample:\n  railimpact receptance --fmin 20 --fmax 3000 --points 300 --out rec"
    )]
    Receptance {
        /// Scenario file; the built-in default when omitted.
        scenario: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "railimpact-out")]
        out: PathBuf,
        /// Lowest frequency in Hz.
        #[arg(long, default_value_t = 50.0)]
        fmin: f64,
        /// Highest frequency in Hz.
        #[arg(long, default_value_t = 5000.0)]
        fmax: f64,
        /// Number of log-spaced frequencies.
        #[arg(long, default_value_t = 400)]
        points: usize,
    },
    /// Compute (or load from the cache) the track's complex modes and write their eigenvalues.
    #[command(
        after_help = "Writes: DIR/modes.csv (and the modal cache file, unless --no-cache).\n\nExample:\n  railimpact modes --no-cache --out modes"
    )]
    Modes {
        /// Scenario file; the built-in default when omitted.
        scenario: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "railimpact-out")]
        out: PathBuf,
        /// Do not read or write the on-disk modal cache (recompute the track's modes).
        #[arg(long)]
        no_cache: bool,
    },
    /// The flexible wheel's axisymmetric FE modes, their receptance at the contact, plots
    /// of the mode shapes and the mesh (docs/wheel.md).
    #[command(
        after_help = "Writes: DIR/wheel_modes.csv, DIR/wheel_receptance.csv, DIR/wheel_receptance.png, DIR/wheel_receptance.svg, DIR/wheel_mode_shapes.png, DIR/wheel_mode_shapes.svg, DIR/wheel_mesh.png, DIR/wheel_mesh.svg (and the wheel's modal cache file, unless --no-cache).\n\nExample:\n  railimpact wheel --out wheel"
    )]
    Wheel {
        /// Scenario file; the built-in default when omitted.
        scenario: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "railimpact-out")]
        out: PathBuf,
        /// Do not read or write the on-disk modal cache (recompute the wheel's modes).
        #[arg(long)]
        no_cache: bool,
    },
    /// Wheel surface and the Hertz model's input (running line, trajectory, mattress filter).
    #[command(
        after_help = "Writes: DIR/geometry.csv, DIR/surface.png, DIR/surface.svg, DIR/trajectory.png, DIR/trajectory.svg.\n\nExample:\n  railimpact geometry my.toml --out geo"
    )]
    Geometry {
        /// Scenario file; the built-in default when omitted.
        scenario: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "railimpact-out")]
        out: PathBuf,
    },
    /// Simulate the wheel rolling over the track (the paper's case without SCENARIO):
    /// contact force, rail acceleration, spectra, plots, summary.
    #[command(
        after_help = "Writes: DIR/contact_force.csv, DIR/rail_acceleration.csv, DIR/scenario.toml, DIR/summary.json, DIR/spectra.csv, and DIR/force_time, force_spectrum, acceleration_spectrum, acceleration_time as .png and .svg; with [noise] enabled (default) DIR/sound_power.csv (with the rolling-noise baseline's columns), DIR/sound_power.png, DIR/sound_power.svg, DIR/vibration_field.png, DIR/equivalent_roughness.csv, DIR/equivalent_roughness.png, DIR/equivalent_roughness.svg and, with a roughness ([noise] roughness, default iso3095), DIR/roughness.csv, and the pass-by at the microphone DIR/passby.csv, DIR/passby.png, DIR/passby.svg (and the modal cache file, unless --no-cache).\n\nExamples:\n  railimpact run\n  railimpact run my.toml --contact nonhertz --out results\n  railimpact run --measured measured.csv --force-ref 1e-6"
    )]
    Run {
        /// Scenario file; the built-in default when omitted.
        scenario: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "railimpact-out")]
        out: PathBuf,
        /// Contact model(s) to run.
        #[arg(long, value_enum, default_value = "both")]
        contact: railimpact::app::ModelChoice,
        /// Measured rail-acceleration spectrum (CSV `band_centre_hz,level_db`) to compare with.
        #[arg(long)]
        measured: Option<PathBuf>,
        /// Reference force in N for force levels (default 1 N; ISO 1683 uses 1e-6 N).
        #[arg(long)]
        force_ref: Option<f64>,
        /// Do not read or write the on-disk modal cache (recompute the track's modes).
        #[arg(long)]
        no_cache: bool,
    },
    /// Static wheel/rail contact for a list of approaches: force, area, pressure map.
    #[command(
        after_help = "Writes: DIR/contact_curve.csv, DIR/contact_curve.png, DIR/contact_curve.svg, and for the largest approach DIR/pressure.csv and DIR/pressure.png.\n\nExample:\n  railimpact contact --approach-um 10:100:10 --wheel-angle-rad 0.02 --out contact"
    )]
    Contact {
        /// Scenario file; the built-in default (the paper's case) when omitted.
        scenario: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "railimpact-out")]
        out: PathBuf,
        /// Contact model(s).
        #[arg(long, value_enum, default_value = "both")]
        model: railimpact::app::ModelChoice,
        /// Approaches from first touch in um: comma-separated, or start:stop:step.
        #[arg(long, default_value = railimpact::app::contact_cmd::DEFAULT_APPROACH_UM)]
        approach_um: String,
        /// Wheel rotation in rad from "flat centre at the bottom", rolling sense (> 0: flat towards -x).
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        wheel_angle_rad: f64,
        /// Element size (length and width) in mm, overriding [contact.nonhertz].
        #[arg(long)]
        element_mm: Option<f64>,
    },
    /// Wheel-flat maps.
    Flat {
        #[command(subcommand)]
        command: FlatCommand,
    },
    /// Parameter study: run every case of a sweep file (in parallel, or one shard of it) and
    /// tabulate the results in DIR/sweep.csv; `sweep merge` combines shard directories.
    /// Exit status: the number of failed cases (at most 100).
    #[command(
        after_help = "Writes: DIR/sweep.csv, DIR/sweep.png, DIR/sweep.svg, DIR/sweep.json (the sweep's identity), DIR/results/case-NNNNNN.json (one per finished case), and with --keep-cases DIR/cases/case-NNNNNN/ (each case's run files).\n\nExamples:\n  railimpact sweep examples/speeds.toml --out speeds --jobs 2\n  railimpact sweep study.toml --shard 0/4 --out shard0\n  railimpact sweep merge shard0 shard1 shard2 shard3 --out study"
    )]
    Sweep(SweepArgs),
    /// The on-disk cache (modal bases, wheel radiation, noise stages).
    Cache {
        #[command(subcommand)]
        action: CacheAction,
    },
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    /// Sweep file (TOML: scenario, contact, mode, [[axis]] key + values or range).
    #[arg(required = true)]
    sweep: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "railimpact-sweep")]
    out: PathBuf,
    /// Worker threads (default: all cores; at most 4 per core).
    #[arg(long, allow_hyphen_values = true)]
    jobs: Option<usize>,
    /// Run only the cases with index mod N = I (e.g. $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT).
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Continue the sweep in DIR: finished cases are kept, the others run.
    #[arg(long)]
    resume: bool,
    /// Keep each case's run directory (scenario, spectra, plots) under DIR/cases/.
    #[arg(long)]
    keep_cases: bool,
    /// Do not read or write the on-disk modal cache (recompute each track's modes).
    #[arg(long)]
    no_cache: bool,
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Combine shard directories of one sweep into DIR/sweep.csv (refuses missing or
    /// duplicated cases and shards of different sweeps).
    #[command(
        after_help = "Writes: DIR/sweep.csv, DIR/sweep.png, DIR/sweep.svg.\n\nExample:\n  railimpact sweep merge shard0 shard1 shard2 shard3 --out study"
    )]
    Merge {
        /// Shard output directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory of the merged sweep.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum CacheAction {
    /// Print the cache directory and the scenario's cache files.
    #[command(after_help = "Writes no file.\n\nExample:\n  railimpact cache path my.toml")]
    Path {
        /// Scenario file; the built-in default when omitted.
        scenario: Option<PathBuf>,
    },
    /// Remove every cache file (modes-, wheel-modes-, wheel-radiation-, noise-stage-*.bin).
    #[command(
        after_help = "Writes no file (removes the cache files).\n\nExample:\n  railimpact cache clear"
    )]
    Clear {
        /// Scenario file (for its modes.cache_dir); the built-in default when omitted.
        scenario: Option<PathBuf>,
    },
}

/// `railimpact flat ...` subcommands.
#[derive(Subcommand)]
enum FlatCommand {
    /// Write a synthetic measured-like worn flat map (CSV, the measured-map format). The
    /// defaults reproduce data/synthetic-worn-flat.csv.
    #[command(
        after_help = "Writes: FILE (--out).\n\nExample:\n  railimpact flat generate --length-m 0.06 --seed 7 --out my-flat.csv"
    )]
    Generate {
        /// Output CSV file.
        #[arg(long, default_value = "synthetic-worn-flat.csv")]
        out: PathBuf,
        #[command(flatten)]
        spec: railimpact::geometry::synthetic::WornFlatSpec,
    },
}

/// Largest exit status reporting failed sweep cases.
const MAX_FAILED_STATUS: usize = 100;

fn sweep(args: SweepArgs) -> anyhow::Result<ExitCode> {
    use railimpact::app::sweep_cmd;
    let report = match (args.command, args.sweep) {
        (Some(SweepCommand::Merge { dirs, out }), _) => sweep_cmd::merge(&dirs, &out)?,
        (None, Some(sweep)) => sweep_cmd::run(&sweep_cmd::SweepOptions {
            sweep,
            out_dir: args.out,
            jobs: args.jobs,
            shard: args.shard,
            resume: args.resume,
            keep_cases: args.keep_cases,
            no_cache: args.no_cache,
        })?,
        (None, None) => anyhow::bail!("sweep: give a sweep file or `merge`"),
    };
    print!("{}", report.text);
    if report.failed > 0 {
        eprintln!(
            "{} case(s) failed (see status and message in sweep.csv)",
            report.failed
        );
    }
    Ok(ExitCode::from(report.failed.min(MAX_FAILED_STATUS) as u8))
}

/// `railimpact receptance`: the receptance sweep and decay rates, timings on stderr, the
/// files written on stdout.
fn receptance(
    scenario: Option<&std::path::Path>,
    out: PathBuf,
    fmin: f64,
    fmax: f64,
    points: usize,
) -> anyhow::Result<()> {
    let opts = railimpact::app::receptance_cmd::ReceptanceOptions {
        out_dir: out,
        fmin_hz: fmin,
        fmax_hz: fmax,
        points,
    };
    let rep = railimpact::app::receptance_cmd::run(scenario, &opts)?;
    eprintln!(
        "{} DOFs: assembly {:.1} ms, {} frequencies x 2 locations in {:.1} ms",
        rep.n_dof,
        rep.assembly.as_secs_f64() * 1e3,
        points,
        rep.sweep.as_secs_f64() * 1e3
    );
    eprintln!(
        "decay rates: {} bays ({:.1} m, {} DOFs), {} bands in {:.2} s",
        rep.decay.track_bays,
        rep.decay.track_length_m,
        rep.decay.n_dof,
        rep.decay.floquet_db_per_m.len(),
        rep.decay_time.as_secs_f64()
    );
    for f in rep.files {
        println!("{}", f.display());
    }
    Ok(())
}

/// `railimpact modes`: the track's complex modes (cached), a line on stderr, the file on
/// stdout.
fn modes(
    scenario: Option<&std::path::Path>,
    out: &std::path::Path,
    no_cache: bool,
) -> anyhow::Result<()> {
    let rep = railimpact::app::cache_cmd::modes(scenario, out, no_cache)?;
    eprintln!(
        "{} complex modes of {} DOFs in {:.2} s (cache: {})",
        rep.n_modes,
        rep.n_dof,
        rep.elapsed.as_secs_f64(),
        rep.cache
    );
    println!("{}", rep.file.display());
    Ok(())
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Sweep(args) => return sweep(args),
        Command::Scenario { scenario } => {
            print!(
                "{}",
                railimpact::app::scenario_cmd::render(scenario.as_deref())?
            );
        }
        Command::Geometry { scenario, out } => {
            println!(
                "{}",
                railimpact::app::geometry_cmd::run(scenario.as_deref(), &out)?
            );
        }
        Command::Run {
            scenario,
            out,
            contact,
            measured,
            force_ref,
            no_cache,
        } => {
            let opts = railimpact::app::run_cmd::RunCommand {
                scenario,
                out_dir: out,
                contact,
                no_cache,
                measured,
                force_ref_n: force_ref,
            };
            print!("{}", railimpact::app::run_cmd::run(&opts)?);
        }
        Command::Flat {
            command: FlatCommand::Generate { out, spec },
        } => {
            println!("{}", railimpact::app::flat_cmd::generate(&spec, &out)?);
        }
        Command::Receptance {
            scenario,
            out,
            fmin,
            fmax,
            points,
        } => receptance(scenario.as_deref(), out, fmin, fmax, points)?,
        Command::Wheel {
            scenario,
            out,
            no_cache,
        } => {
            let rep = railimpact::app::wheel_cmd::run(scenario.as_deref(), &out, no_cache)?;
            print!("{}", railimpact::app::wheel_cmd::summary(&rep));
        }
        Command::Modes {
            scenario,
            out,
            no_cache,
        } => modes(scenario.as_deref(), &out, no_cache)?,
        Command::Cache { action } => match action {
            CacheAction::Path { scenario } => {
                print!("{}", railimpact::app::cache_cmd::path(scenario.as_deref())?);
            }
            CacheAction::Clear { scenario } => {
                print!(
                    "{}",
                    railimpact::app::cache_cmd::clear_cache(scenario.as_deref())?
                );
            }
        },
        Command::Contact {
            scenario,
            out,
            model,
            approach_um,
            wheel_angle_rad,
            element_mm,
        } => {
            let written =
                railimpact::app::contact_cmd::run(&railimpact::app::contact_cmd::ContactOptions {
                    scenario,
                    out,
                    model,
                    approach_um,
                    wheel_angle_rad,
                    element_mm,
                })?;
            for path in written {
                println!("wrote {}", path.display());
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // SIGINT / SIGTERM remove the unfinished outputs and exit with 130 / 143.
    if let Err(e) = railimpact::atomic::install_interrupt_cleanup() {
        eprintln!("error: {e:#}");
        return ExitCode::FAILURE;
    }
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    /// clap's own consistency checks, and every leaf subcommand's help has an example and
    /// says what it writes.
    #[test]
    fn every_subcommand_documents_an_example_and_its_files() {
        Cli::command().debug_assert();
        fn leaves(c: &clap::Command, path: String, out: &mut Vec<(String, String)>) {
            if c.get_subcommands().next().is_none() {
                let help = c
                    .get_after_help()
                    .map(|h| h.to_string())
                    .unwrap_or_default();
                out.push((path.clone(), help));
            }
            for s in c.get_subcommands() {
                leaves(s, format!("{path} {}", s.get_name()), out);
            }
        }
        let mut all = Vec::new();
        leaves(&Cli::command(), "railimpact".into(), &mut all);
        assert!(all.len() >= 9, "{all:?}");
        for (path, help) in all {
            assert!(help.contains("Example"), "{path}: no example");
            assert!(help.contains("Writes"), "{path}: files not listed");
        }
    }

    /// `--no-cache` belongs to the commands that use the modal basis only.
    #[test]
    fn no_cache_only_where_it_matters() {
        for args in [["run", "--no-cache"], ["modes", "--no-cache"]] {
            assert!(Cli::try_parse_from(["railimpact", args[0], args[1]]).is_ok());
        }
        for cmd in ["geometry", "receptance", "contact", "scenario"] {
            assert!(
                Cli::try_parse_from(["railimpact", cmd, "--no-cache"]).is_err(),
                "{cmd}"
            );
        }
    }
}
