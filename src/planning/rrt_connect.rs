//! RRT-Connect for a point robot — thesis Algorithm 1 (§5.1), Kuffner & LaValle 2000.
//!
//! Two trees are grown, `T_a` rooted at the start and `T_b` rooted at the goal. Each iteration
//! draws a sample `q_rand` (uniform in the [`Bounds`], or with probability
//! [`PlannerConfig::goal_bias`] the root of the other tree), EXTENDs `T_a` one step of at most
//! [`PlannerConfig::range`] towards it and, if that added a vertex `q_new`, CONNECTs `T_b` to
//! `q_new` (repeated EXTEND until it reaches `q_new` or is trapped). When CONNECT reaches, the
//! two tree branches form the path; otherwise the trees swap roles and the loop repeats, for at
//! most [`PlannerConfig::max_iterations`] (`k_max`) iterations.
//!
//! The sampler is a ChaCha8 generator seeded from [`PlannerConfig::seed`] only, so the same
//! seed, world and query give a bit-identical [`Plan`].

use std::time::Instant;

use kiddo::{MutableKdTree, SquaredEuclidean};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::shortcut::{path_length, shortcut};
use super::validity::segment_valid;
use super::{Bounds, ClearanceQuery};
use crate::math::{rotation_from_rpy, Mat3, Vec3};

/// Tuning of [`rrt_connect()`] (thesis Algorithm 1, §5.1).
///
/// Deserializes from a table where every field is optional (missing fields take the
/// [`Default`] value) and unknown fields are rejected. Check it with
/// [`PlannerConfig::validate`] (which [`rrt_connect()`] also calls).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerConfig {
    /// Maximum EXTEND step (m): a new vertex is at most this far from its parent. Finite, > 0.
    /// Default 0.5 m.
    pub range: f64,
    /// Obstacle inflation (m): a point is valid when its clearance is at least this.
    /// Finite, >= 0. Default 0.3 m.
    pub margin: f64,
    /// Collision-check step and tolerance of [`segment_valid`] (m). Finite, at least
    /// [`MIN_RESOLUTION`] (0.1 mm) and <= `range`. Default 0.02 m.
    pub resolution: f64,
    /// `k_max`: maximum number of iterations of the main loop. >= 1. Default 20000.
    pub max_iterations: usize,
    /// Wall-clock limit (s) on the search: when the trees have not connected after this long,
    /// planning fails with [`PlanError::TimeLimit`] whatever `max_iterations` says. Finite,
    /// positive. Default 10 s. Only a run that hits it depends on the machine; every plan that is
    /// returned is still bit-identical for a seed.
    pub max_time_s: f64,
    /// Seed of the ChaCha8 sampler; the same seed gives a bit-identical plan. Default 0.
    pub seed: u64,
    /// Whether to post-process the raw path with [`shortcut`]. Default true.
    pub shortcut: bool,
    /// Probability in `[0, 1)` of sampling the other tree's root instead of a uniform point.
    /// Default 0.05.
    pub goal_bias: f64,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            range: 0.5,
            margin: 0.3,
            resolution: 0.02,
            max_iterations: 20_000,
            max_time_s: 10.0,
            seed: 0,
            shortcut: true,
            goal_bias: 0.05,
        }
    }
}

impl PlannerConfig {
    /// Checks every field against its allowed range.
    ///
    /// # Errors
    /// [`PlanError::InvalidConfig`] naming the first offending field and what is allowed:
    /// `range` finite and > 0 (m); `margin` finite and >= 0 (m); `resolution` finite, >=
    /// [`MIN_RESOLUTION`] and <= `range` (m); `max_iterations` >= 1; `max_time_s` finite and > 0
    /// (s); `goal_bias` in `[0, 1)`.
    pub fn validate(&self) -> Result<(), PlanError> {
        fn bad(field: &'static str, message: String) -> Result<(), PlanError> {
            Err(PlanError::InvalidConfig { field, message })
        }
        if !(self.range.is_finite() && self.range > 0.0) {
            return bad(
                "range",
                format!("must be finite and > 0 m, got {}", self.range),
            );
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return bad(
                "margin",
                format!("must be finite and >= 0 m, got {}", self.margin),
            );
        }
        if !(self.resolution.is_finite() && self.resolution >= MIN_RESOLUTION) {
            return bad(
                "resolution",
                format!(
                    "must be finite and >= {MIN_RESOLUTION} m, got {:?}",
                    self.resolution
                ),
            );
        }
        if self.resolution > self.range {
            return bad(
                "resolution",
                format!(
                    "must be <= range ({} m), got {} m",
                    self.range, self.resolution
                ),
            );
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be >= 1, got 0".to_string());
        }
        if !(self.max_time_s.is_finite() && self.max_time_s > 0.0) {
            return bad(
                "max_time_s",
                format!("must be finite and > 0 s, got {:?}", self.max_time_s),
            );
        }
        if !(self.goal_bias.is_finite() && (0.0..1.0).contains(&self.goal_bias)) {
            return bad(
                "goal_bias",
                format!("must be a probability in [0, 1), got {}", self.goal_bias),
            );
        }
        Ok(())
    }
}

