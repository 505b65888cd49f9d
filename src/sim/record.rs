//! The run's record: every state-changing network event goes to the
//! digest (canonical binary encoding) and, when enabled, to `trace.tr` as
//! one NS-2-style line:
//!
//! ```text
//! s 12.000000000 _3_ MAC --- 17 RTS 392 [3 -> 7] o=3 f=7 seq=5 P=1
//! r 12.500000000 _7_ MAC --- 17 RTS 392 [3 -> 7]
//! d 12.500000000 _5_ MAC COL 17 RTS 392 [3 -> 7]
//! s 10.000000000 _3_ AGT --- p42 DATA 800 [3 -> 7]
//! r 14.200000000 _7_ AGT --- o=3 seq=5 DATA 800 lat=4.200000000
//! d 30.000000000 _3_ AGT RET p42 DATA
//! ```
//!
//! Columns: event (`s` send, `r` receive, `d` drop), time in seconds with
//! nine decimals (exact nanoseconds), node, layer (`MAC` frames, `AGT`
//! packets), reason (`---` or a drop code: THR below threshold, COL
//! collision, HDX half-duplex, ERR bit errors, RNG out of range, RET retry
//! limit, QFL queue full, SIL silenced), transmission id or packet id,
//! frame type, size in bits, `[sender -> receiver]`, details.

use std::io::Write;

use crate::formation::ShapeKind;
use crate::kernel::{NodeId, SimDuration, SimTime, TraceDigest};
use crate::mac::{DropReason, Frame, PacketFate, BROADCAST};
use crate::phy::RxOutcome;
use crate::vehicle::VehicleState;

/// The type tag that starts each digest record. The numbers are part of
/// every golden digest: never renumber, only append. Only the
/// [`Recorder`] writes them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
enum Tag {
    /// A frame leaves its sender ([`Recorder::tx`]).
    Tx = 1,
    /// A reception ends ([`Recorder::rx`]).
    Rx = 2,
    /// A packet is handed to its origin's MAC ([`Recorder::generate`]).
    Generate = 3,
    /// A packet reaches a final receiver ([`Recorder::deliver`]).
    Deliver = 4,
    /// A packet's life at its origin ends ([`Recorder::done`]).
    Done = 5,
    /// A vehicle's state at its tick ([`Recorder::vehicle_state`]).
    VehicleState = 10,
    /// The team switches shape ([`Recorder::shape_switch`]).
    ShapeSwitch = 11,
    /// A vehicle leaves the water ([`Recorder::vehicle_lost`]).
    VehicleLost = 12,
    /// What a power learner learns from ([`Recorder::hop_outcome`]).
    HopOutcome = 13,
}

/// Digest and optional text trace.
pub struct Recorder {
    digest: TraceDigest,
    trace: Option<Box<dyn Write>>,
    line: String,
    io_error: Option<std::io::Error>,
}

fn node_str(n: NodeId) -> String {
    if n == BROADCAST {
        "*".to_string()
    } else {
        n.to_string()
    }
}

impl Recorder {
    /// A recorder writing text lines to `trace` if given.
    pub fn new(trace: Option<Box<dyn Write>>) -> Recorder {
        Recorder { digest: TraceDigest::new(), trace, line: String::with_capacity(128), io_error: None }
    }

    /// The digest so far.
    pub fn digest(&self) -> &TraceDigest {
        &self.digest
    }

    /// Start a record of type `tag` at `now`.
    fn record(&mut self, tag: Tag, now: SimTime) -> &mut TraceDigest {
        self.digest.record(tag as u8, now)
    }

    fn emit(&mut self) {
        if let Some(w) = self.trace.as_mut() {
            self.line.push('\n');
            if let Err(e) = w.write_all(self.line.as_bytes()) {
                if self.io_error.is_none() {
                    self.io_error = Some(e);
                }
                self.trace = None;
            }
        }
    }

