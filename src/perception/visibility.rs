//! The observed free distance along a horizontal motion ([`super::map::free_distance`]),
//! answered from an index of the newest scan's rays by azimuth: the visibility bound asks it at
//! every control step (200 Hz), the scan changes at the sensor's rate (10–30 Hz), and only the
//! rays within the cone about the motion count — a few hundred of a sweep's thousands.
//!
//! A ray d is within the cone (half-angle γ) of a horizontal unit direction u when
//! `d · u ≥ cos γ`. Since `d · u = |d_h| cos Δψ` (d_h the horizontal part of d, Δψ the azimuth
//! between them), such a ray has `|d_h| ≥ cos γ` and `|Δψ| ≤ γ`: the index keeps the rays with
//! `|d_h| ≥ cos γ` in azimuth bins, and a query reads the bins within `γ` of u's azimuth and
//! applies the very test of [`super::map::free_distance`] to each ray there. The answer is that
//! function's to the bit (the same directions, the same test, a minimum does not depend on the
//! order); `tests` check it.

use super::scan::{RayPattern, Return, Scan};
use crate::math::Vec3;
use std::f64::consts::{PI, TAU};

/// Azimuth bins of the index (2π / 256 ≈ 1.4° each).
const BINS: usize = 256;

/// Margin (unitless) on the kept rays' horizontal part, far above the rounding of the
/// products (≈ 1e-16).
const MARGIN: f64 = 1e-9;

/// Margin (rad) on a query's azimuth window: a rounding ε of `d · u` moves the angle it
/// implies by up to √(2ε) ≈ 1.5e-8 rad where the cone is narrowest.
const MARGIN_AZIMUTH: f64 = 1e-6;

/// One ray of the index: its world direction and its horizontal range (m).
#[derive(Clone, Copy, Debug)]
struct Ray {
    dir: Vec3,
    horizontal: f64,
}

/// The rays of one scan that can lie within a cone about a horizontal direction, by azimuth.
#[derive(Clone, Debug, Default)]
pub struct FreeIndex {
    /// cos γ of the cone the index was built for.
    cos: f64,
    /// Half-angle γ (rad).
    cone: f64,
    /// `start[b]..start[b + 1]` are bin b's rays in `rays`.
    start: Vec<u32>,
    rays: Vec<Ray>,
    /// Scratch: the kept rays in the scan's order, with their bins.
    kept: Vec<(Ray, u16)>,
}

/// The bin of azimuth `a` (rad, in [−π, π]).
fn bin(a: f64) -> usize {
    (((a + PI) / TAU * BINS as f64) as usize).min(BINS - 1)
}

impl FreeIndex {
    /// Builds the index of `scan` (rays of `pattern`) for cones of half-angle `cone` (rad).
    pub fn build(&mut self, scan: &Scan, pattern: &RayPattern, cone: f64) {
        self.cone = cone;
        self.cos = cone.cos();
        self.kept.clear();
        let mut count = [0u32; BINS + 1];
        let keep = self.cos - MARGIN;
        for (k, r) in scan.returns.iter().enumerate() {
            // As in `free_distance`: the ground is left out, no data counts as the minimum
            // range, nothing as the maximum.
            let range = match *r {
                Return::Obstacle(x) => x,
                Return::Free => pattern.max_range,
                Return::None => pattern.min_range,
                Return::Ground(_) => continue,
            };
            let d = scan.direction(pattern, k);
            let h = (d.x * d.x + d.y * d.y).sqrt();
            if h < keep {
                continue;
            }
            let b = bin(d.y.atan2(d.x));
            count[b + 1] += 1;
            self.kept.push((
                Ray {
                    dir: d,
                    horizontal: range * h,
                },
                b as u16,
            ));
        }
        for b in 0..BINS {
            count[b + 1] += count[b];
        }
        self.start.clear();
        self.start.extend_from_slice(&count);
        self.rays.clear();
        self.rays.resize(
            self.kept.len(),
            Ray {
                dir: Vec3::ZERO,
                horizontal: 0.0,
            },
        );
        // Counting sort by bin, keeping the scan's order within a bin.
        let mut next = count;
        for &(ray, b) in &self.kept {
            let b = b as usize;
            self.rays[next[b] as usize] = ray;
            next[b] += 1;
        }
    }

