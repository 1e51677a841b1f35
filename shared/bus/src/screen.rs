//! What a cell's subscriber refuses before a process sees a sample: one that fails its topic's
//! check ([`Topic::validate`]), and one whose sequence number its publisher already sent or
//! passed. Each refusal is counted per topic in the node's [`BadSamples`] and logged.
//!
//! A publisher numbers its samples itself ([`Publisher::send`](crate::Publisher::send)), and
//! every publisher is a port of its own: a restarted process's publishers are new ports whose
//! numbers start a new generation, which its readers accept from 1.

use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, Mutex};

use crate::{SampleError, Topic};

/// Why a sample was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal {
    /// It fails its topic's check.
    Invalid(SampleError),
    /// Its sequence number is lower than one its publisher sent before.
    Stale { seq: u64, newest: u64 },
    /// Its sequence number is the one its publisher sent last.
    Repeated { seq: u64 },
}

/// Samples a node refused on one topic, by why.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct BadCount {
    pub invalid: u64,
    pub stale: u64,
    pub repeated: u64,
}

impl BadCount {
    pub fn total(&self) -> u64 {
        self.invalid + self.stale + self.repeated
    }
}

/// The samples a node's subscribers refused, by topic; shared by all of them.
#[derive(Debug, Clone, Default)]
pub struct BadSamples(Arc<Mutex<BTreeMap<&'static str, BadCount>>>);

/// Refusals of one kind on one topic logged one by one; after that, every 1000th.
const LOGGED_EACH: u64 = 10;

impl BadSamples {
    /// The counts so far, by topic (topics with none left out).
    pub fn counts(&self) -> BTreeMap<&'static str, BadCount> {
        self.0.lock().map(|m| m.clone()).unwrap_or_default()
    }

    /// Counts and logs a refusal on `topic` by node `reader`.
    pub(crate) fn refused(&self, topic: &'static str, reader: &str, why: &Refusal) {
        let Ok(mut table) = self.0.lock() else { return };
        let count = table.entry(topic).or_default();
        let n = match why {
            Refusal::Invalid(_) => &mut count.invalid,
            Refusal::Stale { .. } => &mut count.stale,
            Refusal::Repeated { .. } => &mut count.repeated,
        };
        *n += 1;
        let n = *n;
        if n <= LOGGED_EACH || n.is_multiple_of(1000) {
            match why {
                Refusal::Invalid(e) => {
                    tracing::warn!(event = "bad_sample", topic, reader, count = n, error = %e, "sample refused: not valid")
                }
                Refusal::Stale { seq, newest } => tracing::warn!(
                    event = "bad_sample",
                    topic,
                    reader,
                    count = n,
                    seq,
                    newest,
                    "sample refused: stale sequence number"
                ),
                Refusal::Repeated { seq } => tracing::warn!(
                    event = "bad_sample",
                    topic,
                    reader,
                    count = n,
                    seq,
                    "sample refused: repeated sequence number"
                ),
            }
        }
    }
}

/// The newest sequence number seen from each publisher of one subscriber's topic.
#[derive(Debug, Default)]
pub(crate) struct Order {
    newest: HashMap<u128, u64>,
}

impl Order {
    /// Whether `sample` from publisher `origin` may be acted on; its number is taken as the
    /// publisher's newest when it may.
    pub(crate) fn admit<T: Topic>(&mut self, origin: u128, sample: &T) -> Result<(), Refusal> {
        sample.validate().map_err(Refusal::Invalid)?;
        let seq = sample.header().seq;
        match self.newest.get(&origin).copied() {
            Some(newest) if seq == newest => Err(Refusal::Repeated { seq }),
            Some(newest) if seq < newest => Err(Refusal::Stale { seq, newest }),
            _ => {
                // Publishers that went are forgotten now and then: a cell restarts few.
                if self.newest.len() > 64 {
                    self.newest.clear();
                }
                self.newest.insert(origin, seq);
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topics::{ArmState, Header};

    fn state(seq: u64, theta: f64) -> ArmState {
        ArmState {
            header: Header::new(seq, 0, 0),
            theta,
            ..Default::default()
        }
    }

    #[test]
    fn each_publisher_numbers_its_own_generation() {
        let mut order = Order::default();
        assert_eq!(order.admit(1, &state(1, 0.0)), Ok(()));
        assert_eq!(order.admit(1, &state(2, 0.0)), Ok(()));
        assert_eq!(order.admit(1, &state(2, 0.0)), Err(Refusal::Repeated { seq: 2 }));
        assert_eq!(
            order.admit(1, &state(1, 0.0)),
            Err(Refusal::Stale { seq: 1, newest: 2 })
        );
        // A restarted publisher is another port: it starts again from 1.
        assert_eq!(order.admit(2, &state(1, 0.0)), Ok(()));
        assert!(matches!(order.admit(2, &state(5, f64::NAN)), Err(Refusal::Invalid(_))));
        // A refused sample does not move the publisher's newest number.
        assert_eq!(order.admit(2, &state(5, 0.0)), Ok(()));
    }

    #[test]
    fn refusals_are_counted_by_topic_and_kind() {
        let bad = BadSamples::default();
        bad.refused("arm/state", "servo", &Refusal::Repeated { seq: 3 });
        bad.refused("arm/state", "servo", &Refusal::Stale { seq: 1, newest: 3 });
        bad.refused("plan/request", "planner", &Refusal::Repeated { seq: 3 });
        let counts = bad.counts();
        assert_eq!(
            counts["arm/state"],
            BadCount {
                invalid: 0,
                stale: 1,
                repeated: 1
            }
        );
        assert_eq!(counts["plan/request"].total(), 1);
    }
}