/// Smallest allowed [`PlannerConfig::resolution`] (m): 0.1 mm. Collision checks are never
/// finer than this; a finer step would only multiply the clearance queries per segment (a
/// 1e-300 m step would never finish) without any physical meaning for a vehicle.
pub const MIN_RESOLUTION: f64 = 1e-4;

/// Why [`rrt_connect()`] returned no plan.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A [`PlannerConfig`] field or the [`Bounds`] is out of its allowed range; `field` names it
    /// (`"range"`, `"margin"`, `"resolution"`, `"max_iterations"`, `"max_time_s"`, `"goal_bias"`,
    /// `"bounds"`) and
    /// `message` says what is allowed and what was given.
    #[error("invalid planner configuration: `{field}` {message}")]
    InvalidConfig {
        /// Name of the offending field.
        field: &'static str,
        /// What is allowed, and the value given.
        message: String,
    },
    /// The start is outside the workspace bounds (or not finite).
    #[error("the start is outside the workspace bounds")]
    StartOutOfBounds,
    /// The goal is outside the workspace bounds (or not finite).
    #[error("the goal is outside the workspace bounds")]
    GoalOutOfBounds,
    /// The start is closer to an obstacle than the margin (or inside one).
    #[error("the start has clearance {clearance} m, less than the margin {margin} m")]
    InvalidStart {
        /// Clearance of the start (m), negative inside an obstacle.
        clearance: f64,
        /// Required margin (m).
        margin: f64,
    },
    /// The goal is closer to an obstacle than the margin (or inside one).
    #[error("the goal has clearance {clearance} m, less than the margin {margin} m")]
    InvalidGoal {
        /// Clearance of the goal (m), negative inside an obstacle.
        clearance: f64,
        /// Required margin (m).
        margin: f64,
    },
    /// The trees did not connect within `max_iterations` (`k_max`) iterations: the goal may be
    /// unreachable, or the free space too narrow for `margin` + `resolution`, or `k_max` too
    /// small.
    #[error("no path found in {iterations} iterations ({vertices} tree vertices)")]
    NoPath {
        /// Iterations run (= `max_iterations`).
        iterations: usize,
        /// Vertices in both trees when it gave up, roots included.
        vertices: usize,
    },
    /// The trees did not connect within the wall-clock limit `planner.max_time_s`.
    #[error(
        "no path found within `planner.max_time_s` = {limit_s} s ({iterations} iterations, \
         {vertices} tree vertices)"
    )]
    TimeLimit {
        /// The limit [`PlannerConfig::max_time_s`] (s).
        limit_s: f64,
        /// Iterations run before the limit was hit.
        iterations: usize,
        /// Vertices in both trees when it gave up, roots included.
        vertices: usize,
    },
}

impl PlanError {
    /// Iterations of the main loop run before the failure: 0 when the inputs were refused before
    /// the search started.
    pub fn iterations(&self) -> usize {
        match *self {
            PlanError::NoPath { iterations, .. } | PlanError::TimeLimit { iterations, .. } => {
                iterations
            }
            _ => 0,
        }
    }

    /// Vertices in both trees at the failure, roots included: 0 when the inputs were refused
    /// before the search started.
    pub fn vertices(&self) -> usize {
        match *self {
            PlanError::NoPath { vertices, .. } | PlanError::TimeLimit { vertices, .. } => vertices,
            _ => 0,
        }
    }
}

/// Result of [`rrt_connect()`].
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Waypoints (m) from start to goal: the shortcut path when [`PlannerConfig::shortcut`] is
    /// on, else a copy of `raw_path`. First point is exactly the start, last exactly the goal.
    pub path: Vec<Vec3>,
    /// Waypoints (m) of the raw RRT-Connect path, start to goal (tree vertices, consecutive
    /// points at most `range` apart).
    pub raw_path: Vec<Vec3>,
    /// Iterations of the main loop run until the trees connected (1-based).
    pub iterations: usize,
    /// Total number of vertices in both trees, roots included.
    pub vertices: usize,
    /// Wall-clock planning time (s), shortcut included. Informational only.
    pub time_s: f64,
    /// Length (m) of `path`.
    pub length_m: f64,
    /// Seed the sampler was started from.
    pub seed: u64,
    /// Every edge `(parent, child)` (m) of both trees, for plotting: the start tree's first.
    pub tree_edges: Vec<(Vec3, Vec3)>,
    /// How many of `tree_edges` belong to the start tree (the rest are the goal tree's).
    pub start_tree_edges: usize,
}

