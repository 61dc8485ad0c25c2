//! `render()`: the map as an RGB array (aru-report's heat map of the scenario's map at the
//! UAV's altitude, [`scenario_map`]: the scene metric, or the mission's per-cell user metric,
//! with the scene drawn over it by `aru_study::figures::scene_overlays`, the overlays of the
//! figure `aru train` draws for its trajectory, and the path so far), and the grid as text.

use aru_experiment::World;
use aru_experiment::map::{Sampled, scenario_map};
use aru_report::{Heatmap, Marker, Rgb};
use aru_study::figures::scene_overlays;
use aru_uav::mission::Mission;
use aru_uav::scenario::Scenario;
use pyo3::PyResult;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use std::fmt::Write as _;

/// The sampled heat map of the last altitude drawn (sampling is the costly part).
#[derive(Clone, Default)]
pub struct Cache {
    map: Option<(f64, Sampled)>,
}

fn metric_label(world: &World) -> String {
    format!("{} ({})", world.metric_name(), world.metric_unit())
}

impl Cache {
    /// The map with `points_m` (the visited cell centres, A first) drawn as the path.
    pub fn rgb(
        &mut self,
        world: &World,
        points_m: &[[f64; 3]],
        title: &str,
        width_px: u32,
        height_px: u32,
    ) -> PyResult<Rgb> {
        if !(160..=4096).contains(&width_px) || !(160..=4096).contains(&height_px) {
            return Err(PyValueError::new_err(format!(
                "render size {width_px} x {height_px} px is out of range; allowed 160 to 4096 px per side"
            )));
        }
        let scene = world.scene();
        let altitude_m = points_m.last().map(|p| p[2]).unwrap_or(0.0);
        let fresh = !matches!(&self.map, Some((h, _)) if *h == altitude_m);
        if fresh {
            let res = (scene.layout.x_m.min(scene.layout.y_m) / 120.0).max(0.5);
            self.map = Some((altitude_m, scenario_map(world, altitude_m, res)));
        }
        let Some((_, s)) = &self.map else {
            return Err(PyRuntimeError::new_err("no map sampled"));
        };
        let mut overlays = scene_overlays(scene);
        overlays.path_m = points_m.iter().map(|p| [p[0], p[1]]).collect();
        let a = world.centre_m(world.start_state());
        let b = world.goal_centre_m();
        let mission = matches!(world, World::Mission(_));
        // As `aru_study::figures::trajectory_figure` draws the mission: its map is its cells
        // (the cell edges as the grid), no tower serves its users, start and landing marked
        // (once when they are the same cell).
        let labels: &[(&str, [f64; 3])] = match (mission, a == b) {
            (false, _) => &[("A", a), ("B", b)],
            (true, false) => &[("start", a), ("landing", b)],
            (true, true) => &[("start/landing", a)],
        };
        for (label, p) in labels {
            overlays.markers.push(Marker {
                xy_m: [p[0], p[1]],
                label: (*label).into(),
            });
        }
        if mission {
            (overlays.grid_x_m, overlays.grid_y_m) = world.cell_edges_m();
            overlays.towers_m.clear();
        }
        let label = metric_label(world);
        aru_report::heatmap_rgb(
            &Heatmap {
                title,
                x_label: "x (m)",
                y_label: "y (m)",
                colorbar_label: &label,
                xs: &s.xs,
                ys: &s.ys,
                values: &s.values,
                overlays,
            },
            width_px,
            height_px,
        )
        .map_err(|e| PyRuntimeError::new_err(format!("cannot draw the map: {e}")))
    }
}

