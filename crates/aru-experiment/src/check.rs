//! Validation, once: [`Spec::check`] tests every key's range and every rule that spans keys,
//! collects *every* violation (not only the first), and on success returns a [`Valid`]: the
//! only type the rest of the library builds from. Code after the check never re-validates; the
//! conversions on [`Valid`] (`scene_spec`, `grid_spec`, `learn_config`, ...) cannot fail.

use crate::spec::*;
use aru_mimo::ReceiverKind;
use aru_radio::{A2gModel, EnvironmentName};
use aru_rl::learn::LearnConfig;
use aru_rl::{Algorithm, Schedule};
use aru_uav::cells::{MAX_CELLS_PER_SIDE, MAX_LEVELS, MAX_QUADRATURE, MAX_STATES};
use aru_uav::energy::PowerModel;
use aru_uav::grid::GridSpec;
use aru_uav::layout::LayoutSpec;
use aru_uav::scene::{Metric, SceneSpec};
use aru_uav::updown::{Axis, UpDownSpec};
use serde::Serialize;

/// One broken rule: the key it concerns and what is wrong, with the allowed range.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Violation {
    /// The dotted key, e.g. `uav.altitude_m`.
    pub key: String,
    /// What is wrong, with the value and the allowed range.
    pub message: String,
    /// How to fix it, where a fix is known.
    pub hint: Option<String>,
}

/// Largest number of points of `aru map`.
pub const MAX_MAP_POINTS: f64 = 25_000_000.0;
/// Largest number of antennas at any node of the MIMO link (aru-mimo's limit).
pub const MAX_ANTENNAS: usize = 1024;

/// Collects violations.
struct Checker {
    out: Vec<Violation>,
}

/// Formats a number readably: integers as such, large or small magnitudes in `e` notation.
pub(crate) fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a != 0.0 && !(1e-4..1e9).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl Checker {
    fn push_hint(&mut self, key: &str, message: String, hint: &str) {
        self.out.push(Violation {
            key: key.into(),
            message,
            hint: Some(hint.into()),
        });
    }

    fn push(&mut self, key: &str, message: String) {
        self.out.push(Violation {
            key: key.into(),
            message,
            hint: None,
        });
    }
    fn hint(&mut self, key: &str, message: String, hint: String) {
        self.out.push(Violation {
            key: key.into(),
            message,
            hint: Some(hint),
        });
    }
    fn range(&mut self, key: &str, v: f64, lo: f64, hi: f64, unit: &str) {
        if !(v.is_finite() && v >= lo && v <= hi) {
            self.push(
                key,
                format!(
                    "{} is out of range; allowed [{}, {}]{unit}",
                    num(v),
                    num(lo),
                    num(hi)
                ),
            );
        }
    }
    fn positive(&mut self, key: &str, v: f64, unit: &str) {
        if !(v.is_finite() && v > 0.0) {
            self.push(key, format!("{} must be a finite number > 0{unit}", num(v)));
        }
    }
    fn count(&mut self, key: &str, v: usize, lo: usize, hi: usize) {
        if v < lo || v > hi {
            self.push(key, format!("{v} is out of range; allowed {lo} to {hi}"));
        }
    }
    fn list<T: Copy>(
        &mut self,
        key: &str,
        xs: &[T],
        min_len: usize,
        mut each: impl FnMut(T) -> Option<String>,
    ) {
        if xs.len() < min_len {
            self.push(
                key,
                format!(
                    "needs at least {min_len} value{}",
                    if min_len == 1 { "" } else { "s" }
                ),
            );
        }
        for (i, &x) in xs.iter().enumerate() {
            if let Some(m) = each(x) {
                self.push(key, format!("entry {i}: {m}"));
            }
        }
    }
}

fn in_range(v: f64, lo: f64, hi: f64, unit: &str) -> Option<String> {
    (!(v.is_finite() && v >= lo && v <= hi)).then(|| {
        format!(
            "{} is out of range; allowed [{}, {}]{unit}",
            num(v),
            num(lo),
            num(hi)
        )
    })
}

/// Whether `goal` can be reached from `start` over the free cells (4-neighbour BFS).
fn reachable(nx: usize, ny: usize, blocked: &[bool], start: [usize; 2], goal: [usize; 2]) -> bool {
    let mut seen = vec![false; nx * ny];
    let s = start[1] * nx + start[0];
    seen[s] = true;
    let mut stack = vec![s];
    while let Some(c) = stack.pop() {
        if c == goal[1] * nx + goal[0] {
            return true;
        }
        let (ix, iy) = (c % nx, c / nx);
        let mut n = Vec::with_capacity(4);
        if ix + 1 < nx {
            n.push(c + 1);
        }
        if ix > 0 {
            n.push(c - 1);
        }
        if iy + 1 < ny {
            n.push(c + nx);
        }
        if iy > 0 {
            n.push(c - nx);
        }
        for m in n {
            if !blocked[m] && !seen[m] {
                seen[m] = true;
                stack.push(m);
            }
        }
    }
    false
}

/// Resolves a possibly negative index (`-1` = last) into `0..n`.
pub fn resolve_index(i: i64, n: usize) -> Option<usize> {
    let n = i64::try_from(n).ok()?;
    let r = if i < 0 { n.checked_add(i)? } else { i };
    (0..n).contains(&r).then_some(r as usize)
}

