//! Several vehicles in one world: a [`Fleet`] steps one [`Stepper`] per vehicle in lock step
//! and lets each sense the others as moving obstacles ([`super::traffic`]).
//!
//! One control step of the fleet: every vehicle advances (its controller's command on what it
//! sensed, held over the physics substeps; in parallel on rayon's pool), the bodies at the new
//! instant are recorded, then every vehicle senses (the world's obstacles as a single flight
//! does, and the other vehicles through the same sensor model), and the fleet checks every
//! pair of bodies for contact and every vehicle for a stall. Each vehicle's computation reads
//! only the previous snapshot, so the result is the same whatever the number of threads.
//!
//! What the fleet reports besides each vehicle's own [`Flight`] ([`FleetSummary`]):
//! - contacts between vehicles, per pair: an episode starts when the two body boxes (with
//!   their attitudes) touch or overlap at a control step after they did not
//!   ([`crate::world::box_box_distance`]);
//! - the smallest distance between two bodies over the flight;
//! - stalls (deadlocks): a vehicle farther than the goal tolerance from its goal that has
//!   moved less than `stall_distance_m` over the last `stall_time_s`; a stall is resolved when
//!   the vehicle moves on again, and one still on at the end is a deadlock at the end.
//!
//! A vehicle whose flight has ended (its reference's end plus the settle time, or a
//! divergence) stays where it is, as a body the others sense and can touch.

use super::traffic::{Body, Traffic};
use super::{Flight, FlightOptions, Mission, Outcome, ReferenceSource, Stepper, Summary};
use crate::control::{Controller, RightHandConfig};
use crate::math::Vec3;
use crate::safety::{PairLaw, PairRow};
use crate::world::box_box_distance;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// `[fleet]`: how the vehicles of a multi-vehicle scene share the space (the fleet loop, its
/// safety rows and its answer to deadlock).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[non_exhaustive]
pub struct FleetConfig {
    /// The share s ∈ (0, 1] of each pair's barrier row that each `+cbf` vehicle enforces
    /// (Wang, Ames, Egerstedt 2017): ½ when every vehicle runs the filter (the two halves add
    /// up to the pair's row), 1 when a vehicle should not count on the other. Default 0.5.
    pub responsibility: f64,
    /// How each pair's shared row is built (docs/SAFETY.md §2.1): `braking` (the default), the
    /// barrier of Wang, Ames, Egerstedt that counts on each vehicle braking at
    /// `pair_braking_mps2`, which keeps a pair's rows feasible within the actuation limits;
    /// `exponential`, the obstacle rows' exponential CBF with `[control.cbf]` k0, k1, blind to
    /// the limits (what the fleet flew before).
    pub pair_barrier: PairBarrier,
    /// α (m/s²): the acceleration each vehicle counts on the other to brake with, in any
    /// direction (the pair's barrier uses A = 2α). Default 6, within the 6.01 m/s² the default
    /// actuation polytope gives in its weakest direction; above that polytope support the
    /// rows' feasibility is no longer guaranteed (their safety is).
    pub pair_braking_mps2: f64,
    /// λ (s⁻¹): near contact, below the clearance `2α/λ²`, the braking barrier lets a pair
    /// close at `λ b` at most (an exponential approach) instead of at the full braking curve,
    /// which the attitude's lag would overshoot. Default 6.
    pub pair_approach_rate_per_s: f64,
    /// γ (s⁻¹) of the braking pair row `ḣ ≥ −γ h`. Default 3 (measured on the antipodal
    /// swaps with the pair margin, docs/SAFETY.md §2.1; 2, λ1 of the default filter, before).
    pub pair_rate_per_s: f64,
    /// Extra clearance (m) each pair's barrier keeps beyond `[control.cbf] safety_distance_m`:
    /// `b_ij = ‖r_i − r_j‖ − ρ_i − ρ_j − d_s − pair_margin_m`, so that what a squeezed vehicle's
    /// fallback gives up (docs/SAFETY.md §2.1 (a)) comes out of this margin before it comes out
    /// of d_s and the bodies. In [0, 10]. Default 0.1 (measured on the antipodal swaps, docs/SAFETY.md §2.1).
    pub pair_margin_m: f64,
    /// When a vehicle's QP has no solution, its fallback relaxes only its pair rows and keeps
    /// the rows of the world's obstacles and of the ground hard, as long as those and the
    /// actuation limits have a common point (else every row is relaxed, as without it): each
    /// pair row still has the other vehicle's half behind it, an obstacle or the ground has
    /// nothing. Default true.
    pub pair_rows_yield_first: bool,
    /// The right-hand rule, the answer to symmetric deadlocks ([`crate::control::right_hand`]).
    pub right_hand: RightHandConfig,
    /// A vehicle that moved less than `stall_distance_m` over this time (s), away from its
    /// goal, is stalled (a deadlock). Default 2.
    pub stall_time_s: f64,
    /// See `stall_time_s` (m). Default 0.1.
    pub stall_distance_m: f64,
}

