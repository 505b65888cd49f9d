//! The control step of each member (module docs of `team`, "Control
//! law" and "Controller scaling"): slot, potentials, springs and
//! repulsion give the reference velocity; guidance and the reference
//! filters give the references; the adaptive controller gives the forces.

use nalgebra::Vector3;

use super::{secs, Own, Team};
use crate::formation::collision::{obstacle_repulsion, vehicle_repulsion};
use crate::formation::controller::{AttitudeInputs, ControllerInputs, SurgeInputs};
use crate::formation::guidance::{attitude_references, body_x_axis, delta_epsilon, reference_velocity};
use crate::formation::wrap_angle_rad;
use crate::formation::{
    CollisionLayers, ControllerParams, Filtered, FormationController, GuidanceParams, ReferenceModel, ReferenceState,
    RegionParams,
};
use crate::kernel::{NodeId, SimDuration, SimTime};
use crate::scenario::{Coupling, CurrentEstimate, Scenario, TeamSpec};
use crate::vehicle::dynamics::{current_in_body, Attitude};
use crate::vehicle::{Current, VehicleModel, VehicleState};
use crate::Error;

/// What the controller of one member did at its last step (for the time
/// series).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlRecord {
    /// Slot position, m (NED).
    pub slot_m: [f64; 3],
    /// Surge reference (filtered), m/s.
    pub u_d_mps: f64,
    /// Heading reference (filtered), rad.
    pub psi_d_rad: f64,
    /// Pitch reference (filtered), rad.
    pub theta_d_rad: f64,
    /// Surge force, pitch and yaw moments, N, N·m, N·m.
    pub tau: [f64; 3],
    /// ‖Δε‖, m/s.
    pub delta_epsilon_mps: f64,
}

/// Heading reference filter with rate feedforward (interpretation): the
/// critically damped second-order model `ẍ = ω² wrap(x_t − x) + 2ω (ẋ_t − ẋ)`
/// tracks a target turning at the path's yaw rate `ẋ_t` without the ramp
/// lag `2ẋ_t/ω` of the plain model (which would put every vehicle outside a
/// circle by a steady crab angle); `ẋ` is rate-limited.
#[derive(Clone, Copy, Debug)]
struct HeadingFilter {
    omega: f64,
    max_rate: f64,
    x: f64,
    v: f64,
}

impl HeadingFilter {
    fn step(&mut self, target: f64, target_rate: f64, dt: f64) -> Filtered {
        let w = self.omega;
        let a = w * w * wrap_angle_rad(target - self.x) + 2.0 * w * (target_rate - self.v);
        let v = (self.v + dt * a).clamp(-self.max_rate, self.max_rate);
        let a = (v - self.v) / dt;
        self.v = v;
        self.x = wrap_angle_rad(self.x + dt * v);
        Filtered { value: self.x, rate: self.v, accel: a }
    }
}

/// The controller parameters of `base` scaled to `model` (module docs).
fn scaled_controller(base: &ControllerParams, model: &VehicleModel) -> ControllerParams {
    let m = model.mass_diagonal();
    let scale = |ch: &mut crate::formation::controller::ChannelParams, nominal: f64| -> f64 {
        let f = nominal / ch.lambda_init[0];
        ch.k_s *= f;
        ch.k_p *= f;
        for v in [&mut ch.lambda_init, &mut ch.lambda_min, &mut ch.lambda_max, &mut ch.adapt_gain] {
            v.iter_mut().for_each(|x| *x *= f);
        }
        ch.tau_max = ch.tau_max.map(|t| t * f);
        f
    };
    let mut p = base.clone();
    let fs = scale(&mut p.surge, m[0]);
    let fp = scale(&mut p.pitch, m[4]);
    let fy = scale(&mut p.yaw, m[5]);
    let hull = &model.params().hull;
    let restoring = model.weight_n() * (hull.cg_m[2] - hull.cb_m[2]);
    if restoring > 0.0 {
        let ch = &mut p.pitch;
        ch.lambda_init[3] = restoring;
        ch.lambda_min[3] = ch.lambda_min[3].min(0.25 * restoring);
        ch.lambda_max[3] = ch.lambda_max[3].max(4.0 * restoring);
    }
    p.rbf_network.gain = [p.rbf_network.gain[0] * fs, p.rbf_network.gain[1] * fp, p.rbf_network.gain[2] * fy];
    p
}

/// The control law's parameters, shared by the members, and each
/// member's controller state.
pub(super) struct ControlLaw {
    /// The desired region and the inner regions around each slot.
    pub(super) regions: Vec<RegionParams>,
    pub(super) collision: CollisionLayers,
    pub(super) obstacle_layers: CollisionLayers,
    guidance: GuidanceParams,
    /// Spring gain k_c, 1/s.
    coupling: f64,
    coupling_max_age_s: f64,
    /// Time constant of the own current estimate, s (`None`: unknown).
    current_tc: Option<f64>,
    sideslip: bool,
    /// Control period in ticks.
    pub(super) every: u64,
    /// Control period, s.
    dt_s: f64,
    pub(super) members: Vec<MemberControl>,
}

