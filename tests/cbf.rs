//! The CBF-QP safety filter (docs/SAFETY.md): it leaves the nominal command alone far from
//! obstacles, keeps the barrier non-negative within its stated assumptions, and says so when it
//! cannot (the fallback is counted).

mod common;

use proptest::prelude::*;
use quadnav::math::{Vec3, GRAVITY};
use quadnav::safety::FilterConfig;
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

/// The default filter with the gains `k0` (s⁻²) and `k1` (s⁻¹).
fn gains(k0: f64, k1: f64) -> FilterConfig {
    let mut cfg = FilterConfig::default();
    cfg.k0 = k0;
    cfg.k1 = k1;
    cfg
}

const HALF: Vec3 = Vec3::new(0.175, 0.15, 0.02);

/// What a point-mass flight behind the filter gave.
#[derive(Clone, Copy, Debug)]
struct PointFlight {
    /// Smallest true barrier value over the flight and every obstacle (m).
    min_barrier: f64,
    /// Control steps commanded by the fallback.
    fallbacks: usize,
    /// Time (s) of the first fallback step.
    first_fallback_t: f64,
    /// Time (s) at which the true barrier first went below −1 mm.
    first_dip_t: f64,
}

/// Flies a double integrator `r̈ = a` (the exact-model assumption of the guarantee) from
/// `start` at `v0`, the nominal command `nominal(r, ṙ)` filtered with `cfg` at 200 Hz
/// (zero-order hold, exact integration), sensing within 3 m, for `t_end` s.
fn fly_point_mass_with(
    cfg: &FilterConfig,
    world: &World,
    start: Vec3,
    v0: Vec3,
    nominal: impl Fn(Vec3, Vec3) -> Vec3,
    t_end: f64,
) -> PointFlight {
    let mut filter = SafetyFilter::new(cfg, limits(), HALF);
    let sensor = Sensor::new(Default::default(), 0);
    let (mut r, mut v) = (start, v0);
    let dt = 0.005;
    let mut prims: Vec<SensedPrimitive> = Vec::new();
    let mut out = PointFlight {
        min_barrier: f64::INFINITY,
        fallbacks: 0,
        first_fallback_t: f64::INFINITY,
        first_dip_t: f64::INFINITY,
    };
    let rho = filter.body_radius() + cfg.safety_distance_m;
    for k in 0..(t_end / dt) as usize {
        let t = k as f64 * dt;
        sensor.sense_primitives(world, r, t, 3.0, cfg.max_constraints, &mut prims);
        // True barrier over every primitive (not only the sensed ones).
        for ob in &world.obstacles {
            let b = ob.signed_distance(r, t).distance - rho;
            out.min_barrier = out.min_barrier.min(b);
            if b < -1e-3 {
                out.first_dip_t = out.first_dip_t.min(t);
            }
        }
        let state = FilterState {
            position: r,
            velocity: v,
            primitives: &prims,
            external_acceleration: Vec3::ZERO,
        };
        let (a, rep) = filter.filter(&state, nominal(r, v));
        if rep.fallback {
            out.fallbacks += 1;
            out.first_fallback_t = out.first_fallback_t.min(t);
        }
        r += v * dt + a * (0.5 * dt * dt);
        v += a * dt;
    }
    out
}

/// [`fly_point_mass_with`] with the default filter and a nominal law that flies at 1 m/s
/// towards `goal` (so that the speed stays within what the 3 m sensing range covers, an
/// assumption of the guarantee). Returns (smallest barrier value, fallback steps).
fn fly_point_mass(world: &World, start: Vec3, v0: Vec3, goal: Vec3, t_end: f64) -> (f64, usize) {
    let nominal = |r: Vec3, v: Vec3| ((goal - r).clamp_length_max(1.0) - v) * 2.5;
    let f = fly_point_mass_with(&FilterConfig::default(), world, start, v0, nominal, t_end);
    (f.min_barrier, f.fallbacks)
}

