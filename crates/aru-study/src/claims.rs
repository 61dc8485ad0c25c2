//! The paper's claims (docs/model.md §10), one rule set with one [`Verdict`], decided on groups
//! of run records: `aru reproduce` gives each claim the parts of its study the claim is about
//! ([`STUDY_SCOPE`]); `aru sweep report` gives every claim its one sweep; the report of the
//! study also decides each claim on each part alone. A rule names what it needs (a method, a
//! grid-size axis, a reward-form axis, an `rl.gamma` axis); a group without it cannot test the
//! claim, and a claim no group can test is "not testable here".
//!
//! The evidence is numbers with a template ([`Evidence`]), rendered into words by
//! [`crate::present`]: `results.json` keeps the numbers.

use aru_experiment::stats::spread;
use aru_experiment::summary::RunSummary;
use aru_experiment::sweep::record::value_text;
use aru_experiment::sweep::{RunRecord, SweepAxis};
use aru_uav::scenario::OptimumKind;
use serde::Serialize;
use std::collections::BTreeMap;

/// A claim's verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Verdict {
    /// The rule holds on the runs.
    #[serde(rename = "held")]
    Held,
    /// It does not.
    #[serde(rename = "did not hold")]
    DidNotHold,
    /// No group of runs can decide it.
    #[serde(rename = "not testable here")]
    NotTestable,
}

impl Verdict {
    fn of(b: bool) -> Verdict {
        if b {
            Verdict::Held
        } else {
            Verdict::DidNotHold
        }
    }
}

/// A number or a name in a claim's evidence, with how it is shown.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Shown {
    /// A number, three decimals.
    Number {
        /// The value.
        value: f64,
    },
    /// A time given in seconds, shown in milliseconds with three decimals.
    Milliseconds {
        /// Seconds.
        seconds: f64,
    },
    /// `k` of `n`, shown `k/n`.
    Count {
        /// Successes.
        k: usize,
        /// Trials.
        n: usize,
    },
    /// A fraction shown as a whole percentage.
    Percent {
        /// The fraction.
        value: f64,
    },
    /// A number with every digit (17 decimals).
    Full {
        /// The value.
        value: f64,
    },
    /// A number in scientific notation.
    Sci {
        /// The value.
        value: f64,
    },
    /// A name or a phrase.
    Text {
        /// The text.
        text: String,
    },
    /// One value per method (or per group), shown `name value, name value`.
    Each {
        /// `(name, value)`.
        entries: Vec<(String, Shown)>,
    },
}

/// One sentence of evidence: a template whose `{}` take the values in order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evidence {
    /// The words, `{}` where a value goes.
    pub template: String,
    /// The values.
    pub values: Vec<Shown>,
}

/// A claim decided: its id, words, the rule that decides it, the verdict, the evidence and the
/// confounds of the comparison, named.
#[derive(Debug, Clone, Serialize)]
pub struct Claim {
    /// The claim's id.
    pub id: &'static str,
    /// The claim, as the paper makes it.
    pub claim: String,
    /// The rule that decides it.
    pub rule: &'static str,
    /// The verdict.
    pub verdict: Verdict,
    /// The numbers, sentence by sentence (or why it is not testable).
    pub evidence: Vec<Evidence>,
    /// Confounds of the comparison.
    pub confounds: &'static str,
}

/// A group of runs a claim is decided on: a sweep, or a part of the study.
#[derive(Debug, Clone)]
pub struct Group<'a> {
    /// Its name (the part's, or the sweep's hash).
    pub name: String,
    /// Its axes (the records' values follow their keys, in order).
    pub axes: &'a [SweepAxis],
    /// Its records.
    pub records: Vec<&'a RunRecord>,
}

/// What a claim is decided on, beyond the groups of runs: the threshold Delta of eq. 9, and
/// the study's DP scene and paper-literal reward where there are some.
#[derive(Debug, Clone, Default)]
pub struct Context<'a> {
    /// `rl.delta`.
    pub delta: f64,
    /// The scene where the radio decides (`aru reproduce` only).
    pub radio: Option<RadioEvidence>,
    /// The expected reward per cell under the paper-literal normalisation, `(min, max,
    /// metric span, unit)` (`aru reproduce` only).
    pub literal: Option<(f64, f64, f64, &'a str)>,
}

/// The radio scene's two paths, as the radio-decides claim reads them.
#[derive(Debug, Clone, Copy, Default)]
pub struct RadioEvidence {
    /// Steps, expected return and link reward of the DP path.
    pub optimal: (usize, f64, f64),
    /// The same of the east-then-north shortest path.
    pub shortest: (usize, f64, f64),
    /// Cells of the DP path off the other path.
    pub cells_differing: usize,
    /// The median exact expected return over every shortest flight.
    pub median_shortest: f64,
    /// How many shortest flights there are.
    pub shortest_flights: usize,
    /// The fraction of them the DP path beats.
    pub beats_fraction: f64,
}

