//! Plain RTS/CTS state machine, scripted exchanges with hand-computed
//! nanoseconds (see `mauv::mac::rts_cts` for the schedule).

use crate::mac_harness as harness;

use harness::*;
use mauv::mac::rts_cts;
use mauv::mac::FrameKind::{Ack, Cts, Data, Rts};
use mauv::mac::{DropReason, MacKind, PacketFate, TimerKind, BROADCAST};

const RATE: f64 = 4096.0;
const RANGE: f64 = 1500.0; // Pmax = 1500 m / 1500 m/s = 1 s
const C: f64 = 1500.0;

/// Airtimes and delays of the test, from frame sizes, rate and distance.
struct X {
    rts: u64,
    cts: u64,
    data: u64,
    ack: u64,
    tau: u64,
    ta: u64,
    pmax: u64,
}

fn x(rate: f64, payload: u32, d: f64, ta: f64) -> X {
    let air = |b: u32| ns(b as f64 / rate);
    X {
        rts: air(bits(Rts, 0, 0)),
        cts: air(bits(Cts, 0, 0)),
        data: air(bits(Data, 0, payload)),
        ack: air(bits(Ack, 0, 0)),
        tau: ns(d / C),
        ta: ns(ta),
        pmax: ns(RANGE / C),
    }
}

/// Backoff slot: T_RTS + Pmax + turnaround.
fn slot(x: &X) -> u64 {
    x.rts + x.pmax + x.ta
}

#[test]
fn two_node_exchange_to_the_nanosecond() {
    for (d, ta) in [(750.0, 0.0), (1200.0, 0.003), (1500.0, 0.0), (10.0, 0.0)] {
        let mut net = Net::on_line(MacKind::RtsCts, RATE, RANGE, ta, &[0.0, d], 1);
        net.packet(1_000, 0, 1, 1024, &[]);
        net.run_until(ns(30.0));
        let x = x(RATE, 1024, d, ta);
        let t0 = 1_000;
        let t1 = t0 + x.rts + x.tau + x.ta; // CTS: RTS received + turnaround
        let t2 = t1 + x.cts + x.tau + x.ta; // DATA
        let t3 = t2 + x.data + x.tau + x.ta; // ACK
        assert_eq!(net.sent(None), vec![(t0, Rts, 1), (t1, Cts, 0), (t2, Data, 1), (t3, Ack, 0)], "d = {d}");
        assert_eq!(net.delivered, vec![(t2 + x.data + x.tau, 1, 0, 0)]);
        assert_eq!(net.done, vec![(t3 + x.ack + x.tau, 0, 0, PacketFate::Acked)]);
    }
}

#[test]
fn frames_say_who_and_what() {
    let mut net = Net::on_line(MacKind::RtsCts, RATE, RANGE, 0.0, &[0.0, 750.0], 1);
    net.packet(0, 0, 1, 800, &[]);
    net.run_until(ns(30.0));
    let f: Vec<_> = net.txs.iter().map(|r| r.frame.clone()).collect();
    assert_eq!(f[0].data_bits, 800);
    assert_eq!((f[1].src, f[1].dst, f[1].origin, f[1].final_dst), (1, 0, 0, 1));
    assert_eq!(f[1].data_bits, 800);
    assert_eq!((f[2].data_bits, f[2].created_ns), (800, 0));
    assert!(f.iter().all(|f| f.seq == 0 && f.hops.is_empty()));
}

#[test]
fn lost_cts_times_out_and_retries_after_a_slotted_backoff() {
    let (d, ta) = (750.0, 0.002);
    let mut net = Net::on_line(MacKind::RtsCts, RATE, RANGE, ta, &[0.0, d], 7);
    net.lose_first(Cts, Some(0));
    net.packet(0, 0, 1, 1024, &[]);
    net.run_until(ns(60.0));
    let x = x(RATE, 1024, d, ta);
    // CTS timeout: RTS end + 2·Pmax + turnaround + T_CTS, +1 ns.
    let timeout = x.rts + 2 * x.pmax + x.ta + x.cts + 1;
    assert_eq!(net.fired_at(0, TimerKind::CtsTimeout), vec![timeout]);
    let rts = net.times(0, Rts);
    assert_eq!(rts.len(), 2);
    let wait = rts[1] - timeout;
    assert_eq!(wait % slot(&x), 0);
    assert!(wait / slot(&x) < 2, "first retry window is 2 slots");
    // The destination served the old RTS and then the new one.
    let t1 = rts[1] + x.rts + x.tau + x.ta;
    assert_eq!(net.times(1, Cts), vec![x.rts + x.tau + x.ta, t1]);
    let t2 = t1 + x.cts + x.tau + x.ta;
    let t3 = t2 + x.data + x.tau + x.ta;
    assert_eq!(net.times(0, Data), vec![t2]);
    assert_eq!(net.done, vec![(t3 + x.ack + x.tau, 0, 0, PacketFate::Acked)]);
}

