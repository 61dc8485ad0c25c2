//! The action-value table shared by the solvers and the learners.

use serde::{Deserialize, Serialize};

/// A dense `num_states x num_actions` table of action values, row-major (`s * A + a`).
///
/// Serialises as `{"num_states": S, "num_actions": A, "values": [...]}`; deserialising checks
/// that `values` has `S * A` entries.
///
/// A table of an environment that masks actions ([`crate::Env::legal_actions`]) also carries
/// the legal actions of every state (`"legal"`, one bit set per legal action): its maximum and
/// its greedy action then range over the legal actions only, and its other entries are never
/// read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "QTableData")]
pub struct QTable {
    num_states: usize,
    num_actions: usize,
    values: Vec<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    legal: Option<Vec<u64>>,
}

#[derive(Deserialize)]
struct QTableData {
    num_states: usize,
    num_actions: usize,
    values: Vec<f64>,
    #[serde(default)]
    legal: Option<Vec<u64>>,
}

impl TryFrom<QTableData> for QTable {
    type Error = String;
    fn try_from(d: QTableData) -> Result<Self, String> {
        if d.num_states.checked_mul(d.num_actions) != Some(d.values.len()) {
            return Err(format!(
                "values has {} entries, expected num_states * num_actions = {} * {}",
                d.values.len(),
                d.num_states,
                d.num_actions
            ));
        }
        if let Some(legal) = &d.legal {
            if legal.len() != d.num_states {
                return Err(format!(
                    "legal has {} entries, expected num_states = {}",
                    legal.len(),
                    d.num_states
                ));
            }
            let full = full_mask(d.num_actions);
            if let Some(s) = legal.iter().position(|&m| m & full == 0) {
                return Err(format!("legal[{s}] allows no action"));
            }
        }
        Ok(QTable {
            num_states: d.num_states,
            num_actions: d.num_actions,
            values: d.values,
            legal: d.legal,
        })
    }
}

impl QTable {
    /// A table with every entry equal to `init`.
    pub fn new(num_states: usize, num_actions: usize, init: f64) -> QTable {
        QTable {
            num_states,
            num_actions,
            values: vec![init; num_states * num_actions],
            legal: None,
        }
    }

    /// The table restricted to the legal actions of every state (`legal[s]`, bit `a` set when
    /// action `a` is legal; the bits above the action count are ignored). `None` when a mask
    /// has the wrong length or allows no action in some state. A mask that allows every action
    /// everywhere leaves the table unmasked.
    pub fn with_legal(mut self, legal: Vec<u64>) -> Option<QTable> {
        let full = full_mask(self.num_actions);
        if legal.len() != self.num_states || legal.iter().any(|&m| m & full == 0) {
            return None;
        }
        let legal: Vec<u64> = legal.into_iter().map(|m| m & full).collect();
        self.legal = (!legal.iter().all(|&m| m == full)).then_some(legal);
        Some(self)
    }

    /// Whether the table masks some action.
    #[inline]
    pub fn is_masked(&self) -> bool {
        self.legal.is_some()
    }

    /// The legal actions of `state` as a bit set (every action when unmasked).
    #[inline]
    pub fn legal(&self, state: usize) -> u64 {
        match &self.legal {
            Some(l) => l[state],
            None => full_mask(self.num_actions),
        }
    }

    /// A table from row-major values; `None` if the length is not `num_states * num_actions`.
    pub fn from_values(num_states: usize, num_actions: usize, values: Vec<f64>) -> Option<QTable> {
        (num_states.checked_mul(num_actions) == Some(values.len())).then_some(QTable {
            num_states,
            num_actions,
            values,
            legal: None,
        })
    }

    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.num_states
    }
    /// Number of actions.
    pub fn num_actions(&self) -> usize {
        self.num_actions
    }
    /// `Q(s, a)`. Panics if out of range.
    #[inline]
    pub fn get(&self, state: usize, action: usize) -> f64 {
        self.values[state * self.num_actions + action]
    }
    /// Sets `Q(s, a)`. Panics if out of range.
    #[inline]
    pub fn set(&mut self, state: usize, action: usize, value: f64) {
        self.values[state * self.num_actions + action] = value;
    }
    /// The row `Q(s, .)`.
    #[inline]
    pub fn row(&self, state: usize) -> &[f64] {
        let a = self.num_actions;
        &self.values[state * a..state * a + a]
    }
    /// The row `Q(s, .)`, mutable.
    #[inline]
    pub fn row_mut(&mut self, state: usize) -> &mut [f64] {
        let a = self.num_actions;
        &mut self.values[state * a..state * a + a]
    }
    /// `max_a Q(s, a)` over the legal actions.
    #[inline]
    pub fn max(&self, state: usize) -> f64 {
        match &self.legal {
            None => row_max(self.row(state)),
            Some(l) => masked_max(self.row(state), l[state]),
        }
    }
    /// The greedy legal action in `s`, ties broken by the lowest action index (deterministic).
    #[inline]
    pub fn greedy_action(&self, state: usize) -> usize {
        match &self.legal {
            None => argmax_lowest(self.row(state)),
            Some(l) => masked_argmax_lowest(self.row(state), l[state]),
        }
    }
    /// The greedy action of every state (lowest index on ties).
    pub fn greedy_policy(&self) -> Vec<usize> {
        (0..self.num_states)
            .map(|s| self.greedy_action(s))
            .collect()
    }
    /// All values, row-major.
    pub fn values(&self) -> &[f64] {
        &self.values
    }
    /// All values, row-major, mutable.
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }
    /// The table as `S` rows of `A` values (for JSON output).
    pub fn to_rows(&self) -> Vec<Vec<f64>> {
        self.values
            .chunks(self.num_actions.max(1))
            .map(<[f64]>::to_vec)
            .collect()
    }
    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.values.iter().all(|v| v.is_finite())
    }
}

