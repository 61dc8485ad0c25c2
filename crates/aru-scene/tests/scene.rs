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

/// A PNG of only a signature, an IHDR declaring `w x h` RGB pixels, an empty IDAT and an
/// IEND: 57 bytes whatever the size declared.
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
    ihdr.extend([8, 2, 0, 0, 0]); // 8 bits, RGB, deflate, adaptive, not interlaced
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &[]);
    chunk(&mut out, b"IEND", &[]);
    out
}

#[test]
fn a_png_declaring_more_pixels_than_a_grid_has_cells_is_refused_from_its_header() {
    // 100000 x 100000 RGB would be 30 GB: refused before any buffer is allocated (the old
    // code aborted with "memory allocation of 30000000000 bytes failed").
    let huge = png_header_only(100_000, 100_000);
    let e = Scene::from_png(&huge, [400.0, 400.0], 40.0).unwrap_err();
    assert_eq!(e.location, Location::File);
    let m = e.to_string();
    assert!(
        m.starts_with("the PNG declares 100000 x 100000 pixels; allowed at most 1000 per side and 1000000 in all"),
        "{m}"
    );
    assert!(m.contains("hint: downsample"), "{m}");
    assert_eq!(
        aru_scene::estimate_bytes(&huge, true)
            .unwrap_err()
            .to_string(),
        m
    );
    // Too wide alone, too tall alone.
    for (w, h) in [(1001, 10), (10, 1001)] {
        let e = Scene::from_png(&png_header_only(w, h), SIZE, 40.0).unwrap_err();
        assert!(
            e.to_string()
                .contains(&format!("declares {w} x {h} pixels")),
            "{e}"
        );
    }
    // A real 3000 x 3000 mask (31 kB compressed, 27 MB of pixels) is refused the same way.
    let big = png(3000, 3000, &vec![[255, 255, 255]; 9_000_000]);
    let e = Scene::from_png(&big, SIZE, 40.0).unwrap_err();
    assert!(e.to_string().contains("declares 3000 x 3000 pixels"), "{e}");
    // The largest allowed, 1000 x 1000, is read.
    let ok = png(1000, 1000, &vec![[255, 0, 0]; 1_000_000]);
    let s = Scene::from_png(&ok, [1000.0, 1000.0], 40.0).unwrap();
    assert_eq!(s.no_fly.len(), 1000, "one rectangle per row");
    assert!(s.blocked_cells(1000, 1000, 50.0).iter().all(|&b| b));
}

#[test]
fn a_scene_estimate_counts_the_runs_of_a_mask_and_bounds_a_geojson_by_its_length() {
    const R: [u8; 3] = [255, 0, 0];
    const Y: [u8; 3] = [255, 255, 0];
    const W: [u8; 3] = [255, 255, 255];
    // Rows: R R W Y / W W W W: two runs, 3 x 8 bytes of pixels.
    let bytes = png(4, 2, &[R, R, W, Y, W, W, W, W]);
    assert_eq!(
        aru_scene::estimate_bytes(&bytes, true).unwrap(),
        24 + 2 * aru_scene::PNG_BYTES_PER_RUN
    );
    let text = fc(&poly("no-fly", "", &square(0.0, 0.0, 1.0, 1.0)));
    assert_eq!(
        aru_scene::estimate_bytes(text.as_bytes(), false).unwrap(),
        text.len() as u64 * aru_scene::GEOJSON_BYTES_PER_TEXT_BYTE
    );
    // A checkerboard of 1000 x 1000 yellow and white pixels: the most runs a mask can have.
    let board: Vec<[u8; 3]> = (0..1_000_000usize)
        .map(|i| {
            if (i / 1000 + i % 1000).is_multiple_of(2) {
                Y
            } else {
                W
            }
        })
        .collect();
    let e = aru_scene::estimate_bytes(&png(1000, 1000, &board), true).unwrap();
    assert_eq!(e, 3_000_000 + 500_000 * aru_scene::PNG_BYTES_PER_RUN);
    assert!(
        e < aru_scene::MAX_SCENE_BYTES,
        "the largest mask fits the bound"
    );
}

