//! The world: obstacles, their motions, and the one signed-distance query that the planner,
//! the repulsive forces, the safety monitor and the contact detector all use.
//!
//! Queries take a cheap broad phase first (a bounding box per primitive; for the planner's
//! [`KnownWorld`] also a uniform grid of candidate lists) and only then the exact analytic
//! distance, so a query costs tens of nanoseconds even among 60 obstacles.

pub mod motion;
pub mod shapes;

pub use motion::Motion;
pub use shapes::{box_sdf, Primitive, SignedDistance};

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::OnceLock;

use crate::math::{Quat, Vec3};
use crate::planning::ClearanceQuery;

/// One obstacle: a union of convex primitives that moves as one rigid translation.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// Name from the scene file (used in logs and errors).
    pub name: String,
    /// Geometry at rest (m); read it with [`Obstacle::parts`].
    parts: Vec<Primitive>,
    /// Per part: axis-aligned box at rest (m) and `(cos, sin)` of the yaw, for the queries.
    cache: Vec<PartCache>,
    /// Whether the planner knows about it (unknown obstacles are only sensed online).
    pub known: bool,
    /// How it moves.
    pub motion: Motion,
    /// Centre of a sphere enclosing all parts at rest (m).
    bound_center: Vec3,
    /// Radius of that sphere (m).
    bound_radius: f64,
}

impl Obstacle {
    /// Builds an obstacle from its parts (at least one).
    pub fn new(
        name: impl Into<String>,
        parts: Vec<Primitive>,
        known: bool,
        motion: Motion,
    ) -> Self {
        let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
        for p in &parts {
            let (a, b) = p.aabb();
            lo = lo.min(a);
            hi = hi.max(b);
        }
        let center = (lo + hi) * 0.5;
        let radius = parts
            .iter()
            .map(|p| (p.center() - center).length() + p.bounding_radius())
            .fold(0.0, f64::max);
        let cache = parts
            .iter()
            .map(|p| {
                let (lo, hi) = p.aabb();
                let yaw = match *p {
                    Primitive::Cuboid { yaw, .. } => yaw,
                    _ => 0.0,
                };
                let (s, c) = yaw.sin_cos();
                PartCache {
                    lo,
                    hi,
                    cos_sin: (c, s),
                }
            })
            .collect();
        Obstacle {
            name: name.into(),
            parts,
            cache,
            known,
            motion,
            bound_center: center,
            bound_radius: radius,
        }
    }

    /// Anchors a [`Motion::Crossing`] to `point` (m, world): sets its `anchor` so that the rest
    /// centre plus the motion's `offset` is at `point` at the motion's `at_time`. Preparing a
    /// scene calls it with the reference position `r_r(at_time)`
    /// ([`crate::experiment::prepare`]). Does nothing for other motions.
    pub fn anchor_crossing(&mut self, point: Vec3) {
        let rest = self.bound_center;
        if let Motion::Crossing { offset, anchor, .. } = &mut self.motion {
            *anchor = point + *offset - rest;
        }
    }

    /// The convex primitives the obstacle is the union of, at rest (m).
    pub fn parts(&self) -> &[Primitive] {
        &self.parts
    }

    /// Axis-aligned bounding box `(min, max)` at rest (m).
    pub fn aabb(&self) -> (Vec3, Vec3) {
        let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
        for c in &self.cache {
            lo = lo.min(c.lo);
            hi = hi.max(c.hi);
        }
        (lo, hi)
    }

    /// Signed distance of part `j` from `p`, the obstacle displaced by `offset` (m).
    fn part_distance(&self, j: usize, p: Vec3, offset: Vec3) -> SignedDistance {
        self.parts[j].signed_distance_rotated(p, offset, self.cache[j].cos_sin)
    }

    /// Centre of the enclosing sphere at time `t` (s), m.
    pub fn bound_center(&self, t: f64) -> Vec3 {
        self.bound_center + self.motion.displacement(t)
    }

    /// Radius of the enclosing sphere (m).
    pub fn bound_radius(&self) -> f64 {
        self.bound_radius
    }

    /// Signed distance η (m) and outward gradient ∇η from point `p` at time `t` (s).
    ///
    /// The union's distance is the minimum over its parts: exact outside, negative inside.
    ///
    /// # Example
    ///
    /// ```
    /// use quadnav::math::Vec3;
    /// use quadnav::world::{Motion, Obstacle, Primitive};
    ///
    /// let post = Obstacle::new(
    ///     "post",
    ///     vec![Primitive::Cylinder { center: Vec3::new(0.0, 0.0, 1.0), radius: 0.2, half_height: 1.0 }],
    ///     true,
    ///     Motion::Static,
    /// );
    /// let d = post.signed_distance(Vec3::new(1.0, 0.0, 1.0), 0.0);
    /// assert!((d.distance - 0.8).abs() < 1e-12);
    /// assert_eq!(d.gradient, Vec3::X);
    /// assert!(post.signed_distance(Vec3::new(0.1, 0.0, 1.0), 0.0).distance < 0.0);
    /// ```
    pub fn signed_distance(&self, p: Vec3, t: f64) -> SignedDistance {
        self.signed_distance_at(p, self.motion.displacement(t), f64::INFINITY)
    }

