//! The formation team in the co-simulation (DESIGN.md §6, §7, §10, §11):
//! neighbour tables fed from the network, RBF compensation of the
//! localization error, navigation reports, shapes and their switching,
//! and the formation controller that turns all of it into actuator
//! commands.
//!
//! # What a vehicle knows
//!
//! - Its own state (position, attitude, velocities): its own navigation
//!   is taken as perfect.
//! - The mission plan, shared before the dive: the path, the virtual
//!   leader's schedule `s(t) = s₀ + U t` (clocks are synchronised, as the
//!   MAC protocols assume), the shape and the switching rule, the map of
//!   obstacles. So every member computes the same slots and the same
//!   shape at the same time without talking.
//! - Its neighbours only through its [`NeighborTable`]: every frame it
//!   decodes (addressed or overheard) and every hop record of an
//!   aggregated CTS/ACK. The controller never reads a neighbour's true
//!   state; only the metrics do.
//!
//! # What reaches the tables, and when
//!
//! Everything a member observes arrives as an event on the queue at the
//! instant it happens (`network::Observation`, DESIGN.md §7), not in a
//! batch at the next physics tick: each frame decoded (its reports feed
//! the table and the learner), each frame of a neighbour detected and
//! lost (collision, bit errors, half-duplex), and the end of each of the
//! member's own unicast packets (acknowledged or dropped). The team adds
//! its own events: for every neighbour that reports to a member (the
//! report pattern is part of the plan), each report is due at its slot
//! plus `team.reports.jitter_s` plus `localization.report_grace_s` (one
//! report period by default); at that instant it counts as arrived if a
//! report of that slot (DATA of the report size from the neighbour, to
//! the member; its slot from its creation time) was decoded, else as
//! missed. All of these are the link events of the loss-rate feature
//! (`net::neighbors`). The member's own position and speed at an
//! observation are its last tick state brought to the instant with its
//! velocity.
//!
//! # Reports and what they carry
//!
//! The vehicle publishes its position and its *reported* velocity to the
//! network at every tick (`localization.report_velocity`: through the
//! water by default, DVL water track rotated to NED, so the current makes
//! dead reckoning drift by about current × age, DESIGN.md §7); the network
//! stamps both on every frame the vehicle sends. Between ticks the network
//! extrapolates the sender's position with that same velocity — off by at
//! most current × tick (2 mm at 0.1 m/s and 20 ms), negligible for the
//! propagation delay. Every `reports.period_s` each member also sends a
//! navigation report packet (leader → followers, followers → leader by
//! default) through the MAC.
//!
//! With `reports.jitter_s > 0` each report (the first too) leaves a
//! uniform random delay after its nominal time (each member's own stream), as unsynchronised
//! report clocks would.
//!
//! Hop records of the linear protocol carry no time stamp of their own:
//! the record of the far hop in the relay's aggregated CTS/ACK was made
//! when that hop sent its own CTS/ACK, exactly one slot earlier on the
//! protocol's fixed schedule (`s3 − s2 = T_CTS¹ + CML + turnaround`, see
//! `mac::linear`), so its stamp is taken as the relay's stamp minus that.
//!
//! # Topology follows the shape (interpretation of DESIGN.md §6)
//!
//! With `team.topology_follows_shape` and the `linear` MAC, every report
//! picks its relays by the shape: in line shape the relay candidates are
//! chosen by `net::topology::rank_relays` in `ForceLinear` mode from the
//! sender's neighbour table (the vehicle in between relays), in triangle
//! shape the report goes direct (the one-to-many topology: the same slotted
//! handshake with CML guards, without BTS frames). The MAC kind itself is
//! fixed for a run: swapping MAC state machines mid-exchange would need a
//! network hook that does not exist; per-packet relay choice realises the
//! linear ↔ one-to-many switch with the `linear` MAC. With any other MAC
//! the reports go direct.
//!
//! # Control law (per member i, every `team.control_period_s`)
//!
//! ```text
//! c_i, ċ_i   slot of i on the path of the virtual leader (shape offsets,
//!            moving linearly to the new shape's over transition_s)
//! Δξ_i       Σ_layers ∂P/∂p at p_i − c_i (region + inner regions)
//! Δσ_i       k_c / N Σ_j [(p_i − p̂_j) − (c_i − c_j)]   (virtual springs to
//!            the N neighbours it is coupled to (`team.coupling`) whose
//!            estimate is at most `coupling_max_age_s` old:
//!            the multibody coupling of paper §2.1; leader–follower by
//!            default, since a symmetric spring cancels a bias common to
//!            all estimates in the relative coordinates)
//! Δρ_i       Σ_j ∂Q/∂p(p_i − p̂_j) + Σ_obstacles ∂Q/∂p(p_i − o)
//! Δε_i       cap(α (Δξ_i + Δσ_i)) + cap(γ Δρ_i)   (each part capped at
//!            guidance.max_correction_mps, so the repulsion keeps its weight)
//! ṗ_ci       ċ_i − Δε_i
//! u_d, χ_d, θ_d   guidance::attitude_references(ṗ_ci, v̂_c); ψ_d = χ_d − β
//!            (sideslip β from the DVL, `team.sideslip_compensation`)
//!            → second-order reference filters (rates for the controller)
//! τ          FormationController (adaptive, RBF term switchable)
//! command    vehicle::allocate_in_current
//! ```
//!
//! p̂_j is the dead-reckoned estimate, plus the RBF network's predicted
//! error when `localization.rbf_compensation` is on. The current estimate
//! v̂_c is the vehicle's own (bottom track minus water track, low-passed) or
//! zero (`team.current_estimate`). The allocator works on the velocity
//! through the water, which the vehicle's DVL measures.
//!
//! # Localization learner (interpretation)
//!
//! One network per member, shared by all its neighbours (the current's
//! drift is the same for all of them). Every report fresher than the one
//! held gives one learning step with `dt = 1` (Γ of `localization.rbf`
//! read as a per-report step size) on the observed error and the features
//! of the estimate it corrects (`net::neighbors`). With
//! `localization.heading_frame_term` a second network of the same shape,
//! whose output is expressed in the receiver's heading frame, is fitted
//! jointly (one block after the other on each report) and added rotated to
//! NED. The networks learn whether or not compensation is on; only their
//! use differs. The estimate is `None` (unknown to the controller and the
//! metrics) once older than `localization.stale_after_s`.
//!
//! # Controller scaling (interpretation)
//!
//! `controller` is written for a reference vehicle whose effective inertia
//! per channel is `lambda_init[0]` (the REMUS 100 defaults). With
//! `team.scale_controller_to_model`, every gain, parameter, bound and RBF
//! gain of a channel is multiplied by the vehicle's own effective inertia
//! (`VehicleModel::mass_diagonal`: surge, pitch, yaw) over that reference,
//! so a heavier vehicle gets the same closed-loop bandwidth; the pitch
//! restoring parameter starts at the model's own `W · BG_z`.

