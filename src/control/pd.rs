//! Hierarchical PD controller, thesis eqs. (3.6)–(3.9), in the z-up frame.

use super::attitude::command_from_force;
use super::{check_input, Command, ControlConfig, ControlError, ControlInput, Controller};
use crate::math::{Vec3, GRAVITY};
use crate::vehicle::VehicleParams;

/// Hierarchical PD: `U = r̈_d + k_d (ṙ_d − ṙ) + k_p (r_d − r)` per axis (3.8), thrust
/// `T = m (g + U_z) / (cos θ cos φ)` (3.7), `T_x = m U_x / T`, `T_y = m U_y / T` (3.9), the
/// angles of §3.2 and the attitude PD (3.6).
#[derive(Clone, Debug)]
pub struct Pd {
    cfg: ControlConfig,
    mass: f64,
}

impl Pd {
    /// A PD controller for a vehicle.
    pub fn new(cfg: &ControlConfig, vehicle: &VehicleParams) -> Self {
        Pd {
            cfg: cfg.clone(),
            mass: vehicle.mass,
        }
    }
}

impl Controller for Pd {
    fn name(&self) -> &'static str {
        "pd"
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControlError> {
        check_input(input)?;
        let s = input.state;
        let r = input.reference;
        let kp = Vec3::from_array(self.cfg.pd.kp);
        let kd = Vec3::from_array(self.cfg.pd.kd);
        // (3.8): desired acceleration per axis (z included, for the height loop of 3.7).
        let u = r.acceleration + kd * (r.velocity - s.velocity) + kp * (r.position - s.position);
        // m (U + g e3) is the force whose vertical part over cos θ cos φ is (3.7) and whose
        // horizontal parts over T are (3.9).
        let f_d = self.mass * (u + Vec3::new(0.0, 0.0, GRAVITY));
        command_from_force(f_d, Vec3::ZERO, s, r.yaw, &self.cfg)
    }
}
