//! The cell machinery the scenarios share (docs/model.md §6-7): the limits of a scenario, its
//! errors, its known model as plain data, the cell geometry (cell size, in-cell offset box,
//! midpoint quadrature, uniform draws that stay in the cell), the per-step metric with its
//! fast paths, and the fitting of the reward to the cells' expected metric.

use crate::reward::{Normalisation, Normaliser, Reward, RewardError, RewardForm};
use crate::scene::{Metric, Scene};
use aru_radio::{A2gModel, PathLossTable};
use rand::{Rng, RngExt};
use serde::Serialize;
use thiserror::Error;

/// Largest number of cells per side.
pub const MAX_CELLS_PER_SIDE: usize = 1000;
/// Largest number of states (cells times levels).
pub const MAX_STATES: usize = 4_000_000;
/// Largest number of altitude levels.
pub const MAX_LEVELS: usize = 64;
/// Largest quadrature order `k` (`k x k` points per cell).
pub const MAX_QUADRATURE: usize = 64;

/// Why a scenario cannot be built from checked parameters: what only the scene decides.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScenarioError {
    /// A or B lies in a blocked cell of the scene file (at every level, in 3-D).
    #[error(
        "{which} cell {cell:?} is blocked: its centre lies outside the area, in a no-fly zone or in a building as high as the flight"
    )]
    Blocked {
        /// `start` or `goal`.
        which: &'static str,
        /// The cell.
        cell: [usize; 2],
    },
    /// No flight from A reaches B around the blocked cells.
    #[error(
        "goal cell {goal:?} cannot be reached from start cell {start:?}: the blocked cells of the scene file cut it off"
    )]
    Unreachable {
        /// A.
        start: [usize; 2],
        /// B.
        goal: [usize; 2],
    },
    /// The expected metric of a state is not finite.
    #[error("the expected {metric} of state {state} is not finite ({value})")]
    NotFinite {
        /// The metric's name.
        metric: &'static str,
        /// The state.
        state: usize,
        /// Its expected value.
        value: f64,
    },
}

impl ScenarioError {
    /// How to fix it, where known.
    pub fn hint(&self) -> Option<&'static str> {
        match self {
            Self::Blocked { .. } => Some("move grid.start or grid.goal, or the zone"),
            Self::Unreachable { .. } => Some("open a gap in the no-fly zones or move grid.goal"),
            Self::NotFinite { .. } => None,
        }
    }
}

/// A scenario's known model, as plain data for the DP solvers: every transition
/// `(s, a, s', probability, expected reward)`. Terminal states have no transitions; every
/// other state has transitions for every action, with probabilities summing to 1.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KnownModel {
    /// Number of states.
    pub num_states: usize,
    /// Number of actions.
    pub num_actions: usize,
    /// The start state.
    pub start: usize,
    /// The terminal (absorbing) states, ascending.
    pub terminal: Vec<usize>,
    /// `(s, a, s', probability, expected reward)`, ordered by `s` then `a`.
    pub transitions: Vec<(usize, usize, usize, f64, f64)>,
    /// What a flight still running at the step limit is charged (a crash; 0: none).
    pub deadline_penalty: f64,
}

impl KnownModel {
    /// The model as an [`aru_rl::FiniteMdp`] starting in `start` (validated there).
    pub fn to_mdp(&self) -> Result<aru_rl::FiniteMdp, aru_rl::MdpError> {
        let transitions = self
            .transitions
            .iter()
            .map(
                |&(state, action, next_state, prob, reward)| aru_rl::Transition {
                    state,
                    action,
                    next_state,
                    prob,
                    reward,
                },
            )
            .collect();
        aru_rl::FiniteMdp::new(
            self.num_states,
            self.num_actions,
            vec![(self.start, 1.0)],
            self.terminal.clone(),
            transitions,
        )
        .map(|m| m.with_deadline_penalty(self.deadline_penalty))
    }
}

