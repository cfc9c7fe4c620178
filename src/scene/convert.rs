//! Between the TOML form ([`SceneSpec`]) and the typed [`Scene`]: the structural checks only a
//! file can fail (unknown shape or motion kind, a field that does not belong to its shape,
//! a required field missing, shape sizes before a box with a hole is cut into boxes); every
//! range is checked on the [`Scene`] by [`super::validate`].

use super::spec::{MotionSpec, ObstacleSpec, SceneSpec, TomlForm};
use super::validate::{limits::*, Checks, Limits};
use super::{Scene, SceneError};
use crate::control::ControllerSpec;
use crate::math::Vec3;
use crate::world::{Motion, Obstacle, Primitive, World};

fn vec3(a: [f64; 3]) -> Vec3 {
    Vec3::from_array(a)
}

fn invalid(file: &str, field: impl Into<String>, message: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        file: file.to_string(),
        field: field.into(),
        message: message.into(),
    }
}

/// The typed scene of a spec, with the structural problems pushed into `ck`. The scene is
/// built even when there are some, so that the range checks can run on the rest: an obstacle
/// that cannot be built is replaced by a placeholder (so the others keep their index), an
/// unknown controller is left out and a yaw out of range taken as 0. A scene with problems in
/// `ck` must not be flown.
pub(crate) fn from_spec(spec: SceneSpec, file: &str, table: toml::Table, ck: &mut Checks) -> Scene {
    let mut controllers = Vec::new();
    let mut bad_controller = false;
    for (i, c) in spec.controllers.iter().enumerate() {
        match c.parse::<ControllerSpec>() {
            Ok(k) => controllers.push(k),
            Err(e) => {
                bad_controller = true;
                ck.push(format!("controllers[{i}]"), e.to_string());
            }
        }
    }
    if controllers.is_empty() && bad_controller {
        // Not "must name at least one controller" on top of the unknown names.
        controllers.push(ControllerSpec::from(crate::control::ControllerKind::Vrf));
    }
    let mut yaw_deg = spec.yaw_deg;
    if !(yaw_deg.is_finite() && yaw_deg.abs() <= 360.0) {
        ck.push(
            "yaw_deg",
            format!("must be in [-360, 360] deg, got {}", spec.yaw_deg),
        );
        yaw_deg = 0.0;
    }
    let mut disturbances = Vec::new();
    for (i, d) in spec.disturbances.iter().enumerate() {
        match super::disturbance::from_spec(file, i, d) {
            Ok(d) => disturbances.push(d),
            Err(e) => ck.push_error(e),
        }
    }
    let mut obstacles = Vec::new();
    if spec.obstacles.len() > OBSTACLES_MAX {
        ck.push(
            "obstacle",
            format!(
                "at most {OBSTACLES_MAX} obstacles, got {}",
                spec.obstacles.len()
            ),
        );
    } else {
        for (i, o) in spec.obstacles.iter().enumerate() {
            match build_obstacle(file, i, o) {
                Ok(ob) => obstacles.push(ob),
                Err(e) => {
                    ck.push_error(e);
                    obstacles.push(placeholder_obstacle(i));
                }
            }
        }
    }
    Scene {
        name: spec.name,
        description: spec.description,
        source: file.to_string(),
        bounds: spec.bounds,
        start: vec3(spec.start),
        goal: vec3(spec.goal),
        yaw: yaw_deg.to_radians(),
        duration: spec.duration,
        controllers,
        planner: spec.planner,
        sim: spec.sim,
        sensing: spec.sensing,
        vehicle: spec.vehicle,
        control: spec.control,
        governor: spec.governor,
        disturbances,
        world: World::new(obstacles),
        replan: spec.replan,
        table,
        limits: Limits::DEFAULT,
    }
}

/// A valid obstacle standing in for one that could not be built: unknown to the planner,
/// static, inside nothing that is checked against it.
fn placeholder_obstacle(i: usize) -> Obstacle {
    Obstacle::new(
        format!("obstacle-{i}"),
        vec![Primitive::Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
        }],
        false,
        Motion::Static,
    )
}