/// `f` over `items` in two threads (each half of the items in order), the results in order.
fn in_two_threads<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> Vec<R> + Sync) -> Vec<R> {
    std::thread::scope(|sc| {
        let handles: Vec<_> = items
            .chunks(items.len().div_ceil(2).max(1))
            .map(|chunk| sc.spawn(|| chunk.iter().flat_map(&f).collect::<Vec<R>>()))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    })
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
    let mut filter = SafetyFilter::new(&FilterConfig::default(), limits(), HALF);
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
    #![proptest_config(ProptestConfig::with_cases(common::proptest_cases(256)))]

    /// Forward invariance within the stated assumptions (exact double-integrator model, no
    /// latency, one convex obstacle moving at ≤ 1 m/s horizontally at constant velocity, vehicle
    /// speed ≤ 1 m/s when the obstacle comes into the 3 m sensing range, so the state enters
    /// the safe set `b ≥ 0, ḃ + p b ≥ 0`; nominal law flying the vehicle through the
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

// ---- feasibility: the polytope by direction, and the ground row --------------------------------

/// Unit directions of a Fibonacci lattice, uniform on the sphere.
fn lattice(count: usize) -> impl Iterator<Item = Vec3> {
    (0..count).map(move |i| {
        let z = 1.0 - (2 * i + 1) as f64 / count as f64;
        let phi = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let r = (1.0 - z * z).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    })
}

#[test]
fn the_weakest_direction_of_the_polytope_is_a_faces_normal_52_degrees_from_down() {
    // GIVEN the default actuation polytope (8 faces, 40°, T_max = 4 m g) and the row bound a
    // static primitive asks for at entry, λ1² (R − ρ − d_s) = 10.87 m/s²
    let f = SafetyFilter::new(&FilterConfig::default(), limits(), HALF);
    let kappa = 40f64.to_radians().tan() * (std::f64::consts::PI / 8.0).cos();
    let least = kappa * GRAVITY / (1.0 + kappa * kappa).sqrt();
    let need = 4.0 * (3.0 - f.body_radius() - 0.05);
    // WHEN its support is taken over 200 000 directions
    let (mut min, mut short, count) = (f64::INFINITY, 0, 200_000);
    for n in lattice(count) {
        let a = f.available_acceleration(n);
        min = min.min(a);
        short += usize::from(a < need);
    }
    // THEN the least is κ g / √(1 + κ²) = 6.01 m/s² (not the 9.71 straight down), attained
    // along a face's outward normal, 52.2° from straight down
    assert!((least - 6.0104).abs() < 1e-4, "{least}");
    assert!(
        min >= least - 1e-9 && min < least + 0.02,
        "{min} vs {least}"
    );
    let a = std::f64::consts::PI / 8.0;
    let face = Vec3::new(a.cos(), a.sin(), -kappa).normalize();
    assert!((f.available_acceleration(face) - least).abs() < 1e-9);
    assert!((face.dot(-Vec3::Z).acos().to_degrees() - 52.2).abs() < 0.05);
    assert!((f.available_acceleration(-Vec3::Z) - (GRAVITY - 0.1)).abs() < 1e-9);
    // and a quarter of the directions cannot give what an entry at the range asks for
    let share = short as f64 / count as f64;
    assert!((share - 0.246).abs() < 0.001, "{share}");
    // which docs/SAFETY.md states (its table is `cargo run --release --example cbf_limits
    // feasibility`)
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/SAFETY.md")).unwrap();
    for figure in [
        "| 6.01 m/s², 52.2° from straight down |",
        "| 24.6 % of 1000000 |",
        "| 1.50 m |",
        "| 5.4373 m/s |",
    ] {
        assert!(doc.contains(figure), "docs/SAFETY.md lacks {figure}");
    }
}

#[test]
fn the_ground_row_pinches_a_flat_obstacle_descending_from_straight_above() {
    // GIVEN a flat obstacle face straight above the vehicle (gradient −z) descending at w, the
    // barrier clearances b above and b_g to the ground, the vehicle moving vertically at ż
    let mut f = SafetyFilter::new(&FilterConfig::default(), limits(), HALF);
    let (k0, k1) = (4.0, 4.0);
    let reach = f.body_radius() + 0.05;
    for b in [0.3, 1.0, 2.0] {
        for b_g in [0.2, 0.8, 1.5] {
            for z_dot in [-0.5, 0.0, 0.5] {
                for factor in [0.9, 1.1] {
                    // the documented condition: feasible iff k1 w ≤ k0 (b + b_g)
                    let w = factor * k0 * (b + b_g) / k1;
                    let prims = [SensedPrimitive {
                        obstacle: 0,
                        part: 0,
                        distance: b + reach,
                        gradient: -Vec3::Z,
                        hessian: quadnav::math::Mat3::ZERO,
                        velocity: -Vec3::Z * w,
                        acceleration: Vec3::ZERO,
                        share: 1.0,
                        pair: None,
                    }];
                    let state = FilterState {
                        position: Vec3::new(0.0, 0.0, b_g + HALF.z),
                        velocity: Vec3::Z * z_dot,
                        primitives: &prims,
                        external_acceleration: Vec3::ZERO,
                    };
                    // WHEN filtered (the nominal command flies up into the obstacle)
                    let (_, rep) = f.filter(&state, Vec3::Z * 5.0);
                    // THEN infeasible exactly when the condition fails, whatever ż
                    let tag = format!("b {b}, b_g {b_g}, ż {z_dot}, w {w:.2}");
                    assert_eq!(rep.infeasible, factor > 1.0, "{tag}: {rep:?}");
                    assert_eq!(rep.fallback, factor > 1.0, "{tag}");
                }
            }
        }
    }
}

// ---- the gains: every accepted pair, from the worst entry ------------------------------------

/// A sphere (radius 1 m) entering the 3 m sensing range: its surface 3 m − 1 nm from the
/// vehicle at `p` in the direction −`n` (n the barrier's gradient, away from the sphere), the
/// vehicle closing at `speed` (m/s). Returns the world, the start and the velocity.
fn entering_sphere(p: Vec3, n: Vec3, speed: f64) -> (World, Vec3, Vec3) {
    let centre = p - n * (1.0 + 3.0 - 1e-9);
    let world = World::new(vec![Obstacle::new(
        "sphere",
        vec![Primitive::Sphere {
            center: centre,
            radius: 1.0,
        }],
        false,
        Motion::Static,
    )]);
    (world, p, -n * speed)
}

/// Gradient directions for the worst entries: the axes, the cube diagonals, and the outward
/// normals of the actuation pyramid's 8 faces (52° below the horizon), along which the
/// polytope gives the least acceleration (docs/SAFETY.md §2).
fn entry_directions() -> Vec<Vec3> {
    let mut dirs = vec![Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                dirs.push(Vec3::new(sx, sy, sz).normalize());
            }
        }
    }
    let kappa = 40f64.to_radians().tan() * (std::f64::consts::PI / 8.0).cos();
    for k in 0..8 {
        let a = (2 * k + 1) as f64 * std::f64::consts::PI / 8.0;
        dirs.push(Vec3::new(a.cos(), a.sin(), -kappa).normalize());
    }
    dirs
}