/// The geometry shared by the scenarios: cell size, offset box, quadrature points.
#[derive(Debug, Clone)]
pub(crate) struct CellGrid {
    pub nx: usize,
    pub ny: usize,
    pub cell_x_m: f64,
    pub cell_y_m: f64,
    pub half_x_m: f64,
    pub half_y_m: f64,
    /// Offsets `[dx, dy]` of the `k x k` midpoint rule.
    pub points: Vec<[f64; 2]>,
    /// Offsets of a `(k + 1) x (k + 1)` lattice over the closed offset box (edges included):
    /// where the linear form's normalisation samples the metric beside `points`.
    pub box_lattice: Vec<[f64; 2]>,
}

impl CellGrid {
    pub fn new(scene: &Scene, nx: usize, ny: usize, serve_offset_m: f64, k: usize) -> Self {
        let cell_x_m = scene.layout.x_m / nx as f64;
        let cell_y_m = scene.layout.y_m / ny as f64;
        let half_x_m = (cell_x_m / 2.0).min(serve_offset_m);
        let half_y_m = (cell_y_m / 2.0).min(serve_offset_m);
        let mut points = Vec::with_capacity(k * k);
        for j in 0..k {
            for i in 0..k {
                let u = 2.0 * (i as f64 + 0.5) / k as f64 - 1.0;
                let v = 2.0 * (j as f64 + 0.5) / k as f64 - 1.0;
                points.push([u * half_x_m, v * half_y_m]);
            }
        }
        let mut box_lattice = Vec::with_capacity((k + 1) * (k + 1));
        for j in 0..=k {
            for i in 0..=k {
                let u = 2.0 * i as f64 / k as f64 - 1.0;
                let v = 2.0 * j as f64 / k as f64 - 1.0;
                box_lattice.push([u * half_x_m, v * half_y_m]);
            }
        }
        Self {
            nx,
            ny,
            cell_x_m,
            cell_y_m,
            half_x_m,
            half_y_m,
            points,
            box_lattice,
        }
    }

    #[inline]
    pub fn centre_m(&self, ix: usize, iy: usize, altitude_m: f64) -> [f64; 3] {
        [
            (ix as f64 + 0.5) * self.cell_x_m,
            (iy as f64 + 0.5) * self.cell_y_m,
            altitude_m,
        ]
    }

    /// A uniform position in cell `(ix, iy)`: two draws from `rng`, x then y.
    #[inline]
    pub fn draw_m<R: Rng + ?Sized>(
        &self,
        ix: usize,
        iy: usize,
        altitude_m: f64,
        rng: &mut R,
    ) -> [f64; 3] {
        let u: f64 = rng.random();
        let v: f64 = rng.random();
        [self.x_at(ix, u), self.y_at(iy, v), altitude_m]
    }

    /// The x of a draw `u` in `[0, 1)` in column `ix` (monotone in `u`), kept in the
    /// half-open cell `[ix w, (ix + 1) w)`: without the clamp, rounding can put the largest
    /// draw exactly on the right edge, i.e. in the neighbouring cell.
    #[inline]
    pub fn x_at(&self, ix: usize, u: f64) -> f64 {
        let x = (ix as f64 + 0.5) * self.cell_x_m + (2.0 * u - 1.0) * self.half_x_m;
        x.max(ix as f64 * self.cell_x_m)
            .min(((ix + 1) as f64 * self.cell_x_m).next_down())
    }

    /// The y of a draw `v` in `[0, 1)` in row `iy`, as [`CellGrid::x_at`].
    #[inline]
    pub fn y_at(&self, iy: usize, v: f64) -> f64 {
        let y = (iy as f64 + 0.5) * self.cell_y_m + (2.0 * v - 1.0) * self.half_y_m;
        y.max(iy as f64 * self.cell_y_m)
            .min(((iy + 1) as f64 * self.cell_y_m).next_down())
    }

    /// The cell edges along x and y, m: `nx + 1` and `ny + 1` values from 0.
    pub fn edges_m(&self) -> (Vec<f64>, Vec<f64>) {
        (
            (0..=self.nx).map(|i| i as f64 * self.cell_x_m).collect(),
            (0..=self.ny).map(|i| i as f64 * self.cell_y_m).collect(),
        )
    }

    /// The midpoint-rule mean of `f(position)` over the cell's offset box.
    pub fn mean<F: Fn([f64; 3]) -> f64>(&self, centre: [f64; 3], f: F) -> f64 {
        let s: f64 = self
            .points
            .iter()
            .map(|d| f([centre[0] + d[0], centre[1] + d[1], centre[2]]))
            .sum();
        s / self.points.len() as f64
    }
}

