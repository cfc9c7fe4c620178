//! The quadrotor: physical parameters, rigid-body state, dynamics (thesis eq. 3.1) and the
//! fixed-step RK4 integrator; optionally the '+' rotor mixer of eq. (3.4).

pub mod mixer;

pub use mixer::{Mixer, MixerConfig};

use crate::math::{Mat3, Quat, Vec3, E3, GRAVITY};

/// `[vehicle]`: physical parameters of the vehicle. Defaults are thesis Table 6.1.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleParams {
    /// Mass m (kg). Table 6.1: 0.5 kg.
    pub mass: f64,
    /// Principal moments of inertia `[Ixx, Iyy, Izz]` (kg·m²). Table 6.1: 1.8e-3, 1.8e-3, 3.3e-3.
    pub inertia: Vec3,
    /// Body box size `[x, y, z]` (m), used for η_min and contacts. Table 6.1: 0.35 × 0.30 × 0.04.
    pub body_size: Vec3,
    /// Largest total thrust the vehicle can produce (N); commands are clamped to `[0, max]`.
    /// Default 4 m g ≈ 19.6 N (a thrust-to-weight ratio of 4, usual for small quadrotors).
    pub max_thrust: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams {
            mass: 0.5,
            inertia: Vec3::new(1.8e-3, 1.8e-3, 3.3e-3),
            body_size: Vec3::new(0.35, 0.30, 0.04),
            max_thrust: 4.0 * 0.5 * GRAVITY,
        }
    }
}

impl VehicleParams {
    /// Half extents of the body box (m).
    pub fn body_half(&self) -> Vec3 {
        self.body_size * 0.5
    }

    /// Thrust that balances gravity, m g (N).
    pub fn hover_thrust(&self) -> f64 {
        self.mass * GRAVITY
    }
}

/// Rigid-body state: position and velocity in the world frame, attitude as a unit quaternion
/// (body → world), angular velocity in the body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// Position r of the centre of mass (m, world).
    pub position: Vec3,
    /// Velocity ṙ (m/s, world).
    pub velocity: Vec3,
    /// Attitude R as a unit quaternion, body → world.
    pub attitude: Quat,
    /// Angular velocity ω (rad/s, body frame).
    pub omega: Vec3,
}

impl State {
    /// At rest at `position` (m) with yaw `yaw` (rad), level.
    pub fn at_rest(position: Vec3, yaw: f64) -> Self {
        State {
            position,
            velocity: Vec3::ZERO,
            attitude: Quat::from_rotation_z(yaw),
            omega: Vec3::ZERO,
        }
    }

    /// Rotation matrix R (body → world).
    pub fn rotation(&self) -> Mat3 {
        Mat3::from_quat(self.attitude)
    }

    /// Roll, pitch, yaw (rad) with `R = Rz(ψ) Ry(θ) Rx(φ)`.
    pub fn rpy(&self) -> Vec3 {
        crate::math::rpy_from_rotation(&self.rotation())
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        crate::math::finite(self.position)
            && crate::math::finite(self.velocity)
            && crate::math::finite(self.omega)
            && self.attitude.is_finite()
    }
}

/// Control input `u = [T, τφ, τθ, τψ]` applied to the body (thesis §3.1).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Input {
    /// Collective thrust T along body z (N).
    pub thrust: f64,
    /// Body torques `[τφ, τθ, τψ]` (N·m).
    pub torque: Vec3,
}

/// Time derivative of [`State`].
#[derive(Clone, Copy, Debug)]
struct Derivative {
    dp: Vec3,
    dv: Vec3,
    dq: Quat,
    dw: Vec3,
}

/// What the dynamics need of the vehicle, with the reciprocals taken once instead of at every
/// evaluation: build it once for several steps and integrate each with
/// [`Coefficients::rk4_step`] (the same result as [`rk4_step`], bit for bit).
#[derive(Clone, Copy, Debug)]
pub struct Coefficients {
    inertia: Vec3,
    inv_mass: f64,
    inv_inertia: Vec3,
}

impl Coefficients {
    /// The coefficients of vehicle `p`: its inertia (kg·m²) and the reciprocals of its mass
    /// (1/kg) and inertia (1/(kg·m²)).
    pub fn new(p: &VehicleParams) -> Self {
        Coefficients {
            inertia: p.inertia,
            inv_mass: 1.0 / p.mass,
            inv_inertia: Vec3::ONE / p.inertia,
        }
    }

    /// [`rk4_step`] with these coefficients: one classic RK4 step of length `dt` (s) of eq.
    /// (3.1) with `u` held and the external force `f_e` (N, world) and moment `m_e` (N·m,
    /// world) constant over the step; the quaternion re-normalised after it.
    #[inline]
    pub fn rk4_step(&self, s: &State, u: &Input, f_e: Vec3, m_e: Vec3, dt: f64) -> State {
        self.rk4_step_inline(s, u, f_e, m_e, dt)
    }

