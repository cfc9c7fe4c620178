//! Obstacle primitives and their signed-distance queries.
//!
//! Every obstacle is made of primitives (box with yaw, sphere, vertical cylinder, triangle
//! mesh); a box with a rectangular hole and compounds decompose into these. Point queries are analytic (a box SDF
//! costs ~30 ns against ~90 ns for a general projection); the body-box distance that gives
//! η_min uses parry3d-f64's GJK for box–box and box–cylinder pairs and an exact analytic form
//! for box–sphere.

use crate::math::{Mat3, Quat, Vec3};
use parry3d_f64::math::Pose;
use parry3d_f64::query::epa::EPA;
use parry3d_f64::query::gjk::{self, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::shape::{Cuboid, Cylinder, SupportMap};
use std::cell::RefCell;
use std::sync::Arc;

/// Signed distance (m) from a point to a surface and the outward unit gradient `∇η`.
///
/// `distance` is negative inside; `gradient` points away from the obstacle (towards the
/// nearest surface point's outside) and has unit length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SignedDistance {
    /// Signed distance η (m), negative inside.
    pub distance: f64,
    /// Outward unit gradient ∇η (dimensionless).
    pub gradient: Vec3,
}

/// A primitive placed in the world (at rest; motions translate it): convex, except a mesh.
#[derive(Clone, Debug, PartialEq)]
pub enum Primitive {
    /// Box with centre (m), half extents (m) and yaw about world z (rad).
    Cuboid {
        /// Centre (m).
        center: Vec3,
        /// Half extents along the box's own x, y, z (m).
        half: Vec3,
        /// Yaw about world z (rad).
        yaw: f64,
    },
    /// Sphere with centre (m) and radius (m).
    Sphere {
        /// Centre (m).
        center: Vec3,
        /// Radius (m).
        radius: f64,
    },
    /// Cylinder with a vertical axis: centre (m, middle of the axis), radius (m), half height (m).
    Cylinder {
        /// Centre, middle of the axis (m).
        center: Vec3,
        /// Radius (m).
        radius: f64,
        /// Half of the height (m).
        half_height: f64,
    },
    /// A solid bounded by triangles ([`super::mesh`]), placed (m), shared between clones.
    Mesh(Arc<super::mesh::Mesh>),
}

impl Primitive {
    /// Centre of the primitive at rest (m).
    pub fn center(&self) -> Vec3 {
        match *self {
            Primitive::Cuboid { center, .. }
            | Primitive::Sphere { center, .. }
            | Primitive::Cylinder { center, .. } => center,
            Primitive::Mesh(ref m) => m.shape.center(),
        }
    }