/// The largest uniform `f64` draw in `[0, 1)`: rand takes 53 random bits times `2^-53`.
pub(crate) const U_MAX: f64 = 1.0 - f64::EPSILON / 2.0;

/// No fixed sub-region: the cell's reachable positions span several.
pub(crate) const NO_SUBREGION: usize = usize::MAX;

/// No path-loss table for a cell (the exact formula is used).
pub(crate) const NO_TABLE: u32 = u32::MAX;

/// Largest number of path-loss tables of one scenario (distinct access models and cluster
/// heights times altitude levels); beyond it the exact formula is used everywhere.
const MAX_TABLES: usize = 512;

/// A fast cell's tabulated path: its cluster's horizontal position and the first of its
/// tables (one per altitude level, consecutive).
#[derive(Debug, Clone, Copy)]
pub(crate) struct TabulatedCell {
    pub(crate) cluster_xy_m: [f64; 2],
    pub(crate) first_table: u32,
}

/// The metric at a drawn position, with a fast path for `access-pl` (and, with orthogonal access
/// and the probabilistic LoS, for `e2e-rate`: the same access loss, the fronthaul loss from
/// [`CellMetric::fronthaul_tables`], the rate from [`aru_radio::RateTable`]): when every position a
/// cell can draw lies in one sub-region (checked at the extreme draws, `u = 0` and
/// `u = U_MAX`, as the position is monotone in the draw and the sub-region lookup monotone in
/// the position), that sub-region's access path loss is evaluated directly, skipping the
/// lookup. The value is bit-identical to `scene.metric(metric, position)`.
///
/// With path-loss tables on, such a cell evaluates instead a [`PathLossTable`] of its
/// sub-region's access model at the level's height above the cluster, one table per distinct
/// (access model, cluster height, altitude level), sized to the farthest position any of its
/// cells can draw from its cluster: within [`PathLossTable::MAX_ERROR_DB`] of the scene's
/// value, with no transcendental call.
#[derive(Debug, Clone)]
pub(crate) struct CellMetric {
    pub(crate) metric: Metric,
    /// Per cell (`iy * nx + ix`): the sub-region, or `NO_SUBREGION`; empty unless `access-pl`
    /// or the `e2e-rate` fast path (orthogonal access, probabilistic LoS).
    pub(crate) subregion: std::sync::Arc<[usize]>,
    /// Per cell, when tables are on: the tabulated path (`first_table` `NO_TABLE` if none).
    pub(crate) tabulated: std::sync::Arc<[TabulatedCell]>,
    /// The tables, `levels` consecutive ones per (access model, cluster height). Shared
    /// between clones (they are read-only): N copies of an environment stepped side by side,
    /// as the Python vector env does, read one set of tables instead of N.
    pub(crate) tables: std::sync::Arc<[PathLossTable]>,
    /// With geometric LoS: per (cell, level) the buildings that can block a link from the
    /// served cluster to any position the cell draws (see [`GeoCandidates`]).
    pub(crate) geo: Option<std::sync::Arc<GeoCandidates>>,
    /// `e2e-rate` with tables on and no fronthaul rate map: the fronthaul path loss to every
    /// tower, one table per (tower, altitude level) at index `tower * levels + level`; empty
    /// when any cannot be built (the exact formula is used).
    pub(crate) fronthaul_tables: std::sync::Arc<[PathLossTable]>,
    /// The altitude levels (the tables' second index).
    pub(crate) levels: usize,
}

/// The per-cell table of geometric LoS: for cell `c` at level `l` (index `c * levels + l`)
/// the buildings `ids[offsets[k]..offsets[k + 1]]` whose bounding box meets the box spanned by
/// the served cluster and the cell's draw box, with a roof above the lower end. A step tests
/// only those (most cells: none), so the LoS is exact and costs what the buildings near the
/// cell cost.
#[derive(Debug, Clone)]
pub(crate) struct GeoCandidates {
    levels: usize,
    offsets: Vec<u32>,
    ids: Vec<u32>,
    /// Each building's bounding box `[x_lo, y_lo, x_hi, y_hi]`, by building index: a step
    /// skips a candidate whose box misses the segment's.
    boxes: Vec<[f64; 4]>,
}

