//! The network time series: per time bin counts, as CSV and plots.

use std::path::Path;

use super::atomic_write;
use super::dir::OutDir;
use super::plot::{write_svg, Chart, Series, Style};
use crate::Error;

/// Names of the loss reasons in [`NetBin::lost`] order.
const LOSS_NAMES: [&str; 5] = ["below_threshold", "collision", "half_duplex", "bit_errors", "out_of_range"];

/// One time bin of the network time series.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NetBin {
    /// Packets generated.
    pub generated: u64,
    /// Packets delivered at their final destination.
    pub delivered: u64,
    /// Payload bits delivered.
    pub delivered_bits: u64,
    /// Frames transmitted.
    pub frames_sent: u64,
    /// Receptions decoded.
    pub received: u64,
    /// Receptions lost, by reason ([`LOSS_NAMES`] order).
    pub lost: [u64; 5],
}

/// Bins that start before `t_end_s`.
fn used(bins: &[NetBin], bin_s: f64, t_end_s: f64) -> usize {
    let n = libm::ceil(t_end_s / bin_s - 1e-9).max(1.0) as usize;
    n.min(bins.len())
}

/// Write `network_timeseries.csv`: one row per bin of width `bin_s`.
pub fn write_csv(path: &Path, bins: &[NetBin], bin_s: f64, t_end_s: f64) -> Result<(), Error> {
    let mut s = String::from("t_start_s,generated,delivered,throughput_bps,frames_sent,received");
    for n in LOSS_NAMES {
        s.push_str(",lost_");
        s.push_str(n);
    }
    s.push('\n');
    for (i, b) in bins.iter().take(used(bins, bin_s, t_end_s)).enumerate() {
        let t0 = i as f64 * bin_s;
        let width = (t_end_s - t0).min(bin_s).max(1e-12);
        s.push_str(&format!(
            "{},{},{},{},{},{}",
            t0,
            b.generated,
            b.delivered,
            b.delivered_bits as f64 / width,
            b.frames_sent,
            b.received
        ));
        for l in b.lost {
            s.push_str(&format!(",{l}"));
        }
        s.push('\n');
    }
    atomic_write(path, s.as_bytes())
}

/// Write `throughput.svg` and `losses.svg` into `dir`.
pub fn write_plots(dir: &OutDir, title: &str, bins: &[NetBin], bin_s: f64, t_end_s: f64) -> Result<(), Error> {
    let n = used(bins, bin_s, t_end_s);
    let mid = |i: usize| (i as f64 + 0.5) * bin_s;
    let width = |i: usize| (t_end_s - i as f64 * bin_s).min(bin_s).max(1e-12);
    let thr: Vec<(f64, f64)> = (0..n).map(|i| (mid(i), bins[i].delivered_bits as f64 / width(i))).collect();
    let mut c = Chart::new(format!("{title}: delivered throughput"), "time [s]", "throughput [bit/s]")
        .with(Series::styled("delivered payload", thr, Style::LinePoints));
    c.y_from_zero = true;
    write_svg(&dir.file("throughput.svg")?, &c)?;

    let mut c = Chart::new(format!("{title}: lost receptions per bin"), "time [s]", "lost receptions");
    c.y_from_zero = true;
    for (k, name) in LOSS_NAMES.iter().enumerate() {
        if bins[..n].iter().any(|b| b.lost[k] > 0) {
            c.series.push(Series::styled(
                *name,
                (0..n).map(|i| (mid(i), bins[i].lost[k] as f64)).collect(),
                Style::LinePoints,
            ));
        }
    }
    let ratio: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let tot = bins[i].received + bins[i].lost.iter().sum::<u64>();
            (mid(i), if tot > 0 { bins[i].lost.iter().sum::<u64>() as f64 / tot as f64 } else { 0.0 })
        })
        .collect();
    write_svg(&dir.file("losses.svg")?, &c)?;
    let mut c = Chart::new(format!("{title}: reception loss ratio"), "time [s]", "lost / arrivals")
        .with(Series::styled("all reasons", ratio, Style::LinePoints));
    c.y_from_zero = true;
    write_svg(&dir.file("loss_ratio.svg")?, &c)
}
