//! The mission plan every member holds before the dive (module docs of
//! `team`, "What a vehicle knows"): the path and the virtual leader's
//! schedule on it, who the members are, the map of obstacles; and the
//! slot of a member on the path for a given offset.

use nalgebra::Vector3;

use super::shape::SlotOffset;
use crate::error::FieldError;
use crate::formation::{Obstacle, Path, ReferenceState, SlotFrame};
use crate::scenario::{Scenario, TeamSpec};
use crate::Error;

/// The shared plan (module docs).
pub(super) struct Plan {
    pub(super) path: Path,
    /// Speed of the virtual leader along the path, m/s.
    pub(super) speed: f64,
    /// Arc length of the virtual leader at t = 0, m.
    pub(super) s0: f64,
    pub(super) slot_frame: SlotFrame,
    /// Vehicle index of each member.
    pub(super) members: Vec<usize>,
    /// Member index of each vehicle (`None`: not a member).
    pub(super) member_of: Vec<Option<usize>>,
    /// Vehicles in the scenario, members or not.
    pub(super) n_vehicles: usize,
    /// Every obstacle (points and walls).
    pub(super) obstacles: Vec<Obstacle>,
    /// The walls among them.
    pub(super) walls: Vec<Obstacle>,
}

impl Plan {
    /// The plan of `scn`'s team `spec`.
    pub(super) fn new(scn: &Scenario, spec: &TeamSpec) -> Result<Plan, Error> {
        let path = Path::new(&spec.path).map_err(|e: FieldError| Error::Input(format!("team.path: {e}")))?;
        let members = scn.team_members();
        let n_vehicles = scn.vehicles.len();
        let mut member_of = vec![None; n_vehicles];
        for (k, &v) in members.iter().enumerate() {
            member_of[v] = Some(k);
        }
        let walls = spec.obstacles.iter().filter(|o| matches!(o, Obstacle::Wall { .. })).cloned().collect();
        Ok(Plan {
            path,
            speed: spec.leader_speed_mps,
            s0: spec.path_start_m,
            slot_frame: spec.slot_frame,
            members,
            member_of,
            n_vehicles,
            obstacles: spec.obstacles.clone(),
            walls,
        })
    }

    /// The member index of vehicle (or node) `v`, if it is one.
    pub(super) fn member(&self, v: usize) -> Option<usize> {
        self.member_of.get(v).copied().flatten()
    }

    /// The reference state at `t_s` of the slot at `offset` from the
    /// virtual leader.
    pub(super) fn slot(&self, t_s: f64, offset: SlotOffset) -> ReferenceState {
        let SlotOffset { offset_m: o, rate_mps: rate } = offset;
        let s = self.s0 + self.speed * t_s;
        let mut r = self.path.slot_reference(s, self.speed, o, self.slot_frame);
        if rate != Vector3::zeros() {
            // The slot also moves with its offset: d c/d o · ȯ, by a central
            // difference over ±0.5 s of offset motion.
            let h = 0.5;
            let a = self.path.slot_reference(s, self.speed, o + rate * h, self.slot_frame).position_m;
            let b = self.path.slot_reference(s, self.speed, o - rate * h, self.slot_frame).position_m;
            r.velocity_mps += (a - b) / (2.0 * h);
        }
        r
    }
}
