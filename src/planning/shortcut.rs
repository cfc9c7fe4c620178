//! Deterministic shortcut simplification of a planned path.
//!
//! Greedy: from the current vertex, jump to the farthest later vertex whose straight segment
//! is valid ([`segment_valid`], the same check RRT-Connect uses), and repeat from there; the
//! whole pass is repeated until it removes nothing. [`shortcut`] then densifies the path and
//! repeats the greedy pass on the dense points (like OMPL's `shortcutPath` on interpolated
//! states), which pulls the path taut around the inflated obstacles: its corners end up at the
//! margin from the obstacle edges they wrap around, the way the simplified OMPL paths of the
//! thesis do. No random numbers are drawn, so the result depends only on the input path and
//! the world.

use super::validity::segment_valid;
use super::{Bounds, ClearanceQuery};
use crate::math::Vec3;

/// Length (m) of the polyline through `path` (0 for fewer than two points).
pub fn path_length(path: &[Vec3]) -> f64 {
    path.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// Shortcut of `path` (m): a subsequence of its vertices, with the same first and last point,
/// whose every segment either passes [`segment_valid`] with `margin` (m) and `resolution` (m)
/// or was already a segment of `path`.
///
/// From each kept vertex the farthest later vertex reachable by a valid straight segment is
/// kept next (falling back to the next vertex when none is, so an invalid input edge is kept
/// rather than made worse); the pass is repeated until nothing changes. By the triangle
/// inequality the result is never longer than `path`. Paths of fewer than three points are
/// returned unchanged. O(n²) segment checks in the worst case.
pub fn shortcut<C: ClearanceQuery + ?Sized>(
    world: &C,
    bounds: &Bounds,
    path: &[Vec3],
    margin: f64,
    resolution: f64,
) -> Vec<Vec3> {
    let mut current = vertex_shortcut(world, bounds, path, margin, resolution);
    // Taut pulling: densify, let every point slide towards the midpoint of its neighbours as
    // far as the segments stay valid (an elastic band), shortcut again; until the length
    // stops improving.
    let spacing = (10.0 * resolution).max(0.05);
    for _ in 0..40 {
        let mut dense = densify(&current, spacing);
        relax(world, bounds, &mut dense, margin, resolution, 40);
        let next = drop_collinear(&vertex_shortcut(world, bounds, &dense, margin, resolution));
        let improved = path_length(&next) < path_length(&current) - 1e-4;
        if path_length(&next) < path_length(&current) {
            current = next;
        }
        if !improved {
            break;
        }
    }
    current
}

/// `sweeps` passes of elastic-band relaxation: each interior point moves towards the midpoint
/// of its neighbours by the largest of 1, 1/2, 1/4 of the way that keeps both of its segments
/// valid. Every accepted move keeps the path valid and does not lengthen it.
fn relax<C: ClearanceQuery + ?Sized>(
    world: &C,
    bounds: &Bounds,
    p: &mut [Vec3],
    margin: f64,
    resolution: f64,
    sweeps: usize,
) {
    let n = p.len();
    // A point whose neighbourhood did not change since its last try would fail again: only
    // points next to a moved point are retried.
    let mut dirty = vec![true; n];
    let mut next_dirty = vec![false; n];
    for _ in 0..sweeps {
        let mut moved = 0.0;
        next_dirty.fill(false);
        for i in 1..n.saturating_sub(1) {
            if !(dirty[i - 1] || dirty[i] || dirty[i + 1]) {
                continue;
            }
            let d = (p[i - 1] + p[i + 1]) * 0.5 - p[i];
            if d.length() < 5e-4 {
                continue;
            }
            for frac in [1.0, 0.5, 0.25] {
                let q = p[i] + d * frac;
                if segment_valid(world, bounds, p[i - 1], q, margin, resolution)
                    && segment_valid(world, bounds, q, p[i + 1], margin, resolution)
                {
                    p[i] = q;
                    moved += d.length() * frac;
                    next_dirty[i] = true;
                    break;
                }
            }
        }
        std::mem::swap(&mut dirty, &mut next_dirty);
        if moved < 5e-4 {
            break;
        }
    }
}

/// Greedy vertex shortcut repeated until it removes nothing.
fn vertex_shortcut<C: ClearanceQuery + ?Sized>(
    world: &C,
    bounds: &Bounds,
    path: &[Vec3],
    margin: f64,
    resolution: f64,
) -> Vec<Vec3> {
    let mut current = path.to_vec();
    loop {
        let next = shortcut_pass(world, bounds, &current, margin, resolution);
        if next.len() == current.len() {
            return current;
        }
        current = next;
    }
}

/// The path with extra points on each segment, at most `spacing` (m) apart.
fn densify(path: &[Vec3], spacing: f64) -> Vec<Vec3> {
    let mut out = Vec::with_capacity(path.len() * 4);
    for w in path.windows(2) {
        let n = ((w[0].distance(w[1]) / spacing).ceil() as usize).max(1);
        for k in 0..n {
            out.push(w[0].lerp(w[1], k as f64 / n as f64));
        }
    }
    if let Some(last) = path.last() {
        out.push(*last);
    }
    out
}

/// Removes interior points where the path goes straight on (within 1e-9 rad-ish).
fn drop_collinear(path: &[Vec3]) -> Vec<Vec3> {
    let mut out: Vec<Vec3> = Vec::with_capacity(path.len());
    for &p in path {
        if out.len() >= 2 {
            let a = out[out.len() - 2];
            let b = out[out.len() - 1];
            let (u, v) = (b - a, p - b);
            if u.cross(v).length() <= 1e-9 * u.length() * v.length() && u.dot(v) > 0.0 {
                out.pop();
            }
        }
        out.push(p);
    }
    out
}

/// One greedy farthest-valid-vertex pass.
fn shortcut_pass<C: ClearanceQuery + ?Sized>(
    world: &C,
    bounds: &Bounds,
    path: &[Vec3],
    margin: f64,
    resolution: f64,
) -> Vec<Vec3> {
    let n = path.len();
    if n < 3 {
        return path.to_vec();
    }
    let mut out = Vec::with_capacity(n);
    out.push(path[0]);
    let mut i = 0;
    while i < n - 1 {
        let j = (i + 2..n)
            .rev()
            .find(|&j| segment_valid(world, bounds, path[i], path[j], margin, resolution))
            .unwrap_or(i + 1);
        out.push(path[j]);
        i = j;
    }
    out
}
