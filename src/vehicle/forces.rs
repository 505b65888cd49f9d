//! The generalized forces of M ν̇_r + C(ν_r) ν_r + D(ν_r) ν_r + g(η) = τ,
//! one pure function per physical effect. All vectors are in the body frame
//! about CO: forces (X, Y, Z) \[N\], moments (K, M, N) \[N m\].

use nalgebra::{Matrix6, Vector3, Vector6};

#[cfg(test)]
use super::model::skew;
use super::model::VehicleModel;
use super::params::{CrossflowIntegration, LiftCurve, LiftDragSpeed};

/// C(ν) of a 6×6 mass matrix M by the Kirchhoff parametrization
/// (Fossen 2021, Thm 3.2):
/// C = \[ 0, −S(M₁₁ν₁ + M₁₂ν₂) ; −S(M₁₁ν₁ + M₁₂ν₂), −S(M₂₁ν₁ + M₂₂ν₂) \],
/// skew-symmetric, so νᵀ C(ν) ν = 0. M is symmetrized first.
#[cfg(test)]
fn coriolis_matrix(m: &Matrix6<f64>, nu: &Vector6<f64>) -> Matrix6<f64> {
    let ms = 0.5 * (m + m.transpose());
    let t = ms * nu;
    let s1 = -skew(&Vector3::new(t[0], t[1], t[2]));
    let s2 = -skew(&Vector3::new(t[3], t[4], t[5]));
    let mut c = Matrix6::zeros();
    c.fixed_view_mut::<3, 3>(0, 3).copy_from(&s1);
    c.fixed_view_mut::<3, 3>(3, 0).copy_from(&s1);
    c.fixed_view_mut::<3, 3>(3, 3).copy_from(&s2);
    c
}

/// C_A(ν_r) with the Munk-moment entries removed, as in Fossen's REMUS 100:
/// the quadratic terms in pitch, (4,0) (4,2), and yaw, (5,0) (5,1), and
/// their transposed partners, so that C_A stays skew-symmetric (it does no
/// work) but no longer destabilises the model, whose rotational damping is
/// linear only.
#[cfg(test)]
fn added_mass_coriolis(model: &VehicleModel, nu_r: &Vector6<f64>) -> Matrix6<f64> {
    let mut c = coriolis_matrix(&model.m_a, nu_r);
    for (i, j) in [(4, 0), (4, 2), (5, 0), (5, 1)] {
        c[(i, j)] = 0.0;
        c[(j, i)] = 0.0;
    }
    c
}

/// C(ν) ν for a symmetric mass matrix M without forming C:
/// with t = M ν = (t₁, t₂), C(ν) ν = \[ν₂ × t₁ ; ν₁ × t₁ + ν₂ × t₂\]
/// (since −S(a) b = b × a). The hot-path form of `coriolis_matrix` (which
/// the tests keep as the reference).
pub(super) fn coriolis_force(m_sym: &Matrix6<f64>, nu: &Vector6<f64>) -> Vector6<f64> {
    let t = m_sym * nu;
    let t1 = Vector3::new(t[0], t[1], t[2]);
    let t2 = Vector3::new(t[3], t[4], t[5]);
    let n1 = Vector3::new(nu[0], nu[1], nu[2]);
    let n2 = Vector3::new(nu[3], nu[4], nu[5]);
    let f = n2.cross(&t1);
    let g = n1.cross(&t1) + n2.cross(&t2);
    Vector6::new(f.x, f.y, f.z, g.x, g.y, g.z)
}

/// C_A(ν_r) ν_r with the Munk entries removed (`added_mass_coriolis`),
/// without forming the matrix: the full product minus the removed
/// entries' contributions, which with t₁ = (M_A ν_r)₁ are
/// C₀₄ = t₁z, C₀₅ = −t₁y, C₁₅ = t₁x, C₂₄ = −t₁x, C₄₀ = −t₁z, C₄₂ = t₁x,
/// C₅₀ = t₁y, C₅₁ = −t₁x.
pub(super) fn added_mass_coriolis_force(model: &VehicleModel, nu_r: &Vector6<f64>) -> Vector6<f64> {
    let n = nu_r;
    let t = model.m_a * n;
    let (tx, ty, tz) = (t[0], t[1], t[2]);
    let mut f = coriolis_force(&model.m_a, n);
    f[0] -= tz * n[4] - ty * n[5];
    f[1] -= tx * n[5];
    f[2] -= -tx * n[4];
    f[4] -= -tz * n[0] + tx * n[2];
    f[5] -= ty * n[0] - tx * n[1];
    f
}

