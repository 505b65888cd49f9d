//! Running a scenario: simulate, then write the outputs of DESIGN.md §12.

use std::fs;
use std::io::{BufWriter, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

use super::build::{network_setup, node_positions};
use super::fleet::Fleet;
use super::network::Network;
use super::record::Recorder;
use crate::kernel::SimTime;
use crate::output::formation::{self as team_out, TeamResults};
use crate::output::netseries::{self, NetBin};
use crate::output::summary::{ComparisonSummary, Summary};
use crate::output::vehicles::{self, SampleRow};
use crate::output::{atomic_write, temp_path};
use crate::scenario::{self, Scenario};
use crate::Error;

/// The result of a simulation, before anything is written.
pub struct RunOutput {
    /// The summary (with `wall_time_s`).
    pub summary: Summary,
    /// Network time series.
    pub bins: Vec<NetBin>,
    /// Bin width, s.
    pub bin_s: f64,
    /// Vehicle samples (empty without vehicles).
    pub samples: Vec<SampleRow>,
    /// Vehicle names, by index.
    pub vehicle_names: Vec<String>,
    /// Formation and localization results of a team run.
    pub team: Option<TeamResults>,
}

/// Simulate `scn`; the text trace goes to `trace` if given. A failure
/// during the run is returned as `Err` together with what was computed.
pub fn simulate(
    scn: &Scenario,
    trace: Option<Box<dyn Write>>,
    progress: Option<&ProgressBar>,
) -> Result<RunOutput, (Error, Box<RunOutput>)> {
    simulate_with(scn, trace, progress, false)
}

/// [`simulate`], optionally forcing the spatial grid on for any population.
fn simulate_with(
    scn: &Scenario,
    trace: Option<Box<dyn Write>>,
    progress: Option<&ProgressBar>,
    force_grid: bool,
) -> Result<RunOutput, (Error, Box<RunOutput>)> {
    let started = Instant::now();
    let positions = node_positions(scn);
    let mut setup = network_setup(scn, &positions);
    setup.force_grid = force_grid;
    let bin_s = setup.bin.as_secs_f64();
    let end = setup.end;
    let mut net = Network::new(setup, Recorder::new(trace));
    let mut fleet = match Fleet::new(scn, &mut net) {
        Ok(f) => f,
        Err(e) => {
            let out = RunOutput {
                summary: Summary::default(),
                bins: Vec::new(),
                bin_s,
                samples: Vec::new(),
                vehicle_names: Vec::new(),
                team: None,
            };
            return Err((e, Box::new(out)));
        }
    };
    let mut tick = |t: SimTime| {
        if let Some(p) = progress {
            p.set_position(t.as_nanos() / 1_000_000);
        }
    };
    let reached = net.run_until(end, |net, t, code| fleet.external(net, t, code), &mut tick);
    let fleet_error = fleet.take_error();
    let failed = fleet_error.as_ref().map(|e| e.to_string()).or_else(|| net.error().map(|e| e.to_string()));
    let t_end = if failed.is_some() { reached } else { end };
    let payload = scn.traffic.as_ref().map_or(0, |t| t.payload_bits);
    let trace_result = net.rec.finish();
    let mut summary = Summary {
        scenario: scn.name.clone(),
        seed: scn.seed,
        complete: failed.is_none(),
        digest: net.rec.digest().hex(),
        sim_time_s: t_end.as_secs_f64(),
        wall_time_s: 0.0,
        events: net.queue.popped(),
        network: net.summary(t_end, scn.mac.kind.name(), payload),
        formation: Default::default(),
        localization: Default::default(),
        comparison: None,
        error: failed.clone(),
    };
    let names = fleet.names();
    let team = fleet.take_team().map(|t| t.finish(&names));
    if let Some(t) = &team {
        summary.formation = t.formation.clone();
        summary.localization = t.localization.clone();
    }
    summary.formation.min_separation_m = fleet.min_separation_m;
    summary.wall_time_s = started.elapsed().as_secs_f64();
    let out = RunOutput {
        summary,
        bins: net.bins().to_vec(),
        bin_s,
        samples: std::mem::take(&mut fleet.samples),
        vehicle_names: names,
        team,
    };
    if let Some(e) = fleet_error {
        return Err((e, Box::new(out)));
    }
    if let Some(msg) = failed {
        return Err((Error::Run(msg), Box::new(out)));
    }
    if let Err(e) = trace_result {
        return Err((Error::io("writing trace.tr", e), Box::new(out)));
    }
    Ok(out)
}

/// Options of `mauv run`.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output directory (default `out/<scenario name>`).
    pub out: Option<PathBuf>,
    /// Seed override.
    pub seed: Option<u64>,
    /// `--set` overrides.
    pub sets: Vec<String>,
    /// No progress bar, no chatter.
    pub quiet: bool,
}

