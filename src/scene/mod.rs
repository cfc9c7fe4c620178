//! Scenes: TOML files describing bounds, start, goal, timing, obstacles, disturbances and every
//! parameter. The three scenes of the thesis (§6.2) are built in; users copy one as a template
//! (`quadnav scene show office`).
//!
//! Loading goes: text → TOML table → `--set key=value` overrides → typed [`spec::SceneSpec`]
//! (unknown fields rejected) → validated [`Scene`]. Every error names the file, the field and
//! what is allowed.

pub mod spec;

use crate::control::{ControlConfig, ControllerSpec, Coupling};
use crate::math::Vec3;
use crate::planning::{Bounds, PlannerConfig};
use crate::sim::{Disturbance, SimConfig};
use crate::vehicle::{MixerConfig, VehicleParams};
use crate::world::{Motion, Obstacle, Primitive, World};
use spec::{MotionSpec, ObstacleSpec, SceneSpec};

/// The built-in scenes: name and TOML text.
pub const BUILTIN: [(&str, &str); 3] = [
    ("office", include_str!("../../scenes/office.toml")),
    ("outdoor", include_str!("../../scenes/outdoor.toml")),
    ("moving", include_str!("../../scenes/moving.toml")),
];

/// Why a scene could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read the scene file: {source}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The name is neither a built-in scene nor an existing file.
    #[error(
        "`{0}` is neither a built-in scene (office, outdoor, moving) nor a scene file that exists"
    )]
    Unknown(String),
    /// A field is missing, malformed or out of its allowed range.
    #[error("{file}: field `{field}`: {message}")]
    Invalid {
        /// The file (or `built-in NAME`).
        file: String,
        /// Dotted path of the field, e.g. `obstacle[3].radius`.
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
}

/// A validated scene, ready to plan and fly.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Where it came from (file path or `built-in NAME`).
    pub source: String,
    /// Planner workspace (m).
    pub bounds: Bounds,
    /// Start (m).
    pub start: Vec3,
    /// Goal (m).
    pub goal: Vec3,
    /// Yaw reference (rad).
    pub yaw: f64,
    /// Reference duration t_d (s).
    pub duration: f64,
    /// Controllers `compare` flies by default.
    pub controllers: Vec<ControllerSpec>,
    /// Planner settings.
    pub planner: PlannerConfig,
    /// Simulation settings.
    pub sim: SimConfig,
    /// Vehicle.
    pub vehicle: VehicleParams,
    /// Controller parameters.
    pub control: ControlConfig,
    /// Disturbances.
    pub disturbances: Vec<Disturbance>,
    /// Obstacles.
    pub world: World,
    /// Online replanning (`[replan]`).
    pub replan: crate::replan::ReplanConfig,
    /// The scene as a TOML table after overrides (for recording with results).
    pub table: toml::Table,
}

/// `key=value` overrides as [`load`] and [`parse`] take them: `[]`, `["planner.seed=3"]`,
/// `&["a=1".to_string()]`, a `&[&str]` or `&[String]` slice, a `Vec<String>` or `Vec<&str>`.
///
/// By-value arrays are arrays of `&str` (so that an empty `[]` needs no annotation); arrays of
/// `String` are taken by reference.
pub trait IntoOverrides {
    /// The overrides as owned strings, in order (later ones win).
    fn into_overrides(self) -> Vec<String>;
}

impl<const N: usize> IntoOverrides for [&str; N] {
    fn into_overrides(self) -> Vec<String> {
        self.iter().map(|s| s.to_string()).collect()
    }
}

impl<const N: usize> IntoOverrides for &[String; N] {
    fn into_overrides(self) -> Vec<String> {
        self.to_vec()
    }
}

impl IntoOverrides for &[&str] {
    fn into_overrides(self) -> Vec<String> {
        self.iter().map(|s| s.to_string()).collect()
    }
}

impl IntoOverrides for &[String] {
    fn into_overrides(self) -> Vec<String> {
        self.to_vec()
    }
}

