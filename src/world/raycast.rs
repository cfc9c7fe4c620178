//! Ray casting: where a ray first meets an obstacle or the ground, what the depth camera and
//! the LiDAR measure (`crate::perception`).
//!
//! Every primitive is intersected analytically (a yawed box by its slabs, a sphere and a
//! vertical cylinder by their quadrics and caps, a mesh by Möller–Trumbore on the triangles its
//! own hierarchy admits). [`RayScene`] puts every part of every static obstacle under one
//! [`Bvh`]; moving obstacles are tested by their bounding sphere and then part by part at
//! their displacement of the instant; the ground z = 0 is a plane.

use super::bvh::Bvh;
use super::{Primitive, World};
use crate::math::Vec3;

/// What a ray met first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHit {
    /// Distance along the ray (m, the ray's direction being unit).
    pub t: f64,
    /// The obstacle hit ([`World::obstacles`] index); `None` for the ground.
    pub obstacle: Option<usize>,
}

/// Entry `t` of the ray into the slab `|x| ≤ h` along one axis, or the interval it is inside.
#[inline]
fn slab(o: f64, d: f64, h: f64, t0: &mut f64, t1: &mut f64) -> bool {
    if d == 0.0 {
        return o.abs() <= h;
    }
    let inv = 1.0 / d;
    let (a, b) = ((-h - o) * inv, (h - o) * inv);
    let (a, b) = if a <= b { (a, b) } else { (b, a) };
    *t0 = t0.max(a);
    *t1 = t1.min(b);
    *t0 <= *t1
}

impl Primitive {
    /// The first `t ∈ [0, t_max)` (m) at which the ray `o + t d` (`d` unit) meets the
    /// primitive displaced by `offset` (m); 0 when `o` is inside it.
    pub fn ray_cast(&self, o: Vec3, d: Vec3, offset: Vec3, t_max: f64) -> Option<f64> {
        let yaw = match *self {
            Primitive::Cuboid { yaw, .. } => yaw,
            _ => 0.0,
        };
        let (s, c) = yaw.sin_cos();
        self.ray_cast_rotated(o, d, offset, t_max, (c, s))
    }

    /// [`Primitive::ray_cast`] with `(cos, sin)` of a cuboid's yaw given.
    #[inline]
    pub(crate) fn ray_cast_rotated(
        &self,
        o: Vec3,
        d: Vec3,
        offset: Vec3,
        t_max: f64,
        (c, s): (f64, f64),
    ) -> Option<f64> {
        match *self {
            Primitive::Cuboid { center, half, .. } => {
                let w = o - center - offset;
                // World → box frame: rotate by −yaw (unyawed: the same numbers but for the
                // sign of a zero, which the slab test does not see).
                let (q, e) = if s == 0.0 && c == 1.0 {
                    (w, d)
                } else {
                    (
                        Vec3::new(c * w.x + s * w.y, -s * w.x + c * w.y, w.z),
                        Vec3::new(c * d.x + s * d.y, -s * d.x + c * d.y, d.z),
                    )
                };
                let (mut t0, mut t1) = (0.0, t_max);
                (slab(q.x, e.x, half.x, &mut t0, &mut t1)
                    && slab(q.y, e.y, half.y, &mut t0, &mut t1)
                    && slab(q.z, e.z, half.z, &mut t0, &mut t1)
                    && t0 < t_max)
                    .then_some(t0)
            }
            Primitive::Sphere { center, radius } => {
                let w = o - center - offset;
                let b = w.dot(d);
                let cc = w.length_squared() - radius * radius;
                if cc <= 0.0 {
                    return Some(0.0);
                }
                if b >= 0.0 {
                    return None;
                }
                let disc = b * b - cc;
                if disc < 0.0 {
                    return None;
                }
                // The nearer root, written to avoid cancellation: cc / (−b + √disc).
                let t = cc / (-b + disc.sqrt());
                (t < t_max).then_some(t)
            }
            Primitive::Cylinder {
                center,
                radius,
                half_height,
            } => {
                let w = o - center - offset;
                let (mut t0, mut t1) = (0.0, t_max);
                if !slab(w.z, d.z, half_height, &mut t0, &mut t1) {
                    return None;
                }
                let a = d.x * d.x + d.y * d.y;
                let b = w.x * d.x + w.y * d.y;
                let cc = w.x * w.x + w.y * w.y - radius * radius;
                if a == 0.0 {
                    return (cc <= 0.0 && t0 < t_max).then_some(t0);
                }
                let disc = b * b - a * cc;
                if disc < 0.0 {
                    return None;
                }
                let r = disc.sqrt();
                // Roots (−b ∓ r)/a, the smaller one without cancellation.
                let (e0, e1) = if b <= 0.0 {
                    let q = -b + r;
                    (cc / q, q / a)
                } else {
                    let q = -b - r;
                    (q / a, cc / q)
                };
                let (e0, e1) = if e0 <= e1 { (e0, e1) } else { (e1, e0) };
                let (t0, t1) = (t0.max(e0), t1.min(e1));
                (t0 <= t1 && t0 < t_max).then_some(t0)
            }
            Primitive::Mesh(ref m) => {
                if m.shape.signed_distance(o - offset).distance <= 0.0 {
                    return Some(0.0);
                }
                m.shape.ray_cast(o - offset, d, t_max)
            }
        }
    }

