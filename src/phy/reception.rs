//! Reception at one node: interference bookkeeping over each reception's
//! interval, half-duplex, and the decision with a reason for every loss.
//!
//! SINR model (default): a reception is decoded against the worst
//! interference seen at any instant of its interval (interference only
//! changes at arrival starts and ends, so the maximum over those instants
//! is the maximum over the interval). One uniform draw `u` from the
//! receiver's stream decides: `u < PER(SNR)` is a loss to bit errors (the
//! frame would have failed without interference), `u < PER(SINR)` a loss
//! to collision, otherwise the frame is received. Coupling both outcomes to
//! the same draw keeps "collision" meaning "lost because of interference".
//!
//! "Destroy" model: any overlap with another arrival at the receiver
//! destroys both (the textbook ALOHA assumption); frames without overlap
//! then still face bit errors at their SNR.

use serde::{Deserialize, Serialize};

use super::LinkBudget;
use crate::kernel::SimTime;

/// Collision model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CollisionModel {
    /// SINR over the reception interval with a Bernoulli decode.
    #[default]
    Sinr,
    /// Any overlap destroys both frames.
    DestroyOverlaps,
}

/// Why a frame was not received at a node.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum LossReason {
    /// SNR below the detection threshold.
    BelowThreshold,
    /// Lost to interference from overlapping frames.
    Collision,
    /// The receiver was transmitting during the arrival.
    HalfDuplex,
    /// Bit errors at the frame's SNR.
    BitErrors,
    /// The addressed receiver was beyond the modem's range.
    OutOfRange,
}

impl LossReason {
    /// All reasons, in summary order.
    pub const ALL: [LossReason; 5] = [
        LossReason::BelowThreshold,
        LossReason::Collision,
        LossReason::HalfDuplex,
        LossReason::BitErrors,
        LossReason::OutOfRange,
    ];

    /// Name in summaries.
    pub fn name(self) -> &'static str {
        match self {
            LossReason::BelowThreshold => "below_threshold",
            LossReason::Collision => "collision",
            LossReason::HalfDuplex => "half_duplex",
            LossReason::BitErrors => "bit_errors",
            LossReason::OutOfRange => "out_of_range",
        }
    }

    /// Three-letter code in the trace (NS-2 style).
    pub fn code(self) -> &'static str {
        match self {
            LossReason::BelowThreshold => "THR",
            LossReason::Collision => "COL",
            LossReason::HalfDuplex => "HDX",
            LossReason::BitErrors => "ERR",
            LossReason::OutOfRange => "RNG",
        }
    }

    /// Dense index (for counters).
    pub fn index(self) -> usize {
        self as usize
    }
}

/// The outcome of one reception.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RxOutcome {
    /// Decoded.
    Received,
    /// Lost, with the reason.
    Lost(LossReason),
}

/// One frame arriving at one node.
#[derive(Clone, Debug, PartialEq)]
pub struct Reception {
    /// Transmission id.
    pub tx: u64,
    /// Received signal power, linear (µPa²).
    pub signal: f64,
    /// Arrival start.
    pub start: SimTime,
    /// Arrival end.
    pub end: SimTime,
    /// Sum of the other arrivals' powers now.
    interference: f64,
    /// Worst interference over the interval so far.
    pub max_interference: f64,
    /// Another arrival overlapped this one.
    pub overlapped: bool,
    /// The node transmitted during this arrival.
    pub half_duplex: bool,
}

/// Reception state of one node.
#[derive(Clone, Debug, Default)]
pub struct RxState {
    active: Vec<Reception>,
    transmitting: bool,
}

impl RxState {
    /// Arrivals in progress.
    pub fn active(&self) -> &[Reception] {
        &self.active
    }

    /// Is the node transmitting?
    pub fn transmitting(&self) -> bool {
        self.transmitting
    }

    /// Is any arrival in progress (carrier sense)?
    pub fn busy(&self) -> bool {
        !self.active.is_empty()
    }

    /// An arrival of transmission `tx` with power `signal` begins now.
    pub fn begin(&mut self, tx: u64, signal: f64, start: SimTime, end: SimTime) {
        let mut others = 0.0;
        let overlapped = !self.active.is_empty();
        for r in &mut self.active {
            others += r.signal;
            r.interference += signal;
            r.overlapped = true;
            if r.interference > r.max_interference {
                r.max_interference = r.interference;
            }
        }
        self.active.push(Reception {
            tx,
            signal,
            start,
            end,
            interference: others,
            max_interference: others,
            overlapped,
            half_duplex: self.transmitting,
        });
    }

    /// The arrival of `tx` ends now: remove it and return it.
    pub fn end(&mut self, tx: u64) -> Option<Reception> {
        let i = self.active.iter().position(|r| r.tx == tx)?;
        let done = self.active.remove(i);
        // Recompute from scratch rather than subtract, so no rounding
        // residue accumulates over a long run.
        let total: f64 = self.active.iter().map(|r| r.signal).sum();
        for r in &mut self.active {
            r.interference = (total - r.signal).max(0.0);
        }
        Some(done)
    }

    /// The node starts transmitting: every arrival in progress is lost.
    pub fn start_transmit(&mut self) {
        self.transmitting = true;
        for r in &mut self.active {
            r.half_duplex = true;
        }
    }

    /// The node's transmission ended.
    pub fn stop_transmit(&mut self) {
        self.transmitting = false;
    }
}

