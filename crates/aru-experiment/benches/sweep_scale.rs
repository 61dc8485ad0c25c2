//! `aru sweep`'s machinery and the scale of the solvers (BENCHMARKS.md "Sweeps"):
//!
//! * criterion: expanding a 100,000-run spec (parse, resolve, hash, ids, sort), the table of
//!   100,000 records (JSON parse of each record, then the CSV), one record's serialisation;
//! * then one timed call per size (not criterion: the largest take seconds) of value iteration
//!   and Q-learning on the textbook gridworld (`aru_rl::gallery::gridworld`, 4 actions, -1 per
//!   step) from 5 x 5 = 25 to 1000 x 1000 = 10^6 states: time, sweeps or steps, the model's
//!   and the table's bytes and the process's peak resident memory.
//!
//! `cargo bench --profile release -p aru-experiment --bench sweep_scale` (reuses the release
//! build); `-- --scale-only` skips the criterion part, `-- --max-side N` stops at N x N.
use aru_experiment::summary::RunSummary;
use aru_experiment::sweep::{RunRecord, expand, merge_csv, parse_spec};
use aru_rl::dp::{DpOptions, value_iteration};
use aru_rl::gallery::gridworld;
use aru_rl::learn::learn;
use aru_rl::{Algorithm, LearnConfig, Schedule};
use aru_uav::scenario::OptimumKind;
use criterion::Criterion;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::ops::ControlFlow;
use std::time::Instant;
use toml::Value;

/// 10 x 10 x 10 x 10 points x 10 seeds = 100,000 runs.
const SPEC_100K: &str = "seeds = 10\n\
[[axis]]\nkey = \"rl.gamma\"\nvalues = [0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95]\n\
[[axis]]\nkey = \"rl.alpha\"\nvalues = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]\n\
[[axis]]\nkey = \"rl.epsilon\"\nvalues = [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5]\n\
[[axis]]\nkeys = [\"grid.cells_x\", \"grid.cells_y\"]\nvalues = [[3, 3], [4, 4], [5, 5], [6, 6], [7, 7], [8, 8], [9, 9], [10, 10], [11, 11], [12, 12]]\n";

fn record(i: usize) -> RunRecord {
    RunRecord {
        format: aru_experiment::sweep::FORMAT,
        spec_hash: "0123456789abcdef".into(),
        run_id: format!(
            "{:016x}-s{:04}",
            (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
            i % 10
        ),
        values: vec![
            Value::Float(0.8),
            Value::Float(0.5),
            Value::Float(0.3),
            Value::Integer(5),
            Value::Integer(5),
        ],
        seed_index: i % 10,
        method: "q-learning".into(),
        scenario: "grid".into(),
        states: 25,
        summary: RunSummary {
            seed: 1 + (i % 10) as u64,
            steps_total: 4563,
            wall_time_s: 0.001239018,
            final_avg_reward: 0.31,
            final_return: -4.2,
            final_ratio: 0.4,
            trajectory_return: -3.5658749211090583 - i as f64 * 1e-6,
            trajectory_steps: 8,
            reached_goal: true,
            flight_length_m: 640.0,
            flight_time_s: 32.0,
            flight_energy_j: 5705.608533990318,
            policy_expected_return: -3.19985444141237,
            optimality_gap: 0.027681252276607005,
            final_ratio_consistent: 0.05,
            policy_time_s: 0.001238195,
            convergence_episode: Some(300),
            final_greedy_mean_return: Some(-3.2),
            optimum: -3.172173189135763,
            optimum_kind: OptimumKind::Exact,
            relative_gap: 0.008726273953582142,
            shortest_steps: 8,
            first_ratio_le_delta: None,
            first_ratio_consistent_le_delta: Some(22),
            avg_reward_std: 0.02850584234359,
            greedy_std_over_evaluations: 0.01,
            episodes_recorded: 300,
            objective_gamma: 1.0,
            discounted_optimum: None,
            policy_discounted_return: None,
            objective_gap: Some(0.027681252276607005),
            objective_relative_gap: Some(0.008726273953582142),
        },
    }
}

fn criterion_part() {
    let mut c = Criterion::default().sample_size(10).configure_from_args();
    let mut g = c.benchmark_group("sweep");
    g.bench_function("expand_100k_runs", |b| {
        b.iter(|| {
            let s = parse_spec("bench.toml", SPEC_100K).expect("spec");
            let ex = expand(&s, s.base_builder(None)).expect("expand");
            assert_eq!(ex.runs.len(), 100_000);
            ex
        })
    });
    let jsons: Vec<String> = (0..100_000)
        .map(|i| serde_json::to_string_pretty(&record(i)).expect("json"))
        .collect();
    let cols: Vec<String> = [
        "rl.gamma",
        "rl.alpha",
        "rl.epsilon",
        "grid.cells_x",
        "grid.cells_y",
    ]
    .map(String::from)
    .to_vec();
    g.bench_function("parse_and_merge_100k_records", |b| {
        b.iter(|| {
            let recs: Vec<RunRecord> = jsons
                .iter()
                .map(|j| serde_json::from_str(j).expect("record"))
                .collect();
            merge_csv(&cols, &recs, true)
        })
    });
    let one = record(7);
    g.bench_function("serialise_one_record", |b| {
        b.iter(|| serde_json::to_string_pretty(&one).expect("json"))
    });
    g.finish();
}

/// Peak resident memory of this process so far, MiB (VmHWM).
fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|k| k.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kib| kib / 1024.0)
}

