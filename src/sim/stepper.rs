//! [`Stepper`]: the closed loop, one control step at a time.
//!
//! Each step it hands the controller what the vehicle sensed at the current state (the
//! obstacles through the scene's sensor model and, for a controller that asks for them, the
//! nearest primitives with their Hessians), holds the command over the physics substeps (RK4,
//! zero-order hold, the ground as a floor), records the step, and senses again at the new
//! state: η_min and contacts from the truth, what the controllers see from the sensor model.
//! A flight ends at the reference's end plus the settle time, or when the controller fails or
//! the vehicle diverges ([`Divergence`]).
//!
//! The stepper holds only the flight's changing state; each step borrows the [`Mission`], the
//! controller and the reference source. So one world can be stepped by several steppers, and a
//! caller that owns its mission (the Python environment) steps it without self-borrowing.

use super::forces::ForceLoop;
use super::monitor::{Observation, TruthMonitor};
use super::summary::{Accumulator, Contacts};
use super::traffic::Traffic;
use super::{Flight, FlightOptions, LogRow, Mission, ReferenceInput, SimConfig};
use super::{ReferenceSource, Summary};
use crate::control::{ControlError, ControlInput, Controller, SensingRequest};
use crate::math::{Mat3, Vec3, E3};
use crate::perception::{NearPoint, PointSensor, SensorModel};
use crate::safety::{cbf, FilterReport, SensedPrimitive, Sensor};
use crate::vehicle::{Coefficients, Input, Mixer, State};
use crate::world::{BodyDistance, BodyPose, QueryScratch, SensedObstacle};
use std::fmt;

/// Largest yaw rate (rad/s) of a vehicle that faces its motion.
pub const FACING_RATE: f64 = 1.5;

/// Why a flight counts as diverged: the closed loop stops there.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Divergence {
    /// A component of the state is NaN or infinite.
    NonFiniteState,
    /// The tracking error exceeded `sim.divergence_distance_m`.
    TrackingError {
        /// Tracking error ‖r_r − r‖ (m).
        error_m: f64,
        /// The limit (m).
        limit_m: f64,
    },
    /// The speed exceeded `sim.max_speed_mps`.
    Speed {
        /// Speed ‖ṙ‖ (m/s).
        speed_mps: f64,
        /// The limit (m/s).
        limit_mps: f64,
    },
    /// The body z axis points below the horizon.
    UpsideDown,
    /// The controller refused to command (a non-finite input or command).
    ControllerFailed(ControlError),
}

/// The message written to summary.json's `divergence_reason` (numbers at the precision shown).
impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Divergence::NonFiniteState => f.write_str("state is not finite"),
            Divergence::TrackingError { error_m, limit_m } => {
                write!(f, "tracking error {error_m:.2} m above {limit_m:.2} m")
            }
            Divergence::Speed {
                speed_mps,
                limit_mps,
            } => write!(f, "speed {speed_mps:.1} m/s above {limit_mps:.1} m/s"),
            Divergence::UpsideDown => f.write_str("vehicle turned upside down"),
            Divergence::ControllerFailed(e) => write!(f, "controller failed: {e}"),
        }
    }
}

/// A divergence message that is not one [`Divergence`] writes.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("`{0}` is not a divergence reason quadnav writes")]
pub struct UnknownDivergence(pub String);

/// Reads a message back as [`Divergence`]'s `Display` writes it (numbers at its precision).
impl std::str::FromStr for Divergence {
    type Err = UnknownDivergence;
    fn from_str(m: &str) -> Result<Self, Self::Err> {
        let bad = || UnknownDivergence(m.to_string());
        let pair = |rest: &str, unit: &str| -> Option<(f64, f64)> {
            let (a, b) = rest.split_once(&format!(" {unit} above "))?;
            Some((
                a.parse().ok()?,
                b.strip_suffix(&format!(" {unit}"))?.parse().ok()?,
            ))
        };
        Ok(match m {
            "state is not finite" => Divergence::NonFiniteState,
            "vehicle turned upside down" => Divergence::UpsideDown,
            _ => {
                if let Some(rest) = m.strip_prefix("tracking error ") {
                    let (error_m, limit_m) = pair(rest, "m").ok_or_else(bad)?;
                    Divergence::TrackingError { error_m, limit_m }
                } else if let Some(rest) = m.strip_prefix("speed ") {
                    let (speed_mps, limit_mps) = pair(rest, "m/s").ok_or_else(bad)?;
                    Divergence::Speed {
                        speed_mps,
                        limit_mps,
                    }
                } else if let Some(rest) = m.strip_prefix("controller failed: ") {
                    Divergence::ControllerFailed(rest.parse().map_err(|_| bad())?)
                } else {
                    return Err(bad());
                }
            }
        })
    }
}

