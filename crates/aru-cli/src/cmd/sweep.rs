//! `aru sweep`: a study of many runs from a sweep specification (README "Sweeps").
//!
//! * `run SPEC --out DIR [--jobs J] [--shard K/N]`: every run (or shard K's) in parallel on J
//!   threads; each finished run is one record `DIR/runs/<id>.json`, written atomically (temp
//!   file + rename), so running again skips what is complete and a run killed at any moment is
//!   simply run again. A process claims a run with an exclusive create of
//!   `DIR/claims/<id>` (host and pid) so two processes on one DIR do not duplicate work; a
//!   claim whose process is dead (same host) is taken over.
//! * `slurm SPEC --shards N --out DIR`: `array.sbatch`, `merge.sbatch` and `submit.sh`.
//! * `merge DIR... --out FILE`: the CSV table; `report DIR`: figures and the claims table.

use crate::error::user_error;
use crate::output::{ensure_dir, write_atomic};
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
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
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
    /// Time limit of each task (`--time`), e.g. 02:00:00.
    #[arg(long, value_name = "LIMIT")]
    pub time: Option<String>,
    /// Partition (`--partition`).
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

/// Claims `sweep.toml` of `dir` for `ex`: writes it if absent, refuses another sweep's.
fn claim_dir(dir: &Path, ex: &Expanded) -> Result<()> {
    ensure_dir(&dir.join("runs"))?;
    ensure_dir(&dir.join("claims"))?;
    let p = dir.join("sweep.toml");
    if p.is_file() {
        let old =
            std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
        if old != ex.resolved {
            let other = load(&p).map(|(_, e)| e.hash).unwrap_or_else(|_| "?".into());
            return Err(user_error(
                format!(
                    "{} holds sweep {other} (its sweep.toml), not this spec's sweep {}",
                    dir.display(),
                    ex.hash
                ),
                Some("give another --out, or remove the directory to start again".into()),
            ));
        }
        return Ok(());
    }
    write_atomic(&p, ex.resolved.as_bytes())?;
    write_atomic(&dir.join("spec-hash"), format!("{}\n", ex.hash).as_bytes())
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
        let bytes = std::fs::read(p).with_context(|| format!("cannot read {}", p.display()))?;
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

/// How a claim attempt ended.
enum Claim {
    /// Ours now.
    Taken,
    /// Another live process holds it: `host pid`.
    Held(String),
}

/// Claims run `id`: an exclusive create of `claims/<id>`; a claim of a dead process on this
/// host (or any claim with `steal`) is removed and taken.
fn claim(dir: &Path, id: &str, host: &str, steal: bool) -> Result<Claim> {
    let p = dir.join("claims").join(id);
    for _ in 0..3 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&p)
        {
            Ok(mut f) => {
                writeln!(f, "{host} {}", std::process::id())
                    .with_context(|| format!("cannot write {}", p.display()))?;
                return Ok(Claim::Taken);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let holder = std::fs::read_to_string(&p).unwrap_or_default();
                let mut it = holder.split_whitespace();
                let (h, pid) = (it.next().unwrap_or(""), it.next().unwrap_or(""));
                // An empty claim is one being written right now (or a crash between create
                // and write): treat it as live unless stealing.
                let dead = h == host && !pid.is_empty() && !Path::new("/proc").join(pid).exists();
                if dead || steal {
                    let _ = std::fs::remove_file(&p);
                    continue;
                }
                return Ok(Claim::Held(holder.trim().to_string()));
            }
            Err(e) => {
                return Err(e).with_context(|| format!("cannot create {}", p.display()));
            }
        }
    }
    Ok(Claim::Held("(contended)".into()))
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
    claim_dir(&a.out, &ex)?;
    let done: std::collections::BTreeSet<String> = read_records(&a.out, &ex.hash)?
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
    let host = hostname();
    let pb = progress(pending.len() as u64);
    let held = AtomicUsize::new(0);
    let holder = std::sync::Mutex::new(String::new());
    let ran = AtomicUsize::new(0);
    let t0 = Instant::now();
    let results: Vec<Result<()>> = pool.install(|| {
        pending
            .par_iter()
            .map(|&i| -> Result<()> {
                let run = &ex.runs[i];
                let rec_path = a.out.join("runs").join(format!("{}.json", run.id));
                match claim(&a.out, &run.id, &host, a.steal_claims)? {
                    Claim::Held(who) => {
                        held.fetch_add(1, Ordering::Relaxed);
                        if let Ok(mut h) = holder.lock() {
                            *h = who;
                        }
                        pb.inc(1);
                        return Ok(());
                    }
                    Claim::Taken => {}
                }
                // Another process may have finished it since we listed the records.
                if !rec_path.exists() {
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
                    ran.fetch_add(1, Ordering::Relaxed);
                }
                let _ = std::fs::remove_file(a.out.join("claims").join(&run.id));
                pb.inc(1);
                Ok(())
            })
            .collect()
    });
    pb.finish_and_clear();
    let failed: Vec<&anyhow::Error> = results.iter().filter_map(|r| r.as_ref().err()).collect();
    let wall = t0.elapsed().as_secs_f64();
    let ran = ran.into_inner();
    let held = held.into_inner();
    // Complete runs now (this process's and any other's): the record files, not parsed.
    let complete = std::fs::read_dir(a.out.join("runs"))
        .map(|d| {
            d.filter(|e| {
                e.as_ref()
                    .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "json"))
            })
            .count()
        })
        .unwrap_or(0);
    println!(
        "sweep {}: {ran} runs done in {wall:.2} s ({jobs} threads, shard {}/{}), {} already complete, {held} left to other processes; {complete} of {} runs of the sweep complete in {}",
        ex.hash,
        shard.index,
        shard.count,
        mine.len() - pending.len(),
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
    if held > 0 && complete < ex.runs.len() {
        eprintln!(
            "note: {held} runs were claimed by other live processes (DIR/claims; one by `{}`); run again once they end, or with --steal-claims if they are dead",
            holder.into_inner().unwrap_or_default()
        );
    }
    Ok(())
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
    let (spec, mut ex) = load(&a.spec)?;
    aru_front::files::sweep_scene(&mut ex)?;
    ex.base.scene_memory_limit(crate::limits::limit_bytes());
    check_points(&spec.name, &ex)?;
    claim_dir(&a.out, &ex)?;
    ensure_dir(&a.out.join("logs"))?;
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
    let dir = std::fs::canonicalize(&a.out)
        .with_context(|| format!("cannot resolve {}", a.out.display()))?;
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
    write_atomic(&a.out.join("array.sbatch"), array.as_bytes())?;
    write_atomic(&a.out.join("merge.sbatch"), merge.as_bytes())?;
    write_atomic(&a.out.join("submit.sh"), submit.as_bytes())?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        for f in ["array.sbatch", "merge.sbatch", "submit.sh"] {
            std::fs::set_permissions(a.out.join(f), std::fs::Permissions::from_mode(0o755))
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
