//! The attitude layer shared by `pd`, `imp`, `srf` and `vrf`: a desired force becomes thrust and
//! desired roll/pitch (thesis eqs. 5.10–5.12 and the angle formulas of §3.2), then the attitude
//! PD of eq. (3.6) gives the torques.

use super::config::{AttitudeGains, ControlConfig};
use super::{check_command, Command, ControlError};
use crate::math::{euler_rates, wrap_angle, Vec3};
use crate::vehicle::State;

/// Thrust and desired attitude computed from a desired force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeTarget {
    /// Thrust T (N).
    pub thrust: f64,
    /// Desired roll φ_d (rad).
    pub roll: f64,
    /// Desired pitch θ_d (rad).
    pub pitch: f64,
    /// Desired yaw ψ_d (rad).
    pub yaw: f64,
}

/// Desired force `f_d` (N, world, including the weight compensation `m g e3`) to thrust and
/// desired angles, thesis eqs. (5.10)–(5.12) in z up, with the misprints corrected (SPEC):
/// `T = f_d·e3 / (cos θ cos φ)`, `T_x = f_d·e1 / T`, `T_y = f_d·e2 / T`,
/// `φ_d = asin(T_x sin ψ − T_y cos ψ)`, `θ_d = asin((T_x cos ψ + T_y sin ψ) / cos φ_d)`.
///
/// The tilt bound is a cone, the same as in the `se3` controller: the horizontal part of `f_d`
/// is scaled down so that `f_d` is at most `cfg.max_tilt_deg` from vertical (and `f_d·e3` is
/// floored at `cfg.min_thrust`). `T` is floored at `cfg.min_thrust`; the asin arguments are
/// clamped as well, so the commanded roll and pitch never exceed the bound.
pub fn force_to_attitude(f_d: Vec3, rpy: Vec3, yaw_d: f64, cfg: &ControlConfig) -> AttitudeTarget {
    let f_d = limit_tilt(f_d, cfg.max_tilt_deg, cfg.min_thrust);
    let cos_tilt = (rpy.x.cos() * rpy.y.cos()).max(0.2);
    let thrust = (f_d.z / cos_tilt).max(cfg.min_thrust);
    let tx = f_d.x / thrust;
    let ty = f_d.y / thrust;
    let (s, c) = yaw_d.sin_cos();
    let lim = cfg.max_tilt_deg.to_radians().sin();
    let roll = (tx * s - ty * c).clamp(-lim, lim).asin();
    let pitch = ((tx * c + ty * s) / roll.cos()).clamp(-lim, lim).asin();
    AttitudeTarget {
        thrust,
        roll,
        pitch,
        yaw: yaw_d,
    }
}

/// `f` with its vertical part at least `min_z` (N) and its horizontal part scaled so that `f` is
/// at most `max_tilt_deg` from vertical.
pub fn limit_tilt(f: Vec3, max_tilt_deg: f64, min_z: f64) -> Vec3 {
    limit_tilt_tan(f, max_tilt_deg.to_radians().tan(), min_z)
}

/// [`limit_tilt`] with the tangent of the largest tilt given (for controllers that compute it
/// once).
pub fn limit_tilt_tan(mut f: Vec3, tan_max_tilt: f64, min_z: f64) -> Vec3 {
    f.z = f.z.max(min_z);
    let horiz = (f.x * f.x + f.y * f.y).sqrt();
    let max_h = f.z * tan_max_tilt;
    if horiz > max_h {
        let k = max_h / horiz;
        f.x *= k;
        f.y *= k;
    }
    f
}

/// Attitude PD, thesis eq. (3.6): `τ = k_p (φ_d − φ) + k_d (φ̇_d − φ̇)` on roll, pitch and yaw,
/// with desired rates zero and the yaw error wrapped to (−π, π]. Euler rates come from the
/// body rates through the exact kinematic map.
pub fn attitude_pd(
    target: &AttitudeTarget,
    state: &State,
    rpy: Vec3,
    gains: &AttitudeGains,
) -> Vec3 {
    let rates = euler_rates(rpy, state.omega);
    let e = Vec3::new(
        target.roll - rpy.x,
        target.pitch - rpy.y,
        wrap_angle(target.yaw - rpy.z),
    );
    let kp = Vec3::from_array(gains.kp);
    let kd = Vec3::from_array(gains.kd);
    kp * e - kd * rates
}

/// The whole attitude layer: desired force `f_d` (N) to thrust and torques via
/// [`force_to_attitude`] and [`attitude_pd`], packed with the repulsive force `f_r` (N) that is
/// logged. Fails when the command is not finite.
pub fn command_from_force(
    f_d: Vec3,
    f_r: Vec3,
    state: &State,
    yaw_d: f64,
    cfg: &ControlConfig,
) -> Result<Command, ControlError> {
    let rpy = state.rpy();
    let target = force_to_attitude(f_d, rpy, yaw_d, cfg);
    let torque = attitude_pd(&target, state, rpy, &cfg.attitude);
    check_command(Command {
        thrust: target.thrust,
        torque,
        repulsive_force: f_r,
        desired_force: f_d,
        filter: None,
    })
}
