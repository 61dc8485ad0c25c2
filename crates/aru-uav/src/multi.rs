//! Several UAVs in one airspace: the mission (docs/model.md §11) flown by a team of
//! `N = 2..=4` UAVs with simultaneous moves (docs/model.md §12).
//!
//! The team reuses one [`Mission`]'s tables: its cells, blocked cells and per-cell masks, its
//! per-cell per-user rates, its energy costs and its landing keys. `[multi]` adds each UAV's
//! start and landing cell, the separation and the penalty of a conflicting move.
//!
//! * **Joint state**: every UAV's *code*, its cell (`iy * cells_x + ix`) or `cells` once it
//!   has landed, and the moves made `t`: `t * (cells + 1)^N + sum_i code_i (cells + 1)^i`; one
//!   more state, the last, is the refused-move sink. Markov and acyclic, so exact.
//! * **Moves**: simultaneous, one action per airborne UAV from the mission's actions (masked
//!   per UAV by the mission's edge and no-fly masks; with `invalid_moves = "bump"` a blocked
//!   move is a bump as in the mission). A masked action taken anyway refuses the joint move
//!   and ends the flight with [`REFUSED_MOVE_REWARD`].
//! * **Separation**: two airborne UAVs must stay at least `min_separation_cells` apart in
//!   the Chebyshev distance (1: never in one cell) and may not swap cells. A joint move that
//!   breaks it is resolved, not refused: every UAV in a conflict that moved goes back to its
//!   cell (a hover, paying the hover energy plus `conflict_penalty`), repeated until no
//!   conflict is left (at most `N` rounds; the previous joint cells were separated). So every
//!   per-UAV legal joint action has a defined outcome, and the joint optimum ranges over all
//!   of them.
//! * **Service**: each user is served by the airborne UAV (including one landing at this
//!   move) that gives it the best rate (its rate is the maximum over those UAVs), no
//!   co-channel interference; the team metric is the mission's user metric (min, sum or mean)
//!   over the users' rates.
//! * **Reward** of a joint move: the team metric at the cells entered, minus every airborne
//!   UAV's energy cost (`energy_cost_per_kj` per kJ), plus each UAV's landing terms: landing
//!   (entering its landing cell before move `T` with `land_on_entry`, or being there at move
//!   `T`) adds `landing_bonus`; being elsewhere at move `T` subtracts `not_landed_penalty`.
//!   A landed UAV stays landed, serves no one and costs nothing. The mission's multiplicative
//!   landing factors scale one UAV's base reward; a team has no per-UAV base, so the team
//!   requires them neutral (`early_factor_per_move_left = 0`, `on_time_factor = 1`,
//!   `not_landed_factor = 1`).
//! * **Ends**: when every UAV has landed, at move `T`, or on a refused move.

use crate::mission::{HOVER, Mission, REFUSED_MOVE_REWARD, UserMetric};
use aru_params::{Checks, FieldError, Section, num, resolve_index};
use aru_rl::Env;
use serde::{Deserialize, Serialize};

/// The most UAVs of a team.
pub const MAX_UAVS: usize = 4;

/// `[multi]`: the team.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MultiParams {
    /// Number of UAVs, 2 to 4.
    pub uavs: usize,
    /// Start cell `[ix, iy]` of every UAV (negative: from the far edge).
    pub starts: Vec<[i64; 2]>,
    /// Landing cell of every UAV.
    pub landings: Vec<[i64; 2]>,
    /// Least Chebyshev distance in cells between two airborne UAVs (1: not in one cell).
    pub min_separation_cells: usize,
    /// Paid by each UAV sent back to its cell by a conflicting joint move.
    pub conflict_penalty: f64,
    /// Episodes of each learner of `aru multi`.
    pub episodes: usize,
    /// Learning rate of the learners.
    pub alpha: f64,
    /// Initial Q value of the learners (optimistic: above every return).
    pub q_init: f64,
    /// Exploration at the first episode, decayed linearly ...
    pub epsilon_start: f64,
    /// ... to this at the last.
    pub epsilon_final: f64,
    /// A greedy evaluation flight every this many episodes.
    pub eval_every: usize,
    /// Seeds of each learner.
    pub seeds: usize,
}

