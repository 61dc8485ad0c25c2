//! The ergodic MIMO fronthaul rate that follows the UAV: [`build_map`] computes
//! [`fronthaul_ergodic_bps_hz`] on a grid of horizontal positions times altitude levels into
//! an [`aru_radio::FronthaulRateMap`], which interpolates it, so that an environment can ask
//! for the rate at every step.
//!
//! A rate per sub-region at one altitude ignores where the UAV is inside the sub-region and
//! at which altitude level it flies. The map holds the rate at every node of a uniform
//! `nx x ny` grid over a rectangle, at each of a list of altitude levels; each node is
//! associated with the tower of lowest mean path loss there (as `aru-uav`'s scene does) and
//! draws its Monte Carlo from its own RNG seeded from `(seed, node index)`, so the map is the
//! same whatever the number of threads. The interpolation, its cost and its accuracy (Monte
//! Carlo standard error and interpolation bound) are described in
//! [`aru_radio::fronthaul_map`].

use crate::MimoError;
use crate::capacity::{Estimate, FronthaulSpec, chunk_rng, fronthaul_ergodic_bps_hz};
use aru_radio::{FronthaulGrid, FronthaulRateMap};
use rayon::prelude::*;

/// What [`build_map`] computes.
#[derive(Debug, Clone)]
pub struct FronthaulMapSpec {
    /// The link; its `trials` are the channel draws per node.
    pub link: FronthaulSpec,
    /// Tower positions `[x, y, z]`, m (at least one).
    pub towers_m: Vec<[f64; 3]>,
    /// The grid's x range `[min, max]`, m (`min < max`).
    pub x_m: [f64; 2],
    /// The grid's y range `[min, max]`, m (`min < max`).
    pub y_m: [f64; 2],
    /// Nodes along x, 2 to 4096 (spacing `(max - min) / (nx - 1)`).
    pub nx: usize,
    /// Nodes along y, 2 to 4096.
    pub ny: usize,
    /// UAV altitude levels, m, strictly increasing, 1 to 64 of them.
    pub altitudes_m: Vec<f64>,
}

/// Most nodes a map may hold.
pub const MAX_NODES: usize = 4_000_000;

impl FronthaulMapSpec {
    /// Range checks, naming the field.
    pub fn check(&self) -> Result<(), MimoError> {
        self.link.check()?;
        if self.towers_m.is_empty() {
            return Err(MimoError::range("towers_m", "[]", "at least one tower"));
        }
        if let Some(t) = self
            .towers_m
            .iter()
            .find(|t| t.iter().any(|v| !v.is_finite()))
        {
            return Err(MimoError::range(
                "towers_m",
                format!("{t:?}"),
                "finite coordinates",
            ));
        }
        for (name, r) in [("x_m", self.x_m), ("y_m", self.y_m)] {
            if !(r[0].is_finite() && r[1].is_finite() && r[0] < r[1]) {
                return Err(MimoError::range(
                    name,
                    format!("{r:?}"),
                    "finite [min, max] with min < max",
                ));
            }
        }
        for (name, n) in [("nx", self.nx), ("ny", self.ny)] {
            if !(2..=4096).contains(&n) {
                return Err(MimoError::range(name, n, "2 to 4096"));
            }
        }
        let h = &self.altitudes_m;
        if h.is_empty() || h.len() > 64 {
            return Err(MimoError::range("altitudes_m", h.len(), "1 to 64 levels"));
        }
        if h.iter().any(|v| !v.is_finite()) || h.windows(2).any(|w| w[0] >= w[1]) {
            return Err(MimoError::range(
                "altitudes_m",
                format!("{h:?}"),
                "finite and strictly increasing",
            ));
        }
        let nodes = self.nx * self.ny * h.len();
        if nodes > MAX_NODES {
            return Err(MimoError::range(
                "nx * ny * altitude levels",
                nodes,
                "at most 4e6",
            ));
        }
        Ok(())
    }
}

/// Computes the rate at every node of `spec`'s grid, in parallel on the rayon pool; node `i`
/// (index `(ih * ny + iy) * nx + ix`) is associated with [`best_tower`] and draws from
/// [`chunk_rng`]`(seed, i)`, so the map is bit-identical for a seed whatever the thread count.
pub fn build_map(spec: &FronthaulMapSpec, seed: u64) -> Result<FronthaulRateMap, MimoError> {
    spec.check()?;
    let grid = FronthaulGrid {
        x_m: spec.x_m,
        y_m: spec.y_m,
        nx: spec.nx,
        ny: spec.ny,
        altitudes_m: spec.altitudes_m.clone(),
    };
    let count = grid.check()?;
    let nodes: Vec<Result<(Estimate, usize), MimoError>> = (0..count)
        .into_par_iter()
        .map(|i| {
            let p = grid.position_m(i);
            let tower = best_tower(&spec.link, &spec.towers_m, p);
            let mut rng = chunk_rng(seed, i as u64);
            fronthaul_ergodic_bps_hz(&spec.link, p, spec.towers_m[tower], &mut rng)
                .map(|e| (e, tower))
        })
        .collect();
    let mut rates = Vec::with_capacity(nodes.len());
    let mut std_errors = Vec::with_capacity(nodes.len());
    let mut towers = Vec::with_capacity(nodes.len());
    for n in nodes {
        let (e, t) = n?;
        rates.push(e.mean);
        std_errors.push(e.std_error);
        towers.push(t);
    }
    FronthaulRateMap::from_nodes(grid, rates, std_errors, towers, spec.link.trials)
        .map_err(MimoError::from)
}

