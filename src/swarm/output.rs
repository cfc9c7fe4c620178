//! A multi-vehicle results folder: what `quadnav swarm run` writes.
//!
//! - `scene.toml` — the scene as flown ([`super::FleetScene::to_toml`]);
//! - `fleet.json` — the fleet's figures ([`crate::sim::FleetSummary`]) with the vehicles'
//!   names;
//! - `pairs.csv` — one row per pair of vehicles that touched: the two names, contact episodes,
//!   contact time, first contact, smallest distance between the bodies;
//! - `vehicles/NAME.csv` and `vehicles/NAME.json` — each vehicle's per-step log (the columns
//!   of a single flight's CSV) and summary (a single flight's `summary.json`);
//! - `fleet.mcap` (with the `record` feature) — the flight recording with every vehicle (one
//!   set of topics per vehicle, named after it; `quadnav replay` and Foxglove read it).
//!
//! Every file is written atomically (complete or absent). A folder that holds anything but a
//! previous multi-vehicle result is refused, so no file quadnav did not write is replaced.

use super::PreparedFleet;
use crate::output::folder::{self, RunFolder};
use crate::output::{log_csv, to_json, write_atomic, OutputError};
use crate::sim::FleetFlight;
use std::path::Path;

/// Why a results folder could not be written.
#[derive(Debug, thiserror::Error)]
pub enum FleetOutputError {
    /// The results folder was refused (it holds files quadnav did not write, another run's
    /// results, or is in use: [`crate::output::folder`]).
    #[error("{0}")]
    Refused(String),
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] OutputError),
    /// The scene has no TOML form.
    #[error("{0}")]
    Scene(#[from] crate::scene::SceneError),
}

/// Writes the folder `dir` (see the module documentation). `dir` is a results folder
/// ([`crate::output::folder`]): when no [`RunFolder`] of this process holds it, this call takes
/// it for one run (`swarm run SCENE`), writes and finishes it with its `manifest.json`; a
/// folder holding files quadnav did not write, or another run's results, is refused. To add
/// a report as part of the same run, hold a [`RunFolder`] around both.
///
/// # Errors
/// [`FleetOutputError::Refused`] for a refused folder; a write error naming the file.
pub fn write_fleet(
    dir: &Path,
    prepared: &PreparedFleet,
    flight: &FleetFlight,
) -> Result<(), FleetOutputError> {
    if folder::held(dir) {
        return write_fleet_files(dir, prepared, flight);
    }
    let refused = |e: folder::FolderError| FleetOutputError::Refused(e.to_string());
    let claim = folder::Claim::new(format!("swarm run {}", prepared.fleet.scene.name));
    let run = RunFolder::acquire(dir, &claim).map_err(refused)?;
    write_fleet_files(dir, prepared, flight)?;
    run.finish().map_err(refused)?;
    Ok(())
}

/// The files of [`write_fleet`], written into `dir` as it is.
fn write_fleet_files(
    dir: &Path,
    prepared: &PreparedFleet,
    flight: &FleetFlight,
) -> Result<(), FleetOutputError> {
    let names: Vec<&str> = prepared
        .fleet
        .vehicles
        .iter()
        .map(|v| v.name.as_str())
        .collect();
    write_atomic(
        &dir.join("scene.toml"),
        prepared.fleet.to_toml()?.as_bytes(),
    )?;
    let json = serde_json::json!({
        "scene": prepared.fleet.scene.name,
        "vehicles": names,
        "controllers": prepared.fleet.vehicles.iter().map(|v| v.controller.to_string()).collect::<Vec<_>>(),
        "summary": flight.summary,
    });
    let mut pairs = String::from(
        "vehicle_a,vehicle_b,contacts,contact_time_s,first_contact_s,min_distance_m\n",
    );
    for p in &flight.summary.pair_contacts {
        pairs.push_str(&format!(
            "{},{},{},{},{},{}\n",
            names[p.a],
            names[p.b],
            p.contacts,
            p.contact_time_s,
            p.first_contact_s,
            p.min_distance_m
        ));
    }
    write_atomic(&dir.join("pairs.csv"), pairs.as_bytes())?;
    for (name, f) in names.iter().zip(&flight.flights) {
        let v = dir.join("vehicles");
        write_atomic(&v.join(format!("{name}.csv")), log_csv(&f.log).as_bytes())?;
        write_atomic(
            &v.join(format!("{name}.json")),
            to_json(&f.summary).as_bytes(),
        )?;
    }
    #[cfg(feature = "record")]
    {
        let vehicles: Vec<crate::record::VehicleRecord<'_>> = names
            .iter()
            .zip(&flight.flights)
            .zip(&prepared.fleet.vehicles)
            .map(|((name, f), v)| crate::record::VehicleRecord {
                name,
                log: &f.log,
                summary: Some(&f.summary),
                body_size: v.vehicle.body_size,
                color: crate::record::controller_color(name),
                sensed: &f.sensed,
            })
            .collect();
        let first = &prepared.fleet.vehicles[0];
        let scene = crate::record::SceneRecord {
            name: &prepared.fleet.scene.name,
            world: &prepared.fleet.scene.world,
            path: &[],
            start: first.start,
            goal: first.goal,
        };
        let bytes =
            crate::record::record(&scene, &vehicles, &crate::record::RecordOptions::default())
                .map_err(|e| OutputError {
                    path: dir.join("fleet.mcap"),
                    source: std::io::Error::other(e.to_string()),
                })?;
        write_atomic(&dir.join("fleet.mcap"), &bytes)?;
    }
    // Last: its presence says the folder is complete.
    write_atomic(&dir.join("fleet.json"), to_json(&json).as_bytes())?;
    Ok(())
}
