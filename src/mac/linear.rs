//! The paper's linear-topology protocol (section 2.2.1; DESIGN.md §5.4):
//! source S → relay R ("objective node 1") → destination D ("objective
//! node 2"), with the CTS and the ACK aggregated on the way back.
//!
//! Notation: `τ1 = delay(S–R)`, `g = CML + t_a` the guard of
//! [`contending`](super::contending) (`CML = Pmax`), `T_X` the airtime of
//! frame X. CTS and ACK carry hop records (`{id, pos, vel}`, the paper's
//! `{CTS1, node1_pos, node1_speed, CTS2, node2_pos, node2_speed}`), in
//! path order from the source: D's own CTS/ACK carries `[D]`
//! (`T_CTS¹`, `T_ACK¹`), the relay's aggregate `[R, D]` (`T_CTS²`,
//! `T_ACK²`); the relay fills in its own record at transmission and
//! copies D's from the frame it received.
//!
//! # Schedule (relayed)
//! The packet's first candidate in `Packet::relays` is the relay. Every
//! hop is one slot, frame + g, exactly as in `contending`; "forwarded at
//! once" means the relay forwards in the very next slot, without
//! contending. Each node anchors the grid on its own view of `t0`: S on
//! its send time, R and D by response adjustment from the position field
//! of the RTS they receive (D from R's forwarded RTS, `t0 = its start −
//! T_RTS − g`). With `s0 = t0`:
//!
//! | step | frame | hop | start |
//! |------|-------|-----|-------|
//! | 0 | RTS  | S→R | `s0 = t0` |
//! | 1 | RTS  | R→D | `s1 = s0 + T_RTS + g` |
//! | 2 | CTS `[D]` | D→R | `s2 = s1 + T_RTS + g` |
//! | 3 | CTS `[R, D]` | R→S | `s3 = s2 + T_CTS¹ + g` |
//! | 4 | DATA | S→R | `s4 = s3 + T_CTS² + g` |
//! | 5 | DATA | R→D | `s5 = s4 + T_DATA + g` |
//! | 6 | ACK `[D]` | D→R | `s6 = s5 + T_DATA + g` |
//! | 7 | ACK `[R, D]` | R→S | `s7 = s6 + T_ACK¹ + g` |
//!
//! Reservation end `t_end = s7 + T_ACK² + g` (in every CTS). D delivers
//! at DATA's reception; S is done when the aggregated ACK arrives,
//! `s7 + T_ACK² + τ1`, and its next RTS starts at once (as in
//! `contending`). No BTS is sent (DESIGN §5.4 lists none; every neighbour
//! of a receiving hop overhears a CTS carrying the reservation end).
//!
//! # Schedule (direct)
//! With no usable relay (`relays` empty, or naming S or D) the exchange is
//! the one-to-many contending protocol's, frame for frame (DESIGN.md §6:
//! relay when the destination is far and a node lies on the way,
//! otherwise contend directly): RTS at `t0`, CTS at `t0 + T_RTS + g`,
//! BTS right after it, DATA at `+ T_CTS + T_BTS + g`, ACK at
//! `+ T_DATA + g`, reservation end `+ T_ACK + g`, no hop records. So
//! `mac.kind = linear` is the paper's multi-layer scheme: the topology
//! rule (`topology`, or the formation's shape) picks, packet by packet,
//! between the relay protocol and the contending one.
//!
//! # Timeouts (1 ns past the bound) and failures
//! Each node waits for its next frame until the start of the step after
//! it: S for the CTS until `s4`, for the ACK until `t_end`; R for D's CTS
//! until `s3`, for the DATA until `s5`, for D's ACK until `s7`; D for the
//! DATA until `s6`.
//! - R without D's CTS (or ACK) sends its CTS (ACK) anyway, "overtime":
//!   only its own record, no D record, reservation 0; S reads an
//!   aggregate without D's record as the destination's failure;
//! - R without the DATA, or D without it, forgets the exchange silently;
//! - every failed attempt through a relay (no CTS at all: the relay is
//!   silent; an overtime report: the destination is; a missing ACK)
//!   counts against that relay: after `mac.relay_attempts` failed
//!   attempts the source moves to the next candidate of `Packet::relays`
//!   (best first, see `net::topology::rank_relays`), and when every
//!   candidate has failed it sends its remaining attempts direct, as a
//!   contending exchange — a packet never retries one relay forever.
//!   Backoff and retry limit as in `contending`.
//! - a node that overhears the first hop of a relayed exchange whose
//!   final destination it is holds its own packets back until the
//!   forwarded RTS is due, so that it is free to answer it.
//!
//! The relay forwards only towards the final destination (one relay per
//! exchange; no chains of relays). Deferral as in `contending` (RTS →
//! computed `t_end`, CTS → its reservation), except that frames whose
//! `origin` or `final_dst` is this node never make it defer: D may
//! overhear S's RTS to R. A relay's overtime CTS (reservation 0) ends the
//! deferral its exchange caused, and S's fresh RTS to the next candidate
//! ends the deferral that candidate took from S's first RTS (reservations
//! are kept per exchange origin). Duplicate filter at D on
//! `(origin, seq)`.
//!
//! # Saturated cycle
//! Relayed: `C = 2·T_RTS + T_CTS¹ + T_CTS² + 2·T_DATA + T_ACK¹ + T_ACK² +
//! 7·g + τ1`; direct: the contending cycle
//! `C = T_RTS + T_CTS + T_BTS + T_DATA + T_ACK + 3·g + τ`;
//! `U = T_DATA / C` (delivered DATA airtime, counted once end to end, per
//! simulated time) — [`saturated_cycle`], [`saturated_utilization`].

