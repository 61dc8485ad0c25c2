//! Scenario 3, the mission: a flight with a budget over ground users (docs/model.md §11).
//!
//! The UAV leaves a start cell, serves the ground users (the scene's clusters: generated, or
//! the points of a scene file) from the cell it enters at every move, and has a budget of
//! `T` moves (given, or a battery in joules converted to moves at the cruise speed) to be back
//! at a landing cell. Bayerlein, De Kerret and Gesbert (SPAWC 2018), as implemented in
//! cfoh/UAV-Trajectory-Optimization, is one configuration of it
//! (`examples/scenes/bayerlein2018.toml`).
//!
//! * **State**: `t * cells + cell`, `t` the moves made (`0..=T`), `cell = iy * cells_x + ix`;
//!   one more state, the last, is the refused-move sink ([`Mission::refused_state`]). The
//!   problem is Markov in (cell, moves left) and acyclic, so its optimum is exact.
//! * **Actions**: [`NORTH`] (+y), [`SOUTH`], [`EAST`] (+x), [`WEST`], and [`HOVER`] when
//!   `hover` is on. A move off the grid or into a blocked cell (no-fly zone, or a building at
//!   least as high as the flight) is either **masked** (not offered: [`Env::legal_actions`];
//!   taken anyway it ends the flight in the refused state with [`REFUSED_MOVE_REWARD`]) or a
//!   **bump** (the UAV stays, as a hover, and pays `bump_penalty`).
//! * **Reward** of the move entering cell `c` as move `t`: the base `b = m(c) - w E` with
//!   `m(c)` the user metric at `c`'s centre (min, sum or mean over the users of their rate,
//!   no co-channel interference; or each user's end-to-end rate through the relay) and
//!   or one of the scene's own link metrics (`sinr`, `e2e-rate`, `fronthaul-rate`); and
//!   `w E` the energy cost of the move (`energy_cost_per_kj` per kJ of propulsion energy).
//!   Landing rules, all data: entering the landing cell before the budget is spent ends the
//!   flight (when `land_on_entry`) and pays `b + b k (T - t)` plus the landing bonus, `k` =
//!   `early_factor_per_move_left`; being at the landing cell at move `T` pays
//!   `b + b (f_on - 1)` plus the bonus; being elsewhere at move `T` pays
//!   `b + b (f_miss - 1) - not_landed_penalty`. cfoh's rules are `k = -1`, `f_on = 1`,
//!   `f_miss = -9`, no bonus or penalty (an early landing at move `t` pays `(t - 49)` times
//!   the base, not being back pays `-9` times it), written in that form so that the rewards
//!   agree with cfoh's to the last bit.
//! * **Ends**: terminated when it lands early, at move `T`, or on a refused move. The
//!   metric of every cell is computed once; a step is a table lookup (no allocation).

use crate::cells::{KnownModel, ScenarioError};
use crate::energy::PowerModel;
use crate::reward::RewardRule;
use crate::scene::{Metric, Scene};
use crate::uav::UavFlight;
use aru_params::{Checks, FieldError, Section, resolve_index};
use aru_radio::{LogDistance, dbm_to_w, user_rate_bps_hz};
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
/// Action `hover` (with `hover` on).
pub const HOVER: usize = 4;
/// Action names, indexed by action number.
pub const ACTION_NAMES: [&str; 5] = ["north", "south", "east", "west", "hover"];

/// The reward of a masked move taken anyway (it ends the flight in the refused state): low
/// enough that no optimum uses one while a legal move exists, finite so that sums stay exact.
pub const REFUSED_MOVE_REWARD: f64 = -1.0e9;

/// The most cells of a mission grid.
pub const MAX_MISSION_CELLS: usize = 1 << 20;
/// The most states `(T + 1) x cells` of a mission.
pub const MAX_MISSION_STATES: usize = 50_000_000;

/// What a move into a cell it may not enter does (`mission.invalid_moves`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InvalidMoves {
    /// Not offered: only the legal moves are (cfoh's convention, Gymnasium's `action_mask`).
    Masked,
    /// Offered; the UAV stays where it is and pays `bump_penalty`.
    Bump,
}