mod metrics;

pub use crate::output::formation::{LocRow, TeamResults};

use nalgebra::Vector3;

use super::event::Event;
use super::network::{Heard, Network, Observation};
use crate::error::FieldError;
use crate::formation::collision::{obstacle_repulsion, vehicle_repulsion};
use crate::formation::controller::{AttitudeInputs, ControllerInputs, SurgeInputs};
use crate::formation::guidance::{attitude_references, body_x_axis, delta_epsilon, reference_velocity};
use crate::formation::shape::{lateral_clearance_m, offsets};
use crate::formation::{rot_z, wrap_angle_rad};
use crate::formation::{
    CollisionLayers, ControllerParams, FormationController, GuidanceParams, Obstacle, Path, ReferenceModel,
    ReferenceState, RegionParams, ShapeKind, ShapeSwitcher, SlotFrame, Topology,
};
use rand::RngExt;

use crate::kernel::{stream_rng, NodeId, Purpose, SimDuration, SimTime, StreamRng};
use crate::learning::rbf::LocalizationRbf;
use crate::mac::{Frame, FrameKind, HopInfo, MacKind};
use crate::net::neighbors::{NeighborTable, TableParams};
use crate::net::topology::{rank_relays, Candidate, TopologyConfig, TopologyMode};
use crate::scenario::{Coupling, CurrentEstimate, LocalizationSpec, ReportPattern, Scenario, ShapeSpec};
use crate::vehicle::dynamics::{current_in_body, Attitude};
use crate::vehicle::{allocate_in_current, ned_velocity_mps, Command, Current, VehicleModel, VehicleState};
use crate::Error;
use metrics::Metrics;

/// Entity bit of the report-jitter streams (`Purpose::Traffic`): the
/// vehicle index below it, so they never coincide with a network traffic
/// source's stream (entity = node id < 2¹⁶).
const REPORT_STREAM_ENTITY: u64 = 1 << 40;

/// A member's expectation of one neighbour's reports (module docs).
struct Expectation {
    /// The member expecting.
    owner: usize,
    /// The member reporting.
    from: usize,
    /// The slot whose deadline comes next.
    next: u64,
    /// Slots ≥ `next` of reports already decoded.
    got: std::collections::BTreeSet<u64>,
}

/// What the controller of one member did at its last step (for the time
/// series).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlRecord {
    /// Slot position, m (NED).
    pub slot_m: [f64; 3],
    /// Surge reference (filtered), m/s.
    pub u_d_mps: f64,
    /// Heading reference (filtered), rad.
    pub psi_d_rad: f64,
    /// Pitch reference (filtered), rad.
    pub theta_d_rad: f64,
    /// Surge force, pitch and yaw moments, N, N·m, N·m.
    pub tau: [f64; 3],
    /// ‖Δε‖, m/s.
    pub delta_epsilon_mps: f64,
}

/// Heading reference filter with rate feedforward (interpretation): the
/// critically damped second-order model `ẍ = ω² wrap(x_t − x) + 2ω (ẋ_t − ẋ)`
/// tracks a target turning at the path's yaw rate `ẋ_t` without the ramp
/// lag `2ẋ_t/ω` of the plain model (which would put every vehicle outside a
/// circle by a steady crab angle); `ẋ` is rate-limited.
#[derive(Clone, Copy, Debug)]
struct HeadingFilter {
    omega: f64,
    max_rate: f64,
    x: f64,
    v: f64,
}

impl HeadingFilter {
    fn step(&mut self, target: f64, target_rate: f64, dt: f64) -> (f64, f64, f64) {
        let w = self.omega;
        let a = w * w * wrap_angle_rad(target - self.x) + 2.0 * w * (target_rate - self.v);
        let v = (self.v + dt * a).clamp(-self.max_rate, self.max_rate);
        let a = (v - self.v) / dt;
        self.v = v;
        self.x = wrap_angle_rad(self.x + dt * v);
        (self.x, self.v, a)
    }
}

struct Agent {
    vehicle: usize,
    node: NodeId,
    table: NeighborTable,
    rbf: LocalizationRbf,
    rbf_heading: Option<LocalizationRbf>,
    ctrl: FormationController,
    psi_f: HeadingFilter,
    couples_to: Vec<usize>,
    theta_f: ReferenceModel,
    u_f: ReferenceModel,
    filters_ready: bool,
    current_est: Vector3<f64>,
    /// Nominal time of the next report (the jittered one is `report_at`).
    next_report: SimTime,
    report_at: SimTime,
    report_rng: StreamRng,
    report_to: Vec<usize>,
    tau: [f64; 3],
    last: ControlRecord,
}

/// Shape state shared by the team (every member computes the same).
struct ShapeState {
    current: ShapeKind,
    switcher: Option<ShapeSwitcher>,
    from: Vec<Vector3<f64>>,
    to: Vec<Vector3<f64>>,
    since_s: f64,
    next_check: SimTime,
    switches: u64,
}

/// The team: every formation member's agent and the shared plan.
pub struct Team {
    path: Path,
    speed: f64,
    s0: f64,
    slot_frame: SlotFrame,
    shape_spec: ShapeSpec,
    shape: ShapeState,
    members: Vec<usize>,
    member_of: Vec<Option<usize>>,
    regions: Vec<RegionParams>,
    collision: CollisionLayers,
    obstacle_layers: CollisionLayers,
    obstacles: Vec<Obstacle>,
    walls: Vec<Obstacle>,
    guidance: GuidanceParams,
    coupling: f64,
    coupling_max_age_s: f64,
    report_period: SimDuration,
    report_bits: u32,
    report_jitter_s: f64,
    follow_shape: bool,
    topology: TopologyConfig,
    mac_kind: MacKind,
    current_tc: Option<f64>,
    sideslip: bool,
    control_every: u64,
    control_dt_s: f64,
    loc: LocalizationSpec,
    hop_back: [SimDuration; 2],
    /// Report slot offset of each member (slot m at `phase + m · period`).
    phases: Vec<SimDuration>,
    /// Slot start to deadline: jitter plus grace.
    due_after: SimDuration,
    expectations: Vec<Expectation>,
    end: SimTime,
    agents: Vec<Agent>,
    metrics: Metrics,
    n_vehicles: usize,
}

