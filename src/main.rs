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
    /// Maneuvering test of one vehicle model from rest: straight run,
    /// turning circle (constant rudder) or Kempf zigzag; writes a CSV row
    /// every --every seconds and the track as an SVG next to it.
    ///
    /// If the state blows up (exit 1) the rows so far are written to
    /// FILE.csv.partial, ending in a `# INCOMPLETE: reason` line, and no
    /// FILE.csv or FILE.svg is left.
    Maneuver {
        /// Vehicle model file (.ron), e.g. models/remus100.ron.
        model: std::path::PathBuf,
        /// Commanded propeller speed [rpm].
        #[arg(long, allow_negative_numbers = true)]
        rpm: f64,
        /// Constant rudder angle [deg]; positive turns to starboard.
        #[arg(
            long = "rudder-deg",
            default_value_t = 0.0,
            allow_negative_numbers = true
        )]
        rudder_deg: f64,
        /// Constant stern-plane angle [deg]; positive pitches the nose down.
        #[arg(
            long = "stern-deg",
            default_value_t = 0.0,
            allow_negative_numbers = true
        )]
        stern_deg: f64,
        /// Kempf zigzag: rudder +-DEG, reversed when the heading passes +-DEG.
        #[arg(long, value_name = "DEG", conflicts_with = "rudder_deg")]
        zigzag: Option<f64>,
        /// Ocean current: speed [m/s] @ direction it flows toward [deg]; 0.1@270 is west-going.
        #[arg(
            long,
            value_name = "SPEED@DIR_DEG",
            allow_hyphen_values = true,
            value_parser = mauv::sim::maneuver::parse_current
        )]
        current: Option<mauv::vehicle::Current>,
        /// Simulated time [s].
        #[arg(long, default_value_t = 100.0)]
        duration: f64,
        /// Integration step [s].
        #[arg(long, default_value_t = 0.02)]
        dt: f64,
        /// Integrator: rk4 or euler (semi-implicit, as Fossen's simulator).
        #[arg(long, default_value = "rk4")]
        integrator: mauv::vehicle::Integrator,
        /// Output row interval [s], a multiple of --dt.
        #[arg(long, default_value_t = 1.0)]
        every: f64,
        /// Output CSV file; the track SVG goes next to it (same stem).
        #[arg(long)]
        out: std::path::PathBuf,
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
        Command::Maneuver {
            model,
            rpm,
            rudder_deg,
            stern_deg,
            zigzag,
            current,
            duration,
            dt,
            integrator,
            every,
            out,
        } => {
            let opts = mauv::sim::maneuver::ManeuverOptions {
                model,
                rpm,
                rudder_deg,
                stern_deg,
                zigzag_deg: zigzag,
                current: current.unwrap_or(mauv::vehicle::Current::NONE),
                duration_s: duration,
                dt_s: dt,
                integrator,
                every_s: every,
                out,
            };
            mauv::sim::maneuver::run(&opts).map(|report| println!("{report}"))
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