/// D(ν_r) ν_r for the linear damping of [`DampingParams`](super::DampingParams),
/// the surge and sway terms reduced by exp(−k_U U_r).
pub(super) fn linear_damping(model: &VehicleModel, nu_r: &Vector6<f64>, u_r_mps: f64) -> Vector6<f64> {
    let decay = libm::exp(-model.params.damping.speed_decay_s_per_m * u_r_mps);
    let d = &model.d_lin;
    Vector6::new(
        d[0] * decay * nu_r[0],
        d[1] * decay * nu_r[1],
        d[2] * nu_r[2],
        d[3] * nu_r[3],
        d[4] * nu_r[4],
        d[5] * nu_r[5],
    )
}

/// Hull lift and drag in the vertical plane (Beard & McLain 2012; Fossen's
/// `forceLiftDrag`), acting at CO:
/// F_D = ½ ρ U² S C_D, F_L = ½ ρ U² S C_L, C_D = C_D0 + C_L² / (π e AR),
/// rotated from flow to body axes by the angle of attack α = atan2(w_r, u_r):
/// X = −cos α F_D + sin α F_L, Z = −sin α F_D − cos α F_L.
///
/// C_L(α) is the hull's [`LiftCurve`] (`linear`: C_Lα α as in the
/// reference; `sin_cos`: C_Lα sin α cos α) and U² its [`LiftDragSpeed`]
/// (`total`: u_r² + v_r² + w_r² as in the reference; `vertical_plane`:
/// u_r² + w_r²). Drag is along −(u_r, w_r) and lift normal to it, so the
/// force never does positive work.
pub(super) fn hull_lift_drag(model: &VehicleModel, nu_r: &Vector6<f64>) -> Vector6<f64> {
    let (u, v, w) = (nu_r[0], nu_r[1], nu_r[2]);
    let h2 = u * u + w * w;
    if h2 == 0.0 {
        return Vector6::zeros();
    }
    let h = libm::sqrt(h2);
    let hull = &model.params.hull;
    // sin α, cos α of α = atan2(w, u).
    let (sa, ca) = (w / h, u / h);
    let cl = match hull.lift_curve {
        LiftCurve::Linear => model.cl_alpha_per_rad * libm::atan2(w, u),
        LiftCurve::SinCos => model.cl_alpha_per_rad * sa * ca,
    };
    let cd = model.cd0 + cl * cl / (core::f64::consts::PI * hull.oswald_efficiency * model.aspect_ratio);
    let speed2 = match hull.lift_drag_speed {
        LiftDragSpeed::Total => h2 + v * v,
        LiftDragSpeed::VerticalPlane => h2,
    };
    let q = 0.5 * model.params.water.density_kg_m3 * speed2 * model.reference_area_m2;
    let (f_d, f_l) = (q * cd, q * cl);
    Vector6::new(-ca * f_d + sa * f_l, 0.0, -sa * f_d - ca * f_l, 0.0, 0.0, 0.0)
}

/// Cross-flow drag in sway and yaw by strip theory (Fossen 2021, §6.7):
/// each section of the hull sees the local cross-flow v_r + x r and feels
/// the 2-D drag ½ ρ d C_d,2D |v_r + x r| (v_r + x r) per metre, so
///
/// Y = −½ ρ d C_d,2D ∫ |v_r + x r| (v_r + x r) dx,
/// N = −½ ρ d C_d,2D ∫ x |v_r + x r| (v_r + x r) dx, x ∈ \[−L/2, L/2\],
///
/// with the section height taken as the hull diameter d (cylinder-shaped
/// hull, as in the reference). The hull's [`CrossflowIntegration`] says
/// how the integrals are evaluated: in closed form (`exact`: smooth where
/// the pivot point x = −v_r/r crosses the hull, which keeps RK4 at fourth
/// order through turns) or as a weighted sum over stations (`strips`, as
/// the reference does with 21 full-width strips, i.e. 1.05 L in sway).
pub(super) fn crossflow_drag(model: &VehicleModel, nu_r: &Vector6<f64>) -> Vector6<f64> {
    let (v, r) = (nu_r[1], nu_r[5]);
    if v == 0.0 && r == 0.0 {
        return Vector6::zeros();
    }
    let hull = &model.params.hull;
    let k = 0.5 * model.params.water.density_kg_m3 * hull.diameter_m * hull.crossflow_drag_coefficient;
    let (i0, i1) = match hull.crossflow_integration {
        CrossflowIntegration::Exact => crossflow_integrals(v, r, model.a_m),
        CrossflowIntegration::Strips { intervals, end_weight } => {
            crossflow_strip_sums(v, r, model.a_m, intervals, end_weight)
        }
    };
    Vector6::new(0.0, -k * i0, 0.0, 0.0, 0.0, -k * i1)
}

