//! Where the closed loop takes its reference from ([`ReferenceSource`]): the offline plan's
//! timing law ([`FixedReference`]) or an online source (the governor and the replanner of
//! `crate::replan`), and the record of each online replan.

use crate::planning::{RefPoint, Reference};
use crate::safety::FilterReport;
use crate::vehicle::State;
use crate::world::SensedObstacle;

/// Where the closed loop takes its reference from, each control step: the fixed timing law
/// of the offline plan by default ([`FixedReference`]); online re-timing and re-planning
/// (`crate::replan`) implement it too.
pub trait ReferenceSource {
    /// The reference point at the input's time, given the measured state, what the safety
    /// filter did on the previous control step and what the vehicle senses now.
    fn sample(&mut self, input: &ReferenceInput<'_>) -> RefPoint;
    /// Time (s) at which the reference reaches its end, as far as known at the last sample.
    fn end_time(&self) -> f64;
    /// The latest time (s) [`ReferenceSource::end_time`] can ever report: bounds the flight.
    fn max_end_time(&self) -> f64 {
        self.end_time()
    }
    /// Number of successful online replans so far.
    fn replans(&self) -> usize {
        0
    }
    /// Every online replan attempt so far.
    fn events(&self) -> Vec<ReplanRecord> {
        Vec::new()
    }
}

/// A boxed source is a source (so that a fleet's vehicles can each fly their own kind).
impl<T: ReferenceSource + ?Sized> ReferenceSource for Box<T> {
    fn sample(&mut self, input: &ReferenceInput<'_>) -> RefPoint {
        (**self).sample(input)
    }
    fn end_time(&self) -> f64 {
        (**self).end_time()
    }
    fn max_end_time(&self) -> f64 {
        (**self).max_end_time()
    }
    fn replans(&self) -> usize {
        (**self).replans()
    }
    fn events(&self) -> Vec<ReplanRecord> {
        (**self).events()
    }
}

/// What a [`ReferenceSource`] may read at one control instant.
#[derive(Clone, Copy, Debug)]
pub struct ReferenceInput<'a> {
    /// Time (s).
    pub t: f64,
    /// Measured state.
    pub state: &'a State,
    /// What the safety filter did on the previous control step (`None` without a filter or on
    /// the first step).
    pub filter: Option<&'a FilterReport>,
    /// The obstacles the vehicle senses now (through the scene's sensor model), as the
    /// controller gets them.
    pub sensed: &'a [SensedObstacle],
    /// The local map of sensed points, with a depth camera or a LiDAR (`None` with the
    /// oracle, whose obstacles are in `sensed`).
    pub map: Option<&'a crate::perception::LocalMap>,
}

/// Why an online replan was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[serde(rename_all = "snake_case")]
pub enum ReplanCause {
    /// The reference ahead passes too close to a sensed obstacle.
    Blocked,
    /// The safety filter held the vehicle back too long.
    HeldBack,
}

impl ReplanCause {
    /// The name used in summary.json (`blocked`, `held_back`).
    pub fn name(self) -> &'static str {
        match self {
            ReplanCause::Blocked => "blocked",
            ReplanCause::HeldBack => "held_back",
        }
    }
}

/// One online replan attempt, as logged in summary.json (`replan_events`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub struct ReplanRecord {
    /// Time (s).
    pub t: f64,
    /// Why (`blocked` or `held_back` in files).
    pub cause: ReplanCause,
    /// Whether a new reference was found (otherwise the old one is kept).
    pub success: bool,
    /// Wall time of the planning (ms).
    pub planning_ms: f64,
    /// Planning took longer than the budget `max_planning_ms`.
    pub over_budget: bool,
    /// Length of the new reference (m); 0 when planning failed.
    pub length_m: f64,
    /// The planner's error, when planning failed.
    pub error: Option<String>,
}

/// The offline reference as it is: its constant-speed timing law (5.1).
#[derive(Clone, Copy, Debug)]
pub struct FixedReference<'a>(pub &'a Reference);

impl ReferenceSource for FixedReference<'_> {
    fn sample(&mut self, input: &ReferenceInput<'_>) -> RefPoint {
        self.0.sample(input.t)
    }
    fn end_time(&self) -> f64 {
        self.0.duration()
    }
}
