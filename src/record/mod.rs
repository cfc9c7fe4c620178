//! Flight recordings: MCAP files with Foxglove's well-known schemas, for Foxglove and the other
//! robotics tools that read MCAP (the ROS 2 bag format).
//!
//! [`record`] turns a scene and the logs of one or more vehicles into an MCAP file; a
//! comparison writes one per flight, `<controller>.mcap` beside `<controller>.csv`
//! ([`crate::output::write_comparison`]). Messages are JSON with the schemas of
//! [`foxglove`]; times are simulated time, nanoseconds since the flight's start. The layout,
//! with `<v>` the vehicle's topic name ([`topic_name`] of its name, e.g. `vrf`, `vrf_cbf`):
//!
//! | topic | schema | when | what |
//! |---|---|---|---|
//! | `/scene` | `foxglove.SceneUpdate` | t = 0 | obstacles as cubes, spheres and cylinders (known grey, unknown magenta; a moving one in its own frame `obstacle/<i>`), names, the planned path (line strip), start and goal |
//! | `/scene/tf` | `foxglove.FrameTransform` | every [`RecordOptions::scene_stride`] control steps | `world` → `obstacle/<i>` of each moving obstacle |
//! | `/<v>/tf` | `foxglove.FrameTransform` | every control step | `world` → `<v>/body`: position and attitude of the body |
//! | `/<v>/markers` | `foxglove.SceneUpdate` | t = 0, and at each contact | the body box (in `<v>/body`), the flown path, a red sphere where each contact began |
//! | `/<v>/forces` | `foxglove.SceneUpdate` | every [`RecordOptions::scene_stride`] control steps | arrows from the body centre: f_r (blue), the safety filter's correction (green), f_e (amber), 0.1 m per N up to 2 m; the reference point r_r (black sphere) |
//! | `/<v>/state` | `quadnav.FlightState` | every control step | η_min, h(z), thrust, tracking error, speed, force norms, filter flags, for plots |
//! | `/<v>/points` | `foxglove.PointCloud` | 5 times a second (a depth camera or LiDAR) | the points of the vehicle's map ([`crate::perception::SensedFrame`]), in `world` |
//! | `/<v>/events` | `foxglove.Log` | at the event | contacts (start, end), filter activity, infeasible QPs, fallbacks, replans, the outcome |
//!
//! Several vehicles share one file: each has its own topics and body frame, and the messages
//! of all are written in time order ([`Recorder`] sorts them). The file also holds the metadata records `quadnav`
//! (version, scene, vehicles) and `summary/<v>` (the flight's `summary.json` object).
//!
//! [`read::describe`] reads a recording back (`quadnav replay FILE.mcap`).

pub mod foxglove;
pub mod read;
mod writer;

pub use read::{describe, describe_file, Description, TopicSummary};
pub use writer::Recorder;

use crate::experiment::Prepared;
use crate::math::{quat_from_rpy, Quat, Vec3};
use crate::sim::{Flight, LogRow, Summary};
use crate::world::{Primitive, World};
use foxglove::{
    ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, FlightState, FrameTransform,
    LinePrimitive, Log, LogLevel, Pose, SceneEntity, SceneUpdate, SpherePrimitive, TextPrimitive,
    Time, LINE_STRIP,
};

/// The fixed frame every pose is given in (z up, metres).
pub const WORLD_FRAME: &str = "world";
/// The scene's topic: obstacles, planned path, start and goal.
pub const SCENE_TOPIC: &str = "/scene";
/// The moving obstacles' frames.
pub const SCENE_TF_TOPIC: &str = "/scene/tf";
/// Arrow length per newton of force (m/N).
pub const ARROW_M_PER_N: f64 = 0.1;
/// Longest arrow drawn (m); larger forces are drawn this long (their value is in
/// `/<v>/state`).
pub const ARROW_MAX_M: f64 = 2.0;