/// Why a flight counts as diverged at state `s` with tracking error `err` (m), if it does: a
/// non-finite state, `err` above `sim.divergence_distance_m`, a speed above
/// `sim.max_speed_mps`, or the vehicle upside down.
pub fn divergence(s: &State, err: f64, sim: &SimConfig) -> Option<Divergence> {
    if !s.is_finite() {
        return Some(Divergence::NonFiniteState);
    }
    if err > sim.divergence_distance_m {
        return Some(Divergence::TrackingError {
            error_m: err,
            limit_m: sim.divergence_distance_m,
        });
    }
    let speed = s.velocity.length();
    if speed > sim.max_speed_mps {
        return Some(Divergence::Speed {
            speed_mps: speed,
            limit_mps: sim.max_speed_mps,
        });
    }
    if (s.attitude * E3).z < 0.0 {
        return Some(Divergence::UpsideDown);
    }
    None
}

/// Height (m) of the lowest point of the body box (half extents `half`, m) above z = 0.
pub fn ground_clearance(s: &State, half: Vec3) -> f64 {
    // Support of the box along −e3: Σ |R₃ⱼ| hⱼ.
    let r = s.rotation();
    let reach = r.x_axis.z.abs() * half.x + r.y_axis.z.abs() * half.y + r.z_axis.z.abs() * half.z;
    s.position.z - reach
}

/// The physics substeps of one control step: RK4 with the command held, the ground as a floor.
struct Substeps {
    coefficients: Coefficients,
    u: Input,
    half: Vec3,
    n: usize,
    dt: f64,
    t: f64,
}

impl Substeps {
    /// The state after the substeps from `s`, and whether the ground carried the vehicle in
    /// them. On x86-64 with AVX the same code is compiled for AVX's three-operand instructions
    /// (fewer register copies; no fused multiply-add, so the same bits), chosen at run time.
    fn run(&self, s: State, forces: &mut ForceLoop) -> (State, bool) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (just checked).
            return unsafe { self.run_avx(s, forces) };
        }
        self.run_any(s, forces)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn run_avx(&self, s: State, forces: &mut ForceLoop) -> (State, bool) {
        self.run_any(s, forces)
    }

    #[inline(always)]
    fn run_any(&self, mut s: State, forces: &mut ForceLoop) -> (State, bool) {
        let mut supported = false;
        for j in 0..self.n {
            let tp = self.t + j as f64 * self.dt;
            let f = forces.physics(tp);
            s = self
                .coefficients
                .rk4_step_inline(&s, &self.u, f, Vec3::ZERO, self.dt);
            // The ground z = 0 is a floor: the body cannot sink into it.
            let c = ground_clearance(&s, self.half);
            if c < 0.0 {
                s.position.z -= c;
                if s.velocity.z < 0.0 {
                    s.velocity.z = 0.0;
                }
                supported = true;
            }
        }
        (s, supported)
    }
}

