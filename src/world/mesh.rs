//! Triangle meshes as obstacle shapes (`shape = "mesh"`): loading (Wavefront OBJ through
//! `tobj`, STL through `stl_io`, or triangles written in the scene file), and the queries
//! every other shape answers: signed distance with its gradient and Hessian, the body box's
//! distance, ray casts.
//!
//! A mesh is a solid: its triangles are taken as the closed, outward-oriented surface of the
//! obstacle. The sign of the distance comes from the angle-weighted pseudo-normal of the
//! nearest feature (face, edge or vertex; J. A. Bærentzen, H. Aanæs, "Signed distance
//! computation using the angle weighted pseudonormal", IEEE TVCG 11(3), 2005), exact for a
//! closed, consistently oriented surface; for an open surface a point counts as inside when
//! it lies behind the nearest feature. All queries run through one [`Bvh`] over the triangles.

use super::bvh::{box_point_distance, Bvh};
use super::SignedDistance;
use crate::math::{Mat3, Quat, Vec3};
use std::collections::HashMap;

/// Most triangles one mesh may have (a scene file's `file` beyond it is refused).
pub const MESH_TRIANGLES_MAX: usize = 200_000;

/// Why a mesh could not be made: each names what is wrong; the scene loader adds the file and
/// the field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// The file could not be read (missing, or no permission).
    #[error("cannot read the mesh file `{file}`: {source}")]
    Io {
        /// The file as given.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file's extension names no format quadnav reads.
    #[error("`{0}`: unknown mesh format (allowed: .obj, .stl)")]
    Format(String),
    /// A built-in mesh name (`builtin:NAME`) that quadnav does not ship.
    #[error("`builtin:{0}` is not a mesh quadnav ships (allowed: {list})", list = builtin_names())]
    UnknownBuiltin(String),
    /// The file is not valid in its format.
    #[error("not a valid {format} file: {message}")]
    Malformed {
        /// `OBJ` or `STL`.
        format: &'static str,
        /// The parser's message.
        message: String,
    },
    /// No triangle (or only degenerate ones, of zero area).
    #[error("has no triangles of non-zero area")]
    Empty,
    /// A vertex coordinate is NaN or infinite (after scaling).
    #[error("vertex {index} is not finite: {value:?}")]
    NonFinite {
        /// Index of the vertex.
        index: usize,
        /// Its coordinates.
        value: [f64; 3],
    },
    /// A vertex lies farther from the origin than scene coordinates may.
    #[error("vertex {index} at {value:?} is beyond |coordinate| <= {max} m")]
    OutOfRange {
        /// Index of the vertex.
        index: usize,
        /// Its coordinates.
        value: [f64; 3],
        /// The largest |coordinate| (m).
        max: f64,
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {index} refers to vertex {vertex}, but there are {count} vertices")]
    BadIndex {
        /// Index of the triangle.
        index: usize,
        /// The vertex index it gives.
        vertex: u64,
        /// How many vertices there are.
        count: usize,
    },
    /// More triangles than the budget [`MESH_TRIANGLES_MAX`].
    #[error("has {count} triangles, more than the budget of {max}")]
    TooLarge {
        /// Triangles in the file.
        count: usize,
        /// The budget.
        max: usize,
    },
}

/// The meshes quadnav ships, for `file = "builtin:NAME"`: name and OBJ text.
pub const BUILTIN_MESHES: [(&str, &str); 1] = [(
    "small_office.obj",
    include_str!("../../scenes/meshes/small_office.obj"),
)];

fn builtin_names() -> String {
    BUILTIN_MESHES
        .iter()
        .map(|(n, _)| format!("builtin:{n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Vertices (m) and triangles (indices into the vertices) read from a mesh file: `.obj` or
/// `.stl` by extension (any case), or `builtin:NAME` for a mesh quadnav ships.
///
/// # Errors
/// [`MeshError::Io`], [`MeshError::Format`], [`MeshError::UnknownBuiltin`],
/// [`MeshError::Malformed`]; the geometry itself is checked by [`TriMesh::new`].
pub fn read_mesh_file(file: &str) -> Result<(Vec<Vec3>, Vec<[u32; 3]>), MeshError> {
    if let Some(name) = file.strip_prefix("builtin:") {
        let text = BUILTIN_MESHES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
            .ok_or_else(|| MeshError::UnknownBuiltin(name.to_string()))?;
        return parse_obj(text.as_bytes());
    }
    let lower = file.to_ascii_lowercase();
    let is_obj = lower.ends_with(".obj");
    if !is_obj && !lower.ends_with(".stl") {
        return Err(MeshError::Format(file.to_string()));
    }
    let bytes = std::fs::read(file).map_err(|source| MeshError::Io {
        file: file.to_string(),
        source,
    })?;
    if is_obj {
        parse_obj(&bytes)
    } else {
        parse_stl(&bytes)
    }
}

/// Vertices and triangles of a Wavefront OBJ text (every object and group; faces with more
/// than three vertices are fanned into triangles).
pub fn parse_obj(bytes: &[u8]) -> Result<(Vec<Vec3>, Vec<[u32; 3]>), MeshError> {
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = std::io::BufReader::new(bytes);
    let (models, _) =
        tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed)).map_err(
            |e| MeshError::Malformed {
                format: "OBJ",
                message: e.to_string(),
            },
        )?;
    let (mut vertices, mut triangles) = (Vec::new(), Vec::new());
    for m in &models {
        let base = vertices.len() as u64;
        let p = &m.mesh.positions;
        for v in p.chunks_exact(3) {
            vertices.push(Vec3::new(v[0], v[1], v[2]));
        }
        for (k, t) in m.mesh.indices.chunks_exact(3).enumerate() {
            let idx = [t[0], t[1], t[2]].map(|i| base + i as u64);
            if let Some(&bad) = idx.iter().find(|&&i| i >= vertices.len() as u64) {
                return Err(MeshError::BadIndex {
                    index: triangles.len() + k,
                    vertex: bad,
                    count: vertices.len(),
                });
            }
            triangles.push(idx.map(|i| i as u32));
        }
    }
    Ok((vertices, triangles))
}

/// Vertices and triangles of an STL file (binary or ASCII).
pub fn parse_stl(bytes: &[u8]) -> Result<(Vec<Vec3>, Vec<[u32; 3]>), MeshError> {
    let mut cursor = std::io::Cursor::new(bytes);
    let mesh = stl_io::read_stl(&mut cursor).map_err(|e| MeshError::Malformed {
        format: "STL",
        message: e.to_string(),
    })?;
    let vertices = mesh
        .vertices
        .iter()
        .map(|v| Vec3::new(v[0] as f64, v[1] as f64, v[2] as f64))
        .collect::<Vec<_>>();
    let mut triangles = Vec::with_capacity(mesh.faces.len());
    for (k, f) in mesh.faces.iter().enumerate() {
        if let Some(&bad) = f.vertices.iter().find(|&&i| i >= vertices.len()) {
            return Err(MeshError::BadIndex {
                index: k,
                vertex: bad as u64,
                count: vertices.len(),
            });
        }
        triangles.push(f.vertices.map(|i| i as u32));
    }
    Ok((vertices, triangles))
}

/// Which feature of a triangle a point is nearest to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Feature {
    Face,
    /// Edge k: 0 = ab, 1 = bc, 2 = ca.
    Edge(u8),
    /// Vertex k: 0 = a, 1 = b, 2 = c.
    Vertex(u8),
}

/// One triangle with what the queries need.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tri {
    v: [Vec3; 3],
    /// Unit face normal (counter-clockwise winding seen from outside).
    normal: Vec3,
    /// Pseudo-normals of the edges ab, bc, ca (sum of the adjacent faces' normals).
    edge: [Vec3; 3],
    /// Vertex indices (for the vertex pseudo-normals).
    idx: [u32; 3],
}

