//! `aru sweep`: a study of many runs from a sweep specification (README "Sweeps").
//!
//! * `run SPEC --out DIR [--jobs J] [--shard K/N]`: every run (or shard K's) in parallel on J
//!   threads; each finished run is one record `DIR/runs/<id>.json`, written atomically (temp
//!   file + rename), so running again skips what is complete and a run killed at any moment is
//!   simply run again. A process claims a run by creating `DIR/claims/<id>` whole and only if
//!   absent (`host pid start-time boot-id`), so two processes on one DIR do not duplicate
//!   work. A claim that is empty or unreadable, of a process of this host that has ended (or
//!   whose pid now belongs to a later process, or to this one) is taken over; one of a live
//!   process of this host is waited for; one this process cannot check (another host, an
//!   older aru's) is left, and the sweep then ends non-zero, saying how to go on.
//! * DIR follows the rules of every `--out` (not `/`, not a directory holding the current one,
//!   links resolved first) and must be new, empty or a sweep directory; its `sweep.toml` is
//!   created once, by a rename that never replaces, so one spec holds a directory.
//! * `slurm SPEC --shards N --out DIR`: `array.sbatch`, `merge.sbatch` and `submit.sh`;
//!   `--time` and `--partition` must match Slurm's forms, so nothing else reaches a script.
//! * `merge DIR... --out FILE`: the CSV table; `report DIR`: figures and the claims table.

use crate::error::user_error;
use crate::output::{ensure_dir, write_atomic, write_new};
use anyhow::{Context, Result};
use aru_config::Valid;
use aru_experiment::sweep::plan::memory;
use aru_experiment::sweep::{
    Expanded, FORMAT, Plan, RunRecord, Shard, SweepSpec, check_points, merge_csv, missing_runs,
};
use aru_study::parts::{builtin_name, builtin_parts};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `aru sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub action: SweepAction,
}

/// What `aru sweep` does.
#[derive(Debug, clap::Subcommand)]
pub enum SweepAction {
    /// Run the sweep (or one shard) in parallel; complete runs are skipped, so it resumes.
    Run(RunArgs),
    /// Write a Slurm job array (one task per shard), a merge job after it, and submit.sh.
    Slurm(SlurmArgs),
    /// Merge the records of one or more sweep directories into one CSV table.
    Merge(MergeArgs),
    /// Figures of every metric against every axis per method, and the paper's claims.
    Report(ReportArgs),
    /// Print a specification as resolved (every key of its base configuration), e.g. a
    /// built-in part of `aru reproduce` to edit and run as your own sweep.
    Spec(SpecArgs),
    /// List the built-in specifications: the parts of `aru reproduce` (and of --quick).
    List,
}

/// Arguments of `aru sweep spec`.
#[derive(Debug, clap::Args)]
pub struct SpecArgs {
    /// A sweep specification file, or a built-in one (`reproduce:PART`,
    /// `reproduce-quick:PART`; see `aru sweep list`).
    pub spec: PathBuf,
}

/// Arguments of `aru sweep run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The sweep specification (TOML), or a built-in one: `reproduce:PART` or
    /// `reproduce-quick:PART` (the parts of `aru reproduce`; see `aru sweep list`).
    pub spec: PathBuf,
    /// Sweep directory: sweep.toml, runs/<id>.json, claims/.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Threads (default: the available cores).
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
    /// Run only shard K of N (0-based: K in 0..N), e.g. --shard $SLURM_ARRAY_TASK_ID/8.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Also take over runs claimed by processes that look alive (e.g. on a dead node).
    #[arg(long)]
    pub steal_claims: bool,
}

/// Arguments of `aru sweep slurm`.
#[derive(Debug, clap::Args)]
pub struct SlurmArgs {
    /// The sweep specification (TOML), or a built-in one (`reproduce:PART`).
    pub spec: PathBuf,
    /// Array tasks (shards).
    #[arg(long, value_name = "N")]
    pub shards: usize,
    /// Sweep directory (the scripts and the runs go there).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// CPUs per array task (`--cpus-per-task`, the threads of each shard).
    #[arg(long, value_name = "J", default_value_t = 1)]
    pub jobs: usize,
    /// Time limit of each task (`--time`), e.g. 02:00:00: MINUTES, MINUTES:SECONDS,
    /// HOURS:MINUTES:SECONDS, DAYS-HOURS, DAYS-HOURS:MINUTES, DAYS-HOURS:MINUTES:SECONDS (digits
    /// only) or UNLIMITED; anything else is refused.
    #[arg(long, value_name = "LIMIT")]
    pub time: Option<String>,
    /// Partition (`--partition`): letters, digits, `_`, `.` and `-` (at most 64), several
    /// separated by `,`; anything else is refused.
    #[arg(long, value_name = "NAME")]
    pub partition: Option<String>,
}

