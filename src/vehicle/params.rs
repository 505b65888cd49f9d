//! Vehicle parameters as read from a `models/*.ron` file.
//!
//! Only primary, measurable quantities live here (geometry, coefficients,
//! limits, time constants), each with its unit in its name. Everything that
//! follows from them — mass, inertia, added mass, natural frequencies, the
//! hull's reference area and drag coefficient — is computed by
//! [`VehicleModel::new`](super::VehicleModel::new), never typed in.
//!
//! Loading a file (with `file:line:col` errors) is the caller's business
//! (`scenario::load_vehicle`, the scenario loader): this module knows
//! nothing of files, only of the values and what makes them meaningful.

use serde::{Deserialize, Serialize};

use crate::error::check::{finite, in_range, non_negative, positive};
use crate::FieldError;

/// Every parameter of one vehicle model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleParams {
    /// Human-readable model name (for messages and plots).
    pub name: String,
    /// The surrounding water.
    pub water: WaterParams,
    /// Hull geometry and hull hydrodynamics.
    pub hull: HullParams,
    /// Linear damping (Fossen 2021, §8.4.2 "low-speed" damping).
    pub damping: DampingParams,
    /// The propeller.
    pub propeller: PropellerParams,
    /// The tail rudder (acts in the horizontal plane: sway force, yaw moment).
    pub rudder: FinParams,
    /// The stern planes (act in the vertical plane: heave force, pitch moment).
    pub stern: FinParams,
    /// Bounds beyond which a state is treated as a numerical blow-up.
    pub limits: StateLimits,
}

/// Properties of the water the vehicle moves in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaterParams {
    /// ρ, water density \[kg/m³\].
    pub density_kg_m3: f64,
    /// g, acceleration of gravity \[m/s²\].
    pub gravity_m_s2: f64,
}

/// A prolate-spheroid hull (semi-axes a = L/2, b = c = d/2) with its
/// hydrodynamic coefficients.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HullParams {
    /// L, overall length \[m\]. Must exceed the diameter (prolate).
    pub length_m: f64,
    /// d, maximum diameter \[m\].
    pub diameter_m: f64,
    /// Mean density of the vehicle, mass over displaced volume \[kg/m³\].
    /// Equal to the water density for a neutrally buoyant vehicle (W = B);
    /// the mass is m = this × (4/3)π a b².
    pub mean_density_kg_m3: f64,
    /// r_bg = (x_g, y_g, z_g), centre of gravity relative to the body
    /// origin CO (the spheroid's centre) \[m\]. z_g > z_b for metacentric
    /// stability in roll and pitch.
    pub cg_m: [f64; 3],
    /// r_bb = (x_b, y_b, z_b), centre of buoyancy relative to CO \[m\].
    pub cb_m: [f64; 3],
    /// r44: added inertia in roll as a fraction of I_x, K_ṗ = −r44 I_x \[-\].
    pub roll_added_inertia_ratio: f64,
    /// Hull reference (planform) area as a fraction of the rectangle
    /// L × d: S = this × L d \[-\] (0.7 in Fossen's REMUS 100).
    pub planform_area_ratio: f64,
    /// C_d, axial drag coefficient on the frontal area π b² \[-\]
    /// (0.42, Allen et al. 2000). The parasitic drag coefficient on S is
    /// C_D0 = C_d π b² / S.
    pub axial_drag_coefficient: f64,
    /// e, Oswald efficiency of the hull as a lifting body, for the induced
    /// drag C_L²/(π e AR) \[-\].
    pub oswald_efficiency: f64,
    /// C_d,2D, cross-flow drag coefficient of a hull section (Hoerner's
    /// curve; ≈ 1.2 for a circular section, B/2T = 0.5) \[-\].
    pub crossflow_drag_coefficient: f64,
    /// How the cross-flow drag is summed along the hull: `exact` (the
    /// integral over the length) or `strips(intervals: N, end_weight: w)`.
    pub crossflow_integration: CrossflowIntegration,
    /// The hull's lift coefficient as a function of the angle of attack.
    pub lift_curve: LiftCurve,
    /// Which relative speed sets the dynamic pressure of hull lift and drag.
    pub lift_drag_speed: LiftDragSpeed,
}

