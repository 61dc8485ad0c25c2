//! Loading a configuration from layers: the embedded defaults ([`DEFAULT_TOML`], the single
//! source of every default), then TOML texts (files), then single keys (`--set`, a command's
//! flags, a sweep's axes), in order. Each key remembers the layer that set it, with the file
//! line taken from the TOML parser's spans, so that every problem names where it came from.
//!
//! [`Builder::build`] reports *every* problem at once: unknown keys, malformed values, values
//! of the wrong type (each replaced by its default so that the others are still found), and
//! then every range and consistency rule of [`Spec::check`]. The library reads no file: the
//! caller passes the text and the name to show for it.
//!
//! The layers hold every table of the defaults; the run configuration ([`Spec`]) is all of
//! them but the sections in [`OUTSIDE_RUN`], which a front end reads on its own with
//! [`Builder::section`] (`[reproduce]`, the study's settings: editing it changes no run).

use crate::rules::Violation;
use crate::spec::Spec;
use crate::valid::Valid;
use aru_params::{FieldError, Section};
use serde::Deserialize;
use serde::de::DeserializeOwned;
use std::collections::BTreeMap;
use std::fmt;
use toml::{Table, Value};

/// The embedded defaults, with a comment on every key (printed by `aru config default`).
pub const DEFAULT_TOML: &str = include_str!("default.toml");

/// Sections of the defaults that are not part of a run's configuration: not in [`Spec`], not
/// in its hash, not saved beside results. `[reproduce]` holds the settings of `aru
/// reproduce`'s study (its seeds, episodes and grid sizes), read by the study itself;
/// `[multi]` the team of `aru multi` and `aru.multi` (`aru_uav::multi::MultiParams`), which
/// no single-UAV run reads.
pub const OUTSIDE_RUN: [&str; 2] = ["reproduce", "multi"];

/// Where a key's value came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origin {
    /// The embedded defaults.
    Default,
    /// A TOML text (file), with the key's line when known.
    File {
        /// The name shown, e.g. the file's path.
        name: String,
        /// 1-based line of the key.
        line: Option<usize>,
    },
    /// A `--set section.key=value` argument.
    Set {
        /// The argument as given.
        arg: String,
    },
    /// Anything else that set the key: a command's flag (`--episodes 5`), a sweep's axis.
    Other {
        /// How to name it, e.g. `--episodes 5`.
        label: String,
    },
}

impl Origin {
    /// A command-line flag or another named source.
    pub fn other(label: impl Into<String>) -> Self {
        Self::Other {
            label: label.into(),
        }
    }
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Origin::Default => f.write_str("the defaults"),
            Origin::File {
                name,
                line: Some(l),
            } => write!(f, "{name} line {l}"),
            Origin::File { name, line: None } => f.write_str(name),
            Origin::Set { arg } => write!(f, "--set {}", arg.escape_debug()),
            Origin::Other { label } => f.write_str(label),
        }
    }
}

/// One problem of a configuration, located.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// The dotted key, when the problem concerns one.
    pub key: Option<String>,
    /// Where the offending value was set (`None`: a file as a whole, or several layers).
    pub origin: Option<Origin>,
    /// What is wrong, with the value and the allowed range.
    pub message: String,
    /// How to fix it, where a fix is known.
    pub hint: Option<String>,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.key, &self.origin) {
            (Some(k), Some(Origin::Default)) => {
                write!(f, "config key `{k}` (its default, with your settings): ")?
            }
            (Some(k), Some(o)) => write!(f, "config key `{k}` (set in {o}): ")?,
            (Some(k), None) => write!(f, "config key `{k}`: ")?,
            (None, Some(o)) => write!(f, "{o}: ")?,
            (None, None) => {}
        }
        f.write_str(&self.message)
    }
}

/// A refused configuration: every problem found, in the order of the layers and keys.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct ConfigError {
    /// The problems, at least one.
    pub problems: Vec<Problem>,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.problems.as_slice() {
            [one] => write!(f, "{one}"),
            many => {
                write!(f, "{} problems in the configuration:", many.len())?;
                for p in many {
                    write!(f, "\n  - {p}")?;
                }
                Ok(())
            }
        }
    }
}

