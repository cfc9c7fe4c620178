//! Online replanning (`--replan`, `[replan]`): when the reference ahead passes too close to a
//! sensed obstacle the planner did not know (unknown or moving), or the safety filter has held
//! the vehicle back for too long, RRT-Connect plans again from the vehicle's position over the
//! known obstacles plus the sensed ones, and the new reference takes over.
//!
//! - **Trigger "blocked"**: some point of the reference within `horizon_s` ahead (sampled every
//!   0.1 s) has a clearance below `margin_m` to an obstacle that is sensed now (within
//!   `sim.sensing_range_m` of the vehicle), seen through the sensor model, and unknown or
//!   moving; with a depth camera or a LiDAR, to a point of the local map (taken again every
//!   0.1 s), known obstacles' points included. Moving obstacles are predicted at constant sensed velocity to the instant the
//!   reference gets there.
//! - **Trigger "held back"**: the governor's delay grew by more than `held_back_s` since the
//!   last replan (the filter held the vehicle back that long).
//! - At most one replan per `min_interval_s`.
//! - **Planning**: RRT-Connect (the scene's planner settings, seed = scene seed + replan count,
//!   at most `max_iterations`, margin raised to `margin_m + 0.05` m but below the start's
//!   clearance) from the vehicle position to the goal; the obstacles are the
//!   known ones at rest and the sensed ones at their sensed position, moving ones swept over
//!   `horizon_s` at their sensed velocity, or the map's points. Planning is taken as instantaneous in simulated
//!   time; its wall time is measured and logged, and a plan slower than `max_planning_ms` is
//!   flagged (`over_budget`) but still used, so that runs stay deterministic.
//! - **Splice**: the new reference starts at the vehicle position and is flown at the old
//!   reference's speed; the governor restarts at the current rate σ̇, so the reference velocity
//!   is continuous in direction-free magnitude and ramps with the governor's time constant.

use super::{Governor, GovernorConfig};
use crate::math::Vec3;
use crate::perception::PointCloud;
use crate::planning::{rrt_connect, Bounds, ClearanceQuery, PlannerConfig, RefPoint, Reference};
use crate::sim::{ReferenceInput, ReferenceSource, ReplanCause, ReplanRecord};
use crate::world::{KnownWorld, SensedObstacle, World};
use serde::{Deserialize, Serialize};

/// `[replan]`: online replanning settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReplanConfig {
    /// Whether to replan online (`--replan` sets it). Default false.
    pub enabled: bool,
    /// How far ahead (s of reference) the "blocked" trigger looks. Default 3.
    pub horizon_s: f64,
    /// Planning-time budget (ms); slower plans are flagged in the log. Default 100.
    pub max_planning_ms: f64,
    /// Shortest time (s) between two replans. Default 1.
    pub min_interval_s: f64,
    /// Clearance (m) of the reference ahead below which it counts as blocked. Default 0.35.
    pub margin_m: f64,
    /// Governor delay (s) accumulated since the last replan that triggers a replan. Default 1.
    pub held_back_s: f64,
    /// Iteration limit of each online plan. Default 5000.
    pub max_iterations: usize,
    /// Most replans per flight. Default 20.
    pub max_replans: usize,
}

impl Default for ReplanConfig {
    fn default() -> Self {
        ReplanConfig {
            enabled: false,
            horizon_s: 3.0,
            max_planning_ms: 100.0,
            min_interval_s: 1.0,
            margin_m: 0.35,
            held_back_s: 1.0,
            max_iterations: 5000,
            max_replans: 20,
        }
    }
}

/// One replan, as logged in summary.json (`replan_events`).
pub type ReplanEvent = ReplanRecord;

/// What the online planner sees: the known obstacles at rest plus the sensed ones, moving
/// ones swept over the horizon at their sensed velocity — without the part of a sweep that
/// passes the vehicle where it is now (an intruder on the vehicle's own line would otherwise
/// enclose the start, and no escape could be planned; the safety filter guards that moment).
struct SensedWorld<'a> {
    known: KnownWorld<'a>,
    world: &'a World,
    /// Per sensed obstacle: its index and the displacements (m) of the samples of its sweep.
    samples: Vec<(usize, Vec<Vec3>)>,
    /// The map's points, with a depth camera or a LiDAR.
    cloud: Option<&'a PointCloud>,
}

impl<'a> SensedWorld<'a> {
    /// Sweeps of `sensed` (index, displacement now, velocity) over `horizon` (s) in 6 steps,
    /// leaving out every sample of a moving obstacle that comes within `exclude` (m) of the
    /// vehicle at `start`; with the map's points `cloud` (a point sensor).
    fn new(
        world: &'a World,
        sensed: &[(usize, Vec3, Vec3)],
        horizon: f64,
        start: Vec3,
        exclude: f64,
        cloud: Option<&'a PointCloud>,
    ) -> Self {
        let samples = sensed
            .iter()
            .map(|&(i, offset, v)| {
                let ob = &world.obstacles[i];
                let moving = v.length() > 0.0;
                let steps = if moving { 6 } else { 0 };
                let kept = (0..=steps)
                    .map(|k| offset + v * (horizon * k as f64 / steps.max(1) as f64))
                    .filter(|&d| {
                        !moving
                            || ob
                                .parts()
                                .iter()
                                .map(|part| part.signed_distance(start, d).distance)
                                .fold(f64::INFINITY, f64::min)
                                >= exclude
                    })
                    .collect();
                (i, kept)
            })
            .collect();
        SensedWorld {
            known: world.known(),
            world,
            samples,
            cloud,
        }
    }
}

