//! `scene.json`: the static description of a run's world that its other
//! outputs do not carry — node names and kinds, static positions, the
//! sound speed and bit rate (for drawing frames), the team's path, walls,
//! point obstacles and region radius. Written by every `mauv run`; read by
//! `mauv view` together with `trace.tr`, `timeseries.csv`,
//! `localization.csv` and `summary.json`.
//!
//! Coordinates are NED metres: `[north, east, down]`, or `[north, east]`
//! for horizontal polylines.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::output::dir::OutDir;
use crate::Error;

/// File name of the scene description in a run directory.
pub(super) const SCENE_FILE: &str = "scene.json";

/// Format version of `scene.json` (bump on incompatible changes).
pub const SCENE_VERSION: u32 = 1;

/// One network node.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneNode {
    /// Display name.
    pub name: String,
    /// A vehicle (its positions are in `timeseries.csv`) or a static node.
    pub vehicle: bool,
    /// Start position (for static nodes: the position), m, NED.
    pub position_m: [f64; 3],
}

/// The formation team's geometry.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneTeam {
    /// Member vehicle names, leader first.
    pub members: Vec<String>,
    /// Outer radius of the desired region around each slot, m.
    pub region_r_outer_m: f64,
    /// The desired path, `[north, east]` m.
    pub path_m: Vec<[f64; 2]>,
    /// Walls as polylines, `[north, east]` m.
    pub walls_m: Vec<Vec<[f64; 2]>>,
    /// Point obstacles, m, NED.
    pub points_m: Vec<[f64; 3]>,
}

/// `scene.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Format version ([`SCENE_VERSION`]).
    pub version: u32,
    /// Scenario name.
    pub scenario: String,
    /// Its description.
    pub description: String,
    /// Seed of the run.
    pub seed: u64,
    /// Scheduled simulated time, s.
    pub duration_s: f64,
    /// Speed of sound (the constant the run used), m/s.
    pub sound_speed_mps: f64,
    /// Modem bit rate, bit/s (frame airtime = bits / rate).
    pub bit_rate_bps: f64,
    /// Modem range, m.
    pub range_m: f64,
    /// MAC protocol name.
    pub mac: String,
    /// Ocean current: speed, m/s, and the direction it flows toward, deg.
    pub current: (f64, f64),
    /// Every node, by id (vehicles first).
    pub nodes: Vec<SceneNode>,
    /// The team, if any.
    pub team: Option<SceneTeam>,
    /// Label of this run in a comparison (`compare.primary_label` or
    /// `compare.label`), if it is one side of one.
    pub label: Option<String>,
}

impl Scene {
    /// Write `dir/scene.json`.
    pub fn write(&self, dir: &OutDir) -> Result<(), Error> {
        let text = serde_json::to_string_pretty(self).expect("scene serializes") + "\n";
        dir.write(SCENE_FILE, text.as_bytes())
    }

    /// Read `dir/scene.json`; a missing or malformed file is bad input.
    pub fn read(dir: &Path) -> Result<Scene, Error> {
        let p = dir.join(SCENE_FILE);
        let text = std::fs::read_to_string(&p).map_err(|e| {
            Error::Input(format!(
                "{}: cannot read ({e}); is {} the output directory of a `mauv run` (of this version)?",
                p.display(),
                dir.display()
            ))
        })?;
        let scene: Scene =
            serde_json::from_str(&text).map_err(|e| Error::Input(format!("{}: not a scene file: {e}", p.display())))?;
        if scene.version != SCENE_VERSION {
            return Err(Error::Input(format!(
                "{}: scene format version {} (this mauv reads {SCENE_VERSION}); re-run the scenario",
                p.display(),
                scene.version
            )));
        }
        Ok(scene)
    }
}
