//! Q-learning transmit-power control (DESIGN.md §8, paper §2.3 eqs. 15–17).
//!
//! # Actions
//!
//! Indices `0..n_levels` of the modem's power levels, **in ascending order
//! of power** (the caller sorts the modem's list); index `n_levels − 1` is
//! the maximum power, which the [`PowerPolicy::FixedMax`] baseline always
//! uses.
//!
//! # State (eq. 16, interpretation)
//!
//! The paper's state is `s = E_trans + P_error`: a channel capacity (bit/s)
//! plus a probability, which only makes sense after normalisation. Here the
//! capacity is divided by the modem's bit rate, `c = E_trans / R`
//! (dimensionless: c ≥ 1 means the channel can carry the bit rate), and
//! [`StateQuantiser`] maps `(c, P_error)` to a state index:
//!
//! - [`StateQuantiser::Grid`] (default): `c` and `P_error` are binned
//!   separately by ascending edge lists and combined,
//!   `state = bin_c · n_perr + bin_perr`; "+" of the paper read as
//!   "together with".
//! - [`StateQuantiser::Sum`]: the literal sum `c + P_error`, binned.
//!
//! A value `x` falls in bin `#{edges ≤ x}` (so `edges.len() + 1` bins); NaN
//! falls in bin 0. The caller chooses at which power the channel is
//! evaluated; evaluating it at a fixed reference power (say the maximum)
//! makes the state describe the channel, not the last action.
//!
//! # Episodes and reward (eq. 17, interpretation)
//!
//! The paper: "each transmission action attempts to transmit the total
//! packets", with reward
//! `r = π [ (p_r − 1) n_pts + (n_pts − p_Ediss) m_pr / n_pts² ]`.
//! Read here as: an *episode* is `n_pts` packets sent at one power level
//! (the learner commits to its choice for the episode); at its end,
//!
//! - `p_r = 1 + ⌊(m_pr − 1) · d / n⌋ ∈ {1, …, m_pr}` is the reception level
//!   of `d` packets delivered out of `n` sent (`m_pr` levels; by default
//!   `m_pr = n_pts + 1`, one level per packet count, so `p_r − 1 = d`);
//! - `p_Ediss = n · E / E_max ∈ [0, n]` is the energy dissipated, `E`, in
//!   units of the episode's energy at maximum power `E_max` (so the term
//!   `n − p_Ediss` is the energy saved, counted in packets' worth);
//! - `π` is a scale (the paper's quantisation step factor).
//!
//! The reward rises with packets received (`π n` per reception level) and
//! falls with energy spent (at most `π m_pr / n` over the whole range). One
//! more reception level outweighs any energy saving when `n² > m_pr`, which
//! [`QLearnParams::validate`] enforces: the learner first delivers, then
//! saves energy. (With one-packet episodes the formula cannot have that
//! property, which is why episodes are longer.)
//!
//! # Update and exploration
//!
//! `w(s,a) ← w(s,a) + α [r + γ max_a' w(s',a') − w(s,a)]` once per episode,
//! `s` the state when the episode started and `s'` the state passed with its
//! last packet. ε-greedy (eq. 15): with probability ε a uniformly random
//! level, else the greedy one, ties to the lowest (cheapest) level;
//! `ε_k = ε_end + (ε_start − ε_end) · exp(−k / K)` after `k` episodes.
//! Exploration draws come from the `&mut StreamRng` the caller passes: one
//! `f64` per episode, plus one integer when it explores.

use serde::{Deserialize, Serialize};

use crate::error::{check, FieldError};
use crate::kernel::StreamRng;
use rand::RngExt;

/// Maps the channel observation to a state index (see module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum StateQuantiser {
    /// Separate bins for the capacity ratio `c = E_trans / R` and for
    /// `P_error`, combined as `bin_c · (perr_edges + 1) + bin_perr`.
    Grid {
        /// Ascending bin edges of `c` (dimensionless).
        capacity_ratio_edges: Vec<f64>,
        /// Ascending bin edges of `P_error` (in [0, 1]).
        packet_error_edges: Vec<f64>,
    },
    /// Bins of the paper's literal sum `c + P_error`.
    Sum {
        /// Ascending bin edges of `c + P_error`.
        edges: Vec<f64>,
    },
}