impl CellMetric {
    /// `heights_m` are the altitude levels (the `level` of [`CellMetric::at`] indexes them).
    pub fn new(
        scene: &Scene,
        grid: &CellGrid,
        metric: Metric,
        heights_m: &[f64],
        path_loss_table: bool,
    ) -> Self {
        let mut subregion = Vec::new();
        // The end-to-end rate's fast path needs the access SNR from one path loss (orthogonal
        // access) and the fronthaul without buildings in the way.
        let e2e_fast =
            metric == Metric::E2eRate && scene.orthogonal_access() && !scene.geometric_los();
        if metric == Metric::AccessPl || e2e_fast {
            let l = &scene.layout;
            for iy in 0..grid.ny {
                for ix in 0..grid.nx {
                    let lo = l.subregion_at(grid.x_at(ix, 0.0), grid.y_at(iy, 0.0));
                    let hi = l.subregion_at(grid.x_at(ix, U_MAX), grid.y_at(iy, U_MAX));
                    subregion.push(if lo == hi { lo } else { NO_SUBREGION });
                }
            }
        }
        let geo = match scene.city() {
            Some(city) if scene.geometric_los() && !subregion.is_empty() => {
                let mut offsets = vec![0u32];
                let mut ids = Vec::new();
                for (cell, &s) in subregion.iter().enumerate() {
                    let (ix, iy) = (cell % grid.nx, cell / grid.nx);
                    for &h in heights_m {
                        if s != NO_SUBREGION {
                            let c = scene.layout.served_cluster_m(s);
                            let (x0, x1) = (grid.x_at(ix, 0.0), grid.x_at(ix, U_MAX));
                            let (y0, y1) = (grid.y_at(iy, 0.0), grid.y_at(iy, U_MAX));
                            ids.extend(city.candidates_in(
                                [x0.min(c[0]), y0.min(c[1])],
                                [x1.max(c[0]), y1.max(c[1])],
                                h.min(c[2]),
                            ));
                        }
                        offsets.push(ids.len() as u32);
                    }
                }
                Some(std::sync::Arc::new(GeoCandidates {
                    levels: heights_m.len(),
                    offsets,
                    ids,
                    boxes: (0..city.num_buildings())
                        .map(|i| city.bounding_box(i))
                        .collect(),
                }))
            }
            _ => None,
        };
        let (tabulated, tables) = if path_loss_table && !subregion.is_empty() {
            // With geometric LoS the tables hold the free-space part alone (an environment
            // without excess loss); a step adds eta_LoS or eta_NLoS.
            let free_space = geo.is_some();
            Self::tabulate(scene, grid, &subregion, heights_m, |s| {
                let m = *scene.access_model(s);
                if free_space {
                    A2gModel::new(
                        aru_radio::Environment {
                            eta_los_db: 0.0,
                            eta_nlos_db: 0.0,
                            ..m.env
                        },
                        m.fc_hz,
                        m.los,
                    )
                } else {
                    m
                }
            })
        } else {
            (Vec::new(), Vec::new())
        };
        let fronthaul_tables = if e2e_fast && path_loss_table && scene.fronthaul_map().is_none() {
            Self::tabulate_fronthaul(scene, heights_m)
        } else {
            Vec::new()
        };
        Self {
            metric,
            subregion: subregion.into(),
            tabulated: tabulated.into(),
            tables: tables.into(),
            geo,
            fronthaul_tables: fronthaul_tables.into(),
            levels: heights_m.len(),
        }
    }

    /// One fronthaul table per (tower, altitude level), each to the area's farthest corner
    /// from its tower (plus 1 % and 1 m); empty if one cannot be built (a level at a tower's
    /// height) or there would be too many.
    fn tabulate_fronthaul(scene: &Scene, heights_m: &[f64]) -> Vec<PathLossTable> {
        let l = &scene.layout;
        if l.towers_m.len() * heights_m.len() > MAX_TABLES {
            return Vec::new();
        }
        let model = *scene.fronthaul_model();
        let mut out = Vec::with_capacity(l.towers_m.len() * heights_m.len());
        for t in &l.towers_m {
            let dx = t[0].abs().max((l.x_m - t[0]).abs());
            let dy = t[1].abs().max((l.y_m - t[1]).abs());
            let max_m = (dx * dx + dy * dy).sqrt() * 1.01 + 1.0;
            for h in heights_m {
                match PathLossTable::new(&model, h - t[2], max_m) {
                    Ok(table) => out.push(table),
                    Err(_) => return Vec::new(),
                }
            }
        }
        out
    }

