//! Scene families: seeded generators of random, valid, passable scenes.
//!
//! `quadnav generate FAMILY --seed S [--set family.param=value]...` writes one scene file in
//! the same TOML format as the built-in scenes, so a generated scene can be flown, viewed and
//! edited like any other. Generation is a pure function of (family, parameters, seed):
//!
//! 1. draw `k = 0, 1, 2, …` uses the ChaCha8 stream seeded with [`sub_seed`]`(seed, k)`;
//! 2. the family draws a [`SceneSpec`] from that stream (every
//!    length rounded to the millimetre, so the file reads well and round-trips exactly);
//! 3. the spec is written as TOML text and loaded back with [`scene::parse`], which applies
//!    every rule of the loader (start and goal inside the bounds and at least the planner
//!    margin from the known obstacles, …); the family adds its own rules (no corridor that
//!    crosses itself, …);
//! 4. a draw that breaks a rule is redrawn with the next `k`; the number of redraws is written
//!    in the file's header and description and reported by campaigns.
//!
//! Families and their parameters are listed by [`Family::ALL`] and [`Family::params`]; every
//! parameter has a unit, a default and an allowed range (`quadnav generate --help` and the
//! README list them). Lengths in metres, times in seconds, speeds in m/s, forces in newtons,
//! angles in degrees. Every family shares the [`COMMON`] parameters (reference speed and
//! planner margin, given per family as `forest.reference_speed=…`).
//!
//! Passages: every gap a family draws between known obstacles (between trees, corridor width,
//! window holes, warehouse aisles beside the pallets) is at least the body's width plus twice
//! the planner margin (`0.35 + 2 × margin` m with the default body), so the scene is passable
//! for the planner's point robot with room for the body.

pub mod blind_corner;
pub mod clutter;
pub mod corridor;
pub mod crossing;
pub mod doorway;
pub mod forest;
pub mod gust;
pub mod head_on;
pub mod mixed;
pub mod warehouse;
pub mod windows;

use crate::scene::spec::{DisturbanceSpec, MotionSpec, ObstacleSpec, SceneSpec, TomlForm};
use crate::scene::{self, Scene};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::fmt;

/// Largest number of redraws before [`generate`] gives up on a parameter set.
pub const MAX_REDRAWS: u32 = 200;

/// Largest horizontal body dimension (m) of the default vehicle (thesis Table 6.1 body 0.35 ×
/// 0.30 × 0.04 m): the "body width" of the passage rule.
pub const BODY_WIDTH_M: f64 = 0.35;

/// A scene family.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Family {
    /// Vertical cylinders of random radius at a given density in a rectangle.
    Forest,
    /// A walled corridor with 1–4 turns (90° and oblique), random width, optional low ceiling.
    Corridor,
    /// 1–3 walls across the route, each with one hole at a random height and position.
    Windows,
    /// Aisles between racks, pallets the planner knows and crates it does not know on the route.
    Warehouse,
    /// Open space with 1–3 intruders unknown to the planner crossing the reference.
    Crossing,
    /// An intruder unknown to the planner moving along the reference towards the vehicle.
    HeadOn,
    /// Disturbance force windows pushing the vehicle towards a facade beside the route.
    Gust,
    /// A seeded draw over the families above.
    Mixed,
    /// An L-shaped corridor with a crate or a person the planner does not know just past the
    /// corner (not drawn by `mixed`).
    BlindCorner,
    /// A corridor with a person the planner does not know stepping out of a side door into
    /// the route (not drawn by `mixed`).
    Doorway,
    /// A room full of boxes and posts the planner does not know, some as meshes (not drawn by
    /// `mixed`).
    Clutter,
}

impl Family {
    /// Every family: `mixed` after those it draws from, then the families where seeing
    /// matters.
    pub const ALL: [Family; 11] = [
        Family::Forest,
        Family::Corridor,
        Family::Windows,
        Family::Warehouse,
        Family::Crossing,
        Family::HeadOn,
        Family::Gust,
        Family::Mixed,
        Family::BlindCorner,
        Family::Doorway,
        Family::Clutter,
    ];

