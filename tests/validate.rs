//! One validation for every scene: scenes from files, overrides and code are refused with the
//! field named when a value is outside its physical range or the run would be too long; every
//! scene that passes flies without panicking; every scene writes itself as TOML and reads back
//! equal.

mod common;

use proptest::prelude::*;
use quadnav::control::ControllerKind;
use quadnav::experiment::{prepare, PrepareError};
use quadnav::math::Vec3;
use quadnav::planning::{Bounds, PlanError};
use quadnav::scene::{self, Limits, Scene, SceneError};
use quadnav::sim::{Disturbance, FlightOptions, Outcome};
use quadnav::world::{Motion, Obstacle, Primitive};
use rand::{RngExt, SeedableRng};

/// The (file, field, message) of a refused built-in scene with overrides.
fn refused(name: &str, sets: &[&str]) -> (String, String, String) {
    match scene::load(name, sets) {
        Err(SceneError::Invalid {
            file,
            field,
            message,
        }) => (file, field, message),
        Err(e) => panic!("{sets:?}: unexpected error kind: {e}"),
        Ok(_) => panic!("{sets:?}: accepted"),
    }
}

fn field_of(e: SceneError) -> String {
    match e {
        SceneError::Invalid { field, .. } => field,
        other => panic!("not a field error: {other}"),
    }
}

fn bounds() -> Bounds {
    Bounds::new(Vec3::ZERO, Vec3::new(10.0, 6.0, 3.0)).unwrap()
}

fn builder() -> scene::SceneBuilder {
    Scene::builder(
        bounds(),
        Vec3::new(1.0, 3.0, 1.0),
        Vec3::new(9.0, 3.0, 1.0),
        8.0,
    )
}

fn sphere(center: Vec3, radius: f64) -> Obstacle {
    Obstacle::new(
        "ball",
        vec![Primitive::Sphere { center, radius }],
        true,
        Motion::Static,
    )
}

#[test]
fn scenes_built_in_code_are_refused_with_the_loaders_field_names() {
    // GIVEN the invalid scenes a user could build in code before validation existed
    let c = Vec3::new(5.0, 1.0, 1.0);
    let mut low_mv = quadnav::control::ControlConfig::default();
    low_mv.impedance.virtual_mass = 0.3; // below the 0.5 kg vehicle
    let rate = |physics, control| {
        let mut s = quadnav::sim::SimConfig::default();
        s.physics_rate_hz = physics;
        s.control_rate_hz = control;
        s
    };
    let mut bad_motion = sphere(c, 0.3);
    bad_motion.motion = Motion::Waypoints {
        times: vec![0.0, 1.0],
        offsets: vec![Vec3::ZERO],
    };
    let cases: Vec<(Scene, &str)> = vec![
        (
            builder().obstacle(sphere(c, -0.5)).build_unchecked(),
            "obstacle[0].radius",
        ),
        (
            builder()
                .obstacle(Obstacle::new("empty", vec![], true, Motion::Static))
                .build_unchecked(),
            "obstacle[0].parts",
        ),
        (
            builder().control(low_mv).build_unchecked(),
            "control.impedance.virtual_mass",
        ),
        (
            builder().sim(rate(1000.0, 300.0)).build_unchecked(),
            "sim.control_rate_hz",
        ),
        (
            builder().sim(rate(1000.0, 0.0)).build_unchecked(),
            "sim.control_rate_hz",
        ),
        (
            builder().obstacle(bad_motion).build_unchecked(),
            "obstacle[0].motion.offsets",
        ),
        (builder().seed(u64::MAX).build_unchecked(), "planner.seed"),
    ];
    for (scene, field) in cases {
        // WHEN validated, THEN the field is named
        let e = scene.validate().expect_err(field);
        assert_eq!(field_of(e), field);
        // and prepare refuses it instead of panicking in the loop
        assert!(matches!(
            prepare(scene.clone()),
            Err(PrepareError::Invalid(_))
        ));
    }
}

