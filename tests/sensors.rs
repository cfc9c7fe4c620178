//! Sensors that see like real ones: mesh obstacles against their primitive twins, depth
//! camera and LiDAR scans against the geometry, the local map, the visibility bound, and the
//! scene file's `[sensing]` and `shape = "mesh"` errors.

use quadnav::control::ControllerSpec;
use quadnav::experiment::prepare;
use quadnav::math::{Quat, Vec3};
use quadnav::perception::{PointSensor, Return, SensorModel};
use quadnav::scene::{self, SceneError};
use quadnav::world::{Motion, Obstacle, Primitive, RayScene, World};

/// A scene with one box the route passes beside, as a box or as 12 triangles.
fn box_scene(mesh: bool) -> String {
    let ob = if mesh {
        let (v, t) = quadnav::world::mesh::box_triangles(Vec3::ZERO, Vec3::new(0.5, 0.4, 1.0), 0.3);
        let vs: Vec<String> = v
            .iter()
            .map(|p| format!("[{}, {}, {}]", p.x, p.y, p.z))
            .collect();
        let ts: Vec<String> = t
            .iter()
            .map(|k| format!("[{}, {}, {}]", k[0], k[1], k[2]))
            .collect();
        format!(
            "shape = \"mesh\"\ncenter = [3.0, 1.6, 1.0]\nvertices = [{}]\ntriangles = [{}]\n",
            vs.join(", "),
            ts.join(", ")
        )
    } else {
        "shape = \"box\"\ncenter = [3.0, 1.6, 1.0]\nsize = [1.0, 0.8, 2.0]\nyaw_deg = 17.188733853924695\n"
            .to_string()
    };
    format!(
        "name = \"twin\"\nstart = [0.5, 0.8, 1.0]\ngoal = [6.0, 0.8, 1.0]\nduration = 6.0\n\
         [bounds]\nmin = [0.0, 0.0, 0.0]\nmax = [7.0, 4.0, 3.0]\n[[obstacle]]\nname = \"block\"\n{ob}"
    )
}

#[test]
fn given_a_box_written_as_12_triangles_then_it_plans_flies_and_sees_as_the_box() {
    // GIVEN the same box as a primitive and as a mesh (yaw 0.3 rad either way)
    let yaw = 0.3f64.to_degrees();
    let prim = box_scene(false).replace("17.188733853924695", &yaw.to_string());
    let a = prepare(scene::parse(&prim, "box", []).unwrap()).unwrap();
    let b = prepare(scene::parse(&box_scene(true), "mesh", []).unwrap()).unwrap();
    // THEN the planner finds the same path (same clearances within its resolution)
    assert_eq!(a.plan.path.len(), b.plan.path.len());
    for (p, q) in a.plan.path.iter().zip(&b.plan.path) {
        assert!((*p - *q).length() < 1e-6, "{p} vs {q}");
    }
    // AND a flight of vrf has the same η_min at every step, to 1e-6 m
    let fa = a.fly(ControllerSpec::from(quadnav::control::ControllerKind::Vrf));
    let fb = b.fly(ControllerSpec::from(quadnav::control::ControllerKind::Vrf));
    assert_eq!(fa.log.len(), fb.log.len());
    let worst = fa
        .log
        .iter()
        .zip(&fb.log)
        .map(|(x, y)| (x.eta_min - y.eta_min).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "η_min differs by {worst} m");
    // AND every ray of a LiDAR sweep from the start meets it at the same range
    let (wa, wb) = (&a.scene.world, &b.scene.world);
    let (sa, sb) = (RayScene::new(wa), RayScene::new(wb));
    let o = Vec3::new(1.0, 0.8, 1.0);
    for k in 0..3600 {
        let az = k as f64 * std::f64::consts::TAU / 3600.0;
        let el = ((k % 31) as f64 - 15.0).to_radians();
        let d = Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        let (ha, hb) = (sa.cast(wa, o, d, 20.0, 0.0), sb.cast(wb, o, d, 20.0, 0.0));
        match (ha, hb) {
            (Some(x), Some(y)) => assert!((x.t - y.t).abs() < 1e-9, "ray {k}: {x:?} vs {y:?}"),
            (None, None) => {}
            other => panic!("ray {k}: {other:?}"),
        }
    }
}

