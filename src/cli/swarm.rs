//! `quadnav swarm`: multi-vehicle scenes (`run`), the benchmark families (`generate`) and
//! campaigns over them (`campaign`).

use super::compare::take_folder;
use super::error::CliError;
use clap::{Args, Subcommand};
use quadnav::output::folder::Claim;
use quadnav::sim::FlightOptions;
use quadnav::swarm::campaign::{run_scenes, SwarmDefinition};
use quadnav::swarm::families::{generate, Params, SwarmFamily};
use quadnav::swarm::{self, output::write_fleet};
use std::path::PathBuf;

/// What `quadnav swarm` does.
#[derive(Subcommand)]
pub enum Action {
    /// Fly a multi-vehicle scene file: every vehicle with its controller, each sensing the
    /// others; prints the fleet's figures and, with --out, writes the results folder.
    Run(RunArgs),
    /// Generate one scene of a family (swap, flow, random_pairs) as a scene file.
    Generate(GenerateArgs),
    /// A seeded campaign over a family: inter-vehicle and obstacle contacts, goal rate, time to
    /// complete and deadlocks per controller, with exact 95 % intervals.
    Campaign(CampaignArgs),
}

/// `quadnav swarm run`.
#[derive(Args)]
pub struct RunArgs {
    /// The multi-vehicle scene file.
    pub scene: String,
    /// Scene field overrides KEY=VALUE (`vehicle.2.mass=0.6`, `fleet.responsibility=1`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Fly every vehicle with this controller instead of its own.
    #[arg(long)]
    pub controller: Option<String>,
    /// Results folder (scene.toml, fleet.json, pairs.csv, fleet.mcap, vehicles/NAME.csv and
    /// .json).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the report into the folder's `report/`: figures, top and side views and the
    /// animated GIF with every vehicle, and index.html with the 3D viewer.
    #[arg(long, requires = "out")]
    pub report: bool,
    /// Replace the results of another run in the output folder (files quadnav did not write
    /// are never replaced).
    #[arg(long)]
    pub overwrite: bool,
}

