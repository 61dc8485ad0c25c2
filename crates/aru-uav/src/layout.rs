//! The scenario layout (docs/model.md §1): area, sub-regions, node clusters, towers.

use aru_params::{Checks, FieldError, Section, num};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

/// `[area]`: the area flown over and its sub-regions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AreaParams {
    /// Width along x, m.
    pub x_m: f64,
    /// Height along y, m.
    pub y_m: f64,
    /// Sub-region width, m.
    pub subregion_x_m: f64,
    /// Sub-region height, m.
    pub subregion_y_m: f64,
}

impl Section for AreaParams {
    type Checked = ();
    fn check(&self) -> Result<(), Vec<FieldError>> {
        let mut c = Checks::new();
        c.range("x_m", self.x_m, 1.0, 1.0e6, " m");
        c.range("y_m", self.y_m, 1.0, 1.0e6, " m");
        for (field, side_key, len, sub) in [
            ("subregion_x_m", "area.x_m", self.x_m, self.subregion_x_m),
            ("subregion_y_m", "area.y_m", self.y_m, self.subregion_y_m),
        ] {
            if !(sub.is_finite() && sub >= 1.0 && sub <= len.max(1.0)) {
                c.push(
                    field,
                    format!(
                        "{} is out of range; allowed [1, {}] m (at most {side_key})",
                        num(sub),
                        num(len.max(1.0))
                    ),
                );
            } else if len.is_finite() {
                let n = (len / sub).round();
                if n < 1.0 || (n * sub - len).abs() > 1e-6 * len {
                    c.push_hint(
                        field,
                        format!(
                            "{} m does not divide the area side {side_key} = {} m into whole sub-regions",
                            num(sub),
                            num(len)
                        ),
                        format!("use a divisor of {}, e.g. {}", num(len), num(len / n.max(1.0))),
                    );
                }
            }
        }
        c.finish(|| ())
    }
}

impl AreaParams {
    /// Sub-regions along x and y (the area must have passed its check).
    pub fn subregions(&self) -> (usize, usize) {
        (
            ((self.x_m / self.subregion_x_m).round() as usize).max(1),
            ((self.y_m / self.subregion_y_m).round() as usize).max(1),
        )
    }
}

/// `[nodes]`: the IoT node clusters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodesParams {
    /// Half-width of each cluster's offset from its sub-region centre, m (at most half a
    /// sub-region: a rule with `[area]`, checked by the configuration).
    pub cluster_offset_m: f64,
    /// Seed of the layout's random stream.
    pub layout_seed: u64,
    /// Ground height of the nodes, m (below the UAV's lowest altitude: a rule with `[uav]`).
    pub height_m: f64,
    /// Transmit power of each cluster, dBm.
    pub tx_power_dbm: f64,
    /// Transmit antennas per cluster.
    pub antennas: usize,
}

/// The range of a cluster's transmit power, dBm (`nodes.tx_power_dbm`, and a scene file's
/// `"tx_power_dbm"`).
pub const TX_POWER_DBM: [f64; 2] = [-50.0, 60.0];
/// Most transmit antennas of a cluster (`nodes.antennas`, and a scene file's `"antennas"`).
pub const MAX_NODE_ANTENNAS: usize = 64;

impl Section for NodesParams {
    type Checked = ();
    fn check(&self) -> Result<(), Vec<FieldError>> {
        let mut c = Checks::new();
        c.range(
            "layout_seed",
            self.layout_seed as f64,
            0.0,
            i64::MAX as f64,
            "",
        );
        let [lo, hi] = TX_POWER_DBM;
        c.range("tx_power_dbm", self.tx_power_dbm, lo, hi, " dBm");
        c.count("antennas", self.antennas, 1, MAX_NODE_ANTENNAS);
        c.finish(|| ())
    }
}

/// Largest number of antennas at any node of the MIMO link (aru-mimo's limit).
pub const MAX_TOWER_ANTENNAS: usize = 1024;

/// `[towers]`: the CU/DU towers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TowersParams {
    /// Positions `[x_m, y_m]`.
    pub positions_m: Vec<[f64; 2]>,
    /// Height of every tower's array, m (below the UAV's lowest altitude: a rule with
    /// `[uav]`).
    pub height_m: f64,
    /// Rows of each tower's uniform rectangular array.
    pub array_rows: usize,
    /// Columns of each tower's uniform rectangular array.
    pub array_cols: usize,
}

impl Section for TowersParams {
    type Checked = ();
    fn check(&self) -> Result<(), Vec<FieldError>> {
        let mut c = Checks::new();
        c.list("positions_m", &self.positions_m, 1, |p| {
            (!(p[0].is_finite() && p[1].is_finite()))
                .then(|| format!("[{}, {}] must be finite [x_m, y_m]", num(p[0]), num(p[1])))
        });
        c.count("array_rows", self.array_rows, 1, MAX_TOWER_ANTENNAS);
        c.count("array_cols", self.array_cols, 1, MAX_TOWER_ANTENNAS);
        if self.array_rows * self.array_cols > MAX_TOWER_ANTENNAS {
            c.push(
                "array_cols",
                format!(
                    "{} x {} = {} tower antennas; the MIMO link accepts at most {MAX_TOWER_ANTENNAS}",
                    self.array_rows,
                    self.array_cols,
                    self.array_rows * self.array_cols
                ),
            );
        }
        c.finish(|| ())
    }
}

