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
    /// Static wheel/rail contact for a list of approaches: contact_curve.csv, pressure.csv/png.
    Contact {
        /// Scenario file; the built-in default (the paper's case) when omitted.
        scenario: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "out/contact")]
        out: PathBuf,
        /// Contact model(s).
        #[arg(long, value_enum, default_value = "both")]
        model: railimpact::app::contact_cmd::ContactModel,
        /// Approaches from first touch in um: comma-separated, or start:stop:step.
        #[arg(long, default_value = railimpact::app::contact_cmd::DEFAULT_APPROACH_UM)]
        approach_um: String,
        /// Wheel rotation in rad from "flat centre at the bottom".
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        wheel_angle_rad: f64,
        /// Element size (length and width) in mm, overriding [contact.nonhertz].
        #[arg(long)]
        element_mm: Option<f64>,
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
