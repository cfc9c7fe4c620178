//! Ray casting: where a ray first meets an obstacle or the ground, what the depth camera and
//! the LiDAR measure (`crate::perception`).
//!
//! Every primitive is intersected analytically (a yawed box by its slabs, a sphere and a
//! vertical cylinder by their quadrics and caps, a mesh by Möller–Trumbore on the triangles its
//! own hierarchy admits). [`RayScene`] puts every part of every static obstacle under one
//! [`Bvh`]; moving obstacles are tested by their bounding sphere and then part by part at
//! their displacement of the instant; the ground z = 0 is a plane.

use super::bvh::{interval_entry, Bvh, Culled, DirBox};
use super::mesh::PreparedTriangle;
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
                cylinder_side(a, b, cc, t0, t1, t_max)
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
        if self.moving.is_empty() {
            return hit;
        }
        self.cast_moving(world, origin, dir, time, best, hit)
    }

    /// The moving obstacles' part of [`RayScene::cast`]: `hit` (at `best`, m, or nothing
    /// before `best`) or the first moving obstacle met before it.
    #[inline]
    fn cast_moving(
        &self,
        world: &World,
        origin: Vec3,
        dir: Vec3,
        time: f64,
        mut best: f64,
        mut hit: Option<RayHit>,
    ) -> Option<RayHit> {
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

    /// [`RayScene::cast`] of every ray `origin + t dirs[k]` (each `dirs[k]` unit) into
    /// `out[k]`, with the same `t_max` (m) and `time` (s): the same hits as casting each ray
    /// alone (every range to the bit; the obstacle too, but on an exact tie of two obstacles'
    /// ranges), for any directions in any order, faster when many rays are near each other.
    ///
    /// The rays are grouped by direction (the cells of a cube map around `origin`, 5° to 10°
    /// across, at most 64 rays a group) and the cells in blocks of 4 × 4. The hierarchy
    /// is traversed once per block for the parts some ray of the block may meet (the box of
    /// the block's directions against the parts' padded boxes, an interval slab test; a
    /// mesh's triangles likewise through its own hierarchy), with what each part's exact
    /// test computes from the origin alone worked out once (the same operations, so the same
    /// ranges); each group takes those its own box of directions may meet, with a lower
    /// bound on their entry, nearest first; each ray of the group then tests only those,
    /// until the next one's bound is past its best hit. Fewer than [`BUNDLE_MIN`] rays are
    /// cast one by one.
    ///
    /// # Panics
    ///
    /// If `out` is not as long as `dirs`.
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
    /// let o = Vec3::new(0.0, 0.0, 1.0);
    /// let dirs: Vec<Vec3> = (0..100)
    ///     .map(|k| Vec3::new(1.0, (k as f64 - 50.0) / 60.0, -0.2).normalize())
    ///     .collect();
    /// let mut out = vec![None; dirs.len()];
    /// scene.cast_bundle(&world, o, &dirs, 10.0, 0.0, &mut out);
    /// for (d, h) in dirs.iter().zip(&out) {
    ///     assert_eq!(*h, scene.cast(&world, o, *d, 10.0, 0.0));
    /// }
    /// ```
    pub fn cast_bundle(
        &self,
        world: &World,
        origin: Vec3,
        dirs: &[Vec3],
        t_max: f64,
        time: f64,
        out: &mut [Option<RayHit>],
    ) {
        assert_eq!(dirs.len(), out.len(), "one hit per direction");
        if dirs.len() < BUNDLE_MIN || self.parts.is_empty() {
            for (d, h) in dirs.iter().zip(out.iter_mut()) {
                *h = self.cast(world, origin, *d, t_max, time);
            }
            return;
        }
        // The rays by cube-map cell of their direction (a counting sort, stable), the cells
        // of a block of 4 x 4 consecutive; a last cell for directions not finite.
        let cells = 6 * CELLS * CELLS;
        let mut start = vec![0u32; cells + 2];
        let keys: Vec<u32> = dirs
            .iter()
            .map(|&d| {
                if d.is_finite() {
                    cube_cell(d)
                } else {
                    cells as u32
                }
            })
            .collect();
        for &k in &keys {
            start[k as usize + 1] += 1;
        }
        for c in 0..=cells {
            start[c + 1] += start[c];
        }
        let mut order = vec![0u32; dirs.len()];
        {
            let mut next = start.clone();
            for (i, &k) in keys.iter().enumerate() {
                order[next[k as usize] as usize] = i as u32;
                next[k as usize] += 1;
            }
        }
        for &i in &order[start[cells] as usize..] {
            out[i as usize] = self.cast(world, origin, dirs[i as usize], t_max, time);
        }
        let ground = self.ground && origin.z >= 0.0;
        // The best hit before any part (m), and the ground's if it is that.
        let ground_t = |d: Vec3| {
            if ground && d.z < 0.0 {
                let t = -origin.z / d.z;
                if t < t_max {
                    return (t, Some(RayHit { t, obstacle: None }));
                }
            }
            (t_max, None)
        };
        let slack = |best: f64| best * 1.000_001 + 1e-6;
        let o = origin - Vec3::ZERO;
        let mut culled: Vec<Culled> = Vec::new();
        let mut tris: Vec<Culled> = Vec::new();
        let mut items: Vec<Item> = Vec::new();
        let mut cands: Vec<(f64, u32)> = Vec::new();
        // The groups of a block: their rays, the box of their directions (lo, hi) and the
        // farthest any of them looks (m).
        let mut groups: Vec<(&[u32], Vec3, Vec3, f64)> = Vec::new();
        for c0 in (0..cells).step_by(BLOCK_CELLS) {
            if start[c0] == start[c0 + BLOCK_CELLS] {
                continue;
            }
            groups.clear();
            let (mut block_lo, mut block_hi) =
                (Vec3::splat(f64::INFINITY), -Vec3::splat(f64::INFINITY));
            let mut block_bound = f64::NEG_INFINITY;
            for c in c0..c0 + BLOCK_CELLS {
                let cell = &order[start[c] as usize..start[c + 1] as usize];
                for group in cell.chunks(GROUP_MAX) {
                    let (mut lo, mut hi) = (dirs[group[0] as usize], dirs[group[0] as usize]);
                    let mut bound = f64::NEG_INFINITY;
                    for &i in group {
                        let d = dirs[i as usize];
                        lo = Vec3::new(
                            if d.x < lo.x { d.x } else { lo.x },
                            if d.y < lo.y { d.y } else { lo.y },
                            if d.z < lo.z { d.z } else { lo.z },
                        );
                        hi = Vec3::new(
                            if d.x > hi.x { d.x } else { hi.x },
                            if d.y > hi.y { d.y } else { hi.y },
                            if d.z > hi.z { d.z } else { hi.z },
                        );
                        let t = ground_t(d).0;
                        bound = if t > bound { t } else { bound };
                    }
                    block_lo = block_lo.min(lo);
                    block_hi = block_hi.max(hi);
                    block_bound = block_bound.max(bound);
                    groups.push((group, lo, hi, slack(bound)));
                }
            }
            // The block's parts (a mesh's triangles, unless too many), from the hierarchy.
            let dirs_box = DirBox::new(block_lo, block_hi);
            let bound = slack(block_bound);
            culled.clear();
            self.bvh.cull(origin, &dirs_box, bound, &mut culled);
            items.clear();
            for c in &culled {
                let p = &self.parts[c.item as usize];
                if let Primitive::Mesh(m) = &p.prim {
                    tris.clear();
                    m.shape.cull(o, &dirs_box, bound, &mut tris);
                    if tris.len() <= MESH_TRIANGLES_MAX {
                        items.extend(tris.iter().map(|t| Item {
                            l: t.l,
                            h: t.h,
                            obstacle: p.obstacle,
                            prep: Prepared::Triangle(m.shape.prepare_triangle(t.item, o)),
                        }));
                        continue;
                    }
                }
                items.push(Item {
                    l: c.l,
                    h: c.h,
                    obstacle: p.obstacle,
                    prep: Prepared::new(&p.prim, origin, p.cos_sin),
                });
            }
            for &(group, lo, hi, bound) in &groups {
                // The group's candidates among the block's, nearest bound first.
                let dirs_box = DirBox::new(lo, hi);
                cands.clear();
                for (k, it) in items.iter().enumerate() {
                    if let Some(t) = interval_entry(it.l, it.h, &dirs_box, bound) {
                        cands.push((t, k as u32));
                    }
                }
                cands.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
                for &i in group {
                    let dir = dirs[i as usize];
                    let (mut best, mut hit) = ground_t(dir);
                    let mut limit = slack(best);
                    let ray = RayData::new(dir);
                    for &(lb, k) in &cands {
                        if lb > limit {
                            break;
                        }
                        let it = &items[k as usize];
                        if let Some(t) = it.prep.cast(&ray, best) {
                            if t < best {
                                best = t;
                                limit = slack(best);
                                hit = Some(RayHit {
                                    t,
                                    obstacle: Some(it.obstacle as usize),
                                });
                            }
                        }
                    }
                    out[i as usize] = if self.moving.is_empty() {
                        hit
                    } else {
                        self.cast_moving(world, origin, dir, time, best, hit)
                    };
                }
            }
        }
    }
}

