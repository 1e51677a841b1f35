//! The plan requests a scheduler has sent and not seen answered, and those of the parts planned
//! for a throw that has not started: what it sends again to a restarted planner or servo.

use std::collections::{BTreeMap, BTreeSet};

/// A request's key: its part and its intent's code.
type Key = (u64, u32);

/// Requests `R` by part and intent.
#[derive(Debug, Clone)]
pub struct Outstanding<R> {
    /// Sent and not answered yet.
    pending: BTreeMap<Key, R>,
    /// Those of parts planned for a throw that has not started, by part.
    unstarted: BTreeMap<u64, (Key, R)>,
    /// Parts asked for again for a restarted servo: their answer goes to the servo alone.
    replanned: BTreeSet<u64>,
}

impl<R> Default for Outstanding<R> {
    fn default() -> Self {
        Outstanding {
            pending: BTreeMap::new(),
            unstarted: BTreeMap::new(),
            replanned: BTreeSet::new(),
        }
    }
}

/// What an answer is to the scheduler.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Answer {
    /// It answers no request waiting: passed over.
    Unasked,
    /// It answers a request asked again for a restarted servo: the servo's alone.
    ForTheServo,
    /// The schedule acts on it.
    Act,
}

impl<R: Clone> Outstanding<R> {
    /// Request `r` for `part` with intent `intent` was sent.
    pub fn sent(&mut self, part: u64, intent: u32, r: R) {
        self.pending.insert((part, intent), r);
    }

    /// The answer to `part`'s request with intent `intent` came; `thrown`: it is a plan to throw.
    pub fn answered(&mut self, part: u64, intent: u32, thrown: bool) -> Answer {
        let Some(r) = self.pending.remove(&(part, intent)) else {
            return Answer::Unasked;
        };
        if thrown {
            self.unstarted.insert(part, ((part, intent), r));
        }
        match self.replanned.remove(&part) {
            true => Answer::ForTheServo,
            false => Answer::Act,
        }
    }

    /// `part`'s throw started, or the part is off the line: no servo needs its plan again.
    pub fn started(&mut self, part: u64) {
        self.unstarted.remove(&part);
    }

    /// The requests a restarted planner lost: every one not answered.
    pub fn planner_restarted(&self) -> Vec<R> {
        self.pending.values().cloned().collect()
    }

    /// The requests a restarted servo lost, those of the throws that had not started: they are
    /// waiting again, and their answers go to the servo alone.
    pub fn servo_restarted(&mut self) -> Vec<R> {
        let lost = std::mem::take(&mut self.unstarted);
        (lost.into_iter())
            .map(|(part, (key, r))| {
                self.replanned.insert(part);
                self.pending.insert(key, r.clone());
                r
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_restarted_planner_gets_the_unanswered_and_a_restarted_servo_the_unstarted() {
        let mut o = Outstanding::default();
        o.sent(1, 0, "one");
        o.sent(2, 0, "two");
        o.sent(3, 1, "three");
        assert_eq!(o.answered(1, 0, true), Answer::Act);
        assert_eq!(o.answered(1, 0, true), Answer::Unasked, "answered once");
        assert_eq!(o.answered(3, 0, true), Answer::Unasked, "another intent");
        assert_eq!(o.planner_restarted(), ["two", "three"]);
        assert_eq!(o.answered(2, 0, true), Answer::Act);
        o.started(2);
        assert_eq!(o.servo_restarted(), ["one"]);
        assert_eq!(o.servo_restarted(), Vec::<&str>::new());
        assert_eq!(o.answered(1, 0, true), Answer::ForTheServo);
        assert_eq!(o.servo_restarted(), ["one"], "not started yet");
    }
}
