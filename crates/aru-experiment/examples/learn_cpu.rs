//! On-CPU time of the headline learning workload (Q-learning and SARSA, 200 episodes on the
//! 10 x 10 default gridworld, `access-pl` every step), built exactly as `aru train` builds it.
//! For a loaded machine, where criterion's wall-clock figures include time spent waiting for a
//! core: on-CPU time is this thread's `/proc/thread-self/schedstat` (Linux), summed over many
//! repetitions. Run: `cargo run --release -p aru-experiment --example learn_cpu`

use aru_config::load;
use aru_experiment::Setup;
use aru_experiment::rng::{Stream, stream_rng};
use aru_rl::Algorithm;
use aru_rl::learn::{LearnConfig, learn};
use aru_uav::scenario::ScenarioKind;
use std::ops::ControlFlow;

fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|x| x.parse().ok()))
        .unwrap_or(0)
}

fn main() {
    let valid = load(&[], &["grid.cells_x=10".into(), "grid.cells_y=10".into()]).expect("config");
    let s = Setup::new(&valid, ScenarioKind::Grid, 200).expect("setup");
    let reps = 40;
    for algorithm in [Algorithm::QLearning, Algorithm::Sarsa] {
        let cfg = LearnConfig {
            algorithm,
            ..s.learn
        };
        let c0 = cpu_ns();
        let mut steps = 0;
        for _ in 0..reps {
            let mut world = s.world.clone();
            steps += learn(
                &mut world,
                &cfg,
                &mut stream_rng(1, Stream::Learning),
                |_| ControlFlow::Continue(()),
            )
            .expect("learn")
            .steps_total;
        }
        let cpu = (cpu_ns() - c0) as f64 * 1e-9;
        println!(
            "{}: {steps} steps, {:.1} M steps per on-CPU second",
            algorithm.name(),
            steps as f64 / cpu / 1e6
        );
    }
}
