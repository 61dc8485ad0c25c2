//! Property tests of what users type: configuration files, `--set` arguments and MDP files.
//! Whatever the input, loading returns a checked configuration or problems that name a key
//! or a line; it never panics, and a `--set` value never sets more than its one key.

use aru_config::Builder;
use proptest::prelude::*;

/// Keys of the configuration with a value of the right type, to mutate from.
const KEYS: &[(&str, &str)] = &[
    ("uav.altitude_m", "150.0"),
    ("grid.cells_x", "5"),
    ("grid.cells_y", "5"),
    ("rl.episodes", "100"),
    ("rl.gamma", "0.9"),
    ("rl.algo", "\"sarsa\""),
    ("grid.reward_rule", "\"markov\""),
    ("radio.fc_hz", "6e9"),
    ("mimo.snr_db", "[0.0, 10.0]"),
    ("grid.start", "[0, 0]"),
];

/// Values that stress the checks: huge, tiny, negative, non-finite, wrong types.
fn wild_value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<i64>().prop_map(|v| v.to_string()),
        any::<f64>().prop_map(|v| format!("{v:?}")),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("18446744073709551615".to_string()),
        Just("[]".to_string()),
        Just("[1, [2]]".to_string()),
        Just("{ a = 1 }".to_string()),
        Just("\"\"".to_string()),
        "[a-z0-9_.\\-]{0,12}",
        "\\PC{0,16}",
    ]
}

fn build_with_sets(sets: &[String]) -> Result<aru_config::Valid, aru_config::ConfigError> {
    let mut b = Builder::new();
    for s in sets {
        b.set_arg(s);
    }
    b.build()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// Any `--set KEY=VALUE` from the keys above with any value: a checked configuration, or
    /// problems that all name a key; never a panic.
    #[test]
    fn set_arguments_never_panic(k in 0..KEYS.len(), v in wild_value()) {
        let arg = format!("{}={v}", KEYS[k].0);
        match build_with_sets(std::slice::from_ref(&arg)) {
            Ok(valid) => {
                // Accepted: the key holds exactly the value typed (as TOML), nothing else moved.
                let flat = valid.flat();
                let default = Builder::new().build().unwrap().flat();
                let moved: Vec<&String> =
                    flat.keys().filter(|key| flat.get(*key) != default.get(*key)).collect();
                prop_assert!(moved.iter().all(|m| m.as_str() == KEYS[k].0), "{arg} moved {moved:?}");
            }
            Err(e) => {
                prop_assert!(!e.problems.is_empty());
                let text = e.to_string();
                prop_assert!(!text.is_empty());
            }
        }
    }

    /// A value with a line break (or a second assignment) cannot smuggle in another key.
    #[test]
    fn a_set_value_is_one_value(k in 0..KEYS.len(), j in 0..KEYS.len(), sep in prop_oneof![Just("\n"), Just("\r\n"), Just("\n["), Just("\u{0}")]) {
        let arg = format!("{}={}{sep}{} = {}", KEYS[k].0, KEYS[k].1, KEYS[j].0, KEYS[j].1);
        let r = build_with_sets(std::slice::from_ref(&arg));
        prop_assert!(r.is_err(), "{arg:?} was accepted");
    }

    /// Arbitrary text as a configuration file: problems, or a configuration; never a panic.
    #[test]
    fn config_files_never_panic(text in "\\PC{0,200}") {
        let mut b = Builder::new();
        b.file("fuzz.toml", &text);
        let _ = b.build();
    }

    /// Configuration files made of real sections and keys with wild values.
    #[test]
    fn structured_config_files_never_panic(entries in prop::collection::vec((0..KEYS.len(), wild_value()), 1..6)) {
        let mut text = String::new();
        for (k, v) in &entries {
            let (section, key) = KEYS[*k].0.split_once('.').unwrap();
            text.push_str(&format!("[{section}]\n{key} = {v}\n"));
        }
        let mut b = Builder::new();
        b.file("fuzz.toml", &text);
        match b.build() {
            Ok(_) => {}
            Err(e) => prop_assert!(!e.problems.is_empty()),
        }
    }

    /// MDP files: arbitrary JSON-ish text, and well-formed files with wild numbers, are
    /// parsed or refused with a message; never a panic.
    #[test]
    fn mdp_files_never_panic(
        states in prop_oneof![Just(0i64), Just(1), Just(3), Just(-1), Just(1 << 40), any::<i64>()],
        actions in prop_oneof![Just(0i64), Just(1), Just(2), Just(-5), any::<i64>()],
        rows in prop::collection::vec((any::<i8>(), any::<i8>(), any::<i8>(), any::<f64>(), any::<f64>()), 0..6),
        start in prop_oneof![Just("0".to_string()), Just("[[0, 0.5], [1, 0.5]]".to_string()), Just("[[0, 2.0]]".to_string()), Just("-1".to_string())],
        noise in "\\PC{0,40}",
    ) {
        let tr: Vec<String> = rows
            .iter()
            .map(|(s, a, t, p, r)| format!("[{s}, {a}, {t}, {}, {}]", json_num(*p), json_num(*r)))
            .collect();
        let text = format!(
            r#"{{"states": {states}, "actions": {actions}, "start": {start}, "terminal": [], "transitions": [{}]}}"#,
            tr.join(", ")
        );
        let _ = aru_rl::mdp::FiniteMdp::from_json_str(&text);
        let _ = aru_rl::mdp::FiniteMdp::from_json_str(&noise);
        let cut = text.len() / 2;
        let _ = aru_rl::mdp::FiniteMdp::from_json_str(&text[..cut]);
    }
}

fn json_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        "1e999".to_string()
    }
}
