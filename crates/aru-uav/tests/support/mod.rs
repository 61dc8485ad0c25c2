//! The embedded defaults (`crates/aru-config/src/default.toml`, where every default of aru is
//! declared once) as the scenarios' parameters, for tests and benches: the paper's scenario
//! as the configuration defines it, through the same section checks the configuration runs.
#![allow(dead_code)]

use aru_params::Section;
use aru_uav::energy::PowerModel;
use aru_uav::grid::{GridParams, GridSpec};
use aru_uav::layout::{AreaParams, LayoutSpec, NodesParams, TowersParams};
use aru_uav::mission::{MissionParams, MissionSpec};
use aru_uav::scene::{RadioParams, SceneSpec};
use aru_uav::uav::{UavFlight, UavParams};
use aru_uav::updown::{UpDownParams, UpDownSpec};

/// The embedded defaults.
pub const DEFAULT_TOML: &str = include_str!("../../../aru-config/src/default.toml");

/// Section `name` of the defaults.
pub fn section<T: serde::de::DeserializeOwned>(name: &str) -> T {
    let table: toml::Table = DEFAULT_TOML.parse().expect("the defaults are TOML");
    table
        .get(name)
        .cloned()
        .expect("a section of the defaults")
        .try_into()
        .expect("the section deserialises")
}

/// `[grid]`.
pub fn grid_params() -> GridParams {
    section("grid")
}

/// `[updown]`.
pub fn updown_params() -> UpDownParams {
    section("updown")
}

/// `[mission]`.
pub fn mission_params() -> MissionParams {
    section("mission")
}

/// The mission of `p` (checked) flown at `altitude_m`.
pub fn mission_spec_of(p: &MissionParams, altitude_m: f64) -> MissionSpec {
    MissionSpec::new(&p.check().expect("valid [mission]"), &flight(altitude_m))
}

/// `[energy]`.
pub fn power() -> PowerModel {
    section("energy")
}

/// The UAV of `[uav]` and `[energy]`, flown at `altitude_m`.
pub fn flight(altitude_m: f64) -> UavFlight {
    let uav: UavParams = section("uav");
    UavFlight {
        altitude_m,
        ..UavFlight::new(&uav, &power())
    }
}

/// The gridworld of `p` (checked) flown at `altitude_m`.
pub fn grid_spec_of(p: &GridParams, altitude_m: f64) -> GridSpec {
    GridSpec::new(&p.check().expect("valid [grid]"), &flight(altitude_m))
}

/// `[grid]` with the paper's reward (access-pl, the sigmoid over min-max, no crash penalty),
/// the rest as the defaults: what the tests of the paper's scenario fly.
pub fn paper_grid_params() -> GridParams {
    GridParams {
        metric: aru_uav::scene::Metric::AccessPl,
        reward: aru_uav::reward::RewardForm::Sigmoid,
        crash_penalty: aru_uav::grid::CrashPenalty::Value(0.0),
        ..grid_params()
    }
}

/// The paper's gridworld (5 x 5, A = (0, 0), B = (4, 4), access-pl, sigmoid over min-max, the
/// markov rule, no crash penalty) flown at `altitude_m`.
pub fn grid_spec(altitude_m: f64) -> GridSpec {
    grid_spec_of(&paper_grid_params(), altitude_m)
}

/// The default gridworld (the embedded defaults: e2e-rate, the linear form, a crash penalty)
/// flown at `altitude_m`.
pub fn default_grid_spec(altitude_m: f64) -> GridSpec {
    grid_spec_of(&grid_params(), altitude_m)
}

/// The up/down MDP of `p` (checked), rewarded as the paper's `[grid]` ([`paper_grid_params`]),
/// flown at `altitude_m`.
pub fn updown_spec_of(p: &UpDownParams, altitude_m: f64) -> UpDownSpec {
    UpDownSpec::new(
        &p.check().expect("valid [updown]"),
        &paper_grid_params().check().expect("valid [grid]"),
        &flight(altitude_m),
    )
}

/// The default up/down MDP flown at `altitude_m`.
pub fn updown_spec(altitude_m: f64) -> UpDownSpec {
    updown_spec_of(&updown_params(), altitude_m)
}

/// The default layout.
pub fn layout_spec() -> LayoutSpec {
    let (area, nodes, towers): (AreaParams, NodesParams, TowersParams) =
        (section("area"), section("nodes"), section("towers"));
    LayoutSpec::new(&area, &nodes, &towers)
}

/// The default scene's radio (Table I's environment at 6 GHz, corrected LoS).
pub fn scene_spec() -> SceneSpec {
    let radio: RadioParams = section("radio");
    let uav: UavParams = section("uav");
    let nodes: NodesParams = section("nodes");
    let towers: TowersParams = section("towers");
    SceneSpec {
        layout: layout_spec(),
        access: radio.model(radio.access_environment),
        access_by_subregion: Vec::new(),
        fronthaul: radio.model(radio.fronthaul_environment),
        bandwidth_hz: radio.bandwidth_hz,
        noise_figure_db: radio.noise_figure_db,
        node_tx_power_dbm: nodes.tx_power_dbm,
        uav_tx_power_dbm: uav.tx_power_dbm,
        tower_antennas: towers.array_rows * towers.array_cols,
        access_interference: radio.access_interference,
        objective: radio.objective,
    }
}