    /// Like [`Primitive::ray_cast`], but a mesh is cast from outside without the inside test
    /// (a sensor is never inside an obstacle it can see).
    #[inline]
    fn ray_cast_fast(
        &self,
        o: Vec3,
        d: Vec3,
        offset: Vec3,
        t_max: f64,
        cos_sin: (f64, f64),
    ) -> Option<f64> {
        match self {
            Primitive::Mesh(m) => m.shape.ray_cast(o - offset, d, t_max),
            _ => self.ray_cast_rotated(o, d, offset, t_max, cos_sin),
        }
    }
}

/// One part of a static obstacle, as the scene's hierarchy holds it.
#[derive(Clone, Debug)]
struct StaticPart {
    prim: Primitive,
    obstacle: u32,
    cos_sin: (f64, f64),
}

/// The obstacles of a [`World`] arranged for ray casts: the static ones' parts under one
/// hierarchy, the moving ones apart (their displacement is taken at each cast's time).
///
/// # Example
///
/// ```
/// use quadnav::math::Vec3;
/// use quadnav::world::{Motion, Obstacle, Primitive, RayScene, World};
///
/// let wall = Obstacle::new("wall", vec![Primitive::Cuboid {
///     center: Vec3::new(3.0, 0.0, 1.0), half: Vec3::new(0.1, 2.0, 1.0), yaw: 0.0 }],
///     true, Motion::Static);
/// let world = World::new(vec![wall]);
/// let scene = RayScene::new(&world);
/// let hit = scene.cast(&world, Vec3::new(0.0, 0.0, 1.0), Vec3::X, 10.0, 0.0).unwrap();
/// assert!((hit.t - 2.9).abs() < 1e-12);
/// assert_eq!(hit.obstacle, Some(0));
/// // Down to the ground.
/// let floor = scene.cast(&world, Vec3::new(0.0, 0.0, 1.0), -Vec3::Z, 10.0, 0.0).unwrap();
/// assert_eq!((floor.t, floor.obstacle), (1.0, None));
/// ```
#[derive(Clone, Debug, Default)]
pub struct RayScene {
    bvh: Bvh,
    parts: Vec<StaticPart>,
    /// Indices of the moving obstacles.
    moving: Vec<usize>,
    /// Whether the ground z = 0 stops rays.
    ground: bool,
}

impl RayScene {
    /// The scene of `world`'s obstacles and the ground.
    pub fn new(world: &World) -> RayScene {
        let mut boxes = Vec::new();
        let mut parts = Vec::new();
        let mut moving = Vec::new();
        for (i, ob) in world.obstacles.iter().enumerate() {
            if ob.motion.is_moving() {
                moving.push(i);
                continue;
            }
            for (j, c) in ob.cache.iter().enumerate() {
                boxes.push((c.lo, c.hi));
                parts.push(StaticPart {
                    prim: ob.parts[j].clone(),
                    obstacle: i as u32,
                    cos_sin: c.cos_sin,
                });
            }
        }
        let mut bvh = Bvh::build(&boxes);
        let parts = bvh
            .order()
            .iter()
            .map(|&k| parts[k as usize].clone())
            .collect();
        bvh.use_leaf_order();
        RayScene {
            bvh,
            parts,
            moving,
            ground: true,
        }
    }

    /// The same scene without the ground (rays pass below z = 0).
    pub fn without_ground(mut self) -> RayScene {
        self.ground = false;
        self
    }

