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
    let tau = 1500.0 / (1500.0 - 2.0);
    let expect =
        SimDuration::from_secs_f64(tau).as_nanos() + SimDuration::from_secs_f64(bits as f64 / 1000.0).as_nanos();
    assert_eq!((t * 1e9).round() as u64, expect, "{rx}");
    // The static-receiver delay would have been exactly 1 s: the
    // difference is the receiver's motion during propagation.
    assert!(expect - SimDuration::from_secs_f64(bits as f64 / 1000.0).as_nanos() > 1_001_000_000);
}