/// The point of triangle `abc` nearest to `p`, and its feature (C. Ericson, *Real-Time
/// Collision Detection*, 2005, §5.1.5).
fn closest_on_triangle(p: Vec3, [a, b, c]: [Vec3; 3]) -> (Vec3, Feature) {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex(0));
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (a + ab * (d1 / (d1 - d3)), Feature::Edge(0));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (a + ac * (d2 / (d2 - d6)), Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, Feature::Edge(1));
    }
    let denom = 1.0 / (va + vb + vc);
    (a + ab * (vb * denom) + ac * (vc * denom), Feature::Face)
}

/// The nearest point of a mesh to a query point.
#[derive(Clone, Copy, Debug)]
struct Nearest {
    distance: f64,
    point: Vec3,
    tri: u32,
    feature: Feature,
}

/// A solid bounded by triangles, placed in the world at rest (m), with a [`Bvh`] over them.
#[derive(Clone)]
pub struct TriMesh {
    /// Vertices after merging exact duplicates (m).
    vertices: Vec<Vec3>,
    /// Triangles as indices into `vertices`, in the order given (degenerate ones dropped).
    indices: Vec<[u32; 3]>,
    /// Triangles in the hierarchy's leaf order.
    tris: Vec<Tri>,
    /// The same triangles for ray casts, compact: `a`, `b − a`, `c − a` (m).
    ray: Vec<[Vec3; 3]>,
    /// Angle-weighted pseudo-normal of each vertex.
    vertex_normals: Vec<Vec3>,
    bvh: Bvh,
    lo: Vec3,
    hi: Vec3,
    center: Vec3,
    radius: f64,
}