/// The closed loop of one vehicle, stepped by its caller (see the module documentation).
///
/// # Example
///
/// Fly the office scene's reference with `vrf`, one control step at a time, watching η_min:
///
/// ```
/// use quadnav::control::ControllerKind;
/// use quadnav::sim::{FixedReference, FlightOptions, Stepper};
///
/// let p = quadnav::experiment::prepare(quadnav::scene::load("office", [])?)?;
/// let mission = p.mission();
/// let mut vrf = ControllerKind::Vrf.build(&p.scene.control, &p.scene.vehicle);
/// let mut source = FixedReference(&p.reference);
/// let mut stepper = Stepper::new(&mission, vrf.as_mut(), &FlightOptions::observed(), &source);
/// let mut closest = f64::INFINITY;
/// while stepper.step(&mission, vrf.as_mut(), &mut source) {
///     closest = closest.min(stepper.body().distance);
/// }
/// let summary = stepper.finish(&source).summary;
/// assert_eq!(summary.contacts, 0);
/// assert!(closest >= summary.min_eta_min_m);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Stepper {
    k: usize,
    n_max: usize,
    n_sub: usize,
    dt_c: f64,
    dt_p: f64,
    half: Vec3,
    goal: Vec3,
    options: FlightOptions,
    /// The sensor model for the obstacles the controllers see (`None`: the truth).
    sensor: Option<Sensor>,
    /// The same model for the primitives a controller asks for, with its prediction lead.
    primitive_sensor: Sensor,
    /// The depth camera or LiDAR with its map (`[sensing] model`), instead of the oracle.
    points: Option<PointSensor>,
    /// Rows from the map's points (scratch).
    near: Vec<NearPoint>,
    /// The frontier's distance of this step (m), when the visibility bound applies.
    frontier: Option<f64>,
    /// Yaw reference (rad) of the last step when the vehicle faces its motion.
    facing: Option<f64>,
    /// What the point sensor saw against the truth.
    belief: super::summary::PerceptionSummary,
    /// The map's frames kept for the views (with the log).
    frames: Vec<crate::perception::SensedFrame>,
    request: SensingRequest,
    mixer: Option<Mixer>,
    state: State,
    sensed: Vec<SensedObstacle>,
    primitives: Vec<SensedPrimitive>,
    /// The other vehicles that may be among the primitives: distance (m), vector from their
    /// centre (m), index, velocity (m/s).
    candidates: Vec<(f64, Vec3, usize, Vec3)>,
    scratch: QueryScratch,
    body: BodyDistance,
    clearance: f64,
    airborne: bool,
    last_filter: Option<FilterReport>,
    /// The disturbances, and the observer of their force when the controller asked for it.
    forces: ForceLoop,
    acc: Accumulator,
    /// The truth monitor of the filter's guarantee (`+cbf` flights).
    monitor: TruthMonitor,
    /// The true per-obstacle data when the controllers see it through a sensor model (for the
    /// monitor; empty otherwise).
    truth: Vec<SensedObstacle>,
    log: Vec<LogRow>,
    running: bool,
}

impl fmt::Debug for Stepper {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Stepper")
            .field("k", &self.k)
            .field("state", &self.state)
            .field("running", &self.running)
            .finish()
    }
}

impl Stepper {
    /// A flight of `controller` on `mission`, at rest at the reference's start, with the first
    /// sensing done. `source` bounds its length ([`ReferenceSource::max_end_time`] plus the
    /// settle time) and sizes the log.
    pub fn new(
        mission: &Mission<'_>,
        controller: &dyn Controller,
        options: &FlightOptions,
        source: &dyn ReferenceSource,
    ) -> Self {
        let sim = mission.sim;
        let n_sub = sim.substeps();
        let dt_c = 1.0 / sim.control_rate_hz;
        let n_max = ((source.max_end_time() + sim.settle_time_s) / dt_c).round() as usize;
        let n_ctrl = ((source.end_time() + sim.settle_time_s) / dt_c).round() as usize;
        let request = controller.sensing();
        let reference = mission.reference;
        let start = reference.sample(0.0);
        let mut stepper = Stepper {
            k: 0,
            n_max,
            n_sub,
            dt_c,
            dt_p: dt_c / n_sub as f64,
            half: mission.vehicle.body_half(),
            goal: reference.goal(),
            options: *options,
            sensor: (mission.sensing.model == SensorModel::Oracle && !mission.sensing.is_exact())
                .then(|| Sensor::new(mission.sensing.clone(), mission.seed)),
            primitive_sensor: Sensor::new(mission.sensing.clone(), mission.seed)
                .with_lead(request.lead_s),
            points: PointSensor::new(&mission.sensing.point_sensor(), mission.world, mission.seed),
            near: Vec::new(),
            frontier: None,
            facing: None,
            belief: super::summary::PerceptionSummary::new(mission.sensing.model),
            frames: Vec::new(),
            request,
            mixer: sim.rotor_mixer(),
            state: State::at_rest(reference.start(), start.yaw),
            sensed: Vec::with_capacity(mission.world.obstacles.len()),
            primitives: Vec::with_capacity(64),
            candidates: Vec::new(),
            scratch: QueryScratch::for_world(mission.world),
            body: BodyDistance {
                distance: f64::INFINITY,
                obstacle: None,
            },
            clearance: 0.0,
            airborne: false,
            last_filter: None,
            forces: ForceLoop::new(mission, &request, dt_c),
            acc: Accumulator::new(mission, controller.name()),
            monitor: TruthMonitor::default(),
            truth: Vec::new(),
            log: Vec::with_capacity(if options.keep_log { n_ctrl + 1 } else { 0 }),
            running: true,
        };
        stepper.sense(mission);
        stepper
    }

