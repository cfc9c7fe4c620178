//! Scenes: TOML files describing bounds, start, goal, timing, obstacles, disturbances and every
//! parameter. The three scenes of the thesis (§6.2) are built in; users copy one as a template
//! (`quadnav scene show office`).
//!
//! Loading goes: text → TOML table → `--set key=value` overrides → typed [`spec::SceneSpec`]
//! (unknown fields rejected) → validated [`Scene`]. Every error names the file, the field and
//! what is allowed.

pub mod builder;
mod convert;
mod deserialize;
mod disturbance;
pub mod spec;
pub mod validate;

pub use builder::{SceneBuilder, BUILT_IN_CODE};
pub use validate::{Budget, Checks, Limits};

use crate::control::{ControlConfig, ControllerSpec};
use crate::math::Vec3;
use crate::planning::{Bounds, PlannerConfig};
use crate::replan::{GovernorConfig, ReplanConfig};
use crate::safety::SensingConfig;
use crate::sim::{Disturbance, SimConfig};
use crate::vehicle::VehicleParams;
use crate::world::World;

/// The built-in scenes: name and TOML text.
pub const BUILTIN: [(&str, &str); 3] = [
    ("office", include_str!("../../scenes/office.toml")),
    ("outdoor", include_str!("../../scenes/outdoor.toml")),
    ("moving", include_str!("../../scenes/moving.toml")),
];

/// Why a scene could not be loaded or is not valid.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read the scene file: {source}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The name is neither a built-in scene nor an existing file.
    #[error(
        "`{0}` is neither a built-in scene (office, outdoor, moving) nor a scene file that exists"
    )]
    Unknown(String),
    /// The name is a built-in scene and also a file in the current folder: which one is meant
    /// is not clear (write `./NAME` for the file).
    #[error(
        "`{0}` is a built-in scene and also a file in the current folder: write `./{0}` for the file"
    )]
    Ambiguous(String),
    /// A field is missing, malformed or out of its allowed range.
    #[error("{file}: field `{field}`: {message}")]
    Invalid {
        /// The file (a path, `built-in NAME`, `built in code`, or `--set KEY=VALUE` when an
        /// override caused the problem).
        file: String,
        /// Dotted path of the field, e.g. `obstacle[3].radius`.
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
}

/// A scene, ready to plan and fly once [`Scene::validate`] passes (every scene the loader or
/// [`Scene::builder`] returns has passed it).
///
/// Two scenes are equal when they fly the same: every field but [`Scene::source`] and
/// [`Scene::table`] is compared.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct Scene {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Where it came from (file path or `built-in NAME`).
    pub source: String,
    /// Planner workspace (m).
    pub bounds: Bounds,
    /// Start (m).
    pub start: Vec3,
    /// Goal (m).
    pub goal: Vec3,
    /// Yaw reference (rad).
    pub yaw: f64,
    /// Reference duration t_d (s).
    pub duration: f64,
    /// Controllers `compare` flies by default.
    pub controllers: Vec<ControllerSpec>,
    /// Planner settings.
    pub planner: PlannerConfig,
    /// Simulation settings.
    pub sim: SimConfig,
    /// Latency and noise of the obstacle data the controllers, the filter and the replanner
    /// see (`[sensing]`); η_min and contacts always use the truth.
    pub sensing: SensingConfig,
    /// Vehicle.
    pub vehicle: VehicleParams,
    /// Controller parameters.
    pub control: ControlConfig,
    /// The path-parameter governor of the `+cbf` controllers (`[governor]`).
    pub governor: GovernorConfig,
    /// Disturbances.
    pub disturbances: Vec<Disturbance>,
    /// Obstacles.
    pub world: World,
    /// Online replanning (`[replan]`).
    pub replan: ReplanConfig,
    /// The scene file as a TOML table after overrides (empty for a scene built in code; the
    /// effective scene is [`Scene::to_toml`]).
    pub table: toml::Table,
    /// The budget limits the scene is validated against ([`Limits::DEFAULT`]; raised by
    /// `--allow-long`).
    pub limits: Limits,
}

