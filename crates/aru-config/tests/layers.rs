//! The configuration: defaults declared once, every problem reported with its origin and
//! line, rules across keys, one value per `--set`.

use aru_config::parse_value;
use aru_config::{Builder, DEFAULT_TOML, Origin, load};
use aru_radio::Environment;
use aru_radio::{A2gModel, LosModel};
use aru_rl::learn::{DEFAULT_ALPHA, DEFAULT_DELTA, DEFAULT_EPSILON, DEFAULT_WINDOW};
use aru_rl::{Algorithm, LearnConfig};
use aru_uav::reward::{Normalisation, RewardForm, RewardRule};
use aru_uav::scene::Metric;
use aru_uav::updown::Axis;

fn problems(files: &[(&str, &str)], sets: &[&str]) -> Vec<String> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match load(files, &sets) {
        Ok(_) => Vec::new(),
        Err(e) => e.problems.iter().map(|p| p.to_string()).collect(),
    }
}

#[test]
fn the_embedded_defaults_are_the_papers_values_or_the_stated_departures() {
    let v = load(&[], &[]).expect("the defaults load and check");
    let h = v.spec().uav.altitude_m;
    assert_eq!(h, 150.0);
    // Table I's environment at 6 GHz with the corrected LoS probability, both links.
    let table_i = A2gModel::new(Environment::TABLE_I, 6e9, LosModel::Corrected);
    let sc = v.scene_spec();
    assert_eq!((sc.access, sc.fronthaul), (table_i, table_i));
    assert!(sc.access_by_subregion.is_empty());
    assert_eq!(
        (
            sc.bandwidth_hz,
            sc.noise_figure_db,
            sc.node_tx_power_dbm,
            sc.uav_tx_power_dbm
        ),
        (10e6, 7.0, 20.0, 24.0)
    );
    // Departures (docs/model.md §3, §6): orthogonal access, so that the relay can bind.
    assert_eq!(
        sc.access_interference,
        aru_uav::scene::AccessInterference::Orthogonal
    );
    assert_eq!(sc.tower_antennas, 100);
    assert_eq!((sc.layout.x_m, sc.layout.subregion_x_m), (400.0, 80.0));
    assert_eq!(sc.layout.towers_xy_m, vec![[0.0, 400.0]]);
    // Scenario 1: 5 x 5 from (0, 0) to (4, 4), the paper's in-cell offset of 40 m; departures:
    // the linear reward of the end-to-end rate over min-max (weight 0.5), the markov rule with
    // energy weight 1, a crash at the step limit.
    let g = v.grid_spec();
    assert_eq!(
        (g.cells_x, g.cells_y, g.start, g.goal),
        (5, 5, [0, 0], [4, 4])
    );
    assert_eq!(
        (g.metric, g.reward, g.normalisation, g.rule),
        (
            Metric::E2eRate,
            RewardForm::Linear,
            Normalisation::MinMax,
            RewardRule::Markov
        )
    );
    assert_eq!(
        (g.link_weight, g.crash_penalty, g.quadrature),
        (0.5, aru_uav::grid::CrashPenalty::AUTO, 64)
    );
    assert_eq!(
        (g.energy_weight, g.landing_bonus, g.serve_offset_m),
        (1.0, 0.0, 40.0)
    );
    assert_eq!((g.altitudes_m.clone(), g.speed_mps), (vec![h], 20.0));
    // Scenario 2: 9 columns x 5 rows, A in row 0, B in row 4, wind 0.1, bonus 1.
    let u = v.updown_spec();
    assert_eq!((u.cells_x, u.cells_y, u.start, u.goal), (9, 5, 0, 4));
    assert_eq!(
        (u.p_slip, u.landing_bonus, u.axis),
        (0.1, 1.0, Axis::Lateral)
    );
    // Zeng, Xu and Zhang's rotary-wing parameters.
    let p = v.power_model();
    assert_eq!(
        (
            p.p0_w,
            p.pi_w,
            p.u_tip_mps,
            p.v0_mps,
            p.d0,
            p.rho_kg_m3,
            p.solidity,
            p.rotor_area_m2
        ),
        (79.86, 88.63, 120.0, 4.03, 0.6, 1.225, 0.05, 0.503)
    );
    assert_eq!(v.spec().radio.custom, Environment::TABLE_I);
    let rl = &v.spec().rl;
    let mut table_i = LearnConfig::new(Algorithm::QLearning, rl.episodes);
    table_i.max_steps = 100;
    // Departure: gamma = 1 (Table I's 0.8 is aru reproduce's Table I parts').
    table_i.gamma = 1.0;
    assert_eq!(
        v.learn_config(Algorithm::QLearning, rl.episodes, 100),
        table_i
    );
    assert_eq!(
        (rl.alpha, rl.gamma, rl.epsilon, rl.window, rl.delta),
        (
            DEFAULT_ALPHA,
            1.0,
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
fn a_uav_without_propulsion_power_is_refused_naming_the_key() {
    // Issue 23 row 14: it used to fail late, "reward NaN", naming no key.
    let p = problems(
        &[],
        &["energy.p0_w=0.0", "energy.pi_w=0.0", "energy.d0=0.0"],
    )
    .join("\n");
    assert!(
        p.contains("energy.p0_w") && p.contains("must be positive"),
        "{p}"
    );
}