/// Colour of obstacles the planner knows.
pub const KNOWN_COLOR: (u8, u8, u8) = (140, 140, 150);
/// Colour of obstacles only sensed online.
pub const UNKNOWN_COLOR: (u8, u8, u8) = (190, 60, 170);
/// Colour of a contact mark.
pub const CONTACT_COLOR: (u8, u8, u8) = (220, 0, 0);
/// Colour of the f_r arrow.
pub const REPULSION_COLOR: (u8, u8, u8) = (40, 90, 230);
/// Colour of the safety filter's correction arrow.
pub const CORRECTION_COLOR: (u8, u8, u8) = (0, 170, 60);
/// Colour of the f_e arrow.
pub const EXTERNAL_COLOR: (u8, u8, u8) = (240, 160, 0);

/// The fixed colour of a controller, the same in every figure, scene, page and recording: pd
/// purple, se3 orange, imp green, srf cyan, vrf blue; any other name grey (8-bit RGB). A
/// filtered controller (`vrf+cbf`) has its base's hue, darker (× 0.65), so the filtered and the
/// plain flights of one base stay apart in a figure.
pub fn controller_color(name: &str) -> (u8, u8, u8) {
    let (base, filtered) = match name.split_once('+') {
        Some((base, _)) => (base, true),
        None => (name, false),
    };
    let c = match base {
        "pd" => (148, 103, 189),
        "se3" => (255, 127, 14),
        "imp" => (44, 160, 44),
        "srf" => (23, 190, 207),
        "vrf" => (31, 119, 180),
        _ => return (127, 127, 127),
    };
    if filtered {
        let dark = |x: u8| (f64::from(x) * 0.65).round() as u8;
        (dark(c.0), dark(c.1), dark(c.2))
    } else {
        c
    }
}

/// Why a recording could not be made or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The MCAP writer or reader failed.
    #[error("MCAP: {0}")]
    Mcap(String),
    /// A message could not be serialised or parsed as JSON.
    #[error("JSON message: {0}")]
    Json(String),
    /// A topic was asked for with a second schema.
    #[error("topic `{topic}` has schema {has}, not {asked}")]
    Topic {
        /// The topic.
        topic: String,
        /// Its schema.
        has: &'static str,
        /// The schema asked for.
        asked: &'static str,
    },
    /// A file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A file is not a readable MCAP recording.
    #[error("{}: not a readable MCAP file: {message}", path.display())]
    Invalid {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// How a recording samples what moves slowly.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RecordOptions {
    /// Control steps between two poses of a moving obstacle, two points of the flown path line
    /// and two updates of the force arrows and reference point (at least 1). Default 4: 50 Hz
    /// at the default 200 Hz control rate. Body poses and the per-step scalars are recorded at
    /// every control step whatever the stride.
    pub scene_stride: usize,
}

impl Default for RecordOptions {
    fn default() -> Self {
        RecordOptions { scene_stride: 4 }
    }
}

/// The scene of a recording.
#[derive(Clone, Copy, Debug)]
pub struct SceneRecord<'a> {
    /// Scene name.
    pub name: &'a str,
    /// The obstacles (moving ones anchored as flown).
    pub world: &'a World,
    /// The planned path (m).
    pub path: &'a [Vec3],
    /// Start (m).
    pub start: Vec3,
    /// Goal (m).
    pub goal: Vec3,
}

/// One vehicle of a recording.
#[derive(Clone, Copy, Debug)]
pub struct VehicleRecord<'a> {
    /// Name (the controller of a comparison: `vrf`, `vrf+cbf`).
    pub name: &'a str,
    /// Its log, one row per control step.
    pub log: &'a [LogRow],
    /// Its summary, written as the metadata `summary/<v>` and used for the final event.
    pub summary: Option<&'a Summary>,
    /// Full size of the body box along body x, y, z (m).
    pub body_size: Vec3,
    /// Colour (8-bit RGB).
    pub color: (u8, u8, u8),
    /// What its depth camera or LiDAR had in its map over time (empty: no `/<v>/points`).
    pub sensed: &'a [crate::perception::SensedFrame],
}

/// `name` as a topic and frame segment: letters, digits and `_` (others become `_`), so that
/// ROS tools accept it (`vrf+cbf` → `vrf_cbf`).
pub fn topic_name(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if s.is_empty() {
        "vehicle".into()
    } else {
        s
    }
}

