//! Every file aru writes goes through here.
//!
//! * A single file is written to a temporary file in its directory, then renamed
//!   ([`write_atomic`]), so a crash or an error never leaves a half-written file;
//!   [`write_new`] does the same but never replaces an existing file (the rename fails instead).
//! * A command's output directory is written as a *set* ([`OutputSet`]): every file goes into
//!   a private staging directory beside `--out` (`.NAME.aru-stage-PID`), and only when the
//!   command has finished is the staging directory swapped in for `--out` in one rename (an
//!   atomic exchange, `renameat2(RENAME_EXCHANGE)`, where the previous set exists). Until then
//!   the previous set stays intact; a run that fails or is killed leaves it as it was, and its
//!   leftovers are removed by the next run on the same `--out`.
//! * A lock file beside `--out` (`.NAME.aru-lock`, held with `flock` for the whole run) keeps
//!   two runs from writing one `--out`: the second is refused at once, naming the first's pid.
//!   The holder removes the file while it still holds it, when the run ends (committed or
//!   not), so nothing is left beside a finished set; a run that takes the lock of a file that
//!   has since been removed opens the path again.
//! * `--out` must be absent, empty, or an earlier aru output (it holds the marker file
//!   `.aru-output`, which lists every file of the set, e.g. `sweeps/main/runs.csv`); anything
//!   else, and an earlier output holding entries its marker does not list (a user's
//!   `notes.md`), is refused unless `--force`. This is checked before any work and again just
//!   before the swap, and the previous set is then removed file by file, as its marker lists
//!   them. An output set nested inside `--out` (a directory with its own marker) is refused even
//!   with `--force`: aru never deletes another set. The filesystem root and any directory that
//!   contains the current directory are refused even with `--force`.

use anyhow::{Context, Result, bail};
use std::collections::BTreeSet;
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use crate::error::user_error;

/// The marker file that makes a directory an aru output.
pub const MARKER: &str = ".aru-output";

/// Creates `dir` (and parents) if needed: for directories that grow record by record and
/// must survive a killed run (`aru sweep run`), which are not output sets.
pub fn ensure_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory {}", dir.display()))
}

/// A temporary file in `path`'s directory holding `bytes`, readable by all (as results are).
fn temp_with(path: &Path, bytes: &[u8]) -> Result<tempfile::NamedTempFile> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(TMP_PREFIX)
        .tempfile_in(&parent)
        .with_context(|| format!("cannot create a temporary file in {}", parent.display()))?;
    tmp.write_all(bytes)
        .and_then(|_| tmp.flush())
        .with_context(|| format!("cannot write {}", path.display()))?;
    // Temporary files are created owner-only; results are ordinary readable files.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .with_context(|| format!("cannot set the permissions of {}", path.display()))?;
    }
    Ok(tmp)
}

/// The name prefix of [`write_atomic`]'s temporary files.
pub const TMP_PREFIX: &str = ".aru-tmp-";

/// Writes `bytes` to `path` atomically (temp file in the same directory, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    temp_with(path, bytes)?
        .persist(path)
        .map_err(|e| e.error)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// Creates `path` holding `bytes`, whole or not at all, unless it exists: `Ok(false)` then,
/// and the existing file is left as it was (a rename that refuses to replace, so of two
/// processes creating one path exactly one succeeds, and no reader ever sees it half written).
pub fn write_new(path: &Path, bytes: &[u8]) -> Result<bool> {
    match temp_with(path, bytes)?.persist_noclobber(path) {
        Ok(_) => Ok(true),
        Err(e) if e.error.kind() == std::io::ErrorKind::AlreadyExists => Ok(false),
        Err(e) => Err(e.error).with_context(|| format!("cannot create {}", path.display())),
    }
}

/// Serialises `value` as pretty JSON (with a trailing newline) and writes it atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut s = serde_json::to_string_pretty(value).context("cannot serialise JSON")?;
    s.push('\n');
    write_atomic(path, s.as_bytes())
}

/// Prints `value` as pretty JSON on stdout.
pub fn print_json<T: serde::Serialize>(value: &T) -> Result<()> {
    let s = serde_json::to_string_pretty(value).context("cannot serialise JSON")?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{s}").context("cannot write to stdout")?;
    Ok(())
}

