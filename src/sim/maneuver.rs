//! `mauv maneuver`: standard maneuvering tests of one vehicle model —
//! straight run, turning circle, Kempf zigzag — from rest at the NED origin,
//! heading north, with constant commands (or the zigzag rule) and an
//! optional current.
//!
//! The model may be edited on the way in by `path=value` overrides
//! ([`ManeuverOptions::sets`], `--set` on the command line), e.g.
//! `rudder.angle_max_deg=20` or `hull.crossflow_integration=exact`. A fin
//! command beyond the fin's limits is accepted up to ±90°: the fin goes to
//! its end stop (see [`Command`]), and the report says so.
//!
//! Outputs:
//! - `FILE.csv`, one row every `every_s` (and at t = 0), header
//!   `t,x,y,z,phi,theta,psi,u,v,w,p,q,r,rudder,stern,rpm`: time \[s\], η
//!   \[m, rad\], ν \[m/s, rad/s\], the *actual* (lagged) rudder and stern-plane
//!   angles \[rad\] and shaft speed \[rpm\]. Numbers are printed in Rust's
//!   shortest round-trip form, so the file is bit-reproducible.
//! - `FILE.svg` (same stem), the track in the horizontal plane.
//! - A [`ManeuverReport`]: steady speed over the last 10 s (or 10 % of the
//!   run if shorter); for a constant nonzero rudder the turning-circle
//!   diameter and period; for a zigzag its overshoot angles.
//!
//! Failure: a state that blows up (NaN, beyond the model's `limits`, pitch
//! near ±90°) stops the run with exit code 1 and a message naming the
//! vehicle and the time. The rows computed so far go to `FILE.csv.partial`,
//! whose last line is `# INCOMPLETE: <reason>`; no `FILE.csv` or `FILE.svg`
//! is left behind (stale ones from an earlier run are removed, so nothing
//! complete-looking contradicts the failure).
//!
//! Turning circle: measured over the last full 360° of heading, which must
//! start after the first 180° of the turn (so the acceleration from rest is
//! excluded), by a least-squares circle fit (Kåsa) to the track in the
//! frame moving with the water (x − V_c,N t, y − V_c,E t), so a current does
//! not distort it. The steady yaw rate also gives the kinematic estimate
//! 2 U_h / |r|, printed alongside.
//!
//! Zigzag (Kempf, IMO "δ/ψ" test): rudder to +δ; when the heading has
//! changed by +δ (degrees) from the initial heading the rudder is put to −δ;
//! when it reaches −δ, back to +δ; and so on. The n-th overshoot angle is
//! how far the heading goes past ±δ after the n-th rudder reversal.

use std::fmt::{self, Write as _};
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};

use crate::kernel::{SimDuration, SimTime};
use crate::output::plot::{write_svg, Chart, Series, Style};
use crate::output::{atomic_write, temp_path};
use crate::scenario::Source;
use crate::vehicle::{
    check_state, step, wrap_pi, Command, Current, Integrator, VehicleModel, VehicleParams, VehicleState,
};
use crate::Error;

/// The exact CSV header.
pub const CSV_HEADER: &str = "t,x,y,z,phi,theta,psi,u,v,w,p,q,r,rudder,stern,rpm";

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct ManeuverOptions {
    /// Vehicle model file (.ron).
    pub model: PathBuf,
    /// `path=value` overrides of the model's fields (RON syntax), applied
    /// in order before it is read, e.g. `hull.crossflow_integration=exact`.
    pub sets: Vec<String>,
    /// Commanded shaft speed \[rpm\].
    pub rpm: f64,
    /// Constant rudder command \[deg\] (positive: to starboard).
    pub rudder_deg: f64,
    /// Constant stern-plane command \[deg\] (positive: nose down).
    pub stern_deg: f64,
    /// Kempf zigzag with this rudder angle and heading threshold \[deg\];
    /// excludes a nonzero `rudder_deg`.
    pub zigzag_deg: Option<f64>,
    /// Ocean current.
    pub current: Current,
    /// Simulated time \[s\].
    pub duration_s: f64,
    /// Integration step \[s\].
    pub dt_s: f64,
    /// Integrator.
    pub integrator: Integrator,
    /// Output row interval \[s\]; a multiple of `dt_s`.
    pub every_s: f64,
    /// Output CSV path; the SVG goes next to it with extension `.svg`.
    pub out: PathBuf,
}

