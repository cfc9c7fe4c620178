//! Per-run summary figures. Every figure is defined in the README ("Summary figures").

use super::monitor::{BreachCause, BreachSteps, EnvelopeExit, TruthMonitor};
use super::{Divergence, LogRow, Mission};
use crate::math::Vec3;
use crate::vehicle::State;
use serde::Serialize;

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Outcome {
    /// Flew the whole time, no contact with an obstacle or the ground, ended at the goal.
    Completed,
    /// Flew the whole time and ended at the goal, but touched an obstacle or the ground.
    CompletedWithContacts,
    /// Flew the whole time but did not end within the goal tolerance.
    GoalNotReached,
    /// Held back safely short of the goal: no contact, the safety filter holding the vehicle
    /// (active within the last second) at low speed when the flight ended, or when its
    /// reference ran so far ahead that the tracking error passed the divergence limit. Not out
    /// of control: the reference or the route was blocked.
    Blocked,
    /// The body centre left the workspace bounds by more than `sim.workspace_tolerance_m` (the
    /// flight was flown to its end; see `left_workspace_s`).
    LeftWorkspace,
    /// Stopped early, out of control: non-finite state, runaway tracking error or speed, or
    /// flipped over.
    Diverged,
}

impl Outcome {
    /// The snake_case name used in files.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::CompletedWithContacts => "completed_with_contacts",
            Outcome::GoalNotReached => "goal_not_reached",
            Outcome::Blocked => "blocked",
            Outcome::LeftWorkspace => "left_workspace",
            Outcome::Diverged => "diverged",
        }
    }
}