/// A command's output directory, staged and swapped in whole by [`OutputSet::commit`].
/// Dropped without a commit, it removes its staging directory and leaves `--out` untouched.
#[derive(Debug)]
pub struct OutputSet {
    target: PathBuf,
    stage: PathBuf,
    out: PathBuf,
    flag: String,
    command: String,
    force: bool,
    committed: bool,
    // Dropped after the staging directory is removed (fields drop after `Drop::drop`).
    _lock: Lock,
}

/// `out` made absolute, with what exists of it resolved (`.`, `..`, symbolic links): its
/// parent and its name. Refuses an empty path, the filesystem root and any directory that
/// contains the current directory; `why` says why in the message (e.g. "an output set replaces
/// its whole directory").
pub fn resolve_out(out: &Path, flag: &str, why: &str) -> Result<(PathBuf, String)> {
    if out.as_os_str().is_empty() {
        return Err(user_error(
            format!("{flag} is empty"),
            Some("give a directory, e.g. --out out/run".into()),
        ));
    }
    let cwd = std::env::current_dir().context("cannot read the current directory")?;
    let abs = if out.is_absolute() {
        out.to_path_buf()
    } else {
        cwd.join(out)
    };
    // Resolve `.`, `..` and symbolic links where the path exists, so `--out .` is seen as the
    // current directory, `--out sub/..` as its parent and a link to `/` as the root.
    let resolved = match abs.canonicalize() {
        Ok(p) => p,
        Err(_) => {
            let parent = abs.parent().map(Path::to_path_buf).unwrap_or_default();
            let name = abs.file_name().map(PathBuf::from).unwrap_or_default();
            match parent.canonicalize() {
                Ok(p) => p.join(name),
                Err(_) => abs.clone(),
            }
        }
    };
    let (Some(parent), Some(name)) = (resolved.parent(), resolved.file_name()) else {
        return Err(user_error(
            format!("{flag} {} is the filesystem root; {why}", out.display()),
            Some("give a new directory, e.g. --out out/run".into()),
        ));
    };
    let cwd_real = cwd.canonicalize().unwrap_or(cwd);
    if cwd_real.starts_with(&resolved) {
        return Err(user_error(
            format!(
                "{flag} {} contains the current directory; {why}",
                out.display()
            ),
            Some("give a new directory below this one, e.g. --out out/run".into()),
        ));
    }
    let Some(name) = name.to_str().map(str::to_string) else {
        bail!("{flag} {}: the directory name is not UTF-8", out.display());
    };
    Ok((parent.join(&name), name))
}

/// The lock beside `--out`, held with `flock` for the whole run. Dropped, it removes its file
/// while still holding it; so a run that opened the file before and locks it afterwards holds
/// a file no longer at the path, sees so, and opens the path again ([`Lock::take`]).
#[derive(Debug)]
struct Lock {
    path: PathBuf,
    _file: File,
}

