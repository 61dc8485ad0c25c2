//! Policies learned by other tools, as aru tables: cfoh/UAV-Trajectory-Optimization's saved
//! Q table (`Q-Learning-load.json`, `SARSA-load.json`), read onto a mission whose grid it fits.
//!
//! cfoh's file is a JSON object: one key `"(col,row,t)"` per visited state (column from the
//! west, row from the **top**, `t` the moves made) holding the four values of its actions
//! `[UP, DOWN, LEFT, RIGHT]` (UP decreases the row: north), plus `"round"` (episodes trained)
//! and `"epsilon"`. A state the file does not hold has the values its learner gives an unseen
//! state, zeros. The table keeps the mission's legal moves, so its greedy action is cfoh's
//! greedy choice among the valid actions (lowest aru action on ties, where cfoh draws one).

use aru_rl::{Env, QTable};
use aru_uav::mission::{EAST, Mission, NORTH, SOUTH, WEST};
use serde_json::Value;

/// cfoh's action order in aru's numbering: UP, DOWN, LEFT, RIGHT.
const CFOH_ACTIONS: [usize; 4] = [NORTH, SOUTH, WEST, EAST];

/// An imported table and what the file says of its training.
#[derive(Debug, Clone)]
pub struct Imported {
    /// The table over the mission's states.
    pub q: QTable,
    /// States the file held.
    pub states: usize,
    /// `"round"`: episodes trained.
    pub round: Option<u64>,
    /// `"epsilon"` when saved.
    pub epsilon: Option<f64>,
}

/// Reads cfoh's saved Q table onto `mission` (4 actions, no hover). Errors name the key.
pub fn cfoh_q_table(text: &str, mission: &Mission) -> Result<Imported, String> {
    if mission.num_actions() != 4 {
        return Err(format!(
            "cfoh's tables have 4 actions; this mission has {} (set mission.hover = false)",
            mission.num_actions()
        ));
    }
    let root: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let Value::Object(map) = root else {
        return Err("not a JSON object of states".into());
    };
    let (nx, ny) = mission.shape();
    let budget = mission.budget();
    let mut q = QTable::new(mission.num_states(), 4, 0.0);
    let (mut round, mut epsilon, mut states) = (None, None, 0);
    for (key, value) in &map {
        match key.as_str() {
            "round" => {
                round = Some(value.as_u64().ok_or("\"round\" is not a whole number")?);
                continue;
            }
            "epsilon" => {
                epsilon = Some(value.as_f64().ok_or("\"epsilon\" is not a number")?);
                continue;
            }
            _ => {}
        }
        let [col, row, t] = parse_key(key).ok_or_else(|| {
            format!("key {key:?} is not a state \"(col,row,t)\" (nor \"round\" or \"epsilon\")")
        })?;
        if col >= nx || row >= ny || t > budget {
            return Err(format!(
                "key {key:?} is outside this mission's {nx} x {ny} grid and budget of {budget} moves"
            ));
        }
        let values: Vec<f64> = value
            .as_array()
            .filter(|a| a.len() == 4)
            .and_then(|a| a.iter().map(Value::as_f64).collect())
            .ok_or_else(|| format!("key {key:?}: expected 4 numbers"))?;
        let s = mission.state_of(col, ny - 1 - row, t);
        for (v, a) in values.into_iter().zip(CFOH_ACTIONS) {
            q.set(s, a, v);
        }
        states += 1;
    }
    let legal = (0..mission.num_states())
        .map(|s| mission.legal_actions(s))
        .collect();
    let q = q
        .with_legal(legal)
        .ok_or("the mission has a state without a legal move")?;
    Ok(Imported {
        q,
        states,
        round,
        epsilon,
    })
}

/// `"(col,row,t)"` as three numbers.
fn parse_key(key: &str) -> Option<[usize; 3]> {
    let inner = key.strip_prefix('(')?.strip_suffix(')')?;
    let mut parts = inner.split(',').map(|p| p.trim().parse::<usize>().ok());
    let k = [parts.next()??, parts.next()??, parts.next()??];
    parts.next().is_none().then_some(k)
}

#[cfg(test)]
mod tests {
    use super::parse_key;

    #[test]
    fn keys() {
        assert_eq!(parse_key("(0,14,0)"), Some([0, 14, 0]));
        assert_eq!(parse_key("( 3, 2 ,49)"), Some([3, 2, 49]));
        for bad in ["0,14,0", "(0,14)", "(0,14,0,1)", "(a,1,2)", "(-1,2,3)"] {
            assert_eq!(parse_key(bad), None, "{bad}");
        }
    }
}
