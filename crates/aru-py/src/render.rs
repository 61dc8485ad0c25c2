//! `render()`: the map as an RGB array (aru-report's heat map of the scenario's metric at the
//! UAV's altitude with the scene drawn over it and the path so far, the figure `aru train`
//! draws for its trajectory), and the grid as text.

use aru_experiment::World;
use aru_experiment::map::{Sampled, sample};
use aru_report::{Heatmap, Marker, Overlays};
use aru_uav::scenario::Scenario;
use aru_uav::scene::{Metric, Scene};
use pyo3::PyResult;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use std::fmt::Write as _;

/// The `(column, row, layer)` of a state.
type CellOf<'a> = Box<dyn Fn(usize) -> (usize, usize, usize) + 'a>;

/// The sampled heat map of the last altitude drawn (sampling is the costly part).
#[derive(Clone, Default)]
pub struct Cache {
    map: Option<(f64, Sampled)>,
}

/// An RGB image, row-major, 3 bytes per pixel.
pub struct Rgb {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

fn metric_label(metric: Metric) -> String {
    format!("{} ({})", metric.name(), metric.unit())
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
            self.map = Some((altitude_m, sample(scene, world.metric(), altitude_m, res)));
        }
        let Some((_, s)) = &self.map else {
            return Err(PyRuntimeError::new_err("no map sampled"));
        };
        let mut overlays = scene_overlays(scene);
        overlays.path_m = points_m.iter().map(|p| [p[0], p[1]]).collect();
        let a = world.centre_m(world.start_state());
        let b = world.goal_centre_m();
        overlays.markers.push(Marker {
            xy_m: [a[0], a[1]],
            label: "A".into(),
        });
        overlays.markers.push(Marker {
            xy_m: [b[0], b[1]],
            label: "B".into(),
        });
        let label = metric_label(world.metric());
        let fig = aru_report::heatmap(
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
        .map_err(|e| PyRuntimeError::new_err(format!("cannot draw the map: {e}")))?;
        decode(&fig.png)
    }
}

fn scene_overlays(scene: &Scene) -> Overlays {
    let l = &scene.layout;
    Overlays {
        grid_x_m: (0..=l.nx).map(|i| i as f64 * l.subregion_x_m).collect(),
        grid_y_m: (0..=l.ny).map(|i| i as f64 * l.subregion_y_m).collect(),
        clusters_m: l.clusters_m.iter().map(|c| [c[0], c[1]]).collect(),
        towers_m: l.towers_m.iter().map(|t| [t[0], t[1]]).collect(),
        ..Overlays::default()
    }
}

/// aru-report's PNG (8-bit RGB) as pixels.
fn decode(png_bytes: &[u8]) -> PyResult<Rgb> {
    let err =
        |e: png::DecodingError| PyRuntimeError::new_err(format!("cannot decode the map: {e}"));
    let mut reader = png::Decoder::new(std::io::Cursor::new(png_bytes))
        .read_info()
        .map_err(err)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| PyRuntimeError::new_err("the map is too large to decode"))?;
    let mut buf = vec![0u8; size];
    let info = reader.next_frame(&mut buf).map_err(err)?;
    if info.color_type != png::ColorType::Rgb || info.bit_depth != png::BitDepth::Eight {
        return Err(PyRuntimeError::new_err(format!(
            "the map is {:?} {:?}, not 8-bit RGB",
            info.color_type, info.bit_depth
        )));
    }
    buf.truncate(info.buffer_size());
    Ok(Rgb {
        width: info.width,
        height: info.height,
        pixels: buf,
    })
}

/// The grid as text, north up: `U` the UAV, `A`, `B`, `*` visited this episode, `.` the rest
/// (3-D grids: the UAV's level; up/down: columns east, lateral positions north), then a line
/// with the step, the return and the last metric.
pub fn ansi(
    world: &World,
    path: &[usize],
    state: usize,
    steps: usize,
    return_: f64,
    metric: f64,
) -> String {
    // (columns, rows, cell of a state as (column, row, layer)).
    let (cols, rows, cell): (usize, usize, CellOf<'_>) = match world {
        World::Grid(g) => {
            let (nx, ny, _) = g.shape();
            (nx, ny, Box::new(move |s| g.cell_of(s)))
        }
        World::Updown(u) => {
            let (nc, nl) = u.shape();
            (
                nc,
                nl,
                Box::new(move |s| {
                    let (c, l) = u.cell_of(s);
                    (c, l, 0)
                }),
            )
        }
    };
    let mut grid = vec![b'.'; cols * rows];
    let (_, _, layer) = cell(state);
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
    let m = world.metric();
    let _ = write!(
        out,
        "step {steps}  return {return_:.4}  state {state}  level {layer}  {} {} {}",
        m.name(),
        if metric.is_finite() {
            format!("{metric:.3}")
        } else {
            "-".into()
        },
        m.unit()
    );
    out.push('\n');
    out
}