    /// The fronthaul path loss at `position` (altitude level `level`): the lowest over the
    /// towers, from the tables where there are some.
    #[inline]
    fn fronthaul_pl_db(&self, scene: &Scene, level: usize, position: [f64; 3]) -> f64 {
        if self.fronthaul_tables.is_empty() {
            return scene.fronthaul(position).1;
        }
        let mut best = f64::INFINITY;
        for (j, t) in scene.layout.towers_m.iter().enumerate() {
            let dx = position[0] - t[0];
            let dy = position[1] - t[1];
            let pl =
                self.fronthaul_tables[j * self.levels + level].path_loss_db_sq(dx * dx + dy * dy);
            if pl < best {
                best = pl;
            }
        }
        best
    }

    /// The tables of the fast cells: classes of equal (access model, cluster height), each
    /// sized to the farthest reachable horizontal distance of its cells (plus 1 % and 1 m).
    fn tabulate(
        scene: &Scene,
        grid: &CellGrid,
        subregion: &[usize],
        heights_m: &[f64],
        model_of: impl Fn(usize) -> A2gModel,
    ) -> (Vec<TabulatedCell>, Vec<PathLossTable>) {
        let mut classes: Vec<(A2gModel, f64, f64)> = Vec::new();
        let mut class_of = vec![usize::MAX; subregion.len()];
        for (cell, &s) in subregion.iter().enumerate() {
            if s == NO_SUBREGION {
                continue;
            }
            let (ix, iy) = (cell % grid.nx, cell / grid.nx);
            let c = scene.layout.served_cluster_m(s);
            let far = |lo: f64, hi: f64, at: f64| (lo - at).abs().max((hi - at).abs());
            let dx = far(grid.x_at(ix, 0.0), grid.x_at(ix, U_MAX), c[0]);
            let dy = far(grid.y_at(iy, 0.0), grid.y_at(iy, U_MAX), c[1]);
            let reach_m = (dx * dx + dy * dy).sqrt();
            let model = model_of(s);
            let k = match classes.iter().position(|e| e.0 == model && e.1 == c[2]) {
                Some(k) => k,
                None => {
                    classes.push((model, c[2], 0.0));
                    classes.len() - 1
                }
            };
            classes[k].2 = classes[k].2.max(reach_m);
            class_of[cell] = k;
        }
        if classes.len() * heights_m.len() > MAX_TABLES {
            return (Vec::new(), Vec::new());
        }
        // Per class: its first table, or NO_TABLE when a height cannot be tabulated (the
        // UAV at the nodes' height).
        let mut tables = Vec::with_capacity(classes.len() * heights_m.len());
        let mut first = Vec::with_capacity(classes.len());
        for &(model, ground_z_m, reach_m) in &classes {
            let max_m = reach_m * 1.01 + 1.0;
            let built: Result<Vec<_>, _> = heights_m
                .iter()
                .map(|h| PathLossTable::new(&model, h - ground_z_m, max_m))
                .collect();
            match built {
                Ok(t) => {
                    first.push(tables.len() as u32);
                    tables.extend(t);
                }
                Err(_) => first.push(NO_TABLE),
            }
        }
        let tabulated = subregion
            .iter()
            .zip(&class_of)
            .map(|(&s, &k)| match s {
                NO_SUBREGION => TabulatedCell {
                    cluster_xy_m: [0.0; 2],
                    first_table: NO_TABLE,
                },
                _ => {
                    let c = scene.layout.served_cluster_m(s);
                    TabulatedCell {
                        cluster_xy_m: [c[0], c[1]],
                        first_table: first[k],
                    }
                }
            })
            .collect();
        (tabulated, tables)
    }