    /// As [`Obstacle::signed_distance`] with the displacement given (m); parts whose bounding
    /// box is farther than `cutoff` (m), or than the best part so far, are skipped, so the
    /// result is exact whenever it is below `cutoff` and is otherwise a value above `cutoff`.
    fn signed_distance_at(&self, p: Vec3, offset: Vec3, cutoff: f64) -> SignedDistance {
        let q = p - offset;
        let mut best = SignedDistance {
            distance: f64::INFINITY,
            gradient: Vec3::Z,
        };
        // Nearest bounding box among skipped parts (squared distance, offset from it): returned
        // as a lower bound when every part was skipped.
        let mut skipped = (f64::INFINITY, Vec3::Z);
        for (j, c) in self.cache.iter().enumerate() {
            let away = q - q.clamp(c.lo, c.hi);
            let d2 = away.length_squared();
            let limit = best.distance.min(cutoff);
            if d2 > 0.0 && (limit <= 0.0 || d2 >= limit * limit) {
                if d2 < skipped.0 {
                    skipped = (d2, away);
                }
                continue;
            }
            let d = self.part_distance(j, p, offset);
            if d.distance < best.distance {
                best = d;
            }
        }
        if best.distance.is_finite() {
            best
        } else {
            SignedDistance {
                distance: skipped.0.sqrt(),
                gradient: skipped.1.normalize_or(Vec3::Z),
            }
        }
    }
}

/// What [`Obstacle`] precomputes per part.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PartCache {
    lo: Vec3,
    hi: Vec3,
    cos_sin: (f64, f64),
}

/// An obstacle as the vehicle senses it at one instant (from its centre).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensedObstacle {
    /// Index into [`World::obstacles`].
    pub index: usize,
    /// Distance η_i (m) from the vehicle centre to the surface, negative inside.
    pub distance: f64,
    /// Outward unit gradient ∇η_i.
    pub gradient: Vec3,
    /// Obstacle velocity v_ob,i (m/s).
    pub velocity: Vec3,
}

/// Result of the body-to-obstacle distance query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyDistance {
    /// η_min (m): distance from the body box to the nearest obstacle; ≤ 0 is a contact
    /// (negative values are penetration depths).
    pub distance: f64,
    /// Index of the nearest obstacle, if any obstacle exists.
    pub obstacle: Option<usize>,
}

/// All obstacles of a scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct World {
    /// The obstacles, in scene order.
    pub obstacles: Vec<Obstacle>,
}

impl World {
    /// A world with the given obstacles.
    pub fn new(obstacles: Vec<Obstacle>) -> Self {
        World { obstacles }
    }

    /// Signed distance (m) from `p` to the nearest obstacle at time `t` (s), with the outward
    /// gradient; `None` when the world is empty. Optionally restricted to known obstacles.
    pub fn nearest(&self, p: Vec3, t: f64, known_only: bool) -> Option<SignedDistance> {
        let mut best: Option<SignedDistance> = None;
        for ob in &self.obstacles {
            if known_only && !ob.known {
                continue;
            }
            let offset = ob.motion.displacement(t);
            let cutoff = best.map_or(f64::INFINITY, |b| b.distance);
            let d = ob.signed_distance_at(p, offset, cutoff);
            if best.is_none_or(|b| d.distance < b.distance) {
                best = Some(d);
            }
        }
        best
    }

    /// Fills `out` with every obstacle whose surface is within `range` (m) of the vehicle centre
    /// `p` at time `t` (s): its η_i, ∇η_i and velocity. Reuses `out`'s allocation.
    pub fn sense(&self, p: Vec3, t: f64, range: f64, out: &mut Vec<SensedObstacle>) {
        out.clear();
        for (index, ob) in self.obstacles.iter().enumerate() {
            let offset = ob.motion.displacement(t);
            let centre = ob.bound_center + offset;
            if (p - centre).length() - ob.bound_radius > range {
                continue;
            }
            let d = ob.signed_distance_at(p, offset, range);
            if d.distance <= range {
                out.push(SensedObstacle {
                    index,
                    distance: d.distance,
                    gradient: d.gradient,
                    velocity: ob.motion.velocity(t),
                });
            }
        }
    }

    /// η_min: distance (m) from a body box (half extents `half`, m) at position `pos` (m) with
    /// attitude `rot` to the nearest obstacle at time `t` (s); negative when overlapping.
    ///
    /// A convenience over [`World::query`] (which the closed loop uses with reused buffers).
    pub fn body_distance(&self, pos: Vec3, rot: Quat, half: Vec3, t: f64) -> BodyDistance {
        let mut sensed = Vec::new();
        let mut scratch = Vec::new();
        self.query(pos, rot, half, t, 0.0, &mut sensed, &mut scratch)
    }

