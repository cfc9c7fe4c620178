//! Multi-vehicle scene files: a scene as quadnav reads it (bounds, obstacles, `[sim]`,
//! `[control]`, `[sensing]`, …, shared by every vehicle) plus `[fleet]` and one `[[vehicle]]`
//! entry per vehicle:
//!
//! ```toml
//! name = "two-way"
//! bounds = { min = [-5, -5, 0], max = [5, 5, 3] }
//! duration = 8
//!
//! [fleet]
//! responsibility = 0.5          # each vehicle's share of a pair's barrier row
//! pair_barrier = "braking"      # or "exponential" (docs/SAFETY.md §2.1)
//! pair_braking_mps2 = 6.0       # α: each vehicle's braking the pair row counts on
//! pair_approach_rate_per_s = 6.0  # λ: near contact the pair closes at λ b at most
//! pair_rate_per_s = 3.0         # γ of the braking row ḣ ≥ −γ h
//! pair_margin_m = 0.1           # extra clearance of the pair rows beyond d_s (m)
//! pair_rows_yield_first = true  # an infeasible QP relaxes the pair rows before the others
//!
//! [[vehicle]]
//! name = "a"                    # default v0, v1, …
//! start = [-3, 0, 1]
//! goal = [3, 0, 1]
//! controller = "vrf+cbf"        # default: the scene's first controller
//!
//! [[vehicle]]
//! start = [3, 0, 1]
//! goal = [-3, 0, 1]
//! mass = 0.6                    # any [vehicle] field; also duration, yaw_deg
//! ```
//!
//! The top-level `start` and `goal` may be left out (they default to the first vehicle's).
//! A single-vehicle scene (no `[[vehicle]]`, a `[vehicle]` table) reads as a fleet of one.
//! `--set` overrides reach the entries as `vehicle.3.mass=0.6` and the fleet as
//! `fleet.right_hand.gain_mps2=1`.

use crate::control::ControllerSpec;
use crate::math::Vec3;
use crate::scene::{self, Limits, Scene, SceneError};
use crate::sim::FleetConfig;
use crate::vehicle::VehicleParams;
use crate::world::Motion;

/// One `[[vehicle]]` entry, validated.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct VehicleEntry {
    /// Name (unique in the scene; used for file names).
    pub name: String,
    /// Start (m).
    pub start: Vec3,
    /// Goal (m).
    pub goal: Vec3,
    /// Controller.
    pub controller: ControllerSpec,
    /// Physical parameters (the defaults of `[vehicle]` where not set).
    pub vehicle: VehicleParams,
    /// Reference duration t_d (s); the scene's by default.
    pub duration: f64,
    /// Yaw reference (rad); the scene's by default.
    pub yaw: f64,
}

/// A multi-vehicle scene: the shared scene, the fleet settings and the vehicles.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct FleetScene {
    /// The shared part. Its start, goal, vehicle and duration are vehicle 0's.
    pub scene: Scene,
    /// `[fleet]`.
    pub fleet: FleetConfig,
    /// The vehicles, in file order.
    pub vehicles: Vec<VehicleEntry>,
}

/// The keys of a `[[vehicle]]` entry besides the `[vehicle]` fields.
const ENTRY_KEYS: [&str; 6] = ["name", "start", "goal", "controller", "duration", "yaw_deg"];
/// The `[vehicle]` fields.
const PARAM_KEYS: [&str; 4] = ["mass", "inertia", "body_size", "max_thrust"];

fn invalid(file: &str, field: impl Into<String>, message: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        file: file.to_string(),
        field: field.into(),
        message: message.into(),
    }
}

/// Loads a multi-vehicle scene file with `key=value` overrides (see the module documentation).
///
/// # Errors
/// [`SceneError`] naming the file, the field and what is allowed.
pub fn load(path: impl AsRef<str>, overrides: &[String]) -> Result<FleetScene, SceneError> {
    let path = path.as_ref();
    if !std::path::Path::new(path).exists() {
        return Err(SceneError::Unknown(path.to_string()));
    }
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        file: path.to_string(),
        source,
    })?;
    parse(&text, path, overrides)
}

