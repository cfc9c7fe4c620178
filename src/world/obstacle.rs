//! Obstacles: unions of primitives (convex ones and triangle meshes) moving as one rigid translation, with the per-part
//! data the queries use (bounding boxes, the yaw's cosine and sine, an enclosing sphere).

use super::{Motion, Primitive, SignedDistance};
use crate::math::Vec3;

/// One obstacle: a union of primitives (convex ones and meshes) that moves as one rigid
/// translation.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// Name from the scene file (used in logs and errors).
    pub name: String,
    /// Geometry at rest (m); read it with [`Obstacle::parts`].
    pub(super) parts: Vec<Primitive>,
    /// Per part: axis-aligned box at rest (m) and `(cos, sin)` of the yaw, for the queries.
    pub(super) cache: Vec<PartCache>,
    /// Whether the planner knows about it (unknown obstacles are only sensed online).
    pub known: bool,
    /// How it moves.
    pub motion: Motion,
    /// Centre of a sphere enclosing all parts at rest (m).
    pub(super) bound_center: Vec3,
    /// Radius of that sphere (m).
    pub(super) bound_radius: f64,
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
    pub(super) fn part_distance(&self, j: usize, p: Vec3, offset: Vec3) -> SignedDistance {
        self.parts[j].signed_distance_rotated(p, offset, self.cache[j].cos_sin)
    }

    /// [`Obstacle::part_distance`], always inlined (into the closed loop's query).
    #[inline(always)]
    pub(super) fn part_distance_inline(&self, j: usize, p: Vec3, offset: Vec3) -> SignedDistance {
        self.parts[j].signed_distance_inline(p, offset, self.cache[j].cos_sin)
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
    pub(super) fn signed_distance_at(&self, p: Vec3, offset: Vec3, cutoff: f64) -> SignedDistance {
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
pub(super) struct PartCache {
    pub(super) lo: Vec3,
    pub(super) hi: Vec3,
    pub(super) cos_sin: (f64, f64),
}
