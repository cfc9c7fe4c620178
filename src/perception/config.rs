//! The sensor models' settings in `[sensing]`: which model (`model`), the depth camera
//! (`[sensing.depth]`), the LiDAR (`[sensing.lidar]`) and the local map (`[sensing.map]`).
//!
//! A device section may name a `preset`; the fields it leaves out take the preset's values,
//! the fields it gives override them (the preset's figures and sources are in
//! docs/SENSORS.md). Ranges are checked by the scene's `[sensing]` validation.

use serde::{Deserialize, Serialize};

/// What the controllers, the filter and the replanner see of the obstacles (`[sensing] model`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorModel {
    /// Every obstacle within `sim.sensing_range_m`, exactly (or as `[sensing]`'s latency and
    /// noise make it): the thesis's assumption. Default.
    #[default]
    Oracle,
    /// A pinhole depth camera (`[sensing.depth]`), through the local map.
    Depth,
    /// A LiDAR (`[sensing.lidar]`), through the local map.
    Lidar,
}

impl SensorModel {
    /// The name in scene files.
    pub fn name(self) -> &'static str {
        match self {
            SensorModel::Oracle => "oracle",
            SensorModel::Depth => "depth",
            SensorModel::Lidar => "lidar",
        }
    }
}

/// Where a sensor sits on the body: position (m, body frame) and roll, pitch, yaw (deg,
/// `R = Rz Ry Rx`, body → sensor axes; the sensor looks along its own x).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mount {
    /// Position on the body (m, body frame).
    pub position: [f64; 3],
    /// Roll, pitch, yaw (deg).
    pub rpy_deg: [f64; 3],
}

impl Default for Mount {
    fn default() -> Self {
        Mount {
            position: [0.0; 3],
            rpy_deg: [0.0; 3],
        }
    }
}

/// A depth camera's fields as a file gives them (each may be left out).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DepthSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    preset: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    width: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    height: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    hfov_deg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    vfov_deg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    min_range_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_range_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rate_hz: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mount: Option<Mount>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    noise_at_1m_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    dropout: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    face_motion: Option<bool>,
}

/// `[sensing.depth]`: a pinhole depth camera. Its rays leave the mount through the centres
/// of a `width × height` image spanning `hfov_deg × vfov_deg`; each returns the range to the
/// first surface (obstacle or ground) between `min_range_m` and `max_range_m` with a Gaussian
/// error of σ = `noise_at_1m_m · r²` (stereo depth error grows with the square of range), or
/// nothing with probability `dropout`. A frame is taken every `1 / rate_hz` s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "DepthSpec", into = "DepthSpec")]
#[non_exhaustive]
pub struct DepthConfig {
    /// The preset the other fields started from (`realsense_d435`), if any.
    pub preset: Option<String>,
    /// Image width (pixels, rays per row). Default 64.
    pub width: usize,
    /// Image height (pixels). Default 48.
    pub height: usize,
    /// Horizontal field of view (deg). Default 87.
    pub hfov_deg: f64,
    /// Vertical field of view (deg). Default 58.
    pub vfov_deg: f64,
    /// Shortest range measured (m). Default 0.3.
    pub min_range_m: f64,
    /// Longest range measured (m). Default 10.
    pub max_range_m: f64,
    /// Frames per second (Hz). Default 30.
    pub rate_hz: f64,
    /// Pose on the body. Default: the body centre, looking along body x.
    pub mount: Mount,
    /// σ of the range error at 1 m (m); σ(r) = this · r². Default 0.005 (2 cm at 2 m, 1 %).
    pub noise_at_1m_m: f64,
    /// Probability that a pixel returns nothing. Default 0.
    pub dropout: f64,
    /// Whether the vehicle yaws to face the direction its reference moves in (a forward
    /// camera sees where it flies), at most 1.5 rad/s. Default true.
    pub face_motion: bool,
}

/// The depth camera presets: name and values.
pub fn depth_preset(name: &str) -> Option<DepthConfig> {
    match name {
        // Intel RealSense D435 depth stream: 87° × 58° FOV, 0.3–10 m (docs/SENSORS.md),
        // decimated to 64 × 48 at 30 fps.
        "realsense_d435" => Some(DepthConfig {
            preset: Some(name.to_string()),
            ..DepthConfig::base()
        }),
        _ => None,
    }
}

