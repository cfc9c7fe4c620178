//! `flights.csv`: one row per flight, stable columns ([`COLUMNS`], defined in the README
//! "Campaigns"). Numbers are written in Rust's shortest round-trip form, so a row read back
//! gives the same values; an absent or non-finite value is an empty field; a field holding a
//! comma or a quote is quoted (RFC 4180).
//!
//! [`COLUMNS`] is the one declaration of the columns: each names its field of [`FlightRow`] or
//! [`Flown`] and its [`Kind`], which says how it is written and read. The writer
//! ([`FlightRow::to_line`]), the reader ([`FlightRow::parse`]) and the Python table use it.

use crate::sim::Summary;

/// What a column holds, and so how it is written and read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A whole number of every row (index, seed).
    Whole,
    /// Text of every row.
    Text,
    /// A count of a flown row (empty for `plan_failed`).
    Count,
    /// A number of a flown row (empty when not finite, and for `plan_failed`).
    Real,
    /// A number of a flown row that may be absent (empty then).
    MaybeReal,
    /// `true` or `false` of a flown row.
    Flag,
    /// Text of a flown row.
    FlownText,
}

/// The value of one cell; `None` in a flown kind for a `plan_failed` row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value<'a> {
    /// [`Kind::Whole`].
    Whole(u64),
    /// [`Kind::Text`] or [`Kind::FlownText`] (empty for `plan_failed`).
    Text(&'a str),
    /// [`Kind::Count`].
    Count(Option<u64>),
    /// [`Kind::Real`] or [`Kind::MaybeReal`].
    Real(Option<f64>),
    /// [`Kind::Flag`].
    Flag(Option<bool>),
}

/// Where a column's value lives, with its type.
#[derive(Clone, Copy)]
enum Access {
    Whole(fn(&FlightRow) -> u64, fn(&mut FlightRow, u64)),
    Text(fn(&FlightRow) -> &str, fn(&mut FlightRow, String)),
    Count(fn(&Flown) -> u64, fn(&mut Flown, u64)),
    Real(fn(&Flown) -> f64, fn(&mut Flown, f64)),
    MaybeReal(fn(&Flown) -> Option<f64>, fn(&mut Flown, Option<f64>)),
    Flag(fn(&Flown) -> bool, fn(&mut Flown, bool)),
    FlownText(fn(&Flown) -> &str, fn(&mut Flown, String)),
}

/// One column of `flights.csv`: its name and where its value lives.
#[derive(Clone, Copy)]
pub struct Column {
    /// The header name.
    pub name: &'static str,
    access: Access,
}

impl std::fmt::Debug for Column {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Column({}, {:?})", self.name, self.kind())
    }
}

const fn col(name: &'static str, access: Access) -> Column {
    Column { name, access }
}