/// The figures of one run (the objects of `summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[non_exhaustive]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Controller name.
    pub controller: String,
    /// How the run ended.
    pub outcome: Outcome,
    /// Distinct contact episodes with obstacles (η_min ≤ 0 entered from η_min > 0).
    pub contacts: usize,
    /// Total time in contact with obstacles (s).
    pub contact_time_s: f64,
    /// Names of the obstacles touched, in order of first contact.
    pub contact_obstacles: Vec<String>,
    /// Distinct episodes of touching the ground after take-off.
    pub ground_contacts: usize,
    /// Total time touching the ground after take-off (s).
    pub ground_contact_time_s: f64,
    /// Smallest η_min over the run (m); negative is a penetration depth. Infinite (`null` in
    /// JSON) in a world without obstacles.
    pub min_eta_min_m: f64,
    /// RMS of the tracking error ‖r_r − r‖ over the run (m).
    pub rms_tracking_error_m: f64,
    /// Largest tracking error (m).
    pub max_tracking_error_m: f64,
    /// Largest ‖f_r‖ (N).
    pub peak_repulsive_force_n: f64,
    /// Largest applied thrust T (N).
    pub peak_thrust_n: f64,
    /// ∫ (T − m g)² dt over the run (N²·s): thrust effort beyond hovering.
    pub control_effort: f64,
    /// ∫ ‖τ‖² dt over the run (N²·m²·s).
    pub torque_effort: f64,
    /// Whether the run ended within the goal tolerance of the goal (and did not diverge).
    pub reached_goal: bool,
    /// First time (s) the vehicle came within the goal tolerance of the goal, if it did.
    pub time_to_goal_s: Option<f64>,
    /// Distance from the goal at the end (m); for a flight that diverged to a non-finite
    /// state, from its last finite position.
    pub final_goal_distance_m: f64,
    /// D_s of eq. (5.14) (m).
    pub d_s_m: f64,
    /// Smallest CBF value h(z) (m²).
    pub min_cbf_h: f64,
    /// Time spent outside the safe tube, h(z) < 0 (s).
    pub time_outside_tube_s: f64,
    /// Radius of the safe tube for the body (m): `D_s − ρ`, ρ the half diagonal of the body box
    /// (0.23 m by default). D_s is measured for the centre, so h ≥ 0 does not rule out a contact
    /// of the body when ‖r_d − r‖ > D_s − ρ; inside this tube the body cannot touch a known
    /// static obstacle. Negative when the reference passes closer than ρ to an obstacle.
    pub d_s_body_m: f64,
    /// Smallest body-tube CBF `h_b = (D_s − ρ)|D_s − ρ| − ‖r_d − r‖²` (m²): the CBF of (5.14)
    /// with the tube shrunk by the body's half diagonal (negative throughout when D_s < ρ).
    pub min_cbf_h_body: f64,
    /// Time spent outside the body's safe tube, h_b < 0 (s).
    pub time_outside_body_tube_s: f64,
    /// Time flown (s).
    pub flight_time_s: f64,
    /// Physics steps simulated.
    pub physics_steps: usize,
    /// First time (s) the body centre was more than `sim.workspace_tolerance_m` outside the
    /// workspace bounds, if it was.
    pub left_workspace_s: Option<f64>,
    /// Farthest the body centre went outside the workspace bounds (m; 0 inside).
    pub max_workspace_excess_m: f64,
    /// Whether the run diverged.
    pub diverged: bool,
    /// Why it diverged, if it did (in summary.json its message, e.g. `"tracking error 10.01
    /// m above 10.00 m"`; read back, the numbers have the message's precision).
    #[serde(serialize_with = "divergence_message")]
    #[cfg_attr(
        feature = "serde",
        serde(default, deserialize_with = "divergence_from_message")
    )]
    pub divergence_reason: Option<Divergence>,
    /// Seed of the planner that produced the reference.
    pub seed: u64,
    /// Time (s) during which the safety filter changed the command (`+cbf` controllers; 0
    /// otherwise).
    pub filter_active_s: f64,
    /// Control steps whose filter QP had no solution within the actuation limits.
    pub filter_infeasible_steps: usize,
    /// Control steps commanded by the filter's fallback (slack QP or braking).
    pub filter_fallback_steps: usize,
    /// Smallest barrier value b (m) the filter saw, the ground's counted from take-off on
    /// (null without the filter or without rows).
    pub min_barrier: Option<f64>,
    /// Smallest obstacle barrier `d − ρ − d_s` (m) the filter saw (null without obstacle rows).
    pub min_obstacle_barrier: Option<f64>,
    /// Smallest ground barrier (m) the filter saw after take-off (null without the ground row
    /// or before take-off).
    pub min_ground_barrier: Option<f64>,
    /// Control steps where the truth fell short of the filter's guarantee (the body closer
    /// than d_s to an obstacle, below its ground margin, or touching): see
    /// [`crate::sim::monitor`]. Always 0 without the filter.
    pub guarantee_breaches: usize,
    /// Time (s) of the first breach.
    pub first_breach_s: Option<f64>,
    /// Cause of the first breach.
    pub breach_cause: Option<BreachCause>,
    /// Breach steps per cause.
    pub breach_steps: BreachSteps,
    /// Whether the flight stayed inside the envelope in which the filter's guarantee is stated
    /// (exact sensing, obstacle accelerations within the bound while sensed, the external
    /// force handed to the filter within the margin its rows carry, and the entry condition
    /// `v + w ≤ λ1 (R − ρ − d_s)` at every step); null without the filter.
    pub inside_envelope: Option<bool>,
    /// Why it left the envelope first, if it did.
    pub envelope_exit: Option<EnvelopeExit>,
    /// Largest vehicle speed plus sensed obstacle speed (m/s) over the flight (filter flights).
    pub max_closing_speed_mps: Option<f64>,
    /// The entry condition's speed limit `λ1 (R − ρ − d_s)` (m/s) (filter flights).
    pub entry_speed_limit_mps: Option<f64>,
    /// Number of successful online replans (`--replan`; 0 otherwise).
    pub replans: usize,
    /// Every online replan attempt: time, cause, planning time, new length.
    pub replan_events: Vec<super::ReplanRecord>,
    /// The momentum observer's accuracy (`control.force = "estimated"`; absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "serde", serde(default))]
    pub force_estimate: Option<crate::estimation::ForceEstimate>,
    /// What a depth camera or LiDAR saw against the truth (absent with the oracle).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "serde", serde(default))]
    pub perception: Option<PerceptionSummary>,
}

/// Belief against truth of a flight with a point sensor (`summary.json`'s `perception`).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[non_exhaustive]
pub struct PerceptionSummary {
    /// The sensor model (`depth` or `lidar`).
    pub model: String,
    /// Scans taken.
    pub scans: u64,
    /// Smallest clearance the vehicle believed it had (m): the body box's distance to the
    /// nearest map point within the sensing range (null when it never saw a point there).
    pub min_sensed_clearance_m: Option<f64>,
    /// Control steps at which the believed clearance exceeded the true η_min by more than
    /// 5 cm while the true nearest obstacle was within the sensing range: the map made the
    /// world look emptier than it was.
    pub overestimate_steps: usize,
    /// Time (s) the visibility bound held the vehicle back: the filter acted with the
    /// frontier of the observed free space as its nearest row (the vehicle slowed for space
    /// it had not seen).
    pub visibility_limited_s: f64,
    /// Most points the map held at once.
    pub max_map_points: usize,
}