/// Depth camera presets quadnav knows.
pub const DEPTH_PRESETS: [&str; 1] = ["realsense_d435"];

impl DepthConfig {
    fn base() -> DepthConfig {
        DepthConfig {
            preset: None,
            width: 64,
            height: 48,
            hfov_deg: 87.0,
            vfov_deg: 58.0,
            min_range_m: 0.3,
            max_range_m: 10.0,
            rate_hz: 30.0,
            mount: Mount::default(),
            noise_at_1m_m: 0.005,
            dropout: 0.0,
            face_motion: true,
        }
    }
}

impl Default for DepthConfig {
    fn default() -> Self {
        DepthConfig::base()
    }
}

impl TryFrom<DepthSpec> for DepthConfig {
    type Error = String;
    fn try_from(s: DepthSpec) -> Result<Self, String> {
        let b = match &s.preset {
            None => DepthConfig::base(),
            Some(p) => depth_preset(p).ok_or_else(|| {
                format!(
                    "`{p}` is not a depth camera preset (allowed: {})",
                    DEPTH_PRESETS.join(", ")
                )
            })?,
        };
        Ok(DepthConfig {
            preset: s.preset,
            width: s.width.unwrap_or(b.width),
            height: s.height.unwrap_or(b.height),
            hfov_deg: s.hfov_deg.unwrap_or(b.hfov_deg),
            vfov_deg: s.vfov_deg.unwrap_or(b.vfov_deg),
            min_range_m: s.min_range_m.unwrap_or(b.min_range_m),
            max_range_m: s.max_range_m.unwrap_or(b.max_range_m),
            rate_hz: s.rate_hz.unwrap_or(b.rate_hz),
            mount: s.mount.unwrap_or(b.mount),
            noise_at_1m_m: s.noise_at_1m_m.unwrap_or(b.noise_at_1m_m),
            dropout: s.dropout.unwrap_or(b.dropout),
            face_motion: s.face_motion.unwrap_or(b.face_motion),
        })
    }
}

impl From<DepthConfig> for DepthSpec {
    fn from(c: DepthConfig) -> Self {
        DepthSpec {
            preset: c.preset,
            width: Some(c.width),
            height: Some(c.height),
            hfov_deg: Some(c.hfov_deg),
            vfov_deg: Some(c.vfov_deg),
            min_range_m: Some(c.min_range_m),
            max_range_m: Some(c.max_range_m),
            rate_hz: Some(c.rate_hz),
            mount: Some(c.mount),
            noise_at_1m_m: Some(c.noise_at_1m_m),
            dropout: Some(c.dropout),
            face_motion: Some(c.face_motion),
        }
    }
}

/// A LiDAR's fields as a file gives them (each may be left out).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LidarSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    preset: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    beams: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    columns: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    min_elevation_deg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_elevation_deg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    hfov_deg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    min_range_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_range_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rate_hz: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mount: Option<Mount>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    noise_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    dropout: Option<f64>,
}

/// `[sensing.lidar]`: a scanning LiDAR: `beams` rows evenly spaced in elevation from
/// `min_elevation_deg` to `max_elevation_deg`, `columns` evenly spaced in azimuth over
/// `hfov_deg` (360: all around), each ray's range with a Gaussian error of σ = `noise_m`, or
/// nothing with probability `dropout`. A sweep is taken every `1 / rate_hz` s, all its rays
/// at one instant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "LidarSpec", into = "LidarSpec")]
#[non_exhaustive]
pub struct LidarConfig {
    /// The preset the other fields started from (`vlp16`, `os1_32`, `mid360`), if any.
    pub preset: Option<String>,
    /// Beams (rows in elevation). Default 16.
    pub beams: usize,
    /// Columns in azimuth per sweep. Default 360.
    pub columns: usize,
    /// Lowest beam's elevation (deg). Default −15.
    pub min_elevation_deg: f64,
    /// Highest beam's elevation (deg). Default 15.
    pub max_elevation_deg: f64,
    /// Horizontal field of view (deg), centred on the mount's x. Default 360.
    pub hfov_deg: f64,
    /// Shortest range measured (m). Default 0.3.
    pub min_range_m: f64,
    /// Longest range measured (m). Default 100.
    pub max_range_m: f64,
    /// Sweeps per second (Hz). Default 10.
    pub rate_hz: f64,
    /// Pose on the body. Default: the body centre, level.
    pub mount: Mount,
    /// σ of the range error (m). Default 0.015.
    pub noise_m: f64,
    /// Probability that a ray returns nothing. Default 0.
    pub dropout: f64,
}

