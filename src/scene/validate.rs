//! One validation for every scene, however it was made (TOML file, [`super::SceneBuilder`],
//! a generator, a struct filled by hand): physical ranges for every numeric field, the
//! cross-field rules, and a budget of the work a run would need.
//!
//! Errors name the field as the scene file does (`sim.physics_rate_hz`, `obstacle[3].radius`,
//! `obstacle[2].parts[1].size`, `obstacle[0].motion.offsets`), so a scene built in code gets the
//! same messages as the TOML loader. [`Checks`] collects every problem (not only the first);
//! each section has one function here that pushes into it, so a new config section adds its
//! checks with one call in [`Scene::problems`].
//!
//! The ranges are documented next to each field in the README ("Scene files"); they are the
//! `pub const`s of [`limits`].

use super::{Scene, SceneError};
use crate::control::{ControlConfig, Coupling};
use crate::disturbance::dryden::MIN_TIME_SCALE_S;
use crate::disturbance::{Disturbance, Profile};
use crate::estimation::ObserverConfig;
use crate::math::{Vec3, GRAVITY};
use crate::planning::PlannerConfig;
use crate::replan::{GovernorConfig, ReplanConfig};
use crate::safety::{FilterConfig, SensingConfig};
use crate::sim::SimConfig;
use crate::vehicle::VehicleParams;
use crate::world::{Motion, Obstacle, Primitive};

/// The physical ranges quadnav accepts. Far beyond any physical quadrotor scene, yet small
/// enough that no accepted value can overflow the geometry queries or the integrator (sizes
/// ≥ ~1e155 m break parry's EPA) or exhaust memory.
pub mod limits {
    /// Largest |coordinate| (m) of bounds, start, goal, obstacle centres and offsets: 10 km.
    pub const COORD_MAX_M: f64 = 1e4;
    /// Largest obstacle size, radius, height or hole size (m): 10 km.
    pub const SIZE_MAX_M: f64 = 1e4;
    /// Largest time (s) in a motion or disturbance window, and longest reference duration.
    pub const TIME_MAX_S: f64 = 1e5;
    /// Shortest reference duration t_d (s).
    pub const DURATION_MIN_S: f64 = 0.1;
    /// Longest settle time after the reference (s).
    pub const SETTLE_MAX_S: f64 = 1e4;
    /// Physics rate range (Hz).
    pub const PHYSICS_RATE_HZ: (f64, f64) = (10.0, 1e5);
    /// Smallest control rate (Hz); the largest is the physics rate.
    pub const CONTROL_RATE_MIN_HZ: f64 = 1.0;
    /// Vehicle mass range (kg): 1 g to 1 t.
    pub const MASS_KG: (f64, f64) = (1e-3, 1e3);
    /// Principal moment of inertia range (kg·m²).
    pub const INERTIA_KGM2: (f64, f64) = (1e-7, 1e3);
    /// Body box edge range (m).
    pub const BODY_SIZE_M: (f64, f64) = (1e-3, 10.0);
    /// Largest total thrust (N).
    pub const THRUST_MAX_N: f64 = 1e5;
    /// Largest gain of any controller, stiffness, damping or repulsive gain (SI units).
    pub const GAIN_MAX: f64 = 1e6;
    /// Virtual mass range M_v (kg).
    pub const VIRTUAL_MASS_KG: (f64, f64) = (1e-3, 1e4);
    /// Largest moving-obstacle weight k_m (dimensionless).
    pub const K_M_MAX: f64 = 1e3;
    /// Smallest floor on η in the repulsive forces (m).
    pub const MIN_DISTANCE_MIN_M: f64 = 1e-4;
    /// Largest distance-like simulation setting (sensing range, goal tolerance) (m).
    pub const DISTANCE_MAX_M: f64 = 1e3;
    /// Smallest distance-like simulation setting (m).
    pub const DISTANCE_MIN_M: f64 = 1e-3;
    /// Largest divergence distance (m) and speed (m/s) thresholds.
    pub const DIVERGENCE_MAX: f64 = 1e5;
    /// Largest obstacle speed (m/s), for every motion.
    pub const OBSTACLE_SPEED_MAX_MPS: f64 = 100.0;
    /// Shortest period of a periodic motion (s).
    pub const PERIOD_MIN_S: f64 = 1e-2;
    /// Largest |component| of a disturbance force (N), RMS of a turbulence (N), and rate
    /// bound of the observer (N/s).
    pub const FORCE_MAX_N: f64 = 1e5;
    /// Largest mean wind speed of a turbulence (m/s).
    pub const WIND_MAX_MPS: f64 = 100.0;
    /// Largest momentum-observer gain (1/s).
    pub const OBSERVER_GAIN_MAX: f64 = 1e4;
    /// Planner EXTEND step range (m).
    pub const PLANNER_RANGE_M: (f64, f64) = (1e-3, 1e4);
    /// Largest planner margin (m).
    pub const PLANNER_MARGIN_MAX_M: f64 = 1e3;
    /// Smallest planner resolution (m); the largest is the planner range.
    pub const PLANNER_RESOLUTION_MIN_M: f64 = 1e-4;
    /// Largest `planner.max_iterations`.
    pub const MAX_ITERATIONS: usize = 10_000_000;
    /// Largest planner seed: TOML integers are i64.
    pub const SEED_MAX: u64 = i64::MAX as u64;
    /// Longest scene name (characters); it names the output folder.
    pub const NAME_MAX_CHARS: usize = 64;
    /// Longest obstacle name (characters).
    pub const OBSTACLE_NAME_MAX_CHARS: usize = 64;
    /// Longest description (characters).
    pub const DESCRIPTION_MAX_CHARS: usize = 1000;
    /// Most obstacles in a scene.
    pub const OBSTACLES_MAX: usize = 1000;
    /// Most primitives in one obstacle.
    pub const PARTS_MAX: usize = 1000;
    /// Most primitives in a scene.
    pub const TOTAL_PARTS_MAX: usize = 10_000;
    /// Most waypoints of one motion.
    pub const WAYPOINTS_MAX: usize = 10_000;
    /// Most disturbances in a scene.
    pub const DISTURBANCES_MAX: usize = 1000;
    /// Largest scene file (bytes), checked before it is parsed: 16 MiB.
    pub const SCENE_BYTES_MAX: u64 = 16 << 20;
    /// Most tables in a scene file (`[section]` and `[[obstacle]]` headers and inline
    /// `{ … }` tables), counted before it is parsed: room for every obstacle, motion, part
    /// and disturbance the limits above allow.
    pub const SCENE_TABLES_MAX: usize = 15_000;
}