impl std::fmt::Debug for TriMesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TriMesh")
            .field("vertices", &self.vertices.len())
            .field("triangles", &self.tris.len())
            .field("aabb", &(self.lo, self.hi))
            .finish()
    }
}

/// Two meshes are equal when they have the same vertices and triangles, in the same order.
impl PartialEq for TriMesh {
    fn eq(&self, o: &Self) -> bool {
        self.vertices == o.vertices && self.indices == o.indices
    }
}

impl TriMesh {
    /// The mesh of `triangles` (indices into `vertices`, m), at most `max_triangles` of them.
    /// Exact duplicate vertices are merged and triangles of zero area dropped.
    ///
    /// # Errors
    /// [`MeshError::TooLarge`], [`MeshError::BadIndex`], [`MeshError::NonFinite`],
    /// [`MeshError::Empty`].
    ///
    /// # Example
    ///
    /// ```
    /// use quadnav::math::Vec3;
    /// use quadnav::world::mesh::TriMesh;
    ///
    /// // A tetrahedron, outward faces counter-clockwise.
    /// let v = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
    /// let t = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    /// let m = TriMesh::new(&v, &t, 100)?;
    /// assert!(m.signed_distance(Vec3::splat(0.1)).distance < 0.0);
    /// assert!((m.signed_distance(Vec3::new(0.2, 0.2, -1.0)).distance - 1.0).abs() < 1e-12);
    /// # Ok::<(), quadnav::world::mesh::MeshError>(())
    /// ```
    pub fn new(
        vertices: &[Vec3],
        triangles: &[[u32; 3]],
        max_triangles: usize,
    ) -> Result<TriMesh, MeshError> {
        if triangles.len() > max_triangles {
            return Err(MeshError::TooLarge {
                count: triangles.len(),
                max: max_triangles,
            });
        }
        for (index, v) in vertices.iter().enumerate() {
            if !crate::math::finite(*v) {
                return Err(MeshError::NonFinite {
                    index,
                    value: v.to_array(),
                });
            }
        }
        // Merge exact duplicates (STL repeats every corner).
        let mut remap = Vec::with_capacity(vertices.len());
        let mut unique: Vec<Vec3> = Vec::new();
        let mut seen: HashMap<[u64; 3], u32> = HashMap::new();
        for v in vertices {
            let key = [v.x, v.y, v.z].map(|x| (x + 0.0).to_bits());
            let id = *seen.entry(key).or_insert_with(|| {
                unique.push(*v);
                (unique.len() - 1) as u32
            });
            remap.push(id);
        }
        let mut tris = Vec::with_capacity(triangles.len());
        for (index, t) in triangles.iter().enumerate() {
            if let Some(&bad) = t.iter().find(|&&i| i as usize >= vertices.len()) {
                return Err(MeshError::BadIndex {
                    index,
                    vertex: bad as u64,
                    count: vertices.len(),
                });
            }
            let idx = t.map(|i| remap[i as usize]);
            let v = idx.map(|i| unique[i as usize]);
            let n = (v[1] - v[0]).cross(v[2] - v[0]);
            let len = n.length();
            if len.is_nan()
                || len <= 0.0
                || idx[0] == idx[1]
                || idx[1] == idx[2]
                || idx[0] == idx[2]
            {
                continue;
            }
            tris.push(Tri {
                v,
                normal: n / len,
                edge: [Vec3::ZERO; 3],
                idx,
            });
        }
        if tris.is_empty() {
            return Err(MeshError::Empty);
        }
        // Edge pseudo-normals: the sum of the normals of the faces sharing the edge.
        let mut edges: HashMap<(u32, u32), Vec3> = HashMap::new();
        let key = |a: u32, b: u32| (a.min(b), a.max(b));
        for t in &tris {
            for k in 0..3 {
                *edges
                    .entry(key(t.idx[k], t.idx[(k + 1) % 3]))
                    .or_insert(Vec3::ZERO) += t.normal;
            }
        }
        let mut vertex_normals = vec![Vec3::ZERO; unique.len()];
        for t in &mut tris {
            for k in 0..3 {
                let e = edges[&key(t.idx[k], t.idx[(k + 1) % 3])];
                t.edge[k] = e.normalize_or(t.normal);
                // Angle at corner k.
                let (p, q, r) = (t.v[k], t.v[(k + 1) % 3], t.v[(k + 2) % 3]);
                let angle = (q - p).angle_between(r - p);
                vertex_normals[t.idx[k] as usize] += t.normal * angle;
            }
        }
        for n in &mut vertex_normals {
            *n = n.normalize_or(Vec3::Z);
        }
        let boxes: Vec<(Vec3, Vec3)> = tris
            .iter()
            .map(|t| {
                (
                    t.v[0].min(t.v[1]).min(t.v[2]),
                    t.v[0].max(t.v[1]).max(t.v[2]),
                )
            })
            .collect();
        let indices = tris.iter().map(|t| t.idx).collect();
        let mut bvh = Bvh::build(&boxes);
        let tris: Vec<Tri> = bvh.order().iter().map(|&i| tris[i as usize]).collect();
        bvh.use_leaf_order();
        let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
        for t in &tris {
            for v in t.v {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        let center = (lo + hi) * 0.5;
        let radius = tris
            .iter()
            .flat_map(|t| t.v)
            .map(|v| (v - center).length())
            .fold(0.0, f64::max);
        let ray = tris
            .iter()
            .map(|t| [t.v[0], t.v[1] - t.v[0], t.v[2] - t.v[0]])
            .collect();
        Ok(TriMesh {
            vertices: unique,
            indices,
            tris,
            ray,
            vertex_normals,
            bvh,
            lo,
            hi,
            center,
            radius,
        })
    }

    /// Number of triangles (after dropping degenerate ones).
    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    /// The triangles' corners (m), in the hierarchy's order.
    pub fn triangles(&self) -> impl Iterator<Item = [Vec3; 3]> + '_ {
        self.tris.iter().map(|t| t.v)
    }

    /// The distinct vertices (m).
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices
    }

