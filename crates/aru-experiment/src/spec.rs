//! The configuration as typed data: one struct per TOML section, deserialised by serde
//! straight into enums and numbers, the libraries' own types wherever a section or a key maps
//! onto one (`PowerModel` for `[energy]`, `Environment` for `[radio.custom]`, `Metric`,
//! `RewardForm`, `Normalisation`, `Axis`, `LosModel`, `ScheduleKind`, `Nonlinearity`,
//! `Modulation`, `ReceiverKind`, `LargeScale`). A [`Spec`] is *unchecked*: [`Spec::check`]
//! turns it into a [`crate::Valid`] or lists every violation.
//!
//! No default lives here: every key must be present, and the embedded
//! [`crate::DEFAULT_TOML`] supplies each one exactly once.

use aru_mimo::{LargeScale, Modulation, Nonlinearity, ReceiverKind};
use aru_radio::{Environment, EnvironmentName, LosModel};
use aru_rl::{Algorithm, ScheduleKind};
use aru_uav::energy::PowerModel;
use aru_uav::reward::{Normalisation, RewardForm, RewardRule};
use aru_uav::scene::{AccessInterference, Metric, ObjectiveForm};
use aru_uav::updown::Axis;
use serde::{Deserialize, Serialize};

/// The whole configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// `[area]`.
    pub area: AreaSpec,
    /// `[uav]`.
    pub uav: UavSpec,
    /// `[nodes]`.
    pub nodes: NodesSpec,
    /// `[towers]`.
    pub towers: TowersSpec,
    /// `[radio]`.
    pub radio: RadioSpec,
    /// `[map]`.
    pub map: MapSpec,
    /// `[rl]`.
    pub rl: RlSpec,
    /// `[grid]`.
    pub grid: GridSection,
    /// `[updown]`.
    pub updown: UpdownSection,
    /// `[reproduce]`.
    pub reproduce: ReproduceSpec,
    /// `[energy]`: the rotary-wing power model itself.
    pub energy: PowerModel,
    /// `[mimo]`.
    pub mimo: MimoSpec,
    /// `[scene]`.
    pub scene: SceneSection,
}

/// `[scene]`: a scene file (no-fly zones, buildings, the flyable area, hand-placed clusters
/// and towers; the `aru-scene` crate).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSection {
    /// Path of a `.geojson` (or `.json`) FeatureCollection or a uavSim `.png` mask; empty for
    /// none. The caller reads it (see `Builder::scene_file_bytes`).
    pub file: String,
    /// Roof height of a PNG mask's buildings, m.
    pub building_height_m: f64,
}

/// How each link's line of sight is decided (`radio.los_model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LosChoice {
    /// Al-Hourani's LoS probability, corrected form.
    Corrected,
    /// The paper's printed (typo) LoS probability.
    PaperLiteral,
    /// LoS or NLoS per link from the scene file's buildings (`P_LoS` in {0, 1}).
    Geometric,
}

impl LosChoice {
    /// The probability formula: the chosen one, or for `geometric` the corrected one, used
    /// only where no scene decides (the MIMO link studies' random geometry).
    pub fn probabilistic(self) -> LosModel {
        match self {
            Self::PaperLiteral => LosModel::PaperLiteral,
            Self::Corrected | Self::Geometric => LosModel::Corrected,
        }
    }
}

/// `[area]`: the area flown over and its sub-regions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AreaSpec {
    /// Width along x, m.
    pub x_m: f64,
    /// Height along y, m.
    pub y_m: f64,
    /// Sub-region width, m.
    pub subregion_x_m: f64,
    /// Sub-region height, m.
    pub subregion_y_m: f64,
}

/// `[uav]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavSpec {
    /// Flight altitude, m.
    pub altitude_m: f64,
    /// Lowest allowed altitude, m.
    pub min_altitude_m: f64,
    /// Highest allowed altitude, m.
    pub max_altitude_m: f64,
    /// Cruise speed, m/s.
    pub speed_mps: f64,
    /// Fronthaul transmit power, dBm.
    pub tx_power_dbm: f64,
    /// Receive antennas (access).
    pub rx_antennas: usize,
    /// Transmit antennas (fronthaul).
    pub tx_antennas: usize,
    /// Half-width of the in-cell position offset, m.
    pub serve_offset_m: f64,
}

/// `[nodes]`: the IoT node clusters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodesSpec {
    /// Half-width of each cluster's offset from its sub-region centre, m.
    pub cluster_offset_m: f64,
    /// Seed of the layout's random stream.
    pub layout_seed: u64,
    /// Ground height of the nodes, m.
    pub height_m: f64,
    /// Transmit power of each cluster, dBm.
    pub tx_power_dbm: f64,
    /// Transmit antennas per cluster.
    pub antennas: usize,
}

