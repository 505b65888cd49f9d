//! Control allocation: the actuator commands that produce a requested
//! surge force, pitch moment and yaw moment at the present speed, by
//! inverting the static actuator models of [`forces`](super::forces).
//!
//! - Surge: the propeller force on the hull (1 − t) ρ D⁴ (K_T0 n² + s_T
//!   (V_a/D) n) = τ_X is a quadratic in n (rev/s) for n ≥ 0; its
//!   non-negative root is taken. A negative τ_X uses the reverse branch
//!   −(1 − t) ρ D⁴ K_T0 n² = τ_X.
//! - Pitch: the stern planes give M = x_s ½ ρ U_rv² A_s C_Lδ,s δ_s.
//! - Yaw: the rudder gives N = −x_r ½ ρ U_rh² A_r C_Lδ,r δ_r.
//!
//! Fin drag, hull forces and the actuator lags are not inverted: this is a
//! static map for a controller that closes the loop around it. Results are
//! saturated at the model's limits; at zero flow speed a fin cannot make a
//! moment and its command is 0. A non-finite request gives a zero command.

use nalgebra::Vector6;

use super::dynamics::{current_in_body, Attitude, Command, Current, VehicleState};
use super::model::VehicleModel;

/// Commands for a surge force `tau_surge_n` \[N\], pitch moment
/// `tau_pitch_nm` \[N m\] and yaw moment `tau_yaw_nm` \[N m\], evaluated at the
/// velocity `state.nu`, taken as the velocity through the water (exact in
/// still water; see [`allocate_in_current`] otherwise).
pub fn allocate(
    model: &VehicleModel,
    state: &VehicleState,
    tau_surge_n: f64,
    tau_pitch_nm: f64,
    tau_yaw_nm: f64,
) -> Command {
    allocate_at(model, &state.nu, tau_surge_n, tau_pitch_nm, tau_yaw_nm)
}

/// [`allocate`] at the velocity relative to the water, ν_r = ν − ν_c.
pub fn allocate_in_current(
    model: &VehicleModel,
    state: &VehicleState,
    current: &Current,
    tau_surge_n: f64,
    tau_pitch_nm: f64,
    tau_yaw_nm: f64,
) -> Command {
    let nu_r = state.nu - current_in_body(&Attitude::of(&state.eta), current);
    allocate_at(model, &nu_r, tau_surge_n, tau_pitch_nm, tau_yaw_nm)
}

fn allocate_at(
    model: &VehicleModel,
    nu_r: &Vector6<f64>,
    tau_surge_n: f64,
    tau_pitch_nm: f64,
    tau_yaw_nm: f64,
) -> Command {
    let p = &model.params;
    let rho = p.water.density_kg_m3;
    let (u, v, w) = (nu_r[0], nu_r[1], nu_r[2]);
    let u_r = libm::sqrt(u * u + v * v + w * w);
    let va = (1.0 - p.propeller.wake_fraction) * u_r;
    let rpm = 60.0 * shaft_speed_rps(model, tau_surge_n, va);

    let (r, s) = (&p.rudder, &p.stern);
    let pitch_gain = s.x_m * 0.5 * rho * (u * u + w * w) * s.area_m2 * s.lift_slope_per_rad;
    let yaw_gain = -r.x_m * 0.5 * rho * (u * u + v * v) * r.area_m2 * r.lift_slope_per_rad;
    let invert = |tau: f64, gain: f64| {
        if !tau.is_finite() || gain == 0.0 {
            0.0
        } else {
            tau / gain
        }
    };
    Command { rpm, rudder_rad: invert(tau_yaw_nm, yaw_gain), stern_rad: invert(tau_pitch_nm, pitch_gain) }
        .saturated(model)
}

/// n \[rev/s\] with (1 − t) T(n, V_a) = `tau_n`.
fn shaft_speed_rps(model: &VehicleModel, tau_n: f64, va_mps: f64) -> f64 {
    let p = &model.params.propeller;
    if !tau_n.is_finite() || tau_n == 0.0 {
        return 0.0;
    }
    let d = p.diameter_m;
    let k = (1.0 - p.thrust_deduction) * model.params.water.density_kg_m3 * d * d * d * d;
    let t = tau_n / k;
    if t < 0.0 {
        return -libm::sqrt(-t / p.kt_0);
    }
    // K_T0 n² + b n − t = 0, b = s_T V_a / D; the root ≥ 0, written to
    // avoid cancellation for either sign of b.
    let a = p.kt_0;
    let b = (p.kt_at_j_max - p.kt_0) / p.j_max * va_mps / d;
    let disc = libm::sqrt(b * b + 4.0 * a * t);
    if b <= 0.0 {
        (disc - b) / (2.0 * a)
    } else {
        2.0 * t / (b + disc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::dynamics::{external_forces, Actuators};
    use crate::vehicle::test_models::remus;

    fn moving(u: f64, v: f64, w: f64) -> VehicleState {
        let mut s = VehicleState::at_rest();
        s.nu = Vector6::new(u, v, w, 0.0, 0.0, 0.0);
        s
    }

    /// Applying the allocated commands as actuator states reproduces the
    /// requested surge force (propeller only), pitch and yaw moments.
    #[test]
    fn allocation_inverts_the_actuator_models() {
        let m = remus();
        for &(u, tx, tm, tn) in
            &[(1.5, 30.0, -2.0, 1.5), (2.0, 10.0, 2.0, -2.5), (0.5, -20.0, 0.1, 0.12), (0.0, 50.0, 0.0, 0.0)]
        {
            let st = moving(u, 0.0, 0.0);
            let c = allocate(&m, &st, tx, tm, tn);
            let act = Actuators { rudder_rad: c.rudder_rad, stern_rad: c.stern_rad, rpm: c.rpm };
            let tau = external_forces(&m, &st.nu, &act);
            let hull = crate::vehicle::forces::hull_lift_drag(&m, &st.nu);
            let fins = crate::vehicle::forces::fin_forces(&m, &st.nu, c.rudder_rad, c.stern_rad);
            let prop_x = tau[0] - hull[0] - fins[0];
            assert!((prop_x - tx).abs() < 1e-9, "u={u}: {prop_x} vs {tx}");
            assert!((tau[4] - tm).abs() < 1e-9, "u={u}: {} vs {tm}", tau[4]);
            assert!((tau[5] - tn).abs() < 1e-9, "u={u}: {} vs {tn}", tau[5]);
        }
    }

    #[test]
    fn allocation_saturates_and_survives_nonsense() {
        let m = remus();
        let st = moving(2.0, 0.0, 0.0);
        let c = allocate(&m, &st, 1e6, 1e6, -1e6);
        assert_eq!(c.rpm, 1525.0);
        assert!((c.stern_rad + 15f64.to_radians()).abs() < 1e-15, "{c:?}");
        assert!((c.rudder_rad + 15f64.to_radians()).abs() < 1e-15, "{c:?}");
        let c = allocate(&m, &VehicleState::at_rest(), f64::NAN, 5.0, f64::INFINITY);
        assert_eq!(c, Command::default());
    }
}