    /// The families `mixed` draws from.
    pub const CONCRETE: [Family; 7] = [
        Family::Forest,
        Family::Corridor,
        Family::Windows,
        Family::Warehouse,
        Family::Crossing,
        Family::HeadOn,
        Family::Gust,
    ];

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Family::Forest => "forest",
            Family::Corridor => "corridor",
            Family::Windows => "windows",
            Family::Warehouse => "warehouse",
            Family::Crossing => "crossing",
            Family::HeadOn => "head_on",
            Family::Gust => "gust",
            Family::Mixed => "mixed",
            Family::BlindCorner => "blind_corner",
            Family::Doorway => "doorway",
            Family::Clutter => "clutter",
        }
    }

    /// One line saying what the family draws.
    pub fn summary(self) -> &'static str {
        match self {
            Family::Forest => "vertical cylinders of random radius at a given density in a rectangle",
            Family::Corridor => "a walled corridor with 1-4 turns (90 deg and oblique), random width, optional low ceiling",
            Family::Windows => "1-3 walls across the route, each with one hole at a random height and position",
            Family::Warehouse => "aisles between racks, known pallets, crates unknown to the planner on or next to the route",
            Family::Crossing => "open space with 1-3 intruders unknown to the planner crossing the reference",
            Family::HeadOn => "an intruder unknown to the planner coming along the reference towards the vehicle",
            Family::Gust => "disturbance windows pushing the vehicle towards a facade beside the route",
            Family::Mixed => "a seeded draw over forest, corridor, windows, warehouse, crossing, head_on and gust",
            Family::BlindCorner => "an L-shaped corridor with an unknown crate or person just past the corner",
            Family::Doorway => "a corridor with an unknown person stepping out of a side door into the route",
            Family::Clutter => "a room of unknown boxes and posts, some as triangle meshes",
        }
    }

    /// The family's own parameters ([`COMMON`] comes on top for every family but `mixed`).
    pub fn params(self) -> &'static [ParamDef] {
        match self {
            Family::Forest => forest::PARAMS,
            Family::Corridor => corridor::PARAMS,
            Family::Windows => windows::PARAMS,
            Family::Warehouse => warehouse::PARAMS,
            Family::Crossing => crossing::PARAMS,
            Family::HeadOn => head_on::PARAMS,
            Family::Gust => gust::PARAMS,
            Family::Mixed => mixed::PARAMS,
            Family::BlindCorner => blind_corner::PARAMS,
            Family::Doorway => doorway::PARAMS,
            Family::Clutter => clutter::PARAMS,
        }
    }

    /// Every parameter of the family: its own, then [`COMMON`] (none for `mixed`, which passes
    /// each family its own).
    pub fn all_params(self) -> impl Iterator<Item = &'static ParamDef> {
        let common: &'static [ParamDef] = if self == Family::Mixed { &[] } else { COMMON };
        self.params().iter().chain(common.iter())
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Family {
    type Err = GenerateError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Family::ALL
            .into_iter()
            .find(|f| f.name() == s.trim())
            .ok_or_else(|| GenerateError::UnknownFamily(s.to_string()))
    }
}

/// One parameter of a family: name, unit, default and allowed range (inclusive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamDef {
    /// Name, as in `--set forest.density=0.2`.
    pub name: &'static str,
    /// Unit (`m`, `s`, `m/s`, `N`, `deg`, `1/m^2`, `count`, `probability`).
    pub unit: &'static str,
    /// Default value.
    pub default: f64,
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
    /// Whether the value must be a whole number.
    pub integer: bool,
    /// What it sets.
    pub doc: &'static str,
}

/// Shortest generated reference duration t_d (s).
pub const MIN_DURATION_S: f64 = 0.5;