/// Arguments of `aru sweep merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Sweep directories of one sweep (e.g. one per shard, or one shared).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// The CSV table to write.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Write the table even if some runs have no record (they are listed on stderr).
    #[arg(long)]
    pub allow_missing: bool,
    /// Leave out the wall-clock columns (policy_time_s, wall_s): the table is then the same
    /// bytes on every machine.
    #[arg(long)]
    pub no_times: bool,
}

/// Arguments of `aru sweep report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// The sweep directory.
    pub dir: PathBuf,
    /// Output directory (default DIR/report): absent, empty or an earlier aru output,
    /// replaced whole.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace --out even if it is not an aru output (everything in it is removed).
    #[arg(long)]
    pub force: bool,
}

/// Runs `aru sweep`; the global --config and --set are refused (the spec holds its base).
pub fn run(args: &SweepArgs, config: Option<&Path>, sets: &[String]) -> Result<()> {
    if config.is_some() || !sets.is_empty() {
        return Err(user_error(
            "aru sweep takes no --config or --set: the sweep spec holds its base configuration",
            Some("write config = \"FILE\" and set = [\"section.key=value\"] in the spec".into()),
        ));
    }
    match &args.action {
        SweepAction::Run(a) => run_sweep(a),
        SweepAction::Slurm(a) => slurm(a),
        SweepAction::Merge(a) => merge(a),
        SweepAction::Report(a) => report(a),
        SweepAction::Spec(a) => {
            let (_, ex) = load(&a.spec)?;
            print!("{}", ex.resolved);
            Ok(())
        }
        SweepAction::List => {
            let b = aru_config::Builder::new();
            // The same parts in the same order, with the full and the quick settings.
            for (p, q) in builtin_parts(&b, false)?
                .iter()
                .zip(builtin_parts(&b, true)?.iter())
            {
                println!(
                    "{:<28} {:<28} {:>5} runs ({:>4} with --quick)  {}",
                    builtin_name(p.name, false),
                    builtin_name(q.name, true),
                    p.spec.run_count(),
                    q.spec.run_count(),
                    short_what(p.what)
                );
            }
            Ok(())
        }
    }
}

/// The first clause of a part's description.
fn short_what(what: &str) -> &str {
    let mut end = what.len();
    for sep in [". ", " (", ": "] {
        if let Some(i) = what.find(sep) {
            end = end.min(i);
        }
    }
    what[..end].trim_end_matches('.')
}

/// Reads, parses and expands the spec at `path` (its `config` relative to its directory, and
/// its scene file), or the built-in specification `path` names (`reproduce:PART`).
pub fn load(path: &Path) -> Result<(SweepSpec, Expanded)> {
    Ok(aru_front::files::sweep_spec(path)?)
}

/// Loads a sweep directory's resolved spec.
fn load_dir(dir: &Path) -> Result<Expanded> {
    let p = dir.join("sweep.toml");
    if !p.is_file() {
        return Err(user_error(
            format!(
                "{} holds no sweep.toml: not a sweep directory",
                dir.display()
            ),
            Some("give the --out DIR of `aru sweep run`".into()),
        ));
    }
    Ok(load(&p)?.1)
}

/// Why a sweep directory may not be the root or hold the current directory.
const SWEEP_DIR: &str = "a sweep needs a directory of its own (sweep.toml, runs/, claims/)";

