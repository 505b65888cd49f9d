//! The scenario file: a top-level RON struct (DESIGN.md §12, §14).
//!
//! Every struct denies unknown fields; `validate` rejects physically
//! meaningless values with the field path, which [`super::Source`] turns
//! into `file:line:column`.

use serde::{Deserialize, Serialize};

use crate::acoustic::ChannelModel;
use crate::error::{check, FieldError};
use crate::learning::qlearn::QLearnParams;
use crate::mac::MacConfig;
use crate::net::topology::TopologyConfig;
use crate::phy::{CollisionModel, ModemParams};
use crate::vehicle::{Integrator, VehicleParams};

use super::team::{CompareSpec, Fault, LocalizationSpec, TeamSpec};
use crate::formation::ControllerParams;

/// A scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name (the default output directory is `out/<name>`).
    pub name: String,
    /// Free text shown by `mauv check`.
    #[serde(default)]
    pub description: String,
    /// Master seed of every random stream.
    pub seed: u64,
    /// Simulated time, s.
    pub duration_s: f64,
    /// The box nodes must start in.
    #[serde(default)]
    pub world: WorldBox,
    /// Acoustic channel.
    #[serde(default)]
    pub channel: ChannelModel,
    /// The modem every node carries (usually `include("../models/....ron")`).
    pub modem: ModemParams,
    /// MAC protocol.
    pub mac: MacConfig,
    /// Reception model.
    #[serde(default)]
    pub phy: PhyConfig,
    /// Relay selection of the linear protocol (DESIGN.md §6).
    #[serde(default)]
    pub topology: TopologyConfig,
    /// Transmit-power control (DESIGN.md §8).
    #[serde(default)]
    pub power_control: PowerControlSpec,
    /// Explicitly placed static nodes (ids 0, 1, … in this order).
    #[serde(default)]
    pub nodes: Vec<NodeSpec>,
    /// Two static nodes at a distance (appended after `nodes`).
    #[serde(default)]
    pub link: Option<LinkLayout>,
    /// Nodes placed uniformly at random in a disk (appended after `link`).
    #[serde(default)]
    pub disk: Option<DiskLayout>,
    /// Vehicles (node ids 0, 1, … in this order; static nodes follow).
    #[serde(default)]
    pub vehicles: Vec<VehicleSpec>,
    /// Physics tick and integrator of the vehicles.
    #[serde(default)]
    pub physics: PhysicsConfig,
    /// Ocean current.
    #[serde(default)]
    pub current: CurrentSpec,
    /// Network traffic (sources and destinations are node ids).
    #[serde(default)]
    pub traffic: Option<TrafficConfig>,
    /// What to write.
    #[serde(default)]
    pub output: OutputConfig,
    /// The formation team of the vehicles with `control: formation`.
    #[serde(default)]
    pub team: Option<TeamSpec>,
    /// Cooperative localization (neighbour tables, RBF compensation).
    #[serde(default)]
    pub localization: LocalizationSpec,
    /// The adaptive formation controller (gains written for the REMUS 100;
    /// see `team.scale_controller_to_model`).
    #[serde(default)]
    pub controller: ControllerParams,
    /// Faults: silenced modems, lost vehicles.
    #[serde(default)]
    pub faults: Vec<Fault>,
    /// A second run on the same seed with overrides, compared with this one
    /// in the outputs (e.g. without RBF compensation).
    #[serde(default)]
    pub compare: Option<CompareSpec>,
}

/// Transmit-power control policies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PowerControlKind {
    /// Every frame at the modem's highest level (the baseline).
    #[default]
    FixedMax,
    /// Request frames (RTS, unicast DATA) at `power_control.level`,
    /// replies and broadcasts at the highest: the "best single level"
    /// comparison of a learner.
    FixedLevel,
    /// The ε-greedy Q-learner over the power levels.
    QLearning,
}

