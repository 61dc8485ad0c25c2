//! A layout with its radio parameters: the link metrics at any UAV position (docs/model.md §3-4).
//!
//! * access: the served cluster is the one of the sub-region under the UAV; its SINR counts
//!   every other cluster as interference (they transmit at the same time, paper §IV);
//! * fronthaul: the UAV associates with the tower of lowest path loss (exactly one,
//!   `V_j in {0, 1}`); the scalar model adds the tower array's `10 log10(N_r)` gain; with a
//!   [`FronthaulRateMap`] (a rate on a grid of positions times altitude levels: aru-mimo's
//!   ergodic MIMO rate, which aru-experiment computes) the rate follows the UAV's position and
//!   altitude instead;
//! * the objective of the paper's eq. 7, read as a well-posed problem: `R_access + R_fronthaul`,
//!   feasible only where `R_fronthaul >= R_access`.

use crate::layout::{Layout, LayoutSpec};
use aru_params::{Checks, FieldError, Section};
use aru_radio::{
    A2gModel, Environment, EnvironmentName, FronthaulRateMap, LosModel, linear_to_db,
    shannon_rate_bps_hz, shannon_rate_of_db, thermal_noise_dbm,
};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// A per-position link metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Metric {
    /// Access path loss to the served cluster, dB.
    AccessPl,
    /// Fronthaul path loss to the associated tower, dB.
    FronthaulPl,
    /// Access SINR at the UAV, dB.
    Sinr,
    /// Fronthaul rate to the associated tower, bit/s/Hz: the scalar Shannon rate, or the
    /// ergodic MIMO rate of the scene's [`FronthaulRateMap`] at the UAV's position.
    FronthaulRate,
    /// End-to-end rate `min(access, fronthaul)`, bit/s/Hz.
    E2eRate,
    /// The problem's objective `R_access + R_fronthaul` where feasible (NaN where not), bit/s/Hz.
    Objective,
}

impl Metric {
    /// The metric's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::AccessPl => "access-pl",
            Self::FronthaulPl => "fronthaul-pl",
            Self::Sinr => "sinr",
            Self::FronthaulRate => "fronthaul-rate",
            Self::E2eRate => "e2e-rate",
            Self::Objective => "objective",
        }
    }

    /// Unit label for plots.
    pub fn unit(self) -> &'static str {
        match self {
            Self::AccessPl | Self::FronthaulPl => "dB",
            Self::Sinr => "dB",
            Self::FronthaulRate | Self::E2eRate | Self::Objective => "bit/s/Hz",
        }
    }

    /// Whether larger values are better for the UAV (rates, SINR) or worse (path loss).
    pub fn higher_is_better(self) -> bool {
        !matches!(self, Self::AccessPl | Self::FronthaulPl)
    }
}

/// Whether the other clusters interfere with the served one (docs/model.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AccessInterference {
    /// Every cluster transmits at once (paper §IV): the others are interference.
    CoChannel,
    /// Clusters take turns (TDMA): the access link is limited by noise alone.
    Orthogonal,
}

/// The problem's objective at a position (docs/model.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObjectiveForm {
    /// The end-to-end rate of a decode-and-forward relay, `min(access, fronthaul)`.
    Min,
    /// The paper's printed sum `R_access + R_fronthaul`, feasible only where
    /// `R_fronthaul >= R_access` (NaN elsewhere).
    PaperSum,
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

/// How fronthaul rates are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FronthaulModel {
    /// Shannon rate of the scalar SNR plus the array gain `10 log10(N_r)`.
    Scalar,
    /// The ergodic MIMO capacity over the geometric channel at the UAV's position and
    /// altitude, from a [`FronthaulRateMap`] precomputed once per scene.
    MimoErgodic,
}

/// `[radio]`: carrier, bandwidth, noise, the LoS model, the environments of the links, the
/// access interference, the objective's form and the fronthaul model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RadioParams {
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
    /// Optional per-sub-region access environments, row-major (as many as the area has
    /// sub-regions: a rule with `[area]`).
    pub environment_map: Vec<EnvironmentName>,
    /// Access interference.
    pub access_interference: AccessInterference,
    /// The objective's form.
    pub objective: ObjectiveForm,
    /// Fronthaul rate model.
    pub fronthaul_model: FronthaulModel,
    /// The `custom` environment (`[radio.custom]`).
    pub custom: Environment,
}