/// `quadnav swarm generate`.
#[derive(Args)]
pub struct GenerateArgs {
    /// swap, flow or random_pairs.
    pub family: String,
    /// Scene seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Family parameters FAMILY.PARAM=VALUE (`swap.n=16`).
    #[arg(long = "param", value_name = "FAMILY.PARAM=VALUE")]
    pub params: Vec<String>,
    /// Every vehicle's controller.
    #[arg(long, default_value = "vrf+cbf")]
    pub controller: String,
    /// Scene file to write (standard output without it).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `quadnav swarm campaign`.
#[derive(Args)]
pub struct CampaignArgs {
    /// swap, flow or random_pairs.
    #[arg(long)]
    pub family: String,
    /// Family parameters FAMILY.PARAM=VALUE (`swap.n=16`).
    #[arg(long = "param", value_name = "FAMILY.PARAM=VALUE")]
    pub params: Vec<String>,
    /// Number of scenes.
    #[arg(long)]
    pub count: u64,
    /// Controllers, comma-separated; each flies every vehicle of every scene.
    #[arg(long, value_delimiter = ',', default_value = "vrf+cbf,vrf")]
    pub controllers: Vec<String>,
    /// Campaign seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Scene field overrides KEY=VALUE for every scene (`fleet.responsibility=1`,
    /// `control.cbf.k0=2`), as `quadnav swarm run --set`; recorded in swarm.json.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Fly only these scene indices (comma-separated, each below --count), e.g. the scenes of
    /// an earlier campaign that had contacts; the statistics are over them.
    #[arg(long, value_delimiter = ',', value_name = "I,J,...")]
    pub scenes: Vec<u64>,
    /// Output folder (fleets.csv, swarm.json, run.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace the results of another run in the output folder (files quadnav did not write
    /// are never replaced).
    #[arg(long)]
    pub overwrite: bool,
}

/// The report of a fleet's flight: the single-flight report with one flight per vehicle
/// (named after it), over the shared world, with vehicle 0's reference as the drawn one.
fn report(
    dir: &std::path::Path,
    prepared: &swarm::PreparedFleet,
    flight: &quadnav::sim::FleetFlight,
) -> Result<(), CliError> {
    let flights: Vec<quadnav::sim::Flight> = flight
        .flights
        .iter()
        .zip(&prepared.fleet.vehicles)
        .map(|(f, v)| {
            let mut f = f.clone();
            f.summary.controller = v.name.clone();
            f
        })
        .collect();
    let view = &prepared.vehicles[0];
    let opts = quadnav::report::ReportOptions::default();
    let scene_dir = dir.join(&prepared.fleet.scene.name);
    let r = quadnav::report::write_scene_report(&scene_dir, view, &flights, &opts)?;
    quadnav::report::write_index(dir, &[r])?;
    Ok(())
}

fn err(e: impl std::fmt::Display) -> CliError {
    CliError::Swarm(e.to_string())
}

/// Runs `quadnav swarm ACTION`.
///
/// # Errors
/// The scene's, the family's or the output's error, naming the file, field or flag.
pub fn run(action: &Action, quiet: bool) -> Result<(), CliError> {
    match action {
        Action::Run(a) => {
            let scene = swarm::scene::load(&a.scene, &a.set)?;
            let prepared = swarm::prepare(scene)?;
            let options = if a.out.is_some() {
                FlightOptions::default()
            } else {
                FlightOptions::summary_only()
            };
            let flight = match &a.controller {
                Some(c) => prepared.fly_all(
                    c.parse().map_err(|e| CliError::Controller {
                        flag: "controller",
                        source: e,
                    })?,
                    &options,
                ),
                None => prepared.fly(&options),
            };
            if let Some(dir) = &a.out {
                // One run: the fleet's files and its report under one manifest.
                let claim = Claim::new(format!(
                    "swarm run {}{}{}",
                    a.scene,
                    a.controller
                        .as_ref()
                        .map_or(String::new(), |c| format!(" --controller {c}")),
                    if a.report { " --report" } else { "" }
                ))
                .overwrite(a.overwrite);
                let folder = take_folder(dir, &claim, quiet)?;
                write_fleet(dir, &prepared, &flight).map_err(err)?;
                if a.report {
                    report(&dir.join("report"), &prepared, &flight)?;
                }
                folder.finish()?;
            }
            if !quiet {
                let s = &flight.summary;
                println!(
                    "{}: {} vehicles, outcome {}, {} at their goals, time to complete {}, \
                     vehicle contacts {}, obstacle contacts {}, ground contacts {}, min \
                     separation {:.3} m, deadlocks {} ({} resolved, {} at the end)",
                    prepared.fleet.scene.name,
                    s.vehicles,
                    s.outcome.name(),
                    s.reached_goal,
                    s.time_to_complete_s
                        .map_or("-".to_string(), |t| format!("{t:.2} s")),
                    s.vehicle_contacts,
                    s.obstacle_contacts,
                    s.ground_contacts,
                    s.min_separation_m,
                    s.deadlocks,
                    s.deadlocks_resolved,
                    s.deadlocked_at_end
                );
            }
            Ok(())
        }
        Action::Generate(a) => {
            let family: SwarmFamily = a.family.parse().map_err(err)?;
            let params = Params::parse(family, &a.params).map_err(err)?;
            let scene = generate(&params, a.seed, &a.controller).map_err(err)?;
            let text = scene.to_toml()?;
            match &a.out {
                Some(p) => quadnav::output::write_atomic(p, text.as_bytes())?,
                None => print!("{text}"),
            }
            Ok(())
        }
        Action::Campaign(a) => {
            let def = SwarmDefinition::new(&a.family, &a.params, a.count, &a.controllers, a.seed)
                .and_then(|d| d.with_overrides(&a.set))
                .map_err(err)?;
            if let Some(bad) = a.scenes.iter().find(|&&i| i >= a.count) {
                return Err(CliError::Swarm(format!(
                    "--scenes {bad}: a scene index must be below --count {}",
                    a.count
                )));
            }
            let scenes: Vec<u64> = if a.scenes.is_empty() {
                (0..a.count).collect()
            } else {
                a.scenes.clone()
            };
            // Taken before flying, so a refused folder costs no flight.
            let claim = Claim::new("swarm campaign").overwrite(a.overwrite);
            let folder = take_folder(&a.out, &claim, quiet)?;
            let r = run_scenes(&def, &scenes, Some(&a.out)).map_err(err)?;
            folder.finish()?;
            if !quiet {
                for c in &r.summary.controllers {
                    println!(
                        "{}: {} scenes, no vehicle contact {:.1} % [{:.1}, {:.1}], no obstacle \
                         contact {:.1} %, all at goal {:.1} % [{:.1}, {:.1}], deadlocks {} \
                         ({} resolved, {} at the end), vehicle contacts {}, ground contacts {}, \
                         infeasible steps {}",
                        c.controller,
                        c.scenes,
                        100.0 * c.no_vehicle_contact.rate,
                        100.0 * c.no_vehicle_contact.ci95[0],
                        100.0 * c.no_vehicle_contact.ci95[1],
                        100.0 * c.no_obstacle_contact.rate,
                        100.0 * c.all_at_goal.rate,
                        100.0 * c.all_at_goal.ci95[0],
                        100.0 * c.all_at_goal.ci95[1],
                        c.deadlocks,
                        c.deadlocks_resolved.k,
                        c.deadlocked_at_end,
                        c.vehicle_contacts,
                        c.ground_contacts,
                        c.filter_infeasible_steps
                    );
                }
                eprintln!(
                    "{:.1} s, {:.0} vehicle-steps per s",
                    r.wall_s,
                    r.vehicle_steps as f64 / r.wall_s.max(1e-9)
                );
            }
            Ok(())
        }
    }
}