/// Opens the sweep directory `out` for sweep `ex` and returns it resolved. The rules of every
/// `--out` (not empty, not the root, not a directory holding the current one, symbolic links
/// resolved first); an existing directory must be empty or a sweep directory (it holds its
/// `sweep.toml`); `runs/` and `claims/` must be its own directories, not links out of it.
/// `sweep.toml` is created once, whole, by a rename that never replaces it, so of two sweeps
/// started on one new directory exactly one writes it and the other is refused.
fn claim_dir(out: &Path, ex: &Expanded) -> Result<PathBuf> {
    let (dir, _) = crate::output::resolve_out(out, "--out", SWEEP_DIR)?;
    let hint = || {
        Some(
            "give a new or empty directory, or the --out DIR of an earlier `aru sweep run` of this spec"
                .to_string(),
        )
    };
    match std::fs::symlink_metadata(&dir) {
        Ok(m) if !m.is_dir() => {
            return Err(user_error(
                format!("--out {} exists and is not a directory", out.display()),
                hint(),
            ));
        }
        Ok(_) => {}
        Err(_) => ensure_dir(&dir)?,
    }
    let p = dir.join("sweep.toml");
    match std::fs::symlink_metadata(&p) {
        Ok(m) if !m.is_file() => {
            return Err(user_error(
                format!(
                    "--out {}: its sweep.toml is not a regular file (a link or a directory)",
                    out.display()
                ),
                hint(),
            ));
        }
        Ok(_) => {}
        Err(_) => {
            if let Some(e) = foreign_entry(&dir)? {
                return Err(user_error(
                    format!(
                        "--out {} is not empty and not a sweep directory (no sweep.toml; it holds {e:?})",
                        out.display()
                    ),
                    hint(),
                ));
            }
        }
    }
    if !write_new(&p, ex.resolved.as_bytes())? {
        let old = aru_front::files::read_text(
            &p,
            aru_front::files::Limits::DEFAULT.text_bytes,
            "the sweep directory's sweep.toml",
        )?;
        if old != ex.resolved {
            let other = load(&p).map(|(_, e)| e.hash).unwrap_or_else(|_| "?".into());
            if other == ex.hash {
                // The same sweep once resolved: the stored text was edited (a comment, spaces).
                return Err(user_error(
                    format!(
                        "{} is this spec's sweep {other}, but its sweep.toml was edited by hand (it differs from the resolved text aru wrote)",
                        out.display()
                    ),
                    Some(format!("restore it: aru sweep spec SPEC > {}", p.display())),
                ));
            }
            return Err(user_error(
                format!(
                    "{} holds sweep {other} (its sweep.toml), not this spec's sweep {}",
                    out.display(),
                    ex.hash
                ),
                Some("give another --out, or remove the directory to start again".into()),
            ));
        }
    }
    for sub in ["runs", "claims"] {
        own_dir(&dir, sub, out)?;
    }
    let hash_file = dir.join("spec-hash");
    let hash_line = format!("{}\n", ex.hash);
    if std::fs::read_to_string(&hash_file).ok().as_deref() != Some(hash_line.as_str()) {
        write_atomic(&hash_file, hash_line.as_bytes())?;
    }
    Ok(dir)
}

/// An entry of `dir` that makes it neither empty nor a sweep directory started by a run that
/// was killed before its sweep.toml: anything but aru's temporary files and empty `runs/`,
/// `claims/` and `logs/` directories.
fn foreign_entry(dir: &Path) -> Result<Option<String>> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot list {}", dir.display()))?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    if names.iter().any(|n| n == "sweep.toml") {
        // Another process created it since we looked: a sweep directory (whose spec the
        // caller compares).
        return Ok(None);
    }
    Ok(names.into_iter().find(|n| {
        let p = dir.join(n);
        let empty_own_dir = ["runs", "claims", "logs"].contains(&n.as_str())
            && std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_dir())
            && std::fs::read_dir(&p).is_ok_and(|mut d| d.next().is_none());
        !(n.starts_with(crate::output::TMP_PREFIX) || empty_own_dir)
    }))
}

/// `dir/sub`, created if absent; refused if it is a link or not a directory (records written
/// through it would land outside the sweep directory).
fn own_dir(dir: &Path, sub: &str, out: &Path) -> Result<PathBuf> {
    let p = dir.join(sub);
    match std::fs::symlink_metadata(&p) {
        Ok(m) if m.is_dir() => Ok(p),
        Ok(_) => Err(user_error(
            format!(
                "--out {}: {sub} is a symbolic link or not a directory; a sweep writes only into its own directories",
                out.display()
            ),
            Some(format!(
                "remove {} (aru creates it), or give another --out",
                out.join(sub).display()
            )),
        )),
        Err(_) => {
            ensure_dir(&p)?;
            Ok(p)
        }
    }
}

/// Threads reading record files.
const IO_THREADS: usize = 16;

