//! The sweep runner and merge.

use std::fs;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::output::atomic_write;
use crate::scenario::sweep::{SweepPlot, SweepSpec};
use crate::scenario::{Scenario, Source};
use crate::Error;

/// Default `results.csv` columns (dotted paths into `summary.json`).
pub const DEFAULT_COLUMNS: [&str; 12] = [
    "network.packets_generated",
    "network.data_delivered",
    "network.delivery_ratio",
    "network.throughput_bps",
    "network.normalized_throughput",
    "network.mean_latency_s",
    "network.energy_per_bit_j",
    "network.losses.collision",
    "localization.mean_error_m",
    "formation.mean_region_error_m",
    "formation.min_separation_m",
    "digest",
];

/// One run of the manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ManifestRun {
    /// Run id (index in expansion order).
    pub id: usize,
    /// Hash of parameters and seed (16 hex digits).
    pub hash: String,
    /// `(path, value)` overrides of the grid point.
    pub params: Vec<(String, String)>,
    /// Seed.
    pub seed: u64,
}

/// `sweep.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Sweep name.
    pub name: String,
    /// Grid axis paths (column headers).
    pub axes: Vec<String>,
    /// Result columns.
    pub columns: Vec<String>,
    /// Every run.
    pub runs: Vec<ManifestRun>,
    /// Charts to draw from the results.
    #[serde(default)]
    pub plots: Vec<SweepPlot>,
}

/// `runs/<id>-<hash>.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Run id.
    pub id: usize,
    /// Its hash.
    pub hash: String,
    /// `ok` or `failed`.
    pub status: String,
    /// Why it failed.
    pub error: Option<String>,
    /// Column values as text (empty when absent).
    pub values: Vec<String>,
    /// Wall time, s (goes to `timing.csv` only).
    pub wall_time_s: f64,
}

/// Options of `mauv sweep`.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Output directory (default `out/<sweep name>`).
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    pub jobs: Option<usize>,
    /// `(i, n)`: run only ids with `id % n == i`.
    pub shard: Option<(usize, usize)>,
    /// No progress bars.
    pub quiet: bool,
    /// Extra `--set` overrides for every run (after the file's `set`).
    pub sets: Vec<String>,
}

fn run_hash(params: &[(String, String)], seed: u64) -> String {
    let mut h = blake3::Hasher::new();
    for (p, v) in params {
        h.update(p.as_bytes());
        h.update(b"=");
        h.update(v.as_bytes());
        h.update(b";");
    }
    h.update(format!("seed={seed}").as_bytes());
    h.finalize().to_hex()[..16].to_string()
}

fn manifest(spec: &SweepSpec) -> Manifest {
    let mut columns: Vec<String> = if spec.columns.is_empty() {
        DEFAULT_COLUMNS.iter().map(|s| s.to_string()).collect()
    } else {
        spec.columns.clone()
    };
    for p in &spec.plots {
        for y in &p.y {
            if !columns.contains(y) {
                columns.push(y.clone());
            }
        }
    }
    let runs = (0..spec.len())
        .map(|id| {
            let (params, seed) = spec.point(id);
            ManifestRun { id, hash: run_hash(&params, seed), params, seed }
        })
        .collect();
    Manifest {
        name: spec.name.clone(),
        axes: spec.grid.iter().map(|a| a.path.clone()).collect(),
        columns,
        runs,
        plots: spec.plots.clone(),
    }
}

/// Text of a JSON value for a CSV cell: numbers in Rust's shortest
/// round-trip form, strings bare, null empty.
fn cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn lookup<'a>(v: &'a serde_json::Value, path: &str) -> &'a serde_json::Value {
    let mut cur = v;
    for k in path.split('.') {
        cur = &cur[k];
    }
    cur
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn load_spec(path: &Path) -> Result<(SweepSpec, Source), Error> {
    let src = Source::load(path)?;
    let spec: SweepSpec = src.deserialize()?;
    spec.validate().map_err(|e| src.field_error(&e))?;
    Ok((spec, src))
}

/// Build the scenario of one run: base + fixed sets + grid point + seed.
fn scenario_of(base: &Source, spec: &SweepSpec, run: &ManifestRun) -> Result<Scenario, Error> {
    let mut src = base.clone();
    for s in &spec.set {
        src.apply_set(s)?;
    }
    for (p, v) in &run.params {
        src.apply_set(&format!("{p}={v}"))?;
    }
    let mut scn: Scenario = src.deserialize()?;
    scn.seed = run.seed;
    scn.validate().map_err(|e| src.field_error(&e))?;
    crate::scenario::load_replay(&mut scn, &src)?;
    Ok(scn)
}

fn record_path(dir: &Path, run: &ManifestRun) -> PathBuf {
    dir.join("runs").join(format!("{:05}-{}.json", run.id, run.hash))
}

