//! Seeded Monte Carlo campaigns: many generated (or given) scenes, each planned once and
//! flown by every controller at every sweep point, with exact confidence bounds on the
//! collision-free and goal-reached rates.
//!
//! A campaign is fixed by its [`Definition`] (family or scene files, parameters, count,
//! controllers, seed, sweeps). Scene `i` is generated from [`generate::sub_seed`]`(seed, i)`
//! (or is scene file `i mod files`, planned with that seed) and loaded once; its reference is
//! planned once and every controller × sweep point flies it. A sweep point is the scene with
//! the point's overrides ([`Scene::with_overrides`]) on that reference
//! ([`Prepared::with_scene`]), planned again only when the point changes what the plan is
//! computed from (a `planner.`, `start`, `goal`, `bounds`, `duration`, `yaw_deg` or known
//! obstacle field). The outputs in `DIR`:
//!
//! - `flights.csv` — one row per flight, in scene order ([`rows::COLUMNS`]);
//! - `campaign.json` — the definition and the statistics per controller × sweep point ×
//!   family ([`summary`]);
//! - `timings.csv`, `run.json` — wall-clock figures (not reproducible);
//! - `definition.json` — the definition and the shard, to resume and to merge;
//! - `campaign.html` and figures (written by the report, `report::campaign`).
//!
//! `flights.csv` and `campaign.json` hold only what the definition determines: the same
//! definition gives the same bytes whatever `--jobs`, however often the run was interrupted
//! and resumed, and whether it ran in shards that were merged.

pub mod lines;
pub mod merge;
pub mod rows;
pub mod run;
pub mod stats;
pub mod summary;

use crate::control::ControllerSpec;
use crate::experiment::Prepared;
use crate::generate::{self, Family, GenerateError, Settings};
use crate::scene::Scene;
use crate::sim::Flight;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

pub use run::{check_jobs, run, run_in, take_folder, RunOptions, RunReport, MAX_JOBS};

/// Why a campaign could not be defined, run or merged.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A command-line flag is malformed or out of range.
    #[error("{flag}: {message}")]
    Flag {
        /// The flag, e.g. `--shard`.
        flag: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A family or family parameter is wrong.
    #[error(transparent)]
    Generate(#[from] GenerateError),
    /// A scene could not be loaded (scene files, or `--set` / `--sweep` overrides).
    #[error("scene {index}: {message}")]
    Scene {
        /// Index of the scene in the campaign.
        index: u64,
        /// The loader's message.
        message: String,
    },
    /// The output folder holds something else.
    #[error("{dir}: {message}")]
    Refused {
        /// The folder.
        dir: PathBuf,
        /// Why it is refused.
        message: String,
    },
    /// Shards that cannot be merged.
    #[error("merge: {0}")]
    Merge(String),
    /// The output folder is in use, holds files quadnav did not write or another run's
    /// results (see [`crate::output::folder`]).
    #[error(transparent)]
    Folder(#[from] crate::output::folder::FolderError),
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        message: String,
    },
}

impl CampaignError {
    pub(crate) fn flag(flag: &str, message: impl Into<String>) -> Self {
        CampaignError::Flag {
            flag: flag.to_string(),
            message: message.into(),
        }
    }
    pub(crate) fn io(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        CampaignError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }
}

/// Parses one controller name of a campaign (`pd`, `se3`, `imp`, `srf`, `vrf`, each optionally
/// with `+cbf`), with the `--controllers` flag named in the error.
///
/// # Errors
/// [`CampaignError::Flag`] for `--controllers` naming the unknown name and the allowed ones.
pub fn parse_controller(name: &str) -> Result<ControllerSpec, CampaignError> {
    name.parse::<ControllerSpec>()
        .map_err(|e| CampaignError::flag("--controllers", e.to_string()))
}

/// Flies one controller on a prepared scene: summary only (no log is kept, memory flat), or
/// with the per-step log when `keep_log`.
pub fn fly(prepared: &Prepared, controller: ControllerSpec, keep_log: bool) -> Flight {
    if keep_log {
        prepared.fly(controller)
    } else {
        Flight {
            log: Vec::new(),
            summary: prepared.fly_summary(controller),
            sensed: Vec::new(),
        }
    }
}

/// One swept parameter: a scene field (any key `--set` accepts but the scene's name,
/// description and controller list) and its values (TOML values as text).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Sweep {
    /// Dotted scene field, e.g. `control.vrf.k_m`.
    pub key: String,
    /// Values, in the order given.
    pub values: Vec<String>,
}

