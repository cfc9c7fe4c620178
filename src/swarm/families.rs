//! The standard multi-vehicle benchmarks as seeded scene families:
//!
//! - `swap`: the antipodal swap. `n` vehicles evenly spaced on a horizontal circle, each flying
//!   to the diametrically opposite point, so that all meet at the centre at the same time.
//!   The radius is the larger of `radius_m` and what keeps `spacing_m` between neighbours
//!   (`n spacing / 2π`). Each start is moved by up to `jitter_m` along the circle and in
//!   height (0 gives the exactly symmetric swap).
//! - `flow`: two streams crossing at an intersection. `n` vehicles per stream, in `lanes`
//!   lanes `spacing_m` apart, one stream along +x and one along +y, both through the origin;
//!   every vehicle flies the same distance at `speed_mps`, so each stream keeps its spacing
//!   and meets the other in the middle. With `door_m > 0` the streams cross in a doorway: a
//!   wall across the diagonal with an opening of that width.
//! - `random_pairs`: `n` vehicles with starts and goals drawn uniformly in a box `size_m` wide,
//!   each start and each goal at least `spacing_m` from the others.
//!
//! Every vehicle flies `vrf+cbf` unless the campaign says otherwise, at `speed_mps` along its
//! straight reference (the planner connects start and goal directly in open space), at
//! `height_m` above the ground. Scene `seed` is drawn from the campaign seed as for the
//! single-vehicle families ([`crate::generate::sub_seed`]).

use super::scene::{from_table, FleetScene};
use crate::scene::spec::SceneSpec;
use crate::scene::SceneError;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::f64::consts::TAU;

/// A multi-vehicle scene family.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SwarmFamily {
    /// Antipodal swap on a circle.
    Swap,
    /// Two streams crossing at an intersection (or a doorway).
    Flow,
    /// Random starts and goals in a box.
    RandomPairs,
}

/// One parameter of a family: its name, default and allowed range.
#[derive(Clone, Copy, Debug)]
pub struct Param {
    /// Name (`swap.n`, … on the command line).
    pub name: &'static str,
    /// Default value.
    pub default: f64,
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
    /// What it sets, with its unit.
    pub doc: &'static str,
}

const fn p(name: &'static str, default: f64, min: f64, max: f64, doc: &'static str) -> Param {
    Param {
        name,
        default,
        min,
        max,
        doc,
    }
}

const SWAP: &[Param] = &[
    p("n", 8.0, 2.0, 1024.0, "vehicles (whole number)"),
    p("radius_m", 3.0, 0.5, 500.0, "smallest circle radius (m)"),
    p(
        "spacing_m",
        1.0,
        0.5,
        50.0,
        "smallest distance between neighbours (m)",
    ),
    p("speed_mps", 1.0, 0.1, 5.0, "reference speed (m/s)"),
    p("height_m", 1.5, 0.3, 50.0, "flight height (m)"),
    p(
        "jitter_m",
        0.1,
        0.0,
        1.0,
        "largest random shift of each start and goal (m)",
    ),
];
const FLOW: &[Param] = &[
    p("n", 6.0, 1.0, 512.0, "vehicles per stream (whole number)"),
    p("lanes", 2.0, 1.0, 16.0, "lanes per stream (whole number)"),
    p(
        "spacing_m",
        1.2,
        0.5,
        50.0,
        "distance between vehicles and lanes (m)",
    ),
    p(
        "half_length_m",
        4.0,
        1.0,
        500.0,
        "distance from the crossing to the stream's head (m)",
    ),
    p("speed_mps", 1.0, 0.1, 5.0, "reference speed (m/s)"),
    p("height_m", 1.5, 0.3, 50.0, "flight height (m)"),
    p(
        "door_m",
        0.0,
        0.0,
        50.0,
        "doorway width at the crossing (m); 0: an open intersection",
    ),
    p(
        "jitter_m",
        0.1,
        0.0,
        1.0,
        "largest random shift of each start and goal (m)",
    ),
];
const RANDOM_PAIRS: &[Param] = &[
    p("n", 8.0, 2.0, 1024.0, "vehicles (whole number)"),
    p("size_m", 8.0, 2.0, 1000.0, "side of the square box (m)"),
    p(
        "spacing_m",
        1.0,
        0.5,
        50.0,
        "smallest distance between starts, and between goals (m)",
    ),
    p("speed_mps", 1.0, 0.1, 5.0, "reference speed (m/s)"),
    p("height_m", 1.5, 0.3, 50.0, "flight height (m)"),
];