fn progress_bar(scn: &Scenario, quiet: bool) -> Option<ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let pb = ProgressBar::new((scn.duration_s * 1000.0) as u64);
    pb.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {percent:>3}% sim, {elapsed} wall, eta {eta}")
            .expect("template")
            .progress_chars("=> "),
    );
    pb.set_message(scn.name.clone());
    Some(pb)
}

/// `mauv run`: load, validate, simulate, write. Returns the summary.
pub fn run_file(path: &Path, opts: &RunOptions) -> Result<Summary, Error> {
    let (scn, _src) = scenario::load(path, &opts.sets, opts.seed)?;
    let dir = opts.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&scn.name));
    run_to_dir(&scn, &dir, opts.quiet)
}

/// Files a run writes; removed before a new run in the same directory.
const STALE_OUTPUTS: [&str; 23] = [
    "summary.json",
    "trace.tr",
    "trace.tr.incomplete",
    "timeseries.csv",
    "timeseries.csv.incomplete",
    "network_timeseries.csv",
    "throughput.svg",
    "losses.svg",
    "loss_ratio.svg",
    "trajectories.svg",
    "depth.svg",
    "speed.svg",
    "localization_error.svg",
    "region_error.svg",
    "comparison.svg",
    "localization.csv",
    "separation.svg",
    "channel_width.svg",
    "shape.svg",
    "localization_comparison.svg",
    "formation_comparison.svg",
    "localization.csv.incomplete",
    "tracks_along_path.svg",
];

/// The second run of a comparison: its label, overrides and output.
struct Compared {
    label: String,
    primary_label: String,
    set: Vec<String>,
    out: RunOutput,
}

/// Simulate `scn` and write every output into `dir`. With `compare`, the
/// compared run goes first, into `dir/compare/` (without a trace), and this
/// run's summary and plots then include the comparison; if the compared
/// run fails, the command fails with its error.
pub fn run_to_dir(scn: &Scenario, dir: &Path, quiet: bool) -> Result<Summary, Error> {
    // A comparison of an earlier run must not pass for this run's.
    let old = dir.join("compare").join("summary.json");
    if old.exists() {
        fs::remove_file(&old).map_err(|e| Error::io(format!("removing {}", old.display()), e))?;
    }
    let compared = match scn.compare_scenario().map_err(|e| Error::Input(format!("{}: {e}", scn.name)))? {
        Some(mut other) => {
            other.output.trace = false;
            let c = scn.compare.as_ref().expect("compare");
            let out = run_once(&other, &dir.join("compare"), quiet, None)?;
            Some(Compared { label: c.label.clone(), primary_label: c.primary_label.clone(), set: c.set.clone(), out })
        }
        None => None,
    };
    run_once(scn, dir, quiet, compared.as_ref()).map(|o| o.summary)
}

fn run_once(scn: &Scenario, dir: &Path, quiet: bool, compared: Option<&Compared>) -> Result<RunOutput, Error> {
    fs::create_dir_all(dir).map_err(|e| Error::io(format!("creating {}", dir.display()), e))?;
    // Outputs of an earlier run must not pass for this run's.
    for stale in STALE_OUTPUTS {
        let p = dir.join(stale);
        if p.exists() {
            fs::remove_file(&p).map_err(|e| Error::io(format!("removing {}", p.display()), e))?;
        }
    }
    let trace_path = dir.join("trace.tr");
    let trace_tmp = temp_path(&trace_path);
    let trace: Option<Box<dyn Write>> = if scn.output.trace {
        let f = fs::File::create(&trace_tmp).map_err(|e| Error::io(format!("creating {}", trace_tmp.display()), e))?;
        Some(Box::new(BufWriter::with_capacity(1 << 16, f)))
    } else {
        None
    };
    let pb = progress_bar(scn, quiet);
    let result = simulate(scn, trace, pb.as_ref());
    if let Some(p) = pb {
        p.finish_and_clear();
    }
    match result {
        Ok(mut out) => {
            if let Some(c) = compared {
                out.summary.comparison = Some(comparison(&out.summary, c));
            }
            write_outputs(dir, scn, &out, compared)?;
            if scn.output.trace {
                fs::rename(&trace_tmp, &trace_path)
                    .map_err(|e| Error::io(format!("renaming {}", trace_tmp.display()), e))?;
            } else if trace_path.exists() {
                // A trace from an earlier run would not match this summary.
                fs::remove_file(&trace_path).ok();
            }
            Ok(out)
        }
        Err((e, out)) => {
            // Keep what was computed, clearly marked incomplete.
            let mut s = out.summary.clone();
            s.complete = false;
            s.error = Some(e.to_string());
            atomic_write(&dir.join("summary.json"), s.to_json().as_bytes())?;
            if trace_tmp.exists() {
                fs::rename(&trace_tmp, dir.join("trace.tr.incomplete")).ok();
            }
            if !out.vehicle_names.is_empty() {
                vehicles::write_timeseries(&dir.join("timeseries.csv.incomplete"), &out.samples, &out.vehicle_names)?;
            }
            if let Some(t) = &out.team {
                team_out::write_localization_csv(
                    &dir.join("localization.csv.incomplete"),
                    &t.loc_rows,
                    &out.vehicle_names,
                )?;
            }
            Err(e)
        }
    }
}

