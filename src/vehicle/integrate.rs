//! Fixed-step integrators and the state sanity check.
//!
//! The command is held constant over a step (zero-order hold). After every
//! step the actuators are held at their end stops, and roll and yaw are
//! wrapped to \[−π, π\]; pitch is not wrapped (the zyx Euler angles are
//! singular at θ = ±90°, which [`check_state`] reports).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::dynamics::{at_stops, derivative_in, Actuators, Command, Current, StateDerivative, VehicleState};
use super::model::VehicleModel;

/// Which integrator advances the state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Classical fourth-order Runge–Kutta on (η, ν, actuators): global
    /// error O(dt⁴). The default.
    #[default]
    Rk4,
    /// Semi-implicit (symplectic) Euler as in Fossen's Python Vehicle
    /// Simulator: ν and the actuators by forward Euler, then η from the
    /// *new* ν, η_{k+1} = η_k + dt J(η_k) ν_{k+1}. First order; for matching
    /// that reference closely.
    Euler,
}

impl Integrator {
    /// The name used in files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Integrator::Rk4 => "rk4",
            Integrator::Euler => "euler",
        }
    }
}

impl fmt::Display for Integrator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Integrator {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "rk4" => Ok(Integrator::Rk4),
            "euler" => Ok(Integrator::Euler),
            _ => Err(format!("unknown integrator `{s}`: expected `rk4` or `euler`")),
        }
    }
}

/// `a` wrapped to \[−π, π\] (unchanged when already inside).
pub fn wrap_pi(a: f64) -> f64 {
    use core::f64::consts::{PI, TAU};
    if (-PI..=PI).contains(&a) {
        a
    } else {
        a - TAU * libm::round(a / TAU)
    }
}

/// `s + h · d`.
fn advanced(s: &VehicleState, d: &StateDerivative, h: f64) -> VehicleState {
    VehicleState {
        eta: s.eta + d.eta_dot * h,
        nu: s.nu + d.nu_dot * h,
        actuators: Actuators {
            rudder_rad: s.actuators.rudder_rad + h * d.actuators_dot.rudder_rad,
            stern_rad: s.actuators.stern_rad + h * d.actuators_dot.stern_rad,
            rpm: s.actuators.rpm + h * d.actuators_dot.rpm,
        },
    }
}

/// (k₁ + 2k₂ + 2k₃ + k₄)/6.
fn rk4_average(
    k1: &StateDerivative,
    k2: &StateDerivative,
    k3: &StateDerivative,
    k4: &StateDerivative,
) -> StateDerivative {
    let avg = |a: f64, b: f64, c: f64, d: f64| (a + 2.0 * b + 2.0 * c + d) / 6.0;
    let (a1, a2, a3, a4) = (&k1.actuators_dot, &k2.actuators_dot, &k3.actuators_dot, &k4.actuators_dot);
    StateDerivative {
        eta_dot: (k1.eta_dot + (k2.eta_dot + k3.eta_dot) * 2.0 + k4.eta_dot) / 6.0,
        nu_dot: (k1.nu_dot + (k2.nu_dot + k3.nu_dot) * 2.0 + k4.nu_dot) / 6.0,
        actuators_dot: Actuators {
            rudder_rad: avg(a1.rudder_rad, a2.rudder_rad, a3.rudder_rad, a4.rudder_rad),
            stern_rad: avg(a1.stern_rad, a2.stern_rad, a3.stern_rad, a4.stern_rad),
            rpm: avg(a1.rpm, a2.rpm, a3.rpm, a4.rpm),
        },
    }
}

/// Advance `state` by `dt_s` seconds under `command` in `current`.
pub fn step(
    model: &VehicleModel,
    state: &VehicleState,
    command: &Command,
    current: &Current,
    dt_s: f64,
    integrator: Integrator,
) -> VehicleState {
    let vc = current.ned_velocity_mps();
    let mut next = match integrator {
        Integrator::Rk4 => {
            let k1 = derivative_in(model, state, command, &vc);
            let k2 = derivative_in(model, &advanced(state, &k1, 0.5 * dt_s), command, &vc);
            let k3 = derivative_in(model, &advanced(state, &k2, 0.5 * dt_s), command, &vc);
            let k4 = derivative_in(model, &advanced(state, &k3, dt_s), command, &vc);
            advanced(state, &rk4_average(&k1, &k2, &k3, &k4), dt_s)
        }
        Integrator::Euler => {
            let d = derivative_in(model, state, command, &vc);
            let mut n = advanced(state, &d, dt_s);
            // η from the new ν, with J evaluated at the old η.
            n.eta = state.eta + super::dynamics::eta_dot(&state.eta, &n.nu) * dt_s;
            n
        }
    };
    next.actuators = at_stops(model, &next.actuators);
    next.eta[3] = wrap_pi(next.eta[3]);
    next.eta[5] = wrap_pi(next.eta[5]);
    next
}

/// A state that cannot be physical: the run must stop.
#[derive(Clone, Debug, PartialEq)]
pub struct StateError {
    /// Which vehicle.
    pub vehicle: String,
    /// Simulated time of the offending state \[s\].
    pub time_s: f64,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for StateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "vehicle `{}` at t = {} s: {}", self.vehicle, self.time_s, self.message)
    }
}

