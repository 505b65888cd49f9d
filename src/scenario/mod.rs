//! Scenario and sweep files (RON), validation and `--set` overrides.

pub mod replay;
pub mod rontree;
mod source;
pub mod sweep;
pub mod team;
mod types;
mod validate;

pub use replay::{load_replay, ReplayPacket, Traffic};
pub use source::{read_input_file, read_input_text, Source};
pub use team::{
    CompareSpec, Coupling, CurrentEstimate, Fault, FilterSpec, LocalizationSpec, ReportPattern, ReportSpec,
    ReportVelocity, ShapeSpec, TeamSpec,
};
pub use types::*;
pub use validate::{Warning, Work};

use std::path::Path;

use crate::Error;

/// Load `path`, apply `--set` overrides and an optional seed, deserialize
/// and validate. Every error is an [`Error::Input`] with a location.
pub fn load(path: &Path, sets: &[String], seed: Option<u64>) -> Result<(Scenario, Source), Error> {
    let mut src = Source::load(path)?;
    for s in sets {
        src.apply_set(s)?;
    }
    let mut scn: Scenario = src.deserialize()?;
    if let Some(seed) = seed {
        scn.seed = seed;
    }
    scn.validate().map_err(|e| src.field_error(&e))?;
    load_replay(&mut scn, &src)?;
    Ok((scn, src))
}

/// The warnings of a validated scenario, each located in its text
/// (`file:line:col: field `path`: what`).
pub fn located_warnings(scn: &Scenario, src: &Source) -> Vec<String> {
    scn.warnings().iter().map(|w| format!("{}: {w}", src.locate_path(&w.path))).collect()
}

/// Is the file at `path` a sweep file (`Sweep(...)`) rather than a scenario?
pub fn is_sweep_file(path: &Path) -> Result<bool, Error> {
    let src = Source::load(path)?;
    Ok(match rontree::parse(src.text()) {
        Ok(root) => matches!(root.kind, rontree::Kind::Struct { name: Some(ref n), .. } if n == "Sweep"),
        Err(_) => false,
    })
}