/// The records of `dir/runs` (in parallel); a record of another sweep is an error.
fn read_records(dir: &Path, hash: &str) -> Result<Vec<RunRecord>> {
    let runs = dir.join("runs");
    let mut paths = Vec::new();
    if runs.is_dir() {
        for e in
            std::fs::read_dir(&runs).with_context(|| format!("cannot list {}", runs.display()))?
        {
            let p = e?.path();
            if p.extension().is_some_and(|x| x == "json") {
                paths.push(p);
            }
        }
    }
    paths.sort();
    // Reading many small files is bound by the file system's latency, not by the CPU (a cold
    // cache: 8.0 s for 100,000 records on two threads): more threads than cores keep more
    // reads in flight.
    let io = rayon::ThreadPoolBuilder::new()
        .num_threads(IO_THREADS)
        .build()
        .context("cannot start the reading threads")?;
    let read_one = |p: &PathBuf| -> Result<RunRecord> {
        let bytes = aru_front::files::read_bounded(
            p,
            aru_front::files::Limits::DEFAULT.record_bytes,
            "sweep record",
        )?;
        #[derive(serde::Deserialize)]
        struct Format {
            format: Option<u32>,
        }
        if let Ok(Format { format: Some(f) }) = serde_json::from_slice::<Format>(&bytes)
            && f != FORMAT
        {
            return Err(user_error(
                format!(
                    "{}: a record of format {f}, written by another aru (this one writes format {FORMAT})",
                    p.display()
                ),
                Some("run the sweep again into a new directory".into()),
            ));
        }
        let r: RunRecord = serde_json::from_slice(&bytes).map_err(|e| {
            user_error(
                format!("{}: not a run record: {e}", p.display()),
                Some("remove the file; `aru sweep run` writes it again".into()),
            )
        })?;
        if r.spec_hash != hash {
            return Err(user_error(
                format!(
                    "{}: a record of sweep {}, not of this directory's sweep {hash}",
                    p.display(),
                    r.spec_hash
                ),
                Some(
                    "records of different sweeps cannot be merged; keep one sweep per directory"
                        .into(),
                ),
            ));
        }
        let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or("");
        if stem != r.run_id {
            return Err(user_error(
                format!("{}: holds run {}, not {stem}", p.display(), r.run_id),
                None,
            ));
        }
        Ok(r)
    };
    let recs: Vec<RunRecord> =
        io.install(|| paths.par_iter().map(read_one).collect::<Result<_>>())?;
    Ok(recs)
}

fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .or_else(|_| std::env::var("HOSTNAME"))
        .unwrap_or_else(|_| "unknown-host".into())
}

/// A running process's start time, in clock ticks after boot (field 22 of `/proc/PID/stat`):
/// with the boot id, what tells a process from a later one given the same pid. `None` if there
/// is no such process, or it has ended and waits to be reaped (a zombie, state `Z` or `X`).
fn start_time(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let mut after = stat[stat.rfind(')')? + 1..].split_whitespace();
    if matches!(after.next()?, "Z" | "X" | "x") {
        return None;
    }
    after.nth(18)?.parse().ok()
}

fn boot_id() -> Option<String> {
    std::fs::read_to_string("/proc/sys/kernel/random/boot_id")
        .ok()
        .map(|s| s.trim().to_string())
}

/// This process as its claims record it: `host pid start-time boot-id`.
struct Me {
    host: String,
    pid: u32,
    boot: Option<String>,
    line: String,
}

impl Me {
    fn new() -> Self {
        let host = hostname();
        let pid = std::process::id();
        let boot = boot_id();
        let start = start_time(pid);
        let line = match (start, &boot) {
            (Some(s), Some(b)) => format!("{host} {pid} {s} {b}\n"),
            _ => format!("{host} {pid}\n"),
        };
        Self {
            host,
            pid,
            boot,
            line,
        }
    }

    /// What the claim `text` says of its holder.
    fn judge(&self, text: &str) -> Holder {
        let mut it = text.split_whitespace();
        let (Some(host), Some(pid)) = (it.next(), it.next().and_then(|p| p.parse::<u32>().ok()))
        else {
            // Empty or unreadable: claims are created whole (write_new), so no live process's
            // claim looks like this (a full disk, a kill or an older aru left it).
            return Holder::Dead;
        };
        if host != self.host {
            return Holder::Unknown;
        }
        if pid == self.pid {
            // Not this process's (it claims each run once, and only runs it has not claimed):
            // an earlier process's, whose pid this one was given.
            return Holder::Dead;
        }
        let (start, boot) = (it.next().and_then(|s| s.parse::<u64>().ok()), it.next());
        if let (Some(b), Some(mine)) = (boot, &self.boot)
            && b != mine
        {
            return Holder::Dead; // before a reboot
        }
        if start_time(self.pid).is_none() {
            return Holder::Unknown; // no /proc to look in
        }
        match (start_time(pid), start) {
            (None, _) => Holder::Dead,
            (Some(now), Some(then)) if now != then => Holder::Dead, // the pid was reused
            (Some(_), Some(_)) => Holder::Live,
            // An older aru's claim (no start time) of a pid that exists: maybe reused.
            (Some(_), None) => Holder::Unknown,
        }
    }
}

/// A claim's holder, as far as this process can tell.
#[derive(Debug, PartialEq)]
enum Holder {
    /// Gone: the claim is stale and taken over.
    Dead,
    /// A process of this host that is running: wait for it.
    Live,
    /// On another host, or not checkable: left alone (`--steal-claims` takes it).
    Unknown,
}

/// How a claim attempt ended.
enum Claim {
    /// Ours now.
    Taken,
    /// Held by a live process on this host: `host pid ...`.
    Live(String),
    /// Held by a process this one cannot check: `host pid ...`.
    Unknown(String),
}

