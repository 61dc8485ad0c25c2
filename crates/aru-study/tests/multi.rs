//! `aru reproduce`'s section on several UAVs and `aru multi`'s study beyond the limit: the
//! exact joint optimum where it fits, each learner's gap to it, the single-UAV optima and the
//! sequential plan below it; beyond the memory limit, the joint optimum refused as a note and
//! a labelled lower bound as the reference, never called the optimum.

use aru_experiment::multi::Reference;
use aru_report::Block;
use aru_study::multi::{reproduce_section, run_with, shipped_builder};

fn text(blocks: &[Block]) -> String {
    blocks
        .iter()
        .map(|b| match b {
            Block::Paragraph(p) => p.clone(),
            Block::Table(t) => format!(
                "{} | {} | {}",
                t.caption.clone().unwrap_or_default(),
                t.header.join(" | "),
                t.rows
                    .iter()
                    .map(|r| r.join(" | "))
                    .collect::<Vec<_>>()
                    .join("\n")
            ),
            Block::Figure(f) => f.caption.clone(),
            _ => String::new(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_reproduce_section_holds_the_team_against_its_exact_optimum() {
    let (files, section) = reproduce_section(true, 1 << 32).unwrap();
    let names: Vec<&str> = files.iter().map(|f| f.path.as_str()).collect();
    for f in [
        "multi/twosites.json",
        "multi/trajectories_optimum.png",
        "multi/trajectories_optimum.svg",
        "multi/greedy_curves.png",
        "multi/greedy_curves.svg",
    ] {
        assert!(names.contains(&f), "{f} in {names:?}");
    }
    let j: serde_json::Value = serde_json::from_slice(&files[0].bytes).unwrap();
    let m = &j["main"];
    let opt = m["optimum"].as_f64().unwrap();
    assert_eq!(m["reference"], "exact-optimum");
    let seq = m["sequential"].as_f64().unwrap();
    assert!(seq <= opt + 1e-9 * opt, "{seq} {opt}");
    // What the second UAV buys: the team beats either UAV alone on this scene.
    for a in m["alone"].as_array().unwrap() {
        assert!(opt > a.as_f64().unwrap(), "{opt} {a}");
    }
    // No learner above the optimum; both learners ran (2 seeds each with quick).
    let runs = m["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 4);
    for r in runs {
        assert!(r["greedy_return"].as_f64().unwrap() <= opt + 1e-9 * opt);
    }
    assert!(
        j["gap_by_uavs"].as_array().unwrap().is_empty(),
        "aru multi has it"
    );
    let t = text(&section.blocks);
    assert!(
        t.contains(&format!("the exact joint optimum is {opt:.3}")),
        "{t}"
    );
    assert!(t.contains("gap to optimum"), "{t}");
    assert!(
        t.contains("UAV 0 alone") && t.contains("UAV 1 alone"),
        "{t}"
    );
    assert!(t.contains("independent-q (mean of 2 seeds)"), "{t}");
    assert!(t.contains("joint-q (mean of 2 seeds)"), "{t}");
}

#[test]
fn beyond_the_memory_limit_the_study_labels_a_lower_bound() {
    // The joint optimum's values take 710 kB here (88725 joint states x 8 B): refused at 500 kB,
    // as is the joint Q table; the sequential plan's few kB fit.
    let b = shipped_builder(&["multi.episodes=2000".into()]);
    let r = run_with("twosites", &b, true, 500_000, false).unwrap();
    let m = &r.main;
    assert!(m.optimum.is_none());
    assert_eq!(m.joint_evaluations, 0, "refused before any work");
    let why = m.joint_refused.as_deref().unwrap();
    assert!(why.contains("the joint optimum would need about"), "{why}");
    assert!(!m.reference.is_exact());
    assert_eq!(m.reference.gap_label(), "gap to lower bound");
    let seq = m.sequential.unwrap();
    let best = m
        .runs
        .iter()
        .map(|x| x.greedy_return)
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(m.reference_value, seq.max(best));
    assert_eq!(
        m.reference,
        if seq >= best {
            Reference::SequentialPlan
        } else {
            Reference::BestLearner
        }
    );
    assert_eq!(m.skipped.len(), 1, "joint-q's table is over the limit");
    // The bound's path is a flight of the team from its starts.
    assert_eq!(m.reference_cells[0][0], [0, 0]);
    assert_eq!(m.reference_cells[1][0], [1, 0]);
    // Within the limit the same study is exact, and the bound below the optimum.
    let e = run_with("twosites", &b, true, 1 << 32, false).unwrap();
    let opt = e.main.optimum.unwrap();
    assert!(
        m.reference_value <= opt + 1e-9 * opt,
        "{} {opt}",
        m.reference_value
    );
    assert_eq!(
        e.main.sequential, m.sequential,
        "the plan does not depend on the limit"
    );
}
