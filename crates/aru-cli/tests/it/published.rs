//! `aru scenario`: the published Bayerlein 2018 scenario from one command (its exact optimum,
//! path and the published figure's gap printed, its figures and numbers written), and
//! `aru eval --format cfoh` on a table in cfoh's format; refusals name the flag.

use super::common::*;

#[test]
fn the_bayerlein_scenario_runs_from_one_command() {
    let d = tmp();
    let p = d.path();
    let list = ok(p, &["scenario"]);
    assert!(list.starts_with("bayerlein2018"), "{list}");
    let out = ok(
        p,
        &[
            "scenario",
            "bayerlein2018",
            "--episodes",
            "20000",
            "--seeds",
            "1",
            "--out",
            "b",
        ],
    );
    assert!(out.contains("exact optimum: 2146.987092"), "{out}");
    assert!(
        out.contains("optimal path [ix,iy], y north: (0,0) (0,1)"),
        "{out}"
    );
    assert!(
        out.contains("published 2146.56: 0.4271 below the optimum"),
        "{out}"
    );
    for f in [
        "bayerlein2018.json",
        "optimal_trajectory.png",
        "optimum_vs_budget.svg",
        "protocol_trajectory.png",
    ] {
        assert!(p.join("b").join(f).is_file(), "{f}");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p.join("b/bayerlein2018.json")).unwrap())
            .unwrap();
    let rows = j["rows"].as_array().unwrap();
    let opt = j["optimum"].as_f64().unwrap();
    // No row beats the optimum; the tuned learner reaches it.
    for r in rows {
        assert!(r["return_"].as_f64().unwrap() <= opt + 1e-9, "{r}");
    }
    let tuned = rows
        .iter()
        .find(|r| r["what"] == "aru Q-learning, tuned")
        .unwrap();
    assert!((tuned["return_"].as_f64().unwrap() - opt).abs() < 1e-9);
    // Refusals.
    let e = fails(p, &["scenario", "nosuch"]);
    assert!(
        e.contains("no published scenario \"nosuch\"; allowed: bayerlein2018"),
        "{e}"
    );
    let e = fails(p, &["--config", "x.toml", "scenario", "bayerlein2018"]);
    assert!(
        e.contains("--config cannot be used with `aru scenario`"),
        "{e}"
    );
    let e = fails(p, &["scenario", "bayerlein2018", "--episodes", "0"]);
    assert!(e.contains("--episodes 0 is out of range"), "{e}");
}

#[test]
fn eval_flies_a_table_in_cfohs_format() {
    let d = tmp();
    let p = d.path();
    let cfg = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/scenes/bayerlein2018.toml"
    );
    // A table in cfoh's format ("(col,row,t)" keys, actions UP, DOWN, LEFT, RIGHT, rows from
    // the top): UP for the first four moves, then the unlisted states' zeros (the lowest legal
    // action) decide; its exact return is below the optimum.
    let mut keys = Vec::new();
    for t in 0..4 {
        keys.push(format!("\"(0,{},{t})\": [1.0, 0.0, 0.0, 0.0]", 14 - t));
    }
    std::fs::write(
        p.join("q.json"),
        format!("{{{}, \"round\": 3}}", keys.join(", ")),
    )
    .unwrap();
    let out = ok(
        p,
        &["--config", cfg, "eval", "--format", "cfoh", "--q", "q.json"],
    );
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    let opt = j["best_expected_return"].as_f64().unwrap();
    assert!((opt - 2146.987091675896).abs() < 1e-9);
    assert!(j["policy_expected_return"].as_f64().unwrap() < opt);
    assert_eq!(j["optimum_kind"], "exact");
    let e = fails(p, &["eval", "--format", "cfoh", "--q", "q.json"]);
    assert!(e.contains("--format cfoh needs --config"), "{e}");
    std::fs::write(p.join("bad.json"), "{\"(99,0,0)\": [0, 0, 0, 0]}").unwrap();
    let e = fails(
        p,
        &[
            "--config", cfg, "eval", "--format", "cfoh", "--q", "bad.json",
        ],
    );
    assert!(
        e.contains("key \"(99,0,0)\" is outside this mission's 15 x 15 grid"),
        "{e}"
    );
}
