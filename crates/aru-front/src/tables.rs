//! The CSV tables the front ends write, through the `csv` crate (quoting where a field needs
//! it, `\n` between records). Numbers are written as Rust prints them (`{}`: the shortest text
//! that reads back to the same f64), so a table's bytes are the same on every machine.
//! `episodes.csv` can be gigabytes (10^6 records per run, many runs) and is streamed.

use aru_experiment::link::BerSummary;
use aru_experiment::map::Sampled;
use aru_experiment::{RunOutput, Trajectory};
use aru_rl::EpisodeRecord;
use std::fmt::Write as _;
use std::io::Write;

/// Writes rows of fields formatted into one reused buffer.
struct Rows<W: Write> {
    w: csv::Writer<W>,
    field: String,
}

impl<W: Write> Rows<W> {
    fn new(out: W, header: &[&str]) -> csv::Result<Self> {
        let mut w = csv::WriterBuilder::new().from_writer(out);
        w.write_record(header)?;
        Ok(Self {
            w,
            field: String::new(),
        })
    }

    /// One field, as `{}` prints it.
    fn field(&mut self, v: impl std::fmt::Display) -> csv::Result<()> {
        self.field.clear();
        let _ = write!(self.field, "{v}");
        self.w.write_field(self.field.as_bytes())
    }

    fn end(&mut self) -> csv::Result<()> {
        self.w.write_record(None::<&[u8]>)
    }

    fn finish(self) -> std::io::Result<W> {
        self.w.into_inner().map_err(|e| e.into_error())
    }
}

fn text<F>(header: &[&str], body: F) -> String
where
    F: FnOnce(&mut Rows<Vec<u8>>) -> csv::Result<()>,
{
    // Writing into memory fails only on a bug of the csv crate; the table is then cut short.
    let mut rows = match Rows::new(Vec::new(), header) {
        Ok(r) => r,
        Err(_) => return String::new(),
    };
    let _ = body(&mut rows);
    String::from_utf8(rows.finish().unwrap_or_default()).unwrap_or_default()
}

/// `episodes.csv` of `aru train`: every kept episode record of every run.
pub fn write_episodes<W: Write>(out: W, runs: &[RunOutput]) -> std::io::Result<W> {
    let mut rows = Rows::new(
        out,
        &[
            "seed",
            "episode",
            "return",
            "steps",
            "avg_reward",
            "q0",
            "running_ar",
            "ratio",
            "terminated",
            "truncated",
            "alpha",
            "epsilon",
        ],
    )?;
    for r in runs {
        for e in &r.episodes {
            rows.field(r.seed)?;
            episode_fields(&mut rows, e, false)?;
            rows.end()?;
        }
    }
    rows.finish()
}

fn episode_fields<W: Write>(
    rows: &mut Rows<W>,
    e: &EpisodeRecord,
    start_state: bool,
) -> csv::Result<()> {
    rows.field(e.episode)?;
    if start_state {
        rows.field(e.start_state)?;
    }
    rows.field(e.return_)?;
    rows.field(e.steps)?;
    rows.field(e.avg_reward)?;
    rows.field(e.q0)?;
    rows.field(e.running_ar)?;
    rows.field(e.ratio)?;
    rows.field(e.terminated)?;
    rows.field(e.truncated)?;
    rows.field(e.alpha)?;
    rows.field(e.epsilon)
}

/// `episodes.csv` of `aru mdp learn`: one learner's records.
pub fn mdp_episodes(records: &[EpisodeRecord]) -> String {
    text(
        &[
            "episode",
            "start_state",
            "return",
            "steps",
            "avg_reward",
            "q0",
            "running_ar",
            "ratio",
            "terminated",
            "truncated",
            "alpha",
            "epsilon",
        ],
        |rows| {
            for e in records {
                episode_fields(rows, e, true)?;
                rows.end()?;
            }
            Ok(())
        },
    )
}

/// `evaluations.csv`: the greedy evaluations of every run (flown mean return, share reaching
/// B, exact expected return).
pub fn evaluations(runs: &[RunOutput]) -> String {
    text(
        &[
            "seed",
            "episode",
            "mean_return",
            "reached",
            "expected_return",
        ],
        |rows| {
            for r in runs {
                for p in &r.eval_curve {
                    rows.field(r.seed)?;
                    rows.field(p.episode)?;
                    rows.field(p.mean_return)?;
                    rows.field(p.reached)?;
                    rows.field(p.expected_return)?;
                    rows.end()?;
                }
            }
            Ok(())
        },
    )
}