/// Parses a multi-vehicle scene's text (`file` names it in errors).
///
/// # Errors
/// The first problem, naming the file (or the override), the field and what is allowed.
pub fn parse(text: &str, file: &str, overrides: &[String]) -> Result<FleetScene, SceneError> {
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        invalid(
            file,
            "(syntax)",
            e.to_string().trim_end().replace('\n', " | "),
        )
    })?;
    scene::apply_overrides(&mut table, overrides)?;
    from_table(table, file)
}

/// A fleet scene from its TOML table (overrides applied).
pub fn from_table(mut table: toml::Table, file: &str) -> Result<FleetScene, SceneError> {
    let fleet: FleetConfig = match table.remove("fleet") {
        None => FleetConfig::default(),
        Some(v) => serde_path_to_error::deserialize(v).map_err(|e| {
            let path = e.path().to_string();
            invalid(
                file,
                if path == "." {
                    "fleet".to_string()
                } else {
                    format!("fleet.{path}")
                },
                e.into_inner().to_string(),
            )
        })?,
    };
    let entries = match table.remove("vehicle") {
        Some(toml::Value::Array(a)) => Some(a),
        Some(v) => {
            table.insert("vehicle".into(), v);
            None
        }
        None => None,
    };
    let Some(entries) = entries else {
        // A single-vehicle scene: a fleet of one.
        let s = scene::parse_table(table, file, [], Limits::DEFAULT)?;
        let controller = s
            .controllers
            .first()
            .copied()
            .unwrap_or_else(default_controller);
        let v = VehicleEntry {
            name: "v0".into(),
            start: s.start,
            goal: s.goal,
            controller,
            vehicle: s.vehicle,
            duration: s.duration,
            yaw: s.yaw,
        };
        return checked(FleetScene {
            scene: s,
            fleet,
            vehicles: vec![v],
        });
    };
    if entries.is_empty() {
        return Err(invalid(
            file,
            "vehicle",
            "needs at least one [[vehicle]] entry",
        ));
    }
    let first = entries[0].as_table();
    for key in ["start", "goal"] {
        if !table.contains_key(key) {
            if let Some(v) = first.and_then(|t| t.get(key)) {
                table.insert(key.into(), v.clone());
            }
        }
    }
    let base = scene::parse_table(table, file, [], Limits::DEFAULT)?;
    let mut vehicles = Vec::with_capacity(entries.len());
    for (i, e) in entries.into_iter().enumerate() {
        vehicles.push(entry(&base, i, e, file)?);
    }
    let mut base = base;
    base.start = vehicles[0].start;
    base.goal = vehicles[0].goal;
    base.vehicle = vehicles[0].vehicle;
    base.duration = vehicles[0].duration;
    base.yaw = vehicles[0].yaw;
    checked(FleetScene {
        scene: base,
        fleet,
        vehicles,
    })
}

fn default_controller() -> ControllerSpec {
    ControllerSpec {
        kind: crate::control::ControllerKind::Vrf,
        cbf: true,
    }
}