impl IntoOverrides for Vec<String> {
    fn into_overrides(self) -> Vec<String> {
        self
    }
}

impl IntoOverrides for &Vec<String> {
    fn into_overrides(self) -> Vec<String> {
        self.clone()
    }
}

impl IntoOverrides for Vec<&str> {
    fn into_overrides(self) -> Vec<String> {
        self.into_iter().map(str::to_string).collect()
    }
}

/// Loads a scene by built-in name or path, applying `key=value` overrides.
pub fn load(
    name_or_path: impl AsRef<str>,
    overrides: impl IntoOverrides,
) -> Result<Scene, SceneError> {
    let name_or_path = name_or_path.as_ref();
    let overrides = overrides.into_overrides();
    if let Some((name, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
        return parse(text, &format!("built-in {name}"), overrides);
    }
    let path = std::path::Path::new(name_or_path);
    if !path.exists() {
        return Err(SceneError::Unknown(name_or_path.to_string()));
    }
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        file: name_or_path.to_string(),
        source,
    })?;
    parse(&text, name_or_path, overrides)
}

/// The TOML text of a built-in scene.
pub fn builtin_text(name: &str) -> Option<&'static str> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

fn invalid(file: &str, field: impl Into<String>, message: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        file: file.to_string(),
        field: field.into(),
        message: message.into(),
    }
}

/// Parses scene text (`file` names it in errors) with `key=value` overrides.
pub fn parse(text: &str, file: &str, overrides: impl IntoOverrides) -> Result<Scene, SceneError> {
    let overrides = overrides.into_overrides();
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        invalid(
            file,
            "(syntax)",
            e.to_string().trim_end().replace('\n', " | "),
        )
    })?;
    for o in &overrides {
        apply_override(&mut table, o).map_err(|(field, message)| invalid(file, field, message))?;
    }
    let de = toml::Value::Table(table.clone());
    let spec: SceneSpec = serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." || path.is_empty() {
            "(top level)".to_string()
        } else {
            path
        };
        let message = e.into_inner().to_string();
        invalid(
            file,
            field,
            message.split_whitespace().collect::<Vec<_>>().join(" "),
        )
    })?;
    build(spec, file, table)
}

/// Applies one `key=value` override (`key` dotted, numeric segments index arrays of tables;
/// `value` a TOML value, or a bare string).
fn apply_override(table: &mut toml::Table, o: &str) -> Result<(), (String, String)> {
    let (key, value) = o.split_once('=').ok_or_else(|| {
        (
            o.to_string(),
            "an override must be KEY=VALUE, e.g. control.vrf.k_r=4 or planner.seed=3".to_string(),
        )
    })?;
    let key = key.trim();
    let value = value.trim();
    let parsed: toml::Value = match format!("v = {value}").parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(value.to_string())),
        Err(_) => toml::Value::String(value.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err((key.to_string(), "empty segment in the key".into()));
    }
    let mut root = toml::Value::Table(std::mem::take(table));
    let res = set_path(&mut root, &parts, 0, parsed);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    res
}

fn set_path(
    cur: &mut toml::Value,
    parts: &[&str],
    i: usize,
    value: toml::Value,
) -> Result<(), (String, String)> {
    let seg = parts[i];
    let last = i + 1 == parts.len();
    let here = || parts[..=i].join(".");
    let next: &mut toml::Value = match cur {
        toml::Value::Table(t) => {
            if last {
                t.insert(seg.to_string(), value);
                return Ok(());
            }
            t.entry(seg.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        }
        toml::Value::Array(a) => {
            let n = a.len();
            let idx: usize = seg.parse().map_err(|_| {
                (
                    here(),
                    format!("`{seg}` must be an index into an array of {n} items"),
                )
            })?;
            let item = a.get_mut(idx).ok_or_else(|| {
                (
                    here(),
                    format!("index {idx} out of range (array has {n} items)"),
                )
            })?;
            if last {
                *item = value;
                return Ok(());
            }
            item
        }
        _ => {
            return Err((
                parts[..i].join("."),
                "is a value, not a table: cannot set a field inside it".to_string(),
            ))
        }
    };
    set_path(next, parts, i + 1, value)
}

fn vec3(a: [f64; 3]) -> Vec3 {
    Vec3::from_array(a)
}

fn check_finite(file: &str, field: &str, v: &[f64]) -> Result<(), SceneError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(invalid(file, field, "must be finite numbers"))
    }
}

