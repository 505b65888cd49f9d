//! The `mauv` command line (DESIGN.md §12). Thin: parse, call the library,
//! print, map errors to exit codes (0 success, 2 bad input, 1 failure).

use std::path::PathBuf;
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
    /// Run a scenario and write summary.json, trace.tr, time series and plots.
    Run {
        /// Scenario file (.ron).
        scenario: PathBuf,
        /// Output directory (default out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override the scenario's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Override a field: path.to.field=value (RON syntax); repeatable.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// No progress bar and no summary line.
        #[arg(long)]
        quiet: bool,
    },
    /// Validate a scenario file without running it.
    Check {
        /// Scenario file (.ron).
        scenario: PathBuf,
        /// Override a field: path.to.field=value (RON syntax); repeatable.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
}

fn run(cmd: Command) -> Result<(), mauv::Error> {
    match cmd {
        Command::Run {
            scenario,
            out,
            seed,
            set,
            quiet,
        } => {
            let opts = mauv::sim::RunOptions {
                out: out.clone(),
                seed,
                sets: set,
                quiet,
            };
            let s = mauv::sim::run_file(&scenario, &opts)?;
            if !quiet {
                let n = &s.network;
                println!(
                    "{}: {} s simulated in {:.3} s wall, {} events; delivered {}/{} packets ({:.1} %), {:.1} bit/s; digest {}",
                    s.scenario,
                    s.sim_time_s,
                    s.wall_time_s,
                    s.events,
                    n.data_delivered,
                    n.packets_generated,
                    100.0 * n.delivery_ratio,
                    n.throughput_bps,
                    s.digest
                );
            }
            Ok(())
        }
        Command::Check { scenario, set } => {
            println!("{}", mauv::sim::check_file(&scenario, &set)?);
            Ok(())
        }
    }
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
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
