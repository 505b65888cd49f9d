//! Frame durations and the guard times derived from the maximum range.

use crate::kernel::SimDuration;

/// Durations every protocol needs, fixed for a run.
#[derive(Clone, Debug, PartialEq)]
pub struct MacTiming {
    /// Bit rate, bit/s.
    pub bit_rate_bps: f64,
    /// Pmax: the maximum one-way propagation delay, `range / c`.
    pub p_max: SimDuration,
    /// Turnaround between the end of a reception and a reply (0 by default).
    pub turnaround: SimDuration,
    /// Speed of sound, m/s (for the "response adjustment" from positions).
    pub sound_speed_mps: f64,
}

impl MacTiming {
    /// Timing for bit rate `bit_rate_bps`, maximum range `range_m` and
    /// sound speed `c_mps`, with turnaround `turnaround_s`.
    pub fn new(bit_rate_bps: f64, range_m: f64, c_mps: f64, turnaround_s: f64) -> MacTiming {
        MacTiming {
            bit_rate_bps,
            p_max: SimDuration::from_secs_f64(range_m / c_mps),
            turnaround: SimDuration::from_secs_f64(turnaround_s),
            sound_speed_mps: c_mps,
        }
    }

    /// Airtime of `bits` at the bit rate, rounded to the nearest ns once.
    pub fn airtime(&self, bits: u32) -> SimDuration {
        SimDuration::from_secs_f64(bits as f64 / self.bit_rate_bps)
    }

    /// One-way delay over `distance_m`, rounded to the nearest ns once
    /// (the same rounding the simulator applies to a propagation delay).
    pub fn delay(&self, distance_m: f64) -> SimDuration {
        SimDuration::from_secs_f64(distance_m / self.sound_speed_mps)
    }

    /// The paper's guard gap CML (`CML_RTS = CML_CTS = Pmax`).
    pub fn cml(&self) -> SimDuration {
        self.p_max
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn airtime_and_guard() {
        let t = MacTiming::new(4096.0, 3000.0, 1500.0, 0.0);
        assert_eq!(t.airtime(4096).as_nanos(), 1_000_000_000);
        assert_eq!(t.airtime(1).as_nanos(), 244_141); // 1/4096 s = 244140.625 ns
        assert_eq!(t.p_max.as_nanos(), 2_000_000_000);
        assert_eq!(t.cml(), t.p_max);
    }
}