/// Every claim id, in the paper's order; `target-N` for each of [`TARGET_SIZES`].
///
/// [`TARGET_SIZES`]: crate::analyse::TARGET_SIZES
pub const CLAIM_IDS: [&str; 12] = [
    "mdp-small",
    "sarsa-large",
    "shortest-path",
    "radio-decides",
    "mdp-constant",
    "delta-first",
    "inverse-sigmoid",
    "literal-sigmoid",
    "gamma-selection",
    "target-10",
    "target-20",
    "target-40",
];

/// The parts of `aru reproduce`'s study each claim is decided on.
pub const STUDY_SCOPE: [(&str, &[&str]); 12] = [
    ("mdp-small", &["size-table-i", "size-tuned"]),
    ("sarsa-large", &["size-table-i", "size-tuned"]),
    ("shortest-path", &["main", "size-tuned"]),
    ("radio-decides", &[]),
    ("mdp-constant", &["main"]),
    ("delta-first", &["main"]),
    ("inverse-sigmoid", &["main"]),
    ("literal-sigmoid", &[]),
    ("gamma-selection", &["gamma"]),
    ("target-10", &["size-tuned"]),
    ("target-20", &["size-tuned"]),
    ("target-40", &["size-tuned"]),
];

/// The tabular learners, and the order methods are listed in.
const LEARNERS: [&str; 4] = ["q-learning", "sarsa", "expected-sarsa", "double-q"];
const METHOD_ORDER: [&str; 5] = ["q-learning", "sarsa", "expected-sarsa", "double-q", "mdp"];

fn rank(m: &str) -> usize {
    METHOD_ORDER
        .iter()
        .position(|x| *x == m)
        .unwrap_or(METHOD_ORDER.len())
}

fn text(s: impl Into<String>) -> Shown {
    Shown::Text { text: s.into() }
}

fn number(value: f64) -> Shown {
    Shown::Number { value }
}

fn sentence(template: &str, values: Vec<Shown>) -> Evidence {
    Evidence {
        template: template.into(),
        values,
    }
}

/// The column of `key` among the axes' keys.
fn column(axes: &[SweepAxis], key: &str) -> Option<usize> {
    axes.iter()
        .flat_map(|a| a.keys.iter())
        .position(|k| k == key)
}

/// The grid size `(cells_x, cells_y)` of a record, from a size axis (one of the two keys on
/// an axis: the other taken equal).
fn size_of(axes: &[SweepAxis], r: &RunRecord) -> Option<(usize, usize)> {
    let x = column(axes, "grid.cells_x");
    let y = column(axes, "grid.cells_y");
    let get = |c: usize| r.number(c).map(|v| v as usize);
    match (x, y) {
        (Some(x), Some(y)) => Some((get(x)?, get(y)?)),
        (Some(x), None) => get(x).map(|n| (n, n)),
        (None, Some(y)) => get(y).map(|n| (n, n)),
        _ => None,
    }
}

fn size_label((x, y): (usize, usize)) -> String {
    format!("{x} x {y}")
}

impl<'a> Group<'a> {
    fn has(&self, m: &str) -> bool {
        self.records.iter().any(|r| r.method == m)
    }

    fn learners(&self) -> Vec<&'static str> {
        LEARNERS.iter().copied().filter(|m| self.has(m)).collect()
    }

    /// The grid sizes of its size axis, smallest first (by cells).
    fn sizes(&self) -> Vec<(usize, usize)> {
        let mut s: Vec<(usize, usize)> = self
            .records
            .iter()
            .filter_map(|r| size_of(self.axes, r))
            .collect();
        s.sort_by_key(|&(x, y)| (x * y, x));
        s.dedup();
        s
    }

    fn at_size(&self, size: (usize, usize)) -> Vec<&'a RunRecord> {
        self.records
            .iter()
            .copied()
            .filter(|r| size_of(self.axes, r) == Some(size))
            .collect()
    }

    /// Its records under the sigmoid reward where it varies the reward form, else all.
    fn sigmoid(&self) -> Vec<&'a RunRecord> {
        match column(self.axes, "grid.reward") {
            Some(c) => self
                .records
                .iter()
                .copied()
                .filter(|r| r.text(c).as_deref() == Some("sigmoid"))
                .collect(),
            None => self.records.clone(),
        }
    }
}

/// Median of `f` per method over `records`, in method order.
fn medians(records: &[&RunRecord], f: impl Fn(&RunSummary) -> Option<f64>) -> Vec<(String, f64)> {
    let mut g: BTreeMap<(usize, &str), Vec<f64>> = BTreeMap::new();
    for r in records {
        let e = g.entry((rank(&r.method), r.method.as_str())).or_default();
        if let Some(v) = f(&r.summary) {
            e.push(v);
        }
    }
    g.into_iter()
        .map(|((_, m), v)| (m.to_string(), median(&v)))
        .collect()
}

fn median(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        f64::NAN
    } else {
        spread(xs).median
    }
}

fn get(m: &[(String, f64)], k: &str) -> f64 {
    m.iter().find(|e| e.0 == k).map_or(f64::NAN, |e| e.1)
}

