//! Validity of points and straight segments for the point robot: the one check that
//! [`rrt_connect()`](super::rrt_connect()) and [`shortcut`](super::shortcut::shortcut) share.
//!
//! A point is valid when it is inside the workspace [`Bounds`] and its clearance
//! ([`ClearanceQuery`]) is at least the planner margin; a segment is valid when every point of it
//! is, checked by conservative sphere tracing ([`segment_valid`]).

use super::{Bounds, ClearanceQuery};
use crate::math::Vec3;

/// Whether `p` (m) is a valid configuration: inside `bounds` and with clearance >= `margin` (m).
pub fn point_valid<C: ClearanceQuery + ?Sized>(
    world: &C,
    bounds: &Bounds,
    p: Vec3,
    margin: f64,
) -> bool {
    bounds.contains(p) && world.clearance(p) >= margin
}

/// Whether the straight segment `a → b` (m) is valid: inside `bounds` and with clearance >=
/// `margin` (m) everywhere. Shared by [`rrt_connect()`](super::rrt_connect()) and
/// [`shortcut`](super::shortcut::shortcut).
///
/// Both ends must be inside the box `bounds`; the box is convex, so then the whole segment is.
/// Clearance is checked by conservative sphere tracing: at a check point `p` with
/// `c = clearance(p) - margin >= 0`, every point within `c` of `p` is valid, because clearance
/// is a true distance lower bound (1-Lipschitz, see [`ClearanceQuery`]). The next check point is
/// `max(c, resolution)` further along (so far from obstacles a segment costs a handful of
/// queries, never more than one per `resolution` metres), and two consecutive check points `δ`
/// apart with margins `c₁`, `c₂` are accepted only if `c₁ + c₂ >= δ`, i.e. their free balls
/// overlap along the segment. Both end points are checked: `a` by a query, `b` by a query unless
/// the last free ball already holds it (then its clearance is >= `margin` by the same bound).
///
/// The test is therefore exact in one direction and `resolution`-tolerant in the other:
/// * accepted ⇒ every point of the segment (not only the check points) has clearance >=
///   `margin`, up to floating-point rounding;
/// * rejected with both ends in bounds ⇒ some point of the segment has clearance <
///   `margin + resolution`.
///
/// A plain check every `resolution` metres would instead accept segments that dip below the
/// margin between check points (by up to about `resolution² / (8 margin)` near a box edge).
///
/// Returns false (never panics) for a non-finite end point, a `resolution` that is not finite
/// and > 0, a non-finite `margin`, or a NaN clearance.
pub fn segment_valid<C: ClearanceQuery + ?Sized>(
    world: &C,
    bounds: &Bounds,
    a: Vec3,
    b: Vec3,
    margin: f64,
    resolution: f64,
) -> bool {
    if !(resolution.is_finite() && resolution > 0.0 && margin.is_finite()) {
        return false;
    }
    if !bounds.contains(a) || !bounds.contains(b) {
        return false;
    }
    trace(
        world,
        a,
        world.clearance(a),
        b,
        || world.clearance(b),
        f64::NEG_INFINITY,
        margin,
        resolution,
    )
    .is_none()
}

/// [`segment_valid`] for end points whose clearances (m) are known or kept by the caller (the
/// shortcut caches them per path point): `ca = world.clearance(a)`, and `cb()` returns
/// `world.clearance(b)`, called at most once and only when the trace reaches `b`; `cb_bound` is
/// a lower bound on `world.clearance(b)` known without a query (`-inf` if none). The trace
/// stops early, valid, once its free ball overlaps the one `cb_bound` gives around `b`: every
/// later check point of [`segment_valid`] would lie where that overlap keeps it accepted (see
/// the proof in the source). So the answer is the same as [`segment_valid`]'s for a
/// 1-Lipschitz clearance, with fewer queries: `None` when the segment is valid, else `Some(s)`
/// with the distance (m) from `a` of the check point where the trace stopped (0 for an end
/// point out of bounds or `a` within the margin, the segment's length for `b`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn segment_check_known<C: ClearanceQuery + ?Sized>(
    world: &C,
    bounds: &Bounds,
    a: Vec3,
    ca: f64,
    b: Vec3,
    cb: impl FnOnce() -> f64,
    cb_bound: f64,
    margin: f64,
    resolution: f64,
) -> Option<f64> {
    if !(resolution.is_finite() && resolution > 0.0 && margin.is_finite()) {
        return Some(0.0);
    }
    if !bounds.contains(a) || !bounds.contains(b) {
        return Some(0.0);
    }
    trace(world, a, ca, b, cb, cb_bound, margin, resolution)
}

