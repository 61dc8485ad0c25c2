//! Reading the files a user names: a configuration file (`--config`, Python's `config=`), the
//! scene file `scene.file` names, a sweep specification and its `config`, a saved policy. Each
//! read is bounded ([`Limits`]): a file larger than its limit (or a device that never ends,
//! `/dev/zero`) is refused after reading one byte more than the limit, never read whole.

use aru_config::{Builder, Origin};
use aru_experiment::sweep::{Expanded, SweepSpec, expand, parse_spec};
use std::io::Read;
use std::path::{Path, PathBuf};
use toml::Value;

/// A file the user named that cannot be used: one line naming it, and a fix where known.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct FrontError {
    /// What is wrong, naming the flag or key and the file.
    pub message: String,
    /// How to fix it, where known.
    pub hint: Option<String>,
}

impl FrontError {
    fn new(message: impl Into<String>, hint: Option<&str>) -> Self {
        Self {
            message: message.into(),
            hint: hint.map(str::to_string),
        }
    }
}

/// The largest files read, bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// A configuration file or a sweep specification (TOML).
    pub text_bytes: u64,
    /// A scene file (GeoJSON or PNG).
    pub scene_bytes: u64,
    /// A saved policy (`q_table.json`: a 4-million-state table is about 1 GB).
    pub policy_bytes: u64,
    /// One sweep record (`runs/ID.json`: about 2 kB).
    pub record_bytes: u64,
    /// A saved MLP receiver (`--load-mlp`: a 4-32-32-4 network is a few kB).
    pub model_bytes: u64,
}

impl Limits {
    /// 16 MB of TOML, 256 MB of scene, 2 GB of policy, 1 MB per sweep record, 64 MB of model.
    pub const DEFAULT: Limits = Limits {
        text_bytes: 16_000_000,
        scene_bytes: 256_000_000,
        policy_bytes: 2_000_000_000,
        record_bytes: 1_000_000,
        model_bytes: 64_000_000,
    };
}

/// Reads at most `limit` bytes of `path`; `what` names it in messages (`--config FILE`).
pub fn read_bounded(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, FrontError> {
    let f = std::fs::File::open(path).map_err(|e| {
        FrontError::new(format!("{what}: cannot read {}: {e}", path.display()), None)
    })?;
    let mut bytes = Vec::new();
    f.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| {
            FrontError::new(format!("{what}: cannot read {}: {e}", path.display()), None)
        })?;
    if bytes.len() as u64 > limit {
        return Err(FrontError::new(
            format!(
                "{what}: {} is larger than {} bytes, the most aru reads for it",
                path.display(),
                limit
            ),
            Some("is it the right file?"),
        ));
    }
    Ok(bytes)
}

/// Reads a UTF-8 text of at most `limit` bytes.
pub fn read_text(path: &Path, limit: u64, what: &str) -> Result<String, FrontError> {
    let bytes = read_bounded(path, limit, what)?;
    String::from_utf8(bytes).map_err(|e| {
        FrontError::new(
            format!("{what}: {} is not UTF-8 text: {e}", path.display()),
            None,
        )
    })
}

/// Adds the configuration file at `path` to `b`, named by its path in messages; `what` names
/// where it was given (`--config`, `config`).
pub fn add_config_file(b: &mut Builder, path: &Path, what: &str) -> Result<(), FrontError> {
    let text = read_text(path, Limits::DEFAULT.text_bytes, what).map_err(|mut e| {
        e.hint.get_or_insert_with(|| {
            "give the path of a TOML file such as the one `aru config default` prints".into()
        });
        e
    })?;
    b.file(&path.display().to_string(), &text);
    Ok(())
}

/// Reads the file `scene.file` names, if any (unless its bytes are there already), and gives
/// its bytes to `b`; the path read. A relative path is relative to the configuration file
/// that set the key, or to the current directory when anything else set it; `hint` explains
/// that to the reader of an error.
pub fn read_scene_file(b: &mut Builder, hint: &str) -> Result<Option<PathBuf>, FrontError> {
    if b.has_scene_bytes() {
        return Ok(None);
    }
    let Some((raw, path, origin)) = b.scene_file_request() else {
        return Ok(None);
    };
    let what = format!("config key `scene.file` = {raw:?} ({origin})");
    let bytes = read_bounded(&path, Limits::DEFAULT.scene_bytes, &what).map_err(|mut e| {
        e.hint = Some(hint.into());
        e
    })?;
    b.scene_file_bytes(&path.display().to_string(), bytes);
    Ok(Some(path))
}