/// A checked configuration: every key in range, every rule across keys satisfied. Built only
/// by [`Spec::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct Valid {
    spec: Spec,
    start: [usize; 2],
    goal: [usize; 2],
    /// Scenario 2's A and B, resolved lateral positions.
    updown_ends: [usize; 2],
    /// The parsed scene file, when `scene.file` is set (attached by `Builder::build`).
    city: Option<City>,
}

/// A parsed scene file and the name it was read under.
#[derive(Debug, Clone)]
pub struct City {
    /// The file's name as shown in messages (its resolved path).
    pub name: String,
    /// The scene.
    pub scene: std::sync::Arc<aru_scene::Scene>,
    /// FNV-1a 64 of the file's bytes, 16 hex digits: the configuration's fingerprint covers
    /// the scene's content, not only its path.
    pub content_hash: String,
}

/// FNV-1a 64 of `bytes` ([`crate::sweep_spec::fnv1a`]), 16 hex digits.
pub fn fnv1a_hex(bytes: &[u8]) -> String {
    format!("{:016x}", crate::sweep_spec::fnv1a(bytes))
}

impl PartialEq for City {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name && std::sync::Arc::ptr_eq(&self.scene, &other.scene)
    }
}

impl Spec {
    /// Checks every key and every rule across keys; every violation is reported.
    pub fn check(self) -> Result<Valid, Vec<Violation>> {
        let mut c = Checker { out: Vec::new() };
        let s = &self;
        let a = &s.area;
        c.range("area.x_m", a.x_m, 1.0, 1.0e6, " m");
        c.range("area.y_m", a.y_m, 1.0, 1.0e6, " m");
        for (key, side_key, len, sub) in [
            ("area.subregion_x_m", "area.x_m", a.x_m, a.subregion_x_m),
            ("area.subregion_y_m", "area.y_m", a.y_m, a.subregion_y_m),
        ] {
            if !(sub.is_finite() && sub >= 1.0 && sub <= len.max(1.0)) {
                c.push(
                    key,
                    format!(
                        "{} is out of range; allowed [1, {}] m (at most {side_key})",
                        num(sub),
                        num(len.max(1.0))
                    ),
                );
            } else if len.is_finite() {
                let n = (len / sub).round();
                if n < 1.0 || (n * sub - len).abs() > 1e-6 * len {
                    c.hint(
                        key,
                        format!(
                            "{} m does not divide the area side {side_key} = {} m into whole sub-regions",
                            num(sub),
                            num(len)
                        ),
                        format!("use a divisor of {}, e.g. {}", num(len), num(len / n.max(1.0))),
                    );
                }
            }
        }
        let u = &s.uav;
        c.range("uav.min_altitude_m", u.min_altitude_m, 1.0, 10_000.0, " m");
        c.range(
            "uav.max_altitude_m",
            u.max_altitude_m,
            u.min_altitude_m.max(1.0),
            10_000.0,
            " m (at least uav.min_altitude_m)",
        );
        c.range(
            "uav.altitude_m",
            u.altitude_m,
            u.min_altitude_m,
            u.max_altitude_m,
            " m (uav.min_altitude_m to uav.max_altitude_m)",
        );
        c.positive("uav.speed_mps", u.speed_mps, " m/s");
        c.range("uav.tx_power_dbm", u.tx_power_dbm, -50.0, 60.0, " dBm");
        c.count("uav.rx_antennas", u.rx_antennas, 1, 64);
        c.count("uav.tx_antennas", u.tx_antennas, 1, 64);
        c.range("uav.serve_offset_m", u.serve_offset_m, 0.0, 1.0e6, " m");
        let n = &s.nodes;
        c.range(
            "nodes.cluster_offset_m",
            n.cluster_offset_m,
            0.0,
            (a.subregion_x_m.min(a.subregion_y_m) / 2.0).max(0.0),
            " m (at most half a sub-region)",
        );
        c.range(
            "nodes.layout_seed",
            n.layout_seed as f64,
            0.0,
            i64::MAX as f64,
            "",
        );
        c.range(
            "nodes.height_m",
            n.height_m,
            0.0,
            (u.min_altitude_m - 1.0).min(10_000.0),
            " m (at least 1 m below uav.min_altitude_m, so that no link has zero length)",
        );
        c.range("nodes.tx_power_dbm", n.tx_power_dbm, -50.0, 60.0, " dBm");
        c.count("nodes.antennas", n.antennas, 1, 64);
        let t = &s.towers;
        c.list("towers.positions_m", &t.positions_m, 1, |p| {
            (!(p[0].is_finite() && p[1].is_finite()))
                .then(|| format!("[{}, {}] must be finite [x_m, y_m]", num(p[0]), num(p[1])))
        });
        c.range(
            "towers.height_m",
            t.height_m,
            0.0,
            (u.min_altitude_m - 1.0).min(1000.0),
            " m (at least 1 m below uav.min_altitude_m: the air-to-ground model needs the UAV above the tower, and no link of zero length)",
        );
        c.count("towers.array_rows", t.array_rows, 1, MAX_ANTENNAS);
        c.count("towers.array_cols", t.array_cols, 1, MAX_ANTENNAS);
        if t.array_rows * t.array_cols > MAX_ANTENNAS {
            c.push(
                "towers.array_cols",
                format!(
                    "{} x {} = {} tower antennas; the MIMO link accepts at most {MAX_ANTENNAS}",
                    t.array_rows,
                    t.array_cols,
                    t.array_rows * t.array_cols
                ),
            );
        }
        let r = &s.radio;
        c.range("radio.fc_hz", r.fc_hz, 1.0e6, 1.0e12, " Hz");
        c.range("radio.bandwidth_hz", r.bandwidth_hz, 1.0, 1.0e11, " Hz");
        c.range("radio.noise_figure_db", r.noise_figure_db, 0.0, 50.0, " dB");
        if a.subregion_x_m >= 1.0 && a.subregion_y_m >= 1.0 {
            let cells = (a.x_m / a.subregion_x_m).round() * (a.y_m / a.subregion_y_m).round();
            if !r.environment_map.is_empty() && r.environment_map.len() as f64 != cells {
                c.push(
                    "radio.environment_map",
                    format!(
                        "has {} entries but the area has {cells} sub-regions (one name per sub-region, row-major)",
                        r.environment_map.len()
                    ),
                );
            }
        }
        let e = &r.custom;
        c.range("radio.custom.a", e.a, 0.0, 1000.0, "");
        c.range("radio.custom.b", e.b, 0.0, 100.0, " per degree");
        c.range("radio.custom.eta_los_db", e.eta_los_db, 0.0, 200.0, " dB");
        c.range("radio.custom.eta_nlos_db", e.eta_nlos_db, 0.0, 200.0, " dB");
        let min_side = a.x_m.min(a.y_m);
        let res = s.map.resolution_m;
        let lo_res = (a.x_m * a.y_m / MAX_MAP_POINTS).sqrt().max(0.01);
        if !(res.is_finite() && res >= lo_res && res <= min_side.max(lo_res)) {
            c.push(
                "map.resolution_m",
                format!(
                    "{} is out of range; allowed [{}, {}] m (at most 25 million points, at most the area's shorter side)",
                    num(res),
                    num((lo_res * 1000.0).ceil() / 1000.0),
                    num(min_side)
                ),
            );
        }
        let rl = &s.rl;
        c.count("rl.episodes", rl.episodes, 1, 100_000_000);
        if !(rl.alpha.is_finite() && rl.alpha > 0.0 && rl.alpha <= 1.0) {
            c.push(
                "rl.alpha",
                format!("{} is out of range; allowed (0, 1]", num(rl.alpha)),
            );
        }
        c.range("rl.alpha_final", rl.alpha_final, 0.0, 1.0, "");
        c.range("rl.epsilon", rl.epsilon, 0.0, 1.0, "");
        c.range("rl.epsilon_final", rl.epsilon_final, 0.0, 1.0, "");
        c.count("rl.decay_episodes", rl.decay_episodes, 0, 100_000_000);
        c.range("rl.decay_rate", rl.decay_rate, 0.0, 1.0, "");
        c.range("rl.gamma", rl.gamma, 0.0, 1.0, "");
        c.range("rl.q_init", rl.q_init, -1.0e6, 1.0e6, "");
        c.range("rl.seed", rl.seed as f64, 0.0, i64::MAX as f64, "");
        c.count("rl.seeds", rl.seeds, 1, 10_000);
        if rl.seed.checked_add(rl.seeds as u64).is_none() {
            c.push(
                "rl.seed",
                format!("{} + rl.seeds overflows 64 bits", rl.seed),
            );
        }
        c.count("rl.window", rl.window, 1, 1_000_000);
        c.count("rl.eval_every", rl.eval_every, 0, 100_000_000);
        c.count("rl.eval_episodes", rl.eval_episodes, 1, 100_000);
        c.range("rl.delta", rl.delta, 0.0, 1.0e6, "");
        c.list("rl.gamma_candidates", &rl.gamma_candidates, 1, |g| {
            in_range(g, 0.0, 1.0, "")
        });
        let g = &s.grid;
        c.count("grid.cells_x", g.cells_x, 2, MAX_CELLS_PER_SIDE);
        c.count("grid.cells_y", g.cells_y, 2, MAX_CELLS_PER_SIDE);
        let mut cell = |key: &str, v: [i64; 2]| -> Option<[usize; 2]> {
            match (
                resolve_index(v[0], g.cells_x),
                resolve_index(v[1], g.cells_y),
            ) {
                (Some(x), Some(y)) => Some([x, y]),
                _ => {
                    c.push(
                        key,
                        format!(
                            "{v:?} is outside the {} x {} grid; allowed -{} to {} for ix, -{} to {} for iy",
                            g.cells_x,
                            g.cells_y,
                            g.cells_x,
                            g.cells_x as i64 - 1,
                            g.cells_y,
                            g.cells_y as i64 - 1
                        ),
                    );
                    None
                }
            }
        };
        let start = cell("grid.start", g.start);
        let goal = cell("grid.goal", g.goal);
        if let (Some(a), Some(b)) = (start, goal)
            && a == b
        {
            c.hint(
                "grid.goal",
                format!(
                    "{:?} is grid.start's cell {a:?}: the episode would end before it begins",
                    g.goal
                ),
                "move B, e.g. --set grid.goal=[-1,-1]".into(),
            );
        }
        if g.metric == Metric::Objective {
            c.push(
                "grid.metric",
                "`objective` cannot be a reward (it is NaN where infeasible); allowed: access-pl, fronthaul-pl, sinr, e2e-rate".into(),
            );
        }
        c.count("grid.max_steps", g.max_steps, 0, 1_000_000_000);
        let levels = g.altitude_levels_m.len().max(1);
        if g.cells_x * g.cells_y * levels > MAX_STATES {
            c.push(
                "grid.cells_x",
                format!(
                    "{} x {} cells x {levels} levels = {} states; allowed at most {MAX_STATES}",
                    g.cells_x,
                    g.cells_y,
                    g.cells_x * g.cells_y * levels
                ),
            );
        }
        for (key, lv) in [
            ("grid.altitude_levels_m", &g.altitude_levels_m),
            ("updown.altitude_levels_m", &s.updown.altitude_levels_m),
        ] {
            c.list(key, lv, 0, |h| {
                in_range(
                    h,
                    u.min_altitude_m,
                    u.max_altitude_m,
                    " m (uav.min_altitude_m to uav.max_altitude_m)",
                )
            });
            if lv.windows(2).any(|w| w[1] <= w[0]) {
                c.push(key, "levels must be strictly increasing".into());
            }
            if lv.len() > MAX_LEVELS {
                c.push(
                    key,
                    format!("{} levels; allowed at most {MAX_LEVELS}", lv.len()),
                );
            }
        }
        if g.altitude_levels_m.len() == 1 {
            c.push(
                "grid.altitude_levels_m",
                "give none (2-D at uav.altitude_m) or at least two levels (3-D)".into(),
            );
        }
        if s.updown.altitude_levels_m.len() < 2 {
            c.push(
                "updown.altitude_levels_m",
                "needs at least two levels".into(),
            );
        }
        c.count("grid.quadrature", g.quadrature, 1, MAX_QUADRATURE);
        c.range("grid.energy_weight", g.energy_weight, 0.0, 1.0e6, "");
        c.range("grid.landing_bonus", g.landing_bonus, -1.0e6, 1.0e6, "");
        let ud = &s.updown;
        c.range("updown.p_slip", ud.p_slip, 0.0, 1.0, "");
        c.range("updown.landing_bonus", ud.landing_bonus, -1.0e6, 1.0e6, "");
        c.count("updown.columns", ud.columns, 2, MAX_CELLS_PER_SIDE);
        c.count("updown.rows", ud.rows, 1, MAX_CELLS_PER_SIDE);
        let lateral = match ud.axis {
            Axis::Lateral => ud.rows,
            Axis::Altitude => ud.altitude_levels_m.len(),
        };
        let what = match ud.axis {
            Axis::Lateral => "rows (updown.rows)",
            Axis::Altitude => "levels (updown.altitude_levels_m)",
        };
        let mut lat = |key: &str, v: i64| match resolve_index(v, lateral) {
            Some(x) => Some(x),
            None => {
                c.push(
                    key,
                    format!(
                        "{v} is outside the {lateral} {what}; allowed -{lateral} to {}",
                        lateral as i64 - 1
                    ),
                );
                None
            }
        };
        let ud_start = lat("updown.start", ud.start);
        let ud_goal = lat("updown.goal", ud.goal);
        if ud.axis == Axis::Altitude && ud.row >= ud.rows {
            c.push(
                "updown.row",
                format!(
                    "{} is out of range; allowed 0 to {}",
                    ud.row,
                    ud.rows.saturating_sub(1)
                ),
            );
        }
        if let (Some(a), Some(b)) = (ud_start, ud_goal)
            && (2..=MAX_CELLS_PER_SIDE).contains(&ud.columns)
        {
            let n = aru_uav::updown::landing_sequences(ud.columns - 1, lateral, a, b);
            if n < 2 {
                c.hint(
                    "updown.columns",
                    format!(
                        "{} columns leave {n} sequence(s) of up/down moves that land in B's position from A's: the rewards cannot decide the path",
                        ud.columns
                    ),
                    format!(
                        "give more columns than the {} moves between A and B need, e.g. --set updown.columns={}",
                        a.abs_diff(b),
                        a.abs_diff(b) + 3
                    ),
                );
            }
        }
        let rp = &s.reproduce;
        c.count("reproduce.episodes", rp.episodes, 1, 100_000_000);
        c.count("reproduce.seeds", rp.seeds, 1, 10_000);
        c.count(
            "reproduce.quick_episodes",
            rp.quick_episodes,
            1,
            100_000_000,
        );
        c.count("reproduce.quick_seeds", rp.quick_seeds, 1, 10_000);
        c.count(
            "reproduce.tuned_episodes",
            rp.tuned_episodes,
            1,
            100_000_000,
        );
        c.count(
            "reproduce.quick_tuned_episodes",
            rp.quick_tuned_episodes,
            1,
            100_000_000,
        );
        for (key, sizes) in [
            ("reproduce.grid_sizes", &rp.grid_sizes),
            ("reproduce.quick_grid_sizes", &rp.quick_grid_sizes),
            ("reproduce.table_i_grid_sizes", &rp.table_i_grid_sizes),
            (
                "reproduce.quick_table_i_grid_sizes",
                &rp.quick_table_i_grid_sizes,
            ),
        ] {
            c.list(key, sizes, 1, |n| {
                (!(2..=MAX_CELLS_PER_SIDE).contains(&n)).then(|| {
                    format!("{n} is out of range; allowed 2 to {MAX_CELLS_PER_SIDE} cells per side")
                })
            });
        }
        let en = &s.energy;
        c.range("energy.p0_w", en.p0_w, 0.0, 1.0e5, " W");
        c.range("energy.pi_w", en.pi_w, 0.0, 1.0e5, " W");
        c.positive("energy.u_tip_mps", en.u_tip_mps, " m/s");
        c.positive("energy.v0_mps", en.v0_mps, " m/s");
        c.range("energy.d0", en.d0, 0.0, 100.0, "");
        c.range("energy.rho_kg_m3", en.rho_kg_m3, 0.0, 100.0, " kg/m^3");
        c.range("energy.solidity", en.solidity, 0.0, 1.0, "");
        c.range("energy.rotor_area_m2", en.rotor_area_m2, 0.0, 1.0e3, " m^2");
        c.range("energy.weight_n", en.weight_n, 0.0, 1.0e6, " N");
        c.positive("energy.climb_speed_mps", en.climb_speed_mps, " m/s");
        if en.u_tip_mps.is_finite() && u.speed_mps.is_finite() && u.speed_mps > en.u_tip_mps {
            c.push(
                "uav.speed_mps",
                format!(
                    "{} m/s is above the rotor tip speed energy.u_tip_mps = {} m/s",
                    num(u.speed_mps),
                    num(en.u_tip_mps)
                ),
            );
        }
        check_mimo(&mut c, s);
        c.range(
            "scene.building_height_m",
            s.scene.building_height_m,
            0.0,
            1.0e4,
            " m",
        );
        if s.radio.los_model == LosChoice::Geometric {
            if s.scene.file.is_empty() {
                c.push_hint(
                    "radio.los_model",
                    "\"geometric\" decides the LoS from the buildings of a scene file, and scene.file is empty".into(),
                    "set scene.file (e.g. examples/scenes/city.geojson) or use radio.los_model = \"corrected\"",
                );
            }
            if s.radio.fronthaul_model == FronthaulModel::MimoErgodic {
                c.push_hint(
                    "radio.los_model",
                    "\"geometric\" is not supported with radio.fronthaul_model = \"mimo-ergodic\" (its rate map draws the LoS from the probability)".into(),
                    "use radio.fronthaul_model = \"scalar\"",
                );
            }
        }
        if !s.scene.file.is_empty() && s.rl.scenario == ScenarioKind::Updown {
            c.push_hint(
                "scene.file",
                "scene files are supported by the gridworld only, not by rl.scenario = \"updown\""
                    .into(),
                "use rl.scenario = \"grid\", or clear scene.file",
            );
        }
        if c.out.is_empty() {
            // The libraries' own checks, which the rules above imply; a failure here would be
            // a rule missing above, reported rather than left to fail later.
            let layout = LayoutSpec {
                x_m: a.x_m,
                y_m: a.y_m,
                subregion_x_m: a.subregion_x_m,
                subregion_y_m: a.subregion_y_m,
                cluster_offset_m: n.cluster_offset_m,
                node_height_m: n.height_m,
                towers_xy_m: t.positions_m.clone(),
                tower_height_m: t.height_m,
            };
            if let Err(e) = layout.check() {
                c.push(&format!("area.{}", e.field), e.to_string());
            }
            if let Err(e @ aru_uav::energy::EnergyError::Invalid { field, .. }) = s.energy.check() {
                c.push(&format!("energy.{field}"), e.to_string());
            }
        }
        if c.out.is_empty() {
            // Every rule above passed, so every index resolved.
            let (Some(start), Some(goal), Some(us), Some(ug)) = (start, goal, ud_start, ud_goal)
            else {
                return Err(c.out);
            };
            Ok(Valid {
                spec: self,
                start,
                goal,
                updown_ends: [us, ug],
                city: None,
            })
        } else {
            Err(c.out)
        }
    }
}