impl ConfigError {
    /// The first hint of any problem.
    pub fn hint(&self) -> Option<&str> {
        self.problems.iter().find_map(|p| p.hint.as_deref())
    }
}

/// A configuration being assembled from layers. Cheap to clone, so a sweep clones the base
/// once per point and adds its axes' values.
#[derive(Debug, Clone)]
pub struct Builder {
    defaults: Table,
    table: Table,
    origins: BTreeMap<String, Origin>,
    problems: Vec<Problem>,
    /// The bytes of the file `scene.file` names, with the name to show (its resolved path).
    scene_bytes: Option<(String, std::sync::Arc<[u8]>)>,
    recorded_scene_hash: Option<String>,
    /// The most memory the scene may need, bytes ([`Builder::scene_memory_limit`]).
    scene_memory_bytes: u64,
}

impl Default for Builder {
    fn default() -> Self {
        Self::new()
    }
}

impl Builder {
    /// The embedded defaults, nothing else.
    pub fn new() -> Self {
        let (defaults, problems) = match DEFAULT_TOML.parse::<Table>() {
            Ok(t) => (t, Vec::new()),
            Err(e) => (
                Table::new(),
                vec![Problem {
                    key: None,
                    origin: Some(Origin::Default),
                    message: format!("the embedded defaults are not valid TOML: {e}"),
                    hint: None,
                }],
            ),
        };
        Self {
            table: defaults.clone(),
            defaults,
            origins: BTreeMap::new(),
            problems,
            scene_bytes: None,
            recorded_scene_hash: None,
            scene_memory_bytes: aru_scene::MAX_SCENE_BYTES,
        }
    }

    /// Lowers the memory the scene file may need to `bytes` (a front end's own limit, e.g.
    /// `--max-memory-mb`); it is never above [`aru_scene::MAX_SCENE_BYTES`]. The need is
    /// estimated ([`aru_scene::estimate_bytes`]) before the scene is built, and a larger one
    /// is refused.
    pub fn scene_memory_limit(&mut self, bytes: u64) -> &mut Self {
        self.scene_memory_bytes = bytes.min(aru_scene::MAX_SCENE_BYTES);
        self
    }

    /// Gives the contents of the file `scene.file` names (this library reads no file: the
    /// caller resolves the path and reads it), shown as `name` in messages. A name ending in
    /// `.png` (any case) is read as a uavSim PNG mask, anything else as GeoJSON.
    pub fn scene_file_bytes(&mut self, name: &str, bytes: Vec<u8>) -> &mut Self {
        self.scene_bytes = Some((name.to_string(), bytes.into()));
        self
    }

    /// FNV-1a 64 of the scene file's contents, 16 hex digits, when they were passed (or, for a
    /// sweep's stored specification read where its scene file is not, the hash it recorded).
    pub fn scene_content_hash(&self) -> Option<String> {
        self.scene_bytes
            .as_ref()
            .map(|(_, b)| crate::hash::fnv1a_hex(b))
            .or_else(|| self.recorded_scene_hash.clone())
    }

    /// The scene file's content hash as a stored sweep specification recorded it, for reading
    /// that specification where the file is not (merging its records needs no scene).
    pub fn set_recorded_scene_hash(&mut self, hash: String) -> &mut Self {
        self.recorded_scene_hash = Some(hash);
        self
    }

    /// Whether the scene file's contents were passed ([`Builder::scene_file_bytes`]).
    pub fn has_scene_bytes(&self) -> bool {
        self.scene_bytes.is_some()
    }

