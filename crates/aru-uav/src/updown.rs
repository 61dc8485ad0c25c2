//! Scenario 2: the up/down MDP (docs/model.md §7, paper Fig. 3).
//!
//! The area is cut into `cells_x` columns along x. A starts in column 0, B is in the last
//! column; the UAV advances one column (east, `+x`) at every step whatever it does, and its
//! actions move it along one *lateral* coordinate:
//!
//! * [`Axis::Lateral`]: the lateral coordinate is the row `iy` of `cells_y` rows (`up` = `+y`,
//!   north), at the fixed altitude [`UpDownSpec::altitude_m`];
//! * [`Axis::Altitude`]: the lateral coordinate is the altitude level, an index into
//!   [`UpDownSpec::levels_m`] (`up` = next level), while the horizontal path runs along the
//!   fixed row [`UpDownSpec::row`]. B's level [`UpDownSpec::goal`] is the "landing" level;
//!   the default configuration puts it at level 0 (the first, lowest, of the default levels).
//!
//! Actions: [`UP`] = 0 (`+1`), [`DOWN`] = 1 (`-1`); at an edge the move clamps. With
//! probability `p_slip` (wind) the opposite move happens instead; an action number out of
//! range holds the lateral position (and cannot slip). The episode terminates on entering the
//! last column (after `cells_x - 1` steps, never truncated). A step's reward is the §6 reward
//! of the metric at a uniform position in the new cell (same offset box, form, normalisation
//! fitted to the expected metric of every state), plus `landing_bonus` when it enters the last
//! column in B's lateral position; under the `markov` rule with `charge_remaining` (the
//! default) an end anywhere else is charged the energy of the lateral flight still needed to
//! reach B's position in the last column, so ending away from B is never cheaper than the
//! diagonal moves that avoid it. There is no penalty rule.
//!
//! **State index**: `column * L + lateral`, `L` = `cells_y` (lateral) or the number of levels
//! (altitude). The states of the last column are terminal.
//!
//! [`UpDown::known_model`] is exact: probabilities `1 - p_slip` and `p_slip` (merged where both
//! moves clamp to the same state), expected rewards from the same midpoint quadrature as the
//! normaliser, plus the bonus; so DP solves the environment exactly (in expectation).

use crate::cells::{
    CellGrid, CellMetric, EnergyCost, KnownModel, MAX_CELLS_PER_SIDE, RewardConfig, ScenarioError,
    expected_fields,
};
use crate::energy::PowerModel;
use crate::grid::{GridChecked, check_levels};
use crate::reward::{Normalisation, Reward, RewardForm, RewardRule};
use crate::scene::{Metric, Scene};
use crate::uav::UavFlight;
use aru_params::{Checks, FieldError, Section, resolve_index};
use aru_rl::{Env, Step};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

/// Action `up`: lateral `+1` (north, or the next altitude level).
pub const UP: usize = 0;
/// Action `down`: lateral `-1`.
pub const DOWN: usize = 1;
/// Action names, indexed by action number.
pub const ACTION_NAMES: [&str; 2] = ["up", "down"];

/// What `up` and `down` move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Axis {
    /// One row along y.
    Lateral,
    /// One altitude level.
    Altitude,
}

impl Axis {
    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Lateral => "lateral",
            Self::Altitude => "altitude",
        }
    }
}

/// `[updown]`: scenario 2's geometry, wind and bonus as configured (its reward is `[grid]`'s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UpDownParams {
    /// What up and down move.
    pub axis: Axis,
    /// Columns.
    pub columns: usize,
    /// Rows.
    pub rows: usize,
    /// A's lateral position (negative from the far edge).
    pub start: i64,
    /// B's lateral position (negative from the far edge).
    pub goal: i64,
    /// The row of the altitude axis.
    pub row: usize,
    /// Probability of the opposite move.
    pub p_slip: f64,
    /// Reward for ending in B's row.
    pub landing_bonus: f64,
    /// `markov`: an end outside B's row (level) is charged the lateral flight still needed to
    /// reach B, so that not going to B is never free.
    pub charge_remaining: bool,
    /// Altitude levels of the altitude axis, m (within the UAV's altitude range, a rule with
    /// `[uav]`).
    pub altitude_levels_m: Vec<f64>,
}

/// A checked `[updown]`: every field in range, A and B resolved to lateral positions.
#[derive(Debug, Clone, PartialEq)]
pub struct UpDownChecked {
    params: UpDownParams,
    start: usize,
    goal: usize,
}

