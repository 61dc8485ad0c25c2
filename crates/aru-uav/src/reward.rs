//! Per-step rewards of the scenarios (docs/model.md §6, paper eq. 14).
//!
//! A step's reward is `form(normalise(x))`, with `x` the link metric at the UAV's position:
//!
//! * [`RewardForm::Linear`] (the default): `R = rho x~` for a metric where higher is better (a
//!   rate, an SINR) and `R = rho (1 - x~)` for a path loss, with `rho` the link weight: a useless
//!   link earns 0, the best `rho`, linear in between, the right sign whatever the metric;
//! * [`RewardForm::Sigmoid`] (paper eq. 14): `R = 1 / (1 + e^{-x~})`;
//! * [`RewardForm::InverseSigmoid`] (paper eq. 14): `R = 1 / (1 + e^{-1/x~})`.
//!
//! The paper's two forms use the metric as it is, whatever its sense: for a path loss (lower is
//! better) the sigmoid rewards *high* loss and the inverse sigmoid, decreasing in `x~ > 0`,
//! rewards low loss. Both put a floor of 1/2 (sigmoid) or 0.73 (inverse) under every step.
//!
//! `x~` comes from a [`Normaliser`] built once: for the paper's forms from the expected metric
//! of every cell (so the min-max clamp cuts the positions beyond the cells' means), for the
//! linear form from the metric at every position the quadrature samples, the edges of each
//! cell's offset box included, so that a drawn position is almost never clamped:
//!
//! * [`Normalisation::MinMax`] (default): `(x - min) / (max - min)` clamped to `[1e-3, 1]`, so
//!   `1/x~` stays finite. A constant field (`max == min`) maps every `x` to `1`.
//! * [`Normalisation::ZScore`]: `(x - mean) / std` (population standard deviation, not
//!   clamped). A constant field (`std == 0`) maps every `x` to `0`.
//! * [`Normalisation::None`] (paper-literal): `x` as it is, e.g. path loss in dB. Then
//!   `sigmoid(PL)` with `PL` of about 100 dB is `1 / (1 + e^{-100}) = 1.0` exactly in `f64`
//!   (`e^{-100} ~ 3.7e-44` is below half an ulp of 1), for every cell: the reward carries no
//!   information about the position. This is the paper's formula, reproduced on purpose.
//!
//! The inverse sigmoid of a non-positive `x~` (possible with `zscore` or `none`): for `x~ < 0`
//! the formula is applied as printed and gives a value in `(0, 1/2)`; at `x~ = 0` (either sign
//! of zero) the reward is defined as `1`, the limit from the right (`x~ -> 0+`), so it is never
//! NaN. The inverse sigmoid therefore jumps from about 0 to 1 across `x~ = 0`: with `zscore` it
//! ranks cells just above the mean best and cells just below it worst. Prefer `minmax` with it.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Lower clamp of the min-max normalisation, so that `1/x~ <= 1000`.
pub const MINMAX_FLOOR: f64 = 1e-3;

/// The link weight `rho` of the linear form by default: half the cost of one move, below the
/// cost of a hover (0.945 of a move at the default energy model), so no step ever pays and
/// hovering is never optimal.
pub const DEFAULT_LINK_WEIGHT: f64 = 0.5;

/// Errors building a [`Normaliser`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RewardError {
    /// No cell values to normalise over.
    #[error("no expected metric values to normalise over")]
    Empty,
    /// A cell's expected metric is NaN or infinite.
    #[error("the expected metric of cell {cell} is not finite ({value})")]
    NotFinite {
        /// The offending cell (index into the values given).
        cell: usize,
        /// Its value.
        value: f64,
    },
}

/// How a step is rewarded (docs/model.md §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RewardRule {
    /// The link reward of the new position minus the step's energy cost (relative to one
    /// horizontal cell move, times the energy weight), plus the landing bonus at B: Markov in
    /// the cell, so the known model is the environment in expectation.
    Markov,
    /// The paper's rule: the link reward on a move to a cell not visited in this episode or
    /// closer (Manhattan) to B, else -1; no landing bonus. It depends on the visited set.
    Paper,
}

impl RewardRule {
    /// The name, as typed.
    pub fn name(self) -> &'static str {
        match self {
            Self::Markov => "markov",
            Self::Paper => "paper",
        }
    }
}

/// The reward's functional form: linear (the default) or the paper's eq. 14.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RewardForm {
    /// `rho x~` (higher is better) or `rho (1 - x~)` (a path loss): no floor, the right sign.
    Linear,
    /// `1 / (1 + e^{-x~})`.
    Sigmoid,
    /// `1 / (1 + e^{-1/x~})`; `1` at `x~ = 0`.
    InverseSigmoid,
}

