//! `aru multi`: several UAVs in one airspace (`aru_study::multi`, docs/model.md §12). Flies the
//! team of `[multi]` on the shipped two-site scene (or on `--config`'s scene), prints the exact
//! joint optimum and its joint path (beyond the limit: the refusal as a note and a labelled
//! lower bound, the sequential plan or the best learner), each learner's gap, each UAV alone,
//! and the independent learners' gap against the number of UAVs; writes the figures and the
//! numbers.

use crate::cmd::train::spinner;
use crate::output::{OutputSet, write_atomic};
use anyhow::Result;
use aru_experiment::multi::Learner;
use aru_study::multi::{present, run as run_multi, shipped_builder};
use std::path::PathBuf;

/// Arguments of `aru multi`.
#[derive(Debug, clap::Args)]
pub struct MultiArgs {
    /// Output directory (default `out/multi`): absent, empty or an earlier aru output; its
    /// files are replaced together when the runs are done.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace --out even if it is not an aru output (everything in it is removed).
    #[arg(long)]
    pub force: bool,
    /// A quarter of multi.episodes, at most 2 seeds.
    #[arg(long)]
    pub quick: bool,
}

/// Runs `aru multi`: `--config` (with its `[multi]`) or the shipped scene
/// `examples/scenes/twosites.toml`, with the global `--set`s over it.
pub fn run(
    args: &MultiArgs,
    global_config: Option<&std::path::Path>,
    sets: &[String],
) -> Result<()> {
    let (name, builder) = match global_config {
        Some(path) => {
            let mut b = aru_front::files::command_line(Some(path), sets)?;
            b.scene_memory_limit(crate::limits::limit_bytes());
            (path.display().to_string(), b)
        }
        None => ("twosites".to_string(), shipped_builder(sets)),
    };
    // Checked before the output directory is claimed. The joint optimum is estimated before
    // any work: beyond the limit it is refused as a note, and a labelled lower bound printed.
    let valid = builder.build()?;
    let params = builder.section::<aru_uav::multi::MultiParams>("multi")?;
    let team = aru_experiment::multi::team(&valid, &params)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/multi"));
    let set = OutputSet::begin(&out, "--out", "multi", args.force)?;
    let sp = spinner(&format!(
        "{name}: the exact joint optimum of {} UAVs, the learners ({} episodes), the gap against the number of UAVs",
        params.uavs,
        if args.quick {
            (params.episodes / 4).max(1)
        } else {
            params.episodes
        }
    ));
    let r = run_multi(&name, &builder, args.quick, crate::limits::limit_bytes())?;
    sp.finish_and_clear();
    for f in present(&r)? {
        let path = set.path(&f.path);
        write_atomic(&path, &f.bytes)?;
    }
    let target = set.target().to_path_buf();
    set.commit()?;
    let m = &r.main;
    println!(
        "{name}: {} UAVs on {} x {} cells, {} moves, separation {} cell(s), metric {}",
        m.uavs,
        m.cells[0],
        m.cells[1],
        m.budget_moves,
        r.params.min_separation_cells,
        team.mission().spec().params.metric.name()
    );
    let gap_label = m.reference.gap_label();
    match (m.optimum, &m.joint_refused) {
        (Some(o), _) => println!(
            "exact joint optimum: {o:.6} (backward induction over {} joint states, {} joint moves, {:.2} s)",
            m.joint_states, m.joint_evaluations, m.optimum_wall_time_s
        ),
        (None, Some(why)) => println!("note: no exact joint optimum: {why}"),
        (None, None) => {}
    }
    match (m.sequential, &m.sequential_note) {
        (Some(v), _) if m.reference.is_exact() => println!(
            "lower bound (sequential plan, UAVs planned in the order {:?}): {v:.6}; {gap_label} {:.6}",
            m.sequential_order,
            m.reference_value - v
        ),
        (Some(v), _) => println!(
            "lower bound (sequential plan, UAVs planned in the order {:?}): {v:.6}",
            m.sequential_order
        ),
        (None, Some(why)) => println!("no sequential plan: {why}"),
        (None, None) => {}
    }
    if let (false, Some((l, seed, g))) = (m.reference.is_exact(), m.best_learner) {
        println!(
            "lower bound (best learner's greedy flight, {} seed {seed}): {g:.6}",
            l.name()
        );
    }
    if !m.reference.is_exact() {
        println!(
            "reference: {} {:.6} (the larger of the sequential plan and the best learner's greedy flight; every gap below is a gap to lower bound, never to the optimum)",
            m.reference.label(),
            m.reference_value
        );
    }
    println!("the reference's joint path:");
    for (i, cells) in m.reference_cells.iter().enumerate() {
        let p: Vec<String> = cells
            .iter()
            .map(|c| format!("({},{})", c[0], c[1]))
            .collect();
        println!("  UAV {i} [ix,iy], y north: {}", p.join(" "));
    }
    for (i, a) in m.alone.iter().enumerate() {
        println!(
            "UAV {i} alone (its own exact optimum): {a:.6}; the team buys {}{:.6} ({:+.2}%)",
            if m.reference.is_exact() {
                ""
            } else {
                "at least "
            },
            m.reference_value - a,
            100.0 * (m.reference_value - a) / a.abs()
        );
    }
    println!();
    println!(
        "{:<16} {:>6} {:>14} {:>18} {:>8}  conflicts",
        "learner", "seeds", "mean greedy", gap_label, "gap %"
    );
    for l in [Learner::IndependentQ, Learner::JointQ] {
        if let Some((mean, gap)) = m.learner_mean(l) {
            let runs: Vec<_> = m.runs.iter().filter(|x| x.learner == l).collect();
            let conflicts: usize = runs.iter().map(|x| x.greedy_conflicts).sum();
            println!(
                "{:<16} {:>6} {:>14.6} {:>18.6} {:>8.3}  {conflicts}",
                l.name(),
                runs.len(),
                mean,
                gap,
                100.0 * gap / m.reference_value.abs()
            );
        }
    }
    for (l, why) in &m.skipped {
        println!("{:<16} skipped: {why}", l.name());
    }
    if let Some(o) = m.optimum {
        println!(
            "{:<16} {:>6} {:>14.6} {:>18.6} {:>8.3}",
            "dp (exact)", 1, o, 0.0, 0.0
        );
    }
    println!();
    println!(
        "independent Q-learning's gap against the number of UAVs ({} x {} cells, {} moves, {} episodes x {} seeds):",
        r.gap_by_uavs.first().map_or(0, |g| g.cells),
        r.gap_by_uavs.first().map_or(0, |g| g.cells),
        r.gap_by_uavs.first().map_or(0, |g| g.budget_moves),
        r.params.episodes,
        r.params.seeds
    );
    println!(
        "{:>5} {:>30} {:>14} {:>12} {:>8} {:>14}",
        "uavs", "reference", "independent-q", "gap", "gap %", "joint-q"
    );
    for g in &r.gap_by_uavs {
        println!(
            "{:>5} {:>30} {:>14.6} {:>12.6} {:>8.3} {:>14}",
            g.uavs,
            format!(
                "{:.6} {}",
                g.reference_value,
                if g.reference.is_exact() {
                    "(exact)"
                } else {
                    "(lower bound)"
                }
            ),
            g.independent_q,
            g.gap,
            g.gap_percent,
            g.joint_q.map_or("-".into(), |v| format!("{v:.6}"))
        );
    }
    println!();
    println!(
        "figures, multi.json and episodes.csv in {}",
        target.display()
    );
    Ok(())
}