/// Fields each shape accepts.
fn shape_fields(shape: &str) -> Option<&'static [&'static str]> {
    Some(match shape {
        "box" => &["center", "size", "yaw_deg"],
        "sphere" => &["center", "radius"],
        "cylinder" => &["center", "radius", "height"],
        "box_with_hole" => &["center", "size", "yaw_deg", "hole_size", "hole_center"],
        "compound" => &["parts"],
        "mesh" => &[
            "file",
            "vertices",
            "triangles",
            "scale",
            "center",
            "yaw_deg",
        ],
        _ => return None,
    })
}

fn present_fields(o: &ObstacleSpec) -> Vec<&'static str> {
    [
        ("center", o.center.is_some()),
        ("size", o.size.is_some()),
        ("yaw_deg", o.yaw_deg.is_some()),
        ("radius", o.radius.is_some()),
        ("height", o.height.is_some()),
        ("hole_size", o.hole_size.is_some()),
        ("hole_center", o.hole_center.is_some()),
        ("parts", o.parts.is_some()),
        ("file", o.file.is_some()),
        ("vertices", o.vertices.is_some()),
        ("triangles", o.triangles.is_some()),
        ("scale", o.scale.is_some()),
    ]
    .into_iter()
    .filter(|(_, p)| *p)
    .map(|(n, _)| n)
    .collect()
}

fn build_obstacle(f: &str, i: usize, o: &ObstacleSpec) -> Result<Obstacle, SceneError> {
    let field = format!("obstacle[{i}]");
    let mut parts = Vec::new();
    shape_primitives(f, &field, o, true, &mut parts)?;
    let motion = match &o.motion {
        None => Motion::Static,
        Some(m) => build_motion(f, &format!("{field}.motion"), m)?,
    };
    let name = o.name.clone().unwrap_or_else(|| format!("obstacle-{i}"));
    Ok(Obstacle::new(name, parts, o.known.unwrap_or(true), motion))
}

fn check_range(
    f: &str,
    field: &str,
    v: &[f64],
    ok: impl Fn(f64) -> bool,
    allowed: &str,
) -> Result<(), SceneError> {
    if v.iter().all(|&x| x.is_finite() && ok(x)) {
        Ok(())
    } else {
        let got = if v.len() == 1 {
            format!("{}", v[0])
        } else {
            format!("{v:?}")
        };
        Err(invalid(f, field, format!("must be {allowed}, got {got}")))
    }
}

