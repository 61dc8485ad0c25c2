//! Statistics over runs and episodes: the mean with a 95% half-width across runs, tail means
//! of per-episode records, moving averages and per-episode bands of learning curves, and the
//! convergence episode of a run.

use aru_rl::EpisodeRecord;
use serde::Serialize;

/// Mean and 95% half-width across runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Mean.
    pub mean: f64,
    /// Half-width of the 95% interval (0 for one run).
    pub ci95: f64,
}

/// Mean and normal-approximation 95% half-width (`1.96 s / sqrt(n)`) of `xs`.
pub fn spread(xs: &[f64]) -> Spread {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n.max(1.0);
    let var = if xs.len() > 1 {
        xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    Spread {
        mean,
        ci95: 1.96 * (var / n.max(1.0)).sqrt(),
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

/// Mean and 95% band (normal approximation, `1.96 s / sqrt(K)`) across runs, per episode, of
/// `field` smoothed by a moving average of `smooth` episodes. The shortest run's length is
/// used.
pub fn mean_band(
    runs: &[&[EpisodeRecord]],
    field: impl Fn(&EpisodeRecord) -> f64,
    smooth: usize,
) -> Curve {
    let n = runs.iter().map(|r| r.len()).min().unwrap_or(0);
    let curves: Vec<Vec<f64>> = runs
        .iter()
        .map(|r| {
            let raw: Vec<f64> = r[..n]
                .iter()
                .map(|e| {
                    let v = field(e);
                    if v.is_finite() { v } else { f64::NAN }
                })
                .collect();
            moving_average_nan(&raw, smooth)
        })
        .collect();
    let k = curves.len().max(1) as f64;
    let xs: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut mean = Vec::with_capacity(n);
    let mut lo = Vec::with_capacity(n);
    let mut hi = Vec::with_capacity(n);
    for i in 0..n {
        let m = curves.iter().map(|c| c[i]).sum::<f64>() / k;
        let var = if curves.len() > 1 {
            curves.iter().map(|c| (c[i] - m).powi(2)).sum::<f64>() / (k - 1.0)
        } else {
            0.0
        };
        let h = 1.96 * (var / k).sqrt();
        mean.push(m);
        lo.push(m - h);
        hi.push(m + h);
    }
    let band = (curves.len() > 1).then_some((lo, hi));
    (xs, mean, band)
}

/// Smoothing window for a curve of `episodes` points: about 1/50 of the run, at least 1.
pub fn smoothing(episodes: usize) -> usize {
    (episodes / 50).max(1)
}

/// The first episode from which the running AR stays within 5% of its range of its final
/// value, and the environment steps taken before it.
pub fn convergence(records: &[EpisodeRecord]) -> (f64, f64) {
    let Some(last) = records.last() else {
        return (0.0, 0.0);
    };
    let fin = last.running_ar;
    let (lo, hi) = records
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
            (a.min(r.running_ar), b.max(r.running_ar))
        });
    let tol = 0.05 * (hi - lo).max(1e-12);
    let mut first = records.len();
    for (i, r) in records.iter().enumerate().rev() {
        if (r.running_ar - fin).abs() > tol {
            break;
        }
        first = i;
    }
    let steps: usize = records[..first].iter().map(|r| r.steps).sum();
    (first as f64, steps as f64)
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
    fn spread_by_hand() {
        let s = spread(&[1.0, 3.0]);
        assert_eq!(s.mean, 2.0);
        // s = sqrt(2), n = 2: 1.96 * sqrt(2 / 2) = 1.96.
        assert!((s.ci95 - 1.96).abs() < 1e-12);
        assert_eq!(spread(&[5.0]).ci95, 0.0);
    }
}