/// LiDAR presets quadnav knows.
pub const LIDAR_PRESETS: [&str; 3] = ["vlp16", "os1_32", "mid360"];

/// The LiDAR presets: name and values (figures and sources in docs/SENSORS.md).
pub fn lidar_preset(name: &str) -> Option<LidarConfig> {
    let b = LidarConfig::base();
    let preset = Some(name.to_string());
    Some(match name {
        // Velodyne VLP-16: 16 beams, ±15°, 360°, 100 m, ±3 cm, 10 Hz (1° columns here).
        "vlp16" => LidarConfig { preset, ..b },
        // Ouster OS1-32: 32 beams over 45° (±22.5°), 512 columns at 10 Hz.
        "os1_32" => LidarConfig {
            preset,
            beams: 32,
            columns: 512,
            min_elevation_deg: -22.5,
            max_elevation_deg: 22.5,
            max_range_m: 90.0,
            noise_m: 0.01,
            ..b
        },
        // Livox Mid-360: 360° × 59° (−7° to 52°), 0.1–40 m, 10 Hz; its non-repetitive
        // pattern is modelled as a 40 × 360 grid per sweep.
        "mid360" => LidarConfig {
            preset,
            beams: 40,
            columns: 360,
            min_elevation_deg: -7.0,
            max_elevation_deg: 52.0,
            min_range_m: 0.1,
            max_range_m: 40.0,
            noise_m: 0.02,
            ..b
        },
        _ => return None,
    })
}

impl LidarConfig {
    fn base() -> LidarConfig {
        LidarConfig {
            preset: None,
            beams: 16,
            columns: 360,
            min_elevation_deg: -15.0,
            max_elevation_deg: 15.0,
            hfov_deg: 360.0,
            min_range_m: 0.3,
            max_range_m: 100.0,
            rate_hz: 10.0,
            mount: Mount::default(),
            noise_m: 0.015,
            dropout: 0.0,
        }
    }
}

impl Default for LidarConfig {
    fn default() -> Self {
        LidarConfig::base()
    }
}

impl TryFrom<LidarSpec> for LidarConfig {
    type Error = String;
    fn try_from(s: LidarSpec) -> Result<Self, String> {
        let b = match &s.preset {
            None => LidarConfig::base(),
            Some(p) => lidar_preset(p).ok_or_else(|| {
                format!(
                    "`{p}` is not a LiDAR preset (allowed: {})",
                    LIDAR_PRESETS.join(", ")
                )
            })?,
        };
        Ok(LidarConfig {
            preset: s.preset,
            beams: s.beams.unwrap_or(b.beams),
            columns: s.columns.unwrap_or(b.columns),
            min_elevation_deg: s.min_elevation_deg.unwrap_or(b.min_elevation_deg),
            max_elevation_deg: s.max_elevation_deg.unwrap_or(b.max_elevation_deg),
            hfov_deg: s.hfov_deg.unwrap_or(b.hfov_deg),
            min_range_m: s.min_range_m.unwrap_or(b.min_range_m),
            max_range_m: s.max_range_m.unwrap_or(b.max_range_m),
            rate_hz: s.rate_hz.unwrap_or(b.rate_hz),
            mount: s.mount.unwrap_or(b.mount),
            noise_m: s.noise_m.unwrap_or(b.noise_m),
            dropout: s.dropout.unwrap_or(b.dropout),
        })
    }
}