fn shape_primitives(
    f: &str,
    field: &str,
    o: &ObstacleSpec,
    top: bool,
    out: &mut Vec<Primitive>,
) -> Result<(), SceneError> {
    let allowed = shape_fields(&o.shape).ok_or_else(|| {
        invalid(
            f,
            format!("{field}.shape"),
            format!(
                "`{}` is not a shape (allowed: box, sphere, cylinder, box_with_hole, mesh, compound)",
                o.shape
            ),
        )
    })?;
    for p in present_fields(o) {
        if !allowed.contains(&p) {
            return Err(invalid(
                f,
                format!("{field}.{p}"),
                format!(
                    "does not belong to shape `{}` (its fields: {})",
                    o.shape,
                    allowed.join(", ")
                ),
            ));
        }
    }
    if !top {
        for (name, present) in [
            ("name", o.name.is_some()),
            ("known", o.known.is_some()),
            ("motion", o.motion.is_some()),
        ] {
            if present {
                return Err(invalid(
                    f,
                    format!("{field}.{name}"),
                    "belongs on the top-level obstacle, not on a part of a compound",
                ));
            }
        }
    }
    let size_allowed = format!("> 0 and <= {SIZE_MAX_M} m");
    let positive = |name: &str, v: &[f64]| {
        check_range(
            f,
            &format!("{field}.{name}"),
            v,
            |x| x > 0.0 && x <= SIZE_MAX_M,
            &size_allowed,
        )
    };
    let required = |name: &str| {
        invalid(
            f,
            format!("{field}.{name}"),
            format!("is required for shape `{}`", o.shape),
        )
    };
    let center = || -> Result<Vec3, SceneError> {
        let c = o.center.ok_or_else(|| required("center"))?;
        check_range(
            f,
            &format!("{field}.center"),
            &c,
            |x| x.abs() <= COORD_MAX_M,
            &format!("finite with |x| <= {COORD_MAX_M} m"),
        )?;
        Ok(vec3(c))
    };
    let one = |name: &str, v: Option<f64>| -> Result<f64, SceneError> {
        let v = v.ok_or_else(|| required(name))?;
        positive(name, &[v])?;
        Ok(v)
    };
    let size_yaw = || -> Result<([f64; 3], f64), SceneError> {
        let size = o.size.ok_or_else(|| required("size"))?;
        positive("size", &size)?;
        let yaw = o.yaw_deg.unwrap_or(0.0);
        check_range(
            f,
            &format!("{field}.yaw_deg"),
            &[yaw],
            |x| x.abs() <= 360.0,
            "in [-360, 360] deg",
        )?;
        Ok((size, yaw))
    };
    match o.shape.as_str() {
        "box" => {
            let center = center()?;
            let (size, yaw) = size_yaw()?;
            out.push(Primitive::Cuboid {
                center,
                half: vec3(size) * 0.5,
                yaw: yaw.to_radians(),
            });
        }
        "sphere" => out.push(Primitive::Sphere {
            center: center()?,
            radius: one("radius", o.radius)?,
        }),
        "cylinder" => out.push(Primitive::Cylinder {
            center: center()?,
            radius: one("radius", o.radius)?,
            half_height: one("height", o.height)? * 0.5,
        }),
        "box_with_hole" => {
            let center = center()?;
            let (size, yaw) = size_yaw()?;
            let hole = o.hole_size.ok_or_else(|| required("hole_size"))?;
            positive("hole_size", &hole)?;
            let hc = o.hole_center.unwrap_or([0.0, 0.0]);
            check_range(
                f,
                &format!("{field}.hole_center"),
                &hc,
                |x| x.abs() <= SIZE_MAX_M,
                &format!("finite with |x| <= {SIZE_MAX_M} m"),
            )?;
            let (y0, y1) = (hc[0] - hole[0] / 2.0, hc[0] + hole[0] / 2.0);
            let (z0, z1) = (hc[1] - hole[1] / 2.0, hc[1] + hole[1] / 2.0);
            let (hy, hz) = (size[1] / 2.0, size[2] / 2.0);
            if y0 <= -hy || y1 >= hy || z1 > hz || z0 < -hz {
                // The size alone fits the face: then the centre puts the hole outside it.
                let fits = hole[0] < size[1] && hole[1] <= size[2];
                let (name, what) = if fits {
                    (
                        "hole_center",
                        format!(
                            "{hc:?} puts the {}×{} m hole outside the box face: the hole must \
                             lie strictly inside along y (|y| < {}) and within the box along z \
                             (|z| <= {}); it may reach the bottom or top face, making a doorway",
                            hole[0],
                            hole[1],
                            hy - hole[0] / 2.0,
                            hz - hole[1] / 2.0
                        ),
                    )
                } else {
                    (
                        "hole_size",
                        format!(
                            "{hole:?} does not fit inside the box face ({} × {} m): the width must be \
                             below size[1] and the height at most size[2]",
                            size[1], size[2]
                        ),
                    )
                };
                return Err(invalid(f, format!("{field}.{name}"), what));
            }
            hole_parts(center, size, yaw.to_radians(), (y0, y1), (z0, z1), out);
        }
        "mesh" => out.push(mesh_primitive(f, field, o)?),
        "compound" => {
            let parts = o.parts.as_ref().ok_or_else(|| required("parts"))?;
            if parts.is_empty() || parts.len() > PARTS_MAX {
                return Err(invalid(
                    f,
                    format!("{field}.parts"),
                    format!(
                        "must list at least one part and at most {PARTS_MAX}, got {}",
                        parts.len()
                    ),
                ));
            }
            for (j, p) in parts.iter().enumerate() {
                if p.shape == "compound" {
                    return Err(invalid(
                        f,
                        format!("{field}.parts[{j}].shape"),
                        "a part cannot itself be a compound (allowed: box, sphere, cylinder, box_with_hole, mesh)",
                    ));
                }
                shape_primitives(f, &format!("{field}.parts[{j}]"), p, false, out)?;
            }
        }
        _ => unreachable!("shape checked above"),
    }
    Ok(())
}

