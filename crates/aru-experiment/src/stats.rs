//! Statistics over runs and episodes (docs/model.md §8): the mean with a Student-t 95%
//! interval across runs, the median and quartiles, success rates, tail means of per-episode
//! records, moving averages and per-episode bands of learning curves, and the convergence
//! episode of a greedy evaluation curve.

use aru_rl::EpisodeRecord;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Summary of a sample across runs (seeds).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Sample size.
    pub n: usize,
    /// Mean (NaN for an empty sample).
    pub mean: f64,
    /// Half-width of the Student-t 95% interval of the mean, `t(0.975, n - 1) s / sqrt(n)`;
    /// `None` (null in JSON) for fewer than two values, where no interval exists.
    pub ci95: Option<f64>,
    /// Median (the mean of the two middle values for an even size).
    pub median: f64,
    /// First and third quartiles (linear interpolation between order statistics).
    pub q1: f64,
    /// Third quartile.
    pub q3: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// The quantile `t(p, dof)` of Student's t distribution (`dof >= 1`).
pub fn student_t_quantile(p: f64, dof: usize) -> f64 {
    // `StudentsT::new` fails only for a non-positive or NaN scale or freedom; dof >= 1 here.
    StudentsT::new(0.0, 1.0, dof.max(1) as f64)
        .map(|t| t.inverse_cdf(p))
        .unwrap_or(f64::NAN)
}

/// A sample's mean and its Student-t 95% interval accumulated one value at a time (Welford's
/// update for the variance; the mean is the plain sum over the count), for samples too large
/// to keep, such as millions of flights.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moments {
    n: u64,
    sum: f64,
    mean: f64,
    m2: f64,
}

impl Moments {
    /// Adds a value.
    pub fn add(&mut self, x: f64) {
        self.n += 1;
        self.sum += x;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }

    /// The number of values.
    pub fn n(&self) -> u64 {
        self.n
    }

    /// The mean (NaN for none).
    pub fn mean(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.sum / self.n as f64
        }
    }

    /// The half-width of the Student-t 95% interval of the mean; `None` for fewer than two
    /// values.
    pub fn ci95(&self) -> Option<f64> {
        (self.n >= 2).then(|| {
            let var = (self.m2 / (self.n - 1) as f64).max(0.0);
            student_t_quantile(0.975, (self.n - 1) as usize) * (var / self.n as f64).sqrt()
        })
    }
}

/// The quantile `q` in `[0, 1]` of sorted values, by linear interpolation (type 7).
fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = q * (n - 1) as f64;
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

/// The summary of `xs` (non-finite values are kept: they make the mean non-finite, so a
/// broken run cannot hide).
pub fn spread(xs: &[f64]) -> Spread {
    let n = xs.len();
    let mean = if n == 0 {
        f64::NAN
    } else {
        xs.iter().sum::<f64>() / n as f64
    };
    let ci95 = (n >= 2).then(|| {
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        student_t_quantile(0.975, n - 1) * (var / n as f64).sqrt()
    });
    let mut sorted = xs.to_vec();
    sorted.sort_by(f64::total_cmp);
    Spread {
        n,
        mean,
        ci95,
        median: quantile_sorted(&sorted, 0.5),
        q1: quantile_sorted(&sorted, 0.25),
        q3: quantile_sorted(&sorted, 0.75),
        min: sorted.first().copied().unwrap_or(f64::NAN),
        max: sorted.last().copied().unwrap_or(f64::NAN),
    }
}

impl Spread {
    /// The interval's half-width, 0 where there is none.
    pub fn half_width(&self) -> f64 {
        self.ci95.unwrap_or(0.0)
    }
}

/// A success rate: `successes` of `n`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rate {
    /// Successes.
    pub successes: usize,
    /// Trials.
    pub n: usize,
    /// `successes / n` (NaN for none).
    pub rate: f64,
}

/// The rate of `true` among `flags`.
pub fn rate(flags: impl IntoIterator<Item = bool>) -> Rate {
    let (mut successes, mut n) = (0, 0);
    for f in flags {
        n += 1;
        successes += f as usize;
    }
    Rate {
        successes,
        n,
        rate: if n == 0 {
            f64::NAN
        } else {
            successes as f64 / n as f64
        },
    }
}