fn check_mimo(c: &mut Checker, s: &Spec) {
    let m = &s.mimo;
    c.count("mimo.paths", m.paths, 1, 1000);
    c.range("mimo.rician_k_db", m.rician_k_db, -100.0, 100.0, " dB");
    c.range("mimo.p_los", m.p_los, 0.0, 1.0, "");
    c.list("mimo.beta", &m.beta, 1, |b| in_range(b, -10.0, 10.0, ""));
    c.range("mimo.rapp_smoothness", m.rapp_smoothness, 0.1, 100.0, "");
    c.list("mimo.input_backoff_db", &m.input_backoff_db, 1, |b| {
        in_range(b, -30.0, 40.0, " dB")
    });
    let mut seen = Vec::new();
    c.list("mimo.receivers", &m.receivers, 1, |r| {
        let dup = seen.contains(&r);
        seen.push(r);
        dup.then(|| format!("`{}` is listed twice", r.name()))
    });
    c.list("mimo.snr_db", &m.snr_db, 1, |v| {
        in_range(v, -100.0, 100.0, " dB")
    });
    c.count("mimo.symbols", m.symbols, 1, 100_000_000);
    c.count("mimo.frames", m.frames, 1, 100_000);
    c.count("mimo.pilots", m.pilots, 1, 1_000_000);
    c.range(
        "mimo.cu_snr_offset_db",
        m.cu_snr_offset_db,
        -100.0,
        100.0,
        " dB",
    );
    c.count("mimo.trials", m.trials, 1, 1_000_000_000);
    if !(m.outage > 0.0 && m.outage < 1.0) {
        c.push(
            "mimo.outage",
            format!("{} must be strictly between 0 and 1", num(m.outage)),
        );
    }
    c.count("mimo.fronthaul_trials", m.fronthaul_trials, 1, 10_000_000);
    c.range(
        "mimo.fronthaul_spacing_m",
        m.fronthaul_spacing_m,
        1.0,
        1.0e6,
        " m",
    );
    let u = &s.uav;
    let lv = &m.fronthaul_altitudes_m;
    c.list("mimo.fronthaul_altitudes_m", lv, 0, |h| {
        in_range(
            h,
            u.min_altitude_m,
            u.max_altitude_m,
            " m (uav.min_altitude_m to uav.max_altitude_m)",
        )
    });
    if lv.windows(2).any(|w| w[1] <= w[0]) {
        c.push(
            "mimo.fronthaul_altitudes_m",
            "levels must be strictly increasing".into(),
        );
    }
    if s.radio.fronthaul_model == FronthaulModel::MimoErgodic {
        check_fronthaul_map(c, s);
    }
    if m.mlp_hidden.len() > 8 {
        c.push(
            "mimo.mlp_hidden",
            format!("{} layers; allowed 1 to 8", m.mlp_hidden.len()),
        );
    }
    c.list("mimo.mlp_hidden", &m.mlp_hidden, 1, |w| {
        (!(1..=4096).contains(&w)).then(|| format!("{w} is out of range; allowed 1 to 4096"))
    });
    c.count("mimo.mlp_epochs", m.mlp_epochs, 1, 100_000);
    c.count("mimo.mlp_batch", m.mlp_batch, 1, 1_000_000);
    if !(m.mlp_learning_rate.is_finite() && m.mlp_learning_rate > 0.0 && m.mlp_learning_rate <= 1.0)
    {
        c.push(
            "mimo.mlp_learning_rate",
            format!(
                "{} is out of range; allowed (0, 1]",
                num(m.mlp_learning_rate)
            ),
        );
    }
    c.range("mimo.seed", m.seed as f64, 0.0, i64::MAX as f64, "");
    if m.pilots < s.nodes.antennas {
        c.push(
            "mimo.pilots",
            format!(
                "{} pilot vectors cannot estimate {} streams; allowed at least nodes.antennas = {}",
                m.pilots, s.nodes.antennas, s.nodes.antennas
            ),
        );
    }
    if m.receivers.contains(&ReceiverKind::Zf) {
        let ncu = s.towers.array_rows * s.towers.array_cols;
        if s.nodes.antennas > s.uav.rx_antennas.min(ncu) {
            c.hint(
                "mimo.receivers",
                format!(
                    "zero-forcing needs as many receive as transmit antennas at every hop: nodes.antennas = {}, uav.rx_antennas = {}, tower array {ncu}",
                    s.nodes.antennas, s.uav.rx_antennas
                ),
                "drop zf from mimo.receivers or use fewer streams".into(),
            );
        }
    }
}

