//! A member's estimate of a neighbour (module docs of `team`, "Control
//! law"): the dead-reckoned position from its neighbour table, plus the
//! localization networks' predicted error when compensation is on.

use nalgebra::Vector3;

use super::ingest::Localization;
use super::Own;
use crate::formation::rot_z;
use crate::kernel::{NodeId, SimTime};

impl Localization {
    /// The estimate member `k` holds of node `j` at `now`: (used by the
    /// controller, raw dead reckoning); `None` when unknown or stale.
    pub(super) fn estimate(&self, k: usize, j: NodeId, now: SimTime, me: &Own) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let a = &self.members[k];
        if !a.table.is_fresh(j, now) {
            return None;
        }
        let raw = a.table.predict(j, now)?;
        if !self.spec.rbf_compensation {
            return Some((raw, raw));
        }
        let f = a.table.features(j, now, me.p, me.speed)?;
        let mut c = a.rbf.correction_m(&f);
        if let Some(hb) = &a.rbf_heading {
            c += rot_z(me.psi) * hb.correction_m(&f);
        }
        Some((raw + c, raw))
    }
}