#[test]
fn given_a_wall_then_a_lidar_sweep_puts_its_points_on_the_wall_within_the_noise() {
    // GIVEN a wall 2 m ahead and a 16-beam LiDAR (σ = 1.5 cm) at 1 m height
    let wall = Obstacle::new(
        "wall",
        vec![Primitive::Cuboid {
            center: Vec3::new(3.0, 0.0, 1.5),
            half: Vec3::new(0.1, 3.0, 1.5),
            yaw: 0.0,
        }],
        false,
        Motion::Static,
    );
    let world = World::new(vec![wall]);
    let mut sensing = quadnav::safety::SensingConfig {
        model: SensorModel::Lidar,
        ..Default::default()
    };
    sensing.map.memory_s = 10.0;
    let mut sensor = PointSensor::new(&sensing.point_sensor(), &world, 7).unwrap();
    // WHEN it sweeps once from (1, 0, 1)
    let p = Vec3::new(1.0, 0.0, 1.0);
    sensor.update(&world, p, Quat::IDENTITY, 0.0);
    let scan = sensor.latest().expect("a sweep at t = 0").clone();
    // THEN rays towards the wall return its face at 1.9 m / cos(angle), within 5σ
    let mut hits = 0;
    for (k, r) in scan.returns.iter().enumerate() {
        let d = scan.direction(sensor.pattern(), k);
        if let Return::Obstacle(range) = *r {
            hits += 1;
            let q = scan.origin + d * range;
            assert!((q.x - 2.9).abs() < 5.0 * 0.015 / d.x.abs().max(0.2), "{q}");
        }
    }
    assert!(hits > 500, "{hits} hits");
    // AND the map holds them, the nearest 1.9 m away straight ahead
    sensor.obstacles(p, 0.0, 3.0, &mut Vec::new());
    let mut rows = Vec::new();
    sensor.rows(8, &mut rows);
    assert!((rows[0].distance - 1.9).abs() < 0.06, "{:?}", rows[0]);
    assert!((rows[0].gradient - Vec3::new(-1.0, 0.0, 0.0)).length() < 0.1);
    // AND the same seed sweeps the same points, another seed other noise
    let again = PointSensor::new(&sensing.point_sensor(), &world, 7).map(|mut s| {
        s.update(&world, p, Quat::IDENTITY, 0.0);
        s.latest().unwrap().returns.clone()
    });
    assert_eq!(again.as_ref(), Some(&scan.returns));
    let other = PointSensor::new(&sensing.point_sensor(), &world, 8).map(|mut s| {
        s.update(&world, p, Quat::IDENTITY, 0.0);
        s.latest().unwrap().returns.clone()
    });
    assert_ne!(other.as_ref(), Some(&scan.returns));
}