/// The topics and frames of one vehicle (see the [module documentation](self)).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VehicleTopics {
    /// `/<v>/tf`.
    pub tf: String,
    /// `/<v>/markers`.
    pub markers: String,
    /// `/<v>/forces`.
    pub forces: String,
    /// `/<v>/state`.
    pub state: String,
    /// `/<v>/events`.
    pub events: String,
    /// `/<v>/points` (sensed points, `foxglove.PointCloud`).
    pub points: String,
    /// The body frame, `<v>/body`.
    pub body_frame: String,
}

impl VehicleTopics {
    /// The topics of vehicle `name`.
    pub fn of(name: &str) -> VehicleTopics {
        let v = topic_name(name);
        VehicleTopics {
            tf: format!("/{v}/tf"),
            markers: format!("/{v}/markers"),
            forces: format!("/{v}/forces"),
            state: format!("/{v}/state"),
            events: format!("/{v}/events"),
            points: format!("/{v}/points"),
            body_frame: format!("{v}/body"),
        }
    }
}

/// Nanoseconds of `t` seconds (t ≥ 0; negative times are clamped to 0).
pub fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

fn finite_or_none(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The attitude of a log row, `R = Rz(ψ) Ry(θ) Rx(φ)` from its roll, pitch, yaw.
pub fn row_attitude(r: &LogRow) -> Quat {
    quat_from_rpy(r.rpy.x, r.rpy.y, r.rpy.z)
}

/// The recording of one flight of a comparison: the scene of `prepared` and `flight` as the
/// vehicle named after its controller, in the controller's colour.
///
/// # Errors
/// [`RecordError`] when a message cannot be written.
pub fn record_flight(prepared: &Prepared, flight: &Flight) -> Result<Vec<u8>, RecordError> {
    let scene = SceneRecord {
        name: &prepared.scene.name,
        world: &prepared.scene.world,
        path: &prepared.plan.path,
        start: prepared.scene.start,
        goal: prepared.scene.goal,
    };
    let vehicle = VehicleRecord {
        name: &flight.summary.controller,
        log: &flight.log,
        summary: Some(&flight.summary),
        body_size: prepared.scene.vehicle.body_size,
        color: controller_color(&flight.summary.controller),
        sensed: &flight.sensed,
    };
    record(&scene, &[vehicle], &RecordOptions::default())
}

/// The MCAP file of `scene` flown by `vehicles` (see the [module documentation](self)).
///
/// # Errors
/// [`RecordError`] when a message cannot be written.
pub fn record(
    scene: &SceneRecord<'_>,
    vehicles: &[VehicleRecord<'_>],
    opts: &RecordOptions,
) -> Result<Vec<u8>, RecordError> {
    let stride = opts.scene_stride.max(1);
    let mut rec = Recorder::new(concat!("quadnav ", env!("CARGO_PKG_VERSION")))?;
    let names: Vec<&str> = vehicles.iter().map(|v| v.name).collect();
    rec.metadata(
        "quadnav",
        &[
            ("version", env!("CARGO_PKG_VERSION").to_string()),
            ("scene", scene.name.to_string()),
            ("vehicles", names.join(",")),
            ("world_frame", WORLD_FRAME.to_string()),
        ],
    )?;
    // The longest log sets how long moving obstacles are recorded.
    let end = vehicles
        .iter()
        .filter_map(|v| v.log.last().map(|r| r.t))
        .fold(0.0, f64::max);
    let dt = vehicles
        .iter()
        .find_map(|v| (v.log.len() > 1).then(|| v.log[1].t - v.log[0].t))
        .unwrap_or(0.005);
    record_scene(&mut rec, scene, end, dt * stride as f64)?;
    for v in vehicles {
        record_vehicle(&mut rec, v, stride)?;
    }
    rec.finish()
}

/// The primitives of `part` (at rest) in an entity.
fn add_part(e: &mut SceneEntity, part: &Primitive, color: Color) {
    match *part {
        Primitive::Cuboid { center, half, yaw } => e.cubes.push(CubePrimitive {
            pose: Pose::new(center, Quat::from_rotation_z(yaw)),
            size: (half * 2.0).into(),
            color,
        }),
        Primitive::Sphere { center, radius } => e.spheres.push(SpherePrimitive {
            pose: Pose::at(center),
            size: Vec3::splat(2.0 * radius).into(),
            color,
        }),
        Primitive::Cylinder {
            center,
            radius,
            half_height,
        } => e.cylinders.push(CylinderPrimitive {
            pose: Pose::at(center),
            size: Vec3::new(2.0 * radius, 2.0 * radius, 2.0 * half_height).into(),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color,
        }),
        // A mesh: Foxglove's TriangleListPrimitive, vertices in the world at rest.
        Primitive::Mesh(ref m) => e.triangles.push(serde_json::json!({
            "pose": Pose::at(Vec3::ZERO),
            "points": m.shape.vertices().iter()
                .map(|v| serde_json::json!({"x": v.x, "y": v.y, "z": v.z}))
                .collect::<Vec<_>>(),
            "color": color,
            "colors": [],
            "indices": m.shape.indices().iter().flatten().collect::<Vec<_>>(),
        })),
    }
}

/// The frame of moving obstacle `i`.
pub fn obstacle_frame(i: usize) -> String {
    format!("obstacle/{i}")
}

fn line(points: impl Iterator<Item = Vec3>, thickness: f64, color: Color) -> LinePrimitive {
    LinePrimitive {
        kind: LINE_STRIP,
        pose: Pose::at(Vec3::ZERO),
        thickness,
        scale_invariant: false,
        points: points.map(Into::into).collect(),
        color,
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

fn sphere(at: Vec3, diameter: f64, color: Color) -> SpherePrimitive {
    SpherePrimitive {
        pose: Pose::at(at),
        size: Vec3::splat(diameter).into(),
        color,
    }
}

/// `/scene` at t = 0 and `/scene/tf` for the moving obstacles over `[0, end]` every `dt` s.
fn record_scene(
    rec: &mut Recorder,
    scene: &SceneRecord<'_>,
    end: f64,
    dt: f64,
) -> Result<(), RecordError> {
    let t0 = Time::from_nanos(0);
    let ch = rec.channel(
        SCENE_TOPIC,
        foxglove::SCENE_UPDATE,
        &[("scene", scene.name)],
    )?;
    let mut update = SceneUpdate::default();
    for (i, ob) in scene.world.obstacles.iter().enumerate() {
        let moving = ob.motion.is_moving();
        let frame = if moving {
            obstacle_frame(i)
        } else {
            WORLD_FRAME.to_string()
        };
        let rgb = if ob.known { KNOWN_COLOR } else { UNKNOWN_COLOR };
        let mut e = SceneEntity::new(t0, frame, format!("obstacle/{i}"))
            .meta("name", ob.name.clone())
            .meta("known", ob.known.to_string())
            .meta("moving", moving.to_string());
        e.frame_locked = moving;
        for part in ob.parts() {
            add_part(&mut e, part, Color::rgb8(rgb, 0.8));
        }
        let (lo, hi) = ob.aabb();
        e.texts.push(TextPrimitive {
            pose: Pose::at(Vec3::new(
                (lo.x + hi.x) / 2.0,
                (lo.y + hi.y) / 2.0,
                hi.z + 0.15,
            )),
            billboard: true,
            font_size: 12.0,
            scale_invariant: true,
            color: Color::rgb8((40, 40, 40), 1.0),
            text: ob.name.clone(),
        });
        update.entities.push(e);
    }
    let mut path = SceneEntity::new(t0, WORLD_FRAME, "reference/path")
        .meta("what", "the planned path (RRT-Connect + shortcut)");
    path.lines.push(line(
        scene.path.iter().copied(),
        0.02,
        Color::rgb8((0, 0, 0), 1.0),
    ));
    update.entities.push(path);
    let mut ends = SceneEntity::new(t0, WORLD_FRAME, "start_goal");
    ends.spheres
        .push(sphere(scene.start, 0.1, Color::rgb8((0, 150, 0), 1.0)));
    ends.spheres
        .push(sphere(scene.goal, 0.15, Color::rgb8((200, 0, 0), 0.6)));
    update.entities.push(ends);
    rec.push(ch, 0, &update)?;

    let moving: Vec<usize> = (0..scene.world.obstacles.len())
        .filter(|&i| scene.world.obstacles[i].motion.is_moving())
        .collect();
    if moving.is_empty() {
        return Ok(());
    }
    let ch = rec.channel(
        SCENE_TF_TOPIC,
        foxglove::FRAME_TRANSFORM,
        &[("scene", scene.name)],
    )?;
    let n = (end / dt).ceil() as usize;
    for k in 0..=n {
        let t = (k as f64 * dt).min(end);
        for &i in &moving {
            let d = scene.world.obstacles[i].motion.displacement(t);
            rec.push(
                ch,
                nanos(t),
                &FrameTransform {
                    timestamp: Time::from_nanos(nanos(t)),
                    parent_frame_id: WORLD_FRAME.into(),
                    child_frame_id: obstacle_frame(i),
                    translation: d.into(),
                    rotation: foxglove::Quaternion::IDENTITY,
                },
            )?;
        }
    }
    Ok(())
}

/// An arrow from `from` along `f` (N), or `None` for a zero or non-finite force.
fn arrow(from: Vec3, f: Vec3, rgb: (u8, u8, u8)) -> Option<ArrowPrimitive> {
    let n = f.length();
    if !(n > 1e-9 && n.is_finite()) {
        return None;
    }
    let len = (n * ARROW_M_PER_N).min(ARROW_MAX_M);
    let head = (0.3 * len).min(0.08);
    Some(ArrowPrimitive {
        pose: Pose::new(from, Quat::from_rotation_arc(Vec3::X, f / n)),
        shaft_length: len - head,
        shaft_diameter: 0.015,
        head_length: head,
        head_diameter: 0.045,
        color: Color::rgb8(rgb, 1.0),
    })
}

fn log_message(t: f64, level: LogLevel, name: &str, message: String) -> Log {
    Log {
        timestamp: Time::from_nanos(nanos(t)),
        level: level as u8,
        message,
        name: name.to_string(),
        file: String::new(),
        line: 0,
    }
}

/// The topics of one vehicle (see the [module documentation](self)).
fn record_vehicle(
    rec: &mut Recorder,
    v: &VehicleRecord<'_>,
    stride: usize,
) -> Result<(), RecordError> {
    let topics = VehicleTopics::of(v.name);
    let meta = [("vehicle", v.name)];
    let tf = rec.channel(&topics.tf, foxglove::FRAME_TRANSFORM, &meta)?;
    let markers = rec.channel(&topics.markers, foxglove::SCENE_UPDATE, &meta)?;
    let forces = rec.channel(&topics.forces, foxglove::SCENE_UPDATE, &meta)?;
    let state = rec.channel(&topics.state, foxglove::FLIGHT_STATE, &meta)?;
    let events = rec.channel(&topics.events, foxglove::LOG, &meta)?;
    if !v.sensed.is_empty() {
        let points = rec.channel(&topics.points, foxglove::POINT_CLOUD, &meta)?;
        for frame in v.sensed {
            let ns = nanos(frame.t);
            rec.push(
                points,
                ns,
                &foxglove::PointCloud::xyz(Time::from_nanos(ns), WORLD_FRAME, &frame.points),
            )?;
        }
    }
    if let Some(s) = v.summary {
        rec.metadata(
            &format!("summary/{}", topic_name(v.name)),
            &[("json", serde_json::to_string(s).unwrap_or_default())],
        )?;
    }
    let color = Color::rgb8(v.color, 1.0);
    let finite = |r: &LogRow| {
        crate::math::finite(r.position) && crate::math::finite(r.rpy) && r.t.is_finite()
    };
    // t = 0: the body (moving with its frame) and the flown path.
    let t0 = Time::from_nanos(0);
    let mut body = SceneEntity::new(t0, topics.body_frame.clone(), format!("{}/body", v.name))
        .meta("vehicle", v.name);
    body.frame_locked = true;
    body.cubes.push(CubePrimitive {
        pose: Pose::at(Vec3::ZERO),
        size: v.body_size.into(),
        color,
    });
    let mut flown = SceneEntity::new(t0, WORLD_FRAME, format!("{}/flown_path", v.name)).meta(
        "what",
        format!("the path flown, every {stride} control steps"),
    );
    let last = v.log.len().saturating_sub(1);
    flown.lines.push(line(
        v.log
            .iter()
            .enumerate()
            .filter(|(k, r)| (k % stride == 0 || *k == last) && finite(r))
            .map(|(_, r)| r.position),
        0.015,
        Color::rgb8(v.color, 0.8),
    ));
    rec.push(
        markers,
        0,
        &SceneUpdate {
            deletions: Vec::new(),
            entities: vec![body, flown],
        },
    )?;

    let mut inside = false;
    let mut contacts = 0usize;
    let mut filter_on = false;
    let mut warned_nonfinite = false;
    for (k, r) in v.log.iter().enumerate() {
        let ns = nanos(r.t);
        let ts = Time::from_nanos(ns);
        let sampled = k % stride == 0 || k == last;
        if finite(r) {
            rec.push(
                tf,
                ns,
                &FrameTransform {
                    timestamp: ts,
                    parent_frame_id: WORLD_FRAME.into(),
                    child_frame_id: topics.body_frame.clone(),
                    translation: r.position.into(),
                    rotation: row_attitude(r).into(),
                },
            )?;
        }
        if finite(r) && sampled {
            let mut e = SceneEntity::new(ts, WORLD_FRAME, format!("{}/forces", v.name));
            e.arrows.extend(
                [
                    (r.repulsive_force, REPULSION_COLOR),
                    (r.cbf_correction, CORRECTION_COLOR),
                    (r.external_force, EXTERNAL_COLOR),
                ]
                .into_iter()
                .filter_map(|(f, c)| arrow(r.position, f, c)),
            );
            if crate::math::finite(r.reference) {
                e.spheres
                    .push(sphere(r.reference, 0.06, Color::rgb8((0, 0, 0), 0.9)));
            }
            rec.push(
                forces,
                ns,
                &SceneUpdate {
                    deletions: Vec::new(),
                    entities: vec![e],
                },
            )?;
        }
        if !finite(r) && !warned_nonfinite {
            warned_nonfinite = true;
            rec.push(
                events,
                ns,
                &log_message(
                    r.t,
                    LogLevel::Error,
                    v.name,
                    format!(
                        "t = {:.3} s: the state is not finite; no pose is recorded from here",
                        r.t
                    ),
                ),
            )?;
        }
        let contact = r.eta_min <= 0.0;
        rec.push(
            state,
            ns,
            &FlightState {
                timestamp: ts,
                t: r.t,
                eta_min: finite_or_none(r.eta_min),
                cbf_h: finite_or_none(r.cbf_h),
                thrust: r.thrust,
                tracking_error: r.tracking_error,
                speed: r.velocity.length(),
                repulsive_force: r.repulsive_force.length(),
                external_force: r.external_force.length(),
                filter_correction: r.cbf_correction.length(),
                ground_clearance: r.ground_clearance,
                contact,
                cbf_active: r.cbf_active,
                cbf_infeasible: r.cbf_infeasible,
                cbf_fallback: r.cbf_fallback,
                cbf_min_barrier: finite_or_none(r.cbf_min_barrier),
            },
        )?;
        if contact != inside {
            let text = if contact {
                contacts += 1;
                format!(
                    "contact {contacts} begins at t = {:.3} s: η_min = {:.4} m at [{:.3}, {:.3}, {:.3}]",
                    r.t, r.eta_min, r.position.x, r.position.y, r.position.z
                )
            } else {
                format!("contact {contacts} ends at t = {:.3} s", r.t)
            };
            let level = if contact {
                LogLevel::Warning
            } else {
                LogLevel::Info
            };
            rec.push(events, ns, &log_message(r.t, level, v.name, text))?;
            if contact {
                let mut mark =
                    SceneEntity::new(ts, WORLD_FRAME, format!("{}/contact/{contacts}", v.name))
                        .meta("t_s", format!("{}", r.t))
                        .meta("eta_min_m", format!("{}", r.eta_min));
                mark.spheres
                    .push(sphere(r.position, 0.08, Color::rgb8(CONTACT_COLOR, 0.9)));
                rec.push(
                    markers,
                    ns,
                    &SceneUpdate {
                        deletions: Vec::new(),
                        entities: vec![mark],
                    },
                )?;
            }
            inside = contact;
        }
        if r.cbf_active != filter_on {
            let text = if r.cbf_active {
                format!("safety filter acts from t = {:.3} s", r.t)
            } else {
                format!("safety filter releases at t = {:.3} s", r.t)
            };
            rec.push(events, ns, &log_message(r.t, LogLevel::Info, v.name, text))?;
            filter_on = r.cbf_active;
        }
        if r.cbf_infeasible || r.cbf_fallback {
            let text = format!(
                "t = {:.3} s: filter QP {}; the fallback commands (slack {:.4} m/s²)",
                r.t,
                if r.cbf_infeasible {
                    "infeasible"
                } else {
                    "solved"
                },
                r.cbf_slack
            );
            rec.push(
                events,
                ns,
                &log_message(r.t, LogLevel::Warning, v.name, text),
            )?;
        }
    }
    if let Some(s) = v.summary {
        for e in &s.replan_events {
            let text = if e.success {
                format!(
                    "replan ({}) at t = {:.3} s: new reference of {:.2} m in {:.1} ms{}",
                    e.cause.name(),
                    e.t,
                    e.length_m,
                    e.planning_ms,
                    if e.over_budget { ", over budget" } else { "" }
                )
            } else {
                format!(
                    "replan ({}) at t = {:.3} s failed: {}",
                    e.cause.name(),
                    e.t,
                    e.error.as_deref().unwrap_or("no path")
                )
            };
            let level = if e.success {
                LogLevel::Info
            } else {
                LogLevel::Warning
            };
            rec.push(events, nanos(e.t), &log_message(e.t, level, v.name, text))?;
        }
        let t_end = v.log.last().map_or(0.0, |r| r.t);
        let level = if s.contacts > 0 || !s.reached_goal {
            LogLevel::Warning
        } else {
            LogLevel::Info
        };
        let text = format!(
            "flight ends at t = {t_end:.3} s: {} ({} contact(s), min η_min {:.4} m{})",
            s.outcome.name(),
            s.contacts,
            s.min_eta_min_m,
            s.divergence_reason
                .as_ref()
                .map(|d| format!(", {d}"))
                .unwrap_or_default()
        );
        rec.push(
            events,
            nanos(t_end),
            &log_message(t_end, level, v.name, text),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topic_names_keep_letters_digits_and_underscores() {
        assert_eq!(topic_name("vrf+cbf"), "vrf_cbf");
        assert_eq!(topic_name("se3"), "se3");
        assert_eq!(topic_name(""), "vehicle");
        assert_eq!(VehicleTopics::of("vrf+cbf").tf, "/vrf_cbf/tf");
    }

    #[test]
    fn row_attitude_is_the_rotation_of_roll_pitch_yaw() {
        // GIVEN an attitude and its roll, pitch, yaw
        let q =
            Quat::from_rotation_z(0.7) * Quat::from_rotation_y(-0.2) * Quat::from_rotation_x(0.3);
        let rpy = crate::math::rpy_from_rotation(&crate::math::Mat3::from_quat(q));
        // WHEN a log row holds them THEN its attitude rotates vectors as q does
        let row_q = quat_from_rpy(rpy.x, rpy.y, rpy.z);
        for v in [Vec3::X, Vec3::Y, Vec3::Z] {
            assert!((row_q * v - q * v).length() < 1e-12);
        }
    }

    #[test]
    fn an_arrow_points_along_its_force_and_is_capped() {
        let a = arrow(Vec3::ZERO, Vec3::new(0.0, 3.0, 0.0), REPULSION_COLOR).unwrap();
        let dir = Quat::from(a.pose.orientation) * Vec3::X;
        assert!((dir - Vec3::Y).length() < 1e-12);
        assert!((a.shaft_length + a.head_length - 0.3).abs() < 1e-12);
        let big = arrow(Vec3::ZERO, Vec3::new(1e4, 0.0, 0.0), REPULSION_COLOR).unwrap();
        assert!((big.shaft_length + big.head_length - ARROW_MAX_M).abs() < 1e-12);
        assert!(arrow(Vec3::ZERO, Vec3::ZERO, REPULSION_COLOR).is_none());
        assert!(arrow(Vec3::ZERO, Vec3::splat(f64::NAN), REPULSION_COLOR).is_none());
    }
}
