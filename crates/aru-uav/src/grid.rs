//! Scenario 1: the gridworld from A to B (docs/model.md §6, paper Fig. 1).
//!
//! The area of the [`Scene`] is cut into `cells_x x cells_y` cells (by default one per
//! sub-region, 5 x 5) at one or more altitude levels. The state is the UAV's cell.
//!
//! * **State index**: `(level * cells_y + iy) * cells_x + ix`, `ix` along x (east), `iy` along
//!   y (north), `level` indexing [`GridSpec::altitudes_m`]. [`GridWorld::state_of`] and
//!   [`GridWorld::cell_of`] convert; [`GridWorld::cell_centre_m`] gives the centre in metres.
//! * **Actions**: [`NORTH`] = 0 (+y), [`SOUTH`] = 1 (-y), [`EAST`] = 2 (+x), [`WEST`] = 3 (-x),
//!   and with several altitude levels (the 3-D option) [`UP`] = 4, [`DOWN`] = 5. A move into
//!   the boundary, into a blocked cell (or an action number out of range) leaves the UAV in
//!   place: a bump.
//! * **Hover** (`grid.hover_action = true`): one more action, [`GridWorld::hover_action`]
//!   (4 in 2-D, 6 in 3-D), that stays in place at the bump's cost (the hover energy of one
//!   step); the moves that would bump are then masked ([`Env::legal_actions`]: not offered),
//!   so hovering is an explicit, always legal choice in every cell, not only at an edge. A
//!   masked bump stepped anyway is that same hover. Off by default (the paper's action set).
//! * **Blocked cells** (a scene file, [`Scene::city`]): a cell is blocked at a level when its
//!   centre lies outside the area, in a no-fly zone, or in a building at least as high as the
//!   level ([`aru_scene::Scene::blocked_cells`]). A and B must be free and B reachable from A.
//!   Every distance to B (the penalty rule's "closer", the shortest flight) is then the BFS
//!   distance over the free cells, which is the Manhattan distance without blocked cells. The
//!   known model is built from the same transition function, so DP's optimum stays exact.
//! * **Position and reward**: every step draws the UAV's horizontal position uniformly in its
//!   new cell, within `min(cell/2, serve_offset_m)` of the centre on each axis (at 5 x 5 over
//!   400 m: the paper's `[-40, 40]`), at the level's altitude, and the reward is
//!   `form(normalise(scene.metric(metric, position)))`, evaluated afresh at every step. The
//!   position stays in the half-open cell (a draw that rounds onto the far edge is moved one
//!   ulp back), and for `access-pl` a cell whose positions all lie in one sub-region
//!   evaluates that sub-region's path loss directly: bit-identical without the lookup, or,
//!   with [`GridSpec::path_loss_table`] on, through a [`PathLossTable`] of that sub-region's
//!   access model at the level's altitude (within [`PathLossTable::MAX_ERROR_DB`] dB, no
//!   transcendental call). Either way a step makes the same two draws.
//! * **Penalty rule** (when on): the reward is `-1` unless the step reaches a cell not yet
//!   visited in this episode, or one strictly closer to B in horizontal distance (in cells,
//!   BFS around blocked cells). In 3-D a visited cell is a `(cell, level)` state, but the distance ignores levels:
//!   an up/down move is never "closer", only possibly new. Visits are per-state epoch stamps,
//!   so the rule costs O(1) per step and nothing per episode.
//! * **Ends**: terminated on reaching B's cell (at any level in 3-D); truncated (not
//!   terminated) after `max_steps` steps, `0` meaning `4 N^2` with `N = max(cells_x, cells_y)`.
//!
//! The **expected metric** of a cell is a `k x k` midpoint rule over the in-cell offset square
//! (deterministic, no RNG); the [`Normaliser`] is fitted to those values, and the **expected
//! reward** of a cell is the same rule applied to the reward. The cell-state
//! [`GridWorld::known_model`] cannot hold the visited set, so its reward reads the penalty rule
//! as Markov: a move earns the expected reward of the new cell if it gets strictly closer to B,
//! else `-1` (the true environment also rewards first visits). Without the penalty rule the
//! known model is exact in expectation.

use crate::cells::{
    CellGrid, CellMetric, EnergyCost, KnownModel, MAX_CELLS_PER_SIDE, MAX_LEVELS, MAX_QUADRATURE,
    MAX_STATES, RewardConfig, ScenarioError, expected_fields,
};
use crate::energy::PowerModel;
use crate::reward::{Normalisation, Reward, RewardForm, RewardRule};
use crate::scene::{Metric, Scene};
use crate::uav::UavFlight;
use aru_params::{Checks, FieldError, Section, resolve_index};
use aru_rl::{Env, Step};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Action `north`: `+y`.
pub const NORTH: usize = 0;
/// Action `south`: `-y`.
pub const SOUTH: usize = 1;
/// Action `east`: `+x`.
pub const EAST: usize = 2;
/// Action `west`: `-x`.
pub const WEST: usize = 3;
/// Action `up`: next altitude level (3-D option only).
pub const UP: usize = 4;
/// Action `down`: previous altitude level (3-D option only).
pub const DOWN: usize = 5;
/// Action names, indexed by action number.
pub const ACTION_NAMES: [&str; 6] = ["north", "south", "east", "west", "up", "down"];
/// Action names with `grid.hover_action` in 2-D (hover = 4).
pub const ACTION_NAMES_HOVER_2D: [&str; 5] = ["north", "south", "east", "west", "hover"];
/// Action names with `grid.hover_action` in 3-D (hover = 6).
pub const ACTION_NAMES_HOVER_3D: [&str; 7] =
    ["north", "south", "east", "west", "up", "down", "hover"];

/// `[grid]`: scenario 1 as configured (A and B may count from the far edge). Its
/// [`Section::check`] gives the [`GridChecked`] that [`GridSpec::new`] builds from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridParams {
    /// Cells along x.
    pub cells_x: usize,
    /// Cells along y.
    pub cells_y: usize,
    /// A, `[ix, iy]`, negative indices counting from the far edge.
    pub start: [i64; 2],
    /// B, as `start`.
    pub goal: [i64; 2],
    /// Link metric of the reward.
    pub metric: Metric,
    /// Reward form.
    pub reward: RewardForm,
    /// Normalisation of the metric.
    pub normalisation: Normalisation,
    /// How a step is rewarded.
    pub reward_rule: RewardRule,
    /// `markov`: the weight of the step's energy cost.
    pub energy_weight: f64,
    /// `markov`: the reward for reaching B.
    pub landing_bonus: f64,
    /// The linear form's link weight `rho`: the reward of the best link (0 for the worst).
    pub link_weight: f64,
    /// `markov`: what reaching the step limit without landing costs (a crash).
    pub crash_penalty: CrashPenalty,
    /// Step limit; 0 means `4 N^2`.
    pub max_steps: usize,
    /// Altitude levels, m (empty: 2-D at `uav.altitude_m`; within the UAV's altitude range,
    /// a rule with `[uav]`).
    pub altitude_levels_m: Vec<f64>,
    /// Midpoint-rule points per cell side.
    pub quadrature: usize,
    /// Per-step `access-pl` through a path-loss table.
    pub path_loss_table: bool,
    /// An explicit hover action (bumps then masked).
    pub hover_action: bool,
}

/// What a flight that reaches the step limit without landing is charged (the `markov` rule):
/// `"auto"` (larger than any landing flight's cost, so no flight that does not land is ever
/// optimal: the step limit times the largest step cost plus the largest link reward, plus the
/// landing bonus's magnitude) or a number (0: no crash, the flight is simply cut).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum CrashPenalty {
    /// `"auto"`.
    Auto(AutoTag),
    /// A fixed penalty.
    Value(f64),
}

/// The word `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AutoTag {
    /// `auto`.
    Auto,
}

impl CrashPenalty {
    /// The automatic penalty.
    pub const AUTO: CrashPenalty = CrashPenalty::Auto(AutoTag::Auto);
}

/// A checked `[grid]`: every field in range, A and B resolved to cells of the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct GridChecked {
    params: GridParams,
    start: [usize; 2],
    goal: [usize; 2],
}

impl GridChecked {
    /// The parameters as configured.
    pub fn params(&self) -> &GridParams {
        &self.params
    }
    /// A, resolved to `[ix, iy]`.
    pub fn start(&self) -> [usize; 2] {
        self.start
    }
    /// B, resolved to `[ix, iy]`.
    pub fn goal(&self) -> [usize; 2] {
        self.goal
    }

    /// The rules of a 2-D grid over a scene file (`scene` named `name` in messages), flown at
    /// `altitude_m`: A and B on free cells, B reachable from A around the blocked ones (the
    /// BFS the gridworld measures its distances with). Fields `start`, `goal`.
    pub fn check_on_scene(
        &self,
        scene: &aru_scene::Scene,
        altitude_m: f64,
        name: &str,
    ) -> Vec<FieldError> {
        let mut c = Checks::new();
        let (nx, ny) = (self.params.cells_x, self.params.cells_y);
        let blocked = scene.blocked_cells(nx, ny, altitude_m);
        let at = |cell: [usize; 2]| blocked[cell[1] * nx + cell[0]];
        for (field, cell) in [("start", self.start), ("goal", self.goal)] {
            if at(cell) {
                c.push_hint(
                    field,
                    format!(
                        "cell {cell:?} is blocked in {name}: its centre lies outside the area, in a no-fly zone or in a building as high as the flight"
                    ),
                    "move it to a free cell, or move the zone",
                );
            }
        }
        if c.is_ok()
            && bfs_level(nx, ny, &blocked, self.goal)[self.start[1] * nx + self.start[0]]
                == u32::MAX
        {
            c.push_hint(
                "goal",
                format!(
                    "cell {:?} cannot be reached from grid.start {:?} around the blocked cells of {name}",
                    self.goal, self.start
                ),
                "open a gap in the no-fly zones or move grid.goal",
            );
        }
        c.into_errors()
    }
}

impl Section for GridParams {
    type Checked = GridChecked;
    fn check(&self) -> Result<GridChecked, Vec<FieldError>> {
        let mut c = Checks::new();
        c.count("cells_x", self.cells_x, 2, MAX_CELLS_PER_SIDE);
        c.count("cells_y", self.cells_y, 2, MAX_CELLS_PER_SIDE);
        let (nx, ny) = (self.cells_x, self.cells_y);
        // A and B are resolved only on a grid of a valid size (else every message would
        // repeat the size's problem).
        let sized = c.is_ok();
        let cell = |c: &mut Checks, field: &str, v: [i64; 2]| -> Option<[usize; 2]> {
            if !sized {
                return None;
            }
            match (resolve_index(v[0], nx), resolve_index(v[1], ny)) {
                (Some(x), Some(y)) => Some([x, y]),
                _ => {
                    c.push(
                        field,
                        format!(
                            "{v:?} is outside the {nx} x {ny} grid; allowed -{nx} to {} for ix, -{ny} to {} for iy",
                            nx as i64 - 1,
                            ny as i64 - 1
                        ),
                    );
                    None
                }
            }
        };
        let start = cell(&mut c, "start", self.start);
        let goal = cell(&mut c, "goal", self.goal);
        if let (Some(a), Some(b)) = (start, goal)
            && a == b
        {
            c.push_hint(
                "goal",
                format!(
                    "{:?} is grid.start's cell {a:?}: the episode would end before it begins",
                    self.goal
                ),
                "move B, e.g. --set grid.goal=[-1,-1]",
            );
        }
        if self.metric == Metric::Objective {
            c.push(
                "metric",
                "`objective` cannot be a reward (it is NaN where infeasible); allowed: access-pl, fronthaul-pl, sinr, e2e-rate".into(),
            );
        }
        c.count("max_steps", self.max_steps, 0, 1_000_000_000);
        let levels = self.altitude_levels_m.len().max(1);
        let states = nx.saturating_mul(ny).saturating_mul(levels);
        if sized && states > MAX_STATES {
            c.push(
                "cells_x",
                format!(
                    "{nx} x {ny} cells x {levels} levels = {states} states; allowed at most {MAX_STATES}"
                ),
            );
        }
        check_levels(&mut c, "altitude_levels_m", &self.altitude_levels_m);
        if self.altitude_levels_m.len() == 1 {
            c.push(
                "altitude_levels_m",
                "give none (2-D at uav.altitude_m) or at least two levels (3-D)".into(),
            );
        }
        c.count("quadrature", self.quadrature, 0, MAX_QUADRATURE);
        c.range("energy_weight", self.energy_weight, 0.0, 1.0e6, "");
        c.range("landing_bonus", self.landing_bonus, -1.0e6, 1.0e6, "");
        c.range("link_weight", self.link_weight, 0.0, 1.0e6, "");
        if let CrashPenalty::Value(v) = self.crash_penalty {
            c.range("crash_penalty", v, 0.0, 1.0e12, " or \"auto\"");
        }
        let params = self.clone();
        match (start, goal) {
            (Some(start), Some(goal)) => c.finish(|| GridChecked {
                params,
                start,
                goal,
            }),
            _ => Err(c.into_errors()),
        }
    }
}

