//! [`PointSensor`]: one vehicle's depth camera or LiDAR with its local map, stepped by the
//! closed loop: it takes a scan whenever one is due, delivers it after the latency, keeps the
//! map, and answers what the controllers need.

use super::config::{DepthConfig, LidarConfig, MapConfig, SensorModel};
use super::map::{LocalMap, NearPoint};
use super::scan::{RayPattern, Scan};
use super::visibility::FreeIndex;
use crate::math::{Quat, Vec3};
use crate::world::{RayScene, SensedObstacle, World};
use std::collections::VecDeque;

/// [`SensedObstacle::index`] of an obstacle sensed as a map point: no obstacle of the world.
pub const MAP_POINT: usize = usize::MAX;

/// Smallest angle between two map points that both act on the repulsive forces (rad): one
/// point per obstacle side, as the oracle gives one distance per obstacle.
const REPULSION_SEPARATION: f64 = std::f64::consts::FRAC_PI_3;

/// What a [`PointSensor`] is made of (the parts of `[sensing]` it reads).
#[derive(Clone, Copy, Debug)]
pub struct PointSensorConfig<'a> {
    /// `depth` or `lidar` (`oracle` makes no point sensor).
    pub model: SensorModel,
    /// `[sensing.depth]`.
    pub depth: &'a DepthConfig,
    /// `[sensing.lidar]`.
    pub lidar: &'a LidarConfig,
    /// `[sensing.map]`.
    pub map: &'a MapConfig,
    /// `[sensing] latency_s`: a scan reaches the map this long after it was taken (s).
    pub latency_s: f64,
}

/// One vehicle's point sensor and local map (see the module documentation).
#[derive(Clone, Debug)]
pub struct PointSensor {
    pattern: RayPattern,
    scene: RayScene,
    map_cfg: MapConfig,
    map: LocalMap,
    latency: f64,
    seed: u64,
    next_scan: f64,
    scans_taken: u64,
    pending: VecDeque<Scan>,
    /// The newest scan delivered.
    latest: Option<Scan>,
    /// Spare scan buffers.
    spare: Vec<Scan>,
    face_motion: bool,
    near: Vec<NearPoint>,
    /// The newest scan's rays by azimuth, for the frontier; built when first asked after a
    /// scan is delivered.
    free: FreeIndex,
    free_stale: bool,
}

impl PointSensor {
    /// The sensor of `cfg` in `world`, its noise seeded by `seed`; `None` for the oracle.
    pub fn new(cfg: &PointSensorConfig<'_>, world: &World, seed: u64) -> Option<PointSensor> {
        let (pattern, face_motion) = match cfg.model {
            SensorModel::Oracle => return None,
            SensorModel::Depth => (RayPattern::depth(cfg.depth), cfg.depth.face_motion),
            SensorModel::Lidar => (RayPattern::lidar(cfg.lidar), false),
        };
        Some(PointSensor {
            pattern,
            scene: RayScene::new(world),
            map_cfg: cfg.map.clone(),
            map: LocalMap::new(cfg.map),
            latency: cfg.latency_s,
            seed,
            next_scan: 0.0,
            scans_taken: 0,
            pending: VecDeque::new(),
            latest: None,
            spare: Vec::new(),
            face_motion,
            near: Vec::new(),
            free: FreeIndex::default(),
            free_stale: true,
        })
    }

    /// The ray pattern.
    pub fn pattern(&self) -> &RayPattern {
        &self.pattern
    }

    /// The local map.
    pub fn map(&self) -> &LocalMap {
        &self.map
    }

    /// The newest scan the map has taken in.
    pub fn latest(&self) -> Option<&Scan> {
        self.latest.as_ref()
    }

    /// Scans taken so far.
    pub fn scans_taken(&self) -> u64 {
        self.scans_taken
    }

    /// Whether the vehicle should face its reference's motion (a forward camera).
    pub fn face_motion(&self) -> bool {
        self.face_motion
    }