/// Evaluation of the cross-flow drag integrals
/// Y = −½ ρ d C_d,2D ∫ |v_r + x r| (v_r + x r) dx,
/// N = −½ ρ d C_d,2D ∫ x |v_r + x r| (v_r + x r) dx over x ∈ \[−L/2, L/2\].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum CrossflowIntegration {
    /// The integral in closed form (the limit of infinitely many strips):
    /// pure sway sees the hull length L.
    Exact,
    /// A sum over the N + 1 stations x_i = −L/2 + i L/N, i = 0…N, each of
    /// width L/N, the two end stations weighted by `end_weight`. Pure sway
    /// then sees the length (N − 1 + 2 w) L/N: `end_weight: 0.5` is the
    /// trapezoidal rule (L, error O(N⁻²) in yaw), `end_weight: 1.0` with
    /// N = 20 is the sum of Fossen's `crossFlowDrag` (21 full strips, 1.05 L).
    Strips {
        /// N, the number of intervals between the stations \[-\] (≥ 1).
        intervals: u32,
        /// w, weight of each end station as a fraction of a full strip
        /// \[-\], in \[0, 1\].
        end_weight: f64,
    },
}

/// Hull lift coefficient C_L(α), α = atan2(w_r, u_r) the angle of attack
/// in the vertical plane, C_Lα the slope at α = 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LiftCurve {
    /// C_L = C_Lα α, Beard & McLain's linear lift as in Fossen's
    /// `forceLiftDrag`. Meant for flow from ahead (|α| < 90°): flow from
    /// astern has |α| near 180° and gets the largest lift, which flips sign
    /// as w_r crosses zero.
    Linear,
    /// C_L = C_Lα sin α cos α (= C_Lα α − ⅔ C_Lα α³ + …, 0.2 % less at 3°):
    /// zero for broadside flow (α = ±90°) and the same for flow from ahead
    /// or astern of a fore–aft symmetric hull, so a sinking or drifting
    /// vehicle gets no spurious lift.
    SinCos,
}

/// The speed in the dynamic pressure ½ ρ U² S of the hull's lift and drag.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LiftDragSpeed {
    /// U_r² = u_r² + v_r² + w_r², the whole relative speed (Fossen's
    /// `forceLiftDrag`).
    Total,
    /// U_rv² = u_r² + w_r², the speed in the vertical plane, where α is
    /// defined; sway is left to the cross-flow drag. Differs from `total`
    /// by v_r²/U² (under 1 % in a turn).
    VerticalPlane,
}

/// Linear damping D = diag(M11/T_u, M22/T_v, M33/T_w, 2ζ_φ ω_φ M44,
/// 2ζ_θ ω_θ M55, M66/T_r), the surge and sway terms scaled by
/// exp(−k_U U_r) so that they vanish at speed, where drag and lift dominate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingParams {
    /// T_u, surge time constant \[s\].
    pub surge_time_constant_s: f64,
    /// T_v, sway time constant \[s\].
    pub sway_time_constant_s: f64,
    /// T_w, heave time constant \[s\].
    pub heave_time_constant_s: f64,
    /// ζ_φ, relative damping ratio in roll \[-\].
    pub roll_damping_ratio: f64,
    /// ζ_θ, relative damping ratio in pitch \[-\].
    pub pitch_damping_ratio: f64,
    /// T_r, yaw time constant \[s\].
    pub yaw_time_constant_s: f64,
    /// k_U in exp(−k_U U_r), the speed reduction of the surge and sway
    /// damping \[s/m\] (3 in Fossen's REMUS 100).
    pub speed_decay_s_per_m: f64,
}