/// The rules of the fronthaul rate map (`radio.fronthaul_model = "mimo-ergodic"`): its levels
/// cover every altitude flown, and its size (nodes x draws) is one aru-mimo accepts and
/// computes in minutes, not hours. Skipped where a value it needs is itself out of range
/// (already reported).
fn check_fronthaul_map(c: &mut Checker, s: &Spec) {
    use crate::scene::{
        FRONTHAUL_DRAW_COST_S, MAX_FRONTHAUL_DRAWS, flown_altitudes_m, fronthaul_levels_m,
        fronthaul_nodes_along,
    };
    let m = &s.mimo;
    let key = "mimo.fronthaul_altitudes_m";
    let flown = flown_altitudes_m(s);
    if flown.iter().any(|h| !h.is_finite()) {
        return;
    }
    let levels = fronthaul_levels_m(s);
    if !m.fronthaul_altitudes_m.is_empty() {
        let (lo, hi) = (levels[0], levels[levels.len() - 1]);
        if let Some(h) = flown.iter().find(|h| **h < lo || **h > hi) {
            c.hint(
                key,
                format!(
                    "[{}, {}] m does not cover the altitude {} m that the configuration flies (uav.altitude_m, grid.altitude_levels_m or updown.altitude_levels_m): the map would clamp to its nearest level there",
                    num(lo),
                    num(hi),
                    num(*h)
                ),
                "add the level, or leave mimo.fronthaul_altitudes_m empty (every altitude flown)"
                    .into(),
            );
        }
    }
    if levels.len() > aru_uav::cells::MAX_LEVELS {
        c.hint(
            key,
            format!(
                "{} altitude levels for the fronthaul rate map; allowed at most {}",
                levels.len(),
                aru_uav::cells::MAX_LEVELS
            ),
            "give the levels explicitly in mimo.fronthaul_altitudes_m".into(),
        );
        return;
    }
    let a = &s.area;
    let sp = m.fronthaul_spacing_m;
    let sides_ok = [a.x_m, a.y_m].iter().all(|v| v.is_finite() && *v >= 1.0);
    if !(sides_ok && sp.is_finite() && sp >= 1.0) || m.fronthaul_trials == 0 {
        return;
    }
    let (nx, ny) = (
        fronthaul_nodes_along(a.x_m, sp),
        fronthaul_nodes_along(a.y_m, sp),
    );
    let most = 4096;
    if nx.max(ny) > most {
        c.hint(
            "mimo.fronthaul_spacing_m",
            format!(
                "{} m over the {} x {} m area gives {nx} x {ny} fronthaul map nodes; allowed at most {most} along a side",
                num(sp),
                num(a.x_m),
                num(a.y_m)
            ),
            format!(
                "use a spacing of at least {} m",
                num((a.x_m.max(a.y_m) / (most - 1) as f64 * 1000.0).ceil() / 1000.0)
            ),
        );
        return;
    }
    let nodes = nx * ny * levels.len();
    let draws = nodes as f64 * m.fronthaul_trials as f64;
    if nodes > aru_mimo::fronthaul::MAX_NODES || draws > MAX_FRONTHAUL_DRAWS {
        c.hint(
            "mimo.fronthaul_spacing_m",
            format!(
                "the fronthaul rate map (radio.fronthaul_model = \"mimo-ergodic\") would take {nx} x {ny} nodes (spacing at most {} m over {} x {} m) x {} altitude level{} x {} draws each (mimo.fronthaul_trials) = {} channel draws, about {} of one core at ~{} us per draw; allowed at most {} draws (about {})",
                num(sp),
                num(a.x_m),
                num(a.y_m),
                levels.len(),
                if levels.len() == 1 { "" } else { "s" },
                m.fronthaul_trials,
                sci(draws),
                duration(draws * FRONTHAUL_DRAW_COST_S),
                num(FRONTHAUL_DRAW_COST_S * 1e6),
                sci(MAX_FRONTHAUL_DRAWS),
                duration(MAX_FRONTHAUL_DRAWS * FRONTHAUL_DRAW_COST_S)
            ),
            "raise mimo.fronthaul_spacing_m, lower mimo.fronthaul_trials, or give fewer levels in mimo.fronthaul_altitudes_m".into(),
        );
    }
}

