//! A fronthaul rate that follows the UAV: rates given at the nodes of a grid of horizontal
//! positions times altitude levels, interpolated, so that an environment can ask for the rate
//! at every step.
//!
//! [`FronthaulRateMap`] holds a rate (with its Monte Carlo standard error and associated
//! tower) at every node of a uniform `nx x ny` grid over a rectangle, at each of a list of
//! altitude levels. It computes nothing itself: `aru_mimo::fronthaul::build_map` fills it with
//! the ergodic MIMO rate, one Monte Carlo per node, and hands the node data to
//! [`FronthaulRateMap::from_nodes`], which checks the shapes. A query is trilinear: bilinear
//! in `x, y` on the two levels around `h`, linear between them (exact at a level); outside the
//! grid it clamps to the boundary. It allocates nothing and costs a few nanoseconds.
//!
//! Accuracy, at a point `p` with corner weights `w_i` (see [`FronthaulRateMap::accuracy`]):
//! * Monte Carlo: the nodes are independent, so the interpolated value has standard error
//!   `sqrt(sum w_i^2 se_i^2)`, at most the largest corner's;
//! * interpolation: per axis, linear interpolation at the fraction `t` of a cell of width `d`
//!   errs by at most `t (1 - t) d^2 max|f''| / 2`, and the tensor-product errors add. The map
//!   estimates `d^2 max|f''|` by the largest second difference of the node values at the
//!   cell's corners along that axis (for altitude levels, the second divided difference
//!   times the level spacing squared). This is an estimate, not a proof: it is exact where
//!   the curvature is constant over neighbouring cells and is inflated, never deflated on
//!   average, by the nodes' Monte Carlo noise. With two altitude levels there is no second
//!   difference in altitude: the bound is infinite strictly between the levels.

use thiserror::Error;

/// The grid of a [`FronthaulRateMap`]: `nx x ny` uniform nodes over `x_m x y_m` at each
/// altitude level. Node `i` has index `(ih * ny + iy) * nx + ix`.
#[derive(Debug, Clone, PartialEq)]
pub struct FronthaulGrid {
    /// The x range `[min, max]`, m (finite, `min < max`).
    pub x_m: [f64; 2],
    /// The y range `[min, max]`, m (finite, `min < max`).
    pub y_m: [f64; 2],
    /// Nodes along x, at least 2 (spacing `(max - min) / (nx - 1)`).
    pub nx: usize,
    /// Nodes along y, at least 2.
    pub ny: usize,
    /// UAV altitude levels, m: at least one, finite, strictly increasing.
    pub altitudes_m: Vec<f64>,
}

impl FronthaulGrid {
    /// Node spacing along x and y, m.
    fn spacing_m(&self) -> (f64, f64) {
        (
            (self.x_m[1] - self.x_m[0]) / (self.nx - 1) as f64,
            (self.y_m[1] - self.y_m[0]) / (self.ny - 1) as f64,
        )
    }

    /// Checks the grid; the number of nodes on success.
    pub fn check(&self) -> Result<usize, FronthaulMapError> {
        for (name, r) in [("x_m", self.x_m), ("y_m", self.y_m)] {
            if !(r[0].is_finite() && r[1].is_finite() && r[0] < r[1]) {
                return Err(FronthaulMapError::grid(
                    name,
                    format!("{r:?}"),
                    "finite [min, max] with min < max",
                ));
            }
        }
        for (name, n) in [("nx", self.nx), ("ny", self.ny)] {
            if n < 2 {
                return Err(FronthaulMapError::grid(name, n, "at least 2 nodes"));
            }
        }
        let h = &self.altitudes_m;
        if h.is_empty() {
            return Err(FronthaulMapError::grid(
                "altitudes_m",
                "[]",
                "at least one level",
            ));
        }
        if h.iter().any(|v| !v.is_finite()) || h.windows(2).any(|w| w[0] >= w[1]) {
            return Err(FronthaulMapError::grid(
                "altitudes_m",
                format!("{h:?}"),
                "finite and strictly increasing",
            ));
        }
        self.nx
            .checked_mul(self.ny)
            .and_then(|n| n.checked_mul(h.len()))
            .ok_or_else(|| {
                FronthaulMapError::grid(
                    "nx * ny * altitude levels",
                    format!("{} * {} * {}", self.nx, self.ny, h.len()),
                    "a number of nodes that fits in memory",
                )
            })
    }

