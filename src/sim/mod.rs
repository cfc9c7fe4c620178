//! The closed loop: rigid-body physics at a fixed RK4 step, the controller at its own rate
//! with zero-order hold, sensing, disturbances, the ground, contact and divergence detection,
//! the per-step log and the per-run summary (thesis §6.1).
//!
//! One loop, [`Stepper`], steps every flight: [`simulate`] and its variants drive it to the
//! end; the experiment layer, campaigns and the Python environment step it the same way.
//! What it records is [`log`] (per step) and [`summary`] (per run); where its reference comes
//! from is a [`ReferenceSource`] ([`mod@reference`]).

pub mod fleet;
mod forces;
pub mod log;
pub mod monitor;
pub mod nonfinite;
pub mod notice;
pub mod reference;
pub mod stepper;
pub mod summary;
pub mod traffic;

pub use fleet::{
    fly_fleet, Fleet, FleetConfig, FleetFlight, FleetSummary, PairBarrier, PairContact,
    VehicleFigures,
};
pub use log::LogRow;
pub use monitor::{BreachCause, BreachSteps, EnvelopeExit};
pub use reference::{FixedReference, ReferenceInput, ReferenceSource, ReplanCause, ReplanRecord};
pub use stepper::{divergence, ground_clearance, Divergence, Stepper, UnknownDivergence};
pub use summary::{Contacts, Outcome, Summary};
pub use traffic::{Body, Traffic};

use crate::control::Controller;
pub use crate::disturbance::{external_force, Disturbance};
use crate::planning::{Bounds, Reference};
use crate::safety::SensingConfig;
use crate::vehicle::{Mixer, MixerConfig, VehicleParams};
use crate::world::World;

/// `[sim]`: simulation settings.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
#[non_exhaustive]
pub struct SimConfig {
    /// Physics (RK4) rate (Hz). Default 1000.
    pub physics_rate_hz: f64,
    /// Controller rate (Hz); the physics rate must be a whole multiple of it. Default 200.
    pub control_rate_hz: f64,
    /// Time flown after the reference ends (s). Default 5.
    pub settle_time_s: f64,
    /// Obstacles whose surface is within this distance (m) of the vehicle centre are sensed.
    /// Default 3.
    pub sensing_range_m: f64,
    /// The flight reaches the goal when it ends within this distance (m) of it. Default 0.3.
    pub goal_tolerance_m: f64,
    /// A tracking error above this (m) is a divergence. Default 10.
    pub divergence_distance_m: f64,
    /// A speed above this (m/s) is a divergence. Default 30.
    pub max_speed_mps: f64,
    /// The body centre this far (m) outside the workspace bounds counts as leaving the
    /// workspace (the outcome `left_workspace`). Default 0.5.
    pub workspace_tolerance_m: f64,
    /// Whether the '+' rotor mixer of eq. (3.4) with per-rotor limits turns u into rotor
    /// thrusts (see [`SimConfig::rotor_mixer`]); otherwise u is applied directly. Default false.
    pub mixer: bool,
    /// Arm length l of the mixer (m). Default 0.17.
    pub arm_length_m: f64,
    /// Rotor yaw reaction coefficient c of the mixer (m). Default 0.016.
    pub yaw_coefficient_m: f64,
    /// Largest thrust of one rotor of the mixer (N). Default 4.9.
    pub max_rotor_thrust_n: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        let m = MixerConfig::default();
        SimConfig {
            physics_rate_hz: 1000.0,
            control_rate_hz: 200.0,
            settle_time_s: 5.0,
            sensing_range_m: 3.0,
            goal_tolerance_m: 0.3,
            divergence_distance_m: 10.0,
            max_speed_mps: 30.0,
            workspace_tolerance_m: 0.5,
            mixer: false,
            arm_length_m: m.arm_length,
            yaw_coefficient_m: m.yaw_coefficient,
            max_rotor_thrust_n: m.max_rotor_thrust,
        }
    }
}

impl SimConfig {
    /// The '+' rotor mixer of eq. (3.4) when `mixer` is set, with this config's arm length,
    /// yaw coefficient and rotor thrust limit.
    pub fn rotor_mixer(&self) -> Option<Mixer> {
        self.mixer.then_some(Mixer {
            config: MixerConfig {
                arm_length: self.arm_length_m,
                yaw_coefficient: self.yaw_coefficient_m,
                max_rotor_thrust: self.max_rotor_thrust_n,
            },
        })
    }

    /// Physics steps per control step.
    pub fn substeps(&self) -> usize {
        (self.physics_rate_hz / self.control_rate_hz)
            .round()
            .max(1.0) as usize
    }
}

/// Everything one flight needs besides the controller.
#[derive(Clone, Copy, Debug)]
pub struct Mission<'a> {
    /// The obstacles (moving ones already anchored to the reference).
    pub world: &'a World,
    /// The reference trajectory.
    pub reference: &'a Reference,
    /// Vehicle parameters.
    pub vehicle: &'a VehicleParams,
    /// Disturbance forces.
    pub disturbances: &'a [Disturbance],
    /// D_s of eq. (5.14): minimum distance (m) between the reference path and the known obstacles.
    pub d_s: f64,
    /// Simulation settings.
    pub sim: &'a SimConfig,
    /// Latency and noise of the obstacle data the controllers see (`[sensing]`); the contact
    /// detector and η_min always use the truth.
    pub sensing: &'a SensingConfig,
    /// The workspace bounds (m): a body centre beyond them by more than
    /// `sim.workspace_tolerance_m` is the outcome `left_workspace`. `None`: no bounds.
    pub bounds: Option<Bounds>,
    /// Seed that produced the reference (recorded with the result).
    pub seed: u64,
}