/// `1.2e7`-style, two significant digits.
fn sci(v: f64) -> String {
    format!("{v:.1e}")
}

/// A duration in s, min or h, rounded.
fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

impl Valid {
    /// The parsed scene file, when `scene.file` is set.
    pub fn city(&self) -> Option<&City> {
        self.city.as_ref()
    }

    /// Attaches the parsed scene file and checks what needs it: geometric LoS needs buildings;
    /// A and B must be free and (in 2-D) B reachable from A around the blocked cells.
    pub(crate) fn attach_city(&mut self, city: City) -> Vec<Violation> {
        let mut c = Checker { out: Vec::new() };
        let sc = &city.scene;
        let s = &self.spec;
        if s.radio.los_model == LosChoice::Geometric && sc.num_buildings() == 0 {
            c.push_hint(
                "radio.los_model",
                format!("\"geometric\" needs buildings, and {} has none", city.name),
                "add \"building\" features to the scene file or use radio.los_model = \"corrected\"",
            );
        }
        let g = self.grid_spec();
        if g.altitudes_m.len() == 1 {
            let (nx, ny) = (g.cells_x, g.cells_y);
            let blocked = sc.blocked_cells(nx, ny, g.altitudes_m[0]);
            let at = |cell: [usize; 2]| blocked[cell[1] * nx + cell[0]];
            for (key, cell) in [("grid.start", g.start), ("grid.goal", g.goal)] {
                if at(cell) {
                    c.push_hint(
                        key,
                        format!(
                            "cell {cell:?} is blocked in {}: its centre lies outside the area, in a no-fly zone or in a building as high as the flight",
                            city.name
                        ),
                        "move it to a free cell, or move the zone",
                    );
                }
            }
            if c.out.is_empty() && !reachable(nx, ny, &blocked, g.start, g.goal) {
                c.push_hint(
                    "grid.goal",
                    format!(
                        "cell {:?} cannot be reached from grid.start {:?} around the blocked cells of {}",
                        g.goal, g.start, city.name
                    ),
                    "open a gap in the no-fly zones or move grid.goal",
                );
            }
        }
        self.city = Some(city);
        c.out
    }

