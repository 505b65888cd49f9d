//! Bit and packet error rates of the modem's modulation.

use serde::{Deserialize, Serialize};

/// Modulation of a modem, which fixes its BER curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Modulation {
    /// Coherent BPSK: `Q(√(2γ))`.
    Bpsk,
    /// Coherent binary FSK: `Q(√γ)`.
    BfskCoherent,
    /// Non-coherent binary FSK: `½ e^{−γ/2}`.
    BfskNoncoherent,
    /// Differential PSK: `½ e^{−γ}`.
    Dpsk,
}

/// Gaussian tail `Q(x) = ½ erfc(x / √2)`.
fn q_function(x: f64) -> f64 {
    0.5 * libm::erfc(x / core::f64::consts::SQRT_2)
}

/// Bit error rate at `ebn0` = Eb/N0 as a linear ratio (not dB).
pub fn ber(modulation: Modulation, ebn0: f64) -> f64 {
    let g = ebn0.max(0.0);
    match modulation {
        Modulation::Bpsk => q_function(libm::sqrt(2.0 * g)),
        Modulation::BfskCoherent => q_function(libm::sqrt(g)),
        Modulation::BfskNoncoherent => 0.5 * libm::exp(-g / 2.0),
        Modulation::Dpsk => 0.5 * libm::exp(-g),
    }
}

/// Packet error `P_error = 1 − (1 − BER)^{N_bit}`, computed as
/// `−expm1(N log1p(−BER))` so that tiny BERs keep their precision.
pub fn packet_error(ber: f64, bits: u32) -> f64 {
    let b = ber.clamp(0.0, 1.0);
    if b >= 1.0 {
        return if bits == 0 { 0.0 } else { 1.0 };
    }
    -libm::expm1(bits as f64 * libm::log1p(-b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn q_function_known_values() {
        assert!((q_function(0.0) - 0.5).abs() < 1e-15);
        // Tabulated: Q(1) = 0.158655, Q(3) = 1.349898e-3.
        assert!((q_function(1.0) - 0.158_655_253_9).abs() < 1e-9);
        assert!((q_function(3.0) - 1.349_898_032e-3).abs() < 1e-11);
    }

    #[test]
    fn ber_curves() {
        // BPSK at Eb/N0 = 9.6 dB is the classic 1e-5 point.
        let g = 10f64.powf(0.96);
        let b = ber(Modulation::Bpsk, g);
        assert!(b > 0.9e-5 && b < 1.1e-5, "{b}");
        assert!((ber(Modulation::BfskNoncoherent, 2.0) - 0.5 * (-1.0f64).exp()).abs() < 1e-15);
        assert!((ber(Modulation::Dpsk, 3.0) - 0.5 * (-3.0f64).exp()).abs() < 1e-15);
        // Coherent BFSK needs 3 dB more than BPSK for the same BER.
        assert!((ber(Modulation::BfskCoherent, 2.0 * g) - b).abs() < 1e-18);
        // At zero SNR every scheme guesses.
        for m in [Modulation::Bpsk, Modulation::BfskCoherent, Modulation::BfskNoncoherent, Modulation::Dpsk] {
            assert!((ber(m, 0.0) - 0.5).abs() < 1e-15);
        }
    }

    #[test]
    fn packet_error_limits() {
        assert_eq!(packet_error(0.0, 1000), 0.0);
        assert_eq!(packet_error(1.0, 8), 1.0);
        let p = packet_error(1e-3, 1000);
        assert!((p - (1.0 - 0.999f64.powi(1000))).abs() < 1e-12);
        // Tiny BER: P ≈ N · BER.
        assert!((packet_error(1e-15, 1000) / 1e-12 - 1.0).abs() < 1e-6);
    }
}
