//! The paper's contending protocol: slot grid with CML = Pmax, response
//! adjustment, BTS, deferral — scripted exchanges with hand-computed
//! nanoseconds (schedule in `mauv::mac::contending`).

use crate::mac_harness as harness;

use harness::*;
use mauv::mac::contending;
use mauv::mac::FrameKind::{Ack, Bts, Cts, Data, Rts};
use mauv::mac::{DropReason, FrameKind, MacKind, PacketFate, TimerKind, BROADCAST};

const RATE: f64 = 4096.0;
const RANGE: f64 = 1500.0; // Pmax = CML = 1 s
const C: f64 = 1500.0;

struct X {
    rts: u64,
    cts: u64,
    bts: u64,
    data: u64,
    ack: u64,
    tau: u64,
    /// Guard g = CML + turnaround.
    g: u64,
}

fn x(rate: f64, payload: u32, d: f64, ta: f64) -> X {
    let air = |b: u32| ns(b as f64 / rate);
    X {
        rts: air(bits(Rts, 0, 0)),
        cts: air(bits(Cts, 0, 0)),
        bts: air(bits(Bts, 0, 0)),
        data: air(bits(Data, 0, payload)),
        ack: air(bits(Ack, 0, 0)),
        tau: ns(d / C),
        g: ns(RANGE / C) + ns(ta),
    }
}

/// The slot grid of an exchange started at `t0`: (CTS, DATA, ACK, end).
fn grid(x: &X, t0: u64) -> (u64, u64, u64, u64) {
    let t1 = t0 + x.rts + x.g; // CTS, then BTS at t1 + T_CTS
    let t2 = t1 + x.cts + x.bts + x.g; // DATA
    let t3 = t2 + x.data + x.g; // ACK
    (t1, t2, t3, t3 + x.ack + x.g)
}

#[test]
fn two_node_exchange_on_the_slot_grid() {
    let mut cts_times = Vec::new();
    for (d, ta) in [(750.0, 0.0), (300.0, 0.0), (1500.0, 0.0), (10.0, 0.0), (1100.0, 0.004)] {
        let mut net = Net::on_line(MacKind::Contending, RATE, RANGE, ta, &[0.0, d], 1);
        net.packet(1_000, 0, 1, 1024, &[]);
        net.run_until(ns(30.0));
        let x = x(RATE, 1024, d, ta);
        let t0 = 1_000;
        let (t1, t2, t3, end) = grid(&x, t0);
        assert_eq!(
            net.sent(None),
            vec![(t0, Rts, 1), (t1, Cts, 0), (t1 + x.cts, Bts, BROADCAST), (t2, Data, 1), (t3, Ack, 0)],
            "d = {d}"
        );
        let reserve: Vec<u64> = net.txs.iter().map(|r| r.frame.reserve_until_ns).collect();
        assert_eq!(reserve, vec![0, end, end, 0, 0]);
        assert_eq!(net.delivered, vec![(t2 + x.data + x.tau, 1, 0, 0)]);
        assert_eq!(net.done, vec![(t3 + x.ack + x.tau, 0, 0, PacketFate::Acked)]);
        if ta == 0.0 {
            cts_times.push(t1);
        }
    }
    // Response adjustment: the CTS does not depend on the distance.
    assert!(cts_times.windows(2).all(|w| w[0] == w[1]));
}

#[test]
fn lost_cts_times_out_at_the_data_slot() {
    let d = 750.0;
    let mut net = Net::on_line(MacKind::Contending, RATE, RANGE, 0.0, &[0.0, d], 4);
    net.lose_first(Cts, Some(0));
    net.packet(0, 0, 1, 1024, &[]);
    net.run_until(ns(60.0));
    let x = x(RATE, 1024, d, 0.0);
    let (_, t2, _, _) = grid(&x, 0);
    let timeout = t2 + 1;
    assert_eq!(net.fired_at(0, TimerKind::CtsTimeout), vec![timeout]);
    let rts = net.times(0, Rts);
    assert_eq!(rts.len(), 2);
    let slot = x.rts + x.g;
    assert_eq!((rts[1] - timeout) % slot, 0);
    assert!((rts[1] - timeout) / slot < 2);
    // D, still waiting for the first DATA, serves the fresh RTS.
    let (t1b, t2b, t3b, _) = grid(&x, rts[1]);
    assert_eq!(net.times(1, Cts)[1], t1b);
    assert_eq!(net.times(0, Data), vec![t2b]);
    assert_eq!(net.times(1, Ack), vec![t3b]);
    assert_eq!(net.done, vec![(t3b + x.ack + x.tau, 0, 0, PacketFate::Acked)]);
}

