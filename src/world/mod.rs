//! The world: obstacles ([`Obstacle`], in [`obstacle`]), their motions ([`motion`]) and shapes
//! ([`shapes`]), the closed loop's per-step query ([`query`]: what the vehicle senses and the
//! body's distance η_min) and the planner's view of the known obstacles ([`known`]). One
//! signed-distance query underlies them all: the planner, the repulsive forces, the safety
//! monitor and the contact detector use it alike.
//!
//! Queries take a cheap broad phase first (a bounding box per primitive; for the planner's
//! [`KnownWorld`] also a uniform grid of candidate lists) and only then the exact analytic
//! distance, so a query costs tens of nanoseconds even among 60 obstacles.

pub mod bvh;
pub mod known;
pub mod mesh;
pub mod motion;
pub mod obstacle;
pub mod query;
pub mod raycast;
pub mod shapes;

pub use known::KnownWorld;
pub use mesh::{Mesh, MeshError, MeshSource, TriMesh};
pub use motion::Motion;
pub use obstacle::Obstacle;
pub use query::{BodyDistance, BodyPose, QueryScratch, SensedObstacle};
pub use raycast::{RayHit, RayScene};
pub use shapes::{box_box_distance, box_sdf, Primitive, SignedDistance};

use crate::math::Vec3;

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
}

#[cfg(test)]
pub(crate) mod test_support {
    use super::*;

    /// A seeded clutter of every primitive kind (yawed boxes included), one obstacle unknown and
    /// one moving (the planner sees it where it is at t = 0).
    pub(crate) fn clutter() -> World {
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
}