/// Where a campaign's scenes come from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Source {
    /// Generated by a family.
    Family(Family),
    /// Scene files (sorted paths as given); scene `i` is file `i mod len`.
    Scenes(Vec<String>),
}

/// Everything that determines a campaign's results (not `--jobs`, `--shard` or the folder).
///
/// In `definition.json` and `campaign.json` the family, the family parameters (`params`,
/// `family.param=value` items) and the controllers are written by name ([`DefinitionFile`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "DefinitionFile", try_from = "DefinitionFile")]
pub struct Definition {
    /// quadnav version that ran it (results may differ between versions).
    pub quadnav_version: String,
    /// Family or scene files.
    pub source: Source,
    /// Family parameters (their defaults unless set).
    pub settings: Settings,
    /// Scene field overrides applied to every scene (`key=value`).
    pub overrides: Vec<String>,
    /// Number of scenes.
    pub count: u64,
    /// Controllers, in order.
    pub controllers: Vec<ControllerSpec>,
    /// Campaign seed S.
    pub seed: u64,
    /// Swept fields; the grid is their Cartesian product, first sweep outermost.
    pub sweeps: Vec<Sweep>,
}

/// A [`Definition`] as `definition.json` and `campaign.json` hold it: names instead of types.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DefinitionFile {
    /// quadnav version that ran it.
    pub quadnav_version: String,
    /// `{"family": NAME}` or `{"scenes": [FILE, …]}`.
    pub source: SourceFile,
    /// Family parameters set (`family.param=value`), in canonical order.
    pub params: Vec<String>,
    /// Scene field overrides (`key=value`).
    pub overrides: Vec<String>,
    /// Number of scenes.
    pub count: u64,
    /// Controller names, in order.
    pub controllers: Vec<String>,
    /// Campaign seed S.
    pub seed: u64,
    /// Swept fields.
    pub sweeps: Vec<Sweep>,
}

/// [`Source`] by name.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SourceFile {
    /// Family name.
    Family(String),
    /// Scene files.
    Scenes(Vec<String>),
}

impl From<Definition> for DefinitionFile {
    fn from(d: Definition) -> Self {
        DefinitionFile {
            quadnav_version: d.quadnav_version,
            source: match d.source {
                Source::Family(f) => SourceFile::Family(f.name().to_string()),
                Source::Scenes(files) => SourceFile::Scenes(files),
            },
            params: d.settings.items(),
            overrides: d.overrides,
            count: d.count,
            controllers: d.controllers.iter().map(|c| c.to_string()).collect(),
            seed: d.seed,
            sweeps: d.sweeps,
        }
    }
}

impl TryFrom<DefinitionFile> for Definition {
    type Error = CampaignError;
    fn try_from(d: DefinitionFile) -> Result<Self, CampaignError> {
        Definition {
            quadnav_version: d.quadnav_version,
            source: match d.source {
                SourceFile::Family(f) => Source::Family(f.parse()?),
                SourceFile::Scenes(files) => Source::Scenes(files),
            },
            settings: Settings::parse(&d.params)?,
            overrides: d.overrides,
            count: d.count,
            controllers: d
                .controllers
                .iter()
                .map(|c| parse_controller(c))
                .collect::<Result<_, _>>()?,
            seed: d.seed,
            sweeps: d.sweeps,
        }
        .checked()
    }
}

impl Definition {
    fn checked(self) -> Result<Definition, CampaignError> {
        self.check()?;
        Ok(self)
    }
}

/// Most scenes in a campaign.
pub const MAX_COUNT: u64 = 1_000_000_000_000;
/// Most points of a sweep grid.
pub const MAX_GRID_POINTS: u64 = 100_000;

