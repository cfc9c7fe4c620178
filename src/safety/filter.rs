//! The CBF-QP safety filter: the nominal commanded acceleration, changed as little as possible
//! (least squares) so that every barrier row and the actuation limits hold (docs/SAFETY.md).
//!
//! Barriers, in the z-up world frame, with a the commanded acceleration (m/s²), r and ṙ the
//! vehicle's position and velocity, and for each sensed primitive i its centre distance d_i,
//! outward gradient n_i = ∇d_i, Hessian H_i = ∇²d_i, velocity v_i and acceleration a_i:
//!
//! - obstacle i: `b_i = d_i − ρ − d_s` (ρ = body half diagonal: the body box lies inside the
//!   ball of radius ρ about its centre, so `b_i ≥ 0` ⇒ body-to-obstacle distance ≥ d_s);
//!   `ḃ_i = n_iᵀ(ṙ − v_i)`, `b̈_i = n_iᵀ(a − a_i) + (ṙ − v_i)ᵀ H_i (ṙ − v_i)`;
//! - ground: `b_g = z − h_z − ground_margin` (h_z the body's half height), `ḃ_g = ż`, `b̈_g = a_z`;
//!   near the ground the tilt of the thrust is held to `θ(z)`, the largest tilt at which the
//!   body's lowest corner (`h_z cos θ + ρ_xy sin θ` below the centre, ρ_xy the footprint's half
//!   diagonal) stays `ground_margin` above the ground ([`ground_tilt`]; in a descent at the
//!   height the centre reaches after the attitude's lag [`TILT_LAG_S`]): level on the ground,
//!   θ_max from `h_z cos θ_max + ρ_xy sin θ_max + ground_margin` up (0.163 m for the default
//!   body), so a banked body cannot put a corner on the ground;
//! - with a known external force f_e the real acceleration is `a + f_e/m`, and `b̈` uses it;
//!   with an estimate f̂_e whose error is at most E (N) each row adds the robust margin `E/m`
//!   ([`SafetyFilter::set_external_margin`]: the row holds for every f_e within E of f̂_e);
//! - each row is the exponential CBF condition `b̈ + k1 ḃ + k0 b ≥ 0`
//!   (Q. Nguyen, K. Sreenath, "Exponential control barrier functions for enforcing high
//!   relative-degree safety-critical constraints", ACC 2016), linear in a:
//!   `n_iᵀ a ≥ n_iᵀ (a_i − f_e/m) − (ṙ − v_i)ᵀ H_i (ṙ − v_i) − k1 ḃ_i − k0 b_i`;
//! - another vehicle j of a fleet that runs the same filter is a primitive too (its body's
//!   bounding sphere, so that `b_ij = ‖r − r_j‖ − ρ − ρ_j − d_s` is the same number for both),
//!   and the pair's row `n_ijᵀ(a − a_j) ≥ B_ij` (B_ij the right-hand side above without the
//!   `a_j` term) is shared, as in the decentralised safety barrier certificates of L. Wang,
//!   A. D. Ames, M. Egerstedt, "Safe certificate-based maneuvers for teams of quadrotors using
//!   differential flatness", ICRA 2017 (arXiv 1702.01075): each vehicle
//!   enforces `n_ijᵀ a ≥ s B_ij` with its share s ([`SensedPrimitive::share`], ½ by default),
//!   so that the two rows add up to the pair's (n_ji = −n_ij) without any exchange of commands;
//! - by default (`[fleet] pair_barrier = "braking"`, [`PairLaw::Braking`]) the pair's barrier is
//!   not `b_ij` under the exponential law but a braking barrier after theirs, which counts on
//!   each vehicle braking at α: `h_ij = φ(b_ij) + ḃ_ij` with `φ(b) = √(2 A b − A²/λ²)` (A = 2α,
//!   the pair's braking), joined below `b = A/λ²` by `λ b` (an exponential approach at λ near
//!   contact, [`braking_profile`]), and the row `ḣ_ij ≥ −γ h_ij`, i.e.
//!   `n_ijᵀ(a − a_j) ≥ −(ṙ − ṙ_j)ᵀ H (ṙ − ṙ_j) − φ'(b_ij) ḃ_ij − γ h_ij`, shared the same way;
//!   wherever `h_ij ≥ 0` its right-hand side is at most A, so each half asks at most α along
//!   the gradient, which the polytope gives in every direction for α up to its least support
//!   (6.01 m/s² by default): one pair's rows never ask for more than the vehicles can do.
//!
//! Actuation: with `u = a + g e3` the specific thrust, `T = m‖u‖ ∈ [T_min, T_max]` and the tilt
//! `∠(u, e3) ≤ θ_max` are replaced by an inscribed polytope: the N-sided pyramid inscribed in the
//! cone, `c_kᵀ u_xy ≤ u_z tan θ_max cos(π/N)` with `c_k` at angles `(2k+1)π/N`, the floor
//! `u_z ≥ T_min/m` and the ceiling `u_z ≤ (T_max/m) cos θ_max`, inside which every point
//! satisfies the true limits.
//!
//! When the rows and the polytope have no common point the filter says so and falls back to
//! the slack QP `min ‖a − a_nom‖² + w σ²` with every barrier row relaxed by σ ≥ 0 (m/s²), which
//! is always feasible; the slack is reported. A fleet's pair rows can yield first
//! ([`PairRow::yield_first`], `[fleet] pair_rows_yield_first`): then only they are relaxed,
//! the obstacle and ground rows kept hard, as long as that has a solution (each pair row has
//! the other vehicle's half behind it; an obstacle or the ground has none). A pair row may also
//! keep an extra clearance ([`PairRow::margin_m`]), so that what a fallback gives up comes out
//! of that margin first. If even that fails (non-finite data), it brakes:
//! `a = −k1 ṙ` clipped into the actuation set.

