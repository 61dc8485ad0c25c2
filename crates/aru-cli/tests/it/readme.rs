//! The README's MIMO-link examples run as written: every `cargo run --release -- …` line of a
//! `sh` block that runs `aru link` or maps the fronthaul rate is run with the built binary in
//! a temporary directory, and what it says it writes is there.

use super::common::*;

/// The README's example commands that this test runs, as argument lists (comments removed).
fn examples() -> Vec<Vec<String>> {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md"))
        .expect("README.md");
    let mut out = Vec::new();
    let mut in_sh = false;
    for line in readme.lines() {
        let t = line.trim();
        if t.starts_with("```") {
            in_sh = t == "```sh";
            continue;
        }
        let Some(rest) = t.strip_prefix("cargo run --release -- ").filter(|_| in_sh) else {
            continue;
        };
        let cmd = rest.split(" #").next().unwrap_or(rest);
        let args: Vec<String> = cmd.split_whitespace().map(str::to_string).collect();
        let is_link = args.first().is_some_and(|a| a == "link");
        let is_fronthaul_map =
            args.first().is_some_and(|a| a == "map") && args.iter().any(|a| a == "fronthaul-rate");
        if is_link || is_fronthaul_map {
            out.push(args);
        }
    }
    out
}

#[test]
fn the_readme_link_examples_run_as_written() {
    let cmds = examples();
    // The README shows capacity, two receiver studies and the fronthaul-rate map.
    assert!(cmds.len() >= 4, "{cmds:?}");
    assert!(cmds.iter().any(|c| c[..2] == ["link", "capacity"]));
    assert!(cmds.iter().any(|c| c[..2] == ["link", "ber"]));
    let d = tmp();
    for args in &cmds {
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        let stdout = ok(d.path(), &argv);
        match args.iter().position(|a| a == "--out") {
            Some(i) => {
                let dir = d.path().join(&args[i + 1]);
                assert!(dir.join("summary.json").is_file(), "{args:?}");
                if args[0] == "link" {
                    for f in ["ber.csv", "streams.csv", "ber.png", "rates.png"] {
                        assert!(dir.join(f).is_file(), "{args:?}: {f}");
                    }
                } else {
                    assert!(dir.join("map.png").is_file(), "{args:?}");
                }
            }
            None => {
                let v: serde_json::Value =
                    serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{args:?}: {e}"));
                assert!(v["rows"].is_array(), "{args:?}");
            }
        }
    }
}
