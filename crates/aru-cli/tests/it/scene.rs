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

/// A PNG of a signature, an IHDR declaring `w x h` RGB pixels, an empty IDAT and an IEND.
fn png_header_only(w: u32, h: u32) -> Vec<u8> {
    fn crc(bytes: &[u8]) -> u32 {
        let mut c = 0xffff_ffffu32;
        for &b in bytes {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 == 1 {
                    0xedb8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
    fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
        out.extend((data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend(data);
        out.extend(&body);
        out.extend(crc(&body).to_be_bytes());
    }
    let mut out = vec![0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
    let mut ihdr = Vec::new();
    ihdr.extend(w.to_be_bytes());
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([8, 2, 0, 0, 0]);
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &[]);
    chunk(&mut out, b"IEND", &[]);
    out
}

/// A `side x side` checkerboard of `colour` and white: one run per coloured pixel.
fn board(side: u32, colour: [u8; 3]) -> Vec<u8> {
    let n = side as usize;
    let px: Vec<[u8; 3]> = (0..n * n)
        .map(|i| {
            if (i / n + i % n).is_multiple_of(2) {
                colour
            } else {
                [255; 3]
            }
        })
        .collect();
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, side, side);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut wr = enc.write_header().unwrap();
    wr.write_image_data(&px.concat()).unwrap();
    drop(wr);
    out
}

/// The peak resident memory of a successful `aru args` in `dir`, bytes.
fn peak_bytes(dir: &std::path::Path, args: &[&str]) -> u64 {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_aru"))
        .args(args)
        .current_dir(dir)
        .env("ARU_REPORT_PEAK_MEMORY", "1")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let kb: u64 = err
        .lines()
        .find_map(|l| l.strip_prefix("aru: peak resident memory "))
        .and_then(|l| l.trim_end_matches(" kB").trim().parse().ok())
        .unwrap_or_else(|| panic!("no peak reported: {err}"));
    kb * 1024
}

#[test]
fn hostile_scenes_and_towers_are_refused_in_one_line() {
    let t = tmp();
    // A 57-byte PNG declaring 100000 x 100000 pixels used to abort ("memory allocation of
    // 30000000000 bytes failed").
    std::fs::write(t.path().join("huge.png"), png_header_only(100_000, 100_000)).unwrap();
    let e = fails(
        t.path(),
        &["--set", "scene.file=\"huge.png\"", "config", "show"],
    );
    assert!(
        e.contains("huge.png: the PNG declares 100000 x 100000 pixels; allowed at most 1000 per side and 1000000 in all"),
        "{e}"
    );
    assert!(e.contains("hint: downsample"), "{e}");
    // A no-fly triangle at 1e200 m used to be silently ignored.
    std::fs::write(
        t.path().join("far.geojson"),
        r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"kind":"no-fly"},"geometry":{"type":"Polygon","coordinates":[[[-1e200,-1e200],[1e200,-1e200],[0,1e200],[-1e200,-1e200]]]}}]}"#,
    )
    .unwrap();
    let e = fails(
        t.path(),
        &["--set", "scene.file=\"far.geojson\"", "config", "show"],
    );
    assert!(
        e.contains("far.geojson: feature 0: the position (-1e200, -1e200) m is out of range; allowed x and y in [-40000, 40000] m"),
        "{e}"
    );
    // Scene cluster properties beyond the configuration's ranges.
    std::fs::write(
        t.path().join("loud.geojson"),
        r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"kind":"cluster","tx_power_dbm":1e308},"geometry":{"type":"Point","coordinates":[100,100]}}]}"#,
    )
    .unwrap();
    let e = fails(
        t.path(),
        &["--set", "scene.file=\"loud.geojson\"", "map", "--out", "m"],
    );
    assert!(
        e.contains("feature 0: tx_power_dbm = 1e308 is out of range; allowed [-50, 60] dBm"),
        "{e}"
    );
    // A configured tower at x = 1e308 m used to draw a map of zeros with exit 0.
    let e = fails(
        t.path(),
        &[
            "--set",
            "towers.positions_m=[[1e308, 100.0]]",
            "map",
            "--out",
            "m",
        ],
    );
    assert!(
        e.contains("entry 0: [1e308, 100] m lies outside the area"),
        "{e}"
    );
    assert!(!t.path().join("m").exists(), "nothing was written");
}

#[test]
fn a_scene_is_refused_beyond_the_memory_limit_and_its_estimate_covers_its_peak() {
    let t = tmp();
    // 400 x 400 green and white: 80,000 one-pixel buildings, every cell free.
    std::fs::write(t.path().join("board.png"), board(400, [0, 255, 0])).unwrap();
    let args = [
        "--set",
        "scene.file=\"board.png\"",
        "--set",
        "grid.cells_x=400",
        "--set",
        "grid.cells_y=400",
    ];
    let mut refused = args.to_vec();
    refused.extend(["--max-memory-mb", "10", "config", "show"]);
    let e = fails(t.path(), &refused);
    assert!(
        e.contains("board.png: the scene would need about 52 MB of memory (")
            && e.contains("allowed at most 10 MB"),
        "{e}"
    );
    let est = 400 * 400 * 3 + 80_000 * aru_scene_bytes_per_run();
    let mut run = args.to_vec();
    run.extend(["config", "show"]);
    let with = peak_bytes(t.path(), &run);
    let without = peak_bytes(t.path(), &["config", "show"]);
    assert!(
        with.saturating_sub(without) <= est,
        "the scene took {} B above the process's own {without} B; estimated {est} B",
        with - without
    );
}

/// `aru_scene::PNG_BYTES_PER_RUN`, as the refusal above states it.
fn aru_scene_bytes_per_run() -> u64 {
    640
}