/// The path of a mesh file named in scene file `scene_file`: `builtin:NAME` as it is, an
/// absolute path as it is, a relative one from the scene file's folder (when the scene is a
/// file; from the working folder otherwise).
fn mesh_path(scene_file: &str, file: &str) -> String {
    let p = std::path::Path::new(file);
    if file.starts_with("builtin:") || p.is_absolute() {
        return file.to_string();
    }
    let scene = std::path::Path::new(scene_file);
    match scene.parent() {
        Some(dir) if scene.is_file() && !dir.as_os_str().is_empty() => {
            dir.join(p).to_string_lossy().into_owned()
        }
        _ => file.to_string(),
    }
}

/// A `shape = "mesh"` obstacle or part: its file (or inline vertices and triangles), scaled,
/// yawed and moved; every problem named by its field.
fn mesh_primitive(f: &str, field: &str, o: &ObstacleSpec) -> Result<Primitive, SceneError> {
    use crate::world::mesh::{read_mesh_file, Mesh, MeshSource, TriMesh, MESH_TRIANGLES_MAX};
    let scale = o.scale.unwrap_or([1.0; 3]);
    check_range(
        f,
        &format!("{field}.scale"),
        &scale,
        |x| x > 0.0 && x <= SIZE_MAX_M,
        &format!("> 0 and <= {SIZE_MAX_M} per axis"),
    )?;
    let center = o.center.unwrap_or([0.0; 3]);
    check_range(
        f,
        &format!("{field}.center"),
        &center,
        |x| x.abs() <= COORD_MAX_M,
        &format!("finite with |x| <= {COORD_MAX_M} m"),
    )?;
    let yaw = o.yaw_deg.unwrap_or(0.0);
    check_range(
        f,
        &format!("{field}.yaw_deg"),
        &[yaw],
        |x| x.abs() <= 360.0,
        "in [-360, 360] deg",
    )?;
    let (scale, center, yaw) = (vec3(scale), vec3(center), yaw.to_radians());
    let (source, raw, tris, what) = match (&o.file, &o.vertices, &o.triangles) {
        (Some(file), None, None) => {
            let path = mesh_path(f, file);
            let (v, t) = read_mesh_file(&path)
                .map_err(|e| invalid(f, format!("{field}.file"), e.to_string()))?;
            let source = MeshSource::File {
                file: path,
                scale,
                center,
                yaw,
            };
            (source, v, t, "file")
        }
        (None, Some(v), Some(t)) => {
            let mut tris = Vec::with_capacity(t.len());
            for (k, tri) in t.iter().enumerate() {
                if tri.iter().any(|&i| i >= v.len() as u64) {
                    return Err(invalid(
                        f,
                        format!("{field}.triangles[{k}]"),
                        format!(
                            "{tri:?} refers to a vertex that does not exist (there are {}                              vertices, indexed from 0)",
                            v.len()
                        ),
                    ));
                }
                tris.push(tri.map(|i| i as u32));
            }
            // Written back as placed vertices, without the transform.
            (
                MeshSource::Inline,
                v.iter().copied().map(vec3).collect(),
                tris,
                "vertices",
            )
        }
        (None, None, _) => {
            return Err(invalid(
                f,
                format!("{field}.file"),
                "is required for shape `mesh` (or give `vertices` and `triangles`)",
            ))
        }
        (None, Some(_), None) => {
            return Err(invalid(
                f,
                format!("{field}.triangles"),
                "is required with `vertices`",
            ))
        }
        (Some(_), _, _) => {
            return Err(invalid(
                f,
                format!("{field}.file"),
                "give either `file` or `vertices` and `triangles`, not both",
            ))
        }
    };
    let placed = Mesh::place(&raw, scale, center, yaw);
    for (index, v) in placed.iter().enumerate() {
        if v.is_finite() && v.abs().max_element() > COORD_MAX_M {
            let e = crate::world::MeshError::OutOfRange {
                index,
                value: v.to_array(),
                max: COORD_MAX_M,
            };
            return Err(invalid(f, format!("{field}.{what}"), e.to_string()));
        }
    }
    let shape = TriMesh::new(&placed, &tris, MESH_TRIANGLES_MAX)
        .map_err(|e| invalid(f, format!("{field}.{what}"), e.to_string()))?;
    Ok(Primitive::Mesh(std::sync::Arc::new(Mesh { source, shape })))
}