/// The per-move user metric (`mission.metric`), bit/s/Hz.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UserMetric {
    /// The smallest user rate (cfoh's reward).
    MinRate,
    /// The sum of the user rates (the SPAWC paper's eq. 6).
    SumRate,
    /// The mean user rate.
    MeanRate,
    /// The smallest end-to-end relay rate `min(user rate, fronthaul rate)` over the users.
    MinE2eRate,
    /// The scene's access SINR of the sub-region under the UAV (co-channel as `[radio]`
    /// says), dB.
    Sinr,
    /// The scene's end-to-end rate of the sub-region under the UAV, bit/s/Hz.
    E2eRate,
    /// The fronthaul rate to the associated tower, bit/s/Hz.
    FronthaulRate,
}

impl UserMetric {
    /// The name, as typed.
    pub fn name(self) -> &'static str {
        match self {
            Self::MinRate => "min-rate",
            Self::SumRate => "sum-rate",
            Self::MeanRate => "mean-rate",
            Self::MinE2eRate => "min-e2e-rate",
            Self::Sinr => "sinr",
            Self::E2eRate => "e2e-rate",
            Self::FronthaulRate => "fronthaul-rate",
        }
    }

    /// The scene metric it is, for the metrics of the scene's own links.
    pub fn scene_metric(self) -> Option<Metric> {
        match self {
            Self::Sinr => Some(Metric::Sinr),
            Self::E2eRate => Some(Metric::E2eRate),
            Self::FronthaulRate => Some(Metric::FronthaulRate),
            _ => None,
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        if self == Self::Sinr { "dB" } else { "bit/s/Hz" }
    }
}

/// The users' channel (`mission.channel`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UserChannel {
    /// [`LogDistance`] (`[mission.log_distance]`), LoS from the scene file's buildings (every
    /// link LoS without one).
    LogDistance,
    /// The access links' Al-Hourani model of `[radio]` (geometric or probabilistic LoS as
    /// `radio.los_model` says).
    A2g,
}

/// The noise a user's SNR is formed with (`mission.noise`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NoiseReference {
    /// The receiver's noise power over `radio.bandwidth_hz` with `radio.noise_figure_db`.
    Bandwidth,
    /// The thermal noise density `-174 dBm/Hz` plus `radio.noise_figure_db`, without a
    /// bandwidth (cfoh's SNR: power over a noise density).
    Density,
}

/// `[mission]`: scenario 3 as configured. Its [`Section::check`] gives the
/// [`MissionChecked`] that [`MissionSpec::new`] builds from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionParams {
    /// Cells along x over the area.
    pub cells_x: usize,
    /// Cells along y over the area.
    pub cells_y: usize,
    /// Where a cell's centre lies from its middle, `[dx_m, dy_m]` (cfoh's integer pixel
    /// division puts it 1 m west and 1 m north).
    pub centre_offset_m: [f64; 2],
    /// Start cell `[ix, iy]` (negative: from the far edge).
    pub start: [i64; 2],
    /// Landing cell `[ix, iy]`.
    pub landing: [i64; 2],
    /// Flight budget in moves (when `budget_j` is 0).
    pub budget_moves: usize,
    /// Flight budget in joules of propulsion energy, converted to moves of one cell at the
    /// cruise speed (`floor(budget_j / E_move)`); 0 to use `budget_moves`.
    pub budget_j: f64,
    /// Offer a hover action.
    pub hover: bool,
    /// Moves into the edge or a blocked cell: masked or bumps.
    pub invalid_moves: InvalidMoves,
    /// The penalty of a bump.
    pub bump_penalty: f64,
    /// The per-move user metric.
    pub metric: UserMetric,
    /// The users' channel.
    pub channel: UserChannel,
    /// The noise of a user's SNR.
    pub noise: NoiseReference,
    /// The log-distance model (`channel = "log-distance"`).
    pub log_distance: LogDistance,
    /// Reward per kJ of propulsion energy spent by a move.
    pub energy_cost_per_kj: f64,
    /// Entering the landing cell before the budget is spent lands (ends the flight).
    pub land_on_entry: bool,
    /// `k`: an early landing with `T - t` moves left pays `b + b k (T - t)`.
    pub early_factor_per_move_left: f64,
    /// `f_on`: landing at move `T` pays `b f_on`.
    pub on_time_factor: f64,
    /// `f_miss`: not being at the landing cell at move `T` pays `b f_miss` ...
    pub not_landed_factor: f64,
    /// ... minus this penalty.
    pub not_landed_penalty: f64,
    /// Added to the reward of a landing (early or on time).
    pub landing_bonus: f64,
}