/// What `quadnav campaign` was given, before checking.
#[derive(Clone, Debug, Default)]
pub struct Request {
    /// `--family` (default `mixed`).
    pub family: Option<String>,
    /// `--scenes DIR_OR_GLOB`.
    pub scenes: Option<String>,
    /// `--count` (required with a family; default the number of files with `--scenes`).
    pub count: Option<u64>,
    /// `--controllers`.
    pub controllers: Vec<String>,
    /// `--seed`.
    pub seed: u64,
    /// `--set` items: `family.param=value` for generators, other keys are scene overrides.
    pub set: Vec<String>,
    /// `--sweep key=v1,v2,…` items.
    pub sweep: Vec<String>,
}

impl Definition {
    /// Checks a request and turns it into a definition.
    ///
    /// # Errors
    /// [`CampaignError`] naming the flag and the key: `--count 0`, an unknown family,
    /// parameter, controller or scene field, a value the field does not allow (checked on the
    /// built-in `office` scene), a key a campaign cannot apply (the scene's `controllers` list;
    /// for `--sweep` also a family parameter, the scene's name or description), an empty value
    /// list, or `--scenes` matching no file.
    pub fn from_request(r: &Request) -> Result<Definition, CampaignError> {
        if r.controllers.is_empty() {
            return Err(CampaignError::flag(
                "--controllers",
                "name at least one controller",
            ));
        }
        let mut controllers = Vec::new();
        for c in &r.controllers {
            let spec = parse_controller(c)?;
            if controllers.contains(&spec) {
                return Err(CampaignError::flag(
                    "--controllers",
                    format!("`{spec}` is listed twice"),
                ));
            }
            controllers.push(spec);
        }
        let (gen_items, overrides): (Vec<String>, Vec<String>) =
            r.set.iter().cloned().partition(|s| family_key(s));
        let source = match (&r.scenes, &r.family) {
            (Some(_), Some(_)) => {
                return Err(CampaignError::flag(
                    "--scenes",
                    "give either --family or --scenes, not both",
                ))
            }
            (Some(pattern), None) => {
                if !gen_items.is_empty() {
                    return Err(CampaignError::flag(
                        "--set",
                        "family parameters apply to --family campaigns, not to --scenes",
                    ));
                }
                Source::Scenes(scene_files(pattern)?)
            }
            (None, f) => Source::Family(f.as_deref().unwrap_or("mixed").parse()?),
        };
        let settings = match &source {
            Source::Family(f) => Settings::parse_for(*f, &gen_items)?,
            Source::Scenes(_) => Settings::default(),
        };
        let count = match (&source, r.count) {
            (_, Some(0)) => {
                return Err(CampaignError::flag(
                    "--count",
                    "must be at least 1 (the number of scenes)",
                ))
            }
            (_, Some(n)) => n,
            (Source::Scenes(files), None) => files.len() as u64,
            (Source::Family(_), None) => {
                return Err(CampaignError::flag(
                    "--count",
                    "is required with --family: the number of scenes",
                ))
            }
        };
        let mut sweeps = Vec::new();
        for item in &r.sweep {
            let s = parse_sweep(item)?;
            if sweeps.iter().any(|x: &Sweep| x.key == s.key) {
                return Err(CampaignError::flag(
                    "--sweep",
                    format!("`{}` is swept twice", s.key),
                ));
            }
            sweeps.push(s);
        }
        for o in &overrides {
            check_override("--set", o)?;
            let key = o.split_once('=').map_or(o.as_str(), |(k, _)| k).trim();
            if matches!(source, Source::Scenes(_)) && key == "planner.seed" {
                return Err(CampaignError::flag(
                    "--set",
                    format!(
                        "`{o}`: with --scenes, scene i is planned with seed sub_seed(--seed, i); \
                         choose the seeds with --seed (or sweep planner.seed)"
                    ),
                ));
            }
        }
        let def = Definition {
            quadnav_version: env!("CARGO_PKG_VERSION").to_string(),
            source,
            settings,
            overrides,
            count,
            controllers,
            seed: r.seed,
            sweeps,
        };
        def.check()?;
        Ok(def)
    }

