//! The TOML scene format, as serde structures. Unknown fields are rejected everywhere; every
//! field with a default may be left out. See the README ("Scene files") for the reference.

use crate::control::ControlConfig;
use crate::planning::{Bounds, PlannerConfig};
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
    pub sim: SimSpec,
    /// Vehicle parameters.
    #[serde(default)]
    pub vehicle: VehicleSpec,
    /// Controller parameters.
    #[serde(default)]
    pub control: ControlConfig,
    /// Latency and noise of the sensed obstacle data.
    #[serde(default)]
    pub sensing: crate::safety::SensingConfig,
    /// Online replanning.
    #[serde(default)]
    pub replan: crate::replan::ReplanConfig,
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

/// `[sim]`: simulation settings.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimSpec {
    /// Physics (RK4) rate (Hz).
    pub physics_rate_hz: f64,
    /// Controller rate (Hz); the physics rate must be a whole multiple of it.
    pub control_rate_hz: f64,
    /// Time flown after the reference ends (s).
    pub settle_time_s: f64,
    /// Sensing range from the vehicle centre (m).
    pub sensing_range_m: f64,
    /// Goal tolerance (m).
    pub goal_tolerance_m: f64,
    /// Tracking error that counts as divergence (m).
    pub divergence_distance_m: f64,
    /// Speed that counts as divergence (m/s).
    pub max_speed_mps: f64,
    /// Whether to use the '+' rotor mixer of eq. (3.4) with per-rotor limits.
    pub mixer: bool,
    /// Arm length l of the mixer (m).
    pub arm_length_m: f64,
    /// Rotor yaw reaction coefficient c (m).
    pub yaw_coefficient_m: f64,
    /// Largest thrust of one rotor (N).
    pub max_rotor_thrust_n: f64,
}

impl Default for SimSpec {
    fn default() -> Self {
        let s = crate::sim::SimConfig::default();
        let m = crate::vehicle::MixerConfig::default();
        SimSpec {
            physics_rate_hz: s.physics_rate_hz,
            control_rate_hz: s.control_rate_hz,
            settle_time_s: s.settle_time_s,
            sensing_range_m: s.sensing_range_m,
            goal_tolerance_m: s.goal_tolerance_m,
            divergence_distance_m: s.divergence_distance_m,
            max_speed_mps: s.max_speed_mps,
            mixer: false,
            arm_length_m: m.arm_length,
            yaw_coefficient_m: m.yaw_coefficient,
            max_rotor_thrust_n: m.max_rotor_thrust,
        }
    }
}

/// `[vehicle]`: physical parameters (defaults: thesis Table 6.1).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleSpec {
    /// Mass (kg).
    pub mass: f64,
    /// `[Ixx, Iyy, Izz]` (kg·m²).
    pub inertia: [f64; 3],
    /// Body box `[x, y, z]` (m).
    pub body_size: [f64; 3],
    /// Largest total thrust (N).
    pub max_thrust: f64,
}

impl Default for VehicleSpec {
    fn default() -> Self {
        let v = crate::vehicle::VehicleParams::default();
        VehicleSpec {
            mass: v.mass,
            inertia: v.inertia.to_array(),
            body_size: v.body_size.to_array(),
            max_thrust: v.max_thrust,
        }
    }
}

/// `[[disturbance]]`: a force over a time window.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSpec {
    /// Start (s).
    pub start: f64,
    /// End (s), after the start.
    pub end: f64,
    /// Force (N, world).
    pub force: [f64; 3],
}

/// `[[obstacle]]` and the parts of a compound: one shape. Which fields are required depends
/// on `shape`; fields that do not belong to the shape are rejected.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Name (defaults to `obstacle-N`). Only on top-level obstacles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// `box`, `sphere`, `cylinder`, `box_with_hole` or `compound`.
    pub shape: String,
    /// Centre (m): box and box_with_hole centre, sphere centre, cylinder axis midpoint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 3]>,
    /// Box size `[x, y, z]` (m) (box, box_with_hole).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<[f64; 3]>,
    /// Yaw about z (deg) (box, box_with_hole). Default 0.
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
