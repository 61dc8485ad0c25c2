//! Scene files: parsing, validation messages, the PNG colour mapping, geometric line of sight
//! and blocked cells, each against hand-worked cases.

use aru_scene::{Location, Scene};

fn fc(features: &str) -> String {
    format!(r#"{{"type": "FeatureCollection", "features": [{features}]}}"#)
}

fn poly(kind: &str, extra: &str, ring: &str) -> String {
    format!(
        r#"{{"type": "Feature", "properties": {{"kind": "{kind}"{extra}}}, "geometry": {{"type": "Polygon", "coordinates": [{ring}]}}}}"#
    )
}

fn point(kind: &str, extra: &str, x: f64, y: f64) -> String {
    format!(
        r#"{{"type": "Feature", "properties": {{"kind": "{kind}"{extra}}}, "geometry": {{"type": "Point", "coordinates": [{x}, {y}]}}}}"#
    )
}

fn square(x0: f64, y0: f64, x1: f64, y1: f64) -> String {
    format!("[[{x0}, {y0}], [{x1}, {y0}], [{x1}, {y1}], [{x0}, {y1}], [{x0}, {y0}]]")
}

const SIZE: [f64; 2] = [400.0, 400.0];

/// One 30 m building over x in [20, 30], y in [-5, 5] (moved into the area by +100 in y).
fn one_building() -> Scene {
    let text = fc(&poly(
        "building",
        r#", "height_m": 30"#,
        &square(120.0, 95.0, 130.0, 105.0),
    ));
    Scene::from_geojson(&text, SIZE).unwrap()
}

#[test]
fn a_building_between_node_and_uav_blocks_the_line_of_sight() {
    let s = one_building();
    // Node at (100, 100, 1.5), UAV at (200, 100, 100): over the footprint (t in [0.2, 0.3])
    // the segment is at 1.5 + 0.2 * 98.5 = 21.2 m to 31.05 m, below the 30 m roof at t = 0.2.
    assert!(!s.line_of_sight([100.0, 100.0, 1.5], [200.0, 100.0, 100.0]));
    // The same the other way round.
    assert!(!s.line_of_sight([200.0, 100.0, 100.0], [100.0, 100.0, 1.5]));
}

#[test]
fn a_uav_high_enough_clears_the_roof() {
    let s = one_building();
    // UAV at 200 m: at t = 0.2 the segment is at 1.5 + 0.2 * 198.5 = 41.2 m > 30 m.
    assert!(s.line_of_sight([100.0, 100.0, 1.5], [200.0, 100.0, 200.0]));
    // Threshold: the segment at t = 0.2 reaches 30 m for a UAV at 1.5 + 28.5 / 0.2 = 144 m.
    assert!(!s.line_of_sight([100.0, 100.0, 1.5], [200.0, 100.0, 143.9]));
    assert!(s.line_of_sight([100.0, 100.0, 1.5], [200.0, 100.0, 144.1]));
}

#[test]
fn a_building_behind_the_node_or_beside_the_path_does_nothing() {
    let s = one_building();
    // UAV on the far side (x < 100): the building is behind the node.
    assert!(s.line_of_sight([100.0, 100.0, 1.5], [0.0, 100.0, 100.0]));
    // A path passing 10 m north of the footprint.
    assert!(s.line_of_sight([100.0, 115.0, 1.5], [200.0, 115.0, 20.0]));
    // Ending short of the building.
    assert!(s.line_of_sight([100.0, 100.0, 1.5], [119.0, 100.0, 5.0]));
}

#[test]
fn a_courtyard_is_open_to_the_sky() {
    // A ring-shaped block 100..140 with a courtyard 110..130, 40 m high.
    let ring = format!(
        "{}, {}",
        square(100.0, 100.0, 140.0, 140.0),
        square(110.0, 110.0, 130.0, 130.0)
    );
    let s =
        Scene::from_geojson(&fc(&poly("building", r#", "height_m": 40"#, &ring)), SIZE).unwrap();
    // A vertical link inside the courtyard is clear; in the wall it is not.
    assert!(s.line_of_sight([120.0, 120.0, 1.5], [120.0, 120.0, 100.0]));
    assert!(!s.line_of_sight([105.0, 120.0, 1.5], [105.0, 120.0, 100.0]));
    assert_eq!(s.building_at(120.0, 120.0), None);
}

#[test]
fn blocked_cells_use_the_cell_centre() {
    // 4 x 4 cells of 100 m, centres at 50, 150, 250, 350; a no-fly zone over x in [140, 260]
    // holds the columns of centres 150 and 250.
    let text = fc(&poly("no-fly", "", &square(140.0, 0.0, 260.0, 400.0)));
    let s = Scene::from_geojson(&text, SIZE).unwrap();
    let b = s.blocked_cells(4, 4, 150.0);
    for iy in 0..4 {
        assert_eq!(&b[iy * 4..iy * 4 + 4], &[false, true, true, false]);
    }
    // A triangular area x + y <= 410 (clear of the centres on x + y = 400).
    let tri = fc(&poly(
        "area",
        "",
        "[[0,0],[400,0],[400,10],[10,400],[0,400],[0,0]]",
    ));
    let s = Scene::from_geojson(&tri, SIZE).unwrap();
    let b = s.blocked_cells(4, 4, 150.0);
    // Centre (x, y) is free iff x + y < 410: (50,50), (350,50), (50,350) free; (350,350) not.
    assert!(!b[0] && !b[3] && b[15] && !b[4 * 3]);
    assert_eq!(
        b.iter().filter(|&&x| x).count(),
        6,
        "centres with x + y > 410: 6 of 16"
    );
}

#[test]
fn a_building_taller_than_the_flight_is_blocked_a_lower_one_is_not() {
    let s = one_building();
    assert!(s.is_blocked(125.0, 100.0, 30.0));
    assert!(!s.is_blocked(125.0, 100.0, 30.5));
}

#[test]
fn clusters_and_towers_are_read_with_their_properties() {
    let text = fc(&[
        point(
            "cluster",
            r#", "tx_power_dbm": 23, "antennas": 4, "height_m": 2"#,
            10.0,
            20.0,
        ),
        point("cluster", "", 50.0, 60.0),
        point("tower", r#", "height_m": 35"#, 125.0, 100.0),
        poly(
            "building",
            r#", "height_m": 30"#,
            &square(120.0, 95.0, 130.0, 105.0),
        ),
    ]
    .join(","));
    let s = Scene::from_geojson(&text, SIZE).unwrap();
    assert_eq!(s.clusters.len(), 2);
    assert_eq!(s.clusters[0].xy_m, [10.0, 20.0]);
    assert_eq!(s.clusters[0].tx_power_dbm, Some(23.0));
    assert_eq!(s.clusters[0].antennas, Some(4));
    assert_eq!(s.clusters[0].height_m, Some(2.0));
    assert_eq!(s.clusters[1].tx_power_dbm, None);
    assert_eq!(s.towers.len(), 1);
    assert_eq!(s.towers[0].height_m, Some(35.0));
}

fn error_of(text: &str) -> String {
    Scene::from_geojson(text, SIZE).unwrap_err().to_string()
}

#[test]
fn bad_files_name_the_feature_and_the_problem() {
    let bow = poly("no-fly", "", "[[0,0],[100,100],[100,0],[0,100],[0,0]]");
    let m = error_of(&fc(&format!("{}, {bow}", point("cluster", "", 1.0, 1.0))));
    assert!(
        m.starts_with("feature 1: invalid polygon") && m.contains("self-intersection"),
        "{m}"
    );
    let m = error_of(&fc(&poly("park", "", &square(0.0, 0.0, 1.0, 1.0))));
    assert!(
        m.starts_with("feature 0: unknown kind \"park\"") && m.contains("hint:"),
        "{m}"
    );
    let m = error_of(&fc(&poly("building", "", &square(0.0, 0.0, 1.0, 1.0))));
    assert!(
        m.starts_with("feature 0: a building without \"height_m\""),
        "{m}"
    );
    let m = error_of(&fc(&format!(
        "{}, {}",
        poly(
            "building",
            r#", "height_m": 30"#,
            &square(120.0, 95.0, 130.0, 105.0)
        ),
        point("cluster", "", 125.0, 100.0)
    )));
    assert!(
        m.starts_with(
            "feature 1: the cluster at (125, 100) m lies inside the building of feature 0"
        ),
        "{m}"
    );
    let m = error_of(&fc(&format!(
        "{}, {}",
        poly(
            "building",
            r#", "height_m": 30"#,
            &square(120.0, 95.0, 130.0, 105.0)
        ),
        point("tower", r#", "height_m": 25"#, 125.0, 100.0)
    )));
    assert!(
        m.starts_with("feature 1: the tower at (125, 100) m stands inside the building"),
        "{m}"
    );
    let m = error_of(&fc(&poly("area", "", &square(0.0, 0.0, 500.0, 100.0))));
    assert!(
        m.contains("the area reaches outside [0, 400] x [0, 400] m"),
        "{m}"
    );
    let m = error_of("{\"type\": \"Feature\"");
    assert!(m.starts_with("not a GeoJSON FeatureCollection"), "{m}");
    let m = error_of(&fc(&point("no-fly", "", 1.0, 1.0)));
    assert!(
        m.starts_with("feature 0: a \"no-fly\" must be a Polygon"),
        "{m}"
    );
    let m = error_of(&fc(&point("cluster", r#", "antennas": 1.5"#, 1.0, 1.0)));
    assert!(m.contains("antennas = 1.5 is out of range"), "{m}");
}

fn png(w: u32, h: u32, rgb: &[[u8; 3]]) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().unwrap();
        wr.write_image_data(&rgb.concat()).unwrap();
    }
    out
}

#[test]
fn png_colours_map_to_uavsim_meanings() {
    const R: [u8; 3] = [255, 0, 0];
    const Y: [u8; 3] = [255, 255, 0];
    const G: [u8; 3] = [0, 255, 0];
    const B: [u8; 3] = [0, 0, 255];
    const W: [u8; 3] = [255, 255, 255];
    const K: [u8; 3] = [0, 0, 0];
    // 3 x 2 pixels over 300 x 200 m (100 m per pixel); the top row is the north one (y 100..200).
    let bytes = png(3, 2, &[R, Y, G, B, W, K]);
    let s = Scene::from_png(&bytes, [300.0, 200.0], 40.0).unwrap();
    // Red (0, 1) and yellow (1, 1) are no-fly; yellow and green (2, 1) are 40 m buildings.
    assert_eq!(s.no_fly.len(), 2);
    assert_eq!(s.buildings.len(), 2);
    assert!(s.buildings.iter().all(|b| b.height_m == 40.0));
    assert_eq!(s.landing_cells, vec![[0, 0]]);
    let blocked = s.blocked_cells(3, 2, 150.0);
    assert_eq!(blocked, vec![false, false, false, true, true, false]);
    // The green building blocks a low link across it but not the UAV's moves.
    assert!(!s.line_of_sight([250.0, 10.0, 1.5], [250.0, 199.0, 30.0]));
    // An unknown colour names its pixel (column 1, row 0).
    let bytes = png(2, 1, &[W, [12, 34, 56]]);
    let e = Scene::from_png(&bytes, [200.0, 100.0], 40.0).unwrap_err();
    assert_eq!(e.location, Location::Pixel(1, 0));
    assert!(
        e.to_string()
            .starts_with("pixel (1, 0): unknown colour #0c2238; hint:"),
        "{e}"
    );
    let e = Scene::from_png(b"not a png", [200.0, 100.0], 40.0).unwrap_err();
    assert!(e.to_string().starts_with("not a readable PNG"), "{e}");
}

#[test]
fn line_of_sight_agrees_with_dense_sampling_on_random_cities() {
    // Brute force oracle: sample the segment every 1/20000 and test each point against
    // every footprint. A disagreement can only come from a graze shorter than the step.
    use std::fmt::Write;
    let mut feats = Vec::new();
    let mut seed = 12345u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % 10_000) as f64 / 10_000.0
    };
    for _ in 0..40 {
        let (x, y) = (rnd() * 360.0, rnd() * 360.0);
        let (w, h) = (5.0 + rnd() * 30.0, 5.0 + rnd() * 30.0);
        let mut extra = String::new();
        write!(extra, r#", "height_m": {}"#, 5.0 + rnd() * 60.0).unwrap();
        feats.push(poly("building", &extra, &square(x, y, x + w, y + h)));
    }
    let s = Scene::from_geojson(&fc(&feats.join(",")), SIZE).unwrap();
    let mut disagree = 0;
    for _ in 0..300 {
        let a = [rnd() * 400.0, rnd() * 400.0, 1.5];
        let b = [rnd() * 400.0, rnd() * 400.0, 20.0 + rnd() * 150.0];
        let brute = !(0..=20_000).any(|k| {
            let t = k as f64 / 20_000.0;
            let p = [
                a[0] + t * (b[0] - a[0]),
                a[1] + t * (b[1] - a[1]),
                a[2] + t * (b[2] - a[2]),
            ];
            s.buildings
                .iter()
                .any(|bd| p[2] < bd.height_m && aru_scene::inside(&bd.footprint, p[0], p[1]))
        });
        if brute != s.line_of_sight(a, b) {
            disagree += 1;
        }
    }
    assert_eq!(disagree, 0);
}