    /// A frame leaves `node`.
    pub fn tx(&mut self, now: SimTime, node: NodeId, uid: u64, f: &Frame, bits: u32, level: usize) {
        self.record(Tag::Tx, now).u32(node).u64(uid).u8(f.kind as u8).u32(bits).u32(f.dst).u32(level as u32);
        self.digest.u16(f.seq).f32(f.pos[0]).f32(f.pos[1]).f32(f.pos[2]);
        if self.trace.is_some() {
            use std::fmt::Write as _;
            self.line.clear();
            let _ = write!(
                self.line,
                "s {now} _{node}_ MAC --- {uid} {} {bits} [{} -> {}] o={} f={} seq={} P={level}",
                f.kind.name(),
                f.src,
                node_str(f.dst),
                f.origin,
                node_str(f.final_dst),
                f.seq
            );
            self.emit();
        }
    }

    /// A reception at `node` ends with `outcome`.
    #[inline]
    pub fn rx(&mut self, now: SimTime, node: NodeId, uid: u64, f: &Frame, bits: u32, outcome: RxOutcome) {
        let code = match outcome {
            RxOutcome::Received => 0u8,
            RxOutcome::Lost(r) => 1 + r.index() as u8,
        };
        // Tag, time, then the node (ids fit 16 bits, the wire format's),
        // the low 32 bits of the transmission id (with the time they
        // identify the frame) and the outcome: 16 bytes.
        let mut b = [0u8; 16];
        b[0] = Tag::Rx as u8;
        b[1..9].copy_from_slice(&now.as_nanos().to_le_bytes());
        b[9..11].copy_from_slice(&(node as u16).to_le_bytes());
        b[11..15].copy_from_slice(&(uid as u32).to_le_bytes());
        b[15] = code;
        self.digest.record16(&b);
        if self.trace.is_some() {
            self.rx_line(now, node, uid, f, bits, outcome);
        }
    }

    /// The trace line of a reception's outcome (kept out of the digest's
    /// hot path).
    #[cold]
    fn rx_line(&mut self, now: SimTime, node: NodeId, uid: u64, f: &Frame, bits: u32, outcome: RxOutcome) {
        use std::fmt::Write as _;
        self.line.clear();
        let (ev, why) = match outcome {
            RxOutcome::Received => ('r', "---"),
            RxOutcome::Lost(r) => ('d', r.code()),
        };
        let _ = write!(
            self.line,
            "{ev} {now} _{node}_ MAC {why} {uid} {} {bits} [{} -> {}]",
            f.kind.name(),
            f.src,
            node_str(f.dst)
        );
        self.emit();
    }

    /// A packet is handed to the MAC of `node`.
    pub(super) fn generate(&mut self, now: SimTime, node: NodeId, puid: u64, dst: NodeId, bits: u32) {
        self.record(Tag::Generate, now).u32(node).u64(puid).u32(dst).u32(bits);
        if self.trace.is_some() {
            use std::fmt::Write as _;
            self.line.clear();
            let _ = write!(self.line, "s {now} _{node}_ AGT --- p{puid} DATA {bits} [{node} -> {}]", node_str(dst));
            self.emit();
        }
    }

    /// Packet `puid` reaches its final destination `node`.
    #[allow(clippy::too_many_arguments)]
    pub fn deliver(
        &mut self,
        now: SimTime,
        node: NodeId,
        puid: u64,
        origin: NodeId,
        seq: u16,
        bits: u32,
        latency: SimDuration,
    ) {
        self.record(Tag::Deliver, now).u32(node).u32(origin).u32(seq as u32).u64(latency.as_nanos());
        if self.trace.is_some() {
            use std::fmt::Write as _;
            self.line.clear();
            let lat = SimTime::from_nanos(latency.as_nanos());
            let _ = write!(self.line, "r {now} _{node}_ AGT --- p{puid} DATA {bits} o={origin} seq={seq} lat={lat}");
            self.emit();
        }
    }

