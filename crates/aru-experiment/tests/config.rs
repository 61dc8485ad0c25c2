//! The configuration: defaults declared once, every problem reported with its origin and
//! line, rules across keys, one value per `--set`.

use aru_experiment::load::parse_value;
use aru_experiment::{Builder, DEFAULT_TOML, Origin, load};
use aru_radio::Environment;
use aru_rl::learn::{DEFAULT_ALPHA, DEFAULT_DELTA, DEFAULT_EPSILON, DEFAULT_GAMMA, DEFAULT_WINDOW};
use aru_rl::{Algorithm, LearnConfig};
use aru_uav::energy::PowerModel;
use aru_uav::grid::GridSpec;
use aru_uav::scene::SceneSpec;
use aru_uav::updown::UpDownSpec;

fn problems(files: &[(&str, &str)], sets: &[&str]) -> Vec<String> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match load(files, &sets) {
        Ok(_) => Vec::new(),
        Err(e) => e.problems.iter().map(|p| p.to_string()).collect(),
    }
}

#[test]
fn the_embedded_defaults_are_the_libraries_paper_values() {
    let v = load(&[], &[]).expect("the defaults load and check");
    let h = v.spec().uav.altitude_m;
    assert_eq!(v.scene_spec(), SceneSpec::paper());
    assert_eq!(v.grid_spec(), GridSpec::paper(h));
    assert_eq!(v.updown_spec(), UpDownSpec::paper(h));
    assert_eq!(v.power_model(), PowerModel::default());
    assert_eq!(v.spec().radio.custom, Environment::TABLE_I);
    let rl = &v.spec().rl;
    let mut table_i = LearnConfig::new(Algorithm::QLearning, rl.episodes);
    table_i.max_steps = 100;
    assert_eq!(
        v.learn_config(Algorithm::QLearning, rl.episodes, 100),
        table_i
    );
    assert_eq!(
        (rl.alpha, rl.gamma, rl.epsilon, rl.window, rl.delta),
        (
            DEFAULT_ALPHA,
            DEFAULT_GAMMA,
            DEFAULT_EPSILON,
            DEFAULT_WINDOW,
            DEFAULT_DELTA
        )
    );
}

#[test]
fn a_printed_configuration_loads_back_unchanged() {
    let v = load(&[], &["grid.cells_x=7".into(), "rl.algo=sarsa".into()]).unwrap();
    let text = v.to_toml();
    let w = load(&[("printed.toml", &text)], &[]).unwrap();
    assert_eq!(v, w);
    // The commented defaults themselves.
    assert_eq!(
        load(&[("d.toml", DEFAULT_TOML)], &[]).unwrap(),
        load(&[], &[]).unwrap()
    );
}

#[test]
fn every_problem_is_reported_with_its_file_and_line() {
    let text =
        "[uav]\naltitude_m = 250.0\nspeed_mps = \"fast\"\nbogus = 1\n\n[grid]\nmetric = \"loss\"\n";
    let p = problems(&[("my.toml", text)], &["rl.gamma=2", "grid.cells_x=-3"]);
    let joined = p.join("\n");
    assert_eq!(p.len(), 6, "{joined}");
    for want in [
        "`uav.bogus` (set in my.toml line 4): unknown key `bogus` in [uav]",
        "`uav.speed_mps` (set in my.toml line 3): must be a number, found string \"fast\"",
        "`grid.metric` (set in my.toml line 7): `loss` is not one of: access-pl",
        "`grid.cells_x` (set in --set grid.cells_x=-3): must be an integer >= 0",
        "`uav.altitude_m` (set in my.toml line 2): 250 is out of range; allowed [100, 200] m",
        "`rl.gamma` (set in --set rl.gamma=2): 2 is out of range; allowed [0, 1]",
    ] {
        assert!(joined.contains(want), "missing `{want}` in\n{joined}");
    }
}

