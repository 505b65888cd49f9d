//! The physical side of the network: a frame leaves its sender, reaches
//! every receiver in range after its propagation delay, and is decided at
//! the end of each arrival.

use rand::RngExt;

use super::{call_mac, distance, Heard, LinkMemo, NetEvent, Network, Observation, TxSlot};
use crate::acoustic::propagation_delay_s;
use crate::kernel::{NodeId, SimDuration, SimTime};
use crate::mac::{Frame, FrameKind, MacInput};
use crate::phy::{decide_with, needs_draw, Lock, LossReason, PerBrackets, RxOutcome};

impl Network {
    /// How node `n` sends frame `f` now (see `power`).
    fn level_of(&mut self, now: SimTime, n: NodeId, f: &Frame) -> super::power::FrameLevel {
        let top = self.modem.max_level();
        let own = self.place[n as usize].kin.pos_at(now);
        let fl = self.nodes[n as usize].power.frame_level(f, now, own, top, self.modem.max_range_m);
        if fl.opened {
            self.stats.attempts_by_level[fl.level] += 1;
        }
        fl
    }

    pub(super) fn transmit(&mut self, now: SimTime, n: NodeId, mut f: Frame) {
        if self.nodes[n as usize].tx_until > now {
            self.fail(format!("node {n}'s MAC transmitted while its modem was busy at t = {now} s"));
            return;
        }
        let kin = self.place[n as usize].kin;
        let p_s = kin.pos_at(now);
        f.src = n;
        f.stamp_ns = now.as_nanos();
        f.pos = [p_s[0] as f32, p_s[1] as f32, p_s[2] as f32];
        f.vel = [kin.vel[0] as f32, kin.vel[1] as f32, kin.vel[2] as f32];
        let bits = self.air_bits(&f);
        let airtime = self.timing.airtime(bits);
        let slot_id = match self.free.pop() {
            Some(i) => i,
            None => {
                self.txs.push(None);
                (self.txs.len() - 1) as u32
            }
        };
        self.nodes[n as usize].tx_until = now + airtime;
        if self.place[n as usize].silent(now) {
            // A dead modem: the MAC believes it sent, nobody hears it.
            let train = Vec::new();
            self.txs[slot_id as usize] =
                Some(TxSlot { frame: f, uid: u64::MAX, bits, pending: 1, train, next: 0, seq_base: 0 });
            self.queue.schedule(now + airtime, NetEvent::TxEnd { node: n, tx: slot_id }.into());
            return;
        }
        let fl = self.level_of(now, n, &f);
        let level = fl.level;
        let power_w = self.modem.power_levels_w[level];
        let uid = self.next_uid;
        self.next_uid += 1;
        self.rec.tx(now, n, uid, &f, bits, level);
        if f.kind == FrameKind::Rts && f.origin == n {
            self.relay_view.attempt(n, &f);
        }
        if f.kind == FrameKind::Data && f.origin == n {
            // Count each packet once, not its retransmissions.
            self.stats.data_sent += self.ledger.data_sent(f.packet) as u64;
        }
        self.stats.count_frame(f.kind, bits);
        self.stats.tx_power_time += power_w * airtime.as_secs_f64();
        self.stats.tx_time_s += airtime.as_secs_f64();
        self.bin_of(now).frames_sent += 1;
        {
            let max_w = self.modem.power_levels_w[self.modem.max_level()];
            let node = &mut self.nodes[n as usize];
            node.tx_time += airtime;
            node.tx_energy_j += power_w * airtime.as_secs_f64();
            if fl.attempt {
                node.power.charge(power_w, max_w, airtime.as_secs_f64());
            }
            node.rx.transmit(now, now + airtime);
        }
        let c = self.timing.sound_speed_mps;
        // The last bit leaves from where the sender is then (DESIGN §3).
        let p_s_end = kin.pos_at(now + airtime);
        let sender_moves = kin.vel != [0.0; 3];
        let mut pending = 1u32;
        let dst = f.dst;
        let mut dst_reached = false;
        let mut train = self.train_pool.pop().unwrap_or_default();
        train.clear();
        let mut cands = std::mem::take(&mut self.candidates);
        match &self.grid {
            Some(g) => g.candidates(p_s, &mut cands),
            None => {
                cands.clear();
                cands.extend(0..self.nodes.len() as NodeId);
            }
        }
        for &r in &cands {
            if r == n || self.place[r as usize].silent(now) {
                continue;
            }
            let rk = self.place[r as usize].kin;
            let tau = if rk.vel == [0.0; 3] {
                // A static receiver: the fixed point is reached at once.
                distance(p_s, rk.pos) / c
            } else {
                propagation_delay_s(p_s, |t| rk.pos_at(now + SimDuration::from_secs_f64(t)), c)
            };
            let d = c * tau;
            if d > self.modem.max_range_m {
                continue;
            }
            dst_reached |= r == dst;
            // Memoised per sender and audience position: a static sender
            // meets the same receivers at the same delays every time.
            let k = train.len();
            let memo = &mut self.link_memo[n as usize];
            if memo.len() <= k {
                memo.resize(k + 1, LinkMemo::EMPTY);
            }
            let (delay, gain) = memo[k].delay_gain(tau, d, &self.channel, self.modem.carrier_khz);
            let signal = self.budget.rx_power_gain(level, gain);
            let start = now + delay;
            let end = if sender_moves || rk.vel != [0.0; 3] {
                // First and last bit each from its own solve: motion
                // compresses or stretches the arrival.
                let tau_end = if rk.vel == [0.0; 3] {
                    distance(p_s_end, rk.pos) / c
                } else {
                    let t_end = now + airtime;
                    propagation_delay_s(p_s_end, |t| rk.pos_at(t_end + SimDuration::from_secs_f64(t)), c)
                };
                let end = now + airtime + SimDuration::from_secs_f64_trusted(tau_end);
                self.nodes[r as usize].rx.announce_after_own(n, slot_id as u64, signal, start, end);
                end
            } else {
                self.nodes[r as usize].rx.announce(slot_id as u64, signal, start, start + airtime);
                start + airtime
            };
            train.push((end, k as u64, r));
            self.stats.audience += 1;
            self.stats.in_flight += 1;
            pending += 1;
        }
        self.candidates = cands;
        if !dst_reached && dst != n && (dst as usize) < self.nodes.len() && !self.place[dst as usize].silent(now) {
            // The addressed receiver is beyond range: its loss is recorded.
            self.stats.audience += 1;
            self.stats.losses[LossReason::OutOfRange.index()] += 1;
            self.bin_of(now).lost[LossReason::OutOfRange.index()] += 1;
            self.rec.rx(now, dst, uid, &f, bits, RxOutcome::Lost(LossReason::OutOfRange));
        }
        // The arrival ends take the sequence numbers they would have taken
        // if each were scheduled here, in audience order: the queue pops
        // them exactly as if they were all on it.
        let seq_base = self.queue.reserve_seqs(train.len() as u64);
        sort_train(&mut self.nodes[n as usize].train_order, &mut train, &mut self.train_scratch);
        if let Some(&(end, k, r)) = train.first() {
            self.queue.schedule_reserved(end, seq_base + k, NetEvent::ArrivalEnd { rx: r, tx: slot_id }.into());
        }
        self.txs[slot_id as usize] = Some(TxSlot { frame: f, uid, bits, pending, train, next: 0, seq_base });
        self.queue.schedule(now + airtime, NetEvent::TxEnd { node: n, tx: slot_id }.into());
    }