    /// The triangles as indices into [`TriMesh::vertices`], in the order given (degenerate
    /// ones dropped): with the vertices, what rebuilds an equal mesh.
    pub fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }

    /// Axis-aligned bounding box `(min, max)` (m).
    pub fn aabb(&self) -> (Vec3, Vec3) {
        (self.lo, self.hi)
    }

    /// Centre of the bounding box (m).
    pub fn center(&self) -> Vec3 {
        self.center
    }

    /// Radius (m) of a sphere about [`TriMesh::center`] enclosing every vertex.
    pub fn bounding_radius(&self) -> f64 {
        self.radius
    }

    fn nearest(&self, p: Vec3) -> Nearest {
        let mut out = Nearest {
            distance: f64::INFINITY,
            point: p,
            tri: 0,
            feature: Feature::Face,
        };
        self.bvh.best(
            f64::INFINITY,
            |lo, hi| box_point_distance(lo, hi, p),
            |i, best| {
                let (q, feature) = closest_on_triangle(p, self.tris[i as usize].v);
                let d = (p - q).length();
                if d < best {
                    out = Nearest {
                        distance: d,
                        point: q,
                        tri: i,
                        feature,
                    };
                }
                d
            },
        );
        out
    }

    /// The pseudo-normal of a feature.
    fn pseudo_normal(&self, n: &Nearest) -> Vec3 {
        let t = &self.tris[n.tri as usize];
        match n.feature {
            Feature::Face => t.normal,
            Feature::Edge(k) => t.edge[k as usize],
            Feature::Vertex(k) => self.vertex_normals[t.idx[k as usize] as usize],
        }
    }

    /// Signed distance (m) from `p` (m, the mesh's frame at rest) to the surface, negative
    /// inside, with the outward unit gradient.
    pub fn signed_distance(&self, p: Vec3) -> SignedDistance {
        let n = self.nearest(p);
        let pn = self.pseudo_normal(&n);
        let w = p - n.point;
        let inside = w.dot(pn) < 0.0;
        let gradient = if n.distance > 1e-12 {
            let g = w / n.distance;
            if inside {
                -g
            } else {
                g
            }
        } else {
            pn
        };
        SignedDistance {
            distance: if inside { -n.distance } else { n.distance },
            gradient,
        }
    }

    /// Hessian (1/m) of the signed distance at `p` outside the mesh: zero beside a face,
    /// `(I − nnᵀ − eeᵀ)/d` beside an edge of direction e (a cylinder of radius 0 about it),
    /// `(I − nnᵀ)/d` beside a vertex (a sphere of radius 0); zero inside.
    pub fn hessian(&self, p: Vec3) -> Mat3 {
        let n = self.nearest(p);
        let w = p - n.point;
        if n.distance < 1e-12 || w.dot(self.pseudo_normal(&n)) < 0.0 {
            return Mat3::ZERO;
        }
        let outer = |a: Vec3, b: Vec3| Mat3::from_cols(a * b.x, a * b.y, a * b.z);
        let g = w / n.distance;
        let t = &self.tris[n.tri as usize];
        match n.feature {
            Feature::Face => Mat3::ZERO,
            Feature::Edge(k) => {
                let e = (t.v[(k as usize + 1) % 3] - t.v[k as usize]).normalize();
                (Mat3::IDENTITY - outer(g, g) - outer(e, e)) * (1.0 / n.distance)
            }
            Feature::Vertex(_) => (Mat3::IDENTITY - outer(g, g)) * (1.0 / n.distance),
        }
    }

    /// The first surface along the ray `origin + t dir` (m; `dir` unit) with `t ∈ [0, t_max]`:
    /// Möller–Trumbore on the triangles the hierarchy admits (both sides of each triangle).
    #[inline]
    pub fn ray_cast(&self, origin: Vec3, dir: Vec3, t_max: f64) -> Option<f64> {
        self.bvh
            .cast(origin, dir, t_max, |i, best| {
                ray_edges(origin, dir, &self.ray[i as usize], best)
            })
            .map(|(t, _)| t)
    }

    /// [`TriMesh::ray_cast`] through the binary tree ([`Bvh::cast_binary`]): the reference of
    /// the tests.
    #[cfg(test)]
    pub(crate) fn ray_cast_binary(&self, origin: Vec3, dir: Vec3, t_max: f64) -> Option<f64> {
        self.bvh
            .cast_binary(origin, dir, t_max, |i, best| {
                ray_edges(origin, dir, &self.ray[i as usize], best)
            })
            .map(|(t, _)| t)
    }

    /// The triangles some ray from `origin` (in the mesh's frame at rest, m) with a direction
    /// in `dirs` may meet at `t ≤ t_bound` (m), onto `out` ([`Bvh::cull`]; items are the
    /// triangles of [`TriMesh::prepare_triangle`]).
    pub(crate) fn cull(
        &self,
        origin: Vec3,
        dirs: &super::bvh::DirBox,
        t_bound: f64,
        out: &mut Vec<super::bvh::Culled>,
    ) {
        self.bvh.cull(origin, dirs, t_bound, out);
    }

    /// Triangle `i` (an item of [`TriMesh::cull`]) with what its ray test computes from the
    /// origin `o` (m) alone worked out.
    #[inline]
    pub(crate) fn prepare_triangle(&self, i: u32, o: Vec3) -> PreparedTriangle {
        let [a, e1, e2] = self.ray[i as usize];
        let s = o - a;
        let q = s.cross(e1);
        PreparedTriangle {
            e1,
            e2,
            s,
            q,
            e2q: e2.dot(q),
        }
    }

    /// Distance (m) from a box (half extents `half`, centre `pos`, attitude `rot`, in the
    /// mesh's frame at rest) to the mesh; `centre` is the mesh's signed distance at `pos`.
    ///
    /// Apart, it is the least GJK distance between the box and a triangle (triangles whose
    /// bounding box is farther than the best so far, less the box's circumradius, skipped),
    /// exact to GJK's tolerance. Touching or inside, it is `min(L, 0)` with
    /// `L = d(c) − Σⱼ hⱼ |Rⱼ·∇d(c)|` (the centre's distance less the box's reach along the
    /// gradient): the penetration depth at a face, an estimate elsewhere, never positive.
    /// A result at or above `beat` (m) may be returned as `f64::INFINITY`.
    pub fn box_distance(
        &self,
        half: Vec3,
        pos: Vec3,
        rot: Quat,
        centre: SignedDistance,
        beat: f64,
    ) -> f64 {
        let axes = Mat3::from_quat(rot);
        let n = centre.gradient;
        let reach = half.x * axes.x_axis.dot(n).abs()
            + half.y * axes.y_axis.dot(n).abs()
            + half.z * axes.z_axis.dot(n).abs();
        let lower = centre.distance - reach;
        if centre.distance <= 0.0 {
            return lower.min(0.0);
        }
        let r = half.length();
        if centre.distance - r >= beat {
            return f64::INFINITY;
        }
        let body = parry3d_f64::shape::Cuboid::new(half);
        let p1 = parry3d_f64::math::Pose::from_parts(pos, rot);
        let id = parry3d_f64::math::Pose::IDENTITY;
        let inv = rot.inverse();
        let best = self.bvh.best(
            beat,
            |lo, hi| box_point_distance(lo, hi, pos) - r,
            |i, best| {
                let v = self.tris[i as usize].v;
                let tri = parry3d_f64::shape::Triangle::new(v[0], v[1], v[2]);
                let dir = inv * ((v[0] + v[1] + v[2]) / 3.0 - pos);
                let d = super::shapes::gjk_distance_from(
                    &p1,
                    &body,
                    &id,
                    &tri,
                    dir,
                    best.min(f64::MAX),
                );
                if d <= 0.0 {
                    f64::NEG_INFINITY
                } else {
                    d
                }
            },
        );
        match best {
            Some((d, _)) if d == f64::NEG_INFINITY => lower.min(0.0),
            Some((d, _)) => d,
            None => f64::INFINITY,
        }
    }
}

