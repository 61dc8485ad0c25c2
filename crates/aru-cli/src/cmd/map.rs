//! `aru map`: a link metric or the objective over the area at one altitude, with a search for
//! a non-convexity witness (MODEL.md §4). Writes `map.csv`, `map.png`, `map.svg`, `summary.json`.

use crate::config::Loaded;
use crate::error::user_error;
use crate::output::{ensure_dir, write_atomic, write_json};
use crate::parse;
use anyhow::{Context, Result};
use aru_report::{Heatmap, Marker, Overlays};
use aru_uav::convexity::{Grid, Witness, find_witness};
use aru_uav::scene::{Metric, Scene};
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `aru map`.
#[derive(Debug, clap::Args)]
pub struct MapArgs {
    /// Metric: access-pl, fronthaul-pl (dB), sinr (dB), e2e-rate, objective (bit/s/Hz);
    /// default: map.metric.
    #[arg(long, value_name = "METRIC")]
    pub metric: Option<String>,
    /// UAV altitude in metres; default: uav.altitude_m.
    #[arg(long = "altitude-m", value_name = "H", value_parser = parse::finite, allow_hyphen_values = true)]
    pub altitude_m: Option<f64>,
    /// Grid spacing in metres; default: map.resolution_m.
    #[arg(long = "resolution-m", value_name = "R", value_parser = parse::positive, allow_hyphen_values = true)]
    pub resolution_m: Option<f64>,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// `summary.json`.
#[derive(Debug, Serialize)]
struct Summary {
    metric: &'static str,
    unit: &'static str,
    altitude_m: f64,
    resolution_m: f64,
    points: usize,
    infeasible_points: usize,
    min: Option<f64>,
    max: Option<f64>,
    argmin: Option<[f64; 2]>,
    argmax: Option<[f64; 2]>,
    /// The function the UAV maximises, whose concavity is tested: the metric itself, or its
    /// negative for path losses.
    maximised: String,
    nonconvex: bool,
    witness: Option<Witness>,
    witness_violation: Option<f64>,
}

/// A metric sampled over the area.
pub struct Sampled {
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub values: Vec<f64>,
}

/// Cell-centre coordinates `(i + 0.5) r` inside `[0, len]`.
fn axis(len_m: f64, res_m: f64) -> Vec<f64> {
    let n = ((len_m / res_m).floor() as usize).max(1);
    (0..n)
        .map(|i| ((i as f64 + 0.5) * res_m).min(len_m))
        .collect()
}

/// Samples `metric` over the area at `altitude_m`, in parallel by rows (deterministic).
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

/// The heat-map overlays of a scene: sub-region grid, clusters, towers.
pub fn scene_overlays(scene: &Scene) -> Overlays {
    let l = &scene.layout;
    Overlays {
        grid_x_m: (0..=l.nx).map(|i| i as f64 * l.subregion_x_m).collect(),
        grid_y_m: (0..=l.ny).map(|i| i as f64 * l.subregion_y_m).collect(),
        clusters_m: l.clusters_m.iter().map(|c| [c[0], c[1]]).collect(),
        towers_m: l.towers_m.iter().map(|t| [t[0], t[1]]).collect(),
        ..Overlays::default()
    }
}

/// Colour-bar label of a metric, with units.
pub fn metric_label(metric: Metric) -> &'static str {
    match metric {
        Metric::AccessPl => "access path loss (dB)",
        Metric::FronthaulPl => "fronthaul path loss (dB)",
        Metric::Sinr => "access SINR (dB)",
        Metric::E2eRate => "end-to-end rate (bit/s/Hz)",
        Metric::Objective => "objective R_access + R_fronthaul (bit/s/Hz)",
    }
}