    /// The checked configuration.
    pub fn spec(&self) -> &Spec {
        &self.spec
    }

    /// Gives the checked configuration back, unchecked (to change it and check it again).
    pub fn into_spec(self) -> Spec {
        self.spec
    }

    /// A, resolved to `[ix, iy]`.
    pub fn start_cell(&self) -> [usize; 2] {
        self.start
    }

    /// B, resolved to `[ix, iy]`.
    pub fn goal_cell(&self) -> [usize; 2] {
        self.goal
    }

    /// The configuration as TOML (every key; loads back to the same configuration).
    pub fn to_toml(&self) -> String {
        toml::Table::try_from(&self.spec)
            .map(|t| t.to_string())
            .unwrap_or_default()
    }

    /// Every key of the configuration in dotted form (`grid.cells_x`) with its value as TOML
    /// text, in key order: what a saved policy records of its training configuration.
    pub fn flat(&self) -> std::collections::BTreeMap<String, String> {
        fn walk(
            prefix: &str,
            v: &toml::Value,
            out: &mut std::collections::BTreeMap<String, String>,
        ) {
            match v {
                toml::Value::Table(t) => {
                    for (k, x) in t {
                        let key = if prefix.is_empty() {
                            k.clone()
                        } else {
                            format!("{prefix}.{k}")
                        };
                        walk(&key, x, out);
                    }
                }
                other => {
                    out.insert(prefix.to_string(), other.to_string());
                }
            }
        }
        let mut out = std::collections::BTreeMap::new();
        if let Ok(t) = toml::Table::try_from(&self.spec) {
            walk("", &toml::Value::Table(t), &mut out);
        }
        if let Some(city) = &self.city {
            out.insert(
                "scene.file (content, FNV-1a)".into(),
                format!("\"{}\"", city.content_hash),
            );
        }
        out
    }