    /// Checks the sizes a definition read from a file could get wrong: at least one scene and
    /// one controller, at most [`MAX_COUNT`] scenes and [`MAX_GRID_POINTS`] sweep points (the
    /// grid is built in memory), seeds within TOML's integers.
    ///
    /// # Errors
    /// [`CampaignError::Flag`] naming the flag.
    pub fn check(&self) -> Result<(), CampaignError> {
        if self.count == 0 || self.count > MAX_COUNT {
            return Err(CampaignError::flag(
                "--count",
                format!("must be 1 to {MAX_COUNT} scenes, got {}", self.count),
            ));
        }
        if self.controllers.is_empty() {
            return Err(CampaignError::flag(
                "--controllers",
                "name at least one controller",
            ));
        }
        if let Source::Scenes(files) = &self.source {
            if files.is_empty() {
                return Err(CampaignError::flag("--scenes", "matches no scene file"));
            }
        }
        let mut points: u64 = 1;
        for s in &self.sweeps {
            if s.values.is_empty() {
                return Err(CampaignError::flag(
                    "--sweep",
                    format!("`{}` has no value", s.key),
                ));
            }
            points = points.saturating_mul(s.values.len() as u64);
        }
        if points > MAX_GRID_POINTS {
            return Err(CampaignError::flag(
                "--sweep",
                format!(
                    "the sweeps make a grid of {points} points, more than {MAX_GRID_POINTS}: \
                     sweep fewer values, or run several campaigns"
                ),
            ));
        }
        Ok(())
    }

    /// The command line of this campaign, without `--out`, `--jobs` and the report flags:
    /// `campaign --family forest --count 40 --controllers se3,vrf --seed 1 …` (and `--shard
    /// K/N`). What the folder's journal and manifest record as its run.
    pub fn command(&self, shard: Option<Shard>) -> String {
        let mut c = String::from("campaign");
        match &self.source {
            Source::Family(f) => c.push_str(&format!(" --family {f}")),
            Source::Scenes(files) => c.push_str(&format!(" --scenes {}", files.join(","))),
        }
        c.push_str(&format!(
            " --count {} --controllers {} --seed {}",
            self.count,
            self.controllers
                .iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(","),
            self.seed
        ));
        for item in self.settings.items().iter().chain(&self.overrides) {
            c.push_str(&format!(" --set {item}"));
        }
        for s in &self.sweeps {
            c.push_str(&format!(" --sweep {}={}", s.key, s.values.join(",")));
        }
        if let Some(s) = shard {
            c.push_str(&format!(" --shard {}/{}", s.k, s.n));
        }
        c
    }

    /// The sweep grid: one list of `key=value` overrides per point (one empty point without
    /// sweeps), first sweep outermost.
    pub fn sweep_points(&self) -> Vec<Vec<String>> {
        let mut points = vec![Vec::new()];
        for s in &self.sweeps {
            let mut next = Vec::new();
            for p in &points {
                for v in &s.values {
                    let mut q = p.clone();
                    q.push(format!("{}={v}", s.key));
                    next.push(q);
                }
            }
            points = next;
        }
        points
    }

    /// The label of a sweep point in files: `key=value` items joined by `;` (empty without
    /// sweeps).
    pub fn sweep_label(point: &[String]) -> String {
        point.join(";")
    }

    /// Flights per scene: controllers × sweep points.
    pub fn flights_per_scene(&self) -> usize {
        self.controllers.len() * self.sweep_points().len()
    }
}

/// Whether a `--set` item is a family parameter (`forest.density=0.3`), not a scene field.
fn family_key(item: &str) -> bool {
    item.split('.')
        .next()
        .is_some_and(|f| f.parse::<Family>().is_ok())
}

