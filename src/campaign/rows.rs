//! `flights.csv`: one row per flight, stable columns ([`COLUMNS`], defined in the README
//! "Campaigns"). Numbers are written in Rust's shortest round-trip form, so a row read back
//! gives the same values; an absent or non-finite value is an empty field; a field holding a
//! comma or a quote is quoted (RFC 4180).

use crate::sim::Summary;

/// The columns of `flights.csv`, in order.
pub const COLUMNS: &[&str] = &[
    "scene_index",
    "family",
    "scene",
    "scene_seed",
    "planner_seed",
    "redraws",
    "controller",
    "sweep",
    "outcome",
    "contacts",
    "contact_time_s",
    "contact_obstacles",
    "ground_contacts",
    "min_eta_min_m",
    "reached_goal",
    "time_to_goal_s",
    "final_goal_distance_m",
    "rms_tracking_error_m",
    "max_tracking_error_m",
    "peak_repulsive_force_n",
    "peak_thrust_n",
    "control_effort",
    "d_s_m",
    "min_cbf_h",
    "time_outside_tube_s",
    "path_length_m",
    "flight_time_s",
    "filter_active_s",
    "filter_infeasible_steps",
    "filter_fallback_steps",
    "replans",
];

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
    pub redraws: u32,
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
#[derive(Clone, Debug, PartialEq)]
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

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), num)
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

/// The header line of `flights.csv` (with its newline).
pub fn header() -> String {
    format!("{}\n", COLUMNS.join(","))
}

impl FlightRow {
    /// The row as a CSV line (with its newline).
    pub fn to_line(&self) -> String {
        let mut f = vec![
            self.scene_index.to_string(),
            field(&self.family),
            field(&self.scene),
            self.scene_seed.to_string(),
            self.planner_seed.to_string(),
            self.redraws.to_string(),
            field(&self.controller),
            field(&self.sweep),
            field(&self.outcome),
        ];
        match &self.flown {
            Some(x) => f.extend([
                x.contacts.to_string(),
                num(x.contact_time_s),
                field(&x.contact_obstacles),
                x.ground_contacts.to_string(),
                opt(x.min_eta_min_m),
                x.reached_goal.to_string(),
                opt(x.time_to_goal_s),
                num(x.final_goal_distance_m),
                num(x.rms_tracking_error_m),
                num(x.max_tracking_error_m),
                num(x.peak_repulsive_force_n),
                num(x.peak_thrust_n),
                num(x.control_effort),
                opt(x.d_s_m),
                opt(x.min_cbf_h),
                num(x.time_outside_tube_s),
                num(x.path_length_m),
                num(x.flight_time_s),
                num(x.filter_active_s),
                x.filter_infeasible_steps.to_string(),
                x.filter_fallback_steps.to_string(),
                x.replans.to_string(),
            ]),
            None => f.extend(std::iter::repeat_n(String::new(), COLUMNS.len() - 9)),
        }
        let mut s = f.join(",");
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
                COLUMNS.join(",")
            ));
        }
        let col = |i: usize| f[i].as_str();
        let int = |i: usize| -> Result<u64, String> {
            col(i)
                .parse::<u64>()
                .map_err(|_| format!("column {}: `{}` is not a whole number", COLUMNS[i], col(i)))
        };
        let real = |i: usize| -> Result<f64, String> {
            col(i)
                .parse::<f64>()
                .map_err(|_| format!("column {}: `{}` is not a number", COLUMNS[i], col(i)))
        };
        let optr = |i: usize| -> Result<Option<f64>, String> {
            if col(i).is_empty() {
                Ok(None)
            } else {
                real(i).map(Some)
            }
        };
        let outcome = col(8).to_string();
        let flown = if outcome == PLAN_FAILED {
            None
        } else {
            Some(Flown {
                contacts: int(9)?,
                contact_time_s: real(10)?,
                contact_obstacles: col(11).to_string(),
                ground_contacts: int(12)?,
                min_eta_min_m: optr(13)?,
                reached_goal: match col(14) {
                    "true" => true,
                    "false" => false,
                    v => return Err(format!("column reached_goal: `{v}` is not true/false")),
                },
                time_to_goal_s: optr(15)?,
                final_goal_distance_m: real(16)?,
                rms_tracking_error_m: real(17)?,
                max_tracking_error_m: real(18)?,
                peak_repulsive_force_n: real(19)?,
                peak_thrust_n: real(20)?,
                control_effort: real(21)?,
                d_s_m: optr(22)?,
                min_cbf_h: optr(23)?,
                time_outside_tube_s: real(24)?,
                path_length_m: real(25)?,
                flight_time_s: real(26)?,
                filter_active_s: real(27)?,
                filter_infeasible_steps: int(28)?,
                filter_fallback_steps: int(29)?,
                replans: int(30)?,
            })
        };
        Ok(FlightRow {
            scene_index: int(0)?,
            family: col(1).to_string(),
            scene: col(2).to_string(),
            scene_seed: int(3)?,
            planner_seed: int(4)?,
            redraws: u32::try_from(int(5)?).map_err(|_| "column redraws: too large".to_string())?,
            controller: col(6).to_string(),
            sweep: col(7).to_string(),
            outcome,
            flown,
        })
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
