//! External forces f_e acting on the vehicle (eq. 3.1): the scene's `[[disturbance]]`s.
//!
//! Each disturbance acts over a time window `[start, end)` with one of three profiles
//! ([`Profile`]):
//!
//! - **step**: a constant force over the window (the thesis's outdoor gust, 6–8 s);
//! - **ramp**: the force rises linearly from 0 over `rise_s`, holds, and falls back to 0 over
//!   the last `rise_s` of the window (a trapezoid), so its rate is bounded by `|force| / rise_s`;
//! - **turbulence**: a mean force plus Dryden gusts ([`dryden`], MIL-F-8785C), generated from a
//!   seed, so the force is continuous but has no bounded rate.
//!
//! A disturbance is `known` (the default, as the thesis assumes) or not: the closed loop hands
//! the controllers the sum of the known ones ([`Forces::known`]) unless they use the momentum
//! observer's estimate ([`crate::estimation`]), which sees every force.
//!
//! [`ForceField`] evaluates the disturbances of a flight in time order; [`external_force`]
//! evaluates them at one instant.

pub mod dryden;

use crate::math::Vec3;
pub use dryden::{DrydenGust, Turbulence};

/// The time profile of a [`Disturbance`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Profile {
    /// The force over the whole window.
    Step,
    /// A trapezoid: 0 → force linearly over `rise_s` (s) from the start, the force, force → 0
    /// over the last `rise_s` of the window. `2 rise_s ≤ end − start`.
    Ramp {
        /// Rise (and fall) time (s), > 0.
        rise_s: f64,
    },
    /// The force as a mean, plus Dryden gusts with these parameters.
    Turbulence(Turbulence),
}

/// A force (N, world frame) acting on the vehicle over a time window: the real f_e of eq. (3.1).
///
/// # Example
///
/// A 2 N push along +y that rises over 0.5 s, unknown to the controllers:
///
/// ```
/// use quadnav::disturbance::{external_force, Disturbance};
/// use quadnav::math::Vec3;
///
/// let d = Disturbance::ramp(1.0, 4.0, Vec3::new(0.0, 2.0, 0.0), 0.5).unknown();
/// assert!(!d.known);
/// assert_eq!(d.max_rate(), Some(4.0)); // N/s
/// let f = external_force(&[d], 1.25, 0).total;
/// assert!((f.y - 1.0).abs() < 1e-12); // half-way up the ramp
/// assert_eq!(external_force(&[d], 4.0, 0).total, Vec3::ZERO); // the window is [start, end)
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disturbance {
    /// Start of the window (s).
    pub start: f64,
    /// End of the window (s), after the start.
    pub end: f64,
    /// Force (N, world): a step's force, a ramp's plateau, a turbulence's mean.
    pub force: Vec3,
    /// How the force varies over the window.
    pub profile: Profile,
    /// Whether the controllers are told the force (the thesis's assumption). Default true.
    pub known: bool,
}

impl Disturbance {
    /// A known step: `force` (N, world) over `[start, end)` (s).
    pub fn step(start: f64, end: f64, force: Vec3) -> Self {
        Disturbance {
            start,
            end,
            force,
            profile: Profile::Step,
            known: true,
        }
    }

    /// A known ramp (trapezoid) to `force` (N) with rise and fall time `rise_s` (s).
    pub fn ramp(start: f64, end: f64, force: Vec3, rise_s: f64) -> Self {
        Disturbance {
            profile: Profile::Ramp { rise_s },
            ..Self::step(start, end, force)
        }
    }

    /// Known Dryden turbulence about the mean force `mean_force` (N).
    pub fn turbulence(start: f64, end: f64, mean_force: Vec3, turbulence: Turbulence) -> Self {
        Disturbance {
            profile: Profile::Turbulence(turbulence),
            ..Self::step(start, end, mean_force)
        }
    }

    /// The same disturbance, unknown to the controllers.
    pub fn unknown(self) -> Self {
        Disturbance {
            known: false,
            ..self
        }
    }