impl ManeuverOptions {
    /// Defaults of the command line: 100 s, dt = 0.02 s, RK4, a row per
    /// second, no current, fins at zero.
    pub fn new(model: impl Into<PathBuf>, rpm: f64, out: impl Into<PathBuf>) -> Self {
        ManeuverOptions {
            model: model.into(),
            sets: Vec::new(),
            rpm,
            rudder_deg: 0.0,
            stern_deg: 0.0,
            zigzag_deg: None,
            current: Current::NONE,
            duration_s: 100.0,
            dt_s: 0.02,
            integrator: Integrator::Rk4,
            every_s: 1.0,
            out: out.into(),
        }
    }
}

/// Steady turning of a constant-rudder run.
#[derive(Clone, Debug, PartialEq)]
pub struct TurningCircle {
    /// Diameter of the circle fitted over the last full turn, in the frame
    /// moving with the water \[m\]; `None` if the run did not complete a
    /// full turn after the first 180°.
    pub diameter_m: Option<f64>,
    /// Time of the last full 360° of heading \[s\]; `None` as above.
    pub period_s: Option<f64>,
    /// Mean yaw rate over the final window \[rad/s\].
    pub yaw_rate_rad_s: f64,
    /// 2 U_h / |r| over the final window, U_h the horizontal speed
    /// through the water \[m\].
    pub kinematic_diameter_m: f64,
    /// Total heading change over the run \[deg\].
    pub heading_change_deg: f64,
}

/// Outcome of a zigzag.
#[derive(Clone, Debug, PartialEq)]
pub struct Zigzag {
    /// Rudder angle and heading threshold δ \[deg\].
    pub angle_deg: f64,
    /// Overshoot angles after each completed rudder reversal \[deg\].
    pub overshoots_deg: Vec<f64>,
    /// Number of rudder reversals.
    pub reversals: usize,
}

/// Results of a maneuver.
#[derive(Clone, Debug, PartialEq)]
pub struct ManeuverReport {
    /// Model name.
    pub model_name: String,
    /// Options echoed for the printout.
    pub integrator: Integrator,
    /// Step \[s\].
    pub dt_s: f64,
    /// Simulated time \[s\].
    pub duration_s: f64,
    /// Rows written (excluding the header).
    pub rows: usize,
    /// The CSV written.
    pub csv_path: PathBuf,
    /// The SVG written.
    pub svg_path: PathBuf,
    /// Length of the final averaging window \[s\].
    pub window_s: f64,
    /// Mean surge velocity u over the window \[m/s\].
    pub steady_surge_mps: f64,
    /// Mean speed through the water |ν_r,1| over the window \[m/s\].
    pub steady_speed_through_water_mps: f64,
    /// Mean horizontal speed over ground over the window \[m/s\].
    pub steady_speed_over_ground_mps: f64,
    /// Final depth z \[m\].
    pub final_depth_m: f64,
    /// For a constant nonzero rudder.
    pub turning: Option<TurningCircle>,
    /// For `--zigzag`.
    pub zigzag: Option<Zigzag>,
    /// Remarks on the inputs, e.g. a fin command beyond the fin's stop.
    pub notes: Vec<String>,
}