fn scale_part(max_side: usize, vi99_max_side: usize) {
    println!(
        "\nside  states     model_MiB  vi99_s    vi99_sweeps  vi_s      vi_sweeps  vi_start_value  ql_steps   ql_s      ql_Msteps_per_s  qtable_MiB  peak_rss_MiB"
    );
    for side in [5usize, 10, 32, 100, 316, 1000] {
        if side > max_side {
            break;
        }
        let mdp = gridworld(side, side).expect("gridworld");
        let n = mdp.num_states();
        let model_mib = mdp.memory_bytes() as f64 / (1024.0 * 1024.0);
        // Value iteration, gamma = 1 (a proper shortest-path problem: V*(0) = -(2 side - 2)).
        let t = Instant::now();
        let sol = value_iteration(&mdp, &DpOptions::new(1.0)).expect("value iteration");
        let vi_s = t.elapsed().as_secs_f64();
        assert!((sol.values[0] + (2 * side - 2) as f64).abs() < 1e-6);
        // gamma = 0.99: plain symmetric Gauss-Seidel sweeps from V = 0 (no shortest-path
        // start), up to 1000 x 1000 only when asked (--vi99-max-side, default 316).
        let (vi99_s, vi99_sweeps) = if side <= vi99_max_side {
            let t = Instant::now();
            let s99 = value_iteration(&mdp, &DpOptions::new(0.99)).expect("value iteration");
            (t.elapsed().as_secs_f64(), s99.sweeps)
        } else {
            (f64::NAN, 0)
        };
        // Q-learning with a fixed budget: 20 episodes of at most 4 N^2 steps... capped at
        // 2e6 steps per episode, epsilon 0.3, alpha 0.5, gamma 0.99.
        let cfg = LearnConfig {
            gamma: 0.99,
            alpha: Schedule::constant(0.5),
            epsilon: Schedule::constant(0.3),
            max_steps: (4 * side * side).min(2_000_000),
            ..LearnConfig::new(Algorithm::QLearning, 20)
        };
        let mut env = mdp.clone();
        let t = Instant::now();
        let out = learn(
            &mut env,
            &cfg,
            &mut Xoshiro256PlusPlus::seed_from_u64(1),
            |_| ControlFlow::Continue(()),
        )
        .expect("learn");
        let ql_s = t.elapsed().as_secs_f64();
        let q_mib = (n * 4 * 8) as f64 / (1024.0 * 1024.0);
        println!(
            "{side:<5} {n:<10} {model_mib:<10.2} {vi99_s:<9.4} {vi99_sweeps:<12} {vi_s:<9.4} {:<10} {:<15.1} {:<10} {ql_s:<9.4} {:<16.1} {q_mib:<11.2} {:.1}",
            sol.sweeps,
            sol.values[0],
            out.steps_total,
            out.steps_total as f64 / ql_s / 1e6,
            peak_rss_mib()
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scale_only = args.iter().any(|a| a == "--scale-only");
    let max_side = args
        .iter()
        .position(|a| a == "--max-side")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let vi99_max_side = args
        .iter()
        .position(|a| a == "--vi99-max-side")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(316);
    if !scale_only {
        criterion_part();
    }
    scale_part(max_side, vi99_max_side);
}