/// The controller parameters of `base` scaled to `model` (module docs).
pub fn scaled_controller(base: &ControllerParams, model: &VehicleModel) -> ControllerParams {
    let m = model.mass_diagonal();
    let scale = |ch: &mut crate::formation::controller::ChannelParams, nominal: f64| -> f64 {
        let f = nominal / ch.lambda_init[0];
        ch.k_s *= f;
        ch.k_p *= f;
        for v in [&mut ch.lambda_init, &mut ch.lambda_min, &mut ch.lambda_max, &mut ch.adapt_gain] {
            v.iter_mut().for_each(|x| *x *= f);
        }
        ch.tau_max = ch.tau_max.map(|t| t * f);
        f
    };
    let mut p = base.clone();
    let fs = scale(&mut p.surge, m[0]);
    let fp = scale(&mut p.pitch, m[4]);
    let fy = scale(&mut p.yaw, m[5]);
    let hull = &model.params().hull;
    let restoring = model.weight_n() * (hull.cg_m[2] - hull.cb_m[2]);
    if restoring > 0.0 {
        let ch = &mut p.pitch;
        ch.lambda_init[3] = restoring;
        ch.lambda_min[3] = ch.lambda_min[3].min(0.25 * restoring);
        ch.lambda_max[3] = ch.lambda_max[3].max(4.0 * restoring);
    }
    p.rbf_network.gain = [p.rbf_network.gain[0] * fs, p.rbf_network.gain[1] * fp, p.rbf_network.gain[2] * fy];
    p
}

fn frame_bits(kind: FrameKind, hops: usize, data_bits: u32) -> u32 {
    let mut f = Frame::new(kind, 0, 1);
    f.data_bits = data_bits;
    f.hops = vec![HopInfo { node: 0, pos: [0.0; 3], vel: [0.0; 3] }; hops];
    f.bits()
}

/// A uniform delay in `[0, max_s)` (none, and no draw, for `max_s = 0`).
fn jitter(rng: &mut StreamRng, max_s: f64) -> SimDuration {
    if max_s > 0.0 {
        SimDuration::from_secs_f64(rng.random::<f64>() * max_s)
    } else {
        SimDuration::ZERO
    }
}

fn v3(a: [f32; 3]) -> Vector3<f64> {
    Vector3::new(a[0] as f64, a[1] as f64, a[2] as f64)
}

fn secs(t: SimTime) -> f64 {
    t.as_secs_f64()
}

/// Own state a member reads at a tick.
struct Own {
    p: Vector3<f64>,
    psi: f64,
    v_ground: Vector3<f64>,
    speed: f64,
}

fn own(state: &VehicleState) -> Own {
    let v = ned_velocity_mps(state);
    Own { p: state.position_m(), psi: state.eta[5], v_ground: v, speed: v.norm() }
}

/// [`own`] brought from the state's time `state_t` to `now` with its
/// ground velocity (a tick's state is at most one tick away).
fn own_at(state: &VehicleState, state_t: SimTime, now: SimTime) -> Own {
    let mut o = own(state);
    let dt = (now.as_nanos() as f64 - state_t.as_nanos() as f64) * 1e-9;
    o.p += o.v_ground * dt;
    o
}

