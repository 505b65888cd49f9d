//! Ambient noise power spectral density (Stojanovic 2007, after Coates),
//! in dB re 1 µPa²/Hz, with f in kHz.

use super::{db_sum, from_db};

/// Turbulence: `17 − 30 log f`.
fn turbulence_noise_db(f_khz: f64) -> f64 {
    17.0 - 30.0 * libm::log10(f_khz)
}

/// Shipping, activity `s ∈ [0, 1]`: `40 + 20(s − 0.5) + 26 log f − 60 log(f + 0.03)`.
fn shipping_noise_db(f_khz: f64, shipping: f64) -> f64 {
    40.0 + 20.0 * (shipping - 0.5) + 26.0 * libm::log10(f_khz) - 60.0 * libm::log10(f_khz + 0.03)
}

/// Wind-driven waves, wind speed `w` in m/s: `50 + 7.5 √w + 20 log f − 40 log(f + 0.4)`.
fn wind_noise_db(f_khz: f64, wind_mps: f64) -> f64 {
    50.0 + 7.5 * libm::sqrt(wind_mps) + 20.0 * libm::log10(f_khz) - 40.0 * libm::log10(f_khz + 0.4)
}

/// Thermal: `−15 + 20 log f`.
fn thermal_noise_db(f_khz: f64) -> f64 {
    -15.0 + 20.0 * libm::log10(f_khz)
}

/// Total ambient noise PSD: the four terms summed in linear power.
pub fn noise_psd_db(f_khz: f64, shipping: f64, wind_mps: f64) -> f64 {
    db_sum(&[
        turbulence_noise_db(f_khz),
        shipping_noise_db(f_khz, shipping),
        wind_noise_db(f_khz, wind_mps),
        thermal_noise_db(f_khz),
    ])
}

/// Ambient noise plus the paper's vehicle self-noise `N_v` (a flat level,
/// dB re 1 µPa²/Hz), summed in linear power. `None` means no vehicle noise.
pub(super) fn total_noise_psd_db(f_khz: f64, shipping: f64, wind_mps: f64, vehicle_db: Option<f64>) -> f64 {
    let ambient = noise_psd_db(f_khz, shipping, wind_mps);
    match vehicle_db {
        Some(v) => super::db(from_db(ambient) + from_db(v)),
        None => ambient,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_at_one_khz() {
        // At f = 1 kHz, log f = 0.
        assert_eq!(turbulence_noise_db(1.0), 17.0);
        assert_eq!(thermal_noise_db(1.0), -15.0);
        let ship = 40.0 - 60.0 * (1.03f64).log10();
        assert!((shipping_noise_db(1.0, 0.5) - ship).abs() < 1e-12);
        let wind = 50.0 + 7.5 * 2.0 - 40.0 * (1.4f64).log10();
        assert!((wind_noise_db(1.0, 4.0) - wind).abs() < 1e-12);
    }

    #[test]
    fn total_is_a_power_sum() {
        let f: f64 = 20.0;
        let parts = [
            17.0 - 30.0 * f.log10(),
            40.0 + 26.0 * f.log10() - 60.0 * (f + 0.03f64).log10(),
            50.0 + 7.5 * 5f64.sqrt() + 20.0 * f.log10() - 40.0 * (f + 0.4f64).log10(),
            -15.0 + 20.0 * f.log10(),
        ];
        let expect = 10.0 * parts.iter().map(|p| 10f64.powf(p / 10.0)).sum::<f64>().log10();
        assert!((noise_psd_db(f, 0.5, 5.0) - expect).abs() < 1e-9);
        // The total exceeds its largest part by at most 10 log10(4).
        let max = parts.iter().cloned().fold(f64::MIN, f64::max);
        let total = noise_psd_db(f, 0.5, 5.0);
        assert!(total >= max && total <= max + 6.03);
        // Adding a vehicle noise equal to the ambient raises it by 3.01 dB.
        let with_v = total_noise_psd_db(f, 0.5, 5.0, Some(total));
        assert!((with_v - total - 10.0 * 2f64.log10()).abs() < 1e-9);
    }
}
