//! Ray patterns and scans: what one depth frame or LiDAR sweep measures, by ray casting
//! ([`crate::world::RayScene`]) with range noise and dropout.

use super::config::{DepthConfig, LidarConfig, Mount};
use crate::math::{quat_from_rpy, Mat3, Quat, Vec3};
use crate::world::{RayScene, World};

/// What one ray measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Return {
    /// A surface of an obstacle at this range (m, noisy).
    Obstacle(f64),
    /// The ground at this range (m, noisy).
    Ground(f64),
    /// Nothing up to the maximum range: free that far.
    Free,
    /// No data: a dropout, or a surface nearer than the minimum range.
    None,
}

/// The geometry of a sensor: its rays (unit, sensor frame), range limits and mount.
#[derive(Clone, Debug, PartialEq)]
pub struct RayPattern {
    /// Ray directions in the sensor frame (unit; x forward, y left, z up).
    pub dirs: Vec<Vec3>,
    /// Shortest range (m).
    pub min_range: f64,
    /// Longest range (m).
    pub max_range: f64,
    /// σ of the range error (m) is `noise_const + noise_r2 · r²`.
    pub noise_const: f64,
    /// See `noise_const` (1/m).
    pub noise_r2: f64,
    /// Probability of no return.
    pub dropout: f64,
    /// Mount position on the body (m).
    pub mount_position: Vec3,
    /// Mount attitude, body → sensor.
    pub mount_attitude: Quat,
    /// Time between frames (s).
    pub period: f64,
    /// How rays are indexed, for projecting a point back into a scan.
    pub layout: Layout,
}

/// How a pattern's rays are laid out, to find the ray nearest to a direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Layout {
    /// A pinhole image, row-major: `width × height`, focal lengths `fx, fy` (pixels).
    Pinhole {
        /// Columns.
        width: usize,
        /// Rows.
        height: usize,
        /// Horizontal focal length (pixels).
        fx: f64,
        /// Vertical focal length (pixels).
        fy: f64,
    },
    /// Beams × columns, row-major by beam: elevations from `e0` by `de`, azimuths from `a0` by
    /// `da` (rad).
    Spherical {
        /// Beams.
        beams: usize,
        /// Columns.
        columns: usize,
        /// Lowest elevation (rad).
        e0: f64,
        /// Elevation step (rad).
        de: f64,
        /// First azimuth (rad).
        a0: f64,
        /// Azimuth step (rad).
        da: f64,
    },
}

fn mount(m: &Mount) -> (Vec3, Quat) {
    let [r, p, y] = m.rpy_deg.map(f64::to_radians);
    (Vec3::from_array(m.position), quat_from_rpy(r, p, y))
}

impl RayPattern {
    /// The pinhole camera of `c`: ray (i, j) through the centre of pixel column i, row j
    /// (rows top to bottom), `[1, −(i + ½ − W/2)/f_x, −(j + ½ − H/2)/f_y]` normalised, with
    /// `f_x = (W/2)/tan(hfov/2)` (the ray set of Open3D's pinhole cameras).
    pub fn depth(c: &DepthConfig) -> RayPattern {
        let (w, h) = (c.width, c.height);
        let fx = (w as f64 / 2.0) / (c.hfov_deg.to_radians() / 2.0).tan();
        let fy = (h as f64 / 2.0) / (c.vfov_deg.to_radians() / 2.0).tan();
        let mut dirs = Vec::with_capacity(w * h);
        for j in 0..h {
            for i in 0..w {
                let u = i as f64 + 0.5 - w as f64 / 2.0;
                let v = j as f64 + 0.5 - h as f64 / 2.0;
                dirs.push(Vec3::new(1.0, -u / fx, -v / fy).normalize());
            }
        }
        let (mount_position, mount_attitude) = mount(&c.mount);
        RayPattern {
            dirs,
            min_range: c.min_range_m,
            max_range: c.max_range_m,
            noise_const: 0.0,
            noise_r2: c.noise_at_1m_m,
            dropout: c.dropout,
            mount_position,
            mount_attitude,
            period: 1.0 / c.rate_hz,
            layout: Layout::Pinhole {
                width: w,
                height: h,
                fx,
                fy,
            },
        }
    }