/// The rules of a list of altitude levels within one section: strictly increasing, at most
/// [`MAX_LEVELS`] (their range is a rule with `[uav]`).
pub(crate) fn check_levels(c: &mut Checks, field: &str, levels_m: &[f64]) {
    if levels_m.windows(2).any(|w| w[1] <= w[0]) {
        c.push(field, "levels must be strictly increasing".into());
    }
    if levels_m.len() > MAX_LEVELS {
        c.push(
            field,
            format!("{} levels; allowed at most {MAX_LEVELS}", levels_m.len()),
        );
    }
}

/// Parameters of the gridworld: a checked `[grid]` with the UAV's flight. Built only by
/// [`GridSpec::new`], so [`GridWorld::new`] checks nothing again.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct GridSpec {
    /// Cells along x.
    pub cells_x: usize,
    /// Cells along y.
    pub cells_y: usize,
    /// A: start cell `[ix, iy]`.
    pub start: [usize; 2],
    /// Start altitude level (index into `altitudes_m`).
    pub start_level: usize,
    /// B: goal cell `[ix, iy]` (any level).
    pub goal: [usize; 2],
    /// The link metric behind the reward.
    pub metric: Metric,
    /// Reward form.
    pub reward: RewardForm,
    /// Normalisation of the metric.
    pub normalisation: Normalisation,
    /// How a step is rewarded.
    pub rule: RewardRule,
    /// `markov`: the weight of the step's energy cost (1 = one horizontal move).
    pub energy_weight: f64,
    /// `markov`: the reward for reaching B.
    pub landing_bonus: f64,
    /// The linear form's link weight.
    pub link_weight: f64,
    /// `markov`: the crash penalty at the step limit without landing.
    pub crash_penalty: CrashPenalty,
    /// The power model behind the energy costs and the flight energy.
    pub power: PowerModel,
    /// Cruise speed, m/s.
    pub speed_mps: f64,
    /// Step limit per episode; `0` means `4 N^2`, `N = max(cells_x, cells_y)`.
    pub max_steps: usize,
    /// Altitude levels, m: one = 2-D at that altitude, several = the 3-D option.
    pub altitudes_m: Vec<f64>,
    /// Half-width of the in-cell position offset, m (capped at half the cell).
    pub serve_offset_m: f64,
    /// Quadrature order `k`: the expected metric of a cell averages `k x k` midpoints.
    pub quadrature: usize,
    /// `access-pl` per step through a [`PathLossTable`] (within
    /// [`PathLossTable::MAX_ERROR_DB`] of the exact value) instead of the exact formula.
    pub path_loss_table: bool,
    /// An explicit hover action after the moves; the moves that would bump are masked.
    pub hover_action: bool,
}

impl GridSpec {
    /// States and actions: cells times levels, and 4 moves (6 in 3-D), plus hover.
    pub fn states_actions(&self) -> (u64, u64) {
        let levels = self.altitudes_m.len().max(1) as u64;
        let cells = (self.cells_x as u64).saturating_mul(self.cells_y as u64);
        let moves = if levels > 1 { 6 } else { 4 };
        (
            cells.saturating_mul(levels),
            moves + u64::from(self.hover_action),
        )
    }

    /// The gridworld of a checked `[grid]` flown by `uav`: 2-D at `uav.altitude_m` without
    /// levels; in 3-D, A at the level closest to `uav.altitude_m`.
    pub fn new(grid: &GridChecked, uav: &UavFlight) -> Self {
        let g = &grid.params;
        let altitudes_m = if g.altitude_levels_m.is_empty() {
            vec![uav.altitude_m]
        } else {
            g.altitude_levels_m.clone()
        };
        let start_level = altitudes_m
            .iter()
            .enumerate()
            .min_by(|a, b| {
                (a.1 - uav.altitude_m)
                    .abs()
                    .total_cmp(&(b.1 - uav.altitude_m).abs())
            })
            .map(|(i, _)| i)
            .unwrap_or(0);
        Self {
            cells_x: g.cells_x,
            cells_y: g.cells_y,
            start: grid.start,
            start_level,
            goal: grid.goal,
            metric: g.metric,
            reward: g.reward,
            normalisation: g.normalisation,
            rule: g.reward_rule,
            energy_weight: g.energy_weight,
            landing_bonus: g.landing_bonus,
            link_weight: g.link_weight,
            crash_penalty: g.crash_penalty,
            power: uav.power,
            speed_mps: uav.speed_mps,
            max_steps: g.max_steps,
            altitudes_m,
            serve_offset_m: uav.serve_offset_m,
            quadrature: auto_quadrature(g.quadrature, g.cells_x, g.cells_y),
            path_loss_table: g.path_loss_table,
            hover_action: g.hover_action,
        }
    }
}

/// The quadrature order of `quadrature` on `nx x ny` cells: itself, or for 0 (auto) about
/// 320 points along the longer side of the area, `clamp(ceil(320 / max(nx, ny)), 8, 64)`
/// per cell side (64 on 5 x 5, 8 from 40 x 40): the expected rewards converge only like 1/k
/// (docs/model.md §6), so coarse grids need many points.
pub fn auto_quadrature(quadrature: usize, nx: usize, ny: usize) -> usize {
    if quadrature > 0 {
        return quadrature;
    }
    320usize
        .div_ceil(nx.max(ny).max(1))
        .clamp(8, MAX_QUADRATURE)
}

/// The gridworld environment. Owns a clone of its scene; allocation-free per step.
#[derive(Debug, Clone)]
pub struct GridWorld {
    scene: Scene,
    spec: GridSpec,
    grid: CellGrid,
    cell_metric: CellMetric,
    levels: usize,
    num_actions: usize,
    reward: Reward,
    max_steps: usize,
    /// The crash penalty charged at the step limit without landing (`markov` rule; 0: none).
    crash: f64,
    start: usize,
    // The per-state tables are read-only and shared by the clones (a vector environment's
    // copies hold one set); only the visit stamps are a copy's own.
    expected_metric: std::sync::Arc<[f64]>,
    expected_reward: std::sync::Arc<[f64]>,
    energy: EnergyCost,
    costs: StepCosts,
    // Episode state.
    state: usize,
    ix: usize,
    iy: usize,
    level: usize,
    steps: usize,
    epoch: u32,
    visited: Vec<u32>,
    position_m: [f64; 3],
    metric_value: f64,
    /// Per state: the cell may not be entered (the scene file's no-fly zones, area, tall
    /// buildings); all false without a scene file.
    blocked: std::sync::Arc<[bool]>,
    /// Per state: the fewest horizontal moves over free cells to B's cell at the same level
    /// (`u32::MAX` where none); Manhattan without blocked cells.
    dist: std::sync::Arc<[u32]>,
    /// The fewest steps from A to B.
    shortest: usize,
}

/// Fewest horizontal moves over the free cells of one `nx x ny` level to `goal`, by BFS
/// (`u32::MAX` for blocked or cut-off cells).
fn bfs_level(nx: usize, ny: usize, blocked: &[bool], goal: [usize; 2]) -> Vec<u32> {
    let mut d = vec![u32::MAX; nx * ny];
    let g = goal[1] * nx + goal[0];
    if blocked[g] {
        return d;
    }
    d[g] = 0;
    let mut queue = std::collections::VecDeque::from([g]);
    while let Some(c) = queue.pop_front() {
        let (ix, iy) = (c % nx, c / nx);
        let mut visit = |n: usize| {
            if !blocked[n] && d[n] == u32::MAX {
                d[n] = d[c] + 1;
                queue.push_back(n);
            }
        };
        if ix + 1 < nx {
            visit(c + 1);
        }
        if ix > 0 {
            visit(c - 1);
        }
        if iy + 1 < ny {
            visit(c + nx);
        }
        if iy > 0 {
            visit(c - nx);
        }
    }
    d
}

impl GridWorld {
    /// Builds the gridworld over `scene` (cloned), computing the expected metric and reward of
    /// every state (`spec` is checked: [`GridSpec::new`]). It fails only where the scene
    /// decides: A or B blocked, B cut off, or a cell whose expected metric is not finite. The
    /// first episode starts at A.
    pub fn new(scene: &Scene, spec: &GridSpec) -> Result<Self, ScenarioError> {
        let (nx, ny, levels) = (spec.cells_x, spec.cells_y, spec.altitudes_m.len());
        let n = nx * ny * levels;
        let grid = CellGrid::new(scene, nx, ny, spec.serve_offset_m, spec.quadrature);
        let energy = EnergyCost::new(
            spec.power,
            spec.speed_mps,
            spec.energy_weight,
            grid.cell_x_m,
            grid.cell_y_m,
        );
        let costs = StepCosts::new(&energy, &grid, &spec.altitudes_m);
        let centre = |s: usize| {
            let (ix, iy, l) = (s % nx, (s / nx) % ny, s / (nx * ny));
            grid.centre_m(ix, iy, spec.altitudes_m[l])
        };
        let (expected_metric, reward, expected_reward) = expected_fields(
            scene,
            &grid,
            n,
            centre,
            RewardConfig {
                metric: spec.metric,
                form: spec.reward,
                normalisation: spec.normalisation,
                link_weight: spec.link_weight,
            },
        )?;
        let side = nx.max(ny);
        let max_steps = if spec.max_steps == 0 {
            4 * side * side
        } else {
            spec.max_steps
        };
        let start = (spec.start_level * ny + spec.start[1]) * nx + spec.start[0];
        let cell_metric = CellMetric::new(
            scene,
            &grid,
            spec.metric,
            &spec.altitudes_m,
            spec.path_loss_table,
        );
        let blocked: Vec<bool> = match scene.city() {
            Some(c) => spec
                .altitudes_m
                .iter()
                .flat_map(|&h| c.blocked_cells(nx, ny, h))
                .collect(),
            None => vec![false; n],
        };
        if blocked[start] {
            return Err(ScenarioError::Blocked {
                which: "start",
                cell: spec.start,
            });
        }
        let goal_cell = spec.goal[1] * nx + spec.goal[0];
        if (0..levels).all(|l| blocked[l * nx * ny + goal_cell]) {
            return Err(ScenarioError::Blocked {
                which: "goal",
                cell: spec.goal,
            });
        }
        let dist: Vec<u32> = (0..levels)
            .flat_map(|l| bfs_level(nx, ny, &blocked[l * nx * ny..(l + 1) * nx * ny], spec.goal))
            .collect();
        let mut w = Self {
            blocked: blocked.into(),
            dist: dist.into(),
            shortest: 0,
            scene: scene.clone(),
            spec: spec.clone(),
            grid,
            cell_metric,
            levels,
            num_actions: if levels > 1 { 6 } else { 4 } + usize::from(spec.hover_action),
            reward,
            max_steps,
            crash: 0.0,
            start,
            expected_metric: expected_metric.into(),
            expected_reward: expected_reward.into(),
            energy,
            costs,
            state: start,
            ix: spec.start[0],
            iy: spec.start[1],
            level: spec.start_level,
            steps: 0,
            epoch: 0,
            visited: vec![0; n],
            position_m: [0.0; 3],
            metric_value: f64::NAN,
        };
        w.shortest = w.steps_to_goal().ok_or(ScenarioError::Unreachable {
            start: spec.start,
            goal: spec.goal,
        })?;
        w.crash = match (spec.rule, spec.crash_penalty) {
            (RewardRule::Paper, _) => 0.0,
            (RewardRule::Markov, CrashPenalty::Value(v)) => v,
            (RewardRule::Markov, CrashPenalty::Auto(_)) => {
                // A landing flight returns at least -(limit x dearest step) - |bonus|, one that
                // does not at most limit x (largest link reward) - penalty: this penalty puts
                // every flight that does not land below every flight that does.
                let c = &w.costs;
                let dearest = c
                    .horizontal
                    .iter()
                    .chain(c.up.iter())
                    .chain(c.down.iter())
                    .copied()
                    .fold(c.bump, f64::max);
                w.max_steps as f64 * (dearest + w.reward.max_link_reward())
                    + spec.landing_bonus.abs()
                    + 1.0
            }
        };
        w.reset_at(start);
        Ok(w)
    }

    /// The fewest steps from A to B's cell over every action (level changes included), by
    /// BFS on the transition function itself; `None` when B cannot be reached.
    fn steps_to_goal(&self) -> Option<usize> {
        let n = self.visited.len();
        let mut d = vec![usize::MAX; n];
        d[self.start] = 0;
        let mut queue = std::collections::VecDeque::from([self.start]);
        while let Some(s) = queue.pop_front() {
            if self.is_goal(s) {
                return Some(d[s]);
            }
            for a in 0..self.num_actions {
                let s2 = self.next_state(s, a);
                if d[s2] == usize::MAX {
                    d[s2] = d[s] + 1;
                    queue.push_back(s2);
                }
            }
        }
        None
    }