/// [`read_scene_file`], then the key set to the file's absolute path (its origin kept), so a
/// configuration saved beside results finds the same file.
pub fn attach_scene_file(b: &mut Builder, hint: &str) -> Result<(), FrontError> {
    let Some(path) = read_scene_file(b, hint)? else {
        return Ok(());
    };
    let origin = b.origin("scene.file");
    let absolute = std::path::absolute(&path).unwrap_or(path);
    b.set(
        "scene.file",
        Value::String(absolute.display().to_string()),
        origin,
    );
    Ok(())
}

/// The layers of the command line: the embedded defaults, `--config FILE`, every `--set`, and
/// the scene file they name.
pub fn command_line(file: Option<&Path>, sets: &[String]) -> Result<Builder, FrontError> {
    let mut b = Builder::new();
    if let Some(path) = file {
        add_config_file(&mut b, path, "--config").map_err(|mut e| {
            e.hint = Some("check the path given to --config".into());
            e
        })?;
    }
    for s in sets {
        b.set_arg(s);
    }
    attach_scene_file(
        &mut b,
        "a relative path is relative to the configuration file that sets it (the current directory for --set)",
    )?;
    Ok(b)
}

/// A configuration saved beside results (`aru eval`): that file, then `sets`.
pub fn saved_config(path: &Path, sets: &[String]) -> Result<Builder, FrontError> {
    let text = read_text(path, Limits::DEFAULT.text_bytes, "the saved configuration")?;
    let mut b = Builder::new();
    b.file(&path.display().to_string(), &text);
    for s in sets {
        b.set_arg(s);
    }
    attach_scene_file(
        &mut b,
        "a relative path is relative to the configuration file that sets it",
    )?;
    Ok(b)
}

/// A flag that sets one configuration key, if given, with the flag as its origin.
pub fn flag<T: Into<Value> + std::fmt::Display + Clone>(
    b: &mut Builder,
    flag: &str,
    key: &str,
    value: Option<T>,
) {
    if let Some(v) = value {
        let value: Value = v.clone().into();
        let shown = match &value {
            Value::Float(x) => readable(*x),
            _ => v.to_string(),
        };
        b.set(key, value, Origin::other(format!("{flag} {shown}")));
    }
}

/// A flag holding a comma-separated list of numbers, if given, as the key it sets; a
/// malformed list is refused naming the flag.
pub fn flag_list(
    b: &mut Builder,
    flag: &str,
    key: &str,
    raw: Option<&str>,
) -> Result<(), FrontError> {
    if let Some(raw) = raw {
        let xs =
            number_list(raw).map_err(|e| FrontError::new(format!("{flag} {raw}: {e}"), None))?;
        b.set(
            key,
            Value::Array(xs.into_iter().map(Value::Float).collect()),
            Origin::other(format!("{flag} {raw}")),
        );
    }
    Ok(())
}

/// A flag holding a comma-separated list of names, if given, as the key it sets.
pub fn flag_names(b: &mut Builder, flag: &str, key: &str, raw: Option<&str>) {
    if let Some(raw) = raw {
        let names = raw
            .split(',')
            .map(|x| Value::String(x.trim().to_string()))
            .collect();
        b.set(
            key,
            Value::Array(names),
            Origin::other(format!("{flag} {raw}")),
        );
    }
}

/// A comma-separated list of finite numbers.
pub fn number_list(s: &str) -> Result<Vec<f64>, String> {
    if s.trim().is_empty() {
        return Err("expected a comma-separated list of numbers, found nothing".into());
    }
    s.split(',')
        .map(|x| {
            let v: f64 = x
                .trim()
                .parse()
                .map_err(|_| format!("`{x}` is not a number"))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("`{x}` is not a finite number"))
            }
        })
        .collect()
}