impl Team {
    /// The team of `scn` (which must have one) over the fleet's models;
    /// silences nothing (faults are the fleet's).
    pub fn new(scn: &Scenario, models: &[VehicleModel], net: &mut Network) -> Result<Team, Error> {
        let spec = scn.team.as_ref().expect("team");
        let field = |e: FieldError, at: &str| Error::Input(format!("{at}: {e}"));
        let path = Path::new(&spec.path).map_err(|e| field(e, "team.path"))?;
        let members = scn.team_members();
        let n_vehicles = scn.vehicles.len();
        let mut member_of = vec![None; n_vehicles];
        for (k, &v) in members.iter().enumerate() {
            member_of[v] = Some(k);
        }
        let shape0 = spec.shape.initial;
        let o0 = offsets(shape0, members.len(), &shape_params(&spec.shape));
        let switcher = match &spec.shape.switching {
            Some(p) => Some(ShapeSwitcher::new(p.clone(), shape0, 0.0).map_err(|e| field(e, "team.shape.switching"))?),
            None => None,
        };
        let dt = SimDuration::from_secs_f64(scn.physics.dt_s);
        let control_every = (libm::round(spec.control_period_s / scn.physics.dt_s) as u64).max(1);
        let timing = net.timing().clone();
        let guard = timing.cml() + timing.turnaround;
        let hop_back = [
            timing.airtime(frame_bits(FrameKind::Cts, 1, 0)) + guard,
            timing.airtime(frame_bits(FrameKind::Ack, 1, 0)) + guard,
        ];
        let tparams = TableParams {
            stale_after_s: scn.localization.stale_after_s,
            rate_window_s: scn.localization.rate_window_s,
            loss_window_s: scn.localization.loss_window_s,
        };
        let n_nodes = net.node_count();
        let period = SimDuration::from_secs_f64(spec.reports.period_s);
        let mut agents = Vec::with_capacity(members.len());
        for (k, &v) in members.iter().enumerate() {
            let cp = if spec.scale_controller_to_model {
                scaled_controller(&scn.controller, &models[v])
            } else {
                scn.controller.clone()
            };
            let ctrl = FormationController::new(cp).map_err(|e| field(e, &format!("controller (vehicle {v})")))?;
            let rbf = LocalizationRbf::new(&scn.localization.rbf).map_err(|e| field(e, "localization.rbf"))?;
            let report_to = match spec.reports.pattern {
                ReportPattern::LeaderFollowers if k == 0 => (1..members.len()).collect(),
                ReportPattern::LeaderFollowers => vec![0],
                ReportPattern::AllPairs => (0..members.len()).filter(|&j| j != k).collect(),
            };
            // Members take turns: member k first reports at k·period/n.
            let mut report_rng = stream_rng(scn.seed, REPORT_STREAM_ENTITY | v as u64, Purpose::Traffic);
            let phase = SimDuration::from_nanos(period.as_nanos() * k as u64 / members.len() as u64);
            let f = &spec.filters;
            agents.push(Agent {
                vehicle: v,
                node: v as NodeId,
                table: NeighborTable::new(v as NodeId, n_nodes, tparams),
                rbf_heading: if scn.localization.heading_frame_term { Some(rbf.clone()) } else { None },
                rbf,
                ctrl,
                psi_f: HeadingFilter {
                    omega: f.heading_omega_rad_s,
                    max_rate: f.heading_max_rate_rad_s,
                    x: 0.0,
                    v: 0.0,
                },
                couples_to: match spec.coupling {
                    Coupling::Leader if k > 0 => vec![0],
                    Coupling::Predecessor if k > 0 => vec![k - 1],
                    Coupling::All => (0..members.len()).filter(|&j| j != k).collect(),
                    _ => Vec::new(),
                },
                theta_f: ReferenceModel::new(f.pitch_omega_rad_s, 1.0, 0.0, true, Some(f.pitch_max_rate_rad_s)),
                u_f: ReferenceModel::new(f.surge_omega_rad_s, 1.0, 0.0, false, None),
                filters_ready: false,
                current_est: Vector3::zeros(),
                next_report: SimTime::ZERO + phase,
                report_at: SimTime::ZERO + phase + jitter(&mut report_rng, spec.reports.jitter_s),
                report_rng,
                report_to,
                tau: [0.0; 3],
                last: ControlRecord::default(),
            });
        }
        let mut regions = vec![spec.region.clone()];
        regions.extend(spec.inner_regions.iter().cloned());
        let walls = spec.obstacles.iter().filter(|o| matches!(o, Obstacle::Wall { .. })).cloned().collect();
        let nodes: Vec<NodeId> = members.iter().map(|&v| v as NodeId).collect();
        net.observe_nodes(&nodes);
        let phases: Vec<SimDuration> = (0..members.len())
            .map(|k| SimDuration::from_nanos(period.as_nanos() * k as u64 / members.len() as u64))
            .collect();
        let grace = SimDuration::from_secs_f64(scn.localization.report_grace_s.unwrap_or(spec.reports.period_s));
        let due_after = SimDuration::from_secs_f64(spec.reports.jitter_s) + grace;
        let mut expectations = Vec::new();
        for (j, a) in agents.iter().enumerate() {
            for &owner in &a.report_to {
                expectations.push(Expectation { owner, from: j, next: 0, got: Default::default() });
            }
        }
        expectations.sort_by_key(|e| (e.owner, e.from));
        let end = SimTime::from_secs_f64(scn.duration_s);
        for (i, e) in expectations.iter().enumerate() {
            let due = SimTime::ZERO + phases[e.from] + due_after;
            if due <= end {
                net.queue.schedule(due, Event::ReportDue { expectation: i as u32 });
            }
        }
        let metrics = Metrics::new(
            members.len(),
            SimTime::from_secs_f64(spec.convergence_s),
            (libm::round(spec.metrics_every_s / scn.physics.dt_s) as u64).max(1),
            (libm::round(scn.localization.sample_s / scn.physics.dt_s) as u64).max(1),
            dt,
        );
        Ok(Team {
            path,
            speed: spec.leader_speed_mps,
            s0: spec.path_start_m,
            slot_frame: spec.slot_frame,
            shape_spec: spec.shape.clone(),
            shape: ShapeState {
                current: shape0,
                switcher,
                from: o0.clone(),
                to: o0,
                since_s: 0.0,
                next_check: SimTime::ZERO,
                switches: 0,
            },
            members,
            member_of,
            regions,
            collision: spec.collision.clone(),
            obstacle_layers: spec.obstacle_collision.clone().unwrap_or_else(|| spec.collision.clone()),
            obstacles: spec.obstacles.clone(),
            walls,
            guidance: spec.guidance.clone(),
            coupling: spec.coupling_gain_1ps,
            coupling_max_age_s: spec.coupling_max_age_s,
            report_period: period,
            report_bits: spec.reports.payload_bits,
            report_jitter_s: spec.reports.jitter_s,
            follow_shape: spec.topology_follows_shape,
            topology: scn.topology.clone(),
            mac_kind: scn.mac.kind,
            current_tc: match spec.current_estimate {
                CurrentEstimate::Unknown => None,
                CurrentEstimate::Own { time_constant_s } => Some(time_constant_s),
            },
            sideslip: spec.sideslip_compensation,
            control_every,
            control_dt_s: control_every as f64 * dt.as_secs_f64(),
            loc: scn.localization.clone(),
            hop_back,
            phases,
            due_after,
            expectations,
            end,
            agents,
            metrics,
            n_vehicles,
        })
    }

    /// Is vehicle `v` a member?
    pub fn is_member(&self, v: usize) -> bool {
        self.member_of.get(v).is_some_and(|m| m.is_some())
    }

    /// The current shape.
    pub fn shape(&self) -> ShapeKind {
        self.shape.current
    }

    /// Slot offsets of every member at `t_s` (moving to a new shape's).
    fn offset_at(&self, k: usize, t_s: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (a, b) = (self.shape.from[k], self.shape.to[k]);
        let tr = self.shape_spec.transition_s;
        if tr <= 0.0 || t_s - self.shape.since_s >= tr {
            return (b, Vector3::zeros());
        }
        let frac = ((t_s - self.shape.since_s) / tr).clamp(0.0, 1.0);
        (a + (b - a) * frac, (b - a) / tr)
    }

    /// The reference state of member k's slot at `t_s`.
    pub fn slot(&self, k: usize, t_s: f64) -> ReferenceState {
        let s = self.s0 + self.speed * t_s;
        let (o, rate) = self.offset_at(k, t_s);
        let mut r = self.path.slot_reference(s, self.speed, o, self.slot_frame);
        if rate != Vector3::zeros() {
            // The slot also moves with its offset: d c/d o · ȯ, by a central
            // difference over ±0.5 s of offset motion.
            let h = 0.5;
            let a = self.path.slot_reference(s, self.speed, o + rate * h, self.slot_frame).position_m;
            let b = self.path.slot_reference(s, self.speed, o - rate * h, self.slot_frame).position_m;
            r.velocity_mps += (a - b) / (2.0 * h);
        }
        r
    }

