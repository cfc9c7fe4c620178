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
    /// The points near where [`LocalMap::prepare`] last took them (moving points).
    subset: Vec<MapPoint>,
    /// The candidates of the nearest point per bin (points at rest), position and time seen:
    /// [`LocalMap::take_candidates`].
    candidates: Vec<(Vec3, f64)>,
    /// Scratch of [`LocalMap::take_candidates`]: position, time seen, distance, bins.
    scratch: Vec<(Vec3, f64, f64, u64)>,
    subset_at: Vec3,
    subset_range: f64,
    subset_dirty: bool,
}

/// How far (m) the query point may move before [`LocalMap::prepare`] takes its subset of
/// moving points again.
const SUBSET_SLACK: f64 = 0.25;

/// How far (m) the query point may move before [`LocalMap::prepare`] takes its candidates
/// (points at rest) again: the less, the fewer candidates (a point is left out only when
/// another is surely nearer by twice this) but the more often they are taken; the map
/// changes with every scan anyway (every 6–7 control steps at 30 Hz).
const CANDIDATE_SLACK: f64 = 0.05;

/// Direction bins of [`LocalMap::prepare`]: a cube map, 3 × 3 cells per face.
pub const BINS: usize = 54;

/// The cube-map face of `w` (the axis of the largest magnitude, ties to the earlier axis,
/// and its sign), the other two components in order, and that magnitude.
#[inline]
fn face(w: Vec3) -> (usize, f64, f64, f64) {
    let a = w.abs();
    if a.x >= a.y && a.x >= a.z {
        (if w.x > 0.0 { 0 } else { 1 }, w.y, w.z, a.x)
    } else if a.y >= a.z {
        (if w.y > 0.0 { 2 } else { 3 }, w.x, w.z, a.y)
    } else {
        (if w.z > 0.0 { 4 } else { 5 }, w.x, w.y, a.z)
    }
}

/// The cell of component `x` on a face of magnitude `m` > 0: ⌊(x/m + 1)·1.5⌋ in 0..=2 (below
/// 0 and NaN: 0), by comparisons.
#[inline]
fn cell(x: f64, m: f64) -> usize {
    let t = (x / m + 1.0) * 1.5;
    usize::from(t >= 1.0) + usize::from(t >= 2.0)
}

/// The bin of direction `w` (any length > 0).
fn bin(w: Vec3) -> usize {
    let (face, u, v, m) = face(w);
    if m <= 0.0 {
        return 0;
    }
    face * 9 + cell(u, m) * 3 + cell(v, m)
}

/// The bin of every vector within `s` (m) of `c`, when they all share one: the bin of `c` if
/// `c` lies farther than `s` (plus 1e-9) from each of the four planes through the origin that
/// bound it. A bin is the cone where, on its face (axis of the largest magnitude m), each of
/// the other two components x satisfies `k_lo m ≤ x < k_hi m` for its cell's pair of slopes
/// out of −1, −⅓, ⅓, 1; the plane `x = k m` lies `|x − k m| / √(1 + k²)` from `c`.
fn sure_bin(c: Vec3, s: f64) -> Option<usize> {
    const K: [f64; 4] = [-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0];
    // 1 / √(1 + k²) for k = ±1 and ±⅓.
    const N: [f64; 4] = [
        std::f64::consts::FRAC_1_SQRT_2,
        0.948_683_298_050_513_8,
        0.948_683_298_050_513_8,
        std::f64::consts::FRAC_1_SQRT_2,
    ];
    let (face, u, v, m) = face(c);
    if m <= 0.0 {
        return None;
    }
    let (cu, cv) = (cell(u, m), cell(v, m));
    let room = |x: f64, k: usize| ((x - K[k] * m) * N[k]).min((K[k + 1] * m - x) * N[k + 1]);
    if room(u, cu).min(room(v, cv)) > s + 1e-9 {
        Some(face * 9 + cu * 3 + cv)
    } else {
        None
    }
}