/// A box with a rectangular through-hole along its x axis, as up to four boxes (left, right,
/// below, above the hole), in the box frame then yawed.
fn hole_parts(
    c: Vec3,
    size: [f64; 3],
    yaw: f64,
    y: (f64, f64),
    z: (f64, f64),
    out: &mut Vec<Primitive>,
) {
    let (hx, hy, hz) = (size[0] / 2.0, size[1] / 2.0, size[2] / 2.0);
    let rot = crate::world::shapes::yaw_matrix(yaw);
    let mut push = |y0: f64, y1: f64, z0: f64, z1: f64| {
        if y1 - y0 > 1e-9 && z1 - z0 > 1e-9 {
            let local = Vec3::new(0.0, (y0 + y1) / 2.0, (z0 + z1) / 2.0);
            out.push(Primitive::Cuboid {
                center: c + rot * local,
                half: Vec3::new(hx, (y1 - y0) / 2.0, (z1 - z0) / 2.0),
                yaw,
            });
        }
    };
    push(-hy, y.0, -hz, hz); // one side
    push(y.1, hy, -hz, hz); // other side
    push(y.0, y.1, -hz, z.0); // below the hole
    push(y.0, y.1, z.1, hz); // above the hole
}

fn build_motion(f: &str, field: &str, m: &MotionSpec) -> Result<Motion, SceneError> {
    let allowed: &[&str] = match m.kind.as_str() {
        "static" => &[],
        "linear" => &["start_time", "end_time", "velocity"],
        "waypoints" => &["times", "offsets"],
        "periodic" => &["amplitude", "period", "phase_deg"],
        "crossing" => &["at_time", "velocity", "start_time", "end_time", "offset"],
        _ => {
            return Err(invalid(
                f,
                format!("{field}.kind"),
                format!(
                    "`{}` is not a motion (allowed: static, linear, waypoints, periodic, crossing)",
                    m.kind
                ),
            ))
        }
    };
    let present = [
        ("start_time", m.start_time.is_some()),
        ("end_time", m.end_time.is_some()),
        ("velocity", m.velocity.is_some()),
        ("times", m.times.is_some()),
        ("offsets", m.offsets.is_some()),
        ("amplitude", m.amplitude.is_some()),
        ("period", m.period.is_some()),
        ("phase_deg", m.phase_deg.is_some()),
        ("at_time", m.at_time.is_some()),
        ("offset", m.offset.is_some()),
    ];
    for (name, p) in present {
        if p && !allowed.contains(&name) {
            return Err(invalid(
                f,
                format!("{field}.{name}"),
                format!(
                    "does not belong to motion `{}` (its fields: {})",
                    m.kind,
                    if allowed.is_empty() {
                        "none".to_string()
                    } else {
                        allowed.join(", ")
                    }
                ),
            ));
        }
    }
    let required = |name: &str| {
        invalid(
            f,
            format!("{field}.{name}"),
            format!("is required for motion `{}`", m.kind),
        )
    };
    let req = |name: &str, v: Option<f64>| v.ok_or_else(|| required(name));
    let req3 = |name: &str, v: Option<[f64; 3]>| v.map(vec3).ok_or_else(|| required(name));
    Ok(match m.kind.as_str() {
        "static" => Motion::Static,
        "linear" => Motion::Linear {
            start_time: req("start_time", m.start_time)?,
            end_time: req("end_time", m.end_time)?,
            velocity: req3("velocity", m.velocity)?,
        },
        "waypoints" => Motion::Waypoints {
            times: m.times.clone().ok_or_else(|| required("times"))?,
            offsets: m
                .offsets
                .as_ref()
                .ok_or_else(|| required("offsets"))?
                .iter()
                .copied()
                .map(vec3)
                .collect(),
        },
        "periodic" => {
            let phase = m.phase_deg.unwrap_or(0.0);
            check_range(
                f,
                &format!("{field}.phase_deg"),
                &[phase],
                |x| x.abs() <= 360.0,
                "in [-360, 360] deg",
            )?;
            Motion::Periodic {
                amplitude: req3("amplitude", m.amplitude)?,
                period: req("period", m.period)?,
                phase: phase.to_radians(),
            }
        }
        "crossing" => Motion::Crossing {
            at_time: req("at_time", m.at_time)?,
            velocity: req3("velocity", m.velocity)?,
            start_time: req("start_time", m.start_time)?,
            end_time: req("end_time", m.end_time)?,
            offset: m.offset.map(vec3).unwrap_or(Vec3::ZERO),
            anchor: Vec3::ZERO,
        },
        _ => unreachable!("kind checked above"),
    })
}