    /// Advances to time `t` (s) with the body at `position` (m) and `attitude`: takes the
    /// scans due (one per period, at the instant it is due) and puts into the map those whose
    /// latency has passed. Returns whether the map changed.
    pub fn update(&mut self, world: &World, position: Vec3, attitude: Quat, t: f64) -> bool {
        // 1 µs of slack: a scan due at k·period is taken at the control step of that instant.
        while self.next_scan <= t + 1e-6 {
            let mut scan = self.spare.pop().unwrap_or_else(Scan::empty);
            scan.take(
                &self.pattern,
                &self.scene,
                world,
                position,
                attitude,
                t,
                self.seed,
                self.scans_taken,
            );
            self.scans_taken += 1;
            self.pending.push_back(scan);
            self.next_scan = self.scans_taken as f64 * self.pattern.period;
            if self.next_scan <= t + 1e-6 {
                // Several scans due within one control step: the others are skipped.
                self.next_scan = t + self.pattern.period;
            }
        }
        let mut changed = false;
        while self
            .pending
            .front()
            .is_some_and(|s| s.t + self.latency <= t + 1e-9)
        {
            let scan = self.pending.pop_front().expect("checked");
            self.map.insert(&scan, &self.pattern, t);
            if let Some(old) = self.latest.replace(scan) {
                self.spare.push(old);
            }
            self.free_stale = true;
            changed = true;
        }
        changed
    }

    /// Fills `out` with the obstacles the repulsive forces see from `p` (m) at `t` (s): the
    /// nearest map point in each direction (at least 60° apart) within `range` (m), each as a
    /// [`SensedObstacle`] with index [`MAP_POINT`] where the map puts it, with the velocity of
    /// its track; the bound on the motion of points not yet at rest without a track is the
    /// safety filter's, not the repulsion's.
    pub fn obstacles(&mut self, p: Vec3, t: f64, range: f64, out: &mut Vec<SensedObstacle>) {
        self.map.prepare(p, t, range);
        self.map
            .nearest_by_direction(REPULSION_SEPARATION, 16, &mut self.near);
        out.clear();
        out.extend(self.near.iter().map(|n| SensedObstacle {
            index: MAP_POINT,
            // The distance to where the point is, not less the bound of its motion.
            distance: if n.closing == 0.0 {
                n.distance
            } else {
                (n.position - p).length()
            },
            gradient: n.gradient,
            velocity: n.velocity,
            displacement: Vec3::ZERO,
        }));
    }

    /// Fills `out` with the points that get barrier rows, seen from where the last
    /// [`PointSensor::obstacles`] looked: the nearest map point in each direction
    /// (`[sensing.map] row_separation_deg` apart) within its range, at most `max`, nearest
    /// first.
    pub fn rows(&self, max: usize, out: &mut Vec<NearPoint>) {
        let sep = self.map_cfg.row_separation_deg.to_radians();
        self.map.nearest_by_direction(sep, max, out);
    }

    /// The frontier of the observed free space along the horizontal motion: for a vehicle at
    /// `p` (m) moving at `v` (m/s) horizontally faster than `[sensing.map]
    /// visibility_min_speed_mps`, the point `p + D u` with u the horizontal direction of `v`
    /// and D the observed free distance of the newest scan along u
    /// ([`super::map::free_distance`], answered by [`FreeIndex`]) less the distance the
    /// vehicle has moved since the scan. `None` without a scan, at lower speed or with the
    /// bound off.
    pub fn frontier(&mut self, p: Vec3, v: Vec3, t: f64) -> Option<NearPoint> {
        if !self.map_cfg.visibility_bound {
            return None;
        }
        let scan = self.latest.as_ref()?;
        let h = Vec3::new(v.x, v.y, 0.0);
        let speed = h.length();
        if speed < self.map_cfg.visibility_min_speed_mps {
            return None;
        }
        let u = h / speed;
        if self.free_stale {
            let cone = self.map_cfg.visibility_cone_deg.to_radians();
            self.free.build(scan, &self.pattern, cone);
            self.free_stale = false;
        }
        let d = self.free.free_distance(u);
        let moved = (p - scan.origin).length();
        let d = (d - moved).max(0.0);
        Some(NearPoint {
            position: p + u * d,
            distance: d,
            gradient: -u,
            age: (t - scan.t).max(0.0),
            velocity: Vec3::ZERO,
            closing: 0.0,
        })
    }

    /// Distance (m) from the body box (half extents `half`, m, centred at `p` with
    /// `attitude`) to the nearest map point of each direction the last
    /// [`PointSensor::obstacles`] query from `p` found: the clearance the vehicle believes it
    /// has (+∞ when the map has no point within that query's range).
    pub fn believed_clearance(&self, p: Vec3, attitude: Quat, half: Vec3) -> f64 {
        let inv = attitude.inverse();
        let reach = half.length();
        let mut best = f64::INFINITY;
        for n in self.map.last_candidates() {
            if n.distance - reach >= best {
                break;
            }
            best = best.min(crate::world::box_sdf(inv * (n.position - p), half).0);
        }
        best
    }
}