/// I₀ = ∫ |s| s dx and I₁ = ∫ x |s| s dx over x ∈ \[−a, a\], s = v + r x.
///
/// - No sign change along the hull (|v| ≥ |r| a): |s| s = sgn(v) s², so
///   I₀ = sgn(v) (2a v² + ⅔ a³ r²), I₁ = sgn(v) · 4/3 a³ v r.
/// - Pivot on the hull (|v| < |r| a, so r ≠ 0): with s₁,₂ = v ∓ r a,
///   G(s) = s²|s|/3 and H(s) = s³|s|/4 (antiderivatives of |s| s and
///   |s| s²), I₀ = (G(s₂) − G(s₁))/r, I₁ = (H(s₂) − H(s₁) − v (G(s₂) − G(s₁)))/r².
///   s₁ and s₂ have opposite signs here, so the differences do not cancel.
fn crossflow_integrals(v: f64, r: f64, a: f64) -> (f64, f64) {
    let a3 = a * a * a;
    if v.abs() >= r.abs() * a {
        let sg = if v >= 0.0 { 1.0 } else { -1.0 };
        (sg * (2.0 * a * v * v + 2.0 / 3.0 * a3 * r * r), sg * 4.0 / 3.0 * a3 * v * r)
    } else {
        let g = |s: f64| s * s * s.abs() / 3.0;
        let h = |s: f64| s * s * s * s.abs() / 4.0;
        let (s1, s2) = (v - r * a, v + r * a);
        let dg = g(s2) - g(s1);
        (dg / r, (h(s2) - h(s1) - v * dg) / (r * r))
    }
}

/// The sums approximating [`crossflow_integrals`] over the stations
/// x_i = −a + i Δx, Δx = 2a/N, i = 0…N, each weighted Δx, the two ends
/// w Δx. A station's position is computed from its index (not by
/// accumulating Δx), so the sum is symmetric to the last bit.
fn crossflow_strip_sums(v: f64, r: f64, a: f64, intervals: u32, end_weight: f64) -> (f64, f64) {
    let n = intervals as f64;
    let dx = 2.0 * a / n;
    let (mut i0, mut i1) = (0.0, 0.0);
    for i in 0..=intervals {
        let x = -a + 2.0 * a * (i as f64) / n;
        let s = v + x * r;
        let weight = if i == 0 || i == intervals { end_weight * dx } else { dx };
        let f = s.abs() * s * weight;
        i0 += f;
        i1 += x * f;
    }
    (i0, i1)
}

/// g(η), restoring forces and moments of weight W at r_g and buoyancy B at
/// r_b (Fossen 2021, eq. 4.6) from the roll and pitch angles
/// (sin φ, cos φ, sin θ, cos θ).
pub fn restoring(model: &VehicleModel, sphi: f64, cphi: f64, sth: f64, cth: f64) -> Vector6<f64> {
    let (w, b) = (model.weight_n, model.buoyancy_n);
    let (rg, rb) = (&model.r_g, &model.r_b);
    let wb = w - b;
    let mx = rg.x * w - rb.x * b;
    let my = rg.y * w - rb.y * b;
    let mz = rg.z * w - rb.z * b;
    Vector6::new(
        wb * sth,
        -wb * cth * sphi,
        -wb * cth * cphi,
        -my * cth * cphi + mz * cth * sphi,
        mz * sth + mx * cth * cphi,
        -mx * cth * sphi - my * sth,
    )
}