    /// The first obstacle or ground hit along `origin + t dir` (`dir` unit) with `t` in
    /// `[0, t_max)` (m), the moving obstacles where they are at time `time` (s). `world` must
    /// be the world the scene was made of.
    pub fn cast(
        &self,
        world: &World,
        origin: Vec3,
        dir: Vec3,
        t_max: f64,
        time: f64,
    ) -> Option<RayHit> {
        let mut best = t_max;
        let mut hit = None;
        if self.ground && dir.z < 0.0 && origin.z >= 0.0 {
            let t = -origin.z / dir.z;
            if t < best {
                best = t;
                hit = Some(RayHit { t, obstacle: None });
            }
        }
        let part = |k: u32, best: f64| {
            let p = &self.parts[k as usize];
            p.prim
                .ray_cast_fast(origin, dir, Vec3::ZERO, best, p.cos_sin)
        };
        // One part (a mesh, say): its own test, without the hierarchy's box around it.
        let first = if self.parts.len() == 1 {
            part(0, best).map(|t| (t, 0))
        } else {
            self.bvh.cast(origin, dir, best, part)
        };
        if let Some((t, k)) = first {
            best = t;
            hit = Some(RayHit {
                t,
                obstacle: Some(self.parts[k as usize].obstacle as usize),
            });
        }
        for &i in &self.moving {
            let ob = &world.obstacles[i];
            let offset = ob.motion.displacement(time);
            // Bounding sphere first.
            let w = origin - ob.bound_center - offset;
            let b = w.dot(dir);
            let r = ob.bound_radius;
            let cc = w.length_squared() - r * r;
            if cc > 0.0 && (b >= 0.0 || b * b < cc) {
                continue;
            }
            for (j, part) in ob.parts.iter().enumerate() {
                if let Some(t) = part.ray_cast_fast(origin, dir, offset, best, ob.cache[j].cos_sin)
                {
                    if t < best {
                        best = t;
                        hit = Some(RayHit {
                            t,
                            obstacle: Some(i),
                        });
                    }
                }
            }
        }
        hit
    }
}

/// The ray casts as they were before the 4-wide hierarchy and the faster primitive tests,
/// kept as the reference that every hit must equal to the bit.
#[cfg(test)]
pub(crate) mod reference {
    use super::*;