    /// The arrival end of `tx` at the head of its train has been popped:
    /// returns its audience position, and the next one, `(end, sequence
    /// number, receiver)`, which now heads the train. The caller runs it
    /// at once or puts it on the queue.
    pub(super) fn advance_train(&mut self, tx: u32) -> (u32, Option<(SimTime, u64, NodeId)>) {
        let slot = self.txs[tx as usize].as_mut().expect("live tx");
        let k = slot.train[slot.next as usize].1 as u32;
        slot.next += 1;
        let next = slot.train.get(slot.next as usize).map(|&(end, j, r)| (end, slot.seq_base + j, r));
        (k, next)
    }

    /// Decide the arrival of `tx` at `rx` that ends `now`, at position `k`
    /// of the sender's audience. The caller has advanced the train first
    /// (see [`Network::advance_train`], which gave `k`): deciding the last
    /// pending arrival may free the slot.
    pub(super) fn arrival_end(&mut self, now: SimTime, rx: NodeId, tx: u32, k: u32) {
        self.stats.in_flight -= 1;
        let silent = self.place[rx as usize].silent(now);
        let node = &mut self.nodes[rx as usize];
        // ns-3's lock-on receiver (phy::ns3) decides by its own rules.
        let (rec, ns3) = match self.ns3.as_ref() {
            Some(p) => {
                let d = p.finish(&mut node.rx, tx as u64, now, self.budget.noise_power).expect("arrival announced");
                (d.reception, Some((d.lock, d.outcome)))
            }
            None => (node.rx.finish(tx as u64, now).expect("arrival announced"), None),
        };
        let slot = self.txs[tx as usize].as_ref().expect("live tx");
        let bits = slot.bits;
        // Receive energy while decoding (ns-3: while a frame is held).
        let decodes = match ns3 {
            Some((lock, _)) => lock == Lock::Held,
            None => rec.signal >= self.budget.detect_snr * self.budget.noise_power,
        };
        if decodes && !rec.half_duplex {
            node.rx_time += rec.end - rec.start;
        }
        let u = if ns3.is_none() && needs_draw(&rec, &self.budget) { node.decode_rng.random::<f64>() } else { 0.0 };
        // A modem that died during the arrival decodes nothing; the loss
        // is its own half-duplex-like silence, counted as half-duplex.
        let outcome = if silent {
            RxOutcome::Lost(LossReason::HalfDuplex)
        } else if let Some((_, outcome)) = ns3 {
            outcome
        } else {
            let budget = &self.budget;
            let memo = &mut self.link_memo[slot.frame.src as usize][k as usize];
            let brackets = match self.per_brackets.iter().position(|b| b.bits() == bits) {
                Some(i) => &self.per_brackets[i],
                None => {
                    self.per_brackets.push(PerBrackets::new(budget, bits));
                    self.per_brackets.last().expect("pushed")
                }
            };
            let lost = |sinr: f64, u: f64| brackets.lost(budget, sinr, u);
            decide_with(&rec, budget, self.collision, u, |snr| memo.noise_per(rec.signal, snr, bits, budget), lost)
        };
        self.rec.rx(now, rx, slot.uid, &slot.frame, bits, outcome);
        match outcome {
            RxOutcome::Received => {
                self.stats.received += 1;
                self.bin_of(now).received += 1;
                // The frame is borrowed from its slot, not cloned.
                let frame = &self.txs[tx as usize].as_ref().expect("live tx").frame;
                self.relay_view.heard(rx, frame);
                if self.nodes[rx as usize].power.learns() {
                    // The SNR the receiver measures, over its threshold.
                    let margin_db =
                        crate::acoustic::db(rec.signal / (self.budget.noise_power * self.budget.detect_snr));
                    self.nodes[rx as usize].power.heard(frame, now, margin_db);
                }
                if self.observes(rx) {
                    let h = Heard {
                        at: now,
                        rx,
                        kind: frame.kind,
                        src: frame.src,
                        origin: frame.origin,
                        pos: frame.pos,
                        vel: frame.vel,
                        stamp_ns: frame.stamp_ns,
                        hops: frame.hops.clone(),
                        final_dst: frame.final_dst,
                        data_bits: if frame.kind == FrameKind::Data { frame.data_bits } else { 0 },
                        created_ns: if frame.kind == FrameKind::Data { frame.created_ns } else { 0 },
                    };
                    self.push_observation(now, Observation::Decoded(h));
                }
                let frame = &self.txs[tx as usize].as_ref().expect("live tx").frame;
                if frame.is_for(rx) || !self.nodes[rx as usize].mac.ignores_overheard() {
                    let mut out = self.action_pool.pop().unwrap_or_default();
                    let kin = self.place[rx as usize].kin;
                    call_mac(
                        &mut self.nodes[rx as usize],
                        kin,
                        &self.timing,
                        now,
                        rx,
                        MacInput::Received(frame),
                        &mut out,
                    );
                    self.apply_all(now, rx, out);
                }
            }
            RxOutcome::Lost(r) => {
                self.stats.losses[r.index()] += 1;
                self.bin_of(now).lost[r.index()] += 1;
                // What the receiver can observe of the loss (see `Observation::Lost`).
                let detected = rec.signal >= self.budget.detect_snr * self.budget.noise_power;
                let observable = matches!(r, LossReason::Collision | LossReason::BitErrors | LossReason::HalfDuplex);
                if detected && observable && !silent && self.observes(rx) {
                    let src = self.txs[tx as usize].as_ref().expect("live tx").frame.src;
                    self.push_observation(now, Observation::Lost { at: now, rx, src, reason: r });
                }
            }
        }
        self.release(tx);
    }
}