/// The degrees `d` with `d.to_radians() == rad` exactly when there is one within a few ulps
/// of `rad.to_degrees()` (always so for angles that were given in degrees), so that writing a
/// scene and reading it back gives the same radians.
pub(crate) fn exact_degrees(rad: f64) -> f64 {
    let d0 = rad.to_degrees();
    if !d0.is_finite() || d0.to_radians() == rad {
        return d0;
    }
    let (mut up, mut down) = (d0, d0);
    for _ in 0..8 {
        up = up.next_up();
        down = down.next_down();
        if up.to_radians() == rad {
            return up;
        }
        if down.to_radians() == rad {
            return down;
        }
    }
    d0
}

fn primitive_spec(p: &Primitive) -> ObstacleSpec {
    match *p {
        Primitive::Cuboid { center, half, yaw } => ObstacleSpec {
            shape: "box".into(),
            center: Some(center.to_array()),
            size: Some((half * 2.0).to_array()),
            yaw_deg: (yaw != 0.0).then(|| exact_degrees(yaw)),
            ..Default::default()
        },
        Primitive::Sphere { center, radius } => ObstacleSpec {
            shape: "sphere".into(),
            center: Some(center.to_array()),
            radius: Some(radius),
            ..Default::default()
        },
        Primitive::Cylinder {
            center,
            radius,
            half_height,
        } => ObstacleSpec {
            shape: "cylinder".into(),
            center: Some(center.to_array()),
            radius: Some(radius),
            height: Some(half_height * 2.0),
            ..Default::default()
        },
        Primitive::Mesh(ref m) => match &m.source {
            crate::world::MeshSource::File {
                file,
                scale,
                center,
                yaw,
            } => ObstacleSpec {
                shape: "mesh".into(),
                file: Some(file.clone()),
                scale: (*scale != Vec3::ONE).then(|| scale.to_array()),
                center: (*center != Vec3::ZERO).then(|| center.to_array()),
                yaw_deg: (*yaw != 0.0).then(|| exact_degrees(*yaw)),
                ..Default::default()
            },
            crate::world::MeshSource::Inline => ObstacleSpec {
                shape: "mesh".into(),
                vertices: Some(m.shape.vertices().iter().map(|v| v.to_array()).collect()),
                triangles: Some(
                    m.shape
                        .indices()
                        .iter()
                        .map(|t| t.map(|i| i as u64))
                        .collect(),
                ),
                ..Default::default()
            },
        },
    }
}

fn motion_spec(m: &Motion) -> Option<MotionSpec> {
    let a = |v: Vec3| Some(v.to_array());
    Some(match m {
        Motion::Static => return None,
        Motion::Linear {
            start_time,
            end_time,
            velocity,
        } => MotionSpec {
            kind: "linear".into(),
            start_time: Some(*start_time),
            end_time: Some(*end_time),
            velocity: a(*velocity),
            ..Default::default()
        },
        Motion::Waypoints { times, offsets } => MotionSpec {
            kind: "waypoints".into(),
            times: Some(times.clone()),
            offsets: Some(offsets.iter().map(|o| o.to_array()).collect()),
            ..Default::default()
        },
        Motion::Periodic {
            amplitude,
            period,
            phase,
        } => MotionSpec {
            kind: "periodic".into(),
            amplitude: a(*amplitude),
            period: Some(*period),
            phase_deg: (*phase != 0.0).then(|| exact_degrees(*phase)),
            ..Default::default()
        },
        Motion::Crossing {
            at_time,
            velocity,
            start_time,
            end_time,
            offset,
            ..
        } => MotionSpec {
            kind: "crossing".into(),
            at_time: Some(*at_time),
            velocity: a(*velocity),
            start_time: Some(*start_time),
            end_time: Some(*end_time),
            offset: (*offset != Vec3::ZERO).then(|| offset.to_array()),
            ..Default::default()
        },
    })
}

