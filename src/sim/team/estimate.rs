//! A member's estimate of a neighbour (module docs of `team`, "Control
//! law"): the dead-reckoned position from its neighbour table, plus the
//! localization networks' predicted error when compensation is on.

use nalgebra::Vector3;

use super::ingest::Localization;
use super::Own;
use crate::formation::rot_z;
use crate::kernel::{NodeId, SimTime};

/// A member's estimate of a neighbour's position, m (NED).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Estimate {
    /// What the controller uses: dead reckoning, plus the learned
    /// correction when compensation is on.
    pub(super) used: Vector3<f64>,
    /// Plain dead reckoning.
    pub(super) raw: Vector3<f64>,
}

impl Localization {
    /// The estimate member `k` holds of node `j` at `now`; `None` when
    /// unknown or stale.
    pub(super) fn estimate(&self, k: usize, j: NodeId, now: SimTime, me: &Own) -> Option<Estimate> {
        let a = &self.members[k];
        if !a.table.is_fresh(j, now) {
            return None;
        }
        let raw = a.table.predict(j, now)?;
        if !self.spec.rbf_compensation {
            return Some(Estimate { used: raw, raw });
        }
        let f = a.table.features(j, now, me.p, me.speed)?;
        let mut c = a.rbf.correction_m(&f);
        if let Some(hb) = &a.rbf_heading {
            c += rot_z(me.psi) * hb.correction_m(&f);
        }
        Some(Estimate { used: raw + c, raw })
    }
}