impl Default for StateQuantiser {
    fn default() -> Self {
        StateQuantiser::Grid {
            capacity_ratio_edges: vec![0.5, 1.0, 2.0, 4.0, 8.0],
            packet_error_edges: vec![0.05, 0.2, 0.5],
        }
    }
}

fn bin(edges: &[f64], x: f64) -> usize {
    if x.is_nan() {
        return 0;
    }
    edges.iter().take_while(|&&e| e <= x).count()
}

fn check_edges(path: &str, edges: &[f64]) -> Result<(), FieldError> {
    for (i, e) in edges.iter().enumerate() {
        check::finite(&format!("{path}[{i}]"), *e)?;
        if i > 0 && *e <= edges[i - 1] {
            return Err(FieldError::new(
                format!("{path}[{i}]"),
                format!("edges must increase strictly, got {} after {}", e, edges[i - 1]),
            ));
        }
    }
    Ok(())
}

impl StateQuantiser {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        match self {
            StateQuantiser::Grid { capacity_ratio_edges, packet_error_edges } => {
                (capacity_ratio_edges.len() + 1) * (packet_error_edges.len() + 1)
            }
            StateQuantiser::Sum { edges } => edges.len() + 1,
        }
    }

    /// State index of a channel with capacity `capacity_bps` (E_trans,
    /// bit/s) for a modem of bit rate `bit_rate_bps`, and packet error
    /// probability `packet_error` (P_error, eq. 16).
    pub fn state(&self, capacity_bps: f64, bit_rate_bps: f64, packet_error: f64) -> usize {
        let c = capacity_bps / bit_rate_bps;
        match self {
            StateQuantiser::Grid { capacity_ratio_edges, packet_error_edges } => {
                bin(capacity_ratio_edges, c) * (packet_error_edges.len() + 1) + bin(packet_error_edges, packet_error)
            }
            StateQuantiser::Sum { edges } => bin(edges, c + packet_error),
        }
    }

    /// Edges must be finite and strictly increasing.
    pub fn validate(&self) -> Result<(), FieldError> {
        match self {
            StateQuantiser::Grid { capacity_ratio_edges, packet_error_edges } => {
                check_edges("Grid.capacity_ratio_edges", capacity_ratio_edges)?;
                check_edges("Grid.packet_error_edges", packet_error_edges)
            }
            StateQuantiser::Sum { edges } => check_edges("Sum.edges", edges),
        }
    }
}

fn d_alpha() -> f64 {
    0.1
}
fn d_gamma() -> f64 {
    0.9
}
fn d_eps_start() -> f64 {
    0.3
}
fn d_eps_end() -> f64 {
    0.01
}
fn d_eps_decay() -> f64 {
    200.0
}
fn d_pts() -> u32 {
    4
}
fn d_pi() -> f64 {
    1.0
}

/// Parameters of the power learner (defaults from DESIGN.md §8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QLearnParams {
    /// Learning rate α ∈ (0, 1] (default 0.1).
    #[serde(default = "d_alpha")]
    pub alpha: f64,
    /// Discount γ ∈ [0, 1) per episode (default 0.9).
    #[serde(default = "d_gamma")]
    pub gamma: f64,
    /// Initial exploration probability ε (default 0.3).
    #[serde(default = "d_eps_start")]
    pub epsilon_start: f64,
    /// Final exploration probability (default 0.01).
    #[serde(default = "d_eps_end")]
    pub epsilon_end: f64,
    /// Decay constant K of ε, in episodes (default 200).
    #[serde(default = "d_eps_decay")]
    pub epsilon_decay_episodes: f64,
    /// n_pts: packets per episode, all at one power level (default 4).
    #[serde(default = "d_pts")]
    pub packets_per_episode: u32,
    /// m_pr: number of reception levels; `None` → `n_pts + 1`.
    #[serde(default)]
    pub reception_levels: Option<u32>,
    /// π: reward scale (default 1).
    #[serde(default = "d_pi")]
    pub reward_scale: f64,
    /// Initial value of every w(s, a). `None` (default) is optimistic: the
    /// largest reward over `1 − γ`, so every level is tried before the
    /// learner settles (with zero initial values a level that looked good
    /// early is never revisited often enough for the others to catch up,
    /// because ε decays to 0.01).
    #[serde(default)]
    pub initial_q: Option<f64>,
    /// State quantisation.
    #[serde(default)]
    pub state: StateQuantiser,
}