fn obstacle_spec(o: &Obstacle) -> ObstacleSpec {
    let parts = o.parts();
    let mut spec = if parts.len() == 1 {
        primitive_spec(&parts[0])
    } else {
        ObstacleSpec {
            shape: "compound".into(),
            parts: Some(parts.iter().map(primitive_spec).collect()),
            ..Default::default()
        }
    };
    spec.name = Some(o.name.clone());
    spec.known = (!o.known).then_some(false);
    spec.motion = motion_spec(&o.motion);
    spec
}

impl Scene {
    /// The scene in its TOML form: every field written out (defaults included), each obstacle
    /// as its primitives (a box with a hole becomes a compound of boxes). Reading it back
    /// gives an equal scene. Angles are written in degrees: an angle that was given in degrees
    /// (a file, [`super::SceneBuilder::yaw_deg`], [`Obstacle::cuboid`], [`Motion::periodic`])
    /// reads back bit for bit; an arbitrary radian value set by hand may come back one ulp
    /// off. A crossing motion's anchor is not written: it is resolved again when the scene is
    /// prepared.
    pub fn to_spec(&self) -> SceneSpec {
        SceneSpec {
            name: self.name.clone(),
            description: self.description.clone(),
            bounds: self.bounds,
            start: self.start.to_array(),
            goal: self.goal.to_array(),
            yaw_deg: exact_degrees(self.yaw),
            duration: self.duration,
            controllers: self.controllers.iter().map(|k| k.to_string()).collect(),
            planner: self.planner.clone(),
            sim: self.sim.clone(),
            vehicle: self.vehicle,
            control: self.control.clone(),
            sensing: self.sensing.clone(),
            governor: self.governor.clone(),
            replan: self.replan.clone(),
            disturbances: self
                .disturbances
                .iter()
                .map(super::disturbance::to_spec)
                .collect(),
            obstacles: self.world.obstacles.iter().map(obstacle_spec).collect(),
        }
    }

    /// The scene as TOML text that [`super::parse`] reads back into an equal scene: what
    /// `scene.toml` of a results folder holds, for scenes from files and built in code alike.
    ///
    /// # Errors
    /// [`SceneError::Invalid`] (field `(toml)`) when a value has no TOML form: a non-finite
    /// number, or a seed above `i64::MAX` (a valid scene has neither).
    pub fn to_toml(&self) -> Result<String, SceneError> {
        let head = format!(
            "# quadnav scene `{}` (every field written out; units: m, s, deg, kg, N)\n",
            self.name
        );
        self.to_spec()
            .to_toml(TomlForm::Complete)
            .map(|t| head + &t)
            .map_err(|e| invalid(&self.source, "(toml)", e.to_string()))
    }
}

/// With the `serde` feature: a scene serializes as its TOML form ([`Scene::to_spec`]).
#[cfg(feature = "serde")]
impl serde::Serialize for Scene {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.to_spec().serialize(serializer)
    }
}

/// With the `serde` feature: a scene deserializes from its TOML form and is validated
/// ([`Scene::validate`], default limits); the error names the field.
#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for Scene {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let spec = SceneSpec::deserialize(deserializer)?;
        let file = "deserialized";
        let mut ck = Checks::new(file);
        let scene = from_spec(spec, file, toml::Table::new(), &mut ck);
        scene.check_into(&mut ck);
        match ck.into_errors().into_iter().next() {
            None => Ok(scene),
            Some(e) => Err(serde::de::Error::custom(e)),
        }
    }
}
