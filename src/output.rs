//! Files quadnav writes (the output contract, documented in the README). Every file is written
//! to a temporary name in the same folder and renamed into place, so an interrupted run never
//! leaves a half-written file under the final name.

use crate::experiment::Prepared;
use crate::sim::{Flight, LogRow, Summary};
use serde::Serialize;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

pub mod folder;

/// Header of `<controller>.csv`: the contract columns first, then extra columns.
pub const CSV_HEADER: &str = "t,ref_x,ref_y,ref_z,x,y,z,vx,vy,vz,roll,pitch,yaw,thrust,tau_x,tau_y,tau_z,fr_x,fr_y,fr_z,eta_min,tracking_error,cbf_h,wx,wy,wz,fe_x,fe_y,fe_z,ground_clearance,cbf_active,cbf_slack,cbf_fallback,cbf_min_barrier";

/// Why an output could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {path}: {source}")]
pub struct OutputError {
    /// The file or folder.
    pub path: PathBuf,
    /// The I/O error.
    pub source: std::io::Error,
}

/// Writes `bytes` to `path` atomically (temporary file `.NAME.tmp-PID` in the same folder, then
/// rename). On any error the temporary file is removed, so a full disk or a file-size limit
/// leaves nothing behind but the error. Inside a folder held by a [`folder::RunFolder`] the
/// file is also recorded in that run's journal and manifest.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let err = |source| OutputError {
        path: path.to_path_buf(),
        source,
    };
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(err)?;
        }
    }
    folder::record(path, bytes).map_err(err)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = TempFile(path.with_file_name(format!(".{name}.tmp-{}", std::process::id())));
    let mut f = std::fs::File::create(&tmp.0).map_err(err)?;
    f.write_all(bytes).map_err(err)?;
    f.sync_all().map_err(err)?;
    drop(f);
    std::fs::rename(&tmp.0, path).map_err(err)?;
    std::mem::forget(tmp);
    Ok(())
}

/// A temporary file removed when dropped (on every error path of [`write_atomic`]).
struct TempFile(PathBuf);

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// The log as CSV text with [`CSV_HEADER`]. Numbers use Rust's shortest round-trip format, so
/// the same flight gives byte-identical text.
pub fn log_csv(log: &[LogRow]) -> String {
    let mut s = String::with_capacity(64 + log.len() * 360);
    s.push_str(CSV_HEADER);
    s.push('\n');
    for r in log {
        let v = [
            r.t,
            r.reference.x,
            r.reference.y,
            r.reference.z,
            r.position.x,
            r.position.y,
            r.position.z,
            r.velocity.x,
            r.velocity.y,
            r.velocity.z,
            r.rpy.x,
            r.rpy.y,
            r.rpy.z,
            r.thrust,
            r.torque.x,
            r.torque.y,
            r.torque.z,
            r.repulsive_force.x,
            r.repulsive_force.y,
            r.repulsive_force.z,
            r.eta_min,
            r.tracking_error,
            r.cbf_h,
            r.omega.x,
            r.omega.y,
            r.omega.z,
            r.external_force.x,
            r.external_force.y,
            r.external_force.z,
            r.ground_clearance,
            f64::from(u8::from(r.cbf_active)),
            r.cbf_slack,
            f64::from(u8::from(r.cbf_fallback)),
            r.cbf_min_barrier,
        ];
        for (i, x) in v.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            let _ = write!(s, "{x}");
        }
        s.push('\n');
    }
    s
}

/// What `plan.json` holds: the plan, the reference and the safety checks of a scene.
#[derive(Serialize)]
struct PlanFile<'a> {
    scene: &'a str,
    seed: u64,
    success: bool,
    iterations: usize,
    vertices: usize,
    time_s: f64,
    length_m: f64,
    raw_length_m: f64,
    duration_s: f64,
    speed_mps: f64,
    d_s_m: f64,
    safety_conditions: &'a crate::safety::SafetyConditions,
    path: Vec<[f64; 3]>,
}

/// Writes a comparison of one scene under `dir/<scene>/`: `<controller>.csv` per flight,
/// `summary.json`, `plan.json` and the effective `scene.toml` ([`crate::scene::Scene::to_toml`]:
/// every field written out, so the scene flies again from it however it was built). Returns
/// the folder.
pub fn write_comparison(
    dir: &Path,
    prepared: &Prepared,
    flights: &[Flight],
) -> Result<PathBuf, OutputError> {
    let scene_dir = dir.join(&prepared.scene.name);
    for f in flights {
        let path = scene_dir.join(format!("{}.csv", f.summary.controller));
        write_atomic(&path, log_csv(&f.log).as_bytes())?;
    }
    let summaries: Vec<&Summary> = flights.iter().map(|f| &f.summary).collect();
    write_atomic(
        &scene_dir.join("summary.json"),
        to_json(&summaries).as_bytes(),
    )?;
    let p = &prepared.plan;
    let plan = PlanFile {
        scene: &prepared.scene.name,
        seed: p.seed,
        success: true,
        iterations: p.iterations,
        vertices: p.vertices,
        time_s: p.time_s,
        length_m: p.length_m,
        raw_length_m: crate::planning::shortcut::path_length(&p.raw_path),
        duration_s: prepared.reference.duration(),
        speed_mps: prepared.reference.speed(),
        d_s_m: prepared.d_s,
        safety_conditions: &prepared.safety,
        path: p.path.iter().map(|v| v.to_array()).collect(),
    };
    write_atomic(&scene_dir.join("plan.json"), to_json(&plan).as_bytes())?;
    // Every field written out: a scene built in code can be flown again from its folder.
    let scene_text = prepared.scene.to_toml().map_err(|e| OutputError {
        path: scene_dir.join("scene.toml"),
        source: std::io::Error::new(std::io::ErrorKind::InvalidData, e.to_string()),
    })?;
    write_atomic(&scene_dir.join("scene.toml"), scene_text.as_bytes())?;
    Ok(scene_dir)
}

/// Pretty JSON with a trailing newline; non-finite numbers become `null`.
pub fn to_json<T: Serialize + ?Sized>(v: &T) -> String {
    let mut s = serde_json::to_string_pretty(v).unwrap_or_else(|_| "null".into());
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_no_temporary_file() {
        // GIVEN a target that cannot be replaced by a file (a folder with a file inside)
        let d = std::env::temp_dir().join(format!("quadnav-atomic-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("vrf.csv")).unwrap();
        std::fs::write(d.join("vrf.csv/inside"), b"x").unwrap();
        // WHEN writing it THEN the rename fails, the error names the file, and no temp is left
        let e = write_atomic(&d.join("vrf.csv"), b"data").unwrap_err();
        assert_eq!(e.path, d.join("vrf.csv"));
        let left: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(left, vec!["vrf.csv".to_string()]);
        std::fs::remove_dir_all(&d).unwrap();
    }
}