impl Section for MultiParams {
    type Checked = MultiParams;
    fn check(&self) -> Result<MultiParams, Vec<FieldError>> {
        let mut c = Checks::new();
        c.count("uavs", self.uavs, 2, MAX_UAVS);
        for (field, v) in [("starts", &self.starts), ("landings", &self.landings)] {
            if v.len() != self.uavs {
                c.push(
                    field,
                    format!(
                        "has {} cells; allowed exactly multi.uavs = {} (one per UAV)",
                        v.len(),
                        self.uavs
                    ),
                );
            }
        }
        c.count("min_separation_cells", self.min_separation_cells, 1, 64);
        c.range("conflict_penalty", self.conflict_penalty, 0.0, 1.0e6, "");
        c.count("episodes", self.episodes, 1, 100_000_000);
        c.range("alpha", self.alpha, 0.0, 1.0, "");
        if self.alpha == 0.0 {
            c.push("alpha", "0 learns nothing; allowed (0, 1]".into());
        }
        c.range("q_init", self.q_init, -1.0e9, 1.0e9, "");
        c.range("epsilon_start", self.epsilon_start, 0.0, 1.0, "");
        c.range("epsilon_final", self.epsilon_final, 0.0, 1.0, "");
        c.count("eval_every", self.eval_every, 1, 100_000_000);
        c.count("seeds", self.seeds, 1, 1000);
        let p = self.clone();
        c.finish(|| p)
    }
}

/// A UAV's cell code once it has landed (cells `0..n` are the airborne codes).
#[inline]
fn landed_code(n: usize) -> usize {
    n
}

/// The team: one mission's tables and the team's cells.
#[derive(Debug, Clone)]
pub struct MultiMission {
    mission: Mission,
    uavs: usize,
    nx: usize,
    ny: usize,
    cells: usize,
    budget: usize,
    num_actions: usize,
    starts: [usize; MAX_UAVS],
    landings: [usize; MAX_UAVS],
    separation: usize,
    conflict_penalty: f64,
    metric: UserMetric,
    users: usize,
    legal: Vec<u64>,
    move_cost: f64,
    hover_cost: f64,
    bump_penalty: f64,
    land_on_entry: bool,
    landing_bonus: f64,
    not_landed_penalty: f64,
    /// `(cells + 1)^i`.
    radix: [usize; MAX_UAVS + 1],
    // Episode cursor.
    codes: [usize; MAX_UAVS],
    t: usize,
    done: bool,
    refused: bool,
}

/// The outcome of one joint move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointOutcome {
    /// Every UAV's code after the move (`cells` once landed).
    pub codes: [usize; MAX_UAVS],
    /// The team reward.
    pub reward: f64,
    /// The flight ends.
    pub end: bool,
    /// A masked action was taken: the move was refused.
    pub refused: bool,
    /// UAVs sent back by a conflict.
    pub conflicts: usize,
    /// The team metric at the cells entered (NaN on a refused move).
    pub metric: f64,
}

/// The exact joint optimum: its return and its joint path.
#[derive(Debug, Clone, PartialEq)]
pub struct JointOptimum {
    /// The optimal return from the start.
    pub value: f64,
    /// The joint actions of the optimal flight, one `[a_0, ..]` per move (a landed UAV's
    /// entry is 0 and ignored).
    pub actions: Vec<[usize; MAX_UAVS]>,
    /// The joint codes visited, the start first.
    pub codes: Vec<[usize; MAX_UAVS]>,
    /// Joint states swept.
    pub states: u64,
    /// Joint moves evaluated.
    pub evaluations: u64,
}

/// The size of the joint optimum's backward induction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JointSize {
    /// Joint states `(T + 1) (cells + 1)^N`.
    pub states: u64,
    /// Joint actions per state, at most `A^N`.
    pub joint_actions: u64,
    /// Bytes of the value table (8 a state).
    pub value_bytes: u64,
    /// Joint moves evaluated, at most `states x A^N`.
    pub evaluations: u64,
}