/// Transmit-power control.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowerControlSpec {
    /// Policy.
    #[serde(default)]
    pub kind: PowerControlKind,
    /// The level of `fixed_level`, an index into the modem's ascending
    /// `power_levels_w` (default 0, the lowest).
    #[serde(default)]
    pub level: usize,
    /// Learner parameters (used by `q_learning`).
    #[serde(default)]
    pub learner: QLearnParams,
}

/// A vehicle of the team.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// Name (labels the time series, plots and errors).
    pub name: String,
    /// Vehicle model (usually `include("../models/remus100.ron")`).
    pub model: VehicleParams,
    /// Start position (x north, y east, z depth), m.
    pub position_m: [f64; 3],
    /// Start heading, degrees clockwise from north.
    #[serde(default)]
    pub heading_deg: f64,
    /// Start surge speed through the water, m/s (0: at rest).
    #[serde(default)]
    pub speed_mps: f64,
    /// How it is steered.
    #[serde(default)]
    pub control: ControlSpec,
}

/// How a vehicle is steered.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlSpec {
    /// Open loop: each step holds from its time until the next one.
    Scripted(Vec<ScriptStep>),
    /// A member of the scenario's `team`, steered by the formation
    /// controller.
    Formation,
}

impl Default for ControlSpec {
    fn default() -> Self {
        ControlSpec::Scripted(Vec::new())
    }
}

/// One step of an open-loop script.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScriptStep {
    /// From this time on, s.
    pub t_s: f64,
    /// Propeller command, rpm.
    pub rpm: f64,
    /// Rudder command, degrees (positive turns to starboard).
    #[serde(default)]
    pub rudder_deg: f64,
    /// Stern-plane command, degrees (positive pitches the nose down).
    #[serde(default)]
    pub stern_deg: f64,
}

fn default_dt() -> f64 {
    0.02
}
fn default_sample() -> f64 {
    1.0
}

/// Physics of the vehicles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Tick, s: every vehicle is integrated on the grid k·dt.
    #[serde(default = "default_dt")]
    pub dt_s: f64,
    /// `rk4` (default) or `euler` (semi-implicit, as Fossen's simulator).
    #[serde(default)]
    pub integrator: Integrator,
    /// Stride of `timeseries.csv`, s (a multiple of the tick).
    #[serde(default = "default_sample")]
    pub sample_s: f64,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        PhysicsConfig { dt_s: default_dt(), integrator: Integrator::Rk4, sample_s: default_sample() }
    }
}

/// A constant horizontal current.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentSpec {
    /// Speed, m/s.
    #[serde(default)]
    pub speed_mps: f64,
    /// Direction the water flows toward, degrees clockwise from north
    /// (270: west-going).
    #[serde(default)]
    pub toward_deg: f64,
}

/// An axis-aligned box, m (NED: z is depth, positive down).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldBox {
    /// Lower corner (x north, y east, z depth), m.
    pub min_m: [f64; 3],
    /// Upper corner, m.
    pub max_m: [f64; 3],
}

impl Default for WorldBox {
    fn default() -> Self {
        WorldBox { min_m: [-100_000.0, -100_000.0, 0.0], max_m: [100_000.0, 100_000.0, 11_000.0] }
    }
}

impl WorldBox {
    /// Does the box contain `p`?
    pub fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|i| p[i] >= self.min_m[i] && p[i] <= self.max_m[i])
    }
}

/// Reception options.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhyConfig {
    /// `sinr` (default) or `destroy_overlaps`.
    #[serde(default)]
    pub collision: CollisionModel,
}

/// A static node.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeSpec {
    /// Display name (default `n<id>`).
    #[serde(default)]
    pub name: Option<String>,
    /// Position (x north, y east, z depth), m.
    pub position_m: [f64; 3],
}

fn default_depth() -> f64 {
    50.0
}

