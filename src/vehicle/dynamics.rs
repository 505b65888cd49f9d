//! State, inputs and the pure right-hand side of the 6-DOF model
//!
//! M ν̇_r + C_RB(ν_r) ν_r + C_A(ν_r) ν_r + D(ν_r) ν_r + g(η) = τ,
//! ν̇ = ν̇_c + ν̇_r, η̇ = J(η) ν,
//!
//! with ν_r = ν − ν_c. For a current that is constant and irrotational in
//! NED, ν_c = R(Θ)ᵀ v_c^n and ν̇_c = ν_c × ω (ω = (p, q, r)); this is
//! exact, because Newton's law written in a frame moving with the water
//! (uniform translation) has the same form, so C_RB may be evaluated at ν_r
//! (Fossen 2021, §10.3). The reference rotates the current by ψ only;
//! here it is rotated by the full attitude, and ν̇_c keeps all its terms.

use nalgebra::{Matrix3, Vector3, Vector6};

use super::forces;
use super::model::VehicleModel;

/// The actual (lagged, saturated) state of the actuators.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Actuators {
    /// δ_r, tail rudder angle \[rad\]; positive turns to starboard.
    pub rudder_rad: f64,
    /// δ_s, stern-plane angle \[rad\]; positive pitches the nose down.
    pub stern_rad: f64,
    /// n, propeller shaft speed \[rpm\].
    pub rpm: f64,
}

/// Commanded actuator values. Each actuator follows its command with a
/// first-order lag and stops at the model's limits (an end stop, as in
/// Fossen's REMUS 100): ẋ = (x_c − x)/T inside the limits, the actual value
/// held at a limit while the command lies beyond it. A command beyond a
/// limit therefore drives the actuator onto its stop sooner than the limit
/// itself would; within the limits the two are the same.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Command {
    /// Commanded shaft speed \[rpm\].
    pub rpm: f64,
    /// Commanded rudder angle δ_r,c \[rad\].
    pub rudder_rad: f64,
    /// Commanded stern-plane angle δ_s,c \[rad\].
    pub stern_rad: f64,
}

impl Command {
    /// The command clipped to the model's limits (NaN becomes 0).
    pub fn saturated(&self, model: &VehicleModel) -> Command {
        let p = &model.params;
        let clip = |x: f64, lo: f64, hi: f64| if x.is_nan() { 0.0 } else { x.clamp(lo, hi) };
        Command {
            rpm: clip(self.rpm, p.propeller.rpm_min, p.propeller.rpm_max),
            rudder_rad: clip(self.rudder_rad, p.rudder.angle_min_rad(), p.rudder.angle_max_rad()),
            stern_rad: clip(self.stern_rad, p.stern.angle_min_rad(), p.stern.angle_max_rad()),
        }
    }
}

/// An ocean current, constant and horizontal in NED.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Current {
    /// V_c, speed \[m/s\].
    pub speed_mps: f64,
    /// β_c, the direction the water flows *toward*, clockwise from north
    /// \[rad\]: 0 north-going, π/2 east-going, 3π/2 (270°) west-going.
    pub toward_rad: f64,
}

impl Current {
    /// Still water.
    pub const NONE: Current = Current { speed_mps: 0.0, toward_rad: 0.0 };

    /// A current of `speed_mps` flowing toward `toward_deg` (degrees
    /// clockwise from north).
    pub fn from_deg(speed_mps: f64, toward_deg: f64) -> Current {
        Current { speed_mps, toward_rad: toward_deg.to_radians() }
    }

    /// v_c^n = V_c (cos β_c, sin β_c, 0), the current's NED velocity \[m/s\].
    pub fn ned_velocity_mps(&self) -> Vector3<f64> {
        let (s, c) = libm::sincos(self.toward_rad);
        Vector3::new(self.speed_mps * c, self.speed_mps * s, 0.0)
    }
}

/// The state of one vehicle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VehicleState {
    /// η = (x, y, z, φ, θ, ψ): NED position of CO \[m\] (z down) and zyx
    /// Euler angles roll, pitch, yaw \[rad\]; φ, ψ wrapped to \[−π, π\].
    pub eta: Vector6<f64>,
    /// ν = (u, v, w, p, q, r): body-frame linear velocity over ground \[m/s\]
    /// and angular velocity \[rad/s\].
    pub nu: Vector6<f64>,
    /// Actual actuator state.
    pub actuators: Actuators,
}

