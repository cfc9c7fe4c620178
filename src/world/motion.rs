//! Obstacle motions: translations of an obstacle's rest geometry over time.
//!
//! Every motion is a displacement `d(t)` (m) added to the obstacle's rest position, with its
//! analytic velocity `ḋ(t)` (m/s) used by the moving-obstacle term of thesis eq. (6.1).

use crate::math::Vec3;

/// How an obstacle moves. Displacements are relative to the rest geometry given in the scene.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    /// Never moves.
    Static,
    /// Constant `velocity` (m/s) between `start_time` and `end_time` (s); at rest before and after.
    Linear {
        /// Time the motion starts (s).
        start_time: f64,
        /// Time the motion stops (s).
        end_time: f64,
        /// Velocity while moving (m/s).
        velocity: Vec3,
    },
    /// Piecewise-linear through displacements `offsets` (m) reached at increasing `times` (s);
    /// holds the first offset before the first time and the last after the last time.
    Waypoints {
        /// Strictly increasing times (s).
        times: Vec<f64>,
        /// Displacement at each time (m).
        offsets: Vec<Vec3>,
    },
    /// Sinusoidal oscillation `d(t) = A sin(2π t / P + φ)`.
    Periodic {
        /// Amplitude vector `A` (m).
        amplitude: Vec3,
        /// Period `P` (s).
        period: f64,
        /// Phase `φ` (rad).
        phase: f64,
    },
    /// Crosses the planned reference: the obstacle's rest centre plus `offset` coincides with the
    /// reference position `r_r(at_time)` at `at_time`, moving with constant `velocity` between
    /// `start_time` and `end_time` (held still outside that window). The anchor is resolved once
    /// the reference is planned ([`super::Obstacle::anchor_crossing`], called by
    /// [`crate::experiment::prepare`]); this is how a scene says
    /// "an unknown obstacle crosses the path about 5 s in" (thesis §6.2.3) whatever path the
    /// planner found.
    Crossing {
        /// Time at which the obstacle is on the reference (s).
        at_time: f64,
        /// Constant velocity (m/s).
        velocity: Vec3,
        /// Start of the motion window (s).
        start_time: f64,
        /// End of the motion window (s).
        end_time: f64,
        /// Where, relative to the reference point, the rest centre is at `at_time` (m).
        offset: Vec3,
        /// Displacement at `at_time` (m), set by [`super::Obstacle::anchor_crossing`].
        anchor: Vec3,
    },
}

impl Motion {
    /// True for every motion but [`Motion::Static`].
    pub fn is_moving(&self) -> bool {
        !matches!(self, Motion::Static)
    }

    /// Displacement `d(t)` (m) of the obstacle from its rest geometry at time `t` (s).
    #[inline]
    pub fn displacement(&self, t: f64) -> Vec3 {
        // The static case inline (the queries ask every obstacle every step), the others out
        // of line.
        match self {
            Motion::Static => Vec3::ZERO,
            _ => self.moving_displacement(t),
        }
    }

    /// [`Motion::displacement`] of a motion (m).
    #[inline(never)]
    fn moving_displacement(&self, t: f64) -> Vec3 {
        match self {
            Motion::Static => Vec3::ZERO,
            Motion::Linear {
                start_time,
                end_time,
                velocity,
            } => *velocity * (t.clamp(*start_time, *end_time) - start_time),
            Motion::Waypoints { times, offsets } => {
                if times.is_empty() {
                    return Vec3::ZERO;
                }
                if t <= times[0] {
                    return offsets[0];
                }
                let last = times.len() - 1;
                if t >= times[last] {
                    return offsets[last];
                }
                let i = times.partition_point(|&x| x <= t) - 1;
                let u = (t - times[i]) / (times[i + 1] - times[i]);
                offsets[i].lerp(offsets[i + 1], u)
            }
            Motion::Periodic {
                amplitude,
                period,
                phase,
            } => *amplitude * (std::f64::consts::TAU * t / period + phase).sin(),
            Motion::Crossing {
                at_time,
                velocity,
                start_time,
                end_time,
                anchor,
                ..
            } => *anchor + *velocity * (t.clamp(*start_time, *end_time) - at_time),
        }
    }

    /// Velocity `ḋ(t)` (m/s) of the obstacle at time `t` (s).
    #[inline]
    pub fn velocity(&self, t: f64) -> Vec3 {
        match self {
            Motion::Static => Vec3::ZERO,
            _ => self.moving_velocity(t),
        }
    }

