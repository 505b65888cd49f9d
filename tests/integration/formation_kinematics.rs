//! Closed-loop checks of the formation chain on kinematic vehicles:
//! slot → region gradient Δξ → collision terms Δρ → Δε → ṗ_ci → (for
//! under-actuated vehicles) u_d, ψ_d → motion. These exercise the sign
//! conventions of every module together; the dynamics are deliberately
//! simple (the vehicle module and the co-simulator are elsewhere).

use mauv::formation::collision::{sum_obstacle_repulsion, sum_vehicle_repulsion};
use mauv::formation::guidance::{attitude_references, delta_epsilon, reference_velocity};
use mauv::formation::shape::offsets;
use mauv::formation::{
    heading_unit, min_separation_m, wrap_angle_rad, CollisionLayers, GuidanceParams, Obstacle, Path, PathSpec,
    PotentialShape, RegionParams, ShapeKind, ShapeParams, SlotFrame,
};
use mauv::kernel::{stream_rng, Purpose};
use nalgebra::Vector3;
use rand::RngExt;

fn region(r_in: f64, r_out: f64, shape: PotentialShape) -> RegionParams {
    RegionParams {
        r_inner_m: r_in,
        r_outer_m: r_out,
        half_height_m: 1.0,
        heading_tol_rad: 0.5,
        k_ring: 0.05,
        k_depth: 0.2,
        k_heading: 0.0,
        shape,
    }
}

fn layers() -> CollisionLayers {
    CollisionLayers { radii_m: vec![6.0, 4.5, 3.0], gains: vec![0.02, 0.1, 1.0], shape: PotentialShape::Quadratic }
}

/// Scatter `n` points around `centres` by up to `spread_m`, at least
/// `min_sep_m` apart.
fn scatter(centres: &[Vector3<f64>], spread_m: f64, min_sep_m: f64, seed: u64) -> Vec<Vector3<f64>> {
    let mut rng = stream_rng(seed, 0, Purpose::Placement);
    loop {
        let p: Vec<Vector3<f64>> = centres
            .iter()
            .map(|c| {
                c + Vector3::new(
                    rng.random_range(-spread_m..spread_m),
                    rng.random_range(-spread_m..spread_m),
                    rng.random_range(-2.0..2.0),
                )
            })
            .collect();
        if min_separation_m(&p).unwrap() >= min_sep_m {
            return p;
        }
    }
}

/// Fully actuated point masses (ṗ = ṗ_ci) in line shape on a circle,
/// slots along the path: every vehicle ends in its region, and no two ever
/// come closer than the innermost collision radius.
#[test]
fn line_on_a_circle_converges_into_the_regions() {
    for shape in [PotentialShape::Quadratic, PotentialShape::MagnitudeReduced { scale: 25.0 }] {
        let path = Path::new(&PathSpec::Circle {
            centre_m: [0.0, 0.0],
            radius_m: 80.0,
            depth_m: 10.0,
            clockwise: true,
            start_angle_rad: 0.0,
        })
        .unwrap();
        let reg = region(0.0, 3.0, shape);
        let col = layers();
        let guid = GuidanceParams::default();
        let o = offsets(ShapeKind::Line, 3, &ShapeParams::default());
        let (u, dt, s0) = (1.0, 0.05, 30.0);
        let slots0: Vec<Vector3<f64>> =
            o.iter().map(|oi| path.slot_reference(s0, u, *oi, SlotFrame::AlongPath).position_m).collect();
        let mut p = scatter(&slots0, 15.0, 4.0, 1);
        let mut min_sep = f64::INFINITY;
        for k in 0..8000 {
            let s = s0 + u * dt * k as f64;
            let next: Vec<Vector3<f64>> = (0..3)
                .map(|i| {
                    let slot = path.slot_reference(s, u, o[i], SlotFrame::AlongPath);
                    let xi = reg.gradient(p[i] - slot.position_m, 0.0).position;
                    let others: Vec<Vector3<f64>> = (0..3).filter(|&j| j != i).map(|j| p[j]).collect();
                    let rho = sum_vehicle_repulsion(&col, p[i], &others);
                    let v = reference_velocity(slot.velocity_mps, delta_epsilon(&guid, xi, rho));
                    p[i] + v * dt
                })
                .collect();
            p = next;
            min_sep = min_sep.min(min_separation_m(&p).unwrap());
        }
        let s = s0 + u * dt * 8000.0;
        for i in 0..3 {
            let slot = path.slot_reference(s, u, o[i], SlotFrame::AlongPath);
            let err = reg.region_error_m(p[i] - slot.position_m);
            assert!(err < 1e-3, "{shape:?}: vehicle {i} region error {err}");
        }
        assert!(min_sep >= col.inner_radius_m(), "{shape:?}: min separation {min_sep}");
    }
}

