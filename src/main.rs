//! The `mauv` command line (DESIGN.md §12). Thin: parse, call the library,
//! print, map errors to exit codes (0 success, 2 bad input, 1 failure).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "mauv", version, about = "Deterministic co-simulator for AUV teams on an acoustic network")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario and write summary.json, trace.tr, time series and plots
    /// (a sweep file runs as `mauv sweep` would).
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
    /// Run a sweep (parameters × seeds) on all cores; resumable.
    Sweep {
        /// Sweep file (.ron).
        sweep: PathBuf,
        /// Output directory (default out/<sweep name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Run only the ids with id % N == I.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// No progress bars.
        #[arg(long)]
        quiet: bool,
    },
    /// Merge shard directories of one sweep into DIR/results.csv.
    Merge {
        /// Shard directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Validate a scenario file, or a sweep file (its base and every grid
    /// point), without running it.
    Check {
        /// Scenario file (.ron).
        scenario: PathBuf,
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
        /// Override a model field: path.to.field=value (RON syntax), e.g.
        /// hull.crossflow_integration=exact; repeatable.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Commanded propeller speed [rpm].
        #[arg(long, allow_negative_numbers = true)]
        rpm: f64,
        /// Constant rudder angle [deg]; positive turns to starboard.
        #[arg(long = "rudder-deg", default_value_t = 0.0, allow_negative_numbers = true)]
        rudder_deg: f64,
        /// Constant stern-plane angle [deg]; positive pitches the nose down.
        #[arg(long = "stern-deg", default_value_t = 0.0, allow_negative_numbers = true)]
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

fn run(cmd: Command) -> Result<(), mauv::Error> {
    match cmd {
        Command::Run { scenario, out, seed, set, quiet } if mauv::scenario::is_sweep_file(&scenario)? => {
            if seed.is_some() {
                return Err(mauv::Error::Input(format!(
                    "{}: a sweep has its own seeds; --seed does not apply",
                    scenario.display()
                )));
            }
            let opts = mauv::sweep::SweepOptions { out, jobs: None, shard: None, quiet, sets: set };
            let (dir, present, failed) = mauv::sweep::run_sweep(&scenario, &opts)?;
            if !quiet {
                println!(
                    "{}: {present} runs ({failed} failed); results, summary and plots in {}",
                    scenario.display(),
                    dir.display()
                );
            }
            Ok(())
        }
        Command::Run { scenario, out, seed, set, quiet } => {
            let opts = mauv::sim::RunOptions { out: out.clone(), seed, sets: set, quiet };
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
                let (f, l) = (&s.formation, &s.localization);
                if let (Some(e), Some(r)) = (l.mean_error_m, f.mean_region_error_m) {
                    let cmp = s.comparison.as_ref().map_or(String::new(), |c| {
                        format!(
                            " ({} m {}, {:+.1} %)",
                            c.localization_mean_error_m.map_or("-".into(), |x| format!("{x:.3}")),
                            c.label,
                            -c.localization_reduction_pct.unwrap_or(f64::NAN)
                        )
                    });
                    println!(
                        "  localization error {e:.3} m{cmp}; region error {r:.3} m, in region {:.1} %, shape error {:.3} m, min separation {:.2} m",
                        100.0 * f.time_in_region_fraction.unwrap_or(f64::NAN),
                        f.mean_shape_error_m.unwrap_or(f64::NAN),
                        f.min_separation_m.unwrap_or(f64::NAN)
                    );
                }
            }
            Ok(())
        }
        Command::Sweep { sweep, out, jobs, shard, quiet } => {
            let shard = match shard {
                None => None,
                Some(s) => Some(parse_shard(&s)?),
            };
            let opts = mauv::sweep::SweepOptions { out, jobs, shard, quiet, sets: Vec::new() };
            let (dir, present, failed) = mauv::sweep::run_sweep(&sweep, &opts)?;
            if !quiet {
                println!(
                    "{}: {present} runs in {} ({failed} failed); results in {}",
                    sweep.display(),
                    dir.display(),
                    dir.join("results.csv").display()
                );
            }
            Ok(())
        }
        Command::Merge { dirs, out } => {
            let n = mauv::sweep::merge(&dirs, &out)?;
            println!("merged {n} runs into {}", out.join("results.csv").display());
            Ok(())
        }
        Command::Check { scenario, set } if mauv::scenario::is_sweep_file(&scenario)? => {
            println!("{}", mauv::sweep::check_sweep(&scenario, &set)?);
            Ok(())
        }
        Command::Check { scenario, set } => {
            println!("{}", mauv::sim::check_file(&scenario, &set)?);
            Ok(())
        }
        Command::Maneuver {
            model,
            set,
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
                sets: set,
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
    }
}

fn parse_shard(s: &str) -> Result<(usize, usize), mauv::Error> {
    let bad = || mauv::Error::Input(format!("--shard {s}: expected I/N, e.g. 0/4"));
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let i: usize = i.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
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