impl Section for RadioParams {
    type Checked = ();
    fn check(&self) -> Result<(), Vec<FieldError>> {
        let mut c = Checks::new();
        c.range("fc_hz", self.fc_hz, 1.0e6, 1.0e12, " Hz");
        c.range("bandwidth_hz", self.bandwidth_hz, 1.0, 1.0e11, " Hz");
        c.range("noise_figure_db", self.noise_figure_db, 0.0, 50.0, " dB");
        let e = &self.custom;
        c.range("custom.a", e.a, 0.0, 1000.0, "");
        c.range("custom.b", e.b, 0.0, 100.0, " per degree");
        c.range("custom.eta_los_db", e.eta_los_db, 0.0, 200.0, " dB");
        c.range("custom.eta_nlos_db", e.eta_nlos_db, 0.0, 200.0, " dB");
        if self.los_model == LosChoice::Geometric
            && self.fronthaul_model == FronthaulModel::MimoErgodic
        {
            c.push_hint(
                "los_model",
                "\"geometric\" is not supported with radio.fronthaul_model = \"mimo-ergodic\" (its rate map draws the LoS from the probability)".into(),
                "use radio.fronthaul_model = \"scalar\"",
            );
        }
        c.finish(|| ())
    }
}

impl RadioParams {
    /// The A2G model of an environment name at this carrier with this LoS formula.
    pub fn model(&self, name: EnvironmentName) -> A2gModel {
        A2gModel::new(
            name.environment(self.custom),
            self.fc_hz,
            self.los_model.probabilistic(),
        )
    }
}

/// Radio parameters of a scene. Checked by the caller.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneSpec {
    /// Where clusters and towers are.
    pub layout: LayoutSpec,
    /// Access-link model (node -> UAV), used for every sub-region unless
    /// `access_by_subregion` is non-empty.
    pub access: A2gModel,
    /// Optional per-sub-region access models, row-major (one per sub-region).
    pub access_by_subregion: Vec<A2gModel>,
    /// Fronthaul model (UAV -> tower).
    pub fronthaul: A2gModel,
    /// Bandwidth, Hz.
    pub bandwidth_hz: f64,
    /// Receiver noise figure, dB.
    pub noise_figure_db: f64,
    /// Transmit power of each cluster, dBm.
    pub node_tx_power_dbm: f64,
    /// Fronthaul transmit power of the UAV, dBm.
    pub uav_tx_power_dbm: f64,
    /// Receive antennas of each tower's array (scalar array gain `10 log10(N_r)`).
    pub tower_antennas: usize,
    /// Whether the other clusters interfere.
    pub access_interference: AccessInterference,
    /// The objective's form.
    pub objective: ObjectiveForm,
}

/// Every link quantity at one UAV position.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinkMetrics {
    /// Served sub-region (row-major index).
    pub subregion: usize,
    /// Associated tower index.
    pub tower: usize,
    /// Access path loss to the served cluster, dB.
    pub access_pl_db: f64,
    /// Access SINR, dB.
    pub sinr_db: f64,
    /// Access rate, bit/s/Hz.
    pub access_rate_bps_hz: f64,
    /// Fronthaul path loss, dB.
    pub fronthaul_pl_db: f64,
    /// Fronthaul SNR including array gain, dB.
    pub fronthaul_snr_db: f64,
    /// Fronthaul rate, bit/s/Hz.
    pub fronthaul_rate_bps_hz: f64,
    /// `min(access, fronthaul)` rate, bit/s/Hz.
    pub e2e_rate_bps_hz: f64,
    /// `fronthaul rate >= access rate`.
    pub feasible: bool,
    /// The objective: the end-to-end rate, or (`paper-sum`) `R_access + R_fronthaul` where
    /// feasible and NaN where not, bit/s/Hz.
    pub objective_bps_hz: f64,
}

