//! Scene files: a researcher's own city for aru.
//!
//! A scene holds the flyable **area** (any simple polygon; by default the configuration's
//! rectangle `[0, x_m] x [0, y_m]`), **no-fly zones** (polygons the UAV may not enter),
//! **buildings** (footprint polygons with a roof height: prisms that block the line of sight,
//! indexed with an R-tree), and optionally hand-placed **clusters** and **towers** that replace
//! the generated ones. Coordinates are local metres from the area's origin (x east, y north).
//!
//! Two formats, both parsed from memory (this crate does no file I/O):
//!
//! * [`Scene::from_geojson`]: a GeoJSON FeatureCollection. Every feature has a string property
//!   `"kind"`: `"area"`, `"no-fly"` or `"building"` (with a number `"height_m"`) on a Polygon or
//!   MultiPolygon, `"cluster"` (optional `"tx_power_dbm"`, `"antennas"`, `"height_m"`) or
//!   `"tower"` (optional `"height_m"`) on a Point.
//! * [`Scene::from_png`]: a uavSim / uav_data_harvesting mask, one pixel per cell, the first
//!   row at the north edge: red `#ff0000` a no-fly zone; yellow `#ffff00` a building the UAV
//!   may not enter (a no-fly zone and a building of the default height); green `#00ff00` a
//!   building the UAV may fly over (it blocks the line of sight only); blue `#0000ff` a start
//!   or landing cell (free; kept in [`Scene::landing_cells`] and drawn, A and B still come
//!   from the configuration); white or black free. Any other colour is an error naming the
//!   pixel.
//!
//! Errors name the feature (its index in the collection, from 0) or the pixel, what is wrong
//! and, where one is known, a `hint:`. Hostile files are bounded: every coordinate finite and
//! within [`COORDINATE_SIDES`] area sides of the origin, a PNG at most [`MAX_PNG_SIDE`] per
//! side and [`MAX_PNG_PIXELS`] in all (checked from its header), and [`estimate_bytes`] tells
//! the memory a file will take before it is parsed. A mask is read in runs: each horizontal
//! run of one colour in a row is one rectangle.
//!
//! Geometry used by the scenarios and the radio:
//!
//! * [`Scene::line_of_sight`]: LoS unless the segment between the two antennas passes strictly
//!   below a building's roof while above its footprint (the R-tree gives the buildings whose
//!   bounding box meets the segment's, so the cost grows with the buildings near the segment).
//! * [`Scene::blocked_cells`]: a grid cell is blocked when its **centre** lies outside the area,
//!   inside a no-fly zone, or inside a building at least as high as the altitude flown (a
//!   scanline fill of each polygon over the rows of centres; [`Scene::is_blocked`] for one
//!   point goes through R-trees of the buildings and the no-fly zones).

use aru_params::{Checks, FieldError, Section};
use geo::{Coord, LineString, Polygon, Validation};
use rstar::{AABB, RTree, RTreeObject};
use serde_json::Value;
use std::fmt;

/// `[scene]`: the scene file a configuration names (read by the front end, which passes its
/// bytes on) and the roof height of a PNG mask's buildings.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFileParams {
    /// Path of a `.geojson` (or `.json`) FeatureCollection or a uavSim `.png` mask; empty for
    /// none.
    pub file: String,
    /// Roof height of a PNG mask's buildings, m.
    pub building_height_m: f64,
}

impl Section for SceneFileParams {
    type Checked = ();
    fn check(&self) -> Result<(), Vec<FieldError>> {
        let mut c = Checks::new();
        c.range(
            "building_height_m",
            self.building_height_m,
            0.0,
            1.0e4,
            " m",
        );
        c.finish(|| ())
    }
}

/// What went wrong in a scene file, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// Where: a feature index, a pixel, or the file as a whole.
    pub location: Location,
    /// What is wrong.
    pub what: String,
    /// How to fix it, where known.
    pub hint: Option<String>,
}

/// Where in a scene file an error is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// The file as a whole (bad JSON, not a FeatureCollection, a bad PNG).
    File,
    /// A feature, by its index in the collection (from 0).
    Feature(usize),
    /// A PNG pixel `(column, row)`, row 0 at the top.
    Pixel(u32, u32),
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.location {
            Location::File => {}
            Location::Feature(i) => write!(f, "feature {i}: ")?,
            Location::Pixel(x, y) => write!(f, "pixel ({x}, {y}): ")?,
        }
        write!(f, "{}", self.what)?;
        if let Some(h) = &self.hint {
            write!(f, "; hint: {h}")?;
        }
        Ok(())
    }
}

impl std::error::Error for SceneError {}

fn err(location: Location, what: impl Into<String>, hint: Option<&str>) -> SceneError {
    SceneError {
        location,
        what: what.into(),
        hint: hint.map(str::to_string),
    }
}

