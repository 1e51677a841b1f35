//! The conveyor's stream of parts: which kind each arriving part is, drawn at random or in a
//! fixed order.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

/// Each part's kind drawn at random, every kind equally often in the long run, from the kinds
/// the conveyor carries, the same stream for the same seed; or the kinds in their order, over
/// and over.
#[derive(Debug, Clone)]
pub struct Conveyor {
    kinds: Vec<u32>,
    /// `None`: in order; the next is `next`.
    rng: Option<ChaCha8Rng>,
    next: usize,
    arrivals: Option<Arrivals>,
    /// Draws how each part lies, from a seed of its own.
    lying: ChaCha8Rng,
}

/// When parts come onto the conveyor, and the parts on it that the arm has not taken.
#[derive(Debug, Clone)]
struct Arrivals {
    /// The time between two parts, s: fixed, or the mean of an exponential distribution.
    interval: f64,
    poisson: Option<ChaCha8Rng>,
    /// When the next part comes on, s.
    next: f64,
    /// When each part waiting on the conveyor came on, s, oldest first.
    waiting: VecDeque<f64>,
}

impl Arrivals {
    /// The first part comes on at the start.
    fn new(interval: f64, poisson: Option<u64>) -> Arrivals {
        Arrivals {
            interval,
            poisson: poisson.map(ChaCha8Rng::seed_from_u64),
            next: 0.0,
            waiting: VecDeque::new(),
        }
    }

    /// Every part that came on by `now`, s, waits on the conveyor.
    fn run_to(&mut self, now: f64) {
        while self.next <= now {
            self.waiting.push_back(self.next);
            self.next += match &mut self.poisson {
                // Inverse transform of a uniform draw in (0, 1].
                Some(rng) => -self.interval * (1.0 - rng.random::<f64>()).ln(),
                None => self.interval,
            };
        }
    }
}

impl Conveyor {
    /// A conveyor carrying `kinds` (at least one; an empty list carries kind 0).
    pub fn new(kinds: Vec<u32>, seed: u64) -> Conveyor {
        let kinds = if kinds.is_empty() { vec![0] } else { kinds };
        Conveyor {
            kinds,
            rng: Some(ChaCha8Rng::seed_from_u64(seed)),
            next: 0,
            arrivals: None,
            lying: ChaCha8Rng::seed_from_u64(seed.wrapping_add(2)),
        }
    }

    /// Parts come on one every `interval` s (the first at 0), and wait in order until the arm
    /// takes them ([`Conveyor::take`]).
    pub fn every(self, interval: f64) -> Conveyor {
        Conveyor {
            arrivals: Some(Arrivals::new(interval, None)),
            ..self
        }
    }

    /// Parts come on as a Poisson stream with `mean_interval` s between them on average (the
    /// first at 0), drawn with `seed`, and wait in order until the arm takes them.
    pub fn poisson(self, mean_interval: f64, seed: u64) -> Conveyor {
        Conveyor {
            arrivals: Some(Arrivals::new(mean_interval, Some(seed))),
            ..self
        }
    }

    /// At `now`, s: takes the oldest part waiting on the conveyor, giving the time it came on;
    /// `None` if none waits. Without arrival times, a part is always there and came on now.
    pub fn take(&mut self, now: f64) -> Option<f64> {
        match &mut self.arrivals {
            None => Some(now),
            Some(a) => {
                a.run_to(now);
                a.waiting.pop_front()
            }
        }
    }

    /// Whether a part waits on the conveyor at `now`, s (always, without arrival times).
    pub fn has_part(&mut self, now: f64) -> bool {
        self.arrivals.is_none() || self.waiting(now) > 0
    }

    /// The parts waiting on the conveyor at `now`, s.
    pub fn waiting(&mut self, now: f64) -> usize {
        self.arrivals.as_mut().map_or(0, |a| {
            a.run_to(now);
            a.waiting.len()
        })
    }

    /// A conveyor bringing `kinds` in their order, over and over (an empty list: kind 0).
    pub fn in_order(kinds: Vec<u32>) -> Conveyor {
        Conveyor {
            rng: None,
            ..Conveyor::new(kinds, 0)
        }
    }

    /// How the next part lies, among `ways` presentations of its kind, each equally often in
    /// the long run (0 without drawing when there is one).
    pub fn next_presentation(&mut self, ways: usize) -> u32 {
        match ways {
            0 | 1 => 0,
            n => self.lying.random_range(0..n) as u32,
        }
    }

    /// The kind of the next part.
    pub fn next_kind(&mut self) -> u32 {
        let k = match &mut self.rng {
            Some(rng) => rng.random_range(0..self.kinds.len()),
            None => self.next % self.kinds.len(),
        };
        self.next += 1;
        self.kinds[k]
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
        let mut c = Conveyor::in_order(vec![1, 2]);
        assert_eq!((0..5).map(|_| c.next_kind()).collect::<Vec<_>>(), [1, 2, 1, 2, 1]);
    }

    #[test]
    fn parts_that_come_faster_than_they_are_taken_wait_in_order() {
        // One every 0.5 s, taken once a second: the queue grows by one a second, none is lost,
        // and each is taken in the order it came.
        let mut c = Conveyor::new(vec![0], 1).every(0.5);
        let taken: Vec<f64> = (0..6).filter_map(|k| c.take(f64::from(k))).collect();
        assert_eq!(taken, [0.0, 0.5, 1.0, 1.5, 2.0, 2.5]);
        assert_eq!(c.waiting(5.0), 5, "3.0 … 5.0 wait");
        // Taken faster than they come: none waits, and a take between arrivals finds none.
        let mut slow = Conveyor::new(vec![0], 1).every(2.0);
        assert_eq!(slow.take(0.0), Some(0.0));
        assert_eq!(slow.take(1.0), None);
        assert_eq!(slow.take(2.5), Some(2.0));
        // The Poisson stream: the same for a seed however often it is looked at, its mean gap
        // near the mean.
        let times = |seed, looks: u32| {
            let mut p = Conveyor::new(vec![0], 1).poisson(0.8, seed);
            for k in 0..looks {
                p.has_part(800.0 * f64::from(k) / f64::from(looks));
            }
            p.waiting(800.0);
            (0..).map_while(|_| p.take(800.0)).collect::<Vec<_>>()
        };
        let a = times(3, 1);
        assert_eq!(a, times(3, 100_000));
        assert_ne!(a, times(4, 1));
        let mean = a.last().unwrap() / (a.len() - 1) as f64;
        assert!((mean - 0.8).abs() < 0.08, "{mean} over {} parts", a.len());
    }
}
