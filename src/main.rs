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
}

#[derive(Subcommand)]
enum Command {
    /// Print the complete scenario (the built-in default, or SCENARIO resolved) as TOML.
    Scenario {
        /// Scenario file; the built-in default (the paper's case) when omitted.
        scenario: Option<PathBuf>,
    },
    /// Wheel surface and Hertz input: writes DIR/geometry.csv, surface.png, trajectory.png.
    Geometry {
        /// Scenario file; the built-in default when omitted.
        scenario: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "railimpact-out")]
        out: PathBuf,
    },
    /// Simulate the wheel rolling over the track (the paper's case without SCENARIO): writes
    /// DIR/contact_force.csv, rail_acceleration.csv, scenario.toml, summary.json.
    Run {
        /// Scenario file; the built-in default when omitted.
        scenario: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "railimpact-out")]
        out: PathBuf,
        /// Contact model(s) to run.
        #[arg(long, value_enum, default_value = "both")]
        contact: railimpact::app::run_cmd::ContactChoice,
        /// Compute the modal basis even if cached, and do not store it.
        #[arg(long)]
        no_cache: bool,
    },
    /// Wheel-flat maps.
    Flat {
        #[command(subcommand)]
        command: FlatCommand,
    },
}

/// `railimpact flat ...` subcommands.
#[derive(Subcommand)]
enum FlatCommand {
    /// Write a synthetic measured-like worn flat map (CSV, the measured-map format). The
    /// defaults reproduce data/synthetic-worn-flat.csv.
    Generate {
        /// Output CSV file.
        #[arg(long, default_value = "synthetic-worn-flat.csv")]
        out: PathBuf,
        /// Wheel radius R in m.
        #[arg(long, default_value_t = 0.46)]
        radius_m: f64,
        /// Chord length in m of the flat on the running line.
        #[arg(long, default_value_t = 0.052)]
        length_m: f64,
        /// Chord length at the outermost line divided by that on the running line.
        #[arg(long, default_value_t = 0.85)]
        edge_length_ratio: f64,
        /// Width in m of the Hann window that rounds the flat's edges (0 = fresh flat).
        #[arg(long, default_value_t = 0.012)]
        rounding_m: f64,
        /// Number of measured lines.
        #[arg(long, default_value_t = 12)]
        lines: usize,
        /// Transverse spacing of the lines in m.
        #[arg(long, default_value_t = 0.001)]
        line_spacing_m: f64,
        /// Transverse position in m of the first line (the running line is y = 0).
        #[arg(long, default_value_t = -0.006, allow_negative_numbers = true)]
        first_line_y_m: f64,
        /// Circumferential sampling step in m.
        #[arg(long, default_value_t = 0.001)]
        sample_spacing_m: f64,
        /// Arc length in m of the flat centre.
        #[arg(long, default_value_t = 1.445)]
        centre_arc_m: f64,
        /// Roughness rms in m (0 = none).
        #[arg(long, default_value_t = 3e-6)]
        roughness_rms_m: f64,
        /// Shortest roughness wavelength in m.
        #[arg(long, default_value_t = 0.005)]
        roughness_min_wavelength_m: f64,
        /// Longest roughness wavelength in m.
        #[arg(long, default_value_t = 0.2)]
        roughness_max_wavelength_m: f64,
        /// Share of the roughness variance common to all lines, in [0, 1].
        #[arg(long, default_value_t = 0.8)]
        roughness_correlation: f64,
        /// Random seed.
        #[arg(long, default_value_t = 2006)]
        seed: u64,
    },
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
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
            no_cache,
        } => {
            let opts = railimpact::app::run_cmd::RunOptions {
                scenario,
                out_dir: out,
                contact,
                no_cache,
            };
            print!("{}", railimpact::app::run_cmd::run(&opts)?);
        }
        Command::Flat {
            command:
                FlatCommand::Generate {
                    out,
                    radius_m,
                    length_m,
                    edge_length_ratio,
                    rounding_m,
                    lines,
                    line_spacing_m,
                    first_line_y_m,
                    sample_spacing_m,
                    centre_arc_m,
                    roughness_rms_m,
                    roughness_min_wavelength_m,
                    roughness_max_wavelength_m,
                    roughness_correlation,
                    seed,
                },
        } => {
            let spec = railimpact::geometry::synthetic::WornFlatSpec {
                radius_m,
                length_m,
                edge_length_ratio,
                rounding_m,
                lines,
                line_spacing_m,
                first_line_y_m,
                sample_spacing_m,
                centre_arc_m,
                roughness_rms_m,
                roughness_min_wavelength_m,
                roughness_max_wavelength_m,
                roughness_correlation,
                seed,
            };
            println!("{}", railimpact::app::flat_cmd::generate(&spec, &out)?);
        }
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