impl VehicleState {
    /// At rest at the NED origin, heading north, actuators at zero.
    pub fn at_rest() -> VehicleState {
        VehicleState::default()
    }

    /// At rest at NED position `position_m` \[m\] with heading `psi_rad` \[rad\].
    pub fn at_rest_at(position_m: Vector3<f64>, psi_rad: f64) -> VehicleState {
        let mut s = VehicleState::default();
        s.eta[0] = position_m.x;
        s.eta[1] = position_m.y;
        s.eta[2] = position_m.z;
        s.eta[5] = psi_rad;
        s
    }

    /// NED position (x, y, z) \[m\].
    pub fn position_m(&self) -> Vector3<f64> {
        Vector3::new(self.eta[0], self.eta[1], self.eta[2])
    }

    /// |(u, v, w)|, speed over ground \[m/s\].
    pub fn speed_mps(&self) -> f64 {
        libm::sqrt(self.nu[0] * self.nu[0] + self.nu[1] * self.nu[1] + self.nu[2] * self.nu[2])
    }
}

/// dx/dt of a [`VehicleState`], component by component.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StateDerivative {
    /// η̇ = J(η) ν \[m/s, rad/s\].
    pub eta_dot: Vector6<f64>,
    /// ν̇ \[m/s², rad/s²\].
    pub nu_dot: Vector6<f64>,
    /// Actuator rates \[rad/s, rad/s, rpm/s\].
    pub actuators_dot: Actuators,
}

/// Sines and cosines of the Euler angles, computed once per evaluation.
#[derive(Clone, Copy, Debug)]
pub struct Attitude {
    sphi: f64,
    cphi: f64,
    sth: f64,
    cth: f64,
    spsi: f64,
    cpsi: f64,
}

impl Attitude {
    /// From η's angles.
    pub fn of(eta: &Vector6<f64>) -> Attitude {
        let (sphi, cphi) = libm::sincos(eta[3]);
        let (sth, cth) = libm::sincos(eta[4]);
        let (spsi, cpsi) = libm::sincos(eta[5]);
        Attitude { sphi, cphi, sth, cth, spsi, cpsi }
    }

    /// R(Θ) = R_z(ψ) R_y(θ) R_x(φ), body to NED (Fossen 2021, eq. 2.18).
    fn rotation(&self) -> Matrix3<f64> {
        let Attitude { sphi, cphi, sth, cth, spsi, cpsi } = *self;
        Matrix3::new(
            cpsi * cth,
            -spsi * cphi + cpsi * sth * sphi,
            spsi * sphi + cpsi * cphi * sth,
            spsi * cth,
            cpsi * cphi + sphi * sth * spsi,
            -cpsi * sphi + sth * spsi * cphi,
            -sth,
            cth * sphi,
            cth * cphi,
        )
    }

    /// T(Θ), body angular velocity to Euler-angle rates (Fossen 2021,
    /// eq. 2.29); singular at θ = ±90°.
    fn euler_rate_matrix(&self) -> Matrix3<f64> {
        let (sphi, cphi, cth) = (self.sphi, self.cphi, self.cth);
        let tth = self.sth / cth;
        Matrix3::new(1.0, sphi * tth, cphi * tth, 0.0, cphi, -sphi, 0.0, sphi / cth, cphi / cth)
    }

    /// J(η) ν = \[R(Θ) ν₁ ; T(Θ) ν₂\].
    pub(super) fn eta_dot(&self, nu: &Vector6<f64>) -> Vector6<f64> {
        let v = self.rotation() * Vector3::new(nu[0], nu[1], nu[2]);
        let w = self.euler_rate_matrix() * Vector3::new(nu[3], nu[4], nu[5]);
        Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    }
}

/// η̇ = J(η) ν: NED velocity \[m/s\] and Euler-angle rates \[rad/s\].
pub(super) fn eta_dot(eta: &Vector6<f64>, nu: &Vector6<f64>) -> Vector6<f64> {
    Attitude::of(eta).eta_dot(nu)
}

/// The NED velocity of the vehicle's CO, R(Θ) ν₁ \[m/s\] — what a neighbour
/// extrapolates with.
pub fn ned_velocity_mps(state: &VehicleState) -> Vector3<f64> {
    Attitude::of(&state.eta).rotation() * Vector3::new(state.nu[0], state.nu[1], state.nu[2])
}

/// ν_c = (R(Θ)ᵀ v_c^n, 0, 0, 0), the current in the body frame \[m/s\].
pub fn current_in_body(att: &Attitude, current: &Current) -> Vector6<f64> {
    current_ned_in_body(&att.rotation(), &current.ned_velocity_mps())
}