    /// [`Coefficients::rk4_step`], always inlined (into the closed loop's substeps, compiled
    /// for the CPU's instructions there).
    #[inline(always)]
    pub(crate) fn rk4_step_inline(
        &self,
        s: &State,
        u: &Input,
        f_e: Vec3,
        m_e: Vec3,
        dt: f64,
    ) -> State {
        let c = self;
        let k1 = derivative(c, s, u, f_e, m_e);
        let s2 = advance(s, &k1, 0.5 * dt);
        let k2 = derivative(c, &s2, u, f_e, m_e);
        let s3 = advance(s, &k2, 0.5 * dt);
        let k3 = derivative(c, &s3, u, f_e, m_e);
        let s4 = advance(s, &k3, dt);
        let k4 = derivative(c, &s4, u, f_e, m_e);
        let w = dt / 6.0;
        let mut next = State {
            position: s.position + (k1.dp + k2.dp * 2.0 + k3.dp * 2.0 + k4.dp) * w,
            velocity: s.velocity + (k1.dv + k2.dv * 2.0 + k3.dv * 2.0 + k4.dv) * w,
            attitude: s.attitude + (k1.dq + k2.dq * 2.0 + k3.dq * 2.0 + k4.dq) * w,
            omega: s.omega + (k1.dw + k2.dw * 2.0 + k3.dw * 2.0 + k4.dw) * w,
        };
        next.attitude = next.attitude.normalize();
        next
    }
}

/// Rigid-body dynamics, thesis eq. (3.1) in the z-up world frame:
/// `m r̈ = −m g e3 + R [0, 0, T]ᵀ + f_e`, `I ω̇ = −ω × (I ω) + τ + Rᵀ m_e`, `Ṙ = R S(ω)`
/// (as `q̇ = ½ q ⊗ (0, ω)` for the quaternion).
#[inline(always)]
fn derivative(c: &Coefficients, s: &State, u: &Input, f_e: Vec3, m_e: Vec3) -> Derivative {
    let q = s.attitude;
    // R [0, 0, T]ᵀ = T · (third column of R), written out from the quaternion.
    let b3 = Vec3::new(
        2.0 * (q.x * q.z + q.w * q.y),
        2.0 * (q.y * q.z - q.w * q.x),
        1.0 - 2.0 * (q.x * q.x + q.y * q.y),
    );
    let dv = (b3 * u.thrust + f_e) * c.inv_mass - GRAVITY * E3;
    let w = s.omega;
    let mut torque = u.torque - w.cross(c.inertia * w);
    if m_e != Vec3::ZERO {
        torque += q.inverse() * m_e;
    }
    let dw = torque * c.inv_inertia;
    // ½ q ⊗ (ω, 0), the Hamilton product written out.
    let dq = Quat::from_xyzw(
        0.5 * (q.w * w.x + q.y * w.z - q.z * w.y),
        0.5 * (q.w * w.y + q.z * w.x - q.x * w.z),
        0.5 * (q.w * w.z + q.x * w.y - q.y * w.x),
        -0.5 * (q.x * w.x + q.y * w.y + q.z * w.z),
    );
    Derivative {
        dp: s.velocity,
        dv,
        dq,
        dw,
    }
}

#[inline(always)]
fn advance(s: &State, d: &Derivative, h: f64) -> State {
    State {
        position: s.position + d.dp * h,
        velocity: s.velocity + d.dv * h,
        attitude: s.attitude + d.dq * h,
        omega: s.omega + d.dw * h,
    }
}

/// One classic fourth-order Runge–Kutta step of length `dt` (s) of eq. (3.1) with the input
/// `u` held (zero-order hold) and the external force `f_e` (N, world) and moment `m_e`
/// (N·m, world) constant over the step. The quaternion is re-normalised after the step. For
/// several steps of one vehicle, [`Coefficients::rk4_step`] takes the reciprocals once.
pub fn rk4_step(p: &VehicleParams, s: &State, u: &Input, f_e: Vec3, m_e: Vec3, dt: f64) -> State {
    Coefficients::new(p).rk4_step(s, u, f_e, m_e, dt)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_stays_unit_under_spin() {
        let p = VehicleParams::default();
        let mut s = State::at_rest(Vec3::ZERO, 0.0);
        s.omega = Vec3::new(3.0, -2.0, 1.0);
        for _ in 0..10_000 {
            s = rk4_step(&p, &s, &Input::default(), Vec3::ZERO, Vec3::ZERO, 1e-3);
        }
        assert!((s.attitude.length() - 1.0).abs() < 1e-12);
    }
}