impl MultiMission {
    /// The team of `params` over `mission` (its tables shared, its cursor unused). Fails with
    /// the key and the allowed values where the team does not fit the mission: a cell off
    /// the grid or blocked, starts closer than the separation, a landing out of reach within
    /// the budget, a metric that is not a user metric, or a multiplicative landing factor.
    pub fn new(mission: &Mission, params: &MultiParams) -> Result<Self, Vec<FieldError>> {
        let (nx, ny) = mission.shape();
        let n = nx * ny;
        let mp = &mission.spec().params;
        let mut errors = Vec::new();
        let mut push = |field: &str, message: String| {
            errors.push(FieldError {
                field: field.into(),
                message,
                hint: None,
            })
        };
        if params.uavs == 0 || params.uavs > MAX_UAVS {
            push(
                "multi.uavs",
                format!("{} is out of range; allowed 1 to {MAX_UAVS}", params.uavs),
            );
            return Err(errors);
        }
        let mut resolve = |field: &str, v: &[[i64; 2]]| -> [usize; MAX_UAVS] {
            let mut out = [0; MAX_UAVS];
            if v.len() != params.uavs {
                push(
                    field,
                    format!(
                        "has {} cells; allowed exactly multi.uavs = {}",
                        v.len(),
                        params.uavs
                    ),
                );
                return out;
            }
            for (i, c) in v.iter().enumerate() {
                match (resolve_index(c[0], nx), resolve_index(c[1], ny)) {
                    (Some(x), Some(y)) if !mission.is_blocked_cell(y * nx + x) => {
                        out[i] = y * nx + x
                    }
                    (Some(_), Some(_)) => push(
                        field,
                        format!("entry {i} {c:?} is a blocked cell (no-fly zone or building)"),
                    ),
                    _ => push(
                        field,
                        format!(
                            "entry {i} {c:?} is outside the {nx} x {ny} grid of [mission]; allowed -{nx} to {} for ix, -{ny} to {} for iy",
                            nx as i64 - 1,
                            ny as i64 - 1
                        ),
                    ),
                }
            }
            out
        };
        let starts = resolve("multi.starts", &params.starts);
        let landings = resolve("multi.landings", &params.landings);
        let mut push = |field: &str, message: String| {
            errors.push(FieldError {
                field: field.into(),
                message,
                hint: None,
            })
        };
        if !matches!(
            mp.metric,
            UserMetric::MinRate | UserMetric::SumRate | UserMetric::MeanRate
        ) {
            push(
                "mission.metric",
                format!(
                    "{:?} is not a user metric; a team allows \"min-rate\", \"sum-rate\" or \"mean-rate\"",
                    mp.metric.name()
                ),
            );
        }
        for (field, v, neutral) in [
            (
                "mission.early_factor_per_move_left",
                mp.early_factor_per_move_left,
                0.0,
            ),
            ("mission.on_time_factor", mp.on_time_factor, 1.0),
            ("mission.not_landed_factor", mp.not_landed_factor, 1.0),
        ] {
            if v != neutral {
                push(
                    field,
                    format!(
                        "{} scales one UAV's reward, and a team's reward is shared; allowed only {} with [multi] (use mission.landing_bonus and mission.not_landed_penalty)",
                        num(v),
                        num(neutral)
                    ),
                );
            }
        }
        let sep = params.min_separation_cells;
        for i in 0..params.uavs {
            for j in i + 1..params.uavs {
                let d = cheb(nx, starts[i], starts[j]);
                if errors.is_empty() && d < sep {
                    errors.push(FieldError {
                        field: "multi.starts".into(),
                        message: format!(
                            "UAVs {i} and {j} start {d} cells apart; allowed at least multi.min_separation_cells = {sep}"
                        ),
                        hint: None,
                    });
                }
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let dist = |goal: usize| -> Vec<usize> {
            let mut d = vec![usize::MAX; n];
            d[goal] = 0;
            let mut q = std::collections::VecDeque::from([goal]);
            while let Some(c) = q.pop_front() {
                for a in 0..4 {
                    if let Some(b) = crate::mission::neighbour(nx, ny, c, a)
                        && !mission.is_blocked_cell(b)
                        && d[b] == usize::MAX
                    {
                        d[b] = d[c] + 1;
                        q.push_back(b);
                    }
                }
            }
            d
        };
        let budget = mission.budget();
        for i in 0..params.uavs {
            let d = dist(landings[i])[starts[i]];
            if d == usize::MAX || d > budget {
                errors.push(FieldError {
                    field: "multi.landings".into(),
                    message: format!(
                        "UAV {i}'s landing [{}, {}] is {} from its start within the budget of {budget} moves",
                        landings[i] % nx,
                        landings[i] / nx,
                        if d == usize::MAX {
                            "out of reach".to_string()
                        } else {
                            format!("{d} moves,")
                        }
                    ),
                    hint: None,
                });
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let (move_j, hover_j) = mission.move_energy_j();
        let per_j = mp.energy_cost_per_kj / 1000.0;
        let mut radix = [1usize; MAX_UAVS + 1];
        for i in 1..=MAX_UAVS {
            radix[i] = radix[i - 1].saturating_mul(n + 1);
        }
        let mut w = Self {
            mission: mission.clone(),
            uavs: params.uavs,
            nx,
            ny,
            cells: n,
            budget,
            num_actions: mission.num_actions(),
            starts,
            landings,
            separation: sep,
            conflict_penalty: params.conflict_penalty,
            metric: mp.metric,
            users: mission.users(),
            legal: (0..n).map(|c| mission.legal_actions(c)).collect(),
            move_cost: per_j * move_j,
            hover_cost: per_j * hover_j,
            bump_penalty: mp.bump_penalty,
            land_on_entry: mp.land_on_entry,
            landing_bonus: mp.landing_bonus,
            not_landed_penalty: mp.not_landed_penalty,
            radix,
            codes: [0; MAX_UAVS],
            t: 0,
            done: false,
            refused: false,
        };
        w.codes = w.start_codes();
        Ok(w)
    }

    /// The team of UAV `i` alone (its start, landing and the mission's tables).
    pub fn alone(&self, i: usize) -> Self {
        let mut w = self.clone();
        w.uavs = 1;
        w.starts = [self.starts[i]; MAX_UAVS];
        w.landings = [self.landings[i]; MAX_UAVS];
        w.codes = w.start_codes();
        w.t = 0;
        w.done = false;
        w.refused = false;
        w
    }

    /// The mission whose tables the team flies.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }
    /// Number of UAVs.
    pub fn uavs(&self) -> usize {
        self.uavs
    }
    /// Cells along x and y.
    pub fn shape(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }
    /// Cells.
    pub fn cells(&self) -> usize {
        self.cells
    }
    /// The budget `T` in moves.
    pub fn budget(&self) -> usize {
        self.budget
    }
    /// Actions of one UAV.
    pub fn num_actions(&self) -> usize {
        self.num_actions
    }
    /// Start cells.
    pub fn starts(&self) -> &[usize] {
        &self.starts[..self.uavs]
    }
    /// Landing cells.
    pub fn landings(&self) -> &[usize] {
        &self.landings[..self.uavs]
    }
    /// The separation in cells.
    pub fn separation_cells(&self) -> usize {
        self.separation
    }
    /// The legal actions of one UAV at `cell` (a bit per action).
    pub fn legal_at(&self, cell: usize) -> u64 {
        self.legal[cell]
    }
    /// The codes of the start (every UAV at its start cell).
    pub fn start_codes(&self) -> [usize; MAX_UAVS] {
        let mut c = [landed_code(self.cells); MAX_UAVS];
        c[..self.uavs].copy_from_slice(&self.starts[..self.uavs]);
        c
    }
    /// Joint states `(T + 1) (cells + 1)^N`, plus the refused sink.
    pub fn num_states(&self) -> usize {
        (self.budget + 1) * self.radix[self.uavs] + 1
    }
    /// The joint state of codes after `t` moves.
    pub fn state_of(&self, codes: &[usize; MAX_UAVS], t: usize) -> usize {
        t * self.radix[self.uavs] + self.joint_index(codes)
    }
    #[inline]
    fn joint_index(&self, codes: &[usize; MAX_UAVS]) -> usize {
        (0..self.uavs).map(|i| codes[i] * self.radix[i]).sum()
    }
    #[inline]
    fn codes_of(&self, mut j: usize) -> [usize; MAX_UAVS] {
        let mut c = [landed_code(self.cells); MAX_UAVS];
        for ci in c.iter_mut().take(self.uavs) {
            *ci = j % (self.cells + 1);
            j /= self.cells + 1;
        }
        c
    }
    /// Whether UAV `i` is airborne in `codes`.
    #[inline]
    pub fn airborne(&self, codes: &[usize; MAX_UAVS], i: usize) -> bool {
        codes[i] < self.cells
    }

    /// The team metric with the airborne UAVs at `cells` (`None`: not serving).
    #[inline]
    fn team_metric(&self, cells: &[Option<usize>; MAX_UAVS]) -> f64 {
        let mut acc = match self.metric {
            UserMetric::MinRate => f64::INFINITY,
            _ => 0.0,
        };
        for u in 0..self.users {
            let mut best = f64::NEG_INFINITY;
            for c in cells.iter().take(self.uavs).flatten() {
                let r = self.mission.user_rates_at(*c)[u];
                if r > best {
                    best = r;
                }
            }
            match self.metric {
                UserMetric::MinRate => acc = acc.min(best),
                _ => acc += best,
            }
        }
        match self.metric {
            UserMetric::MeanRate => acc / self.users as f64,
            _ if self.users == 0 => f64::NAN,
            _ => acc,
        }
    }

    /// The outcome of the joint action `actions` (one per UAV; a landed UAV's is ignored)
    /// from `codes` after `t < T` moves. Allocation-free.
    pub fn outcome(&self, codes: &[usize; MAX_UAVS], t: usize, actions: &[usize]) -> JointOutcome {
        let k = self.uavs;
        let mut next = *codes;
        let mut cost = [0.0f64; MAX_UAVS];
        let mut present = [false; MAX_UAVS];
        for i in 0..k {
            if !self.airborne(codes, i) {
                continue;
            }
            present[i] = true;
            let (c, a) = (codes[i], actions[i]);
            if a >= self.num_actions || self.legal[c] >> a & 1 == 0 {
                return JointOutcome {
                    codes: *codes,
                    reward: REFUSED_MOVE_REWARD,
                    end: true,
                    refused: true,
                    conflicts: 0,
                    metric: f64::NAN,
                };
            }
            let (p, e) = if a == HOVER {
                (c, self.hover_cost)
            } else {
                match crate::mission::neighbour(self.nx, self.ny, c, a) {
                    Some(d) if !self.mission.is_blocked_cell(d) => (d, self.move_cost),
                    _ => (c, self.hover_cost + self.bump_penalty),
                }
            };
            next[i] = p;
            cost[i] = e;
        }
        // Conflicts: every UAV that moved into one goes back, until none is left.
        let mut conflicts = 0;
        loop {
            let mut back = [false; MAX_UAVS];
            let mut any = false;
            for i in 0..k {
                for j in i + 1..k {
                    if !(present[i] && present[j]) {
                        continue;
                    }
                    let swap = next[i] == codes[j] && next[j] == codes[i] && next[i] != codes[i];
                    if swap || cheb(self.nx, next[i], next[j]) < self.separation {
                        for m in [i, j] {
                            if next[m] != codes[m] {
                                back[m] = true;
                                any = true;
                            }
                        }
                    }
                }
            }
            if !any {
                break;
            }
            for i in 0..k {
                if back[i] {
                    next[i] = codes[i];
                    cost[i] = self.hover_cost + self.conflict_penalty;
                    conflicts += 1;
                }
            }
        }
        let t2 = t + 1;
        let mut serving = [None; MAX_UAVS];
        let mut reward = 0.0;
        let mut all_landed = true;
        for i in 0..k {
            if !present[i] {
                continue;
            }
            serving[i] = Some(next[i]);
            reward -= cost[i];
            let at = next[i] == self.landings[i];
            if t2 == self.budget {
                // The flight is over: a UAV back lands; one elsewhere stays where it is.
                if at {
                    reward += self.landing_bonus;
                    next[i] = landed_code(self.cells);
                } else {
                    reward -= self.not_landed_penalty;
                }
            } else if at && self.land_on_entry {
                reward += self.landing_bonus;
                next[i] = landed_code(self.cells);
            } else {
                all_landed = false;
            }
        }
        let metric = self.team_metric(&serving);
        JointOutcome {
            codes: next,
            reward: reward + metric,
            end: t2 == self.budget || all_landed,
            refused: false,
            conflicts,
            metric,
        }
    }

    /// Each UAV's legal actions at `codes` as a list (a landed UAV: `[0]`), into `out`.
    fn action_lists(
        &self,
        codes: &[usize; MAX_UAVS],
        out: &mut [[usize; 5]; MAX_UAVS],
        len: &mut [usize; MAX_UAVS],
    ) {
        for i in 0..self.uavs {
            len[i] = 0;
            if !self.airborne(codes, i) {
                out[i][0] = 0;
                len[i] = 1;
                continue;
            }
            let m = self.legal[codes[i]];
            for a in 0..self.num_actions {
                if m >> a & 1 == 1 {
                    out[i][len[i]] = a;
                    len[i] += 1;
                }
            }
        }
    }

    /// Whether the airborne UAVs of `codes` are separated (reachable joint cells are).
    fn separated(&self, codes: &[usize; MAX_UAVS]) -> bool {
        for i in 0..self.uavs {
            for j in i + 1..self.uavs {
                if self.airborne(codes, i)
                    && self.airborne(codes, j)
                    && cheb(self.nx, codes[i], codes[j]) < self.separation
                {
                    return false;
                }
            }
        }
        true
    }

    /// The size of the joint optimum's backward induction (for the estimate before it runs).
    pub fn joint_size(&self) -> JointSize {
        let states = ((self.budget as u64) + 1).saturating_mul(self.radix[self.uavs] as u64);
        let ja = (self.num_actions as u64).pow(self.uavs as u32);
        JointSize {
            states,
            joint_actions: ja,
            value_bytes: states.saturating_mul(8),
            evaluations: states.saturating_mul(ja),
        }
    }

    /// Calls `f` with every per-UAV legal joint action at `codes` (lowest first in each
    /// UAV's action order, UAV 0 slowest).
    #[inline]
    fn for_joint_actions(&self, codes: &[usize; MAX_UAVS], mut f: impl FnMut(&[usize; MAX_UAVS])) {
        let mut lists = [[0usize; 5]; MAX_UAVS];
        let mut len = [1usize; MAX_UAVS];
        self.action_lists(codes, &mut lists, &mut len);
        let mut idx = [0usize; MAX_UAVS];
        let mut a = [0usize; MAX_UAVS];
        loop {
            for i in 0..self.uavs {
                a[i] = lists[i][idx[i]];
            }
            f(&a);
            // Odometer, the last UAV fastest.
            let mut i = self.uavs;
            loop {
                if i == 0 {
                    return;
                }
                i -= 1;
                idx[i] += 1;
                if idx[i] < len[i] {
                    break;
                }
                idx[i] = 0;
            }
        }
    }

    /// The exact joint optimum by backward induction over (joint codes, moves made), with
    /// its joint path from the start. The caller checks [`Self::joint_size`] against its
    /// limits first; the value table is `8 x states` bytes.
    pub fn joint_optimum(&self) -> JointOptimum {
        let per_t = self.radix[self.uavs];
        let t_max = self.budget;
        let mut v = vec![0.0f64; (t_max + 1) * per_t];
        let mut evaluations = 0u64;
        for t in (0..t_max).rev() {
            let (head, tail) = v.split_at_mut((t + 1) * per_t);
            let next_layer = &tail[..per_t];
            let layer = &mut head[t * per_t..];
            for (j, slot) in layer.iter_mut().enumerate() {
                let codes = self.codes_of(j);
                if (0..self.uavs).all(|i| !self.airborne(&codes, i)) || !self.separated(&codes) {
                    *slot = 0.0;
                    continue;
                }
                let mut best = f64::NEG_INFINITY;
                self.for_joint_actions(&codes, |a| {
                    let o = self.outcome(&codes, t, a);
                    let g = o.reward
                        + if o.end {
                            0.0
                        } else {
                            next_layer[self.joint_index(&o.codes)]
                        };
                    evaluations += 1;
                    if g > best {
                        best = g;
                    }
                });
                *slot = best;
            }
        }
        // The path: the first best joint action at every move.
        let mut codes = self.start_codes();
        let mut path = vec![codes];
        let mut actions = Vec::new();
        for t in 0..t_max {
            let mut best = (f64::NEG_INFINITY, [0usize; MAX_UAVS], codes, true);
            self.for_joint_actions(&codes, |a| {
                let o = self.outcome(&codes, t, a);
                let g = o.reward
                    + if o.end {
                        0.0
                    } else {
                        v[(t + 1) * per_t + self.joint_index(&o.codes)]
                    };
                if g > best.0 {
                    best = (g, *a, o.codes, o.end);
                }
            });
            actions.push(best.1);
            codes = best.2;
            path.push(codes);
            if best.3 {
                break;
            }
        }
        JointOptimum {
            value: v[self.joint_index(&self.start_codes())],
            actions,
            codes: path,
            states: self.joint_size().states,
            evaluations,
        }
    }

    /// The return of a joint action sequence from the start (stopping where the flight
    /// ends) and the codes visited.
    pub fn fly_actions(&self, actions: &[[usize; MAX_UAVS]]) -> (f64, Vec<[usize; MAX_UAVS]>) {
        let mut codes = self.start_codes();
        let mut g = 0.0;
        let mut path = vec![codes];
        for (t, a) in actions.iter().enumerate().take(self.budget) {
            let o = self.outcome(&codes, t, a);
            g += o.reward;
            codes = o.codes;
            path.push(codes);
            if o.end {
                break;
            }
        }
        (g, path)
    }

    /// The cell each UAV is drawn at for the codes along a path: its cell, or its landing
    /// cell once landed.
    pub fn cells_along(&self, path: &[[usize; MAX_UAVS]]) -> Vec<Vec<usize>> {
        (0..self.uavs)
            .map(|i| {
                let mut out: Vec<usize> = Vec::new();
                for c in path {
                    if self.airborne(c, i) {
                        out.push(c[i]);
                    } else {
                        let l = self.landings[i];
                        if out.last() != Some(&l) {
                            out.push(l);
                        }
                        break;
                    }
                }
                out
            })
            .collect()
    }

    // --- The environment: a cursor over the joint state. ---

    /// Starts a flight; the start codes.
    pub fn reset(&mut self) -> [usize; MAX_UAVS] {
        self.codes = self.start_codes();
        self.t = 0;
        self.done = false;
        self.refused = false;
        self.codes
    }
    /// The current codes.
    pub fn codes(&self) -> [usize; MAX_UAVS] {
        self.codes
    }
    /// Moves made.
    pub fn steps(&self) -> usize {
        self.t
    }
    /// Whether the flight has ended.
    pub fn is_done(&self) -> bool {
        self.done
    }
    /// The current joint state (the refused sink after a refused move).
    pub fn state(&self) -> usize {
        if self.refused {
            self.num_states() - 1
        } else {
            self.state_of(&self.codes, self.t)
        }
    }
    /// One joint move. Fails if the flight has ended.
    pub fn step(&mut self, actions: &[usize]) -> Result<JointOutcome, &'static str> {
        if self.done {
            return Err("the flight has ended; call reset");
        }
        if actions.len() < self.uavs {
            return Err("one action per UAV is needed");
        }
        let o = self.outcome(&self.codes, self.t, actions);
        self.t += 1;
        self.codes = o.codes;
        self.done = o.end;
        self.refused = o.refused;
        Ok(o)
    }
}

/// A sequential single-UAV plan (docs/model.md §12): a feasible joint flight, so a lower
/// bound on the joint optimum, found by planning one UAV at a time exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct SequentialPlan {
    /// The order the UAVs were planned in.
    pub order: Vec<usize>,
    /// The joint return of the plan, evaluated by flying its joint actions
    /// ([`MultiMission::fly_actions`]).
    pub value: f64,
    /// The last planner's optimal value: the same return, by backward induction.
    pub planned_value: f64,
    /// The joint actions, one `[a_0, ..]` per move (a landed UAV's entry is 0).
    pub actions: Vec<[usize; MAX_UAVS]>,
    /// The joint codes visited, the start first.
    pub codes: Vec<[usize; MAX_UAVS]>,
    /// Moves evaluated by the `N` single-UAV planners.
    pub evaluations: u64,
}

/// The size of one sequential plan (one order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SequentialSize {
    /// Bytes of one planner's value table, `(T + 1) (cells + 1) x 8` (reused by the next).
    pub value_bytes: u64,
    /// Bytes of the fixed joint path the later planners fly around (codes and actions per
    /// move, `2 (T + 1) x MAX_UAVS x 8`).
    pub occupancy_bytes: u64,
    /// Moves evaluated, `N x T (cells + 1) x A` at most.
    pub evaluations: u64,
}

impl MultiMission {
    /// The team of the UAVs `order` (in that order) alone, the mission's tables shared.
    fn subteam(&self, order: &[usize]) -> Self {
        let mut w = self.clone();
        w.uavs = order.len();
        for (m, &i) in order.iter().enumerate() {
            w.starts[m] = self.starts[i];
            w.landings[m] = self.landings[i];
        }
        w.codes = w.start_codes();
        w
    }

