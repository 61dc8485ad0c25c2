//! The full learning loop on the paper's scenario: Q-learning (and SARSA) on the 10 x 10
//! gridworld with the `access-pl` metric recomputed at every step (target: >= 15 M steps/s on
//! one core), built from the embedded default configuration exactly as `aru train` builds it.
use aru_config::load;
use aru_experiment::{Setup, World};
use aru_rl::learn::learn;
use aru_rl::{Algorithm, LearnConfig};
use aru_uav::scenario::ScenarioKind;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::ops::ControlFlow;

fn bench(c: &mut Criterion) {
    let valid = load(&[], &["grid.cells_x=10".into(), "grid.cells_y=10".into()]).expect("config");
    let s = Setup::new(&valid, ScenarioKind::Grid, 200).expect("setup");
    let mut g = c.benchmark_group("learn_grid_10x10_access_pl");
    g.sample_size(20);
    for algorithm in [Algorithm::QLearning, Algorithm::Sarsa] {
        let cfg = LearnConfig {
            algorithm,
            ..s.learn
        };
        // Steps of one 200-episode run with this seed (the same every iteration).
        let mut world: World = s.world.clone();
        let steps = learn(
            &mut world,
            &cfg,
            &mut Xoshiro256PlusPlus::seed_from_u64(1),
            |_| ControlFlow::Continue(()),
        )
        .expect("learn")
        .steps_total;
        g.throughput(Throughput::Elements(steps));
        g.bench_function(format!("{}_200_episodes", algorithm.name()), |b| {
            b.iter(|| {
                let mut world = s.world.clone();
                learn(
                    &mut world,
                    &cfg,
                    &mut Xoshiro256PlusPlus::seed_from_u64(1),
                    |_| ControlFlow::Continue(()),
                )
                .expect("learn")
                .steps_total
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