/// Splits `key=v1,v2,…` (commas inside `[…]`, `{…}` or quotes belong to the value) and checks
/// that the key is one a sweep can apply.
fn parse_sweep(item: &str) -> Result<Sweep, CampaignError> {
    let (key, values) = item.split_once('=').ok_or_else(|| {
        CampaignError::flag(
            "--sweep",
            format!("`{item}` must be KEY=V1,V2,…, e.g. control.vrf.k_m=1,2,3"),
        )
    })?;
    let key = key.trim().to_string();
    let section = key.split('.').next().unwrap_or_default();
    if family_key(&key) {
        return Err(CampaignError::flag(
            "--sweep",
            format!(
                "`{key}`: a family parameter cannot be swept (each scene is generated once and \
                 flown at every sweep point); run one campaign per value with --set {key}=…"
            ),
        ));
    }
    if ["name", "description"].contains(&section) {
        return Err(CampaignError::flag(
            "--sweep",
            format!(
                "`{key}`: the scene's {section} changes no flight, so its sweep points would \
                 be the same flights under several labels; sweep a parameter of the flight"
            ),
        ));
    }
    let mut vals = Vec::new();
    let (mut depth, mut quoted, mut cur) = (0i32, false, String::new());
    for ch in values.chars() {
        match ch {
            '"' => quoted = !quoted,
            '[' | '{' if !quoted => depth += 1,
            ']' | '}' if !quoted => depth -= 1,
            _ => {}
        }
        if ch == ',' && depth == 0 && !quoted {
            vals.push(cur.trim().to_string());
            cur.clear();
        } else {
            cur.push(ch);
        }
    }
    vals.push(cur.trim().to_string());
    if vals.iter().any(|v| v.is_empty()) {
        return Err(CampaignError::flag(
            "--sweep",
            format!("`{item}`: empty value in the list"),
        ));
    }
    for v in &vals {
        check_override("--sweep", &format!("{key}={v}"))?;
    }
    Ok(Sweep { key, values: vals })
}

/// Checks that an override names a scene field a campaign uses and gives it an allowed value,
/// on the built-in `office` scene (so that an unknown key is refused before anything runs).
fn check_override(flag: &str, item: &str) -> Result<(), CampaignError> {
    let key = item.split_once('=').map_or(item, |(k, _)| k).trim();
    if key.split('.').next() == Some("controllers") {
        return Err(CampaignError::flag(
            flag,
            format!(
                "`{item}`: a campaign flies the controllers of --controllers, not the scene's \
                 `controllers` list"
            ),
        ));
    }
    let office = Scene::builtin("office").map_err(|e| CampaignError::flag(flag, e.to_string()))?;
    office.with_overrides([item]).map(|_| ()).map_err(|e| {
        let msg = e.to_string();
        let msg = msg
            .strip_prefix("built-in office: ")
            .unwrap_or(&msg)
            .to_string();
        CampaignError::flag(flag, format!("`{item}`: {msg}"))
    })
}

/// The scene files of `--scenes`: every `.toml` file of a folder, or the files matching a
/// pattern with `*` in its last component (`scenes/*.toml`), sorted.
fn scene_files(pattern: &str) -> Result<Vec<String>, CampaignError> {
    let path = std::path::Path::new(pattern);
    type Filter = Box<dyn Fn(&str) -> bool>;
    let (dir, filter): (PathBuf, Filter) = if path.is_dir() {
        (path.to_path_buf(), Box::new(|n: &str| n.ends_with(".toml")))
    } else if path.is_file() {
        return Ok(vec![pattern.to_string()]);
    } else {
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
            .to_string();
        if !name.contains('*') {
            return Err(CampaignError::flag(
                "--scenes",
                format!("`{pattern}` is neither a folder, a file nor a pattern with *"),
            ));
        }
        let parent = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."))
            .to_path_buf();
        let parts: Vec<String> = name.split('*').map(str::to_string).collect();
        (parent, Box::new(move |n: &str| glob_match(&parts, n)))
    };
    let rd = std::fs::read_dir(&dir).map_err(|e| CampaignError::io(&dir, e))?;
    let mut files: Vec<String> = rd
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .filter_map(|e| e.file_name().to_str().map(str::to_string))
        .filter(|n| filter(n))
        .map(|n| dir.join(n).to_string_lossy().into_owned())
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(CampaignError::flag(
            "--scenes",
            format!("`{pattern}` matches no scene file"),
        ));
    }
    Ok(files)
}

