//! The whole method on one scene: plan (offline), then fly each controller on the same
//! reference (online), as thesis chapter 6 does.

use crate::control::ControllerKind;
use crate::planning::{rrt_connect, Plan, PlanError, Reference, ReferenceError};
use crate::safety::{check_conditions, SafetyConditions};
use crate::scene::Scene;
use crate::sim::{simulate, Flight, Mission};

/// Why a scene could not be prepared for flight.
#[derive(Debug, thiserror::Error)]
pub enum PrepareError {
    /// The planner failed.
    #[error("scene `{scene}`: planning failed: {source}")]
    Plan {
        /// Scene name.
        scene: String,
        /// The planner's error.
        source: PlanError,
    },
    /// The planned path could not be timed.
    #[error("scene `{scene}`: the reference could not be built: {source}")]
    Reference {
        /// Scene name.
        scene: String,
        /// The timing-law error.
        source: ReferenceError,
    },
}

/// A scene with its plan and reference: what every controller of a comparison flies.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The scene; moving obstacles with a `crossing` motion are anchored to the reference.
    pub scene: Scene,
    /// The RRT-Connect plan.
    pub plan: Plan,
    /// The constant-speed reference (5.1).
    pub reference: Reference,
    /// D_s of eq. (5.14): minimum distance (m) between the reference and the known obstacles.
    pub d_s: f64,
    /// The sufficient safety conditions of §5.5 for the scene's gains.
    pub safety: SafetyConditions,
}

/// Plans the scene's reference with its planner settings (seeded from `scene.planner.seed`).
pub fn prepare(mut scene: Scene) -> Result<Prepared, PrepareError> {
    let plan = rrt_connect(
        &scene.world.known(),
        &scene.bounds,
        scene.start,
        scene.goal,
        &scene.planner,
    )
    .map_err(|source| PrepareError::Plan {
        scene: scene.name.clone(),
        source,
    })?;
    let reference =
        Reference::constant_speed(&plan.path, scene.duration, scene.yaw).map_err(|source| {
            PrepareError::Reference {
                scene: scene.name.clone(),
                source,
            }
        })?;
    scene.world.anchor_crossings(&reference);
    let d_s = reference.min_clearance(&scene.world.known(), scene.planner.resolution);
    let safety = check_conditions(&scene.control);
    Ok(Prepared {
        scene,
        plan,
        reference,
        d_s,
        safety,
    })
}

impl Prepared {
    /// Flies one controller on the prepared reference.
    pub fn fly(&self, kind: ControllerKind) -> Flight {
        let s = &self.scene;
        let mut controller = kind.build(&s.control, &s.vehicle);
        let mission = Mission {
            world: &s.world,
            reference: &self.reference,
            vehicle: &s.vehicle,
            disturbances: &s.disturbances,
            d_s: self.d_s,
            sim: &s.sim,
            seed: s.planner.seed,
        };
        let mut flight = simulate(&mission, controller.as_mut());
        flight.summary.scene = s.name.clone();
        flight
    }
}
