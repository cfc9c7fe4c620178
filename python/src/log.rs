//! The flight log as columns: one `Vec<f64>` per CSV column, named and ordered by the core's
//! [`quadnav::output::CSV_HEADER`], so the Python log has exactly the CSV's columns.

use quadnav::output::CSV_HEADER;
use quadnav::sim::LogRow;

/// Reads one column's value from a row.
type Getter = fn(&LogRow) -> f64;

/// The value of the CSV column `name` in a row (the mapping of `output::log_csv`).
fn getter(name: &str) -> Option<Getter> {
    Some(match name {
        "t" => |r| r.t,
        "ref_x" => |r| r.reference.x,
        "ref_y" => |r| r.reference.y,
        "ref_z" => |r| r.reference.z,
        "x" => |r| r.position.x,
        "y" => |r| r.position.y,
        "z" => |r| r.position.z,
        "vx" => |r| r.velocity.x,
        "vy" => |r| r.velocity.y,
        "vz" => |r| r.velocity.z,
        "roll" => |r| r.rpy.x,
        "pitch" => |r| r.rpy.y,
        "yaw" => |r| r.rpy.z,
        "thrust" => |r| r.thrust,
        "tau_x" => |r| r.torque.x,
        "tau_y" => |r| r.torque.y,
        "tau_z" => |r| r.torque.z,
        "fr_x" => |r| r.repulsive_force.x,
        "fr_y" => |r| r.repulsive_force.y,
        "fr_z" => |r| r.repulsive_force.z,
        "eta_min" => |r| r.eta_min,
        "tracking_error" => |r| r.tracking_error,
        "cbf_h" => |r| r.cbf_h,
        "wx" => |r| r.omega.x,
        "wy" => |r| r.omega.y,
        "wz" => |r| r.omega.z,
        "fe_x" => |r| r.external_force.x,
        "fe_y" => |r| r.external_force.y,
        "fe_z" => |r| r.external_force.z,
        "ground_clearance" => |r| r.ground_clearance,
        "cbf_active" => |r| f64::from(u8::from(r.cbf_active)),
        "cbf_slack" => |r| r.cbf_slack,
        "cbf_fallback" => |r| f64::from(u8::from(r.cbf_fallback)),
        "cbf_min_barrier" => |r| r.cbf_min_barrier,
        _ => return None,
    })
}

/// The CSV's column names, in order.
pub fn column_names() -> Vec<&'static str> {
    CSV_HEADER.split(',').collect()
}

/// The log as `(name, values)` columns in CSV order. Columns the bindings do not know (a newer
/// core) are skipped rather than guessed; the tests compare every column with the CSV.
pub fn columns(log: &[LogRow]) -> Vec<(&'static str, Vec<f64>)> {
    column_names()
        .into_iter()
        .filter_map(|name| {
            let get = getter(name)?;
            Some((name, log.iter().map(get).collect()))
        })
        .collect()
}