/// Overestimates of the clearance by more than this (m) are counted.
pub const OVERESTIMATE_M: f64 = 0.05;

impl PerceptionSummary {
    /// Nothing seen yet, with `model`.
    pub fn new(model: crate::perception::SensorModel) -> Self {
        PerceptionSummary {
            model: model.name().to_string(),
            scans: 0,
            min_sensed_clearance_m: None,
            overestimate_steps: 0,
            visibility_limited_s: 0.0,
            max_map_points: 0,
        }
    }

    /// Records one step: the believed clearance (m, +∞ for none), the true η_min (m), the
    /// sensing range (m) and the map's size.
    pub fn record(&mut self, believed: f64, eta_min: f64, range: f64, points: usize) {
        if believed.is_finite() {
            let m = self.min_sensed_clearance_m.get_or_insert(believed);
            *m = m.min(believed);
        }
        if eta_min < range && believed.min(range) - eta_min > OVERESTIMATE_M {
            self.overestimate_steps += 1;
        }
        self.max_map_points = self.max_map_points.max(points);
    }
}

fn divergence_message<S: serde::Serializer>(
    d: &Option<Divergence>,
    serializer: S,
) -> Result<S::Ok, S::Error> {
    match d {
        Some(d) => serializer.collect_str(d),
        None => serializer.serialize_none(),
    }
}

#[cfg(feature = "serde")]
fn divergence_from_message<'de, D: serde::Deserializer<'de>>(
    deserializer: D,
) -> Result<Option<Divergence>, D::Error> {
    use serde::Deserialize;
    match Option::<String>::deserialize(deserializer)? {
        None => Ok(None),
        Some(m) => m.parse().map(Some).map_err(serde::de::Error::custom),
    }
}

/// The filter must have acted this recently (s) at the end for a flight to count as blocked.
const BLOCKED_FILTER_RECENT_S: f64 = 1.0;
/// A blocked vehicle ends slower than this (m/s).
const BLOCKED_SPEED_MPS: f64 = 0.5;

/// Whether η_min (m) is a contact with an obstacle.
fn is_contact(eta_min: f64) -> bool {
    eta_min <= 0.0
}

/// Whether the body touches the ground: after take-off, its lowest point within 1 nm of z = 0.
fn is_ground(airborne: bool, ground_clearance: f64) -> bool {
    airborne && ground_clearance <= 1e-9
}

/// Contact figures of a flight at one instant (see [`crate::sim::Stepper::contacts`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contacts {
    /// Distinct contact episodes with obstacles so far.
    pub contacts: usize,
    /// Distinct episodes of touching the ground after take-off so far.
    pub ground_contacts: usize,
    /// In contact with an obstacle now.
    pub in_contact: bool,
    /// Touching the ground now (after take-off).
    pub on_ground: bool,
    /// Smallest η_min so far (m).
    pub min_eta_min_m: f64,
}

pub(super) struct Accumulator {
    s: Summary,
    names: Vec<String>,
    mass_g: f64,
    goal_tol: f64,
    goal: Vec3,
    in_contact: bool,
    on_ground: bool,
    sq_err: f64,
    samples: usize,
    last_t: f64,
    /// The last finite position recorded (m): where a diverged flight ended.
    last_position: Option<Vec3>,
    /// Last time (s) the filter changed the command.
    last_filter_active: Option<f64>,
    /// Workspace bounds and how far outside them (m) counts as leaving.
    workspace: Option<(crate::planning::Bounds, f64)>,
}