/// A layout with its radio: evaluates link metrics at UAV positions. Allocation-free per call.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The layout.
    pub layout: Layout,
    access: Vec<A2gModel>,
    fronthaul: A2gModel,
    noise_mw: f64,
    uav_tx_power_dbm: f64,
    noise_dbm: f64,
    noise_figure_db: f64,
    array_gain_db: f64,
    /// The ergodic MIMO fronthaul rate over positions and altitude levels, when set; shared
    /// by the clones of a scene (every world built from it).
    fronthaul_map: Option<Arc<FronthaulRateMap>>,
    interference: AccessInterference,
    objective: ObjectiveForm,
    /// Each cluster's transmit power, dBm.
    tx_dbm: Vec<f64>,
    /// The scene file's geometry (no-fly zones, buildings, area), shared by the clones.
    city: Option<Arc<aru_scene::Scene>>,
    /// LoS per link from the city's buildings instead of the LoS probability.
    geometric_los: bool,
}

impl Scene {
    /// Builds the layout (cluster offsets drawn from `rng`) and the per-sub-region access
    /// models.
    pub fn new<R: Rng + ?Sized>(spec: &SceneSpec, rng: &mut R) -> Self {
        let layout = Layout::generate(&spec.layout, rng);
        let access = if spec.access_by_subregion.len() == layout.subregions() {
            spec.access_by_subregion.clone()
        } else {
            vec![spec.access; layout.subregions()]
        };
        let noise_dbm = thermal_noise_dbm(spec.bandwidth_hz, spec.noise_figure_db);
        Self {
            access,
            fronthaul: spec.fronthaul,
            noise_mw: 10f64.powf(noise_dbm / 10.0),
            uav_tx_power_dbm: spec.uav_tx_power_dbm,
            noise_dbm,
            noise_figure_db: spec.noise_figure_db,
            array_gain_db: linear_to_db(spec.tower_antennas.max(1) as f64),
            fronthaul_map: None,
            interference: spec.access_interference,
            objective: spec.objective,
            tx_dbm: vec![spec.node_tx_power_dbm; layout.clusters_m.len()],
            city: None,
            geometric_los: false,
            layout,
        }
    }

    /// Replaces the generated clusters (and their transmit powers, one per cluster) and the
    /// towers by hand-placed ones where given (see [`Layout::place`]).
    pub fn place(
        &mut self,
        clusters_m: Vec<[f64; 3]>,
        tx_power_dbm: Vec<f64>,
        towers_m: Vec<[f64; 3]>,
    ) {
        if !clusters_m.is_empty() {
            assert_eq!(
                clusters_m.len(),
                tx_power_dbm.len(),
                "one power per cluster"
            );
            self.tx_dbm = tx_power_dbm;
        }
        self.layout.place(clusters_m, towers_m);
    }

    /// Attaches a scene file's geometry; with `geometric_los`, every link's LoS state comes
    /// from its buildings ([`aru_scene::Scene::line_of_sight`]): `P_LoS` is 1 or 0 in the same
    /// mean path loss formula.
    pub fn set_city(&mut self, city: Arc<aru_scene::Scene>, geometric_los: bool) {
        self.city = Some(city);
        self.geometric_los = geometric_los;
    }

    /// The scene file's geometry, if any.
    pub fn city(&self) -> Option<&aru_scene::Scene> {
        self.city.as_deref()
    }

    /// Whether links take their LoS state from the city's buildings.
    pub fn geometric_los(&self) -> bool {
        self.geometric_los && self.city.is_some()
    }

    /// Each cluster's transmit power, dBm.
    pub fn cluster_tx_power_dbm(&self) -> &[f64] {
        &self.tx_dbm
    }

    /// The path loss of one link under `model`: geometric LoS from the city, or the model's
    /// LoS probability.
    #[inline]
    pub fn link_pl_db(&self, model: &A2gModel, air: [f64; 3], ground: [f64; 3]) -> f64 {
        match &self.city {
            Some(city) if self.geometric_los => {
                model.path_loss_given_los_db(air, ground, city.line_of_sight(air, ground))
            }
            _ => model.path_loss_db(air, ground),
        }
    }

    /// Replaces the scalar fronthaul rate by `map`: the rate at a UAV position `[x, y, h]` is
    /// then `map.rate_bps_hz([x, y, h])` (trilinear between its nodes, clamped outside its
    /// box; allocation-free). The map should cover the area and every altitude flown, and
    /// associate each node with the tower of lowest mean path loss under this scene's
    /// fronthaul model, as [`Scene::fronthaul`] does; the caller builds it so.
    pub fn set_fronthaul_map(&mut self, map: Arc<FronthaulRateMap>) {
        self.fronthaul_map = Some(map);
    }