fn each(m: &[(String, f64)], shown: impl Fn(f64) -> Shown) -> Shown {
    Shown::Each {
        entries: m.iter().map(|(k, v)| (k.clone(), shown(*v))).collect(),
    }
}

fn without(m: &[(String, f64)], k: &str) -> Vec<(String, f64)> {
    m.iter().filter(|e| e.0 != k).cloned().collect()
}

/// Decides every claim: `scope(id)` gives the groups a claim is decided on.
pub fn decide<'a>(scope: impl Fn(&str) -> Vec<Group<'a>>, cx: &Context<'_>) -> Vec<Claim> {
    CLAIM_IDS
        .iter()
        .map(|id| decide_one(id, &scope(id), cx))
        .collect()
}

/// Decides claim `id` on `groups`.
pub fn decide_one(id: &'static str, groups: &[Group<'_>], cx: &Context<'_>) -> Claim {
    match id {
        "mdp-small" => mdp_small(groups),
        "sarsa-large" => sarsa_large(groups),
        "shortest-path" => shortest_path(groups),
        "radio-decides" => radio_decides(cx),
        "mdp-constant" => mdp_constant(groups),
        "delta-first" => delta_first(groups, cx.delta),
        "inverse-sigmoid" => inverse_sigmoid(groups),
        "literal-sigmoid" => literal_sigmoid(cx),
        "gamma-selection" => gamma_selection(groups, cx.delta),
        t => {
            let n = t
                .strip_prefix("target-")
                .and_then(|n| n.parse().ok())
                .unwrap_or(0);
            target(id, n, groups)
        }
    }
}

/// Combines the groups that could test a rule: held if it held on each, not testable if none
/// could.
fn verdict_over(results: &[bool]) -> Verdict {
    if results.is_empty() {
        Verdict::NotTestable
    } else {
        Verdict::of(results.iter().all(|&b| b))
    }
}

/// The tolerance of a "larger" or "smaller" against `v`: 1e-6 of its magnitude, at least 1e-9,
/// so that a difference in the last digits never decides a verdict.
fn tol(v: f64) -> f64 {
    (1e-6 * v.abs()).max(1e-9)
}

fn untestable(why: &str) -> Vec<Evidence> {
    vec![sentence(why, Vec::new())]
}

