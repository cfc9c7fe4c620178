//! What the vehicle senses of the obstacles: the per-obstacle summary the repulsive forces use
//! and the per-primitive data (distance, gradient, Hessian, velocity, acceleration) the safety
//! filter's barriers need, both optionally late and noisy (`[sensing]`).
//!
//! The sensor model: at time t the vehicle knows each obstacle as it was at `t − latency_s`,
//! displaced by a Gaussian position error (σ = `position_noise_m` per axis) and with a Gaussian
//! velocity error (σ = `velocity_noise_mps` per axis). The errors are drawn per obstacle and
//! per instant from a counter-based generator keyed by the seed, the instant and the obstacle,
//! so every consumer of the sensed data (the repulsive forces, the filter, the replanner) sees
//! the same error without sharing state, and a seed gives bit-identical runs. The safety
//! monitor and the contact detector never see this model: they use the truth.

use crate::math::{Mat3, Vec3};
use crate::perception::{DepthConfig, LidarConfig, MapConfig, PointSensorConfig, SensorModel};
use crate::world::{Motion, Primitive, SensedObstacle, World};
use serde::{Deserialize, Serialize};

/// `[sensing]`: the sensor model and the latency and noise of the obstacle data (defaults:
/// the oracle, exact, no latency).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensingConfig {
    /// Age of the obstacle data (s). Default 0.
    pub latency_s: f64,
    /// Standard deviation of the sensed obstacle position, per axis (m). Default 0.
    pub position_noise_m: f64,
    /// Standard deviation of the sensed obstacle velocity, per axis (m/s). Default 0.
    pub velocity_noise_mps: f64,
    /// Which sensor the controllers, the filter and the replanner see through: `oracle`
    /// (every obstacle in range, exactly, as above), `depth` or `lidar` (points by ray
    /// casting, through the local map: `crate::perception`). Default `oracle`.
    pub model: SensorModel,
    /// The depth camera of `model = "depth"` (`[sensing.depth]`).
    pub depth: DepthConfig,
    /// The LiDAR of `model = "lidar"` (`[sensing.lidar]`).
    pub lidar: LidarConfig,
    /// The local map and the visibility bound of the point sensors (`[sensing.map]`).
    pub map: MapConfig,
}

impl Default for SensingConfig {
    fn default() -> Self {
        SensingConfig {
            latency_s: 0.0,
            position_noise_m: 0.0,
            velocity_noise_mps: 0.0,
            model: SensorModel::Oracle,
            depth: DepthConfig::default(),
            lidar: LidarConfig::default(),
            map: MapConfig::default(),
        }
    }
}

impl SensingConfig {
    /// True when the sensed data equals the truth (the oracle without latency or noise).
    pub fn is_exact(&self) -> bool {
        self.model == SensorModel::Oracle
            && self.latency_s == 0.0
            && self.position_noise_m == 0.0
            && self.velocity_noise_mps == 0.0
    }

    /// The point sensor's part of the config (for `crate::perception::PointSensor::new`).
    pub fn point_sensor(&self) -> PointSensorConfig<'_> {
        PointSensorConfig {
            model: self.model,
            depth: &self.depth,
            lidar: &self.lidar,
            map: &self.map,
            latency_s: self.latency_s,
        }
    }
}

/// One obstacle primitive as the filter senses it, from the vehicle centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensedPrimitive {
    /// Index into [`World::obstacles`].
    pub obstacle: usize,
    /// Index into that obstacle's parts.
    pub part: usize,
    /// Signed distance d (m) from the vehicle centre to the primitive, negative inside.
    pub distance: f64,
    /// Outward unit gradient ∇d.
    pub gradient: Vec3,
    /// Hessian ∇²d (1/m), positive semidefinite outside the (convex) primitive.
    pub hessian: Mat3,
    /// Sensed velocity of the obstacle (m/s).
    pub velocity: Vec3,
    /// Sensed acceleration of the obstacle (m/s²): analytic for periodic motions, zero for the
    /// piecewise-constant-velocity ones (whose velocity steps are not anticipated).
    pub acceleration: Vec3,
    /// The share of the barrier this vehicle takes on, in (0, 1]: 1 for an obstacle, which
    /// does not react; for another vehicle that runs the same filter, the fleet's
    /// responsibility (½: each of the two enforces half of the pair's row, Wang, Ames,
    /// Egerstedt 2017; see [`crate::safety::filter`]).
    pub share: f64,
    /// `Some` for another vehicle of a fleet (a shared pair row, built as said), `None` for an
    /// obstacle.
    pub pair: Option<PairRow>,
}

