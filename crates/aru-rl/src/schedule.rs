//! Per-episode schedules of the learning rate alpha and the exploration rate epsilon.

use serde::{Deserialize, Serialize};

/// A value as a function of the episode index `e = 0, 1, 2, ...` (fixed within an episode).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Schedule {
    /// Always `value`.
    Constant {
        /// The value.
        value: f64,
    },
    /// `from + (to - from) * min(e / episodes, 1)`: reaches `to` at episode `episodes` and stays.
    Linear {
        /// Value at episode 0.
        from: f64,
        /// Value from episode `episodes` on.
        to: f64,
        /// Length of the ramp in episodes (>= 1).
        episodes: usize,
    },
    /// `max(floor, from * decay^e)`: multiplied by `decay` every episode, never below `floor`.
    Exponential {
        /// Value at episode 0.
        from: f64,
        /// Lower bound (<= from).
        floor: f64,
        /// Factor per episode, in (0, 1].
        decay: f64,
    },
}

/// The shape of a schedule, as typed in the configuration (`alpha_schedule = "linear"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScheduleKind {
    /// [`Schedule::Constant`].
    Constant,
    /// [`Schedule::Linear`].
    Linear,
    /// [`Schedule::Exponential`].
    Exponential,
}

/// A schedule refused by [`Schedule::check`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScheduleError {
    /// A value of the schedule leaves the allowed range.
    #[error("{name}: {field} = {value} is outside {range}")]
    OutOfRange {
        /// `alpha` or `epsilon`.
        name: &'static str,
        /// Which parameter (`value`, `from`, `to`, `floor`, `decay`).
        field: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range, as text.
        range: &'static str,
    },
    /// A linear ramp of 0 episodes.
    #[error("{name}: a linear schedule needs episodes >= 1")]
    EmptyRamp {
        /// `alpha` or `epsilon`.
        name: &'static str,
    },
    /// floor above from.
    #[error("{name}: floor {floor} is above from {from}")]
    FloorAboveStart {
        /// `alpha` or `epsilon`.
        name: &'static str,
        /// Start value.
        from: f64,
        /// Floor.
        floor: f64,
    },
}

impl Schedule {
    /// A constant schedule.
    pub fn constant(value: f64) -> Schedule {
        Schedule::Constant { value }
    }

    /// The schedule of `kind` from `from` towards `to`: constant at `from`; linear from `from`
    /// to `to` over `ramp_episodes` episodes (at least 1); exponential from `from` by `decay`
    /// per episode, floored at `min(to, from)`.
    pub fn of_kind(
        kind: ScheduleKind,
        from: f64,
        to: f64,
        ramp_episodes: usize,
        decay: f64,
    ) -> Schedule {
        match kind {
            ScheduleKind::Constant => Schedule::constant(from),
            ScheduleKind::Linear => Schedule::Linear {
                from,
                to,
                episodes: ramp_episodes.max(1),
            },
            ScheduleKind::Exponential => Schedule::Exponential {
                from,
                floor: to.min(from),
                decay,
            },
        }
    }

    /// The value at episode `episode`.
    pub fn value(&self, episode: usize) -> f64 {
        match *self {
            Schedule::Constant { value } => value,
            Schedule::Linear { from, to, episodes } => {
                if episode >= episodes {
                    to
                } else {
                    from + (to - from) * (episode as f64 / episodes as f64)
                }
            }
            Schedule::Exponential { from, floor, decay } => {
                let e = i32::try_from(episode).unwrap_or(i32::MAX);
                (from * decay.powi(e)).max(floor)
            }
        }
    }

