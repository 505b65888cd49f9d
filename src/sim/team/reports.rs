//! Navigation-report scheduling (module docs of `team`, "What reaches the
//! tables" and "Reports and what they carry"): when each member sends its
//! reports and to whom, and each member's expectation of the reports due
//! to it, whose deadlines are link events (arrived or missed).

use std::collections::BTreeSet;

use rand::RngExt;

use crate::kernel::{stream_rng, Purpose, SimDuration, SimTime, StreamRng};
use crate::scenario::{ReportPattern, Scenario, TeamSpec};

use crate::mac::FrameKind;
use crate::sim::network::Heard;

/// Entity bit of the report-jitter streams (`Purpose::Traffic`): the
/// vehicle index below it, so they never coincide with a network traffic
/// source's stream (entity = node id < 2¹⁶).
const REPORT_STREAM_ENTITY: u64 = 1 << 40;

/// A member's expectation of one neighbour's reports (module docs).
struct Expectation {
    /// The member expecting.
    owner: usize,
    /// The member reporting.
    from: usize,
    /// The slot whose deadline comes next.
    next: u64,
    /// Slots ≥ `next` of reports already decoded.
    got: BTreeSet<u64>,
}

/// When one member sends its reports, and to whom.
struct ReportClock {
    /// Nominal time of the next report (the jittered one is `at`).
    next: SimTime,
    at: SimTime,
    rng: StreamRng,
    /// Member indices it reports to.
    to: Vec<usize>,
}

/// The report deadline of one expectation, as [`Reports::deadline`]
/// settles it.
pub(super) struct Deadline {
    /// The member expecting.
    pub(super) owner: usize,
    /// The member reporting.
    pub(super) from: usize,
    /// A report of the slot was decoded in time.
    pub(super) arrived: bool,
    /// The next deadline of the same expectation, if within the run.
    pub(super) next_due: Option<SimTime>,
}

/// The team's report schedule and expectations (module docs).
pub(super) struct Reports {
    period: SimDuration,
    /// Payload of a report, bits (a DATA frame of this size from a member
    /// to a member is a report).
    pub(super) bits: u32,
    jitter_s: f64,
    /// Report slot offset of each member (slot m at `phase + m · period`).
    phases: Vec<SimDuration>,
    /// Slot start to deadline: jitter plus grace.
    due_after: SimDuration,
    end: SimTime,
    expectations: Vec<Expectation>,
    clocks: Vec<ReportClock>,
}

/// A uniform delay in `[0, max_s)` (none, and no draw, for `max_s = 0`).
fn jitter(rng: &mut StreamRng, max_s: f64) -> SimDuration {
    if max_s > 0.0 {
        SimDuration::from_secs_f64(rng.random::<f64>() * max_s)
    } else {
        SimDuration::ZERO
    }
}

impl Reports {
    /// The schedule of `scn`'s team `spec` over its `members` (vehicle
    /// indices).
    pub(super) fn new(scn: &Scenario, spec: &TeamSpec, members: &[usize]) -> Reports {
        let n = members.len();
        let period = SimDuration::from_secs_f64(spec.reports.period_s);
        // Members take turns: member k first reports at k·period/n.
        let phases: Vec<SimDuration> =
            (0..n).map(|k| SimDuration::from_nanos(period.as_nanos() * k as u64 / n as u64)).collect();
        let clocks: Vec<ReportClock> = members
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                let to = match spec.reports.pattern {
                    ReportPattern::LeaderFollowers if k == 0 => (1..n).collect(),
                    ReportPattern::LeaderFollowers => vec![0],
                    ReportPattern::AllPairs => (0..n).filter(|&j| j != k).collect(),
                };
                let mut rng = stream_rng(scn.seed, REPORT_STREAM_ENTITY | v as u64, Purpose::Traffic);
                let next = SimTime::ZERO + phases[k];
                let at = next + jitter(&mut rng, spec.reports.jitter_s);
                ReportClock { next, at, rng, to }
            })
            .collect();
        let grace = SimDuration::from_secs_f64(scn.localization.report_grace_s.unwrap_or(spec.reports.period_s));
        let due_after = SimDuration::from_secs_f64(spec.reports.jitter_s) + grace;
        let mut expectations = Vec::new();
        for (j, c) in clocks.iter().enumerate() {
            for &owner in &c.to {
                expectations.push(Expectation { owner, from: j, next: 0, got: BTreeSet::new() });
            }
        }
        expectations.sort_by_key(|e| (e.owner, e.from));
        Reports {
            period,
            bits: spec.reports.payload_bits,
            jitter_s: spec.reports.jitter_s,
            phases,
            due_after,
            end: SimTime::from_secs_f64(scn.duration_s),
            expectations,
            clocks,
        }
    }

    /// The first deadline of every expectation within the run: (index of
    /// the expectation, time), in index order.
    pub(super) fn first_deadlines(&self) -> impl Iterator<Item = (usize, SimTime)> + '_ {
        self.expectations
            .iter()
            .enumerate()
            .map(|(i, e)| (i, SimTime::ZERO + self.phases[e.from] + self.due_after))
            .filter(|&(_, due)| due <= self.end)
    }

    /// Settle the deadline of expectation `e`'s next report slot (`None`:
    /// no such expectation).
    pub(super) fn deadline(&mut self, e: usize) -> Option<Deadline> {
        let ex = self.expectations.get_mut(e)?;
        let arrived = ex.got.remove(&ex.next);
        ex.next += 1;
        let next = ex.next;
        ex.got.retain(|&m| m >= next);
        let (owner, from) = (ex.owner, ex.from);
        let due = SimTime::ZERO + self.phases[from] + self.period * next + self.due_after;
        Some(Deadline { owner, from, arrived, next_due: (due <= self.end).then_some(due) })
    }

    /// Note a frame decoded at member `k`: a report to it from member `j`
    /// (the frame's origin) counts for its slot's deadline.
    pub(super) fn note_decoded(&mut self, k: usize, j: Option<usize>, h: &Heard) {
        if !(h.kind == FrameKind::Data && h.final_dst == h.rx && h.data_bits == self.bits) {
            return;
        }
        let Some(j) = j else { return };
        let from_phase = h.created_ns.checked_sub(self.phases[j].as_nanos());
        if let Some(dt) = from_phase {
            let slot = dt / self.period.as_nanos().max(1);
            if let Some(ex) = self.expectations.iter_mut().find(|e| e.owner == k && e.from == j) {
                if slot >= ex.next {
                    ex.got.insert(slot);
                }
            }
        }
    }

    /// Is member `k`'s next report due at `now`?
    pub(super) fn is_due(&self, k: usize, now: SimTime) -> bool {
        now >= self.clocks[k].at
    }

    /// The members `k` reports to.
    pub(super) fn targets(&self, k: usize) -> &[usize] {
        &self.clocks[k].to
    }

    /// Member `k` sent its reports at `now`: its next nominal time and
    /// the jittered one.
    pub(super) fn sent(&mut self, k: usize, now: SimTime) {
        let c = &mut self.clocks[k];
        while c.next <= now {
            c.next += self.period;
        }
        c.at = c.next + jitter(&mut c.rng, self.jitter_s);
    }
}