impl std::error::Error for StateError {}

impl From<StateError> for crate::Error {
    fn from(e: StateError) -> Self {
        crate::Error::Run(e.to_string())
    }
}

/// Largest |θ| accepted before the Euler angles are considered singular
/// (89°) \[rad\].
const MAX_PITCH_RAD: f64 = 89.0 * core::f64::consts::PI / 180.0;

/// Check that `state` is finite and within the model's physical bounds
/// ([`StateLimits`](super::StateLimits)) and away from the θ = ±90°
/// singularity. `vehicle` and `time_s` only label the error.
pub fn check_state(model: &VehicleModel, state: &VehicleState, vehicle: &str, time_s: f64) -> Result<(), StateError> {
    let err = |message: String| StateError { vehicle: vehicle.to_string(), time_s, message };
    const ETA: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];
    const NU: [&str; 6] = ["u", "v", "w", "p", "q", "r"];
    for (i, name) in ETA.iter().enumerate() {
        if !state.eta[i].is_finite() {
            return Err(err(format!("non-finite {name} = {}", state.eta[i])));
        }
    }
    for (i, name) in NU.iter().enumerate() {
        if !state.nu[i].is_finite() {
            return Err(err(format!("non-finite {name} = {}", state.nu[i])));
        }
    }
    let a = &state.actuators;
    for (name, v) in [("rudder", a.rudder_rad), ("stern", a.stern_rad), ("rpm", a.rpm)] {
        if !v.is_finite() {
            return Err(err(format!("non-finite actuator {name} = {v}")));
        }
    }
    let lim = &model.params.limits;
    let speed = state.speed_mps();
    if speed > lim.max_speed_mps {
        return Err(err(format!(
            "speed {speed:.3} m/s beyond the physical bound limits.max_speed_mps = {} m/s",
            lim.max_speed_mps
        )));
    }
    let (p, q, r) = (state.nu[3], state.nu[4], state.nu[5]);
    let rate = libm::sqrt(p * p + q * q + r * r);
    if rate > lim.max_angular_rate_rad_s {
        return Err(err(format!(
            "angular rate {rate:.3} rad/s beyond the physical bound \
             limits.max_angular_rate_rad_s = {} rad/s",
            lim.max_angular_rate_rad_s
        )));
    }
    let theta = state.eta[4];
    if theta.abs() > MAX_PITCH_RAD {
        return Err(err(format!(
            "pitch {:.2} deg too close to +-90 deg, where zyx Euler angles are singular",
            theta.to_degrees()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping() {
        use core::f64::consts::PI;
        assert_eq!(wrap_pi(1.0), 1.0);
        assert_eq!(wrap_pi(PI), PI);
        assert!((wrap_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap_pi(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-15);
    }

    /// A 20° rudder command on a 15° fin: the lag runs toward 20° from the
    /// actual angle and stops at 15°, in 7 Euler steps of dt/T = 0.2
    /// (0, 4, 7.2, 9.76, 11.808, 13.4464, 14.75712, then 15.80570 → 15);
    /// a command at the limit only approaches it.
    #[test]
    fn fins_stop_at_their_limits() {
        let m = crate::vehicle::test_models::remus();
        let cmd = |deg: f64| Command { rpm: 0.0, rudder_rad: deg.to_radians(), stern_rad: -deg.to_radians() };
        let mut s = VehicleState::at_rest();
        let mut expect = 0.0;
        for k in 1..=10 {
            s = step(&m, &s, &cmd(20.0), &Current::NONE, 0.02, Integrator::Euler);
            expect = f64::min(expect + 0.2 * (20.0 - expect), 15.0);
            assert!((s.actuators.rudder_rad.to_degrees() - expect).abs() < 1e-12, "{k}: {s:?}");
            assert!((s.actuators.stern_rad.to_degrees() + expect).abs() < 1e-12, "{k}: {s:?}");
            if k == 6 {
                assert!((expect - 14.75712).abs() < 1e-12);
            }
        }
        assert_eq!(s.actuators.rudder_rad, 15f64.to_radians());
        let mut s = VehicleState::at_rest();
        for _ in 0..50 {
            s = step(&m, &s, &cmd(15.0), &Current::NONE, 0.02, Integrator::Rk4);
            assert!(s.actuators.rudder_rad < 15f64.to_radians());
        }
        assert!(s.actuators.rudder_rad > 14.99f64.to_radians());
        // RK4 too keeps the stored angle on the stop.
        let mut s = VehicleState::at_rest();
        for _ in 0..50 {
            s = step(&m, &s, &cmd(40.0), &Current::NONE, 0.02, Integrator::Rk4);
            assert!(s.actuators.rudder_rad <= 15f64.to_radians());
        }
        assert_eq!(s.actuators.rudder_rad, 15f64.to_radians());
    }

    #[test]
    fn integrator_names() {
        assert_eq!("rk4".parse::<Integrator>(), Ok(Integrator::Rk4));
        assert_eq!("euler".parse::<Integrator>(), Ok(Integrator::Euler));
        assert!("RK45".parse::<Integrator>().is_err());
        assert_eq!(ron::to_string(&Integrator::Rk4).unwrap(), "rk4");
        assert_eq!(ron::from_str::<Integrator>("euler").unwrap(), Integrator::Euler);
    }
}