/// One member's controller state.
pub(super) struct MemberControl {
    ctrl: FormationController,
    psi_f: HeadingFilter,
    /// Member indices it is coupled to by springs.
    couples_to: Vec<usize>,
    theta_f: ReferenceModel,
    u_f: ReferenceModel,
    filters_ready: bool,
    current_est: Vector3<f64>,
    /// Held surge force, pitch and yaw moments, N, N·m, N·m.
    pub(super) tau: [f64; 3],
    pub(super) last: ControlRecord,
}

impl ControlLaw {
    /// The law of `scn`'s team `spec` for `members` (vehicle indices) over
    /// the fleet's `models`.
    pub(super) fn new(
        scn: &Scenario,
        spec: &TeamSpec,
        models: &[VehicleModel],
        members: &[usize],
    ) -> Result<ControlLaw, Error> {
        let n = members.len();
        let mut ctl = Vec::with_capacity(n);
        for (k, &v) in members.iter().enumerate() {
            let cp = if spec.scale_controller_to_model {
                scaled_controller(&scn.controller, &models[v])
            } else {
                scn.controller.clone()
            };
            let ctrl =
                FormationController::new(cp).map_err(|e| Error::Input(format!("controller (vehicle {v}): {e}")))?;
            let f = &spec.filters;
            ctl.push(MemberControl {
                ctrl,
                psi_f: HeadingFilter {
                    omega: f.heading_omega_rad_s,
                    max_rate: f.heading_max_rate_rad_s,
                    x: 0.0,
                    v: 0.0,
                },
                couples_to: match spec.coupling {
                    Coupling::Leader if k > 0 => vec![0],
                    Coupling::Predecessor if k > 0 => vec![k - 1],
                    Coupling::All => (0..n).filter(|&j| j != k).collect(),
                    _ => Vec::new(),
                },
                theta_f: ReferenceModel::angle(f.pitch_omega_rad_s).with_max_rate(f.pitch_max_rate_rad_s),
                u_f: ReferenceModel::linear(f.surge_omega_rad_s),
                filters_ready: false,
                current_est: Vector3::zeros(),
                tau: [0.0; 3],
                last: ControlRecord::default(),
            });
        }
        let mut regions = vec![spec.region.clone()];
        regions.extend(spec.inner_regions.iter().cloned());
        let dt_s = scn.physics.dt_s;
        let every = (libm::round(spec.control_period_s / dt_s) as u64).max(1);
        Ok(ControlLaw {
            regions,
            collision: spec.collision.clone(),
            obstacle_layers: spec.obstacle_collision.clone().unwrap_or_else(|| spec.collision.clone()),
            guidance: spec.guidance.clone(),
            coupling: spec.coupling_gain_1ps,
            coupling_max_age_s: spec.coupling_max_age_s,
            current_tc: match spec.current_estimate {
                CurrentEstimate::Unknown => None,
                CurrentEstimate::Own { time_constant_s } => Some(time_constant_s),
            },
            sideslip: spec.sideslip_compensation,
            every,
            dt_s: every as f64 * SimDuration::from_secs_f64(dt_s).as_secs_f64(),
            members: ctl,
        })
    }
}

impl Team {
    /// Member `k`'s control step at `now` (module docs of `team`): its
    /// slot and the correction Δε from what it knows, then the tracking
    /// controller.
    pub(super) fn control_step(&mut self, k: usize, now: SimTime, state: &VehicleState, me: &Own, current: &Current) {
        let (slot, de) = self.correction(k, now, state, me);
        self.control.track(k, &slot, de, state, me, current);
    }

    /// Member `k`'s slot at `now` and its correction Δε (m/s): region
    /// potentials, springs to the coupled neighbours, repulsion from
    /// neighbours and obstacles, each part capped.
    fn correction(&self, k: usize, now: SimTime, state: &VehicleState, me: &Own) -> (ReferenceState, Vector3<f64>) {
        let t = secs(now);
        let law = &self.control;
        let slot = self.slot(k, t);
        let psi = state.eta[5];
        let dp = me.p - slot.position_m;
        let dpsi = psi - slot.heading_rad;
        let mut xi: Vector3<f64> = law.regions.iter().map(|r| r.gradient(dp, dpsi).position).sum();
        let mut rho = Vector3::zeros();
        let mut spring = Vector3::zeros();
        let mut springs = 0usize;
        for j in 0..self.plan.n_vehicles {
            if j == self.plan.members[k] {
                continue;
            }
            let Some(pj) = self.loc.estimate(k, j as NodeId, now, me).map(|e| e.used) else { continue };
            rho += vehicle_repulsion(&law.collision, me.p, pj);
            let young = self.loc.members[k].table.age_s(j as NodeId, now).is_some_and(|a| a <= law.coupling_max_age_s);
            let coupled = self.plan.member_of[j]
                .filter(|mj| young && law.coupling > 0.0 && law.members[k].couples_to.contains(mj));
            if let Some(mj) = coupled {
                let cj = self.slot(mj, t).position_m;
                spring += (me.p - pj) - (slot.position_m - cj);
                springs += 1;
            }
        }
        if springs > 0 {
            xi += spring * (law.coupling / springs as f64);
        }
        for o in &self.plan.obstacles {
            rho += obstacle_repulsion(&law.obstacle_layers, me.p, o);
        }
        // The formation terms and the collision terms are capped each on
        // its own (interpretation): a region pull that saturates the cap
        // must not scale the repulsion down.
        let de =
            delta_epsilon(&law.guidance, xi, Vector3::zeros()) + delta_epsilon(&law.guidance, Vector3::zeros(), rho);
        (slot, de)
    }
}