impl Accumulator {
    pub(super) fn new(m: &Mission<'_>, controller: &str) -> Self {
        Accumulator {
            s: Summary {
                scene: String::new(),
                controller: controller.to_string(),
                outcome: Outcome::Completed,
                contacts: 0,
                contact_time_s: 0.0,
                contact_obstacles: Vec::new(),
                ground_contacts: 0,
                ground_contact_time_s: 0.0,
                min_eta_min_m: f64::INFINITY,
                rms_tracking_error_m: 0.0,
                max_tracking_error_m: 0.0,
                peak_repulsive_force_n: 0.0,
                peak_thrust_n: 0.0,
                control_effort: 0.0,
                torque_effort: 0.0,
                reached_goal: false,
                time_to_goal_s: None,
                final_goal_distance_m: f64::INFINITY,
                d_s_m: m.d_s,
                min_cbf_h: f64::INFINITY,
                time_outside_tube_s: 0.0,
                d_s_body_m: m.d_s - m.vehicle.body_half().length(),
                min_cbf_h_body: f64::INFINITY,
                time_outside_body_tube_s: 0.0,
                flight_time_s: 0.0,
                physics_steps: 0,
                left_workspace_s: None,
                max_workspace_excess_m: 0.0,
                diverged: false,
                divergence_reason: None,
                seed: m.seed,
                filter_active_s: 0.0,
                filter_infeasible_steps: 0,
                filter_fallback_steps: 0,
                min_barrier: None,
                min_obstacle_barrier: None,
                min_ground_barrier: None,
                guarantee_breaches: 0,
                first_breach_s: None,
                breach_cause: None,
                breach_steps: BreachSteps::default(),
                inside_envelope: None,
                envelope_exit: None,
                max_closing_speed_mps: None,
                entry_speed_limit_mps: None,
                replans: 0,
                replan_events: Vec::new(),
                force_estimate: None,
                perception: None,
            },
            names: m.world.obstacles.iter().map(|o| o.name.clone()).collect(),
            mass_g: m.vehicle.hover_thrust(),
            goal_tol: m.sim.goal_tolerance_m,
            goal: m.reference.goal(),
            in_contact: false,
            on_ground: false,
            sq_err: 0.0,
            samples: 0,
            last_t: 0.0,
            last_position: None,
            last_filter_active: None,
            workspace: m.bounds.map(|b| (b, m.sim.workspace_tolerance_m)),
        }
    }

    pub(super) fn record(&mut self, row: &LogRow, nearest: Option<usize>, airborne: bool, dt: f64) {
        if row.position.is_finite() {
            self.last_position = Some(row.position);
        }
        let s = &mut self.s;
        let contact = is_contact(row.eta_min);
        if contact {
            if !self.in_contact {
                s.contacts += 1;
            }
            s.contact_time_s += dt;
            if let Some(i) = nearest {
                let name = &self.names[i];
                if !s.contact_obstacles.contains(name) {
                    s.contact_obstacles.push(name.clone());
                }
            }
        }
        self.in_contact = contact;
        let ground = is_ground(airborne, row.ground_clearance);
        if ground {
            if !self.on_ground {
                s.ground_contacts += 1;
            }
            s.ground_contact_time_s += dt;
        }
        self.on_ground = ground;
        s.min_eta_min_m = s.min_eta_min_m.min(row.eta_min);
        self.sq_err += row.tracking_error * row.tracking_error;
        self.samples += 1;
        s.max_tracking_error_m = s.max_tracking_error_m.max(row.tracking_error);
        s.peak_repulsive_force_n = s.peak_repulsive_force_n.max(row.repulsive_force.length());
        s.peak_thrust_n = s.peak_thrust_n.max(row.thrust);
        let dthrust = row.thrust - self.mass_g;
        s.control_effort += dthrust * dthrust * dt;
        s.torque_effort += row.torque.length_squared() * dt;
        s.min_cbf_h = s.min_cbf_h.min(row.cbf_h);
        if row.cbf_h < 0.0 {
            s.time_outside_tube_s += dt;
        }
        let h_body = s.d_s_body_m * s.d_s_body_m.abs() - row.tracking_error * row.tracking_error;
        s.min_cbf_h_body = s.min_cbf_h_body.min(h_body);
        if h_body < 0.0 {
            s.time_outside_body_tube_s += dt;
        }
        if row.cbf_active {
            s.filter_active_s += dt;
            self.last_filter_active = Some(row.t);
        }
        if let Some((b, tol)) = &self.workspace {
            let p = row.position;
            let excess = (b.min - p)
                .max(p - b.max)
                .max(crate::math::Vec3::ZERO)
                .length();
            if excess > s.max_workspace_excess_m {
                s.max_workspace_excess_m = excess;
            }
            if excess > *tol && s.left_workspace_s.is_none() {
                s.left_workspace_s = Some(row.t);
            }
        }
        if row.cbf_infeasible {
            s.filter_infeasible_steps += 1;
        }
        if row.cbf_fallback {
            s.filter_fallback_steps += 1;
        }
        if s.time_to_goal_s.is_none() && (row.position - self.goal).length() <= self.goal_tol {
            s.time_to_goal_s = Some(row.t);
        }
        self.last_t = row.t;
    }

