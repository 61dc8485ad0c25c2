//! Hostile scene files and towers (issue 23): a scene's cluster and tower properties within the
//! ranges of the keys they replace, configured towers in the area and out of buildings, the
//! scene's memory estimated before it is built, a PNG's declared size checked from its header.

use aru_config::Builder;

fn fc(features: &[String]) -> String {
    format!(
        r#"{{"type": "FeatureCollection", "features": [{}]}}"#,
        features.join(",")
    )
}

fn point(kind: &str, extra: &str, x: f64, y: f64) -> String {
    format!(
        r#"{{"type": "Feature", "properties": {{"kind": "{kind}"{extra}}}, "geometry": {{"type": "Point", "coordinates": [{x}, {y}]}}}}"#
    )
}

fn building(x0: f64, y0: f64, x1: f64, y1: f64, h: f64) -> String {
    format!(
        r#"{{"type": "Feature", "properties": {{"kind": "building", "height_m": {h}}}, "geometry": {{"type": "Polygon", "coordinates": [[[{x0}, {y0}], [{x1}, {y0}], [{x1}, {y1}], [{x0}, {y1}], [{x0}, {y0}]]]}}}}"#
    )
}

/// The problems of the defaults with `sets` and a scene file `name` holding `bytes`, each as
/// `message [hint: ...]`.
fn problems_with(name: &str, bytes: &[u8], sets: &[&str], limit: Option<u64>) -> Vec<String> {
    let mut b = Builder::new();
    if !name.is_empty() {
        b.set_arg(&format!("scene.file=\"{name}\""));
        b.scene_file_bytes(name, bytes.to_vec());
    }
    for s in sets {
        b.set_arg(s);
    }
    if let Some(l) = limit {
        b.scene_memory_limit(l);
    }
    match b.build() {
        Ok(_) => Vec::new(),
        Err(e) => e
            .problems
            .iter()
            .map(|p| match &p.hint {
                Some(h) => format!("{p}; hint: {h}"),
                None => p.to_string(),
            })
            .collect(),
    }
}

fn problems(scene: &str, sets: &[&str]) -> Vec<String> {
    problems_with("city.geojson", scene.as_bytes(), sets, None)
}