impl PartialEq for Scene {
    fn eq(&self, o: &Self) -> bool {
        self.name == o.name
            && self.description == o.description
            && self.bounds == o.bounds
            && self.start == o.start
            && self.goal == o.goal
            && self.yaw == o.yaw
            && self.duration == o.duration
            && self.controllers == o.controllers
            && self.planner == o.planner
            && self.sim == o.sim
            && self.sensing == o.sensing
            && self.vehicle == o.vehicle
            && self.control == o.control
            && self.governor == o.governor
            && self.disturbances == o.disturbances
            && self.world == o.world
            && self.replan == o.replan
            && self.limits == o.limits
    }
}

impl Scene {
    /// The scene with more `key=value` overrides applied, as if they had been given after its
    /// own: `parse(text, file, a)?.with_overrides(b)` equals `parse(text, file, a ++ b)`. The
    /// overrides apply to [`Scene::table`] (the file after its overrides), or, for a scene
    /// built in code or changed since it was loaded, to its TOML form ([`Scene::to_spec`]).
    /// The result keeps the source and the limits, and is validated against those limits.
    ///
    /// # Errors
    /// The first problem, naming the override that caused it (`--set KEY=VALUE`), as
    /// [`parse`] does; [`SceneError::Invalid`] (field `(toml)`) when the scene has no TOML form.
    ///
    /// # Example
    /// ```
    /// let office = quadnav::scene::Scene::builtin("office")?;
    /// let strong = office.with_overrides(["control.vrf.k_r=12"])?;
    /// assert_eq!(strong.control.vrf.k_r, 12.0);
    /// assert_eq!(strong.world, office.world);
    /// # Ok::<(), quadnav::scene::SceneError>(())
    /// ```
    pub fn with_overrides(&self, overrides: impl IntoOverrides) -> Result<Scene, SceneError> {
        let overrides = overrides.into_overrides();
        if overrides.is_empty() {
            return Ok(self.clone());
        }
        let first =
            |errors: Vec<SceneError>| errors.into_iter().next().expect("at least one error");
        let file = self.source.as_str();
        let table_is_current = !self.table.is_empty()
            && from_table(self.table.clone(), file, &[], self.limits).is_ok_and(|s| s == *self);
        let table = if table_is_current {
            self.table.clone()
        } else {
            match toml::Value::try_from(self.to_spec()) {
                Ok(toml::Value::Table(t)) => t,
                Ok(_) => unreachable!("a scene spec serializes as a table"),
                Err(e) => return Err(invalid(file, "(toml)", e.to_string())),
            }
        };
        from_table(table, file, &overrides, self.limits).map_err(first)
    }

    /// A built-in scene (`office`, `outdoor`, `moving`) with no override.
    ///
    /// # Errors
    /// [`SceneError::Unknown`] for another name.
    pub fn builtin(name: &str) -> Result<Scene, SceneError> {
        let text = builtin_text(name).ok_or_else(|| SceneError::Unknown(name.to_string()))?;
        parse(text, &format!("built-in {name}"), [])
    }
}

/// `key=value` overrides as [`load`] and [`parse`] take them: `[]`, `["planner.seed=3"]`,
/// `&["a=1".to_string()]`, a `&[&str]` or `&[String]` slice, a `Vec<String>` or `Vec<&str>`.
///
/// By-value arrays are arrays of `&str` (so that an empty `[]` needs no annotation); arrays of
/// `String` are taken by reference.
pub trait IntoOverrides {
    /// The overrides as owned strings, in order (later ones win).
    fn into_overrides(self) -> Vec<String>;
}

impl<const N: usize> IntoOverrides for [&str; N] {
    fn into_overrides(self) -> Vec<String> {
        self.iter().map(|s| s.to_string()).collect()
    }
}

