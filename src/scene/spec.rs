//! The TOML scene format, as serde structures. Unknown fields are rejected everywhere; every
//! field with a default may be left out. See the README ("Scene files") for the reference.
//!
//! One convention for every section: a section that configures one module is that module's
//! config type, read and written by serde as it is (`[planner]` is [`PlannerConfig`], `[sim]`
//! [`SimConfig`], `[vehicle]` [`VehicleParams`], `[control]` [`ControlConfig`], `[sensing]`
//! [`SensingConfig`], `[governor]` [`GovernorConfig`], `[replan]` [`ReplanConfig`]), and each
//! is checked by its own function in [`super::validate`]. Only what a file spells differently
//! from the typed scene has a spec type here: obstacles (a shape name and its fields, turned
//! into primitives), their motions, disturbances and the scene's top level.

use crate::control::ControlConfig;
use crate::planning::{Bounds, PlannerConfig};
use crate::replan::{GovernorConfig, ReplanConfig};
use crate::safety::SensingConfig;
use crate::sim::SimConfig;
use crate::vehicle::VehicleParams;
use serde::{Deserialize, Serialize};

/// A scene file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    /// Scene name (used for output folders).
    pub name: String,
    /// One-line description.
    #[serde(default)]
    pub description: String,
    /// Workspace bounds for the planner (m).
    pub bounds: Bounds,
    /// Start position (m).
    pub start: [f64; 3],
    /// Goal position (m).
    pub goal: [f64; 3],
    /// Yaw reference ψ_d (deg), constant. Default 0.
    #[serde(default)]
    pub yaw_deg: f64,
    /// Duration t_d of the reference (s), eq. (5.1).
    pub duration: f64,
    /// Controllers `compare` flies by default.
    #[serde(default = "default_controllers")]
    pub controllers: Vec<String>,
    /// Planner settings.
    #[serde(default)]
    pub planner: PlannerConfig,
    /// Simulation settings.
    #[serde(default)]
    pub sim: SimConfig,
    /// Vehicle parameters.
    #[serde(default)]
    pub vehicle: VehicleParams,
    /// Controller parameters.
    #[serde(default)]
    pub control: ControlConfig,
    /// Latency and noise of the sensed obstacle data.
    #[serde(default)]
    pub sensing: SensingConfig,
    /// The path-parameter governor of the `+cbf` controllers.
    #[serde(default)]
    pub governor: GovernorConfig,
    /// Online replanning.
    #[serde(default)]
    pub replan: ReplanConfig,
    /// Disturbance forces.
    #[serde(default, rename = "disturbance")]
    pub disturbances: Vec<DisturbanceSpec>,
    /// Obstacles.
    #[serde(default, rename = "obstacle")]
    pub obstacles: Vec<ObstacleSpec>,
}

fn default_controllers() -> Vec<String> {
    vec!["se3".into(), "imp".into(), "vrf".into()]
}

/// `[[disturbance]]`: a force over a time window; which fields are required depends on `kind`
/// (see [`crate::disturbance`]), and fields that do not belong to it are rejected.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSpec {
    /// `step` (default), `ramp` or `turbulence`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// Start (s).
    pub start: f64,
    /// End (s), after the start.
    pub end: f64,
    /// Force (N, world): a step's force, a ramp's plateau (both required), a turbulence's mean
    /// (default `[0, 0, 0]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<[f64; 3]>,
    /// Rise and fall time (s) (ramp).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rise_s: Option<f64>,
    /// RMS gust force `[σ_u, σ_v, σ_w]` (N) (turbulence).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<[f64; 3]>,
    /// Scale lengths `[L_u, L_v, L_w]` (m) (turbulence).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_scale: Option<[f64; 3]>,
    /// Mean wind speed V (m/s) that carries the turbulence past the vehicle (turbulence).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_wind_mps: Option<f64>,
    /// Direction of the mean wind, the u axis, from +x towards +y (deg) (turbulence). Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_deg: Option<f64>,
    /// Whether the controllers are told the force. Default true.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub known: Option<bool>,
}

/// `[[obstacle]]` and the parts of a compound: one shape. Which fields are required depends
/// on `shape`; fields that do not belong to the shape are rejected.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Name (defaults to `obstacle-N`). Only on top-level obstacles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// `box`, `sphere`, `cylinder`, `box_with_hole`, `mesh` or `compound`.
    pub shape: String,
    /// Centre (m): box and box_with_hole centre, sphere centre, cylinder axis midpoint, where a
    /// mesh's origin goes (default `[0, 0, 0]` for a mesh).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 3]>,
    /// Box size `[x, y, z]` (m) (box, box_with_hole).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<[f64; 3]>,
    /// Yaw about z (deg) (box, box_with_hole, mesh). Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_deg: Option<f64>,
    /// Radius (m) (sphere, cylinder).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Height (m) (cylinder).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    /// Hole size `[width along the box's y, height along z]` (m); the hole goes through the
    /// box along its x (thickness) axis (box_with_hole).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hole_size: Option<[f64; 2]>,
    /// Hole centre `[y, z]` relative to the box centre, in the box frame (m). Default `[0, 0]`.
    /// A hole that reaches the bottom face is a doorway.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hole_center: Option<[f64; 2]>,
    /// Parts of a compound (each a box, sphere, cylinder or box_with_hole).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parts: Option<Vec<ObstacleSpec>>,
    /// Mesh file (mesh): `.obj` or `.stl`, relative to the scene file's folder, or
    /// `builtin:NAME` for a mesh quadnav ships. Either this or `vertices` and `triangles`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// Mesh vertices (m, before `scale`, `yaw_deg` and `center`) (mesh, without `file`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertices: Option<Vec<[f64; 3]>>,
    /// Mesh triangles: three indices into `vertices` each, counter-clockwise seen from
    /// outside (mesh, without `file`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub triangles: Option<Vec<[u64; 3]>>,
    /// Scale of a mesh per axis (dimensionless), applied before the yaw and the move to
    /// `center`. Default `[1, 1, 1]` (mesh).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<[f64; 3]>,
    /// Whether the planner knows the obstacle. Default true. Only on top-level obstacles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub known: Option<bool>,
    /// How it moves. Default static. Only on top-level obstacles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<MotionSpec>,
}

