//! Impedance control with virtual repulsive forces: `imp` (no repulsion), `srf` (eq. 5.3),
//! `vrf` (eqs. 5.6, 6.1); thesis §5.3, eq. (5.9), in the z-up frame.

use super::attitude::command_from_force;
use super::{
    check_input, Command, ControlConfig, ControlError, ControlInput, Controller, Coupling,
};
use crate::math::{Vec3, E3, GRAVITY};
use crate::repulsion::{total_force, RepulsionKind, RepulsionParams};
use crate::vehicle::VehicleParams;

/// Impedance controller, thesis eq. (5.9):
/// `f_d = (m/M_v)(M_v r̈_d + D_v(ṙ_d − ṙ) + K_v(r_d − r)) + (m/M_v − 1)(f_e − f_r) + m g e3`,
/// which gives the closed loop
/// `M_v(r̈ − r̈_d) + D_v(ṙ − ṙ_d) + K_v(r − r_d) = f_e + (M_v/m − 1) f_r`.
/// With [`Coupling::VirtualForce`] instead
/// `f_d = (m/M_v)(M_v r̈_d + D_v(ṙ_d − ṙ) + K_v(r_d − r) + f_r) + (m/M_v − 1) f_e + m g e3`,
/// the closed loop (5.13) with `f_v = f_r`. Then (5.10)–(5.12) and the attitude PD (3.6).
#[derive(Clone, Debug)]
pub struct Impedance {
    name: &'static str,
    repulsion: Option<(RepulsionKind, RepulsionParams)>,
    cfg: ControlConfig,
    mass: f64,
}

impl Impedance {
    /// An impedance controller named `name` with the given repulsive field (`None` for `imp`).
    pub fn new(
        name: &'static str,
        kind: Option<RepulsionKind>,
        cfg: &ControlConfig,
        vehicle: &VehicleParams,
    ) -> Self {
        let repulsion = kind.map(|k| {
            let p = match k {
                RepulsionKind::Standard => RepulsionParams {
                    k_r: cfg.srf.k_r,
                    eta0: cfg.srf.eta0,
                    k_m: 0.0,
                    min_distance: cfg.srf.min_distance,
                },
                RepulsionKind::VelocityScaled => RepulsionParams {
                    k_r: cfg.vrf.k_r,
                    eta0: cfg.vrf.eta0,
                    k_m: cfg.vrf.k_m,
                    min_distance: cfg.vrf.min_distance,
                },
            };
            (k, p)
        });
        Impedance {
            name,
            repulsion,
            cfg: cfg.clone(),
            mass: vehicle.mass,
        }
    }
}

impl Controller for Impedance {
    fn name(&self) -> &'static str {
        self.name
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControlError> {
        check_input(input)?;
        let s = input.state;
        let r = input.reference;
        let g = &self.cfg.impedance;
        let m = self.mass;
        let mv = g.virtual_mass;
        let f_r = match &self.repulsion {
            Some((kind, p)) => total_force(*kind, p, s.velocity, input.obstacles),
            None => Vec3::ZERO,
        };
        let f_e = input.external_force;
        let spring = mv * r.acceleration
            + Vec3::from_array(g.damping) * (r.velocity - s.velocity)
            + Vec3::from_array(g.stiffness) * (r.position - s.position);
        let ratio = m / mv;
        let f_d = match g.coupling {
            Coupling::Thesis => ratio * spring + (ratio - 1.0) * (f_e - f_r) + m * GRAVITY * E3,
            Coupling::VirtualForce => {
                ratio * (spring + f_r) + (ratio - 1.0) * f_e + m * GRAVITY * E3
            }
        };
        command_from_force(f_d, f_r, s, r.yaw, &self.cfg)
    }
}