    /// The hover action's number (`grid.hover_action`: the last action), `None` without it.
    pub fn hover_action(&self) -> Option<usize> {
        self.spec.hover_action.then(|| self.num_actions - 1)
    }

    /// Whether a state's cell may not be entered (scene file).
    pub fn is_blocked(&self, state: usize) -> bool {
        self.blocked[state % self.blocked.len()]
    }

    /// The checked parameters.
    pub fn spec(&self) -> &GridSpec {
        &self.spec
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The reward function (form and fitted normaliser).
    pub fn reward_fn(&self) -> &Reward {
        &self.reward
    }

    /// Cells along x and y, and the number of altitude levels.
    pub fn shape(&self) -> (usize, usize, usize) {
        (self.grid.nx, self.grid.ny, self.levels)
    }

    /// Cell size `[x_m, y_m]`.
    pub fn cell_size_m(&self) -> [f64; 2] {
        [self.grid.cell_x_m, self.grid.cell_y_m]
    }

    /// Half-widths `[x_m, y_m]` of the in-cell position offset.
    pub fn offset_half_width_m(&self) -> [f64; 2] {
        [self.grid.half_x_m, self.grid.half_y_m]
    }

    /// The effective step limit.
    pub fn max_steps(&self) -> usize {
        self.max_steps
    }

    /// A's state.
    pub fn start_state(&self) -> usize {
        self.start
    }

    /// B's states (one per level), ascending.
    pub fn goal_states(&self) -> Vec<usize> {
        let [gx, gy] = self.spec.goal;
        (0..self.levels)
            .map(|l| (l * self.grid.ny + gy) * self.grid.nx + gx)
            .collect()
    }

    /// Whether `state` is in B's cell.
    pub fn is_goal(&self, state: usize) -> bool {
        let (ix, iy, _) = self.cell_of(state);
        [ix, iy] == self.spec.goal
    }

    /// The state of cell `(ix, iy)` at `level`, `None` outside the grid.
    pub fn state_of(&self, ix: usize, iy: usize, level: usize) -> Option<usize> {
        (ix < self.grid.nx && iy < self.grid.ny && level < self.levels)
            .then(|| (level * self.grid.ny + iy) * self.grid.nx + ix)
    }

    /// The cell `(ix, iy, level)` of a state (the state is taken modulo the state count).
    pub fn cell_of(&self, state: usize) -> (usize, usize, usize) {
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        let s = state % (nx * ny * self.levels);
        (s % nx, (s / nx) % ny, s / (nx * ny))
    }

    /// The centre `[x_m, y_m, h_m]` of a state's cell at its level's altitude.
    pub fn cell_centre_m(&self, state: usize) -> [f64; 3] {
        let (ix, iy, l) = self.cell_of(state);
        self.grid.centre_m(ix, iy, self.spec.altitudes_m[l])
    }

    /// The fewest horizontal moves over free cells from a state's cell to B at the same level,
    /// in cells (BFS; the horizontal Manhattan distance without a scene file; `u32::MAX` as
    /// `usize` where B cannot be reached at that level).
    pub fn distance_to_goal(&self, state: usize) -> usize {
        self.dist[state % self.dist.len()] as usize
    }

    /// The expected metric of every state (midpoint rule), in state order.
    pub fn expected_metric(&self) -> &[f64] {
        &self.expected_metric
    }

    /// The expected reward of every state (midpoint rule over the reward), in state order.
    pub fn expected_reward(&self) -> &[f64] {
        &self.expected_reward
    }

    /// The current state.
    pub fn state(&self) -> usize {
        self.state
    }

    /// Steps taken in this episode.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The UAV's position after the last step (A's cell centre after a reset), `[x_m, y_m, h_m]`.
    pub fn position_m(&self) -> [f64; 3] {
        self.position_m
    }

    /// The metric at [`GridWorld::position_m`] after the last step (NaN after a reset).
    pub fn last_metric(&self) -> f64 {
        self.metric_value
    }

    /// The state a move leads to (deterministic; boundary moves stay).
    #[inline]
    pub fn next_state(&self, state: usize, action: usize) -> usize {
        let (ix, iy, l) = self.cell_of(state);
        let (ix, iy, l) = self.moved(ix, iy, l, action);
        (l * self.grid.ny + iy) * self.grid.nx + ix
    }

    #[inline]
    fn moved(&self, ix: usize, iy: usize, l: usize, action: usize) -> (usize, usize, usize) {
        let to = self.moved_ignoring_blocks(ix, iy, l, action);
        if self.blocked[(to.2 * self.grid.ny + to.1) * self.grid.nx + to.0] {
            (ix, iy, l)
        } else {
            to
        }
    }

    #[inline]
    fn moved_ignoring_blocks(
        &self,
        ix: usize,
        iy: usize,
        l: usize,
        action: usize,
    ) -> (usize, usize, usize) {
        match action {
            NORTH if iy + 1 < self.grid.ny => (ix, iy + 1, l),
            SOUTH if iy > 0 => (ix, iy - 1, l),
            EAST if ix + 1 < self.grid.nx => (ix + 1, iy, l),
            WEST if ix > 0 => (ix - 1, iy, l),
            UP if l + 1 < self.levels => (ix, iy, l + 1),
            DOWN if l > 0 => (ix, iy, l - 1),
            _ => (ix, iy, l),
        }
    }

    /// Starts an episode in `state` (taken modulo the state count) instead of A; no draw.
    pub fn reset_at(&mut self, state: usize) -> usize {
        if self.epoch == u32::MAX {
            self.visited.fill(0);
            self.epoch = 0;
        }
        self.epoch += 1;
        let s = state % self.visited.len();
        let (ix, iy, l) = self.cell_of(s);
        self.state = s;
        (self.ix, self.iy, self.level) = (ix, iy, l);
        self.steps = 0;
        self.visited[s] = self.epoch;
        self.position_m = self.grid.centre_m(ix, iy, self.spec.altitudes_m[l]);
        self.metric_value = f64::NAN;
        s
    }

    /// Continues an episode in `state` (taken modulo the state count) after `steps` steps,
    /// without a reset (no new visit epoch, no draw): under the `markov` rule the state and
    /// the step count are all a step reads of the episode, so one world can step the
    /// episodes of many copies in turn (the Python vector env's shared world). Under the
    /// `paper` rule the cells visited are the world's own, not the resumed episode's.
    pub fn resume_at(&mut self, state: usize, steps: usize) {
        let n = self.visited.len();
        let s = if state < n { state } else { state % n };
        // `cell_of` with one division on a 2-D grid (this runs at every step of every copy
        // of the vector env, where `cell_of`'s five divisions were a tenth of the step).
        let nx = self.grid.nx;
        let (l, r) = if self.levels == 1 {
            (0, s)
        } else {
            let per_level = nx * self.grid.ny;
            (s / per_level, s % per_level)
        };
        let (ix, iy) = (r % nx, r / nx);
        self.state = s;
        (self.ix, self.iy, self.level) = (ix, iy, l);
        self.steps = steps;
    }

    /// The cell-state known model: under `markov` the environment in expectation (the new
    /// cell's expected reward minus the step's cost, plus the bonus at B); under `paper` the
    /// rule read as Markov (a move earns the new cell's expected reward if it gets strictly
    /// closer to B, else -1), which is a different problem than the environment (see the
    /// module docs).
    pub fn known_model(&self) -> KnownModel {
        let n = self.visited.len();
        // States no flight from A can reach (inside a building, walled in) are absorbing: no
        // policy from A depends on them, and a shortest-path solver need not prove that they
        // reach B.
        let mut reachable = vec![false; n];
        reachable[self.start] = true;
        let mut stack = vec![self.start];
        while let Some(s) = stack.pop() {
            if self.is_goal(s) {
                continue;
            }
            for a in 0..self.num_actions {
                let s2 = self.next_state(s, a);
                if !reachable[s2] {
                    reachable[s2] = true;
                    stack.push(s2);
                }
            }
        }
        let goals: Vec<usize> = (0..n)
            .filter(|&s| self.is_goal(s) || !reachable[s])
            .collect();
        let mut transitions = Vec::with_capacity(n * self.num_actions);
        for (s, _) in reachable.iter().enumerate().filter(|(_, r)| **r) {
            if self.is_goal(s) {
                continue;
            }
            let d = self.distance_to_goal(s);
            let (_, _, level) = self.cell_of(s);
            for a in 0..self.num_actions {
                let s2 = self.next_state(s, a);
                let r = match self.spec.rule {
                    RewardRule::Markov => {
                        let cost = if s2 == s {
                            self.costs.bump
                        } else {
                            self.costs.of_move(a, level)
                        };
                        let bonus = if self.is_goal(s2) {
                            self.spec.landing_bonus
                        } else {
                            0.0
                        };
                        self.expected_reward[s2] - cost + bonus
                    }
                    RewardRule::Paper => {
                        if self.distance_to_goal(s2) < d {
                            self.expected_reward[s2]
                        } else {
                            -1.0
                        }
                    }
                };
                transitions.push((s, a, s2, 1.0, r));
            }
        }
        KnownModel {
            num_states: n,
            num_actions: self.num_actions,
            start: self.start,
            terminal: goals,
            transitions,
            deadline_penalty: self.crash,
        }
    }
}

/// The `markov` rule's cost of every kind of step, precomputed (no energy model per step).
#[derive(Debug, Clone)]
struct StepCosts {
    /// North, south, east, west.
    horizontal: [f64; 4],
    /// A step that goes nowhere.
    bump: f64,
    /// Up from level `l` (to `l + 1`); the last entry is unused.
    up: Vec<f64>,
    /// Down from level `l` (to `l - 1`); the first entry is unused.
    down: Vec<f64>,
}

impl StepCosts {
    fn new(e: &EnergyCost, grid: &CellGrid, altitudes_m: &[f64]) -> Self {
        let o = [0.0, 0.0, 0.0];
        let (cx, cy) = (grid.cell_x_m, grid.cell_y_m);
        let n = altitudes_m.len();
        let up = (0..n)
            .map(|l| match altitudes_m.get(l + 1) {
                Some(h) => e.of([0.0, 0.0, altitudes_m[l]], [0.0, 0.0, *h]),
                None => 0.0,
            })
            .collect();
        let down = (0..n)
            .map(|l| match l.checked_sub(1) {
                Some(k) => e.of([0.0, 0.0, altitudes_m[l]], [0.0, 0.0, altitudes_m[k]]),
                None => 0.0,
            })
            .collect();
        Self {
            horizontal: [
                e.of(o, [0.0, cy, 0.0]),
                e.of(o, [0.0, cy, 0.0]),
                e.of(o, [cx, 0.0, 0.0]),
                e.of(o, [cx, 0.0, 0.0]),
            ],
            bump: e.of(o, o),
            up,
            down,
        }
    }

    /// The cost of `action` from `level` when it moves (a move that stays is a bump).
    #[inline]
    fn of_move(&self, action: usize, level: usize) -> f64 {
        match action {
            UP => self.up[level],
            DOWN => self.down[level],
            a if a < 4 => self.horizontal[a],
            _ => self.bump,
        }
    }
}

/// Largest number of states for the exact optimum of the `paper` rule by backward induction
/// over the step limit (its state is the cell and the set of cells visited: `2^n n` values).
pub const MAX_PAPER_EXACT_STATES: usize = 16;

/// Largest number of states for the exact optimum of the `paper` rule by layers of equal
/// visited set ([`GridWorld::paper_optimum_layers`]): 25 (5 x 5) needs 2^24 visited sets,
/// 218 million values, about 0.9 GB and 10 s.
pub const MAX_PAPER_LAYER_STATES: usize = 25;

/// The most steps of the enumeration of [`GridWorld::paper_best_stationary`] the baseline of
/// the `paper` rule takes (5 x 5 takes about 4 million).
pub const MAX_STATIONARY_WALKS: u64 = 200_000_000;

/// The memory the layered exact optimum may take, bytes.
pub const MAX_PAPER_LAYER_BYTES: u64 = 2_000_000_000;

/// The memory the layered exact optimum of the `paper` rule needs on `n` states, bytes: a
/// 4-byte value per (visited set holding A, cell in it) and a 4-byte offset per set.
pub fn paper_layers_bytes(n: usize) -> u64 {
    if n == 0 || n > 40 {
        return u64::MAX;
    }
    let sets = 1u64 << (n - 1);
    // Sum over the sets holding A of their size: 2^(n-1) (1 + (n - 1) / 2).
    let values = sets + sets / 2 * (n as u64 - 1);
    4 * values + 4 * sets
}

/// The exact optimum of the `paper` rule by layers, with its flight.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperOptimum {
    /// The optimal flight's exact expected return (its own walk, in f64).
    pub value: f64,
    /// Its actions from A.
    pub actions: Vec<usize>,
    /// Whether it lands within the step limit (then `value` is the optimum within it).
    pub within_limit: bool,
}