    /// The fronthaul rate map, if one replaces the scalar fronthaul rate.
    pub fn fronthaul_map(&self) -> Option<&FronthaulRateMap> {
        self.fronthaul_map.as_deref()
    }

    /// The UAV's fronthaul transmit power, dBm.
    pub fn uav_tx_power_dbm(&self) -> f64 {
        self.uav_tx_power_dbm
    }

    /// Thermal noise power, dBm.
    pub fn noise_dbm(&self) -> f64 {
        self.noise_dbm
    }

    /// The receiver's noise figure, dB.
    pub fn noise_figure_db(&self) -> f64 {
        self.noise_figure_db
    }

    /// The access model of sub-region `i`.
    pub fn access_model(&self, i: usize) -> &A2gModel {
        &self.access[i]
    }

    /// The fronthaul model.
    pub fn fronthaul_model(&self) -> &A2gModel {
        &self.fronthaul
    }

    /// Access path loss from the cluster of the sub-region under the UAV, dB.
    #[inline]
    pub fn access_pl_db(&self, uav: [f64; 3]) -> f64 {
        let s = self.layout.subregion_at(uav[0], uav[1]);
        self.link_pl_db(&self.access[s], uav, self.layout.served_cluster_m(s))
    }

    /// Access SINR at the UAV in dB, with every other cluster as interference.
    #[inline]
    pub fn sinr_db(&self, uav: [f64; 3]) -> f64 {
        linear_to_db(self.sinr_linear(uav))
    }

    #[inline]
    fn sinr_linear(&self, uav: [f64; 3]) -> f64 {
        let s = self.layout.subregion_at(uav[0], uav[1]);
        let served = self.layout.serving[s];
        if self.interference == AccessInterference::Orthogonal {
            let p = 10f64.powf((self.tx_dbm[served] - self.access_pl_db(uav)) / 10.0);
            return p / self.noise_mw;
        }
        let mut signal = 0.0;
        let mut interference = 0.0;
        for (i, c) in self.layout.clusters_m.iter().enumerate() {
            let m = &self.access[self.layout.cluster_subregion[i]];
            let p = 10f64.powf((self.tx_dbm[i] - self.link_pl_db(m, uav, *c)) / 10.0);
            if i == served {
                signal = p;
            } else {
                interference += p;
            }
        }
        signal / (self.noise_mw + interference)
    }

    /// The associated tower (lowest path loss) and that path loss in dB.
    #[inline]
    pub fn fronthaul(&self, uav: [f64; 3]) -> (usize, f64) {
        let mut best = (0, f64::INFINITY);
        for (j, t) in self.layout.towers_m.iter().enumerate() {
            let pl = self.link_pl_db(&self.fronthaul, uav, *t);
            if pl < best.1 {
                best = (j, pl);
            }
        }
        best
    }

    /// The scalar fronthaul SNR (with the array gain) for the path loss `pl_db`, and the
    /// fronthaul rate at `uav`: the map's where there is one, else the SNR's Shannon rate.
    #[inline]
    fn fronthaul_rate(&self, uav: [f64; 3], pl_db: f64) -> (f64, f64) {
        let snr_db = self.uav_tx_power_dbm - pl_db - self.noise_dbm + self.array_gain_db;
        let rate = match &self.fronthaul_map {
            Some(m) => m.rate_bps_hz(uav),
            None => shannon_rate_bps_hz(10f64.powf(snr_db / 10.0)),
        };
        (snr_db, rate)
    }

    /// Whether every access link is orthogonal (its SNR depends on its own path loss alone).
    pub(crate) fn orthogonal_access(&self) -> bool {
        self.interference == AccessInterference::Orthogonal
    }