/// `[obstacle.motion]`: which fields are required depends on `kind`.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSpec {
    /// `static`, `linear`, `waypoints`, `periodic` or `crossing`.
    pub kind: String,
    /// Start of the motion window (s) (linear, crossing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_time: Option<f64>,
    /// End of the motion window (s) (linear, crossing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_time: Option<f64>,
    /// Velocity (m/s) (linear, crossing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 3]>,
    /// Times (s), strictly increasing (waypoints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub times: Option<Vec<f64>>,
    /// Displacements from the rest position (m), one per time (waypoints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offsets: Option<Vec<[f64; 3]>>,
    /// Amplitude (m) (periodic).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<[f64; 3]>,
    /// Period (s) (periodic).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period: Option<f64>,
    /// Phase (deg) (periodic). Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_deg: Option<f64>,
    /// Time at which the obstacle is on the reference (s) (crossing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at_time: Option<f64>,
    /// Offset of the obstacle centre from the reference point at `at_time` (m) (crossing).
    /// Default `[0, 0, 0]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<[f64; 3]>,
}

/// How [`SceneSpec::to_toml`] writes a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TomlForm {
    /// Every field, defaults included (`scene.toml` of a results folder).
    Complete,
    /// Only the fields that differ from their defaults, name and description first (the
    /// generated scene files: what makes the scene what it is, readable at a glance).
    Changes,
}

impl SceneSpec {
    /// The spec as TOML text: the one TOML writer of scenes ([`super::Scene::to_toml`] and the
    /// generators use it). Reading the text back gives the same spec.
    ///
    /// # Errors
    /// When a value has no TOML form: a non-finite number, or an integer above `i64::MAX`.
    pub fn to_toml(&self, form: TomlForm) -> Result<String, toml::ser::Error> {
        match form {
            TomlForm::Complete => toml::to_string(self),
            TomlForm::Changes => {
                let mut v = toml::Value::try_from(self)?;
                let defaults = toml::Value::try_from(Self::placeholder())?;
                if let (toml::Value::Table(t), toml::Value::Table(d)) = (&mut v, &defaults) {
                    for key in [
                        "planner", "sim", "vehicle", "control", "sensing", "governor", "replan",
                        "yaw_deg",
                    ] {
                        if let Some(dv) = d.get(key) {
                            prune(t, key, dv);
                        }
                    }
                    if t.get("disturbance")
                        .and_then(|x| x.as_array())
                        .is_some_and(|a| a.is_empty())
                    {
                        t.remove("disturbance");
                    }
                }
                // Name and description first, for the reader; the rest in the serializer's
                // order.
                let mut head = String::new();
                if let toml::Value::Table(t) = &mut v {
                    for key in ["name", "description"] {
                        if let Some(x) = t.remove(key) {
                            head.push_str(&format!("{key} = {x}\n"));
                        }
                    }
                }
                Ok(head + &toml::to_string(&v)?)
            }
        }
    }

    /// A spec with every default and placeholders for the required fields (name empty, bounds
    /// the unit cube at the origin, start = goal = origin, duration 1 s).
    pub fn placeholder() -> SceneSpec {
        SceneSpec {
            name: String::new(),
            description: String::new(),
            bounds: Bounds {
                min: crate::math::Vec3::ZERO,
                max: crate::math::Vec3::ONE,
            },
            start: [0.0; 3],
            goal: [0.0; 3],
            yaw_deg: 0.0,
            duration: 1.0,
            controllers: default_controllers(),
            planner: PlannerConfig::default(),
            sim: SimConfig::default(),
            vehicle: VehicleParams::default(),
            control: ControlConfig::default(),
            sensing: SensingConfig::default(),
            governor: GovernorConfig::default(),
            replan: ReplanConfig::default(),
            disturbances: Vec::new(),
            obstacles: Vec::new(),
        }
    }
}

/// Removes `t[key]` when it equals `default`, or, for tables, each field that does.
fn prune(t: &mut toml::Table, key: &str, default: &toml::Value) {
    let Some(v) = t.get_mut(key) else { return };
    if v == default {
        t.remove(key);
        return;
    }
    if let (toml::Value::Table(sub), toml::Value::Table(dsub)) = (v, default) {
        let keys: Vec<String> = sub.keys().cloned().collect();
        for k in keys {
            if let Some(dv) = dsub.get(&k) {
                prune(sub, &k, dv);
            }
        }
    }
}