    /// The UAV position `[x, y, h]` of node `i`, m (the grid must pass
    /// [`FronthaulGrid::check`]; `i` below its node count).
    pub fn position_m(&self, i: usize) -> [f64; 3] {
        let (dx, dy) = self.spacing_m();
        let (nx, ny) = (self.nx, self.ny);
        let (ix, iy, ih) = (i % nx, (i / nx) % ny, i / (nx * ny));
        [
            self.x_m[0] + ix as f64 * dx,
            self.y_m[0] + iy as f64 * dy,
            self.altitudes_m[ih],
        ]
    }
}

/// Node data that does not fit its grid; each names the offending field.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FronthaulMapError {
    /// A grid field is out of its range.
    #[error("{name} = {value} is out of range: {allowed}")]
    Grid {
        /// The field.
        name: &'static str,
        /// Its value, as text.
        value: String,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A per-node vector does not hold one value per node.
    #[error("{name} holds {got} values for {want} nodes")]
    Length {
        /// The vector.
        name: &'static str,
        /// Its length.
        got: usize,
        /// The grid's node count.
        want: usize,
    },
    /// A tower index does not fit the map's storage (u32).
    #[error("tower index {0} is out of range: at most 4294967295")]
    Tower(usize),
}

impl FronthaulMapError {
    fn grid(name: &'static str, value: impl ToString, allowed: &'static str) -> Self {
        Self::Grid {
            name,
            value: value.to_string(),
            allowed,
        }
    }
}

/// One node of a [`FronthaulRateMap`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FronthaulNode {
    /// UAV position `[x, y, h]`, m.
    pub position_m: [f64; 3],
    /// Index of the associated tower.
    pub tower: usize,
    /// The rate there, bit/s/Hz (a Monte Carlo mean).
    pub rate_bps_hz: f64,
    /// The standard error of that mean, bit/s/Hz.
    pub std_error_bps_hz: f64,
    /// The Monte Carlo samples behind it.
    pub trials: usize,
}

/// A fronthaul rate on a grid of positions times altitude levels, interpolated.
#[derive(Debug, Clone, PartialEq)]
pub struct FronthaulRateMap {
    x0: f64,
    dx: f64,
    nx: usize,
    y0: f64,
    dy: f64,
    ny: usize,
    altitudes_m: Vec<f64>,
    /// Node rates, index `(ih * ny + iy) * nx + ix`.
    rates: Vec<f64>,
    std_errors: Vec<f64>,
    towers: Vec<u32>,
    trials: usize,
    /// Per node and axis (x, y, h): the |second difference| that estimates `d^2 |f''|` there.
    curvature: Vec<[f64; 3]>,
}

/// Cell index and fraction along a uniform axis of `n >= 2` nodes, clamped to the grid.
#[inline]
fn locate(v: f64, v0: f64, d: f64, n: usize) -> (usize, f64) {
    let u = ((v - v0) / d).clamp(0.0, (n - 1) as f64);
    // `u` is in [0, n - 1]; the last node belongs to the last cell.
    let i = (u as usize).min(n - 2);
    (i, u - i as f64)
}

/// Level index and fraction along the altitude levels, clamped (fraction 0 at or beyond
/// the ends, so a query there reads one level only).
#[inline]
fn locate_level(h: f64, levels: &[f64]) -> (usize, f64) {
    let n = levels.len();
    if n == 1 || h <= levels[0] {
        return (0, 0.0);
    }
    if h >= levels[n - 1] {
        return (n - 1, 0.0);
    }
    let mut i = 0;
    while i + 2 < n && h >= levels[i + 1] {
        i += 1;
    }
    (i, (h - levels[i]) / (levels[i + 1] - levels[i]))
}

impl FronthaulRateMap {
    /// The map of the node data on `grid`, one value per node in index order
    /// `(ih * ny + iy) * nx + ix` (see [`FronthaulGrid::position_m`]): the rates (bit/s/Hz),
    /// their standard errors, the associated towers, and the Monte Carlo samples per node.
    /// Refuses a grid that fails [`FronthaulGrid::check`] and vectors of another length.
    pub fn from_nodes(
        grid: FronthaulGrid,
        rates: Vec<f64>,
        std_errors: Vec<f64>,
        towers: Vec<usize>,
        trials: usize,
    ) -> Result<Self, FronthaulMapError> {
        let want = grid.check()?;
        for (name, got) in [
            ("rates", rates.len()),
            ("std_errors", std_errors.len()),
            ("towers", towers.len()),
        ] {
            if got != want {
                return Err(FronthaulMapError::Length { name, got, want });
            }
        }
        let towers = towers
            .into_iter()
            .map(|t| u32::try_from(t).map_err(|_| FronthaulMapError::Tower(t)))
            .collect::<Result<Vec<u32>, _>>()?;
        let (dx, dy) = grid.spacing_m();
        let mut map = Self {
            x0: grid.x_m[0],
            dx,
            nx: grid.nx,
            y0: grid.y_m[0],
            dy,
            ny: grid.ny,
            altitudes_m: grid.altitudes_m,
            rates,
            std_errors,
            towers,
            trials,
            curvature: Vec::new(),
        };
        map.curvature = (0..map.rates.len())
            .map(|i| map.second_differences(i))
            .collect();
        Ok(map)
    }