/// Two nodes `distance_m` apart along x at `depth_m`: node A at the
/// origin sends to node B.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkLayout {
    /// Distance between the two nodes, m.
    pub distance_m: f64,
    /// Depth of both, m.
    #[serde(default = "default_depth")]
    pub depth_m: f64,
}

/// `count` nodes uniform in a horizontal disk of `radius_m` around
/// `center_m`, drawn from the scenario's placement stream.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiskLayout {
    /// Number of nodes.
    pub count: usize,
    /// Disk radius, m.
    pub radius_m: f64,
    /// Centre, m.
    #[serde(default)]
    pub center_m: [f64; 3],
}

/// Packet generation pattern.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrafficPattern {
    /// Exponential inter-arrival times.
    Poisson,
    /// Fixed period, with a random phase per source.
    Periodic,
    /// A packet always waiting (a new one whenever one is done).
    Saturated,
}

/// Which nodes generate traffic.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sources {
    /// Every node.
    All,
    /// Every node but these.
    AllExcept(Vec<u32>),
    /// Exactly these.
    Only(Vec<u32>),
}

/// Where packets go.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Destination {
    /// One node (a sink).
    Node(u32),
    /// A node drawn uniformly among the others, per packet.
    Random,
    /// A node drawn uniformly among those within the modem's range of the
    /// source when the packet is made (none in range: no packet).
    RandomInRange,
    /// Every node (broadcast, no ACK).
    Broadcast,
}

fn default_pattern() -> TrafficPattern {
    TrafficPattern::Poisson
}
fn default_sources() -> Sources {
    Sources::All
}

/// Traffic of the static nodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrafficConfig {
    /// Arrival pattern.
    #[serde(default = "default_pattern")]
    pub pattern: TrafficPattern,
    /// Aggregate offered load G over all sources, in DATA frames per DATA
    /// frame airtime (the ALOHA convention). Exclusive with `rate_hz`.
    #[serde(default)]
    pub offered_load: Option<f64>,
    /// Packets per second per source. Exclusive with `offered_load`.
    #[serde(default)]
    pub rate_hz: Option<f64>,
    /// Payload per packet, bits.
    pub payload_bits: u32,
    /// Which nodes send.
    #[serde(default = "default_sources")]
    pub sources: Sources,
    /// Where to.
    pub destination: Destination,
    /// First packet not before, s.
    #[serde(default)]
    pub start_s: f64,
}

fn default_true() -> bool {
    true
}

/// Output options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Write `trace.tr` (the digest is computed either way).
    #[serde(default = "default_true")]
    pub trace: bool,
    /// Width of the time bins of the network time series and plots, s
    /// (default: duration / 100).
    #[serde(default)]
    pub bin_s: Option<f64>,
    /// Write SVG plots.
    #[serde(default = "default_true")]
    pub plots: bool,
}

impl Default for OutputConfig {
    fn default() -> Self {
        OutputConfig { trace: true, bin_s: None, plots: true }
    }
}

fn in_box(path: &str, world: &WorldBox, p: [f64; 3]) -> Result<(), FieldError> {
    for (i, v) in p.iter().enumerate() {
        check::finite(&format!("{path}[{i}]"), *v)?;
    }
    if !world.contains(p) {
        return Err(FieldError::new(
            path,
            format!("position {p:?} is outside the world box {:?} .. {:?}", world.min_m, world.max_m),
        ));
    }
    Ok(())
}

impl Scenario {
    /// Number of static nodes after layouts are expanded.
    pub fn static_node_count(&self) -> usize {
        self.nodes.len() + if self.link.is_some() { 2 } else { 0 } + self.disk.as_ref().map_or(0, |d| d.count)
    }

    /// Number of network nodes: vehicles, then static nodes.
    pub fn node_count(&self) -> usize {
        self.vehicles.len() + self.static_node_count()
    }

