//! `quadnav.campaign`: the core's seeded Monte Carlo campaigns (scenes in parallel on its
//! rayon pool, GIL released), the per-flight table as numpy columns.

use crate::errors::{value_error, QuadnavError};
use crate::scene::override_strings;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use quadnav::campaign::rows::{FlightRow, Flown, COLUMNS};
use quadnav::campaign::{run, run::read_rows, Definition, Request, RunOptions};
use std::path::PathBuf;

/// One column of the per-flight table.
enum Column {
    /// Unsigned integers (indices, seeds).
    U(Vec<u64>),
    /// Signed integers (counts; −1 where the scene could not be planned).
    I(Vec<i64>),
    /// Floats (NaN where absent: not finite, or not planned).
    F(Vec<f64>),
    /// Booleans (false where not planned).
    B(Vec<bool>),
    /// Text.
    S(Vec<String>),
}

/// The value of `flights.csv`'s column `name` in a row; `None` for an unknown column.
fn cell(row: &FlightRow, name: &str) -> Option<Column> {
    let f = row.flown.as_ref();
    let opt = |x: Option<f64>| x.unwrap_or(f64::NAN);
    let num = |get: fn(&Flown) -> f64| Column::F(vec![f.map_or(f64::NAN, get)]);
    Some(match name {
        "scene_index" => Column::U(vec![row.scene_index]),
        "family" => Column::S(vec![row.family.clone()]),
        "scene" => Column::S(vec![row.scene.clone()]),
        "scene_seed" => Column::U(vec![row.scene_seed]),
        "planner_seed" => Column::U(vec![row.planner_seed]),
        "redraws" => Column::U(vec![u64::from(row.redraws)]),
        "controller" => Column::S(vec![row.controller.clone()]),
        "sweep" => Column::S(vec![row.sweep.clone()]),
        "outcome" => Column::S(vec![row.outcome.clone()]),
        "contacts" => Column::I(vec![f.map_or(-1, |x| x.contacts as i64)]),
        "contact_time_s" => num(|x| x.contact_time_s),
        "contact_obstacles" => Column::S(vec![
            f.map_or(String::new(), |x| x.contact_obstacles.clone())
        ]),
        "ground_contacts" => Column::I(vec![f.map_or(-1, |x| x.ground_contacts as i64)]),
        "min_eta_min_m" => Column::F(vec![f.map_or(f64::NAN, |x| opt(x.min_eta_min_m))]),
        "reached_goal" => Column::B(vec![f.is_some_and(|x| x.reached_goal)]),
        "time_to_goal_s" => Column::F(vec![f.map_or(f64::NAN, |x| opt(x.time_to_goal_s))]),
        "final_goal_distance_m" => num(|x| x.final_goal_distance_m),
        "rms_tracking_error_m" => num(|x| x.rms_tracking_error_m),
        "max_tracking_error_m" => num(|x| x.max_tracking_error_m),
        "peak_repulsive_force_n" => num(|x| x.peak_repulsive_force_n),
        "peak_thrust_n" => num(|x| x.peak_thrust_n),
        "control_effort" => num(|x| x.control_effort),
        "d_s_m" => Column::F(vec![f.map_or(f64::NAN, |x| opt(x.d_s_m))]),
        "min_cbf_h" => Column::F(vec![f.map_or(f64::NAN, |x| opt(x.min_cbf_h))]),
        "time_outside_tube_s" => num(|x| x.time_outside_tube_s),
        "path_length_m" => num(|x| x.path_length_m),
        "flight_time_s" => num(|x| x.flight_time_s),
        "filter_active_s" => num(|x| x.filter_active_s),
        "filter_infeasible_steps" => {
            Column::I(vec![f.map_or(-1, |x| x.filter_infeasible_steps as i64)])
        }
        "filter_fallback_steps" => {
            Column::I(vec![f.map_or(-1, |x| x.filter_fallback_steps as i64)])
        }
        "replans" => Column::I(vec![f.map_or(-1, |x| x.replans as i64)]),
        _ => return None,
    })
}