impl fmt::Display for ManeuverReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: {} s with {} at dt = {} s; {} rows -> {}, track -> {}",
            self.model_name,
            self.duration_s,
            self.integrator,
            self.dt_s,
            self.rows,
            self.csv_path.display(),
            self.svg_path.display()
        )?;
        write!(
            f,
            "steady speed (mean of the last {} s): surge u = {:.4} m/s, through water {:.4} m/s, \
             over ground {:.4} m/s; final depth {:.3} m",
            self.window_s,
            self.steady_surge_mps,
            self.steady_speed_through_water_mps,
            self.steady_speed_over_ground_mps,
            self.final_depth_m
        )?;
        if let Some(t) = &self.turning {
            writeln!(f)?;
            match (t.diameter_m, t.period_s) {
                (Some(d), Some(p)) => write!(
                    f,
                    "turning circle (last full turn, water frame): diameter {d:.3} m, \
                     period {p:.3} s"
                )?,
                _ => write!(
                    f,
                    "turning circle: no full turn after the first 180 deg (heading changed {:.1} \
                     deg); run longer for the fitted diameter and period",
                    t.heading_change_deg
                )?,
            }
            write!(f, "; steady yaw rate {:.5} rad/s, 2U/|r| = {:.3} m", t.yaw_rate_rad_s, t.kinematic_diameter_m)?;
        }
        for n in &self.notes {
            writeln!(f)?;
            write!(f, "note: {n}")?;
        }
        if let Some(z) = &self.zigzag {
            writeln!(f)?;
            write!(f, "zigzag {0}/{0}: {1} rudder reversals, overshoot angles [deg]:", z.angle_deg, z.reversals)?;
            if z.overshoots_deg.is_empty() {
                write!(f, " none completed")?;
            }
            for o in &z.overshoots_deg {
                write!(f, " {o:.3}")?;
            }
        }
        Ok(())
    }
}

/// Parse `SPEED@DIR_DEG` (m/s, degrees the current flows toward,
/// clockwise from north), e.g. `0.1@270` for 0.1 m/s west-going.
pub fn parse_current(s: &str) -> Result<Current, String> {
    let (speed, dir) = s
        .split_once('@')
        .ok_or_else(|| format!("`{s}`: expected SPEED@DIR_DEG, e.g. 0.1@270 (m/s toward 270 deg, west)"))?;
    let speed: f64 =
        speed.trim().parse().map_err(|_| format!("`{s}`: current speed `{speed}` is not a number (m/s)"))?;
    let dir: f64 =
        dir.trim().parse().map_err(|_| format!("`{s}`: current direction `{dir}` is not a number (degrees)"))?;
    if !(speed.is_finite() && speed >= 0.0) {
        return Err(format!("`{s}`: current speed must be finite and >= 0 m/s"));
    }
    if !dir.is_finite() {
        return Err(format!("`{s}`: current direction must be finite"));
    }
    Ok(Current::from_deg(speed, dir))
}

/// Load and validate a vehicle model file; errors are located at
/// `file:line:col` with the field path (exit code 2).
pub fn load_vehicle(path: &Path) -> Result<(VehicleParams, VehicleModel), Error> {
    load_vehicle_with(path, &[])
}

/// [`load_vehicle`] with `path=value` overrides (as `mauv run --set`);
/// an error in an override names the `--set` argument.
pub fn load_vehicle_with(path: &Path, sets: &[String]) -> Result<(VehicleParams, VehicleModel), Error> {
    let mut src = Source::load(path)?;
    for expr in sets {
        src.apply_set(expr)?;
    }
    let params: VehicleParams = src.deserialize()?;
    let model = VehicleModel::new(&params).map_err(|e| src.field_error(&e))?;
    Ok((params, model))
}

fn input(msg: String) -> Error {
    Error::Input(msg)
}

fn nanos(name: &str, s: f64) -> Result<u64, Error> {
    match SimDuration::try_from_secs_f64(s) {
        Some(d) if d.as_nanos() > 0 => Ok(d.as_nanos()),
        _ => Err(input(format!("{name} {s}: expected a time > 0 s"))),
    }
}

/// Largest fin command the options accept \[deg\]; the fin itself stops
/// at its model's limits.
pub const MAX_FIN_COMMAND_DEG: f64 = 90.0;

/// Most CSV rows one maneuver may write.
pub const MAX_ROWS: u64 = 10_000_000;

/// Checked option values in integer nanoseconds.
struct Plan {
    dt_ns: u64,
    steps: u64,
    row_stride: u64,
}