    /// The LiDAR of `c`: beam k at elevation `min + k (max − min)/(beams − 1)`, column c at
    /// azimuth `−hfov/2 + (c + ½) hfov/columns`.
    pub fn lidar(c: &LidarConfig) -> RayPattern {
        let e0 = c.min_elevation_deg.to_radians();
        let de = if c.beams > 1 {
            (c.max_elevation_deg - c.min_elevation_deg).to_radians() / (c.beams - 1) as f64
        } else {
            0.0
        };
        let da = c.hfov_deg.to_radians() / c.columns as f64;
        let a0 = -c.hfov_deg.to_radians() / 2.0 + 0.5 * da;
        let mut dirs = Vec::with_capacity(c.beams * c.columns);
        for k in 0..c.beams {
            let e = e0 + de * k as f64;
            for col in 0..c.columns {
                let a = a0 + da * col as f64;
                dirs.push(Vec3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin()));
            }
        }
        let (mount_position, mount_attitude) = mount(&c.mount);
        RayPattern {
            dirs,
            min_range: c.min_range_m,
            max_range: c.max_range_m,
            noise_const: c.noise_m,
            noise_r2: 0.0,
            dropout: c.dropout,
            mount_position,
            mount_attitude,
            period: 1.0 / c.rate_hz,
            layout: Layout::Spherical {
                beams: c.beams,
                columns: c.columns,
                e0,
                de,
                a0,
                da,
            },
        }
    }

    /// The ray nearest to direction `d` (unit, sensor frame), if `d` is within the pattern's
    /// field of view.
    #[inline]
    pub fn ray_towards(&self, d: Vec3) -> Option<usize> {
        match self.layout {
            Layout::Pinhole {
                width,
                height,
                fx,
                fy,
            } => {
                if d.x <= 1e-9 {
                    return None;
                }
                let u = -d.y / d.x * fx + width as f64 / 2.0;
                let v = -d.z / d.x * fy + height as f64 / 2.0;
                if !(u >= 0.0 && v >= 0.0 && u < width as f64 && v < height as f64) {
                    return None;
                }
                Some(v as usize * width + u as usize)
            }
            Layout::Spherical {
                beams,
                columns,
                e0,
                de,
                a0,
                da,
            } => {
                let e = d.z.clamp(-1.0, 1.0).asin();
                let k = if beams > 1 {
                    ((e - e0) / de).round()
                } else {
                    0.0
                };
                if !(k >= 0.0 && k < beams as f64) || (e - (e0 + de * k)).abs() > de.max(1e-3) {
                    return None;
                }
                let a = d.y.atan2(d.x);
                let mut c = ((a - a0) / da).round();
                let full = (da * columns as f64 - std::f64::consts::TAU).abs() < 1e-9;
                if full {
                    c = c.rem_euclid(columns as f64);
                }
                if !(c >= 0.0 && c < columns as f64) {
                    return None;
                }
                Some(k as usize * columns + c as usize)
            }
        }
    }
}

/// splitmix64: one step of a counter-based generator.
fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform number in (0, 1) from a key.
fn uniform(key: u64) -> f64 {
    ((splitmix(key) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

/// One frame or sweep: where the sensor was, when, and what each ray returned.
#[derive(Clone, Debug, PartialEq)]
pub struct Scan {
    /// Time the scan was taken (s).
    pub t: f64,
    /// Sensor origin (m, world).
    pub origin: Vec3,
    /// Sensor attitude (sensor → world).
    pub attitude: Mat3,
    /// One return per ray of the pattern.
    pub returns: Vec<Return>,
}

impl Scan {
    /// An empty scan, to be filled by [`Scan::take`].
    pub fn empty() -> Scan {
        Scan {
            t: f64::NEG_INFINITY,
            origin: Vec3::ZERO,
            attitude: Mat3::IDENTITY,
            returns: Vec::new(),
        }
    }

    /// Takes scan number `index` of `pattern` at time `t` (s) from a body at `position` (m)
    /// with `attitude`: every ray cast in `scene` (made of `world`), its range perturbed by a
    /// Gaussian of σ(r) and dropped with the pattern's probability, from a generator keyed by
    /// `seed`, `index` and the ray, so a seed gives the same scan.
    #[allow(clippy::too_many_arguments)]
    pub fn take(
        &mut self,
        pattern: &RayPattern,
        scene: &RayScene,
        world: &World,
        position: Vec3,
        attitude: Quat,
        t: f64,
        seed: u64,
        index: u64,
    ) {
        let rot = Mat3::from_quat(attitude * pattern.mount_attitude);
        self.t = t;
        self.origin = position + attitude * pattern.mount_position;
        self.attitude = rot;
        self.returns.clear();
        let key0 = splitmix(seed ^ splitmix(index.wrapping_add(0x5EED)));
        let noisy = pattern.noise_const > 0.0 || pattern.noise_r2 > 0.0;
        let dropped = |k: usize| {
            let key = splitmix(key0 ^ k as u64);
            (key, pattern.dropout > 0.0 && uniform(key) < pattern.dropout)
        };
        // The rays not dropped, cast together from the one origin (the same hits as one by
        // one, `RayScene::cast_bundle`).
        let dirs: Vec<Vec3> = pattern
            .dirs
            .iter()
            .enumerate()
            .filter(|&(k, _)| !dropped(k).1)
            .map(|(_, d)| rot * *d)
            .collect();
        let mut hits = vec![None; dirs.len()];
        scene.cast_bundle(world, self.origin, &dirs, pattern.max_range, t, &mut hits);
        let mut hits = hits.into_iter();
        for k in 0..pattern.dirs.len() {
            let (key, dropped) = dropped(k);
            if dropped {
                self.returns.push(Return::None);
                continue;
            }
            let r = match hits.next().expect("one hit per ray not dropped") {
                None => {
                    self.returns.push(Return::Free);
                    continue;
                }
                Some(h) => (h.t, h.obstacle.is_some()),
            };
            let mut range = r.0;
            if noisy {
                let s = pattern.noise_const + pattern.noise_r2 * range * range;
                let (u1, u2) = (uniform(key ^ 0xA5A5), uniform(key ^ 0x5A5A));
                range += s * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
            }
            self.returns.push(if range < pattern.min_range {
                Return::None
            } else if range >= pattern.max_range {
                Return::Free
            } else if r.1 {
                Return::Obstacle(range)
            } else {
                Return::Ground(range)
            });
        }
    }

    /// The world direction of ray `k` of `pattern` in this scan.
    pub fn direction(&self, pattern: &RayPattern, k: usize) -> Vec3 {
        self.attitude * pattern.dirs[k]
    }
}
