//! `AccelerationCommand`: a commanded acceleration flown through the attitude layer, for
//! callers that choose the acceleration themselves each step (a learning agent, a planner of
//! one's own): `f_d = m (a + g e3)`, then the thesis's (5.10)–(5.12) and attitude PD (3.6),
//! the layer of `pd`, `imp`, `srf` and `vrf` ([`super::attitude::command_from_force`]).

use super::attitude::{self, TiltLimits};
use super::{Command, ControlConfig, ControlError, ControlInput, Controller};
use crate::math::{Quat, Vec3, GRAVITY};
use crate::vehicle::{State, VehicleParams};

/// Flies the acceleration set in [`AccelerationCommand::acceleration`] (m/s², world frame,
/// z up; zero holds the weight) until it is changed.
#[derive(Clone, Debug)]
pub struct AccelerationCommand {
    /// The commanded acceleration a (m/s², world): the desired force is `m (a + g e3)`.
    pub acceleration: Vec3,
    cfg: ControlConfig,
    mass: f64,
    /// The largest tilt's sine and tangent (of `cfg`, taken once).
    limits: TiltLimits,
    /// The last desired yaw (rad) with its sine and cosine.
    yaw: Option<(f64, f64, f64)>,
    /// The last attitude asked for with its roll, pitch and yaw (rad).
    rpy: Option<(Quat, Vec3)>,
}

impl AccelerationCommand {
    /// A command of zero acceleration (hover) for `vehicle`, with the attitude gains and
    /// limits of `cfg`.
    pub fn new(cfg: &ControlConfig, vehicle: &VehicleParams) -> Self {
        AccelerationCommand {
            acceleration: Vec3::ZERO,
            cfg: cfg.clone(),
            mass: vehicle.mass,
            limits: TiltLimits::new(cfg.max_tilt_deg),
            yaw: None,
            rpy: None,
        }
    }

    /// Roll, pitch and yaw (rad) of `state`'s attitude, [`State::rpy`], kept for the last
    /// attitude asked for: a caller that observes the state's angles after a step hands the
    /// next command the same angles without computing them again.
    pub fn rpy(&mut self, state: &State) -> Vec3 {
        let q = state.attitude;
        let same = |a: Quat| {
            a.x.to_bits() == q.x.to_bits()
                && a.y.to_bits() == q.y.to_bits()
                && a.z.to_bits() == q.z.to_bits()
                && a.w.to_bits() == q.w.to_bits()
        };
        match self.rpy {
            Some((a, rpy)) if same(a) => rpy,
            _ => {
                let rpy = state.rpy();
                self.rpy = Some((q, rpy));
                rpy
            }
        }
    }

    /// The desired yaw `yaw` (rad) with its sine and cosine, kept for the last yaw.
    fn yaw(&mut self, yaw: f64) -> (f64, f64, f64) {
        match self.yaw {
            Some(y) if y.0.to_bits() == yaw.to_bits() => y,
            _ => {
                let (s, c) = yaw.sin_cos();
                self.yaw = Some((yaw, s, c));
                (yaw, s, c)
            }
        }
    }
}

impl Controller for AccelerationCommand {
    fn name(&self) -> &'static str {
        "acceleration"
    }

    /// The attitude layer's command for `f_d = m (a + g e3)` and the reference's yaw; fails
    /// when that command is not finite.
    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControlError> {
        let f_d = self.mass * (self.acceleration + GRAVITY * Vec3::Z);
        // The same command as `attitude::command_from_force`, with the angles, the yaw's sine
        // and cosine and the tilt limits kept instead of taken again.
        let rpy = self.rpy(input.state);
        let yaw = self.yaw(input.reference.yaw);
        attitude::command_from_force_with(
            f_d,
            Vec3::ZERO,
            input.state,
            rpy,
            yaw,
            &self.cfg,
            &self.limits,
        )
    }
}