#[test]
fn gains_with_complex_poles_are_refused_naming_k1() {
    // GIVEN k0 = 16, k1 = 2: s² + 2 s + 16 has complex roots
    let refusal = |k0: f64, k1: f64| {
        quadnav::scene::load(
            "office",
            &[
                format!("control.cbf.k0={k0}"),
                format!("control.cbf.k1={k1}"),
            ],
        )
        .err()
        .map(|e| e.to_string())
    };
    // WHEN a scene sets them THEN it is refused, naming control.cbf.k1 and the least k1
    // allowed (2 √k0 = 8)
    let err = refusal(16.0, 2.0).expect("complex poles accepted");
    assert!(err.contains("control.cbf.k1"), "{err}");
    assert!(err.contains("k1 ≥ 8"), "{err}");
    // and the critical gains k1 = 2 √k0 are accepted, also where 2 √k0 rounds
    for k0 in [16.0, 2.0, 0.3] {
        let least = (2.0 * f64::sqrt(k0)).next_up();
        assert_eq!(refusal(k0, least), None, "k0 = {k0}, k1 = {least}");
    }
}

#[test]
fn with_complex_poles_the_barrier_overshoots_from_an_entry_the_fixed_pole_admits() {
    // GIVEN the refused gains k0 = 16, k1 = 2 in a filter built without validation, and an
    // entry that the condition with a fixed λ1 = 2 admits: b = 2.719 m, ḃ = −2 b (5.44 m/s)
    let cfg = gains(16.0, 2.0);
    let rho = Vec3::length(HALF) + cfg.safety_distance_m;
    let b0 = 3.0 - 1e-9 - rho;
    let (world, p, v) = entering_sphere(Vec3::new(0.0, 0.0, 100.0), Vec3::X, 2.0 * b0);
    // WHEN flown with the vehicle keeping its speed
    let f = fly_point_mass_with(&cfg, &world, p, v, |_, _| Vec3::ZERO, 6.0);
    // THEN the barrier goes below zero by more than half a metre (measured −0.80 m), and no
    // fallback says so: the rows are feasible all along, the guarantee's argument is what fails
    assert!(f.min_barrier < -0.5, "min barrier {}", f.min_barrier);
    assert_eq!(f.fallbacks, 0);
}