    /// A fingerprint of the configuration: FNV-1a 64 of its canonical TOML, 16 hex digits.
    pub fn hash(&self) -> String {
        let text: String = self
            .flat()
            .iter()
            .map(|(k, v)| format!("{k}={v}\n"))
            .collect();
        fnv1a_hex(text.as_bytes())
    }

    /// The access environment of an environment name.
    pub fn environment(&self, name: EnvironmentName) -> aru_radio::Environment {
        name.environment(self.spec.radio.custom)
    }

    /// The layout parameters.
    pub fn layout_spec(&self) -> LayoutSpec {
        let s = &self.spec;
        LayoutSpec {
            x_m: s.area.x_m,
            y_m: s.area.y_m,
            subregion_x_m: s.area.subregion_x_m,
            subregion_y_m: s.area.subregion_y_m,
            cluster_offset_m: s.nodes.cluster_offset_m,
            node_height_m: s.nodes.height_m,
            towers_xy_m: s.towers.positions_m.clone(),
            tower_height_m: s.towers.height_m,
        }
    }

    /// The radio parameters of the scene.
    pub fn scene_spec(&self) -> SceneSpec {
        let r = &self.spec.radio;
        let model =
            |name| A2gModel::new(self.environment(name), r.fc_hz, r.los_model.probabilistic());
        SceneSpec {
            layout: self.layout_spec(),
            access: model(r.access_environment),
            access_by_subregion: r.environment_map.iter().map(|&n| model(n)).collect(),
            fronthaul: model(r.fronthaul_environment),
            bandwidth_hz: r.bandwidth_hz,
            noise_figure_db: r.noise_figure_db,
            node_tx_power_dbm: self.spec.nodes.tx_power_dbm,
            uav_tx_power_dbm: self.spec.uav.tx_power_dbm,
            tower_antennas: self.spec.towers.array_rows * self.spec.towers.array_cols,
            access_interference: r.access_interference,
            objective: r.objective,
        }
    }

