//! The local map: the sensed points in the world frame, one per voxel, forgotten after
//! `memory_s` or as soon as a later ray passes through them (free-space clearing), and the
//! queries the controllers need: the nearest point in each direction (barrier rows and
//! repulsion) and the observed free distance along a motion (the visibility bound).
//!
//! Choice (measured, README "Sensors"): a hash of voxels holding the latest hit point each.
//! The point itself is kept, not the voxel centre, so a wall 0.3 m away is 0.3 m away in the
//! map, not up to half a voxel diagonal nearer or farther; the voxels only thin the points and
//! key the clearing. An ESDF would answer distance queries in O(1) but costs an update of
//! every voxel within its range per frame, far more than the few thousand points a 3 m
//! neighbourhood holds.

use super::config::MapConfig;
use super::scan::{RayPattern, Return, Scan};
use super::tracks::Tracker;
use crate::math::Vec3;
use std::collections::HashMap;

/// The map's hasher: foldhash with a fixed seed, so the map's iteration order (and with it
/// every tie the flight breaks by it) is the same in every run — `RandomState` would draw new
/// keys per map; SipHash (the standard library's) took a third of a frame's insertion.
type Fixed = foldhash::fast::FixedState;

/// A point of the map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapPoint {
    /// Position (m, world).
    pub position: Vec3,
    /// Time it was last seen (s).
    pub seen: f64,
    /// Time its voxel first held it (s), kept while later sightings land in the same voxel.
    pub first: f64,
    /// The track of its cluster ([`super::tracks`]), for a point not at rest.
    pub track: Option<u32>,
    /// Whether, when last seen, it lay beside a point at rest (within one voxel): a surface
    /// at rest sampled anew, at rest too.
    pub rest: bool,
}

impl MapPoint {
    /// Whether the point is at rest: its voxel has held it, observed, for `settle` (s).
    pub fn settled(&self, settle: f64) -> bool {
        self.seen - self.first >= settle
    }
}

/// One point of the map as seen from a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NearPoint {
    /// The point (m, world).
    pub position: Vec3,
    /// Distance from the query point (m).
    pub distance: f64,
    /// Unit vector from the point to the query point (the outward gradient of its distance).
    pub gradient: Vec3,
    /// Age of the observation (s).
    pub age: f64,
    /// The velocity (m/s, world) of the point's confirmed track (`position` is then where the
    /// track puts it now), 0 at rest or without a confirmed track.
    pub velocity: Vec3,
    /// Speed (m/s) at which the point may approach the query point beyond `velocity`: the
    /// track's error bound `track_speed_error_mps` with a confirmed track, the bound
    /// `obstacle_speed_mps` for a point not at rest without one, 0 at rest. `distance` is
    /// already less this speed times the time since the latest scan was taken; the safety
    /// filter's row takes the point as moving
    /// at `velocity + closing · gradient`.
    pub closing: f64,
}

/// The local map of one vehicle.
#[derive(Clone, Debug, Default)]
pub struct LocalMap {
    voxel: f64,
    memory: f64,
    /// Speed bound v̄ (m/s) of the points not yet at rest.
    speed: f64,
    /// Time (s) a voxel must hold a point before it counts as at rest.
    settle: f64,
    /// Error bound (m/s) of a confirmed track's velocity.
    track_error: f64,
    tracker: Tracker,
    /// Time (s) of the latest scan put in.
    last_scan: f64,
    cells: HashMap<[i32; 3], MapPoint, Fixed>,
    /// Scratch: keys to remove.
    doomed: Vec<[i32; 3]>,
    /// Scratch: candidates of a query.
    near: Vec<NearPoint>,
    /// The points near where [`LocalMap::prepare`] last took them.
    subset: Vec<MapPoint>,
    subset_at: Vec3,
    subset_range: f64,
    subset_dirty: bool,
}

/// How far (m) the query point may move before [`LocalMap::prepare`] takes its subset again.
const SUBSET_SLACK: f64 = 0.25;

/// Direction bins of [`LocalMap::prepare`]: a cube map, 3 × 3 cells per face.
pub const BINS: usize = 54;

/// The bin of direction `w` (any length > 0).
fn bin(w: Vec3) -> usize {
    let a = w.abs();
    let (face, u, v, m) = if a.x >= a.y && a.x >= a.z {
        (if w.x > 0.0 { 0 } else { 1 }, w.y, w.z, a.x)
    } else if a.y >= a.z {
        (if w.y > 0.0 { 2 } else { 3 }, w.x, w.z, a.y)
    } else {
        (if w.z > 0.0 { 4 } else { 5 }, w.x, w.y, a.z)
    };
    if m <= 0.0 {
        return 0;
    }
    let cell = |x: f64| (((x / m + 1.0) * 1.5) as usize).min(2);
    face * 9 + cell(u) * 3 + cell(v)
}