fn check_positive(file: &str, field: &str, v: &[f64]) -> Result<(), SceneError> {
    if v.iter().all(|x| x.is_finite() && *x > 0.0) {
        Ok(())
    } else {
        Err(invalid(
            file,
            field,
            format!("must be finite and > 0, got {v:?}"),
        ))
    }
}

fn check_nonneg(file: &str, field: &str, v: &[f64]) -> Result<(), SceneError> {
    if v.iter().all(|x| x.is_finite() && *x >= 0.0) {
        Ok(())
    } else {
        Err(invalid(
            file,
            field,
            format!("must be finite and >= 0, got {v:?}"),
        ))
    }
}

fn build(spec: SceneSpec, file: &str, table: toml::Table) -> Result<Scene, SceneError> {
    let f = file;
    if spec.name.trim().is_empty()
        || !spec
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return Err(invalid(
            f,
            "name",
            format!(
                "`{}`: must be non-empty and use only letters, digits, '-' and '_' (it names the output folder)",
                spec.name
            ),
        ));
    }
    check_finite(f, "start", &spec.start)?;
    check_finite(f, "goal", &spec.goal)?;
    check_finite(f, "yaw_deg", &[spec.yaw_deg])?;
    check_positive(f, "duration", &[spec.duration])?;
    let start = vec3(spec.start);
    let goal = vec3(spec.goal);
    if !spec.bounds.contains(start) {
        return Err(invalid(f, "start", "must lie inside bounds"));
    }
    if !spec.bounds.contains(goal) {
        return Err(invalid(f, "goal", "must lie inside bounds"));
    }
    if spec.bounds.min.z < 0.0 {
        return Err(invalid(
            f,
            "bounds.min",
            "z must be >= 0: the ground z = 0 bounds the workspace",
        ));
    }
    let mut controllers = Vec::new();
    for (i, c) in spec.controllers.iter().enumerate() {
        let k: ControllerSpec = c.parse().map_err(|e: crate::control::UnknownController| {
            invalid(f, format!("controllers[{i}]"), e.to_string())
        })?;
        controllers.push(k);
    }
    if controllers.is_empty() {
        return Err(invalid(
            f,
            "controllers",
            "must name at least one controller",
        ));
    }
    spec.planner.validate().map_err(|e| match e {
        crate::planning::PlanError::InvalidConfig { field, message } => {
            invalid(f, format!("planner.{field}"), message)
        }
        other => invalid(f, "planner", other.to_string()),
    })?;

    // [sim]
    let s = &spec.sim;
    check_positive(f, "sim.physics_rate_hz", &[s.physics_rate_hz])?;
    check_positive(f, "sim.control_rate_hz", &[s.control_rate_hz])?;
    let ratio = s.physics_rate_hz / s.control_rate_hz;
    if ratio < 1.0 || (ratio - ratio.round()).abs() > 1e-9 {
        return Err(invalid(
            f,
            "sim.control_rate_hz",
            format!(
                "the physics rate ({} Hz) must be a whole multiple of the control rate ({} Hz)",
                s.physics_rate_hz, s.control_rate_hz
            ),
        ));
    }
    check_nonneg(f, "sim.settle_time_s", &[s.settle_time_s])?;
    check_positive(f, "sim.sensing_range_m", &[s.sensing_range_m])?;
    check_positive(f, "sim.goal_tolerance_m", &[s.goal_tolerance_m])?;
    check_positive(f, "sim.divergence_distance_m", &[s.divergence_distance_m])?;
    check_positive(f, "sim.max_speed_mps", &[s.max_speed_mps])?;
    check_positive(f, "sim.arm_length_m", &[s.arm_length_m])?;
    check_positive(f, "sim.yaw_coefficient_m", &[s.yaw_coefficient_m])?;
    check_positive(f, "sim.max_rotor_thrust_n", &[s.max_rotor_thrust_n])?;
    let sim = SimConfig {
        physics_rate_hz: s.physics_rate_hz,
        control_rate_hz: s.control_rate_hz,
        settle_time_s: s.settle_time_s,
        sensing_range_m: s.sensing_range_m,
        goal_tolerance_m: s.goal_tolerance_m,
        divergence_distance_m: s.divergence_distance_m,
        max_speed_mps: s.max_speed_mps,
        mixer: s.mixer.then_some(MixerConfig {
            arm_length: s.arm_length_m,
            yaw_coefficient: s.yaw_coefficient_m,
            max_rotor_thrust: s.max_rotor_thrust_n,
        }),
        sensing: spec.sensing.clone(),
    };
    if let Err((field, message)) = spec.sensing.validate() {
        return Err(invalid(f, format!("sensing.{field}"), message));
    }
    if let Err((field, message)) = spec.replan.validate() {
        return Err(invalid(f, format!("replan.{field}"), message));
    }

    // [vehicle]
    let v = &spec.vehicle;
    check_positive(f, "vehicle.mass", &[v.mass])?;
    check_positive(f, "vehicle.inertia", &v.inertia)?;
    check_positive(f, "vehicle.body_size", &v.body_size)?;
    check_positive(f, "vehicle.max_thrust", &[v.max_thrust])?;
    let vehicle = VehicleParams {
        mass: v.mass,
        inertia: vec3(v.inertia),
        body_size: vec3(v.body_size),
        max_thrust: v.max_thrust,
    };
    if vehicle.max_thrust <= vehicle.hover_thrust() {
        return Err(invalid(
            f,
            "vehicle.max_thrust",
            format!(
                "must exceed the weight m g = {:.2} N, or the vehicle cannot hover",
                vehicle.hover_thrust()
            ),
        ));
    }

    validate_control(f, &spec.control, &vehicle)?;

    let mut disturbances = Vec::new();
    for (i, d) in spec.disturbances.iter().enumerate() {
        check_finite(f, &format!("disturbance[{i}].force"), &d.force)?;
        check_finite(f, &format!("disturbance[{i}].start"), &[d.start, d.end])?;
        if d.end <= d.start {
            return Err(invalid(
                f,
                format!("disturbance[{i}].end"),
                format!("must be after start ({} s), got {} s", d.start, d.end),
            ));
        }
        disturbances.push(Disturbance {
            start: d.start,
            end: d.end,
            force: vec3(d.force),
        });
    }

    let mut obstacles = Vec::new();
    for (i, o) in spec.obstacles.iter().enumerate() {
        obstacles.push(build_obstacle(f, i, o)?);
    }
    let world = World::new(obstacles);
    let known = world.known();
    let clear = |p: Vec3| crate::planning::ClearanceQuery::clearance(&known, p);
    if clear(start) < spec.planner.margin {
        return Err(invalid(
            f,
            "start",
            format!(
                "is {:.3} m from the nearest known obstacle; it must be at least planner.margin = {} m",
                clear(start),
                spec.planner.margin
            ),
        ));
    }
    if clear(goal) < spec.planner.margin {
        return Err(invalid(
            f,
            "goal",
            format!(
                "is {:.3} m from the nearest known obstacle; it must be at least planner.margin = {} m",
                clear(goal),
                spec.planner.margin
            ),
        ));
    }

    Ok(Scene {
        name: spec.name,
        description: spec.description,
        source: file.to_string(),
        bounds: spec.bounds,
        start,
        goal,
        yaw: spec.yaw_deg.to_radians(),
        duration: spec.duration,
        controllers,
        planner: spec.planner,
        sim,
        vehicle,
        control: spec.control,
        disturbances,
        world,
        replan: spec.replan,
        table,
    })
}