/// Parameters of a layout, from checked `[area]`, `[nodes]` and `[towers]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LayoutSpec {
    /// Area width along x, m.
    pub x_m: f64,
    /// Area height along y, m.
    pub y_m: f64,
    /// Sub-region width, m (divides `x_m`).
    pub subregion_x_m: f64,
    /// Sub-region height, m (divides `y_m`).
    pub subregion_y_m: f64,
    /// Half-width of the uniform offset of each cluster from its sub-region centre, m.
    pub cluster_offset_m: f64,
    /// Ground height of the IoT nodes, m.
    pub node_height_m: f64,
    /// Tower positions `[x_m, y_m]`.
    pub towers_xy_m: Vec<[f64; 2]>,
    /// Tower (array) height, m.
    pub tower_height_m: f64,
}

impl LayoutSpec {
    /// The layout of checked sections.
    pub fn new(area: &AreaParams, nodes: &NodesParams, towers: &TowersParams) -> Self {
        Self {
            x_m: area.x_m,
            y_m: area.y_m,
            subregion_x_m: area.subregion_x_m,
            subregion_y_m: area.subregion_y_m,
            cluster_offset_m: nodes.cluster_offset_m,
            node_height_m: nodes.height_m,
            towers_xy_m: towers.positions_m.clone(),
            tower_height_m: towers.height_m,
        }
    }
}

/// A concrete layout: cluster and tower positions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Layout {
    /// Area width, m.
    pub x_m: f64,
    /// Area height, m.
    pub y_m: f64,
    /// Sub-region width, m.
    pub subregion_x_m: f64,
    /// Sub-region height, m.
    pub subregion_y_m: f64,
    /// Sub-regions along x.
    pub nx: usize,
    /// Sub-regions along y.
    pub ny: usize,
    /// Cluster positions `[x_m, y_m, z_m]`, row-major: index `iy * nx + ix`.
    pub clusters_m: Vec<[f64; 3]>,
    /// Tower positions `[x_m, y_m, z_m]`.
    pub towers_m: Vec<[f64; 3]>,
    /// The cluster serving each sub-region (row-major): the sub-region's own cluster for a
    /// generated layout, the nearest hand-placed one to its centre for [`Layout::place`].
    pub serving: Vec<usize>,
    /// The sub-region of each cluster (whose access model its links use).
    pub cluster_subregion: Vec<usize>,
}

impl Layout {
    /// Places one cluster per sub-region at its centre plus a uniform offset drawn from `rng`
    /// (the draws are x then y for each sub-region in row-major order; none when the offset
    /// is 0). `spec` comes from checked sections ([`LayoutSpec::new`]).
    pub fn generate<R: Rng + ?Sized>(spec: &LayoutSpec, rng: &mut R) -> Self {
        let nx = ((spec.x_m / spec.subregion_x_m).round() as usize).max(1);
        let ny = ((spec.y_m / spec.subregion_y_m).round() as usize).max(1);
        let off = spec.cluster_offset_m;
        let mut clusters_m = Vec::with_capacity(nx * ny);
        for iy in 0..ny {
            for ix in 0..nx {
                let cx = (ix as f64 + 0.5) * spec.subregion_x_m;
                let cy = (iy as f64 + 0.5) * spec.subregion_y_m;
                let (dx, dy) = if off > 0.0 {
                    (rng.random_range(-off..=off), rng.random_range(-off..=off))
                } else {
                    (0.0, 0.0)
                };
                clusters_m.push([cx + dx, cy + dy, spec.node_height_m]);
            }
        }
        let towers_m = spec
            .towers_xy_m
            .iter()
            .map(|t| [t[0], t[1], spec.tower_height_m])
            .collect();
        Self {
            x_m: spec.x_m,
            y_m: spec.y_m,
            subregion_x_m: spec.subregion_x_m,
            subregion_y_m: spec.subregion_y_m,
            nx,
            ny,
            serving: (0..nx * ny).collect(),
            cluster_subregion: (0..nx * ny).collect(),
            clusters_m,
            towers_m,
        }
    }

    /// Replaces the clusters (when `clusters_m` is not empty) and the towers (when `towers_m`
    /// is not empty) by hand-placed ones: each sub-region is then served by the cluster
    /// nearest to its centre (the lowest index on a tie), and each cluster's links use the
    /// access model of the sub-region it stands in.
    pub fn place(&mut self, clusters_m: Vec<[f64; 3]>, towers_m: Vec<[f64; 3]>) {
        if !clusters_m.is_empty() {
            self.cluster_subregion = clusters_m
                .iter()
                .map(|c| self.subregion_at(c[0], c[1]))
                .collect();
            self.serving = (0..self.subregions())
                .map(|s| {
                    let [x, y] = self.subregion_centre(s);
                    let d2 = |c: &[f64; 3]| (c[0] - x).powi(2) + (c[1] - y).powi(2);
                    (0..clusters_m.len())
                        .min_by(|&a, &b| d2(&clusters_m[a]).total_cmp(&d2(&clusters_m[b])))
                        .expect("at least one cluster")
                })
                .collect();
            self.clusters_m = clusters_m;
        }
        if !towers_m.is_empty() {
            self.towers_m = towers_m;
        }
    }