impl Lock {
    fn take(path: &Path, out: &Path, flag: &str) -> Result<Self> {
        for _ in 0..100 {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(path)
                .map_err(|e| {
                    user_error(
                        format!(
                            "{flag} {}: cannot create the lock file {}: {e}",
                            out.display(),
                            path.display()
                        ),
                        Some("choose a directory you can write to".into()),
                    )
                })?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let mut holder = String::new();
                    let _ = file.read_to_string(&mut holder);
                    let holder = holder.trim();
                    let who = if holder.is_empty() {
                        "another aru run".to_string()
                    } else {
                        format!("another aru run (pid {holder})")
                    };
                    return Err(user_error(
                        format!("{flag} {} is in use by {who}", out.display()),
                        Some("wait for it to finish, or give another --out".into()),
                    ));
                }
                Err(TryLockError::Error(e)) => {
                    return Err(e).with_context(|| format!("cannot lock {}", path.display()));
                }
            }
            if !is_at(&file, path) {
                // Its holder removed it as it finished: that lock locks nothing.
                continue;
            }
            let _ = file.set_len(0);
            let _ = file.seek(SeekFrom::Start(0));
            let _ = write!(file, "{}", std::process::id());
            let _ = file.flush();
            return Ok(Self {
                path: path.to_path_buf(),
                _file: file,
            });
        }
        bail!(
            "cannot lock {}: the file keeps being replaced",
            path.display()
        )
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        // Still held here (the file closes after this), so no other run holds this path.
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Whether the open `file` is the file at `path` (not one removed since it was opened).
#[cfg(unix)]
fn is_at(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::symlink_metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn is_at(_file: &File, path: &Path) -> bool {
    path.exists()
}

impl OutputSet {
    /// Prepares `out` for a new set written by `command` (e.g. `"train"`), before any work:
    /// takes the lock, removes a killed run's leftovers, refuses a directory that is not an aru
    /// output (or holds files its marker does not list) unless `force`, refuses one holding
    /// another output set, and creates the staging directory (which proves the parent
    /// writable). `flag` names the option in messages (`--out`).
    pub fn begin(out: &Path, flag: &str, command: &str, force: bool) -> Result<Self> {
        let (target, name) = resolve_out(out, flag, "an output set replaces its whole directory")?;
        let parent = target.parent().map(Path::to_path_buf).unwrap_or_default();
        std::fs::create_dir_all(&parent).map_err(|e| {
            user_error(
                format!(
                    "{flag} {}: cannot create {}: {e}",
                    out.display(),
                    parent.display()
                ),
                Some("choose a directory you can write to".into()),
            )
        })?;
        let lock = Lock::take(&parent.join(format!(".{name}.aru-lock")), out, flag)?;

        recover_leftovers(&parent, &name, &target)?;
        check_target(&target, out, flag, force)?;

        let stage = parent.join(format!(".{name}.aru-stage-{}", std::process::id()));
        std::fs::create_dir(&stage).map_err(|e| {
            user_error(
                format!(
                    "{flag} {}: cannot create the staging directory {}: {e}",
                    out.display(),
                    stage.display()
                ),
                Some("choose a directory you can write to".into()),
            )
        })?;
        Ok(Self {
            target,
            stage,
            out: out.to_path_buf(),
            flag: flag.to_string(),
            command: command.to_string(),
            force,
            committed: false,
            _lock: lock,
        })
    }

    /// The staging directory: write the set's files here.
    pub fn dir(&self) -> &Path {
        &self.stage
    }

    /// The path of `name` inside the staging directory.
    pub fn path(&self, name: &str) -> PathBuf {
        self.stage.join(name)
    }

    /// Where the set appears once committed (`--out`, absolute).
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Writes the marker (every file of the set), checks `--out` again (nothing foreign may
    /// have appeared in it during the run), swaps the staged set in for `--out` in one rename
    /// and removes the previous set's files.
    pub fn commit(mut self) -> Result<()> {
        let mut files = Vec::new();
        list_files(&self.stage, "", &mut files)?;
        files.sort();
        let marker = serde_json::json!({
            "aru_version": env!("CARGO_PKG_VERSION"),
            "command": self.command,
            "files": files,
        });
        write_json(&self.path(MARKER), &marker)?;
        check_target(&self.target, &self.out, &self.flag, self.force)
            .context("--out changed during the run; the new set was not written")?;
        swap_in(&self.stage, &self.target, self.force)?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.stage);
        }
    }
}

/// The files (and symbolic links) below `root/rel`, as paths relative to `root` joined by `/`,
/// the marker itself left out.
fn list_files(root: &Path, rel: &str, out: &mut Vec<String>) -> Result<()> {
    let dir = root.join(rel);
    for e in std::fs::read_dir(&dir).with_context(|| format!("cannot list {}", dir.display()))? {
        let e = e.with_context(|| format!("cannot list {}", dir.display()))?;
        let Some(name) = e.file_name().to_str().map(str::to_string) else {
            bail!("{}: a file name that is not UTF-8", e.path().display());
        };
        let p = join_rel(rel, &name);
        if e.file_type().is_ok_and(|t| t.is_dir()) {
            list_files(root, &p, out)?;
        } else if p != MARKER {
            out.push(p);
        }
    }
    Ok(())
}

fn join_rel(rel: &str, name: &str) -> String {
    if rel.is_empty() {
        name.to_string()
    } else {
        format!("{rel}/{name}")
    }
}