/// A flown run: the log and its summary.
#[derive(Clone, Debug)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub struct Flight {
    /// One row per control step.
    pub log: Vec<LogRow>,
    /// Figures of the whole run.
    pub summary: Summary,
    /// What the depth camera's or LiDAR's map held over the flight, 5 frames a second (kept
    /// with the log; empty with the oracle or without the log).
    #[cfg_attr(feature = "serde", serde(default))]
    pub sensed: Vec<crate::perception::SensedFrame>,
}

/// What a flight keeps besides its summary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct FlightOptions {
    /// Keep one [`LogRow`] per control step in [`Flight::log`] (about 240 B a row). With
    /// `false` the log stays empty and only the [`Summary`] is computed — the same summary,
    /// bit for bit, as with the log kept. Default true.
    pub keep_log: bool,
    /// Compute the exact η_min at every step even without the log, for a loop observed step
    /// by step ([`Stepper::body`], the Python environment). Without it (and without the log)
    /// the exact body distance is skipped on steps where it cannot change the summary.
    /// Default true.
    pub exact_every_step: bool,
    /// With neither of the above: compute the exact η_min only where it may be a contact
    /// (η_min <= 0) or, behind the filter, below d_s, not at every new smallest η_min. The
    /// contacts and the filter's monitor are as with [`FlightOptions::summary_only`], but the
    /// summary's `min_eta_min_m` is then only a lower bound (exact where it is <= 0): for a loop
    /// that reads its contacts and never its smallest η_min (the vector environment). Default
    /// false.
    pub contacts_only: bool,
}

impl Default for FlightOptions {
    fn default() -> Self {
        FlightOptions {
            keep_log: true,
            exact_every_step: true,
            contacts_only: false,
        }
    }
}

impl FlightOptions {
    /// Options that keep only the summary (no per-step log): for campaigns and bindings.
    pub fn summary_only() -> Self {
        FlightOptions {
            keep_log: false,
            exact_every_step: false,
            contacts_only: false,
        }
    }

    /// [`FlightOptions::summary_only`] with the exact η_min only where it may be a contact
    /// ([`FlightOptions::contacts_only`]): the same contacts, steps and ends, less work.
    pub fn contacts_only() -> Self {
        FlightOptions {
            keep_log: false,
            exact_every_step: false,
            contacts_only: true,
        }
    }

    /// Options for a loop observed step by step: no log, the exact η_min every step.
    pub fn observed() -> Self {
        FlightOptions {
            keep_log: false,
            exact_every_step: true,
            contacts_only: false,
        }
    }
}

/// Flies `controller` on `mission` from rest at the reference start, for the reference
/// duration plus the settle time, keeping the full log. Deterministic: the same mission gives
/// the same flight. [`Summary::scene`] is left empty (the mission does not name its scene;
/// [`crate::experiment::Prepared::fly_with`] fills it).
///
/// # Example
///
/// Hover one metre up for two seconds in an empty world with the SE(3) controller:
///
/// ```
/// use quadnav::control::{ControlConfig, ControllerKind};
/// use quadnav::math::Vec3;
/// use quadnav::planning::Reference;
/// use quadnav::sim::{simulate, Mission, Outcome, SimConfig};
/// use quadnav::vehicle::VehicleParams;
/// use quadnav::world::World;
///
/// let p = Vec3::new(0.0, 0.0, 1.0);
/// let reference = Reference::constant_speed(&[p, p + Vec3::X], 2.0, 0.0)?;
/// let (world, vehicle, sim) = (World::default(), VehicleParams::default(), SimConfig::default());
/// let mission = Mission { world: &world, reference: &reference, vehicle: &vehicle,
///     disturbances: &[], d_s: f64::INFINITY, sim: &sim, sensing: &Default::default(),
///     bounds: None, seed: 0 };
/// let mut se3 = ControllerKind::Se3.build(&ControlConfig::default(), &vehicle);
/// let flight = simulate(&mission, se3.as_mut());
/// assert_eq!(flight.summary.outcome, Outcome::Completed);
/// assert_eq!(flight.log.len(), 1 + (7.0 * sim.control_rate_hz) as usize); // 2 s + 5 s settle
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn simulate(mission: &Mission<'_>, controller: &mut dyn Controller) -> Flight {
    simulate_with(mission, controller, &FlightOptions::default())
}

/// As [`simulate`], with [`FlightOptions`] (e.g. [`FlightOptions::summary_only`]).
pub fn simulate_with(
    mission: &Mission<'_>,
    controller: &mut dyn Controller,
    options: &FlightOptions,
) -> Flight {
    simulate_source(
        mission,
        controller,
        options,
        &mut FixedReference(mission.reference),
    )
}

/// As [`simulate_with`], with the reference taken from `source` each control step (online
/// re-timing or re-planning, `crate::replan`); the flight lasts until the settle time after
/// `source.end_time()` (at most after `source.max_end_time()`). The vehicle starts at rest at
/// `mission.reference`'s start.
pub fn simulate_source(
    mission: &Mission<'_>,
    controller: &mut dyn Controller,
    options: &FlightOptions,
    source: &mut dyn ReferenceSource,
) -> Flight {
    let mut stepper = Stepper::new(mission, controller, options, source);
    while stepper.step(mission, controller, source) {}
    stepper.finish(source)
}