    /// The size of one sequential plan (for the estimate before it runs).
    pub fn sequential_size(&self) -> SequentialSize {
        let per_uav = (self.budget as u64) * (self.cells as u64 + 1) * self.num_actions as u64;
        SequentialSize {
            value_bytes: (self.budget as u64 + 1) * (self.cells as u64 + 1) * 8,
            occupancy_bytes: 2 * (self.budget as u64 + 1) * (MAX_UAVS as u64) * 8,
            evaluations: per_uav * self.uavs as u64,
        }
    }

    /// The sequential single-UAV plan in `order` (a permutation of the UAVs): the first UAV
    /// planned exactly alone by backward induction over (its code, moves made); each next
    /// UAV planned exactly over its own (code, moves made) given the joint path of the ones
    /// before it, which stays fixed: a move of its that would send one of them back
    /// (separation, swap) is not taken, and its reward is the team reward of the UAVs
    /// planned so far (the users they already serve best count, their energy too). The
    /// joint plan is then flown ([`Self::fly_actions`]): its return is exact. `None` when
    /// `order` is not a permutation or a later UAV has no move that leaves the fixed path
    /// as it is. The caller checks [`Self::sequential_size`] first.
    pub fn sequential_plan(&self, order: &[usize]) -> Option<SequentialPlan> {
        let k_all = self.uavs;
        let mut seen = [false; MAX_UAVS];
        if order.len() != k_all
            || order
                .iter()
                .any(|&i| i >= k_all || std::mem::replace(&mut seen[i], true))
        {
            return None;
        }
        let t_max = self.budget;
        let n1 = self.cells + 1;
        let mut v = vec![0.0f64; (t_max + 1) * n1];
        // The fixed joint path in planning order: codes before every move, actions of every
        // move (the flight of the UAVs planned so far).
        let mut fixed_codes: Vec<[usize; MAX_UAVS]> =
            vec![[landed_code(self.cells); MAX_UAVS]; t_max + 1];
        let mut fixed_actions: Vec<[usize; MAX_UAVS]> = vec![[0; MAX_UAVS]; t_max];
        let mut evaluations = 0u64;
        let mut planned_value = f64::NEG_INFINITY;
        for m in 0..k_all {
            let sub = self.subteam(&order[..=m]);
            let actions_of = |c: usize| -> u64 { if c < self.cells { self.legal[c] } else { 1 } };
            // Backward induction over (moves made, UAV m's code).
            for t in (0..t_max).rev() {
                for c in 0..n1 {
                    let mut best = f64::NEG_INFINITY;
                    let mask = actions_of(c);
                    for a in 0..self.num_actions.max(1) {
                        if mask >> a & 1 == 0 {
                            continue;
                        }
                        evaluations += 1;
                        if let Some(o) = sub.step_around(&fixed_codes, &fixed_actions, m, t, c, a) {
                            let g = o.reward
                                + if o.end {
                                    0.0
                                } else {
                                    v[(t + 1) * n1 + o.codes[m]]
                                };
                            if g > best {
                                best = g;
                            }
                        }
                    }
                    v[t * n1 + c] = best;
                }
            }
            let start = sub.starts[m];
            planned_value = v[start];
            if !planned_value.is_finite() {
                return None;
            }
            // UAV m's path: the first best action at every move; the fixed path extended.
            let mut c = start;
            fixed_codes[0][m] = c;
            for t in 0..t_max {
                let mask = actions_of(c);
                let mut best: Option<(f64, usize, JointOutcome)> = None;
                for a in 0..self.num_actions.max(1) {
                    if mask >> a & 1 == 0 {
                        continue;
                    }
                    if let Some(o) = sub.step_around(&fixed_codes, &fixed_actions, m, t, c, a) {
                        let g = o.reward
                            + if o.end {
                                0.0
                            } else {
                                v[(t + 1) * n1 + o.codes[m]]
                            };
                        if best.as_ref().is_none_or(|b| g > b.0) {
                            best = Some((g, a, o));
                        }
                    }
                }
                let (_, a, o) = best?;
                fixed_actions[t][m] = if c < self.cells { a } else { 0 };
                c = o.codes[m];
                fixed_codes[t + 1][m] = c;
                if o.end {
                    for later in fixed_codes.iter_mut().skip(t + 2) {
                        later[m] = landed_code(self.cells);
                    }
                    break;
                }
            }
        }
        // Back to the team's UAV indices, cut where the flight ends, and flown.
        let mut actions = Vec::with_capacity(t_max);
        for fa in &fixed_actions {
            let mut a = [0usize; MAX_UAVS];
            for (m, &i) in order.iter().enumerate() {
                a[i] = fa[m];
            }
            actions.push(a);
        }
        let (value, codes) = self.fly_actions(&actions);
        actions.truncate(codes.len() - 1);
        Some(SequentialPlan {
            order: order.to_vec(),
            value,
            planned_value,
            actions,
            codes,
            evaluations,
        })
    }

