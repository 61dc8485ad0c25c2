//! `aru map` at 1 m resolution over the default 400 x 400 m area (160,000 points): sampling
//! each metric, the witness search and the heat-map rendering, without file writes.
use aru_experiment::map::sample;
use aru_experiment::scene::build_scene;
use aru_study::figures::scene_overlays;
use aru_uav::convexity::{Grid, find_witness};
use aru_uav::scene::Metric;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let valid = aru_config::load(&[], &[]).expect("defaults load");
    let scene = build_scene(&valid).expect("the default scene");
    let mut g = c.benchmark_group("map_1m");
    g.sample_size(10);
    for metric in [Metric::AccessPl, Metric::Sinr, Metric::Objective] {
        g.bench_function(format!("sample_{}", metric.name()), |b| {
            b.iter(|| sample(black_box(&scene), metric, 150.0, 1.0))
        });
    }
    let s = sample(&scene, Metric::AccessPl, 150.0, 1.0);
    let neg: Vec<f64> = s.values.iter().map(|v| -v).collect();
    g.bench_function("witness_search", |b| {
        b.iter(|| {
            find_witness(
                &Grid {
                    xs: &s.xs,
                    ys: &s.ys,
                    values: black_box(&neg),
                },
                1e-9,
            )
        })
    });
    g.bench_function("heatmap_png_svg", |b| {
        b.iter(|| {
            aru_report::heatmap(
                &aru_report::Heatmap {
                    title: "access-pl",
                    x_label: "x (m)",
                    y_label: "y (m)",
                    colorbar_label: "access path loss (dB)",
                    xs: &s.xs,
                    ys: &s.ys,
                    values: &s.values,
                    overlays: scene_overlays(&scene),
                },
                900,
                800,
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