/// Below this many vertices a tree answers nearest-neighbour queries by a linear scan; from
/// this size on it builds and uses a kiddo k-d tree. Measured on the development machine
/// (release, 3-D `f64`, uniform points in a 10 × 10 × 3 m box, 20 000 queries): kiddo's
/// `nearest_one` costs 58 / 113 / 155 / 197 / 235 / 311 ns at 8 / 32 / 64 / 128 / 256 / 1024
/// points against 13 / 55 / 102 / 197 / 390 / 1530 ns for the linear scan, so they break even at
/// about 128. Both return the exact nearest vertex.
const KD_THRESHOLD: usize = 128;

/// Sentinel parent of a root vertex.
const NO_PARENT: usize = usize::MAX;

/// Fixed generic rotation applied to points before they enter the k-d tree.
///
/// A kiddo mutable tree cannot split a full bucket whose points share the split coordinate
/// (`ConstructionError::UnsplittableBucket`), and after such a failed `add` its queries were
/// measured to be no longer exact. RRT-Connect routinely makes such buckets: CONNECT between a
/// start and a goal at the same height lays dozens of vertices with bit-identical y and z.
/// A rotation preserves distances (so the nearest vertex is unchanged) but makes collinear
/// axis-aligned vertices differ in every coordinate. If an `add` still fails, the tree drops
/// kiddo and scans linearly from then on.
fn kd_rotation() -> Mat3 {
    // Generic angles (rad): no entry of the matrix is zero.
    rotation_from_rpy(0.9, 0.7, 0.5)
}

/// One RRT tree: vertices, parent links and the nearest-neighbour index.
struct Tree {
    points: Vec<Vec3>,
    parents: Vec<usize>,
    /// kiddo index over `key(points)`, built once the tree reaches [`KD_THRESHOLD`] vertices.
    kd: Option<MutableKdTree<f64, 3>>,
    /// [`kd_rotation`], applied to points before they enter `kd`.
    kd_rot: Mat3,
    /// Set if kiddo ever refused a point (or indices exceed `u32`): linear scan from then on.
    kd_disabled: bool,
}

impl Tree {
    fn new(root: Vec3) -> Self {
        Tree {
            points: vec![root],
            parents: vec![NO_PARENT],
            kd: None,
            kd_rot: kd_rotation(),
            kd_disabled: false,
        }
    }

    /// k-d tree coordinates of `p`: `p` rotated by [`kd_rotation`].
    fn key(&self, p: Vec3) -> [f64; 3] {
        (self.kd_rot * p).to_array()
    }

    fn root(&self) -> Vec3 {
        self.points[0]
    }

    fn len(&self) -> usize {
        self.points.len()
    }

    /// Index of the vertex nearest to `q` (Euclidean).
    fn nearest(&self, q: Vec3) -> usize {
        if let Some(kd) = &self.kd {
            let item = kd
                .query(&self.key(q))
                .nearest_one::<SquaredEuclidean<f64>>()
                .execute()
                .item as usize;
            if item < self.points.len() {
                return item;
            }
        }
        let mut best = 0;
        let mut best_d2 = f64::INFINITY;
        for (i, p) in self.points.iter().enumerate() {
            let d2 = p.distance_squared(q);
            if d2 < best_d2 {
                best_d2 = d2;
                best = i;
            }
        }
        best
    }

    /// Adds vertex `p` with parent `parent`; returns its index.
    fn add(&mut self, p: Vec3, parent: usize) -> usize {
        let idx = self.points.len();
        self.points.push(p);
        self.parents.push(parent);
        if self.kd_disabled {
            return idx;
        }
        let key = self.key(p);
        if let Some(kd) = &mut self.kd {
            let ok = u32::try_from(idx)
                .ok()
                .is_some_and(|i| kd.add(&key, i).is_ok());
            if !ok {
                self.kd = None;
                self.kd_disabled = true;
            }
        } else if self.points.len() >= KD_THRESHOLD {
            let mut kd = MutableKdTree::<f64, 3>::default();
            let ok = self.points.iter().enumerate().all(|(i, &q)| {
                u32::try_from(i)
                    .ok()
                    .is_some_and(|i| kd.add(&(self.kd_rot * q).to_array(), i).is_ok())
            });
            if ok {
                self.kd = Some(kd);
            } else {
                self.kd_disabled = true;
            }
        }
        idx
    }