impl ClearanceQuery for SensedWorld<'_> {
    fn clearance(&self, p: Vec3) -> f64 {
        let mut c = self.known.clearance(p);
        if let Some(cloud) = self.cloud {
            c = c.min(cloud.distance(p));
        }
        for (i, displacements) in &self.samples {
            let ob = &self.world.obstacles[*i];
            for &d in displacements {
                for part in ob.parts() {
                    c = c.min(part.signed_distance(p, d).distance);
                }
            }
        }
        c
    }
}

/// The part of a moving obstacle's sweep within this many times the planning margin of the
/// vehicle is left out of the online planner's world.
const EXCLUDE_FACTOR: f64 = 1.2;
/// How far (m) the online planner's workspace grows around a vehicle outside the bounds.
const BOUNDS_SLACK_M: f64 = 0.05;

/// The reference source of `--replan`: the current reference, governed, replaced online.
pub struct Replanner {
    cfg: ReplanConfig,
    planner: PlannerConfig,
    bounds: Bounds,
    world: World,
    goal: Vec3,
    speed: f64,
    yaw: f64,
    gov_cfg: GovernorConfig,
    reference: Reference,
    /// Clock time (s) at which the current reference started.
    t0: f64,
    governor: Governor,
    /// Governor delay accumulated by earlier references (s).
    delay_before: f64,
    last_replan: f64,
    delay_at_replan: f64,
    max_end: f64,
    events: Vec<ReplanEvent>,
    sensed: Vec<(usize, Vec3, Vec3)>,
    /// The map's points as last taken (with a point sensor), and when (s).
    cloud: Option<(PointCloud, f64)>,
    /// Whether each map point of the last take was news (not explained by a known obstacle),
    /// by its position's bits: a point the sensor has not seen again since is where it was,
    /// and its answer is taken over without a clearance query.
    news: NewsMemo,
    /// Scratch: the memo being made.
    news_next: NewsMemo,
}

/// [`Replanner`]'s memo of which map points are news, keyed by the bits of their position.
type NewsMemo = std::collections::HashMap<[u64; 3], bool, foldhash::fast::FixedState>;

impl std::fmt::Debug for Replanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Replanner")
            .field("events", &self.events)
            .finish()
    }
}

impl Replanner {
    /// A replanner starting on `reference` in `world` (moving obstacles anchored); it sees the
    /// obstacles the vehicle senses ([`ReferenceInput::sensed`]).
    pub fn new(
        cfg: &ReplanConfig,
        planner: &PlannerConfig,
        bounds: Bounds,
        world: &World,
        reference: &Reference,
        governor: &GovernorConfig,
    ) -> Self {
        let max_end = 3.0 * reference.duration() + governor.max_delay_s;
        Replanner {
            cfg: cfg.clone(),
            planner: planner.clone(),
            bounds,
            world: world.clone(),
            goal: reference.goal(),
            speed: reference.speed(),
            yaw: reference.yaw(),
            gov_cfg: governor.clone(),
            reference: reference.clone(),
            t0: 0.0,
            governor: Governor::new(governor),
            delay_before: 0.0,
            last_replan: f64::NEG_INFINITY,
            delay_at_replan: 0.0,
            max_end,
            events: Vec::new(),
            sensed: Vec::new(),
            cloud: None,
            news: NewsMemo::default(),
            news_next: NewsMemo::default(),
        }
    }

    /// Every replan so far.
    pub fn log(&self) -> &[ReplanEvent] {
        &self.events
    }

    /// The reference flown now.
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// Fills `self.sensed` with the unknown or moving obstacles among those the vehicle senses:
    /// index, sensed displacement (m) and velocity (m/s).
    fn sense(&mut self, sensed: &[SensedObstacle]) {
        self.sensed.clear();
        for o in sensed {
            // Map points (a point sensor) are no obstacle of the world: the cloud has them.
            let Some(ob) = self.world.obstacles.get(o.index) else {
                continue;
            };
            if ob.known && !ob.motion.is_moving() {
                continue;
            }
            self.sensed.push((o.index, o.displacement, o.velocity));
        }
    }

    /// Whether the reference within the horizon passes closer than the margin to a sensed
    /// obstacle (predicted at constant velocity).
    fn blocked(&self, t: f64) -> bool {
        let cloud = self.cloud.as_ref().map(|c| &c.0).filter(|c| !c.is_empty());
        if self.sensed.is_empty() && cloud.is_none() {
            return false;
        }
        let sigma = self.governor.path_time(t - self.t0);
        let n = (self.cfg.horizon_s / 0.1).ceil() as usize;
        for k in 0..=n {
            let dt = k as f64 * 0.1;
            let q = self.reference.sample(sigma + dt).position;
            if cloud.is_some_and(|c| c.distance(q) < self.cfg.margin_m) {
                return true;
            }
            for &(i, offset, v) in &self.sensed {
                let ob = &self.world.obstacles[i];
                for part in ob.parts() {
                    if part.signed_distance(q, offset + v * dt).distance < self.cfg.margin_m {
                        return true;
                    }
                }
            }
            if sigma + dt >= self.reference.duration() {
                break;
            }
        }
        false
    }

