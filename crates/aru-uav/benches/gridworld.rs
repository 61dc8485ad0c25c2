//! Gridworld step throughput: the 10 x 10 gridworld with the `access-pl` metric recomputed at
//! every step, driven by a uniformly random policy from a seeded Xoshiro256PlusPlus, and the
//! parts of a step's cost (the RNG draws, the metric alone).

#[path = "../tests/support/mod.rs"]
mod support;

use aru_radio::{A2gModel, Environment, LosModel};
use aru_rl::Env;
use aru_uav::grid::{GridParams, GridWorld};
use aru_uav::layout::LayoutSpec;
use aru_uav::scene::{Metric, Scene, SceneSpec};
use aru_uav::updown::UpDown;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::hint::black_box;
use std::time::Duration;

const STEPS: u64 = 10_000;

fn scene() -> Scene {
    let m = A2gModel::new(Environment::TABLE_I, 6e9, LosModel::Corrected);
    Scene::new(
        &SceneSpec {
            layout: LayoutSpec {
                x_m: 400.0,
                y_m: 400.0,
                subregion_x_m: 80.0,
                subregion_y_m: 80.0,
                cluster_offset_m: 30.0,
                node_height_m: 1.5,
                towers_xy_m: vec![[0.0, 400.0]],
                tower_height_m: 25.0,
            },
            access: m,
            access_by_subregion: vec![],
            fronthaul: m,
            bandwidth_hz: 10e6,
            noise_figure_db: 7.0,
            node_tx_power_dbm: 20.0,
            uav_tx_power_dbm: 30.0,
            tower_antennas: 100,
            access_interference: aru_uav::scene::AccessInterference::CoChannel,
            objective: aru_uav::scene::ObjectiveForm::Min,
        },
        &mut Xoshiro256PlusPlus::seed_from_u64(1),
    )
}

/// CPU time of the calling thread: on a machine shared with other jobs, wall time counts the
/// time the thread waits for a core; this does not.
fn thread_cpu_time() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_THREAD_CPUTIME_ID is always supported
    // on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

/// `STEPS` steps of a random policy, resetting at the end of each episode.
fn run<E: Env>(env: &mut E, rng: &mut Xoshiro256PlusPlus) -> f64 {
    let na = env.num_actions();
    let mut total = 0.0;
    env.reset(rng);
    for _ in 0..STEPS {
        let a = rng.random_range(0..na);
        let st = env.step(black_box(a), rng);
        total += st.reward;
        if st.terminated || st.truncated {
            env.reset(rng);
        }
    }
    total
}