    /// The metric at `position`, drawn in cell `cell = iy * nx + ix` at altitude level `level`.
    #[inline]
    pub fn at(&self, scene: &Scene, cell: usize, level: usize, position: [f64; 3]) -> f64 {
        if self.metric == Metric::E2eRate {
            return match self.subregion.get(cell) {
                Some(&s) if s != NO_SUBREGION => {
                    let access = self.access_pl_db(scene, cell, level, position);
                    let fronthaul = match scene.fronthaul_map() {
                        Some(_) => 0.0,
                        None => self.fronthaul_pl_db(scene, level, position),
                    };
                    scene.e2e_rate_given_pl(position, s, access, fronthaul)
                }
                _ => scene.metric(self.metric, position),
            };
        }
        self.access_pl_db(scene, cell, level, position)
    }

    /// The access path loss at `position` in `cell` (fast where the cell has one
    /// sub-region), or for a metric other than these two, the scene's metric.
    #[inline]
    fn access_pl_db(&self, scene: &Scene, cell: usize, level: usize, position: [f64; 3]) -> f64 {
        if let (Some(g), Some(city), Some(&s)) = (&self.geo, scene.city(), self.subregion.get(cell))
            && s != NO_SUBREGION
        {
            let c = scene.layout.served_cluster_m(s);
            let k = cell * g.levels + level;
            let ids = &g.ids[g.offsets[k] as usize..g.offsets[k + 1] as usize];
            let (x0, x1) = (position[0].min(c[0]), position[0].max(c[0]));
            let (y0, y1) = (position[1].min(c[1]), position[1].max(c[1]));
            let los = ids.iter().all(|&b| {
                let bb = g.boxes[b as usize];
                bb[0] > x1
                    || bb[2] < x0
                    || bb[1] > y1
                    || bb[3] < y0
                    || !city.blocks(b as usize, position, c)
            });
            let m = scene.access_model(s);
            if let Some(t) = self.tabulated.get(cell)
                && t.first_table != NO_TABLE
            {
                let dx = position[0] - c[0];
                let dy = position[1] - c[1];
                let eta = if los {
                    m.env.eta_los_db
                } else {
                    m.env.eta_nlos_db
                };
                return self.tables[t.first_table as usize + level]
                    .path_loss_db_sq(dx * dx + dy * dy)
                    + eta;
            }
            return m.path_loss_given_los_db(position, c, los);
        }
        if let Some(t) = self.tabulated.get(cell)
            && t.first_table != NO_TABLE
        {
            let dx = position[0] - t.cluster_xy_m[0];
            let dy = position[1] - t.cluster_xy_m[1];
            return self.tables[t.first_table as usize + level].path_loss_db_sq(dx * dx + dy * dy);
        }
        if let Some(&s) = self.subregion.get(cell)
            && s != NO_SUBREGION
        {
            scene
                .access_model(s)
                .path_loss_db(position, scene.layout.served_cluster_m(s))
        } else {
            scene.metric(self.metric, position)
        }
    }
}

/// Fits the normaliser to `values` (the expected metric of every cell for the paper's forms,
/// the metric at every sampled position for the linear form) and gives the reward function.
pub(crate) fn fit_reward(
    metric: Metric,
    form: RewardForm,
    normalisation: Normalisation,
    link_weight: f64,
    values: &[f64],
) -> Result<Reward, ScenarioError> {
    let normaliser = Normaliser::new(normalisation, values).map_err(|e| match e {
        RewardError::NotFinite { cell, value } => ScenarioError::NotFinite {
            metric: metric.name(),
            state: cell,
            value,
        },
        RewardError::Empty => ScenarioError::NotFinite {
            metric: metric.name(),
            state: 0,
            value: f64::NAN,
        },
    })?;
    Ok(match form {
        RewardForm::Linear => Reward {
            form,
            normaliser: normaliser.without_floor(),
            link_weight,
            higher_is_better: metric.higher_is_better(),
        },
        _ => Reward::new(form, normaliser),
    })
}

/// The reward's configuration shared by the scenarios: metric, form, normalisation, weight.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RewardConfig {
    pub metric: Metric,
    pub form: RewardForm,
    pub normalisation: Normalisation,
    pub link_weight: f64,
}