impl ControlLaw {
    /// Member `k` tracks `slot` corrected by `de` (m/s): guidance,
    /// reference filters, the adaptive controller; holds its forces.
    fn track(
        &mut self,
        k: usize,
        slot: &ReferenceState,
        de: Vector3<f64>,
        state: &VehicleState,
        me: &Own,
        current: &Current,
    ) {
        let dt = self.dt_s;
        let psi = state.eta[5];
        let theta = state.eta[4];
        let v_ref = reference_velocity(slot.velocity_mps, de);
        let water_ned = me.v_ground - current.ned_velocity_mps();
        let agent = &mut self.members[k];
        if let Some(tc) = self.current_tc {
            // Own estimate: bottom track minus water track, low-passed.
            let measured = me.v_ground - water_ned;
            agent.current_est += (measured - agent.current_est) * (dt / tc).min(1.0);
        }
        let refs = attitude_references(&self.guidance, v_ref, agent.current_est, psi, Some(slot.heading_rad));
        let nu_r = state.nu - current_in_body(&Attitude::of(&state.eta), current);
        let u_r = nu_r[0];
        if !agent.filters_ready {
            agent.psi_f.x = psi;
            agent.psi_f.v = state.nu[5];
            agent.theta_f.reset(theta);
            agent.u_f.reset(u_r);
            agent.filters_ready = true;
        }
        let beta = if self.sideslip && u_r > 0.1 { libm::atan2(nu_r[1], u_r) } else { 0.0 };
        let psi_d = agent.psi_f.step(wrap_angle_rad(refs.psi_d_rad - beta), slot.yaw_rate_rad_s, dt);
        let theta_d = agent.theta_f.step(refs.theta_d_rad, dt);
        let u_d = agent.u_f.step(refs.u_d_mps, dt);
        let inputs = ControllerInputs {
            surge: SurgeInputs {
                u_mps: u_r,
                u_d_mps: u_d.value,
                u_d_dot_mps2: u_d.rate,
                delta_epsilon_mps: de.dot(&body_x_axis(psi, theta)),
            },
            pitch: AttitudeInputs {
                angle_rad: theta,
                rate_rad_s: state.nu[4],
                angle_d_rad: theta_d.value,
                rate_d_rad_s: theta_d.rate,
                accel_d_rad_s2: theta_d.accel,
            },
            yaw: AttitudeInputs {
                angle_rad: psi,
                rate_rad_s: state.nu[5],
                angle_d_rad: psi_d.value,
                rate_d_rad_s: psi_d.rate,
                accel_d_rad_s2: psi_d.accel,
            },
        };
        let out = agent.ctrl.step(&inputs, dt);
        agent.tau = [out.tau_surge_n, out.tau_pitch_nm, out.tau_yaw_nm];
        agent.last = ControlRecord {
            slot_m: slot.position_m.into(),
            u_d_mps: u_d.value,
            psi_d_rad: psi_d.value,
            theta_d_rad: theta_d.value,
            tau: agent.tau,
            delta_epsilon_mps: de.norm(),
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The slot of a heavier vehicle's controller scales with its inertia.
    #[test]
    fn controller_scales_with_inertia() {
        let remus = crate::vehicle::test_models::remus_params();
        let heavy = crate::vehicle::test_models::heavy_params();
        let base = ControllerParams::default();
        let r = scaled_controller(&base, &VehicleModel::new(&remus).unwrap());
        let h = scaled_controller(&base, &VehicleModel::new(&heavy).unwrap());
        let mr = VehicleModel::new(&remus).unwrap().mass_diagonal();
        let mh = VehicleModel::new(&heavy).unwrap().mass_diagonal();
        // The surge inertia estimate starts at the model's own.
        assert!((r.surge.lambda_init[0] - mr[0]).abs() < 1e-9);
        assert!((h.surge.lambda_init[0] - mh[0]).abs() < 1e-9);
        // Gains keep their ratio to inertia: same bandwidth.
        assert!((h.surge.k_s / h.surge.lambda_init[0] - r.surge.k_s / r.surge.lambda_init[0]).abs() < 1e-12);
        assert!((h.yaw.k_p / mh[5] - r.yaw.k_p / mr[5]).abs() < 1e-12);
        assert!(h.validate().is_ok() && r.validate().is_ok());
    }
}