/// Möller–Trumbore ray–triangle intersection: `t` in `[0, t_max)` of the hit, either side, of
/// the triangle given as its first vertex and its two edges from it (`a`, `b − a`, `c − a`),
/// as a mesh keeps them for ray casts.
#[inline]
fn ray_edges(o: Vec3, d: Vec3, [a, e1, e2]: &[Vec3; 3], t_max: f64) -> Option<f64> {
    let (e1, e2) = (*e1, *e2);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - *a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t >= 0.0 && t < t_max).then_some(t)
}

/// One triangle's ray test from a fixed origin ([`TriMesh::prepare_triangle`]): its edges,
/// the origin less its first vertex `s`, `q = s × e1` and `e2 · q`, as `ray_edges` computes
/// them, so the same `t` to the bit.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PreparedTriangle {
    e1: Vec3,
    e2: Vec3,
    s: Vec3,
    q: Vec3,
    e2q: f64,
}

impl PreparedTriangle {
    /// `ray_edges` of the ray of direction `d` (unit) from the prepared origin: `t` in
    /// `[0, t_max)` (m) of the hit, either side.
    #[inline]
    pub(crate) fn cast(&self, d: Vec3, t_max: f64) -> Option<f64> {
        let p = d.cross(self.e2);
        let det = self.e1.dot(p);
        if det.abs() < 1e-300 {
            return None;
        }
        let inv = 1.0 / det;
        let u = self.s.dot(p) * inv;
        if !(0.0..=1.0).contains(&u) {
            return None;
        }
        let v = d.dot(self.q) * inv;
        if v < 0.0 || u + v > 1.0 {
            return None;
        }
        let t = self.e2q * inv;
        (t >= 0.0 && t < t_max).then_some(t)
    }
}