/// The paper's swarm case: all offsets zero, a common ring R_in–R_out
/// around a fixed centre. The vehicles gather in the ring and spread along
/// it without collisions.
#[test]
fn swarm_gathers_in_a_common_ring_without_collisions() {
    let reg = region(6.0, 10.0, PotentialShape::Quadratic);
    let col =
        CollisionLayers { radii_m: vec![4.0, 3.0, 2.0], gains: vec![0.05, 0.2, 2.0], shape: PotentialShape::Quadratic };
    let guid = GuidanceParams::default();
    let centre = Vector3::new(50.0, -20.0, 5.0);
    let mut p = scatter(&[centre; 6], 25.0, 3.0, 7);
    let dt = 0.05;
    let mut min_sep = f64::INFINITY;
    for _ in 0..8000 {
        let next: Vec<Vector3<f64>> = (0..6)
            .map(|i| {
                let xi = reg.gradient(p[i] - centre, 0.0).position;
                let others: Vec<Vector3<f64>> = (0..6).filter(|&j| j != i).map(|j| p[j]).collect();
                let rho = sum_vehicle_repulsion(&col, p[i], &others);
                p[i] + reference_velocity(Vector3::zeros(), delta_epsilon(&guid, xi, rho)) * dt
            })
            .collect();
        p = next;
        min_sep = min_sep.min(min_separation_m(&p).unwrap());
    }
    for (i, q) in p.iter().enumerate() {
        let err = reg.region_error_m(q - centre);
        // Collision forces may hold a vehicle a little outside the ring
        // where they balance the region's pull.
        assert!(err < 0.3, "vehicle {i} region error {err}");
    }
    assert!(min_sep >= col.inner_radius_m(), "min separation {min_sep}");
}