#[test]
fn scene_cluster_and_tower_properties_keep_the_ranges_of_the_keys_they_replace() {
    // tx 1e308 dBm and a height of -1e308 m used to give objective maps of 0.0 everywhere.
    let p = problems(
        &fc(&[
            point("cluster", r#", "tx_power_dbm": 1e308"#, 100.0, 100.0),
            point(
                "cluster",
                r#", "antennas": 100, "height_m": -1e308"#,
                200.0,
                100.0,
            ),
            point("tower", r#", "height_m": -1e308"#, 300.0, 300.0),
            point("tower", r#", "height_m": 1e6"#, 300.0, 200.0),
        ]),
        &[],
    );
    let has = |s: &str| p.iter().any(|m| m.contains(s));
    assert!(
        has(
            "city.geojson: feature 0: tx_power_dbm = 1e308 is out of range; allowed [-50, 60] dBm (as nodes.tx_power_dbm)"
        ),
        "{p:#?}"
    );
    assert!(
        has(
            "city.geojson: feature 1: antennas = 100 is out of range; allowed 1 to 64 (as nodes.antennas)"
        ),
        "{p:#?}"
    );
    assert!(
        has(
            "city.geojson: feature 1: height_m = -1e308 is out of range; allowed [0, 99] m (as nodes.height_m"
        ),
        "{p:#?}"
    );
    assert!(
        has(
            "city.geojson: feature 2: height_m = -1e308 is out of range; allowed [0, 99] m (as towers.height_m"
        ),
        "{p:#?}"
    );
    assert!(
        has("feature 3: height_m = 1000000 is out of range"),
        "{p:#?}"
    );
    assert!(
        p.iter().all(|m| m.starts_with("config key `scene.file`")),
        "{p:#?}"
    );
    // In range, they are accepted.
    let ok = fc(&[
        point(
            "cluster",
            r#", "tx_power_dbm": 23, "antennas": 2, "height_m": 2"#,
            100.0,
            100.0,
        ),
        point("tower", r#", "height_m": 30"#, 300.0, 300.0),
    ]);
    assert_eq!(problems(&ok, &[]), Vec::<String>::new());
}

#[test]
fn configured_towers_lie_in_the_area() {
    // A tower at x = 1e308 m used to draw a map of zeros with exit 0.
    let p = problems_with(
        "",
        b"",
        &["towers.positions_m=[[1e308, 100.0], [0.0, 400.0]]"],
        None,
    );
    assert_eq!(
        p,
        vec![
            "config key `towers.positions_m` (set in --set towers.positions_m=[[1e308, 100.0], [0.0, 400.0]]): entry 0: [1e308, 100] m lies outside the area; allowed [0, 400] x [0, 400] m (area.x_m x area.y_m); hint: move the tower into the area, or enlarge area.x_m / area.y_m"
        ]
    );
    // On the area's edge is in it (the defaults' tower stands at its corner).
    assert_eq!(problems_with("", b"", &[], None), Vec::<String>::new());
}

#[test]
fn a_configured_tower_inside_a_scene_building_is_refused_as_a_scene_tower_is() {
    let city = fc(&[building(90.0, 90.0, 110.0, 110.0, 30.0)]);
    let p = problems(&city, &["towers.positions_m=[[100.0, 100.0]]"]);
    assert_eq!(p.len(), 1, "{p:#?}");
    assert!(
        p[0].contains("entry 0: the tower at [100, 100] m stands inside a building of city.geojson (30 m high) and towers.height_m = 25 m is not above its roof"),
        "{p:#?}"
    );
    // The same tower as a scene feature is refused too.
    let as_feature = fc(&[
        building(90.0, 90.0, 110.0, 110.0, 30.0),
        point("tower", "", 100.0, 100.0),
    ]);
    let p = problems(&as_feature, &[]);
    assert!(
        p[0].contains("feature 1: the tower at (100, 100) m stands inside the building"),
        "{p:#?}"
    );
    // Beside the building, or above its roof, it stands.
    assert_eq!(
        problems(&city, &["towers.positions_m=[[150.0, 100.0]]"]),
        Vec::<String>::new()
    );
    assert_eq!(
        problems(
            &city,
            &["towers.positions_m=[[100.0, 100.0]]", "towers.height_m=31"]
        ),
        Vec::<String>::new(),
        "a mast above the roof (below uav.min_altitude_m = 100 m)"
    );
    // A scene with its own towers replaces the configured ones: those are not checked.
    let own = fc(&[
        building(90.0, 90.0, 110.0, 110.0, 30.0),
        point("tower", "", 300.0, 300.0),
    ]);
    assert_eq!(
        problems(&own, &["towers.positions_m=[[100.0, 100.0]]"]),
        Vec::<String>::new()
    );
    // Outside the area with a scene file, too.
    let p = problems(&city, &["towers.positions_m=[[-5.0, 100.0]]"]);
    assert!(
        p[0].contains("entry 0: [-5, 100] m lies outside the area"),
        "{p:#?}"
    );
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

#[test]
fn a_png_declaring_a_huge_size_is_refused_naming_the_file_and_the_limit() {
    // It used to abort: "memory allocation of 30000000000 bytes failed".
    let p = problems_with(
        "/tmp/huge.png",
        &png_header_only(100_000, 100_000),
        &[],
        None,
    );
    assert_eq!(p.len(), 1, "{p:#?}");
    assert!(
        p[0].starts_with("config key `scene.file` (set in --set scene.file="),
        "{p:#?}"
    );
    assert!(
        p[0].ends_with(
            "): /tmp/huge.png: the PNG declares 100000 x 100000 pixels; allowed at most 1000 per side and 1000000 in all (one pixel per cell, and the gridworld has at most 1000 cells per side); hint: downsample the mask to the grid's resolution (one pixel per cell)"
        ),
        "{p:#?}"
    );
}

#[test]
fn a_scene_needing_more_memory_than_the_limit_is_refused_before_it_is_built() {
    let city = fc(&[building(90.0, 90.0, 110.0, 110.0, 30.0)]);
    let need = city.len() as u64 * aru_scene::GEOJSON_BYTES_PER_TEXT_BYTE;
    assert_eq!(
        problems_with("city.geojson", city.as_bytes(), &[], Some(need)),
        Vec::<String>::new()
    );
    let p = problems_with("city.geojson", city.as_bytes(), &[], Some(need - 1));
    assert_eq!(p.len(), 1, "{p:#?}");
    assert!(
        p[0].contains(&format!(
            "city.geojson: the scene would need about {} MB of memory ({} bytes of GeoJSON); allowed at most 1 MB",
            need.div_ceil(1_000_000),
            city.len()
        )),
        "{p:#?}"
    );
    assert!(p[0].contains("hint: simplify the scene"), "{p:#?}");
    // The limit is never above the stated bound.
    let big = vec![
        b' ';
        (aru_scene::MAX_SCENE_BYTES / aru_scene::GEOJSON_BYTES_PER_TEXT_BYTE + 1)
            as usize
    ];
    let p = problems_with("big.geojson", &big, &[], Some(u64::MAX));
    assert!(p[0].contains("allowed at most 1000 MB"), "{p:#?}");
}
