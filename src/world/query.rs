//! The closed loop's per-step query: what the vehicle senses of the obstacles (each one's
//! distance from the centre, outward gradient, velocity and displacement) and η_min, the
//! distance from the body box to the nearest obstacle, in one pass with reused buffers.

use super::{SignedDistance, World};
use crate::math::{Quat, Vec3};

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
    /// Displacement of the obstacle from its scene position (m): where its motion has moved
    /// it (as sensed).
    pub displacement: Vec3,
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

/// The vehicle's body at one instant, as the closed loop's query takes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyPose {
    /// Centre of the body box (m, world).
    pub position: Vec3,
    /// Attitude, body → world.
    pub attitude: Quat,
    /// Half extents of the body box (m).
    pub half: Vec3,
    /// Time (s): where the moving obstacles are.
    pub t: f64,
}

/// Reusable buffers of [`World::query`]: per primitive, its centre distance minus the body's
/// circumscribed radius (m), its obstacle and part. Keeps its allocation between calls.
#[derive(Clone, Debug, Default)]
pub struct QueryScratch {
    candidates: Vec<(f64, usize, usize)>,
}

impl QueryScratch {
    /// Buffers sized for `world` (no allocation in the first queries).
    pub fn for_world(world: &World) -> Self {
        let parts = world.obstacles.iter().map(|o| o.parts().len()).sum();
        QueryScratch {
            candidates: Vec::with_capacity(parts),
        }
    }
}

/// What one pass of [`World::query_exact_below`] over the primitives needs besides the buffers.
struct CentrePass {
    pos: Vec3,
    body_radius: f64,
    t: f64,
    range: f64,
    prune: f64,
}

impl World {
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
                    displacement: offset,
                });
            }
        }
    }

    /// η_min: distance (m) from a body box (half extents `half`, m) at position `pos` (m) with
    /// attitude `rot` to the nearest obstacle at time `t` (s); negative when overlapping.
    ///
    /// A convenience over [`World::query`] (which the closed loop uses with reused buffers).
    pub fn body_distance(&self, pos: Vec3, rot: Quat, half: Vec3, t: f64) -> BodyDistance {
        let body = BodyPose {
            position: pos,
            attitude: rot,
            half,
            t,
        };
        self.query(&body, 0.0, &mut Vec::new(), &mut QueryScratch::default())
    }

    /// The per-step query of the closed loop, in one pass over the obstacles: fills `sensed`
    /// like [`World::sense`] (every obstacle within `range`, m, of the body's centre) and returns
    /// η_min like [`World::body_distance`], computing each primitive's distance from the
    /// vehicle centre once for both. The exact body-box distance runs only for primitives that
    /// can beat the best value found so far, nearest first; `scratch` holds those candidates
    /// (both buffers keep their allocation between calls).
    pub fn query(
        &self,
        body: &BodyPose,
        range: f64,
        sensed: &mut Vec<SensedObstacle>,
        scratch: &mut QueryScratch,
    ) -> BodyDistance {
        self.query_exact_below(body, range, f64::INFINITY, sensed, scratch)
    }

    /// As [`World::query`], but η_min is computed exactly only where it is below `exact_below`
    /// (m): the exact body-box distances stop at the first candidate whose lower bound (centre
    /// distance minus the body's circumscribed radius) reaches `exact_below`. When the result is
    /// below `exact_below` it is bit-identical to [`World::query`]'s; otherwise it is a lower
    /// bound on η_min that is at least `exact_below`, with `obstacle` possibly `None`. The
    /// sensed obstacles are the same. A summary-only flight passes the smallest η_min so far
    /// (or 0 if larger), so that the exact query runs only when the step may be a contact or a
    /// new minimum.
    pub fn query_exact_below(
        &self,
        body: &BodyPose,
        range: f64,
        exact_below: f64,
        sensed: &mut Vec<SensedObstacle>,
        scratch: &mut QueryScratch,
    ) -> BodyDistance {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (just checked).
            return unsafe { self.query_avx(body, range, exact_below, sensed, scratch) };
        }
        self.query_any(body, range, exact_below, sensed, scratch)
    }

    /// [`World::query_exact_below`] compiled for AVX's three-operand instructions (no fused
    /// multiply-add: the same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn query_avx(
        &self,
        body: &BodyPose,
        range: f64,
        exact_below: f64,
        sensed: &mut Vec<SensedObstacle>,
        scratch: &mut QueryScratch,
    ) -> BodyDistance {
        self.query_any(body, range, exact_below, sensed, scratch)
    }

    /// The body of [`World::query_exact_below`], inlined into its variants.
    #[inline(always)]
    fn query_any(
        &self,
        body: &BodyPose,
        range: f64,
        exact_below: f64,
        sensed: &mut Vec<SensedObstacle>,
        scratch: &mut QueryScratch,
    ) -> BodyDistance {
        let BodyPose {
            position: pos,
            attitude: rot,
            half,
            t,
        } = *body;
        let body_radius = half.length();
        let scratch = &mut scratch.candidates;
        // Broad phase: a primitive whose centre distance is above `range + body_radius` is
        // neither sensed nor, once some primitive is within `range` of the centre, a candidate
        // for η_min (its lower bound exceeds that primitive's upper bound). The pass prunes
        // such primitives by their obstacle's bounding sphere and their own bounding box, and
        // is repeated without pruning when nothing is within `range`: the result is the same,
        // bit for bit, as without the broad phase.
        let mut pass = CentrePass {
            pos,
            body_radius,
            t,
            range,
            prune: range + body_radius,
        };
        let mut upper = self.centre_pass(&pass, sensed, scratch);
        if upper > range {
            pass.prune = f64::INFINITY;
            upper = self.centre_pass(&pass, sensed, scratch);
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
    #[inline(always)]
    fn centre_pass(
        &self,
        pass: &CentrePass,
        sensed: &mut Vec<SensedObstacle>,
        scratch: &mut Vec<(f64, usize, usize)>,
    ) -> f64 {
        let CentrePass {
            pos,
            body_radius,
            t,
            range,
            prune,
        } = *pass;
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
                let d = ob.part_distance_inline(j, pos, offset);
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
                    displacement: offset,
                });
            }
        }
        upper
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat3;
    use crate::world::test_support::clutter;
    use crate::world::{Motion, Obstacle, Primitive};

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
        let (mut sensed, mut scratch, mut full) = (Vec::new(), QueryScratch::default(), Vec::new());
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
            let pose = BodyPose {
                position: pos,
                attitude: rot,
                half,
                t,
            };
            let body = world.query(&pose, range, &mut sensed, &mut scratch);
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