fn plan(o: &ManeuverOptions, model: &VehicleModel) -> Result<Plan, Error> {
    let p = model.params();
    let dt_ns = nanos("--dt", o.dt_s)?;
    let dur_ns = nanos("--duration", o.duration_s)?;
    let every_ns = nanos("--every", o.every_s)?;
    let max_dt = model.max_stable_dt_s();
    if o.dt_s > max_dt {
        return Err(input(format!(
            "--dt {}: must be <= {} s, the fastest actuator time constant of {}, \
             for a stable explicit integration",
            o.dt_s,
            max_dt,
            model.name()
        )));
    }
    if dur_ns % dt_ns != 0 {
        return Err(input(format!("--duration {}: must be a whole number of steps of --dt {}", o.duration_s, o.dt_s)));
    }
    if every_ns % dt_ns != 0 {
        return Err(input(format!("--every {}: must be a whole multiple of --dt {}", o.every_s, o.dt_s)));
    }
    let steps = dur_ns / dt_ns;
    if steps > 200_000_000 {
        return Err(input(format!("--duration {} with --dt {}: {steps} steps is more than 2e8", o.duration_s, o.dt_s)));
    }
    let rows = steps / (every_ns / dt_ns) + 1;
    if rows > MAX_ROWS {
        return Err(input(format!(
            "--every {} with --duration {}: {rows} rows is more than {MAX_ROWS}; \
             choose a larger --every",
            o.every_s, o.duration_s
        )));
    }
    let pr = &p.propeller;
    if !(o.rpm.is_finite() && o.rpm >= pr.rpm_min && o.rpm <= pr.rpm_max) {
        return Err(input(format!(
            "--rpm {}: outside the propeller's range [{}, {}] rpm of {}",
            o.rpm,
            pr.rpm_min,
            pr.rpm_max,
            model.name()
        )));
    }
    // A fin command beyond the fin's limits is a command (the fin goes to
    // its stop, faster than for a command at the limit), one beyond 90° is not.
    for (flag, v) in [("--rudder-deg", o.rudder_deg), ("--stern-deg", o.stern_deg)] {
        if !(v.is_finite() && v.abs() <= MAX_FIN_COMMAND_DEG) {
            return Err(input(format!(
                "{flag} {v}: expected a fin command in [-{MAX_FIN_COMMAND_DEG}, {MAX_FIN_COMMAND_DEG}] deg"
            )));
        }
    }
    if let Some(z) = o.zigzag_deg {
        if !(z.is_finite() && z > 0.0 && z <= MAX_FIN_COMMAND_DEG) {
            return Err(input(format!("--zigzag {z}: expected an angle in (0, {MAX_FIN_COMMAND_DEG}] deg")));
        }
        if o.rudder_deg != 0.0 {
            return Err(input("--zigzag and --rudder-deg exclude each other: the zigzag sets the rudder".into()));
        }
    }
    if !(o.current.speed_mps.is_finite() && o.current.speed_mps >= 0.0 && o.current.toward_rad.is_finite()) {
        return Err(input("--current: expected a finite speed >= 0 m/s".into()));
    }
    if o.out.extension().is_some_and(|e| e == "svg") {
        return Err(input(format!(
            "--out {}: the track SVG is written next to the CSV; give a .csv name",
            o.out.display()
        )));
    }
    Ok(Plan { dt_ns, steps, row_stride: every_ns / dt_ns })
}

/// The few quantities the report needs, sampled on the step grid.
#[derive(Clone, Copy, Debug)]
struct Sample {
    t_s: f64,
    x_m: f64,
    y_m: f64,
    psi_unwrapped_rad: f64,
    u_mps: f64,
    r_rad_s: f64,
    speed_water_mps: f64,
    speed_water_h_mps: f64,
    speed_ground_h_mps: f64,
}

fn sample(t_s: f64, s: &VehicleState, psi_u: f64, current: &Current) -> Sample {
    let v = crate::vehicle::ned_velocity_mps(s);
    let c = current.ned_velocity_mps();
    let rel = v - c;
    Sample {
        t_s,
        x_m: s.eta[0],
        y_m: s.eta[1],
        psi_unwrapped_rad: psi_u,
        u_mps: s.nu[0],
        r_rad_s: s.nu[5],
        speed_water_mps: rel.norm(),
        speed_water_h_mps: libm::sqrt(rel.x * rel.x + rel.y * rel.y),
        speed_ground_h_mps: libm::sqrt(v.x * v.x + v.y * v.y),
    }
}

fn write_row(csv: &mut String, t_s: f64, s: &VehicleState) {
    let (e, n, a) = (&s.eta, &s.nu, &s.actuators);
    let _ = writeln!(
        csv,
        "{t_s},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        e[0], e[1], e[2], e[3], e[4], e[5], n[0], n[1], n[2], n[3], n[4], n[5], a.rudder_rad, a.stern_rad, a.rpm
    );
}

