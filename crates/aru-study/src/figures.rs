//! The figures the commands and the Python package share: learning curves with a 95% band
//! over seeds, heat maps with the scene drawn over them (one set of overlays: sub-regions,
//! clusters, towers and the scene file's zones), trajectories. Pure: figures come back as
//! bytes ([`aru_report::Figure`]) or pixels.

use crate::error::StudyError;
use aru_experiment::Trajectory;
use aru_experiment::map::{sample, scenario_map};
use aru_experiment::stats::mean_band;
use aru_report::{Figure, Heatmap, LineChart, Marker, Overlays, Series, Zone, ZoneKind};
use aru_rl::EpisodeRecord;
use aru_uav::scene::{Metric, ObjectiveForm, Scene};

/// The heat-map overlays of a scene: sub-region grid, clusters, towers.
pub fn scene_overlays(scene: &Scene) -> Overlays {
    let l = &scene.layout;
    Overlays {
        grid_x_m: (0..=l.nx).map(|i| i as f64 * l.subregion_x_m).collect(),
        grid_y_m: (0..=l.ny).map(|i| i as f64 * l.subregion_y_m).collect(),
        clusters_m: l.clusters_m.iter().map(|c| [c[0], c[1]]).collect(),
        towers_m: l.towers_m.iter().map(|t| [t[0], t[1]]).collect(),
        zones: scene.city().map(city_zones).unwrap_or_default(),
        ..Overlays::default()
    }
}

/// The polygons of a scene file: buildings shaded by height, no-fly zones, and the area's
/// outline when it is not the configuration's rectangle.
pub fn city_zones(city: &aru_scene::Scene) -> Vec<Zone> {
    let ring = |p: &geo::Polygon<f64>| p.exterior().coords().map(|c| [c.x, c.y]).collect();
    let mut z: Vec<Zone> = city
        .buildings
        .iter()
        .map(|b| Zone {
            ring_m: ring(&b.footprint),
            kind: ZoneKind::Building {
                height_m: b.height_m,
            },
        })
        .collect();
    z.extend(city.no_fly.iter().map(|p| Zone {
        ring_m: ring(p),
        kind: ZoneKind::NoFly,
    }));
    if !city.area_is_default {
        z.push(Zone {
            ring_m: ring(&city.area),
            kind: ZoneKind::Area,
        });
    }
    z
}

/// Colour-bar label of a metric, with units.
pub fn metric_label(metric: Metric) -> &'static str {
    match metric {
        Metric::AccessPl => "access path loss (dB)",
        Metric::FronthaulPl => "fronthaul path loss (dB)",
        Metric::Sinr => "access SINR (dB)",
        Metric::FronthaulRate => "fronthaul rate (bit/s/Hz)",
        Metric::E2eRate => "end-to-end rate (bit/s/Hz)",
        Metric::Objective => "objective (bit/s/Hz)",
    }
}

/// Colour-bar label of a metric under a configuration: the objective names its form
/// (`radio.objective`), the others as [`metric_label`].
pub fn metric_label_for(metric: Metric, objective: ObjectiveForm) -> &'static str {
    match (metric, objective) {
        (Metric::Objective, ObjectiveForm::Min) => {
            "objective min(R_access, R_fronthaul) (bit/s/Hz)"
        }
        (Metric::Objective, ObjectiveForm::PaperSum) => {
            "objective R_access + R_fronthaul, paper-sum (bit/s/Hz)"
        }
        _ => metric_label(metric),
    }
}

/// A series from runs of one method.
pub fn series(
    name: &str,
    runs: &[&[EpisodeRecord]],
    field: impl Fn(&EpisodeRecord) -> f64,
    smooth: usize,
    dashed: bool,
) -> Series {
    let (xs, ys, band) = mean_band(runs, field, smooth);
    Series {
        name: name.to_string(),
        xs,
        ys,
        band,
        dashed,
    }
}

/// A line chart as PNG and SVG.
pub fn chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: Vec<Series>,
    hlines: Vec<(f64, String)>,
    log_y: bool,
) -> Result<Figure, StudyError> {
    aru_report::line_chart(
        &LineChart {
            title,
            x_label,
            y_label,
            series,
            hlines,
            log_y,
        },
        1000,
        600,
    )
    .map_err(StudyError::figure(title))
}

/// The heat map of `s` over the area (x and y in metres) with `overlays`.
pub(crate) fn heatmap_of<'a>(
    title: &'a str,
    s: &'a aru_experiment::map::Sampled,
    overlays: Overlays,
    colorbar_label: &'a str,
) -> Heatmap<'a> {
    Heatmap {
        title,
        x_label: "x (m)",
        y_label: "y (m)",
        colorbar_label,
        xs: &s.xs,
        ys: &s.ys,
        values: &s.values,
        overlays,
    }
}

/// Marks A at the path's first point (when there is one) and B at `goal_m`.
fn mark_a_b(overlays: &mut Overlays, start_m: Option<&[f64; 3]>, goal_m: [f64; 2]) {
    if let Some(a) = start_m {
        overlays.markers.push(Marker {
            xy_m: [a[0], a[1]],
            label: "A".into(),
        });
    }
    overlays.markers.push(Marker {
        xy_m: goal_m,
        label: "B".into(),
    });
}

