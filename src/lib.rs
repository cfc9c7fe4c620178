//! # quadnav — safe navigation of quadrotor UAVs among obstacles
//!
//! An offline phase plans a geometric path with RRT-Connect ([`planning`]) and gives it a
//! constant-speed timing law; an online phase flies it with an impedance controller that feels
//! virtual repulsive forces from the obstacles sensed around the vehicle ([`control`],
//! [`repulsion`]), on a rigid-body quadrotor simulation ([`vehicle`], [`sim`]). A control
//! barrier function on the tracking error is logged and the sufficient safety conditions are
//! checked ([`safety`]). Scenes are TOML files ([`scene`]); the three scenes of the thesis are
//! built in.
//!
//! # Example
//!
//! Plan the office scene of the thesis and fly the velocity-scaled repulsive-force controller
//! and the SE(3) controller on the same reference:
//!
//! ```
//! use quadnav::{control::ControllerKind, experiment::prepare, scene};
//!
//! let scene = scene::load("office", ["planner.seed=3"])?;
//! let prepared = prepare(scene)?; // RRT-Connect + constant-speed timing law (5.1)
//! let vrf = prepared.fly(ControllerKind::Vrf).summary;
//! let se3 = prepared.fly(ControllerKind::Se3).summary;
//! assert_eq!(vrf.contacts, 0);
//! assert!(vrf.reached_goal);
//! assert!(se3.contacts > 0); // it grazes the door frames the reference wraps around
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! [`guide`] shows the library in use (dependency line, features, scenes built in code, your
//! own controller, parallel seeds); [`prelude`] has the names a typical program needs.
#![warn(missing_docs)]

pub mod campaign;
pub mod control;
pub mod disturbance;
pub mod estimation;
pub mod experiment;
pub mod generate;
pub mod math;
pub mod output;
pub mod perception;
pub mod planning;
#[cfg(feature = "record")]
pub mod record;
pub mod replan;
#[cfg(feature = "report")]
pub mod report;
pub mod repulsion;
pub mod safety;
pub mod scene;
pub mod sim;
pub mod swarm;
pub mod vehicle;
pub mod world;

#[doc = include_str!("../docs/LIBRARY.md")]
pub mod guide {}

/// The names a typical program needs, in one `use quadnav::prelude::*;`: scenes (load, build,
/// validate), planning and flying, your own controller, the flight and its summary.
pub mod prelude {
    pub use crate::control::{
        check_input, Command, ControlConfig, ControlError, ControlInput, Controller, ControllerKind,
    };
    pub use crate::experiment::{prepare, PrepareError, Prepared};
    pub use crate::math::{Quat, Vec3};
    pub use crate::planning::{rrt_connect, Bounds, Plan, PlannerConfig, RefPoint, Reference};
    pub use crate::scene::{self, Limits, Scene, SceneBuilder, SceneError};
    pub use crate::sim::{
        simulate, simulate_with, Disturbance, Flight, FlightOptions, LogRow, Mission, Outcome,
        SimConfig, Summary,
    };
    pub use crate::vehicle::{State, VehicleParams};
    pub use crate::world::{Motion, Obstacle, Primitive, World};
}