/// The columns of `flights.csv`, in order: the flight's identity (every row), then the figures
/// of a flown row (empty for `plan_failed`).
pub const COLUMNS: &[Column] = &[
    col(
        "scene_index",
        Access::Whole(|r| r.scene_index, |r, v| r.scene_index = v),
    ),
    col("family", Access::Text(|r| &r.family, |r, v| r.family = v)),
    col("scene", Access::Text(|r| &r.scene, |r, v| r.scene = v)),
    col(
        "scene_seed",
        Access::Whole(|r| r.scene_seed, |r, v| r.scene_seed = v),
    ),
    col(
        "planner_seed",
        Access::Whole(|r| r.planner_seed, |r, v| r.planner_seed = v),
    ),
    col(
        "redraws",
        Access::Whole(|r| r.redraws, |r, v| r.redraws = v),
    ),
    col(
        "controller",
        Access::Text(|r| &r.controller, |r, v| r.controller = v),
    ),
    col("sweep", Access::Text(|r| &r.sweep, |r, v| r.sweep = v)),
    col(
        "outcome",
        Access::Text(|r| &r.outcome, |r, v| r.outcome = v),
    ),
    col(
        "contacts",
        Access::Count(|f| f.contacts, |f, v| f.contacts = v),
    ),
    col(
        "contact_time_s",
        Access::Real(|f| f.contact_time_s, |f, v| f.contact_time_s = v),
    ),
    col(
        "contact_obstacles",
        Access::FlownText(|f| &f.contact_obstacles, |f, v| f.contact_obstacles = v),
    ),
    col(
        "ground_contacts",
        Access::Count(|f| f.ground_contacts, |f, v| f.ground_contacts = v),
    ),
    col(
        "min_eta_min_m",
        Access::MaybeReal(|f| f.min_eta_min_m, |f, v| f.min_eta_min_m = v),
    ),
    col(
        "reached_goal",
        Access::Flag(|f| f.reached_goal, |f, v| f.reached_goal = v),
    ),
    col(
        "time_to_goal_s",
        Access::MaybeReal(|f| f.time_to_goal_s, |f, v| f.time_to_goal_s = v),
    ),
    col(
        "final_goal_distance_m",
        Access::Real(
            |f| f.final_goal_distance_m,
            |f, v| f.final_goal_distance_m = v,
        ),
    ),
    col(
        "rms_tracking_error_m",
        Access::Real(
            |f| f.rms_tracking_error_m,
            |f, v| f.rms_tracking_error_m = v,
        ),
    ),
    col(
        "max_tracking_error_m",
        Access::Real(
            |f| f.max_tracking_error_m,
            |f, v| f.max_tracking_error_m = v,
        ),
    ),
    col(
        "peak_repulsive_force_n",
        Access::Real(
            |f| f.peak_repulsive_force_n,
            |f, v| f.peak_repulsive_force_n = v,
        ),
    ),
    col(
        "peak_thrust_n",
        Access::Real(|f| f.peak_thrust_n, |f, v| f.peak_thrust_n = v),
    ),
    col(
        "control_effort",
        Access::Real(|f| f.control_effort, |f, v| f.control_effort = v),
    ),
    col("d_s_m", Access::MaybeReal(|f| f.d_s_m, |f, v| f.d_s_m = v)),
    col(
        "min_cbf_h",
        Access::MaybeReal(|f| f.min_cbf_h, |f, v| f.min_cbf_h = v),
    ),
    col(
        "time_outside_tube_s",
        Access::Real(|f| f.time_outside_tube_s, |f, v| f.time_outside_tube_s = v),
    ),
    col(
        "path_length_m",
        Access::Real(|f| f.path_length_m, |f, v| f.path_length_m = v),
    ),
    col(
        "flight_time_s",
        Access::Real(|f| f.flight_time_s, |f, v| f.flight_time_s = v),
    ),
    col(
        "filter_active_s",
        Access::Real(|f| f.filter_active_s, |f, v| f.filter_active_s = v),
    ),
    col(
        "filter_infeasible_steps",
        Access::Count(
            |f| f.filter_infeasible_steps,
            |f, v| f.filter_infeasible_steps = v,
        ),
    ),
    col(
        "filter_fallback_steps",
        Access::Count(
            |f| f.filter_fallback_steps,
            |f, v| f.filter_fallback_steps = v,
        ),
    ),
    col(
        "replans",
        Access::Count(|f| f.replans, |f, v| f.replans = v),
    ),
    col(
        "min_obstacle_barrier_m",
        Access::MaybeReal(
            |f| f.min_obstacle_barrier_m,
            |f, v| f.min_obstacle_barrier_m = v,
        ),
    ),
    col(
        "min_ground_barrier_m",
        Access::MaybeReal(
            |f| f.min_ground_barrier_m,
            |f, v| f.min_ground_barrier_m = v,
        ),
    ),
    col(
        "guarantee_breaches",
        Access::Count(|f| f.guarantee_breaches, |f, v| f.guarantee_breaches = v),
    ),
    col(
        "breach_cause",
        Access::FlownText(|f| &f.breach_cause, |f, v| f.breach_cause = v),
    ),
    col(
        "inside_envelope",
        Access::FlownText(|f| &f.inside_envelope, |f, v| f.inside_envelope = v),
    ),
    col(
        "envelope_exit",
        Access::FlownText(|f| &f.envelope_exit, |f, v| f.envelope_exit = v),
    ),
    col(
        "max_closing_speed_mps",
        Access::MaybeReal(
            |f| f.max_closing_speed_mps,
            |f, v| f.max_closing_speed_mps = v,
        ),
    ),
    col(
        "left_workspace_s",
        Access::MaybeReal(|f| f.left_workspace_s, |f, v| f.left_workspace_s = v),
    ),
    col(
        "min_sensed_clearance_m",
        Access::MaybeReal(
            |f| f.min_sensed_clearance_m,
            |f, v| f.min_sensed_clearance_m = v,
        ),
    ),
    col(
        "overestimate_steps",
        Access::Count(|f| f.overestimate_steps, |f, v| f.overestimate_steps = v),
    ),
    col(
        "visibility_limited_s",
        Access::MaybeReal(
            |f| f.visibility_limited_s,
            |f, v| f.visibility_limited_s = v,
        ),
    ),
];