    /// The end-to-end rate `min(access, fronthaul)` at `uav` with orthogonal access, given the
    /// access path loss from the cluster serving sub-region `subregion` and the fronthaul path
    /// loss (ignored where a rate map gives the fronthaul rate). As `log2(1 + x)` is
    /// increasing, the minimum of the two rates is the rate of the smaller SNR, taken from the
    /// shared [`aru_radio::RateTable`]: no transcendental call. Equal to
    /// `metrics(uav).e2e_rate_bps_hz` for the same path losses within
    /// [`aru_radio::RateTable::MAX_ERROR_BPS_HZ`].
    #[inline]
    pub(crate) fn e2e_rate_given_pl(
        &self,
        uav: [f64; 3],
        subregion: usize,
        access_pl_db: f64,
        fronthaul_pl_db: f64,
    ) -> f64 {
        let access_snr_db =
            self.tx_dbm[self.layout.serving[subregion]] - access_pl_db - self.noise_dbm;
        match &self.fronthaul_map {
            Some(m) => shannon_rate_of_db(access_snr_db).min(m.rate_bps_hz(uav)),
            None => {
                let fronthaul_snr_db =
                    self.uav_tx_power_dbm - fronthaul_pl_db - self.noise_dbm + self.array_gain_db;
                shannon_rate_of_db(access_snr_db.min(fronthaul_snr_db))
            }
        }
    }

    /// The fronthaul rate at `uav = [x_m, y_m, h_m]`, bit/s/Hz (see [`Metric::FronthaulRate`]).
    #[inline]
    pub fn fronthaul_rate_bps_hz(&self, uav: [f64; 3]) -> f64 {
        match &self.fronthaul_map {
            Some(m) => m.rate_bps_hz(uav),
            None => self.fronthaul_rate(uav, self.fronthaul(uav).1).1,
        }
    }

    /// Every link quantity at `uav = [x_m, y_m, h_m]`.
    pub fn metrics(&self, uav: [f64; 3]) -> LinkMetrics {
        let subregion = self.layout.subregion_at(uav[0], uav[1]);
        let access_pl_db = self.access_pl_db(uav);
        let sinr = self.sinr_linear(uav);
        let access_rate = shannon_rate_bps_hz(sinr);
        let (tower, fronthaul_pl_db) = self.fronthaul(uav);
        let (fronthaul_snr_db, fronthaul_rate) = self.fronthaul_rate(uav, fronthaul_pl_db);
        let feasible = fronthaul_rate >= access_rate;
        LinkMetrics {
            subregion,
            tower,
            access_pl_db,
            sinr_db: linear_to_db(sinr),
            access_rate_bps_hz: access_rate,
            fronthaul_pl_db,
            fronthaul_snr_db,
            fronthaul_rate_bps_hz: fronthaul_rate,
            e2e_rate_bps_hz: access_rate.min(fronthaul_rate),
            feasible,
            objective_bps_hz: match self.objective {
                ObjectiveForm::Min => access_rate.min(fronthaul_rate),
                ObjectiveForm::PaperSum if feasible => access_rate + fronthaul_rate,
                ObjectiveForm::PaperSum => f64::NAN,
            },
        }
    }