/// Sort an arrival train by (end, sequence offset). `order` is the
/// permutation that sorted the sender's previous train: when it sorts this
/// one too (a static sender, the same audience), applying it costs one
/// pass instead of a sort; otherwise the train is sorted and `order`
/// remembered. The second field of each entry is its index before sorting.
fn sort_train(
    order: &mut Vec<u32>,
    train: &mut Vec<(SimTime, u64, NodeId)>,
    scratch: &mut Vec<(SimTime, u64, NodeId)>,
) {
    let key = |e: &(SimTime, u64, NodeId)| (e.0, e.1);
    if order.len() == train.len() {
        scratch.clear();
        scratch.extend(order.iter().map(|&i| train[i as usize]));
        if scratch.windows(2).all(|w| key(&w[0]) < key(&w[1])) {
            std::mem::swap(train, scratch);
            return;
        }
    }
    train.sort_unstable_by_key(key);
    order.clear();
    order.extend(train.iter().map(|e| e.1 as u32));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(end: u64, k: u64) -> (SimTime, u64, NodeId) {
        (SimTime(end), k, k as NodeId + 10)
    }

    #[test]
    fn a_remembered_order_is_reused_only_while_it_sorts() {
        let mut order = Vec::new();
        let mut scratch = Vec::new();
        let mut t = vec![entry(30, 0), entry(10, 1), entry(20, 2), entry(10, 3)];
        sort_train(&mut order, &mut t, &mut scratch);
        assert_eq!(t, vec![entry(10, 1), entry(10, 3), entry(20, 2), entry(30, 0)]);
        assert_eq!(order, vec![1, 3, 2, 0]);
        // The same shape again: the remembered order sorts it.
        let mut t = vec![entry(31, 0), entry(11, 1), entry(21, 2), entry(12, 3)];
        sort_train(&mut order, &mut t, &mut scratch);
        assert_eq!(t, vec![entry(11, 1), entry(12, 3), entry(21, 2), entry(31, 0)]);
        // Receivers moved: the order no longer sorts, a real sort does.
        let mut t = vec![entry(5, 0), entry(11, 1), entry(21, 2), entry(12, 3)];
        sort_train(&mut order, &mut t, &mut scratch);
        assert_eq!(t, vec![entry(5, 0), entry(11, 1), entry(12, 3), entry(21, 2)]);
        assert_eq!(order, vec![0, 1, 3, 2]);
        // Another audience size: sorted afresh.
        let mut t = vec![entry(9, 0), entry(3, 1)];
        sort_train(&mut order, &mut t, &mut scratch);
        assert_eq!(t, vec![entry(3, 1), entry(9, 0)]);
    }
}
