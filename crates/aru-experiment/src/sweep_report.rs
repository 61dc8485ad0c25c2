//! The report of a sweep (`aru sweep report`): every metric against every axis, per method,
//! as the mean over the runs at each axis value (pooled over the other axes and the seeds)
//! with its Student-t 95% interval, and the paper's claims (docs/model.md §10) that the
//! sweep's axes can test, each decided by the rule written beside it.

use crate::stats::spread;
use crate::sweep::SweepAxis;
use crate::sweep_spec::RunRecord;
use std::collections::BTreeMap;
use toml::Value;

/// A metric of the records.
pub struct Metric {
    /// Short name (file names).
    pub key: &'static str,
    /// Axis label with units.
    pub label: &'static str,
    /// The value of a record (`None`: the run does not count, e.g. never converged).
    pub get: fn(&RunRecord) -> Option<f64>,
}

/// The metrics drawn against every axis.
pub const METRICS: [Metric; 6] = [
    Metric {
        key: "greedy_return",
        label: "return of the greedy flight",
        get: |r| Some(r.greedy_return),
    },
    Metric {
        key: "expected_return",
        label: "exact expected return of the policy",
        get: |r| Some(r.expected_return),
    },
    Metric {
        key: "relative_gap",
        label: "relative gap to the optimum",
        get: |r| Some(r.relative_gap),
    },
    Metric {
        key: "success",
        label: "success rate (greedy flight lands in B)",
        get: |r| Some(r.success as u8 as f64),
    },
    Metric {
        key: "flight_time_s",
        label: "flight time of the greedy flight (s), landed runs",
        get: |r| r.success.then_some(r.flight_time_s),
    },
    Metric {
        key: "convergence_episode",
        label: "episode of convergence (converged runs)",
        get: |r| r.convergence_episode.map(|e| e as f64),
    },
];

/// One method's curve against an axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// The method.
    pub method: String,
    /// x per axis step (steps with no counted run are left out).
    pub xs: Vec<f64>,
    /// Mean per step.
    pub mean: Vec<f64>,
    /// Half-width of the Student-t 95% interval (0 for fewer than two runs).
    pub ci95: Vec<f64>,
    /// Runs counted per step.
    pub n: Vec<usize>,
}

/// A metric against an axis.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisFigure {
    /// Index of the axis.
    pub axis: usize,
    /// The metric's key and label.
    pub metric: &'static str,
    /// Its label.
    pub metric_label: &'static str,
    /// The axis key that names its steps (file names and titles).
    pub key: String,
    /// The x label: the axis key that names its steps (the first whose value changes along
    /// the axis), with the other keys of a zipped axis.
    pub x_label: String,
    /// For an axis whose values are not all numbers (e.g. `grid.reward`): the values' names,
    /// which the curves' `xs` index (draw them as categories, not as a continuous x).
    pub categories: Option<Vec<String>>,
    /// One curve per method.
    pub curves: Vec<Curve>,
}

fn as_f64(v: &Value) -> Option<f64> {
    match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        _ => None,
    }
}