    /// Radius (m) of a sphere about [`Primitive::center`] that encloses the primitive.
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Primitive::Cuboid { half, .. } => half.length(),
            Primitive::Sphere { radius, .. } => radius,
            Primitive::Cylinder {
                radius,
                half_height,
                ..
            } => (radius * radius + half_height * half_height).sqrt(),
            Primitive::Mesh(ref m) => m.shape.bounding_radius(),
        }
    }

    /// Axis-aligned bounding box `(min, max)` of the primitive at rest (m).
    pub fn aabb(&self) -> (Vec3, Vec3) {
        match *self {
            Primitive::Cuboid { center, half, yaw } => {
                let (s, c) = yaw.sin_cos();
                let ex = (c * half.x).abs() + (s * half.y).abs();
                let ey = (s * half.x).abs() + (c * half.y).abs();
                let e = Vec3::new(ex, ey, half.z);
                (center - e, center + e)
            }
            Primitive::Sphere { center, radius } => {
                (center - Vec3::splat(radius), center + Vec3::splat(radius))
            }
            Primitive::Cylinder {
                center,
                radius,
                half_height,
            } => {
                let e = Vec3::new(radius, radius, half_height);
                (center - e, center + e)
            }
            Primitive::Mesh(ref m) => m.shape.aabb(),
        }
    }

    /// Signed distance and outward gradient from point `p` (m), the primitive displaced by
    /// `offset` (m). Exact for every primitive (a mesh's sign as [`super::mesh`] says).
    pub fn signed_distance(&self, p: Vec3, offset: Vec3) -> SignedDistance {
        let yaw = match *self {
            Primitive::Cuboid { yaw, .. } => yaw,
            _ => 0.0,
        };
        let (s, c) = yaw.sin_cos();
        self.signed_distance_rotated(p, offset, (c, s))
    }

    /// [`Primitive::signed_distance`] with `(cos, sin)` of a cuboid's yaw given, so that the
    /// world's queries do not recompute them (ignored by the other primitives).
    pub(crate) fn signed_distance_rotated(
        &self,
        p: Vec3,
        offset: Vec3,
        cos_sin: (f64, f64),
    ) -> SignedDistance {
        self.signed_distance_inline(p, offset, cos_sin)
    }

    /// [`Primitive::signed_distance_rotated`], always inlined (into the closed loop's query).
    #[inline(always)]
    pub(crate) fn signed_distance_inline(
        &self,
        p: Vec3,
        offset: Vec3,
        (c, s): (f64, f64),
    ) -> SignedDistance {
        match *self {
            Primitive::Cuboid { center, half, .. } => {
                let d = p - center - offset;
                // World → box frame: rotate by -yaw.
                let q = Vec3::new(c * d.x + s * d.y, -s * d.x + c * d.y, d.z);
                let (dist, gl) = box_sdf(q, half);
                let g = Vec3::new(c * gl.x - s * gl.y, s * gl.x + c * gl.y, gl.z);
                SignedDistance {
                    distance: dist,
                    gradient: g,
                }
            }
            Primitive::Sphere { center, radius } => {
                let d = p - center - offset;
                let n = d.length();
                let gradient = if n > 1e-12 { d / n } else { Vec3::Z };
                SignedDistance {
                    distance: n - radius,
                    gradient,
                }
            }
            Primitive::Cylinder {
                center,
                radius,
                half_height,
            } => {
                let d = p - center - offset;
                let rho = (d.x * d.x + d.y * d.y).sqrt();
                let radial = if rho > 1e-12 {
                    Vec3::new(d.x / rho, d.y / rho, 0.0)
                } else {
                    Vec3::X
                };
                let axial = if d.z >= 0.0 { Vec3::Z } else { -Vec3::Z };
                let a = rho - radius; // radial excess
                let b = d.z.abs() - half_height; // axial excess
                if a > 0.0 && b > 0.0 {
                    let n = (a * a + b * b).sqrt();
                    SignedDistance {
                        distance: n,
                        gradient: (radial * a + axial * b) / n,
                    }
                } else if a >= b {
                    SignedDistance {
                        distance: a,
                        gradient: radial,
                    }
                } else {
                    SignedDistance {
                        distance: b,
                        gradient: axial,
                    }
                }
            }
            Primitive::Mesh(ref m) => m.shape.signed_distance(p - offset),
        }
    }

    /// Exact distance (m) between this primitive (displaced by `offset`, m) and a box with half
    /// extents `half` (m) at position `pos` (m) and attitude `rot`; negative is the penetration
    /// depth when they overlap.
    pub fn box_distance(&self, offset: Vec3, half: Vec3, pos: Vec3, rot: Quat) -> f64 {
        match *self {
            Primitive::Sphere { center, radius } => {
                // Distance from a ball to a box: box SDF at the ball centre, minus the radius.
                let local = rot.inverse() * (center + offset - pos);
                box_sdf(local, half).0 - radius
            }
            Primitive::Cuboid { .. } | Primitive::Cylinder { .. } => {
                self.gjk_box(offset, half, pos, rot, None, f64::MAX)
            }
            Primitive::Mesh(ref m) => {
                let q = pos - offset;
                m.shape
                    .box_distance(half, q, rot, m.shape.signed_distance(q), f64::INFINITY)
            }
        }
    }

    /// GJK (and EPA on overlap) between a box and this cuboid or cylinder (a sphere is not
    /// passed here), from the first support direction `dir` (body frame; the centre-to-centre
    /// one when `None`), stopping with `f64::INFINITY` once the distance is proven above `beat`.
    fn gjk_box(
        &self,
        offset: Vec3,
        half: Vec3,
        pos: Vec3,
        rot: Quat,
        dir: Option<Vec3>,
        beat: f64,
    ) -> f64 {
        let p1 = Pose::from_parts(pos, rot);
        let body = Cuboid::new(half);
        match *self {
            Primitive::Cuboid {
                center,
                half: h2,
                yaw,
            } => {
                let p2 = Pose::from_parts(center + offset, Quat::from_rotation_z(yaw));
                let dir = dir.unwrap_or_else(|| p1.inv_mul(&p2).translation);
                gjk_distance_from(&p1, &body, &p2, &Cuboid::new(h2), dir, beat)
            }
            Primitive::Cylinder {
                center,
                radius,
                half_height,
            } => {
                // parry's cylinder axis is y: rotate it onto world z.
                let p2 = Pose::from_parts(
                    center + offset,
                    Quat::from_rotation_x(std::f64::consts::FRAC_PI_2),
                );
                let dir = dir.unwrap_or_else(|| p1.inv_mul(&p2).translation);
                gjk_distance_from(
                    &p1,
                    &body,
                    &p2,
                    &Cylinder::new(half_height, radius),
                    dir,
                    beat,
                )
            }
            Primitive::Sphere { .. } | Primitive::Mesh(_) => f64::NAN,
        }
    }
}