    /// The scene file the layers name, for the front end to read: `(the value as typed, the
    /// path to read, the key's origin)`. A relative path is relative to the configuration file
    /// that set the key, or to the current directory when anything else set it. `None` when
    /// `scene.file` is empty. No file is touched here.
    pub fn scene_file_request(&self) -> Option<(String, std::path::PathBuf, Origin)> {
        let Some(Value::String(raw)) = self.table.get("scene").and_then(|t| t.get("file")) else {
            return None;
        };
        if raw.is_empty() {
            return None;
        }
        let origin = self.origin("scene.file");
        let given = std::path::Path::new(raw);
        let path = match &origin {
            Origin::File { name, .. } if given.is_relative() => std::path::Path::new(name)
                .parent()
                .map(|d| d.join(given))
                .unwrap_or_else(|| given.to_path_buf()),
            _ => given.to_path_buf(),
        };
        Some((raw.clone(), path, origin))
    }

    /// Parses the scene file of a checked configuration and attaches it.
    fn attach_scene(&self, valid: &mut Valid) -> Vec<Problem> {
        let s = valid.spec();
        if s.scene.file.is_empty() {
            return Vec::new();
        }
        let problem = |message: String, hint: Option<String>| Problem {
            origin: Some(self.origin("scene.file")),
            key: Some("scene.file".into()),
            message,
            hint,
        };
        let Some((name, bytes)) = &self.scene_bytes else {
            return vec![problem(
                format!("{}: the file was not read", s.scene.file),
                Some("the caller must pass its contents with Builder::scene_file_bytes".into()),
            )];
        };
        let size = [s.area.x_m, s.area.y_m];
        let is_png = name.to_ascii_lowercase().ends_with(".png");
        match aru_scene::estimate_bytes(bytes, is_png) {
            Ok(need) if need > self.scene_memory_bytes => {
                let mb = |b: u64| format!("{} MB", b.div_ceil(1_000_000));
                return vec![problem(
                    format!(
                        "{name}: the scene would need about {} of memory ({} bytes of {}); allowed at most {}",
                        mb(need),
                        bytes.len(),
                        if is_png {
                            "PNG, decoded and counted in rectangles"
                        } else {
                            "GeoJSON"
                        },
                        mb(self.scene_memory_bytes)
                    ),
                    Some(if is_png {
                        "simplify the mask (fewer, larger blocks of one colour), or raise --max-memory-mb".into()
                    } else {
                        "simplify the scene (fewer or coarser polygons), or raise --max-memory-mb"
                            .into()
                    }),
                )];
            }
            Ok(_) => {}
            Err(e) => {
                let hint = e.hint.clone();
                let what = aru_scene::SceneError { hint: None, ..e };
                return vec![problem(format!("{name}: {what}"), hint)];
            }
        }
        let parsed = if is_png {
            aru_scene::Scene::from_png(bytes, size, s.scene.building_height_m)
        } else {
            match std::str::from_utf8(bytes) {
                Ok(text) => aru_scene::Scene::from_geojson(text, size),
                Err(e) => Err(aru_scene::SceneError {
                    location: aru_scene::Location::File,
                    what: format!("not UTF-8 text ({e}), so not GeoJSON"),
                    hint: Some("a PNG mask must be named *.png".into()),
                }),
            }
        };
        match parsed {
            Err(e) => {
                let hint = e.hint.clone();
                let what = aru_scene::SceneError { hint: None, ..e };
                vec![problem(format!("{name}: {what}"), hint)]
            }
            Ok(scene) => crate::rules::attach_city(
                valid,
                crate::valid::City {
                    name: name.clone(),
                    scene: std::sync::Arc::new(scene),
                    content_hash: crate::hash::fnv1a_hex(bytes),
                },
            )
            .into_iter()
            .map(|v| self.locate(v))
            .collect(),
        }
    }

