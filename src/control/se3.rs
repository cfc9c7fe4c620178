//! Geometric tracking controller on SE(3), thesis eqs. (3.10)–(3.11)
//! (T. Lee, M. Leok, N. H. McClamroch, "Geometric tracking control of a quadrotor UAV on
//! SE(3)", CDC 2010), in the z-up frame.

use super::attitude::limit_tilt;
use super::{
    check_command, check_input, Command, ControlConfig, ControlError, ControlInput, Controller,
};
use crate::math::{vee, Mat3, Vec3, E3, GRAVITY};
use crate::vehicle::VehicleParams;

/// SE(3) controller: `F = −k_p (r − r_d) − k_d (ṙ − ṙ_d) + m g e3 + m r̈_d`, `T = F·R e3` (3.11),
/// `b3d = F/‖F‖`, `b1d` the yaw direction projected orthogonal to `b3d`,
/// `R_d = [b1d, b3d × b1d, b3d]`, `e_R = ½ vee(R_dᵀR − RᵀR_d)`, `e_ω = ω − RᵀR_d ω_d` and
/// `τ = −k_R e_R − k_ω e_ω + ω × I ω` (3.10) with `ω_d = ω̇_d = 0` (the reference has zero
/// acceleration, so its attitude is constant between corners).
///
/// `F` is tilted at most `max_tilt_deg` from vertical, like the other controllers.
#[derive(Clone, Debug)]
pub struct Se3 {
    cfg: ControlConfig,
    mass: f64,
    inertia: Vec3,
}

impl Se3 {
    /// An SE(3) controller for a vehicle.
    pub fn new(cfg: &ControlConfig, vehicle: &VehicleParams) -> Self {
        Se3 {
            cfg: cfg.clone(),
            mass: vehicle.mass,
            inertia: vehicle.inertia,
        }
    }
}

impl Controller for Se3 {
    fn name(&self) -> &'static str {
        "se3"
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControlError> {
        check_input(input)?;
        let s = input.state;
        let r = input.reference;
        let g = &self.cfg.se3;
        let kp = Vec3::from_array(g.kp);
        let kd = Vec3::from_array(g.kd);
        let f = -kp * (s.position - r.position) - kd * (s.velocity - r.velocity)
            + self.mass * GRAVITY * E3
            + self.mass * r.acceleration;
        // Tilt bound and a floor on the vertical component, as for the other controllers.
        let f = limit_tilt(f, self.cfg.max_tilt_deg, self.cfg.min_thrust);
        let rot = s.rotation();
        let thrust = f.dot(rot * E3).max(0.0);
        let b3 = f.normalize();
        let b1c = Vec3::new(r.yaw.cos(), r.yaw.sin(), 0.0);
        let b2 = b3.cross(b1c).normalize_or(Vec3::Y);
        let b1 = b2.cross(b3);
        let rd = Mat3::from_cols(b1, b2, b3);
        let e_r = 0.5 * vee(rd.transpose() * rot - rot.transpose() * rd);
        let e_w = s.omega;
        let iw = self.inertia * s.omega;
        let torque =
            -Vec3::from_array(g.k_r) * e_r - Vec3::from_array(g.k_omega) * e_w + s.omega.cross(iw);
        check_command(Command {
            thrust,
            torque,
            repulsive_force: Vec3::ZERO,
            desired_force: f,
        })
    }
}