/// Whether `name` matches the pattern split at its `*`s.
fn glob_match(parts: &[String], name: &str) -> bool {
    let mut rest = name;
    for (i, p) in parts.iter().enumerate() {
        if i == 0 {
            match rest.strip_prefix(p.as_str()) {
                Some(r) => rest = r,
                None => return false,
            }
        } else if i + 1 == parts.len() {
            return rest.ends_with(p.as_str());
        } else {
            match rest.find(p.as_str()) {
                Some(k) => rest = &rest[k + p.len()..],
                None => return false,
            }
        }
    }
    rest.is_empty()
}

/// `--shard`: the `k`-th (1-based) of `n` disjoint slices of the scenes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This slice, 1 ≤ k ≤ n.
    pub k: u64,
    /// Number of slices.
    pub n: u64,
}

impl Shard {
    /// Parses `K/N`, or `auto`: `SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN` + 1 of
    /// `SLURM_ARRAY_TASK_COUNT` (SLURM job arrays), else `JOB_COMPLETION_INDEX` + 1 of
    /// `shard_count` (Kubernetes Indexed Jobs). `env` looks variables up.
    ///
    /// # Errors
    /// [`CampaignError::Flag`] for `--shard` (or `--shard-count`) saying what is allowed.
    pub fn parse(
        s: &str,
        shard_count: Option<u64>,
        env: &dyn Fn(&str) -> Option<String>,
    ) -> Result<Shard, CampaignError> {
        let num = |name: &str, v: &str| -> Result<u64, CampaignError> {
            v.trim().parse::<u64>().map_err(|_| {
                CampaignError::flag("--shard", format!("{name} = `{v}` is not a whole number"))
            })
        };
        let shard = if s.trim() == "auto" {
            if let (Some(id), Some(count)) =
                (env("SLURM_ARRAY_TASK_ID"), env("SLURM_ARRAY_TASK_COUNT"))
            {
                let id = num("SLURM_ARRAY_TASK_ID", &id)?;
                let min = match env("SLURM_ARRAY_TASK_MIN") {
                    Some(m) => num("SLURM_ARRAY_TASK_MIN", &m)?,
                    None => 0,
                };
                Shard {
                    k: id.saturating_sub(min) + 1,
                    n: num("SLURM_ARRAY_TASK_COUNT", &count)?,
                }
            } else if let Some(idx) = env("JOB_COMPLETION_INDEX") {
                let n = shard_count.ok_or_else(|| {
                    CampaignError::flag(
                        "--shard-count",
                        "is required with --shard auto under a Kubernetes Indexed Job (JOB_COMPLETION_INDEX is set): the job's completions",
                    )
                })?;
                Shard {
                    k: num("JOB_COMPLETION_INDEX", &idx)? + 1,
                    n,
                }
            } else {
                return Err(CampaignError::flag(
                    "--shard",
                    "auto needs SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT (SLURM job array) or JOB_COMPLETION_INDEX (Kubernetes Indexed Job) in the environment",
                ));
            }
        } else {
            let (k, n) = s.split_once('/').ok_or_else(|| {
                CampaignError::flag("--shard", format!("`{s}` must be K/N (e.g. 2/8) or auto"))
            })?;
            Shard {
                k: num("K", k)?,
                n: num("N", n)?,
            }
        };
        if shard.n == 0 || shard.k == 0 || shard.k > shard.n {
            return Err(CampaignError::flag(
                "--shard",
                format!(
                    "{}/{}: K must be in 1..=N and N at least 1",
                    shard.k, shard.n
                ),
            ));
        }
        Ok(shard)
    }

    /// Checks that the slice is one of a split of `count` scenes: 1 ≤ k ≤ n ≤ count (every
    /// shard has at least one scene).
    ///
    /// # Errors
    /// [`CampaignError::Flag`] for `--shard`.
    pub fn check(self, count: u64) -> Result<(), CampaignError> {
        if self.n == 0 || self.k == 0 || self.k > self.n {
            return Err(CampaignError::flag(
                "--shard",
                format!("{}/{}: K must be in 1..=N and N at least 1", self.k, self.n),
            ));
        }
        if self.n > count {
            return Err(CampaignError::flag(
                "--shard",
                format!(
                    "{}/{}: {} shards for {count} scene(s) (--count): a shard would hold no \
                     scene; split into at most {count}",
                    self.k, self.n, self.n
                ),
            ));
        }
        Ok(())
    }