    /// A packet's life at its origin ends.
    pub fn done(&mut self, now: SimTime, node: NodeId, puid: u64, fate: PacketFate) {
        let code = match fate {
            PacketFate::Sent => 0u8,
            PacketFate::Acked => 1,
            PacketFate::Dropped(DropReason::RetryLimit) => 2,
            PacketFate::Dropped(DropReason::QueueFull) => 3,
            PacketFate::Dropped(DropReason::Silenced) => 4,
        };
        self.record(Tag::Done, now).u32(node).u64(puid).u8(code);
        if let PacketFate::Dropped(r) = fate {
            if self.trace.is_some() {
                use std::fmt::Write as _;
                self.line.clear();
                let why = match r {
                    DropReason::RetryLimit => "RET",
                    DropReason::QueueFull => "QFL",
                    DropReason::Silenced => "SIL",
                };
                let _ = write!(self.line, "d {now} _{node}_ AGT {why} p{puid} DATA");
                self.emit();
            }
        }
    }

    /// Vehicle `v`'s state at its tick `now`: pose and body velocities.
    pub(super) fn vehicle_state(&mut self, now: SimTime, v: u32, state: &VehicleState) {
        let d = self.record(Tag::VehicleState, now).u32(v);
        for x in state.eta.iter().chain(state.nu.iter()) {
            d.f64(*x);
        }
    }

    /// Vehicle `v` is lost (a fault) at `now`.
    pub(super) fn vehicle_lost(&mut self, now: SimTime, v: u32) {
        self.record(Tag::VehicleLost, now).u32(v);
    }

    /// The team switches to `shape` at `now`, the channel `width_m` wide
    /// ahead (the shape by its discriminant).
    pub(super) fn shape_switch(&mut self, now: SimTime, shape: ShapeKind, width_m: f64) {
        self.record(Tag::ShapeSwitch, now).u8(shape as u8).f64(width_m);
    }

    /// `node`'s hop to `peer` ended, acknowledged or not: what its power
    /// learner learns from.
    pub(super) fn hop_outcome(&mut self, now: SimTime, node: NodeId, peer: NodeId, acked: bool) {
        self.record(Tag::HopOutcome, now).u32(node).u32(peer).u8(u8::from(acked));
    }

    /// Flush the trace; report the first write error, if any.
    pub fn finish(&mut self) -> std::io::Result<()> {
        if let Some(e) = self.io_error.take() {
            return Err(e);
        }
        if let Some(w) = self.trace.as_mut() {
            w.flush()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The records of the world around the network keep the bytes they
    /// had when each caller wrote its own tag (the golden digests hold
    /// them): tag, time, then the fields, little-endian.
    #[test]
    fn records_outside_the_network_keep_their_encoding() {
        let mut state = VehicleState::at_rest_at(nalgebra::Vector3::new(1.0, -2.0, 3.5), 0.25);
        state.nu[0] = 1.5;
        let mut rec = Recorder::new(None);
        rec.vehicle_state(SimTime(7), 2, &state);
        rec.shape_switch(SimTime(8), ShapeKind::Triangle, 120.0);
        rec.vehicle_lost(SimTime(9), 3);
        rec.hop_outcome(SimTime(10), 4, 5, true);
        let mut want = Vec::new();
        let head = |w: &mut Vec<u8>, tag: u8, t: u64| {
            w.push(tag);
            w.extend_from_slice(&t.to_le_bytes());
        };
        head(&mut want, 10, 7);
        want.extend_from_slice(&2u32.to_le_bytes());
        for i in 0..6 {
            want.extend_from_slice(&state.eta[i].to_bits().to_le_bytes());
        }
        for i in 0..6 {
            want.extend_from_slice(&state.nu[i].to_bits().to_le_bytes());
        }
        head(&mut want, 11, 8);
        want.push(1);
        want.extend_from_slice(&120.0f64.to_bits().to_le_bytes());
        head(&mut want, 12, 9);
        want.extend_from_slice(&3u32.to_le_bytes());
        head(&mut want, 13, 10);
        want.extend_from_slice(&4u32.to_le_bytes());
        want.extend_from_slice(&5u32.to_le_bytes());
        want.push(1);
        assert_eq!(rec.digest().records(), 4);
        assert_eq!(rec.digest().hex(), blake3::hash(&want).to_hex().to_string());
    }
}
