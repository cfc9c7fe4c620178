//! One learning episode in pure Rust: the closed loop (`quadnav::sim::Stepper`) with the agent's
//! acceleration as its controller, the observation, the reward and the episode's end. The
//! single environment (`env.rs`) and the vector environment (`vector.rs`) both step it, so a
//! vector step is the single environments' steps, bit for bit.

use quadnav::control::{AccelerationCommand, AttitudeLayer, Controller, Filtered};
use quadnav::experiment::Prepared;
use quadnav::math::Vec3;
use quadnav::planning::{RefPoint, Reference};
use quadnav::safety::cbf;
use quadnav::sim::{self, FixedReference, FlightOptions, ReferenceInput, ReferenceSource, Stepper};
use quadnav::vehicle::State;
use quadnav::world::SensedObstacle;
use std::sync::Arc;

/// Names of the observation entries before the obstacle slots, in order.
pub const STATE_FIELDS: [&str; 21] = [
    "x", "y", "z", // position r (m)
    "ex", "ey", "ez", // reference minus position r_r − r (m)
    "vx", "vy", "vz", // velocity ṙ (m/s)
    "ref_vx", "ref_vy", "ref_vz", // reference velocity ṙ_r (m/s)
    "roll", "pitch", "yaw", // attitude (rad)
    "wx", "wy", "wz", // body rates (rad/s)
    "gx", "gy", "gz", // goal minus position (m)
];

/// Entries of one sensed-obstacle slot, nearest obstacle first.
pub const OBSTACLE_FIELDS: [&str; 7] = [
    "eta", // distance from the centre to the surface η_i (m)
    "grad_x", "grad_y", "grad_z", // outward unit gradient ∇η_i
    "vel_x", "vel_y", "vel_z", // obstacle velocity (m/s)
];

/// Episode settings fixed at construction.
#[derive(Clone, Copy, Debug)]
pub struct EnvConfig {
    /// Largest commanded acceleration per axis (m/s²).
    pub a_max: f64,
    /// Obstacle slots in the observation.
    pub n_obstacles: usize,
    /// Whether a contact ends the episode.
    pub terminate_on_contact: bool,
    /// Reward weight of the tracking error (1/m).
    pub w_tracking: f64,
    /// Reward penalty per step in contact.
    pub w_contact: f64,
    /// Reward weight of the squared action.
    pub w_action: f64,
    /// Reward penalty of a divergence.
    pub divergence_penalty: f64,
    /// Whether the action goes through the CBF-QP safety filter.
    pub safety_filter: bool,
}

/// The agent as a controller of the closed loop: its acceleration through the attitude layer,
/// optionally behind the CBF-QP safety filter of the `+cbf` controllers.
// One agent per episode, held in place and stepped every control step: the unfiltered
// variant's unused bytes cost nothing, a box would cost a pointer chase per step.
#[allow(clippy::large_enum_variant)]
pub enum Agent {
    /// Unfiltered.
    Plain(AccelerationCommand),
    /// Behind the filter.
    Filtered(Filtered<AccelerationCommand>),
}

impl Agent {
    /// A fresh agent for `prepared`'s vehicle and gains.
    pub fn new(prepared: &Prepared, safety_filter: bool) -> Self {
        let s = &prepared.scene;
        let command = AccelerationCommand::new(&s.control, &s.vehicle);
        if safety_filter {
            Agent::Filtered(Filtered::new(
                "acceleration+cbf",
                command,
                AttitudeLayer::Thesis,
                &s.control,
                &s.vehicle,
            ))
        } else {
            Agent::Plain(command)
        }
    }

    /// Sets the commanded acceleration (m/s²).
    pub fn set(&mut self, a: Vec3) {
        match self {
            Agent::Plain(c) => c.acceleration = a,
            Agent::Filtered(f) => f.inner_mut().acceleration = a,
        }
    }

    /// Roll, pitch and yaw (rad) of `state` ([`State::rpy`]); the unfiltered agent keeps them
    /// for its next command, which is at the same state.
    pub fn rpy(&mut self, state: &State) -> Vec3 {
        match self {
            Agent::Plain(c) => c.rpy(state),
            Agent::Filtered(_) => state.rpy(),
        }
    }

    /// The agent as a controller.
    pub fn controller(&mut self) -> &mut dyn Controller {
        match self {
            Agent::Plain(c) => c,
            Agent::Filtered(f) => f,
        }
    }
}

/// The action clipped to [−1, 1] per axis; a non-finite one as zero.
pub fn normalised(action: [f64; 3]) -> Vec3 {
    let act = Vec3::from_array(action).clamp(Vec3::splat(-1.0), Vec3::splat(1.0));
    if act.is_finite() {
        act
    } else {
        Vec3::ZERO
    }
}