use super::qp::{project, QpError, Row};
use super::sensing::{PairLaw, PairRow, SensedPrimitive};
use crate::math::{Vec3, GRAVITY};
use serde::{Deserialize, Serialize};

/// `[control.cbf]`: the CBF-QP safety filter of the `+cbf` controllers (docs/SAFETY.md).
///
/// Each sensed obstacle primitive i gives the barrier `b_i = d_i − ρ − d_s` (d_i the signed
/// distance from the vehicle centre, ρ the body's half diagonal, so `b_i ≥ 0` keeps the whole
/// body `d_s` clear) and the exponential-CBF row `b̈_i + k1 ḃ_i + k0 b_i ≥ 0` on the commanded
/// acceleration; the ground gives `z − h_z − ground_margin_m`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[non_exhaustive]
pub struct FilterConfig {
    /// Class-K gain k0 of the exponential CBF (s⁻²). Default 4 (both poles at −2 s⁻¹).
    pub k0: f64,
    /// Class-K gain k1 of the exponential CBF (s⁻¹). Default 4. Validation asks `k1² ≥ 4 k0`:
    /// real poles, without which the guarantee's argument fails and the barrier overshoots
    /// (docs/SAFETY.md §2).
    pub k1: f64,
    /// Safety distance d_s (m) kept between the body's bounding sphere and every obstacle.
    /// Default 0.05; it covers the attitude loop's lag (docs/SAFETY.md).
    pub safety_distance_m: f64,
    /// Height (m) the body's level bottom keeps above the ground z = 0. Default 0.
    pub ground_margin_m: f64,
    /// Whether the ground z = 0 is a barrier. Default true.
    pub ground: bool,
    /// Largest number of obstacle primitives (nearest first) that get a barrier row. Default 8.
    pub max_constraints: usize,
    /// Faces of the polygonal pyramid inscribed in the tilt cone (4 to 32). Default 8.
    pub polytope_faces: usize,
    /// Accepted constraint violation of the QP (m/s²). Default 1e-9.
    pub tolerance: f64,
    /// Weight w of the slack in the fallback QP `min ‖a − a_nom‖² + w σ²` (dimensionless).
    /// Default 1e4.
    pub slack_weight: f64,
    /// Bound A (m/s²) on the acceleration of sensed obstacles beyond what the sensor reports
    /// (zero for piecewise-constant velocities): each obstacle row holds for any acceleration
    /// within it (docs/SAFETY.md, "Manoeuvring obstacles"). An intruder that accelerates harder
    /// (a velocity step) is outside the guarantee, and the truth monitor says so. Default 0.
    pub max_obstacle_accel_mps2: f64,
    /// Latency compensation (s): the filter predicts each sensed obstacle this far ahead at its
    /// sensed velocity; set it to `[sensing] latency_s` when the latency is known. Default 0.
    pub latency_compensation_s: f64,
}

impl FilterConfig {
    /// The barrier's poles `(λ1, λ2)`, `λ1 ≥ λ2 > 0` (s⁻¹): the roots of `s² − k1 s + k0`,
    /// so that `b̈ + k1 ḃ + k0 b = (d/dt + λ2)(d/dt + λ1) b`; `None` when they are not real
    /// (`k1² < 4 k0`, which validation refuses) or the gains are not positive.
    pub fn poles(&self) -> Option<(f64, f64)> {
        let (k0, k1) = (self.k0, self.k1);
        let disc = k1 * k1 - 4.0 * k0;
        let real = k0 > 0.0 && k1 > 0.0 && disc >= 0.0 && disc.is_finite();
        if !real {
            return None;
        }
        let l1 = 0.5 * (k1 + disc.sqrt());
        Some((l1, k0 / l1))
    }

    /// λ1 (1/s), the larger pole: the decay rate of the entry condition `ḃ + λ1 b ≥ 0`
    /// (docs/SAFETY.md §2); NaN without real poles.
    pub fn decay_rate(&self) -> f64 {
        self.poles().map_or(f64::NAN, |p| p.0)
    }

    /// The guarantee's entry condition (docs/SAFETY.md §2, assumption 4) as a speed: a
    /// primitive entering the sensing range `range_m` (m) at closing speed `v + w` (m/s)
    /// starts in the safe set, `ḃ + λ1 b ≥ 0` at `b = range_m − body_radius_m − d_s`, in every
    /// direction when `v + w ≤ λ1 (range_m − body_radius_m − d_s)`, with λ1 the larger pole.
    /// `None` without real poles.
    pub fn entry_speed_mps(&self, range_m: f64, body_radius_m: f64) -> Option<f64> {
        let (l1, _) = self.poles()?;
        Some(l1 * (range_m - body_radius_m - self.safety_distance_m).max(0.0))
    }
}

impl Default for FilterConfig {
    fn default() -> Self {
        FilterConfig {
            k0: 4.0,
            k1: 4.0,
            safety_distance_m: 0.05,
            ground_margin_m: 0.0,
            ground: true,
            max_constraints: 8,
            polytope_faces: 8,
            tolerance: 1e-9,
            slack_weight: 1e4,
            max_obstacle_accel_mps2: 0.0,
            latency_compensation_s: 0.0,
        }
    }
}

/// The vehicle's actuation limits as the filter sees them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuationLimits {
    /// Mass m (kg).
    pub mass: f64,
    /// Smallest thrust T_min (N).
    pub min_thrust: f64,
    /// Largest thrust T_max (N).
    pub max_thrust: f64,
    /// Largest tilt θ_max of the thrust from vertical (rad).
    pub max_tilt: f64,
}