/// A fixed-pitch propeller with the open-water curves linearised in the
/// advance ratio J = V_a / (n D):
/// K_T(J) = K_T0 + (K_T,max − K_T0) J / J_max, likewise K_Q.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropellerParams {
    /// D, propeller diameter \[m\].
    pub diameter_m: f64,
    /// K_T0, thrust coefficient at J = 0 \[-\].
    pub kt_0: f64,
    /// K_T,max, thrust coefficient at J = J_max \[-\].
    pub kt_at_j_max: f64,
    /// K_Q0, torque coefficient at J = 0 \[-\].
    pub kq_0: f64,
    /// K_Q,max, torque coefficient at J = J_max \[-\].
    pub kq_at_j_max: f64,
    /// J_max, the advance ratio at the design point \[-\].
    pub j_max: f64,
    /// t, thrust deduction number: the hull feels (1 − t) T \[-\].
    pub thrust_deduction: f64,
    /// w, wake fraction: advance speed V_a = (1 − w) U_r \[-\]
    /// (0.056 gives Fossen's V_a = 0.944 U).
    pub wake_fraction: f64,
    /// Scale of the propeller torque felt as a roll moment, K = this × Q \[-\]
    /// (Fossen scales it by 0.1 to match experiments).
    pub roll_torque_factor: f64,
    /// Lowest shaft speed (reverse) \[rpm\].
    pub rpm_min: f64,
    /// Highest shaft speed \[rpm\].
    pub rpm_max: f64,
    /// T_n, first-order lag of the shaft speed \[s\].
    pub time_constant_s: f64,
}

/// A pair of control fins: lift ½ ρ U² A C_Lδ δ, drag ½ ρ U² A C_Lδ δ².
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FinParams {
    /// A, total area of the fins of this set \[m²\].
    pub area_m2: f64,
    /// C_Lδ, lift slope \[1/rad\].
    pub lift_slope_per_rad: f64,
    /// x-position of the fins' centre of pressure relative to CO \[m\]
    /// (negative: aft).
    pub x_m: f64,
    /// Most negative deflection \[deg\].
    pub angle_min_deg: f64,
    /// Most positive deflection \[deg\].
    pub angle_max_deg: f64,
    /// T_δ, first-order lag of the fin angle \[s\].
    pub time_constant_s: f64,
}

/// Physical bounds on the state; beyond them a run is a blow-up.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateLimits {
    /// Largest believable linear speed |(u, v, w)| \[m/s\].
    pub max_speed_mps: f64,
    /// Largest believable angular rate |(p, q, r)| \[rad/s\].
    pub max_angular_rate_rad_s: f64,
}

fn prefixed<T>(r: Result<T, FieldError>, prefix: &str) -> Result<T, FieldError> {
    r.map_err(|e| e.prefixed(prefix))
}

impl VehicleParams {
    /// Reject physically meaningless values. The error's path is relative
    /// to the file's root (`hull.length_m`, `rudder.angle_max_deg`).
    pub fn validate(&self) -> Result<(), FieldError> {
        if self.name.trim().is_empty() {
            return Err(FieldError::new("name", "expected a non-empty name"));
        }
        prefixed(self.water.validate(), "water")?;
        prefixed(self.hull.validate(), "hull")?;
        prefixed(self.damping.validate(), "damping")?;
        prefixed(self.propeller.validate(), "propeller")?;
        prefixed(self.rudder.validate(self.hull.length_m), "rudder")?;
        prefixed(self.stern.validate(self.hull.length_m), "stern")?;
        prefixed(self.limits.validate(), "limits")?;
        Ok(())
    }
}

impl WaterParams {
    fn validate(&self) -> Result<(), FieldError> {
        positive("density_kg_m3", self.density_kg_m3)?;
        positive("gravity_m_s2", self.gravity_m_s2)
    }
}