/// A checked `[mission]` with its cells resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionChecked {
    params: MissionParams,
    start: [usize; 2],
    landing: [usize; 2],
}

impl MissionChecked {
    /// The section as written.
    pub fn params(&self) -> &MissionParams {
        &self.params
    }
}

impl Section for MissionParams {
    type Checked = MissionChecked;
    fn check(&self) -> Result<MissionChecked, Vec<FieldError>> {
        let mut c = Checks::new();
        c.count("cells_x", self.cells_x, 1, 4096);
        c.count("cells_y", self.cells_y, 1, 4096);
        let (nx, ny) = (self.cells_x, self.cells_y);
        let sized = c.is_ok();
        if sized && nx * ny < 2 {
            c.push("cells_x", "a mission needs at least 2 cells".into());
        }
        if sized && nx * ny > MAX_MISSION_CELLS {
            c.push(
                "cells_x",
                format!(
                    "{nx} x {ny} = {} cells; allowed at most {MAX_MISSION_CELLS}",
                    nx * ny
                ),
            );
        }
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
        let landing = cell(&mut c, "landing", self.landing);
        for (i, v) in self.centre_offset_m.iter().enumerate() {
            c.range(&format!("centre_offset_m[{i}]"), *v, -1.0e6, 1.0e6, " m");
        }
        c.count("budget_moves", self.budget_moves, 1, 1_000_000);
        c.range("budget_j", self.budget_j, 0.0, 1.0e12, " J");
        c.range("bump_penalty", self.bump_penalty, -1.0e6, 1.0e6, "");
        c.range(
            "energy_cost_per_kj",
            self.energy_cost_per_kj,
            0.0,
            1.0e6,
            "",
        );
        for (field, v) in [
            (
                "early_factor_per_move_left",
                self.early_factor_per_move_left,
            ),
            ("on_time_factor", self.on_time_factor),
            ("not_landed_factor", self.not_landed_factor),
            ("not_landed_penalty", self.not_landed_penalty),
            ("landing_bonus", self.landing_bonus),
        ] {
            c.range(field, v, -1.0e6, 1.0e6, "");
        }
        let ld = &self.log_distance;
        c.range(
            "log_distance.ref_loss_db",
            ld.ref_loss_db,
            -100.0,
            300.0,
            " dB",
        );
        c.positive("log_distance.ref_distance_m", ld.ref_distance_m, " m");
        c.range("log_distance.exponent", ld.exponent, 0.0, 10.0, "");
        c.range(
            "log_distance.nlos_excess_db",
            ld.nlos_excess_db,
            0.0,
            300.0,
            " dB",
        );
        if self.metric == UserMetric::MinE2eRate && self.channel == UserChannel::LogDistance {
            c.push_hint(
                "metric",
                "\"min-e2e-rate\" combines the users' rates with the [radio] fronthaul, whose model is the A2G one".into(),
                "use mission.channel = \"a2g\", or a user metric (min-rate, sum-rate, mean-rate)",
            );
        }
        let params = self.clone();
        match (start, landing) {
            (Some(start), Some(landing)) => c.finish(|| MissionChecked {
                params,
                start,
                landing,
            }),
            _ => Err(c.into_errors()),
        }
    }
}

/// Parameters of the mission: a checked `[mission]` with the UAV's flight. Built only by
/// [`MissionSpec::new`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissionSpec {
    /// The section.
    pub params: MissionParams,
    /// Start cell.
    pub start: [usize; 2],
    /// Landing cell.
    pub landing: [usize; 2],
    /// Flight altitude, m.
    pub altitude_m: f64,
    /// Cruise speed, m/s.
    pub speed_mps: f64,
    /// The power model.
    pub power: PowerModel,
}

