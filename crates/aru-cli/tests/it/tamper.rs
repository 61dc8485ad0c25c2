//! Records and tables edited after the fact (issue 23 row 12): a sweep record whose values,
//! seed or format contradict its run id, and a saved table whose recorded configuration was
//! removed or whose hash no longer matches it, are refused by name.

use super::common::*;

const SPEC: &str = "seed = 3\nseeds = 2\nset = [\"rl.episodes=40\", \"rl.eval_every=0\"]\n\
[[axis]]\nkey = \"grid.cells_x\"\nvalues = [3, 4]\n";

fn edit_first_record(dir: &std::path::Path, f: impl Fn(&mut serde_json::Value)) {
    let rec = std::fs::read_dir(dir.join("S/runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .min()
        .unwrap();
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&rec).unwrap()).unwrap();
    f(&mut v);
    std::fs::write(&rec, serde_json::to_string(&v).unwrap()).unwrap();
}

#[test]
fn records_that_contradict_their_run_id_are_refused_by_merge() {
    let d = tmp();
    let p = d.path();
    std::fs::write(p.join("s.toml"), SPEC).unwrap();
    ok(p, &["sweep", "run", "s.toml", "--out", "S"]);
    ok(p, &["sweep", "merge", "S", "--out", "m.csv"]);
    for (edit, want) in [
        (
            Box::new(|v: &mut serde_json::Value| v["values"][0] = 9.into())
                as Box<dyn Fn(&mut serde_json::Value)>,
            "holds the values",
        ),
        (
            Box::new(|v: &mut serde_json::Value| v["summary"]["seed"] = 77.into()),
            "seed 77",
        ),
        (
            Box::new(|v: &mut serde_json::Value| v["format"] = 1.into()),
            "a record of format 1",
        ),
    ] {
        let d2 = tmp();
        let q = d2.path();
        std::fs::write(q.join("s.toml"), SPEC).unwrap();
        ok(q, &["sweep", "run", "s.toml", "--out", "S"]);
        edit_first_record(q, edit);
        let e = fails(q, &["sweep", "merge", "S", "--out", "m.csv"]);
        assert!(e.contains(want), "{want}: {e}");
        assert!(!q.join("m.csv").exists());
    }
}

#[test]
fn a_saved_table_without_its_configuration_or_with_a_wrong_hash_is_refused() {
    let d = tmp();
    let p = d.path();
    ok(p, &["train", "--episodes", "30", "--out", "r"]);
    ok(p, &["eval", "--q", "r/q_table.json"]);
    let path = p.join("r/q_table.json");
    let orig: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    // The recorded configuration removed from a format-2 table.
    let mut v = orig.clone();
    v.as_object_mut().unwrap().remove("config");
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
    let e = fails(p, &["eval", "--q", "r/q_table.json"]);
    assert!(e.contains("records no training configuration"), "{e}");
    // The hash no longer that of the recorded configuration.
    let mut v = orig.clone();
    v["config_hash"] = "0000000000000000".into();
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
    let e = fails(p, &["eval", "--q", "r/q_table.json"]);
    assert!(e.contains("config_hash"), "{e}");
}

/// Rows 3-5: a spec too large to expand is refused before expanding; an axis on a key the
/// sweep sets is refused; another scene file under the same name is another sweep.
#[test]
fn sweep_identity_covers_the_scene_and_axes_cannot_move_what_the_sweep_sets() {
    let d = tmp();
    let p = d.path();
    // 2000 x 1000 points: refused at once.
    let big: Vec<String> = (0..2000).map(|i| i.to_string()).collect();
    let huge = format!(
        "seeds = 1\n[[axis]]\nkey = \"rl.episodes\"\nvalues = [{}]\n[[axis]]\nkey = \"grid.max_steps\"\nvalues = [{}]\n",
        big.join(","),
        big[..1000].join(",")
    );
    std::fs::write(p.join("huge.toml"), huge).unwrap();
    let t0 = std::time::Instant::now();
    let e = fails(p, &["sweep", "spec", "huge.toml"]);
    assert!(e.contains("more than 100000 points"), "{e}");
    assert!(t0.elapsed().as_secs_f64() < 5.0);
    for (key, values) in [
        ("rl.seed", "[1, 2]"),
        ("scene.file", "[\"a.geojson\", \"b.geojson\"]"),
    ] {
        std::fs::write(
            p.join("ax.toml"),
            format!("seeds = 1\n[[axis]]\nkey = \"{key}\"\nvalues = {values}\n"),
        )
        .unwrap();
        let e = fails(p, &["sweep", "spec", "ax.toml"]);
        assert!(e.contains(&format!("key `{key}` cannot be an axis")), "{e}");
    }
    // The same spec over a scene file whose bytes changed is another sweep.
    let city = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/scenes/city.geojson"
    );
    let text = std::fs::read_to_string(city).unwrap();
    std::fs::write(p.join("city.geojson"), &text).unwrap();
    std::fs::write(
        p.join("s.toml"),
        "seeds = 1\nset = [\"rl.episodes=20\", \"rl.eval_every=0\", \"scene.file=\\\"city.geojson\\\"\", \"grid.cells_x=5\", \"grid.cells_y=5\"]\n[[axis]]\nkey = \"rl.algo\"\nvalues = [\"q-learning\", \"mdp\"]\n",
    )
    .unwrap();
    ok(p, &["sweep", "run", "s.toml", "--out", "S"]);
    let edited = text.replacen("\"height_m\": ", "\"height_m\": 1", 1);
    assert_ne!(edited, text);
    std::fs::write(p.join("city.geojson"), edited).unwrap();
    let e = fails(p, &["sweep", "run", "s.toml", "--out", "S"]);
    assert!(e.contains("not this spec's sweep"), "{e}");
}

/// Row 14: a sweep.toml edited only in a comment is named as edited, not as another sweep
/// with the same hash twice.
#[test]
fn a_hand_edited_sweep_toml_is_named_as_edited() {
    let d = tmp();
    let p = d.path();
    std::fs::write(p.join("s.toml"), SPEC).unwrap();
    ok(p, &["sweep", "run", "s.toml", "--out", "S"]);
    let path = p.join("S/sweep.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, format!("# my note\n{text}")).unwrap();
    let e = fails(p, &["sweep", "run", "s.toml", "--out", "S"]);
    assert!(e.contains("was edited by hand"), "{e}");
    assert!(e.contains("hint: restore it: aru sweep spec SPEC >"), "{e}");
}