/// A building: a footprint polygon and its roof height.
#[derive(Debug, Clone, PartialEq)]
pub struct Building {
    /// Footprint, m (exterior ring and holes, closed).
    pub footprint: Polygon<f64>,
    /// Roof height above the ground, m.
    pub height_m: f64,
    /// The feature it came from (for a PNG the row-major index of its run's first pixel).
    pub feature: usize,
}

/// A hand-placed cluster of IoT nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cluster {
    /// Position `[x_m, y_m]`.
    pub xy_m: [f64; 2],
    /// Antenna height, m (`None`: the configuration's `nodes.height_m`).
    pub height_m: Option<f64>,
    /// Transmit power, dBm (`None`: `nodes.tx_power_dbm`).
    pub tx_power_dbm: Option<f64>,
    /// Antennas (`None`: `nodes.antennas`).
    pub antennas: Option<usize>,
    /// The feature it came from.
    pub feature: usize,
}

/// A hand-placed tower.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tower {
    /// Position `[x_m, y_m]`.
    pub xy_m: [f64; 2],
    /// Array height above the ground, m (`None`: `towers.height_m`).
    pub height_m: Option<f64>,
    /// The feature it came from.
    pub feature: usize,
}

/// A building's bounding box in the R-tree, with the building's index.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Boxed {
    lo: [f64; 2],
    hi: [f64; 2],
    index: usize,
}

impl RTreeObject for Boxed {
    type Envelope = AABB<[f64; 2]>;
    fn envelope(&self) -> Self::Envelope {
        AABB::from_corners(self.lo, self.hi)
    }
}

/// A parsed and validated scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The rectangle of the configuration, `[x_m, y_m]`.
    pub size_m: [f64; 2],
    /// The flyable area.
    pub area: Polygon<f64>,
    /// Whether the area is the default rectangle (no `"area"` feature).
    pub area_is_default: bool,
    /// No-fly zones.
    pub no_fly: Vec<Polygon<f64>>,
    /// Buildings.
    pub buildings: Vec<Building>,
    /// Hand-placed clusters (empty: the generated ones stay).
    pub clusters: Vec<Cluster>,
    /// Hand-placed towers (empty: the configured ones stay).
    pub towers: Vec<Tower>,
    /// PNG only: the blue start/landing cells `(column, row from the south)`.
    pub landing_cells: Vec<[usize; 2]>,
    index: RTree<Boxed>,
    no_fly_index: RTree<Boxed>,
}

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Polygon<f64> {
    Polygon::new(
        LineString::from(vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]),
        vec![],
    )
}

fn bbox(p: &Polygon<f64>) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for c in p.exterior().coords() {
        lo = [lo[0].min(c.x), lo[1].min(c.y)];
        hi = [hi[0].max(c.x), hi[1].max(c.y)];
    }
    (lo, hi)
}

/// Even-odd point in polygon over every ring (holes excluded). Points on an edge may go
/// either way.
#[inline]
pub fn inside(p: &Polygon<f64>, x: f64, y: f64) -> bool {
    let mut odd = false;
    for ring in std::iter::once(p.exterior()).chain(p.interiors()) {
        let c = &ring.0;
        for w in c.windows(2) {
            let (a, b) = (w[0], w[1]);
            if (a.y > y) != (b.y > y) && x < a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y) {
                odd = !odd;
            }
        }
    }
    odd
}

/// The first and one past the last index `i` in `0..n` whose centre `(i + 0.5) * step` can lie
/// in `[lo, hi]` (one cell of margin each side; everything when the bounds are not finite).
fn centre_span(lo: f64, hi: f64, step: f64, n: usize) -> (usize, usize) {
    let (a, b) = (lo / step - 0.5, hi / step - 0.5);
    if !(a.is_finite() && b.is_finite()) {
        return (0, n);
    }
    let first = (a.floor() - 1.0).max(0.0).min(n as f64) as usize;
    let last = (b.floor() + 2.0).max(0.0).min(n as f64) as usize;
    (first, last.max(first))
}

/// Marks in `out` (row-major, `nx x ny` cells of `step` m) every cell whose centre lies inside
/// `p`, exactly as [`inside`] decides it: along each row of centres, a centre is inside when
/// an odd number of the row's edge crossings lie strictly to its right.
fn fill(p: &Polygon<f64>, nx: usize, ny: usize, step: [f64; 2], out: &mut [bool]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for c in std::iter::once(p.exterior())
        .chain(p.interiors())
        .flat_map(|r| r.coords())
    {
        lo = [lo[0].min(c.x), lo[1].min(c.y)];
        hi = [hi[0].max(c.x), hi[1].max(c.y)];
    }
    let (row0, row1) = centre_span(lo[1], hi[1], step[1], ny);
    let mut xs: Vec<f64> = Vec::new();
    for iy in row0..row1 {
        let y = (iy as f64 + 0.5) * step[1];
        xs.clear();
        for ring in std::iter::once(p.exterior()).chain(p.interiors()) {
            for w in ring.0.windows(2) {
                let (a, b) = (w[0], w[1]);
                if (a.y > y) != (b.y > y) {
                    let x = a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y);
                    // A NaN crossing is never to the right of a point (`x < NaN` is false).
                    if !x.is_nan() {
                        xs.push(x);
                    }
                }
            }
        }
        if xs.is_empty() {
            continue;
        }
        xs.sort_unstable_by(f64::total_cmp);
        let n = xs.len();
        // Left of every crossing the count is n: only an odd n (never, for closed rings)
        // makes those centres inside.
        let (col0, col1) = if !n.is_multiple_of(2) {
            (0, nx)
        } else {
            centre_span(xs[0], xs[n - 1], step[0], nx)
        };
        let row = &mut out[iy * nx..(iy + 1) * nx];
        let mut j = 0; // crossings at or left of the centre
        for (ix, cell) in row.iter_mut().enumerate().take(col1).skip(col0) {
            let x = (ix as f64 + 0.5) * step[0];
            while j < n && xs[j] <= x {
                j += 1;
            }
            if !(n - j).is_multiple_of(2) {
                *cell = true;
            }
        }
    }
}