impl MissionSpec {
    /// The mission of a checked `[mission]` flown by `uav`.
    pub fn new(mission: &MissionChecked, uav: &UavFlight) -> Self {
        Self {
            params: mission.params.clone(),
            start: mission.start,
            landing: mission.landing,
            altitude_m: uav.altitude_m,
            speed_mps: uav.speed_mps,
            power: uav.power,
        }
    }

    /// The budget in moves: `budget_moves`, or the battery's moves at the cruise speed over
    /// `cell` m (at least 1).
    pub fn budget_moves(&self, cell_m: f64) -> usize {
        if self.params.budget_j > 0.0 {
            let e_move = self.power.power_w(self.speed_mps) * cell_m / self.speed_mps;
            ((self.params.budget_j / e_move).floor() as usize).max(1)
        } else {
            self.params.budget_moves
        }
    }

    /// States and actions (for the memory estimate), on an area of `area_m`.
    pub fn states_actions(&self, area_m: [f64; 2]) -> (u64, u64) {
        let p = &self.params;
        let cells = (p.cells_x as u64).saturating_mul(p.cells_y as u64);
        let cell_m = 0.5 * (area_m[0] / p.cells_x as f64 + area_m[1] / p.cells_y as f64);
        let t = self.budget_moves(cell_m) as u64;
        (
            cells.saturating_mul(t + 1).saturating_add(1),
            if p.hover { 5 } else { 4 },
        )
    }
}

/// The mission environment: the metric, the reward base and the legal moves of every cell
/// computed once; allocation-free per step.
#[derive(Debug, Clone)]
pub struct Mission {
    scene: Scene,
    spec: MissionSpec,
    nx: usize,
    ny: usize,
    cell_m: [f64; 2],
    budget: usize,
    num_actions: usize,
    blocked: std::sync::Arc<[bool]>,
    /// Legal actions of every cell (every action with bumps).
    legal: std::sync::Arc<[u64]>,
    /// User metric at every cell's centre.
    metric: std::sync::Arc<[f64]>,
    /// The users' rates at every cell, `[cell * users + user]`.
    user_rates: std::sync::Arc<[f64]>,
    users: usize,
    /// Energy cost of a move and of a hover (or bump).
    move_cost: f64,
    hover_cost: f64,
    move_energy_j: f64,
    hover_energy_j: f64,
    step_time_s: f64,
    start: usize,
    landing: usize,
    shortest: usize,
    expected_metric: std::sync::Arc<[f64]>,
    expected_reward: std::sync::Arc<[f64]>,
    // Episode cursor.
    cell: usize,
    t: usize,
    refused: bool,
    last_metric: f64,
}

