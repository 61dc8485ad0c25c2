//! Scenes at scale (issue 23): the time to parse a uavSim PNG mask and a GeoJSON with many
//! zones and to find the blocked cells of a grid over them.
//!
//! `cargo run --release -p aru-scene --example scale -- [MASK_SIDE] [ZONES] [GRID_SIDE]`
//! (defaults 1000, 1000, 1000).

use aru_scene::Scene;
use std::fmt::Write;
use std::time::Instant;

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

/// A `side x side` mask of city blocks: random red, yellow and green rectangles on white.
fn mask(side: u32, rnd: &mut Rnd) -> Vec<u8> {
    let n = side as usize;
    let mut px = vec![[255u8, 255, 255]; n * n];
    let colours = [[255, 0, 0], [255, 255, 0], [0, 255, 0]];
    for _ in 0..(n * n / 200).max(1) {
        let (x, y) = (
            (rnd.next() * n as f64) as usize,
            (rnd.next() * n as f64) as usize,
        );
        let (w, h) = (
            1 + (rnd.next() * 12.0) as usize,
            1 + (rnd.next() * 12.0) as usize,
        );
        let c = colours[(rnd.next() * 3.0) as usize];
        for yy in y..(y + h).min(n) {
            for xx in x..(x + w).min(n) {
                px[yy * n + xx] = c;
            }
        }
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, side, side);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().unwrap();
        wr.write_image_data(&px.concat()).unwrap();
    }
    out
}

/// `zones` random no-fly polygons (12-gons up to 40 m across) and as many buildings over a
/// 1000 x 1000 m area.
fn geojson(zones: usize, rnd: &mut Rnd) -> String {
    let mut feats = Vec::new();
    for i in 0..2 * zones {
        let (cx, cy, r) = (
            rnd.next() * 1000.0,
            rnd.next() * 1000.0,
            5.0 + rnd.next() * 15.0,
        );
        let mut ring = String::from("[");
        for k in 0..=12 {
            let a = std::f64::consts::TAU * (k % 12) as f64 / 12.0;
            let sep = if k == 0 { "" } else { "," };
            write!(ring, "{sep}[{}, {}]", cx + r * a.cos(), cy + r * a.sin()).unwrap();
        }
        ring.push(']');
        let props = if i < zones {
            r#""kind": "no-fly""#.to_string()
        } else {
            format!(
                r#""kind": "building", "height_m": {}"#,
                10.0 + rnd.next() * 50.0
            )
        };
        feats.push(format!(
            r#"{{"type": "Feature", "properties": {{{props}}}, "geometry": {{"type": "Polygon", "coordinates": [{ring}]}}}}"#
        ));
    }
    format!(
        r#"{{"type": "FeatureCollection", "features": [{}]}}"#,
        feats.join(",")
    )
}

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("a number"))
        .collect();
    let side = args.first().copied().unwrap_or(1000);
    let zones = args.get(1).copied().unwrap_or(1000);
    let grid = args.get(2).copied().unwrap_or(1000);
    let mut rnd = Rnd(0x9e37_79b9_7f4a_7c15);
    let size = [1000.0, 1000.0];

    let mut bytes = mask(side as u32, &mut rnd);
    if std::env::var_os("ARU_SCALE_BOARD").is_some() {
        // The worst mask: a checkerboard of yellow and white, one run per yellow pixel.
        let n = side;
        let px: Vec<[u8; 3]> = (0..n * n)
            .map(|i| {
                if (i / n + i % n).is_multiple_of(2) {
                    [255, 255, 0]
                } else {
                    [255; 3]
                }
            })
            .collect();
        bytes.clear();
        let mut enc = png::Encoder::new(&mut bytes, n as u32, n as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().unwrap();
        wr.write_image_data(&px.concat()).unwrap();
    }
    let t = Instant::now();
    let s = Scene::from_png(&bytes, size, 30.0).unwrap();
    let parse = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let b = s.blocked_cells(side, side, 20.0);
    let cells = t.elapsed().as_secs_f64();
    println!(
        "PNG {side} x {side} ({} bytes): parse {parse:.3} s, {} no-fly polygons, {} buildings; blocked cells of the {side} x {side} grid {cells:.3} s ({} blocked)",
        bytes.len(),
        s.no_fly.len(),
        s.buildings.len(),
        b.iter().filter(|&&x| x).count()
    );

    let text = geojson(zones, &mut rnd);
    let t = Instant::now();
    let s = Scene::from_geojson(&text, size).unwrap();
    let parse = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let b = s.blocked_cells(grid, grid, 20.0);
    let cells = t.elapsed().as_secs_f64();
    println!(
        "GeoJSON {zones} no-fly zones + {zones} buildings ({} bytes): parse {parse:.3} s; blocked cells of the {grid} x {grid} grid {cells:.3} s ({} blocked)",
        text.len(),
        b.iter().filter(|&&x| x).count()
    );
}