/// Kåsa least-squares circle through points: minimise
/// Σ (x² + y² + D x + E y + F)²; radius √(D²/4 + E²/4 − F).
fn fit_circle_diameter(points: &[(f64, f64)]) -> Option<f64> {
    if points.len() < 3 {
        return None;
    }
    // Centre the data for conditioning.
    let n = points.len() as f64;
    let (mx, my) = points.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for &(x, y) in points {
        let (x, y) = (x - mx, y - my);
        let row = Vector3::new(x, y, 1.0);
        a += row * row.transpose();
        b -= row * (x * x + y * y);
    }
    let sol = a.lu().solve(&b)?;
    let r2 = 0.25 * (sol.x * sol.x + sol.y * sol.y) - sol.z;
    (r2 > 0.0).then(|| 2.0 * libm::sqrt(r2))
}

fn turning_circle(samples: &[Sample], window_from: usize, current: &Current) -> TurningCircle {
    let last = samples[samples.len() - 1];
    let first = samples[0];
    let total = last.psi_unwrapped_rad - first.psi_unwrapped_rad;
    let tail = &samples[window_from..];
    let k = tail.len() as f64;
    let r_mean = tail.iter().map(|s| s.r_rad_s).sum::<f64>() / k;
    let uh_mean = tail.iter().map(|s| s.speed_water_h_mps).sum::<f64>() / k;
    let kinematic = if r_mean != 0.0 { 2.0 * uh_mean / r_mean.abs() } else { f64::INFINITY };
    let two_pi = 2.0 * core::f64::consts::PI;
    let mut diameter = None;
    let mut period = None;
    if total.abs() >= two_pi + core::f64::consts::PI {
        // Last sample whose heading is a full turn before the end.
        let sign = total.signum();
        let target = last.psi_unwrapped_rad - sign * two_pi;
        let i = samples.iter().rposition(|s| sign * (s.psi_unwrapped_rad - target) <= 0.0).unwrap_or(0);
        let (s0, s1) = (samples[i], samples[(i + 1).min(samples.len() - 1)]);
        let dpsi = s1.psi_unwrapped_rad - s0.psi_unwrapped_rad;
        let frac = if dpsi != 0.0 { ((target - s0.psi_unwrapped_rad) / dpsi).clamp(0.0, 1.0) } else { 0.0 };
        let t_start = s0.t_s + frac * (s1.t_s - s0.t_s);
        period = Some(last.t_s - t_start);
        let c = current.ned_velocity_mps();
        let pts: Vec<(f64, f64)> = samples[i..].iter().map(|s| (s.x_m - c.x * s.t_s, s.y_m - c.y * s.t_s)).collect();
        diameter = fit_circle_diameter(&pts);
    }
    TurningCircle {
        diameter_m: diameter,
        period_s: period,
        yaw_rate_rad_s: r_mean,
        kinematic_diameter_m: kinematic,
        heading_change_deg: total.to_degrees(),
    }
}

/// Zigzag rule and overshoot bookkeeping.
struct ZigzagState {
    angle_rad: f64,
    /// Sign of the present rudder command (+1 starboard, −1 port).
    sign: f64,
    reversals: usize,
    /// Largest heading excursion past the threshold since the last reversal,
    /// in the direction of the turn before it \[rad\].
    peak_rad: f64,
    overshoots_deg: Vec<f64>,
}

impl ZigzagState {
    fn new(angle_deg: f64) -> Self {
        ZigzagState {
            angle_rad: angle_deg.to_radians(),
            sign: 1.0,
            reversals: 0,
            peak_rad: f64::NEG_INFINITY,
            overshoots_deg: Vec::new(),
        }
    }

    /// Update with the heading deviation from the initial heading; returns
    /// the rudder command \[rad\].
    fn rudder(&mut self, dev_rad: f64) -> f64 {
        if self.reversals > 0 {
            // After a reversal the heading keeps going in the direction of
            // the previous rudder (−sign) for a while: track how far.
            self.peak_rad = self.peak_rad.max(-self.sign * dev_rad);
        }
        if self.sign * dev_rad >= self.angle_rad {
            if self.reversals > 0 {
                self.overshoots_deg.push((self.peak_rad - self.angle_rad).to_degrees());
            }
            self.sign = -self.sign;
            self.reversals += 1;
            self.peak_rad = self.sign * -dev_rad;
        }
        self.sign * self.angle_rad
    }
}