impl From<LidarConfig> for LidarSpec {
    fn from(c: LidarConfig) -> Self {
        LidarSpec {
            preset: c.preset,
            beams: Some(c.beams),
            columns: Some(c.columns),
            min_elevation_deg: Some(c.min_elevation_deg),
            max_elevation_deg: Some(c.max_elevation_deg),
            hfov_deg: Some(c.hfov_deg),
            min_range_m: Some(c.min_range_m),
            max_range_m: Some(c.max_range_m),
            rate_hz: Some(c.rate_hz),
            mount: Some(c.mount),
            noise_m: Some(c.noise_m),
            dropout: Some(c.dropout),
        }
    }
}

/// `[sensing.map]`: the local map the sensed points go into (`crate::perception::map`), and
/// the visibility bound.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[non_exhaustive]
pub struct MapConfig {
    /// Edge of a map voxel (m): one point is kept per voxel, the latest. Default 0.1.
    pub voxel_m: f64,
    /// How long a point is kept after it was last seen (s), unless a later ray passes through
    /// it. Default 3.
    pub memory_s: f64,
    /// Smallest angle (deg) between the directions to two points that both get a barrier
    /// row (the nearest point in each direction). Default 20.
    pub row_separation_deg: f64,
    /// Whether space not yet seen counts as an obstacle: the frontier of the observed free
    /// space along the horizontal motion gets a barrier row, so that the vehicle can always
    /// stop short of what it has not seen. Default true.
    pub visibility_bound: bool,
    /// Half-angle (deg) of the cone about the motion in which rays measure the observed free
    /// distance. Default 10.
    pub visibility_cone_deg: f64,
    /// Speed (m/s) below which the visibility row is not applied (the motion's direction is
    /// not defined at rest). Default 0.1.
    pub visibility_min_speed_mps: f64,
    /// Bound v̄ (m/s) on the speed of what the sensor sees move. The points not yet at rest
    /// (`settle_s`) are clustered and tracked (`crate::perception::tracks`): once its track is
    /// confirmed a point moves at the track's velocity (held to v̄) plus
    /// `track_speed_error_mps` towards the vehicle; until then it may approach at v̄ — its
    /// distance less v̄ times its age, its barrier row closing at v̄ (docs/SAFETY.md §2.2,
    /// "Moving obstacles"). 0 turns tracking off and treats every point as at rest, which
    /// moving obstacles break (a ball coming head-on at 1 m/s hits a LiDAR-sensed vehicle).
    /// Default 0 for now: with a forward camera, tracks of surfaces seen anew are not yet
    /// reliable (README "Sensors", "Moving obstacles"); 1.5 is a person walking briskly.
    pub obstacle_speed_mps: f64,
    /// Time (s) a voxel must have held a point, observed there from its first to its latest
    /// sighting, before the point counts as at rest: a surface moving into space the map had
    /// no point in is seen in new voxels, so it is not at rest. Default 0.5.
    pub settle_s: f64,
    /// Error bound (m/s) of a tracked cluster's velocity (docs/SAFETY.md §2.2): a point of a
    /// confirmed track moves at the track's velocity plus this towards the vehicle. Default
    /// 0.3.
    pub track_speed_error_mps: f64,
}

impl Default for MapConfig {
    fn default() -> Self {
        MapConfig {
            voxel_m: 0.1,
            memory_s: 3.0,
            row_separation_deg: 20.0,
            visibility_bound: true,
            visibility_cone_deg: 10.0,
            visibility_min_speed_mps: 0.1,
            obstacle_speed_mps: 0.0,
            settle_s: 0.5,
            track_speed_error_mps: 0.3,
        }
    }
}

/// Most rays of one depth frame or LiDAR sweep.
pub const RAYS_MAX: usize = 1_000_000;

