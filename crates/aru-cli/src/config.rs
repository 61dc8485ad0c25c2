//! The configuration as the command line gives it: the embedded defaults, then `--config
//! FILE`, then each `--set`, then the command's own flags, each a key of the configuration
//! set with the flag named as its origin (ripgrep's low/high split: flags are what the user
//! typed; the experiment library checks what they mean, once).

use anyhow::{Context, Result};
use aru_config::{Builder, Origin};
use std::path::Path;
use toml::Value;

/// The defaults with `--config FILE` and every `--set`.
pub fn base(file: Option<&Path>, sets: &[String]) -> Result<Builder> {
    let mut b = Builder::new();
    if let Some(path) = file {
        let text = std::fs::read_to_string(path).map_err(|e| {
            crate::error::user_error(
                format!("--config {}: cannot read: {e}", path.display()),
                Some("check the path given to --config".into()),
            )
        })?;
        b.file(&path.display().to_string(), &text);
    }
    for s in sets {
        b.set_arg(s);
    }
    scene_file(&mut b)?;
    Ok(b)
}

/// Reads the file `scene.file` names, if any, and gives its bytes to the builder. A relative
/// path is relative to the configuration file that set the key, or to the current directory
/// when `--set` (or anything else) set it; the key is then set to the resolved path, with its
/// origin kept, so a configuration saved beside results finds the same file.
pub fn scene_file(b: &mut Builder) -> Result<()> {
    let Some(path) = read_scene_file(
        b,
        "a relative path is relative to the configuration file that sets it (the current directory for --set)",
    )?
    else {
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

/// Reads the file `scene.file` names into the builder (unless its bytes are there already),
/// leaving the key as it is; the path read, if any. `hint` explains relative paths.
pub fn read_scene_file(b: &mut Builder, hint: &str) -> Result<Option<std::path::PathBuf>> {
    if b.has_scene_bytes() {
        return Ok(None);
    }
    let Some((raw, path, origin)) = b.scene_file_request() else {
        return Ok(None);
    };
    let bytes = std::fs::read(&path).map_err(|e| {
        crate::error::user_error(
            format!(
                "scene.file = {raw:?} ({origin}): cannot read {}: {e}",
                path.display()
            ),
            Some(hint.into()),
        )
    })?;
    b.scene_file_bytes(&path.display().to_string(), bytes);
    Ok(Some(path))
}

/// Reads a configuration saved beside results (`aru eval`): that file, then `--set`.
pub fn saved(path: &Path, sets: &[String]) -> Result<Builder> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the saved configuration {}", path.display()))?;
    let mut b = Builder::new();
    b.file(&path.display().to_string(), &text);
    for s in sets {
        b.set_arg(s);
    }
    scene_file(&mut b)?;
    Ok(b)
}

/// A flag that sets one configuration key, if given.
pub fn flag<T: Into<Value> + std::fmt::Display + Clone>(
    b: &mut Builder,
    flag: &str,
    key: &str,
    value: Option<T>,
) {
    if let Some(v) = value {
        let value: Value = v.clone().into();
        let shown = match &value {
            Value::Float(x) => crate::parse::readable(*x),
            _ => v.to_string(),
        };
        b.set(key, value, Origin::other(format!("{flag} {shown}")));
    }
}

/// A flag holding a comma-separated list of numbers, if given; a malformed list is a problem
/// of the key it sets.
pub fn flag_list(b: &mut Builder, flag: &str, key: &str, raw: Option<&str>) -> Result<()> {
    if let Some(raw) = raw {
        let xs = crate::parse::list(raw)
            .map_err(|e| crate::error::user_error(format!("{flag} {raw}: {e}"), None))?;
        b.set(
            key,
            Value::Array(xs.into_iter().map(Value::Float).collect()),
            Origin::other(format!("{flag} {raw}")),
        );
    }
    Ok(())
}

/// A flag holding a comma-separated list of names, if given.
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