impl GridWorld {
    /// The `markov` rule's cost of a horizontal move north, south, east, west, and of a step
    /// that goes nowhere (a bump), from the scenario's own energy cost.
    pub fn move_costs(&self) -> ([f64; 4], f64) {
        let e = &self.energy;
        let [cx, cy] = self.cell_size_m();
        let o = [0.0, 0.0, 0.0];
        (
            [
                e.of(o, [0.0, cy, 0.0]),
                e.of(o, [0.0, cy, 0.0]),
                e.of(o, [cx, 0.0, 0.0]),
                e.of(o, [cx, 0.0, 0.0]),
            ],
            e.of(o, o),
        )
    }

    /// The energy cost model of the `markov` rule.
    pub fn energy_cost(&self) -> &EnergyCost {
        &self.energy
    }

    /// The expected reward of the `paper` rule for the move `s -> s2` when the cells in
    /// `visited` (a predicate) have been visited.
    fn paper_reward(&self, s: usize, s2: usize, fresh: bool) -> f64 {
        if fresh || self.distance_to_goal(s2) < self.distance_to_goal(s) {
            self.expected_reward[s2]
        } else {
            -1.0
        }
    }

    /// The exact best expected return of the `paper` rule within the step limit: backward
    /// induction over (cell, set of visited cells), `None` beyond
    /// [`MAX_PAPER_EXACT_STATES`] states (cells times levels). The cell-state known model does
    /// not hold the visited set, so its optimum is not this one.
    pub fn paper_optimum(&self) -> Option<f64> {
        let n = self.visited.len();
        if n > MAX_PAPER_EXACT_STATES {
            return None;
        }
        let masks = 1usize << n;
        let na = self.num_actions;
        let next: Vec<usize> = (0..n * na)
            .map(|i| self.next_state(i / na, i % na))
            .collect();
        let dist: Vec<usize> = (0..n).map(|s| self.distance_to_goal(s)).collect();
        let goal: Vec<bool> = (0..n).map(|s| self.is_goal(s)).collect();
        let er = &self.expected_reward;
        // cur[mask * n + s]: best return in the remaining steps from s having visited mask.
        let mut cur = vec![0.0f64; masks * n];
        let mut nxt = vec![0.0f64; masks * n];
        for _ in 0..self.max_steps {
            for mask in 1..masks {
                for s in (0..n).filter(|&s| mask >> s & 1 == 1) {
                    let v = if goal[s] {
                        0.0
                    } else {
                        let mut best = f64::NEG_INFINITY;
                        for &s2 in &next[s * na..(s + 1) * na] {
                            let r = if mask >> s2 & 1 == 0 || dist[s2] < dist[s] {
                                er[s2]
                            } else {
                                -1.0
                            };
                            let m2 = mask | 1 << s2;
                            best = best.max(r + if goal[s2] { 0.0 } else { cur[m2 * n + s2] });
                        }
                        best
                    };
                    nxt[mask * n + s] = v;
                }
            }
            std::mem::swap(&mut cur, &mut nxt);
        }
        Some(cur[(1usize << self.start) * n + self.start])
    }

    /// The exact best expected return of the `paper` rule without a step limit, by layers of
    /// equal visited set, and its flight: `V(M, s)` for every visited set `M` holding A and
    /// the UAV's cell `s` in `M`. A move to a cell outside `M` leads to the larger set
    /// `M + s'`, whose values are final (sets in decreasing numeric order: adding a cell
    /// increases the number); a move inside `M` stays in the layer, where every cycle loses
    /// reward (a closer move earns less than 1, and a cycle needs as many moves that are not
    /// closer, each -1), so Bellman-Ford relaxation within the layer converges in at most
    /// `|M|` rounds. Values are stored in `f32` (0.9 GB on 5 x 5); the flight is read off
    /// greedily and its return walked in `f64`, so `value` is the return of a real flight
    /// within the f32 rounding of the best (about 1e-5). `None` beyond
    /// [`MAX_PAPER_LAYER_STATES`] states, or when the memory exceeds `max_bytes`.
    pub fn paper_optimum_layers(&self, max_bytes: u64) -> Option<PaperOptimum> {
        let n = self.visited.len();
        if n > MAX_PAPER_LAYER_STATES || paper_layers_bytes(n) > max_bytes {
            return None;
        }
        let na = self.num_actions;
        let a0 = self.start;
        let next: Vec<usize> = (0..n * na)
            .map(|i| self.next_state(i / na, i % na))
            .collect();
        let dist: Vec<usize> = (0..n).map(|s| self.distance_to_goal(s)).collect();
        let goal: Vec<bool> = (0..n).map(|s| self.is_goal(s)).collect();
        let er: Vec<f64> = self.expected_reward.to_vec();
        // Sets holding A, indexed by the set without A's bit compressed out.
        let sets = 1usize << (n - 1);
        let full = |k: usize| -> usize {
            let low = k & ((1usize << a0) - 1);
            let high = (k >> a0) << (a0 + 1);
            low | high | (1 << a0)
        };
        let index = |m: usize| -> usize {
            let low = m & ((1usize << a0) - 1);
            let high = m >> (a0 + 1) << a0;
            low | high
        };
        let mut offset = vec![0u32; sets];
        let mut total = 0u64;
        for (k, o) in offset.iter_mut().enumerate() {
            *o = total as u32;
            total += full(k).count_ones() as u64;
        }
        let mut v = vec![f32::NEG_INFINITY; total as usize];
        let slot = |m: usize, s: usize| -> usize {
            offset[index(m)] as usize + (m & ((1usize << s) - 1)).count_ones() as usize
        };
        let mut layer: Vec<f64> = Vec::with_capacity(n);
        let mut cells: Vec<usize> = Vec::with_capacity(n);
        let goal_bits = (0..n).filter(|&s| goal[s]).fold(0usize, |b, s| b | 1 << s);
        // A flight's visited set is connected (4-neighbours in the plane, 2-D only): the other
        // sets hold no state any flight reaches and are skipped.
        let (nx, planar) = (self.grid.nx, self.levels == 1);
        let not_first_col = (0..n)
            .filter(|s| s % nx != 0)
            .fold(0usize, |b, s| b | 1 << s);
        let not_last_col = (0..n)
            .filter(|s| s % nx != nx - 1)
            .fold(0usize, |b, s| b | 1 << s);
        let connected = |m: usize| -> bool {
            let mut x = 1usize << a0;
            loop {
                let grown = (x
                    | ((x << 1) & not_first_col)
                    | ((x >> 1) & not_last_col)
                    | (x << nx)
                    | (x >> nx))
                    & m;
                if grown == x {
                    return x == m;
                }
                x = grown;
            }
        };
        for k in (0..sets).rev() {
            let m = full(k);
            if m & goal_bits != 0 || (planar && !connected(m)) {
                // Entering B ends the flight: no state holds it; nor a set no flight visits.
                continue;
            }
            cells.clear();
            cells.extend((0..n).filter(|&s| m >> s & 1 == 1 && !goal[s]));
            layer.clear();
            // Moves out of the layer first (their sets are final), then relax within it.
            for &s in &cells {
                let mut best = f64::NEG_INFINITY;
                for &s2 in &next[s * na..(s + 1) * na] {
                    if m >> s2 & 1 == 0 {
                        let rest = if goal[s2] {
                            0.0
                        } else {
                            f64::from(v[slot(m | 1 << s2, s2)])
                        };
                        best = best.max(er[s2] + rest);
                    }
                }
                layer.push(best);
            }
            for _ in 0..=cells.len() {
                let mut changed = false;
                for (i, &s) in cells.iter().enumerate() {
                    for &s2 in &next[s * na..(s + 1) * na] {
                        if m >> s2 & 1 == 1 {
                            let r = if dist[s2] < dist[s] { er[s2] } else { -1.0 };
                            // B is never in a set (entering it ends the flight).
                            let j = cells.partition_point(|&c| c < s2);
                            let cand = r + layer[j];
                            if cand > layer[i] {
                                layer[i] = cand;
                                changed = true;
                            }
                        }
                    }
                }
                if !changed {
                    break;
                }
            }
            for (i, &s) in cells.iter().enumerate() {
                v[slot(m, s)] = layer[i] as f32;
            }
        }
        // The flight: greedy on the stored values from (A, {A}).
        let (mut s, mut m) = (a0, 1usize << a0);
        let mut actions = Vec::new();
        let limit = (n * n + 4 * n).max(self.max_steps);
        while !goal[s] && actions.len() < limit {
            let mut best = (f64::NEG_INFINITY, 0usize);
            for a in 0..na {
                let s2 = next[s * na + a];
                let fresh = m >> s2 & 1 == 0;
                let r = if fresh || dist[s2] < dist[s] {
                    er[s2]
                } else {
                    -1.0
                };
                let rest = if goal[s2] {
                    0.0
                } else {
                    f64::from(v[slot(m | 1 << s2, s2)])
                };
                if r + rest > best.0 {
                    best = (r + rest, a);
                }
            }
            actions.push(best.1);
            s = next[s * na + best.1];
            m |= 1 << s;
        }
        let within_limit = goal[s] && actions.len() <= self.max_steps;
        let value = self.paper_actions_return(|_, t| actions.get(t).copied().unwrap_or(0));
        Some(PaperOptimum {
            value,
            actions,
            within_limit,
        })
    }

    /// The best expected return of the `paper` rule over deterministic cell-stationary
    /// policies (one action per cell, what a tabular learner's greedy policy is): such a
    /// policy's flight from A either reaches B without entering a cell twice (every move
    /// fresh: the path's expected rewards) or enters a cell twice and then repeats its cycle
    /// until the step limit. Every self-avoiding walk from A is enumerated (depth first), with
    /// each way it can close a cycle; `None` beyond `max_walks` walks.
    pub fn paper_best_stationary(&self, max_walks: u64) -> Option<f64> {
        let n = self.visited.len();
        let na = self.num_actions;
        let mut on = vec![false; n];
        let mut path: Vec<usize> = vec![self.start];
        on[self.start] = true;
        let mut best = f64::NEG_INFINITY;
        let mut walks = 0u64;
        // Depth-first over self-avoiding walks, with an explicit stack of next actions.
        let mut next_action: Vec<usize> = vec![0];
        let mut gains: Vec<f64> = vec![0.0];
        while let Some(a) = next_action.last().copied() {
            let s = *path.last().expect("the path holds A");
            if a == na {
                next_action.pop();
                gains.pop();
                on[s] = false;
                path.pop();
                continue;
            }
            *next_action.last_mut().expect("a frame") += 1;
            walks += 1;
            if walks > max_walks {
                return None;
            }
            let s2 = self.next_state(s, a);
            let g = *gains.last().expect("a frame");
            if on[s2] {
                // The policy's action at s is a; the flight cycles s2 -> ... -> s -> s2 with
                // every cell already visited, until the step limit.
                let pos = path.iter().position(|&c| c == s2).expect("on the path");
                let cycle: Vec<usize> = path[pos..].to_vec();
                let mut t = path.len() - 1;
                let mut total = g;
                let mut k = 0usize;
                let mut from = s;
                while t < self.max_steps {
                    let to = cycle[k % cycle.len()];
                    total += if self.distance_to_goal(to) < self.distance_to_goal(from) {
                        self.expected_reward[to]
                    } else {
                        -1.0
                    };
                    from = to;
                    k += 1;
                    t += 1;
                }
                best = best.max(total);
                continue;
            }
            let g2 = g + self.expected_reward[s2];
            if path.len() > self.max_steps {
                continue;
            }
            if self.is_goal(s2) {
                best = best.max(g2);
                continue;
            }
            on[s2] = true;
            path.push(s2);
            next_action.push(0);
            gains.push(g2);
        }
        Some(best)
    }

    /// The exact expected return of the `paper` rule for a deterministic cell policy (one
    /// action per state) from A within the step limit: the moves are deterministic, so the
    /// path is, and the return is the sum of the expected rewards along it with the visited
    /// set tracked. Any grid size.
    pub fn paper_policy_return(&self, policy: &[usize]) -> f64 {
        self.paper_actions_return(|s, _| policy.get(s).copied().unwrap_or(0))
    }

    fn paper_actions_return(&self, mut action: impl FnMut(usize, usize) -> usize) -> f64 {
        let mut seen = vec![false; self.visited.len()];
        let mut s = self.start;
        seen[s] = true;
        let mut g = 0.0;
        for t in 0..self.max_steps {
            let s2 = self.next_state(s, action(s, t));
            g += self.paper_reward(s, s2, !seen[s2]);
            seen[s2] = true;
            s = s2;
            if self.is_goal(s) {
                break;
            }
        }
        g
    }

