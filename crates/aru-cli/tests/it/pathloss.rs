//! Integration tests of `aru pathloss` and the configuration layers.

use super::common::*;
use serde_json::Value;

fn json(s: &str) -> Value {
    serde_json::from_str(s).expect("stdout is JSON")
}

#[test]
fn pathloss_prints_every_field_and_the_hand_value() {
    let d = tmp();
    let out = json(&ok(
        d.path(),
        &["pathloss", "--uav", "0,0,150", "--ground", "150,0,0"],
    ));
    for k in [
        "distance_m",
        "horizontal_m",
        "elevation_deg",
        "p_los",
        "fspl_db",
        "path_loss_db",
    ] {
        assert!(out[k].is_number(), "{k} missing: {out}");
    }
    // 6 GHz, d = 212.13 m, theta = 45 deg, Table I: FSPL 94.5429 dB + excess 1.86058 dB.
    assert!((out["elevation_deg"].as_f64().unwrap() - 45.0).abs() < 1e-9);
    assert!(
        (out["path_loss_db"].as_f64().unwrap() - 96.4035).abs() < 2e-3,
        "{out}"
    );
}

#[test]
fn pathloss_flags_change_the_result() {
    let d = tmp();
    let base = json(&ok(
        d.path(),
        &["pathloss", "--uav", "100,0,120", "--ground", "0,0,1.5"],
    ));
    let hr = json(&ok(
        d.path(),
        &[
            "pathloss",
            "--uav",
            "100,0,120",
            "--ground",
            "0,0,1.5",
            "--env",
            "highrise-urban",
        ],
    ));
    assert!(hr["p_los"].as_f64() < base["p_los"].as_f64());
    let f1 = json(&ok(
        d.path(),
        &[
            "pathloss",
            "--uav",
            "100,0,120",
            "--ground",
            "0,0,1.5",
            "--fc-hz",
            "1e9",
        ],
    ));
    let dfs = base["fspl_db"].as_f64().unwrap() - f1["fspl_db"].as_f64().unwrap();
    assert!((dfs - 20.0 * 6f64.log10()).abs() < 1e-9, "{dfs}");
    let lit = json(&ok(
        d.path(),
        &[
            "pathloss",
            "--uav",
            "100,0,120",
            "--ground",
            "0,0,1.5",
            "--literal",
        ],
    ));
    assert!(
        lit["p_los"].as_f64().unwrap() > 0.999,
        "paper-literal is ~1: {lit}"
    );
}

#[test]
fn pathloss_reads_config_file_and_set() {
    let d = tmp();
    std::fs::write(
        d.path().join("c.toml"),
        "[radio]\nfc_hz = 2.0e9\naccess_environment = \"suburban\"\n",
    )
    .unwrap();
    let a = json(&ok(
        d.path(),
        &[
            "--config", "c.toml", "pathloss", "--uav", "0,0,100", "--ground", "50,0,0",
        ],
    ));
    let b = json(&ok(
        d.path(),
        &[
            "pathloss",
            "--uav",
            "0,0,100",
            "--ground",
            "50,0,0",
            "--set",
            "radio.fc_hz=2e9",
            "--set",
            "radio.access_environment=suburban",
        ],
    ));
    assert_eq!(a, b);
    let c = json(&ok(
        d.path(),
        &["pathloss", "--uav", "0,0,100", "--ground", "50,0,0"],
    ));
    assert_ne!(a, c);
}

#[test]
fn pathloss_refuses_bad_input() {
    let d = tmp();
    let e = fails(d.path(), &["pathloss", "--uav", "0,0", "--ground", "0,0,0"]);
    assert!(e.contains("--uav") && e.contains("X,Y,Z"), "{e}");
    let e = fails(
        d.path(),
        &["pathloss", "--uav", "0,nan,100", "--ground", "0,0,0"],
    );
    assert!(e.contains("finite"), "{e}");
    let e = fails(
        d.path(),
        &[
            "pathloss", "--uav", "0,0,100", "--ground", "0,0,0", "--env", "moon",
        ],
    );
    assert!(
        e.contains("--env") && e.contains("hint:") && e.contains("suburban"),
        "{e}"
    );
    let e = fails(
        d.path(),
        &[
            "pathloss", "--uav", "0,0,100", "--ground", "0,0,0", "--fc-hz", "-3",
        ],
    );
    assert!(e.contains("--fc-hz"), "{e}");
    let e = fails(
        d.path(),
        &["pathloss", "--uav", "0,0,1", "--ground", "0,0,5"],
    );
    assert!(e.contains("above"), "{e}");
}