/// Whether the segment `a -> b` passes strictly below the roof of `b_` while over its
/// footprint.
fn crosses(building: &Building, a: [f64; 3], b: [f64; 3]) -> bool {
    let h = building.height_m;
    if a[2] >= h && b[2] >= h {
        return false;
    }
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let z = |t: f64| a[2] + t * (b[2] - a[2]);
    let fp = &building.footprint;
    if dx == 0.0 && dy == 0.0 {
        return inside(fp, a[0], a[1]) && a[2].min(b[2]) < h;
    }
    // Parameters where the horizontal segment crosses an edge.
    let mut ts: [f64; 64] = [0.0; 64];
    let mut n = 0;
    let mut heap: Vec<f64> = Vec::new();
    for ring in std::iter::once(fp.exterior()).chain(fp.interiors()) {
        for w in ring.0.windows(2) {
            let (p, q) = (w[0], w[1]);
            let (ex, ey) = (q.x - p.x, q.y - p.y);
            let den = dx * ey - dy * ex;
            if den == 0.0 {
                continue;
            }
            let (wx, wy) = (p.x - a[0], p.y - a[1]);
            let t = (wx * ey - wy * ex) / den;
            let u = (wx * dy - wy * dx) / den;
            if t > 0.0 && t < 1.0 && (0.0..=1.0).contains(&u) {
                if n < ts.len() {
                    ts[n] = t;
                    n += 1;
                } else {
                    heap.push(t);
                }
            }
        }
    }
    let mut all: Vec<f64>;
    let cuts: &mut [f64] = if heap.is_empty() {
        &mut ts[..n]
    } else {
        all = ts[..n].to_vec();
        all.extend(heap);
        &mut all
    };
    cuts.sort_unstable_by(f64::total_cmp);
    let mut t0 = 0.0;
    for i in 0..=cuts.len() {
        let t1 = if i < cuts.len() { cuts[i] } else { 1.0 };
        if t1 > t0 {
            let tm = 0.5 * (t0 + t1);
            if inside(fp, a[0] + tm * dx, a[1] + tm * dy) && z(t0).min(z(t1)) < h {
                return true;
            }
        }
        t0 = t1;
    }
    false
}

fn num(
    props: &serde_json::Map<String, Value>,
    key: &str,
    i: usize,
) -> Result<Option<f64>, SceneError> {
    match props.get(key) {
        None | Some(Value::Null) => Ok(None),
        Some(Value::Number(n)) => match n.as_f64() {
            Some(v) if v.is_finite() => Ok(Some(v)),
            _ => Err(err(
                Location::Feature(i),
                format!("\"{key}\" is not a finite number"),
                None,
            )),
        },
        Some(v) => Err(err(
            Location::Feature(i),
            format!("\"{key}\" = {v} is not a number"),
            None,
        )),
    }
}

/// How far from the origin a scene file's coordinates may lie, in multiples of the area's
/// longer side: 100 sides is room for zones drawn well past the area's edge, and keeps every
/// product of coordinate differences in the geometry (at most about 4e4 sides squared, the
/// area's side at most 1e6 m) finite and precise; 1e200 m would overflow to NaN in the
/// inside test and silently drop a zone.
pub const COORDINATE_SIDES: f64 = 100.0;

/// The largest absolute coordinate of a scene over `size_m`, m ([`COORDINATE_SIDES`] times
/// its longer side).
pub fn coordinate_bound_m(size_m: [f64; 2]) -> f64 {
    COORDINATE_SIDES * size_m[0].max(size_m[1])
}

