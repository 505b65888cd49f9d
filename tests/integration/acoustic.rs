//! The public channel functions against values computed independently
//! from the published formulas (Stojanovic 2007; Mackenzie 1981). The
//! reference numbers were computed in Python straight from the printed
//! equations (an implementation independent of this crate's).

use mauv::acoustic::{
    ber, mackenzie_sound_speed, noise_psd_db, packet_error, path_loss_db, thorp_db_per_km, Modulation,
};

fn close(a: f64, b: f64, tol: f64) {
    assert!((a - b).abs() <= tol, "{a} vs {b} (tol {tol})");
}

#[test]
fn thorp_absorption() {
    // α(1 kHz) = 0.11/2 + 44/4101 + 2.75e-4 + 0.003
    close(thorp_db_per_km(1.0), 0.069_004_090, 1e-8);
    close(thorp_db_per_km(10.0), 1.187_030, 1e-5);
    close(thorp_db_per_km(25.0), 6.104_805_101, 1e-8);
    close(thorp_db_per_km(100.0), 34.068_662_760, 1e-8);
    // Below 0.4 kHz: 0.002 + 0.11 f²/(1+f²) + 0.011 f² at 0.2 kHz.
    close(thorp_db_per_km(0.2), 0.006_670_769, 1e-8);
}

#[test]
fn stojanovic_noise() {
    // Sum of the four terms in linear power (s = 0.5, w = 0):
    // N(1 kHz) = 10 log10(10^1.7 + 10^(40 − 60 log10 1.03)/10 + 10^(50 − 40 log10 1.4)/10 + 10^−1.5)
    close(noise_psd_db(1.0, 0.5, 0.0), 45.372_625_07, 1e-7);
    // f = 10 kHz, s = 0.5, w = 5 m/s.
    close(noise_psd_db(10.0, 0.5, 5.0), 46.089_937_40, 1e-7);
    // f = 50 kHz, s = 1, w = 10 m/s.
    close(noise_psd_db(50.0, 1.0, 10.0), 39.636_830_58, 1e-7);
    // More shipping and wind means more noise.
    assert!(noise_psd_db(0.1, 1.0, 0.0) > noise_psd_db(0.1, 0.0, 0.0));
    assert!(noise_psd_db(20.0, 0.5, 15.0) > noise_psd_db(20.0, 0.5, 0.0));
}

#[test]
fn path_loss() {
    // 10 log A = k·10 log(l/l_ref) + (l/1000)·α(f).
    close(path_loss_db(1000.0, 10.0, 1.5, 1.0), 45.0 + 1.187_030, 1e-5);
    close(path_loss_db(5000.0, 25.0, 2.0, 1.0), 20.0 * 5000f64.log10() + 5.0 * 6.104_805_101, 1e-6);
    // Stojanovic's convention (l in km): at 1 km only absorption remains.
    close(path_loss_db(1000.0, 10.0, 1.5, 1000.0), 1.187_030, 1e-5);
}

#[test]
fn mackenzie() {
    // Mackenzie (1981) check value.
    close(mackenzie_sound_speed(25.0, 35.0, 20.0), 1534.62, 0.01);
    // c(0 °C, 35 ‰, 0 m) is the constant term.
    close(mackenzie_sound_speed(0.0, 35.0, 0.0), 1448.96, 1e-9);
    // 10 °C, 35 ‰, 1000 m: 1448.96 + 45.91 − 5.304 + 0.2374 + 16.30 + 0.1675 − 0.007139
    close(mackenzie_sound_speed(10.0, 35.0, 1000.0), 1_506.263_761, 1e-6);
}

#[test]
fn bit_and_packet_errors() {
    // BPSK Q(√(2γ)) at γ = 4 (6.02 dB): Q(2.828427) = 2.338_867e-3.
    close(ber(Modulation::Bpsk, 4.0), 2.338_867e-3, 1e-8);
    // Coherent BFSK Q(√γ) at γ = 4: Q(2) = 2.275_013e-2.
    close(ber(Modulation::BfskCoherent, 4.0), 2.275_013e-2, 1e-8);
    // Non-coherent BFSK ½e^{−γ/2}, DPSK ½e^{−γ}.
    close(ber(Modulation::BfskNoncoherent, 4.0), 0.5 * (-2.0f64).exp(), 1e-15);
    close(ber(Modulation::Dpsk, 4.0), 0.5 * (-4.0f64).exp(), 1e-15);
    // P_error = 1 − (1 − BER)^N.
    close(packet_error(1e-4, 1000), 1.0 - (1.0 - 1e-4f64).powi(1000), 1e-12);
    close(packet_error(0.5, 1), 0.5, 1e-15);
}