    /// Checks that every value lies in `[lo, hi]` (or `(0, hi]` when `lo_open`), naming the
    /// schedule `name` in the error. Linear and exponential schedules are monotone, so their
    /// end points suffice.
    pub fn check(
        &self,
        name: &'static str,
        lo: f64,
        hi: f64,
        lo_open: bool,
        range: &'static str,
    ) -> Result<(), ScheduleError> {
        let inside = |v: f64| v.is_finite() && v <= hi && (if lo_open { v > lo } else { v >= lo });
        let bad = |field: &'static str, value: f64| ScheduleError::OutOfRange {
            name,
            field,
            value,
            range,
        };
        match *self {
            Schedule::Constant { value } => {
                if !inside(value) {
                    return Err(bad("value", value));
                }
            }
            Schedule::Linear { from, to, episodes } => {
                if !inside(from) {
                    return Err(bad("from", from));
                }
                if !inside(to) {
                    return Err(bad("to", to));
                }
                if episodes == 0 {
                    return Err(ScheduleError::EmptyRamp { name });
                }
            }
            Schedule::Exponential { from, floor, decay } => {
                if !inside(from) {
                    return Err(bad("from", from));
                }
                if !inside(floor) {
                    return Err(bad("floor", floor));
                }
                if !(decay.is_finite() && decay > 0.0 && decay <= 1.0) {
                    return Err(ScheduleError::OutOfRange {
                        name,
                        field: "decay",
                        value: decay,
                        range: "(0, 1]",
                    });
                }
                if floor > from {
                    return Err(ScheduleError::FloorAboveStart { name, from, floor });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values() {
        assert_eq!(Schedule::constant(0.3).value(12345), 0.3);
        let l = Schedule::Linear {
            from: 1.0,
            to: 0.2,
            episodes: 4,
        };
        let got: Vec<f64> = (0..6).map(|e| l.value(e)).collect();
        let want = [1.0, 0.8, 0.6, 0.4, 0.2, 0.2];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-15, "{got:?}");
        }
        let x = Schedule::Exponential {
            from: 0.5,
            floor: 0.1,
            decay: 0.5,
        };
        let got: Vec<f64> = (0..5).map(|e| x.value(e)).collect();
        assert_eq!(got, vec![0.5, 0.25, 0.125, 0.1, 0.1]);
        assert_eq!(x.value(usize::MAX), 0.1);
    }

    #[test]
    fn checks() {
        let c = |s: Schedule| s.check("alpha", 0.0, 1.0, true, "(0, 1]");
        assert!(c(Schedule::constant(1.0)).is_ok());
        assert_eq!(
            c(Schedule::constant(0.0)).unwrap_err().to_string(),
            "alpha: value = 0 is outside (0, 1]"
        );
        assert!(c(Schedule::constant(f64::NAN)).is_err());
        assert!(
            c(Schedule::Linear {
                from: 1.0,
                to: 1.5,
                episodes: 3
            })
            .unwrap_err()
            .to_string()
            .contains("to = 1.5")
        );
        assert!(matches!(
            c(Schedule::Linear {
                from: 1.0,
                to: 0.5,
                episodes: 0
            }),
            Err(ScheduleError::EmptyRamp { .. })
        ));
        assert!(
            c(Schedule::Exponential {
                from: 0.5,
                floor: 0.6,
                decay: 0.9
            })
            .is_err()
        );
        assert!(
            c(Schedule::Exponential {
                from: 0.5,
                floor: 0.1,
                decay: 1.5
            })
            .unwrap_err()
            .to_string()
            .contains("decay")
        );
        let e = |s: Schedule| s.check("epsilon", 0.0, 1.0, false, "[0, 1]");
        assert!(e(Schedule::constant(0.0)).is_ok());
        assert!(e(Schedule::constant(-0.1)).is_err());
    }

    #[test]
    fn serde_form() {
        let s = Schedule::Exponential {
            from: 0.5,
            floor: 0.1,
            decay: 0.99,
        };
        let j = serde_json::to_string(&s).unwrap();
        assert_eq!(
            j,
            r#"{"kind":"exponential","from":0.5,"floor":0.1,"decay":0.99}"#
        );
        assert_eq!(serde_json::from_str::<Schedule>(&j).unwrap(), s);
    }
}