    /// The narrowest channel width across the path from the rearmost slot
    /// to `width_lookahead_m` ahead of the virtual leader, m (∞ in open
    /// water).
    fn width_ahead(&self, t_s: f64) -> f64 {
        if self.walls.is_empty() {
            return f64::INFINITY;
        }
        let s = self.s0 + self.speed * t_s;
        let n = self.members.len();
        let p = shape_params(&self.shape_spec);
        let rear = [ShapeKind::Line, ShapeKind::Triangle]
            .iter()
            .flat_map(|&k| offsets(k, n, &p))
            .map(|o| o.x)
            .fold(0.0, f64::min);
        let (lo, hi) = (s + rear, s + self.shape_spec.width_lookahead_m);
        let steps = (libm::ceil((hi - lo) / self.shape_spec.width_step_m) as usize).max(1);
        let mut w = f64::INFINITY;
        for i in 0..=steps {
            let pt = self.path.point(lo + (hi - lo) * i as f64 / steps as f64);
            let (port, stbd) = lateral_clearance_m(pt.position_m, pt.heading_rad, &self.walls);
            w = w.min(port.unwrap_or(f64::INFINITY) + stbd.unwrap_or(f64::INFINITY));
        }
        w
    }

    /// Shared shape update at `now` (called once per tick time, before any
    /// member's control); records a switch in the digest.
    pub fn update_shape(&mut self, now: SimTime, net: &mut Network) {
        if self.shape.switcher.is_none() || now < self.shape.next_check {
            return;
        }
        self.shape.next_check = now + SimDuration::from_secs_f64(self.shape_spec.check_every_s);
        let t = secs(now);
        let w = self.width_ahead(t);
        let next = self.shape.switcher.as_mut().expect("switcher").update(w, t);
        self.metrics.record_width(t, w, next);
        if next != self.shape.current {
            let n = self.members.len();
            let from: Vec<Vector3<f64>> = (0..n).map(|k| self.offset_at(k, t).0).collect();
            self.shape.from = from;
            self.shape.to = offsets(next, n, &shape_params(&self.shape_spec));
            self.shape.since_s = t;
            self.shape.current = next;
            self.shape.switches += 1;
            net.rec.shape_switch(now, next, w);
        }
    }

    /// An observation of the network at `now` (module docs). `states[v]`
    /// is vehicle v's last tick state and its time (`None` when gone).
    pub fn observe(&mut self, o: Observation, now: SimTime, states: &[Option<(&VehicleState, SimTime)>]) {
        match o {
            Observation::Decoded(h) => self.decoded(h, now, states),
            Observation::Lost { at, rx, src, .. } => {
                if let Some(k) = self.member_of.get(rx as usize).copied().flatten() {
                    self.agents[k].table.link_event(src, at, true);
                }
            }
            Observation::OwnPacket { at, node, dst, acked } => {
                if let Some(k) = self.member_of.get(node as usize).copied().flatten() {
                    self.agents[k].table.link_event(dst, at, !acked);
                }
            }
        }
    }

    /// The deadline of expectation `e`'s next report slot: a link event,
    /// arrived or missed; the next deadline goes on the queue.
    pub fn report_due(&mut self, net: &mut Network, now: SimTime, e: usize) {
        let Some(ex) = self.expectations.get_mut(e) else { return };
        let arrived = ex.got.remove(&ex.next);
        ex.next += 1;
        let next = ex.next;
        ex.got.retain(|&m| m >= next);
        let (owner, from) = (ex.owner, ex.from);
        let node = self.members[from] as NodeId;
        self.agents[owner].table.link_event(node, now, !arrived);
        let due = SimTime::ZERO + self.phases[from] + self.report_period * next + self.due_after;
        if due <= self.end {
            net.queue.schedule(due, Event::ReportDue { expectation: e as u32 });
        }
    }

    /// A frame decoded at a member: the reports it carries go to the
    /// member's table and learner, and a report of a neighbour to it is
    /// noted for its deadline.
    fn decoded(&mut self, h: Heard, now: SimTime, states: &[Option<(&VehicleState, SimTime)>]) {
        let Some(k) = self.member_of.get(h.rx as usize).copied().flatten() else { return };
        self.agents[k].table.link_event(h.src, h.at, false);
        if h.kind == FrameKind::Data && h.final_dst == h.rx && h.data_bits == self.report_bits {
            if let Some(j) = self.member_of.get(h.origin as usize).copied().flatten() {
                let from_phase = h.created_ns.checked_sub(self.phases[j].as_nanos());
                if let Some(dt) = from_phase {
                    let slot = dt / self.report_period.as_nanos().max(1);
                    if let Some(ex) = self.expectations.iter_mut().find(|e| e.owner == k && e.from == j) {
                        if slot >= ex.next {
                            ex.got.insert(slot);
                        }
                    }
                }
            }
        }
        if h.src as usize >= self.n_vehicles {
            return;
        }
        let Some((st, st_t)) = states[h.rx as usize] else { return };
        let me = own_at(st, st_t, now);
        let data = if h.kind == FrameKind::Data { self.report_bits } else { 0 };
        let bits = frame_bits(h.kind, h.hops.len(), data);
        let back = match h.kind {
            FrameKind::Cts => Some(self.hop_back[0]),
            FrameKind::Ack => Some(self.hop_back[1]),
            _ => None,
        };
        let comp = &mut self.agents[k];
        comp.table.count_bits(h.src, h.at, bits);
        let reports = reports_of(&h, back, self.n_vehicles);
        for (node, p, v, stamp) in reports {
            if let Some(fr) = comp.table.report(node, p, v, stamp, h.at, me.p, me.speed) {
                if let Some(e) = fr.observed_error_m {
                    match comp.rbf_heading.as_mut() {
                        None => {
                            comp.rbf.learn(&fr.features, e, 1.0);
                        }
                        Some(hb) => {
                            // Joint fit, one block at a time: the NED
                            // network on what the heading-frame one
                            // leaves, then the other way round.
                            let r = rot_z(me.psi);
                            let b = r * hb.correction_m(&fr.features);
                            comp.rbf.learn(&fr.features, e - b, 1.0);
                            let a = comp.rbf.correction_m(&fr.features);
                            hb.learn(&fr.features, r.transpose() * (e - a), 1.0);
                        }
                    }
                }
            }
        }
    }

