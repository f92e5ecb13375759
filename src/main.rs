//! Command-line interface of railimpact. Parsing only: the work is done in `railimpact::app`.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Wheel-flat impact forces, rail vibration and noise (Yang & Thompson's model).
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Do not read or write the on-disk modal cache (recompute the track's modes).
    #[arg(long, global = true)]
    no_cache: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Print the complete scenario (the built-in default, or SCENARIO resolved) as TOML.
    Scenario {
        /// Scenario file; the built-in default (the paper's case) when omitted.
        scenario: Option<PathBuf>,
    },
    /// Direct FE driving-point receptance at mid-span and over a sleeper (CSV + plot).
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
    /// Compute (or load from the cache) the track's complex modes; writes DIR/modes.csv.
    Modes {
        /// Scenario file; the built-in default when omitted.
        scenario: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "railimpact-out")]
        out: PathBuf,
    },
    /// The on-disk cache of modal bases.
    Cache {
        #[command(subcommand)]
        action: CacheAction,
    },
}

#[derive(Subcommand)]
enum CacheAction {
    /// Print the cache directory and the scenario's cache file.
    Path {
        /// Scenario file; the built-in default when omitted.
        scenario: Option<PathBuf>,
    },
    /// Remove every cached modal basis from the cache directory.
    Clear {
        /// Scenario file (for its modes.cache_dir); the built-in default when omitted.
        scenario: Option<PathBuf>,
    },
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let no_cache = cli.no_cache;
    match cli.command {
        Command::Scenario { scenario } => {
            print!(
                "{}",
                railimpact::app::scenario_cmd::render(scenario.as_deref())?
            );
        }
        Command::Receptance {
            scenario,
            out,
            fmin,
            fmax,
            points,
        } => {
            let opts = railimpact::app::receptance_cmd::ReceptanceOptions {
                out_dir: out,
                fmin_hz: fmin,
                fmax_hz: fmax,
                points,
            };
            let rep = railimpact::app::receptance_cmd::run(scenario.as_deref(), &opts)?;
            eprintln!(
                "{} DOFs: assembly {:.1} ms, {} frequencies x 2 locations in {:.1} ms",
                rep.n_dof,
                rep.assembly.as_secs_f64() * 1e3,
                points,
                rep.sweep.as_secs_f64() * 1e3
            );
            for f in rep.files {
                println!("{}", f.display());
            }
        }
        Command::Modes { scenario, out } => {
            let rep = railimpact::app::cache_cmd::modes(scenario.as_deref(), &out, no_cache)?;
            eprintln!(
                "{} complex modes of {} DOFs in {:.2} s (cache: {:?})",
                rep.n_modes,
                rep.n_dof,
                rep.elapsed.as_secs_f64(),
                rep.cache
            );
            println!("{}", rep.file.display());
        }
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
    }
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