/// The bit set of all `num_actions` actions.
#[inline]
pub fn full_mask(num_actions: usize) -> u64 {
    if num_actions >= 64 {
        u64::MAX
    } else {
        (1u64 << num_actions) - 1
    }
}

/// Maximum of a row over the actions of a non-empty `mask`.
#[inline]
pub(crate) fn masked_max(row: &[f64], mask: u64) -> f64 {
    row[masked_argmax_lowest(row, mask)]
}

/// Index of the maximum over the actions of a non-empty `mask`, lowest index on ties.
#[inline]
pub(crate) fn masked_argmax_lowest(row: &[f64], mask: u64) -> usize {
    let mut bits = mask;
    let mut best = bits.trailing_zeros() as usize;
    let mut m = row[best];
    bits &= bits - 1;
    while bits != 0 {
        let i = bits.trailing_zeros() as usize;
        let v = row[i];
        if v > m || m.is_nan() {
            m = v;
            best = i;
        }
        bits &= bits - 1;
    }
    best
}

/// Maximum of a non-empty row (NaN entries are ignored unless all are NaN).
#[inline]
pub(crate) fn row_max(row: &[f64]) -> f64 {
    let mut m = row[0];
    for &v in &row[1..] {
        if v > m || m.is_nan() {
            m = v;
        }
    }
    m
}

/// Index of the maximum, lowest index on ties.
#[inline]
pub(crate) fn argmax_lowest(row: &[f64]) -> usize {
    let mut best = 0;
    let mut m = row[0];
    for (i, &v) in row.iter().enumerate().skip(1) {
        if v > m || m.is_nan() {
            m = v;
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn access_and_greedy() {
        let mut q = QTable::new(2, 3, 0.5);
        assert_eq!(q.greedy_action(0), 0);
        q.set(0, 2, 1.0);
        q.set(1, 1, -1.0);
        assert_eq!(q.row(0), &[0.5, 0.5, 1.0]);
        assert_eq!(q.greedy_policy(), vec![2, 0]);
        assert_eq!(q.max(1), 0.5);
        assert_eq!(q.to_rows(), vec![vec![0.5, 0.5, 1.0], vec![0.5, -1.0, 0.5]]);
    }

    #[test]
    fn serde_round_trip_and_validation() {
        let mut q = QTable::new(2, 2, 0.0);
        q.set(1, 0, 3.25);
        let s = serde_json::to_string(&q).unwrap();
        assert_eq!(
            s,
            r#"{"num_states":2,"num_actions":2,"values":[0.0,0.0,3.25,0.0]}"#
        );
        let back: QTable = serde_json::from_str(&s).unwrap();
        assert_eq!(back, q);
        let bad =
            serde_json::from_str::<QTable>(r#"{"num_states":2,"num_actions":2,"values":[0.0]}"#);
        assert!(
            bad.unwrap_err()
                .to_string()
                .contains("values has 1 entries")
        );
    }

    #[test]
    fn masked_tables_range_over_legal_actions() {
        let mut q = QTable::new(2, 4, 0.0)
            .with_legal(vec![0b1010, 0b0001])
            .unwrap();
        q.set(0, 0, 9.0); // illegal: never the maximum
        q.set(0, 1, -2.0);
        q.set(0, 3, -1.0);
        q.set(1, 0, -5.0);
        assert_eq!(q.greedy_action(0), 3);
        assert_eq!(q.max(0), -1.0);
        assert_eq!(q.greedy_action(1), 0);
        assert_eq!(q.max(1), -5.0);
        assert_eq!(q.legal(0), 0b1010);
        let s = serde_json::to_string(&q).unwrap();
        assert!(s.ends_with(r#""legal":[10,1]}"#), "{s}");
        let back: QTable = serde_json::from_str(&s).unwrap();
        assert_eq!(back, q);
        // A mask that allows everything leaves the table unmasked; an empty one is refused.
        assert!(
            !QTable::new(1, 2, 0.0)
                .with_legal(vec![0b11])
                .unwrap()
                .is_masked()
        );
        assert!(QTable::new(1, 2, 0.0).with_legal(vec![0b100]).is_none());
        let bad = serde_json::from_str::<QTable>(
            r#"{"num_states":1,"num_actions":2,"values":[0.0,0.0],"legal":[0]}"#,
        );
        assert!(bad.unwrap_err().to_string().contains("allows no action"));
    }
}