impl UpDownChecked {
    /// The parameters as configured.
    pub fn params(&self) -> &UpDownParams {
        &self.params
    }
    /// A's lateral position.
    pub fn start(&self) -> usize {
        self.start
    }
    /// B's lateral position.
    pub fn goal(&self) -> usize {
        self.goal
    }
}

impl Section for UpDownParams {
    type Checked = UpDownChecked;
    fn check(&self) -> Result<UpDownChecked, Vec<FieldError>> {
        let mut c = Checks::new();
        check_levels(&mut c, "altitude_levels_m", &self.altitude_levels_m);
        if self.altitude_levels_m.len() < 2 {
            c.push("altitude_levels_m", "needs at least two levels".into());
        }
        c.range("p_slip", self.p_slip, 0.0, 1.0, "");
        c.range("landing_bonus", self.landing_bonus, -1.0e6, 1.0e6, "");
        c.count("columns", self.columns, 2, MAX_CELLS_PER_SIDE);
        c.count("rows", self.rows, 1, MAX_CELLS_PER_SIDE);
        let lateral = match self.axis {
            Axis::Lateral => self.rows,
            Axis::Altitude => self.altitude_levels_m.len(),
        };
        let what = match self.axis {
            Axis::Lateral => "rows (updown.rows)",
            Axis::Altitude => "levels (updown.altitude_levels_m)",
        };
        let lat = |c: &mut Checks, field: &str, v: i64| match resolve_index(v, lateral) {
            Some(x) => Some(x),
            None => {
                c.push(
                    field,
                    format!(
                        "{v} is outside the {lateral} {what}; allowed -{lateral} to {}",
                        lateral as i64 - 1
                    ),
                );
                None
            }
        };
        let start = lat(&mut c, "start", self.start);
        let goal = lat(&mut c, "goal", self.goal);
        if self.axis == Axis::Altitude && self.row >= self.rows {
            c.push(
                "row",
                format!(
                    "{} is out of range; allowed 0 to {}",
                    self.row,
                    self.rows.saturating_sub(1)
                ),
            );
        }
        if let (Some(a), Some(b)) = (start, goal)
            && (2..=MAX_CELLS_PER_SIDE).contains(&self.columns)
        {
            let n = landing_sequences(self.columns - 1, lateral, a, b);
            if n < 2 {
                c.push_hint(
                    "columns",
                    format!(
                        "{} columns leave {n} sequence(s) of up/down moves that land in B's position from A's: the rewards cannot decide the path",
                        self.columns
                    ),
                    format!(
                        "give more columns than the {} moves between A and B need, e.g. --set updown.columns={}",
                        a.abs_diff(b),
                        a.abs_diff(b) + 3
                    ),
                );
            }
        }
        let params = self.clone();
        match (start, goal) {
            (Some(start), Some(goal)) => c.finish(|| UpDownChecked {
                params,
                start,
                goal,
            }),
            _ => Err(c.into_errors()),
        }
    }
}

/// Parameters of the up/down MDP: a checked `[updown]` with `[grid]`'s reward and the UAV's
/// flight. Built only by [`UpDownSpec::new`], so [`UpDown::new`] checks nothing again.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct UpDownSpec {
    /// Columns along x (A in column 0, B in the last), at least 2.
    pub cells_x: usize,
    /// Rows along y (the lateral positions for [`Axis::Lateral`]; the cell height otherwise).
    pub cells_y: usize,
    /// What the actions move.
    pub axis: Axis,
    /// A's lateral position (row or level) in column 0.
    pub start: usize,
    /// B's lateral position (row or landing level) in the last column.
    pub goal: usize,
    /// [`Axis::Altitude`]: the row the path flies along.
    pub row: usize,
    /// [`Axis::Lateral`]: the flight altitude, m.
    pub altitude_m: f64,
    /// [`Axis::Altitude`]: the altitude levels, m.
    pub levels_m: Vec<f64>,
    /// Probability that the opposite move happens, in `[0, 1]`.
    pub p_slip: f64,
    /// Reward for entering the last column in B's lateral position.
    pub landing_bonus: f64,
    /// `markov`: an end outside B's lateral position pays the lateral flight still needed.
    pub charge_remaining: bool,
    /// The linear form's link weight.
    pub link_weight: f64,
    /// How a step is rewarded (`markov`: minus the step's energy cost; `paper`: no cost).
    pub rule: RewardRule,
    /// `markov`: the weight of the step's energy cost.
    pub energy_weight: f64,
    /// The power model behind the energy costs.
    pub power: PowerModel,
    /// Cruise speed, m/s.
    pub speed_mps: f64,
    /// The link metric behind the reward.
    pub metric: Metric,
    /// Reward form.
    pub reward: RewardForm,
    /// Normalisation of the metric.
    pub normalisation: Normalisation,
    /// Half-width of the in-cell position offset, m (capped at half the cell).
    pub serve_offset_m: f64,
    /// Quadrature order `k` of the expected metric and reward.
    pub quadrature: usize,
    /// `access-pl` per step through a path-loss table (see [`crate::grid::GridSpec::path_loss_table`]).
    pub path_loss_table: bool,
}

