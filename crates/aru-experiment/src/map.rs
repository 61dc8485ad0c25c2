//! A link metric sampled over the area at one altitude, its extremes, and a search for a
//! non-convexity witness of the function the UAV maximises (docs/model.md §4).

use crate::check::Valid;
use crate::error::ExperimentError;
use crate::scene::build_scene;
use aru_uav::convexity::{Grid, Witness, find_witness};
use aru_uav::scene::{Metric, Scene};
use rayon::prelude::*;
use serde::Serialize;

/// A metric sampled on a grid of cell centres, row-major (`values[iy * xs.len() + ix]`).
#[derive(Debug, Clone)]
pub struct Sampled {
    /// x of the columns, m.
    pub xs: Vec<f64>,
    /// y of the rows, m.
    pub ys: Vec<f64>,
    /// The metric (NaN where infeasible).
    pub values: Vec<f64>,
}

impl Sampled {
    /// The position `[x_m, y_m]` of point `i`.
    pub fn at(&self, i: usize) -> [f64; 2] {
        let nx = self.xs.len().max(1);
        [self.xs[i % nx], self.ys[i / nx]]
    }
}

/// Cell-centre coordinates `(i + 0.5) r` inside `[0, len]`.
fn axis(len_m: f64, res_m: f64) -> Vec<f64> {
    let n = ((len_m / res_m).floor() as usize).max(1);
    (0..n)
        .map(|i| ((i as f64 + 0.5) * res_m).min(len_m))
        .collect()
}

/// Samples `metric` over the scene's area at `altitude_m` every `resolution_m`, in parallel
/// by rows (deterministic).
pub fn sample(scene: &Scene, metric: Metric, altitude_m: f64, resolution_m: f64) -> Sampled {
    let xs = axis(scene.layout.x_m, resolution_m);
    let ys = axis(scene.layout.y_m, resolution_m);
    let values: Vec<f64> = ys
        .par_iter()
        .flat_map_iter(|&y| {
            xs.iter()
                .map(move |&x| scene.metric(metric, [x, y, altitude_m]))
        })
        .collect();
    Sampled { xs, ys, values }
}

/// What `aru map` reports (`summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct MapSummary {
    /// The metric's name.
    pub metric: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// Altitude, m.
    pub altitude_m: f64,
    /// Grid spacing, m.
    pub resolution_m: f64,
    /// Points sampled.
    pub points: usize,
    /// Points where the metric is NaN (infeasible objective).
    pub infeasible_points: usize,
    /// Smallest value.
    pub min: Option<f64>,
    /// Largest value.
    pub max: Option<f64>,
    /// Where the smallest value is.
    pub argmin: Option<[f64; 2]>,
    /// Where the largest value is.
    pub argmax: Option<[f64; 2]>,
    /// The function the UAV maximises, whose concavity is tested: the metric itself, or its
    /// negative for path losses.
    pub maximised: String,
    /// Whether a witness was found.
    pub nonconvex: bool,
    /// The witness.
    pub witness: Option<Witness>,
    /// By how much the witness violates concavity.
    pub witness_violation: Option<f64>,
}

/// A map: the scene, the samples and their summary.
#[derive(Debug, Clone)]
pub struct MapResult {
    /// The metric.
    pub metric: Metric,
    /// The scene sampled.
    pub scene: Scene,
    /// The samples.
    pub sampled: Sampled,
    /// Index of the largest value.
    pub argmax_index: Option<usize>,
    /// The summary.
    pub summary: MapSummary,
}

/// `map.metric` over the area at `uav.altitude_m` every `map.resolution_m`.
pub fn compute_map(valid: &Valid) -> Result<MapResult, ExperimentError> {
    let s = valid.spec();
    let metric = s.map.metric;
    let (altitude_m, resolution_m) = (s.uav.altitude_m, s.map.resolution_m);
    let scene = build_scene(valid)?;
    let sampled = sample(&scene, metric, altitude_m, resolution_m);
    let mut min: Option<(f64, usize)> = None;
    let mut max: Option<(f64, usize)> = None;
    let mut infeasible = 0;
    for (i, &v) in sampled.values.iter().enumerate() {
        if v.is_nan() {
            infeasible += 1;
            continue;
        }
        if min.is_none_or(|(m, _)| v < m) {
            min = Some((v, i));
        }
        if max.is_none_or(|(m, _)| v > m) {
            max = Some((v, i));
        }
    }
    let sign = if metric.higher_is_better() { 1.0 } else { -1.0 };
    let maximised: Vec<f64> = sampled.values.iter().map(|v| sign * v).collect();
    let witness = find_witness(
        &Grid {
            xs: &sampled.xs,
            ys: &sampled.ys,
            values: &maximised,
        },
        1e-9,
    );
    let summary = MapSummary {
        metric: metric.name(),
        unit: metric.unit(),
        altitude_m,
        resolution_m,
        points: sampled.values.len(),
        infeasible_points: infeasible,
        min: min.map(|(v, _)| v),
        max: max.map(|(v, _)| v),
        argmin: min.map(|(_, i)| sampled.at(i)),
        argmax: max.map(|(_, i)| sampled.at(i)),
        maximised: if sign > 0.0 {
            metric.name().to_string()
        } else {
            format!("-{}", metric.name())
        },
        nonconvex: witness.is_some(),
        witness_violation: witness.as_ref().map(Witness::violation),
        witness,
    };
    Ok(MapResult {
        metric,
        scene,
        argmax_index: max.map(|(_, i)| i),
        sampled,
        summary,
    })
}
