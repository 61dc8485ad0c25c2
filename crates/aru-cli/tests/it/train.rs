//! Integration tests of `aru train`, `aru eval` and `aru reproduce`.

use super::common::*;
use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn json_file(p: &Path) -> Value {
    serde_json::from_str(
        &std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())),
    )
    .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Every file of a directory with its bytes, sorted by name.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// Removes the wall-clock fields (the only ones allowed to differ between identical runs).
fn strip_timing(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.retain(|k, _| {
                !(k.contains("wall_time")
                    || k == "learning_time_s"
                    || k.contains("policy_time")
                    || k == "steps_per_second"
                    || k == "timing")
            });
            for x in m.values_mut() {
                strip_timing(x);
            }
        }
        Value::Array(a) => a.iter_mut().for_each(strip_timing),
        _ => {}
    }
}

fn assert_same_outputs(a: &Path, b: &Path) {
    let fa = files(a);
    let fb = files(b);
    assert_eq!(
        fa.iter().map(|f| &f.0).collect::<Vec<_>>(),
        fb.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for ((name, x), (_, y)) in fa.iter().zip(&fb) {
        if name.ends_with(".json") {
            let mut jx: Value = serde_json::from_slice(x).unwrap();
            let mut jy: Value = serde_json::from_slice(y).unwrap();
            strip_timing(&mut jx);
            strip_timing(&mut jy);
            if name == "results.json" {
                // The "in less time" claim is judged on wall-clock time.
                for j in [&mut jx, &mut jy] {
                    if let Some(Value::Array(c)) = j.get_mut("claims") {
                        c.retain(|c| c["id"] != "mdp-small");
                    }
                }
            }
            assert_eq!(jx, jy, "{name} differs");
        } else if name == "report.html" {
            // Holds wall-clock times; compared through results.json.
        } else {
            assert!(x == y, "{name} differs");
        }
    }
}

#[test]
fn train_writes_every_file_and_field() {
    let d = tmp();
    ok(d.path(), &["train", "--episodes", "300", "--out", "t"]);
    let t = d.path().join("t");
    for f in [
        "summary.json",
        "episodes.csv",
        "evaluations.csv",
        "trajectory.csv",
        "q_table.json",
        "config.toml",
        "learning_curve.png",
        "learning_curve.svg",
        "trajectory.png",
        "trajectory.svg",
    ] {
        assert!(t.join(f).is_file(), "{f} missing");
    }
    let s = json_file(&t.join("summary.json"));
    for k in [
        "scenario",
        "algo",
        "episodes",
        "seed",
        "steps_total",
        "steps_per_second",
        "final_avg_reward",
        "final_ratio",
        "trajectory",
        "trajectory_return",
        "reached_goal",
        "flight_time_s",
        "flight_energy_j",
        "best_expected_return",
        "optimality_gap",
    ] {
        assert!(!s[k].is_null(), "summary.json lacks {k}: {s}");
    }
    assert_eq!(s["scenario"], "grid");
    assert_eq!(s["algo"], "q-learning");
    assert_eq!(s["episodes"], 300);
    // The trajectory starts at A's cell centre (cell (0, 0) of 80 m cells, at 150 m).
    let tr = s["trajectory"].as_array().unwrap();
    assert_eq!(tr[0], serde_json::json!([40.0, 40.0, 150.0]));
    if s["reached_goal"] == true {
        assert_eq!(
            tr.last().unwrap(),
            &serde_json::json!([360.0, 360.0, 150.0])
        );
    }
    // Flight time = path length / 20 m/s; energy = P(20 m/s) * time.
    let len: f64 = tr
        .windows(2)
        .map(|w| {
            let (a, b) = (&w[0], &w[1]);
            (0..3)
                .map(|i| (a[i].as_f64().unwrap() - b[i].as_f64().unwrap()).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .sum();
    assert!((s["flight_time_s"].as_f64().unwrap() - len / 20.0).abs() < 1e-9);
    assert!(s["optimality_gap"].as_f64().unwrap() >= -1e-9);
    let csv = std::fs::read_to_string(t.join("episodes.csv")).unwrap();
    assert!(csv.starts_with("seed,episode,return,steps,avg_reward,q0,running_ar,ratio,"));
    assert_eq!(csv.lines().count(), 301);
    let q = json_file(&t.join("q_table.json"));
    assert_eq!(q["policy"]["q"]["num_states"], 25);
    assert_eq!(q["policy"]["q"]["num_actions"], 4);
    let png = std::fs::read(t.join("trajectory.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn dp_policy_is_optimal_on_the_updown_model() {
    // With gamma = 1 (every up/down policy ends after N - 1 steps) value iteration gives the
    // undiscounted optimum, which the finite-horizon DP computes independently.
    let d = tmp();
    ok(
        d.path(),
        &[
            "train",
            "--scenario",
            "updown",
            "--algo",
            "mdp",
            "--episodes",
            "50",
            "--set",
            "rl.gamma=1",
            "--out",
            "u",
        ],
    );
    let s = json_file(&d.path().join("u").join("summary.json"));
    assert!(s["optimality_gap"].as_f64().unwrap().abs() < 1e-9, "{s}");
    assert_eq!(s["optimum_kind"], "exact", "{s}");
    assert_eq!(
        s["trajectory"].as_array().unwrap().len(),
        9,
        "8 steps across the default 9 columns"
    );
}

#[test]
fn seeds_give_runs_and_bands_and_identical_bytes_whatever_the_threads() {
    let d = tmp();
    let run = |threads: &str, out: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_aru"))
            .args([
                "train",
                "--algo",
                "sarsa",
                "--episodes",
                "200",
                "--seeds",
                "3",
                "--out",
                out,
            ])
            .env("RAYON_NUM_THREADS", threads)
            .current_dir(d.path())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run("1", "a");
    run("2", "b");
    run("2", "c");
    assert_same_outputs(&d.path().join("a"), &d.path().join("b"));
    assert_same_outputs(&d.path().join("b"), &d.path().join("c"));
    let s = json_file(&d.path().join("a").join("summary.json"));
    assert_eq!(s["runs"].as_array().unwrap().len(), 3);
    assert!(s["across_runs"]["final_avg_reward"]["ci95"].is_number());
    let csv = std::fs::read_to_string(d.path().join("a").join("episodes.csv")).unwrap();
    for seed in ["1", "2", "3"] {
        assert_eq!(
            csv.lines()
                .filter(|l| l.split(',').next() == Some(seed))
                .count(),
            200
        );
    }
    // Another seed gives another run.
    ok(
        d.path(),
        &[
            "train",
            "--algo",
            "sarsa",
            "--episodes",
            "200",
            "--seed",
            "9",
            "--out",
            "e",
        ],
    );
    assert_ne!(
        std::fs::read(d.path().join("a/episodes.csv")).unwrap()[..2000],
        std::fs::read(d.path().join("e/episodes.csv")).unwrap()[..2000]
    );
}

#[test]
fn eval_flies_the_saved_policy_again() {
    let d = tmp();
    ok(
        d.path(),
        &[
            "train",
            "--algo",
            "q-learning",
            "--episodes",
            "400",
            "--out",
            "t",
        ],
    );
    let s = json_file(&d.path().join("t/summary.json"));
    let e: Value = serde_json::from_str(&ok(
        d.path(),
        &["eval", "--q", "t/q_table.json", "--episodes", "5"],
    ))
    .unwrap();
    for k in [
        "trajectory",
        "trajectory_return",
        "reached_goal",
        "flight_time_s",
        "flight_energy_j",
        "mean_return",
        "goal_fraction",
    ] {
        assert!(!e[k].is_null(), "{k}: {e}");
    }
    // The greedy path through cell centres is the same as the one recorded at training.
    assert_eq!(e["trajectory"], s["trajectory"]);
    assert_eq!(e["reached_goal"], s["reached_goal"]);
    assert_eq!(e["flight_time_s"], s["flight_time_s"]);
}

/// An action per cell `(ix, iy)`.
type CellPolicy = Box<dyn Fn(usize, usize) -> usize>;

/// Writes a Q table that picks `action(ix, iy)` on an n x n grid (one for the chosen action,
/// zero for the others) over the saved one.
fn hand_written(dir: &Path, n: usize, action: &dyn Fn(usize, usize) -> usize) {
    let path = dir.join("t/q_table.json");
    let mut q = json_file(&path);
    let (ns, na) = (n * n, 4usize);
    let mut values = vec![0.0f64; ns * na];
    for s in 0..ns {
        values[s * na + action(s % n, s / n)] = 1.0;
    }
    q["policy"]["q"]["values"] = serde_json::json!(values);
    std::fs::write(&path, serde_json::to_string(&q).unwrap()).unwrap();
}

#[test]
fn no_hand_written_policy_flown_with_eval_beats_the_reported_optimum() {
    // Adversarial policies, written by hand and flown by `aru eval` in the environment the
    // learners train in: the boustrophedon sweep (it beat the old "optimum" by 9 under the
    // paper's rule), the shortest path east then north, and a scrambled table. None may earn
    // more than the optimum `aru train` reports, beyond the flights' confidence interval, and
    // each one's exact expected return is at most the optimum.
    // Under the markov default (5 x 5) and under the paper's rule on 4 x 4, where the optimum
    // is the exact programme over (cell, visited set).
    for (n, kind, extra) in [
        (5usize, "exact", vec![]),
        (
            4,
            "exact",
            vec![
                "--set",
                "grid.reward_rule=paper",
                "--set",
                "grid.cells_x=4",
                "--set",
                "grid.cells_y=4",
            ],
        ),
    ] {
        let d = tmp();
        let mut args = vec!["train", "--episodes", "50", "--out", "t"];
        args.extend(extra);
        ok(d.path(), &args);
        let best = json_file(&d.path().join("t/summary.json"))["best_expected_return"]
            .as_f64()
            .unwrap();
        let (north, east, west) = (0usize, 2usize, 3usize);
        let last = n - 1;
        let policies: Vec<(&str, CellPolicy)> = vec![
            (
                "boustrophedon",
                Box::new(move |x, y| {
                    if y % 2 == 0 {
                        if x == last { north } else { east }
                    } else if x == 0 {
                        north
                    } else {
                        west
                    }
                }),
            ),
            (
                "east then north",
                Box::new(move |x, _| if x < last { east } else { north }),
            ),
            ("scrambled", Box::new(|x, y| (x * 7 + y * 3) % 4)),
        ];
        for (name, p) in policies {
            hand_written(d.path(), n, p.as_ref());
            let e: Value = serde_json::from_str(&ok(
                d.path(),
                &["eval", "--q", "t/q_table.json", "--episodes", "2000"],
            ))
            .unwrap();
            assert_eq!(e["optimum_kind"], kind);
            assert_eq!(e["best_expected_return"].as_f64().unwrap(), best);
            let mean = e["mean_return"].as_f64().unwrap();
            let ci = e["mean_return_ci95"].as_f64().unwrap();
            let exact = e["policy_expected_return"].as_f64().unwrap();
            assert!(
                exact <= best + 1e-9,
                "{n}, {name}: exact {exact} > optimum {best}"
            );
            assert!(
                mean <= best + ci,
                "{n}, {name}: flown {mean} ± {ci} > optimum {best}"
            );
            // The flights agree with the exact return (4 standard errors ~ 2 half-widths).
            assert!(
                (mean - exact).abs() <= 2.0 * ci + 1e-9,
                "{n}, {name}: {mean} ± {ci} vs {exact}"
            );
        }
    }
}

#[test]
fn the_tuned_configuration_reaches_the_exact_optimum_and_says_when() {
    // configs/tuned.toml as a user passes it, on a grid size it does not mention.
    let d = tmp();
    let tuned = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/tuned.toml");
    let tuned = tuned.to_str().unwrap();
    ok(
        d.path(),
        &[
            "--config",
            tuned,
            "--set",
            "grid.cells_x=10",
            "--set",
            "grid.cells_y=10",
            "train",
            "--out",
            "t",
        ],
    );
    let s = json_file(&d.path().join("t/summary.json"));
    assert_eq!(s["episodes"], 10000);
    assert_eq!(s["optimum_kind"], "exact");
    let best = s["best_expected_return"].as_f64().unwrap();
    let run = &s["runs"][0];
    let gap = run["optimality_gap"].as_f64().unwrap();
    assert!(gap <= 0.01 * best.abs(), "gap {gap} against {best}");
    // Converged at a checkpoint, and the evaluations file holds every checkpoint.
    let conv = run["convergence_episode"].as_u64().unwrap();
    assert!(conv.is_multiple_of(100) && conv <= 10000, "{conv}");
    let evals = std::fs::read_to_string(d.path().join("t/evaluations.csv")).unwrap();
    assert_eq!(evals.lines().count(), 1 + 100);
}

#[test]
fn eval_refuses_bad_input() {
    let d = tmp();
    let e = fails(d.path(), &["eval", "--q", "nope.json"]);
    assert!(e.contains("--q nope.json") && e.contains("hint:"), "{e}");
    std::fs::write(d.path().join("bad.json"), "{\"q\": 3}").unwrap();
    let e = fails(d.path(), &["eval", "--q", "bad.json"]);
    assert!(e.contains("older aru"), "{e}");
    std::fs::write(d.path().join("bad.json"), "[1, 2]").unwrap();
    let e = fails(d.path(), &["eval", "--q", "bad.json"]);
    assert!(e.contains("not a policy file"), "{e}");
    std::fs::write(d.path().join("v9.json"), "{\"format_version\": 9}").unwrap();
    let e = fails(d.path(), &["eval", "--q", "v9.json"]);
    assert!(e.contains("format version 9 is not supported"), "{e}");
    ok(d.path(), &["train", "--episodes", "20", "--out", "t"]);
    let e = fails(
        d.path(),
        &["eval", "--q", "t/q_table.json", "--set", "grid.cells_x=6"],
    );
    assert!(e.contains("30 states x 4 actions"), "{e}");
    let e = fails(
        d.path(),
        &["--config", "x.toml", "eval", "--q", "t/q_table.json"],
    );
    assert!(e.contains("--config"), "{e}");
    std::fs::remove_file(d.path().join("t/config.toml")).unwrap();
    let e = fails(d.path(), &["eval", "--q", "t/q_table.json"]);
    assert!(e.contains("config.toml is missing"), "{e}");
}

#[test]
fn train_refuses_bad_flags_and_configs_without_writing() {
    let d = tmp();
    let p = d.path();
    let cases: &[(&[&str], &str)] = &[
        (&["train", "--algo", "ppo", "--out", "x"], "--algo ppo"),
        (
            &["train", "--scenario", "maze", "--out", "x"],
            "--scenario maze",
        ),
        (&["train", "--episodes", "0", "--out", "x"], "--episodes 0"),
        (&["train", "--seeds", "0", "--out", "x"], "--seeds 0"),
        (
            &["train", "--set", "grid.start=[9,9]", "--out", "x"],
            "grid.start",
        ),
        (&["train", "--set", "rl.alpha=2", "--out", "x"], "rl.alpha"),
        (
            &["train", "--set", "rl.epsilon_schedule=cosine", "--out", "x"],
            "rl.epsilon_schedule",
        ),
        (
            &["train", "--set", "grid.cells_x=1", "--out", "x"],
            "grid.cells_x",
        ),
        (
            &["train", "--set", "grid.goal=[0,0]", "--out", "x"],
            "grid.goal",
        ),
        (
            &[
                "train",
                "--set",
                "grid.altitude_levels_m=[150.0]",
                "--out",
                "x",
            ],
            "grid.altitude_levels_m",
        ),
        (
            &["train", "--set", "updown.p_slip=1.5", "--out", "x"],
            "updown.p_slip",
        ),
        (
            &["train", "--set", "grid.reward=tanh", "--out", "x"],
            "grid.reward",
        ),
        (
            &["train", "--set", "grid.normalisation=l2", "--out", "x"],
            "grid.normalisation",
        ),
    ];
    for (args, want) in cases {
        let e = fails(p, args);
        assert!(e.contains(want), "{args:?}: {e}");
    }
    assert!(!p.join("x").exists());
}

#[test]
fn three_d_grid_trains() {
    let d = tmp();
    ok(
        d.path(),
        &[
            "train",
            "--episodes",
            "100",
            "--set",
            "grid.altitude_levels_m=[100.0,150.0,200.0]",
            "--out",
            "t",
        ],
    );
    let q = json_file(&d.path().join("t/q_table.json"));
    assert_eq!(q["policy"]["q"]["num_states"], 75);
    assert_eq!(q["policy"]["q"]["num_actions"], 6);
}

#[test]
fn reproduce_quick_writes_the_report_and_every_number() {
    let d = tmp();
    ok(d.path(), &["reproduce", "--quick", "--out", "r"]);
    let r = d.path().join("r");
    for f in [
        "fig5_sigmoid",
        "fig5_inverse-sigmoid",
        "fig5_greedy_sigmoid",
        "fig5_greedy_inverse-sigmoid",
        "fig6_ratio",
        "fig6_ratio_consistent",
        "fig6_q0_ar_q-learning",
        "fig6_q0_ar_sarsa",
        "fig6_q0_ar_mdp",
        "fig7_trajectory",
        "objective_map",
        "size_tuned_gap",
        "size_tuned_curves",
        "size_tuned_relative_gap",
        "size_table_i_gap",
        "radio_optimal",
        "radio_shortest",
        "energy_link_front",
    ] {
        for ext in ["png", "svg"] {
            let p = r.join(format!("{f}.{ext}"));
            assert!(
                p.is_file() && std::fs::metadata(&p).unwrap().len() > 1000,
                "{}",
                p.display()
            );
        }
    }
    let res = json_file(&r.join("results.json"));
    for k in [
        "table_i",
        "tuned",
        "parts",
        "gamma_selection",
        "gamma_and_optimum",
        "targets",
        "radio",
        "pareto",
        "nonconvexity",
        "claims",
        "timing",
    ] {
        assert!(!res[k].is_null(), "results.json lacks {k}");
    }
    let part = |name: &str| {
        res["parts"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == name)
            .unwrap_or_else(|| panic!("no part {name}"))
            .clone()
    };
    let labels: Vec<String> = part("size-tuned")["variants"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["label"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(labels, vec!["5 x 5", "10 x 10"]);
    assert_eq!(res["gamma_selection"]["rows"].as_array().unwrap().len(), 7);
    // Every optimum is exact or labelled a lower bound; the paper rule is exact on 4 x 4 and
    // a lower bound on 5 x 5.
    for p in res["parts"].as_array().unwrap() {
        for v in p["variants"].as_array().unwrap() {
            let k = v["optimum_kind"].as_str().unwrap();
            assert!(["exact", "lower-bound"].contains(&k), "{}: {k}", v["label"]);
            if v["reward_rule"] == "markov" {
                assert_eq!(k, "exact", "{}", v["label"]);
            }
        }
    }
    let pr = part("paper-rule");
    assert_eq!(pr["variants"][0]["optimum_kind"], "exact");
    // --quick runs the paper rule on 3 x 3 and 4 x 4 (5 x 5 is exact too, in 10 s).
    assert_eq!(pr["variants"][1]["optimum_kind"], "exact");
    let lit = &part("literal")["variants"][0]["metric_spread"];
    assert_eq!(
        lit["reward_span"], 0.0,
        "sigmoid of dB path loss is 1.0 everywhere"
    );
    assert_eq!(res["nonconvexity"]["nonconvex"], true);
    // The radio decides: same length, different cells, higher return.
    let radio = &res["radio"];
    assert_eq!(radio["optimal"]["steps"], radio["shortest"]["steps"]);
    assert!(radio["cells_differing"].as_u64().unwrap() > 0);
    assert!(
        radio["optimal"]["expected_return"].as_f64().unwrap()
            > radio["shortest"]["expected_return"].as_f64().unwrap()
    );
    // Every point of the energy-link front lands; a lower weight never flies less.
    let pareto = res["pareto"].as_array().unwrap();
    assert!(pareto.iter().all(|p| p["path"]["reached_goal"] == true));
    for w in pareto.windows(2) {
        assert!(w[0]["path"]["steps"].as_u64() >= w[1]["path"]["steps"].as_u64());
    }
    let html = std::fs::read_to_string(r.join("report.html")).unwrap();
    assert!(html.contains("<svg") && html.contains("data:image/png;base64,"));
    // The section on several UAVs: its numbers and figures beside the report's.
    assert!(html.contains("Several UAVs: two UAVs on the two-site scene"));
    for f in [
        "twosites.json",
        "trajectories_optimum.png",
        "greedy_curves.svg",
    ] {
        assert!(r.join("multi").join(f).is_file(), "multi/{f}");
    }
    for c in res["claims"].as_array().unwrap() {
        assert!(
            ["held", "did not hold", "not testable here"].contains(&c["verdict"].as_str().unwrap())
        );
        assert!(
            !c["rule"].as_str().unwrap().is_empty(),
            "{} has no rule",
            c["id"]
        );
        let text = aru_report::escape_html(c["claim"].as_str().unwrap());
        assert!(html.contains(&text), "report lacks claim {text}");
    }
    let cleaned = html
        .replace("http://www.w3.org/2000/svg", "")
        .replace("http://www.w3.org/1999/xlink", "");
    assert!(
        !cleaned.contains("http://") && !cleaned.contains("https://"),
        "the report must open offline"
    );
    // Same seed, same results (timing aside), whatever the thread count.
    let o = Command::new(env!("CARGO_BIN_EXE_aru"))
        .args(["reproduce", "--quick", "--out", "r1"])
        .env("RAYON_NUM_THREADS", "1")
        .current_dir(d.path())
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_same_outputs(&r, &d.path().join("r1"));
}
