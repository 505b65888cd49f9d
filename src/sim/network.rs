//! The acoustic network on the event queue: transmissions, propagation to
//! every receiver in range, reception with interference, MAC state
//! machines, traffic sources, and the statistics of the summary.
//!
//! Choices (DESIGN.md §3, §4, where it leaves room):
//! - A node's position at an arbitrary instant is its last known state
//!   extrapolated with its velocity (static nodes: fixed).
//! - The audience of a frame is every other node whose solved propagation
//!   distance `c·τ` is within the modem's `max_range_m`; farther nodes are
//!   culled, except the addressed receiver, which records an
//!   `out_of_range` loss.
//! - Received power uses the same distance `c·τ`; the delay is rounded to
//!   the nanosecond once.
//! - Receive energy is charged for the airtime of every frame decoded at a
//!   node (SNR above the detection threshold, not lost to half-duplex),
//!   as ns-3's UAN energy model does; idle energy for the rest of the time
//!   not spent transmitting or receiving.
//! - Arrival starts are not events: the sender announces each arrival to
//!   the receiver's ledger, and the decision at arrival end sees every
//!   overlap (see `phy::reception`).

use crate::acoustic::propagation_delay_s;
use crate::kernel::{EventQueue, NodeId, Popped, SimDuration, SimTime, StreamRng};
use crate::mac::{
    Frame, FrameKind, Mac, MacAction, MacCtx, MacInput, MacTiming, Packet, PacketFate, TimerKind, TIMER_KINDS,
};
use crate::output::netseries::NetBin as Bin;
use crate::output::summary::{Drops, FrameBits, FramesByKind, Losses, NetworkSummary, Receptions};
use crate::phy::{decide, needs_draw, CollisionModel, LinkBudget, LossReason, ModemParams, RxOutcome, RxState};

use super::record::Recorder;
use crate::acoustic::ChannelModel;
use crate::net::grid::SpatialGrid;

use rand::RngExt;

/// One-shot events of the network.
#[derive(Debug, Clone)]
pub enum Event {
    /// A frame's arrival at `rx` ends: decide it.
    ArrivalEnd {
        /// Receiver.
        rx: NodeId,
        /// Transmission slot.
        tx: u32,
    },
    /// `node`'s transmission `tx` ends.
    TxEnd {
        /// Sender.
        node: NodeId,
        /// Transmission slot.
        tx: u32,
    },
    /// Traffic source `source` generates a packet.
    Traffic {
        /// Index into the sources.
        source: u32,
    },
    /// Something outside the network (vehicle tick, sampling): the owner
    /// of the queue handles it.
    External(u32),
}

/// How a traffic source draws its packets.
#[derive(Clone, Debug)]
pub enum Arrivals {
    /// Poisson with this rate, packets/s.
    Poisson(f64),
    /// Every `period` after a random phase.
    Periodic(SimDuration),
    /// A new packet whenever the previous is done.
    Saturated,
}

/// Where a source's packets go.
#[derive(Clone, Debug)]
pub enum DestRule {
    /// One node.
    Node(NodeId),
    /// Uniform among the other nodes.
    Random,
    /// Broadcast.
    Broadcast,
}

/// A traffic source at a node.
pub struct TrafficSource {
    /// The node.
    pub node: NodeId,
    /// Arrival process.
    pub arrivals: Arrivals,
    /// Destination rule.
    pub dest: DestRule,
    /// Payload, bits.
    pub payload_bits: u32,
    /// The source's own stream.
    pub rng: StreamRng,
}

/// Kinematic state of a node as the network sees it.
#[derive(Clone, Copy, Debug, Default)]
pub struct Kinematics {
    /// Position at `t_ref`, m (NED).
    pub pos: [f64; 3],
    /// Velocity, m/s (NED).
    pub vel: [f64; 3],
    /// Time of `pos`.
    pub t_ref: SimTime,
}