/// Claims run `id`: creates `claims/<id>` whole, only if absent (write_new); a claim whose
/// holder is dead (or any claim with `steal`) is removed and the creation tried again.
fn claim(dir: &Path, id: &str, me: &Me, steal: bool) -> Result<Claim> {
    let p = dir.join("claims").join(id);
    for _ in 0..5 {
        if write_new(&p, me.line.as_bytes())? {
            return Ok(Claim::Taken);
        }
        let before = std::fs::symlink_metadata(&p).ok();
        let text = match std::fs::read(&p) {
            Ok(b) => String::from_utf8_lossy(&b).into_owned(),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(_) => String::new(),
        };
        let holder = if steal { Holder::Dead } else { me.judge(&text) };
        match holder {
            Holder::Live => return Ok(Claim::Live(text.trim().to_string())),
            Holder::Unknown => return Ok(Claim::Unknown(text.trim().to_string())),
            Holder::Dead => {}
        }
        // Remove it only if it is still the claim judged (another process may have taken it
        // over meanwhile).
        if same_file(before.as_ref(), std::fs::symlink_metadata(&p).ok().as_ref()) {
            match std::fs::remove_file(&p) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => {
                    return Err(user_error(
                        format!("cannot remove the stale claim {}: {e}", p.display()),
                        Some("remove it by hand, then run again".into()),
                    ));
                }
            }
        }
    }
    Ok(Claim::Live("(contended)".into()))
}

