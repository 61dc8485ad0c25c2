//! `aru sweep report`: writes what `aru_study::sweep_report` presents (the figures of every
//! metric against every axis per method, the claims, one HTML page) as one output set.

use crate::output::{OutputSet, write_atomic};
use anyhow::Result;
use aru_experiment::sweep::{Expanded, RunRecord};
use std::path::Path;

/// Writes the report of `records` of sweep `ex` into `out`, as one output set (replaced whole;
/// `force` replaces a directory that is not an aru output).
pub fn write(ex: &Expanded, records: &[RunRecord], out_dir: &Path, force: bool) -> Result<()> {
    if records.is_empty() {
        return Err(crate::error::user_error(
            format!("sweep {}: no run records yet", ex.hash),
            Some("run `aru sweep run SPEC --out DIR` first".into()),
        ));
    }
    // The sweep's threshold Delta (its base's, checked when it ran; an axis may move it).
    let delta = match ex.base.table().get("rl").and_then(|t| t.get("delta")) {
        Some(toml::Value::Float(d)) => *d,
        Some(toml::Value::Integer(d)) => *d as f64,
        _ => ex.base.build()?.spec().rl.delta,
    };
    let (files, summary) =
        aru_study::sweep_report::present(&ex.hash, &ex.axes, records, ex.runs.len(), delta, "")?;
    let set = OutputSet::begin(out_dir, "--out", "sweep report", force)?;
    for f in files {
        write_atomic(&set.path(&f.path), &f.bytes)?;
    }
    set.commit()?;
    println!("{summary}: {}", out_dir.join("report.html").display());
    Ok(())
}
