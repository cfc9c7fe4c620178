//! # quadnav — safe navigation of quadrotor UAVs among obstacles
//!
//! An offline phase plans a geometric path with RRT-Connect ([`planning`]) and gives it a
//! constant-speed timing law; an online phase flies it with an impedance controller that feels
//! virtual repulsive forces from the obstacles sensed around the vehicle ([`control`],
//! [`repulsion`]), on a rigid-body quadrotor simulation ([`vehicle`], [`sim`]). A control
//! barrier function on the tracking error is logged and the sufficient safety conditions are
//! checked ([`safety`]). Scenes are TOML files ([`scene`]); the three scenes of the thesis are
//! built in.
#![warn(missing_docs)]

pub mod control;
pub mod experiment;
pub mod math;
pub mod output;
pub mod planning;
pub mod report;
pub mod repulsion;
pub mod safety;
pub mod scene;
pub mod sim;
pub mod vehicle;
pub mod world;