/// What the filter did at one control step (logged per step, summed per flight).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterReport {
    /// The command was changed (some barrier row would have been violated by the nominal one).
    pub active: bool,
    /// The barrier rows and the actuation polytope had no common point (proven by the solver).
    pub infeasible: bool,
    /// The solver could not decide (degenerate rows, [`QpError::NumericalFailure`]): the step is
    /// a fallback step but not an infeasible one, so a flight's `filter_fallback_steps` minus
    /// its `filter_infeasible_steps` counts these (and steps with non-finite data).
    pub numerical_failure: bool,
    /// The command came from the fallback (slack QP, or braking if that failed too).
    pub fallback: bool,
    /// Slack σ of the fallback QP (m/s²); 0 when the hard QP was solved.
    pub slack: f64,
    /// Smallest barrier value b (m) over the rows of this step; +∞ without rows.
    pub min_barrier: f64,
    /// Smallest obstacle barrier `d_i − ρ − d_s` (m) of this step; +∞ without obstacle rows.
    pub min_obstacle_barrier: f64,
    /// The ground barrier `z − h_z − ground_margin` (m) of this step; +∞ without the ground row.
    pub min_ground_barrier: f64,
    /// The safety distance d_s (m) the obstacle rows keep (`safety_distance_m`), for the truth
    /// monitor.
    pub safety_distance_m: f64,
    /// The height (m) the ground row keeps (`ground_margin_m`); NaN without the ground row.
    pub ground_margin_m: f64,
    /// The bound on obstacle acceleration (m/s²) the rows cover (`max_obstacle_accel_mps2`).
    pub obstacle_accel_bound_mps2: f64,
    /// λ1 (1/s): the larger root of `λ² − k1 λ + k0`, the decay rate of the entry condition
    /// `ḃ + λ1 b ≥ 0` (docs/SAFETY.md §2).
    pub decay_rate_per_s: f64,
    /// Number of barrier rows (obstacle primitives plus the ground).
    pub rows: usize,
    /// What the filter added to the nominal desired force, `m (a − a_nom)` (N, world frame);
    /// zero when it did not act. Set by the `+cbf` controllers, which know the mass.
    pub correction: Vec3,
}

impl Default for FilterReport {
    fn default() -> Self {
        FilterReport {
            active: false,
            infeasible: false,
            numerical_failure: false,
            fallback: false,
            slack: 0.0,
            min_barrier: f64::INFINITY,
            min_obstacle_barrier: f64::INFINITY,
            min_ground_barrier: f64::INFINITY,
            safety_distance_m: 0.0,
            ground_margin_m: f64::NAN,
            obstacle_accel_bound_mps2: 0.0,
            decay_rate_per_s: f64::NAN,
            rows: 0,
            correction: Vec3::ZERO,
        }
    }
}

/// The vehicle state the barriers depend on.
#[derive(Clone, Copy, Debug)]
pub struct FilterState<'a> {
    /// Position r (m).
    pub position: Vec3,
    /// Velocity ṙ (m/s).
    pub velocity: Vec3,
    /// Sensed obstacle primitives (the nearest `max_constraints` are used).
    pub primitives: &'a [SensedPrimitive],
    /// External acceleration f_e/m (m/s²) acting besides thrust and gravity (the thesis's
    /// known f_e, or an estimate: see [`SafetyFilter::set_external_margin`]); the rows
    /// constrain the real acceleration `a + f_e/m`.
    pub external_acceleration: Vec3,
}

/// The CBF-QP safety filter for one vehicle.
#[derive(Clone, Debug)]
pub struct SafetyFilter {
    cfg: FilterConfig,
    limits: ActuationLimits,
    /// ρ: radius of the ball about the centre that contains the body (m).
    body_radius: f64,
    /// h_z: half height of the body (m).
    body_half_z: f64,
    /// ρ_xy: half diagonal of the body's footprint (m).
    body_half_xy: f64,
    /// The tilt cone near the ground of the current step, as rows on a (empty above the
    /// height at which the body may tilt by θ_max).
    ground_tilt: Vec<Row<3>>,
    /// The actuation polytope as rows on a.
    polytope: Vec<Row<3>>,
    /// Barrier rows of the current step (reused).
    barrier: Vec<Row<3>>,
    /// Which rows of `barrier` are shared pair rows whose pair yields first in the fallback
    /// ([`PairRow::yield_first`]).
    yielding: Vec<bool>,
    /// All rows of the current QP (reused).
    rows: Vec<Row<3>>,
    /// Robust margin δ (m/s²) on the external acceleration: every row holds for any
    /// `|f_e/m − external_acceleration| ≤ δ`.
    external_margin: f64,
}

/// The attitude's lag (s) behind the commanded tilt that the tilt cone near the ground allows
/// for in a descent: the cone is taken at the height the centre reaches after it. (A corner
/// lagging a cone that shrank at 0.13 m/s overshot by 2 mm, i.e. about 0.015 s; 0.1 s leaves
/// room.)
pub const TILT_LAG_S: f64 = 0.1;

/// The largest tilt θ (rad) from level, at most `max_tilt`, at which a box of half height
/// `half_z` and footprint half diagonal `half_xy` (m), its centre `height` (m) above the ground,
/// keeps its lowest corner at least `margin` (m) above it: a box tilted by θ about a horizontal
/// axis at angle φ has its lowest corner `(|cos φ| h_x + |sin φ| h_y) sin θ + h_z cos θ` below
/// its centre, at most `ρ_xy sin θ + h_z cos θ`, so θ solves `h_z cos θ + ρ_xy sin θ = height −
/// margin` (0 when the level body has no room to spare).
pub fn ground_tilt(half_z: f64, half_xy: f64, height: f64, margin: f64, max_tilt: f64) -> f64 {
    let room = height - margin;
    if room <= half_z {
        return 0.0;
    }
    let r = half_z.hypot(half_xy);
    if room >= r {
        return max_tilt;
    }
    // h_z cos θ + ρ_xy sin θ = r cos(θ − φ), φ = atan2(ρ_xy, h_z): the smaller root.
    let phi = half_xy.atan2(half_z);
    (phi - (room / r).acos()).clamp(0.0, max_tilt)
}