/// The files the marker of `dir` lists, if it has a readable marker. Markers of earlier aru
/// versions list the top-level entries only: a listed directory covers what is inside it.
fn marker_files(dir: &Path) -> Option<BTreeSet<String>> {
    let p = dir.join(MARKER);
    if !std::fs::symlink_metadata(&p).ok()?.is_file() {
        return None;
    }
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).ok()?).ok()?;
    Some(
        v.get("files")?
            .as_array()?
            .iter()
            .filter_map(|f| f.as_str().map(str::to_string))
            .collect(),
    )
}

/// What a directory holds besides the set its marker lists.
#[derive(Debug, Default)]
struct Scan {
    /// Entries the marker does not list (a directory is named once, not its contents).
    foreign: Vec<String>,
    /// Directories with their own marker: other output sets.
    nested: Vec<String>,
}

/// Walks `root/rel` (never following symbolic links, never into a nested set): `covered`
/// when a listed directory holds it, `report` when it is not inside a foreign directory.
fn scan(
    root: &Path,
    rel: &str,
    listed: &BTreeSet<String>,
    covered: bool,
    report: bool,
    out: &mut Scan,
) -> Result<()> {
    let dir = root.join(rel);
    let mut entries: Vec<(String, std::fs::FileType)> = std::fs::read_dir(&dir)
        .with_context(|| format!("cannot list {}", dir.display()))?
        .filter_map(|e| e.ok())
        .filter_map(|e| Some((e.file_name().to_str()?.to_string(), e.file_type().ok()?)))
        .collect();
    entries.sort_by(|a, b| a.0.cmp(&b.0));
    for (name, ty) in entries {
        let p = join_rel(rel, &name);
        if p == MARKER {
            continue;
        }
        let owned = covered || listed.contains(&p);
        if ty.is_dir() {
            if std::fs::symlink_metadata(root.join(&p).join(MARKER)).is_ok() {
                out.nested.push(p);
                continue;
            }
            let prefix = format!("{p}/");
            let holds_listed = listed
                .range(prefix.clone()..)
                .next()
                .is_some_and(|f| f.starts_with(&prefix));
            let inside = owned || holds_listed;
            if report && !inside {
                out.foreign.push(p.clone());
            }
            scan(root, &p, listed, owned, report && inside, out)?;
        } else if report && !owned {
            out.foreign.push(p);
        }
    }
    Ok(())
}

/// `n` entries, the first few named.
fn some_of(names: &[String]) -> String {
    let shown: Vec<String> = names.iter().take(3).map(|n| format!("{n:?}")).collect();
    format!(
        "{} entr{}, e.g. {}",
        names.len(),
        if names.len() == 1 { "y" } else { "ies" },
        shown.join(", ")
    )
}

/// Under the lock: removes staging directories of killed runs; if a killed run had moved the
/// previous set aside (the non-atomic fallback of [`swap_in`]) and not yet put the new one in
/// place, puts the previous set back.
fn recover_leftovers(parent: &Path, name: &str, target: &Path) -> Result<()> {
    let stage_prefix = format!(".{name}.aru-stage-");
    let old_prefix = format!(".{name}.aru-old-");
    let Ok(entries) = std::fs::read_dir(parent) else {
        return Ok(());
    };
    for e in entries.filter_map(|e| e.ok()) {
        let Some(n) = e.file_name().to_str().map(str::to_string) else {
            continue;
        };
        if n.starts_with(&stage_prefix) {
            let _ = std::fs::remove_dir_all(e.path());
        } else if n.starts_with(&old_prefix) {
            if std::fs::symlink_metadata(target).is_err() {
                std::fs::rename(e.path(), target).with_context(|| {
                    format!(
                        "cannot restore the previous output set {}",
                        e.path().display()
                    )
                })?;
            } else {
                let _ = std::fs::remove_dir_all(e.path());
            }
        }
    }
    Ok(())
}

