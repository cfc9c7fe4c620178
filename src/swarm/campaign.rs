//! Campaigns over the multi-vehicle families: scene `i` of a campaign of seed S is the family's
//! scene of seed [`crate::generate::sub_seed`]`(S, i)`, planned once and flown by every
//! controller (all its vehicles with that controller), scenes in parallel on rayon's pool.
//!
//! Outputs in `DIR`: `fleets.csv`, one row per scene × controller ([`COLUMNS`]), and
//! `swarm.json`, the definition and per controller the rates with their exact
//! (Clopper–Pearson) 95 % intervals: scenes without contact between vehicles, without obstacle
//! contact, with every vehicle at its goal, with a deadlock, deadlocks resolved; vehicles at
//! their goal (the interval treats vehicles as independent trials, which vehicles of one scene
//! are not: read it as indicative); time to complete (median and quantiles). Both files hold
//! only what the definition determines (the same bytes whatever the threads); `run.json`
//! holds the wall-clock figures.

use super::families::{generate_with, FamilyError, Params, SwarmFamily};
use super::prepare;
use crate::campaign::stats::{clopper_pearson, quantile};
use crate::control::ControllerSpec;
use crate::generate::sub_seed;
use crate::sim::{FleetSummary, FlightOptions};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What fixes a multi-vehicle campaign's results.
#[derive(Clone, Debug, PartialEq)]
pub struct SwarmDefinition {
    /// The family and its parameters.
    pub params: Params,
    /// Number of scenes.
    pub count: u64,
    /// Controllers; each flies every vehicle of every scene.
    pub controllers: Vec<ControllerSpec>,
    /// Campaign seed S.
    pub seed: u64,
    /// Scene field overrides `KEY=VALUE` applied to every generated scene
    /// ([`generate_with`]; `fleet.responsibility=1`, `control.cbf.k0=2`).
    pub overrides: Vec<String>,
}

/// One row of `fleets.csv`: one scene flown by one controller.
#[derive(Clone, Debug, PartialEq)]
pub struct FleetRow {
    /// Scene index in the campaign.
    pub scene_index: u64,
    /// Scene name.
    pub scene: String,
    /// Seed the scene was generated with.
    pub scene_seed: u64,
    /// Controller of every vehicle.
    pub controller: String,
    /// The fleet's figures (`None` when a vehicle's plan failed).
    pub summary: Option<FleetSummary>,
    /// Vehicles in the scene.
    pub vehicles: usize,
}

/// The columns of `fleets.csv`, in order.
pub const COLUMNS: [&str; 22] = [
    "scene_index",
    "scene",
    "scene_seed",
    "controller",
    "vehicles",
    "outcome",
    "reached_goal",
    "time_to_complete_s",
    "obstacle_contacts",
    "ground_contacts",
    "vehicle_contacts",
    "vehicle_contact_time_s",
    "pairs_in_contact",
    "min_separation_m",
    "deadlocks",
    "deadlocks_resolved",
    "deadlocked_at_end",
    "diverged",
    "filter_infeasible_steps",
    "filter_fallback_steps",
    "guarantee_breaches",
    "flight_time_s",
];

/// A number as `fleets.csv` writes it: Rust's shortest round-trip form, empty when not finite.
fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

impl FleetRow {
    /// The row as a CSV line (with its newline).
    pub fn to_line(&self) -> String {
        let mut f: Vec<String> = vec![
            self.scene_index.to_string(),
            self.scene.clone(),
            self.scene_seed.to_string(),
            self.controller.clone(),
            self.vehicles.to_string(),
        ];
        match &self.summary {
            None => {
                f.push("plan_failed".into());
                f.extend(std::iter::repeat_n(String::new(), COLUMNS.len() - 6));
            }
            Some(s) => f.extend([
                s.outcome.name().to_string(),
                s.reached_goal.to_string(),
                s.time_to_complete_s.map_or(String::new(), num),
                s.obstacle_contacts.to_string(),
                s.ground_contacts.to_string(),
                s.vehicle_contacts.to_string(),
                num(s.vehicle_contact_time_s),
                s.pair_contacts.len().to_string(),
                num(s.min_separation_m),
                s.deadlocks.to_string(),
                s.deadlocks_resolved.to_string(),
                s.deadlocked_at_end.to_string(),
                s.diverged.to_string(),
                s.filter_infeasible_steps.to_string(),
                s.filter_fallback_steps.to_string(),
                s.guarantee_breaches.to_string(),
                num(s.flight_time_s),
            ]),
        }
        f.join(",") + "\n"
    }
}

