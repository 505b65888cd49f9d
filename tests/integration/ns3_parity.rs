//! The `ns3_uan` PHY preset against ns-3.44's UAN module.
//!
//! - `every_packet_of_an_ns3_run_has_ns3s_outcome`: the 10-node ns-3 peer
//!   run of `experiments/ns3_exact_10.ron` (positions and send times
//!   replayed) against ns-3's outcome of each packet at the sink, in
//!   `tests/data/ns3_exact_10_outcomes.csv`. That file was made with the
//!   peer program `../shared/peers/ns3/uan_bench.cc` (built from the
//!   `ns3==3.44.post0` wheel), run as `--mac=aloha --nodes=10
//!   --simTime=2000 --load=1.0 --run=1`, with a print added of every
//!   offered packet (uid, time in ns, source, whether the MAC accepted it)
//!   and of the sink PHY's `RxOk` and `RxError` traces (uid, time) and the
//!   node positions to 17 digits. Classes: `refused` (UanMacAloha busy
//!   transmitting), `delivered` (RxOk), `rx_error` (acquired, failed the
//!   PER model), `not_acquired` (no trace at the sink), `in_flight` (its
//!   last bit would reach the sink after the end). ns-3 offered 1040
//!   packets: 109 refused, 180 delivered, 225 rx_error, 523 not acquired,
//!   3 in flight.
//! - `lock_on_and_half_duplex_in_a_network`: scripted sends between nodes
//!   at hand-picked distances, outcomes derived by hand from the rules in
//!   `phy::ns3`.
//! - `the_parity_channel_is_ns3s`: the experiment's channel gives ns-3's
//!   noise (UanNoiseModelDefault) and path loss (UanPropModelThorp),
//!   computed here from their published formulas.

use crate::common;

use std::collections::BTreeMap;
use std::path::Path;

use mauv::phy::LinkBudget;

/// Seconds with nine decimals, as the trace prints them, to ns.
fn ns(s: &str) -> u64 {
    let (a, b) = s.split_once('.').unwrap_or((s, "0"));
    a.parse::<u64>().unwrap() * 1_000_000_000 + format!("{b:0<9}")[..9].parse::<u64>().unwrap()
}

/// Outcome of every offered packet at its destination `sink`, keyed by
/// (offer time ns, source): the class and the time of the decision.
fn outcomes(trace: &str, sink: u32) -> BTreeMap<(u64, u32), (String, Option<u64>)> {
    let node = |f: &str| f.trim_matches('_').parse::<u32>().unwrap();
    let mut offered: BTreeMap<String, (u64, u32)> = BTreeMap::new();
    let mut tx: BTreeMap<String, (u64, u32)> = BTreeMap::new();
    let mut out = BTreeMap::new();
    for l in trace.lines() {
        let f: Vec<&str> = l.split_whitespace().collect();
        match (f[0], f[3]) {
            ("s", "AGT") => {
                let key = (ns(f[1]), node(f[2]));
                offered.insert(f[5].to_string(), key);
                out.insert(key, ("in_flight".to_string(), None));
            }
            ("d", "AGT") if f[4] == "QFL" => {
                out.insert(offered[f[5]], ("refused".to_string(), None));
            }
            ("s", "MAC") => {
                tx.insert(f[5].to_string(), (ns(f[1]), node(f[2])));
            }
            ("r", "MAC") | ("d", "MAC") if node(f[2]) == sink => {
                let key = tx[f[5]];
                let class = match (f[0], f[4]) {
                    ("r", _) => "delivered",
                    (_, "ERR") => "rx_error",
                    _ => "not_acquired",
                };
                out.insert(key, (class.to_string(), Some(ns(f[1]))));
            }
            _ => {}
        }
    }
    out
}

fn run_with_trace(path: &Path) -> (mauv::output::summary::Summary, String) {
    let (scn, _) = mauv::scenario::load(path, &[], None).expect("scenario loads");
    let buf = common::SharedBuf::default();
    let out = match mauv::sim::simulate(&scn, Some(Box::new(buf.clone())), None) {
        Ok(o) => o,
        Err((e, _)) => panic!("run failed: {e}"),
    };
    (out.summary, buf.text())
}

