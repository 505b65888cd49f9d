//! `mauv maneuver` through the binary: outputs, printed figures, and the
//! exit-code contract for bad input (2) and blow-ups (1).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const HEADER: &str = "t,x,y,z,phi,theta,psi,u,v,w,p,q,r,rudder,stern,rpm";

fn remus_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models/remus100.ron")
}

fn remus_text() -> String {
    std::fs::read_to_string(remus_path()).unwrap()
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mauv-vehicle-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn maneuver(model: &Path, args: &[&str], out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mauv"))
        .arg("maneuver")
        .arg(model)
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn rows(csv: &Path) -> Vec<Vec<f64>> {
    let t = std::fs::read_to_string(csv).unwrap();
    let mut lines = t.lines();
    assert_eq!(lines.next(), Some(HEADER));
    lines.map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect()).collect()
}

/// The number following `key` in `s`.
fn number_after(s: &str, key: &str) -> f64 {
    let i = s.find(key).unwrap_or_else(|| panic!("`{key}` not in {s}")) + key.len();
    let rest = s[i..].trim_start();
    let end = rest.find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-')).unwrap_or(rest.len());
    rest[..end].parse().unwrap_or_else(|_| panic!("no number after `{key}` in {s}"))
}

#[test]
fn straight_run_writes_rows_a_track_and_the_steady_speed() {
    let d = dir("straight");
    let out = d.join("straight.csv");
    let o = maneuver(&remus_path(), &["--rpm", "1525", "--duration", "30"], &out);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let r = rows(&out);
    assert_eq!(r.len(), 31);
    for (i, row) in r.iter().enumerate() {
        assert_eq!(row.len(), 16);
        assert_eq!(row[0], i as f64);
    }
    assert!(r[0][1..].iter().all(|&x| x == 0.0), "starts from rest at the origin");
    let last = &r[30];
    assert!((last[7] - 2.55).abs() < 0.05, "u = {}", last[7]);
    assert!((last[15] - 1525.0).abs() < 1e-6, "rpm reaches 1525: {}", last[15]);
    let svg = std::fs::read_to_string(d.join("straight.svg")).unwrap();
    assert!(svg.starts_with(mauv::output::plot::SVG_MARKER) && svg.contains("<svg") && svg.contains("track"));
    assert!(!d.join("straight.csv.partial").exists());
    let stdout = text(&o.stdout);
    let u = number_after(&stdout, "surge u =");
    assert!((u - 2.55).abs() < 0.05, "{stdout}");
    // Bit-reproducible: the same command writes the same bytes.
    let again = d.join("again.csv");
    assert!(maneuver(&remus_path(), &["--rpm", "1525", "--duration", "30"], &again).status.success());
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
    std::fs::remove_dir_all(&d).unwrap();
}

/// The fitted diameter and the measured period of the last full turn agree
/// with the kinematic relations D = 2U/|r| and T = 2π/|r| of the final
/// state in the CSV.
#[test]
fn turning_circle_reports_diameter_and_period() {
    let d = dir("turn");
    let out = d.join("turn.csv");
    let o =
        maneuver(&remus_path(), &["--rpm", "1525", "--rudder-deg", "15", "--duration", "100", "--dt", "0.05"], &out);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    let diameter = number_after(&stdout, "diameter");
    let period = number_after(&stdout, "period");
    let last = rows(&out).pop().unwrap();
    let (u, v, r) = (last[7], last[8], last[12]);
    let speed = (u * u + v * v).sqrt();
    let two_pi = 2.0 * std::f64::consts::PI;
    assert!(r > 0.0, "starboard turn");
    assert!((diameter - 2.0 * speed / r).abs() < 0.02 * diameter, "{stdout}");
    assert!((period - two_pi / r).abs() < 0.02 * period, "{stdout}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_current_carries_the_vehicle_and_a_malformed_current_is_rejected() {
    let d = dir("current");
    let out = d.join("c.csv");
    // Propeller off, 0.5 m/s toward the east (90°): the vehicle drifts east.
    let o = maneuver(&remus_path(), &["--rpm", "0", "--current", "0.5@90", "--duration", "60"], &out);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let last = rows(&out).pop().unwrap();
    assert!(last[2] > 15.0 && last[2] < 30.0, "y = {}", last[2]);
    assert!(last[1].abs() < 0.5, "x = {}", last[1]);
    for bad in ["0.5", "fast@90", "0.5@east", "-1@90"] {
        let o = maneuver(&remus_path(), &["--rpm", "0", "--current", bad], &out);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", text(&o.stderr));
        assert!(text(&o.stderr).contains("current") || text(&o.stderr).contains("SPEED@DIR"));
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn zigzag_reverses_the_rudder_and_reports_overshoots() {
    let d = dir("zigzag");
    let out = d.join("z.csv");
    let o = maneuver(&remus_path(), &["--rpm", "1525", "--zigzag", "10", "--duration", "60"], &out);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(stdout.contains("zigzag 10/10") && stdout.contains("overshoot"), "{stdout}");
    let rudder: Vec<f64> = rows(&out).iter().map(|r| r[13]).collect();
    let limit = 10f64.to_radians() + 1e-12;
    assert!(rudder.iter().all(|d| d.abs() <= limit));
    assert!(rudder.iter().any(|&d| d > 0.9 * limit) && rudder.iter().any(|&d| d < -0.9 * limit));
    // The heading swings both ways past ±10°.
    let psi: Vec<f64> = rows(&out).iter().map(|r| r[6].to_degrees()).collect();
    assert!(psi.iter().any(|&p| p > 10.0) && psi.iter().any(|&p| p < -10.0));
    let o = maneuver(&remus_path(), &["--rpm", "1525", "--zigzag", "10", "--rudder-deg", "5"], &out);
    assert_eq!(o.status.code(), Some(2));
    std::fs::remove_dir_all(&d).unwrap();
}

/// Write the REMUS file with `from` replaced by `to`; return its path and
/// the 1-based line of the replacement.
fn edited_model(d: &Path, from: &str, to: &str) -> (PathBuf, usize) {
    let t = remus_text();
    let at = t.find(from).unwrap_or_else(|| panic!("`{from}` not in the model"));
    let line = 1 + t[..at].matches('\n').count();
    let p = d.join("bad.ron");
    std::fs::write(&p, t.replacen(from, to, 1)).unwrap();
    (p, line)
}

#[test]
fn bad_model_files_exit_2_with_location_and_field_path() {
    let d = dir("badmodel");
    let out = d.join("o.csv");
    let cases = [
        ("oswald_efficiency: 0.7,", "oswald_efficiency: 0.7, osvald: 1.0,", "osvald"),
        ("mean_density_kg_m3: 1026.0", "mean_density_kg_m3: -1026.0", "hull.mean_density_kg_m3"),
        ("length_m: 1.6", "length_m: 0.0", "hull.length_m"),
        ("angle_max_deg: 15.0", "angle_max_deg: -20.0", "rudder.angle_max_deg"),
        ("density_kg_m3: 1026.0,       // rho", "density_kg_m3: \"dense\",", "water.density_kg_m3"),
        ("x_m: -0.8", "x_m: 0.0", "rudder.x_m"),
    ];
    for (from, to, field) in cases {
        let (model, line) = edited_model(&d, from, to);
        let o = maneuver(&model, &["--rpm", "1000"], &out);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{to}: {err}");
        assert!(err.contains(&format!("bad.ron:{line}:")), "{to}: expected line {line}: {err}");
        assert!(err.contains(field), "{to}: expected `{field}`: {err}");
        assert!(!out.exists());
    }
    // Out-of-order limits say so.
    let (model, _) = edited_model(&d, "angle_max_deg: 15.0", "angle_max_deg: -20.0");
    assert!(text(&maneuver(&model, &["--rpm", "1000"], &out).stderr).contains("out of order"));
    // Syntax error and missing file.
    let (model, line) = edited_model(&d, "cb_m: (0.0, 0.0, 0.0),", "cb_m: (0.0, 0.0 0.0),");
    let o = maneuver(&model, &["--rpm", "1000"], &out);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains(&format!("bad.ron:{line}:")), "{}", text(&o.stderr));
    let o = maneuver(&d.join("nope.ron"), &["--rpm", "1000"], &out);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("nope.ron"));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_options_exit_2() {
    let d = dir("badopts");
    let out = d.join("o.csv");
    for args in [
        &["--rpm", "3000"][..],
        &["--rpm", "1000", "--rudder-deg", "95"],
        &["--rpm", "1000", "--dt", "0.5"],
        &["--rpm", "1000", "--dt", "0.02", "--every", "0.03"],
        &["--rpm", "1000", "--duration", "-5"],
        &["--rpm", "1000", "--integrator", "rk45"],
        &["--rpm", "1000", "--zigzag", "95"],
    ] {
        let o = maneuver(&remus_path(), args, &out);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
        assert!(!out.exists());
    }
    // Negative angles are values, not flags; Euler is selectable.
    let o = maneuver(
        &remus_path(),
        &["--rpm", "1000", "--rudder-deg", "-5", "--stern-deg", "-3", "--duration", "5", "--integrator", "euler"],
        &out,
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("euler"));
    std::fs::remove_dir_all(&d).unwrap();
}

/// A state beyond the model's physical bounds ends the run with exit 1,
/// naming the vehicle and the time; the rows so far are kept only in
/// FILE.csv.partial, marked incomplete, and stale outputs are removed.
#[test]
fn a_blow_up_exits_1_and_leaves_only_a_marked_partial_file() {
    let d = dir("blowup");
    let out = d.join("run.csv");
    // Outputs of an earlier run (mauv's own: the CSV header, the SVG
    // marker), which the failure must not leave looking current.
    std::fs::write(&out, format!("{HEADER}\nstale\n")).unwrap();
    std::fs::write(d.join("run.svg"), format!("{}stale", mauv::output::plot::SVG_MARKER)).unwrap();
    let (model, _) = edited_model(&d, "max_speed_mps: 10.0", "max_speed_mps: 1.0");
    let o = maneuver(&model, &["--rpm", "1525", "--duration", "30"], &out);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("REMUS 100") && err.contains("t = ") && err.contains("speed"), "{err}");
    let t = number_after(&err, "t =");
    assert!(t > 0.0 && t < 5.0, "{err}");
    assert!(!out.exists() && !d.join("run.svg").exists());
    let partial = std::fs::read_to_string(d.join("run.csv.partial")).unwrap();
    assert!(partial.starts_with(HEADER));
    assert!(partial.trim_end().lines().last().unwrap().starts_with("# INCOMPLETE"));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn the_heavy_model_runs() {
    let d = dir("heavy");
    let out = d.join("h.csv");
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/heavy_auv.ron");
    let o = maneuver(&model, &["--rpm", "700", "--duration", "60"], &out);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let u = number_after(&text(&o.stdout), "surge u =");
    assert!((u - 2.0).abs() < 0.1, "{u}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// `--set` edits the model for one run: the closed-form cross-flow
/// integral turns tighter than the shipped 21-strip sum; an override that
/// names no field, or a value the model rejects, is bad input (exit 2)
/// naming the argument or the field. A fin command beyond the fin's stop
/// runs, and the report says the fin rests on its stop.
#[test]
fn set_overrides_model_fields_and_a_command_beyond_the_stop_is_noted() {
    let d = dir("set");
    let out = d.join("s.csv");
    let turn = ["--rpm", "1525", "--rudder-deg", "15", "--duration", "100"];
    let o = maneuver(&remus_path(), &turn, &out);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let shipped = number_after(&text(&o.stdout), "diameter");
    let exact: Vec<&str> = ["--set", "hull.crossflow_integration=exact"].iter().chain(turn.iter()).copied().collect();
    let o = maneuver(&remus_path(), &exact, &out);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let tighter = number_after(&text(&o.stdout), "diameter");
    assert!(tighter < 0.95 * shipped && tighter > 0.9 * shipped, "{tighter} vs {shipped}");
    for (set, says) in [
        ("hull.no_such_field.x=1", "no_such_field"),
        ("hull.crossflow_integration=strips(intervals: 0, end_weight: 1.0)", "hull.crossflow_integration.intervals"),
        ("hull.lift_curve=quadratic", "lift_curve"),
    ] {
        let bad = d.join("bad.csv");
        let o = maneuver(&remus_path(), &["--set", set, "--rpm", "1525"], &bad);
        assert_eq!(o.status.code(), Some(2), "{set}: {}", text(&o.stderr));
        assert!(text(&o.stderr).contains(says), "{set}: {}", text(&o.stderr));
        assert!(!bad.exists());
    }
    let o = maneuver(&remus_path(), &["--rpm", "1525", "--rudder-deg", "20", "--duration", "10"], &out);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("rests on its stop"), "{}", text(&o.stdout));
    let rudder_max = rows(&out).iter().map(|r| r[13]).fold(f64::MIN, f64::max);
    assert_eq!(rudder_max, 15f64.to_radians(), "the fin stops at 15 deg");
    std::fs::remove_dir_all(&d).unwrap();
}