/// A position `[x, y]` of feature `i`, both finite and within `bound` of the origin.
fn position(p: &geojson::Position, i: usize, bound: f64) -> Result<Coord<f64>, SceneError> {
    if p.len() < 2 {
        return Err(err(
            Location::Feature(i),
            "a position has fewer than 2 coordinates",
            None,
        ));
    }
    let (x, y) = (p[0], p[1]);
    if !(x.is_finite() && y.is_finite() && x.abs() <= bound && y.abs() <= bound) {
        return Err(err(
            Location::Feature(i),
            format!(
                "the position ({}, {}) m is out of range; allowed x and y in [-{b}, {b}] m ({} times the area's longer side)",
                aru_params::num(x),
                aru_params::num(y),
                COORDINATE_SIDES,
                b = aru_params::num(bound)
            ),
            Some(
                "coordinates are local metres from the area's origin (x east, y north), not degrees or another projection",
            ),
        ));
    }
    Ok(Coord { x, y })
}

fn polygon_of(
    rings: &[Vec<geojson::Position>],
    i: usize,
    bound: f64,
) -> Result<Polygon<f64>, SceneError> {
    let ring = |r: &Vec<geojson::Position>| -> Result<LineString<f64>, SceneError> {
        let mut cs = Vec::with_capacity(r.len());
        for p in r {
            cs.push(position(p, i, bound)?);
        }
        Ok(LineString::new(cs))
    };
    let Some(ext) = rings.first() else {
        return Err(err(Location::Feature(i), "a polygon without rings", None));
    };
    let mut ext = ring(ext)?;
    ext.close();
    let holes = rings[1..].iter().map(ring).collect::<Result<Vec<_>, _>>()?;
    let p = Polygon::new(ext, holes);
    if let Some(e) = p.validation_errors().first() {
        return Err(err(
            Location::Feature(i),
            format!("invalid polygon: {e}"),
            Some("a polygon must be simple: its boundary may not cross or touch itself"),
        ));
    }
    Ok(p)
}

/// Largest side of a PNG mask, pixels: the gridworld's largest side
/// (`aru_uav::cells::MAX_CELLS_PER_SIDE`, 1000 cells). A uavSim mask is one pixel per cell, so
/// a wider mask has more columns than any grid aru can fly over it; its 79-byte header may
/// still declare 100000 x 100000 pixels (30 GB of RGB), so the header is checked first.
pub const MAX_PNG_SIDE: usize = 1000;
/// Largest number of pixels of a PNG mask: a full 1000 x 1000 grid, the most cells of one
/// level (`aru_uav::cells::MAX_STATES` counts 4 million over the levels of a 3-D grid, which
/// share one mask). At most 4 MB of RGBA pixels are decoded.
pub const MAX_PNG_PIXELS: usize = MAX_PNG_SIDE * MAX_PNG_SIDE;
/// What the PNG decoder may allocate besides the pixels, bytes (its own limit).
const PNG_DECODER_BYTES: usize = 16_000_000;

/// Largest memory a scene may need, bytes ([`estimate_bytes`]): 1 GB. The largest PNG mask
/// (a 1000 x 1000 checkerboard, half a million one-pixel runs) needs about a third of it; a
/// GeoJSON file of up to about 60 MB fits. A front end may lower it to its own memory limit.
pub const MAX_SCENE_BYTES: u64 = 1_000_000_000;
/// Bytes a parsed scene holds per rectangle of a PNG mask, at most: the footprint (a polygon of
/// five points, 176 bytes with its allocations), the building (16 more), a copy as a no-fly
/// zone for a yellow run (176), their R-tree entries and the tree's nodes. Measured: about 520
/// bytes per run of the worst mask (the checkerboard, 267 MB at its peak); stated with a
/// margin.
pub const PNG_BYTES_PER_RUN: u64 = 640;
/// Peak bytes parsing a GeoJSON text takes per byte of text, at most: the JSON tree and the
/// GeoJSON geometry held at once (a position `[1,2]` of 5 bytes becomes two JSON numbers of 32
/// bytes in a vector, then a vector of two `f64`s, with their allocations), then the polygons
/// and the R-trees. Measured: 10.4 for one-digit integer coordinates (the costliest per
/// byte; 8.1 MB of 1 m squares peak at 84 MB above the process's own 15 MB), 4.5 for 15-digit
/// ones; stated with a margin.
pub const GEOJSON_BYTES_PER_TEXT_BYTE: u64 = 16;

/// The memory parsing a scene file takes, bytes, without building it: for a PNG its header
/// is checked against [`MAX_PNG_SIDE`] and [`MAX_PNG_PIXELS`] and its pixels decoded (at most
/// 4 MB) and counted in runs; for GeoJSON it is a bound from the text's length
/// ([`GEOJSON_BYTES_PER_TEXT_BYTE`]). Errors are those [`Scene::from_png`] would give.
pub fn estimate_bytes(bytes: &[u8], png: bool) -> Result<u64, SceneError> {
    if !png {
        return Ok((bytes.len() as u64).saturating_mul(GEOJSON_BYTES_PER_TEXT_BYTE));
    }
    let raster = Raster::decode(bytes)?;
    let runs = raster.runs()?.len() as u64;
    Ok((raster.buf.len() as u64).saturating_add(runs.saturating_mul(PNG_BYTES_PER_RUN)))
}

