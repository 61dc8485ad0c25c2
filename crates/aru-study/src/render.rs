//! The study's numbers in words and as files: numbers as the report shows them (three
//! decimals, `median [q1, q3]`, `k/n`), a claim's evidence rendered from its template, a claim
//! as a report block, and the files of an output set.

use crate::claims::{Claim, Evidence, Shown, Verdict};
use aru_experiment::stats::{Rate, Split, Spread};
use aru_report::Block;

/// One file of an output set: its path relative to the set (`/`-separated) and its bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutFile {
    /// The path within the set, e.g. `sweeps/main/runs.csv`.
    pub path: String,
    /// The contents.
    pub bytes: Vec<u8>,
}

impl OutFile {
    /// A file.
    pub fn new(path: impl Into<String>, bytes: Vec<u8>) -> Self {
        Self {
            path: path.into(),
            bytes,
        }
    }
}

/// A value as pretty JSON with a final newline (what every `.json` output is).
pub fn json_bytes<T: serde::Serialize + ?Sized>(value: &T) -> Vec<u8> {
    let mut s =
        serde_json::to_string_pretty(value).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    s.push('\n');
    s.into_bytes()
}

/// Three decimals, `n/a` if not finite (and no `-0.000` for a rounding residue).
pub fn f3(x: f64) -> String {
    if !x.is_finite() {
        return "n/a".into();
    }
    let s = format!("{x:.3}");
    if s == "-0.000" { "0.000".into() } else { s }
}

/// `mean ± t-interval` (the mean alone for one seed).
pub fn pm(s: &Spread) -> String {
    match s.ci95 {
        Some(h) => format!("{} ± {}", f3(s.mean), f3(h)),
        None => f3(s.mean),
    }
}

/// `median [q1, q3]`.
pub fn mq(s: &Spread) -> String {
    if s.n == 0 {
        return "n/a".into();
    }
    format!("{} [{}, {}]", f3(s.median), f3(s.q1), f3(s.q3))
}

/// A rate as `k/n`.
pub fn kn(r: &Rate) -> String {
    format!("{}/{}", r.successes, r.n)
}

/// A bimodal outcome: `k/n reached; median [q1, q3] when reached`.
pub fn sp(s: &Split) -> String {
    if s.reached.successes == 0 {
        format!("{} (none)", kn(&s.reached))
    } else {
        format!("{}: {}", kn(&s.reached), mq(&s.when_reached))
    }
}

fn shown(v: &Shown) -> String {
    match v {
        Shown::Number { value } => f3(*value),
        Shown::Milliseconds { seconds } => f3(1e3 * seconds),
        Shown::Count { k, n } => format!("{k}/{n}"),
        Shown::Percent { value } => format!("{:.0}%", 100.0 * value),
        Shown::Full { value } => format!("{value:.17}"),
        Shown::Sci { value } => format!("{value:e}"),
        Shown::Text { text } => text.clone(),
        Shown::Each { entries } => entries
            .iter()
            .map(|(k, v)| format!("{k} {}", shown(v)))
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// The evidence in words: each template with its values, one sentence after another.
pub fn render_evidence(evidence: &[Evidence]) -> String {
    evidence
        .iter()
        .map(|e| {
            let mut out = String::new();
            let mut values = e.values.iter();
            let mut parts = e.template.split("{}");
            if let Some(first) = parts.next() {
                out.push_str(first);
            }
            for p in parts {
                out.push_str(&values.next().map(shown).unwrap_or_default());
                out.push_str(p);
            }
            out
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// A claim as a report block: its words, rule, verdict and evidence (with its confounds).
pub fn claim_block(c: &Claim) -> Block {
    let mut evidence = render_evidence(&c.evidence);
    if !c.confounds.is_empty() {
        evidence.push_str(" Confounds: ");
        evidence.push_str(c.confounds);
    }
    Block::Claim(aru_report::Claim {
        claim: c.claim.clone(),
        rule: c.rule.to_string(),
        verdict: match c.verdict {
            Verdict::Held => aru_report::Verdict::Held,
            Verdict::DidNotHold => aru_report::Verdict::DidNotHold,
            Verdict::NotTestable => aru_report::Verdict::NotTestable,
        },
        evidence,
    })
}