/// How the filter builds the shared row of a pair of vehicles (`[fleet]`; docs/SAFETY.md §2.1,
/// [`crate::safety::filter`]): the barrier's law, its extra clearance and how it yields when
/// the QP has no solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairRow {
    /// The law (`[fleet] pair_barrier`).
    pub law: PairLaw,
    /// Extra clearance (m) the pair's barrier keeps beyond the filter's d_s
    /// (`[fleet] pair_margin_m`): `b_ij = ‖r_i − r_j‖ − ρ_i − ρ_j − d_s − margin`.
    pub margin_m: f64,
    /// When the QP has no solution, the fallback relaxes the pair rows only, keeping the rows
    /// of the world's obstacles and of the ground hard, as long as that has a solution
    /// (`[fleet] pair_rows_yield_first`): the other vehicle still holds its half of each pair
    /// row, an obstacle or the ground holds nothing.
    pub yield_first: bool,
}

impl PairRow {
    /// A row with `law`, no margin, relaxed like every other row in the fallback.
    pub fn new(law: PairLaw) -> Self {
        PairRow {
            law,
            margin_m: 0.0,
            yield_first: false,
        }
    }
}

/// The law of a pair's shared row ([`PairRow::law`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PairLaw {
    /// The exponential CBF `b̈ + k1 ḃ + k0 b ≥ 0` on `b_ij`, with the filter's k0, k1: the
    /// obstacle rows' law, blind to how hard the two can brake.
    Exponential,
    /// A braking barrier after Wang, Ames, Egerstedt (2017), `h_ij = φ(b_ij) + ḃ_ij` with φ the
    /// closing speed from which the pair, braking at A, stops in time (exponential at λ near
    /// contact, [`crate::safety::filter::braking_profile`]), and the row `ḣ_ij ≥ −γ h_ij`.
    Braking {
        /// A (m/s²): the sum of the two vehicles' braking accelerations.
        accel_mps2: f64,
        /// λ (s⁻¹): the rate of the exponential approach below `b = A/λ²`.
        approach_rate_per_s: f64,
        /// γ (s⁻¹).
        rate_per_s: f64,
    },
}

/// Acceleration (m/s²) of a motion at time `t` (s): `−(2π/P)² d(t)` for a periodic motion, zero
/// between the velocity steps of the others.
pub fn motion_acceleration(m: &Motion, t: f64) -> Vec3 {
    match m {
        Motion::Periodic { period, .. } => {
            let w = std::f64::consts::TAU / period;
            -w * w * m.displacement(t)
        }
        _ => Vec3::ZERO,
    }
}

/// Hessian (1/m) of the signed distance of a convex primitive displaced by `offset` (m) at the
/// point `p` (m), outside or inside it.
///
/// With π the nearest-point map, `∇²d = (I − nnᵀ)(I − Dπ)/d` outside: for a sphere
/// `(I − nnᵀ)/‖p − c‖`; for a box, in its frame, `(Π_S − nnᵀ)/d` with Π_S the projector on the
/// axes where p lies outside the slab (0 on a face, a cylinder's on an edge, a sphere's at a
/// corner); for the vertical cylinder `t tᵀ/ρ_xy` on the mantle (t the horizontal tangent)
/// and `[(I − nnᵀ) − (R/ρ_xy) t tᵀ]/d` at the rim. Inside, the signed distance is that to the
/// nearest face: `(I − nnᵀ)/‖p − c‖` in a sphere (the same formula), `t tᵀ/ρ_xy` in a
/// cylinder where its mantle is nearer than its caps, 0 in a box and near a cylinder's cap.
/// Zero on the sphere's centre and the cylinder's axis, where the distance has a kink.
pub fn primitive_hessian(prim: &Primitive, p: Vec3, offset: Vec3) -> Mat3 {
    let outer = |a: Vec3, b: Vec3| Mat3::from_cols(a * b.x, a * b.y, a * b.z);
    match *prim {
        Primitive::Sphere { center, .. } => {
            let w = p - center - offset;
            let r = w.length();
            if r < 1e-12 {
                return Mat3::ZERO;
            }
            let n = w / r;
            (Mat3::IDENTITY - outer(n, n)) * (1.0 / r)
        }
        Primitive::Cuboid { center, half, yaw } => {
            let (s, c) = yaw.sin_cos();
            let d = p - center - offset;
            let q = Vec3::new(c * d.x + s * d.y, -s * d.x + c * d.y, d.z);
            let w = q - q.clamp(-half, half);
            let dist = w.length();
            if dist < 1e-12 {
                return Mat3::ZERO;
            }
            let n = w / dist;
            let proj = Vec3::new(
                f64::from(w.x != 0.0),
                f64::from(w.y != 0.0),
                f64::from(w.z != 0.0),
            );
            let local = (Mat3::from_diagonal(proj) - outer(n, n)) * (1.0 / dist);
            let rz = Mat3::from_rotation_z(yaw);
            rz * local * rz.transpose()
        }
        Primitive::Cylinder {
            center,
            radius,
            half_height,
        } => {
            let d = p - center - offset;
            let rho = (d.x * d.x + d.y * d.y).sqrt();
            if rho < 1e-12 {
                return Mat3::ZERO;
            }
            let radial = Vec3::new(d.x / rho, d.y / rho, 0.0);
            let t = Vec3::new(-radial.y, radial.x, 0.0);
            let a = rho - radius;
            let b = d.z.abs() - half_height;
            if a > 0.0 && b > 0.0 {
                let axial = if d.z >= 0.0 { Vec3::Z } else { -Vec3::Z };
                let dist = (a * a + b * b).sqrt();
                let n = (radial * a + axial * b) / dist;
                (Mat3::IDENTITY - outer(n, n) - outer(t, t) * (radius / rho)) * (1.0 / dist)
            } else if a >= b {
                // the mantle is the nearest surface (outside beside it, or inside)
                outer(t, t) * (1.0 / rho)
            } else {
                Mat3::ZERO
            }
        }
        Primitive::Mesh(ref m) => m.shape.hessian(p - offset),
    }
}