#[test]
fn given_a_ball_moving_and_a_ball_at_rest_then_the_map_tracks_one_and_settles_the_other() {
    // GIVEN a ball coming towards a LiDAR at 1 m/s and a ball at rest beside it
    let ball = |name: &str, c: Vec3, motion: Motion| {
        Obstacle::new(
            name,
            vec![Primitive::Sphere {
                center: c,
                radius: 0.3,
            }],
            false,
            motion,
        )
    };
    let v = Vec3::new(-1.0, 0.0, 0.0);
    let world = World::new(vec![
        ball(
            "mover",
            Vec3::new(3.5, 1.0, 1.0),
            Motion::Linear {
                start_time: 0.0,
                end_time: 10.0,
                velocity: v,
            },
        ),
        ball("still", Vec3::new(0.0, -2.0, 1.0), Motion::Static),
    ]);
    let mut sensing = quadnav::safety::SensingConfig {
        model: SensorModel::Lidar,
        ..Default::default()
    };
    sensing.map.obstacle_speed_mps = 1.5;
    let (speed, error) = (1.5, sensing.map.track_speed_error_mps);
    let mut sensor = PointSensor::new(&sensing.point_sensor(), &world, 1).unwrap();
    let p = Vec3::new(0.0, 0.0, 1.0);
    let mut obstacles = Vec::new();
    let mut rows = Vec::new();
    let sort = |t: f64, rows: &[quadnav::perception::NearPoint]| {
        let mover = Vec3::new(3.5, 1.0, 1.0) + v * t;
        let near = |n: &quadnav::perception::NearPoint, c: Vec3| (n.position - c).length() < 0.6;
        let m: Vec<_> = rows.iter().filter(|n| near(n, mover)).copied().collect();
        let s: Vec<_> = rows
            .iter()
            .filter(|n| near(n, Vec3::new(0.0, -2.0, 1.0)))
            .copied()
            .collect();
        (m, s)
    };
    // WHEN the first sweep sees them THEN neither is at rest yet: both may close at the bound
    sensor.update(&world, p, Quat::IDENTITY, 0.0);
    sensor.obstacles(p, 0.0, 5.0, &mut obstacles);
    sensor.rows(54, &mut rows);
    let (m, s) = sort(0.0, &rows);
    assert!(!m.is_empty() && !s.is_empty());
    assert!(m.iter().chain(&s).all(|n| n.closing == speed), "{rows:?}");
    // WHEN 1.5 s of sweeps have seen them
    for k in 1..=15 {
        let t = k as f64 * 0.1;
        sensor.update(&world, p, Quat::IDENTITY, t);
    }
    let t = 1.5;
    sensor.obstacles(p, t, 5.0, &mut obstacles);
    sensor.rows(54, &mut rows);
    let (m, s) = sort(t, &rows);
    // THEN the ball at rest is settled (at rest, no closing speed) and the moving ball is
    // tracked at its velocity, its points moving with it, closing at the track's error bound
    assert!(!s.is_empty() && !m.is_empty(), "{rows:?}");
    for n in &s {
        assert_eq!((n.velocity, n.closing), (Vec3::ZERO, 0.0), "{n:?}");
    }
    for n in &m {
        assert!((n.velocity - v).length() < 0.2, "{n:?}");
        assert_eq!(n.closing, error);
    }
    assert!(sensor.map().tracks().iter().any(|k| k.confirmed()));
}

#[test]
fn given_a_ball_coming_head_on_then_a_lidar_vehicle_that_tracks_it_stays_clear() {
    // GIVEN the head-on ball (1 m/s, unknown to the planner) and a LiDAR-sensed vrf+cbf
    let fly = |speed: &str| {
        let s = scene::load(
            concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ball_head_on.toml"),
            &[
                "sensing.model=lidar".to_string(),
                "replan.enabled=true".to_string(),
                format!("sensing.map.obstacle_speed_mps={speed}"),
            ],
        )
        .unwrap();
        prepare(s)
            .unwrap()
            .fly_summary("vrf+cbf".parse::<ControllerSpec>().unwrap())
    };
    // WHEN its points are taken as at rest THEN the ball hits the vehicle (seen anew each
    // sweep, it is always where it was, never where it goes)
    let at_rest = fly("0");
    assert!(at_rest.contacts > 0, "{}", at_rest.min_eta_min_m);
    // WHEN they are tracked (bound 1.5 m/s) THEN no contact and the goal is reached
    let tracked = fly("1.5");
    assert_eq!(tracked.contacts, 0, "{}", tracked.min_eta_min_m);
    assert_eq!(tracked.ground_contacts, 0);
    assert!(tracked.reached_goal);
}