/// A rate with its exact 95 % interval.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Rate {
    /// Successes.
    pub k: u64,
    /// Trials.
    pub n: u64,
    /// k / n.
    pub rate: f64,
    /// Clopper–Pearson 95 % interval.
    pub ci95: [f64; 2],
}

fn rate(k: u64, n: u64) -> Rate {
    let (lo, hi) = clopper_pearson(k, n, 0.95);
    Rate {
        k,
        n,
        rate: if n > 0 { k as f64 / n as f64 } else { f64::NAN },
        ci95: [lo, hi],
    }
}

/// The statistics of one controller over the campaign's scenes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControllerStats {
    /// The controller.
    pub controller: String,
    /// Scenes flown (planned).
    pub scenes: u64,
    /// Scenes whose plan failed.
    pub plan_failed: u64,
    /// Scenes without any contact between vehicles.
    pub no_vehicle_contact: Rate,
    /// Scenes without any obstacle contact.
    pub no_obstacle_contact: Rate,
    /// Scenes without any contact at all (vehicles, obstacles, ground).
    pub no_contact: Rate,
    /// Scenes with every vehicle at its goal at the end.
    pub all_at_goal: Rate,
    /// Vehicles at their goal at the end (over every vehicle of every scene).
    pub vehicles_at_goal: Rate,
    /// Scenes with at least one stall (deadlock episode).
    pub with_deadlock: Rate,
    /// Stalls that were resolved (over every stall).
    pub deadlocks_resolved: Rate,
    /// Contact episodes between vehicles, summed over the scenes.
    pub vehicle_contacts: u64,
    /// Obstacle contact episodes, summed.
    pub obstacle_contacts: u64,
    /// Ground contact episodes, summed.
    pub ground_contacts: u64,
    /// Stalls, summed.
    pub deadlocks: u64,
    /// Vehicles stalled at the end, summed.
    pub deadlocked_at_end: u64,
    /// Vehicles diverged, summed.
    pub diverged: u64,
    /// Control steps whose filter QP was infeasible (the fallback's trigger), summed over the
    /// vehicles and scenes.
    pub filter_infeasible_steps: u64,
    /// Time to complete (s) over the scenes where every vehicle reached its goal: median, 5 %
    /// and 95 % quantiles.
    pub time_to_complete_s: Option<[f64; 3]>,
    /// Smallest separation between two vehicles over every scene (m).
    pub min_separation_m: f64,
}

