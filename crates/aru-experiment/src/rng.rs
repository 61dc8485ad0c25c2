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
}