#[test]
fn lost_data_times_out_at_both_ends() {
    let d = 900.0;
    let mut net = Net::on_line(MacKind::RtsCts, RATE, RANGE, 0.0, &[0.0, d], 3);
    net.lose_first(Data, None);
    net.packet(0, 0, 1, 1024, &[]);
    net.run_until(ns(60.0));
    let x = x(RATE, 1024, d, 0.0);
    let t1 = x.rts + x.tau;
    let t2 = t1 + x.cts + x.tau;
    // D: CTS end + 2·Pmax + T_DATA (+1 ns); S: DATA end + 2·Pmax + T_ACK.
    assert_eq!(net.fired_at(1, TimerKind::DataTimeout), vec![t1 + x.cts + 2 * x.pmax + x.data + 1]);
    assert_eq!(net.fired_at(0, TimerKind::AckTimeout), vec![t2 + x.data + 2 * x.pmax + x.ack + 1]);
    assert_eq!(net.times(1, Ack).len(), 1, "ACK only for the retry");
    assert_eq!(net.delivered.len(), 1);
    assert_eq!(net.done.len(), 1);
    assert_eq!(net.done[0].3, PacketFate::Acked);
}

#[test]
fn lost_ack_retries_and_the_duplicate_is_not_delivered_twice() {
    let d = 600.0;
    let mut net = Net::on_line(MacKind::RtsCts, RATE, RANGE, 0.0, &[0.0, d], 5);
    net.lose_first(Ack, None);
    net.packet(0, 0, 1, 512, &[]);
    net.packet(ns(40.0), 0, 1, 512, &[]);
    net.run_until(ns(80.0));
    let x = x(RATE, 512, d, 0.0);
    let t3 = x.rts + x.tau + x.cts + x.tau + x.data + x.tau;
    assert_eq!(net.fired_at(0, TimerKind::AckTimeout), vec![t3 - x.tau + 2 * x.pmax + x.ack + 1]);
    assert_eq!(net.times(0, Data).len(), 3, "retry of packet 0, then packet 1");
    assert_eq!(net.times(1, Ack).len(), 3, "every copy is acknowledged");
    let seqs: Vec<u16> = net.delivered.iter().map(|d| d.3).collect();
    assert_eq!(seqs, vec![0, 1], "delivered once per (origin, seq)");
    let fates: Vec<_> = net.done.iter().map(|d| (d.2, d.3)).collect();
    assert_eq!(fates, vec![(0, PacketFate::Acked), (1, PacketFate::Acked)]);
}

#[test]
fn retry_exhaustion_drops_with_doubling_windows() {
    let d = 750.0;
    let mut net = Net::on_line(MacKind::RtsCts, RATE, RANGE, 0.0, &[0.0, d], 11);
    net.lose(|_, rx, _| rx == 1); // a deaf destination
    net.packet(0, 0, 1, 1024, &[]);
    net.run_until(ns(600.0));
    let x = x(RATE, 1024, d, 0.0);
    let rts = net.times(0, Rts);
    let timeouts = net.fired_at(0, TimerKind::CtsTimeout);
    assert_eq!(rts.len(), 4, "1 attempt + retry_limit = 3 retransmissions");
    assert_eq!(timeouts.len(), 4);
    for k in 0..4 {
        assert_eq!(timeouts[k], rts[k] + x.rts + 2 * x.pmax + x.cts + 1);
    }
    for k in 1..4 {
        let b = (rts[k] - timeouts[k - 1]) / slot(&x);
        assert_eq!((rts[k] - timeouts[k - 1]) % slot(&x), 0);
        assert!(b < 1 << k, "after {k} timeouts the window is 2^{k}");
    }
    assert_eq!(net.done, vec![(timeouts[3], 0, 0, PacketFate::Dropped(DropReason::RetryLimit))]);
}

