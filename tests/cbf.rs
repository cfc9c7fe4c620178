//! The CBF-QP safety filter (docs/SAFETY.md): it leaves the nominal command alone far from
//! obstacles, keeps the barrier non-negative within its stated assumptions, and says so when it
//! cannot (the fallback is counted).

use proptest::prelude::*;
use quadnav::control::config::CbfConfig;
use quadnav::math::{Vec3, GRAVITY};
use quadnav::safety::{ActuationLimits, FilterState, SafetyFilter, SensedPrimitive, Sensor};
use quadnav::world::{Motion, Obstacle, Primitive, World};

fn limits() -> ActuationLimits {
    ActuationLimits {
        mass: 0.5,
        min_thrust: 0.05,
        max_thrust: 4.0 * 0.5 * GRAVITY,
        max_tilt: 40f64.to_radians(),
    }
}

const HALF: Vec3 = Vec3::new(0.175, 0.15, 0.02);

/// Flies a double integrator `r̈ = a` (the exact-model assumption of the guarantee) with a PD
/// towards `goal` filtered at 200 Hz (zero-order hold, exact integration), for `t_end` s.
/// Returns (smallest barrier value over the flight, number of fallback steps).
fn fly_point_mass(world: &World, start: Vec3, v0: Vec3, goal: Vec3, t_end: f64) -> (f64, usize) {
    let cfg = CbfConfig::default();
    let mut filter = SafetyFilter::new(&cfg, limits(), HALF);
    let sensor = Sensor::new(Default::default(), 0);
    let (mut r, mut v) = (start, v0);
    let dt = 0.005;
    let mut prims: Vec<SensedPrimitive> = Vec::new();
    let mut min_b = f64::INFINITY;
    let mut fallbacks = 0;
    let rho = filter.body_radius() + cfg.safety_distance_m;
    for k in 0..(t_end / dt) as usize {
        let t = k as f64 * dt;
        sensor.sense_primitives(world, r, t, 3.0, cfg.max_constraints, &mut prims);
        // True barrier over every primitive (not only the sensed ones).
        for ob in &world.obstacles {
            let d = ob.signed_distance(r, t).distance;
            min_b = min_b.min(d - rho);
        }
        let a_nom = (goal - r) * 6.25 - v * 5.0;
        let state = FilterState {
            position: r,
            velocity: v,
            primitives: &prims,
            external_acceleration: Vec3::ZERO,
        };
        let (a, rep) = filter.filter(&state, a_nom);
        if rep.fallback {
            fallbacks += 1;
        }
        r += v * dt + a * (0.5 * dt * dt);
        v += a * dt;
    }
    (min_b, fallbacks)
}

fn primitive(kind: u8, centre: Vec3, size: f64) -> Primitive {
    match kind % 3 {
        0 => Primitive::Sphere {
            center: centre,
            radius: size,
        },
        1 => Primitive::Cuboid {
            center: centre,
            half: Vec3::new(size, 0.8 * size, 1.2 * size),
            yaw: size,
        },
        _ => Primitive::Cylinder {
            center: centre,
            radius: size,
            half_height: 2.0 * size,
        },
    }
}

#[test]
fn far_from_obstacles_the_nominal_command_passes_bit_for_bit() {
    // GIVEN an obstacle 2.5 m away and the vehicle well above the ground
    let world = World::new(vec![Obstacle::new(
        "crate",
        vec![primitive(1, Vec3::new(3.0, 0.0, 3.0), 0.4)],
        false,
        Motion::Static,
    )]);
    let mut filter = SafetyFilter::new(&CbfConfig::default(), limits(), HALF);
    let mut prims = Vec::new();
    Sensor::new(Default::default(), 0).sense_primitives(
        &world,
        Vec3::new(0.0, 0.0, 3.0),
        0.0,
        3.0,
        8,
        &mut prims,
    );
    assert_eq!(prims.len(), 1);
    let state = FilterState {
        position: Vec3::new(0.0, 0.0, 3.0),
        velocity: Vec3::new(0.5, 0.2, 0.0),
        primitives: &prims,
        external_acceleration: Vec3::ZERO,
    };
    // WHEN any moderate nominal command is filtered THEN it comes back unchanged.
    for a in [
        Vec3::ZERO,
        Vec3::new(1.0, -2.0, 0.5),
        Vec3::new(-3.0, 0.0, -1.0),
    ] {
        let (out, rep) = filter.filter(&state, a);
        assert_eq!(out, a);
        assert!(!rep.active && !rep.fallback && !rep.infeasible);
    }
}

#[test]
fn braking_into_a_wall_too_fast_is_reported_as_a_fallback() {
    // GIVEN 9 m/s towards a wall 0.5 m ahead: no reachable acceleration stops the vehicle
    // WHEN flown THEN the filter falls back (and counts it) rather than pass the command on.
    let world = World::new(vec![Obstacle::new(
        "wall",
        vec![Primitive::Cuboid {
            center: Vec3::new(1.0, 0.0, 3.0),
            half: Vec3::new(0.1, 5.0, 3.0),
            yaw: 0.0,
        }],
        true,
        Motion::Static,
    )]);
    let (_, fallbacks) = fly_point_mass(
        &world,
        Vec3::new(0.4, 0.0, 3.0),
        Vec3::new(9.0, 0.0, 0.0),
        Vec3::new(5.0, 0.0, 3.0),
        0.2,
    );
    assert!(fallbacks > 0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Forward invariance within the stated assumptions (exact double-integrator model, no
    /// latency, one convex obstacle moving at ≤ 1 m/s horizontally at constant velocity, start
    /// inside the safe set `b ≥ 0, ḃ + p b ≥ 0`, nominal PD pulling the vehicle through the
    /// obstacle): the barrier never goes below −1 mm (the zero-order hold's O(a·dt²) effect at
    /// 200 Hz) and the filter never needs its fallback.
    #[test]
    fn the_barrier_stays_non_negative_around_a_moving_obstacle(
        kind in 0u8..3,
        size in 0.2f64..0.8,
        lateral in -0.8f64..0.8,
        vx in -1.0f64..1.0,
        vy in -1.0f64..1.0,
        speed in 0.0f64..1.0,
    ) {
        let centre = Vec3::new(4.0, lateral, 3.0);
        let world = World::new(vec![Obstacle::new(
            "o",
            vec![primitive(kind, centre, size)],
            false,
            Motion::Linear {
                start_time: 0.0,
                end_time: 8.0,
                velocity: Vec3::new(vx, vy, 0.0).clamp_length_max(1.0),
            },
        )]);
        let (min_b, fallbacks) = fly_point_mass(
            &world,
            Vec3::new(0.0, 0.0, 3.0),
            Vec3::new(speed, 0.0, 0.0),
            Vec3::new(8.0, 0.0, 3.0),
            8.0,
        );
        prop_assert_eq!(fallbacks, 0);
        prop_assert!(min_b >= -1e-3, "min barrier {}", min_b);
    }
}
