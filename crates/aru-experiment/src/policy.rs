//! What a method learns: a [`Policy`] maps a state to an action. The tabular methods' Q table
//! is one; a method that is not tabular implements the trait for its own model. A policy is
//! saved as a [`PolicyFile`] (JSON, versioned), which `aru eval` flies again.

use crate::error::ExperimentError;
use aru_config::MethodKind;
use aru_rl::QTable;
use aru_uav::scenario::ScenarioKind;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;

/// A deterministic policy over a finite state space.
pub trait Policy: Send + Sync + fmt::Debug {
    /// The action in `state`.
    fn action(&self, state: usize) -> usize;
    /// The policy's own estimate of the value of `state` (`max_a Q(s, a)` for a Q table).
    fn value(&self, state: usize) -> f64;
    /// States it covers.
    fn num_states(&self) -> usize;
    /// Actions it chooses from.
    fn num_actions(&self) -> usize;
    /// The policy as saved data.
    fn saved(&self) -> SavedPolicy;
}

impl Policy for QTable {
    fn action(&self, state: usize) -> usize {
        self.greedy_action(state)
    }
    fn value(&self, state: usize) -> f64 {
        self.max(state)
    }
    fn num_states(&self) -> usize {
        QTable::num_states(self)
    }
    fn num_actions(&self) -> usize {
        QTable::num_actions(self)
    }
    fn saved(&self) -> SavedPolicy {
        SavedPolicy::Tabular { q: self.clone() }
    }
}

/// A policy as data, tagged by its kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum SavedPolicy {
    /// The greedy policy of a Q table (lowest action on ties).
    Tabular {
        /// The table.
        q: QTable,
    },
}

impl SavedPolicy {
    /// The policy.
    pub fn into_policy(self) -> Box<dyn Policy> {
        match self {
            Self::Tabular { q } => Box::new(q),
        }
    }
}

/// The version of [`PolicyFile`] this build writes (it also reads version 1, which carries no
/// training configuration).
pub const POLICY_FORMAT_VERSION: u32 = 2;

/// A saved policy with what it was learned on (`q_table.json` of `aru train`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyFile {
    /// [`POLICY_FORMAT_VERSION`] when written.
    pub format_version: u32,
    /// The scenario trained on.
    pub scenario: ScenarioKind,
    /// The method.
    pub algo: MethodKind,
    /// The run's seed.
    pub seed: u64,
    /// Episodes of training.
    pub episodes: usize,
    /// The training configuration, every key in dotted form with its TOML value (version 2;
    /// absent in version 1), so that `aru eval` can name the keys a configuration edited
    /// after training changed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<BTreeMap<String, String>>,
    /// FNV-1a 64 of the training configuration's canonical TOML, hex (version 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config_hash: Option<String>,
    /// The policy.
    pub policy: SavedPolicy,
}

impl PolicyFile {
    /// The file of `policy`, learned with seed `seed` on `valid` (its method, scenario and
    /// episodes), recording the whole training configuration and its hash.
    pub fn of(valid: &aru_config::Valid, seed: u64, policy: &dyn Policy) -> PolicyFile {
        let rl = &valid.spec().rl;
        PolicyFile {
            format_version: POLICY_FORMAT_VERSION,
            scenario: rl.scenario,
            algo: rl.algo,
            seed,
            episodes: rl.episodes,
            config: Some(valid.flat()),
            config_hash: Some(valid.hash()),
            policy: policy.saved(),
        }
    }

    /// The keys of `now` whose values differ from the training configuration this file
    /// records (`None` for a version-1 file, which records none).
    pub fn differences(
        &self,
        now: &aru_config::Valid,
    ) -> Option<Vec<aru_config::hash::KeyDifference>> {
        self.config
            .as_ref()
            .map(|trained| aru_config::hash::differences(trained, &now.flat()))
    }

    /// A version-2 file must record its training configuration and that configuration's
    /// hash, and the hash must be the configuration's: a file edited by hand is refused.
    pub fn check_recorded(&self) -> Result<(), ExperimentError> {
        if self.format_version < 2 {
            return Ok(());
        }
        let Some(config) = &self.config else {
            return Err(ExperimentError::Policy(format!(
                "is a format-{} table but records no training configuration (its \"config\" was removed)",
                self.format_version
            )));
        };
        let want = aru_config::hash::hash_of_flat(config);
        match &self.config_hash {
            Some(h) if *h == want => Ok(()),
            Some(h) => Err(ExperimentError::Policy(format!(
                "config_hash {h} is not the hash {want} of the configuration it records: the file was edited"
            ))),
            None => Err(ExperimentError::Policy(format!(
                "is a format-{} table without config_hash",
                self.format_version
            ))),
        }
    }

    /// Reads a policy file's JSON text, refusing other versions and malformed tables.
    pub fn from_json(text: &str) -> Result<PolicyFile, ExperimentError> {
        #[derive(Deserialize)]
        struct Version {
            format_version: Option<u32>,
        }
        let v: Version = serde_json::from_str(text).map_err(|e| {
            ExperimentError::Policy(format!("not a policy file written by `aru train`: {e}"))
        })?;
        match v.format_version {
            Some(1 | POLICY_FORMAT_VERSION) => {}
            Some(other) => {
                return Err(ExperimentError::Policy(format!(
                    "format version {other} is not supported; this aru reads versions 1 and {POLICY_FORMAT_VERSION}"
                )));
            }
            None => {
                return Err(ExperimentError::Policy(
                    "has no format_version: it was written by an older aru; train again".into(),
                ));
            }
        }
        serde_json::from_str(text).map_err(|e| {
            ExperimentError::Policy(format!("not a policy file written by `aru train`: {e}"))
        })
    }
}
