//! Integration tests of `aru mdp`.

use super::common::*;
use std::path::{Path, PathBuf};

fn example(name: &str) -> String {
    let p: PathBuf = [
        env!("CARGO_MANIFEST_DIR"),
        "..",
        "aru-rl",
        "examples-data",
        name,
    ]
    .iter()
    .collect();
    p.to_string_lossy().into_owned()
}

fn json(s: &str) -> serde_json::Value {
    serde_json::from_str(s).unwrap_or_else(|e| panic!("not JSON ({e}):\n{s}"))
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn solve_two_state_by_hand() {
    let d = tmp();
    let file = example("two-state.json");
    for method in ["value-iteration", "policy-iteration"] {
        let out = json(&ok(
            d.path(),
            &["mdp", "solve", &file, "--gamma", "0.5", "--method", method],
        ));
        assert_eq!(out["method"], method);
        assert!(out["iterations"].as_u64().unwrap() >= 1);
        let v = out["values"].as_array().unwrap();
        assert!(
            (f(&v[0]) - 20.0 / 9.0).abs() < 1e-9
                && (f(&v[1]) - 5.0).abs() < 1e-9
                && f(&v[2]) == 0.0
        );
        assert_eq!(out["policy"], serde_json::json!([1, 0, 0]));
        let q = out["q"].as_array().unwrap();
        assert_eq!(q.len(), 3);
        assert!((f(&q[0][0]) - 19.0 / 9.0).abs() < 1e-9);
        assert!((f(&q[1][1]) - 28.0 / 9.0).abs() < 1e-9);
        assert!((f(&out["start_value"]) - 20.0 / 9.0).abs() < 1e-9);
    }
    let out = json(&ok(
        d.path(),
        &[
            "mdp", "solve", &file, "--gamma", "0.9", "--sweep", "jacobi", "--tol", "1e-12",
        ],
    ));
    assert_eq!(out["policy"], serde_json::json!([0, 1, 0]));
    assert!((f(&out["values"][1]) - 11.0).abs() < 1e-9);
}

#[test]
fn solve_refuses_gamma_one_when_a_loop_is_free() {
    let d = tmp();
    let err = fails(
        d.path(),
        &["mdp", "solve", &example("two-state.json"), "--gamma", "1"],
    );
    assert!(err.contains("two-state.json: gamma = 1 needs"), "{err}");
    assert!(err.contains("from state 0 action 0"), "{err}");
    assert!(err.contains("hint: pass --gamma below 1"), "{err}");
    // The cliff walk pays -1 per step: gamma = 1 is fine and the optimum is -13.
    let out = json(&ok(
        d.path(),
        &["mdp", "solve", &example("cliff-walk.json"), "--gamma", "1"],
    ));
    assert_eq!(f(&out["start_value"]), -13.0);
    let err = fails(
        d.path(),
        &["mdp", "solve", &example("two-state.json"), "--gamma", "1.5"],
    );
    assert!(
        err.contains("--gamma") && err.contains("outside [0, 1]"),
        "{err}"
    );
}

#[test]
fn learn_is_reproducible_and_writes_episodes_csv() {
    let d = tmp();
    let file = example("cliff-walk.json");
    let args = |out: &str| {
        vec![
            "mdp",
            "learn",
            &file,
            "--algo",
            "sarsa",
            "--episodes",
            "200",
            "--alpha",
            "0.5",
            "--epsilon",
            "0.1",
            "--gamma",
            "1",
            "--seed",
            "7",
            "--out",
            out,
            "--no-timing",
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>()
    };
    let a1 = args("a");
    let a2 = args("b");
    let s1 = ok(d.path(), &a1.iter().map(String::as_str).collect::<Vec<_>>());
    let s2 = ok(d.path(), &a2.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(s1, s2, "same seed, same bytes");
    let c1 = std::fs::read(d.path().join("a/episodes.csv")).unwrap();
    let c2 = std::fs::read(d.path().join("b/episodes.csv")).unwrap();
    assert_eq!(c1, c2);
    let out = json(&s1);
    assert_eq!(out["algo"], "sarsa");
    assert_eq!(out["episodes"], 200);
    assert!(out.get("steps_per_second").is_none());
    let returns = out["episode_returns"].as_array().unwrap();
    let steps = out["episode_steps"].as_array().unwrap();
    assert_eq!((returns.len(), steps.len()), (200, 200));
    let total: u64 = steps.iter().map(|s| s.as_u64().unwrap()).sum();
    assert_eq!(out["steps_total"].as_u64().unwrap(), total);
    assert_eq!(out["q"].as_array().unwrap().len(), 48);
    assert_eq!(out["policy"].as_array().unwrap().len(), 48);
    let csv = String::from_utf8(c1).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "episode,start_state,return,steps,avg_reward,q0,running_ar,ratio,terminated,truncated,alpha,epsilon"
    );
    assert_eq!(lines.len(), 201);
    let first: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(first[0], "0");
    assert_eq!(first[1], "36");
    assert_eq!(first[5], "0", "Q0 of the first episode is the initial Q");
    assert_eq!(first[2].parse::<f64>().unwrap(), f(&returns[0]));
    // A different seed gives a different run; timing is reported by default.
    let other = json(&ok(
        d.path(),
        &[
            "mdp",
            "learn",
            &file,
            "--algo",
            "sarsa",
            "--episodes",
            "200",
            "--seed",
            "8",
        ],
    ));
    assert_ne!(other["episode_returns"], out["episode_returns"]);
    assert!(f(&other["steps_per_second"]) > 0.0);
}

#[test]
fn learn_every_algorithm_finds_the_two_state_policy() {
    let d = tmp();
    let file = example("two-state.json");
    for algo in ["q-learning", "sarsa", "expected-sarsa", "double-q"] {
        // gamma 0.5, optimal policy [1, 0]: go to 1, then exit. epsilon decays to 0.
        let out = json(&ok(
            d.path(),
            &[
                "mdp",
                "learn",
                &file,
                "--algo",
                algo,
                "--episodes",
                "3000",
                "--gamma",
                "0.5",
                "--alpha",
                "0.5",
                "--alpha-decay",
                "exp:0.01:0.998",
                "--epsilon",
                "1",
                "--epsilon-decay",
                "linear:0:2000",
                "--max-steps",
                "50",
                "--seed",
                "3",
            ],
        ));
        assert_eq!(out["policy"][0], 1, "{algo}: {}", out["q"]);
        assert_eq!(out["policy"][1], 0, "{algo}: {}", out["q"]);
        assert!(
            (f(&out["q"][1][0]) - 5.0).abs() < 0.05,
            "{algo}: {}",
            out["q"]
        );
    }
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn refuses_bad_files_with_one_line_naming_the_entry() {
    let d = tmp();
    let cases = [
        ("empty.json", "", "empty.json: the MDP file is empty"),
        (
            "broken.json",
            "{\"states\": 2,",
            "broken.json: invalid JSON at line 1",
        ),
        (
            "neg.json",
            r#"{"states":2,"actions":1,"start":0,"terminal":[1],"transitions":[[0,0,1,1.2,0],[0,0,0,-0.2,0]]}"#,
            "neg.json: transitions[0]: probability 1.2 is greater than 1",
        ),
        (
            "sum.json",
            r#"{"states":2,"actions":1,"start":0,"terminal":[1],"transitions":[[0,0,1,0.9,0]]}"#,
            "sum.json: (s=0, a=0): probabilities sum to 0.9, not 1 (within 1e-9)",
        ),
        (
            "missing.json",
            r#"{"states":3,"actions":1,"start":0,"terminal":[2],"transitions":[[0,0,2,1,0]]}"#,
            "missing.json: state 1, action 0 has no transition and 1 is not terminal",
        ),
        (
            "range.json",
            r#"{"states":2,"actions":1,"start":0,"terminal":[1],"transitions":[[0,0,9,1,0]]}"#,
            "range.json: transitions[0]: state 9 is out of range (states are 0..2)",
        ),
        (
            "type.json",
            r#"{"states":2,"actions":1,"start":0,"terminal":[1],"transitions":[[0,0,1,1,"big"]]}"#,
            "type.json: transitions[0][4]: expected a number (reward)",
        ),
    ];
    for (name, text, want) in cases {
        let file = write(d.path(), name, text);
        for cmd in [
            vec!["mdp", "solve", &file, "--gamma", "0.9"],
            vec![
                "mdp",
                "learn",
                &file,
                "--algo",
                "q-learning",
                "--episodes",
                "5",
            ],
        ] {
            let err = fails(d.path(), &cmd);
            let first = err.lines().next().unwrap_or("");
            assert!(
                first.starts_with("error: ") && first.contains(want),
                "{cmd:?}\nwant {want}\ngot {err}"
            );
            assert!(err.contains("hint: an MDP file is JSON"), "{err}");
        }
    }
    let err = fails(d.path(), &["mdp", "solve", "nope.json", "--gamma", "0.9"]);
    assert!(err.contains("the MDP file: cannot read nope.json"), "{err}");
    assert!(
        err.contains("hint: give the path of a JSON MDP file"),
        "{err}"
    );
}

#[test]
fn refuses_bad_learning_flags() {
    let d = tmp();
    let file = example("two-state.json");
    let base = [
        "mdp",
        "learn",
        file.as_str(),
        "--algo",
        "q-learning",
        "--episodes",
        "5",
    ];
    fn with<'a>(base: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        base.iter().chain(extra).copied().collect()
    }
    assert!(
        fails(d.path(), &with(&base, &["--alpha", "0"]))
            .contains("alpha: value = 0 is outside (0, 1]")
    );
    assert!(fails(d.path(), &with(&base, &["--epsilon", "2"])).contains("outside [0, 1]"));
    assert!(
        fails(d.path(), &with(&base, &["--alpha-decay", "cosine:1"]))
            .contains("--alpha-decay `cosine:1`")
    );
    assert!(
        fails(d.path(), &with(&base, &["--epsilon-decay", "exp:0.1:1.5"])).contains("decay = 1.5")
    );
    assert!(
        fails(d.path(), &with(&base, &["--epsilon-decay", "linear:0:0"])).contains("EPISODES `0`")
    );
    assert!(
        fails(
            d.path(),
            &[
                "mdp",
                "learn",
                &file,
                "--algo",
                "td-lambda",
                "--episodes",
                "5"
            ]
        )
        .contains("td-lambda")
    );
    assert!(
        fails(
            d.path(),
            &["mdp", "learn", &file, "--algo", "sarsa", "--episodes", "0"]
        )
        .contains("--episodes")
    );
}