/// Every bin [`bin`] can give a vector within the box `c ± s` (componentwise, s ≥ 0), as bits
/// of a mask: a superset, by interval arithmetic on the face rule (the axis of the largest
/// magnitude, ties to the earlier axis) and on the cells' ratios, each widened by 1e-9.
fn bins_within(c: Vec3, s: f64) -> u64 {
    const ALL: u64 = (1u64 << BINS) - 1;
    let lo = [c.x - s, c.y - s, c.z - s];
    let hi = [c.x + s, c.y + s, c.z + s];
    let mut mn = [0.0f64; 3];
    let mut mx = [0.0f64; 3];
    for i in 0..3 {
        mn[i] = if lo[i] > 0.0 {
            lo[i]
        } else if hi[i] < 0.0 {
            -hi[i]
        } else {
            0.0
        };
        mx[i] = lo[i].abs().max(hi[i].abs());
    }
    if mn == [0.0; 3] {
        // The box holds the origin (and `bin` gives 0 there): anything.
        return ALL;
    }
    // The cells a ratio u/m takes for u in [ul, uh], m in [ml, mh] (m ≥ 0).
    let cells = |ul: f64, uh: f64, ml: f64, mh: f64| -> (usize, usize) {
        if ml <= 0.0 {
            return (0, 2);
        }
        let (rl, rh) = ((ul / ml).min(ul / mh), (uh / ml).max(uh / mh));
        // `cell` is non-decreasing in the ratio.
        (cell(rl - 1e-9, 1.0), cell(rh + 1e-9, 1.0))
    };
    let mut mask = 0u64;
    for axis in 0..3 {
        let (j, k) = match axis {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        };
        if mx[axis] < mn[j] || mx[axis] < mn[k] {
            continue;
        }
        let (u0, u1) = cells(lo[j], hi[j], mn[axis], mx[axis]);
        let (v0, v1) = cells(lo[k], hi[k], mn[axis], mx[axis]);
        for (face, possible) in [(2 * axis, hi[axis] > 0.0), (2 * axis + 1, lo[axis] <= 0.0)] {
            if !possible {
                continue;
            }
            for u in u0..=u1 {
                for v in v0..=v1 {
                    mask |= 1u64 << (face * 9 + u * 3 + v);
                }
            }
        }
    }
    mask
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
        let moving = self.speed > 0.0;
        let slack = if moving {
            SUBSET_SLACK
        } else {
            CANDIDATE_SLACK
        };
        let stale = self.subset_dirty
            || (p - self.subset_at).length() > slack
            || range != self.subset_range;
        if stale {
            if moving {
                let reach = range + SUBSET_SLACK;
                let r2 = reach * reach;
                self.subset.clear();
                self.subset.extend(
                    self.cells
                        .values()
                        .filter(|m| (m.position - p).length_squared() <= r2)
                        .copied(),
                );
            } else {
                self.take_candidates(p, range);
            }
            self.subset_at = p;
            self.subset_range = range;
            self.subset_dirty = false;
        }
        let r2 = range * range;
        self.near.clear();
        if moving {
            self.prepare_moving(p, now, r2);
        } else {
            let mut best = [(f64::INFINITY, Vec3::ZERO, 0.0f64); BINS];
            for &(position, seen) in &self.candidates {
                let w = position - p;
                let d2 = w.length_squared();
                if d2 > r2 {
                    continue;
                }
                let b = bin(w);
                if d2 < best[b].0 {
                    best[b] = (d2, position, seen);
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

    /// The points that can be the nearest of their direction bin seen from any point within
    /// [`CANDIDATE_SLACK`] of `p0` (m), within `range` (m), in the map's order: the candidates
    /// [`LocalMap::prepare`] reads until the map changes or the query point moves farther.
    ///
    /// A point at distance d₀ from `p0` is at d ∈ [d₀ − s, d₀ + s] from a query point within s
    /// of `p0`, and lies in one of the bins [`bins_within`] gives. A point that can lie in only
    /// one bin b with d₀ + s ≤ `range` is in b, within range, from every such query point: so
    /// a point whose every possible bin b holds such a point with d₀' + s < d₀ − s is farther
    /// than that one in whichever bin it falls, never the nearest, and is left out. The
    /// nearest of every bin, and the first of equals in the map's order, are those of all the
    /// points: the same as without the pruning, to the bit (`tests`).
    fn take_candidates(&mut self, p0: Vec3, range: f64) {
        // A hair over the slack: the query's own rounding.
        let s = CANDIDATE_SLACK + 1e-9;
        let reach = range + s;
        let r2 = reach * reach;
        let mut upper = [f64::INFINITY; BINS];
        self.scratch.clear();
        for m in self.cells.values() {
            let w0 = m.position - p0;
            let d2 = w0.length_squared();
            if d2 > r2 {
                continue;
            }
            let d0 = d2.sqrt();
            let mask = match sure_bin(w0, s) {
                Some(b) => 1u64 << b,
                None => bins_within(w0, s),
            };
            if mask.count_ones() == 1 && d0 + s <= range {
                let b = mask.trailing_zeros() as usize;
                upper[b] = upper[b].min(d0 + s);
            }
            self.scratch.push((m.position, m.seen, d0, mask));
        }
        self.candidates.clear();
        for &(position, seen, d0, mask) in &self.scratch {
            let low = d0 - s;
            let mut bits = mask;
            let mut keep = false;
            while bits != 0 {
                let b = bits.trailing_zeros() as usize;
                if low <= upper[b] {
                    keep = true;
                    break;
                }
                bits &= bits - 1;
            }
            if keep {
                self.candidates.push((position, seen));
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// WHEN vectors are drawn anywhere in boxes about random centres (near the origin, on the
    /// bins' edges, along the axes), every size of box
    /// THEN each vector's bin is one of the bins `bins_within` gives for its box.
    #[test]
    fn the_bins_within_a_box_hold_every_vector_of_it() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for n in 0..20_000 {
            let s = [0.0, 0.01, 0.25, 1.0][n % 4];
            let mut c = Vec3::new(
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
            );
            match n % 5 {
                // On a cell's edge: |u| = m/3.
                0 => c.y = c.x.abs() / 3.0,
                // On a face's edge: |x| = |y|.
                1 => c.y = -c.x,
                // Along an axis.
                2 => {
                    c.y = 0.0;
                    c.z = 0.0
                }
                _ => {}
            }
            let mask = bins_within(c, s);
            for _ in 0..20 {
                let w = c + Vec3::new(
                    rng.random_range(-s..=s),
                    rng.random_range(-s..=s),
                    rng.random_range(-s..=s),
                );
                assert!(mask & (1 << bin(w)) != 0, "{w:?} in {c:?} ± {s}");
            }
            let corner = c + Vec3::splat(s);
            assert!(mask & (1 << bin(corner)) != 0);
        }
    }

    /// WHEN vectors are drawn within a ball about random centres (many near the bins' edges)
    /// THEN where `sure_bin` names a bin, every vector of the ball is in it; and it names one
    /// for most centres far from the edges.
    #[test]
    fn a_sure_bin_holds_the_whole_ball() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut sure = 0;
        for n in 0..20_000 {
            let s = [0.01, 0.05, 0.25][n % 3];
            let mut c = Vec3::new(
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
            );
            if n % 2 == 0 {
                // Just off a cell's edge (|u| = m/3) or a face's (|x| = |y|).
                let e = rng.random_range(-0.1..0.1);
                if n % 4 == 0 {
                    c.y = c.x.abs() / 3.0 + e;
                } else {
                    c.y = c.x + e;
                }
            }
            let Some(b) = sure_bin(c, s) else { continue };
            sure += 1;
            assert_eq!(b, bin(c));
            for _ in 0..40 {
                let d = Vec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                if d.length() < 1e-3 {
                    continue;
                }
                let w = c + d.normalize() * s * rng.random_range(0.5..=1.0);
                assert_eq!(bin(w), b, "{w:?} off {c:?} by {s}");
            }
        }
        assert!(sure > 5_000, "{sure}");
    }

    /// The nearest point per bin over every point of the map, in the map's order: what
    /// [`LocalMap::prepare`] gave before its candidates.
    fn nearest_of_all(map: &LocalMap, p: Vec3, now: f64, range: f64) -> Vec<NearPoint> {
        let r2 = range * range;
        let mut best = [(f64::INFINITY, Vec3::ZERO, 0.0f64); BINS];
        for m in map.cells.values() {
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
        let mut near: Vec<NearPoint> = best
            .iter()
            .filter(|b| b.0.is_finite())
            .map(|&(d2, q, seen)| {
                let d = d2.sqrt();
                NearPoint {
                    position: q,
                    distance: d,
                    gradient: if d > 1e-12 { (p - q) / d } else { Vec3::Z },
                    age: (now - seen).max(0.0),
                    velocity: Vec3::ZERO,
                    closing: 0.0,
                }
            })
            .collect();
        near.sort_unstable_by(|a, b| a.distance.total_cmp(&b.distance));
        near
    }

    /// WHEN maps of walls, posts and scattered points (some on a voxel grid, so equal
    /// distances occur) are queried along random walks, the map changing now and then
    /// THEN every query's nearest points per bin equal those over all the map's points, to the
    /// bit and in the same order.
    #[test]
    fn the_candidates_give_the_nearest_points_of_all_to_the_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let cfg = MapConfig::default();
        let mut queries = 0;
        for world in 0..12 {
            let mut map = LocalMap::new(&cfg);
            let add = |map: &mut LocalMap, q: Vec3, t: f64| {
                let key = map.key(q);
                map.cells.insert(
                    key,
                    MapPoint {
                        position: q,
                        seen: t,
                        first: t,
                        track: None,
                        rest: false,
                    },
                );
            };
            let grid = world % 2 == 0;
            let fill = |map: &mut LocalMap, rng: &mut rand_chacha::ChaCha8Rng, t: f64| {
                for _ in 0..rng.random_range(200..3000) {
                    let mut q = Vec3::new(
                        rng.random_range(-4.0..4.0),
                        rng.random_range(-4.0..4.0),
                        rng.random_range(-1.0..3.0),
                    );
                    match rng.random_range(0..3) {
                        0 => q.x = 1.5,
                        1 => q.y = -2.0,
                        _ => {}
                    }
                    if grid {
                        q = (q / 0.1).round() * 0.1;
                    }
                    add(map, q, t);
                }
            };
            fill(&mut map, &mut rng, 0.0);
            let mut p = Vec3::new(0.0, 0.0, 1.0);
            let range = [3.0, 1.0, 5.0][world % 3];
            for step in 0..400 {
                let now = step as f64 * 0.005;
                // Steps up to the slack, so queries fall anywhere within it of where the
                // candidates were taken.
                p += Vec3::new(
                    rng.random_range(-0.03..0.03),
                    rng.random_range(-0.03..0.03),
                    rng.random_range(-0.01..0.01),
                );
                if grid && step % 50 == 0 {
                    // On a voxel grid too: distances to grid points tie.
                    p = (p / 0.1).round() * 0.1;
                }
                if step % 37 == 0 {
                    fill(&mut map, &mut rng, now);
                    map.subset_dirty = true;
                }
                map.prepare(p, now, range);
                let want = nearest_of_all(&map, p, now, range);
                assert_eq!(map.near.len(), want.len());
                for (a, b) in map.near.iter().zip(&want) {
                    assert_eq!(
                        a.position.to_array().map(f64::to_bits),
                        b.position.to_array().map(f64::to_bits)
                    );
                    assert_eq!(a.distance.to_bits(), b.distance.to_bits());
                    assert_eq!(a.age.to_bits(), b.age.to_bits());
                }
                queries += 1;
            }
        }
        assert_eq!(queries, 4800);
    }
}
