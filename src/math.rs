//! Linear-algebra types and the rotation conventions of quadnav.
//!
//! quadnav's vector, matrix and quaternion types are the double-precision types of
//! [`glam`] **0.33** (`Vec3` = `glam::DVec3`, `Mat3` = `glam::DMat3`, `Quat` = `glam::DQuat`),
//! named here as quadnav's own API. They are the types parry3d-f64 0.31 is built on, so
//! geometry queries and the dynamics share one vector type with no conversion; a change of the
//! glam major version is a breaking change of quadnav and is stated in its version. Programs
//! that need glam directly can use the re-export [`glam`] (`quadnav::math::glam`) to get the
//! exact version quadnav uses.
//!
//! Conventions (fixed, see the README): world frame z up, gravity `-g e3`; attitude `R`
//! maps body to world; roll-pitch-yaw `φ, θ, ψ` with `R = Rz(ψ) Ry(θ) Rx(φ)`.

pub use glam;
pub use glam::{DMat3 as Mat3, DQuat as Quat, DVec3 as Vec3};

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.81;

/// World z axis (up).
pub const E3: Vec3 = Vec3::Z;

/// Skew-symmetric matrix `S(v)` with `S(v) w = v × w`.
pub fn skew(v: Vec3) -> Mat3 {
    Mat3::from_cols(
        Vec3::new(0.0, v.z, -v.y),
        Vec3::new(-v.z, 0.0, v.x),
        Vec3::new(v.y, -v.x, 0.0),
    )
}

/// Inverse of [`skew`]: the vector of a skew-symmetric matrix (`vee`).
pub fn vee(m: Mat3) -> Vec3 {
    // m = [[0,-z,y],[z,0,-x],[-y,x,0]] in row notation; columns are m.x_axis etc.
    Vec3::new(m.y_axis.z, m.z_axis.x, m.x_axis.y)
}

/// Rotation matrix `R = Rz(ψ) Ry(θ) Rx(φ)` from roll `φ`, pitch `θ`, yaw `ψ` (rad).
///
/// # Example
///
/// ```
/// use quadnav::math::{rotation_from_rpy, rpy_from_rotation, Vec3};
///
/// // Pitching nose down (positive θ) tilts the thrust axis towards +x.
/// let r = rotation_from_rpy(0.0, 0.3, 0.0);
/// assert!((r * Vec3::Z).x > 0.0);
/// assert!((rpy_from_rotation(&r) - Vec3::new(0.0, 0.3, 0.0)).length() < 1e-12);
/// ```
pub fn rotation_from_rpy(roll: f64, pitch: f64, yaw: f64) -> Mat3 {
    Mat3::from_rotation_z(yaw) * Mat3::from_rotation_y(pitch) * Mat3::from_rotation_x(roll)
}

/// Unit quaternion of `R = Rz(ψ) Ry(θ) Rx(φ)` (rad).
pub fn quat_from_rpy(roll: f64, pitch: f64, yaw: f64) -> Quat {
    Quat::from_rotation_z(yaw) * Quat::from_rotation_y(pitch) * Quat::from_rotation_x(roll)
}

/// Roll, pitch, yaw (rad) of a rotation matrix with `R = Rz(ψ) Ry(θ) Rx(φ)`.
///
/// Pitch is in `[-π/2, π/2]`; roll and yaw in `(-π, π]`.
pub fn rpy_from_rotation(r: &Mat3) -> Vec3 {
    // R[2][0] = -sin θ, R[2][1] = cos θ sin φ, R[2][2] = cos θ cos φ,
    // R[1][0] = sin ψ cos θ, R[0][0] = cos ψ cos θ  (row, column).
    let r20 = r.x_axis.z;
    let r21 = r.y_axis.z;
    let r22 = r.z_axis.z;
    let r10 = r.x_axis.y;
    let r00 = r.x_axis.x;
    let pitch = (-r20).clamp(-1.0, 1.0).asin();
    let roll = r21.atan2(r22);
    let yaw = r10.atan2(r00);
    Vec3::new(roll, pitch, yaw)
}

/// Sines and cosines of the roll φ and pitch θ of an attitude, taken once for the attitude
/// layer's thrust and Euler rates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleTrig {
    /// sin φ.
    pub sin_roll: f64,
    /// cos φ.
    pub cos_roll: f64,
    /// sin θ.
    pub sin_pitch: f64,
    /// cos θ.
    pub cos_pitch: f64,
}

impl AngleTrig {
    /// The sines and cosines of `rpy`'s roll and pitch (rad).
    #[inline]
    pub fn of(rpy: Vec3) -> Self {
        AngleTrig {
            sin_roll: rpy.x.sin(),
            cos_roll: rpy.x.cos(),
            sin_pitch: rpy.y.sin(),
            cos_pitch: rpy.y.cos(),
        }
    }
}

/// Euler-angle rates `[φ̇, θ̇, ψ̇]` (rad/s) from body angular velocity `ω` (rad/s) at attitude
/// `rpy`, for `R = Rz(ψ) Ry(θ) Rx(φ)`. Near `θ = ±π/2` the map is singular; the cosine is
/// bounded away from zero so the result stays finite.
pub fn euler_rates(rpy: Vec3, omega: Vec3) -> Vec3 {
    euler_rates_trig(&AngleTrig::of(rpy), omega)
}

/// [`euler_rates`] with the sines and cosines of the roll and pitch given.
#[inline]
pub fn euler_rates_trig(trig: &AngleTrig, omega: Vec3) -> Vec3 {
    let (sphi, cphi) = (trig.sin_roll, trig.cos_roll);
    let ctheta = trig.cos_pitch;
    let ctheta = if ctheta.abs() < 1e-6 {
        1e-6_f64.copysign(ctheta)
    } else {
        ctheta
    };
    let ttheta = trig.sin_pitch / ctheta;
    let (p, q, r) = (omega.x, omega.y, omega.z);
    Vec3::new(
        p + sphi * ttheta * q + cphi * ttheta * r,
        cphi * q - sphi * r,
        (sphi * q + cphi * r) / ctheta,
    )
}

/// Wraps an angle (rad) to `(-π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut x = (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if x <= -std::f64::consts::PI {
        x += two_pi;
    }
    x
}

/// True when every component is finite.
pub fn finite(v: Vec3) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_round_trip() {
        for &(r, p, y) in &[(0.1, -0.2, 0.3), (-1.0, 0.5, 2.5), (0.0, 0.0, -3.0)] {
            let m = rotation_from_rpy(r, p, y);
            let e = rpy_from_rotation(&m);
            assert!((e - Vec3::new(r, p, y)).length() < 1e-12, "{e:?}");
            let q = Mat3::from_quat(quat_from_rpy(r, p, y));
            assert!((q.x_axis - m.x_axis).length() < 1e-12);
        }
    }

    #[test]
    fn skew_vee_inverse_and_cross() {
        let a = Vec3::new(1.0, -2.0, 0.5);
        let b = Vec3::new(0.3, 0.7, -1.1);
        assert!((skew(a) * b - a.cross(b)).length() < 1e-14);
        assert!((vee(skew(a)) - a).length() < 1e-14);
    }

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-15);
    }
}
