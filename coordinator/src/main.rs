//! `coordinator`: run an agritrain scenario.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "coordinator",
    version,
    about = "Run an agritrain scenario and write its outputs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario file (TOML).
    Run {
        /// The scenario file, e.g. scenarios/harmonic-steer.toml.
        scenario: PathBuf,
        /// Output folder (default: a new folder under runs/ named after the scenario and time).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Run the whole train in this process (the single-process reference).
        #[arg(long)]
        in_process: bool,
        /// Print nothing but errors.
        #[arg(long)]
        quiet: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            scenario,
            out,
            in_process,
            quiet,
        } => {
            let opts = coordinator::RunOptions {
                scenario,
                out,
                in_process,
                quiet,
            };
            match coordinator::run(&opts) {
                Ok(_) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::FAILURE
                }
            }
        }
    }
}
