//! Air-to-ground propagation (docs/model.md §2; paper eq. 3-5; Al-Hourani et al. 2014).
//!
//! `PL(dB) = FSPL(d) + P_LoS * eta_LoS + (1 - P_LoS) * eta_NLoS`, with the elevation angle in
//! degrees and `P_LoS = 1 / (1 + a exp(-b (theta - a)))`. The paper prints
//! `1 / (1 + a exp(-b theta - a))`; that typo is kept as [`LosModel::PaperLiteral`].

use serde::{Deserialize, Serialize};

/// Speed of light in vacuum, m/s.
pub const SPEED_OF_LIGHT_MPS: f64 = 299_792_458.0;

/// Free-space path loss `20 log10(4 pi f d / c)` in dB for a 3-D distance in metres.
#[inline]
pub fn fspl_db(distance_m: f64, fc_hz: f64) -> f64 {
    20.0 * (4.0 * std::f64::consts::PI * fc_hz * distance_m / SPEED_OF_LIGHT_MPS).log10()
}

/// Elevation angle in degrees seen from the ground end: `(180/pi) atan(h / l)`.
/// Straight overhead (`l = 0`) it is 90 degrees; a negative height difference gives a
/// negative angle.
#[inline]
pub fn elevation_deg(height_diff_m: f64, horizontal_m: f64) -> f64 {
    height_diff_m.atan2(horizontal_m).to_degrees()
}

/// Which LoS-probability formula to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LosModel {
    /// Al-Hourani's sigmoid `1 / (1 + a exp(-b (theta - a)))` (the default).
    #[default]
    Corrected,
    /// The paper's printed form `1 / (1 + a exp(-b theta - a))`: nearly 1 everywhere.
    PaperLiteral,
}

/// Environment parameters of the A2G model: the sigmoid's `a`, `b` and the excess losses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// Sigmoid parameter `a` (paper: mu).
    pub a: f64,
    /// Sigmoid parameter `b` in 1/degree (paper: psi).
    pub b: f64,
    /// Mean excess loss in line of sight, dB.
    pub eta_los_db: f64,
    /// Mean excess loss without line of sight, dB.
    pub eta_nlos_db: f64,
}

impl Environment {
    /// Table I of the paper: a = 9.6, b = 0.15, eta = 1 / 20 dB.
    pub const TABLE_I: Self = Self::new(9.6, 0.15, 1.0, 20.0);
    /// Al-Hourani suburban.
    pub const SUBURBAN: Self = Self::new(4.88, 0.43, 0.1, 21.0);
    /// Al-Hourani urban.
    pub const URBAN: Self = Self::new(9.61, 0.16, 1.0, 20.0);
    /// Al-Hourani dense urban.
    pub const DENSE_URBAN: Self = Self::new(12.08, 0.11, 1.6, 23.0);
    /// Al-Hourani high-rise urban.
    pub const HIGHRISE_URBAN: Self = Self::new(27.23, 0.08, 2.3, 34.0);

    /// Names accepted by [`Environment::preset`].
    pub const PRESET_NAMES: [&'static str; 5] = [
        "table-i",
        "suburban",
        "urban",
        "dense-urban",
        "highrise-urban",
    ];

    /// A custom environment.
    pub const fn new(a: f64, b: f64, eta_los_db: f64, eta_nlos_db: f64) -> Self {
        Self {
            a,
            b,
            eta_los_db,
            eta_nlos_db,
        }
    }

    /// A named preset (`table-i`, `suburban`, `urban`, `dense-urban`, `highrise-urban`).
    pub fn preset(name: &str) -> Option<Self> {
        Some(match name {
            "table-i" => Self::TABLE_I,
            "suburban" => Self::SUBURBAN,
            "urban" => Self::URBAN,
            "dense-urban" => Self::DENSE_URBAN,
            "highrise-urban" => Self::HIGHRISE_URBAN,
            _ => return None,
        })
    }

    /// LoS probability at an elevation angle in degrees.
    #[inline]
    pub fn p_los(&self, elevation_deg: f64, model: LosModel) -> f64 {
        let e = match model {
            LosModel::Corrected => (-self.b * (elevation_deg - self.a)).exp(),
            LosModel::PaperLiteral => (-self.b * elevation_deg - self.a).exp(),
        };
        1.0 / (1.0 + self.a * e)
    }

    /// Mean excess loss in dB for a LoS probability.
    #[inline]
    pub fn excess_db(&self, p_los: f64) -> f64 {
        p_los * self.eta_los_db + (1.0 - p_los) * self.eta_nlos_db
    }
}

/// An environment by name, as typed in the configuration: one of the presets, or `custom`
/// (the caller's own [`Environment`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EnvironmentName {
    /// [`Environment::TABLE_I`].
    TableI,
    /// [`Environment::SUBURBAN`].
    Suburban,
    /// [`Environment::URBAN`].
    Urban,
    /// [`Environment::DENSE_URBAN`].
    DenseUrban,
    /// [`Environment::HIGHRISE_URBAN`].
    HighriseUrban,
    /// The caller's custom environment.
    Custom,
}