/// A number as a person reads it: `1e308`, not 309 digits; `0.001`, not `1e-3`.
pub fn readable(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e7).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A sweep specification: the built-in one `name` refers to (`reproduce:PART`), or the file
/// at `path` with its `config` (relative to the spec's directory); parsed and expanded (its
/// scene file is not read: [`sweep_scene`]).
pub fn sweep_spec(path: &Path) -> Result<(SweepSpec, Expanded), FrontError> {
    let spec_error = |e: aru_experiment::sweep::SpecError| FrontError {
        message: e.message,
        hint: e.hint,
    };
    let loaded = match path.to_str().and_then(aru_study::parts::builtin) {
        Some(Err(m)) => {
            return Err(FrontError::new(
                m,
                Some("`aru sweep list` lists the built-in specifications"),
            ));
        }
        Some(Ok(bp)) => {
            let ex = expand(&bp.spec, bp.base).map_err(spec_error)?;
            (bp.spec, ex)
        }
        None => {
            let text =
                read_text(path, Limits::DEFAULT.text_bytes, "sweep spec").map_err(|mut e| {
                    e.hint = Some("check the path of the spec".into());
                    e
                })?;
            let name = path.display().to_string();
            let spec = parse_spec(&name, &text).map_err(spec_error)?;
            let config_text = match &spec.config {
                Some(c) => {
                    let p = path.parent().unwrap_or(Path::new(".")).join(c);
                    let t = read_text(
                        &p,
                        Limits::DEFAULT.text_bytes,
                        &format!("sweep spec {name}: config = \"{c}\""),
                    )
                    .map_err(|mut e| {
                        e.hint = Some("`config` is relative to the spec's directory".into());
                        e
                    })?;
                    Some((p.display().to_string(), t))
                }
                None => None,
            };
            let mut base =
                spec.base_builder(config_text.as_ref().map(|(n, t)| (n.as_str(), t.as_str())));
            // Read before expanding: the scene file's bytes are part of the sweep's identity. A
            // directory's stored specification records their hash, so its records merge where
            // the file is not.
            const RECORDED: &str = "# scene.file content (FNV-1a 64): ";
            let recorded = text
                .lines()
                .find_map(|l| l.strip_prefix(RECORDED))
                .map(|h| h.trim().to_string());
            if let Err(e) = read_scene_file(
                &mut base,
                "in a sweep spec a relative scene.file is relative to the spec's directory when [base] or its config file sets it, to the current directory when set = [...] does",
            ) {
                match recorded {
                    Some(h) => {
                        base.set_recorded_scene_hash(h);
                    }
                    None => return Err(e),
                }
            }
            let ex = expand(&spec, base).map_err(spec_error)?;
            (spec, ex)
        }
    };
    Ok(loaded)
}

/// Reads the scene file the base configuration of a sweep names (unless it is embedded, as
/// in the built-in specifications), for the commands that build its setups. The key keeps its
/// value, so the spec's hash does not depend on where the sweep runs.
pub fn sweep_scene(ex: &mut Expanded) -> Result<(), FrontError> {
    read_scene_file(
        &mut ex.base,
        "in a sweep spec a relative scene.file is relative to the spec's directory when [base] or its config file sets it, to the current directory when set = [...] does",
    )?;
    Ok(())
}

/// The text of a saved policy (`q_table.json`), `what` naming the flag (`--q`).
pub fn policy_text(path: &Path, what: &str) -> Result<String, FrontError> {
    read_text(path, Limits::DEFAULT.policy_bytes, what).map_err(|mut e| {
        e.hint = Some("give the q_table.json written by `aru train --out DIR`".into());
        e
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_are_bounded_and_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("big.toml");
        std::fs::write(&p, vec![b'#'; 101]).unwrap();
        let e = read_bounded(&p, 100, "--config").unwrap_err();
        assert!(e.message.starts_with("--config: "), "{e}");
        assert!(e.message.contains("larger than 100 bytes"), "{e}");
        assert_eq!(read_bounded(&p, 101, "--config").unwrap().len(), 101);
        // A device that never ends is refused, not read whole.
        let z = read_bounded(Path::new("/dev/zero"), 1000, "--config").unwrap_err();
        assert!(z.message.contains("larger than 1000 bytes"), "{z}");
        let missing = read_text(&dir.path().join("nope.toml"), 10, "--config").unwrap_err();
        assert!(missing.message.contains("nope.toml"), "{missing}");
        std::fs::write(&p, [0xff, 0xfe]).unwrap();
        assert!(
            read_text(&p, 10, "x")
                .unwrap_err()
                .message
                .contains("not UTF-8")
        );
    }
}
