//! The identity of a configuration: every key in dotted form with its TOML value (what a saved
//! policy records of its training configuration), and its fingerprint, a 64-bit FNV-1a hash
//! (identity, not security: hand-written, tested on the reference vectors, no dependency).
//! The fingerprint covers the scene file's content, not only its path, and leaves out the
//! sections outside the run configuration ([`crate::OUTSIDE_RUN`]).

use crate::valid::Valid;
use std::collections::BTreeMap;

/// 64-bit FNV-1a hash.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// FNV-1a 64 of `bytes`, 16 hex digits.
pub fn fnv1a_hex(bytes: &[u8]) -> String {
    format!("{:016x}", fnv1a(bytes))
}

impl Valid {
    /// Every key of the configuration in dotted form (`grid.cells_x`) with its value as TOML
    /// text, in key order, and the scene file's content hash when there is one.
    pub fn flat(&self) -> BTreeMap<String, String> {
        fn walk(prefix: &str, v: &toml::Value, out: &mut BTreeMap<String, String>) {
            match v {
                toml::Value::Table(t) => {
                    for (k, x) in t {
                        let key = if prefix.is_empty() {
                            k.clone()
                        } else {
                            format!("{prefix}.{k}")
                        };
                        walk(&key, x, out);
                    }
                }
                other => {
                    out.insert(prefix.to_string(), other.to_string());
                }
            }
        }
        let mut out = BTreeMap::new();
        if let Ok(t) = toml::Table::try_from(self.spec()) {
            walk("", &toml::Value::Table(t), &mut out);
        }
        if let Some(city) = self.city() {
            out.insert(
                "scene.file (content, FNV-1a)".into(),
                format!("\"{}\"", city.content_hash),
            );
        }
        out
    }

    /// A fingerprint of the configuration: FNV-1a 64 of its `key=value` lines, 16 hex digits.
    pub fn hash(&self) -> String {
        hash_of_flat(&self.flat())
    }
}

/// The fingerprint of a flattened configuration ([`Valid::flat`]), as [`Valid::hash`] gives it.
pub fn hash_of_flat(flat: &BTreeMap<String, String>) -> String {
    let text: String = flat.iter().map(|(k, v)| format!("{k}={v}\n")).collect();
    fnv1a_hex(text.as_bytes())
}

/// The keys whose values differ between two flattened configurations, in key order.
pub fn differences(
    trained: &BTreeMap<String, String>,
    now: &BTreeMap<String, String>,
) -> Vec<KeyDifference> {
    let keys: std::collections::BTreeSet<&String> = trained.keys().chain(now.keys()).collect();
    keys.into_iter()
        .filter(|k| trained.get(*k) != now.get(*k))
        .map(|k| KeyDifference {
            key: k.clone(),
            trained: trained.get(k).cloned(),
            now: now.get(k).cloned(),
        })
        .collect()
}

/// One key whose value differs between the training configuration and another one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyDifference {
    /// The dotted key.
    pub key: String,
    /// Its value in training (`None`: absent).
    pub trained: Option<String>,
    /// Its value now (`None`: absent).
    pub now: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_published_vectors() {
        // Test vectors of the FNV reference (http://www.isthe.com/chongo/tech/comp/fnv/).
        assert_eq!(fnv1a(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x85944171f73967e8);
    }
}