    /// Casts 20 000 seeded rays per world (with and without the ground) from anywhere (inside
    /// obstacles too) in any direction, some along axes, and asserts each range equals the
    /// reference cast's to the bit (the obstacle hit too, but on an exact tie of ranges).
    /// Returns `(rays, hits, ties, ties beyond range 0)`.
    pub(crate) fn assert_casts_match(worlds: &[World], seed: u64) -> (usize, usize, usize, usize) {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let (mut rays, mut hits, mut ties, mut ties_beyond) = (0, 0, 0, 0);
        for world in worlds {
            let (lo, hi) = world.obstacles.iter().fold(
                (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY)),
                |(lo, hi), o| {
                    (
                        lo.min(o.bound_center - Vec3::splat(o.bound_radius)),
                        hi.max(o.bound_center + Vec3::splat(o.bound_radius)),
                    )
                },
            );
            for scene in [RayScene::new(world), RayScene::new(world).without_ground()] {
                for r in 0..20_000 {
                    // WHEN a ray is cast from anywhere (inside obstacles too) in any direction,
                    // some along axes, some as a camera's fan from one origin
                    let o = Vec3::new(
                        rng.random_range(lo.x - 1.0..hi.x + 1.0),
                        rng.random_range(lo.y - 1.0..hi.y + 1.0),
                        rng.random_range(-0.5..hi.z.max(1.0) + 1.0),
                    );
                    let mut d = Vec3::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    );
                    match r % 9 {
                        0 => d = Vec3::new(d.x, 0.0, 0.0),
                        1 => d = Vec3::new(0.0, d.y, 0.0),
                        2 => d = Vec3::new(0.0, 0.0, d.z),
                        3 => d = Vec3::new(d.x, d.y, 0.0),
                        _ => {}
                    }
                    let d = d.normalize_or(Vec3::X);
                    let t_max = [10.0, 1e3, f64::INFINITY][r % 3];
                    let time = rng.random_range(0.0..2.0);
                    let got = scene.cast(world, o, d, t_max, time);
                    let want = cast(&scene, world, o, d, t_max, time);
                    // THEN the range is the same to the bit, and so is what was hit (another
                    // obstacle only on an exact tie of ranges, as inside overlapping parts)
                    rays += 1;
                    let bits = |h: Option<RayHit>| h.map(|h| h.t.to_bits());
                    assert_eq!(bits(got), bits(want), "{o} {d} {t_max} {time}");
                    let (g, w) = (got.map(|h| h.obstacle), want.map(|h| h.obstacle));
                    assert_eq!(g.map(|g| g.is_some()), w.map(|w| w.is_some()), "{o} {d}");
                    if got.is_some() {
                        hits += 1;
                    }
                    if g != w {
                        ties += 1;
                        if got.unwrap().t > 0.0 {
                            ties_beyond += 1;
                        }
                    }
                }
            }
        }
        (rays, hits, ties, ties_beyond)
    }

    fn slab(o: f64, d: f64, h: f64, t0: &mut f64, t1: &mut f64) -> bool {
        if d == 0.0 {
            return o.abs() <= h;
        }
        let inv = 1.0 / d;
        let (a, b) = ((-h - o) * inv, (h - o) * inv);
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        *t0 = t0.max(a);
        *t1 = t1.min(b);
        *t0 <= *t1
    }

    /// The old `Primitive::ray_cast_fast`.
    pub(crate) fn primitive(
        p: &Primitive,
        o: Vec3,
        d: Vec3,
        offset: Vec3,
        t_max: f64,
        (c, s): (f64, f64),
    ) -> Option<f64> {
        match *p {
            Primitive::Cuboid { center, half, .. } => {
                let w = o - center - offset;
                let q = Vec3::new(c * w.x + s * w.y, -s * w.x + c * w.y, w.z);
                let e = Vec3::new(c * d.x + s * d.y, -s * d.x + c * d.y, d.z);
                let (mut t0, mut t1) = (0.0, t_max);
                (slab(q.x, e.x, half.x, &mut t0, &mut t1)
                    && slab(q.y, e.y, half.y, &mut t0, &mut t1)
                    && slab(q.z, e.z, half.z, &mut t0, &mut t1)
                    && t0 < t_max)
                    .then_some(t0)
            }
            Primitive::Sphere { center, radius } => {
                let w = o - center - offset;
                let b = w.dot(d);
                let cc = w.length_squared() - radius * radius;
                if cc <= 0.0 {
                    return Some(0.0);
                }
                if b >= 0.0 {
                    return None;
                }
                let disc = b * b - cc;
                if disc < 0.0 {
                    return None;
                }
                let t = cc / (-b + disc.sqrt());
                (t < t_max).then_some(t)
            }
            Primitive::Cylinder {
                center,
                radius,
                half_height,
            } => {
                let w = o - center - offset;
                let (mut t0, mut t1) = (0.0, t_max);
                if !slab(w.z, d.z, half_height, &mut t0, &mut t1) {
                    return None;
                }
                let a = d.x * d.x + d.y * d.y;
                let b = w.x * d.x + w.y * d.y;
                let cc = w.x * w.x + w.y * w.y - radius * radius;
                if a == 0.0 {
                    return (cc <= 0.0 && t0 < t_max).then_some(t0);
                }
                let disc = b * b - a * cc;
                if disc < 0.0 {
                    return None;
                }
                let r = disc.sqrt();
                let (e0, e1) = if b <= 0.0 {
                    let q = -b + r;
                    (cc / q, q / a)
                } else {
                    let q = -b - r;
                    (q / a, cc / q)
                };
                let (e0, e1) = if e0 <= e1 { (e0, e1) } else { (e1, e0) };
                let (t0, t1) = (t0.max(e0), t1.min(e1));
                (t0 <= t1 && t0 < t_max).then_some(t0)
            }
            Primitive::Mesh(ref m) => m.shape.ray_cast_binary(o - offset, d, t_max),
        }
    }

    /// The old [`RayScene::cast`]: the binary hierarchy and the old primitive tests.
    pub(crate) fn cast(
        scene: &RayScene,
        world: &World,
        origin: Vec3,
        dir: Vec3,
        t_max: f64,
        time: f64,
    ) -> Option<RayHit> {
        let mut best = t_max;
        let mut hit = None;
        if scene.ground && dir.z < 0.0 && origin.z >= 0.0 {
            let t = -origin.z / dir.z;
            if t < best {
                best = t;
                hit = Some(RayHit { t, obstacle: None });
            }
        }
        if let Some((t, k)) = scene.bvh.cast_binary(origin, dir, best, |k, best| {
            let p = &scene.parts[k as usize];
            primitive(&p.prim, origin, dir, Vec3::ZERO, best, p.cos_sin)
        }) {
            best = t;
            hit = Some(RayHit {
                t,
                obstacle: Some(scene.parts[k as usize].obstacle as usize),
            });
        }
        for &i in &scene.moving {
            let ob = &world.obstacles[i];
            let offset = ob.motion.displacement(time);
            let w = origin - ob.bound_center - offset;
            let b = w.dot(dir);
            let r = ob.bound_radius;
            let cc = w.length_squared() - r * r;
            if cc > 0.0 && (b >= 0.0 || b * b < cc) {
                continue;
            }
            for (j, part) in ob.parts.iter().enumerate() {
                if let Some(t) = primitive(part, origin, dir, offset, best, ob.cache[j].cos_sin) {
                    if t < best {
                        best = t;
                        hit = Some(RayHit {
                            t,
                            obstacle: Some(i),
                        });
                    }
                }
            }
        }
        hit
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::test_support::clutter;
    use rand::{RngExt, SeedableRng};

    /// March along the ray: the first t where the world's signed distance is below `eps`.
    fn march(world: &World, o: Vec3, d: Vec3, t_max: f64, time: f64) -> Option<f64> {
        let mut t = 0.0;
        while t < t_max {
            let p = o + d * t;
            if p.z <= 0.0 {
                return Some(t);
            }
            let s = world
                .nearest(p, time, false)
                .map_or(f64::INFINITY, |s| s.distance);
            if s < 1e-9 {
                return Some(t);
            }
            t += s.max(1e-9).min(p.z.max(1e-9));
        }
        None
    }

    #[test]
    fn given_the_clutter_then_every_ray_hits_where_sphere_tracing_finds_the_surface() {
        // GIVEN a world of every primitive kind, yawed boxes and a moving obstacle
        let world = clutter();
        let scene = RayScene::new(&world);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let mut hits = 0;
        for _ in 0..4000 {
            // WHEN a ray is cast from a free point in a random direction at a random time
            let o = Vec3::new(
                rng.random_range(-1.0..13.0),
                rng.random_range(-1.0..10.0),
                rng.random_range(0.1..5.0),
            );
            let time = rng.random_range(0.0..1.5);
            if world.nearest(o, time, false).unwrap().distance <= 0.0 {
                continue;
            }
            let d = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
            .normalize_or(Vec3::X);
            let got = scene.cast(&world, o, d, 8.0, time);
            let want = march(&world, o, d, 8.0, time);
            // THEN the analytic hit is the surface that sphere tracing reaches (to its
            // tolerance) and the point there is on an obstacle or the ground
            match (got, want) {
                (Some(g), Some(w)) => {
                    hits += 1;
                    assert!((g.t - w).abs() < 1e-6, "{o} {d}: {} vs {w}", g.t);
                    let p = o + d * g.t;
                    let on = match g.obstacle {
                        Some(i) => world.obstacles[i].signed_distance(p, time).distance.abs(),
                        None => p.z.abs(),
                    };
                    assert!(on < 1e-9, "{on}");
                }
                (None, None) => {}
                (g, w) => panic!("{o} {d} at {time}: {g:?} vs {w:?}"),
            }
        }
        // AND the test saw many hits (about half the rays from free points meet a surface
        // within 8 m: 1 960 of these 4 000)
        assert!(hits > 1500, "{hits}");
    }

    #[test]
    fn given_a_ray_from_inside_a_primitive_then_it_hits_at_zero() {
        for p in [
            Primitive::Sphere {
                center: Vec3::ZERO,
                radius: 1.0,
            },
            Primitive::Cylinder {
                center: Vec3::ZERO,
                radius: 1.0,
                half_height: 1.0,
            },
            Primitive::Cuboid {
                center: Vec3::ZERO,
                half: Vec3::ONE,
                yaw: 0.3,
            },
        ] {
            assert_eq!(
                p.ray_cast(Vec3::new(0.1, 0.2, 0.3), Vec3::X, Vec3::ZERO, 5.0),
                Some(0.0)
            );
            // AND straight down a cylinder's axis from above it meets the cap
            let t = p.ray_cast(Vec3::new(0.0, 0.0, 3.0), -Vec3::Z, Vec3::ZERO, 5.0);
            assert!((t.unwrap() - 2.0).abs() < 1e-12, "{p:?}");
        }
    }

    /// Worlds of every kind: the clutter with unyawed boxes, triangulated primitives (one of
    /// them moving) and a box with a hole added; the built-in scenes; the office of meshes.
    pub(crate) fn worlds() -> Vec<World> {
        use crate::world::mesh::{triangulate, Mesh, MeshSource, TriMesh};
        use crate::world::{Motion, Obstacle};
        use std::sync::Arc;
        let mut clutter = clutter();
        let mesh_of = |p: &Primitive, seg| {
            let (v, t) = triangulate(p, seg);
            Primitive::Mesh(Arc::new(Mesh {
                source: MeshSource::Inline,
                shape: TriMesh::new(&v, &t, 100_000).unwrap(),
            }))
        };
        let mut extra = Vec::new();
        for (k, p) in [
            Primitive::Cuboid {
                center: Vec3::new(2.0, 7.0, 1.0),
                half: Vec3::new(0.5, 0.3, 1.0),
                yaw: 0.0,
            },
            Primitive::Sphere {
                center: Vec3::new(9.0, 2.0, 1.5),
                radius: 0.7,
            },
            Primitive::Cylinder {
                center: Vec3::new(5.0, 8.0, 1.0),
                radius: 0.4,
                half_height: 1.0,
            },
            Primitive::Cuboid {
                center: Vec3::new(11.0, 7.5, 2.0),
                half: Vec3::new(0.8, 0.2, 0.6),
                yaw: 0.7,
            },
        ]
        .iter()
        .enumerate()
        {
            let motion = if k == 1 {
                Motion::Waypoints {
                    times: vec![0.0, 1.5],
                    offsets: vec![Vec3::ZERO, Vec3::new(-1.0, 0.5, 0.0)],
                }
            } else {
                Motion::Static
            };
            extra.push(Obstacle::new(
                format!("mesh{k}"),
                vec![mesh_of(p, 20)],
                true,
                motion,
            ));
        }
        // Unyawed boxes, and a wall with a doorway (four boxes round a hole).
        for k in 0..6 {
            let c = Vec3::new(1.0 + 2.0 * k as f64, 4.5, 0.8);
            extra.push(Obstacle::new(
                format!("box{k}"),
                vec![Primitive::Cuboid {
                    center: c,
                    half: Vec3::new(0.3, 0.2 + 0.1 * k as f64, 0.8),
                    yaw: 0.0,
                }],
                true,
                Motion::Static,
            ));
        }
        let b = |c: Vec3, h: Vec3| Primitive::Cuboid {
            center: c,
            half: h,
            yaw: 0.0,
        };
        extra.push(Obstacle::new(
            "doorway",
            vec![
                b(Vec3::new(6.0, 1.0, 1.5), Vec3::new(0.1, 0.5, 1.5)),
                b(Vec3::new(6.0, 3.0, 1.5), Vec3::new(0.1, 0.5, 1.5)),
                b(Vec3::new(6.0, 2.0, 0.25), Vec3::new(0.1, 0.5, 0.25)),
                b(Vec3::new(6.0, 2.0, 2.5), Vec3::new(0.1, 0.5, 0.5)),
            ],
            true,
            Motion::Static,
        ));
        clutter.obstacles.extend(extra);
        let clutter = World::new(clutter.obstacles);
        vec![clutter]
    }

    #[test]
    fn given_worlds_of_every_kind_then_every_hit_is_the_reference_casts_to_the_bit() {
        // GIVEN worlds of every primitive kind, meshes and moving obstacles (the built-in
        // scenes are checked the same way in `scene`'s tests)
        // WHEN rays are cast from anywhere in any direction THEN every range is the
        // reference's to the bit
        let (rays, hits, ties, ties_beyond) = reference::assert_casts_match(&worlds(), 33);
        // AND many rays hit something (the rest leave the worlds' bounds or stop at t_max),
        // and ties of two obstacles at one range are rare (at range 0, from inside
        // overlapping parts, or on faces that touch; only whether an obstacle or the ground
        // was hit is used by scans)
        assert!(hits > rays / 4, "{hits} of {rays}");
        // (the clutter's overlapping parts: 213 of these 40 000 rays start inside two parts
        // at once and tie at range 0; none beyond)
        assert!(
            ties < rays / 100 && ties_beyond < rays / 1000,
            "{ties} ties ({ties_beyond} beyond 0) of {rays}"
        );
    }
}