/// A size in bytes as people read it: `812 bytes`, `4.2 KiB`, `85.8 MiB`, `3.1 GiB`.
pub fn bytes_text(n: u64) -> String {
    const K: f64 = 1024.0;
    let x = n as f64;
    if x < K {
        format!("{n} bytes")
    } else if x < K * K {
        format!("{:.1} KiB", x / K)
    } else if x < K * K * K {
        format!("{:.1} MiB", x / (K * K))
    } else {
        format!("{:.1} GiB", x / (K * K * K))
    }
}

/// The message for a scene file of `bytes` bytes, above [`limits::SCENE_BYTES_MAX`].
pub(crate) fn too_large(bytes: u64) -> String {
    format!(
        "the file is {}, more than the {} a scene file may hold (checked before it is parsed)",
        bytes_text(bytes),
        bytes_text(SCENE_BYTES_MAX)
    )
}

/// Checks a scene text's size before it is parsed (parsing a table costs far more memory than
/// its text): at most [`limits::SCENE_BYTES_MAX`] bytes and [`limits::SCENE_TABLES_MAX`]
/// tables, counted by [`count_tables`]. Returns the message of the budget exceeded.
pub(crate) fn text_budget(text: &str) -> Result<(), String> {
    if text.len() as u64 > SCENE_BYTES_MAX {
        return Err(too_large(text.len() as u64));
    }
    let tables = count_tables(text, SCENE_TABLES_MAX + 1);
    if tables > SCENE_TABLES_MAX {
        return Err(format!(
            "the file holds more than {SCENE_TABLES_MAX} tables ([section] and [[obstacle]] \
             headers, inline {{ … }} tables), more than a scene may have (at most \
             {OBSTACLES_MAX} obstacles, {TOTAL_PARTS_MAX} shapes, {DISTURBANCES_MAX} \
             disturbances); checked before it is parsed"
        ));
    }
    Ok(())
}

/// The number of tables of a TOML text, counted up to `stop`, without parsing it: headers
/// (`[a]`, `[[a]]`) at the start of a line outside any value, and inline tables (`{`), with
/// strings and comments skipped. Invalid TOML is counted as well as it can be (the parser
/// says what is wrong with it).
pub fn count_tables(text: &str, stop: usize) -> usize {
    let b = text.as_bytes();
    let (mut i, mut n, mut depth) = (0usize, 0usize, 0usize);
    let mut line_start = true;
    while i < b.len() && n < stop {
        let c = b[i];
        match c {
            b'\n' => {
                line_start = true;
                i += 1;
                continue;
            }
            b' ' | b'\t' | b'\r' => {
                i += 1;
                continue;
            }
            b'#' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' | b'\'' => {
                let triple = b[i..].starts_with(&[c, c, c]);
                i += if triple { 3 } else { 1 };
                while i < b.len() {
                    if c == b'"' && b[i] == b'\\' {
                        i += 2;
                        continue;
                    }
                    if b[i] == c && (!triple || b[i..].starts_with(&[c, c, c])) {
                        i += if triple { 3 } else { 1 };
                        break;
                    }
                    if b[i] == b'\n' && !triple {
                        break;
                    }
                    i += 1;
                }
            }
            b'[' if line_start && depth == 0 => {
                // A header: to the end of its line.
                n += 1;
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'[' => {
                depth += 1;
                i += 1;
            }
            b'{' => {
                n += 1;
                depth += 1;
                i += 1;
            }
            b']' | b'}' => {
                depth = depth.saturating_sub(1);
                i += 1;
            }
            _ => i += 1,
        }
        line_start = false;
    }
    n
}

use limits::*;

/// The work a run of a scene would need, computed before it starts (see [`Scene::budget`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Budget {
    /// RK4 steps of one flight: `(duration + sim.settle_time_s) × sim.physics_rate_hz`.
    pub physics_steps: f64,
    /// Log rows of one flight: `(duration + sim.settle_time_s) × sim.control_rate_hz` (+1).
    pub log_rows: f64,
    /// Upper bound on the planner's collision checks:
    /// `planner.max_iterations × ⌈planner.range / planner.resolution⌉`.
    pub planner_checks: f64,
    /// Shape queries of one flight: `log_rows × shapes` (every control step senses every
    /// shape within range; the safety filter takes a row per sensed shape), counted 4 times
    /// with `replan.enabled` (the replanner's look-ahead queries them again every step).
    pub shape_steps: f64,
}

/// How many times a shape-step counts with online replanning (see [`Budget::shape_steps`]):
/// measured, a flight replanning among 10 000 sensed shapes took 3 to 4 times as long as one
/// behind the safety filter (9.2 s and 2.8 s for 2 000 control steps).
pub const REPLAN_SHAPE_WEIGHT: f64 = 4.0;

/// Largest [`Budget`] a scene may ask for. [`Limits::DEFAULT`] keeps one flight to a few
/// seconds of computation and tens of MB of log; [`Limits::LONG`] (the `--allow-long` of the
/// command line) is the ceiling no scene may exceed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Limits {
    /// Most physics steps of one flight.
    pub physics_steps: f64,
    /// Most log rows of one flight (about 240 B in memory and 360 B of CSV each).
    pub log_rows: f64,
    /// Most planner collision checks (see [`Budget::planner_checks`]).
    pub planner_checks: f64,
    /// Most shape queries of one flight (see [`Budget::shape_steps`]).
    pub shape_steps: f64,
}

impl Limits {
    /// The default limits: 10 million physics steps (~5 s per flight), 200 000 log rows,
    /// 5·10⁷ planner checks, 2·10⁷ shape-steps (~3 s behind the safety filter).
    pub const DEFAULT: Limits = Limits {
        physics_steps: 1e7,
        log_rows: 2e5,
        planner_checks: 5e7,
        shape_steps: 2e7,
    };
    /// The ceiling, for knowingly long runs (`--allow-long`): 10⁹ physics steps, 4 million
    /// log rows, 5·10⁹ planner checks, 2·10⁹ shape-steps.
    pub const LONG: Limits = Limits {
        physics_steps: 1e9,
        log_rows: 4e6,
        planner_checks: 5e9,
        shape_steps: 2e9,
    };
}