impl Primitive {
    /// [`Primitive::box_distance`] given the primitive's signed distance `centre` from the box
    /// centre `pos` and the box axes `axes` (the columns of `rot`'s matrix); `cos_sin` as in
    /// [`Primitive::signed_distance_rotated`]. The same value, mostly without GJK:
    ///
    /// the signed distance η_P of a convex primitive is convex, so over the box B
    /// `η_P(x) ≥ η_P(c) + ∇η_P(c)·(x − c) ≥ η_P(c) − h_B(∇η_P(c)) = L`, with h_B the box's
    /// support about its centre c (`Σⱼ hⱼ |Rⱼ·n|`). When L > 0 the box is apart from P and its
    /// distance is `min_B η_P`, between L and `U = η_P(x*)` at the box corner x* that attains
    /// L. Where that corner and the centre share P's nearest face (the usual case beside a
    /// wall or above a roof) U = L up to rounding: a gap below 1e-12 m returns U. Otherwise (an
    /// edge, a corner or a cylinder's curved side nearest) the box is tried side-on
    /// ([`Primitive::side_distance`]), and where that does not apply GJK runs from the direction
    /// −∇η_P(c), which is near the answer, instead of the centre-to-centre one. When L ≤ 0 (the
    /// two may overlap) this is [`Primitive::box_distance`] itself, so that penetration depths
    /// (EPA's, which depend on where GJK started) are unchanged.
    ///
    /// `beat` (m) is the best distance the caller has: a primitive proven farther (L ≥ `beat`,
    /// or GJK's lower bound above it) returns `f64::INFINITY` without the exact value; pass
    /// `f64::INFINITY` for the exact value always.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn box_distance_from_centre(
        &self,
        offset: Vec3,
        half: Vec3,
        pos: Vec3,
        rot: Quat,
        axes: &Mat3,
        centre: SignedDistance,
        cos_sin: (f64, f64),
        beat: f64,
    ) -> f64 {
        if let Primitive::Sphere { .. } = self {
            return self.box_distance(offset, half, pos, rot);
        }
        if let Primitive::Mesh(m) = self {
            // Not convex: the bound below does not hold; the mesh prunes by its own boxes.
            let d = m.shape.box_distance(half, pos - offset, rot, centre, beat);
            return if d >= beat { f64::INFINITY } else { d };
        }
        let n = centre.gradient;
        let along = Vec3::new(axes.x_axis.dot(n), axes.y_axis.dot(n), axes.z_axis.dot(n));
        let lower = centre.distance - along.abs().dot(half);
        if lower <= 0.0 {
            // Possibly overlapping: GJK and EPA as in `box_distance`, so that a penetration
            // depth does not depend on this shortcut.
            return self.box_distance(offset, half, pos, rot);
        }
        if lower >= beat {
            return f64::INFINITY;
        }
        let s = half
            * Vec3::new(
                1f64.copysign(along.x),
                1f64.copysign(along.y),
                1f64.copysign(along.z),
            );
        let corner = pos - axes.x_axis * s.x - axes.y_axis * s.y - axes.z_axis * s.z;
        let upper = self
            .signed_distance_rotated(corner, offset, cos_sin)
            .distance;
        if upper - lower <= 1e-12 {
            return upper;
        }
        if let Some(d) = self.side_distance(offset, half, pos, axes, cos_sin) {
            return d;
        }
        self.gjk_box(offset, half, pos, rot, Some(rot.inverse() * -n), beat)
    }
}