/// The tower of lowest mean A2G path loss from `p` (the first on a tie).
pub fn best_tower(link: &FronthaulSpec, towers_m: &[[f64; 3]], p: [f64; 3]) -> usize {
    let mut best = (0, f64::INFINITY);
    for (j, t) in towers_m.iter().enumerate() {
        let pl = link.model.path_loss_db(p, *t);
        if pl < best.1 {
            best = (j, pl);
        }
    }
    best.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A refusal case: an edit of a valid spec and the field its error must name.
    type Refusal = (fn(&mut FronthaulMapSpec), &'static str);
    use crate::capacity::LargeScale;
    use aru_radio::{A2gModel, Environment, LosModel};

    fn link(trials: usize) -> FronthaulSpec {
        FronthaulSpec {
            model: A2gModel::new(Environment::TABLE_I, 6e9, LosModel::Corrected),
            tx_power_dbm: 30.0,
            noise_dbm: -97.0,
            uav_antennas: 2,
            tower_rows: 25,
            tower_cols: 4,
            paths: 3,
            k_factor_db: 10.0,
            trials,
            large_scale: LargeScale::Conditional,
        }
    }

    fn spec(n: usize, trials: usize) -> FronthaulMapSpec {
        FronthaulMapSpec {
            link: link(trials),
            towers_m: vec![[0.0, 400.0, 25.0]],
            x_m: [0.0, 400.0],
            y_m: [0.0, 400.0],
            nx: n,
            ny: n,
            altitudes_m: vec![100.0, 150.0, 200.0],
        }
    }

    #[test]
    fn nodes_are_the_direct_monte_carlo_with_their_own_rng() {
        let s = spec(3, 200);
        let m = build_map(&s, 7).unwrap();
        assert_eq!(m.shape(), (3, 3, 3));
        for i in 0..m.nodes() {
            let n = m.node(i).unwrap();
            let want = fronthaul_ergodic_bps_hz(
                &s.link,
                n.position_m,
                s.towers_m[0],
                &mut chunk_rng(7, i as u64),
            )
            .unwrap();
            assert_eq!(
                (n.rate_bps_hz, n.std_error_bps_hz, n.trials),
                (want.mean, want.std_error, want.n),
                "node {i}"
            );
            // The map passes through its nodes (exactly up to the rounding of t = 1).
            assert!(
                (m.rate_bps_hz(n.position_m) - want.mean).abs() < 1e-12,
                "node {i}"
            );
        }
        // Node 5 is (ix, iy, ih) = (2, 1, 0): x = 400, y = 200, h = 100.
        assert_eq!(m.node(5).unwrap().position_m, [400.0, 200.0, 100.0]);
        assert_eq!(m.node(m.nodes()), None);
    }

    #[test]
    fn same_map_whatever_the_thread_count() {
        let s = spec(4, 100);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let a = one.install(|| build_map(&s, 3)).unwrap();
        let b = two.install(|| build_map(&s, 3)).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, build_map(&s, 4).unwrap());
    }

    #[test]
    fn interpolation_is_trilinear_and_clamps_outside() {
        let m = build_map(&spec(3, 50), 1).unwrap();
        let r = |i: usize| m.node(i).unwrap().rate_bps_hz;
        // Midway between nodes 0 (0, 0, 100) and 1 (200, 0, 100): their mean.
        assert!((m.rate_bps_hz([100.0, 0.0, 100.0]) - 0.5 * (r(0) + r(1))).abs() < 1e-12);
        // Centre of the first cell at h = 125: the mean of its 8 corners.
        let corners = [0, 1, 3, 4, 9, 10, 12, 13];
        let mean = corners.iter().map(|i| r(*i)).sum::<f64>() / 8.0;
        assert!((m.rate_bps_hz([100.0, 100.0, 125.0]) - mean).abs() < 1e-12);
        // A quarter of the way in x, three quarters in y, level 150 exactly.
        let (a, b, c, d) = (r(9), r(10), r(12), r(13));
        let want = 0.25 * (0.75 * d + 0.25 * b) + 0.75 * (0.75 * c + 0.25 * a);
        assert!((m.rate_bps_hz([50.0, 150.0, 150.0]) - want).abs() < 1e-12);
        // Outside the box: clamped to the boundary.
        assert!((m.rate_bps_hz([-50.0, 500.0, 90.0]) - r(6)).abs() < 1e-12);
        assert!((m.rate_bps_hz([900.0, 0.0, 250.0]) - r(20)).abs() < 1e-12);
        assert!(m.rate_bps_hz([f64::NAN, 0.0, 150.0]).is_nan());
        // A one-level map is exact at its level and constant in h.
        let mut s = spec(3, 50);
        s.altitudes_m = vec![150.0];
        let one = build_map(&s, 1).unwrap();
        assert_eq!(
            one.rate_bps_hz([10.0, 20.0, 100.0]),
            one.rate_bps_hz([10.0, 20.0, 190.0])
        );
    }

    #[test]
    fn each_node_uses_the_tower_of_lowest_mean_path_loss() {
        let mut s = spec(5, 20);
        s.towers_m = vec![[0.0, 400.0, 25.0], [400.0, 0.0, 25.0]];
        let m = build_map(&s, 2).unwrap();
        for i in 0..m.nodes() {
            let n = m.node(i).unwrap();
            let [x, y, _] = n.position_m;
            // Symmetric towers: the nearer one (off the diagonal y = x).
            if y > x {
                assert_eq!(n.tower, 0, "{:?}", n.position_m);
            } else if y < x {
                assert_eq!(n.tower, 1, "{:?}", n.position_m);
            }
        }
    }

    #[test]
    fn refusals_name_the_field() {
        let cases: [Refusal; 8] = [
            (|s| s.nx = 1, "nx"),
            (|s| s.ny = 5000, "ny"),
            (|s| s.x_m = [10.0, 10.0], "x_m"),
            (|s| s.y_m = [0.0, f64::NAN], "y_m"),
            (|s| s.altitudes_m = vec![150.0, 100.0], "altitudes_m"),
            (|s| s.altitudes_m.clear(), "altitudes_m"),
            (|s| s.towers_m.clear(), "towers_m"),
            (|s| s.link.trials = 0, "trials"),
        ];
        for (edit, field) in cases {
            let mut s = spec(3, 10);
            edit(&mut s);
            let e = build_map(&s, 0).unwrap_err();
            assert!(
                matches!(&e, MimoError::OutOfRange { name, .. } if *name == field),
                "{field}: {e}"
            );
        }
        let mut s = spec(3, 10);
        s.link.tx_power_dbm = f64::INFINITY;
        assert!(build_map(&s, 0).is_err());
    }

    /// Accuracy against direct Monte Carlo at off-grid points: the difference must lie within
    /// 4 combined standard errors plus the map's interpolation bound, and the bound must be
    /// small enough to say something. 9 x 9 nodes (50 m) x 3 levels, 2000 draws per node;
    /// direct Monte Carlo with 20 000 draws at 12 points off every node plane.
    #[test]
    fn matches_direct_monte_carlo_off_the_grid() {
        let s = spec(9, 2000);
        let m = build_map(&s, 11).unwrap();
        let direct_link = link(20_000);
        let points = [
            [13.0, 387.0, 112.0],
            [61.0, 333.0, 131.0],
            [137.0, 271.0, 177.0],
            [222.0, 222.0, 125.0],
            [301.0, 117.0, 163.0],
            [389.0, 11.0, 104.0],
            [77.0, 19.0, 188.0],
            [163.0, 391.0, 140.0],
            [258.0, 342.0, 119.0],
            [345.0, 260.0, 171.0],
            [29.0, 171.0, 196.0],
            [199.0, 88.0, 157.0],
        ];
        for (k, p) in points.iter().enumerate() {
            let direct = fronthaul_ergodic_bps_hz(
                &direct_link,
                *p,
                s.towers_m[0],
                &mut chunk_rng(99, k as u64),
            )
            .unwrap();
            let got = m.rate_bps_hz(*p);
            let (se, bound) = m.accuracy(*p);
            let tol = 4.0 * (se * se + direct.std_error * direct.std_error).sqrt() + bound;
            let diff = (got - direct.mean).abs();
            eprintln!(
                "{p:?}: map {got:.4} direct {:.4} (se {:.4}) diff {diff:.4} map se {se:.4} bound {bound:.4}",
                direct.mean, direct.std_error
            );
            assert!(diff <= tol, "{p:?}: map {got} direct {direct:?} tol {tol}");
            // The bound says something: under 3% of the rate (measured: at most 2.5%, near
            // the tower where the rate is most curved).
            assert!(
                bound < 0.03 * got,
                "{p:?}: bound {bound} of {got} says nothing"
            );
        }
    }
}