impl<const N: usize> IntoOverrides for &[String; N] {
    fn into_overrides(self) -> Vec<String> {
        self.to_vec()
    }
}

impl IntoOverrides for &[&str] {
    fn into_overrides(self) -> Vec<String> {
        self.iter().map(|s| s.to_string()).collect()
    }
}

impl IntoOverrides for &[String] {
    fn into_overrides(self) -> Vec<String> {
        self.to_vec()
    }
}

impl IntoOverrides for Vec<String> {
    fn into_overrides(self) -> Vec<String> {
        self
    }
}

impl IntoOverrides for &Vec<String> {
    fn into_overrides(self) -> Vec<String> {
        self.clone()
    }
}

impl IntoOverrides for Vec<&str> {
    fn into_overrides(self) -> Vec<String> {
        self.into_iter().map(str::to_string).collect()
    }
}

/// Loads a scene by built-in name or path, applying `key=value` overrides, validated against
/// [`Limits::DEFAULT`].
///
/// A name is looked up as follows: an argument containing `/` (or `\\`) or ending in `.toml`
/// is always a path; otherwise a built-in name (`office`, `outdoor`, `moving`) is the built-in
/// scene — unless a file of that name exists in the current folder, which is refused as
/// [`SceneError::Ambiguous`] (write `./office` for the file) instead of silently ignored; any
/// other name is a path.
pub fn load(
    name_or_path: impl AsRef<str>,
    overrides: impl IntoOverrides,
) -> Result<Scene, SceneError> {
    load_with(name_or_path, overrides, Limits::DEFAULT)
}

/// As [`load`], validated against `limits` (e.g. [`Limits::LONG`] for `--allow-long`).
pub fn load_with(
    name_or_path: impl AsRef<str>,
    overrides: impl IntoOverrides,
    limits: Limits,
) -> Result<Scene, SceneError> {
    let (text, file) = read_source(name_or_path.as_ref())?;
    parse_with(&text, &file, overrides, limits)
}

/// Every problem of a scene by built-in name or path (see [`load`]): an empty list when it is
/// valid. What `quadnav scene check` reports.
pub fn check_source(
    name_or_path: impl AsRef<str>,
    overrides: impl IntoOverrides,
) -> Vec<SceneError> {
    match read_source(name_or_path.as_ref()) {
        Ok((text, file)) => check(&text, &file, overrides),
        Err(e) => vec![e],
    }
}

/// The text and the file name of a scene argument, by the rule of [`load`].
fn read_source(name_or_path: &str) -> Result<(String, String), SceneError> {
    let path = std::path::Path::new(name_or_path);
    let explicit_path = name_or_path.contains('/')
        || name_or_path.contains('\\')
        || name_or_path.ends_with(".toml");
    if !explicit_path {
        if let Some((name, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            if path.exists() {
                return Err(SceneError::Ambiguous(name_or_path.to_string()));
            }
            return Ok((text.to_string(), format!("built-in {name}")));
        }
    }
    if !path.exists() {
        return Err(SceneError::Unknown(name_or_path.to_string()));
    }
    let text = read_limited(path).map_err(|e| match e {
        ReadError::Io(source) => SceneError::Io {
            file: name_or_path.to_string(),
            source,
        },
        ReadError::TooLarge(message) => invalid(name_or_path, "(file)", message),
    })?;
    Ok((text, name_or_path.to_string()))
}

enum ReadError {
    Io(std::io::Error),
    TooLarge(String),
}

/// The text of a scene file, read only up to [`validate::limits::SCENE_BYTES_MAX`] bytes (a
/// larger file is refused by its size before it is parsed). Any readable file is taken, a
/// pipe too (`quadnav scene check <(quadnav generate forest)`).
fn read_limited(path: &std::path::Path) -> Result<String, ReadError> {
    use std::io::Read as _;
    let max = validate::limits::SCENE_BYTES_MAX;
    let f = std::fs::File::open(path).map_err(ReadError::Io)?;
    let meta = f.metadata().map_err(ReadError::Io)?;
    if meta.is_file() && meta.len() > max {
        return Err(ReadError::TooLarge(validate::too_large(meta.len())));
    }
    let mut bytes = Vec::new();
    f.take(max + 1)
        .read_to_end(&mut bytes)
        .map_err(ReadError::Io)?;
    if bytes.len() as u64 > max {
        return Err(ReadError::TooLarge(validate::too_large(bytes.len() as u64)));
    }
    String::from_utf8(bytes).map_err(|e| {
        ReadError::Io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text ({e})"),
        ))
    })
}