/// Reads entry `i`.
fn entry(
    base: &Scene,
    i: usize,
    value: toml::Value,
    file: &str,
) -> Result<VehicleEntry, SceneError> {
    let field = |k: &str| format!("vehicle[{i}].{k}");
    let toml::Value::Table(mut t) = value else {
        return Err(invalid(file, format!("vehicle[{i}]"), "must be a table"));
    };
    for k in t.keys() {
        if !ENTRY_KEYS.contains(&k.as_str()) && !PARAM_KEYS.contains(&k.as_str()) {
            return Err(invalid(
                file,
                field(k),
                format!(
                    "unknown field; allowed: {}, {}",
                    ENTRY_KEYS.join(", "),
                    PARAM_KEYS.join(", ")
                ),
            ));
        }
    }
    let point = |t: &mut toml::Table, k: &str| -> Result<Option<Vec3>, SceneError> {
        let Some(v) = t.remove(k) else {
            return Ok(None);
        };
        let a: [f64; 3] = v
            .try_into()
            .map_err(|_| invalid(file, field(k), "must be 3 numbers [x, y, z] (m)"))?;
        Ok(Some(Vec3::from_array(a)))
    };
    let number = |t: &mut toml::Table, k: &str| -> Result<Option<f64>, SceneError> {
        match t.remove(k) {
            None => Ok(None),
            Some(toml::Value::Float(x)) => Ok(Some(x)),
            Some(toml::Value::Integer(n)) => Ok(Some(n as f64)),
            Some(_) => Err(invalid(file, field(k), "must be a number")),
        }
    };
    let name = match t.remove("name") {
        None => format!("v{i}"),
        Some(toml::Value::String(s)) => s,
        Some(_) => return Err(invalid(file, field("name"), "must be a string")),
    };
    let start = point(&mut t, "start")?
        .ok_or_else(|| invalid(file, field("start"), "is required: [x, y, z] (m)"))?;
    let goal = point(&mut t, "goal")?
        .ok_or_else(|| invalid(file, field("goal"), "is required: [x, y, z] (m)"))?;
    let controller = match t.remove("controller") {
        None => base
            .controllers
            .first()
            .copied()
            .unwrap_or_else(default_controller),
        Some(toml::Value::String(s)) => {
            s.parse().map_err(|e: crate::control::UnknownController| {
                invalid(file, field("controller"), e.to_string())
            })?
        }
        Some(_) => return Err(invalid(file, field("controller"), "must be a string")),
    };
    let duration = number(&mut t, "duration")?.unwrap_or(base.duration);
    let yaw = number(&mut t, "yaw_deg")?.map_or(base.yaw, f64::to_radians);
    let vehicle: VehicleParams =
        serde_path_to_error::deserialize(toml::Value::Table(t)).map_err(|e| {
            invalid(
                file,
                field(&e.path().to_string()),
                e.into_inner().to_string(),
            )
        })?;
    let v = VehicleEntry {
        name,
        start,
        goal,
        controller,
        vehicle,
        duration,
        yaw,
    };
    // Every check of a single-vehicle scene on this vehicle's part (start and goal in the
    // bounds and clear of the obstacles, the vehicle's parameters, the duration).
    vehicle_scene(base, &v, i).validate().map_err(|e| match e {
        SceneError::Invalid {
            file,
            field: f,
            message,
        } if ["start", "goal", "duration", "yaw_deg"].contains(&f.as_str())
            || f.starts_with("vehicle.") =>
        {
            let f = f.strip_prefix("vehicle.").unwrap_or(&f).to_string();
            SceneError::Invalid {
                file,
                field: field(&f),
                message,
            }
        }
        other => other,
    })?;
    Ok(v)
}

/// The checks across vehicles and of the fleet section.
fn checked(f: FleetScene) -> Result<FleetScene, SceneError> {
    let file = f.scene.source.clone();
    let c = &f.fleet;
    if !(c.responsibility > 0.0 && c.responsibility <= 1.0) {
        return Err(invalid(
            &file,
            "fleet.responsibility",
            format!("must be in (0, 1], got {}", c.responsibility),
        ));
    }
    for (k, x) in [
        ("fleet.pair_braking_mps2", c.pair_braking_mps2),
        ("fleet.pair_approach_rate_per_s", c.pair_approach_rate_per_s),
        ("fleet.pair_rate_per_s", c.pair_rate_per_s),
    ] {
        if !(x.is_finite() && x > 0.0 && x < 1e4) {
            return Err(invalid(
                &file,
                k,
                format!("must be a number in (0, 1e4), got {x}"),
            ));
        }
    }
    if !(c.pair_margin_m.is_finite() && (0.0..=10.0).contains(&c.pair_margin_m)) {
        return Err(invalid(
            &file,
            "fleet.pair_margin_m",
            format!("must be a number in [0, 10] (m), got {}", c.pair_margin_m),
        ));
    }
    let rh = &c.right_hand;
    for (k, x) in [
        ("fleet.right_hand.gain_mps2", rh.gain_mps2),
        ("fleet.right_hand.range_m", rh.range_m),
        ("fleet.stall_time_s", c.stall_time_s),
        ("fleet.stall_distance_m", c.stall_distance_m),
    ] {
        if !(x.is_finite() && (0.0..1e4).contains(&x)) {
            return Err(invalid(
                &file,
                k,
                format!("must be a number in [0, 1e4), got {x}"),
            ));
        }
    }
    if c.stall_time_s <= 0.0 {
        return Err(invalid(&file, "fleet.stall_time_s", "must be above 0 s"));
    }
    if f.scene.replan.enabled {
        return Err(invalid(
            &file,
            "replan.enabled",
            "online replanning is not available in multi-vehicle scenes yet: set it to false",
        ));
    }
    if let Some(o) = f
        .scene
        .world
        .obstacles
        .iter()
        .find(|o| matches!(o.motion, Motion::Crossing { .. }))
    {
        return Err(invalid(
            &file,
            "obstacle.motion.kind",
            format!(
                "obstacle `{}`: a `crossing` motion is anchored to one vehicle's reference; in a \
                 multi-vehicle scene use linear, waypoints or periodic",
                o.name
            ),
        ));
    }
    let n = f.vehicles.len();
    if n > 4096 {
        return Err(invalid(
            &file,
            "vehicle",
            format!("{n} entries: at most 4096 vehicles"),
        ));
    }
    for i in 0..n {
        let a = &f.vehicles[i];
        for j in i + 1..n {
            let b = &f.vehicles[j];
            if a.name == b.name {
                return Err(invalid(
                    &file,
                    format!("vehicle[{j}].name"),
                    format!("`{}` is also vehicle {i}'s name: names must differ", b.name),
                ));
            }
            let room = a.vehicle.body_half().length() + b.vehicle.body_half().length();
            for (what, p, q) in [("start", a.start, b.start), ("goal", a.goal, b.goal)] {
                let d = (p - q).length();
                if d <= room {
                    return Err(invalid(
                        &file,
                        format!("vehicle[{j}].{what}"),
                        format!(
                            "is {d:.3} m from vehicle {i}'s {what}: it must be more than the two \
                             bodies' bounding radii, {room:.3} m, away"
                        ),
                    ));
                }
            }
        }
    }
    Ok(f)
}