#[test]
fn checked_constructors_refuse_what_validate_refuses() {
    let c = Vec3::new(5.0, 1.0, 1.0);
    let f = |r: Result<Obstacle, SceneError>| field_of(r.unwrap_err());
    assert_eq!(f(Obstacle::sphere("s", c, -0.5)), "obstacle.radius");
    assert_eq!(f(Obstacle::cylinder("c", c, 0.2, 1e155)), "obstacle.height");
    assert_eq!(
        f(Obstacle::cuboid("b", c, Vec3::new(1.0, 0.0, 1.0), 0.0)),
        "obstacle.size"
    );
    assert_eq!(f(Obstacle::compound("k", vec![])), "obstacle.parts");
    let e = Motion::waypoints(vec![0.0, 1.0], vec![Vec3::ZERO]).unwrap_err();
    assert_eq!(field_of(e), "motion.offsets");
    let e = Motion::linear(2.0, 1.0, Vec3::X).unwrap_err();
    assert_eq!(field_of(e), "motion.end_time");
    let e = Motion::crossing(5.0, Vec3::splat(9.2e18), 1.0, 9.0, Vec3::ZERO).unwrap_err();
    assert_eq!(field_of(e), "motion.velocity");
    // A period of 0 (or below the shortest, 0.01 s) is refused naming the period; a valid
    // periodic motion keeps its values, moves its obstacle by A sin(2πt/P + φ) and attaches.
    for period in [0.0, 0.009, -4.0, f64::NAN] {
        let e = Motion::periodic(Vec3::X, period, 0.0).unwrap_err();
        assert_eq!(field_of(e), "motion.period", "period {period}");
    }
    let m = Motion::periodic(Vec3::X, 4.0, 30.0).unwrap();
    assert_eq!(
        m,
        Motion::Periodic {
            amplitude: Vec3::X,
            period: 4.0,
            phase: 30f64.to_radians(),
        }
    );
    // At t = P/6 the phase is 60° + 30° = 90°: the full amplitude.
    assert!((m.displacement(4.0 / 6.0) - Vec3::X).length() < 1e-12);
    let moving = Obstacle::sphere("s", c, 0.5).unwrap().moving(m.clone());
    assert_eq!(moving.unwrap().motion, m);
    // 1 m at a period of 0.05 s is 126 m/s, above the 100 m/s an obstacle may move.
    let e = Motion::periodic(Vec3::X, 0.05, 0.0).unwrap_err();
    assert_eq!(field_of(e), "motion.period");
}