/// Where a mesh obstacle's triangles came from, so that a scene can be written back.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshSource {
    /// A file (`.obj`, `.stl`, or `builtin:NAME`), scaled per axis, yawed and then moved so
    /// that the file's origin is at `center`.
    File {
        /// The file as resolved when loading (a path readable from the working folder, or
        /// `builtin:NAME`).
        file: String,
        /// Scale per axis (dimensionless).
        scale: Vec3,
        /// Where the file's origin goes (m).
        center: Vec3,
        /// Yaw about z (rad).
        yaw: f64,
    },
    /// Vertices and triangles given in the scene or in code, already placed.
    Inline,
}

/// A mesh obstacle shape: the triangles, placed, and where they came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// Where the triangles came from.
    pub source: MeshSource,
    /// The triangles (m, the world at rest).
    pub shape: TriMesh,
}

impl Mesh {
    /// Places `vertices` (m, the file's frame): scaled per axis by `scale`, yawed by `yaw`
    /// (rad), moved to `center` (m).
    pub fn place(vertices: &[Vec3], scale: Vec3, center: Vec3, yaw: f64) -> Vec<Vec3> {
        let r = Mat3::from_rotation_z(yaw);
        vertices.iter().map(|v| center + r * (*v * scale)).collect()
    }
}

