//! The physical side of the network: a frame leaves its sender, reaches
//! every receiver in range after its propagation delay, and is decided at
//! the end of each arrival.

use rand::RngExt;

use super::{call_mac, distance, Event, Heard, Network, TxSlot};
use crate::acoustic::{from_db, propagation_delay_s};
use crate::kernel::{NodeId, SimDuration, SimTime};
use crate::mac::{Frame, FrameKind, MacInput};
use crate::phy::{decide_with, needs_draw, LossReason, PerBrackets, RxOutcome};

impl Network {
    /// Linear channel gain `10^(−loss/10)` over `d` metres from `a` to `b`,
    /// cached per pair while the distance stays bit-identical (static nodes).
    fn gain(&mut self, a: NodeId, b: NodeId, d: f64) -> f64 {
        let slot = self.gain_cache.slot(a, b);
        if slot.0.to_bits() == d.to_bits() {
            return slot.1;
        }
        let g = from_db(-self.channel.path_loss_db(d, self.modem.carrier_khz));
        *slot = (d, g);
        g
    }

    /// The power level of a frame `f` that node `n` sends now.
    fn level_of(&mut self, now: SimTime, n: NodeId, f: &Frame) -> usize {
        let top = self.modem.max_level();
        let own = f.origin == n && matches!(f.kind, FrameKind::Rts | FrameKind::Data);
        if !own || !self.nodes[n as usize].power.learns() {
            return top;
        }
        let dst = f.final_dst as usize;
        let d = if dst < self.nodes.len() {
            distance(self.nodes[n as usize].kin.pos_at(now), self.nodes[dst].kin.pos_at(now))
        } else {
            self.modem.max_range_m
        };
        let data_bits = self.data_header_bits + f.data_bits;
        let link = super::power::LinkModel { channel: &self.channel, modem: &self.modem, budget: &self.budget };
        self.nodes[n as usize].power.level(top, || link.observe(d, data_bits))
    }

    pub(super) fn transmit(&mut self, now: SimTime, n: NodeId, mut f: Frame) {
        if self.nodes[n as usize].tx_until > now {
            self.fail(format!("node {n}'s MAC transmitted while its modem was busy at t = {now} s"));
            return;
        }
        let kin = self.nodes[n as usize].kin;
        let p_s = kin.pos_at(now);
        f.src = n;
        f.stamp_ns = now.as_nanos();
        f.pos = [p_s[0] as f32, p_s[1] as f32, p_s[2] as f32];
        f.vel = [kin.vel[0] as f32, kin.vel[1] as f32, kin.vel[2] as f32];
        let bits = f.bits();
        let airtime = self.timing.airtime(bits);
        let slot_id = match self.free.pop() {
            Some(i) => i,
            None => {
                self.txs.push(None);
                (self.txs.len() - 1) as u32
            }
        };
        self.nodes[n as usize].tx_until = now + airtime;
        if self.nodes[n as usize].silent(now) {
            // A dead modem: the MAC believes it sent, nobody hears it.
            self.txs[slot_id as usize] = Some(TxSlot { frame: f, uid: u64::MAX, bits, pending: 1 });
            self.queue.schedule(now + airtime, Event::TxEnd { node: n, tx: slot_id });
            return;
        }
        let level = self.level_of(now, n, &f);
        let power_w = self.modem.power_levels_w[level];
        let uid = self.next_uid;
        self.next_uid += 1;
        self.rec.tx(now, n, uid, &f, bits, level);
        if f.kind == FrameKind::Data {
            // Count each packet once, not its retransmissions.
            let key = Some(((f.final_dst as u64) << 16) | f.seq as u64);
            if f.origin == n && self.nodes[n as usize].last_data != key {
                self.nodes[n as usize].last_data = key;
                self.stats.data_sent += 1;
            }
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
            if f.origin == n && matches!(f.kind, FrameKind::Rts | FrameKind::Data) {
                node.power.charge(power_w, max_w, airtime.as_secs_f64());
            }
            node.rx.transmit(now, now + airtime);
        }
        let c = self.timing.sound_speed_mps;
        let mut pending = 1u32;
        let dst = f.dst;
        let mut dst_reached = false;
        let mut cands = std::mem::take(&mut self.candidates);
        match &self.grid {
            Some(g) => g.candidates(p_s, &mut cands),
            None => {
                cands.clear();
                cands.extend(0..self.nodes.len() as NodeId);
            }
        }
        for &r in &cands {
            if r == n || self.nodes[r as usize].silent(now) {
                continue;
            }
            let rk = self.nodes[r as usize].kin;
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
            let gain = self.gain(n, r, d);
            let signal = self.budget.rx_power_gain(level, gain);
            let start = now + SimDuration::from_secs_f64_trusted(tau);
            self.nodes[r as usize].rx.announce(slot_id as u64, signal, start, start + airtime);
            self.queue.schedule(start + airtime, Event::ArrivalEnd { rx: r, tx: slot_id });
            self.stats.audience += 1;
            self.stats.in_flight += 1;
            pending += 1;
        }
        self.candidates = cands;
        if !dst_reached && dst != n && (dst as usize) < self.nodes.len() && !self.nodes[dst as usize].silent(now) {
            // The addressed receiver is beyond range: its loss is recorded.
            self.stats.audience += 1;
            self.stats.losses[LossReason::OutOfRange.index()] += 1;
            self.bin_of(now).lost[LossReason::OutOfRange.index()] += 1;
            self.rec.rx(now, dst, uid, &f, bits, RxOutcome::Lost(LossReason::OutOfRange));
        }
        self.txs[slot_id as usize] = Some(TxSlot { frame: f, uid, bits, pending });
        self.queue.schedule(now + airtime, Event::TxEnd { node: n, tx: slot_id });
    }