#[test]
fn lost_data_times_out_at_the_ack_slot_and_the_reservation_end() {
    let d = 500.0;
    let mut net = Net::on_line(MacKind::Contending, RATE, RANGE, 0.0, &[0.0, d], 4);
    net.lose_first(Data, None);
    net.packet(0, 0, 1, 1024, &[]);
    net.run_until(ns(60.0));
    let x = x(RATE, 1024, d, 0.0);
    let (_, _, t3, end) = grid(&x, 0);
    assert_eq!(net.fired_at(1, TimerKind::DataTimeout), vec![t3 + 1]);
    assert_eq!(net.fired_at(0, TimerKind::AckTimeout), vec![end + 1]);
    assert_eq!(net.times(1, Ack).len(), 1);
    assert_eq!(net.delivered.len(), 1);
    assert_eq!(net.done[0].3, PacketFate::Acked);
}

#[test]
fn lost_ack_retries_and_the_duplicate_is_filtered() {
    let d = 1200.0;
    let mut net = Net::on_line(MacKind::Contending, RATE, RANGE, 0.0, &[0.0, d], 9);
    net.lose_first(Ack, None);
    net.packet(0, 0, 1, 1024, &[]);
    net.run_until(ns(60.0));
    let x = x(RATE, 1024, d, 0.0);
    let (_, _, _, end) = grid(&x, 0);
    assert_eq!(net.fired_at(0, TimerKind::AckTimeout), vec![end + 1]);
    assert_eq!(net.times(1, Ack).len(), 2);
    assert_eq!(net.delivered.len(), 1, "second copy not delivered");
    assert_eq!(net.done.len(), 1);
}

#[test]
fn retry_exhaustion_drops_the_packet() {
    let d = 750.0;
    let mut net = Net::on_line(MacKind::Contending, RATE, RANGE, 0.0, &[0.0, d], 2);
    net.lose(|_, rx, _| rx == 1);
    net.packet(0, 0, 1, 1024, &[]);
    net.run_until(ns(600.0));
    let x = x(RATE, 1024, d, 0.0);
    let rts = net.times(0, Rts);
    let to = net.fired_at(0, TimerKind::CtsTimeout);
    assert_eq!(rts.len(), 4);
    let slot = x.rts + x.g;
    for k in 0..4 {
        assert_eq!(to[k], grid(&x, rts[k]).1 + 1);
        if k > 0 {
            assert_eq!((rts[k] - to[k - 1]) % slot, 0);
            assert!((rts[k] - to[k - 1]) / slot < 1 << k);
        }
    }
    assert_eq!(net.done, vec![(to[3], 0, 0, PacketFate::Dropped(DropReason::RetryLimit))]);
}

/// S (0) → D (1) at 1000 m; C (2) at 2200 m hears only D.
fn hidden(lose: FrameKind) -> (Net, X, u64) {
    let mut net = Net::on_line(MacKind::Contending, RATE, RANGE, 0.0, &[0.0, 1000.0, 2200.0], 1);
    // C misses D's frames of kind `lose` meant for others.
    net.lose(move |f, rx, _| rx == 2 && f.kind == lose && f.dst != 2);
    net.packet(0, 0, 1, 1024, &[]);
    let x = x(RATE, 1024, 1000.0, 0.0);
    let (t1, _, _, end) = grid(&x, 0);
    // C has a packet for D right after D's CTS + BTS have reached it.
    let heard = t1 + x.cts + x.bts + ns(1200.0 / C);
    net.packet(heard + 1, 2, 1, 256, &[]);
    net.run_until(ns(60.0));
    (net, x, end)
}

#[test]
fn bts_alone_defers_a_hidden_node_until_the_reservation_end() {
    let (net, x, end) = hidden(Cts); // C misses the CTS
    let c_rts = net.times(2, Rts);
    assert_eq!(c_rts[0], end, "cw_min = 1: no backoff after the deferral");
    // D serves C on C's own grid afterwards.
    let x2 = X { data: ns(bits(Data, 0, 256) as f64 / RATE), ..x };
    assert_eq!(net.times(1, Cts)[1], grid(&x2, end).0);
    assert_eq!(net.done.len(), 2);
    assert!(net.done.iter().all(|d| d.3 == PacketFate::Acked));
}

#[test]
fn overheard_cts_defers_until_its_reservation() {
    let (net, _, end) = hidden(Bts); // C misses the BTS
    assert_eq!(net.times(2, Rts)[0], end);
}

#[test]
fn overheard_rts_defers_until_the_computed_reservation_end() {
    // C (2) hears S (0) only; its packet is for E (3), which hears only C.
    let mut net = Net::on_line(MacKind::Contending, RATE, RANGE, 0.0, &[0.0, 1000.0, -800.0, -1600.0], 1);
    net.packet(0, 0, 1, 1024, &[]);
    let x = x(RATE, 1024, 1000.0, 0.0);
    let (_, _, _, end) = grid(&x, 0);
    let heard = x.rts + ns(800.0 / C);
    net.packet(heard + 1, 2, 3, 256, &[]);
    net.run_until(ns(60.0));
    assert_eq!(net.times(2, Rts)[0], end);
    assert_eq!(net.done.len(), 2);
}