fn validate_control(f: &str, c: &ControlConfig, v: &VehicleParams) -> Result<(), SceneError> {
    if !(c.max_tilt_deg.is_finite() && c.max_tilt_deg > 0.0 && c.max_tilt_deg < 90.0) {
        return Err(invalid(
            f,
            "control.max_tilt_deg",
            "must be in (0, 90) degrees",
        ));
    }
    check_positive(f, "control.min_thrust", &[c.min_thrust])?;
    check_positive(f, "control.attitude.kp", &c.attitude.kp)?;
    check_positive(f, "control.attitude.kd", &c.attitude.kd)?;
    check_positive(f, "control.pd.kp", &c.pd.kp)?;
    check_positive(f, "control.pd.kd", &c.pd.kd)?;
    check_positive(f, "control.se3.kp", &c.se3.kp)?;
    check_positive(f, "control.se3.kd", &c.se3.kd)?;
    check_positive(f, "control.se3.k_r", &c.se3.k_r)?;
    check_positive(f, "control.se3.k_omega", &c.se3.k_omega)?;
    let imp = &c.impedance;
    check_positive(f, "control.impedance.virtual_mass", &[imp.virtual_mass])?;
    check_positive(f, "control.impedance.stiffness", &imp.stiffness)?;
    check_positive(f, "control.impedance.damping", &imp.damping)?;
    if imp.coupling == Coupling::Thesis && imp.virtual_mass <= v.mass {
        return Err(invalid(
            f,
            "control.impedance.virtual_mass",
            format!(
                "must exceed the vehicle mass ({} kg) with the thesis coupling of eq. (5.9): the \
                 closed loop feels (M_v/m − 1) f_r, so M_v ≤ m would cancel or invert the \
                 repulsion; got {} kg (or set control.impedance.coupling = \"virtual_force\")",
                v.mass, imp.virtual_mass
            ),
        ));
    }
    check_positive(f, "control.srf.k_r", &[c.srf.k_r])?;
    check_positive(f, "control.srf.eta0", &[c.srf.eta0])?;
    check_positive(f, "control.srf.min_distance", &[c.srf.min_distance])?;
    check_positive(f, "control.vrf.k_r", &[c.vrf.k_r])?;
    check_positive(f, "control.vrf.eta0", &[c.vrf.eta0])?;
    check_nonneg(f, "control.vrf.k_m", &[c.vrf.k_m])?;
    check_positive(f, "control.vrf.min_distance", &[c.vrf.min_distance])?;
    if c.srf.min_distance >= c.srf.eta0 {
        return Err(invalid(
            f,
            "control.srf.min_distance",
            "must be below control.srf.eta0",
        ));
    }
    if c.vrf.min_distance >= c.vrf.eta0 {
        return Err(invalid(
            f,
            "control.vrf.min_distance",
            "must be below control.vrf.eta0",
        ));
    }
    check_nonneg(f, "control.safety.alpha1", &[c.safety.alpha1])?;
    check_nonneg(f, "control.safety.alpha2", &[c.safety.alpha2])?;
    check_nonneg(f, "control.safety.k_vd", &[c.safety.k_vd])?;
    if let Err((field, message)) = c.cbf.validate() {
        return Err(invalid(f, format!("control.cbf.{field}"), message));
    }
    Ok(())
}