/// Run the maneuver, write the CSV and SVG, and report.
pub fn run(o: &ManeuverOptions) -> Result<ManeuverReport, Error> {
    let (_, model) = load_vehicle_with(&o.model, &o.sets)?;
    let plan = plan(o, &model)?;
    let svg_path = o.out.with_extension("svg");
    let name = model.name().to_string();

    let expected_rows = (plan.steps / plan.row_stride + 1) as usize;
    let mut csv = String::with_capacity(64 + 320 * expected_rows.min(100_000));
    csv.push_str(CSV_HEADER);
    csv.push('\n');
    let mut state = VehicleState::at_rest();
    let mut rows = 1;
    write_row(&mut csv, 0.0, &state);

    let sample_stride = (plan.steps / 200_000).max(1);
    let mut samples = Vec::with_capacity((plan.steps / sample_stride + 2) as usize);
    let psi0 = state.eta[5];
    let mut psi_u = psi0;
    samples.push(sample(0.0, &state, psi_u, &o.current));

    let mut zig = o.zigzag_deg.map(ZigzagState::new);
    let mut command =
        Command { rpm: o.rpm, rudder_rad: o.rudder_deg.to_radians(), stern_rad: o.stern_deg.to_radians() };
    for k in 1..=plan.steps {
        if let Some(z) = zig.as_mut() {
            command.rudder_rad = z.rudder(psi_u - psi0);
        }
        let prev_psi = state.eta[5];
        state = step(&model, &state, &command, &o.current, plan.dt_s(), o.integrator);
        let t_s = SimTime::from_nanos(k * plan.dt_ns).as_secs_f64();
        if let Err(e) = check_state(&model, &state, &name, t_s) {
            return Err(fail(o, &svg_path, csv, Error::from(e)));
        }
        psi_u += wrap_pi(state.eta[5] - prev_psi);
        if k % sample_stride == 0 || k == plan.steps {
            samples.push(sample(t_s, &state, psi_u, &o.current));
        }
        if k % plan.row_stride == 0 {
            write_row(&mut csv, t_s, &state);
            rows += 1;
        }
    }

    let duration_s = SimTime::from_nanos(plan.steps * plan.dt_ns).as_secs_f64();
    let window_s = (0.1 * duration_s).min(10.0);
    let t_from = duration_s - window_s;
    let window_from = samples.iter().position(|s| s.t_s >= t_from - 1e-12).unwrap_or(samples.len() - 1);
    let tail = &samples[window_from..];
    let mean = |f: fn(&Sample) -> f64| tail.iter().map(f).sum::<f64>() / tail.len() as f64;
    let turning =
        (o.zigzag_deg.is_none() && o.rudder_deg != 0.0).then(|| turning_circle(&samples, window_from, &o.current));
    let zigzag = zig.map(|z| Zigzag {
        angle_deg: o.zigzag_deg.unwrap_or_default(),
        overshoots_deg: z.overshoots_deg,
        reversals: z.reversals,
    });

    let track: Vec<(f64, f64)> = samples.iter().map(|s| (s.y_m, s.x_m)).collect();
    let start = vec![(0.0, 0.0)];
    let mut title = format!("{name}: track, {} rpm", o.rpm);
    match o.zigzag_deg {
        Some(z) => write!(title, ", zigzag {z}/{z} deg").ok(),
        None if o.rudder_deg != 0.0 => write!(title, ", rudder {} deg", o.rudder_deg).ok(),
        None => None,
    };
    if o.stern_deg != 0.0 {
        let _ = write!(title, ", stern {} deg", o.stern_deg);
    }
    if o.current.speed_mps > 0.0 {
        let _ = write!(title, ", current {} m/s toward {} deg", o.current.speed_mps, o.current.toward_rad.to_degrees());
    }
    let mut chart = Chart::new(title, "East y [m]", "North x [m]")
        .with(Series::line("track", track))
        .with(Series::styled("start", start, Style::Points));
    chart.equal_aspect = true;

    atomic_write(&o.out, csv.as_bytes())?;
    write_svg(&svg_path, &chart)?;
    Ok(ManeuverReport {
        model_name: name,
        integrator: o.integrator,
        dt_s: o.dt_s,
        duration_s,
        rows,
        csv_path: o.out.clone(),
        svg_path,
        window_s,
        steady_surge_mps: mean(|s| s.u_mps),
        steady_speed_through_water_mps: mean(|s| s.speed_water_mps),
        steady_speed_over_ground_mps: mean(|s| s.speed_ground_h_mps),
        final_depth_m: state.eta[2],
        turning,
        zigzag,
        notes: stop_notes(o, &model),
    })
}

