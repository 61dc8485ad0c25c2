//! A numerical witness of non-convexity (docs/model.md §4).
//!
//! For a function `f` being maximised on a regular grid, a maximisation problem is convex only
//! if `f` is concave: `f((p + q) / 2) >= (f(p) + f(q)) / 2` for every pair. A witness is a pair
//! `p, q` (with their midpoint on the grid) where `f_mid < (f_p + f_q) / 2`. The search tries
//! every grid point `p` against `q = p + 2d` for offsets `d` in every direction up to half
//! of the grid (log-spaced lengths) and keeps the pair of largest violation.

use serde::Serialize;

/// A pair of points whose midpoint lies below the chord of a maximised function.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Witness {
    /// First point `[x_m, y_m]`.
    pub p: [f64; 2],
    /// Second point `[x_m, y_m]`.
    pub q: [f64; 2],
    /// `f(p)`.
    pub f_p: f64,
    /// `f(q)`.
    pub f_q: f64,
    /// `f((p + q) / 2)`.
    pub f_mid: f64,
}

impl Witness {
    /// `(f_p + f_q) / 2 - f_mid`: positive for a real witness.
    pub fn violation(&self) -> f64 {
        0.5 * (self.f_p + self.f_q) - self.f_mid
    }
}

/// Values of `f` on a regular grid: `values[iy * nx + ix]` at `(xs[ix], ys[iy])`.
/// NaN marks points outside the feasible set; they are never part of a witness.
pub struct Grid<'a> {
    /// x coordinates, m.
    pub xs: &'a [f64],
    /// y coordinates, m.
    pub ys: &'a [f64],
    /// Row-major values.
    pub values: &'a [f64],
}

/// The witness of largest violation, if any pair violates midpoint concavity by more than
/// `tol` (absolute).
pub fn find_witness(grid: &Grid<'_>, tol: f64) -> Option<Witness> {
    let nx = grid.xs.len();
    let ny = grid.ys.len();
    if nx * ny != grid.values.len() || nx == 0 || ny == 0 {
        return None;
    }
    let at = |ix: usize, iy: usize| grid.values[iy * nx + ix];
    let reach = (nx.max(ny) / 2).max(1) as isize;
    // Offsets d (half of q - p), one per direction class: all (dx, dy) with dx > 0 or
    // (dx == 0 and dy > 0), in a coarse log-spaced set of lengths to bound the work.
    let mut lengths: Vec<isize> = Vec::new();
    let mut l = 1isize;
    while l <= reach {
        lengths.push(l);
        l = (l * 3).div_euclid(2).max(l + 1);
    }
    let mut offsets = Vec::new();
    for &a in &lengths {
        for &b in &lengths {
            offsets.push((a, 0));
            offsets.push((0, a));
            offsets.push((a, b));
            offsets.push((a, -b));
        }
    }
    offsets.sort_unstable();
    offsets.dedup();
    let mut best: Option<(f64, Witness)> = None;
    for iy in 0..ny as isize {
        for ix in 0..nx as isize {
            let fp = at(ix as usize, iy as usize);
            if fp.is_nan() {
                continue;
            }
            for &(dx, dy) in &offsets {
                let (mx, my) = (ix + dx, iy + dy);
                let (qx, qy) = (ix + 2 * dx, iy + 2 * dy);
                if qx < 0 || qy < 0 || qx >= nx as isize || qy >= ny as isize || my < 0 {
                    continue;
                }
                let fq = at(qx as usize, qy as usize);
                let fm = at(mx as usize, my as usize);
                if fq.is_nan() || fm.is_nan() {
                    continue;
                }
                let v = 0.5 * (fp + fq) - fm;
                if v > tol && best.as_ref().is_none_or(|(bv, _)| v > *bv) {
                    best = Some((
                        v,
                        Witness {
                            p: [grid.xs[ix as usize], grid.ys[iy as usize]],
                            q: [grid.xs[qx as usize], grid.ys[qy as usize]],
                            f_p: fp,
                            f_q: fq,
                            f_mid: fm,
                        },
                    ));
                }
            }
        }
    }
    best.map(|(_, w)| w)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_of(f: impl Fn(f64, f64) -> f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let xs: Vec<f64> = (0..21).map(|i| i as f64).collect();
        let ys = xs.clone();
        let mut v = Vec::new();
        for &y in &ys {
            for &x in &xs {
                v.push(f(x, y));
            }
        }
        (xs, ys, v)
    }

    #[test]
    fn concave_function_has_no_witness() {
        let (xs, ys, v) = grid_of(|x, y| -((x - 7.0).powi(2) + (y - 3.0).powi(2)));
        assert!(
            find_witness(
                &Grid {
                    xs: &xs,
                    ys: &ys,
                    values: &v
                },
                1e-9
            )
            .is_none()
        );
        let (xs, ys, v) = grid_of(|x, y| 2.0 * x - y);
        assert!(
            find_witness(
                &Grid {
                    xs: &xs,
                    ys: &ys,
                    values: &v
                },
                1e-9
            )
            .is_none()
        );
    }

    #[test]
    fn two_peaks_give_a_witness_that_checks_out() {
        let f = |x: f64, y: f64| {
            (-((x - 4.0).powi(2) + (y - 10.0).powi(2)) / 4.0).exp()
                + (-((x - 16.0).powi(2) + (y - 10.0).powi(2)) / 4.0).exp()
        };
        let (xs, ys, v) = grid_of(f);
        let w = find_witness(
            &Grid {
                xs: &xs,
                ys: &ys,
                values: &v,
            },
            1e-9,
        )
        .unwrap();
        let mid = [(w.p[0] + w.q[0]) / 2.0, (w.p[1] + w.q[1]) / 2.0];
        assert!((f(w.p[0], w.p[1]) - w.f_p).abs() < 1e-12);
        assert!((f(w.q[0], w.q[1]) - w.f_q).abs() < 1e-12);
        assert!((f(mid[0], mid[1]) - w.f_mid).abs() < 1e-12);
        assert!(w.f_mid < 0.5 * (w.f_p + w.f_q));
        assert!(w.violation() > 0.5, "peaks 12 apart: {w:?}");
    }

    #[test]
    fn nan_points_are_skipped() {
        let (xs, ys, mut v) = grid_of(|x, _| (x - 10.0).abs());
        for x in v.iter_mut() {
            *x = if *x > 0.0 { *x } else { f64::NAN };
        }
        // |x - 10| is convex, so a witness exists away from the NaN column at x = 10.
        let w = find_witness(
            &Grid {
                xs: &xs,
                ys: &ys,
                values: &v,
            },
            1e-9,
        )
        .unwrap();
        assert!(!w.f_mid.is_nan() && !w.f_p.is_nan() && !w.f_q.is_nan());
        assert!(w.violation() > 0.0);
    }
}