impl Kinematics {
    /// Extrapolated position at `t`.
    pub fn pos_at(&self, t: SimTime) -> [f64; 3] {
        if self.vel == [0.0; 3] {
            return self.pos;
        }
        let dt = t.as_nanos() as f64 * 1e-9 - self.t_ref.as_nanos() as f64 * 1e-9;
        [self.pos[0] + self.vel[0] * dt, self.pos[1] + self.vel[1] * dt, self.pos[2] + self.vel[2] * dt]
    }
}

struct NetNode {
    kin: Kinematics,
    rx: RxState,
    mac: Box<dyn Mac>,
    mac_rng: StreamRng,
    decode_rng: StreamRng,
    tx_until: SimTime,
    tx_energy_j: f64,
    tx_time: SimDuration,
    /// Time spent decoding detected frames (receive energy is charged for it).
    rx_time: SimDuration,
    /// (final destination, seq) of the last DATA this node originated.
    last_data: Option<u64>,
}

struct TxSlot {
    frame: Frame,
    uid: u64,
    bits: u32,
    /// Arrivals still to end, plus one for the sender's own TxEnd.
    pending: u32,
}

/// Counters behind [`NetworkSummary`].
#[derive(Default)]
struct Stats {
    frames: FramesByKind,
    frames_sent: u64,
    generated: u64,
    generated_airtime: SimDuration,
    data_sent: u64,
    delivered: u64,
    delivered_bits: u64,
    delivered_airtime: SimDuration,
    latency_sum_s: f64,
    losses: [u64; 5],
    drops: Drops,
    audience: u64,
    received: u64,
    in_flight: u64,
}

/// Static description the network is built from.
pub struct NetworkSetup<'a> {
    /// Modem of every node.
    pub modem: &'a ModemParams,
    /// Channel.
    pub channel: &'a ChannelModel,
    /// Collision model.
    pub collision: CollisionModel,
    /// Initial kinematics per node.
    pub nodes: Vec<Kinematics>,
    /// MAC per node.
    pub macs: Vec<Box<dyn Mac>>,
    /// Backoff stream per node.
    pub mac_rngs: Vec<StreamRng>,
    /// Decode stream per node.
    pub decode_rngs: Vec<StreamRng>,
    /// Traffic sources.
    pub sources: Vec<TrafficSource>,
    /// Start of traffic.
    pub traffic_start: SimTime,
    /// Width of a time bin.
    pub bin: SimDuration,
    /// End of the run.
    pub end: SimTime,
    /// Use the spatial grid even for small populations (tests).
    pub force_grid: bool,
}

/// The network and its event queue.
pub struct Network {
    /// The queue (shared with the owner for external events).
    pub queue: EventQueue<Event, u64>,
    nodes: Vec<NetNode>,
    txs: Vec<Option<TxSlot>>,
    free: Vec<u32>,
    next_uid: u64,
    next_packet: u64,
    timing: MacTiming,
    budget: LinkBudget,
    channel: ChannelModel,
    carrier_khz: f64,
    max_range_m: f64,
    power_levels_w: Vec<f64>,
    rx_power_w: f64,
    idle_power_w: f64,
    collision: CollisionModel,
    sources: Vec<TrafficSource>,
    saturated_of_node: Vec<Option<u32>>,
    data_header_bits: u32,
    stats: Stats,
    bins: Vec<Bin>,
    bin: SimDuration,
    end: SimTime,
    /// Digest and trace.
    pub rec: Recorder,
    error: Option<String>,
    /// Receiver culling for large populations (`None`: visit everyone).
    grid: Option<SpatialGrid>,
    candidates: Vec<NodeId>,
    /// Per ordered pair (a·n + b): last distance and its gain.
    gain_cache: Vec<(f64, f64)>,
}

/// Populations up to this size cache pair gains (n² entries).
const GAIN_CACHE_MAX_NODES: usize = 1024;

/// Populations above this use the spatial grid to cull receivers.
pub const GRID_MIN_NODES: usize = 48;

/// Slack added to the range for the grid's cell width, m: covers motion
/// between position updates and during a propagation delay.
const GRID_SLACK_M: f64 = 200.0;