/// Most voxels a map keeps: beyond it the oldest are forgotten first.
const MAX_CELLS: usize = 200_000;

impl LocalMap {
    /// An empty map with the voxel size and memory of `cfg`.
    pub fn new(cfg: &MapConfig) -> LocalMap {
        LocalMap {
            voxel: cfg.voxel_m,
            memory: cfg.memory_s,
            speed: cfg.obstacle_speed_mps,
            settle: cfg.settle_s,
            track_error: cfg.track_speed_error_mps,
            ..LocalMap::default()
        }
    }

    fn key(&self, p: Vec3) -> [i32; 3] {
        let q = p / self.voxel;
        [q.x.floor() as i32, q.y.floor() as i32, q.z.floor() as i32]
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// True without points.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// Every point, in no particular order.
    pub fn points(&self) -> impl Iterator<Item = &MapPoint> {
        self.cells.values()
    }

    /// Adds a delivered scan at time `now` (s): first clears the points the scan saw through
    /// (a ray towards a point that returned a range beyond it by more than a voxel diagonal
    /// plus `3σ` of the range noise) and those older than the memory, then inserts the scan's
    /// obstacle hits (the ground is not an obstacle: it is the ground barrier's).
    pub fn insert(&mut self, scan: &Scan, pattern: &RayPattern, now: f64) {
        let inv = scan.attitude.transpose();
        let slack = self.voxel * 3f64.sqrt();
        self.doomed.clear();
        self.last_scan = scan.t;
        for (k, p) in &self.cells {
            if now - p.seen > self.memory {
                self.doomed.push(*k);
                continue;
            }
            let w = p.position - scan.origin;
            let d = w.length();
            if d < 1e-9 || d > pattern.max_range {
                continue;
            }
            let Some(ray) = pattern.ray_towards(inv * (w / d)) else {
                continue;
            };
            let measured = match scan.returns[ray] {
                Return::Obstacle(r) | Return::Ground(r) => r,
                Return::Free => pattern.max_range,
                Return::None => continue,
            };
            let sigma = pattern.noise_const + pattern.noise_r2 * d * d;
            if measured > d + slack + 3.0 * sigma {
                self.doomed.push(*k);
            }
        }
        for k in self.doomed.drain(..) {
            self.cells.remove(&k);
        }
        self.subset_dirty = true;
        for (ray, r) in scan.returns.iter().enumerate() {
            if let Return::Obstacle(range) = *r {
                let p = scan.origin + scan.direction(pattern, ray) * range;
                let key = self.key(p);
                let t = scan.t;
                self.cells
                    .entry(key)
                    .and_modify(|m| {
                        m.position = p;
                        m.seen = t;
                    })
                    .or_insert(MapPoint {
                        position: p,
                        seen: t,
                        first: t,
                        track: None,
                        rest: false,
                    });
            }
        }
        if self.speed > 0.0 {
            self.track(scan.t);
        }
        if self.cells.len() > MAX_CELLS {
            let mut ages: Vec<(f64, [i32; 3])> =
                self.cells.iter().map(|(k, p)| (p.seen, *k)).collect();
            // Oldest first; a scan's points share its time, so the key breaks ties.
            ages.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            for (_, k) in ages.iter().take(self.cells.len() - MAX_CELLS) {
                self.cells.remove(k);
            }
        }
    }

    /// Clusters the points of the scan at `t` (s) that are not at rest and matches the
    /// clusters to the tracks ([`super::tracks`]).
    fn track(&mut self, t: f64) {
        let settle = self.settle;
        let mut keys: Vec<[i32; 3]> = self
            .cells
            .iter()
            .filter(|(_, m)| m.seen == t && !m.settled(settle))
            .map(|(k, _)| *k)
            .collect();
        keys.sort_unstable();
        // A point beside one at rest is a surface at rest sampled anew (the rays fall on it a
        // little apart from scan to scan): at rest too. A surface that moves leaves behind
        // only voxels it held for less than the settling time.
        let beside_rest = |cells: &HashMap<[i32; 3], MapPoint, Fixed>, k: &[i32; 3]| {
            (-1..=1).any(|dx| {
                (-1..=1).any(|dy| {
                    (-1..=1).any(|dz| {
                        cells
                            .get(&[k[0] + dx, k[1] + dy, k[2] + dz])
                            .is_some_and(|m| m.settled(settle))
                    })
                })
            })
        };
        let mut moving = Vec::with_capacity(keys.len());
        for k in keys {
            let rest = beside_rest(&self.cells, &k);
            if let Some(m) = self.cells.get_mut(&k) {
                m.rest = rest;
            }
            if !rest {
                moving.push(k);
            }
        }
        let keys = moving;
        let (labels, count) = super::tracks::cluster(&keys);
        let mut sums = vec![(Vec3::ZERO, 0.0f64); count];
        for (k, &l) in keys.iter().zip(&labels) {
            sums[l].0 += self.cells[k].position;
            sums[l].1 += 1.0;
        }
        let centroids: Vec<Vec3> = sums.iter().map(|(s, n)| *s / *n).collect();
        let ids = self.tracker.update(&centroids, t, self.speed, self.voxel);
        for (k, &l) in keys.iter().zip(&labels) {
            if let Some(m) = self.cells.get_mut(k) {
                m.track = Some(ids[l]);
            }
        }
    }

    /// The tracks of the moving points.
    pub fn tracks(&self) -> &[super::tracks::Track] {
        self.tracker.tracks()
    }

    /// Prepares the queries from `p` (m) at `now` (s) within `range` (m): the nearest point
    /// in each of [`BINS`] direction bins (a cube map of 6 × 3 × 3 cells about `p`), one pass
    /// over the points. [`LocalMap::nearest_by_direction`] and
    /// [`LocalMap::last_candidates`] read it.
    pub fn prepare(&mut self, p: Vec3, now: f64, range: f64) {
        // The points within `range + SUBSET_SLACK` of where the subset was last taken, taken
        // again after each change of the map or a move of more than the slack: every point
        // within `range` of `p` is in it.
        let stale = self.subset_dirty
            || (p - self.subset_at).length() > SUBSET_SLACK
            || range != self.subset_range;
        if stale {
            let reach = range + SUBSET_SLACK;
            let r2 = reach * reach;
            self.subset.clear();
            self.subset.extend(
                self.cells
                    .values()
                    .filter(|m| (m.position - p).length_squared() <= r2)
                    .copied(),
            );
            self.subset_at = p;
            self.subset_range = range;
            self.subset_dirty = false;
        }
        let r2 = range * range;
        self.near.clear();
        if self.speed > 0.0 {
            self.prepare_moving(p, now, r2);
        } else {
            let mut best = [(f64::INFINITY, Vec3::ZERO, 0.0f64); BINS];
            for m in &self.subset {
                let w = m.position - p;
                let d2 = w.length_squared();
                if d2 > r2 {
                    continue;
                }
                let b = bin(w);
                if d2 < best[b].0 {
                    best[b] = (d2, m.position, m.seen);
                }
            }
            for (d2, q, seen) in best {
                if d2.is_finite() {
                    let d = d2.sqrt();
                    self.near.push(NearPoint {
                        position: q,
                        distance: d,
                        gradient: if d > 1e-12 { (p - q) / d } else { Vec3::Z },
                        age: (now - seen).max(0.0),
                        velocity: Vec3::ZERO,
                        closing: 0.0,
                    });
                }
            }
        }
        self.near
            .sort_unstable_by(|a, b| a.distance.total_cmp(&b.distance));
    }

    /// [`LocalMap::prepare`] with moving points: a point not yet at rest
    /// ([`MapPoint::settled`]) with a confirmed track is where the track's velocity has taken
    /// it since it was seen, nearer by the velocity's error bound times its age; without one it
    /// may have come nearer by v̄ times its age. Each bin keeps the point nearest by that
    /// reduced distance, with the velocity it is taken to move at ([`NearPoint::velocity`]).
    /// The bound's time is that since the latest scan (its latency and the time to the next):
    /// what the sensor looks at, it sees come nearer at the next scan; what it does not look
    /// at (out of the field of view, hidden behind a nearer surface) is not bounded (SAFETY.md
    /// §2.2).
    fn prepare_moving(&mut self, p: Vec3, now: f64, r2: f64) {
        let unseen = (now - self.last_scan).max(0.0);
        let mut best = [(
            f64::INFINITY,
            Vec3::ZERO,
            Vec3::ZERO,
            0.0f64,
            Vec3::ZERO,
            0.0f64,
        ); BINS];
        for m in &self.subset {
            let w0 = m.position - p;
            if w0.length_squared() > r2 {
                continue;
            }
            let age = (now - m.seen).max(0.0);
            let (q, moving, closing) = if m.rest || m.settled(self.settle) {
                (m.position, Vec3::ZERO, 0.0)
            } else {
                match m.track.and_then(|id| self.tracker.get(id)) {
                    Some(k) if k.confirmed() => {
                        (m.position + k.velocity * age, k.velocity, self.track_error)
                    }
                    _ => (m.position, Vec3::ZERO, self.speed),
                }
            };
            let w = q - p;
            let d = w.length();
            let reduced = d - closing * unseen;
            let b = bin(w);
            if reduced < best[b].0 {
                best[b] = (reduced, q, moving, age, w, closing);
            }
        }
        for (reduced, q, moving, age, w, closing) in best {
            if reduced.is_finite() {
                let d = w.length();
                let gradient = if d > 1e-12 { -w / d } else { Vec3::Z };
                self.near.push(NearPoint {
                    position: q,
                    distance: reduced,
                    gradient,
                    age,
                    velocity: moving,
                    closing,
                });
            }
        }
    }

    /// The nearest point in each direction seen from the point of the last
    /// [`LocalMap::prepare`], up to `max` of them, nearest first: a bin's nearest point is kept
    /// when the angle between its direction and every nearer kept point's exceeds
    /// `separation` (rad). Fills `out`.
    pub fn nearest_by_direction(&self, separation: f64, max: usize, out: &mut Vec<NearPoint>) {
        out.clear();
        let cos = separation.cos();
        for n in &self.near {
            if out.len() >= max {
                break;
            }
            if out.iter().all(|k| k.gradient.dot(n.gradient) < cos) {
                out.push(*n);
            }
        }
    }

    /// The nearest point of each direction bin found by the last [`LocalMap::prepare`],
    /// nearest first.
    pub fn last_candidates(&self) -> &[NearPoint] {
        &self.near
    }

    /// Every point within `range` (m) of `p` (m), for the replanner.
    pub fn within(&self, p: Vec3, range: f64) -> Vec<Vec3> {
        let r2 = range * range;
        self.cells
            .values()
            .map(|m| m.position)
            .filter(|q| (*q - p).length_squared() <= r2)
            .collect()
    }
}

/// The observed free distance (m) from `scan`'s origin along the horizontal unit direction
/// `u`: the least horizontal range of the rays within `cone` (rad) of `u` that returned an
/// obstacle or nothing up to the maximum range (that range); a ray with no data counts as the
/// minimum range (something may be nearer than the sensor measures); rays that met the
/// ground are left out. 0 when no other ray of the scan looks within the cone: that way is
/// not seen.
pub fn free_distance(scan: &Scan, pattern: &RayPattern, u: Vec3, cone: f64) -> f64 {
    let cos = cone.cos();
    let mut best = f64::INFINITY;
    let mut any = false;
    for (k, r) in scan.returns.iter().enumerate() {
        let d = scan.direction(pattern, k);
        if d.dot(u) < cos {
            continue;
        }
        let range = match *r {
            Return::Obstacle(x) => x,
            Return::Free => pattern.max_range,
            Return::None => pattern.min_range,
            // The ground bounds the motion by the ground barrier, not by this one; a ray
            // that meets it says nothing of what stands beyond.
            Return::Ground(_) => continue,
        };
        any = true;
        let horizontal = range * (d.x * d.x + d.y * d.y).sqrt();
        best = best.min(horizontal);
    }
    if any {
        best
    } else {
        0.0
    }
}

/// A fixed set of points with a hierarchy for nearest-point queries: the map as the
/// replanner plans over it.
#[derive(Clone, Debug, Default)]
pub struct PointCloud {
    points: Vec<Vec3>,
    bvh: crate::world::bvh::Bvh,
}

impl PointCloud {
    /// The cloud of `points` (m).
    pub fn new(points: Vec<Vec3>) -> PointCloud {
        let boxes: Vec<(Vec3, Vec3)> = points.iter().map(|p| (*p, *p)).collect();
        let mut bvh = crate::world::bvh::Bvh::build_nearest(&boxes);
        let points = bvh.order().iter().map(|&i| points[i as usize]).collect();
        bvh.use_leaf_order();
        PointCloud { points, bvh }
    }

    /// The cloud of every point of `map`.
    pub fn of_map(map: &LocalMap) -> PointCloud {
        PointCloud::new(map.points().map(|m| m.position).collect())
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True without points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Distance (m) from `p` to the nearest point (+∞ without points).
    pub fn distance(&self, p: Vec3) -> f64 {
        self.bvh
            .best(
                f64::INFINITY,
                |lo, hi| crate::world::bvh::box_point_distance(lo, hi, p),
                |i, _| (self.points[i as usize] - p).length(),
            )
            .map_or(f64::INFINITY, |b| b.0)
    }
}