    /// Adds a TOML text (a configuration file) named `name` in messages. Only the keys it
    /// holds change; unknown keys are problems reported by [`Builder::build`].
    pub fn file(&mut self, name: &str, text: &str) -> &mut Self {
        let user = match text.parse::<Table>() {
            Ok(t) => t,
            Err(e) => {
                let (line, col) = e.span().map(|s| line_col(text, s.start)).unwrap_or((0, 0));
                let what = e.message().trim().to_string();
                self.problems.push(Problem {
                    key: None,
                    origin: Some(Origin::File {
                        name: name.into(),
                        line: (line > 0).then_some(line),
                    }),
                    message: if line > 0 {
                        format!("not valid TOML at column {col}: {what}")
                    } else {
                        format!("not valid TOML: {what}")
                    },
                    hint: None,
                });
                return self;
            }
        };
        let lines = key_lines(text);
        let mut leaves = Vec::new();
        flatten(&user, "", &mut leaves);
        for (key, value) in leaves {
            let origin = Origin::File {
                name: name.into(),
                line: lines.get(&key).copied(),
            };
            self.set(&key, value, origin);
        }
        self
    }

    /// Adds one `section.key=value` argument (`--set`). The value is one TOML value on one
    /// line (`3`, `2.5`, `true`, `[1, 2]`, `"text"`), or a bare word taken as a string
    /// (`sinr`, `16qam`).
    pub fn set_arg(&mut self, arg: &str) -> &mut Self {
        let origin = Origin::Set { arg: arg.into() };
        let Some((key, raw)) = arg.split_once('=') else {
            self.problems.push(Problem {
                key: None,
                origin: Some(origin),
                message: "expected section.key=value".into(),
                hint: Some("e.g. --set uav.altitude_m=120".into()),
            });
            return self;
        };
        match parse_value(raw.trim()) {
            Ok(v) => {
                self.set(key.trim(), v, origin);
            }
            Err(message) => self.problems.push(Problem {
                key: Some(key.trim().into()),
                origin: Some(origin),
                message,
                hint: Some(
                    "a --set value is one TOML value: 3, 2.5, true, [1.0, 2.0], \"text\" or a bare word"
                        .into(),
                ),
            }),
        }
        self
    }

    /// Sets `key` (dotted) to `value`, remembering `origin`. Unknown keys and keys that name
    /// a whole section are problems.
    pub fn set(&mut self, key: &str, value: Value, origin: Origin) -> &mut Self {
        let parts: Vec<&str> = key.split('.').collect();
        if parts.len() < 2 || parts.iter().any(|p| p.is_empty()) {
            self.problems.push(Problem {
                key: Some(key.into()),
                origin: Some(origin),
                message: "must be section.key".into(),
                hint: Some("run `aru config default` to see every key".into()),
            });
            return self;
        }
        match lookup(&self.defaults, &parts) {
            Lookup::Leaf => {
                if let Some(slot) = lookup_mut(&mut self.table, &parts) {
                    *slot = value;
                    self.origins.insert(key.into(), origin);
                }
            }
            Lookup::Section => self.problems.push(Problem {
                key: Some(key.into()),
                origin: Some(origin),
                message: "is a section, not a key".into(),
                hint: Some(format!(
                    "set one of its keys, e.g. {key}.{}",
                    first_key(&self.defaults, &parts).unwrap_or_else(|| "…".into())
                )),
            }),
            Lookup::Missing { depth, allowed } => {
                let message = if depth == 0 {
                    format!(
                        "unknown section `{}`; allowed sections: {}",
                        parts[0],
                        allowed.join(", ")
                    )
                } else {
                    format!(
                        "unknown key `{}` in [{}]; allowed keys: {}",
                        parts[depth],
                        parts[..depth].join("."),
                        allowed.join(", ")
                    )
                };
                let near = closest(parts[depth], &allowed);
                self.problems.push(Problem {
                    key: Some(key.into()),
                    origin: Some(origin),
                    message,
                    hint: Some(match near {
                        Some(n) => {
                            let mut p: Vec<&str> = parts[..depth].to_vec();
                            p.push(n);
                            p.extend(&parts[depth + 1..]);
                            format!("did you mean `{}`?", p.join("."))
                        }
                        None => "run `aru config default` to see every key with its default".into(),
                    }),
                });
            }
        }
        self
    }