/// Vehicle `i`'s scene: the shared scene with its start, goal, parameters, duration, yaw,
/// controller, and planner seed `planner.seed + i`.
fn vehicle_scene(base: &Scene, v: &VehicleEntry, i: usize) -> Scene {
    let mut s = base.clone();
    s.start = v.start;
    s.goal = v.goal;
    s.vehicle = v.vehicle;
    s.duration = v.duration;
    s.yaw = v.yaw;
    s.controllers = vec![v.controller];
    s.planner.seed = base.planner.seed.wrapping_add(i as u64);
    s
}

impl FleetScene {
    /// Vehicle `i`'s scene: the shared scene with the vehicle's start, goal, parameters,
    /// duration, yaw and controller, planned with seed `planner.seed + i`.
    pub fn vehicle_scene(&self, i: usize) -> Scene {
        vehicle_scene(&self.scene, &self.vehicles[i], i)
    }

    /// The scene as TOML text that [`parse`] reads back into an equal scene (the shared part
    /// as `Scene::to_toml` writes it, then `[fleet]` and the `[[vehicle]]` entries).
    ///
    /// # Errors
    /// [`SceneError::Invalid`] (field `(toml)`) when a value has no TOML form.
    pub fn to_toml(&self) -> Result<String, SceneError> {
        let bad = |e: toml::ser::Error| invalid(&self.scene.source, "(toml)", e.to_string());
        let mut t = match toml::Value::try_from(self.scene.to_spec()).map_err(bad)? {
            toml::Value::Table(t) => t,
            _ => unreachable!("a scene spec serializes as a table"),
        };
        t.remove("vehicle");
        t.insert(
            "fleet".into(),
            toml::Value::try_from(&self.fleet).map_err(bad)?,
        );
        let mut entries = Vec::with_capacity(self.vehicles.len());
        for v in &self.vehicles {
            let mut e = match toml::Value::try_from(v.vehicle).map_err(bad)? {
                toml::Value::Table(e) => e,
                _ => unreachable!("vehicle parameters serialize as a table"),
            };
            e.insert("name".into(), v.name.clone().into());
            e.insert(
                "start".into(),
                toml::Value::try_from(v.start.to_array()).map_err(bad)?,
            );
            e.insert(
                "goal".into(),
                toml::Value::try_from(v.goal.to_array()).map_err(bad)?,
            );
            e.insert("controller".into(), v.controller.to_string().into());
            e.insert("duration".into(), v.duration.into());
            e.insert("yaw_deg".into(), v.yaw.to_degrees().into());
            entries.push(toml::Value::Table(e));
        }
        t.insert("vehicle".into(), toml::Value::Array(entries));
        let head = format!(
            "# quadnav multi-vehicle scene `{}` ({} vehicles; units: m, s, deg, kg, N)\n",
            self.scene.name,
            self.vehicles.len()
        );
        Ok(head + &toml::to_string(&t).map_err(bad)?)
    }
}
