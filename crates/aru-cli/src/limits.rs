//! The memory limit a command's estimate (`aru_experiment::limits`) is checked against before
//! any work: `--max-memory-mb` (or `ARU_MAX_MEMORY_MB`), by default half of this machine's
//! physical memory (`MemTotal` of /proc/meminfo; 4 GB where it cannot be read).

use crate::error::user_error;
use aru_experiment::limits::MemoryEstimate;
use std::sync::OnceLock;

static LIMIT_BYTES: OnceLock<u64> = OnceLock::new();

/// The fallback where the machine's memory cannot be read, bytes.
pub const FALLBACK_BYTES: u64 = 4_000_000_000;

/// Sets the limit for this process (once, from the command line).
pub fn set(max_memory_mb: Option<u64>) {
    let bytes = match max_memory_mb {
        Some(mb) => mb.saturating_mul(1_000_000),
        None => physical_bytes().map_or(FALLBACK_BYTES, |b| b / 2),
    };
    let _ = LIMIT_BYTES.set(bytes);
}

/// The limit, bytes.
pub fn limit_bytes() -> u64 {
    *LIMIT_BYTES.get_or_init(|| physical_bytes().map_or(FALLBACK_BYTES, |b| b / 2))
}

fn physical_bytes() -> Option<u64> {
    aru_front::memory::physical_bytes()
}

/// Refuses `what` (e.g. "aru train") when `estimate` exceeds the limit; `hint` names the
/// flags or keys that shrink it.
pub fn enforce(what: &str, estimate: &MemoryEstimate, hint: &str) -> anyhow::Result<()> {
    estimate.check(limit_bytes()).map_err(|m| {
        user_error(
            format!("{what} {m} (--max-memory-mb)"),
            Some(format!(
                "{hint}, or raise --max-memory-mb if the machine has the memory"
            )),
        )
    })
}
