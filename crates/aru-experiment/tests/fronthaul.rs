//! The fronthaul rate that follows the UAV (`radio.fronthaul_model = "mimo-ergodic"`): the
//! scene's rate against direct Monte Carlo at off-node positions, its levels, and the
//! gridworld reading it per altitude level.

use aru_config::fronthaul::fronthaul_levels_m;
use aru_config::load;
use aru_experiment::World;
use aru_experiment::scene::{build_scene, fronthaul_map_spec};
use aru_mimo::capacity::{chunk_rng, fronthaul_ergodic_bps_hz};
use aru_mimo::fronthaul::best_tower;
use aru_rl::Env;
use aru_uav::scenario::Scenario;
use aru_uav::scenario::ScenarioKind;
use aru_uav::scene::Metric;

fn config(sets: &[&str]) -> aru_config::Valid {
    let mut all = vec!["radio.fronthaul_model=mimo-ergodic".to_string()];
    all.extend(sets.iter().map(|s| s.to_string()));
    load(&[], &all).expect("config")
}

/// The default map (40 m spacing, the level `uav.altitude_m` = 150 m, 2000 draws per node)
/// against direct Monte Carlo (20 000 draws) at positions off every node line, at the level
/// the UAV flies: within 4 combined standard errors plus the map's own interpolation bound,
/// and that bound under 3% of the rate (it says something). Also between two levels of a
/// three-level map, where the altitude term counts.
#[test]
fn the_scene_rate_matches_direct_monte_carlo_off_the_nodes() {
    for (sets, points) in [
        (
            vec![],
            vec![
                [13.0, 387.0, 150.0],
                [61.0, 333.0, 150.0],
                [137.0, 271.0, 150.0],
                [222.0, 222.0, 150.0],
                [301.0, 117.0, 150.0],
                [389.0, 11.0, 150.0],
            ],
        ),
        (
            vec!["mimo.fronthaul_altitudes_m=[100.0, 150.0, 200.0]"],
            vec![
                [61.0, 333.0, 131.0],
                [258.0, 342.0, 119.0],
                [199.0, 88.0, 177.0],
            ],
        ),
    ] {
        let v = config(&sets);
        let scene = build_scene(&v).expect("scene");
        let map = scene.fronthaul_map().expect("a map with mimo-ergodic");
        let spec = fronthaul_map_spec(&v, &scene);
        let mut direct_link = spec.link.clone();
        direct_link.trials = 20_000;
        for (k, p) in points.iter().enumerate() {
            let tower = best_tower(&spec.link, &spec.towers_m, *p);
            let direct = fronthaul_ergodic_bps_hz(
                &direct_link,
                *p,
                spec.towers_m[tower],
                &mut chunk_rng(99, k as u64),
            )
            .expect("direct Monte Carlo");
            let got = scene.fronthaul_rate_bps_hz(*p);
            assert_eq!(got, map.rate_bps_hz(*p));
            let (se, bound) = map.accuracy(*p);
            let tol = 4.0 * (se * se + direct.std_error * direct.std_error).sqrt() + bound;
            let diff = got - direct.mean;
            eprintln!(
                "{p:?}: scene {got:.4} direct {:.4} (se {:.4}) diff {diff:+.4} map se {se:.4} bound {bound:.4}",
                direct.mean, direct.std_error
            );
            assert!(diff.abs() <= tol, "{p:?}: {got} vs {direct:?}, tol {tol}");
            assert!(bound < 0.03 * got, "{p:?}: bound {bound} of {got}");
        }
    }
}

#[test]
fn the_levels_are_every_altitude_flown_unless_given() {
    let levels = |sets: &[&str]| fronthaul_levels_m(config(sets).spec());
    assert_eq!(levels(&[]), vec![150.0]);
    assert_eq!(levels(&["uav.altitude_m=120"]), vec![120.0]);
    assert_eq!(
        levels(&["grid.altitude_levels_m=[100.0, 150.0, 200.0]"]),
        vec![100.0, 150.0, 200.0]
    );
    assert_eq!(
        levels(&[
            "grid.altitude_levels_m=[100.0, 200.0]",
            "uav.altitude_m=130",
            "updown.axis=altitude",
            "updown.altitude_levels_m=[110.0, 200.0]"
        ]),
        vec![100.0, 110.0, 130.0, 200.0]
    );
    assert_eq!(
        levels(&["mimo.fronthaul_altitudes_m=[100.0, 200.0]"]),
        vec![100.0, 200.0]
    );
    // The map's shape: 400 m / 40 m = 10 cells, 11 nodes a side; 160 m spacing gives 4.
    let v = config(&["mimo.fronthaul_trials=10"]);
    let scene = build_scene(&v).unwrap();
    assert_eq!(scene.fronthaul_map().unwrap().shape(), (11, 11, 1));
    let v = config(&["mimo.fronthaul_trials=10", "mimo.fronthaul_spacing_m=150"]);
    let scene = build_scene(&v).unwrap();
    assert_eq!(scene.fronthaul_map().unwrap().shape(), (4, 4, 1));
    // Scalar: no map.
    let v = load(&[], &[]).unwrap();
    assert!(build_scene(&v).unwrap().fronthaul_map().is_none());
}