    /// The per-step query of the closed loop, in one pass over the obstacles: fills `sensed`
    /// like [`World::sense`] and returns η_min like [`World::body_distance`], computing each
    /// primitive's distance from the vehicle centre once for both. The exact body-box distance
    /// runs only for primitives that can beat the best value found so far, nearest first;
    /// `scratch` holds those candidates (both buffers keep their allocation between calls).
    #[allow(clippy::too_many_arguments)]
    pub fn query(
        &self,
        pos: Vec3,
        rot: Quat,
        half: Vec3,
        t: f64,
        range: f64,
        sensed: &mut Vec<SensedObstacle>,
        scratch: &mut Vec<(f64, usize, usize)>,
    ) -> BodyDistance {
        self.query_exact_below(pos, rot, half, t, range, f64::INFINITY, sensed, scratch)
    }

    /// As [`World::query`], but η_min is computed exactly only where it is below `exact_below`
    /// (m): the exact body-box distances stop at the first candidate whose lower bound (centre
    /// distance minus the body's circumscribed radius) reaches `exact_below`. When the result is
    /// below `exact_below` it is bit-identical to [`World::query`]'s; otherwise it is a lower
    /// bound on η_min that is at least `exact_below`, with `obstacle` possibly `None`. The
    /// sensed obstacles are the same. A summary-only flight passes the smallest η_min so far
    /// (or 0 if larger), so that the exact query runs only when the step may be a contact or a
    /// new minimum.
    #[allow(clippy::too_many_arguments)]
    pub fn query_exact_below(
        &self,
        pos: Vec3,
        rot: Quat,
        half: Vec3,
        t: f64,
        range: f64,
        exact_below: f64,
        sensed: &mut Vec<SensedObstacle>,
        scratch: &mut Vec<(f64, usize, usize)>,
    ) -> BodyDistance {
        let body_radius = half.length();
        // Broad phase: a primitive whose centre distance is above `range + body_radius` is
        // neither sensed nor, once some primitive is within `range` of the centre, a candidate
        // for η_min (its lower bound exceeds that primitive's upper bound). The pass prunes
        // such primitives by their obstacle's bounding sphere and their own bounding box, and
        // is repeated without pruning when nothing is within `range`: the result is the same,
        // bit for bit, as without the broad phase.
        let prune = range + body_radius;
        let mut upper = self.centre_pass(pos, body_radius, t, range, prune, sensed, scratch);
        if upper > range {
            upper = self.centre_pass(pos, body_radius, t, range, f64::INFINITY, sensed, scratch);
        }
        scratch.retain(|c| c.0 < upper);
        scratch.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut best = BodyDistance {
            distance: upper,
            obstacle: None,
        };
        let axes = crate::math::Mat3::from_quat(rot);
        let mut exact = f64::INFINITY;
        for &(lower, i, j) in scratch.iter() {
            if lower >= exact {
                break;
            }
            if lower >= exact_below {
                // Every part not measured yet is at least `lower` away, and `lower < exact`: so
                // η_min >= `lower` >= `exact_below`.
                best = BodyDistance {
                    distance: lower,
                    obstacle: None,
                };
                break;
            }
            let ob = &self.obstacles[i];
            let offset = ob.motion.displacement(t);
            let centre = ob.part_distance(j, pos, offset);
            let d = ob.parts[j].box_distance_from_centre(
                offset,
                half,
                pos,
                rot,
                &axes,
                centre,
                ob.cache[j].cos_sin,
                exact,
            );
            if d < exact {
                exact = d;
                best = BodyDistance {
                    distance: d,
                    obstacle: Some(i),
                };
            }
        }
        best
    }

    /// One pass of [`World::query_exact_below`] over the primitives: fills `sensed` (every
    /// obstacle within `range`, m) and `scratch` (per primitive: centre distance minus
    /// `body_radius`, obstacle, part), skipping primitives whose bounding sphere or box is
    /// farther than `prune` (m) from `pos`; returns the smallest centre distance found (m).
    #[allow(clippy::too_many_arguments)]
    fn centre_pass(
        &self,
        pos: Vec3,
        body_radius: f64,
        t: f64,
        range: f64,
        prune: f64,
        sensed: &mut Vec<SensedObstacle>,
        scratch: &mut Vec<(f64, usize, usize)>,
    ) -> f64 {
        sensed.clear();
        scratch.clear();
        let mut upper = f64::INFINITY;
        let prune2 = prune * prune;
        for (i, ob) in self.obstacles.iter().enumerate() {
            let offset = ob.motion.displacement(t);
            if (pos - (ob.bound_center + offset)).length() - ob.bound_radius > prune {
                continue;
            }
            let q = pos - offset;
            let mut nearest = SignedDistance {
                distance: f64::INFINITY,
                gradient: Vec3::Z,
            };
            for (j, c) in ob.cache.iter().enumerate() {
                let box2 = (q - q.clamp(c.lo, c.hi)).length_squared();
                if box2 > prune2 {
                    continue;
                }
                // A part whose box is no nearer than its obstacle's nearest part so far, and at
                // least `body_radius` beyond the nearest centre distance so far, changes neither
                // the sensed distance nor `upper`, and its candidate would be dropped below.
                if box2 > 0.0 {
                    let b = box2.sqrt();
                    if b >= nearest.distance && b - body_radius >= upper {
                        continue;
                    }
                }
                let d = ob.part_distance(j, pos, offset);
                if d.distance < nearest.distance {
                    nearest = d;
                }
                upper = upper.min(d.distance);
                scratch.push((d.distance - body_radius, i, j));
            }
            if nearest.distance <= range {
                sensed.push(SensedObstacle {
                    index: i,
                    distance: nearest.distance,
                    gradient: nearest.gradient,
                    velocity: ob.motion.velocity(t),
                });
            }
        }
        upper
    }

