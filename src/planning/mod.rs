//! Offline planning: RRT-Connect on a point robot, shortcut smoothing and the constant-speed
//! timing law.
//!
//! * [`rrt_connect()`] — thesis Algorithm 1 (§5.1), Kuffner & LaValle 2000: two trees, one
//!   rooted at the start and one at the goal, grown towards uniform samples of the workspace and
//!   towards each other until they meet.
//! * [`shortcut::shortcut`] — deterministic greedy shortcut of the raw RRT path.
//! * [`Reference`] — the constant-speed timing law of thesis eq. (5.1), sampled by the 1 kHz
//!   control loop.
//!
//! The planner sees the world only through [`ClearanceQuery`]: a signed distance (m) to the
//! known obstacles. A point is valid when it is inside the [`Bounds`] and its clearance is at
//! least the planner margin; segments are checked by conservative sphere tracing
//! ([`segment_valid`]).

pub mod rrt_connect;
pub mod shortcut;
pub mod trajectory;
pub mod validity;

pub use rrt_connect::{rrt_connect, Plan, PlanError, PlannerConfig, MIN_RESOLUTION};
pub use trajectory::{RefPoint, Reference, ReferenceError};
pub use validity::{point_valid, segment_valid};

use crate::math::Vec3;

/// The one query the planner needs from the world: signed distance (m) from point p to the
/// nearest obstacle the planner knows, negative inside. Not inflated: the planner applies its margin.
///
/// The planner relies on the value being a true distance lower bound (1-Lipschitz: the clearance
/// of any point `q` is at least `clearance(p) - |q - p|`); this is what makes the sphere tracing of
/// [`segment_valid`] exact. `f64::INFINITY` means "no obstacle"; NaN is treated as a collision.
pub trait ClearanceQuery {
    /// Signed distance (m) from `p` (m, world frame) to the nearest known obstacle surface;
    /// negative inside an obstacle.
    fn clearance(&self, p: Vec3) -> f64;
}

/// Axis-aligned workspace bounds (m), world frame. Valid when every component is finite and
/// `min < max` on every axis (see [`Bounds::validate`]).
///
/// Serialized as `{ min = [x, y, z], max = [x, y, z] }` (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Lower corner (m).
    pub min: Vec3,
    /// Upper corner (m).
    pub max: Vec3,
}

impl Bounds {
    /// Bounds from the lower and upper corners (m).
    ///
    /// # Errors
    /// [`PlanError::InvalidConfig`] with field `"bounds"` when a component is not finite or
    /// `min >= max` on some axis.
    pub fn new(min: Vec3, max: Vec3) -> Result<Self, PlanError> {
        let b = Bounds { min, max };
        b.validate()?;
        Ok(b)
    }

    /// Checks that every component is finite and `min < max` on every axis.
    ///
    /// # Errors
    /// [`PlanError::InvalidConfig`] with field `"bounds"` otherwise.
    pub fn validate(&self) -> Result<(), PlanError> {
        if !self.min.is_finite() || !self.max.is_finite() {
            return Err(PlanError::InvalidConfig {
                field: "bounds",
                message: format!(
                    "corners must be finite, got min = {}, max = {}",
                    self.min, self.max
                ),
            });
        }
        if !self.min.cmplt(self.max).all() {
            return Err(PlanError::InvalidConfig {
                field: "bounds",
                message: format!(
                    "min must be < max on every axis, got min = {}, max = {}",
                    self.min, self.max
                ),
            });
        }
        Ok(())
    }

    /// Whether `p` (m) lies inside the closed box `[min, max]`. NaN components are outside.
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// Edge lengths `max - min` (m).
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }
}

/// Serde mirror of [`Bounds`]: glam's serde feature is not enabled, so corners are `[f64; 3]`.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct BoundsRepr {
    min: [f64; 3],
    max: [f64; 3],
}

impl serde::Serialize for Bounds {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        BoundsRepr {
            min: self.min.to_array(),
            max: self.max.to_array(),
        }
        .serialize(serializer)
    }
}

impl<'de> serde::Deserialize<'de> for Bounds {
    /// Deserializes `{ min = [x, y, z], max = [x, y, z] }` (m) and validates it with
    /// [`Bounds::validate`] (the error message names the field and what is allowed).
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let r = BoundsRepr::deserialize(deserializer)?;
        Bounds::new(Vec3::from_array(r.min), Vec3::from_array(r.max))
            .map_err(serde::de::Error::custom)
    }
}
