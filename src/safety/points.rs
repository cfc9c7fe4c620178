//! Barrier rows from points: what the safety filter ([`super::filter`]) reads when the
//! vehicle senses points (`[sensing] model = "depth"` or `"lidar"`) instead of primitives.
//!
//! Each point p the map gives (the nearest in each direction, `crate::perception::map`)
//! becomes one row of the filter as a primitive would: distance d = ‖r − p‖, gradient
//! n = (r − p)/d, velocity 0, acceleration 0 and Hessian **0**: the row is that of the plane
//! through p facing the vehicle, not of the point itself. The point's own Hessian
//! (I − nnᵀ)/d would relax the row by ‖ṙ_⊥‖²/d for a vehicle sliding past, which is right for
//! an isolated point but not for a wall sampled by points (whose envelope is flat). Since the
//! distance to p is at least the distance to that plane, the row is never weaker than the
//! plane's. The frontier of the observed free space (the visibility bound) is one more such
//! row. A point not yet at rest (`[sensing.map] settle_s`) is a plane that may approach at
//! `[sensing.map] obstacle_speed_mps` v̄: its distance is already less v̄ times its age, and
//! its row's velocity is v̄ along n, so `ḃ = nᵀṙ − v̄` (docs/SAFETY.md §2.2, "Moving
//! obstacles"). docs/SAFETY.md states what this guarantees.

use super::sensing::SensedPrimitive;
use crate::math::{Mat3, Vec3};
use crate::perception::{NearPoint, MAP_POINT};

/// Appends the rows of `points` to `out` as sensed primitives (obstacle index
/// [`MAP_POINT`], part the point's rank).
pub fn point_rows(points: &[NearPoint], out: &mut Vec<SensedPrimitive>) {
    out.extend(points.iter().enumerate().map(|(k, n)| SensedPrimitive {
        obstacle: MAP_POINT,
        part: k,
        distance: n.distance,
        gradient: n.gradient,
        hessian: Mat3::ZERO,
        velocity: n.velocity + n.gradient * n.closing,
        acceleration: Vec3::ZERO,
        share: 1.0,
        pair: None,
    }));
}