#[cfg(unix)]
fn same_file(a: Option<&std::fs::Metadata>, b: Option<&std::fs::Metadata>) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (a, b) {
        (Some(a), Some(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(a: Option<&std::fs::Metadata>, b: Option<&std::fs::Metadata>) -> bool {
    a.is_some() && b.is_some()
}

/// What became of one pending run in one pass.
enum Outcome {
    /// This process ran it.
    Ran,
    /// Its record exists (another process wrote it).
    Complete,
    /// A live process of this host holds it.
    Wait(String),
    /// A process this one cannot check holds it.
    Left(String),
}

fn progress(total: u64) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(
        "sweep [{bar:40}] {pos}/{len} runs, {per_sec}, ETA {eta} ({elapsed})",
    ) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb
}

fn run_sweep(a: &RunArgs) -> Result<()> {
    let shard = match &a.shard {
        Some(s) => Shard::parse(s)
            .map_err(|m| user_error(m, Some("K/N with 0 <= K < N, e.g. --shard 0/4".into())))?,
        None => Shard::ALL,
    };
    let jobs = match a.jobs {
        Some(0) => {
            return Err(user_error(
                "--jobs 0: at least 1 thread",
                Some("omit --jobs to use every core".into()),
            ));
        }
        Some(j) if j > 4096 => return Err(user_error(format!("--jobs {j}: at most 4096"), None)),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let (spec, mut ex) = load(&a.spec)?;
    aru_front::files::sweep_scene(&mut ex)?;
    ex.base.scene_memory_limit(crate::limits::limit_bytes());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("cannot start the thread pool")?;
    let valid: Vec<Valid> = pool.install(|| check_points(&spec.name, &ex))?;
    // Memory before any work: every distinct setup at once and `jobs` runs in flight.
    crate::limits::enforce(
        &format!("aru sweep run {}", a.spec.display()),
        &memory(&valid, jobs),
        "use fewer --jobs, smaller grids or fewer episodes",
    )?;
    let dir = claim_dir(&a.out, &ex)?;
    let done: std::collections::BTreeSet<String> = read_records(&dir, &ex.hash)?
        .into_iter()
        .map(|r| r.run_id)
        .collect();
    let mine: Vec<usize> = (0..ex.runs.len()).filter(|&i| shard.holds(i)).collect();
    let pending: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|&i| !done.contains(&ex.runs[i].id))
        .collect();
    // The setups the pending runs need, built once each (in parallel).
    let plan = pool.install(|| Plan::new(ex, valid, &pending))?;
    let ex = &plan.expanded;
    let me = Me::new();
    let pb = progress(pending.len() as u64);
    let t0 = Instant::now();
    let attempt = |i: usize| -> Result<Outcome> {
        let run = &ex.runs[i];
        let rec_path = dir.join("runs").join(format!("{}.json", run.id));
        if rec_path.exists() {
            pb.inc(1);
            return Ok(Outcome::Complete);
        }
        match claim(&dir, &run.id, &me, a.steal_claims)? {
            Claim::Live(who) => return Ok(Outcome::Wait(who)),
            Claim::Unknown(who) => return Ok(Outcome::Left(who)),
            Claim::Taken => {}
        }
        // Another process may have finished it since we looked.
        let result = if rec_path.exists() {
            Ok(Outcome::Complete)
        } else {
            (|| {
                let out = plan
                    .run(i, &|| {})
                    .with_context(|| format!("run {} failed", run.id))?;
                let rec = plan
                    .record(i, &out)
                    .with_context(|| format!("run {} has no setup", run.id))?;
                let mut s =
                    serde_json::to_string_pretty(&rec).context("cannot serialise a record")?;
                s.push('\n');
                write_atomic(&rec_path, s.as_bytes())?;
                Ok(Outcome::Ran)
            })()
        };
        // Released whatever happened: a failed run is free for another process to try.
        let _ = std::fs::remove_file(dir.join("claims").join(&run.id));
        if result.is_ok() {
            pb.inc(1);
        }
        result
    };
    // Passes over the runs not yet done: the first over every pending run; then, while live
    // processes of this host hold some, again over those (a holder that dies is taken over).
    let mut todo = pending.clone();
    let mut ran = 0usize;
    let mut failed: Vec<anyhow::Error> = Vec::new();
    let mut left: Vec<String> = Vec::new();
    let mut noted = false;
    loop {
        let outcomes: Vec<(usize, Result<Outcome>)> =
            pool.install(|| todo.par_iter().map(|&i| (i, attempt(i))).collect());
        let mut waiting = Vec::new();
        let mut holder = String::new();
        for (i, o) in outcomes {
            match o {
                Ok(Outcome::Ran) => ran += 1,
                Ok(Outcome::Complete) => {}
                Ok(Outcome::Wait(who)) => {
                    waiting.push(i);
                    holder = who;
                }
                Ok(Outcome::Left(who)) => left.push(who),
                Err(e) => failed.push(e),
            }
        }
        if waiting.is_empty() {
            break;
        }
        if !failed.is_empty() {
            left.extend(waiting.iter().map(|_| holder.clone()));
            break;
        }
        if !noted {
            pb.suspend(|| {
                eprintln!(
                    "note: waiting for {} runs claimed by other aru processes on this host (one by `{holder}`); they are taken over if those end without them",
                    waiting.len()
                )
            });
            noted = true;
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
        todo = waiting;
    }
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    // Complete runs now (this process's and any other's): the record files, not parsed.
    let complete = std::fs::read_dir(dir.join("runs"))
        .map(|d| {
            d.filter(|e| {
                e.as_ref()
                    .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "json"))
            })
            .count()
        })
        .unwrap_or(0);
    println!(
        "sweep {}: {ran} runs done in {wall:.2} s ({jobs} threads, shard {}/{}), {} already complete, {} left to other processes; {complete} of {} runs of the sweep complete in {}",
        ex.hash,
        shard.index,
        shard.count,
        mine.len() - pending.len(),
        left.len(),
        ex.runs.len(),
        a.out.display()
    );
    if let Some(e) = failed.first() {
        return Err(anyhow::anyhow!(
            "{} of {} runs failed; the first: {e:#}",
            failed.len(),
            pending.len()
        ));
    }
    if let Some(who) = left.first() {
        let again = match &a.shard {
            Some(s) => format!(
                "aru sweep run {} --out {} --shard {s}",
                a.spec.display(),
                a.out.display()
            ),
            None => format!(
                "aru sweep run {} --out {}",
                a.spec.display(),
                a.out.display()
            ),
        };
        return Err(user_error(
            format!(
                "sweep {} stopped with {} of its {} runs left: claimed by processes this one cannot check (on another host, or by an older aru; one by `{who}`)",
                ex.hash,
                left.len(),
                mine.len()
            ),
            Some(format!(
                "run `{again}` again once they have ended; if they are dead (e.g. their node is down), add --steal-claims (their claims are in {})",
                a.out.join("claims").display()
            )),
        ));
    }
    Ok(())
}

/// Whether `s` is a Slurm time limit (`sbatch --time`): `MINUTES`, `MINUTES:SECONDS`,
/// `HOURS:MINUTES:SECONDS`, `DAYS-HOURS`, `DAYS-HOURS:MINUTES`, `DAYS-HOURS:MINUTES:SECONDS`
/// (digits only), or `UNLIMITED` / `INFINITE`. Nothing else reaches `array.sbatch`.
fn slurm_time(s: &str) -> bool {
    if s.eq_ignore_ascii_case("unlimited") || s.eq_ignore_ascii_case("infinite") {
        return true;
    }
    let digits = |x: &str| (1..=9).contains(&x.len()) && x.bytes().all(|b| b.is_ascii_digit());
    let (days, clock) = match s.split_once('-') {
        Some((d, c)) => (Some(d), c),
        None => (None, s),
    };
    let parts: Vec<&str> = clock.split(':').collect();
    days.is_none_or(digits) && parts.len() <= 3 && parts.iter().all(|p| digits(p))
}

/// Whether `s` is one or more Slurm partition names (`sbatch --partition`), separated by
/// commas: letters, digits, `_`, `.` and `-`, at most 64 each.
fn slurm_partition(s: &str) -> bool {
    s.split(',').all(|p| {
        (1..=64).contains(&p.len())
            && p.bytes()
                .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'.' | b'-'))
    })
}