    /// The world as the planner sees it: known obstacles at their rest positions (t = 0).
    ///
    /// Building it flattens the known obstacles' parts into one array (O(parts)); a uniform
    /// grid over them is added lazily once the query has been used often enough to pay for it
    /// (see [`KnownWorld`]).
    pub fn known(&self) -> KnownWorld<'_> {
        let mut parts = Vec::new();
        for ob in self.obstacles.iter().filter(|o| o.known) {
            let offset = ob.motion.displacement(0.0);
            for (prim, c) in ob.parts.iter().zip(&ob.cache) {
                parts.push(KnownPart {
                    lo: c.lo + offset,
                    hi: c.hi + offset,
                    offset,
                    cos_sin: c.cos_sin,
                    prim: prim.clone(),
                });
            }
        }
        KnownWorld {
            world: self,
            parts,
            queries: AtomicU32::new(0),
            grid: OnceLock::new(),
        }
    }
}

/// A known part, placed at t = 0: its bounding box (m, displaced) and what the exact distance
/// needs.
#[derive(Clone, Debug)]
struct KnownPart {
    lo: Vec3,
    hi: Vec3,
    offset: Vec3,
    cos_sin: (f64, f64),
    prim: Primitive,
}

impl KnownPart {
    /// Squared distance (m²) from `p` to the part's bounding box: a lower bound on the part's
    /// distance squared (0 inside the box).
    #[inline]
    fn box_d2(&self, p: Vec3) -> f64 {
        (p - p.clamp(self.lo, self.hi)).length_squared()
    }

    /// Exact signed distance (m) of `p` from the part.
    #[inline]
    fn distance(&self, p: Vec3) -> f64 {
        self.prim
            .signed_distance_rotated(p, self.offset, self.cos_sin)
            .distance
    }
}

/// Queries after which [`KnownWorld`] builds its grid. A plan of the office scene makes a few
/// thousand; the grid costs about as much to build as a few thousand full scans of the parts,
/// and each later query costs a fraction of one.
const GRID_AFTER_QUERIES: u32 = 4096;

/// Edge of a grid cell (m).
const GRID_CELL: f64 = 0.5;

/// Reach (m) of the candidate lists: a cell lists every part whose bounding box is within this
/// of the cell, so any distance up to it found among the candidates is the exact minimum.
const GRID_REACH: f64 = 0.5;

/// Largest number of cells the grid may have; a wider world keeps the plain scan.
const GRID_MAX_CELLS: usize = 1 << 20;