/// What a pixel of a PNG mask is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Class {
    NoFly,
    Building { no_fly: bool },
    Landing,
}

/// A horizontal run of pixels of one class in one row (row 0 at the top).
#[derive(Debug, Clone, Copy)]
struct Run {
    row: usize,
    col: usize,
    len: usize,
    class: Class,
}

/// A decoded PNG mask: 8-bit pixels, `channels` per pixel.
struct Raster {
    width: usize,
    height: usize,
    channels: usize,
    buf: Vec<u8>,
}

impl Raster {
    /// Decodes a PNG of at most [`MAX_PNG_SIDE`] per side and [`MAX_PNG_PIXELS`] pixels,
    /// checking its declared size before allocating anything for its pixels.
    fn decode(bytes: &[u8]) -> Result<Self, SceneError> {
        let bad =
            |e: &dyn fmt::Display| err(Location::File, format!("not a readable PNG: {e}"), None);
        let mut dec = png::Decoder::new_with_limits(
            std::io::Cursor::new(bytes),
            png::Limits {
                bytes: PNG_DECODER_BYTES,
            },
        );
        dec.set_transformations(png::Transformations::normalize_to_color8());
        let (w, h) = {
            let info = dec.read_header_info().map_err(|e| bad(&e))?;
            (info.width as usize, info.height as usize)
        };
        if w > MAX_PNG_SIDE || h > MAX_PNG_SIDE || w.saturating_mul(h) > MAX_PNG_PIXELS {
            return Err(err(
                Location::File,
                format!(
                    "the PNG declares {w} x {h} pixels; allowed at most {MAX_PNG_SIDE} per side and {MAX_PNG_PIXELS} in all (one pixel per cell, and the gridworld has at most {MAX_PNG_SIDE} cells per side)"
                ),
                Some("downsample the mask to the grid's resolution (one pixel per cell)"),
            ));
        }
        let mut reader = dec.read_info().map_err(|e| bad(&e))?;
        let size = reader
            .output_buffer_size()
            .ok_or_else(|| err(Location::File, "the PNG is too large", None))?;
        let mut buf = vec![0; size];
        let info = reader.next_frame(&mut buf).map_err(|e| bad(&e))?;
        let channels = match info.color_type {
            png::ColorType::Rgb => 3,
            png::ColorType::Rgba => 4,
            png::ColorType::Grayscale => 1,
            png::ColorType::GrayscaleAlpha => 2,
            png::ColorType::Indexed => {
                return Err(err(
                    Location::File,
                    "an indexed PNG that did not expand",
                    None,
                ));
            }
        };
        let (width, height) = (info.width as usize, info.height as usize);
        buf.truncate(width * height * channels);
        Ok(Self {
            width,
            height,
            channels,
            buf,
        })
    }

    /// The runs of non-free pixels, row by row from the top, left to right; an unknown colour
    /// is an error naming its pixel.
    fn runs(&self) -> Result<Vec<Run>, SceneError> {
        let (w, ch) = (self.width, self.channels);
        let mut out: Vec<Run> = Vec::new();
        for row in 0..self.height {
            let mut open: Option<Run> = None;
            for col in 0..w {
                let o = (row * w + col) * ch;
                let (r, g, b) = if ch >= 3 {
                    (self.buf[o], self.buf[o + 1], self.buf[o + 2])
                } else {
                    (self.buf[o], self.buf[o], self.buf[o])
                };
                let class = match (r, g, b) {
                    (255, 255, 255) | (0, 0, 0) => None,
                    (255, 0, 0) => Some(Class::NoFly),
                    (255, 255, 0) => Some(Class::Building { no_fly: true }),
                    (0, 255, 0) => Some(Class::Building { no_fly: false }),
                    (0, 0, 255) => Some(Class::Landing),
                    _ => {
                        return Err(err(
                            Location::Pixel(col as u32, row as u32),
                            format!("unknown colour #{r:02x}{g:02x}{b:02x}"),
                            Some(
                                "uavSim's colours: red #ff0000 no-fly, yellow #ffff00 building, green #00ff00 building flown over, blue #0000ff start/landing, white or black free",
                            ),
                        ));
                    }
                };
                match (&mut open, class) {
                    (Some(run), Some(c)) if run.class == c => run.len += 1,
                    (_, class) => {
                        out.extend(open.take());
                        open = class.map(|class| Run {
                            row,
                            col,
                            len: 1,
                            class,
                        });
                    }
                }
            }
            out.extend(open);
        }
        Ok(out)
    }
}

/// The kinds a feature may have.
pub const KINDS: [&str; 5] = ["area", "no-fly", "building", "cluster", "tower"];

impl Scene {
    /// An empty scene over the rectangle `[0, x_m] x [0, y_m]`.
    pub fn empty(size_m: [f64; 2]) -> Self {
        Self {
            size_m,
            area: rect(0.0, 0.0, size_m[0], size_m[1]),
            area_is_default: true,
            no_fly: vec![],
            buildings: vec![],
            clusters: vec![],
            towers: vec![],
            landing_cells: vec![],
            index: RTree::new(),
            no_fly_index: RTree::new(),
        }
    }