#[test]
fn given_a_point_seen_through_later_then_the_map_forgets_it() {
    // GIVEN a ball the LiDAR sees, which then moves away
    let ball = Obstacle::new(
        "ball",
        vec![Primitive::Sphere {
            center: Vec3::new(2.0, 0.0, 1.0),
            radius: 0.3,
        }],
        false,
        Motion::Linear {
            start_time: 0.5,
            end_time: 1.0,
            velocity: Vec3::new(0.0, 8.0, 0.0),
        },
    );
    let world = World::new(vec![ball]);
    let sensing = quadnav::safety::SensingConfig {
        model: SensorModel::Lidar,
        ..Default::default()
    };
    let mut sensor = PointSensor::new(&sensing.point_sensor(), &world, 1).unwrap();
    let p = Vec3::new(0.0, 0.0, 1.0);
    sensor.update(&world, p, Quat::IDENTITY, 0.0);
    let seen = sensor.map().len();
    assert!(seen > 0);
    // WHEN later sweeps look where it was (it is 4 m aside by then)
    for k in 1..=12 {
        sensor.update(&world, p, Quat::IDENTITY, k as f64 * 0.1);
    }
    // THEN its old points are gone (seen through), only its new position is in the map
    assert!(sensor
        .map()
        .points()
        .all(|m| (m.position - Vec3::new(2.0, 0.0, 1.0)).length() > 0.5));
}

#[test]
fn every_built_in_scene_flies_with_every_sensor_model() {
    for (name, _) in scene::BUILTIN {
        for model in ["depth", "lidar"] {
            let s = scene::load(name, [format!("sensing.model={model}").as_str()]).unwrap();
            let p = prepare(s).unwrap();
            let f = p.fly_summary("vrf+cbf".parse::<ControllerSpec>().unwrap());
            // THEN the flight runs to its end and reports what the sensor saw
            assert!(!f.diverged, "{name} {model}: {:?}", f.divergence_reason);
            let per = f.perception.expect("a point sensor's figures");
            assert_eq!(per.model, model);
            assert!(
                per.scans > 10 && per.max_map_points > 0,
                "{name} {model}: {per:?}"
            );
            if name == "office" {
                assert_eq!(f.contacts, 0, "{name} {model}");
                assert!(f.reached_goal, "{name} {model}");
            }
        }
    }
}

#[test]
fn the_office_as_a_mesh_plans_and_flies() {
    let s = scene::load(
        concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/office_mesh.toml"),
        [],
    )
    .unwrap();
    let p = prepare(s).unwrap();
    let f = p.fly_summary(ControllerSpec::from(quadnav::control::ControllerKind::Vrf));
    assert!(f.reached_goal && f.contacts == 0, "{f:?}");
    let f = p.fly_summary(ControllerSpec::from(quadnav::control::ControllerKind::Se3));
    assert!(!f.diverged);
}

fn field_of(e: &SceneError) -> &str {
    match e {
        SceneError::Invalid { field, .. } => field,
        other => panic!("{other}"),
    }
}

