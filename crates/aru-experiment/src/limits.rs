//! Memory estimates, so that a command too large for the machine is refused before it starts
//! (with the estimate in the message) instead of aborting hours later. The estimates are upper
//! bounds of the dominant allocations, from the sizes of the types that hold them and, for the
//! MIMO link simulation, a per-symbol figure measured on this code (about 830 B per symbol
//! vector at the defaults; the estimate takes 16 B per complex entry of every antenna's sample,
//! about twice that). The caller decides the limit; nothing here reads the machine.

use aru_config::Valid;
use aru_rl::EpisodeRecord;
use aru_uav::scenario::ScenarioKind;

/// An estimate: named parts in bytes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MemoryEstimate {
    /// `(what, bytes)`, the largest parts.
    pub parts: Vec<(String, u64)>,
}

impl MemoryEstimate {
    /// The sum (saturating: no size arithmetic can overflow into a panic).
    pub fn total(&self) -> u64 {
        self.parts.iter().fold(0u64, |a, p| a.saturating_add(p.1))
    }

    /// Adds a part.
    pub fn push(&mut self, what: impl Into<String>, bytes: u64) {
        self.parts.push((what.into(), bytes));
    }

    /// `Err(message)` when the total exceeds `limit_bytes`; the message states the estimate
    /// and its parts.
    pub fn check(&self, limit_bytes: u64) -> Result<(), String> {
        let total = self.total();
        if total <= limit_bytes {
            return Ok(());
        }
        let parts: Vec<String> = self
            .parts
            .iter()
            .filter(|p| p.1 > 0)
            .map(|(w, b)| format!("{w} {}", bytes_readable(*b)))
            .collect();
        Err(format!(
            "would need about {} of memory ({}); the limit is {}",
            bytes_readable(total),
            parts.join(", "),
            bytes_readable(limit_bytes)
        ))
    }
}

/// `12.3 GB`, `850 MB`, `4 kB` (powers of 1000).
pub fn bytes_readable(b: u64) -> String {
    let x = b as f64;
    if x >= 1e12 {
        format!("{:.1} TB", x / 1e12)
    } else if x >= 1e9 {
        format!("{:.1} GB", x / 1e9)
    } else if x >= 1e6 {
        format!("{:.0} MB", x / 1e6)
    } else {
        format!("{:.0} kB", (x / 1e3).ceil())
    }
}

/// Bytes of one copy of a scenario with `states` states in a vector environment: its own
/// per-state visit stamps (4 bytes a state, 8 allowed) and 16 kB of fixed parts; the read-only
/// per-state tables are shared by the copies ([`SHARED_BYTES_PER_STATE`], counted once).
pub fn world_copy_bytes(states: u64) -> u64 {
    states.saturating_mul(8).saturating_add(16_384)
}

/// Bytes per state of the tables the copies of a scenario share (expected metric and reward,
/// distances, blocked cells, the metric's tables), at most.
pub const SHARED_BYTES_PER_STATE: u64 = 48;

/// The memory of a vector environment of `copies` copies of a scenario with `states` states.
pub fn vector_env(states: u64, copies: u64) -> MemoryEstimate {
    let mut e = MemoryEstimate::default();
    e.push(
        "the scenario's shared tables",
        states.saturating_mul(SHARED_BYTES_PER_STATE),
    );
    e.push(
        format!("{copies} copies of a {states}-state scenario"),
        copies.saturating_mul(world_copy_bytes(states)),
    );
    e
}

/// Bytes of one per-episode record.
pub const EPISODE_RECORD_BYTES: u64 = std::mem::size_of::<EpisodeRecord>() as u64;

fn mul(a: u64, b: u64) -> u64 {
    a.saturating_mul(b)
}