impl UpDownSpec {
    /// The up/down MDP of a checked `[updown]`, rewarded as `[grid]` says (its metric, form,
    /// normalisation, rule, energy weight, quadrature and path-loss table), flown by `uav`.
    pub fn new(updown: &UpDownChecked, grid: &GridChecked, uav: &UavFlight) -> Self {
        let (ud, g) = (&updown.params, grid.params());
        Self {
            cells_x: ud.columns,
            cells_y: ud.rows,
            axis: ud.axis,
            start: updown.start,
            goal: updown.goal,
            row: ud.row,
            altitude_m: uav.altitude_m,
            levels_m: ud.altitude_levels_m.clone(),
            p_slip: ud.p_slip,
            landing_bonus: ud.landing_bonus,
            charge_remaining: ud.charge_remaining,
            link_weight: g.link_weight,
            rule: g.reward_rule,
            energy_weight: g.energy_weight,
            power: uav.power,
            speed_mps: uav.speed_mps,
            metric: g.metric,
            reward: g.reward,
            normalisation: g.normalisation,
            serve_offset_m: uav.serve_offset_m,
            quadrature: crate::grid::auto_quadrature(g.quadrature, ud.columns, ud.rows),
            path_loss_table: g.path_loss_table,
        }
    }

    /// States and actions (an upper bound: up, down and a held position), counting every
    /// altitude level for both axes.
    pub fn states_actions(&self) -> (u64, u64) {
        let levels = self.levels_m.len().max(2) as u64;
        let states = (self.cells_x as u64)
            .saturating_mul(self.cells_y as u64)
            .saturating_mul(levels);
        (states.max(levels), 3)
    }

    /// The number of lateral positions `L`.
    pub fn lateral_count(&self) -> usize {
        match self.axis {
            Axis::Lateral => self.cells_y,
            Axis::Altitude => self.levels_m.len(),
        }
    }
}

/// The up/down environment. Owns a clone of its scene; allocation-free per step.
#[derive(Debug, Clone)]
pub struct UpDown {
    scene: Scene,
    spec: UpDownSpec,
    grid: CellGrid,
    cell_metric: CellMetric,
    lateral: usize,
    reward: Reward,
    start: usize,
    expected_metric: Vec<f64>,
    expected_reward: Vec<f64>,
    energy: EnergyCost,
    /// `markov`: the cost of a step from lateral `l` that stays, goes up, goes down.
    step_cost: Vec<[f64; 3]>,
    /// `markov` with `charge_remaining`: the lateral flight still needed from each position of
    /// the last column to B's (0 in B's).
    end_cost: Vec<f64>,
    // Episode state.
    col: usize,
    lat: usize,
    position_m: [f64; 3],
    metric_value: f64,
    slipped: bool,
}

impl UpDown {
    /// Builds the environment over `scene` (cloned); `spec` is checked ([`UpDownSpec::new`]).
    /// It fails only where a cell's expected metric is not finite.
    pub fn new(scene: &Scene, spec: &UpDownSpec) -> Result<Self, ScenarioError> {
        let heights: &[f64] = match spec.axis {
            Axis::Lateral => std::slice::from_ref(&spec.altitude_m),
            Axis::Altitude => &spec.levels_m,
        };
        let lateral = spec.lateral_count();
        let grid = CellGrid::new(
            scene,
            spec.cells_x,
            spec.cells_y,
            spec.serve_offset_m,
            spec.quadrature,
        );
        let energy = EnergyCost::new(
            spec.power,
            spec.speed_mps,
            spec.energy_weight,
            grid.cell_x_m,
            grid.cell_y_m,
        );
        let step_cost = (0..lateral)
            .map(|l| {
                let from = centre_of(&grid, spec, 0, l);
                let to = |k: usize| energy.of(from, centre_of(&grid, spec, 1, k));
                [to(l), to((l + 1).min(lateral - 1)), to(l.saturating_sub(1))]
            })
            .collect();
        let n = spec.cells_x * lateral;
        let centre = |s: usize| centre_of(&grid, spec, s / lateral, s % lateral);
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
        // The lateral flight still needed from each position of the last column to B's: one
        // pure lateral move (row or level) at a time, in the last column.
        let last = spec.cells_x - 1;
        let end_cost: Vec<f64> = (0..lateral)
            .map(|l| {
                if spec.rule == RewardRule::Paper || !spec.charge_remaining {
                    return 0.0;
                }
                let (lo, hi) = (l.min(spec.goal), l.max(spec.goal));
                (lo..hi)
                    .map(|k| {
                        energy.of(
                            centre_of(&grid, spec, last, k),
                            centre_of(&grid, spec, last, k + 1),
                        )
                    })
                    .sum()
            })
            .collect();
        let start = spec.start;
        let cell_metric = CellMetric::new(scene, &grid, spec.metric, heights, spec.path_loss_table);
        let mut e = Self {
            scene: scene.clone(),
            spec: spec.clone(),
            grid,
            cell_metric,
            lateral,
            reward,
            start,
            expected_metric,
            expected_reward,
            energy,
            step_cost,
            end_cost,
            col: 0,
            lat: spec.start,
            position_m: [0.0; 3],
            metric_value: f64::NAN,
            slipped: false,
        };
        e.reset_at(start);
        Ok(e)
    }