/// The 12 triangles of a box (centre, half extents, yaw about z; m, rad), outward.
pub fn box_triangles(center: Vec3, half: Vec3, yaw: f64) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let r = Mat3::from_rotation_z(yaw);
    let mut v = Vec::with_capacity(8);
    for k in 0..8 {
        let s = Vec3::new(
            if k & 1 == 0 { -1.0 } else { 1.0 },
            if k & 2 == 0 { -1.0 } else { 1.0 },
            if k & 4 == 0 { -1.0 } else { 1.0 },
        );
        v.push(center + r * (s * half));
    }
    // Faces -x, +x, -y, +y, -z, +z, counter-clockwise from outside.
    let t = vec![
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5],
        [0, 1, 5],
        [0, 5, 4],
        [2, 6, 7],
        [2, 7, 3],
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6],
    ];
    (v, t)
}

/// Triangles of a primitive at rest (m): a box exactly (12 triangles), a cylinder as a
/// `segments`-sided prism, a sphere as a UV sphere of `segments` meridians and `segments / 2`
/// parallels (both inscribed), a mesh as it is. Outward, counter-clockwise.
pub fn triangulate(p: &super::Primitive, segments: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    use super::Primitive;
    let n = segments.max(3);
    match p {
        Primitive::Cuboid { center, half, yaw } => box_triangles(*center, *half, *yaw),
        Primitive::Cylinder {
            center,
            radius,
            half_height,
        } => {
            let mut v = Vec::with_capacity(2 * n + 2);
            for k in 0..n {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                let (s, c) = a.sin_cos();
                v.push(*center + Vec3::new(radius * c, radius * s, -half_height));
                v.push(*center + Vec3::new(radius * c, radius * s, *half_height));
            }
            let (bot, top) = (v.len() as u32, v.len() as u32 + 1);
            v.push(*center - Vec3::Z * *half_height);
            v.push(*center + Vec3::Z * *half_height);
            let mut t = Vec::with_capacity(4 * n);
            for k in 0..n as u32 {
                let j = (k + 1) % n as u32;
                let (b0, t0, b1, t1) = (2 * k, 2 * k + 1, 2 * j, 2 * j + 1);
                t.push([b0, b1, t1]);
                t.push([b0, t1, t0]);
                t.push([bot, b1, b0]);
                t.push([top, t0, t1]);
            }
            (v, t)
        }
        Primitive::Sphere { center, radius } => {
            let (nl, nm) = ((n / 2).max(2), n);
            let mut v = vec![*center + Vec3::Z * *radius];
            for i in 1..nl {
                let th = std::f64::consts::PI * i as f64 / nl as f64;
                for j in 0..nm {
                    let ph = std::f64::consts::TAU * j as f64 / nm as f64;
                    v.push(
                        *center
                            + Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos())
                                * *radius,
                    );
                }
            }
            v.push(*center - Vec3::Z * *radius);
            let south = (v.len() - 1) as u32;
            let ring = |i: usize, j: usize| (1 + (i - 1) * nm + j % nm) as u32;
            let mut t = Vec::new();
            for j in 0..nm {
                t.push([0, ring(1, j), ring(1, j + 1)]);
                t.push([south, ring(nl - 1, j + 1), ring(nl - 1, j)]);
            }
            for i in 1..nl - 1 {
                for j in 0..nm {
                    let (a, b, c, d) = (
                        ring(i, j),
                        ring(i, j + 1),
                        ring(i + 1, j),
                        ring(i + 1, j + 1),
                    );
                    t.push([a, c, d]);
                    t.push([a, d, b]);
                }
            }
            (v, t)
        }
        Primitive::Mesh(m) => (m.shape.vertices().to_vec(), m.shape.indices().to_vec()),
    }
}

/// One named object of an OBJ file: name, vertices (m), triangles (indices from 0).
pub type ObjObject = (String, Vec<Vec3>, Vec<[u32; 3]>);