impl Default for Limits {
    fn default() -> Self {
        Limits::DEFAULT
    }
}

/// A list of scene problems being collected, each naming the file and the field.
///
/// Checks of a config section push into it; [`Checks::into_errors`] gives them all.
#[derive(Debug)]
pub struct Checks {
    file: String,
    errors: Vec<SceneError>,
}

impl Checks {
    /// An empty list for problems of `file` (a path, `built-in NAME` or `built in code`).
    pub fn new(file: impl Into<String>) -> Self {
        Checks {
            file: file.into(),
            errors: Vec::new(),
        }
    }

    /// Records that `field` is wrong: `message` says what is allowed and what was given.
    pub fn push(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.errors.push(SceneError::Invalid {
            file: self.file.clone(),
            field: field.into(),
            message: message.into(),
        });
    }

    /// Records an error as it is.
    pub fn push_error(&mut self, e: SceneError) {
        self.errors.push(e);
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.errors.is_empty()
    }

    /// The problems recorded, in order.
    pub fn into_errors(self) -> Vec<SceneError> {
        self.errors
    }

    /// Every value finite.
    pub fn finite(&mut self, field: &str, v: &[f64]) -> bool {
        if v.iter().all(|x| x.is_finite()) {
            true
        } else {
            self.push(field, format!("must be finite numbers, got {}", show(v)));
            false
        }
    }

    /// Every value in the closed range `[lo, hi]` (`unit` for the message).
    pub fn range(&mut self, field: &str, v: &[f64], lo: f64, hi: f64, unit: &str) -> bool {
        if v.iter().all(|x| x.is_finite() && *x >= lo && *x <= hi) {
            true
        } else {
            self.push(
                field,
                format!("must be in [{lo}, {hi}]{}, got {}", sp(unit), show(v)),
            );
            false
        }
    }

    /// Every value in `(0, hi]`.
    pub fn positive(&mut self, field: &str, v: &[f64], hi: f64, unit: &str) -> bool {
        if v.iter().all(|x| x.is_finite() && *x > 0.0 && *x <= hi) {
            true
        } else {
            self.push(
                field,
                format!("must be > 0 and <= {hi}{}, got {}", sp(unit), show(v)),
            );
            false
        }
    }

    /// `|component| <= max` for every value (finite).
    pub fn magnitude(&mut self, field: &str, v: &[f64], max: f64, unit: &str) -> bool {
        self.range(field, v, -max, max, unit)
    }
}