    /// Vertices from the root to vertex `i`, in that order.
    fn branch(&self, mut i: usize) -> Vec<Vec3> {
        let mut out = Vec::new();
        while i != NO_PARENT {
            out.push(self.points[i]);
            i = self.parents[i];
        }
        out.reverse();
        out
    }

    fn push_edges(&self, edges: &mut Vec<(Vec3, Vec3)>) {
        for (i, &parent) in self.parents.iter().enumerate() {
            if parent != NO_PARENT {
                edges.push((self.points[parent], self.points[i]));
            }
        }
    }
}

/// Outcome of EXTEND (thesis Algorithm 1).
enum Extend {
    /// No valid step towards the sample: no vertex added.
    Trapped,
    /// A vertex (index) was added `range` towards the sample.
    Advanced(usize),
    /// The tree now contains the sample (index of that vertex).
    Reached(usize),
}

/// Geometry and validity parameters shared by EXTEND and CONNECT.
struct Ctx<'a, C: ClearanceQuery + ?Sized> {
    world: &'a C,
    bounds: &'a Bounds,
    range: f64,
    margin: f64,
    resolution: f64,
}

impl<C: ClearanceQuery + ?Sized> Ctx<'_, C> {
    /// EXTEND(T, q): step at most `range` from the nearest vertex towards `q`, keeping the new
    /// vertex only if the whole step is a valid segment.
    fn extend(&self, tree: &mut Tree, q: Vec3) -> Extend {
        let near = tree.nearest(q);
        let q_near = tree.points[near];
        let d = q - q_near;
        let dist = d.length();
        if dist == 0.0 {
            return Extend::Reached(near);
        }
        let (q_new, reached) = if dist <= self.range {
            (q, true)
        } else {
            (q_near + d * (self.range / dist), false)
        };
        if !segment_valid(
            self.world,
            self.bounds,
            q_near,
            q_new,
            self.margin,
            self.resolution,
        ) {
            return Extend::Trapped;
        }
        let idx = tree.add(q_new, near);
        if reached {
            Extend::Reached(idx)
        } else {
            Extend::Advanced(idx)
        }
    }

    /// CONNECT(T, q): repeat EXTEND towards `q` until it reaches `q` or is trapped. Terminates:
    /// each Advanced step brings the nearest vertex exactly `range` closer to `q`.
    fn connect(&self, tree: &mut Tree, q: Vec3) -> Extend {
        loop {
            match self.extend(tree, q) {
                Extend::Advanced(_) => continue,
                other => return other,
            }
        }
    }
}