impl Mission {
    /// Builds the mission over `scene` (cloned). It fails where the scene decides: the start or
    /// landing cell blocked, the landing cell out of reach within the budget, or a metric that
    /// is not finite.
    pub fn new(scene: &Scene, spec: &MissionSpec) -> Result<Self, ScenarioError> {
        let p = &spec.params;
        let (nx, ny) = (p.cells_x, p.cells_y);
        let n = nx * ny;
        let cell_m = [scene.layout.x_m / nx as f64, scene.layout.y_m / ny as f64];
        let step_m = 0.5 * (cell_m[0] + cell_m[1]);
        let budget = spec.budget_moves(step_m);
        let centre = |c: usize| -> [f64; 3] {
            let (ix, iy) = (c % nx, c / nx);
            [
                (ix as f64 + 0.5) * cell_m[0] + p.centre_offset_m[0],
                (iy as f64 + 0.5) * cell_m[1] + p.centre_offset_m[1],
                spec.altitude_m,
            ]
        };
        let blocked: Vec<bool> = (0..n)
            .map(|c| {
                let [x, y, h] = centre(c);
                scene.city().is_some_and(|city| city.is_blocked(x, y, h))
            })
            .collect();
        let start = spec.start[1] * nx + spec.start[0];
        let landing = spec.landing[1] * nx + spec.landing[0];
        for (which, cell, c) in [
            ("start", spec.start, start),
            ("landing", spec.landing, landing),
        ] {
            if blocked[c] {
                return Err(ScenarioError::Blocked { which, cell });
            }
        }
        let users = scene.layout.clusters_m.len();
        let rates_at = |pos: [f64; 3]| user_rates(scene, p, pos);
        let mut user_rates_all = Vec::with_capacity(n * users);
        let mut metric = Vec::with_capacity(n);
        for (c, &is_blocked) in blocked.iter().enumerate() {
            let pos = centre(c);
            let rates = rates_at(pos);
            let fronthaul = if p.metric == UserMetric::MinE2eRate {
                scene.fronthaul_rate_bps_hz(pos)
            } else {
                f64::NAN
            };
            let m = match p.metric.scene_metric() {
                Some(sm) => scene.metric(sm, pos),
                None => combine(p.metric, &rates, fronthaul),
            };
            if !m.is_finite() && !is_blocked {
                return Err(ScenarioError::NotFinite {
                    metric: p.metric.name(),
                    state: c,
                    value: m,
                });
            }
            metric.push(m);
            user_rates_all.extend_from_slice(&rates);
        }
        let num_actions = if p.hover { 5 } else { 4 };
        let full = (1u64 << num_actions) - 1;
        let legal: Vec<u64> = (0..n)
            .map(|c| match p.invalid_moves {
                InvalidMoves::Bump => full,
                InvalidMoves::Masked => (0..num_actions)
                    .filter(|&a| a == HOVER || neighbour(nx, ny, c, a).is_some_and(|d| !blocked[d]))
                    .fold(0, |m, a| m | 1 << a),
            })
            .collect();
        if let Some(c) = (0..n).find(|&c| !blocked[c] && legal[c] == 0) {
            return Err(ScenarioError::Unreachable {
                start: [c % nx, c / nx],
                goal: spec.landing,
            });
        }
        let move_energy_j = spec.power.power_w(spec.speed_mps) * step_m / spec.speed_mps;
        let step_time_s = step_m / spec.speed_mps;
        let hover_energy_j = spec.power.hover_energy_j(step_time_s);
        let per_j = p.energy_cost_per_kj / 1000.0;
        let mut w = Self {
            scene: scene.clone(),
            spec: spec.clone(),
            nx,
            ny,
            cell_m,
            budget,
            num_actions,
            blocked: blocked.into(),
            legal: legal.into(),
            metric: metric.into(),
            user_rates: user_rates_all.into(),
            users,
            move_cost: per_j * move_energy_j,
            hover_cost: per_j * hover_energy_j,
            move_energy_j,
            hover_energy_j,
            step_time_s,
            start,
            landing,
            shortest: 0,
            expected_metric: Vec::new().into(),
            expected_reward: Vec::new().into(),
            cell: start,
            t: 0,
            refused: false,
            last_metric: f64::NAN,
        };
        let dist = w.distances_to_landing();
        if dist[start] == usize::MAX || dist[start] > budget {
            return Err(ScenarioError::Unreachable {
                start: spec.start,
                goal: spec.landing,
            });
        }
        w.shortest = dist[start];
        let ns = w.num_states();
        let mut expected_metric: Vec<f64> = (0..ns)
            .map(|s| w.metric.get(s % n).copied().unwrap_or(f64::NAN))
            .collect();
        let mut expected_reward: Vec<f64> = (0..ns)
            .map(|s| {
                w.metric
                    .get(s % n)
                    .map(|m| m - w.move_cost)
                    .unwrap_or(f64::NAN)
            })
            .collect();
        expected_metric[ns - 1] = f64::NAN;
        expected_reward[ns - 1] = f64::NAN;
        w.expected_metric = expected_metric.into();
        w.expected_reward = expected_reward.into();
        Ok(w)
    }

    /// Fewest moves from every cell to the landing cell (BFS over legal moves), `usize::MAX`
    /// where it cannot be reached.
    fn distances_to_landing(&self) -> Vec<usize> {
        let n = self.nx * self.ny;
        let mut d = vec![usize::MAX; n];
        d[self.landing] = 0;
        let mut queue = std::collections::VecDeque::from([self.landing]);
        while let Some(c) = queue.pop_front() {
            for a in [NORTH, SOUTH, EAST, WEST] {
                if let Some(b) = neighbour(self.nx, self.ny, c, a)
                    && !self.blocked[b]
                    && d[b] == usize::MAX
                {
                    d[b] = d[c] + 1;
                    queue.push_back(b);
                }
            }
        }
        d
    }