/// A Wavefront OBJ text of named objects (vertices in m, triangles indexing each object's own
/// vertices from 0), as quadnav writes its meshes.
pub fn write_obj(header: &str, objects: &[ObjObject]) -> String {
    let mut out = String::new();
    for line in header.lines() {
        out.push_str(&format!("# {line}\n"));
    }
    let mut base = 1;
    for (name, v, t) in objects {
        out.push_str(&format!("o {name}\n"));
        for p in v {
            out.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
        }
        for tri in t {
            out.push_str(&format!(
                "f {} {} {}\n",
                tri[0] as usize + base,
                tri[1] as usize + base,
                tri[2] as usize + base
            ));
        }
        base += v.len();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Primitive;
    use rand::{RngExt, SeedableRng};

    fn cube() -> (TriMesh, Primitive) {
        let (c, h, yaw) = (Vec3::new(1.0, 2.0, 0.7), Vec3::new(0.5, 0.3, 0.7), 0.4);
        let (v, t) = box_triangles(c, h, yaw);
        (
            TriMesh::new(&v, &t, 100).unwrap(),
            Primitive::Cuboid {
                center: c,
                half: h,
                yaw,
            },
        )
    }

    #[test]
    fn given_a_box_as_12_triangles_then_its_signed_distance_and_gradient_are_the_boxs() {
        // GIVEN a yawed box and the same box as a mesh
        let (mesh, prim) = cube();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for _ in 0..20_000 {
            // WHEN queried at points inside, near and far from it
            let p = Vec3::new(
                rng.random_range(-1.0..3.0),
                rng.random_range(0.0..4.0),
                rng.random_range(-1.0..2.5),
            );
            let m = mesh.signed_distance(p);
            let b = prim.signed_distance(p, Vec3::ZERO);
            // THEN the distance agrees to rounding, its sign too, and so does the gradient
            // where it is defined (away from the medial surface inside)
            assert!(
                (m.distance - b.distance).abs() < 1e-12,
                "{p}: {m:?} vs {b:?}"
            );
            if b.distance > 1e-9 {
                assert!((m.gradient - b.gradient).length() < 1e-9, "{p}");
            }
        }
    }

    #[test]
    fn given_a_box_as_a_mesh_then_rays_hit_where_the_box_is() {
        let (mesh, prim) = cube();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let mut hits = 0;
        for _ in 0..5000 {
            let o = Vec3::new(
                rng.random_range(-2.0..4.0),
                rng.random_range(-1.0..5.0),
                rng.random_range(-1.0..3.0),
            );
            if prim.signed_distance(o, Vec3::ZERO).distance <= 0.0 {
                continue;
            }
            let target = Vec3::new(
                rng.random_range(0.4..1.6),
                rng.random_range(1.6..2.4),
                rng.random_range(0.0..1.4),
            );
            let d = (target - o).normalize();
            if let Some(t) = mesh.ray_cast(o, d, 20.0) {
                hits += 1;
                // THEN the hit point is on the box surface and the ray was outside before it
                let q = o + d * t;
                assert!(prim.signed_distance(q, Vec3::ZERO).distance.abs() < 1e-9);
                assert!(
                    prim.signed_distance(o + d * (t * 0.99), Vec3::ZERO)
                        .distance
                        > 0.0
                );
            }
        }
        assert!(hits > 1000, "{hits}");
    }

    #[test]
    fn given_a_body_near_a_box_mesh_then_its_distance_is_the_primitive_boxs() {
        let (mesh, prim) = cube();
        let half = Vec3::new(0.175, 0.15, 0.02);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..3000 {
            let pos = Vec3::new(
                rng.random_range(-0.5..2.5),
                rng.random_range(0.5..3.5),
                rng.random_range(-0.5..2.0),
            );
            let rot = Quat::from_rotation_z(rng.random_range(-3.0..3.0))
                * Quat::from_rotation_x(rng.random_range(-0.4..0.4));
            let want = prim.box_distance(Vec3::ZERO, half, pos, rot);
            if want <= 1e-3 {
                continue;
            }
            let got = mesh.box_distance(half, pos, rot, mesh.signed_distance(pos), f64::INFINITY);
            assert!((got - want).abs() < 1e-6, "{pos}: {got} vs {want}");
        }
    }

    #[test]
    fn given_bad_geometry_then_the_error_names_it() {
        let v = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        assert!(matches!(
            TriMesh::new(&v, &[[0, 1, 5]], 10),
            Err(MeshError::BadIndex { vertex: 5, .. })
        ));
        assert!(matches!(
            TriMesh::new(&v, &[[0, 1, 1]], 10),
            Err(MeshError::Empty)
        ));
        assert!(matches!(
            TriMesh::new(
                &[Vec3::ZERO, Vec3::X, Vec3::new(0.0, f64::NAN, 0.0)],
                &[[0, 1, 2]],
                10
            ),
            Err(MeshError::NonFinite { index: 2, .. })
        ));
        assert!(matches!(
            TriMesh::new(&v, &[[0, 1, 2]; 11], 10),
            Err(MeshError::TooLarge { count: 11, .. })
        ));
        assert!(matches!(
            parse_obj(b"v 0 0 0\nv 1 0 0\nf 1 2 x\n"),
            Err(MeshError::Malformed { .. })
        ));
        assert!(matches!(
            read_mesh_file("/nonexistent/file.obj"),
            Err(MeshError::Io { .. })
        ));
        assert!(matches!(read_mesh_file("a.ply"), Err(MeshError::Format(_))));
    }
}