use super::common::{data_share, frame_bits, guard};
use super::handshake::{Flavor, Handshake};
use super::{FrameKind, MacConfig, MacTiming};
use crate::kernel::{NodeId, SimDuration};

/// The linear-topology MAC of node `me`.
pub fn new(me: NodeId, cfg: &MacConfig) -> Handshake {
    Handshake::new(Flavor::Linear, me, cfg)
}

/// Saturated cycle, exact in ns, of a relayed (`relayed = true`, first hop
/// S–R of `first_hop_m`) or direct (`first_hop_m` = S–D) link.
pub fn saturated_cycle(t: &MacTiming, payload_bits: u32, relayed: bool, first_hop_m: f64) -> SimDuration {
    use FrameKind::{Ack, Cts, Data, Rts};
    let air = |k, hops, bits| t.airtime(frame_bits(k, hops, bits));
    let g = guard(t);
    let tau = t.delay(first_hop_m);
    if relayed {
        air(Rts, 0, 0) * 2
            + air(Cts, 1, 0)
            + air(Cts, 2, 0)
            + air(Data, 0, payload_bits) * 2
            + air(Ack, 1, 0)
            + air(Ack, 2, 0)
            + g * 7
            + tau
    } else {
        // A direct exchange is the contending protocol's.
        super::contending::saturated_cycle(t, payload_bits, first_hop_m)
    }
}

/// Saturated normalised throughput `U = T_DATA / C`.
pub fn saturated_utilization(t: &MacTiming, payload_bits: u32, relayed: bool, first_hop_m: f64) -> f64 {
    data_share(t, payload_bits, saturated_cycle(t, payload_bits, relayed, first_hop_m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_by_hand() {
        // 4096 bit/s, Pmax = 1 s. RTS 392 b = 0.095703125 s; CTS with one
        // record 8·(58+26) = 672 b = 0.1640625 s, with two 880 b =
        // 0.21484375 s; DATA 1480 b = 0.361328125 s; ACK with one record
        // 8·(46+26) = 576 b = 0.140625 s, with two 784 b = 0.19140625 s.
        let t = MacTiming::new(4096.0, 1500.0, 1500.0, 0.0);
        let relayed = 2 * 95_703_125
            + 164_062_500
            + 214_843_750
            + 2 * 361_328_125
            + 140_625_000
            + 191_406_250
            + 7 * 1_000_000_000
            + 500_000_000;
        assert_eq!(saturated_cycle(&t, 1024, true, 750.0).as_nanos(), relayed);
        // Direct = contending: bare CTS 464 b = 0.11328125 s, BTS 424 b,
        // bare ACK 368 b = 0.08984375 s.
        let direct = 95_703_125 + 113_281_250 + 103_515_625 + 361_328_125 + 89_843_750 + 3_000_000_000 + 200_000_000;
        assert_eq!(saturated_cycle(&t, 1024, false, 300.0).as_nanos(), direct);
        let u = saturated_utilization(&t, 1024, true, 750.0);
        assert!((u - 361_328_125.0 / relayed as f64).abs() < 1e-15);
    }
}