/// The sphere tracing of [`segment_valid`] from `a` (clearance `ca`, m) to `b`; `cb` gives the
/// clearance of `b` when the trace reaches it, `cb_bound` is a lower bound on it known already
/// (`-inf` if none). `margin` finite, `resolution` finite and > 0. `None` when the segment is
/// valid, else `Some(s)`: the distance (m) from `a` of the check point where the trace stopped.
#[allow(clippy::too_many_arguments)]
fn trace<C: ClearanceQuery + ?Sized>(
    world: &C,
    a: Vec3,
    ca: f64,
    b: Vec3,
    cb: impl FnOnce() -> f64,
    cb_bound: f64,
    margin: f64,
    resolution: f64,
) -> Option<f64> {
    // Free radius around b known without a query (NaN, -inf: none).
    let rb = cb_bound - margin;
    let mut c_prev = ca - margin;
    if c_prev.is_nan() || c_prev < 0.0 {
        return Some(0.0);
    }
    let d = b - a;
    let len = d.length();
    if len == 0.0 {
        return None;
    }
    let dir = d / len;
    let mut s = 0.0;
    loop {
        let step = c_prev.max(resolution);
        let remaining = len - s;
        // The free balls at the check point and around b overlap (slack 1e-9 m for rounding):
        // the plain trace would accept. By induction on its check points x_k (r_k from b, free
        // radius c_k, 1-Lipschitz): c_k + rb >= r_k holds at the next point too (its radius is
        // >= c_k - step), and its radius is >= max(0, rb - r_k + step) >= step - c_k, so neither
        // test can fail; at the end c_end >= rb >= 0 and c_prev + c_end >= remaining.
        if rb >= 0.0 && c_prev + rb >= remaining + 1e-9 {
            return None;
        }
        if step >= remaining {
            // The last free ball reaches past b (with slack for rounding): b's clearance is at
            // least margin + c_prev - remaining >= margin (1-Lipschitz), and the two balls
            // overlap, so the query at b could only confirm it.
            if c_prev >= remaining + 1e-9 {
                return None;
            }
            let c_end = cb() - margin;
            return if c_end >= 0.0 && c_prev + c_end >= remaining {
                None
            } else {
                Some(len)
            };
        }
        s += step;
        let c = world.clearance(a + dir * s) - margin;
        if c.is_nan() || c < 0.0 || c_prev + c < step {
            return Some(s);
        }
        c_prev = c;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact signed distance (m) to a 1 m cube at (4.5..5.5, 4.5..5.5, 1..2) and a sphere of
    /// radius 0.5 m at (3, 6, 1.5).
    struct Blocks;

    impl ClearanceQuery for Blocks {
        fn clearance(&self, p: Vec3) -> f64 {
            let q = (p - Vec3::new(5.0, 5.0, 1.5)).abs() - Vec3::splat(0.5);
            let cube = q.max(Vec3::ZERO).length() + q.max_element().min(0.0);
            cube.min(p.distance(Vec3::new(3.0, 6.0, 1.5)) - 0.5)
        }
    }

    #[test]
    fn given_known_end_clearances_then_the_check_answers_as_segment_valid_does() {
        // GIVEN segments from a grid of points to points just outside the margin of the cube's
        // +x face (so many of them graze the face or its edges), and across both obstacles
        let bounds = Bounds::new(Vec3::ZERO, Vec3::new(10.0, 10.0, 3.0)).unwrap();
        let from: Vec<Vec3> = (0..8)
            .flat_map(|i| {
                (0..6).map(move |k| {
                    Vec3::new(
                        1.5 + 0.8 * i as f64,
                        2.5 + 0.3 * k as f64,
                        1.2 + 0.1 * k as f64,
                    )
                })
            })
            .collect();
        let to: Vec<Vec3> = (0..6)
            .flat_map(|i| {
                (0..5).map(move |k| {
                    Vec3::new(
                        5.76 + 0.008 * i as f64,
                        4.4 + 0.3 * k as f64,
                        1.1 + 0.15 * i as f64,
                    )
                })
            })
            .collect();
        let (mut valid, mut total) = (0, 0);
        for &a in &from {
            for &b in &to {
                for (margin, res) in [(0.25, 0.01), (0.1, 0.05)] {
                    // WHEN checked with both end clearances known (and b's as the bound)
                    let (ca, cb) = (Blocks.clearance(a), Blocks.clearance(b));
                    let known =
                        segment_check_known(&Blocks, &bounds, a, ca, b, || cb, cb, margin, res);
                    let plain = segment_valid(&Blocks, &bounds, a, b, margin, res);
                    // THEN the answer is segment_valid's
                    assert_eq!(known.is_none(), plain, "{a} -> {b}, margin {margin}");
                    valid += usize::from(plain);
                    total += 1;
                }
            }
        }
        assert!(
            valid > total / 10 && valid < total - total / 10,
            "{valid} of {total}"
        );
    }
}