    /// The spec.
    pub fn spec(&self) -> &MissionSpec {
        &self.spec
    }
    /// Cells along x and y.
    pub fn shape(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }
    /// The budget `T` in moves.
    pub fn budget(&self) -> usize {
        self.budget
    }
    /// The refused-move sink.
    pub fn refused_state(&self) -> usize {
        self.num_states() - 1
    }
    /// The state of cell `(ix, iy)` after `t` moves.
    pub fn state_of(&self, ix: usize, iy: usize, t: usize) -> usize {
        t * self.nx * self.ny + iy * self.nx + ix
    }
    /// `(ix, iy, t)` of a state (the refused state gives `(0, 0, T + 1)`).
    pub fn cell_of(&self, state: usize) -> (usize, usize, usize) {
        let n = self.nx * self.ny;
        if state >= n * (self.budget + 1) {
            return (0, 0, self.budget + 1);
        }
        let c = state % n;
        (c % self.nx, c / self.nx, state / n)
    }
    /// Whether a cell (`iy * cells_x + ix`) may not be entered.
    pub fn is_blocked_cell(&self, cell: usize) -> bool {
        self.blocked[cell]
    }
    /// The user metric at every cell's centre, bit/s/Hz (NaN in a blocked cell where the
    /// metric is not finite).
    pub fn cell_metric(&self) -> &[f64] {
        &self.metric
    }
    /// The users' rates at a cell, bit/s/Hz.
    pub fn user_rates_at(&self, cell: usize) -> &[f64] {
        &self.user_rates[cell * self.users..(cell + 1) * self.users]
    }
    /// Number of users.
    pub fn users(&self) -> usize {
        self.users
    }
    /// Propulsion energy of a move and of a hover (or bump), J.
    pub fn move_energy_j(&self) -> (f64, f64) {
        (self.move_energy_j, self.hover_energy_j)
    }
    /// The centre of a cell, m.
    pub fn cell_centre_m(&self, cell: usize) -> [f64; 3] {
        let p = &self.spec.params;
        let (ix, iy) = (cell % self.nx, cell / self.nx);
        [
            (ix as f64 + 0.5) * self.cell_m[0] + p.centre_offset_m[0],
            (iy as f64 + 0.5) * self.cell_m[1] + p.centre_offset_m[1],
            self.spec.altitude_m,
        ]
    }
    /// The state after `steps` moves.
    pub fn steps(&self) -> usize {
        self.t
    }
    /// The current state.
    pub fn state(&self) -> usize {
        if self.refused {
            self.refused_state()
        } else {
            self.t * self.nx * self.ny + self.cell
        }
    }

    /// Whether a state ends the flight (no action from it).
    pub fn is_terminal(&self, state: usize) -> bool {
        let n = self.nx * self.ny;
        let (c, t) = (state % n, state / n);
        t >= self.budget
            || self.blocked[c]
            || (self.spec.params.land_on_entry && t >= 1 && c == self.landing)
    }

    /// The outcome of `action` from cell `cell` after `t` moves (`t < T`): the next cell (or
    /// `None` for a refused move), the reward and whether the flight ends.
    #[inline]
    fn outcome(&self, cell: usize, t: usize, action: usize) -> (Option<usize>, f64, bool) {
        let p = &self.spec.params;
        let legal = self.legal[cell] >> action & 1 == 1 && action < self.num_actions;
        if !legal {
            return (None, REFUSED_MOVE_REWARD, true);
        }
        let (next, cost) = if action == HOVER {
            (cell, self.hover_cost)
        } else {
            match neighbour(self.nx, self.ny, cell, action) {
                Some(d) if !self.blocked[d] => (d, self.move_cost),
                // A bump (only reachable with bumps: masked moves are refused above).
                _ => (cell, self.hover_cost + p.bump_penalty),
            }
        };
        let t2 = t + 1;
        let base = self.metric[next] - cost;
        let at_landing = next == self.landing;
        if at_landing && p.land_on_entry && t2 < self.budget {
            let left = (self.budget - t2) as f64;
            let r = base + base * (p.early_factor_per_move_left * left) + p.landing_bonus;
            return (Some(next), r, true);
        }
        if t2 == self.budget {
            let r = if at_landing {
                base + base * (p.on_time_factor - 1.0) + p.landing_bonus
            } else {
                base + base * (p.not_landed_factor - 1.0) - p.not_landed_penalty
            };
            return (Some(next), r, true);
        }
        (Some(next), base, false)
    }