impl EnvironmentName {
    /// The environment this name stands for, `custom` standing for `custom`.
    pub fn environment(self, custom: Environment) -> Environment {
        match self {
            Self::TableI => Environment::TABLE_I,
            Self::Suburban => Environment::SUBURBAN,
            Self::Urban => Environment::URBAN,
            Self::DenseUrban => Environment::DENSE_URBAN,
            Self::HighriseUrban => Environment::HIGHRISE_URBAN,
            Self::Custom => custom,
        }
    }

    /// The name, as typed.
    pub fn name(self) -> &'static str {
        match self {
            Self::TableI => "table-i",
            Self::Suburban => "suburban",
            Self::Urban => "urban",
            Self::DenseUrban => "dense-urban",
            Self::HighriseUrban => "highrise-urban",
            Self::Custom => "custom",
        }
    }
}

impl Default for Environment {
    fn default() -> Self {
        Self::TABLE_I
    }
}

/// Every intermediate of one A2G path-loss evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PathLoss {
    /// 3-D distance, m.
    pub distance_m: f64,
    /// Horizontal distance, m.
    pub horizontal_m: f64,
    /// Elevation angle, degrees.
    pub elevation_deg: f64,
    /// LoS probability.
    pub p_los: f64,
    /// Free-space part, dB.
    pub fspl_db: f64,
    /// Mean A2G path loss, dB.
    pub path_loss_db: f64,
}

/// The A2G mean path-loss model for one link type (access or fronthaul).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct A2gModel {
    /// Environment parameters.
    pub env: Environment,
    /// Carrier frequency, Hz.
    pub fc_hz: f64,
    /// LoS-probability form.
    pub los: LosModel,
    /// `20 log10(4 pi f / c)`, precomputed.
    fspl_at_1m_db: f64,
}

impl A2gModel {
    /// A model at carrier `fc_hz` in environment `env`.
    pub fn new(env: Environment, fc_hz: f64, los: LosModel) -> Self {
        Self {
            env,
            fc_hz,
            los,
            fspl_at_1m_db: fspl_db(1.0, fc_hz),
        }
    }

    /// Full evaluation between an aerial point and a ground point, `[x_m, y_m, z_m]` each.
    pub fn evaluate(&self, air: [f64; 3], ground: [f64; 3]) -> PathLoss {
        let dx = air[0] - ground[0];
        let dy = air[1] - ground[1];
        let dh = air[2] - ground[2];
        let horizontal_m = (dx * dx + dy * dy).sqrt();
        let distance_m = (horizontal_m * horizontal_m + dh * dh).sqrt();
        let elevation_deg = elevation_deg(dh, horizontal_m);
        let p_los = self.env.p_los(elevation_deg, self.los);
        let fspl_db = fspl_db(distance_m, self.fc_hz);
        PathLoss {
            distance_m,
            horizontal_m,
            elevation_deg,
            p_los,
            fspl_db,
            path_loss_db: fspl_db + self.env.excess_db(p_los),
        }
    }

    /// Mean path loss in dB only: the hot-path form of [`A2gModel::evaluate`].
    #[inline]
    pub fn path_loss_db(&self, air: [f64; 3], ground: [f64; 3]) -> f64 {
        let dx = air[0] - ground[0];
        let dy = air[1] - ground[1];
        let dh = air[2] - ground[2];
        let l2 = dx * dx + dy * dy;
        let theta = dh.atan2(l2.sqrt()).to_degrees();
        let p = self.env.p_los(theta, self.los);
        // 20 log10(k d) = 20 log10 k + 10 log10(d^2): no square root for the distance.
        self.fspl_at_1m_db + 10.0 * (l2 + dh * dh).log10() + self.env.excess_db(p)
    }