impl Column {
    fn append(&mut self, other: Column) {
        match (self, other) {
            (Column::U(a), Column::U(b)) => a.extend(b),
            (Column::I(a), Column::I(b)) => a.extend(b),
            (Column::F(a), Column::F(b)) => a.extend(b),
            (Column::B(a), Column::B(b)) => a.extend(b),
            (Column::S(a), Column::S(b)) => a.extend(b),
            _ => unreachable!("a column keeps its type"),
        }
    }

    fn into_py<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self {
            Column::U(v) => PyArray1::from_vec(py, v).into_any(),
            Column::I(v) => PyArray1::from_vec(py, v).into_any(),
            Column::F(v) => PyArray1::from_vec(py, v).into_any(),
            Column::B(v) => PyArray1::from_vec(py, v).into_any(),
            Column::S(v) => PyList::new(py, v)?.into_any(),
        })
    }
}

/// The columns of `flights.csv`, in order.
#[pyfunction]
pub fn campaign_columns() -> Vec<&'static str> {
    COLUMNS.to_vec()
}

/// Runs a campaign into `out` (as `quadnav campaign ... --out OUT`) and returns
/// `(table, campaign_json, wall_s, flights_run, jobs)`: the table as `{column: array}` (text
/// columns as lists), `campaign.json`'s text.
#[pyfunction]
#[pyo3(signature = (out, family, scenes, count, controllers, seed, set, sweep, jobs))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn run_campaign<'py>(
    py: Python<'py>,
    out: PathBuf,
    family: Option<String>,
    scenes: Option<String>,
    count: Option<u64>,
    controllers: Vec<String>,
    seed: u64,
    set: Option<&Bound<'py, PyAny>>,
    sweep: Option<&Bound<'py, PyDict>>,
    jobs: Option<usize>,
) -> PyResult<(Bound<'py, PyDict>, String, f64, u64, usize)> {
    let mut sweeps = Vec::new();
    if let Some(sw) = sweep {
        for (k, v) in sw.iter() {
            let key: String = k.extract()?;
            let mut literal = Vec::new();
            for x in v.try_iter()? {
                let one = PyDict::new(py);
                one.set_item(&key, x?)?;
                let s = override_strings(Some(one.as_any()))?;
                literal.push(
                    s[0].split_once('=')
                        .map_or(String::new(), |(_, v)| v.to_string()),
                );
            }
            sweeps.push(format!("{key}={}", literal.join(",")));
        }
    }
    if jobs == Some(0) {
        return Err(value_error("--jobs: must be at least 1"));
    }
    let request = Request {
        family,
        scenes,
        count,
        controllers,
        seed,
        set: override_strings(set)?,
        sweep: sweeps,
    };
    let def = Definition::from_request(&request).map_err(value_error)?;
    let opts = RunOptions {
        out: out.clone(),
        jobs,
        shard: None,
        quiet: true,
        keep_logs: false,
    };
    let (report, rows) = py
        .detach(|| {
            let r = run(&def, &opts)?;
            let rows = read_rows(&r.dir.join("flights.csv"))?;
            Ok::<_, quadnav::campaign::CampaignError>((r, rows))
        })
        .map_err(|e| QuadnavError::new_err(e.to_string()))?;
    let json = std::fs::read_to_string(report.dir.join("campaign.json"))
        .map_err(|e| QuadnavError::new_err(format!("{}: {e}", report.dir.display())))?;
    let table = PyDict::new(py);
    for name in COLUMNS {
        let mut col: Option<Column> = None;
        for r in &rows {
            let Some(c) = cell(r, name) else { break };
            match &mut col {
                None => col = Some(c),
                Some(acc) => acc.append(c),
            }
        }
        let col = match col {
            Some(c) => c,
            None if rows.is_empty() => Column::F(Vec::new()),
            None => continue,
        };
        table.set_item(name, col.into_py(py)?)?;
    }
    Ok((table, json, report.wall_s, report.flights_run, report.jobs))
}