/// An outcome that is bimodal across runs (lands in B / never lands): the success rate and
/// the summary of the value among the runs that succeeded, never one mean over both modes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Split {
    /// Runs that reached B.
    pub reached: Rate,
    /// The value over the runs that reached B (`n = 0` if none did).
    pub when_reached: Spread,
}

/// The [`Split`] of `(reached, value)` pairs.
pub fn split(xs: impl IntoIterator<Item = (bool, f64)>) -> Split {
    let pairs: Vec<(bool, f64)> = xs.into_iter().collect();
    Split {
        reached: rate(pairs.iter().map(|p| p.0)),
        when_reached: spread(
            &pairs
                .iter()
                .filter(|p| p.0)
                .map(|p| p.1)
                .collect::<Vec<_>>(),
        ),
    }
}

/// Mean of the last `w` values of `field` (all of them if fewer; NaN for none).
pub fn tail_mean(
    records: &[EpisodeRecord],
    w: usize,
    field: impl Fn(&EpisodeRecord) -> f64,
) -> f64 {
    let w = w.max(1).min(records.len());
    if w == 0 {
        return f64::NAN;
    }
    records[records.len() - w..].iter().map(field).sum::<f64>() / w as f64
}

/// Moving average over `w` points (shorter at the start), NaN-free input assumed.
pub fn moving_average(xs: &[f64], w: usize) -> Vec<f64> {
    let w = w.max(1);
    let mut out = Vec::with_capacity(xs.len());
    let mut sum = 0.0;
    for (i, &x) in xs.iter().enumerate() {
        sum += x;
        if i >= w {
            sum -= xs[i - w];
        }
        out.push(sum / (i + 1).min(w) as f64);
    }
    out
}

/// Moving average that skips non-finite points (a window of only such points gives NaN).
pub fn moving_average_nan(xs: &[f64], w: usize) -> Vec<f64> {
    let w = w.max(1);
    let mut out = Vec::with_capacity(xs.len());
    let mut sum = 0.0;
    let mut cnt = 0usize;
    for (i, &x) in xs.iter().enumerate() {
        if x.is_finite() {
            sum += x;
            cnt += 1;
        }
        if i >= w {
            let old = xs[i - w];
            if old.is_finite() {
                sum -= old;
                cnt -= 1;
            }
        }
        out.push(if cnt > 0 { sum / cnt as f64 } else { f64::NAN });
    }
    out
}

/// `(x, mean, optional (lower, upper) band)` of a curve over runs.
pub type Curve = (Vec<f64>, Vec<f64>, Option<(Vec<f64>, Vec<f64>)>);

/// Mean and Student-t 95% band across runs of curves given as `(x, y)` points, the runs
/// sharing their x values (the shortest run's length is used). No band for one run.
pub fn mean_band_points(curves: &[Vec<(f64, f64)>]) -> Curve {
    band_points(curves, |s| {
        let h = s.half_width();
        (s.mean, s.mean - h, s.mean + h)
    })
}

/// Per common x value of `curves` (the shortest one's length; non-finite values skipped), the
/// `(centre, lower, upper)` that `at` takes from the values' [`Spread`]; no band for one curve.
fn band_points(curves: &[Vec<(f64, f64)>], at: impl Fn(&Spread) -> (f64, f64, f64)) -> Curve {
    let n = curves.iter().map(Vec::len).min().unwrap_or(0);
    let xs: Vec<f64> = curves
        .first()
        .map(|c| c[..n].iter().map(|p| p.0).collect())
        .unwrap_or_default();
    let mut centre = Vec::with_capacity(n);
    let mut lo = Vec::with_capacity(n);
    let mut hi = Vec::with_capacity(n);
    let mut col = Vec::with_capacity(curves.len());
    for i in 0..n {
        col.clear();
        col.extend(curves.iter().map(|c| c[i].1).filter(|v| v.is_finite()));
        let (c, l, h) = at(&spread(&col));
        centre.push(c);
        lo.push(l);
        hi.push(h);
    }
    let band = (curves.len() > 1).then_some((lo, hi));
    (xs, centre, band)
}

/// Median and interquartile band `[q1, q3]` across curves at each of their common x values
/// (the shortest curve's length is used; non-finite values are skipped): for outcomes that
/// are bimodal across seeds (flights that land and flights that crash), where a mean and its
/// interval would describe neither mode.
pub fn median_band_points(curves: &[Vec<(f64, f64)>]) -> Curve {
    band_points(curves, |s| (s.median, s.q1, s.q3))
}