/// Refuses a `--out` that is neither absent, nor empty, nor an earlier aru output holding only
/// what its marker lists (`force` allows these), or that holds another output set (always).
fn check_target(target: &Path, out: &Path, flag: &str, force: bool) -> Result<()> {
    let Ok(meta) = std::fs::symlink_metadata(target) else {
        return Ok(());
    };
    let hint = Some(format!(
        "give a new or empty directory, or add --force to replace {} and everything in it",
        out.display()
    ));
    if !meta.is_dir() {
        if force {
            return Ok(());
        }
        return Err(user_error(
            format!("{flag} {} exists and is not a directory", out.display()),
            hint,
        ));
    }
    let listed = marker_files(target);
    let mut found = Scan::default();
    scan(
        target,
        "",
        listed.as_ref().unwrap_or(&BTreeSet::new()),
        false,
        true,
        &mut found,
    )?;
    if let Some(first) = found.nested.first() {
        let inner = out.join(first);
        return Err(user_error(
            format!(
                "{flag} {} holds another aru output set, {} (it has its own {MARKER}); replacing {} would delete it",
                out.display(),
                inner.display(),
                out.display()
            ),
            Some(format!(
                "give another --out, or move {} out of {} (aru never deletes an output set nested in another, even with --force)",
                inner.display(),
                out.display()
            )),
        ));
    }
    if force || found.foreign.is_empty() {
        return Ok(());
    }
    if listed.is_some() {
        return Err(user_error(
            format!(
                "{flag} {} is an earlier aru output but also holds {} not listed in its {MARKER} marker; replacing it would delete them",
                out.display(),
                some_of(&found.foreign)
            ),
            Some(format!(
                "move them out of {}, give another --out, or add --force to replace {} and everything in it",
                out.display(),
                out.display()
            )),
        ));
    }
    Err(user_error(
        format!(
            "{flag} {} is not empty and not an aru output (no {MARKER} marker; it holds {})",
            out.display(),
            some_of(&found.foreign)
        ),
        hint,
    ))
}

/// Moves `stage` to `target`: an atomic exchange where `target` exists (then the previous set,
/// now at `stage`, is removed), a plain rename where it does not.
fn swap_in(stage: &Path, target: &Path, force: bool) -> Result<()> {
    if std::fs::symlink_metadata(target).is_err() {
        return std::fs::rename(stage, target)
            .with_context(|| format!("cannot move the new output set to {}", target.display()));
    }
    match exchange(stage, target) {
        Ok(()) => {}
        Err(_) => {
            // No atomic exchange here (another OS, or a filesystem without it): move the old
            // set aside, the new one in, and the old one out; `recover_leftovers` restores the
            // old set if a run dies between the two renames.
            let name = target.file_name().and_then(|n| n.to_str()).unwrap_or("out");
            let old = target.with_file_name(format!(".{name}.aru-old-{}", std::process::id()));
            std::fs::rename(target, &old).with_context(|| {
                format!(
                    "cannot move the previous output set {} aside",
                    target.display()
                )
            })?;
            std::fs::rename(stage, target).with_context(|| {
                format!("cannot move the new output set to {}", target.display())
            })?;
            dispose(&old, target, force);
            return Ok(());
        }
    }
    // `stage` now holds the previous set.
    dispose(stage, target, force);
    Ok(())
}

/// Removes the previous set, now at `old`: the files its marker lists (everything with `force`)
/// and the directories they leave empty, never a nested set. Anything else (it can only have
/// appeared between the last check and the swap) is kept, beside `target`, and named on stderr.
fn dispose(old: &Path, target: &Path, force: bool) {
    if !std::fs::symlink_metadata(old).is_ok_and(|m| m.is_dir()) {
        let _ = remove_any(old);
        return;
    }
    let listed = marker_files(old).unwrap_or_default();
    remove_owned(old, "", &listed, force);
    if std::fs::remove_dir(old).is_ok() {
        return;
    }
    let name = target.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let kept = target.with_file_name(format!("{name}.aru-kept-{}", std::process::id()));
    if std::fs::rename(old, &kept).is_ok() {
        eprintln!(
            "warning: {} gained files its marker does not list while the run wrote its new set; they are kept in {}",
            target.display(),
            kept.display()
        );
    }
}