/// The closing speed φ(b) (m/s) a pair at clearance `b` (m) may keep under the braking barrier
/// `h = φ(b) + ḃ`, and its slope φ'(b) (s⁻¹): `λ b` up to `b_s = A/λ²`, then the braking curve
/// `√(2 A b − A²/λ²)` of a pair braking at `accel` = A (m/s²), joined with the same slope at
/// b_s. Riding `h = 0` asks for the relative deceleration `φ φ'`: `λ² b ≤ A` before b_s, A
/// after it, so never more than A, and near contact the approach is exponential at λ
/// (`lambda`, s⁻¹) rather than at full braking, which the attitude's lag would overshoot.
pub fn braking_profile(b: f64, accel: f64, lambda: f64) -> (f64, f64) {
    let bs = accel / (lambda * lambda);
    if b <= bs {
        (lambda * b, lambda)
    } else {
        let phi = (2.0 * accel * b - accel * bs).sqrt();
        (phi, accel / phi)
    }
}

fn arr(v: Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl SafetyFilter {
    /// A filter with parameters `cfg`, limits `limits` and body half extents `body_half` (m).
    pub fn new(cfg: &FilterConfig, limits: ActuationLimits, body_half: Vec3) -> Self {
        let n = cfg.polytope_faces.max(3);
        let kappa = limits.max_tilt.tan() * (std::f64::consts::PI / n as f64).cos();
        let mut polytope = Vec::with_capacity(n + 2);
        for k in 0..n {
            let ang = (2 * k + 1) as f64 * std::f64::consts::PI / n as f64;
            let (s, c) = ang.sin_cos();
            // κ u_z − c_kᵀ u_xy ≥ 0 with u = a + g e3.
            polytope.push(Row {
                normal: [-c, -s, kappa],
                bound: -kappa * GRAVITY,
            });
        }
        let u_min = limits.min_thrust / limits.mass;
        let u_max = limits.max_thrust / limits.mass * limits.max_tilt.cos();
        polytope.push(Row {
            normal: [0.0, 0.0, 1.0],
            bound: u_min - GRAVITY,
        });
        polytope.push(Row {
            normal: [0.0, 0.0, -1.0],
            bound: -(u_max - GRAVITY),
        });
        SafetyFilter {
            cfg: cfg.clone(),
            limits,
            body_radius: body_half.length(),
            body_half_z: body_half.z,
            body_half_xy: body_half.x.hypot(body_half.y),
            ground_tilt: Vec::with_capacity(n),
            polytope,
            barrier: Vec::with_capacity(cfg.max_constraints + 1),
            yielding: Vec::with_capacity(cfg.max_constraints + 1),
            rows: Vec::with_capacity(cfg.max_constraints + n + 3),
            external_margin: 0.0,
        }
    }

    /// Sets the robust margin δ (m/s², ≥ 0; default 0) for an external acceleration known only
    /// to within δ: each barrier row `n_jᵀ (a + f_e/m) + … ≥ 0` must hold for the worst f_e
    /// within δ m of the estimate, i.e. its bound grows by δ (|n_j| = 1; the ground row's
    /// normal is e3). For the momentum observer's bound E (N): δ = E/m (docs/SAFETY.md).
    pub fn set_external_margin(&mut self, margin: f64) {
        self.external_margin = margin.max(0.0);
    }

    /// ρ (m): the body's half diagonal used by the obstacle barriers.
    pub fn body_radius(&self) -> f64 {
        self.body_radius
    }

    /// The commanded acceleration `a_nom` (m/s²) clipped to the true actuation set the way the
    /// attitude layer clips it: thrust floor, tilt cone, thrust ceiling.
    pub fn clip_to_actuation(&self, a_nom: Vec3) -> Vec3 {
        let l = &self.limits;
        let mut u = a_nom + Vec3::Z * GRAVITY;
        u.z = u.z.max(l.min_thrust / l.mass);
        let h = (u.x * u.x + u.y * u.y).sqrt();
        let max_h = u.z * l.max_tilt.tan();
        if h > max_h {
            u.x *= max_h / h;
            u.y *= max_h / h;
        }
        let u_max = l.max_thrust / l.mass;
        let n = u.length();
        if n > u_max {
            u *= u_max / n;
        }
        u - Vec3::Z * GRAVITY
    }

    /// Fills the barrier rows for `state`; returns the smallest barrier value (m).
    /// The barrier rows of this step; returns the smallest obstacle and ground barrier (m).
    fn build_barrier(&mut self, state: &FilterState<'_>) -> (f64, f64) {
        let (k0, k1) = (self.cfg.k0, self.cfg.k1);
        let accel_bound = self.cfg.max_obstacle_accel_mps2;
        self.barrier.clear();
        self.yielding.clear();
        let mut min_b = f64::INFINITY;
        let mut min_ground = f64::INFINITY;
        let reach = self.body_radius + self.cfg.safety_distance_m;
        let ext = state.external_acceleration;
        let margin = self.external_margin;
        for p in state.primitives.iter().take(self.cfg.max_constraints) {
            let b = p.distance - reach;
            let rel = state.velocity - p.velocity;
            let b_dot = p.gradient.dot(rel);
            let curvature = rel.dot(p.hessian * rel);
            min_b = min_b.min(b);
            // A pair's row keeps its extra clearance: its barrier is b − margin.
            let (law, b) = match p.pair {
                Some(PairRow { law, margin_m, .. }) => (Some(law), b - margin_m),
                None => (None, b),
            };
            let mut bound = match law {
                Some(PairLaw::Braking {
                    accel_mps2,
                    approach_rate_per_s,
                    rate_per_s,
                }) => {
                    // A pair's braking barrier h = φ(b) + ḃ (Wang, Ames, Egerstedt, with the
                    // approach near contact exponential): ḣ = φ'(b) ḃ + b̈ ≥ −γ h, shared. Both
                    // vehicles compute the same h from the same b, ḃ; with h ≥ 0 the pair's
                    // demand is at most A, so each half asks at most A/2 (SAFETY.md §2.1).
                    let (phi, slope) = braking_profile(b, accel_mps2, approach_rate_per_s);
                    let h = phi + b_dot;
                    p.gradient.dot(p.acceleration - ext)
                        + p.share * (-curvature - slope * b_dot - rate_per_s * h)
                }
                Some(PairLaw::Exponential) if p.share != 1.0 => {
                    // A pair's row, shared: this vehicle takes `share` of what the pair needs.
                    p.gradient.dot(p.acceleration - ext)
                        + p.share * (-curvature - k1 * b_dot - k0 * b)
                }
                _ => {
                    let mut bound =
                        p.gradient.dot(p.acceleration - ext) - curvature - k1 * b_dot - k0 * b;
                    if accel_bound > 0.0 {
                        // An obstacle acceleration a_i' beyond the sensed one, |a_i' − a_i| ≤ A,
                        // moves b̈ by at most A along the gradient: the row holds for the worst
                        // (SAFETY.md). A pair's shared row leaves the other vehicle's
                        // acceleration to the other vehicle's own share instead.
                        bound += accel_bound;
                    }
                    bound
                }
            };
            if margin > 0.0 {
                // An estimated f_e within E of the real one: the row holds for the worst. The
                // error is this vehicle's own, so a pair's shared row carries all of it.
                bound += margin;
            }
            self.barrier.push(Row {
                normal: arr(p.gradient),
                bound,
            });
            self.yielding.push(p.pair.is_some_and(|r| r.yield_first));
        }
        self.ground_tilt.clear();
        if self.cfg.ground {
            // In a descent the cone shrinks faster than the body levels: the cone is that of
            // the height the centre will have after the attitude's lag TILT_LAG_S.
            let sink = (-state.velocity.z).max(0.0) * TILT_LAG_S;
            let theta = ground_tilt(
                self.body_half_z,
                self.body_half_xy,
                state.position.z - sink,
                self.cfg.ground_margin_m,
                self.limits.max_tilt,
            );
            if theta < self.limits.max_tilt {
                // The pyramid inscribed in the cone of half angle θ(z): κ u_z ≥ c_kᵀ u_xy.
                let n = self.cfg.polytope_faces.max(3);
                let kappa = theta.tan() * (std::f64::consts::PI / n as f64).cos();
                for k in 0..n {
                    let ang = (2 * k + 1) as f64 * std::f64::consts::PI / n as f64;
                    let (s, c) = ang.sin_cos();
                    self.ground_tilt.push(Row {
                        normal: [-c, -s, kappa],
                        bound: -kappa * GRAVITY,
                    });
                }
            }
            let b = state.position.z - self.body_half_z - self.cfg.ground_margin_m;
            min_ground = b;
            let mut bound = -ext.z - k1 * state.velocity.z - k0 * b;
            if margin > 0.0 {
                bound += margin;
            }
            self.barrier.push(Row {
                normal: [0.0, 0.0, 1.0],
                bound,
            });
            self.yielding.push(false);
        }
        (min_b, min_ground)
    }

    /// Filters the nominal commanded acceleration `a_nom` (m/s², world; the thrust's specific
    /// force minus gravity). Returns the acceleration to command and what the filter did.
    ///
    /// The nominal command is returned unchanged (bit for bit) when, clipped to the actuation
    /// limits as the attitude layer would clip it, it satisfies every barrier row.
    pub fn filter(&mut self, state: &FilterState<'_>, a_nom: Vec3) -> (Vec3, FilterReport) {
        let (min_obstacle_barrier, min_ground_barrier) = self.build_barrier(state);
        let mut report = FilterReport {
            min_barrier: min_obstacle_barrier.min(min_ground_barrier),
            min_obstacle_barrier,
            min_ground_barrier,
            safety_distance_m: self.cfg.safety_distance_m,
            ground_margin_m: if self.cfg.ground {
                self.cfg.ground_margin_m
            } else {
                f64::NAN
            },
            obstacle_accel_bound_mps2: self.cfg.max_obstacle_accel_mps2,
            decay_rate_per_s: self.cfg.decay_rate(),
            rows: self.barrier.len(),
            ..FilterReport::default()
        };
        let tol = self.cfg.tolerance;
        let clipped = arr(self.clip_to_actuation(a_nom));
        let satisfied = self.barrier.iter().chain(&self.ground_tilt).all(|r| {
            let s: f64 = (0..3).map(|i| r.normal[i] * clipped[i]).sum();
            s - r.bound >= -tol
        });
        if satisfied {
            return (a_nom, report);
        }
        report.active = true;
        self.rows.clear();
        self.rows.extend_from_slice(&self.barrier);
        self.rows.extend_from_slice(&self.polytope);
        self.rows.extend_from_slice(&self.ground_tilt);
        match project(&arr(a_nom), &self.rows, tol) {
            Ok(p) => return (Vec3::from_array(p.x), report),
            Err(QpError::Infeasible) => report.infeasible = true,
            Err(QpError::NumericalFailure) => report.numerical_failure = true,
            Err(QpError::NonFinite) => {}
        }
        report.fallback = true;
        // Pair rows that yield first take the slack alone while the other rows (the world's
        // obstacles, the ground) and the polytope have a common point; else every row does.
        let first = if self.yielding.iter().any(|&y| y) {
            self.slack_qp(a_nom, true)
        } else {
            None
        };
        match first.or_else(|| self.slack_qp(a_nom, false)) {
            Some((a, slack)) => {
                report.slack = slack;
                (a, report)
            }
            None => {
                report.slack = f64::NAN;
                (
                    self.clip_to_actuation(-state.velocity * self.cfg.k1),
                    report,
                )
            }
        }
    }

    /// The fallback: `min ‖a − a_nom‖² + w σ²` s.t. barrier rows relaxed by σ ≥ 0 and the
    /// polytope, solved as a projection in `(a, √w σ)`. Returns `(a, σ)`. With `yielding_only`
    /// only the rows of pairs that yield first are relaxed; the others stay hard.
    fn slack_qp(&self, a_nom: Vec3, yielding_only: bool) -> Option<(Vec3, f64)> {
        let sw = self.cfg.slack_weight.sqrt();
        let mut rows: Vec<Row<4>> = Vec::with_capacity(
            self.barrier.len() + self.polytope.len() + self.ground_tilt.len() + 1,
        );
        for (r, &y) in self.barrier.iter().zip(&self.yielding) {
            let relaxed = if yielding_only && !y { 0.0 } else { 1.0 / sw };
            rows.push(Row {
                normal: [r.normal[0], r.normal[1], r.normal[2], relaxed],
                bound: r.bound,
            });
        }
        for r in self.polytope.iter().chain(&self.ground_tilt) {
            rows.push(Row {
                normal: [r.normal[0], r.normal[1], r.normal[2], 0.0],
                bound: r.bound,
            });
        }
        rows.push(Row {
            normal: [0.0, 0.0, 0.0, 1.0],
            bound: 0.0,
        });
        let p = project(&[a_nom.x, a_nom.y, a_nom.z, 0.0], &rows, self.cfg.tolerance).ok()?;
        Some((Vec3::new(p.x[0], p.x[1], p.x[2]), (p.x[3] / sw).max(0.0)))
    }

    /// The largest acceleration (m/s²) the actuation polytope gives along the unit direction
    /// `n`: its support `max nᵀa`, over the 2N corners of the frustum (N pyramid corners at the
    /// thrust floor `u_z = T_min/m` and at the ceiling `u_z = (T_max/m) cos θ_max`, at angles
    /// `2kπ/N` and radius `u_z tan θ_max`). A barrier row `nᵀa ≥ c` alone is feasible iff
    /// `c` is at most this (docs/SAFETY.md §2, "Feasibility").
    pub fn available_acceleration(&self, n: Vec3) -> f64 {
        self.corners()
            .map(|a| n.dot(a))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The 2N corners of the actuation polytope (accelerations, m/s²).
    fn corners(&self) -> impl Iterator<Item = Vec3> + '_ {
        let l = &self.limits;
        let faces = self.cfg.polytope_faces.max(3);
        let tan = l.max_tilt.tan();
        let floor = l.min_thrust / l.mass;
        let ceiling = l.max_thrust / l.mass * l.max_tilt.cos();
        (0..faces).flat_map(move |k| {
            let (s, c) = (2.0 * k as f64 * std::f64::consts::PI / faces as f64).sin_cos();
            [floor, ceiling].map(|uz| Vec3::new(c * uz * tan, s * uz * tan, uz - GRAVITY))
        })
    }

    /// True when `a` (m/s²) lies in the actuation polytope (within the tolerance).
    pub fn in_polytope(&self, a: Vec3) -> bool {
        let x = arr(a);
        self.polytope.iter().all(|r| {
            let n = (r.normal[0].powi(2) + r.normal[1].powi(2) + r.normal[2].powi(2)).sqrt();
            let s: f64 = (0..3).map(|i| r.normal[i] * x[i]).sum();
            (s - r.bound) / n >= -1e-7
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat3;

    /// Depth (m) below the centre of the lowest corner of the box `half` at attitude `q`.
    fn lowest_corner(half: Vec3, q: crate::math::Quat) -> f64 {
        let mut depth = f64::NEG_INFINITY;
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let c = q * Vec3::new(sx * half.x, sy * half.y, sz * half.z);
                    depth = depth.max(-c.z);
                }
            }
        }
        depth
    }

    #[test]
    fn within_the_ground_tilt_no_corner_of_the_body_goes_below_the_margin() {
        // GIVEN the default body, tilt limit and a ground margin, at heights from resting on
        // the ground to well clear of it
        let half = Vec3::new(0.175, 0.15, 0.02);
        let (hxy, max_tilt, margin) = (half.x.hypot(half.y), 40f64.to_radians(), 0.01);
        let mut grew = 0.0;
        for h in 0..=60 {
            let z = half.z + margin + 0.005 * h as f64;
            let theta = ground_tilt(half.z, hxy, z, margin, max_tilt);
            assert!(theta >= grew - 1e-12, "the allowed tilt grows with height");
            grew = theta;
            // WHEN the body is tilted by the allowed θ(z) about any horizontal axis, at any yaw
            for j in 0..36 {
                for k in 0..6 {
                    let axis_angle = j as f64 * 10f64.to_radians();
                    let axis = Vec3::new(axis_angle.cos(), axis_angle.sin(), 0.0);
                    let q = crate::math::Quat::from_axis_angle(axis, theta)
                        * crate::math::Quat::from_rotation_z(k as f64);
                    // THEN its lowest corner stays at least the margin above the ground
                    let clearance = z - lowest_corner(half, q);
                    assert!(clearance >= margin - 1e-12, "z {z}, θ {theta}: {clearance}");
                }
            }
        }
        // AND the cone opens fully from h_z cos θ_max + ρ_xy sin θ_max + margin up (0.163 m +
        // margin), and is level at rest
        let full = half.z * max_tilt.cos() + hxy * max_tilt.sin() + margin;
        assert!((ground_tilt(half.z, hxy, full, margin, max_tilt) - max_tilt).abs() < 1e-9);
        assert!(ground_tilt(half.z, hxy, full - 0.01, margin, max_tilt) < max_tilt);
        assert_eq!(
            ground_tilt(half.z, hxy, half.z + margin, margin, max_tilt),
            0.0
        );
    }

    #[test]
    fn on_the_ground_a_sideways_command_is_filtered_to_a_level_climb() {
        // GIVEN the vehicle resting on the ground (centre at h_z) and a nominal command with a
        // sideways part
        let mut f = filter();
        let state = FilterState {
            position: Vec3::new(0.0, 0.0, 0.02),
            velocity: Vec3::ZERO,
            primitives: &[],
            external_acceleration: Vec3::ZERO,
        };
        // WHEN filtered THEN the tilt is taken out (the corners would touch the ground)
        let (a, rep) = f.filter(&state, Vec3::new(3.0, 0.0, 1.0));
        assert!(rep.active && !rep.fallback, "{rep:?}");
        assert!(a.x.abs() < 1e-6 && a.y.abs() < 1e-6, "{a}");
        assert!((a.z - 1.0).abs() < 1e-6, "{a}");
        // AND at 1 m up, the same command passes unchanged
        let high = FilterState {
            position: Vec3::new(0.0, 0.0, 1.0),
            ..state
        };
        let (b, rep) = f.filter(&high, Vec3::new(3.0, 0.0, 1.0));
        assert!(!rep.active, "{rep:?}");
        assert_eq!(b, Vec3::new(3.0, 0.0, 1.0));
    }

    fn filter() -> SafetyFilter {
        SafetyFilter::new(
            &FilterConfig::default(),
            ActuationLimits {
                mass: 0.5,
                min_thrust: 0.05,
                max_thrust: 4.0 * 0.5 * GRAVITY,
                max_tilt: 40f64.to_radians(),
            },
            Vec3::new(0.175, 0.15, 0.02),
        )
    }

    fn wall(distance: f64) -> SensedPrimitive {
        // A wall in +x, `distance` from the centre: outward normal −x.
        SensedPrimitive {
            obstacle: 0,
            part: 0,
            distance,
            gradient: -Vec3::X,
            hessian: Mat3::ZERO,
            velocity: Vec3::ZERO,
            acceleration: Vec3::ZERO,
            share: 1.0,
            pair: None,
        }
    }

    #[test]
    fn a_braking_pair_row_is_feasible_wherever_its_barrier_holds_the_exponential_one_is_not() {
        // GIVEN another vehicle sensed in direction −n (the gradient n points from it to us),
        // closing at the fastest speed the braking barrier admits, ḃ = −0.99 φ(b), with
        // A = 2 × 6 m/s² (the fleet's default; 6.0 ≤ the polytope's least support, 6.01)
        let reach = filter().body_radius() + 0.05;
        let pair = |n: Vec3, b: f64, row: PairRow| SensedPrimitive {
            obstacle: 3,
            part: 0,
            distance: b + reach,
            gradient: n,
            hessian: Mat3::ZERO,
            velocity: Vec3::ZERO,
            acceleration: Vec3::ZERO,
            share: 0.5,
            pair: Some(row),
        };
        let braking = PairRow::new(PairLaw::Braking {
            accel_mps2: 12.0,
            approach_rate_per_s: 6.0,
            rate_per_s: 2.0,
        });
        let mut exponential_infeasible = 0;
        for b in [0.01, 0.1, 0.5, 1.0, 2.0, 2.7] {
            let closing = 0.99 * braking_profile(b, 12.0, 6.0).0;
            for i in 0..200 {
                // Directions spread over the sphere (a Fibonacci lattice).
                let z = 1.0 - (2 * i + 1) as f64 / 200.0;
                let phi = i as f64 * 2.399_963;
                let r = (1.0 - z * z).sqrt();
                let n = Vec3::new(r * phi.cos(), r * phi.sin(), z);
                let state = |prims: &[SensedPrimitive]| -> bool {
                    let s = FilterState {
                        position: Vec3::new(0.0, 0.0, 10.0),
                        velocity: -n * closing,
                        primitives: prims,
                        external_acceleration: Vec3::ZERO,
                    };
                    filter().filter(&s, Vec3::ZERO).1.infeasible
                };
                // THEN this vehicle's half of the braking row always has a solution
                assert!(!state(&[pair(n, b, braking)]), "b {b}, n {n}");
                if state(&[pair(n, b, PairRow::new(PairLaw::Exponential))]) {
                    exponential_infeasible += 1;
                }
            }
        }
        // AND the exponential row at the same states asks for more than the limits give
        assert!(exponential_infeasible > 50, "{exponential_infeasible}");
    }

    #[test]
    fn far_from_obstacles_the_nominal_command_is_unchanged() {
        let mut f = filter();
        let prims = [wall(2.5)];
        let s = FilterState {
            position: Vec3::new(0.0, 0.0, 5.0),
            velocity: Vec3::new(1.0, 0.0, 0.0),
            primitives: &prims,
            external_acceleration: Vec3::ZERO,
        };
        let a = Vec3::new(0.7, -0.3, 0.2);
        let (out, rep) = f.filter(&s, a);
        assert_eq!(out, a);
        assert!(!rep.active && !rep.fallback);
        assert!((rep.min_barrier - (2.5 - f.body_radius() - 0.05)).abs() < 1e-12);
    }

    #[test]
    fn approaching_a_wall_fast_the_filter_brakes_within_the_limits() {
        // GIVEN a wall 0.6 m ahead and 2 m/s towards it WHEN the nominal command accelerates on
        // THEN the filtered one decelerates, satisfies the row and lies in the polytope.
        let mut f = filter();
        let prims = [wall(0.6)];
        let s = FilterState {
            position: Vec3::new(0.0, 0.0, 1.0),
            velocity: Vec3::new(2.0, 0.0, 0.0),
            primitives: &prims,
            external_acceleration: Vec3::ZERO,
        };
        let (out, rep) = f.filter(&s, Vec3::new(1.0, 0.0, 0.0));
        assert!(rep.active && !rep.infeasible);
        assert!(out.x < -1.0, "{out}");
        let b = 0.6 - f.body_radius() - 0.05;
        let row = -out.x + 4.0 * (-2.0) + 4.0 * b;
        assert!(row >= -1e-9, "row {row}");
        assert!(f.in_polytope(out));
    }

    #[test]
    fn an_unsatisfiable_row_triggers_the_reported_slack_fallback() {
        // GIVEN 8 m/s straight at a wall 0.4 m away: the row asks for 31 m/s² of braking, more
        // than full thrust at 40° of tilt gives (23 m/s²)
        // WHEN filtered THEN the hard QP is infeasible, the fallback brakes at the limit and
        // reports a positive slack.
        let mut f = filter();
        let prims = [wall(0.4)];
        let s = FilterState {
            position: Vec3::new(0.0, 0.0, 1.0),
            velocity: Vec3::new(8.0, 0.0, 0.0),
            primitives: &prims,
            external_acceleration: Vec3::ZERO,
        };
        let (out, rep) = f.filter(&s, Vec3::ZERO);
        assert!(rep.infeasible && rep.fallback && rep.active);
        assert!(rep.slack > 0.0);
        assert!(f.in_polytope(out));
        // The strongest braking along −x the polytope allows: (T_max/m) cos θ · tan θ cos(π/8).
        let max_brake =
            4.0 * GRAVITY * 40f64.to_radians().sin() * (std::f64::consts::PI / 8.0).cos();
        assert!(out.x < -0.99 * max_brake, "{out} vs {max_brake}");
    }

    #[test]
    fn a_numerical_failure_falls_back_without_being_counted_infeasible() {
        // GIVEN a wall ahead and a nominal command of 1e308 m/s² (finite, but every step of the
        // projection from it overflows)
        let mut f = filter();
        let prims = [wall(0.5)];
        let s = FilterState {
            position: Vec3::new(0.0, 0.0, 1.0),
            velocity: Vec3::new(1.0, 0.0, 0.0),
            primitives: &prims,
            external_acceleration: Vec3::ZERO,
        };
        // WHEN filtered THEN the solver's failure is typed: a fallback step, flagged as a
        // numerical failure and not as a proof of infeasibility, and the command is finite and
        // within the limits.
        let (out, rep) = f.filter(&s, Vec3::new(1e308, 1e308, -1e308));
        assert!(rep.active && rep.fallback, "{rep:?}");
        assert!(rep.numerical_failure && !rep.infeasible, "{rep:?}");
        assert!(out.is_finite() && f.in_polytope(out), "{out}");
    }

    #[test]
    fn the_polytope_is_inside_the_true_actuation_set() {
        let f = filter();
        let l = f.limits;
        for i in 0..2000 {
            let a = Vec3::new(
                ((i * 37) % 101) as f64 / 101.0 * 30.0 - 15.0,
                ((i * 53) % 97) as f64 / 97.0 * 30.0 - 15.0,
                ((i * 71) % 89) as f64 / 89.0 * 40.0 - 12.0,
            );
            if f.in_polytope(a) {
                let u = a + Vec3::Z * GRAVITY;
                let t = l.mass * u.length();
                assert!(t >= l.min_thrust - 1e-9 && t <= l.max_thrust + 1e-9);
                let tilt = (u.z / u.length()).acos();
                assert!(tilt <= l.max_tilt + 1e-9);
            }
        }
        assert!(f.in_polytope(Vec3::ZERO), "hover is reachable");
    }

    #[test]
    fn the_available_acceleration_is_attained_on_the_polytope_and_nowhere_beyond() {
        // GIVEN the polytope's corners and points all round
        let f = filter();
        // THEN every corner lies in it, so the support over the corners is attained
        for c in f.corners() {
            assert!(f.in_polytope(c), "corner {c}");
        }
        // and no point of it goes further along any direction than the support says
        let dirs: Vec<Vec3> = (0..200)
            .map(|i| {
                let z = 1.0 - (2 * i + 1) as f64 / 200.0;
                let phi = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
                let r = (1.0 - z * z).sqrt();
                Vec3::new(r * phi.cos(), r * phi.sin(), z)
            })
            .collect();
        let mut inside = 0;
        for i in 0..20_000 {
            let a = Vec3::new(
                ((i * 37) % 101) as f64 / 101.0 * 56.0 - 28.0,
                ((i * 53) % 97) as f64 / 97.0 * 56.0 - 28.0,
                ((i * 71) % 89) as f64 / 89.0 * 32.0 - 11.0,
            );
            if f.in_polytope(a) {
                inside += 1;
                for &n in &dirs {
                    assert!(
                        n.dot(a) <= f.available_acceleration(n) + 1e-6,
                        "{a} along {n}"
                    );
                }
            }
        }
        assert!(inside > 1000, "{inside} points inside");
    }
}