impl Column {
    /// What the column holds.
    pub fn kind(&self) -> Kind {
        match self.access {
            Access::Whole(..) => Kind::Whole,
            Access::Text(..) => Kind::Text,
            Access::Count(..) => Kind::Count,
            Access::Real(..) => Kind::Real,
            Access::MaybeReal(..) => Kind::MaybeReal,
            Access::Flag(..) => Kind::Flag,
            Access::FlownText(..) => Kind::FlownText,
        }
    }

    /// The column's value in `row`.
    pub fn value<'a>(&self, row: &'a FlightRow) -> Value<'a> {
        let f = row.flown.as_ref();
        match self.access {
            Access::Whole(get, _) => Value::Whole(get(row)),
            Access::Text(get, _) => Value::Text(get(row)),
            Access::Count(get, _) => Value::Count(f.map(get)),
            Access::Real(get, _) => Value::Real(f.map(get)),
            Access::MaybeReal(get, _) => Value::Real(f.and_then(get)),
            Access::Flag(get, _) => Value::Flag(f.map(get)),
            Access::FlownText(get, _) => Value::Text(f.map_or("", get)),
        }
    }

    /// The column's field in `row` as CSV text.
    fn write(&self, row: &FlightRow) -> String {
        match self.value(row) {
            Value::Whole(n) => n.to_string(),
            Value::Text(s) => field(s),
            Value::Count(n) => n.map_or(String::new(), |n| n.to_string()),
            Value::Real(x) => x.map_or(String::new(), num),
            Value::Flag(b) => b.map_or(String::new(), |b| b.to_string()),
        }
    }

    /// Reads the column's field `text` into `row` (a flown kind into `row.flown`, left alone
    /// for a `plan_failed` row).
    fn read(&self, text: &str, row: &mut FlightRow) -> Result<(), String> {
        let whole = || {
            text.parse::<u64>()
                .map_err(|_| format!("column {}: `{text}` is not a whole number", self.name))
        };
        let real = || {
            text.parse::<f64>()
                .map_err(|_| format!("column {}: `{text}` is not a number", self.name))
        };
        match (self.access, row.flown.as_mut()) {
            (Access::Whole(_, set), _) => set(row, whole()?),
            (Access::Text(_, set), _) => set(row, text.to_string()),
            (_, None) => {}
            (Access::Count(_, set), Some(f)) => set(f, whole()?),
            (Access::Real(_, set), Some(f)) => set(f, real()?),
            (Access::MaybeReal(_, set), Some(f)) => {
                set(f, if text.is_empty() { None } else { Some(real()?) })
            }
            (Access::Flag(_, set), Some(f)) => set(
                f,
                match text {
                    "true" => true,
                    "false" => false,
                    v => return Err(format!("column {}: `{v}` is not true/false", self.name)),
                },
            ),
            (Access::FlownText(_, set), Some(f)) => set(f, text.to_string()),
        }
        Ok(())
    }
}

/// The column names, in order.
pub fn column_names() -> Vec<&'static str> {
    COLUMNS.iter().map(|c| c.name).collect()
}

/// The columns of `timings.csv`, in order (wall-clock, not reproducible).
pub const TIMING_COLUMNS: &[&str] = &["scene_index", "controller", "sweep", "plan_ms", "flight_ms"];

/// The outcome of a scene whose reference could not be planned.
pub const PLAN_FAILED: &str = "plan_failed";

/// One row of `flights.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightRow {
    /// Scene index in the campaign.
    pub scene_index: u64,
    /// Family that drew the scene (`file` for scene files).
    pub family: String,
    /// Scene name.
    pub scene: String,
    /// Seed the scene was generated with (the planner seed for scene files).
    pub scene_seed: u64,
    /// Planner seed of the reference.
    pub planner_seed: u64,
    /// Generator redraws.
    pub redraws: u64,
    /// Controller name.
    pub controller: String,
    /// Sweep point label (`key=value;…`, empty without sweeps).
    pub sweep: String,
    /// Outcome: a flight outcome or `plan_failed`.
    pub outcome: String,
    /// The flight's summary; `None` for `plan_failed`.
    pub flown: Option<Flown>,
}

