//! Moving points: clusters of the map's points not yet at rest, tracked from scan to scan
//! with a velocity estimate, so the safety filter can treat a moving obstacle it only sees as
//! points as moving (docs/SAFETY.md §2.2, "Moving obstacles").
//!
//! A surface that moves enters voxels the map held no point in, so its points are never at
//! rest ([`super::MapPoint::settled`]). Each delivered scan, the points it hit that are not at
//! rest are grouped into clusters (voxels that touch, 26-neighbourhood), and each cluster's
//! centroid is matched to the nearest track predicted to within the gate
//! `v̄ Δt + 3 voxels` (v̄ the speed bound `[sensing.map] obstacle_speed_mps`). A matched track's
//! velocity is the centroid's displacement over the time between the scans, averaged with its
//! previous estimate (weight ½) and held to at most v̄. A track is *confirmed* from its third
//! sighting (two displacements); until then its points are taken as approaching the vehicle at
//! v̄, the bound, which is what any point not yet at rest gets without a track.

use crate::math::Vec3;

/// One tracked cluster.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Track {
    /// Identifier, unique within the map (never reused).
    pub id: u32,
    /// Centroid of the cluster at its last sighting (m, world).
    pub centroid: Vec3,
    /// Estimated velocity (m/s, world), at most v̄ in length.
    pub velocity: Vec3,
    /// Time of the last sighting (s).
    pub seen: f64,
    /// Sightings so far.
    pub sightings: u32,
}

impl Track {
    /// Whether the velocity comes from at least two displacements.
    pub fn confirmed(&self) -> bool {
        self.sightings >= 3
    }
}

/// Time (s) a track is kept without a sighting.
const TRACK_MEMORY_S: f64 = 0.5;

/// The tracks of one map.
#[derive(Clone, Debug, Default)]
pub struct Tracker {
    tracks: Vec<Track>,
    next_id: u32,
    /// Scratch: whether each track was matched this scan.
    taken: Vec<bool>,
}

impl Tracker {
    /// The current tracks.
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// The track with identifier `id`, if it is still kept.
    pub fn get(&self, id: u32) -> Option<&Track> {
        self.tracks.iter().find(|t| t.id == id)
    }

    /// Matches the clusters of a scan at time `t` (s), given by their centroids (m), to the
    /// tracks: returns each cluster's track identifier (a new track for a cluster no track
    /// predicts within the gate). `speed` is the bound v̄ (m/s), `voxel` the map's voxel (m).
    pub fn update(&mut self, centroids: &[Vec3], t: f64, speed: f64, voxel: f64) -> Vec<u32> {
        self.tracks.retain(|k| t - k.seen <= TRACK_MEMORY_S);
        self.taken.clear();
        self.taken.resize(self.tracks.len(), false);
        let mut ids = Vec::with_capacity(centroids.len());
        for &c in centroids {
            let mut best: Option<(f64, usize)> = None;
            for (i, k) in self.tracks.iter().enumerate() {
                if self.taken[i] || k.seen >= t {
                    continue;
                }
                let dt = t - k.seen;
                let gate = speed * dt + 3.0 * voxel;
                let predicted = k.centroid + k.velocity * dt;
                let d = (c - predicted).length();
                if d <= gate && best.is_none_or(|(b, _)| d < b) {
                    best = Some((d, i));
                }
            }
            match best {
                Some((_, i)) => {
                    self.taken[i] = true;
                    let k = &mut self.tracks[i];
                    let dt = t - k.seen;
                    let raw = (c - k.centroid) / dt;
                    let v = if k.sightings == 1 {
                        raw
                    } else {
                        (k.velocity + raw) * 0.5
                    };
                    let s = v.length();
                    k.velocity = if s > speed { v * (speed / s) } else { v };
                    k.centroid = c;
                    k.seen = t;
                    k.sightings += 1;
                    ids.push(k.id);
                }
                None => {
                    let id = self.next_id;
                    self.next_id = self.next_id.wrapping_add(1);
                    self.tracks.push(Track {
                        id,
                        centroid: c,
                        velocity: Vec3::ZERO,
                        seen: t,
                        sightings: 1,
                    });
                    self.taken.push(true);
                    ids.push(id);
                }
            }
        }
        ids
    }
}

/// Groups voxel keys into clusters of touching voxels (26-neighbourhood). `keys` must be
/// sorted; returns for each key its cluster's index, clusters numbered in the order of their
/// first key.
pub fn cluster(keys: &[[i32; 3]]) -> (Vec<usize>, usize) {
    let n = keys.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for i in 0..n {
        let k = keys[i];
        // Each touching pair once: the neighbours after k in the keys' order.
        for dx in 0..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if dx == 0 && (dy < 0 || (dy == 0 && dz <= 0)) {
                        continue;
                    }
                    let q = [k[0] + dx, k[1] + dy, k[2] + dz];
                    if let Ok(j) = keys.binary_search(&q) {
                        let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                        if a != b {
                            parent[a.max(b)] = a.min(b);
                        }
                    }
                }
            }
        }
    }
    let mut label = vec![usize::MAX; n];
    let mut out = vec![0; n];
    let mut count = 0;
    for (i, o) in out.iter_mut().enumerate() {
        let r = root(&mut parent, i);
        if label[r] == usize::MAX {
            label[r] = count;
            count += 1;
        }
        *o = label[r];
    }
    (out, count)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn touching_voxels_form_one_cluster_and_apart_two() {
        let mut keys = vec![[0, 0, 0], [1, 1, 1], [2, 2, 1], [5, 0, 0], [5, 1, -1]];
        keys.sort();
        let (labels, n) = cluster(&keys);
        assert_eq!(n, 2);
        assert_eq!(labels, vec![0, 0, 0, 1, 1]);
    }

    #[test]
    fn a_cluster_moving_steadily_gets_its_velocity_within_the_bound() {
        let mut tr = Tracker::default();
        let v = Vec3::new(-1.0, 0.5, 0.0);
        let mut id = None;
        for k in 0..5 {
            let t = 0.1 * k as f64;
            let ids = tr.update(&[Vec3::new(3.0, 0.0, 1.0) + v * t], t, 2.0, 0.1);
            assert!(id.is_none_or(|i| i == ids[0]), "the same track");
            id = Some(ids[0]);
        }
        let k = tr.get(id.unwrap()).unwrap();
        assert!(k.confirmed());
        assert!((k.velocity - v).length() < 1e-9, "{:?}", k.velocity);
        // Faster than the bound: held to it.
        let mut fast = Tracker::default();
        for k in 0..4 {
            let t = 0.1 * k as f64;
            fast.update(&[Vec3::new(0.1 * k as f64, 0.0, 0.0)], t, 0.5, 0.1);
        }
        assert!((fast.tracks()[0].velocity.length() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn a_cluster_beyond_the_gate_starts_a_new_track() {
        let mut tr = Tracker::default();
        let a = tr.update(&[Vec3::ZERO], 0.0, 1.0, 0.1)[0];
        let b = tr.update(&[Vec3::new(2.0, 0.0, 0.0)], 0.1, 1.0, 0.1)[0];
        assert_ne!(a, b);
        assert_eq!(tr.tracks().len(), 2);
    }
}