impl Primitive {
    /// The exact distance (m) between a box (half extents `half`, centre `pos`, axes `axes`)
    /// and this prism (a yawed cuboid along any of its axes, or a vertical cylinder, displaced
    /// by `offset`), when the box lies within the prism's range along its axis and apart from
    /// it; `None` otherwise (and for spheres).
    ///
    /// Within that range the distance of a point to the prism is the distance of its projection
    /// to the prism's cross-section, so the box's distance is the distance between the box's
    /// projection (the zonotope spanned by its projected half axes) and the cross-section: a
    /// rectangle for a cuboid (polygon to polygon), a disc for a cylinder (axis point to
    /// polygon, minus the radius). Beside building corners, door frames, table edges, poles and
    /// trunks this replaces GJK and its relative tolerance with a closed form.
    fn side_distance(
        &self,
        offset: Vec3,
        half: Vec3,
        pos: Vec3,
        axes: &Mat3,
        (c, s): (f64, f64),
    ) -> Option<f64> {
        let body = [
            axes.x_axis * half.x,
            axes.y_axis * half.y,
            axes.z_axis * half.z,
        ];
        match *self {
            Primitive::Cylinder {
                center,
                radius,
                half_height,
            } => {
                let centre = center + offset;
                let reach: f64 = body.iter().map(|a| a.z.abs()).sum();
                if pos.z - reach < centre.z - half_height || pos.z + reach > centre.z + half_height
                {
                    return None;
                }
                let footprint = Footprint::new([pos.x, pos.y], body.map(|a| [a.x, a.y]));
                let d = point_polygon_distance([centre.x, centre.y], footprint.vertices())?;
                (d - radius > 0.0).then_some(d - radius)
            }
            Primitive::Cuboid {
                center, half: h, ..
            } => {
                // In the cuboid's frame (rotate by −yaw) the prism can be upright along any of
                // its three axes: the box's distance is then the distance of the projections
                // on the plane across that axis, if the box lies within the axis's range.
                let to_local = |v: Vec3| [c * v.x + s * v.y, -s * v.x + c * v.y, v.z];
                let q = to_local(pos - center - offset);
                let a = body.map(to_local);
                let h = [h.x, h.y, h.z];
                for (k, u, v) in [(2, 0, 1), (0, 1, 2), (1, 2, 0)] {
                    let reach: f64 = a.iter().map(|g| g[k].abs()).sum();
                    if q[k].abs() + reach > h[k] {
                        continue;
                    }
                    let footprint = Footprint::new([q[u], q[v]], a.map(|g| [g[u], g[v]]));
                    let rect = [[-h[u], -h[v]], [h[u], -h[v]], [h[u], h[v]], [-h[u], h[v]]];
                    return polygon_distance(footprint.vertices(), &rect);
                }
                None
            }
            Primitive::Sphere { .. } | Primitive::Mesh(_) => None,
        }
    }
}