/// A note for every fin command beyond its fin's limits.
fn stop_notes(o: &ManeuverOptions, model: &VehicleModel) -> Vec<String> {
    let p = model.params();
    let (rudder_max, rudder_min) = match o.zigzag_deg {
        Some(z) => (z, -z),
        None => (o.rudder_deg, o.rudder_deg),
    };
    let mut notes = Vec::new();
    for (name, cmd_max, cmd_min, fin) in
        [("rudder", rudder_max, rudder_min, &p.rudder), ("stern-plane", o.stern_deg, o.stern_deg, &p.stern)]
    {
        if cmd_max > fin.angle_max_deg || cmd_min < fin.angle_min_deg {
            notes.push(format!(
                "{name} command beyond the fin limits [{}, {}] deg: the fin rests on its stop",
                fin.angle_min_deg, fin.angle_max_deg
            ));
        }
    }
    notes
}

impl Plan {
    fn dt_s(&self) -> f64 {
        SimDuration::from_nanos(self.dt_ns).as_secs_f64()
    }
}

/// A run that failed: keep what was computed under `FILE.csv.partial`,
/// marked incomplete, and remove any complete-looking outputs.
fn fail(o: &ManeuverOptions, svg_path: &Path, mut csv: String, e: Error) -> Error {
    let _ = writeln!(csv, "# INCOMPLETE: {e}");
    let partial = temp_path(&o.out);
    let note = match std::fs::write(&partial, csv.as_bytes()) {
        Ok(()) => format!("rows so far in {} (marked incomplete)", partial.display()),
        Err(w) => format!("could not write {}: {w}", partial.display()),
    };
    for stale in [o.out.as_path(), svg_path] {
        if stale.exists() {
            let _ = std::fs::remove_file(stale);
        }
    }
    match e {
        Error::Run(m) => Error::Run(format!("{m}; {note}")),
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn current_argument() {
        let c = parse_current("0.1@270").unwrap();
        assert_eq!(c.speed_mps, 0.1);
        assert!((c.toward_rad - 1.5 * core::f64::consts::PI).abs() < 1e-15);
        assert!(parse_current("0.1").is_err());
        assert!(parse_current("fast@270").is_err());
        assert!(parse_current("0.1@west").is_err());
        assert!(parse_current("-0.1@270").is_err());
        assert!(parse_current("nan@0").is_err());
    }

    #[test]
    fn circle_fit_recovers_a_circle() {
        let pts: Vec<(f64, f64)> = (0..50)
            .map(|i| {
                let a = i as f64 * 0.1;
                (3.0 + 7.5 * libm::cos(a), -2.0 + 7.5 * libm::sin(a))
            })
            .collect();
        let d = fit_circle_diameter(&pts).unwrap();
        assert!((d - 15.0).abs() < 1e-9, "{d}");
    }

    #[test]
    fn zigzag_rule_switches_at_the_threshold_and_measures_overshoot() {
        let mut z = ZigzagState::new(10.0);
        let deg = |d: f64| d.to_radians();
        assert!(z.rudder(deg(0.0)) > 0.0);
        assert!(z.rudder(deg(9.9)) > 0.0);
        assert!(z.rudder(deg(10.0)) < 0.0); // first reversal
        z.rudder(deg(13.0));
        z.rudder(deg(14.5)); // peak: overshoot 4.5
        z.rudder(deg(2.0));
        assert!(z.rudder(deg(-10.0)) > 0.0); // second reversal
        assert_eq!(z.reversals, 2);
        assert_eq!(z.overshoots_deg.len(), 1);
        assert!((z.overshoots_deg[0] - 4.5).abs() < 1e-9);
    }
}