fn execute(base: &Source, spec: &SweepSpec, m: &Manifest, run: &ManifestRun) -> RunRecord {
    let started = Instant::now();
    let result = scenario_of(base, spec, run).and_then(|scn| match crate::sim::simulate(&scn, None, None) {
        Ok(out) => Ok(out.summary),
        Err((e, _)) => Err(e),
    });
    let (status, error, values) = match result {
        Ok(summary) => {
            let v = serde_json::to_value(&summary).expect("summary serializes");
            ("ok".to_string(), None, m.columns.iter().map(|c| cell(lookup(&v, c))).collect())
        }
        Err(e) => ("failed".to_string(), Some(e.to_string()), vec![String::new(); m.columns.len()]),
    };
    RunRecord {
        id: run.id,
        hash: run.hash.clone(),
        status,
        error,
        values,
        wall_time_s: started.elapsed().as_secs_f64(),
    }
}

fn read_records(dir: &Path, m: &Manifest) -> Result<Vec<Option<RunRecord>>, Error> {
    let mut out = vec![None; m.runs.len()];
    for run in &m.runs {
        let p = record_path(dir, run);
        if let Ok(text) = fs::read_to_string(&p) {
            let r: RunRecord = serde_json::from_str(&text)
                .map_err(|e| Error::Input(format!("{}: not a run record: {e}", p.display())))?;
            out[run.id] = Some(r);
        }
    }
    Ok(out)
}

fn write_tables(dir: &Path, m: &Manifest, records: &[Option<RunRecord>]) -> Result<(), Error> {
    let mut csv = String::from("id,hash,seed");
    for a in &m.axes {
        csv.push(',');
        csv.push_str(&csv_field(a));
    }
    csv.push_str(",status");
    for c in &m.columns {
        csv.push(',');
        csv.push_str(&csv_field(c));
    }
    csv.push_str(",error\n");
    let mut timing = String::from("id,hash,wall_time_s\n");
    for (run, rec) in m.runs.iter().zip(records) {
        let Some(r) = rec else { continue };
        csv.push_str(&format!("{},{},{}", run.id, run.hash, run.seed));
        for (_, v) in &run.params {
            csv.push(',');
            csv.push_str(&csv_field(v));
        }
        csv.push(',');
        csv.push_str(&r.status);
        for v in &r.values {
            csv.push(',');
            csv.push_str(&csv_field(v));
        }
        csv.push(',');
        csv.push_str(&csv_field(r.error.as_deref().unwrap_or("")));
        csv.push('\n');
        timing.push_str(&format!("{},{},{}\n", run.id, run.hash, r.wall_time_s));
    }
    atomic_write(&dir.join("results.csv"), csv.as_bytes())?;
    atomic_write(&dir.join("timing.csv"), timing.as_bytes())?;
    if records.iter().all(|r| r.is_some()) {
        super::plots::write_summary(dir, m, records)?;
    }
    Ok(())
}

/// `mauv check` on a sweep file: the spec, its base with the fixed sets
/// and `sets`, and every grid point must build a valid scenario (seeds
/// change nothing that is validated, so each point is built once). Runs
/// nothing; the error names the run and its overrides.
pub fn check_sweep(path: &Path, sets: &[String]) -> Result<String, Error> {
    let (mut spec, _) = load_spec(path)?;
    spec.set.extend(sets.iter().cloned());
    let base_path = path.parent().unwrap_or(Path::new(".")).join(&spec.base);
    let base = Source::load(&base_path)?;
    let m = manifest(&spec);
    let per_point = spec.seeds.len().max(1);
    for run in m.runs.iter().step_by(per_point) {
        scenario_of(&base, &spec, run).map_err(|e| {
            let point: Vec<String> = run.params.iter().map(|(p, v)| format!("{p}={v}")).collect();
            let at = if point.is_empty() { String::new() } else { format!(" ({})", point.join(", ")) };
            Error::Input(format!("{}: run {}{at}: {e}", path.display(), run.id))
        })?;
    }
    Ok(format!(
        "{}: ok — sweep `{}` over {}, {} runs ({} grid points × {} seeds)",
        path.display(),
        spec.name,
        base_path.display(),
        m.runs.len(),
        m.runs.len() / per_point,
        spec.seeds.len()
    ))
}