#[test]
fn the_fuzzed_crash_and_hang_classes_are_refused_at_load_naming_the_field() {
    // GIVEN the inputs that panicked, aborted, hung or flew nonsense before (classes 1–4; the
    // library counterpart of tests/regressions.rs, which runs them through the CLI)
    let cases: &[(&str, &[&str], &str)] = &[
        // 1. parry's EPA panicked for sizes >= ~1e155
        (
            "office",
            &["obstacle.10.height=1e155"],
            "obstacle[10].height",
        ),
        (
            "office",
            &["obstacle.9.size=[1e155, 1.0, 1.0]"],
            "obstacle[9].size",
        ),
        (
            "office",
            &["obstacle.8.parts.4.size=[0.05, 0.05, 1e308]"],
            "obstacle[8].parts[4].size",
        ),
        (
            "office",
            &["vehicle.body_size=[1e155, 0.3, 0.04]"],
            "vehicle.body_size",
        ),
        // 2. allocation aborts
        ("office", &["duration=1e5"], "duration"),
        ("office", &["sim.settle_time_s=5e6"], "sim.settle_time_s"),
        // 3. unbounded runs
        ("office", &["duration=1e308"], "duration"),
        (
            "office",
            &["sim.physics_rate_hz=1e308", "sim.control_rate_hz=1e308"],
            "sim.physics_rate_hz",
        ),
        (
            "office",
            &["planner.resolution=1e-300"],
            "planner.resolution",
        ),
        (
            "office",
            &["sim.physics_rate_hz=1e9"],
            "sim.physics_rate_hz",
        ),
        (
            "office",
            &["planner.max_iterations=1000000000"],
            "planner.max_iterations",
        ),
        ("office", &["duration=1e4"], "duration"),
        // 4. nonsense flown with exit 0
        ("office", &["vehicle.mass=1e-300"], "vehicle.mass"),
        (
            "office",
            &["vehicle.inertia=[1e-300, 1e-3, 1e-3]"],
            "vehicle.inertia",
        ),
        (
            "office",
            &["vehicle.inertia=[1e308, 1e-3, 1e-3]"],
            "vehicle.inertia",
        ),
        (
            "office",
            &["vehicle.body_size=[100, 0.3, 0.04]"],
            "vehicle.body_size",
        ),
        ("office", &["control.vrf.k_r=1e308"], "control.vrf.k_r"),
        (
            "office",
            &["sim.physics_rate_hz=1e-3", "sim.control_rate_hz=1e-3"],
            "sim.physics_rate_hz",
        ),
        ("office", &["duration=5e-324"], "duration"),
        (
            "moving",
            &["obstacle.0.motion.velocity=[9.2e18, 0, 0]"],
            "obstacle[0].motion.velocity",
        ),
        ("moving", &["control.vrf.k_m=9.2e18"], "control.vrf.k_m"),
    ];
    for (name, sets, field) in cases {
        // WHEN loaded, THEN refused with the field and the override named
        let (file, f, message) = refused(name, sets);
        assert_eq!(&f, field, "{sets:?}: {message}");
        assert!(file.starts_with("--set "), "{sets:?}: blamed {file}");
        assert!(!message.contains("inf"), "{sets:?}: {message}");
    }
}

#[test]
fn the_old_epa_panic_case_built_in_code_is_refused_and_the_largest_accepted_size_flies() {
    // GIVEN a pillar of height 1e155 m (parry's EPA panicked on it) and one of 1e4 m
    let tall = |h: f64| {
        builder()
            .obstacle(Obstacle::new(
                "pillar",
                vec![Primitive::Cylinder {
                    center: Vec3::new(5.0, 5.0, 0.0),
                    radius: 0.3,
                    half_height: h / 2.0,
                }],
                true,
                Motion::Static,
            ))
            .build()
    };
    // THEN the first is refused by name and the second plans and flies
    assert_eq!(field_of(tall(1e155).unwrap_err()), "obstacle[0].height");
    let p = prepare(tall(scene::validate::limits::SIZE_MAX_M).unwrap()).unwrap();
    let s = p.fly_summary(ControllerKind::Vrf);
    assert!(s.min_eta_min_m.is_finite());
}

#[test]
fn scene_side_messages_name_what_is_wrong() {
    // start == goal is named against the goal
    let (_, f, m) = refused(
        "office",
        &["goal=[1.0, 1.0, 0.02]", "start=[1.0, 1.0, 0.02]"],
    );
    assert_eq!(f, "goal", "{m}");
    assert!(m.contains("start"), "{m}");
    // a start inside an obstacle names the obstacle
    let (_, f, m) = refused("office", &["start=[0.05, 3.0, 1.0]"]);
    assert_eq!(f, "start");
    assert!(m.contains("inside obstacle `wall-west`"), "{m}");
    // mass 1e308 is a range error, not "m g = inf"
    let (_, f, m) = refused("office", &["vehicle.mass=1e308"]);
    assert_eq!(f, "vehicle.mass");
    assert!(m.contains("[0.001, 1000] kg") && !m.contains("inf"), "{m}");
    // a 300-character name
    let long = format!("name=\"{}\"", "a".repeat(300));
    let (_, f, m) = refused("office", &[long.as_str()]);
    assert_eq!(f, "name");
    assert!(m.contains("64"), "{m}");
    // a hole centre that puts a fitting hole outside the face is reported against hole_center
    let (_, f, _) = refused("office", &["obstacle.4.hole_center=[5.0, -0.25]"]);
    assert_eq!(f, "obstacle[4].hole_center");
    let (_, f, _) = refused("office", &["obstacle.4.hole_size=[50.0, 2.1]"]);
    assert_eq!(f, "obstacle[4].hole_size");
    // η0 beyond the sensing range would be truncated silently
    let (_, f, m) = refused("office", &["control.vrf.eta0=4.0"]);
    assert_eq!(f, "control.vrf.eta0");
    assert!(m.contains("sensing_range"), "{m}");
    // an override's problem names the override, a file's problem the file
    let (file, ..) = refused("office", &["vehicle.mass=\"heavy\""]);
    assert_eq!(file, "--set vehicle.mass=\"heavy\"");
    let (file, ..) = refused("office", &["bogus"]);
    assert_eq!(file, "--set bogus");
}