/// Parameters shared by every family (set per family: `forest.reference_speed=1.5`).
pub const COMMON: &[ParamDef] = &[
    ParamDef {
        name: "reference_speed",
        unit: "m/s",
        default: 1.0,
        min: 0.3,
        max: 12.0,
        integer: false,
        doc: "reference speed: the duration t_d is the route's estimated length over this speed",
    },
    ParamDef {
        name: "margin",
        unit: "m",
        default: 0.25,
        min: 0.1,
        max: 0.5,
        integer: false,
        doc: "planner margin (obstacle inflation); passages are at least 0.35 + 2 x margin",
    },
];

/// Why a scene could not be generated.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    /// The family name is not one of [`Family::ALL`].
    #[error("unknown family `{0}` (allowed: forest, corridor, windows, warehouse, crossing, head_on, gust, mixed, blind_corner, doorway, clutter)")]
    UnknownFamily(String),
    /// A `--set` item is malformed, names an unknown parameter or is out of its range.
    #[error("--set {item}: {message}")]
    Param {
        /// The `--set` item as given.
        item: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// No valid scene was drawn within [`MAX_REDRAWS`] redraws.
    #[error("family `{family}`, seed {seed}: no valid scene in {tries} draws (last: {last})")]
    Exhausted {
        /// Family.
        family: Family,
        /// Seed.
        seed: u64,
        /// Draws tried.
        tries: u32,
        /// Why the last draw was rejected.
        last: String,
    },
}

/// Parameter values for every family: defaults unless set by `--set family.param=value`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Settings {
    values: BTreeMap<(Family, &'static str), f64>,
}

impl Settings {
    /// Settings from `family.param=value` items.
    ///
    /// # Errors
    /// [`GenerateError::Param`] naming the item: not `family.param=value`, an unknown family
    /// or parameter (with the allowed ones), a value that is not a number, not whole where a
    /// whole number is required, or outside the parameter's range.
    pub fn parse(items: &[String]) -> Result<Settings, GenerateError> {
        let mut s = Settings::default();
        for item in items {
            s.set(item)?;
        }
        s.check()?;
        Ok(s)
    }

    /// Settings from `family.param=value` items for generating `family`: as
    /// [`Settings::parse`], and every item must be a parameter of `family` itself (`mixed`,
    /// which draws every other family, takes the parameters of all of them).
    ///
    /// # Errors
    /// As [`Settings::parse`], and [`GenerateError::Param`] naming an item of another family.
    ///
    /// # Example
    /// ```
    /// use quadnav::generate::{Family, Settings};
    /// let items = ["forest.height=6".to_string()];
    /// assert!(Settings::parse_for(Family::Mixed, &items).is_ok());
    /// let e = Settings::parse_for(Family::Corridor, &items).unwrap_err();
    /// assert!(e.to_string().contains("corridor"));
    /// ```
    pub fn parse_for(family: Family, items: &[String]) -> Result<Settings, GenerateError> {
        let settings = Settings::parse(items)?;
        if family != Family::Mixed {
            for item in items {
                let of = item.split('.').next().unwrap_or_default().trim();
                if of != family.name() {
                    return Err(GenerateError::Param {
                        item: item.clone(),
                        message: format!(
                            "a parameter of family `{of}`, but the scene is drawn from `{family}` \
                             (which would ignore it): set `{family}.…` parameters, or draw from \
                             `mixed`, which takes every family's"
                        ),
                    });
                }
            }
        }
        Ok(settings)
    }