/// The normalised action as the commanded acceleration (m/s²): `a_max · clip(action, −1, 1)`,
/// a non-finite action as zero.
pub fn acceleration(a_max: f64, action: [f64; 3]) -> Vec3 {
    a_max * normalised(action)
}

/// What one step gives besides the observation.
#[derive(Clone, Debug, PartialEq)]
pub struct StepOut {
    /// Reward.
    pub reward: f64,
    /// The episode ended by a contact or a divergence.
    pub terminated: bool,
    /// The episode ended at its full length.
    pub truncated: bool,
    /// Why it diverged, if it did.
    pub diverged: Option<String>,
}

/// The offline reference as [`FixedReference`] samples it, reusing the point the observation
/// sampled at the same time: the next step's reference is the current observation's, so one
/// sample per step instead of two, the same point bit for bit.
struct Sampled<'a> {
    reference: &'a Reference,
    at: Option<(f64, RefPoint)>,
}

impl ReferenceSource for Sampled<'_> {
    fn sample(&mut self, input: &ReferenceInput<'_>) -> RefPoint {
        match self.at {
            Some((t, r)) if t == input.t => r,
            _ => self.reference.sample(input.t),
        }
    }
    fn end_time(&self) -> f64 {
        self.reference.duration()
    }
}

/// One episode of the learning environment (see the module documentation).
pub struct Episode {
    /// The scene, plan and reference flown.
    pub prepared: Arc<Prepared>,
    /// The settings.
    pub cfg: EnvConfig,
    options: FlightOptions,
    stepper: Option<Stepper>,
    agent: Agent,
    n_ctrl: usize,
    tracking_error: f64,
    cbf_h: f64,
    done: bool,
    nearest: Vec<SensedObstacle>,
    obs: Vec<f32>,
    /// The reference point of the observation and its time (s).
    observed_ref: Option<(f64, RefPoint)>,
}

impl Episode {
    /// An episode (not started: call [`Episode::reset`]) on `prepared` with `options`: the
    /// single environment observes η_min every step ([`FlightOptions::observed`]); the
    /// vector one only where it decides a contact ([`FlightOptions::contacts_only`]), which
    /// gives the same observations, rewards and ends.
    pub fn new(prepared: Arc<Prepared>, cfg: EnvConfig, options: FlightOptions) -> Self {
        let agent = Agent::new(&prepared, cfg.safety_filter);
        let mut e = Episode {
            prepared: prepared.clone(),
            cfg,
            options,
            stepper: None,
            agent,
            n_ctrl: 0,
            tracking_error: 0.0,
            cbf_h: 0.0,
            done: true,
            nearest: Vec::new(),
            obs: Vec::new(),
            observed_ref: None,
        };
        e.set_prepared(prepared);
        e
    }

    /// Flies the next episodes on another scene, plan and reference.
    pub fn set_prepared(&mut self, prepared: Arc<Prepared>) {
        self.prepared = prepared;
        let s = &self.prepared.scene;
        let dt = 1.0 / s.sim.control_rate_hz;
        self.n_ctrl =
            ((self.prepared.reference.duration() + s.sim.settle_time_s) / dt).round() as usize;
        self.nearest = Vec::with_capacity(s.world.obstacles.len());
        self.stepper = None;
        self.observed_ref = None;
        self.done = true;
    }

    /// Length of the observation vector.
    pub fn obs_size(&self) -> usize {
        STATE_FIELDS.len() + OBSTACLE_FIELDS.len() * self.cfg.n_obstacles
    }

    /// Control period (s).
    pub fn dt(&self) -> f64 {
        1.0 / self.prepared.scene.sim.control_rate_hz
    }

    /// Control steps in a full episode.
    pub fn max_steps(&self) -> usize {
        self.n_ctrl
    }

    /// Time (s) of the episode now.
    pub fn t(&self) -> f64 {
        self.stepper.as_ref().map_or(0.0, Stepper::t)
    }

    /// Whether the episode has ended (or not started).
    pub fn done(&self) -> bool {
        self.done || self.stepper.is_none()
    }

