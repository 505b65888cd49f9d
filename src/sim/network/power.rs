//! Transmit-power control at a node (DESIGN.md §8).
//!
//! The frames a node sends for its own packet (RTS and DATA, every
//! attempt) go out at the level chosen for that packet; replies and
//! relayed frames at the maximum. With the learner, the level is chosen
//! when a packet's first frame leaves, from the state of the link to its
//! final destination — the capacity ratio `E_trans / R` at maximum power
//! and the DATA frame's `P_error` there, both from the channel model at
//! the true distance (the source knows where its destination is: it hears
//! it) — and the packet's outcome (acknowledged or dropped) with the energy
//! it cost closes the learner's step. MACs serve one packet at a time, so
//! a node's origin frames between two packet ends belong to one packet.

use crate::acoustic::{capacity_bps, db, from_db, ChannelModel};
use crate::kernel::StreamRng;
use crate::learning::qlearn::{PowerPolicy, TxOutcome};
use crate::phy::{LinkBudget, ModemParams};

#[derive(Clone, Copy, Debug)]
struct Episode {
    state: usize,
    level: usize,
    energy_j: f64,
    energy_at_max_j: f64,
}

/// A node's power controller.
pub struct PowerCtl {
    policy: PowerPolicy,
    rng: StreamRng,
    open: Option<Episode>,
}

/// What the state of a link is computed from.
pub struct LinkModel<'a> {
    /// Channel.
    pub channel: &'a ChannelModel,
    /// Modem.
    pub modem: &'a ModemParams,
    /// Budget of the modem in the channel.
    pub budget: &'a LinkBudget,
}

impl LinkModel<'_> {
    /// `(capacity ratio E_trans / R, P_error of a frame of `bits`)` at
    /// maximum power over `distance_m`.
    pub fn observe(&self, distance_m: f64, bits: u32) -> (f64, f64) {
        let m = self.modem;
        let top = m.max_level();
        let sl = self.budget.source_level_db[top];
        let b = m.bandwidth_hz;
        let (lo, hi) = (m.carrier_khz - b / 2000.0, m.carrier_khz + b / 2000.0);
        let cap = capacity_bps(lo, hi, |f| {
            from_db(sl - db(b) - self.channel.path_loss_db(distance_m, f) - self.channel.noise_psd_db(f))
        });
        let snr =
            self.budget.rx_power(top, self.channel.path_loss_db(distance_m, m.carrier_khz)) / self.budget.noise_power;
        (cap / m.bit_rate_bps, self.budget.packet_error(snr, bits))
    }
}

impl PowerCtl {
    /// A controller with `policy`, exploring from `rng`.
    pub fn new(policy: PowerPolicy, rng: StreamRng) -> PowerCtl {
        PowerCtl { policy, rng, open: None }
    }

    /// Does it ever choose anything but the maximum?
    pub fn learns(&self) -> bool {
        matches!(self.policy, PowerPolicy::Learned(_))
    }

    /// The level of an own-packet frame; `observe` computes the link
    /// state the first time a packet needs it.
    pub fn level(&mut self, max_level: usize, observe: impl FnOnce() -> (f64, f64)) -> usize {
        if let Some(ep) = self.open {
            return ep.level;
        }
        let PowerPolicy::Learned(learner) = &self.policy else { return max_level };
        let (c, perr) = observe();
        let state = learner.params().state.state(c, 1.0, perr);
        let level = self.policy.choose(state, &mut self.rng);
        self.open = Some(Episode { state, level, energy_j: 0.0, energy_at_max_j: 0.0 });
        level
    }

    /// Charge an own-packet frame of `airtime_s` at `power_w` (the
    /// maximum being `max_power_w`) to the open packet.
    pub fn charge(&mut self, power_w: f64, max_power_w: f64, airtime_s: f64) {
        if let Some(ep) = self.open.as_mut() {
            ep.energy_j += power_w * airtime_s;
            ep.energy_at_max_j += max_power_w * airtime_s;
        }
    }

    /// The open packet ended, `delivered` or not.
    pub fn close(&mut self, delivered: bool) {
        if let Some(ep) = self.open.take() {
            let outcome = TxOutcome { delivered, energy_j: ep.energy_j, energy_at_max_j: ep.energy_at_max_j };
            self.policy.observe(ep.state, ep.level, outcome, ep.state);
        }
    }
}