impl Default for FleetConfig {
    fn default() -> Self {
        FleetConfig {
            responsibility: 0.5,
            pair_barrier: PairBarrier::Braking,
            pair_braking_mps2: 6.0,
            pair_approach_rate_per_s: 6.0,
            pair_rate_per_s: 3.0,
            pair_margin_m: 0.1,
            pair_rows_yield_first: true,
            right_hand: RightHandConfig::default(),
            stall_time_s: 2.0,
            stall_distance_m: 0.1,
        }
    }
}

/// `[fleet] pair_barrier`: the law of the shared pair rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PairBarrier {
    /// `h = φ(b) + ḃ`, `ḣ ≥ −γ h`, φ the pair's braking curve (Wang, Ames, Egerstedt 2017).
    Braking,
    /// `b̈ + k1 ḃ + k0 b ≥ 0` with the filter's gains.
    Exponential,
}

impl FleetConfig {
    /// The pair row the filters build from this section.
    pub fn pair_row(&self) -> PairRow {
        let law = match self.pair_barrier {
            PairBarrier::Braking => PairLaw::Braking {
                accel_mps2: 2.0 * self.pair_braking_mps2,
                approach_rate_per_s: self.pair_approach_rate_per_s,
                rate_per_s: self.pair_rate_per_s,
            },
            PairBarrier::Exponential => PairLaw::Exponential,
        };
        PairRow {
            law,
            margin_m: self.pair_margin_m,
            yield_first: self.pair_rows_yield_first,
        }
    }
}

/// Contacts between one pair of vehicles over a flight.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[cfg_attr(feature = "serde", derive(Deserialize))]
pub struct PairContact {
    /// The first vehicle (index in the fleet).
    pub a: usize,
    /// The second vehicle (index, above `a`).
    pub b: usize,
    /// Distinct contact episodes of their bodies.
    pub contacts: usize,
    /// Total time in contact (s).
    pub contact_time_s: f64,
    /// Time of the first contact (s).
    pub first_contact_s: f64,
    /// Smallest distance between the two body boxes (m); negative is a penetration depth.
    pub min_distance_m: f64,
}

/// What the fleet adds to one vehicle's own summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[cfg_attr(feature = "serde", derive(Deserialize))]
pub struct VehicleFigures {
    /// Contact episodes with other vehicles (summed over the others).
    pub vehicle_contacts: usize,
    /// Stalls (deadlock episodes).
    pub stalls: usize,
    /// Stalls that ended with the vehicle moving on.
    pub stalls_resolved: usize,
    /// Whether the vehicle was stalled when the flight ended.
    pub stalled_at_end: bool,
}