    /// The exact return of a sequence of actions from the start (stopping where the flight
    /// ends), with the cells visited (the start first) and whether it landed.
    pub fn fly_actions(&self, actions: &[usize]) -> (f64, Vec<usize>, bool) {
        let (mut cell, mut g, mut cells) = (self.start, 0.0, vec![self.start]);
        for (t, &a) in actions.iter().enumerate() {
            let (next, r, end) = self.outcome(cell, t, a);
            g += r;
            match next {
                Some(c) => cell = c,
                None => return (g, cells, false),
            }
            cells.push(cell);
            if end {
                break;
            }
        }
        (g, cells, cell == self.landing)
    }

    /// The known model: deterministic, every non-terminal `(cell, t)` with its outcomes.
    pub fn known_model(&self) -> KnownModel {
        let n = self.nx * self.ny;
        let ns = self.num_states();
        let refused = ns - 1;
        let mut terminal = Vec::new();
        let mut transitions = Vec::new();
        for s in 0..ns {
            if s == refused || self.is_terminal(s) {
                terminal.push(s);
                continue;
            }
            let (c, t) = (s % n, s / n);
            for a in 0..self.num_actions {
                let (next, r, _) = self.outcome(c, t, a);
                let s2 = match next {
                    Some(d) => (t + 1) * n + d,
                    None => refused,
                };
                transitions.push((s, a, s2, 1.0, r));
            }
        }
        KnownModel {
            num_states: ns,
            num_actions: self.num_actions,
            start: self.start,
            terminal,
            transitions,
            deadline_penalty: 0.0,
        }
    }
}

/// The cell next to `cell` in direction `action`, `None` off the grid.
#[inline]
pub(crate) fn neighbour(nx: usize, ny: usize, cell: usize, action: usize) -> Option<usize> {
    let (ix, iy) = (cell % nx, cell / nx);
    match action {
        NORTH if iy + 1 < ny => Some(cell + nx),
        SOUTH if iy > 0 => Some(cell - nx),
        EAST if ix + 1 < nx => Some(cell + 1),
        WEST if ix > 0 => Some(cell - 1),
        _ => None,
    }
}

/// Every user's rate at the UAV position `uav`, bit/s/Hz, without co-channel interference.
fn user_rates(scene: &Scene, p: &MissionParams, uav: [f64; 3]) -> Vec<f64> {
    let noise_dbm = match p.noise {
        NoiseReference::Bandwidth => scene.noise_dbm(),
        NoiseReference::Density => -174.0 + scene.noise_figure_db(),
    };
    let noise_w = dbm_to_w(noise_dbm);
    let layout = &scene.layout;
    layout
        .clusters_m
        .iter()
        .enumerate()
        .map(|(i, &user)| {
            let tx_w = dbm_to_w(scene.cluster_tx_power_dbm()[i]);
            let gain = match p.channel {
                UserChannel::LogDistance => {
                    let los = scene.city().is_none_or(|c| c.line_of_sight(uav, user));
                    let d = distance_m(uav, user);
                    p.log_distance.gain(d, los)
                }
                UserChannel::A2g => {
                    let model = scene.access_model(layout.cluster_subregion[i]);
                    10f64.powf(-scene.link_pl_db(model, uav, user) / 10.0)
                }
            };
            user_rate_bps_hz(tx_w, gain, noise_w)
        })
        .collect()
}

/// The 3-D distance, summed as `dh^2 + dx^2 + dy^2` (cfoh's order, so the rates agree to the
/// bit).
#[inline]
fn distance_m(a: [f64; 3], b: [f64; 3]) -> f64 {
    let (dx, dy, dh) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    (dh * dh + dx * dx + dy * dy).sqrt()
}