    /// The observation now.
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }

    /// The closed loop (after the first reset).
    pub fn stepper(&self) -> Option<&Stepper> {
        self.stepper.as_ref()
    }

    /// Tracking error ‖r_r − r‖ (m) now.
    pub fn tracking_error(&self) -> f64 {
        self.tracking_error
    }

    /// h(z) of eq. (5.14) (m²) now.
    pub fn cbf_h(&self) -> f64 {
        self.cbf_h
    }

    /// Starts an episode: at rest at the reference start, t = 0, with a fresh closed loop,
    /// sensor and filter (all keep state between steps).
    pub fn reset(&mut self) {
        let p = self.prepared.clone();
        self.agent = Agent::new(&p, self.cfg.safety_filter);
        let source = FixedReference(&p.reference);
        self.stepper = Some(Stepper::new(
            &p.mission(),
            self.agent.controller(),
            &self.options,
            &source,
        ));
        self.done = false;
        self.observe();
    }

    /// One control step with `action` (normalised desired acceleration). The caller checks
    /// [`Episode::done`] first.
    pub fn step(&mut self, action: [f64; 3]) -> StepOut {
        let act = normalised(action);
        self.agent.set(acceleration(self.cfg.a_max, action));
        // `prepared` borrowed, not cloned: every environment of a vector shares one `Arc`, and
        // a clone per step is an atomic on one cache line for all the threads.
        let p = &*self.prepared;
        let mut source = Sampled {
            reference: &p.reference,
            at: self.observed_ref,
        };
        let stepper = self.stepper.as_mut().expect("reset before step");
        stepper.step(&p.mission(), self.agent.controller(), &mut source);
        let failed = stepper.divergence().map(ToString::to_string);
        self.observe();
        let p = &*self.prepared;
        let stepper = self.stepper.as_ref().expect("reset before step");
        let diverged = failed.or_else(|| {
            sim::divergence(stepper.state(), self.tracking_error, &p.scene.sim)
                .map(|d| d.to_string())
        });
        let contact = stepper.body().distance <= 0.0;
        let mut reward =
            -self.cfg.w_tracking * self.tracking_error - self.cfg.w_action * act.length_squared();
        if contact {
            reward -= self.cfg.w_contact;
        }
        if diverged.is_some() {
            reward -= self.cfg.divergence_penalty;
        }
        let terminated = diverged.is_some() || (contact && self.cfg.terminate_on_contact);
        let truncated = !terminated && stepper.steps() >= self.n_ctrl;
        self.done = terminated || truncated;
        StepOut {
            reward,
            terminated,
            truncated,
            diverged,
        }
    }

    /// The episode's reference now: tracking error, h(z) and the observation at the stepper's
    /// current state.
    fn observe(&mut self) {
        let p = &*self.prepared;
        let Some(st) = &self.stepper else { return };
        let r = p.reference.sample(st.t());
        self.observed_ref = Some((st.t(), r));
        let state = *st.state();
        self.tracking_error = (r.position - state.position).length();
        self.cbf_h = cbf(p.d_s, r.position, state.position);
        self.nearest.clear();
        self.nearest.extend_from_slice(st.sensed());
        self.write_obs(&state, &r);
    }

    /// Fills the observation vector (layout: [`STATE_FIELDS`], then the obstacle slots).
    fn write_obs(&mut self, s: &State, r: &RefPoint) {
        let p = &self.prepared;
        let e = r.position - s.position;
        let g = p.reference.goal() - s.position;
        let rpy = self.agent.rpy(s);
        let head = [s.position, e, s.velocity, r.velocity, rpy, s.omega, g];
        let range = p.scene.sim.sensing_range_m as f32;
        write_obs(
            &mut self.obs,
            &head,
            &mut self.nearest,
            self.cfg.n_obstacles,
            range,
        );
    }
}

/// Writes an observation: the `head` vectors, then `n` slots of the nearest of `sensed`
/// (sorted in place), empty slots as `(range, 0, 0, 0, 0, 0, 0)`.
pub fn write_obs(
    obs: &mut Vec<f32>,
    head: &[Vec3],
    sensed: &mut [SensedObstacle],
    n: usize,
    range: f32,
) {
    obs.clear();
    for v in head {
        obs.extend([v.x as f32, v.y as f32, v.z as f32]);
    }
    let take = n.min(sensed.len());
    if take > 0 && take < sensed.len() {
        sensed.select_nth_unstable_by(take - 1, |a, b| a.distance.total_cmp(&b.distance));
    }
    sensed[..take].sort_unstable_by(|a, b| a.distance.total_cmp(&b.distance));
    for o in &sensed[..take] {
        obs.extend([
            o.distance as f32,
            o.gradient.x as f32,
            o.gradient.y as f32,
            o.gradient.z as f32,
            o.velocity.x as f32,
            o.velocity.y as f32,
            o.velocity.z as f32,
        ]);
    }
    for _ in take..n {
        obs.extend([range, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    }
}
