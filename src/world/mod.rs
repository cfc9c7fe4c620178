//! The world: obstacles, their motions, and the one signed-distance query that the planner,
//! the repulsive forces, the safety monitor and the contact detector all use.
//!
//! Queries take a cheap broad phase first (a bounding sphere per obstacle and per primitive)
//! and only then the exact analytic distance, so a 15-obstacle world costs well under a
//! microsecond per query.

pub mod motion;
pub mod shapes;

pub use motion::Motion;
pub use shapes::{box_sdf, Primitive, SignedDistance};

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
        sensed.clear();
        scratch.clear();
        let body_radius = half.length();
        // Upper bound on η_min: the body contains its centre, so its distance to a primitive is
        // at most the centre's distance.
        let mut upper = f64::INFINITY;
        for (i, ob) in self.obstacles.iter().enumerate() {
            let offset = ob.motion.displacement(t);
            let mut nearest = SignedDistance {
                distance: f64::INFINITY,
                gradient: Vec3::Z,
            };
            for j in 0..ob.parts.len() {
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
        scratch.retain(|c| c.0 < upper);
        scratch.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut best = BodyDistance {
            distance: upper,
            obstacle: None,
        };
        let mut exact = f64::INFINITY;
        for &(lower, i, j) in scratch.iter() {
            if lower >= exact {
                break;
            }
            let ob = &self.obstacles[i];
            let d = ob.parts[j].box_distance(ob.motion.displacement(t), half, pos, rot);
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

    /// The world as the planner sees it: known obstacles at their rest positions (t = 0).
    pub fn known(&self) -> KnownWorld<'_> {
        KnownWorld { world: self }
    }
}

/// The known obstacles of a [`World`] at t = 0, as a [`ClearanceQuery`] for the planner and for
/// the D_s of thesis eq. (5.14).
#[derive(Clone, Copy, Debug)]
pub struct KnownWorld<'a> {
    world: &'a World,
}

impl ClearanceQuery for KnownWorld<'_> {
    fn clearance(&self, p: Vec3) -> f64 {
        self.world
            .nearest(p, 0.0, true)
            .map_or(f64::INFINITY, |d| d.distance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