/// A deterministic xorshift in [0, 1).
struct Rnd(u64);
impl Rnd {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % 1_000_000) as f64 / 1_000_000.0
    }
}

/// A random simple polygon: a star-shaped ring around `(cx, cy)` (angles increasing, radii
/// random), optionally with a small square hole at its centre.
fn star(rnd: &mut Rnd, cx: f64, cy: f64, r: f64, hole: bool) -> String {
    let k = 3 + (rnd.next() * 12.0) as usize;
    let mut pts: Vec<String> = (0..k)
        .map(|i| {
            let a = std::f64::consts::TAU * (i as f64 + 0.8 * rnd.next()) / k as f64;
            let rr = r * (0.5 + 0.5 * rnd.next());
            format!("[{}, {}]", cx + rr * a.cos(), cy + rr * a.sin())
        })
        .collect();
    pts.push(pts[0].clone());
    let mut rings = format!("[{}]", pts.join(", "));
    if hole && k >= 6 {
        // Every edge stays at least 0.5 r cos(pi / 3) = 0.25 r from the centre.
        let h = 0.1 * r;
        rings.push_str(", ");
        rings.push_str(&square(cx - h, cy - h, cx + h, cy + h));
    }
    rings
}

#[test]
fn the_scanline_fill_gives_the_blocked_cells_of_the_per_cell_test_on_random_scenes() {
    let mut rnd = Rnd(0x2545_f491_4f6c_dd1d);
    for trial in 0..40 {
        let size = [100.0 + rnd.next() * 900.0, 100.0 + rnd.next() * 900.0];
        let mut feats = Vec::new();
        if trial % 3 == 0 {
            // A non-rectangular area (a star inside the rectangle).
            let r = 0.5 * size[0].min(size[1]);
            feats.push(poly(
                "area",
                "",
                &star(&mut rnd, 0.5 * size[0], 0.5 * size[1], r, false),
            ));
        }
        for z in 0..(1 + (rnd.next() * 40.0) as usize) {
            let (cx, cy) = (rnd.next() * size[0], rnd.next() * size[1]);
            // Some zones reach past the area's edge, one may cover most of it.
            let r = if z == 0 {
                size[0]
            } else {
                5.0 + rnd.next() * 80.0
            };
            let ring = star(&mut rnd, cx, cy, r, z % 4 == 1);
            feats.push(if z.is_multiple_of(2) {
                poly("no-fly", "", &ring)
            } else {
                poly(
                    "building",
                    &format!(r#", "height_m": {}"#, 5.0 + rnd.next() * 60.0),
                    &ring,
                )
            });
        }
        let s = Scene::from_geojson(&fc(&feats.join(",")), size).unwrap();
        for (nx, ny) in [(7, 5), (40, 33), (101, 64)] {
            for h in [10.0, 35.0, 80.0] {
                assert_eq!(
                    s.blocked_cells(nx, ny, h),
                    s.blocked_cells_direct(nx, ny, h),
                    "trial {trial}, {nx} x {ny} at {h} m"
                );
            }
        }
    }
    // Grids whose cell centres fall on pixel edges of a mask (ties go the per-cell test's way).
    for trial in 0..20 {
        let (w, h) = (
            2 * (1 + (rnd.next() * 15.0) as u32),
            2 * (1 + (rnd.next() * 15.0) as u32),
        );
        let colours = [
            [255, 0, 0],
            [255, 255, 0],
            [0, 255, 0],
            [255, 255, 255],
            [0, 0, 255],
        ];
        let px: Vec<[u8; 3]> = (0..w * h)
            .map(|_| colours[(rnd.next() * 5.0) as usize])
            .collect();
        let s = Scene::from_png(&png(w, h, &px), [w as f64 * 10.0, h as f64 * 10.0], 30.0).unwrap();
        let (w2, h2) = (w as usize / 2, h as usize / 2);
        // w / 2 x h / 2 cells: every centre lies on a pixel corner.
        for (nx, ny) in [
            (w as usize, h as usize),
            (w2, h2),
            (2 * w as usize, 3 * h as usize),
            (17, 5),
        ] {
            for alt in [20.0, 40.0] {
                assert_eq!(
                    s.blocked_cells(nx, ny, alt),
                    s.blocked_cells_direct(nx, ny, alt),
                    "mask trial {trial}, {nx} x {ny}"
                );
            }
        }
    }
}

#[test]
fn a_mask_read_in_runs_is_the_mask_read_pixel_by_pixel() {
    // The same mask as one rectangle per pixel (GeoJSON) and as runs (PNG): the same blocked
    // cells at every altitude and the same line of sight on random links.
    let mut rnd = Rnd(0x5851_f42d_4c95_7f2d);
    const R: [u8; 3] = [255, 0, 0];
    const Y: [u8; 3] = [255, 255, 0];
    const G: [u8; 3] = [0, 255, 0];
    const W: [u8; 3] = [255, 255, 255];
    let (w, h) = (24u32, 20u32);
    let size = [240.0, 200.0];
    let (pw, ph) = (size[0] / w as f64, size[1] / h as f64);
    let px: Vec<[u8; 3]> = (0..w * h)
        .map(|_| [R, Y, G, W, W, G, Y][(rnd.next() * 7.0) as usize])
        .collect();
    let mut feats = Vec::new();
    for row in 0..h as usize {
        for col in 0..w as usize {
            let iy = h as usize - 1 - row;
            let sq = square(
                col as f64 * pw,
                iy as f64 * ph,
                (col + 1) as f64 * pw,
                (iy + 1) as f64 * ph,
            );
            let c = px[row * w as usize + col];
            if c == R || c == Y {
                feats.push(poly("no-fly", "", &sq));
            }
            if c == Y || c == G {
                feats.push(poly("building", r#", "height_m": 30"#, &sq));
            }
        }
    }
    let pixels = Scene::from_geojson(&fc(&feats.join(",")), size).unwrap();
    let runs = Scene::from_png(&png(w, h, &px), size, 30.0).unwrap();
    assert!(runs.buildings.len() < pixels.buildings.len());
    for (nx, ny) in [(24, 20), (12, 10), (48, 40), (13, 7)] {
        for alt in [20.0, 30.0, 40.0] {
            assert_eq!(
                runs.blocked_cells(nx, ny, alt),
                pixels.blocked_cells_direct(nx, ny, alt)
            );
        }
    }
    for _ in 0..3000 {
        let a = [rnd.next() * size[0], rnd.next() * size[1], 1.5];
        let b = [
            rnd.next() * size[0],
            rnd.next() * size[1],
            10.0 + rnd.next() * 60.0,
        ];
        assert_eq!(
            runs.line_of_sight(a, b),
            pixels.line_of_sight(a, b),
            "{a:?} -> {b:?}"
        );
    }
}

#[test]
fn coordinates_far_outside_the_area_are_refused_with_their_feature() {
    // A no-fly triangle at 1e200 m covering the area used to overflow the inside test to NaN
    // and be silently ignored.
    let tri = |v: f64| {
        fc(&format!(
            "{}, {}",
            point("cluster", "", 10.0, 10.0),
            poly(
                "no-fly",
                "",
                &format!("[[-{v}, -{v}], [{v}, -{v}], [0, {v}], [-{v}, -{v}]]")
            )
        ))
    };
    let m = error_of(&tri(1e200));
    assert!(
        m.starts_with("feature 1: the position (-1e200, -1e200) m is out of range; allowed x and y in [-40000, 40000] m (100 times the area's longer side)"),
        "{m}"
    );
    assert!(m.contains("hint: coordinates are local metres"), "{m}");
    // Within the bound the triangle is kept and covers the area.
    let s = Scene::from_geojson(&tri(4e4), SIZE).unwrap();
    assert!(s.blocked_cells(4, 4, 100.0).iter().all(|&b| b));
    // Points too, and a tower must stand in the area.
    let m = error_of(&fc(&point("tower", "", 1e308, 5.0)));
    assert!(
        m.starts_with("feature 0: the position (1e308, 5) m is out of range"),
        "{m}"
    );
    let m = error_of(&fc(&point("tower", "", 500.0, 5.0)));
    assert!(
        m.starts_with(
            "feature 0: the tower at (500, 5) m lies outside the area [0, 400] x [0, 400] m"
        ),
        "{m}"
    );
}
