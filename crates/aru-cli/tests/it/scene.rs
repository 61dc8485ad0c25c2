//! Scene files through the CLI (issue 14): the shipped examples run, the corridor's detour has
//! its hand-counted length with a zero gap, relative paths resolve against the configuration
//! file, and broken files are refused with the file, the feature and the problem.

use super::common::*;

fn example(name: &str) -> String {
    format!(
        "{}/../../examples/scenes/{name}",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn the_corridor_detour_is_twelve_moves_and_dp_flies_it_exactly() {
    let t = tmp();
    let cfg = example("corridor.toml");
    ok(
        t.path(),
        &["train", "--config", &cfg, "--algo", "mdp", "--out", "out"],
    );
    let s = summary(&t.path().join("out"));
    let find = |k: &str| -> f64 {
        fn walk(v: &serde_json::Value, k: &str) -> Option<f64> {
            match v {
                serde_json::Value::Object(m) => m
                    .get(k)
                    .and_then(|x| x.as_f64())
                    .or_else(|| m.values().find_map(|x| walk(x, k))),
                _ => None,
            }
        }
        walk(&s, k).unwrap_or_else(|| panic!("{k} in {s}"))
    };
    assert_eq!(find("shortest_steps"), 12.0);
    assert_eq!(find("trajectory_steps"), 12.0);
    assert!(find("optimality_gap").abs() < 1e-9);
    // The trajectory never enters column 2 below row 4 (x in [160, 240], y < 320).
    let csv = std::fs::read_to_string(t.path().join("out/trajectory.csv")).unwrap();
    for line in csv.lines().skip(1) {
        let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert!(!(f[2] > 160.0 && f[2] < 240.0 && f[3] < 320.0), "{line}");
    }
}

#[test]
fn the_city_and_the_mask_map_and_train() {
    let t = tmp();
    ok(
        t.path(),
        &["map", "--config", &example("city.toml"), "--out", "city"],
    );
    assert!(t.path().join("city/map.png").exists());
    ok(
        t.path(),
        &[
            "train",
            "--config",
            &example("mask.toml"),
            "--algo",
            "mdp",
            "--set",
            "rl.gamma=0.99",
            "--out",
            "mask",
        ],
    );
    assert!(t.path().join("mask/trajectory.png").exists());
}

#[test]
fn a_relative_path_is_relative_to_the_config_file() {
    let t = tmp();
    std::fs::create_dir(t.path().join("sub")).unwrap();
    std::fs::copy(
        example("corridor.geojson"),
        t.path().join("sub/wall.geojson"),
    )
    .unwrap();
    std::fs::write(
        t.path().join("sub/c.toml"),
        "[scene]\nfile = \"wall.geojson\"\n[grid]\ngoal = [4, 0]\n",
    )
    .unwrap();
    let shown = ok(t.path(), &["--config", "sub/c.toml", "config", "show"]);
    assert!(shown.contains("wall.geojson"), "{shown}");
    // From --set it is relative to the current directory.
    let e = fails(
        t.path(),
        &["--set", "scene.file=\"wall.geojson\"", "config", "show"],
    );
    assert!(e.contains("cannot read wall.geojson"), "{e}");
}

#[test]
fn broken_scene_files_are_refused_before_any_work() {
    let t = tmp();
    let cases: [(&str, &str, &[&str]); 4] = [
        (
            "bow.geojson",
            r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"kind":"no-fly"},"geometry":{"type":"Polygon","coordinates":[[[0,0],[100,100],[100,0],[0,100],[0,0]]]}}]}"#,
            &[
                "bow.geojson: feature 0: invalid polygon",
                "self-intersection",
                "hint:",
            ],
        ),
        (
            "kind.geojson",
            r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"kind":"lake"},"geometry":{"type":"Point","coordinates":[1,1]}}]}"#,
            &["feature 0: unknown kind \"lake\""],
        ),
        (
            "inside.geojson",
            r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"kind":"building","height_m":20},"geometry":{"type":"Polygon","coordinates":[[[10,10],[50,10],[50,50],[10,50],[10,10]]]}},{"type":"Feature","properties":{"kind":"cluster"},"geometry":{"type":"Point","coordinates":[20,20]}}]}"#,
            &["feature 1: the cluster at (20, 20) m lies inside the building of feature 0"],
        ),
        (
            "wall.geojson",
            r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"kind":"no-fly"},"geometry":{"type":"Polygon","coordinates":[[[160,0],[240,0],[240,400],[160,400],[160,0]]]}}]}"#,
            &["grid.goal", "cannot be reached from grid.start"],
        ),
    ];
    for (name, text, wants) in cases {
        std::fs::write(t.path().join(name), text).unwrap();
        let e = fails(
            t.path(),
            &[
                "--set",
                &format!("scene.file=\"{name}\""),
                "train",
                "--algo",
                "mdp",
                "--out",
                "o",
            ],
        );
        for w in wants {
            assert!(e.contains(w), "{name}: want {w:?} in {e}");
        }
        assert!(!t.path().join("o").exists(), "{name}: nothing written");
    }
}
