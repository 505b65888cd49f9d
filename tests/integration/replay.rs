//! `traffic: replay("file.csv")`: trace-driven traffic. Packets are offered
//! at the file's times (to the nanosecond), by the file's nodes, relative
//! to the file that names it, and bad files are refused with the CSV's
//! file, line and column (exit 2, no output).

use crate::common;

use std::fs;
use std::path::{Path, PathBuf};

const SCN: &str = r#"(
    name: "replay-probe",
    seed: 1,
    duration_s: 20.0,
    modem: include("MODEM"),
    mac: (kind: aloha),
    nodes: [
        (position_m: (0.0, 0.0, 10.0)),
        (position_m: (300.0, 0.0, 10.0)),
        (position_m: (0.0, 300.0, 10.0)),
    ],
    traffic: replay("data/trace.csv"),
    output: (plots: false),
)
"#;

const CSV: &str = "time_s,src,dst,bits
# unsorted on purpose: node 2's packets are offered in time order
5.000000001,2,0,200
1.25,1,0,800
0.5,2,1,400
30.0,1,0,800
";

/// A scenario in `dir/sub/` naming `data/trace.csv` (so `dir/sub/data/`).
fn setup(tag: &str, csv: &str, edit: impl Fn(&str) -> String) -> (PathBuf, PathBuf) {
    let dir = common::tempdir(&format!("replay-{tag}"));
    let sub = dir.join("sub");
    fs::create_dir_all(sub.join("data")).unwrap();
    fs::write(sub.join("data/trace.csv"), csv).unwrap();
    let modem = common::root().join("models/modem_4096.ron");
    let text = edit(&SCN.replace("MODEM", modem.to_str().unwrap()));
    fs::write(sub.join("scenario.ron"), text).unwrap();
    (dir, sub.join("scenario.ron"))
}

fn run(file: &Path, out: &Path, extra: &[&str]) -> (i32, String) {
    let mut args = vec!["run", file.to_str().unwrap(), "--quiet", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = common::mauv(&args);
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stderr).to_string())
}

#[test]
fn packets_are_offered_at_the_files_times_by_its_nodes() {
    let (dir, file) = setup("good", CSV, |s| s.to_string());
    let out = dir.join("out");
    // Run from the repository root: the path is relative to the scenario.
    let (code, stderr) = run(&file, &out, &[]);
    assert_eq!(code, 0, "{stderr}");
    let trace = fs::read_to_string(out.join("trace.tr")).unwrap();
    let offered: Vec<&str> = trace.lines().filter(|l| l.starts_with("s ") && l.contains(" AGT ")).collect();
    let want = [
        "s 0.500000000 _2_ AGT --- p0 DATA 400 [2 -> 1]",
        "s 1.250000000 _1_ AGT --- p1 DATA 800 [1 -> 0]",
        "s 5.000000001 _2_ AGT --- p2 DATA 200 [2 -> 0]",
    ];
    assert_eq!(offered, want, "the row after duration_s never happens");
    let s: serde_json::Value = serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["network"]["packets_generated"], 3);
    assert_eq!(s["network"]["data_delivered"], 3, "three lone packets over 300 m");
    fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_replay_named_by_set_is_relative_to_the_scenario_file() {
    let (dir, file) = setup("set", CSV, |s| s.replace("traffic: replay(\"data/trace.csv\"),", ""));
    fs::rename(dir.join("sub/data/trace.csv"), dir.join("sub/other.csv")).unwrap();
    let (code, stderr) = run(&file, &dir.join("out"), &["--set", "traffic=replay(\"other.csv\")"]);
    assert_eq!(code, 0, "{stderr}");
    fs::remove_dir_all(&dir).ok();
}

fn assert_bad(tag: &str, csv: &str, edit: impl Fn(&str) -> String, expect: &[&str]) {
    let (dir, file) = setup(tag, csv, edit);
    let out = dir.join("out");
    let (code, stderr) = run(&file, &out, &[]);
    assert_eq!(code, 2, "{tag}: {stderr}");
    assert!(!out.exists(), "{tag}: an output directory was written");
    assert_eq!(stderr.trim().lines().count(), 1, "{tag}: one message: {stderr}");
    for e in expect {
        assert!(stderr.contains(e), "{tag}: expected `{e}` in: {stderr}");
    }
    fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_rows_name_the_csv_line_and_column() {
    let bad = CSV.replace("1.25,1,0,800", "1.25,1,5,800");
    assert_bad("node", &bad, |s| s.to_string(), &["sub/data/trace.csv:4:8: dst: no node 5 (the scenario has 3)"]);
    let bad = CSV.replace("0.5,2,1,400", "0.5,2,1,4OO");
    assert_bad("bits", &bad, |s| s.to_string(), &["trace.csv:5:9: bits: expected a whole number, got `4OO`"]);
    assert_bad("header", "time,src,dst,bits\n", |s| s.to_string(), &["trace.csv:1:1: unknown column `time`"]);
}

#[test]
fn a_missing_file_or_a_misspelt_replay_is_located_in_the_scenario() {
    assert_bad(
        "missing",
        CSV,
        |s| s.replace("data/trace.csv", "data/nope.csv"),
        &["scenario.ron:12:21", "replay(\"data/nope.csv\"): cannot read", "nope.csv"],
    );
    assert_bad(
        "name",
        CSV,
        |s| s.replace("replay(", "replya("),
        &["scenario.ron:12:14", "expected replay(\"file.csv\")"],
    );
    assert_bad("two", CSV, |s| s.replace("replay(\"data/trace.csv\")", "replay(\"a\", \"b\")"), &["scenario.ron:12:"]);
}