    /// Sets one `family.param=value` item (ranges checked; cross-parameter rules are checked
    /// by [`Settings::parse`]).
    fn set(&mut self, item: &str) -> Result<(), GenerateError> {
        let err = |m: String| GenerateError::Param {
            item: item.to_string(),
            message: m,
        };
        let (key, value) = item
            .split_once('=')
            .ok_or_else(|| err("must be FAMILY.PARAM=VALUE, e.g. forest.density=0.2".into()))?;
        let (fam, param) = key
            .trim()
            .split_once('.')
            .ok_or_else(|| err("the key must be FAMILY.PARAM, e.g. forest.density".into()))?;
        let family: Family = fam.parse().map_err(|e: GenerateError| err(e.to_string()))?;
        let def = family
            .all_params()
            .find(|p| p.name == param)
            .ok_or_else(|| {
                let names: Vec<&str> = family.all_params().map(|p| p.name).collect();
                err(format!(
                    "family `{family}` has no parameter `{param}` (its parameters: {})",
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    }
                ))
            })?;
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| err(format!("`{}` is not a number", value.trim())))?;
        if !(v.is_finite() && v >= def.min && v <= def.max) {
            return Err(err(format!(
                "{family}.{param} must be in [{}, {}] {}, got {v}",
                def.min, def.max, def.unit
            )));
        }
        if def.integer && v.fract() != 0.0 {
            return Err(err(format!(
                "{family}.{param} must be a whole number, got {v}"
            )));
        }
        self.values.insert((family, def.name), v);
        Ok(())
    }

    /// Cross-parameter rules: every `*_min` is at most its `*_max`, passages at least
    /// `0.35 + 2 × margin`.
    fn check(&self) -> Result<(), GenerateError> {
        for family in Family::CONCRETE {
            for p in family.params() {
                if let Some(stem) = p.name.strip_suffix("_min") {
                    let max = format!("{stem}_max");
                    if !family.params().iter().any(|q| q.name == max) {
                        continue;
                    }
                    let (lo, hi) = (self.get(family, p.name), self.get(family, &max));
                    if lo > hi {
                        return Err(GenerateError::Param {
                            item: format!("{family}.{}", p.name),
                            message: format!(
                                "{family}.{} = {lo} must not exceed {family}.{max} = {hi}",
                                p.name
                            ),
                        });
                    }
                }
            }
            let passage = BODY_WIDTH_M + 2.0 * self.get(family, "margin");
            for p in family.params() {
                if p.unit == "m" && p.doc.starts_with("passage") {
                    let v = self.get(family, p.name);
                    if v < passage {
                        return Err(GenerateError::Param {
                            item: format!("{family}.{}", p.name),
                            message: format!(
                                "{family}.{} = {v} m is narrower than the body width plus twice the margin ({passage:.3} m)",
                                p.name
                            ),
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// The value of `family.param` (its default when not set).
    ///
    /// # Panics
    /// When the family has no such parameter: a programming error inside the generators.
    pub fn get(&self, family: Family, param: &str) -> f64 {
        let def = family
            .all_params()
            .find(|p| p.name == param)
            .unwrap_or_else(|| panic!("generator bug: `{family}` has no parameter `{param}`"));
        self.values
            .get(&(family, def.name))
            .copied()
            .unwrap_or(def.default)
    }

    /// The items set explicitly, as `family.param=value`, in a stable order.
    pub fn items(&self) -> Vec<String> {
        self.values
            .iter()
            .map(|((f, p), v)| format!("{f}.{p}={v}"))
            .collect()
    }
}

/// A generated scene.
#[derive(Clone, Debug)]
pub struct Generated {
    /// The family asked for.
    pub family: Family,
    /// The family that drew the scene (differs from `family` for `mixed`).
    pub drawn: Family,
    /// The seed.
    pub seed: u64,
    /// Draws rejected before this one.
    pub redraws: u32,
    /// The scene file's text.
    pub text: String,
    /// The scene as loaded from `text`.
    pub scene: Scene,
}

/// Seed of draw `k` from `seed`: SplitMix64 (Steele, Lea, Flood 2014) of `seed` mixed with the
/// SplitMix64 of `k`, masked to 53 bits so that it survives JSON readers that use doubles and
/// TOML integers. Used for generator redraws and for campaign scenes (scene `i` of a campaign
/// of seed `S` is generated with seed `sub_seed(S, i)`).
pub fn sub_seed(seed: u64, k: u64) -> u64 {
    splitmix64(seed ^ splitmix64(k.wrapping_add(0x5155_4144_4e41_5600))) & ((1u64 << 53) - 1)
}

/// One SplitMix64 output for state `x`.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// What a family's draw function gets: the parameters and the seeded stream.
pub struct Draw<'a> {
    /// Parameter values.
    pub settings: &'a Settings,
    /// The family drawing.
    pub family: Family,
    /// The draw's ChaCha8 stream.
    pub rng: ChaCha8Rng,
}

impl Draw<'_> {
    /// The value of one of the family's parameters.
    pub fn p(&self, name: &str) -> f64 {
        self.settings.get(self.family, name)
    }
    /// A whole-number parameter.
    pub fn n(&self, name: &str) -> usize {
        self.p(name).round().max(0.0) as usize
    }
    /// Uniform in `[lo, hi]` (`lo` when the range is empty).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        if hi > lo {
            self.rng.random_range(lo..=hi)
        } else {
            lo
        }
    }
    /// Uniform whole number in `[lo, hi]`.
    pub fn int(&mut self, lo: usize, hi: usize) -> usize {
        if hi > lo {
            self.rng.random_range(lo..=hi)
        } else {
            lo
        }
    }
    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.rng.random::<f64>() < p
    }
    /// `+1` or `-1`, evenly.
    pub fn sign(&mut self) -> f64 {
        if self.chance(0.5) {
            1.0
        } else {
            -1.0
        }
    }
    /// The smallest passage (m) this draw must keep: body width + 2 × margin.
    pub fn passage(&self) -> f64 {
        BODY_WIDTH_M + 2.0 * self.p("margin")
    }
}

/// Why a draw was rejected (it is redrawn).
#[derive(Debug)]
pub struct Reject(pub String);

/// What a family's draw produces before the common finishing: the spec and a description.
pub struct Drawn {
    /// The scene.
    pub spec: SceneSpec,
    /// One-line description of what was drawn.
    pub what: String,
}

/// Rounds to the millimetre (and to 1e-3 of every other unit).
pub fn mm(x: f64) -> f64 {
    let r = (x * 1000.0).round() / 1000.0;
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

/// [`mm`] on each component.
pub fn mm3(v: [f64; 3]) -> [f64; 3] {
    v.map(mm)
}

/// A new scene spec with the common settings: bounds, start and goal (m), duration (s) from
/// `route_length` (m) and the family's speed, planner margin and seed.
pub fn base_spec(
    d: &Draw<'_>,
    bounds: ([f64; 3], [f64; 3]),
    start: [f64; 3],
    goal: [f64; 3],
    route_length: f64,
    planner_seed: u64,
) -> SceneSpec {
    let mut spec = SceneSpec::placeholder();
    spec.bounds = crate::planning::Bounds {
        min: crate::math::Vec3::from_array(mm3(bounds.0)),
        max: crate::math::Vec3::from_array(mm3(bounds.1)),
    };
    spec.start = mm3(start);
    spec.goal = mm3(goal);
    // At least 0.5 s (a route of a few metres at the top speed of 12 m/s); the routes of every
    // family are long enough that the default speed never reaches the floor.
    spec.duration = mm((route_length / d.p("reference_speed")).max(MIN_DURATION_S));
    spec.planner.margin = mm(d.p("margin"));
    spec.planner.seed = planner_seed;
    spec.controllers = vec!["se3".into(), "imp".into(), "srf".into(), "vrf".into()];
    spec
}

/// A box obstacle: centre (m), size `[x, y, z]` (m), yaw (deg).
pub fn boxed(name: &str, center: [f64; 3], size: [f64; 3], yaw_deg: f64) -> ObstacleSpec {
    ObstacleSpec {
        name: Some(name.to_string()),
        shape: "box".into(),
        center: Some(mm3(center)),
        size: Some(mm3(size)),
        yaw_deg: (yaw_deg != 0.0).then_some(mm(yaw_deg)),
        ..ObstacleSpec::default()
    }
}

/// A sphere obstacle: centre (m), radius (m).
pub fn sphere(name: &str, center: [f64; 3], radius: f64) -> ObstacleSpec {
    ObstacleSpec {
        name: Some(name.to_string()),
        shape: "sphere".into(),
        center: Some(mm3(center)),
        radius: Some(mm(radius)),
        ..ObstacleSpec::default()
    }
}

/// A vertical cylinder standing on the ground: foot centre `(x, y)` (m), radius, height (m).
pub fn cylinder(name: &str, x: f64, y: f64, radius: f64, height: f64) -> ObstacleSpec {
    ObstacleSpec {
        name: Some(name.to_string()),
        shape: "cylinder".into(),
        center: Some(mm3([x, y, height / 2.0])),
        radius: Some(mm(radius)),
        height: Some(mm(height)),
        ..ObstacleSpec::default()
    }
}

/// Marks an obstacle unknown to the planner, with an optional motion.
pub fn unknown(mut o: ObstacleSpec, motion: Option<MotionSpec>) -> ObstacleSpec {
    o.known = Some(false);
    o.motion = motion;
    o
}

/// A `crossing` motion (see the README): on the reference point `r_r(at_time)` (plus
/// `offset`, m) at `at_time` (s), moving at `velocity` (m/s) inside `[start_time, end_time]`.
pub fn crossing_motion(
    at_time: f64,
    velocity: [f64; 3],
    start_time: f64,
    end_time: f64,
    offset: [f64; 3],
) -> MotionSpec {
    MotionSpec {
        kind: "crossing".into(),
        at_time: Some(mm(at_time)),
        velocity: Some(mm3(velocity)),
        start_time: Some(mm(start_time)),
        end_time: Some(mm(end_time)),
        offset: (offset != [0.0; 3]).then_some(mm3(offset)),
        ..MotionSpec::default()
    }
}

/// A disturbance force (N, world) over `[start, end]` (s).
pub fn disturbance(start: f64, end: f64, force: [f64; 3]) -> DisturbanceSpec {
    DisturbanceSpec {
        start: mm(start),
        end: mm(end),
        force: Some(mm3(force)),
        ..DisturbanceSpec::default()
    }
}

/// Draws one candidate of a concrete family.
fn draw_family(d: &mut Draw<'_>, planner_seed: u64) -> Result<Drawn, Reject> {
    match d.family {
        Family::Forest => forest::draw(d, planner_seed),
        Family::Corridor => corridor::draw(d, planner_seed),
        Family::Windows => windows::draw(d, planner_seed),
        Family::Warehouse => warehouse::draw(d, planner_seed),
        Family::Crossing => crossing::draw(d, planner_seed),
        Family::HeadOn => head_on::draw(d, planner_seed),
        Family::Gust => gust::draw(d, planner_seed),
        Family::BlindCorner => blind_corner::draw(d, planner_seed),
        Family::Doorway => doorway::draw(d, planner_seed),
        Family::Clutter => clutter::draw(d, planner_seed),
        Family::Mixed => unreachable!("mixed is resolved before drawing"),
    }
}

/// Generates one scene of `family` with `settings` from `seed`: a pure function of the three.
///
/// # Errors
/// [`GenerateError::Exhausted`] when no draw is valid within [`MAX_REDRAWS`] redraws (a
/// parameter set that cannot be satisfied).
pub fn generate(
    family: Family,
    settings: &Settings,
    seed: u64,
) -> Result<Generated, GenerateError> {
    let (drawn, fam_seed) = if family == Family::Mixed {
        mixed::pick(seed)
    } else {
        (family, seed)
    };
    let mut last = String::new();
    for k in 0..=MAX_REDRAWS {
        let draw_seed = sub_seed(fam_seed, u64::from(k));
        let mut d = Draw {
            settings,
            family: drawn,
            rng: ChaCha8Rng::seed_from_u64(draw_seed),
        };
        let planner_seed = sub_seed(draw_seed, 0x706c_616e);
        let candidate = match draw_family(&mut d, planner_seed) {
            Ok(c) => c,
            Err(Reject(why)) => {
                last = why;
                continue;
            }
        };
        let text = finish(family, drawn, settings, seed, k, candidate);
        match scene::parse(&text, &format!("generated {family} seed {seed}"), &[]) {
            Ok(scene) => {
                return Ok(Generated {
                    family,
                    drawn,
                    seed,
                    redraws: k,
                    text,
                    scene,
                })
            }
            Err(e) => last = e.to_string(),
        }
    }
    Err(GenerateError::Exhausted {
        family,
        seed,
        tries: MAX_REDRAWS + 1,
        last,
    })
}

/// The command that re-creates a generated scene.
pub fn command(family: Family, settings: &Settings, seed: u64) -> String {
    let mut c = format!("quadnav generate {family} --seed {seed}");
    for item in settings.items() {
        c.push_str(&format!(" --set {item}"));
    }
    c
}

/// Names, describes and serializes the drawn spec, with a header comment.
fn finish(
    family: Family,
    drawn: Family,
    settings: &Settings,
    seed: u64,
    redraws: u32,
    mut c: Drawn,
) -> String {
    c.spec.name = format!("{}-{seed}", drawn.name().replace('_', "-"));
    let via = if family == drawn {
        String::new()
    } else {
        format!(" (drawn by {family})")
    };
    c.spec.description = format!("{drawn}{via}: {}; seed {seed}, redraws {redraws}", c.what);
    // A drawn spec is finite (every generator draws within validated ranges).
    let body = c
        .spec
        .to_toml(TomlForm::Changes)
        .expect("generated scenes have a TOML form");
    format!(
        "# quadnav generated scene: family {drawn}{via}, seed {seed}, {redraws} redraw(s).\n\
         # {}\n# Re-create with: {}\n# Units: metres, seconds, degrees, newtons. World frame z up.\n\n{body}",
        drawn.summary(),
        command(family, settings, seed)
    )
}

/// Horizontal distance (m) between segments `a0→a1` and `b0→b1` (2-D, x and y).
pub fn segment_distance(a0: [f64; 2], a1: [f64; 2], b0: [f64; 2], b1: [f64; 2]) -> f64 {
    fn point_seg(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 {
            (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
    }
    fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    }
    let d1 = cross(a0, a1, b0);
    let d2 = cross(a0, a1, b1);
    let d3 = cross(b0, b1, a0);
    let d4 = cross(b0, b1, a1);
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return 0.0;
    }
    point_seg(a0, b0, b1)
        .min(point_seg(a1, b0, b1))
        .min(point_seg(b0, a0, a1))
        .min(point_seg(b1, a0, a1))
}

/// The families and every parameter with its unit, default and range, for `--help`.
pub fn help() -> String {
    let mut s = String::from(
        "Generate one random scene of a family as a scene file (the format of the built-in \
         scenes). Generation is a pure function of family, parameters and seed.\n\nFamilies and \
         parameters (--set FAMILY.PARAM=VALUE; unit, default, [allowed range]):\n",
    );
    for f in Family::ALL {
        s.push_str(&format!("\n{f}: {}\n", f.summary()));
        for p in f.all_params() {
            s.push_str(&format!(
                "  {f}.{:<16} {} (default {}, [{}, {}] {})\n",
                p.name, p.doc, p.default, p.min, p.max, p.unit
            ));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sub_seeds_differ_and_fit_53_bits() {
        let a = sub_seed(1, 0);
        let b = sub_seed(1, 1);
        let c = sub_seed(2, 0);
        assert!(a != b && a != c && b != c);
        for k in 0..100 {
            assert!(sub_seed(7, k) < 1 << 53);
        }
    }

    #[test]
    fn segment_distance_of_crossing_and_parallel_segments() {
        assert_eq!(
            segment_distance([0.0, 0.0], [2.0, 2.0], [0.0, 2.0], [2.0, 0.0]),
            0.0
        );
        let d = segment_distance([0.0, 0.0], [2.0, 0.0], [0.0, 1.5], [2.0, 1.5]);
        assert!((d - 1.5).abs() < 1e-12);
    }

    #[test]
    fn settings_reject_unknown_and_out_of_range() {
        let e = Settings::parse(&["forest.nope=1".into()])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no parameter `nope`") && e.contains("density"),
            "{e}"
        );
        let e = Settings::parse(&["forest.density=9".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("must be in"), "{e}");
        let e = Settings::parse(&["nowhere.x=1".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown family"), "{e}");
    }
}