    /// Senses at the current state and time: η_min (truth), what the controllers see (the
    /// sensor model), the primitives the controller asked for, the ground clearance.
    fn sense(&mut self, mission: &Mission<'_>) {
        let t = self.t();
        let range = mission.sim.sensing_range_m;
        // With the log kept (or the loop observed) every row needs the exact η_min. Without it
        // only the summary does, which changes only at a contact (η_min <= 0) or a new minimum:
        // the exact body-box distance is skipped when its lower bound shows neither can happen
        // (1 nm of slack for rounding), and the summary stays bit-identical.
        // Behind the filter, the truth monitor needs the exact η_min below d_s too; with a
        // point sensor the believed clearance is compared with the exact η_min every step.
        // With `contacts_only` the new minima are not needed either: only a contact or d_s.
        let exact_below =
            if self.options.keep_log || self.options.exact_every_step || self.points.is_some() {
                f64::INFINITY
            } else {
                let d_s = self.last_filter.map_or(0.0, |f| f.safety_distance_m);
                let floor = if self.options.contacts_only {
                    0.0
                } else {
                    self.acc.min_eta().max(0.0)
                };
                floor.max(d_s) + 1e-9
            };
        let pose = BodyPose {
            position: self.state.position,
            attitude: self.state.attitude,
            half: self.half,
            t,
        };
        self.body = mission.world.query_exact_below(
            &pose,
            range,
            exact_below,
            &mut self.sensed,
            &mut self.scratch,
        );
        // The truth monitor sees the true obstacles whatever the controllers are told.
        if self.points.is_some() || (self.sensor.is_some() && self.request.primitives > 0) {
            self.truth.clear();
            self.truth.extend_from_slice(&self.sensed);
        }
        if self.points.is_some() {
            self.sense_points(mission, t, range);
        } else if let Some(sensor) = &self.sensor {
            sensor.sense_obstacles(
                mission.world,
                self.state.position,
                t,
                range,
                &mut self.sensed,
            );
        }
        if self.request.primitives > 0 && self.points.is_none() {
            self.primitive_sensor.sense_primitives(
                mission.world,
                self.state.position,
                t,
                range,
                self.request.primitives,
                &mut self.primitives,
            );
        }
        self.clearance = ground_clearance(&self.state, self.half);
        if self.clearance > 0.02 {
            self.airborne = true;
        }
    }

    /// Senses through the point sensor: a scan when one is due, the map's nearest points as
    /// the obstacles and (for a controller that asks) the barrier rows, with the frontier of
    /// the observed free space; the believed clearance against the true η_min.
    fn sense_points(&mut self, mission: &Mission<'_>, t: f64, range: f64) {
        let Some(points) = self.points.as_mut() else {
            return;
        };
        let (p, q) = (self.state.position, self.state.attitude);
        let changed = points.update(mission.world, p, q, t);
        if changed
            && self.options.keep_log
            && self
                .frames
                .last()
                .is_none_or(|f| t - f.t >= crate::perception::frames::FRAME_INTERVAL_S - 1e-9)
        {
            self.frames
                .push(crate::perception::SensedFrame::of_map(points.map(), t));
        }
        points.obstacles(p, t, range, &mut self.sensed);
        let believed = points.believed_clearance(p, q, self.half);
        self.belief
            .record(believed, self.body.distance, range, points.map().len());
        self.frontier = None;
        if self.request.primitives > 0 {
            let max = self.request.primitives;
            points.rows(max, &mut self.near);
            if let Some(f) = points.frontier(p, self.state.velocity, t) {
                self.frontier = Some(f.distance);
                self.near.push(f);
                self.near.sort_by(|a, b| a.distance.total_cmp(&b.distance));
                self.near.truncate(max);
            }
            self.primitives.clear();
            crate::safety::points::point_rows(&self.near, &mut self.primitives);
        }
    }