/// The projection of a box on a plane: the convex polygon (a zonotope of up to three
/// generators, so up to six vertices, counter-clockwise) its points project onto.
struct Footprint {
    v: [[f64; 2]; 6],
    n: usize,
}

impl Footprint {
    /// The zonotope `centre + Σ tⱼ gⱼ`, tⱼ ∈ [−1, 1] (2-D, m).
    fn new(centre: [f64; 2], generators: [[f64; 2]; 3]) -> Footprint {
        // Generators turned into the upper half plane and sorted by angle; axes seen end-on
        // (projection below 1e-12 m) add no edge.
        let mut gens = [[0.0; 2]; 3];
        let mut m = 0;
        for mut v in generators {
            if v[0] * v[0] + v[1] * v[1] <= 1e-24 {
                continue;
            }
            if v[1] < 0.0 || (v[1] == 0.0 && v[0] < 0.0) {
                v = [-v[0], -v[1]];
            }
            gens[m] = v;
            m += 1;
        }
        let g = &mut gens[..m];
        // By angle: within the upper half plane, a comes first when a × b > 0.
        g.sort_unstable_by(|a, b| 0.0f64.total_cmp(&(a[0] * b[1] - a[1] * b[0])));
        let g = &*g;
        let mut v = [[0.0; 2]; 6];
        // Lowest vertex: the centre minus every generator; then +2g in angle order, then −2g.
        let mut p = centre;
        for q in g {
            p = [p[0] - q[0], p[1] - q[1]];
        }
        let n = 2 * g.len();
        for (k, q) in g.iter().chain(g.iter()).enumerate() {
            v[k] = p;
            let sign = if k < g.len() { 2.0 } else { -2.0 };
            p = [p[0] + sign * q[0], p[1] + sign * q[1]];
        }
        Footprint { v, n }
    }

    fn vertices(&self) -> &[[f64; 2]] {
        &self.v[..self.n]
    }
}