#[test]
fn backoff_stays_within_and_fills_its_window() {
    let d = 750.0;
    let x = x(RATE, 64, d, 0.0);
    let mut cfg = cfg(MacKind::RtsCts);
    cfg.retry_limit = 6;
    cfg.cw_min_slots = 2;
    cfg.cw_max_slots = 16;
    let mut max = [0u64; 7];
    let mut min = [u64::MAX; 7];
    for seed in 0..300 {
        let mut net = Net::new(&cfg, RATE, RANGE, C, 0.0, &[[0.0; 3], [d, 0.0, 0.0]], seed);
        net.lose(|_, rx, _| rx == 1);
        net.packet(0, 0, 1, 64, &[]);
        net.run_until(ns(2_000.0));
        let rts = net.times(0, Rts);
        let to = net.fired_at(0, TimerKind::CtsTimeout);
        assert_eq!(rts.len(), 7);
        for k in 1..7 {
            let w = rts[k] - to[k - 1];
            assert_eq!(w % slot(&x), 0);
            max[k] = max[k].max(w / slot(&x));
            min[k] = min[k].min(w / slot(&x));
        }
    }
    // Window after k timeouts: min(2 · 2^k, 16); draws cover [0, W − 1].
    for k in 1..7 {
        let w = (2u64 << k).min(16);
        assert_eq!((min[k], max[k]), (0, w - 1), "k = {k}");
    }
}

#[test]
fn overheard_rts_defers_until_the_cts_is_back() {
    // C (2) hears S (0) but not D (1); E (3) hears only C.
    let mut net = Net::on_line(MacKind::RtsCts, RATE, RANGE, 0.0, &[0.0, 1000.0, -800.0, -1600.0], 1);
    net.packet(0, 0, 1, 1024, &[]);
    let x = x(RATE, 1024, 0.0, 0.0);
    let heard = x.rts + ns(800.0 / C); // RTS reception ends at C
    net.packet(heard + 1_000, 2, 3, 256, &[]);
    net.run_until(ns(60.0));
    let c_rts = net.times(2, Rts);
    assert_eq!(c_rts[0], heard + 2 * x.pmax + x.cts);
}

#[test]
fn overheard_cts_defers_until_data_and_ack_and_blocks_answers() {
    // Hidden terminal: C (2) hears D (1) only; E (3) hears only C.
    let mut net = Net::on_line(MacKind::RtsCts, RATE, RANGE, 0.0, &[0.0, 1000.0, 2200.0, 3000.0], 1);
    net.packet(0, 0, 1, 1024, &[]);
    let x = x(RATE, 1024, 1000.0, 0.0);
    let t1 = x.rts + x.tau; // D's CTS
    let heard = t1 + x.cts + ns(1200.0 / C); // CTS reception ends at C
    let until = heard + 3 * x.pmax + x.data + x.ack;
    // E asks C during C's deferral: C must not answer.
    net.packet(heard + 1_000, 3, 2, 256, &[]);
    net.run_until(ns(60.0));
    let e_rts = net.times(3, Rts);
    assert_eq!(e_rts[0], heard + 1_000);
    assert!(e_rts[0] + x.rts + ns(800.0 / C) < until);
    let c_cts = net.times(2, Cts);
    assert!(!c_cts.is_empty() && c_cts[0] >= until);
    assert_eq!(net.fired_at(3, TimerKind::CtsTimeout)[0], e_rts[0] + x.rts + 2 * x.pmax + x.cts + 1);
    // S's exchange is unharmed.
    assert_eq!(net.done[0].1, 0);
    assert_eq!(net.done[0].3, PacketFate::Acked);
}

#[test]
fn saturated_cycle_matches_the_closed_form() {
    let hand = |rate, d, ta, payload| {
        let x = x(rate, payload, d, ta);
        (x.rts + x.cts + x.data + x.ack + 4 * x.tau + 3 * x.ta, x.data)
    };
    check_saturated_cycle(
        MacKind::RtsCts,
        RANGE,
        120.0,
        hand,
        rts_cts::saturated_cycle,
        rts_cts::saturated_utilization,
    );
}

#[test]
fn broadcast_goes_out_once_unacknowledged() {
    let mut net = Net::on_line(MacKind::RtsCts, RATE, RANGE, 0.0, &[0.0, 500.0, -700.0], 1);
    net.packet(10, 0, BROADCAST, 256, &[]);
    net.run_until(ns(10.0));
    let air = ns(bits(Data, 0, 256) as f64 / RATE);
    assert_eq!(net.sent(None), vec![(10, Data, BROADCAST)]);
    assert_eq!(net.done, vec![(10 + air, 0, 0, PacketFate::Sent)]);
    let at: Vec<_> = net.delivered.iter().map(|d| (d.0, d.1)).collect();
    assert_eq!(at, vec![(10 + ns(500.0 / C) + air, 1), (10 + ns(700.0 / C) + air, 2)]);
}

#[test]
fn full_queue_drops_new_packets() {
    let mut net = Net::on_line(MacKind::RtsCts, RATE, RANGE, 0.0, &[0.0, 750.0], 1);
    for _ in 0..9 {
        net.packet(0, 0, 1, 256, &[]);
    }
    net.run_until(1);
    assert_eq!(net.done, vec![(0, 0, 8, PacketFate::Dropped(DropReason::QueueFull))]);
}
