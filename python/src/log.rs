//! The flight log as columns: one `Vec<f64>` per CSV column, named and ordered by the core's
//! [`LogRow::COLUMNS`] (the columns of [`quadnav::output::CSV_HEADER`]), so the Python log has
//! exactly the CSV's columns.

use quadnav::sim::LogRow;

/// The CSV's column names, in order.
pub fn column_names() -> Vec<&'static str> {
    LogRow::COLUMNS.to_vec()
}

/// The log as `(name, values)` columns in CSV order, in one pass over the rows.
pub fn columns(log: &[LogRow]) -> Vec<(&'static str, Vec<f64>)> {
    let mut cols: Vec<Vec<f64>> = LogRow::COLUMNS
        .iter()
        .map(|_| Vec::with_capacity(log.len()))
        .collect();
    for r in log {
        for (col, v) in cols.iter_mut().zip(r.values()) {
            col.push(v);
        }
    }
    LogRow::COLUMNS.into_iter().zip(cols).collect()
}
