//! Unit tests of the network core.

use super::*;
use crate::kernel::{stream_rng, Purpose};
use crate::mac::{MacConfig, MacKind, Packet};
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
/// 2 m/s: each bit's delay runs to the receiver's position when that
/// bit arrives, not at transmission (the frame's end: its last bit).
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
        defer_cw_slots: 4,
        queue_limit: 4,
        relay_attempts: 2,
    };
    let nodes = vec![
        Kinematics { pos: [0.0, 0.0, 10.0], vel: [0.0; 3], t_ref: SimTime::ZERO },
        Kinematics { pos: [1500.0, 0.0, 10.0], vel: [2.0, 0.0, 0.0], t_ref: SimTime::ZERO },
    ];
    let setup = NetworkSetup {
        modem: &modem,
        channel: &channel,
        collision: CollisionModel::Sinr,
        ns3_uan: None,
        nodes,
        macs: (0..2).map(|i| crate::mac::build(&cfg, i)).collect(),
        mac_rngs: (0..2).map(|i| stream_rng(1, i, Purpose::MacBackoff)).collect(),
        decode_rngs: (0..2).map(|i| stream_rng(1, i, Purpose::Decode)).collect(),
        power: (0..2).map(|_| crate::learning::qlearn::PowerPolicy::fixed_max(1)).collect(),
        power_rngs: (0..2).map(|i| stream_rng(1, i, Purpose::PowerLearner)).collect(),
        mac_kind: MacKind::Aloha,
        topology: None,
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
    // The last bit leaves at T = airtime and meets the receiver at
    // x = 1500 + 2 (T + τ): τ = (1500 + 2 T) / (1500 − 2); the frame
    // ends arriving at T + τ.
    let air = SimDuration::from_secs_f64(bits as f64 / 1000.0);
    let tau_end = (1500.0 + 2.0 * air.as_secs_f64()) / (1500.0 - 2.0);
    let expect = air.as_nanos() + SimDuration::from_secs_f64(tau_end).as_nanos();
    assert_eq!((t * 1e9).round() as u64, expect, "{rx}");
    // The static-receiver delay would have been exactly 1 s: the
    // difference is the receiver's motion during propagation and frame.
    assert!(expect - air.as_nanos() > 1_001_000_000);
}

/// The linear MAC on the network: the only candidate relay's modem is
/// silenced, so the source's two attempts through it go unanswered and
/// it falls back to a direct exchange with the destination, which
/// delivers; the packet's fate is delivered and acknowledged, and the
/// source's record of the relay shows the failures.
#[test]
fn a_silenced_relay_makes_the_source_go_direct() {
    let modem = modem();
    let channel = ChannelModel::default();
    let cfg = MacConfig {
        kind: MacKind::Linear,
        ack: true,
        retry_limit: 4,
        backoff_max_s: 1.0,
        cw_min_slots: 1,
        cw_max_slots: 1,
        defer_cw_slots: 1,
        queue_limit: 4,
        relay_attempts: 2,
    };
    let at = |x: f64| Kinematics { pos: [x, 0.0, 10.0], vel: [0.0; 3], t_ref: SimTime::ZERO };
    let setup = NetworkSetup {
        modem: &modem,
        channel: &channel,
        collision: CollisionModel::Sinr,
        nodes: vec![at(0.0), at(1500.0), at(3000.0)],
        macs: (0..3).map(|i| crate::mac::build(&cfg, i)).collect(),
        mac_rngs: (0..3).map(|i| stream_rng(1, i, Purpose::MacBackoff)).collect(),
        decode_rngs: (0..3).map(|i| stream_rng(1, i, Purpose::Decode)).collect(),
        power: (0..3).map(|_| crate::learning::qlearn::PowerPolicy::fixed_max(1)).collect(),
        power_rngs: (0..3).map(|i| stream_rng(1, i, Purpose::PowerLearner)).collect(),
        mac_kind: MacKind::Linear,
        topology: None,
        sources: vec![],
        traffic_start: SimTime::ZERO,
        bin: SimDuration::from_secs_f64(10.0),
        end: SimTime::from_secs_f64(500.0),
        force_grid: false,
        ns3_uan: None,
    };
    let buf = Arc::new(Mutex::new(Vec::new()));
    let mut net = Network::new(setup, Recorder::new(Some(Box::new(Shared(buf.clone())))));
    net.silence(1, SimTime::ZERO);
    let uid = net.generate_packet(SimTime::ZERO, 0, 2, 1000, Some(vec![1]));
    assert_eq!(net.fate(uid, 2), Some(Fate::InFlight));
    net.run_until(SimTime::from_secs_f64(500.0), |_, _, _| {}, &mut |_| {});
    net.rec.finish().unwrap();
    let text = String::from_utf8(buf.lock().unwrap().clone()).unwrap();
    let rts: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("s ") && l.contains(" RTS ") && l.contains("_0_"))
        .map(|l| if l.contains("[0 -> 1]") { "relay" } else { "direct" })
        .collect();
    assert_eq!(rts, vec!["relay", "relay", "direct"], "{text}");
    assert_eq!(net.fate(uid, 2), Some(Fate::Delivered { acknowledged: true }));
    assert_eq!(net.relay_record(0, 1), (0, 2));
    let t = net.ledger_totals();
    assert_eq!((t.generated, t.delivered, t.in_flight, t.drops.total()), (1, 1, 0, 0));
}