/// The per-state expected metric (midpoint quadrature over each state's cell), the reward
/// function fitted to it (the linear form: to the metric at every quadrature point and on a
/// `(k + 1) x (k + 1)` lattice of each cell's closed offset box, its edges and corners
/// included, so a drawn position is clamped only where the metric peaks between lattice
/// points), and the per-state expected reward: shared by both scenarios.
pub(crate) fn expected_fields(
    scene: &Scene,
    grid: &CellGrid,
    states: usize,
    centre: impl Fn(usize) -> [f64; 3],
    rc: RewardConfig,
) -> Result<(Vec<f64>, Reward, Vec<f64>), ScenarioError> {
    let metric = rc.metric;
    let expected_metric: Vec<f64> = (0..states)
        .map(|s| grid.mean(centre(s), |p| scene.metric(metric, p)))
        .collect();
    let reward = if rc.form == RewardForm::Linear {
        // Per state its smallest and largest sampled value: the fit needs only the extremes.
        let mut extremes = Vec::with_capacity(2 * states);
        for s in 0..states {
            let c = centre(s);
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            let mut see = |v: f64| {
                // A NaN stays visible to the fit (it refuses it, naming the state).
                if v.is_nan() {
                    lo = f64::NAN;
                } else if !lo.is_nan() {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            };
            for d in grid.points.iter().chain(grid.box_lattice.iter()) {
                see(scene.metric(metric, [c[0] + d[0], c[1] + d[1], c[2]]));
            }
            extremes.push(lo);
            extremes.push(if lo.is_nan() { f64::NAN } else { hi });
        }
        fit_reward(metric, rc.form, rc.normalisation, rc.link_weight, &extremes).map_err(|e| {
            match e {
                ScenarioError::NotFinite {
                    metric,
                    state,
                    value,
                } => ScenarioError::NotFinite {
                    metric,
                    state: state / 2,
                    value,
                },
                e => e,
            }
        })?
    } else {
        fit_reward(
            metric,
            rc.form,
            rc.normalisation,
            rc.link_weight,
            &expected_metric,
        )?
    };
    let expected_reward: Vec<f64> = (0..states)
        .map(|s| grid.mean(centre(s), |p| reward.of(scene.metric(metric, p))))
        .collect();
    Ok((expected_metric, reward, expected_reward))
}

/// The energy cost of a step under the `markov` rule (docs/model.md §6): the step's energy
/// over the energy of one horizontal move of the mean cell side `l = (cell_x + cell_y) / 2`
/// at cruise speed, times the energy weight. A horizontal move along x costs
/// `weight cell_x / l`; a step that goes nowhere (a bump into the boundary) hovers for `l / V`
/// and costs `weight P(0) / P(V)`; a climb of `dh` costs `weight (W dh + P(0) dh / v_climb) /
/// E_ref`, a descent `weight P(0) dh / v_climb / E_ref`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnergyCost {
    /// The power model.
    pub power: crate::energy::PowerModel,
    /// Cruise speed, m/s.
    pub speed_mps: f64,
    /// The energy weight.
    pub weight: f64,
    /// `E_ref = P(V) l / V`, J.
    pub ref_energy_j: f64,
    /// The time of one step, `l / V`, s (a bump hovers that long).
    pub step_time_s: f64,
}

impl EnergyCost {
    /// The cost of steps between cells of `cell_x_m x cell_y_m`.
    pub fn new(
        power: crate::energy::PowerModel,
        speed_mps: f64,
        weight: f64,
        cell_x_m: f64,
        cell_y_m: f64,
    ) -> Self {
        let l = 0.5 * (cell_x_m + cell_y_m);
        Self {
            power,
            speed_mps,
            weight,
            ref_energy_j: power.power_w(speed_mps) * l / speed_mps,
            step_time_s: l / speed_mps,
        }
    }

    /// The cost of a step from the centre `a` to the centre `b` (`[x_m, y_m, h_m]`).
    pub fn of(&self, a: [f64; 3], b: [f64; 3]) -> f64 {
        let (e, _) = self
            .power
            .step_energy_j(a, b, self.speed_mps, self.step_time_s);
        self.weight * e / self.ref_energy_j
    }
}