/// Uniform grid over the known parts, candidate lists in one array (CSR layout).
#[derive(Clone, Debug)]
struct Grid {
    origin: Vec3,
    dims: [usize; 3],
    /// `start[c]..start[c + 1]` indexes `items` for cell `c`.
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Grid {
    /// The grid over `parts`, or `None` when it would exceed [`GRID_MAX_CELLS`].
    fn build(parts: &[KnownPart]) -> Option<Grid> {
        let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
        for p in parts {
            lo = lo.min(p.lo);
            hi = hi.max(p.hi);
        }
        let origin = lo - Vec3::splat(GRID_REACH);
        let extent = (hi + Vec3::splat(GRID_REACH) - origin) / GRID_CELL;
        if !extent.is_finite() {
            return None;
        }
        let dims = [0, 1, 2].map(|k| (extent[k].ceil() as usize).max(1));
        let cells = dims[0].checked_mul(dims[1])?.checked_mul(dims[2])?;
        if cells > GRID_MAX_CELLS || parts.len() > u32::MAX as usize {
            return None;
        }
        let cell_range = |p: &KnownPart| {
            let a = ((p.lo - Vec3::splat(GRID_REACH) - origin) / GRID_CELL).floor();
            let b = ((p.hi + Vec3::splat(GRID_REACH) - origin) / GRID_CELL).floor();
            [0, 1, 2].map(|k| {
                let top = dims[k] as f64 - 1.0;
                (a[k].clamp(0.0, top) as usize, b[k].clamp(0.0, top) as usize)
            })
        };
        // Whether cell (i, j, k) is within GRID_REACH of the part's box.
        let near = |p: &KnownPart, i: usize, j: usize, k: usize| {
            let c_lo = origin + Vec3::new(i as f64, j as f64, k as f64) * GRID_CELL;
            let c_hi = c_lo + Vec3::splat(GRID_CELL);
            let gap = (p.lo - c_hi).max(c_lo - p.hi).max(Vec3::ZERO);
            gap.length_squared() <= GRID_REACH * GRID_REACH
        };
        let mut count = vec![0u32; cells + 1];
        let visit = |f: &mut dyn FnMut(usize, usize)| {
            for (n, p) in parts.iter().enumerate() {
                let r = cell_range(p);
                for k in r[2].0..=r[2].1 {
                    for j in r[1].0..=r[1].1 {
                        for i in r[0].0..=r[0].1 {
                            if near(p, i, j, k) {
                                f((k * dims[1] + j) * dims[0] + i, n);
                            }
                        }
                    }
                }
            }
        };
        visit(&mut |c, _| count[c + 1] += 1);
        for c in 0..cells {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; count[cells] as usize];
        visit(&mut |c, n| {
            items[fill[c] as usize] = n as u32;
            fill[c] += 1;
        });
        Some(Grid {
            origin,
            dims,
            start: count,
            items,
        })
    }

    /// Candidate parts of the cell containing `p`; `None` outside the grid (or for NaN).
    #[inline]
    fn candidates(&self, p: Vec3) -> Option<&[u32]> {
        let g = (p - self.origin) / GRID_CELL;
        let mut idx = [0usize; 3];
        for k in 0..3 {
            // Also false for NaN.
            if !(g[k] >= 0.0 && g[k] < self.dims[k] as f64) {
                return None;
            }
            idx[k] = g[k] as usize;
        }
        let c = (idx[2] * self.dims[1] + idx[1]) * self.dims[0] + idx[0];
        Some(&self.items[self.start[c] as usize..self.start[c + 1] as usize])
    }
}

/// The known obstacles of a [`World`] at t = 0, as a [`ClearanceQuery`] for the planner and for
/// the D_s of thesis eq. (5.14).
///
/// The clearance is the minimum over the known parts of their exact signed distance, the same
/// value the obstacle-by-obstacle scan of [`World::nearest`] gives. Parts whose bounding box is
/// farther than the best distance so far are skipped; after 4096 queries a uniform grid of
/// 0.5 m cells is built, each cell listing the parts whose box is within a reach of 0.5 m of
/// it, and a query scans only its cell's list: when the best distance found there is at most
/// the reach no other part can be nearer, otherwise (or outside the
/// grid) it scans every part. Holds a borrow of the world; `Send + Sync` (the grid is built
/// once, by whichever thread gets there first, and gives the same clearances as the scan).
#[derive(Debug)]
pub struct KnownWorld<'a> {
    world: &'a World,
    parts: Vec<KnownPart>,
    /// Queries so far (a heuristic for when the grid pays off: relaxed, races only move the
    /// moment the grid is built, never a result).
    queries: AtomicU32,
    grid: OnceLock<Option<Grid>>,
}

impl Clone for KnownWorld<'_> {
    fn clone(&self) -> Self {
        KnownWorld {
            world: self.world,
            parts: self.parts.clone(),
            queries: AtomicU32::new(self.queries.load(Ordering::Relaxed)),
            grid: self.grid.clone(),
        }
    }
}

impl KnownWorld<'_> {
    /// The world this view was taken of.
    pub fn world(&self) -> &World {
        self.world
    }

    /// Minimum exact distance over the parts listed by `idx` (all parts when `None`), skipping
    /// parts whose bounding box cannot beat the best so far.
    #[inline]
    fn scan(&self, p: Vec3, idx: Option<&[u32]>) -> f64 {
        let mut best = f64::INFINITY;
        let mut visit = |part: &KnownPart| {
            let d2 = part.box_d2(p);
            if d2 > 0.0 && (best <= 0.0 || d2 >= best * best) {
                return;
            }
            let d = part.distance(p);
            if d < best {
                best = d;
            }
        };
        match idx {
            Some(list) => list.iter().for_each(|&i| visit(&self.parts[i as usize])),
            None => self.parts.iter().for_each(visit),
        }
        best
    }
}

