//! Golden digests: every shipped experiment that runs in seconds has its
//! digest at the default seed committed in `tests/golden/<name>.digest`.
//! A change to any result changes the digest and fails this test.
//!
//! To accept a deliberate change, re-bless and commit the new files:
//!
//! ```text
//! MAUV_BLESS=1 cargo test --test golden
//! ```
//!
//! Experiments too long for CI are listed, with a reason, in
//! `tests/golden/SKIP` (one `file.ron  reason` per line).

mod common;

use std::fs;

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
    let skip = skipped();
    let mut failures = Vec::new();
    for name in experiments() {
        if skip.contains(&name) {
            continue;
        }
        let stem = name.trim_end_matches(".ron");
        let golden = common::root().join("tests/golden").join(format!("{stem}.digest"));
        let s = common::simulate(&common::experiment(&name), &[]);
        // Every shipped experiment keeps its ratios in [0, 1] and closes
        // its packet ledger (DESIGN §6).
        let n = &s.network;
        if n.packets_generated != n.data_delivered + n.drops.total() + n.packets_in_flight {
            failures.push(format!("{name}: packet ledger does not close: {n:?}"));
        }
        let mut bad = Vec::new();
        ratios(&serde_json::to_value(&s).unwrap(), &name, &mut bad);
        failures.extend(bad);
        if bless {
            fs::write(&golden, format!("{}\n", s.digest)).unwrap();
            continue;
        }
        match fs::read_to_string(&golden) {
            Ok(want) if want.trim() == s.digest => {}
            Ok(want) => failures.push(format!("{name}: digest {} != golden {}", s.digest, want.trim())),
            Err(_) => failures.push(format!("{name}: no golden digest at {}", golden.display())),
        }
    }
    assert!(
        failures.is_empty(),
        "{}\nIf the change is deliberate, bless it: MAUV_BLESS=1 cargo test --test golden (and commit tests/golden/)",
        failures.join("\n")
    );
}
