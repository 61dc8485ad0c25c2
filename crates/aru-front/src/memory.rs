//! The memory limit both front ends enforce before work: `--max-memory-mb` on the command line,
//! `ARU_MAX_MEMORY_MB` for both, by default half of this machine's memory.

/// This machine's memory, bytes (`/proc/meminfo`), where it can be read.
pub fn physical_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb.saturating_mul(1024))
}

/// Where the machine's memory cannot be read: 4 GB.
pub const FALLBACK_BYTES: u64 = 4_000_000_000;

/// `ARU_MAX_MEMORY_MB` when set to a number, else half of [`physical_bytes`] (or
/// [`FALLBACK_BYTES`]).
pub fn default_limit_bytes() -> u64 {
    std::env::var("ARU_MAX_MEMORY_MB")
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
        .map(|mb| mb.saturating_mul(1_000_000))
        .unwrap_or_else(|| physical_bytes().map_or(FALLBACK_BYTES, |b| b / 2))
}
