//! The typed schema of the configuration, its range checks and its conversion into the
//! libraries' parameter types. Defaults live only in `default.toml`.

use super::mimo::MimoSection;
use anyhow::{Result, anyhow};
use aru_radio::{A2gModel, Environment, LosModel};
use aru_uav::layout::LayoutSpec;
use aru_uav::scene::{Metric, SceneSpec};
use serde::{Deserialize, Serialize};

/// The whole configuration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    pub area: AreaSection,
    pub uav: UavSection,
    pub nodes: NodesSection,
    pub towers: TowersSection,
    pub radio: RadioSection,
    pub map: MapSection,
    pub rl: RlSection,
    pub grid: GridSection,
    pub updown: UpdownSection,
    pub reproduce: ReproduceSection,
    pub energy: EnergySection,
    pub mimo: MimoSection,
}

/// `[rl]`: the learning run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RlSection {
    pub scenario: String,
    pub algo: String,
    pub episodes: i64,
    pub alpha: f64,
    pub alpha_schedule: String,
    pub alpha_final: f64,
    pub epsilon: f64,
    pub epsilon_schedule: String,
    pub epsilon_final: f64,
    pub decay_episodes: i64,
    pub decay_rate: f64,
    pub gamma: f64,
    pub q_init: f64,
    pub seed: i64,
    pub seeds: i64,
    pub window: i64,
    pub delta: f64,
    pub gamma_candidates: Vec<f64>,
}

/// `[grid]`: scenario 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSection {
    pub cells_x: i64,
    pub cells_y: i64,
    pub start: Vec<i64>,
    pub goal: Vec<i64>,
    pub metric: String,
    pub reward: String,
    pub normalisation: String,
    pub penalty: bool,
    pub max_steps: i64,
    pub altitude_levels_m: Vec<f64>,
    pub quadrature: i64,
    pub path_loss_table: bool,
}

/// `[updown]`: scenario 2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UpdownSection {
    pub axis: String,
    pub p_slip: f64,
    pub landing_bonus: f64,
    pub altitude_levels_m: Vec<f64>,
}

/// `[reproduce]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReproduceSection {
    pub episodes: i64,
    pub seeds: i64,
    pub grid_sizes: Vec<i64>,
    pub quick_episodes: i64,
    pub quick_seeds: i64,
    pub quick_grid_sizes: Vec<i64>,
}

/// Scenario names.
pub const SCENARIOS: [&str; 2] = ["grid", "updown"];
/// Method names.
pub const ALGOS: [&str; 5] = ["q-learning", "sarsa", "expected-sarsa", "double-q", "mdp"];
const SCHEDULES: [&str; 3] = ["constant", "linear", "exponential"];

/// `[energy]`: the rotary-wing power model (MODEL.md §9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnergySection {
    pub p0_w: f64,
    pub pi_w: f64,
    pub u_tip_mps: f64,
    pub v0_mps: f64,
    pub d0: f64,
    pub rho_kg_m3: f64,
    pub solidity: f64,
    pub rotor_area_m2: f64,
}

/// `[area]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AreaSection {
    pub x_m: f64,
    pub y_m: f64,
    pub subregion_x_m: f64,
    pub subregion_y_m: f64,
}

/// `[uav]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavSection {
    pub altitude_m: f64,
    pub min_altitude_m: f64,
    pub max_altitude_m: f64,
    pub speed_mps: f64,
    pub tx_power_dbm: f64,
    pub rx_antennas: i64,
    pub tx_antennas: i64,
    pub serve_offset_m: f64,
}

/// `[nodes]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodesSection {
    pub cluster_offset_m: f64,
    pub layout_seed: i64,
    pub height_m: f64,
    pub tx_power_dbm: f64,
    pub antennas: i64,
}

/// `[towers]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TowersSection {
    pub positions_m: Vec<Vec<f64>>,
    pub height_m: f64,
    pub array_rows: i64,
    pub array_cols: i64,
}

/// `[radio.custom]`: a custom A2G environment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CustomEnvironment {
    pub a: f64,
    pub b: f64,
    pub eta_los_db: f64,
    pub eta_nlos_db: f64,
}

/// `[radio]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RadioSection {
    pub fc_hz: f64,
    pub bandwidth_hz: f64,
    pub noise_figure_db: f64,
    pub los_model: String,
    pub access_environment: String,
    pub fronthaul_environment: String,
    pub environment_map: Vec<String>,
    pub fronthaul_model: String,
    pub custom: CustomEnvironment,
}