/// Fields each shape accepts.
fn shape_fields(shape: &str) -> Option<&'static [&'static str]> {
    Some(match shape {
        "box" => &["center", "size", "yaw_deg"],
        "sphere" => &["center", "radius"],
        "cylinder" => &["center", "radius", "height"],
        "box_with_hole" => &["center", "size", "yaw_deg", "hole_size", "hole_center"],
        "compound" => &["parts"],
        _ => return None,
    })
}

fn present_fields(o: &ObstacleSpec) -> Vec<&'static str> {
    let mut v = Vec::new();
    if o.center.is_some() {
        v.push("center");
    }
    if o.size.is_some() {
        v.push("size");
    }
    if o.yaw_deg.is_some() {
        v.push("yaw_deg");
    }
    if o.radius.is_some() {
        v.push("radius");
    }
    if o.height.is_some() {
        v.push("height");
    }
    if o.hole_size.is_some() {
        v.push("hole_size");
    }
    if o.hole_center.is_some() {
        v.push("hole_center");
    }
    if o.parts.is_some() {
        v.push("parts");
    }
    v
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
                "`{}` is not a shape (allowed: box, sphere, cylinder, box_with_hole, compound)",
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
    let need3 = |name: &str, v: Option<[f64; 3]>| -> Result<[f64; 3], SceneError> {
        let v = v.ok_or_else(|| {
            invalid(
                f,
                format!("{field}.{name}"),
                format!("is required for shape `{}`", o.shape),
            )
        })?;
        check_finite(f, &format!("{field}.{name}"), &v)?;
        Ok(v)
    };
    let need1 = |name: &str, v: Option<f64>| -> Result<f64, SceneError> {
        let v = v.ok_or_else(|| {
            invalid(
                f,
                format!("{field}.{name}"),
                format!("is required for shape `{}`", o.shape),
            )
        })?;
        check_positive(f, &format!("{field}.{name}"), &[v])?;
        Ok(v)
    };
    match o.shape.as_str() {
        "box" => {
            let center = vec3(need3("center", o.center)?);
            let size = need3("size", o.size)?;
            check_positive(f, &format!("{field}.size"), &size)?;
            let yaw = o.yaw_deg.unwrap_or(0.0);
            check_finite(f, &format!("{field}.yaw_deg"), &[yaw])?;
            out.push(Primitive::Cuboid {
                center,
                half: vec3(size) * 0.5,
                yaw: yaw.to_radians(),
            });
        }
        "sphere" => out.push(Primitive::Sphere {
            center: vec3(need3("center", o.center)?),
            radius: need1("radius", o.radius)?,
        }),
        "cylinder" => out.push(Primitive::Cylinder {
            center: vec3(need3("center", o.center)?),
            radius: need1("radius", o.radius)?,
            half_height: need1("height", o.height)? * 0.5,
        }),
        "box_with_hole" => {
            let center = vec3(need3("center", o.center)?);
            let size = need3("size", o.size)?;
            check_positive(f, &format!("{field}.size"), &size)?;
            let yaw = o.yaw_deg.unwrap_or(0.0);
            check_finite(f, &format!("{field}.yaw_deg"), &[yaw])?;
            let hole = o.hole_size.ok_or_else(|| {
                invalid(
                    f,
                    format!("{field}.hole_size"),
                    "is required for shape `box_with_hole`",
                )
            })?;
            check_positive(f, &format!("{field}.hole_size"), &hole)?;
            let hc = o.hole_center.unwrap_or([0.0, 0.0]);
            check_finite(f, &format!("{field}.hole_center"), &hc)?;
            let (y0, y1) = (hc[0] - hole[0] / 2.0, hc[0] + hole[0] / 2.0);
            let (z0, z1) = (hc[1] - hole[1] / 2.0, hc[1] + hole[1] / 2.0);
            let (hy, hz) = (size[1] / 2.0, size[2] / 2.0);
            if y0 <= -hy || y1 >= hy || z1 > hz || z0 < -hz {
                return Err(invalid(
                    f,
                    format!("{field}.hole_size"),
                    "the hole must lie inside the box face: strictly inside along y, within the \
                     box along z (it may reach the bottom or top face, making a doorway)",
                ));
            }
            hole_parts(center, size, yaw.to_radians(), (y0, y1), (z0, z1), out);
        }
        "compound" => {
            let parts = o.parts.as_ref().ok_or_else(|| {
                invalid(
                    f,
                    format!("{field}.parts"),
                    "is required for shape `compound`",
                )
            })?;
            if parts.is_empty() {
                return Err(invalid(
                    f,
                    format!("{field}.parts"),
                    "must list at least one part",
                ));
            }
            for (j, p) in parts.iter().enumerate() {
                if p.shape == "compound" {
                    return Err(invalid(
                        f,
                        format!("{field}.parts[{j}].shape"),
                        "a part cannot itself be a compound (allowed: box, sphere, cylinder, box_with_hole)",
                    ));
                }
                shape_primitives(f, &format!("{field}.parts[{j}]"), p, false, out)?;
            }
        }
        _ => unreachable!("shape checked above"),
    }
    Ok(())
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
    let req = |name: &str, v: Option<f64>| -> Result<f64, SceneError> {
        let v = v.ok_or_else(|| {
            invalid(
                f,
                format!("{field}.{name}"),
                format!("is required for motion `{}`", m.kind),
            )
        })?;
        check_finite(f, &format!("{field}.{name}"), &[v])?;
        Ok(v)
    };
    let req3 = |name: &str, v: Option<[f64; 3]>| -> Result<Vec3, SceneError> {
        let v = v.ok_or_else(|| {
            invalid(
                f,
                format!("{field}.{name}"),
                format!("is required for motion `{}`", m.kind),
            )
        })?;
        check_finite(f, &format!("{field}.{name}"), &v)?;
        Ok(vec3(v))
    };
    let window = |start: f64, end: f64| -> Result<(), SceneError> {
        if end <= start {
            Err(invalid(
                f,
                format!("{field}.end_time"),
                format!("must be after start_time ({start} s), got {end} s"),
            ))
        } else {
            Ok(())
        }
    };
    Ok(match m.kind.as_str() {
        "static" => Motion::Static,
        "linear" => {
            let (start_time, end_time) = (
                req("start_time", m.start_time)?,
                req("end_time", m.end_time)?,
            );
            window(start_time, end_time)?;
            Motion::Linear {
                start_time,
                end_time,
                velocity: req3("velocity", m.velocity)?,
            }
        }
        "waypoints" => {
            let times = m.times.clone().ok_or_else(|| {
                invalid(
                    f,
                    format!("{field}.times"),
                    "is required for motion `waypoints`",
                )
            })?;
            let offsets = m.offsets.clone().ok_or_else(|| {
                invalid(
                    f,
                    format!("{field}.offsets"),
                    "is required for motion `waypoints`",
                )
            })?;
            if times.len() < 2 || times.len() != offsets.len() {
                return Err(invalid(
                    f,
                    format!("{field}.offsets"),
                    format!(
                        "needs one offset per time and at least two of each (got {} times, {} offsets)",
                        times.len(),
                        offsets.len()
                    ),
                ));
            }
            check_finite(f, &format!("{field}.times"), &times)?;
            if times.windows(2).any(|w| w[1] <= w[0]) {
                return Err(invalid(
                    f,
                    format!("{field}.times"),
                    "must be strictly increasing",
                ));
            }
            for (k, o) in offsets.iter().enumerate() {
                check_finite(f, &format!("{field}.offsets[{k}]"), o)?;
            }
            Motion::Waypoints {
                times,
                offsets: offsets.into_iter().map(vec3).collect(),
            }
        }
        "periodic" => {
            let period = req("period", m.period)?;
            check_positive(f, &format!("{field}.period"), &[period])?;
            let phase = m.phase_deg.unwrap_or(0.0);
            check_finite(f, &format!("{field}.phase_deg"), &[phase])?;
            Motion::Periodic {
                amplitude: req3("amplitude", m.amplitude)?,
                period,
                phase: phase.to_radians(),
            }
        }
        "crossing" => {
            let at_time = req("at_time", m.at_time)?;
            let (start_time, end_time) = (
                req("start_time", m.start_time)?,
                req("end_time", m.end_time)?,
            );
            window(start_time, end_time)?;
            let offset = match m.offset {
                Some(o) => {
                    check_finite(f, &format!("{field}.offset"), &o)?;
                    vec3(o)
                }
                None => Vec3::ZERO,
            };
            Motion::Crossing {
                at_time,
                velocity: req3("velocity", m.velocity)?,
                start_time,
                end_time,
                offset,
                anchor: Vec3::ZERO,
            }
        }
        _ => unreachable!("kind checked above"),
    })
}
