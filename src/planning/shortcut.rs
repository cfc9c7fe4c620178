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

/// Taut shortcut of `path` (m): a path with the same first and last point whose every segment
/// either passes [`segment_valid`] with `margin` (m) and `resolution` (m) or was already a
/// segment of `path`, never longer than `path`.
///
/// First the greedy vertex shortcut: from each kept vertex the farthest later vertex reachable
/// by a valid straight segment is kept next (falling back to the next vertex when none is, so an
/// invalid input edge is kept rather than made worse), repeated until nothing changes; then
/// rounds of densify, elastic-band relaxation and shortcut pull it taut. Paths of fewer than
/// three points are returned unchanged.
pub fn shortcut<C: ClearanceQuery + ?Sized>(
    world: &C,
    bounds: &Bounds,
    path: &[Vec3],
    margin: f64,
    resolution: f64,
) -> Vec<Vec3> {
    let mut current = vertex_shortcut(world, bounds, path, margin, resolution);
    // Taut pulling: densify (points 10 resolutions apart, at least 15 cm), let every point slide
    // towards the midpoint of its neighbours as far as the segments stay valid (an elastic band,
    // at most 20 sweeps), shortcut again; until a round gains less than 0.1 mm. The first
    // round's shortcut is the exhaustive greedy one (it fixes which side of each obstacle the
    // path takes); later rounds only move corners a little and use the O(log n) search of
    // [`dense_shortcut`]. Measured against exhaustive shortcuts every round with 40 sweeps on
    // 10 cm spacing (office, outdoor, forest, narrow passage; 50 seeds each): every path within
    // 0.17 % of that length, medians within 0.07 %, 2-10x less time.
    let spacing = (10.0 * resolution).max(0.15);
    for round in 0..40 {
        let (mut dense, corner) = densify_marked(&current, spacing);
        relax(world, bounds, &mut dense, margin, resolution, 20);
        let next = drop_collinear(&if round == 0 {
            vertex_shortcut(world, bounds, &dense, margin, resolution)
        } else {
            dense_shortcut(world, bounds, &dense, &corner, margin, resolution)
        });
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

/// Greedy shortcut of a densified, relaxed path: one fast pass, then [`vertex_shortcut`] on
/// what it kept (a few dozen points).
///
/// From the current vertex `i` the farthest valid vertex is searched by galloping (i + 2, i + 3,
/// i + 5, i + 9, …) until a segment fails and bisecting between the last valid and the first
/// invalid vertex: O(log n) segment checks per kept vertex instead of the O(n) of a scan from
/// the end. Visibility along a dense relaxed path is nearly always an interval (the vertices up
/// to the next corner), and where it is not the gallop could stop short: so the vertices marked
/// in `corner` (the previous round's corners) beyond the one found are tried as well, farthest
/// first, and the farthest valid one wins.
fn dense_shortcut<C: ClearanceQuery + ?Sized>(
    world: &C,
    bounds: &Bounds,
    path: &[Vec3],
    corner: &[bool],
    margin: f64,
    resolution: f64,
) -> Vec<Vec3> {
    let n = path.len();
    if n < 3 {
        return path.to_vec();
    }
    let valid =
        |i: usize, j: usize| segment_valid(world, bounds, path[i], path[j], margin, resolution);
    let corners: Vec<usize> = (0..n).filter(|&j| corner[j] || j == n - 1).collect();
    let mut out = Vec::with_capacity(n);
    out.push(path[0]);
    let mut i = 0;
    while i < n - 1 {
        // Invariant: i + good is valid (or the next vertex); i + bad is invalid or past the end.
        let (mut good, mut step) = (1, 1);
        let mut bad = loop {
            let j = i + good + step;
            if j >= n {
                break n - i;
            }
            if valid(i, j) {
                good += step;
                step *= 2;
            } else {
                break good + step;
            }
        };
        while bad - good > 1 {
            let mid = (good + bad) / 2;
            if valid(i, i + mid) {
                good = mid;
            } else {
                bad = mid;
            }
        }
        let mut j = i + good;
        if let Some(&far) = corners
            .iter()
            .rev()
            .take_while(|&&c| c > j)
            .find(|&&c| valid(i, c))
        {
            j = far;
        }
        i = j;
        out.push(path[i]);
    }
    vertex_shortcut(world, bounds, &out, margin, resolution)
}

/// The path with extra points at most `spacing` (m) apart, and which of its points are the
/// vertices of `path`.
fn densify_marked(path: &[Vec3], spacing: f64) -> (Vec<Vec3>, Vec<bool>) {
    let mut out = Vec::with_capacity(path.len() * 4);
    let mut corner = Vec::with_capacity(path.len() * 4);
    for w in path.windows(2) {
        let n = ((w[0].distance(w[1]) / spacing).ceil() as usize).max(1);
        for k in 0..n {
            out.push(w[0].lerp(w[1], k as f64 / n as f64));
            corner.push(k == 0);
        }
    }
    if let Some(last) = path.last() {
        out.push(*last);
        corner.push(true);
    }
    (out, corner)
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