    fn replan(&mut self, t: f64, p: Vec3, cause: ReplanCause) {
        let mut planner = self.planner.clone();
        planner.seed = planner.seed.wrapping_add(1 + self.events.len() as u64);
        planner.max_iterations = self.cfg.max_iterations;
        // Plan with more clearance than the trigger asks for, so that the new reference is not
        // "blocked" at once; but never more than the start or the goal has, or the plan would
        // be refused. Sweeps passing within a little more than that of the vehicle now are
        // left out, so an intruder on the vehicle's line does not enclose the start.
        let wanted = planner.margin.max(self.cfg.margin_m + 0.05);
        let query = SensedWorld::new(
            &self.world,
            &self.sensed,
            self.cfg.horizon_s,
            p,
            EXCLUDE_FACTOR * wanted,
            self.cloud.as_ref().map(|c| &c.0),
        );
        let start_clearance = query.clearance(p);
        let goal_clearance = query.clearance(self.goal);
        planner.margin = wanted
            .min(0.9 * start_clearance)
            .min(0.9 * goal_clearance)
            .max(0.0);
        // A vehicle pushed beyond the workspace plans from where it is.
        let bounds = Bounds {
            min: self.bounds.min.min(p - Vec3::splat(BOUNDS_SLACK_M)),
            max: self.bounds.max.max(p + Vec3::splat(BOUNDS_SLACK_M)),
        };
        let start = std::time::Instant::now();
        let result = rrt_connect(&query, &bounds, p, self.goal, &planner);
        let planning_ms = start.elapsed().as_secs_f64() * 1e3;
        let mut event = ReplanRecord {
            t,
            cause,
            success: false,
            planning_ms,
            over_budget: planning_ms > self.cfg.max_planning_ms,
            length_m: 0.0,
            error: None,
        };
        match result.map_err(|e| e.to_string()).and_then(|plan| {
            Reference::with_speed(&plan.path, self.speed, self.yaw).map_err(|e| e.to_string())
        }) {
            Ok(r) => {
                event.success = true;
                event.length_m = r.length();
                self.delay_before += self.governor.delay();
                let rate = self.governor.rate();
                self.reference = r;
                self.t0 = t;
                self.governor = Governor::new(&self.gov_cfg).with_rate(rate);
            }
            Err(e) => event.error = Some(e),
        }
        self.last_replan = t;
        self.delay_at_replan = self.total_delay();
        self.events.push(event);
    }

    fn total_delay(&self) -> f64 {
        self.delay_before + self.governor.delay()
    }
}

impl ReferenceSource for Replanner {
    fn sample(&mut self, input: &ReferenceInput<'_>) -> RefPoint {
        let (t, state, filter) = (input.t, input.state, input.filter);
        let can = self.events.len() < self.cfg.max_replans
            && t - self.last_replan >= self.cfg.min_interval_s
            && self.governor.path_time(t - self.t0) < self.reference.duration();
        if can {
            self.sense(input.sensed);
            if let Some(map) = input.map {
                // The map's points, taken again at most every 0.1 s.
                if self.cloud.as_ref().is_none_or(|c| t - c.1 >= 0.1) {
                    // Points the known obstacles explain (within 0.15 m of one) are no news:
                    // the planner has those obstacles already.
                    let known = self.world.known();
                    let (memo, next) = (&self.news, &mut self.news_next);
                    next.clear();
                    let news = map
                        .points()
                        .map(|m| m.position)
                        .filter(|p| {
                            let key = p.to_array().map(f64::to_bits);
                            let is = match memo.get(&key) {
                                Some(&is) => is,
                                None => known.clearance(*p) > 0.15,
                            };
                            next.insert(key, is);
                            is
                        })
                        .collect();
                    std::mem::swap(&mut self.news, &mut self.news_next);
                    self.cloud = Some((PointCloud::new(news), t));
                }
            }
            let cause = if self.total_delay() - self.delay_at_replan > self.cfg.held_back_s {
                Some(ReplanCause::HeldBack)
            } else if self.blocked(t) {
                Some(ReplanCause::Blocked)
            } else {
                None
            };
            if let Some(c) = cause {
                self.replan(t, state.position, c);
            }
        }
        self.governor
            .sample(&self.reference, t - self.t0, state.position, filter)
    }

    fn end_time(&self) -> f64 {
        (self.t0 + self.governor.end_time(self.reference.duration())).min(self.max_end)
    }

    fn max_end_time(&self) -> f64 {
        self.max_end
    }

    fn replans(&self) -> usize {
        self.events.iter().filter(|e| e.success).count()
    }

    fn events(&self) -> Vec<ReplanRecord> {
        self.events.clone()
    }
}
