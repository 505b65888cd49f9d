//! Golden digests: every shipped experiment that runs in seconds has an
//! entry (scenario, seed, digest and a few summary figures) in
//! `tests/golden/experiments.ron`, checked with `mauv verify`'s own code.
//! A change to any result changes a digest and fails this test, naming the
//! experiment and what changed.
//!
//! To accept a deliberate change, re-bless and commit the file (its diff
//! shows the figures that moved):
//!
//! ```text
//! MAUV_BLESS=1 cargo test --test golden      # or: mauv verify tests/golden/experiments.ron --bless
//! ```
//!
//! Blessing also adds an entry for a new experiment. Experiments too long
//! for CI are listed, with a reason, in `tests/golden/SKIP` (one
//! `file.ron  reason` per line).

mod common;

use std::fs;

use mauv::verify::{self, GoldenEntry, VerifyOptions};

fn skipped() -> Vec<String> {
    fs::read_to_string(common::root().join("tests/golden/SKIP"))
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| l.split_whitespace().next().unwrap().to_string())
        .collect()
}

/// Scenario experiments (sweep files are checked by the sweep tests).
fn experiments() -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(common::root().join("experiments"))
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".ron"))
        .filter(|n| {
            let text = fs::read_to_string(common::root().join("experiments").join(n)).unwrap();
            !text.contains("Sweep(") && !text.contains("base:")
        })
        .collect();
    v.sort();
    v
}

/// Every `*_ratio`, `*_fraction` and `normalized_throughput` outside [0, 1].
fn ratios(v: &serde_json::Value, path: &str, bad: &mut Vec<String>) {
    if let serde_json::Value::Object(m) = v {
        for (k, x) in m {
            let p = format!("{path}.{k}");
            let ratio = k.ends_with("_ratio") || k.ends_with("_fraction") || k == "normalized_throughput";
            if let (true, Some(f)) = (ratio, x.as_f64()) {
                if !(0.0..=1.0).contains(&f) {
                    bad.push(format!("{p} = {f} is outside [0, 1]"));
                }
            }
            ratios(x, &p, bad);
        }
    }
}

#[test]
fn golden_digests() {
    let bless = std::env::var("MAUV_BLESS").is_ok_and(|v| v == "1");
    let path = common::root().join("tests/golden/experiments.ron");
    let mut g = verify::load(&path).expect("the golden file loads");
    let skip = skipped();
    let mut missing = Vec::new();
    for name in experiments() {
        let rel = format!("../../experiments/{name}");
        if skip.contains(&name) || g.entries.iter().any(|e| e.scenario == rel && e.set.is_empty()) {
            continue;
        }
        missing.push(name.clone());
        g.entries.push(GoldenEntry {
            name: Some(name.trim_end_matches(".ron").to_string()),
            scenario: rel,
            set: Vec::new(),
            seed: None,
            digest: String::new(),
            figures: Default::default(),
        });
    }
    if !bless {
        assert!(
            missing.is_empty(),
            "no golden entry for {missing:?}: add one with MAUV_BLESS=1 cargo test --test golden (or list it in tests/golden/SKIP)"
        );
    }
    let report = verify::verify_entries(&path, &g, &VerifyOptions { bless, jobs: None }).expect("entries load");
    let lines: Vec<String> = report.entries.iter().map(|e| e.line()).collect();
    assert_eq!(report.failures(), 0, "{}", lines.join("\n"));
    // Every shipped experiment keeps its ratios in [0, 1] and closes its
    // packet ledger (DESIGN §6).
    let mut bad = Vec::new();
    for e in &report.entries {
        let s = e.summary.as_ref().expect("a run that did not fail has its summary");
        let n = &s.network;
        if n.packets_generated != n.data_delivered + n.drops.total() + n.packets_in_flight {
            bad.push(format!("{}: packet ledger does not close: {n:?}", e.name));
        }
        ratios(&serde_json::to_value(s.as_ref()).unwrap(), &e.name, &mut bad);
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    if !bless {
        assert_eq!(
            report.mismatches(),
            0,
            "{}\nIf the change is deliberate, bless it: MAUV_BLESS=1 cargo test --test golden (and commit tests/golden/experiments.ron)",
            lines.join("\n")
        );
    }
}