/// The figures of a fleet's flight (the scene-level `fleet.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[cfg_attr(feature = "serde", derive(Deserialize))]
#[non_exhaustive]
pub struct FleetSummary {
    /// How the flight ended: `diverged` if a vehicle diverged, else `left_workspace` if a
    /// vehicle left the workspace, else, when a vehicle did not end at its goal, `blocked` if
    /// every such vehicle was `blocked` (held back safely by its filter) and no two vehicles
    /// touched, `goal_not_reached` otherwise; else `completed_with_contacts` after any contact
    /// (obstacle, ground or another vehicle), else `completed`.
    pub outcome: Outcome,
    /// Number of vehicles.
    pub vehicles: usize,
    /// Vehicles that ended within the goal tolerance of their goal.
    pub reached_goal: usize,
    /// Time (s) by which every vehicle had come within the goal tolerance of its goal, when
    /// all did: the largest time to goal.
    pub time_to_complete_s: Option<f64>,
    /// Contact episodes with obstacles, summed over the vehicles.
    pub obstacle_contacts: usize,
    /// Ground contact episodes after take-off, summed over the vehicles.
    pub ground_contacts: usize,
    /// Contact episodes between vehicles, summed over the pairs.
    pub vehicle_contacts: usize,
    /// Total time of contact between vehicles, summed over the pairs (s).
    pub vehicle_contact_time_s: f64,
    /// Smallest distance between two vehicles' bodies over the flight (m); negative is a
    /// penetration depth; infinite for a single vehicle.
    pub min_separation_m: f64,
    /// Stalls (deadlock episodes), summed over the vehicles.
    pub deadlocks: usize,
    /// Stalls that ended with the vehicle moving on.
    pub deadlocks_resolved: usize,
    /// Vehicles stalled when the flight ended (deadlocks not resolved).
    pub deadlocked_at_end: usize,
    /// Vehicles whose flight diverged.
    pub diverged: usize,
    /// Control steps whose filter QP had no solution within the actuation limits, summed.
    pub filter_infeasible_steps: usize,
    /// Control steps commanded by the filter's fallback, summed.
    pub filter_fallback_steps: usize,
    /// Control steps where the truth fell short of a vehicle's filter guarantee with respect
    /// to the world's obstacles and the ground (each vehicle's truth monitor,
    /// [`crate::sim::monitor`]), summed.
    pub guarantee_breaches: usize,
    /// Time flown (s): the longest of the vehicles' flights.
    pub flight_time_s: f64,
    /// Per vehicle, in fleet order.
    pub per_vehicle: Vec<VehicleFigures>,
    /// The pairs that touched, in order of their first vehicle then second.
    pub pair_contacts: Vec<PairContact>,
}

/// A flown fleet: each vehicle's flight (its log when kept, its summary) and the fleet's
/// figures.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct FleetFlight {
    /// One flight per vehicle, in fleet order.
    pub flights: Vec<Flight>,
    /// The fleet's figures.
    pub summary: FleetSummary,
    /// Smallest distance between two bodies at each control step (m; when the log is kept).
    pub separation_log: Vec<f64>,
}

/// Stall detection of one vehicle: its position every 0.1 s over the last `stall_time_s`.
#[derive(Clone, Debug)]
struct Stall {
    ring: VecDeque<Vec3>,
    every: usize,
    len: usize,
    distance: f64,
    stalled: bool,
    figures: VehicleFigures,
}

impl Stall {
    fn new(cfg: &FleetConfig, dt: f64) -> Self {
        let every = ((0.1 / dt).round() as usize).max(1);
        let len = 1 + (cfg.stall_time_s / (every as f64 * dt)).round().max(1.0) as usize;
        Stall {
            ring: VecDeque::with_capacity(len + 1),
            every,
            len,
            distance: cfg.stall_distance_m,
            stalled: false,
            figures: VehicleFigures {
                vehicle_contacts: 0,
                stalls: 0,
                stalls_resolved: 0,
                stalled_at_end: false,
            },
        }
    }

    /// Records the position `p` (m) at control step `k` and updates the stall state: stalled
    /// while every position of the window is within the stall distance of `p` and `p` is
    /// farther than `tol` (m) from `goal`.
    fn record(&mut self, k: usize, p: Vec3, goal: Vec3, tol: f64) {
        if !k.is_multiple_of(self.every) {
            return;
        }
        if self.ring.len() == self.len {
            self.ring.pop_front();
        }
        self.ring.push_back(p);
        let still = self.ring.len() == self.len
            && self.ring.iter().all(|q| (*q - p).length() < self.distance);
        let stalled = still && (p - goal).length() > tol;
        if stalled && !self.stalled {
            self.figures.stalls += 1;
        } else if !stalled && self.stalled {
            self.figures.stalls_resolved += 1;
        }
        self.stalled = stalled;
    }
}

/// Contact state of one pair.
#[derive(Clone, Copy, Debug)]
struct Pair {
    in_contact: bool,
    contacts: usize,
    time: f64,
    first: f64,
    min_distance: f64,
}

/// One vehicle of a fleet: its closed loop, whether it still flies, its stall detector.
#[derive(Debug)]
struct Vehicle {
    stepper: Stepper,
    going: bool,
    stall: Stall,
}