impl Network {
    /// Build the network; schedules the first packet of every source.
    pub fn new(setup: NetworkSetup, rec: Recorder) -> Network {
        let c = setup.channel.sound_speed_mps();
        let timing = MacTiming::new(setup.modem.bit_rate_bps, setup.modem.max_range_m, c, setup.modem.turnaround_s);
        let budget = LinkBudget::new(setup.modem, setup.channel);
        let n = setup.nodes.len();
        let mut nodes = Vec::with_capacity(n);
        for ((kin, mac), (mac_rng, decode_rng)) in
            setup.nodes.into_iter().zip(setup.macs).zip(setup.mac_rngs.into_iter().zip(setup.decode_rngs))
        {
            nodes.push(NetNode {
                kin,
                rx: RxState::default(),
                mac,
                mac_rng,
                decode_rng,
                tx_until: SimTime::ZERO,
                tx_energy_j: 0.0,
                tx_time: SimDuration::ZERO,
                rx_time: SimDuration::ZERO,
                last_data: None,
            });
        }
        let nbins = (setup.end.as_nanos() / setup.bin.as_nanos().max(1) + 1) as usize;
        let mut saturated_of_node = vec![None; n];
        for (i, s) in setup.sources.iter().enumerate() {
            if matches!(s.arrivals, Arrivals::Saturated) {
                saturated_of_node[s.node as usize] = Some(i as u32);
            }
        }
        let mut net = Network {
            queue: EventQueue::with_capacity(1024),
            nodes,
            txs: Vec::new(),
            free: Vec::new(),
            next_uid: 0,
            next_packet: 0,
            timing,
            budget,
            channel: setup.channel.clone(),
            carrier_khz: setup.modem.carrier_khz,
            max_range_m: setup.modem.max_range_m,
            power_levels_w: setup.modem.power_levels_w.clone(),
            rx_power_w: setup.modem.rx_power_w,
            idle_power_w: setup.modem.idle_power_w,
            collision: setup.collision,
            sources: setup.sources,
            saturated_of_node,
            data_header_bits: Frame::new(FrameKind::Data, 0, 1).header_bits(),
            stats: Stats::default(),
            bins: vec![Bin::default(); nbins],
            bin: setup.bin,
            end: setup.end,
            rec,
            error: None,
            grid: None,
            candidates: Vec::new(),
            gain_cache: if n <= GAIN_CACHE_MAX_NODES { vec![(f64::NAN, 0.0); n * n] } else { Vec::new() },
        };
        if n > GRID_MIN_NODES || setup.force_grid {
            let pos: Vec<[f64; 3]> = net.nodes.iter().map(|x| x.kin.pos).collect();
            net.grid = Some(SpatialGrid::new(setup.modem.max_range_m + GRID_SLACK_M, &pos));
        }
        for i in 0..net.sources.len() {
            let first = match net.sources[i].arrivals.clone() {
                Arrivals::Poisson(rate) => setup.traffic_start + exp_interval(&mut net.sources[i].rng, rate),
                Arrivals::Periodic(p) => {
                    let phase = (net.sources[i].rng.random::<f64>() * p.as_nanos() as f64) as u64;
                    setup.traffic_start + SimDuration::from_nanos(phase)
                }
                Arrivals::Saturated => setup.traffic_start,
            };
            net.queue.schedule(first, Event::Traffic { source: i as u32 });
        }
        net
    }