/// Open-water propeller thrust T \[N\] and torque Q \[N m\] at shaft speed
/// `n_rpm` and advance speed `va_mps`:
/// T = ρ D⁴ K_T(J) |n| n, Q = ρ D⁵ K_Q(J) |n| n with n in rev/s and
/// K(J) linear in J = V_a/(n D) between K(0) and K(J_max) (Allen et al.
/// 2000; Fossen's REMUS 100). Written as ρ D⁴ (K_T0 |n| n + s_T (V_a/D) |n|)
/// so it is finite at n = 0. In reverse (n < 0) only K_T0, K_Q0 are used.
pub(super) fn propeller_thrust_torque(model: &VehicleModel, n_rpm: f64, va_mps: f64) -> (f64, f64) {
    let p = &model.params.propeller;
    let rho = model.params.water.density_kg_m3;
    let n = n_rpm / 60.0;
    let d = p.diameter_m;
    let d4 = d * d * d * d;
    if n > 0.0 {
        let kt_slope = (p.kt_at_j_max - p.kt_0) / p.j_max;
        let kq_slope = (p.kq_at_j_max - p.kq_0) / p.j_max;
        let j_n = va_mps / d; // J · n
        let t = rho * d4 * (p.kt_0 * n * n + kt_slope * j_n * n);
        let q = rho * d4 * d * (p.kq_0 * n * n + kq_slope * j_n * n);
        (t, q)
    } else {
        let t = rho * d4 * p.kt_0 * n.abs() * n;
        let q = rho * d4 * d * p.kq_0 * n.abs() * n;
        (t, q)
    }
}