/// Mean and Student-t 95% band across runs, per episode, of `field` smoothed by a moving
/// average of `smooth` episodes. The shortest run's length is used.
pub fn mean_band(
    runs: &[&[EpisodeRecord]],
    field: impl Fn(&EpisodeRecord) -> f64,
    smooth: usize,
) -> Curve {
    let curves: Vec<Vec<(f64, f64)>> = runs
        .iter()
        .map(|r| {
            let raw: Vec<f64> = r
                .iter()
                .map(|e| {
                    let v = field(e);
                    if v.is_finite() { v } else { f64::NAN }
                })
                .collect();
            moving_average_nan(&raw, smooth)
                .into_iter()
                .enumerate()
                .map(|(i, y)| (i as f64, y))
                .collect()
        })
        .collect();
    mean_band_points(&curves)
}

/// Smoothing window for a curve of `episodes` points: about 1/50 of the run, at least 1.
pub fn smoothing(episodes: usize) -> usize {
    (episodes / 50).max(1)
}

/// Relative tolerance of convergence: 1% of the target's magnitude (docs/model.md §8).
pub const CONVERGENCE_TOLERANCE: f64 = 0.01;

/// Convergence of a greedy evaluation curve `(episode, return)` (docs/model.md §8): the
/// episode of the first evaluation from which every later one stays within 1% of the
/// target's magnitude of the target, the target being the exact optimum where there is one
/// (`optimum = Some`) or else the curve's own final value. `None` if even the last
/// evaluation is outside (only possible against an optimum) or the curve is empty.
pub fn convergence(curve: &[(usize, f64)], optimum: Option<f64>) -> Option<usize> {
    let last = curve.last()?.1;
    let target = optimum.unwrap_or(last);
    let tol = CONVERGENCE_TOLERANCE * target.abs().max(1e-12);
    let mut first = None;
    for &(episode, v) in curve.iter().rev() {
        if (v - target).abs() > tol || !v.is_finite() {
            break;
        }
        first = Some(episode);
    }
    first
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_average_by_hand() {
        assert_eq!(
            moving_average(&[1.0, 2.0, 3.0, 4.0], 2),
            vec![1.0, 1.5, 2.5, 3.5]
        );
        assert_eq!(moving_average(&[1.0, 2.0, 3.0], 1), vec![1.0, 2.0, 3.0]);
        let m = moving_average_nan(&[1.0, f64::NAN, 3.0], 2);
        assert_eq!(m, vec![1.0, 1.0, 3.0]);
    }

    #[test]
    fn student_t_quantiles_match_published_tables() {
        // Two-sided 95% critical values of Student's t (any statistics table).
        for (dof, t) in [
            (1, 12.706),
            (2, 4.303),
            (4, 2.776),
            (7, 2.365),
            (19, 2.093),
            (30, 2.042),
        ] {
            let q = student_t_quantile(0.975, dof);
            assert!((q - t).abs() < 5e-4, "dof {dof}: {q} vs {t}");
        }
        // Large samples approach the normal 1.96.
        assert!((student_t_quantile(0.975, 100_000) - 1.96).abs() < 1e-3);
    }

    #[test]
    fn moments_agree_with_the_two_pass_spread() {
        let xs = [3.0, -1.5, 2.25, 8.0, 0.5, 1e3, -7.0];
        let mut m = Moments::default();
        for &x in &xs {
            m.add(x);
        }
        let s = spread(&xs);
        assert_eq!(m.mean(), xs.iter().sum::<f64>() / xs.len() as f64);
        assert!((m.ci95().unwrap() - s.ci95.unwrap()).abs() < 1e-9 * s.ci95.unwrap());
        let mut one = Moments::default();
        one.add(2.0);
        assert_eq!((one.mean(), one.ci95()), (2.0, None));
        assert!(Moments::default().mean().is_nan());
    }

    #[test]
    fn spread_by_hand() {
        let s = spread(&[1.0, 3.0]);
        assert_eq!(s.mean, 2.0);
        // s = sqrt(2), n = 2: t(0.975, 1) * sqrt(2) / sqrt(2) = 12.706.
        assert!((s.ci95.unwrap() - 12.7062).abs() < 1e-3);
        assert_eq!((s.median, s.min, s.max), (2.0, 1.0, 3.0));
        // One value: no interval at all, not a zero-width one.
        assert_eq!(spread(&[5.0]).ci95, None);
        assert!(spread(&[]).mean.is_nan());
        // Quartiles by linear interpolation: 1..=5 -> 2, 3, 4.
        let s = spread(&[5.0, 1.0, 4.0, 2.0, 3.0]);
        assert_eq!((s.q1, s.median, s.q3), (2.0, 3.0, 4.0));
        let s = spread(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!((s.q1, s.median, s.q3), (1.75, 2.5, 3.25));
    }

    #[test]
    fn student_t_interval_covers_the_mean_95_percent_of_the_time() {
        // Coverage on small normal samples (n = 5): the normal-approximation 1.96 s / sqrt(n)
        // covers about 88%, the t interval 95%.
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let d = Normal::new(3.0, 2.0).unwrap();
        let trials = 20_000;
        let (mut t_cover, mut z_cover) = (0, 0);
        for _ in 0..trials {
            let xs: Vec<f64> = (0..5).map(|_| d.sample(&mut rng)).collect();
            let s = spread(&xs);
            let h = s.ci95.unwrap();
            t_cover += ((s.mean - 3.0).abs() <= h) as usize;
            z_cover += ((s.mean - 3.0).abs() <= h * 1.96 / student_t_quantile(0.975, 4)) as usize;
        }
        let t = t_cover as f64 / trials as f64;
        let z = z_cover as f64 / trials as f64;
        assert!((t - 0.95).abs() < 0.01, "t coverage {t}");
        assert!(z < 0.90, "normal-approximation coverage {z}");
    }

    #[test]
    fn bimodal_outcomes_are_split_not_averaged() {
        // Half the runs land in 8 steps, half never do (truncated at 100).
        let s = split([(true, 8.0), (false, 100.0), (true, 8.0), (false, 100.0)]);
        assert_eq!((s.reached.successes, s.reached.n), (2, 4));
        assert_eq!(s.reached.rate, 0.5);
        assert_eq!(s.when_reached.mean, 8.0);
        assert_eq!(s.when_reached.n, 2);
        assert!(rate(std::iter::empty()).rate.is_nan());
    }

    #[test]
    fn convergence_is_the_first_evaluation_that_stays_within_one_percent() {
        let c = [
            (100, -20.0),
            (200, -10.05),
            (300, -12.0),
            (400, -10.05),
            (500, -10.0),
        ];
        // Against an optimum of -10: within 0.1 from episode 400 on (300 is outside).
        assert_eq!(convergence(&c, Some(-10.0)), Some(400));
        // A curve that ends outside never converged.
        assert_eq!(convergence(&c, Some(-5.0)), None);
        // Without an optimum the target is the final value: 200 is within 1% of -10 too,
        // but 300 is not.
        assert_eq!(convergence(&c, None), Some(400));
        // A constant curve (a fixed policy) converges at its first evaluation.
        assert_eq!(convergence(&[(0, -3.0), (100, -3.0)], Some(-3.0)), Some(0));
        assert_eq!(convergence(&[], None), None);
    }

    #[test]
    fn median_band_of_bimodal_curves_is_a_mode_and_its_quartiles() {
        // 7 curves at -3 (landed) and 13 at -35 (crashed): the mean, -23.8, is neither.
        let curves: Vec<Vec<(f64, f64)>> = (0..20)
            .map(|k| vec![(0.0, -35.0), (10.0, if k < 7 { -3.0 } else { -35.0 })])
            .collect();
        let (xs, ys, band) = median_band_points(&curves);
        assert_eq!(xs, vec![0.0, 10.0]);
        assert_eq!(ys, vec![-35.0, -35.0]);
        let (lo, hi) = band.unwrap();
        assert_eq!(lo[1], -35.0);
        // q3 of 13 x -35 then 7 x -3 (sorted): at 0.75 * 19 = 14.25, between order
        // statistics 14 and 15 (0-based), both -3: the band spans both modes.
        assert_eq!(hi[1], -3.0);
        let (_, mean, _) = mean_band_points(&curves);
        assert!((mean[1] - -23.8).abs() < 1e-12);
    }
}
