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
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Scenario { scenario } => {
            print!(
                "{}",
                railimpact::app::scenario_cmd::render(scenario.as_deref())?
            );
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