/// The learning runs of one scenario: `runs` runs of `episodes` episodes, `parallel` of them
/// at once: their per-episode records (all kept), one Q table per parallel run (three for
/// Double Q's pair and their sum), and the known model with the scenario's tables.
pub fn learning(
    valid: &Valid,
    scenario: ScenarioKind,
    episodes: u64,
    runs: u64,
    parallel: u64,
) -> MemoryEstimate {
    let (states, actions) = valid.states_actions(scenario);
    let mut e = MemoryEstimate::default();
    // The records a run keeps (every k-th beyond 10^6, and the last window), twice: the
    // vector that holds them doubles its capacity as it grows.
    let kept = {
        let n = usize::try_from(episodes).unwrap_or(usize::MAX);
        let every = crate::method::record_every(n) as u64;
        episodes
            .div_ceil(every)
            .saturating_add(valid.spec().rl.window as u64)
            .min(episodes)
    };
    e.push(
        format!("per-episode records ({runs} run(s) x {kept} kept of {episodes} episodes)"),
        mul(mul(mul(runs, kept), EPISODE_RECORD_BYTES), 2),
    );
    e.push(
        format!("Q tables ({states} states x {actions} actions)"),
        mul(mul(mul(states, actions), 8 * 3), parallel.min(runs).max(1)),
    );
    // Known model: every (state, action) with up to 5 outcomes (target, probability, reward)
    // plus the offsets; the scenario's per-state tables and the optimum's value vectors.
    e.push(
        "known model and value vectors",
        mul(mul(states, actions), 5 * 24 + 8).saturating_add(mul(states, 8 * 8)),
    );
    // The scenario's per-cell tables (rewards, metric, centres), in the world and the two
    // clones each parallel run flies (learning and evaluation), and the greedy flights; and
    // the program with its figures. Measured peaks of `aru train` (one run): 126 MB on
    // 300 x 300 cells, 0.80 GB on 1,000 x 1,000, which this covers (144 MB, 1.2 GB); a test
    // measures it again.
    e.push(
        "scenario tables and flights",
        mul(mul(states, 192), 1 + 2 * parallel.min(runs).max(1)),
    );
    e.push("program, figures and buffers", FIXED_BYTES);
    e
}

/// What every command needs beyond its data: the program, its figures and I/O buffers.
pub const FIXED_BYTES: u64 = 32_000_000;

/// The MIMO link simulation of `aru link ber`: every symbol vector of a point held once per
/// antenna stage.
pub fn link_ber(valid: &Valid, nt: u64, nu: u64, ncu: u64) -> MemoryEstimate {
    let m = &valid.spec().mimo;
    let mut e = MemoryEstimate::default();
    let per_symbol = mul(nt.saturating_add(nu).saturating_add(ncu), 16);
    e.push(
        format!("{} symbol vectors x {} antennas", m.symbols, nt + nu + ncu),
        mul(m.symbols as u64, per_symbol),
    );
    e.push("program, figures and buffers", FIXED_BYTES);
    e
}

/// The Monte Carlo capacity of `aru link capacity`: every draw's capacity at every SNR is
/// kept for the outage quantile.
pub fn link_capacity(valid: &Valid) -> MemoryEstimate {
    let m = &valid.spec().mimo;
    let mut e = MemoryEstimate::default();
    e.push(
        format!(
            "{} draws x {} SNR points (kept for the outage quantile)",
            m.trials,
            m.snr_db.len()
        ),
        mul(mul(m.trials as u64, m.snr_db.len().max(1) as u64), 8),
    );
    e.push("program and buffers", FIXED_BYTES);
    e
}

/// A map of `aru map`: per point its value, its CSV line and the figure's colour index.
pub fn map(valid: &Valid) -> MemoryEstimate {
    let s = valid.spec();
    let r = s.map.resolution_m;
    let side = |len: f64| ((len / r).ceil().max(1.0) as u64).saturating_add(1);
    let points = side(s.area.x_m).saturating_mul(side(s.area.y_m));
    let mut e = MemoryEstimate::default();
    e.push(
        format!("{points} map points (values, CSV text, figure)"),
        mul(points, 8 + 48 + 16),
    );
    e.push("program, figures and buffers", FIXED_BYTES);
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_saturate_and_messages_state_the_parts() {
        let mut e = MemoryEstimate::default();
        e.push("a", u64::MAX);
        e.push("b", 5);
        assert_eq!(e.total(), u64::MAX);
        let m = e.check(1_000_000).unwrap_err();
        assert!(m.contains("a ") && m.contains("limit is 1 MB"), "{m}");
        assert!(MemoryEstimate::default().check(0).is_ok());
        assert_eq!(bytes_readable(12_300_000_000), "12.3 GB");
        assert_eq!(bytes_readable(999), "1 kB");
    }

    #[test]
    fn the_record_size_is_what_the_estimate_says() {
        // 15 fields of 8 bytes (two bools share one), as laid out by the compiler.
        assert!(
            (112..=136).contains(&EPISODE_RECORD_BYTES),
            "{EPISODE_RECORD_BYTES}"
        );
    }
}