/// `swarm.json`.
#[derive(Clone, Debug, Serialize)]
pub struct SwarmSummary {
    /// quadnav version.
    pub quadnav_version: String,
    /// Family name.
    pub family: String,
    /// Family parameters set.
    pub params: Vec<String>,
    /// Number of scenes.
    pub count: u64,
    /// Campaign seed.
    pub seed: u64,
    /// Scene field overrides applied to every scene (`--set`), in the order given.
    pub overrides: Vec<String>,
    /// Per controller, in the definition's order.
    pub controllers: Vec<ControllerStats>,
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct SwarmRun {
    /// The rows, in scene order then controller order.
    pub rows: Vec<FleetRow>,
    /// The statistics.
    pub summary: SwarmSummary,
    /// Wall-clock time (s).
    pub wall_s: f64,
    /// Vehicle-steps flown (control steps summed over vehicles and flights).
    pub vehicle_steps: u64,
}

/// Why a campaign could not run.
#[derive(Debug, thiserror::Error)]
pub enum SwarmError {
    /// The family refused its parameters or a draw.
    #[error(transparent)]
    Family(#[from] FamilyError),
    /// A file could not be written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

/// Scene `i` flown by every controller.
fn run_scene(def: &SwarmDefinition, i: u64) -> Result<(Vec<FleetRow>, u64), SwarmError> {
    let seed = sub_seed(def.seed, i);
    let first = def
        .controllers
        .first()
        .map_or("vrf+cbf".into(), |c| c.to_string());
    let scene = generate_with(&def.params, seed, &first, &def.overrides)?;
    let n = scene.vehicles.len();
    let name = scene.scene.name.clone();
    let prepared = prepare(scene).ok();
    let mut steps = 0;
    let rows = def
        .controllers
        .iter()
        .map(|c| {
            let summary = prepared.as_ref().map(|p| {
                let f = p.fly_all(*c, &FlightOptions::summary_only());
                steps += f
                    .flights
                    .iter()
                    .map(|x| (x.summary.physics_steps / p.fleet.scene.sim.substeps()) as u64)
                    .sum::<u64>();
                f.summary
            });
            FleetRow {
                scene_index: i,
                scene: name.clone(),
                scene_seed: seed,
                controller: c.to_string(),
                summary,
                vehicles: n,
            }
        })
        .collect();
    Ok((rows, steps))
}

/// Runs the campaign (scenes `range`, all when `None`) and, with `out`, writes `fleets.csv`,
/// `swarm.json` and `run.json` into it (atomically: a file is complete or absent).
///
/// # Errors
/// [`SwarmError`] when the family refuses a draw or a file cannot be written.
pub fn run(
    def: &SwarmDefinition,
    range: Option<(u64, u64)>,
    out: Option<&Path>,
) -> Result<SwarmRun, SwarmError> {
    let (lo, hi) = range.unwrap_or((0, def.count));
    let scenes: Vec<u64> = (lo..hi).collect();
    run_scenes(def, &scenes, out)
}

/// [`run`] over the scenes of index `scenes` only (in that order; e.g. to fly again the scenes
/// of a campaign that had contacts, with other settings). The statistics are over those scenes.
///
/// # Errors
/// As [`run`].
pub fn run_scenes(
    def: &SwarmDefinition,
    scenes: &[u64],
    out: Option<&Path>,
) -> Result<SwarmRun, SwarmError> {
    let t0 = Instant::now();
    let (lo, hi) = (
        scenes.iter().copied().min().unwrap_or(0),
        scenes.iter().copied().max().map_or(0, |m| m + 1),
    );
    let results: Vec<Result<(Vec<FleetRow>, u64), SwarmError>> =
        scenes.par_iter().map(|&i| run_scene(def, i)).collect();
    let mut rows = Vec::new();
    let mut vehicle_steps = 0;
    for r in results {
        let (r, s) = r?;
        rows.extend(r);
        vehicle_steps += s;
    }
    let summary = summarize(def, &rows);
    let wall_s = t0.elapsed().as_secs_f64();
    if let Some(dir) = out {
        let io = |path: &Path, e: &dyn std::fmt::Display| SwarmError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        // A results folder (crate::output::folder): taken for this run unless the caller
        // holds it, so files quadnav did not write are never replaced.
        let run = if crate::output::folder::held(dir) {
            None
        } else {
            let claim = crate::output::folder::Claim::new("swarm campaign");
            Some(crate::output::folder::RunFolder::acquire(dir, &claim).map_err(|e| io(dir, &e))?)
        };
        let mut csv = COLUMNS.join(",") + "\n";
        for r in &rows {
            csv.push_str(&r.to_line());
        }
        for (name, text) in [
            ("fleets.csv", csv),
            ("swarm.json", crate::output::to_json(&summary)),
            (
                "run.json",
                crate::output::to_json(&serde_json::json!({
                    "wall_s": wall_s,
                    "scenes": [lo, hi],
                    "vehicle_steps": vehicle_steps,
                    "vehicle_steps_per_s": vehicle_steps as f64 / wall_s.max(1e-9),
                    "threads": rayon::current_num_threads(),
                })),
            ),
        ] {
            let path = dir.join(name);
            crate::output::write_atomic(&path, text.as_bytes()).map_err(|e| io(&path, &e))?;
        }
        if let Some(run) = run {
            run.finish().map_err(|e| io(dir, &e))?;
        }
    }
    Ok(SwarmRun {
        rows,
        summary,
        wall_s,
        vehicle_steps,
    })
}

/// The statistics of the rows.
pub fn summarize(def: &SwarmDefinition, rows: &[FleetRow]) -> SwarmSummary {
    let controllers = def
        .controllers
        .iter()
        .map(|c| {
            let name = c.to_string();
            let mine: Vec<&FleetRow> = rows.iter().filter(|r| r.controller == name).collect();
            let flown: Vec<&FleetSummary> =
                mine.iter().filter_map(|r| r.summary.as_ref()).collect();
            let n = flown.len() as u64;
            let count =
                |f: &dyn Fn(&FleetSummary) -> bool| flown.iter().filter(|s| f(s)).count() as u64;
            let total =
                |f: &dyn Fn(&FleetSummary) -> usize| flown.iter().map(|s| f(s) as u64).sum::<u64>();
            let mut times: Vec<f64> = flown.iter().filter_map(|s| s.time_to_complete_s).collect();
            times.sort_by(f64::total_cmp);
            let deadlocks = total(&|s| s.deadlocks);
            ControllerStats {
                controller: name,
                scenes: n,
                plan_failed: mine.len() as u64 - n,
                no_vehicle_contact: rate(count(&|s| s.vehicle_contacts == 0), n),
                no_obstacle_contact: rate(count(&|s| s.obstacle_contacts == 0), n),
                no_contact: rate(
                    count(&|s| s.vehicle_contacts + s.obstacle_contacts + s.ground_contacts == 0),
                    n,
                ),
                all_at_goal: rate(count(&|s| s.reached_goal == s.vehicles), n),
                vehicles_at_goal: rate(total(&|s| s.reached_goal), total(&|s| s.vehicles)),
                with_deadlock: rate(count(&|s| s.deadlocks > 0), n),
                deadlocks_resolved: rate(total(&|s| s.deadlocks_resolved), deadlocks),
                vehicle_contacts: total(&|s| s.vehicle_contacts),
                obstacle_contacts: total(&|s| s.obstacle_contacts),
                ground_contacts: total(&|s| s.ground_contacts),
                deadlocks,
                deadlocked_at_end: total(&|s| s.deadlocked_at_end),
                diverged: total(&|s| s.diverged),
                filter_infeasible_steps: total(&|s| s.filter_infeasible_steps),
                time_to_complete_s: (!times.is_empty())
                    .then(|| [0.5, 0.05, 0.95].map(|q| quantile(&times, q).unwrap_or(f64::NAN))),
                min_separation_m: flown
                    .iter()
                    .map(|s| s.min_separation_m)
                    .fold(f64::INFINITY, f64::min),
            }
        })
        .collect();
    SwarmSummary {
        quadnav_version: env!("CARGO_PKG_VERSION").to_string(),
        family: def.params.family.name().to_string(),
        params: def.params.items(),
        count: def.count,
        seed: def.seed,
        overrides: def.overrides.clone(),
        controllers,
    }
}

impl SwarmDefinition {
    /// A definition from the command line's pieces: family name, `FAMILY.PARAM=VALUE` items,
    /// count, controller names, seed (no scene overrides: [`SwarmDefinition::with_overrides`]).
    ///
    /// # Errors
    /// [`FamilyError`] for an unknown family, parameter or controller name.
    pub fn new(
        family: &str,
        params: &[String],
        count: u64,
        controllers: &[String],
        seed: u64,
    ) -> Result<Self, FamilyError> {
        let family: SwarmFamily = family.parse()?;
        let params = Params::parse(family, params)?;
        let controllers = controllers
            .iter()
            .map(|c| {
                c.parse::<ControllerSpec>().map_err(|e| FamilyError::Param {
                    item: format!("--controllers {c}"),
                    message: e.to_string(),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(SwarmDefinition {
            params,
            count,
            controllers,
            seed,
            overrides: Vec::new(),
        })
    }

    /// The definition with scene field overrides `KEY=VALUE` for every scene (`--set`),
    /// checked on the campaign's first scene, so that a bad one is refused before anything
    /// flies.
    ///
    /// # Errors
    /// [`FamilyError::Scene`] naming the override and the field, with what is allowed.
    pub fn with_overrides(mut self, overrides: &[String]) -> Result<Self, FamilyError> {
        self.overrides = overrides.to_vec();
        if !overrides.is_empty() {
            generate_with(&self.params, sub_seed(self.seed, 0), "vrf+cbf", overrides)?;
        }
        Ok(self)
    }
}