impl Default for QLearnParams {
    fn default() -> Self {
        QLearnParams {
            alpha: d_alpha(),
            gamma: d_gamma(),
            epsilon_start: d_eps_start(),
            epsilon_end: d_eps_end(),
            epsilon_decay_episodes: d_eps_decay(),
            packets_per_episode: d_pts(),
            reception_levels: None,
            reward_scale: d_pi(),
            initial_q: None,
            state: StateQuantiser::default(),
        }
    }
}

impl QLearnParams {
    /// m_pr after defaulting.
    pub fn m_pr(&self) -> u32 {
        self.reception_levels.unwrap_or(self.packets_per_episode.saturating_add(1))
    }

    /// Reject meaningless values, including a reward in which an energy
    /// saving could outweigh a delivered packet (`n_pts² ≤ m_pr`).
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.alpha > 0.0 && self.alpha <= 1.0) {
            return Err(FieldError::new("alpha", format!("expected a value in (0, 1], got {}", self.alpha)));
        }
        if !(self.gamma >= 0.0 && self.gamma < 1.0) {
            return Err(FieldError::new("gamma", format!("expected a value in [0, 1), got {}", self.gamma)));
        }
        check::in_range("epsilon_start", self.epsilon_start, 0.0, 1.0)?;
        check::in_range("epsilon_end", self.epsilon_end, 0.0, self.epsilon_start)?;
        check::positive("epsilon_decay_episodes", self.epsilon_decay_episodes)?;
        check::positive("reward_scale", self.reward_scale)?;
        if let Some(q) = self.initial_q {
            check::finite("initial_q", q)?;
        }
        let n = self.packets_per_episode;
        if n == 0 {
            return Err(FieldError::new("packets_per_episode", "expected at least one packet per episode"));
        }
        let m = self.m_pr();
        if m < 2 {
            return Err(FieldError::new("reception_levels", format!("expected at least 2 reception levels, got {m}")));
        }
        if (n as u64) * (n as u64) <= m as u64 {
            return Err(FieldError::new(
                "packets_per_episode",
                format!(
                    "with n_pts = {n} and m_pr = {m} an energy saving can outweigh a \
                     delivered packet; need n_pts² > m_pr (use n_pts ≥ 2)"
                ),
            ));
        }
        self.state.validate().map_err(|e| e.prefixed("state"))
    }

    /// The largest reward an episode can earn: everything delivered at zero
    /// energy, `π [(m_pr − 1) n + m_pr / n]`.
    pub fn max_reward(&self) -> f64 {
        let n = self.packets_per_episode as f64;
        let m = self.m_pr() as f64;
        self.reward_scale * ((m - 1.0) * n + m / n)
    }

    /// The initial w(s, a) after defaulting (see [`Self::initial_q`]).
    pub fn initial_value(&self) -> f64 {
        self.initial_q.unwrap_or(self.max_reward() / (1.0 - self.gamma))
    }

    /// The reward of one episode (eq. 17, module docs): `delivered` of
    /// `sent` packets got through, `energy_j` was dissipated, and the same
    /// packets at maximum power would have cost `energy_at_max_j`.
    pub fn reward(&self, delivered: u32, sent: u32, energy_j: f64, energy_at_max_j: f64) -> f64 {
        if sent == 0 {
            return 0.0;
        }
        let n = sent as f64;
        let m = self.m_pr();
        let p_r = 1 + ((m - 1) as u64 * delivered.min(sent) as u64 / sent as u64) as u32;
        let p_ediss = if energy_at_max_j > 0.0 { n * energy_j / energy_at_max_j } else { 0.0 };
        self.reward_scale * ((p_r - 1) as f64 * n + (n - p_ediss) * m as f64 / (n * n))
    }
}

/// What one packet transmission cost and achieved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TxOutcome {
    /// The packet was delivered (acknowledged, or decoded at the receiver).
    pub delivered: bool,
    /// Energy the attempt dissipated, J (transmission at the chosen power,
    /// and whatever else the caller counts, e.g. retries).
    pub energy_j: f64,
    /// Energy the same attempt would have cost at maximum power, J.
    pub energy_at_max_j: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Episode {
    state: usize,
    action: usize,
    sent: u32,
    delivered: u32,
    energy_j: f64,
    energy_at_max_j: f64,
}

