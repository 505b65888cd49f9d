//! The vehicles of a run: physics ticks as events (DESIGN.md §2, §9).
//!
//! Every vehicle ticks at `k · dt` (integer nanoseconds, never a sum of
//! floats). At its tick a vehicle (1) publishes its state at that instant
//! to the network — between ticks the network extrapolates its position
//! with that velocity —, (2) is sampled for `timeseries.csv` on the sample
//! stride, (3) computes its command, and (4) is integrated to the next
//! tick. Every tick's state goes into the digest.

use nalgebra::Vector3;

use super::network::{Event, Kinematics, Network};
use crate::kernel::{NodeId, SimDuration, SimTime};
use crate::output::vehicles::SampleRow;
use crate::scenario::{ControlSpec, Scenario};
use crate::vehicle::{check_state, ned_velocity_mps, step, Command, Current, Integrator, VehicleModel, VehicleState};
use crate::Error;

/// External event code of vehicle `v`'s tick.
pub fn tick_code(v: usize) -> u32 {
    v as u32
}

struct Vehicle {
    name: String,
    node: NodeId,
    model: VehicleModel,
    state: VehicleState,
    script: Vec<(SimTime, Command)>,
}

/// All vehicles of a run.
pub struct Fleet {
    vehicles: Vec<Vehicle>,
    dt: SimDuration,
    dt_s: f64,
    integrator: Integrator,
    current: Current,
    sample_every: u64,
    end: SimTime,
    /// Samples in time order.
    pub samples: Vec<SampleRow>,
    /// Smallest true distance between two vehicles seen on the tick grid, m.
    pub min_separation_m: Option<f64>,
    error: Option<Error>,
}

impl Fleet {
    /// The fleet of `scn` (vehicles are nodes `0..n`); schedules every first tick.
    pub fn new(scn: &Scenario, net: &mut Network) -> Result<Fleet, Error> {
        let mut vehicles = Vec::with_capacity(scn.vehicles.len());
        for (i, v) in scn.vehicles.iter().enumerate() {
            let model = VehicleModel::new(&v.model).map_err(|e| Error::Input(format!("vehicles[{i}].model: {e}")))?;
            let p = Vector3::new(v.position_m[0], v.position_m[1], v.position_m[2]);
            let mut state = VehicleState::at_rest_at(p, v.heading_deg.to_radians());
            state.nu[0] = v.speed_mps;
            let script = match &v.control {
                ControlSpec::Scripted(steps) => steps
                    .iter()
                    .map(|s| {
                        (
                            SimTime::from_secs_f64(s.t_s),
                            Command {
                                rpm: s.rpm,
                                rudder_rad: s.rudder_deg.to_radians(),
                                stern_rad: s.stern_deg.to_radians(),
                            },
                        )
                    })
                    .collect(),
            };
            vehicles.push(Vehicle { name: v.name.clone(), node: i as NodeId, model, state, script });
        }
        let dt = SimDuration::from_secs_f64(scn.physics.dt_s);
        let sample_every = (libm::round(scn.physics.sample_s / scn.physics.dt_s) as u64).max(1);
        for v in 0..vehicles.len() {
            net.queue.schedule(SimTime::ZERO, Event::External(tick_code(v)));
        }
        Ok(Fleet {
            vehicles,
            dt,
            dt_s: dt.as_secs_f64(),
            integrator: scn.physics.integrator,
            current: Current::from_deg(scn.current.speed_mps, scn.current.toward_deg),
            sample_every,
            end: SimTime::from_secs_f64(scn.duration_s),
            samples: Vec::new(),
            min_separation_m: None,
            error: None,
        })
    }

    /// Number of vehicles.
    pub fn len(&self) -> usize {
        self.vehicles.len()
    }

    /// True without vehicles.
    pub fn is_empty(&self) -> bool {
        self.vehicles.is_empty()
    }

    /// The first failure (a state that blew up), if any.
    pub fn take_error(&mut self) -> Option<Error> {
        self.error.take()
    }

    /// Names of the vehicles.
    pub fn names(&self) -> Vec<String> {
        self.vehicles.iter().map(|v| v.name.clone()).collect()
    }

    fn command(&self, v: usize, now: SimTime) -> Command {
        let s = &self.vehicles[v].script;
        match s.iter().rposition(|(t, _)| *t <= now) {
            Some(i) => s[i].1,
            None => Command::default(),
        }
    }

    /// Vehicle `v`'s tick at `now` (a multiple of the tick).
    pub fn tick(&mut self, net: &mut Network, now: SimTime, v: usize) {
        if self.error.is_some() {
            return;
        }
        let k = now.as_nanos() / self.dt.as_nanos();
        let (node, pos, vel) = {
            let veh = &self.vehicles[v];
            let p = veh.state.position_m();
            let vel = ned_velocity_mps(&veh.state);
            (veh.node, [p.x, p.y, p.z], [vel.x, vel.y, vel.z])
        };
        net.set_kinematics(node, Kinematics { pos, vel, t_ref: now });
        {
            let veh = &self.vehicles[v];
            let d = net.rec.digest_mut();
            d.record(10, now).u32(v as u32);
            for i in 0..6 {
                d.f64(veh.state.eta[i]);
            }
            for i in 0..6 {
                d.f64(veh.state.nu[i]);
            }
        }
        if k % self.sample_every == 0 {
            let s = &self.vehicles[v].state;
            let a = s.actuators;
            self.samples.push(SampleRow {
                t_s: now.as_secs_f64(),
                vehicle: v,
                eta: s.eta.into(),
                nu: s.nu.into(),
                actuators: [a.rpm, a.rudder_rad, a.stern_rad],
            });
        }
        if v + 1 == self.vehicles.len() {
            self.update_separation();
        }
        let cmd = self.command(v, now);
        let veh = &mut self.vehicles[v];
        let next = step(&veh.model, &veh.state, &cmd, &self.current, self.dt_s, self.integrator);
        let t_next = SimTime::from_nanos((k + 1) * self.dt.as_nanos());
        if let Err(e) = check_state(&veh.model, &next, &veh.name, t_next.as_secs_f64()) {
            self.error = Some(e.into());
            return;
        }
        veh.state = next;
        if t_next <= self.end {
            net.queue.schedule(t_next, Event::External(tick_code(v)));
        }
    }

    /// Smallest pairwise distance now, by a sweep along x.
    fn update_separation(&mut self) {
        if self.vehicles.len() < 2 {
            return;
        }
        let mut p: Vec<[f64; 3]> = self
            .vehicles
            .iter()
            .map(|v| {
                let q = v.state.position_m();
                [q.x, q.y, q.z]
            })
            .collect();
        p.sort_by(|a, b| a[0].total_cmp(&b[0]));
        let mut best = f64::INFINITY;
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let dx = p[j][0] - p[i][0];
                if dx >= best {
                    break;
                }
                let d = (dx * dx + (p[j][1] - p[i][1]).powi(2) + (p[j][2] - p[i][2]).powi(2)).sqrt();
                best = best.min(d);
            }
        }
        self.min_separation_m = Some(self.min_separation_m.map_or(best, |m| m.min(best)));
    }
}