    /// The estimate member `k` holds of node `j` at `now`: (used by the
    /// controller, raw dead reckoning); `None` when unknown or stale.
    fn estimate(&self, k: usize, j: NodeId, now: SimTime, me: &Own) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let a = &self.agents[k];
        if !a.table.is_fresh(j, now) {
            return None;
        }
        let raw = a.table.predict(j, now)?;
        if !self.loc.rbf_compensation {
            return Some((raw, raw));
        }
        let f = a.table.features(j, now, me.p, me.speed)?;
        let mut c = a.rbf.correction_m(&f);
        if let Some(hb) = &a.rbf_heading {
            c += rot_z(me.psi) * hb.correction_m(&f);
        }
        Some((raw + c, raw))
    }

    /// Relay candidates for a report from member k to member `dst`, on
    /// what k knows: the estimates in its neighbour table, its record of
    /// attempts through each relay, and the expected success of each hop
    /// at its estimated length (`net::topology::rank_relays`).
    fn relays_for(&self, net: &Network, k: usize, dst: usize, now: SimTime, me: &Own) -> Vec<NodeId> {
        if self.mac_kind != MacKind::Linear {
            return Vec::new();
        }
        let cfg = if self.follow_shape {
            if self.shape.current.topology() == Topology::OneToManyContending {
                return Vec::new();
            }
            TopologyConfig { mode: TopologyMode::ForceLinear, ..self.topology.clone() }
        } else {
            self.topology.clone()
        };
        let dnode = self.members[dst] as NodeId;
        let Some((dpos, _)) = self.estimate(k, dnode, now, me) else { return Vec::new() };
        let src = self.agents[k].node;
        let others: Vec<Candidate> = (0..self.members.len())
            .filter(|&j| j != k && j != dst)
            .filter_map(|j| {
                let n = self.members[j] as NodeId;
                let (delivered, failed) = net.relay_record(src, n);
                self.estimate(k, n, now, me).map(|(p, _)| Candidate { id: n, pos: [p.x, p.y, p.z], delivered, failed })
            })
            .collect();
        let bits = self.report_bits;
        rank_relays(&cfg, [me.p.x, me.p.y, me.p.z], [dpos.x, dpos.y, dpos.z], &others, |d| net.hop_success(d, bits))
    }

    /// Member vehicle `v`'s command at tick `k_tick` (`now`): sends its
    /// navigation reports when due, runs the controller every control
    /// period and allocates the held forces at the present speed.
    #[allow(clippy::too_many_arguments)]
    pub fn control(
        &mut self,
        net: &mut Network,
        now: SimTime,
        k_tick: u64,
        v: usize,
        state: &VehicleState,
        model: &VehicleModel,
        current: &Current,
    ) -> Command {
        let k = self.member_of[v].expect("member");
        let me = own(state);
        if now >= self.agents[k].report_at {
            let targets = self.agents[k].report_to.clone();
            for dst in targets {
                let relays = self.relays_for(net, k, dst, now, &me);
                let (src, dnode) = (self.agents[k].node, self.members[dst] as NodeId);
                net.generate_packet(now, src, dnode, self.report_bits, Some(relays));
            }
            let a = &mut self.agents[k];
            while a.next_report <= now {
                a.next_report += self.report_period;
            }
            a.report_at = a.next_report + jitter(&mut a.report_rng, self.report_jitter_s);
        }
        if k_tick % self.control_every == 0 {
            self.control_step(k, now, state, &me, current);
        }
        let t = self.agents[k].tau;
        allocate_in_current(model, state, current, t[0], t[1], t[2])
    }

    fn control_step(&mut self, k: usize, now: SimTime, state: &VehicleState, me: &Own, current: &Current) {
        let t = secs(now);
        let dt = self.control_dt_s;
        let slot = self.slot(k, t);
        let psi = state.eta[5];
        let theta = state.eta[4];
        let dp = me.p - slot.position_m;
        let dpsi = psi - slot.heading_rad;
        let mut xi: Vector3<f64> = self.regions.iter().map(|r| r.gradient(dp, dpsi).position).sum();
        let mut rho = Vector3::zeros();
        let mut spring = Vector3::zeros();
        let mut springs = 0usize;
        for j in 0..self.n_vehicles {
            if j == self.members[k] {
                continue;
            }
            let Some((pj, _)) = self.estimate(k, j as NodeId, now, me) else { continue };
            rho += vehicle_repulsion(&self.collision, me.p, pj);
            let young = self.agents[k].table.age_s(j as NodeId, now).is_some_and(|a| a <= self.coupling_max_age_s);
            let coupled =
                self.member_of[j].filter(|mj| young && self.coupling > 0.0 && self.agents[k].couples_to.contains(mj));
            if let Some(mj) = coupled {
                let cj = self.slot(mj, t).position_m;
                spring += (me.p - pj) - (slot.position_m - cj);
                springs += 1;
            }
        }
        if springs > 0 {
            xi += spring * (self.coupling / springs as f64);
        }
        for o in &self.obstacles {
            rho += obstacle_repulsion(&self.obstacle_layers, me.p, o);
        }
        // The formation terms and the collision terms are capped each on
        // its own (interpretation): a region pull that saturates the cap
        // must not scale the repulsion down.
        let de =
            delta_epsilon(&self.guidance, xi, Vector3::zeros()) + delta_epsilon(&self.guidance, Vector3::zeros(), rho);
        let v_ref = reference_velocity(slot.velocity_mps, de);
        let water_ned = me.v_ground - current.ned_velocity_mps();
        let agent = &mut self.agents[k];
        if let Some(tc) = self.current_tc {
            // Own estimate: bottom track minus water track, low-passed.
            let measured = me.v_ground - water_ned;
            agent.current_est += (measured - agent.current_est) * (dt / tc).min(1.0);
        }
        let refs = attitude_references(&self.guidance, v_ref, agent.current_est, psi, Some(slot.heading_rad));
        let nu_r = state.nu - current_in_body(&Attitude::of(&state.eta), current);
        let u_r = nu_r[0];
        if !agent.filters_ready {
            agent.psi_f.x = psi;
            agent.psi_f.v = state.nu[5];
            agent.theta_f.reset(theta);
            agent.u_f.reset(u_r);
            agent.filters_ready = true;
        }
        let beta = if self.sideslip && u_r > 0.1 { libm::atan2(nu_r[1], u_r) } else { 0.0 };
        let (psi_d, r_d, rdot_d) = agent.psi_f.step(wrap_angle_rad(refs.psi_d_rad - beta), slot.yaw_rate_rad_s, dt);
        let (theta_d, q_d, qdot_d) = agent.theta_f.step(refs.theta_d_rad, dt);
        let (u_d, udot_d, _) = agent.u_f.step(refs.u_d_mps, dt);
        let inputs = ControllerInputs {
            surge: SurgeInputs {
                u_mps: u_r,
                u_d_mps: u_d,
                u_d_dot_mps2: udot_d,
                delta_epsilon_mps: de.dot(&body_x_axis(psi, theta)),
            },
            pitch: AttitudeInputs {
                angle_rad: theta,
                rate_rad_s: state.nu[4],
                angle_d_rad: theta_d,
                rate_d_rad_s: q_d,
                accel_d_rad_s2: qdot_d,
            },
            yaw: AttitudeInputs {
                angle_rad: psi,
                rate_rad_s: state.nu[5],
                angle_d_rad: psi_d,
                rate_d_rad_s: r_d,
                accel_d_rad_s2: rdot_d,
            },
        };
        let out = agent.ctrl.step(&inputs, dt);
        agent.tau = [out.tau_surge_n, out.tau_pitch_nm, out.tau_yaw_nm];
        agent.last = ControlRecord {
            slot_m: slot.position_m.into(),
            u_d_mps: u_d,
            psi_d_rad: psi_d,
            theta_d_rad: theta_d,
            tau: agent.tau,
            delta_epsilon_mps: de.norm(),
        };
    }

    /// Region error of an offset `dp_m` from a slot, m (zero inside).
    pub fn region_error_m(&self, _v: usize, dp_m: Vector3<f64>) -> f64 {
        self.regions[0].region_error_m(dp_m)
    }

    /// The last control record of vehicle `v` (a member).
    pub fn record(&self, v: usize) -> Option<ControlRecord> {
        self.member_of.get(v).copied().flatten().map(|k| self.agents[k].last)
    }

    /// Metrics at tick `k_tick` (`now`), on every vehicle's state at `now`
    /// (`None`: gone). Returns the mean localization error of each
    /// vehicle's estimates when sampled this tick.
    pub fn sample(&mut self, now: SimTime, k_tick: u64, states: &[Option<&VehicleState>]) -> Option<Vec<f64>> {
        let t = secs(now);
        let pos: Vec<Option<Vector3<f64>>> = states.iter().map(|s| s.map(|s| s.position_m())).collect();
        if self.metrics.formation_due(k_tick) {
            let n = self.members.len();
            let slots: Vec<ReferenceState> = (0..n).map(|k| self.slot(k, t)).collect();
            let member_pos: Vec<Option<Vector3<f64>>> = self.members.iter().map(|&v| pos[v]).collect();
            let region_err: Vec<Option<f64>> = (0..n)
                .map(|k| member_pos[k].map(|p| self.regions[0].region_error_m(p - slots[k].position_m)))
                .collect();
            let obstacle_d = member_pos
                .iter()
                .flatten()
                .flat_map(|p| self.obstacles.iter().map(move |o| o.distance_m(*p)))
                .fold(f64::INFINITY, f64::min);
            let slot_pos: Vec<Vector3<f64>> = slots.iter().map(|s| s.position_m).collect();
            if !self.walls.is_empty() {
                let s_lead = self.s0 + self.speed * t;
                for (k, p) in member_pos.iter().enumerate() {
                    if let Some(p) = p {
                        let pr = self.path.nearest(*p, Some((s_lead + self.offset_at(k, t).0.x, 50.0)));
                        self.metrics.along_path[k].push((pr.s_m, pr.cross_track_m));
                    }
                }
            }
            self.metrics.formation(now, &member_pos, &slot_pos, &region_err, obstacle_d, self.shape.current);
        }
        if !self.metrics.localization_due(k_tick) {
            return None;
        }
        let mut per_vehicle = vec![f64::NAN; self.n_vehicles];
        for k in 0..self.agents.len() {
            let v = self.agents[k].vehicle;
            let Some(st) = states[v] else { continue };
            let me = own(st);
            let (mut sum, mut n) = (0.0, 0usize);
            for (j, truth) in pos.iter().enumerate() {
                if j == v {
                    continue;
                }
                let (Some(truth), Some((used, raw))) = (*truth, self.estimate(k, j as NodeId, now, &me)) else {
                    continue;
                };
                let age = self.agents[k].table.age_s(j as NodeId, now).unwrap_or(0.0);
                let loss_rate = self.agents[k].table.loss_rate(j as NodeId);
                let e = (used - truth).norm();
                self.metrics.localization(LocRow {
                    t_s: t,
                    vehicle: v,
                    neighbour: j,
                    estimate_m: used.into(),
                    truth_m: truth.into(),
                    error_m: e,
                    raw_error_m: (raw - truth).norm(),
                    age_s: age,
                    loss_rate,
                });
                sum += e;
                n += 1;
            }
            if n > 0 {
                per_vehicle[v] = sum / n as f64;
            }
        }
        self.metrics.close_localization_sample(t);
        Some(per_vehicle)
    }

    /// Everything the outputs need, at the end of the run.
    pub fn finish(self, names: &[String]) -> TeamResults {
        let path_pts = path_polyline(&self.path, self.s0, self.speed, self.metrics.last_t_s());
        let walls: Vec<Vec<(f64, f64)>> = self
            .walls
            .iter()
            .map(|w| match w {
                Obstacle::Wall { vertices_m } => vertices_m.iter().map(|v| (v[1], v[0])).collect(),
                Obstacle::Point { .. } => Vec::new(),
            })
            .collect();
        let member_names = self.members.iter().map(|&v| names[v].clone()).collect();
        let thresholds = self.shape_spec.switching.as_ref().map(|s| (s.to_line_width_m, s.to_triangle_width_m));
        let mut profile = (Vec::new(), Vec::new());
        if !self.walls.is_empty() {
            let end = self.s0 + self.speed * self.metrics.last_t_s();
            let (lo, hi) = (self.s0 - 40.0, end + 10.0);
            let n = (libm::ceil((hi - lo) / 2.0) as usize).clamp(2, 20_000);
            for i in 0..=n {
                let s = lo + (hi - lo) * i as f64 / n as f64;
                let pt = self.path.point(s);
                let (port, stbd) = lateral_clearance_m(pt.position_m, pt.heading_rad, &self.walls);
                profile.0.push((s, port.map_or(f64::NAN, |x| -x)));
                profile.1.push((s, stbd.unwrap_or(f64::NAN)));
            }
        }
        self.metrics.finish(
            member_names,
            self.collision.inner_radius_m(),
            if self.obstacles.is_empty() { None } else { Some(self.obstacle_layers.inner_radius_m()) },
            self.shape.switches,
            self.loc.rbf_compensation,
            self.loc.rbf.features.iter().map(|a| a.feature.name().to_string()).collect(),
            path_pts,
            walls,
            thresholds,
            profile,
        )
    }
}