/// Squared distance from point `p` to segment `a b` (2-D, m²).
fn point_segment_2d(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let (px, py) = (p[0] - a[0], p[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        ((px * dx + py * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (ex, ey) = (px - t * dx, py - t * dy);
    ex * ex + ey * ey
}

/// Distance (m) from `p` to the convex counter-clockwise polygon `poly` (at least 2 vertices),
/// `None` when `p` is inside or on it.
fn point_polygon_distance(p: [f64; 2], poly: &[[f64; 2]]) -> Option<f64> {
    let n = poly.len();
    if n < 2 {
        return None;
    }
    let mut outside = false;
    let mut best = f64::INFINITY;
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        let cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
        if cross < 0.0 {
            outside = true;
        }
        best = best.min(point_segment_2d(p, a, b));
    }
    outside.then(|| best.sqrt())
}

/// Distance (m) between two disjoint convex counter-clockwise polygons, `None` when they touch
/// or overlap (no edge normal of either separates them): for disjoint convex polygons the
/// closest pair has a vertex of one on an edge of the other.
fn polygon_distance(a: &[[f64; 2]], b: &[[f64; 2]]) -> Option<f64> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let separates = |p: &[[f64; 2]], q: &[[f64; 2]]| {
        (0..p.len()).any(|k| {
            let (u, w) = (p[k], p[(k + 1) % p.len()]);
            let normal = [w[1] - u[1], u[0] - w[0]]; // outward for counter-clockwise
            q.iter()
                .all(|v| normal[0] * (v[0] - u[0]) + normal[1] * (v[1] - u[1]) > 0.0)
        })
    };
    if !(separates(a, b) || separates(b, a)) {
        return None;
    }
    let mut best = f64::INFINITY;
    for (p, q) in [(a, b), (b, a)] {
        for &v in p {
            for k in 0..q.len() {
                best = best.min(point_segment_2d(v, q[k], q[(k + 1) % q.len()]));
            }
        }
    }
    Some(best.sqrt())
}

/// Signed distance (m) between two convex support-mapped shapes: GJK when they are apart, EPA
/// penetration depth (negative) when they overlap. The EPA buffers are kept per thread, so the
/// query does not allocate once warmed up. GJK starts from the support direction `dir` (in the
/// frame of `p1`; from shape 1 towards shape 2, need not be unit) and stops with
/// `f64::INFINITY` as soon as the distance is proven above `beat` (m; `f64::MAX` for no such
/// bound).
pub(super) fn gjk_distance_from<G1: SupportMap, G2: SupportMap>(
    p1: &Pose,
    s1: &G1,
    p2: &Pose,
    s2: &G2,
    dir: Vec3,
    beat: f64,
) -> f64 {
    let pos12 = p1.inv_mul(p2);
    let dir = dir.try_normalize().unwrap_or(Vec3::X);
    let mut simplex = VoronoiSimplex::new();
    simplex.reset(CsoPoint::from_shapes(&pos12, s1, s2, dir));
    match gjk::closest_points(&pos12, s1, s2, beat, true, &mut simplex) {
        GJKResult::ClosestPoints(a, b, _) => (b - a).length(),
        GJKResult::Intersection => EPA_BUFFERS.with(|epa| {
            match epa.borrow_mut().closest_points(&pos12, s1, s2, &simplex) {
                Some((a, b, n)) => (b - a).dot(n).min(0.0),
                None => 0.0,
            }
        }),
        // Farther than `beat`. (Also parry's answer after 100 iterations: with no bound that
        // case is treated as touching, as before; with one, as not nearer than the bound.)
        GJKResult::NoIntersection(_) if beat < f64::MAX => f64::INFINITY,
        // Not reached with exact distances and no bound; treat as touching.
        GJKResult::Proximity(_) | GJKResult::NoIntersection(_) => 0.0,
    }
}

/// Signed distance (m) between two boxes with half extents `half_a`, `half_b` (m) centred at
/// `pos_a`, `pos_b` (m) with attitudes `rot_a`, `rot_b` (body → world): GJK when apart, the
/// EPA penetration depth (negative) when they overlap. The distance between two vehicles'
/// bodies, for the contacts of a fleet.
pub fn box_box_distance(
    pos_a: Vec3,
    rot_a: Quat,
    half_a: Vec3,
    pos_b: Vec3,
    rot_b: Quat,
    half_b: Vec3,
) -> f64 {
    let p1 = Pose::from_parts(pos_a, rot_a);
    let p2 = Pose::from_parts(pos_b, rot_b);
    let dir = p1.inv_mul(&p2).translation;
    gjk_distance_from(
        &p1,
        &Cuboid::new(half_a),
        &p2,
        &Cuboid::new(half_b),
        dir,
        f64::MAX,
    )
}

thread_local! {
    static EPA_BUFFERS: RefCell<EPA> = RefCell::new(EPA::new());
}

/// Signed distance and outward gradient of an axis-aligned box centred at the origin with
/// half extents `h` (m), at point `q` (m) in the box frame.
pub fn box_sdf(q: Vec3, h: Vec3) -> (f64, Vec3) {
    let d = q.abs() - h;
    let sign = Vec3::new(
        if q.x >= 0.0 { 1.0 } else { -1.0 },
        if q.y >= 0.0 { 1.0 } else { -1.0 },
        if q.z >= 0.0 { 1.0 } else { -1.0 },
    );
    let outside = d.max(Vec3::ZERO);
    let n = outside.length();
    if n > 0.0 {
        (n, outside * sign / n)
    } else {
        // Inside: the nearest face is the one with the largest (least negative) excess.
        if d.x >= d.y && d.x >= d.z {
            (d.x, Vec3::new(sign.x, 0.0, 0.0))
        } else if d.y >= d.z {
            (d.y, Vec3::new(0.0, sign.y, 0.0))
        } else {
            (d.z, Vec3::new(0.0, 0.0, sign.z))
        }
    }
}

/// Rotation matrix of a yaw about z (rad); helper for drawing and scene tools.
pub fn yaw_matrix(yaw: f64) -> Mat3 {
    Mat3::from_rotation_z(yaw)
}