    #[inline]
    fn index(&self, ix: usize, iy: usize, ih: usize) -> usize {
        (ih * self.ny + iy) * self.nx + ix
    }

    /// |second differences| at node `i` along x, y (uniform) and altitude (divided difference
    /// times the squared spacing of each neighbouring interval, the larger); at a boundary node
    /// the adjacent interior node's; NaN in altitude with fewer than three levels.
    fn second_differences(&self, i: usize) -> [f64; 3] {
        let (nx, ny, nh) = (self.nx, self.ny, self.altitudes_m.len());
        let (ix, iy, ih) = (i % nx, (i / nx) % ny, i / (nx * ny));
        let r = |ix: usize, iy: usize, ih: usize| self.rates[self.index(ix, iy, ih)];
        let uniform = |k: usize, n: usize, f: &dyn Fn(usize) -> f64| {
            if n < 3 {
                return f64::NAN;
            }
            let c = k.clamp(1, n - 2);
            (f(c - 1) - 2.0 * f(c) + f(c + 1)).abs()
        };
        let sx = uniform(ix, nx, &|k| r(k, iy, ih));
        let sy = uniform(iy, ny, &|k| r(ix, k, ih));
        let sh = if nh < 3 {
            f64::NAN
        } else {
            let c = ih.clamp(1, nh - 2);
            let h = &self.altitudes_m;
            let (h0, h1, h2) = (h[c - 1], h[c], h[c + 1]);
            let (f0, f1, f2) = (r(ix, iy, c - 1), r(ix, iy, c), r(ix, iy, c + 1));
            // f'' ~ 2 f[h0, h1, h2]; times the wider spacing squared.
            let dd = 2.0 * ((f2 - f1) / (h2 - h1) - (f1 - f0) / (h1 - h0)) / (h2 - h0);
            let w = (h1 - h0).max(h2 - h1);
            (dd * w * w).abs()
        };
        [sx, sy, sh]
    }

    /// The corners and trilinear weights of `p`: `[(node index, weight); 8]` (weights of a
    /// missing upper level are 0 with one level).
    #[inline]
    fn corners(&self, p: [f64; 3]) -> ([usize; 8], [f64; 8], [f64; 3]) {
        let (ix, tx) = locate(p[0], self.x0, self.dx, self.nx);
        let (iy, ty) = locate(p[1], self.y0, self.dy, self.ny);
        let (ih, th) = locate_level(p[2], &self.altitudes_m);
        let ih1 = (ih + 1).min(self.altitudes_m.len() - 1);
        let mut idx = [0; 8];
        let mut w = [0.0; 8];
        let mut k = 0;
        for (h, wh) in [(ih, 1.0 - th), (ih1, th)] {
            for (y, wy) in [(iy, 1.0 - ty), (iy + 1, ty)] {
                for (x, wx) in [(ix, 1.0 - tx), (ix + 1, tx)] {
                    idx[k] = self.index(x, y, h);
                    w[k] = wh * wy * wx;
                    k += 1;
                }
            }
        }
        (idx, w, [tx, ty, th])
    }

    /// The fronthaul rate at the UAV position `p = [x, y, h]` (m), bit/s/Hz:
    /// bilinear in `x, y`, linear between altitude levels, clamped to the grid outside it
    /// (NaN for a NaN coordinate). Allocation-free.
    #[inline]
    pub fn rate_bps_hz(&self, p: [f64; 3]) -> f64 {
        let (ix, tx) = locate(p[0], self.x0, self.dx, self.nx);
        let (iy, ty) = locate(p[1], self.y0, self.dy, self.ny);
        let (ih, th) = locate_level(p[2], &self.altitudes_m);
        let bilinear = |h: usize| {
            let a = self.index(ix, iy, h);
            let b = a + self.nx;
            let r = &self.rates;
            let lo = r[a] + tx * (r[a + 1] - r[a]);
            let hi = r[b] + tx * (r[b + 1] - r[b]);
            lo + ty * (hi - lo)
        };
        let lo = bilinear(ih);
        if th == 0.0 {
            lo
        } else {
            lo + th * (bilinear(ih + 1) - lo)
        }
    }