    /// The reference yaw turned to face the direction the reference moves in (for a forward
    /// camera, `[sensing.depth] face_motion`), at most [`FACING_RATE`] rad/s, kept while the
    /// reference stands still.
    fn face(&mut self, r: &mut crate::planning::RefPoint) {
        let v = Vec3::new(r.velocity.x, r.velocity.y, 0.0);
        let last = self.facing.unwrap_or(r.yaw);
        let want = if v.length() > 1e-6 {
            v.y.atan2(v.x)
        } else {
            last
        };
        let step = FACING_RATE * self.dt_c;
        let diff = crate::math::wrap_angle(want - last).clamp(-step, step);
        let yaw = crate::math::wrap_angle(last + diff);
        r.yaw = yaw;
        r.yaw_rate = diff / self.dt_c;
        self.facing = Some(yaw);
    }

    /// One control step: the reference and the command at the current state, the step's
    /// record, then (unless the flight ends here) the physics substeps with the command held
    /// and sensing at the new state. Returns whether the flight goes on; once it has ended,
    /// stepping again does nothing and returns false.
    pub fn step(
        &mut self,
        mission: &Mission<'_>,
        controller: &mut dyn Controller,
        source: &mut dyn ReferenceSource,
    ) -> bool {
        let going = self.advance(mission, controller, source);
        if going {
            self.sense(mission);
        }
        going
    }

    /// [`Stepper::step`] without the sensing at the new state: the caller senses next, with
    /// [`Stepper::sense_among`] once every vehicle of a fleet has advanced (so that each
    /// senses the others at the same instant). Returns whether the flight goes on.
    pub fn advance(
        &mut self,
        mission: &Mission<'_>,
        controller: &mut dyn Controller,
        source: &mut dyn ReferenceSource,
    ) -> bool {
        if !self.running {
            return false;
        }
        let (sim, vehicle) = (mission.sim, mission.vehicle);
        let k = self.k;
        let t = self.t();
        let dt_c = self.dt_c;
        let mut r = source.sample(&ReferenceInput {
            t,
            state: &self.state,
            filter: self.last_filter.as_ref(),
            sensed: &self.sensed,
            map: self.points.as_ref().map(|p| p.map()),
        });
        if self.points.as_ref().is_some_and(|p| p.face_motion()) {
            self.face(&mut r);
        }
        let n_ctrl = ((source.end_time() + sim.settle_time_s) / dt_c)
            .round()
            .clamp(k as f64, self.n_max as f64) as usize;
        let (f_e, f_input) = self.forces.control(t);
        let input = ControlInput {
            t,
            dt: dt_c,
            vehicle,
            state: &self.state,
            reference: &r,
            obstacles: &self.sensed,
            primitives: &self.primitives,
            external_force: f_input,
        };
        let cmd = match controller.update(&input) {
            Ok(c) => c,
            Err(e) => {
                self.acc.diverge(t, Divergence::ControllerFailed(e));
                self.running = false;
                return false;
            }
        };
        let mut u = Input {
            thrust: cmd.thrust.clamp(0.0, vehicle.max_thrust),
            torque: cmd.torque,
        };
        if let Some(m) = &self.mixer {
            u = m.saturate(&u);
        }
        let state = self.state;
        let err = (r.position - state.position).length();
        let row = LogRow {
            t,
            reference: r.position,
            position: state.position,
            velocity: state.velocity,
            // Only the log shows the Euler angles; the summary does not use them.
            rpy: if self.options.keep_log {
                state.rpy()
            } else {
                Vec3::ZERO
            },
            omega: state.omega,
            thrust: u.thrust,
            torque: u.torque,
            repulsive_force: cmd.repulsive_force,
            external_force: f_e,
            eta_min: self.body.distance,
            ground_clearance: self.clearance,
            tracking_error: err,
            cbf_h: cbf(mission.d_s, r.position, state.position),
            cbf_active: cmd.filter.is_some_and(|f| f.active),
            cbf_infeasible: cmd.filter.is_some_and(|f| f.infeasible),
            cbf_fallback: cmd.filter.is_some_and(|f| f.fallback),
            cbf_slack: cmd.filter.map_or(0.0, |f| f.slack),
            cbf_min_barrier: cmd.filter.map_or(f64::NAN, |f| {
                if f.min_barrier.is_finite() {
                    f.min_barrier
                } else {
                    f64::NAN
                }
            }),
            cbf_correction: cmd.filter.map_or(Vec3::ZERO, |f| f.correction),
        };
        if let (Some(f), Some(d)) = (cmd.filter, self.frontier) {
            // The visibility row bound the command: the filter acted and the frontier was the
            // nearest of its rows.
            if f.active && self.near.first().is_some_and(|n| n.distance >= d) {
                self.belief.visibility_limited_s += dt_c;
            }
        }
        self.last_filter = cmd.filter;
        self.acc
            .record(&row, self.body.obstacle, self.airborne, dt_c);
        if let Some(report) = &cmd.filter {
            self.monitor.observe(&Observation {
                t,
                report,
                eta_min: self.body.distance,
                nearest: self.body.obstacle,
                ground_clearance: self.clearance,
                airborne: self.airborne,
                sensed: &self.sensed,
                truth: if self.sensor.is_some() || self.points.is_some() {
                    &self.truth
                } else {
                    &self.sensed
                },
                rows: &self.primitives,
                world: mission.world,
                speed: state.velocity.length(),
                range: mission.sim.sensing_range_m,
                body_radius: self.half.length(),
                exact_sensing: mission.sensing.is_exact(),
                dt: dt_c,
                force_off: self.forces.last_off(),
            });
        }
        if self.options.keep_log {
            self.log.push(row);
        }
        if k == n_ctrl {
            self.running = false;
            return false;
        }
        // Divergence checks, then the physics substeps with u held.
        if let Some(reason) = divergence(&state, err, sim) {
            self.acc.diverge(t, reason);
            self.running = false;
            return false;
        }
        let substeps = Substeps {
            coefficients: Coefficients::new(vehicle),
            u,
            half: self.half,
            n: self.n_sub,
            dt: self.dt_p,
            t,
        };
        let (s, supported) = substeps.run(state, &mut self.forces);
        self.forces.observe(&state, &s, u.thrust, dt_c, supported);
        self.state = s;
        self.acc.add_steps(self.n_sub);
        self.k += 1;
        true
    }