#[test]
fn a_goal_the_loader_accepts_is_a_goal_the_planner_reaches() {
    // GIVEN a post and a goal exactly `margin` from it (the loader used to accept it and the
    // planner then failed every seed)
    let post = Obstacle::cylinder("post", Vec3::new(5.0, 3.0, 1.5), 0.3, 3.0).unwrap();
    let margin = quadnav::planning::PlannerConfig::default().margin;
    let res = quadnav::planning::PlannerConfig::default().resolution;
    let goal_at = |d: f64| {
        builder()
            .obstacle(post.clone())
            .build_unchecked()
            .with_goal(Vec3::new(5.0 + 0.3 + d, 3.0, 1.0))
    };
    // WHEN validated, THEN exactly `margin` is refused naming the goal and the post
    let e = goal_at(margin).validate().unwrap_err().to_string();
    assert!(e.contains("`goal`") && e.contains("post"), "{e}");
    // and the nearest accepted goal plans for every seed tried
    for seed in 1..=5 {
        let mut s = goal_at(margin + res + 1e-9);
        s.planner.seed = seed;
        s.validate().expect("accepted");
        assert!(prepare(s).is_ok(), "seed {seed}");
    }
}

trait WithGoal {
    fn with_goal(self, g: Vec3) -> Self;
}
impl WithGoal for Scene {
    fn with_goal(mut self, g: Vec3) -> Self {
        self.goal = g;
        self
    }
}

#[test]
fn the_budget_refuses_long_runs_unless_allowed() {
    // GIVEN a 10 000 s office flight: 10⁷ physics steps and 2·10⁶ log rows
    let (_, f, m) = refused("office", &["duration=1e4"]);
    assert_eq!(f, "duration");
    assert!(m.contains("--allow-long"), "{m}");
    let s = scene::load_with("office", ["duration=1e4"], Limits::LONG).expect("allowed");
    let b = s.budget();
    assert_eq!(b.physics_steps, (1e4 + s.sim.settle_time_s) * 1000.0);
    assert!(b.physics_steps > Limits::DEFAULT.physics_steps);
    // and even allowed, the ceiling holds
    let e = scene::load_with(
        "office",
        ["duration=1e5", "sim.physics_rate_hz=1e5"],
        Limits::LONG,
    )
    .unwrap_err();
    assert_eq!(field_of(e), "duration");
    // the planner budget names max_iterations
    let (_, f, _) = refused("office", &["planner.max_iterations=5000000"]);
    assert_eq!(f, "planner.max_iterations");
}