#[test]
fn a_deferring_node_answers_no_rts() {
    // E (3) at 3000 m asks C (2), which is deferring on D's BTS/CTS.
    let mut net = Net::on_line(MacKind::Contending, RATE, RANGE, 0.0, &[0.0, 1000.0, 2200.0, 3000.0], 1);
    net.packet(0, 0, 1, 1024, &[]);
    let x = x(RATE, 1024, 1000.0, 0.0);
    let (t1, _, _, end) = grid(&x, 0);
    let heard = t1 + x.cts + x.bts + ns(1200.0 / C);
    net.packet(heard, 3, 2, 256, &[]);
    net.run_until(ns(80.0));
    let e_rts = net.times(3, Rts);
    assert_eq!(e_rts[0], heard);
    let x_e = X { data: ns(bits(Data, 0, 256) as f64 / RATE), ..x };
    assert_eq!(net.fired_at(3, TimerKind::CtsTimeout)[0], grid(&x_e, e_rts[0]).1 + 1);
    let c_cts = net.times(2, Cts);
    assert!(c_cts[0] >= end, "C answers only after the reservation");
    assert_eq!(net.done.len(), 2);
}

#[test]
fn the_source_resets_its_own_bts_and_requests_the_channel_at_once() {
    let d = 600.0;
    let mut net = Net::on_line(MacKind::Contending, RATE, RANGE, 0.0, &[0.0, d], 1);
    net.packet(0, 0, 1, 1024, &[]);
    net.packet(0, 0, 1, 1024, &[]);
    net.run_until(ns(30.0));
    let x = x(RATE, 1024, d, 0.0);
    let (_, _, t3, end) = grid(&x, 0);
    let acked = t3 + x.ack + x.tau;
    assert!(acked < end);
    assert_eq!(net.times(0, Rts), vec![0, acked]);
}

#[test]
fn saturated_cycle_matches_the_closed_form() {
    let hand = |rate, d, ta, payload| {
        let x = x(rate, payload, d, ta);
        (x.rts + x.cts + x.bts + x.data + x.ack + 3 * x.g + x.tau, x.data)
    };
    check_saturated_cycle(
        MacKind::Contending,
        RANGE,
        200.0,
        hand,
        contending::saturated_cycle,
        contending::saturated_utilization,
    );
}

#[test]
fn nodes_released_by_one_reservation_draw_their_own_backoffs() {
    use mauv::kernel::{stream_rng, Purpose};
    use rand::RngExt;
    // Four nodes hidden from S hear D's CTS and BTS and each get a packet
    // for D during the exchange: they all wake at the reservation end and
    // each waits b slots, b uniform in [0, defer_cw_slots − 1] from its
    // own stream — not a common start.
    let mut cfg = cfg(MacKind::Contending);
    cfg.defer_cw_slots = 8;
    let pos = [
        [0.0, 0.0, 0.0],
        [1000.0, 0.0, 0.0],
        [2200.0, 0.0, 0.0],
        [2100.0, 300.0, 0.0],
        [2150.0, -300.0, 0.0],
        [2300.0, 200.0, 0.0],
    ];
    let seed = 7;
    let mut net = Net::new(&cfg, RATE, RANGE, C, 0.0, &pos, seed);
    net.packet(0, 0, 1, 1024, &[]);
    let x = x(RATE, 1024, 1000.0, 0.0);
    let (t1, _, _, end) = grid(&x, 0);
    let heard = t1 + x.cts + x.bts + ns(1400.0 / C);
    for w in 2..6 {
        net.packet(heard, w, 1, 256, &[]);
    }
    net.run_until(ns(200.0));
    let slot = x.rts + x.g;
    let draws: Vec<u64> =
        (2..6u64).map(|w| stream_rng(seed, w, Purpose::MacBackoff).random_range(0..8u32) as u64).collect();
    assert!(draws.windows(2).any(|p| p[0] != p[1]), "the seed gives distinct draws: {draws:?}");
    for (i, w) in (2..6).enumerate() {
        // At the end each node arms its backoff for its own draw (a draw
        // of 0 starts at once; a node that hears another's RTS first
        // defers again and redraws later).
        let armed: Vec<u64> =
            net.armed.iter().filter(|a| a.0 == end && a.1 == w && a.2 == TimerKind::Backoff).map(|a| a.3).collect();
        if draws[i] == 0 {
            assert!(armed.is_empty());
            assert_eq!(net.times(w, Rts)[0], end, "node {w}");
        } else {
            assert_eq!(armed, vec![end + draws[i] * slot], "node {w}");
        }
    }
    let first = *draws.iter().min().unwrap();
    let starts: Vec<u64> = (2..6).map(|w| net.times(w, Rts)[0]).collect();
    assert_eq!(*starts.iter().min().unwrap(), end + first * slot);
    assert_eq!(net.done.len(), 5, "every packet ends");
}