    /// The checked parameters.
    pub fn spec(&self) -> &UpDownSpec {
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

    /// Columns and lateral positions `(cells_x, L)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.spec.cells_x, self.lateral)
    }

    /// A's state.
    pub fn start_state(&self) -> usize {
        self.start
    }

    /// The terminal states (the last column), ascending.
    pub fn terminal_states(&self) -> Vec<usize> {
        let last = self.spec.cells_x - 1;
        (0..self.lateral).map(|l| last * self.lateral + l).collect()
    }

    /// B's state.
    pub fn goal_state(&self) -> usize {
        (self.spec.cells_x - 1) * self.lateral + self.spec.goal
    }

    /// The state of `(column, lateral)`, `None` outside.
    pub fn state_of(&self, column: usize, lateral: usize) -> Option<usize> {
        (column < self.spec.cells_x && lateral < self.lateral)
            .then(|| column * self.lateral + lateral)
    }

    /// `(column, lateral)` of a state (taken modulo the state count).
    pub fn cell_of(&self, state: usize) -> (usize, usize) {
        let s = state % (self.spec.cells_x * self.lateral);
        (s / self.lateral, s % self.lateral)
    }

    /// The centre `[x_m, y_m, h_m]` of a state's cell.
    pub fn cell_centre_m(&self, state: usize) -> [f64; 3] {
        let (c, l) = self.cell_of(state);
        centre_of(&self.grid, &self.spec, c, l)
    }

    /// The expected metric of every state, in state order.
    pub fn expected_metric(&self) -> &[f64] {
        &self.expected_metric
    }

    /// The expected §6 reward of every state (without the landing bonus), in state order.
    pub fn expected_reward(&self) -> &[f64] {
        &self.expected_reward
    }

    /// The current state.
    pub fn state(&self) -> usize {
        self.col * self.lateral + self.lat
    }

    /// The UAV's position after the last step (the cell centre after a reset).
    pub fn position_m(&self) -> [f64; 3] {
        self.position_m
    }

    /// The metric at [`UpDown::position_m`] after the last step (NaN after a reset).
    pub fn last_metric(&self) -> f64 {
        self.metric_value
    }

    /// Whether the last step slipped (the opposite move happened).
    pub fn last_slipped(&self) -> bool {
        self.slipped
    }

    /// Starts an episode in `state` (taken modulo the state count) instead of A; no draw.
    pub fn reset_at(&mut self, state: usize) -> usize {
        let (c, l) = self.cell_of(state);
        (self.col, self.lat) = (c, l);
        self.position_m = centre_of(&self.grid, &self.spec, c, l);
        self.metric_value = f64::NAN;
        self.slipped = false;
        c * self.lateral + l
    }

    #[inline]
    fn shifted(&self, lat: usize, action: usize) -> usize {
        match action {
            UP => (lat + 1).min(self.lateral - 1),
            DOWN => lat.saturating_sub(1),
            _ => lat,
        }
    }

    /// The `markov` cost of a step from lateral position `from` to `to` (0 under `paper`).
    #[inline]
    fn cost(&self, from: usize, to: usize) -> f64 {
        if self.spec.rule == RewardRule::Paper {
            return 0.0;
        }
        let c = &self.step_cost[from];
        if to == from {
            c[0]
        } else if to > from {
            c[1]
        } else {
            c[2]
        }
    }