    pub(super) fn arrival_end(&mut self, now: SimTime, rx: NodeId, tx: u32) {
        self.stats.in_flight -= 1;
        let node = &mut self.nodes[rx as usize];
        let rec = node.rx.finish(tx as u64, now).expect("arrival announced");
        let slot = self.txs[tx as usize].as_ref().expect("live tx");
        let bits = slot.bits;
        if !rec.half_duplex && rec.signal >= self.budget.detect_snr * self.budget.noise_power {
            node.rx_time += rec.end - rec.start;
        }
        let u = if needs_draw(&rec, &self.budget) { node.decode_rng.random::<f64>() } else { 0.0 };
        // A modem that died during the arrival decodes nothing; the loss
        // is its own half-duplex-like silence, counted as half-duplex.
        let outcome = if node.silent(now) {
            RxOutcome::Lost(LossReason::HalfDuplex)
        } else {
            let budget = &self.budget;
            let cache = self.per_cache.slot(slot.frame.src, rx);
            let brackets = match self.per_brackets.iter().position(|b| b.bits() == bits) {
                Some(i) => &self.per_brackets[i],
                None => {
                    self.per_brackets.push(PerBrackets::new(budget, bits));
                    self.per_brackets.last().expect("pushed")
                }
            };
            let lost = |sinr: f64, u: f64| brackets.lost(budget, sinr, u);
            decide_with(
                &rec,
                budget,
                self.collision,
                u,
                |snr| {
                    // The noise-only error of a link depends on the received
                    // power and the frame size alone: static links repeat both.
                    if cache.0 == rec.signal.to_bits() && cache.1 == bits {
                        return cache.2;
                    }
                    let p = budget.packet_error(snr, bits);
                    *cache = (rec.signal.to_bits(), bits, p);
                    p
                },
                lost,
            )
        };
        self.rec.rx(now, rx, slot.uid, &slot.frame, bits, outcome);
        match outcome {
            RxOutcome::Received => {
                self.stats.received += 1;
                self.bin_of(now).received += 1;
                // The frame is borrowed from its slot, not cloned.
                let frame = &self.txs[tx as usize].as_ref().expect("live tx").frame;
                if let Some(h) = self.heard.as_mut() {
                    h.push(Heard {
                        at: now,
                        rx,
                        kind: frame.kind,
                        src: frame.src,
                        origin: frame.origin,
                        pos: frame.pos,
                        vel: frame.vel,
                        stamp_ns: frame.stamp_ns,
                        hops: frame.hops.clone(),
                    });
                }
                let mut out = self.action_pool.pop().unwrap_or_default();
                call_mac(&mut self.nodes[rx as usize], &self.timing, now, rx, MacInput::Received(frame), &mut out);
                self.apply_all(now, rx, out);
            }
            RxOutcome::Lost(r) => {
                self.stats.losses[r.index()] += 1;
                self.bin_of(now).lost[r.index()] += 1;
            }
        }
        self.release(tx);
    }
}
