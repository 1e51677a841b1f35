//! The conveyor's stream of parts: which kind each arriving part is.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Each part's kind drawn at random, every kind equally often in the long run, from the kinds
/// the conveyor carries; the same stream for the same seed.
#[derive(Debug, Clone)]
pub struct Conveyor {
    kinds: Vec<u32>,
    rng: ChaCha8Rng,
}

impl Conveyor {
    /// A conveyor carrying `kinds` (at least one; an empty list carries kind 0).
    pub fn new(kinds: Vec<u32>, seed: u64) -> Conveyor {
        let kinds = if kinds.is_empty() { vec![0] } else { kinds };
        Conveyor {
            kinds,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// The kind of the next part.
    pub fn next_kind(&mut self) -> u32 {
        self.kinds[self.rng.random_range(0..self.kinds.len())]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stream_mixes_every_kind_and_repeats_for_a_seed() {
        let stream = |seed| {
            let mut c = Conveyor::new(vec![0, 1, 2], seed);
            (0..300).map(|_| c.next_kind()).collect::<Vec<_>>()
        };
        let a = stream(7);
        assert_eq!(a, stream(7));
        assert_ne!(a, stream(8));
        for k in 0..3 {
            let n = a.iter().filter(|&&x| x == k).count();
            assert!((70..130).contains(&n), "kind {k}: {n} of 300");
        }
        assert_eq!(Conveyor::new(vec![], 1).next_kind(), 0);
    }
}