/// The figures of a flown row (see the README for each definition).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Flown {
    /// Contact episodes with obstacles.
    pub contacts: u64,
    /// Time in contact with obstacles (s).
    pub contact_time_s: f64,
    /// Obstacles touched, `;`-separated.
    pub contact_obstacles: String,
    /// Ground contact episodes after take-off.
    pub ground_contacts: u64,
    /// Smallest η_min (m), `None` without obstacles.
    pub min_eta_min_m: Option<f64>,
    /// Whether the flight ended at the goal.
    pub reached_goal: bool,
    /// First time within the goal tolerance (s).
    pub time_to_goal_s: Option<f64>,
    /// Distance from the goal at the end (m).
    pub final_goal_distance_m: f64,
    /// RMS tracking error (m).
    pub rms_tracking_error_m: f64,
    /// Largest tracking error (m).
    pub max_tracking_error_m: f64,
    /// Largest ‖f_r‖ (N).
    pub peak_repulsive_force_n: f64,
    /// Largest thrust (N).
    pub peak_thrust_n: f64,
    /// ∫ (T − m g)² dt (N² s).
    pub control_effort: f64,
    /// D_s of (5.14) (m), `None` without known obstacles.
    pub d_s_m: Option<f64>,
    /// Smallest h(z) (m²), `None` when not finite.
    pub min_cbf_h: Option<f64>,
    /// Time with h(z) < 0 (s).
    pub time_outside_tube_s: f64,
    /// Length of the planned path (m).
    pub path_length_m: f64,
    /// Time flown (s).
    pub flight_time_s: f64,
    /// Time the safety filter changed the command (s; `+cbf` controllers).
    pub filter_active_s: f64,
    /// Control steps whose filter QP was infeasible.
    pub filter_infeasible_steps: u64,
    /// Control steps commanded by the filter's fallback.
    pub filter_fallback_steps: u64,
    /// Successful online replans.
    pub replans: u64,
    /// Smallest obstacle barrier the filter saw (m; filter flights).
    pub min_obstacle_barrier_m: Option<f64>,
    /// Smallest ground barrier the filter saw after take-off (m; filter flights).
    pub min_ground_barrier_m: Option<f64>,
    /// Steps where the truth fell short of the filter's guarantee (filter flights).
    pub guarantee_breaches: u64,
    /// Cause of the first breach (`infeasible`, `obstacle_acceleration`, `sensing`,
    /// `truncation`, `external_force`, `lag`, `tilt`; empty without one).
    pub breach_cause: String,
    /// `true` or `false` for filter flights (inside the guarantee's envelope); empty otherwise.
    pub inside_envelope: String,
    /// Why the flight left the envelope first (`speed`, `obstacle_acceleration`, `sensing`,
    /// `external_force`).
    pub envelope_exit: String,
    /// Largest vehicle plus sensed obstacle speed (m/s; filter flights).
    pub max_closing_speed_mps: Option<f64>,
    /// First time outside the workspace bounds (s).
    pub left_workspace_s: Option<f64>,
    /// Smallest clearance the vehicle believed it had from its depth camera's or LiDAR's map
    /// (m; empty with the oracle, or when it never saw a point), beside the true
    /// `min_eta_min_m`.
    pub min_sensed_clearance_m: Option<f64>,
    /// Control steps at which the map's clearance exceeded the true η_min by more than 5 cm
    /// (0 with the oracle, whose belief is the truth).
    pub overestimate_steps: u64,
    /// Time (s) the visibility bound held the vehicle back (empty with the oracle).
    pub visibility_limited_s: Option<f64>,
}