impl HullParams {
    fn validate(&self) -> Result<(), FieldError> {
        positive("length_m", self.length_m)?;
        positive("diameter_m", self.diameter_m)?;
        if self.diameter_m >= self.length_m {
            return Err(FieldError::new(
                "diameter_m",
                format!("a prolate spheroid needs diameter < length ({} m), got {} m", self.length_m, self.diameter_m),
            ));
        }
        if !(self.mean_density_kg_m3.is_finite() && self.mean_density_kg_m3 > 0.0) {
            return Err(FieldError::new(
                "mean_density_kg_m3",
                format!(
                    "the vehicle mass (mean density × displaced volume) must be > 0; \
                     expected a density > 0, got {}",
                    self.mean_density_kg_m3
                ),
            ));
        }
        let half = 0.5 * self.length_m;
        for (name, r) in [("cg_m", &self.cg_m), ("cb_m", &self.cb_m)] {
            for (i, &c) in r.iter().enumerate() {
                in_range(&format!("{name}[{i}]"), c, -half, half)?;
            }
        }
        if self.cg_m[2] <= self.cb_m[2] {
            return Err(FieldError::new(
                "cg_m[2]",
                format!(
                    "the centre of gravity must lie below the centre of buoyancy \
                     (z_g > z_b = {}) for stability in roll and pitch, got z_g = {}",
                    self.cb_m[2], self.cg_m[2]
                ),
            ));
        }
        non_negative("roll_added_inertia_ratio", self.roll_added_inertia_ratio)?;
        in_range("planform_area_ratio", self.planform_area_ratio, 1e-3, 1.0)?;
        non_negative("axial_drag_coefficient", self.axial_drag_coefficient)?;
        in_range("oswald_efficiency", self.oswald_efficiency, 1e-3, 1.0)?;
        non_negative("crossflow_drag_coefficient", self.crossflow_drag_coefficient)?;
        if let CrossflowIntegration::Strips { intervals, end_weight } = self.crossflow_integration {
            if intervals == 0 {
                return Err(FieldError::new(
                    "crossflow_integration.intervals",
                    "expected at least 1 interval between the strip stations, got 0",
                ));
            }
            in_range("crossflow_integration.end_weight", end_weight, 0.0, 1.0)?;
        }
        Ok(())
    }
}

impl DampingParams {
    fn validate(&self) -> Result<(), FieldError> {
        positive("surge_time_constant_s", self.surge_time_constant_s)?;
        positive("sway_time_constant_s", self.sway_time_constant_s)?;
        positive("heave_time_constant_s", self.heave_time_constant_s)?;
        non_negative("roll_damping_ratio", self.roll_damping_ratio)?;
        non_negative("pitch_damping_ratio", self.pitch_damping_ratio)?;
        positive("yaw_time_constant_s", self.yaw_time_constant_s)?;
        non_negative("speed_decay_s_per_m", self.speed_decay_s_per_m)
    }
}

impl PropellerParams {
    fn validate(&self) -> Result<(), FieldError> {
        positive("diameter_m", self.diameter_m)?;
        positive("kt_0", self.kt_0)?;
        finite("kt_at_j_max", self.kt_at_j_max)?;
        non_negative("kq_0", self.kq_0)?;
        finite("kq_at_j_max", self.kq_at_j_max)?;
        positive("j_max", self.j_max)?;
        in_range("thrust_deduction", self.thrust_deduction, 0.0, 0.99)?;
        in_range("wake_fraction", self.wake_fraction, 0.0, 0.99)?;
        non_negative("roll_torque_factor", self.roll_torque_factor)?;
        finite("rpm_min", self.rpm_min)?;
        finite("rpm_max", self.rpm_max)?;
        if self.rpm_min > 0.0 {
            return Err(FieldError::new(
                "rpm_min",
                format!("expected a value <= 0 (a stopped shaft must be possible), got {}", self.rpm_min),
            ));
        }
        if self.rpm_max <= self.rpm_min || self.rpm_max <= 0.0 {
            return Err(FieldError::new(
                "rpm_max",
                format!("expected a value > 0 and > rpm_min ({}), got {}", self.rpm_min, self.rpm_max),
            ));
        }
        positive("time_constant_s", self.time_constant_s)
    }
}

