//! Perception: sensors that see like real ones, and what the vehicle remembers of what they
//! saw.
//!
//! - [`config`]: `[sensing] model` (`oracle`, `depth`, `lidar`), the depth camera
//!   (`[sensing.depth]`), the LiDAR (`[sensing.lidar]`) with their presets, the local map
//!   (`[sensing.map]`);
//! - [`scan`]: ray patterns and scans, by ray casting ([`crate::world::RayScene`]) with range
//!   noise and dropout;
//! - [`map`]: the local map of sensed points (one per voxel, forgotten after a memory or when
//!   seen through), the nearest point per direction, the observed free distance;
//! - [`frames`]: the map over time as a flight's views, GIF and replay draw it;
//! - [`sensor`]: [`PointSensor`], one vehicle's sensor and map as the closed loop steps it.
//!
//! - [`visibility`]: the newest scan's rays by azimuth, answering the observed free distance
//!   along the motion at every control step;
//! - [`tracks`]: the points not at rest, clustered and tracked with a velocity estimate
//!   (`[sensing.map] obstacle_speed_mps` > 0).
//!
//! What a point sensor gives the controllers comes from the points alone: no obstacle identity,
//! no Hessian (rows use the tangent plane through each point), and no velocity by default
//! (points are taken as static; a moving obstacle is seen anew every scan), or with a speed
//! bound the velocity of the point's track, docs/SAFETY.md §2.2. The oracle
//! (`model = "oracle"`, the default) does not pass through here: its data come from
//! `crate::safety::sensing` exactly as before.

pub mod config;
pub mod frames;
pub mod map;
pub mod scan;
pub mod sensor;
pub mod tracks;
pub mod visibility;

pub use config::{DepthConfig, LidarConfig, MapConfig, Mount, SensorModel};
pub use frames::SensedFrame;
pub use map::{LocalMap, MapPoint, NearPoint, PointCloud};
pub use scan::{RayPattern, Return, Scan};
pub use sensor::{PointSensor, PointSensorConfig, MAP_POINT};
