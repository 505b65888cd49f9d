//! Multi-layer topology selection (DESIGN.md §6, paper §2.2): when the
//! destination is farther than `linear_range_m` and another node lies
//! closer in the same direction — inside a cone of `cone_half_angle_deg`
//! around the source→destination bearing, nearer to the source than the
//! destination is, and within `max_hop_m` of both ends — the packet is
//! relayed through it (linear topology); otherwise it goes direct
//! (one-to-many contending topology). A scenario can force either.
//!
//! Candidates are ranked by what the source can know ([`rank_relays`]):
//! the expected success of the two hops at their estimated lengths and
//! the delivery it has observed through each, then by the longer of
//! their two hops (shortest first: the relay that best splits the path),
//! ties by node id, so the source can move to the next one after
//! failures, and finally go direct.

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

/// Topology parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TopologyConfig {
    /// Selection mode (default `auto`).
    pub mode: TopologyMode,
    /// Destinations farther than this are relayed when possible, m
    /// (default 1500).
    pub linear_range_m: f64,
    /// Half-angle of the cone a relay must lie in, degrees (default 30).
    pub cone_half_angle_deg: f64,
    /// A relay must be within this distance of both ends, m (usually the
    /// modem's range; default 3000).
    pub max_hop_m: f64,
}

impl Default for TopologyConfig {
    fn default() -> Self {
        TopologyConfig {
            mode: TopologyMode::Auto,
            linear_range_m: 1500.0,
            cone_half_angle_deg: 30.0,
            max_hop_m: 3000.0,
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
/// source knows about (its neighbour table), excluding both ends. The
/// geometric rule alone: [`rank_relays`] with every hop certain and
/// nothing observed.
#[cfg(test)]
fn select_relays(cfg: &TopologyConfig, src: [f64; 3], dst: [f64; 3], others: &[(NodeId, [f64; 3])]) -> Vec<NodeId> {
    let cands: Vec<Candidate> =
        others.iter().map(|&(id, pos)| Candidate { id, pos, delivered: 0, failed: 0 }).collect();
    rank_relays(cfg, src, dst, &cands, |_| 1.0)
}

/// What a source knows of a possible relay: its estimated position (from
/// the source's neighbour table) and the source's own record of attempts
/// through it (acknowledged, failed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// The node.
    pub id: NodeId,
    /// Its estimated position, m (NED).
    pub pos: [f64; 3],
    /// Attempts through it that were acknowledged.
    pub delivered: u32,
    /// Attempts through it that failed.
    pub failed: u32,
}

/// Relay candidates ranked on what the source can know (DESIGN.md §6):
/// estimated positions, the expected success of a hop at its estimated
/// length `hop_success(d)` (`1 − P_error` of the DATA frame from the
/// channel model, 0 beyond range), and the observed delivery through each
/// candidate.
///
/// Rule: a candidate is eligible by the geometry of the module doc (the
/// cone, nearer than the destination, both hops within `max_hop_m`). Its
/// expected delivery is `hop_success(|S−R|) · hop_success(|R−D|) ·
/// (a + 1)/(a + f + 2)` with `a` acknowledged and `f` failed attempts
/// through it (Laplace's rule: ½ before any attempt, so a relay that
/// keeps failing sinks below fresh ones, and one that works rises).
/// Candidates are ranked by it, best first; ties by the longer hop
/// (shorter first), then id. In `Auto` mode the packet is relayed only
/// when the destination is farther than `linear_range_m` *and* the best
/// candidate's two-hop success (without the observed factor) is at least
/// the direct link's `hop_success(|S−D|)`: the PER decides, not the
/// range cut-off. The MAC tries the candidates in this order and goes
/// direct when every one has failed (see `mac::linear`).
pub fn rank_relays(
    cfg: &TopologyConfig,
    src: [f64; 3],
    dst: [f64; 3],
    others: &[Candidate],
    hop_success: impl Fn(f64) -> f64,
) -> Vec<NodeId> {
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
    // (expected delivery, two-hop success, longer hop, id)
    let mut cands: Vec<(f64, f64, f64, NodeId)> = others
        .iter()
        .filter_map(|c| {
            let sp = sub(c.pos, src);
            let a = norm(sp);
            let b = norm(sub(dst, c.pos));
            let in_cone = a > 0.0 && dot(sp, sd) / (a * d) >= cos_max;
            if !(in_cone && a < d && a <= cfg.max_hop_m && b <= cfg.max_hop_m) {
                return None;
            }
            let path = hop_success(a) * hop_success(b);
            let seen = (c.delivered as f64 + 1.0) / ((c.delivered + c.failed) as f64 + 2.0);
            Some((path * seen, path, a.max(b), c.id))
        })
        .collect();
    if cfg.mode == TopologyMode::Auto {
        let direct = hop_success(d);
        if !cands.iter().any(|c| c.1 >= direct) {
            return Vec::new();
        }
    }
    cands.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.2.total_cmp(&y.2)).then(x.3.cmp(&y.3)));
    cands.into_iter().map(|c| c.3).collect()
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

    #[test]
    fn per_and_observed_delivery_rank_the_candidates() {
        let cfg = TopologyConfig::default();
        let mk = |id, x: f64, y: f64, ok, fail| Candidate { id, pos: [x, y, 0.0], delivered: ok, failed: fail };
        // A link model: certain up to 1600 m, then falling to 0 at 3000 m.
        let hop = |d: f64| ((3000.0 - d) / 1400.0).clamp(0.0, 1.0);
        // Destination at 2800 m: direct success 1/7.
        let mid = mk(3, 1400.0, 0.0, 0, 0);
        let near = mk(5, 500.0, 0.0, 0, 0); // second hop 2300 m: 0.5
        let r = rank_relays(&cfg, [0.0; 3], [2800.0, 0.0, 0.0], &[near, mid], hop);
        assert_eq!(r, vec![3, 5]);
        // The midpoint relay failed four times out of four: 1/6 < 0.5·1/2.
        let failing = mk(3, 1400.0, 0.0, 0, 4);
        let r = rank_relays(&cfg, [0.0; 3], [2800.0, 0.0, 0.0], &[near, failing], hop);
        assert_eq!(r, vec![5, 3]);
        // Auto mode relays only when a two-hop path is at least as likely
        // to get through as the direct link. Past the knee of the PER
        // curve it is (1 · 1 against 0.93 at 1700 m)...
        let cfg_near = TopologyConfig { linear_range_m: 1000.0, ..TopologyConfig::default() };
        let on_path = mk(7, 850.0, 0.0, 0, 0);
        assert_eq!(rank_relays(&cfg_near, [0.0; 3], [1700.0, 0.0, 0.0], &[on_path], hop), vec![7]);
        // ...but with a success that decays exponentially in distance two
        // hops never beat one (|S−R| + |R−D| ≥ |S−D|): direct.
        let expo = |d: f64| libm::exp(-d / 2000.0);
        let beside = mk(9, 850.0, 100.0, 0, 0);
        assert!(rank_relays(&cfg_near, [0.0; 3], [1700.0, 0.0, 0.0], &[beside], expo).is_empty());
        // Forced, it relays whatever the link model says.
        let forced = TopologyConfig { mode: TopologyMode::ForceLinear, ..cfg_near };
        assert_eq!(rank_relays(&forced, [0.0; 3], [1700.0, 0.0, 0.0], &[on_path], expo), vec![7]);
    }
}