/// Fewest rays [`RayScene::cast_bundle`] casts as a bundle (fewer are cast one by one).
pub const BUNDLE_MIN: usize = 32;

/// Cells along each edge of a cube map face, grouping a bundle's rays by direction (12: cells
/// of 9.5° at a face's centre, 5.2° at its edges), in blocks of 4 × 4 (12 and 64 rays a
/// group took the fewest instructions per ray of 8 to 32 cells and 16 to 128 rays, on the
/// office's primitives and triangles, `raycast_bench`).
const CELLS: usize = 12;

/// Cells of a block (4 × 4): the hierarchy is traversed once per block, and each group of the
/// block picks its candidates among the block's.
const BLOCK_CELLS: usize = 16;

/// Most rays of one group of a bundle (a cell with more is split in runs of this many).
const GROUP_MAX: usize = 64;

/// Most triangles of a mesh a block's rays may meet for them to be candidates one by one
/// (with more, the mesh is one candidate cast through its own hierarchy ray by ray).
const MESH_TRIANGLES_MAX: usize = 256;

/// The cube-map cell of a direction: the face of its largest component, then the two others
/// over it, each in `CELLS` bins, numbered block by block (4 × 4 cells) so that a block's
/// cells are consecutive.
#[inline]
fn cube_cell(d: Vec3) -> u32 {
    let a = d.abs();
    let (face, u, v, m) = if a.x >= a.y && a.x >= a.z {
        (u32::from(d.x < 0.0), d.y, d.z, a.x)
    } else if a.y >= a.z {
        (2 + u32::from(d.y < 0.0), d.x, d.z, a.y)
    } else {
        (4 + u32::from(d.z < 0.0), d.x, d.y, a.z)
    };
    // u / m and v / m in [−1, 1] (a zero direction: some cell of its face; any cell is
    // correct, only slower).
    let half = CELLS as f64 * 0.5;
    let s = half / m;
    // (x · s + half in [0, CELLS]: truncated, a negative rounding error to 0.)
    let bin = |x: f64| ((x * s + half) as i32 as u32).min(CELLS as u32 - 1);
    let (iu, iv) = (bin(u), bin(v));
    let blocks = CELLS as u32 / 4;
    face * (CELLS * CELLS) as u32 + ((iv / 4) * blocks + iu / 4) * 16 + (iv % 4) * 4 + iu % 4
}

