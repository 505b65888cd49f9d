//! Every frame sent is, at every receiver in range, either received or
//! lost with a reason — checked independently from `trace.tr` and the
//! node positions, and against the summary's ledger.

use crate::common;

use std::collections::BTreeMap;
use std::fs;

#[test]
fn every_frame_has_one_outcome_at_every_receiver_in_range() {
    for mac in ["aloha", "rts_cts", "contending", "linear"] {
        ledger_holds(mac);
    }
}

fn ledger_holds(mac: &str) {
    let dir = common::tempdir(&format!("conservation-{mac}"));
    let mac_set = format!("mac.kind={mac}");
    // A busy variant of network_basics so that collisions and half-duplex
    // losses happen, plus a far node so that out-of-range losses do too.
    let out = common::mauv(&[
        "run",
        "experiments/network_basics.ron",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
        "--set",
        "traffic.rate_hz=0.08",
        "--set",
        "nodes[5].position_m=(2400.0, 2900.0, 50.0)",
        "--set",
        &mac_set,
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let positions: [[f64; 3]; 6] = [
        [0.0, 0.0, 40.0],
        [1200.0, 0.0, 45.0],
        [2400.0, 0.0, 50.0],
        [0.0, 1200.0, 40.0],
        [1200.0, 1200.0, 45.0],
        [2400.0, 2900.0, 50.0],
    ];
    let range = 3000.0;
    let d = |a: usize, b: usize| {
        let p = positions[a];
        let q = positions[b];
        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
    };
    let trace = fs::read_to_string(dir.join("trace.tr")).unwrap();
    // uid -> (sender, addressed receiver)
    let mut sent: BTreeMap<u64, (usize, Option<usize>)> = BTreeMap::new();
    // (uid, receiver) -> outcomes
    let mut outcomes: BTreeMap<(u64, usize), Vec<String>> = BTreeMap::new();
    let mut reasons: BTreeMap<String, u64> = BTreeMap::new();
    for line in trace.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        if f[3] != "MAC" {
            continue;
        }
        let node: usize = f[2].trim_matches('_').parse().unwrap();
        let uid: u64 = f[5].parse().unwrap();
        match f[0] {
            "s" => {
                let dst = f[10].trim_end_matches(']');
                sent.insert(uid, (node, dst.parse().ok()));
            }
            "r" | "d" => {
                let what = if f[0] == "r" { "recv".to_string() } else { f[4].to_string() };
                *reasons.entry(what.clone()).or_default() += 1;
                outcomes.entry((uid, node)).or_default().push(what);
            }
            _ => panic!("unexpected line {line}"),
        }
    }
    assert!(sent.len() > 100, "too few frames to mean anything");
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let pending = summary["network"]["receptions"]["pending"].as_u64().unwrap();
    let mut missing = 0;
    for (&uid, &(s, dst)) in &sent {
        for r in 0..6 {
            if r == s {
                assert!(!outcomes.contains_key(&(uid, r)), "sender {s} decided its own frame {uid}");
                continue;
            }
            let got = outcomes.get(&(uid, r));
            if d(s, r) <= range {
                match got {
                    Some(v) => assert_eq!(v.len(), 1, "uid {uid} at {r}: {v:?}"),
                    None => missing += 1,
                }
            } else if dst == Some(r) {
                assert_eq!(got.map(|v| v.as_slice()), Some(&["RNG".to_string()][..]), "uid {uid} at {r}");
            } else {
                assert!(got.is_none(), "uid {uid} reached {r} beyond range");
            }
        }
    }
    // Only frames still in the water at the end lack an outcome.
    assert_eq!(missing, pending, "receptions without outcome");
    // Every loss has a reason; the busy ALOHA run shows the usual ones.
    let known = ["recv", "THR", "COL", "HDX", "ERR", "RNG"];
    assert!(reasons.keys().all(|k| known.contains(&k.as_str())), "{reasons:?}");
    // Direct MACs cannot reach the far node (RNG); linear relays to it.
    let expect: &[&str] = match mac {
        "aloha" => &["recv", "COL", "HDX", "RNG"],
        "linear" => &["recv"],
        _ => &["recv", "RNG"],
    };
    for reason in expect {
        assert!(reasons.get(*reason).copied().unwrap_or(0) > 0, "{mac}: no {reason} in {reasons:?}");
    }
    // The summary's ledger agrees with the trace.
    let rec = &summary["network"]["receptions"];
    let total: u64 = reasons.values().sum();
    assert_eq!(rec["received"].as_u64().unwrap(), reasons["recv"]);
    assert_eq!(rec["received"].as_u64().unwrap() + rec["lost"].as_u64().unwrap(), total);
    assert_eq!(rec["audience"].as_u64().unwrap(), total + pending);
    fs::remove_dir_all(dir).ok();
}
