//! What a flight's point sensor had in its map over time, for the views, the GIF and the
//! replay: one [`SensedFrame`] per delivered scan, at most [`FRAME_INTERVAL_S`] apart, of at
//! most [`FRAME_POINTS`] points (kept only with the flight's log).

use super::LocalMap;
use crate::math::Vec3;

/// Least time (s) between two kept frames: 5 a second.
pub const FRAME_INTERVAL_S: f64 = 0.2;
/// Most points a frame keeps; a larger map is thinned evenly (every k-th point).
pub const FRAME_POINTS: usize = 4000;

/// The map's points at one instant.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SensedFrame {
    /// Flight time (s) the map held these points.
    pub t: f64,
    /// The points (m, world), at most [`FRAME_POINTS`].
    pub points: Vec<Vec3>,
}

impl SensedFrame {
    /// The points of `map` at time `t` (s), thinned to at most [`FRAME_POINTS`]; sorted, so a
    /// frame is the same whatever order the map keeps its points in.
    pub fn of_map(map: &LocalMap, t: f64) -> SensedFrame {
        let mut points: Vec<Vec3> = map.points().map(|m| m.position).collect();
        points.sort_unstable_by(|a, b| {
            a.x.total_cmp(&b.x)
                .then(a.y.total_cmp(&b.y))
                .then(a.z.total_cmp(&b.z))
        });
        if points.len() > FRAME_POINTS {
            let k = points.len().div_ceil(FRAME_POINTS);
            points = points.into_iter().step_by(k).collect();
        }
        SensedFrame { t, points }
    }
}

/// The frame shown at time `t` (s): the latest kept at or before it.
pub fn frame_at(frames: &[SensedFrame], t: f64) -> Option<&SensedFrame> {
    let i = frames.partition_point(|f| f.t <= t + 1e-9);
    i.checked_sub(1).map(|i| &frames[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_at_a_time_is_the_latest_before_it() {
        let f = |t: f64| SensedFrame { t, points: vec![] };
        let frames = [f(0.0), f(0.2), f(0.4)];
        assert_eq!(frame_at(&frames, 0.3).map(|f| f.t), Some(0.2));
        assert_eq!(frame_at(&frames, 0.4).map(|f| f.t), Some(0.4));
        assert_eq!(frame_at(&frames, -0.1), None);
        assert_eq!(frame_at(&frames, 9.0).map(|f| f.t), Some(0.4));
    }
}
