//! Integration tests of `aru map`.

use super::common::*;
use serde_json::Value;

fn summary(dir: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn map_writes_csv_figures_and_summary() {
    let d = tmp();
    ok(
        d.path(),
        &[
            "map",
            "--metric",
            "access-pl",
            "--resolution-m",
            "10",
            "--out",
            "m",
        ],
    );
    let m = d.path().join("m");
    let csv = std::fs::read_to_string(m.join("map.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("x_m,y_m,value"));
    assert_eq!(lines.count(), 40 * 40);
    let png = std::fs::read(m.join("map.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let svg = std::fs::read_to_string(m.join("map.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("dB"));
    let s = summary(&m);
    assert_eq!(s["metric"], "access-pl");
    assert_eq!(s["altitude_m"], 150.0);
    let (min, max) = (s["min"].as_f64().unwrap(), s["max"].as_f64().unwrap());
    assert!(min < max && min > 80.0 && max < 150.0, "{s}");
    assert!(s["argmax"].as_array().unwrap().len() == 2);
    // The served cluster jumps at sub-region edges: access path loss is not convex-friendly.
    assert_eq!(s["nonconvex"], true);
    let w = &s["witness"];
    let (fp, fq, fm) = (
        w["f_p"].as_f64().unwrap(),
        w["f_q"].as_f64().unwrap(),
        w["f_mid"].as_f64().unwrap(),
    );
    assert!(fm < (fp + fq) / 2.0, "{w}");
    // The witness values are those of the map (negated, since path loss is minimised).
    let find = |p: &Value| {
        let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        csv.lines().skip(1).find_map(|l| {
            let v: Vec<f64> = l.split(',').map(|t| t.parse().unwrap()).collect();
            ((v[0] - x).abs() < 1e-9 && (v[1] - y).abs() < 1e-9).then_some(v[2])
        })
    };
    assert!((find(&w["p"]).unwrap() + fp).abs() < 1e-9);
    assert!((find(&w["q"]).unwrap() + fq).abs() < 1e-9);
}

#[test]
fn objective_map_and_altitude() {
    let d = tmp();
    ok(
        d.path(),
        &[
            "map",
            "--metric",
            "objective",
            "--resolution-m",
            "20",
            "--altitude-m",
            "120",
            "--out",
            "o",
        ],
    );
    let s = summary(&d.path().join("o"));
    assert_eq!(s["metric"], "objective");
    assert_eq!(s["altitude_m"], 120.0);
    assert_eq!(s["maximised"], "objective");
    assert_eq!(s["nonconvex"], true, "{s}");
    let w = &s["witness"];
    assert!(
        w["f_mid"].as_f64().unwrap()
            < (w["f_p"].as_f64().unwrap() + w["f_q"].as_f64().unwrap()) / 2.0
    );
}

#[test]
fn map_uses_config() {
    let d = tmp();
    std::fs::write(
        d.path().join("c.toml"),
        "[area]\nx_m = 400.0\ny_m = 240.0\n[towers]\npositions_m = [[0.0, 240.0]]\n[map]\nmetric = \"sinr\"\nresolution_m = 20.0\n",
    )
    .unwrap();
    ok(d.path(), &["--config", "c.toml", "map", "--out", "s"]);
    let s = summary(&d.path().join("s"));
    assert_eq!(s["metric"], "sinr");
    assert_eq!(s["points"], 20 * 12);
}

#[test]
fn map_refuses_bad_input_without_writing() {
    let d = tmp();
    let e = fails(d.path(), &["map", "--metric", "pl", "--out", "x"]);
    assert!(e.contains("--metric") && e.contains("access-pl"), "{e}");
    let e = fails(d.path(), &["map", "--altitude-m", "20", "--out", "x"]);
    assert!(
        e.contains("--altitude-m") && e.contains("[100, 200]"),
        "{e}"
    );
    let e = fails(d.path(), &["map", "--resolution-m", "0", "--out", "x"]);
    assert!(e.contains("--resolution-m"), "{e}");
    let e = fails(d.path(), &["map", "--resolution-m", "0.01", "--out", "x"]);
    assert!(e.contains("25 million"), "{e}");
    assert!(!d.path().join("x").exists(), "no output on refusal");
}

#[cfg(unix)]
#[test]
fn outputs_are_readable_files_and_no_temporaries_remain() {
    use std::os::unix::fs::PermissionsExt;
    let d = tmp();
    ok(d.path(), &["map", "--resolution-m", "20", "--out", "m"]);
    for e in std::fs::read_dir(d.path().join("m")).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        assert!(
            !name.starts_with(".aru-tmp-"),
            "temporary file left: {name}"
        );
        assert_eq!(
            e.metadata().unwrap().permissions().mode() & 0o777,
            0o644,
            "{name}"
        );
    }
}

/// `map.csv` as `(x, y, value)` rows.
fn rows(dir: &std::path::Path) -> Vec<[f64; 3]> {
    std::fs::read_to_string(dir.join("map.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|t| t.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// With the MIMO fronthaul, the rate follows the UAV: it changes inside one sub-region (a rate
/// per sub-region could not) and with the altitude, and the summary states the map behind it.
#[test]
fn mimo_fronthaul_rate_changes_inside_a_sub_region_and_with_altitude() {
    let d = tmp();
    let run = |out: &str, extra: &[&str]| {
        let mut args = vec![
            "map",
            "--metric",
            "fronthaul-rate",
            "--set",
            "radio.fronthaul_model=mimo-ergodic",
            "--set",
            "mimo.fronthaul_trials=300",
            "--resolution-m",
            "20",
            "--out",
            out,
        ];
        args.extend(extra);
        ok(d.path(), &args);
        (rows(&d.path().join(out)), summary(&d.path().join(out)))
    };
    let (at150, s150) = run("a", &[]);
    let (at120, s120) = run("b", &["--altitude-m", "120"]);
    assert_eq!(s150["metric"], "fronthaul-rate");
    assert_eq!(s150["unit"], "bit/s/Hz");
    // Inside the sub-region x in [80, 160), y in [240, 320): 16 pixels, 16 different rates.
    let inside: Vec<f64> = at150
        .iter()
        .filter(|r| (80.0..160.0).contains(&r[0]) && (240.0..320.0).contains(&r[1]))
        .map(|r| r[2])
        .collect();
    assert_eq!(inside.len(), 16);
    let mut distinct = inside.clone();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    assert_eq!(distinct.len(), 16, "{inside:?}");
    // With the altitude: every pixel changes.
    assert_eq!(at150.len(), at120.len());
    assert!(at150.iter().zip(&at120).all(|(a, b)| a[2] != b[2]));
    // The map behind it: 11 x 11 nodes (40 m) at the one level flown, its accuracy stated.
    for (s, h) in [(&s150, 150.0), (&s120, 120.0)] {
        let f = &s["fronthaul_map"];
        assert_eq!(f["nodes"], serde_json::json!([11, 11, 1]));
        assert_eq!(f["spacing_m"], serde_json::json!([40.0, 40.0]));
        assert_eq!(f["altitudes_m"], serde_json::json!([h]));
        assert_eq!(f["trials_per_node"], 300);
        let se = f["max_std_error_bps_hz"].as_f64().unwrap();
        let bound = f["max_interpolation_bound_bps_hz"].as_f64().unwrap();
        assert!(
            se > 0.0 && se < 0.5 && bound.is_finite() && bound > 0.0,
            "{f}"
        );
    }
    // The scalar model has no map, and a different rate.
    ok(
        d.path(),
        &[
            "map",
            "--metric",
            "fronthaul-rate",
            "--resolution-m",
            "20",
            "--out",
            "c",
        ],
    );
    let s = summary(&d.path().join("c"));
    assert!(s.get("fronthaul_map").is_none());
    assert!(
        rows(&d.path().join("c"))
            .iter()
            .zip(&at150)
            .any(|(a, b)| a[2] != b[2])
    );
}

#[test]
fn an_oversized_fronthaul_map_is_refused_with_its_estimate() {
    let d = tmp();
    let e = fails(
        d.path(),
        &[
            "map",
            "--metric",
            "fronthaul-rate",
            "--set",
            "radio.fronthaul_model=mimo-ergodic",
            "--set",
            "mimo.fronthaul_spacing_m=2",
            "--out",
            "x",
        ],
    );
    assert!(
        e.contains("mimo.fronthaul_spacing_m")
            && e.contains("mimo.fronthaul_trials")
            && e.contains("201 x 201 nodes")
            && e.contains("8.1e7 channel draws")
            && e.contains("allowed at most 2.0e7 draws"),
        "{e}"
    );
    assert!(!d.path().join("x").exists(), "no output on refusal");
}
