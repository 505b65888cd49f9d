//! The `mauv` command line (DESIGN.md §12). Thin: parse, call the library,
//! print, map errors to exit codes (0 success, 2 bad input, 1 failure).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "mauv",
    version,
    about = "Deterministic co-simulator for AUV teams on an acoustic network"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scenario file without running it.
    Check {
        /// Scenario file (.ron).
        scenario: std::path::PathBuf,
        /// Override a field: path.to.field=value (RON syntax); repeatable.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result: Result<(), mauv::Error> = match cli.command {
        Command::Check { scenario, set } => {
            let _ = (scenario, set);
            Err(mauv::Error::Run("check is not wired yet".into()))
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
