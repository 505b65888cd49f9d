//! What a node knows for choosing relays (DESIGN.md §6): the positions
//! and velocities stamped on the frames it decoded (network-only runs;
//! a formation team uses its neighbour tables instead), and its record
//! of attempts through each relay.
//!
//! An attempt starts with each RTS a node sends for its own packet (to a
//! relay, or direct); the next RTS of the same node means the previous
//! attempt failed, and the packet's end closes the last one:
//! acknowledged, or failed when the retry limit dropped it. Kept only
//! for the linear protocol.

use crate::kernel::{NodeId, SimTime};
use crate::mac::{DropReason, Frame, PacketFate};
use crate::net::topology::Candidate;

#[derive(Clone, Copy, Debug)]
struct Known {
    pos: [f32; 3],
    vel: [f32; 3],
    stamp_ns: u64,
}

#[derive(Clone, Debug, Default)]
struct Record {
    /// The relay of the attempt under way (`Some(None)`: direct).
    open: Option<Option<NodeId>>,
    /// Per relay, in order of first use.
    seen: Vec<(NodeId, Tally)>,
}

/// Attempts through one relay, by how they ended (what
/// [`super::Network::relay_record`] returns).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// Acknowledged.
    pub acked: u32,
    /// Failed.
    pub failed: u32,
}

impl Record {
    fn count(&mut self, relay: NodeId, ok: bool) {
        let i = match self.seen.iter().position(|s| s.0 == relay) {
            Some(i) => i,
            None => {
                self.seen.push((relay, Tally::default()));
                self.seen.len() - 1
            }
        };
        let t = &mut self.seen[i].1;
        if ok {
            t.acked += 1;
        } else {
            t.failed += 1;
        }
    }
}

/// Per node: what it heard of the others and how its relays fared.
pub struct RelayView {
    /// `known[n][m]`: the last frame `n` decoded from `m` (empty when the
    /// run needs no relay choice from heard positions).
    known: Vec<Vec<Option<Known>>>,
    /// Per node (empty unless the MAC relays).
    records: Vec<Record>,
}

impl RelayView {
    /// For `n` nodes; `relays`: the MAC relays; `from_heard`: relays are
    /// chosen by the network from heard positions (network-only runs).
    pub fn new(n: usize, relays: bool, from_heard: bool) -> RelayView {
        RelayView {
            known: if relays && from_heard { vec![vec![None; n]; n] } else { Vec::new() },
            records: if relays { vec![Record::default(); n] } else { Vec::new() },
        }
    }

    /// Does it keep what each node decodes (relays chosen from heard
    /// positions)? If not, [`RelayView::heard`] does nothing.
    pub fn tracks_heard(&self) -> bool {
        !self.known.is_empty()
    }

    /// `rx` decoded `f`.
    #[inline]
    pub fn heard(&mut self, rx: NodeId, f: &Frame) {
        if let Some(row) = self.known.get_mut(rx as usize) {
            if let Some(k) = row.get_mut(f.src as usize) {
                *k = Some(Known { pos: f.pos, vel: f.vel, stamp_ns: f.stamp_ns });
            }
        }
    }

    /// `n` sent `rts` for its own packet: a new attempt.
    pub fn attempt(&mut self, n: NodeId, rts: &Frame) {
        let Some(r) = self.records.get_mut(n as usize) else { return };
        if let Some(Some(prev)) = r.open.take() {
            r.count(prev, false);
        }
        r.open = Some((rts.dst != rts.final_dst).then_some(rts.dst));
    }

    /// The head packet of `n` ended with `fate`.
    pub fn done(&mut self, n: NodeId, fate: PacketFate) {
        let Some(r) = self.records.get_mut(n as usize) else { return };
        let ok = match fate {
            PacketFate::Acked => true,
            PacketFate::Dropped(DropReason::RetryLimit) => false,
            // A queue overflow concerns another packet; the rest never
            // made an attempt.
            _ => return,
        };
        if let Some(Some(relay)) = r.open.take() {
            r.count(relay, ok);
        }
    }

    /// `n`'s attempts through `relay`.
    pub fn record(&self, n: NodeId, relay: NodeId) -> Tally {
        self.records
            .get(n as usize)
            .and_then(|r| r.seen.iter().find(|s| s.0 == relay))
            .map_or_else(Tally::default, |s| s.1)
    }

    /// `n`'s estimate of `m`'s position now: its last heard position
    /// dead-reckoned with its stamped velocity.
    pub fn estimate(&self, n: NodeId, m: NodeId, now: SimTime) -> Option<[f64; 3]> {
        let k = (*self.known.get(n as usize)?.get(m as usize)?)?;
        let age = (now.as_nanos() as f64 - k.stamp_ns as f64) * 1e-9;
        Some([0, 1, 2].map(|i| k.pos[i] as f64 + k.vel[i] as f64 * age))
    }

    /// The nodes `n` has heard, but `dst`, as relay candidates.
    pub fn candidates(&self, n: NodeId, dst: NodeId, now: SimTime) -> Vec<Candidate> {
        let Some(row) = self.known.get(n as usize) else { return Vec::new() };
        (0..row.len() as NodeId)
            .filter(|&m| m != n && m != dst)
            .filter_map(|m| {
                let pos = self.estimate(n, m, now)?;
                let t = self.record(n, m);
                Some(Candidate { id: m, pos, delivered: t.acked, failed: t.failed })
            })
            .collect()
    }
}