/// Checks the point sensors' fields of `[sensing]` (`depth`, `lidar`, `map`), reporting each
/// problem as `(field, message)` (the scene's `[sensing]` validation calls it).
pub fn check(
    d: &DepthConfig,
    l: &LidarConfig,
    m: &MapConfig,
    push: &mut dyn FnMut(String, String),
) {
    let mut range = |field: &str, v: f64, lo: f64, hi: f64, open_lo: bool| {
        let ok = v.is_finite() && v <= hi && if open_lo { v > lo } else { v >= lo };
        if !ok {
            let lo_s = if open_lo {
                format!("> {lo}")
            } else {
                format!(">= {lo}")
            };
            push(
                format!("sensing.{field}"),
                format!("must be {lo_s} and <= {hi}, got {v}"),
            );
        }
    };
    range("depth.hfov_deg", d.hfov_deg, 0.0, 170.0, true);
    range("depth.vfov_deg", d.vfov_deg, 0.0, 170.0, true);
    range("depth.min_range_m", d.min_range_m, 0.0, 1e3, false);
    range(
        "depth.max_range_m",
        d.max_range_m,
        d.min_range_m.max(0.0),
        1e3,
        true,
    );
    range("depth.rate_hz", d.rate_hz, 0.0, 1e3, true);
    range("depth.noise_at_1m_m", d.noise_at_1m_m, 0.0, 1.0, false);
    range("depth.dropout", d.dropout, 0.0, 1.0, false);
    mount_check("depth", &d.mount, &mut range);
    range(
        "lidar.min_elevation_deg",
        l.min_elevation_deg,
        -90.0,
        90.0,
        false,
    );
    range(
        "lidar.max_elevation_deg",
        l.max_elevation_deg,
        l.min_elevation_deg.max(-90.0),
        90.0,
        false,
    );
    range("lidar.hfov_deg", l.hfov_deg, 0.0, 360.0, true);
    range("lidar.min_range_m", l.min_range_m, 0.0, 1e3, false);
    range(
        "lidar.max_range_m",
        l.max_range_m,
        l.min_range_m.max(0.0),
        1e3,
        true,
    );
    range("lidar.rate_hz", l.rate_hz, 0.0, 1e3, true);
    range("lidar.noise_m", l.noise_m, 0.0, 10.0, false);
    range("lidar.dropout", l.dropout, 0.0, 1.0, false);
    mount_check("lidar", &l.mount, &mut range);
    range("map.voxel_m", m.voxel_m, 0.005, 10.0, false);
    range("map.memory_s", m.memory_s, 0.0, 1e4, true);
    range(
        "map.obstacle_speed_mps",
        m.obstacle_speed_mps,
        0.0,
        50.0,
        false,
    );
    range("map.settle_s", m.settle_s, 0.0, 1e4, false);
    range(
        "map.track_speed_error_mps",
        m.track_speed_error_mps,
        0.0,
        50.0,
        false,
    );
    range(
        "map.row_separation_deg",
        m.row_separation_deg,
        0.0,
        180.0,
        false,
    );
    range(
        "map.visibility_cone_deg",
        m.visibility_cone_deg,
        0.0,
        90.0,
        true,
    );
    range(
        "map.visibility_min_speed_mps",
        m.visibility_min_speed_mps,
        0.0,
        100.0,
        true,
    );
    for (field, w, h) in [("depth", d.width, d.height), ("lidar", l.columns, l.beams)] {
        let names = if field == "depth" {
            ("width", "height")
        } else {
            ("columns", "beams")
        };
        if w == 0 || h == 0 || w.saturating_mul(h) > RAYS_MAX {
            push(
                format!("sensing.{field}.{}", names.0),
                format!(
                    "{} × {} = {} rays: each must be at least 1 and together at most {RAYS_MAX}",
                    names.0,
                    names.1,
                    w.saturating_mul(h)
                ),
            );
        }
    }
}

fn mount_check(field: &str, m: &Mount, range: &mut dyn FnMut(&str, f64, f64, f64, bool)) {
    for (k, v) in m.position.iter().enumerate() {
        range(
            &format!("{field}.mount.position[{k}]"),
            *v,
            -10.0,
            10.0,
            false,
        );
    }
    for (k, v) in m.rpy_deg.iter().enumerate() {
        range(
            &format!("{field}.mount.rpy_deg[{k}]"),
            *v,
            -360.0,
            360.0,
            false,
        );
    }
}
