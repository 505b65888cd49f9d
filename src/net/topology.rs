//! Multi-layer topology selection (DESIGN.md §6, paper §2.2): when the
//! destination is farther than `linear_range_m` and another node lies
//! closer in the same direction — inside a cone of `cone_half_angle_deg`
//! around the source→destination bearing, nearer to the source than the
//! destination is, and within `max_hop_m` of both ends — the packet is
//! relayed through it (linear topology); otherwise it goes direct
//! (one-to-many contending topology). A scenario can force either.
//!
//! Candidates are ranked by the longer of their two hops (shortest first:
//! the relay that best splits the path), ties by node id, so the source
//! can reselect the next one after a timeout.

use serde::{Deserialize, Serialize};

use crate::error::{check, FieldError};
use crate::kernel::NodeId;

/// How the topology is chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TopologyMode {
    /// By distance and direction (the paper's rule).
    #[default]
    Auto,
    /// Always relay when a candidate exists.
    ForceLinear,
    /// Always direct.
    ForceContending,
}

fn default_linear_range() -> f64 {
    1500.0
}
fn default_cone() -> f64 {
    30.0
}
fn default_max_hop() -> f64 {
    3000.0
}

/// Topology parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopologyConfig {
    /// Selection mode.
    #[serde(default)]
    pub mode: TopologyMode,
    /// Destinations farther than this are relayed when possible, m.
    #[serde(default = "default_linear_range")]
    pub linear_range_m: f64,
    /// Half-angle of the cone a relay must lie in, degrees.
    #[serde(default = "default_cone")]
    pub cone_half_angle_deg: f64,
    /// A relay must be within this distance of both ends, m (usually the
    /// modem's range).
    #[serde(default = "default_max_hop")]
    pub max_hop_m: f64,
}

impl Default for TopologyConfig {
    fn default() -> Self {
        TopologyConfig {
            mode: TopologyMode::Auto,
            linear_range_m: default_linear_range(),
            cone_half_angle_deg: default_cone(),
            max_hop_m: default_max_hop(),
        }
    }
}

impl TopologyConfig {
    /// Reject meaningless values.
    pub fn validate(&self) -> Result<(), FieldError> {
        check::positive("linear_range_m", self.linear_range_m)?;
        check::in_range("cone_half_angle_deg", self.cone_half_angle_deg, 0.0, 90.0)?;
        check::positive("max_hop_m", self.max_hop_m)?;
        Ok(())
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Ranked relay candidates for a packet from `src` to `dst`; empty means
/// direct (contending). `others` are `(id, position)` of the nodes the
/// source knows about (its neighbour table), excluding both ends.
pub fn select_relays(cfg: &TopologyConfig, src: [f64; 3], dst: [f64; 3], others: &[(NodeId, [f64; 3])]) -> Vec<NodeId> {
    if cfg.mode == TopologyMode::ForceContending {
        return Vec::new();
    }
    let sd = sub(dst, src);
    let d = norm(sd);
    if cfg.mode == TopologyMode::Auto && d <= cfg.linear_range_m {
        return Vec::new();
    }
    if d <= 0.0 {
        return Vec::new();
    }
    let cos_max = libm::cos(cfg.cone_half_angle_deg.to_radians());
    let mut cands: Vec<(f64, NodeId)> = others
        .iter()
        .filter_map(|&(id, p)| {
            let sp = sub(p, src);
            let a = norm(sp);
            let b = norm(sub(dst, p));
            let in_cone = a > 0.0 && dot(sp, sd) / (a * d) >= cos_max;
            (in_cone && a < d && a <= cfg.max_hop_m && b <= cfg.max_hop_m).then_some((a.max(b), id))
        })
        .collect();
    cands.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    cands.into_iter().map(|(_, id)| id).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_destinations_go_direct() {
        let cfg = TopologyConfig::default();
        let r = select_relays(&cfg, [0.0; 3], [1000.0, 0.0, 0.0], &[(2, [500.0, 0.0, 0.0])]);
        assert!(r.is_empty());
    }

    #[test]
    fn far_destinations_relay_through_the_best_splitter() {
        let cfg = TopologyConfig::default();
        let others = [
            (5, [1200.0, 100.0, 0.0]), // in the cone, hops 1204 / 1804
            (3, [1500.0, 0.0, 0.0]),   // the midpoint: hops 1500 / 1500
            (7, [0.0, 1500.0, 0.0]),   // 90° off: not in the cone
            (9, [3500.0, 0.0, 0.0]),   // beyond the destination
            (4, [2900.0, 800.0, 0.0]), // 15.4° off, hops 3008 > 3000
        ];
        let r = select_relays(&cfg, [0.0; 3], [3000.0, 0.0, 0.0], &others);
        assert_eq!(r, vec![3, 5]);
    }

    #[test]
    fn modes_force_the_choice() {
        let others = [(3, [500.0, 0.0, 0.0])];
        let lin = TopologyConfig { mode: TopologyMode::ForceLinear, ..TopologyConfig::default() };
        assert_eq!(select_relays(&lin, [0.0; 3], [1000.0, 0.0, 0.0], &others), vec![3]);
        let con = TopologyConfig { mode: TopologyMode::ForceContending, ..TopologyConfig::default() };
        assert!(select_relays(&con, [0.0; 3], [3000.0, 0.0, 0.0], &[(3, [1500.0, 0.0, 0.0])]).is_empty());
    }
}
