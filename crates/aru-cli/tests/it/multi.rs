//! `aru multi`: two UAVs on the shipped two-site scene from one command (the exact joint
//! optimum, the learners' gaps, each UAV alone; figures and numbers written), no learned
//! joint flight above the optimum, and the refusals: a team that does not fit its mission,
//! and a joint optimum beyond the memory or the time limit, before any work.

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
    let cells = main["optimal_cells"].as_array().unwrap();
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
fn a_team_that_does_not_fit_or_is_too_large_is_refused_before_work() {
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
    a.extend(["--max-memory-mb", "100"]);
    let e = fails(p, &a);
    assert!(
        e.contains("the joint optimum would need about 338 MB"),
        "{e}"
    );
    let e = fails(p, &big);
    assert!(e.contains("the joint optimum would evaluate up to"), "{e}");
    assert!(!p.join("out").exists(), "nothing written");
}
