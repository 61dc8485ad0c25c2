//! `grid.hover_action` (issue 25): off by default (the paper's action set), a boolean named in
//! its error, and on it gives the gridworld its fifth (2-D) or seventh (3-D) action.

use aru_config::load;

fn problems(sets: &[&str]) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match load(&[], &sets) {
        Ok(_) => String::new(),
        Err(e) => e
            .problems
            .iter()
            .map(|p| p.to_string())
            .collect::<Vec<_>>()
            .join("\n"),
    }
}

#[test]
fn hover_action_is_off_by_default_and_adds_one_action() {
    let v = load(&[], &[]).unwrap();
    assert!(!v.grid_spec().hover_action);
    assert_eq!(v.grid_spec().states_actions(), (25, 4));
    let v = load(&[], &["grid.hover_action=true".into()]).unwrap();
    assert!(v.grid_spec().hover_action);
    assert_eq!(v.grid_spec().states_actions(), (25, 5));
    let v = load(
        &[],
        &[
            "grid.hover_action=true".into(),
            "grid.altitude_levels_m=[100.0, 150.0]".into(),
        ],
    )
    .unwrap();
    assert_eq!(v.grid_spec().states_actions(), (50, 7));
}

#[test]
fn a_hover_action_that_is_not_a_boolean_is_refused_naming_the_key() {
    for bad in ["grid.hover_action=1", "grid.hover_action=\"yes\""] {
        let p = problems(&[bad]);
        assert!(
            p.contains("grid.hover_action") && p.contains("true or false"),
            "{bad}: {p}"
        );
    }
    let p = problems(&["grid.hover_actions=true"]);
    assert!(p.contains("grid.hover_action"), "the nearest key: {p}");
}