    /// Smallest η_min (m) recorded so far (infinite before the first row).
    pub(super) fn min_eta(&self) -> f64 {
        self.s.min_eta_min_m
    }

    pub(super) fn add_steps(&mut self, n: usize) {
        self.s.physics_steps += n;
    }

    /// The contact figures as they would stand with a state of η_min `eta_min` (m) and ground
    /// clearance `ground_clearance` (m) recorded now.
    pub(super) fn contacts_with(
        &self,
        eta_min: f64,
        ground_clearance: f64,
        airborne: bool,
    ) -> Contacts {
        let in_contact = is_contact(eta_min);
        let on_ground = is_ground(airborne, ground_clearance);
        Contacts {
            contacts: self.s.contacts + usize::from(in_contact && !self.in_contact),
            ground_contacts: self.s.ground_contacts + usize::from(on_ground && !self.on_ground),
            in_contact,
            on_ground,
            min_eta_min_m: self.s.min_eta_min_m.min(eta_min),
        }
    }

    /// The figures recorded so far.
    pub(super) fn summary(&self) -> &Summary {
        &self.s
    }

    pub(super) fn diverge(&mut self, _t: f64, reason: Divergence) {
        self.s.diverged = true;
        self.s.divergence_reason = Some(reason);
    }

    /// The truth monitor's figures (`+cbf` flights).
    pub(super) fn monitored(&mut self, m: &TruthMonitor) {
        let s = &mut self.s;
        s.min_obstacle_barrier = m.min_obstacle_barrier;
        s.min_ground_barrier = m.min_ground_barrier;
        s.min_barrier = match (m.min_obstacle_barrier, m.min_ground_barrier) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        s.guarantee_breaches = m.breaches;
        s.first_breach_s = m.first.map(|f| f.0);
        s.breach_cause = m.first.map(|f| f.1);
        s.breach_steps = m.steps;
        if m.observed > 0 {
            s.inside_envelope = Some(m.envelope_exit.is_none());
            s.envelope_exit = m.envelope_exit;
            s.max_closing_speed_mps = Some(m.max_closing_speed);
            s.entry_speed_limit_mps = Some(m.entry_speed_limit);
        }
    }

    pub(super) fn finish(mut self, state: &State, goal: Vec3, replans: usize) -> Summary {
        let s = &mut self.s;
        s.replans = replans;
        s.rms_tracking_error_m = (self.sq_err / self.samples.max(1) as f64).sqrt();
        // A flight that diverged to a non-finite state ended where it was last finite.
        let end = if state.position.is_finite() {
            Some(state.position)
        } else {
            self.last_position
        };
        s.final_goal_distance_m = end.map_or(f64::INFINITY, |p| (p - goal).length());
        s.flight_time_s = self.last_t;
        s.reached_goal = !s.diverged && s.final_goal_distance_m <= self.goal_tol;
        // Held back by the filter, slowly, without contact: the route was blocked.
        let held = self
            .last_filter_active
            .is_some_and(|a| self.last_t - a <= BLOCKED_FILTER_RECENT_S)
            && state.velocity.length() < BLOCKED_SPEED_MPS
            && s.contacts == 0
            && s.ground_contacts == 0;
        let runaway_reference =
            matches!(s.divergence_reason, Some(Divergence::TrackingError { .. }));
        s.outcome = if s.diverged && !(held && runaway_reference) {
            Outcome::Diverged
        } else if s.left_workspace_s.is_some() {
            Outcome::LeftWorkspace
        } else if s.diverged || (!s.reached_goal && held) {
            Outcome::Blocked
        } else if !s.reached_goal {
            Outcome::GoalNotReached
        } else if s.contacts > 0 || s.ground_contacts > 0 {
            Outcome::CompletedWithContacts
        } else {
            Outcome::Completed
        };
        self.s
    }
}