#[test]
fn every_accepted_gain_pair_keeps_the_barrier_or_flags_a_fallback_from_the_worst_entry() {
    // GIVEN gain pairs across the accepted range (k0 from 0.25 to 64 s⁻², k1 from the
    // critical 2 √k0 to 4 times it), each validated
    let mut pairs = Vec::new();
    for k0 in [0.25f64, 1.0, 4.0, 9.0, 25.0, 64.0] {
        for m in [1.0, 1.25, 2.0, 4.0] {
            let cfg = gains(k0, (2.0 * k0.sqrt()).next_up() * m);
            assert!(cfg.poles().is_some(), "k0 = {k0}, k1 = {}", cfg.k1);
            pairs.push(cfg);
        }
    }
    // and the worst entry for each: a static primitive entering the 3 m range head-on in 22
    // directions, at the largest closing speed the entry condition admits (ḃ = −λ1 b with λ1
    // the larger pole), the nominal command pushing on into it at 3 m/s²
    let rho = Vec3::length(HALF);
    let dirs = entry_directions();
    let results: Vec<(f64, f64, Vec3, PointFlight)> = in_two_threads(&pairs, |cfg| {
        let speed = cfg.entry_speed_mps(3.0, rho).unwrap() * (1.0 - 1e-9);
        dirs.iter()
            .map(|&n| {
                let (world, p, v) = entering_sphere(Vec3::new(0.0, 0.0, 100.0), n, speed);
                let f = fly_point_mass_with(cfg, &world, p, v, |_, _| -n * 3.0, 8.0);
                (cfg.k0, cfg.k1, n, f)
            })
            .collect()
    });
    // WHEN flown THEN the true barrier never goes below −1 mm unless the fallback was flagged
    // first
    let polytope = SafetyFilter::new(&FilterConfig::default(), limits(), HALF);
    let (mut flagged, mut clear) = (0, 0);
    for (k0, k1, n, f) in &results {
        let tag = format!("k0 = {k0}, k1 = {k1}, n = {n}");
        assert!(
            f.first_dip_t.is_infinite() || f.first_fallback_t <= f.first_dip_t,
            "{tag}: b = {} m without a fallback first ({f:?})",
            f.min_barrier
        );
        // and the fallback acts exactly where the entry asks for more than the polytope
        // gives along n: the row's bound at entry is λ1² b (docs/SAFETY.md §2)
        let cfg = gains(*k0, *k1);
        let (l1, _) = cfg.poles().unwrap();
        let need = l1 * l1 * (3.0 - 1e-9 - rho - cfg.safety_distance_m);
        let available = polytope.available_acceleration(*n);
        if available > 1.02 * need {
            assert_eq!(f.fallbacks, 0, "{tag}: {available} m/s² for {need}");
            assert!(f.min_barrier >= -1e-3, "{tag}: {f:?}");
            clear += 1;
        } else if available < 0.98 * need {
            assert!(f.fallbacks > 0, "{tag}: {available} m/s² for {need}");
        }
        flagged += usize::from(f.fallbacks > 0);
    }
    // and the sweep reaches both regimes (the default gains need 10.9 m/s² at entry: 23.3 to
    // 25.2 horizontally, only 6.0 in the polytope's weakest directions)
    assert!(
        clear > 50 && flagged > 50,
        "{clear} clear, {flagged} flagged"
    );
}

