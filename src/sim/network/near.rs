//! Who may hear a static sender: its grid neighbourhood without the static
//! nodes clearly beyond range, in ascending ids, kept per sender while
//! nothing it depends on has changed.
//!
//! The list is only a superset of the audience: every entry still gets the
//! exact range test (and the silence test, which depends on the time), so
//! a stale-but-superset list would give the same results; the cache is
//! dropped whenever it could miss someone. It depends on the grid's cells
//! (a node changing cell), and on which nodes are static and where (the
//! cull): [`Network::set_kinematics`] bumps the epoch when either changes.
//! A moving sender queries the grid every time, as before.

use super::Network;
use crate::kernel::NodeId;

/// One sender's list and the epoch it was made in.
#[derive(Clone, Debug, Default)]
pub(super) struct NearList {
    epoch: u64,
    ids: Vec<NodeId>,
}

/// The per-sender lists and the epoch of the world they describe.
#[derive(Clone, Debug, Default)]
pub(super) struct Near {
    /// Starts at 1, so that a list never made (epoch 0) is stale.
    epoch: u64,
    lists: Vec<NearList>,
}

impl Near {
    pub(super) fn new(nodes: usize) -> Near {
        Near { epoch: 1, lists: vec![NearList::default(); nodes] }
    }

    /// The epoch of the world the current lists describe.
    pub(super) fn epoch(&self) -> u64 {
        self.epoch
    }

    /// Something a list depends on has changed: every list is stale.
    pub(super) fn invalidate(&mut self) {
        self.epoch += 1;
    }
}

impl Network {
    /// Every node but `n` that may be within range of `n` at `p` (the
    /// grid's neighbourhood, or everyone, less the static nodes clearly
    /// beyond range), ascending. Hand it back with [`Network::put_near`].
    pub(super) fn take_near(&mut self, n: NodeId, p: [f64; 3]) -> Vec<NodeId> {
        let sender_static = self.static_pos[n as usize].is_some();
        let list = &mut self.near.lists[n as usize];
        if sender_static && list.epoch == self.near.epoch {
            return std::mem::take(&mut list.ids);
        }
        let mut ids = if sender_static { std::mem::take(&mut list.ids) } else { std::mem::take(&mut self.candidates) };
        match &self.grid {
            Some(g) => g.candidates(p, &mut ids),
            None => {
                ids.clear();
                ids.extend(0..self.nodes.len() as NodeId);
            }
        }
        ids.retain(|&r| r != n && !self.clearly_beyond(p, r));
        ids
    }

    /// The list [`Network::take_near`] gave for `n`: kept for the next
    /// query while `n` stays static.
    pub(super) fn put_near(&mut self, n: NodeId, ids: Vec<NodeId>) {
        if self.static_pos[n as usize].is_some() {
            self.near.lists[n as usize] = NearList { epoch: self.near.epoch, ids };
        } else {
            self.candidates = ids;
        }
    }
}