/// Plans a collision-free path for a point robot from `start` to `goal` (m) with RRT-Connect —
/// thesis Algorithm 1 (§5.1), Kuffner & LaValle 2000.
///
/// A point is valid when it is inside `bounds` and `world.clearance(p) >= cfg.margin`; segments
/// are checked with [`segment_valid`] (conservative sphere tracing, tolerance
/// `cfg.resolution`). EXTEND steps at most `cfg.range` towards the sample; CONNECT repeats
/// EXTEND until it reaches or is trapped; the trees swap roles every iteration. The sampler is
/// ChaCha8 seeded from `cfg.seed` only: the same inputs give a bit-identical [`Plan`] (only
/// `time_s` differs). When `cfg.shortcut` is on, [`Plan::path`] is the [`shortcut`] of the raw
/// path.
///
/// # Errors
/// * [`PlanError::InvalidConfig`] — `cfg` fails [`PlannerConfig::validate`] or `bounds` fails
///   [`Bounds::validate`];
/// * [`PlanError::StartOutOfBounds`] / [`PlanError::GoalOutOfBounds`];
/// * [`PlanError::InvalidStart`] / [`PlanError::InvalidGoal`] — clearance below `cfg.margin`;
/// * [`PlanError::NoPath`] — no connection within `cfg.max_iterations` iterations;
/// * [`PlanError::TimeLimit`] — no connection within `cfg.max_time_s` seconds.
///
/// # Example
///
/// Around a post, with a planner margin of 0.3 m:
///
/// ```
/// use quadnav::math::Vec3;
/// use quadnav::planning::{rrt_connect, Bounds, ClearanceQuery, PlannerConfig};
///
/// struct Post; // a vertical line at x = y = 2 with radius 0.5
/// impl ClearanceQuery for Post {
///     fn clearance(&self, p: Vec3) -> f64 {
///         (p.truncate() - quadnav::math::glam::DVec2::splat(2.0)).length() - 0.5
///     }
/// }
/// let bounds = Bounds::new(Vec3::ZERO, Vec3::new(4.0, 4.0, 2.0))?;
/// let (start, goal) = (Vec3::new(0.5, 0.5, 1.0), Vec3::new(3.5, 3.5, 1.0));
/// let cfg = PlannerConfig { seed: 7, ..PlannerConfig::default() };
/// let plan = rrt_connect(&Post, &bounds, start, goal, &cfg)?;
/// assert_eq!((plan.path[0], *plan.path.last().unwrap()), (start, goal));
/// assert!(plan.path.windows(2).all(|w| {
///     quadnav::planning::segment_valid(&Post, &bounds, w[0], w[1], cfg.margin, cfg.resolution)
/// }));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn rrt_connect<C: ClearanceQuery + ?Sized>(
    world: &C,
    bounds: &Bounds,
    start: Vec3,
    goal: Vec3,
    cfg: &PlannerConfig,
) -> Result<Plan, PlanError> {
    let t0 = Instant::now();
    cfg.validate()?;
    bounds.validate()?;
    if !bounds.contains(start) {
        return Err(PlanError::StartOutOfBounds);
    }
    if !bounds.contains(goal) {
        return Err(PlanError::GoalOutOfBounds);
    }
    let c_start = world.clearance(start);
    if c_start.is_nan() || c_start < cfg.margin {
        return Err(PlanError::InvalidStart {
            clearance: c_start,
            margin: cfg.margin,
        });
    }
    let c_goal = world.clearance(goal);
    if c_goal.is_nan() || c_goal < cfg.margin {
        return Err(PlanError::InvalidGoal {
            clearance: c_goal,
            margin: cfg.margin,
        });
    }

    let ctx = Ctx {
        world,
        bounds,
        range: cfg.range,
        margin: cfg.margin,
        resolution: cfg.resolution,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    // trees[0] is rooted at the start, trees[1] at the goal; `a` is the index of T_a.
    let mut trees = [Tree::new(start), Tree::new(goal)];
    let mut a = 0;
    for k in 1..=cfg.max_iterations {
        // Reading the clock costs ~25 ns: every 64 iterations is often enough for any limit.
        if k % 64 == 0 && t0.elapsed().as_secs_f64() > cfg.max_time_s {
            return Err(PlanError::TimeLimit {
                limit_s: cfg.max_time_s,
                iterations: k - 1,
                vertices: trees[0].len() + trees[1].len(),
            });
        }
        let b = 1 - a;
        let q_rand = if rng.random::<f64>() < cfg.goal_bias {
            trees[b].root()
        } else {
            Vec3::new(
                rng.random_range(bounds.min.x..bounds.max.x),
                rng.random_range(bounds.min.y..bounds.max.y),
                rng.random_range(bounds.min.z..bounds.max.z),
            )
        };
        let new_idx = match ctx.extend(&mut trees[a], q_rand) {
            Extend::Trapped => None,
            Extend::Advanced(i) | Extend::Reached(i) => Some(i),
        };
        if let Some(i) = new_idx {
            let q_new = trees[a].points[i];
            if let Extend::Reached(j) = ctx.connect(&mut trees[b], q_new) {
                // Root of T_a → q_new, then q_new → root of T_b (q_new is shared).
                let mut raw = trees[a].branch(i);
                let mut tail = trees[b].branch(j);
                tail.pop();
                raw.extend(tail.into_iter().rev());
                if a == 1 {
                    raw.reverse();
                }
                let path = if cfg.shortcut {
                    shortcut(world, bounds, &raw, cfg.margin, cfg.resolution)
                } else {
                    raw.clone()
                };
                let mut tree_edges = Vec::with_capacity(trees[0].len() + trees[1].len());
                trees[0].push_edges(&mut tree_edges);
                let start_tree_edges = tree_edges.len();
                trees[1].push_edges(&mut tree_edges);
                return Ok(Plan {
                    length_m: path_length(&path),
                    path,
                    raw_path: raw,
                    iterations: k,
                    vertices: trees[0].len() + trees[1].len(),
                    time_s: t0.elapsed().as_secs_f64(),
                    seed: cfg.seed,
                    tree_edges,
                    start_tree_edges,
                });
            }
        }
        a = b;
    }
    Err(PlanError::NoPath {
        iterations: cfg.max_iterations,
        vertices: trees[0].len() + trees[1].len(),
    })
}