/// The grid as text, north up: `U` the UAV, `A`, `B`, `*` visited this episode, `.` the rest
/// (3-D grids: the UAV's level; up/down: columns east, lateral positions north), then a line
/// with the step, the return and the last metric. `#` marks a gridworld cell that may not be
/// entered at the UAV's level (a no-fly zone or a building of the scene file).
pub fn ansi(
    world: &World,
    path: &[usize],
    state: usize,
    steps: usize,
    return_: f64,
    metric: f64,
) -> String {
    if let World::Mission(m) = world {
        return mission_ansi(m, path, state, return_, metric);
    }
    // The scenario's plan: columns, rows, and each state's (column, row, layer).
    let (cols, rows) = world.plan_shape();
    let cell = |s: usize| world.plan_cell(s);
    let mut grid = vec![b'.'; cols * rows];
    let (_, _, layer) = cell(state);
    // The gridworld's cells that may not be entered at the UAV's level (no-fly zones and
    // buildings of the scene file), as the mission's text shows its blocked cells.
    if let World::Grid(g) = world {
        for s in (0..aru_rl::Env::num_states(world)).filter(|&s| g.is_blocked(s)) {
            let (c, r, l) = cell(s);
            if l == layer {
                grid[r * cols + c] = b'#';
            }
        }
    }
    for &s in path {
        let (c, r, _) = cell(s);
        grid[r * cols + c] = b'*';
    }
    let (ac, ar, _) = cell(world.start_state());
    grid[ar * cols + ac] = b'A';
    for s in 0..aru_rl::Env::num_states(world) {
        if world.is_goal(s) {
            let (c, r, _) = cell(s);
            grid[r * cols + c] = b'B';
        }
    }
    let (uc, ur, _) = cell(state);
    grid[ur * cols + uc] = b'U';
    let mut out = String::with_capacity((cols + 1) * rows + 80);
    for r in (0..rows).rev() {
        out.push_str(std::str::from_utf8(&grid[r * cols..(r + 1) * cols]).unwrap_or(""));
        out.push('\n');
    }
    let _ = write!(
        out,
        "step {steps}  return {return_:.4}  state {state}  level {layer}  {} {} {}",
        world.metric_name(),
        if metric.is_finite() {
            format!("{metric:.3}")
        } else {
            "-".into()
        },
        world.metric_unit()
    );
    out.push('\n');
    out
}

/// The mission's grid as text, north up: `U` the UAV, `S` the start cell, `L` the landing cell
/// (`L` where they are the same), `*` visited this flight, `#` blocked, `u` a cell with a user,
/// `.` the rest; then a line with the move, the moves left, the return and the last metric.
fn mission_ansi(m: &Mission, path: &[usize], state: usize, return_: f64, metric: f64) -> String {
    let (nx, ny) = m.shape();
    let n = nx * ny;
    let cell = |s: usize| {
        let (ix, iy, _) = m.cell_of(s);
        iy * nx + ix
    };
    let mut grid: Vec<u8> = (0..n)
        .map(|c| if m.is_blocked_cell(c) { b'#' } else { b'.' })
        .collect();
    let l = &m.scene().layout;
    for u in &l.clusters_m {
        let ix = ((u[0] / l.x_m * nx as f64).floor().max(0.0) as usize).min(nx - 1);
        let iy = ((u[1] / l.y_m * ny as f64).floor().max(0.0) as usize).min(ny - 1);
        grid[iy * nx + ix] = b'u';
    }
    for &s in path {
        grid[cell(s)] = b'*';
    }
    let start = m.start_state();
    grid[start] = b'S';
    let (lx, ly) = (m.spec().landing[0], m.spec().landing[1]);
    grid[ly * nx + lx] = b'L';
    grid[cell(state)] = b'U';
    let mut out = String::with_capacity((nx + 1) * ny + 100);
    for r in (0..ny).rev() {
        out.push_str(std::str::from_utf8(&grid[r * nx..(r + 1) * nx]).unwrap_or(""));
        out.push('\n');
    }
    let budget = m.budget();
    let t = m.cell_of(state).2.min(budget);
    let _ = write!(
        out,
        "move {t} of {budget}  moves left {}  return {return_:.4}  state {state}  {} {} {}",
        budget - t,
        m.metric_name(),
        if metric.is_finite() {
            format!("{metric:.3}")
        } else {
            "-".into()
        },
        m.metric_unit()
    );
    out.push('\n');
    out
}
