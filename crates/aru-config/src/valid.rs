//! [`Valid`]: a checked configuration, and the libraries' parameter types built from it
//! (which cannot fail: every rule held).

use crate::spec::Spec;
use aru_radio::EnvironmentName;
use aru_rl::learn::LearnConfig;
use aru_rl::{Algorithm, Schedule};
use aru_uav::energy::PowerModel;
use aru_uav::grid::{GridChecked, GridSpec};
use aru_uav::layout::LayoutSpec;
use aru_uav::mission::{MissionChecked, MissionSpec};
use aru_uav::scenario::ScenarioKind;
use aru_uav::scene::SceneSpec;
use aru_uav::uav::UavFlight;
use aru_uav::updown::{UpDownChecked, UpDownSpec};

/// A checked configuration: every key in range, every rule across keys satisfied. Built only
/// by [`Spec::check`] (through [`crate::Builder::build`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Valid {
    spec: Spec,
    grid: GridChecked,
    updown: UpDownChecked,
    mission: MissionChecked,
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

impl PartialEq for City {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name && std::sync::Arc::ptr_eq(&self.scene, &other.scene)
    }
}

impl Valid {
    pub(crate) fn new(
        spec: Spec,
        grid: GridChecked,
        updown: UpDownChecked,
        mission: MissionChecked,
    ) -> Self {
        Self {
            spec,
            grid,
            updown,
            mission,
            city: None,
        }
    }

    /// The parsed scene file, when `scene.file` is set.
    pub fn city(&self) -> Option<&City> {
        self.city.as_ref()
    }

    /// Attaches the parsed scene file (checked by the rules that need it).
    pub(crate) fn set_city(&mut self, city: City) {
        self.city = Some(city);
    }

    /// The checked configuration.
    pub fn spec(&self) -> &Spec {
        &self.spec
    }

    /// Gives the checked configuration back, unchecked (to change it and check it again).
    pub fn into_spec(self) -> Spec {
        self.spec
    }

    /// The checked `[grid]`.
    pub fn grid_checked(&self) -> &GridChecked {
        &self.grid
    }

    /// A, resolved to `[ix, iy]`.
    pub fn start_cell(&self) -> [usize; 2] {
        self.grid.start()
    }

    /// B, resolved to `[ix, iy]`.
    pub fn goal_cell(&self) -> [usize; 2] {
        self.grid.goal()
    }

    /// The configuration as TOML (every key; loads back to the same configuration).
    pub fn to_toml(&self) -> String {
        toml::Table::try_from(&self.spec)
            .map(|t| t.to_string())
            .unwrap_or_default()
    }

    /// The access environment of an environment name.
    pub fn environment(&self, name: EnvironmentName) -> aru_radio::Environment {
        name.environment(self.spec.radio.custom)
    }

    /// The layout parameters.
    pub fn layout_spec(&self) -> LayoutSpec {
        let s = &self.spec;
        LayoutSpec::new(&s.area, &s.nodes, &s.towers)
    }

    /// The radio parameters of the scene.
    pub fn scene_spec(&self) -> SceneSpec {
        let s = &self.spec;
        let r = &s.radio;
        SceneSpec {
            layout: self.layout_spec(),
            access: r.model(r.access_environment),
            access_by_subregion: r.environment_map.iter().map(|&n| r.model(n)).collect(),
            fronthaul: r.model(r.fronthaul_environment),
            bandwidth_hz: r.bandwidth_hz,
            noise_figure_db: r.noise_figure_db,
            node_tx_power_dbm: s.nodes.tx_power_dbm,
            uav_tx_power_dbm: s.uav.tx_power_dbm,
            tower_antennas: s.towers.array_rows * s.towers.array_cols,
            access_interference: r.access_interference,
            objective: r.objective,
        }
    }

    /// The UAV's flight: altitude, speed, in-cell offset and power model.
    pub fn uav_flight(&self) -> UavFlight {
        UavFlight::new(&self.spec.uav, &self.spec.energy)
    }

    /// The gridworld parameters.
    pub fn grid_spec(&self) -> GridSpec {
        GridSpec::new(&self.grid, &self.uav_flight())
    }

    /// The up/down parameters: `[updown]`'s geometry and bonus, `[grid]`'s reward.
    pub fn updown_spec(&self) -> UpDownSpec {
        UpDownSpec::new(&self.updown, &self.grid, &self.uav_flight())
    }

    /// The mission parameters.
    pub fn mission_spec(&self) -> MissionSpec {
        MissionSpec::new(&self.mission, &self.uav_flight())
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

    /// The states and actions of scenario `kind` (the actions an upper bound), from the
    /// parameters alone: what a memory estimate needs before anything is built.
    pub fn states_actions(&self, kind: ScenarioKind) -> (u64, u64) {
        match kind {
            ScenarioKind::Grid => self.grid_spec().states_actions(),
            ScenarioKind::Updown => self.updown_spec().states_actions(),
            ScenarioKind::Mission => self
                .mission_spec()
                .states_actions([self.spec.area.x_m, self.spec.area.y_m]),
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