// ---- the filter in the closed loop -----------------------------------------------------------

use quadnav::control::{ControllerKind, ControllerSpec};
use quadnav::experiment::{prepare, Prepared};
use quadnav::scene;
use quadnav::sim::Summary;

const FILTERED: [&str; 5] = ["pd+cbf", "se3+cbf", "imp+cbf", "srf+cbf", "vrf+cbf"];

fn prepared(name: &str, seed: u64, extra: &[&str]) -> Prepared {
    let mut sets = vec![format!("planner.seed={seed}")];
    sets.extend(extra.iter().map(|s| s.to_string()));
    let s = scene::load(name, &sets).expect("scene loads");
    prepare(s).expect("scene plans")
}

/// Flies every filtered controller on `scene` for seeds 1..=20, two seeds at a time.
fn filtered_summaries(scene: &str, extra: &[&str]) -> Vec<Summary> {
    let seeds: Vec<u64> = (1..=20).collect();
    in_two_threads(&seeds, |&seed| {
        let p = prepared(scene, seed, extra);
        FILTERED
            .iter()
            .map(|c| p.fly(c.parse::<ControllerSpec>().unwrap()).summary)
            .collect()
    })
}

fn assert_clear(summaries: &[Summary], must_reach: bool) {
    for s in summaries {
        let tag = format!("{} {} seed {}", s.scene, s.controller, s.seed);
        assert_eq!(s.contacts, 0, "{tag}: min η_min {}", s.min_eta_min_m);
        assert!(s.min_eta_min_m > 0.0, "{tag}");
        assert_eq!(s.filter_fallback_steps, 0, "{tag}");
        assert!(s.min_barrier.is_some(), "{tag}: the filter ran");
        assert!(!s.diverged, "{tag}");
        if must_reach {
            assert!(s.reached_goal, "{tag}");
        }
    }
}

#[test]
fn filtered_controllers_never_touch_on_the_thesis_scenes_for_seeds_1_to_20() {
    // GIVEN the three thesis scenes (office doorways, the outdoor gust, the moving ball)
    // WHEN every +cbf controller flies them for seeds 1..=20
    // THEN no contact, no fallback, and the goal is reached.
    for name in ["office", "outdoor", "moving"] {
        assert_clear(&filtered_summaries(name, &[]), true);
    }
}

#[test]
fn the_failing_cases_touch_without_the_filter_and_stay_clear_with_it() {
    // GIVEN the unknown crate in an aisle, a ball crossing at 1 m/s, a ball head-on at 1 m/s
    for name in [
        "tests/data/aisle_crate.toml",
        "tests/data/ball_crossing.toml",
        "tests/data/ball_head_on.toml",
    ] {
        // WHEN vrf flies it THEN it is hit (the failure the filter addresses)
        let p = prepared(name, 1, &[]);
        let vrf = p.fly(ControllerKind::Vrf).summary;
        assert!(vrf.contacts > 0, "{name}: vrf touched in the issue's runs");
        // WHEN the filtered controllers fly it for seeds 1..=20 THEN no contact; the balls
        // pass and the goal is reached (the crate blocks the route: reaching needs --replan).
        let reach = !name.contains("crate");
        assert_clear(&filtered_summaries(name, &[]), reach);
    }
}

/// The head-on ball turned round: it comes from behind at 2 m/s and overtakes the vehicle
/// at t ≈ 5 s; `end_time` (s) is when it stops.
fn overtaking(end_time: &str) -> [String; 2] {
    [
        "obstacle.0.motion.velocity=[2,0,0]".to_string(),
        format!("obstacle.0.motion.end_time={end_time}"),
    ]
}