/// The 3-D gridworld with the fronthaul rate as its metric reads the map at its level: every
/// step's metric is the map's rate at the drawn position, whose altitude is a level, and
/// the expected metric differs between levels.
#[test]
fn the_gridworld_reads_the_map_per_altitude_level() {
    let v = config(&[
        "mimo.fronthaul_trials=200",
        "grid.altitude_levels_m=[100.0, 150.0, 200.0]",
        "grid.metric=fronthaul-rate",
    ]);
    let scene = build_scene(&v).unwrap();
    let levels = [100.0, 150.0, 200.0];
    assert_eq!(scene.fronthaul_map().unwrap().altitudes_m(), levels);
    let mut w = World::build(&v, ScenarioKind::Grid, &scene).unwrap();
    assert_eq!(w.metric(), Some(Metric::FronthaulRate));
    let mut rng = chunk_rng(5, 0);
    w.reset(&mut rng);
    let mut seen = [false; 3];
    for k in 0..400 {
        // Up, up, down x 4, up, up (actions 4 and 5 in 3-D; from the middle level this visits
        // all three), then the four lateral moves.
        let a = [4, 4, 5, 5, 5, 5, 4, 4, 0, 1, 2, 3][k % 12];
        let step = w.step(a, &mut rng);
        let p = w.position_m();
        let level = levels.iter().position(|h| *h == p[2]).expect("at a level");
        seen[level] = true;
        assert_eq!(w.last_metric(), scene.fronthaul_rate_bps_hz(p));
        if step.terminated || step.truncated {
            w.reset(&mut rng);
        }
    }
    assert_eq!(seen, [true; 3]);
    // The expected metric of the start cell at each level: different rates.
    let m = w.expected_metric();
    let cells = m.len() / 3;
    assert!(m[0] != m[cells] && m[cells] != m[2 * cells], "{m:?}");
}

/// A map that would take far too long is refused before any work, naming the keys, with the
/// estimate; the levels must cover every altitude flown.
#[test]
fn oversized_or_short_maps_are_refused_up_front() {
    let problems = |sets: &[&str]| -> String {
        let mut all = vec!["radio.fronthaul_model=mimo-ergodic".to_string()];
        all.extend(sets.iter().map(|s| s.to_string()));
        match load(&[], &all) {
            Ok(_) => String::new(),
            Err(e) => e
                .problems
                .iter()
                .map(|p| p.to_string())
                .collect::<Vec<_>>()
                .join("\n"),
        }
    };
    // 401 x 401 nodes x 2000 draws = 3.2e8 draws.
    let e = problems(&["mimo.fronthaul_spacing_m=1"]);
    assert!(
        e.contains("mimo.fronthaul_spacing_m")
            && e.contains("mimo.fronthaul_trials")
            && e.contains("401 x 401 nodes")
            && e.contains("3.2e8 channel draws")
            && e.contains("about 80 min of one core"),
        "{e}"
    );
    // The same map with few draws is fine; the scalar model ignores the map's size.
    assert_eq!(
        problems(&["mimo.fronthaul_spacing_m=1", "mimo.fronthaul_trials=20"]),
        ""
    );
    assert!(
        load(&[], &["mimo.fronthaul_spacing_m=1".to_string()]).is_ok(),
        "scalar: no map"
    );
    let e = problems(&["mimo.fronthaul_altitudes_m=[100.0, 140.0]"]);
    assert!(
        e.contains("mimo.fronthaul_altitudes_m") && e.contains("150 m"),
        "{e}"
    );
    let e = problems(&["mimo.fronthaul_altitudes_m=[150.0, 120.0]"]);
    assert!(e.contains("strictly increasing"), "{e}");
    let e = problems(&["mimo.fronthaul_altitudes_m=[150.0, 250.0]"]);
    assert!(e.contains("entry 1") && e.contains("[100, 200]"), "{e}");
    let e = problems(&["mimo.fronthaul_spacing_m=0.5"]);
    assert!(
        e.contains("mimo.fronthaul_spacing_m") && e.contains("[1, "),
        "{e}"
    );
}