    /// Reject meaningless values, with the field path.
    pub fn validate(&self) -> Result<(), FieldError> {
        if self.name.trim().is_empty() || self.name.contains(['/', '\\']) {
            return Err(FieldError::new("name", "expected a non-empty name without path separators"));
        }
        check::in_range("duration_s", self.duration_s, 1e-9, 1e9)?;
        if self.duration_s <= 0.0 {
            return Err(FieldError::new("duration_s", "expected a duration > 0"));
        }
        for i in 0..3 {
            check::finite(&format!("world.min_m[{i}]"), self.world.min_m[i])?;
            check::finite(&format!("world.max_m[{i}]"), self.world.max_m[i])?;
            if self.world.min_m[i] >= self.world.max_m[i] {
                return Err(FieldError::new(format!("world.max_m[{i}]"), "must exceed world.min_m"));
            }
        }
        self.channel.validate().map_err(|e| e.prefixed("channel"))?;
        self.modem.validate().map_err(|e| e.prefixed("modem"))?;
        self.mac.validate().map_err(|e| e.prefixed("mac"))?;
        self.topology.validate().map_err(|e| e.prefixed("topology"))?;
        let levels = self.modem.power_levels_w.len();
        if self.power_control.kind == PowerControlKind::FixedLevel && self.power_control.level >= levels {
            return Err(FieldError::new(
                "power_control.level",
                format!("expected a level index below {levels} (modem.power_levels_w has {levels})"),
            ));
        }
        if self.power_control.kind == PowerControlKind::QLearning {
            self.power_control.learner.validate().map_err(|e| e.prefixed("power_control.learner"))?;
            if self.mac.kind == crate::mac::MacKind::Aloha && !self.mac.ack {
                return Err(FieldError::new(
                    "power_control.kind",
                    "q_learning learns from acknowledgements: use a handshake MAC or ALOHA with ack: true",
                ));
            }
        }
        for (i, n) in self.nodes.iter().enumerate() {
            in_box(&format!("nodes[{i}].position_m"), &self.world, n.position_m)?;
        }
        if let Some(l) = &self.link {
            check::positive("link.distance_m", l.distance_m)?;
            in_box("link.depth_m", &self.world, [0.0, 0.0, l.depth_m])?;
            in_box("link.distance_m", &self.world, [l.distance_m, 0.0, l.depth_m])?;
        }
        if let Some(d) = &self.disk {
            if d.count == 0 {
                return Err(FieldError::new("disk.count", "expected at least one node"));
            }
            check::positive("disk.radius_m", d.radius_m)?;
            in_box("disk.center_m", &self.world, d.center_m)?;
            let c = d.center_m;
            for corner in [[c[0] - d.radius_m, c[1] - d.radius_m, c[2]], [c[0] + d.radius_m, c[1] + d.radius_m, c[2]]] {
                if !self.world.contains(corner) {
                    return Err(FieldError::new("disk.radius_m", "the disk does not fit in the world box"));
                }
            }
        }
        check::positive("physics.dt_s", self.physics.dt_s)?;
        if self.physics.dt_s >= self.duration_s {
            return Err(FieldError::new("physics.dt_s", "the tick must be shorter than duration_s"));
        }
        if self.physics.sample_s < self.physics.dt_s || !self.physics.sample_s.is_finite() {
            return Err(FieldError::new("physics.sample_s", "expected a stride of at least one tick (physics.dt_s)"));
        }
        check::in_range("current.speed_mps", self.current.speed_mps, 0.0, 10.0)?;
        check::finite("current.toward_deg", self.current.toward_deg)?;
        for (i, v) in self.vehicles.iter().enumerate() {
            let at = format!("vehicles[{i}]");
            if v.name.trim().is_empty() {
                return Err(FieldError::new(format!("{at}.name"), "expected a name"));
            }
            if let Some(j) = self.vehicles[..i].iter().position(|w| w.name == v.name) {
                return Err(FieldError::new(format!("{at}.name"), format!("same name as vehicles[{j}]")));
            }
            v.model.validate().map_err(|e| e.prefixed(&format!("{at}.model")))?;
            in_box(&format!("{at}.position_m"), &self.world, v.position_m)?;
            check::finite(&format!("{at}.heading_deg"), v.heading_deg)?;
            check::in_range(&format!("{at}.speed_mps"), v.speed_mps, 0.0, v.model.limits.max_speed_mps)?;
            match &v.control {
                ControlSpec::Scripted(steps) => {
                    for (k, st) in steps.iter().enumerate() {
                        let p = format!("{at}.control[{k}]");
                        check::non_negative(&format!("{p}.t_s"), st.t_s)?;
                        if k > 0 && st.t_s <= steps[k - 1].t_s {
                            return Err(FieldError::new(format!("{p}.t_s"), "script times must increase"));
                        }
                        check::finite(&format!("{p}.rpm"), st.rpm)?;
                        check::finite(&format!("{p}.rudder_deg"), st.rudder_deg)?;
                        check::finite(&format!("{p}.stern_deg"), st.stern_deg)?;
                    }
                }
                ControlSpec::Formation => {
                    if self.team.is_none() {
                        return Err(FieldError::new(
                            format!("{at}.control"),
                            "a formation vehicle needs a `team` (path, shape, regions)",
                        ));
                    }
                }
            }
        }
        self.validate_team()?;
        let n = self.node_count() as u32;
        if n > u16::MAX as u32 - 1 {
            return Err(FieldError::new("nodes", "at most 65534 nodes (16-bit addresses)"));
        }
        if let Some(t) = &self.traffic {
            t.validate(n).map_err(|e| e.prefixed("traffic"))?;
        }
        if let Some(b) = self.output.bin_s {
            check::positive("output.bin_s", b)?;
        }
        Ok(())
    }
}