    /// The boustrophedon sweep (rows back and forth from A = (0, 0), the last two rows by
    /// columns when their number is even, then B = the far corner), as an action sequence at
    /// A's level, with its exact expected return under the `paper` rule: a baseline that
    /// visits every cell, for the lower bound where the exact optimum is out of reach. `None`
    /// unless A and B are the corners (0, 0) and (nx - 1, ny - 1).
    pub fn sweep(&self) -> Option<(Vec<usize>, f64)> {
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        if self.spec.start != [0, 0] || self.spec.goal != [nx - 1, ny - 1] {
            return None;
        }
        let mut actions = Vec::new();
        let rows = if ny % 2 == 1 { ny } else { ny - 2 };
        for r in 0..rows {
            let dir = if r % 2 == 0 { EAST } else { WEST };
            actions.extend(std::iter::repeat_n(dir, nx - 1));
            if r + 1 < rows {
                actions.push(NORTH);
            }
        }
        if ny % 2 == 0 {
            // From (0, ny - 3) (or (0, 0) when ny = 2): into the last two rows, by columns.
            if ny > 2 {
                actions.push(NORTH);
            }
            for c in 0..nx {
                actions.push(if c % 2 == 0 { NORTH } else { SOUTH });
                if c + 1 < nx {
                    actions.push(EAST);
                }
            }
            if nx % 2 == 0 {
                actions.push(NORTH);
            }
        }
        let ret = self.paper_actions_return(|_, t| actions.get(t).copied().unwrap_or(NORTH));
        Some((actions, ret))
    }
}

impl Env for GridWorld {
    fn num_states(&self) -> usize {
        self.visited.len()
    }

    fn num_actions(&self) -> usize {
        self.num_actions
    }

    fn reset<R: Rng + ?Sized>(&mut self, _rng: &mut R) -> usize {
        self.reset_at(self.start)
    }

    /// Every action without `grid.hover_action`; with it, the moves that go somewhere and
    /// hover (the moves that would bump are masked).
    fn legal_actions(&self, state: usize) -> u64 {
        let full = (1u64 << self.num_actions) - 1;
        if !self.spec.hover_action {
            return full;
        }
        let s = state % self.visited.len();
        let hover = self.num_actions - 1;
        (0..hover)
            .filter(|&a| self.next_state(s, a) != s)
            .fold(1u64 << hover, |m, a| m | 1 << a)
    }

    #[inline]
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R) -> Step {
        let (ix, iy, l) = self.moved(self.ix, self.iy, self.level, action);
        let s = (l * self.grid.ny + iy) * self.grid.nx + ix;
        let pos = self.grid.draw_m(ix, iy, self.spec.altitudes_m[l], rng);
        let x = self
            .cell_metric
            .at(&self.scene, iy * self.grid.nx + ix, l, pos);
        let [gx, gy] = self.spec.goal;
        let d_old = self.dist[self.state];
        let d_new = self.dist[s];
        let terminated = ix == gx && iy == gy;
        let reward = match self.spec.rule {
            RewardRule::Markov => {
                let cost = if s == self.state {
                    self.costs.bump
                } else {
                    self.costs.of_move(action, self.level)
                };
                self.reward.of(x) - cost
                    + if terminated {
                        self.spec.landing_bonus
                    } else {
                        0.0
                    }
            }
            RewardRule::Paper => {
                let fresh = self.visited[s] != self.epoch;
                self.visited[s] = self.epoch;
                if fresh || d_new < d_old {
                    self.reward.of(x)
                } else {
                    -1.0
                }
            }
        };
        self.state = s;
        (self.ix, self.iy, self.level) = (ix, iy, l);
        self.steps += 1;
        self.position_m = pos;
        self.metric_value = x;
        let truncated = !terminated && self.steps >= self.max_steps;
        Step {
            next_state: s,
            // A flight that has not landed at the step limit crashes.
            reward: if truncated {
                reward - self.crash
            } else {
                reward
            },
            terminated,
            truncated,
        }
    }
}