/// Forces of the tail rudder (deflection `delta_r_rad`) and stern planes
/// (`delta_s_rad`) at relative velocity ν_r:
/// - rudder: Y_r = −½ ρ U_rh² A_r C_Lδ,r δ_r at x_r, so N = x_r Y_r;
///   drag X_r = −½ ρ U_rh² A_r C_Lδ,r δ_r²; U_rh² = u_r² + v_r²;
/// - stern: Z_s = −½ ρ U_rv² A_s C_Lδ,s δ_s at x_s, so M = −x_s Z_s;
///   drag X_s = −½ ρ U_rv² A_s C_Lδ,s δ_s²; U_rv² = u_r² + w_r².
///
/// Signs: with the fins aft (x < 0), a positive rudder angle gives a
/// positive yaw moment (turn to starboard, ψ increasing), a positive stern
/// angle a negative pitch moment (nose down).
pub(super) fn fin_forces(
    model: &VehicleModel,
    nu_r: &Vector6<f64>,
    delta_r_rad: f64,
    delta_s_rad: f64,
) -> Vector6<f64> {
    let rho = model.params.water.density_kg_m3;
    let (u, v, w) = (nu_r[0], nu_r[1], nu_r[2]);
    let (r, s) = (&model.params.rudder, &model.params.stern);
    let qr = 0.5 * rho * (u * u + v * v) * r.area_m2 * r.lift_slope_per_rad;
    let qs = 0.5 * rho * (u * u + w * w) * s.area_m2 * s.lift_slope_per_rad;
    let y_r = -qr * delta_r_rad;
    let z_s = -qs * delta_s_rad;
    let x_fins = -qr * delta_r_rad * delta_r_rad - qs * delta_s_rad * delta_s_rad;
    Vector6::new(x_fins, y_r, z_s, 0.0, -s.x_m * z_s, r.x_m * y_r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::test_models::{remus, remus_params};

    #[test]
    fn coriolis_terms_do_no_work() {
        let m = remus();
        let nu = Vector6::new(1.3, -0.2, 0.15, 0.3, -0.1, 0.25);
        let crb = coriolis_matrix(m.rigid_body_mass_matrix(), &nu);
        let ca = added_mass_coriolis(&m, &nu);
        assert!((crb + crb.transpose()).abs().max() < 1e-12);
        assert!((ca + ca.transpose()).abs().max() < 1e-12);
        assert!((nu.dot(&(crb * nu))).abs() < 1e-12);
        assert!((nu.dot(&(ca * nu))).abs() < 1e-12);
    }

    #[test]
    fn matrix_free_coriolis_equals_the_matrix_form() {
        let m = remus();
        for nu in [Vector6::new(1.3, -0.2, 0.15, 0.3, -0.1, 0.25), Vector6::new(-0.4, 0.7, -0.3, -0.2, 0.5, -0.6)] {
            let a = coriolis_matrix(m.rigid_body_mass_matrix(), &nu) * nu;
            let b = coriolis_force(m.rigid_body_mass_matrix(), &nu);
            assert!((a - b).abs().max() < 1e-12, "{a} {b}");
            let a = added_mass_coriolis(&m, &nu) * nu;
            let b = added_mass_coriolis_force(&m, &nu);
            assert!((a - b).abs().max() < 1e-12, "{a} {b}");
        }
    }

    #[test]
    fn rigid_body_coriolis_is_newton_in_a_rotating_frame() {
        // With the CG at CO, C_RB(ν)ν = [m ω × v ; ω × (I ω)].
        let mut p = remus_params();
        p.hull.cg_m = [0.0, 0.0, 1e-9];
        let m = VehicleModel::new(&p).unwrap();
        let nu = Vector6::new(1.3, -0.2, 0.15, 0.3, -0.1, 0.25);
        let got = coriolis_matrix(m.rigid_body_mass_matrix(), &nu) * nu;
        let v = Vector3::new(nu[0], nu[1], nu[2]);
        let om = Vector3::new(nu[3], nu[4], nu[5]);
        let i = m.inertia_cg_kg_m2();
        let lin = m.mass_kg() * om.cross(&v);
        let ang = om.cross(&Vector3::new(i.x * om.x, i.y * om.y, i.z * om.z));
        for k in 0..3 {
            assert!((got[k] - lin[k]).abs() < 1e-6, "{got} {lin}");
            assert!((got[k + 3] - ang[k]).abs() < 1e-6, "{got} {ang}");
        }
    }

    /// REMUS with the hull forms replaced.
    fn remus_with(lift: LiftCurve, speed: LiftDragSpeed, crossflow: CrossflowIntegration) -> VehicleModel {
        let mut p = remus_params();
        p.hull.lift_curve = lift;
        p.hull.lift_drag_speed = speed;
        p.hull.crossflow_integration = crossflow;
        VehicleModel::new(&p).unwrap()
    }

    #[test]
    fn hull_drag_opposes_relative_flow_and_lift_resists_incidence() {
        let sym = remus_with(LiftCurve::SinCos, LiftDragSpeed::VerticalPlane, CrossflowIntegration::Exact);
        let lin = remus_with(LiftCurve::Linear, LiftDragSpeed::Total, CrossflowIntegration::Exact);
        for &(u, w) in &[(2.0, 0.1), (-2.0, 0.1), (2.0, -0.3), (-1.0, -0.2), (0.0, 0.5)] {
            for (m, v) in [(&sym, 0.0), (&lin, 0.0), (&lin, 0.4)] {
                let nu = Vector6::new(u, v, w, 0.0, 0.0, 0.0);
                let f = hull_lift_drag(m, &nu);
                // Dissipative: the force never does positive work on the flow.
                assert!(f[0] * u + f[2] * w <= 1e-12, "{u} {w}: {f}");
            }
            // The heave force opposes the heave velocity (lift and drag
            // both): for either flow direction with sin α cos α, for flow
            // from ahead with the linear lift.
            let nu = Vector6::new(u, 0.0, w, 0.0, 0.0, 0.0);
            assert!(hull_lift_drag(&sym, &nu)[2] * w < 0.0, "{u} {w}");
            if u > 0.0 {
                assert!(hull_lift_drag(&lin, &nu)[2] * w < 0.0, "{u} {w}");
            }
        }
        // Fore–aft symmetric hull: with sin α cos α, reversing the flow
        // mirrors the force.
        let a = hull_lift_drag(&sym, &Vector6::new(2.0, 0.0, 0.1, 0.0, 0.0, 0.0));
        let b = hull_lift_drag(&sym, &Vector6::new(-2.0, 0.0, 0.1, 0.0, 0.0, 0.0));
        assert!((a[0] + b[0]).abs() < 1e-12 && (a[2] - b[2]).abs() < 1e-12);
    }

    /// The two lift forms by hand at α = 5°, with sway added: the linear
    /// one has C_L = C_Lα α and the dynamic pressure on u² + v² + w²; the
    /// other C_Lα sin α cos α on u² + w².
    #[test]
    fn hull_lift_forms_by_hand() {
        let (h, alpha, v) = (2.0f64, 5f64.to_radians(), 0.3);
        let nu = Vector6::new(h * alpha.cos(), v, h * alpha.sin(), 0.0, 0.0, 0.0);
        let lin = remus_with(LiftCurve::Linear, LiftDragSpeed::Total, CrossflowIntegration::Exact);
        let sym = remus_with(LiftCurve::SinCos, LiftDragSpeed::VerticalPlane, CrossflowIntegration::Exact);
        // S = 0.7 L d, AR = d²/S, C_Lα = π AR/(1 + √(1 + AR²/4)), C_D0 = 0.42 π b²/S.
        let s = 0.7 * 1.6 * 0.19;
        let ar = 0.19 * 0.19 / s;
        let cla = std::f64::consts::PI * ar / (1.0 + (1.0 + ar * ar / 4.0).sqrt());
        let cd0 = 0.42 * std::f64::consts::PI * 0.095 * 0.095 / s;
        for (m, cl, u2) in [(&lin, cla * alpha, h * h + v * v), (&sym, cla * alpha.sin() * alpha.cos(), h * h)] {
            let cd = cd0 + cl * cl / (std::f64::consts::PI * 0.7 * ar);
            let q = 0.5 * 1026.0 * u2 * s;
            let x = -alpha.cos() * q * cd + alpha.sin() * q * cl;
            let z = -alpha.sin() * q * cd - alpha.cos() * q * cl;
            let f = hull_lift_drag(m, &nu);
            assert!((f[0] - x).abs() < 1e-12 && (f[2] - z).abs() < 1e-12, "{f} vs {x} {z}");
        }
    }

    #[test]
    fn exact_crossflow_matches_a_fine_strip_sum() {
        // Pure sway: Y = −½ ρ d C_d L |v| v, N = 0 by symmetry.
        let m = remus_with(LiftCurve::Linear, LiftDragSpeed::Total, CrossflowIntegration::Exact);
        let k = 0.5 * 1026.0 * 0.19 * m.params().hull.crossflow_drag_coefficient;
        let f = crossflow_drag(&m, &Vector6::new(0.0, 0.4, 0.0, 0.0, 0.0, 0.0));
        assert!((f[1] + k * 1.6 * 0.16).abs() < 1e-12 && f[5] == 0.0, "{f}");
        // Pure yaw: N = −½ ρ d C_d |r| r ∫ |x|³ dx = −½ ρ d C_d |r| r L⁴/32.
        let f = crossflow_drag(&m, &Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, -0.3));
        assert!((f[5] - k * 0.09 * 1.6f64.powi(4) / 32.0).abs() < 1e-12 && f[1] == 0.0);
        // Anything, pivot on or off the hull: a 200 000-strip midpoint sum.
        for &(v, r) in &[(0.3, 0.1), (-0.2, 0.5), (0.05, -0.4), (0.4, -0.5), (-0.1, -0.125)] {
            let n = 200_000;
            let dx = 1.6 / n as f64;
            let (mut y, mut nn) = (0.0, 0.0);
            for i in 0..n {
                let x = -0.8 + (i as f64 + 0.5) * dx;
                let s = v + x * r;
                y -= k * s.abs() * s * dx;
                nn -= k * x * s.abs() * s * dx;
            }
            let f = crossflow_drag(&m, &Vector6::new(0.0, v, 0.0, 0.0, 0.0, r));
            assert!((f[1] - y).abs() < 1e-8 && (f[5] - nn).abs() < 1e-8, "{v} {r}: {f} vs {y} {nn}");
        }
    }

    /// The strip sums: Fossen's 21 full strips see 1.05 L in pure sway and
    /// Σ |x_i|³ Δx in pure yaw; the trapezoidal rule (end weight ½)
    /// converges on the exact integral at second order.
    #[test]
    fn strip_crossflow_sums_the_stations() {
        let fossen = CrossflowIntegration::Strips { intervals: 20, end_weight: 1.0 };
        let m = remus_with(LiftCurve::Linear, LiftDragSpeed::Total, fossen);
        let k = 0.5 * 1026.0 * 0.19 * m.params().hull.crossflow_drag_coefficient;
        let f = crossflow_drag(&m, &Vector6::new(0.0, 0.4, 0.0, 0.0, 0.0, 0.0));
        assert!((f[1] + k * 1.05 * 1.6 * 0.16).abs() < 1e-12 && f[5].abs() < 1e-15, "{f}");
        // Pure yaw r: N = −k |r| r Σ_i |x_i|³ Δx, x_i = 0.08 i − 0.8 m;
        // Σ_{i=-10..10} |0.08 i|³ · 0.08 = 2 · 0.08⁴ · Σ_{j=1..10} j³ = 2 · 0.08⁴ · 3025.
        let f = crossflow_drag(&m, &Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.3));
        let sum = 2.0 * 0.08f64.powi(4) * 3025.0;
        assert!((f[5] + k * 0.09 * sum).abs() < 1e-12 && f[1].abs() < 1e-12, "{f}");
        // Trapezoid: error falls by ~4 per halving of the strip width, pivot on the hull.
        let exact = crossflow_drag(
            &remus_with(LiftCurve::Linear, LiftDragSpeed::Total, CrossflowIntegration::Exact),
            &Vector6::new(0.0, 0.1, 0.0, 0.0, 0.0, 0.4),
        );
        let err = |n: u32| {
            let trap = CrossflowIntegration::Strips { intervals: n, end_weight: 0.5 };
            let f = crossflow_drag(
                &remus_with(LiftCurve::Linear, LiftDragSpeed::Total, trap),
                &Vector6::new(0.0, 0.1, 0.0, 0.0, 0.0, 0.4),
            );
            ((f[1] - exact[1]).abs(), (f[5] - exact[5]).abs())
        };
        let (e1, e2) = (err(64), err(128));
        assert!(e1.0 / e2.0 > 3.0 && e1.1 / e2.1 > 3.0, "{e1:?} {e2:?}");
        assert!(e2.0 < 1e-3 * exact[1].abs(), "{e2:?} {exact}");
    }

    #[test]
    fn propeller_curve_is_continuous_and_matches_kt() {
        let m = remus();
        // At the design point J = J_max, K_T = K_T,max.
        let n_rps = 1525.0 / 60.0;
        let va = 0.6632 * n_rps * 0.14;
        let (t, q) = propeller_thrust_torque(&m, 1525.0, va);
        let rho_d4 = 1026.0 * 0.14f64.powi(4);
        assert!((t - rho_d4 * 0.1798 * n_rps * n_rps).abs() < 1e-9);
        assert!((q - rho_d4 * 0.14 * 0.0312 * n_rps * n_rps).abs() < 1e-9);
        // Bollard (J = 0) and reverse.
        let (t0, _) = propeller_thrust_torque(&m, 1525.0, 0.0);
        let (tr, _) = propeller_thrust_torque(&m, -1525.0, 0.0);
        assert!((t0 - rho_d4 * 0.4566 * n_rps * n_rps).abs() < 1e-9 && (tr + t0).abs() < 1e-9);
        assert_eq!(propeller_thrust_torque(&m, 0.0, 2.0), (0.0, 0.0));
    }

    #[test]
    fn restoring_moment_rights_the_vehicle() {
        let m = remus();
        let phi: f64 = 0.2;
        let th: f64 = -0.1;
        let g = restoring(&m, phi.sin(), phi.cos(), th.sin(), th.cos());
        // g enters as −g: moments opposing the heel and trim.
        assert!(g[3] > 0.0 && g[4] < 0.0, "{g}");
        assert!(g[0].abs() + g[1].abs() + g[2].abs() < 1e-12, "neutral: {g}");
    }

    #[test]
    fn fins_turn_to_starboard_and_pitch_nose_down_for_positive_angles() {
        let m = remus();
        let nu = Vector6::new(2.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let f = fin_forces(&m, &nu, 0.1, 0.1);
        assert!(f[5] > 0.0 && f[4] < 0.0 && f[0] < 0.0, "{f}");
        let lift = 0.5 * 1026.0 * 4.0 * 0.0133 * 0.5 * 0.1;
        assert!((f[5] - 0.8 * lift).abs() < 1e-9, "{f}");
    }
}