    /// One metric at `uav`, computing only what it needs.
    #[inline]
    pub fn metric(&self, metric: Metric, uav: [f64; 3]) -> f64 {
        match metric {
            Metric::AccessPl => self.access_pl_db(uav),
            Metric::FronthaulPl => self.fronthaul(uav).1,
            Metric::Sinr => self.sinr_db(uav),
            Metric::FronthaulRate => self.fronthaul_rate_bps_hz(uav),
            Metric::E2eRate => self.metrics(uav).e2e_rate_bps_hz,
            Metric::Objective => self.metrics(uav).objective_bps_hz,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use aru_radio::{Environment, LosModel};
    use rand::SeedableRng;

    fn rng() -> rand_xoshiro::Xoshiro256PlusPlus {
        rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1)
    }

    pub(crate) fn spec() -> SceneSpec {
        SceneSpec {
            layout: LayoutSpec {
                x_m: 400.0,
                y_m: 400.0,
                subregion_x_m: 80.0,
                subregion_y_m: 80.0,
                cluster_offset_m: 0.0,
                node_height_m: 1.5,
                towers_xy_m: vec![[0.0, 400.0]],
                tower_height_m: 25.0,
            },
            access: A2gModel::new(Environment::TABLE_I, 6e9, LosModel::Corrected),
            access_by_subregion: vec![],
            fronthaul: A2gModel::new(Environment::TABLE_I, 6e9, LosModel::Corrected),
            bandwidth_hz: 10e6,
            noise_figure_db: 7.0,
            node_tx_power_dbm: 20.0,
            uav_tx_power_dbm: 30.0,
            tower_antennas: 100,
            access_interference: AccessInterference::CoChannel,
            objective: ObjectiveForm::Min,
        }
    }

    #[test]
    fn access_pl_overhead_is_free_space_plus_los_excess() {
        let s = Scene::new(&spec(), &mut rng());
        // Directly over cluster 12 (centre 200, 200, offsets 0): theta = 90 deg.
        let pl = s.access_pl_db([200.0, 200.0, 151.5]);
        let p = 1.0 / (1.0 + 9.6 * (-0.15f64 * (90.0 - 9.6)).exp());
        let want = aru_radio::propagation::fspl_db(150.0, 6e9) + p * 1.0 + (1.0 - p) * 20.0;
        assert!((pl - want).abs() < 1e-9, "{pl} {want}");
    }

    #[test]
    fn sinr_counts_the_other_24_clusters() {
        let s = Scene::new(&spec(), &mut rng());
        let uav = [200.0, 200.0, 150.0];
        let m = A2gModel::new(Environment::TABLE_I, 6e9, LosModel::Corrected);
        let mut sig = 0.0;
        let mut int = 0.0;
        for (i, c) in s.layout.clusters_m.iter().enumerate() {
            let p = 10f64.powf((20.0 - m.path_loss_db(uav, *c)) / 10.0);
            if i == 12 { sig = p } else { int += p }
        }
        let noise = 10f64.powf(-97.0 / 10.0);
        let want = 10.0 * (sig / (noise + int)).log10();
        assert!((s.sinr_db(uav) - want).abs() < 1e-9);
        // Interference-limited: far below the SNR.
        assert!(s.sinr_db(uav) < 10.0 * (sig / noise).log10() - 10.0);
    }

    #[test]
    fn fronthaul_picks_the_nearest_tower_and_adds_array_gain() {
        let mut sp = spec();
        sp.layout.towers_xy_m = vec![[0.0, 400.0], [400.0, 0.0]];
        let s = Scene::new(&sp, &mut rng());
        assert_eq!(s.metrics([350.0, 50.0, 150.0]).tower, 1);
        assert_eq!(s.metrics([50.0, 350.0, 150.0]).tower, 0);
        let m = s.metrics([50.0, 350.0, 150.0]);
        let want = 30.0 - m.fronthaul_pl_db - -97.0 + 20.0;
        assert!((m.fronthaul_snr_db - want).abs() < 1e-9);
        assert!((m.fronthaul_rate_bps_hz - (1.0 + 10f64.powf(want / 10.0)).log2()).abs() < 1e-9);
    }

    #[test]
    fn objective_is_nan_when_infeasible() {
        let mut sp = spec();
        sp.objective = ObjectiveForm::PaperSum;
        sp.uav_tx_power_dbm = -50.0; // a fronthaul far weaker than access
        sp.tower_antennas = 1;
        let s = Scene::new(&sp, &mut rng());
        let m = s.metrics([380.0, 20.0, 150.0]);
        assert!(!m.feasible && m.objective_bps_hz.is_nan(), "{m:?}");
        let mut sum = spec();
        sum.objective = ObjectiveForm::PaperSum;
        let s = Scene::new(&sum, &mut rng());
        let m = s.metrics([380.0, 20.0, 150.0]);
        assert!(m.feasible);
        assert!(
            (m.objective_bps_hz - m.access_rate_bps_hz - m.fronthaul_rate_bps_hz).abs() < 1e-12
        );
        assert_eq!(
            m.e2e_rate_bps_hz,
            m.access_rate_bps_hz.min(m.fronthaul_rate_bps_hz)
        );
        // The default objective is the end-to-end rate of the relay, never NaN.
        let s = Scene::new(&spec(), &mut rng());
        let m = s.metrics([380.0, 20.0, 150.0]);
        assert_eq!(m.objective_bps_hz, m.e2e_rate_bps_hz);
        let mut weak = spec();
        weak.uav_tx_power_dbm = -50.0;
        weak.tower_antennas = 1;
        let m = Scene::new(&weak, &mut rng()).metrics([380.0, 20.0, 150.0]);
        assert_eq!(m.objective_bps_hz, m.fronthaul_rate_bps_hz);
    }

    #[test]
    fn orthogonal_access_is_limited_by_noise_alone() {
        let mut sp = spec();
        sp.access_interference = AccessInterference::Orthogonal;
        let s = Scene::new(&sp, &mut rng());
        let uav = [200.0, 200.0, 150.0];
        let snr = 20.0 - s.access_pl_db(uav) - s.noise_dbm();
        assert!((s.sinr_db(uav) - snr).abs() < 1e-9);
        let co = Scene::new(&spec(), &mut rng());
        assert!(
            co.sinr_db(uav) < s.sinr_db(uav) - 10.0,
            "the others interfere"
        );
    }

    /// A small map over the test scene: 5 x 5 nodes (100 m) at the given levels, each node's
    /// rate a smooth function of its position that differs from the scalar rate (the map's
    /// Monte Carlo build is aru-mimo's, tested there and in aru-experiment).
    pub(crate) fn map_over(altitudes_m: Vec<f64>) -> FronthaulRateMap {
        let grid = aru_radio::FronthaulGrid {
            x_m: [0.0, 400.0],
            y_m: [0.0, 400.0],
            nx: 5,
            ny: 5,
            altitudes_m,
        };
        let n = grid.check().unwrap();
        let rates = (0..n)
            .map(|i| {
                let [x, y, h] = grid.position_m(i);
                20.0 - 0.01 * x + 0.02 * y - 0.03 * h + 1e-5 * x * y
            })
            .collect();
        FronthaulRateMap::from_nodes(grid, rates, vec![0.1; n], vec![0; n], 200).unwrap()
    }

    #[test]
    fn fronthaul_rate_is_the_scalar_shannon_rate_or_the_map() {
        let mut s = Scene::new(&spec(), &mut rng());
        let p = [130.0, 270.0, 150.0];
        // Scalar: log2(1 + SNR) of the metrics' SNR, the same through every accessor.
        let m = s.metrics(p);
        let want = (1.0 + 10f64.powf(m.fronthaul_snr_db / 10.0)).log2();
        assert!((s.fronthaul_rate_bps_hz(p) - want).abs() < 1e-12);
        assert_eq!(s.metric(Metric::FronthaulRate, p), m.fronthaul_rate_bps_hz);
        // With a map: the map's value at the UAV's position, everywhere the rate enters.
        let map = Arc::new(map_over(vec![100.0, 200.0]));
        s.set_fronthaul_map(map.clone());
        assert!(s.fronthaul_map().is_some());
        for p in [
            [130.0, 270.0, 150.0],
            [10.0, 390.0, 100.0],
            [399.0, 3.0, 200.0],
        ] {
            let r = map.rate_bps_hz(p);
            let m = s.metrics(p);
            assert_eq!(s.metric(Metric::FronthaulRate, p), r);
            assert_eq!(m.fronthaul_rate_bps_hz, r);
            assert_eq!(m.e2e_rate_bps_hz, m.access_rate_bps_hz.min(r));
            assert_eq!(s.metric(Metric::E2eRate, p), m.e2e_rate_bps_hz);
            // The default objective is the end-to-end rate, so it follows the map too.
            assert_eq!(m.objective_bps_hz, m.e2e_rate_bps_hz);
        }
        // It follows the UAV inside one sub-region (x, y in [80, 160)) and in altitude, where
        // a rate per sub-region could not.
        let a = s.fronthaul_rate_bps_hz([90.0, 250.0, 150.0]);
        let b = s.fronthaul_rate_bps_hz([150.0, 310.0, 150.0]);
        let c = s.fronthaul_rate_bps_hz([90.0, 250.0, 100.0]);
        assert_eq!(
            s.layout.subregion_at(90.0, 250.0),
            s.layout.subregion_at(150.0, 310.0)
        );
        assert!(a != b && a != c, "{a} {b} {c}");
        // Clones share the map.
        let t = s.clone();
        assert!(std::ptr::eq(
            t.fronthaul_map().unwrap(),
            s.fronthaul_map().unwrap()
        ));
    }

    #[test]
    fn metric_names_round_trip() {
        use Metric::*;
        for m in [
            AccessPl,
            FronthaulPl,
            Sinr,
            FronthaulRate,
            E2eRate,
            Objective,
        ] {
            assert_eq!(serde_json::to_value(m).unwrap(), m.name());
            assert_eq!(
                serde_json::from_value::<Metric>(m.name().into()).unwrap(),
                m
            );
        }
        assert!(serde_json::from_value::<Metric>("pl".into()).is_err());
    }
}