impl RewardForm {
    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Linear => "linear",
            Self::Sigmoid => "sigmoid",
            Self::InverseSigmoid => "inverse-sigmoid",
        }
    }

    /// The reward of a normalised metric value `x~` (the linear form oriented for a metric
    /// where higher is better, weight 1: [`Reward::of`] applies the weight and the sense).
    /// Never NaN for a non-NaN input.
    #[inline]
    pub fn apply(self, x_norm: f64) -> f64 {
        match self {
            Self::Linear => x_norm,
            Self::Sigmoid => 1.0 / (1.0 + (-x_norm).exp()),
            Self::InverseSigmoid => {
                if x_norm == 0.0 {
                    1.0
                } else {
                    1.0 / (1.0 + (-1.0 / x_norm).exp())
                }
            }
        }
    }
}

/// How the metric is normalised before the reward form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Normalisation {
    /// `(x - min) / (max - min)` clamped to `[1e-3, 1]`.
    MinMax,
    /// `(x - mean) / std`.
    ZScore,
    /// `x` as it is (paper-literal).
    None,
}

impl Normalisation {
    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            Self::MinMax => "minmax",
            Self::ZScore => "zscore",
            Self::None => "none",
        }
    }
}

/// A normalisation fitted to the expected metric of every cell: `x~ = (x - offset) * scale`,
/// clamped to `[1e-3, 1]` for min-max.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Normaliser {
    /// The kind.
    pub kind: Normalisation,
    /// Subtracted from `x` (min, mean or 0).
    pub offset: f64,
    /// Multiplies `x - offset` (1/(max-min), 1/std or 1; 0 for a constant field).
    pub scale: f64,
    /// Clamp to `[floor, 1]`.
    clamp: bool,
    /// The lower clamp of min-max: [`MINMAX_FLOOR`], or 0 for the linear form.
    floor: f64,
    /// A constant field under min-max: every value maps to 1.
    constant_one: bool,
}

impl Normaliser {
    /// Fits `kind` to `values` (the expected metric of every cell).
    pub fn new(kind: Normalisation, values: &[f64]) -> Result<Self, RewardError> {
        if values.is_empty() {
            return Err(RewardError::Empty);
        }
        if let Some((cell, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(RewardError::NotFinite { cell, value });
        }
        let n = values.len() as f64;
        Ok(match kind {
            Normalisation::MinMax => {
                let min = values.iter().copied().fold(f64::INFINITY, f64::min);
                let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let range = max - min;
                let constant = range <= f64::EPSILON * max.abs().max(min.abs()).max(1.0);
                Self {
                    kind,
                    offset: min,
                    scale: if constant { 0.0 } else { 1.0 / range },
                    clamp: true,
                    floor: MINMAX_FLOOR,
                    constant_one: constant,
                }
            }
            Normalisation::ZScore => {
                let mean = values.iter().sum::<f64>() / n;
                let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
                let std = var.sqrt();
                Self {
                    kind,
                    offset: mean,
                    scale: if std > 0.0 { 1.0 / std } else { 0.0 },
                    clamp: false,
                    floor: MINMAX_FLOOR,
                    constant_one: false,
                }
            }
            Normalisation::None => Self {
                kind,
                offset: 0.0,
                scale: 1.0,
                clamp: false,
                floor: MINMAX_FLOOR,
                constant_one: false,
            },
        })
    }

    /// The same normalisation with min-max clamped to `[0, 1]` (the linear form: no floor).
    pub fn without_floor(mut self) -> Self {
        self.floor = 0.0;
        self
    }

    /// The normalised value `x~` of a metric value `x`.
    #[inline]
    pub fn apply(&self, x: f64) -> f64 {
        if self.constant_one {
            return 1.0;
        }
        let t = (x - self.offset) * self.scale;
        if self.clamp {
            t.clamp(self.floor, 1.0)
        } else {
            t
        }
    }
}

/// A reward function: a form applied to a fitted normalisation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Reward {
    /// The form.
    pub form: RewardForm,
    /// The normalisation.
    pub normaliser: Normaliser,
    /// The linear form's weight `rho` (unused by the paper's forms).
    pub link_weight: f64,
    /// Whether a larger metric is a better link (false for a path loss): the linear form
    /// follows it, the paper's forms do not.
    pub higher_is_better: bool,
}

impl Reward {
    /// A paper form (or the linear one with weight 1 for a metric where higher is better).
    pub fn new(form: RewardForm, normaliser: Normaliser) -> Self {
        Self {
            form,
            normaliser,
            link_weight: 1.0,
            higher_is_better: true,
        }
    }