    /// The sections outside the run configuration ([`OUTSIDE_RUN`]) as TOML, each after a
    /// comment saying so: what `aru config show` prints after the run configuration.
    pub fn outside_run_toml(&self) -> String {
        let mut out = String::new();
        for name in OUTSIDE_RUN {
            if let Some(Value::Table(t)) = self.table.get(name) {
                let mut one = Table::new();
                one.insert(name.to_string(), Value::Table(t.clone()));
                out.push_str(&format!(
                    "\n# [{name}] is not part of a run's configuration (not in its hash, not saved with results).\n{one}"
                ));
            }
        }
        out
    }

    /// Where `key` was set.
    pub fn origin(&self, key: &str) -> Origin {
        self.origins.get(key).cloned().unwrap_or(Origin::Default)
    }

    /// The merged table (every key).
    pub fn table(&self) -> &Table {
        &self.table
    }

    /// Deserialises the merged layers and checks them: a [`Valid`] configuration, or every
    /// problem found.
    pub fn build(&self) -> Result<Valid, ConfigError> {
        let mut table = self.table.clone();
        for name in OUTSIDE_RUN {
            table.remove(name);
        }
        let (spec, mut problems) = self.deserialise::<Spec>(table, "");
        let Some(spec) = spec else {
            return Err(ConfigError { problems });
        };
        match spec.check() {
            Ok(mut valid) if problems.is_empty() => {
                let scene_problems = self.attach_scene(&mut valid);
                if scene_problems.is_empty() {
                    Ok(valid)
                } else {
                    Err(ConfigError {
                        problems: scene_problems,
                    })
                }
            }
            Ok(_) => Err(ConfigError { problems }),
            Err(violations) => {
                problems.extend(violations.into_iter().map(|v| self.locate(v)));
                Err(ConfigError { problems })
            }
        }
    }

    /// A section outside the run configuration ([`OUTSIDE_RUN`], e.g. `reproduce`) as `T`,
    /// checked by its owner: its checked value, or every problem, each located like a run
    /// key's (the problems of the layers themselves, such as unknown keys, come first).
    pub fn section<T: DeserializeOwned + Section>(
        &self,
        name: &str,
    ) -> Result<T::Checked, ConfigError> {
        let table = match self.table.get(name) {
            Some(Value::Table(t)) => t.clone(),
            _ => Table::new(),
        };
        let (value, mut problems) = self.deserialise::<T>(table, name);
        problems.retain(|p| {
            p.key
                .as_deref()
                .is_none_or(|k| k.split('.').next() == Some(name))
        });
        let Some(value) = value else {
            return Err(ConfigError { problems });
        };
        if !problems.is_empty() {
            return Err(ConfigError { problems });
        }
        value.check().map_err(|errors| ConfigError {
            problems: self.locate_fields(name, errors),
        })
    }

    /// Field errors of section `section`, located at their keys.
    pub fn locate_fields(&self, section: &str, errors: Vec<FieldError>) -> Vec<Problem> {
        errors
            .into_iter()
            .map(|e| {
                self.locate(Violation {
                    key: format!("{section}.{}", e.field),
                    message: e.message,
                    hint: e.hint,
                })
            })
            .collect()
    }