    /// Parses and validates a GeoJSON FeatureCollection over the configuration's rectangle
    /// `size_m = [x_m, y_m]` (see the crate docs for the properties).
    pub fn from_geojson(text: &str, size_m: [f64; 2]) -> Result<Self, SceneError> {
        let fc: geojson::FeatureCollection = text.parse().map_err(|e| {
            err(
                Location::File,
                format!("not a GeoJSON FeatureCollection: {e}"),
                Some("the file must be {\"type\": \"FeatureCollection\", \"features\": [...]}"),
            )
        })?;
        let mut s = Self::empty(size_m);
        let bound = coordinate_bound_m(size_m);
        let mut area_feature = None;
        for (i, f) in fc.features.iter().enumerate() {
            let empty = serde_json::Map::new();
            let props = f.properties.as_ref().unwrap_or(&empty);
            let kind = match props.get("kind") {
                Some(Value::String(k)) => k.as_str(),
                _ => {
                    return Err(err(
                        Location::Feature(i),
                        "no string property \"kind\"",
                        Some(
                            "give \"kind\": one of \"area\", \"no-fly\", \"building\", \"cluster\", \"tower\"",
                        ),
                    ));
                }
            };
            if !KINDS.contains(&kind) {
                return Err(err(
                    Location::Feature(i),
                    format!("unknown kind \"{kind}\""),
                    Some("one of \"area\", \"no-fly\", \"building\", \"cluster\", \"tower\""),
                ));
            }
            let Some(g) = &f.geometry else {
                return Err(err(
                    Location::Feature(i),
                    format!("a \"{kind}\" without geometry"),
                    None,
                ));
            };
            use geojson::GeometryValue as G;
            match kind {
                "area" | "no-fly" | "building" => {
                    let polys = match &g.value {
                        G::Polygon { coordinates } => vec![polygon_of(coordinates, i, bound)?],
                        G::MultiPolygon { coordinates } => coordinates
                            .iter()
                            .map(|c| polygon_of(c, i, bound))
                            .collect::<Result<_, _>>()?,
                        _ => {
                            return Err(err(
                                Location::Feature(i),
                                format!("a \"{kind}\" must be a Polygon or MultiPolygon"),
                                None,
                            ));
                        }
                    };
                    match kind {
                        "area" => {
                            if area_feature.is_some() || polys.len() != 1 {
                                return Err(err(
                                    Location::Feature(i),
                                    "a second area polygon",
                                    Some("give exactly one \"area\" Polygon"),
                                ));
                            }
                            let (lo, hi) = bbox(&polys[0]);
                            let tol = 1e-9 * size_m[0].max(size_m[1]);
                            if lo[0] < -tol
                                || lo[1] < -tol
                                || hi[0] > size_m[0] + tol
                                || hi[1] > size_m[1] + tol
                            {
                                return Err(err(
                                    Location::Feature(i),
                                    format!(
                                        "the area reaches outside [0, {}] x [0, {}] m",
                                        size_m[0], size_m[1]
                                    ),
                                    Some("enlarge area.x_m / area.y_m or move the polygon"),
                                ));
                            }
                            area_feature = Some(i);
                            s.area = polys.into_iter().next().expect("one polygon");
                            s.area_is_default = false;
                        }
                        "no-fly" => s.no_fly.extend(polys),
                        _ => {
                            let Some(h) = num(props, "height_m", i)? else {
                                return Err(err(
                                    Location::Feature(i),
                                    "a building without \"height_m\"",
                                    Some("give its roof height in metres, e.g. \"height_m\": 30"),
                                ));
                            };
                            if h <= 0.0 {
                                return Err(err(
                                    Location::Feature(i),
                                    format!("height_m = {h} is out of range; allowed > 0 m"),
                                    None,
                                ));
                            }
                            for footprint in polys {
                                s.buildings.push(Building {
                                    footprint,
                                    height_m: h,
                                    feature: i,
                                });
                            }
                        }
                    }
                }
                _ => {
                    let G::Point { coordinates } = &g.value else {
                        return Err(err(
                            Location::Feature(i),
                            format!("a \"{kind}\" must be a Point"),
                            None,
                        ));
                    };
                    let c = position(coordinates, i, bound)?;
                    let xy_m = [c.x, c.y];
                    let height_m = num(props, "height_m", i)?;
                    if kind == "cluster" {
                        let antennas = match num(props, "antennas", i)? {
                            None => None,
                            Some(a) if a >= 1.0 && a.fract() == 0.0 && a <= 1024.0 => {
                                Some(a as usize)
                            }
                            Some(a) => {
                                return Err(err(
                                    Location::Feature(i),
                                    format!(
                                        "antennas = {a} is out of range; allowed an integer 1 to 1024"
                                    ),
                                    None,
                                ));
                            }
                        };
                        s.clusters.push(Cluster {
                            xy_m,
                            height_m,
                            tx_power_dbm: num(props, "tx_power_dbm", i)?,
                            antennas,
                            feature: i,
                        });
                    } else {
                        s.towers.push(Tower {
                            xy_m,
                            height_m,
                            feature: i,
                        });
                    }
                }
            }
        }
        s.finish()?;
        Ok(s)
    }