/// The figures: every metric against every axis except `rl.algo` (the methods are the
/// curves). `values[i]` of a record is the value of the `i`-th axis key.
pub fn axis_figures(axes: &[SweepAxis], records: &[RunRecord]) -> Vec<AxisFigure> {
    let mut out = Vec::new();
    let mut col = 0usize;
    let methods: Vec<String> = {
        let mut m: Vec<String> = records.iter().map(|r| r.method.clone()).collect();
        m.sort();
        m.dedup();
        m
    };
    for (ai, axis) in axes.iter().enumerate() {
        let first_col = col;
        col += axis.keys.len();
        if axis.keys.iter().any(|k| k == "rl.algo") {
            continue;
        }
        // The key that names the steps: the first whose value changes along the axis (a
        // zipped axis may hold a key that stays the same, e.g. grid.reward_rule = "paper"
        // beside the grid sizes). A step is matched by all of its values.
        let lk = (0..axis.keys.len())
            .find(|&k| axis.values.iter().any(|r| r[k] != axis.values[0][k]))
            .unwrap_or(0);
        let numeric = axis.values.iter().all(|r| as_f64(&r[lk]).is_some());
        let steps: Vec<Vec<String>> = axis
            .values
            .iter()
            .map(|r| r.iter().map(|v| v.to_string()).collect())
            .collect();
        let xs_of: Vec<f64> = axis
            .values
            .iter()
            .enumerate()
            .map(|(i, r)| {
                if numeric {
                    as_f64(&r[lk]).unwrap_or(i as f64)
                } else {
                    i as f64
                }
            })
            .collect();
        let mut x_label = axis.keys[lk].clone();
        if axis.keys.len() > 1 {
            x_label = format!("{} (zipped: {})", axis.keys[lk], axis.keys.join(", "));
        }
        let categories: Option<Vec<String>> = (!numeric).then(|| {
            steps
                .iter()
                .map(|s| s[lk].trim_matches('"').to_string())
                .collect()
        });
        for m in &METRICS {
            let mut curves = Vec::new();
            for method in &methods {
                let mut c = Curve {
                    method: method.clone(),
                    xs: Vec::new(),
                    mean: Vec::new(),
                    ci95: Vec::new(),
                    n: Vec::new(),
                };
                for (si, step) in steps.iter().enumerate() {
                    let ys: Vec<f64> = records
                        .iter()
                        .filter(|r| {
                            &r.method == method
                                && r.values.get(first_col..first_col + step.len())
                                    == Some(step.as_slice())
                        })
                        .filter_map(m.get)
                        .collect();
                    if ys.is_empty() {
                        continue;
                    }
                    let s = spread(&ys);
                    c.xs.push(xs_of[si]);
                    c.mean.push(s.mean);
                    c.ci95.push(s.half_width());
                    c.n.push(s.n);
                }
                if !c.xs.is_empty() {
                    curves.push(c);
                }
            }
            if !curves.is_empty() {
                out.push(AxisFigure {
                    axis: ai,
                    metric: m.key,
                    metric_label: m.label,
                    key: axis.keys[lk].clone(),
                    x_label: x_label.clone(),
                    categories: categories.clone(),
                    curves,
                });
            }
        }
    }
    out
}

/// A claim's verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The rule holds on the runs.
    Held,
    /// It does not.
    DidNotHold,
    /// The sweep's axes or methods cannot decide it.
    NotTestable,
}

/// A claim of the paper tested on the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimResult {
    /// The claim's id, the same as in `aru reproduce`'s results.json.
    pub id: &'static str,
    /// The claim, as the paper makes it.
    pub claim: &'static str,
    /// The rule that decides it.
    pub rule: &'static str,
    /// The verdict.
    pub verdict: Verdict,
    /// The numbers (or why it is not testable).
    pub evidence: String,
}

fn median(xs: &[f64]) -> f64 {
    spread(xs).median
}

const LEARNERS: [&str; 4] = ["q-learning", "sarsa", "expected-sarsa", "double-q"];

/// The states of a record's grid, from a size axis: `cells_x * cells_y` if both are axis keys
/// (or one is, the other taken equal), `None` without a size axis.
fn size_cols(axes: &[SweepAxis]) -> Option<(usize, Option<usize>)> {
    let keys: Vec<&String> = axes.iter().flat_map(|a| a.keys.iter()).collect();
    let x = keys.iter().position(|k| *k == "grid.cells_x");
    let y = keys.iter().position(|k| *k == "grid.cells_y");
    match (x, y) {
        (Some(x), y) => Some((x, y)),
        (None, Some(y)) => Some((y, None)),
        _ => None,
    }
}