impl FinParams {
    fn validate(&self, hull_length_m: f64) -> Result<(), FieldError> {
        positive("area_m2", self.area_m2)?;
        positive("lift_slope_per_rad", self.lift_slope_per_rad)?;
        in_range("x_m", self.x_m, -hull_length_m, hull_length_m)?;
        if self.x_m == 0.0 {
            return Err(FieldError::new("x_m", "fins at the body origin give no moment; expected x_m != 0"));
        }
        finite("angle_min_deg", self.angle_min_deg)?;
        finite("angle_max_deg", self.angle_max_deg)?;
        if self.angle_max_deg <= self.angle_min_deg {
            return Err(FieldError::new(
                "angle_max_deg",
                format!(
                    "fin limits out of order: angle_max_deg ({}) must exceed angle_min_deg ({})",
                    self.angle_max_deg, self.angle_min_deg
                ),
            ));
        }
        // Zero deflection must be reachable, and a fin beyond 90° is not a fin.
        in_range("angle_min_deg", self.angle_min_deg, -90.0, 0.0)?;
        in_range("angle_max_deg", self.angle_max_deg, 0.0, 90.0)?;
        positive("time_constant_s", self.time_constant_s)
    }

    /// Lower deflection limit \[rad\].
    pub(super) fn angle_min_rad(&self) -> f64 {
        self.angle_min_deg.to_radians()
    }

    /// Upper deflection limit \[rad\].
    pub(super) fn angle_max_rad(&self) -> f64 {
        self.angle_max_deg.to_radians()
    }
}

impl StateLimits {
    fn validate(&self) -> Result<(), FieldError> {
        positive("max_speed_mps", self.max_speed_mps)?;
        positive("max_angular_rate_rad_s", self.max_angular_rate_rad_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::test_models::{heavy_params, remus_params as remus};

    #[test]
    fn shipped_models_validate() {
        remus().validate().unwrap();
        heavy_params().validate().unwrap();
    }

    #[test]
    fn meaningless_values_name_their_field() {
        type Edit = fn(&mut VehicleParams);
        let cases: Vec<(Edit, &str)> = vec![
            (|p| p.hull.mean_density_kg_m3 = -1026.0, "hull.mean_density_kg_m3"),
            (|p| p.water.density_kg_m3 = 0.0, "water.density_kg_m3"),
            (|p| p.hull.length_m = 0.0, "hull.length_m"),
            (|p| p.hull.diameter_m = 2.0, "hull.diameter_m"),
            (|p| p.hull.cg_m[2] = -0.01, "hull.cg_m[2]"),
            (|p| p.rudder.angle_max_deg = -20.0, "rudder.angle_max_deg"),
            (
                |p| {
                    p.stern.angle_min_deg = 0.0;
                    p.stern.angle_max_deg = 0.0
                },
                "stern.angle_max_deg",
            ),
            (|p| p.propeller.rpm_max = -5.0, "propeller.rpm_max"),
            (|p| p.propeller.time_constant_s = 0.0, "propeller.time_constant_s"),
            (|p| p.rudder.x_m = 0.0, "rudder.x_m"),
            (|p| p.damping.yaw_time_constant_s = f64::NAN, "damping.yaw_time_constant_s"),
            (|p| p.limits.max_speed_mps = 0.0, "limits.max_speed_mps"),
            (
                |p| p.hull.crossflow_integration = CrossflowIntegration::Strips { intervals: 0, end_weight: 1.0 },
                "hull.crossflow_integration.intervals",
            ),
            (
                |p| p.hull.crossflow_integration = CrossflowIntegration::Strips { intervals: 20, end_weight: 1.5 },
                "hull.crossflow_integration.end_weight",
            ),
        ];
        for (edit, path) in cases {
            let mut p = remus();
            edit(&mut p);
            let e = p.validate().unwrap_err();
            assert_eq!(e.path, path, "{e}");
        }
    }
}