impl crate::scenario::Scenario for GridWorld {
    fn name(&self) -> &'static str {
        "grid"
    }
    fn scene(&self) -> &Scene {
        &self.scene
    }
    fn metric(&self) -> Option<Metric> {
        Some(self.spec.metric)
    }
    fn action_names(&self) -> &'static [&'static str] {
        match (self.spec.hover_action, self.levels > 1) {
            (false, _) => &ACTION_NAMES[..self.num_actions],
            (true, false) => &ACTION_NAMES_HOVER_2D,
            (true, true) => &ACTION_NAMES_HOVER_3D,
        }
    }
    fn known_model(&self) -> KnownModel {
        GridWorld::known_model(self)
    }
    fn centre_m(&self, state: usize) -> [f64; 3] {
        self.cell_centre_m(state)
    }
    fn max_steps(&self) -> usize {
        self.max_steps
    }
    fn start_state(&self) -> usize {
        self.start
    }
    fn is_goal(&self, state: usize) -> bool {
        GridWorld::is_goal(self, state)
    }
    fn goal_centre_m(&self) -> [f64; 3] {
        let [gx, gy] = self.spec.goal;
        self.grid.centre_m(gx, gy, self.spec.altitudes_m[0])
    }
    fn shortest_steps(&self) -> usize {
        self.shortest
    }
    fn expected_metric(&self) -> &[f64] {
        &self.expected_metric
    }
    fn expected_reward(&self) -> &[f64] {
        &self.expected_reward
    }
    fn position_m(&self) -> [f64; 3] {
        self.position_m
    }
    fn last_metric(&self) -> f64 {
        self.metric_value
    }
    fn cell_edges_m(&self) -> (Vec<f64>, Vec<f64>) {
        self.grid.edges_m()
    }
    fn rule(&self) -> Option<RewardRule> {
        Some(self.spec.rule)
    }
    fn step_time_s(&self) -> f64 {
        self.energy.step_time_s
    }
    fn plan_cell(&self, state: usize) -> (usize, usize, usize) {
        self.cell_of(state)
    }
    fn plan_shape(&self) -> (usize, usize) {
        (self.spec.cells_x, self.spec.cells_y)
    }
    fn known_model_is_exact(&self) -> bool {
        self.spec.rule == RewardRule::Markov
    }
    fn optimum(&self, known: &aru_rl::FiniteMdp, max_work: u64) -> crate::scenario::Optimum {
        use crate::scenario::{Optimum, OptimumKind};
        match self.spec.rule {
            RewardRule::Markov => Optimum::of_known_model(known, self.max_steps, max_work),
            RewardRule::Paper => {
                if let Some(p) = self.paper_optimum_layers(MAX_PAPER_LAYER_BYTES)
                    && p.within_limit
                {
                    return Optimum {
                        value: p.value,
                        kind: OptimumKind::Exact,
                        method: "layers of equal visited set over (cell, visited set), the optimal flight walked (values stored in f32: within about 1e-5)".into(),
                    };
                }
                match self.paper_optimum() {
                    Some(value) => Optimum {
                        value,
                        kind: OptimumKind::Exact,
                        method: "backward induction over (cell, visited set)".into(),
                    },
                    None => match self.sweep() {
                        Some((_, value)) => Optimum {
                            value,
                            kind: OptimumKind::LowerBound,
                            method: "boustrophedon sweep (more than 25 states: no exact optimum)"
                                .into(),
                        },
                        None => Optimum {
                            value: f64::NEG_INFINITY,
                            kind: OptimumKind::LowerBound,
                            method: "none yet (more than 25 states: no exact optimum)".into(),
                        },
                    },
                }
            }
        }
    }

    fn policy_return(&self, known: &aru_rl::FiniteMdp, policy: &[usize]) -> f64 {
        match self.spec.rule {
            RewardRule::Markov => aru_rl::horizon::policy_return(known, policy, self.max_steps),
            RewardRule::Paper => self.paper_policy_return(policy),
        }
    }
    fn baseline(&self) -> Option<(&'static str, f64)> {
        match self.spec.rule {
            RewardRule::Paper => match self.paper_best_stationary(MAX_STATIONARY_WALKS) {
                Some(v) => Some(("best cell-stationary policy", v)),
                None => self.sweep().map(|(_, v)| ("boustrophedon sweep", v)),
            },
            RewardRule::Markov => None,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::cells::{NO_SUBREGION, U_MAX};
    use crate::energy::PowerModel;
    use crate::layout::LayoutSpec;
    use crate::scene::SceneSpec;
    use aru_radio::PathLossTable;
    use aru_radio::{A2gModel, Environment, LosModel};
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    pub(crate) fn scene() -> Scene {
        scene_with(
            crate::scene::AccessInterference::CoChannel,
            vec![[0.0, 400.0]],
            30.0,
        )
    }

    /// The test scene with the given access, towers and UAV fronthaul power.
    fn scene_with(
        access_interference: crate::scene::AccessInterference,
        towers_xy_m: Vec<[f64; 2]>,
        uav_tx_power_dbm: f64,
    ) -> Scene {
        let m = A2gModel::new(Environment::TABLE_I, 6e9, LosModel::Corrected);
        Scene::new(
            &SceneSpec {
                layout: LayoutSpec {
                    x_m: 400.0,
                    y_m: 400.0,
                    subregion_x_m: 80.0,
                    subregion_y_m: 80.0,
                    cluster_offset_m: 30.0,
                    node_height_m: 1.5,
                    towers_xy_m,
                    tower_height_m: 25.0,
                },
                access: m,
                access_by_subregion: vec![],
                fronthaul: m,
                bandwidth_hz: 10e6,
                noise_figure_db: 7.0,
                node_tx_power_dbm: 20.0,
                uav_tx_power_dbm,
                tower_antennas: 100,
                access_interference,
                objective: crate::scene::ObjectiveForm::Min,
            },
            &mut Xoshiro256PlusPlus::seed_from_u64(1),
        )
    }

    fn rng() -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(7)
    }

    /// An n x n grid under the paper's rule (the tests of the penalty rule).
    fn spec(n: usize) -> GridSpec {
        GridSpec {
            cells_x: n,
            cells_y: n,
            goal: [n - 1, n - 1],
            rule: RewardRule::Paper,
            ..crate::test_support::grid_spec(150.0)
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(32))]
        #[test]
        fn random_walks_stay_valid(
            nx in 1usize..9, ny in 2usize..9, levels in 1usize..3, seed in 0u64..1000,
            actions in proptest::collection::vec(0usize..7, 1..200),
        ) {
            let sc = scene();
            let mut sp = spec(5);
            (sp.cells_x, sp.cells_y, sp.goal, sp.quadrature) = (nx, ny, [nx - 1, ny - 1], 1);
            sp.altitudes_m = [100.0, 200.0][..levels].to_vec();
            sp.max_steps = 50;
            let mut w = GridWorld::new(&sc, &sp).unwrap();
            let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
            let mut s = w.reset(&mut r);
            let mut steps = 0;
            for a in actions {
                let st = w.step(a, &mut r);
                steps += 1;
                proptest::prop_assert!(st.next_state < w.num_states());
                proptest::prop_assert_eq!(st.next_state, w.next_state(s, a));
                proptest::prop_assert!(st.reward == -1.0 || (0.0..=1.0).contains(&st.reward));
                let (ix, iy, _) = w.cell_of(st.next_state);
                let c = w.cell_centre_m(st.next_state);
                let p = w.position_m();
                let [hx, hy] = w.offset_half_width_m();
                proptest::prop_assert!((p[0] - c[0]).abs() <= hx + 1e-9 && (p[1] - c[1]).abs() <= hy + 1e-9);
                let [cw, ch] = w.cell_size_m();
                proptest::prop_assert!(ix as f64 * cw <= p[0] && p[0] < (ix + 1) as f64 * cw, "{p:?}");
                proptest::prop_assert!(iy as f64 * ch <= p[1] && p[1] < (iy + 1) as f64 * ch, "{p:?}");
                proptest::prop_assert_eq!(st.terminated, [ix, iy] == [nx - 1, ny - 1]);
                proptest::prop_assert_eq!(st.truncated, !st.terminated && steps == 50);
                s = st.next_state;
                if st.terminated || st.truncated {
                    s = w.reset(&mut r);
                    steps = 0;
                }
            }
        }
    }

    #[test]
    fn layout_of_states_and_centres() {
        let mut sp = spec(5);
        sp.cells_x = 4;
        sp.goal = [3, 4];
        sp.altitudes_m = vec![100.0, 150.0, 200.0];
        let w = GridWorld::new(&scene(), &sp).unwrap();
        assert_eq!(w.num_states(), 4 * 5 * 3);
        assert_eq!(w.num_actions(), 6);
        assert_eq!(w.state_of(1, 2, 1), Some((5 + 2) * 4 + 1));
        assert_eq!(w.cell_of(29), (1, 2, 1));
        assert_eq!(w.state_of(4, 0, 0), None);
        assert_eq!(w.cell_size_m(), [100.0, 80.0]);
        assert_eq!(w.offset_half_width_m(), [40.0, 40.0]);
        assert_eq!(w.cell_centre_m(29), [150.0, 200.0, 150.0]);
        assert_eq!(w.goal_states(), vec![19, 39, 59]);
        assert_eq!(w.max_steps(), 4 * 25);
        for s in 0..w.num_states() {
            let (ix, iy, l) = w.cell_of(s);
            assert_eq!(w.state_of(ix, iy, l), Some(s));
        }
    }

    #[test]
    fn moves_and_boundaries() {
        let mut sp = spec(3);
        sp.altitudes_m = vec![100.0, 200.0];
        let w = GridWorld::new(&scene(), &sp).unwrap();
        let s00 = w.state_of(0, 0, 0).unwrap();
        assert_eq!(w.next_state(s00, NORTH), w.state_of(0, 1, 0).unwrap());
        assert_eq!(w.next_state(s00, EAST), w.state_of(1, 0, 0).unwrap());
        assert_eq!(w.next_state(s00, SOUTH), s00, "south edge");
        assert_eq!(w.next_state(s00, WEST), s00, "west edge");
        assert_eq!(w.next_state(s00, DOWN), s00, "lowest level");
        assert_eq!(w.next_state(s00, UP), w.state_of(0, 0, 1).unwrap());
        assert_eq!(w.next_state(s00, 99), s00, "unknown action stays");
        let s22 = w.state_of(2, 2, 1).unwrap();
        assert_eq!(w.next_state(s22, NORTH), s22);
        assert_eq!(w.next_state(s22, EAST), s22);
        assert_eq!(w.next_state(s22, UP), s22);
        // In the environment: positions stay in the cell's offset box.
        let mut w = w;
        let mut r = rng();
        w.reset(&mut r);
        let st = w.step(SOUTH, &mut r);
        assert_eq!(st.next_state, s00);
        let p = w.position_m();
        assert!(
            (p[0] - 200.0 / 3.0).abs() <= 40.0 && (p[1] - 200.0 / 3.0).abs() <= 40.0,
            "{p:?}"
        );
        assert_eq!(p[2], 100.0);
    }

    #[test]
    fn positions_are_uniform_in_the_paper_box_and_metric_recomputed() {
        let mut w = GridWorld::new(&scene(), &spec(5)).unwrap();
        let mut r = rng();
        w.reset(&mut r);
        let mut xs = Vec::new();
        for _ in 0..2000 {
            w.reset(&mut r);
            w.step(EAST, &mut r);
            let p = w.position_m();
            assert!(
                (p[0] - 120.0).abs() <= 40.0 && (p[1] - 40.0).abs() <= 40.0,
                "{p:?}"
            );
            // Path-loss table on (the paper spec): within its bound of the scene's value.
            let err = (w.last_metric() - w.scene().access_pl_db(p)).abs();
            assert!(err <= PathLossTable::MAX_ERROR_DB, "{p:?}: {err}");
            xs.push(p[0] - 120.0);
        }
        // Uniform on [-40, 40]: mean 0 (sd 40/sqrt(3)/sqrt(2000) = 0.52), spread near 80.
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        assert!(mean.abs() < 5.0 * 0.52, "{mean}");
        let max = xs.iter().copied().fold(f64::MIN, f64::max);
        let min = xs.iter().copied().fold(f64::MAX, f64::min);
        assert!(max > 39.0 && min < -39.0);
        // Two visits of the same cell differ: the metric is redrawn every step.
        assert_ne!(xs[0], xs[1]);
    }

    #[test]
    fn penalty_rule_by_hand() {
        // 3 x 3, A = (0, 0), B = (2, 2).
        let mut w = GridWorld::new(&scene(), &spec(3)).unwrap();
        let mut r = rng();
        let s = |x: usize, y: usize| y * 3 + x;
        let (s00, s10, s20) = (s(0, 0), s(1, 0), s(2, 0));
        assert_eq!(w.state_of(1, 0, 0), Some(s10));
        w.reset(&mut r);
        // West into the wall: stays in A (visited, not closer): -1.
        let st = w.step(WEST, &mut r);
        assert_eq!((st.next_state, st.reward), (s00, -1.0));
        // East to (1,0): new and closer: positive reward.
        let st = w.step(EAST, &mut r);
        assert_eq!(st.next_state, s10);
        assert!(st.reward > 0.0 && st.reward <= 1.0);
        // West back to A: visited and farther: -1.
        assert_eq!(w.step(WEST, &mut r).reward, -1.0);
        // East to (1,0) again: visited but closer: rewarded.
        assert!(w.step(EAST, &mut r).reward > 0.0);
        // East to (2,0): closer and new.
        let st = w.step(EAST, &mut r);
        assert_eq!(st.next_state, s20);
        assert!(st.reward > 0.0);
        // East into the wall: -1; south into the wall: -1.
        assert_eq!(w.step(EAST, &mut r).reward, -1.0);
        assert_eq!(w.step(SOUTH, &mut r).reward, -1.0);
        // West to (1,0): visited, farther: -1.
        assert_eq!(w.step(WEST, &mut r).reward, -1.0);
        // North to (1,1): new (and closer).
        assert!(w.step(NORTH, &mut r).reward > 0.0);
        // West to (0,1): new but farther: rewarded (first visit).
        let st = w.step(WEST, &mut r);
        assert_eq!(st.next_state, s(0, 1));
        assert!(st.reward > 0.0);
        // A new episode forgets the visits: (1,0) is new again, but A itself is visited.
        w.reset(&mut r);
        assert_eq!(w.step(WEST, &mut r).reward, -1.0);
        assert!(w.step(EAST, &mut r).reward > 0.0);
        assert_eq!(w.step(WEST, &mut r).reward, -1.0);
        // Markov without energy cost: the link reward alone, never -1.
        let mut sp = spec(3);
        (sp.rule, sp.energy_weight) = (RewardRule::Markov, 0.0);
        let mut w = GridWorld::new(&scene(), &sp).unwrap();
        w.reset(&mut r);
        for a in [WEST, SOUTH, EAST, WEST, WEST] {
            assert!(w.step(a, &mut r).reward > 0.0);
        }
    }

    #[test]
    fn penalty_in_3d_counts_levels_as_new_but_not_closer() {
        let mut sp = spec(3);
        sp.altitudes_m = vec![100.0, 200.0];
        let mut w = GridWorld::new(&scene(), &sp).unwrap();
        let mut r = rng();
        w.reset(&mut r);
        assert!(w.step(UP, &mut r).reward > 0.0, "new (cell, level)");
        assert_eq!(w.step(DOWN, &mut r).reward, -1.0, "back to visited A");
        assert_eq!(w.step(DOWN, &mut r).reward, -1.0, "floor");
        // B at the upper level terminates too.
        w.reset_at(w.state_of(2, 1, 1).unwrap());
        let st = w.step(NORTH, &mut r);
        assert!(st.terminated && !st.truncated);
        assert_eq!(st.next_state, w.state_of(2, 2, 1).unwrap());
    }

    #[test]
    fn terminates_at_b_and_truncates_at_max_steps() {
        let mut sp = spec(3);
        sp.max_steps = 5;
        let mut w = GridWorld::new(&scene(), &sp).unwrap();
        let mut r = rng();
        w.reset(&mut r);
        let mut last = None;
        for a in [EAST, EAST, NORTH, NORTH] {
            last = Some(w.step(a, &mut r));
        }
        let st = last.unwrap();
        assert!(st.terminated && !st.truncated, "{st:?}");
        assert!(w.is_goal(st.next_state));
        w.reset(&mut r);
        for i in 1..=5 {
            let st = w.step(WEST, &mut r);
            assert!(!st.terminated);
            assert_eq!(st.truncated, i == 5, "step {i}");
        }
        // Reaching B on the last allowed step is termination, not truncation.
        w.reset(&mut r);
        for a in [WEST, EAST, EAST, NORTH] {
            assert!(!w.step(a, &mut r).truncated);
        }
        let st = w.step(NORTH, &mut r);
        assert!(st.terminated && !st.truncated);
        // Default: 4 N^2.
        let w = GridWorld::new(&scene(), &spec(10)).unwrap();
        assert_eq!(w.max_steps(), 400);
    }

    #[test]
    fn same_seed_same_episode() {
        let run = || {
            let mut w = GridWorld::new(&scene(), &spec(5)).unwrap();
            let mut r = rng();
            w.reset(&mut r);
            (0..50)
                .map(|i| w.step(i % 4, &mut r).reward.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn expected_metric_is_the_midpoint_rule_and_matches_monte_carlo() {
        let mut sp = spec(5);
        (sp.rule, sp.energy_weight) = (RewardRule::Markov, 0.0);
        sp.quadrature = 16;
        let mut w = GridWorld::new(&scene(), &sp).unwrap();
        let sc = scene();
        // k = 1: the cell centre exactly.
        let mut one = sp.clone();
        one.quadrature = 1;
        let w1 = GridWorld::new(&sc, &one).unwrap();
        for s in 0..25 {
            assert_eq!(
                w1.expected_metric()[s],
                sc.access_pl_db(w1.cell_centre_m(s))
            );
        }
        // Monte Carlo: the mean sampled reward entering cell (1, 0) from A.
        let mut r = rng();
        let target = w.state_of(1, 0, 0).unwrap();
        let n = 20_000;
        let mut sum = 0.0;
        let mut sum2 = 0.0;
        for _ in 0..n {
            w.reset(&mut r);
            let x = w.step(EAST, &mut r).reward;
            sum += x;
            sum2 += x * x;
        }
        let mean = sum / n as f64;
        let se = ((sum2 / n as f64 - mean * mean) / n as f64).sqrt();
        let want = w.expected_reward()[target];
        assert!((mean - want).abs() < 5.0 * se + 1e-4, "{mean} {want} {se}");
    }

    #[test]
    fn known_model_matches_the_environment() {
        let mut w = GridWorld::new(&scene(), &spec(4)).unwrap();
        let m = w.known_model();
        assert_eq!((m.num_states, m.num_actions, m.start), (16, 4, 0));
        assert_eq!(m.terminal, vec![15]);
        assert_eq!(m.transitions.len(), 15 * 4);
        assert!(m.transitions.iter().all(|t| t.0 != 15 && t.3 == 1.0));
        let mut r = rng();
        for &(s, a, s2, _, er) in &m.transitions {
            w.reset_at(s);
            let st = w.step(a, &mut r);
            assert_eq!(st.next_state, s2);
            // Markov reading: rewarded iff closer, else -1.
            let closer = w.distance_to_goal(s2) < w.distance_to_goal(s);
            if closer {
                assert_eq!(er, w.expected_reward()[s2]);
                assert!(st.reward > 0.0);
            } else {
                assert_eq!(er, -1.0);
            }
        }
    }

    /// Finite-horizon DP on a known model: `V_h(start)`, undiscounted.
    fn dp(m: &KnownModel, horizon: usize) -> f64 {
        let mut v = vec![0.0; m.num_states];
        for _ in 0..horizon {
            let mut q = vec![vec![0.0; m.num_actions]; m.num_states];
            for &(s, a, s2, p, r) in &m.transitions {
                q[s][a] += p * (r + v[s2]);
            }
            let mut nv = vec![0.0; m.num_states];
            for s in 0..m.num_states {
                if !m.terminal.contains(&s) {
                    nv[s] = q[s].iter().copied().fold(f64::NEG_INFINITY, f64::max);
                }
            }
            v = nv;
        }
        v[m.start]
    }

    /// Brute force over every action sequence of length `horizon` (deterministic model).
    fn brute(m: &KnownModel, horizon: usize) -> (f64, usize) {
        let mut next = vec![vec![(0usize, 0.0f64); m.num_actions]; m.num_states];
        for &(s, a, s2, _, r) in &m.transitions {
            next[s][a] = (s2, r);
        }
        let mut best = (f64::NEG_INFINITY, 0);
        let total = m.num_actions.pow(horizon as u32);
        for code in 0..total {
            let (mut s, mut g, mut c, mut len) = (m.start, 0.0, code, 0);
            for _ in 0..horizon {
                if m.terminal.contains(&s) {
                    break;
                }
                let (s2, r) = next[s][c % m.num_actions];
                c /= m.num_actions;
                g += r;
                s = s2;
                len += 1;
            }
            if g > best.0 {
                best = (
                    g,
                    if m.terminal.contains(&s) {
                        len
                    } else {
                        usize::MAX
                    },
                );
            }
        }
        best
    }

    #[test]
    fn dp_optimum_equals_brute_force_and_is_a_shortest_path() {
        for (n, horizon, form, norm) in [
            (3, 7, RewardForm::Sigmoid, Normalisation::MinMax),
            (3, 6, RewardForm::InverseSigmoid, Normalisation::ZScore),
            (4, 8, RewardForm::InverseSigmoid, Normalisation::MinMax),
        ] {
            let mut sp = spec(n);
            sp.reward = form;
            sp.normalisation = norm;
            let m = GridWorld::new(&scene(), &sp).unwrap().known_model();
            let (g, len) = brute(&m, horizon);
            let v = dp(&m, horizon);
            assert!((g - v).abs() < 1e-12, "{n}: brute {g} dp {v}");
            assert_eq!(len, 2 * (n - 1), "the optimum is a shortest path");
        }
        // Markov without cost, horizon shorter than the shortest path: the optimum wanders.
        let mut sp = spec(3);
        (sp.rule, sp.energy_weight) = (RewardRule::Markov, 0.0);
        let m = GridWorld::new(&scene(), &sp).unwrap().known_model();
        assert!((brute(&m, 3).0 - dp(&m, 3)).abs() < 1e-12);
    }

    #[test]
    fn the_section_check_names_each_field_once() {
        let bad = |f: &dyn Fn(&mut GridParams)| -> Vec<String> {
            let mut p = crate::test_support::grid_params();
            f(&mut p);
            p.check()
                .unwrap_err()
                .into_iter()
                .map(|e| format!("{}: {}", e.field, e.message))
                .collect()
        };
        // A grid of no size is one problem, not three (A and B are not resolved on it).
        assert_eq!(
            bad(&|p| p.cells_x = 0),
            ["cells_x: 0 is out of range; allowed 2 to 1000"]
        );
        assert_eq!(
            bad(&|p| p.start = [5, 0]),
            ["start: [5, 0] is outside the 5 x 5 grid; allowed -5 to 4 for ix, -5 to 4 for iy"]
        );
        assert!(bad(&|p| p.goal = [0, 0])[0].starts_with("goal: [0, 0] is grid.start's cell"));
        assert!(bad(&|p| p.metric = Metric::Objective)[0].starts_with("metric: `objective`"));
        assert!(bad(&|p| p.altitude_levels_m = vec![150.0])[0].contains("at least two levels"));
        assert!(bad(&|p| p.altitude_levels_m = vec![200.0, 100.0])[0].contains("increasing"));
        assert!(bad(&|p| p.quadrature = 65)[0].starts_with("quadrature: 65 is out of range"));
        assert!(bad(&|p| p.energy_weight = f64::NAN)[0].starts_with("energy_weight: NaN"));
        // Every problem at once.
        assert_eq!(
            bad(&|p| {
                p.quadrature = 65;
                p.landing_bonus = 1e9;
                p.goal = [9, 0];
            })
            .len(),
            3
        );
        let big = bad(&|p| {
            p.cells_x = 1000;
            p.cells_y = 1000;
            p.altitude_levels_m = vec![100.0, 150.0, 200.0, 250.0, 300.0];
        });
        assert!(big[0].contains("5000000 states"), "{big:?}");
    }

    /// The cells whose metric takes the per-cell fast path (inside one sub-region).
    fn fast_cells(w: &GridWorld) -> usize {
        w.cell_metric
            .subregion
            .iter()
            .filter(|&&s| s != NO_SUBREGION)
            .count()
    }

    #[test]
    fn resume_at_puts_the_world_in_the_cell_of_the_state() {
        // 2-D and 3-D, every state and one beyond the count (taken modulo it).
        for levels in [vec![], vec![100.0, 150.0, 200.0]] {
            let p = GridParams {
                altitude_levels_m: levels,
                ..crate::test_support::grid_params()
            };
            let spec = crate::test_support::grid_spec_of(&p, 120.0);
            let mut w = GridWorld::new(&scene(), &spec).unwrap();
            let n = w.num_states();
            for state in (0..n).chain([n + 7]) {
                w.resume_at(state, 3);
                let s = state % n;
                assert_eq!((w.state, w.steps), (s, 3));
                assert_eq!((w.ix, w.iy, w.level), w.cell_of(s), "state {state}");
            }
        }
    }

    #[test]
    fn a_3d_grid_starts_at_the_level_closest_to_the_flight_altitude() {
        let p = GridParams {
            altitude_levels_m: vec![100.0, 150.0, 200.0],
            ..crate::test_support::grid_params()
        };
        for (h, level) in [(100.0, 0), (160.0, 1), (190.0, 2)] {
            let spec = crate::test_support::grid_spec_of(&p, h);
            assert_eq!((spec.start_level, spec.altitudes_m.len()), (level, 3));
        }
        // 2-D: one level at the flight altitude.
        let spec = crate::test_support::grid_spec(120.0);
        assert_eq!(spec.altitudes_m, vec![120.0]);
    }

    #[test]
    fn every_metric_and_large_grids_build() {
        let sc = scene();
        for metric in [
            Metric::AccessPl,
            Metric::FronthaulPl,
            Metric::Sinr,
            Metric::E2eRate,
        ] {
            let mut sp = spec(5);
            sp.metric = metric;
            let w = GridWorld::new(&sc, &sp).unwrap();
            assert!(w.expected_reward().iter().all(|r| (0.0..=1.0).contains(r)));
        }
        let mut sp = spec(100);
        sp.quadrature = 2;
        let w = GridWorld::new(&sc, &sp).unwrap();
        assert_eq!(w.num_states(), 10_000);
        assert_eq!(w.offset_half_width_m(), [2.0, 2.0]);
    }

    #[test]
    fn access_pl_fast_path_is_bit_identical_to_the_scene() {
        let sc = scene();
        let mut r = rng();
        // 5 x 5 (cells = sub-regions), 10 x 10 (nested), 7 x 3 (cells straddle sub-regions),
        // 10 x 10 in 3-D; without the path-loss table bit-identical to the scene, with it
        // within the table's bound.
        for (nx, ny, levels) in [(5, 5, 1), (10, 10, 1), (7, 3, 1), (10, 10, 3)] {
            for table in [false, true] {
                let mut sp = spec(5);
                (sp.cells_x, sp.cells_y, sp.goal) = (nx, ny, [nx - 1, ny - 1]);
                sp.altitudes_m = [150.0, 60.0, 290.0][..levels].to_vec();
                sp.path_loss_table = table;
                let mut w = GridWorld::new(&sc, &sp).unwrap();
                let fast = fast_cells(&w);
                match (nx, ny) {
                    (7, 3) => assert!(fast < nx * ny),
                    _ => assert_eq!(fast, nx * ny),
                }
                // One access model, one cluster height: one table per level (none at 7 x 3,
                // where every cell straddles two rows of sub-regions).
                let want = if table && fast > 0 { levels } else { 0 };
                assert_eq!(w.cell_metric.tables.len(), want);
                w.reset(&mut r);
                for i in 0..4000 {
                    let st = w.step((i * 7 + i / 3) % w.num_actions(), &mut r);
                    let p = w.position_m();
                    let (got, want) = (w.last_metric(), sc.access_pl_db(p));
                    if table {
                        let err = (got - want).abs();
                        assert!(err <= PathLossTable::MAX_ERROR_DB, "{p:?}: {err}");
                    } else {
                        assert_eq!(got.to_bits(), want.to_bits(), "{p:?}");
                    }
                    if st.terminated || st.truncated {
                        w.reset(&mut r);
                    }
                }
            }
        }
        // The extreme draws of cell 0 of the 5 x 5 grid stay in sub-region 0.
        let g = CellGrid::new(&sc, 5, 5, 40.0, 1);
        assert!(g.x_at(0, U_MAX) < 80.0 && g.x_at(0, 0.0) == 0.0);
        assert_eq!(
            g.x_at(0, U_MAX),
            80f64.next_down(),
            "clamped inside the cell"
        );
        assert_eq!(g.x_at(4, U_MAX), 400f64.next_down());
    }

    /// A scene like [`scene`] with orthogonal access, the given towers and the UAV's power.
    fn orthogonal_scene(towers_xy_m: Vec<[f64; 2]>, uav_tx_power_dbm: f64) -> Scene {
        scene_with(
            crate::scene::AccessInterference::Orthogonal,
            towers_xy_m,
            uav_tx_power_dbm,
        )
    }

    #[test]
    fn e2e_rate_fast_path_matches_the_scene_where_either_link_binds() {
        let mut r = rng();
        // 0.35 bit/s/Hz per dB at most (high SNR: log2(10) / 10), so the tables' 1e-7 dB
        // is below 4e-8 bit/s/Hz; rounding adds a few ulps.
        let tol = 1e-7;
        for (towers, tx) in [
            (vec![[0.0, 400.0]], 17.0),
            (vec![[0.0, 400.0], [400.0, 0.0], [200.0, 200.0]], 0.0),
            (vec![[0.0, 400.0]], 40.0),
        ] {
            let sc = orthogonal_scene(towers, tx);
            for (nx, levels) in [(10, 1), (5, 3), (7, 1)] {
                let mut sp = spec(nx);
                sp.metric = Metric::E2eRate;
                sp.altitudes_m = [150.0, 60.0, 290.0][..levels].to_vec();
                let mut w = GridWorld::new(&sc, &sp).unwrap();
                let fast = fast_cells(&w);
                // 7 x 7: the cells straddling sub-regions take the scene's formula.
                match nx {
                    7 => assert!(fast > 0 && fast < 49, "{fast}"),
                    _ => assert_eq!(fast, nx * nx),
                }
                assert_eq!(
                    w.cell_metric.fronthaul_tables.len(),
                    sc.layout.towers_m.len() * levels
                );
                let (mut fronthaul_binds, mut access_binds) = (0, 0);
                w.reset(&mut r);
                for i in 0..3000 {
                    let st = w.step((i * 7 + i / 3) % w.num_actions(), &mut r);
                    let p = w.position_m();
                    let m = sc.metrics(p);
                    let got = w.last_metric();
                    assert!((got - m.e2e_rate_bps_hz).abs() <= tol, "{p:?}: {got} {m:?}");
                    if m.fronthaul_rate_bps_hz < m.access_rate_bps_hz {
                        fronthaul_binds += 1;
                    } else {
                        access_binds += 1;
                    }
                    if st.terminated || st.truncated {
                        w.reset(&mut r);
                    }
                }
                // Both branches of the minimum are exercised except where the power makes
                // one link the bottleneck everywhere.
                if tx < 40.0 {
                    assert!(fronthaul_binds > 0 && access_binds > 0, "{fronthaul_binds}");
                } else {
                    assert_eq!(fronthaul_binds, 0);
                }
            }
        }
        // With a fronthaul rate map: the access link from its table, the map's rate.
        let mut sc = orthogonal_scene(vec![[0.0, 400.0]], 17.0);
        sc.set_fronthaul_map(std::sync::Arc::new(crate::scene::tests::map_over(vec![
            150.0,
        ])));
        let mut sp = spec(10);
        sp.metric = Metric::E2eRate;
        let mut w = GridWorld::new(&sc, &sp).unwrap();
        assert!(w.cell_metric.fronthaul_tables.is_empty());
        assert_eq!(w.cell_metric.tables.len(), 1);
        w.reset(&mut r);
        for i in 0..2000 {
            let st = w.step((i * 7 + i / 3) % w.num_actions(), &mut r);
            let m = sc.metrics(w.position_m());
            assert!((w.last_metric() - m.e2e_rate_bps_hz).abs() <= tol);
            if st.terminated || st.truncated {
                w.reset(&mut r);
            }
        }
        // Co-channel access has no fast path: the scene's value, bit for bit.
        let sc = scene();
        let mut sp = spec(10);
        sp.metric = Metric::E2eRate;
        let mut w = GridWorld::new(&sc, &sp).unwrap();
        assert!(w.cell_metric.subregion.is_empty());
        w.reset(&mut r);
        for i in 0..200 {
            let st = w.step(i % w.num_actions(), &mut r);
            let want = sc.metric(Metric::E2eRate, w.position_m());
            assert_eq!(w.last_metric().to_bits(), want.to_bits());
            if st.terminated || st.truncated {
                w.reset(&mut r);
            }
        }
    }

    #[test]
    fn path_loss_table_keeps_the_draws_and_the_tables_cover_the_cells() {
        let sc = scene();
        let mut sp = spec(10);
        sp.altitudes_m = vec![100.0, 200.0];
        let mut exact = sp.clone();
        exact.path_loss_table = false;
        let mut a = GridWorld::new(&sc, &sp).unwrap();
        let mut b = GridWorld::new(&sc, &exact).unwrap();
        let (mut ra, mut rb) = (rng(), rng());
        a.reset(&mut ra);
        b.reset(&mut rb);
        for i in 0..3000 {
            let action = (i * 5 + i / 7) % 6;
            let (sa, sb) = (a.step(action, &mut ra), b.step(action, &mut rb));
            assert_eq!(sa.next_state, sb.next_state);
            assert_eq!(a.position_m(), b.position_m(), "same draws, same positions");
            let err = (a.last_metric() - b.last_metric()).abs();
            assert!(err <= PathLossTable::MAX_ERROR_DB, "{err}");
            if sa.terminated || sa.truncated {
                a.reset(&mut ra);
                b.reset(&mut rb);
            }
        }
        // Every reachable position is inside its table's range: brute force over the corners
        // of every cell (40 m cells in 80 m sub-regions: all of a cell is reachable).
        let mut reach = 0.0f64;
        for iy in 0..10 {
            for ix in 0..10 {
                let c = sc.layout.clusters_m[sc
                    .layout
                    .subregion_at(ix as f64 * 40.0 + 1.0, iy as f64 * 40.0 + 1.0)];
                for (x, y) in [(0.0, 0.0), (40.0, 0.0), (0.0, 40.0), (40.0, 40.0)] {
                    reach =
                        reach.max((ix as f64 * 40.0 + x - c[0]).hypot(iy as f64 * 40.0 + y - c[1]));
                }
            }
        }
        assert!(
            reach > 40.0 * 2f64.sqrt() && reach < 80.0 * 2f64.sqrt(),
            "{reach}"
        );
        for t in a.cell_metric.tables.iter() {
            let [lo, hi] = t.range_m();
            assert!(hi >= reach && hi < 2.0 * reach, "{hi} {reach}");
            assert!(lo < 1.0, "{lo}");
        }
        // Off for the other metrics and when disabled.
        let mut sinr = sp.clone();
        sinr.metric = Metric::Sinr;
        assert!(
            GridWorld::new(&sc, &sinr)
                .unwrap()
                .cell_metric
                .tables
                .is_empty()
        );
        assert!(b.cell_metric.tables.is_empty());
    }

    #[test]
    fn paper_literal_none_sigmoid_rewards_are_all_one() {
        let mut sp = spec(5);
        sp.normalisation = Normalisation::None;
        (sp.rule, sp.energy_weight) = (RewardRule::Markov, 0.0);
        let mut w = GridWorld::new(&scene(), &sp).unwrap();
        assert!(w.expected_reward().iter().all(|&r| r == 1.0));
        let mut r = rng();
        w.reset(&mut r);
        for i in 0..100 {
            assert_eq!(w.step(i % 4, &mut r).reward, 1.0);
        }
    }

    /// An n x n grid under the markov rule.
    fn markov(n: usize) -> GridSpec {
        GridSpec {
            rule: RewardRule::Markov,
            ..spec(n)
        }
    }

    #[test]
    fn markov_rewards_by_hand() {
        let mut sp = markov(5);
        sp.landing_bonus = 3.0;
        sp.energy_weight = 2.0;
        let mut w = GridWorld::new(&scene(), &sp).unwrap();
        let p = crate::test_support::power();
        let mut r = rng();
        w.reset(&mut r);
        // A horizontal move of one (square) cell costs the weight; the link reward is
        // recomputed at the drawn position.
        let st = w.step(EAST, &mut r);
        assert!((st.reward - (w.reward_fn().of(w.last_metric()) - 2.0)).abs() < 1e-12);
        // A bump hovers one step's time: the weight times P(0) / P(V).
        w.reset(&mut r);
        let st = w.step(WEST, &mut r);
        let bump = 2.0 * p.hover_power_w() / p.power_w(20.0);
        assert!((st.reward - (w.reward_fn().of(w.last_metric()) - bump)).abs() < 1e-12);
        // Reaching B adds the landing bonus.
        w.reset_at(w.state_of(4, 3, 0).unwrap());
        let st = w.step(NORTH, &mut r);
        assert!(st.terminated);
        assert!((st.reward - (w.reward_fn().of(w.last_metric()) - 2.0 + 3.0)).abs() < 1e-12);
        // The known model holds the same rewards in expectation.
        let km = w.known_model();
        let t = km
            .transitions
            .iter()
            .find(|t| t.0 == 0 && t.1 == WEST)
            .unwrap();
        assert_eq!(t.2, 0);
        assert!((t.4 - (w.expected_reward()[0] - bump)).abs() < 1e-12);
        // 3-D: a climb of 50 m costs W dh + P(0) dh / v_climb over one move's energy.
        let mut sp = markov(3);
        sp.altitudes_m = vec![100.0, 150.0];
        let mut w = GridWorld::new(&scene(), &sp).unwrap();
        w.reset(&mut r);
        let st = w.step(UP, &mut r);
        let e_ref = p.power_w(20.0) * (400.0 / 3.0) / 20.0;
        let climb = (20.0 * 50.0 + p.hover_power_w() * 10.0) / e_ref;
        assert!((st.reward - (w.reward_fn().of(w.last_metric()) - climb)).abs() < 1e-12);
        let st = w.step(DOWN, &mut r);
        let descent = p.hover_power_w() * 10.0 / e_ref;
        assert!((st.reward - (w.reward_fn().of(w.last_metric()) - descent)).abs() < 1e-12);
    }

    /// The best return of the paper rule over every action sequence of at most `depth` steps,
    /// written independently of the environment: expected rewards, visited set, "closer".
    fn paper_brute(w: &GridWorld, depth: usize) -> f64 {
        fn go(w: &GridWorld, s: usize, visited: u64, left: usize) -> f64 {
            if left == 0 || w.is_goal(s) {
                return 0.0;
            }
            let mut best = f64::NEG_INFINITY;
            for a in 0..w.num_actions() {
                let s2 = w.next_state(s, a);
                let fresh = visited >> s2 & 1 == 0;
                let r = if fresh || w.distance_to_goal(s2) < w.distance_to_goal(s) {
                    w.expected_reward()[s2]
                } else {
                    -1.0
                };
                best = best.max(r + go(w, s2, visited | 1 << s2, left - 1));
            }
            best
        }
        go(w, w.start_state(), 1 << w.start_state(), depth)
    }

    #[test]
    fn paper_layers_equal_backward_induction_and_the_best_stationary_policy_is_brute_force() {
        for (nx, ny) in [(3, 3), (3, 4), (4, 4), (2, 5)] {
            let sp = GridSpec {
                cells_x: nx,
                cells_y: ny,
                goal: [nx - 1, ny - 1],
                ..spec(3)
            };
            let w = GridWorld::new(&scene(), &sp).unwrap();
            let bi = w.paper_optimum().unwrap();
            let p = w.paper_optimum_layers(u64::MAX).unwrap();
            assert!(p.within_limit, "{nx} x {ny}");
            // f32 storage: the flight read off is optimal within its rounding.
            assert!(
                (p.value - bi).abs() < 1e-5,
                "{nx} x {ny}: {} vs {bi}",
                p.value
            );
            assert_eq!(p.value, w.paper_actions_return(|_, t| p.actions[t]));
            // Every deterministic cell policy, flown: the best equals the enumeration.
            let n = nx * ny;
            if n <= 9 {
                let mut best = f64::NEG_INFINITY;
                for code in 0..4usize.pow(n as u32) {
                    let pi: Vec<usize> = (0..n).map(|s| code / 4usize.pow(s as u32) % 4).collect();
                    best = best.max(w.paper_policy_return(&pi));
                }
                let st = w.paper_best_stationary(u64::MAX).unwrap();
                assert!((st - best).abs() < 1e-12, "{nx} x {ny}: {st} vs {best}");
            }
            let st = w.paper_best_stationary(u64::MAX).unwrap();
            assert!(st <= bi + 1e-12, "no stationary policy beats the optimum");
        }
        assert_eq!(paper_layers_bytes(25), 4 * ((1 << 24) * 13) + 4 * (1 << 24));
    }

    #[test]
    fn paper_optimum_equals_brute_force() {
        for (nx, ny, steps) in [(2, 2, 8), (2, 3, 8), (3, 3, 8), (3, 2, 9)] {
            let mut sp = spec(2);
            (sp.cells_x, sp.cells_y, sp.goal, sp.max_steps) = (nx, ny, [nx - 1, ny - 1], steps);
            let w = GridWorld::new(&scene(), &sp).unwrap();
            let dp = w.paper_optimum().unwrap();
            let bf = paper_brute(&w, steps);
            assert!((dp - bf).abs() < 1e-12, "{nx} x {ny}: dp {dp} brute {bf}");
        }
        // Visiting cells pays: on 3 x 3 with the full step limit, the optimum beats the
        // shortest path's return and the cell-state model's optimum.
        let w = GridWorld::new(&scene(), &spec(3)).unwrap();
        let exact = w.paper_optimum().unwrap();
        let known = w.known_model().to_mdp().unwrap();
        let cell_state = aru_rl::horizon::optimal_value(&known, w.max_steps());
        assert!(exact > cell_state + 1.0, "{exact} {cell_state}");
        // Beyond 16 states there is no exact optimum.
        assert_eq!(
            GridWorld::new(&scene(), &spec(5)).unwrap().paper_optimum(),
            None
        );
    }

    #[test]
    fn sweep_and_paper_policy_returns_are_exact() {
        use crate::scenario::Scenario;
        for n in [3, 4, 5] {
            let mut w = GridWorld::new(&scene(), &spec(n)).unwrap();
            let (actions, ret) = w.sweep().unwrap();
            // Flown in the environment, the sweep's mean return is its exact return.
            let mut r = rng();
            let flights = 3000;
            let (mut sum, mut sum2) = (0.0, 0.0);
            for _ in 0..flights {
                w.reset(&mut r);
                let mut g = 0.0;
                for (t, &a) in actions.iter().enumerate() {
                    let st = w.step(a, &mut r);
                    g += st.reward;
                    if st.terminated || t + 1 >= w.max_steps() {
                        assert!(st.terminated, "{n}: the sweep lands");
                        break;
                    }
                }
                sum += g;
                sum2 += g * g;
            }
            let mean = sum / flights as f64;
            let se = ((sum2 / flights as f64 - mean * mean) / flights as f64).sqrt();
            assert!(
                (mean - ret).abs() < 4.0 * se + 1e-9,
                "{n}: {mean} ± {se} vs {ret}"
            );
            // It visits every cell (but the last of an even grid) and beats the cell-state
            // model's optimum, which pays only moves toward B.
            let known = w.known_model().to_mdp().unwrap();
            let cell_state = aru_rl::horizon::optimal_value(&known, w.max_steps());
            assert!(
                ret > cell_state,
                "{n}: sweep {ret} cell-state optimum {cell_state}"
            );
            if n <= 4 {
                assert!(w.paper_optimum().unwrap() >= ret - 1e-12, "{n}");
            }
            // A cell policy's exact return: the greedy policy of the known model, walked.
            let vi = aru_rl::dp::value_iteration(&known, &aru_rl::DpOptions::new(0.8)).unwrap();
            let pr = w.paper_policy_return(&vi.policy);
            assert!(pr.is_finite());
            assert_eq!(Scenario::policy_return(&w, &known, &vi.policy), pr);
        }
    }

    #[test]
    fn dp_climbs_when_the_link_pays_and_not_otherwise() {
        // Two levels; the sigmoid of the min-max normalised path loss is higher at 200 m (the
        // path loss grows with height), so flying high pays up to ~0.23 a step over the 8
        // steps to B. A climb of 100 m costs (W dh + P(0) dh / v_climb) / E_ref: about 7.5
        // moves for Zeng's 20 N aircraft at 5 m/s, about 1.5 for a 2 N one climbing at 20 m/s.
        // At weight 1 hovering never pays (P(0) / P(V) = 0.945 > any link reward), so the
        // problem is proper and value iteration at gamma = 1 gives the exact optimum.
        let policy_climbs = |power: PowerModel| {
            let mut sp = markov(5);
            sp.altitudes_m = vec![100.0, 200.0];
            sp.power = power;
            let w = GridWorld::new(&scene(), &sp).unwrap();
            let m = w.known_model().to_mdp().unwrap();
            let vi = aru_rl::dp::value_iteration(&m, &aru_rl::DpOptions::new(1.0)).unwrap();
            let mut s = w.start_state();
            let mut up = false;
            for _ in 0..w.max_steps() {
                if w.is_goal(s) {
                    break;
                }
                up |= vi.policy[s] == UP;
                s = w.next_state(s, vi.policy[s]);
            }
            assert!(w.is_goal(s), "the DP policy lands");
            let high = w.expected_reward()[25..].iter().sum::<f64>();
            let low = w.expected_reward()[..25].iter().sum::<f64>();
            assert!(high > low, "the link pays at 200 m");
            up
        };
        let light = PowerModel {
            weight_n: 2.0,
            climb_speed_mps: 20.0,
            ..crate::test_support::power()
        };
        assert!(policy_climbs(light), "a cheap climb is taken");
        assert!(
            !policy_climbs(crate::test_support::power()),
            "a dear climb is not"
        );
    }
}
