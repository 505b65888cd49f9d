//! `mauv verify GOLDEN.ron` and `mauv run --expect-digest`: a golden file
//! with one deliberately wrong digest fails (exit 1) naming that entry and
//! showing old and new; `--bless` rewrites it with the digests `mauv run`
//! itself reports, after which it passes; bad golden files exit 2 with a
//! location; `--expect-digest` passes and fails on the digest.

use crate::common;

use std::fs;
use std::path::Path;

fn run_digest(scenario: &str, sets: &[&str], dir: &Path) -> (String, serde_json::Value) {
    let mut args = vec!["run", scenario, "--quiet", "--out", dir.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    let out = common::mauv(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    (v["digest"].as_str().unwrap().to_string(), v)
}

fn golden(dir: &Path, digests: [&str; 2]) -> std::path::PathBuf {
    let exp = common::root().join("experiments");
    let text = format!(
        r#"// A user's golden file.
Golden(entries: [
    (
        name: "basics-short",
        scenario: "{}",
        set: ["duration_s=200.0"],
        digest: "{}",
        figures: {{"network.delivery_ratio": 0.0, "events": 0}},
    ),
    (
        scenario: "{}",
        set: ["duration_s=150.0", "mac.kind=contending"],
        seed: 4,
        digest: "{}",
    ),
])
"#,
        exp.join("network_basics.ron").display(),
        digests[0],
        exp.join("single_link.ron").display(),
        digests[1]
    );
    let p = dir.join("golden.ron");
    fs::write(&p, text).unwrap();
    p
}

#[test]
fn verify_names_the_changed_entry_and_bless_rewrites_the_file() {
    let dir = common::tempdir("verify");
    let (d0, s0) = run_digest("experiments/network_basics.ron", &["duration_s=200.0"], &dir.join("a"));
    let (d1, _) = run_digest(
        "experiments/single_link.ron",
        &["duration_s=150.0", "mac.kind=contending", "seed=4"],
        &dir.join("b"),
    );
    assert_ne!(d0, d1);
    let wrong = "0".repeat(64);
    let p = golden(&dir, [&d0, &wrong]);
    let ps = p.to_str().unwrap();

    let out = common::mauv(&["verify", ps]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stdout}{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    // The first entry's digest matches, but its figures were placeholders.
    assert!(lines[0].starts_with("CHANGED  basics-short (seed 1)"), "{stdout}");
    assert!(lines[0].contains("digest") && lines[0].contains("(same)"), "{stdout}");
    let ratio = s0["network"]["delivery_ratio"].as_f64().unwrap();
    assert!(
        lines[0].contains(&format!("network.delivery_ratio 0 -> {}", mauv::verify::figure_text(ratio))),
        "{stdout}"
    );
    // The second is named by its file and overrides, with old and new digest.
    assert!(lines[1].starts_with("CHANGED  single_link [duration_s=150.0, mac.kind=contending] (seed 4)"), "{stdout}");
    assert!(lines[1].contains(&format!("digest {} -> {}", &wrong[..16], &d1[..16])), "{stdout}");
    assert!(stderr.contains("2 of 2 entries differ"), "{stderr}");
    assert_eq!(fs::read_to_string(&p).unwrap(), fs::read_to_string(golden(&dir, [&d0, &wrong])).unwrap());

    let out = common::mauv(&["verify", ps, "--bless", "--jobs", "2"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let text = fs::read_to_string(&p).unwrap();
    assert!(text.starts_with("// A user's golden file.\n"), "{text}");
    assert!(text.contains(&format!("digest: \"{d0}\"")) && text.contains(&format!("digest: \"{d1}\"")), "{text}");
    assert!(text.contains("seed: 1,") && text.contains("seed: 4,"));
    // The second entry had no figures: it gets the default ones.
    assert_eq!(text.matches("\"network.frames_sent\"").count(), 1, "{text}");
    assert!(text.contains(&format!("\"network.delivery_ratio\": {},", mauv::verify::figure_text(ratio))));

    let out = common::mauv(&["verify", ps]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(stdout.lines().all(|l| l.starts_with("ok ") || l.contains("all as expected")), "{stdout}");

    // A digest changed by hand is named again.
    let flipped = format!("{}{}", if d1.starts_with('a') { 'b' } else { 'a' }, &d1[1..]);
    fs::write(&p, text.replace(&d1, &flipped)).unwrap();
    let out = common::mauv(&["verify", ps]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1));
    assert!(stdout.lines().nth(1).unwrap().starts_with("CHANGED  single_link"), "{stdout}");
    assert!(stdout.lines().next().unwrap().starts_with("ok       basics-short"), "{stdout}");
    fs::remove_dir_all(dir).ok();
}

#[test]
fn bad_golden_files_exit_2_with_a_location() {
    let dir = common::tempdir("verify-bad");
    let p = dir.join("g.ron");
    fs::write(&p, "Golden(entries: [(scenario: \"x.ron\", digets: \"\")])\n").unwrap();
    let out = common::mauv(&["verify", p.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("g.ron:1:") && err.contains("digets"), "{err}");
    // A missing scenario names the entry.
    fs::write(&p, "Golden(entries: [(name: \"mine\", scenario: \"nowhere.ron\")])\n").unwrap();
    let out = common::mauv(&["verify", p.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("entries[0] (mine)") && err.contains("nowhere.ron"), "{err}");
    // A digest that is not one.
    fs::write(&p, "Golden(entries: [(scenario: \"nowhere.ron\",\n digest: \"abc\")])\n").unwrap();
    let out = common::mauv(&["verify", p.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("g.ron:2:") && err.contains("not 64 hex digits"), "{err}");
    fs::remove_dir_all(dir).ok();
}

#[test]
fn run_expect_digest() {
    let dir = common::tempdir("expect-digest");
    let d = dir.to_str().unwrap();
    let (digest, _) = run_digest("experiments/network_basics.ron", &["duration_s=100.0"], &dir);
    let args = |x: &str| {
        let v: Vec<String> =
            ["run", "experiments/network_basics.ron", "--out", d, "--set", "duration_s=100.0", "--expect-digest", x]
                .iter()
                .map(|s| s.to_string())
                .collect();
        v
    };
    let run = |x: &str| {
        let a = args(x);
        common::mauv(&a.iter().map(|s| s.as_str()).collect::<Vec<_>>())
    };
    let out = run(&digest.to_uppercase());
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("digest as expected"));
    let other = "f".repeat(64);
    let out = run(&other);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains(&digest) && err.contains(&other), "{err}");
    // The outputs are written all the same (they are what differs).
    assert!(dir.join("summary.json").exists());
    let out = run("12ab");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("64 hex digits"));
    fs::remove_dir_all(dir).ok();
}