/// The closed loops of several vehicles in one world, stepped in lock step (see the module
/// documentation). Like [`Stepper`], it holds only the changing state: each step borrows the
/// vehicles' missions (which share one world), controllers and reference sources.
#[derive(Debug)]
pub struct Fleet {
    vehicles: Vec<Vehicle>,
    traffic: Traffic,
    pairs: Vec<Pair>,
    bodies: Vec<Body>,
    min_separation: f64,
    separation_log: Vec<f64>,
    keep_log: bool,
    dt: f64,
    k: usize,
}

/// The index of pair (i, j), i < j, among the n (n − 1) / 2 pairs of n vehicles.
fn pair_index(n: usize, i: usize, j: usize) -> usize {
    i * n - i * (i + 1) / 2 + (j - i - 1)
}

impl Fleet {
    /// A fleet at rest at each vehicle's reference start, with the first sensing done (each
    /// vehicle senses the others). `missions[i]`, `controllers[i]` and `sources[i]` are vehicle
    /// i's; the missions share one world and one control rate.
    ///
    /// # Panics
    /// When the slices differ in length, or the missions differ in world size or control rate.
    pub fn new<C: Controller, S: ReferenceSource>(
        missions: &[Mission<'_>],
        controllers: &[C],
        sources: &[S],
        options: &FlightOptions,
        cfg: &FleetConfig,
    ) -> Self {
        assert!(missions.len() == controllers.len() && missions.len() == sources.len());
        let first = missions.first().map_or(0, |m| m.world.obstacles.len());
        let dt = missions
            .first()
            .map_or(0.005, |m| 1.0 / m.sim.control_rate_hz);
        assert!(missions
            .iter()
            .all(|m| m.world.obstacles.len() == first && 1.0 / m.sim.control_rate_hz == dt));
        let history = missions
            .iter()
            .map(|m| m.sensing.latency_s)
            .fold(0.0, f64::max);
        let vehicles: Vec<Vehicle> = missions
            .iter()
            .zip(controllers)
            .zip(sources)
            .map(|((m, c), s)| Vehicle {
                stepper: Stepper::new(m, c, options, s),
                going: true,
                stall: Stall::new(cfg, dt),
            })
            .collect();
        let bodies: Vec<Body> = vehicles
            .iter()
            .zip(missions)
            .map(|(v, m)| body(&v.stepper, m))
            .collect();
        let n = vehicles.len();
        let mut fleet = Fleet {
            traffic: Traffic::new(
                bodies.clone(),
                dt,
                history,
                first,
                cfg.responsibility,
                cfg.pair_row(),
            ),
            vehicles,
            pairs: vec![
                Pair {
                    in_contact: false,
                    contacts: 0,
                    time: 0.0,
                    first: f64::NAN,
                    min_distance: f64::INFINITY,
                };
                n * n.saturating_sub(1) / 2
            ],
            bodies,
            min_separation: f64::INFINITY,
            separation_log: Vec::new(),
            keep_log: options.keep_log,
            dt,
            k: 0,
        };
        fleet.sense(missions);
        fleet
    }

    /// Every vehicle senses at the current instant; then the pairs and the stalls are checked.
    fn sense(&mut self, missions: &[Mission<'_>]) {
        let traffic = &self.traffic;
        self.vehicles
            .par_iter_mut()
            .enumerate()
            .with_min_len(4)
            .for_each(|(i, v)| {
                if v.going {
                    v.stepper.sense_among(&missions[i], traffic, i);
                }
            });
        self.check_pairs();
        let k = self.k;
        for (v, m) in self.vehicles.iter_mut().zip(missions) {
            let goal = m.reference.goal();
            let s = v.stepper.state().position;
            v.stall.record(k, s, goal, m.sim.goal_tolerance_m);
        }
    }

    /// Contacts and the smallest separation between the bodies now.
    fn check_pairs(&mut self) {
        let b = self.traffic.now();
        let n = b.len();
        let mut step_min = f64::INFINITY;
        for i in 0..n {
            let ri = self.traffic.radius(i);
            for j in i + 1..n {
                let c = (b[i].position - b[j].position).length();
                let lower = c - ri - self.traffic.radius(j);
                let pair = &mut self.pairs[pair_index(n, i, j)];
                let need = lower <= 0.0 || lower < self.min_separation || self.keep_log;
                let d = if need {
                    box_box_distance(
                        b[i].position,
                        b[i].attitude,
                        b[i].half,
                        b[j].position,
                        b[j].attitude,
                        b[j].half,
                    )
                } else {
                    lower
                };
                step_min = step_min.min(d);
                if need {
                    self.min_separation = self.min_separation.min(d);
                }
                let contact = lower <= 0.0 && d <= 0.0;
                if lower <= 0.0 {
                    pair.min_distance = pair.min_distance.min(d);
                }
                if contact {
                    if !pair.in_contact {
                        pair.contacts += 1;
                        if pair.first.is_nan() {
                            pair.first = self.k as f64 * self.dt;
                        }
                        self.vehicles[i].stall.figures.vehicle_contacts += 1;
                        self.vehicles[j].stall.figures.vehicle_contacts += 1;
                    }
                    pair.time += self.dt;
                }
                pair.in_contact = contact;
            }
        }
        if self.keep_log {
            self.separation_log.push(step_min);
        }
    }

    /// One control step of every vehicle still flying (see the module documentation).
    /// Returns whether any vehicle flies on.
    pub fn step<C: Controller, S: ReferenceSource + Send>(
        &mut self,
        missions: &[Mission<'_>],
        controllers: &mut [C],
        sources: &mut [S],
    ) -> bool {
        if !self.running() {
            return false;
        }
        self.vehicles
            .par_iter_mut()
            .zip(controllers.par_iter_mut())
            .zip(sources.par_iter_mut())
            .enumerate()
            .with_min_len(4)
            .for_each(|(i, ((v, c), s))| {
                if v.going {
                    v.going = v.stepper.advance(&missions[i], c, s);
                }
            });
        self.k += 1;
        for ((v, m), b) in self.vehicles.iter().zip(missions).zip(&mut self.bodies) {
            *b = body(&v.stepper, m);
        }
        self.traffic.push(&self.bodies);
        self.sense(missions);
        self.running()
    }

    /// Whether any vehicle flies on.
    pub fn running(&self) -> bool {
        self.vehicles.iter().any(|v| v.going)
    }

    /// The vehicles' closed loops, in fleet order.
    pub fn steppers(&self) -> impl Iterator<Item = &Stepper> {
        self.vehicles.iter().map(|v| &v.stepper)
    }

    /// Vehicle `i`'s closed loop.
    pub fn stepper(&self, i: usize) -> &Stepper {
        &self.vehicles[i].stepper
    }

    /// Number of vehicles.
    pub fn len(&self) -> usize {
        self.vehicles.len()
    }

    /// Whether the fleet has no vehicle.
    pub fn is_empty(&self) -> bool {
        self.vehicles.is_empty()
    }

    /// Whether vehicle `i`'s flight goes on.
    pub fn going(&self, i: usize) -> bool {
        self.vehicles[i].going
    }

    /// The bodies now and at the recent steps, as the vehicles sense each other.
    pub fn traffic(&self) -> &Traffic {
        &self.traffic
    }

    /// Whether vehicles `i` and `j` (different) are in contact now.
    pub fn in_contact(&self, i: usize, j: usize) -> bool {
        let (a, b) = (i.min(j), i.max(j));
        a != b && self.pairs[pair_index(self.len(), a, b)].in_contact
    }

    /// Contact episodes of vehicle `i` with the others so far.
    pub fn vehicle_contacts(&self, i: usize) -> usize {
        self.vehicles[i].stall.figures.vehicle_contacts
    }

    /// Whether vehicle `i` is stalled now.
    pub fn stalled(&self, i: usize) -> bool {
        self.vehicles[i].stall.stalled
    }

    /// Smallest distance between two bodies so far (m).
    pub fn min_separation(&self) -> f64 {
        self.min_separation
    }

    /// The flights and the fleet's figures. `sources` give the replans.
    pub fn finish<S: ReferenceSource>(self, sources: &[S]) -> FleetFlight {
        let n = self.vehicles.len();
        let mut per_vehicle = Vec::with_capacity(n);
        let flights: Vec<Flight> = self
            .vehicles
            .into_iter()
            .zip(sources)
            .map(|(v, s)| {
                let mut f = v.stall.figures.clone();
                f.stalled_at_end = v.stall.stalled;
                per_vehicle.push(f);
                v.stepper.finish(s)
            })
            .collect();
        let mut pair_contacts = Vec::new();
        let mut vehicle_contacts = 0;
        let mut vehicle_contact_time_s = 0.0;
        for i in 0..n {
            for j in i + 1..n {
                let p = &self.pairs[pair_index(n, i, j)];
                if p.contacts > 0 {
                    vehicle_contacts += p.contacts;
                    vehicle_contact_time_s += p.time;
                    pair_contacts.push(PairContact {
                        a: i,
                        b: j,
                        contacts: p.contacts,
                        contact_time_s: p.time,
                        first_contact_s: p.first,
                        min_distance_m: p.min_distance,
                    });
                }
            }
        }
        let summaries: Vec<&Summary> = flights.iter().map(|f| &f.summary).collect();
        let sum = |f: fn(&Summary) -> usize| summaries.iter().map(|s| f(s)).sum::<usize>();
        let reached_goal = sum(|s| usize::from(s.reached_goal));
        let diverged = sum(|s| usize::from(s.diverged));
        let obstacle_contacts = sum(|s| s.contacts);
        let ground_contacts = sum(|s| s.ground_contacts);
        let time_to_complete_s = summaries
            .iter()
            .map(|s| s.time_to_goal_s)
            .try_fold(0.0f64, |a, t| t.map(|t| a.max(t)))
            .filter(|_| reached_goal == n);
        let short = || summaries.iter().filter(|s| !s.reached_goal);
        let outcome = if diverged > 0 {
            Outcome::Diverged
        } else if summaries
            .iter()
            .any(|s| s.outcome == Outcome::LeftWorkspace)
        {
            Outcome::LeftWorkspace
        } else if reached_goal < n {
            if vehicle_contacts == 0 && short().all(|s| s.outcome == Outcome::Blocked) {
                Outcome::Blocked
            } else {
                Outcome::GoalNotReached
            }
        } else if obstacle_contacts + ground_contacts + vehicle_contacts > 0 {
            Outcome::CompletedWithContacts
        } else {
            Outcome::Completed
        };
        let summary = FleetSummary {
            outcome,
            vehicles: n,
            reached_goal,
            time_to_complete_s,
            obstacle_contacts,
            ground_contacts,
            vehicle_contacts,
            vehicle_contact_time_s,
            min_separation_m: self.min_separation,
            deadlocks: per_vehicle.iter().map(|v| v.stalls).sum(),
            deadlocks_resolved: per_vehicle.iter().map(|v| v.stalls_resolved).sum(),
            deadlocked_at_end: per_vehicle.iter().filter(|v| v.stalled_at_end).count(),
            diverged,
            filter_infeasible_steps: sum(|s| s.filter_infeasible_steps),
            filter_fallback_steps: sum(|s| s.filter_fallback_steps),
            guarantee_breaches: sum(|s| s.guarantee_breaches),
            flight_time_s: summaries
                .iter()
                .map(|s| s.flight_time_s)
                .fold(0.0, f64::max),
            per_vehicle,
            pair_contacts,
        };
        FleetFlight {
            flights,
            summary,
            separation_log: self.separation_log,
        }
    }
}

/// Vehicle's body now, as the others sense it.
fn body(stepper: &Stepper, mission: &Mission<'_>) -> Body {
    let s = stepper.state();
    Body {
        position: s.position,
        velocity: s.velocity,
        attitude: s.attitude,
        half: mission.vehicle.body_half(),
    }
}

/// Flies a fleet to its end (see [`Fleet`]): vehicle i flies `controllers[i]` on
/// `missions[i]` with its reference from `sources[i]`.
///
/// The whole flight runs on one of rayon's worker threads (a scope), so that the two parallel
/// phases of each step are handed out by work stealing instead of being sent from outside
/// the pool and waited for, twice per step.
pub fn fly_fleet<C: Controller, S: ReferenceSource + Send>(
    missions: &[Mission<'_>],
    controllers: &mut [C],
    sources: &mut [S],
    options: &FlightOptions,
    cfg: &FleetConfig,
) -> FleetFlight {
    rayon::scope(|_| {
        let mut fleet = Fleet::new(missions, controllers, sources, options, cfg);
        while fleet.step(missions, controllers, sources) {}
        fleet.finish(sources)
    })
}
