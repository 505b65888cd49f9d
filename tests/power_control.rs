//! Q-learning power control pays (issue 3, item 9): on the MAC-comparison
//! network, energy per delivered bit falls against fixed maximum power,
//! and the delivery ratio stays within 3 points — same seeds, same loads.

mod common;

fn mean(mac: &str, power: &str, load: f64) -> (f64, f64, f64) {
    let seeds = [1u64, 2, 3];
    let mut e = 0.0;
    let mut d = 0.0;
    let mut p = 0.0;
    for s in seeds {
        let r = common::simulate(
            &common::experiment("mac_compare_net.ron"),
            &[
                &format!("mac.kind={mac}"),
                &format!("power_control.kind={power}"),
                &format!("traffic.offered_load={load}"),
                &format!("seed={s}"),
            ],
        );
        e += r.network.energy_per_bit_j.expect("bits were delivered");
        d += r.network.delivery_ratio.expect("packets were generated");
        p += r.network.mean_tx_power_w.expect("frames were sent");
    }
    let n = seeds.len() as f64;
    (e / n, d / n, p / n)
}

#[test]
fn learned_power_saves_energy_without_losing_delivery() {
    for mac in ["aloha", "rts_cts", "contending"] {
        for load in [0.02, 0.05] {
            let (e_fix, d_fix, p_fix) = mean(mac, "fixed_max", load);
            let (e_q, d_q, p_q) = mean(mac, "q_learning", load);
            assert!(e_q < e_fix, "{mac} G={load}: energy/bit {e_q:.4e} J vs fixed {e_fix:.4e} J");
            assert!((d_q - d_fix).abs() <= 0.03, "{mac} G={load}: delivery {d_q:.3} vs fixed {d_fix:.3}");
            // It saves by transmitting below the maximum (32 W).
            assert!(p_fix > 31.99 && p_q < p_fix, "{mac} G={load}: mean power {p_q:.2} W vs {p_fix:.2} W");
        }
    }
}

#[test]
fn q_learning_without_acknowledgements_is_rejected() {
    let out = common::mauv(&[
        "check",
        "experiments/mac_compare_net.ron",
        "--set",
        "mac.kind=aloha",
        "--set",
        "mac.ack=false",
        "--set",
        "power_control.kind=q_learning",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("power_control.kind"));
}