    /// The gridworld parameters.
    pub fn grid_spec(&self) -> GridSpec {
        let s = &self.spec;
        let g = &s.grid;
        let altitudes_m = if g.altitude_levels_m.is_empty() {
            vec![s.uav.altitude_m]
        } else {
            g.altitude_levels_m.clone()
        };
        // 3-D: start at the level closest to uav.altitude_m.
        let start_level = altitudes_m
            .iter()
            .enumerate()
            .min_by(|a, b| {
                (a.1 - s.uav.altitude_m)
                    .abs()
                    .total_cmp(&(b.1 - s.uav.altitude_m).abs())
            })
            .map(|(i, _)| i)
            .unwrap_or(0);
        GridSpec {
            cells_x: g.cells_x,
            cells_y: g.cells_y,
            start: self.start,
            start_level,
            goal: self.goal,
            metric: g.metric,
            reward: g.reward,
            normalisation: g.normalisation,
            rule: g.reward_rule,
            energy_weight: g.energy_weight,
            landing_bonus: g.landing_bonus,
            power: s.energy,
            speed_mps: s.uav.speed_mps,
            max_steps: g.max_steps,
            altitudes_m,
            serve_offset_m: s.uav.serve_offset_m,
            quadrature: g.quadrature,
            path_loss_table: g.path_loss_table,
        }
    }

    /// The up/down parameters: `[updown]`'s geometry and bonus, `[grid]`'s reward.
    pub fn updown_spec(&self) -> UpDownSpec {
        let s = &self.spec;
        let g = &s.grid;
        let ud = &s.updown;
        UpDownSpec {
            cells_x: ud.columns,
            cells_y: ud.rows,
            axis: ud.axis,
            start: self.updown_ends[0],
            goal: self.updown_ends[1],
            row: ud.row,
            altitude_m: s.uav.altitude_m,
            levels_m: ud.altitude_levels_m.clone(),
            p_slip: ud.p_slip,
            landing_bonus: ud.landing_bonus,
            rule: g.reward_rule,
            energy_weight: g.energy_weight,
            power: s.energy,
            speed_mps: s.uav.speed_mps,
            metric: g.metric,
            reward: g.reward,
            normalisation: g.normalisation,
            serve_offset_m: s.uav.serve_offset_m,
            quadrature: g.quadrature,
            path_loss_table: g.path_loss_table,
        }
    }

    /// The learning parameters of `algorithm` over `episodes` episodes with step limit
    /// `max_steps`.
    pub fn learn_config(
        &self,
        algorithm: Algorithm,
        episodes: usize,
        max_steps: usize,
    ) -> LearnConfig {
        let rl = &self.spec.rl;
        let ramp = if rl.decay_episodes > 0 {
            rl.decay_episodes
        } else {
            episodes
        };
        LearnConfig {
            algorithm,
            episodes,
            gamma: rl.gamma,
            alpha: Schedule::of_kind(
                rl.alpha_schedule,
                rl.alpha,
                rl.alpha_final,
                ramp,
                rl.decay_rate,
            ),
            epsilon: Schedule::of_kind(
                rl.epsilon_schedule,
                rl.epsilon,
                rl.epsilon_final,
                ramp,
                rl.decay_rate,
            ),
            q_init: rl.q_init,
            max_steps,
            window: rl.window,
        }
    }

    /// The rotary-wing power model.
    pub fn power_model(&self) -> PowerModel {
        self.spec.energy
    }

    /// The seeds of `aru train`: `rl.seed`, `rl.seed + 1`, ... (`rl.seeds` of them).
    pub fn train_seeds(&self) -> Vec<u64> {
        let rl = &self.spec.rl;
        (0..rl.seeds as u64).map(|k| rl.seed + k).collect()
    }
}