/// `[map]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapSection {
    pub metric: String,
    pub resolution_m: f64,
}

/// Collects `(key, message)` range violations.
pub(crate) struct Checker<'a> {
    pub errs: &'a mut Vec<(String, String)>,
}

impl Checker<'_> {
    pub fn range(&mut self, key: &str, v: f64, lo: f64, hi: f64, unit: &str) {
        if !(v.is_finite() && v >= lo && v <= hi) {
            self.errs.push((
                key.into(),
                format!("{v} is out of range; allowed [{lo}, {hi}]{unit}"),
            ));
        }
    }
    pub fn positive(&mut self, key: &str, v: f64, unit: &str) {
        if !(v.is_finite() && v > 0.0) {
            self.errs
                .push((key.into(), format!("{v} must be a finite number > 0{unit}")));
        }
    }
    pub fn int_range(&mut self, key: &str, v: i64, lo: i64, hi: i64) {
        if v < lo || v > hi {
            self.errs.push((
                key.into(),
                format!("{v} is out of range; allowed {lo} to {hi}"),
            ));
        }
    }
    pub fn one_of(&mut self, key: &str, v: &str, allowed: &[&str]) {
        if !allowed.contains(&v) {
            self.errs.push((
                key.into(),
                format!("`{v}` is not one of: {}", allowed.join(", ")),
            ));
        }
    }
    pub fn fail(&mut self, key: &str, msg: String) {
        self.errs.push((key.into(), msg));
    }
}

const ENV_NAMES: [&str; 6] = [
    "table-i",
    "suburban",
    "urban",
    "dense-urban",
    "highrise-urban",
    "custom",
];

impl Config {
    /// The embedded defaults.
    pub fn default_config() -> Result<Self> {
        let t: toml::Table = super::DEFAULT_TOML
            .parse()
            .map_err(|e| anyhow!("embedded default configuration is invalid: {e}"))?;
        toml::Value::Table(t)
            .try_into()
            .map_err(|e: toml::de::Error| anyhow!("embedded default configuration is invalid: {e}"))
    }