/// Whether `c` may stand in a path on an `#SBATCH` line, which sbatch splits at spaces, reads
/// quotes and backslashes in, expands `%` in (`--output`), and ends at a newline.
fn sbatch_safe(c: char) -> bool {
    !(c.is_control() || c.is_whitespace() || matches!(c, '"' | '\'' | '\\' | '%'))
}

/// A shell word in single quotes.
fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

fn slurm(a: &SlurmArgs) -> Result<()> {
    if a.shards == 0 || a.shards > 100_000 {
        return Err(user_error(
            format!("--shards {}: must be in 1..=100000", a.shards),
            None,
        ));
    }
    if a.jobs == 0 {
        return Err(user_error("--jobs 0: at least 1 CPU per task", None));
    }
    if let Some(t) = &a.time
        && !slurm_time(t)
    {
        return Err(user_error(
            format!(
                "--time {t:?}: not a Slurm time limit; allowed: MINUTES, MINUTES:SECONDS, HOURS:MINUTES:SECONDS, DAYS-HOURS, DAYS-HOURS:MINUTES or DAYS-HOURS:MINUTES:SECONDS (digits), or UNLIMITED"
            ),
            Some("e.g. --time 02:00:00 or --time 1-12".into()),
        ));
    }
    if let Some(p) = &a.partition
        && !slurm_partition(p)
    {
        return Err(user_error(
            format!(
                "--partition {p:?}: not a Slurm partition name; allowed: letters, digits, '_', '.' and '-' (at most 64), several separated by ','"
            ),
            Some("e.g. --partition compute, or --partition short,long".into()),
        ));
    }
    let (spec, mut ex) = load(&a.spec)?;
    aru_front::files::sweep_scene(&mut ex)?;
    ex.base.scene_memory_limit(crate::limits::limit_bytes());
    check_points(&spec.name, &ex)?;
    // The log directory goes on an #SBATCH line, which no quoting protects: checked before
    // anything is created.
    let (dir, _) = crate::output::resolve_out(&a.out, "--out", SWEEP_DIR)?;
    if let Some(c) = dir
        .to_str()
        .and_then(|d| d.chars().find(|&c| !sbatch_safe(c)))
        .or_else(|| dir.to_str().is_none().then_some('?'))
    {
        return Err(user_error(
            format!(
                "--out {}: its path {dir:?} holds {c:?}, which an #SBATCH line cannot carry (allowed: printable characters but spaces, quotes, '\\' and '%')",
                a.out.display()
            ),
            Some("give a directory whose full path has none of these, e.g. --out out/study".into()),
        ));
    }
    let dir = claim_dir(&a.out, &ex)?;
    own_dir(&dir, "logs", &a.out)?;
    let aru = std::env::current_exe().context("cannot find the aru binary's path")?;
    // A built-in specification is passed on by name; a file by its absolute path.
    let builtin = a
        .spec
        .to_str()
        .is_some_and(|n| aru_study::parts::builtin(n).is_some());
    let spec_abs = if builtin {
        a.spec.clone()
    } else {
        std::fs::canonicalize(&a.spec)
            .with_context(|| format!("cannot resolve {}", a.spec.display()))?
    };
    let q = |p: &Path| sh_quote(&p.display().to_string());
    let short = &ex.hash[..8];
    let n = a.shards;
    let mut head = String::new();
    if let Some(t) = &a.time {
        head.push_str(&format!("#SBATCH --time={t}\n"));
    }
    if let Some(p) = &a.partition {
        head.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    let array = format!(
        "#!/bin/bash\n\
         # aru sweep {hash}: one array task per shard (K = $SLURM_ARRAY_TASK_ID of {n}).\n\
         # Re-submitting is safe: complete runs are skipped.\n\
         #SBATCH --job-name=aru-sweep-{short}\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --cpus-per-task={jobs}\n\
         #SBATCH --output={logs}/shard-%a.out\n\
         {head}\
         set -euo pipefail\n\
         exec {aru} sweep run {spec} --out {dir} --jobs \"${{SLURM_CPUS_PER_TASK:-{jobs}}}\" --shard \"${{SLURM_ARRAY_TASK_ID}}/{n}\"\n",
        hash = ex.hash,
        last = n - 1,
        jobs = a.jobs,
        logs = dir.join("logs").display(),
        aru = q(&aru),
        spec = q(&spec_abs),
        dir = q(&dir),
    );
    let merge = format!(
        "#!/bin/bash\n\
         # aru sweep {hash}: merge the shards' records into results.csv, then the report.\n\
         #SBATCH --job-name=aru-merge-{short}\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --output={logs}/merge.out\n\
         {head}\
         set -euo pipefail\n\
         {aru} sweep merge {dir} --out {csv}\n\
         {aru} sweep report {dir}\n",
        hash = ex.hash,
        logs = dir.join("logs").display(),
        aru = q(&aru),
        dir = q(&dir),
        csv = q(&dir.join("results.csv")),
    );
    let submit = "#!/bin/sh\n\
         # Submits the array, then the merge once every array task succeeded (afterok).\n\
         set -eu\n\
         cd \"$(dirname \"$0\")\"\n\
         array=$(sbatch --parsable array.sbatch)\n\
         array=${array%%;*}\n\
         merge=$(sbatch --parsable --dependency=afterok:\"$array\" merge.sbatch)\n\
         merge=${merge%%;*}\n\
         echo \"array job $array, merge job $merge (afterok:$array)\"\n"
        .to_string();
    write_atomic(&dir.join("array.sbatch"), array.as_bytes())?;
    write_atomic(&dir.join("merge.sbatch"), merge.as_bytes())?;
    write_atomic(&dir.join("submit.sh"), submit.as_bytes())?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        for f in ["array.sbatch", "merge.sbatch", "submit.sh"] {
            std::fs::set_permissions(dir.join(f), std::fs::Permissions::from_mode(0o755))
                .with_context(|| format!("cannot make {f} executable"))?;
        }
    }
    println!(
        "sweep {}: {} runs in {n} array tasks; submit with {}/submit.sh",
        ex.hash,
        ex.runs.len(),
        dir.display()
    );
    Ok(())
}

