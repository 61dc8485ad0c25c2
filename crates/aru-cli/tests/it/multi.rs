//! `aru multi`: two UAVs on the shipped two-site scene from one command (the exact joint
//! optimum, the learners' gaps, each UAV alone; figures and numbers written), no learned
//! joint flight above the optimum, the refusal of a team that does not fit its mission, and a
//! joint optimum beyond the memory or the time limit refused before any work as a note, with
//! a labelled lower bound (the sequential plan or the best learner) printed instead.

use super::common::*;

#[test]
fn two_uavs_fly_the_shipped_scene_from_one_command() {
    let d = tmp();
    let p = d.path();
    let out = ok(
        p,
        &[
            "multi",
            "--quick",
            "--set",
            "multi.episodes=8000",
            "--out",
            "m",
        ],
    );
    assert!(
        out.contains("twosites: 2 UAVs on 8 x 8 cells, 20 moves"),
        "{out}"
    );
    for f in [
        "multi.json",
        "episodes.csv",
        "greedy_curves.png",
        "trajectories_optimum.png",
        "trajectories_independent-q.png",
        "trajectories_joint-q.png",
    ] {
        assert!(p.join("m").join(f).is_file(), "{f}");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p.join("m/multi.json")).unwrap()).unwrap();
    let main = &j["main"];
    let opt = main["optimum"].as_f64().unwrap();
    assert!(
        out.contains(&format!("exact joint optimum: {opt:.6}")),
        "{out}"
    );
    assert_eq!(main["reference"], "exact-optimum");
    assert_eq!(main["reference_value"].as_f64().unwrap(), opt);
    // The sequential plan is a feasible joint flight: at most the optimum.
    let seq = main["sequential"].as_f64().unwrap();
    assert!(seq <= opt + 1e-9 * opt.abs(), "{seq} {opt}");
    assert!(out.contains("lower bound (sequential plan"), "{out}");
    // Two UAVs do at least as well as either alone here (and the split is worth something).
    for a in main["alone"].as_array().unwrap() {
        assert!(opt > a.as_f64().unwrap(), "{opt} {a}");
    }
    // No learned joint flight, at any checkpoint, beats the optimum.
    let runs = main["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 4, "two learners x two seeds");
    for r in runs {
        assert!(r["greedy_return"].as_f64().unwrap() <= opt + 1e-9 * opt.abs());
        for c in r["greedy_curve"].as_array().unwrap() {
            assert!(c[1].as_f64().unwrap() <= opt + 1e-9 * opt.abs(), "{c}");
        }
    }
    for g in j["gap_by_uavs"].as_array().unwrap() {
        assert!(g["gap"].as_f64().unwrap() >= -1e-9, "{g}");
    }
    // The optimal path starts at the starts and ends at the landings.
    let cells = main["reference_cells"].as_array().unwrap();
    assert_eq!(cells[0][0], serde_json::json!([0, 0]));
    assert_eq!(cells[1][0], serde_json::json!([1, 0]));
    assert_eq!(
        cells[1].as_array().unwrap().last().unwrap(),
        &serde_json::json!([1, 0])
    );
    let csv = std::fs::read_to_string(p.join("m/episodes.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4 * 2000);
}

#[test]
fn a_team_that_does_not_fit_is_refused_and_one_too_large_gets_a_labelled_lower_bound() {
    let d = tmp();
    let p = d.path();
    let e = fails(p, &["multi", "--set", "multi.uavs=3", "--out", "m"]);
    assert!(
        e.contains("multi.starts") && e.contains("allowed exactly multi.uavs = 3"),
        "{e}"
    );
    let e = fails(p, &["multi", "--set", "multi.starts=[[0, 0], [0, 0]]"]);
    assert!(
        e.contains("multi.starts: UAVs 0 and 1 start 0 cells apart"),
        "{e}"
    );
    let e = fails(p, &["multi", "--set", "mission.metric=\"sinr\""]);
    assert!(e.contains("mission.metric"), "{e}");
    // Memory: 3 UAVs on 10 x 10 with 40 moves hold 101^3 x 41 joint states.
    let big = [
        "multi",
        "--set",
        "mission.cells_x=10",
        "--set",
        "mission.cells_y=10",
        "--set",
        "mission.budget_moves=40",
        "--set",
        "multi.uavs=3",
        "--set",
        "multi.starts=[[0, 0], [1, 0], [2, 0]]",
        "--set",
        "multi.landings=[[0, 0], [1, 0], [2, 0]]",
    ];
    let mut a = big.to_vec();
    a.extend([
        "--quick",
        "--set",
        "multi.episodes=2000",
        "--out",
        "big",
        "--max-memory-mb",
        "100",
    ]);
    // Beyond the memory limit: the joint optimum refused (a note, before any work) and a
    // labelled lower bound printed instead, its gaps labelled as such.
    let out = ok(p, &a);
    assert!(
        out.contains("note: no exact joint optimum: the joint optimum would need about 338 MB"),
        "{out}"
    );
    assert!(out.contains("reference: lower bound ("), "{out}");
    assert!(
        out.contains("lower bound (best learner's greedy flight, independent-q seed "),
        "{out}"
    );
    assert!(out.contains("gap to lower bound"), "{out}");
    assert!(!out.contains("gap to optimum"), "{out}");
    assert!(!out.contains("\nexact joint optimum:"), "{out}");
    assert!(
        out.contains("joint-q          skipped: would need about 42.2 GB"),
        "{out}"
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p.join("big/multi.json")).unwrap()).unwrap();
    let main = &j["main"];
    assert!(main["optimum"].is_null());
    assert_eq!(main["joint_evaluations"], 0, "refused before any work");
    let reference = main["reference_value"].as_f64().unwrap();
    let seq = main["sequential"].as_f64().unwrap();
    // The reference is the larger of the plan and the best learner's flight.
    let best_run = main["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["greedy_return"].as_f64().unwrap())
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(reference, seq.max(best_run));
    assert_eq!(
        main["reference"],
        if seq >= best_run {
            "sequential-plan"
        } else {
            "best-learner"
        }
    );
    assert!(p.join("big/trajectories_lower_bound.png").is_file());
    assert!(!p.join("big/trajectories_optimum.png").exists());
    // Beyond the time limit (the default memory limit): the same, the time estimate noted.
    let mut a = big.to_vec();
    a.extend(["--quick", "--set", "multi.episodes=400", "--out", "big2"]);
    let out = ok(p, &a);
    assert!(
        out.contains("note: no exact joint optimum: the joint optimum would evaluate up to"),
        "{out}"
    );
    assert!(out.contains("reference: lower bound ("), "{out}");
    assert!(!p.join("out").exists(), "nothing written but --out");
}