/// The user metric of the users' rates (and the fronthaul rate, for the relay's).
fn combine(metric: UserMetric, rates: &[f64], fronthaul: f64) -> f64 {
    if rates.is_empty() {
        return f64::NAN;
    }
    match metric {
        UserMetric::MinRate => rates.iter().copied().fold(f64::INFINITY, f64::min),
        UserMetric::SumRate => rates.iter().sum(),
        UserMetric::MeanRate => rates.iter().sum::<f64>() / rates.len() as f64,
        UserMetric::MinE2eRate => rates
            .iter()
            .map(|r| r.min(fronthaul))
            .fold(f64::INFINITY, f64::min),
        UserMetric::Sinr | UserMetric::E2eRate | UserMetric::FronthaulRate => f64::NAN,
    }
}

impl Env for Mission {
    fn num_states(&self) -> usize {
        self.nx * self.ny * (self.budget + 1) + 1
    }
    fn num_actions(&self) -> usize {
        self.num_actions
    }
    fn reset<R: Rng + ?Sized>(&mut self, _rng: &mut R) -> usize {
        self.cell = self.start;
        self.t = 0;
        self.refused = false;
        self.last_metric = f64::NAN;
        self.start
    }
    #[inline]
    fn step<R: Rng + ?Sized>(&mut self, action: usize, _rng: &mut R) -> Step {
        let (next, reward, terminated) = self.outcome(self.cell, self.t, action);
        self.t += 1;
        match next {
            Some(c) => {
                self.cell = c;
                self.last_metric = self.metric[c];
            }
            None => self.refused = true,
        }
        Step {
            next_state: self.state(),
            reward,
            terminated,
            truncated: false,
        }
    }
    #[inline]
    fn legal_actions(&self, state: usize) -> u64 {
        let n = self.nx * self.ny;
        if state >= n * (self.budget + 1) {
            return (1 << self.num_actions) - 1;
        }
        self.legal[state % n]
    }
}

impl crate::scenario::Scenario for Mission {
    fn name(&self) -> &'static str {
        "mission"
    }
    fn scene(&self) -> &Scene {
        &self.scene
    }
    fn metric(&self) -> Option<Metric> {
        None
    }
    fn metric_name(&self) -> &'static str {
        self.spec.params.metric.name()
    }
    fn metric_unit(&self) -> &'static str {
        self.spec.params.metric.unit()
    }
    fn action_names(&self) -> &'static [&'static str] {
        &ACTION_NAMES[..self.num_actions]
    }
    fn known_model(&self) -> KnownModel {
        Mission::known_model(self)
    }
    fn centre_m(&self, state: usize) -> [f64; 3] {
        let n = self.nx * self.ny;
        self.cell_centre_m(if state >= n * (self.budget + 1) {
            self.start
        } else {
            state % n
        })
    }
    fn max_steps(&self) -> usize {
        self.budget
    }
    fn start_state(&self) -> usize {
        self.start
    }
    fn is_goal(&self, state: usize) -> bool {
        let n = self.nx * self.ny;
        state < n * (self.budget + 1) && state % n == self.landing && state >= n
    }
    fn goal_centre_m(&self) -> [f64; 3] {
        self.cell_centre_m(self.landing)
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
        self.cell_centre_m(self.cell)
    }
    fn last_metric(&self) -> f64 {
        self.last_metric
    }
    fn cell_edges_m(&self) -> (Vec<f64>, Vec<f64>) {
        (
            (0..=self.nx).map(|i| i as f64 * self.cell_m[0]).collect(),
            (0..=self.ny).map(|i| i as f64 * self.cell_m[1]).collect(),
        )
    }
    fn rule_name(&self) -> &'static str {
        "mission"
    }
    fn rule(&self) -> Option<RewardRule> {
        None
    }
    fn step_time_s(&self) -> f64 {
        self.step_time_s
    }
    fn plan_cell(&self, state: usize) -> (usize, usize, usize) {
        self.cell_of(state)
    }
    fn plan_shape(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }
}