    /// Range checks; pushes `(dotted key, message)` per violation.
    pub fn validate(&self, errs: &mut Vec<(String, String)>) {
        let mut c = Checker { errs };
        let a = &self.area;
        c.range("area.x_m", a.x_m, 1.0, 1.0e6, " m");
        c.range("area.y_m", a.y_m, 1.0, 1.0e6, " m");
        c.range(
            "area.subregion_x_m",
            a.subregion_x_m,
            1.0,
            a.x_m.max(1.0),
            " m (at most area.x_m)",
        );
        c.range(
            "area.subregion_y_m",
            a.subregion_y_m,
            1.0,
            a.y_m.max(1.0),
            " m (at most area.y_m)",
        );
        for (key, len, sub) in [
            ("area.subregion_x_m", a.x_m, a.subregion_x_m),
            ("area.subregion_y_m", a.y_m, a.subregion_y_m),
        ] {
            if sub > 0.0 && len > 0.0 {
                let n = (len / sub).round();
                if n < 1.0 || (n * sub - len).abs() > 1e-6 * len {
                    c.fail(
                        key,
                        format!("{sub} m does not divide the area side of {len} m into whole sub-regions"),
                    );
                }
            }
        }
        let u = &self.uav;
        c.range("uav.min_altitude_m", u.min_altitude_m, 1.0, 10_000.0, " m");
        c.range(
            "uav.max_altitude_m",
            u.max_altitude_m,
            u.min_altitude_m,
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
        c.int_range("uav.rx_antennas", u.rx_antennas, 1, 64);
        c.int_range("uav.tx_antennas", u.tx_antennas, 1, 64);
        c.range("uav.serve_offset_m", u.serve_offset_m, 0.0, 1.0e6, " m");
        let n = &self.nodes;
        c.range(
            "nodes.cluster_offset_m",
            n.cluster_offset_m,
            0.0,
            (a.subregion_x_m.min(a.subregion_y_m) / 2.0).max(0.0),
            " m (at most half a sub-region)",
        );
        c.int_range("nodes.layout_seed", n.layout_seed, 0, i64::MAX);
        c.range(
            "nodes.height_m",
            n.height_m,
            0.0,
            u.min_altitude_m.min(10_000.0),
            " m (below uav.min_altitude_m)",
        );
        c.range("nodes.tx_power_dbm", n.tx_power_dbm, -50.0, 60.0, " dBm");
        c.int_range("nodes.antennas", n.antennas, 1, 64);
        let t = &self.towers;
        if t.positions_m.is_empty() {
            c.fail(
                "towers.positions_m",
                "needs at least one tower [x_m, y_m]".into(),
            );
        }
        for (i, p) in t.positions_m.iter().enumerate() {
            if p.len() != 2 || p.iter().any(|v| !v.is_finite()) {
                c.fail(
                    "towers.positions_m",
                    format!("entry {i} must be [x_m, y_m] with finite numbers, found {p:?}"),
                );
            }
        }
        c.range("towers.height_m", t.height_m, 0.0, 1000.0, " m");
        c.int_range("towers.array_rows", t.array_rows, 1, 1024);
        c.int_range("towers.array_cols", t.array_cols, 1, 1024);
        let r = &self.radio;
        c.range("radio.fc_hz", r.fc_hz, 1.0e6, 1.0e12, " Hz");
        c.range("radio.bandwidth_hz", r.bandwidth_hz, 1.0, 1.0e11, " Hz");
        c.range("radio.noise_figure_db", r.noise_figure_db, 0.0, 50.0, " dB");
        c.one_of(
            "radio.los_model",
            &r.los_model,
            &["corrected", "paper-literal"],
        );
        c.one_of(
            "radio.access_environment",
            &r.access_environment,
            &ENV_NAMES,
        );
        c.one_of(
            "radio.fronthaul_environment",
            &r.fronthaul_environment,
            &ENV_NAMES,
        );
        c.one_of(
            "radio.fronthaul_model",
            &r.fronthaul_model,
            &["scalar", "mimo-ergodic"],
        );
        for (i, name) in r.environment_map.iter().enumerate() {
            if !ENV_NAMES.contains(&name.as_str()) {
                c.fail(
                    "radio.environment_map",
                    format!("entry {i} `{name}` is not one of: {}", ENV_NAMES.join(", ")),
                );
            }
        }
        if a.subregion_x_m > 0.0 && a.subregion_y_m > 0.0 {
            let cells =
                ((a.x_m / a.subregion_x_m).round() * (a.y_m / a.subregion_y_m).round()) as usize;
            if !r.environment_map.is_empty() && r.environment_map.len() != cells {
                c.fail(
                    "radio.environment_map",
                    format!("has {} entries but the area has {cells} sub-regions (one name per sub-region, row-major)", r.environment_map.len()),
                );
            }
        }
        let e = &r.custom;
        c.range("radio.custom.a", e.a, 0.0, 1000.0, "");
        c.range("radio.custom.b", e.b, 0.0, 100.0, " per degree");
        c.range("radio.custom.eta_los_db", e.eta_los_db, 0.0, 200.0, " dB");
        c.range("radio.custom.eta_nlos_db", e.eta_nlos_db, 0.0, 200.0, " dB");
        c.one_of("map.metric", &self.map.metric, &Metric::NAMES);
        c.range(
            "map.resolution_m",
            self.map.resolution_m,
            0.01,
            a.x_m.min(a.y_m).max(0.01),
            " m",
        );
        let rl = &self.rl;
        c.one_of("rl.scenario", &rl.scenario, &SCENARIOS);
        c.one_of("rl.algo", &rl.algo, &ALGOS);
        c.int_range("rl.episodes", rl.episodes, 1, 100_000_000);
        c.range("rl.alpha", rl.alpha, 0.0, 1.0, "");
        c.one_of("rl.alpha_schedule", &rl.alpha_schedule, &SCHEDULES);
        c.range("rl.alpha_final", rl.alpha_final, 0.0, 1.0, "");
        c.range("rl.epsilon", rl.epsilon, 0.0, 1.0, "");
        c.one_of("rl.epsilon_schedule", &rl.epsilon_schedule, &SCHEDULES);
        c.range("rl.epsilon_final", rl.epsilon_final, 0.0, 1.0, "");
        c.int_range("rl.decay_episodes", rl.decay_episodes, 0, 100_000_000);
        c.range("rl.decay_rate", rl.decay_rate, 0.0, 1.0, "");
        c.range("rl.gamma", rl.gamma, 0.0, 1.0, "");
        c.range("rl.q_init", rl.q_init, -1.0e6, 1.0e6, "");
        c.int_range("rl.seed", rl.seed, 0, i64::MAX);
        c.int_range("rl.seeds", rl.seeds, 1, 10_000);
        c.int_range("rl.window", rl.window, 1, 1_000_000);
        c.range("rl.delta", rl.delta, 0.0, 1.0e6, "");
        if rl.gamma_candidates.is_empty() {
            c.fail(
                "rl.gamma_candidates",
                "needs at least one discount factor".into(),
            );
        }
        for (i, g) in rl.gamma_candidates.iter().enumerate() {
            if !(g.is_finite() && (0.0..=1.0).contains(g)) {
                c.fail(
                    "rl.gamma_candidates",
                    format!("entry {i} = {g} is out of range; allowed [0, 1]"),
                );
            }
        }
        let g = &self.grid;
        c.int_range("grid.cells_x", g.cells_x, 2, 1000);
        c.int_range("grid.cells_y", g.cells_y, 2, 1000);
        for (key, cell) in [("grid.start", &g.start), ("grid.goal", &g.goal)] {
            if cell.len() != 2 {
                c.fail(
                    key,
                    format!("must be [ix, iy], found {} numbers", cell.len()),
                );
            } else if resolve_index(cell[0], g.cells_x).is_none()
                || resolve_index(cell[1], g.cells_y).is_none()
            {
                c.fail(key, format!("{cell:?} is outside the {} x {} grid; allowed -{} to {} for ix, -{} to {} for iy", g.cells_x, g.cells_y, g.cells_x, g.cells_x - 1, g.cells_y, g.cells_y - 1));
            }
        }
        if g.start.len() == 2
            && g.goal.len() == 2
            && self.grid_cell(&g.start) == self.grid_cell(&g.goal)
        {
            c.fail("grid.goal", "must differ from grid.start".into());
        }
        c.one_of(
            "grid.metric",
            &g.metric,
            &["access-pl", "fronthaul-pl", "sinr", "e2e-rate"],
        );
        c.one_of("grid.reward", &g.reward, &["sigmoid", "inverse-sigmoid"]);
        c.one_of(
            "grid.normalisation",
            &g.normalisation,
            &["minmax", "zscore", "none"],
        );
        c.int_range("grid.max_steps", g.max_steps, 0, 1_000_000_000);
        for (key, levels) in [
            ("grid.altitude_levels_m", &g.altitude_levels_m),
            ("updown.altitude_levels_m", &self.updown.altitude_levels_m),
        ] {
            for (i, h) in levels.iter().enumerate() {
                if !(h.is_finite() && *h >= u.min_altitude_m && *h <= u.max_altitude_m) {
                    c.fail(key, format!("entry {i} = {h} m is out of range; allowed [{}, {}] m (uav.min_altitude_m to uav.max_altitude_m)", u.min_altitude_m, u.max_altitude_m));
                }
            }
            if levels.windows(2).any(|w| w[1] <= w[0]) {
                c.fail(key, "levels must be strictly increasing".into());
            }
        }
        if self.grid.altitude_levels_m.len() == 1 {
            c.fail(
                "grid.altitude_levels_m",
                "give none (2-D at uav.altitude_m) or at least two levels (3-D)".into(),
            );
        }
        if self.updown.altitude_levels_m.len() < 2 {
            c.fail(
                "updown.altitude_levels_m",
                "needs at least two levels".into(),
            );
        }
        c.int_range("grid.quadrature", g.quadrature, 1, 64);
        let ud = &self.updown;
        c.one_of("updown.axis", &ud.axis, &["lateral", "altitude"]);
        c.range("updown.p_slip", ud.p_slip, 0.0, 1.0, "");
        c.range("updown.landing_bonus", ud.landing_bonus, -1.0e6, 1.0e6, "");
        let rp = &self.reproduce;
        c.int_range("reproduce.episodes", rp.episodes, 1, 100_000_000);
        c.int_range("reproduce.seeds", rp.seeds, 1, 10_000);
        c.int_range(
            "reproduce.quick_episodes",
            rp.quick_episodes,
            1,
            100_000_000,
        );
        c.int_range("reproduce.quick_seeds", rp.quick_seeds, 1, 10_000);
        for (key, sizes) in [
            ("reproduce.grid_sizes", &rp.grid_sizes),
            ("reproduce.quick_grid_sizes", &rp.quick_grid_sizes),
        ] {
            if sizes.is_empty() {
                c.fail(key, "needs at least one grid size".into());
            }
            for (i, n) in sizes.iter().enumerate() {
                if !(2..=1000).contains(n) {
                    c.fail(
                        key,
                        format!(
                            "entry {i} = {n} is out of range; allowed 2 to 1000 cells per side"
                        ),
                    );
                }
            }
        }
        let en = &self.energy;
        c.range("energy.p0_w", en.p0_w, 0.0, 1.0e5, " W");
        c.range("energy.pi_w", en.pi_w, 0.0, 1.0e5, " W");
        c.positive("energy.u_tip_mps", en.u_tip_mps, " m/s");
        c.positive("energy.v0_mps", en.v0_mps, " m/s");
        c.range("energy.d0", en.d0, 0.0, 100.0, "");
        c.range("energy.rho_kg_m3", en.rho_kg_m3, 0.0, 100.0, " kg/m^3");
        c.range("energy.solidity", en.solidity, 0.0, 1.0, "");
        c.range("energy.rotor_area_m2", en.rotor_area_m2, 0.0, 1.0e3, " m^2");
        self.mimo.validate(c.errs);
    }

    /// A `[ix, iy]` grid cell with negative indices resolved (valid after `validate`).
    pub fn grid_cell(&self, cell: &[i64]) -> (usize, usize) {
        (
            resolve_index(cell.first().copied().unwrap_or(0), self.grid.cells_x).unwrap_or(0),
            resolve_index(cell.get(1).copied().unwrap_or(0), self.grid.cells_y).unwrap_or(0),
        )
    }

    fn environment(&self, name: &str) -> Environment {
        if name == "custom" {
            let e = &self.radio.custom;
            Environment::new(e.a, e.b, e.eta_los_db, e.eta_nlos_db)
        } else {
            Environment::preset(name).unwrap_or_default()
        }
    }

    /// The LoS model chosen in `[radio]`.
    pub fn los_model(&self) -> LosModel {
        if self.radio.los_model == "paper-literal" {
            LosModel::PaperLiteral
        } else {
            LosModel::Corrected
        }
    }

    /// The node/tower layout parameters.
    pub fn layout_spec(&self) -> LayoutSpec {
        LayoutSpec {
            x_m: self.area.x_m,
            y_m: self.area.y_m,
            subregion_x_m: self.area.subregion_x_m,
            subregion_y_m: self.area.subregion_y_m,
            cluster_offset_m: self.nodes.cluster_offset_m,
            node_height_m: self.nodes.height_m,
            towers_xy_m: self
                .towers
                .positions_m
                .iter()
                .map(|p| {
                    [
                        p.first().copied().unwrap_or(0.0),
                        p.get(1).copied().unwrap_or(0.0),
                    ]
                })
                .collect(),
            tower_height_m: self.towers.height_m,
        }
    }

    /// The radio parameters of the scene, with `access` overriding the access environment
    /// (for `aru pathloss --env`) when given.
    pub fn scene_spec(&self) -> SceneSpec {
        let los = self.los_model();
        let fc = self.radio.fc_hz;
        let default_access = self.environment(&self.radio.access_environment);
        let access_by_subregion = if self.radio.environment_map.is_empty() {
            Vec::new()
        } else {
            self.radio
                .environment_map
                .iter()
                .map(|n| A2gModel::new(self.environment(n), fc, los))
                .collect()
        };
        SceneSpec {
            layout: self.layout_spec(),
            access: A2gModel::new(default_access, fc, los),
            access_by_subregion,
            fronthaul: A2gModel::new(self.environment(&self.radio.fronthaul_environment), fc, los),
            bandwidth_hz: self.radio.bandwidth_hz,
            noise_figure_db: self.radio.noise_figure_db,
            node_tx_power_dbm: self.nodes.tx_power_dbm,
            uav_tx_power_dbm: self.uav.tx_power_dbm,
            tower_antennas: (self.towers.array_rows * self.towers.array_cols).max(1) as usize,
        }
    }

    /// The access environment by name (used by `aru pathloss --env`).
    pub fn environment_named(&self, name: &str) -> Option<Environment> {
        if ENV_NAMES.contains(&name) {
            Some(self.environment(name))
        } else {
            None
        }
    }
}

/// Resolves a possibly negative index (`-1` = last) into `0..n`.
pub fn resolve_index(i: i64, n: i64) -> Option<usize> {
    let r = if i < 0 { n + i } else { i };
    (0..n).contains(&r).then_some(r as usize)
}

/// The environment names accepted in the configuration and by `--env`.
pub fn environment_names() -> &'static [&'static str] {
    &ENV_NAMES
}