/// The comparison section of this run's summary.
fn comparison(this: &Summary, c: &Compared) -> ComparisonSummary {
    let o = &c.out.summary;
    let reduction = match (this.localization.mean_error_m, o.localization.mean_error_m) {
        (Some(a), Some(b)) if b > 0.0 => Some(100.0 * (1.0 - a / b)),
        _ => None,
    };
    ComparisonSummary {
        label: c.label.clone(),
        set: c.set.clone(),
        digest: o.digest.clone(),
        localization_mean_error_m: o.localization.mean_error_m,
        localization_reduction_pct: reduction,
        mean_region_error_m: o.formation.mean_region_error_m,
        time_in_region_fraction: o.formation.time_in_region_fraction,
        mean_shape_error_m: o.formation.mean_shape_error_m,
        min_separation_m: o.formation.min_separation_m,
        delivery_ratio: o.network.delivery_ratio,
    }
}

fn write_outputs(dir: &Path, scn: &Scenario, out: &RunOutput, compared: Option<&Compared>) -> Result<(), Error> {
    let t_end = out.summary.sim_time_s;
    netseries::write_csv(&dir.join("network_timeseries.csv"), &out.bins, out.bin_s, t_end)?;
    if !out.vehicle_names.is_empty() {
        vehicles::write_timeseries(&dir.join("timeseries.csv"), &out.samples, &out.vehicle_names)?;
    }
    if let Some(t) = &out.team {
        team_out::write_localization_csv(&dir.join("localization.csv"), &t.loc_rows, &out.vehicle_names)?;
    }
    if scn.output.plots {
        netseries::write_plots(dir, &scn.name, &out.bins, out.bin_s, t_end)?;
        if !out.vehicle_names.is_empty() {
            let refs = out.team.as_ref().map(team_out::track_references).unwrap_or_default();
            vehicles::write_plots(dir, &scn.name, &out.samples, &out.vehicle_names, refs)?;
        }
        if let Some(t) = &out.team {
            team_out::write_plots(dir, &scn.name, t)?;
            if let (Some(c), Some(ct)) = (compared, compared.and_then(|c| c.out.team.as_ref())) {
                team_out::write_comparison_plots(dir, &scn.name, t, &c.primary_label, ct, &c.label)?;
            }
        }
    }
    // The summary goes last: its presence means the run is complete.
    atomic_write(&dir.join("summary.json"), out.summary.to_json().as_bytes())
}

/// `mauv check`: load and validate; returns a one-paragraph description.
pub fn check_file(path: &Path, sets: &[String]) -> Result<String, Error> {
    let (scn, _) = scenario::load(path, sets, None)?;
    Ok(format!(
        "{}: ok — scenario `{}`, seed {}, {} s, {} vehicles and {} static nodes, MAC {}, modem {} ({} bit/s)",
        path.display(),
        scn.name,
        scn.seed,
        scn.duration_s,
        scn.vehicles.len(),
        scn.static_node_count(),
        scn.mac.kind.name(),
        scn.modem.name,
        scn.modem.bit_rate_bps
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spatial_grid_changes_nothing() {
        // A population spread beyond the range, with random destinations
        // (some out of range): culling by grid must give the same digest.
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/quickstart.ron");
        let sets = vec![
            "nodes=[]".to_string(),
            "disk=Some((count: 30, radius_m: 6000.0, center_m: (0.0, 0.0, 50.0)))".to_string(),
            "traffic.rate_hz=0.01".to_string(),
        ];
        let (scn, _) = scenario::load(&path, &sets, None).unwrap();
        let a = simulate_with(&scn, None, None, false).ok().unwrap().summary;
        let b = simulate_with(&scn, None, None, true).ok().unwrap().summary;
        assert!(a.network.losses.out_of_range > 0);
        assert!(a.network.receptions.audience > 0);
        assert_eq!(a.digest, b.digest);
        assert_eq!(a.network, b.network);
    }
}