/// Under-actuated unicycles (surge lag, rate-limited heading) in triangle
/// shape on a straight path, in a 0.1 m/s current toward the west that the
/// guidance compensates: after convergence every vehicle is in its region
/// nearly all the time, and none collide.
#[test]
fn under_actuated_triangle_keeps_its_regions_in_a_current() {
    let path = Path::new(&PathSpec::Line { start_m: [0.0, 0.0, 10.0], heading_rad: 0.3 }).unwrap();
    let reg = region(0.0, 4.0, PotentialShape::MagnitudeReduced { scale: 25.0 });
    let col = layers();
    let guid = GuidanceParams::default();
    let current = Vector3::new(0.0, -0.1, 0.0);
    let o = offsets(ShapeKind::Triangle, 3, &ShapeParams { spacing_m: 15.0, ..ShapeParams::default() });
    let (u_lead, dt) = (1.0, 0.05);
    let (t_u, t_psi, r_max) = (2.0, 1.0, 0.15);
    // Start 25 m behind the slots, headings off by up to ±0.6 rad.
    let mut p: Vec<Vector3<f64>> =
        o.iter().map(|oi| path.slot_reference(-25.0, u_lead, *oi, SlotFrame::Rigid).position_m).collect();
    let mut psi = [0.9, -0.3, 0.5];
    let mut u = [0.5; 3];
    let mut inside = [0usize; 3];
    let mut samples = 0usize;
    let mut min_sep = f64::INFINITY;
    let steps = 12_000;
    for k in 0..steps {
        let s = u_lead * dt * k as f64;
        let mut next = p.clone();
        for i in 0..3 {
            let slot = path.slot_reference(s, u_lead, o[i], SlotFrame::Rigid);
            let xi = reg.gradient(p[i] - slot.position_m, 0.0).position;
            let others: Vec<Vector3<f64>> = (0..3).filter(|&j| j != i).map(|j| p[j]).collect();
            let rho = sum_vehicle_repulsion(&col, p[i], &others);
            let v = reference_velocity(slot.velocity_mps, delta_epsilon(&guid, xi, rho));
            let refs = attitude_references(&guid, v, current, psi[i], Some(slot.heading_rad));
            u[i] += dt * (refs.u_d_mps - u[i]) / t_u;
            let r = (wrap_angle_rad(refs.psi_d_rad - psi[i]) / t_psi).clamp(-r_max, r_max);
            psi[i] = wrap_angle_rad(psi[i] + dt * r);
            next[i] = p[i] + (heading_unit(psi[i]) * u[i] + current) * dt;
        }
        p = next;
        min_sep = min_sep.min(min_separation_m(&p).unwrap());
        if k >= steps / 2 {
            samples += 1;
            for i in 0..3 {
                let slot = path.slot_reference(u_lead * dt * (k + 1) as f64, u_lead, o[i], SlotFrame::Rigid);
                if reg.region_error_m(p[i] - slot.position_m) == 0.0 {
                    inside[i] += 1;
                }
            }
        }
    }
    for (i, n_in) in inside.iter().enumerate() {
        let frac = *n_in as f64 / samples as f64;
        assert!(frac > 0.95, "vehicle {i} inside {frac}");
    }
    assert!(min_sep >= col.inner_radius_m(), "min separation {min_sep}");
}

/// A slot whose region reaches into a channel wall, which bulges further
/// in along the way: the wall's layers hold the vehicle beyond the innermost
/// radius where the region pulls it toward the wall, and the vehicle is
/// back in its region once past the bulge.
#[test]
fn a_wall_keeps_its_distance() {
    let path = Path::new(&PathSpec::Line { start_m: [0.0, 0.0, 5.0], heading_rad: 0.0 }).unwrap();
    // Region: east 3–7 m around the slot at east 5.
    let reg = region(0.0, 2.0, PotentialShape::Quadratic);
    let wall_layers =
        CollisionLayers { radii_m: vec![3.0, 2.0, 1.5], gains: vec![0.05, 0.3, 3.0], shape: PotentialShape::Quadratic };
    let guid = GuidanceParams::default();
    // Wall along north at east = 6 m, bulging in to east = 4.5 m at north 130.
    let walls =
        [Obstacle::Wall { vertices_m: vec![[-100.0, 6.0], [100.0, 6.0], [130.0, 4.5], [160.0, 6.0], [1000.0, 6.0]] }];
    let offset = Vector3::new(0.0, 5.0, 0.0);
    let mut p = Vector3::new(-10.0, 3.5, 5.0);
    let (u, dt) = (1.0, 0.05);
    let mut closest = f64::INFINITY;
    let steps = 5000;
    for k in 0..steps {
        let slot = path.slot_reference(u * dt * k as f64, u, offset, SlotFrame::Rigid);
        let xi = reg.gradient(p - slot.position_m, 0.0).position;
        let rho = sum_obstacle_repulsion(&wall_layers, p, &walls);
        p += reference_velocity(slot.velocity_mps, delta_epsilon(&guid, xi, rho)) * dt;
        closest = closest.min(walls[0].distance_m(p));
    }
    assert!(closest >= wall_layers.inner_radius_m(), "closest approach {closest}");
    // The wall was a real constraint: the vehicle came inside the middle layer.
    assert!(closest < wall_layers.radii_m[1], "closest approach {closest}");
    let slot = path.slot_reference(u * dt * steps as f64, u, offset, SlotFrame::Rigid);
    let err = reg.region_error_m(p - slot.position_m);
    assert!(err < 0.1, "region error after the bulge {err}");
}