/// The reports a decoded frame carries: its sender's (position, velocity,
/// send time), then every hop record of another vehicle (not the sender,
/// not the receiver) with its send time one slot before the frame's,
/// `back` = `T_CTS¹ + CML + turnaround` (or the ACK's) on the linear
/// protocol's schedule (module docs). Hop records are read only when
/// `back` is given (CTS and ACK).
pub fn reports_of(
    h: &Heard,
    back: Option<SimDuration>,
    n_vehicles: usize,
) -> Vec<(NodeId, Vector3<f64>, Vector3<f64>, SimTime)> {
    let mut out = vec![(h.src, v3(h.pos), v3(h.vel), SimTime::from_nanos(h.stamp_ns))];
    if let Some(back) = back {
        for hop in h.hops.iter().filter(|x| x.node != h.src && x.node != h.rx) {
            if (hop.node as usize) < n_vehicles && h.stamp_ns >= back.as_nanos() {
                let stamp = SimTime::from_nanos(h.stamp_ns - back.as_nanos());
                out.push((hop.node, v3(hop.pos), v3(hop.vel), stamp));
            }
        }
    }
    out
}

fn shape_params(s: &ShapeSpec) -> crate::formation::ShapeParams {
    crate::formation::ShapeParams { spacing_m: s.spacing_m, anchor: s.anchor }
}