#[test]
fn check_lists_every_problem_not_only_the_first() {
    // GIVEN a scene file with three independent problems
    let text = scene::builtin_text("office").unwrap().to_string();
    let errors = scene::check(
        &text,
        "office.toml",
        [
            "vehicle.mass=-1",
            "sim.goal_tolerance_m=0",
            "obstacle.9.radius=1",
        ],
    );
    let fields: Vec<String> = errors.into_iter().map(field_of).collect();
    // THEN each one is listed: the obstacle that cannot be built does not hide the range
    // problems of the rest
    assert_eq!(
        fields,
        vec!["obstacle[9].radius", "sim.goal_tolerance_m", "vehicle.mass"]
    );
    let errors = scene::check(
        &text,
        "office.toml",
        [
            "vehicle.mass=-1",
            "sim.goal_tolerance_m=0",
            "control.vrf.k_r=0",
        ],
    );
    let fields: Vec<String> = errors.into_iter().map(field_of).collect();
    assert_eq!(
        fields,
        vec!["sim.goal_tolerance_m", "vehicle.mass", "control.vrf.k_r"]
    );
    assert!(scene::check(&text, "office.toml", []).is_empty());
    let _cwd = CWD.lock().unwrap_or_else(|e| e.into_inner());
    assert!(scene::check_source("office", []).is_empty());
}