    /// MAC timing of the run.
    pub fn timing(&self) -> &MacTiming {
        &self.timing
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Update what the network knows of node `n`'s motion (vehicle ticks).
    pub fn set_kinematics(&mut self, n: NodeId, kin: Kinematics) {
        self.nodes[n as usize].kin = kin;
        if let Some(g) = self.grid.as_mut() {
            g.update(n, kin.pos);
        }
    }

    /// The first internal error, if any (a MAC asked for the impossible).
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    fn bin_of(&mut self, t: SimTime) -> &mut Bin {
        let i = (t.as_nanos() / self.bin.as_nanos().max(1)) as usize;
        let last = self.bins.len() - 1;
        &mut self.bins[i.min(last)]
    }

    /// Handle one network event at `now`.
    pub fn handle_event(&mut self, now: SimTime, ev: Event) {
        match ev {
            Event::ArrivalEnd { rx, tx } => self.arrival_end(now, rx, tx),
            Event::TxEnd { node, tx } => {
                self.release(tx);
                self.mac_input(now, node, MacInput::TxDone);
            }
            Event::Traffic { source } => self.traffic(now, source),
            Event::External(_) => {}
        }
    }

    /// Handle a fired timer key.
    pub fn handle_timer(&mut self, now: SimTime, key: u64) {
        let node = (key / TIMER_KINDS) as NodeId;
        let kind = timer_kind((key % TIMER_KINDS) as u8);
        self.mac_input(now, node, MacInput::Timer(kind));
    }

    fn release(&mut self, tx: u32) {
        let slot = self.txs[tx as usize].as_mut().expect("live tx");
        slot.pending -= 1;
        if slot.pending == 0 {
            self.txs[tx as usize] = None;
            self.free.push(tx);
        }
    }

    fn arrival_end(&mut self, now: SimTime, rx: NodeId, tx: u32) {
        self.stats.in_flight -= 1;
        let node = &mut self.nodes[rx as usize];
        let rec = node.rx.finish(tx as u64, now).expect("arrival announced");
        let slot = self.txs[tx as usize].as_ref().expect("live tx");
        let bits = slot.bits;
        if !rec.half_duplex && rec.signal >= self.budget.detect_snr * self.budget.noise_power {
            node.rx_time += rec.end - rec.start;
        }
        let u = if needs_draw(&rec, &self.budget) { node.decode_rng.random::<f64>() } else { 0.0 };
        let outcome = decide(&rec, &self.budget, self.collision, bits, u);
        self.rec.rx(now, rx, slot.uid, &slot.frame, bits, outcome);
        match outcome {
            RxOutcome::Received => {
                self.stats.received += 1;
                self.bin_of(now).received += 1;
                // The frame is borrowed from its slot, not cloned.
                let frame = &self.txs[tx as usize].as_ref().expect("live tx").frame;
                let out = call_mac(&mut self.nodes[rx as usize], &self.timing, now, rx, MacInput::Received(frame));
                self.apply_all(now, rx, out);
            }
            RxOutcome::Lost(r) => {
                self.stats.losses[r.index()] += 1;
                self.bin_of(now).lost[r.index()] += 1;
            }
        }
        self.release(tx);
    }

    fn traffic(&mut self, now: SimTime, source: u32) {
        let n_nodes = self.nodes.len() as u32;
        let s = &mut self.sources[source as usize];
        let dst = match s.dest {
            DestRule::Node(d) => d,
            DestRule::Broadcast => crate::mac::BROADCAST,
            DestRule::Random => {
                let k = s.rng.random_range(0..n_nodes - 1);
                if k >= s.node {
                    k + 1
                } else {
                    k
                }
            }
        };
        let (node, bits) = (s.node, s.payload_bits);
        let next = match s.arrivals {
            Arrivals::Poisson(rate) => Some(now + exp_interval(&mut s.rng, rate)),
            Arrivals::Periodic(p) => Some(now + p),
            Arrivals::Saturated => None,
        };
        if let Some(t) = next {
            if t <= self.end {
                self.queue.schedule(t, Event::Traffic { source });
            }
        }
        let uid = self.next_packet;
        self.next_packet += 1;
        self.stats.generated += 1;
        self.stats.generated_airtime += self.timing.airtime(self.data_header_bits + bits);
        self.bin_of(now).generated += 1;
        self.rec.generate(now, node, uid, dst, bits);
        let p = Packet { uid, origin: node, dst, created: now, payload_bits: bits, relays: Vec::new() };
        self.mac_input(now, node, MacInput::Packet(p));
    }

    /// Feed `input` to node `n`'s MAC and carry out its actions.
    pub fn mac_input(&mut self, now: SimTime, n: NodeId, input: MacInput) {
        let out = call_mac(&mut self.nodes[n as usize], &self.timing, now, n, input);
        self.apply_all(now, n, out);
    }

    fn apply_all(&mut self, now: SimTime, n: NodeId, out: Vec<MacAction>) {
        for a in out {
            self.apply(now, n, a);
        }
    }

    fn apply(&mut self, now: SimTime, n: NodeId, action: MacAction) {
        match action {
            MacAction::Transmit(f) => self.transmit(now, n, f),
            MacAction::SetTimer(kind, at) => {
                if at < now {
                    self.fail(format!("node {n} set timer {kind:?} in the past at t = {now} s"));
                    return;
                }
                self.queue.set_timer(n as u64 * TIMER_KINDS + kind as u64, at);
            }
            MacAction::CancelTimer(kind) => {
                self.queue.cancel_timer(&(n as u64 * TIMER_KINDS + kind as u64));
            }
            MacAction::Deliver { origin, seq, created, payload_bits } => {
                let lat = now.saturating_since(created);
                self.stats.delivered += 1;
                self.stats.delivered_bits += payload_bits as u64;
                self.stats.delivered_airtime += self.timing.airtime(self.data_header_bits + payload_bits);
                self.stats.latency_sum_s += lat.as_secs_f64();
                let b = self.bin_of(now);
                b.delivered += 1;
                b.delivered_bits += payload_bits as u64;
                self.rec.deliver(now, n, origin, seq, payload_bits, lat);
            }
            MacAction::Done { uid, fate } => {
                match fate {
                    PacketFate::Dropped(crate::mac::DropReason::RetryLimit) => self.stats.drops.retry_limit += 1,
                    PacketFate::Dropped(crate::mac::DropReason::QueueFull) => self.stats.drops.queue_full += 1,
                    PacketFate::Dropped(crate::mac::DropReason::Silenced) => self.stats.drops.silenced += 1,
                    _ => {}
                }
                self.rec.done(now, n, uid, fate);
                if let Some(src) = self.saturated_of_node[n as usize] {
                    if now < self.end {
                        self.queue.schedule(now, Event::Traffic { source: src });
                    }
                }
            }
        }
    }

    /// Linear channel gain `10^(−loss/10)` over `d` metres from `a` to `b`,
    /// cached per pair while the distance stays bit-identical (static nodes).
    fn gain(&mut self, a: NodeId, b: NodeId, d: f64) -> f64 {
        let n = self.nodes.len();
        let compute = |d: f64| crate::acoustic::from_db(-self.channel.path_loss_db(d, self.carrier_khz));
        if self.gain_cache.is_empty() {
            return compute(d);
        }
        let i = a as usize * n + b as usize;
        let (cd, cg) = self.gain_cache[i];
        if cd.to_bits() == d.to_bits() {
            return cg;
        }
        let g = compute(d);
        self.gain_cache[i] = (d, g);
        g
    }

    fn fail(&mut self, msg: String) {
        if self.error.is_none() {
            self.error = Some(msg);
        }
    }

    fn transmit(&mut self, now: SimTime, n: NodeId, mut f: Frame) {
        if self.nodes[n as usize].tx_until > now {
            self.fail(format!("node {n}'s MAC transmitted while its modem was busy at t = {now} s"));
            return;
        }
        let kin = self.nodes[n as usize].kin;
        let p_s = kin.pos_at(now);
        f.src = n;
        f.stamp_ns = now.as_nanos();
        f.pos = [p_s[0] as f32, p_s[1] as f32, p_s[2] as f32];
        f.vel = [kin.vel[0] as f32, kin.vel[1] as f32, kin.vel[2] as f32];
        let bits = f.bits();
        let airtime = self.timing.airtime(bits);
        let level = self.power_levels_w.len() - 1;
        let uid = self.next_uid;
        self.next_uid += 1;
        self.rec.tx(now, n, uid, &f, bits, level);
        match f.kind {
            FrameKind::Rts => self.stats.frames.rts += 1,
            FrameKind::Cts => self.stats.frames.cts += 1,
            FrameKind::Data => {
                self.stats.frames.data += 1;
                // Count each packet once, not its retransmissions.
                let key = Some(((f.final_dst as u64) << 16) | f.seq as u64);
                if f.origin == n && self.nodes[n as usize].last_data != key {
                    self.nodes[n as usize].last_data = key;
                    self.stats.data_sent += 1;
                }
            }
            FrameKind::Ack => self.stats.frames.ack += 1,
            FrameKind::Bts => self.stats.frames.bts += 1,
        }
        self.stats.frames_sent += 1;
        self.bin_of(now).frames_sent += 1;
        {
            let node = &mut self.nodes[n as usize];
            node.tx_until = now + airtime;
            node.tx_time += airtime;
            node.tx_energy_j += self.power_levels_w[level] * airtime.as_secs_f64();
            node.rx.transmit(now, now + airtime);
        }
        let slot_id = match self.free.pop() {
            Some(i) => i,
            None => {
                self.txs.push(None);
                (self.txs.len() - 1) as u32
            }
        };
        let c = self.timing.sound_speed_mps;
        let mut pending = 1u32;
        let dst = f.dst;
        let mut dst_reached = false;
        let mut cands = std::mem::take(&mut self.candidates);
        match &self.grid {
            Some(g) => g.candidates(p_s, &mut cands),
            None => {
                cands.clear();
                cands.extend(0..self.nodes.len() as NodeId);
            }
        }
        for &r in &cands {
            if r == n {
                continue;
            }
            let rk = self.nodes[r as usize].kin;
            let tau = if rk.vel == [0.0; 3] {
                // A static receiver: the fixed point is reached at once.
                distance(p_s, rk.pos) / c
            } else {
                propagation_delay_s(p_s, |t| rk.pos_at(now + SimDuration::from_secs_f64(t)), c)
            };
            let d = c * tau;
            if d > self.max_range_m {
                continue;
            }
            dst_reached |= r == dst;
            let gain = self.gain(n, r, d);
            let signal = self.budget.rx_power_gain(level, gain);
            let start = now + SimDuration::from_secs_f64(tau);
            self.nodes[r as usize].rx.announce(slot_id as u64, signal, start, start + airtime);
            self.queue.schedule(start + airtime, Event::ArrivalEnd { rx: r, tx: slot_id });
            self.stats.audience += 1;
            self.stats.in_flight += 1;
            pending += 1;
        }
        self.candidates = cands;
        if !dst_reached && dst != n && (dst as usize) < self.nodes.len() {
            // The addressed receiver is beyond range: its loss is recorded.
            self.stats.audience += 1;
            self.stats.losses[LossReason::OutOfRange.index()] += 1;
            self.bin_of(now).lost[LossReason::OutOfRange.index()] += 1;
            self.rec.rx(now, dst, uid, &f, bits, RxOutcome::Lost(LossReason::OutOfRange));
        }
        self.txs[slot_id as usize] = Some(TxSlot { frame: f, uid, bits, pending });
        self.queue.schedule(now + airtime, Event::TxEnd { node: n, tx: slot_id });
    }

    /// Frame sizes of this run's frame types with `payload_bits` of data.
    pub fn frame_bits(payload_bits: u32) -> FrameBits {
        let mut d = Frame::new(FrameKind::Data, 0, 1);
        d.data_bits = payload_bits;
        FrameBits {
            rts: Frame::new(FrameKind::Rts, 0, 1).bits(),
            cts: Frame::new(FrameKind::Cts, 0, 1).bits(),
            data: d.bits(),
            ack: Frame::new(FrameKind::Ack, 0, 1).bits(),
            bts: Frame::new(FrameKind::Bts, 0, 1).bits(),
        }
    }

    /// The time series bins.
    pub fn bins(&self) -> &[Bin] {
        &self.bins
    }

    /// The network part of the summary at simulated time `t_end`.
    pub fn summary(&self, t_end: SimTime, mac: &str, payload_bits: u32) -> NetworkSummary {
        let s = &self.stats;
        let secs = t_end.as_secs_f64().max(1e-12);
        let tx_j: f64 = self.nodes.iter().map(|n| n.tx_energy_j).sum();
        let mut rx_time = 0.0;
        let mut idle_j = 0.0;
        for n in &self.nodes {
            let r = n.rx_time.as_secs_f64().min(secs);
            rx_time += r;
            idle_j += self.idle_power_w * (secs - r - n.tx_time.as_secs_f64()).max(0.0);
        }
        let rx_j = self.rx_power_w * rx_time;
        let energy = tx_j + rx_j + idle_j;
        let lost: u64 = s.losses.iter().sum();
        let l = |r: LossReason| s.losses[r.index()];
        NetworkSummary {
            mac: mac.to_string(),
            frames_sent: s.frames_sent,
            frames_by_kind: s.frames.clone(),
            packets_generated: s.generated,
            data_sent: s.data_sent,
            data_delivered: s.delivered,
            delivery_ratio: if s.generated > 0 { s.delivered as f64 / s.generated as f64 } else { 0.0 },
            throughput_bps: s.delivered_bits as f64 / secs,
            normalized_throughput: s.delivered_airtime.as_secs_f64() / secs,
            offered_load: s.generated_airtime.as_secs_f64() / secs,
            mean_latency_s: if s.delivered > 0 { s.latency_sum_s / s.delivered as f64 } else { 0.0 },
            energy_j: energy,
            energy_tx_j: tx_j,
            energy_rx_j: rx_j,
            energy_idle_j: idle_j,
            energy_per_bit_j: if s.delivered_bits > 0 { energy / s.delivered_bits as f64 } else { 0.0 },
            losses: Losses {
                below_threshold: l(LossReason::BelowThreshold),
                collision: l(LossReason::Collision),
                half_duplex: l(LossReason::HalfDuplex),
                bit_errors: l(LossReason::BitErrors),
                out_of_range: l(LossReason::OutOfRange),
            },
            drops: s.drops.clone(),
            receptions: Receptions { audience: s.audience, received: s.received, lost, pending: s.in_flight },
            frame_bits: Self::frame_bits(payload_bits),
        }
    }

    /// Run the queue until `end` (inclusive) or an error; external events
    /// go to `external`, and `progress` sees the clock every 4096 events.
    pub fn run_until(
        &mut self,
        end: SimTime,
        mut external: impl FnMut(&mut Network, SimTime, u32),
        progress: &mut dyn FnMut(SimTime),
    ) -> SimTime {
        let mut now = SimTime::ZERO;
        while let Some(t) = self.queue.peek_time() {
            if t > end || self.error.is_some() {
                break;
            }
            let (t, item) = self.queue.pop().expect("peeked");
            now = t;
            if self.queue.popped() % 4096 == 0 {
                progress(t);
            }
            match item {
                Popped::Event(Event::External(k)) => external(self, t, k),
                Popped::Event(e) => self.handle_event(t, e),
                Popped::Timer(key) => self.handle_timer(t, key),
            }
        }
        now
    }
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Feed one input to a node's MAC and collect its actions.
fn call_mac(node: &mut NetNode, timing: &MacTiming, now: SimTime, n: NodeId, input: MacInput) -> Vec<MacAction> {
    let mut out = Vec::new();
    let kin = node.kin;
    let ctx = MacCtx { now, me: n, pos: kin.pos_at(now), vel: kin.vel, timing };
    node.mac.handle(&ctx, input, &mut node.mac_rng, &mut out);
    out
}

fn exp_interval(rng: &mut StreamRng, rate_hz: f64) -> SimDuration {
    let u: f64 = rng.random::<f64>();
    SimDuration::from_secs_f64(-libm::log1p(-u) / rate_hz)
}

fn timer_kind(k: u8) -> TimerKind {
    match k {
        0 => TimerKind::Backoff,
        1 => TimerKind::CtsTimeout,
        2 => TimerKind::AckTimeout,
        3 => TimerKind::DataTimeout,
        4 => TimerKind::SendAt,
        5 => TimerKind::DeferEnd,
        6 => TimerKind::RelayTimeout,
        _ => TimerKind::SendAt2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{stream_rng, Purpose};
    use crate::mac::{MacConfig, MacKind};
    use std::sync::{Arc, Mutex};

    struct Shared(Arc<Mutex<Vec<u8>>>);
    impl std::io::Write for Shared {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    fn modem() -> ModemParams {
        ModemParams {
            name: "t".into(),
            bit_rate_bps: 1000.0,
            carrier_khz: 20.0,
            bandwidth_hz: 1000.0,
            modulation: crate::acoustic::Modulation::Bpsk,
            power_levels_w: vec![100.0],
            efficiency: 0.5,
            directivity_db: 0.0,
            rx_power_w: 1.0,
            idle_power_w: 0.0,
            detection_threshold_db: 0.0,
            max_range_m: 5000.0,
            turnaround_s: 0.0,
        }
    }

    /// A frame from a static sender reaches a receiver moving away at
    /// 2 m/s after τ = d₀ / (c − v): the delay runs to the receiver's
    /// position at arrival, not at transmission.
    #[test]
    fn delay_runs_to_the_receivers_position_at_arrival() {
        let modem = modem();
        let channel = ChannelModel::default();
        let cfg = MacConfig {
            kind: MacKind::Aloha,
            ack: false,
            retry_limit: 0,
            backoff_max_s: 1.0,
            cw_min_slots: 2,
            cw_max_slots: 8,
            queue_limit: 4,
        };
        let nodes = vec![
            Kinematics { pos: [0.0, 0.0, 10.0], vel: [0.0; 3], t_ref: SimTime::ZERO },
            Kinematics { pos: [1500.0, 0.0, 10.0], vel: [2.0, 0.0, 0.0], t_ref: SimTime::ZERO },
        ];
        let setup = NetworkSetup {
            modem: &modem,
            channel: &channel,
            collision: CollisionModel::Sinr,
            nodes,
            macs: (0..2).map(|i| crate::mac::build(&cfg, i)).collect(),
            mac_rngs: (0..2).map(|i| stream_rng(1, i, Purpose::MacBackoff)).collect(),
            decode_rngs: (0..2).map(|i| stream_rng(1, i, Purpose::Decode)).collect(),
            sources: vec![],
            traffic_start: SimTime::ZERO,
            bin: SimDuration::from_secs_f64(1.0),
            end: SimTime::from_secs_f64(10.0),
            force_grid: false,
        };
        let buf = Arc::new(Mutex::new(Vec::new()));
        let mut net = Network::new(setup, Recorder::new(Some(Box::new(Shared(buf.clone())))));
        let p = Packet { uid: 0, origin: 0, dst: 1, created: SimTime::ZERO, payload_bits: 1000, relays: vec![] };
        net.mac_input(SimTime::ZERO, 0, MacInput::Packet(p));
        net.run_until(SimTime::from_secs_f64(10.0), |_, _, _| {}, &mut |_| {});
        net.rec.finish().unwrap();
        let text = String::from_utf8(buf.lock().unwrap().clone()).unwrap();
        let rx = text.lines().find(|l| l.starts_with("r ") && l.contains(" MAC ")).expect("received");
        let t: f64 = rx.split_whitespace().nth(1).unwrap().parse().unwrap();
        let bits = {
            let mut f = Frame::new(FrameKind::Data, 0, 1);
            f.data_bits = 1000;
            f.bits()
        };
        let tau = 1500.0 / (1500.0 - 2.0);
        let expect =
            SimDuration::from_secs_f64(tau).as_nanos() + SimDuration::from_secs_f64(bits as f64 / 1000.0).as_nanos();
        assert_eq!((t * 1e9).round() as u64, expect, "{rx}");
        // The static-receiver delay would have been exactly 1 s: the
        // difference is the receiver's motion during propagation.
        assert!(expect - SimDuration::from_secs_f64(bits as f64 / 1000.0).as_nanos() > 1_001_000_000);
    }
}
