//! Same scenario and seed ⇒ identical bytes; another seed ⇒ another digest.

use crate::common;

use std::fs;

fn strip_wall_time(json: &str) -> String {
    json.lines().filter(|l| !l.trim_start().starts_with("\"wall_time_s\"")).collect::<Vec<_>>().join("\n")
}

#[test]
fn network_run_twice_is_byte_identical() {
    let a = common::tempdir("det-a");
    let b = common::tempdir("det-b");
    let c = common::tempdir("det-c");
    let q = common::experiment("network_basics.ron");
    let q = q.to_str().unwrap();
    for (dir, seed) in [(&a, None), (&b, None), (&c, Some("2"))] {
        let mut args = vec!["run", q, "--quiet", "--out", dir.to_str().unwrap()];
        if let Some(s) = seed {
            args.extend(["--seed", s]);
        }
        let out = common::mauv(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let sa = fs::read_to_string(a.join("summary.json")).unwrap();
    let sb = fs::read_to_string(b.join("summary.json")).unwrap();
    let sc = fs::read_to_string(c.join("summary.json")).unwrap();
    assert_eq!(strip_wall_time(&sa), strip_wall_time(&sb));
    assert_eq!(fs::read(a.join("trace.tr")).unwrap(), fs::read(b.join("trace.tr")).unwrap());
    for f in ["network_timeseries.csv", "scene.json", "view.html"] {
        assert_eq!(fs::read(a.join(f)).unwrap(), fs::read(b.join(f)).unwrap(), "{f}");
    }
    let digest = |s: &str| {
        let v: serde_json::Value = serde_json::from_str(s).unwrap();
        v["digest"].as_str().unwrap().to_string()
    };
    assert_eq!(digest(&sa), digest(&sb));
    assert_ne!(digest(&sa), digest(&sc), "another seed must give another digest");
    assert!(!a.join("trace.tr.partial").exists());
    for d in [a, b, c] {
        fs::remove_dir_all(d).ok();
    }
}

#[test]
fn in_memory_and_cli_runs_agree() {
    let s = common::simulate(&common::experiment("network_basics.ron"), &[]);
    let dir = common::tempdir("det-mem");
    let out = common::mauv(&["run", "experiments/network_basics.ron", "--quiet", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["digest"].as_str().unwrap(), s.digest);
    assert_eq!(v["events"].as_u64().unwrap(), s.events);
    fs::remove_dir_all(dir).ok();
}