/// The sensor: a [`SensingConfig`] and the seed of its error stream.
#[derive(Clone, Debug, PartialEq)]
pub struct Sensor {
    /// Latency and noise.
    pub config: SensingConfig,
    /// Seed of the error stream (recorded with the run).
    pub seed: u64,
    /// Prediction (s) applied by [`Sensor::sense_primitives`]: each obstacle is moved forward
    /// at constant sensed acceleration a over this time L, position by `v L + a L²/2` and
    /// velocity by `a L`, to make up for a known latency. Default 0.
    pub lead_s: f64,
}

/// splitmix64: one step of a counter-based generator.
fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Three standard normal numbers for a key (Box–Muller on splitmix64 uniforms).
fn normals(key: u64) -> Vec3 {
    let u = |k: u64| ((splitmix(k) >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let g = |k: u64| {
        let (u1, u2) = (u(k), u(k ^ 0xA5A5_A5A5_A5A5_A5A5));
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    Vec3::new(g(key), g(splitmix(key)), g(splitmix(splitmix(key))))
}

impl Sensor {
    /// A sensor with the given model and seed.
    pub fn new(config: SensingConfig, seed: u64) -> Self {
        Sensor {
            config,
            seed,
            lead_s: 0.0,
        }
    }

    /// The same sensor predicting obstacles `lead_s` (s) ahead in [`Sensor::sense_primitives`].
    pub fn with_lead(mut self, lead_s: f64) -> Self {
        self.lead_s = lead_s;
        self
    }

    /// Sensed displacement error (m) and velocity error (m/s) of obstacle `index` at time `t`
    /// (s): zero-mean normal, with the standard deviations of the config, reproducible from the
    /// seed, the instant and the index. The other vehicles of a fleet are sensed with the errors
    /// of the indices after the world's obstacles.
    pub fn errors(&self, t: f64, index: usize) -> (Vec3, Vec3) {
        let c = &self.config;
        if c.position_noise_m == 0.0 && c.velocity_noise_mps == 0.0 {
            return (Vec3::ZERO, Vec3::ZERO);
        }
        let instant = (t * 1e6).round() as i64 as u64;
        let key = splitmix(self.seed ^ splitmix(instant ^ splitmix(index as u64)));
        (
            normals(key) * c.position_noise_m,
            normals(key ^ 0x5151_5151_5151_5151) * c.velocity_noise_mps,
        )
    }

    /// Sensed displacement (m) and velocity (m/s) of obstacle `index` at time `t` (s).
    pub fn sensed_motion(&self, world: &World, index: usize, t: f64) -> (Vec3, Vec3) {
        let (d, v, _) = self.obstacle_state(world, index, t);
        (d, v)
    }

    /// Sensed displacement (m), velocity (m/s) and acceleration (m/s²) of obstacle `index`.
    fn obstacle_state(&self, world: &World, index: usize, t: f64) -> (Vec3, Vec3, Vec3) {
        let ob = &world.obstacles[index];
        let ts = (t - self.config.latency_s).max(0.0);
        let (dp, dv) = self.errors(t, index);
        (
            ob.motion.displacement(ts) + dp,
            ob.motion.velocity(ts) + dv,
            motion_acceleration(&ob.motion, ts),
        )
    }

    /// Fills `out` with the obstacles sensed within `range` (m) of the vehicle centre `p` (m)
    /// at time `t` (s), as [`World::sense`] does for the truth.
    pub fn sense_obstacles(
        &self,
        world: &World,
        p: Vec3,
        t: f64,
        range: f64,
        out: &mut Vec<SensedObstacle>,
    ) {
        out.clear();
        for (index, ob) in world.obstacles.iter().enumerate() {
            let (offset, velocity, _) = self.obstacle_state(world, index, t);
            let centre = ob.bound_center(0.0) - ob.motion.displacement(0.0) + offset;
            if (p - centre).length() - ob.bound_radius() > range {
                continue;
            }
            let mut best: Option<crate::world::SignedDistance> = None;
            for part in ob.parts() {
                let d = part.signed_distance(p, offset);
                if best.is_none_or(|b| d.distance < b.distance) {
                    best = Some(d);
                }
            }
            if let Some(d) = best.filter(|d| d.distance <= range) {
                out.push(SensedObstacle {
                    index,
                    distance: d.distance,
                    gradient: d.gradient,
                    velocity,
                    displacement: offset,
                });
            }
        }
    }

    /// Fills `out` with the `max` primitives nearest to the vehicle centre `p` (m) among those
    /// within `range` (m) at time `t` (s), nearest first.
    pub fn sense_primitives(
        &self,
        world: &World,
        p: Vec3,
        t: f64,
        range: f64,
        max: usize,
        out: &mut Vec<SensedPrimitive>,
    ) {
        out.clear();
        for (index, ob) in world.obstacles.iter().enumerate() {
            let (mut offset, mut velocity, acceleration) = self.obstacle_state(world, index, t);
            if self.lead_s > 0.0 {
                // Constant-acceleration prediction of the position and the velocity.
                offset += velocity * self.lead_s + acceleration * (0.5 * self.lead_s * self.lead_s);
                velocity += acceleration * self.lead_s;
            }
            let centre = ob.bound_center(0.0) - ob.motion.displacement(0.0) + offset;
            if (p - centre).length() - ob.bound_radius() > range {
                continue;
            }
            for (part, prim) in ob.parts().iter().enumerate() {
                let d = prim.signed_distance(p, offset);
                if d.distance > range {
                    continue;
                }
                out.push(SensedPrimitive {
                    obstacle: index,
                    part,
                    distance: d.distance,
                    gradient: d.gradient,
                    hessian: primitive_hessian(prim, p, offset),
                    velocity,
                    acceleration,
                    share: 1.0,
                    pair: None,
                });
            }
        }
        if out.len() > max {
            out.select_nth_unstable_by(max - 1, |a, b| a.distance.total_cmp(&b.distance));
            out.truncate(max);
        }
        out.sort_unstable_by(|a, b| a.distance.total_cmp(&b.distance));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd_hessian(prim: &Primitive, p: Vec3) -> Mat3 {
        let h = 1e-5;
        let g = |q: Vec3| prim.signed_distance(q, Vec3::ZERO).gradient;
        let col = |e: Vec3| (g(p + e * h) - g(p - e * h)) / (2.0 * h);
        Mat3::from_cols(col(Vec3::X), col(Vec3::Y), col(Vec3::Z))
    }

    #[test]
    fn hessians_match_finite_differences_of_the_gradient() {
        // GIVEN each primitive and points in its face, edge, corner, mantle and rim regions
        // WHEN the analytic Hessian is compared with central differences of ∇d THEN they agree.
        let prims = [
            Primitive::Sphere {
                center: Vec3::new(0.1, -0.2, 1.0),
                radius: 0.4,
            },
            Primitive::Cuboid {
                center: Vec3::new(0.0, 0.0, 1.0),
                half: Vec3::new(0.5, 0.3, 0.4),
                yaw: 0.6,
            },
            Primitive::Cylinder {
                center: Vec3::new(0.0, 0.0, 1.0),
                radius: 0.3,
                half_height: 0.5,
            },
        ];
        let points = [
            Vec3::new(1.3, 0.1, 1.1),
            Vec3::new(0.9, 0.8, 1.05),
            Vec3::new(1.0, 0.9, 1.9),
            Vec3::new(-0.2, 0.05, 2.0),
            Vec3::new(0.7, -0.6, 0.2),
            // inside each: the sphere, the cylinder nearer its mantle and nearer its cap, the
            // box nearer one face
            Vec3::new(0.25, -0.05, 1.15),
            Vec3::new(0.2, 0.12, 1.1),
            Vec3::new(0.05, 0.02, 1.45),
        ];
        for prim in &prims {
            for &p in &points {
                let a = primitive_hessian(prim, p, Vec3::ZERO);
                let f = fd_hessian(prim, p);
                let err = (a - f)
                    .abs()
                    .to_cols_array()
                    .into_iter()
                    .fold(0.0, f64::max);
                assert!(err < 1e-4, "{prim:?} at {p}: {a} vs {f}");
            }
        }
    }

    #[test]
    fn exact_sensing_matches_the_world_query_and_noise_is_reproducible() {
        let w = World::new(vec![crate::world::Obstacle::new(
            "ball",
            vec![Primitive::Sphere {
                center: Vec3::new(2.0, 0.0, 1.0),
                radius: 0.5,
            }],
            false,
            Motion::Linear {
                start_time: 0.0,
                end_time: 10.0,
                velocity: Vec3::new(-1.0, 0.0, 0.0),
            },
        )]);
        let p = Vec3::new(0.0, 0.0, 1.0);
        let (mut truth, mut sensed) = (Vec::new(), Vec::new());
        w.sense(p, 0.5, 3.0, &mut truth);
        Sensor::new(SensingConfig::default(), 1).sense_obstacles(&w, p, 0.5, 3.0, &mut sensed);
        assert_eq!(truth, sensed);
        // GIVEN a 0.2 s latency THEN the ball is seen where it was 0.2 s ago (0.2 m farther).
        let late = Sensor::new(
            SensingConfig {
                latency_s: 0.2,
                ..SensingConfig::default()
            },
            1,
        );
        late.sense_obstacles(&w, p, 0.5, 3.0, &mut sensed);
        assert!((sensed[0].distance - (truth[0].distance + 0.2)).abs() < 1e-12);
        // GIVEN noise THEN the same seed gives the same error and another seed another.
        let noisy = |seed| {
            let s = Sensor::new(
                SensingConfig {
                    position_noise_m: 0.05,
                    ..SensingConfig::default()
                },
                seed,
            );
            let mut out = Vec::new();
            s.sense_obstacles(&w, p, 0.5, 3.0, &mut out);
            out[0].distance
        };
        assert_eq!(noisy(7), noisy(7));
        assert_ne!(noisy(7), noisy(8));
    }

    #[test]
    fn latency_compensation_predicts_velocity_as_well_as_position() {
        // GIVEN a ball swinging with period 2 s (amplitude 1 m, so |a| up to 9.9 m/s²), seen
        // 0.1 s late and predicted 0.1 s ahead
        let w = World::new(vec![crate::world::Obstacle::new(
            "ball",
            vec![Primitive::Sphere {
                center: Vec3::new(2.0, 0.0, 1.0),
                radius: 0.3,
            }],
            false,
            Motion::Periodic {
                amplitude: Vec3::new(0.0, 1.0, 0.0),
                period: 2.0,
                phase: 0.0,
            },
        )]);
        let l = 0.1;
        let sensor = Sensor::new(
            SensingConfig {
                latency_s: l,
                ..SensingConfig::default()
            },
            1,
        )
        .with_lead(l);
        let m = &w.obstacles[0].motion;
        let mut out = Vec::new();
        for k in 0..40 {
            let t = 1.0 + 0.05 * k as f64;
            sensor.sense_primitives(&w, Vec3::new(0.0, 0.0, 1.0), t, 5.0, 8, &mut out);
            // THEN the predicted velocity is the true one to the prediction's own order,
            // |jerk| L²/2 (here π³ × 0.005 = 0.16 m/s), not the stale velocity's |a| L (up
            // to 1 m/s)
            let err = (out[0].velocity - m.velocity(t)).length();
            let jerk = (std::f64::consts::PI).powi(3);
            assert!(
                err <= jerk * l * l / 2.0 + 1e-9,
                "t = {t}: velocity error {err}"
            );
        }
    }

    #[test]
    fn position_noise_has_the_configured_spread() {
        let s = Sensor::new(
            SensingConfig {
                position_noise_m: 0.1,
                ..SensingConfig::default()
            },
            3,
        );
        let n = 4000;
        let (mut sum, mut sq) = (0.0, 0.0);
        for k in 0..n {
            let e = s.errors(k as f64 * 0.005, 0).0.x;
            sum += e;
            sq += e * e;
        }
        let mean = sum / n as f64;
        let sd = (sq / n as f64 - mean * mean).sqrt();
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((sd - 0.1).abs() < 0.01, "sd {sd}");
    }
}