impl ClearanceQuery for KnownWorld<'_> {
    fn clearance(&self, p: Vec3) -> f64 {
        let grid = match self.grid.get() {
            Some(g) => g.as_ref(),
            None => {
                let n = self.queries.load(Ordering::Relaxed) + 1;
                self.queries.store(n, Ordering::Relaxed);
                if n >= GRID_AFTER_QUERIES {
                    self.grid.get_or_init(|| Grid::build(&self.parts)).as_ref()
                } else {
                    None
                }
            }
        };
        if let Some(list) = grid.and_then(|g| g.candidates(p)) {
            let d = self.scan(p, Some(list));
            if d <= GRID_REACH {
                return d;
            }
        }
        self.scan(p, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat3;

    #[test]
    fn sensing_keeps_only_obstacles_in_range() {
        let w = World::new(vec![
            Obstacle::new(
                "near",
                vec![Primitive::Sphere {
                    center: Vec3::new(1.0, 0.0, 0.0),
                    radius: 0.5,
                }],
                true,
                Motion::Static,
            ),
            Obstacle::new(
                "far",
                vec![Primitive::Sphere {
                    center: Vec3::new(10.0, 0.0, 0.0),
                    radius: 0.5,
                }],
                true,
                Motion::Static,
            ),
        ]);
        let mut out = Vec::new();
        w.sense(Vec3::ZERO, 0.0, 2.0, &mut out);
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].index, 0);
        assert!((out[0].distance - 0.5).abs() < 1e-12);
        assert!((out[0].gradient - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-12);
    }

    /// A seeded clutter of every primitive kind (yawed boxes included), one obstacle unknown and
    /// one moving (the planner sees it where it is at t = 0).
    fn clutter() -> World {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut obstacles = Vec::new();
        for i in 0..45 {
            let center = Vec3::new(
                rng.random_range(0.0..12.0),
                rng.random_range(0.0..9.0),
                rng.random_range(0.0..4.0),
            );
            let part = match i % 3 {
                0 => Primitive::Cuboid {
                    center,
                    half: Vec3::new(
                        rng.random_range(0.05..1.5),
                        rng.random_range(0.05..1.5),
                        rng.random_range(0.05..2.0),
                    ),
                    yaw: rng.random_range(-3.0..3.0),
                },
                1 => Primitive::Sphere {
                    center,
                    radius: rng.random_range(0.1..1.2),
                },
                _ => Primitive::Cylinder {
                    center,
                    radius: rng.random_range(0.05..0.8),
                    half_height: rng.random_range(0.2..2.0),
                },
            };
            let extra = Primitive::Sphere {
                center: center + Vec3::new(0.4, 0.0, 0.3),
                radius: 0.2,
            };
            let motion = if i == 5 {
                Motion::Waypoints {
                    times: vec![0.0, 1.0],
                    offsets: vec![Vec3::new(0.3, -0.2, 0.0), Vec3::new(1.0, 0.0, 0.0)],
                }
            } else {
                Motion::Static
            };
            obstacles.push(Obstacle::new(
                format!("o{i}"),
                vec![part, extra],
                i != 9,
                motion,
            ));
        }
        World::new(obstacles)
    }

    #[test]
    fn given_many_queries_then_the_known_view_with_its_grid_equals_the_obstacle_scan_bit_for_bit() {
        use crate::planning::ClearanceQuery;
        use rand::{RngExt, SeedableRng};
        // GIVEN a cluttered world and its known view
        let world = clutter();
        let known = world.known();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        // WHEN queried at points inside, near and far outside the clutter, before and after the
        // grid is built
        let n = 4 * GRID_AFTER_QUERIES as usize;
        for q in 0..n {
            let p = if q % 10 == 0 {
                Vec3::new(
                    rng.random_range(-30.0..40.0),
                    rng.random_range(-30.0..40.0),
                    rng.random_range(-20.0..20.0),
                )
            } else {
                Vec3::new(
                    rng.random_range(-1.0..13.0),
                    rng.random_range(-1.0..10.0),
                    rng.random_range(-1.0..5.0),
                )
            };
            // THEN the clearance is exactly the minimum over the known obstacles
            let expected = world.nearest(p, 0.0, true).unwrap().distance;
            assert_eq!(
                known.clearance(p).to_bits(),
                expected.to_bits(),
                "query {q} at {p}"
            );
        }
        assert!(
            matches!(known.grid.get(), Some(Some(_))),
            "the grid was built"
        );
    }

    #[test]
    fn given_no_known_obstacle_then_the_clearance_is_infinite() {
        use crate::planning::ClearanceQuery;
        let mut world = clutter();
        for ob in &mut world.obstacles {
            ob.known = false;
        }
        let known = world.known();
        for _ in 0..2 * GRID_AFTER_QUERIES {
            assert_eq!(known.clearance(Vec3::new(1.0, 2.0, 3.0)), f64::INFINITY);
        }
    }

    /// A random attitude (unit quaternion from a seeded normal draw).
    fn random_attitude(rng: &mut rand_chacha::ChaCha8Rng) -> Quat {
        use rand::RngExt;
        let q = Quat::from_xyzw(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if q.length() < 1e-3 {
            Quat::IDENTITY
        } else {
            q.normalize()
        }
    }

    #[test]
    fn given_random_poses_then_the_closed_loop_query_gives_the_gjk_distance_and_the_full_scan() {
        use rand::{RngExt, SeedableRng};
        // GIVEN the cluttered world and the vehicle's body box
        let world = clutter();
        let half = Vec3::new(0.175, 0.15, 0.02);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (mut sensed, mut scratch, mut full) = (Vec::new(), Vec::new(), Vec::new());
        let mut level = 0;
        for q in 0..20_000 {
            // WHEN queried at random poses in and around the clutter (every fourth one level
            // and yaw-aligned, the case the closed loop meets beside walls and above roofs)
            let pos = Vec3::new(
                rng.random_range(-2.0..14.0),
                rng.random_range(-2.0..11.0),
                rng.random_range(-1.0..6.0),
            );
            let rot = if q % 4 == 0 {
                level += 1;
                Quat::IDENTITY
            } else {
                random_attitude(&mut rng)
            };
            let t = rng.random_range(0.0..1.5);
            let range = [0.0, 1.0, 3.0][q % 3];
            let body = world.query(pos, rot, half, t, range, &mut sensed, &mut scratch);
            // THEN η_min is the minimum of GJK's box distance over every primitive, from the
            // obstacle that attains it, within GJK's own accuracy: parry stops at a relative
            // gap of √(100 ε) ≈ 1.5e-7, and on a cylinder's curved side two runs from different
            // start directions differ by up to about 5e-6 of the distance (either one lower,
            // equally often; 4 % of these queries differ by more than 1e-9)
            let (want, who) = world
                .obstacles
                .iter()
                .enumerate()
                .flat_map(|(i, ob)| {
                    ob.parts().iter().map(move |p| {
                        (p.box_distance(ob.motion.displacement(t), half, pos, rot), i)
                    })
                })
                .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
            assert!(
                (body.distance - want).abs() <= 1e-5 * (1.0 + want.abs()),
                "query {q}: {} against {want}",
                body.distance
            );
            let ob = &world.obstacles[body.obstacle.expect("an obstacle")];
            let d_who = ob
                .parts()
                .iter()
                .map(|p| p.box_distance(ob.motion.displacement(t), half, pos, rot))
                .fold(f64::INFINITY, f64::min);
            assert!(
                (d_who - want).abs() <= 1e-5 * (1.0 + want.abs()),
                "query {q}: obstacle {who} is nearest"
            );
            // AND the sensed obstacles are exactly those of the plain scan
            world.sense(pos, t, range, &mut full);
            assert_eq!(sensed, full, "query {q} at {pos}, range {range}");
        }
        assert_eq!(level, 5_000);
    }

    #[test]
    fn given_an_overlap_then_the_query_reports_the_penetration_as_gjk_does() {
        // GIVEN a box wall and the body pushed 5 cm into it, level and tilted
        let wall = Primitive::Cuboid {
            center: Vec3::new(2.0, 0.0, 1.0),
            half: Vec3::new(0.1, 2.0, 1.0),
            yaw: 0.0,
        };
        let world = World::new(vec![Obstacle::new(
            "wall",
            vec![wall.clone()],
            true,
            Motion::Static,
        )]);
        let half = Vec3::new(0.175, 0.15, 0.02);
        for rot in [
            Quat::IDENTITY,
            Quat::from_rotation_y(0.4) * Quat::from_rotation_z(0.3),
        ] {
            let pos = Vec3::new(1.9 - 0.175 + 0.05, 0.0, 1.0);
            let d = world.body_distance(pos, rot, half, 0.0);
            let want = wall.box_distance(Vec3::ZERO, half, pos, rot);
            // THEN η_min is negative and equals the GJK/EPA value
            assert!(d.distance < 0.0);
            assert!(
                (d.distance - want).abs() < 1e-9,
                "{} against {want}",
                d.distance
            );
        }
    }

    #[test]
    fn given_a_body_beside_a_wall_or_above_a_roof_then_eta_min_is_exact_to_rounding() {
        use rand::{RngExt, SeedableRng};
        // GIVEN a yawed box building (face at x' = 1 in its own frame, roof at z = 3)
        let yaw: f64 = 0.3;
        let building = Primitive::Cuboid {
            center: Vec3::new(0.0, 0.0, 1.5),
            half: Vec3::new(1.0, 2.0, 1.5),
            yaw,
        };
        let world = World::new(vec![Obstacle::new(
            "b",
            vec![building],
            true,
            Motion::Static,
        )]);
        let half = Vec3::new(0.175, 0.15, 0.02);
        let (c, s) = (yaw.cos(), yaw.sin());
        let (normal, along) = (Vec3::new(c, s, 0.0), Vec3::new(-s, c, 0.0));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for _ in 0..2_000 {
            // WHEN the body, tilted a little, is beside the face or above the roof
            let tilt = Quat::from_rotation_z(rng.random_range(-3.0..3.0))
                * Quat::from_rotation_x(rng.random_range(-0.3..0.3))
                * Quat::from_rotation_y(rng.random_range(-0.3..0.3));
            let r = Mat3::from_quat(tilt);
            let gap = rng.random_range(0.01..2.5);
            let beside = normal * (1.0 + gap)
                + along * rng.random_range(-1.5..1.5)
                + Vec3::Z * rng.random_range(0.4..2.6);
            let above = normal * rng.random_range(-0.6..0.6)
                + along * rng.random_range(-1.6..1.6)
                + Vec3::Z * (3.0 + gap);
            for (pos, n) in [(beside, normal), (above, Vec3::Z)] {
                let reach = (r.transpose() * n).abs().dot(half);
                let d = world.body_distance(pos, tilt, half, 0.0).distance;
                // THEN η_min is the gap less the body's reach along the face normal
                let want = gap - reach;
                if want > 0.0 {
                    assert!((d - want).abs() < 1e-12, "{d} against {want}");
                }
            }
        }
    }

    #[test]
    fn given_a_body_beside_a_pole_or_a_building_corner_then_eta_min_is_the_footprint_distance() {
        use rand::{RngExt, SeedableRng};
        let half = Vec3::new(0.175, 0.15, 0.02);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        // GIVEN a pole (vertical cylinder, radius 0.1 m, 0..3 m high) and a yawed building
        let pole = Primitive::Cylinder {
            center: Vec3::new(0.0, 0.0, 1.5),
            radius: 0.1,
            half_height: 1.5,
        };
        let building = Primitive::Cuboid {
            center: Vec3::new(0.0, 0.0, 1.5),
            half: Vec3::new(1.0, 0.6, 1.5),
            yaw: 0.4,
        };
        for _ in 0..2_000 {
            // WHEN a level, yawed body is beside the pole at mid height
            let yaw = rng.random_range(-3.0..3.0);
            let rot = Quat::from_rotation_z(yaw);
            let bearing: f64 = rng.random_range(-3.0..3.0);
            let pos = Vec3::new(bearing.cos(), bearing.sin(), 0.0) * rng.random_range(0.35..2.0)
                + Vec3::Z * rng.random_range(0.5..2.5);
            let world = World::new(vec![Obstacle::new(
                "pole",
                vec![pole.clone()],
                true,
                Motion::Static,
            )]);
            let d = world.body_distance(pos, rot, half, 0.0).distance;
            // THEN η_min is the distance from the pole's axis to the body's rectangle, less the
            // radius, to rounding (GJK alone is good to about 1e-7 of the distance)
            let local = rot.inverse() * (Vec3::new(0.0, 0.0, pos.z) - pos);
            let gap =
                Vec3::new(local.x.abs() - half.x, local.y.abs() - half.y, 0.0).max(Vec3::ZERO);
            let want = gap.length() - 0.1;
            assert!(want > 0.0);
            assert!((d - want).abs() < 1e-12, "{d} against {want}");
            // AND beside the building, tilted too, η_min agrees with GJK and with a dense
            // sampling of the body's surface (an upper bound)
            let tilt = rot
                * Quat::from_rotation_x(rng.random_range(-0.4..0.4))
                * Quat::from_rotation_y(rng.random_range(-0.4..0.4));
            let corner = Vec3::new(
                0.4f64.cos() * 1.0 - 0.4f64.sin() * 0.6,
                0.4f64.sin() * 1.0 + 0.4f64.cos() * 0.6,
                0.0,
            );
            let out = corner.normalize();
            let p = corner
                + out * rng.random_range(0.3..1.2)
                + Vec3::new(-out.y, out.x, 0.0) * rng.random_range(-0.3..0.3)
                + Vec3::Z * rng.random_range(0.5..2.5);
            let world = World::new(vec![Obstacle::new(
                "b",
                vec![building.clone()],
                true,
                Motion::Static,
            )]);
            let d = world.body_distance(p, tilt, half, 0.0).distance;
            let gjk = building.box_distance(Vec3::ZERO, half, p, tilt);
            assert!(
                (d - gjk).abs() <= 1e-5 * (1.0 + gjk.abs()),
                "{d} against GJK {gjk}"
            );
            let mut sampled = f64::INFINITY;
            for i in 0..=20 {
                for j in 0..=20 {
                    for k in [-1.0, 1.0] {
                        let u = Vec3::new(
                            half.x * (i as f64 / 10.0 - 1.0),
                            half.y * (j as f64 / 10.0 - 1.0),
                            half.z * k,
                        );
                        let q = p + tilt * u;
                        sampled = sampled.min(building.signed_distance(q, Vec3::ZERO).distance);
                    }
                }
            }
            assert!(
                d <= sampled + 1e-12,
                "{d} above a sampled distance {sampled}"
            );
        }
    }

    #[test]
    fn given_a_body_under_the_edge_of_a_table_top_then_eta_min_is_the_corner_gap() {
        use rand::{RngExt, SeedableRng};
        // GIVEN a yawed table top, 1.4 × 1.0 × 0.04 m at 0.73 m
        let yaw: f64 = 0.3;
        let top = Primitive::Cuboid {
            center: Vec3::new(1.0, 2.0, 0.73),
            half: Vec3::new(0.7, 0.5, 0.02),
            yaw,
        };
        let world = World::new(vec![Obstacle::new(
            "table",
            vec![top],
            true,
            Motion::Static,
        )]);
        let half = Vec3::new(0.175, 0.15, 0.02);
        let (c, s) = (yaw.cos(), yaw.sin());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        for _ in 0..2_000 {
            // WHEN the body, yawed with the table, is below and beside its long edge
            let (gy, gz) = (rng.random_range(0.001..0.5), rng.random_range(0.001..0.5));
            let x = rng.random_range(-0.5..0.5);
            let local = Vec3::new(x, 0.5 + 0.15 + gy, -0.02 - 0.02 - gz);
            let pos = Vec3::new(1.0, 2.0, 0.73)
                + Vec3::new(
                    c * local.x - s * local.y,
                    s * local.x + c * local.y,
                    local.z,
                );
            let d = world
                .body_distance(pos, Quat::from_rotation_z(yaw), half, 0.0)
                .distance;
            // THEN η_min is the gap between the two edges, to rounding
            let want = gy.hypot(gz);
            assert!((d - want).abs() < 1e-12, "{d} against {want}");
        }
    }
}