    /// Deserialises `table` (the section `prefix`, or the whole configuration for `""`) as
    /// `T`. Each type error is reported, its value replaced by the default, and the table
    /// deserialised again, so that every bad key is found in one pass; the problems of the
    /// layers come first.
    fn deserialise<T: DeserializeOwned>(
        &self,
        mut table: Table,
        prefix: &str,
    ) -> (Option<T>, Vec<Problem>) {
        let mut problems = self.problems.clone();
        let full = |k: &str| {
            if prefix.is_empty() {
                k.to_string()
            } else if k.is_empty() {
                prefix.to_string()
            } else {
                format!("{prefix}.{k}")
            }
        };
        for _ in 0..1000 {
            let de = Value::Table(table.clone());
            match serde_path_to_error::deserialize::<_, T>(de) {
                Ok(s) => return (Some(s), problems),
                Err(e) => {
                    let (local, entry) = dotted(e.path());
                    let key = full(&local);
                    let message = friendly(&e.inner().to_string(), entry);
                    let parts: Vec<&str> = key.split('.').collect();
                    let local_parts: Vec<&str> = local.split('.').collect();
                    let default = lookup_ref(&self.defaults, &parts).cloned();
                    let replaced = match (default, lookup_mut(&mut table, &local_parts)) {
                        (Some(d), Some(slot)) if *slot != d => {
                            *slot = d;
                            true
                        }
                        _ => false,
                    };
                    problems.push(Problem {
                        origin: Some(self.origin(&key)),
                        key: Some(key.clone()),
                        hint: Some(format!(
                            "the default is `{key} = {}`",
                            lookup_ref(&self.defaults, &parts)
                                .map(|v| v.to_string())
                                .unwrap_or_default()
                        )),
                        message,
                    });
                    if !replaced {
                        break;
                    }
                }
            }
        }
        (None, problems)
    }

    fn locate(&self, v: Violation) -> Problem {
        Problem {
            origin: Some(self.origin(&v.key)),
            key: Some(v.key),
            message: v.message,
            hint: v.hint,
        }
    }
}

/// Loads the defaults, then each `(name, text)` file, then each `--set` argument: the whole
/// command-line configuration in one call.
pub fn load(files: &[(&str, &str)], sets: &[String]) -> Result<Valid, ConfigError> {
    let mut b = Builder::new();
    for (name, text) in files {
        b.file(name, text);
    }
    for s in sets {
        b.set_arg(s);
    }
    b.build()
}

/// A `--set` value: exactly one TOML value on one line, or a bare word as a string.
pub fn parse_value(raw: &str) -> Result<Value, String> {
    if raw.chars().any(|c| c.is_control()) {
        return Err(format!(
            "{raw:?} holds a line break or another control character; a value is one line"
        ));
    }
    if raw.is_empty() {
        return Err("the value is empty".into());
    }
    match raw.parse::<Value>() {
        Ok(v) => Ok(v),
        Err(e) => {
            if raw
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.+".contains(c))
            {
                Ok(Value::String(raw.into()))
            } else {
                Err(format!(
                    "`{raw}` is not a TOML value: {}",
                    e.message().trim()
                ))
            }
        }
    }
}

/// Parses a configuration name (an enum's kebab-case name, e.g. `q-learning`) into `T`, the
/// error listing the allowed names.
pub fn parse_name<T: for<'de> Deserialize<'de>>(name: &str) -> Result<T, String> {
    T::deserialize(Value::String(name.into())).map_err(|e| friendly(&e.to_string(), None))
}

enum Lookup {
    Leaf,
    Section,
    Missing { depth: usize, allowed: Vec<String> },
}

fn lookup(t: &Table, parts: &[&str]) -> Lookup {
    let mut cur = t;
    for (depth, p) in parts.iter().enumerate() {
        match cur.get(*p) {
            Some(Value::Table(sub)) => {
                if depth + 1 == parts.len() {
                    return Lookup::Section;
                }
                cur = sub;
            }
            Some(_) if depth + 1 == parts.len() => return Lookup::Leaf,
            _ => {
                return Lookup::Missing {
                    depth,
                    allowed: cur.keys().cloned().collect(),
                };
            }
        }
    }
    Lookup::Section
}

fn first_key(t: &Table, parts: &[&str]) -> Option<String> {
    let mut cur = t;
    for p in parts {
        cur = cur.get(*p)?.as_table()?;
    }
    cur.keys().next().cloned()
}

fn lookup_ref<'a>(t: &'a Table, parts: &[&str]) -> Option<&'a Value> {
    let (last, head) = parts.split_last()?;
    let mut cur = t;
    for p in head {
        cur = cur.get(*p)?.as_table()?;
    }
    cur.get(*last)
}