/// Two ALOHA senders equidistant from a receiver start together: both
/// frames collide there, and the receiver's loss feed names each sender
/// (the per-neighbour losses a learner can count).
#[test]
fn the_loss_feed_names_the_sender_of_every_lost_frame() {
    let modem = modem();
    let channel = ChannelModel::default();
    let cfg = MacConfig {
        kind: MacKind::Aloha,
        ack: false,
        retry_limit: 0,
        backoff_max_s: 1.0,
        cw_min_slots: 2,
        cw_max_slots: 8,
        defer_cw_slots: 4,
        queue_limit: 4,
        relay_attempts: 2,
    };
    let at = |x: f64| Kinematics { pos: [x, 0.0, 10.0], vel: [0.0; 3], t_ref: SimTime::ZERO };
    let setup = NetworkSetup {
        modem: &modem,
        channel: &channel,
        collision: CollisionModel::DestroyOverlaps,
        nodes: vec![at(0.0), at(1000.0), at(2000.0)],
        macs: (0..3).map(|i| crate::mac::build(&cfg, i)).collect(),
        mac_rngs: (0..3).map(|i| stream_rng(1, i, Purpose::MacBackoff)).collect(),
        decode_rngs: (0..3).map(|i| stream_rng(1, i, Purpose::Decode)).collect(),
        power: (0..3).map(|_| crate::learning::qlearn::PowerPolicy::fixed_max(1)).collect(),
        power_rngs: (0..3).map(|i| stream_rng(1, i, Purpose::PowerLearner)).collect(),
        mac_kind: MacKind::Aloha,
        topology: None,
        sources: vec![],
        traffic_start: SimTime::ZERO,
        bin: SimDuration::from_secs_f64(10.0),
        end: SimTime::from_secs_f64(20.0),
        force_grid: false,
        ns3_uan: None,
    };
    let mut net = Network::new(setup, Recorder::new(None));
    net.collect_lost();
    let a = net.generate_packet(SimTime::ZERO, 0, 1, 1000, None);
    let b = net.generate_packet(SimTime::ZERO, 2, 1, 1000, None);
    net.run_until(SimTime::from_secs_f64(20.0), |_, _, _| {}, &mut |_| {});
    let mut at_1: Vec<(NodeId, crate::phy::LossReason)> =
        net.drain_lost().into_iter().filter(|l| l.rx == 1).map(|l| (l.src, l.reason)).collect();
    at_1.sort();
    let col = crate::phy::LossReason::Collision;
    assert_eq!(at_1, vec![(0, col), (2, col)]);
    assert!(net.drain_lost().is_empty(), "drained");
    // Sent without ACK and lost: both packets' fate.
    assert_eq!(net.fate(a, 1), Some(Fate::NotReceived));
    assert_eq!(net.fate(b, 1), Some(Fate::NotReceived));
}