    /// The energy cost model of the `markov` rule.
    pub fn energy_cost(&self) -> &EnergyCost {
        &self.energy
    }

    /// What entering `(col, lat)` adds at the end: the landing bonus in B's lateral position,
    /// minus the lateral flight still needed elsewhere; 0 before the last column.
    #[inline]
    fn bonus(&self, col: usize, lat: usize) -> f64 {
        if col + 1 != self.spec.cells_x {
            0.0
        } else if lat == self.spec.goal {
            self.spec.landing_bonus
        } else {
            -self.end_cost[lat]
        }
    }

    /// The lateral flight still needed from each position of the last column to B's, as the
    /// end charges it (0 without the charge).
    pub fn end_costs(&self) -> &[f64] {
        &self.end_cost
    }

    /// The exact known model.
    pub fn known_model(&self) -> KnownModel {
        let (nc, nl) = (self.spec.cells_x, self.lateral);
        let p = self.spec.p_slip;
        let mut transitions = Vec::with_capacity((nc - 1) * nl * 4);
        for c in 0..nc - 1 {
            for l in 0..nl {
                let s = c * nl + l;
                for a in [UP, DOWN] {
                    let intended = self.shifted(l, a);
                    let opposite = self.shifted(l, 1 - a);
                    let mut push = |lat: usize, prob: f64| {
                        if prob > 0.0 {
                            let s2 = (c + 1) * nl + lat;
                            let r = self.expected_reward[s2] + self.bonus(c + 1, lat)
                                - self.cost(l, lat);
                            transitions.push((s, a, s2, prob, r));
                        }
                    };
                    if intended == opposite {
                        push(intended, 1.0);
                    } else {
                        push(intended, 1.0 - p);
                        push(opposite, p);
                    }
                }
            }
        }
        KnownModel {
            num_states: nc * nl,
            num_actions: 2,
            start: self.start,
            terminal: self.terminal_states(),
            transitions,
            deadline_penalty: 0.0,
        }
    }
}

/// The number of action sequences (up/down, no slip) of `moves` steps from lateral `start` to
/// `goal` among `lateral` positions, moves clamped at the edges (saturating).
pub fn landing_sequences(moves: usize, lateral: usize, start: usize, goal: usize) -> u64 {
    let mut ways = vec![0u64; lateral];
    if start < lateral {
        ways[start] = 1;
    }
    for _ in 0..moves {
        let mut next = vec![0u64; lateral];
        for (l, &w) in ways.iter().enumerate() {
            let up = (l + 1).min(lateral - 1);
            let down = l.saturating_sub(1);
            next[up] = next[up].saturating_add(w);
            next[down] = next[down].saturating_add(w);
        }
        ways = next;
    }
    ways.get(goal).copied().unwrap_or(0)
}

fn centre_of(grid: &CellGrid, spec: &UpDownSpec, col: usize, lat: usize) -> [f64; 3] {
    match spec.axis {
        Axis::Lateral => grid.centre_m(col, lat, spec.altitude_m),
        Axis::Altitude => grid.centre_m(col, spec.row, spec.levels_m[lat]),
    }
}

impl Env for UpDown {
    fn num_states(&self) -> usize {
        self.spec.cells_x * self.lateral
    }

    fn num_actions(&self) -> usize {
        2
    }

    fn reset<R: Rng + ?Sized>(&mut self, _rng: &mut R) -> usize {
        self.reset_at(self.start)
    }

    /// Draws the slip first, then the in-cell position (x, y).
    #[inline]
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R) -> Step {
        let u: f64 = rng.random();
        let slipped = action < 2 && u < self.spec.p_slip;
        let a = if slipped { 1 - action } else { action };
        let lat = self.shifted(self.lat, a);
        let col = (self.col + 1).min(self.spec.cells_x - 1);
        let pos = match self.spec.axis {
            Axis::Lateral => self.grid.draw_m(col, lat, self.spec.altitude_m, rng),
            Axis::Altitude => self
                .grid
                .draw_m(col, self.spec.row, self.spec.levels_m[lat], rng),
        };
        let (iy, level) = match self.spec.axis {
            Axis::Lateral => (lat, 0),
            Axis::Altitude => (self.spec.row, lat),
        };
        let x = self
            .cell_metric
            .at(&self.scene, iy * self.grid.nx + col, level, pos);
        let reward = self.reward.of(x) + self.bonus(col, lat) - self.cost(self.lat, lat);
        (self.col, self.lat) = (col, lat);
        self.position_m = pos;
        self.metric_value = x;
        self.slipped = slipped;
        Step {
            next_state: col * self.lateral + lat,
            reward,
            terminated: col + 1 == self.spec.cells_x,
            truncated: false,
        }
    }
}