    /// The accuracy of [`FronthaulRateMap::rate_bps_hz`] at `p`:
    /// `(Monte Carlo standard error, interpolation error bound)`, bit/s/Hz (see the module
    /// documentation for how the bound is estimated; infinite strictly between two levels
    /// when the map has only two).
    pub fn accuracy(&self, p: [f64; 3]) -> (f64, f64) {
        let (idx, w, t) = self.corners(p);
        let se = idx
            .iter()
            .zip(&w)
            .map(|(i, w)| (w * self.std_errors[*i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let mut bound = 0.0;
        for (axis, t) in t.iter().enumerate() {
            if *t == 0.0 || *t == 1.0 {
                continue; // on a node plane: no error along this axis
            }
            let m = idx
                .iter()
                .map(|i| self.curvature[*i][axis])
                .fold(
                    0.0f64,
                    |a, b| if b.is_nan() { f64::INFINITY } else { a.max(b) },
                );
            bound += 0.5 * t * (1.0 - t) * m;
        }
        (se, bound)
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.rates.len()
    }

    /// Node `i` (index `(ih * ny + iy) * nx + ix`), or `None` beyond [`FronthaulRateMap::nodes`].
    pub fn node(&self, i: usize) -> Option<FronthaulNode> {
        let rate = *self.rates.get(i)?;
        let (ix, iy, ih) = (
            i % self.nx,
            (i / self.nx) % self.ny,
            i / (self.nx * self.ny),
        );
        Some(FronthaulNode {
            position_m: [
                self.x0 + ix as f64 * self.dx,
                self.y0 + iy as f64 * self.dy,
                self.altitudes_m[ih],
            ],
            tower: self.towers[i] as usize,
            rate_bps_hz: rate,
            std_error_bps_hz: self.std_errors[i],
            trials: self.trials,
        })
    }

    /// Grid shape `(nx, ny, altitude levels)`.
    pub fn shape(&self) -> (usize, usize, usize) {
        (self.nx, self.ny, self.altitudes_m.len())
    }

    /// The altitude levels, m.
    pub fn altitudes_m(&self) -> &[f64] {
        &self.altitudes_m
    }

    /// The largest Monte Carlo standard error of any node, bit/s/Hz.
    pub fn max_std_error_bps_hz(&self) -> f64 {
        self.std_errors.iter().copied().fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 3 x 3 nodes over [0, 400]^2 (200 m) at `levels`.
    fn grid(levels: Vec<f64>) -> FronthaulGrid {
        FronthaulGrid {
            x_m: [0.0, 400.0],
            y_m: [0.0, 400.0],
            nx: 3,
            ny: 3,
            altitudes_m: levels,
        }
    }

    /// The map of `f` at the nodes of `g`, every node with standard error `se`.
    fn map_of(g: FronthaulGrid, se: f64, f: impl Fn([f64; 3]) -> f64) -> FronthaulRateMap {
        let n = g.check().unwrap();
        let rates = (0..n).map(|i| f(g.position_m(i))).collect();
        FronthaulRateMap::from_nodes(g, rates, vec![se; n], vec![0; n], 100).unwrap()
    }

    #[test]
    fn nodes_are_in_index_order_on_the_grid() {
        let m = map_of(grid(vec![100.0, 150.0, 200.0]), 0.1, |p| p[0] + p[1] + p[2]);
        assert_eq!(m.shape(), (3, 3, 3));
        assert_eq!(m.nodes(), 27);
        assert_eq!(m.altitudes_m(), [100.0, 150.0, 200.0]);
        // Node 5 is (ix, iy, ih) = (2, 1, 0): x = 400, y = 200, h = 100.
        let n = m.node(5).unwrap();
        assert_eq!(n.position_m, [400.0, 200.0, 100.0]);
        assert_eq!(n.rate_bps_hz, 700.0);
        assert_eq!((n.std_error_bps_hz, n.tower, n.trials), (0.1, 0, 100));
        assert_eq!(m.node(27), None);
        assert_eq!(m.max_std_error_bps_hz(), 0.1);
    }

    #[test]
    fn a_trilinear_function_is_reproduced_with_a_zero_bound() {
        let f = |p: [f64; 3]| 1.0 + 0.01 * p[0] - 0.02 * p[1] + 0.005 * p[2];
        let m = map_of(grid(vec![100.0, 150.0, 200.0]), 0.2, f);
        for p in [
            [13.0, 387.0, 112.0],
            [222.0, 222.0, 125.0],
            [301.0, 117.0, 163.0],
        ] {
            assert!((m.rate_bps_hz(p) - f(p)).abs() < 1e-12, "{p:?}");
            let (se, bound) = m.accuracy(p);
            assert!(bound < 1e-12, "{p:?}: {bound}");
            assert!(se > 0.0 && se <= 0.2);
        }
        // At a cell's centre the 8 corners weigh 1/8 each: se / sqrt(8).
        let (se, _) = m.accuracy([100.0, 100.0, 125.0]);
        assert!((se - 0.2 / 8f64.sqrt()).abs() < 1e-15);
        // Outside the box: clamped to the boundary; NaN stays NaN.
        assert!((m.rate_bps_hz([-50.0, 500.0, 90.0]) - f([0.0, 400.0, 100.0])).abs() < 1e-12);
        assert!((m.rate_bps_hz([900.0, 0.0, 250.0]) - f([400.0, 0.0, 200.0])).abs() < 1e-12);
        assert!(m.rate_bps_hz([f64::NAN, 0.0, 150.0]).is_nan());
    }

    #[test]
    fn the_bound_is_the_exact_error_of_a_quadratic() {
        // f = x^2: linear interpolation errs by t (1 - t) d^2 exactly, the bound's value.
        let m = map_of(grid(vec![100.0, 150.0, 200.0]), 0.0, |p| p[0] * p[0]);
        for x in [10.0, 50.0, 100.0, 170.0, 333.0] {
            let p = [x, 37.0, 150.0];
            let err = (m.rate_bps_hz(p) - x * x).abs();
            let (se, bound) = m.accuracy(p);
            assert_eq!(se, 0.0);
            assert!((err - bound).abs() < 1e-9 * bound, "{x}: {err} vs {bound}");
        }
        // Two levels: nothing estimates the curvature in altitude between them.
        let two = map_of(grid(vec![100.0, 200.0]), 0.0, |p| p[2]);
        assert_eq!(two.accuracy([50.0, 50.0, 150.0]).1, f64::INFINITY);
        assert_eq!(two.accuracy([50.0, 50.0, 200.0]).1, 0.0);
        // One level: constant in altitude.
        let one = map_of(grid(vec![150.0]), 0.0, |p| p[0] + p[1]);
        assert_eq!(
            one.rate_bps_hz([10.0, 20.0, 100.0]),
            one.rate_bps_hz([10.0, 20.0, 190.0])
        );
    }

    #[test]
    fn node_data_that_does_not_fit_is_refused_not_a_panic() {
        let ok = grid(vec![100.0, 200.0]);
        let n = ok.check().unwrap();
        assert_eq!(n, 18);
        let build = |g: FronthaulGrid, n: usize, towers: Vec<usize>| {
            FronthaulRateMap::from_nodes(g, vec![1.0; n], vec![0.0; n], towers, 10)
        };
        let named = |g: FronthaulGrid| match build(g, n, vec![0; n]) {
            Err(FronthaulMapError::Grid { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            named(FronthaulGrid {
                nx: 1,
                ..ok.clone()
            }),
            "nx"
        );
        assert_eq!(
            named(FronthaulGrid {
                ny: 0,
                ..ok.clone()
            }),
            "ny"
        );
        let x_m = [10.0, 10.0];
        assert_eq!(named(FronthaulGrid { x_m, ..ok.clone() }), "x_m");
        let y_m = [0.0, f64::NAN];
        assert_eq!(named(FronthaulGrid { y_m, ..ok.clone() }), "y_m");
        for altitudes_m in [vec![], vec![200.0, 100.0], vec![f64::INFINITY]] {
            assert_eq!(
                named(FronthaulGrid {
                    altitudes_m,
                    ..ok.clone()
                }),
                "altitudes_m"
            );
        }
        let huge = FronthaulGrid {
            nx: usize::MAX / 2,
            ny: 3,
            ..ok.clone()
        };
        assert_eq!(named(huge), "nx * ny * altitude levels");
        assert_eq!(
            build(ok.clone(), n - 1, vec![0; n]).unwrap_err(),
            FronthaulMapError::Length {
                name: "rates",
                got: 17,
                want: 18
            }
        );
        assert!(matches!(
            build(ok.clone(), n, vec![0; n + 1]),
            Err(FronthaulMapError::Length { name: "towers", .. })
        ));
        if usize::BITS > 32 {
            let mut towers = vec![0; n];
            towers[3] = u32::MAX as usize + 1;
            assert!(matches!(
                build(ok.clone(), n, towers),
                Err(FronthaulMapError::Tower(_))
            ));
        }
        assert!(build(ok, n, vec![0; n]).is_ok());
    }
}
