//! The study's settings, `[reproduce]`: outside the run configuration (editing them changes
//! no run's configuration or hash) and checked by the study, with their keys and origins.

use aru_config::{Builder, load};
use aru_study::params::ReproduceParams;

fn problems(sets: &[&str]) -> Vec<String> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match load(&[], &sets) {
        Ok(_) => Vec::new(),
        Err(e) => e.problems.iter().map(|p| p.to_string()).collect(),
    }
}

#[test]
fn evaluation_and_study_counts_are_checked() {
    // Zero flights per evaluation and an absurd evaluation count: each named with its allowed
    // range, all at once.
    let p = problems(&["rl.eval_episodes=0", "rl.eval_every=1000000000"]).join("\n");
    for key in ["rl.eval_episodes", "rl.eval_every"] {
        assert!(p.contains(key), "{key} not refused: {p}");
    }
    assert!(p.contains("allowed"), "{p}");
    // 0 means no evaluation and is allowed.
    assert!(problems(&["rl.eval_every=0"]).is_empty());
    // The study's settings are checked by the study, with their keys and origins.
    let mut b = Builder::new();
    b.set_arg("reproduce.tuned_episodes=0");
    b.set_arg("reproduce.table_i_grid_sizes=[1]");
    let e = b
        .section::<ReproduceParams>("reproduce")
        .unwrap_err()
        .to_string();
    for key in ["reproduce.tuned_episodes", "reproduce.table_i_grid_sizes"] {
        assert!(
            e.contains(&format!("config key `{key}` (set in --set {key}=")),
            "{e}"
        );
    }
}

#[test]
fn the_study_settings_are_outside_the_run_configuration() {
    // Editing [reproduce] changes neither the configuration, nor its hash, nor its TOML.
    let a = load(&[], &[]).unwrap();
    let b = load(&[], &["reproduce.seeds=3".into()]).unwrap();
    assert_eq!(a.hash(), b.hash());
    assert_eq!(a.to_toml(), b.to_toml());
    assert!(!a.to_toml().contains("[reproduce]"));
    assert!(a.flat().keys().all(|k| !k.starts_with("reproduce.")));
    // It is still a key of the layers: a misspelt one is refused with the nearest name.
    let p = problems(&["reproduce.sedes=3"]).join("\n");
    assert!(
        p.contains("did you mean `reproduce.seeds`?") || p.contains("unknown key `sedes`"),
        "{p}"
    );
    let mut bad = Builder::new();
    bad.set_arg("reproduce.seeds=-1");
    let e = bad
        .section::<ReproduceParams>("reproduce")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("reproduce.seeds") && e.contains("an integer >= 0"),
        "{e}"
    );
}