fn bench(c: &mut Criterion) {
    let sc = scene();
    let mut g = c.benchmark_group("gridworld_step");
    g.throughput(Throughput::Elements(STEPS));
    // `_exact`: the path-loss table off (the exact formula per step).
    for (name, metric, n, path_loss_table) in [
        ("10x10_access_pl", Metric::AccessPl, 10, true),
        ("10x10_access_pl_exact", Metric::AccessPl, 10, false),
        ("5x5_access_pl", Metric::AccessPl, 5, true),
        ("100x100_access_pl", Metric::AccessPl, 100, true),
        ("10x10_fronthaul_pl", Metric::FronthaulPl, 10, true),
        ("10x10_sinr", Metric::Sinr, 10, true),
    ] {
        let spec = support::grid_spec_of(
            &GridParams {
                cells_x: n,
                cells_y: n,
                goal: [-1, -1],
                metric,
                quadrature: 2,
                path_loss_table,
                ..support::grid_params()
            },
            150.0,
        );
        let mut w = GridWorld::new(&sc, &spec).expect("a valid spec");
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
        g.bench_function(name, |b| b.iter(|| black_box(run(&mut w, &mut rng))));
    }
    let mut u = UpDown::new(&sc, &support::updown_spec(150.0)).expect("a valid spec");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    g.bench_function("updown_5x5_access_pl", |b| {
        b.iter(|| black_box(run(&mut u, &mut rng)))
    });
    g.finish();

    // The headline case again, timed in thread CPU time (robust to other jobs on the machine).
    let mut g = c.benchmark_group("gridworld_step_cpu_time");
    g.throughput(Throughput::Elements(STEPS));
    for (name, path_loss_table) in [("10x10_access_pl", true), ("10x10_access_pl_exact", false)] {
        let spec = support::grid_spec_of(
            &GridParams {
                cells_x: 10,
                cells_y: 10,
                goal: [-1, -1],
                metric: Metric::AccessPl,
                quadrature: 2,
                path_loss_table,
                ..support::grid_params()
            },
            150.0,
        );
        let mut w = GridWorld::new(&sc, &spec).expect("a valid spec");
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
        g.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let t0 = thread_cpu_time();
                for _ in 0..iters {
                    black_box(run(&mut w, &mut rng));
                }
                thread_cpu_time() - t0
            })
        });
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    g.bench_function("access_pl_db", |b| {
        b.iter_custom(|iters| {
            let t0 = thread_cpu_time();
            for _ in 0..iters {
                let mut s = 0.0;
                for _ in 0..STEPS {
                    let u: f64 = rng.random();
                    let v: f64 = rng.random();
                    s += sc.access_pl_db(black_box([20.0 + 360.0 * u, 20.0 + 360.0 * v, 150.0]));
                }
                black_box(s);
            }
            thread_cpu_time() - t0
        })
    });
    g.finish();

    // The parts: the random action and two position draws alone, and the metric alone.
    let mut g = c.benchmark_group("gridworld_parts");
    g.throughput(Throughput::Elements(STEPS));
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    g.bench_function("rng_action_and_position", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for _ in 0..STEPS {
                let a: usize = rng.random_range(0..4);
                let u: f64 = rng.random();
                let v: f64 = rng.random();
                s += a as f64 + u + v;
            }
            black_box(s)
        })
    });
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    g.bench_function("access_pl_db", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for _ in 0..STEPS {
                let u: f64 = rng.random();
                let v: f64 = rng.random();
                s += sc.access_pl_db(black_box([20.0 + 360.0 * u, 20.0 + 360.0 * v, 150.0]));
            }
            black_box(s)
        })
    });
    // The libm calls inside `access_pl_db`, on arguments of the 10 x 10 grid's range.
    let args: Vec<[f64; 2]> = {
        let mut r = Xoshiro256PlusPlus::seed_from_u64(1);
        (0..STEPS)
            .map(|_| [148.5, 1.0 + 40.0 * r.random::<f64>()])
            .collect()
    };
    g.bench_function("atan2_to_degrees", |b| {
        b.iter(|| {
            black_box(
                args.iter()
                    .map(|a| black_box(a[0]).atan2(a[1]).to_degrees())
                    .sum::<f64>(),
            )
        })
    });
    g.bench_function("exp", |b| {
        b.iter(|| {
            black_box(
                args.iter()
                    .map(|a| (-0.15 * black_box(a[1])).exp())
                    .sum::<f64>(),
            )
        })
    });
    g.bench_function("log10", |b| {
        b.iter(|| {
            black_box(
                args.iter()
                    .map(|a| (black_box(a[1]) * a[0]).log10())
                    .sum::<f64>(),
            )
        })
    });
    g.bench_function("sqrt", |b| {
        b.iter(|| {
            black_box(
                args.iter()
                    .map(|a| (black_box(a[1]) * a[0]).sqrt())
                    .sum::<f64>(),
            )
        })
    });
    g.bench_function("floor_div", |b| {
        b.iter(|| {
            black_box(
                args.iter()
                    .map(|a| (black_box(a[1]) * 7.3 / 80.0).floor())
                    .sum::<f64>(),
            )
        })
    });
    // A what-if for `Scene::access_pl_db` (not the project's code): the excess loss depends on
    // the position only through the horizontal distance l at a fixed height difference, so a
    // 4096-point table over l (linear interpolation, max error ~1.3e-6 dB at 148.5 m over
    // [0, 600] m) replaces atan2, the degree conversion and exp.
    let model = *sc.access_model(0);
    let dh: f64 = 150.0 - 1.5;
    let l_max = 600.0;
    let n = 4096;
    let table: Vec<f64> = (0..=n)
        .map(|i| {
            let l = l_max * i as f64 / n as f64;
            let theta = dh.atan2(l).to_degrees();
            model.env.excess_db(model.env.p_los(theta, model.los))
        })
        .collect();
    let fspl_1m = aru_radio::propagation::fspl_db(1.0, model.fc_hz);
    let per_m = n as f64 / l_max;
    let tabulated = |uav: [f64; 3]| {
        let s = sc.layout.subregion_at(uav[0], uav[1]);
        let c = sc.layout.clusters_m[s];
        let (dx, dy) = (uav[0] - c[0], uav[1] - c[1]);
        let l2 = dx * dx + dy * dy;
        let t = l2.sqrt() * per_m;
        let i = (t as usize).min(n - 1);
        let f = t - i as f64;
        let excess = table[i] + f * (table[i + 1] - table[i]);
        fspl_1m + 10.0 * (l2 + dh * dh).log10() + excess
    };
    let mut worst = 0.0f64;
    let mut r = Xoshiro256PlusPlus::seed_from_u64(3);
    for _ in 0..100_000 {
        let p = [400.0 * r.random::<f64>(), 400.0 * r.random::<f64>(), 150.0];
        worst = worst.max((tabulated(p) - sc.access_pl_db(p)).abs());
    }
    assert!(worst < 1e-5, "tabulated access path loss off by {worst} dB");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    g.bench_function("access_pl_tabulated_what_if", |b| {
        b.iter_custom(|iters| {
            let t0 = thread_cpu_time();
            for _ in 0..iters {
                let mut s = 0.0;
                for _ in 0..STEPS {
                    let u: f64 = rng.random();
                    let v: f64 = rng.random();
                    s += tabulated(black_box([20.0 + 360.0 * u, 20.0 + 360.0 * v, 150.0]));
                }
                black_box(s);
            }
            thread_cpu_time() - t0
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