    /// Parses a uavSim PNG mask (see the crate docs), one pixel per cell over the rectangle
    /// `size_m`; buildings get `building_height_m`. A mask larger than [`MAX_PNG_SIDE`] per
    /// side or [`MAX_PNG_PIXELS`] in all is refused from its header, before any pixel buffer
    /// is allocated. Each horizontal run of pixels of one colour in a row becomes one
    /// rectangle (one no-fly zone, one building): the union of its pixels, so the blocked
    /// cells and the line of sight are those of the pixels one by one.
    pub fn from_png(
        bytes: &[u8],
        size_m: [f64; 2],
        building_height_m: f64,
    ) -> Result<Self, SceneError> {
        let raster = Raster::decode(bytes)?;
        let runs = raster.runs()?;
        let (w, h) = (raster.width, raster.height);
        let (px, py) = (size_m[0] / w as f64, size_m[1] / h as f64);
        let mut s = Self::empty(size_m);
        for r in runs {
            let iy = h - 1 - r.row;
            let cell = rect(
                r.col as f64 * px,
                iy as f64 * py,
                (r.col + r.len) as f64 * px,
                (iy + 1) as f64 * py,
            );
            let feature = r.row * w + r.col;
            match r.class {
                Class::NoFly => s.no_fly.push(cell),
                Class::Building { no_fly } => {
                    if no_fly {
                        s.no_fly.push(cell.clone());
                    }
                    s.buildings.push(Building {
                        footprint: cell,
                        height_m: building_height_m,
                        feature,
                    });
                }
                Class::Landing => {
                    s.landing_cells
                        .extend((r.col..r.col + r.len).map(|col| [col, iy]));
                }
            }
        }
        s.finish()?;
        Ok(s)
    }

    /// Builds the R-tree and checks what involves several features.
    fn finish(&mut self) -> Result<(), SceneError> {
        let boxed = |(index, p): (usize, &Polygon<f64>)| {
            let (lo, hi) = bbox(p);
            Boxed { lo, hi, index }
        };
        self.index = RTree::bulk_load(
            self.buildings
                .iter()
                .map(|b| &b.footprint)
                .enumerate()
                .map(boxed)
                .collect(),
        );
        self.no_fly_index = RTree::bulk_load(self.no_fly.iter().enumerate().map(boxed).collect());
        for c in &self.clusters {
            let [x, y] = c.xy_m;
            if !inside(&self.area, x, y) {
                return Err(err(
                    Location::Feature(c.feature),
                    format!("the cluster at ({x}, {y}) m lies outside the area"),
                    None,
                ));
            }
            if let Some(b) = self.building_at(x, y) {
                return Err(err(
                    Location::Feature(c.feature),
                    format!(
                        "the cluster at ({x}, {y}) m lies inside the building of feature {}",
                        b.feature
                    ),
                    Some("move the cluster to the street"),
                ));
            }
        }
        for t in &self.towers {
            let [x, y] = t.xy_m;
            let [sx, sy] = self.size_m;
            if !((0.0..=sx).contains(&x) && (0.0..=sy).contains(&y)) {
                return Err(err(
                    Location::Feature(t.feature),
                    format!(
                        "the tower at ({}, {}) m lies outside the area [0, {}] x [0, {}] m",
                        aru_params::num(x),
                        aru_params::num(y),
                        aru_params::num(sx),
                        aru_params::num(sy)
                    ),
                    Some("move the tower into the area, or enlarge area.x_m / area.y_m"),
                ));
            }
            if let Some(b) = self.building_at(x, y)
                && t.height_m.is_none_or(|h| h <= b.height_m)
            {
                return Err(err(
                    Location::Feature(t.feature),
                    format!(
                        "the tower at ({x}, {y}) m stands inside the building of feature {} ({} m high) without a \"height_m\" above its roof",
                        b.feature, b.height_m
                    ),
                    Some("give the tower a height_m above the roof (a mast on the roof)"),
                ));
            }
        }
        Ok(())
    }

    /// The tallest building whose footprint holds `(x, y)`, if any.
    pub fn building_at(&self, x: f64, y: f64) -> Option<&Building> {
        self.index
            .locate_in_envelope_intersecting(AABB::from_point([x, y]))
            .map(|b| &self.buildings[b.index])
            .filter(|b| inside(&b.footprint, x, y))
            .max_by(|a, b| a.height_m.total_cmp(&b.height_m))
    }