fn mdp_small(groups: &[Group<'_>]) -> Claim {
    let mut results = Vec::new();
    let mut evidence = Vec::new();
    for g in groups {
        let sizes = g.sizes();
        if !g.has("mdp") || g.learners().is_empty() || sizes.len() < 2 {
            continue;
        }
        let rs = g.at_size(sizes[0]);
        let ret = medians(&rs, |s| Some(s.policy_expected_return));
        let time = medians(&rs, |s| Some(s.policy_time_s));
        let (mr, mt) = (get(&ret, "mdp"), get(&time, "mdp"));
        let others = without(&ret, "mdp");
        // A method with no run at this size makes a comparison NaN: the rule fails.
        let better = others.iter().all(|(_, v)| mr >= v - tol(*v));
        let faster = without(&time, "mdp").iter().all(|(_, v)| mt < *v - tol(*v));
        results.push(better && faster);
        evidence.push(sentence(
            "{} ({}): median expected return MDP {} vs {}; median time to policy MDP {} ms vs {} ms.",
            vec![
                text(size_label(sizes[0])),
                text(g.name.clone()),
                number(mr),
                each(&others, number),
                Shown::Milliseconds { seconds: mt },
                each(&without(&time, "mdp"), |s| Shown::Milliseconds { seconds: s }),
            ],
        ));
    }
    let verdict = verdict_over(&results);
    if verdict == Verdict::NotTestable {
        evidence = untestable(
            "No group has MDP, a learner and a grid-size axis (grid.cells_x) of two or more sizes.",
        );
    }
    Claim {
        id: "mdp-small",
        claim: "MDP does better on small grids and in less time.".into(),
        rule: "On the smallest grid of each group with MDP, a learner and two or more grid sizes (pooled over its other axes and its seeds): MDP's median expected return of the greedy policy is at least every learner's median, and MDP's median time to its policy (building the known model and value iteration, not its recorded flights) is below every learner's median learning time, each comparison with a tolerance of 1e-6 of the value. Held if both hold in every such group.",
        verdict,
        evidence,
        confounds: "MDP is given the scenario's model (its transitions and expected rewards come from the same per-cell tables the environment draws from) that the learners must sample; its time includes building that model from the tables but not the tables themselves, which the learners' environment needs too, nor the flights it records for the curves.",
    }
}

fn sarsa_large(groups: &[Group<'_>]) -> Claim {
    let mut results = Vec::new();
    let mut evidence = Vec::new();
    for g in groups {
        let sizes = g.sizes();
        let rivals: Vec<&str> = ["q-learning", "mdp"]
            .into_iter()
            .filter(|m| g.has(m))
            .collect();
        if !g.has("sarsa") || rivals.is_empty() || sizes.len() < 2 {
            continue;
        }
        let largest = sizes[sizes.len() - 1];
        let rs = g.at_size(largest);
        let ret = medians(&rs, |s| Some(s.policy_expected_return));
        let time = medians(&rs, |s| s.reached_goal.then_some(s.flight_time_s));
        let reached: Vec<(String, Shown)> = ["sarsa", "q-learning", "mdp"]
            .iter()
            .filter(|m| g.has(m))
            .map(|m| {
                let of: Vec<&&RunRecord> = rs.iter().filter(|r| r.method == *m).collect();
                let k = of.iter().filter(|r| r.summary.reached_goal).count();
                (m.to_string(), Shown::Count { k, n: of.len() })
            })
            .collect();
        let best = rivals
            .iter()
            .all(|m| get(&ret, "sarsa") > get(&ret, m) + tol(get(&ret, m)));
        let longer = rivals
            .iter()
            .all(|m| get(&time, "sarsa") > get(&time, m) + tol(get(&time, m)));
        results.push(best && longer);
        let pick = |m: &[(String, f64)]| -> Vec<(String, f64)> {
            m.iter()
                .filter(|e| e.0 == "sarsa" || rivals.contains(&e.0.as_str()))
                .cloned()
                .collect()
        };
        evidence.push(sentence(
            "{} ({}): median expected return {}; median flight time, flights that reached B (s) {} (reached B: {}).",
            vec![
                text(size_label(largest)),
                text(g.name.clone()),
                each(&pick(&ret), number),
                each(&pick(&time), number),
                Shown::Each { entries: reached },
            ],
        ));
    }
    let verdict = verdict_over(&results);
    if verdict == Verdict::NotTestable {
        evidence = untestable(
            "No group has SARSA, Q-learning or MDP, and a grid-size axis of two or more sizes.",
        );
    }
    Claim {
        id: "sarsa-large",
        claim: "SARSA does better on larger grids at the cost of longer flights.".into(),
        rule: "On the largest grid of each group with SARSA, Q-learning or MDP and two or more grid sizes: SARSA's median expected return is above Q-learning's and MDP's medians (those the group ran), and SARSA's median flight time (over flights that reached B) is above theirs. Held if both hold in every such group.",
        verdict,
        evidence,
        confounds: "SARSA learns the value of its exploring policy, so its greedy policy keeps away from costly moves. MDP is exact for the objective it optimises (the discounted return at the part's gamma, with Table I's 0.8), not for the undiscounted return compared here, so beating it there measures the discount, not the method.",
    }
}

fn shortest_path(groups: &[Group<'_>]) -> Claim {
    // k of the n flights that landed were shortest; `landed` of `flown` flights landed.
    let (mut k, mut n) = (0usize, 0usize);
    let (mut landed, mut flown) = (0usize, 0usize);
    let mut per: Vec<(String, Shown)> = Vec::new();
    for g in groups {
        let rs: Vec<&RunRecord> = g
            .sigmoid()
            .into_iter()
            .filter(|r| r.scenario == "grid")
            .collect();
        // Per grid size (or the whole group) and method.
        // (grid size, method rank, method) -> (shortest paths, flights).
        type Cell<'r> = ((usize, usize), usize, &'r str);
        let mut cells: BTreeMap<Cell<'_>, (usize, usize)> = BTreeMap::new();
        for r in &rs {
            let size = size_of(g.axes, r).unwrap_or((0, 0));
            let e = cells
                .entry((size, rank(&r.method), r.method.as_str()))
                .or_default();
            flown += 1;
            if r.summary.reached_goal {
                landed += 1;
                e.0 += r.summary.shortest_path() as usize;
                e.1 += 1;
            }
        }
        for ((size, _, m), (kk, nn)) in cells {
            k += kk;
            n += nn;
            let label = if size == (0, 0) {
                format!("{} {m}", g.name)
            } else {
                format!("{} {} {m}", g.name, size_label(size))
            };
            per.push((label, Shown::Count { k: kk, n: nn }));
        }
    }
    let (verdict, evidence) = if n == 0 {
        (
            Verdict::NotTestable,
            untestable("No greedy flight on the grid scenario reached B."),
        )
    } else {
        let f = k as f64 / n as f64;
        (
            Verdict::of(f >= 0.95),
            vec![
                sentence(
                    "{} ({}) of the greedy flights that reached B took the fewest steps: {}.",
                    vec![
                        Shown::Percent { value: f },
                        Shown::Count { k, n },
                        Shown::Each { entries: per },
                    ],
                ),
                sentence(
                    "Landing, reported apart: {} of the greedy flights reached B.",
                    vec![Shown::Count {
                        k: landed,
                        n: flown,
                    }],
                ),
            ],
        )
    };
    Claim {
        id: "shortest-path",
        claim: "The learned trajectory is the shortest path from A to B.".into(),
        rule: "Over the greedy flights of the groups on the grid scenario that reach B (every method, point and seed; under the sigmoid reward where a group varies the reward form): held if at least 95% of them take the fewest steps. Whether the flights land is a different question, reported beside as a count.",
        verdict,
        evidence,
        confounds: "Under the markov rule with energy weight 1 every detour costs more than any cell pays, so the exact optimum is itself a shortest path here; the claim then tests whether the learners find the optimum's length.",
    }
}

fn radio_decides(cx: &Context<'_>) -> Claim {
    let (verdict, evidence) = match &cx.radio {
        None => (
            Verdict::NotTestable,
            untestable("Needs the radio scene of aru reproduce (a DP study, not runs)."),
        ),
        Some(r) => (
            Verdict::of(
                r.optimal.0 == r.shortest.0
                    && r.optimal.1 > r.median_shortest + 1e-6 * r.median_shortest.abs().max(1.0),
            ),
            vec![sentence(
                "DP: {} steps, expected return {}, link reward {}; the {} shortest flights: median expected return {}, the DP flight beats {} of them; east then north: {} steps, expected return {}, link reward {}; {} of the DP path's cells are off it.",
                vec![
                    text(r.optimal.0.to_string()),
                    number(r.optimal.1),
                    number(r.optimal.2),
                    text(r.shortest_flights.to_string()),
                    number(r.median_shortest),
                    Shown::Percent {
                        value: r.beats_fraction,
                    },
                    text(r.shortest.0.to_string()),
                    number(r.shortest.1),
                    number(r.shortest.2),
                    text(r.cells_differing.to_string()),
                ],
            )],
        ),
    };
    Claim {
        id: "radio-decides",
        claim: "Among shortest paths, the radio decides which one is optimal (scene of the radio study).".into(),
        rule: "Held if the DP path is a shortest flight and its exact expected return is above the median over every shortest flight from A to B by more than 1e-6 of its magnitude (every shortest flight costs the same energy, so the difference is the radio's).",
        verdict,
        evidence,
        confounds: "",
    }
}

fn mdp_constant(groups: &[Group<'_>]) -> Claim {
    let mut results = Vec::new();
    let mut evidence = Vec::new();
    for g in groups {
        if !g.has("mdp") || g.learners().is_empty() {
            continue;
        }
        let rs = g.sigmoid();
        let sd = medians(&rs, |s| Some(s.avg_reward_std));
        let greedy = medians(&rs, |s| Some(s.greedy_std_over_evaluations));
        let m = get(&sd, "mdp");
        results.push(without(&sd, "mdp").iter().all(|(_, l)| m < 0.5 * l));
        evidence.push(sentence(
            "{}: behaviour curves, median std over episodes MDP {}, {}. Greedy curves (like with like): MDP {}, {}.",
            vec![
                text(g.name.clone()),
                number(m),
                each(&without(&sd, "mdp"), number),
                number(get(&greedy, "mdp")),
                each(&without(&greedy, "mdp"), number),
            ],
        ));
    }
    let verdict = verdict_over(&results);
    if verdict == Verdict::NotTestable {
        evidence = untestable("No group has MDP and a learner.");
    }
    Claim {
        id: "mdp-constant",
        claim: "MDP's average reward per episode is almost constant (Fig. 5).".into(),
        rule: "In each group with MDP and a learner (under the sigmoid reward where it varies the reward form): held if MDP's median standard deviation over episodes of the behaviour curve (average reward per episode) is below half of every learner's median; repeated like with like on the greedy evaluation curves (standard deviation of the greedy policy's expected return over the second half of the evaluations), reported beside.",
        verdict,
        evidence,
        confounds: "MDP's curve is a fixed greedy policy while the learners explore with epsilon > 0; only the in-cell randomness of the reward moves MDP's. On the greedy curves MDP is exactly flat (a fixed policy) and the learners' spread is their policy changing.",
    }
}

/// The methods ordered by when they reach a ratio <= Delta: more seeds reaching it first, then
/// the earlier median among those that did.
fn ratio_order(
    rs: &[&RunRecord],
    f: impl Fn(&RunSummary) -> Option<usize>,
) -> (Vec<String>, bool, Vec<(String, Shown)>) {
    let mut g: BTreeMap<(usize, &str), Vec<Option<usize>>> = BTreeMap::new();
    for r in rs {
        g.entry((rank(&r.method), r.method.as_str()))
            .or_default()
            .push(f(&r.summary));
    }
    let mut keyed: Vec<(String, usize, f64, usize)> = g
        .into_iter()
        .map(|((_, m), v)| {
            let got: Vec<f64> = v.iter().flatten().map(|&e| e as f64).collect();
            let med = if got.is_empty() {
                f64::INFINITY
            } else {
                median(&got)
            };
            (m.to_string(), got.len(), med, v.len())
        })
        .collect();
    let detail: Vec<(String, Shown)> = keyed
        .iter()
        .map(|(m, k, med, n)| {
            let shown = if *k == 0 {
                text(format!("{k}/{n} (none)"))
            } else {
                text(format!("{k}/{n}: median {med:.3}"))
            };
            (m.clone(), shown)
        })
        .collect();
    let none = keyed.iter().all(|e| e.1 == 0);
    keyed.sort_by(|a, b| b.1.cmp(&a.1).then(a.2.total_cmp(&b.2)));
    (keyed.into_iter().map(|e| e.0).collect(), none, detail)
}

fn delta_first(groups: &[Group<'_>], delta: f64) -> Claim {
    let mut results = Vec::new();
    let mut evidence = Vec::new();
    for g in groups {
        if !g.has("mdp") || !g.has("sarsa") || g.learners().len() < 2 {
            continue;
        }
        let rs = g.sigmoid();
        let (oc, none_c, dc) = ratio_order(&rs, |s| s.first_ratio_consistent_le_delta);
        let (op, none_p, dp) = ratio_order(&rs, |s| s.first_ratio_le_delta);
        results.push(
            !none_c
                && oc.first().map(String::as_str) == Some("mdp")
                && oc.last().map(String::as_str) == Some("sarsa"),
        );
        let label = |none: bool, o: &[String]| {
            if none {
                "no method reaches it".to_string()
            } else {
                format!("order {}", o.join(" < "))
            }
        };
        evidence.push(sentence(
            "{}: consistent form (AR over discounted returns): {} ({}). As printed (Q0 against undiscounted AR): {} ({}).",
            vec![
                text(g.name.clone()),
                text(label(none_c, &oc)),
                Shown::Each { entries: dc },
                text(label(none_p, &op)),
                Shown::Each { entries: dp },
            ],
        ));
    }
    let verdict = verdict_over(&results);
    if verdict == Verdict::NotTestable {
        evidence = untestable("No group has MDP, SARSA and another learner.");
    }
    Claim {
        id: "delta-first",
        claim: format!(
            "MDP reaches the ratio <= Delta = {delta} sooner; SARSA is the slowest (Fig. 6)."
        ),
        rule: "In each group with MDP, SARSA and another learner (under the sigmoid reward where it varies the reward form), each ratio form: the first episode with ratio <= Delta, median over the seeds that got there; a method reaching it in fewer seeds than another is slower than it. Held if, in the consistent form (like with like), MDP is first and SARSA last in every such group; the printed form is reported beside.",
        verdict,
        evidence,
        confounds: "MDP's Q0 is exact and fixed from the first episode, the learners' grows from 0; the printed ratio compares a discounted Q0 with an undiscounted AR and cannot reach 0 even for an exact method.",
    }
}

/// Per learner (not MDP) of `records`: how many greedy policies attain the optimum of the
/// objective their method optimises (the discounted optimum at its gamma where it has one),
/// within [`tol`] of it, and how many land, of how many.
fn own_optimum_counts(records: &[&RunRecord]) -> Vec<(String, usize, usize, usize)> {
    let mut g: BTreeMap<(usize, &str), (usize, usize, usize)> = BTreeMap::new();
    for r in records.iter().filter(|r| r.method != "mdp") {
        let s = &r.summary;
        let (target, got) = match (s.discounted_optimum, s.policy_discounted_return) {
            (Some(o), Some(v)) => (o, v),
            _ => (s.optimum, s.policy_expected_return),
        };
        let e = g.entry((rank(&r.method), r.method.as_str())).or_default();
        e.0 += usize::from(got >= target - tol(target));
        e.1 += usize::from(s.reached_goal);
        e.2 += 1;
    }
    g.into_iter()
        .map(|((_, m), (k, l, n))| (m.to_string(), k, l, n))
        .collect()
}

fn inverse_sigmoid(groups: &[Group<'_>]) -> Claim {
    let mut results = Vec::new();
    let mut evidence = Vec::new();
    for g in groups {
        let Some(c) = column(g.axes, "grid.reward") else {
            continue;
        };
        let form = |f: &str| -> Vec<&RunRecord> {
            g.records
                .iter()
                .copied()
                .filter(|r| r.text(c).as_deref() == Some(f))
                .collect()
        };
        let (sg, inv) = (form("sigmoid"), form("inverse-sigmoid"));
        if sg.is_empty() || inv.is_empty() {
            continue;
        }
        let (cs, ci) = (own_optimum_counts(&sg), own_optimum_counts(&inv));
        if cs.is_empty() {
            continue;
        }
        // Fewer seeds at their own optimum under the inverse sigmoid, for every learner (the
        // same seeds under both forms, so counts compare directly).
        results.push(cs.iter().all(|(m, k, _, n)| {
            ci.iter()
                .find(|e| &e.0 == m)
                .is_some_and(|e| e.3 == *n && e.1 < *k)
        }));
        let shown = |c: &[(String, usize, usize, usize)], landed: bool| Shown::Each {
            entries: c
                .iter()
                .map(|(m, k, l, n)| {
                    (
                        m.clone(),
                        Shown::Count {
                            k: if landed { *l } else { *k },
                            n: *n,
                        },
                    )
                })
                .collect(),
        };
        let ar_s = medians(&sg, |s| Some(s.final_avg_reward));
        let ar_i = medians(&inv, |s| Some(s.final_avg_reward));
        evidence.push(sentence(
            "{}: greedy policies at the optimum of their own objective, sigmoid {}; inverse sigmoid {}. Landing, sigmoid {}; inverse sigmoid {}. Raw final average reward (not compared), sigmoid {}; inverse sigmoid {}.",
            vec![
                text(g.name.clone()),
                shown(&cs, false),
                shown(&ci, false),
                shown(&cs, true),
                shown(&ci, true),
                each(&ar_s, number),
                each(&ar_i, number),
            ],
        ));
    }
    let verdict = verdict_over(&results);
    if verdict == Verdict::NotTestable {
        evidence = untestable(
            "No group has an axis grid.reward with \"sigmoid\" and \"inverse-sigmoid\" and a learner.",
        );
    }
    Claim {
        id: "inverse-sigmoid",
        claim: "The average reward deteriorates with the inverse-sigmoid reward (Fig. 5).".into(),
        rule: "In each group with a grid.reward axis holding both forms: per learner, the number of seeds whose greedy policy attains the optimum of the objective the method optimises (the discounted optimum at its gamma; within 1e-6 of its magnitude), a count that no rescaling of the rewards or the energy weight's share of them changes. Held if every learner attains it in fewer seeds under the inverse sigmoid than under the sigmoid. Landing counts are shown beside; raw average rewards are not compared: the sigmoid of min-max values lies in [0.5, 0.73], the inverse sigmoid in [0.73, 1].",
        verdict,
        evidence,
        confounds: "The two forms define different problems (the inverse sigmoid rewards low loss, the sigmoid high loss), and the energy weight changes both: the count says how often learning solves each problem, not which problem is harder in any absolute unit. MDP is left out, as it solves every problem exactly.",
    }
}

fn literal_sigmoid(cx: &Context<'_>) -> Claim {
    let (verdict, evidence) = match cx.literal {
        None => (
            Verdict::NotTestable,
            untestable(
                "Needs the reward tables of aru reproduce's literal part (not in run records).",
            ),
        ),
        Some((lo, hi, span, unit)) => (
            Verdict::of(hi - lo == 0.0 && hi == 1.0),
            vec![sentence(
                "Expected reward per cell in [{}, {}] (spread {}) while the metric spans {} {}.",
                vec![
                    Shown::Full { value: lo },
                    Shown::Full { value: hi },
                    Shown::Sci { value: hi - lo },
                    number(span),
                    text(unit),
                ],
            )],
        ),
    };
    Claim {
        id: "literal-sigmoid",
        claim: "Paper-literal reward: the sigmoid of the path loss in dB is 1.0 in every cell, so it carries no information.".into(),
        rule: "Held if the expected sigmoid reward of every cell, with normalisation none, is exactly 1.0 (spread 0).",
        verdict,
        evidence,
        confounds: "",
    }
}

/// The discount-factor selection of eq. 9 on a group with an `rl.gamma` axis: per method and
/// gamma, the mean over seeds of the final ratio in each form; the selected gamma per method
/// (the smallest final ratio at or below Delta).
#[derive(Debug, Clone, Serialize)]
pub struct GammaTable {
    /// The methods, in order.
    pub methods: Vec<String>,
    /// Delta.
    pub delta: f64,
    /// The rows, one per gamma.
    pub rows: Vec<GammaRow>,
    /// The gamma each method selects, as printed.
    pub selected: Vec<Option<f64>>,
    /// The gamma each method selects, in the consistent form.
    pub selected_consistent: Vec<Option<f64>>,
}

/// One gamma of a [`GammaTable`].
#[derive(Debug, Clone, Serialize)]
pub struct GammaRow {
    /// The discount factor.
    pub gamma: f64,
    /// Mean final ratio as printed, per method.
    pub final_ratio: Vec<f64>,
    /// Mean final ratio in the consistent form, per method.
    pub final_ratio_consistent: Vec<f64>,
    /// Whether the printed ratio is at most Delta, per method.
    pub qualifies: Vec<bool>,
    /// Whether the consistent ratio is at most Delta, per method.
    pub qualifies_consistent: Vec<bool>,
}

/// The gamma table of a group, if it has an `rl.gamma` axis.
pub fn gamma_table(g: &Group<'_>, delta: f64) -> Option<GammaTable> {
    let c = column(g.axes, "rl.gamma")?;
    let mut gammas: Vec<f64> = g.records.iter().filter_map(|r| r.number(c)).collect();
    gammas.sort_by(f64::total_cmp);
    gammas.dedup();
    let mut methods: Vec<&str> = g.records.iter().map(|r| r.method.as_str()).collect();
    methods.sort_by_key(|m| rank(m));
    methods.dedup();
    let mut best: Vec<Option<(f64, f64)>> = vec![None; methods.len()];
    let mut best_c: Vec<Option<(f64, f64)>> = vec![None; methods.len()];
    let mut rows = Vec::new();
    for &gamma in &gammas {
        let mut row = GammaRow {
            gamma,
            final_ratio: Vec::new(),
            final_ratio_consistent: Vec::new(),
            qualifies: Vec::new(),
            qualifies_consistent: Vec::new(),
        };
        for (mi, m) in methods.iter().enumerate() {
            let rs: Vec<&RunSummary> = g
                .records
                .iter()
                .filter(|r| r.method == *m && r.number(c) == Some(gamma))
                .map(|r| &r.summary)
                .collect();
            let mean = |f: &dyn Fn(&RunSummary) -> f64| {
                rs.iter().map(|s| f(s)).sum::<f64>() / rs.len().max(1) as f64
            };
            let (fr, fc) = (
                mean(&|s| s.final_ratio),
                mean(&|s| s.final_ratio_consistent),
            );
            for (x, b, q) in [
                (fr, &mut best[mi], &mut row.qualifies),
                (fc, &mut best_c[mi], &mut row.qualifies_consistent),
            ] {
                let ok = x <= delta;
                if ok && b.is_none_or(|(_, v)| x < v) {
                    *b = Some((gamma, x));
                }
                q.push(ok);
            }
            row.final_ratio.push(fr);
            row.final_ratio_consistent.push(fc);
        }
        rows.push(row);
    }
    Some(GammaTable {
        methods: methods.iter().map(|m| m.to_string()).collect(),
        delta,
        rows,
        selected: best.iter().map(|b| b.map(|x| x.0)).collect(),
        selected_consistent: best_c.iter().map(|b| b.map(|x| x.0)).collect(),
    })
}

fn gamma_selection(groups: &[Group<'_>], delta: f64) -> Claim {
    let mut results = Vec::new();
    let mut evidence = Vec::new();
    for g in groups {
        let Some(t) = gamma_table(g, delta) else {
            continue;
        };
        let sel = |v: &[Option<f64>]| Shown::Each {
            entries: t
                .methods
                .iter()
                .zip(v)
                .map(|(m, s)| {
                    (
                        m.clone(),
                        text(s.map_or("none".to_string(), |x| x.to_string())),
                    )
                })
                .collect(),
        };
        results.push(t.selected_consistent.iter().all(|s| *s == Some(0.8)));
        evidence.push(sentence(
            "{}: selected (consistent form): {}. Selected (as printed): {}.",
            vec![
                text(g.name.clone()),
                sel(&t.selected_consistent),
                sel(&t.selected),
            ],
        ));
    }
    let verdict = verdict_over(&results);
    if verdict == Verdict::NotTestable {
        evidence = untestable("No group has an rl.gamma axis.");
    }
    Claim {
        id: "gamma-selection",
        claim: "The discount factor selected by eq. 9 (smallest final ratio at or below Delta) is the paper's 0.8.".into(),
        rule: "In each group with an rl.gamma axis: the final ratio of a method at a gamma is the mean over seeds of its ratio over the last rl.window episodes. Held if, in the consistent form, every method selects gamma = 0.8 in every such group; the printed form is reported beside.",
        verdict,
        evidence,
        confounds: "The ratio measures how well Q0 predicts the return, not how good the policy is: a gamma can qualify with a policy that never lands.",
    }
}

fn target(id: &'static str, n: usize, groups: &[Group<'_>]) -> Claim {
    let mut results = Vec::new();
    let mut evidence = Vec::new();
    for g in groups {
        if !g.sizes().contains(&(n, n)) {
            continue;
        }
        let rs: Vec<&RunRecord> = g
            .at_size((n, n))
            .into_iter()
            .filter(|r| r.method == "q-learning")
            .collect();
        if rs.is_empty() {
            continue;
        }
        let rel: Vec<f64> = rs.iter().map(|r| r.summary.relative_gap).collect();
        let med = median(&rel);
        let within = rel.iter().filter(|&&x| x <= 0.01 + 1e-12).count();
        let exact = rs
            .iter()
            .all(|r| r.summary.optimum_kind == OptimumKind::Exact);
        results.push(exact && med <= 0.01 + 1e-12);
        evidence.push(sentence(
            "{}: median relative gap {}; {} seeds within 1%.",
            vec![
                text(g.name.clone()),
                number(med),
                Shown::Count {
                    k: within,
                    n: rel.len(),
                },
            ],
        ));
    }
    let verdict = verdict_over(&results);
    if verdict == Verdict::NotTestable {
        evidence = untestable(&format!("No group ran Q-learning on {n} x {n}."));
    }
    Claim {
        id,
        claim: format!(
            "Target: Q-learning within 1% of the exact optimum on {n} x {n} (median over seeds)."
        ),
        rule: "In each group with Q-learning on that grid: met if the optimum is exact and the median relative gap over seeds is at most 0.01 (in every such group).",
        verdict,
        evidence,
        confounds: "",
    }
}

/// The groups of a sweep for a claim: the sweep itself.
pub fn sweep_group<'a>(name: &str, axes: &'a [SweepAxis], records: &'a [RunRecord]) -> Group<'a> {
    Group {
        name: name.to_string(),
        axes,
        records: records.iter().collect(),
    }
}

/// A value of an axis key of a record as the claims read it (for tests and the report).
pub fn axis_text(axes: &[SweepAxis], r: &RunRecord, key: &str) -> Option<String> {
    column(axes, key)
        .and_then(|c| r.values.get(c))
        .map(value_text)
}
