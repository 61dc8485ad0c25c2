//! Benchmarks of the MIMO link: 2 x 100 capacity evaluations (channel generation included),
//! parallel Monte Carlo, MLP training (with the `mlp` feature), and the fronthaul rate map
//! (build and query).

use aru_mimo::CMatrix;
use aru_mimo::capacity::{
    CapacitySpec, chunk_rng, gram_into, log2_det_i_plus, monte_carlo_capacity,
};
use aru_mimo::channel::{ChannelModel, rayleigh_into};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

fn capacity_2x100(c: &mut Criterion) {
    let mut g = c.benchmark_group("capacity");
    g.throughput(Throughput::Elements(1));
    g.bench_function("rayleigh_2x100_draw_and_logdet", |b| {
        let mut rng = chunk_rng(1, 0);
        let mut h = CMatrix::zeros(2, 100);
        let mut gram = CMatrix::zeros(2, 2);
        let mut work = CMatrix::zeros(2, 2);
        b.iter(|| {
            rayleigh_into(&mut h, &mut rng);
            gram_into(&h, &mut gram);
            black_box(log2_det_i_plus(&gram, black_box(5.0), &mut work))
        })
    });
    g.finish();
    let mut g = c.benchmark_group("monte_carlo");
    let trials = 100_000;
    g.throughput(Throughput::Elements(trials as u64));
    g.sample_size(10);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let spec = CapacitySpec {
            nt: 2,
            nr: 100,
            snr_db: vec![10.0],
            trials,
            outage: None,
            water_filling: false,
            channel: ChannelModel::Rayleigh,
        };
        g.bench_function(
            format!("rayleigh_2x100_100k_trials_{threads}_threads"),
            |b| b.iter(|| pool.install(|| black_box(monte_carlo_capacity(&spec, 1).unwrap()))),
        );
    }
    g.finish();
}

#[cfg(feature = "mlp")]
fn mlp_training(c: &mut Criterion) {
    use aru_mimo::receiver::{Mlp, MlpSpec, ReceiverKind, linear_weights, to_features};
    use aru_mimo::relay::{Nonlinearity, RelaySpec, simulate_frame};
    // One frame of the 2 x 2 x 100 relay at beta = -0.1, 30 dB, 512 pilots: the MLP of the
    // default configuration (hidden 32, 32; 60 epochs; batch 64; Adam 3e-3).
    let spec = RelaySpec {
        nt: 2,
        nu: 2,
        ncu: 100,
        uplink: ChannelModel::Rayleigh,
        fronthaul: ChannelModel::Rayleigh,
        nonlinearity: Nonlinearity::ThirdOrder,
        beta: -0.1,
        rapp_smoothness: 2.0,
        input_backoff_db: 3.0,
        snr_db: 30.0,
        cu_snr_offset_db: 0.0,
        uav_noise: true,
        modulation: aru_mimo::Modulation::Qpsk,
    };
    let pilots = 512;
    let mut rng = chunk_rng(3, 0);
    let (mut u, mut d) = (spec.uplink.clone(), spec.fronthaul.clone());
    let frame = simulate_frame(&spec, &mut u, &mut d, pilots, &mut rng).unwrap();
    let w = linear_weights(ReceiverKind::LmmsePilot, &frame, pilots).unwrap();
    let feats = to_features(&(&frame.y * &w));
    let targs = to_features(&frame.x);
    let mlp = MlpSpec {
        hidden: vec![32, 32],
        epochs: 60,
        batch: 64,
        learning_rate: 3e-3,
    };
    let mut g = c.benchmark_group("mlp");
    g.sample_size(10);
    g.bench_function("train_512_pilots_32x32_60_epochs", |b| {
        b.iter(|| black_box(Mlp::train(&mlp, &feats, &targs, 4, &mut chunk_rng(4, 0)).unwrap()))
    });
    g.finish();
}

fn fronthaul_map(c: &mut Criterion) {
    use aru_mimo::FronthaulMapSpec;
    use aru_mimo::capacity::{FronthaulSpec, LargeScale};
    use aru_mimo::fronthaul::build_map;
    use aru_radio::{A2gModel, Environment, LosModel};
    use rand::RngExt;
    // Table I fronthaul at 6 GHz, 30 dBm, 2-element ULA to the 25 x 4 URA at (0, 400, 25).
    let link = |trials| FronthaulSpec {
        model: A2gModel::new(Environment::TABLE_I, 6e9, LosModel::Corrected),
        tx_power_dbm: 30.0,
        noise_dbm: -97.0,
        uav_antennas: 2,
        tower_rows: 25,
        tower_cols: 4,
        paths: 3,
        k_factor_db: 10.0,
        trials,
        large_scale: LargeScale::Conditional,
    };
    let spec = |n, trials| FronthaulMapSpec {
        link: link(trials),
        towers_m: vec![[0.0, 400.0, 25.0]],
        x_m: [0.0, 400.0],
        y_m: [0.0, 400.0],
        nx: n,
        ny: n,
        altitudes_m: vec![100.0, 150.0, 200.0],
    };
    let mut g = c.benchmark_group("fronthaul_map");
    g.sample_size(10);
    // One node: 2000 geometric 2 x 100 draws and log-dets (the unit of the build).
    g.throughput(Throughput::Elements(2000));
    g.bench_function("one_node_2000_trials", |b| {
        let l = link(2000);
        b.iter(|| {
            black_box(
                aru_mimo::fronthaul_ergodic_bps_hz(
                    &l,
                    [200.0, 200.0, 150.0],
                    [0.0, 400.0, 25.0],
                    &mut chunk_rng(1, 0),
                )
                .unwrap(),
            )
        })
    });
    // A 9 x 9 x 3 map (50 m, three levels) with 500 draws per node, both cores.
    let s = spec(9, 500);
    g.throughput(Throughput::Elements(243));
    g.bench_function("build_9x9x3_500_trials_2_threads", |b| {
        b.iter(|| black_box(build_map(&s, 1).unwrap()))
    });
    // Queries at 1024 random positions in the box (and a little outside).
    let map = build_map(&spec(9, 50), 1).unwrap();
    let mut rng = chunk_rng(5, 0);
    let pts: Vec<[f64; 3]> = (0..1024)
        .map(|_| {
            [
                rng.random_range(-10.0..410.0),
                rng.random_range(-10.0..410.0),
                rng.random_range(95.0..205.0),
            ]
        })
        .collect();
    g.sample_size(50);
    g.throughput(Throughput::Elements(pts.len() as u64));
    g.bench_function("query_1024_positions", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for p in &pts {
                s += map.rate_bps_hz(black_box(*p));
            }
            black_box(s)
        })
    });
    g.finish();
}

#[cfg(feature = "mlp")]
criterion_group!(benches, capacity_2x100, mlp_training, fronthaul_map);
#[cfg(not(feature = "mlp"))]
criterion_group!(benches, capacity_2x100, fronthaul_map);
criterion_main!(benches);
