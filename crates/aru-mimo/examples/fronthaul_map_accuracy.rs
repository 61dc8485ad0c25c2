//! How close `FronthaulRateMap` is to direct Monte Carlo at off-grid points, for a coarse
//! and a finer grid; prints a Markdown table (BENCHMARKS.md, MIMO section).
//!
//! ```text
//! cargo run --release -p aru-mimo --example fronthaul_map_accuracy
//! ```
//!
//! Table I fronthaul at 6 GHz (A2G LoS probability, conditional large-scale gain), 30 dBm,
//! noise -97 dBm, a 2-element ULA to the 25 x 4 URA of the tower at (0, 400, 25) m, L = 3
//! paths, K = 10 dB; the map over [0, 400]^2 m at 100, 150 and 200 m with 2000 draws per node,
//! seed 11; direct Monte Carlo with 20 000 draws at 12 fixed off-grid points.

use aru_mimo::capacity::{FronthaulSpec, LargeScale, chunk_rng};
use aru_mimo::fronthaul::build_map;
use aru_mimo::{FronthaulMapSpec, fronthaul_ergodic_bps_hz};
use aru_radio::{A2gModel, Environment, LosModel};
use std::time::Instant;

fn link(trials: usize) -> FronthaulSpec {
    FronthaulSpec {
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
    }
}

fn main() -> Result<(), aru_mimo::MimoError> {
    let tower = [0.0, 400.0, 25.0];
    let points = [
        [13.0, 387.0, 112.0],
        [61.0, 333.0, 131.0],
        [137.0, 271.0, 177.0],
        [222.0, 222.0, 125.0],
        [301.0, 117.0, 163.0],
        [389.0, 11.0, 104.0],
        [77.0, 19.0, 188.0],
        [163.0, 391.0, 140.0],
        [258.0, 342.0, 119.0],
        [345.0, 260.0, 171.0],
        [29.0, 171.0, 196.0],
        [199.0, 88.0, 157.0],
    ];
    let direct: Vec<_> = points
        .iter()
        .enumerate()
        .map(|(k, p)| {
            fronthaul_ergodic_bps_hz(&link(20_000), *p, tower, &mut chunk_rng(99, k as u64))
        })
        .collect::<Result<_, _>>()?;
    println!(
        "| grid | spacing m | build s | point | direct (se) | map | map - direct | map se | bound | within 4 se + bound |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for n in [9usize, 17] {
        let spec = FronthaulMapSpec {
            link: link(2000),
            towers_m: vec![tower],
            x_m: [0.0, 400.0],
            y_m: [0.0, 400.0],
            nx: n,
            ny: n,
            altitudes_m: vec![100.0, 150.0, 200.0],
        };
        let t0 = Instant::now();
        let map = build_map(&spec, 11)?;
        let secs = t0.elapsed().as_secs_f64();
        let mut worst: f64 = 0.0;
        for (p, d) in points.iter().zip(&direct) {
            let got = map.rate_bps_hz(*p);
            let (se, bound) = map.accuracy(*p);
            let diff = got - d.mean;
            let tol = 4.0 * (se * se + d.std_error * d.std_error).sqrt() + bound;
            worst = worst.max(diff.abs());
            println!(
                "| {n} x {n} x 3 | {:.0} | {secs:.1} | {p:?} | {:.3} ({:.3}) | {got:.3} | {diff:+.3} | {se:.3} | {bound:.3} | {} |",
                400.0 / (n - 1) as f64,
                d.mean,
                d.std_error,
                if diff.abs() <= tol { "yes" } else { "NO" }
            );
        }
        eprintln!("{n} x {n} x 3: worst |map - direct| = {worst:.3} bit/s/Hz, build {secs:.1} s");
    }
    Ok(())
}