/// Why a family or its parameters were refused.
#[derive(Debug, thiserror::Error)]
pub enum FamilyError {
    /// No such family.
    #[error("unknown multi-vehicle family `{0}` (allowed: swap, flow, random_pairs)")]
    Unknown(String),
    /// A parameter item is malformed, unknown or out of range.
    #[error("{item}: {message}")]
    Param {
        /// The item as given (`swap.n=8`).
        item: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// The generated scene is not valid (a draw that cannot be flown).
    #[error("{0}")]
    Scene(#[from] SceneError),
}

impl SwarmFamily {
    /// Every family.
    pub const ALL: [SwarmFamily; 3] = [
        SwarmFamily::Swap,
        SwarmFamily::Flow,
        SwarmFamily::RandomPairs,
    ];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            SwarmFamily::Swap => "swap",
            SwarmFamily::Flow => "flow",
            SwarmFamily::RandomPairs => "random_pairs",
        }
    }

    /// Its parameters.
    pub fn params(self) -> &'static [Param] {
        match self {
            SwarmFamily::Swap => SWAP,
            SwarmFamily::Flow => FLOW,
            SwarmFamily::RandomPairs => RANDOM_PAIRS,
        }
    }
}

impl std::str::FromStr for SwarmFamily {
    type Err = FamilyError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SwarmFamily::ALL
            .into_iter()
            .find(|f| f.name() == s.trim())
            .ok_or_else(|| FamilyError::Unknown(s.to_string()))
    }
}

/// Parameter values of one family (the defaults where not set).
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    /// The family.
    pub family: SwarmFamily,
    /// The values set, by name.
    pub set: BTreeMap<String, f64>,
}

impl Params {
    /// The defaults of `family`.
    pub fn new(family: SwarmFamily) -> Self {
        Params {
            family,
            set: BTreeMap::new(),
        }
    }

    /// `family` with `FAMILY.PARAM=VALUE` items (e.g. `swap.n=16`).
    ///
    /// # Errors
    /// [`FamilyError::Param`] naming the item: malformed, another family's, unknown, or out of
    /// range (the message gives the allowed range).
    pub fn parse(family: SwarmFamily, items: &[String]) -> Result<Self, FamilyError> {
        let mut out = Params::new(family);
        for item in items {
            let bad = |message: String| FamilyError::Param {
                item: item.clone(),
                message,
            };
            let (key, value) = item
                .split_once('=')
                .ok_or_else(|| bad("must be FAMILY.PARAM=VALUE, e.g. swap.n=16".into()))?;
            let (fam, name) = key
                .trim()
                .split_once('.')
                .ok_or_else(|| bad(format!("must be {}.PARAM=VALUE", family.name())))?;
            if fam != family.name() {
                return Err(bad(format!(
                    "is a parameter of `{fam}`, but the family is `{}`",
                    family.name()
                )));
            }
            let def = family
                .params()
                .iter()
                .find(|p| p.name == name)
                .ok_or_else(|| {
                    let names: Vec<&str> = family.params().iter().map(|p| p.name).collect();
                    bad(format!("unknown parameter (allowed: {})", names.join(", ")))
                })?;
            let x: f64 = value
                .trim()
                .parse()
                .map_err(|_| bad(format!("`{}` is not a number", value.trim())))?;
            if !(x.is_finite() && x >= def.min && x <= def.max) {
                return Err(bad(format!(
                    "must be in [{}, {}] ({}), got {x}",
                    def.min, def.max, def.doc
                )));
            }
            out.set.insert(name.to_string(), x);
        }
        Ok(out)
    }

    /// The value of parameter `name` (its default when not set).
    pub fn get(&self, name: &str) -> f64 {
        self.set.get(name).copied().unwrap_or_else(|| {
            self.family
                .params()
                .iter()
                .find(|p| p.name == name)
                .map_or(f64::NAN, |p| p.default)
        })
    }

    /// The items set, `FAMILY.PARAM=VALUE`, in name order.
    pub fn items(&self) -> Vec<String> {
        self.set
            .iter()
            .map(|(k, v)| format!("{}.{k}={v}", self.family.name()))
            .collect()
    }
}