    /// [`Motion::velocity`] of a motion (m/s).
    #[inline(never)]
    fn moving_velocity(&self, t: f64) -> Vec3 {
        match self {
            Motion::Static => Vec3::ZERO,
            Motion::Linear {
                start_time,
                end_time,
                velocity,
            }
            | Motion::Crossing {
                start_time,
                end_time,
                velocity,
                ..
            } => {
                if t >= *start_time && t < *end_time {
                    *velocity
                } else {
                    Vec3::ZERO
                }
            }
            Motion::Waypoints { times, offsets } => {
                if times.len() < 2 || t < times[0] || t >= times[times.len() - 1] {
                    return Vec3::ZERO;
                }
                let i = times.partition_point(|&x| x <= t) - 1;
                (offsets[i + 1] - offsets[i]) / (times[i + 1] - times[i])
            }
            Motion::Periodic {
                amplitude,
                period,
                phase,
            } => {
                let w = std::f64::consts::TAU / period;
                *amplitude * w * (w * t + phase).cos()
            }
        }
    }

    /// Largest acceleration (m/s²) of the motion during `[t0, t1]` (s): infinite when its
    /// velocity steps in that window (a linear or crossing motion starting or stopping, a
    /// waypoint's corner), `(2π/P)² ‖A‖` at most for a periodic one, zero otherwise.
    pub fn peak_acceleration(&self, t0: f64, t1: f64) -> f64 {
        let steps_in = |times: &[f64]| times.iter().any(|&s| s >= t0 && s <= t1);
        match self {
            Motion::Static => 0.0,
            Motion::Linear {
                start_time,
                end_time,
                velocity,
            }
            | Motion::Crossing {
                start_time,
                end_time,
                velocity,
                ..
            } => {
                if *velocity != Vec3::ZERO && steps_in(&[*start_time, *end_time]) {
                    f64::INFINITY
                } else {
                    0.0
                }
            }
            Motion::Waypoints { times, .. } => {
                // Corners where the velocity changes (every waypoint time, the ends included).
                let n = times.len();
                let corner = (0..n).any(|i| {
                    let before = if i > 0 {
                        self.velocity(0.5 * (times[i - 1] + times[i]))
                    } else {
                        Vec3::ZERO
                    };
                    let after = if i + 1 < n {
                        self.velocity(0.5 * (times[i] + times[i + 1]))
                    } else {
                        Vec3::ZERO
                    };
                    before != after && times[i] >= t0 && times[i] <= t1
                });
                if corner {
                    f64::INFINITY
                } else {
                    0.0
                }
            }
            Motion::Periodic {
                amplitude, period, ..
            } => {
                let w = std::f64::consts::TAU / period;
                w * w * amplitude.length()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd_velocity(m: &Motion, t: f64) -> Vec3 {
        let h = 1e-6;
        (m.displacement(t + h) - m.displacement(t - h)) / (2.0 * h)
    }

    #[test]
    fn velocities_match_finite_differences_of_displacements() {
        let motions = [
            Motion::Linear {
                start_time: 1.0,
                end_time: 3.0,
                velocity: Vec3::new(0.5, -1.0, 0.0),
            },
            Motion::Waypoints {
                times: vec![0.0, 2.0, 5.0],
                offsets: vec![
                    Vec3::ZERO,
                    Vec3::new(1.0, 0.0, 0.0),
                    Vec3::new(1.0, 3.0, 0.0),
                ],
            },
            Motion::Periodic {
                amplitude: Vec3::new(0.0, 1.5, 0.2),
                period: 4.0,
                phase: 0.3,
            },
        ];
        for m in &motions {
            for &t in &[0.5, 1.5, 2.5, 3.5, 4.5] {
                let err = (m.velocity(t) - fd_velocity(m, t)).length();
                assert!(err < 1e-5, "{m:?} at {t}: {err}");
            }
        }
    }

    #[test]
    fn linear_motion_holds_outside_its_window() {
        let m = Motion::Linear {
            start_time: 1.0,
            end_time: 3.0,
            velocity: Vec3::new(1.0, 0.0, 0.0),
        };
        assert_eq!(m.displacement(0.0), Vec3::ZERO);
        assert_eq!(m.displacement(10.0), Vec3::new(2.0, 0.0, 0.0));
        assert_eq!(m.velocity(10.0), Vec3::ZERO);
    }
}