#[test]
fn every_packet_of_an_ns3_run_has_ns3s_outcome() {
    let (summary, trace) = run_with_trace(&common::experiment("ns3_exact_10.ron"));
    let mauv = outcomes(&trace, 0);
    let text = std::fs::read_to_string(common::root().join("tests/data/ns3_exact_10_outcomes.csv")).unwrap();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut wrong = Vec::new();
    let mut rows = 0;
    for l in text.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        let key = (ns(f[0]), f[1].parse::<u32>().unwrap());
        let ns3_at = (!f[3].is_empty()).then(|| ns(f[3]));
        rows += 1;
        *counts.entry(f[2].to_string()).or_default() += 1;
        match mauv.get(&key) {
            // Times agree to the nanosecond's rounding of d / 1500 m/s.
            Some((class, at)) if class == f[2] && (ns3_at.is_none() || at.unwrap().abs_diff(ns3_at.unwrap()) <= 1) => {}
            other => wrong.push(format!("{l}: mauv {other:?}")),
        }
    }
    assert_eq!(rows, 1040);
    assert_eq!(mauv.len(), rows, "mauv offered the same packets");
    assert!(wrong.is_empty(), "{} of {rows} packets differ:\n{}", wrong.len(), wrong[..wrong.len().min(10)].join("\n"));
    // The file's classes, as the doc comment gives them.
    let c = |k: &str| counts.get(k).copied().unwrap_or(0);
    assert_eq!(
        (c("refused"), c("delivered"), c("rx_error"), c("not_acquired"), c("in_flight")),
        (109, 180, 225, 523, 3)
    );
    let n = &summary.network;
    assert_eq!((n.packets_generated, n.data_delivered, n.drops.queue_full), (1040, 180, 109));
}

/// Sink 0 at the origin, A (1) at 100 m, B (2) and C (3) at 1000 m, all at
/// 70 m depth. Received levels 190 − 15 log10 d − α d / 1000 with
/// α = Thorp(12 kHz) = 1.6447 dB/km: A 159.84, B and C 143.36 dB re 1 µPa,
/// 16.48 dB apart; noise 71.5 dB. A frame lasts T = 8024 / 4096 s =
/// 1.958984375 s; delays 0.0667 s (A) and 0.6667 s (B, C).
const SCRIPT: &str = "time_s,src,dst,bits
0.0,2,0,8000
1.0,1,0,8000
10.0,1,0,8000
10.5,2,0,8000
29.5,2,0,8000
30.0,0,1,8000
40.0,2,0,8000
41.0,0,1,8000
60.0,1,0,8000
61.0,1,0,8000
62.0,1,0,8000
70.0,2,0,8000
70.1,3,0,8000
";