/// `trajectory.csv` of one trajectory.
pub fn trajectory(t: &Trajectory) -> String {
    text(&["step", "state", "x_m", "y_m", "h_m"], |rows| {
        for (i, (st, p)) in t.states.iter().zip(&t.points_m).enumerate() {
            rows.field(i)?;
            rows.field(st)?;
            rows.field(p[0])?;
            rows.field(p[1])?;
            rows.field(p[2])?;
            rows.end()?;
        }
        Ok(())
    })
}

/// `map.csv` of `aru map`: the metric at every point.
pub fn map(s: &Sampled) -> String {
    text(&["x_m", "y_m", "value"], |rows| {
        for (i, v) in s.values.iter().enumerate() {
            let [x, y] = s.at(i);
            rows.field(x)?;
            rows.field(y)?;
            rows.field(v)?;
            rows.end()?;
        }
        Ok(())
    })
}

/// One row of fields already formatted (the link tables fix their own precision per column).
pub fn rows(header: &[&str], body: impl IntoIterator<Item = Vec<String>>) -> String {
    text(header, |rows| {
        for r in body {
            for f in r {
                rows.field(f)?;
            }
            rows.end()?;
        }
        Ok(())
    })
}

fn opt(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// `ber.csv` of `aru link ber`: one row per point and receiver.
pub fn ber(s: &BerSummary) -> String {
    rows(
        &[
            "modulation",
            "snr_db",
            "beta",
            "receiver",
            "symbols",
            "symbol_errors",
            "ser",
            "ser_lo95",
            "ser_hi95",
            "bits",
            "bit_errors",
            "ber",
            "ber_lo95",
            "ber_hi95",
            "evm_percent",
            "sinr_unbiased_db",
            "rate_gaussian_bps_hz",
            "rate_constellation_bps_hz",
            "nonlinearity",
            "input_backoff_db",
            "ser_equivalent_snr_db",
            "frames",
        ],
        s.points.iter().flat_map(|p| {
            p.receivers.iter().map(move |x| {
                vec![
                    s.modulation.to_string(),
                    p.snr_db.to_string(),
                    opt(p.beta),
                    x.receiver.name().to_string(),
                    x.symbols.to_string(),
                    x.symbol_errors.to_string(),
                    format!("{:e}", x.ser),
                    format!("{:e}", x.ser_ci95[0]),
                    format!("{:e}", x.ser_ci95[1]),
                    x.bits.to_string(),
                    x.bit_errors.to_string(),
                    format!("{:e}", x.ber),
                    format!("{:e}", x.ber_ci95[0]),
                    format!("{:e}", x.ber_ci95[1]),
                    format!("{:.4}", x.evm_percent),
                    format!("{:.4}", x.sinr_unbiased_db),
                    format!("{:.4}", x.rate_gaussian_bps_hz),
                    format!("{:.4}", x.rate_constellation_bps_hz),
                    s.nonlinearity.to_string(),
                    opt(p.input_backoff_db),
                    x.ser_equivalent_snr_db
                        .map(|v| format!("{v:.4}"))
                        .unwrap_or_default(),
                    x.frame_ser.len().to_string(),
                ]
            })
        }),
    )
}

/// `streams.csv` of `aru link ber`: one row per point, receiver and stream (the unbiased gain
/// shows the compression and the phase error each stream's decisions see).
pub fn streams(s: &BerSummary) -> String {
    rows(
        &[
            "modulation",
            "nonlinearity",
            "snr_db",
            "beta",
            "input_backoff_db",
            "receiver",
            "stream",
            "symbols",
            "symbol_errors",
            "ser",
            "gain_re",
            "gain_im",
            "sinr_unbiased_db",
            "rate_gaussian_bps_hz",
            "rate_constellation_bps_hz",
        ],
        s.points.iter().flat_map(|p| {
            p.receivers.iter().flat_map(move |x| {
                x.streams.iter().map(move |st| {
                    vec![
                        s.modulation.to_string(),
                        s.nonlinearity.to_string(),
                        p.snr_db.to_string(),
                        opt(p.beta),
                        opt(p.input_backoff_db),
                        x.receiver.name().to_string(),
                        st.stream.to_string(),
                        st.symbols.to_string(),
                        st.symbol_errors.to_string(),
                        format!("{:e}", st.ser),
                        format!("{:.6}", st.gain[0]),
                        format!("{:.6}", st.gain[1]),
                        format!("{:.4}", st.sinr_unbiased_db),
                        format!("{:.4}", st.rate_gaussian_bps_hz),
                        format!("{:.4}", st.rate_constellation_bps_hz),
                    ]
                })
            })
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_quoted_only_where_needed() {
        let t = rows(
            &["a", "b"],
            [
                vec!["1".to_string(), "x,y".to_string()],
                vec!["2".to_string(), "say \"hi\"".to_string()],
            ],
        );
        assert_eq!(t, "a,b\n1,\"x,y\"\n2,\"say \"\"hi\"\"\"\n");
    }
}