impl Flown {
    /// The row figures of a flight summary and its path length (m).
    pub fn from_summary(s: &Summary, path_length_m: f64) -> Flown {
        let fin = |x: f64| x.is_finite().then_some(x);
        Flown {
            contacts: s.contacts as u64,
            contact_time_s: s.contact_time_s,
            contact_obstacles: s
                .contact_obstacles
                .iter()
                .map(|n| n.replace([',', ';', '"', '\n', '\r'], "_"))
                .collect::<Vec<_>>()
                .join(";"),
            ground_contacts: s.ground_contacts as u64,
            min_eta_min_m: fin(s.min_eta_min_m),
            reached_goal: s.reached_goal,
            time_to_goal_s: s.time_to_goal_s.and_then(fin),
            final_goal_distance_m: s.final_goal_distance_m,
            rms_tracking_error_m: s.rms_tracking_error_m,
            max_tracking_error_m: s.max_tracking_error_m,
            peak_repulsive_force_n: s.peak_repulsive_force_n,
            peak_thrust_n: s.peak_thrust_n,
            control_effort: s.control_effort,
            d_s_m: fin(s.d_s_m),
            min_cbf_h: fin(s.min_cbf_h),
            time_outside_tube_s: s.time_outside_tube_s,
            path_length_m,
            flight_time_s: s.flight_time_s,
            filter_active_s: s.filter_active_s,
            filter_infeasible_steps: s.filter_infeasible_steps as u64,
            filter_fallback_steps: s.filter_fallback_steps as u64,
            replans: s.replans as u64,
            min_obstacle_barrier_m: s.min_obstacle_barrier.and_then(fin),
            min_ground_barrier_m: s.min_ground_barrier.and_then(fin),
            guarantee_breaches: s.guarantee_breaches as u64,
            breach_cause: s
                .breach_cause
                .map_or(String::new(), |c| c.name().to_string()),
            inside_envelope: s.inside_envelope.map_or(String::new(), |b| b.to_string()),
            envelope_exit: s
                .envelope_exit
                .map_or(String::new(), |e| e.name().to_string()),
            max_closing_speed_mps: s.max_closing_speed_mps.and_then(fin),
            left_workspace_s: s.left_workspace_s.and_then(fin),
            min_sensed_clearance_m: s
                .perception
                .as_ref()
                .and_then(|p| p.min_sensed_clearance_m)
                .and_then(fin),
            overestimate_steps: s
                .perception
                .as_ref()
                .map_or(0, |p| p.overestimate_steps as u64),
            visibility_limited_s: s.perception.as_ref().map(|p| p.visibility_limited_s),
        }
    }
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Splits one CSV line into fields (RFC 4180 quoting).
pub fn split(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Why a `flights.csv` whose first line is `found` cannot be continued or merged by this
/// quadnav: the columns it lacks (it was written by an earlier version) or the count of
/// columns it has, and what to do instead.
pub fn header_mismatch(found: &str) -> String {
    let ours = column_names();
    let theirs: Vec<&str> = found.trim_end().split(',').collect();
    let version = env!("CARGO_PKG_VERSION");
    if theirs.len() < ours.len() && ours[..theirs.len()] == theirs[..] {
        format!(
            "its header has {} columns, quadnav {version} writes {} (it was written by an earlier \
             quadnav, without {}); finish it with the quadnav that started it, or run into a new folder",
            theirs.len(),
            ours.len(),
            ours[theirs.len()..].join(", ")
        )
    } else {
        format!(
            "its header is not the one quadnav {version} writes ({} columns, expected {} starting \
             `scene_index,family,…`); finish it with the quadnav that started it, or run into a new folder",
            theirs.len(),
            ours.len()
        )
    }
}

/// The header line of `flights.csv` (with its newline).
pub fn header() -> String {
    format!("{}\n", column_names().join(","))
}

impl FlightRow {
    /// The row as a CSV line (with its newline).
    pub fn to_line(&self) -> String {
        let mut s = COLUMNS
            .iter()
            .map(|c| c.write(self))
            .collect::<Vec<_>>()
            .join(",");
        s.push('\n');
        s
    }

    /// Parses a line written by [`FlightRow::to_line`] (without its newline).
    ///
    /// # Errors
    /// A message naming the column that is missing or malformed.
    pub fn parse(line: &str) -> Result<FlightRow, String> {
        let f = split(line);
        if f.len() != COLUMNS.len() {
            return Err(format!(
                "{} fields, expected {} ({})",
                f.len(),
                COLUMNS.len(),
                column_names().join(",")
            ));
        }
        let mut row = FlightRow {
            scene_index: 0,
            family: String::new(),
            scene: String::new(),
            scene_seed: 0,
            planner_seed: 0,
            redraws: 0,
            controller: String::new(),
            sweep: String::new(),
            outcome: String::new(),
            flown: None,
        };
        let (identity, figures): (Vec<_>, Vec<_>) = COLUMNS
            .iter()
            .zip(&f)
            .partition(|(c, _)| matches!(c.kind(), Kind::Whole | Kind::Text));
        for (c, text) in identity {
            c.read(text, &mut row)?;
        }
        if row.outcome != PLAN_FAILED {
            row.flown = Some(Flown::default());
        }
        for (c, text) in figures {
            c.read(text, &mut row)?;
        }
        Ok(row)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_fields_round_trip() {
        let s = format!("{},{},plain", field("a,b"), field("say \"hi\""));
        assert_eq!(split(&s), vec!["a,b", "say \"hi\"", "plain"]);
    }

    #[test]
    fn a_flown_row_round_trips_through_every_column() {
        // GIVEN a row whose figures are all different (one absent, names needing quotes)
        let r = FlightRow {
            scene_index: 7,
            family: "warehouse".into(),
            scene: "warehouse-5".into(),
            scene_seed: (1 << 53) - 1,
            planner_seed: 12,
            redraws: 2,
            controller: "vrf+cbf".into(),
            sweep: "disturbance=[{start = 1.0, end = 2.0}]".into(),
            outcome: "completed_with_contacts".into(),
            flown: Some(Flown {
                contacts: 3,
                contact_time_s: 0.25,
                contact_obstacles: "rack-1;crate-2".into(),
                ground_contacts: 1,
                min_eta_min_m: Some(-0.012),
                reached_goal: true,
                time_to_goal_s: None,
                final_goal_distance_m: 0.1 + 0.2,
                rms_tracking_error_m: 0.05,
                max_tracking_error_m: 0.5,
                peak_repulsive_force_n: 2.5,
                peak_thrust_n: 9.0,
                control_effort: 1e-9,
                d_s_m: Some(0.4),
                min_cbf_h: Some(0.03),
                time_outside_tube_s: 0.0,
                path_length_m: 16.75,
                flight_time_s: 17.0,
                filter_active_s: 0.75,
                filter_infeasible_steps: 4,
                filter_fallback_steps: 5,
                replans: 6,
                min_obstacle_barrier_m: Some(0.125),
                min_ground_barrier_m: None,
                guarantee_breaches: 7,
                breach_cause: "sensing".into(),
                inside_envelope: "false".into(),
                envelope_exit: "speed".into(),
                max_closing_speed_mps: Some(6.5),
                left_workspace_s: Some(12.5),
                min_sensed_clearance_m: Some(0.375),
                overestimate_steps: 8,
                visibility_limited_s: Some(1.5),
            }),
        };
        // WHEN it is written and read back THEN it is the same row, one field per column
        let line = r.to_line();
        assert_eq!(FlightRow::parse(line.trim_end()).unwrap(), r);
        assert_eq!(split(line.trim_end()).len(), COLUMNS.len());
        assert!(line.contains(",0.30000000000000004,") && line.contains(",vrf+cbf,"));
        // AND the header names every column once
        let mut names = column_names();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), COLUMNS.len());
    }

    #[test]
    fn a_malformed_field_is_named_by_its_column() {
        let mut f = split(
            FlightRow {
                scene_index: 0,
                family: "forest".into(),
                scene: "forest-1".into(),
                scene_seed: 1,
                planner_seed: 1,
                redraws: 0,
                controller: "se3".into(),
                sweep: String::new(),
                outcome: "completed".into(),
                flown: Some(Flown::default()),
            }
            .to_line()
            .trim_end(),
        );
        f[14] = "yes".into();
        let e = FlightRow::parse(&f.join(",")).unwrap_err();
        assert_eq!(COLUMNS[14].name, "reached_goal");
        assert!(e.contains("column reached_goal: `yes`"), "{e}");
    }

    #[test]
    fn plan_failed_row_round_trips() {
        let r = FlightRow {
            scene_index: 3,
            family: "forest".into(),
            scene: "forest-9".into(),
            scene_seed: 9,
            planner_seed: 11,
            redraws: 0,
            controller: "vrf".into(),
            sweep: "control.vrf.k_m=[1,2]".into(),
            outcome: PLAN_FAILED.into(),
            flown: None,
        };
        let line = r.to_line();
        assert_eq!(FlightRow::parse(line.trim_end()).unwrap(), r);
    }
}