/// Runs `aru map`.
pub fn run(args: &MapArgs, cfg: &Loaded) -> Result<()> {
    let c = &cfg.config;
    let name = args.metric.as_deref().unwrap_or(&c.map.metric);
    let metric = Metric::from_name(name).ok_or_else(|| {
        user_error(
            format!("--metric `{name}` is not a known metric"),
            Some(format!("use one of: {}", Metric::NAMES.join(", "))),
        )
    })?;
    let altitude_m = args.altitude_m.unwrap_or(c.uav.altitude_m);
    if altitude_m < c.uav.min_altitude_m || altitude_m > c.uav.max_altitude_m {
        return Err(user_error(
            format!(
                "--altitude-m {altitude_m} is out of range; allowed [{}, {}] m (uav.min_altitude_m to uav.max_altitude_m)",
                c.uav.min_altitude_m, c.uav.max_altitude_m
            ),
            None,
        ));
    }
    let resolution_m = args.resolution_m.unwrap_or(c.map.resolution_m);
    let min_side = c.area.x_m.min(c.area.y_m);
    let max_points = 25_000_000.0;
    if resolution_m > min_side
        || (c.area.x_m / resolution_m) * (c.area.y_m / resolution_m) > max_points
    {
        return Err(user_error(
            format!(
                "--resolution-m {resolution_m} is out of range; allowed from {:.3} m (at most 25 million points) to {min_side} m (the area's shorter side)",
                (c.area.x_m * c.area.y_m / max_points).sqrt()
            ),
            None,
        ));
    }

    let scene = crate::runner::build_scene(c)?;
    let s = sample(&scene, metric, altitude_m, resolution_m);
    let nx = s.xs.len();
    let at = |i: usize| [s.xs[i % nx], s.ys[i / nx]];

    let mut min: Option<(f64, usize)> = None;
    let mut max: Option<(f64, usize)> = None;
    let mut infeasible = 0;
    for (i, &v) in s.values.iter().enumerate() {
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

    // The maximised function: the metric itself, or -metric for path losses.
    let sign = if metric.higher_is_better() { 1.0 } else { -1.0 };
    let maximised: Vec<f64> = s.values.iter().map(|v| sign * v).collect();
    let witness = find_witness(
        &Grid {
            xs: &s.xs,
            ys: &s.ys,
            values: &maximised,
        },
        1e-9,
    );

    ensure_dir(&args.out)?;
    let mut csv = String::with_capacity(s.values.len() * 24 + 16);
    csv.push_str("x_m,y_m,value\n");
    for (i, v) in s.values.iter().enumerate() {
        let [x, y] = at(i);
        let _ = writeln!(csv, "{x},{y},{v}");
    }
    write_atomic(&args.out.join("map.csv"), csv.as_bytes())?;

    let mut overlays = scene_overlays(&scene);
    if let Some((_, i)) = max {
        overlays.markers.push(Marker {
            xy_m: at(i),
            label: "max".into(),
        });
    }
    if let Some(w) = &witness {
        overlays.markers.push(Marker {
            xy_m: w.p,
            label: "p".into(),
        });
        overlays.markers.push(Marker {
            xy_m: w.q,
            label: "q".into(),
        });
    }
    let title = format!("{} at h = {altitude_m} m", metric.name());
    let fig = aru_report::heatmap(
        &Heatmap {
            title: &title,
            x_label: "x (m)",
            y_label: "y (m)",
            colorbar_label: metric_label(metric),
            xs: &s.xs,
            ys: &s.ys,
            values: &s.values,
            overlays,
        },
        900,
        800,
    )
    .context("cannot draw the map")?;
    write_atomic(&args.out.join("map.png"), &fig.png)?;
    write_atomic(&args.out.join("map.svg"), fig.svg.as_bytes())?;

    let summary = Summary {
        metric: metric.name(),
        unit: metric.unit(),
        altitude_m,
        resolution_m,
        points: s.values.len(),
        infeasible_points: infeasible,
        min: min.map(|(v, _)| v),
        max: max.map(|(v, _)| v),
        argmin: min.map(|(_, i)| at(i)),
        argmax: max.map(|(_, i)| at(i)),
        maximised: if sign > 0.0 {
            metric.name().to_string()
        } else {
            format!("-{}", metric.name())
        },
        nonconvex: witness.is_some(),
        witness_violation: witness.as_ref().map(Witness::violation),
        witness,
    };
    write_json(&args.out.join("summary.json"), &summary)?;
    Ok(())
}