    /// Whether `t` (s) lies in the window `[start, end)`.
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.end
    }

    /// The name of the profile as scene files write it: `step`, `ramp`, `turbulence`.
    pub fn kind(&self) -> &'static str {
        match self.profile {
            Profile::Step => "step",
            Profile::Ramp { .. } => "ramp",
            Profile::Turbulence(_) => "turbulence",
        }
    }

    /// The largest rate of change |ḟ_e| (N/s) inside the window: 0 for a step (whose two
    /// jumps, at the start and the end, are steps of `|force|`), `|force| / rise_s` for a
    /// ramp; `None` for turbulence (Dryden gusts have no bounded rate).
    pub fn max_rate(&self) -> Option<f64> {
        match self.profile {
            Profile::Step => Some(0.0),
            Profile::Ramp { rise_s } => Some(self.force.length() / rise_s),
            Profile::Turbulence(_) => None,
        }
    }

    /// The largest jump of the force (N): `|force|` for a step (at its start and end), 0 for
    /// a ramp; for turbulence the jump of its mean and first gust at the start.
    pub fn max_step(&self) -> f64 {
        match self.profile {
            Profile::Step | Profile::Turbulence(_) => self.force.length(),
            Profile::Ramp { .. } => 0.0,
        }
    }

    /// The deterministic part of the force at `t` (s): the step, the ramp, the turbulence's
    /// mean (zero outside the window).
    fn shaped(&self, t: f64) -> Vec3 {
        if !self.active(t) {
            return Vec3::ZERO;
        }
        match self.profile {
            Profile::Step | Profile::Turbulence(_) => self.force,
            Profile::Ramp { rise_s } => {
                let s = ((t - self.start) / rise_s)
                    .min((self.end - t) / rise_s)
                    .min(1.0);
                self.force * s
            }
        }
    }
}

/// The external forces at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Forces {
    /// Every disturbance: the real f_e (N, world).
    pub total: Vec3,
    /// The known disturbances only: what the controllers are told (N, world).
    pub known: Vec3,
}

/// The disturbances of one flight, evaluated at non-decreasing times: each turbulence keeps
/// its generator's state, so a flight's forces cost O(1) per query. A query earlier than the
/// previous one restarts the generators, so the force at a time does not depend on the order
/// of the queries (only their cost does).
#[derive(Clone, Debug)]
pub struct ForceField {
    items: Vec<(Disturbance, Option<DrydenGust>)>,
}

impl ForceField {
    /// Whether the field has no disturbance (its force is then zero at every instant).
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// The field of `disturbances`; turbulence `i` (its index in the slice) is generated from
    /// `seed` and `i` ([`dryden::gust_seed`]).
    pub fn new(disturbances: &[Disturbance], seed: u64) -> Self {
        ForceField {
            items: disturbances
                .iter()
                .enumerate()
                .map(|(i, d)| {
                    let gust = match d.profile {
                        Profile::Turbulence(t) => Some(DrydenGust::new(
                            t,
                            d.start,
                            dryden::gust_seed(seed, i as u64),
                        )),
                        _ => None,
                    };
                    (*d, gust)
                })
                .collect(),
        }
    }

    /// The forces at `t` (s): the sum over the active disturbances, in their order.
    pub fn at(&mut self, t: f64) -> Forces {
        let mut f = Forces::default();
        for (d, gust) in &mut self.items {
            if !d.active(t) {
                continue;
            }
            let mut v = d.shaped(t);
            if let Some(g) = gust {
                v += g.at(t);
            }
            f.total += v;
            if d.known {
                f.known += v;
            }
        }
        f
    }

    /// Whether some disturbance is unknown to the controllers.
    pub fn has_unknown(&self) -> bool {
        self.items.iter().any(|(d, _)| !d.known)
    }
}

/// The forces of `disturbances` at `t` (s), turbulence seeded with `seed` as in a flight
/// ([`ForceField::new`]). For many instants in time order, a [`ForceField`] is cheaper (a
/// turbulence is generated here from its start up to `t`).
pub fn external_force(disturbances: &[Disturbance], t: f64, seed: u64) -> Forces {
    ForceField::new(disturbances, seed).at(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ramp_is_a_trapezoid_with_its_stated_rate() {
        let d = Disturbance::ramp(1.0, 3.0, Vec3::new(2.0, 0.0, 0.0), 0.5);
        let f = |t: f64| external_force(&[d], t, 0).total.x;
        assert_eq!(f(0.99), 0.0);
        assert_eq!(f(1.0), 0.0);
        assert!((f(1.25) - 1.0).abs() < 1e-12);
        assert_eq!(f(2.0), 2.0);
        assert!((f(2.75) - 1.0).abs() < 1e-12);
        assert_eq!(f(3.0), 0.0);
        // The largest slope between samples is the stated rate.
        let rate = (0..2000)
            .map(|k| {
                let t = 1.0 + k as f64 * 1e-3;
                (f(t + 1e-3) - f(t)).abs() / 1e-3
            })
            .fold(0.0, f64::max);
        assert!((rate - d.max_rate().unwrap()).abs() < 1e-9, "{rate}");
    }

    #[test]
    fn known_and_unknown_forces_are_summed_apart() {
        let a = Disturbance::step(0.0, 2.0, Vec3::X);
        let b = Disturbance::step(1.0, 3.0, Vec3::Y).unknown();
        let f = external_force(&[a, b], 1.5, 0);
        assert_eq!(f.total, Vec3::new(1.0, 1.0, 0.0));
        assert_eq!(f.known, Vec3::X);
        assert_eq!(external_force(&[a, b], 2.5, 0).known, Vec3::ZERO);
    }
}
