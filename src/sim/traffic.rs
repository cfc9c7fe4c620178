//! The other vehicles of a fleet as moving bodies a vehicle senses ([`Traffic`]), and how the
//! closed loop senses them ([`super::Stepper::sense_among`]).
//!
//! A vehicle senses another one as it senses any moving obstacle, through the same sensor
//! model (`[sensing]`: latency and noise, [`crate::safety::Sensor`]): from its centre, the
//! distance to the other's surface, the outward gradient, the other's velocity, and for a
//! controller that asks for primitives (the `+cbf` filter) the same with its Hessian. The
//! other's surface is the sphere that circumscribes its body box (radius ρ_j, the box's half
//! diagonal, 0.23 m by default), at its true position and velocity: the box lies inside that
//! sphere, and the centre distance between two vehicles is the same number seen from either,
//! which the shared pair rows of the safety filter need ([`crate::safety::filter`]). Contacts
//! between vehicles use the exact body boxes with their attitudes
//! ([`crate::world::box_box_distance`]).
//!
//! Vehicle `j` of the fleet is numbered `first_index + j` among the sensed obstacles, after the
//! world's obstacles (`first_index = world.obstacles.len()`): that index keys the sensor's
//! error stream and tells a controller which sensed obstacles are vehicles.

use crate::math::{Quat, Vec3};
use crate::safety::PairRow;
use std::collections::VecDeque;

/// One vehicle's body at one instant, as the others sense it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    /// Centre of the body box (m, world).
    pub position: Vec3,
    /// Velocity (m/s, world).
    pub velocity: Vec3,
    /// Attitude, body → world.
    pub attitude: Quat,
    /// Half extents of the body box (m).
    pub half: Vec3,
}

impl Body {
    /// Radius ρ (m) of the sphere about the centre that contains the body box: its half
    /// diagonal.
    pub fn radius(&self) -> f64 {
        self.half.length()
    }
}

/// The bodies of a fleet at its recent control steps: what its vehicles sense of each other.
///
/// Frame `k` holds every vehicle's [`Body`] at time `k dt`; enough frames are kept for the
/// sensing latency ([`Traffic::at`] interpolates between them).
#[derive(Clone, Debug)]
pub struct Traffic {
    dt: f64,
    first_index: usize,
    share: f64,
    pair: PairRow,
    starts: Vec<Vec3>,
    radii: Vec<f64>,
    /// Index of the newest frame.
    k: usize,
    frames: VecDeque<Vec<Body>>,
    keep: usize,
}

impl Traffic {
    /// The fleet at time 0 with `bodies`, control period `dt` (s), keeping at least
    /// `history_s` (s) of frames; vehicles are numbered from `first_index` among the sensed
    /// obstacles, and each takes on `share` of a pair's barrier row (the fleet's
    /// responsibility, [`crate::safety::SensedPrimitive::share`]) of a row built as `pair` says.
    pub fn new(
        bodies: Vec<Body>,
        dt: f64,
        history_s: f64,
        first_index: usize,
        share: f64,
        pair: PairRow,
    ) -> Self {
        let keep = 2 + (history_s.max(0.0) / dt).ceil() as usize;
        let starts = bodies.iter().map(|b| b.position).collect();
        let radii = bodies.iter().map(Body::radius).collect();
        let mut frames = VecDeque::with_capacity(keep + 1);
        frames.push_back(bodies);
        Traffic {
            dt,
            first_index,
            share,
            pair,
            starts,
            radii,
            k: 0,
            frames,
            keep,
        }
    }

    /// Appends the next control step's bodies (in the fleet's order).
    pub fn push(&mut self, bodies: &[Body]) {
        let mut frame = if self.frames.len() >= self.keep {
            self.frames.pop_front().unwrap_or_default()
        } else {
            Vec::with_capacity(bodies.len())
        };
        frame.clear();
        frame.extend_from_slice(bodies);
        self.frames.push_back(frame);
        self.k += 1;
    }

    /// Number of vehicles.
    pub fn len(&self) -> usize {
        self.starts.len()
    }

    /// Whether the fleet is empty.
    pub fn is_empty(&self) -> bool {
        self.starts.is_empty()
    }

    /// The bodies now (the newest frame).
    pub fn now(&self) -> &[Body] {
        self.frames.back().map_or(&[], |f| f.as_slice())
    }

    /// Index of vehicle 0 among the sensed obstacles (the world's obstacle count).
    pub fn first_index(&self) -> usize {
        self.first_index
    }

    /// The share of a pair's barrier row each vehicle takes on.
    pub fn share(&self) -> f64 {
        self.share
    }

    /// How the pair rows are built.
    pub fn pair_row(&self) -> PairRow {
        self.pair
    }

    /// Radius ρ_j (m) of vehicle `j`'s bounding sphere ([`Body::radius`]).
    pub fn radius(&self, j: usize) -> f64 {
        self.radii[j]
    }

    /// Where vehicle `j` started (m).
    pub fn start(&self, j: usize) -> Vec3 {
        self.starts[j]
    }

    /// Position (m) and velocity (m/s) of vehicle `j` at time `t` (s): linear between the
    /// control steps kept, the oldest kept before them, the newest after it.
    pub fn at(&self, j: usize, t: f64) -> (Vec3, Vec3) {
        let oldest = self.k + 1 - self.frames.len();
        let mut s = (t / self.dt - oldest as f64).max(0.0);
        // A time on a control step (t / dt rounds to k ± 1 ulp, e.g. 0.3 / 0.1) is that frame.
        let nearest = s.round();
        if (s - nearest).abs() < 1e-9 {
            s = nearest;
        }
        let i = s.floor() as usize;
        let last = self.frames.len() - 1;
        if i >= last {
            let b = &self.frames[last][j];
            return (b.position, b.velocity);
        }
        let (a, b) = (&self.frames[i][j], &self.frames[i + 1][j]);
        let u = s - i as f64;
        if u == 0.0 {
            return (a.position, a.velocity);
        }
        (
            a.position.lerp(b.position, u),
            a.velocity.lerp(b.velocity, u),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body(x: f64) -> Body {
        Body {
            position: Vec3::new(x, 0.0, 1.0),
            velocity: Vec3::new(x, 0.0, 0.0),
            attitude: Quat::IDENTITY,
            half: Vec3::new(0.175, 0.15, 0.02),
        }
    }

    #[test]
    fn past_states_are_interpolated_between_the_frames_kept() {
        // GIVEN frames at 0, 0.1, 0.2, 0.3 s with x = 0, 1, 2, 3 and 0.15 s of history
        let row = PairRow::new(crate::safety::PairLaw::Exponential);
        let mut t = Traffic::new(vec![body(0.0)], 0.1, 0.15, 5, 0.5, row);
        for k in 1..4 {
            t.push(&[body(k as f64)]);
        }
        // THEN the state 0.05 s ago is halfway, now is the newest, the past is clamped to the
        // oldest frame kept (2 + ceil(1.5) = 4 frames: all four here)
        assert!((t.at(0, 0.25).0.x - 2.5).abs() < 1e-12);
        assert_eq!(t.at(0, 0.3).0.x, 3.0);
        assert_eq!(t.at(0, 9.0).0.x, 3.0);
        assert_eq!(t.at(0, -1.0).0.x, 0.0);
        t.push(&[body(4.0)]);
        assert_eq!(t.at(0, 0.0).0.x, 1.0, "frame 0 was dropped");
        assert_eq!(t.first_index(), 5);
        assert!((body(0.0).radius() - 0.2313).abs() < 1e-4);
    }
}
