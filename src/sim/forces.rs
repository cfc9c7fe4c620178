//! The external forces of a flight as the closed loop sees them: the real f_e of the
//! disturbances (for the physics and the log), what the controllers are handed (the known
//! disturbances, or the momentum observer's estimate when the controller asked for it), and
//! the figures of that estimate.

use super::Mission;
use crate::control::SensingRequest;
use crate::disturbance::ForceField;
use crate::estimation::{EstimateStats, ForceEstimate, MomentumObserver};
use crate::math::Vec3;
use crate::vehicle::State;

/// The disturbances of a flight and, when asked for, the observer of their force.
pub(super) struct ForceLoop {
    field: ForceField,
    observer: Option<(MomentumObserver, EstimateStats)>,
    /// The filter's margin E (N) on the force it is handed: the observer's bound, 0 for the
    /// known force.
    bound: f64,
    /// The last control instant (s) at which the force handed over was off from the real one
    /// by more than `bound`.
    last_off: Option<f64>,
}

impl ForceLoop {
    /// The forces of `mission` for a controller that asked for `request`, at the control
    /// period `dt` (s).
    pub(super) fn new(mission: &Mission<'_>, request: &SensingRequest, dt: f64) -> Self {
        ForceLoop {
            field: ForceField::new(mission.disturbances, mission.seed),
            observer: request.observer.map(|c| {
                (
                    MomentumObserver::new(c, mission.vehicle.mass),
                    EstimateStats::new(&c, dt),
                )
            }),
            bound: request.observer.map_or(0.0, |c| c.error_bound_n(dt)),
            last_off: None,
        }
    }

    /// At the control instant `t` (s): the real f_e and the force the controller is handed
    /// (N, world).
    pub(super) fn control(&mut self, t: f64) -> (Vec3, Vec3) {
        let f = self.field.at(t);
        let handed = match &mut self.observer {
            None => f.known,
            Some((obs, stats)) => {
                stats.record(obs.estimate(), f.total, obs.running());
                obs.estimate()
            }
        };
        // 1 nN of slack: a known force is handed over exactly.
        if (f.total - handed).length() > self.bound + 1e-9 {
            self.last_off = Some(t);
        }
        (f.total, handed)
    }

    /// The last control instant (s) at which the force handed to the controllers was off from
    /// the real f_e by more than the margin the filter carries for it (`None`: never).
    pub(super) fn last_off(&self) -> Option<f64> {
        self.last_off
    }

    /// The real f_e (N) at a physics substep at `t` (s).
    #[inline]
    pub(super) fn physics(&mut self, t: f64) -> Vec3 {
        if self.field.is_empty() {
            // What `at` gives without disturbances, without the call.
            return Vec3::ZERO;
        }
        self.field.at(t).total
    }

    /// Feeds the observer one control step of `dt` (s) from `before` to `after` under the
    /// applied thrust `thrust` (N); `supported`: the ground carried the vehicle in it.
    pub(super) fn observe(
        &mut self,
        before: &State,
        after: &State,
        thrust: f64,
        dt: f64,
        supported: bool,
    ) {
        if let Some((obs, _)) = &mut self.observer {
            obs.update(before, after, thrust, dt, supported);
        }
    }

    /// The figures of the estimate (`None` without the observer, or if it never ran).
    pub(super) fn finish(&self) -> Option<ForceEstimate> {
        self.observer.as_ref().and_then(|(_, s)| s.finish())
    }
}