    /// The position of the cluster serving sub-region `s`.
    #[inline]
    pub fn served_cluster_m(&self, s: usize) -> [f64; 3] {
        self.clusters_m[self.serving[s]]
    }

    /// Number of sub-regions.
    pub fn subregions(&self) -> usize {
        self.nx * self.ny
    }

    /// The sub-region containing horizontal position `(x_m, y_m)`; positions outside the
    /// area are clamped to the nearest sub-region.
    #[inline]
    pub fn subregion_at(&self, x_m: f64, y_m: f64) -> usize {
        let ix = ((x_m / self.subregion_x_m).floor().max(0.0) as usize).min(self.nx - 1);
        let iy = ((y_m / self.subregion_y_m).floor().max(0.0) as usize).min(self.ny - 1);
        iy * self.nx + ix
    }

    /// Centre `[x_m, y_m]` of sub-region `i`.
    pub fn subregion_centre(&self, i: usize) -> [f64; 2] {
        let ix = i % self.nx;
        let iy = i / self.nx;
        [
            (ix as f64 + 0.5) * self.subregion_x_m,
            (iy as f64 + 0.5) * self.subregion_y_m,
        ]
    }

    /// The handover box: while serving sub-region `i` from its centre plus an offset in
    /// `[-serve_offset_m, serve_offset_m]^2`, the UAV hands over when it leaves the box.
    /// Returns the neighbouring sub-region a position hands over to, or `None` while inside.
    pub fn handover(
        &self,
        serving: usize,
        x_m: f64,
        y_m: f64,
        serve_offset_m: f64,
    ) -> Option<usize> {
        let c = self.subregion_centre(serving);
        let inside = (x_m - c[0]).abs() <= serve_offset_m && (y_m - c[1]).abs() <= serve_offset_m;
        if inside {
            None
        } else {
            let to = self.subregion_at(x_m, y_m);
            (to != serving).then_some(to)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn generate(spec: &LayoutSpec, seed: u64) -> Layout {
        Layout::generate(spec, &mut Xoshiro256PlusPlus::seed_from_u64(seed))
    }

    fn spec() -> LayoutSpec {
        LayoutSpec {
            x_m: 400.0,
            y_m: 240.0,
            subregion_x_m: 80.0,
            subregion_y_m: 80.0,
            cluster_offset_m: 30.0,
            node_height_m: 1.5,
            towers_xy_m: vec![[0.0, 400.0]],
            tower_height_m: 25.0,
        }
    }

    #[test]
    fn non_square_area_has_right_grid_and_clusters_in_their_boxes() {
        let l = generate(&spec(), 7);
        assert_eq!((l.nx, l.ny), (5, 3));
        assert_eq!(l.clusters_m.len(), 15);
        for (i, c) in l.clusters_m.iter().enumerate() {
            let cc = l.subregion_centre(i);
            assert!((c[0] - cc[0]).abs() <= 30.0 && (c[1] - cc[1]).abs() <= 30.0);
            assert_eq!(
                l.subregion_at(c[0], c[1]),
                i,
                "cluster {i} stays in its sub-region"
            );
            assert_eq!(c[2], 1.5);
        }
        assert_eq!(l.towers_m, vec![[0.0, 400.0, 25.0]]);
    }

    #[test]
    fn the_rng_is_reproducible_and_matters() {
        let a = generate(&spec(), 7);
        let b = generate(&spec(), 7);
        assert_eq!(a, b);
        assert_ne!(a.clusters_m, generate(&spec(), 8).clusters_m);
    }

    #[test]
    fn centres_and_lookup() {
        let mut s = spec();
        s.y_m = 400.0;
        let l = generate(&s, 7);
        assert_eq!(l.subregion_centre(0), [40.0, 40.0]);
        assert_eq!(l.subregion_centre(24), [360.0, 360.0]);
        assert_eq!(l.subregion_at(0.0, 0.0), 0);
        assert_eq!(
            l.subregion_at(400.0, 400.0),
            24,
            "the far edge belongs to the last cell"
        );
        assert_eq!(l.subregion_at(81.0, 0.0), 1);
        assert_eq!(l.subregion_at(-5.0, 500.0), 20, "outside clamps");
    }

    #[test]
    fn handover_box() {
        let mut s = spec();
        s.y_m = 400.0;
        let l = generate(&s, 7);
        // Serving sub-region 6 (centre 120, 120).
        assert_eq!(l.handover(6, 150.0, 90.0, 40.0), None);
        assert_eq!(l.handover(6, 161.0, 120.0, 40.0), Some(7), "east neighbour");
        assert_eq!(l.handover(6, 120.0, 79.0, 40.0), Some(1), "south neighbour");
    }
}