fn current_ned_in_body(rotation: &Matrix3<f64>, vc_ned: &Vector3<f64>) -> Vector6<f64> {
    let c = rotation.transpose() * vc_ned;
    Vector6::new(c.x, c.y, c.z, 0.0, 0.0, 0.0)
}

/// The actual actuator values held at the end stops. [`step`](super::step)
/// stores them so after every step; inside a step (an RK4 stage) a value
/// may pass a stop, and acts as the stop.
pub(crate) fn at_stops(model: &VehicleModel, a: &Actuators) -> Actuators {
    let c = Command { rpm: a.rpm, rudder_rad: a.rudder_rad, stern_rad: a.stern_rad }.saturated(model);
    Actuators { rudder_rad: c.rudder_rad, stern_rad: c.stern_rad, rpm: c.rpm }
}

/// The command the lags are driven toward: as given, but NaN as 0 and an
/// infinite value as the limit it points at (so rates stay finite).
fn lag_target(model: &VehicleModel, c: &Command) -> Command {
    let p = &model.params;
    let finite = |x: f64, lo: f64, hi: f64| {
        if x.is_nan() {
            0.0
        } else if x.is_infinite() {
            x.clamp(lo, hi)
        } else {
            x
        }
    };
    Command {
        rpm: finite(c.rpm, p.propeller.rpm_min, p.propeller.rpm_max),
        rudder_rad: finite(c.rudder_rad, p.rudder.angle_min_rad(), p.rudder.angle_max_rad()),
        stern_rad: finite(c.stern_rad, p.stern.angle_min_rad(), p.stern.angle_max_rad()),
    }
}

/// τ, the control and environmental forces other than those in C, D and g:
/// propeller, fins, hull lift/drag, cross-flow drag, at the actual actuator
/// state `act` and relative velocity `nu_r`.
pub(super) fn external_forces(model: &VehicleModel, nu_r: &Vector6<f64>, act: &Actuators) -> Vector6<f64> {
    let p = &model.params.propeller;
    let u_r = libm::sqrt(nu_r[0] * nu_r[0] + nu_r[1] * nu_r[1] + nu_r[2] * nu_r[2]);
    // Advance speed V_a = (1 − w) U_r, through the water.
    let (thrust, torque) = forces::propeller_thrust_torque(model, act.rpm, (1.0 - p.wake_fraction) * u_r);
    let mut tau = forces::fin_forces(model, nu_r, act.rudder_rad, act.stern_rad);
    tau[0] += (1.0 - p.thrust_deduction) * thrust;
    tau[3] += p.roll_torque_factor * torque;
    tau += forces::hull_lift_drag(model, nu_r);
    tau += forces::crossflow_drag(model, nu_r);
    tau
}

/// The right-hand side: dx/dt of `state` under `command` (held constant)
/// in `current`. Pure: no state is kept between calls.
pub fn derivative(model: &VehicleModel, state: &VehicleState, command: &Command, current: &Current) -> StateDerivative {
    derivative_in(model, state, command, &current.ned_velocity_mps())
}

/// [`derivative`] with the current given as its NED velocity v_c^n \[m/s\]
/// (the integrators compute it once per step, not once per stage).
pub(crate) fn derivative_in(
    model: &VehicleModel,
    state: &VehicleState,
    command: &Command,
    vc_ned: &Vector3<f64>,
) -> StateDerivative {
    let att = Attitude::of(&state.eta);
    let rotation = att.rotation();
    let nu = &state.nu;
    let nu_c = current_ned_in_body(&rotation, vc_ned);
    let nu_r = nu - nu_c;
    // ν̇_c = −ω × ν_c,1 = ν_c,1 × ω.
    let vc = Vector3::new(nu_c[0], nu_c[1], nu_c[2]);
    let omega = Vector3::new(nu[3], nu[4], nu[5]);
    let vc_dot = vc.cross(&omega);

    let act = at_stops(model, &state.actuators);
    let u_r = libm::sqrt(nu_r[0] * nu_r[0] + nu_r[1] * nu_r[1] + nu_r[2] * nu_r[2]);
    let tau = external_forces(model, &nu_r, &act);
    let c = forces::coriolis_force(&model.m_rb, &nu_r) + forces::added_mass_coriolis_force(model, &nu_r);
    let d = forces::linear_damping(model, &nu_r, u_r);
    let g = forces::restoring(model, att.sphi, att.cphi, att.sth, att.cth);
    let tau_sum = tau - c - d - g;
    let mut nu_dot = model.m_inv * tau_sum;
    nu_dot[0] += vc_dot.x;
    nu_dot[1] += vc_dot.y;
    nu_dot[2] += vc_dot.z;

    // The lags run from the actual (stopped) values toward the command.
    let cmd = lag_target(model, command);
    let p = &model.params;
    let actuators_dot = Actuators {
        rudder_rad: (cmd.rudder_rad - act.rudder_rad) / p.rudder.time_constant_s,
        stern_rad: (cmd.stern_rad - act.stern_rad) / p.stern.time_constant_s,
        rpm: (cmd.rpm - act.rpm) / p.propeller.time_constant_s,
    };
    let v = rotation * Vector3::new(nu[0], nu[1], nu[2]);
    let w = att.euler_rate_matrix() * Vector3::new(nu[3], nu[4], nu[5]);
    StateDerivative { eta_dot: Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z), nu_dot, actuators_dot }
}