/// The TOML text of a built-in scene.
pub fn builtin_text(name: &str) -> Option<&'static str> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

fn invalid(file: &str, field: impl Into<String>, message: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        file: file.to_string(),
        field: field.into(),
        message: message.into(),
    }
}

/// Parses scene text (`file` names it in errors) with `key=value` overrides and validates it
/// against [`Limits::DEFAULT`].
///
/// # Errors
/// The first problem; [`check`] lists them all. A problem caused by an override names it
/// (`--set KEY=VALUE`) instead of the file.
pub fn parse(text: &str, file: &str, overrides: impl IntoOverrides) -> Result<Scene, SceneError> {
    parse_with(text, file, overrides, Limits::DEFAULT)
}

/// As [`parse`], validated against `limits`.
pub fn parse_with(
    text: &str,
    file: &str,
    overrides: impl IntoOverrides,
    limits: Limits,
) -> Result<Scene, SceneError> {
    run(text, file, &overrides.into_overrides(), limits)
        .map_err(|errors| errors.into_iter().next().expect("at least one error"))
}

/// Every problem of scene text with overrides (empty when it is valid): every unknown field
/// and type error, every structural and range problem (a syntax error, a file above the size
/// budget or a required top-level field that cannot be read stops the range checks).
pub fn check(text: &str, file: &str, overrides: impl IntoOverrides) -> Vec<SceneError> {
    run(text, file, &overrides.into_overrides(), Limits::DEFAULT)
        .err()
        .unwrap_or_default()
}

fn run(
    text: &str,
    file: &str,
    overrides: &[String],
    limits: Limits,
) -> Result<Scene, Vec<SceneError>> {
    validate::text_budget(text).map_err(|message| vec![invalid(file, "(file)", message)])?;
    let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        vec![invalid(
            file,
            "(syntax)",
            e.to_string().trim_end().replace('\n', " | "),
        )]
    })?;
    from_table(table, file, overrides, limits)
}

/// As [`parse_with`] for a scene file already read as a TOML table (a multi-vehicle scene
/// reads its shared part this way, after taking out its own sections).
///
/// # Errors
/// The first problem, as [`parse`].
pub fn parse_table(
    table: toml::Table,
    file: &str,
    overrides: impl IntoOverrides,
    limits: Limits,
) -> Result<Scene, SceneError> {
    from_table(table, file, &overrides.into_overrides(), limits)
        .map_err(|errors| errors.into_iter().next().expect("at least one error"))
}

/// Applies `key=value` overrides to a scene file's TOML table as [`parse`] does (dotted keys,
/// numeric segments index arrays of tables; values in TOML, or bare strings).
///
/// # Errors
/// [`SceneError::Invalid`] naming the override (`--set KEY=VALUE`) and the field it could not
/// set.
pub fn apply_overrides(table: &mut toml::Table, overrides: &[String]) -> Result<(), SceneError> {
    for o in overrides {
        apply_override(table, o)
            .map_err(|(field, message)| invalid(&format!("--set {o}"), field, message))?;
    }
    Ok(())
}