fn sp(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

fn show(v: &[f64]) -> String {
    if v.len() == 1 {
        num(v[0])
    } else {
        format!(
            "[{}]",
            v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
        )
    }
}

/// A number as a user would write it: plain for ordinary magnitudes, in exponent form
/// (`1e308`, `5e-324`) for very large or very small ones, so an error never prints 300 digits.
fn num(x: f64) -> String {
    let a = x.abs();
    if x.is_finite() && a != 0.0 && !(1e-4..1e9).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Field name of part `j` of obstacle `i` as the scene file spells it: the obstacle itself
/// when it has one part, else its `parts[j]`.
fn part_field(ob_field: &str, n_parts: usize, j: usize) -> String {
    if n_parts == 1 {
        ob_field.to_string()
    } else {
        format!("{ob_field}.parts[{j}]")
    }
}

impl Scene {
    /// Checks the whole scene: every range of [`limits`], the cross-field rules and the
    /// [`Budget`] against `self.limits`.
    ///
    /// # Errors
    /// The first problem, as [`SceneError::Invalid`] naming the field; [`Scene::problems`]
    /// lists them all.
    ///
    /// # Example
    ///
    /// ```
    /// use quadnav::scene::{Scene, SceneError};
    ///
    /// let mut scene = Scene::builtin("office")?;
    /// assert!(scene.validate().is_ok());
    /// scene.vehicle.mass = 1e308;
    /// match scene.validate() {
    ///     Err(SceneError::Invalid { field, .. }) => assert_eq!(field, "vehicle.mass"),
    ///     other => panic!("{other:?}"),
    /// }
    /// # Ok::<(), SceneError>(())
    /// ```
    pub fn validate(&self) -> Result<(), SceneError> {
        match self.problems().into_iter().next() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Every problem of the scene (empty when it is valid), in field order.
    pub fn problems(&self) -> Vec<SceneError> {
        let mut ck = Checks::new(self.source.clone());
        self.check_into(&mut ck);
        ck.into_errors()
    }

    /// Pushes every problem of the scene into `ck`.
    pub(crate) fn check_into(&self, ck: &mut Checks) {
        top(self, ck);
        planner(&self.planner, ck);
        let sim_ok = sim(&self.sim, ck);
        let vehicle_ok = vehicle(&self.vehicle, ck);
        control(
            &self.control,
            vehicle_ok.then_some(&self.vehicle),
            &self.sim,
            ck,
        );
        sensing(&self.sensing, ck);
        governor(&self.governor, ck);
        replan(&self.replan, ck);
        disturbances(self, ck);
        let world_ok = obstacles(self, ck);
        if world_ok {
            clearances(self, ck);
        }
        if sim_ok && ck.is_empty() {
            budget(self, ck);
        }
    }

    /// The work a run would need: physics steps, log rows and planner checks (see [`Budget`]).
    pub fn budget(&self) -> Budget {
        let t = self.duration + self.sim.settle_time_s;
        let p = &self.planner;
        let log_rows = t * self.sim.control_rate_hz + 1.0;
        let shapes: usize = self.world.obstacles.iter().map(|o| o.parts().len()).sum();
        let weight = if self.replan.enabled {
            REPLAN_SHAPE_WEIGHT
        } else {
            1.0
        };
        Budget {
            physics_steps: t * self.sim.physics_rate_hz,
            log_rows,
            planner_checks: p.max_iterations as f64 * (p.range / p.resolution).ceil(),
            shape_steps: log_rows * shapes as f64 * weight,
        }
    }
}

fn top(s: &Scene, ck: &mut Checks) {
    let n = s.name.chars().count();
    if n == 0
        || n > NAME_MAX_CHARS
        || !s
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        ck.push(
            "name",
            format!(
                "`{}`: must be 1 to {NAME_MAX_CHARS} characters of letters, digits, '-' and '_' \
                 (it names the output folder)",
                s.name
            ),
        );
    }
    if s.description.chars().count() > DESCRIPTION_MAX_CHARS {
        ck.push(
            "description",
            format!("must be at most {DESCRIPTION_MAX_CHARS} characters"),
        );
    }
    let b = &s.bounds;
    let bounds_ok = ck.magnitude("bounds.min", &b.min.to_array(), COORD_MAX_M, "m")
        & ck.magnitude("bounds.max", &b.max.to_array(), COORD_MAX_M, "m");
    if bounds_ok {
        if let Err(e) = b.validate() {
            ck.push("bounds", plan_message(e));
        } else if b.min.z < 0.0 {
            ck.push(
                "bounds.min",
                "z must be >= 0: the ground z = 0 bounds the workspace",
            );
        }
    }
    let start_ok = ck.finite("start", &s.start.to_array());
    let goal_ok = ck.finite("goal", &s.goal.to_array());
    if start_ok && !b.contains(s.start) {
        ck.push("start", "must lie inside bounds");
    }
    if goal_ok && !b.contains(s.goal) {
        ck.push("goal", "must lie inside bounds");
    }
    if start_ok && goal_ok {
        let d = (s.goal - s.start).length();
        let min = s.planner.resolution.max(1e-6);
        if d < min {
            ck.push(
                "goal",
                format!(
                    "is {d:.3e} m from start: it must be at least planner.resolution = {} m away \
                     (start and goal coincide)",
                    s.planner.resolution
                ),
            );
        }
    }
    ck.range("yaw_deg", &[s.yaw.to_degrees()], -DEG_EPS, DEG_EPS, "deg");
    ck.range("duration", &[s.duration], DURATION_MIN_S, TIME_MAX_S, "s");
    if s.controllers.is_empty() {
        ck.push("controllers", "must name at least one controller");
    }
    for (i, c) in s.controllers.iter().enumerate() {
        if s.controllers[..i].contains(c) {
            ck.push(
                format!("controllers[{i}]"),
                format!("`{c}` is listed twice"),
            );
        }
    }
}

/// 360° and a little rounding: angles are given in degrees in [-360, 360].
const DEG_EPS: f64 = 360.0 + 1e-9;

fn plan_message(e: crate::planning::PlanError) -> String {
    match e {
        crate::planning::PlanError::InvalidConfig { message, .. } => message,
        other => other.to_string(),
    }
}

fn planner(p: &PlannerConfig, ck: &mut Checks) {
    if let Err(crate::planning::PlanError::InvalidConfig { field, message }) = p.validate() {
        ck.push(format!("planner.{field}"), message);
        return;
    }
    ck.range(
        "planner.range",
        &[p.range],
        PLANNER_RANGE_M.0,
        PLANNER_RANGE_M.1,
        "m",
    );
    ck.range(
        "planner.margin",
        &[p.margin],
        0.0,
        PLANNER_MARGIN_MAX_M,
        "m",
    );
    ck.range(
        "planner.resolution",
        &[p.resolution],
        PLANNER_RESOLUTION_MIN_M,
        p.range,
        "m (at most planner.range)",
    );
    if p.max_iterations > MAX_ITERATIONS {
        ck.push(
            "planner.max_iterations",
            format!("must be in [1, {MAX_ITERATIONS}], got {}", p.max_iterations),
        );
    }
    if p.seed > SEED_MAX {
        ck.push(
            "planner.seed",
            format!(
                "must be in [0, {SEED_MAX}] (a TOML integer), got {}",
                p.seed
            ),
        );
    }
}

fn sim(s: &SimConfig, ck: &mut Checks) -> bool {
    let (lo, hi) = PHYSICS_RATE_HZ;
    let mut ok = ck.range("sim.physics_rate_hz", &[s.physics_rate_hz], lo, hi, "Hz");
    if ok {
        ok &= ck.range(
            "sim.control_rate_hz",
            &[s.control_rate_hz],
            CONTROL_RATE_MIN_HZ,
            s.physics_rate_hz,
            "Hz (at most sim.physics_rate_hz)",
        );
    }
    if ok {
        let ratio = s.physics_rate_hz / s.control_rate_hz;
        if (ratio - ratio.round()).abs() > 1e-9 {
            ck.push(
                "sim.control_rate_hz",
                format!(
                    "the physics rate ({} Hz) must be a whole multiple of the control rate ({} Hz)",
                    s.physics_rate_hz, s.control_rate_hz
                ),
            );
            ok = false;
        }
    }
    ok &= ck.range(
        "sim.settle_time_s",
        &[s.settle_time_s],
        0.0,
        SETTLE_MAX_S,
        "s",
    );
    let d = (DISTANCE_MIN_M, DISTANCE_MAX_M);
    ck.range("sim.sensing_range_m", &[s.sensing_range_m], d.0, d.1, "m");
    ck.range("sim.goal_tolerance_m", &[s.goal_tolerance_m], d.0, d.1, "m");
    ck.range(
        "sim.divergence_distance_m",
        &[s.divergence_distance_m],
        d.0,
        DIVERGENCE_MAX,
        "m",
    );
    ck.range(
        "sim.workspace_tolerance_m",
        &[s.workspace_tolerance_m],
        0.0,
        DIVERGENCE_MAX,
        "m",
    );
    ck.range(
        "sim.max_speed_mps",
        &[s.max_speed_mps],
        d.0,
        DIVERGENCE_MAX,
        "m/s",
    );
    if s.mixer {
        ck.range("sim.arm_length_m", &[s.arm_length_m], 1e-3, 10.0, "m");
        ck.range(
            "sim.yaw_coefficient_m",
            &[s.yaw_coefficient_m],
            1e-6,
            10.0,
            "m",
        );
        ck.range(
            "sim.max_rotor_thrust_n",
            &[s.max_rotor_thrust_n],
            1e-3,
            THRUST_MAX_N,
            "N",
        );
    }
    ok
}

fn vehicle(v: &VehicleParams, ck: &mut Checks) -> bool {
    let mut ok = ck.range("vehicle.mass", &[v.mass], MASS_KG.0, MASS_KG.1, "kg");
    ok &= ck.range(
        "vehicle.inertia",
        &v.inertia.to_array(),
        INERTIA_KGM2.0,
        INERTIA_KGM2.1,
        "kg·m²",
    );
    ok &= ck.range(
        "vehicle.body_size",
        &v.body_size.to_array(),
        BODY_SIZE_M.0,
        BODY_SIZE_M.1,
        "m",
    );
    if ok {
        let w = v.mass * GRAVITY;
        if !(v.max_thrust.is_finite() && v.max_thrust > w && v.max_thrust <= THRUST_MAX_N) {
            ck.push(
                "vehicle.max_thrust",
                format!(
                    "must exceed the weight m g = {w:.2} N (or the vehicle cannot hover) and be \
                     <= {THRUST_MAX_N} N, got {} N",
                    v.max_thrust
                ),
            );
            ok = false;
        }
    }
    ok
}

/// `v` is the vehicle when it is valid (for the checks against its mass and thrust).
fn control(c: &ControlConfig, v: Option<&VehicleParams>, s: &SimConfig, ck: &mut Checks) {
    if !(c.max_tilt_deg.is_finite() && c.max_tilt_deg > 0.0 && c.max_tilt_deg < 90.0) {
        ck.push(
            "control.max_tilt_deg",
            format!("must be in (0, 90) degrees, got {}", c.max_tilt_deg),
        );
    }
    let max_thrust = v.map_or(THRUST_MAX_N, |v| v.max_thrust);
    if !(c.min_thrust.is_finite() && c.min_thrust > 0.0 && c.min_thrust < max_thrust) {
        ck.push(
            "control.min_thrust",
            format!(
                "must be > 0 and below vehicle.max_thrust ({max_thrust} N), got {}",
                c.min_thrust
            ),
        );
    }
    let g = GAIN_MAX;
    ck.positive("control.attitude.kp", &c.attitude.kp, g, "N·m/rad");
    ck.positive("control.attitude.kd", &c.attitude.kd, g, "N·m·s/rad");
    ck.positive("control.pd.kp", &c.pd.kp, g, "s⁻²");
    ck.positive("control.pd.kd", &c.pd.kd, g, "s⁻¹");
    ck.positive("control.se3.kp", &c.se3.kp, g, "N/m");
    ck.positive("control.se3.kd", &c.se3.kd, g, "N·s/m");
    ck.positive("control.se3.k_r", &c.se3.k_r, g, "N·m/rad");
    ck.positive("control.se3.k_omega", &c.se3.k_omega, g, "N·m·s/rad");
    let imp = &c.impedance;
    let (lo, hi) = VIRTUAL_MASS_KG;
    if ck.range(
        "control.impedance.virtual_mass",
        &[imp.virtual_mass],
        lo,
        hi,
        "kg",
    ) && imp.coupling == Coupling::Thesis
        && v.is_some_and(|v| imp.virtual_mass <= v.mass)
    {
        let v = v.expect("checked above");
        ck.push(
            "control.impedance.virtual_mass",
            format!(
                "must exceed the vehicle mass ({} kg) with the thesis coupling of eq. (5.9): the \
                 closed loop feels (M_v/m − 1) f_r, so M_v ≤ m would cancel or invert the \
                 repulsion; got {} kg (or set control.impedance.coupling = \"virtual_force\")",
                v.mass, imp.virtual_mass
            ),
        );
    }
    ck.positive("control.impedance.stiffness", &imp.stiffness, g, "N/m");
    ck.positive("control.impedance.damping", &imp.damping, g, "N·s/m");
    ck.positive("control.srf.k_r", &[c.srf.k_r], g, "N·m²");
    ck.positive("control.vrf.k_r", &[c.vrf.k_r], g, "N/m²");
    ck.range("control.vrf.k_m", &[c.vrf.k_m], 0.0, K_M_MAX, "");
    // η0 beyond the sensing range would be silently truncated: the force is felt only for
    // obstacles that are sensed (SPEC, fidelity points).
    for (name, eta0, min_d) in [
        ("srf", c.srf.eta0, c.srf.min_distance),
        ("vrf", c.vrf.eta0, c.vrf.min_distance),
    ] {
        let range_ok = s.sensing_range_m.is_finite() && s.sensing_range_m > 0.0;
        let hi = if range_ok {
            s.sensing_range_m
        } else {
            DISTANCE_MAX_M
        };
        if ck.range(
            &format!("control.{name}.eta0"),
            &[eta0],
            DISTANCE_MIN_M,
            hi,
            "m (at most sim.sensing_range_m: an obstacle beyond it is not sensed)",
        ) && !(min_d.is_finite() && min_d >= MIN_DISTANCE_MIN_M && min_d < eta0)
        {
            ck.push(
                format!("control.{name}.min_distance"),
                format!(
                    "must be >= {MIN_DISTANCE_MIN_M} m and below control.{name}.eta0 ({eta0} m), \
                     got {min_d}"
                ),
            );
        }
    }
    ck.range("control.safety.alpha1", &[c.safety.alpha1], 0.0, g, "s⁻²");
    ck.range("control.safety.alpha2", &[c.safety.alpha2], 0.0, g, "s⁻¹");
    ck.range("control.safety.k_vd", &[c.safety.k_vd], 0.0, g, "kg");
    filter(&c.cbf, ck);
    observer(&c.observer, ck);
}

/// A positive finite number, or the message saying so.
fn positive_number(ck: &mut Checks, field: &str, v: f64) {
    if !(v.is_finite() && v > 0.0) {
        ck.push(field, format!("must be a positive number, got {v}"));
    }
}

/// A finite number ≥ 0, or the message saying so.
fn nonnegative_number(ck: &mut Checks, field: &str, v: f64) {
    if !(v.is_finite() && v >= 0.0) {
        ck.push(field, format!("must be a number ≥ 0, got {v}"));
    }
}

/// `[control.cbf]`: the CBF-QP safety filter ([`crate::safety::FilterConfig`]).
fn filter(c: &FilterConfig, ck: &mut Checks) {
    positive_number(ck, "control.cbf.k0", c.k0);
    positive_number(ck, "control.cbf.k1", c.k1);
    if c.k0.is_finite() && c.k0 > 0.0 && c.k1.is_finite() && c.k1 > 0.0 && c.poles().is_none() {
        // The smallest k1 with real poles, rounded up to a value that passes.
        let mut least = 2.0 * c.k0.sqrt();
        while least * least < 4.0 * c.k0 {
            least = least.next_up();
        }
        ck.push(
            "control.cbf.k1",
            format!(
                "must satisfy k1² ≥ 4·k0 (real poles of the exponential CBF, which its guarantee \
                 needs), got k1 = {} with k0 = {}: k1 ≥ {least} is allowed",
                c.k1, c.k0
            ),
        );
    }
    nonnegative_number(ck, "control.cbf.safety_distance_m", c.safety_distance_m);
    nonnegative_number(ck, "control.cbf.ground_margin_m", c.ground_margin_m);
    if !(1..=32).contains(&c.max_constraints) {
        ck.push(
            "control.cbf.max_constraints",
            format!("must be in 1..=32, got {}", c.max_constraints),
        );
    }
    if !(4..=32).contains(&c.polytope_faces) {
        ck.push(
            "control.cbf.polytope_faces",
            format!("must be in 4..=32, got {}", c.polytope_faces),
        );
    }
    if !(c.tolerance.is_finite() && c.tolerance > 0.0) {
        positive_number(ck, "control.cbf.tolerance", c.tolerance);
    } else if c.tolerance > 1e-3 {
        ck.push(
            "control.cbf.tolerance",
            format!("must be at most 1e-3 m/s², got {}", c.tolerance),
        );
    }
    positive_number(ck, "control.cbf.slack_weight", c.slack_weight);
    let a = c.max_obstacle_accel_mps2;
    if !(a.is_finite() && (0.0..=1e3).contains(&a)) {
        ck.push(
            "control.cbf.max_obstacle_accel_mps2",
            format!("must be in [0, 1000] m/s², got {a}"),
        );
    }
    let lead = c.latency_compensation_s;
    if !(lead.is_finite() && lead >= 0.0) {
        nonnegative_number(ck, "control.cbf.latency_compensation_s", lead);
    } else if lead > 10.0 {
        ck.push(
            "control.cbf.latency_compensation_s",
            format!("must be at most 10 s, got {lead}"),
        );
    }
}

/// `[sensing]`: latency and noise of the sensed obstacle data ([`SensingConfig`]).
fn sensing(c: &SensingConfig, ck: &mut Checks) {
    for (name, v, max) in [
        ("sensing.latency_s", c.latency_s, 10.0),
        ("sensing.position_noise_m", c.position_noise_m, 10.0),
        ("sensing.velocity_noise_mps", c.velocity_noise_mps, 100.0),
    ] {
        if !(v.is_finite() && (0.0..=max).contains(&v)) {
            ck.push(name, format!("must be in [0, {max}], got {v}"));
        }
    }
    crate::perception::config::check(&c.depth, &c.lidar, &c.map, &mut |field, message| {
        ck.push(field, message)
    });
}

/// `[governor]`: the path-parameter governor ([`GovernorConfig`]).
fn governor(c: &GovernorConfig, ck: &mut Checks) {
    nonnegative_number(ck, "governor.error_m", c.error_m);
    positive_number(ck, "governor.span_m", c.span_m);
    positive_number(ck, "governor.time_constant_s", c.time_constant_s);
    nonnegative_number(ck, "governor.hold_s", c.hold_s);
    nonnegative_number(ck, "governor.max_delay_s", c.max_delay_s);
}

/// `[replan]`: online replanning ([`ReplanConfig`]).
fn replan(c: &ReplanConfig, ck: &mut Checks) {
    positive_number(ck, "replan.horizon_s", c.horizon_s);
    positive_number(ck, "replan.max_planning_ms", c.max_planning_ms);
    positive_number(ck, "replan.margin_m", c.margin_m);
    positive_number(ck, "replan.held_back_s", c.held_back_s);
    nonnegative_number(ck, "replan.min_interval_s", c.min_interval_s);
    if c.max_iterations == 0 {
        ck.push("replan.max_iterations", "must be at least 1");
    }
}

fn disturbances(s: &Scene, ck: &mut Checks) {
    if s.disturbances.len() > DISTURBANCES_MAX {
        ck.push(
            "disturbance",
            format!(
                "at most {DISTURBANCES_MAX} disturbances, got {}",
                s.disturbances.len()
            ),
        );
        return;
    }
    for (i, d) in s.disturbances.iter().enumerate() {
        let f = format!("disturbance[{i}]");
        ck.magnitude(&format!("{f}.force"), &d.force.to_array(), FORCE_MAX_N, "N");
        let window = ck.magnitude(&format!("{f}.start"), &[d.start], TIME_MAX_S, "s")
            & ck.magnitude(&format!("{f}.end"), &[d.end], TIME_MAX_S, "s");
        if window && d.end <= d.start {
            ck.push(
                format!("{f}.end"),
                format!("must be after start ({} s), got {} s", d.start, d.end),
            );
        }
        disturbance_profile(d, &f, window && d.end > d.start, ck);
    }
}

/// The fields of a ramp or a turbulence (`window`: start and end are valid).
fn disturbance_profile(d: &Disturbance, f: &str, window: bool, ck: &mut Checks) {
    match d.profile {
        Profile::Step => {}
        Profile::Ramp { rise_s } => {
            if ck.positive(&format!("{f}.rise_s"), &[rise_s], TIME_MAX_S, "s")
                && window
                && 2.0 * rise_s > d.end - d.start
            {
                ck.push(
                    format!("{f}.rise_s"),
                    format!(
                        "the rise and the fall ({rise_s} s each) must fit in the window \
                         ({} s long): at most {} s",
                        d.end - d.start,
                        (d.end - d.start) / 2.0
                    ),
                );
            }
        }
        Profile::Turbulence(t) => {
            ck.range(
                &format!("{f}.sigma"),
                &t.sigma.to_array(),
                0.0,
                FORCE_MAX_N,
                "N",
            );
            let scales = ck.positive(
                &format!("{f}.length_scale"),
                &t.length_scale.to_array(),
                SIZE_MAX_M,
                "m",
            );
            let wind = ck.positive(
                &format!("{f}.mean_wind_mps"),
                &[t.mean_wind_mps],
                WIND_MAX_MPS,
                "m/s",
            );
            ck.magnitude(&format!("{f}.heading_deg"), &[t.heading_deg], 360.0, "deg");
            let tau = t.time_scales().min_element();
            if scales && wind && tau < MIN_TIME_SCALE_S {
                ck.push(
                    format!("{f}.length_scale"),
                    format!(
                        "each scale length over mean_wind_mps must be at least {MIN_TIME_SCALE_S} s \
                         (ten steps of the {} s turbulence grid), got {tau} s: use a scale length \
                         of at least {} m",
                        crate::disturbance::dryden::GRID_S,
                        MIN_TIME_SCALE_S * t.mean_wind_mps
                    ),
                );
            }
        }
    }
}

/// `[control.observer]`: the momentum observer ([`crate::estimation::ObserverConfig`]).
fn observer(c: &ObserverConfig, ck: &mut Checks) {
    ck.positive(
        "control.observer.gain_per_s",
        &[c.gain_per_s],
        OBSERVER_GAIN_MAX,
        "1/s",
    );
    ck.range(
        "control.observer.max_force_rate_n_per_s",
        &[c.max_force_rate_n_per_s],
        0.0,
        FORCE_MAX_N,
        "N/s",
    );
}

/// Checks every obstacle; true when the world is valid (so distances may be queried).
fn obstacles(s: &Scene, ck: &mut Checks) -> bool {
    let obs = &s.world.obstacles;
    if obs.len() > OBSTACLES_MAX {
        ck.push(
            "obstacle",
            format!("at most {OBSTACLES_MAX} obstacles, got {}", obs.len()),
        );
        return false;
    }
    let total: usize = obs.iter().map(|o| o.parts().len()).sum();
    if total > TOTAL_PARTS_MAX {
        ck.push(
            "obstacle",
            format!("at most {TOTAL_PARTS_MAX} shapes in all obstacles together, got {total}"),
        );
        return false;
    }
    let before = ck.errors.len();
    for (i, ob) in obs.iter().enumerate() {
        obstacle(ob, &format!("obstacle[{i}]"), ck);
    }
    ck.errors.len() == before
}

/// Checks one obstacle; `field` names it (`obstacle[3]`).
pub(crate) fn obstacle(ob: &Obstacle, field: &str, ck: &mut Checks) {
    let n = ob.name.chars().count();
    if n == 0 || n > OBSTACLE_NAME_MAX_CHARS || ob.name.chars().any(char::is_control) {
        ck.push(
            format!("{field}.name"),
            format!("must be 1 to {OBSTACLE_NAME_MAX_CHARS} characters, none a control character"),
        );
    }
    let parts = ob.parts();
    if parts.is_empty() {
        ck.push(format!("{field}.parts"), "must list at least one part");
    } else if parts.len() > PARTS_MAX {
        ck.push(
            format!("{field}.parts"),
            format!("at most {PARTS_MAX} parts, got {}", parts.len()),
        );
    }
    for (j, p) in parts.iter().enumerate() {
        let pf = part_field(field, parts.len(), j);
        primitive(p, &pf, ck);
    }
    motion(&ob.motion, &format!("{field}.motion"), ck);
}

fn primitive(p: &Primitive, f: &str, ck: &mut Checks) {
    let c = |ck: &mut Checks, center: Vec3| {
        ck.magnitude(&format!("{f}.center"), &center.to_array(), COORD_MAX_M, "m");
    };
    match *p {
        Primitive::Cuboid { center, half, yaw } => {
            c(ck, center);
            ck.positive(
                &format!("{f}.size"),
                &(half * 2.0).to_array(),
                SIZE_MAX_M,
                "m",
            );
            ck.range(
                &format!("{f}.yaw_deg"),
                &[yaw.to_degrees()],
                -DEG_EPS,
                DEG_EPS,
                "deg",
            );
        }
        Primitive::Sphere { center, radius } => {
            c(ck, center);
            ck.positive(&format!("{f}.radius"), &[radius], SIZE_MAX_M, "m");
        }
        Primitive::Cylinder {
            center,
            radius,
            half_height,
        } => {
            c(ck, center);
            ck.positive(&format!("{f}.radius"), &[radius], SIZE_MAX_M, "m");
            ck.positive(
                &format!("{f}.height"),
                &[half_height * 2.0],
                SIZE_MAX_M,
                "m",
            );
        }
        // A mesh built in code: its triangles were checked when it was made (finite,
        // indices valid, within the triangle budget); its extent is checked here.
        Primitive::Mesh(ref m) => {
            let (lo, hi) = m.shape.aabb();
            ck.magnitude(
                &format!("{f}.vertices"),
                &[lo.to_array(), hi.to_array()].concat(),
                COORD_MAX_M,
                "m",
            );
            let n = m.shape.triangle_count();
            if n > crate::world::mesh::MESH_TRIANGLES_MAX {
                ck.push(
                    format!("{f}.triangles"),
                    format!(
                        "has {n} triangles, more than the budget of {}",
                        crate::world::mesh::MESH_TRIANGLES_MAX
                    ),
                );
            }
        }
    }
}

/// Checks a motion; `f` names it (`obstacle[2].motion`).
pub(crate) fn motion(m: &Motion, f: &str, ck: &mut Checks) {
    let v_max = OBSTACLE_SPEED_MAX_MPS;
    let time = |ck: &mut Checks, name: &str, t: f64| {
        ck.magnitude(&format!("{f}.{name}"), &[t], TIME_MAX_S, "s")
    };
    let window = |ck: &mut Checks, a: f64, b: f64| {
        if time(ck, "start_time", a) & time(ck, "end_time", b) && b <= a {
            ck.push(
                format!("{f}.end_time"),
                format!("must be after start_time ({a} s), got {b} s"),
            );
        }
    };
    let speed = |ck: &mut Checks, v: Vec3| {
        if ck.magnitude(&format!("{f}.velocity"), &v.to_array(), v_max, "m/s") && v.length() > v_max
        {
            ck.push(
                format!("{f}.velocity"),
                format!("speed must be at most {v_max} m/s, got {} m/s", v.length()),
            );
        }
    };
    match m {
        Motion::Static => {}
        Motion::Linear {
            start_time,
            end_time,
            velocity,
        } => {
            window(ck, *start_time, *end_time);
            speed(ck, *velocity);
        }
        Motion::Waypoints { times, offsets } => {
            if times.len() < 2 || times.len() != offsets.len() || times.len() > WAYPOINTS_MAX {
                ck.push(
                    format!("{f}.offsets"),
                    format!(
                        "needs one offset per time and 2 to {WAYPOINTS_MAX} of each (got {} \
                         times, {} offsets)",
                        times.len(),
                        offsets.len()
                    ),
                );
                return;
            }
            if !ck.magnitude(&format!("{f}.times"), times, TIME_MAX_S, "s") {
                return;
            }
            if times.windows(2).any(|w| w[1] <= w[0]) {
                ck.push(format!("{f}.times"), "must be strictly increasing");
                return;
            }
            let mut ok = true;
            for (k, o) in offsets.iter().enumerate() {
                ok &= ck.magnitude(
                    &format!("{f}.offsets[{k}]"),
                    &o.to_array(),
                    COORD_MAX_M,
                    "m",
                );
            }
            if ok {
                for k in 1..times.len() {
                    let v = (offsets[k] - offsets[k - 1]).length() / (times[k] - times[k - 1]);
                    if v.is_nan() || v > v_max {
                        ck.push(
                            format!("{f}.offsets[{k}]"),
                            format!(
                                "moving there from offsets[{}] takes {v:.3e} m/s; obstacle \
                                 speeds must be at most {v_max} m/s",
                                k - 1
                            ),
                        );
                        break;
                    }
                }
            }
        }
        Motion::Periodic {
            amplitude,
            period,
            phase,
        } => {
            let a_ok = ck.magnitude(
                &format!("{f}.amplitude"),
                &amplitude.to_array(),
                COORD_MAX_M,
                "m",
            );
            let p_ok = ck.range(
                &format!("{f}.period"),
                &[*period],
                PERIOD_MIN_S,
                TIME_MAX_S,
                "s",
            );
            ck.range(
                &format!("{f}.phase_deg"),
                &[phase.to_degrees()],
                -DEG_EPS,
                DEG_EPS,
                "deg",
            );
            if a_ok && p_ok {
                let v = amplitude.length() * std::f64::consts::TAU / period;
                if v > v_max {
                    ck.push(
                        format!("{f}.period"),
                        format!(
                            "peak speed 2π |A| / P = {v:.3e} m/s; obstacle speeds must be at \
                             most {v_max} m/s"
                        ),
                    );
                }
            }
        }
        Motion::Crossing {
            at_time,
            velocity,
            start_time,
            end_time,
            offset,
            anchor,
        } => {
            time(ck, "at_time", *at_time);
            window(ck, *start_time, *end_time);
            speed(ck, *velocity);
            ck.magnitude(&format!("{f}.offset"), &offset.to_array(), COORD_MAX_M, "m");
            ck.magnitude(
                &format!("{f}.anchor"),
                &anchor.to_array(),
                4.0 * COORD_MAX_M,
                "m",
            );
        }
    }
}

/// Start and goal clear of the known obstacles by what the planner accepts.
fn clearances(s: &Scene, ck: &mut Checks) {
    // The planner accepts a point with clearance >= margin, but its segment test is only
    // resolution-tolerant (a segment ending closer than margin + resolution may be refused),
    // so an end point closer than margin + resolution can make every plan fail.
    let need = s.planner.margin + s.planner.resolution;
    for (field, p) in [("start", s.start), ("goal", s.goal)] {
        let nearest = s
            .world
            .obstacles
            .iter()
            .filter(|o| o.known)
            .map(|o| (o.signed_distance(p, 0.0).distance, o))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((d, ob)) = nearest {
            if d < need {
                let where_ = if d < 0.0 {
                    format!("is inside obstacle `{}` ({:.3} m deep)", ob.name, -d)
                } else {
                    format!("is {d:.3} m from obstacle `{}`", ob.name)
                };
                ck.push(
                    field,
                    format!(
                        "{where_}; it must be at least planner.margin + planner.resolution = \
                         {} + {} = {need} m from every known obstacle",
                        s.planner.margin, s.planner.resolution
                    ),
                );
            }
        }
    }
}

fn budget(s: &Scene, ck: &mut Checks) {
    let b = s.budget();
    let lim = s.limits;
    let long = Limits::LONG;
    let hint = |cur: f64, ceiling: f64| {
        if cur < ceiling {
            format!(" (or allow long runs: --allow-long, Limits::LONG, up to {ceiling:e})")
        } else {
            String::new()
        }
    };
    if b.physics_steps > lim.physics_steps.min(long.physics_steps) {
        ck.push(
            "duration",
            format!(
                "a flight would take (duration + sim.settle_time_s) × sim.physics_rate_hz = \
                 {:.3e} physics steps, above the limit {:e}: shorten duration or \
                 sim.settle_time_s, or lower sim.physics_rate_hz{}",
                b.physics_steps,
                lim.physics_steps.min(long.physics_steps),
                hint(lim.physics_steps, long.physics_steps)
            ),
        );
    }
    if b.log_rows > lim.log_rows.min(long.log_rows) {
        ck.push(
            "sim.control_rate_hz",
            format!(
                "a flight would log (duration + sim.settle_time_s) × sim.control_rate_hz = \
                 {:.3e} rows, above the limit {:e}: lower sim.control_rate_hz or shorten \
                 duration{}",
                b.log_rows,
                lim.log_rows.min(long.log_rows),
                hint(lim.log_rows, long.log_rows)
            ),
        );
    }
    if b.shape_steps > lim.shape_steps.min(long.shape_steps) {
        ck.push(
            "obstacle",
            format!(
                "a flight would query its shapes (duration + sim.settle_time_s) × \
                 sim.control_rate_hz × shapes{} = {:.3e} times, above the limit {:e}: every \
                 control step senses every shape, and the safety filter and the replanner \
                 work on them; use fewer shapes or a shorter flight, or lower \
                 sim.control_rate_hz{}",
                if s.replan.enabled {
                    format!(" × {REPLAN_SHAPE_WEIGHT} (replan.enabled)")
                } else {
                    String::new()
                },
                b.shape_steps,
                lim.shape_steps.min(long.shape_steps),
                hint(lim.shape_steps, long.shape_steps)
            ),
        );
    }
    if b.planner_checks > lim.planner_checks.min(long.planner_checks) {
        ck.push(
            "planner.max_iterations",
            format!(
                "planning could take max_iterations × ⌈range / resolution⌉ = {:.3e} collision \
                 checks, above the limit {:e}: lower planner.max_iterations or raise \
                 planner.resolution{}",
                b.planner_checks,
                lim.planner_checks.min(long.planner_checks),
                hint(lim.planner_checks, long.planner_checks)
            ),
        );
    }
}