/// A part (or a mesh's triangle) that some ray of a bundle's block may meet: its padded box
/// less the origin (m, as [`Bvh::cull`] gives it), its obstacle, and its exact test prepared
/// for the origin.
struct Item<'a> {
    l: [f64; 3],
    h: [f64; 3],
    obstacle: u32,
    prep: Prepared<'a>,
}

/// What a bundle's ray brings to the exact tests: its direction and what is computed of it
/// alone.
struct RayData {
    d: Vec3,
    /// `1 / d` per axis (unused where `d` is 0).
    inv: [f64; 3],
}

impl RayData {
    #[inline]
    fn new(d: Vec3) -> RayData {
        RayData {
            d,
            inv: [1.0 / d.x, 1.0 / d.y, 1.0 / d.z],
        }
    }
}

/// One slab of a prepared box: `−h − q`, `h − q` and whether `|q| ≤ h` (`q` the origin in the
/// box frame, `h` the half extent), as [`slab`] computes them.
#[derive(Clone, Copy)]
struct PreparedSlab {
    a: f64,
    b: f64,
    inside: bool,
}

impl PreparedSlab {
    #[inline]
    fn new(o: f64, h: f64) -> PreparedSlab {
        PreparedSlab {
            a: -h - o,
            b: h - o,
            inside: o.abs() <= h,
        }
    }