    /// Senses at the current state as [`Stepper::step`] does, and the other vehicles of a
    /// fleet besides the world's obstacles: vehicle `me` of `traffic` senses every other one
    /// within the sensing range through the same sensor model (latency: where it was
    /// `latency_s` ago; noise: the error stream of its index), as the sphere about its centre
    /// that contains its body ([`super::traffic`]). The primitives asked for are the nearest
    /// ones of the world's and the vehicles' together; the truth monitor sees the others at their
    /// true state. η_min, the obstacle contacts and the monitor's breaches stay those of the
    /// world's obstacles; the fleet detects contacts between vehicles.
    pub fn sense_among(&mut self, mission: &Mission<'_>, traffic: &Traffic, me: usize) {
        self.sense(mission);
        let t = self.t();
        let range = mission.sim.sensing_range_m;
        let p = self.state.position;
        let sensor = &self.primitive_sensor;
        let exact = mission.sensing.is_exact();
        let lead = self.request.lead_s;
        let max = self.request.primitives;
        let candidates = &mut self.candidates;
        candidates.clear();
        for (j, body) in traffic.now().iter().enumerate() {
            if j == me {
                continue;
            }
            let index = traffic.first_index() + j;
            let radius = traffic.radius(j);
            if !exact && max > 0 {
                // The truth monitor's view of the other vehicle, as of the world's obstacles.
                let w = p - body.position;
                let r2 = w.length_squared();
                let reach = range + radius;
                if r2 <= reach * reach {
                    let r = r2.sqrt();
                    self.truth.push(SensedObstacle {
                        index,
                        distance: r - radius,
                        gradient: if r > 1e-12 { w / r } else { Vec3::Z },
                        velocity: body.velocity,
                        displacement: body.position - traffic.start(j),
                    });
                }
            }
            let (mut c, mut v) = if exact {
                (body.position, body.velocity)
            } else {
                traffic.at(j, (t - sensor.config.latency_s).max(0.0))
            };
            if !exact {
                let (dp, dv) = sensor.errors(t, index);
                c += dp;
                v += dv;
            }
            let reach = range + radius;
            let w = p - c;
            let r2 = w.length_squared();
            if r2 <= reach * reach {
                let r = r2.sqrt();
                self.sensed.push(SensedObstacle {
                    index,
                    distance: r - radius,
                    gradient: if r > 1e-12 { w / r } else { Vec3::Z },
                    velocity: v,
                    displacement: c - traffic.start(j),
                });
            }
            if max > 0 {
                let w = if lead > 0.0 { p - (c + v * lead) } else { w };
                let r2 = w.length_squared();
                if r2 <= reach * reach {
                    candidates.push((r2.sqrt() - radius, w, index, v));
                }
            }
        }
        if candidates.is_empty() {
            return;
        }
        // Only the `max` nearest vehicles can be among the `max` nearest primitives.
        if candidates.len() > max {
            candidates.select_nth_unstable_by(max - 1, |a, b| a.0.total_cmp(&b.0));
            candidates.truncate(max);
        }
        let share = traffic.share();
        let pair = traffic.pair_row();
        for &(distance, w, index, velocity) in candidates.iter() {
            let r = w.length();
            let n = if r > 1e-12 { w / r } else { Vec3::Z };
            let nn = Mat3::from_cols(n * n.x, n * n.y, n * n.z);
            self.primitives.push(SensedPrimitive {
                obstacle: index,
                part: 0,
                distance,
                gradient: n,
                hessian: (Mat3::IDENTITY - nn) * (1.0 / r.max(1e-12)),
                velocity,
                acceleration: Vec3::ZERO,
                share,
                pair: Some(pair),
            });
        }
        if self.primitives.len() > max {
            self.primitives
                .select_nth_unstable_by(max - 1, |a, b| a.distance.total_cmp(&b.distance));
            self.primitives.truncate(max);
        }
        self.primitives
            .sort_unstable_by(|a, b| a.distance.total_cmp(&b.distance));
    }

