//! What `mauv run` prints: a line per run, or for a comparison (`compare`)
//! a side-by-side table of the two runs on the same seed; then where the
//! outputs are.

use std::path::Path;

use super::summary::Summary;

fn opt(v: Option<f64>, digits: usize, unit: &str) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.digits$}{unit}"),
        _ => "-".to_string(),
    }
}

fn delivery(s: &Summary) -> String {
    let n = &s.network;
    format!("{} ({}/{})", opt(n.delivery_ratio, 3, ""), n.data_delivered, n.packets_generated)
}

/// Where a run's outputs are, for the last lines of the report.
pub struct Written<'a> {
    /// Output directory.
    pub dir: &'a Path,
    /// The view, if written.
    pub view: Option<&'a Path>,
    /// Whether plots were written.
    pub plots: bool,
    /// Wall time of the whole command, s.
    pub wall_s: f64,
}

/// The report of one run, or of a run and its compared run.
pub fn run_report(s: &Summary, label: Option<&str>, compared: Option<(&str, &Summary)>, w: &Written) -> String {
    let mut out = String::new();
    let n = &s.network;
    match compared {
        None => {
            out.push_str(&format!(
                "{}: {} s simulated in {:.3} s wall, {} events; delivered {}/{} packets ({}), {:.1} bit/s; digest {}\n",
                s.scenario,
                s.sim_time_s,
                s.wall_time_s,
                s.events,
                n.data_delivered,
                n.packets_generated,
                opt(n.delivery_ratio.map(|r| 100.0 * r), 1, " %"),
                n.throughput_bps,
                s.digest
            ));
            let (f, l) = (&s.formation, &s.localization);
            if let (Some(e), Some(r)) = (l.mean_error_m, f.mean_region_error_m) {
                out.push_str(&format!(
                    "  localization error {e:.3} m; region error {r:.3} m, in region {}, shape error {}, min separation {}\n",
                    opt(f.time_in_region_fraction.map(|x| 100.0 * x), 1, " %"),
                    opt(f.mean_shape_error_m, 3, " m"),
                    opt(f.min_separation_m, 2, " m"),
                ));
            }
        }
        Some((clabel, c)) => {
            let a = label.unwrap_or("this run");
            out.push_str(&format!(
                "{}: {} s simulated twice on seed {} ({a} / {clabel}), {} + {} events, {:.2} s wall in all\n",
                s.scenario, s.sim_time_s, s.seed, s.events, c.events, w.wall_s
            ));
            let width = a.len().max(clabel.len()).max(16);
            let row = |name: &str, x: String, y: String| format!("  {name:<26}{x:<width$}  {y}\n");
            out.push_str(&row("", a.to_string(), clabel.to_string()));
            out.push_str(&row("delivery", delivery(s), delivery(c)));
            let (la, lb) = (s.localization.mean_error_m, c.localization.mean_error_m);
            let gain = match (la, lb) {
                (Some(x), Some(y)) if y > 0.0 => format!("  ({:+.1} %)", 100.0 * (x / y - 1.0)),
                _ => String::new(),
            };
            out.push_str(&row("localization error", opt(la, 3, " m"), opt(lb, 3, " m") + &gain));
            // A length in metres, of this run and of the compared one.
            let metres = |name: &str, digits: usize, of: fn(&Summary) -> Option<f64>| {
                row(name, opt(of(s), digits, " m"), opt(of(c), digits, " m"))
            };
            out.push_str(&metres("  dead reckoning alone", 3, |r| r.localization.uncompensated_mean_error_m));
            out.push_str(&metres("region error", 3, |r| r.formation.mean_region_error_m));
            out.push_str(&metres("shape error", 3, |r| r.formation.mean_shape_error_m));
            out.push_str(&metres("min separation", 2, |r| r.formation.min_separation_m));
            out.push_str(&row(
                "lost receptions",
                format!("{} of {}", n.receptions.lost, n.receptions.audience),
                format!("{} of {}", c.network.receptions.lost, c.network.receptions.audience),
            ));
            out.push_str(&format!("  digest {}\n", s.digest));
        }
    }
    let d = w.dir.display();
    let mut files = format!("  outputs in {d}/: summary.json, trace and time series");
    if w.plots {
        files.push_str(", plots (*.svg)");
    }
    if compared.is_some() {
        files.push_str(&format!("; the compared run in {d}/compare/"));
    }
    out.push_str(&files);
    out.push('\n');
    if let Some(v) = w.view {
        out.push_str(&format!("  viewer: {} (open it in a web browser)\n", v.display()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comparison_table_has_both_columns_and_the_gain() {
        let mut a = Summary { scenario: "q".into(), seed: 1, ..Summary::default() };
        a.localization.mean_error_m = Some(0.15);
        a.network.delivery_ratio = Some(0.5);
        a.network.data_delivered = 4;
        a.network.packets_generated = 8;
        a.formation.min_separation_m = Some(3.0);
        let mut b = a.clone();
        b.localization.mean_error_m = Some(0.25);
        b.formation.min_separation_m = Some(2.5);
        let w = Written { dir: Path::new("out/q"), view: Some(Path::new("out/q/view.html")), plots: true, wall_s: 0.5 };
        let r = run_report(&a, Some("with RBF"), Some(("without RBF", &b)), &w);
        assert!(r.contains("with RBF") && r.contains("without RBF"), "{r}");
        assert!(r.contains("0.150 m") && r.contains("0.250 m  (-40.0 %)"), "{r}");
        assert!(r.contains("0.500 (4/8)"), "{r}");
        let sep = r.lines().find(|l| l.trim_start().starts_with("min separation")).unwrap();
        assert!(sep.contains("3.00 m") && sep.ends_with("  2.50 m"), "{sep}");
        assert!(r.lines().any(|l| l.trim_start().starts_with("shape error") && l.ends_with("  -")), "{r}");
        assert!(r.contains("viewer: out/q/view.html"), "{r}");
    }
}