    /// The outcome of UAV `m`'s action `a` at code `c` after `t` moves with the UAVs before
    /// it on their fixed path; `None` when it would change their path (send one back).
    #[inline]
    fn step_around(
        &self,
        fixed_codes: &[[usize; MAX_UAVS]],
        fixed_actions: &[[usize; MAX_UAVS]],
        m: usize,
        t: usize,
        c: usize,
        a: usize,
    ) -> Option<JointOutcome> {
        let mut codes = fixed_codes[t];
        codes[m] = c;
        let mut acts = fixed_actions[t];
        acts[m] = a;
        let o = self.outcome(&codes, t, &acts);
        let kept = (0..m).all(|j| o.codes[j] == fixed_codes[t + 1][j]);
        (kept && !o.refused).then_some(o)
    }
}

/// Chebyshev distance in cells between two cells.
#[inline]
fn cheb(nx: usize, a: usize, b: usize) -> usize {
    let (ax, ay, bx, by) = (a % nx, a / nx, b % nx, b / nx);
    ax.abs_diff(bx).max(ay.abs_diff(by))
}

/// The error of a team that does not fit its mission as one line per key.
pub fn describe(errors: &[FieldError]) -> String {
    errors
        .iter()
        .map(|e| format!("{}: {}", e.field, e.message))
        .collect::<Vec<_>>()
        .join("; ")
}