    /// The flight: its log (when kept) and summary. `source` gives the replans.
    pub fn finish(mut self, source: &dyn ReferenceSource) -> Flight {
        self.acc.monitored(&self.monitor);
        let mut summary = self.acc.finish(&self.state, self.goal, source.replans());
        summary.replan_events = source.events();
        summary.force_estimate = self.forces.finish();
        if let Some(p) = &self.points {
            let mut belief = self.belief.clone();
            belief.scans = p.scans_taken();
            summary.perception = Some(belief);
        }
        Flight {
            log: self.log,
            summary,
            sensed: self.frames,
        }
    }

    /// Control steps taken (the index of the next step).
    pub fn steps(&self) -> usize {
        self.k
    }

    /// Time (s) of the next control step.
    pub fn t(&self) -> f64 {
        self.k as f64 * self.dt_c
    }

    /// Control period (s).
    pub fn dt(&self) -> f64 {
        self.dt_c
    }

    /// Whether the flight goes on.
    pub fn running(&self) -> bool {
        self.running
    }

    /// The vehicle's state now.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// η_min now (truth) and the nearest obstacle.
    pub fn body(&self) -> BodyDistance {
        self.body
    }

    /// Height (m) of the body's lowest point above the ground now.
    pub fn ground_clearance(&self) -> f64 {
        self.clearance
    }

    /// The obstacles the vehicle senses now (through the sensor model).
    pub fn sensed(&self) -> &[SensedObstacle] {
        &self.sensed
    }

    /// What the safety filter did at the last step (`None` without a filter).
    pub fn last_filter(&self) -> Option<&FilterReport> {
        self.last_filter.as_ref()
    }

    /// The figures of the flight so far (outcome and final figures are set by
    /// [`Stepper::finish`]): contact episodes, ground contacts, smallest η_min, the filter's
    /// counters.
    pub fn summary(&self) -> &Summary {
        self.acc.summary()
    }

    /// The contact figures with the current state counted (it is recorded at the next step):
    /// episodes of obstacle and ground contact, whether in contact now, the smallest η_min.
    pub fn contacts(&self) -> Contacts {
        self.acc
            .contacts_with(self.body.distance, self.clearance, self.airborne)
    }

    /// Why the flight diverged, once it has.
    pub fn divergence(&self) -> Option<&Divergence> {
        self.acc.summary().divergence_reason.as_ref()
    }
}