    /// The scene indices `[lo, hi)` of this slice of `count` scenes: contiguous blocks,
    /// `lo = ⌊(k−1)·count/n⌋`, `hi = ⌊k·count/n⌋`.
    pub fn range(self, count: u64) -> (u64, u64) {
        let f = |k: u64| ((u128::from(k) * u128::from(count)) / u128::from(self.n)) as u64;
        (f(self.k - 1), f(self.k))
    }
}

/// One scene of a campaign, loaded once, before planning.
pub struct CampaignScene {
    /// Index in the campaign.
    pub index: u64,
    /// Family that drew it (for `mixed`, the family drawn); `None` for scene files.
    pub drawn: Option<Family>,
    /// Seed it was generated with (the planner seed for scene files).
    pub scene_seed: u64,
    /// Redraws of the generator (0 for files).
    pub redraws: u64,
    /// The scene, with the campaign's overrides (and, for scene files, the planner seed).
    pub scene: Scene,
    /// Where it came from (for messages).
    pub file: String,
}

impl CampaignScene {
    /// The `family` column: the family drawn, or `file`.
    pub fn family_label(&self) -> &'static str {
        self.drawn.map_or("file", Family::name)
    }
}

/// Scene `index` of the campaign: generated from `sub_seed(seed, index)`, or the file
/// `index mod files` with planner seed `sub_seed(seed, index)`; the campaign's overrides
/// applied.
///
/// # Errors
/// [`CampaignError`] when the generator has no valid draw, a file cannot be read, or the
/// scene with the overrides is not valid.
pub fn scene_at(def: &Definition, index: u64) -> Result<CampaignScene, CampaignError> {
    let seed = generate::sub_seed(def.seed, index);
    let scene_err = |e: crate::scene::SceneError| CampaignError::Scene {
        index,
        message: e.to_string(),
    };
    match &def.source {
        Source::Family(family) => {
            let g = generate::generate(*family, &def.settings, seed)?;
            Ok(CampaignScene {
                index,
                drawn: Some(g.drawn),
                scene_seed: seed,
                redraws: u64::from(g.redraws),
                scene: g.scene.with_overrides(&def.overrides).map_err(scene_err)?,
                file: format!("{family} seed {seed}"),
            })
        }
        Source::Scenes(files) => {
            let file = &files[(index % files.len() as u64) as usize];
            let text = std::fs::read_to_string(file)
                .map_err(|e| CampaignError::io(std::path::Path::new(file), e))?;
            let mut sets = def.overrides.clone();
            sets.push(format!("planner.seed={seed}"));
            Ok(CampaignScene {
                index,
                drawn: None,
                scene_seed: seed,
                redraws: 0,
                scene: crate::scene::parse(&text, file, &sets).map_err(scene_err)?,
                file: file.clone(),
            })
        }
    }
}

/// The shell command that re-flies one flight of the campaign: `generate` (for families) then
/// `run` with the controller, the overrides and the sweep point.
pub fn refly_command(
    def: &Definition,
    scene_seed: u64,
    scene_index: u64,
    controller: &str,
    sweep_label: &str,
) -> String {
    let mut sets: Vec<String> = def.overrides.clone();
    if !sweep_label.is_empty() {
        sets.extend(sweep_label.split(';').map(str::to_string));
    }
    let sets: String = sets
        .iter()
        .map(|s| format!(" --set '{s}'"))
        .collect::<String>();
    match &def.source {
        Source::Family(f) => {
            let mut gen = format!("quadnav generate {f} --seed {scene_seed}");
            for p in def.settings.items() {
                gen.push_str(&format!(" --set {p}"));
            }
            format!(
                "{gen} -o scene-{scene_index}.toml && quadnav run scene-{scene_index}.toml --controller {controller}{sets}"
            )
        }
        Source::Scenes(files) => {
            let file = &files[(scene_index % files.len() as u64) as usize];
            format!("quadnav run '{file}' --controller {controller} --seed {scene_seed}{sets}")
        }
    }
}