/// A trajectory over the heat map of `metric` at `altitude_m`, with A and B marked.
pub fn trajectory_map(
    scene: &Scene,
    metric: Metric,
    altitude_m: f64,
    title: &str,
    traj: &Trajectory,
    goal_m: [f64; 2],
) -> Result<Figure, StudyError> {
    let res = (scene.layout.x_m.min(scene.layout.y_m) / 160.0).max(0.5);
    let s = sample(scene, metric, altitude_m, res);
    let mut overlays = scene_overlays(scene);
    overlays.path_m = traj.points_m.iter().map(|p| [p[0], p[1]]).collect();
    mark_a_b(&mut overlays, traj.points_m.first(), goal_m);
    aru_report::heatmap(
        &heatmap_of(title, &s, overlays, metric_label(metric)),
        900,
        800,
    )
    .map_err(StudyError::figure(title))
}

/// A scenario's trajectory over the map behind its reward ([`scenario_map`]: the scene metric
/// at `altitude_m`, or the mission's per-cell user metric), with the start and the goal (or
/// landing cell) marked.
pub fn trajectory_figure(
    world: &aru_experiment::World,
    altitude_m: f64,
    title: &str,
    traj: &Trajectory,
) -> Result<Figure, StudyError> {
    use aru_uav::scenario::Scenario;
    let scene = world.scene();
    let res = (scene.layout.x_m.min(scene.layout.y_m) / 160.0).max(0.5);
    let s = scenario_map(world, altitude_m, res);
    let mut overlays = scene_overlays(scene);
    overlays.path_m = traj.points_m.iter().map(|p| [p[0], p[1]]).collect();
    let a = world.centre_m(world.start_state());
    let b = world.goal_centre_m();
    let (la, lb) = if world.metric().is_some() {
        ("A", "B")
    } else {
        ("start", "landing")
    };
    overlays.markers.push(Marker {
        xy_m: [a[0], a[1]],
        label: la.into(),
    });
    if a != b || world.metric().is_some() {
        overlays.markers.push(Marker {
            xy_m: [b[0], b[1]],
            label: lb.into(),
        });
    }
    let label = match world.metric() {
        Some(m) => metric_label(m).to_string(),
        None => format!("{} ({})", world.metric_name(), world.metric_unit()),
    };
    if world.metric().is_none() {
        // The mission's map is its cells; no tower serves its users.
        overlays.grid_x_m = world.cell_edges_m().0;
        overlays.grid_y_m = world.cell_edges_m().1;
        overlays.towers_m.clear();
    }
    aru_report::heatmap(&heatmap_of(title, &s, overlays, &label), 900, 800)
        .map_err(StudyError::figure(title))
}

/// `aru map`'s figure: the metric over the area with the scene, the maximum and the
/// non-convexity witness marked, titled by the metric, the altitude and the fronthaul model
/// behind a rate that has the fronthaul in it.
pub fn map_figure(
    m: &aru_experiment::map::MapResult,
    valid: &aru_config::Valid,
) -> Result<Figure, StudyError> {
    use aru_experiment::map::uses_fronthaul_rate;
    use aru_uav::scene::FronthaulModel;
    let s = &m.sampled;
    let mut overlays = scene_overlays(&m.scene);
    overlays
        .markers
        .extend(m.marks().into_iter().map(|k| Marker {
            xy_m: k.xy_m,
            label: k.label.into(),
        }));
    let fronthaul = match valid.spec().radio.fronthaul_model {
        _ if !uses_fronthaul_rate(m.metric) => "",
        FronthaulModel::Scalar => ", scalar fronthaul",
        FronthaulModel::MimoErgodic => ", mimo-ergodic fronthaul",
    };
    let title = format!(
        "{} at h = {} m{fronthaul}",
        m.metric.name(),
        m.summary.altitude_m
    );
    aru_report::heatmap(
        &heatmap_of(
            &title,
            s,
            overlays,
            metric_label_for(m.metric, valid.spec().radio.objective),
        ),
        900,
        800,
    )
    .map_err(StudyError::figure(&title))
}

/// The relay study's figure: the fronthaul rate minus the access rate over the area
/// (bit/s/Hz; below zero the fronthaul is the relay's bottleneck), with two paths in colour
/// (offset a little so that shared cells stay visible) and A and B marked.
pub fn relay_figure(
    scene: &Scene,
    title: &str,
    margin: &aru_experiment::map::Sampled,
    paths: &[(&str, &aru_experiment::Trajectory, [u8; 3])],
    goal_m: [f64; 2],
) -> Result<Figure, StudyError> {
    let mut overlays = scene_overlays(scene);
    let n = paths.len() as f64;
    let off_m = 0.012 * scene.layout.x_m.min(scene.layout.y_m);
    for (i, (label, t, rgb)) in paths.iter().enumerate() {
        let o = (i as f64 - (n - 1.0) / 2.0) * off_m;
        overlays.paths.push(aru_report::ColouredPath {
            points_m: t.points_m.iter().map(|p| [p[0] + o, p[1] + o]).collect(),
            rgb: *rgb,
            label: (*label).to_string(),
        });
    }
    mark_a_b(
        &mut overlays,
        paths.first().and_then(|(_, t, _)| t.points_m.first()),
        goal_m,
    );
    aru_report::heatmap(
        &heatmap_of(
            title,
            margin,
            overlays,
            "fronthaul - access rate (bit/s/Hz)",
        ),
        900,
        800,
    )
    .map_err(StudyError::figure(title))
}