/// The top speed through the water, m/s: the surge speed at which the
/// propeller at `rpm_max`, in straight and level motion in still water
/// (no sway, heave or rotation, fins at zero), no longer accelerates the
/// vehicle — the root of ν̇_u, found by bisection over
/// `[0, limits.max_speed_mps]`. The small pitch and heave of the true
/// steady run are left out, so this is within a few per mille of a
/// simulated straight run at `rpm_max`.
pub fn top_speed_mps(model: &VehicleModel) -> f64 {
    let p = model.params();
    let rpm = p.propeller.rpm_max;
    let command = Command { rpm, rudder_rad: 0.0, stern_rad: 0.0 };
    let accel = |u: f64| {
        let mut s = VehicleState::at_rest();
        s.nu[0] = u;
        s.actuators.rpm = rpm;
        derivative(model, &s, &command, &Current::NONE).nu_dot[0]
    };
    let (mut lo, mut hi) = (0.0, p.limits.max_speed_mps);
    let a0 = accel(lo);
    if a0.is_nan() || a0 <= 0.0 {
        return 0.0;
    }
    if accel(hi) > 0.0 {
        return hi;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if accel(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn top_speed_is_where_a_straight_run_at_full_rpm_settles() {
        // Independent of the bisection: integrate a straight run from rest
        // at rpm_max for 200 s (well past the surge time constants).
        let m = crate::vehicle::test_models::remus();
        let top = top_speed_mps(&m);
        let rpm = m.params().propeller.rpm_max;
        let cmd = Command { rpm, rudder_rad: 0.0, stern_rad: 0.0 };
        let mut s = VehicleState::at_rest();
        for _ in 0..10_000 {
            s = crate::vehicle::step(&m, &s, &cmd, &Current::NONE, 0.02, crate::vehicle::Integrator::Rk4);
        }
        let u = s.nu[0];
        assert!((top - u).abs() < 0.01 * u, "top speed {top} m/s, simulated {u} m/s");
        // Fossen's REMUS 100 reaches about 2.55 m/s at 1525 rpm.
        assert!((top - 2.55).abs() < 0.05, "{top}");
    }

    #[test]
    fn rotation_is_orthonormal_and_zyx() {
        let eta = Vector6::new(0.0, 0.0, 0.0, 0.3, -0.2, 2.0);
        let r = Attitude::of(&eta).rotation();
        assert!((r * r.transpose() - Matrix3::identity()).abs().max() < 1e-14);
        assert!((r.determinant() - 1.0).abs() < 1e-14);
        let rz = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 2.0);
        let ry = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), -0.2);
        let rx = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 0.3);
        let expect = (rz * ry * rx).into_inner();
        assert!((r - expect).abs().max() < 1e-14);
    }

    #[test]
    fn euler_rates_of_a_pure_yaw_rate_when_level() {
        let eta = Vector6::zeros();
        let d = eta_dot(&eta, &Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.2));
        assert_eq!(d, Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.2));
        // Heading east: surge maps to +y.
        let eta = Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, core::f64::consts::FRAC_PI_2);
        let v = ned_velocity_mps(&VehicleState {
            eta,
            nu: Vector6::new(2.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            actuators: Actuators::default(),
        });
        assert!((v - Vector3::new(0.0, 2.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn west_going_current() {
        let c = Current::from_deg(0.1, 270.0);
        let v = c.ned_velocity_mps();
        assert!((v - Vector3::new(0.0, -0.1, 0.0)).norm() < 1e-15, "{v}");
    }
}