    /// The same mean path loss with the LoS state known (a scene's geometric line of sight):
    /// `P_LoS` is 1 or 0, so the loss is the free-space loss plus `eta_LoS` or `eta_NLoS`.
    #[inline]
    pub fn path_loss_given_los_db(&self, air: [f64; 3], ground: [f64; 3], los: bool) -> f64 {
        let dx = air[0] - ground[0];
        let dy = air[1] - ground[1];
        let dh = air[2] - ground[2];
        let p = if los { 1.0 } else { 0.0 };
        self.fspl_at_1m_db + 10.0 * (dx * dx + dy * dy + dh * dh).log10() + self.env.excess_db(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn fspl_published_anchors() {
        // 1 km at 1 GHz: 92.4478 dB (Friis, c = 299 792 458 m/s).
        assert!(
            close(fspl_db(1000.0, 1e9), 92.4478, 1e-4),
            "{}",
            fspl_db(1000.0, 1e9)
        );
        // 1 m at 2.4 GHz: 40.0520 dB.
        assert!(close(fspl_db(1.0, 2.4e9), 40.0520, 1e-4));
        // 20 dB per decade of distance, 20 dB per decade of frequency.
        assert!(close(
            fspl_db(10_000.0, 1e9) - fspl_db(1000.0, 1e9),
            20.0,
            1e-12
        ));
        assert!(close(
            fspl_db(1000.0, 1e10) - fspl_db(1000.0, 1e9),
            20.0,
            1e-12
        ));
    }

    #[test]
    fn elevation_is_in_degrees() {
        assert!(close(elevation_deg(100.0, 100.0), 45.0, 1e-12));
        assert!(close(elevation_deg(150.0, 0.0), 90.0, 1e-12));
        assert!(close(elevation_deg(3f64.sqrt(), 1.0), 60.0, 1e-12));
    }

    #[test]
    fn p_los_hand_values() {
        let env = Environment::TABLE_I;
        // theta = a: exponent 0, P = 1 / (1 + a).
        assert!(close(
            env.p_los(9.6, LosModel::Corrected),
            1.0 / 10.6,
            1e-15
        ));
        // theta = 45 deg: 1 / (1 + 9.6 e^{-0.15 * 35.4}) = 0.954 706...
        let want = 1.0 / (1.0 + 9.6 * (-0.15f64 * 35.4).exp());
        assert!(close(env.p_los(45.0, LosModel::Corrected), want, 1e-15));
        assert!(close(want, 0.954_706, 1e-6), "{want}");
        // Paper-literal at theta = 0: 1 / (1 + 9.6 e^{-9.6}) = 0.999 35...
        let lit = env.p_los(0.0, LosModel::PaperLiteral);
        assert!(close(lit, 1.0 / (1.0 + 9.6 * (-9.6f64).exp()), 1e-15));
        assert!(lit > 0.999, "the literal form is near 1 everywhere: {lit}");
    }

    #[test]
    fn a2g_hand_computed() {
        // UAV at (0, 0, 150), ground at (150, 0, 0): d = 150 sqrt 2, theta = 45 deg, 6 GHz.
        let m = A2gModel::new(Environment::TABLE_I, 6e9, LosModel::Corrected);
        let pl = m.evaluate([0.0, 0.0, 150.0], [150.0, 0.0, 0.0]);
        let d = 150.0 * 2f64.sqrt();
        let fspl = 20.0 * (4.0 * std::f64::consts::PI * 6e9 * d / 299_792_458.0).log10();
        assert!(close(pl.distance_m, d, 1e-12));
        assert!(close(pl.elevation_deg, 45.0, 1e-12));
        assert!(close(pl.fspl_db, fspl, 1e-12));
        // FSPL = 94.5429 dB; excess = 0.954706 * 1 + 0.045294 * 20 = 1.860 58 dB.
        assert!(close(pl.fspl_db, 94.5429, 1e-4), "{}", pl.fspl_db);
        assert!(
            close(pl.path_loss_db, 94.5429 + 1.86058, 2e-4),
            "{}",
            pl.path_loss_db
        );
        assert!(close(
            m.path_loss_db([0.0, 0.0, 150.0], [150.0, 0.0, 0.0]),
            pl.path_loss_db,
            1e-10
        ));
    }

    #[test]
    fn presets_are_al_hourani() {
        assert_eq!(
            Environment::preset("dense-urban"),
            Some(Environment::new(12.08, 0.11, 1.6, 23.0))
        );
        assert_eq!(Environment::preset("nope"), None);
        for name in Environment::PRESET_NAMES {
            assert!(Environment::preset(name).is_some(), "{name}");
        }
    }

    proptest! {
        #[test]
        fn p_los_is_a_probability(theta in -90.0f64..=90.0, a in 0.1f64..30.0, b in 0.01f64..1.0) {
            let env = Environment::new(a, b, 1.0, 20.0);
            for model in [LosModel::Corrected, LosModel::PaperLiteral] {
                let p = env.p_los(theta, model);
                prop_assert!((0.0..=1.0).contains(&p), "{p}");
            }
        }

        #[test]
        fn path_loss_increases_with_horizontal_distance(h in 100.0f64..200.0, l in 0.0f64..2000.0, dl in 0.01f64..100.0) {
            for env in [Environment::TABLE_I, Environment::SUBURBAN, Environment::HIGHRISE_URBAN] {
                let m = A2gModel::new(env, 6e9, LosModel::Corrected);
                let near = m.path_loss_db([l, 0.0, h], [0.0, 0.0, 0.0]);
                let far = m.path_loss_db([l + dl, 0.0, h], [0.0, 0.0, 0.0]);
                prop_assert!(far > near, "{near} {far}");
            }
        }

        #[test]
        fn fast_path_matches_full_evaluation(x in -500.0f64..500.0, y in -500.0f64..500.0, h in 1.0f64..300.0) {
            let m = A2gModel::new(Environment::URBAN, 2e9, LosModel::Corrected);
            let full = m.evaluate([x, y, h], [0.0, 0.0, 0.0]).path_loss_db;
            prop_assert!((m.path_loss_db([x, y, h], [0.0, 0.0, 0.0]) - full).abs() < 1e-9);
        }
    }
}