impl crate::scenario::Scenario for UpDown {
    fn name(&self) -> &'static str {
        "updown"
    }
    fn scene(&self) -> &Scene {
        &self.scene
    }
    fn metric(&self) -> Option<Metric> {
        Some(self.spec.metric)
    }
    fn action_names(&self) -> &'static [&'static str] {
        &ACTION_NAMES
    }
    fn known_model(&self) -> KnownModel {
        UpDown::known_model(self)
    }
    fn centre_m(&self, state: usize) -> [f64; 3] {
        self.cell_centre_m(state)
    }
    fn max_steps(&self) -> usize {
        self.spec.cells_x
    }
    fn start_state(&self) -> usize {
        self.start
    }
    fn is_goal(&self, state: usize) -> bool {
        state == self.goal_state()
    }
    fn goal_centre_m(&self) -> [f64; 3] {
        self.cell_centre_m(self.goal_state())
    }
    fn shortest_steps(&self) -> usize {
        self.spec.cells_x - 1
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
        let (c, l) = self.cell_of(state);
        (c, l, 0)
    }
    fn plan_shape(&self) -> (usize, usize) {
        self.shape()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::tests::scene;
    use aru_radio::PathLossTable;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn rng() -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(11)
    }

    /// The 5 x 5 layout of the paper's figure under its own rule (no energy cost): the tests
    /// below were written on it. (One sequence lands there; the configuration refuses it.)
    fn five() -> UpDownSpec {
        UpDownSpec {
            cells_x: 5,
            rule: RewardRule::Paper,
            ..crate::test_support::updown_spec(150.0)
        }
    }

    #[test]
    fn landing_sequences_by_hand() {
        // 5 columns (4 moves) from row 0 to row 4 of 5: only up, up, up, up.
        assert_eq!(landing_sequences(4, 5, 0, 4), 1);
        // 9 columns (8 moves), 5 rows: many.
        let n = landing_sequences(8, 5, 0, 4);
        assert!(n >= 2, "{n}");
        // Brute force over the 2^8 sequences with clamping.
        let brute = (0..256u32)
            .filter(|code| {
                let mut l = 0usize;
                for k in 0..8 {
                    l = if code >> k & 1 == 1 {
                        (l + 1).min(4)
                    } else {
                        l.saturating_sub(1)
                    };
                }
                l == 4
            })
            .count() as u64;
        assert_eq!(n, brute);
        // One lateral position: every sequence lands, and saturates instead of overflowing.
        assert_eq!(landing_sequences(3, 1, 0, 0), 8);
        assert_eq!(landing_sequences(200, 1, 0, 0), u64::MAX);
    }

    #[test]
    fn moves_clamp_and_advance() {
        let mut e = UpDown::new(
            &scene(),
            &UpDownSpec {
                p_slip: 0.0,
                path_loss_table: false,
                ..five()
            },
        )
        .unwrap();
        let mut r = rng();
        assert_eq!(e.reset(&mut r), 0);
        let st = e.step(DOWN, &mut r);
        assert_eq!(e.cell_of(st.next_state), (1, 0), "clamped at row 0");
        let st = e.step(UP, &mut r);
        assert_eq!(e.cell_of(st.next_state), (2, 1));
        assert!(!st.terminated);
        let p = e.position_m();
        // Path-loss table off: bit-identical to the scene.
        assert_eq!(
            e.last_metric().to_bits(),
            e.scene().access_pl_db(p).to_bits()
        );
        assert!((p[0] - 200.0).abs() <= 40.0 && (p[1] - 120.0).abs() <= 40.0 && p[2] == 150.0);
        e.step(UP, &mut r);
        let st = e.step(UP, &mut r);
        assert_eq!(e.cell_of(st.next_state), (4, 3));
        assert!(st.terminated && !st.truncated);
        // No bonus outside B's row: reward in [0, 1].
        assert!((0.0..=1.0).contains(&st.reward));
        // Top edge clamps.
        e.reset_at(e.state_of(0, 4).unwrap());
        let st = e.step(UP, &mut r);
        assert_eq!(e.cell_of(st.next_state), (1, 4));
    }

    #[test]
    fn landing_bonus_only_in_bs_row_of_the_last_column() {
        let mut sp = five();
        sp.p_slip = 0.0;
        sp.landing_bonus = 5.0;
        let mut e = UpDown::new(&scene(), &sp).unwrap();
        let mut r = rng();
        e.reset_at(e.state_of(3, 3).unwrap());
        let st = e.step(UP, &mut r);
        assert_eq!(st.next_state, e.goal_state());
        assert!(
            st.terminated && st.reward >= 5.0 && st.reward <= 6.0,
            "{st:?}"
        );
        e.reset_at(e.state_of(3, 3).unwrap());
        let st = e.step(DOWN, &mut r);
        assert!(st.terminated && st.reward <= 1.0);
        // Row 4 in an earlier column earns no bonus.
        e.reset_at(e.state_of(2, 3).unwrap());
        assert!(e.step(UP, &mut r).reward <= 1.0);
    }

    #[test]
    fn altitude_axis_moves_levels_along_a_row() {
        let mut sp = five();
        sp.axis = Axis::Altitude;
        sp.row = 2;
        sp.start = 2;
        sp.goal = 0;
        sp.p_slip = 0.0;
        let mut e = UpDown::new(&scene(), &sp).unwrap();
        assert_eq!(e.shape(), (5, 3));
        let mut r = rng();
        e.reset(&mut r);
        assert_eq!(e.cell_centre_m(e.state()), [40.0, 200.0, 200.0]);
        e.step(DOWN, &mut r);
        let p = e.position_m();
        assert!((p[1] - 200.0).abs() <= 40.0 && p[2] == 150.0, "{p:?}");
        // Path-loss table on (the paper spec), one per level: within its bound.
        let err = (e.last_metric() - e.scene().access_pl_db(p)).abs();
        assert!(err <= PathLossTable::MAX_ERROR_DB, "{err}");
        for lat in 0..3 {
            e.reset_at(e.state_of(0, lat).unwrap());
            e.step(lat % 2, &mut r);
            let p = e.position_m();
            let err = (e.last_metric() - e.scene().access_pl_db(p)).abs();
            assert!(err <= PathLossTable::MAX_ERROR_DB, "{p:?}: {err}");
        }
        e.reset(&mut r);
        e.step(DOWN, &mut r);
        e.step(DOWN, &mut r);
        e.step(DOWN, &mut r);
        assert_eq!(e.position_m()[2], 100.0, "clamped at the lowest level");
        let st = e.step(UP, &mut r);
        assert!(st.terminated);
        assert_eq!(e.cell_of(st.next_state), (4, 1));
        let m = e.known_model();
        assert_eq!(m.terminal, vec![12, 13, 14]);
        assert_eq!(e.goal_state(), 12);
    }

    #[test]
    fn known_model_probabilities_sum_to_one_and_merge_at_one_lateral() {
        let e = UpDown::new(&scene(), &five()).unwrap();
        let m = e.known_model();
        let mut sums = vec![vec![0.0; 2]; m.num_states];
        for &(s, a, _, p, _) in &m.transitions {
            sums[s][a] += p;
        }
        for (s, sum) in sums.iter().enumerate() {
            let want = if m.terminal.contains(&s) { 0.0 } else { 1.0 };
            assert!(sum.iter().all(|&x| (x - want).abs() < 1e-15), "{s}");
        }
        // Edge: row 0, down: stays with 0.9, slips up with 0.1.
        let t: Vec<_> = m
            .transitions
            .iter()
            .filter(|t| t.0 == 0 && t.1 == DOWN)
            .collect();
        assert_eq!(t.len(), 2);
        assert_eq!((t[0].2, t[0].3), (5, 0.9));
        assert_eq!((t[1].2, t[1].3), (6, 0.1));
        let mut sp = five();
        sp.cells_y = 1;
        sp.goal = 0;
        let m = UpDown::new(&scene(), &sp).unwrap().known_model();
        assert!(m.transitions.iter().all(|t| t.3 == 1.0));
        assert_eq!(m.transitions.len(), 4 * 2);
    }

    #[test]
    fn sampled_rewards_and_slips_match_the_known_model() {
        let mut sp = five();
        sp.p_slip = 0.1;
        sp.landing_bonus = 1.0;
        let mut e = UpDown::new(&scene(), &sp).unwrap();
        let m = e.known_model();
        let mut r = rng();
        // From (1, 2) up, and from (3, 3) up (into B's row, with the bonus).
        for (c, l) in [(1, 2), (3, 3)] {
            let s = e.state_of(c, l).unwrap();
            let want_r: f64 = m
                .transitions
                .iter()
                .filter(|t| t.0 == s && t.1 == UP)
                .map(|t| t.3 * t.4)
                .sum();
            let n = 40_000;
            let (mut sum, mut sum2, mut slips) = (0.0, 0.0, 0usize);
            for _ in 0..n {
                e.reset_at(s);
                let st = e.step(UP, &mut r);
                sum += st.reward;
                sum2 += st.reward * st.reward;
                if e.last_slipped() {
                    slips += 1;
                    assert_eq!(e.cell_of(st.next_state), (c + 1, l - 1));
                } else {
                    assert_eq!(e.cell_of(st.next_state), (c + 1, l + 1));
                }
            }
            let nf = n as f64;
            let mean = sum / nf;
            let se = ((sum2 / nf - mean * mean) / nf).sqrt();
            // The midpoint rule (k = 8) is exact to well below this tolerance.
            assert!(
                (mean - want_r).abs() < 5.0 * se + 1e-4,
                "({c},{l}): {mean} vs {want_r}, se {se}"
            );
            let freq = slips as f64 / nf;
            let se_p = (0.1 * 0.9 / nf).sqrt();
            assert!((freq - 0.1).abs() < 5.0 * se_p, "slip frequency {freq}");
        }
    }

    #[test]
    fn dp_value_matches_flying_the_dp_policy() {
        let mut sp = five();
        sp.p_slip = 0.2;
        sp.landing_bonus = 2.0;
        let mut e = UpDown::new(&scene(), &sp).unwrap();
        let m = e.known_model();
        // Undiscounted backward induction: every path lasts cells_x - 1 steps.
        let mut v = vec![0.0; m.num_states];
        let mut pi = vec![0usize; m.num_states];
        for _ in 0..sp.cells_x {
            let mut q = vec![[0.0f64; 2]; m.num_states];
            for &(s, a, s2, p, r) in &m.transitions {
                q[s][a] += p * (r + v[s2]);
            }
            for s in 0..m.num_states {
                if !m.terminal.contains(&s) {
                    pi[s] = if q[s][UP] >= q[s][DOWN] { UP } else { DOWN };
                    v[s] = q[s][pi[s]];
                }
            }
        }
        let mut r = rng();
        let n = 20_000;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            let mut s = e.reset(&mut r);
            let mut g = 0.0;
            loop {
                let st = e.step(pi[s], &mut r);
                g += st.reward;
                s = st.next_state;
                if st.terminated {
                    break;
                }
            }
            sum += g;
            sum2 += g * g;
        }
        let nf = n as f64;
        let mean = sum / nf;
        let se = ((sum2 / nf - mean * mean) / nf).sqrt();
        assert!(
            (mean - v[m.start]).abs() < 5.0 * se + 1e-4,
            "{mean} vs {}",
            v[m.start]
        );
        // With the bonus at 2 the policy steers toward B's row.
        assert_eq!(pi[m.start], UP);
    }

    #[test]
    fn the_section_check_names_each_field() {
        let bad = |f: &dyn Fn(&mut UpDownParams)| -> Vec<String> {
            let mut p = crate::test_support::updown_params();
            f(&mut p);
            p.check()
                .unwrap_err()
                .into_iter()
                .map(|e| format!("{}: {}", e.field, e.message))
                .collect()
        };
        assert_eq!(
            bad(&|p| p.columns = 1),
            ["columns: 1 is out of range; allowed 2 to 1000"]
        );
        assert_eq!(
            bad(&|p| p.goal = 5),
            ["goal: 5 is outside the 5 rows (updown.rows); allowed -5 to 4"]
        );
        assert!(bad(&|p| p.p_slip = 1.5)[0].starts_with("p_slip: 1.5 is out of range"));
        assert!(bad(&|p| p.p_slip = f64::NAN)[0].starts_with("p_slip: NaN"));
        assert!(bad(&|p| p.landing_bonus = f64::INFINITY)[0].starts_with("landing_bonus"));
        assert!(
            bad(&|p| {
                p.axis = Axis::Altitude;
                p.goal = 0;
                p.row = 5;
            })[0]
                .starts_with("row: 5 is out of range; allowed 0 to 4")
        );
        assert!(bad(&|p| p.altitude_levels_m.clear())[0].contains("at least two levels"));
        // Five columns leave one landing sequence: the rewards cannot decide the path.
        let e = bad(&|p| p.columns = 5);
        assert!(
            e[0].starts_with("columns: 5 columns leave 1 sequence(s)"),
            "{e:?}"
        );
        for a in [Axis::Lateral, Axis::Altitude] {
            assert_eq!(serde_json::to_value(a).unwrap(), a.name());
            assert_eq!(serde_json::from_value::<Axis>(a.name().into()).unwrap(), a);
        }
    }
}