    /// [`slab`] for a ray of direction component `d` (`inv` = `1 / d`).
    #[inline]
    fn cut(&self, d: f64, inv: f64, t0: &mut f64, t1: &mut f64) -> bool {
        if d == 0.0 {
            return self.inside;
        }
        let (a, b) = (self.a * inv, self.b * inv);
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        *t0 = t0.max(a);
        *t1 = t1.min(b);
        *t0 <= *t1
    }
}

/// A static part's exact test ([`Primitive::ray_cast_fast`]) with everything that depends on
/// the origin alone computed once: the same operations in the same order, so the same `t`
/// to the bit.
enum Prepared<'a> {
    /// An unyawed box.
    Box([PreparedSlab; 3]),
    /// A yawed box: its slabs in the box frame and `(cos, sin)` of its yaw.
    Yawed([PreparedSlab; 3], (f64, f64)),
    Sphere {
        w: Vec3,
        cc: f64,
    },
    Cylinder {
        w: Vec3,
        z: PreparedSlab,
        cc: f64,
    },
    /// A mesh, cast through its hierarchy.
    Mesh(&'a super::TriMesh, Vec3),
    /// One triangle of a mesh.
    Triangle(PreparedTriangle),
}

impl<'a> Prepared<'a> {
    #[inline]
    fn new(p: &'a Primitive, o: Vec3, (c, s): (f64, f64)) -> Prepared<'a> {
        match *p {
            Primitive::Cuboid { center, half, .. } => {
                let w = o - center - Vec3::ZERO;
                if s == 0.0 && c == 1.0 {
                    Prepared::Box([
                        PreparedSlab::new(w.x, half.x),
                        PreparedSlab::new(w.y, half.y),
                        PreparedSlab::new(w.z, half.z),
                    ])
                } else {
                    let q = Vec3::new(c * w.x + s * w.y, -s * w.x + c * w.y, w.z);
                    Prepared::Yawed(
                        [
                            PreparedSlab::new(q.x, half.x),
                            PreparedSlab::new(q.y, half.y),
                            PreparedSlab::new(q.z, half.z),
                        ],
                        (c, s),
                    )
                }
            }
            Primitive::Sphere { center, radius } => {
                let w = o - center - Vec3::ZERO;
                Prepared::Sphere {
                    w,
                    cc: w.length_squared() - radius * radius,
                }
            }
            Primitive::Cylinder {
                center,
                radius,
                half_height,
            } => {
                let w = o - center - Vec3::ZERO;
                Prepared::Cylinder {
                    w,
                    z: PreparedSlab::new(w.z, half_height),
                    cc: w.x * w.x + w.y * w.y - radius * radius,
                }
            }
            Primitive::Mesh(ref m) => Prepared::Mesh(&m.shape, o - Vec3::ZERO),
        }
    }

    /// [`Primitive::ray_cast_fast`] of the ray `ray` from the prepared origin.
    #[inline]
    fn cast(&self, ray: &RayData, t_max: f64) -> Option<f64> {
        let d = ray.d;
        match self {
            Prepared::Box(sl) => {
                let (mut t0, mut t1) = (0.0, t_max);
                (sl[0].cut(d.x, ray.inv[0], &mut t0, &mut t1)
                    && sl[1].cut(d.y, ray.inv[1], &mut t0, &mut t1)
                    && sl[2].cut(d.z, ray.inv[2], &mut t0, &mut t1)
                    && t0 < t_max)
                    .then_some(t0)
            }
            Prepared::Yawed(sl, (c, s)) => {
                let e = Vec3::new(c * d.x + s * d.y, -s * d.x + c * d.y, d.z);
                let (mut t0, mut t1) = (0.0, t_max);
                (sl[0].cut(e.x, 1.0 / e.x, &mut t0, &mut t1)
                    && sl[1].cut(e.y, 1.0 / e.y, &mut t0, &mut t1)
                    && sl[2].cut(e.z, ray.inv[2], &mut t0, &mut t1)
                    && t0 < t_max)
                    .then_some(t0)
            }
            Prepared::Sphere { w, cc } => {
                let (w, cc) = (*w, *cc);
                let b = w.dot(d);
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
            Prepared::Cylinder { w, z, cc } => {
                let (w, cc) = (*w, *cc);
                let (mut t0, mut t1) = (0.0, t_max);
                if !z.cut(d.z, ray.inv[2], &mut t0, &mut t1) {
                    return None;
                }
                let a = d.x * d.x + d.y * d.y;
                let b = w.x * d.x + w.y * d.y;
                cylinder_side(a, b, cc, t0, t1, t_max)
            }
            Prepared::Mesh(m, o) => m.ray_cast(*o, d, t_max),
            Prepared::Triangle(tri) => tri.cast(d, t_max),
        }
    }
}

/// The entry (m) of a ray into an infinite vertical cylinder within the slab's `[t0, t1]` and
/// before `t_max`: the roots of `a t² + 2 b t + cc = 0` (`a = d_x² + d_y²`, `b = w·d` and
/// `cc = |w|² − r²` in the horizontal plane, w the origin from the axis), the smaller one
/// without cancellation; a vertical ray (a = 0) enters where the slab does if it starts
/// within the radius.
#[inline(always)]
fn cylinder_side(a: f64, b: f64, cc: f64, t0: f64, t1: f64, t_max: f64) -> Option<f64> {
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

    /// A depth camera's rays (sensor frame, x forward): 64 × 48 through the pixel centres of
    /// an 87° × 58° pinhole, row by row (the rays `perception::RayPattern::depth` makes; built
    /// here, as `world` sits below `perception`).
    pub(crate) fn camera_fan() -> Vec<Vec3> {
        let (w, h) = (64, 48);
        let fx = (w as f64 / 2.0) / (87f64.to_radians() / 2.0).tan();
        let fy = (h as f64 / 2.0) / (58f64.to_radians() / 2.0).tan();
        (0..h)
            .flat_map(|j| {
                (0..w).map(move |i| {
                    let u = i as f64 + 0.5 - w as f64 / 2.0;
                    let v = j as f64 + 0.5 - h as f64 / 2.0;
                    Vec3::new(1.0, -u / fx, -v / fy).normalize()
                })
            })
            .collect()
    }

    /// A spinning LiDAR's rays (sensor frame): 16 beams from −15° to 15° × 360 columns
    /// around, beam by beam.
    pub(crate) fn lidar_fan() -> Vec<Vec3> {
        let da = std::f64::consts::TAU / 360.0;
        (0..16)
            .flat_map(|k| {
                let e = (-15.0 + 2.0 * k as f64).to_radians();
                (0..360).map(move |c| {
                    let a = -std::f64::consts::PI + (c as f64 + 0.5) * da;
                    Vec3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin())
                })
            })
            .collect()
    }

    /// Casts seeded bundles per world (with and without the ground) with
    /// [`RayScene::cast_bundle`] and asserts each hit equals [`RayScene::cast`]'s of the ray
    /// alone: the range to the bit, the obstacle too but on an exact tie of ranges. Bundles
    /// of every kind: a depth camera's and a LiDAR's rays at random attitudes, random
    /// directions (some along axes), narrow cones, from anywhere (inside obstacles too), at
    /// random times. Returns `(rays, hits, ties, ties beyond range 0)`.
    pub(crate) fn assert_bundles_match(
        worlds: &[World],
        seed: u64,
        bundles: usize,
    ) -> (usize, usize, usize, usize) {
        use crate::math::{quat_from_rpy, Mat3};
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let camera = camera_fan();
        let lidar = lidar_fan();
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
                for b in 0..bundles {
                    // WHEN a bundle of rays is cast from one origin anywhere (inside
                    // obstacles too): a camera's or a LiDAR's at any attitude, random
                    // directions (some along axes, some exactly so), a narrow cone
                    let mut o = Vec3::new(
                        rng.random_range(lo.x - 1.0..hi.x + 1.0),
                        rng.random_range(lo.y - 1.0..hi.y + 1.0),
                        rng.random_range(-0.5..hi.z.max(1.0) + 1.0),
                    );
                    if b % 7 == 3 {
                        // On an obstacle's centre (inside it, or on its surface).
                        let ob = &world.obstacles[b % world.obstacles.len()];
                        o = ob.bound_center;
                    }
                    let rot = Mat3::from_quat(quat_from_rpy(
                        rng.random_range(-0.5..0.5),
                        rng.random_range(-0.8..0.8),
                        rng.random_range(-3.2..3.2),
                    ));
                    let random = |rng: &mut rand_chacha::ChaCha8Rng| {
                        Vec3::new(
                            rng.random_range(-1.0..1.0),
                            rng.random_range(-1.0..1.0),
                            rng.random_range(-1.0..1.0),
                        )
                        .normalize_or(Vec3::X)
                    };
                    let dirs: Vec<Vec3> = match b % 5 {
                        0 => camera.iter().map(|d| rot * *d).collect(),
                        1 => lidar.iter().map(|d| rot * *d).collect(),
                        2 => (0..rng.random_range(1..600))
                            .map(|k| {
                                let d = random(&mut rng);
                                match k % 11 {
                                    0 => Vec3::new(d.x, 0.0, 0.0).normalize_or(Vec3::X),
                                    1 => Vec3::new(0.0, -0.0, d.z).normalize_or(-Vec3::Z),
                                    2 => Vec3::new(d.x, d.y, 0.0).normalize_or(Vec3::Y),
                                    3 => [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z]
                                        [k % 6],
                                    // Not a direction: cast alone, whatever it gives.
                                    4 if k % 7 == 0 => Vec3::new(f64::NAN, d.y, d.z),
                                    _ => d,
                                }
                            })
                            .collect(),
                        3 => {
                            let axis = random(&mut rng);
                            let w = rng.random_range(0.0..0.2);
                            (0..rng.random_range(20..400))
                                .map(|_| (axis + random(&mut rng) * w).normalize_or(axis))
                                .collect()
                        }
                        _ => (0..rng.random_range(30..300))
                            .map(|_| random(&mut rng))
                            .collect(),
                    };
                    let t_max = [10.0, 1e3, f64::INFINITY, 2.5][b % 4];
                    let time = rng.random_range(0.0..2.0);
                    let mut got = vec![None; dirs.len()];
                    scene.cast_bundle(world, o, &dirs, t_max, time, &mut got);
                    for (d, got) in dirs.iter().zip(&got) {
                        let want = scene.cast(world, o, *d, t_max, time);
                        // THEN every range is the ray's own cast's to the bit, and so is
                        // what was hit (another obstacle only on an exact tie of ranges)
                        rays += 1;
                        let bits = |h: Option<RayHit>| h.map(|h| h.t.to_bits());
                        assert_eq!(bits(*got), bits(want), "{o} {d} {t_max} {time}");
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
    fn given_bundles_of_rays_from_one_origin_then_every_hit_is_the_rays_own_cast_to_the_bit() {
        // GIVEN worlds of every primitive kind, meshes and moving obstacles (the built-in
        // scenes are checked the same way in `scene`'s tests)
        // WHEN bundles of rays (cameras, LiDARs, random, cones) are cast from one origin THEN
        // every range is the ray's own cast's to the bit
        let (rays, hits, ties, ties_beyond) = reference::assert_bundles_match(&worlds(), 34, 200);
        // AND many rays hit something, and ties of two obstacles at one range are rare but
        // at range 0 (whole bundles start on an obstacle's centre, some inside two of the
        // clutter's overlapping parts: 25 201 of these 759 573 rays; none beyond)
        assert!(rays > 200_000 && hits > rays / 4, "{hits} of {rays}");
        assert!(
            ties < rays / 20 && ties_beyond < rays / 10_000,
            "{ties} ties ({ties_beyond} beyond 0) of {rays}"
        );
    }

    #[test]
    fn given_a_fine_mesh_filling_the_view_then_the_bundle_casts_it_whole_to_the_bit() {
        // GIVEN a sphere of 128 x 64 segments (16 384 triangles, more than a block takes one
        // by one) and a box beside it
        use crate::world::mesh::{triangulate, Mesh, MeshSource, TriMesh};
        use crate::world::{Motion, Obstacle};
        use std::sync::Arc;
        let (v, t) = triangulate(
            &Primitive::Sphere {
                center: Vec3::new(3.0, 0.0, 1.5),
                radius: 1.2,
            },
            128,
        );
        assert!(t.len() > 8 * MESH_TRIANGLES_MAX);
        let mesh = Primitive::Mesh(Arc::new(Mesh {
            source: MeshSource::Inline,
            shape: TriMesh::new(&v, &t, 1_000_000).unwrap(),
        }));
        let wall = Primitive::Cuboid {
            center: Vec3::new(6.0, 0.0, 1.5),
            half: Vec3::new(0.1, 3.0, 1.5),
            yaw: 0.0,
        };
        let world = World::new(vec![
            Obstacle::new("ball", vec![mesh], true, Motion::Static),
            Obstacle::new("wall", vec![wall], true, Motion::Static),
        ]);
        let scene = RayScene::new(&world);
        let camera = super::reference::camera_fan();
        let mut hits = 0;
        for (k, o) in [Vec3::new(0.5, 0.3, 1.4), Vec3::new(1.6, -0.2, 1.6)]
            .into_iter()
            .enumerate()
        {
            // WHEN a camera's rays are cast as a bundle from near the sphere, looking at it
            let mut out = vec![None; camera.len()];
            scene.cast_bundle(&world, o, &camera, 20.0, 0.0, &mut out);
            for (d, h) in camera.iter().zip(&out) {
                // THEN every hit is the ray's own cast's, to the bit
                let want = scene.cast(&world, o, *d, 20.0, 0.0);
                assert_eq!(
                    h.map(|h| h.t.to_bits()),
                    want.map(|h| h.t.to_bits()),
                    "{k} {d}"
                );
                assert_eq!(h.map(|h| h.obstacle), want.map(|h| h.obstacle), "{k} {d}");
                hits += usize::from(h.is_some_and(|h| h.obstacle == Some(0)));
            }
        }
        // AND many rays met the sphere
        assert!(hits > camera.len() / 2, "{hits}");
    }

    #[test]
    fn given_a_bundle_and_a_scene_without_parts_then_it_is_cast_ray_by_ray() {
        // GIVEN an empty world, and a world with only a moving obstacle
        let empty = World::new(Vec::new());
        let mut moving = clutter();
        moving.obstacles.retain(|o| o.motion.is_moving());
        let moving = World::new(moving.obstacles);
        assert!(!moving.obstacles.is_empty());
        for world in [empty, moving] {
            let scene = RayScene::new(&world);
            let dirs: Vec<Vec3> = (0..100)
                .map(|k| {
                    Vec3::new((k as f64 * 0.7).cos(), (k as f64 * 0.7).sin(), -0.3).normalize()
                })
                .collect();
            let mut out = vec![None; dirs.len()];
            // WHEN the bundle is cast THEN each hit is the ray's own
            scene.cast_bundle(&world, Vec3::new(5.0, 4.0, 1.0), &dirs, 50.0, 0.7, &mut out);
            for (d, h) in dirs.iter().zip(&out) {
                assert_eq!(
                    *h,
                    scene.cast(&world, Vec3::new(5.0, 4.0, 1.0), *d, 50.0, 0.7)
                );
            }
        }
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
