//! `aru reproduce`: the paper's study end to end with the embedded defaults (its parts under
//! Table I's settings and the tuned ones, the DP studies, the claims, the report). The study
//! is `aru_study`: planned, run, analysed, its claims decided and the whole output set
//! presented as bytes; this module shows progress and writes the set.

use crate::cmd::train::{progress, spinner};
use crate::output::{OutputSet, write_atomic};
use anyhow::{Context, Result};
use aru_config::Builder;
use aru_study::present::present;
use aru_study::run::plan_study;
use std::path::PathBuf;

/// Arguments of `aru reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Output directory: absent, empty or an earlier aru output; its files are replaced
    /// together when the study is done.
    #[arg(long, value_name = "DIR", default_value = "out/reproduce")]
    pub out: PathBuf,
    /// Replace --out even if it is not an aru output (everything in it is removed).
    #[arg(long)]
    pub force: bool,
    /// A smaller study (reproduce.quick_* episodes, seeds and grid sizes) for a fast check.
    #[arg(long)]
    pub quick: bool,
}

/// Runs `aru reproduce`.
pub fn run(args: &ReproduceArgs, base: Builder) -> Result<()> {
    let mut study = {
        let sp = spinner("checking the study and building its scenarios");
        let s = plan_study(&base, args.quick)?;
        sp.finish_and_clear();
        s
    };
    let mut e = aru_experiment::limits::MemoryEstimate::default();
    e.push(
        format!("per-episode records ({} episodes)", study.total_episodes()),
        study.record_bytes(),
    );
    crate::limits::enforce(
        "aru reproduce",
        &e,
        "lower reproduce.episodes, reproduce.tuned_episodes or reproduce.seeds",
    )?;
    let set = OutputSet::begin(&args.out, "--out", "reproduce", args.force)?;
    let pb = progress(study.total_episodes(), "reproduce");
    study.run(&|| pb.inc(1))?;
    pb.finish_and_clear();
    let objective = study.objective()?;
    let results = study.analyse(&objective)?;
    let mut sections = Vec::new();
    let mut published_files = Vec::new();
    for p in aru_study::published::ALL.iter() {
        let opts = if args.quick {
            aru_study::published::Options::quick(p)
        } else {
            aru_study::published::Options::full(p)
        };
        let sp = spinner(&format!("published scenario {}", p.name));
        let run = aru_study::published::run(p, &opts, &|| {})?;
        sp.finish_and_clear();
        let (files, section) =
            aru_study::published::present(&run, &format!("published/{}", p.name))?;
        published_files.extend(files);
        sections.push(section);
    }
    let sp = spinner("several UAVs: two on the two-site scene");
    let (files, section) =
        aru_study::multi::reproduce_section(args.quick, crate::limits::limit_bytes())?;
    sp.finish_and_clear();
    published_files.extend(files);
    sections.push(section);
    for f in present(&study, &results, &objective, sections)?
        .into_iter()
        .chain(published_files)
    {
        let path = set.path(&f.path);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
        }
        write_atomic(&path, &f.bytes)?;
    }
    let report = set.target().join("report.html");
    set.commit()?;
    eprintln!(
        "aru reproduce: {} runs in {:.1} s; report: {}",
        results.timing.runs,
        results.timing.total_s,
        report.display()
    );
    Ok(())
}