#[test]
fn a_vehicle_pushed_ahead_by_an_overtaking_ball_carries_its_reference_along() {
    // GIVEN a ball overtaking from behind at 2 m/s that stops at t = 6.5 s (x = 9 m), short
    // of the goal (x = 11 m); no replanning
    for ctrl in ["se3+cbf", "vrf+cbf"] {
        let sets = overtaking("6.5");
        let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
        let f = prepared("tests/data/ball_head_on.toml", 1, &sets)
            .fly(ctrl.parse::<ControllerSpec>().unwrap());
        // WHEN the filter pushes the vehicle ahead of its reference THEN the reference
        // follows it (the path time jumps to its projection onto the path): the tracking
        // error stays within e0 = 0.3 m (measured 0.300 m; a frozen reference left the
        // vehicle 3.9 m ahead of it, pulled back towards the parked ball, at the goal only
        // after 26 s), and the flight completes without contact, on time
        let s = &f.summary;
        assert_eq!(s.outcome.name(), "completed", "{ctrl}");
        assert_eq!(s.contacts, 0, "{ctrl}");
        assert!(s.filter_active_s > 0.5, "{ctrl}: the ball must push");
        assert!(
            s.max_tracking_error_m < 0.35,
            "{ctrl}: {}",
            s.max_tracking_error_m
        );
        assert!(s.time_to_goal_s.is_some_and(|t| t < 9.0), "{ctrl}: {s:?}");
    }
}

#[test]
fn a_ball_that_pushes_the_vehicle_out_of_the_workspace_is_left_workspace_not_diverged() {
    // GIVEN the overtaking ball flying on to x = 14 m, beyond the goal and the bounds (x ≤
    // 12 m), no replanning
    let sets = overtaking("9.0");
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    let f = prepared("tests/data/ball_head_on.toml", 1, &sets)
        .fly("se3+cbf".parse::<ControllerSpec>().unwrap());
    // WHEN flown THEN no contact; the reference follows the vehicle to the goal (the error
    // within 0.35 m up to t = 7 s, when the reference reaches the goal), and the flight says
    // the vehicle left the workspace (measured at t ≈ 7.9 s) instead of calling it diverged
    let s = &f.summary;
    assert_eq!(s.contacts, 0);
    assert_eq!(s.outcome.name(), "left_workspace");
    assert!(
        s.left_workspace_s.is_some_and(|t| t > 7.0 && t < 9.5),
        "{s:?}"
    );
    let pushed = f
        .log
        .iter()
        .filter(|r| r.t < 7.0)
        .map(|r| r.tracking_error)
        .fold(0.0, f64::max);
    assert!(pushed < 0.35, "tracking error {pushed} while pushed");
    // AND with replanning the vehicle steps aside and completes (measured: goal at 9.9 s)
    let sets = [
        "obstacle.0.motion.velocity=[2,0,0]",
        "obstacle.0.motion.end_time=9.0",
        "replan.enabled=true",
    ];
    let f = prepared("tests/data/ball_head_on.toml", 1, &sets)
        .fly("se3+cbf".parse::<ControllerSpec>().unwrap());
    assert_eq!(f.summary.outcome.name(), "completed", "{:?}", f.summary);
    assert!(f.summary.replans >= 1);
}

#[test]
fn the_governor_keeps_a_held_back_vehicle_from_winding_up() {
    // GIVEN the unknown crate on the route, no replanning
    let p = prepared("tests/data/aisle_crate.toml", 1, &[]);
    let with = p.fly("vrf+cbf".parse::<ControllerSpec>().unwrap());
    let without = {
        let p = prepared(
            "tests/data/aisle_crate.toml",
            1,
            &["control.cbf.governor=false"],
        );
        p.fly("vrf+cbf".parse::<ControllerSpec>().unwrap())
    };
    // WHEN the vehicle is held in front of the crate, to the end of the flight: the planned
    // 10 s, the 30 s the reference may be late, the 5 s settle time
    let end = with.log.last().unwrap().t;
    assert!(end >= 44.9, "the flight ends at {end} s");
    // THEN with the governor the tracking error stays within e0 + E + v τ = 1.1 m
    // (v = 1 m/s) while the filter holds it, through the delay cap and past it (measured
    // 0.80 m; the cap used to release the reference, 5.8 m at t = 40 s); without it the
    // spring stretches over 4 m.
    let max_with = with
        .log
        .iter()
        .filter(|r| r.t > 2.0)
        .map(|r| r.tracking_error)
        .fold(0.0, f64::max);
    assert!(max_with < 0.85, "governed tracking error {max_with}");
    assert!(without.summary.max_tracking_error_m > 4.0);
    assert_eq!(with.summary.contacts, 0);
    assert_eq!(without.summary.contacts, 0);
}