/// Held by the tests that resolve a bare scene name against the working folder, which
/// `a_file_named_like_a_built_in_is_not_silently_ignored` changes for a moment.
static CWD: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn a_file_named_like_a_built_in_is_not_silently_ignored() {
    // GIVEN a folder holding a file called `office` (a copy of the outdoor scene)
    let dir = std::env::temp_dir().join(format!("quadnav-ambiguous-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("office"), scene::builtin_text("outdoor").unwrap()).unwrap();
    let _cwd = CWD.lock().unwrap_or_else(|e| e.into_inner());
    let here = std::env::current_dir().unwrap();
    // WHEN the bare name is used from that folder, THEN it is refused as ambiguous; a path
    // with a slash is the file
    std::env::set_current_dir(&dir).unwrap();
    let bare = scene::load("office", []);
    let path = scene::load("./office", []);
    std::env::set_current_dir(here).unwrap();
    assert!(matches!(bare, Err(SceneError::Ambiguous(_))), "{bare:?}");
    assert_eq!(path.unwrap().name, "outdoor");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn every_built_in_scene_round_trips_through_to_toml() {
    for (name, _) in scene::BUILTIN {
        let s = Scene::builtin(name).unwrap();
        let text = s.to_toml().unwrap();
        let back = scene::parse(&text, "round-trip.toml", []).unwrap();
        assert_eq!(back, s, "{name}");
    }
}

#[test]
fn a_scene_built_in_code_writes_a_scene_toml_that_flies_again() {
    // GIVEN a scene built in code, prepared and flown, written as a comparison
    let ball = Obstacle::sphere("ball", Vec3::new(5.0, 3.5, 1.0), 0.5)
        .unwrap()
        .moving(Motion::linear(1.0, 3.0, Vec3::new(0.0, -0.3, 0.0)).unwrap())
        .unwrap();
    let s = builder().name("coded").obstacle(ball).build().unwrap();
    let p = prepare(s.clone()).unwrap();
    let f = p.fly(ControllerKind::Vrf);
    let dir = std::env::temp_dir().join(format!("quadnav-coded-{}", std::process::id()));
    let folder = quadnav::output::write_comparison(&dir, &p, std::slice::from_ref(&f)).unwrap();
    // WHEN its scene.toml is loaded and flown again
    let again = scene::load(folder.join("scene.toml").to_str().unwrap(), []).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    // THEN it is the same scene and the same flight
    assert_eq!(again, s);
    assert_eq!(
        prepare(again).unwrap().fly(ControllerKind::Vrf).summary,
        f.summary
    );
}

type Rng = rand_chacha::ChaCha8Rng;

/// `x`, or now and then its negative, zero, a huge multiple or NaN.
fn wild(r: &mut Rng, x: f64) -> f64 {
    match r.random_range(0..160) {
        0 => -x,
        1 => 0.0,
        2 => x * 1e155,
        3 => f64::NAN,
        4 => x * 1e4,
        _ => x,
    }
}

/// [`wild`] of a uniform value in `[lo, hi)`.
fn wr(r: &mut Rng, lo: f64, hi: f64) -> f64 {
    let x = r.random_range(lo..hi);
    wild(r, x)
}

/// A random scene built in code: mostly plausible values, now and then an extreme or invalid
/// one (negative, zero, huge, NaN), as a generator or a careless user would produce.
fn random_scene(seed: u64) -> Scene {
    let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let size = Vec3::new(
        r.random_range(4.0..30.0),
        r.random_range(4.0..30.0),
        r.random_range(2.0..8.0),
    );
    let b = Bounds::new(Vec3::ZERO, size).unwrap();
    let p = |r: &mut rand_chacha::ChaCha8Rng| {
        Vec3::new(
            r.random_range(0.0..size.x),
            r.random_range(0.0..size.y),
            r.random_range(0.0..size.z),
        )
    };
    let start = p(&mut r);
    let goal = p(&mut r);
    let duration = wr(&mut r, 1.0, 4.0);
    let mut builder = Scene::builder(b, start, goal, duration)
        .name(format!("random-{seed}"))
        .seed(r.random_range(0..1000))
        .yaw_deg(r.random_range(-180.0..180.0));
    let mut sim = quadnav::sim::SimConfig::default();
    sim.settle_time_s = 0.5;
    sim.physics_rate_hz = wild(&mut r, 500.0);
    sim.control_rate_hz = wild(&mut r, 100.0);
    sim.sensing_range_m = wild(&mut r, 3.0);
    let mass = wild(&mut r, 0.5);
    let body_x = wild(&mut r, 0.35);
    let ixx = wild(&mut r, 1.8e-3);
    let vehicle = quadnav::vehicle::VehicleParams {
        mass,
        body_size: Vec3::new(body_x, 0.3, 0.04),
        inertia: Vec3::new(ixx, 1.8e-3, 3.3e-3),
        ..Default::default()
    };
    let mut control = quadnav::control::ControlConfig::default();
    control.vrf.k_r = wild(&mut r, 6.0);
    control.vrf.eta0 = wild(&mut r, 1.0);
    control.impedance.virtual_mass = wild(&mut r, 1.0);
    let mut planner = quadnav::planning::PlannerConfig {
        max_iterations: 3000,
        ..Default::default()
    };
    planner.resolution = wild(&mut r, 0.05);
    planner.seed = r.random_range(0..1000);
    builder = builder
        .sim(sim)
        .vehicle(vehicle)
        .control(control)
        .planner(planner);
    for i in 0..r.random_range(0..6) {
        let c = p(&mut r);
        let prim = match r.random_range(0..3) {
            0 => Primitive::Sphere {
                center: c,
                radius: wr(&mut r, 0.1, 1.5),
            },
            1 => Primitive::Cylinder {
                center: c,
                radius: wr(&mut r, 0.1, 1.0),
                half_height: wr(&mut r, 0.2, 3.0),
            },
            _ => Primitive::Cuboid {
                center: c,
                half: Vec3::new(
                    wr(&mut r, 0.05, 2.0),
                    r.random_range(0.05..2.0),
                    r.random_range(0.05..2.0),
                ),
                // Angles as scenes give them, in degrees (they round-trip exactly).
                yaw: r.random_range(-180.0..180.0_f64).to_radians(),
            },
        };
        let motion = match r.random_range(0..5) {
            0 => Motion::Linear {
                start_time: 0.5,
                end_time: wild(&mut r, 2.0),
                velocity: Vec3::new(wild(&mut r, 0.5), 0.0, 0.0),
            },
            1 => Motion::Waypoints {
                times: vec![0.0, 1.0, wild(&mut r, 2.0)],
                offsets: (0..if r.random_range(0..10) == 0 { 2 } else { 3 })
                    .map(|k| Vec3::new(k as f64 * 0.3, 0.0, 0.0))
                    .collect(),
            },
            2 => Motion::Periodic {
                amplitude: Vec3::new(0.0, wild(&mut r, 0.5), 0.0),
                period: wild(&mut r, 3.0),
                phase: 17.0_f64.to_radians(),
            },
            3 => Motion::Crossing {
                at_time: 1.0,
                velocity: Vec3::new(0.0, wild(&mut r, -1.0), 0.0),
                start_time: 0.0,
                end_time: 3.0,
                offset: Vec3::new(0.2, 0.0, 0.0),
                anchor: Vec3::ZERO,
            },
            _ => Motion::Static,
        };
        let known = r.random_range(0..3) > 0;
        builder = builder.obstacle(Obstacle::new(format!("ob-{i}"), vec![prim], known, motion));
    }
    if r.random_range(0..3) == 0 {
        let end = wild(&mut r, 1.5);
        builder = builder.disturbance(Disturbance::step(
            0.5,
            end,
            Vec3::new(wild(&mut r, 1.0), 0.0, 0.0),
        ));
    }
    builder.build_unchecked()
}

/// What became of a random scene built in code.
#[derive(Debug, PartialEq)]
enum Fate {
    /// Refused by validation, naming this field.
    Invalid(String),
    /// Valid, but RRT-Connect found no path within its iterations or time.
    NoPath,
    /// Valid, planned and flown by se3 and vrf.
    Flown,
}

/// Validates, round-trips, plans and flies `random_scene(seed)`, checking on the way what a
/// scene that passes validation promises: a TOML form that reads back equal, a plan or an
/// honest planning failure (never a refusal that validation should have made), and flights
/// with finite figures whose outcome follows from them.
fn fate_of_random_scene(seed: u64) -> Result<Fate, String> {
    let s = random_scene(seed);
    if let Err(e) = s.validate() {
        let field = field_of(e);
        return if field.is_empty() {
            Err("a validation error names no field".into())
        } else {
            Ok(Fate::Invalid(field))
        };
    }
    let text = s.to_toml().map_err(|e| format!("no TOML form: {e}"))?;
    let back = scene::parse(&text, "random.toml", []).map_err(|e| format!("reads back: {e}"))?;
    if back != s {
        return Err("the TOML form reads back as another scene".into());
    }
    let p = match prepare(s.clone()) {
        Ok(p) => p,
        Err(PrepareError::Plan {
            source: PlanError::NoPath { .. } | PlanError::TimeLimit { .. },
            ..
        }) => return Ok(Fate::NoPath),
        Err(e) => return Err(format!("valid, yet prepare refused it: {e}")),
    };
    let flight_s = s.duration + s.sim.settle_time_s;
    for kind in [ControllerKind::Se3, ControllerKind::Vrf] {
        let f = p
            .fly_with_options(kind, &FlightOptions::summary_only())
            .summary;
        let figures = [
            f.rms_tracking_error_m,
            f.max_tracking_error_m,
            f.peak_thrust_n,
            f.control_effort,
            f.final_goal_distance_m,
            f.flight_time_s,
        ];
        if figures.iter().any(|x| !x.is_finite() || *x < 0.0) {
            return Err(format!("{kind:?}: a figure is not finite and ≥ 0: {f:?}"));
        }
        let step = 1.0 / s.sim.control_rate_hz;
        // A diverged flight is `diverged`, or `blocked` (held back without contact while its
        // reference ran away), or `left_workspace` (README, "Summary figures").
        if (f.outcome == Outcome::Diverged && !f.diverged)
            || f.diverged != f.divergence_reason.is_some()
        {
            return Err(format!("{kind:?}: divergence and outcome disagree: {f:?}"));
        }
        if !f.diverged && (f.flight_time_s - flight_s).abs() > step {
            return Err(format!(
                "{kind:?}: flew {} s of {flight_s} s without diverging",
                f.flight_time_s
            ));
        }
        let reached = !f.diverged && f.final_goal_distance_m <= s.sim.goal_tolerance_m;
        // (no filter flies these, so none is `blocked`)
        let outcome = match (
            f.diverged,
            f.left_workspace_s.is_some(),
            reached,
            f.contacts + f.ground_contacts > 0,
        ) {
            (true, _, _, _) => Outcome::Diverged,
            (false, true, _, _) => Outcome::LeftWorkspace,
            (false, false, false, _) => Outcome::GoalNotReached,
            (false, false, true, true) => Outcome::CompletedWithContacts,
            (false, false, true, false) => Outcome::Completed,
        };
        if f.left_workspace_s.is_some() != (f.max_workspace_excess_m > s.sim.workspace_tolerance_m)
        {
            return Err(format!(
                "{kind:?}: left the workspace at {:?} s, {} m out",
                f.left_workspace_s, f.max_workspace_excess_m
            ));
        }
        if f.reached_goal != reached || f.outcome != outcome {
            return Err(format!(
                "{kind:?}: outcome {:?}, expected {outcome:?}",
                f.outcome
            ));
        }
        if (f.contacts > 0) != (f.min_eta_min_m <= 0.0) {
            return Err(format!(
                "{kind:?}: {} contacts with min η_min {} m",
                f.contacts, f.min_eta_min_m
            ));
        }
    }
    Ok(Fate::Flown)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(common::proptest_cases(48)))]

    /// Random scenes built in code either fail validation (naming a field) or round-trip
    /// through TOML and plan (or fail to find a path) and fly with consistent figures.
    #[test]
    fn random_built_scenes_fail_validation_or_fly_with_consistent_figures(seed in any::<u64>()) {
        let fate = fate_of_random_scene(seed);
        prop_assert!(fate.is_ok(), "seed {}: {}", seed, fate.unwrap_err());
    }
}

#[test]
fn most_random_built_scenes_that_pass_validation_are_flown() {
    // GIVEN the random scenes of seeds 0..200
    let fates: Vec<Fate> = (0..200)
        .map(|seed| fate_of_random_scene(seed).unwrap_or_else(|e| panic!("seed {seed}: {e}")))
        .collect();
    // THEN the generator reaches both sides of validation, and the valid scenes fly: a
    // validation (or a planner) that refused what it should accept would show here.
    // (Measured: 99 invalid, 101 flown, 0 without a path.)
    let invalid = fates
        .iter()
        .filter(|f| matches!(f, Fate::Invalid(_)))
        .count();
    let flown = fates.iter().filter(|f| **f == Fate::Flown).count();
    let no_path = fates.iter().filter(|f| **f == Fate::NoPath).count();
    assert_eq!(invalid + flown + no_path, 200);
    assert!(
        invalid >= 50,
        "only {invalid} of 200 invalid: the generator lost its edge cases"
    );
    assert!(
        flown >= 75 && no_path * 10 <= flown,
        "{flown} flown, {no_path} without a path, {invalid} invalid"
    );
}

#[test]
fn a_huge_or_tiny_value_is_quoted_in_exponent_form_not_in_hundreds_of_digits() {
    // GIVEN a mass of 1e308 kg and a body size of 5e-324 m
    for (set, shown) in [
        ("vehicle.mass=1e308", "got 1e308"),
        (
            "vehicle.body_size=[5e-324, 0.3, 0.04]",
            "got [5e-324, 0.3, 0.04]",
        ),
    ] {
        // WHEN the scene is loaded THEN the error quotes the value as it was written
        // (parsed from the built-in text: another test of this file changes the working folder
        // and puts a file `office` there for a moment)
        let text = scene::builtin_text("office").unwrap();
        let e = scene::parse(text, "built-in office", [set])
            .unwrap_err()
            .to_string();
        assert!(e.contains(shown), "{e}");
        assert!(e.len() < 300, "{e}");
    }
}

#[test]
fn regression_a_flight_diverged_to_a_non_finite_state_reports_a_finite_goal_distance() {
    // GIVEN the random scene proptest found (its se3 flight diverges: the state turns
    // non-finite 0.35 s in) THEN every figure is finite: the goal distance is taken from where
    // the flight was last finite, not from the NaN state
    let fate = fate_of_random_scene(18_104_975_280_342_588_656);
    assert!(fate.is_ok(), "{}", fate.unwrap_err());
}