fn cells(r: &RunRecord, c: (usize, Option<usize>)) -> Option<f64> {
    let x: f64 = r.values.get(c.0)?.parse().ok()?;
    let y: f64 = match c.1 {
        Some(i) => r.values.get(i)?.parse().ok()?,
        None => x,
    };
    Some(x * y)
}

fn by_method<'a>(
    records: &'a [&'a RunRecord],
    f: impl Fn(&RunRecord) -> f64,
) -> BTreeMap<&'a str, f64> {
    let mut g: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for r in records {
        g.entry(r.method.as_str()).or_default().push(f(r));
    }
    g.into_iter().map(|(k, v)| (k, median(&v))).collect()
}

fn fmt_map(m: &BTreeMap<&str, f64>) -> String {
    m.iter()
        .map(|(k, v)| format!("{k} {v:.4}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn nt(id: &'static str, claim: &'static str, rule: &'static str, why: String) -> ClaimResult {
    ClaimResult {
        id,
        claim,
        rule,
        verdict: Verdict::NotTestable,
        evidence: format!("not testable with this sweep: {why}"),
    }
}

fn verdict(ok: bool) -> Verdict {
    if ok {
        Verdict::Held
    } else {
        Verdict::DidNotHold
    }
}

/// The claims of docs/model.md §10 that a sweep can test, in the paper's order.
pub fn claims(axes: &[SweepAxis], records: &[RunRecord]) -> Vec<ClaimResult> {
    let all: Vec<&RunRecord> = records.iter().collect();
    let has = |m: &str| all.iter().any(|r| r.method == m);
    let learners: Vec<&str> = LEARNERS.iter().copied().filter(|m| has(m)).collect();
    let size = size_cols(axes);
    let sizes: Vec<f64> = {
        let mut s: Vec<f64> = match size {
            Some(c) => all.iter().filter_map(|r| cells(r, c)).collect(),
            None => Vec::new(),
        };
        s.sort_by(f64::total_cmp);
        s.dedup();
        s
    };
    let at_size = |n: f64| -> Vec<&RunRecord> {
        all.iter()
            .copied()
            .filter(|r| size.and_then(|c| cells(r, c)) == Some(n))
            .collect()
    };
    let mut out = Vec::new();

    // 1. MDP better on small grids, in less time.
    let c1 = "MDP does better on small grids and in less time";
    let r1 = "on the smallest grid of the size axis (pooled over the other axes and seeds): MDP's median exact expected return is at least every learner's, and its median time to a policy is below every learner's";
    if !has("mdp") || learners.is_empty() || sizes.len() < 2 {
        out.push(nt("mdp-small", c1, r1, "needs rl.algo with mdp and a learner, and a grid-size axis (grid.cells_x) of two or more sizes".into()));
    } else {
        let rs = at_size(sizes[0]);
        let ret = by_method(&rs, |r| r.expected_return);
        let time = by_method(&rs, |r| r.policy_time_s);
        let g = |m: &BTreeMap<&str, f64>, k: &str| m.get(k).copied().unwrap_or(f64::NAN);
        // A method with no run at this size makes a comparison NaN: the rule fails.
        let ok = learners
            .iter()
            .all(|l| g(&ret, "mdp") >= g(&ret, l) - 1e-9 && g(&time, "mdp") < g(&time, l));
        out.push(ClaimResult {
            id: "mdp-small",
            claim: c1,
            rule: r1,
            verdict: verdict(ok),
            evidence: format!(
                "{} cells: median return {}; median time to policy (s) {}",
                sizes[0],
                fmt_map(&ret),
                fmt_map(&time)
            ),
        });
    }

    // 2. SARSA better on larger grids, with longer flights.
    let c2 = "SARSA does better on larger grids at the cost of longer flights";
    let r2 = "on the largest grid of the size axis: SARSA's median exact expected return is at least every other learner's, and its median greedy flight (steps) is longer than Q-learning's";
    if !has("sarsa") || !has("q-learning") || sizes.len() < 2 {
        out.push(nt(
            "sarsa-large",
            c2,
            r2,
            "needs rl.algo with sarsa and q-learning, and a grid-size axis of two or more sizes"
                .into(),
        ));
    } else {
        let rs = at_size(sizes[sizes.len() - 1]);
        let ret = by_method(&rs, |r| r.expected_return);
        let steps = by_method(&rs, |r| r.flight_steps as f64);
        let g = |m: &BTreeMap<&str, f64>, k: &str| m.get(k).copied().unwrap_or(f64::NAN);
        let ok = learners
            .iter()
            .filter(|l| **l != "sarsa")
            .all(|l| g(&ret, "sarsa") >= g(&ret, l) - 1e-9)
            && g(&steps, "sarsa") > g(&steps, "q-learning");
        out.push(ClaimResult {
            id: "sarsa-large",
            claim: c2,
            rule: r2,
            verdict: verdict(ok),
            evidence: format!(
                "{} cells: median return {}; median flight steps {}",
                sizes[sizes.len() - 1],
                fmt_map(&ret),
                fmt_map(&steps)
            ),
        });
    }

    // 3. The learned trajectory is the shortest path.
    let c3 = "The learned trajectory is the shortest path";
    let r3 = "at least 95% of the learners' greedy flights on the grid scenario land in B in the fewest steps possible";
    let lr: Vec<&RunRecord> = all
        .iter()
        .copied()
        .filter(|r| r.method != "mdp" && r.scenario == "grid")
        .collect();
    if lr.is_empty() {
        out.push(nt(
            "shortest-path",
            c3,
            r3,
            "no learner run on the grid scenario".into(),
        ));
    } else {
        let k = lr
            .iter()
            .filter(|r| r.success && r.flight_steps == r.shortest_steps)
            .count();
        let f = k as f64 / lr.len() as f64;
        out.push(ClaimResult {
            id: "shortest-path",
            claim: c3,
            rule: r3,
            verdict: verdict(f >= 0.95),
            evidence: format!(
                "{k} of {} flights ({:.1}%) are shortest paths",
                lr.len(),
                100.0 * f
            ),
        });
    }

    // 4. MDP's average reward is almost constant.
    let c4 = "MDP's average reward is almost constant";
    let r4 = "MDP's median standard deviation of the per-episode average reward is below half of every learner's (MDP flies a fixed greedy policy while the learners explore: a confound, named)";
    if !has("mdp") || learners.is_empty() {
        out.push(nt(
            "mdp-constant",
            c4,
            r4,
            "needs rl.algo with mdp and a learner".into(),
        ));
    } else {
        let sd = by_method(&all, |r| r.avg_reward_std);
        let ok = learners.iter().all(|l| sd["mdp"] < 0.5 * sd[*l]);
        out.push(ClaimResult {
            id: "mdp-constant",
            claim: c4,
            rule: r4,
            verdict: verdict(ok),
            evidence: format!("median std of the average reward: {}", fmt_map(&sd)),
        });
    }

    // 5. MDP reaches ratio <= Delta sooner, SARSA is the slowest.
    let c5 = "MDP reaches ratio <= Delta sooner and SARSA is the slowest";
    let r5 = "median first episode with the consistent ratio (eq. 9) <= rl.delta (runs that never reach it count as their episode count): MDP's is the smallest and SARSA's the largest of the methods run";
    if !has("mdp") || !has("sarsa") || learners.len() < 2 {
        out.push(nt(
            "delta-first",
            c5,
            r5,
            "needs rl.algo with mdp, sarsa and another learner".into(),
        ));
    } else {
        let ep = by_method(&all, |r| r.ratio_episode.unwrap_or(r.episodes) as f64);
        let min = ep.values().copied().fold(f64::INFINITY, f64::min);
        let max = ep.values().copied().fold(f64::NEG_INFINITY, f64::max);
        let ok = ep["mdp"] <= min && ep["sarsa"] >= max && ep["mdp"] < ep["sarsa"];
        out.push(ClaimResult {
            id: "delta-first",
            claim: c5,
            rule: r5,
            verdict: verdict(ok),
            evidence: format!("median first episode: {}", fmt_map(&ep)),
        });
    }

    // 6. The inverse sigmoid deteriorates.
    let c6 = "The average reward deteriorates with the inverse-sigmoid reward";
    let r6 = "every learner's median relative gap to the optimum is larger under grid.reward = \"inverse-sigmoid\" than under \"sigmoid\" (raw rewards of the two forms are not comparable; MDP is exact under both, so it is left out)";
    let keys: Vec<&String> = axes.iter().flat_map(|a| a.keys.iter()).collect();
    let rc = keys.iter().position(|k| *k == "grid.reward");
    let both = rc.is_some_and(|c| {
        let v: Vec<&str> = all.iter().map(|r| r.values[c].as_str()).collect();
        v.contains(&"\"sigmoid\"") && v.contains(&"\"inverse-sigmoid\"")
    });
    match (rc, both) {
        (Some(c), true) => {
            let form = |f: &str| -> BTreeMap<&str, f64> {
                let rs: Vec<&RunRecord> = all
                    .iter()
                    .copied()
                    .filter(|r| r.values[c].trim_matches('"') == f)
                    .collect();
                let mut g: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
                for r in rs.into_iter().filter(|r| r.method != "mdp") {
                    g.entry(r.method.as_str()).or_default().push(r.relative_gap);
                }
                g.into_iter().map(|(k, v)| (k, median(&v))).collect()
            };
            let s = form("sigmoid");
            let i = form("inverse-sigmoid");
            let ok = s.iter().all(|(m, g)| i.get(m).is_some_and(|gi| *gi > *g));
            out.push(ClaimResult {
                id: "inverse-sigmoid",
                claim: c6,
                rule: r6,
                verdict: verdict(ok),
                evidence: format!(
                    "median relative gap, sigmoid: {}; inverse-sigmoid: {}",
                    fmt_map(&s),
                    fmt_map(&i)
                ),
            });
        }
        _ => out.push(nt(
            "inverse-sigmoid",
            c6,
            r6,
            "needs an axis grid.reward with \"sigmoid\" and \"inverse-sigmoid\"".into(),
        )),
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(method: &str, side: i64, ret: f64, time_s: f64) -> RunRecord {
        RunRecord {
            format: 1,
            spec_hash: "h".into(),
            run_id: format!("{method}-{side}-{ret}"),
            values: vec![format!("\"{method}\""), side.to_string(), side.to_string()],
            seed_index: 0,
            seed: 1,
            method: method.into(),
            scenario: "grid".into(),
            states: (side * side) as usize,
            greedy_return: ret,
            expected_return: ret,
            optimum: 0.0,
            optimum_exact: true,
            gap: -ret,
            relative_gap: -ret,
            success: true,
            flight_steps: 2 * side as usize - 2,
            shortest_steps: 2 * side as usize - 2,
            flight_time_s: 1.0,
            flight_energy_j: 1.0,
            convergence_episode: Some(10),
            ratio_episode: None,
            avg_reward_std: 0.1,
            episodes: 100,
            steps_total: 1000,
            policy_time_s: time_s,
            wall_s: time_s,
        }
    }

    fn axes() -> Vec<SweepAxis> {
        vec![
            SweepAxis::one(
                "rl.algo",
                ["q-learning", "mdp"].map(|s| Value::String(s.into())),
            ),
            SweepAxis {
                keys: vec!["grid.cells_x".into(), "grid.cells_y".into()],
                values: vec![
                    vec![Value::Integer(3), Value::Integer(3)],
                    vec![Value::Integer(6), Value::Integer(6)],
                ],
            },
        ]
    }

    #[test]
    fn the_small_grid_claim_follows_its_rule() {
        // MDP better and faster on 3 x 3 (the smallest): held.
        let rs = vec![
            rec("mdp", 3, -1.0, 0.001),
            rec("q-learning", 3, -2.0, 0.01),
            rec("mdp", 6, -5.0, 0.001),
            rec("q-learning", 6, -1.0, 0.01),
        ];
        let c = claims(&axes(), &rs);
        assert_eq!(c[0].verdict, Verdict::Held, "{}", c[0].evidence);
        // Slower on the smallest grid: did not hold.
        let mut slow = rs.clone();
        slow[0].policy_time_s = 1.0;
        assert_eq!(claims(&axes(), &slow)[0].verdict, Verdict::DidNotHold);
        // No MDP run on the smallest grid: a failed comparison, not a panic.
        let c = claims(&axes(), &rs[1..]);
        assert_eq!(c[0].verdict, Verdict::DidNotHold);
        // Every flight a shortest path: held; the reward form is not on an axis.
        assert_eq!(c[2].verdict, Verdict::Held);
        assert_eq!(c[5].verdict, Verdict::NotTestable);
    }

    #[test]
    fn figures_are_means_with_student_t_bands_per_axis_value() {
        let rs = vec![
            rec("q-learning", 3, -1.0, 0.0),
            rec("q-learning", 3, -3.0, 0.0),
            rec("q-learning", 6, -4.0, 0.0),
        ];
        let f = axis_figures(&axes(), &rs);
        let g = f.iter().find(|f| f.metric == "greedy_return").unwrap();
        let c = &g.curves[0];
        assert_eq!(c.xs, vec![3.0, 6.0]);
        assert_eq!(c.mean, vec![-2.0, -4.0]);
        // n = 2, s = sqrt(2): t(0.975, 1) = 12.706 times s / sqrt(2) = 12.706.
        assert!((c.ci95[0] - 12.706).abs() < 1e-3, "{}", c.ci95[0]);
        assert_eq!(c.ci95[1], 0.0);
        assert_eq!(c.n, vec![2, 1]);
        // A numeric axis is continuous.
        assert!(g.categories.is_none());
    }

    #[test]
    fn named_values_are_categories_indexed_by_the_curves() {
        let axes = vec![SweepAxis::one(
            "grid.reward",
            ["sigmoid", "inverse-sigmoid"].map(|s| Value::String(s.into())),
        )];
        let mut a = rec("q-learning", 3, -1.0, 0.0);
        a.values = vec!["\"inverse-sigmoid\"".into()];
        let f = axis_figures(&axes, &[a]);
        let g = f.iter().find(|f| f.metric == "greedy_return").unwrap();
        assert_eq!(
            g.categories,
            Some(vec!["sigmoid".to_string(), "inverse-sigmoid".to_string()])
        );
        // Only the second category has runs: its index is the x.
        assert_eq!(g.curves[0].xs, vec![1.0]);
        assert_eq!(g.x_label, "grid.reward");
    }

    #[test]
    fn a_zipped_axis_is_named_by_the_key_that_changes_and_matched_by_every_value() {
        // grid.reward_rule is "paper" at both steps; the grid size tells them apart.
        let axes = vec![SweepAxis {
            keys: vec!["grid.reward_rule".into(), "grid.cells_x".into()],
            values: vec![
                vec![Value::String("paper".into()), Value::Integer(4)],
                vec![Value::String("paper".into()), Value::Integer(5)],
            ],
        }];
        let r = |side: i64, ret: f64| {
            let mut x = rec("q-learning", side, ret, 0.0);
            x.values = vec!["\"paper\"".into(), side.to_string()];
            x
        };
        let f = axis_figures(&axes, &[r(4, -1.0), r(5, -3.0)]);
        let g = f.iter().find(|f| f.metric == "greedy_return").unwrap();
        assert_eq!(g.key, "grid.cells_x");
        assert!(g.categories.is_none());
        assert_eq!(g.curves[0].xs, vec![4.0, 5.0]);
        assert_eq!(g.curves[0].mean, vec![-1.0, -3.0]);
    }
}