/// The desired path as (east, north) points for the track plot: one
/// period of a periodic path, else from the rearmost start to where the
/// virtual leader ends.
fn path_polyline(path: &Path, s0: f64, speed: f64, t_end_s: f64) -> Vec<(f64, f64)> {
    let (lo, hi) = if path.is_periodic() {
        (0.0, path.length_m())
    } else {
        let end = s0 + speed * t_end_s;
        (s0.min(0.0) - 50.0, end.max(s0) + 10.0)
    };
    let n = (libm::ceil((hi - lo) / 2.0) as usize).clamp(2, 20_000);
    (0..=n)
        .map(|i| {
            let p = path.point(lo + (hi - lo) * i as f64 / n as f64).position_m;
            (p.y, p.x)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn heard(kind: FrameKind, hops: Vec<HopInfo>) -> Heard {
        Heard {
            at: SimTime::from_secs_f64(10.5),
            rx: 0,
            kind,
            src: 1,
            origin: 0,
            pos: [1.0, 2.0, 3.0],
            vel: [0.5, 0.0, 0.0],
            stamp_ns: 10_000_000_000,
            hops,
            final_dst: 0,
            data_bits: 0,
            created_ns: 0,
        }
    }

    /// The relay's aggregated CTS at the source: the relay's own record is
    /// the frame itself; the far hop's record is one slot older.
    #[test]
    fn hop_records_are_reports_one_slot_older() {
        let hops = vec![
            HopInfo { node: 1, pos: [1.0, 2.0, 3.0], vel: [0.5, 0.0, 0.0] },
            HopInfo { node: 2, pos: [9.0, 8.0, 7.0], vel: [0.0, 1.5, 0.0] },
        ];
        let back = SimDuration::from_nanos(364_062_500);
        let r = reports_of(&heard(FrameKind::Cts, hops.clone()), Some(back), 3);
        assert_eq!(r.len(), 2);
        assert_eq!(
            r[0],
            (1, Vector3::new(1.0, 2.0, 3.0), Vector3::new(0.5, 0.0, 0.0), SimTime::from_nanos(10_000_000_000))
        );
        assert_eq!(r[1].0, 2);
        assert_eq!(r[1].1, Vector3::new(9.0, 8.0, 7.0));
        assert_eq!(r[1].3, SimTime::from_nanos(10_000_000_000 - 364_062_500));
        // Without a schedule (not CTS/ACK), or naming a static node: the
        // sender only.
        assert_eq!(reports_of(&heard(FrameKind::Data, hops.clone()), None, 3).len(), 1);
        assert_eq!(reports_of(&heard(FrameKind::Cts, hops), Some(back), 2).len(), 1);
    }

    /// The slot of a heavier vehicle's controller scales with its inertia.
    #[test]
    fn controller_scales_with_inertia() {
        let remus: crate::vehicle::VehicleParams = ron::from_str(include_str!("../../../models/remus100.ron")).unwrap();
        let heavy: crate::vehicle::VehicleParams =
            ron::from_str(include_str!("../../../models/heavy_auv.ron")).unwrap();
        let base = ControllerParams::default();
        let r = scaled_controller(&base, &VehicleModel::new(&remus).unwrap());
        let h = scaled_controller(&base, &VehicleModel::new(&heavy).unwrap());
        let mr = VehicleModel::new(&remus).unwrap().mass_diagonal();
        let mh = VehicleModel::new(&heavy).unwrap().mass_diagonal();
        // The surge inertia estimate starts at the model's own.
        assert!((r.surge.lambda_init[0] - mr[0]).abs() < 1e-9);
        assert!((h.surge.lambda_init[0] - mh[0]).abs() < 1e-9);
        // Gains keep their ratio to inertia: same bandwidth.
        assert!((h.surge.k_s / h.surge.lambda_init[0] - r.surge.k_s / r.surge.lambda_init[0]).abs() < 1e-12);
        assert!((h.yaw.k_p / mh[5] - r.yaw.k_p / mr[5]).abs() < 1e-12);
        assert!(h.validate().is_ok() && r.validate().is_ok());
    }
}
