//! Deterministic shortcut simplification of a planned path.
//!
//! Greedy: from the current vertex, jump to the farthest later vertex whose straight segment
//! is valid ([`segment_valid`], the same check RRT-Connect uses), and repeat from there; the
//! whole pass is repeated until it removes nothing. No random numbers are drawn, so the result
//! depends only on the input path and the world.

use super::rrt_connect::segment_valid;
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
    let mut current = path.to_vec();
    loop {
        let next = shortcut_pass(world, bounds, &current, margin, resolution);
        if next.len() == current.len() {
            return current;
        }
        current = next;
    }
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