/// ε-greedy tabular Q-learner over power levels.
#[derive(Clone, Debug, PartialEq)]
pub struct PowerLearner {
    params: QLearnParams,
    n_levels: usize,
    n_states: usize,
    q: Vec<f64>,
    episodes: u64,
    current: Option<Episode>,
}

impl PowerLearner {
    /// A learner over `n_levels ≥ 1` power levels (ascending power).
    pub fn new(params: QLearnParams, n_levels: usize) -> Result<Self, FieldError> {
        params.validate()?;
        if n_levels == 0 {
            return Err(FieldError::new("power_levels", "expected at least one level"));
        }
        let n_states = params.state.n_states();
        Ok(PowerLearner {
            q: vec![params.initial_value(); n_states * n_levels],
            params,
            n_levels,
            n_states,
            episodes: 0,
            current: None,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &QLearnParams {
        &self.params
    }

    /// Number of power levels.
    pub fn n_levels(&self) -> usize {
        self.n_levels
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// The state index of a channel observation (see [`StateQuantiser`]).
    pub fn state(&self, capacity_bps: f64, bit_rate_bps: f64, packet_error: f64) -> usize {
        self.params.state.state(capacity_bps, bit_rate_bps, packet_error)
    }

    /// Completed episodes.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// The current exploration probability ε.
    pub fn epsilon(&self) -> f64 {
        let p = &self.params;
        p.epsilon_end
            + (p.epsilon_start - p.epsilon_end) * libm::exp(-(self.episodes as f64) / p.epsilon_decay_episodes)
    }

    /// w(s, a).
    pub fn q(&self, state: usize, action: usize) -> f64 {
        self.q[self.idx(state, action)]
    }

    /// The row w(s, ·).
    pub fn q_row(&self, state: usize) -> &[f64] {
        let s = state.min(self.n_states - 1);
        &self.q[s * self.n_levels..(s + 1) * self.n_levels]
    }

    /// argmax_a w(s, a), ties to the lowest level.
    pub fn greedy(&self, state: usize) -> usize {
        let row = self.q_row(state);
        let mut best = 0;
        for (a, v) in row.iter().enumerate() {
            if *v > row[best] {
                best = a;
            }
        }
        best
    }

    fn idx(&self, state: usize, action: usize) -> usize {
        // Out-of-range states clamp to the last state, so a caller's
        // off-by-one cannot panic inside a run.
        state.min(self.n_states - 1) * self.n_levels + action.min(self.n_levels - 1)
    }

    /// The power level for the next packet in `state`. Within an episode it
    /// returns the episode's level without drawing; at the start of an
    /// episode it draws (ε-greedy, eq. 15) and opens the episode.
    pub fn choose(&mut self, state: usize, rng: &mut StreamRng) -> usize {
        if let Some(ep) = &self.current {
            return ep.action;
        }
        let x: f64 = rng.random::<f64>();
        let action = if x <= self.epsilon() { rng.random_range(0..self.n_levels) } else { self.greedy(state) };
        self.current = Some(Episode { state, action, sent: 0, delivered: 0, energy_j: 0.0, energy_at_max_j: 0.0 });
        action
    }

    /// Record the outcome of one packet sent at `action` from `state`;
    /// `next_state` is the state observed after it. The packet joins the
    /// open episode if that episode used the same level (the episode keeps
    /// its starting state); otherwise a new episode starts at `(state,
    /// action)` and any partial one is discarded (Q-learning is off-policy,
    /// so packets sent by another policy teach it too). When the episode has
    /// `n_pts` packets, w is updated and the episode's reward returned.
    pub fn observe(&mut self, state: usize, action: usize, outcome: TxOutcome, next_state: usize) -> Option<f64> {
        let action = action.min(self.n_levels - 1);
        let mut ep = match self.current {
            Some(ep) if ep.action == action => ep,
            _ => Episode { state, action, sent: 0, delivered: 0, energy_j: 0.0, energy_at_max_j: 0.0 },
        };
        ep.sent += 1;
        ep.delivered += u32::from(outcome.delivered);
        ep.energy_j += outcome.energy_j;
        ep.energy_at_max_j += outcome.energy_at_max_j;
        if ep.sent < self.params.packets_per_episode {
            self.current = Some(ep);
            return None;
        }
        self.current = None;
        let r = self.params.reward(ep.delivered, ep.sent, ep.energy_j, ep.energy_at_max_j);
        let next_best = self.q_row(next_state).iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v));
        let i = self.idx(ep.state, ep.action);
        let target = r + self.params.gamma * next_best;
        self.q[i] += self.params.alpha * (target - self.q[i]);
        self.episodes += 1;
        Some(r)
    }
}

/// Transmit-power policy: the learner or the fixed-maximum baseline.
#[derive(Clone, Debug, PartialEq)]
pub enum PowerPolicy {
    /// Always the highest level; draws nothing, learns nothing.
    FixedMax {
        /// Number of power levels.
        n_levels: usize,
    },
    /// The Q-learner.
    Learned(Box<PowerLearner>),
}

impl PowerPolicy {
    /// The baseline over `n_levels` levels.
    pub fn fixed_max(n_levels: usize) -> Self {
        PowerPolicy::FixedMax { n_levels }
    }

    /// The learner as a policy.
    pub fn learned(learner: PowerLearner) -> Self {
        PowerPolicy::Learned(Box::new(learner))
    }

    /// The level for the next packet.
    pub fn choose(&mut self, state: usize, rng: &mut StreamRng) -> usize {
        match self {
            PowerPolicy::FixedMax { n_levels } => n_levels.saturating_sub(1),
            PowerPolicy::Learned(l) => l.choose(state, rng),
        }
    }

    /// Record an outcome (no-op for the baseline); see
    /// [`PowerLearner::observe`].
    pub fn observe(&mut self, state: usize, action: usize, outcome: TxOutcome, next_state: usize) -> Option<f64> {
        match self {
            PowerPolicy::FixedMax { .. } => None,
            PowerPolicy::Learned(l) => l.observe(state, action, outcome, next_state),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{stream_rng, Purpose};

    /// A synthetic channel: level a delivers with probability `p[a]` and
    /// costs `e[a]` J per packet; max power costs `e[last]`.
    struct Channel {
        p: Vec<f64>,
        e: Vec<f64>,
    }

    impl Channel {
        fn threshold(n: usize, k: usize) -> Self {
            Channel {
                p: (0..n).map(|a| if a >= k { 1.0 } else { 0.0 }).collect(),
                e: (0..n).map(|a| 0.5 * (a + 1) as f64).collect(),
            }
        }
        fn send(&self, a: usize, rng: &mut StreamRng) -> TxOutcome {
            TxOutcome {
                delivered: rng.random::<f64>() < self.p[a],
                energy_j: self.e[a],
                energy_at_max_j: *self.e.last().unwrap(),
            }
        }
    }

    /// Train `learner` on `channel` for `packets` packets in one state.
    fn train(learner: &mut PowerLearner, ch: &Channel, packets: usize, seed: u64) {
        let mut explore = stream_rng(seed, 1, Purpose::PowerLearner);
        let mut chan = stream_rng(seed, 2, Purpose::Decode);
        for _ in 0..packets {
            let a = learner.choose(0, &mut explore);
            let o = ch.send(a, &mut chan);
            learner.observe(0, a, o, 0);
        }
    }

    #[test]
    fn validate_checks_ranges_and_reward_dominance() {
        assert!(QLearnParams::default().validate().is_ok());
        let bad = |f: fn(&mut QLearnParams)| {
            let mut p = QLearnParams::default();
            f(&mut p);
            p.validate().unwrap_err().path
        };
        assert_eq!(bad(|p| p.alpha = 0.0), "alpha");
        assert_eq!(bad(|p| p.gamma = 1.0), "gamma");
        assert_eq!(bad(|p| p.epsilon_end = 0.5), "epsilon_end");
        assert_eq!(bad(|p| p.packets_per_episode = 1), "packets_per_episode");
        assert_eq!(bad(|p| p.reception_levels = Some(16)), "packets_per_episode");
        assert_eq!(bad(|p| p.reception_levels = Some(1)), "reception_levels");
        assert_eq!(bad(|p| p.state = StateQuantiser::Sum { edges: vec![1.0, 1.0] }), "state.Sum.edges[1]");
        assert!(PowerLearner::new(QLearnParams::default(), 0).is_err());
    }

    #[test]
    fn reward_rises_with_delivery_and_falls_with_energy() {
        for n in 2..=8u32 {
            let p = QLearnParams { packets_per_episode: n, ..QLearnParams::default() };
            let emax = n as f64 * 10.0;
            for d in 0..=n {
                // Falls with energy at fixed delivery.
                let r0 = p.reward(d, n, 0.2 * emax, emax);
                let r1 = p.reward(d, n, 0.8 * emax, emax);
                assert!(r0 > r1, "n {n} d {d}");
                // Any more-delivered episode beats any less-delivered one,
                // whatever the energy in [0, E_max] (dominance).
                if d < n {
                    let worst_more = p.reward(d + 1, n, emax, emax);
                    let best_less = p.reward(d, n, 0.0, emax);
                    assert!(worst_more > best_less, "n {n} d {d}");
                }
            }
            // Nothing delivered at maximum power earns nothing.
            assert_eq!(p.reward(0, n, emax, emax), 0.0);
            // Everything delivered at zero energy: π[n·n + n·(n+1)/n²].
            let want = (n * n) as f64 + (n + 1) as f64 / n as f64;
            assert!((p.reward(n, n, 0.0, emax) - want).abs() < 1e-12);
            assert!((p.max_reward() - want).abs() < 1e-12);
        }
    }

    #[test]
    fn quantiser_bins() {
        let q = StateQuantiser::default();
        assert_eq!(q.n_states(), 24);
        // c = 3000/1000 = 3 → bin 3 of [0.5, 1, 2, 4, 8]; P_error 0.1 → bin 1.
        assert_eq!(q.state(3000.0, 1000.0, 0.1), 3 * 4 + 1);
        assert_eq!(q.state(0.0, 1000.0, 0.0), 0);
        assert_eq!(q.state(1e9, 1000.0, 1.0), 23);
        // Edges belong to the upper bin.
        assert_eq!(q.state(1000.0, 1000.0, 0.5), 2 * 4 + 3);
        assert_eq!(q.state(f64::NAN, 1000.0, f64::NAN), 0);
        let s = StateQuantiser::Sum { edges: vec![1.0, 2.0] };
        assert_eq!(s.n_states(), 3);
        assert_eq!(s.state(900.0, 1000.0, 0.2), 1);
    }

    #[test]
    fn commits_to_one_level_per_episode() {
        let mut l =
            PowerLearner::new(QLearnParams { epsilon_start: 1.0, epsilon_end: 1.0, ..QLearnParams::default() }, 8)
                .unwrap();
        let ch = Channel::threshold(8, 3);
        let mut rng = stream_rng(1, 0, Purpose::PowerLearner);
        let mut chan = stream_rng(1, 1, Purpose::Decode);
        for ep in 0..50 {
            let a = l.choose(0, &mut rng);
            for k in 0..4 {
                assert_eq!(l.choose(0, &mut rng), a);
                let r = l.observe(0, a, ch.send(a, &mut chan), 0);
                assert_eq!(r.is_some(), k == 3);
            }
            assert_eq!(l.episodes(), ep + 1);
        }
    }

    /// All levels ≥ k deliver, energy grows with level: the cheapest level
    /// that delivers is learned, for every k (k = last: only max delivers).
    #[test]
    fn converges_to_the_cheapest_level_that_delivers() {
        let n = 6;
        for k in 0..n {
            let mut l = PowerLearner::new(QLearnParams::default(), n).unwrap();
            train(&mut l, &Channel::threshold(n, k), 4 * 1500, 10 + k as u64);
            assert_eq!(l.greedy(0), k, "k {k}: row {:?}", l.q_row(0));
            assert!(l.epsilon() < 0.011);
        }
    }

    /// A stochastic channel: the learned level is the argmax of the expected
    /// reward computed in closed form (binomial deliveries), and it beats
    /// fixed max power on energy per delivered packet with delivery within
    /// three points.
    #[test]
    fn learns_the_argmax_of_the_expected_reward_and_beats_fixed_max() {
        let ch = Channel { p: vec![0.05, 0.4, 0.7, 0.9, 1.0, 1.0], e: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0] };
        let params = QLearnParams { alpha: 0.05, epsilon_decay_episodes: 400.0, ..QLearnParams::default() };
        // Closed form: E[r | a] = Σ_d C(n,d) p^d (1−p)^(n−d) r(d, e_a).
        let n = params.packets_per_episode;
        let m = params.m_pr() as f64;
        let choose = |n: u32, d: u32| -> f64 { (0..d).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64) };
        let expected: Vec<f64> = (0..6)
            .map(|a| {
                (0..=n)
                    .map(|d| {
                        let pd = choose(n, d) * ch.p[a].powi(d as i32) * (1.0 - ch.p[a]).powi((n - d) as i32);
                        let level = ((m - 1.0) * d as f64 / n as f64).floor();
                        let nf = n as f64;
                        let e_norm = nf * ch.e[a] / ch.e[5];
                        pd * (level * nf + (nf - e_norm) * m / (nf * nf))
                    })
                    .sum()
            })
            .collect();
        let best = (0..6).max_by(|&a, &b| expected[a].partial_cmp(&expected[b]).unwrap()).unwrap();
        assert_eq!(best, 4);
        for seed in 0..4 {
            let mut l = PowerLearner::new(params.clone(), 6).unwrap();
            train(&mut l, &ch, 4 * 3000, 100 + seed);
            assert_eq!(l.greedy(0), best, "seed {seed}: {:?}", l.q_row(0));
            // Evaluate both policies on the same channel draws.
            let mut learned = PowerPolicy::learned(l);
            let mut fixed = PowerPolicy::fixed_max(6);
            let score = |pol: &mut PowerPolicy| {
                let mut explore = stream_rng(seed, 3, Purpose::PowerLearner);
                let mut chan = stream_rng(seed, 4, Purpose::Decode);
                let (mut delivered, mut energy) = (0u32, 0.0);
                for _ in 0..4000 {
                    let a = pol.choose(0, &mut explore);
                    let o = ch.send(a, &mut chan);
                    delivered += u32::from(o.delivered);
                    energy += o.energy_j;
                    pol.observe(0, a, o, 0);
                }
                (delivered as f64 / 4000.0, energy / delivered as f64)
            };
            let (dr_l, epp_l) = score(&mut learned);
            let (dr_f, epp_f) = score(&mut fixed);
            assert!(dr_l >= dr_f - 0.03, "delivery {dr_l} vs {dr_f}");
            assert!(epp_l < 0.9 * epp_f, "energy/packet {epp_l} vs {epp_f}");
        }
    }

    /// Two channel states with different thresholds: one policy per state.
    #[test]
    fn learns_a_policy_per_state() {
        let good = Channel::threshold(6, 1);
        let bad = Channel::threshold(6, 4);
        let mut l = PowerLearner::new(QLearnParams::default(), 6).unwrap();
        let mut explore = stream_rng(5, 1, Purpose::PowerLearner);
        let mut chan = stream_rng(5, 2, Purpose::Decode);
        let mut weather = stream_rng(5, 3, Purpose::Noise);
        let mut s = 0usize;
        for _ in 0..4 * 3000 {
            let a = l.choose(s, &mut explore);
            let ch = if s == 0 { &good } else { &bad };
            let o = ch.send(a, &mut chan);
            // The state changes only between episodes (every 4 packets).
            let next = if l.observe(s, a, o, s).is_some() && weather.random::<f64>() < 0.3 { 1 - s } else { s };
            s = next;
        }
        assert_eq!(l.greedy(0), 1, "{:?}", l.q_row(0));
        assert_eq!(l.greedy(1), 4, "{:?}", l.q_row(1));
    }

    #[test]
    fn deterministic_given_the_stream() {
        let ch = Channel { p: vec![0.2, 0.6, 0.95, 1.0], e: vec![1.0, 2.0, 3.0, 4.0] };
        let run = |seed: u64| {
            let mut l = PowerLearner::new(QLearnParams::default(), 4).unwrap();
            train(&mut l, &ch, 2000, seed);
            l.q_row(0).iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(run(8), run(8));
        assert_ne!(run(8), run(9));
    }

    #[test]
    fn fixed_max_uses_the_top_level_and_no_randomness() {
        let mut p = PowerPolicy::fixed_max(5);
        let mut rng = stream_rng(1, 1, Purpose::PowerLearner);
        let before = rng.clone();
        for _ in 0..10 {
            assert_eq!(p.choose(3, &mut rng), 4);
        }
        assert_eq!(rng, before);
        let o = TxOutcome { delivered: true, energy_j: 1.0, energy_at_max_j: 1.0 };
        assert_eq!(p.observe(0, 4, o, 0), None);
    }
}