/// Decide a finished reception of `bits` bits. `u` is a uniform draw in
/// `[0, 1)` from the receiver's stream (used only by the SINR decision).
pub fn decide(
    r: &Reception,
    budget: &LinkBudget,
    model: CollisionModel,
    bits: u32,
    u: f64,
) -> RxOutcome {
    if r.half_duplex {
        return RxOutcome::Lost(LossReason::HalfDuplex);
    }
    let snr = r.signal / budget.noise_power;
    if snr < budget.detect_snr {
        return RxOutcome::Lost(LossReason::BelowThreshold);
    }
    let per_noise = budget.packet_error(snr, bits);
    match model {
        CollisionModel::DestroyOverlaps => {
            if r.overlapped {
                RxOutcome::Lost(LossReason::Collision)
            } else if u < per_noise {
                RxOutcome::Lost(LossReason::BitErrors)
            } else {
                RxOutcome::Received
            }
        }
        CollisionModel::Sinr => {
            if u < per_noise {
                return RxOutcome::Lost(LossReason::BitErrors);
            }
            let sinr = r.signal / (budget.noise_power + r.max_interference);
            if u < budget.packet_error(sinr, bits) {
                RxOutcome::Lost(LossReason::Collision)
            } else {
                RxOutcome::Received
            }
        }
    }
}

/// Whether [`decide`] needs a random draw for this reception (it does
/// unless the outcome is already fixed by half-duplex or the threshold).
pub fn needs_draw(r: &Reception, budget: &LinkBudget) -> bool {
    !r.half_duplex && r.signal / budget.noise_power >= budget.detect_snr
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::acoustic::Modulation;

    fn budget() -> LinkBudget {
        LinkBudget {
            source_level_db: vec![180.0],
            noise_level_db: 0.0,
            noise_power: 1.0,
            detect_snr: 10.0,
            band_over_rate: 1.0,
            modulation: Modulation::Bpsk,
            carrier_khz: 20.0,
        }
    }

    #[test]
    fn worst_interference_over_the_interval() {
        let mut s = RxState::default();
        s.begin(1, 1000.0, SimTime(0), SimTime(100));
        s.begin(2, 50.0, SimTime(10), SimTime(20));
        s.begin(3, 30.0, SimTime(15), SimTime(40));
        s.end(2).unwrap();
        s.begin(4, 10.0, SimTime(30), SimTime(60));
        let r = s.end(1).unwrap();
        // Worst instant is 15..20 with 50 + 30; later 30 + 10 is smaller.
        assert_eq!(r.max_interference, 80.0);
        assert!(r.overlapped);
        let r3 = s.end(3).unwrap();
        // Frame 3 saw 1000 + 50 at its start.
        assert_eq!(r3.max_interference, 1050.0);
        let r4 = s.end(4).unwrap();
        assert_eq!(r4.max_interference, 1030.0);
        assert!(s.end(4).is_none());
        assert!(!s.busy());
    }

    #[test]
    fn half_duplex_marks_arrivals_during_transmission() {
        let mut s = RxState::default();
        s.begin(1, 1000.0, SimTime(0), SimTime(100));
        s.start_transmit();
        s.begin(2, 1000.0, SimTime(5), SimTime(50));
        s.stop_transmit();
        s.begin(3, 1000.0, SimTime(60), SimTime(70));
        let b = budget();
        for tx in [1, 2] {
            let r = s.end(tx).unwrap();
            assert_eq!(
                decide(&r, &b, CollisionModel::Sinr, 100, 0.99),
                RxOutcome::Lost(LossReason::HalfDuplex)
            );
        }
        let r = s.end(3).unwrap();
        assert!(!r.half_duplex);
    }

    #[test]
    fn decision_order_and_reasons() {
        let b = budget();
        let mk = |signal: f64, interf: f64, overlapped: bool| Reception {
            tx: 0,
            signal,
            start: SimTime(0),
            end: SimTime(1),
            interference: 0.0,
            max_interference: interf,
            overlapped,
            half_duplex: false,
        };
        // Below the detection threshold (SNR 5 < 10).
        assert_eq!(
            decide(&mk(5.0, 0.0, false), &b, CollisionModel::Sinr, 8, 0.5),
            RxOutcome::Lost(LossReason::BelowThreshold)
        );
        // Strong and clean: received for any draw but the extreme.
        assert_eq!(
            decide(&mk(1e4, 0.0, false), &b, CollisionModel::Sinr, 800, 0.0),
            RxOutcome::Received
        );
        // Strong signal buried in interference: SINR ≈ 1 → PER ≈ 1 → collision.
        assert_eq!(
            decide(&mk(1e4, 1e4, true), &b, CollisionModel::Sinr, 800, 0.5),
            RxOutcome::Lost(LossReason::Collision)
        );
        // Destroy model: any overlap, even weak, is a collision.
        assert_eq!(
            decide(
                &mk(1e4, 1e-3, true),
                &b,
                CollisionModel::DestroyOverlaps,
                800,
                0.5
            ),
            RxOutcome::Lost(LossReason::Collision)
        );
        assert_eq!(
            decide(&mk(1e4, 1e-3, true), &b, CollisionModel::Sinr, 800, 0.5),
            RxOutcome::Received
        );
        // Marginal SNR with no interference: the draw decides bit errors.
        let r = mk(12.0, 0.0, false);
        let per = b.packet_error(12.0, 800);
        assert!(per > 0.0 && per < 1.0);
        assert_eq!(
            decide(&r, &b, CollisionModel::Sinr, 800, per * 0.5),
            RxOutcome::Lost(LossReason::BitErrors)
        );
        assert_eq!(
            decide(&r, &b, CollisionModel::Sinr, 800, (per + 1.0) * 0.5),
            RxOutcome::Received
        );
    }
}