/// The expansion and the records of several directories of one sweep; records found twice
/// must agree (wall-clock fields aside).
pub fn gather(dirs: &[PathBuf]) -> Result<(Expanded, Vec<RunRecord>)> {
    let ex = load_dir(&dirs[0])?;
    let mut by_id: BTreeMap<String, RunRecord> = BTreeMap::new();
    for d in dirs {
        let e = load_dir(d)?;
        if e.hash != ex.hash {
            return Err(user_error(
                format!(
                    "{} holds sweep {}, {} holds sweep {}: records of different sweeps cannot be merged",
                    dirs[0].display(),
                    ex.hash,
                    d.display(),
                    e.hash
                ),
                None,
            ));
        }
        for r in read_records(d, &ex.hash)? {
            match by_id.get(&r.run_id) {
                Some(old) => {
                    if old.without_times() != r.without_times() {
                        return Err(user_error(
                            format!(
                                "run {} has two different records (in {})",
                                r.run_id,
                                d.display()
                            ),
                            None,
                        ));
                    }
                }
                None => {
                    by_id.insert(r.run_id.clone(), r);
                }
            }
        }
    }
    Ok((ex, by_id.into_values().collect()))
}

fn merge(a: &MergeArgs) -> Result<()> {
    let (ex, recs) = gather(&a.dirs)?;
    let missing = missing_runs(&ex, &recs).map_err(|m| user_error(m, None))?;
    if !missing.is_empty() {
        let list: Vec<&str> = missing.iter().take(20).map(String::as_str).collect();
        let msg = format!(
            "{} of {} runs have no record: {}{}",
            missing.len(),
            ex.runs.len(),
            list.join(", "),
            if missing.len() > 20 { ", ..." } else { "" }
        );
        if !a.allow_missing {
            return Err(user_error(
                msg,
                Some("run `aru sweep run` (or the missing shards) again; --allow-missing writes the table anyway".into()),
            ));
        }
        eprintln!("warning: {msg}");
    }
    let csv = merge_csv(&ex.columns, &recs, !a.no_times);
    write_atomic(&a.out, csv.as_bytes())?;
    println!(
        "sweep {}: {} of {} runs merged into {}",
        ex.hash,
        recs.len(),
        ex.runs.len(),
        a.out.display()
    );
    Ok(())
}

fn report(a: &ReportArgs) -> Result<()> {
    let (ex, recs) = gather(std::slice::from_ref(&a.dir))?;
    let out = a.out.clone().unwrap_or_else(|| a.dir.join("report"));
    crate::cmd::sweep_report::write(&ex, &recs, &out, a.force)
}