    /// The observed free distance (m) along the horizontal unit direction `u`: exactly
    /// [`super::map::free_distance`]`(scan, pattern, u, cone)` of the scan and cone the index
    /// was built of.
    pub fn free_distance(&self, u: Vec3) -> f64 {
        let mut best = f64::INFINITY;
        let mut any = false;
        let mut visit = |b: usize| {
            for r in &self.rays[self.start[b] as usize..self.start[b + 1] as usize] {
                if r.dir.dot(u) < self.cos {
                    continue;
                }
                any = true;
                best = best.min(r.horizontal);
            }
        };
        let half = self.cone + MARGIN_AZIMUTH;
        if half * 2.0 >= TAU - TAU / BINS as f64 || u.z != 0.0 {
            (0..BINS).for_each(&mut visit);
        } else {
            let a = u.y.atan2(u.x);
            let lo = (((a - half + PI) / TAU) * BINS as f64).floor() as i64;
            let hi = (((a + half + PI) / TAU) * BINS as f64).floor() as i64;
            for j in lo..=hi {
                visit(j.rem_euclid(BINS as i64) as usize);
            }
        }
        if any {
            best
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::config::{DepthConfig, LidarConfig};
    use super::super::map::free_distance;
    use super::*;
    use crate::math::{quat_from_rpy, Mat3};
    use rand::{RngExt, SeedableRng};

    /// WHEN scans of a camera and of LiDARs (a 360° sweep and a partial one) with random
    /// attitudes (level, pitched, rolled, upside down) and random returns (obstacles, ground,
    /// free, no data) are indexed for cones from 0° to 90°
    /// THEN the free distance along every horizontal direction (random ones, the axes, the
    /// bins' edges) equals `free_distance` to the bit.
    #[test]
    fn the_index_answers_as_the_scan_does_to_the_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let partial = LidarConfig {
            hfov_deg: 120.0,
            ..LidarConfig::default()
        };
        let patterns = [
            RayPattern::depth(&DepthConfig::default()),
            RayPattern::lidar(&LidarConfig::default()),
            RayPattern::lidar(&partial),
        ];
        let mut index = FreeIndex::default();
        let mut checked = 0;
        for pattern in &patterns {
            for s in 0..40 {
                let (r, p, y) = match s % 4 {
                    0 => (0.0, 0.0, rng.random_range(-PI..PI)),
                    1 => (0.0, rng.random_range(-0.6..0.6), rng.random_range(-PI..PI)),
                    2 => (
                        rng.random_range(-PI..PI),
                        rng.random_range(-1.5..1.5),
                        rng.random_range(-PI..PI),
                    ),
                    _ => (PI, 0.0, rng.random_range(-PI..PI)),
                };
                let returns = (0..pattern.dirs.len())
                    .map(|_| match rng.random_range(0..4) {
                        0 => Return::Obstacle(rng.random_range(0.2..5.0)),
                        1 => Return::Ground(rng.random_range(0.2..5.0)),
                        2 => Return::Free,
                        _ => Return::None,
                    })
                    .collect();
                let scan = Scan {
                    t: 0.0,
                    origin: Vec3::new(1.0, 2.0, 1.0),
                    attitude: Mat3::from_quat(quat_from_rpy(r, p, y)),
                    returns,
                };
                let cone = [0.0f64, 1.0, 10.0, 30.0, 89.0, 90.0][s % 6].to_radians();
                let cone = if s % 7 == 0 {
                    rng.random_range(0.0..90.0f64).to_radians()
                } else {
                    cone
                };
                index.build(&scan, pattern, cone);
                let mut dirs: Vec<f64> = (0..60).map(|_| rng.random_range(-PI..PI)).collect();
                dirs.extend((0..8).map(|k| k as f64 * PI / 4.0 - PI));
                dirs.extend((0..BINS).map(|b| b as f64 * TAU / BINS as f64 - PI));
                for a in dirs {
                    let u = Vec3::new(a.cos(), a.sin(), 0.0);
                    let want = free_distance(&scan, pattern, u, cone);
                    let got = index.free_distance(u);
                    assert_eq!(
                        got.to_bits(),
                        want.to_bits(),
                        "cone {cone} azimuth {a}: {got} against {want}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 30_000);
    }
}