/// `[towers]`: the CU/DU towers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TowersSpec {
    /// Positions `[x_m, y_m]`.
    pub positions_m: Vec<[f64; 2]>,
    /// Height of every tower's array, m.
    pub height_m: f64,
    /// Rows of each tower's uniform rectangular array.
    pub array_rows: usize,
    /// Columns of each tower's uniform rectangular array.
    pub array_cols: usize,
}

/// How fronthaul rates are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FronthaulModel {
    /// Shannon rate of the scalar SNR plus the array gain `10 log10(N_r)`.
    Scalar,
    /// The ergodic MIMO capacity over the geometric channel at the UAV's position and
    /// altitude, from a [`aru_radio::FronthaulRateMap`] precomputed once per scene.
    MimoErgodic,
}

/// `[radio]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RadioSpec {
    /// Carrier frequency, Hz.
    pub fc_hz: f64,
    /// Bandwidth, Hz.
    pub bandwidth_hz: f64,
    /// Receiver noise figure, dB.
    pub noise_figure_db: f64,
    /// LoS probability formula, or geometric LoS from the scene file.
    pub los_model: LosChoice,
    /// Environment of the access links.
    pub access_environment: EnvironmentName,
    /// Environment of the fronthaul link.
    pub fronthaul_environment: EnvironmentName,
    /// Optional per-sub-region access environments, row-major.
    pub environment_map: Vec<EnvironmentName>,
    /// Access interference.
    pub access_interference: AccessInterference,
    /// The objective's form.
    pub objective: ObjectiveForm,
    /// Fronthaul rate model.
    pub fronthaul_model: FronthaulModel,
    /// The `custom` environment.
    pub custom: Environment,
}

/// `[map]`: defaults of `aru map`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapSpec {
    /// The metric drawn.
    pub metric: Metric,
    /// Grid spacing, m.
    pub resolution_m: f64,
}

/// Which scenario `aru train` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScenarioKind {
    /// Scenario 1, the gridworld (docs/model.md §6).
    Grid,
    /// Scenario 2, the up/down MDP (docs/model.md §7).
    Updown,
}

impl ScenarioKind {
    /// The name, as typed.
    pub fn name(self) -> &'static str {
        match self {
            Self::Grid => "grid",
            Self::Updown => "updown",
        }
    }
}

/// A method: a tabular learner, or dynamic programming on the known model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MethodKind {
    /// Q-learning.
    QLearning,
    /// SARSA.
    Sarsa,
    /// Expected SARSA.
    ExpectedSarsa,
    /// Double Q-learning.
    DoubleQ,
    /// Value iteration on the scenario's known model, the greedy policy then flown.
    Mdp,
}

impl MethodKind {
    /// The name, as typed.
    pub fn name(self) -> &'static str {
        match self {
            Self::QLearning => "q-learning",
            Self::Sarsa => "sarsa",
            Self::ExpectedSarsa => "expected-sarsa",
            Self::DoubleQ => "double-q",
            Self::Mdp => "mdp",
        }
    }

    /// The tabular learning algorithm, `None` for `mdp`.
    pub fn algorithm(self) -> Option<Algorithm> {
        match self {
            Self::QLearning => Some(Algorithm::QLearning),
            Self::Sarsa => Some(Algorithm::Sarsa),
            Self::ExpectedSarsa => Some(Algorithm::ExpectedSarsa),
            Self::DoubleQ => Some(Algorithm::DoubleQ),
            Self::Mdp => None,
        }
    }
}

/// `[rl]`: the learning run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RlSpec {
    /// Scenario of `aru train`.
    pub scenario: ScenarioKind,
    /// Method of `aru train`.
    pub algo: MethodKind,
    /// Episodes per run.
    pub episodes: usize,
    /// Initial learning rate.
    pub alpha: f64,
    /// Its schedule.
    pub alpha_schedule: ScheduleKind,
    /// Its final value (linear, exponential).
    pub alpha_final: f64,
    /// Initial exploration rate.
    pub epsilon: f64,
    /// Its schedule.
    pub epsilon_schedule: ScheduleKind,
    /// Its final value.
    pub epsilon_final: f64,
    /// Episodes of a linear decay; 0 means all episodes.
    pub decay_episodes: usize,
    /// Factor per episode of an exponential decay.
    pub decay_rate: f64,
    /// Discount factor.
    pub gamma: f64,
    /// Initial Q value.
    pub q_init: f64,
    /// Seed of the first run.
    pub seed: u64,
    /// Independent runs.
    pub seeds: usize,
    /// Window W of the running average return.
    pub window: usize,
    /// Threshold Delta of the discount-factor selection.
    pub delta: f64,
    /// Candidates of the discount-factor selection.
    pub gamma_candidates: Vec<f64>,
    /// Greedy evaluation every this many episodes (0: never).
    pub eval_every: usize,
    /// Flights per greedy evaluation.
    pub eval_episodes: usize,
}