#[test]
fn lines_come_from_the_parser_for_dotted_keys_and_inline_tables() {
    // A text scan for `key =` under `[section]` finds neither of these.
    let text = "# comment\nuav.altitude_m = 99.0\ngrid = { cells_x = 1, cells_y = 5 }\n";
    let p = problems(&[("d.toml", text)], &[]).join("\n");
    assert!(p.contains("`uav.altitude_m` (set in d.toml line 2)"), "{p}");
    assert!(p.contains("`grid.cells_x` (set in d.toml line 3)"), "{p}");
    let p = problems(&[("s.toml", "[uav\nx = 1\n")], &[]).join("\n");
    assert!(
        p.contains("s.toml line 1") && p.contains("not valid TOML"),
        "{p}"
    );
}

#[test]
fn rules_across_keys() {
    for (sets, want) in [
        (&["area.subregion_x_m=500"][..], "area.subregion_x_m"),
        (&["grid.goal=[0,0]"][..], "grid.start's cell"),
        (&["uav.min_altitude_m=160"][..], "`uav.altitude_m`"),
        (
            &["grid.altitude_levels_m=[90.0, 150.0]"][..],
            "grid.altitude_levels_m",
        ),
        (
            &["towers.array_rows=64", "towers.array_cols=32"][..],
            "at most 1024",
        ),
        (&["nodes.antennas=3"][..], "zero-forcing"),
        (&["radio.environment_map=[\"urban\"]"][..], "25 sub-regions"),
        (&["uav.speed_mps=200"][..], "energy.u_tip_mps"),
        (&["map.resolution_m=0.01"][..], "25 million points"),
    ] {
        let p = problems(&[], sets).join("\n");
        assert!(p.contains(want), "{sets:?}: `{want}` missing in {p}");
    }
}

#[test]
fn unknown_keys_suggest_the_nearest() {
    let p = load(&[], &["uav.altitud_m=120".into()]).unwrap_err();
    assert_eq!(p.hint(), Some("did you mean `uav.altitude_m`?"));
    let p = load(&[], &["uva.altitude_m=120".into()]).unwrap_err();
    assert!(p.to_string().contains("unknown section `uva`"), "{p}");
    assert_eq!(p.hint(), Some("did you mean `uav.altitude_m`?"));
}

#[test]
fn a_set_value_is_one_toml_value() {
    assert_eq!(parse_value("3"), Ok(toml::Value::Integer(3)));
    assert_eq!(parse_value("sinr"), Ok(toml::Value::String("sinr".into())));
    assert_eq!(
        parse_value("16qam"),
        Ok(toml::Value::String("16qam".into()))
    );
    assert_eq!(
        parse_value("[1.0, 2]"),
        Ok(toml::Value::Array(vec![
            toml::Value::Float(1.0),
            toml::Value::Integer(2)
        ]))
    );
    assert!(
        parse_value("\"sinr\"\ngrid.cells_x = 9").is_err(),
        "a line break"
    );
    assert!(parse_value("1 2").is_err(), "two values");
    assert!(parse_value("").is_err());
    let p = problems(&[], &["grid.metric=\"sinr\"\ngrid.cells_x=9"]).join("\n");
    assert!(p.contains("line break"), "{p}");
}

#[test]
fn flags_are_named_as_origins() {
    let mut b = Builder::new();
    b.set(
        "rl.episodes",
        toml::Value::Integer(0),
        Origin::other("--episodes 0"),
    );
    let e = b.build().unwrap_err().to_string();
    assert!(
        e.contains("(set in --episodes 0)") && e.contains("allowed 1 to"),
        "{e}"
    );
}

#[test]
fn evaluation_and_study_counts_are_checked() {
    // Zero flights per evaluation, an absurd evaluation count, and the study's new keys out
    // of range: each named with its allowed range, all at once.
    let p = problems(
        &[],
        &[
            "rl.eval_episodes=0",
            "rl.eval_every=1000000000",
            "reproduce.tuned_episodes=0",
            "reproduce.table_i_grid_sizes=[1]",
        ],
    )
    .join("\n");
    for key in [
        "rl.eval_episodes",
        "rl.eval_every",
        "reproduce.tuned_episodes",
        "reproduce.table_i_grid_sizes",
    ] {
        assert!(p.contains(key), "{key} not refused: {p}");
    }
    assert!(p.contains("allowed"), "{p}");
    // 0 means no evaluation and is allowed.
    assert!(problems(&[], &["rl.eval_every=0"]).is_empty());
}