impl TrafficConfig {
    fn validate(&self, nodes: u32) -> Result<(), FieldError> {
        match self.pattern {
            TrafficPattern::Saturated => {
                if self.offered_load.is_some() || self.rate_hz.is_some() {
                    return Err(FieldError::new("pattern", "saturated traffic takes no rate_hz or offered_load"));
                }
            }
            _ => match (self.offered_load, self.rate_hz) {
                (Some(g), None) => check::positive("offered_load", g)?,
                (None, Some(r)) => check::positive("rate_hz", r)?,
                (Some(_), Some(_)) => {
                    return Err(FieldError::new("rate_hz", "give either offered_load or rate_hz, not both"))
                }
                (None, None) => return Err(FieldError::new("offered_load", "give offered_load or rate_hz")),
            },
        }
        if self.payload_bits == 0 {
            return Err(FieldError::new("payload_bits", "expected at least 1 bit"));
        }
        check::non_negative("start_s", self.start_s)?;
        let ids = match &self.sources {
            Sources::All => vec![],
            Sources::AllExcept(v) | Sources::Only(v) => v.clone(),
        };
        for (i, id) in ids.iter().enumerate() {
            if *id >= nodes {
                return Err(FieldError::new(format!("sources[{i}]"), format!("no node {id} (there are {nodes})")));
            }
        }
        if let Destination::Node(d) = self.destination {
            if d >= nodes {
                return Err(FieldError::new("destination", format!("no node {d} (there are {nodes})")));
            }
        }
        Ok(())
    }

    /// Ids of the sending nodes among `n` nodes, ascending.
    pub fn source_ids(&self, n: u32) -> Vec<u32> {
        let dest = match self.destination {
            Destination::Node(d) => Some(d),
            _ => None,
        };
        match &self.sources {
            Sources::All => (0..n).filter(|&i| Some(i) != dest).collect(),
            Sources::AllExcept(ex) => (0..n).filter(|i| !ex.contains(i)).collect(),
            Sources::Only(v) => {
                let mut v = v.clone();
                v.sort_unstable();
                v.dedup();
                v
            }
        }
    }
}