#[test]
fn bad_mesh_files_and_sensor_fields_get_errors_naming_the_field() {
    let base = box_scene(false);
    let with = |ob: &str| {
        base.replace("shape = \"box\"\ncenter = [3.0, 1.6, 1.0]\nsize = [1.0, 0.8, 2.0]\nyaw_deg = 17.188733853924695\n", ob)
    };
    let dir = std::env::temp_dir().join(format!("quadnav-mesh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad_obj = dir.join("bad.obj");
    std::fs::write(&bad_obj, "v 0 0 0\nv 1 0 0\nf 1 2 q\n").unwrap();
    let empty = dir.join("empty.stl");
    std::fs::write(&empty, "solid x\nendsolid x\n").unwrap();
    let nan = dir.join("nan.obj");
    std::fs::write(&nan, "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n").unwrap();
    for (ob, field, says) in [
        (
            "shape = \"mesh\"\nfile = \"/nonexistent/x.obj\"\n",
            "obstacle[0].file",
            "cannot read",
        ),
        (
            "shape = \"mesh\"\nfile = \"x.ply\"\n",
            "obstacle[0].file",
            "unknown mesh format",
        ),
        (
            &format!("shape = \"mesh\"\nfile = \"{}\"\n", bad_obj.display()),
            "obstacle[0].file",
            "not a valid OBJ",
        ),
        (
            &format!("shape = \"mesh\"\nfile = \"{}\"\n", empty.display()),
            "obstacle[0].file",
            "no triangles",
        ),
        (
            &format!("shape = \"mesh\"\nfile = \"{}\"\n", nan.display()),
            "obstacle[0].file",
            "not finite",
        ),
        (
            "shape = \"mesh\"\nfile = \"builtin:nope.obj\"\n",
            "obstacle[0].file",
            "builtin:small_office.obj",
        ),
        (
            "shape = \"mesh\"\nvertices = [[0, 0, 0]]\ntriangles = [[0, 1, 2]]\n",
            "obstacle[0].triangles[0]",
            "does not exist",
        ),
        ("shape = \"mesh\"\n", "obstacle[0].file", "is required"),
        (
            "shape = \"mesh\"\nfile = \"builtin:small_office.obj\"\nscale = [1, 0, 1]\n",
            "obstacle[0].scale",
            "> 0",
        ),
    ] {
        let e = scene::parse(&with(ob), "t.toml", []).unwrap_err();
        assert_eq!(field_of(&e), field, "{e}");
        assert!(e.to_string().contains(says), "{e}");
    }
    let e = scene::parse(&base, "t.toml", ["sensing.depth.preset=nope"]).unwrap_err();
    assert!(e.to_string().contains("realsense_d435"), "{e}");
    let e = scene::parse(&base, "t.toml", ["sensing.lidar.beams=0"]).unwrap_err();
    assert_eq!(field_of(&e), "sensing.lidar.columns", "{e}");
    let e = scene::parse(&base, "t.toml", ["sensing.model=sonar"]).unwrap_err();
    assert!(e.to_string().contains("oracle"), "{e}");
    let e = scene::parse(&base, "t.toml", ["sensing.depth.dropout=1.5"]).unwrap_err();
    assert_eq!(field_of(&e), "sensing.depth.dropout", "{e}");
    for (set, field) in [
        (
            "sensing.map.obstacle_speed_mps=-1",
            "sensing.map.obstacle_speed_mps",
        ),
        ("sensing.map.settle_s=-0.5", "sensing.map.settle_s"),
        (
            "sensing.map.track_speed_error_mps=100",
            "sensing.map.track_speed_error_mps",
        ),
    ] {
        let e = scene::parse(&base, "t.toml", [set]).unwrap_err();
        assert_eq!(field_of(&e), field, "{e}");
    }
    // A preset with an override: the override wins, the rest is the preset's.
    let s = scene::parse(
        &base,
        "t.toml",
        [
            "sensing.lidar.preset=\"os1_32\"",
            "sensing.lidar.rate_hz=20",
        ],
    )
    .unwrap();
    assert_eq!((s.sensing.lidar.beams, s.sensing.lidar.rate_hz), (32, 20.0));
    // And the scene writes and reads back equal.
    let again = scene::parse(&s.to_toml().unwrap(), "again", []).unwrap();
    assert_eq!(again, s);
    let m = scene::parse(&box_scene(true), "m", []).unwrap();
    assert_eq!(scene::parse(&m.to_toml().unwrap(), "again", []).unwrap(), m);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn given_a_blind_corner_then_the_visibility_bound_slows_the_vehicle_and_says_so() {
    let g = quadnav::generate::generate(
        quadnav::generate::Family::BlindCorner,
        &Default::default(),
        3,
    )
    .unwrap();
    let fly = |vis: bool| {
        let s = g
            .scene
            .with_overrides(vec![
                "sensing.model=lidar".to_string(),
                format!("sensing.map.visibility_bound={vis}"),
                "replan.enabled=true".to_string(),
            ])
            .unwrap();
        prepare(s)
            .unwrap()
            .fly_summary("vrf+cbf".parse::<ControllerSpec>().unwrap())
    };
    let (with, without) = (fly(true), fly(false));
    let p = with.perception.as_ref().unwrap();
    assert!(p.visibility_limited_s > 0.0, "{p:?}");
    assert_eq!(
        without.perception.as_ref().unwrap().visibility_limited_s,
        0.0
    );
    assert_eq!(with.contacts, 0);
    assert!(with.reached_goal);
}

#[test]
fn given_a_depth_flight_with_its_log_then_its_map_frames_lie_on_the_obstacles() {
    // GIVEN the office flown by vrf+cbf with the depth camera (without its range noise, so
    // that each point is where its ray met a surface), the log kept
    let s = scene::load(
        "office",
        ["sensing.model=depth", "sensing.depth.noise_at_1m_m=0"],
    )
    .unwrap();
    let p = prepare(s).unwrap();
    let f = p.fly("vrf+cbf".parse::<ControllerSpec>().unwrap());
    // THEN the flight keeps its map about 5 times a second, in time order
    let frames = &f.sensed;
    let span = f.summary.flight_time_s;
    assert!(
        frames.len() as f64 >= 4.0 * span,
        "{} frames in {span} s",
        frames.len()
    );
    assert!(frames.windows(2).all(|w| w[1].t - w[0].t >= 0.2 - 1e-9));
    // AND every point is on an obstacle's surface (the office does not move)
    let world = &p.scene.world;
    let mut n = 0usize;
    for fr in frames {
        for q in &fr.points {
            let d = world
                .nearest(*q, fr.t, false)
                .map_or(f64::INFINITY, |s| s.distance.abs());
            assert!(
                d < 1e-6,
                "point {q} at {} s is {d} m from every surface",
                fr.t
            );
            n += 1;
        }
    }
    assert!(n > 1000, "{n} points");
    // AND without the log, or with the oracle, nothing is kept
    assert!(p
        .fly_with_options(
            "vrf+cbf".parse::<ControllerSpec>().unwrap(),
            &quadnav::sim::FlightOptions::summary_only()
        )
        .sensed
        .is_empty());
    let o = prepare(scene::load("office", []).unwrap()).unwrap();
    assert!(o
        .fly("vrf+cbf".parse::<ControllerSpec>().unwrap())
        .sensed
        .is_empty());
}

#[test]
fn a_sensed_flight_is_the_same_in_every_run() {
    // GIVEN a cluttered scene flown twice with each point sensor (the map's order of points
    // must not depend on a per-run hash seed)
    for model in ["depth", "lidar"] {
        let s = scene::load("outdoor", [format!("sensing.model={model}").as_str()]).unwrap();
        let p = prepare(s).unwrap();
        let spec = "vrf+cbf".parse::<ControllerSpec>().unwrap();
        let (a, b) = (p.fly(spec), p.fly(spec));
        // THEN the two flights are identical, step by step
        assert_eq!(a.log.len(), b.log.len(), "{model}");
        for (x, y) in a.log.iter().zip(&b.log) {
            assert_eq!(x.position, y.position, "{model} at {} s", x.t);
        }
        assert_eq!(a.sensed, b.sensed, "{model}");
    }
}

#[cfg(feature = "record")]
#[test]
fn given_a_depth_flight_then_its_recording_carries_the_map_as_point_clouds() {
    // GIVEN the office flown by vrf+cbf with the depth camera, the log kept
    let p = prepare(scene::load("office", ["sensing.model=depth"]).unwrap()).unwrap();
    let f = p.fly("vrf+cbf".parse::<ControllerSpec>().unwrap());
    // WHEN it is recorded THEN each kept frame of the map is one point cloud of the vehicle
    let bytes = quadnav::record::record_flight(&p, &f).unwrap();
    let d = quadnav::record::describe(&bytes).unwrap();
    let t = d
        .topics
        .iter()
        .find(|t| t.topic == "/vrf_cbf/points")
        .expect("a points topic");
    assert_eq!(t.schema, "foxglove.PointCloud");
    assert!(!f.sensed.is_empty());
    assert_eq!(t.messages, f.sensed.len() as u64);
}