    /// Whether a UAV at `(x, y)` and `altitude_m` is somewhere it may not be: outside the area,
    /// in a no-fly zone, or inside a building at least as high.
    pub fn is_blocked(&self, x: f64, y: f64, altitude_m: f64) -> bool {
        !inside(&self.area, x, y)
            || self
                .no_fly_index
                .locate_in_envelope_intersecting(AABB::from_point([x, y]))
                .any(|z| inside(&self.no_fly[z.index], x, y))
            || self
                .building_at(x, y)
                .is_some_and(|b| b.height_m >= altitude_m)
    }

    /// The blocked cells of an `nx x ny` grid over the rectangle at `altitude_m`, row-major
    /// from the origin (`iy * nx + ix`): a cell is blocked when its centre is (see
    /// [`Scene::is_blocked`]). Each polygon is filled row by row of cell centres (a scanline
    /// fill over its bounding box, the crossings computed as [`inside`] computes them), so the
    /// cost grows with the cells the polygons cover and their edges, not with cells times
    /// zones; [`Scene::blocked_cells_direct`] is the same answer cell by cell.
    pub fn blocked_cells(&self, nx: usize, ny: usize, altitude_m: f64) -> Vec<bool> {
        let (cx, cy) = (self.size_m[0] / nx as f64, self.size_m[1] / ny as f64);
        let mut in_area = vec![false; nx * ny];
        fill(&self.area, nx, ny, [cx, cy], &mut in_area);
        let mut out: Vec<bool> = in_area.into_iter().map(|a| !a).collect();
        for p in &self.no_fly {
            fill(p, nx, ny, [cx, cy], &mut out);
        }
        for b in self.buildings.iter().filter(|b| b.height_m >= altitude_m) {
            fill(&b.footprint, nx, ny, [cx, cy], &mut out);
        }
        out
    }

    /// [`Scene::blocked_cells`] by testing every cell's centre with [`Scene::is_blocked`]
    /// (the reference the fast path is tested against).
    pub fn blocked_cells_direct(&self, nx: usize, ny: usize, altitude_m: f64) -> Vec<bool> {
        let (cx, cy) = (self.size_m[0] / nx as f64, self.size_m[1] / ny as f64);
        let mut out = Vec::with_capacity(nx * ny);
        for iy in 0..ny {
            for ix in 0..nx {
                out.push(self.is_blocked(
                    (ix as f64 + 0.5) * cx,
                    (iy as f64 + 0.5) * cy,
                    altitude_m,
                ));
            }
        }
        out
    }

    /// The buildings that could block a segment between the two points: those whose bounding
    /// box meets the segment's and whose roof is above the lower end.
    pub fn candidates(&self, a: [f64; 3], b: [f64; 3]) -> impl Iterator<Item = usize> + '_ {
        let env = AABB::from_corners(
            [a[0].min(b[0]), a[1].min(b[1])],
            [a[0].max(b[0]), a[1].max(b[1])],
        );
        let low = a[2].min(b[2]);
        self.index
            .locate_in_envelope_intersecting(env)
            .map(|b| b.index)
            .filter(move |&i| self.buildings[i].height_m > low)
    }

    /// The buildings whose bounding box meets the box `lo..hi` and whose roof is above
    /// `low_z_m`: every building that can block a segment inside that box whose lower end is
    /// at `low_z_m` or higher.
    pub fn candidates_in(&self, lo: [f64; 2], hi: [f64; 2], low_z_m: f64) -> Vec<u32> {
        let mut v: Vec<u32> = self
            .index
            .locate_in_envelope_intersecting(AABB::from_corners(lo, hi))
            .map(|b| b.index as u32)
            .filter(|&i| self.buildings[i as usize].height_m > low_z_m)
            .collect();
        v.sort_unstable();
        v
    }

    /// The bounding box `[x_lo, y_lo, x_hi, y_hi]` of building `i`'s footprint, m.
    pub fn bounding_box(&self, i: usize) -> [f64; 4] {
        let (lo, hi) = bbox(&self.buildings[i].footprint);
        [lo[0], lo[1], hi[0], hi[1]]
    }

    /// Whether building `i` blocks the segment `a -> b`.
    #[inline]
    pub fn blocks(&self, i: usize, a: [f64; 3], b: [f64; 3]) -> bool {
        crosses(&self.buildings[i], a, b)
    }

    /// Line of sight between `a` and `b` (`[x_m, y_m, z_m]` each): true unless the segment
    /// passes strictly below a building's roof while over its footprint.
    pub fn line_of_sight(&self, a: [f64; 3], b: [f64; 3]) -> bool {
        !self
            .candidates(a, b)
            .any(|i| crosses(&self.buildings[i], a, b))
    }

    /// Number of buildings.
    pub fn num_buildings(&self) -> usize {
        self.buildings.len()
    }

    /// The tallest roof, m (0 without buildings).
    pub fn max_height_m(&self) -> f64 {
        self.buildings
            .iter()
            .map(|b| b.height_m)
            .fold(0.0, f64::max)
    }
}