    /// The reward of metric value `x`.
    #[inline]
    pub fn of(&self, x: f64) -> f64 {
        let t = self.normaliser.apply(x);
        match self.form {
            RewardForm::Linear => {
                self.link_weight * if self.higher_is_better { t } else { 1.0 - t }
            }
            f => f.apply(t),
        }
    }

    /// The largest reward a step can earn from the link (the weight of the linear form, 1
    /// for the paper's forms).
    pub fn max_link_reward(&self) -> f64 {
        match self.form {
            RewardForm::Linear => self.link_weight.max(0.0),
            _ => 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn rewards_stay_in_unit_interval_and_are_never_nan(
            values in proptest::collection::vec(-200.0f64..200.0, 1..40),
            x in -1e6f64..1e6,
        ) {
            for kind in [Normalisation::MinMax, Normalisation::ZScore, Normalisation::None] {
                let n = Normaliser::new(kind, &values).unwrap();
                let t = n.apply(x);
                if kind == Normalisation::MinMax {
                    prop_assert!((MINMAX_FLOOR..=1.0).contains(&t));
                }
                for form in [RewardForm::Sigmoid, RewardForm::InverseSigmoid] {
                    let r = form.apply(t);
                    prop_assert!((0.0..=1.0).contains(&r), "{kind:?} {form:?} {x} -> {t} -> {r}");
                }
            }
        }

        #[test]
        fn sigmoid_increases_and_inverse_decreases_for_positive_values(a in 1e-3f64..50.0, d in 1e-3f64..5.0) {
            prop_assert!(RewardForm::Sigmoid.apply(a + d) >= RewardForm::Sigmoid.apply(a));
            prop_assert!(RewardForm::InverseSigmoid.apply(a + d) <= RewardForm::InverseSigmoid.apply(a));
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12
    }

    #[test]
    fn names_round_trip() {
        // name() is what the configuration reads (serde).
        for f in [
            RewardForm::Linear,
            RewardForm::Sigmoid,
            RewardForm::InverseSigmoid,
        ] {
            assert_eq!(serde_json::to_value(f).unwrap(), f.name());
            assert_eq!(
                serde_json::from_value::<RewardForm>(f.name().into()).unwrap(),
                f
            );
        }
        for n in [
            Normalisation::MinMax,
            Normalisation::ZScore,
            Normalisation::None,
        ] {
            assert_eq!(serde_json::to_value(n).unwrap(), n.name());
            assert_eq!(
                serde_json::from_value::<Normalisation>(n.name().into()).unwrap(),
                n
            );
        }
        assert!(serde_json::from_value::<Normalisation>("min-max".into()).is_err());
    }

    #[test]
    fn forms_on_hand_computed_values() {
        // sigmoid(0) = 1/2, sigmoid(1) = 1/(1 + 1/e) = e/(e+1) = 0.7310585786300049.
        assert!(close(RewardForm::Sigmoid.apply(0.0), 0.5));
        assert!(close(
            RewardForm::Sigmoid.apply(1.0),
            0.731_058_578_630_004_9
        ));
        assert!(close(
            RewardForm::Sigmoid.apply(-2.0),
            1.0 / (1.0 + 2f64.exp())
        ));
        // inverse: x~ = 1 gives sigmoid(1); x~ = 0.5 gives 1/(1 + e^-2) = 0.8807970779778823.
        assert!(close(
            RewardForm::InverseSigmoid.apply(1.0),
            0.731_058_578_630_004_9
        ));
        assert!(close(
            RewardForm::InverseSigmoid.apply(0.5),
            0.880_797_077_977_882_3
        ));
        // x~ = -1: 1/(1 + e^1) = 0.2689414213699951.
        assert!(close(
            RewardForm::InverseSigmoid.apply(-1.0),
            0.268_941_421_369_995_1
        ));
        // x~ = 0 (either sign) is the right limit 1, not NaN; tiny x~ of both signs.
        assert_eq!(RewardForm::InverseSigmoid.apply(0.0), 1.0);
        assert_eq!(RewardForm::InverseSigmoid.apply(-0.0), 1.0);
        assert_eq!(RewardForm::InverseSigmoid.apply(1e-300), 1.0);
        assert_eq!(RewardForm::InverseSigmoid.apply(-1e-300), 0.0);
        // Extremes saturate without NaN.
        assert_eq!(RewardForm::Sigmoid.apply(-1e4), 0.0);
        assert_eq!(RewardForm::Sigmoid.apply(1e4), 1.0);
    }

    #[test]
    fn minmax_maps_range_to_unit_with_floor() {
        let v = [100.0, 110.0, 120.0];
        let n = Normaliser::new(Normalisation::MinMax, &v).unwrap();
        assert_eq!(
            n.apply(100.0),
            MINMAX_FLOOR,
            "the minimum is clamped to the floor"
        );
        assert!(close(n.apply(110.0), 0.5));
        assert!(close(n.apply(120.0), 1.0));
        assert!(close(n.apply(105.0), 0.25));
        assert_eq!(n.apply(90.0), MINMAX_FLOOR, "below the fitted range: floor");
        assert_eq!(n.apply(130.0), 1.0, "above: 1");
        // Inverse sigmoid at the floor: 1/(1 + e^-1000) = 1.
        let r = Reward::new(RewardForm::InverseSigmoid, n);
        assert_eq!(r.of(100.0), 1.0);
        assert!(close(r.of(110.0), 0.880_797_077_977_882_3));
        let constant = Normaliser::new(Normalisation::MinMax, &[5.0, 5.0]).unwrap();
        assert_eq!(constant.apply(5.0), 1.0);
        assert_eq!(constant.apply(-3.0), 1.0);
    }

    #[test]
    fn zscore_uses_population_std() {
        // mean 5, population variance ((3^2 + 1 + 1 + 3^2)/4) = 5.
        let v = [2.0, 4.0, 6.0, 8.0];
        let n = Normaliser::new(Normalisation::ZScore, &v).unwrap();
        assert!(close(n.apply(5.0), 0.0));
        assert!(close(n.apply(8.0), 3.0 / 5f64.sqrt()));
        assert!(close(n.apply(2.0), -3.0 / 5f64.sqrt()));
        let r = Reward::new(RewardForm::InverseSigmoid, n);
        assert_eq!(r.of(5.0), 1.0, "x~ = 0: right limit");
        assert!(close(r.of(8.0), 1.0 / (1.0 + (-(5f64.sqrt()) / 3.0).exp())));
        let constant = Normaliser::new(Normalisation::ZScore, &[7.0; 3]).unwrap();
        assert_eq!(constant.apply(7.0), 0.0);
    }

    #[test]
    fn paper_literal_sigmoid_of_path_loss_is_one() {
        // Path losses of 80 to 130 dB, as over the Table I area.
        let v: Vec<f64> = (0..50).map(|i| 80.0 + i as f64).collect();
        let n = Normaliser::new(Normalisation::None, &v).unwrap();
        let r = Reward::new(RewardForm::Sigmoid, n);
        for &x in &v {
            assert_eq!(n.apply(x), x);
            assert_eq!(r.of(x), 1.0, "sigmoid({x} dB) is 1 to machine precision");
        }
        // Even 40 dB: e^-40 = 4.2e-18 < 2^-53, so 1 + e^-40 == 1.
        assert_eq!(r.of(40.0), 1.0);
        // The inverse sigmoid of dB values is close to 1/2, nearly constant too.
        let ri = Reward::new(RewardForm::InverseSigmoid, n);
        assert!((ri.of(100.0) - 0.5).abs() < 0.003);
    }

    #[test]
    fn linear_form_has_no_floor_and_follows_the_metric_sense() {
        let v = [100.0, 110.0, 120.0];
        let n = Normaliser::new(Normalisation::MinMax, &v)
            .unwrap()
            .without_floor();
        let rate = Reward {
            link_weight: 0.5,
            ..Reward::new(RewardForm::Linear, n)
        };
        assert_eq!(rate.of(100.0), 0.0, "the worst link earns nothing");
        assert!(close(rate.of(110.0), 0.25));
        assert!(close(rate.of(120.0), 0.5));
        assert_eq!(rate.of(130.0), 0.5, "above the fitted range: the weight");
        let loss = Reward {
            higher_is_better: false,
            ..rate
        };
        assert!(close(loss.of(100.0), 0.5), "the lowest loss earns most");
        assert_eq!(loss.of(120.0), 0.0);
        assert!(close(loss.of(105.0), 0.375));
        assert_eq!(rate.max_link_reward(), 0.5);
        assert_eq!(Reward::new(RewardForm::Sigmoid, n).max_link_reward(), 1.0);
    }

    #[test]
    fn refuses_empty_and_non_finite() {
        assert_eq!(
            Normaliser::new(Normalisation::MinMax, &[]),
            Err(RewardError::Empty)
        );
        let e = Normaliser::new(Normalisation::ZScore, &[1.0, f64::NAN]).unwrap_err();
        assert!(matches!(e, RewardError::NotFinite { cell: 1, .. }), "{e}");
    }
}