fn remove_owned(root: &Path, rel: &str, listed: &BTreeSet<String>, covered: bool) {
    let Ok(entries) = std::fs::read_dir(root.join(rel)) else {
        return;
    };
    for e in entries.filter_map(|e| e.ok()) {
        let (Some(name), Ok(ty)) = (e.file_name().to_str().map(str::to_string), e.file_type())
        else {
            continue;
        };
        let p = join_rel(rel, &name);
        let owned = covered || listed.contains(&p);
        if ty.is_dir() {
            if std::fs::symlink_metadata(e.path().join(MARKER)).is_ok() {
                continue;
            }
            remove_owned(root, &p, listed, owned);
            let _ = std::fs::remove_dir(e.path());
        } else if owned || p == MARKER {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

fn remove_any(p: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(p) {
        Ok(m) if m.is_dir() => std::fs::remove_dir_all(p),
        Ok(_) => std::fs::remove_file(p),
        Err(e) => Err(e),
    }
}

#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use rustix::fs::{CWD, RenameFlags, renameat_with};
    renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE).map_err(std::io::Error::from)
}

#[cfg(not(target_os = "linux"))]
fn exchange(_a: &Path, _b: &Path) -> std::io::Result<()> {
    Err(std::io::Error::from(std::io::ErrorKind::Unsupported))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_appears_whole_and_replaces_the_previous_one() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("run");
        let s = OutputSet::begin(&out, "--out", "test", false).unwrap();
        std::fs::write(s.path("a.txt"), "1").unwrap();
        assert!(!out.exists(), "nothing appears before the commit");
        s.commit().unwrap();
        assert_eq!(std::fs::read_to_string(out.join("a.txt")).unwrap(), "1");
        assert!(out.join(MARKER).is_file());

        // A second set replaces the first whole: a file the new set lacks disappears.
        let s = OutputSet::begin(&out, "--out", "test", false).unwrap();
        std::fs::write(s.path("b.txt"), "2").unwrap();
        assert_eq!(std::fs::read_to_string(out.join("a.txt")).unwrap(), "1");
        s.commit().unwrap();
        assert!(!out.join("a.txt").exists());
        assert_eq!(std::fs::read_to_string(out.join("b.txt")).unwrap(), "2");

        // An uncommitted set leaves the previous one and no staging directory behind.
        let s = OutputSet::begin(&out, "--out", "test", false).unwrap();
        std::fs::write(s.path("c.txt"), "3").unwrap();
        drop(s);
        assert!(out.join("b.txt").exists() && !out.join("c.txt").exists());
        let names: Vec<_> = std::fs::read_dir(tmp.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert!(names.iter().all(|n| !n.contains("aru-stage")), "{names:?}");
    }

    #[test]
    fn foreign_directories_are_refused_unless_forced() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("mine");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("thesis.tex"), "x").unwrap();
        let e = OutputSet::begin(&out, "--out", "test", false).unwrap_err();
        let msg = format!("{e:#}");
        assert!(
            msg.contains("not an aru output") && msg.contains("thesis.tex"),
            "{msg}"
        );
        assert!(crate::error::find_hint(&e).unwrap().contains("--force"));
        assert!(out.join("thesis.tex").exists());
        let s = OutputSet::begin(&out, "--out", "test", true).unwrap();
        s.commit().unwrap();
        assert!(!out.join("thesis.tex").exists());
        // A file is not a directory.
        let f = tmp.path().join("file");
        std::fs::write(&f, "x").unwrap();
        let e = OutputSet::begin(&f, "--out", "test", false).unwrap_err();
        assert!(format!("{e:#}").contains("not a directory"));
    }

    #[test]
    fn root_and_ancestors_of_the_current_directory_are_refused() {
        let e = OutputSet::begin(Path::new("/"), "--out", "test", true).unwrap_err();
        assert!(format!("{e:#}").contains("filesystem root"), "{e:#}");
        for p in [".", "..", ""] {
            let e = OutputSet::begin(Path::new(p), "--out", "test", true).unwrap_err();
            let m = format!("{e:#}");
            assert!(
                m.contains("current directory") || m.contains("empty") || m.contains("root"),
                "{p}: {m}"
            );
        }
    }

    #[test]
    fn a_second_writer_is_refused_with_the_first_ones_pid() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("run");
        let first = OutputSet::begin(&out, "--out", "test", false).unwrap();
        let e = OutputSet::begin(&out, "--out", "test", false).unwrap_err();
        let msg = format!("{e:#}");
        assert!(
            msg.contains("in use") && msg.contains(&std::process::id().to_string()),
            "{msg}"
        );
        first.commit().unwrap();
        OutputSet::begin(&out, "--out", "test", false)
            .unwrap()
            .commit()
            .unwrap();
    }

    #[test]
    fn leftovers_of_a_killed_run_are_removed_and_a_set_moved_aside_is_restored() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("run");
        let s = OutputSet::begin(&out, "--out", "test", false).unwrap();
        std::fs::write(s.path("a.txt"), "old").unwrap();
        s.commit().unwrap();
        // A killed run's stage, and a previous set moved aside by the fallback swap.
        std::fs::create_dir(tmp.path().join(".run.aru-stage-999999")).unwrap();
        std::fs::write(tmp.path().join(".run.aru-stage-999999/big"), "x").unwrap();
        std::fs::rename(&out, tmp.path().join(".run.aru-old-999998")).unwrap();
        let s = OutputSet::begin(&out, "--out", "test", false).unwrap();
        assert_eq!(std::fs::read_to_string(out.join("a.txt")).unwrap(), "old");
        assert!(!tmp.path().join(".run.aru-stage-999999").exists());
        drop(s);
    }

    #[test]
    fn the_marker_lists_every_file_and_only_those_are_removed() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("run");
        let s = OutputSet::begin(&out, "--out", "test", false).unwrap();
        std::fs::create_dir_all(s.path("sweeps/main")).unwrap();
        std::fs::write(s.path("sweeps/main/runs.csv"), "1").unwrap();
        std::fs::write(s.path("a.txt"), "1").unwrap();
        s.commit().unwrap();
        let listed = marker_files(&out).unwrap();
        assert_eq!(
            listed.into_iter().collect::<Vec<_>>(),
            ["a.txt", "sweeps/main/runs.csv"]
        );
        // A file of the user's inside a listed directory is foreign; a set nested in one is
        // refused even with --force.
        std::fs::write(out.join("sweeps/notes.md"), "mine").unwrap();
        let e = OutputSet::begin(&out, "--out", "test", false).unwrap_err();
        assert!(format!("{e:#}").contains("sweeps/notes.md"), "{e:#}");
        std::fs::remove_file(out.join("sweeps/notes.md")).unwrap();
        OutputSet::begin(&out.join("sweeps/inner"), "--out", "test", false)
            .unwrap()
            .commit()
            .unwrap();
        let e = OutputSet::begin(&out, "--out", "test", true).unwrap_err();
        assert!(format!("{e:#}").contains("another aru output set"), "{e:#}");
        // An earlier aru's marker lists top-level names: a listed directory covers its files.
        std::fs::remove_dir_all(out.join("sweeps/inner")).unwrap();
        std::fs::write(
            out.join(MARKER),
            r#"{"command": "test", "files": ["a.txt", "sweeps"]}"#,
        )
        .unwrap();
        let s = OutputSet::begin(&out, "--out", "test", false).unwrap();
        std::fs::write(s.path("b.txt"), "2").unwrap();
        s.commit().unwrap();
        assert!(!out.join("a.txt").exists() && !out.join("sweeps").exists());
    }

    #[test]
    fn the_lock_file_is_gone_after_a_commit_a_drop_and_a_refusal() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("run");
        let lock = tmp.path().join(".run.aru-lock");
        let s = OutputSet::begin(&out, "--out", "test", false).unwrap();
        assert!(lock.exists());
        s.commit().unwrap();
        assert!(!lock.exists());
        drop(OutputSet::begin(&out, "--out", "test", false).unwrap());
        assert!(!lock.exists());
        std::fs::write(out.join("x"), "foreign").unwrap();
        assert!(OutputSet::begin(&out, "--out", "test", false).is_err());
        assert!(!lock.exists());
        // A stale lock file (a killed run's) is taken and removed too.
        std::fs::write(&lock, "999999").unwrap();
        OutputSet::begin(&out, "--out", "test", true)
            .unwrap()
            .commit()
            .unwrap();
        assert!(!lock.exists());
        let names: Vec<_> = std::fs::read_dir(tmp.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names, ["run"]);
    }
}