#[test]
fn far_from_obstacles_a_filtered_flight_is_the_nominal_flight() {
    // GIVEN a scene whose only obstacle is far from the route, flown above the ground
    let text = r#"
name = "open"
start = [1.0, 1.0, 1.5]
goal = [9.0, 1.0, 1.5]
duration = 8.0
[bounds]
min = [0.0, 0.0, 0.0]
max = [10.0, 10.0, 4.0]
[[obstacle]]
shape = "sphere"
center = [5.0, 8.0, 1.5]
radius = 0.5
"#;
    let p = prepare(scene::parse(text, "open.toml", &[]).unwrap()).unwrap();
    for kind in ControllerKind::ALL {
        let plain = p.fly(kind);
        let filtered = p.fly(ControllerSpec { kind, cbf: true });
        // WHEN flown with and without the filter THEN the trajectories are bit-identical
        // and the filter never acted.
        assert_eq!(plain.log.len(), filtered.log.len());
        for (a, b) in plain.log.iter().zip(&filtered.log) {
            assert_eq!(a.position, b.position, "{kind} at t = {}", a.t);
            assert_eq!(a.thrust, b.thrust);
            assert!(!b.cbf_active);
        }
        assert_eq!(filtered.summary.filter_active_s, 0.0);
        assert!(filtered.summary.min_barrier.is_some());
    }
}

#[test]
fn a_filter_parameter_out_of_range_names_the_field() {
    let err = scene::load("office", &["control.cbf.k0=-1".to_string()])
        .unwrap_err()
        .to_string();
    assert!(err.contains("control.cbf.k0"), "{err}");
    let err = scene::load("office", &["control.cbf.polytope_faces=2".to_string()])
        .unwrap_err()
        .to_string();
    assert!(err.contains("control.cbf.polytope_faces"), "{err}");
    let err = scene::load("office", &["sensing.latency_s=-0.1".to_string()])
        .unwrap_err()
        .to_string();
    assert!(err.contains("sensing.latency_s"), "{err}");
    let err = "vrf+qp".parse::<ControllerSpec>().unwrap_err().to_string();
    assert!(err.contains("+cbf"), "{err}");
}

#[test]
fn latency_costs_the_intruder_speed_times_the_latency_and_compensation_restores_it() {
    // GIVEN the head-on ball at 2 m/s and obstacle data 0.1 s old
    let sets = [
        "obstacle.0.motion.velocity=[-2.0, 0.0, 0.0]",
        "obstacle.0.motion.start_time=3.0",
        "sensing.latency_s=0.1",
    ];
    let fly = |extra: Option<&str>| {
        let mut s: Vec<&str> = sets.to_vec();
        s.extend(extra);
        prepared("tests/data/ball_head_on.toml", 1, &s)
            .fly("vrf+cbf".parse::<ControllerSpec>().unwrap())
            .summary
    };
    let exact = {
        let p = prepared("tests/data/ball_head_on.toml", 1, &sets[..2]);
        p.fly("vrf+cbf".parse::<ControllerSpec>().unwrap()).summary
    };
    // WHEN the filter uses the stale data THEN the clearance shrinks by w·L = 0.2 m: a contact
    let late = fly(None);
    assert!(late.contacts > 0);
    assert!((exact.min_eta_min_m - late.min_eta_min_m - 0.2).abs() < 0.02);
    // WHEN it predicts the ball forward by the known latency THEN the clearance is restored
    let compensated = fly(Some("control.cbf.latency_compensation_s=0.1"));
    assert_eq!(compensated.contacts, 0);
    assert!((compensated.min_eta_min_m - exact.min_eta_min_m).abs() < 0.01);
}
