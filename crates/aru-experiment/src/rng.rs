//! The random streams of a run. Every stochastic step of an experiment draws from one of
//! them, seeded from a seed and the stream's identity, so that streams never share draws:
//! changing the number of evaluation flights cannot change what was learned, and the layout
//! of a study is the same for every run.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The generator every experiment uses.
pub type ExpRng = Xoshiro256PlusPlus;

/// An independent random stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// Cluster offsets of the layout (seeded from `nodes.layout_seed`).
    Layout = 1,
    /// The method's own episodes (learning, or the MDP's flown episodes).
    Learning = 2,
    /// Greedy flights of the learned policy (`aru train`'s trajectory, `aru eval`).
    Evaluation = 3,
    /// Greedy evaluation flights during learning, every `rl.eval_every` episodes (the
    /// learning curve that compares methods fairly).
    Checkpoint = 4,
}

/// The generator of `stream` for `seed`: Xoshiro256++ seeded (through SplitMix64) from a
/// finalised mix of the two, so the streams of one seed, and one stream of neighbouring seeds,
/// are unrelated.
pub fn stream_rng(seed: u64, stream: Stream) -> ExpRng {
    let mut z = seed ^ (stream as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    Xoshiro256PlusPlus::seed_from_u64(z ^ (z >> 31))
}

/// A seed of any size as the 64-bit seed of [`stream_rng`]: `limbs` are the seed's 64-bit
/// words, least significant first (a non-negative integer). A seed below `2^64` (one word, or
/// higher words all zero) is itself; a larger one is folded word by word through SplitMix64's
/// finaliser, so seeds that differ anywhere give unrelated streams (Gymnasium's entropy seeds
/// have 128 bits).
pub fn fold_seed(limbs: &[u64]) -> u64 {
    let used = limbs.iter().rposition(|&w| w != 0).map_or(0, |i| i + 1);
    if used <= 1 {
        return limbs.first().copied().unwrap_or(0);
    }
    let mut z: u64 = 0x243F_6A88_85A3_08D3;
    for &w in &limbs[..used] {
        z = (z ^ w).wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_differ_and_repeat() {
        let draw = |seed, s| stream_rng(seed, s).random::<u64>();
        assert_eq!(draw(1, Stream::Learning), draw(1, Stream::Learning));
        assert_ne!(draw(1, Stream::Learning), draw(1, Stream::Evaluation));
        assert_ne!(draw(1, Stream::Learning), draw(2, Stream::Learning));
        assert_ne!(draw(1, Stream::Layout), draw(1, Stream::Learning));
        assert_ne!(draw(1, Stream::Checkpoint), draw(1, Stream::Evaluation));
    }

    #[test]
    fn small_seeds_fold_to_themselves_and_large_ones_differ() {
        assert_eq!(fold_seed(&[]), 0);
        assert_eq!(fold_seed(&[7]), 7);
        assert_eq!(fold_seed(&[u64::MAX, 0, 0]), u64::MAX);
        let a = fold_seed(&[5, 1]);
        let b = fold_seed(&[5, 2]);
        let c = fold_seed(&[6, 1]);
        assert!(a != b && a != c && b != c);
        assert_ne!(a, 5);
        assert_eq!(fold_seed(&[5, 1, 0]), a);
    }
}