/// `mauv sweep`: run (the shard of) a sweep into a directory; returns the
/// directory and the number of runs now present there.
pub fn run_sweep(path: &Path, opts: &SweepOptions) -> Result<(PathBuf, usize, usize), Error> {
    let (mut spec, _) = load_spec(path)?;
    spec.set.extend(opts.sets.iter().cloned());
    let base_path = path.parent().unwrap_or(Path::new(".")).join(&spec.base);
    let base = Source::load(&base_path)?;
    // The base itself must be a valid scenario: a broken base is bad input,
    // not a column of failed runs.
    {
        let mut b = base.clone();
        for s in &spec.set {
            b.apply_set(s)?;
        }
        let mut scn: Scenario = b.deserialize()?;
        scn.validate().map_err(|e| b.field_error(&e))?;
        crate::scenario::load_replay(&mut scn, &b)?;
    }
    if let Some((i, n)) = opts.shard {
        if n == 0 || i >= n {
            return Err(Error::Input(format!("--shard {i}/{n}: expected I/N with 0 <= I < N")));
        }
    }
    let m = manifest(&spec);
    let dir = opts.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&spec.name));
    fs::create_dir_all(dir.join("runs")).map_err(|e| Error::io(format!("creating {}", dir.display()), e))?;
    let manifest_path = dir.join("sweep.json");
    let text = serde_json::to_string_pretty(&m).expect("manifest serializes") + "\n";
    if let Ok(old) = fs::read_to_string(&manifest_path) {
        if old != text {
            return Err(Error::Input(format!(
                "{}: holds a different sweep; use another --out or remove it",
                dir.display()
            )));
        }
    }
    atomic_write(&manifest_path, text.as_bytes())?;

    let existing = read_records(&dir, &m)?;
    let todo: Vec<&ManifestRun> = m
        .runs
        .iter()
        .filter(|r| opts.shard.is_none_or(|(i, n)| r.id % n == i))
        .filter(|r| existing[r.id].is_none())
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.unwrap_or(0))
        .build()
        .map_err(|e| Error::Run(format!("thread pool: {e}")))?;
    let show = !opts.quiet && std::io::stderr().is_terminal();
    let multi = MultiProgress::new();
    let overall = if show {
        let pb = multi.add(ProgressBar::new(todo.len() as u64));
        pb.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} runs, {elapsed} wall, eta {eta}")
                .expect("template")
                .progress_chars("=> "),
        );
        pb.set_message(spec.name.clone());
        Some(pb)
    } else {
        None
    };
    let first_error: Mutex<Option<Error>> = Mutex::new(None);
    pool.install(|| {
        todo.par_iter().for_each(|run| {
            let spinner = if show {
                let s = multi.add(ProgressBar::new_spinner());
                s.set_message(format!("run {} (seed {}) {:?}", run.id, run.seed, run.params));
                s.enable_steady_tick(std::time::Duration::from_millis(200));
                Some(s)
            } else {
                None
            };
            let rec = execute(&base, &spec, &m, run);
            let json = serde_json::to_string_pretty(&rec).expect("record serializes") + "\n";
            if let Err(e) = atomic_write(&record_path(&dir, run), json.as_bytes()) {
                first_error.lock().expect("lock").get_or_insert(e);
            }
            if let Some(s) = spinner {
                s.finish_and_clear();
            }
            if let Some(o) = &overall {
                o.inc(1);
            }
        })
    });
    if let Some(o) = overall {
        o.finish_and_clear();
    }
    if let Some(e) = first_error.into_inner().expect("lock") {
        return Err(e);
    }
    let records = read_records(&dir, &m)?;
    write_tables(&dir, &m, &records)?;
    let present = records.iter().filter(|r| r.is_some()).count();
    let failed = records.iter().flatten().filter(|r| r.status != "ok").count();
    Ok((dir, present, failed))
}

/// `mauv merge`: combine shard directories into `out/results.csv`; refuses
/// (bad input) when the manifests differ or a run is missing.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<usize, Error> {
    let mut manifest: Option<(String, Manifest)> = None;
    for d in dirs {
        let p = d.join("sweep.json");
        let text = fs::read_to_string(&p).map_err(|e| Error::Input(format!("{}: cannot read: {e}", p.display())))?;
        match &manifest {
            None => {
                let m: Manifest = serde_json::from_str(&text)
                    .map_err(|e| Error::Input(format!("{}: not a sweep manifest: {e}", p.display())))?;
                manifest = Some((text, m));
            }
            Some((t, _)) if *t != text => {
                return Err(Error::Input(format!("{}: manifest differs from {}", p.display(), dirs[0].display())))
            }
            _ => {}
        }
    }
    let (text, m) = manifest.ok_or_else(|| Error::Input("merge: no directories given".into()))?;
    let mut all: Vec<Option<RunRecord>> = vec![None; m.runs.len()];
    for d in dirs {
        for (i, r) in read_records(d, &m)?.into_iter().enumerate() {
            if all[i].is_none() {
                all[i] = r;
            }
        }
    }
    let missing: Vec<usize> = all.iter().enumerate().filter(|(_, r)| r.is_none()).map(|(i, _)| i).collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(10).map(|i| i.to_string()).collect();
        return Err(Error::Input(format!(
            "merge: {} of {} runs missing (ids {}{})",
            missing.len(),
            m.runs.len(),
            shown.join(", "),
            if missing.len() > 10 { ", …" } else { "" }
        )));
    }
    fs::create_dir_all(out.join("runs")).map_err(|e| Error::io(format!("creating {}", out.display()), e))?;
    atomic_write(&out.join("sweep.json"), text.as_bytes())?;
    for (run, rec) in m.runs.iter().zip(&all) {
        let json = serde_json::to_string_pretty(rec.as_ref().expect("complete")).expect("serializes") + "\n";
        atomic_write(&record_path(out, run), json.as_bytes())?;
    }
    write_tables(out, &m, &all)?;
    Ok(m.runs.len())
}