/// Rounds to the millimetre.
fn mm(x: f64) -> f64 {
    crate::generate::mm(x)
}

/// A start, a goal and a duration.
struct Route {
    start: [f64; 3],
    goal: [f64; 3],
}

/// Generates scene `seed` of the family with `params` (every vehicle `controller`).
///
/// # Errors
/// [`FamilyError::Scene`] when the draw gives a scene that is not valid (e.g. bounds too large).
///
/// # Example
/// ```
/// use quadnav::swarm::families::{generate, Params, SwarmFamily};
/// let p = Params::parse(SwarmFamily::Swap, &["swap.n=6".to_string()])?;
/// let f = generate(&p, 7, "vrf+cbf")?;
/// assert_eq!(f.vehicles.len(), 6);
/// // Each goal is the start across the circle.
/// let (a, b) = (f.vehicles[0].start, f.vehicles[0].goal);
/// assert!(((a + b) * 0.5).truncate().length() < 0.3);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn generate(params: &Params, seed: u64, controller: &str) -> Result<FleetScene, FamilyError> {
    generate_with(params, seed, controller, &[])
}

/// [`generate`] with scene field overrides `KEY=VALUE` applied to the generated scene before it
/// is validated, as `quadnav swarm run --set` applies them to a file (`fleet.pair_margin_m=0.1`,
/// `control.cbf.k0=2`, `vehicle.3.mass=0.6`).
///
/// # Errors
/// As [`generate`]; an override that is malformed, names no field or gives a value out of
/// range is [`FamilyError::Scene`], naming the override and the field.
pub fn generate_with(
    params: &Params,
    seed: u64,
    controller: &str,
    overrides: &[String],
) -> Result<FleetScene, FamilyError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let g = |name: &str| params.get(name);
    let n = g("n").round() as usize;
    let h = g("height_m");
    let speed = g("speed_mps");
    let jit = |rng: &mut ChaCha8Rng, j: f64| {
        if j > 0.0 {
            rng.random_range(-j..=j)
        } else {
            0.0
        }
    };
    let mut obstacles = Vec::new();
    let (routes, half, name) = match params.family {
        SwarmFamily::Swap => {
            let r = g("radius_m").max(n as f64 * g("spacing_m") / TAU);
            let j = g("jitter_m");
            let routes: Vec<Route> = (0..n)
                .map(|i| {
                    let a = TAU * i as f64 / n as f64;
                    let (s, c) = a.sin_cos();
                    let (t0, z0) = (jit(&mut rng, j), jit(&mut rng, j));
                    let (t1, z1) = (jit(&mut rng, j), jit(&mut rng, j));
                    // A shift along the circle (tangent) and in height, at start and at goal.
                    Route {
                        start: [r * c - t0 * s, r * s + t0 * c, h + z0],
                        goal: [-r * c - t1 * s, -r * s + t1 * c, h + z1],
                    }
                })
                .collect();
            (routes, r + 2.0, format!("swap-{n}-{seed}"))
        }
        SwarmFamily::Flow => {
            let lanes = (g("lanes").round() as usize).max(1);
            let s = g("spacing_m");
            let l = g("half_length_m");
            let j = g("jitter_m");
            let per_lane = n.div_ceil(lanes);
            let depth = (per_lane.saturating_sub(1)) as f64 * s;
            let mut routes = Vec::with_capacity(2 * n);
            for stream in 0..2 {
                for k in 0..n {
                    let lane = k % lanes;
                    let rank = (k / lanes) as f64;
                    let across = (lane as f64 - (lanes - 1) as f64 / 2.0) * s;
                    // Distance along the stream: the head starts `l` before the crossing and
                    // every vehicle flies 2 l + depth.
                    let a0 = -l - rank * s + jit(&mut rng, j);
                    let a1 = a0 + 2.0 * l + depth + jit(&mut rng, j);
                    let (z0, z1) = (h + jit(&mut rng, j), h + jit(&mut rng, j));
                    let (start, goal) = if stream == 0 {
                        ([a0, across, z0], [a1, across, z1])
                    } else {
                        ([across, a0, z0], [across, a1, z1])
                    };
                    routes.push(Route { start, goal });
                }
            }
            let door = g("door_m");
            if door > 0.0 {
                // A wall along the anti-diagonal y = −x through the origin, 0.2 m thick, with a
                // doorway of width `door` at the crossing (two wall pieces).
                let len = 2.0 * l + depth;
                let piece = (len - door / 2.0).max(0.5);
                let off = door / 2.0 + piece / 2.0;
                for (k, sign) in [(0, 1.0), (1, -1.0)] {
                    let c = [sign * off / 2f64.sqrt(), -sign * off / 2f64.sqrt(), h];
                    obstacles.push(crate::generate::boxed(
                        &format!("wall-{k}"),
                        c,
                        [0.2, piece, 2.0 * h],
                        45.0,
                    ));
                }
            }
            (
                routes,
                l + depth + 2.0 * l + 2.0,
                format!("flow-{n}x2-{seed}"),
            )
        }
        SwarmFamily::RandomPairs => {
            let size = g("size_m");
            let s = g("spacing_m");
            let draw = |rng: &mut ChaCha8Rng, taken: &[[f64; 3]]| -> Option<[f64; 3]> {
                for _ in 0..1000 {
                    let p = [
                        rng.random_range(-size / 2.0..=size / 2.0),
                        rng.random_range(-size / 2.0..=size / 2.0),
                        h,
                    ];
                    let clear = taken
                        .iter()
                        .all(|q| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() >= s);
                    if clear {
                        return Some(p);
                    }
                }
                None
            };
            let (mut starts, mut goals) = (Vec::new(), Vec::new());
            for _ in 0..n {
                let a = draw(&mut rng, &starts);
                let b = draw(&mut rng, &goals);
                match (a, b) {
                    (Some(a), Some(b)) => {
                        starts.push(a);
                        goals.push(b);
                    }
                    _ => {
                        return Err(FamilyError::Param {
                            item: format!("random_pairs.n={n}"),
                            message: format!(
                                "{n} starts {s} m apart do not fit in a {size} m box: \
                                 lower n or spacing_m, or raise size_m"
                            ),
                        })
                    }
                }
            }
            let routes = starts
                .into_iter()
                .zip(goals)
                .map(|(start, goal)| Route { start, goal })
                .collect();
            (routes, size / 2.0 + 2.0, format!("random_pairs-{n}-{seed}"))
        }
    };
    let mut spec = SceneSpec::placeholder();
    spec.name = name;
    spec.description = format!(
        "{} family, {} vehicles, seed {seed} ({})",
        params.family.name(),
        routes.len(),
        params.items().join(" ")
    );
    let top = (h + 2.0).max(3.0);
    spec.bounds = crate::planning::Bounds {
        min: crate::math::Vec3::new(-mm(half), -mm(half), 0.0),
        max: crate::math::Vec3::new(mm(half), mm(half), mm(top)),
    };
    spec.start = routes[0].start.map(mm);
    spec.goal = routes[0].goal.map(mm);
    spec.duration = 2.0;
    spec.controllers = vec![controller.to_string()];
    spec.planner.seed = seed;
    spec.obstacles = obstacles;
    let toml::Value::Table(mut table) =
        toml::Value::try_from(&spec).map_err(|e| scene_error(&spec.name, e))?
    else {
        unreachable!("a scene spec serializes as a table")
    };
    table.remove("vehicle");
    let entries: Vec<toml::Value> = routes
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let (a, b) = (r.start.map(mm), r.goal.map(mm));
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            let mut e = toml::Table::new();
            e.insert("name".into(), format!("v{i}").into());
            e.insert(
                "start".into(),
                toml::Value::Array(a.map(toml::Value::from).to_vec()),
            );
            e.insert(
                "goal".into(),
                toml::Value::Array(b.map(toml::Value::from).to_vec()),
            );
            e.insert("duration".into(), mm((d / speed).max(2.0)).into());
            toml::Value::Table(e)
        })
        .collect();
    table.insert("vehicle".into(), toml::Value::Array(entries));
    crate::scene::apply_overrides(&mut table, overrides)?;
    let source = format!("generated {} seed {seed}", params.family.name());
    Ok(from_table(table, &source)?)
}

fn scene_error(name: &str, e: toml::ser::Error) -> FamilyError {
    FamilyError::Scene(SceneError::Invalid {
        file: format!("generated {name}"),
        field: "(toml)".into(),
        message: e.to_string(),
    })
}
