//! The '+' rotor mixer of thesis eq. (3.4), in the z-up body frame (x forward, y left).
//!
//! Rotor 1 is on +x, 2 on +y, 3 on −x, 4 on −y, each at arm length `l`, each pushing along
//! body z with force `f_i ∈ [0, f_max]` and a reaction torque `c f_i` about z (rotors 1, 3
//! spin one way, 2, 4 the other):
//! `T = Σ f_i`, `τφ = l (f2 − f4)`, `τθ = l (f3 − f1)`, `τψ = c (−f1 + f2 − f3 + f4)`.
//! (The thesis writes `τθ = l (f1 − f3)` in its z-down frame; the sign flips with the axes.)
//! Off by default: the thesis applies `u` directly.

use super::Input;
use crate::math::Vec3;

/// Parameters of the '+' mixer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MixerConfig {
    /// Arm length l from the centre to each rotor (m).
    pub arm_length: f64,
    /// Yaw reaction coefficient c: rotor torque per unit thrust (m).
    pub yaw_coefficient: f64,
    /// Largest thrust of one rotor f_max (N).
    pub max_rotor_thrust: f64,
}

impl Default for MixerConfig {
    fn default() -> Self {
        MixerConfig {
            arm_length: 0.17,
            yaw_coefficient: 0.016,
            max_rotor_thrust: 4.9,
        }
    }
}

/// Maps a commanded `u` to rotor thrusts, saturates them, and returns the `u` actually produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mixer {
    /// The mixer's parameters.
    pub config: MixerConfig,
}

impl Mixer {
    /// Rotor thrusts `[f1, f2, f3, f4]` (N) that produce `u` exactly (unsaturated inverse of (3.4)).
    pub fn rotor_thrusts(&self, u: &Input) -> [f64; 4] {
        let l = self.config.arm_length;
        let c = self.config.yaw_coefficient;
        let t = u.thrust / 4.0;
        let yaw = u.torque.z / (4.0 * c);
        let roll = u.torque.x / (2.0 * l);
        let pitch = u.torque.y / (2.0 * l);
        [
            t - pitch - yaw,
            t + roll + yaw,
            t + pitch - yaw,
            t - roll + yaw,
        ]
    }

    /// `u` produced by rotor thrusts `f` (N), eq. (3.4).
    pub fn input_from_thrusts(&self, f: [f64; 4]) -> Input {
        let l = self.config.arm_length;
        let c = self.config.yaw_coefficient;
        Input {
            thrust: f[0] + f[1] + f[2] + f[3],
            torque: Vec3::new(
                l * (f[1] - f[3]),
                l * (f[2] - f[0]),
                c * (-f[0] + f[1] - f[2] + f[3]),
            ),
        }
    }

    /// The `u` actually applied when each rotor thrust is clamped to `[0, f_max]`.
    pub fn saturate(&self, u: &Input) -> Input {
        let f = self
            .rotor_thrusts(u)
            .map(|fi| fi.clamp(0.0, self.config.max_rotor_thrust));
        self.input_from_thrusts(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixer_inverts_eq_3_4_inside_limits_and_clamps_outside() {
        let m = Mixer {
            config: MixerConfig::default(),
        };
        let u = Input {
            thrust: 5.0,
            torque: Vec3::new(0.02, -0.03, 0.004),
        };
        let back = m.input_from_thrusts(m.rotor_thrusts(&u));
        assert!((back.thrust - u.thrust).abs() < 1e-12);
        assert!((back.torque - u.torque).length() < 1e-12);
        let big = Input {
            thrust: 100.0,
            torque: Vec3::ZERO,
        };
        let s = m.saturate(&big);
        assert!((s.thrust - 4.0 * m.config.max_rotor_thrust).abs() < 1e-12);
        for f in m.rotor_thrusts(&s) {
            assert!((0.0..=m.config.max_rotor_thrust + 1e-12).contains(&f));
        }
    }
}