#[test]
fn config_default_loads_back_unchanged() {
    let d = tmp();
    let printed = ok(d.path(), &["config", "default"]);
    std::fs::write(d.path().join("d.toml"), &printed).unwrap();
    let shown_default = ok(d.path(), &["config", "show"]);
    let shown_loaded = ok(d.path(), &["--config", "d.toml", "config", "show"]);
    assert_eq!(shown_default, shown_loaded);
    // `show` output itself loads back unchanged too.
    std::fs::write(d.path().join("s.toml"), &shown_loaded).unwrap();
    assert_eq!(
        ok(d.path(), &["--config", "s.toml", "config", "show"]),
        shown_loaded
    );
}

/// A refused configuration: the file to write (name, text), the flags, what the error names.
type Case<'a> = (Option<(&'a str, &'a str)>, &'a [&'a str], &'a [&'a str]);

#[test]
fn config_refusals_name_key_file_and_line() {
    let d = tmp();
    let p = d.path();
    // (file written or None, arguments, what the one-line error must name)
    let cases: &[Case] = &[
        (
            Some(("unknown.toml", "[uav]\nspeed_mps = 20.0\naltitude = 3\n")),
            &["--config", "unknown.toml"],
            &["uav.altitude", "unknown.toml line 3", "hint:"],
        ),
        (
            Some(("type.toml", "[uav]\n\nspeed_mps = \"fast\"\n")),
            &["--config", "type.toml"],
            &["uav.speed_mps", "type.toml line 3", "must be a number"],
        ),
        (
            Some(("range.toml", "[uav]\naltitude_m = 250.0\n")),
            &["--config", "range.toml"],
            &["uav.altitude_m", "range.toml line 2", "allowed [100, 200]"],
        ),
        (
            Some(("syntax.toml", "[uav\nx = 1\n")),
            &["--config", "syntax.toml"],
            &["syntax.toml", "line 1"],
        ),
        (None, &["--config", "missing.toml"], &["missing.toml"]),
        (
            Some(("section.toml", "[uva]\nx = 1\n")),
            &["--config", "section.toml"],
            &["`uva`", "allowed sections"],
        ),
        (
            None,
            &["--set", "radio.los_model=wrong"],
            &["radio.los_model", "paper-literal"],
        ),
        (
            None,
            &["--set", "area.subregion_x_m=70"],
            &["area.subregion_x_m", "whole sub-regions"],
        ),
        (
            None,
            &["--set", "radio.environment_map=[\"urban\"]"],
            &["radio.environment_map", "25 sub-regions"],
        ),
        (None, &["--set", "uav.altitude_m"], &["section.key=value"]),
    ];
    for (file, args, wants) in cases {
        if let Some((name, text)) = file {
            std::fs::write(p.join(name), text).unwrap();
        }
        let mut all: Vec<&str> = args.to_vec();
        all.extend(["config", "show"]);
        let e = fails(p, &all);
        for w in *wants {
            assert!(e.contains(w), "{args:?}: `{w}` missing in {e}");
        }
        // Every error is one line (plus an optional hint line).
        for line in e.lines() {
            assert!(
                line.starts_with("error:") || line.starts_with("hint:"),
                "{e}"
            );
        }
    }
}

/// `aru ... | head`: a closed standard output ends the program quietly with success, as
/// other Unix tools do, instead of `error: cannot write to stdout: Broken pipe`.
#[test]
fn a_closed_stdout_ends_quietly() {
    for args in [&["config", "default"][..], &["energy"][..]] {
        let (reader, writer) = std::io::pipe().expect("a pipe");
        drop(reader);
        let child = std::process::Command::new(env!("CARGO_BIN_EXE_aru"))
            .args(args)
            .stdout(writer)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("aru starts");
        let out = child.wait_with_output().expect("aru ends");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {:?} {stderr}", out.status);
        assert!(stderr.is_empty(), "{args:?}: {stderr}");
    }
}
