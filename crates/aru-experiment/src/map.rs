//! A link metric sampled over the area at one altitude, its extremes, and a search for a
//! non-convexity witness of the function the UAV maximises (docs/model.md §4).

use crate::error::ExperimentError;
use crate::scene::build_scene;
use aru_config::Valid;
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

/// The map behind a scenario's figures: its scene metric sampled every `resolution_m` at
/// `altitude_m`, or, for a scenario with its own per-cell metric (the mission), that metric at
/// the cells' middles (NaN where a cell is blocked).
pub fn scenario_map(world: &crate::World, altitude_m: f64, resolution_m: f64) -> Sampled {
    use aru_uav::scenario::Scenario;
    if let Some(metric) = world.metric() {
        return sample(world.scene(), metric, altitude_m, resolution_m);
    }
    match world {
        crate::World::Mission(m) => {
            let (nx, ny) = m.shape();
            let (ex, ey) = world.cell_edges_m();
            let mid = |e: &[f64]| e.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
            let values = (0..nx * ny)
                .map(|c| {
                    if m.is_blocked_cell(c) {
                        f64::NAN
                    } else {
                        m.cell_metric()[c]
                    }
                })
                .collect();
            Sampled {
                xs: mid(&ex),
                ys: mid(&ey),
                values,
            }
        }
        _ => sample(world.scene(), Metric::AccessPl, altitude_m, resolution_m),
    }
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
    /// The fronthaul rate map behind the metric (`radio.fronthaul_model = "mimo-ergodic"`
    /// and a metric with the fronthaul rate in it), with its accuracy at these points.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fronthaul_map: Option<FronthaulMapSummary>,
}

/// A fronthaul rate map as a map's summary reports it.
#[derive(Debug, Clone, Serialize)]
pub struct FronthaulMapSummary {
    /// Nodes `[along x, along y, altitude levels]`.
    pub nodes: [usize; 3],
    /// Node spacing `[x, y]`, m.
    pub spacing_m: [f64; 2],
    /// The altitude levels, m.
    pub altitudes_m: Vec<f64>,
    /// Channel draws per node (`mimo.fronthaul_trials`).
    pub trials_per_node: usize,
    /// Seed (`mimo.seed`).
    pub seed: u64,
    /// The largest Monte Carlo standard error of the interpolated rate at this map's points,
    /// bit/s/Hz.
    pub max_std_error_bps_hz: f64,
    /// The largest interpolation error bound at this map's points, bit/s/Hz (infinite strictly
    /// between the two levels of a two-level map).
    pub max_interpolation_bound_bps_hz: f64,
    /// What the two figures mean.
    pub accuracy: &'static str,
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

/// A point a map's figure marks, with its label.
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    /// Where, `[x_m, y_m]`.
    pub xy_m: [f64; 2],
    /// `max`, or `p` and `q` (the witness's two points).
    pub label: &'static str,
}

impl MapResult {
    /// The points to mark on the map: the largest value (`max`) and the non-convexity
    /// witness's two points (`p`, `q`), where there are.
    pub fn marks(&self) -> Vec<Mark> {
        let mut marks = Vec::new();
        if let Some(i) = self.argmax_index {
            marks.push(Mark {
                xy_m: self.sampled.at(i),
                label: "max",
            });
        }
        if let Some(w) = &self.summary.witness {
            marks.push(Mark {
                xy_m: w.p,
                label: "p",
            });
            marks.push(Mark {
                xy_m: w.q,
                label: "q",
            });
        }
        marks
    }
}

/// Whether `metric` has the fronthaul rate in it (then `radio.fronthaul_model` matters).
pub fn uses_fronthaul_rate(metric: Metric) -> bool {
    matches!(
        metric,
        Metric::FronthaulRate | Metric::E2eRate | Metric::Objective
    )
}

/// `map.metric` over the area at `uav.altitude_m` every `map.resolution_m`.
pub fn compute_map(valid: &Valid) -> Result<MapResult, ExperimentError> {
    let s = valid.spec();
    let metric = s.map.metric;
    let (altitude_m, resolution_m) = (s.uav.altitude_m, s.map.resolution_m);
    let scene = build_scene(valid)?;
    let sampled = sample(&scene, metric, altitude_m, resolution_m);
    let fronthaul_map = scene
        .fronthaul_map()
        .filter(|_| uses_fronthaul_rate(metric))
        .map(|fm| {
            let (nx, ny, nh) = fm.shape();
            let at = |i: usize| fm.node(i).map(|n| n.position_m).unwrap_or([0.0; 3]);
            let (mut se, mut bound) = (0.0f64, 0.0f64);
            for i in 0..sampled.values.len() {
                let [x, y] = sampled.at(i);
                let (a, b) = fm.accuracy([x, y, altitude_m]);
                se = se.max(a);
                bound = bound.max(b);
            }
            FronthaulMapSummary {
                nodes: [nx, ny, nh],
                spacing_m: [at(1)[0] - at(0)[0], at(nx)[1] - at(0)[1]],
                altitudes_m: fm.altitudes_m().to_vec(),
                trials_per_node: s.mimo.fronthaul_trials,
                seed: s.mimo.seed,
                max_std_error_bps_hz: se,
                max_interpolation_bound_bps_hz: bound,
                accuracy: "the map's rate is the trilinear interpolation of its nodes' Monte Carlo means: max_std_error_bps_hz is the largest standard error of that interpolation (the nodes are independent), max_interpolation_bound_bps_hz the largest estimated interpolation error (from the second differences of the node values; zero along an axis on a node plane, so at an altitude level only x and y count); docs/model.md §5 states the accuracy against direct Monte Carlo",
            }
        });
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
        fronthaul_map,
    };
    Ok(MapResult {
        metric,
        scene,
        argmax_index: max.map(|(_, i)| i),
        sampled,
        summary,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marks_are_the_maximum_and_the_witness() {
        let sets: Vec<String> = ["map.metric=\"objective\"", "map.resolution_m=50.0"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let v = aru_config::load(&[], &sets).unwrap();
        let mut m = compute_map(&v).unwrap();
        let marks = m.marks();
        assert_eq!(marks[0].label, "max");
        assert_eq!(Some(marks[0].xy_m), m.summary.argmax);
        let labels: Vec<&str> = marks.iter().map(|k| k.label).collect();
        match &m.summary.witness {
            Some(w) => {
                assert_eq!(labels, ["max", "p", "q"]);
                assert_eq!((marks[1].xy_m, marks[2].xy_m), (w.p, w.q));
            }
            None => assert_eq!(labels, ["max"]),
        }
        m.argmax_index = None;
        m.summary.witness = None;
        assert!(m.marks().is_empty());
    }

    #[test]
    fn only_rates_use_the_fronthaul_rate() {
        assert!(uses_fronthaul_rate(Metric::Objective));
        assert!(uses_fronthaul_rate(Metric::E2eRate));
        assert!(uses_fronthaul_rate(Metric::FronthaulRate));
        assert!(!uses_fronthaul_rate(Metric::FronthaulPl));
        assert!(!uses_fronthaul_rate(Metric::AccessPl));
        assert!(!uses_fronthaul_rate(Metric::Sinr));
    }
}