fn lookup_mut<'a>(t: &'a mut Table, parts: &[&str]) -> Option<&'a mut Value> {
    let (last, head) = parts.split_last()?;
    let mut cur = t;
    for p in head {
        cur = cur.get_mut(*p)?.as_table_mut()?;
    }
    cur.get_mut(*last)
}

/// The leaves `(dotted key, value)` of a table.
fn flatten(t: &Table, prefix: &str, out: &mut Vec<(String, Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(sub) => flatten(sub, &key, out),
            _ => out.push((key, v.clone())),
        }
    }
}

/// 1-based line and column of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The line of every dotted key of a TOML text, from the parser's spans.
fn key_lines(text: &str) -> BTreeMap<String, usize> {
    fn walk(
        t: &toml::de::DeTable<'_>,
        prefix: &str,
        text: &str,
        out: &mut BTreeMap<String, usize>,
    ) {
        for (k, v) in t.iter() {
            let key = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            out.insert(key.clone(), line_col(text, k.span().start).0);
            if let toml::de::DeValue::Table(sub) = v.get_ref() {
                walk(sub, &key, text, out);
            }
        }
    }
    let mut out = BTreeMap::new();
    if let Ok(doc) = toml::de::DeTable::parse(text) {
        walk(doc.get_ref(), "", text, &mut out);
    }
    out
}

/// The dotted key of a deserialisation path, and the array entry if the path goes into one.
fn dotted(path: &serde_path_to_error::Path) -> (String, Option<usize>) {
    let mut parts = Vec::new();
    let mut entry = None;
    for seg in path.iter() {
        match seg {
            serde_path_to_error::Segment::Map { key } => parts.push(key.clone()),
            serde_path_to_error::Segment::Seq { index } => {
                entry = Some(*index);
                break;
            }
            _ => {}
        }
    }
    (parts.join("."), entry)
}

/// serde's messages in the configuration's words.
fn friendly(msg: &str, entry: Option<usize>) -> String {
    // The first line only: toml appends the key path, which the caller names already.
    let msg = msg.lines().next().unwrap_or("").trim();
    let prefix = entry.map(|i| format!("entry {i}: ")).unwrap_or_default();
    let expected = |e: &str| -> String {
        match e.trim() {
            "f64" | "f32" => "a number".into(),
            "usize" | "u64" | "u32" | "u16" | "u8" => "an integer >= 0".into(),
            "i64" | "i32" => "an integer".into(),
            "a boolean" | "bool" => "true or false".into(),
            "a sequence" => "an array".into(),
            e if e.starts_with("struct ") => "a table".into(),
            e => e.into(),
        }
    };
    if let Some(rest) = msg.strip_prefix("unknown variant ")
        && let Some((found, allowed)) = rest.split_once(", expected ")
    {
        let allowed = allowed
            .trim_start_matches("one of ")
            .replace('`', "")
            .replace(" or ", ", ");
        return format!("{prefix}{found} is not one of: {allowed}");
    }
    if let Some(rest) = msg.strip_prefix("invalid type: ")
        && let Some((found, want)) = rest.split_once(", expected ")
    {
        return format!("{prefix}must be {}, found {found}", expected(want));
    }
    if let Some(rest) = msg.strip_prefix("invalid value: ")
        && let Some((found, want)) = rest.split_once(", expected ")
    {
        return format!("{prefix}must be {}, found {found}", expected(want));
    }
    if let Some(rest) = msg.strip_prefix("invalid length ")
        && let Some((found, want)) = rest.split_once(", expected ")
    {
        return format!("{prefix}has {found} values; expected {want}");
    }
    format!("{prefix}{msg}")
}

/// The allowed name nearest to `name`, if it is near enough to be a typo.
fn closest<'a>(name: &str, allowed: &'a [String]) -> Option<&'a str> {
    allowed
        .iter()
        .map(|a| (strsim::damerau_levenshtein(name, a), a))
        .filter(|(d, a)| *d <= 2.max(a.len() / 4))
        .min_by_key(|(d, _)| *d)
        .map(|(_, a)| a.as_str())
}