#[test]
fn lock_on_and_half_duplex_in_a_network() {
    let dir = common::tempdir("ns3-script");
    std::fs::write(dir.join("script.csv"), SCRIPT).unwrap();
    let text = std::fs::read_to_string(common::experiment("ns3_exact_10.ron")).unwrap();
    let start = text.find("    nodes: [").unwrap();
    let end = text[start..].find("    ],\n").unwrap() + start + 7;
    let nodes = "    nodes: [
        (name: \"sink\", position_m: (0.0, 0.0, 70.0)),
        (name: \"A\", position_m: (100.0, 0.0, 70.0)),
        (name: \"B\", position_m: (1000.0, 0.0, 70.0)),
        (name: \"C\", position_m: (0.0, 1000.0, 70.0)),
    ],\n";
    let modem = common::root().join("models/modem_ns3_fsk4096.ron");
    let scn = format!("{}{nodes}{}", &text[..start], &text[end..])
        .replace("../models/modem_ns3_fsk4096.ron", modem.to_str().unwrap())
        .replace("ns3_exact_10.csv", "script.csv")
        .replace("duration_s: 2000.0", "duration_s: 100.0");
    std::fs::write(dir.join("script.ron"), scn).unwrap();
    let (summary, trace) = run_with_trace(&dir.join("script.ron"));
    let at_sink = outcomes(&trace, 0);
    let s = |t: f64, src: u32| at_sink[&((t * 1e9).round() as u64, src)].0.as_str();
    // 1. B first, then A 16.5 dB stronger while B is held: the receiver
    //    stays on B, whose SINR falls to −16.5 dB (PER 1), and never
    //    acquires A, which capture would have saved.
    assert_eq!((s(0.0, 2), s(1.0, 1)), ("rx_error", "not_acquired"));
    // 2. A first: held, SINR 16.5 dB at B's first bit (≥ 8 dB): received;
    //    B never acquired.
    assert_eq!((s(10.0, 1), s(10.5, 2)), ("delivered", "not_acquired"));
    let a2 = at_sink[&(10_000_000_000, 1)].1.unwrap();
    assert_eq!(a2, 10_000_000_000 + 66_666_667 + 1_958_984_375, "A's frame ends at 10 s + d/c + T");
    // 3. B's first bit reaches the sink (30.1667 s) while the sink sends
    //    (30 s to 31.959 s): never offered to the PHY.
    assert_eq!(s(29.5, 2), "not_acquired");
    // 4. The sink starts sending (41 s) while it holds B's frame (from
    //    40.6667 s): the reception is abandoned.
    assert_eq!(s(40.0, 2), "not_acquired");
    let hdx: Vec<&str> = trace.lines().filter(|l| l.starts_with("d ") && l.contains(" _0_ MAC HDX ")).collect();
    assert_eq!(hdx.len(), 2, "both sink losses of 3 and 4 are half-duplex: {hdx:?}");
    // At A (100 m from the sink, 900 m from B): the sink's 30 s frame
    // arrives first (30.0667 s) and is held; B's (30.1 s) leaves it at
    // 159.84 − 144.2 = 15.6 dB: received. At 41 s A already holds B's
    // 40 s frame (from 40.6 s), so the sink's never is acquired.
    let at_a = outcomes(&trace, 1);
    let a = |t: u64| at_a[&(t * 1_000_000_000, 0)].0.as_str();
    assert_eq!((a(30), a(41)), ("delivered", "not_acquired"));
    // 5. UanMacAloha refuses a packet while its modem transmits (61 s is
    //    inside 60 s + T), not after (62 s).
    assert_eq!((s(60.0, 1), s(61.0, 1), s(62.0, 1)), ("delivered", "refused", "delivered"));
    // 6. B and C at equal range 0.1 s apart: the receiver holds B, C
    //    brings it to 0 dB; neither is received.
    assert_eq!((s(70.0, 2), s(70.1, 3)), ("rx_error", "not_acquired"));
    // Delivered: A's at 10, 60 and 62 s at the sink, the sink's at 30 s at A.
    let n = &summary.network;
    assert_eq!((n.packets_generated, n.data_delivered, n.drops.queue_full), (13, 4, 1));
}

#[test]
fn the_parity_channel_is_ns3s() {
    let (scn, _) = mauv::scenario::load(&common::experiment("ns3_parity.ron"), &[], None).unwrap();
    let b = LinkBudget::new(&scn.modem, &scn.channel);
    // UanNoiseModelDefault at 12 kHz, wind 1 m/s, shipping 0, over 4096 Hz.
    let f: f64 = 12.0;
    let lf = f.log10();
    let parts = [
        17.0 - 30.0 * lf,
        40.0 + 20.0 * (0.0 - 0.5) + 26.0 * lf - 60.0 * (f + 0.03).log10(),
        50.0 + 7.5 + 20.0 * lf - 40.0 * (f + 0.4).log10(),
        -15.0 + 20.0 * lf,
    ];
    let nl = 10.0 * parts.iter().map(|p| 10f64.powf(p / 10.0)).sum::<f64>().log10() + 10.0 * 4096f64.log10();
    assert!((b.noise_level_db - nl).abs() < 1e-9, "{} vs {nl}", b.noise_level_db);
    assert!((nl - 71.48).abs() < 0.01, "{nl}");
    // UanPropModelThorp: 1.5 · 10 log10 d + d/1000 · Thorp(f) dB.
    let fsq = f * f;
    let thorp = 0.11 * fsq / (1.0 + fsq) + 44.0 * fsq / (4100.0 + fsq) + 2.75e-4 * fsq + 0.003;
    for d in [1.5, 100.0, 1234.5, 2000.0, 4000.0] {
        let want = 15.0 * f64::log10(d) + d / 1000.0 * thorp;
        assert!((scn.channel.path_loss_db(d, scn.modem.carrier_khz) - want).abs() < 1e-9, "d = {d}");
    }
    assert_eq!(scn.channel.sound_speed_mps(), 1500.0);
    assert_eq!(scn.phy.ns3_uan().map(|p| p.tx_power_db), Some(190.0));
    // Offered load normalised by the payload airtime, as the peer's
    // λ = G · R / (8 L N): for G = 0.3, N = 10, λ = 0.3 · 4096 / (8000 · 10)
    // = 0.01536 packets/s per node.
    let setup = mauv::sim::build::network_setup(&scn, &mauv::sim::build::node_positions(&scn));
    match &setup.sources[0].arrivals {
        mauv::sim::network::Arrivals::Poisson(rate) => assert!((rate - 0.01536).abs() < 1e-15, "{rate}"),
        a => panic!("{a:?}"),
    }
}

#[test]
fn settings_the_preset_cannot_honour_are_refused() {
    let path = common::experiment("ns3_parity.ron");
    let err = |set: &[&str]| {
        let sets: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        mauv::scenario::load(&path, &sets, None).err().map(|e| (e.exit_code(), e.to_string()))
    };
    let (code, msg) = err(&["phy.collision=destroy_overlaps"]).expect("refused");
    assert!(code == 2 && msg.contains("field `phy.collision`"), "{msg}");
    let (code, msg) = err(&["power_control.kind=q_learning", "mac.ack=true"]).expect("refused");
    assert!(code == 2 && msg.contains("power_control.kind") && msg.contains("tx_power_db"), "{msg}");
    let (_, msg) = err(&["phy.ns3_uan.rx_threshold_db=inf"]).expect("refused");
    assert!(msg.contains("phy.ns3_uan.rx_threshold_db"), "{msg}");
    assert!(err(&["phy.kind=mauv", "phy.collision=destroy_overlaps"]).is_none());
}