/// The scene of a TOML table with `key=value` overrides applied, validated against `limits`.
fn from_table(
    mut table: toml::Table,
    file: &str,
    overrides: &[String],
    limits: Limits,
) -> Result<Scene, Vec<SceneError>> {
    let mut errors = Vec::new();
    for o in overrides {
        if let Err((field, message)) = apply_override(&mut table, o) {
            errors.push(invalid(&format!("--set {o}"), field, message));
        }
    }
    if let Err((field, message)) = migrate(&mut table) {
        errors.push(blame(invalid(file, field, message), overrides));
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let collected = deserialize::collect(table.clone());
    let mut errors: Vec<SceneError> = collected
        .errors
        .iter()
        .map(|(field, message)| blame(invalid(file, field.as_str(), message.as_str()), overrides))
        .collect();
    let Some(spec) = collected.spec.clone() else {
        if errors.is_empty() {
            errors.push(invalid(file, "(top level)", "not a scene"));
        }
        return Err(errors);
    };
    let mut ck = Checks::new(file);
    let mut scene = convert::from_spec(spec, file, table, &mut ck);
    scene.limits = limits;
    if collected.foundation {
        scene.check_into(&mut ck);
    }
    errors.extend(
        ck.into_errors()
            .into_iter()
            .filter(|e| match e {
                SceneError::Invalid { field, .. } => !collected.follows_from_removal(field),
                _ => true,
            })
            .map(|e| blame(e, overrides)),
    );
    if errors.is_empty() {
        Ok(scene)
    } else {
        Err(errors)
    }
}

/// The governor's fields as scene files of quadnav 0.1 wrote them in `[control.cbf]`, and
/// their names in `[governor]` today.
const GOVERNOR_FIELDS: [(&str, &str); 6] = [
    ("governor", "enabled"),
    ("governor_error_m", "error_m"),
    ("governor_span_m", "span_m"),
    ("governor_time_constant_s", "time_constant_s"),
    ("governor_hold_s", "hold_s"),
    ("governor_max_delay_s", "max_delay_s"),
];

/// Moves the governor's fields from `[control.cbf]`, where earlier scene files (and campaign
/// definitions' `--set control.cbf.governor…` overrides) put them, to `[governor]`. A field set
/// in both places is an error naming both.
fn migrate(table: &mut toml::Table) -> Result<(), (String, String)> {
    let Some(toml::Value::Table(cbf)) = table
        .get_mut("control")
        .and_then(|c| c.as_table_mut())
        .and_then(|c| c.get_mut("cbf"))
    else {
        return Ok(());
    };
    let mut moved = Vec::new();
    for (old, new) in GOVERNOR_FIELDS {
        if let Some(v) = cbf.remove(old) {
            moved.push((old, new, v));
        }
    }
    if moved.is_empty() {
        return Ok(());
    }
    let governor = table
        .entry("governor")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let Some(governor) = governor.as_table_mut() else {
        return Err((
            "governor".into(),
            "must be a table (the governor's settings)".into(),
        ));
    };
    for (old, new, v) in moved {
        if governor.contains_key(new) {
            return Err((
                format!("control.cbf.{old}"),
                format!("is set here and as `governor.{new}`: set it once, in [governor]"),
            ));
        }
        governor.insert(new.to_string(), v);
    }
    Ok(())
}

/// Names the override as the culprit of an error on a field it set (the last such override).
fn blame(e: SceneError, overrides: &[String]) -> SceneError {
    let SceneError::Invalid {
        file,
        field,
        message,
    } = e
    else {
        return e;
    };
    let culprit = overrides.iter().rev().find(|o| {
        let key = o.split_once('=').map_or(o.as_str(), |(k, _)| k).trim();
        // `obstacle.3.radius` sets the field the loader calls `obstacle[3].radius`.
        let key = key
            .split('.')
            .map(|seg| {
                if !seg.is_empty() && seg.bytes().all(|b| b.is_ascii_digit()) {
                    format!("[{seg}]")
                } else {
                    format!(".{seg}")
                }
            })
            .collect::<String>();
        let key = key.trim_start_matches('.');
        field == key
            || field.starts_with(&format!("{key}."))
            || field.starts_with(&format!("{key}["))
    });
    SceneError::Invalid {
        file: culprit.map_or(file, |o| format!("--set {o}")),
        field,
        message,
    }
}

/// Applies one `key=value` override (`key` dotted, numeric segments index arrays of tables;
/// `value` a TOML value, or a bare string).
fn apply_override(table: &mut toml::Table, o: &str) -> Result<(), (String, String)> {
    let (key, value) = o.split_once('=').ok_or_else(|| {
        (
            o.to_string(),
            "an override must be KEY=VALUE, e.g. control.vrf.k_r=4 or planner.seed=3".to_string(),
        )
    })?;
    let key = key.trim();
    let value = value.trim();
    let parsed: toml::Value = match format!("v = {value}").parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(value.to_string())),
        Err(_) => toml::Value::String(value.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err((key.to_string(), "empty segment in the key".into()));
    }
    let mut root = toml::Value::Table(std::mem::take(table));
    let res = set_path(&mut root, &parts, 0, parsed);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    res
}