/// `[grid]`: scenario 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSection {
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
    /// Step limit; 0 means `4 N^2`.
    pub max_steps: usize,
    /// Altitude levels, m (empty: 2-D at `uav.altitude_m`).
    pub altitude_levels_m: Vec<f64>,
    /// Midpoint-rule points per cell side.
    pub quadrature: usize,
    /// Per-step `access-pl` through a path-loss table.
    pub path_loss_table: bool,
}

/// `[updown]`: scenario 2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UpdownSection {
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
    /// Altitude levels of the altitude axis, m.
    pub altitude_levels_m: Vec<f64>,
}

/// `[reproduce]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReproduceSpec {
    /// Episodes per run.
    pub episodes: usize,
    /// Seeds per method.
    pub seeds: usize,
    /// Grid sizes of the grid-size study.
    pub grid_sizes: Vec<usize>,
    /// Episodes with `--quick`.
    pub quick_episodes: usize,
    /// Seeds with `--quick`.
    pub quick_seeds: usize,
    /// Grid sizes with `--quick`.
    pub quick_grid_sizes: Vec<usize>,
    /// Grid sizes of the size study with Table I's settings.
    pub table_i_grid_sizes: Vec<usize>,
    /// The same with `--quick`.
    pub quick_table_i_grid_sizes: Vec<usize>,
    /// Episodes per run with the tuned settings (configs/tuned.toml).
    pub tuned_episodes: usize,
    /// The same with `--quick`.
    pub quick_tuned_episodes: usize,
}

/// The small-scale channel of `aru link`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChannelKind {
    /// i.i.d. CN(0, 1) entries.
    Rayleigh,
    /// The geometric channel with L paths.
    Geometric,
    /// No fading (identity channel): `aru link ber` with as many antennas at every hop.
    Awgn,
}

impl ChannelKind {
    /// The name, as typed.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rayleigh => "rayleigh",
            Self::Geometric => "geometric",
            Self::Awgn => "awgn",
        }
    }
}

/// `[mimo]`: the MIMO relay link and the defaults of `aru link`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MimoSpec {
    /// Paths L of the geometric channel.
    pub paths: usize,
    /// Rician K-factor of the LoS path, dB.
    pub rician_k_db: f64,
    /// LoS probability of `aru link`'s geometric links.
    pub p_los: f64,
    /// Fronthaul large-scale gain per draw.
    pub large_scale: LargeScale,
    /// Receiver nonlinearity at the UAV.
    pub nonlinearity: Nonlinearity,
    /// Rapp smoothness p.
    pub rapp_smoothness: f64,
    /// Input back-offs of the Rapp amplifier over the mean input power swept by `aru link
    /// ber`, dB.
    pub input_backoff_db: Vec<f64>,
    /// Nonlinearity coefficients swept by `aru link ber`.
    pub beta: Vec<f64>,
    /// Channel of `aru link`.
    pub channel: ChannelKind,
    /// Modulation of `aru link ber`.
    pub modulation: Modulation,
    /// Receivers scored by `aru link ber`.
    pub receivers: Vec<ReceiverKind>,
    /// SNRs swept, dB.
    pub snr_db: Vec<f64>,
    /// Data symbol vectors per point.
    pub symbols: usize,
    /// Block-fading frames per point.
    pub frames: usize,
    /// Pilot symbol vectors per frame.
    pub pilots: usize,
    /// Whether the UAV receiver adds noise.
    pub uav_noise: bool,
    /// CU SNR minus UAV SNR, dB.
    pub cu_snr_offset_db: f64,
    /// Channel draws of `aru link capacity`.
    pub trials: usize,
    /// Outage probability of `aru link capacity`.
    pub outage: f64,
    /// Channel draws per node of the fronthaul rate map.
    pub fronthaul_trials: usize,
    /// Largest horizontal spacing of the fronthaul rate map's nodes, m.
    pub fronthaul_spacing_m: f64,
    /// Altitude levels of the fronthaul rate map, m; empty: every altitude the configuration
    /// flies (see [`crate::scene::fronthaul_levels_m`]).
    pub fronthaul_altitudes_m: Vec<f64>,
    /// MLP hidden layer widths.
    pub mlp_hidden: Vec<usize>,
    /// MLP passes over the pilots.
    pub mlp_epochs: usize,
    /// MLP minibatch size.
    pub mlp_batch: usize,
    /// Adam learning rate.
    pub mlp_learning_rate: f64,
    /// Seed of `aru link` and of the fronthaul rate map.
    pub seed: u64,
}
