//! The attitude layer shared by `pd`, `imp`, `srf` and `vrf`: a desired force becomes thrust and
//! desired roll/pitch (thesis eqs. 5.10–5.12 and the angle formulas of §3.2), then the attitude
//! PD of eq. (3.6) gives the torques.

use super::config::{AttitudeGains, ControlConfig};
use super::{check_command, Command, ControlError};
use crate::math::{euler_rates_trig, wrap_angle, AngleTrig, Vec3};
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
    let (s, c) = yaw_d.sin_cos();
    force_to_attitude_with(
        f_d,
        &AngleTrig::of(rpy),
        (yaw_d, s, c),
        cfg,
        &TiltLimits::new(cfg.max_tilt_deg),
    )
}

/// The sine and tangent of the largest tilt (`[control] max_tilt_deg`), taken once per
/// controller instead of at every command (the same values).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TiltLimits {
    /// sin of the largest tilt.
    pub sin: f64,
    /// tan of the largest tilt.
    pub tan: f64,
}

impl TiltLimits {
    /// The limits of a largest tilt of `max_tilt_deg` (degrees).
    pub fn new(max_tilt_deg: f64) -> Self {
        let a = max_tilt_deg.to_radians();
        TiltLimits {
            sin: a.sin(),
            tan: a.tan(),
        }
    }
}

/// [`force_to_attitude`] with the roll and pitch's sines and cosines `trig`, the desired yaw
/// as `(ψ_d, sin ψ_d, cos ψ_d)` (rad) and the tilt `limits` given (`limits` must be those of
/// `cfg.max_tilt_deg`): the same result, bit for bit.
#[inline]
pub fn force_to_attitude_with(
    f_d: Vec3,
    trig: &AngleTrig,
    (yaw_d, s, c): (f64, f64, f64),
    cfg: &ControlConfig,
    limits: &TiltLimits,
) -> AttitudeTarget {
    let f_d = limit_tilt_tan(f_d, limits.tan, cfg.min_thrust);
    let cos_tilt = (trig.cos_roll * trig.cos_pitch).max(0.2);
    let thrust = (f_d.z / cos_tilt).max(cfg.min_thrust);
    let tx = f_d.x / thrust;
    let ty = f_d.y / thrust;
    let lim = limits.sin;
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
    attitude_pd_with(target, state, rpy, &AngleTrig::of(rpy), gains)
}

/// [`attitude_pd`] with the roll and pitch's sines and cosines `trig` (those of `rpy`) given.
#[inline]
pub fn attitude_pd_with(
    target: &AttitudeTarget,
    state: &State,
    rpy: Vec3,
    trig: &AngleTrig,
    gains: &AttitudeGains,
) -> Vec3 {
    let rates = euler_rates_trig(trig, state.omega);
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
    let (s, c) = yaw_d.sin_cos();
    command_from_force_with(
        f_d,
        f_r,
        state,
        state.rpy(),
        (yaw_d, s, c),
        cfg,
        &TiltLimits::new(cfg.max_tilt_deg),
    )
}

/// [`command_from_force`] with the state's roll, pitch and yaw `rpy` (rad), the desired yaw as
/// `(ψ_d, sin ψ_d, cos ψ_d)` and the tilt `limits` of `cfg.max_tilt_deg` given (for callers
/// that keep them): the same command, bit for bit.
#[inline]
pub fn command_from_force_with(
    f_d: Vec3,
    f_r: Vec3,
    state: &State,
    rpy: Vec3,
    yaw: (f64, f64, f64),
    cfg: &ControlConfig,
    limits: &TiltLimits,
) -> Result<Command, ControlError> {
    let trig = AngleTrig::of(rpy);
    let target = force_to_attitude_with(f_d, &trig, yaw, cfg, limits);
    let torque = attitude_pd_with(&target, state, rpy, &trig, &cfg.attitude);
    check_command(Command {
        thrust: target.thrust,
        torque,
        repulsive_force: f_r,
        desired_force: f_d,
        filter: None,
    })
}