fn set_path(
    cur: &mut toml::Value,
    parts: &[&str],
    i: usize,
    value: toml::Value,
) -> Result<(), (String, String)> {
    let seg = parts[i];
    let last = i + 1 == parts.len();
    let here = || parts[..=i].join(".");
    let next: &mut toml::Value = match cur {
        toml::Value::Table(t) => {
            if last {
                t.insert(seg.to_string(), value);
                return Ok(());
            }
            t.entry(seg.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        }
        toml::Value::Array(a) => {
            let n = a.len();
            let idx: usize = seg.parse().map_err(|_| {
                (
                    here(),
                    format!("`{seg}` must be an index into an array of {n} items"),
                )
            })?;
            let item = a.get_mut(idx).ok_or_else(|| {
                (
                    here(),
                    format!("index {idx} out of range (array has {n} items)"),
                )
            })?;
            if last {
                *item = value;
                return Ok(());
            }
            item
        }
        _ => {
            return Err((
                parts[..i].join("."),
                "is a value, not a table: cannot set a field inside it".to_string(),
            ))
        }
    };
    set_path(next, parts, i + 1, value)
}

#[cfg(test)]
mod raycast_tests {
    #[test]
    fn given_the_built_in_scenes_then_every_hit_is_the_reference_casts_to_the_bit() {
        // GIVEN the built-in scenes and the office as a mesh
        let mut worlds: Vec<_> = ["office", "outdoor", "moving"]
            .iter()
            .map(|n| super::Scene::builtin(n).unwrap().world)
            .collect();
        worlds.push(super::load("scenes/office_mesh.toml", []).unwrap().world);
        // WHEN rays are cast from anywhere in any direction THEN every range is the reference
        // casts' to the bit (`world::raycast`), many rays hit, and ties are rare
        let (rays, hits, ties, beyond) =
            crate::world::raycast::reference::assert_casts_match(&worlds, 33);
        assert!(hits > rays / 4, "{hits} of {rays}");
        assert!(
            ties < rays / 200,
            "{ties} ties ({beyond} beyond 0) of {rays}"
        );
        // AND bundles of rays from one origin (cameras, LiDARs, random) give every ray's own
        // cast to the bit; ties at range 0 from bundles cast from an obstacle's centre inside
        // overlapping walls (19 125 of these 910 669 rays), a few beyond (8: faces that touch)
        let (rays, hits, ties, beyond) =
            crate::world::raycast::reference::assert_bundles_match(&worlds, 35, 60);
        assert!(hits > rays / 4, "{hits} of {rays}");
        assert!(
            ties < rays / 20 && beyond < rays / 10_000,
            "{ties} ties ({beyond} beyond 0) of {rays}"
        );
    }
}
